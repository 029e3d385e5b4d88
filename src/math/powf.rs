//! `x^y` for f32, split so that a fixed base's logarithm is taken once and its powers
//! are taken lane by lane: a port of glibc's `powf` (2.28 and later, from Arm's
//! optimized-routines: `sysdeps/ieee754/flt-32/e_powf.c`, `e_powf_log2_data.c`,
//! `e_exp2f_data.c`), with its tables and with the multiply-adds fused as its FMA build
//! (`__powf_fma`, the one x86-64 machines with FMA run) fuses them.
//!
//! `powf(x, y) = exp2(y · log2 x)`, both in f64: [`log2_of`] is a 16-interval table and a
//! degree-5 polynomial, [`exp2`] a 32-entry table of 2^(i/32) and a cubic. The double
//! arithmetic is accurate enough that the f32 result is correctly rounded in nearly every
//! case, and it is bit for bit what glibc returns wherever [`pow_with_log2`] says it
//! holds (the tests compare it with this machine's `powf`). Where it does not hold
//! (results that overflow or underflow, bases that are not positive normal numbers), the
//! callers fall back to `f32::powf`.
//!
//! Beer's law (`crate::shading::optics::Filter`) raises a material's filter colour to
//! the length of each ray's path through it: the logarithm belongs to the material, and
//! only [`exp2`] is left per ray, a few multiply-adds that vectorise.

/// glibc's `__powf_log2_data.tab`: for each of 16 subintervals of `[0x3f330000,
/// 2·0x3f330000)` (as bits), `1/c` and `log2 c` for a `c` near its centre.
const LOG2_TABLE: [(f64, f64); 16] = [
    (
        f64::from_bits(0x3ff661ec79f8f3be),
        f64::from_bits(0xbfdefec65b963019),
    ),
    (
        f64::from_bits(0x3ff571ed4aaf883d),
        f64::from_bits(0xbfdb0b6832d4fca4),
    ),
    (
        f64::from_bits(0x3ff49539f0f010b0),
        f64::from_bits(0xbfd7418b0a1fb77b),
    ),
    (
        f64::from_bits(0x3ff3c995b0b80385),
        f64::from_bits(0xbfd39de91a6dcf7b),
    ),
    (
        f64::from_bits(0x3ff30d190c8864a5),
        f64::from_bits(0xbfd01d9bf3f2b631),
    ),
    (
        f64::from_bits(0x3ff25e227b0b8ea0),
        f64::from_bits(0xbfc97c1d1b3b7af0),
    ),
    (
        f64::from_bits(0x3ff1bb4a4a1a343f),
        f64::from_bits(0xbfc2f9e393af3c9f),
    ),
    (
        f64::from_bits(0x3ff12358f08ae5ba),
        f64::from_bits(0xbfb960cbbf788d5c),
    ),
    (
        f64::from_bits(0x3ff0953f419900a7),
        f64::from_bits(0xbfaa6f9db6475fce),
    ),
    (1.0, 0.0),
    (
        f64::from_bits(0x3fee608cfd9a47ac),
        f64::from_bits(0x3fb338ca9f24f53d),
    ),
    (
        f64::from_bits(0x3feca4b31f026aa0),
        f64::from_bits(0x3fc476a9543891ba),
    ),
    (
        f64::from_bits(0x3feb2036576afce6),
        f64::from_bits(0x3fce840b4ac4e4d2),
    ),
    (
        f64::from_bits(0x3fe9c2d163a1aa2d),
        f64::from_bits(0x3fd40645f0c6651c),
    ),
    (
        f64::from_bits(0x3fe886e6037841ed),
        f64::from_bits(0x3fd88e9c2c1b9ff8),
    ),
    (
        f64::from_bits(0x3fe767dcf5534862),
        f64::from_bits(0x3fdce0a44eb17bcc),
    ),
];

/// glibc's `__powf_log2_data.poly`: `log2(1 + r) ≈ A0 r⁵ + A1 r⁴ + A2 r³ + A3 r² + A4 r`.
const LOG2_POLY: [f64; 5] = [
    f64::from_bits(0x3fd27616c9496e0b),
    f64::from_bits(0xbfd71969a075c67a),
    f64::from_bits(0x3fdec70a6ca7badd),
    f64::from_bits(0xbfe7154748bef6c8),
    f64::from_bits(0x3ff71547652ab82b),
];

