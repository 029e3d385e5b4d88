//! Spheres by Haines' geometric test (SPEC.md §4), uv by latitude and longitude.

use std::f32::consts::PI;

use super::{LaneSurface, MISS, Shape, Surface, Tangents};
use crate::math::lanes::{LaneMask, Lanes, Rays, V3};
use crate::math::spherical::latlong_from_direction;
use crate::math::vector::{Vector, ray_in};
use crate::math::{Ray, Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
}

/// Haines' test on lanes of rays against the sphere of centre `center` and squared radius
/// `r2`: each lane's nearest `t` in `(0, t_max)`, or [`MISS`]. Written for a direction of
/// any length `|d|² = a`: with `a = 1` the lines are exactly SPEC.md's (`s = l·d`,
/// `m² = l² − s²`, `q = √(r² − m²)`); in general `a·m² = a l² − s²` and
/// `t = (s ∓ √(a r² − a m²)) / a`. A sphere behind the origin (`s < 0`, origin outside) or
/// beside the ray (`a m² > a r²`) misses; when every lane does, the kernel stops there.
#[inline(always)]
pub fn hit<L: Lanes, V: Vector<L>>(center: V, r2: L, rays: &Rays<V>, t_max: L) -> L {
    let d = rays.dir;
    let a = d.length_squared();
    let l = center - rays.origin;
    let s = l.dot(d);
    let l2 = l.length_squared();
    let outside = l2.gt(r2);
    let behind = s.lt(L::splat(0.0)) & outside;
    let m2a = a * l2 - s * s;
    let ar2 = a * r2;
    let live = !(behind | m2a.gt(ar2));
    if !live.any() {
        return L::splat(MISS); // skip the square root and division
    }
    let q = (ar2 - m2a).sqrt();
    let t = L::select(outside, s - q, s + q) / a;
    let found = live & t.gt(L::splat(0.0)) & t.lt(t_max);
    L::select(found, t, L::splat(MISS))
}

/// The unit normal `(p − c)/r` at points `p` on the sphere of centre `center`, as
/// `p − c` normalised the way glam's `normalize` does (each coordinate times `1/|·|`):
/// `p` lies on the sphere only to rounding, so `|p − c|` is the `r` that makes the
/// normal unit, and one division serves the three coordinates.
#[inline(always)]
pub fn normal<L: Lanes, V: Vector<L>>(center: V, p: V) -> V {
    let d = p - center;
    let rcp = L::splat(1.0) / d.length_squared().sqrt();
    V::new(d.x() * rcp, d.y() * rcp, d.z() * rcp)
}

