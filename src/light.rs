//! Light sources: point lights without distance fall-off (SCENES.md).

use crate::math::{Rgb, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    pub color: Rgb,
}
