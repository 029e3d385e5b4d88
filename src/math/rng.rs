//! Counter-based random numbers keyed by (pixel, sample index, seed), as SCENES.md and
//! pbrt's `StartPixelSample` ask: the n-th number a pixel's sample draws is a pure function
//! of its key and n, so traversal order, threads and tracer never change a pixel.
//!
//! The generator hashes the key and a dimension counter with the SplitMix64 finaliser
//! (Steele, Lea & Flood 2014), which passes BigCrush as a counter-based generator.

/// The random stream of one camera sample of one pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleRng {
    key: u64,
    dimension: u64,
}

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// What a fork by `stream` mixes into the key it forks.
#[inline(always)]
fn fork_label(stream: u64) -> u64 {
    mix64(stream.wrapping_add(1).wrapping_mul(GOLDEN))
}

fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SampleRng {
    /// The stream of sample `sample` of pixel `pixel` (row-major index) under `seed`.
    #[inline(always)]
    pub fn new(pixel: u64, sample: u64, seed: u64) -> Self {
        Self::of_pixel(Self::pixel_key(pixel, seed), sample)
    }

    /// What the keys of pixel `pixel`'s streams under `seed` share: each sample's mixes
    /// it with the sample's index ([`SampleRng::of_pixel`]).
    #[inline(always)]
    pub fn pixel_key(pixel: u64, seed: u64) -> u64 {
        mix64(mix64(seed ^ GOLDEN) ^ pixel)
    }

    /// The stream of sample `sample` of the pixel whose [`SampleRng::pixel_key`] is
    /// `pixel_key`.
    #[inline(always)]
    pub fn of_pixel(pixel_key: u64, sample: u64) -> Self {
        SampleRng {
            key: mix64(pixel_key ^ sample.wrapping_mul(GOLDEN)),
            dimension: 0,
        }
    }

    /// [`SampleRng::new`] of sample `sample` of the pixels `first_pixel`,
    /// `first_pixel + 1`, … (wrapping) into `out`, one per stream: in a loop of their
    /// own, which vectorises (the 64-bit multiplies of several pixels in one
    /// instruction), where a loop that also builds each sample around its stream does not.
    pub fn row(first_pixel: u64, sample: u64, seed: u64, out: &mut [SampleRng]) {
        for (i, rng) in out.iter_mut().enumerate() {
            *rng = SampleRng::new(first_pixel.wrapping_add(i as u64), sample, seed);
        }
    }

    /// An independent stream derived from this one by `stream`, a label of what it is for
    /// (a bounce, a light, a glossy sample). Tracers fork by purpose instead of drawing in
    /// sequence, so the numbers a ray sees depend on its path, never on the order in which
    /// a tracer visits the tree of rays.
    pub fn fork(&self, stream: u64) -> SampleRng {
        SampleRng {
            key: mix64(self.key ^ fork_label(stream)),
            dimension: 0,
        }
    }

    /// [`SampleRng::fork`] by `stream` of the first `lanes` (at most 16) streams at once,
    /// given and returned as the low and high words of their keys
    /// ([`SampleRng::key_words`]; the lanes beyond are 0). The same bits as the forks one
    /// by one, in lanes of 64-bit integers that vectorise.
    #[inline(always)]
    pub fn fork_keys(keys: &[[u32; 16]; 2], lanes: usize, stream: u64) -> [[u32; 16]; 2] {
        let label = fork_label(stream);
        let mut forks = [[0u32; 16]; 2];
        for i in 0..lanes.min(16) {
            let key = u64::from(keys[0][i]) | u64::from(keys[1][i]) << 32;
            let fork = mix64(key ^ label);
            (forks[0][i], forks[1][i]) = (fork as u32, (fork >> 32) as u32);
        }
        forks
    }

    /// This stream at its start: the same key, nothing drawn. It forks as this stream
    /// does ([`SampleRng::fork`] depends on the key alone).
    pub fn restarted(&self) -> SampleRng {
        SampleRng {
            key: self.key,
            dimension: 0,
        }
    }

    /// The low and high words of the key: all of a stream at its start, for storing it
    /// in columns of numbers ([`SampleRng::from_key_words`] gives it back).
    pub fn key_words(&self) -> [u32; 2] {
        [self.key as u32, (self.key >> 32) as u32]
    }

    /// The stream at the start of the key whose words [`SampleRng::key_words`] gave.
    pub fn from_key_words([lo, hi]: [u32; 2]) -> SampleRng {
        SampleRng {
            key: u64::from(lo) | u64::from(hi) << 32,
            dimension: 0,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.dimension += 1;
        mix64(self.key.wrapping_add(self.dimension.wrapping_mul(GOLDEN)))
    }

    /// A uniform number in [0, 1): the top 24 bits, so every value is exact in f32.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// A uniform point in [0, 1)².
    pub fn next_2d(&mut self) -> glam::Vec2 {
        let x = self.next_f32();
        glam::Vec2::new(x, self.next_f32())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_key_gives_the_same_numbers() {
        let mut a = SampleRng::new(1234, 5, 42);
        let mut b = SampleRng::new(1234, 5, 42);
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn a_stream_at_its_start_comes_back_from_its_key_words() {
        let mut a = SampleRng::new(u64::MAX, 7, 3).fork(5);
        let mut b = SampleRng::from_key_words(a.key_words());
        assert_eq!(b, a.restarted());
        a.next_u64();
        assert_eq!(b.fork(4), a.fork(4), "a fork does not keep the position");
        let mut a = a.restarted();
        for _ in 0..10 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn a_row_of_streams_is_the_streams_one_by_one() {
        // The key as it was first written, one formula for every stream of a sample.
        let key = |pixel: u64, sample: u64, seed: u64| {
            mix64(mix64(mix64(seed ^ GOLDEN) ^ pixel) ^ sample.wrapping_mul(GOLDEN))
        };
        // The last row runs past the largest pixel index, and wraps.
        for (first, sample, seed) in [(0, 0, 0), (640 * 479, 3, 42), (u64::MAX - 10, 1 << 40, 7)] {
            let mut row = [SampleRng::new(1, 1, 1); 37];
            SampleRng::row(first, sample, seed, &mut row);
            for (i, rng) in row.iter().enumerate() {
                let pixel = first.wrapping_add(i as u64);
                let want = SampleRng {
                    key: key(pixel, sample, seed),
                    dimension: 0,
                };
                assert_eq!((*rng, SampleRng::new(pixel, sample, seed)), (want, want));
            }
        }
    }

    #[test]
    fn forks_of_keys_are_forks_of_streams() {
        let rngs: [SampleRng; 16] = std::array::from_fn(|i| {
            let mut r = SampleRng::new(i as u64 * 7919, i as u64 % 3, 11).fork(i as u64);
            r.next_u64(); // a position other than 0, which forks do not keep
            r
        });
        let words = rngs.map(|r| r.key_words());
        let keys = [words.map(|w| w[0]), words.map(|w| w[1])];
        let forks = SampleRng::fork_keys(&keys, 16, 2);
        assert_eq!(SampleRng::fork_keys(&keys, 5, 2)[1][..5], forks[1][..5]);
        assert_eq!(SampleRng::fork_keys(&keys, 5, 2)[0][5..], [0; 11]);
        for (i, r) in rngs.iter().enumerate() {
            assert_eq!(
                [forks[0][i], forks[1][i]],
                r.fork(2).key_words(),
                "stream {i}"
            );
        }
    }

    #[test]
    fn neighbouring_keys_differ() {
        let first = |p, s, seed| SampleRng::new(p, s, seed).next_u64();
        assert_ne!(first(0, 0, 0), first(1, 0, 0));
        assert_ne!(first(0, 0, 0), first(0, 1, 0));
        assert_ne!(first(0, 0, 0), first(0, 0, 1));
    }

    #[test]
    fn forks_are_repeatable_and_distinct() {
        let base = SampleRng::new(3, 1, 9);
        assert_eq!(base.fork(2).next_u64(), base.fork(2).next_u64());
        assert_ne!(base.fork(2).next_u64(), base.fork(3).next_u64());
        let mut same_key = base;
        assert_ne!(base.fork(0).next_u64(), same_key.next_u64());
    }

    #[test]
    fn floats_are_uniform_in_the_unit_interval() {
        let mut rng = SampleRng::new(7, 0, 0);
        let n = 100_000;
        let mut histogram = [0u32; 10];
        for _ in 0..n {
            let x = rng.next_f32();
            assert!((0.0..1.0).contains(&x));
            histogram[(x * 10.0) as usize] += 1;
        }
        // Each decile expects 10 000 draws; 4 standard deviations is ±380.
        for count in histogram {
            assert!((count as i32 - 10_000).abs() < 380, "{histogram:?}");
        }
    }
}
