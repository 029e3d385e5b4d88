//! The data-oriented packet tracer: the same images as the [`reference`](crate::reference)
//! tracer, made a batch at a time. A batch (a tile's round of camera samples) flows
//! through separate passes over structure-of-arrays queues:
//!
//! 1. **camera** — each sample's camera rays (one per lens sample) into the first
//!    generation's queue, with their paths' state;
//! 2. **intersect** — the closest hit of every queued ray, W rays at a time against the
//!    [`Soa`] buffers (W = 1, 4, 8 or 16, the lane type `L`);
//! 3. **shade** — a packet at a time, in the steps of [`whitted::shade`]: hit attributes
//!    gathered, ambient light added, a feeler to each point light that the point faces
//!    written to that light's shadow queue (its direction, distance and Lambert + Blinn
//!    radiance: [`whitted::light_geometry`], [`whitted::light_radiance`]), the feelers to
//!    the samples of each area light to the area lights' queue (their radiance W samples
//!    at a time: they share the point) and reflection/refraction/glossy rays to the next
//!    generation's queues, each with its throughput weight and its path's state.
//!    Lane-wise, object by object, where every object the packet hits is an
//!    untransformed plane, or sphere of an untextured material, without a bump map or
//!    image texture (`--stats` counts those hits; the packet's misses take the
//!    background, lane-wise where it is constant; a packet that hits nothing takes it
//!    lane-wise, a probe's looked up for the whole packet at once): the
//!    surfaces, the point lights' feelers and, unless a material is
//!    glossy, the bounces ([`whitted::split`]). Else ray by ray, as always at W = 1;
//! 4. **occlude** — any hit of every feeler, W at a time, the area lights' queue first,
//!    then each point light's, stopping once a packet is all blocked; unblocked feelers
//!    add their radiance to their sample as each packet is done;
//! 5. the next generation is traced the same way, its reflected rays, then its
//!    refracted ones, until it is empty (the depth limit ends every path); one of more
//!    than [`CHUNK`] rays a chunk at a time, each chunk's descendants before the next,
//!    so that the queues' memory grows with the depth, not with the ray tree.
//!
//! What the samples gather is kept in columns (`queue::Radiance`): a packet whose rays
//! are of consecutive samples (a camera generation's, mostly) adds to them lane-wise.
//! Sample generation and reconstruction are the sampler's ([`crate::sampler`]).
//! Every lane computes exactly what the reference tracer computes for its ray (the
//! kernels are the same functions); only the order in which radiance is summed differs.

mod queue;

use std::cell::RefCell;
use std::marker::PhantomData;

use wide::{f32x4, f32x8, f32x16};

use crate::clock::Laps;
use crate::light::AreaLight;
use crate::math::lanes::V3;
use crate::math::lanes::{LaneMask, Lanes, Rays};
use crate::math::{Ray, Rgb, SampleRng, Vec3};
use crate::sampler::Sample;
use crate::scene::{ObjectId, Scene};
use crate::shading::{self, MaterialId};
use crate::soa::{NO_HIT, Soa, hit_id};
use crate::stats::{Occupancy, PassStats, RayCounts};
use crate::whitted::{self, Bounce, LitPoint, PathRay, Sink};
use queue::{
    Columns, FILM_COLUMNS, Hits, MediaTable, NO_MEDIUM, PathLanes, Radiance, RayQueue, ShadowQueue,
};

/// Rays per packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Width {
    W1 = 1,
    W4 = 4,
    W8 = 8,
    W16 = 16,
}

impl Width {
    pub const ALL: [Width; 4] = [Width::W1, Width::W4, Width::W8, Width::W16];

    pub fn lanes(self) -> usize {
        self as usize
    }

    pub fn from_lanes(lanes: usize) -> Option<Width> {
        Width::ALL.into_iter().find(|w| w.lanes() == lanes)
    }

    /// The widest packet this build runs in one register ([`Width::in_one_register`] of
    /// the extensions it was compiled for). Wider packets still work everywhere (`wide`
    /// emulates them).
    pub fn native() -> Width {
        Width::in_one_register(&crate::stats::Isa::built_for())
    }

    /// The widest packet one register holds in a build for the vector extensions
    /// `extensions` (as [`crate::stats::Isa`] names them): 16 with AVX-512, 8 with AVX,
    /// else 4 (SSE).
    pub fn in_one_register(extensions: &[&str]) -> Width {
        if extensions.contains(&"avx512f") {
            Width::W16
        } else if extensions.contains(&"avx") {
            Width::W8
        } else {
            Width::W4
        }
    }
}

/// Camera samples traced together, at most: the queues of a batch are reused from batch
/// to batch, so this bounds their memory whatever the samples per pixel; and it is many
/// packets, so packets stay full.
pub const BATCH: usize = 1024;

/// Bytes of a row of the ray queues, the hits, the shadow queues, the samples' radiance
/// and the camera pass's film points, and the room queues can grow to: for
/// [`crate::budget`].
pub use queue::{
    FEELER_BYTES, FILM_BYTES, HIT_BYTES, RADIANCE_BYTES, RAY_BYTES, growing_room, most_room,
};

/// Traces camera samples with packets of `width` rays, [`BATCH`] samples at a time,
/// returning each sample's radiance.
pub fn trace_samples(
    scene: &Scene,
    soa: &Soa,
    width: Width,
    samples: &[Sample],
    counts: &mut RayCounts,
    stats: &mut PassStats,
) -> Vec<Rgb> {
    let mut radiance = Vec::with_capacity(samples.len());
    WORKSPACE.with_borrow_mut(|w| {
        for batch in samples.chunks(BATCH) {
            let out = &mut radiance;
            match width {
                Width::W1 => trace::<f32>(w, scene, soa, batch, counts, stats, out),
                Width::W4 => trace::<f32x4>(w, scene, soa, batch, counts, stats, out),
                Width::W8 => trace::<f32x8>(w, scene, soa, batch, counts, stats, out),
                Width::W16 => trace::<f32x16>(w, scene, soa, batch, counts, stats, out),
            }
        }
    });
    radiance
}

/// The lanes of a packet starting at `start` of a queue of `len` rays that hold a ray.
fn lanes_used<L: Lanes>(start: usize, len: usize) -> usize {
    (len - start).min(L::WIDTH)
}

/// Each lane's number, 0, 1, … `L::WIDTH − 1`.
#[inline(always)]
fn lane_numbers<L: Lanes>() -> L {
    const LANE: [f32; 16] = [
        0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0,
    ];
    L::load(&LANE)
}

/// The lanes set in `bits` (lane i for bit i), lowest first.
#[inline(always)]
fn set_lanes(mut bits: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (bits != 0).then(|| {
            let lane = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            lane
        })
    })
}

