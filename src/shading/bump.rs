//! Bump mapping: the shading normal tilts by the gradient of a height field over the
//! surface (Blinn 1978, in pbrt's form): with `p' = p + h n`,
//! `∂p'/∂u ≈ ∂p/∂u + (∂h/∂u) n`, `∂p'/∂v ≈ ∂p/∂v + (∂h/∂v) n`, `n' ∝ ∂p'/∂u × ∂p'/∂v`.
//! Heights are in the units of the surface's uv (metres on planes).

use std::f32::consts::PI;

use crate::geometry::Tangents;
use crate::math::{Vec2, Vec3, luminance};
use crate::scene::model::WorldSurface;
use crate::texture::ImageTexture;

#[derive(Clone, Debug, PartialEq)]
pub enum BumpPattern {
    /// Grout grooves along the borders of square tiles of side `size`: a rounded channel
    /// `h(d) = −(width/2) cos(π d / width)` for a point `d < width/2` from the nearest
    /// border line, flat tile elsewhere (SCENES.md, scene 5).
    Grout { size: f32, width: f32 },
    /// The luminance of an image (read as data, not colour) is the height.
    HeightMap(ImageTexture),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Bump {
    pub pattern: BumpPattern,
    /// Scales the heights; 0 leaves the normal untouched.
    pub strength: f32,
}

/// Height and slope across one family of grout lines at coordinate `x`.
fn groove(x: f32, size: f32, width: f32) -> (f32, f32) {
    let f = x.rem_euclid(size);
    // Distance to the nearest border line, and its derivative along x.
    let (d, dd_dx) = if f < 0.5 * size {
        (f, 1.0)
    } else {
        (size - f, -1.0)
    };
    if d >= 0.5 * width {
        return (0.0, 0.0);
    }
    let a = PI * d / width;
    (-0.5 * width * a.cos(), 0.5 * PI * a.sin() * dd_dx)
}

impl Bump {
    /// `(∂h/∂u, ∂h/∂v)` at `uv`, before `strength`.
    pub fn gradient(&self, uv: Vec2) -> Vec2 {
        match &self.pattern {
            BumpPattern::Grout { size, width } => {
                let (hu, su) = groove(uv.x, *size, *width);
                let (hv, sv) = groove(uv.y, *size, *width);
                // Where two grooves cross, the deeper one shapes the surface.
                if hu <= hv {
                    Vec2::new(su, 0.0)
                } else {
                    Vec2::new(0.0, sv)
                }
            }
            BumpPattern::HeightMap(tex) => {
                let step = tex.texel_step();
                let h = |uv: Vec2| luminance(tex.eval(uv));
                let du = Vec2::new(step.x, 0.0);
                let dv = Vec2::new(0.0, step.y);
                Vec2::new(
                    (h(uv + du) - h(uv - du)) / (2.0 * step.x),
                    (h(uv + dv) - h(uv - dv)) / (2.0 * step.y),
                )
            }
        }
    }

    /// The bumped shading normal at `s`, on the same side as `s.normal`; `tangents`
    /// gives the surface's ∂p/∂u and ∂p/∂v, asked for only where the field is not flat.
    /// Where it is flat (or `strength` is 0) the normal is `s.normal` itself, bit for bit.
    pub fn shading_normal(&self, s: &WorldSurface, tangents: impl FnOnce() -> Tangents) -> Vec3 {
        let g = self.strength * self.gradient(s.uv);
        if g == Vec2::ZERO {
            return s.normal;
        }
        let Tangents { dpdu, dpdv } = tangents();
        let dpdu = dpdu + g.x * s.normal;
        let dpdv = dpdv + g.y * s.normal;
        let n = dpdu.cross(dpdv).normalize();
        if !n.is_finite() {
            return s.normal;
        }
        if n.dot(s.normal) < 0.0 { -n } else { n }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor_at(x: f32, z: f32) -> WorldSurface {
        WorldSurface {
            point: Vec3::new(x, 0.0, z),
            normal: Vec3::Y,
            uv: Vec2::new(x, z),
        }
    }

    const FLOOR: fn() -> Tangents = || Tangents {
        dpdu: Vec3::X,
        dpdv: Vec3::Z,
    };

    fn grout(strength: f32) -> Bump {
        Bump {
            pattern: BumpPattern::Grout {
                size: 0.5,
                width: 0.03,
            },
            strength,
        }
    }

    #[test]
    fn a_height_map_ramp_tilts_by_its_slope() {
        use crate::math::Rgb;
        use crate::texture::{ImageMap, Wrap};
        use std::sync::Arc;
        // Heights 0, 0.1, 0.2, … across 8 texels of a map spread over 8 m of floor:
        // slope 0.1 per metre along u, none along v.
        let texels = (0..8 * 4)
            .map(|i| Rgb::splat(0.1 * (i % 8) as f32))
            .collect();
        let tex = ImageTexture {
            map: Arc::new(ImageMap::new(8, 4, texels)),
            scale: Vec2::new(1.0 / 8.0, 1.0 / 4.0),
            offset: Vec2::ZERO,
            wrap: Wrap::Clamp,
        };
        let bump = Bump {
            pattern: BumpPattern::HeightMap(tex),
            strength: 2.0,
        };
        let g = bump.gradient(Vec2::new(3.5, 2.0));
        assert!((g - Vec2::new(0.1, 0.0)).length() < 1e-5, "{g}");
        // n' ∝ (−s h_u, 1, −s h_v) on the floor.
        let n = bump.shading_normal(&floor_at(3.5, 2.0), FLOOR);
        assert!(
            (n - Vec3::new(-0.2, 1.0, 0.0).normalize()).length() < 1e-5,
            "{n}"
        );
    }

    #[test]
    fn tile_centres_stay_flat() {
        assert_eq!(
            grout(0.5).shading_normal(&floor_at(0.25, 0.25), FLOOR),
            Vec3::Y
        );
        assert_eq!(
            grout(0.0).shading_normal(&floor_at(0.505, 0.25), FLOOR),
            Vec3::Y
        );
    }

    #[test]
    fn groove_walls_lean_towards_the_groove_centre() {
        // Just right of the border line x = 0.5 the floor falls towards it (−x), so the
        // wall's normal leans towards −x; left of it, towards +x.
        let right = grout(0.5).shading_normal(&floor_at(0.51, 0.25), FLOOR);
        let left = grout(0.5).shading_normal(&floor_at(0.49, 0.25), FLOOR);
        assert!(right.x < -0.1 && left.x > 0.1, "{right} {left}");
        assert!((right.length() - 1.0).abs() < 1e-6 && right.y > 0.0);
        // The steepest wall: slope strength · π/2 at the groove's edge.
        let edge = grout(0.5).shading_normal(&floor_at(0.5 + 0.0149, 0.25), FLOOR);
        let slope = -edge.x / edge.y;
        assert!(
            (slope - 0.5 * 0.5 * PI * (PI * 0.0149 / 0.03).sin()).abs() < 1e-3,
            "{slope}"
        );
    }
}
