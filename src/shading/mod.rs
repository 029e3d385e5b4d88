//! Shading: what a surface does with light (SPEC.md §2). The formulas live here once, as
//! plain functions of unit vectors, for both tracers: local illumination (ambient,
//! Lambert, Blinn) in this file, mirror/refraction/Fresnel/Beer in [`optics`], the
//! surface description in [`material`], normal perturbation in [`bump`].

pub mod bump;
pub mod material;
pub mod optics;

pub use material::{Material, MaterialId};

use crate::math::lanes::{LaneMask, Lanes, V3};
use crate::math::{Rgb, Vec3};

/// The ambient term `absorbed ⊗ ambient ⊗ diffuse` (SPEC.md §2), on lanes: `absorbed` is
/// what the medium the ray crossed let through (Beer's law), one in the open.
#[inline(always)]
pub fn ambient_lanes<L: Lanes>(absorbed: V3<L>, ambient: Rgb, diffuse: V3<L>) -> V3<L> {
    absorbed * V3::broadcast(ambient) * diffuse
}

/// Lambert's diffuse term `max(n·l, 0) · m_diff ⊗ s_diff`.
pub fn lambert(n: Vec3, l: Vec3, diffuse: Rgb, light: Rgb) -> Rgb {
    lambert_lanes::<f32>(n.into(), l.into(), diffuse.into(), light.into()).into()
}

/// Blinn's highlight `(n·h)^shininess · m_spec ⊗ s`, `h = (l+v)/|l+v|`, where `v` points
/// from the surface to the viewer. Zero when the light is behind the surface.
pub fn blinn(n: Vec3, l: Vec3, v: Vec3, shininess: f32, specular: Rgb, light: Rgb) -> Rgb {
    let [n, l, v, specular, light] = [n, l, v, specular, light].map(V3::from);
    blinn_lanes::<f32>(n, l, v, shininess, specular, light).into()
}

/// [`lambert`] on lanes: the formula both tracers evaluate, one lane or a packet at once.
#[inline(always)]
pub fn lambert_lanes<L: Lanes>(n: V3<L>, l: V3<L>, diffuse: V3<L>, light: V3<L>) -> V3<L> {
    diffuse.scale(n.dot(l).at_least(L::splat(0.0))) * light
}

/// [`blinn`] on lanes. `h` is `l + v` normalised, or zero where that has no length.
/// Zero where the specular colour is zero (without the power, when it is in every lane).
#[inline(always)]
pub fn blinn_lanes<L: Lanes>(
    n: V3<L>,
    l: V3<L>,
    v: V3<L>,
    shininess: L,
    specular: V3<L>,
    light: V3<L>,
) -> V3<L> {
    let zero = L::splat(0.0);
    // No highlight without a specular colour, whatever the power (even one that
    // overflowed); packets of matte surfaces only skip it.
    let matte = specular.x.eq(zero) & specular.y.eq(zero) & specular.z.eq(zero);
    if L::all(matte) {
        return V3::broadcast(Vec3::ZERO);
    }
    let sum = l + v;
    let rcp = L::splat(1.0) / sum.length();
    let unit = rcp.lt(L::splat(f32::INFINITY)) & rcp.gt(zero);
    let h = V3::select(unit, sum.scale(rcp), V3::broadcast(Vec3::ZERO));
    let highlight = specular.scale(power(n.dot(h).at_least(zero), shininess)) * light;
    V3::select(
        n.dot(l).gt(zero) & !matte,
        highlight,
        V3::broadcast(Vec3::ZERO),
    )
}

