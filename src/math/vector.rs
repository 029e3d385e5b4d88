//! The scalar 3-vector types raypack can be built over — the modern form of the thesis's
//! experiment (SPEC.md §6), whose vector library was built with its loops rolled,
//! unrolled by the compiler, or unrolled by hand. A cargo feature picks which one is
//! [`crate::math::Vec3`], so the whole tracer — camera, intersection, shading, textures,
//! backgrounds — runs over it:
//!
//! - [`Looped`] (feature `vector-looped`): every operation a loop over the coordinates,
//!   taken as an array;
//! - [`V3`] of one lane (feature `vector-unrolled`): every operation written out by hand,
//!   coordinate by coordinate — the type whose wide-lane form holds SIMD packets;
//! - `glam::Vec3` (the default): glam's vector, whose operations glam writes out per
//!   coordinate too (LLVM may vectorise either).
//!
//! All three compute glam's formulas in glam's order, so they give the same bits and the
//! same images. Matrices stay glam's in every build ([`crate::math::Transform`] converts
//! at its boundary). [`Vector`] is the smaller interface the intersection kernels are
//! written against, for one-lane vectors and for packets alike.

use std::fmt;
use std::iter::Sum;
use std::ops::{
    Add, AddAssign, Div, DivAssign, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign,
};

use super::Vec3;
use super::lanes::{Lanes, Rays, V3};
use super::ray::Ray;

/// A 3-vector of lanes `L`.
pub trait Vector<L: Lanes>: Copy + Add<Output = Self> + Sub<Output = Self> {
    fn new(x: L, y: L, z: L) -> Self;
    fn x(self) -> L;
    fn y(self) -> L;
    fn z(self) -> L;
    /// `x·x' + y·y' + z·z'`, summed left to right.
    fn dot(self, o: Self) -> L;
    /// In glam's order of operations: `x = y·z' − y'·z`, and so on.
    fn cross(self, o: Self) -> Self;
    fn length_squared(self) -> L {
        self.dot(self)
    }
}

impl<L: Lanes> Vector<L> for V3<L> {
    #[inline(always)]
    fn new(x: L, y: L, z: L) -> V3<L> {
        V3 { x, y, z }
    }
    #[inline(always)]
    fn x(self) -> L {
        self.x
    }
    #[inline(always)]
    fn y(self) -> L {
        self.y
    }
    #[inline(always)]
    fn z(self) -> L {
        self.z
    }
    #[inline(always)]
    fn dot(self, o: V3<L>) -> L {
        V3::dot(self, o)
    }
    #[inline(always)]
    fn cross(self, o: V3<L>) -> V3<L> {
        V3::cross(self, o)
    }
}

/// A 3-vector whose every operation is a loop over its coordinates, taken as an array.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Looped<L> {
    pub x: L,
    pub y: L,
    pub z: L,
}

// Index loops on purpose: this is the loop-written variant of the experiment.
#[allow(clippy::needless_range_loop)]
impl<L: Lanes> Looped<L> {
    #[inline(always)]
    pub fn new(x: L, y: L, z: L) -> Looped<L> {
        Looped { x, y, z }
    }

    #[inline(always)]
    fn coords(self) -> [L; 3] {
        [self.x, self.y, self.z]
    }

    #[inline(always)]
    fn from_coords([x, y, z]: [L; 3]) -> Looped<L> {
        Looped { x, y, z }
    }

    /// `f` of every coordinate.
    #[inline(always)]
    fn map(self, f: impl Fn(L) -> L) -> Looped<L> {
        let mut c = self.coords();
        for i in 0..3 {
            c[i] = f(c[i]);
        }
        Looped::from_coords(c)
    }

    /// `f` of every pair of coordinates.
    #[inline(always)]
    fn zip(self, o: Looped<L>, f: impl Fn(L, L) -> L) -> Looped<L> {
        let (mut c, d) = (self.coords(), o.coords());
        for i in 0..3 {
            c[i] = f(c[i], d[i]);
        }
        Looped::from_coords(c)
    }

    /// `f(f(x, y), z)`.
    #[inline(always)]
    fn reduce(self, f: impl Fn(L, L) -> L) -> L {
        let c = self.coords();
        let mut r = c[0];
        for i in 1..3 {
            r = f(r, c[i]);
        }
        r
    }

    /// `x·x' + y·y' + z·z'`, summed left to right.
    #[inline(always)]
    pub fn dot(self, o: Looped<L>) -> L {
        self.zip(o, |a, b| a * b).reduce(|a, b| a + b)
    }

