//! Vectors, rays, 4×4 transforms, direction mappings and the counter-based random
//! numbers (SPEC.md §4).
//!
//! [`Vec3`] is the scalar vector of the whole crate, one of three implementations chosen
//! at build time ([`vector`], the thesis's loops-versus-unrolling experiment); glam
//! supplies the matrices. [`lanes`] puts `wide` packets (and scalar f32) behind one
//! trait, for the intersection kernels both tracers share.

pub mod color;
pub mod lanes;
pub mod powf;
mod ray;
mod rng;
pub mod sampling;
pub mod spherical;
mod transform;
pub mod vector;

pub use color::luminance;
pub use glam::{Mat3, Mat4, Vec2, Vec4};

#[cfg(all(feature = "vector-looped", feature = "vector-unrolled"))]
compile_error!("the features vector-looped and vector-unrolled exclude each other");

/// The scalar 3-vector every module computes with: loop-written ([`vector::Looped`]).
#[cfg(feature = "vector-looped")]
pub type Vec3 = vector::Looped<f32>;
/// The scalar 3-vector every module computes with: written out by hand ([`lanes::V3`]).
#[cfg(feature = "vector-unrolled")]
pub type Vec3 = lanes::V3<f32>;
/// The scalar 3-vector every module computes with: glam's.
#[cfg(not(any(feature = "vector-looped", feature = "vector-unrolled")))]
pub use glam::Vec3;

/// Which [`Vec3`] this build computes with: `looped`, `unrolled` or `glam`.
pub const VECTOR_MATH: &str = if cfg!(feature = "vector-looped") {
    "looped"
} else if cfg!(feature = "vector-unrolled") {
    "unrolled"
} else {
    "glam"
};

/// `v` as glam's vector, for glam's matrices (the identity in the default build).
#[inline(always)]
pub fn to_glam(v: Vec3) -> glam::Vec3 {
    glam::Vec3::new(v.x, v.y, v.z)
}

/// A vector from glam's matrices as [`Vec3`] (the identity in the default build).
#[inline(always)]
pub fn from_glam(v: glam::Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}
pub use ray::Ray;
pub use rng::SampleRng;
pub use transform::{Transform, Unusable};

/// Linear RGB radiance or reflectance; one f32 per channel, no alpha.
pub type Rgb = Vec3;
