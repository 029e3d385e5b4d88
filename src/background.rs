//! The background shader: the radiance of a ray that hits nothing.

use crate::math::{Rgb, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub enum Background {
    Constant(Rgb),
}

impl Background {
    /// Radiance arriving along `-dir` from infinitely far away.
    pub fn radiance(&self, _dir: Vec3) -> Rgb {
        match *self {
            Background::Constant(c) => c,
        }
    }
}
