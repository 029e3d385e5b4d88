//! Directions ↔ image coordinates on the sphere of directions: the lat-long
//! (equirectangular) mapping, used by sphere uv and environment maps, and Debevec's
//! angular map ("light probe"). Image coordinates are (u, v) in [0, 1]², v down.
//!
//! Conventions: the image centre is the direction −z (where a default camera looks);
//! lat-long u grows from −z towards +x (u = 0.75) and wraps at +z (u = 0 and 1), v runs
//! from +y (v = 0) to −y (v = 1). The angular map's centre is −z, its radius grows
//! linearly with the angle from −z, and its rim is +z.
//!
//! Directions to coordinates take angles, by [`atan2`]: one function on lanes
//! ([`Lanes`]), so that both tracers get the same bits and the packet tracer finds the
//! coordinates of a packet's directions (its misses into a probe, say) at once, where
//! libm's `atan2f` and `acosf` took one call per direction.

use std::f32::consts::{FRAC_PI_2, PI};

use super::lanes::{Lanes, V3};
use super::{Vec2, Vec3};

/// The angle of the point `(x, y)` from the positive x axis, in `[−π, π]`, as `atan2`
/// defines it (signed zeros, infinities and NaN included), lane-wise: the ratio of the
/// smaller to the larger of `|x|` and `|y|`, whose arc tangent a degree-17 odd polynomial
/// gives (the minimax coefficients of SLEEF's `atan2kf`, within 3.5 ulp), then the
/// octant's. Only IEEE operations, no fused multiply-adds, so every width gives the same
/// bits (a test bounds the error against f64 at 3 ulp).
#[inline(always)]
pub fn atan2<L: Lanes>(y: L, x: L) -> L {
    let zero = L::splat(0.0);
    let (ax, ay) = (x.abs(), y.abs());
    // atan(ay/ax), or π/2 − atan(ax/ay) above the diagonal: the ratio is in [0, 1].
    let steep = ay.gt(ax);
    let (near, far) = (L::select(steep, ax, ay), L::select(steep, ay, ax));
    let infinite = L::splat(f32::INFINITY);
    // 0/0 (the origin) is 0, ∞/∞ (both infinite) the diagonal's 1; a NaN stays NaN.
    let s = near / far;
    let s = L::select(near.eq(zero) & far.eq(zero), zero, s);
    let s = L::select(near.eq(infinite) & far.eq(infinite), L::splat(1.0), s);
    // p(t) by Estrin's scheme, in pairs of terms, which keeps a lane's chain of
    // dependent operations short: a single ray (the reference tracer) waits on it.
    let t = s * s;
    let (t2, c) = (t * t, |i: usize| L::splat(ATAN_POLY[i]));
    let pair = |i: usize| c(i) * t + c(i + 1);
    let u = (pair(0) * t2 + pair(2)) * (t2 * t2) + (pair(4) * t2 + pair(6));
    let a = s + s * (t * u);
    let a = L::select(steep, L::splat(FRAC_PI_2) - a, a);
    // The left half-plane, −0 included, reflects; then the sign of y.
    let a = L::select(x.signum().lt(zero), L::splat(PI) - a, a);
    L::select(y.signum().lt(zero), -a, a)
}

/// `atan(s) ≈ s + s·t·p(t)`, `t = s²`, on `[0, 1]`: `p`'s coefficients, highest first.
const ATAN_POLY: [f32; 8] = [
    0.002_823_639,
    -0.015_956_903,
    0.042_504_99,
    -0.074_890_09,
    0.106_347_93,
    -0.142_027_36,
    0.199_926_96,
    -0.333_331_02,
];

/// Lat-long (u, v) of the unit direction `d`.
pub fn latlong_from_direction(d: Vec3) -> Vec2 {
    let (u, v) = latlong_from_directions::<f32>(V3::from(d));
    Vec2::new(u, v)
}

/// The longitude coordinate of a globe seen from outside, of a point in direction
/// (`x`, ·, `z`) from its axis (the y axis; any length): ½ at −z, growing towards −x
/// (counter-clockwise seen from above, so images are not mirrored), once around. It is
/// the u of [`latlong_from_direction`] (made for looking out from inside) reversed, bit
/// for bit `1 − u`.
pub fn globe_u(x: f32, z: f32) -> f32 {
    1.0 - (0.5 + atan2(x, -z) / (2.0 * PI))
}

