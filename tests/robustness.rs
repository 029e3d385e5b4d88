//! Numerical robustness: a scene far from the origin renders like the same scene at the
//! origin (no shadow acne from self-intersection, no light leaking through), and rays
//! aimed exactly at the shared edges and vertices of a closed mesh never pass between its
//! triangles. And bounded ray trees: adaptive depth control ends paths whose attenuation
//! falls below the bailout, a glossy path splits at its first glossy bounce only, and
//! glass between mirrors, which splits at every crossing, grows with the depth
//! polynomially, not as 2^depth.

use std::path::Path;

use wide::{f32x4, f32x8, f32x16};

use raypack::geometry::Triangle;
use raypack::math::lanes::{Lanes, Rays, V3};
use raypack::math::{Mat4, Ray, Vec3, from_glam, luminance, to_glam};
use raypack::reference;
use raypack::render::{Framebuffer, Threads, Tracer, render};
use raypack::scene::{Objects, Scene, load_scene};
use raypack::soa::Soa;

fn scene3(width: u32, height: u32) -> Scene {
    let mut scene = load_scene(Path::new("scenes/scene3.toml")).unwrap();
    scene.settings.width = width;
    scene.settings.height = height;
    scene
}

/// `scene` moved by `offset`: camera, lights and every object.
fn translated(mut scene: Scene, offset: Vec3) -> Scene {
    scene.camera.position += offset;
    for light in &mut scene.lights {
        light.position += offset;
    }
    for light in &mut scene.area_lights {
        light.center += offset;
    }
    let o = &mut scene.objects;
    assert!(
        o.boxes.is_empty() && o.cylinders.is_empty() && o.triangles.is_empty(),
        "scene 3 holds spheres and a plane"
    );
    for s in &mut o.spheres {
        assert!(s.transform.is_none());
        s.shape.center += offset;
    }
    for p in &mut o.planes {
        assert!(p.transform.is_none());
        p.shape.d -= p.shape.normal.dot(offset);
    }
    scene
}

/// The share of pixels darker than `threshold` in luminance: shadow, and any acne.
fn dark_fraction(fb: &Framebuffer, threshold: f32) -> f64 {
    let dark = fb
        .pixels
        .iter()
        .filter(|&&c| luminance(c) < threshold)
        .count();
    dark as f64 / fb.pixels.len() as f64
}

#[test]
fn scene3_ten_thousand_units_away_keeps_its_shadows() {
    let near = scene3(160, 120);
    let far = translated(near.clone(), Vec3::new(1e4, 1e4, -1e4));
    for tracer in [Tracer::reference(), Tracer::packet()] {
        let a = render(&near, tracer, Threads::new(0), &|| {}).unwrap().0;
        let b = render(&far, tracer, Threads::new(0), &|| {}).unwrap().0;
        // Shadowed pixels: scene 3's shadows on the floor are darker than 0.1 (ambient and
        // the other light); acne would add dark speckles to the lit floor, leaks would
        // lighten the shadows.
        let (fa, fb) = (dark_fraction(&a, 0.1), dark_fraction(&b, 0.1));
        assert!(fa > 0.05, "the original has shadows ({fa})");
        assert!(
            (fa - fb).abs() < 0.005,
            "{}: {fa:.4} of pixels shadowed at the origin, {fb:.4} far away",
            tracer.name()
        );
    }
}

/// A closed mesh: its triangles, vertices, edges (as vertex pairs) and centre.
struct Mesh {
    triangles: Vec<raypack::scene::Object<Triangle>>,
    vertices: Vec<Vec3>,
    edges: Vec<(usize, usize)>,
    centre: Vec3,
}

