//! The queues between the packet tracer's passes, structure-of-arrays: every number a
//! pass reads a packet at a time in a column of its own ([`Columns`]) — ray coordinates
//! with each ray's path state, weight and sample slot, the nearest hits ([`Hits`]), and
//! for feelers and shading points every field, the sample's slot included. A ray's media
//! (the objects it is inside) are the one thing kept elsewhere, in a table per batch
//! ([`MediaTable`]), which its column indexes. The radiance the batch's samples gather is
//! in columns too ([`Radiance`]).
//! Queues hold live rays only, so they are always compact: after a bounce the survivors
//! are packed densely and every packet but the last is full.

use std::collections::HashMap;
use std::mem::size_of;

use crate::math::lanes::{COMPRESS_PERMUTES, LaneMask, Lanes, Rays, V3};
use crate::math::{Ray, Rgb, SampleRng, Vec3};
use crate::scene::{Hit, ObjectId};
use crate::shading::MaterialId;
use crate::soa::{Closest, hit_of};
use crate::whitted::{Media, PathRay};

use super::lane_numbers;

/// Bytes of a row of a `RayQueue`: a ray and its path's state.
pub const RAY_BYTES: usize = RAY_COLUMNS * size_of::<f32>();
/// Bytes of a row of `Hits`: a ray's nearest hit.
pub const HIT_BYTES: usize = HIT_COLUMNS * size_of::<f32>();
/// Bytes of a row of a `ShadowQueue`: a feeler.
pub const FEELER_BYTES: usize = SHADOW_COLUMNS * size_of::<f32>();
/// Bytes of a row of `Radiance`: a sample's.
pub const RADIANCE_BYTES: usize = RADIANCE_COLUMNS * size_of::<f32>();
/// Bytes of a row of the camera pass's film columns: a sample's film point and stream.
pub const FILM_BYTES: usize = FILM_COLUMNS * size_of::<f32>();
/// Columns of [`Radiance`]: a channel each.
const RADIANCE_COLUMNS: usize = 3;
/// Columns of the camera pass's film points (two) and streams (two words).
pub const FILM_COLUMNS: usize = 4;

/// The most rows of room that `queues` queues (`Columns`) can have, whose greatest
/// lengths, each over its lifetime, add up to at most `rows`: a queue's room only grows,
/// and grows (`Columns::grow`) by doubling, first to `FIRST_ROOM` rows and padding,
/// when its rows and a packet and its padding would fill it. So a queue of at most `n`
/// rows grew from a room of at most `n + 2·PADDING` rows to at most twice that, plus
/// `FIRST_ROOM` and padding: at most `2n + FIRST_ROOM + 5·PADDING` rows. While it
/// grows, its old room is held too: [`growing_room`].
pub const fn most_room(rows: u64, queues: u64) -> u64 {
    let most = FIRST_ROOM as u64 + 5 * PADDING as u64;
    rows.saturating_mul(2)
        .saturating_add(queues.saturating_mul(most))
}

/// The most rows of old room a queue of at most `rows` rows (counting those it grows
/// for) holds while it grows (see
/// [`most_room`]): its rows, a packet and padding.
pub const fn growing_room(rows: u64) -> u64 {
    rows.saturating_add(2 * PADDING as u64)
}

/// The bytes this thread's queues hold, and the most they have held at once, for the
/// tests that hold the memory estimate to what a worker takes (`Columns::grow` counts
/// its allocations; a queue's room is never given back while its thread lives).
#[cfg(test)]
pub mod tally {
    use std::cell::Cell;

    thread_local! {
        static HELD: Cell<(i64, i64)> = const { Cell::new((0, 0)) };
    }

    /// `bytes` more (or fewer) held.
    pub fn held(bytes: i64) {
        HELD.with(|h| {
            let (now, most) = h.get();
            h.set((now + bytes, most.max(now + bytes)));
        });
    }

    /// The most bytes this thread's queues have held at once.
    pub fn most() -> u64 {
        HELD.with(|h| h.get().1 as u64)
    }
}

/// The rows of room a queue takes first, padding aside.
const FIRST_ROOM: usize = 1024;

/// `N` columns of f32 sharing one length: the storage of every queue's lane data. Each
/// column is one array (what a packet loads with one instruction), laid out one after
/// another in a single allocation; a push is one store per column and one check of the
/// room left, where `N` separate `Vec`s would check and update `N` lengths. Every column
/// has a packet of padding beyond the length, which [`Columns::pad`] zeroes.
#[derive(Clone, Debug, Default)]
pub struct Columns<const N: usize> {
    /// `N` columns of `stride` rows, column after column: always `N * stride` long (the
    /// unchecked accesses rely on it).
    data: Vec<f32>,
    /// Rows each column has room for, padding included.
    stride: usize,
    len: usize,
}

/// Rows of padding behind every column: one packet of the widest lane type.
const PADDING: usize = 16;

impl<const N: usize> Columns<N> {
    /// No rows; the room stays allocated for the next batch.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Appends `row`: element `c` to column `c`.
    #[inline(always)]
    pub fn push(&mut self, row: [f32; N]) {
        if self.len + PADDING >= self.stride {
            self.grow();
        }
        let (row_start, stride) = (&mut self.data[self.len..], self.stride);
        for (c, &x) in row.iter().enumerate() {
            row_start[c * stride] = x;
        }
        self.len += 1;
    }

    /// Appends `L::WIDTH` rows at once: lane `i` of `rows[c]` to column `c`, row
    /// `len + i`.
    #[inline(always)]
    pub fn push_lanes<L: Lanes>(&mut self, rows: &[L; N]) {
        if self.len + L::WIDTH + PADDING >= self.stride {
            self.grow();
        }
        // By reference: moving the array into an iterator copied it through the stack,
        // and the loads of the copy stalled on the stores just made (most of the
        // lane-wise shading's time, when it pushed 26 columns so).
        // SAFETY: the room was made above.
        unsafe { self.store_packet::<L>(|c| rows[c]) };
        self.len += L::WIDTH;
    }

    /// Appends the rows of the lanes set in `keep`, in lane order, as [`Columns::push`]
    /// would one by one; returns how many. Each column's kept lanes are moved to the
    /// front of the packet ([`Lanes::compress`]) and the whole packet stored: the lanes
    /// behind them land in rows beyond the new length, which later pushes overwrite.
    #[inline(always)]
    pub fn push_where<L: Lanes>(&mut self, keep: L::Mask, rows: [L; N]) -> u64 {
        if !keep.any() {
            return 0;
        }
        // A packet whose lanes are all kept is stored as it is, unless compressing is a
        // permutation a column (AVX-512): then it is compressed too, as a branch on the
        // mask (which comes late) cost more than the permutations (measured on scene 3,
        // W = 8).
        if !COMPRESS_PERMUTES && L::all(keep) {
            // By reference: by value, the rows were copied with a call of `memcpy`.
            self.push_lanes(&rows);
            return L::WIDTH as u64;
        }
        if self.len + L::WIDTH + PADDING >= self.stride {
            self.grow();
        }
        // SAFETY: the room was made above.
        unsafe { self.store_packet::<L>(|c| rows[c].compress(keep)) };
        let kept = keep.bits().count_ones();
        self.len += kept as usize;
        u64::from(kept)
    }

