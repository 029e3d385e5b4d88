//! The primitives of SPEC.md §4, one file each, in their own (object) space: the
//! intersection test that yields the ray parameter `t`, and the surface frame (normal,
//! uv) at a hit point. World placement (transforms, materials) is the scene model's.
//!
//! Each intersection test is written once, as a `hit` function generic over
//! [`Lanes`]: the reference tracer calls it on one `f32` lane
//! through [`Shape::intersect`], the packet tracer on 4, 8 or 16 rays at a time.

pub mod boxes;
pub mod cylinder;
pub mod plane;
pub mod sphere;
pub mod triangle;

pub use boxes::Cuboid;
pub use cylinder::Cylinder;
pub use plane::Plane;
pub use sphere::Sphere;
pub use triangle::Triangle;

use crate::math::lanes::{Lanes, V3};
use crate::math::{Ray, Vec2, Vec3};

/// What a `hit` kernel returns in a lane whose ray misses.
pub const MISS: f32 = f32::INFINITY;

/// The surface at a hit point, in object space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Unit outward normal (for planes and triangles: the side they were defined facing).
    pub normal: Vec3,
    /// Texture coordinates; each primitive says how it maps them.
    pub uv: Vec2,
}

/// ∂p/∂u and ∂p/∂v: how a surface point moves with its texture coordinates (for bump
/// mapping). Not unit length; on a plane, metres per metre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangents {
    pub dpdu: Vec3,
    pub dpdv: Vec3,
}

impl Tangents {
    /// A frame where the parametrisation gives none (a pole, degenerate uv): any two
    /// unit tangents perpendicular to `normal`.
    pub fn any(normal: Vec3) -> Tangents {
        let (dpdu, dpdv) = crate::math::sampling::orthonormal_basis(normal);
        Tangents { dpdu, dpdv }
    }
}

/// What every primitive offers the tracers.
pub trait Shape {
    /// The smallest `t` with `0 < t < t_max` where `ray` meets the surface, if any.
    /// `ray.dir` need not be unit length. The kernel is the packets' own, run on one
    /// lane over the build's [`Vec3`].
    fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32>;

    /// The surface at `p`, a point on it (as returned by [`Shape::intersect`]).
    fn surface(&self, p: Vec3) -> Surface;

    /// The normal of [`Shape::surface`] alone, for hits whose material needs no texture
    /// coordinates (shapes whose uv costs more than their normal override it).
    fn normal(&self, p: Vec3) -> Vec3 {
        self.surface(p).normal
    }

    /// ∂p/∂u and ∂p/∂v at the surface point `p`; asked for only where a bump map needs
    /// them, so the common hit does not pay for them.
    fn tangents(&self, p: Vec3) -> Tangents;

    /// [`Shape::surface`] at the points `p` of lanes (without `with_uv`, uv (0, 0), as
    /// [`Shape::normal`] gives the normal alone), for the shapes whose surface is written
    /// lane-wise (planes; spheres without uv); `None` for the others, which a packet
    /// tracer then shades ray by ray.
    /// A shape that has it computes [`Shape::surface`] with the same functions, so the
    /// lanes get the bits one ray gets.
    fn surface_lanes<L: Lanes>(&self, _p: V3<L>, _with_uv: bool) -> Option<LaneSurface<L>> {
        None
    }
}

/// [`Surface`] in lanes.
#[derive(Clone, Copy, Debug)]
pub struct LaneSurface<L> {
    pub normal: V3<L>,
    pub u: L,
    pub v: L,
}

#[cfg(test)]
pub(crate) mod test_support {
    use crate::math::{Ray, Vec3};

    pub fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray::new(Vec3::from(o), Vec3::from(d))
    }

    pub fn assert_close(a: f32, b: f32) {
        assert!((a - b).abs() < 1e-5, "{a} != {b}");
    }
}
