//! The `raypack` binary end to end: defaults, flags, `--stats json`, output formats, and
//! that bad input is a clear error with a non-zero exit that leaves files alone.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use image::RgbImage;

fn raypack(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_raypack"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the raypack binary runs")
}

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("raypack-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .display()
        .to_string()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs raypack with `args` in `dir`, sends it SIGINT (Ctrl-C) after `after_ms`
/// milliseconds, and returns what it left when it stopped.
fn interrupted(dir: &Path, args: &[&str], after_ms: u64) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_raypack"))
        .current_dir(dir)
        .args(args)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(after_ms));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    child.wait_with_output().unwrap()
}

/// Renders scene 5 under `sampler` (and `more` flags) with `--partial` into `out.png` in
/// `dir`, stops it with Ctrl-C after `after_ms` milliseconds, and checks that it says so
/// and wrote the whole partial image, of `size`; returns that image.
fn stopped_with_partial(
    dir: &Path,
    sampler: &str,
    more: &[&str],
    after_ms: u64,
    size: (u32, u32),
) -> RgbImage {
    let s5 = scene("scene5.toml");
    let mut args = vec![
        "render",
        &s5,
        "-o",
        "out.png",
        "--sampler",
        sampler,
        "--partial",
    ];
    args.extend_from_slice(more);
    let out = interrupted(dir, &args, after_ms);
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("the finished part is in out.partial.png"),
        "{}",
        stderr(&out)
    );
    let img = image::open(dir.join("out.partial.png")).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), size);
    img
}

/// Every ray of a `--stats json` object's `rays`: camera, shadow, reflection, refraction.
fn all_rays(stats: &serde_json::Value) -> u64 {
    ["primary", "shadow", "reflection", "refraction"]
        .iter()
        .map(|k| {
            stats["rays"][k]
                .as_u64()
                .unwrap_or_else(|| panic!("rays.{k}"))
        })
        .sum()
}