    /// Stores `packet(c)` in rows `len .. len + L::WIDTH` of each column `c`, unchecked:
    /// the 2·`N` bounds checks of a packet's stores are a large share of a shading
    /// pass's instructions. The length, the stride and the data's address are read once,
    /// into locals: read through `self` for each column, they were loaded again after
    /// every store (which, for all the compiler knew, might have changed them).
    ///
    /// # Safety
    /// There must be room for the rows: `len + L::WIDTH <= stride`.
    #[inline(always)]
    unsafe fn store_packet<L: Lanes>(&mut self, packet: impl Fn(usize) -> L) {
        debug_assert!(self.len + L::WIDTH <= self.stride);
        let (len, stride) = (self.len, self.stride);
        let data = self.data.as_mut_slice();
        for c in 0..N {
            let at = c * stride + len;
            // SAFETY: `data` holds `N` columns of `stride` rows (see `grow`), and the
            // rows lie in column `c`'s, by the caller's promise.
            packet(c).store(unsafe { data.get_unchecked_mut(at..at + L::WIDTH) });
        }
    }

    /// Appends `rows`, room made once: each row's stores then go to addresses known
    /// from a local count, not from the length in memory, which each [`Columns::push`]
    /// reads back just after the previous push wrote it.
    pub fn extend(&mut self, rows: impl ExactSizeIterator<Item = [f32; N]>) {
        let end = self.len + rows.len();
        self.make_room(end);
        let (len, stride) = (self.len, self.stride);
        for (i, row) in rows.enumerate() {
            for (c, &x) in row.iter().enumerate() {
                self.data[c * stride + len + i] = x;
            }
        }
        self.len = end;
    }

    /// Keeps the first `len` rows (no more than there are).
    pub fn truncate(&mut self, len: usize) {
        self.len = self.len.min(len);
    }

    /// Replaces the rows with rows `rows` of `other`, column by column.
    pub fn copy_rows(&mut self, other: &Columns<N>, rows: std::ops::Range<usize>) {
        assert!(rows.end <= other.len, "rows of the other columns");
        self.clear();
        self.make_room(rows.len());
        for c in 0..N {
            self.data[c * self.stride..][..rows.len()]
                .copy_from_slice(&other.data[c * other.stride..][rows.clone()]);
        }
        self.len = rows.len();
    }

    /// Grows the columns (doubling, as often as it takes) until they have room for `rows`
    /// rows and their padding.
    fn make_room(&mut self, rows: usize) {
        while rows + PADDING >= self.stride {
            self.grow();
        }
    }

    /// Doubles the room of every column, keeping the rows.
    #[cold]
    fn grow(&mut self) {
        // Not a multiple of 4 KiB: columns that far apart would share cache sets, and
        // the columns of a row, written together, would evict each other.
        let stride = (2 * self.stride).max(FIRST_ROOM) + PADDING;
        let mut data = vec![0.0; N * stride];
        #[cfg(test)]
        tally::held(size_of_val(&data[..]) as i64);
        for c in 0..N {
            data[c * stride..][..self.len]
                .copy_from_slice(&self.data[c * self.stride..][..self.len]);
        }
        #[cfg(test)]
        tally::held(-(size_of_val(&self.data[..]) as i64));
        (self.data, self.stride) = (data, stride);
    }