/// The mask of the first `active` lanes. By comparing lane numbers, not by loading lanes
/// just written one by one, which would stall the load until those stores retire.
#[inline(always)]
fn first_lanes<L: Lanes>(active: usize) -> L::Mask {
    lane_numbers::<L>().lt(L::splat(active as f32))
}

/// The queues a batch flows through, kept per thread from batch to batch so that their
/// memory is allocated once.
#[derive(Default)]
struct Workspace {
    /// The generations of rays being traced, by depth: the camera's at 0
    /// ([`Generation`]).
    generations: Vec<Generation>,
    /// The feelers of a generation: to the area lights' samples ([`AREA_FEELERS`]),
    /// then to each point light in turn. Tested in that order, they add to their
    /// samples in the order the feelers of one queue, light after light, would.
    shadows: Vec<ShadowQueue>,
    hits: Hits,
    /// What the batch's samples gather.
    radiance: Radiance,
    /// The film points of a batch's samples, and their camera paths' random streams
    /// (two words), for the pinhole camera pass.
    film: Columns<FILM_COLUMNS>,
    /// The media of the batch's rays.
    media: MediaTable,
}

/// A generation of rays: the camera's, or those spawned by a chunk of the generation
/// before it (the whole of it, mostly).
#[derive(Default)]
struct Generation {
    /// The camera or reflected rays, then the refracted ([`REFLECTED`], [`REFRACTED`]).
    /// Traced in that order, they add to their samples in an order that does not depend
    /// on the packet width: each generation's reflections are written lane-wise as one
    /// block, its refractions as another.
    spawned: [RayQueue; 2],
    /// The chunk of `spawned` being traced, where those are more than [`CHUNK`] rays: of
    /// the reflected rays, then of the refracted.
    chunk: RayQueue,
}

/// The most rays of one generation traced together, a whole number of packets of every
/// width. A generation of more (a ray tree that grows with each bounce: glass between
/// mirrors, under a small bailout) is traced a chunk at a time, each chunk's descendants
/// before the next chunk, so that the queues hold at most this many rays per
/// generation and their children (and a batch needs memory in proportion to the depth,
/// not to the size of its ray trees). Far more than a batch's generation has in the
/// scenes of SCENES.md, whose generations are traced whole.
pub const CHUNK: usize = 4 * BATCH;

/// The queue of a generation's camera and reflected rays, and of its refracted rays.
const REFLECTED: usize = 0;
const REFRACTED: usize = 1;

/// The shadow queue of the feelers to area lights, and the first of the point lights'
/// (light `l`'s is `POINT_FEELERS + l`).
const AREA_FEELERS: usize = 0;
const POINT_FEELERS: usize = 1;

thread_local! {
    static WORKSPACE: RefCell<Workspace> = RefCell::default();
}

/// Traces one batch of samples through the passes, generation by generation, and
/// appends each sample's radiance to `out`.
fn trace<L: Lanes>(
    w: &mut Workspace,
    scene: &Scene,
    soa: &Soa,
    samples: &[Sample],
    counts: &mut RayCounts,
    stats: &mut PassStats,
    out: &mut Vec<Rgb>,
) {
    let Workspace {
        generations,
        shadows,
        hits,
        radiance,
        film,
        media,
    } = w;
    radiance.reset(samples.len());
    media.clear();
    if generations.is_empty() {
        generations.push(Generation::default());
    }
    // Empty already, unless a batch before this one stopped halfway (a panic).
    for g in generations.iter_mut() {
        g.spawned.iter_mut().for_each(RayQueue::clear);
    }
    shadows.resize_with(POINT_FEELERS + scene.lights.len(), ShadowQueue::default);
    shadows.iter_mut().for_each(ShadowQueue::clear);

    let mut laps = Laps::start();
    let queue = &mut generations[0].spawned[REFLECTED];
    if scene.camera.lens.is_pinhole() {
        pinhole_rays::<L>(scene, samples, film, queue, media);
    } else {
        for (slot, s) in samples.iter().enumerate() {
            whitted::camera_rays(scene, s.film, s.rng, |path, weight| {
                debug_assert_eq!(path.media, media.get(MediaTable::OPEN));
                queue.push(&path, MediaTable::OPEN, slot as u32, Rgb::splat(weight));
            });
        }
    }
    laps.lap(&mut stats.camera, samples.len());
    counts.primary += generations[0].spawned[REFLECTED].len() as u64;

    let mut batch = Batch {
        scene,
        soa,
        generations,
        shadows,
        hits,
        radiance,
        media,
        counts,
        stats,
        laps,
    };
    batch.trace_generation::<L>(0);
    radiance.append_to(out);
}

/// What the passes of a batch's generations work with.
struct Batch<'a> {
    scene: &'a Scene,
    soa: &'a Soa,
    generations: &'a mut Vec<Generation>,
    shadows: &'a mut Vec<ShadowQueue>,
    hits: &'a mut Hits,
    radiance: &'a mut Radiance,
    media: &'a mut MediaTable,
    counts: &'a mut RayCounts,
    stats: &'a mut PassStats,
    /// The clock of the passes, from the camera pass's end on.
    laps: Laps,
}

impl Batch<'_> {
    /// Traces generation `depth`'s spawned rays and all they spawn, whole or
    /// [`CHUNK`] rays at a time (the reflected ones, then the refracted), and clears it.
    fn trace_generation<L: Lanes>(&mut self, depth: usize) {
        let spawned = &self.generations[depth].spawned;
        if spawned.iter().map(RayQueue::len).sum::<usize>() <= CHUNK {
            self.trace_chunk::<L>(depth, false);
        } else {
            for kind in [REFLECTED, REFRACTED] {
                let len = self.generations[depth].spawned[kind].len();
                for start in (0..len).step_by(CHUNK) {
                    let Generation { spawned, chunk } = &mut self.generations[depth];
                    chunk.copy_rows(&spawned[kind], start..len.min(start + CHUNK));
                    self.stats.chunked += chunk.len() as u64;
                    self.trace_chunk::<L>(depth, true);
                }
            }
        }
        self.generations[depth]
            .spawned
            .iter_mut()
            .for_each(RayQueue::clear);
    }

    /// Intersects and shades the rays of generation `depth` (its chunk if `chunked`,
    /// else all it spawned), tests their feelers, then traces the generation they
    /// spawn.
    fn trace_chunk<L: Lanes>(&mut self, depth: usize, chunked: bool) {
        if self.generations.len() == depth + 1 {
            self.generations.push(Generation::default());
        }
        let stats = &mut *self.stats;
        let (i_occ, o_occ) = if depth == 0 {
            (
                &mut stats.intersect_occupancy.primary,
                &mut stats.occlude_occupancy.primary,
            )
        } else {
            (
                &mut stats.intersect_occupancy.secondary,
                &mut stats.occlude_occupancy.secondary,
            )
        };
        let (this, rest) = self.generations[depth..].split_at_mut(1);
        let queues: &mut [RayQueue] = match chunked {
            true => std::slice::from_mut(&mut this[0].chunk),
            false => &mut this[0].spawned,
        };
        let next = &mut rest[0].spawned;
        // The reflected rays (and the camera's), then the refracted.
        let laps = &mut self.laps;
        for queue in queues.iter_mut().filter(|q| !q.is_empty()) {
            *i_occ += intersect::<L>(self.soa, queue, self.hits);
            laps.lap(&mut stats.intersect, queue.len());
            let queues = Queues {
                shadows: self.shadows,
                next,
                media: self.media,
            };
            let (hits_lanewise, spawned_lanewise) = shade::<L>(
                self.scene,
                queue,
                self.hits,
                queues,
                self.radiance,
                self.counts,
            );
            laps.lap(&mut stats.shade, queue.len());
            stats.shade_lanewise += hits_lanewise;
            stats.spawned_lanewise += spawned_lanewise;
        }
        for shadows in self.shadows.iter_mut().filter(|s| s.len() > 0) {
            *o_occ += occlude::<L>(self.soa, shadows, self.radiance);
            laps.lap(&mut stats.occlude, shadows.len());
            shadows.clear();
        }
        if next.iter().any(|q| !q.is_empty()) {
            self.trace_generation::<L>(depth + 1);
        }
    }
}