/// `x^e` for `x ∈ [0, 1]`, lane-wise: by binary exponentiation (the same steps in every
/// lane) where `e` is a whole number up to 1024, as shininess usually is — a few
/// multiplies instead of libm's `powf` — else by `powf`. Each squaring doubles the
/// relative error, so the cut-off keeps it below 2e-4 (far below what 8 bits show).
/// A result below 1.1e-19 (`TINY`) is 0: no highlight that faint is visible.
///
/// The partial products are kept at or above 2^-63 (`FLOOR`; one `max` each), which keeps
/// the arithmetic out of (very slow) subnormal numbers, and only the result is flushed to
/// 0. That gives the bits of flushing every partial product below `TINY` to 0 (a compare
/// and a blend each): for `x ≤ 1` every partial product that the result is made of is at
/// least the result (a rounded product of factors in [0, 1] is at most each factor), so
/// where one falls below `TINY` the result is below it too, and is 0 either way; where
/// none does, nothing was raised and both compute the same products. (For `x > 1` no
/// partial product is below 1.) A NaN `x` gives 0.
///
/// Inlined in lanes: a call made the shading pass spill every vector register it held
/// across the light loop (the calling convention saves none). One lane calls
/// `power_of_one`, so that the scalar tracer's light loop stays small.
#[inline(always)]
pub fn power<L: Lanes>(x: L, e: L) -> L {
    if L::WIDTH == 1 {
        return x.zip_map(e, power_of_one);
    }
    // One whole exponent in every lane (a packet on one material): its bits are read
    // once, with integer shifts, for all lanes. The multiplications are those below (a
    // lane that does not multiply keeps its product as it is).
    let mut exponents = [0.0f32; 16];
    e.store(&mut exponents);
    let e0 = exponents[0];
    if e0 == e0.floor() && (0.0..=1024.0).contains(&e0) && L::all(e.same_bits(L::splat(e0))) {
        let (mut result, mut base, mut bits) = (L::splat(1.0), raise(x), e0 as u32);
        while bits != 0 {
            if bits & 1 == 1 {
                result = raise(result * base);
            }
            base = raise(base * base);
            bits >>= 1;
        }
        return flush(result);
    }
    power_of_each(x, e)
}

/// [`power`] of lanes whose exponents differ (a packet on several materials), or are not
/// whole: out of line, as it is rare.
#[inline(never)]
fn power_of_each<L: Lanes>(x: L, e: L) -> L {
    let zero = L::splat(0.0);
    let whole = e.eq(e.floor()) & e.ge(zero) & e.le(L::splat(1024.0));
    let mut result = L::splat(1.0);
    if whole.any() {
        // The bits of e from the lowest: bit k is set where ⌊e / 2^k⌋ is odd, and each
        // quotient is half the one before, rounded down (all exact in f32).
        let mut q = L::select(whole, e, zero);
        let mut base = raise(x);
        while q.gt(zero).any() {
            let half = (q * L::splat(0.5)).floor();
            let odd = q.ne(half + half);
            result = L::select(odd, raise(result * base), result);
            base = raise(base * base);
            q = half;
        }
        result = flush(result);
    }
    if L::all(whole) {
        return result;
    }
    L::select(whole, result, x.zip_map(e, f32::powf))
}

/// A partial product of [`power`] raised to at least [`FLOOR`].
#[inline(always)]
fn raise<L: Lanes>(v: L) -> L {
    v.at_least(L::splat(FLOOR))
}

/// [`power`]'s result, 0 where below [`TINY`].
#[inline(always)]
fn flush<L: Lanes>(v: L) -> L {
    L::select(v.lt(L::splat(TINY)), L::splat(0.0), v)
}

/// Results of [`power`] below this are taken as 0.
const TINY: f32 = 1.1e-19;

/// [`power`]'s partial products are raised to at least this: 2^-63, at most [`TINY`], and
/// whose square is still a normal number (2^-126).
const FLOOR: f32 = f32::from_bits(0x2000_0000);
const _: () = assert!(FLOOR <= TINY && FLOOR * FLOOR >= f32::MIN_POSITIVE);

