//! Shading: what a surface does with light (SPEC.md §2). The formulas live here once, as
//! plain functions of unit vectors, for both tracers: local illumination (ambient,
//! Lambert, Blinn) in this file, mirror/refraction/Fresnel/Beer in [`optics`], the
//! surface description in [`material`], normal perturbation in [`bump`].

pub mod bump;
pub mod material;
pub mod optics;

pub use material::{Material, MaterialId};

use crate::math::{Rgb, Vec3};

/// Lambert's diffuse term `max(n·l, 0) · m_diff ⊗ s_diff`.
pub fn lambert(n: Vec3, l: Vec3, diffuse: Rgb, light: Rgb) -> Rgb {
    n.dot(l).max(0.0) * diffuse * light
}

/// Blinn's highlight `(n·h)^shininess · m_spec ⊗ s`, `h = (l+v)/|l+v|`, where `v` points
/// from the surface to the viewer. Zero when the light is behind the surface.
pub fn blinn(n: Vec3, l: Vec3, v: Vec3, shininess: f32, specular: Rgb, light: Rgb) -> Rgb {
    if n.dot(l) <= 0.0 || specular == Rgb::ZERO {
        return Rgb::ZERO;
    }
    let h = (l + v).normalize_or_zero();
    power(n.dot(h).max(0.0), shininess) * specular * light
}

/// `x^e` for `x ∈ [0, 1]`: by repeated squaring when `e` is a whole number up to 128 (as
/// shininess usually is; a few multiplies instead of libm's `powf`), else by `powf`.
/// Each squaring doubles the relative error, so the cut-off keeps it below 1e-5.
fn power(x: f32, e: f32) -> f32 {
    if e == e.trunc() && (0.0..=128.0).contains(&e) {
        x.powi(e as i32)
    } else {
        x.powf(e)
    }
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
            0.0, 1.0, 2.0, 7.0, 50.0, 120.0, 128.0, 129.0, 1000.0, 65536.0,
        ] {
            for x in [0.0, 0.1, 0.5, 0.9, 0.999, 1.0] {
                let (a, b) = (power(x, e), f32::powf(x, e));
                assert!((a - b).abs() <= 1e-5 * b.max(1e-30), "{x}^{e}: {a} vs {b}");
            }
        }
        assert_eq!(power(0.5, 2.5), 0.5f32.powf(2.5));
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
