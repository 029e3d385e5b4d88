//! Image tests on small renders of the shipped scenes and on analytic scenes whose
//! radiance is known in closed form (pbrt's `integrators_test.cpp` in spirit).

use std::path::Path;

use raypack::math::{Rgb, Vec3};
use raypack::packet::Width;
use raypack::render::{Framebuffer, Threads, Tracer, render};
use raypack::scene::{Scene, load_scene, parse_scene};

fn small(path: &str, width: u32, height: u32) -> Scene {
    let mut scene = load_scene(Path::new(path)).unwrap();
    scene.settings.width = width;
    scene.settings.height = height;
    scene
}

fn render_reference(scene: &Scene) -> Framebuffer {
    render(scene, Tracer::reference(), Threads::new(0), &|| {})
        .unwrap()
        .0
}

/// The pixel whose centre sees the world point `p`.
fn pixel_of(scene: &Scene, fb: &Framebuffer, p: Vec3) -> Rgb {
    let film = scene.camera.project(p, fb.width, fb.height).unwrap();
    assert!(
        film.x >= 0.0 && film.y >= 0.0 && film.x < fb.width as f32 && film.y < fb.height as f32,
        "{p} is outside the image (film point {film})"
    );
    fb.pixel(film.x as u32, film.y as u32)
}

fn luminance(c: Rgb) -> f32 {
    raypack::math::luminance(c)
}

#[test]
fn scene3_background_pixel_is_the_background_colour() {
    let scene = small("scenes/scene3.toml", 160, 120);
    let fb = render_reference(&scene);
    // The top corners look at the sky above the horizon.
    assert_eq!(fb.pixel(0, 0), Rgb::new(0.55, 0.7, 0.9));
    assert_eq!(fb.pixel(159, 0), Rgb::new(0.55, 0.7, 0.9));
}

#[test]
fn scene3_pixel_through_the_red_glass_is_red_dominant() {
    let scene = small("scenes/scene3.toml", 160, 120);
    let fb = render_reference(&scene);
    // Below the centre, clear of the highlight: through the glass onto the floor.
    let c = pixel_of(&scene, &fb, Vec3::new(-0.8, 0.6, 1.5));
    assert!(c.x > 2.0 * c.y && c.x > 2.0 * c.z, "{c}");
}

/// The spheres of scene 3 (centre, radius), for visibility checks done here by plain
/// geometry, independently of the tracer.
const SCENE3_SPHERES: [([f32; 3], f32); 3] = [
    ([-0.8, 1.0, 0.5], 1.0),
    ([-0.2, 1.3, -2.5], 1.3),
    ([1.7, 0.6, 1.2], 0.6),
];