    /// Zeroes the padding, the packet of rows (of the widest lanes) beyond the length, so
    /// that a last, partial packet loads zeros in its unused lanes. All of it, a fixed
    /// number of rows: a few vector stores, where zeroing just the rows a packet lacks
    /// called `memset` for every column.
    pub fn pad(&mut self) {
        if self.stride == 0 {
            self.grow();
        }
        let (from, stride) = (self.len, self.stride);
        for column in self.data.chunks_exact_mut(stride) {
            column[from..][..PADDING].fill(0.0);
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    /// Element `i` of column `c`.
    #[inline(always)]
    pub fn get(&self, c: usize, i: usize) -> f32 {
        self.rows(c, i, 1)[0]
    }

    /// Lanes `start .. start + L::WIDTH` of column `c`.
    #[inline(always)]
    pub fn lanes<L: Lanes>(&self, c: usize, start: usize) -> L {
        L::load(self.rows(c, start, L::WIDTH))
    }

    /// Rows `start .. start + n` of column `c`. One check, the same for each column
    /// of a packet (so the compiler keeps one of a packet's loads'): slicing the
    /// column, then its rows, then a packet of them checked each load three times (a
    /// tenth of a shading pass's instructions).
    #[inline(always)]
    fn rows(&self, c: usize, start: usize, n: usize) -> &[f32] {
        assert!(c < N && start + n <= self.stride, "rows within the columns");
        let at = c * self.stride + start;
        // SAFETY: `data` holds `N` columns of `stride` rows (see `grow`), and the rows
        // lie in column `c`'s, as just checked.
        unsafe { self.data.get_unchecked(at..at + n) }
    }

    /// `f(c, rows)` for rows `start .. start + L::WIDTH` of each column `c`, checked
    /// once for all, through a local slice, stride and start: through `self`, they were
    /// loaded again after each column's store.
    #[inline(always)]
    fn update_packet<L: Lanes>(&mut self, start: usize, mut f: impl FnMut(usize, &mut [f32])) {
        assert!(start + L::WIDTH <= self.stride, "rows within the columns");
        let stride = self.stride;
        let data = self.data.as_mut_slice();
        for c in 0..N {
            let at = c * stride + start;
            // SAFETY: `data` holds `N` columns of `stride` rows (see `grow`), and the rows
            // lie in column `c`'s, as just checked.
            f(c, unsafe { data.get_unchecked_mut(at..at + L::WIDTH) });
        }
    }

    /// [`Columns::rows`], to write.
    #[inline(always)]
    fn rows_mut(&mut self, c: usize, start: usize, n: usize) -> &mut [f32] {
        assert!(c < N && start + n <= self.stride, "rows within the columns");
        let at = c * self.stride + start;
        // SAFETY: as in `rows`.
        unsafe { self.data.get_unchecked_mut(at..at + n) }
    }

    /// Lanes `start .. start + L::WIDTH` of columns `c .. c + 3`, as vectors.
    #[inline(always)]
    pub fn vectors<L: Lanes>(&self, c: usize, start: usize) -> V3<L> {
        V3::new(
            self.lanes(c, start),
            self.lanes(c + 1, start),
            self.lanes(c + 2, start),
        )
    }

    /// Lanes `start .. start + L::WIDTH` of the rays with origins in columns `c .. c + 3`
    /// and directions in the three after.
    #[inline(always)]
    pub fn rays<L: Lanes>(&self, c: usize, start: usize) -> Rays<V3<L>> {
        Rays {
            origin: self.vectors(c, start),
            dir: self.vectors(c + 3, start),
        }
    }

    /// Elements `i` of columns `c .. c + 3`, as a vector.
    #[inline(always)]
    pub fn vector(&self, c: usize, i: usize) -> Vec3 {
        Vec3::new(self.get(c, i), self.get(c + 1, i), self.get(c + 2, i))
    }
}

/// A camera sample's index in its batch as a column element: exactly, as a whole number,
/// since a batch holds far fewer than 2²⁴ samples.
#[inline(always)]
pub fn slot_to_f32(slot: u32) -> f32 {
    const _: () = assert!(super::BATCH < 1 << 24, "slots are exact in f32");
    slot as f32
}

/// The slot [`slot_to_f32`] stored.
#[inline(always)]
fn slot_from_f32(x: f32) -> usize {
    x as usize
}

/// The media of a batch's rays: a ray queue holds an index into this table, which a
/// reflected ray shares with its parent and a refracted ray, which enters or leaves an
/// object, finds anew ([`MediaTable::cross`]). Each set of media is stored once (found
/// by a search while the table is short, [`MediaTable::SEARCHED`] entries, far more than
/// a scene's glass usually makes; by a hash map beyond), so that rays in the same media
/// have the same index and a packet of them crosses a surface at once. Index
/// [`MediaTable::OPEN`] is the open.
#[derive(Clone, Debug)]
pub struct MediaTable {
    media: Vec<Media>,
    /// Each set of media's entry, once the table is too long to search
    /// ([`MediaTable::SEARCHED`]): so that the table holds each set once however many
    /// rays refract in a batch (a ray tree that grows with each bounce).
    index: HashMap<Media, u32>,
    /// The crossings met in this batch, up to [`MediaTable::CROSSINGS`] of them: the
    /// entry a ray came from, whether it entered the object's front, the object and its
    /// material → the entry it goes to and that entry's innermost medium.
    crossings: Vec<(Crossing, (u32, Option<MaterialId>))>,
}

/// A ray of media entry `.0` going through the surface of object `.2` (of material `.3`),
/// into its front if `.1`.
type Crossing = (u32, bool, ObjectId, MaterialId);

impl Default for MediaTable {
    fn default() -> MediaTable {
        MediaTable {
            media: vec![Media::default()],
            index: HashMap::new(),
            crossings: Vec::new(),
        }
    }
}

impl MediaTable {
    /// No media: the open (air, vacuum), where every camera ray starts.
    pub const OPEN: u32 = 0;
    /// Crossings remembered per batch.
    const CROSSINGS: usize = 16;
    /// A table shorter than this is searched for media before they are added.
    const SEARCHED: usize = 64;

    /// Only the open left, for the next batch.
    pub fn clear(&mut self) {
        self.media.truncate(1);
        self.index.clear();
        self.crossings.clear();
    }

    /// The index of `media`, added if the table does not have them
    /// ([`MediaTable::OPEN`] for no media, which a ray has again once it leaves its last
    /// object).
    pub fn add(&mut self, media: Media) -> u32 {
        if media.current().is_none() {
            return Self::OPEN;
        }
        if self.media.len() < Self::SEARCHED {
            if let Some(i) = self.media.iter().position(|m| *m == media) {
                return i as u32;
            }
        } else {
            if self.index.is_empty() {
                self.index = (0..).zip(&self.media).map(|(i, m)| (*m, i)).collect();
            }
            if let Some(&i) = self.index.get(&media) {
                return i;
            }
        }
        let index = u32::try_from(self.media.len()).expect("fewer than 2^32 media in a batch");
        self.media.push(media);
        if !self.index.is_empty() {
            self.index.insert(media, index);
        }
        index
    }

    /// The entry of the media of entry `index` after going through the surface of
    /// `object` (of material `material`), into its front if `front`
    /// ([`Media::cross`]), and their innermost medium.
    #[inline(always)]
    pub fn cross(
        &mut self,
        index: u32,
        front: bool,
        object: ObjectId,
        material: MaterialId,
    ) -> (u32, Option<MaterialId>) {
        let crossing = (index, front, object, material);
        if let Some(&(_, to)) = self.crossings.iter().find(|(c, _)| *c == crossing) {
            return to;
        }
        let mut media = self.get(index);
        media.cross(front, object, material);
        let to = (self.add(media), media.current());
        if self.crossings.len() < Self::CROSSINGS {
            self.crossings.push((crossing, to));
        }
        to
    }

    #[inline(always)]
    pub fn get(&self, index: u32) -> Media {
        self.media[index as usize]
    }

    /// Entries in the table, the open included.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.media.len()
    }
}

/// A packet of rays with their paths' state, as a [`RayQueue`] holds them (the whole
/// numbers in the forms it says).
#[derive(Clone, Copy, Debug)]
pub struct PathLanes<L: Lanes> {
    pub rays: Rays<V3<L>>,
    pub weight: V3<L>,
    pub slot: L,
    pub attenuation: V3<L>,
    pub depth: L,
    pub split: L,
    pub media: L,
    pub medium: L,
    pub rng: [L; 2],
}

/// The bits of the medium column of a ray in the open.
pub const NO_MEDIUM: u32 = u32::MAX;

/// Rays to find the nearest hit of, each with its path's state and the camera sample it
/// adds to: one column per number, so that the passes load a packet of any of them with
/// one instruction. The columns: the ray (`ox, oy, oz, dx, dy, dz`); the weight with
/// which its radiance adds to the sample (`wr, wg, wb`) and the sample's slot
/// ([`slot_to_f32`]); then what its [`PathRay`] holds — attenuation (three), depth,
/// whether it has split (0 or 1), its media (an index into the batch's [`MediaTable`],
/// as bits), the material of the innermost medium (as bits, [`NO_MEDIUM`] in the open)
/// and its random stream's key (two words, as bits: a path's stream is at its start,
/// [`PathRay::rng`]). Whole numbers are exact in f32: depths
/// are bounded by [`crate::scene::RenderSettings::check_depth`]. The columns held as bits
/// are only ever moved (loaded, stored, selected, compressed), never computed with, so
/// every bit pattern survives, signalling NaNs included, on x86-64 and AArch64 (an x87
/// float return on 32-bit x86 could quiet one; the build targets neither).
#[derive(Clone, Debug, Default)]
pub struct RayQueue(Columns<RAY_COLUMNS>);

/// Columns of a ray in a [`RayQueue`].
const RAY_COLUMNS: usize = 19;

impl RayQueue {
    /// The first column of each field.
    const WEIGHT: usize = 6;
    const SLOT: usize = 9;
    const ATTENUATION: usize = 10;
    const DEPTH: usize = 13;
    const SPLIT: usize = 14;
    const MEDIA: usize = 15;
    const MEDIUM: usize = 16;
    const RNG: usize = 17;