/// glibc's `__exp2f_data.tab`: the bits of 2^(i/32), less `i << 47` (which [`exp2`]
/// adds back with the exponent).
const EXP2_TABLE: [u64; 32] = [
    0x3ff0000000000000,
    0x3fefd9b0d3158574,
    0x3fefb5586cf9890f,
    0x3fef9301d0125b51,
    0x3fef72b83c7d517b,
    0x3fef54873168b9aa,
    0x3fef387a6e756238,
    0x3fef1e9df51fdee1,
    0x3fef06fe0a31b715,
    0x3feef1a7373aa9cb,
    0x3feedea64c123422,
    0x3feece086061892d,
    0x3feebfdad5362a27,
    0x3feeb42b569d4f82,
    0x3feeab07dd485429,
    0x3feea47eb03a5585,
    0x3feea09e667f3bcd,
    0x3fee9f75e8ec5f74,
    0x3feea11473eb0187,
    0x3feea589994cce13,
    0x3feeace5422aa0db,
    0x3feeb737b0cdc5e5,
    0x3feec49182a3f090,
    0x3feed503b23e255d,
    0x3feee89f995ad3ad,
    0x3feeff76f2fb5e47,
    0x3fef199bdd85529c,
    0x3fef3720dcef9069,
    0x3fef5818dcfba487,
    0x3fef7c97337b9b5f,
    0x3fefa4afa2a490da,
    0x3fefd0765b6e4540,
];

/// glibc's `__exp2f_data.poly`: `2^r ≈ C0 r³ + C1 r² + C2 r + 1` for `|r| ≤ 1/64`.
const EXP2_POLY: [f64; 3] = [
    f64::from_bits(0x3fac6af84b912394),
    f64::from_bits(0x3fcebfce50fac4f3),
    f64::from_bits(0x3fe62e42ff0c52d6),
];

/// `1.5 · 2^52 / 32`: adding it rounds to a multiple of 1/32 and leaves that multiple,
/// times 32, in the low bits.
const EXP2_SHIFT: f64 = f64::from_bits(0x42e8000000000000);

/// `log2 x` in f64 as glibc's `powf` takes it, for the bits `ix` of a positive normal
/// finite f32 (for any other the value means nothing: see [`log2_of`]).
#[inline]
fn log2_inline(ix: u32) -> f64 {
    // x = 2^k z, z in [OFF, 2·OFF) exactly; the subinterval i of z picks c.
    const OFF: u32 = 0x3f33_0000;
    let tmp = ix.wrapping_sub(OFF);
    let i = ((tmp >> 19) & 15) as usize;
    let top = tmp & 0xff80_0000;
    let iz = ix.wrapping_sub(top);
    let k = (top as i32) >> 23;
    let (invc, logc) = LOG2_TABLE[i];
    let z = f64::from(f32::from_bits(iz));
    // log2 x = log1p(z/c − 1)/ln 2 + log2 c + k.
    let r = z.mul_add(invc, -1.0);
    let y0 = logc + f64::from(k);
    let a = LOG2_POLY;
    let r2 = r * r;
    let y = r.mul_add(a[0], a[1]);
    let p = r.mul_add(a[2], a[3]);
    let r4 = r2 * r2;
    let q = r.mul_add(a[4], y0);
    let q = r2.mul_add(p, q);
    r4.mul_add(y, q)
}

/// `log2 x` as [`pow_with_log2`] takes it, or NaN where `x` is not a positive normal
/// finite number (which makes every [`pow_with_log2`] of it fall back).
pub fn log2_of(x: f32) -> f64 {
    let ix = x.to_bits();
    if ix.wrapping_sub(0x0080_0000) >= 0x7f80_0000 - 0x0080_0000 {
        return f64::NAN;
    }
    log2_inline(ix)
}

