//! `raypack report` on a small fabricated criterion output: the tables and charts are
//! written, the numbers carried over exactly, and missing groups and a missing folder
//! reported clearly instead of crashing.

use std::path::{Path, PathBuf};
use std::process::Command;

use raypack::report::{Machine, Results, write_report};
use raypack::stats::Isa;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("raypack-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// One criterion result: `<root>/<group>/<function>/<parameter>/<baseline>/`.
fn result(root: &Path, id: &str, baseline: &str, median_ns: f64, rays: u64) {
    let dir = root.join(id).join(baseline);
    std::fs::create_dir_all(&dir).unwrap();
    let estimate = |x: f64| {
        format!(
            r#"{{"confidence_interval":{{"confidence_level":0.95,"lower_bound":{x},"upper_bound":{x}}},"point_estimate":{x},"standard_error":1.0}}"#
        )
    };
    let json = format!(
        r#"{{"mean":{m},"median":{m},"median_abs_dev":{d},"slope":null,"std_dev":{d}}}"#,
        m = estimate(median_ns),
        d = estimate(1.0)
    );
    std::fs::write(dir.join("estimates.json"), json).unwrap();
    let (group, rest) = id.split_once('/').unwrap();
    let (function, parameter) = rest.split_once('/').unwrap();
    let bench = format!(
        r#"{{"group_id":"{group}","function_id":"{function}","value_str":"{parameter}","throughput":{{"Elements":{rays}}},"full_id":"{id}","directory_name":"{id}","title":"{id}"}}"#
    );
    std::fs::write(dir.join("benchmark.json"), bench).unwrap();
}

fn machine() -> Machine {
    Machine {
        cpu: "Test CPU".into(),
        cores: 2,
        isa: Isa {
            cpu: vec!["sse2", "avx2"],
            build: vec!["sse2"],
        },
        rustc: "rustc 1.95.0".into(),
        flags: "-C target-cpu=native".into(),
        date: "2026-12-13".into(),
    }
}

#[test]
fn tables_and_charts_carry_the_numbers_over() {
    let dir = scratch("full");
    let root = dir.join("criterion");
    // per_scene: scene 3 takes 80 ms under the reference and 20 ms packed, 1.6 M rays.
    result(&root, "per_scene/reference/scene3", "new", 80e6, 1_600_000);
    result(&root, "per_scene/packet/scene3", "new", 20e6, 1_600_000);
    result(
        &root,
        "per_sampler/reference/single",
        "new",
        80e6,
        1_600_000,
    );
    result(&root, "per_sampler/packet/single", "new", 20e6, 1_600_000);
    result(&root, "per_sampler/packet/rgss", "new", 50e6, 6_400_000);
    result(&root, "per_sampler/reference/single", "o3", 90e6, 1_600_000);
    result(
        &root,
        "per_sampler/reference/single",
        "o3-nounroll",
        99e6,
        1_600_000,
    );
    // The feature builds' rows are read from their own baselines; a `new` of the same
    // name (left by an older kind of run) is not taken for them.
    result(
        &root,
        "unroll_vs_loop/reference/looped",
        "vector-looped",
        100e6,
        1_600_000,
    );
    result(
        &root,
        "unroll_vs_loop/reference/looped",
        "new",
        1e6,
        1_600_000,
    );
    result(
        &root,
        "unroll_vs_loop/reference/unrolled",
        "vector-unrolled",
        80e6,
        1_600_000,
    );
    result(&root, "unroll_vs_loop/packet/16", "new", 16e6, 1_600_000);
    result(
        &root,
        "unroll_vs_loop/reference/glam",
        "new",
        80e6,
        1_600_000,
    );
    let results = Results::read(&root).unwrap();
    let out = dir.join("out");
    let written = write_report(&results, &machine(), &out).unwrap();

    let md = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(md.contains("| CPU | Test CPU |"), "{md}");
    assert!(md.contains("| rustc | rustc 1.95.0 |"));
    // 80 ms, 1.6 M rays in 80 ms = 20.0 Mrays/s; packet 20 ms = 80.0 Mrays/s, 4× faster.
    assert!(
        md.contains("| scene3 | 80.00 | 20.0 | 20.00 | 80.0 | 4.00× |"),
        "{md}"
    );
    assert!(
        md.contains("| rgss | — | 50.00 | 128.0 | — | 2.50× |"),
        "{md}"
    );
    // Build variants: a column each, in the documented order.
    assert!(md.contains("| single | 90.00 | 99.00 |"), "{md}");
    assert!(md.contains("LLVM's loop unrolling switched off, scene 3 `single` takes 1.10×"));
    // Loop vs unrolled: looped ÷ unrolled = 1.25, i.e. 25 % faster.
    assert!(
        md.contains("| reference (unrolled) | 80.00 | 20.0 | 1.25× |"),
        "{md}"
    );
    assert!(
        md.contains("| packet W=16 | 16.00 | 100.0 | 6.25× |"),
        "{md}"
    );
    assert!(md.contains("hand-unrolled vector arithmetic is 25 % faster"));
    // Compared with the thesis by sign and size, and the layout's gain from the table.
    assert!(
        md.contains("Unrolling pays here, as in the thesis."),
        "{md}"
    );
    assert!(
        md.contains("The packet tracer (W = 16) is 5.00× the reference tracer of its own build"),
        "{md}"
    );
    // Missing groups are named with the command that fills them.
    assert!(
        md.contains("**No results for `threads`**: run `cargo bench --bench thesis -- threads`.")
    );
    assert!(md.contains("**No results for `kernels`**"));
    assert_eq!(written.missing.len(), 2, "{:?}", written.missing);

    // The same render (reference, scene 3, single) took 80 ms in every group here.
    assert!(
        md.contains("(The builds ran separately; the same render (the reference tracer, scene 3, `single`) took the same time, within 0.5 %, in every group's run.)"),
        "{md}"
    );
    // The machine table names the default build's packet width (SSE2 here: 4 lanes).
    assert!(
        md.contains("| packet width (default build) | 4 lanes |"),
        "{md}"
    );
    // Figure B compares the scenes by rays per second.
    let figure_b = std::fs::read_to_string(out.join("figure-b-scenes.svg")).unwrap();
    assert!(figure_b.contains("Mrays/s"), "{figure_b}");
    for chart in [
        "figure-a-samplers.svg",
        "figure-b-scenes.svg",
        "unroll-vs-loop.svg",
    ] {
        let svg = std::fs::read_to_string(out.join(chart)).unwrap();
        assert!(svg.starts_with("<svg"), "{chart}");
        assert!(svg.contains("<rect"), "{chart} has bars");
        assert!(md.contains(&format!("]({chart})")), "README links {chart}");
    }
    assert!(
        !out.join("threads.svg").exists(),
        "no chart without results"
    );
    // The folder holds what was written and nothing else (no temporary files).
    let mut listed: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    listed.sort();
    let mut files = written.files.clone();
    files.sort();
    assert_eq!(listed, files);
}

#[test]
fn without_the_feature_builds_the_loop_table_says_what_is_missing() {
    let dir = scratch("plain-bench");
    let root = dir.join("criterion");
    // What a plain `cargo bench` leaves: the default build's reference row and packets.
    result(
        &root,
        "unroll_vs_loop/reference/glam",
        "new",
        80e6,
        1_600_000,
    );
    result(&root, "unroll_vs_loop/packet/8", "new", 40e6, 1_600_000);
    let results = Results::read(&root).unwrap();
    let out = dir.join("out");
    write_report(&results, &machine(), &out).unwrap();
    let md = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(md.contains("| speed ÷ reference (glam) |"), "{md}");
    assert!(
        md.contains("| reference (glam) | 80.00 | 20.0 | 1.00× |"),
        "{md}"
    );
    assert!(md.contains("| packet W=8 | 40.00 | 40.0 | 2.00× |"), "{md}");
    assert!(md.contains("Not measured yet: looped, unrolled"), "{md}");
    assert!(md.contains("`reports/build-variants.sh vector`"), "{md}");
}

/// Each table ends with when its results were measured (their files' times, UTC): a
/// minute, a span within a day, or a span across days where a table mixes runs (the
/// build variants' baselines stay from their own).
#[test]
fn each_table_says_when_it_was_measured() {
    let dir = scratch("measured");
    let root = dir.join("criterion");
    // A result of 1.6 M rays (64 k tests for the kernel) whose file was written at `unix`.
    let at = |id: &str, baseline: &str, median_ns: f64, unix: u64| {
        let rays = if id.starts_with("kernels") {
            64_000
        } else {
            1_600_000
        };
        result(&root, id, baseline, median_ns, rays);
        let file = root.join(id).join(baseline).join("estimates.json");
        let time = std::time::UNIX_EPOCH + std::time::Duration::from_secs(unix);
        let f = std::fs::File::options().write(true).open(&file).unwrap();
        f.set_modified(time).unwrap();
    };
    at("per_scene/reference/scene3", "new", 80e6, 1_796_119_200); // 2026-12-01 10:00
    at("per_scene/packet/scene3", "new", 20e6, 1_796_119_620); // 10:07
    // per_sampler's two tables: the latest run's, and the build variants' of their own.
    at("per_sampler/reference/single", "new", 80e6, 1_796_120_400); // 10:20
    at("per_sampler/packet/single", "new", 20e6, 1_796_120_700); // 10:25
    at("per_sampler/reference/single", "o3", 90e6, 1_796_079_600); // 2026-11-30 23:00
    let looped = "unroll_vs_loop/reference/looped";
    at(looped, "vector-looped", 100e6, 1_796_083_140); // 2026-11-30 23:59
    at("unroll_vs_loop/reference/glam", "new", 80e6, 1_796_119_500); // 2026-12-01 10:05
    at("threads/unpinned/1", "new", 10e6, 1_796_119_740); // 10:09
    at("kernels/sphere/16", "new", 1e3, 951_827_400); // 2000-02-29 12:30

    let results = Results::read(&root).unwrap();
    let out = dir.join("out");
    write_report(&results, &machine(), &out).unwrap();
    let md = std::fs::read_to_string(out.join("README.md")).unwrap();
    let section = |heading: &str| {
        let from = md
            .find(heading)
            .unwrap_or_else(|| panic!("{heading}: {md}"));
        let rest = &md[from + heading.len()..];
        rest[..rest.find("\n## ").unwrap_or(rest.len())].to_string()
    };
    // Each table's line, in order, and no other: the times of one table's results
    // (its chart's included) do not reach the next's.
    let measured = |heading: &str, lines: &[&str]| {
        let text = section(heading);
        let found: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("Measured "))
            .collect();
        assert_eq!(found, lines, "{heading}: {text}");
    };
    measured("## per_scene", &["Measured 2026-12-01 10:00–10:07 UTC."]);
    measured(
        "## per_sampler",
        &[
            "Measured 2026-12-01 10:20–10:25 UTC.",
            "Measured 2026-11-30 23:00 UTC.",
        ],
    );
    measured(
        "## unroll_vs_loop",
        &["Measured 2026-11-30 23:59 – 2026-12-01 10:05 UTC."],
    );
    measured("## threads", &["Measured 2026-12-01 10:09 UTC."]);
    measured("## kernels", &["Measured 2000-02-29 12:30 UTC."]);
    // A group without results has no line.
    std::fs::remove_dir_all(root.join("threads")).unwrap();
    write_report(&Results::read(&root).unwrap(), &machine(), &out).unwrap();
    let md = std::fs::read_to_string(out.join("README.md")).unwrap();
    let threads = &md[md.find("## threads").unwrap()..md.find("## kernels").unwrap()];
    assert!(threads.contains("No results for `threads`"), "{threads}");
    assert!(!threads.contains("Measured"), "{threads}");
}

