//! Every kind of bad scene input gets a clear error naming the file, the line and column
//! and what is wrong — never a panic (issue 2, "Scene format").

use std::path::Path;

use raypack::scene::{SceneError, load_scene, parse_scene};

/// A valid scene that each test breaks in one place.
const CAMERA: &str = "[camera]\nposition = [0, 1, 5]\nlook_at = [0, 1, 0]\nfov = 45\n";

/// The error of `source` (which must be invalid), as the CLI prints it, with its location.
fn error_of(source: &str) -> (String, Option<(usize, usize)>) {
    match parse_scene(source, Path::new("bad.toml")) {
        Ok(_) => panic!("scene should have been refused:\n{source}"),
        Err(e) => (e.to_string(), e.location()),
    }
}

/// Asserts the message names the file and location and contains `what`.
fn assert_error(source: &str, line: usize, column: usize, what: &str) {
    let (message, location) = error_of(source);
    assert_eq!(location, Some((line, column)), "{message}");
    assert!(
        message.starts_with(&format!("bad.toml:{line}:{column}: ")),
        "{message}"
    );
    assert!(message.contains(what), "expected `{what}` in:\n{message}");
}

#[test]
fn the_base_scene_is_valid() {
    let scene = parse_scene(CAMERA, Path::new("ok.toml")).unwrap();
    assert!(scene.objects.is_empty());
}

#[test]
fn not_toml() {
    let src = format!("{CAMERA}[[sphere]\nradius = 1\n");
    assert_error(&src, 5, 10, "not valid TOML");
}

#[test]
fn unknown_key() {
    let src = format!("{CAMERA}[[sphere]]\nradus = 1\n");
    assert_error(&src, 6, 1, "unknown field `radus`");
}

#[test]
fn wrong_type() {
    let src = format!("{CAMERA}[[sphere]]\nradius = \"big\"\n");
    assert_error(&src, 6, 10, "invalid type: string \"big\"");
}

#[test]
fn missing_field() {
    let src = format!("{CAMERA}[[sphere]]\ncenter = [0, 0, 0]\n");
    let (message, location) = error_of(&src);
    assert!(message.contains("missing field `radius`"), "{message}");
    assert_eq!(location.map(|l| l.0), Some(5), "{message}");
    // And a scene without a camera:
    let (message, _) = error_of("[[sphere]]\nradius = 1\n");
    assert!(message.contains("missing field `camera`"), "{message}");
}

#[test]
fn radius_not_positive() {
    let src = format!("{CAMERA}[[sphere]]\nradius = -0.5\n");
    assert_error(
        &src,
        6,
        10,
        "sphere radius must be greater than 0, got -0.5",
    );
    let src = format!("{CAMERA}[[sphere]]\nradius = 0\n");
    assert_error(&src, 6, 10, "sphere radius must be greater than 0, got 0");
    let src = format!("{CAMERA}[[cylinder]]\nradius = 0\n");
    assert_error(&src, 6, 10, "cylinder radius must be greater than 0");
    // A radius whose square overflows would make a sphere that nothing hits.
    let src = format!("{CAMERA}[[sphere]]\nradius = 1e30\n");
    assert_error(
        &src,
        6,
        10,
        "sphere radius 1000000000000000000000000000000 is too large",
    );
    // Shrunk by a transform, the object-space ray is longer: 1e18 fits alone, not so.
    let src = format!("{CAMERA}[[sphere]]\nradius = 1e18\n");
    parse_scene(&src, Path::new("ok.toml")).unwrap();
    let shrunk = format!("{src}transform = [{{ scale = 0.01 }}]\n");
    assert_error(
        &shrunk,
        6,
        10,
        "sphere radius 1000000000000000000 is too large",
    );
    let src = format!("{CAMERA}[[cylinder]]\nradius = 1e30\n");
    assert_error(
        &src,
        6,
        10,
        "cylinder radius 1000000000000000000000000000000 is too large",
    );
}

