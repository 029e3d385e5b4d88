//! Cameras: a primary ray for a point on the film (SCENES.md conventions: y up, image
//! right = forward × up, vertical field of view, film y pointing down), through a pinhole
//! or a thin lens (depth of field: rays from points on the lens through the focal plane).

use crate::math::lanes::{Lanes, Rays, V3};
use crate::math::sampling::concentric_disk;
use crate::math::{Ray, Vec2, Vec3};

/// The thin lens in front of the film.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lens {
    /// Lens radius in metres; 0 is a pinhole.
    pub aperture: f32,
    /// Distance of the plane in focus, along the view direction.
    pub focus_distance: f32,
    /// Lens samples per camera sample; 1 for a pinhole, whose rays would all be the same
    /// (the scene loader ensures it, and the tracers shoot a pinhole's one ray).
    pub samples: u32,
}

impl Lens {
    pub const PINHOLE: Lens = Lens {
        aperture: 0.0,
        focus_distance: 1.0,
        samples: 1,
    };

    pub fn is_pinhole(&self) -> bool {
        self.aperture == 0.0
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Rays from the eye point through the image plane, which spans ±`half_height` (the
    /// tangent of half the vertical field of view) at unit distance; see
    /// [`Projection::perspective`].
    Perspective { half_height: f32 },
    /// Parallel rays along the view direction through a window `view_height` metres tall.
    Orthographic { view_height: f32 },
}

impl Projection {
    /// The perspective projection of a vertical field of view of `fov_degrees`.
    pub fn perspective(fov_degrees: f32) -> Projection {
        Projection::Perspective {
            half_height: (0.5 * fov_degrees.to_radians()).tan(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub projection: Projection,
    pub position: Vec3,
    /// Unit view direction, image right and image up (an orthonormal basis).
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    pub lens: Lens,
}

impl Camera {
    /// The camera at `position` looking at `look_at`. The caller (the scene loader)
    /// guarantees the two differ and `up` is not parallel to the view direction.
    pub fn look_at(projection: Projection, position: Vec3, look_at: Vec3, up: Vec3) -> Camera {
        let forward = (look_at - position).normalize();
        let right = forward.cross(up).normalize();
        Camera {
            projection,
            position,
            forward,
            right,
            up: right.cross(forward),
            lens: Lens::PINHOLE,
        }
    }

    /// The primary ray through `film`, a point in pixel units on a `width × height` image
    /// ((0,0) is the top-left corner of the top-left pixel, y down): one lane of
    /// [`Camera::generate_rays`].
    pub fn generate_ray(&self, film: Vec2, width: u32, height: u32) -> Ray {
        let rays = self.generate_rays::<f32>(film.x, film.y, width, height);
        Ray::new(rays.origin.into(), rays.dir.into())
    }

    /// The primary rays through the film points `(x, y)` of every lane (pixel units, y
    /// down). The film point maps to `s = (2x/width − 1)·aspect, t = 1 − 2y/height` on a
    /// window [−aspect, aspect] × [−1, 1]; a perspective ray leaves the eye along
    /// `forward + half_height·(s·right + t·up)`, normalised; an orthographic one leaves
    /// `position + ½·view_height·(s·right + t·up)` along `forward`. Each lane computes
    /// just this, so the bits are the same whatever the number of lanes.
    #[inline(always)]
    pub fn generate_rays<L: Lanes>(&self, x: L, y: L, width: u32, height: u32) -> Rays<V3<L>> {
        let (w, h) = (width as f32, height as f32);
        let aspect = L::splat(w / h);
        // The film point on a window [-aspect, aspect] × [-1, 1], y up.
        let sx = (L::splat(2.0) * x / L::splat(w) - L::splat(1.0)) * aspect;
        let sy = L::splat(1.0) - L::splat(2.0) * y / L::splat(h);
        let window = V3::broadcast(self.right).scale(sx) + V3::broadcast(self.up).scale(sy);
        let position = V3::broadcast(self.position);
        match self.projection {
            Projection::Perspective { half_height: half } => Rays {
                origin: position,
                dir: (V3::broadcast(self.forward) + window.scale(L::splat(half))).unit(),
            },
            Projection::Orthographic { view_height } => Rays {
                origin: position + window.scale(L::splat(0.5 * view_height)),
                dir: V3::broadcast(self.forward),
            },
        }
    }

    /// The ray through `film` from the point `lens` (in the unit square, mapped onto the
    /// lens disc) through the focal plane: every lens point's ray meets the pinhole ray
    /// where that crosses the plane `focus_distance` ahead, so that plane stays sharp.
    /// With a pinhole lens it is [`Camera::generate_ray`] exactly.
    pub fn generate_lens_ray(&self, film: Vec2, lens: Vec2, width: u32, height: u32) -> Ray {
        let pinhole = self.generate_ray(film, width, height);
        if self.lens.is_pinhole() {
            return pinhole;
        }
        let focus = pinhole.at(self.lens.focus_distance / pinhole.dir.dot(self.forward));
        let disk = self.lens.aperture * concentric_disk(lens);
        let origin = pinhole.origin + disk.x * self.right + disk.y * self.up;
        Ray::new(origin, (focus - origin).normalize())
    }

    /// The film point (pixel units, y down) whose primary ray passes through the world
    /// point `p`, or `None` when `p` is behind the camera: the inverse of
    /// [`Camera::generate_ray`], for tests and tools that look at known points.
    pub fn project(&self, p: Vec3, width: u32, height: u32) -> Option<Vec2> {
        let aspect = width as f32 / height as f32;
        let (sx, sy) = match self.projection {
            Projection::Perspective { half_height: half } => {
                let d = p - self.position;
                let depth = d.dot(self.forward);
                if depth <= 0.0 {
                    return None;
                }
                (
                    d.dot(self.right) / (depth * half),
                    d.dot(self.up) / (depth * half),
                )
            }
            Projection::Orthographic { view_height } => {
                let d = p - self.position;
                let half = 0.5 * view_height;
                (d.dot(self.right) / half, d.dot(self.up) / half)
            }
        };
        Some(Vec2::new(
            0.5 * (sx / aspect + 1.0) * width as f32,
            0.5 * (1.0 - sy) * height as f32,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(projection: Projection) -> Camera {
        Camera::look_at(projection, Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y)
    }

    #[test]
    fn centre_ray_looks_at_the_target() {
        let cam = camera(Projection::perspective(50.0));
        let ray = cam.generate_ray(Vec2::new(320.0, 240.0), 640, 480);
        assert!((ray.dir - -Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn top_edge_is_half_the_vertical_fov_up() {
        let cam = camera(Projection::perspective(60.0));
        let ray = cam.generate_ray(Vec2::new(320.0, 0.0), 640, 480);
        let angle = ray.dir.dot(Vec3::Y).asin().to_degrees();
        assert!((angle - 30.0).abs() < 1e-4, "{angle}");
        // Film x grows to image right, which is +x for a camera looking down −z.
        let right = cam.generate_ray(Vec2::new(640.0, 240.0), 640, 480);
        assert!(right.dir.x > 0.0);
    }

    #[test]
    fn projection_inverts_ray_generation() {
        for projection in [
            Projection::perspective(50.0),
            Projection::Orthographic { view_height: 3.0 },
        ] {
            let cam = Camera::look_at(projection, Vec3::new(1.0, 2.0, 6.0), Vec3::ZERO, Vec3::Y);
            let film = Vec2::new(123.5, 401.25);
            let ray = cam.generate_ray(film, 640, 480);
            let back = cam.project(ray.at(3.7), 640, 480).unwrap();
            assert!((back - film).length() < 1e-3, "{back} != {film}");
        }
    }

    #[test]
    fn lens_rays_meet_on_the_focal_plane() {
        let mut cam = camera(Projection::perspective(50.0));
        let film = Vec2::new(100.0, 300.0);
        let pinhole = cam.generate_ray(film, 640, 480);
        assert_eq!(
            cam.generate_lens_ray(film, Vec2::new(0.9, 0.1), 640, 480),
            pinhole
        );
        cam.lens = Lens {
            aperture: 0.2,
            focus_distance: 4.0,
            samples: 4,
        };
        let focus = pinhole.at(4.0 / pinhole.dir.dot(cam.forward));
        for lens in [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.9, 0.5),
            Vec2::new(0.5, 0.99),
        ] {
            let r = cam.generate_lens_ray(film, lens, 640, 480);
            assert!((r.origin - cam.position).length() <= 0.2 + 1e-6);
            let t = (focus - r.origin).dot(r.dir);
            assert!((r.at(t) - focus).length() < 1e-5);
        }
    }

    #[test]
    fn packets_of_rays_have_the_bits_of_single_rays() {
        use wide::f32x8;
        let xs: [f32; 8] = std::array::from_fn(|i| 0.37 + 91.3 * i as f32);
        let ys: [f32; 8] = std::array::from_fn(|i| 479.9 - 57.1 * i as f32);
        for projection in [
            Projection::perspective(37.0),
            Projection::Orthographic { view_height: 2.5 },
        ] {
            let cam = Camera::look_at(projection, Vec3::new(1.0, 2.0, 6.0), Vec3::ZERO, Vec3::Y);
            let rays = cam.generate_rays(f32x8::new(xs), f32x8::new(ys), 640, 480);
            let lanes = |v: V3<f32x8>| [v.x, v.y, v.z].map(|c| c.to_array());
            let (o, d) = (lanes(rays.origin), lanes(rays.dir));
            for i in 0..8 {
                let one = cam.generate_ray(Vec2::new(xs[i], ys[i]), 640, 480);
                for c in 0..3 {
                    assert_eq!(o[c][i].to_bits(), one.origin[c].to_bits(), "{projection:?}");
                    assert_eq!(d[c][i].to_bits(), one.dir[c].to_bits(), "{projection:?}");
                }
            }
        }
    }

    #[test]
    fn orthographic_rays_are_parallel() {
        let cam = camera(Projection::Orthographic { view_height: 2.0 });
        let a = cam.generate_ray(Vec2::new(0.0, 0.0), 640, 480);
        let b = cam.generate_ray(Vec2::new(640.0, 480.0), 640, 480);
        assert_eq!(a.dir, b.dir);
        assert!((a.origin - Vec3::new(-4.0 / 3.0, 1.0, 5.0)).length() < 1e-6);
        assert!((b.origin - Vec3::new(4.0 / 3.0, -1.0, 5.0)).length() < 1e-6);
    }
}
