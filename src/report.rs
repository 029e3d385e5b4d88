//! `raypack report`: criterion's saved estimates turned into `reports/README.md` — the
//! machine, one table per benchmark group, the thesis's two findings beside ours — and
//! SVG bar charts (plotters) of figure A (scene 3 × samplers × builds), figure B (scenes
//! × tracers), loop vs unrolled vs SIMD, and thread scaling.
//!
//! It reads `<criterion>/<group>/<function>/<parameter>/<baseline>/estimates.json` (the
//! median, in ns) and `benchmark.json` beside it (the throughput, in rays). A group that
//! has no results is named in the report with the command that makes them; nothing is
//! invented. Each table ends with when its results were measured (the time each
//! `estimates.json` was written), so that one mixing runs — the build variants'
//! baselines with a later `cargo bench`, say — shows it.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use serde::Deserialize;

use crate::output::write_atomically;
use crate::sampler::Sampler;
use crate::stats::Isa;

/// One benchmark's result under one baseline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Median time per iteration, nanoseconds.
    pub median_ns: f64,
    /// Rays (or ray–primitive tests) per iteration, if the benchmark declared them.
    pub elements: Option<u64>,
    /// When criterion measured it: the time its `estimates.json` was written, where the
    /// file system keeps it.
    pub measured: Option<SystemTime>,
}

impl Estimate {
    /// Millions of elements per second.
    pub fn mega_per_s(&self) -> Option<f64> {
        self.elements.map(|e| e as f64 / self.median_ns * 1e3)
    }
}

/// Every result found: `(group, function, parameter, baseline) → estimate`.
#[derive(Clone, Debug, Default)]
pub struct Results {
    map: BTreeMap<(String, String, String, String), Estimate>,
}

#[derive(Deserialize)]
struct PointEstimate {
    point_estimate: f64,
}

#[derive(Deserialize)]
struct Estimates {
    median: PointEstimate,
}

#[derive(Deserialize)]
struct BenchmarkJson {
    throughput: Option<ThroughputJson>,
}

#[derive(Deserialize)]
enum ThroughputJson {
    Elements(u64),
    Bytes(u64),
    #[serde(other)]
    Other,
}

impl Results {
    /// Reads every `<group>/<function>/<parameter>/<baseline>/estimates.json` under
    /// `root`. A file that is there but unreadable is an error naming it.
    pub fn read(root: &Path) -> Result<Results> {
        let mut results = Results::default();
        let dirs = |p: &Path| -> Result<Vec<PathBuf>> {
            let mut v: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("cannot read {}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_dir())
                .collect();
            v.sort();
            Ok(v)
        };
        if !root.is_dir() {
            return Err(anyhow!(
                "{}: no criterion results there; run `cargo bench` first (or pass --criterion DIR)",
                root.display()
            ));
        }
        let name = |p: &Path| {
            p.file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned()
        };
        for group in dirs(root)? {
            for function in dirs(&group)? {
                for parameter in dirs(&function)? {
                    for baseline in dirs(&parameter)? {
                        let estimates = baseline.join("estimates.json");
                        if !estimates.is_file() || name(&baseline) == "change" {
                            continue;
                        }
                        let e: Estimates = read_json(&estimates)?;
                        check_median(&estimates, e.median.point_estimate)?;
                        let measured = std::fs::metadata(&estimates)
                            .and_then(|m| m.modified())
                            .ok();
                        let bench = baseline.join("benchmark.json");
                        let elements = if bench.is_file() {
                            match read_json::<BenchmarkJson>(&bench)?.throughput {
                                Some(ThroughputJson::Elements(n) | ThroughputJson::Bytes(n)) => {
                                    Some(n)
                                }
                                _ => None,
                            }
                        } else {
                            None
                        };
                        let key = (
                            name(&group),
                            name(&function),
                            name(&parameter),
                            name(&baseline),
                        );
                        results.map.insert(
                            key,
                            Estimate {
                                median_ns: e.median.point_estimate,
                                elements,
                                measured,
                            },
                        );
                    }
                }
            }
        }
        Ok(results)
    }

    pub fn get(
        &self,
        group: &str,
        function: &str,
        parameter: &str,
        baseline: &str,
    ) -> Option<Estimate> {
        self.map
            .get(&(
                group.into(),
                function.into(),
                parameter.into(),
                baseline.into(),
            ))
            .copied()
    }

    pub fn has_group(&self, group: &str) -> bool {
        self.map.keys().any(|k| k.0 == group)
    }

    /// The baselines of `group`, `new` (the latest `cargo bench`) first. Criterion's own
    /// `base` (a copy it keeps to compare the next run with) is left out.
    pub fn baselines(&self, group: &str) -> Vec<String> {
        let mut b: Vec<String> = self
            .map
            .keys()
            .filter(|k| k.0 == group && k.3 != "base")
            .map(|k| k.3.clone())
            .collect();
        b.sort_by_key(|name| {
            (
                name != "new",
                BUILD_ORDER.iter().position(|v| v.0 == name),
                name.clone(),
            )
        });
        b.dedup();
        b
    }

    /// The functions of `group`, sorted.
    fn functions(&self, group: &str) -> Vec<String> {
        let mut f: Vec<String> = self
            .map
            .keys()
            .filter(|k| k.0 == group)
            .map(|k| k.1.clone())
            .collect();
        f.dedup();
        f
    }

    /// The parameters of `function` in `group`, in the order `order` gives (unknown ones
    /// last, sorted).
    fn parameters(&self, group: &str, function: &str, order: &[&str]) -> Vec<String> {
        let mut p: Vec<String> = self
            .map
            .keys()
            .filter(|k| k.0 == group && k.1 == function)
            .map(|k| k.2.clone())
            .collect();
        p.sort_by_key(|name| {
            let numeric = name.parse::<u64>().ok();
            (
                order.iter().position(|o| o == name).unwrap_or(usize::MAX),
                numeric,
                name.clone(),
            )
        });
        p.dedup();
        p
    }
}

/// [`Results`] read through a log of when each estimate handed out was measured, so that
/// each table can say when its numbers were taken (a table can mix runs: the build
/// variants' baselines stay from their own run, whatever ran since). The times are the
/// files': a copy that does not keep them shows when it was made.
struct Recorded<'a> {
    results: &'a Results,
    times: RefCell<Vec<SystemTime>>,
}