/// The queues the shading pass writes.
struct Queues<'a> {
    /// The generation's feelers, by light ([`AREA_FEELERS`], [`POINT_FEELERS`]).
    shadows: &'a mut [ShadowQueue],
    /// The next generation of rays: reflected ([`REFLECTED`]), then refracted.
    next: &'a mut [RayQueue; 2],
    media: &'a mut MediaTable,
}

/// The shading pass: every ray of `queue` with its nearest hit of `hits` shaded or given
/// the background, into the queues and `radiance`, a packet at a time. A packet whose
/// hits all have a lane-wise surface and diffuse colour ([`hit_points`]: untransformed
/// planes, and untransformed spheres of untextured materials, without bump maps or image
/// textures) is shaded lane-wise in the steps of [`whitted::shade`]: its hit points
/// object by object, then its frames ([`whitted::frame`]), ambient light and point
/// lights' feelers at once, then its bounces ([`bounce_lanes`]; ray by ray by
/// [`whitted::bounce`] if a material is glossy) and each hit's area lights; its misses
/// take the background. A packet that hits nothing takes its background lane-wise too
/// (the sky of scene 3, say, or a probe's radiance, looked up for the packet at once:
/// [`misses`]). Any other packet, and
/// every ray at W = 1, is shaded ray by ray by [`whitted::shade`] itself.
/// Both give each ray the same bits, and the queues and samples receive what they would
/// from the rays one by one, in the same order. Returns how many hits it shaded
/// lane-wise, and how many rays it spawned lane-wise. Not inlined, so that profiles show
/// the pass as a function of its own (a call per bounce of a batch costs nothing
/// measurable).
#[inline(never)]
fn shade<L: Lanes>(
    scene: &Scene,
    queue: &RayQueue,
    hits: &Hits,
    queues: Queues,
    radiance: &mut Radiance,
    counts: &mut RayCounts,
) -> (u64, u64) {
    let mut queues = queues;
    let len = queue.len();
    let (mut lanewise, mut spawned) = (0, 0);
    // Lanes beyond a packet's rays keep what an earlier packet left: they are masked.
    let mut spill = Spill::default();
    // Each hit's material and object, as `hit_points` finds them.
    let mut objects = [(0, 0); 16];
    for start in (0..len).step_by(L::WIDTH) {
        let used = lanes_used::<L>(start, len);
        let used_lanes = first_lanes::<L>(used);
        let rays = queue.packet::<L>(start);
        let (t, id) = hits.lanes::<L>(start);
        let hit = !id.same_bits(L::splat(f32::from_bits(NO_HIT))) & used_lanes;
        let background = scene.background.constant();
        // At W = 1 every ray goes ray by ray, so that the tests' comparison of every
        // width with W = 1, bit for bit, compares lane-wise shading with `whitted::shade`
        // (lane-wise, one lane would take a little less time).
        let by_lanes = L::WIDTH > 1;
        if by_lanes && !hit.any() {
            // Every ray misses: the background lane-wise, a probe's looked up for the
            // whole packet at once.
            let sky = match background {
                Some(c) => V3::broadcast(c),
                None => {
                    let missed = misses(scene, queue, start, used_lanes.bits());
                    let channel = |c: usize| L::load(&missed.map(|m| m[c]));
                    V3::new(channel(0), channel(1), channel(2))
                }
            };
            let arriving = queue.weights::<L>(start) * sky;
            let added = (used_lanes, used_lanes, arriving);
            add_arriving(queue, start, added, |_| Rgb::ZERO, radiance, &mut spill);
            continue;
        }
        let points = match by_lanes {
            false => None,
            true => hit_points(scene, &rays, queue, (t, id, hit), hits, start, &mut objects),
        };
        // The misses' backgrounds, all looked up before any is added: a probe's, or any
        // for ray-by-ray shading (a constant one is added lane-wise below).
        let missed = match background.is_none() || points.is_none() {
            true => misses(scene, queue, start, (used_lanes & !hit).bits()),
            false => [Rgb::ZERO; 16],
        };
        let Some(h) = points else {
            for r in start..start + used {
                match hits.get(r) {
                    // As `QueueSink::radiance` adds it.
                    None => {
                        let miss = missed[r - start];
                        radiance.add(queue.slot(r) as usize, queue.weight(r) * miss);
                    }
                    Some(hit) => {
                        let path = queue.path(r, queues.media);
                        let mut sink = QueueSink::<L>::new(queue, r, &mut queues, radiance, counts);
                        whitted::shade(scene, &path, hit, &mut sink);
                    }
                }
            }
            continue;
        };
        let hit_bits = h.hit.bits();
        lanewise += hit_bits.count_ones() as u64;

        // What each ray adds to its sample, weighted: the ambient light of its hit, or
        // the background, lane-wise where that is constant; then added ray by ray (two
        // rays of one sample may share the packet).
        let f = whitted::frame(h.p, h.normal, h.normal, rays.dir);
        let weights = queue.weights(start);
        let ambient = shading::ambient_lanes(h.absorbed, scene.ambient, h.diffuse);
        let slots = queue.slots(start);
        // The misses take a constant background lane-wise; a probe's (looked up above
        // for the whole packet) is added ray by ray.
        let (from_lanes, arriving) = match background {
            Some(c) => (used_lanes, V3::select(h.hit, ambient, V3::broadcast(c))),
            None => (h.hit, ambient),
        };
        let miss = |r: usize| queue.weight(r) * missed[r - start];
        let added = (used_lanes, from_lanes, weights * arriving);
        add_arriving(queue, start, added, miss, radiance, &mut spill);
        // A feeler to each point light, as `whitted::light_sample` makes one ray's.
        for (l, light) in scene.lights.iter().enumerate() {
            let (dir, distance) = whitted::light_geometry(h.p, V3::broadcast(light.position));
            // None where the light is behind the surface.
            let facing = !f.ns.dot(dir).le(L::splat(0.0)) & h.hit;
            if !facing.any() {
                continue;
            }
            let radiance = whitted::light_radiance(
                f.ns,
                dir,
                f.v,
                h.diffuse,
                h.specular,
                h.shininess,
                V3::broadcast(light.color),
                h.absorbed,
            );
            let rays = Rays {
                origin: f.above,
                dir,
            };
            counts.shadow += queues.shadows[POINT_FEELERS + l].push_where(
                facing,
                rays,
                distance,
                slots,
                weights * radiance,
            );
        }
        // The bounces lane-wise, unless a material is glossy.
        let bounce_lanewise = h.glossy == 0;
        let spawns = h.spawning.bits();
        if bounce_lanewise && spawns != 0 {
            spawned += bounce_lanes(scene, queue, start, &h, &f, &objects, &mut queues, counts);
        }
        // The hits left to shade ray by ray: every one under area lights, and the
        // glossy packets' hits that spawn.
        let rest = match (scene.area_lights.is_empty(), bounce_lanewise) {
            (false, _) => hit_bits,
            (true, false) => spawns,
            (true, true) => 0,
        };
        if rest == 0 {
            continue;
        }

        // Each of those hits' area lights and bounces, from its lane of the packet's
        // values, in lane order.
        let front = f.front.bits();
        spill.store(Spill::N, f.n);
        spill.store(Spill::NS, f.ns);
        spill.store(Spill::V, f.v);
        spill.store(Spill::ABOVE, f.above);
        spill.store(Spill::BELOW, f.below);
        spill.store(Spill::P, h.p);
        spill.store(Spill::DIFFUSE, h.diffuse);
        spill.store(Spill::ABSORBED, h.absorbed);
        for i in set_lanes(rest) {
            let r = start + i;
            let f = whitted::Frame::<f32> {
                front: front & (1 << i) != 0,
                n: spill.get(Spill::N, i).into(),
                ns: spill.get(Spill::NS, i).into(),
                v: spill.get(Spill::V, i).into(),
                above: spill.get(Spill::ABOVE, i).into(),
                below: spill.get(Spill::BELOW, i).into(),
            };
            let absorbed = spill.get(Spill::ABSORBED, i);
            let (material, object) = objects[i];
            let mut sink = QueueSink::<L>::new(queue, r, &mut queues, radiance, counts);
            if !scene.area_lights.is_empty() {
                let m = &scene.materials[material as usize];
                let at = LitPoint {
                    p: spill.get(Spill::P, i),
                    origin: f.above.into(),
                    ns: f.ns.into(),
                    v: f.v.into(),
                    diffuse: spill.get(Spill::DIFFUSE, i),
                    specular: m.specular,
                    shininess: m.shininess,
                    absorbed,
                };
                whitted::area_lights(scene, &at, queue.rng(r), &mut sink);
            }
            if !bounce_lanewise && spawns >> i & 1 == 1 {
                let path = queue.path(r, sink.table);
                whitted::bounce(scene, &path, material, object, absorbed, &f, &mut sink);
            }
        }
    }
    (lanewise, spawned)
}

