//! The 3-vector arithmetic the intersection kernels are written against, so one kernel
//! runs over several vector implementations — the modern form of the thesis's experiment
//! (SPEC.md §6), whose vector library was built with its loops rolled, unrolled by the
//! compiler, or unrolled by hand:
//!
//! - [`Looped`]: the coordinates as an array, every operation a loop over it;
//! - [`V3`]: the coordinates as three fields, every operation written out by hand (the
//!   default, and the layout of SIMD packets, one lane type per coordinate);
//! - [`glam::Vec3A`]: glam's 16-byte vector, each operation one SSE instruction on all
//!   three coordinates at once.
//!
//! The first two compute the same sums in the same order, so they give the same bits;
//! glam's cross product pairs its shuffled products differently and may round the last
//! bit otherwise.

use std::ops::{Add, Sub};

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

/// A 3-vector as an array, its operations loops over the coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Looped<L>(pub [L; 3]);

// Index loops on purpose: this is the loop-written variant of the experiment.
#[allow(clippy::needless_range_loop)]
impl<L: Lanes> Add for Looped<L> {
    type Output = Looped<L>;
    #[inline(always)]
    fn add(self, o: Looped<L>) -> Looped<L> {
        let mut r = self.0;
        for i in 0..3 {
            r[i] = self.0[i] + o.0[i];
        }
        Looped(r)
    }
}

#[allow(clippy::needless_range_loop)]
impl<L: Lanes> Sub for Looped<L> {
    type Output = Looped<L>;
    #[inline(always)]
    fn sub(self, o: Looped<L>) -> Looped<L> {
        let mut r = self.0;
        for i in 0..3 {
            r[i] = self.0[i] - o.0[i];
        }
        Looped(r)
    }
}

impl<L: Lanes> Vector<L> for Looped<L> {
    #[inline(always)]
    fn new(x: L, y: L, z: L) -> Looped<L> {
        Looped([x, y, z])
    }
    #[inline(always)]
    fn x(self) -> L {
        self.0[0]
    }
    #[inline(always)]
    fn y(self) -> L {
        self.0[1]
    }
    #[inline(always)]
    fn z(self) -> L {
        self.0[2]
    }
    #[inline(always)]
    fn dot(self, o: Looped<L>) -> L {
        let mut sum = self.0[0] * o.0[0];
        for i in 1..3 {
            sum = sum + self.0[i] * o.0[i];
        }
        sum
    }
    #[inline(always)]
    fn cross(self, o: Looped<L>) -> Looped<L> {
        let mut r = self.0;
        for (i, c) in r.iter_mut().enumerate() {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            *c = self.0[j] * o.0[k] - o.0[j] * self.0[k];
        }
        Looped(r)
    }
}

impl Vector<f32> for glam::Vec3A {
    #[inline(always)]
    fn new(x: f32, y: f32, z: f32) -> glam::Vec3A {
        glam::Vec3A::new(x, y, z)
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
    fn dot(self, o: glam::Vec3A) -> f32 {
        glam::Vec3A::dot(self, o)
    }
    #[inline(always)]
    fn cross(self, o: glam::Vec3A) -> glam::Vec3A {
        glam::Vec3A::cross(self, o)
    }
}

/// `v` as any one-lane vector type.
#[inline(always)]
pub fn from_vec3<V: Vector<f32>>(v: Vec3) -> V {
    V::new(v.x, v.y, v.z)
}

/// `r` in any one-lane vector type.
#[inline(always)]
pub fn ray_in<V: Vector<f32>>(r: &Ray) -> Rays<V> {
    Rays {
        origin: from_vec3(r.origin),
        dir: from_vec3(r.dir),
    }
}

/// Which vector implementation the reference tracer's intersection kernels run over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum VectorMath {
    /// [`Looped`]: loops over an array.
    Looped,
    /// [`V3`]: written out by hand (the default).
    #[default]
    Unrolled,
    /// `glam::Vec3A`: one SSE register per vector.
    Glam,
}

impl VectorMath {
    pub const ALL: [VectorMath; 3] = [VectorMath::Looped, VectorMath::Unrolled, VectorMath::Glam];

    pub fn name(self) -> &'static str {
        match self {
            VectorMath::Looped => "looped",
            VectorMath::Unrolled => "unrolled",
            VectorMath::Glam => "glam",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ops<V: Vector<f32>>(a: Vec3, b: Vec3) -> [f32; 5] {
        let (a, b) = (from_vec3::<V>(a), from_vec3::<V>(b));
        let c = a.cross(b);
        [a.dot(b), c.x(), c.y(), c.z(), (a - b + a).length_squared()]
    }

    #[test]
    fn the_vector_types_agree() {
        let (a, b) = (Vec3::new(0.3, -1.7, 2.2), Vec3::new(-4.1, 0.05, 1.9));
        let unrolled = ops::<V3<f32>>(a, b);
        assert_eq!(ops::<Looped<f32>>(a, b), unrolled);
        for (g, u) in ops::<glam::Vec3A>(a, b).iter().zip(unrolled) {
            assert!((g - u).abs() <= 1e-6 * u.abs(), "{g} vs {u}");
        }
        assert_eq!(unrolled[0], a.dot(b));
        assert_eq!(unrolled[1..4], a.cross(b).to_array());
    }
}