#[test]
fn a_missing_criterion_folder_is_a_clear_error() {
    let dir = scratch("missing");
    let out = Command::new(env!("CARGO_BIN_EXE_raypack"))
        .args(["report", "--criterion", "no-such-dir", "-o", "out"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no-such-dir: no criterion results there; run `cargo bench` first"),
        "{err}"
    );
    assert!(!dir.join("out").exists(), "nothing written");
}

#[test]
fn a_broken_estimates_file_is_named() {
    let dir = scratch("broken");
    let root = dir.join("criterion");
    result(&root, "per_scene/packet/scene1", "new", 1e6, 10);
    std::fs::write(
        root.join("per_scene/packet/scene1/new/estimates.json"),
        "{ not json",
    )
    .unwrap();
    let err = Results::read(&root).unwrap_err();
    assert!(
        format!("{err:#}").contains("estimates.json: not a criterion file"),
        "{err:#}"
    );
}

/// A median time that no benchmark measures (zero, negative, or so small or large that
/// a rate is infinite or a chart's axis unbounded) is refused, naming its file: such a
/// file once made the report hang building a chart from 0 to infinity.
#[test]
fn a_median_that_is_no_measurement_is_refused() {
    for (k, median) in [0.0, -5.0, 1e-300, 1e308].into_iter().enumerate() {
        let dir = scratch(&format!("median-{k}"));
        let root = dir.join("criterion");
        result(&root, "per_scene/packet/scene1", "new", median, 10);
        let err = Results::read(&root).unwrap_err();
        assert!(
            format!("{err:#}").contains("scene1/new/estimates.json: a median time of"),
            "{median}: {err:#}"
        );
    }
}
