//! The `raypack` command line: parses flags, loads the scene, renders, writes the image
//! and the statistics. No rendering logic lives here.

use std::ffi::OsStr;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use raypack::background::Mapping;
use raypack::budget::{self, Estimate, Limits};
use raypack::output::{FileFormat, check_writable, to_srgb8, write_atomically, write_image};
use raypack::packet::Width;
use raypack::probe::Sky;
use raypack::render::{Rendered, Threads, Tracer, render_cancellable};
use raypack::sampler::{Sampler, SamplerParam, SamplerParams};
use raypack::scene::{RenderSettings, Scene, ToneMap, load_scene_to_adjust, parse_scene_to_adjust};
use raypack::stats::{Isa, Occupancy, Repeats, Seconds, Stats};
use raypack::{figures, report};

/// `eprintln!` that ignores a failed write (a stderr that is a pipe whose reader has
/// gone, EPIPE, must not turn an error into a panic and exit status 101) and prints
/// control characters escaped ([`printable`]).
macro_rules! report_to_stderr {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stderr(), "{}", printable(&format!($($arg)*)));
    }};
}

/// `text` with its control characters but line breaks and tabs escaped (`\u{1b}`): a
/// message quotes names and lines of the user's files, and an escape sequence in a
/// hostile scene file must not reach the terminal (to recolour it, retitle it, …).
fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    let shown = |c: char| !c.is_control() || c == '\n' || c == '\t';
    if text.chars().all(shown) {
        return text.into();
    }
    text.chars()
        .map(|c| match shown(c) {
            true => c.to_string(),
            false => c.escape_unicode().to_string(),
        })
        .collect::<String>()
        .into()
}

/// Scene 3 of SCENES.md, rendered when no scene file is given.
const DEFAULT_SCENE: &str = include_str!("../scenes/scene3.toml");
const DEFAULT_SCENE_PATH: &str = "scenes/scene3.toml";

#[derive(Parser)]
#[command(
    name = "raypack",
    version,
    about = "A Whitted ray tracer built as a performance laboratory"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to an image.
    Render(RenderArgs),
    /// Write an HDR environment map of an analytic sky (sun, sky gradient, ground).
    Probe(ProbeArgs),
    /// Draw every sampler's pattern in a pixel square (dot area = weight).
    Samplers(SamplersArgs),
    /// Render a scene under every sampler and write zoomed crops side by side.
    Aa(AaArgs),
    /// Turn criterion's saved results into reports/README.md and SVG charts.
    Report(ReportArgs),
}

#[derive(clap::Args)]
struct ReportArgs {
    /// Criterion's output folder (default: $CRITERION_HOME, else
    /// $CARGO_TARGET_DIR/criterion, else target/criterion).
    #[arg(long)]
    criterion: Option<PathBuf>,
    /// The folder to write README.md and the charts into.
    #[arg(short, long, default_value = "reports")]
    output: PathBuf,
}

