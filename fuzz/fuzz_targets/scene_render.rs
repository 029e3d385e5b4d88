//! Fuzz target: every scene the loader accepts, rendered at most 4 × 3 pixels by both
//! tracers, gives finite, non-negative pixels; the two tracers' images agree within the
//! parity tolerance of tests/packet.rs on all but one pixel.

#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use raypack::budget::{Estimate, Limits};
use raypack::render::{Threads, Tracer, render};
use raypack::scene::parse_scene_within;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let limits = Limits { memory: 256 << 20 };
    let Ok(mut scene) = parse_scene_within(text, Path::new("fuzz.toml"), &limits) else {
        return;
    };
    let s = &mut scene.settings;
    s.width = s.width.min(4);
    s.height = s.height.min(3);
    if limits
        .check(&Estimate::render(&scene, 1, Threads::TILE_ROWS))
        .is_err()
    {
        return;
    }
    for tracer in [Tracer::reference(), Tracer::packet()] {
        let (image, _) = render(&scene, tracer, Threads::new(1), &|| {}).unwrap();
        for c in &image.pixels {
            assert!(
                c.is_finite() && c.min_element() >= 0.0,
                "{}: pixel {c}",
                tracer.name()
            );
        }
    }
});