/// [`whitted::miss`] of each ray `start + i` of `queue` whose lane is set in `lanes`, in
/// lane `i` (black in the others; the same bits): the background of every miss of a
/// packet at once ([`radiance_of_each`](crate::background::Background::radiance_of_each)),
/// so that a probe's lookups overlap.
#[inline(always)]
fn misses(scene: &Scene, queue: &RayQueue, start: usize, lanes: u32) -> [Rgb; 16] {
    let mut out = [Rgb::ZERO; 16];
    if lanes == 0 {
        return out;
    }
    let (mut dirs, mut missed) = ([Vec3::ZERO; 16], [Rgb::ZERO; 16]);
    let n = lanes.count_ones() as usize;
    for (k, i) in set_lanes(lanes).enumerate() {
        dirs[k] = queue.ray(start + i).dir;
    }
    scene
        .background
        .radiance_of_each(&dirs[..n], &mut missed[..n]);
    for (k, i) in set_lanes(lanes).enumerate() {
        out[i] = missed[k];
    }
    out
}

/// Adds to the sample of each ray `start + i` of `queue` in the lanes `lanes` what
/// arrives along it: lane `i` of `arriving` where `from_lanes` has that lane, else
/// `by_ray(start + i)`. Lane-wise where the lanes' samples are consecutive (one ray per
/// sample); else ray by ray in lane order, through `spill`, as two rays of one sample
/// add when shaded ray by ray.
#[inline(always)]
fn add_arriving<L: Lanes>(
    queue: &RayQueue,
    start: usize,
    (lanes, from_lanes, arriving): (L::Mask, L::Mask, V3<L>),
    by_ray: impl Fn(usize) -> Rgb,
    radiance: &mut Radiance,
    spill: &mut Spill,
) {
    let (bits, lanewise) = (lanes.bits(), from_lanes.bits());
    let slots = queue.slots::<L>(start);
    if let Some(from) = queue::consecutive(slots, lanes, |i| queue.slot_f32(start + i)) {
        radiance.add_lanes(from, lanes & from_lanes, arriving);
        for i in set_lanes(bits & !lanewise) {
            radiance.add(from + i, by_ray(start + i));
        }
    } else {
        spill.store(Spill::ARRIVING, arriving);
        for i in set_lanes(bits) {
            let slot = queue.slot(start + i) as usize;
            match lanewise >> i & 1 == 1 {
                true => radiance.add(slot, spill.get(Spill::ARRIVING, i)),
                false => radiance.add(slot, by_ray(start + i)),
            }
        }
    }
}