#[derive(clap::Args)]
struct SamplersArgs {
    /// The PNG to write.
    #[arg(short, long, default_value = "samplers.png")]
    output: PathBuf,
    /// Seed of the random patterns.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

#[derive(clap::Args)]
struct AaArgs {
    /// The scene file.
    scene: PathBuf,
    /// The region to crop, in pixels of the scene's image: X,Y,WIDTH,HEIGHT.
    #[arg(long, value_name = "X,Y,W,H", value_delimiter = ',', default_values_t = [440, 205, 72, 54])]
    crop: Vec<u32>,
    /// Each cropped pixel becomes ZOOM × ZOOM.
    #[arg(long, default_value_t = 4)]
    zoom: u32,
    /// The folder to write aa-<sampler>.png and aa-<scene>-grid.png (all of them, five to a
    /// row in the order of SCENES.md's table) into.
    #[arg(short, long, default_value = ".")]
    output: PathBuf,
    /// Worker threads; 0 uses one per core (at most 1024).
    #[arg(long, default_value_t = 0, value_parser = threads_arg)]
    threads: usize,
    /// Refuse scenes and renders estimated to need more memory than this (bytes, or with
    /// K, M, G or T: powers of 1024).
    #[arg(long, value_name = "SIZE", default_value = "8G", value_parser = budget::parse_bytes)]
    memory_limit: u64,
}

#[derive(clap::Args)]
struct ProbeArgs {
    /// The file to write: .hdr or .exr.
    #[arg(short, long, default_value = "sky.hdr")]
    output: PathBuf,
    /// Width in texels.
    #[arg(long, default_value_t = 1024)]
    width: u32,
    /// Height in texels (default: width/2 for lat-long, width for angular).
    #[arg(long)]
    height: Option<u32>,
    /// The mapping: lat-long (equirectangular) or Debevec's angular map.
    #[arg(long, value_enum, default_value_t = MappingArg::Latlong)]
    mapping: MappingArg,
    /// Refuse scenes and renders estimated to need more memory than this (bytes, or with
    /// K, M, G or T: powers of 1024).
    #[arg(long, value_name = "SIZE", default_value = "8G", value_parser = budget::parse_bytes)]
    memory_limit: u64,
}

#[derive(Clone, Copy, ValueEnum)]
enum MappingArg {
    Latlong,
    Angular,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file (TOML, see scenes/README.md). Without it: scene 3 (built in).
    scene: Option<PathBuf>,
    /// The image to write: .png (8-bit sRGB), .hdr or .exr (linear float).
    /// Default: the scene's file name with .png, in the current directory.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Image width in pixels (overrides the scene's [render] width).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene's [render] height).
    #[arg(long)]
    height: Option<u32>,
    /// Pixel sampler: single, quincunx, rgss, rooks8, grid4, checker4, jitter4, random,
    /// adaptive or statistical (SCENES.md).
    #[arg(long)]
    sampler: Option<String>,
    /// Samples per pixel of `random`; the maximum count of `statistical`.
    #[arg(long)]
    spp: Option<u32>,
    /// Decision threshold of `adaptive` (colour difference, default 0.1) and
    /// `statistical` (standard error of the mean luminance, default 0.01).
    #[arg(long)]
    threshold: Option<f32>,
    /// Deepest refinement level of `adaptive` (1 to 6, default 3).
    #[arg(long)]
    refine_depth: Option<u32>,
    /// Worker threads; 0 uses one per core (at most 1024).
    #[arg(long, default_value_t = 0, value_parser = threads_arg)]
    threads: usize,
    /// Pin each worker thread to a core.
    #[arg(long)]
    pin: bool,
    /// Maximum recursion depth of reflection and refraction (overrides the scene's).
    #[arg(long)]
    max_depth: Option<u32>,
    /// Seed of the random numbers: sample positions of the jittered and random samplers,
    /// and every path's lens, light and glossy samples.
    #[arg(long)]
    seed: Option<u64>,
    /// Which tracer renders: the SIMD packet tracer, or the scalar reference tracer (the
    /// oracle the packet tracer's images are tested against).
    #[arg(long, value_enum, default_value_t = TracerArg::Packet)]
    tracer: TracerArg,
    /// Rays per packet of the packet tracer: 1, 4, 8 or 16. Default: the widest this
    /// build runs in one register (16 with AVX-512, 8 with AVX, else 4).
    #[arg(long, value_name = "LANES")]
    simd: Option<usize>,
    /// Image rows per tile, the unit of work a thread takes (the image does not depend on
    /// it).
    #[arg(long, default_value_t = Threads::TILE_ROWS, value_name = "ROWS")]
    tile_rows: u32,
    /// On Ctrl-C, write what is finished to NAME.partial.EXT beside the output (finished
    /// tiles, black elsewhere; for quincunx and adaptive the estimate after the last whole
    /// round) instead of nothing; the output itself is left as it was.
    #[arg(long)]
    partial: bool,
    /// Print ray counts and timings: `text` (the default) or `json` (one object on stdout).
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "text")]
    stats: Option<StatsFormat>,
    /// Render N times in this process, for timing: `--stats` reports the fastest render
    /// (the later ones find the threads started and the queues allocated, and may find
    /// their memory touched, as a benchmark's renders do) and lists every render's time.
    /// The image, the same each time, is written once.
    #[arg(long, default_value_t = 1, value_name = "N",
          value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    /// Refuse scenes and renders estimated to need more memory than this (bytes, or with
    /// K, M, G or T: powers of 1024).
    #[arg(long, value_name = "SIZE", default_value = "8G", value_parser = budget::parse_bytes)]
    memory_limit: u64,
}

