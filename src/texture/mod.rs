//! Textures: a colour looked up by surface uv — solid, checker, or an image map.

mod image;

use std::sync::Arc;

pub use image::{Encoding, Footprint, ImageMap, Wrap};

use crate::math::lanes::{Lanes, V3};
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
                if checker_a::<f32>(size, uv.x, uv.y) {
                    a
                } else {
                    b
                }
            }
            Texture::Image(ref image) => image.eval(uv),
        }
    }

    /// [`Texture::eval`] at texture coordinates in lanes, for the textures that have a
    /// lane-wise form (solid and checker; an image is looked up texel by texel).
    #[inline(always)]
    pub fn eval_lanes<L: Lanes>(&self, u: L, v: L) -> Option<V3<L>> {
        match *self {
            Texture::Solid(c) => Some(V3::broadcast(c)),
            Texture::Checker { size, a, b } => Some(V3::select(
                checker_a(size, u, v),
                V3::broadcast(a),
                V3::broadcast(b),
            )),
            Texture::Image(_) => None,
        }
    }
}

/// Where a checker of cells `size` shows its colour `a`: the cell indices `⌊u/size⌋` and
/// `⌊v/size⌋` both even or both odd. The parity is taken in floats (see [`odd`]), where
/// converting to an integer and adding could overflow.
#[inline(always)]
fn checker_a<L: Lanes>(size: f32, u: L, v: L) -> L::Mask {
    let size = L::splat(size);
    let (odd_u, odd_v) = (odd((u / size).floor()), odd((v / size).floor()));
    (odd_u & odd_v) | !(odd_u | odd_v)
}

/// Whether the whole number `c` is odd: `c − 2⌊c/2⌋ = 1`, the same answer as
/// `c.rem_euclid(2.0) == 1.0` without the call to libm's `fmodf` that takes. It is exact
/// for every float: negative `c` floors downwards, so the remainder is 0 or 1; for
/// |c| ≥ 2 the subtraction is exact (Sterbenz); from 2²⁴ on every float is even and the
/// remainder is 0; infinities and NaN give NaN, so not odd.
#[inline(always)]
fn odd<L: Lanes>(c: L) -> L::Mask {
    (c - L::splat(2.0) * (L::splat(0.5) * c).floor()).eq(L::splat(1.0))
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

    /// [`Texture::eval_lanes`] gives each lane the colour [`Texture::eval`] gives.
    #[test]
    fn lanes_of_a_checker_are_its_colours() {
        let t = Texture::Checker {
            size: 0.7,
            a: Rgb::new(0.9, 0.8, 0.7),
            b: Rgb::new(0.1, 0.2, 0.3),
        };
        let mut rng = crate::math::SampleRng::new(7, 8, 9);
        let uv: Vec<Vec2> = (0..64)
            .map(|_| Vec2::new(40.0 * rng.next_f32() - 20.0, 40.0 * rng.next_f32() - 20.0))
            .chain([
                Vec2::new(0.0, -0.0),
                Vec2::new(0.7, -0.7),
                Vec2::new(1e30, -1e30),
            ])
            .collect();
        for chunk in uv.chunks(16) {
            let (mut u, mut v) = ([0.0; 16], [0.0; 16]);
            for (i, p) in chunk.iter().enumerate() {
                (u[i], v[i]) = (p.x, p.y);
            }
            let c = t
                .eval_lanes(wide::f32x16::new(u), wide::f32x16::new(v))
                .expect("a checker has lanes");
            let (r, g, b) = (c.x.to_array(), c.y.to_array(), c.z.to_array());
            for (i, p) in chunk.iter().enumerate() {
                assert_eq!(Rgb::new(r[i], g[i], b[i]), t.eval(*p), "{p}");
            }
        }
        assert!(Texture::Solid(Rgb::ONE).eval_lanes(0.0f32, 0.0).is_some());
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
