//! The thesis's figures as criterion benchmarks (SPEC.md §6):
//! - `per_scene`: each shipped scene at 640×480, one sample per pixel (figure B);
//! - `per_sampler`: scene 3 under each sampler (figure A).
//!
//! One thread, so the figures compare with the thesis's single-core timings; thread
//! scaling is a separate study. Throughput is counted in pixels.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

use raypack::render::{Threads, Tracer, render};
use raypack::sampler::{Sampler, SamplerParams};
use raypack::scene::{Scene, load_scene};

fn scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    load_scene(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn shipped_scenes() -> Vec<(String, Scene)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("scenes/ exists")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("scene") && n.ends_with(".toml"))
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|n| (n.trim_end_matches(".toml").to_string(), scene(&n)))
        .collect()
}

fn render_once(scene: &Scene) {
    let (fb, counts) =
        render(black_box(scene), Tracer::Reference, Threads::new(1), &|| {}).unwrap();
    black_box((fb, counts));
}

fn per_scene(c: &mut Criterion) {
    let mut group = c.benchmark_group("per_scene");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5));
    for (name, mut scene) in shipped_scenes() {
        scene.settings.width = 640;
        scene.settings.height = 480;
        scene.settings.sampler = Sampler::Single;
        group.throughput(Throughput::Elements(640 * 480));
        group.bench_with_input(BenchmarkId::new("reference", &name), &scene, |b, s| {
            b.iter(|| render_once(s))
        });
    }
    group.finish();
}

fn per_sampler(c: &mut Criterion) {
    let mut group = c.benchmark_group("per_sampler");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5));
    let mut scene = scene("scene3.toml");
    scene.settings.width = 640;
    scene.settings.height = 480;
    group.throughput(Throughput::Elements(640 * 480));
    for name in Sampler::NAMES {
        scene.settings.sampler = Sampler::from_name(name, SamplerParams::default()).unwrap();
        group.bench_with_input(BenchmarkId::new("reference", name), &scene, |b, s| {
            b.iter(|| render_once(s))
        });
    }
    group.finish();
}

criterion_group!(benches, per_scene, per_sampler);
criterion_main!(benches);