    /// In glam's order of operations: `x = y·z' − y'·z`, and so on.
    #[inline(always)]
    pub fn cross(self, o: Looped<L>) -> Looped<L> {
        let (a, b) = (self.coords(), o.coords());
        let mut c = a;
        for i in 0..3 {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            c[i] = a[j] * b[k] - b[j] * a[k];
        }
        Looped::from_coords(c)
    }

    #[inline(always)]
    pub fn length_squared(self) -> L {
        self.dot(self)
    }

    #[inline(always)]
    pub fn length(self) -> L {
        self.dot(self).sqrt()
    }
}

impl<L: Lanes> Add for Looped<L> {
    type Output = Looped<L>;
    #[inline(always)]
    fn add(self, o: Looped<L>) -> Looped<L> {
        self.zip(o, |a, b| a + b)
    }
}

impl<L: Lanes> Sub for Looped<L> {
    type Output = Looped<L>;
    #[inline(always)]
    fn sub(self, o: Looped<L>) -> Looped<L> {
        self.zip(o, |a, b| a - b)
    }
}

/// Coordinate by coordinate (colours).
impl<L: Lanes> Mul for Looped<L> {
    type Output = Looped<L>;
    #[inline(always)]
    fn mul(self, o: Looped<L>) -> Looped<L> {
        self.zip(o, |a, b| a * b)
    }
}

impl<L: Lanes> Vector<L> for Looped<L> {
    #[inline(always)]
    fn new(x: L, y: L, z: L) -> Looped<L> {
        Looped { x, y, z }
    }
    #[inline(always)]
    fn x(self) -> L {
        self.x
    }
    #[inline(always)]
    fn y(self) -> L {
        self.y
    }
    #[inline(always)]
    fn z(self) -> L {
        self.z
    }
    #[inline(always)]
    fn dot(self, o: Looped<L>) -> L {
        Looped::dot(self, o)
    }
    #[inline(always)]
    fn cross(self, o: Looped<L>) -> Looped<L> {
        Looped::cross(self, o)
    }
}

/// The hand-unrolled counterparts of [`Looped`]'s coordinate loops, for [`V3`] of one
/// lane: what `scalar_vector!` builds the rest of the vector API from.
impl V3<f32> {
    /// `f` of every coordinate.
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> V3<f32> {
        V3::new(f(self.x), f(self.y), f(self.z))
    }

    /// `f` of every pair of coordinates.
    #[inline(always)]
    fn zip(self, o: V3<f32>, f: impl Fn(f32, f32) -> f32) -> V3<f32> {
        V3::new(f(self.x, o.x), f(self.y, o.y), f(self.z, o.z))
    }

    /// `f(f(x, y), z)`.
    #[inline(always)]
    fn reduce(self, f: impl Fn(f32, f32) -> f32) -> f32 {
        f(f(self.x, self.y), self.z)
    }
}

