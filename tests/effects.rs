//! The thesis's further effects, each against a known answer: area-light penumbrae by
//! similar triangles, bump maps, depth of field, glossy reflection, image textures.

use std::path::{Path, PathBuf};

use raypack::math::Rgb;
use raypack::math::color::srgb_decode;
use raypack::render::{Framebuffer, Threads, Tracer, render};
use raypack::scene::{Scene, load_scene, parse_scene};

fn render_reference(scene: &Scene) -> Framebuffer {
    render(scene, Tracer::reference(), Threads::new(0), &|| {})
        .unwrap()
        .0
}

fn parse(src: &str) -> Scene {
    parse_scene(src, Path::new("effects.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn max_difference(a: &Framebuffer, b: &Framebuffer) -> f32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .map(|(x, y)| (*x - *y).abs().max_element())
        .fold(0.0, f32::max)
}

// ---------------------------------------------------------------------------------------
// Area lights

/// A floor seen from just above by an orthographic camera along the x axis, from
/// x = −2 to 2 m in 400 pixels; a light 4 m up; optionally an opaque half-plane at
/// height 2 m covering x < 0 (the camera sits below it, so it hides nothing).
fn penumbra_scene(light: &str, occluder: bool) -> Framebuffer {
    let occluder = if occluder {
        "[[box]]\ncenter = [-5, 2, 0]\nsize = [10, 0.02, 10]\n"
    } else {
        ""
    };
    let src = format!(
        "[render]\nwidth = 400\nheight = 4\n\
         [camera]\nprojection = \"orthographic\"\nposition = [0, 1, 0]\nlook_at = [0, 0, 0]\n\
         up = [0, 0, -1]\nview_height = 0.04\n\
         [material.white]\ndiffuse = 1\n\
         [[plane]]\nmaterial = \"white\"\n{occluder}{light}"
    );
    render_reference(&parse(&src))
}

/// The visible share of the light along the row: occluded over unoccluded radiance.
fn visibility(light: &str) -> Vec<f32> {
    let shadowed = penumbra_scene(light, true);
    let open = penumbra_scene(light, false);
    (0..400)
        .map(|x| shadowed.pixel(x, 1).x / open.pixel(x, 1).x)
        .collect()
}

/// The x (metres) of pixel column `i`'s centre.
fn column_x(i: usize) -> f32 {
    -2.0 + (i as f32 + 0.5) * 0.01
}

#[test]
fn area_light_penumbra_matches_similar_triangles() {
    // Light 2 m wide at H = 4 m, occluder edge at h = 2 m: W = L h / (H − h) = 2 m,
    // from x = −1 to x = 1, with the visible share rising linearly across it.
    let v = visibility(
        "[[area_light]]\ncenter = [0, 4, 0]\nu = [2, 0, 0]\nv = [0, 0, 2]\ncolor = 1\nsamples = 16\n",
    );
    let first_above = |level: f32| v.iter().position(|&f| f > level).unwrap();
    let (x10, x90) = (column_x(first_above(0.1)), column_x(first_above(0.9)));
    let measured = (x90 - x10) / 0.8;
    assert!(
        (measured - 2.0).abs() < 0.2,
        "penumbra {measured} m (10 % at {x10}, 90 % at {x90})"
    );
    assert!(v[..90].iter().all(|&f| f == 0.0), "umbra left of x = −1");
    assert!(
        v[310..].iter().all(|&f| f == 1.0),
        "fully lit right of x = 1"
    );
}

#[test]
fn point_light_of_equal_power_casts_a_hard_edge() {
    let v = visibility("[[light]]\nposition = [0, 4, 0]\ncolor = 1\n");
    let partial = v.iter().filter(|&&f| f > 0.0 && f < 1.0).count();
    assert_eq!(partial, 0, "no penumbra under a point light");
    // The edge is under the occluder's edge, x = 0: between columns 199 and 200.
    assert_eq!(v[199], 0.0);
    assert_eq!(v[200], 1.0);
}

// ---------------------------------------------------------------------------------------
// Bump maps

fn scene5_source() -> String {
    std::fs::read_to_string("scenes/scene5.toml").unwrap()
}

#[test]
fn bump_strength_zero_renders_identical_to_no_bump_map() {
    let src = scene5_source();
    let line = "bump = { grout = { size = 0.5, width = 0.03 }, strength = 0.5 }";
    assert!(src.contains(line));
    let small = |text: String| {
        let mut s = parse_scene(&text, Path::new("scenes/scene5.toml")).unwrap();
        s.settings.width = 160;
        s.settings.height = 120;
        render_reference(&s)
    };
    let zero = small(src.replace(line, &line.replace("strength = 0.5", "strength = 0")));
    let none = small(src.replace(line, ""));
    let bumped = small(src.clone());
    assert_eq!(zero, none);
    assert_ne!(bumped, none, "the grout does show");
}

#[test]
fn scene5_grout_is_darker_than_the_tile_centres_under_the_point_light() {
    let scene = load_scene(Path::new("scenes/scene5.toml")).unwrap();
    let fb = render_reference(&scene);
    let at = |x: f32, z: f32| {
        let f = scene
            .camera
            .project(raypack::math::Vec3::new(x, 0.0, z), fb.width, fb.height)
            .unwrap();
        assert!(
            f.x >= 0.0 && f.y >= 0.0 && f.x < fb.width as f32 && f.y < fb.height as f32,
            "({x}, {z}) in view"
        );
        raypack::math::luminance(fb.pixel(f.x as u32, f.y as u32))
    };
    // Across the groove along x = 1.5, near the light at (1.5, 4, 2) and in the open,
    // against the centres of the two tiles beside it, each side weighted alike.
    let (mut groove, mut tiles) = (0.0, 0.0);
    for z in [0.6, 0.7, 0.8, 0.9] {
        // Well inside the 0.015 m half-groove, allowing half a pixel (≈ 4 mm) of error.
        for d in [0.003, 0.006, 0.009] {
            groove += at(1.5 - d, z) + at(1.5 + d, z);
        }
        tiles += 3.0 * (at(1.25, z) + at(1.75, z));
    }
    // Measured: 0.944 of the tiles with the grout, 1.005 with the bump removed.
    assert!(groove < 0.97 * tiles, "groove {groove} vs tiles {tiles}");
}

// ---------------------------------------------------------------------------------------
// Depth of field

/// Albedo only (ambient 1, no lights): a board in the plane z = 0 for x < 0, 5 m in
/// front of the camera, checkered about one pixel fine, and a checkered wall far behind
/// at z = −10.
fn dof_scene(lens: &str) -> Scene {
    let src = format!(
        "ambient = 1\n[render]\nwidth = 160\nheight = 120\n\
         [camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\n{lens}\n\
         [texture.fine]\nchecker = {{ size = 0.029, a = 0.9, b = 0.1 }}\n\
         [texture.coarse]\nchecker = {{ size = 0.25, a = 0.9, b = 0.1 }}\n\
         [material.board]\ntexture = \"fine\"\n[material.wall]\ntexture = \"coarse\"\n\
         [[box]]\ncenter = [-1, 0, -0.05]\nsize = [2, 4, 0.1]\nmaterial = \"board\"\n\
         [[plane]]\nnormal = [0, 0, 1]\npoint = [0, 0, -10]\nmaterial = \"wall\"\n"
    );
    parse(&src)
}

#[test]
fn aperture_zero_is_the_pinhole_image_exactly() {
    let pinhole = render_reference(&dof_scene(""));
    let zero = render_reference(&dof_scene(
        "aperture = 0\nlens_samples = 8\nfocus_distance = 5",
    ));
    assert_eq!(pinhole, zero);
    // The thin-lens path itself converges to it: a micro-aperture changes nothing visible.
    let tiny = render_reference(&dof_scene(
        "aperture = 1e-6\nlens_samples = 4\nfocus_distance = 5",
    ));
    assert!(max_difference(&pinhole, &tiny) <= 1.0 / 255.0);
}

#[test]
fn the_focal_plane_stays_sharp_while_far_points_blur() {
    let pinhole = render_reference(&dof_scene(""));
    let scene = dof_scene("aperture = 0.1\nfocus_distance = 5\nlens_samples = 32");
    let lens = render_reference(&scene);
    // Every pixel whose centre sees the board (−2 < x < 0; the image spans ±2.43 m at
    // z = 0), a column clear of its edges: the board's checks are about a pixel wide, so
    // a focal surface off the plane z = 0 by even a few millimetres would mix them.
    let mut sharp = 0;
    for py in 0..120 {
        for px in 16..78 {
            let (a, b) = (pinhole.pixel(px, py), lens.pixel(px, py));
            assert!(
                (a - b).abs().max_element() <= 1.0 / 255.0,
                "({px}, {py}): {a} vs {b}"
            );
            sharp += 1;
        }
    }
    assert_eq!(sharp, 62 * 120);
    // The wall's checks (0.25 m) are smaller than the circle of confusion there
    // (2 · 0.1 · (15 − 5)/5 = 0.4 m): its pixels blend towards the mean, 0.5.
    let (mut blurred, mut total) = (0, 0);
    for py in 10..110 {
        for px in 100..150 {
            total += 1;
            let (a, b) = (pinhole.pixel(px, py).x, lens.pixel(px, py).x);
            assert!(a == 0.9 || a == 0.1, "the pinhole sees pure checks");
            if (b - 0.5).abs() < 0.3 {
                blurred += 1;
            }
        }
    }
    assert!(
        blurred * 10 > total * 9,
        "{blurred} of {total} far pixels blurred"
    );
}

// ---------------------------------------------------------------------------------------
// Glossy reflection

fn scene4_with_chrome(extra: &str) -> Framebuffer {
    let src = std::fs::read_to_string("scenes/scene4.toml").unwrap();
    let anchor = "[material.chrome]\n";
    assert!(src.contains(anchor));
    let mut s = parse_scene(
        &src.replace(anchor, &format!("{anchor}{extra}")),
        Path::new("scenes/scene4.toml"),
    )
    .unwrap();
    s.settings.width = 160;
    s.settings.height = 120;
    render_reference(&s)
}

#[test]
fn glossy_with_roughness_zero_is_the_mirror_image_exactly() {
    let mirror = scene4_with_chrome("");
    assert_eq!(
        mirror,
        scene4_with_chrome("roughness = 0\nglossy_samples = 16\n")
    );
    // And the glossy path converges to it as the lobe narrows (0.04° wide here): all but
    // the pixels on silhouettes seen in the mirror agree within 1/255.
    let nearly = scene4_with_chrome("roughness = 0.001\nglossy_samples = 4\n");
    let differ = mirror
        .pixels
        .iter()
        .zip(&nearly.pixels)
        .filter(|(a, b)| (**a - **b).abs().max_element() > 1.0 / 255.0)
        .count();
    assert!(differ * 100 < mirror.pixels.len(), "{differ} pixels differ");
}

/// A glossy floor seen from straight above (orthographic, just above it) reflecting a
/// ceiling 1 m up that is white for x < 0 and black for x > 0: the reflected edge is
/// blurred by the lobe. Returns the row of radiances, x from −1 to 1 m in 200 pixels.
fn glossy_edge(roughness: f32) -> Vec<f32> {
    let src = format!(
        "ambient = 1\n[render]\nwidth = 200\nheight = 2\n\
         [camera]\nprojection = \"orthographic\"\nposition = [0, 0.5, 0]\nlook_at = [0, 0, 0]\n\
         up = [0, 0, -1]\nview_height = 0.02\n\
         [material.gloss]\nreflect = 1\nroughness = {roughness}\nglossy_samples = 1024\n\
         [material.white]\ndiffuse = 1\n[material.black]\ndiffuse = 0\n\
         [[plane]]\nmaterial = \"gloss\"\n\
         [[box]]\ncenter = [-5, 1.05, 0]\nsize = [10, 0.1, 10]\nmaterial = \"white\"\n\
         [[box]]\ncenter = [5, 1.05, 0]\nsize = [10, 0.1, 10]\nmaterial = \"black\"\n"
    );
    let fb = render_reference(&parse(&src));
    (0..200).map(|x| fb.pixel(x, 0).x).collect()
}

/// The share of a Phong lobe cos^e θ about +y whose rays, from the floor point at `x`,
/// meet the ceiling y = 1 at x' < 0 — by midpoint integration over θ and φ, independent
/// of the tracer's sampling code.
fn lobe_share_white(exponent: f32, x: f32) -> f32 {
    let (nt, np) = (400, 400);
    let (mut white, mut all) = (0.0f64, 0.0f64);
    for i in 0..nt {
        let theta = (i as f64 + 0.5) / nt as f64 * std::f64::consts::FRAC_PI_2;
        let w = theta.cos().powf(exponent as f64) * theta.sin();
        for j in 0..np {
            let phi = (j as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
            all += w;
            if (x as f64) + theta.tan() * phi.cos() < 0.0 {
                white += w;
            }
        }
    }
    (white / all) as f32
}

#[test]
fn glossy_reflection_blurs_by_the_lobe_its_roughness_names() {
    let roughness = 0.3f32;
    let exponent = 2.0 / (roughness * roughness) - 2.0; // the documented mapping
    let row = glossy_edge(roughness);
    for px in [60usize, 80, 95, 105, 120, 140] {
        let x = -1.0 + (px as f32 + 0.5) / 100.0;
        let expected = lobe_share_white(exponent, x);
        assert!(
            (row[px] - expected).abs() < 0.03,
            "x = {x}: {} vs {expected}",
            row[px]
        );
    }
    // A mirror keeps the edge sharp.
    let mirror = glossy_edge(0.0);
    assert!(mirror[..100].iter().all(|&v| v == 1.0) && mirror[100..].iter().all(|&v| v == 0.0));
}

// ---------------------------------------------------------------------------------------
// Image textures

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("raypack-effects-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A floor 4 m × 4 m seen from above in 4 × 4 pixels, textured with `image` scaled so
/// that pixel (i, j) sees the centre of texel (i, j).
fn textured_floor(dir: &Path, file: &str) -> Result<Scene, String> {
    let src = format!(
        "ambient = 1\n[render]\nwidth = 4\nheight = 4\n\
         [camera]\nprojection = \"orthographic\"\nposition = [0, 5, 0]\nlook_at = [0, 0, 0]\n\
         up = [0, 0, -1]\nview_height = 4\n\
         [texture.photo]\nimage = {{ file = \"{file}\", scale = [0.25, 0.25], offset = [0.5, 0.5] }}\n\
         [material.photo]\ntexture = \"photo\"\n[[plane]]\nmaterial = \"photo\"\n"
    );
    let path = dir.join("floor.toml");
    std::fs::write(&path, src).unwrap();
    load_scene(&path).map_err(|e| e.to_string())
}

#[test]
fn image_texture_lookups_at_texel_centres_return_the_texel() {
    let dir = scratch("texture");
    let img = image::RgbImage::from_fn(4, 4, |x, y| {
        image::Rgb([(x * 60) as u8, (y * 80) as u8, 200])
    });
    img.save(dir.join("photo.png")).unwrap();
    let fb = render_reference(&textured_floor(&dir, "photo.png").unwrap());
    for j in 0..4 {
        for i in 0..4 {
            let p = img.get_pixel(i, j).0;
            let expected = Rgb::new(p[0] as f32, p[1] as f32, p[2] as f32) / 255.0;
            let expected = Rgb::new(
                srgb_decode(expected.x),
                srgb_decode(expected.y),
                srgb_decode(expected.z),
            );
            let got = fb.pixel(i, j);
            assert!(
                (got - expected).abs().max_element() < 1e-6,
                "({i}, {j}): {got} vs {expected}"
            );
        }
    }
}

#[test]
fn a_missing_texture_file_is_an_error_that_names_it() {
    let dir = scratch("missing");
    let e = textured_floor(&dir, "nowhere/photo.png").unwrap_err();
    assert!(
        e.contains("floor.toml:12:18: cannot load image `nowhere/photo.png`"),
        "{e}"
    );
    assert!(
        e.contains(&dir.join("nowhere/photo.png").display().to_string()),
        "{e}"
    );
}