impl Recorded<'_> {
    fn get(
        &self,
        group: &str,
        function: &str,
        parameter: &str,
        baseline: &str,
    ) -> Option<Estimate> {
        let e = self.results.get(group, function, parameter, baseline);
        if let Some(t) = e.and_then(|e| e.measured) {
            self.times.borrow_mut().push(t);
        }
        e
    }

    fn has_group(&self, group: &str) -> bool {
        self.results.has_group(group)
    }

    fn baselines(&self, group: &str) -> Vec<String> {
        self.results.baselines(group)
    }

    fn parameters(&self, group: &str, function: &str, order: &[&str]) -> Vec<String> {
        self.results.parameters(group, function, order)
    }

    fn functions(&self, group: &str) -> Vec<String> {
        self.results.functions(group)
    }

    /// Forgets the estimates handed out so far: a table starts.
    fn start(&self) {
        self.times.borrow_mut().clear();
    }

    /// When the estimates handed out since [`Recorded::start`] were measured, as a line
    /// for the end of a table ("Measured 2026-12-21 02:35–02:44 UTC."); empty where no
    /// file said.
    fn measured(&self) -> String {
        let times = std::mem::take(&mut *self.times.borrow_mut());
        let (Some(first), Some(last)) = (times.iter().min(), times.iter().max()) else {
            return String::new();
        };
        let (first, last) = (utc_minute(*first), utc_minute(*last));
        if first == last {
            return format!("Measured {} {} UTC.\n\n", first.0, first.1);
        }
        if first.0 == last.0 {
            format!("Measured {} {}–{} UTC.\n\n", first.0, first.1, last.1)
        } else {
            let (a, b) = (first, last);
            format!("Measured {} {} – {} {} UTC.\n\n", a.0, a.1, b.0, b.1)
        }
    }
}

/// The UTC date (`YYYY-MM-DD`) and minute (`HH:MM`) of `t` (the Unix epoch for times
/// before it): the proleptic Gregorian calendar of Howard Hinnant's `civil_from_days`.
fn utc_minute(t: SystemTime) -> (String, String) {
    let seconds = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, minute) = ((seconds / 86_400) as i64, seconds % 86_400 / 60);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    (
        format!("{year:04}-{month:02}-{day:02}"),
        format!("{:02}:{:02}", minute / 60, minute % 60),
    )
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a criterion file", path.display()))
}

