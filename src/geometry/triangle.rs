//! Triangles, two-sided, by the watertight ray–triangle test (Woop, Benthin and Wald
//! 2013) rather than SPEC.md §4's Möller–Trumbore, which can let a ray slip between two
//! triangles through their shared edge.

use super::{MISS, Shape, Surface, Tangents};
use crate::math::lanes::{LaneMask, Lanes, Rays};
use crate::math::vector::{Vector, ray_in};
use crate::math::{Ray, Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub v0: Vec3,
    pub v1: Vec3,
    pub v2: Vec3,
    /// Per-vertex texture coordinates, interpolated by the barycentrics.
    pub uv: [Vec2; 3],
}

impl Triangle {
    pub fn new(v0: Vec3, v1: Vec3, v2: Vec3) -> Triangle {
        Triangle {
            v0,
            v1,
            v2,
            uv: [Vec2::ZERO, Vec2::X, Vec2::Y],
        }
    }

    /// Twice the area; zero for a degenerate triangle.
    pub fn double_area(&self) -> f32 {
        (self.v1 - self.v0).cross(self.v2 - self.v0).length()
    }
}

/// Lanes of rays against the triangle `v0 v1 v2` by the watertight test of Woop, Benthin
/// and Wald (JCGT 2013), in place of SPEC.md's Möller–Trumbore: each ray's frame puts its
/// dominant axis last and shears its direction onto that axis, the vertices are moved
/// into that frame, and the three 2D edge functions `U, V, W` decide. Two triangles that
/// share an edge evaluate its edge function from the same transformed vertices, in
/// opposite order, so their signs are exact negations — no ray passes between them, even
/// through a shared edge or vertex (a zero counts as inside for both). A hit needs `U, V,
/// W` of one sign and `t = (U z_a + V z_b + W z_c)/(U + V + W)` in `(0, t_max)`, else
/// [`MISS`]. Both faces hit (no culling); a zero-area triangle (`U + V + W = 0`) misses.
#[inline(always)]
pub fn hit<L: Lanes, V: Vector<L>>(v0: V, v1: V, v2: V, rays: &Rays<V>, t_max: L) -> L {
    let zero = L::splat(0.0);
    let d = rays.dir;
    let (ax, ay, az) = (d.x().abs(), d.y().abs(), d.z().abs());
    // The dominant axis becomes z; x and y follow it cyclically.
    let z_is_x = ax.ge(ay) & ax.ge(az);
    let z_is_y = !z_is_x & ay.ge(az);
    let permute = |v: V| {
        let (x, y, z) = (v.x(), v.y(), v.z());
        (
            L::select(z_is_x, y, L::select(z_is_y, z, x)),
            L::select(z_is_x, z, L::select(z_is_y, x, y)),
            L::select(z_is_x, x, L::select(z_is_y, y, z)),
        )
    };
    let (dx, dy, dz) = permute(d);
    let (sx, sy, sz) = (dx / dz, dy / dz, L::splat(1.0) / dz);
    // A vertex relative to the origin, sheared so the ray runs along +z from (0, 0).
    let vertex = |v: V| {
        let (x, y, z) = permute(v - rays.origin);
        (x - sx * z, y - sy * z, sz * z)
    };
    let (ax, ay, az) = vertex(v0);
    let (bx, by, bz) = vertex(v1);
    let (cx, cy, cz) = vertex(v2);
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let negative = u.lt(zero) | v.lt(zero) | w.lt(zero);
    let positive = u.gt(zero) | v.gt(zero) | w.gt(zero);
    let inside = !(negative & positive);
    if !inside.any() {
        return L::splat(MISS);
    }
    let det = u + v + w;
    let t = (u * az + v * bz + w * cz) / det;
    let found = inside & det.ne(zero) & t.gt(zero) & t.lt(t_max);
    L::select(found, t, L::splat(MISS))
}

