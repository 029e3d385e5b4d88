//! Rendering a scene into a framebuffer: rows in parallel on a rayon pool of the asked
//! size (optionally pinned to cores with core_affinity), ray counts summed over rows.

use rayon::prelude::*;

use crate::math::{Rgb, Vec2};
use crate::reference;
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

/// Renders `scene` at its settings' size on a pool of `threads`, calling `on_row` after
/// each finished row (for a progress bar).
pub fn render(
    scene: &Scene,
    tracer: Tracer,
    threads: Threads,
    on_row: &(dyn Fn() + Sync),
) -> Result<(Framebuffer, RayCounts), rayon::ThreadPoolBuildError> {
    let pool = threads.pool()?;
    let mut fb = Framebuffer::new(scene.settings.width, scene.settings.height);
    let width = fb.width as usize;
    let counts = pool.install(|| {
        fb.pixels
            .par_chunks_mut(width)
            .enumerate()
            .map(|(y, row)| {
                let mut counts = RayCounts::default();
                match tracer {
                    Tracer::Reference => {
                        let mut scratch: Vec<Vec2> = Vec::new();
                        for (x, px) in row.iter_mut().enumerate() {
                            *px = reference::render_pixel(
                                scene,
                                x as u32,
                                y as u32,
                                &mut scratch,
                                &mut counts,
                            );
                        }
                    }
                }
                on_row();
                counts
            })
            .reduce(RayCounts::default, |mut a, b| {
                a += b;
                a
            })
    });
    Ok((fb, counts))
}
