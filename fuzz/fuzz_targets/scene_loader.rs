//! Fuzz target: the scene loader on arbitrary text. It must return a scene or an error
//! that names the file — never panic, abort or run out of memory.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Err(e) = raypack_fuzz::check("fuzz.toml", text, false)
    {
        panic!("{e}");
    }
});