    /// A ray's row of columns, or a packet's.
    #[inline(always)]
    fn row<L: Lanes>(p: &PathLanes<L>) -> [L; RAY_COLUMNS] {
        let (o, d, w, a, rng) = (p.rays.origin, p.rays.dir, p.weight, p.attenuation, p.rng);
        [
            o.x, o.y, o.z, d.x, d.y, d.z, w.x, w.y, w.z, p.slot, a.x, a.y, a.z, p.depth, p.split,
            p.media, p.medium, rng[0], rng[1],
        ]
    }

    /// `path`'s row, whose media are `media` of the batch's table, adding to sample
    /// `slot` with `weight`.
    #[inline(always)]
    fn path_lanes(path: &PathRay, media: u32, slot: u32, weight: Rgb) -> PathLanes<f32> {
        debug_assert_eq!(
            path.rng,
            path.rng.restarted(),
            "a path's stream at its start"
        );
        let medium = path.media.current().map_or(NO_MEDIUM, |m| m);
        PathLanes {
            rays: Rays {
                origin: path.ray.origin.into(),
                dir: path.ray.dir.into(),
            },
            weight: weight.into(),
            slot: slot_to_f32(slot),
            attenuation: path.attenuation.into(),
            depth: path.depth as f32,
            split: if path.split { 1.0 } else { 0.0 },
            media: f32::from_bits(media),
            medium: f32::from_bits(medium),
            rng: path.rng.key_words().map(f32::from_bits),
        }
    }

    /// Appends `path`, whose media are `media` of the batch's table, adding to sample
    /// `slot` with `weight`.
    #[inline(always)]
    pub fn push(&mut self, path: &PathRay, media: u32, slot: u32, weight: Rgb) {
        self.0
            .push(Self::row(&Self::path_lanes(path, media, slot, weight)));
    }

    /// Appends a packet of rays of the samples `first_slot`, `first_slot + 1`, …, each
    /// of weight `weight` and on a path in the state of `like` (of media `media`) but for
    /// its ray and its random stream (two word columns, as [`RayQueue::rng`] reads them).
    #[inline(always)]
    pub fn push_lanes<L: Lanes>(
        &mut self,
        rays: Rays<V3<L>>,
        like: &PathRay,
        media: u32,
        first_slot: u32,
        weight: f32,
        rng: [L; 2],
    ) {
        let p = Self::path_lanes(like, media, first_slot, Rgb::splat(weight));
        self.0.push_lanes(&Self::row(&PathLanes {
            rays,
            weight: V3::broadcast(p.weight.into()),
            slot: L::splat(p.slot) + lane_numbers::<L>(),
            attenuation: V3::broadcast(p.attenuation.into()),
            depth: L::splat(p.depth),
            split: L::splat(p.split),
            media: L::splat(p.media),
            medium: L::splat(p.medium),
            rng,
        }));
    }

    /// Appends the rays of the lanes set in `keep`, in lane order.
    #[inline(always)]
    pub fn push_where<L: Lanes>(&mut self, keep: L::Mask, p: &PathLanes<L>) -> u64 {
        self.0.push_where(keep, Self::row(p))
    }

    /// The rays of the packet from `start` and their paths' state.
    #[inline(always)]
    pub fn lanes<L: Lanes>(&self, start: usize) -> PathLanes<L> {
        let c = &self.0;
        PathLanes {
            rays: c.rays(0, start),
            weight: c.vectors(Self::WEIGHT, start),
            slot: c.lanes(Self::SLOT, start),
            attenuation: c.vectors(Self::ATTENUATION, start),
            depth: c.lanes(Self::DEPTH, start),
            split: c.lanes(Self::SPLIT, start),
            media: c.lanes(Self::MEDIA, start),
            medium: c.lanes(Self::MEDIUM, start),
            rng: std::array::from_fn(|k| c.lanes(Self::RNG + k, start)),
        }
    }

    /// The path of ray `i`, its media looked up in `media`.
    #[inline(always)]
    pub fn path(&self, i: usize, media: &MediaTable) -> PathRay {
        let c = &self.0;
        PathRay {
            ray: self.ray(i),
            depth: c.get(Self::DEPTH, i) as u32,
            attenuation: c.vector(Self::ATTENUATION, i),
            split: c.get(Self::SPLIT, i) != 0.0,
            media: media.get(self.media(i)),
            rng: self.rng(i),
        }
    }

    /// Ray `i`.
    #[inline(always)]
    pub fn ray(&self, i: usize) -> Ray {
        Ray::new(self.0.vector(0, i), self.0.vector(3, i))
    }

    /// The index of ray `i`'s media in the batch's table.
    #[inline(always)]
    pub fn media(&self, i: usize) -> u32 {
        self.0.get(Self::MEDIA, i).to_bits()
    }

    /// The material of the innermost medium ray `i` travels through, `None` in the open.
    #[inline(always)]
    pub fn medium(&self, i: usize) -> Option<MaterialId> {
        let bits = self.0.get(Self::MEDIUM, i).to_bits();
        (bits != NO_MEDIUM).then_some(bits)
    }

    /// The random stream of ray `i`.
    #[inline(always)]
    pub fn rng(&self, i: usize) -> SampleRng {
        SampleRng::from_key_words(std::array::from_fn(|k| {
            self.0.get(Self::RNG + k, i).to_bits()
        }))
    }

    /// The low and high words of the random streams' keys of the 16 rays from `start`
    /// ([`SampleRng::key_words`]; those beyond the length mean nothing).
    #[inline(always)]
    pub fn rng_keys(&self, start: usize) -> [[u32; 16]; 2] {
        std::array::from_fn(|k| {
            let column = self.0.rows(Self::RNG + k, start, 16);
            std::array::from_fn(|i| column[i].to_bits())
        })
    }

    /// The sample slot of ray `i`.
    #[inline(always)]
    pub fn slot(&self, i: usize) -> u32 {
        slot_from_f32(self.slot_f32(i)) as u32
    }

    /// The sample slot of ray `i` as its column holds it ([`slot_to_f32`]).
    #[inline(always)]
    pub fn slot_f32(&self, i: usize) -> f32 {
        self.0.get(Self::SLOT, i)
    }

    /// The weight of ray `i`.
    #[inline(always)]
    pub fn weight(&self, i: usize) -> Rgb {
        self.0.vector(Self::WEIGHT, i)
    }

    /// The packet of rays `start .. start + L::WIDTH`.
    #[inline(always)]
    pub fn packet<L: Lanes>(&self, start: usize) -> Rays<V3<L>> {
        self.0.rays(0, start)
    }

    /// The weights of the packet from `start`.
    #[inline(always)]
    pub fn weights<L: Lanes>(&self, start: usize) -> V3<L> {
        self.0.vectors(Self::WEIGHT, start)
    }

    /// The sample slots of the packet from `start`, as [`slot_to_f32`] gives them.
    #[inline(always)]
    pub fn slots<L: Lanes>(&self, start: usize) -> L {
        self.0.lanes(Self::SLOT, start)
    }