impl Shape for Sphere {
    fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let t = hit(self.center, self.radius * self.radius, &ray_in(ray), t_max);
        (t < MISS).then_some(t)
    }

    /// Normal `(p − c)/r`; uv by longitude and latitude of the normal, as a globe is
    /// seen from outside: `u` runs once around the y axis, ½ at −z and growing towards −x
    /// (counter-clockwise seen from above, so images are not mirrored), `v` from the north
    /// pole (+y, v = 0) to the south pole (v = 1). It is the lat-long mapping of the normal
    /// ([`latlong_from_direction`], made for looking out from inside) with u reversed
    /// ([`globe_u`](crate::math::spherical::globe_u), which the cylinder's side takes).
    fn surface(&self, p: Vec3) -> Surface {
        let normal = self.normal(p);
        let ll = latlong_from_direction(normal);
        Surface {
            normal,
            // `globe_u(normal.x, normal.z)`, from the u just found (the same bits).
            uv: Vec2::new(1.0 - ll.x, ll.y),
        }
    }

    fn normal(&self, p: Vec3) -> Vec3 {
        normal(self.center, p)
    }

    /// The normal only: the uv of a globe take an arc tangent and cosine lane by lane.
    fn surface_lanes<L: Lanes>(&self, p: V3<L>, with_uv: bool) -> Option<LaneSurface<L>> {
        let center = V3::broadcast(self.center);
        (!with_uv).then(|| LaneSurface {
            normal: normal(center, p),
            u: L::splat(0.0),
            v: L::splat(0.0),
        })
    }

    /// u turns the longitude φ by 2π, v the polar angle θ (from +y) by π.
    fn tangents(&self, p: Vec3) -> Tangents {
        let n = self.normal(p);
        let d = n * self.radius;
        let rho = (d.x * d.x + d.z * d.z).sqrt();
        if rho < 1e-6 * self.radius {
            return Tangents::any(n); // a pole
        }
        Tangents {
            dpdu: 2.0 * PI * Vec3::new(d.z, 0.0, -d.x),
            dpdv: PI * Vec3::new(d.y * d.x / rho, -rho, d.y * d.z / rho),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_support::{assert_close, ray};

    const UNIT: Sphere = Sphere {
        center: Vec3::ZERO,
        radius: 1.0,
    };

    #[test]
    fn hits_the_near_side_from_outside() {
        let t = UNIT.intersect(&ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]), f32::INFINITY);
        assert_close(t.unwrap(), 4.0);
    }

    #[test]
    fn misses_beside_and_behind() {
        assert!(
            UNIT.intersect(&ray([0.0, 1.5, -5.0], [0.0, 0.0, 1.0]), f32::INFINITY)
                .is_none()
        );
        assert!(
            UNIT.intersect(&ray([0.0, 0.0, 5.0], [0.0, 0.0, 1.0]), f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn grazing_ray_touches_at_the_tangent_point() {
        let t = UNIT.intersect(&ray([0.0, 1.0, -5.0], [0.0, 0.0, 1.0]), f32::INFINITY);
        assert_close(t.unwrap(), 5.0);
    }

    #[test]
    fn from_inside_hits_the_far_side() {
        let t = UNIT.intersect(&ray([0.0, 0.0, 0.5], [0.0, 0.0, 1.0]), f32::INFINITY);
        assert_close(t.unwrap(), 0.5);
    }

    #[test]
    fn t_max_bounds_the_search() {
        assert!(
            UNIT.intersect(&ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]), 3.9)
                .is_none()
        );
    }

    #[test]
    fn unnormalised_direction_gives_the_same_point() {
        let r = ray([0.3, 0.2, -5.0], [0.0, 0.0, 4.0]);
        let t = UNIT.intersect(&r, f32::INFINITY).unwrap();
        assert_close(r.at(t).length(), 1.0);
        assert!(r.at(t).z < 0.0);
    }

    #[test]
    fn tangents_follow_the_uv_parametrisation() {
        let p = Vec3::new(0.6, 0.0, -0.8);
        let (s, t) = (UNIT.surface(p), UNIT.tangents(p));
        // Moving along dp/du by a small du changes u by du (and v not at all).
        let du = 1e-3;
        let s2 = UNIT.surface((p + du * t.dpdu).normalize());
        assert!((s2.uv.x - s.uv.x - du).abs() < 1e-5 && (s2.uv.y - s.uv.y).abs() < 1e-5);
        let s3 = UNIT.surface((p + du * t.dpdv).normalize());
        assert!((s3.uv.y - s.uv.y - du).abs() < 1e-5 && (s3.uv.x - s.uv.x).abs() < 1e-5);
        // Both tangents lie in the tangent plane (the bump map orients their cross product).
        assert!(t.dpdu.dot(s.normal).abs() < 1e-5 && t.dpdv.dot(s.normal).abs() < 1e-5);
    }

    #[test]
    fn normal_and_uv_at_the_poles_and_equator() {
        let s = UNIT.surface(Vec3::Y);
        assert_eq!(s.normal, Vec3::Y);
        assert_close(s.uv.y, 0.0);
        let s = UNIT.surface(Vec3::X);
        assert_close(s.uv.x, 0.25);
        assert_close(s.uv.y, 0.5);
        let s = UNIT.surface(-Vec3::Z);
        assert_close(s.uv.x, 0.5);
    }

    #[test]
    fn images_read_left_to_right_seen_from_outside() {
        // From a viewer on the −z side (image right = −x) and one on the +x side (image
        // right = −z), u grows towards the right of the image.
        let at = |x: f32, z: f32| UNIT.surface(Vec3::new(x, 0.0, z).normalize()).uv.x;
        assert!(at(-0.1, -1.0) > at(0.0, -1.0) && at(0.0, -1.0) > at(0.1, -1.0));
        assert!(at(1.0, -0.1) > at(1.0, 0.0) && at(1.0, 0.0) > at(1.0, 0.1));
    }
}