/// The smallest clearance (distance to the surface, negative inside) of the segment
/// a → b from scene 3's spheres.
fn clearance(a: Vec3, b: Vec3) -> f32 {
    SCENE3_SPHERES
        .iter()
        .map(|&(c, r)| {
            let c = Vec3::from(c);
            let d = b - a;
            let t = ((c - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
            (a + t * d - c).length() - r
        })
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn scene3_shadowed_floor_is_darker_than_lit_floor() {
    let scene = small("scenes/scene3.toml", 320, 240);
    let fb = render_reference(&scene);
    let eye = Vec3::new(0.0, 1.6, 6.0);
    let (main, fill) = (Vec3::new(-5.0, 8.0, 7.0), Vec3::new(6.0, 5.0, 4.0));
    // Floor points of the light checker colour that the camera sees clearly: one deep in
    // a shadow of the main light (and lit by the fill light), one lit by both.
    let mut shadowed = None;
    let mut lit = None;
    for i in 0..200 {
        for k in 0..200 {
            let p = Vec3::new(
                -4.0 + 0.04 * i as f32 + 0.01,
                0.0,
                -4.0 + 0.05 * k as f32 + 0.01,
            );
            let light_colour = (p.x.floor() + p.z.floor()).rem_euclid(2.0) == 0.0;
            let cell = (p.x.fract().abs() - 0.5)
                .abs()
                .max((p.z.fract().abs() - 0.5).abs());
            let in_view = scene
                .camera
                .project(p, fb.width, fb.height)
                .is_some_and(|f| {
                    f.x > 2.0
                        && f.y > 2.0
                        && f.x < fb.width as f32 - 2.0
                        && f.y < fb.height as f32 - 2.0
                });
            if !light_colour || cell > 0.4 || !in_view || clearance(eye, p) < 0.1 {
                continue;
            }
            if clearance(p, main) < -0.1 && clearance(p, fill) > 0.1 {
                shadowed.get_or_insert(p);
            }
            if clearance(p, main) > 0.1 && clearance(p, fill) > 0.1 {
                lit.get_or_insert(p);
            }
        }
    }
    let (shadowed, lit) = (
        shadowed.expect("a visible shadow"),
        lit.expect("a visible lit point"),
    );
    let (s, l) = (pixel_of(&scene, &fb, shadowed), pixel_of(&scene, &fb, lit));
    // The main light gives the floor more than the fill light and ambient together.
    assert!(
        luminance(s) < 0.7 * luminance(l),
        "shadow {s} at {shadowed}, lit {l} at {lit}"
    );
}

#[test]
fn the_five_scenes_hold_what_scenes_md_lists() {
    use raypack::background::Background;
    let counts = |path: &str| {
        let s = load_scene(Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
        let o = &s.objects;
        let probe = matches!(s.background, Background::Probe { .. });
        (
            [
                o.spheres.len(),
                o.planes.len(),
                o.boxes.len(),
                o.cylinders.len(),
                o.triangles.len(),
            ],
            [s.lights.len(), s.area_lights.len()],
            probe,
        )
    };
    // (spheres, planes, boxes, cylinders, triangles), (point lights, area lights), probe
    assert_eq!(
        counts("scenes/scene1.toml"),
        ([13, 0, 0, 0, 0], [1, 0], true)
    );
    assert_eq!(
        counts("scenes/scene2.toml"),
        ([2, 1, 0, 0, 0], [1, 0], true)
    );
    assert_eq!(
        counts("scenes/scene3.toml"),
        ([3, 1, 0, 0, 0], [2, 0], false)
    );
    assert_eq!(
        counts("scenes/scene4.toml"),
        ([7, 1, 0, 0, 0], [2, 0], false)
    );
    // Table top + 2 chairs × (seat, 4 legs, back); 4 table legs; the icosahedron.
    assert_eq!(
        counts("scenes/scene5.toml"),
        ([0, 1, 13, 4, 20], [1, 1], false)
    );
}

/// Scene 3, the benchmark scene, holds every number SCENES.md gives it; every scene has
/// its tone map (Reinhard at exposure 1 for the HDR scenes 1 and 2, else a clamp).
#[test]
fn scene3_holds_scenes_md_numbers_and_every_scene_its_tone_map() {
    use raypack::background::Background;
    use raypack::camera::{Camera, Projection};
    use raypack::scene::ToneMap;
    use raypack::texture::Texture;
    for (n, tone_map) in [1, 2, 3, 4, 5].map(|n| {
        let s = load_scene(Path::new(&format!("scenes/scene{n}.toml"))).unwrap();
        (n, s.settings.tone_map)
    }) {
        let hdr = n <= 2;
        let expected = match hdr {
            true => ToneMap::Reinhard { exposure: 1.0 },
            false => ToneMap::Clamp { exposure: 1.0 },
        };
        assert_eq!(tone_map, expected, "scene {n}");
    }
    let s = load_scene(Path::new("scenes/scene3.toml")).unwrap();
    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let camera = Camera::look_at(
        Projection::perspective(50.0),
        v(0.0, 1.6, 6.0),
        v(0.0, 0.9, 0.0),
        Vec3::Y,
    );
    // A pinhole (its focus distance, the distance to look_at, matters only with a lens).
    assert_eq!(s.camera.lens.aperture, 0.0);
    let lens = s.camera.lens;
    assert_eq!(s.camera, Camera { lens, ..camera });
    assert_eq!(s.background, Background::Constant(Rgb::new(0.55, 0.7, 0.9)));
    assert_eq!(s.ambient, Rgb::splat(0.1));
    let lights: Vec<_> = s.lights.iter().map(|l| (l.position, l.color)).collect();
    assert_eq!(
        lights,
        [
            (v(-5.0, 8.0, 7.0), Rgb::ONE),
            (v(6.0, 5.0, 4.0), Rgb::splat(0.4))
        ]
    );
    assert!(s.area_lights.is_empty());
    let [plane] = &s.objects.planes[..] else {
        panic!("one plane")
    };
    assert_eq!((plane.shape.normal, plane.shape.d), (Vec3::Y, 0.0));
    assert!(plane.transform.is_none());
    let floor = &s.materials[plane.material as usize];
    let checker = Texture::Checker {
        size: 1.0,
        a: Rgb::splat(0.9),
        b: Rgb::splat(0.15),
    };
    assert_eq!(s.textures[floor.texture.unwrap() as usize], checker);
    assert_eq!(
        (floor.specular, floor.reflect, floor.transmit),
        (Rgb::ZERO, Rgb::ZERO, 0.0)
    );
    // (centre, radius), then the material: diffuse, specular, shininess, reflect,
    // transmit, ior, Fresnel, filter.
    let spheres = [
        (
            (v(-0.8, 1.0, 0.5), 1.0),
            (Rgb::new(0.1, 0.0, 0.0), Rgb::ONE, 150.0, Rgb::ZERO),
            (0.9, 1.5, true, Rgb::new(0.95, 0.25, 0.25)),
        ),
        (
            (v(-0.2, 1.3, -2.5), 1.3),
            (Rgb::splat(0.05), Rgb::ONE, 100.0, Rgb::splat(0.9)),
            (0.0, 1.0, false, Rgb::ONE),
        ),
        (
            (v(1.7, 0.6, 1.2), 0.6),
            (Rgb::new(0.1, 0.25, 0.8), Rgb::splat(0.6), 40.0, Rgb::ZERO),
            (0.0, 1.0, false, Rgb::ONE),
        ),
    ];
    assert_eq!(s.objects.spheres.len(), spheres.len());
    for (o, ((center, radius), surface, glass)) in s.objects.spheres.iter().zip(spheres) {
        assert_eq!((o.shape.center, o.shape.radius), (center, radius));
        assert!(o.transform.is_none());
        let m = &s.materials[o.material as usize];
        assert_eq!(
            (m.diffuse, m.specular, m.shininess, m.reflect),
            surface,
            "{}",
            m.name
        );
        let filter = m.filter.color();
        assert_eq!((m.transmit, m.ior, m.fresnel, filter), glass, "{}", m.name);
        assert!(m.texture.is_none() && m.bump.is_none() && m.roughness == 0.0);
    }
}

#[test]
fn no_nan_or_negative_value_anywhere() {
    for path in [
        "scenes/scene1.toml",
        "scenes/scene2.toml",
        "scenes/scene3.toml",
        "scenes/scene4.toml",
        "scenes/scene5.toml",
    ] {
        let scene = small(path, 160, 120);
        let packets = Width::ALL.map(Tracer::Packet);
        for tracer in std::iter::once(Tracer::reference()).chain(packets) {
            let (fb, _) = render(&scene, tracer, Threads::new(2), &|| {}).unwrap();
            for (i, c) in fb.pixels.iter().enumerate() {
                assert!(
                    c.is_finite() && c.min_element() >= 0.0,
                    "{path}, {tracer:?}: pixel {i} = {c}"
                );
            }
        }
    }
}

/// An 8×8 orthographic view straight down at the origin, 1 m across; `top` holds
/// top-level keys, `body` the tables.
fn top_down(top: &str, body: &str) -> Scene {
    let src = format!(
        "{top}\n[render]\nwidth = 8\nheight = 8\n\
         [camera]\nprojection = \"orthographic\"\nposition = [0, 5, 0]\nlook_at = [0, 0, 0]\n\
         up = [0, 0, -1]\nview_height = 1\n{body}"
    );
    parse_scene(&src, Path::new("analytic.toml")).unwrap()
}

#[test]
fn lambert_floor_under_an_overhead_light_has_the_known_radiance() {
    // L = ambient ⊗ d + max(n·l, 0) d ⊗ light, with n·l = 1 straight below the light
    // and n·l = 10/√(10² + r²) at r metres beside it.
    let scene = top_down(
        "ambient = 0.1",
        "[[light]]\nposition = [0, 10, 0]\ncolor = [1, 0.5, 0.25]\n\
         [material.grey]\ndiffuse = 0.5\n[[plane]]\nmaterial = \"grey\"\n",
    );
    let fb = render_reference(&scene);
    for (x, y) in [(4, 4), (0, 0), (7, 3)] {
        let p = Vec3::new(
            (x as f32 + 0.5) / 8.0 - 0.5,
            0.0,
            (y as f32 + 0.5) / 8.0 - 0.5,
        );
        let cos = 10.0 / (100.0 + p.length_squared()).sqrt();
        let expected = 0.5 * 0.1 + 0.5 * cos * Rgb::new(1.0, 0.5, 0.25);
        let c = fb.pixel(x, y);
        assert!(
            (c - expected).abs().max_element() < 1e-5,
            "({x}, {y}): {c} != {expected}"
        );
    }
}

#[test]
fn an_opaque_occluder_leaves_exactly_the_ambient_term() {
    // A light off to the side and a small sphere on the feeler from the floor's centre
    // to it, outside the orthographic camera's 1 m window (so it hides nothing).
    let scene = top_down(
        "ambient = 0.1",
        "[[light]]\nposition = [0, 10, 2]\ncolor = 1\n\
         [material.grey]\ndiffuse = 0.5\n[[plane]]\nmaterial = \"grey\"\n\
         [[sphere]]\ncenter = [0, 5, 1]\nradius = 0.3\n",
    );
    let fb = render_reference(&scene);
    // The feeler from the floor centre (0, 0, 0) to (0, 10, 2) passes (0, 5, 1): shadow.
    assert_eq!(fb.pixel(4, 4), Rgb::splat(0.5 * 0.1));
    // A corner is lit: ambient + Lambert.
    let p = Vec3::new(-0.4375, 0.0, -0.4375);
    let l = (Vec3::new(0.0, 10.0, 2.0) - p).normalize();
    let expected = 0.5 * 0.1 + 0.5 * l.y;
    assert!((fb.pixel(0, 0) - Rgb::splat(expected)).abs().max_element() < 1e-5);
}

#[test]
fn beer_law_through_nested_media() {
    // Looking down through a 2 m thick slab (ior 1, so rays go straight) that passes
    // (0.5, 1, 0.25) per metre, channel by channel, with a 1 m air pocket inside it: 1 m
    // of filtering remains, (0.5, 1, 0.25) of the white background. Outside the pocket's
    // footprint, 2 m: the squares. The origin offsets against acne (1e-4 m a surface)
    // shorten each segment slightly, hence the tolerance. Both tracers, since the packet
    // tracer filters lane-wise.
    let scene = top_down(
        "",
        "[background]\ncolor = 1\n\
         [material.slab]\ntransmit = 1\nior = 1\nfilter = [0.5, 1, 0.25]\n\
         [material.air]\ntransmit = 1\nior = 1\n\
         [[box]]\nsize = [10, 2, 10]\nmaterial = \"slab\"\n\
         [[box]]\nsize = [0.5, 1, 0.5]\nmaterial = \"air\"\n",
    );
    for tracer in [Tracer::reference(), Tracer::packet()] {
        let fb = render(&scene, tracer, Threads::new(1), &|| {}).unwrap().0;
        let through_pocket = fb.pixel(4, 4);
        let beside = fb.pixel(0, 0);
        let (one, two) = (Rgb::new(0.5, 1.0, 0.25), Rgb::new(0.25, 1.0, 0.0625));
        let name = tracer.name();
        assert!(
            (through_pocket - one).abs().max_element() < 5e-4,
            "{name}: {through_pocket}"
        );
        assert!(
            (beside - two).abs().max_element() < 5e-4,
            "{name}: {beside}"
        );
    }
}

/// Adaptive depth control changes no pixel of scenes 1 and 2 by more than a code value,
/// under an HDR probe whose sun is 60 times brighter than 1: they render within one code
/// value of the same scenes without it (a bailout of 1e-9, so
/// that only the depth limit ends paths). With the cutoff not scaled by the scene's
/// brightest radiance, their glass lost glints by many code values.
#[test]
fn adaptive_depth_control_changes_no_pixel_by_more_than_a_code_value() {
    let size = (320, 240);
    for path in ["scenes/scene1.toml", "scenes/scene2.toml"] {
        let scene = small(path, size.0, size.1);
        assert!(scene.brightest > 50.0, "{path}: the sun sets the scale");
        let mut exact = scene.clone();
        exact.settings.bailout = 1e-9;
        let mut unscaled = scene.clone();
        unscaled.brightest = 1.0;
        let srgb = |s: &Scene| {
            let fb = render(s, Tracer::packet(), Threads::new(0), &|| {})
                .unwrap()
                .0;
            raypack::output::to_srgb8(&fb, s.settings.tone_map).expect("the 8-bit image")
        };
        let worst = |a: &image::RgbImage, b: &image::RgbImage| {
            let channels = a.as_raw().iter().zip(b.as_raw());
            channels.map(|(x, y)| x.abs_diff(*y)).max().unwrap()
        };
        let reference = srgb(&exact);
        assert!(worst(&srgb(&scene), &reference) <= 1, "{path}");
        assert!(
            worst(&srgb(&unscaled), &reference) > 1,
            "{path}: the test can fail"
        );
    }
}

/// FNV-1a over the bits of every channel of every pixel.
fn fingerprint(fb: &Framebuffer) -> u64 {
    fb.pixels
        .iter()
        .flat_map(|p| p.to_array())
        .flat_map(|c| c.to_bits().to_le_bytes())
        .fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
        })
}

/// Every build's vector arithmetic (the features `vector-looped` and `vector-unrolled`,
/// and glam's by default) computes glam's formulas in glam's order, so every build must
/// render these bits; `.ci/run` runs this test in all three. The fingerprints are the
/// default build's on the project's machine (libm's `powf`, `tanf` and `expf` round as
/// this machine's glibc does): after a change that is meant to change images, print the
/// new ones with `RAYPACK_BLESS=1 cargo test --test images every_vector -- --nocapture`.
/// Scene 1 crosses glam's matrices (the probe's rotation), looks its probe up by our own
/// arc tangent (`math::spherical::atan2`) and has nested media; scene 5
/// transforms, boxes, cylinders, a mesh, bump maps and area lights; scene 3 again with
/// depth of field and glossy mirrors.
#[test]
fn every_vector_type_renders_the_same_bits() {
    let blurred = {
        let mut scene = small("scenes/scene3.toml", 64, 48);
        scene.camera.lens = raypack::camera::Lens {
            aperture: 0.1,
            focus_distance: 6.0,
            samples: 2,
        };
        for m in scene
            .materials
            .iter_mut()
            .filter(|m| m.reflect.max_element() > 0.0)
        {
            (m.roughness, m.glossy_samples) = (0.2, 2);
        }
        scene
    };
    let golden = [
        (
            "scenes/scene1.toml",
            small("scenes/scene1.toml", 64, 48),
            0xd49d_8b92_1666_4eca_u64,
        ),
        (
            "scenes/scene3.toml",
            small("scenes/scene3.toml", 64, 48),
            0x6909_77fb_253d_a0d3_u64,
        ),
        (
            "scenes/scene5.toml",
            small("scenes/scene5.toml", 64, 48),
            0xe15e_2a2d_d781_bd08_u64,
        ),
        (
            "scene 3, lens and glossy",
            blurred,
            0xf014_1240_227d_08ff_u64,
        ),
    ];
    let bless = std::env::var_os("RAYPACK_BLESS").is_some();
    for (path, scene, expected) in golden {
        let got = fingerprint(&render_reference(&scene));
        if bless {
            println!("(\"{path}\", {got:#018x}_u64),");
        } else {
            assert_eq!(
                got,
                expected,
                "{path}: {} arithmetic rendered other bits ({got:#018x})",
                raypack::math::VECTOR_MATH
            );
        }
    }
}