/// [`whitted::bounce`] of the hits `h.spawning` of the packet of `queue` from `start`,
/// lane-wise, none of their materials glossy: the split between reflection and
/// refraction ([`whitted::split`]), the rays spawned and their weights; written to the
/// next generation's queues in the order in which ray-by-ray shading writes them. `f` is
/// the packet's frame, `objects` each lane's material and object. Returns how many rays
/// it spawned.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn bounce_lanes<L: Lanes>(
    scene: &Scene,
    queue: &RayQueue,
    start: usize,
    h: &HitPoints<L>,
    f: &whitted::Frame<L>,
    objects: &[(MaterialId, ObjectId); 16],
    queues: &mut Queues,
    counts: &mut RayCounts,
) -> u64 {
    let parent = queue.lanes::<L>(start);
    let live = h.spawning & parent.depth.lt(L::splat(scene.settings.max_depth as f32));
    let live_bits = live.bits();
    if live_bits == 0 {
        return 0;
    }
    let cutoff = scene.cutoff();
    let s = whitted::split(parent.rays.dir, f, &h.optics);

    let spawned = s.spawned(h.absorbed);
    let (reflect_weight, refract_weight) = (spawned.reflect_weight, spawned.refract_weight);
    let reflected_attenuation = parent.attenuation * reflect_weight;
    let reflects = live & spawned.reflects & whitted::survives(reflected_attenuation, cutoff);
    let refracted_attenuation = parent.attenuation * refract_weight;
    let refracts = live & spawned.refracts & whitted::survives(refracted_attenuation, cutoff);
    let (reflect_bits, refract_bits) = (reflects.bits(), refracts.bits());
    counts.reflection += u64::from(reflect_bits.count_ones());
    counts.refraction += u64::from(refract_bits.count_ones());

    // The random streams of each kind of ray spawned, for every lane at once.
    let keys = queue.rng_keys(start);
    let stream = |forks: [[u32; 16]; 2]| -> [L; 2] {
        let word = |w: usize| L::load(&forks[w].map(f32::from_bits));
        [word(0), word(1)]
    };
    let depth = parent.depth + L::splat(1.0);
    let mut spawned = 0;
    if reflect_bits != 0 {
        let reflected = PathLanes {
            rays: Rays {
                origin: f.above,
                dir: whitted::above_lanes(s.mirror, f.n),
            },
            weight: parent.weight * reflect_weight,
            attenuation: reflected_attenuation,
            depth,
            rng: stream(whitted::reflected_rng_keys(&keys, L::WIDTH)),
            ..parent
        };
        spawned += queues.next[REFLECTED].push_where(reflects, &reflected);
    }
    if refract_bits != 0 {
        let (media, medium) =
            refracted_media(queue, start, h, f, &parent, refracts, objects, queues);
        let refracted = PathLanes {
            rays: Rays {
                origin: f.below,
                dir: s.refracted.unit(),
            },
            weight: parent.weight * refract_weight,
            attenuation: refracted_attenuation,
            depth,
            media,
            medium,
            rng: stream(whitted::refracted_rng_keys(&keys, L::WIDTH)),
            ..parent
        };
        spawned += queues.next[REFRACTED].push_where(refracts, &refracted);
    }
    spawned
}

/// The media that the rays refracted in the lanes `refracts` of the packet of `queue`
/// from `start` enter (indices into the batch's table, as bits), and their innermost
/// medium (as bits, [`NO_MEDIUM`] in the open), by the parent's media and the crossing
/// ([`crate::whitted::Media::cross`]). Once for the packet where its refracted rays
/// cross one object from one side, coming from the same media; else ray by ray, lanes
/// that cross alike sharing an entry.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn refracted_media<L: Lanes>(
    queue: &RayQueue,
    start: usize,
    h: &HitPoints<L>,
    f: &whitted::Frame<L>,
    parent: &PathLanes<L>,
    refracts: L::Mask,
    objects: &[(MaterialId, ObjectId); 16],
    queues: &mut Queues,
) -> (L, L) {
    let refract_bits = refracts.bits();
    let first = refract_bits.trailing_zeros() as usize;
    let front_bits = f.front.bits() & refract_bits;
    let from = queue.media(start + first);
    let alike = h.spawners == 1
        && (front_bits == 0 || front_bits == refract_bits)
        && L::all(parent.media.same_bits(L::splat(f32::from_bits(from))) | !refracts);
    let entry = |queues: &mut Queues, from: u32, front: bool, (material, object)| {
        let (index, inner) = queues.media.cross(from, front, object, material);
        (index, inner.map_or(NO_MEDIUM, |m| m))
    };
    if alike {
        let (index, inner) = entry(queues, from, front_bits != 0, objects[first]);
        return (
            L::splat(f32::from_bits(index)),
            L::splat(f32::from_bits(inner)),
        );
    }
    // (the parent's entry, the side it came from, the material and object) → (entry,
    // innermost medium), for lanes that cross alike one after another.
    type Crossed = ((u32, bool, (MaterialId, ObjectId)), (u32, u32));
    let mut crossed: Option<Crossed> = None;
    let (mut media, mut medium) = ([0.0f32; 16], [0.0f32; 16]);
    for i in set_lanes(refract_bits) {
        let front = f.front.bits() >> i & 1 == 1;
        let crossing = (queue.media(start + i), front, objects[i]);
        let (index, inner) = match crossed {
            Some((c, e)) if c == crossing => e,
            _ => {
                let e = entry(queues, crossing.0, front, objects[i]);
                crossed = Some((crossing, e));
                e
            }
        };
        media[i] = f32::from_bits(index);
        medium[i] = f32::from_bits(inner);
    }
    (L::load(&media), L::load(&medium))
}

/// What [`whitted::hit_point`] finds for each ray of a packet that hit something, in
/// lanes, with what the shading pass needs of each hit's material.
struct HitPoints<L: Lanes> {
    /// The lanes whose ray hit something; the others' values mean nothing.
    hit: L::Mask,
    /// The lanes whose material reflects or transmits
    /// ([`crate::shading::Material::may_spawn`]).
    spawning: L::Mask,
    /// Of those, the lanes (bits) whose material is glossy.
    glossy: u32,
    /// How many of the objects hit have a material that reflects or transmits.
    spawners: u32,
    /// What [`whitted::split`] needs of each lane's material.
    optics: whitted::Optics<L>,
    p: V3<L>,
    /// The geometric normal, which is also the shading normal (no bump map).
    normal: V3<L>,
    diffuse: V3<L>,
    absorbed: V3<L>,
    specular: V3<L>,
    shininess: L,
}