/// The rest of glam's `Vec3` API that raypack uses, for a one-lane vector type that has
/// `new`, `dot`, `length` and the coordinate helpers `map`, `zip` and `reduce`: every
/// formula as glam writes it, so that each type gives glam's bits; the types differ only
/// in how they visit the coordinates (a loop, or written out).
macro_rules! scalar_vector {
    ($t:ty) => {
        impl $t {
            pub const ZERO: $t = <$t>::splat(0.0);
            pub const ONE: $t = <$t>::splat(1.0);
            pub const X: $t = <$t>::from_array([1.0, 0.0, 0.0]);
            pub const Y: $t = <$t>::from_array([0.0, 1.0, 0.0]);
            pub const Z: $t = <$t>::from_array([0.0, 0.0, 1.0]);
            pub const NEG_X: $t = <$t>::from_array([-1.0, 0.0, 0.0]);
            pub const NEG_Y: $t = <$t>::from_array([0.0, -1.0, 0.0]);
            pub const NEG_Z: $t = <$t>::from_array([0.0, 0.0, -1.0]);

            #[inline(always)]
            pub const fn splat(v: f32) -> $t {
                <$t>::from_array([v; 3])
            }
            #[inline(always)]
            pub const fn from_array([x, y, z]: [f32; 3]) -> $t {
                Self { x, y, z }
            }
            #[inline(always)]
            pub fn to_array(self) -> [f32; 3] {
                [self.x, self.y, self.z]
            }
            #[inline(always)]
            pub fn extend(self, w: f32) -> glam::Vec4 {
                glam::Vec4::new(self.x, self.y, self.z, w)
            }
            #[inline(always)]
            pub fn normalize(self) -> $t {
                self * (1.0 / self.length())
            }
            #[inline(always)]
            pub fn normalize_or_zero(self) -> $t {
                let rcp = 1.0 / self.length();
                if rcp.is_finite() && rcp > 0.0 {
                    self * rcp
                } else {
                    <$t>::ZERO
                }
            }
            #[inline(always)]
            pub fn max_element(self) -> f32 {
                self.reduce(|a, b| if a > b { a } else { b })
            }
            #[inline(always)]
            pub fn min_element(self) -> f32 {
                self.reduce(|a, b| if a < b { a } else { b })
            }
            #[inline(always)]
            pub fn element_sum(self) -> f32 {
                self.reduce(|a, b| a + b)
            }
            #[inline(always)]
            pub fn max(self, o: $t) -> $t {
                self.zip(o, |a, b| if a > b { a } else { b })
            }
            #[inline(always)]
            pub fn min(self, o: $t) -> $t {
                self.zip(o, |a, b| if a < b { a } else { b })
            }
            #[inline(always)]
            pub fn clamp(self, min: $t, max: $t) -> $t {
                self.max(min).min(max)
            }
            #[inline(always)]
            pub fn lerp(self, o: $t, s: f32) -> $t {
                self * (1.0 - s) + o * s
            }
            #[inline(always)]
            pub fn abs(self) -> $t {
                self.map(f32::abs)
            }
            #[inline(always)]
            pub fn floor(self) -> $t {
                self.map(f32::floor)
            }
            #[inline(always)]
            pub fn signum(self) -> $t {
                self.map(f32::signum)
            }
            #[inline(always)]
            pub fn exp(self) -> $t {
                self.map(f32::exp)
            }
            #[inline(always)]
            pub fn powf(self, n: f32) -> $t {
                self.map(|a| a.powf(n))
            }
            #[inline(always)]
            pub fn recip(self) -> $t {
                self.map(|a| 1.0 / a)
            }
            #[inline(always)]
            pub fn is_finite(self) -> bool {
                self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
            }
            #[inline(always)]
            pub fn is_nan(self) -> bool {
                self.x.is_nan() || self.y.is_nan() || self.z.is_nan()
            }
        }

        impl Mul<f32> for $t {
            type Output = $t;
            #[inline(always)]
            fn mul(self, s: f32) -> $t {
                self.map(|a| a * s)
            }
        }
        impl Mul<$t> for f32 {
            type Output = $t;
            #[inline(always)]
            fn mul(self, v: $t) -> $t {
                v.map(|a| self * a)
            }
        }
        impl Add<f32> for $t {
            type Output = $t;
            #[inline(always)]
            fn add(self, s: f32) -> $t {
                self.map(|a| a + s)
            }
        }
        impl Add<$t> for f32 {
            type Output = $t;
            #[inline(always)]
            fn add(self, v: $t) -> $t {
                v.map(|a| self + a)
            }
        }
        impl Sub<f32> for $t {
            type Output = $t;
            #[inline(always)]
            fn sub(self, s: f32) -> $t {
                self.map(|a| a - s)
            }
        }
        impl Sub<$t> for f32 {
            type Output = $t;
            #[inline(always)]
            fn sub(self, v: $t) -> $t {
                v.map(|a| self - a)
            }
        }
        impl Div<f32> for $t {
            type Output = $t;
            #[inline(always)]
            fn div(self, s: f32) -> $t {
                self.map(|a| a / s)
            }
        }
        impl Div for $t {
            type Output = $t;
            #[inline(always)]
            fn div(self, o: $t) -> $t {
                self.zip(o, |a, b| a / b)
            }
        }
        impl Div<$t> for f32 {
            type Output = $t;
            #[inline(always)]
            fn div(self, v: $t) -> $t {
                v.map(|a| self / a)
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline(always)]
            fn neg(self) -> $t {
                self.map(|a| -a)
            }
        }
        impl AddAssign for $t {
            #[inline(always)]
            fn add_assign(&mut self, o: $t) {
                *self = *self + o;
            }
        }
        impl SubAssign for $t {
            #[inline(always)]
            fn sub_assign(&mut self, o: $t) {
                *self = *self - o;
            }
        }
        impl MulAssign for $t {
            #[inline(always)]
            fn mul_assign(&mut self, o: $t) {
                *self = *self * o;
            }
        }
        impl MulAssign<f32> for $t {
            #[inline(always)]
            fn mul_assign(&mut self, s: f32) {
                *self = *self * s;
            }
        }
        impl DivAssign<f32> for $t {
            #[inline(always)]
            fn div_assign(&mut self, s: f32) {
                *self = *self / s;
            }
        }
        impl Index<usize> for $t {
            type Output = f32;
            #[inline(always)]
            fn index(&self, i: usize) -> &f32 {
                match i {
                    0 => &self.x,
                    1 => &self.y,
                    2 => &self.z,
                    _ => panic!("index out of bounds"),
                }
            }
        }
        impl IndexMut<usize> for $t {
            #[inline(always)]
            fn index_mut(&mut self, i: usize) -> &mut f32 {
                match i {
                    0 => &mut self.x,
                    1 => &mut self.y,
                    2 => &mut self.z,
                    _ => panic!("index out of bounds"),
                }
            }
        }
        impl Sum for $t {
            fn sum<I: Iterator<Item = $t>>(iter: I) -> $t {
                iter.fold(<$t>::ZERO, |a, b| a + b)
            }
        }
        impl<'a> Sum<&'a $t> for $t {
            fn sum<I: Iterator<Item = &'a $t>>(iter: I) -> $t {
                iter.fold(<$t>::ZERO, |a, b| a + *b)
            }
        }
        impl From<[f32; 3]> for $t {
            #[inline(always)]
            fn from(a: [f32; 3]) -> $t {
                <$t>::from_array(a)
            }
        }
        impl From<$t> for [f32; 3] {
            #[inline(always)]
            fn from(v: $t) -> [f32; 3] {
                v.to_array()
            }
        }
        /// As glam prints its vectors: `[x, y, z]`, each with the format's precision.
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
                match f.precision() {
                    Some(p) => write!(f, "[{:.*}, {:.*}, {:.*}]", p, self.x, p, self.y, p, self.z),
                    None => write!(f, "[{}, {}, {}]", self.x, self.y, self.z),
                }
            }
        }
    };
}

