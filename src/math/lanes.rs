//! Lanes: the number types the intersection kernels are written over, once. `f32` is one
//! lane (the scalar reference tracer and the packet tracer at W = 1); `wide`'s f32x4,
//! f32x8 and f32x16 are packets of 4, 8 and 16 rays. Every operation is lane-wise IEEE
//! arithmetic (no approximate reciprocals, no fused multiply-adds), so a ray gets the
//! same bits in every lane of every width.
//!
//! A comparison gives a [`LaneMask`]; kernels combine masks with `& | !` and pick with
//! [`Lanes::select`] where scalar code would branch.

use std::fmt::Debug;
use std::num::Wrapping;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use wide::{f32x4, f32x8, f32x16, i32x4, i32x8, i32x16};

use super::{Ray, Vec3};

/// Per-lane booleans of a comparison.
pub trait LaneMask:
    Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// Lane i set ⇔ bit i set.
    fn bits(self) -> u32;
    fn any(self) -> bool {
        self.bits() != 0
    }
}

/// A packet of `WIDTH` f32 lanes.
pub trait Lanes:
    Copy
    + Debug
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    type Mask: LaneMask;
    /// Lanes of `i32` with wrapping arithmetic, for stepping floats through their bits.
    type Int: Copy + Add<Output = Self::Int> + Sub<Output = Self::Int> + Neg<Output = Self::Int>;
    const WIDTH: usize;

    fn splat(x: f32) -> Self;
    /// The first `WIDTH` values of `s`.
    fn load(s: &[f32]) -> Self;
    /// Writes the lanes to the first `WIDTH` values of `s`.
    fn store(self, s: &mut [f32]);

    fn lt(self, rhs: Self) -> Self::Mask;
    fn le(self, rhs: Self) -> Self::Mask;
    fn gt(self, rhs: Self) -> Self::Mask;
    fn ge(self, rhs: Self) -> Self::Mask;
    fn eq(self, rhs: Self) -> Self::Mask;
    fn ne(self, rhs: Self) -> Self::Mask;
    /// Whether each lane has the bits of `rhs`'s (unlike [`Lanes::eq`], −0 is not +0 and
    /// a NaN is itself): for ids carried as f32 bit patterns.
    fn same_bits(self, rhs: Self) -> Self::Mask;
    /// `if_true` where `mask` is set, else `if_false`.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;

    /// `f32::min` lane-wise: a NaN operand yields the other.
    fn min(self, rhs: Self) -> Self;
    /// `f32::max` lane-wise: a NaN operand yields the other.
    fn max(self, rhs: Self) -> Self;
    /// `floor` where `self` is not above it (a NaN `self` included), else `self`, as
    /// x86's `maxps` computes it: for a `floor` that is never NaN, [`Lanes::max`] but for
    /// the sign of a zero. One instruction, where `max` also tests `floor` for NaN and
    /// blends, two more in every chain of maxima it is in.
    #[inline(always)]
    fn at_least(self, floor: Self) -> Self {
        Self::select(self.gt(floor), self, floor)
    }
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// ±1 with the sign bit of each lane (so −0 gives −1, and a NaN ±1 by its sign bit:
    /// the same in every width, where `f32::signum` would give the NaN).
    fn signum(self) -> Self;
    fn floor(self) -> Self;

    /// Towards zero, as `as i32` converts: saturating, NaN to 0.
    fn trunc_int(self) -> Self::Int;
    /// The bits of each lane, as an `i32`.
    fn to_int_bits(self) -> Self::Int;
    /// The floats of the bits [`Lanes::to_int_bits`] gave.
    fn from_int_bits(bits: Self::Int) -> Self;
    /// `if_true` where `mask` is set, else `if_false`.
    fn select_int(mask: Self::Mask, if_true: Self::Int, if_false: Self::Int) -> Self::Int;

    /// The lanes set in `keep`, moved to the front in lane order; the lanes behind them
    /// are unspecified. A permutation by the compressed lane numbers in a build for
    /// AVX-512, else lane by lane.
    fn compress(self, keep: Self::Mask) -> Self;

    /// Whether every lane of `mask` is set.
    #[inline(always)]
    fn all(mask: Self::Mask) -> bool {
        mask.bits() as u64 == (1u64 << Self::WIDTH) - 1
    }

    /// `f` applied lane by lane (for what has no vector form, such as `powf`).
    #[inline(always)]
    fn zip_map(self, other: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        let (mut a, mut b) = ([0.0; 16], [0.0; 16]);
        self.store(&mut a);
        other.store(&mut b);
        for (x, y) in a.iter_mut().zip(b).take(Self::WIDTH) {
            *x = f(*x, y);
        }
        Self::load(&a)
    }
}

