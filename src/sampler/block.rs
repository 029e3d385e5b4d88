//! Driving a sampler over a block of image rows in rounds: generate samples, let the
//! tracer shade them (one batch per round), decide whether more are needed, and finally
//! reconstruct the block's pixels from the radiance with the sampler's weights.
//!
//! Three families share this driver:
//! - fixed patterns (`single` … `random`): one round, each pixel's samples weighted alike;
//! - the corner lattice (`quincunx`, `adaptive`): samples on a lattice of 2^(D+1) points
//!   per pixel side, each shot once however many pixels and levels use it; quincunx is
//!   the lattice with no refinement (D = 0);
//! - `statistical`: rounds of 4 random samples for the pixels not yet converged.

use super::Sampler;
use super::pattern::{fixed_positions, random_position, varies_by_pixel};
use crate::math::{Rgb, SampleRng, Vec2, luminance};

/// Rows `y0 .. y1` of an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    pub y0: u32,
    pub y1: u32,
}

/// A camera sample to shade: a film position (pixel units) and the random stream of
/// its path.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub film: Vec2,
    pub rng: SampleRng,
}

/// Sample-index tags that keep lattice samples' random streams apart from pixel
/// samples' (which use indices from 0).
const CORNER_TAG: u64 = 1 << 40;
const REFINE_TAG: u64 = 2 << 40;

/// Whether lattice point (x, y) is a pixel corner (shot in the first round); `scale`
/// is a power of two.
fn is_pixel_corner(x: u32, y: u32, scale: u32) -> bool {
    (x | y) & (scale - 1) == 0
}

/// Whether lattice point (x, y) is a pixel centre (shot in the first round).
fn is_pixel_centre(x: u32, y: u32, scale: u32) -> bool {
    let mask = scale - 1;
    x & mask == scale / 2 && y & mask == scale / 2
}

/// The refinement points of a block's lattice and the index of each one's sample, cell
/// by cell: a cell is one pixel's square of the lattice with its top and left edges
/// (the block's right and bottom edges are cells of their own), and each holds its points
/// in a small open-addressed table. A pixel's lookups so stay in its own few cache lines;
/// one table for the whole block put every lookup at a random place in many megabytes
/// (perf: most of an adaptive render's process went to those lookups and inserts).
struct Refined {
    /// Lattice points per pixel side, a power of two up to 256
    /// ([`Sampler::lattice_scale`]).
    scale: u32,
    /// The block's first row, in lattice units.
    y0: u32,
    /// Cells per row of them: the block's width in pixels, plus one.
    cells_x: usize,
    /// Rows of cells: the block's rows, plus one.
    cells_y: usize,
    /// Made at the first insert: none for a lattice that is never refined (quincunx).
    cells: Vec<Cell>,
}

/// One cell's points: entries `local << 32 | sample index` ([`Refined::locate`]), or
/// [`Cell::EMPTY`], at most half of them full.
#[derive(Clone, Default)]
struct Cell {
    entries: Vec<u64>,
    len: usize,
}

impl Cell {
    const EMPTY: u64 = u64::MAX;

    /// Where a lookup of `local` starts, in a table of `mask + 1` entries.
    fn slot(local: u32, mask: usize) -> usize {
        ((u64::from(local).wrapping_mul(0x9E37_79B9_7F4A_7C15)) >> 40) as usize & mask
    }

    /// The entry of `local`, or the empty one where it would go.
    fn find(&self, local: u32) -> usize {
        let mask = self.entries.len() - 1;
        let mut i = Self::slot(local, mask);
        loop {
            let e = self.entries[i];
            if e == Self::EMPTY || (e >> 32) as u32 == local {
                return i;
            }
            i = (i + 1) & mask;
        }
    }
}

impl Refined {
    fn new(width: u32, block: Block, scale: u32) -> Refined {
        assert!(
            scale.is_power_of_two() && scale <= 256,
            "a cell's points fit 16 bits"
        );
        Refined {
            scale,
            y0: block.y0 * scale,
            cells_x: width as usize + 1,
            cells_y: (block.y1 - block.y0) as usize + 1,
            cells: Vec::new(),
        }
    }

    /// The cell of lattice point (x, y) and the point's place within it.
    fn locate(&self, x: u32, y: u32) -> (usize, u32) {
        let (shift, mask) = (self.scale.trailing_zeros(), self.scale - 1);
        let y = y - self.y0;
        let cell = (y >> shift) as usize * self.cells_x + (x >> shift) as usize;
        (cell, (y & mask) << 8 | x & mask)
    }

    /// The sample index of refinement point (x, y), if it was shot.
    fn get(&self, x: u32, y: u32) -> Option<usize> {
        if self.cells.is_empty() {
            return None;
        }
        let (cell, local) = self.locate(x, y);
        let cell = &self.cells[cell];
        if cell.len == 0 {
            return None;
        }
        let e = cell.entries[cell.find(local)];
        (e != Cell::EMPTY).then_some(e as u32 as usize)
    }

    /// Records that refinement point (x, y), not shot before, is sample `index`.
    fn insert(&mut self, x: u32, y: u32, index: usize) {
        if self.cells.is_empty() {
            self.cells = vec![Cell::default(); self.cells_x * self.cells_y];
        }
        let (cell, local) = self.locate(x, y);
        let index = u32::try_from(index).expect("fewer than 2^32 samples in a block");
        let cell = &mut self.cells[cell];
        if 2 * (cell.len + 1) > cell.entries.len() {
            let old = std::mem::take(&mut cell.entries);
            cell.entries = vec![Cell::EMPTY; (2 * old.len()).max(8)];
            for e in old.into_iter().filter(|&e| e != Cell::EMPTY) {
                let i = cell.find((e >> 32) as u32);
                cell.entries[i] = e;
            }
        }
        let i = cell.find(local);
        debug_assert_eq!(cell.entries[i], Cell::EMPTY, "a point shot once");
        cell.entries[i] = u64::from(local) << 32 | u64::from(index);
        cell.len += 1;
    }
}

