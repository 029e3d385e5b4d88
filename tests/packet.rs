//! The packet tracer against the reference tracer: for the five scenes under every
//! sampler, and for seeded random scenes of every primitive kind under random transforms,
//! at each packet width the 8-bit images match within the issue's tolerance — at most
//! 0.1 % of pixels differ by more than 1/255 in some channel, and the mean absolute
//! difference over all channels is below 0.5/255. Also: the packet tracer's image is the
//! same bit for bit whatever the thread count, pinning, tile size or packet width.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, OnceLock};

use raypack::math::SampleRng;
use raypack::output::to_srgb8;
use raypack::packet::Width;
use raypack::render::{Framebuffer, Threads, Tracer, render, render_cancellable};
use raypack::sampler::{Sampler, SamplerParams};
use raypack::scene::{Scene, load_scene, parse_scene};

fn small(path: &str) -> Scene {
    let mut scene = load_scene(Path::new(path)).unwrap();
    scene.settings.width = 160;
    scene.settings.height = 120;
    scene
}

fn image(scene: &Scene, tracer: Tracer, threads: Threads) -> Framebuffer {
    render(scene, tracer, threads, &|| {}).unwrap().0
}

/// The two 8-bit images agree within the tolerance; `what` names the case.
fn assert_matches(scene: &Scene, reference: &Framebuffer, packet: &Framebuffer, what: &str) {
    let a = to_srgb8(reference, scene.settings.tone_map).expect("the 8-bit image");
    let b = to_srgb8(packet, scene.settings.tone_map).expect("the 8-bit image");
    let (mut off_pixels, mut abs_sum) = (0usize, 0u64);
    for (pa, pb) in a.pixels().zip(b.pixels()) {
        let d: Vec<u8> = pa.0.iter().zip(pb.0).map(|(x, y)| x.abs_diff(y)).collect();
        off_pixels += d.iter().any(|&d| d > 1) as usize;
        abs_sum += d.iter().map(|&d| d as u64).sum::<u64>();
    }
    let pixels = (a.width() * a.height()) as usize;
    let off = off_pixels as f64 / pixels as f64;
    let mean = abs_sum as f64 / (3 * pixels) as f64;
    assert!(
        off <= 0.001 && mean < 0.5,
        "{what}: {off_pixels} of {pixels} pixels ({:.3} %) differ by more than 1/255, \
         mean absolute difference {mean:.4}/255",
        100.0 * off
    );
}

/// The reference tracer's image of `scene` and the packet tracer's at W = 1.
fn baseline(scene: &Scene) -> (Framebuffer, Framebuffer) {
    let threads = Threads::new(2);
    let reference = image(scene, Tracer::reference(), threads);
    (reference, image(scene, Tracer::Packet(Width::W1), threads))
}

/// Width `width` against the reference, and (beyond W = 1) the same bits as W = 1, given
/// their images (`baseline`); `what` names the case.
fn check_width(scene: &Scene, width: Width, baseline: &(Framebuffer, Framebuffer), what: &str) {
    let (reference, scalar) = baseline;
    if width == Width::W1 {
        return assert_matches(scene, reference, scalar, &format!("{what}, W = 1"));
    }
    let packet = image(scene, Tracer::Packet(width), Threads::new(2));
    assert_matches(scene, reference, &packet, &format!("{what}, W = {width:?}"));
    assert!(
        packet == *scalar,
        "{what}: W = {width:?} differs from W = 1 bit for bit"
    );
}

/// Every width against the reference, and every width the same bits as W = 1.
fn check_all_widths(scene: &Scene, what: &str) {
    let baseline = baseline(scene);
    for width in Width::ALL {
        check_width(scene, width, &baseline, what);
    }
}

/// The scene of `path` under every sampler at width `width` ([`check_width`]). The
/// reference's and W = 1's images of each sampler are rendered once for the tests of all
/// four widths, which run in parallel (the others wait for the first to render them),
/// and are kept by the scene's path and the sampler, the whole of what makes the case.
fn check_scene_under_every_sampler(path: &str, width: Width) {
    type Baseline = Arc<OnceLock<(Framebuffer, Framebuffer)>>;
    static RENDERED: Mutex<BTreeMap<(String, &str), Baseline>> = Mutex::new(BTreeMap::new());
    let mut scene = small(path);
    for name in Sampler::NAMES {
        scene.settings.sampler = Sampler::from_name(name, SamplerParams::default()).unwrap();
        let cell = RENDERED
            .lock()
            .unwrap()
            .entry((path.to_string(), name))
            .or_default()
            .clone();
        let baseline = cell.get_or_init(|| baseline(&scene));
        check_width(&scene, width, baseline, &format!("{path}, {name}"));
    }
}

