//! The samplers against a known answer: the exact pixel coverage of a hard, near-horizontal
//! edge, and the ray counts `--stats json` reports.

use std::path::Path;
use std::process::Command;

use raypack::math::{Rgb, Vec2};
use raypack::sampler::{Block, BlockSampler, Sampler, SamplerParams};

const W: u32 = 64;
const H: u32 = 16;

/// White below the line y = 7.3 + slope · x (in pixels, y down), black above.
fn edge(slope: f32) -> impl Fn(Vec2) -> Rgb {
    move |f: Vec2| {
        if f.y > 7.3 + slope * f.x {
            Rgb::ONE
        } else {
            Rgb::ZERO
        }
    }
}

/// The exact share of pixel (x, y) below the line, by fine integration over x.
fn coverage(slope: f32, x: u32, y: u32) -> f32 {
    let steps = 2000;
    (0..steps)
        .map(|i| {
            let t = x as f32 + (i as f32 + 0.5) / steps as f32;
            let line = 7.3 + slope * t;
            (y as f32 + 1.0 - line.max(y as f32)).clamp(0.0, 1.0)
        })
        .sum::<f32>()
        / steps as f32
}

/// RMS error of `pixels` against the exact coverage, over the whole image.
fn rms(pixels: &[Rgb], slope: f32) -> f32 {
    let sum: f32 = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .map(|(x, y)| (pixels[(y * W + x) as usize].x - coverage(slope, x, y)).powi(2))
        .sum();
    (sum / (W * H) as f32).sqrt()
}

/// RMS error of `sampler` against the exact coverage.
fn rms_error(sampler: &Sampler, slope: f32) -> f32 {
    let f = edge(slope);
    let mut s = BlockSampler::new(sampler, W, Block { y0: 0, y1: H }, 11);
    while !s.is_done() {
        let radiance: Vec<Rgb> = s.round().iter().map(|q| f(q.film)).collect();
        s.submit(radiance);
    }
    rms(&s.pixels(), slope)
}

/// RMS error of the ordered 2 × 2 grid (the cell centres, equal weights) — the grid of
/// RGSS's count, which raypack does not offer as a sampler.
fn grid2_error(slope: f32) -> f32 {
    let f = edge(slope);
    let pixels: Vec<Rgb> = (0..W * H)
        .map(|p| {
            let corner = Vec2::new((p % W) as f32, (p / W) as f32);
            [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)]
                .iter()
                .map(|&(x, y)| f(corner + Vec2::new(x, y)))
                .sum::<Rgb>()
                / 4.0
        })
        .collect();
    rms(&pixels, slope)
}

fn named(name: &str) -> Sampler {
    Sampler::from_name(name, SamplerParams::default()).unwrap()
}

/// Near-horizontal edges (slopes 1:50 and 1:20), where sample rows matter most.
const NEAR_HORIZONTAL: [f32; 2] = [0.02, 0.05];

#[test]
fn single_is_the_worst_sampler() {
    for slope in NEAR_HORIZONTAL {
        let single = rms_error(&named("single"), slope);
        for name in Sampler::NAMES.iter().filter(|&&n| n != "single") {
            assert!(
                rms_error(&named(name), slope) < single,
                "{name} at slope {slope}"
            );
        }
    }
}

#[test]
fn rotated_and_rook_patterns_beat_grids_on_near_horizontal_edges() {
    // A near-horizontal edge crosses a pixel at one height; a pattern resolves it in as
    // many steps as it has distinct sample rows. 8 rooks has 8 rows where the checker of
    // the 4×4 grid (equal count) and the full 4×4 grid (twice the count) have 4; RGSS has
    // 4 rows where the ordered 2×2 grid of equal count has 2. Measured RMS errors at slope
    // 1:50 — rooks8 0.0095, grid4 0.0164, checker4 0.0159, rgss 0.0182; at 1:20 the same
    // order. (At steeper slopes the grids catch up: at 1:5, grid4 0.0070 beats rooks8
    // 0.0160; RGSS does not beat the 16-sample grid at any slope.)
    for slope in NEAR_HORIZONTAL {
        let e = |name| rms_error(&named(name), slope);
        assert!(e("rooks8") < e("checker4"), "slope {slope}");
        assert!(e("rooks8") < e("grid4"), "slope {slope}");
        assert!(
            e("rgss") < grid2_error(slope),
            "slope {slope}: {} vs {}",
            e("rgss"),
            grid2_error(slope)
        );
    }
}