#[derive(Clone, Copy, ValueEnum)]
enum TracerArg {
    /// The data-oriented SIMD packet tracer: batched passes over ray queues.
    Packet,
    /// The scalar reference tracer: recursive, one ray at a time.
    Reference,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum StatsFormat {
    Text,
    Json,
}

/// Set by the Ctrl-C (SIGINT) handler; the render stops at the next tile or chunk.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Exit status of a render stopped by Ctrl-C (128 + SIGINT, as shells report it).
const EXIT_INTERRUPTED: u8 = 130;

/// A render stopped by Ctrl-C, and what it left written.
#[derive(Debug)]
enum Interrupted {
    /// Nothing.
    Nothing,
    /// With `--partial`, the finished part, to the file named.
    Partial(PathBuf),
    /// `aa`'s crops of the samplers rendered before, and not the grid.
    Crops(usize),
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Interrupted::Nothing => {
                f.write_str("interrupted: the render was stopped and nothing was written")
            }
            Interrupted::Partial(p) => write!(
                f,
                "interrupted: the render was stopped; the finished part is in {}",
                p.display()
            ),
            Interrupted::Crops(0) => {
                f.write_str("interrupted: the renders were stopped and nothing was written")
            }
            Interrupted::Crops(n) => write!(
                f,
                "interrupted: the renders were stopped; the crops of the first {n} of the \
                 samplers are written, the grid is not"
            ),
        }
    }
}

/// `dir/NAME.partial.EXT` for the output `dir/NAME.EXT`.
fn partial_path(output: &Path) -> PathBuf {
    let mut name = output.file_stem().unwrap_or_default().to_os_string();
    name.push(".partial");
    if let Some(ext) = output.extension() {
        name.push(".");
        name.push(ext);
    }
    output.with_file_name(name)
}

impl std::error::Error for Interrupted {}