impl LaneMask for bool {
    #[inline(always)]
    fn bits(self) -> u32 {
        self as u32
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
}

impl Lanes for f32 {
    type Mask = bool;
    type Int = Wrapping<i32>;
    const WIDTH: usize = 1;

    #[inline(always)]
    fn compress(self, _keep: bool) -> f32 {
        self
    }

    #[inline(always)]
    fn splat(x: f32) -> f32 {
        x
    }
    #[inline(always)]
    fn load(s: &[f32]) -> f32 {
        s[0]
    }
    #[inline(always)]
    fn store(self, s: &mut [f32]) {
        s[0] = self;
    }
    #[inline(always)]
    fn lt(self, rhs: f32) -> bool {
        self < rhs
    }
    #[inline(always)]
    fn le(self, rhs: f32) -> bool {
        self <= rhs
    }
    #[inline(always)]
    fn gt(self, rhs: f32) -> bool {
        self > rhs
    }
    #[inline(always)]
    fn ge(self, rhs: f32) -> bool {
        self >= rhs
    }
    #[inline(always)]
    fn eq(self, rhs: f32) -> bool {
        self == rhs
    }
    #[inline(always)]
    fn ne(self, rhs: f32) -> bool {
        self != rhs
    }
    #[inline(always)]
    fn same_bits(self, rhs: f32) -> bool {
        self.to_bits() == rhs.to_bits()
    }
    #[inline(always)]
    fn select(mask: bool, if_true: f32, if_false: f32) -> f32 {
        if mask { if_true } else { if_false }
    }
    #[inline(always)]
    fn min(self, rhs: f32) -> f32 {
        f32::min(self, rhs)
    }
    #[inline(always)]
    fn max(self, rhs: f32) -> f32 {
        f32::max(self, rhs)
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f32 {
        f32::abs(self)
    }
    #[inline(always)]
    fn signum(self) -> f32 {
        1.0f32.copysign(self)
    }
    #[inline(always)]
    fn floor(self) -> f32 {
        f32::floor(self)
    }
    #[inline(always)]
    fn trunc_int(self) -> Wrapping<i32> {
        Wrapping(self as i32)
    }
    #[inline(always)]
    fn to_int_bits(self) -> Wrapping<i32> {
        Wrapping(self.to_bits().cast_signed())
    }
    #[inline(always)]
    fn from_int_bits(bits: Wrapping<i32>) -> f32 {
        f32::from_bits(bits.0.cast_unsigned())
    }
    #[inline(always)]
    fn select_int(mask: bool, if_true: Wrapping<i32>, if_false: Wrapping<i32>) -> Wrapping<i32> {
        if mask { if_true } else { if_false }
    }
    #[inline(always)]
    fn zip_map(self, other: f32, f: impl Fn(f32, f32) -> f32) -> f32 {
        f(self, other)
    }
}

/// [`Lanes::compress`] lane by lane: what builds without AVX-512 run (and the test's
/// second opinion in builds with it).
#[cfg_attr(
    all(
        target_arch = "x86_64",
        target_feature = "avx512f",
        target_feature = "avx512vl"
    ),
    allow(dead_code)
)]
#[inline(always)]
fn compress_by_lane<L: Lanes>(v: L, keep: L::Mask) -> L {
    let (mut lanes, mut kept) = ([0.0; 16], [0.0; 16]);
    v.store(&mut lanes);
    let mut bits = keep.bits();
    let mut k = 0;
    while bits != 0 {
        kept[k] = lanes[bits.trailing_zeros() as usize];
        k += 1;
        bits &= bits - 1;
    }
    L::load(&kept)
}