/// `2^xd` rounded to f32, as glibc's `powf` takes it for `|xd| < 126`.
#[inline(always)]
pub fn exp2(xd: f64) -> f32 {
    // xd = k/32 + r, |r| ≤ 1/64; 2^xd = 2^(k/32) · 2^r.
    let kd = xd + EXP2_SHIFT;
    let ki = kd.to_bits();
    let kd = kd - EXP2_SHIFT;
    let r = xd - kd;
    let t = EXP2_TABLE[(ki % 32) as usize].wrapping_add(ki << 47);
    let s = f64::from_bits(t);
    let c = EXP2_POLY;
    let z = r.mul_add(c[0], c[1]);
    let r2 = r * r;
    let y = r.mul_add(c[2], 1.0);
    let y = r2.mul_add(z, y);
    (y * s) as f32
}

/// Whether glibc's `powf` takes [`exp2`] of `y · log2 x` as it is, that is whether
/// `|y · log2 x| < 126` (NaN is not): the bits above the mantissa's top five, without
/// the sign, against those of 126.
#[inline(always)]
pub fn in_range(ylogx: f64) -> bool {
    (ylogx.to_bits() >> 47) & 0xffff < 126f64.to_bits() >> 47
}

/// `x^y` from `log2x` ([`log2_of`] of `x`): glibc's `powf(x, y)` bit for bit where that
/// takes its main path, else `None` (the caller takes `f32::powf`).
#[inline(always)]
pub fn pow_with_log2(log2x: f64, y: f32) -> Option<f32> {
    let ylogx = f64::from(y) * log2x;
    in_range(ylogx).then(|| exp2(ylogx))
}

/// `x^y`: [`pow_with_log2`] of [`log2_of`] `x`, or `f32::powf` where that is `None`.
pub fn powf(x: f32, y: f32) -> f32 {
    pow_with_log2(log2_of(x), y).unwrap_or_else(|| x.powf(y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bases: every 4099th f32 in (0, 1], plus a few named ones; exponents: path
    /// lengths from 0 to 60 and some beyond the range.
    fn cases() -> impl Iterator<Item = (f32, f32)> {
        let named = [0.95, 0.25, 0.5, 0.9999, 1.0, 1.5, 7.0, f32::MIN_POSITIVE];
        let bases = (1..0x3f80_0000u32)
            .step_by(4099)
            .map(f32::from_bits)
            .chain(named);
        let exponents: Vec<f32> = (0..200)
            .map(|i| i as f32 * 0.3037)
            .chain([0.0, -0.0, 1e-30, -2.5, 150.0, 1e9, f32::INFINITY, f32::NAN])
            .collect();
        bases.flat_map(move |x| exponents.clone().into_iter().map(move |y| (x, y)))
    }

    /// Against the f64 power rounded to f32: within one unit in the last place.
    #[test]
    fn powf_is_within_one_ulp_of_the_f64_power() {
        for (x, y) in cases() {
            let (got, want) = (powf(x, y), f64::from(x).powf(f64::from(y)) as f32);
            if want.is_nan() {
                assert!(got.is_nan(), "{x}^{y}");
                continue;
            }
            let ulps = (got.to_bits() as i64 - want.to_bits() as i64).abs();
            assert!(ulps <= 1, "{x}^{y}: {got} against {want}");
        }
    }

    /// Against this machine's libm: glibc built with FMA returns the same bits.
    #[cfg(all(target_env = "gnu", target_feature = "fma"))]
    #[test]
    fn powf_is_glibcs_powf_bit_for_bit() {
        let mut main_path = 0;
        for (x, y) in cases() {
            assert_eq!(powf(x, y).to_bits(), x.powf(y).to_bits(), "{x}^{y}");
            main_path += usize::from(pow_with_log2(log2_of(x), y).is_some());
        }
        assert!(
            main_path > 1_000_000,
            "{main_path} cases took the main path"
        );
    }

    #[test]
    fn bases_that_are_not_positive_normal_numbers_fall_back() {
        for x in [0.0, -0.0, -0.5, 1e-40, f32::INFINITY, f32::NAN] {
            assert!(log2_of(x).is_nan(), "{x}");
            assert!(pow_with_log2(log2_of(x), 2.0).is_none(), "{x}");
        }
        assert_eq!(log2_of(1.0), 0.0);
        assert_eq!(pow_with_log2(0.0, 3.0), Some(1.0));
    }
}