/// A module of tests per scene, a test per width in each (glam's way of stamping tests):
/// `scene3::w8` is scene 3 under every sampler at W = 8 against the reference.
macro_rules! every_width {
    ($($scene:ident: $path:literal),* $(,)?) => {$(
        mod $scene {
            use super::*;

            width_tests!($path: w1 = W1, w4 = W4, w8 = W8, w16 = W16);
        }
    )*};
}

/// `every_width!` stamps a test for each of these.
const _: () = assert!(Width::ALL.len() == 4, "a test per width in `every_width!`");

/// The tests of [`every_width`] for the scene of `$path`: `$test` at width `$width`.
macro_rules! width_tests {
    ($path:literal: $($test:ident = $width:ident),*) => {$(
        #[test]
        fn $test() {
            check_scene_under_every_sampler($path, Width::$width);
        }
    )*};
}

every_width! {
    scene1: "scenes/scene1.toml",
    scene2: "scenes/scene2.toml",
    scene3: "scenes/scene3.toml",
    scene4: "scenes/scene4.toml",
    scene5: "scenes/scene5.toml",
}

/// Coincident surfaces, each pair one placed under a transform and one in world space (a
/// plane moved along itself over a plane, a sphere moved to where another is), in both
/// orders: every tracer and width tests the primitives of a kind in the scene's order,
/// so they all keep the same one of two hits at exactly the same distance — the first
/// listed, for the planes.
#[test]
fn coincident_surfaces_give_every_tracer_the_same_hit() {
    let text = r#"
ambient = 1
[render]
width = 48
height = 36
[camera]
position = [0, 2, 5]
look_at = [0, 0.5, 0]
[background]
color = [0, 0, 0]
[material.red]
diffuse = [1, 0, 0]
[material.blue]
diffuse = [0, 0, 1]
[material.green]
diffuse = [0, 1, 0]
[material.white]
diffuse = [1, 1, 1]
[[plane]]
normal = [0, 1, 0]
material = "red"
transform = [{ translate = [1, 0, 0] }]
[[plane]]
normal = [0, 1, 0]
material = "blue"
[[sphere]]
center = [-1, 1, 0]
radius = 0.5
material = "green"
[[sphere]]
center = [0, 0, 0]
radius = 0.5
material = "white"
transform = [{ translate = [-1, 1, 0] }]
[[sphere]]
center = [0, 0, 0]
radius = 0.5
material = "white"
transform = [{ translate = [1, 1, 0] }]
[[sphere]]
center = [1, 1, 0]
radius = 0.5
material = "green"
"#;
    let scene = parse_scene(text, Path::new("coincident.toml")).unwrap();
    let threads = Threads::new(1);
    let reference = image(&scene, Tracer::reference(), threads);
    let floor = reference.pixels.last().unwrap().to_array();
    assert_eq!(floor, [1.0, 0.0, 0.0], "the first plane listed is kept");
    assert!(
        reference
            .pixels
            .iter()
            .all(|p| p.to_array() != [0.0, 0.0, 1.0]),
        "the second plane is never seen"
    );
    for width in Width::ALL {
        let packet = image(&scene, Tracer::Packet(width), threads);
        assert!(
            packet == reference,
            "W = {width:?}: not the reference's hits"
        );
    }
}

