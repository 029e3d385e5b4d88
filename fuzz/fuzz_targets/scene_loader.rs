//! Fuzz target: the scene loader on arbitrary text. It must return a scene or an error
//! that names the file — never panic, abort or run out of memory (the memory limit is
//! lowered to fit libFuzzer's 2 GB).

#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use raypack::budget::Limits;
use raypack::scene::parse_scene_within;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let limits = Limits { memory: 256 << 20 };
    if let Err(e) = parse_scene_within(text, Path::new("fuzz.toml"), &limits) {
        let message = e.to_string();
        assert!(message.starts_with("fuzz.toml"), "{message}");
    }
});