/// [`latlong_from_direction`] of each lane: `u = ½ + atan2(x, −z)/2π`, `v` the angle
/// from +y over π (`acos y` for a unit direction, taken as the arc tangent of the
/// distance from the y axis over y, which holds at the poles and for any length).
#[inline(always)]
pub fn latlong_from_directions<L: Lanes>(d: V3<L>) -> (L, L) {
    let u = L::splat(0.5) + atan2(d.x, -d.z) / L::splat(2.0 * PI);
    let from_axis = (d.x * d.x + d.z * d.z).sqrt();
    (u, atan2(from_axis, d.y) / L::splat(PI))
}

/// The unit direction at lat-long (u, v).
pub fn direction_from_latlong(uv: Vec2) -> Vec3 {
    let phi = 2.0 * PI * (uv.x - 0.5);
    let theta = PI * uv.y;
    let (s, c) = theta.sin_cos();
    Vec3::new(s * phi.sin(), c, -s * phi.cos())
}

/// Angular-map (u, v) of the unit direction `d`: with `r = acos(−d_z) / (π √(d_x² + d_y²))`,
/// `(u, v) = (½ + ½ d_x r, ½ − ½ d_y r)`. Straight back (+z, the rim) maps to (½, 1).
pub fn angular_from_direction(d: Vec3) -> Vec2 {
    let (u, v) = angular_from_directions::<f32>(V3::from(d));
    Vec2::new(u, v)
}

/// [`angular_from_direction`] of each lane, the angle from −z (`acos(−d_z)` for a unit
/// direction) taken as the arc tangent of the distance from the z axis over `−d_z`. On
/// the axis (no distance from it) the centre, or the rim's (½, 1) behind.
#[inline(always)]
pub fn angular_from_directions<L: Lanes>(d: V3<L>) -> (L, L) {
    let (zero, half) = (L::splat(0.0), L::splat(0.5));
    let planar = (d.x * d.x + d.y * d.y).sqrt();
    let r = atan2(planar, -d.z) / (L::splat(PI) * planar);
    let (u, v) = (half + half * d.x * r, half - half * d.y * r);
    let on_axis = planar.eq(zero);
    let behind = on_axis & !d.z.le(zero);
    (
        L::select(on_axis, half, u),
        L::select(behind, L::splat(1.0), L::select(on_axis, half, v)),
    )
}

/// The unit direction at angular-map (u, v); points outside the disc are clamped to
/// its rim.
pub fn direction_from_angular(uv: Vec2) -> Vec3 {
    let a = Vec2::new(2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y);
    let radius = a.length().min(1.0);
    if radius == 0.0 {
        return -Vec3::Z;
    }
    let angle = PI * radius; // from −z
    let (s, c) = angle.sin_cos();
    let dir2 = a / a.length();
    Vec3::new(s * dir2.x, s * dir2.y, -c)
}

#[cfg(test)]
mod tests {
    use super::*;

    const AXES: [(Vec3, [f32; 2], [f32; 2]); 5] = [
        // (direction, lat-long uv, angular uv)
        (Vec3::NEG_Z, [0.5, 0.5], [0.5, 0.5]),
        (Vec3::X, [0.75, 0.5], [0.75, 0.5]),
        (Vec3::NEG_X, [0.25, 0.5], [0.25, 0.5]),
        (Vec3::Y, [0.5, 0.0], [0.5, 0.25]),
        (Vec3::NEG_Y, [0.5, 1.0], [0.5, 0.75]),
    ];

    #[test]
    fn the_axes_land_where_the_conventions_say() {
        for (d, ll, ang) in AXES {
            let got = latlong_from_direction(d);
            // At the poles every u is the same point; only v is defined.
            let pole = d.y.abs() == 1.0;
            let err = if pole {
                (got.y - ll[1]).abs()
            } else {
                (got - Vec2::from(ll)).length()
            };
            assert!(err < 1e-6, "lat-long {d}: {got}");
            let got = angular_from_direction(d);
            assert!(
                (got - Vec2::from(ang)).length() < 1e-6,
                "angular {d}: {got}"
            );
        }
        // +z: the lat-long seam (u = 0 or 1) and the angular rim.
        let seam = latlong_from_direction(Vec3::Z);
        assert!((seam.x.fract() - 0.0).abs() < 1e-6 || (seam.x - 1.0).abs() < 1e-6);
        assert_eq!(seam.y, 0.5);
        assert_eq!(angular_from_direction(Vec3::Z), Vec2::new(0.5, 1.0));
    }

