//! The ray `r(t) = o + t d` (SPEC.md §4).

use super::Vec3;

/// A ray. `dir` is unit length for rays made in world space; a ray carried into an
/// object's space keeps its unnormalised direction so that `t` is the same in both spaces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
}

impl Ray {
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Ray { origin, dir }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}