    /// The lanes of the packet from `start` whose ray travels through a medium (of the
    /// lanes beyond the queue's length, those the padding left).
    #[inline(always)]
    pub fn in_media<L: Lanes>(&self, start: usize) -> L::Mask {
        !self
            .medium_lanes::<L>(start)
            .same_bits(L::splat(f32::from_bits(NO_MEDIUM)))
    }

    /// The innermost medium of each ray from `start`: its material, as bits ([`NO_MEDIUM`]
    /// in the open).
    #[inline(always)]
    pub fn medium_lanes<L: Lanes>(&self, start: usize) -> L {
        self.0.lanes(Self::MEDIUM, start)
    }

    /// Keeps the first `len` rays.
    pub fn truncate(&mut self, len: usize) {
        self.0.truncate(len);
    }

    /// Replaces the rays with rays `rows` of `other`.
    pub fn copy_rows(&mut self, other: &RayQueue, rows: std::ops::Range<usize>) {
        self.0.copy_rows(&other.0, rows);
    }

    /// Zeroes the packet of rows beyond the rays ([`Columns::pad`]).
    pub fn pad(&mut self) {
        self.0.pad();
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.len() == 0
    }

    pub fn clear(&mut self) {
        self.0.clear();
    }
}

/// The nearest hit of each ray of a [`RayQueue`]: the distance and the primitive's id
/// ([`crate::soa::hit_id`]) in two columns, which the intersection pass stores and the
/// shading pass loads a packet at a time.
#[derive(Clone, Debug, Default)]
pub struct Hits {
    columns: Columns<HIT_COLUMNS>,
}

/// Columns of a hit in [`Hits`].
const HIT_COLUMNS: usize = 2;

impl Hits {
    /// The column of the distances, and of the ids.
    const T: usize = 0;
    const ID: usize = 1;

    pub fn clear(&mut self) {
        self.columns.clear();
    }

    /// Appends the hits of a packet, all `L::WIDTH` lanes.
    #[inline(always)]
    pub fn push_lanes<L: Lanes>(&mut self, closest: &Closest<L>) {
        self.columns.push_lanes(&[closest.t, closest.id]);
    }

    /// Keeps the first `len` hits.
    pub fn truncate(&mut self, len: usize) {
        self.columns.truncate(len);
    }

    /// The hit of ray `i`, if it hit anything.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Option<Hit> {
        debug_assert!(i < self.columns.len(), "hit {i} of {}", self.columns.len());
        hit_of(self.columns.get(Self::T, i), self.columns.get(Self::ID, i))
    }

    /// The distances and ids of the packet of rays from `start`.
    #[inline(always)]
    pub fn lanes<L: Lanes>(&self, start: usize) -> (L, L) {
        (
            self.columns.lanes(Self::T, start),
            self.columns.lanes(Self::ID, start),
        )
    }
}

/// Shadow feelers: rays to test for any hit before their distance, each with the
/// radiance it lets through to its camera sample when nothing is in the way — all in one
/// [`Columns`], so a push checks for room once.
#[derive(Clone, Debug, Default)]
pub struct ShadowQueue {
    columns: Columns<SHADOW_COLUMNS>,
}

/// Columns of a feeler in a [`ShadowQueue`].
const SHADOW_COLUMNS: usize = 11;

impl ShadowQueue {
    /// The first column of each field: the ray (origin, direction), the distance of its
    /// light (`t_max` of the occlusion test), the radiance and the sample's slot.
    const RAY: usize = 0;
    const T_MAX: usize = 6;
    const RADIANCE: usize = 7;
    const SLOT: usize = 10;

    /// A feeler's row of columns, or a packet's.
    #[inline(always)]
    fn row<L: Lanes>(rays: Rays<V3<L>>, distance: L, slot: L, radiance: V3<L>) -> [L; 11] {
        let (o, d, r) = (rays.origin, rays.dir, radiance);
        [o.x, o.y, o.z, d.x, d.y, d.z, distance, r.x, r.y, r.z, slot]
    }

    #[inline(always)]
    pub fn push(&mut self, ray: &Ray, distance: f32, slot: u32, radiance: Rgb) {
        let ray = Rays {
            origin: ray.origin.into(),
            dir: ray.dir.into(),
        };
        let slot = slot_to_f32(slot);
        self.columns
            .push(Self::row::<f32>(ray, distance, slot, radiance.into()));
    }

    /// Appends the feelers of the lanes set in `keep`, in lane order, as
    /// [`ShadowQueue::push`] would one by one; returns how many. `slot` holds the samples'
    /// slots as [`RayQueue::slots`] or [`ShadowQueue::slot_lanes`] gives them.
    #[inline(always)]
    pub fn push_where<L: Lanes>(
        &mut self,
        keep: L::Mask,
        rays: Rays<V3<L>>,
        distance: L,
        slot: L,
        radiance: V3<L>,
    ) -> u64 {
        self.columns
            .push_where(keep, Self::row(rays, distance, slot, radiance))
    }

    /// The sample `slot` in every lane, for [`ShadowQueue::push_where`].
    #[inline(always)]
    pub fn slot_lanes<L: Lanes>(slot: u32) -> L {
        L::splat(slot_to_f32(slot))
    }

    pub fn len(&self) -> usize {
        self.columns.len()
    }

    pub fn clear(&mut self) {
        self.columns.clear();
    }

    /// Zeroes the packet of rows beyond the feelers ([`Columns::pad`]).
    pub fn pad(&mut self) {
        self.columns.pad();
    }

    /// The packet of feelers `start .. start + L::WIDTH` and their `t_max`.
    #[inline(always)]
    pub fn packet<L: Lanes>(&self, start: usize) -> (Rays<V3<L>>, L) {
        (
            self.columns.rays(Self::RAY, start),
            self.columns.lanes(Self::T_MAX, start),
        )
    }

    /// Adds the radiance of the feelers of the packet from `start` in the lanes
    /// `unblocked` (of the lanes `used`) to their samples', in lane order. Lane-wise where
    /// the used lanes are of consecutive samples: a test of what the queue holds, which
    /// does not wait for the occlusion test.
    #[inline(always)]
    pub fn add_unblocked<L: Lanes>(
        &self,
        start: usize,
        (used, unblocked): (L::Mask, L::Mask),
        radiance: &mut Radiance,
    ) {
        let c = &self.columns;
        let slots = c.lanes(Self::SLOT, start);
        match consecutive::<L>(slots, used, |i| c.get(Self::SLOT, start + i)) {
            Some(from) => {
                radiance.add_lanes::<L>(from, unblocked, c.vectors(Self::RADIANCE, start))
            }
            None => {
                for i in super::set_lanes(unblocked.bits()) {
                    let slot = slot_from_f32(c.get(Self::SLOT, start + i));
                    radiance.add(slot, c.vectors::<f32>(Self::RADIANCE, start + i).into());
                }
            }
        }
    }
}