    /// Within 3 ulp of the exact angle (from f64; 2.26 at the worst when written) for
    /// points all round the origin, at every scale and near the axes and diagonals;
    /// `atan2`'s special values exactly; and the same bits in every lane of a packet as
    /// alone, NaNs included.
    #[test]
    fn atan2_is_within_3_ulp_with_its_special_values() {
        use wide::f32x16;
        let ulp = |x: f32| f32::from_bits(x.abs().to_bits() + 1) - x.abs();
        let mut points = Vec::new();
        for i in 0..20_000 {
            let angle = (i as f64 / 20_000.0 - 0.5) * 2.0 * std::f64::consts::PI;
            let scale = [1.0, 1e-30, 3e20, 0.731][i % 4];
            points.push(((angle.sin() * scale) as f32, (angle.cos() * scale) as f32));
        }
        for k in 1..200 {
            let tiny = k as f32 * 1e-6;
            for (y, x) in [
                (tiny, 1.0),
                (1.0, tiny),
                (1.0, 1.0 + tiny),
                (1.0 + tiny, 1.0),
            ] {
                points.extend([(y, x), (-y, x), (y, -x), (-y, -x)]);
            }
        }
        for &(y, x) in &points {
            let got = atan2(y, x);
            let exact = f64::from(y).atan2(f64::from(x));
            let err = (f64::from(got) - exact).abs() / f64::from(ulp(exact as f32));
            assert!(
                err <= 3.0,
                "atan2({y}, {x}) = {got}, exactly {exact}: {err} ulp"
            );
        }
        let inf = f32::INFINITY;
        let special = [
            ((0.0, 0.0), 0.0),
            ((-0.0, 0.0), -0.0),
            ((0.0, -0.0), PI),
            ((-0.0, -0.0), -PI),
            ((2.0, 0.0), FRAC_PI_2),
            ((-2.0, -0.0), -FRAC_PI_2),
            ((0.0, -3.0), PI),
            ((-0.0, -3.0), -PI),
            ((1.0, inf), 0.0),
            ((1.0, -inf), PI),
            ((-inf, 5.0), -FRAC_PI_2),
        ];
        for ((y, x), want) in special {
            assert_eq!(atan2(y, x).to_bits(), want.to_bits(), "atan2({y}, {x})");
        }
        // Both infinite: the diagonals, as the finite ones (the polynomial's value at 1).
        for (y, x) in [(inf, inf), (-inf, inf), (inf, -inf), (-inf, -inf)] {
            assert_eq!(
                atan2(y, x).to_bits(),
                atan2(y.signum(), x.signum()).to_bits()
            );
        }
        for (y, x) in [
            (f32::NAN, 1.0),
            (1.0, f32::NAN),
            (inf, f32::NAN),
            (f32::NAN, 0.0),
        ] {
            assert!(atan2(y, x).is_nan(), "atan2({y}, {x})");
        }
        // In lanes as alone: every seventh packet of the points above, and every pair of
        // special values (NaNs of either sign among them), 64 pairs in four packets.
        let specials = [0.0, -0.0, 1.0, -3.0, inf, -inf, f32::NAN, -f32::NAN];
        let pairs: Vec<(f32, f32)> = specials
            .iter()
            .flat_map(|&y| specials.iter().map(move |&x| (y, x)))
            .collect();
        let packets = points
            .chunks_exact(16)
            .step_by(7)
            .chain(pairs.chunks_exact(16));
        for chunk in packets {
            let (y, x): (Vec<f32>, Vec<f32>) = chunk.iter().copied().unzip();
            let lanes = atan2(f32x16::load(&y), f32x16::load(&x)).to_array();
            for ((&y, &x), got) in y.iter().zip(&x).zip(lanes) {
                assert_eq!(got.to_bits(), atan2(y, x).to_bits(), "atan2({y}, {x})");
            }
        }
    }

    #[test]
    fn round_trips_are_the_identity() {
        let mut worst = 0.0f32;
        for i in 0..40 {
            for j in 0..20 {
                // Directions over the whole sphere except the exact poles and +z.
                let phi = 2.0 * PI * (i as f32 + 0.37) / 40.0;
                let theta = PI * (j as f32 + 0.5) / 20.0;
                let d = Vec3::new(
                    theta.sin() * phi.sin(),
                    theta.cos(),
                    -theta.sin() * phi.cos(),
                );
                let back = direction_from_latlong(latlong_from_direction(d));
                worst = worst.max((back - d).length());
                let back = direction_from_angular(angular_from_direction(d));
                worst = worst.max((back - d).length());
            }
        }
        assert!(worst < 1e-5, "worst round-trip error {worst}");
    }
}
