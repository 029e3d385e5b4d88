//! The check every fuzz target makes of a scene text, and `tests/fuzz_regressions.rs`
//! makes of the inputs the fuzzers found (it includes this file): the scene loads and
//! renders at most 4 × 3 pixels with finite, non-negative pixels under both tracers, or
//! it is refused with a message that starts with the file's name. The memory limit is
//! lowered to fit libFuzzer's 2 GB.

use std::path::Path;

use raypack::budget::{Estimate, Limits};
use raypack::render::{Threads, Tracer, render};
use raypack::scene::parse_scene_within;

/// Whether the scene `text`, named `name`, was rendered (`Ok(true)`) or refused
/// (`Ok(false)`); `Err` says what is wrong when neither went as it must.
pub fn check(name: &str, text: &str, render_it: bool) -> Result<bool, String> {
    let limits = Limits { memory: 256 << 20 };
    let mut scene = match parse_scene_within(text, Path::new(name), &limits) {
        Ok(scene) => scene,
        Err(e) => {
            let message = e.to_string();
            return if message.starts_with(name) {
                Ok(false)
            } else {
                Err(format!("the message does not name the file: {message}"))
            };
        }
    };
    if !render_it {
        return Ok(true);
    }
    let s = &mut scene.settings;
    s.width = s.width.min(4);
    s.height = s.height.min(3);
    if limits
        .check(&Estimate::render(&scene, 1, Threads::TILE_ROWS))
        .is_err()
    {
        return Ok(false);
    }
    for tracer in [Tracer::reference(), Tracer::packet()] {
        let (image, _) = render(&scene, tracer, Threads::new(1), &|| {}).unwrap();
        if let Some(c) = image
            .pixels
            .iter()
            .find(|c| !c.is_finite() || c.min_element() < 0.0)
        {
            return Err(format!("{}: pixel {c}", tracer.name()));
        }
    }
    Ok(true)
}