/// The shortest and longest median time of a benchmark the report takes, in ns: 10 ps
/// (a few instructions' time is more) and about 11½ days. Outside them a figure is not a
/// measurement (a file edited by hand or damaged), and its rate would be infinite or its
/// chart's axis unbounded.
const MEDIAN_NS: std::ops::RangeInclusive<f64> = 0.01..=1e15;

/// Refuses an `estimates.json` whose median time `ns` is not one a benchmark measures.
fn check_median(path: &Path, ns: f64) -> Result<()> {
    if !MEDIAN_NS.contains(&ns) {
        anyhow::bail!(
            "{}: a median time of {ns} ns is not a measurement (it must be between {} and \
             {:e} ns)",
            path.display(),
            MEDIAN_NS.start(),
            MEDIAN_NS.end()
        );
    }
    Ok(())
}

/// The build variants of `reports/build-variants.sh`, in the order they are shown.
/// All but `lto` build without LTO and with 16 codegen units, and the first three for
/// baseline x86-64 (SSE2: packets of 4 lanes), so their labels say so.
pub const BUILD_ORDER: [(&str, &str); 5] = [
    ("o2", "opt-level 2, x86-64, no LTO"),
    ("o3", "opt-level 3, x86-64, no LTO"),
    (
        "o3-nounroll",
        "opt-level 3, x86-64, no LTO, LLVM loop unrolling off",
    ),
    ("o3-native", "opt-level 3, target-cpu=native, no LTO"),
    (
        "lto",
        "opt-level 3, target-cpu=native, fat LTO, 1 codegen unit",
    ),
];

/// Where the machine description comes from (so tests can fix it).
#[derive(Clone, Debug)]
pub struct Machine {
    pub cpu: String,
    pub cores: usize,
    pub isa: Isa,
    pub rustc: String,
    pub flags: String,
    pub date: String,
}

impl Machine {
    /// This machine, now.
    pub fn detect() -> Machine {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split_once(':'))
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown CPU".into());
        let rustc = std::process::Command::new("rustc")
            .arg("--version")
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .unwrap_or_else(|| "unknown rustc".into());
        let date = std::process::Command::new("date")
            .arg("+%Y-%m-%d")
            .output()
            .ok()
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .unwrap_or_default();
        Machine {
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            isa: Isa::detect(),
            rustc,
            flags: std::env::var("RUSTFLAGS")
                .unwrap_or_else(|_| "-C target-cpu=native (.cargo/config.toml)".into()),
            date,
        }
    }
}

/// What the report wrote.
#[derive(Clone, Debug, Default)]
pub struct Written {
    pub files: Vec<PathBuf>,
    /// Groups without results, each with the command that makes them.
    pub missing: Vec<String>,
}

fn ms(e: Option<Estimate>) -> String {
    e.map_or("—".into(), |e| format!("{:.2}", e.median_ns / 1e6))
}

fn mega(e: Option<Estimate>) -> String {
    e.and_then(|e| e.mega_per_s())
        .map_or("—".into(), |m| format!("{m:.1}"))
}

fn ratio(num: Option<Estimate>, den: Option<Estimate>) -> Option<f64> {
    Some(num?.median_ns / den?.median_ns)
}

fn times(r: Option<f64>) -> String {
    r.map_or("—".into(), |r| format!("{r:.2}×"))
}

