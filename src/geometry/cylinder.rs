//! Cylinders about the y axis: the quadratic `(o_x + t d_x)² + (o_z + t d_z)² = r²` kept
//! inside the height range, and (unless open) two cap discs (SPEC.md §4).

use std::f32::consts::PI;

use super::{MISS, Shape, Surface, Tangents};
use crate::math::lanes::{Lanes, Rays};
use crate::math::spherical::globe_u;
use crate::math::vector::{Vector, ray_in};
use crate::math::{Ray, Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    pub center: Vec3,
    pub radius: f32,
    /// Half the height: the side spans `center.y ± half_height`.
    pub half_height: f32,
    /// An open cylinder is a tube: no caps.
    pub open: bool,
}

/// Lanes of rays against the cylinder about the y axis through `center`, of squared
/// radius `r2` and half height `half_height`: the side is the quadratic
/// `(o_x + t d_x)² + (o_z + t d_z)² = r²` inside the height range, solved by the
/// numerically stable pair of roots (no cancellation in `−b ± √disc`); the caps (unless
/// `open`) are the planes `y = ±h` inside the disc. The nearest `t` in `(0, t_max)`, else
/// [`MISS`].
#[inline(always)]
pub fn hit<L: Lanes, V: Vector<L>>(
    center: V,
    r2: L,
    half_height: L,
    open: bool,
    rays: &Rays<V>,
    t_max: L,
) -> L {
    let zero = L::splat(0.0);
    let o = rays.origin - center;
    let d = rays.dir;
    let mut best = t_max;

    // Side: a t² + b t + c = 0 in the xz plane.
    let a = d.x() * d.x() + d.z() * d.z();
    let b = L::splat(2.0) * (o.x() * d.x() + o.z() * d.z());
    let c = o.x() * o.x() + o.z() * o.z() - r2;
    let disc = b * b - L::splat(4.0) * a * c;
    let side = a.gt(zero) & disc.ge(zero);
    let q = L::splat(-0.5) * (b + b.signum() * disc.sqrt());
    let (t0, t1) = (q / a, L::select(q.ne(zero), c / q, -q / a));
    let swap = t0.gt(t1);
    let (near, far) = (L::select(swap, t1, t0), L::select(swap, t0, t1));
    let within = |t: L| (o.y() + t * d.y()).abs().le(half_height);
    let near_ok = side & near.gt(zero) & near.lt(best) & within(near);
    let far_ok = side & !near_ok & far.gt(zero) & far.lt(best) & within(far);
    best = L::select(near_ok, near, L::select(far_ok, far, best));

    // Caps: the planes y = ±h, inside the disc x² + z² ≤ r².
    if !open {
        let sloped = d.y().ne(zero);
        for cap in [-half_height, half_height] {
            let t = (cap - o.y()) / d.y();
            let (x, z) = (o.x() + t * d.x(), o.z() + t * d.z());
            let ok = sloped & t.gt(zero) & t.lt(best) & (x * x + z * z).le(r2);
            best = L::select(ok, t, best);
        }
    }
    L::select(best.lt(t_max), best, L::splat(MISS))
}

impl Shape for Cylinder {
    fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let t = hit(
            self.center,
            self.radius * self.radius,
            self.half_height,
            self.open,
            &ray_in(ray),
            t_max,
        );
        (t < MISS).then_some(t)
    }

    /// Side or cap, whichever surface `p` lies closer to (relative to its size); uv:
    /// around the axis (as on a sphere seen from outside: ½ at −z, growing towards −x)
    /// and down the side from the top, or across the cap disc.
    fn surface(&self, p: Vec3) -> Surface {
        let o = p - self.center;
        let uv = if self.on_side(o) {
            Vec2::new(globe_u(o.x, o.z), 0.5 - 0.5 * o.y / self.half_height)
        } else {
            Vec2::new(0.5 + 0.5 * o.x / self.radius, 0.5 + 0.5 * o.z / self.radius)
        };
        Surface {
            normal: self.normal(p),
            uv,
        }
    }

    fn normal(&self, p: Vec3) -> Vec3 {
        let o = p - self.center;
        if self.on_side(o) {
            let radial = (o.x * o.x + o.z * o.z).sqrt();
            let normal = Vec3::new(o.x, 0.0, o.z) / radial;
            // On the axis itself (no side point) the normal is undefined: say +y.
            if normal.is_finite() { normal } else { Vec3::Y }
        } else {
            Vec3::new(0.0, o.y.signum(), 0.0)
        }
    }

    fn tangents(&self, p: Vec3) -> Tangents {
        let o = p - self.center;
        if self.on_side(o) {
            Tangents {
                dpdu: 2.0 * PI * Vec3::new(o.z, 0.0, -o.x),
                dpdv: Vec3::new(0.0, -2.0 * self.half_height, 0.0),
            }
        } else {
            Tangents {
                dpdu: Vec3::new(2.0 * self.radius, 0.0, 0.0),
                dpdv: Vec3::new(0.0, 0.0, 2.0 * self.radius),
            }
        }
    }
}

