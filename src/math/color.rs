//! Colour arithmetic shared by textures and output: luminance and the sRGB transfer.

use std::sync::OnceLock;

use super::Rgb;

/// Luminance of linear Rec. 709 / sRGB primaries.
pub fn luminance(c: Rgb) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The sRGB transfer function (IEC 61966-2-1): linear [0, 1] to encoded [0, 1].
pub fn srgb_encode(x: f32) -> f32 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// The 8-bit sRGB codes of linear values ([`Srgb8::code`]): `round(255 · srgb_encode(x))`,
/// saturated to 0..=255 (NaN gives 0), exactly, without a `powf`. Its tables are made
/// once from [`srgb_encode`] itself (which is monotonic): the 255 linear values at which
/// the code steps up, and for each bucket of floats that share their sign, exponent and
/// first seven mantissa bits, the code of its least float. A bucket spans at most one
/// step (asserted as the table is made), so a code is one lookup and one comparison: no
/// search, whose branches a CPU mispredicts.
pub struct Srgb8 {
    /// `steps[k]`: the least `x` whose code is at least `k + 1`.
    steps: [f32; 255],
    /// The bucket of `steps[0]`, the first in `first`.
    lo: u32,
    /// The code of each bucket's least float.
    first: Box<[u8]>,
}

impl Srgb8 {
    /// Mantissa bits that pick a bucket: at 7, a bucket is at most 0.66 codes wide (the
    /// bucket from 0.5, 2^-8 wide, where the code rises by 168 per unit of `x`).
    const MANTISSA: u32 = 7;
    const SHIFT: u32 = 23 - Self::MANTISSA;

    /// The tables, made at the first call.
    pub fn get() -> &'static Srgb8 {
        static TABLES: OnceLock<Srgb8> = OnceLock::new();
        TABLES.get_or_init(|| {
            let steps: [f32; 255] = std::array::from_fn(|k| first_with_code(k as u8 + 1));
            let bucket = |x: f32| x.to_bits() >> Self::SHIFT;
            let (lo, hi) = (bucket(steps[0]), bucket(steps[254]));
            let code = |x: f32| steps.partition_point(|&step| step <= x) as u8;
            let first = (lo..=hi)
                .map(|b| {
                    let (least, greatest) = (b << Self::SHIFT, ((b + 1) << Self::SHIFT) - 1);
                    let c = code(f32::from_bits(least));
                    let spanned = code(f32::from_bits(greatest)) - c;
                    assert!(spanned <= 1, "a bucket spans at most one step");
                    c
                })
                .collect();
            Srgb8 { steps, lo, first }
        })
    }

    /// The 8-bit sRGB code of linear `x`.
    #[inline]
    pub fn code(&self, x: f32) -> u8 {
        if x < self.steps[0] || x.is_nan() {
            return 0; // below the first step (negative too), or NaN
        }
        if x >= self.steps[254] {
            return 255;
        }
        let c = self.first[((x.to_bits() >> Self::SHIFT) - self.lo) as usize];
        c + u8::from(x >= self.steps[c as usize])
    }
}

/// [`Srgb8::code`] by the formula.
fn srgb8_of(x: f32) -> u8 {
    (srgb_encode(x) * 255.0).round() as u8
}

/// The least `x` in [0, 1] whose code is at least `code` (≥ 1), by bisection over the
/// bit patterns of the floats in [0, 1], which are ordered as the floats are.
fn first_with_code(code: u8) -> f32 {
    let (mut lo, mut hi) = (0u32, 1.0f32.to_bits()); // code(lo) < code ≤ code(hi)
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if srgb8_of(f32::from_bits(mid)) >= code {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    f32::from_bits(hi)
}

/// The inverse of [`srgb_encode`]: encoded [0, 1] (an 8-bit texture's value / 255) to linear.
pub fn srgb_decode(x: f32) -> f32 {
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb8_codes_are_the_formula_exactly() {
        let mut xs: Vec<f32> = (0..=1.0f32.to_bits())
            .step_by(4999)
            .map(f32::from_bits)
            .collect();
        // Either side of every step and of every bucket's bounds, and outside [0, 1].
        for k in 1..=255u8 {
            let step = first_with_code(k);
            xs.extend([step, f32::from_bits(step.to_bits() - 1)]);
        }
        for b in 0..=1.0f32.to_bits() >> Srgb8::SHIFT {
            let least = b << Srgb8::SHIFT;
            xs.extend([least, least + 1, least.saturating_sub(1)].map(f32::from_bits));
        }
        xs.extend([
            -1.0,
            -0.0,
            1.0,
            1.5,
            1e30,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ]);
        for x in xs {
            assert_eq!(Srgb8::get().code(x), srgb8_of(x), "x = {x:e}");
        }
        // And the code is monotonic, as the bisection of `first_with_code` and the
        // buckets assume.
        let mut last = 0;
        for b in (0..=1.0f32.to_bits()).step_by(997) {
            let code = srgb8_of(f32::from_bits(b));
            assert!(code >= last);
            last = code;
        }
    }

    #[test]
    fn srgb_transfer_hits_its_known_points_and_inverts() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_encode(0.5) - 0.735_356_6).abs() < 1e-5);
        assert!((srgb_encode(0.002) - 0.02584).abs() < 1e-5);
        for i in 0..=255 {
            let x = i as f32 / 255.0;
            assert!((srgb_encode(srgb_decode(x)) - x).abs() < 1e-5);
        }
    }
}
