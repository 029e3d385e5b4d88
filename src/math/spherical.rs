//! Directions ↔ image coordinates on the sphere of directions: the lat-long
//! (equirectangular) mapping, used by sphere uv and environment maps, and Debevec's
//! angular map ("light probe"). Image coordinates are (u, v) in [0, 1]², v down.
//!
//! Conventions: the image centre is the direction −z (where a default camera looks);
//! lat-long u grows from −z towards +x (u = 0.75) and wraps at +z (u = 0 and 1), v runs
//! from +y (v = 0) to −y (v = 1). The angular map's centre is −z, its radius grows
//! linearly with the angle from −z, and its rim is +z.

use std::f32::consts::PI;

use super::{Vec2, Vec3};

/// Lat-long (u, v) of the unit direction `d`.
pub fn latlong_from_direction(d: Vec3) -> Vec2 {
    Vec2::new(
        0.5 + d.x.atan2(-d.z) / (2.0 * PI),
        d.y.clamp(-1.0, 1.0).acos() / PI,
    )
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
    let planar = (d.x * d.x + d.y * d.y).sqrt();
    if planar == 0.0 {
        return if d.z <= 0.0 {
            Vec2::splat(0.5)
        } else {
            Vec2::new(0.5, 1.0)
        };
    }
    let r = (-d.z).clamp(-1.0, 1.0).acos() / (PI * planar);
    Vec2::new(0.5 + 0.5 * d.x * r, 0.5 - 0.5 * d.y * r)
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
