//! Fuzz target: every scene the loader accepts from arbitrary text, rendered at most
//! 4 × 3 pixels by both tracers, gives finite, non-negative pixels.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Err(e) = raypack_fuzz::check("fuzz.toml", text, true)
    {
        panic!("{e}");
    }
});
