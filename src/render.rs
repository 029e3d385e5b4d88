//! Rendering a scene into a framebuffer: tiles of rows in parallel on a rayon pool of the
//! asked size (optionally pinned to cores with core_affinity; built once and kept for the
//! process), each tile's sampler run round by round through the chosen tracer, ray counts
//! and pass statistics summed over tiles. Every sample carries its own random stream, so
//! the image does not depend on the thread count, the pinning or the tile size.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use crate::clock;
use crate::clock::timed;
use crate::math::Rgb;
use crate::packet::{self, Width};
use crate::reference;
use crate::sampler::{Block, BlockSampler, Sample};
use crate::scene::Scene;
use crate::soa::Soa;
use crate::stats::{PassStats, RayCounts};

pub use crate::framebuffer::Framebuffer;
use crate::framebuffer::{ImageMemory, Unwritten};

/// Which tracer renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tracer {
    /// The scalar reference tracer, one ray at a time.
    Reference,
    /// The packet tracer, packets of this many rays.
    Packet(Width),
}

impl Tracer {
    /// The reference tracer.
    pub fn reference() -> Tracer {
        Tracer::Reference
    }

    /// The packet tracer at the width this build runs natively.
    pub fn packet() -> Tracer {
        Tracer::Packet(Width::native())
    }

    pub fn name(&self) -> &'static str {
        match self {
            Tracer::Reference => "reference",
            Tracer::Packet(_) => "packet",
        }
    }

    /// Rays per packet; 1 for the reference tracer.
    pub fn simd_width(&self) -> usize {
        match self {
            Tracer::Reference => 1,
            Tracer::Packet(w) => w.lanes(),
        }
    }
}

/// How the work is spread over the machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Threads {
    /// Worker threads; 0 is one per core.
    pub count: usize,
    /// Pin worker i to core i (mod the number of cores), so the OS does not migrate it.
    pub pin: bool,
    /// Image rows per tile (a task of the pool). Samplers that share samples between
    /// pixels run over the whole image, in chunks of this many rows' worth of samples.
    pub tile_rows: u32,
}

impl Default for Threads {
    fn default() -> Threads {
        Threads::new(0)
    }
}

impl Threads {
    /// Rows per tile unless asked otherwise.
    pub const TILE_ROWS: u32 = 4;

    pub fn new(count: usize) -> Threads {
        Threads {
            count,
            pin: false,
            tile_rows: Self::TILE_ROWS,
        }
    }

    /// The worker threads a render runs on: `count`, or for 0 one per core (rayon's
    /// default).
    pub fn workers(&self) -> usize {
        match self.count {
            0 => rayon::current_num_threads(),
            n => n,
        }
    }

    /// The worker pool of this thread count and pinning. Pools are built on first use
    /// and kept for the life of the process, as pbrt-v4 keeps its one thread pool: a
    /// render then starts no threads, and the workers' thread-local queues (the packet
    /// tracer's) stay allocated from render to render, at the largest size a batch has
    /// needed. So a process holds the threads of every (count, pinning) it has rendered
    /// with, and renders of the same ones at the same time share their workers.
    fn pool(&self) -> Result<Arc<rayon::ThreadPool>, rayon::ThreadPoolBuildError> {
        type Pools = Vec<((usize, bool), Arc<rayon::ThreadPool>)>;
        static POOLS: Mutex<Pools> = Mutex::new(Vec::new());
        let key = (self.count, self.pin);
        // Only a failed build can panic under the lock, and that is before the push: a
        // poisoned list is still whole.
        let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, pool)) = pools.iter().find(|(k, _)| *k == key) {
            return Ok(Arc::clone(pool));
        }
        let mut builder = rayon::ThreadPoolBuilder::new().num_threads(self.count);
        if self.pin
            && let Some(cores) = core_affinity::get_core_ids().filter(|c| !c.is_empty())
        {
            builder = builder.start_handler(move |i| {
                core_affinity::set_for_current(cores[i % cores.len()]);
            });
        }
        let pool = Arc::new(builder.build()?);
        pools.push((key, Arc::clone(&pool)));
        Ok(pool)
    }
}

/// Why a render could not start.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("cannot start the render threads")]
    Threads(#[from] rayon::ThreadPoolBuildError),
    #[error(transparent)]
    Memory(#[from] ImageMemory),
}

/// What a render produced.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub image: Framebuffer,
    pub counts: RayCounts,
    /// The packet tracer's passes (all zero for the reference tracer).
    pub passes: PassStats,
    /// Whether every pixel was rendered; `false` when the render was cancelled, and then
    /// `image` holds the tiles that finished (black elsewhere) or, for samplers that
    /// share samples, the estimate after the last finished round.
    pub complete: bool,
}

/// A tracer with what it needs for a render.
struct Shader<'a> {
    scene: &'a Scene,
    tracer: Tracer,
    soa: Option<Soa>,
}

impl Shader<'_> {
    /// The radiance of each sample of one round.
    fn shade(
        &self,
        samples: &[Sample],
        counts: &mut RayCounts,
        passes: &mut PassStats,
    ) -> Vec<Rgb> {
        match (self.tracer, &self.soa) {
            (Tracer::Packet(width), Some(soa)) => {
                packet::trace_samples(self.scene, soa, width, samples, counts, passes)
            }
            (Tracer::Reference, _) => samples
                .iter()
                .map(|s| reference::render_sample(self.scene, s.film, s.rng, counts))
                .collect(),
            (Tracer::Packet(_), None) => unreachable!("the packet tracer's buffers are built"),
        }
    }
}

