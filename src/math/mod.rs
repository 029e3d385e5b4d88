//! Vectors, rays, 4×4 transforms, direction mappings and the counter-based random
//! numbers (SPEC.md §4).
//!
//! glam supplies the scalar vector and matrix types used by the scene model, the camera
//! and the reference tracer; [`lanes`] puts `wide` packets (and scalar f32) behind one
//! trait, for the intersection kernels both tracers share.

pub mod color;
pub mod lanes;
mod ray;
mod rng;
pub mod sampling;
pub mod spherical;
mod transform;
pub mod vector;

pub use color::luminance;
pub use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
pub use ray::Ray;
pub use rng::SampleRng;
pub use transform::Transform;

/// Linear RGB radiance or reflectance; one f32 per channel, no alpha.
pub type Rgb = Vec3;