/// Whether [`Lanes::compress`] is one permutation of the lanes (in builds for AVX-512 F
/// and VL), not a loop over them.
pub const COMPRESS_PERMUTES: bool = cfg!(all(
    target_arch = "x86_64",
    target_feature = "avx512f",
    target_feature = "avx512vl"
));

/// [`Lanes::compress`] of each vector type: AVX-512's instruction where the build has
/// it (AVX-512 F, and VL for the 128- and 256-bit registers).
#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx512f",
    target_feature = "avx512vl"
))]
mod compress {
    use std::arch::x86_64::{
        __m128, __m128i, __m256, __m256i, __m512, __m512i, _mm_maskz_compress_epi32,
        _mm_permutevar_ps, _mm256_maskz_compress_epi32, _mm256_permutevar8x32_ps,
        _mm512_maskz_compress_epi32, _mm512_permutexvar_ps,
    };

    use wide::{f32x4, f32x8, f32x16, i32x4, i32x8, i32x16};

    // Each compresses the lane numbers (`vpcompressd`) and permutes the lanes by them
    // (`vpermps`): a packet's columns share the mask, so the compiler compresses the
    // numbers once and each column costs one permutation (one shuffle µop, where
    // `vcompressps` is two).

    #[inline(always)]
    pub fn f32x4(v: f32x4, keep: f32x4) -> f32x4 {
        let lanes = __m128i::from(i32x4::new([0, 1, 2, 3]));
        // SAFETY: the build targets AVX-512 F and VL (the `cfg` of this module), as
        // every vector instruction it emits does.
        unsafe {
            let order = _mm_maskz_compress_epi32(keep.to_bitmask() as u8, lanes);
            _mm_permutevar_ps(__m128::from(v), order)
        }
        .into()
    }

    #[inline(always)]
    pub fn f32x8(v: f32x8, keep: f32x8) -> f32x8 {
        let lanes = __m256i::from(i32x8::new([0, 1, 2, 3, 4, 5, 6, 7]));
        // SAFETY: as for `f32x4`.
        unsafe {
            let order = _mm256_maskz_compress_epi32(keep.to_bitmask() as u8, lanes);
            _mm256_permutevar8x32_ps(__m256::from(v), order)
        }
        .into()
    }

    #[inline(always)]
    pub fn f32x16(v: f32x16, keep: f32x16) -> f32x16 {
        let lanes = __m512i::from(i32x16::new(std::array::from_fn(|i| i as i32)));
        // SAFETY: as for `f32x4`.
        unsafe {
            let order = _mm512_maskz_compress_epi32(keep.to_bitmask() as u16, lanes);
            _mm512_permutexvar_ps(order, __m512::from(v))
        }
        .into()
    }
}

/// [`Lanes::compress`] of each vector type, lane by lane, in builds without AVX-512.
#[cfg(not(all(
    target_arch = "x86_64",
    target_feature = "avx512f",
    target_feature = "avx512vl"
)))]
mod compress {
    use super::compress_by_lane;
    use wide::{f32x4, f32x8, f32x16};

    #[inline(always)]
    pub fn f32x4(v: f32x4, keep: f32x4) -> f32x4 {
        compress_by_lane(v, keep)
    }

    #[inline(always)]
    pub fn f32x8(v: f32x8, keep: f32x8) -> f32x8 {
        compress_by_lane(v, keep)
    }

    #[inline(always)]
    pub fn f32x16(v: f32x16, keep: f32x16) -> f32x16 {
        compress_by_lane(v, keep)
    }
}