/// Where the lanes `mask` of a packet hold the rays of consecutive samples — lane `i`'s
/// slot (`slots`) is `from + i` — that `from`, else `None`. `slot(i)` is lane `i`'s slot.
/// Such lanes are each of a different sample, so that adding to the samples lane-wise
/// ([`Radiance::add_lanes`]) gives each the adds it would get ray by ray, in their order.
#[inline(always)]
pub fn consecutive<L: Lanes>(
    slots: L,
    mask: L::Mask,
    slot: impl Fn(usize) -> f32,
) -> Option<usize> {
    let bits = mask.bits();
    if bits == 0 {
        return None;
    }
    let first = bits.trailing_zeros();
    let from = slot(first as usize) - first as f32;
    let lanes = L::splat(from) + lane_numbers::<L>();
    (from >= 0.0 && L::all(slots.eq(lanes) | !mask)).then(|| slot_from_f32(from))
}

/// What the samples of a batch gather, a column per channel: row `slot` is sample
/// `slot`'s radiance. Rays add to it one at a time, or a packet at once where the
/// packet's rays are of consecutive samples: then each sample has one ray in the
/// packet, and gets the same adds in the same order either way.
#[derive(Default)]
pub struct Radiance(Columns<RADIANCE_COLUMNS>);

impl Radiance {
    /// `len` samples, all black.
    pub fn reset(&mut self, len: usize) {
        let c = &mut self.0;
        c.clear();
        c.make_room(len);
        for column in c.data.chunks_exact_mut(c.stride) {
            column[..len + PADDING].fill(0.0);
        }
        c.len = len;
    }

    /// Adds `radiance` to sample `slot`'s.
    #[inline(always)]
    pub fn add(&mut self, slot: usize, radiance: Rgb) {
        let c = &mut self.0;
        for (k, x) in radiance.to_array().into_iter().enumerate() {
            c.rows_mut(k, slot, 1)[0] += x;
        }
    }

    /// Adds lane `i` of `radiance` to sample `from + i`, in the lanes of `mask`.
    #[inline(always)]
    pub fn add_lanes<L: Lanes>(&mut self, from: usize, mask: L::Mask, radiance: V3<L>) {
        let add = [radiance.x, radiance.y, radiance.z];
        self.0.update_packet::<L>(from, |k, rows| {
            let sum = L::load(rows);
            L::select(mask, sum + add[k], sum).store(rows);
        });
    }

    /// Appends each sample's radiance to `out`, in order.
    pub fn append_to(&self, out: &mut Vec<Rgb>) {
        let c = &self.0;
        let column = |k: usize| &c.data[k * c.stride..][..c.len];
        let (r, g, b) = (column(0), column(1), column(2));
        out.extend((0..c.len).map(|i| Rgb::new(r[i], g[i], b[i])));
    }

