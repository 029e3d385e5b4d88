//! Property test: structurally valid but extreme scenes — huge and tiny coordinates and
//! radii, zero-area and collinear triangles, zero-scale and singular transforms, ior 1
//! and 100, shininess 0 and 10⁶, recursion depth 0 and 1000, area lights of 1×1 and
//! 64×64 samples — either load and render a small image with no NaN, infinite or negative
//! pixel under both tracers, or are refused at load time with a message that names the
//! file. Never a panic; every case is small enough to finish in bounded time.

use std::fmt::Write;
use std::path::Path;

use std::sync::atomic::{AtomicU32, Ordering};

use proptest::prelude::*;
use proptest::test_runner::{RngAlgorithm, TestCaseError, TestRng, TestRunner};

use raypack::packet::Width;
use raypack::render::{Threads, Tracer, render};
use raypack::scene::parse_scene;

const MAGNITUDES: [f32; 7] = [0.0, 1e-30, 1e-6, 1.0, 1e6, 1e30, -1e30];
/// The largest is near the loader's bound: a radius whose square overflows f32 is
/// refused (`tests/scene_errors.rs`), one whose square is finite must render.
const RADII: [f32; 4] = [1e-30, 1e-3, 1.0, 1e18];

fn vector(a: f32, b: f32, c: f32) -> String {
    format!("[{a:e}, {b:e}, {c:e}]")
}

/// One extreme object, as TOML.
fn object() -> impl Strategy<Value = String> {
    let m = || prop::sample::select(MAGNITUDES.to_vec());
    // Weighted so that most scenes survive loading: one singular transform refuses the
    // whole scene.
    let transform = prop_oneof![
        12 => Just(String::new()),
        1 => Just("transform = [{ scale = 0 }]\n".to_string()),
        1 => Just("transform = [{ scale = [1, 0, 1] }]\n".to_string()),
        2 => Just("transform = [{ scale = 1e-30 }]\n".to_string()),
        2 => Just("transform = [{ scale = 1e30 }]\n".to_string()),
        1 => Just("transform = [{ matrix = [[1, 1, 0, 0], [1, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]] }]\n".to_string()),
        6 => (m(), m()).prop_map(|(a, b)| format!("transform = [{{ translate = {} }}]\n", vector(a, b, -5.0))),
    ];
    let shape = prop_oneof![
        3 => (m(), m(), prop::sample::select(RADII.to_vec()))
            .prop_map(|(x, y, r)| format!("[[sphere]]\ncenter = {}\nradius = {r:e}\n", vector(x, y, -5.0))),
        1 => (m(), m()).prop_map(|(a, b)| format!(
            "[[triangle]]\nvertices = [{}, {}, {}]\n",
            vector(a, b, -3.0),
            vector(a, b, -3.0),
            vector(1.0, 0.0, -3.0)
        )),
        1 => Just("[[triangle]]\nvertices = [[0, 0, -3], [1, 1, -3], [2, 2, -3]]\n".to_string()),
        2 => (m(), m()).prop_map(|(a, b)| format!(
            "[[triangle]]\nvertices = [{}, {}, {}]\n",
            vector(a, 0.0, -3.0),
            vector(0.0, b, -3.0),
            vector(1e-30, 1e-30, -3.0)
        )),
        2 => (m(), prop::sample::select(RADII.to_vec()))
            .prop_map(|(a, r)| format!("[[box]]\ncenter = {}\nsize = {}\n", vector(a, 0.0, -4.0), vector(r, r, r))),
        2 => prop::sample::select(RADII.to_vec())
            .prop_map(|r| format!("[[cylinder]]\ncenter = [0, 0, -4]\nradius = {r:e}\nheight = {r:e}\n")),
        1 => Just("[[plane]]\nnormal = [0, 1, 0]\npoint = [0, -1, 0]\n".to_string()),
    ];
    (shape, transform, 0..3usize).prop_map(|(shape, transform, material)| {
        format!("{shape}{transform}material = \"m{material}\"\n")
    })
}