impl Shape for Triangle {
    fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let t = hit(self.v0, self.v1, self.v2, &ray_in(ray), t_max);
        (t < MISS).then_some(t)
    }

    /// Normal `e1 × e2` (counter-clockwise vertices face the viewer); uv interpolated
    /// from the vertices by the barycentrics of `p`.
    fn surface(&self, p: Vec3) -> Surface {
        let e1 = self.v1 - self.v0;
        let e2 = self.v2 - self.v0;
        let w = p - self.v0;
        let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let (dw1, dw2) = (w.dot(e1), w.dot(e2));
        let denom = d11 * d22 - d12 * d12;
        let b1 = (d22 * dw1 - d12 * dw2) / denom;
        let b2 = (d11 * dw2 - d12 * dw1) / denom;
        let b0 = 1.0 - b1 - b2;
        Surface {
            normal: self.normal(p),
            uv: b0 * self.uv[0] + b1 * self.uv[1] + b2 * self.uv[2],
        }
    }

    fn normal(&self, _p: Vec3) -> Vec3 {
        (self.v1 - self.v0).cross(self.v2 - self.v0).normalize()
    }

    /// `p = v0 + Δu·dpdu + Δv·dpdv` along both edges: a 2×2 system in the uv deltas.
    fn tangents(&self, _p: Vec3) -> Tangents {
        let e1 = self.v1 - self.v0;
        let e2 = self.v2 - self.v0;
        let (duv1, duv2) = (self.uv[1] - self.uv[0], self.uv[2] - self.uv[0]);
        let det = duv1.x * duv2.y - duv1.y * duv2.x;
        if det.abs() < 1e-12 {
            return Tangents::any(e1.cross(e2).normalize());
        }
        Tangents {
            dpdu: (duv2.y * e1 - duv1.y * e2) / det,
            dpdv: (duv1.x * e2 - duv2.x * e1) / det,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_support::{assert_close, ray};

    fn tri() -> Triangle {
        Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y)
    }

    #[test]
    fn hits_inside_from_the_front() {
        let t = tri().intersect(&ray([0.25, 0.25, 2.0], [0.0, 0.0, -1.0]), f32::INFINITY);
        assert_close(t.unwrap(), 2.0);
        let s = tri().surface(Vec3::new(0.25, 0.5, 0.0));
        assert_eq!(s.normal, Vec3::Z);
        assert!((s.uv - Vec2::new(0.25, 0.5)).length() < 1e-6);
        // Default uv (0,0), (1,0), (0,1) at v0, v1, v2: dp/du = e1, dp/dv = e2.
        let t = tri().tangents(Vec3::new(0.25, 0.5, 0.0));
        assert_eq!((t.dpdu, t.dpdv), (Vec3::X, Vec3::Y));
    }

    #[test]
    fn back_faces_are_hit_too() {
        let t = tri().intersect(&ray([0.25, 0.25, -2.0], [0.0, 0.0, 1.0]), f32::INFINITY);
        assert_close(t.unwrap(), 2.0);
    }

    #[test]
    fn edges_and_vertices_count_as_inside() {
        for (x, y) in [(0.5, 0.0), (0.0, 0.5), (0.5, 0.5), (0.0, 0.0), (1.0, 0.0)] {
            let r = ray([x, y, 1.0], [0.0, 0.0, -1.0]);
            assert!(tri().intersect(&r, f32::INFINITY).is_some(), "({x}, {y})");
        }
    }

    #[test]
    fn outside_each_edge_misses() {
        for (x, y) in [(0.5, -0.01), (-0.01, 0.5), (0.51, 0.51)] {
            let r = ray([x, y, 1.0], [0.0, 0.0, -1.0]);
            assert!(tri().intersect(&r, f32::INFINITY).is_none(), "({x}, {y})");
        }
    }

    #[test]
    fn parallel_and_behind_miss() {
        let parallel = ray([0.2, 0.2, 1.0], [1.0, 0.0, 0.0]);
        assert!(tri().intersect(&parallel, f32::INFINITY).is_none());
        let behind = ray([0.2, 0.2, 1.0], [0.0, 0.0, 1.0]);
        assert!(tri().intersect(&behind, f32::INFINITY).is_none());
    }
}