/// Writes `README.md` and the charts into `out` from `results`.
///
/// Everything is drawn before anything is written, so a chart that fails to draw leaves
/// the folder as it was; each file is then replaced whole ([`write_atomically`]), the
/// charts before the README that shows them.
pub fn write_report(results: &Results, machine: &Machine, out: &Path) -> Result<Written> {
    let results = &Recorded {
        results,
        times: RefCell::default(),
    };
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Written::default();
    // The charts drawn, to write once the README is made too.
    let mut charts: Vec<(PathBuf, String)> = Vec::new();
    let mut md = String::new();
    let isa = |v: &[&str]| v.join(" ");
    writeln!(md, "# raypack benchmark report\n")?;
    writeln!(
        md,
        "Generated by `raypack report` on {} from criterion's results. Times are criterion's \
         medians; throughput counts every ray of a render (camera, shadow, reflection, \
         refraction) — for `kernels`, ray–primitive tests.\n",
        machine.date
    )?;
    writeln!(md, "## Machine\n")?;
    writeln!(md, "| | |\n|---|---|")?;
    writeln!(md, "| CPU | {} |", machine.cpu)?;
    writeln!(md, "| cores | {} |", machine.cores)?;
    writeln!(
        md,
        "| vector extensions (CPU) | {} |",
        isa(&machine.isa.cpu)
    )?;
    writeln!(
        md,
        "| vector extensions (default build) | {} |",
        isa(&machine.isa.build)
    )?;
    // The "packet" rows' width: `Width::native` of a build with these extensions.
    let width = crate::packet::Width::in_one_register(&machine.isa.build).lanes();
    writeln!(md, "| packet width (default build) | {width} lanes |")?;
    writeln!(md, "| rustc | {} |", machine.rustc)?;
    writeln!(md, "| flags (default build) | {} |\n", machine.flags)?;
    writeln!(
        md,
        "The default build is this report's own, as `cargo bench` builds it; the build \
         variants of figure A state their own settings.\n"
    )?;

    let mut missing = |group: &str, command: &str, md: &mut String| -> Result<bool> {
        if results.has_group(group) {
            return Ok(false);
        }
        writeln!(md, "**No results for `{group}`**: run `{command}`.\n")?;
        written.missing.push(format!("{group}: run `{command}`"));
        Ok(true)
    };

    // Figure B: per scene.
    writeln!(
        md,
        "## per_scene — figure B: five scenes, 640×480, one sample, one thread\n"
    )?;
    let scenes: Vec<String> = (1..=5).map(|n| format!("scene{n}")).collect();
    if !missing(
        "per_scene",
        "cargo bench --bench thesis -- per_scene",
        &mut md,
    )? {
        results.start();
        writeln!(
            md,
            "| scene | reference ms | reference Mrays/s | packet ms | packet Mrays/s | packet speed-up |\n|---|---|---|---|---|---|"
        )?;
        let mut series = vec![
            ("reference".to_string(), vec![]),
            ("packet".to_string(), vec![]),
        ];
        for s in &scenes {
            let r = results.get("per_scene", "reference", s, "new");
            let p = results.get("per_scene", "packet", s, "new");
            writeln!(
                md,
                "| {s} | {} | {} | {} | {} | {} |",
                ms(r),
                mega(r),
                ms(p),
                mega(p),
                times(ratio(r, p))
            )?;
            // Rays per second, not time: the scenes shoot very different numbers of rays.
            series[0].1.push(r.and_then(|e| e.mega_per_s()));
            series[1].1.push(p.and_then(|e| e.mega_per_s()));
        }
        writeln!(md, "\nSpeed-up is the reference time ÷ the packet time.\n")?;
        write!(md, "{}", results.measured())?;
        let svg = out.join("figure-b-scenes.svg");
        charts.push((
            svg.clone(),
            bar_chart(
                &svg,
                "Figure B: scenes, 640×480, 1 spp, 1 thread",
                "Mrays/s",
                &scenes,
                &series,
            )?,
        ));
        writeln!(md, "![figure B](figure-b-scenes.svg)\n")?;
        written.files.push(svg);
    }

    // Figure A rows: per sampler, both tracers, and per build where variants exist.
    writeln!(
        md,
        "## per_sampler — figure A: scene 3 under every sampler, one thread\n"
    )?;
    let samplers: Vec<String> = Sampler::NAMES.iter().map(|s| s.to_string()).collect();
    if !missing(
        "per_sampler",
        "cargo bench --bench thesis -- per_sampler",
        &mut md,
    )? {
        results.start();
        writeln!(
            md,
            "| sampler | reference ms | packet ms | packet Mrays/s | packet speed-up | time ÷ single (packet) |\n|---|---|---|---|---|---|"
        )?;
        let single = results.get("per_sampler", "packet", "single", "new");
        for s in &samplers {
            let r = results.get("per_sampler", "reference", s, "new");
            let p = results.get("per_sampler", "packet", s, "new");
            writeln!(
                md,
                "| {s} | {} | {} | {} | {} | {} |",
                ms(r),
                ms(p),
                mega(p),
                times(ratio(r, p)),
                times(ratio(p, single))
            )?;
        }
        writeln!(md)?;
        write!(md, "{}", results.measured())?;
        let builds: Vec<String> = results
            .baselines("per_sampler")
            .into_iter()
            .filter(|b| b != "new")
            .collect();
        let (title, series) = if builds.is_empty() {
            writeln!(
                md,
                "No build variants yet (`reports/build-variants.sh` makes them); the chart shows the two tracers.\n"
            )?;
            let s = ["reference", "packet"]
                .iter()
                .map(|t| {
                    let v = samplers
                        .iter()
                        .map(|s| {
                            results
                                .get("per_sampler", t, s, "new")
                                .map(|e| e.median_ns / 1e6)
                        })
                        .collect();
                    (t.to_string(), v)
                })
                .collect::<Vec<_>>();
            ("Figure A: scene 3 × samplers, 1 thread", s)
        } else {
            writeln!(
                md,
                "### Under each build (`reports/build-variants.sh`), reference tracer, ms\n"
            )?;
            results.start();
            write!(md, "| sampler |")?;
            for b in &builds {
                write!(md, " {} |", describe(b))?;
            }
            writeln!(md, "\n|---|{}", "---|".repeat(builds.len()))?;
            for s in &samplers {
                write!(md, "| {s} |")?;
                for b in &builds {
                    write!(
                        md,
                        " {} |",
                        ms(results.get("per_sampler", "reference", s, b))
                    )?;
                }
                writeln!(md)?;
            }
            writeln!(md)?;
            write!(md, "{}", results.measured())?;
            let s = builds
                .iter()
                .map(|b| {
                    let v = samplers
                        .iter()
                        .map(|s| {
                            results
                                .get("per_sampler", "reference", s, b)
                                .map(|e| e.median_ns / 1e6)
                        })
                        .collect();
                    (describe(b), v)
                })
                .collect::<Vec<_>>();
            ("Figure A: scene 3 × samplers × builds, reference tracer", s)
        };
        let svg = out.join("figure-a-samplers.svg");
        charts.push((
            svg.clone(),
            bar_chart(&svg, title, "ms", &samplers, &series)?,
        ));
        writeln!(md, "![figure A](figure-a-samplers.svg)\n")?;
        written.files.push(svg);
    }

    // Loop vs unrolled vs SIMD.
    writeln!(md, "## unroll_vs_loop — scene 3, `single`, one thread\n")?;
    let variants: Vec<(String, String)> = ["looped", "unrolled", "glam"]
        .iter()
        .map(|m| ("reference".to_string(), m.to_string()))
        .chain(
            ["1", "4", "8", "16"]
                .iter()
                .map(|w| ("packet".to_string(), w.to_string())),
        )
        .collect();
    let mut loop_unroll = None;
    // The fastest packet width's speed-up over the reference tracer of the same build
    // (glam's vectors).
    let mut packet_gain: Option<(String, f64)> = None;
    if !missing(
        "unroll_vs_loop",
        "cargo bench --bench thesis -- unroll_vs_loop",
        &mut md,
    )? {
        results.start();
        // The reference rows of the feature builds are read from the baselines that only
        // `reports/build-variants.sh` writes, so that no older `new` result of the same name
        // passes for them.
        let get = |f: &str, p: &str| match (f, p) {
            ("reference", "looped" | "unrolled") => {
                results.get("unroll_vs_loop", f, p, &format!("vector-{p}"))
            }
            _ => results.get("unroll_vs_loop", f, p, "new"),
        };
        let (base_name, base) = match get("reference", "looped") {
            Some(e) => ("looped", Some(e)),
            None => ("glam", get("reference", "glam")),
        };
        writeln!(
            md,
            "| variant | ms | Mrays/s | speed ÷ reference ({base_name}) |\n|---|---|---|---|"
        )?;
        let mut labels = vec![];
        let mut values = vec![];
        for (f, p) in &variants {
            let e = get(f, p);
            let label = variant_label(f, p);
            writeln!(
                md,
                "| {label} | {} | {} | {} |",
                ms(e),
                mega(e),
                times(ratio(base, e))
            )?;
            labels.push(label);
            values.push(e.and_then(|e| e.mega_per_s()));
        }
        loop_unroll = ratio(get("reference", "looped"), get("reference", "unrolled"));
        let glam = get("reference", "glam");
        packet_gain = variants
            .iter()
            .filter(|(f, _)| f == "packet")
            .filter_map(|(f, p)| Some((p.clone(), ratio(glam, get(f, p))?)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        writeln!(
            md,
            "\nEach reference row is the whole tracer — camera, intersection, shading, \
             textures — built over one vector type (`math::Vec3`): `glam` by default, \
             `looped` and `unrolled` with the features `vector-looped` and `vector-unrolled`."
        )?;
        let feature_rows = ["looped", "unrolled"]
            .into_iter()
            .filter(|m| get("reference", m).is_none())
            .collect::<Vec<_>>();
        if !feature_rows.is_empty() {
            writeln!(
                md,
                "Not measured yet: {} — `cargo bench` measures only its own build's; \
                 `reports/build-variants.sh vector` measures the others.",
                feature_rows.join(", ")
            )?;
        }
        writeln!(md)?;
        write!(md, "{}", results.measured())?;
        let svg = out.join("unroll-vs-loop.svg");
        charts.push((
            svg.clone(),
            bar_chart(
                &svg,
                "Loop vs unrolled vs SIMD: scene 3, 1 thread",
                "Mrays/s",
                &labels,
                &[("throughput".into(), values)],
            )?,
        ));
        writeln!(md, "![loop vs unrolled vs SIMD](unroll-vs-loop.svg)\n")?;
        written.files.push(svg);
    }

    // Threads.
    writeln!(md, "## threads — scene 3, `single`, packet tracer\n")?;
    if !missing("threads", "cargo bench --bench thesis -- threads", &mut md)? {
        results.start();
        let counts = results.parameters("threads", "unpinned", &[]);
        writeln!(
            md,
            "| threads | unpinned ms | pinned ms | unpinned speed-up | pinned speed-up |\n|---|---|---|---|---|"
        )?;
        let one = results.get("threads", "unpinned", "1", "new");
        let mut series = vec![
            ("unpinned".to_string(), vec![]),
            ("pinned".to_string(), vec![]),
        ];
        for c in &counts {
            let u = results.get("threads", "unpinned", c, "new");
            let p = results.get("threads", "pinned", c, "new");
            writeln!(
                md,
                "| {c} | {} | {} | {} | {} |",
                ms(u),
                ms(p),
                times(ratio(one, u)),
                times(ratio(one, p))
            )?;
            series[0].1.push(ratio(one, u));
            series[1].1.push(ratio(one, p));
        }
        writeln!(md, "\nSpeed-up is against one unpinned thread.\n")?;
        write!(md, "{}", results.measured())?;
        let svg = out.join("threads.svg");
        charts.push((
            svg.clone(),
            bar_chart(
                &svg,
                "Thread scaling: scene 3, packet tracer",
                "speed-up",
                &counts,
                &series,
            )?,
        ));
        writeln!(md, "![thread scaling](threads.svg)\n")?;
        written.files.push(svg);
    }

    // Kernels.
    writeln!(
        md,
        "## kernels — each intersector alone, 64 primitives in cache\n"
    )?;
    if !missing("kernels", "cargo bench --bench kernels", &mut md)? {
        results.start();
        writeln!(
            md,
            "| kernel | W=1 | W=4 | W=8 | W=16 | W=16 ÷ W=1 |\n|---|---|---|---|---|---|"
        )?;
        let kinds = results.functions("kernels");
        for kind in &kinds {
            let g = |w: &str| results.get("kernels", kind, w, "new");
            let cell = |w: &str| {
                g(w).and_then(|e| e.mega_per_s())
                    .map_or("—".into(), |m| format!("{:.2} G/s", m / 1e3))
            };
            writeln!(
                md,
                "| {kind} | {} | {} | {} | {} | {} |",
                cell("1"),
                cell("4"),
                cell("8"),
                cell("16"),
                times(ratio(g("1"), g("16")))
            )?;
        }
        writeln!(md, "\nRay–primitive tests per second, one thread.\n")?;
        write!(md, "{}", results.measured())?;
    }

    // The thesis beside us.
    writeln!(md, "## The thesis's findings beside ours\n")?;
    writeln!(md, "### Figure A: loop unrolling\n")?;
    writeln!(
        md,
        "The thesis (g++ 3.2.3, Athlon 1.2 GHz): `-O3 -funroll-loops` made the tracer about 10 % \
         faster than `-O3`, and unrolling the vector library's loops by hand about 20 %."
    )?;
    let nounroll = ratio(
        results.get("per_sampler", "reference", "single", "o3-nounroll"),
        results.get("per_sampler", "reference", "single", "o3"),
    );
    let o2 = ratio(
        results.get("per_sampler", "reference", "single", "o3"),
        results.get("per_sampler", "reference", "single", "o2"),
    );
    // How much the same render — the reference tracer, scene 3, `single`, this build —
    // differs between the groups' runs: a difference smaller than that, between results
    // of separate runs, is no finding.
    let same: Vec<f64> = [
        results.get("per_scene", "reference", "scene3", "new"),
        results.get("per_sampler", "reference", "single", "new"),
        results.get(
            "unroll_vs_loop",
            "reference",
            crate::math::VECTOR_MATH,
            "new",
        ),
    ]
    .into_iter()
    .flatten()
    .map(|e| e.median_ns)
    .collect();
    let drift = (same.len() > 1).then(|| {
        let (lo, hi) = same
            .iter()
            .fold((f64::MAX, 0f64), |(l, h), &x| (l.min(x), h.max(x)));
        hi / lo - 1.0
    });
    match loop_unroll {
        Some(r) => writeln!(
            md,
            "Ours: the reference tracer over hand-unrolled vector arithmetic is {} the \
             same tracer over vector arithmetic written as loops (looped ÷ unrolled time = \
             {r:.2}; the whole tracer switches, camera, intersection, shading and textures). \
             {}{}{}{}\n",
            percent_faster(r),
            unrolling_against_the_thesis(r, drift),
            nounroll.map_or(String::new(), |n| format!(
                " With LLVM's loop unrolling switched off, scene 3 `single` takes {n:.2}× as \
                 long as at plain opt-level 3."
            )),
            o2.map_or(String::new(), |o| format!(
                " Opt-level 3 takes {o:.2}× as long as opt-level 2."
            )),
            packet_gain.as_ref().map_or(String::new(), |(w, g)| format!(
                " The packet tracer (W = {w}) is {g:.2}× the reference tracer of its own \
                 build (glam): a change of data layout, not of how the vector code is \
                 written."
            )),
        )?,
        None => writeln!(md, "Ours: no `unroll_vs_loop` results yet.\n")?,
    }
    writeln!(md, "### Figure B: the five scenes\n")?;
    writeln!(
        md,
        "The thesis timed the five scenes on four CPUs and found scene 1, with the most \
         objects, spending more of its time in bookkeeping than in floating point."
    )?;
    let slowest = scenes
        .iter()
        .filter_map(|s| Some((s, results.get("per_scene", "reference", s, "new")?)))
        .max_by(|a, b| a.1.median_ns.total_cmp(&b.1.median_ns));
    // Each scene's packet speed-up, for the largest and the smallest.
    let gains: Vec<(&String, f64)> = scenes
        .iter()
        .filter_map(|s| {
            let get = |tracer| results.get("per_scene", tracer, s, "new");
            Some((s, ratio(get("reference"), get("packet"))?))
        })
        .collect();
    let most = gains.iter().max_by(|a, b| a.1.total_cmp(&b.1));
    let least = gains.iter().min_by(|a, b| a.1.total_cmp(&b.1));
    match slowest {
        Some((s, e)) => writeln!(
            md,
            "Ours: the slowest scene under the reference tracer is {s} ({} ms); rays per \
             second, not scene time, compare the scenes.{}\n",
            ms(Some(e)),
            match (most, least) {
                (Some((a, x)), Some((b, y))) if a != b => format!(
                    " The packet tracer gains most on {a} ({x:.2}×) and least on {b} \
                     ({y:.2}×). It shades lane-wise only packets that hit untransformed \
                     planes and untextured spheres, and the rest one ray at a time; a \
                     probe's map coordinates are found 16 directions at a time, its texels \
                     looked up one by one."
                ),
                _ => String::new(),
            }
        )?,
        None => writeln!(md, "Ours: no `per_scene` results yet.\n")?,
    }

    for (path, svg) in &charts {
        write_text(path, svg)?;
    }
    let readme = out.join("README.md");
    write_text(&readme, &md)?;
    written.files.insert(0, readme);
    Ok(written)
}

/// How a looped ÷ unrolled time ratio `r` compares with the thesis, where hand
/// unrolling made the tracer about 20 % faster. The two builds are measured in runs of
/// their own: `drift` is how much one render differs between runs (as a fraction), and
/// a difference within it is no finding.
fn unrolling_against_the_thesis(r: f64, drift: Option<f64>) -> String {
    let within = drift.filter(|&d| (r - 1.0).abs() <= d);
    let between_runs = |d: f64| match d < 0.005 {
        true => "the same render (the reference tracer, scene 3, `single`) took the same \
                 time, within 0.5 %, in every group's run"
            .to_string(),
        false => format!(
            "the same render (the reference tracer, scene 3, `single`) took up to {:.0} % \
             longer in one group's run than in another's",
            d * 100.0
        ),
    };
    if let Some(d) = within {
        return format!(
            "The builds ran separately, and {}: as much as this difference, so it is no \
             finding either way.",
            between_runs(d)
        );
    }
    let finding = if (r - 1.0).abs() < 0.1 {
        "The difference is under 10 %, less than half the thesis's 20 %."
    } else if r > 1.0 {
        "Unrolling pays here, as in the thesis."
    } else {
        "Here unrolling costs time: the opposite of the thesis's finding."
    };
    match drift {
        Some(d) => format!(
            "{finding} (The builds ran separately; {}.)",
            between_runs(d)
        ),
        None => finding.to_string(),
    }
}

fn percent_faster(time_ratio: f64) -> String {
    let p = (time_ratio - 1.0) * 100.0;
    if p.abs() < 2.0 {
        "about as fast as".to_string()
    } else if p > 0.0 {
        format!("{p:.0} % faster than")
    } else {
        format!("{:.0} % slower than", -p)
    }
}

fn describe(baseline: &str) -> String {
    BUILD_ORDER
        .iter()
        .find(|b| b.0 == baseline)
        .map_or(baseline.to_string(), |b| b.1.to_string())
}

fn variant_label(function: &str, parameter: &str) -> String {
    match function {
        "packet" => format!("packet W={parameter}"),
        _ => format!("reference ({parameter})"),
    }
}

/// Writes `text` to `path` atomically ([`write_atomically`]).
fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomically(path, |w| Ok(w.write_all(text.as_bytes())?))
}

/// A grouped bar chart as SVG text: one group of bars per category, one bar per series
/// (missing values leave a gap). `path` is where it will go, for messages.
pub fn bar_chart(
    path: &Path,
    title: &str,
    y_label: &str,
    categories: &[String],
    series: &[(String, Vec<Option<f64>>)],
) -> Result<String> {
    let max = series
        .iter()
        .flat_map(|s| s.1.iter().flatten())
        .fold(0.0f64, |a, &b| a.max(b));
    let top = if max > 0.0 { max * 1.15 } else { 1.0 };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 480)).into_drawing_area();
        let draw =
            |e: DrawingAreaErrorKind<_>| anyhow!("{}: cannot draw the chart: {e}", path.display());
        root.fill(&WHITE).map_err(draw)?;
        let n = categories.len().max(1);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..n as f64, 0f64..top)
            .map_err(draw)?;
        let labels = categories.to_vec();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 0.01 && i < labels.len() {
                    labels[i].clone()
                } else {
                    String::new()
                }
            })
            .y_desc(y_label)
            .draw()
            .map_err(draw)?;
        let k = series.len().max(1) as f64;
        let width = 0.8 / k;
        for (j, (name, values)) in series.iter().enumerate() {
            let color = Palette99::pick(j).to_rgba();
            let bars = values.iter().enumerate().filter_map(|(i, v)| {
                let x0 = i as f64 + 0.1 + j as f64 * width;
                v.map(|v| Rectangle::new([(x0, 0.0), (x0 + width * 0.95, v)], color.filled()))
            });
            chart
                .draw_series(bars)
                .map_err(draw)?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 10, y + 5)], color.filled())
                });
        }
        if series.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(draw)?;
        }
        root.present().map_err(draw)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unrolling_is_set_against_the_thesis_by_sign_and_size() {
        assert!(unrolling_against_the_thesis(1.05, None).contains("under 10 %"));
        assert!(unrolling_against_the_thesis(0.95, None).contains("under 10 %"));
        assert!(unrolling_against_the_thesis(1.25, None).contains("pays here"));
        assert!(unrolling_against_the_thesis(0.78, None).contains("the opposite"));
        // Within what runs differ by: no finding; beyond it, the finding and the drift.
        let within = unrolling_against_the_thesis(0.78, Some(0.3));
        assert!(
            within.contains("no finding") && within.contains("up to 30 %"),
            "{within}"
        );
        let beyond = unrolling_against_the_thesis(0.78, Some(0.05));
        assert!(
            beyond.contains("the opposite") && beyond.contains("up to 5 %"),
            "{beyond}"
        );
    }
}