fn scene() -> impl Strategy<Value = String> {
    let ior = prop::sample::select(vec![1.0f32, 1.5, 100.0]);
    let shininess = prop::sample::select(vec![0.0f32, 1.0, 1e6]);
    // 64 is the deepest allowed, 1000 is refused. At depth 64 glass and glossy mirrors
    // would grow the ray tree as 2^depth but for adaptive depth control and splitting
    // glossy lobes once per path (tests/robustness.rs).
    let depth = prop::sample::select(vec![0u32, 1, 5, 5, 64, 64, 1000]);
    let samples = prop::sample::select(vec![1u32, 2, 64]);
    (ior, shininess, depth, samples, prop::collection::vec(object(), 1..5)).prop_map(
        |(ior, shininess, depth, samples, objects)| {
            let mut s = format!(
                "[render]\nwidth = 6\nheight = 4\nmax_depth = {depth}\n\
                 [camera]\nposition = [0, 0, 1]\nlook_at = [0, 0, -1]\n\
                 [[light]]\nposition = [2, 5, 2]\ncolor = [1, 1, 1]\n\
                 [[area_light]]\ncenter = [0, 4, -3]\nu = [1, 0, 0]\nv = [0, 0, 1]\n\
                 color = [0.5, 0.5, 0.5]\nsamples = {samples}\n\
                 [material.m0]\ndiffuse = [0.5, 0.5, 0.5]\nspecular = [0.5, 0.5, 0.5]\nshininess = {shininess:e}\n\
                 [material.m1]\ndiffuse = [0, 0, 0]\ntransmit = 1\nior = {ior}\nfresnel = true\n\
                 [material.m2]\ndiffuse = [0.1, 0.1, 0.1]\nreflect = [0.9, 0.9, 0.9]\nroughness = 0.5\nglossy_samples = 2\n"
            );
            for o in objects {
                writeln!(s, "{o}").unwrap();
            }
            s
        },
    )
}

/// Loads and renders one case; `Ok(true)` if it rendered, `Ok(false)` if it was refused.
fn check(text: &str) -> Result<bool, TestCaseError> {
    match parse_scene(text, Path::new("extreme.toml")) {
        Err(e) => {
            let message = e.to_string();
            prop_assert!(message.contains("extreme.toml"), "{message}");
            Ok(false)
        }
        Ok(scene) => {
            // Every packet width, as Embree's verify runs its NaN and Inf cases in every
            // width mode.
            let packets = Width::ALL.map(Tracer::Packet);
            for tracer in std::iter::once(Tracer::reference()).chain(packets) {
                let (fb, _) = render(&scene, tracer, Threads::new(1), &|| {}).unwrap();
                for c in &fb.pixels {
                    prop_assert!(
                        c.is_finite() && c.min_element() >= 0.0,
                        "{}: pixel {c} in\n{text}",
                        tracer.name()
                    );
                }
            }
            Ok(true)
        }
    }
}

#[test]
fn extreme_scenes_render_cleanly_or_are_refused() {
    let cases = 256;
    // A fixed seed: CI runs the same cases every time.
    let config = ProptestConfig {
        cases,
        ..ProptestConfig::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let (rendered, refused) = (AtomicU32::new(0), AtomicU32::new(0));
    let result = runner.run(&scene(), |text| {
        let counter = if check(&text)? { &rendered } else { &refused };
        counter.fetch_add(1, Ordering::Relaxed);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (rendered, refused) = (rendered.into_inner(), refused.into_inner());
    eprintln!("{cases} cases: {rendered} rendered, {refused} refused at load time");
    // Both outcomes occur, so the test exercises the renderer and the loader.
    // (A fifth render: slivers such as one 10³⁰ long and 10⁻⁶ wide are refused as
    // nearly collinear.)
    assert!(
        rendered >= cases / 5 && refused >= cases / 10,
        "{rendered} rendered, {refused} refused"
    );
}
