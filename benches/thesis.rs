//! The thesis's figures as criterion benchmarks (SPEC.md §6), and what it could not show:
//!
//! - `per_scene`: each shipped scene at 640×480, one sample per pixel, under the reference
//!   tracer and the packet tracer at its default width (figure B);
//! - `per_sampler`: scene 3 under every sampler, both tracers (figure A's rows);
//! - `unroll_vs_loop`: scene 3, `single`: the reference tracer over this build's vector
//!   arithmetic (`reference/glam` by default; `reference/looped` and
//!   `reference/unrolled` from the builds with the features `vector-looped` and
//!   `vector-unrolled`, which `reports/build-variants.sh` makes), and the packet tracer
//!   at W = 1, 4, 8, 16 (figure A's builds, in today's terms);
//! - `threads`: scene 3 on 1 and 2 threads (and every core the machine has), pinned and
//!   not.
//!
//! One thread unless the group is about threads. Throughput is rays: camera, shadow,
//! reflection and refraction rays of one render, counted for each tracer. Sample
//! counts and times are set so that `cargo bench` as a whole stays well under 15 minutes
//! on a 2-core machine; `reports/README.md` (from `raypack report`) turns the results into
//! tables and charts.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{
    BenchmarkGroup, BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group,
    criterion_main,
};

use raypack::math::VECTOR_MATH;
use raypack::packet::Width;
use raypack::render::{Threads, Tracer, render};
use raypack::sampler::{Sampler, SamplerParams};
use raypack::scene::{Scene, load_scene};

/// A shipped scene at 640×480, `single`.
fn scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"));
    let mut scene = load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.settings.width = 640;
    scene.settings.height = 480;
    scene.settings.sampler = Sampler::Single;
    scene
}

/// The rays one render of `scene` by `tracer` shoots. Counted for each tracer: the two
/// agree to within 1/255, and under `adaptive` and `statistical`, whose refinement
/// follows the colours, that can change how many samples a pixel takes.
fn rays(scene: &Scene, tracer: Tracer) -> u64 {
    let (_, counts) = render(scene, tracer, Threads::new(0), &|| {}).unwrap();
    counts.total()
}

fn render_once(scene: &Scene, tracer: Tracer, threads: Threads) {
    black_box(render(black_box(scene), tracer, threads, &|| {}).unwrap());
}

/// Few samples, short windows, and flat sampling (every sample the same number of
/// iterations, rather than criterion's 1, 2, …, 10 of linear sampling, which costs 55
/// renders for ten samples): each iteration is a whole render.
fn configure(group: &mut BenchmarkGroup<WallTime>, seconds: u64) {
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(seconds));
}

fn per_scene(c: &mut Criterion) {
    let mut group = c.benchmark_group("per_scene");
    configure(&mut group, 3);
    for name in ["scene1", "scene2", "scene3", "scene4", "scene5"] {
        let scene = scene(name);
        for tracer in [Tracer::reference(), Tracer::packet()] {
            group.throughput(Throughput::Elements(rays(&scene, tracer)));
            group.bench_with_input(BenchmarkId::new(tracer.name(), name), &scene, |b, s| {
                b.iter(|| render_once(s, tracer, Threads::new(1)))
            });
        }
    }
    group.finish();
}

fn per_sampler(c: &mut Criterion) {
    let mut group = c.benchmark_group("per_sampler");
    configure(&mut group, 3);
    let mut scene = scene("scene3");
    for name in Sampler::NAMES {
        scene.settings.sampler = Sampler::from_name(name, SamplerParams::default()).unwrap();
        for tracer in [Tracer::reference(), Tracer::packet()] {
            group.throughput(Throughput::Elements(rays(&scene, tracer)));
            group.bench_with_input(BenchmarkId::new(tracer.name(), name), &scene, |b, s| {
                b.iter(|| render_once(s, tracer, Threads::new(1)))
            });
        }
    }
    group.finish();
}

fn unroll_vs_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("unroll_vs_loop");
    configure(&mut group, 3);
    let scene = scene("scene3");
    group.throughput(Throughput::Elements(rays(&scene, Tracer::Reference)));
    let id = BenchmarkId::new("reference", VECTOR_MATH);
    group.bench_with_input(id, &scene, |b, s| {
        b.iter(|| render_once(s, Tracer::Reference, Threads::new(1)))
    });
    // Every width shoots the same rays (the same image bit for bit).
    group.throughput(Throughput::Elements(rays(&scene, Tracer::packet())));
    for width in Width::ALL {
        let id = BenchmarkId::new("packet", width.lanes());
        group.bench_with_input(id, &scene, |b, s| {
            b.iter(|| render_once(s, Tracer::Packet(width), Threads::new(1)))
        });
    }
    group.finish();
}

fn threads(c: &mut Criterion) {
    let mut group = c.benchmark_group("threads");
    configure(&mut group, 3);
    let scene = scene("scene3");
    group.throughput(Throughput::Elements(rays(&scene, Tracer::packet())));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut counts = vec![1, 2];
    if cores > 2 {
        counts.push(cores);
    }
    for count in counts {
        for pin in [false, true] {
            let threads = Threads {
                pin,
                ..Threads::new(count)
            };
            let name = if pin { "pinned" } else { "unpinned" };
            group.bench_with_input(BenchmarkId::new(name, count), &scene, |b, s| {
                b.iter(|| render_once(s, Tracer::packet(), threads))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, per_scene, per_sampler, unroll_vs_loop, threads);
criterion_main!(benches);