/// [`power`] of one lane: the same multiplications in the same order, the bits of `e`
/// read with integer shifts and branches (cheaper than the lane-wise bit tests when there
/// is one lane).
#[inline(never)]
fn power_of_one(x: f32, e: f32) -> f32 {
    if !(e == e.floor() && (0.0..=1024.0).contains(&e)) {
        return x.powf(e);
    }
    let (mut result, mut base, mut bits) = (1.0, raise(x), e as u32);
    while bits != 0 {
        if bits & 1 == 1 {
            result = raise(result * base);
        }
        base = raise(base * base);
        bits >>= 1;
    }
    flush(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambert_follows_the_cosine_and_clamps_behind() {
        let l = Vec3::new(0.0, 1.0, 1.0).normalize();
        let c = lambert(Vec3::Y, l, Rgb::ONE, Rgb::new(1.0, 0.5, 0.0));
        assert!((c - Rgb::new(1.0, 0.5, 0.0) * l.y).length() < 1e-6);
        assert_eq!(lambert(Vec3::Y, -l, Rgb::ONE, Rgb::ONE), Rgb::ZERO);
    }

    #[test]
    fn whole_powers_agree_with_powf() {
        for e in [
            0.0, 1.0, 2.0, 7.0, 50.0, 120.0, 150.0, 1000.0, 1024.0, 1025.0, 65536.0,
        ] {
            for x in [0.0, 0.1, 0.5, 0.9, 0.999, 1.0] {
                let (a, b) = (power(x, e), f32::powf(x, e));
                assert!((a - b).abs() <= 2e-4 * b + 1.1e-19, "{x}^{e}: {a} vs {b}");
            }
        }
        assert_eq!(power(0.5, 2.5), 0.5f32.powf(2.5));
        // One lane and sixteen take the same steps, so give the same bits: with
        // exponents that differ by lane, and with one exponent in every lane.
        let xs: [f32; 16] = std::array::from_fn(|i| (i as f32 / 15.0).powi(3));
        let mixed: [f32; 16] = std::array::from_fn(|i| [1.0, 40.0, 150.0, 2.5][i % 4]);
        let cases = [0.0, -0.0, 1.0, 40.0, 150.0, 1024.0, 2.5, 1025.0, f32::NAN]
            .map(|e| [e; 16])
            .into_iter()
            .chain([mixed]);
        for es in cases {
            let wide = power(wide::f32x16::new(xs), wide::f32x16::new(es)).to_array();
            for i in 0..16 {
                assert_eq!(
                    power(xs[i], es[i]).to_bits(),
                    wide[i].to_bits(),
                    "{}^{}",
                    xs[i],
                    es[i]
                );
            }
        }
    }

    /// What `power` gave when it flushed every partial product below `TINY` to 0.
    fn power_flushing_each_product(x: f32, e: u32) -> f32 {
        let flush = |v: f32| if v < TINY { 0.0 } else { v };
        let (mut result, mut base, mut bits) = (1.0f32, flush(x), e);
        while bits != 0 {
            if bits & 1 == 1 {
                result = flush(result * base);
            }
            base = flush(base * base);
            bits >>= 1;
        }
        result
    }

    #[test]
    fn raising_partial_products_gives_the_bits_of_flushing_them() {
        // Bases across [0, 1] (and just above 1, as a rounded n·h can be), dense where the
        // result crosses TINY for the large exponents; every whole exponent to 1024.
        let bases: Vec<f32> = (0..=4000)
            .map(|i| i as f32 / 4000.0)
            .chain((0..2000).map(|i| 0.95 + i as f32 * 2.5e-5))
            .chain([
                1.0 + f32::EPSILON,
                1.0 + 4.0 * f32::EPSILON,
                f32::MIN_POSITIVE,
            ])
            .collect();
        for e in 0..=1024u32 {
            for &x in &bases {
                let old = power_flushing_each_product(x, e);
                assert_eq!(power(x, e as f32).to_bits(), old.to_bits(), "{x}^{e}");
            }
            // Lane-wise, with the exponent in every lane and with lanes' exponents mixed.
            for chunk in bases.chunks(16).filter(|c| c.len() == 16) {
                let x = wide::f32x16::new(chunk.try_into().unwrap());
                let mixed: [f32; 16] = std::array::from_fn(|i| ((e + 37 * i as u32) % 1025) as f32);
                for es in [[e as f32; 16], mixed] {
                    let got = power(x, wide::f32x16::new(es)).to_array();
                    for i in 0..16 {
                        let old = power_flushing_each_product(chunk[i], es[i] as u32);
                        assert_eq!(got[i].to_bits(), old.to_bits(), "{}^{}", chunk[i], es[i]);
                    }
                }
            }
        }
    }

    #[test]
    fn blinn_peaks_at_the_mirror_configuration() {
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let v = Vec3::new(-1.0, 1.0, 0.0).normalize();
        let peak = blinn(Vec3::Y, l, v, 50.0, Rgb::ONE, Rgb::ONE);
        assert!((peak - Rgb::ONE).length() < 1e-5);
        // Viewed along the normal, h is 22.5° off it: cos(22.5°)^50 ≈ 0.019.
        let off = blinn(Vec3::Y, l, Vec3::Y, 50.0, Rgb::ONE, Rgb::ONE);
        assert!((off.x - 22.5f32.to_radians().cos().powf(50.0)).abs() < 1e-5);
        assert_eq!(blinn(Vec3::Y, -l, v, 50.0, Rgb::ONE, Rgb::ONE), Rgb::ZERO);
    }
}
