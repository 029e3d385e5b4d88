//! Rendering a scene into a framebuffer: rows in parallel on a rayon pool of the asked
//! size (optionally pinned to cores with core_affinity), ray counts summed over rows.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::math::Rgb;
use crate::reference;
use crate::sampler::{Block, BlockSampler, Sample};
use crate::scene::Scene;
use crate::stats::RayCounts;

/// Linear float RGB, row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Rgb>,
}

impl Framebuffer {
    pub fn new(width: u32, height: u32) -> Framebuffer {
        Framebuffer {
            width,
            height,
            pixels: vec![Rgb::ZERO; width as usize * height as usize],
        }
    }

    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        self.pixels[y as usize * self.width as usize + x as usize]
    }
}

/// Which tracer renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tracer {
    /// The scalar reference tracer, one ray at a time.
    Reference,
}

impl Tracer {
    pub fn name(&self) -> &'static str {
        match self {
            Tracer::Reference => "reference",
        }
    }
}

/// How the work is spread over the machine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Threads {
    /// Worker threads; 0 is one per core.
    pub count: usize,
    /// Pin worker i to core i (mod the number of cores), so the OS does not migrate it.
    pub pin: bool,
}

impl Threads {
    pub fn new(count: usize) -> Threads {
        Threads { count, pin: false }
    }

    fn pool(&self) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
        let mut builder = rayon::ThreadPoolBuilder::new().num_threads(self.count);
        if self.pin
            && let Some(cores) = core_affinity::get_core_ids().filter(|c| !c.is_empty())
        {
            builder = builder.start_handler(move |i| {
                core_affinity::set_for_current(cores[i % cores.len()]);
            });
        }
        builder.build()
    }
}

/// Shades one round of camera samples with the reference tracer.
fn shade_round(scene: &Scene, samples: &[Sample], counts: &mut RayCounts) -> Vec<Rgb> {
    samples
        .iter()
        .map(|s| reference::render_sample(scene, s.film, s.rng, counts))
        .collect()
}

/// Renders `scene` at its settings' size on a pool of `threads`, calling `on_row` after
/// each finished row (for a progress bar).
pub fn render(
    scene: &Scene,
    tracer: Tracer,
    threads: Threads,
    on_row: &(dyn Fn() + Sync),
) -> Result<(Framebuffer, RayCounts), rayon::ThreadPoolBuildError> {
    let never = AtomicBool::new(false);
    let done = render_cancellable(scene, tracer, threads, on_row, &never)?;
    Ok(done.expect("a render nobody cancels finishes"))
}

/// [`render`], stopping early — `None` — once `cancel` is set (by a Ctrl-C handler, say):
/// workers finish the row or chunk they are on and start no more.
///
/// Samplers that share samples between pixels run over the whole image as one block,
/// each round shaded in parallel chunks; the others run row by row, rows in parallel.
pub fn render_cancellable(
    scene: &Scene,
    tracer: Tracer,
    threads: Threads,
    on_row: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Option<(Framebuffer, RayCounts)>, rayon::ThreadPoolBuildError> {
    let pool = threads.pool()?;
    let settings = &scene.settings;
    let mut fb = Framebuffer::new(settings.width, settings.height);
    let width = fb.width as usize;
    let Tracer::Reference = tracer;
    let cancelled = || cancel.load(Ordering::Relaxed);
    let add = |mut a: RayCounts, b: RayCounts| {
        a += b;
        a
    };
    let counts = pool.install(|| {
        if settings.sampler.shares_samples() {
            let block = Block {
                y0: 0,
                y1: settings.height,
            };
            let mut sampler =
                BlockSampler::new(&settings.sampler, settings.width, block, settings.seed);
            let mut counts = RayCounts::default();
            while !sampler.is_done() {
                const CHUNK: usize = 4096;
                let (radiance, c): (Vec<Vec<Rgb>>, Vec<RayCounts>) = sampler
                    .round()
                    .par_chunks(CHUNK)
                    .map(|chunk| {
                        let mut c = RayCounts::default();
                        if cancelled() {
                            return (Vec::new(), c);
                        }
                        (shade_round(scene, chunk, &mut c), c)
                    })
                    .unzip();
                if cancelled() {
                    return None;
                }
                counts = c.into_iter().fold(counts, add);
                sampler.submit(&radiance.concat());
            }
            fb.pixels = sampler.pixels();
            (0..settings.height).for_each(|_| on_row());
            Some(counts)
        } else {
            let counts = fb
                .pixels
                .par_chunks_mut(width)
                .enumerate()
                .map(|(y, row)| {
                    let mut counts = RayCounts::default();
                    if cancelled() {
                        return counts;
                    }
                    let block = Block {
                        y0: y as u32,
                        y1: y as u32 + 1,
                    };
                    let mut sampler =
                        BlockSampler::new(&settings.sampler, settings.width, block, settings.seed);
                    while !sampler.is_done() {
                        let radiance = shade_round(scene, sampler.round(), &mut counts);
                        sampler.submit(&radiance);
                    }
                    row.copy_from_slice(&sampler.pixels());
                    on_row();
                    counts
                })
                .reduce(RayCounts::default, add);
            (!cancelled()).then_some(counts)
        }
    });
    Ok(counts.map(|c| (fb, c)))
}