/// Values beyond f32's range are named as such, not as flat or collinear shapes.
#[test]
fn out_of_range_transforms_and_triangles_say_so() {
    let src = format!(
        "{CAMERA}[[sphere]]\nradius = 1\ntransform = [{{ scale = [1e20, 1e20, 1e-20] }}]\n"
    );
    assert_error(&src, 7, 13, "transform out of f32's range");
    let src = format!("{CAMERA}[[sphere]]\nradius = 1\ntransform = [{{ scale = 1e-15 }}]\n");
    assert_error(&src, 7, 13, "transform out of f32's range");
    let src = format!("{CAMERA}[[sphere]]\nradius = 1\ntransform = [{{ scale = [1, 1, 0] }}]\n");
    assert_error(&src, 7, 13, "singular transform (determinant 0)");
    let src =
        format!("{CAMERA}[[triangle]]\nvertices = [[-3e38, 0, 0], [3e38, 0, 0], [0, 3e38, 0]]\n");
    let (message, _) = error_of(&src);
    assert!(message.contains("its area overflows f32"), "{message}");
}

/// A camera whose view direction overflows would see only the background.
#[test]
fn camera_too_far_from_its_target() {
    let src = "[camera]\nposition = [3e38, 0, 0]\nlook_at = [-3e38, 0, 0]\n";
    assert_error(src, 1, 1, "camera position and look_at are too far apart");
}

/// An image scale beyond f32's precision would turn texel lookups into NaN.
#[test]
fn image_scale_too_large() {
    let src = format!("{CAMERA}[texture.t]\nimage = {{ file = \"a.png\", scale = [3e38, 1] }}\n");
    assert_error(&src, 6, 35, "image scale must be non-zero and at most 1e6");
}

#[test]
fn ior_not_positive() {
    let src = format!("{CAMERA}[material.glass]\ntransmit = 1\nior = 0\n");
    assert_error(&src, 7, 7, "ior must be greater than 0, got 0");
}

#[test]
fn fov_outside_the_open_interval() {
    for (fov, col) in [("0", 7), ("180", 7), ("-10", 7), ("200.5", 7)] {
        let src = CAMERA.replace("fov = 45", &format!("fov = {fov}"));
        assert_error(
            &src,
            4,
            col,
            "fov must lie strictly between 0 and 180 degrees",
        );
    }
}

#[test]
fn singular_transform() {
    let src = format!(
        "{CAMERA}[[box]]\ntransform = [{{ scale = [1, 0, 1] }}, {{ translate = [0, 1, 0] }}]\n"
    );
    assert_error(&src, 6, 13, "singular transform");
    // A zero scale in a group is caught at the group.
    let src =
        format!("{CAMERA}[[group]]\ntransform = [{{ scale = 0 }}]\n[[group.sphere]]\nradius = 1\n");
    assert_error(&src, 6, 13, "singular transform");
}

#[test]
fn unknown_material() {
    let src = format!(
        "{CAMERA}[material.red]\ndiffuse = [1, 0, 0]\n[[sphere]]\nradius = 1\nmaterial = \"blue\"\n"
    );
    assert_error(&src, 9, 12, "unknown material `blue` (defined: red)");
}

#[test]
fn absurd_resolution_or_sample_count_is_refused_with_the_estimated_memory() {
    // Refused at the [render] table, with the estimate and what makes it up.
    let src = format!("[render]\nwidth = 100000\nheight = 100000\n{CAMERA}");
    assert_error(
        &src,
        1,
        1,
        "the render needs an estimated 223.5 GiB of memory (image 223.5 GiB), more than \
         the limit of 8.0 GiB; make it smaller, or raise the limit with --memory-limit",
    );
    let src = format!("[render]\nheight = 0\n{CAMERA}");
    assert_error(&src, 2, 10, "image height must be at least 1 pixel");
    let src = format!("[render]\nsampler = \"random\"\nspp = 1000000\n{CAMERA}");
    let (message, location) = error_of(&src);
    assert_eq!(location, Some((1, 1)), "{message}");
    assert!(message.contains("samples 171.7 GiB"), "{message}");
    // Larger than u32: the TOML integer does not fit.
    let src = format!("[render]\nwidth = 99999999999\n{CAMERA}");
    let (message, location) = error_of(&src);
    assert_eq!(location, Some((2, 9)), "{message}");
}