/// A closed icosahedron, scaled, rotated and moved off the origin so its coordinates are
/// not round numbers.
fn icosahedron() -> Mesh {
    let phi = (1.0 + 5f32.sqrt()) / 2.0;
    let mut unit = Vec::new();
    for a in [-1.0, 1.0] {
        for b in [-phi, phi] {
            unit.push(Vec3::new(0.0, a, b));
            unit.push(Vec3::new(a, b, 0.0));
            unit.push(Vec3::new(b, 0.0, a));
        }
    }
    let place = Mat4::from_translation(glam::Vec3::new(3.7, -1.3, -12.1))
        * Mat4::from_axis_angle(glam::Vec3::new(0.3, 0.9, -0.2).normalize(), 0.77)
        * Mat4::from_scale(glam::Vec3::splat(1.7));
    let vertices: Vec<Vec3> = unit
        .iter()
        .map(|&v| from_glam(place.transform_point3(to_glam(v))))
        .collect();
    let adjacent = |i: usize, j: usize| ((unit[i] - unit[j]).length() - 2.0).abs() < 1e-3;
    let mut edges = Vec::new();
    let mut objects = Vec::new();
    for i in 0..12 {
        for j in i + 1..12 {
            if !adjacent(i, j) {
                continue;
            }
            edges.push((i, j));
            for k in j + 1..12 {
                if adjacent(i, k) && adjacent(j, k) {
                    objects.push(raypack::scene::Object {
                        shape: Triangle::new(vertices[i], vertices[j], vertices[k]),
                        transform: None,
                        material: 0,
                        id: objects.len() as u32,
                    });
                }
            }
        }
    }
    assert_eq!((objects.len(), edges.len()), (20, 30));
    Mesh {
        triangles: objects,
        vertices,
        edges,
        centre: from_glam(place.transform_point3(glam::Vec3::ZERO)),
    }
}

#[test]
fn rays_through_shared_edges_and_vertices_never_slip_through() {
    let Mesh {
        triangles,
        vertices,
        edges,
        centre,
    } = icosahedron();
    let objects = Objects {
        triangles,
        ..Objects::default()
    };
    let soa = Soa::new(&objects);
    let mut targets = vertices.clone();
    targets.extend(
        edges
            .iter()
            .map(|&(i, j)| 0.5 * (vertices[i] + vertices[j])),
    );
    targets.extend(
        edges
            .iter()
            .map(|&(i, j)| 0.3 * vertices[i] + 0.7 * vertices[j]),
    );
    let mut rays = Vec::new();
    for &p in &targets {
        let out = (p - centre).normalize();
        let (s, t) = raypack::math::sampling::orthonormal_basis(out);
        // From outside, straight in and at slants, and from the centre straight out.
        for (a, b) in [(0.0, 0.0), (0.7, 0.0), (0.0, -0.9), (-0.5, 0.4), (0.3, 0.3)] {
            let origin = p + 6.0 * (out + a * s + b * t);
            rays.push(Ray::new(origin, (p - origin).normalize()));
        }
        rays.push(Ray::new(centre, out));
    }
    // Whether `ray`, in every lane of a packet of `L`, misses in some lane.
    fn slips<L: Lanes>(soa: &Soa, ray: &Ray) -> bool {
        let closest = soa.closest(&Rays::<V3<L>>::from_ray(ray), L::splat(f32::INFINITY));
        let mut t = [0.0; 16];
        closest.t.store(&mut t);
        t[..L::WIDTH].contains(&f32::INFINITY)
    }
    // The reference tracer, and the packet tracer at every width (as Embree's verify
    // runs its watertightness cases in every width mode).
    let mut misses = [0; 5];
    for ray in &rays {
        misses[0] += reference::closest_hit(&objects, ray).is_none() as usize;
        misses[1] += slips::<f32>(&soa, ray) as usize;
        misses[2] += slips::<f32x4>(&soa, ray) as usize;
        misses[3] += slips::<f32x8>(&soa, ray) as usize;
        misses[4] += slips::<f32x16>(&soa, ray) as usize;
    }
    assert_eq!(
        misses,
        [0; 5],
        "rays of {} that slipped through: reference, W = 1, 4, 8, 16",
        rays.len()
    );
}

// ---------------------------------------------------------------------------------------
// Bounded ray trees

/// Two parallel infinite mirrors of reflectance `reflect` with the camera between them,
/// looking along +x, at depth 64: every ray bounces between them until adaptive depth
/// control or the depth limit ends it.
fn facing_mirrors(reflect: f32, roughness: f32, glossy_samples: u32) -> Scene {
    let src = format!(
        "[render]\nwidth = 8\nheight = 6\nmax_depth = 64\n\
         [camera]\nposition = [0, 0, 0]\nlook_at = [1, 0.1, 0]\nfov = 40\n\
         [[light]]\nposition = [0, 5, 0]\ncolor = [1, 1, 1]\n\
         [material.mirror]\ndiffuse = 0\nreflect = {reflect}\nroughness = {roughness}\n\
         glossy_samples = {glossy_samples}\n\
         [[plane]]\nnormal = [1, 0, 0]\npoint = [-2, 0, 0]\nmaterial = \"mirror\"\n\
         [[plane]]\nnormal = [-1, 0, 0]\npoint = [2, 0, 0]\nmaterial = \"mirror\"\n"
    );
    raypack::scene::parse_scene(&src, Path::new("mirrors.toml")).unwrap()
}