    /// Each sample's radiance.
    #[cfg(test)]
    pub fn to_vec(&self) -> Vec<Rgb> {
        let mut out = Vec::with_capacity(self.0.len);
        self.append_to(&mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_keep_their_rows_as_they_grow() {
        let mut c = Columns::<3>::default();
        let row = |i: usize| [i as f32, -(i as f32), 0.5 * i as f32];
        for i in 0..5000 {
            c.push(row(i));
        }
        assert!(c.stride % 1024 != 0, "columns are not 4 KiB apart");
        for i in (0..5000).step_by(7) {
            assert_eq!([0, 1, 2].map(|k| c.get(k, i)), row(i));
        }
        let v = c.vectors::<wide::f32x8>(0, 4992);
        assert_eq!(v.y.to_array()[7], -4999.0);
    }

    /// One step of growth of kind `kind` (of [`GROWTHS`]): a row, a packet at each
    /// width, one kept lane of sixteen (the least a push that checks for a packet's
    /// room adds), a run of rows, a copy of more rows, or padding then a row.
    fn grow_by(c: &mut Columns<2>, kind: usize, rng: &mut SampleRng, other: &Columns<2>) {
        let lane = |i: usize| {
            if i == 0 {
                f32::from_bits(u32::MAX)
            } else {
                0.0
            }
        };
        match kind {
            0 => c.push([1.0; 2]),
            1 => c.push_lanes(&[wide::f32x4::splat(1.0); 2]),
            2 => c.push_lanes(&[wide::f32x8::splat(1.0); 2]),
            3 => c.push_lanes(&[wide::f32x16::splat(1.0); 2]),
            4 => {
                let one = wide::f32x16::from(std::array::from_fn::<f32, 16, _>(lane));
                c.push_where(one, [wide::f32x16::splat(1.0); 2]);
            }
            5 => c.extend((0..(rng.next_u64() % 40) as usize).map(|_| [1.0; 2])),
            6 => {
                let more = 1 + (rng.next_u64() % 3000) as usize;
                c.copy_rows(other, 0..(c.len + more).min(other.len));
            }
            _ => {
                c.pad();
                c.push([1.0; 2]);
            }
        }
    }

    /// The kinds of [`grow_by`].
    const GROWTHS: usize = 8;

    /// That `c`'s room is within the estimate's bound for the most rows it has held.
    fn check_room(c: &Columns<2>, most: &mut usize) {
        *most = (*most).max(c.len);
        let bound = most_room(*most as u64, 1);
        assert!(
            c.stride as u64 <= bound,
            "room {} for at most {most} rows, beyond {bound}",
            c.stride
        );
    }

    /// The memory estimate's bound on a queue's room ([`most_room`]) holds however a
    /// queue grows: each way of growing alone, from an empty queue through several
    /// doublings, then all of them mixed in batches of random sizes (cleared between
    /// batches, as a batch's queues are); and so for the samples' radiance, reset batch
    /// by batch.
    #[test]
    fn a_queue_never_has_more_room_than_the_estimate_counts() {
        let mut rng = SampleRng::new(7, 0, 3);
        let mut other = Columns::<2>::default();
        other.extend((0..20_000).map(|i| [i as f32; 2]));
        for kind in 0..GROWTHS {
            let (mut c, mut most, mut grew) = (Columns::<2>::default(), 0, 0);
            while c.len < 18_000 {
                let stride = c.stride;
                grow_by(&mut c, kind, &mut rng, &other);
                if c.stride != stride {
                    // The old room, held while the queue grew, within the bound for the
                    // most rows it holds.
                    let rows = most.max(c.len);
                    assert!(
                        stride as u64 <= growing_room(rows as u64),
                        "{stride}, {rows}"
                    );
                    grew += 1;
                }
                check_room(&c, &mut most);
            }
            // From the first room of 1024 rows through four doublings at least.
            assert!(c.stride > 16 * 1024, "growth {kind}: room {}", c.stride);
            assert!(grew >= 2, "growth {kind} grew the room {grew} times");
        }
        for _ in 0..20 {
            let (mut c, mut most) = (Columns::<2>::default(), 0);
            for _ in 0..10 {
                c.clear();
                let rows = match rng.next_u64() % 4 {
                    0 => (rng.next_u64() % 18_000) as usize,
                    _ => (rng.next_u64() % 600) as usize,
                };
                while c.len < rows {
                    let kind = (rng.next_u64() % GROWTHS as u64) as usize;
                    grow_by(&mut c, kind, &mut rng, &other);
                    check_room(&c, &mut most);
                }
            }
        }
        let (mut radiance, mut most) = (Radiance::default(), 0);
        for len in (0..18_000).step_by(997) {
            radiance.reset(len);
            most = most.max(len);
            assert!(
                radiance.0.stride as u64 <= most_room(most as u64, 1),
                "{len}"
            );
        }
    }

    #[test]
    fn packets_of_rows_land_where_rows_would() {
        let mut packets = Columns::<2>::default();
        let mut rows = Columns::<2>::default();
        // Across two growths, then cut back to a partial packet.
        for k in 0..300 {
            let a: [f32; 8] = std::array::from_fn(|i| (8 * k + i) as f32);
            let b = a.map(|x| -x);
            packets.push_lanes(&[wide::f32x8::new(a), wide::f32x8::new(b)]);
            for i in 0..8 {
                rows.push([a[i], b[i]]);
            }
        }
        packets.truncate(2397);
        assert_eq!(packets.len(), 2397);
        for i in (0..2397).step_by(13).chain([2396]) {
            assert_eq!(
                [packets.get(0, i), packets.get(1, i)],
                [rows.get(0, i), rows.get(1, i)]
            );
        }
        packets.pad();
        assert_eq!(
            packets.get(1, 2397),
            0.0,
            "padding beyond the cut is zeroed"
        );
    }

    /// Masked packets land where their kept rows would one by one, across growths, and
    /// the lanes stored behind them are overwritten by the next push.
    #[test]
    fn masked_packets_of_rows_land_where_their_rows_would() {
        let mut packets = Columns::<2>::default();
        let mut rows = Columns::<2>::default();
        for k in 0..600u32 {
            let a: [f32; 16] = std::array::from_fn(|i| (16 * k as usize + i) as f32);
            let b = a.map(|x| -x);
            // All, none and scattered lanes.
            let bits = match k % 4 {
                0 => 0xffff,
                1 => 0,
                _ => k.wrapping_mul(0x9e37_79b9) >> 16,
            };
            let keep: [f32; 16] = std::array::from_fn(|i| ((bits >> i) & 1) as f32);
            let keep = wide::f32x16::new(keep).simd_gt(wide::f32x16::splat(0.0));
            let kept = packets.push_where(keep, [wide::f32x16::new(a), wide::f32x16::new(b)]);
            assert_eq!(kept, u64::from(bits.count_ones()));
            for i in (0..16).filter(|i| bits >> i & 1 == 1) {
                rows.push([a[i], b[i]]);
            }
        }
        assert_eq!(packets.len(), rows.len());
        for i in 0..rows.len() {
            assert_eq!(
                [packets.get(0, i), packets.get(1, i)],
                [rows.get(0, i), rows.get(1, i)]
            );
        }
    }

    #[test]
    fn an_extend_appends_its_rows_across_growths() {
        let row = |i: usize| [i as f32, -(i as f32)];
        let mut extended = Columns::<2>::default();
        // After some pushed rows, then across several growths, then again after a clear.
        for i in 0..10 {
            extended.push(row(i));
        }
        extended.extend((10..5000).map(row));
        assert_eq!(extended.len(), 5000);
        for i in (0..5000).step_by(7).chain([4999]) {
            assert_eq!([0, 1].map(|c| extended.get(c, i)), row(i));
        }
        extended.clear();
        extended.extend((0..3).map(row));
        assert_eq!((extended.len(), extended.get(1, 2)), (3, -2.0));
        extended.pad();
        assert_eq!(
            extended.get(0, 3),
            0.0,
            "padding zeroes the row the earlier extend left"
        );
    }

    /// A path of every kind of state, in and out of a medium.
    fn a_path(i: u32) -> PathRay {
        let rng = SampleRng::new(u64::from(i), 3, 9).fork(u64::from(i));
        PathRay {
            ray: Ray::new(Vec3::new(i as f32, -0.5, 2.0), Vec3::new(0.0, -1.0, 0.25)),
            depth: i % 6,
            attenuation: Rgb::new(0.5, 0.25, i as f32),
            split: i % 2 == 1,
            media: match i % 3 {
                0 => Media::default(),
                _ => Media::default().entered(i, 7).entered(i + 1, i % 3),
            },
            rng,
        }
    }

    /// Rays in the same media share an entry, however they came into them; crossing
    /// gives what `Media::cross` gives, whether remembered or not; and past the searched
    /// length or the remembered crossings each set of media still has one entry.
    #[test]
    fn media_are_stored_once_and_crossings_remembered() {
        let mut table = MediaTable::default();
        let glass = table.cross(MediaTable::OPEN, true, 7, 3);
        assert_eq!(glass, (1, Some(3)));
        assert_eq!(table.get(1), Media::default().entered(7, 3));
        assert_eq!(table.cross(MediaTable::OPEN, true, 7, 3), glass);
        assert_eq!(table.add(Media::default().entered(7, 3)), 1);
        // The material is part of the crossing (one object of two materials, in a scene
        // built by hand): another medium, another entry.
        let other = table.cross(MediaTable::OPEN, true, 7, 5);
        assert_eq!(other.1, Some(5));
        assert_eq!(table.get(other.0), Media::default().entered(7, 5));
        // Into a bubble and out again: back to the glass's entry, not a new one.
        let bubble = table.cross(1, true, 9, 4);
        assert_eq!(bubble, (3, Some(4)));
        assert_eq!(table.cross(3, false, 9, 4), glass);
        assert_eq!(table.cross(1, false, 7, 3), (MediaTable::OPEN, None));
        // Left in another order than entered, the same media as entered in it.
        let in_bubble_only = table.cross(3, false, 7, 3);
        assert_eq!(table.get(in_bubble_only.0), Media::default().entered(9, 4));
        assert_eq!(in_bubble_only, table.cross(MediaTable::OPEN, true, 9, 4));
        assert_eq!(table.len(), 5);
        // Many objects: more crossings than remembered and more media than searched.
        let mut entries = Vec::new();
        for object in 0..200 {
            let (index, inner) = table.cross(MediaTable::OPEN, true, 100 + object, object);
            assert_eq!(inner, Some(object));
            assert_eq!(
                table.get(index),
                Media::default().entered(100 + object, object)
            );
            entries.push(index);
        }
        for (object, &index) in (0..200).zip(&entries) {
            let (again, _) = table.cross(MediaTable::OPEN, true, 100 + object, object);
            // Past the searched length, found by the hash map: the same entry.
            assert_eq!(again, index);
            assert_eq!(
                table.cross(again, false, 100 + object, object),
                (MediaTable::OPEN, None)
            );
        }
        assert_eq!(table.len(), 5 + 200, "each set of media once");
        table.clear();
        assert_eq!(table.len(), 1);
        assert_eq!(table.cross(MediaTable::OPEN, true, 9, 4), (1, Some(4)));
    }

    #[test]
    fn a_path_comes_back_from_the_ray_queue() {
        let (mut queue, mut media) = (RayQueue::default(), MediaTable::default());
        for i in 0..3000 {
            let path = a_path(i);
            let index = match path.media == Media::default() {
                true => MediaTable::OPEN,
                false => media.add(path.media),
            };
            queue.push(&path, index, i / 2, Rgb::new(1.0, 2.0, i as f32));
        }
        assert_eq!(queue.len(), 3000);
        for i in (0..3000).step_by(7).chain([2999]) {
            let path = a_path(i as u32);
            assert_eq!(queue.path(i, &media), path);
            assert_eq!(queue.medium(i), path.media.current());
            assert_eq!(queue.slot(i), i as u32 / 2);
            assert_eq!(queue.weight(i), Rgb::new(1.0, 2.0, i as f32));
        }
        let in_media = queue.in_media::<wide::f32x8>(0).bits();
        assert_eq!(in_media, 0b1011_0110, "paths 1, 2, 4, 5 and 7 are in glass");
    }

    /// A packet of paths pushed where a mask is set lands as its kept paths would one by
    /// one; so do a packet's lanes read back and pushed again.
    #[test]
    fn packets_of_paths_land_where_paths_would() {
        let (mut rows, mut media) = (RayQueue::default(), MediaTable::default());
        for i in 0..16 {
            let index = media.add(a_path(i).media);
            rows.push(&a_path(i), index, i, Rgb::splat(i as f32));
        }
        let mut packets = RayQueue::default();
        let keep = [0b1111_1111, 0, 0b1001_0110];
        for bits in keep {
            for start in [0, 8] {
                let lanes = rows.lanes::<wide::f32x8>(start);
                let kept: [f32; 8] = std::array::from_fn(|i| ((bits >> i) & 1) as f32);
                let mask = wide::f32x8::new(kept).simd_gt(wide::f32x8::splat(0.0));
                packets.push_where(mask, &lanes);
            }
        }
        let want: Vec<usize> = keep
            .iter()
            .flat_map(|bits| (0..16).filter(move |i| bits >> (i % 8) & 1 == 1))
            .collect();
        assert_eq!(packets.len(), want.len());
        for (row, &i) in want.iter().enumerate() {
            assert_eq!(packets.path(row, &media), rows.path(i, &media));
            assert_eq!(packets.media(row), rows.media(i));
            assert_eq!(packets.slot(row), i as u32);
        }
    }

    #[test]
    fn slots_and_radiance_come_back_from_the_shadow_queue() {
        let mut shadows = ShadowQueue::default();
        let ray = Ray::new(Vec3::ZERO, Vec3::Y);
        for slot in [0, 5, 1023, 5] {
            shadows.push(&ray, 1.0, slot, Rgb::new(slot as f32, 1.0, 0.5));
        }
        let mut radiance = Radiance::default();
        radiance.reset(1024);
        // Then a packet of consecutive samples, lane-wise.
        for slot in [7, 8, 9, 10] {
            shadows.push(&ray, 1.0, slot, Rgb::new(slot as f32, 1.0, 0.5));
        }
        let used = wide::f32x4::splat(1.0).eq(wide::f32x4::splat(1.0));
        let unblocked = wide::f32x4::new([1.0, 1.0, 0.0, 1.0]).eq(wide::f32x4::splat(1.0));
        for start in [0, 4] {
            shadows.add_unblocked::<wide::f32x4>(start, (used, unblocked), &mut radiance);
        }
        let radiance = radiance.to_vec();
        assert_eq!(radiance[0], Rgb::new(0.0, 1.0, 0.5));
        assert_eq!(radiance[5], Rgb::new(10.0, 2.0, 1.0));
        assert_eq!(radiance[1023], Rgb::ZERO, "blocked");
        assert_eq!(radiance[7], Rgb::new(7.0, 1.0, 0.5));
        assert_eq!(radiance[8], Rgb::new(8.0, 1.0, 0.5));
        assert_eq!(radiance[9], Rgb::ZERO, "blocked");
        assert_eq!(radiance[10], Rgb::new(10.0, 1.0, 0.5));
    }

    /// Consecutive slots in the lanes of the mask, from a first sample at or above 0.
    #[test]
    fn consecutive_slots_are_found_in_the_masked_lanes() {
        use wide::f32x8;
        let cases: [([f32; 8], u32, Option<usize>); 6] = [
            ([3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0], 0xff, Some(3)),
            (
                [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
                0b1011_0110,
                Some(0),
            ),
            ([9.0, 9.0, 3.0, 1.0, 2.0, 7.0, 7.0, 0.0], 0xff, None),
            (
                [0.0, 0.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
                0b1111_1100,
                Some(0),
            ),
            ([0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0], 0b1111_1000, None),
            ([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0], 0, None),
        ];
        for (slots, bits, want) in cases {
            let mask =
                f32x8::new(std::array::from_fn(|i| (bits >> i & 1) as f32)).eq(f32x8::splat(1.0));
            let got = consecutive(f32x8::new(slots), mask, |i| slots[i]);
            assert_eq!(got, want, "{slots:?} {bits:b}");
        }
    }

    #[test]
    fn lanes_add_to_consecutive_samples() {
        use wide::f32x8;
        let mut radiance = Radiance::default();
        radiance.reset(20);
        radiance.add(13, Rgb::splat(0.25));
        let mask = f32x8::new([1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0]).eq(f32x8::splat(1.0));
        let lanes = f32x8::new(std::array::from_fn(|i| i as f32 + 1.0));
        radiance.add_lanes(12, mask, V3::new(lanes, lanes, -lanes));
        let got = radiance.to_vec();
        let mut want = vec![Rgb::ZERO; 20];
        want[13] = Rgb::splat(0.25);
        for i in [0, 2, 3, 4, 5, 6] {
            want[12 + i] += Rgb::new(i as f32 + 1.0, i as f32 + 1.0, -(i as f32 + 1.0));
        }
        assert_eq!(got, want);
    }

    #[test]
    fn padding_zeroes_what_an_earlier_batch_left() {
        let mut c = Columns::<2>::default();
        for i in 0..20 {
            c.push([i as f32 + 1.0, 1.0]);
        }
        c.clear();
        c.push([7.0, 7.0]);
        c.pad();
        let lanes = c.lanes::<wide::f32x16>(0, 0).to_array();
        assert_eq!(lanes[0], 7.0);
        assert!(lanes[1..].iter().all(|&x| x == 0.0), "{lanes:?}");
        assert_eq!(c.lanes::<wide::f32x16>(1, 0).to_array()[1..], [0.0; 15]);
    }

    #[test]
    fn an_empty_queue_pads_to_one_packet() {
        let mut c = Columns::<1>::default();
        c.pad();
        assert_eq!(c.lanes::<wide::f32x16>(0, 0).to_array(), [0.0; 16]);
    }
}