#[test]
fn adaptive_refinement_converges_to_grid4_quality_or_better() {
    let slope = 0.05;
    let at = |depth| {
        rms_error(
            &Sampler::Adaptive {
                threshold: 0.1,
                depth,
            },
            slope,
        )
    };
    assert!(
        at(1) > at(2) && at(2) > at(3),
        "{} {} {}",
        at(1),
        at(2),
        at(3)
    );
    assert!(at(3) < rms_error(&named("grid4"), slope));
}

/// `raypack render` of scene 3 at `w × h` with `args`, its `--stats json`.
fn stats(w: u32, h: u32, args: &[&str]) -> serde_json::Value {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/scene3.toml");
    let dir = std::env::temp_dir().join(format!("raypack-samplers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_raypack"))
        .current_dir(&dir)
        .arg("render")
        .arg(&scene)
        .args([
            "--width",
            &w.to_string(),
            "--height",
            &h.to_string(),
            "--stats",
            "json",
        ])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn quincunx_shoots_corners_once_and_stats_say_so() {
    let v = stats(40, 30, &["--sampler", "quincunx"]);
    assert_eq!(v["samples"], 41 * 31 + 40 * 30);
    assert_eq!(v["rays"]["primary"], 41 * 31 + 40 * 30);
    // Adaptive shoots the quincunx lattice and refines from there.
    let v = stats(
        40,
        30,
        &[
            "--sampler",
            "adaptive",
            "--threshold",
            "0.1",
            "--refine-depth",
            "2",
        ],
    );
    assert!(v["samples"].as_u64().unwrap() > 41 * 31 + 40 * 30);
    assert_eq!(v["sampler"], "adaptive");
}

#[test]
fn the_same_seed_gives_the_same_image_whatever_the_thread_count() {
    use raypack::render::{Threads, Tracer, render};
    let mut scene = raypack::scene::load_scene(Path::new("scenes/scene3.toml")).unwrap();
    scene.settings.width = 48;
    scene.settings.height = 36;
    for name in ["jitter4", "random", "adaptive", "statistical", "quincunx"] {
        scene.settings.sampler = named(name);
        let one = render(&scene, Tracer::reference(), Threads::new(1), &|| {})
            .unwrap()
            .0;
        let two = render(&scene, Tracer::reference(), Threads::new(2), &|| {})
            .unwrap()
            .0;
        assert_eq!(one, two, "{name}");
        scene.settings.seed = 5;
        let reseeded = render(&scene, Tracer::reference(), Threads::new(2), &|| {})
            .unwrap()
            .0;
        scene.settings.seed = 0;
        if matches!(name, "jitter4" | "random" | "statistical") {
            assert_ne!(one, reseeded, "{name} moves with the seed");
        }
    }
}

#[test]
fn every_sampler_renders_every_scene() {
    use raypack::render::{Threads, Tracer, render};
    for k in 1..=5 {
        let path = format!("scenes/scene{k}.toml");
        let mut scene = raypack::scene::load_scene(Path::new(&path)).unwrap();
        scene.settings.width = 16;
        scene.settings.height = 12;
        for name in Sampler::NAMES {
            scene.settings.sampler = named(name);
            let (fb, counts) =
                render(&scene, Tracer::reference(), Threads::new(0), &|| {}).unwrap();
            assert!(counts.primary >= 16 * 12, "{path} {name}");
            for c in &fb.pixels {
                assert!(
                    c.is_finite() && c.min_element() >= 0.0,
                    "{path} {name}: {c}"
                );
            }
        }
    }
}