/// [`whitted::hit_point`] of every ray of a packet that hit something — the rays of
/// `queue` from `start`, `rays`, whose nearest hits are `hits` from `start`: their
/// distances `t` and ids `id`, and the lanes `hit` that hit — lane-wise, object by
/// object: the lanes of each object the packet hits at once, where every such object's
/// shape and material have a lane-wise surface and diffuse colour, without a bump map;
/// else `None`. At least one lane has hit (a packet of misses only is shaded without
/// this). Each lane holds the bits [`whitted::hit_point`] gives
/// its ray. Each hit's material and object go to its lane of `objects` where that
/// material reflects or transmits, and in scenes with area lights, for every hit (only
/// those lanes, of a packet that returns `Some`, mean anything).
#[inline(always)]
fn hit_points<L: Lanes>(
    scene: &Scene,
    rays: &Rays<V3<L>>,
    queue: &RayQueue,
    (t, id, hit): (L, L, L::Mask),
    hits: &Hits,
    start: usize,
    objects: &mut [(MaterialId, ObjectId); 16],
) -> Option<HitPoints<L>> {
    let mut rest = hit.bits();
    debug_assert!(
        rest != 0,
        "a packet of misses only is shaded before it asks"
    );
    // Beer's law, medium by medium (mostly one): the lanes inside each at once.
    let in_media = queue.in_media::<L>(start) & hit;
    let absorbed = in_media.any().then(|| {
        let lengths = whitted::segment_lengths(t, rays.dir);
        let mediums = queue.medium_lanes::<L>(start);
        let mut absorbed = V3::broadcast(Rgb::ONE);
        let mut rest = in_media.bits();
        while rest != 0 {
            let medium = queue.medium(start + rest.trailing_zeros() as usize);
            let inside = mediums.same_bits(L::splat(f32::from_bits(medium.expect("inside"))));
            let inside = inside & in_media;
            rest &= !inside.bits();
            if let Some(filter) = whitted::medium_filter(scene, medium) {
                absorbed = V3::select(inside, filter.over_lanes(inside, lengths), absorbed);
            }
        }
        absorbed
    });
    let zero = V3::broadcast(Vec3::ZERO);
    let mut h = HitPoints {
        hit,
        p: zero,
        normal: zero,
        diffuse: zero,
        absorbed: V3::broadcast(Rgb::ONE),
        specular: zero,
        shininess: L::splat(0.0),
        spawning: !hit & hit,
        glossy: 0,
        spawners: 0,
        optics: whitted::Optics {
            reflect: zero,
            transmit: L::splat(0.0),
            ior: L::splat(1.0),
            fresnel: !hit & hit,
        },
    };
    let mut seen = false;
    while rest != 0 {
        let first = hits
            .get(start + rest.trailing_zeros() as usize)
            .expect("a lane that hit");
        let on = id.same_bits(L::splat(hit_id(first.kind, first.index))) & hit;
        let lanes = on.bits();
        rest &= !lanes;
        let (material_id, object_id) = scene.objects.material(first);
        let material = &scene.materials[material_id as usize];
        if material.bump.is_some() {
            return None;
        }
        let with_uv = material.needs_uv();
        let (p, surface) =
            scene
                .objects
                .surface_lanes(first.kind, first.index, rays, t, with_uv)?;
        let diffuse = scene.diffuse_lanes(material, surface.u, surface.v)?;
        // The first object's values fill every lane (what the lanes that missed hold
        // means nothing); each later object's replace them in its own lanes. So a packet
        // on one object selects nothing, and its lanes all have one material's
        // shininess, which `power` raises to at once.
        let put = Put { fill: !seen, on };
        seen = true;
        h.p = put.v3(p, h.p);
        h.normal = put.v3(surface.normal, h.normal);
        h.diffuse = put.v3(diffuse, h.diffuse);
        h.specular = put.v3(V3::broadcast(material.specular), h.specular);
        h.shininess = put.lanes(L::splat(material.shininess), h.shininess);
        if material.may_spawn() {
            h.spawning = h.spawning | on;
            h.spawners += 1;
            if material.is_glossy() {
                h.glossy |= lanes;
            }
            let o = &mut h.optics;
            // The first object that spawns fills them: until then they hold the
            // defaults, not a material's.
            let put = Put {
                fill: h.spawners == 1,
                on,
            };
            o.reflect = put.v3(V3::broadcast(material.reflect), o.reflect);
            o.transmit = put.lanes(L::splat(material.transmit), o.transmit);
            o.ior = put.lanes(L::splat(material.ior), o.ior);
            if material.fresnel {
                o.fresnel = o.fresnel | on;
            }
        }
        // Read only by the bounces and by area lights' feelers.
        if material.may_spawn() || !scene.area_lights.is_empty() {
            for i in set_lanes(lanes) {
                objects[i] = (material_id, object_id);
            }
        }
    }
    if let Some(absorbed) = absorbed {
        h.absorbed = absorbed;
    }
    Some(h)
}

/// How [`hit_points`] puts an object's values into the packet's: into every lane where
/// `fill` (no earlier object's are there), else into the lanes `on` only.
struct Put<L: Lanes> {
    fill: bool,
    on: L::Mask,
}

impl<L: Lanes> Put<L> {
    #[inline(always)]
    fn v3(&self, new: V3<L>, old: V3<L>) -> V3<L> {
        if self.fill {
            new
        } else {
            V3::select(self.on, new, old)
        }
    }

    #[inline(always)]
    fn lanes(&self, new: L, old: L) -> L {
        if self.fill {
            new
        } else {
            L::select(self.on, new, old)
        }
    }
}

/// Columns of one packet's values, for moving them between lanes and single rays.
struct Spill([[f32; 16]; Spill::COLUMNS]);

impl Spill {
    /// The first column of each value of the shading pass; the vectors take three.
    const N: usize = 0;
    const NS: usize = 3;
    const V: usize = 6;
    const ABOVE: usize = 9;
    const BELOW: usize = 12;
    const P: usize = 15;
    const DIFFUSE: usize = 18;
    const ABSORBED: usize = 21;
    /// Each ray's weighted ambient light or background.
    const ARRIVING: usize = 24;
    const COLUMNS: usize = 27;

    #[inline(always)]
    fn get(&self, c: usize, lane: usize) -> Vec3 {
        Vec3::new(self.0[c][lane], self.0[c + 1][lane], self.0[c + 2][lane])
    }

    #[inline(always)]
    fn store<L: Lanes>(&mut self, c: usize, v: V3<L>) {
        v.x.store(&mut self.0[c]);
        v.y.store(&mut self.0[c + 1]);
        v.z.store(&mut self.0[c + 2]);
    }
}

impl Default for Spill {
    fn default() -> Spill {
        Spill([[0.0; 16]; Spill::COLUMNS])
    }
}