/// A square of the lattice: its top-left point and side in lattice units, and its level.
#[derive(Clone, Copy, Debug)]
struct Square {
    x: u32,
    y: u32,
    size: u32,
    depth: u32,
}

impl Square {
    fn corners(&self) -> [(u32, u32); 4] {
        let (x, y, s) = (self.x, self.y, self.size);
        [(x, y), (x + s, y), (x, y + s), (x + s, y + s)]
    }

    fn centre(&self) -> (u32, u32) {
        (self.x + self.size / 2, self.y + self.size / 2)
    }

    /// The quarter between the centre and corner `i`.
    fn quarter(&self, i: usize) -> Square {
        let h = self.size / 2;
        let (dx, dy) = [(0, 0), (h, 0), (0, h), (h, h)][i];
        Square {
            x: self.x + dx,
            y: self.y + dy,
            size: h,
            depth: self.depth + 1,
        }
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct PixelStats {
    n: u32,
    sum: Rgb,
    sum_l: f64,
    sum_l2: f64,
}

enum State {
    /// Every pixel has `per_pixel` consecutive samples.
    Fixed { per_pixel: usize },
    /// Level-0 corners ((width+1) × (rows+1)) then centres (width × rows) first in
    /// `samples`; refinement points after them, found through `refined`.
    Lattice {
        threshold: f32,
        depth: u32,
        /// Lattice points per pixel side.
        scale: u32,
        refined: Refined,
        pending: Vec<Square>,
    },
    Statistical {
        threshold: f32,
        max: u32,
        stats: Vec<PixelStats>,
        /// The block pixel of each sample of the current round.
        owners: Vec<u32>,
    },
}

/// One block's sampling, round by round.
pub struct BlockSampler {
    width: u32,
    block: Block,
    seed: u64,
    /// Samples of earlier rounds (kept where reconstruction needs them) and the current
    /// round, `samples[round_start..]`.
    samples: Vec<Sample>,
    radiance: Vec<Rgb>,
    round_start: usize,
    shot: u64,
    /// Rounds whose radiance has been submitted.
    rounds_shaded: u32,
    state: State,
}

impl BlockSampler {
    /// Sampling of `block` of a `width`-pixel-wide image, its first round ready.
    pub fn new(sampler: &Sampler, width: u32, block: Block, seed: u64) -> BlockSampler {
        let mut s = BlockSampler {
            width,
            block,
            seed,
            samples: Vec::new(),
            radiance: Vec::new(),
            round_start: 0,
            shot: 0,
            rounds_shaded: 0,
            state: State::Fixed { per_pixel: 0 },
        };
        match *sampler {
            Sampler::Quincunx => s.start_lattice(1.0, 0),
            Sampler::Adaptive { threshold, depth } => s.start_lattice(threshold, depth),
            Sampler::Statistical { threshold, max } => s.start_statistical(threshold, max),
            _ => s.start_fixed(sampler),
        }
        s
    }

    /// The samples to shade now; empty once sampling is done.
    pub fn round(&self) -> &[Sample] {
        &self.samples[self.round_start..]
    }

    pub fn is_done(&self) -> bool {
        self.round().is_empty()
    }

    /// Camera samples handed out so far.
    pub fn samples_shot(&self) -> u64 {
        self.shot
    }

    fn rows(&self) -> u32 {
        self.block.y1 - self.block.y0
    }

    fn pixel_index(&self, x: u32, y: u32) -> u64 {
        y as u64 * self.width as u64 + x as u64
    }

    fn push(&mut self, film: Vec2, pixel: u64, index: u64) {
        self.samples.push(Sample {
            film,
            rng: SampleRng::new(pixel, index, self.seed),
        });
        self.shot += 1;
    }

    fn start_fixed(&mut self, sampler: &Sampler) {
        // Most patterns are the same in every pixel: those are made once, and a row's
        // samples are then one extend of known length (each push would check for room
        // and go through the vector's length in memory).
        let mut positions = Vec::new();
        let same_everywhere = !varies_by_pixel(sampler);
        fixed_positions(sampler, 0, self.seed, &mut positions).expect("a fixed pattern");
        let per_pixel = positions.len();
        let (width, seed) = (self.width, self.seed);
        self.samples
            .reserve(width as usize * self.rows() as usize * per_pixel);
        // One row's streams, for the pattern of one sample a pixel.
        let mut rngs = Vec::new();
        for y in self.block.y0..self.block.y1 {
            let row_start = self.pixel_index(0, y);
            let film = |x: u32, q: Vec2| Vec2::new(x as f32, y as f32) + q;
            if same_everywhere && per_pixel == 1 {
                // One sample a pixel (`single`, the benchmarks' pattern): the row's
                // streams first, in a loop that vectorises, then its samples.
                let q = positions[0];
                rngs.resize(width as usize, SampleRng::new(0, 0, 0));
                SampleRng::row(row_start, 0, seed, &mut rngs);
                let row = (0..width).zip(&rngs).map(|(x, &rng)| Sample {
                    film: film(x, q),
                    rng,
                });
                self.samples.extend(row);
            } else if same_everywhere {
                // The part of the streams' keys that a pixel's samples share, once a
                // pixel.
                let (mut x, mut k) = (0, 0);
                let mut pixel_key = SampleRng::pixel_key(row_start, seed);
                let row = (0..width as usize * per_pixel).map(|_| {
                    let s = Sample {
                        film: film(x, positions[k]),
                        rng: SampleRng::of_pixel(pixel_key, k as u64),
                    };
                    (x, k) = if k + 1 == per_pixel {
                        pixel_key = SampleRng::pixel_key(row_start + u64::from(x + 1), seed);
                        (x + 1, 0)
                    } else {
                        (x, k + 1)
                    };
                    s
                });
                self.samples.extend(row);
            } else {
                for x in 0..width {
                    let pixel = row_start + u64::from(x);
                    fixed_positions(sampler, pixel, seed, &mut positions);
                    let pixel_samples = positions.iter().enumerate().map(|(k, &q)| Sample {
                        film: film(x, q),
                        rng: SampleRng::new(pixel, k as u64, seed),
                    });
                    self.samples.extend(pixel_samples);
                }
            }
        }
        self.shot += (width as usize * self.rows() as usize * per_pixel) as u64;
        self.state = State::Fixed { per_pixel };
    }

    fn start_lattice(&mut self, threshold: f32, depth: u32) {
        let scale = Sampler::lattice_scale(depth);
        let (w, y0, y1) = (self.width, self.block.y0, self.block.y1);
        // Level 0: every pixel corner, then every pixel centre.
        for y in y0..=y1 {
            for x in 0..=w {
                let id = y as u64 * (w as u64 + 1) + x as u64;
                self.push(Vec2::new(x as f32, y as f32), id, CORNER_TAG);
            }
        }
        let mut pending = Vec::new();
        for y in y0..y1 {
            for x in 0..w {
                self.push(
                    Vec2::new(x as f32 + 0.5, y as f32 + 0.5),
                    self.pixel_index(x, y),
                    0,
                );
                pending.push(Square {
                    x: x * scale,
                    y: y * scale,
                    size: scale,
                    depth: 0,
                });
            }
        }
        self.state = State::Lattice {
            threshold,
            depth,
            scale,
            refined: Refined::new(w, self.block, scale),
            pending,
        };
    }

    fn start_statistical(&mut self, threshold: f32, max: u32) {
        let pixels = self.width as usize * self.rows() as usize;
        self.state = State::Statistical {
            threshold,
            max,
            stats: vec![PixelStats::default(); pixels],
            owners: Vec::new(),
        };
        let all: Vec<u32> = (0..pixels as u32).collect();
        self.statistical_round(&all);
    }

    /// The next batch of random samples for the block pixels `active`.
    fn statistical_round(&mut self, active: &[u32]) {
        let State::Statistical { max, ref stats, .. } = self.state else {
            unreachable!()
        };
        let mut owners = Vec::new();
        let mut new = Vec::new();
        for &p in active {
            let (x, y) = (p % self.width, self.block.y0 + p / self.width);
            let pixel = self.pixel_index(x, y);
            let n = stats[p as usize].n;
            for k in n..(n + Sampler::STATISTICAL_BATCH).min(max) {
                let film =
                    Vec2::new(x as f32, y as f32) + random_position(pixel, k as u64, self.seed);
                new.push((film, pixel, k as u64));
                owners.push(p);
            }
        }
        self.samples.clear();
        self.round_start = 0;
        for (film, pixel, k) in new {
            self.push(film, pixel, k);
        }
        if let State::Statistical { owners: o, .. } = &mut self.state {
            *o = owners;
        }
    }

    /// Takes the radiance of the current round, in its order, and prepares the next. A
    /// fixed pattern's radiance (it has one round) and the lattice's first round are kept
    /// as they are given, not copied.
    pub fn submit(&mut self, radiance: Vec<Rgb>) {
        assert_eq!(
            radiance.len(),
            self.round().len(),
            "one radiance per sample of the round"
        );
        self.rounds_shaded += 1;
        match &mut self.state {
            State::Fixed { .. } => {
                self.keep(radiance);
                self.round_start = self.samples.len();
            }
            State::Lattice { .. } => {
                self.keep(radiance);
                self.round_start = self.samples.len();
                self.refine();
            }
            State::Statistical {
                threshold,
                max,
                stats,
                owners,
            } => {
                for (&p, &c) in owners.iter().zip(&radiance) {
                    let s = &mut stats[p as usize];
                    let l = luminance(c) as f64;
                    s.n += 1;
                    s.sum += c;
                    s.sum_l += l;
                    s.sum_l2 += l * l;
                }
                let (threshold, max) = (*threshold as f64, *max);
                let mut active: Vec<u32> = owners.clone();
                active.dedup();
                active.retain(|&p| {
                    let s = &stats[p as usize];
                    let n = s.n as f64;
                    let variance = ((s.sum_l2 - s.sum_l * s.sum_l / n) / (n - 1.0)).max(0.0);
                    s.n < max && (variance / n).sqrt() >= threshold
                });
                self.statistical_round(&active);
            }
        }
    }

    /// Appends a round's radiance to the rounds' before it.
    fn keep(&mut self, radiance: Vec<Rgb>) {
        match self.radiance.is_empty() {
            true => self.radiance = radiance,
            false => self.radiance.extend_from_slice(&radiance),
        }
    }

    /// The radiance at lattice point (x, y) (lattice units), which must have been shot.
    fn lattice_value(&self, x: u32, y: u32) -> Rgb {
        let State::Lattice {
            scale, ref refined, ..
        } = self.state
        else {
            unreachable!()
        };
        let w = self.width as usize;
        let shift = scale.trailing_zeros();
        let y_rel = |y: u32| (y - self.block.y0 * scale) as usize;
        if is_pixel_corner(x, y, scale) {
            let (cx, cy) = ((x >> shift) as usize, y_rel(y) >> shift);
            return self.radiance[cy * (w + 1) + cx];
        }
        if is_pixel_centre(x, y, scale) {
            let corners = (w + 1) * (self.rows() as usize + 1);
            let (px, py) = ((x >> shift) as usize, y_rel(y) >> shift);
            return self.radiance[corners + py * w + px];
        }
        self.radiance[refined.get(x, y).expect("a lattice point shot")]
    }

    fn differs(a: Rgb, b: Rgb, threshold: f32) -> bool {
        (a - b).abs().max_element() > threshold
    }

    /// After a lattice round: the quarters of the pending squares whose corner differs
    /// from their centre become the next round (shooting only points not shot before).
    fn refine(&mut self) {
        let State::Lattice {
            threshold,
            depth,
            scale,
            ref mut pending,
            ..
        } = self.state
        else {
            unreachable!()
        };
        let squares = std::mem::take(pending);
        let mut next = Vec::new();
        let mut wanted = Vec::new();
        for sq in squares.into_iter().filter(|sq| sq.depth < depth) {
            let m = self.lattice_value(sq.centre().0, sq.centre().1);
            for (i, (cx, cy)) in sq.corners().into_iter().enumerate() {
                if Self::differs(self.lattice_value(cx, cy), m, threshold) {
                    let q = sq.quarter(i);
                    wanted.extend(q.corners());
                    wanted.push(q.centre());
                    next.push(q);
                }
            }
        }
        // Random streams keyed by the point on the finest lattice any depth can have, so
        // a film point keeps its stream whatever the depth.
        let finest = Sampler::lattice_scale(Sampler::MAX_ADAPTIVE_DEPTH);
        let fine = finest / scale;
        let stride = self.width as u64 * u64::from(finest) + 1;
        for (x, y) in wanted {
            let on_level0 = is_pixel_corner(x, y, scale) || is_pixel_centre(x, y, scale);
            let State::Lattice { ref refined, .. } = self.state else {
                unreachable!()
            };
            if on_level0 || refined.get(x, y).is_some() {
                continue;
            }
            let index = self.samples.len();
            if let State::Lattice {
                ref mut refined, ..
            } = self.state
            {
                refined.insert(x, y, index);
            }
            let film = Vec2::new(x as f32, y as f32) / scale as f32;
            self.push(
                film,
                (y * fine) as u64 * stride + (x * fine) as u64,
                REFINE_TAG,
            );
        }
        if let State::Lattice {
            ref mut pending, ..
        } = self.state
        {
            *pending = next;
        }
    }

    /// The estimate of a lattice square: the mean of its quarters, each either refined
    /// (recursively) or the mean of its corner and the centre. Unrefined, this is
    /// quincunx: ½ centre + ⅛ Σ corners.
    fn square_value(&self, sq: Square, threshold: f32, depth: u32) -> Rgb {
        let m = self.lattice_value(sq.centre().0, sq.centre().1);
        let mut sum = Rgb::ZERO;
        for (i, (cx, cy)) in sq.corners().into_iter().enumerate() {
            let c = self.lattice_value(cx, cy);
            sum += if sq.depth < depth && Self::differs(c, m, threshold) {
                self.square_value(sq.quarter(i), threshold, depth)
            } else {
                0.5 * (c + m)
            };
        }
        0.25 * sum
    }

    /// The samples of pixel (x, y) (a pixel of the block) with their reconstruction
    /// weights, once sampling is done: the pixel is Σ weight · radiance, and the weights
    /// sum to 1. (For figures and tests; statistical samples are regenerated from their
    /// keys, since rounds do not keep them.)
    pub fn weights(&self, x: u32, y: u32) -> Vec<(Vec2, f32)> {
        assert!(self.is_done(), "all rounds shaded");
        let p = (y - self.block.y0) as usize * self.width as usize + x as usize;
        match self.state {
            State::Fixed { per_pixel } => self.samples[p * per_pixel..(p + 1) * per_pixel]
                .iter()
                .map(|s| (s.film, 1.0 / per_pixel as f32))
                .collect(),
            State::Lattice {
                threshold,
                depth,
                scale,
                ..
            } => {
                let mut out = Vec::new();
                let sq = Square {
                    x: x * scale,
                    y: y * scale,
                    size: scale,
                    depth: 0,
                };
                self.square_weights(sq, 1.0, threshold, depth, &mut out);
                out.iter()
                    .map(|&((lx, ly), w)| (Vec2::new(lx as f32, ly as f32) / scale as f32, w))
                    .collect()
            }
            State::Statistical { ref stats, .. } => {
                let n = stats[p].n;
                (0..n as u64)
                    .map(|k| {
                        let q = random_position(self.pixel_index(x, y), k, self.seed);
                        (Vec2::new(x as f32, y as f32) + q, 1.0 / n as f32)
                    })
                    .collect()
            }
        }
    }

    /// The lattice points `square_value` reads, each with its weight in the pixel.
    fn square_weights(
        &self,
        sq: Square,
        weight: f32,
        threshold: f32,
        depth: u32,
        out: &mut Vec<((u32, u32), f32)>,
    ) {
        let centre = sq.centre();
        let m = self.lattice_value(centre.0, centre.1);
        for (i, corner) in sq.corners().into_iter().enumerate() {
            let c = self.lattice_value(corner.0, corner.1);
            if sq.depth < depth && Self::differs(c, m, threshold) {
                self.square_weights(sq.quarter(i), 0.25 * weight, threshold, depth, out);
            } else {
                for point in [corner, centre] {
                    match out.iter_mut().find(|(q, _)| *q == point) {
                        Some((_, w)) => *w += 0.125 * weight,
                        None => out.push((point, 0.125 * weight)),
                    }
                }
            }
        }
    }

    /// The block's pixels, row-major ([`BlockSampler::pixel`]).
    pub fn pixels(&self) -> Vec<Rgb> {
        (0..self.width as usize * self.rows() as usize)
            .map(|i| self.pixel(i))
            .collect()
    }

    /// Every pixel of a fixed pattern's block once it is shaded, in order, as
    /// [`BlockSampler::pixel`] gives them one by one; `None` for the other samplers, and
    /// before the round is shaded.
    pub fn fixed_pixels(&self) -> Option<impl Iterator<Item = Rgb> + '_> {
        match self.state {
            State::Fixed { per_pixel } if self.rounds_shaded > 0 => {
                Some(self.radiance.chunks_exact(per_pixel).map(mean))
            }
            _ => None,
        }
    }

    /// Pixel `i` of the block (row-major) from the rounds shaded so far. Once sampling is
    /// done, that is the sampler's image; before (a cancelled render), the estimate of
    /// the whole rounds: the lattice refined as deep as its shaded points reach, each
    /// statistical pixel the mean of its samples so far, and black before the first round.
    #[inline]
    pub fn pixel(&self, i: usize) -> Rgb {
        if self.rounds_shaded == 0 {
            return Rgb::ZERO;
        }
        match self.state {
            State::Fixed { per_pixel } => mean(&self.radiance[i * per_pixel..][..per_pixel]),
            State::Lattice {
                threshold,
                depth,
                scale,
                ..
            } => {
                // Round r shoots the points of the level-r squares: while round r is in
                // flight (r rounds shaded), squares refine down to level r − 1 only.
                let depth = if self.is_done() {
                    depth
                } else {
                    depth.min(self.rounds_shaded - 1)
                };
                let i = i as u32;
                let (x, y) = (i % self.width, self.block.y0 + i / self.width);
                let sq = Square {
                    x: x * scale,
                    y: y * scale,
                    size: scale,
                    depth: 0,
                };
                self.square_value(sq, threshold, depth)
            }
            State::Statistical { ref stats, .. } => stats[i].sum / stats[i].n as f32,
        }
    }
}

/// The mean of a pixel's samples' radiance: their sum from black (so one sample's −0 is
/// +0), divided by their count. Dividing by a power of two is multiplying by its
/// reciprocal, which is exact: the same bits, without the division.
#[inline]
fn mean(samples: &[Rgb]) -> Rgb {
    if let [c] = samples {
        return Rgb::ZERO + *c; // the sum below, times 1
    }
    let sum = samples.iter().sum::<Rgb>();
    let n = samples.len() as f32;
    match samples.len().is_power_of_two() {
        true => sum * (1.0 / n),
        false => sum / n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::SamplerParams;

    /// Runs `sampler` over a whole `w × h` image whose radiance is `f(film)`; returns the
    /// pixels and the samples shot.
    fn run(sampler: &Sampler, w: u32, h: u32, f: impl Fn(Vec2) -> Rgb) -> (Vec<Rgb>, u64) {
        let mut s = BlockSampler::new(sampler, w, Block { y0: 0, y1: h }, 7);
        while !s.is_done() {
            let r: Vec<Rgb> = s.round().iter().map(|x| f(x.film)).collect();
            s.submit(r);
        }
        (s.pixels(), s.samples_shot())
    }

    fn sampler(name: &str) -> Sampler {
        Sampler::from_name(name, SamplerParams::default()).unwrap()
    }

    #[test]
    fn weights_sum_to_one_for_every_sampler() {
        for name in Sampler::NAMES {
            // A constant image: whatever the sampler does, the weights must add up.
            let (pixels, _) = run(&sampler(name), 6, 4, |_| Rgb::splat(0.7));
            assert!(
                pixels
                    .iter()
                    .all(|p| (*p - Rgb::splat(0.7)).abs().max_element() < 1e-6),
                "{name}"
            );
        }
    }

    #[test]
    fn reconstruction_weights_sum_to_one_and_reproduce_the_pixels() {
        let f = |f: Vec2| {
            if f.x + 0.3 * f.y < 2.6 {
                Rgb::new(1.0, 0.5, 0.2)
            } else {
                Rgb::splat(0.1)
            }
        };
        for name in Sampler::NAMES {
            let mut s = BlockSampler::new(&sampler(name), 4, Block { y0: 0, y1: 3 }, 2);
            while !s.is_done() {
                let r: Vec<Rgb> = s.round().iter().map(|x| f(x.film)).collect();
                s.submit(r);
            }
            let pixels = s.pixels();
            for y in 0..3 {
                for x in 0..4 {
                    let w = s.weights(x, y);
                    let total: f32 = w.iter().map(|(_, w)| w).sum();
                    assert!((total - 1.0).abs() < 1e-5, "{name}: weights sum to {total}");
                    let value: Rgb = w.iter().map(|&(q, w)| w * f(q)).sum();
                    let pixel = pixels[(y * 4 + x) as usize];
                    assert!(
                        (value - pixel).abs().max_element() < 1e-5,
                        "{name} ({x}, {y})"
                    );
                    assert!(
                        w.iter()
                            .all(|(q, _)| q.x >= x as f32 && q.x <= x as f32 + 1.0)
                    );
                }
            }
        }
    }

    #[test]
    fn every_sample_lies_in_its_block() {
        for name in Sampler::NAMES {
            let mut s = BlockSampler::new(&sampler(name), 5, Block { y0: 2, y1: 4 }, 1);
            while !s.is_done() {
                for q in s.round() {
                    let inside = (0.0..=5.0).contains(&q.film.x) && (2.0..=4.0).contains(&q.film.y);
                    assert!(inside, "{name}: {}", q.film);
                }
                let black = vec![Rgb::ZERO; s.round().len()];
                s.submit(black);
            }
        }
    }

    /// A fixed pattern's samples are, pixel by pixel in row order, the pattern's positions
    /// in the pixel, each with the random stream of its pixel and index (SCENES.md), under
    /// every fixed sampler.
    #[test]
    fn fixed_patterns_shoot_each_pixels_positions_in_order() {
        let (width, block, seed) = (7, Block { y0: 3, y1: 5 }, 11);
        for name in Sampler::NAMES {
            let sampler = sampler(name);
            let mut positions = Vec::new();
            if fixed_positions(&sampler, 0, seed, &mut positions).is_none() {
                continue;
            }
            let s = BlockSampler::new(&sampler, width, block, seed);
            let mut expected = Vec::new();
            for y in block.y0..block.y1 {
                for x in 0..width {
                    let pixel = y as u64 * width as u64 + x as u64;
                    fixed_positions(&sampler, pixel, seed, &mut positions);
                    for (k, q) in positions.iter().enumerate() {
                        let film = Vec2::new(x as f32, y as f32) + *q;
                        expected.push((film, SampleRng::new(pixel, k as u64, seed)));
                    }
                }
            }
            assert_eq!(s.round().len(), expected.len(), "{name}");
            assert_eq!(s.samples_shot(), expected.len() as u64, "{name}");
            for (got, (film, rng)) in s.round().iter().zip(expected) {
                assert_eq!(got.film, film, "{name}");
                let (mut a, mut b) = (got.rng, rng);
                assert_eq!(a.next_u64(), b.next_u64(), "{name} at {film}");
            }
        }
    }

    #[test]
    fn quincunx_shoots_each_corner_once() {
        let (pixels, shot) = run(&sampler("quincunx"), 7, 5, |f| Rgb::splat(f.x));
        assert_eq!(shot, 8 * 6 + 7 * 5);
        // A linear ramp is reconstructed exactly: ½ (x+½) + ⅛ (2x + 2(x+1)) = x + ½.
        for (p, v) in pixels.iter().enumerate() {
            assert!((v.x - ((p % 7) as f32 + 0.5)).abs() < 1e-5);
        }
    }

    /// Quincunx's weights are SCENES.md's: a corner, shared by four pixels, counts ⅛ in
    /// each; a pixel's centre ½ in its own. (A ramp alone cannot tell: any symmetric
    /// weights summing to 1 reconstruct it.)
    #[test]
    fn quincunx_weighs_each_corner_an_eighth_and_the_centre_a_half() {
        let (w, h) = (5, 4);
        let lit = |at: Vec2| move |f: Vec2| if f == at { Rgb::ONE } else { Rgb::ZERO };
        let (pixels, _) = run(&sampler("quincunx"), w, h, lit(Vec2::new(2.0, 1.0)));
        for (p, v) in pixels.iter().enumerate() {
            let (x, y) = (p as u32 % w, p as u32 / w);
            let touches = (1..=2).contains(&x) && (0..=1).contains(&y);
            assert_eq!(v.x, if touches { 0.125 } else { 0.0 }, "pixel ({x}, {y})");
        }
        let (pixels, _) = run(&sampler("quincunx"), w, h, lit(Vec2::new(3.5, 2.5)));
        for (p, v) in pixels.iter().enumerate() {
            assert_eq!(v.x, if p == 2 * 5 + 3 { 0.5 } else { 0.0 }, "pixel {p}");
        }
    }

    /// Adaptive refines where a corner differs from the centre by more than the
    /// threshold (0.1) in any one channel, and only there.
    #[test]
    fn adaptive_refines_past_the_threshold_in_any_channel() {
        let base = 9 * 9 + 8 * 8;
        let step = |c: Rgb| move |f: Vec2| if f.x < 3.3 { c } else { Rgb::ZERO };
        let shot = |c: Rgb| run(&sampler("adaptive"), 8, 8, step(c)).1;
        assert_eq!(shot(Rgb::splat(0.09)), base, "0.09 is within the threshold");
        assert_eq!(shot(Rgb::new(0.0, 0.0, 0.09)), base);
        assert!(
            shot(Rgb::new(0.0, 0.0, 0.11)) > base,
            "0.11 in blue alone refines"
        );
        assert!(shot(Rgb::new(0.11, 0.0, 0.0)) > base);
    }

    /// Statistical sampling stops each pixel at the first batch of 4 after which the
    /// standard error of its samples' mean luminance, √(s²/n) with the unbiased sample
    /// variance s², is under the threshold (0.01), or at 64 samples: recomputed here from
    /// each pixel's samples, on an image whose pixels vary by different amounts.
    #[test]
    fn statistical_stops_each_pixel_where_its_standard_error_falls_under_the_threshold() {
        let Sampler::Statistical { threshold, max } = sampler("statistical") else {
            unreachable!()
        };
        // Pixel x varies across itself by an amplitude that grows with x.
        let f = |p: Vec2| Rgb::splat(0.5 + 0.02 * p.x.floor() * (p.x.fract() - 0.5));
        let mut s = BlockSampler::new(&sampler("statistical"), 8, Block { y0: 0, y1: 2 }, 7);
        while !s.is_done() {
            let r: Vec<Rgb> = s.round().iter().map(|x| f(x.film)).collect();
            s.submit(r);
        }
        let error = |l: &[f64]| {
            let n = l.len() as f64;
            let mean = l.iter().sum::<f64>() / n;
            let s2 = l.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (s2 / n).sqrt()
        };
        let mut counts = Vec::new();
        for y in 0..2 {
            for x in 0..8 {
                let l: Vec<f64> = s
                    .weights(x, y)
                    .iter()
                    .map(|(film, _)| crate::math::luminance(f(*film)) as f64)
                    .collect();
                let n = l.len();
                assert!(
                    n.is_multiple_of(4) && (4..=max as usize).contains(&n),
                    "({x}, {y}): {n}"
                );
                let stopped = n == max as usize || error(&l) < threshold as f64;
                assert!(stopped, "({x}, {y}) went on to {n}");
                if n > 4 {
                    let before = error(&l[..n - 4]);
                    assert!(
                        before >= threshold as f64,
                        "({x}, {y}) was done at {}",
                        n - 4
                    );
                }
                counts.push(n);
            }
        }
        // The flat pixels stop at once, the most varied go far.
        assert_eq!(counts[0], 4);
        assert!(counts[7] > 16, "{counts:?}");
    }

    #[test]
    fn adaptive_refines_only_on_edges_and_converges() {
        let flat = run(&sampler("adaptive"), 8, 8, |_| Rgb::ONE).1;
        assert_eq!(flat, 9 * 9 + 8 * 8, "no refinement on a flat image");
        // A vertical edge at x = 3.3: only pixel column 3 contains it.
        let edge = |f: Vec2| if f.x < 3.3 { Rgb::ONE } else { Rgb::ZERO };
        let mut s = BlockSampler::new(&sampler("adaptive"), 8, Block { y0: 0, y1: 1 }, 7);
        while !s.is_done() {
            let r: Vec<Rgb> = s.round().iter().map(|x| edge(x.film)).collect();
            s.submit(r);
        }
        let (pixels, shot) = (s.pixels(), s.samples_shot());
        assert!(shot > 9 * 2 + 8);
        // Only the edge pixel reads more than its 4 corners and centre.
        for x in 0..8 {
            assert_eq!(s.weights(x, 0).len() > 5, x == 3, "pixel {x}");
        }
        for (x, p) in pixels.iter().enumerate() {
            match x {
                0..=2 => assert_eq!(*p, Rgb::ONE),
                4.. => assert_eq!(*p, Rgb::ZERO),
                _ => {}
            }
        }
        // Deeper refinement gets closer to the true coverage, 0.3.
        let error = |depth| {
            let s = Sampler::Adaptive {
                threshold: 0.1,
                depth,
            };
            (run(&s, 8, 1, edge).0[3].x - 0.3).abs()
        };
        assert!(error(3) < error(1), "{} vs {}", error(3), error(1));
        assert!(error(4) < 0.05, "{}", error(4));
    }

    #[test]
    fn statistical_stops_early_on_flat_regions_and_keeps_going_on_edges() {
        let s = sampler("statistical");
        let (_, flat) = run(&s, 4, 4, |_| Rgb::splat(0.5));
        assert_eq!(flat, 16 * 4, "the minimum batch per pixel");
        // Every pixel split by an edge: a first batch of 4 agrees by chance only 1 time in 8,
        // so most pixels draw more, up to the maximum of 64.
        let split = |f: Vec2| {
            if f.x.fract() < 0.5 {
                Rgb::ONE
            } else {
                Rgb::ZERO
            }
        };
        let (_, edge) = run(&s, 8, 8, split);
        assert!(edge > 64 * 16, "{edge} samples for 64 pixels");
        assert!(edge <= 64 * 64);
    }

    /// Shades the first `rounds` rounds of `sampler` over a `w × h` image whose radiance
    /// is `f(film)` and stops there, as a cancelled render does; returns the pixels and
    /// whether sampling was done.
    fn stop_after(
        sampler: &Sampler,
        (w, h): (u32, u32),
        rounds: usize,
        f: impl Fn(Vec2) -> Rgb,
    ) -> (Vec<Rgb>, bool) {
        let mut s = BlockSampler::new(sampler, w, Block { y0: 0, y1: h }, 7);
        for _ in 0..rounds {
            let r: Vec<Rgb> = s.round().iter().map(|x| f(x.film)).collect();
            s.submit(r);
        }
        (s.pixels(), s.is_done())
    }

    #[test]
    fn a_stopped_sampler_gives_the_estimate_of_its_whole_rounds() {
        let edge = |f: Vec2| {
            if f.x + 0.4 * f.y < 3.1 {
                Rgb::ONE
            } else {
                Rgb::ZERO
            }
        };
        let size = (6, 4);
        for name in Sampler::NAMES {
            let (pixels, done) = stop_after(&sampler(name), size, 0, edge);
            assert!(!done, "{name}");
            assert!(pixels.iter().all(|&p| p == Rgb::ZERO), "{name}: black");
        }
        // The lattice after round r is the lattice of depth r − 1, finished.
        let Sampler::Adaptive { threshold, depth } = sampler("adaptive") else {
            unreachable!()
        };
        for rounds in 1..=depth as usize {
            let (pixels, done) = stop_after(&sampler("adaptive"), size, rounds, edge);
            assert!(!done, "the edge refines to depth {depth}");
            let shallower = Sampler::Adaptive {
                threshold,
                depth: rounds as u32 - 1,
            };
            assert_eq!(
                pixels,
                run(&shallower, size.0, size.1, edge).0,
                "round {rounds}"
            );
        }
        assert_eq!(
            stop_after(&sampler("adaptive"), size, 1, edge).0,
            run(&sampler("quincunx"), size.0, size.1, edge).0
        );
        // Each statistical pixel, the mean of its first batch.
        let Sampler::Statistical { threshold, .. } = sampler("statistical") else {
            unreachable!()
        };
        let one_batch = Sampler::Statistical {
            threshold,
            max: Sampler::STATISTICAL_BATCH,
        };
        let split = |f: Vec2| Rgb::splat(f.x.fract());
        let (pixels, done) = stop_after(&sampler("statistical"), size, 1, split);
        assert!(!done);
        assert_eq!(pixels, run(&one_batch, size.0, size.1, split).0);
    }

    #[test]
    fn refined_points_are_found_again_and_no_others() {
        let (width, block) = (5, Block { y0: 2, y1: 5 });
        for scale in [2, 16, 256] {
            let mut refined = Refined::new(width, block, scale);
            let (x1, y0, y1) = (width * scale, block.y0 * scale, block.y1 * scale);
            assert_eq!(refined.get(x1, y1), None);
            assert!(refined.cells.is_empty(), "no cells before a point is shot");
            // Every point of the lattice up to the block's right and bottom edges, a
            // third of them shot, scattered over rows and columns (a cell's table grows
            // many times at scale 256).
            let points = (y0..=y1).flat_map(|y| (0..=x1).map(move |x| (x, y)));
            let shot = |x: u32, y: u32| (x * 7 + y * 5).is_multiple_of(3);
            let shots = points.clone().filter(|&(x, y)| shot(x, y));
            for (index, (x, y)) in shots.enumerate() {
                assert_eq!(refined.get(x, y), None, "({x}, {y}) before it is shot");
                refined.insert(x, y, index);
            }
            let mut expected = 0;
            for (x, y) in points {
                match shot(x, y) {
                    true => {
                        assert_eq!(refined.get(x, y), Some(expected), "({x}, {y}), {scale}");
                        expected += 1;
                    }
                    false => assert_eq!(refined.get(x, y), None, "({x}, {y}), {scale}"),
                }
            }
        }
    }

    #[test]
    fn fixed_patterns_give_their_pixels_at_once_as_one_by_one() {
        let bits = |p: &[Rgb]| -> Vec<[u32; 3]> {
            p.iter().map(|c| c.to_array().map(f32::to_bits)).collect()
        };
        // Negative zeros (black from −0), and values whose sums round.
        let f = |q: Vec2| Rgb::new(-0.0, q.x.fract() * 0.1, 1.0 / (1.0 + q.y));
        let three = Sampler::Random { samples: 3 }; // a count that is no power of two
        for sampler in Sampler::NAMES.map(sampler).iter().chain([&three]) {
            let mut s = BlockSampler::new(sampler, 5, Block { y0: 1, y1: 4 }, 3);
            assert!(
                s.fixed_pixels().is_none(),
                "{sampler:?}: nothing shaded yet"
            );
            let State::Fixed { per_pixel: n } = s.state else {
                s.submit(s.round().iter().map(|x| f(x.film)).collect());
                assert!(s.fixed_pixels().is_none(), "{sampler:?}");
                continue;
            };
            let r: Vec<Rgb> = s.round().iter().map(|x| f(x.film)).collect();
            // Each pixel's mean: its samples summed in order from black, then divided.
            let expected: Vec<Rgb> = r
                .chunks(n)
                .map(|samples| {
                    let sum = samples.iter().fold(Rgb::ZERO, |sum, &c| sum + c);
                    match n.is_power_of_two() {
                        true => sum * (1.0 / n as f32),
                        false => sum / n as f32,
                    }
                })
                .collect();
            s.submit(r);
            assert!(s.is_done(), "{sampler:?}: one round");
            let at_once: Vec<Rgb> = s.fixed_pixels().expect("shaded").collect();
            assert_eq!(bits(&at_once), bits(&expected), "{sampler:?}");
            assert_eq!(bits(&s.pixels()), bits(&expected), "{sampler:?}");
            assert!(
                at_once.iter().all(|c| c.x.to_bits() == 0),
                "{sampler:?}: +0"
            );
        }
    }

    #[test]
    fn blocks_give_the_same_pixels_as_the_whole_image_for_unshared_samplers() {
        let f = |f: Vec2| Rgb::new((f.x * 0.37).sin().abs(), (f.y * 0.61).cos().abs(), 0.2);
        for name in ["jitter4", "random", "statistical", "rooks8"] {
            let whole = run(&sampler(name), 6, 4, f).0;
            let mut parts = Vec::new();
            for y in 0..4 {
                let mut s = BlockSampler::new(&sampler(name), 6, Block { y0: y, y1: y + 1 }, 7);
                while !s.is_done() {
                    let r: Vec<Rgb> = s.round().iter().map(|x| f(x.film)).collect();
                    s.submit(r);
                }
                parts.extend(s.pixels());
            }
            assert_eq!(whole, parts, "{name}");
        }
    }

    /// Every sample any block shoots: film position (as bits) → its first random number.
    fn streams(name: &str, blocks: &[Block]) -> Vec<((u32, u32), u64)> {
        let edge = |f: Vec2| {
            if f.x + 0.4 * f.y < 3.1 {
                Rgb::ONE
            } else {
                Rgb::ZERO
            }
        };
        let mut out = Vec::new();
        for &block in blocks {
            let mut s = BlockSampler::new(&sampler(name), 6, block, 7);
            while !s.is_done() {
                for q in s.round() {
                    let mut rng = q.rng;
                    out.push(((q.film.x.to_bits(), q.film.y.to_bits()), rng.next_u64()));
                }
                let r: Vec<Rgb> = s.round().iter().map(|x| edge(x.film)).collect();
                s.submit(r);
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    #[test]
    fn a_lattice_point_draws_the_same_numbers_whichever_block_shoots_it() {
        // Row blocks shoot their shared border corners twice; keyed by the global lattice,
        // both shots carry the same stream, so a film point has exactly one.
        let whole = [Block { y0: 0, y1: 4 }];
        let rows: Vec<Block> = (0..4).map(|y| Block { y0: y, y1: y + 1 }).collect();
        for name in ["quincunx", "adaptive"] {
            let (a, b) = (streams(name, &whole), streams(name, &rows));
            let points = |v: &[((u32, u32), u64)]| {
                let mut p: Vec<_> = v.iter().map(|x| x.0).collect();
                p.dedup();
                p.len()
            };
            assert_eq!(points(&b), b.len(), "{name}: one stream per film point");
            for entry in &a {
                assert!(b.binary_search(entry).is_ok(), "{name}: {entry:?}");
            }
        }
    }
}