scalar_vector!(Looped<f32>);
scalar_vector!(V3<f32>);

impl Vector<f32> for glam::Vec3 {
    #[inline(always)]
    fn new(x: f32, y: f32, z: f32) -> glam::Vec3 {
        glam::Vec3::new(x, y, z)
    }
    #[inline(always)]
    fn x(self) -> f32 {
        self.x
    }
    #[inline(always)]
    fn y(self) -> f32 {
        self.y
    }
    #[inline(always)]
    fn z(self) -> f32 {
        self.z
    }
    #[inline(always)]
    fn dot(self, o: glam::Vec3) -> f32 {
        glam::Vec3::dot(self, o)
    }
    #[inline(always)]
    fn cross(self, o: glam::Vec3) -> glam::Vec3 {
        glam::Vec3::cross(self, o)
    }
}

/// `r` as the one-lane rays the kernels take.
#[inline(always)]
pub fn ray_in(r: &Ray) -> Rays<Vec3> {
    Rays {
        origin: r.origin,
        dir: r.dir,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kernel_ops<V: Vector<f32>>(a: Vec3, b: Vec3) -> [f32; 5] {
        let v = |v: Vec3| V::new(v.x, v.y, v.z);
        let (a, b) = (v(a), v(b));
        let c = a.cross(b);
        [a.dot(b), c.x(), c.y(), c.z(), (a - b + a).length_squared()]
    }

    /// Every operation of the one-lane API whose result is a vector, as bits.
    macro_rules! api_ops {
        ($t:ty, $a:expr, $b:expr, $s:expr) => {{
            let (a, b, s) = (<$t>::from($a), <$t>::from($b), $s);
            [
                a + b,
                a - b,
                a * b,
                a * s,
                s * a,
                a / b,
                a / s,
                s / a,
                -a,
                a.cross(b),
                a.normalize(),
                a.normalize_or_zero(),
                <$t>::ZERO.normalize_or_zero(),
                a.max(b),
                a.min(b),
                a.clamp(b.min(a), b.max(a)),
                a.lerp(b, s),
                a.abs(),
                a.floor(),
                a.signum(),
                a.exp(),
                a.abs().powf(s),
                a.recip(),
                <$t>::splat(a.dot(b)),
                <$t>::new(a.length(), a.max_element(), a.min_element()),
                <$t>::new(a.element_sum(), a.length_squared(), 0.0),
            ]
            .map(|v| v.to_array().map(f32::to_bits))
        }};
    }

    #[test]
    fn every_vector_type_gives_glams_bits() {
        let mut rng = crate::math::SampleRng::new(7, 0, 0);
        for _ in 0..1000 {
            let mut v = || (rng.next_f32() - 0.5) * 20.0;
            let (a, b, s) = ([v(), v(), v()], [v(), v(), v()], v());
            let glam = api_ops!(glam::Vec3, a, b, s);
            assert_eq!(api_ops!(Looped<f32>, a, b, s), glam, "{a:?} {b:?} {s}");
            assert_eq!(api_ops!(V3<f32>, a, b, s), glam, "{a:?} {b:?} {s}");
            let (a, b) = (Vec3::from(a), Vec3::from(b));
            let glam = kernel_ops::<glam::Vec3>(a, b);
            assert_eq!(kernel_ops::<Looped<f32>>(a, b), glam);
            assert_eq!(kernel_ops::<V3<f32>>(a, b), glam);
        }
    }
}
