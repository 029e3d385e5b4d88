//! Textures: a colour looked up by surface uv.

use crate::math::{Rgb, Vec2};

#[derive(Clone, Debug, PartialEq)]
pub enum Texture {
    Solid(Rgb),
    /// SCENES.md's checker: colour `a` where ⌊u/size⌋ + ⌊v/size⌋ is even, else `b`. On the
    /// floor plane uv = (x, z) in metres.
    Checker {
        size: f32,
        a: Rgb,
        b: Rgb,
    },
}

impl Texture {
    pub fn eval(&self, uv: Vec2) -> Rgb {
        match *self {
            Texture::Solid(c) => c,
            Texture::Checker { size, a, b } => {
                let cell = (uv / size).floor();
                // rem_euclid keeps the parity right for negative cells.
                if (cell.x as i64 + cell.y as i64).rem_euclid(2) == 0 {
                    a
                } else {
                    b
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checker_alternates_across_the_origin() {
        let t = Texture::Checker {
            size: 1.0,
            a: Rgb::ONE,
            b: Rgb::ZERO,
        };
        assert_eq!(t.eval(Vec2::new(0.5, 0.5)), Rgb::ONE);
        assert_eq!(t.eval(Vec2::new(1.5, 0.5)), Rgb::ZERO);
        assert_eq!(t.eval(Vec2::new(-0.5, 0.5)), Rgb::ZERO);
        assert_eq!(t.eval(Vec2::new(-0.5, -0.5)), Rgb::ONE);
        assert_eq!(t.eval(Vec2::new(-1.5, 0.5)), Rgb::ONE);
    }
}