impl Cylinder {
    /// Whether the point `o` (relative to the centre) is on the side rather than a cap.
    fn on_side(&self, o: Vec3) -> bool {
        let radial = (o.x * o.x + o.z * o.z).sqrt();
        let side_off = (radial - self.radius).abs() / self.radius;
        let cap_off = (o.y.abs() - self.half_height).abs() / self.half_height;
        self.open || side_off <= cap_off
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_support::{assert_close, ray};

    fn unit(open: bool) -> Cylinder {
        Cylinder {
            center: Vec3::ZERO,
            radius: 1.0,
            half_height: 0.5,
            open,
        }
    }

    #[test]
    fn hits_the_side() {
        let t = unit(false).intersect(&ray([0.0, 0.2, -5.0], [0.0, 0.0, 1.0]), f32::INFINITY);
        assert_close(t.unwrap(), 4.0);
        let s = unit(false).surface(Vec3::new(0.0, 0.2, -1.0));
        assert!((s.normal - -Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn height_range_cuts_the_side() {
        assert!(
            unit(true)
                .intersect(&ray([0.0, 0.6, -5.0], [0.0, 0.0, 1.0]), f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn caps_close_the_ends() {
        let down = ray([0.3, 3.0, 0.2], [0.0, -1.0, 0.0]);
        assert_close(unit(false).intersect(&down, f32::INFINITY).unwrap(), 2.5);
        assert_eq!(
            unit(false).surface(Vec3::new(0.3, 0.5, 0.2)).normal,
            Vec3::Y
        );
        // Beside the disc: no cap hit.
        let beside = ray([1.3, 3.0, 0.0], [0.0, -1.0, 0.0]);
        assert!(unit(false).intersect(&beside, f32::INFINITY).is_none());
    }

    #[test]
    fn open_tube_is_seen_through_its_ends() {
        // Straight down the axis of an open tube: no side hit, no cap.
        let down = ray([0.0, 3.0, 0.0], [0.0, -1.0, 0.0]);
        assert!(unit(true).intersect(&down, f32::INFINITY).is_none());
        // Slanted into the open top: meets the inside wall.
        let slant = ray([0.0, 1.5, 0.0], [0.5, -1.0, 0.0]);
        let t = unit(true).intersect(&slant, f32::INFINITY).unwrap();
        assert_close(slant.at(t).x, 1.0);
        assert!(slant.at(t).y.abs() <= 0.5);
    }

    #[test]
    fn from_inside_hits_the_wall_or_the_cap() {
        let t = unit(false).intersect(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY);
        assert_close(t.unwrap(), 1.0);
        let t = unit(false).intersect(&ray([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]), f32::INFINITY);
        assert_close(t.unwrap(), 0.5);
    }

    #[test]
    fn grazing_the_side_is_a_tangent_hit_or_a_miss() {
        // Tangent to the side at x = 1: a double root, t = 5.
        let r = ray([1.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
        assert_close(unit(false).intersect(&r, f32::INFINITY).unwrap(), 5.0);
        assert!(
            unit(false)
                .intersect(&ray([1.0001, 0.0, -5.0], [0.0, 0.0, 1.0]), f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn cylinder_behind_the_origin_misses() {
        assert!(
            unit(false)
                .intersect(&ray([0.0, 0.0, 5.0], [0.0, 0.0, 1.0]), f32::INFINITY)
                .is_none()
        );
        assert!(
            unit(false)
                .intersect(&ray([0.0, 3.0, 0.0], [0.0, 1.0, 0.0]), f32::INFINITY)
                .is_none()
        );
    }
}