fn main() -> ExitCode {
    // Bad flags exit with 1 like every other error; --help and --version with 0.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::FAILURE
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result = match cli.command {
        Command::Render(args) => run_render(args),
        Command::Probe(args) => run_probe(args),
        Command::Samplers(args) => run_samplers(args),
        Command::Aa(args) => run_aa(args),
        Command::Report(args) => run_report(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<Interrupted>() => {
            report_to_stderr!("{e}");
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Err(e) => {
            report_to_stderr!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// From here on, Ctrl-C stops the render at the next tile ([`INTERRUPTED`]) instead of
/// ending the process: called by the commands that render once their scene is loaded
/// and checked, before they touch a file (the output's place is tried with a temporary
/// file, `aa` makes its folder), so that until then (a long load, say) Ctrl-C ends the
/// process at once, as it does the other commands. A second Ctrl-C while the workers
/// wind down is the same request.
fn stop_renders_at_ctrl_c() {
    if let Err(e) = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::Relaxed)) {
        report_to_stderr!(
            "warning: cannot catch Ctrl-C ({e}); an interrupted render ends abruptly"
        );
    }
}

/// The scene's settings with the command line's overrides, validated like the file's.
fn apply_overrides(scene: &mut Scene, args: &RenderArgs) -> Result<()> {
    let s = &mut scene.settings;
    for (what, side) in [("width", args.width), ("height", args.height)] {
        if let Some(v) = side {
            RenderSettings::check_side(what, v).map_err(|m| anyhow!("--{what}: {m}"))?;
        }
    }
    s.width = args.width.unwrap_or(s.width);
    s.height = args.height.unwrap_or(s.height);
    if let Some(d) = args.max_depth {
        RenderSettings::check_depth(d).map_err(|m| anyhow!("--max-depth: {m}"))?;
        s.max_depth = d;
    }
    if let Some(n) = args.spp {
        RenderSettings::check_samples(n).map_err(|m| anyhow!("--spp: {m}"))?;
    }
    if args.sampler.is_some()
        || args.spp.is_some()
        || args.threshold.is_some()
        || args.refine_depth.is_some()
    {
        let name = args.sampler.as_deref().unwrap_or(s.sampler.name());
        // Flags given refine the scene's sampler if they name the same one (so
        // `--sampler random` alone keeps the scene's count), else start from defaults.
        let base = if name == s.sampler.name() {
            s.sampler.params()
        } else {
            SamplerParams::default()
        };
        let params = SamplerParams {
            spp: args.spp.or(base.spp),
            threshold: args.threshold.or(base.threshold),
            depth: args.refine_depth.or(base.depth),
        };
        s.sampler = Sampler::from_name(name, params).map_err(|e| {
            // Name the flag at fault, or the scene's key where that came from the scene.
            let (flag, key, given) = match e.param {
                SamplerParam::Name => ("--sampler", "sampler", args.sampler.is_some()),
                SamplerParam::Spp => ("--spp", "spp", args.spp.is_some()),
                SamplerParam::Threshold => ("--threshold", "threshold", args.threshold.is_some()),
                SamplerParam::Depth => (
                    "--refine-depth",
                    "refine_depth",
                    args.refine_depth.is_some(),
                ),
            };
            match given {
                true => anyhow!("{flag}: {}", e.message),
                false => anyhow!("the scene's `{key}`: {}", e.message),
            }
        })?;
    }
    s.seed = args.seed.unwrap_or(s.seed);
    s.sampler
        .check_fits(s.width, s.height)
        .map_err(|m| anyhow!("{m}"))
}

/// A progress bar on stderr that appears only once a render has run for a second (and
/// only on a terminal).
struct Progress {
    bar: ProgressBar,
    start: Instant,
    shown: AtomicBool,
}

impl Progress {
    fn new(rows: u32) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(rows as u64), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} rows, eta {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        Progress {
            bar,
            start: Instant::now(),
            shown: AtomicBool::new(false),
        }
    }

    fn row_done(&self) {
        self.bar.inc(1);
        if self.start.elapsed() > Duration::from_secs(1)
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }
}

fn run_render(args: RenderArgs) -> Result<()> {
    let t0 = Instant::now();
    let limits = Limits {
        memory: args.memory_limit,
    };
    let (mut scene, scene_path) = match &args.scene {
        // The render is checked below, once the flags have changed its settings.
        Some(p) => (load_scene_to_adjust(p, &limits)?, p.clone()),
        None => {
            let p = PathBuf::from(DEFAULT_SCENE_PATH);
            (
                parse_scene_to_adjust(DEFAULT_SCENE, &p, &limits)
                    .context("the built-in scene 3")?,
                p,
            )
        }
    };
    apply_overrides(&mut scene, &args)?;
    if args.tile_rows == 0 {
        return Err(anyhow!("--tile-rows must be at least 1"));
    }
    let threads = Threads {
        count: args.threads,
        pin: args.pin,
        tile_rows: args.tile_rows,
    };
    limits
        .check(&Estimate::render(&scene, threads.workers(), args.tile_rows))
        .map_err(|m| anyhow!("{}: {m}", scene_path.display()))?;
    // From here on files are touched (the output's place is tried): Ctrl-C stops at the
    // next tile, once each file is as it was.
    stop_renders_at_ctrl_c();
    let output = match &args.output {
        Some(o) => o.clone(),
        None => default_output(&scene_path),
    };
    // A bad name or place is refused before rendering, not after.
    FileFormat::from_path(&output)?;
    if args.scene.is_some() {
        check_not_the_scene(&output, &scene_path)?;
    }
    check_writable(&output)?;
    if args.partial {
        check_writable(&partial_path(&output))?;
    }
    let tracer = match (args.tracer, args.simd) {
        (TracerArg::Reference, None) => Tracer::Reference,
        (TracerArg::Reference, Some(_)) => {
            return Err(anyhow!(
                "--simd: the reference tracer has no packets; use --tracer packet"
            ));
        }
        (TracerArg::Packet, None) => Tracer::packet(),
        (TracerArg::Packet, Some(lanes)) => Tracer::Packet(
            Width::from_lanes(lanes)
                .ok_or_else(|| anyhow!("--simd {lanes}: a packet has 1, 4, 8 or 16 lanes"))?,
        ),
    };
    let load = t0.elapsed().as_secs_f64();

    // The image and ray counts of the last render (every render's are the same), the
    // passes of the fastest, and each render's time.
    let mut last = None;
    let mut repeats = Repeats::default();
    for _ in 0..args.repeat {
        // The previous render's image goes first: repeating needs no more memory.
        drop(last.take());
        let t1 = Instant::now();
        let progress = Progress::new(scene.settings.height);
        let rendered = render_cancellable(
            &scene,
            tracer,
            threads,
            &|| progress.row_done(),
            &INTERRUPTED,
        )?;
        progress.bar.finish_and_clear();
        let Rendered {
            image: fb,
            counts,
            passes,
            complete,
        } = rendered;
        if !complete {
            if !args.partial {
                return Err(Interrupted::Nothing.into());
            }
            let partial = partial_path(&output);
            write_image(&partial, &fb, scene.settings.tone_map)?;
            return Err(Interrupted::Partial(partial).into());
        }
        repeats.add(t1.elapsed().as_secs_f64(), passes);
        last = Some((fb, counts));
    }
    let (fb, rays) = last.expect("at least one render (--repeat is at least 1)");
    let (render_seconds, fastest) = repeats.fastest().expect("at least one render");

    let t2 = Instant::now();
    write_image(&output, &fb, scene.settings.tone_map)?;
    let write = t2.elapsed().as_secs_f64();

    if let Some(format) = args.stats {
        let threads = threads.workers();
        let stats = Stats {
            scene: scene_path.display().to_string(),
            tracer: tracer.name(),
            sampler: scene.settings.sampler.name(),
            threads,
            width: fb.width,
            height: fb.height,
            samples: rays.primary,
            rays,
            seconds: Seconds {
                total: t0.elapsed().as_secs_f64(),
                load,
                render: render_seconds,
                write,
            },
            mrays_per_s: rays.total() as f64 / render_seconds / 1e6,
            renders: repeats.into_renders(),
            simd_width: tracer.simd_width(),
            vector_math: raypack::math::VECTOR_MATH,
            isa: Isa::detect(),
            passes: matches!(tracer, Tracer::Packet(_)).then_some(fastest),
        };
        match format {
            StatsFormat::Json => writeln!(std::io::stdout(), "{}", serde_json::to_string(&stats)?),
            StatsFormat::Text => print_stats(&mut std::io::stdout(), &stats, &output),
        }
        .context("cannot write the statistics to stdout")?;
    }
    Ok(())
}

fn run_report(args: ReportArgs) -> Result<()> {
    let root = args.criterion.unwrap_or_else(|| {
        std::env::var_os("CRITERION_HOME")
            .map(PathBuf::from)
            .or_else(|| {
                std::env::var_os("CARGO_TARGET_DIR").map(|t| PathBuf::from(t).join("criterion"))
            })
            .unwrap_or_else(|| PathBuf::from("target/criterion"))
    });
    let results = report::Results::read(&root)?;
    let written = report::write_report(&results, &report::Machine::detect(), &args.output)?;
    for f in &written.files {
        let _ = writeln!(std::io::stdout(), "wrote {}", f.display());
    }
    for m in &written.missing {
        report_to_stderr!("warning: no results for {m}");
    }
    Ok(())
}

fn run_probe(args: ProbeArgs) -> Result<()> {
    if !matches!(
        FileFormat::from_path(&args.output),
        Ok(FileFormat::Hdr | FileFormat::Exr)
    ) {
        return Err(anyhow!(
            "{}: a probe holds HDR radiance; the output must end in .hdr or .exr",
            args.output.display()
        ));
    }
    let mapping = match args.mapping {
        MappingArg::Latlong => Mapping::LatLong,
        MappingArg::Angular => Mapping::Angular,
    };
    let height = args.height.unwrap_or(match mapping {
        Mapping::LatLong => args.width / 2,
        Mapping::Angular => args.width,
    });
    RenderSettings::check_side("width", args.width).map_err(|m| anyhow!("--width: {m}"))?;
    RenderSettings::check_side("height", height).map_err(|m| match args.height {
        Some(_) => anyhow!("--height: {m}"),
        // Not given: it follows from the width.
        None => anyhow!(
            "--width {} makes {}, {height} pixels, but {m}; give --height",
            args.width,
            match mapping {
                Mapping::LatLong => "a lat-long probe half as high",
                Mapping::Angular => "an angular probe as high",
            }
        ),
    })?;
    Limits {
        memory: args.memory_limit,
    }
    .check(&Estimate::image(args.width, height))
    .map_err(|m| anyhow!("{m}"))?;
    check_writable(&args.output)?;
    let fb = Sky::default().render(mapping, args.width, height)?;
    write_image(&args.output, &fb, ToneMap::Clamp { exposure: 1.0 })
}

/// Writes an 8-bit image atomically as PNG.
fn write_png(path: &Path, img: &image::RgbImage) -> Result<()> {
    if !matches!(FileFormat::from_path(path), Ok(FileFormat::Png)) {
        return Err(anyhow!(
            "{}: figures are written as PNG; the output must end in .png",
            path.display()
        ));
    }
    write_atomically(path, |w| Ok(img.write_to(w, image::ImageFormat::Png)?))
}

fn run_samplers(args: SamplersArgs) -> Result<()> {
    write_png(&args.output, &figures::sampler_patterns(args.seed))
}

fn run_aa(args: AaArgs) -> Result<()> {
    let limits = Limits {
        memory: args.memory_limit,
    };
    // Each sampler's render is checked below.
    let mut scene = load_scene_to_adjust(&args.scene, &limits)?;
    let &[x, y, w, h] = args.crop.as_slice() else {
        return Err(anyhow!("--crop takes four numbers, X,Y,WIDTH,HEIGHT"));
    };
    let s = &scene.settings;
    if w == 0 || h == 0 || x.saturating_add(w) > s.width || y.saturating_add(h) > s.height {
        return Err(anyhow!(
            "--crop {x},{y},{w},{h} does not lie inside the {}×{} image",
            s.width,
            s.height
        ));
    }
    if !(1..=64).contains(&args.zoom) {
        return Err(anyhow!("--zoom must be 1 to 64, got {}", args.zoom));
    }
    // Ten crops and their tiling are held at once: keep each to 4 Mpx.
    if w as u64 * h as u64 * (args.zoom as u64).pow(2) > 1 << 22 {
        return Err(anyhow!(
            "--crop {w}×{h} at --zoom {} makes crops over 4 Mpx; crop less or zoom less",
            args.zoom
        ));
    }
    let threads = Threads::new(args.threads);
    // Every sampler's render checked, as `render` checks its one, before any is made.
    let samplers = Sampler::NAMES
        .iter()
        .map(|&name| {
            scene.settings.sampler =
                Sampler::from_name(name, SamplerParams::default()).map_err(|m| anyhow!(m))?;
            let under = |m| anyhow!("{} under `{name}`: {m}", args.scene.display());
            let s = &scene.settings;
            s.sampler.check_fits(s.width, s.height).map_err(under)?;
            limits
                .check(&Estimate::render(
                    &scene,
                    threads.workers(),
                    threads.tile_rows,
                ))
                .map_err(under)?;
            Ok((name, scene.settings.sampler))
        })
        .collect::<Result<Vec<_>>>()?;
    stop_renders_at_ctrl_c();
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("cannot create {}", args.output.display()))?;
    // Not `aa-<stem>.png`: for a scene named after a sampler that is one of the crops.
    let mut grid = std::ffi::OsString::from("aa-");
    grid.push(args.scene.file_stem().unwrap_or(OsStr::new("scene")));
    grid.push("-grid.png");
    let grid = args.output.join(grid);
    for name in Sampler::NAMES {
        check_writable(&args.output.join(format!("aa-{name}.png")))?;
    }
    check_writable(&grid)?;
    let mut crops = Vec::new();
    for (name, sampler) in samplers {
        scene.settings.sampler = sampler;
        let rendered = render_cancellable(&scene, Tracer::packet(), threads, &|| {}, &INTERRUPTED)?;
        if !rendered.complete {
            return Err(Interrupted::Crops(crops.len()).into());
        }
        let fb = rendered.image;
        let crop = figures::crop_zoom(
            &to_srgb8(&fb, scene.settings.tone_map)?,
            x,
            y,
            w,
            h,
            args.zoom,
        );
        write_png(&args.output.join(format!("aa-{name}.png")), &crop)?;
        crops.push(crop);
    }
    write_png(&grid, &figures::tile(&crops, 5, 6))
}

/// The most worker threads `--threads` takes: far more than a machine has cores, and
/// far fewer than would exhaust the system's threads before a pixel is rendered.
const MAX_THREADS: usize = 1024;

fn threads_arg(s: &str) -> Result<usize, String> {
    let n: usize = s
        .parse()
        .map_err(|_| format!("'{s}' is not a number of threads"))?;
    if n > MAX_THREADS {
        return Err(format!("{n} worker threads: at most {MAX_THREADS}"));
    }
    Ok(n)
}

/// `NAME.png` in the current folder for the scene file `dir/NAME.EXT`, the name's
/// bytes as they are (not only UTF-8).
fn default_output(scene: &Path) -> PathBuf {
    let mut name = scene
        .file_stem()
        .unwrap_or(OsStr::new("render"))
        .to_os_string();
    name.push(".png");
    PathBuf::from(name)
}

/// Refuses an output that is the scene file itself (a scene named `NAME.png`, say, whose
/// default output is its own name): writing would destroy the scene.
fn check_not_the_scene(output: &Path, scene: &Path) -> Result<()> {
    if let (Ok(o), Ok(s)) = (std::fs::canonicalize(output), std::fs::canonicalize(scene))
        && o == s
    {
        bail!(
            "{}: the output would replace the scene file itself; name another with -o",
            output.display()
        );
    }
    Ok(())
}

fn print_stats(out: &mut impl Write, s: &Stats, output: &Path) -> std::io::Result<()> {
    writeln!(
        out,
        "{} -> {}: {}×{}, {} tracer, {} sampler, {} thread{}",
        s.scene,
        output.display(),
        s.width,
        s.height,
        s.tracer,
        s.sampler,
        s.threads,
        if s.threads == 1 { "" } else { "s" }
    )?;
    let r = &s.rays;
    writeln!(
        out,
        "rays: {} primary, {} shadow, {} reflection, {} refraction ({} in all)",
        r.primary,
        r.shadow,
        r.reflection,
        r.refraction,
        r.total()
    )?;
    let t = &s.seconds;
    writeln!(
        out,
        "time: {:.3} s render, {:.3} s load, {:.3} s write, {:.3} s total; {:.2} Mrays/s",
        t.render, t.load, t.write, t.total, s.mrays_per_s
    )?;
    if let [first, .., last] = s.renders[..] {
        writeln!(
            out,
            "repeat: the fastest of {} renders (the first {first:.3} s, the last {last:.3} s)",
            s.renders.len()
        )?;
    }
    writeln!(
        out,
        "simd: {} lanes; build uses {}; CPU offers {}; vector math: {}",
        s.simd_width,
        s.isa.build.join(" "),
        s.isa.cpu.join(" "),
        s.vector_math
    )?;
    if let Some(p) = &s.passes {
        for (name, pass) in p.passes() {
            writeln!(
                out,
                "  {name:<12} {:>8.3} thread-s {:>12} rays",
                pass.seconds, pass.rays
            )?;
        }
        writeln!(
            out,
            "shaded lane-wise: {} of {} rays ({:.1} %)",
            p.shade_lanewise,
            p.shade.rays,
            100.0 * p.shade_lanewise as f64 / p.shade.rays.max(1) as f64
        )?;
        writeln!(
            out,
            "spawned lane-wise: {} secondary rays",
            p.spawned_lanewise
        )?;
        writeln!(
            out,
            "traced in chunks: {} rays (of generations beyond {} rays)",
            p.chunked,
            raypack::packet::CHUNK
        )?;
        let (i, o) = (&p.intersect_occupancy, &p.occlude_occupancy);
        // "—" for rays there were none of (a scene without secondary rays, say).
        let ratio = |o: &Occupancy| o.ratio().map_or("—".to_string(), |r| format!("{r:.3}"));
        writeln!(
            out,
            "lane occupancy: intersect {} primary, {} secondary; occlude {} primary, {} secondary",
            ratio(&i.primary),
            ratio(&i.secondary),
            ratio(&o.primary),
            ratio(&o.secondary)
        )?;
    }
    Ok(())
}