#[test]
fn a_raised_memory_limit_admits_what_the_default_refuses() {
    use raypack::budget::Limits;
    use raypack::scene::parse_scene_within;
    // 10⁶ samples per pixel for a tile of 4 rows of 64 pixels per worker: ≥ 9 GiB.
    let src =
        format!("[render]\nwidth = 64\nheight = 64\nsampler = \"random\"\nspp = 1000000\n{CAMERA}");
    let path = Path::new("big.toml");
    assert!(parse_scene_within(&src, path, &Limits::default()).is_err());
    let raised = Limits { memory: 1 << 40 };
    assert!(parse_scene_within(&src, path, &raised).is_ok());
}

#[test]
fn a_scene_file_too_large_to_parse_is_refused_before_it_is_read() {
    use raypack::budget::Limits;
    use raypack::scene::load_scene_within;
    // A sparse file as large as a text of 10⁸ triangles (≈ 60 bytes each) is refused from
    // its size alone: nothing is read.
    let dir = std::env::temp_dir().join(format!("raypack-huge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("huge.toml");
    let file = std::fs::File::create(&path).unwrap();
    file.set_len(6_000_000_000).unwrap();
    let e = load_scene_within(&path, &Limits::default())
        .unwrap_err()
        .to_string();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        e.contains("huge.toml: the scene file needs an estimated 715.3 GiB of memory")
            && e.contains("(the file is 5.6 GiB)"),
        "{e}"
    );
}

#[test]
fn file_not_found() {
    let e = load_scene(Path::new("scenes/no-such-scene.toml")).unwrap_err();
    assert!(matches!(e, SceneError::Read { .. }));
    let message = e.to_string();
    assert!(
        message.starts_with("scenes/no-such-scene.toml: cannot read the scene file: "),
        "{message}"
    );
}

#[test]
fn further_range_checks_point_at_the_value() {
    let cases = [
        // (addition, line, column, message)
        (
            "[material.m]\ntransmit = 1.5\n",
            6,
            12,
            "transmit must lie in [0, 1]",
        ),
        (
            "[material.m]\ndiffuse = [0.8, 0.8, 0.8]\nreflect = 0.5\n",
            5,
            1,
            "must stay at most 1",
        ),
        (
            "[material.m]\ndiffuse = [1, -1, 0]\n",
            6,
            11,
            "must be finite and not negative",
        ),
        (
            "[[box]]\nsize = [1, 0, 1]\n",
            6,
            8,
            "box size must be greater than 0",
        ),
        (
            "[[plane]]\nnormal = [0, 0, 0]\n",
            6,
            10,
            "plane normal must be a non-zero vector",
        ),
        (
            "[[triangle]]\nvertices = [[0, 0, 0], [1, 1, 1], [2, 2, 2]]\n",
            5,
            1,
            "degenerate triangle",
        ),
        (
            "[render]\nsampler = \"bogus\"\n",
            6,
            11,
            "unknown sampler `bogus`",
        ),
        (
            "[material.m]\ntexture = \"wood\"\n",
            6,
            11,
            "unknown texture `wood` (none are defined)",
        ),
        (
            "[[group]]\ntransform = [{ rotate = { axis = [0, 0, 0], degrees = 5 } }]\n",
            6,
            13,
            "rotation axis",
        ),
    ];
    for (addition, line, column, what) in cases {
        assert_error(&format!("{CAMERA}{addition}"), line, column, what);
    }
    let src = CAMERA.replace("look_at = [0, 1, 0]", "look_at = [0, 1, 5]");
    assert_error(&src, 1, 1, "camera position and look_at coincide");
    let src = format!("{CAMERA}lens_samples = 0\n");
    assert_error(&src, 5, 16, "lens_samples must be 1 to 4096");
}

#[test]
fn groups_nest_at_most_64_deep() {
    let deep = |levels: usize| {
        let mut src = CAMERA.to_string();
        for depth in 1..=levels {
            src += &format!("[[{}]]\n", vec!["group"; depth].join("."));
        }
        src
    };
    assert!(parse_scene(&deep(64), Path::new("ok.toml")).is_ok());
    let (message, _) = error_of(&deep(65));
    assert!(
        message.contains("groups nest deeper than 64 levels"),
        "{message}"
    );
}

#[test]
fn radiance_that_could_overflow_to_infinity_is_refused() {
    // 3e38 ambient plus 3e38 from a light would be an infinite pixel.
    let src = format!("ambient = 3e38\n{CAMERA}");
    assert_error(
        &src,
        1,
        11,
        "ambient must be at most 1000000000 per channel, got [3000",
    );
    let src = format!("{CAMERA}[[light]]\nposition = [0, 5, 0]\ncolor = [1, 2e9, 1]\n");
    assert_error(
        &src,
        7,
        9,
        "light color must be at most 1000000000 per channel",
    );
    let src = format!("{CAMERA}[material.m]\nspecular = 1e10\n");
    assert_error(
        &src,
        6,
        12,
        "specular must be at most 1000000000 per channel",
    );
}

#[test]
fn texture_coordinates_must_be_finite() {
    let src = format!(
        "{CAMERA}[[triangle]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n\
         uv = [[0, 0], [nan, 0], [0, 1]]\n"
    );
    assert_error(&src, 5, 1, "triangle uv must be finite, got [NaN, 0]");
    let src = format!(
        "{CAMERA}[[mesh]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nfaces = [[0, 1, 2]]\n\
         uv = [[0, 0], [1, 0], [0, inf]]\n"
    );
    assert_error(&src, 5, 1, "mesh uv must be finite, got [0, inf]");
}

#[test]
fn nested_transforms_are_checked_together() {
    // `levels` groups, one in the other, each scaling by `scale`, around a sphere.
    let nested = |levels: usize, scale: &str| {
        let mut src = CAMERA.to_string();
        for depth in 1..=levels {
            let table = vec!["group"; depth].join(".");
            src += &format!("[[{table}]]\ntransform = [{{ scale = {scale} }}]\n");
        }
        src + &format!(
            "[[{}.sphere]]\nradius = 1\n",
            vec!["group"; levels].join(".")
        )
    };
    // Each group's 1e-9 alone is fine; two together already have a volume (1e-54)
    // below f32's range, and five an inverse beyond it.
    assert!(parse_scene(&nested(1, "1e-9"), Path::new("ok.toml")).is_ok());
    let (message, location) = error_of(&nested(5, "1e-9"));
    assert!(
        message.contains("with the transforms of the groups around it, this transform is singular"),
        "{message}"
    );
    // At the first group where the product fails: the second, whose 1e-18 has a
    // volume (1e-54) below f32's range.
    assert_eq!(location, Some((8, 13)), "{message}");
    // Five of 1e-2 are fine.
    assert!(parse_scene(&nested(5, "1e-2"), Path::new("ok.toml")).is_ok());
}

#[test]
fn a_scene_file_that_is_not_utf8_is_refused_at_the_byte() {
    let dir = std::env::temp_dir().join(format!("raypack-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("latin1.toml");
    let mut bytes = CAMERA.as_bytes().to_vec();
    bytes.extend_from_slice(b"# caf\xe9\n");
    std::fs::write(&path, &bytes).unwrap();
    let e = load_scene(&path).unwrap_err();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(e.location(), Some((5, 6)), "{e}");
    let message = e.to_string();
    assert!(
        message.contains("latin1.toml:5:6: the scene file is not UTF-8 text: byte 0xe9"),
        "{message}"
    );
}

#[test]
fn image_files_are_decoded_once_and_within_the_memory_limit() {
    use raypack::budget::{Estimate, Limits};
    use raypack::scene::load_scene_within;
    use raypack::texture::Texture;
    let dir = std::env::temp_dir().join(format!("raypack-images-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    image::RgbImage::from_pixel(256, 128, image::Rgb([200, 100, 50]))
        .save(dir.join("wood.png"))
        .unwrap();
    // Three textures of one file, as a colour; a height map of it, as data; the probe.
    let mut src = CAMERA.to_string();
    for name in ["a", "b", "c"] {
        src += &format!("[texture.{name}]\nimage = {{ file = \"wood.png\" }}\n");
    }
    src += "[material.m]\ntexture = \"a\"\nbump = { image = { file = \"wood.png\" } }\n";
    src += "[background]\nprobe = { file = \"wood.png\", mapping = \"latlong\" }\n";
    let path = dir.join("shared.toml");
    std::fs::write(&path, &src).unwrap();
    let scene = load_scene_within(&path, &Limits::default()).unwrap();
    let maps: Vec<_> = scene
        .textures
        .iter()
        .map(|t| match t {
            Texture::Image(image) => image.map.clone(),
            _ => unreachable!("three image textures"),
        })
        .collect();
    assert!(
        maps.windows(2)
            .all(|w| std::sync::Arc::ptr_eq(&w[0], &w[1]))
    );
    // The colour map and the data map (the probe shares the colour one).
    let texels = 256 * 128 * 12;
    assert_eq!(
        scene.image_maps().iter().map(|m| m.bytes()).sum::<u64>(),
        2 * texels
    );
    let estimate = Estimate::render(&scene, 1, 4);
    assert!(
        estimate
            .parts
            .contains(&("texture and probe images", 2 * texels))
    );
    // A limit the decoding would exceed refuses the file before it is decoded, where the
    // scene first names it (the background is read first).
    let limits = Limits { memory: 1 << 20 };
    let e = load_scene_within(&path, &limits).unwrap_err();
    std::fs::remove_dir_all(&dir).unwrap();
    let message = e.to_string();
    assert_eq!(e.location(), Some((15, 18)), "{message}");
    assert!(
        message.contains(
            "cannot load image `wood.png` (" 
        ) && message.contains(
            "256 × 128 pixels: the image file needs an estimated 1.2 MiB of memory (decoding 1.2 MiB)"
        ),
        "{message}"
    );
}

#[test]
fn an_image_too_large_for_a_samplers_32_bit_coordinates_is_refused() {
    // Adaptive keys its points on the finest lattice, 128 points a pixel across:
    // 7·10⁸ × 128 exceeds 2³².
    let src = format!("[render]\nwidth = 700000000\nheight = 1\nsampler = \"adaptive\"\n{CAMERA}");
    assert_error(
        &src,
        4,
        11,
        "a 700000000×1 image is too large for the `adaptive` sampler",
    );
    // Statistical numbers the pixels: 70000 × 70000 of them exceed 2³².
    let src =
        format!("[render]\nwidth = 70000\nheight = 70000\nsampler = \"statistical\"\n{CAMERA}");
    assert_error(&src, 4, 11, "too large for the `statistical` sampler");
    // Single keeps no such coordinates (this one is refused by its memory instead).
    let src = format!("[render]\nwidth = 700000000\nheight = 1\n{CAMERA}");
    let (message, _) = error_of(&src);
    assert!(
        message.contains("the render needs an estimated"),
        "{message}"
    );
}

/// Shape checks are relative to the shape's size: a triangle or an area light 10⁻⁶ across
/// is a shape (it was called collinear once), a sliver narrower than a millionth of its
/// length is nearly collinear whatever the order of its vertices, one 10⁻⁹ across is too
/// small for f32 arithmetic, and an area light whose edges' cross product overflows is
/// said to.
#[test]
fn small_shapes_are_shapes_and_slivers_are_not() {
    let base = std::fs::read_to_string("scenes/scene3.toml").unwrap();
    let with = |extra: &str| format!("{base}{extra}");
    let triangle = |v: &str| {
        with(&format!(
            "[[triangle]]\nvertices = {v}\nmaterial = \"blue\"\n"
        ))
    };
    for ok in [
        triangle("[[0, 0, 0], [1e-6, 0, 0], [0, 1e-6, 0]]"),
        with("[[area_light]]\ncenter = [0, 4, 0]\nu = [1e-5, 0, 0]\nv = [0, 0, 1e-5]\n"),
    ] {
        parse_scene(&ok, Path::new("small.toml")).unwrap();
    }
    for (text, what) in [
        (
            triangle("[[0, 0, 0], [1e6, 0, 0], [2e6, 1e-6, 0]]"),
            "degenerate triangle: its vertices are collinear, or nearly",
        ),
        // A needle 2·10⁶ long and 1 wide, whichever vertex comes first.
        (
            triangle("[[0, 0, 0], [2e6, 0, 0], [0, 1, 0]]"),
            "degenerate triangle: its vertices are collinear, or nearly",
        ),
        (
            triangle("[[2e6, 0, 0], [0, 1, 0], [0, 0, 0]]"),
            "degenerate triangle: its vertices are collinear, or nearly",
        ),
        (
            with("[[area_light]]\ncenter = [0, 4, 0]\nu = [0, 1e20, 1e20]\nv = [1, 2e20, 1e20]\n"),
            "area light edges u and v are too long",
        ),
        (
            with("[[area_light]]\ncenter = [0, 4, 0]\nu = [1e10, 0, 0]\nv = [0, 0, 1e10]\n"),
            "area light edges u and v are too long",
        ),
        (
            triangle("[[0, 0, 0], [1e-9, 0, 0], [0, 1e-9, 0]]"),
            "degenerate triangle: it is too small for f32 arithmetic",
        ),
        (
            with("[[area_light]]\ncenter = [0, 4, 0]\nu = [1, 0, 0]\nv = [1, 1e-7, 0]\n"),
            "area light edges u and v must span a rectangle",
        ),
        (
            with("[[area_light]]\ncenter = [0, 4, 0]\nu = [1e-9, 0, 0]\nv = [0, 0, 1e-9]\n"),
            "area light is too small for f32 arithmetic",
        ),
    ] {
        let e = parse_scene(&text, Path::new("small.toml")).unwrap_err();
        assert!(e.to_string().contains(what), "{e}");
    }
}

/// A sampler's parameter that is wrong is pointed at on its own line, not at the
/// sampler's name; an unknown sampler at its name.
#[test]
fn sampler_errors_point_at_the_parameter_at_fault() {
    let cases = [
        (
            "sampler = \"adaptive\"\nrefine_depth = 7",
            3,
            16,
            "refinement depth must be 1 to 6, got 7",
        ),
        (
            "sampler = \"statistical\"\nspp = 2",
            3,
            7,
            "maximum count must be at least 4, got 2",
        ),
        (
            "sampler = \"adaptive\"\nthreshold = -1",
            3,
            13,
            "threshold must be greater than 0",
        ),
        (
            "sampler = \"single\"\nthreshold = 0.2",
            3,
            13,
            "the single sampler takes no threshold",
        ),
        (
            "sampler = \"grid4\"\nspp = 8",
            3,
            7,
            "always takes 16 samples per pixel",
        ),
        (
            "spp = 8\nsampler = \"bogus\"",
            3,
            11,
            "unknown sampler `bogus`",
        ),
    ];
    for (render, line, column, what) in cases {
        let src = format!("[render]\n{render}\n{CAMERA}");
        assert_error(&src, line, column, what);
    }
}