/// Renders `scene` at its settings' size with `tracer` on a pool of `threads`, calling
/// `on_row` after each finished row (for a progress bar).
pub fn render(
    scene: &Scene,
    tracer: Tracer,
    threads: Threads,
    on_row: &(dyn Fn() + Sync),
) -> Result<(Framebuffer, RayCounts), RenderError> {
    let never = AtomicBool::new(false);
    let done = render_cancellable(scene, tracer, threads, on_row, &never)?;
    assert!(done.complete, "a render nobody cancels finishes");
    Ok((done.image, done.counts))
}

/// [`render`], stopping early once `cancel` is set (by a Ctrl-C handler, say): workers
/// finish the tile or chunk they are on and start no more, and the result says it is
/// not [`complete`](Rendered::complete).
///
/// Samplers that share samples between pixels run over the whole image as one block,
/// each round shaded in parallel chunks; the others run tile by tile, tiles in parallel.
pub fn render_cancellable(
    scene: &Scene,
    tracer: Tracer,
    threads: Threads,
    on_row: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Rendered, RenderError> {
    let pool = threads.pool()?;
    let settings = &scene.settings;
    let mut image = Unwritten::new(settings.width, settings.height)?;
    let width = settings.width as usize;
    let tile_rows = threads.tile_rows.max(1);
    let shader = Shader {
        scene,
        tracer,
        soa: matches!(tracer, Tracer::Packet(_)).then(|| Soa::new(&scene.objects)),
    };
    let cancelled = || cancel.load(Ordering::Relaxed);
    let add = |mut a: (RayCounts, PassStats), b: (RayCounts, PassStats)| {
        a.0 += b.0;
        a.1 += b.1;
        a
    };
    // The rate of the passes' clock, over the render.
    let rate = clock::Rate::start();
    let totals = pool.install(|| {
        if settings.sampler.shares_samples() {
            let block = Block {
                y0: 0,
                y1: settings.height,
            };
            let mut totals = (RayCounts::default(), PassStats::default());
            let mut sampler = timed(&mut totals.1.sample, 0, || {
                BlockSampler::new(&settings.sampler, settings.width, block, settings.seed)
            });
            let chunk = width * tile_rows as usize;
            while !sampler.is_done() {
                let round = sampler.round();
                totals.1.sample.rays += round.len() as u64;
                let (radiance, t): (Vec<Vec<Rgb>>, Vec<(RayCounts, PassStats)>) = round
                    .par_chunks(chunk)
                    .map(|samples| {
                        let mut t = (RayCounts::default(), PassStats::default());
                        if cancelled() {
                            return (Vec::new(), t);
                        }
                        (shader.shade(samples, &mut t.0, &mut t.1), t)
                    })
                    .unzip();
                if cancelled() {
                    break; // the round is incomplete: keep the last whole one
                }
                totals = t.into_iter().fold(totals, add);
                let radiance = radiance.concat();
                timed(&mut totals.1.reconstruct, radiance.len(), || {
                    sampler.submit(radiance)
                });
            }
            timed(&mut totals.1.reconstruct, 0, || {
                image.all().write(|i| sampler.pixel(i))
            });
            (0..settings.height).for_each(|_| on_row());
            (totals, sampler.is_done())
        } else {
            let totals = image
                .par_chunks(width * tile_rows as usize)
                .enumerate()
                .map(|(tile, pixels)| {
                    let mut t = (RayCounts::default(), PassStats::default(), 0);
                    if cancelled() {
                        pixels.write(|_| Rgb::ZERO);
                        return t;
                    }
                    let y0 = tile as u32 * tile_rows;
                    let block = Block {
                        y0,
                        y1: y0.saturating_add(tile_rows).min(settings.height),
                    };
                    let mut sampler = timed(&mut t.1.sample, 0, || {
                        BlockSampler::new(&settings.sampler, settings.width, block, settings.seed)
                    });
                    while !sampler.is_done() {
                        let samples = sampler.round();
                        t.1.sample.rays += samples.len() as u64;
                        let radiance = shader.shade(samples, &mut t.0, &mut t.1);
                        timed(&mut t.1.reconstruct, radiance.len(), || {
                            sampler.submit(radiance)
                        });
                    }
                    timed(&mut t.1.reconstruct, 0, || match sampler.fixed_pixels() {
                        Some(each) => pixels.write_each(each),
                        None => pixels.write(|i| sampler.pixel(i)),
                    });
                    (block.y0..block.y1).for_each(|_| on_row());
                    t.2 = block.y1 - block.y0;
                    t
                })
                .reduce(Default::default, |a, b| {
                    let (c, p) = add((a.0, a.1), (b.0, b.1));
                    (c, p, a.2 + b.2)
                });
            ((totals.0, totals.1), totals.2 == settings.height)
        }
    });
    let ((counts, mut passes), complete) = totals;
    passes.ticks_to_seconds(rate.seconds_per_tick());
    Ok(Rendered {
        image: image.finish(),
        counts,
        passes,
        complete,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_thread_count_and_pinning_has_one_pool_for_the_process() {
        let pool = Threads::new(2).pool().unwrap();
        assert_eq!(pool.current_num_threads(), 2);
        let other_tiles = Threads {
            tile_rows: 9,
            ..Threads::new(2)
        };
        assert!(Arc::ptr_eq(&pool, &other_tiles.pool().unwrap()));
        let pinned = Threads {
            pin: true,
            ..Threads::new(2)
        };
        assert!(!Arc::ptr_eq(&pool, &pinned.pool().unwrap()));
        assert_eq!(Threads::new(1).pool().unwrap().current_num_threads(), 1);
    }
}