macro_rules! wide_lanes {
    ($t:ident, $i:ident, $n:literal) => {
        impl LaneMask for $t {
            #[inline(always)]
            fn bits(self) -> u32 {
                self.to_bitmask()
            }
            #[inline(always)]
            fn any(self) -> bool {
                $t::any(self)
            }
        }

        impl Lanes for $t {
            type Mask = $t;
            type Int = $i;
            const WIDTH: usize = $n;

            #[inline(always)]
            fn splat(x: f32) -> $t {
                $t::splat(x)
            }
            #[inline(always)]
            fn compress(self, keep: $t) -> $t {
                compress::$t(self, keep)
            }
            #[inline(always)]
            fn load(s: &[f32]) -> $t {
                let a: [f32; $n] = s[..$n].try_into().expect("a full packet");
                $t::new(a)
            }
            #[inline(always)]
            fn store(self, s: &mut [f32]) {
                s[..$n].copy_from_slice(self.as_array());
            }
            #[inline(always)]
            fn lt(self, rhs: $t) -> $t {
                self.simd_lt(rhs)
            }
            #[inline(always)]
            fn le(self, rhs: $t) -> $t {
                self.simd_le(rhs)
            }
            #[inline(always)]
            fn gt(self, rhs: $t) -> $t {
                self.simd_gt(rhs)
            }
            #[inline(always)]
            fn ge(self, rhs: $t) -> $t {
                self.simd_ge(rhs)
            }
            #[inline(always)]
            fn eq(self, rhs: $t) -> $t {
                self.simd_eq(rhs)
            }
            #[inline(always)]
            fn ne(self, rhs: $t) -> $t {
                self.simd_ne(rhs)
            }
            #[inline(always)]
            fn same_bits(self, rhs: $t) -> $t {
                $t::from_bits(self.to_bits().simd_eq(rhs.to_bits()))
            }
            #[inline(always)]
            fn select(mask: $t, if_true: $t, if_false: $t) -> $t {
                mask.select(if_true, if_false)
            }
            #[inline(always)]
            fn min(self, rhs: $t) -> $t {
                $t::min(self, rhs)
            }
            #[inline(always)]
            fn max(self, rhs: $t) -> $t {
                $t::max(self, rhs)
            }
            #[inline(always)]
            fn at_least(self, floor: $t) -> $t {
                // `maxps` itself: the compiler does not fold the compare and blend into
                // it. (Without SSE, wide's `fast_max` returns a NaN `self`.)
                if cfg!(target_feature = "sse") {
                    $t::fast_max(self, floor)
                } else {
                    $t::select(self.simd_gt(floor), self, floor)
                }
            }
            #[inline(always)]
            fn sqrt(self) -> $t {
                $t::sqrt(self)
            }
            #[inline(always)]
            fn abs(self) -> $t {
                $t::abs(self)
            }
            #[inline(always)]
            fn signum(self) -> $t {
                (self & $t::splat(-0.0)) | $t::splat(1.0)
            }
            #[inline(always)]
            fn floor(self) -> $t {
                $t::floor(self)
            }
            #[inline(always)]
            fn trunc_int(self) -> $i {
                $t::trunc_int(self)
            }
            #[inline(always)]
            fn to_int_bits(self) -> $i {
                self.to_bits().cast_signed()
            }
            #[inline(always)]
            fn from_int_bits(bits: $i) -> $t {
                $t::from_bits(bits.cast_unsigned())
            }
            #[inline(always)]
            fn select_int(mask: $t, if_true: $i, if_false: $i) -> $i {
                mask.to_bits().cast_signed().select(if_true, if_false)
            }
        }
    };
}

wide_lanes!(f32x4, i32x4, 4);
wide_lanes!(f32x8, i32x8, 8);
wide_lanes!(f32x16, i32x16, 16);

/// A 3-vector of lanes: x, y and z each hold one coordinate of every lane's vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3<L> {
    pub x: L,
    pub y: L,
    pub z: L,
}

impl<L: Lanes> V3<L> {
    #[inline(always)]
    pub fn new(x: L, y: L, z: L) -> V3<L> {
        V3 { x, y, z }
    }