/// The camera pass for a pinhole camera, in three sweeps over columns: the samples' film
/// points into `film`; their rays, a packet at a time ([`crate::camera::Camera::generate_rays`]),
/// with the rest of the path's state, which every camera path shares, into `queue`; then
/// each sample's random stream ([`whitted::pinhole_path`]). Each sweep loads only what an
/// earlier one stored long before.
fn pinhole_rays<L: Lanes>(
    scene: &Scene,
    samples: &[Sample],
    film: &mut Columns<FILM_COLUMNS>,
    queue: &mut RayQueue,
    media: &MediaTable,
) {
    // Row i of the queue is then sample i's ray.
    debug_assert!(queue.is_empty());
    let (len, s) = (samples.len(), &scene.settings);
    film.clear();
    // Each sample's film position and its path's random stream (two words).
    film.extend(samples.iter().map(|s| {
        let w = whitted::pinhole_rng(&s.rng).key_words().map(f32::from_bits);
        [s.film.x, s.film.y, w[0], w[1]]
    }));
    film.pad();
    // Every camera path starts alike but for its ray and random stream.
    let Some(first) = samples.first() else {
        return;
    };
    let (like, weight) = whitted::pinhole_path(Ray::new(Vec3::ZERO, Vec3::Z), first.rng);
    debug_assert_eq!(like.media, media.get(MediaTable::OPEN));
    for start in (0..len).step_by(L::WIDTH) {
        let (x, y) = (film.lanes(0, start), film.lanes(1, start));
        let rays = scene.camera.generate_rays::<L>(x, y, s.width, s.height);
        let rng = std::array::from_fn(|k| film.lanes(2 + k, start));
        queue.push_lanes(rays, &like, MediaTable::OPEN, start as u32, weight, rng);
    }
    queue.truncate(len);
    // Not `==` on the paths: a NaN ray (of an extreme camera) is not equal to itself.
    #[cfg(debug_assertions)]
    for (slot, sample) in samples.iter().enumerate() {
        let (path, _) = whitted::pinhole_path(queue.ray(slot), sample.rng);
        let queued = queue.path(slot, media);
        let bits = |p: &PathRay| p.attenuation.to_array().map(f32::to_bits);
        assert_eq!(
            (
                queued.depth,
                queued.split,
                &queued.media,
                queued.rng,
                bits(&queued)
            ),
            (path.depth, path.split, &path.media, path.rng, bits(&path))
        );
    }
}

/// The intersection pass: the nearest hit of every ray of `queue` into `hits`.
fn intersect<L: Lanes>(soa: &Soa, queue: &mut RayQueue, hits: &mut Hits) -> Occupancy {
    let len = queue.len();
    let padded = len.div_ceil(L::WIDTH) * L::WIDTH;
    queue.pad();
    hits.clear();
    for start in (0..padded).step_by(L::WIDTH) {
        let rays = queue.packet::<L>(start);
        // Lanes without a ray search up to t = 0, where nothing can be hit.
        let used = first_lanes::<L>(lanes_used::<L>(start, len));
        let t_max = L::select(used, L::splat(f32::INFINITY), L::splat(0.0));
        hits.push_lanes(&soa.closest(&rays, t_max));
    }
    hits.truncate(len);
    Occupancy {
        active: len as u64,
        issued: padded as u64,
    }
}

/// The occlusion pass: whether each feeler of `shadows` is blocked, and the radiance of
/// those that are not added to their samples, packet by packet.
fn occlude<L: Lanes>(soa: &Soa, shadows: &mut ShadowQueue, radiance: &mut Radiance) -> Occupancy {
    let len = shadows.len();
    let padded = len.div_ceil(L::WIDTH) * L::WIDTH;
    shadows.pad();
    for start in (0..padded).step_by(L::WIDTH) {
        let (rays, t_max) = shadows.packet::<L>(start);
        // Lanes without a feeler count as blocked already, so they never hold a packet up.
        let used = first_lanes::<L>(lanes_used::<L>(start, len));
        let blocked = soa.occluded(&rays, t_max, !used);
        shadows.add_unblocked::<L>(start, (used, !blocked & used), radiance);
    }
    Occupancy {
        active: len as u64,
        issued: padded as u64,
    }
}

/// The shading pass's sink: radiance straight into the sample, feelers and secondary rays
/// into the queues, each weighted by the path that led here.
/// It lights the samples of an area light `L::WIDTH` at a time.
struct QueueSink<'a, L> {
    slot: u32,
    weight: Rgb,
    /// The media of the ray shaded, in `table`.
    media: u32,
    radiance: &'a mut Radiance,
    shadows: &'a mut [ShadowQueue],
    /// The shadow queue its feelers go to.
    feelers: usize,
    next: &'a mut [RayQueue; 2],
    table: &'a mut MediaTable,
    counts: &'a mut RayCounts,
    lanes: PhantomData<L>,
}

impl<'a, L: Lanes> QueueSink<'a, L> {
    /// The sink of ray `i` of `queue`, into `queues` and `radiance`.
    fn new(
        queue: &RayQueue,
        i: usize,
        queues: &'a mut Queues,
        radiance: &'a mut Radiance,
        counts: &'a mut RayCounts,
    ) -> QueueSink<'a, L> {
        QueueSink {
            slot: queue.slot(i),
            weight: queue.weight(i),
            media: queue.media(i),
            radiance,
            shadows: &mut *queues.shadows,
            feelers: AREA_FEELERS,
            next: &mut *queues.next,
            table: &mut *queues.media,
            counts,
            lanes: PhantomData,
        }
    }

    /// The feelers from `at` to the first `used` of the area light samples in `points`
    /// (their x, y and z, and 1 where the sample shines on `at`, else 0): the feelers of
    /// the default [`Sink::area_light`], their radiance computed a packet at a time.
    fn area_feelers(
        &mut self,
        at: &LitPoint,
        light: &AreaLight,
        points: &[[f32; 16]; 4],
        used: usize,
    ) {
        let x = V3::new(
            L::load(&points[0]),
            L::load(&points[1]),
            L::load(&points[2]),
        );
        let shines = L::load(&points[3]).gt(L::splat(0.0)) & first_lanes::<L>(used);
        let ns = V3::broadcast(at.ns);
        let (l, distance) = whitted::light_geometry(V3::broadcast(at.p), x);
        let facing = !ns.dot(l).le(L::splat(0.0)) & shines;
        if !facing.any() {
            return;
        }
        let radiance = whitted::light_radiance(
            ns,
            l,
            V3::broadcast(at.v),
            V3::broadcast(at.diffuse),
            V3::broadcast(at.specular),
            L::splat(at.shininess),
            V3::broadcast(light.sample_color()),
            V3::broadcast(at.absorbed),
        );
        let radiance = V3::broadcast(self.weight) * radiance;
        let rays = Rays {
            origin: V3::broadcast(at.origin),
            dir: l,
        };
        let slot = ShadowQueue::slot_lanes(self.slot);
        self.counts.shadow +=
            self.shadows[AREA_FEELERS].push_where(facing, rays, distance, slot, radiance);
    }
}

