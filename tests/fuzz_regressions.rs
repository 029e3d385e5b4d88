//! Regression tests from fuzzing (fuzz/run.sh): every input in tests/fuzz/ once made the
//! scene loader or the renderer fail, and the scenes of scenes/ seed the fuzz corpus.
//! Each must load and render a tiny image with finite, non-negative pixels under both
//! tracers, or (a fuzzer's input only) be refused with a message that names the file —
//! the checks of the fuzz targets, without libFuzzer. The shipped scenes must render.

// The fuzz targets' own check (the fuzz crate is built apart, with a nightly compiler).
#[path = "../fuzz/src/check.rs"]
mod check;

#[test]
fn every_input_the_fuzzer_found_is_handled() {
    let toml_in = |dir: &str| {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect::<Vec<_>>()
    };
    let found = toml_in("tests/fuzz");
    let shipped = toml_in("scenes");
    assert!(shipped.len() >= 5, "the five scenes at least");
    let mut failures = Vec::new();
    for path in found.iter().chain(&shipped) {
        // Named by its path, so that files it names (scenes 1 and 2's probe) are found
        // beside it.
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).unwrap();
        // A panic is a failure too: catch it to report every input at once.
        match std::panic::catch_unwind(|| check::check(&name, &text, true)) {
            Ok(Ok(true)) => {}
            // A fuzzer's input may be refused; a shipped scene must render.
            Ok(Ok(false)) if found.contains(path) => {}
            Ok(Ok(false)) => failures.push(format!("{name}: refused, not rendered")),
            Ok(Err(e)) => failures.push(format!("{name}: {e}")),
            Err(_) => failures.push(format!("{name}: panicked")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
