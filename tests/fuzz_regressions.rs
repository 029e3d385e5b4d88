//! Regression tests from fuzzing (fuzz/run.sh): every input in tests/fuzz/ once made the
//! scene loader or the renderer fail, and the scenes of scenes/ seed the fuzz corpus.
//! Each must load and render a tiny image with finite, non-negative pixels under both
//! tracers, or be refused with a message that names the file — the checks of the fuzz
//! targets, without libFuzzer.

use std::path::Path;

use raypack::budget::{Estimate, Limits};
use raypack::render::{Threads, Tracer, render};
use raypack::scene::parse_scene_within;

/// The outcome of one input: `Ok(true)` rendered, `Ok(false)` refused.
fn check(name: &str, text: &str) -> Result<bool, String> {
    let limits = Limits { memory: 256 << 20 };
    let mut scene = match parse_scene_within(text, Path::new(name), &limits) {
        Err(e) => {
            let message = e.to_string();
            return if message.starts_with(name) {
                Ok(false)
            } else {
                Err(format!("the message does not name the file: {message}"))
            };
        }
        Ok(scene) => scene,
    };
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

#[test]
fn every_input_the_fuzzer_found_is_handled() {
    let toml_in = |dir: &str| {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect::<Vec<_>>()
    };
    let mut inputs = toml_in("tests/fuzz");
    inputs.extend(toml_in("scenes"));
    inputs.sort();
    assert!(inputs.len() >= 5, "the five scenes at least");
    let mut failures = Vec::new();
    for path in &inputs {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(path).unwrap();
        // A panic is a failure too: catch it to report every input at once.
        match std::panic::catch_unwind(|| check(&name, &text)) {
            Ok(Ok(_)) => {}
            Ok(Err(e)) => failures.push(format!("{name}: {e}")),
            Err(_) => failures.push(format!("{name}: panicked")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