impl<L: Lanes> Sink for QueueSink<'_, L> {
    fn radiance(&mut self, radiance: Rgb) {
        self.radiance
            .add(self.slot as usize, self.weight * radiance);
    }

    fn feeler(&mut self, ray: Ray, distance: f32, radiance: impl FnOnce() -> Rgb) {
        self.counts.shadow += 1;
        self.shadows[self.feelers].push(&ray, distance, self.slot, self.weight * radiance());
    }

    #[inline(always)]
    fn secondary(&mut self, path: PathRay, weight: Rgb, bounce: Bounce) {
        // A reflected ray stays in the media of its parent; a refracted one enters or
        // leaves an object.
        let (queue, media) = match bounce {
            Bounce::Reflection => {
                self.counts.reflection += 1;
                debug_assert_eq!(path.media, self.table.get(self.media));
                (REFLECTED, self.media)
            }
            Bounce::Refraction => {
                self.counts.refraction += 1;
                (REFRACTED, self.table.add(path.media))
            }
        };
        self.next[queue].push(&path, media, self.slot, self.weight * weight);
    }

    /// `L::WIDTH` samples at a time: a shading point has many, and they share all of
    /// the point's data.
    fn area_light(&mut self, at: &LitPoint, light: &AreaLight, jitter: SampleRng) {
        let mut points = [[0.0f32; 16]; 4];
        let mut used = 0;
        whitted::area_light_samples(light, jitter, |x| {
            for (column, c) in points.iter_mut().zip([x.x, x.y, x.z]) {
                column[used] = c;
            }
            points[3][used] = if light.shines_on(x, at.p) { 1.0 } else { 0.0 };
            used += 1;
            if used == L::WIDTH {
                self.area_feelers(at, light, &points, used);
                used = 0;
            }
        });
        if used > 0 {
            self.area_feelers(at, light, &points, used);
        }
    }

    /// Each light's feeler to its own shadow queue.
    fn point_lights(&mut self, scene: &Scene, at: &LitPoint) {
        for (l, light) in scene.lights.iter().enumerate() {
            self.feelers = POINT_FEELERS + l;
            whitted::light_sample(at, light.position, light.color, self);
        }
        self.feelers = AREA_FEELERS;
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::budget::Estimate;
    use crate::render::Threads;
    use crate::sampler::{Block, BlockSampler, Sampler, SamplerParams};
    use crate::scene::{load_scene, parse_scene};

    /// The most bytes the queues of one worker took to render `scene` at width `width`,
    /// tile by tile as a render's worker does: on a thread of its own, whose queues
    /// start empty.
    fn worker_peak(scene: &Scene, width: Width) -> u64 {
        std::thread::scope(|s| {
            s.spawn(|| {
                let soa = Soa::new(&scene.objects);
                let settings = &scene.settings;
                let (mut counts, mut stats) = (RayCounts::default(), PassStats::default());
                for y0 in (0..settings.height).step_by(Threads::TILE_ROWS as usize) {
                    let y1 = (y0 + Threads::TILE_ROWS).min(settings.height);
                    let block = Block { y0, y1 };
                    let mut sampler =
                        BlockSampler::new(&settings.sampler, settings.width, block, 1);
                    while !sampler.is_done() {
                        let radiance = trace_samples(
                            scene,
                            &soa,
                            width,
                            sampler.round(),
                            &mut counts,
                            &mut stats,
                        );
                        sampler.submit(radiance);
                    }
                }
                queue::tally::most()
            })
            .join()
            .unwrap()
        })
    }

    /// The memory estimate's part for one worker's queues.
    fn estimated(scene: &Scene) -> u64 {
        let e = Estimate::render(scene, 1, Threads::TILE_ROWS);
        let (_, bytes) = e
            .parts
            .iter()
            .find(|(what, _)| *what == "ray queues")
            .unwrap();
        *bytes
    }

    /// What a worker's queues take, measured, is within the estimate that the memory
    /// limit is held to: for the five scenes (each under a sampler of its tiles), and
    /// for scenes made to strain it — an area light of many samples (its feelers'
    /// queue, not a ray queue, grows largest), glossy reflections and a lens (many rays
    /// per hit and per sample), and a ray tree wider than a chunk.
    #[test]
    fn a_workers_queues_stay_within_the_memory_estimate() {
        let mut scenes: Vec<(String, Scene)> = (1..=5)
            .map(|n| {
                let path = format!("scenes/scene{n}.toml");
                let mut scene = load_scene(Path::new(&path)).unwrap();
                (scene.settings.width, scene.settings.height) = (96, 16);
                if scene.settings.sampler.shares_samples() {
                    let grid = Sampler::from_name("grid4", SamplerParams::default());
                    scene.settings.sampler = grid.unwrap();
                }
                (path, scene)
            })
            .collect();
        let made = [
            (
                "area lights",
                "[render]\nwidth = 300\nheight = 8\nmax_depth = 0\n\
                 [camera]\nposition = [0, 1, 0.5]\nlook_at = [0, 0, 0]\nfov = 120\n\
                 [[area_light]]\ncenter = [0, 3, 0]\nu = [2, 0, 0]\nv = [0, 0, 2]\n\
                 samples = 4\n\
                 [[area_light]]\ncenter = [0, 4, 0]\nu = [2, 0, 0]\nv = [0, 0, 2]\n\
                 samples = 1\n\
                 [[plane]]\nnormal = [0, 1, 0]\npoint = [0, 0, 0]\n",
            ),
            (
                "glossy and a lens",
                "[render]\nwidth = 64\nheight = 8\nmax_depth = 3\n\
                 [camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n\
                 aperture = 0.1\nfocus_distance = 3\nlens_samples = 4\n\
                 [[light]]\nposition = [0, 3, 3]\n\
                 [material.brushed]\nreflect = 0.9\nroughness = 0.2\nglossy_samples = 8\n\
                 [[sphere]]\nradius = 1\nmaterial = \"brushed\"\n\
                 [[plane]]\nnormal = [0, 0, 1]\npoint = [0, 0, -2]\nmaterial = \"brushed\"\n",
            ),
            (
                "a ray tree wider than a chunk",
                "[render]\nwidth = 16\nheight = 12\nmax_depth = 64\nadc_bailout = 1e-8\n\
                 [camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n\
                 [[light]]\nposition = [0, 3, 3]\n\
                 [material.mirror]\nreflect = 0.95\n\
                 [material.glass]\ntransmit = 1\nior = 1.5\nfresnel = true\n\
                 [[plane]]\nnormal = [1, 0, 0]\npoint = [-2, 0, 0]\nmaterial = \"mirror\"\n\
                 [[plane]]\nnormal = [1, 0, 0]\npoint = [2, 0, 0]\nmaterial = \"mirror\"\n\
                 [[sphere]]\nradius = 1\nmaterial = \"glass\"\n\
                 [[sphere]]\nradius = 0.5\ncenter = [0, 0, 0.2]\nmaterial = \"glass\"\n",
            ),
        ];
        for (what, text) in made {
            let scene = parse_scene(text, Path::new("made.toml")).expect(what);
            scenes.push((what.to_string(), scene));
        }
        for (what, scene) in &scenes {
            for width in [Width::W1, Width::W16] {
                let (took, estimate) = (worker_peak(scene, width), estimated(scene));
                assert!(
                    took <= estimate,
                    "{what}, W = {width:?}: the queues took {took} bytes, beyond the \
                     estimate's {estimate}"
                );
                assert!(took > 0, "{what}: the queues were measured");
            }
        }
    }
}
