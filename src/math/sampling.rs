//! Warping uniform random points into the shapes the effects sample: the lens disc
//! (depth of field), the Phong lobe (glossy reflection), and the frame around a vector.

use std::f32::consts::PI;

use super::{Vec2, Vec3};

/// Shirley and Chiu's concentric map of the unit square onto the unit disc: uniform,
/// and continuous, so jittered points stay stratified.
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let a = 2.0 * u - Vec2::ONE;
    if a == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let (r, theta) = if a.x.abs() > a.y.abs() {
        (a.x, 0.25 * PI * (a.y / a.x))
    } else {
        (a.y, 0.5 * PI - 0.25 * PI * (a.x / a.y))
    };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// Two unit vectors that make `n` (unit) a right-handed orthonormal frame (t, b, n)
/// (Duff et al. 2017, branchless and continuous but for the sign of n.z).
pub fn orthonormal_basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// A direction from the Phong lobe `cos^exponent` about the unit vector `axis`:
/// `cos θ = u₁^(1/(exponent+1))`, `φ = 2π u₂`.
pub fn phong_lobe(axis: Vec3, exponent: f32, u: Vec2) -> Vec3 {
    let cos_theta = u.x.powf(1.0 / (exponent + 1.0));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    let (t, b) = orthonormal_basis(axis);
    (sin_theta * phi.cos()) * t + (sin_theta * phi.sin()) * b + cos_theta * axis
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concentric_disk_stays_inside_and_reaches_the_rim() {
        for i in 0..=10 {
            for j in 0..=10 {
                let p = concentric_disk(Vec2::new(i as f32 / 10.0, j as f32 / 10.0));
                assert!(p.length() <= 1.0 + 1e-6);
            }
        }
        assert!((concentric_disk(Vec2::new(1.0, 0.5)) - Vec2::X).length() < 1e-6);
        assert_eq!(concentric_disk(Vec2::splat(0.5)), Vec2::ZERO);
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
        ] {
            let (t, b) = orthonormal_basis(n);
            for (x, y) in [(t, b), (t, n), (b, n)] {
                assert!(x.dot(y).abs() < 1e-6);
            }
            assert!((t.length() - 1.0).abs() < 1e-6 && (b.length() - 1.0).abs() < 1e-6);
            assert!((t.cross(b) - n).length() < 1e-5);
        }
    }

    #[test]
    fn phong_lobe_narrows_with_the_exponent() {
        let axis = Vec3::new(0.0, 0.6, 0.8);
        let mean_cos = |e: f32| {
            let mut sum = 0.0;
            for i in 0..64 {
                for j in 0..8 {
                    let u = Vec2::new((i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 8.0);
                    sum += phong_lobe(axis, e, u).dot(axis);
                }
            }
            sum / 512.0
        };
        // E[cos θ] = (e+1)/(e+2) for this lobe.
        for e in [1.0f32, 10.0, 100.0] {
            assert!(
                (mean_cos(e) - (e + 1.0) / (e + 2.0)).abs() < 2e-3,
                "exponent {e}"
            );
        }
    }
}