/// A ray tree far wider than a chunk of the packet tracer's queues (`packet::CHUNK`): two
/// mirrors around nested glass spheres, under a bailout of 10⁻⁸ at depth 64, where every
/// crossing splits. Its generations are traced a chunk at a time, each chunk's
/// descendants before the next, and still match the reference at every width, and each
/// width gives the same bits.
#[test]
fn ray_trees_wider_than_a_chunk_match_the_reference() {
    let text = r#"
[render]
width = 16
height = 12
max_depth = 64
adc_bailout = 1e-8
[camera]
position = [0, 0, 3]
look_at = [0, 0, 0]
[[light]]
position = [0, 3, 3]
[material.mirror]
reflect = 0.95
[material.glass]
transmit = 1
ior = 1.5
fresnel = true
[[plane]]
normal = [1, 0, 0]
point = [-2, 0, 0]
material = "mirror"
[[plane]]
normal = [1, 0, 0]
point = [2, 0, 0]
material = "mirror"
[[sphere]]
radius = 1
material = "glass"
[[sphere]]
radius = 0.5
center = [0, 0, 0.2]
material = "glass"
"#;
    let scene = parse_scene(text, Path::new("tree.toml")).unwrap();
    // As `check_all_widths` renders it: two threads, tiles (and batches) of four rows.
    let never = AtomicBool::new(false);
    let done =
        render_cancellable(&scene, Tracer::packet(), Threads::new(2), &|| {}, &never).unwrap();
    assert!(done.passes.chunked > 0, "generations traced in chunks");
    check_all_widths(&scene, "a ray tree wider than a chunk");
}

/// A scene of `n` random objects of every kind, each under a random scale, rotation and
/// translation, with random matte, mirror, glossy and glass materials, seeded by `seed`.
fn random_scene(seed: u64, n: usize) -> String {
    let mut rng = SampleRng::new(seed, 0, 0xDA7A);
    let mut r = move |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f32();
    let mut s = String::from(
        "ambient = 0.1\n[render]\nwidth = 96\nheight = 72\nmax_depth = 4\n\
         [camera]\nposition = [0, 2, 9]\nlook_at = [0, 0.5, 0]\nfov = 50\n\
         [background]\ncolor = [0.3, 0.4, 0.6]\n\
         [[light]]\nposition = [-5, 8, 6]\ncolor = [0.8, 0.8, 0.8]\n\
         [[light]]\nposition = [6, 5, 2]\ncolor = [0.4, 0.4, 0.3]\n\
         [material.matte]\ndiffuse = [0.7, 0.3, 0.2]\nspecular = [0.5, 0.5, 0.5]\nshininess = 30\n\
         [material.mirror]\ndiffuse = [0.1, 0.1, 0.1]\nreflect = [0.8, 0.8, 0.8]\n\
         [material.glossy]\ndiffuse = [0.2, 0.3, 0.2]\nreflect = [0.6, 0.6, 0.6]\nroughness = 0.1\nglossy_samples = 4\n\
         [material.glass]\ndiffuse = [0, 0, 0]\ntransmit = 0.9\nior = 1.5\nfresnel = true\nfilter = [0.9, 0.5, 0.5]\n\
         [material.floor]\ndiffuse = [0.6, 0.6, 0.6]\n\
         [[plane]]\nnormal = [0, 1, 0]\npoint = [0, -1, 0]\nmaterial = \"floor\"\n",
    );
    let materials = ["matte", "mirror", "glossy", "glass"];
    for i in 0..n {
        let material = materials[i % materials.len()];
        let shape = match i % 5 {
            0 => format!("[[sphere]]\nradius = {}\n", r(0.3, 0.9)),
            1 => format!(
                "[[box]]\nsize = [{}, {}, {}]\n",
                r(0.3, 1.2),
                r(0.3, 1.2),
                r(0.3, 1.2)
            ),
            2 => format!(
                "[[cylinder]]\nradius = {}\nheight = {}\nopen = {}\n",
                r(0.2, 0.6),
                r(0.5, 1.5),
                r(0.0, 1.0) < 0.3
            ),
            3 => format!(
                "[[triangle]]\nvertices = [[{}, 0, 0], [0, {}, 0], [0, 0, {}]]\n",
                r(0.5, 1.5),
                r(0.5, 1.5),
                r(0.5, 1.5)
            ),
            _ => format!(
                "[[sphere]]\ncenter = [{}, 0, 0]\nradius = {}\n",
                r(-0.2, 0.2),
                r(0.2, 0.6)
            ),
        };
        s.push_str(&shape);
        writeln!(
            s,
            "material = \"{material}\"\ntransform = [{{ scale = [{}, {}, {}] }}, \
             {{ rotate = {{ axis = [{}, {}, {}], degrees = {} }} }}, {{ translate = [{}, {}, {}] }}]",
            r(0.6, 1.4),
            r(0.6, 1.4),
            r(0.6, 1.4),
            r(-1.0, 1.0),
            r(0.1, 1.0),
            r(-1.0, 1.0),
            r(0.0, 360.0),
            r(-4.0, 4.0),
            r(-0.5, 2.5),
            r(-3.0, 2.0)
        )
        .unwrap();
    }
    s
}