    /// The same vector in every lane.
    #[inline(always)]
    pub fn broadcast(v: Vec3) -> V3<L> {
        V3::new(L::splat(v.x), L::splat(v.y), L::splat(v.z))
    }

    /// Lane-wise `x·x' + y·y' + z·z'`, summed left to right (as glam's scalar Vec3).
    #[inline(always)]
    pub fn dot(self, o: V3<L>) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Lane-wise cross product, in glam's order of operations.
    #[inline(always)]
    pub fn cross(self, o: V3<L>) -> V3<L> {
        V3::new(
            self.y * o.z - o.y * self.z,
            self.z * o.x - o.z * self.x,
            self.x * o.y - o.x * self.y,
        )
    }

    #[inline(always)]
    pub fn length_squared(self) -> L {
        self.dot(self)
    }

    #[inline(always)]
    pub fn length(self) -> L {
        self.dot(self).sqrt()
    }

    /// Every coordinate times `s`.
    #[inline(always)]
    pub fn scale(self, s: L) -> V3<L> {
        V3::new(s * self.x, s * self.y, s * self.z)
    }

    /// The unit vector, as glam's `normalize` makes it: every coordinate times
    /// `1 / length`.
    #[inline(always)]
    pub fn unit(self) -> V3<L> {
        self.scale(L::splat(1.0) / self.length())
    }

    /// The largest coordinate, as glam's `max_element` finds it: `max(max(x, y), z)`,
    /// where `max(a, b)` is `a` if `a > b`, else `b`.
    #[inline(always)]
    pub fn max_coordinate(self) -> L {
        let max = |a: L, b: L| L::select(a.gt(b), a, b);
        max(max(self.x, self.y), self.z)
    }

    /// `self` where `mask` is set, else `other`.
    #[inline(always)]
    pub fn select(mask: L::Mask, a: V3<L>, b: V3<L>) -> V3<L> {
        V3::new(
            L::select(mask, a.x, b.x),
            L::select(mask, a.y, b.y),
            L::select(mask, a.z, b.z),
        )
    }
}

/// Coordinate by coordinate (colours).
impl<L: Lanes> Mul for V3<L> {
    type Output = V3<L>;
    #[inline(always)]
    fn mul(self, o: V3<L>) -> V3<L> {
        V3::new(self.x * o.x, self.y * o.y, self.z * o.z)
    }
}

#[cfg(not(feature = "vector-unrolled"))]
impl From<V3<f32>> for Vec3 {
    #[inline(always)]
    fn from(v: V3<f32>) -> Vec3 {
        Vec3::new(v.x, v.y, v.z)
    }
}