/// The reflection rays per pixel under both tracers (which must agree).
fn reflections_per_pixel(scene: &Scene) -> u64 {
    let [a, b] = [Tracer::reference(), Tracer::packet()].map(|t| {
        render(scene, t, Threads::new(1), &|| {})
            .unwrap()
            .1
            .reflection
    });
    assert_eq!(a, b, "the tracers spawn the same rays");
    let pixels = (scene.settings.width * scene.settings.height) as u64;
    assert_eq!(a % pixels, 0, "{a} rays over {pixels} pixels");
    a / pixels
}

#[test]
fn adaptive_depth_control_ends_paths_whose_attenuation_falls_below_the_bailout() {
    // 0.5⁷ = 1/128 ≥ 1/255 > 0.5⁸: seven bounces, though the depth limit allows 64.
    assert_eq!(reflections_per_pixel(&facing_mirrors(0.5, 0.0, 1)), 7);
    // A perfect mirror is never attenuated: the depth limit ends the path.
    assert_eq!(reflections_per_pixel(&facing_mirrors(1.0, 0.0, 1)), 64);
    // The bailout is the scene's to set.
    let mut scene = facing_mirrors(0.5, 0.0, 1);
    scene.settings.bailout = 0.1; // 0.5³ ≥ 0.1 > 0.5⁴
    assert_eq!(reflections_per_pixel(&scene), 3);
}

#[test]
fn glossy_mirrors_facing_each_other_split_once_not_at_every_bounce() {
    // Two lobe samples at the first bounce, then each goes on alone: 0.9⁵² ≥ 1/255 >
    // 0.9⁵³, so 2 × 52 rays a pixel, where splitting at every bounce would make 2⁵³.
    assert_eq!(reflections_per_pixel(&facing_mirrors(0.9, 0.5, 2)), 2 * 52);
}

/// A Fresnel glass slab between two perfect mirrors, the camera between them looking at
/// the slab: every crossing splits a path in two, so without adaptive depth control the
/// tree would grow as 2^depth. The secondary rays per pixel (both tracers agree) at
/// depths 32 and 64.
fn glass_between_mirrors() -> [f64; 2] {
    let src = "[render]\nwidth = 8\nheight = 6\nmax_depth = 64\n\
         [camera]\nposition = [0, 0, 0]\nlook_at = [1, 0.1, 0]\nfov = 40\n\
         [[light]]\nposition = [0, 5, 0]\n\
         [material.mirror]\ndiffuse = 0\nreflect = 1\n\
         [material.glass]\ntransmit = 1\nior = 1.5\nfresnel = true\n\
         [[plane]]\nnormal = [1, 0, 0]\npoint = [-2, 0, 0]\nmaterial = \"mirror\"\n\
         [[plane]]\nnormal = [-1, 0, 0]\npoint = [2, 0, 0]\nmaterial = \"mirror\"\n\
         [[box]]\ncenter = [1, 0, 0]\nsize = [0.5, 10, 10]\nmaterial = \"glass\"\n";
    let mut scene = raypack::scene::parse_scene(src, Path::new("glass.toml")).unwrap();
    [32, 64].map(|depth| {
        scene.settings.max_depth = depth;
        let [a, b] = [Tracer::reference(), Tracer::packet()].map(|t| {
            let counts = render(&scene, t, Threads::new(1), &|| {}).unwrap().1;
            counts.reflection + counts.refraction
        });
        assert_eq!(a, b, "depth {depth}: the tracers spawn the same rays");
        a as f64 / 48.0
    })
}

#[test]
fn glass_between_mirrors_grows_with_the_depth_polynomially() {
    // Near normal incidence the glass reflects 4 %: 0.04² is below the bailout, so a
    // path survives at most one of the weak reflections. Its paths are then the strong
    // one and one per crossing, each at most `depth` long: at most the square of the
    // depth, 4× from depth 32 to 64, where 2^depth would be 2³²× (measured: 303 and 742
    // secondary rays per pixel).
    let [d32, d64] = glass_between_mirrors();
    assert!(d32 > 64.0, "paths split: {d32} rays a pixel at depth 32");
    assert!(d64 > d32 && d64 <= 4.0 * d32, "{d32} → {d64} rays a pixel");
}
