//! The `kernels` group: each intersector alone, as the packet tracer runs it — packets of
//! W = 1, 4, 8 and 16 rays against a structure-of-arrays buffer of 64 primitives of one
//! kind, all in cache, through [`Soa::closest`] (the traversal loop of the intersection
//! pass). Throughput is ray–primitive tests. The rays are a 32 × 32 pinhole camera's
//! looking at an 8 × 8 grid of primitives that fills the view, so most packets hit
//! something and miss most primitives — as in a frame.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use wide::{f32x4, f32x8, f32x16};

use raypack::geometry::{Cuboid, Cylinder, Plane, Sphere, Triangle};
use raypack::math::lanes::{Lanes, Rays, V3};
use raypack::math::{Mat4, Transform, Vec3, to_glam};
use raypack::scene::{Object, Objects};
use raypack::soa::Soa;

const GRID: usize = 8;
const RAYS: usize = 32 * 32;

fn placed<S>(shape: S, transform: Option<Transform>) -> Object<S> {
    Object {
        shape,
        transform,
        material: 0,
        id: 0,
    }
}

/// The centres of an 8 × 8 grid in the plane z = −10, 2 m apart.
fn grid() -> impl Iterator<Item = Vec3> {
    (0..GRID * GRID).map(|i| {
        let (x, y) = ((i % GRID) as f32, (i / GRID) as f32);
        Vec3::new(2.0 * x - 7.0, 2.0 * y - 7.0, -10.0)
    })
}

fn objects(kind: &str) -> Objects {
    let mut o = Objects::default();
    match kind {
        "sphere" => {
            o.spheres = grid()
                .map(|c| {
                    placed(
                        Sphere {
                            center: c,
                            radius: 0.8,
                        },
                        None,
                    )
                })
                .collect()
        }
        "plane" => {
            o.planes = grid()
                .map(|c| placed(Plane::new(Vec3::new(0.1 * c.x, 0.1 * c.y, 1.0), c), None))
                .collect()
        }
        "box" => {
            o.boxes = grid()
                .map(|c| placed(Cuboid::from_center_size(c, Vec3::splat(1.4)), None))
                .collect()
        }
        "rotated_box" => {
            o.boxes = grid()
                .map(|c| {
                    let m = Mat4::from_translation(to_glam(c)) * Mat4::from_rotation_y(0.6);
                    let unit = Cuboid::from_center_size(Vec3::ZERO, Vec3::splat(1.4));
                    placed(unit, Transform::from_matrix(m))
                })
                .collect()
        }
        "cylinder" => {
            o.cylinders = grid()
                .map(|c| {
                    let cyl = Cylinder {
                        center: c,
                        radius: 0.7,
                        half_height: 0.7,
                        open: false,
                    };
                    placed(cyl, None)
                })
                .collect()
        }
        "triangle" => {
            o.triangles = grid()
                .map(|c| {
                    let t = Triangle::new(
                        c + Vec3::new(-0.9, -0.9, 0.0),
                        c + Vec3::new(0.9, -0.9, 0.0),
                        c + Vec3::new(0.0, 0.9, 0.0),
                    );
                    placed(t, None)
                })
                .collect()
        }
        _ => unreachable!(),
    }
    o
}

/// Camera rays from the origin through a 32 × 32 grid over the primitives, as arrays.
fn rays() -> [Vec<f32>; 6] {
    let mut a: [Vec<f32>; 6] = Default::default();
    for i in 0..RAYS {
        let (x, y) = ((i % 32) as f32 + 0.5, (i / 32) as f32 + 0.5);
        let d = Vec3::new((x / 32.0 - 0.5) * 1.7, (y / 32.0 - 0.5) * 1.7, -1.0).normalize();
        for (k, v) in [0.0, 0.0, 0.0, d.x, d.y, d.z].into_iter().enumerate() {
            a[k].push(v);
        }
    }
    a
}

/// Every ray against every primitive, W at a time; returns the sum of the nearest t of
/// each packet's lanes. Each packet's whole hit, its ids too, goes through `black_box`,
/// as the intersection pass stores it, so that no part of the kernel is optimised away.
fn run<L: Lanes>(soa: &Soa, rays: &[Vec<f32>; 6]) -> f32 {
    let mut sum = L::splat(0.0);
    for start in (0..RAYS).step_by(L::WIDTH) {
        let load = |k: usize| L::load(&rays[k][start..]);
        let packet = Rays {
            origin: V3::new(load(0), load(1), load(2)),
            dir: V3::new(load(3), load(4), load(5)),
        };
        let hit = black_box(soa.closest(&packet, L::splat(1e9)));
        sum = sum + hit.t;
    }
    let mut out = [0.0; 16];
    sum.store(&mut out);
    out.iter().sum()
}

fn kernels(c: &mut Criterion) {
    let mut group = c.benchmark_group("kernels");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300));
    let rays = rays();
    for kind in [
        "sphere",
        "plane",
        "box",
        "rotated_box",
        "cylinder",
        "triangle",
    ] {
        let soa = Soa::new(&objects(kind));
        group.throughput(Throughput::Elements((RAYS * GRID * GRID) as u64));
        let id = |w: usize| BenchmarkId::new(kind, w);
        group.bench_with_input(id(1), &soa, |b, s| {
            b.iter(|| run::<f32>(s, black_box(&rays)))
        });
        group.bench_with_input(id(4), &soa, |b, s| {
            b.iter(|| run::<f32x4>(s, black_box(&rays)))
        });
        group.bench_with_input(id(8), &soa, |b, s| {
            b.iter(|| run::<f32x8>(s, black_box(&rays)))
        });
        group.bench_with_input(id(16), &soa, |b, s| {
            b.iter(|| run::<f32x16>(s, black_box(&rays)))
        });
    }
    group.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