#[test]
fn random_transformed_scenes_match_the_reference() {
    for seed in 0..6 {
        let text = random_scene(seed, 12 + 3 * seed as usize);
        let scene = parse_scene(&text, Path::new(&format!("random-{seed}.toml")))
            .unwrap_or_else(|e| panic!("random scene {seed}: {e}\n{text}"));
        check_all_widths(&scene, &format!("random scene {seed}"));
    }
}

/// A scene of `n` random untransformed spheres, the shapes the packet tracer shades
/// lane-wise, so that its packets hit several objects at once and miss in some lanes:
/// matte, mirror, glossy and glass spheres (some nested in others' glass), a checker
/// floor and a bump-mapped wall (shaded ray by ray), two point lights and an area light,
/// for odd seeds a thin lens of two samples (two rays of one sample per packet), and for
/// seeds 2 and 3 the shipped probe as background (not constant: a packet's misses are
/// looked up together, then added ray by ray).
/// The scene is read as one in `scenes/`, where the probe is.
fn random_sphere_scene(seed: u64, n: usize) -> String {
    let mut rng = SampleRng::new(seed, 1, 0x5EED);
    let mut r = move |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f32();
    let lens = match seed % 2 {
        1 => "aperture = 0.08\nfocus_distance = 8\nlens_samples = 2\n",
        _ => "",
    };
    let background = match seed / 2 % 2 {
        1 => "probe = { file = \"probes/sky.hdr\", mapping = \"latlong\" }\n",
        _ => "color = [0.3, 0.4, 0.6]\n",
    };
    let mut s = format!(
        "ambient = 0.1\n[render]\nwidth = 96\nheight = 72\nmax_depth = 5\n\
         [camera]\nposition = [0, 2, 9]\nlook_at = [0, 0.8, 0]\nfov = 55\n{lens}\
         [background]\n{background}\
         [[light]]\nposition = [-5, 8, 6]\ncolor = [0.8, 0.8, 0.8]\n\
         [[light]]\nposition = [6, 5, 2]\ncolor = [0.4, 0.4, 0.3]\n\
         [[area_light]]\ncenter = [1, 6, 3]\nu = [1, 0, 0]\nv = [0, 0, 1]\n\
         color = [0.3, 0.3, 0.3]\nsamples = 2\n\
         [texture.checker]\nchecker = {{ size = 0.7, a = [0.8, 0.8, 0.8], b = [0.2, 0.2, 0.2] }}\n\
         [material.matte]\ndiffuse = [0.7, 0.3, 0.2]\nspecular = [0.5, 0.5, 0.5]\nshininess = 30\n\
         [material.dull]\ndiffuse = [0.2, 0.5, 0.7]\n\
         [material.mirror]\ndiffuse = [0.1, 0.1, 0.1]\nreflect = [0.8, 0.8, 0.8]\n\
         [material.glossy]\ndiffuse = [0.2, 0.3, 0.2]\nreflect = [0.6, 0.6, 0.6]\nroughness = 0.1\nglossy_samples = 2\n\
         [material.glass]\ndiffuse = [0, 0, 0]\ntransmit = 0.9\nior = 1.5\nfresnel = true\nfilter = [0.9, 0.5, 0.5]\n\
         [material.tinted]\ndiffuse = [0.05, 0.05, 0.05]\nreflect = [0.2, 0.2, 0.2]\ntransmit = 0.7\nior = 1.33\nfilter = [0.7, 1, 0.8]\n\
         [material.floor]\ntexture = \"checker\"\nreflect = [0.2, 0.2, 0.2]\n\
         [material.wall]\ndiffuse = [0.6, 0.6, 0.5]\nbump = {{ grout = {{ size = 0.5, width = 0.05 }}, strength = 0.5 }}\n\
         [[plane]]\nnormal = [0, 1, 0]\npoint = [0, -1, 0]\nmaterial = \"floor\"\n\
         [[plane]]\nnormal = [0, 0, 1]\npoint = [0, 0, -6]\nmaterial = \"wall\"\n",
    );
    let materials = ["matte", "dull", "mirror", "glossy", "glass", "tinted"];
    for i in 0..n {
        let (x, y, z, radius) = (r(-4.0, 4.0), r(-0.5, 2.5), r(-4.0, 3.0), r(0.3, 1.0));
        let material = materials[i % materials.len()];
        writeln!(
            s,
            "[[sphere]]\ncenter = [{x}, {y}, {z}]\nradius = {radius}\nmaterial = \"{material}\""
        )
        .unwrap();
        if material == "glass" || material == "tinted" {
            // A bubble of another material inside the glass: nested media.
            writeln!(
                s,
                "[[sphere]]\ncenter = [{x}, {y}, {z}]\nradius = {}\nmaterial = \"{}\"",
                0.4 * radius,
                materials[(i / 5) % 4]
            )
            .unwrap();
        }
    }
    s
}

