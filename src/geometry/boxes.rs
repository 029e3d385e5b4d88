//! Axis-aligned boxes by slabs (Kay–Kajiya as Haines presents it, SPEC.md §4). Rotated
//! boxes are these under a transform. (`Box` is Rust's heap pointer, hence `Cuboid`.)

use super::{MISS, Shape, Surface, Tangents};
use crate::math::lanes::{Lanes, Rays};
use crate::math::vector::{Vector, ray_in};
use crate::math::{Ray, Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    pub min: Vec3,
    pub max: Vec3,
}

impl Cuboid {
    pub fn from_center_size(center: Vec3, size: Vec3) -> Cuboid {
        Cuboid {
            min: center - 0.5 * size,
            max: center + 0.5 * size,
        }
    }
}

/// Lanes of rays against the box `[min, max]` by slabs: the entry `near` is the largest
/// of the slabs' entry distances, the exit `far` the smallest of their exits, and the hit
/// the smaller positive one in `(0, t_max)`, else [`MISS`]. A ray parallel to a slab (a
/// zero direction component) is inside it for every t or for none, decided by its origin,
/// so no `0 · ∞` NaN decides anything. The box is closed: a ray lying in a face plane
/// grazes it.
#[inline(always)]
pub fn hit<L: Lanes, V: Vector<L>>(min: V, max: V, rays: &Rays<V>, t_max: L) -> L {
    let (inf, zero) = (L::splat(f32::INFINITY), L::splat(0.0));
    let slab = |o: L, d: L, lo: L, hi: L| {
        let inv = L::splat(1.0) / d;
        let (t0, t1) = ((lo - o) * inv, (hi - o) * inv);
        let parallel = d.eq(zero);
        let inside = o.ge(lo) & o.le(hi);
        let (enter, exit) = (L::select(inside, -inf, inf), L::select(inside, inf, -inf));
        (
            L::select(parallel, enter, t0.min(t1)),
            L::select(parallel, exit, t0.max(t1)),
        )
    };
    let (o, d) = (rays.origin, rays.dir);
    let (nx, fx) = slab(o.x(), d.x(), min.x(), max.x());
    let (ny, fy) = slab(o.y(), d.y(), min.y(), max.y());
    let (nz, fz) = slab(o.z(), d.z(), min.z(), max.z());
    let near = (-inf).max(nx).max(ny).max(nz);
    let far = inf.min(fx).min(fy).min(fz);
    let t = L::select(near.gt(zero), near, far);
    let found = !near.gt(far) & t.gt(zero) & t.lt(t_max);
    L::select(found, t, L::splat(MISS))
}

impl Shape for Cuboid {
    fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let t = hit(self.min, self.max, &ray_in(ray), t_max);
        (t < MISS).then_some(t)
    }

    /// The normal of the face whose slab `p` is deepest in (largest |offset| / half size);
    /// uv are the two other coordinates of that face, 0..1 across it.
    fn surface(&self, p: Vec3) -> Surface {
        let face = self.face(p);
        let mut normal = Vec3::ZERO;
        normal[face.axis] = face.rel[face.axis].signum();
        Surface {
            normal,
            uv: Vec2::new(
                0.5 * (face.rel[face.i] + 1.0),
                0.5 * (face.rel[face.j] + 1.0),
            ),
        }
    }

    fn tangents(&self, p: Vec3) -> Tangents {
        let face = self.face(p);
        let size = self.max - self.min;
        let (mut dpdu, mut dpdv) = (Vec3::ZERO, Vec3::ZERO);
        dpdu[face.i] = size[face.i];
        dpdv[face.j] = size[face.j];
        Tangents { dpdu, dpdv }
    }
}

/// Which face of a box a surface point lies on.
struct Face {
    /// The axis of the face's normal, and the axes its u and v run along.
    axis: usize,
    i: usize,
    j: usize,
    /// The point relative to the centre, in half sizes (−1..1 per axis).
    rel: Vec3,
}

impl Cuboid {
    fn face(&self, p: Vec3) -> Face {
        let half = 0.5 * (self.max - self.min);
        let rel = (p - 0.5 * (self.max + self.min)) / half;
        let a = rel.abs();
        let axis = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let (i, j) = [(2, 1), (0, 2), (0, 1)][axis];
        Face { axis, i, j, rel }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_support::{assert_close, ray};

    fn unit() -> Cuboid {
        Cuboid::from_center_size(Vec3::ZERO, Vec3::ONE)
    }

    #[test]
    fn hits_the_front_face() {
        let t = unit().intersect(&ray([0.1, 0.2, -3.0], [0.0, 0.0, 1.0]), f32::INFINITY);
        assert_close(t.unwrap(), 2.5);
        assert_eq!(unit().surface(Vec3::new(0.1, 0.2, -0.5)).normal, -Vec3::Z);
    }

    #[test]
    fn misses_beside_and_behind() {
        assert!(
            unit()
                .intersect(&ray([0.6, 0.0, -3.0], [0.0, 0.0, 1.0]), f32::INFINITY)
                .is_none()
        );
        assert!(
            unit()
                .intersect(&ray([0.0, 0.0, 3.0], [0.0, 0.0, 1.0]), f32::INFINITY)
                .is_none()
        );
        // Diagonal past a corner: enters the x slab after leaving the z slab.
        assert!(
            unit()
                .intersect(&ray([-2.0, 0.0, -0.4], [1.0, 0.0, -1.0]), f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn from_inside_hits_the_exit_face() {
        let t = unit().intersect(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY);
        assert_close(t.unwrap(), 0.5);
        assert_eq!(unit().surface(Vec3::new(0.5, 0.1, 0.1)).normal, Vec3::X);
    }

    #[test]
    fn grazing_in_a_face_plane_hits_the_closed_box() {
        // Parallel to z in the face plane x = 0.5: it meets the front face's edge.
        let t = unit().intersect(&ray([0.5, 0.0, -3.0], [0.0, 0.0, 1.0]), f32::INFINITY);
        assert_close(t.unwrap(), 2.5);
        // From inside, along a face: it leaves through the back face.
        let t = unit().intersect(&ray([-0.5, 0.1, 0.0], [0.0, 0.0, 1.0]), f32::INFINITY);
        assert_close(t.unwrap(), 0.5);
        // Just outside the face plane: a miss.
        assert!(
            unit()
                .intersect(&ray([0.5001, 0.0, -3.0], [0.0, 0.0, 1.0]), f32::INFINITY)
                .is_none()
        );
        // Parallel to a face, outside: a clean miss.
        assert!(
            unit()
                .intersect(&ray([0.0, 0.7, -3.0], [0.0, 0.0, 1.0]), f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn oblique_hit_on_the_top_face() {
        let b = Cuboid::from_center_size(Vec3::new(0.0, 0.96, 0.0), Vec3::new(2.0, 0.08, 1.1));
        let r = ray(
            [0.0, 3.0, 2.0],
            Vec3::new(0.0, -1.0, -1.0).normalize().into(),
        );
        let t = b.intersect(&r, f32::INFINITY).unwrap();
        assert_close(r.at(t).y, 1.0);
        assert_eq!(b.surface(r.at(t)).normal, Vec3::Y);
    }
}
