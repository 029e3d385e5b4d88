//! Infinite planes `n·x + d = 0` (SPEC.md §4), uv in metres along two in-plane axes.

use super::{LaneSurface, MISS, Shape, Surface, Tangents};
use crate::math::lanes::{Lanes, Rays, V3};
use crate::math::vector::{Vector, ray_in};
use crate::math::{Ray, Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vec3,
    /// `d` of `n·x + d = 0`.
    pub d: f32,
    /// In-plane axes for uv: `u_axis ⟂ n`, `v_axis = u_axis × n`. For the floor (n = +y)
    /// they are +x and +z, so uv = (x, z) as SCENES.md's checker rule expects.
    pub u_axis: Vec3,
    pub v_axis: Vec3,
}

impl Plane {
    /// The plane through `point` with (not necessarily unit) normal `normal`.
    pub fn new(normal: Vec3, point: Vec3) -> Plane {
        let normal = normal.normalize();
        // +x projected into the plane, or +z where the normal is (nearly) x.
        let reference = if normal.x.abs() < 0.9 {
            Vec3::X
        } else {
            Vec3::Z
        };
        let u_axis = (reference - reference.dot(normal) * normal).normalize();
        Plane {
            normal,
            d: -normal.dot(point),
            u_axis,
            v_axis: u_axis.cross(normal),
        }
    }
}

/// Lanes of rays against the plane `n·x + d = 0`: `t = −(n·o + d)/(n·d)` where it lies in
/// `(0, t_max)`, else [`MISS`]; a ray parallel to the plane (`n·d = 0`) misses.
#[inline(always)]
pub fn hit<L: Lanes, V: Vector<L>>(normal: V, d: L, rays: &Rays<V>, t_max: L) -> L {
    let denom = normal.dot(rays.dir);
    let t = -(normal.dot(rays.origin) + d) / denom;
    let found = denom.ne(L::splat(0.0)) & t.gt(L::splat(0.0)) & t.lt(t_max);
    L::select(found, t, L::splat(MISS))
}

/// The uv of points `p` on a plane: metres along its in-plane axes.
#[inline(always)]
pub fn uv<L: Lanes, V: Vector<L>>(u_axis: V, v_axis: V, p: V) -> (L, L) {
    (p.dot(u_axis), p.dot(v_axis))
}

impl Shape for Plane {
    fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let t = hit(self.normal, self.d, &ray_in(ray), t_max);
        (t < MISS).then_some(t)
    }

    fn surface(&self, p: Vec3) -> Surface {
        let (u, v) = uv(self.u_axis, self.v_axis, p);
        Surface {
            normal: self.normal,
            uv: Vec2::new(u, v),
        }
    }

    fn normal(&self, _p: Vec3) -> Vec3 {
        self.normal
    }

    fn surface_lanes<L: Lanes>(&self, p: V3<L>, with_uv: bool) -> Option<LaneSurface<L>> {
        let (u, v) = match with_uv {
            true => uv(V3::broadcast(self.u_axis), V3::broadcast(self.v_axis), p),
            false => (L::splat(0.0), L::splat(0.0)),
        };
        Some(LaneSurface {
            normal: V3::broadcast(self.normal),
            u,
            v,
        })
    }

    fn tangents(&self, _p: Vec3) -> Tangents {
        Tangents {
            dpdu: self.u_axis,
            dpdv: self.v_axis,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_support::{assert_close, ray};

    fn floor() -> Plane {
        Plane::new(Vec3::Y, Vec3::ZERO)
    }

    #[test]
    fn hits_from_above_and_below() {
        let down = floor().intersect(&ray([0.0, 2.0, 0.0], [0.0, -1.0, 0.0]), f32::INFINITY);
        assert_close(down.unwrap(), 2.0);
        let up = floor().intersect(&ray([0.0, -3.0, 0.0], [0.0, 1.0, 0.0]), f32::INFINITY);
        assert_close(up.unwrap(), 3.0);
    }

    #[test]
    fn parallel_ray_misses() {
        assert!(
            floor()
                .intersect(&ray([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
                .is_none()
        );
        // ... even when it lies in the plane.
        assert!(
            floor()
                .intersect(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn plane_behind_the_origin_misses() {
        assert!(
            floor()
                .intersect(&ray([0.0, 2.0, 0.0], [0.0, 1.0, 0.0]), f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn offset_plane_and_oblique_ray() {
        let p = Plane::new(Vec3::new(0.0, 0.0, 2.0), Vec3::new(0.0, 0.0, 1.0));
        let r = ray([0.0, 0.0, -1.0], [0.0, 0.6, 0.8]);
        assert_close(p.intersect(&r, f32::INFINITY).unwrap(), 2.5);
    }

    #[test]
    fn floor_uv_is_x_and_z() {
        let s = floor().surface(Vec3::new(1.25, 0.0, -3.5));
        assert_eq!(s.normal, Vec3::Y);
        assert_eq!(s.uv, Vec2::new(1.25, -3.5));
    }
}
