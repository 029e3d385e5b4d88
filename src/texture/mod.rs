//! Textures: a colour looked up by surface uv — solid, checker, or an image map.

mod image;

use std::sync::Arc;

pub use image::{Encoding, ImageMap, Wrap};

use crate::math::{Rgb, Vec2};

/// An image placed on a surface: texture coordinates `uv · scale + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageTexture {
    pub map: Arc<ImageMap>,
    pub scale: Vec2,
    pub offset: Vec2,
    pub wrap: Wrap,
}

impl ImageTexture {
    pub fn eval(&self, uv: Vec2) -> Rgb {
        self.map
            .bilinear(uv * self.scale + self.offset, self.wrap, self.wrap)
    }

    /// One texel's step in surface uv along u and v (for finite differences).
    pub fn texel_step(&self) -> Vec2 {
        Vec2::new(
            1.0 / (self.map.width as f32 * self.scale.x.abs()),
            1.0 / (self.map.height as f32 * self.scale.y.abs()),
        )
    }
}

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
    Image(ImageTexture),
}

impl Texture {
    /// The largest value the texture takes, per channel (for the loader's energy check).
    pub fn max_value(&self) -> Rgb {
        match self {
            Texture::Solid(c) => *c,
            Texture::Checker { a, b, .. } => a.max(*b),
            Texture::Image(image) => image.map.max_texel(),
        }
    }

    pub fn eval(&self, uv: Vec2) -> Rgb {
        match *self {
            Texture::Solid(c) => c,
            Texture::Checker { size, a, b } => {
                let cell = (uv / size).floor();
                // The parity of each cell index, in floats (see `odd`), where converting to
                // an integer and adding could overflow.
                if odd(cell.x) == odd(cell.y) { a } else { b }
            }
            Texture::Image(ref image) => image.eval(uv),
        }
    }
}

/// Whether the whole number `c` is odd: `c − 2⌊c/2⌋ = 1`, the same answer as
/// `c.rem_euclid(2.0) == 1.0` without the call to libm's `fmodf` that takes. It is exact
/// for every float: negative `c` floors downwards, so the remainder is 0 or 1; for
/// |c| ≥ 2 the subtraction is exact (Sterbenz); from 2²⁴ on every float is even and the
/// remainder is 0; infinities and NaN give NaN, so not odd.
#[inline(always)]
fn odd(c: f32) -> bool {
    c - 2.0 * (0.5 * c).floor() == 1.0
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
        // Far out the cells stay exact: 2²³ + 1 is odd, 2²⁴ and 10²¹ even (as every
        // float from 2²⁴ on), with no integer overflow on the way (a fuzzer's find).
        assert_eq!(t.eval(Vec2::new(8_388_609.0, 0.5)), Rgb::ZERO);
        assert_eq!(t.eval(Vec2::new(16_777_216.0, -0.5)), Rgb::ZERO);
        assert_eq!(t.eval(Vec2::new(1e21, 1e21)), Rgb::ONE);
        assert_eq!(t.eval(Vec2::new(-3e38, 3e38)), Rgb::ONE);
    }

    #[test]
    fn odd_cells_are_those_of_rem_euclid() {
        let mut cells: Vec<f32> = (-300..300).map(|i| i as f32).collect();
        for e in 20..128 {
            let big = 2f32.powi(e);
            cells.extend([big - 1.0, big, big + 1.0, -big - 1.0, -big, -big + 1.0]);
        }
        cells.extend([-0.0, f32::MAX, f32::MIN, f32::INFINITY, f32::NEG_INFINITY]);
        for c in cells.into_iter().chain([f32::NAN]) {
            assert_eq!(odd(c), c.rem_euclid(2.0) == 1.0, "{c}");
        }
    }
}