#[test]
fn random_sphere_scenes_match_the_reference() {
    for seed in 0..4 {
        let text = random_sphere_scene(seed, 10 + 4 * seed as usize);
        let scene = parse_scene(&text, Path::new(&format!("scenes/spheres-{seed}.toml")))
            .unwrap_or_else(|e| panic!("random sphere scene {seed}: {e}\n{text}"));
        check_all_widths(&scene, &format!("random sphere scene {seed}"));
        // The scene is for the lane-wise steps: a good share of its rays must take them
        // (the wall and the misses go one by one), or the
        // comparison above tests ray-by-ray shading only.
        let never = AtomicBool::new(false);
        let done = render_cancellable(
            &scene,
            Tracer::Packet(Width::W8),
            Threads::new(1),
            &|| {},
            &never,
        )
        .unwrap();
        let p = done.passes;
        let share = p.shade_lanewise as f64 / p.shade.rays as f64;
        assert!(
            share > 0.2,
            "random sphere scene {seed}: {:.1} % lane-wise",
            100.0 * share
        );
        // And the bounces: some packets spawn lane-wise, others (with a glossy mirror)
        // ray by ray.
        let secondary = done.counts.reflection + done.counts.refraction;
        assert!(
            p.spawned_lanewise > secondary / 10 && p.spawned_lanewise < secondary,
            "random sphere scene {seed}: {} of {secondary} rays spawned lane-wise",
            p.spawned_lanewise
        );
    }
}

#[test]
fn a_render_cancelled_before_it_starts_is_black_and_incomplete() {
    let mut scene = small("scenes/scene3.toml");
    let cancelled = AtomicBool::new(true);
    for name in Sampler::NAMES {
        scene.settings.sampler = Sampler::from_name(name, SamplerParams::default()).unwrap();
        for tracer in [Tracer::reference(), Tracer::packet()] {
            let done =
                render_cancellable(&scene, tracer, Threads::new(2), &|| {}, &cancelled).unwrap();
            let what = format!("{name}, {}", tracer.name());
            assert!(!done.complete, "{what}");
            assert!(
                done.image.pixels.iter().all(|p| p.to_array() == [0.0; 3]),
                "{what}: black"
            );
        }
    }
}

#[test]
fn the_image_does_not_depend_on_threads_pinning_or_tiles() {
    for path in ["scenes/scene5.toml", "scenes/scene1.toml"] {
        let mut scene = small(path);
        for name in ["jitter4", "adaptive"] {
            scene.settings.sampler = Sampler::from_name(name, SamplerParams::default()).unwrap();
            let tracer = Tracer::packet();
            let base = image(&scene, tracer, Threads::new(1));
            let layouts = [
                Threads::new(2),
                Threads {
                    count: 2,
                    pin: true,
                    tile_rows: 1,
                },
                Threads {
                    count: 2,
                    pin: false,
                    tile_rows: 7,
                },
            ];
            for threads in layouts {
                let other = image(&scene, tracer, threads);
                assert!(
                    other == base,
                    "{path}, {name}: {threads:?} changed the image"
                );
            }
        }
    }
}