impl<L: Lanes> Add for V3<L> {
    type Output = V3<L>;
    #[inline(always)]
    fn add(self, o: V3<L>) -> V3<L> {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<L: Lanes> Sub for V3<L> {
    type Output = V3<L>;
    #[inline(always)]
    fn sub(self, o: V3<L>) -> V3<L> {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

#[cfg(not(feature = "vector-unrolled"))]
impl From<Vec3> for V3<f32> {
    #[inline(always)]
    fn from(v: Vec3) -> V3<f32> {
        V3::new(v.x, v.y, v.z)
    }
}

/// Rays in lanes: origin and direction (not necessarily unit length), as vectors `V`
/// (for packets, [`V3`] of a lane type; see [`crate::math::vector`]).
#[derive(Clone, Copy, Debug)]
pub struct Rays<V> {
    pub origin: V,
    pub dir: V,
}

impl<L: Lanes> Rays<V3<L>> {
    /// The points at `t` along the rays: `origin + t·dir`, as [`Ray::at`].
    #[inline(always)]
    pub fn at(&self, t: L) -> V3<L> {
        self.origin + self.dir.scale(t)
    }

    /// The same ray in every lane.
    pub fn from_ray(r: &Ray) -> Rays<V3<L>> {
        Rays {
            origin: V3::broadcast(r.origin),
            dir: V3::broadcast(r.dir),
        }
    }
}

/// An affine map (the top three rows of a 4×4 matrix, by columns) applied lane-wise in
/// glam's order of operations, so a ray maps to the same bits as [`crate::math::Transform`]
/// maps it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    /// `cols[c][r]`: row r of column c; column 3 is the translation.
    pub cols: [[f32; 3]; 4],
}

impl Affine {
    pub fn from_mat4(m: &crate::math::Mat4) -> Affine {
        let c = |v: crate::math::Vec4| [v.x, v.y, v.z];
        Affine {
            cols: [c(m.x_axis), c(m.y_axis), c(m.z_axis), c(m.w_axis)],
        }
    }

    /// `((c0·x + c1·y) + c2·z) + c3`, per row.
    #[inline(always)]
    pub fn point<L: Lanes>(&self, p: V3<L>) -> V3<L> {
        let row = |r: usize| {
            L::splat(self.cols[0][r]) * p.x
                + L::splat(self.cols[1][r]) * p.y
                + L::splat(self.cols[2][r]) * p.z
                + L::splat(self.cols[3][r])
        };
        V3::new(row(0), row(1), row(2))
    }

    /// `(c0·x + c1·y) + c2·z`, per row.
    #[inline(always)]
    pub fn vector<L: Lanes>(&self, v: V3<L>) -> V3<L> {
        let row = |r: usize| {
            L::splat(self.cols[0][r]) * v.x
                + L::splat(self.cols[1][r]) * v.y
                + L::splat(self.cols[2][r]) * v.z
        };
        V3::new(row(0), row(1), row(2))
    }

    #[inline(always)]
    pub fn rays<L: Lanes>(&self, r: &Rays<V3<L>>) -> Rays<V3<L>> {
        Rays {
            origin: self.point(r.origin),
            dir: self.vector(r.dir),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat4, Transform};

    /// The mask of the lanes whose bits are set in `bits`.
    fn mask<L: Lanes>(bits: u32) -> L::Mask {
        let set: [f32; 16] = std::array::from_fn(|i| ((bits >> i) & 1) as f32);
        L::load(&set).gt(L::splat(0.0))
    }

    /// Every mask of up to 8 lanes and a spread of masks of 16: the kept lanes come
    /// first, in lane order, with the instruction and lane by lane alike.
    #[test]
    fn compress_moves_the_kept_lanes_to_the_front_in_order() {
        fn check<L: Lanes>() {
            let values: [f32; 16] = std::array::from_fn(|i| i as f32 + 0.5);
            let v = L::load(&values);
            let masks = (0..1u32 << L::WIDTH.min(8)).chain((0..1 << 16).step_by(97));
            for bits in masks.map(|b| b & ((1u64 << L::WIDTH) - 1) as u32) {
                let kept: Vec<f32> = (0..L::WIDTH)
                    .filter(|i| bits >> i & 1 == 1)
                    .map(|i| values[i])
                    .collect();
                let (mut out, mut by_lane) = ([0.0; 16], [0.0; 16]);
                v.compress(mask::<L>(bits)).store(&mut out);
                compress_by_lane(v, mask::<L>(bits)).store(&mut by_lane);
                assert_eq!(out[..kept.len()], kept[..], "{bits:b}");
                assert_eq!(by_lane[..kept.len()], kept[..], "{bits:b}");
            }
        }
        check::<f32>();
        check::<f32x4>();
        check::<f32x8>();
        check::<f32x16>();
    }

    #[test]
    fn affine_maps_rays_to_the_bits_glam_gives() {
        let m = Mat4::from_translation(glam::Vec3::new(0.3, -2.0, 7.5))
            * Mat4::from_rotation_y(0.7)
            * Mat4::from_scale(glam::Vec3::new(1.3, 0.4, 2.1));
        let t = Transform::from_matrix(m).unwrap();
        let ray = Ray::new(
            Vec3::new(0.1, 0.2, -3.3),
            Vec3::new(0.3, -0.5, 0.8).normalize(),
        );
        let glam = t.ray_to_object(&ray);
        let lanes = Affine::from_mat4(&t.to_object).rays(&Rays::<V3<f32x8>>::from_ray(&ray));
        for lane in 0..8 {
            assert_eq!(lanes.origin.x.as_array()[lane], glam.origin.x);
            assert_eq!(lanes.origin.z.as_array()[lane], glam.origin.z);
            assert_eq!(lanes.dir.y.as_array()[lane], glam.dir.y);
        }
    }

    #[test]
    fn masks_and_signum_agree_with_scalar_f32() {
        let xs = [-1.5, -0.0, 0.0, 2.0];
        let v = f32x4::new(xs);
        assert_eq!(v.lt(f32x4::splat(0.0)).bits(), 0b0001);
        assert_eq!(v.le(f32x4::splat(0.0)).bits(), 0b0111);
        let s = Lanes::signum(v).to_array();
        for (x, s) in xs.iter().zip(s) {
            assert_eq!(x.signum(), s);
        }
        // A NaN's sign bit, in lanes and in one.
        let nans = [f32::NAN, -f32::NAN, 1.0, -0.0];
        let s = Lanes::signum(f32x4::new(nans)).to_array();
        assert_eq!(s, [1.0, -1.0, 1.0, -1.0]);
        for (x, s) in nans.into_iter().zip(s) {
            assert_eq!(Lanes::signum(x).to_bits(), s.to_bits());
        }
        let nan = f32x4::new([f32::NAN, 1.0, 3.0, f32::NAN]);
        let m = Lanes::min(nan, f32x4::splat(2.0)).to_array();
        assert_eq!(m, [2.0, 1.0, 2.0, 2.0]);
    }

    /// `at_least` gives the bits of `select(self > floor, self, floor)` at every width
    /// (so W = 1 and the packets agree), for NaN, both zeros, infinities and subnormals
    /// against floors of either zero, a tiny and a large number.
    #[test]
    fn at_least_gives_the_same_bits_at_every_width() {
        fn check<L: Lanes>(xs: &[f32; 16], floor: f32) {
            let mut out = [0.0f32; 16];
            L::load(xs).at_least(L::splat(floor)).store(&mut out);
            for (&x, got) in xs.iter().zip(out).take(L::WIDTH) {
                let want = if x > floor { x } else { floor };
                assert_eq!(got.to_bits(), want.to_bits(), "{x} at least {floor}");
            }
        }
        let values = [
            f32::NAN,
            -f32::NAN,
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-40,
            -1e-40,
            0.5,
            -0.5,
            2.0,
            f32::MAX,
            f32::MIN_POSITIVE,
            1.0842022e-19,
            3.0,
            -7.0,
        ];
        for floor in [
            0.0,
            -0.0,
            f32::from_bits(0x2000_0000),
            1.0,
            f32::NEG_INFINITY,
        ] {
            // Each value in each lane of the narrower widths, by rotating them.
            for k in 0..16 {
                let xs: [f32; 16] = std::array::from_fn(|i| values[(i + k) % 16]);
                check::<f32>(&xs, floor);
                check::<f32x4>(&xs, floor);
                check::<f32x8>(&xs, floor);
                check::<f32x16>(&xs, floor);
            }
        }
    }

    /// Bits, not values: −0 is not +0, a NaN is itself, and the lanes say so alike at
    /// every width.
    #[test]
    fn same_bits_compares_bit_patterns() {
        fn check<L: Lanes>() {
            let nan = f32::from_bits(u32::MAX);
            let values = [0.0, -0.0, nan, 1.0, f32::from_bits(1), 0.0, nan, -0.0];
            let lanes: [f32; 16] = std::array::from_fn(|i| values[i % 8]);
            for probe in values {
                let same = L::load(&lanes).same_bits(L::splat(probe)).bits();
                for (i, v) in lanes.iter().take(L::WIDTH).enumerate() {
                    let expected = v.to_bits() == probe.to_bits();
                    assert_eq!(same >> i & 1 == 1, expected, "{v} against {probe}");
                }
            }
        }
        check::<f32>();
        check::<f32x4>();
        check::<f32x8>();
        check::<f32x16>();
    }
}
