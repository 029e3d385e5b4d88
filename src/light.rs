//! Light sources (SCENES.md): point lights and rectangular area lights, neither with
//! distance fall-off. An area light is sampled as n × n jittered points, each a point
//! light of 1/n² of its colour, shining only to the side its normal faces; the share of
//! them a point sees gives the penumbra (SPEC.md §2).

use crate::math::{Rgb, Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    pub color: Rgb,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaLight {
    pub center: Vec3,
    /// The two edges of the rectangle; it spans `center ± edge_u/2 ± edge_v/2`.
    pub edge_u: Vec3,
    pub edge_v: Vec3,
    /// Unit `edge_u × edge_v`: the side the light shines to.
    pub normal: Vec3,
    /// The total colour, split evenly over the samples.
    pub color: Rgb,
    /// n: the light is sampled on an n × n grid, one jittered point per cell.
    pub samples: u32,
}

impl AreaLight {
    pub fn new(center: Vec3, edge_u: Vec3, edge_v: Vec3, color: Rgb, samples: u32) -> AreaLight {
        AreaLight {
            center,
            edge_u,
            edge_v,
            normal: edge_u.cross(edge_v).normalize(),
            color,
            samples,
        }
    }

    /// The point of cell (i, j) at `jitter` ∈ [0, 1)² within the cell.
    pub fn sample_point(&self, i: u32, j: u32, jitter: Vec2) -> Vec3 {
        let n = self.samples as f32;
        let s = (i as f32 + jitter.x) / n - 0.5;
        let t = (j as f32 + jitter.y) / n - 0.5;
        self.center + s * self.edge_u + t * self.edge_v
    }

    /// The colour of one sample.
    pub fn sample_color(&self) -> Rgb {
        self.color / (self.samples * self.samples) as f32
    }

    /// Whether a sample at `x` shines on the point `p`.
    pub fn shines_on(&self, x: Vec3, p: Vec3) -> bool {
        (p - x).dot(self.normal) > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_cover_the_rectangle_cell_by_cell() {
        let l = AreaLight::new(Vec3::new(0.0, 4.0, 0.0), Vec3::X, Vec3::Z, Rgb::ONE, 4);
        assert_eq!(l.normal, -Vec3::Y, "x × z faces down");
        assert_eq!(l.sample_point(0, 0, Vec2::ZERO), Vec3::new(-0.5, 4.0, -0.5));
        assert_eq!(l.sample_point(3, 3, Vec2::ONE), Vec3::new(0.5, 4.0, 0.5));
        assert_eq!(l.sample_color() * 16.0, Rgb::ONE);
        assert!(l.shines_on(Vec3::new(0.0, 4.0, 0.0), Vec3::ZERO));
        assert!(!l.shines_on(Vec3::new(0.0, 4.0, 0.0), Vec3::new(0.0, 5.0, 0.0)));
    }
}