/// `--repeat 3` renders three times and reports the fastest: `seconds.render` is the
/// least of the three `renders`, the rays per second are over it, the rays are those of
/// one render, and the image is the one a single render writes, byte for byte.
#[test]
fn repeat_reports_the_fastest_render_and_writes_the_image_once() {
    let dir = scratch("repeat");
    let s3 = scene("scene3.toml");
    let size = ["--width", "40", "--height", "30"];
    let run = |out: &str, more: &[&str]| {
        let mut args = vec!["render", &s3, "-o", out, "--stats", "json"];
        args.extend_from_slice(&size);
        args.extend_from_slice(more);
        let o = raypack(&dir, &args);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let once = run("once.png", &[]);
    let thrice = run("thrice.png", &["--repeat", "3"]);
    let renders: Vec<f64> = thrice["renders"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_f64().unwrap())
        .collect();
    assert_eq!(renders.len(), 3);
    assert!(renders.iter().all(|&r| r > 0.0));
    let fastest = renders.iter().copied().fold(f64::INFINITY, f64::min);
    let render = thrice["seconds"]["render"].as_f64().unwrap();
    assert_eq!(render, fastest);
    assert!(thrice["seconds"]["total"].as_f64().unwrap() >= renders.iter().sum::<f64>());
    assert_eq!(thrice["rays"], once["rays"]);
    let all = thrice["passes"]["intersect"]["rays"].as_u64().unwrap();
    assert_eq!(all, once["passes"]["intersect"]["rays"].as_u64().unwrap());
    let mrays = thrice["mrays_per_s"].as_f64().unwrap();
    assert!((mrays - all_rays(&thrice) as f64 / render / 1e6).abs() <= 1e-9 * mrays);
    let bytes = |f: &str| std::fs::read(dir.join(f)).unwrap();
    assert_eq!(bytes("once.png"), bytes("thrice.png"));

    let out = raypack(&dir, &["render", &s3, "-o", "none.png", "--repeat", "0"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("--repeat"), "{}", stderr(&out));
    assert!(!dir.join("none.png").exists());
}

#[test]
fn render_without_a_scene_writes_scene3_png() {
    let dir = scratch("default");
    let out = raypack(&dir, &["render", "--width", "64", "--height", "48"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let img = image::open(dir.join("scene3.png")).unwrap();
    assert_eq!((img.width(), img.height()), (64, 48));
}

#[test]
fn stats_json_has_the_documented_keys() {
    let dir = scratch("stats");
    let s4 = scene("scene4.toml");
    let out = raypack(
        &dir,
        &[
            "render", &s4, "-o", "four.png", "--width", "40", "--height", "30", "--stats", "json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["width"], 40);
    assert_eq!(v["height"], 30);
    assert_eq!(v["samples"], 40 * 30);
    assert_eq!(v["rays"]["primary"], 40 * 30);
    for key in ["shadow", "reflection", "refraction"] {
        assert!(v["rays"][key].is_u64(), "rays.{key}");
    }
    assert!(v["rays"]["reflection"].as_u64().unwrap() > 0);
    let seconds = &v["seconds"];
    let part = |k: &str| seconds[k].as_f64().unwrap_or_else(|| panic!("seconds.{k}"));
    assert!(part("render") > 0.0 && part("load") >= 0.0 && part("write") > 0.0);
    assert!(part("total") >= part("load") + part("render") + part("write"));
    // All rays over the render's time.
    let mrays = v["mrays_per_s"].as_f64().unwrap();
    assert!((mrays - all_rays(&v) as f64 / part("render") / 1e6).abs() <= 1e-9 * mrays);
    // One render, so the list of renders' times is that one.
    assert_eq!(v["renders"], serde_json::json!([part("render")]));
    assert_eq!(v["scene"], s4.as_str());
    assert_eq!(v["sampler"], "single");
    assert!(v["threads"].as_u64().unwrap() >= 1);
    // The packet tracer (the default) reports its passes and lane occupancy.
    assert_eq!(v["tracer"], "packet");
    assert!([1, 4, 8, 16].contains(&v["simd_width"].as_u64().unwrap()));
    assert_eq!(v["vector_math"], raypack::math::VECTOR_MATH);
    assert!(v["isa"]["cpu"].is_array() && v["isa"]["build"].is_array());
    let passes = &v["passes"];
    for pass in [
        "sample",
        "camera",
        "intersect",
        "shade",
        "occlude",
        "reconstruct",
    ] {
        assert!(passes[pass]["seconds"].as_f64().unwrap() >= 0.0, "{pass}");
    }
    assert_eq!(passes["camera"]["rays"], 40 * 30);
    // Every ray is intersected once: camera rays and their bounces.
    let r = &v["rays"];
    let traced = ["primary", "reflection", "refraction"].map(|k| r[k].as_u64().unwrap());
    assert_eq!(
        passes["intersect"]["rays"].as_u64().unwrap(),
        traced.iter().sum::<u64>()
    );
    assert_eq!(passes["occlude"]["rays"], r["shadow"]);
    // Packets of the floor at least are shaded lane-wise (the width is never 1 here).
    let lanewise = passes["shade_lanewise"].as_u64().unwrap();
    assert!(lanewise > 0 && lanewise <= passes["shade"]["rays"].as_u64().unwrap());
    // Scene 4's mirrors spawn lane-wise; no more rays than were spawned in all.
    let spawned = passes["spawned_lanewise"].as_u64().unwrap();
    let secondary = r["reflection"].as_u64().unwrap() + r["refraction"].as_u64().unwrap();
    assert!(
        spawned > 0 && spawned <= secondary,
        "{spawned} of {secondary}"
    );
    for occupancy in ["intersect_occupancy", "occlude_occupancy"] {
        for kind in ["primary", "secondary"] {
            let o = &passes[occupancy][kind];
            let ratio = o["ratio"].as_f64().unwrap();
            assert!(ratio > 0.0 && ratio <= 1.0, "{occupancy}.{kind}: {o}");
            let (active, issued) = (o["active_lanes"].as_u64(), o["issued_lanes"].as_u64());
            let (active, issued) = (active.unwrap(), issued.unwrap());
            assert!(active <= issued, "{occupancy}.{kind}: {o}");
            assert!((ratio - active as f64 / issued as f64).abs() < 1e-12);
        }
    }

    // The reference tracer shoots the same rays and has no passes.
    let out = raypack(
        &dir,
        &[
            "render",
            &s4,
            "-o",
            "four.png",
            "--width",
            "40",
            "--height",
            "30",
            "--stats",
            "json",
            "--tracer",
            "reference",
        ],
    );
    let w: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(w["tracer"], "reference");
    assert_eq!(w["simd_width"], 1);
    assert!(w["passes"].is_null());
    assert_eq!(w["rays"], v["rays"]);
}

/// A scene without mirrors or glass issues no secondary lanes: its secondary occupancy
/// is none (`null`, "—" in the text), not a full one, while its primary one is measured.
#[test]
fn stats_give_no_occupancy_where_no_lanes_were_issued() {
    let dir = scratch("stats-no-secondary");
    let s5 = scene("scene5.toml");
    let size = ["--width", "32", "--height", "24"];
    let out = raypack(
        &dir,
        &[
            &["render", &s5, "-o", "five.png", "--stats", "json"],
            &size[..],
        ]
        .concat(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["rays"]["reflection"], 0);
    assert_eq!(v["rays"]["refraction"], 0);
    for occupancy in ["intersect_occupancy", "occlude_occupancy"] {
        let o = &v["passes"][occupancy];
        assert_eq!(o["secondary"]["issued_lanes"], 0, "{occupancy}");
        assert!(o["secondary"]["ratio"].is_null(), "{occupancy}: {o}");
        let primary = o["primary"]["ratio"].as_f64().unwrap();
        assert!(primary > 0.0 && primary <= 1.0, "{occupancy}: {o}");
    }
    let out = raypack(
        &dir,
        &[&["render", &s5, "-o", "five.png", "--stats"], &size[..]].concat(),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("lane occupancy: "))
        .unwrap();
    assert!(
        line.contains("— secondary; occlude ") && line.ends_with("— secondary"),
        "{line}"
    );
}

/// `--stats` without a format prints the same facts as text: the header (size, tracer,
/// sampler, threads), the rays, the repeats, the packet width and the passes.
#[test]
fn stats_text_reports_the_render() {
    let dir = scratch("stats-text");
    let s3 = scene("scene3.toml");
    let args = [
        "render",
        &s3,
        "-o",
        "out.png",
        "--width",
        "40",
        "--height",
        "30",
        "--threads",
        "1",
        "--simd",
        "4",
        "--repeat",
        "2",
        "--stats",
    ];
    let out = raypack(&dir, &args);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].ends_with("out.png: 40×30, packet tracer, single sampler, 1 thread"),
        "{text}"
    );
    assert!(lines[1].starts_with("rays: 1200 primary, "), "{text}");
    assert!(lines[2].starts_with("time: "), "{text}");
    assert!(
        lines[3].starts_with("repeat: the fastest of 2 renders"),
        "{text}"
    );
    assert!(lines[4].starts_with("simd: 4 lanes; "), "{text}");
    for pass in [
        "sample",
        "camera",
        "intersect",
        "shade",
        "occlude",
        "reconstruct",
    ] {
        assert!(
            lines.iter().any(|l| l.trim_start().starts_with(pass)),
            "{pass}: {text}"
        );
    }
    assert!(
        lines
            .last()
            .unwrap()
            .starts_with("lane occupancy: intersect "),
        "{text}"
    );
}

#[test]
fn sampler_flags_change_the_sample_count() {
    let dir = scratch("sampler");
    let s3 = scene("scene3.toml");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "render", &s3, "--width", "8", "--height", "6", "--stats", "json",
        ];
        args.extend_from_slice(extra);
        let out = raypack(&dir, &args);
        assert!(out.status.success(), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["samples"].as_u64().unwrap()
    };
    assert_eq!(run(&["--sampler", "rgss"]), 48 * 4);
    assert_eq!(run(&["--sampler", "random", "--spp", "3"]), 48 * 3);
    assert_eq!(run(&["--sampler", "grid4", "--threads", "1"]), 48 * 16);
}

#[test]
fn hdr_and_exr_hold_linear_floats() {
    let dir = scratch("float");
    let s3 = scene("scene3.toml");
    for name in ["out.hdr", "out.exr"] {
        let out = raypack(
            &dir,
            &["render", &s3, "-o", name, "--width", "16", "--height", "12"],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        let img = image::open(dir.join(name)).unwrap().into_rgb32f();
        // The top-left pixel sees the sky, (0.55, 0.7, 0.9) in linear RGB.
        let sky = img.get_pixel(0, 0).0;
        let tolerance = if name.ends_with("hdr") { 0.01 } else { 0.0 };
        for (got, want) in sky.iter().zip([0.55, 0.7, 0.9]) {
            assert!((got - want).abs() <= tolerance, "{name}: {sky:?}");
        }
    }
    // Radiance above 1 is kept, not clamped: a sky of (2.5, 40, 0.3).
    let text = "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\n\
                [background]\ncolor = [2.5, 40, 0.3]\n";
    std::fs::write(dir.join("bright.toml"), text).unwrap();
    for name in ["bright.hdr", "bright.exr"] {
        let args = [
            "render",
            "bright.toml",
            "-o",
            name,
            "--width",
            "4",
            "--height",
            "3",
        ];
        let out = raypack(&dir, &args);
        assert!(out.status.success(), "{}", stderr(&out));
        let img = image::open(dir.join(name)).unwrap().into_rgb32f();
        // RGBE keeps 8 bits of mantissa to the largest channel's exponent: 40 < 2⁶, so
        // steps of 64/256, which the encoder truncates to.
        let tolerance = if name.ends_with("hdr") { 0.25 } else { 0.0 };
        for p in img.pixels() {
            for (got, want) in p.0.iter().zip([2.5, 40.0, 0.3]) {
                assert!((got - want).abs() <= tolerance, "{name}: {:?}", p.0);
            }
        }
    }
}

#[test]
fn a_bad_scene_is_a_located_error_and_leaves_the_old_image() {
    let dir = scratch("bad");
    std::fs::write(
        dir.join("bad.toml"),
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 400\n",
    )
    .unwrap();
    std::fs::write(dir.join("bad.png"), b"previous render").unwrap();
    let out = raypack(&dir, &["render", "bad.toml"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.starts_with("error: bad.toml:4:7: fov must lie strictly between 0 and 180"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        std::fs::read(dir.join("bad.png")).unwrap(),
        b"previous render"
    );
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        2,
        "no stray files"
    );
}

/// The memory limit applies to the render the flags make: a scene too large at its own
/// settings renders at a size the flags bring within the limit, and is refused without.
#[test]
fn flags_can_bring_a_scene_within_the_memory_limit() {
    let dir = scratch("overrides-limit");
    let text = "[render]\nwidth = 100000\nheight = 100000\nsampler = \"random\"\nspp = 100000\n\
                [camera]\nposition = [0, 1, 5]\nlook_at = [0, 0, 0]\n";
    std::fs::write(dir.join("big.toml"), text).unwrap();
    let small = ["--width", "16", "--height", "12", "--spp", "4"];
    let out = raypack(
        &dir,
        &[&["render", "big.toml", "-o", "small.png"], &small[..]].concat(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(image::open(dir.join("small.png")).unwrap().width(), 16);
    let out = raypack(&dir, &["render", "big.toml", "-o", "big.png"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("big.toml: the render needs an estimated"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.join("big.png").exists());
}

/// What an output replaces is respected: a read-only file is refused before the render;
/// a private file stays private; a symbolic link stays a link, its file replaced; a
/// scene file is never its own output (`pic.png` holding a scene, say, whose default
/// output is its own name); a name long enough that the temporary file's decoration
/// would pass 255 bytes still writes.
#[test]
fn an_output_keeps_its_permissions_links_and_scene() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("output-kept");
    let s3 = scene("scene3.toml");
    let small = ["--width", "8", "--height", "6"];
    let render_to = |output: &str| {
        let mut args = vec!["render", &s3, "-o", output];
        args.extend(small);
        raypack(&dir, &args)
    };
    let mode = |name: &str| {
        let m = std::fs::metadata(dir.join(name)).unwrap();
        m.permissions().mode() & 0o777
    };
    let set_mode = |name: &str, mode: u32| {
        let p = std::fs::Permissions::from_mode(mode);
        std::fs::set_permissions(dir.join(name), p).unwrap();
    };

    std::fs::write(dir.join("ro.png"), b"kept").unwrap();
    set_mode("ro.png", 0o444);
    let out = render_to("ro.png");
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("cannot write ro.png: the file is read-only"));
    assert_eq!(std::fs::read(dir.join("ro.png")).unwrap(), b"kept");

    std::fs::write(dir.join("private.png"), b"old").unwrap();
    set_mode("private.png", 0o600);
    assert!(render_to("private.png").status.success());
    assert_eq!(mode("private.png"), 0o600);
    assert!(image::open(dir.join("private.png")).is_ok());

    std::fs::write(dir.join("target.png"), b"old").unwrap();
    std::os::unix::fs::symlink("target.png", dir.join("link.png")).unwrap();
    assert!(render_to("link.png").status.success());
    let link = std::fs::symlink_metadata(dir.join("link.png")).unwrap();
    assert!(link.file_type().is_symlink(), "the link stays a link");
    assert!(
        image::open(dir.join("target.png")).is_ok(),
        "its file is the image"
    );

    std::fs::copy(&s3, dir.join("pic.png")).unwrap();
    let scene_text = std::fs::read(dir.join("pic.png")).unwrap();
    let mut args = vec!["render", "pic.png"];
    args.extend(small);
    let out = raypack(&dir, &args);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("pic.png: the output would replace the scene file itself"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read(dir.join("pic.png")).unwrap(), scene_text);

    // A scene whose name is not UTF-8 gives its default output that name's bytes.
    {
        use std::ffi::OsStr;
        use std::os::unix::ffi::OsStrExt;
        let name = OsStr::from_bytes(b"sc\xffene.toml");
        std::fs::copy(&s3, dir.join(name)).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_raypack"))
            .current_dir(&dir)
            .arg("render")
            .arg(name)
            .args(small)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(image::open(dir.join(OsStr::from_bytes(b"sc\xffene.png"))).is_ok());
    }

    let long = format!("{}.png", "a".repeat(250));
    assert!(
        render_to(&long).status.success(),
        "{}",
        stderr(&render_to(&long))
    );
    assert!(image::open(dir.join(&long)).is_ok());
    let hidden = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with('.')
        })
        .count();
    assert_eq!(hidden, 0, "no temporary file left");
}

/// An output that cannot be written is refused before the render, naming the path the
/// user gave (not the hidden temporary file), and nothing is left behind.
#[test]
fn an_unwritable_output_is_refused_before_rendering() {
    let dir = scratch("output-place");
    let s3 = scene("scene3.toml");
    std::fs::create_dir(dir.join("folder.png")).unwrap();
    let cases = [
        (
            "nowhere/x.png",
            "cannot write nowhere/x.png: there is no folder nowhere",
        ),
        ("folder.png", "cannot write folder.png: it is a folder"),
    ];
    for (output, what) in cases {
        let out = raypack(
            &dir,
            &["render", &s3, "--width", "8", "--height", "6", "-o", output],
        );
        assert_eq!(out.status.code(), Some(1), "{output}");
        let err = stderr(&out);
        assert!(err.contains(what), "{output}: {err}");
        assert!(!err.contains(".tmp"), "{err}");
    }
    let out = raypack(&dir, &["probe", "--width", "1", "-o", "sky.hdr"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.contains("--width 1 makes a lat-long probe half as high, 0 pixels"),
        "{err}"
    );
    let out = raypack(&dir, &["probe", "--width", "8", "-o", "nowhere/sky.hdr"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("there is no folder nowhere"),
        "{}",
        stderr(&out)
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["folder.png"]);
}

/// A scene "file" without a size (a device, a pipe) is read only up to what the memory
/// limit allows; an error on a stderr that is closed is still exit status 1, no panic.
#[cfg(unix)]
#[test]
fn endless_scene_files_and_closed_stderr_fail_cleanly() {
    let dir = scratch("endless");
    let out = raypack(&dir, &["render", "/dev/zero", "--memory-limit", "1M"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.contains(
            "/dev/zero: the scene file has more than the 8.0 KiB that the memory \
                      limit of 1.0 MiB lets raypack parse"
        ),
        "{err}"
    );
    // A pipe whose reader is gone before raypack starts: its error message meets EPIPE.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let status = Command::new(env!("CARGO_BIN_EXE_raypack"))
        .current_dir(&dir)
        .args(["render", "nowhere.toml"])
        .stderr(writer)
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(1));
}

#[test]
fn missing_scene_file_and_bad_flags_fail_cleanly() {
    let dir = scratch("flags");
    let s3 = scene("scene3.toml");
    let cases: [(&[&str], &str); 15] = [
        (
            &["render", &s3, "--threads", "5000"],
            "5000 worker threads: at most 1024",
        ),
        (
            &["render", &s3, "--threads=many"],
            "'many' is not a number of threads",
        ),
        (
            &["render", &s3, "--simd", "5"],
            "--simd 5: a packet has 1, 4, 8 or 16 lanes",
        ),
        (
            &["render", &s3, "--simd", "8", "--tracer", "reference"],
            "--simd: the reference tracer has no packets",
        ),
        (
            &["render", &s3, "--tile-rows", "0"],
            "--tile-rows must be at least 1",
        ),
        (
            &["render", &s3, "--width", "abc"],
            "invalid value 'abc' for '--width <WIDTH>'",
        ),
        (&["render", &s3, "--bogus"], "unexpected argument '--bogus'"),
        (
            &["render", &s3, "--width", "100000", "--height", "100000"],
            "scene3.toml: the render needs an estimated 223.6 GiB of memory (image 223.5 GiB)",
        ),
        (
            &[
                "render",
                &s3,
                "--sampler",
                "random",
                "--spp",
                "1000",
                "--memory-limit",
                "100M",
                "--threads",
                "2",
            ],
            "201.1 MiB of memory (samples 175.8 MiB, ray queues 18.3 MiB, image 7.0 MiB), \
             more than the limit of 100.0 MiB",
        ),
        (
            &["render", &s3, "--memory-limit", "8X"],
            "`8X`: unknown unit `X` (use K, M, G or T)",
        ),
        (
            &["render", "nowhere.toml"],
            "nowhere.toml: cannot read the scene file",
        ),
        (&["render", &s3, "-o", "x.jpg"], "unknown image format"),
        (
            &["render", &s3, "--width", "0"],
            "--width: image width must be at least 1 pixel",
        ),
        (
            &["render", &s3, "--spp", "0"],
            "--spp: sample count must be at least 1 per pixel",
        ),
        (
            &["render", &s3, "--sampler", "rgss", "--spp", "7"],
            "always takes 4 samples",
        ),
    ];
    for (args, what) in cases {
        let out = raypack(&dir, args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = stderr(&out);
        assert!(err.contains(what), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "nothing written"
    );
}

#[test]
fn probe_writes_a_lat_long_sky() {
    let dir = scratch("probe");
    let out = raypack(&dir, &["probe", "-o", "sky.hdr", "--width", "64"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let img = image::open(dir.join("sky.hdr")).unwrap().into_rgb32f();
    assert_eq!((img.width(), img.height()), (64, 32));
    // The top row is sky (blue-dominant), the bottom row ground, and the sun far brighter.
    let (top, bottom) = (img.get_pixel(32, 0).0, img.get_pixel(32, 31).0);
    assert!(
        top[2] > top[0] && bottom[0] > bottom[2],
        "{top:?} {bottom:?}"
    );
    assert!(img.pixels().any(|p| p.0[0] > 10.0), "a sun");
    // Each command names the extensions it writes, whatever the wrong one given.
    for (args, what) in [
        (
            ["probe", "-o", "sky.png"],
            "sky.png: a probe holds HDR radiance; the output must end in .hdr or .exr",
        ),
        (
            ["probe", "-o", "sky"],
            "sky: a probe holds HDR radiance; the output must end in .hdr or .exr",
        ),
        (
            ["samplers", "-o", "s.hdr"],
            "s.hdr: figures are written as PNG; the output must end in .png",
        ),
        (
            ["samplers", "-o", "s"],
            "s: figures are written as PNG; the output must end in .png",
        ),
    ] {
        let out = raypack(&dir, &args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert!(stderr(&out).contains(what), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn samplers_and_aa_write_their_figures() {
    let dir = scratch("figures");
    let out = raypack(&dir, &["samplers", "-o", "patterns.png"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let img = image::open(dir.join("patterns.png")).unwrap();
    assert_eq!((img.width(), img.height()), (1000, 400));
    // A small scene so the ten renders stay quick.
    std::fs::write(
        dir.join("tiny.toml"),
        "[render]\nwidth = 24\nheight = 16\n[camera]\nposition = [0, 1, 5]\nlook_at = [0, 1, 0]\n\
         [[sphere]]\ncenter = [0, 1, 0]\nradius = 1\n",
    )
    .unwrap();
    let out = raypack(
        &dir,
        &[
            "aa",
            "tiny.toml",
            "--crop",
            "4,4,8,6",
            "--zoom",
            "2",
            "-o",
            "aa",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    for name in ["single", "quincunx", "adaptive", "statistical"] {
        let crop = image::open(dir.join(format!("aa/aa-{name}.png"))).unwrap();
        assert_eq!((crop.width(), crop.height()), (16, 12));
    }
    let grid = image::open(dir.join("aa/aa-tiny-grid.png")).unwrap();
    assert_eq!((grid.width(), grid.height()), (5 * 16 + 4 * 6, 2 * 12 + 6));
    let out = raypack(&dir, &["aa", "tiny.toml", "--crop", "20,4,8,6"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("does not lie inside the 24×16 image"));
    // A scene named after a sampler keeps that sampler's crop beside the grid.
    std::fs::copy(dir.join("tiny.toml"), dir.join("single.toml")).unwrap();
    let args = [
        "aa",
        "single.toml",
        "--crop",
        "4,4,8,6",
        "--zoom",
        "2",
        "-o",
        "named",
    ];
    let out = raypack(&dir, &args);
    assert!(out.status.success(), "{}", stderr(&out));
    let crop = image::open(dir.join("named/aa-single.png")).unwrap();
    assert_eq!((crop.width(), crop.height()), (16, 12));
    let grid = image::open(dir.join("named/aa-single-grid.png")).unwrap();
    assert_eq!(grid.width(), 5 * 16 + 4 * 6);
}

/// The bytes of a size as an estimate prints it: `3.2 MiB`.
fn bytes_of(printed: &str) -> f64 {
    let (number, unit) = printed.split_once(' ').unwrap();
    let power = ["B", "KiB", "MiB", "GiB"]
        .iter()
        .position(|u| *u == unit)
        .unwrap();
    number.parse::<f64>().unwrap() * 1024f64.powi(power as i32)
}

/// The estimate a refusal names: `… needs an estimated 3.2 MiB of memory …`.
fn estimate_in(message: &str) -> f64 {
    let after = message.split("needs an estimated ").nth(1).expect(message);
    let printed: String = after.split(' ').take(2).collect::<Vec<_>>().join(" ");
    bytes_of(&printed)
}

#[test]
fn aa_checks_each_samplers_render_against_the_memory_limit() {
    let dir = scratch("aa-memory");
    std::fs::write(
        dir.join("wide.toml"),
        "[render]\nwidth = 400\nheight = 300\n[camera]\nposition = [0, 1, 5]\n\
         look_at = [0, 1, 0]\n[[sphere]]\ncenter = [0, 1, 0]\nradius = 1\n",
    )
    .unwrap();
    // What `render` estimates under `single` (the scene's, checked at its loading) and,
    // with a limit above that, under `adaptive`.
    let refusal = |sampler: &str, limit: &str| {
        let args = [
            "render",
            "wide.toml",
            "--sampler",
            sampler,
            "--memory-limit",
            limit,
        ];
        estimate_in(&stderr(&raypack(&dir, &args)))
    };
    let single = refusal("single", "1M");
    let adaptive = refusal("adaptive", &format!("{}", (single * 1.1) as u64));
    assert!(adaptive > 2.0 * single, "{single} {adaptive}");
    // A limit between the two: `aa` loads the scene and refuses adaptive before it
    // renders any sampler.
    let limit = format!("{}", ((single + adaptive) / 2.0) as u64);
    let args = [
        "aa",
        "wide.toml",
        "--memory-limit",
        &limit,
        "--crop",
        "0,0,4,4",
        "-o",
        "aa",
    ];
    let out = raypack(&dir, &args);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("wide.toml under `adaptive`: the render needs an estimated"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.join("aa").exists(), "not even its folder made");
}

#[test]
fn sampler_flags_are_checked_where_they_apply() {
    let dir = scratch("sampler-flags");
    let s3 = scene("scene3.toml");
    let cases: [(&[&str], &str); 4] = [
        (
            &["--sampler", "adaptive", "--spp", "16"],
            "error: --spp: the adaptive sampler takes no sample count",
        ),
        (
            &["--sampler", "grid4", "--threshold", "0.2"],
            "the grid4 sampler takes no threshold",
        ),
        (
            &["--sampler", "adaptive", "--refine-depth", "9"],
            "adaptive refinement depth must be 1 to 6",
        ),
        (
            &[
                "--sampler",
                "adaptive",
                "--refine-depth",
                "6",
                "--width",
                "160",
                "--height",
                "120",
                "--threads",
                "2",
            ],
            "needs an estimated 10.6 GiB of memory (samples 10.5 GiB, ray queues 18.3 MiB)",
        ),
    ];
    for (flags, what) in cases {
        let mut args = vec!["render", s3.as_str()];
        args.extend_from_slice(flags);
        let out = raypack(&dir, &args);
        assert_eq!(out.status.code(), Some(1), "{flags:?}");
        assert!(stderr(&out).contains(what), "{flags:?}: {}", stderr(&out));
    }
}

/// Ctrl-C while the scene is still loading ends raypack at once, leaving every file as
/// it was: it is not held until the render starts. The scene is a named pipe that the
/// test opens only once raypack has opened it to read (an open to write that does not
/// wait fails until then) and never writes, so the load waits on it for as long as the
/// test likes.
#[test]
fn ctrl_c_during_the_load_ends_raypack_at_once() {
    use std::os::unix::fs::OpenOptionsExt;
    use std::os::unix::process::ExitStatusExt;
    use std::time::{Duration, Instant};
    let dir = scratch("ctrl-c-load");
    let fifo = dir.join("scene.toml");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    std::fs::write(dir.join("out.png"), "the previous render").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_raypack"))
        .current_dir(&dir)
        .args(["render", "scene.toml", "-o", "out.png"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    let writer = loop {
        let open = std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&fifo);
        match open {
            Ok(writer) => break writer,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => panic!("raypack never opened the scene: {e}"),
        }
    };
    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let deadline = Instant::now() + Duration::from_secs(10);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            // Held: give it a scene, so that it ends, then fail.
            let mut writer = writer;
            std::io::Write::write_all(&mut writer, b"[render]\nwidth = 4\nheight = 4\n").unwrap();
            drop(writer);
            let status = child.wait().unwrap();
            panic!("Ctrl-C during the load was held until the load ended ({status:?})");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(
        status.signal(),
        Some(libc::SIGINT),
        "ended by Ctrl-C: {status:?}"
    );
    drop(writer);
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(left.len(), 2, "the scene and the old image only: {left:?}");
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        b"the previous render"
    );
}

/// That the run of `out`, stopped by Ctrl-C, said so, wrote nothing and left `out.png` in
/// `dir` (holding "the previous render") as it was, with no temporary file beside it.
fn stopped_and_left_alone(dir: &Path, out: &Output) {
    assert_eq!(out.status.code(), Some(130), "{}", stderr(out));
    assert!(stderr(out).contains("interrupted: the render was stopped and nothing was written"));
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        b"the previous render"
    );
    assert_eq!(
        std::fs::read_dir(dir).unwrap().count(),
        1,
        "no temporary file left"
    );
}

#[test]
fn ctrl_c_stops_the_render_and_writes_nothing() {
    let dir = scratch("sigint");
    std::fs::write(dir.join("out.png"), b"the previous render").unwrap();
    let s5 = scene("scene5.toml");
    // Scene 5 under grid4 runs for tens of seconds in a test build.
    let started = std::time::Instant::now();
    let args = ["render", &s5, "-o", "out.png", "--sampler", "grid4"];
    let out = interrupted(&dir, &args, 1500);
    assert!(
        started.elapsed().as_secs() < 20,
        "the workers stop at the next row"
    );
    stopped_and_left_alone(&dir, &out);
}

/// Ctrl-C in a later render of `--repeat` stops it as it stops a single render: the
/// output is left as it was (the first renders' images are not written either).
#[test]
fn ctrl_c_during_repeat_stops_and_writes_nothing() {
    let dir = scratch("sigint-repeat");
    std::fs::write(dir.join("out.png"), b"the previous render").unwrap();
    let s3 = scene("scene3.toml");
    // Tens of milliseconds a render at 640×480 in a test build: by the signal, several
    // have run, and a thousand would take far longer.
    let args = ["render", &s3, "-o", "out.png", "--repeat", "1000"];
    let out = interrupted(&dir, &args, 1500);
    stopped_and_left_alone(&dir, &out);
}

#[test]
fn ctrl_c_with_partial_writes_the_finished_tiles_beside_the_output() {
    let dir = scratch("sigint-partial");
    std::fs::write(dir.join("out.png"), b"the previous render").unwrap();
    let img = stopped_with_partial(&dir, "grid4", &["--threads", "1"], 2500, (640, 480));
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        b"the previous render"
    );
    // The top rows are rendered, the bottom ones (never reached) black.
    let row_sum = |y: u32| {
        (0..640)
            .map(|x| img.get_pixel(x, y).0.iter().map(|&c| c as u32).sum::<u32>())
            .sum::<u32>()
    };
    assert!(row_sum(0) > 0, "the first tile finished");
    assert_eq!(row_sum(479), 0, "the last tile never started");
}

#[test]
fn ctrl_c_during_a_sampler_that_shares_samples_keeps_its_last_whole_round() {
    // Adaptive samples the whole image in rounds (not tile by tile); stopped in a round,
    // the partial image is the estimate of the rounds before it. At 64×48 its first
    // round (pixel corners and centres) takes milliseconds and refining six levels deep
    // seconds, in a test build: it is stopped after its first round.
    let dir = scratch("sigint-adaptive");
    let more = [
        "--width",
        "64",
        "--height",
        "48",
        "--refine-depth",
        "6",
        "--threshold",
        "0.001",
    ];
    let img = stopped_with_partial(&dir, "adaptive", &more, 500, (64, 48));
    assert!(!dir.join("out.png").exists());
    // A whole round's estimate covers the whole image: every row is lit (scene 5 has no
    // black pixel), never the finished top and black bottom of a tiled render.
    for y in 0..img.height() {
        assert!(
            (0..img.width()).any(|x| img.get_pixel(x, y).0 != [0, 0, 0]),
            "row {y} is black"
        );
    }
}

#[test]
fn ctrl_c_stops_aa_between_renders_and_writes_no_grid() {
    let dir = scratch("sigint-aa");
    let s5 = scene("scene5.toml");
    // Ten renders of scene 5 take minutes in a test build.
    let out = interrupted(&dir, &["aa", &s5, "-o", "aa"], 1500);
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    // What it says depends on whether the first render had finished.
    let said = stderr(&out);
    assert!(
        said.contains("interrupted: the renders were stopped; the crops of the first")
            || said.contains("interrupted: the renders were stopped and nothing was written"),
        "{said}"
    );
    assert!(!dir.join("aa/aa-scene5-grid.png").exists());
}

#[test]
fn the_same_flags_and_seed_give_the_same_bytes_whatever_the_threads() {
    let dir = scratch("determinism");
    let s5 = scene("scene5.toml");
    for sampler in ["random", "jitter4", "statistical", "adaptive"] {
        let mut first: Option<Vec<u8>> = None;
        for (i, layout) in [
            &["--threads", "1"][..],
            &["--threads", "1"],
            &["--threads", "2", "--pin"],
            &["--threads", "2", "--tile-rows", "3"],
        ]
        .iter()
        .enumerate()
        {
            let name = format!("{sampler}-{i}.png");
            let mut args = vec![
                "render",
                &s5,
                "-o",
                &name,
                "--width",
                "48",
                "--height",
                "36",
                "--sampler",
                sampler,
                "--seed",
                "7",
            ];
            args.extend_from_slice(layout);
            let out = raypack(&dir, &args);
            assert!(out.status.success(), "{}", stderr(&out));
            let bytes = std::fs::read(dir.join(&name)).unwrap();
            match &first {
                None => first = Some(bytes),
                Some(f) => assert!(f == &bytes, "{sampler}: {layout:?} changed the bytes"),
            }
        }
    }
}

/// A name that carries terminal escape sequences is echoed with its control characters
/// escaped: a hostile scene file cannot recolour or retitle the user's terminal.
#[test]
fn control_characters_in_messages_are_escaped() {
    let dir = scratch("escapes");
    let mut text = std::fs::read_to_string(scene("scene3.toml")).unwrap();
    text.push_str("[[sphere]]\nradius = 1\nmaterial = \"x\\u001b[31mred\\u001b]0;title\\u0007\"\n");
    std::fs::write(dir.join("evil.toml"), text).unwrap();
    let out = raypack(&dir, &["render", "evil.toml"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(!err.contains('\u{1b}') && !err.contains('\u{7}'), "{err:?}");
    assert!(
        err.contains("unknown material `x\\u{1b}[31mred\\u{1b}]0;title\\u{7}`"),
        "{err}"
    );
}
