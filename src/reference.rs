//! The scalar reference tracer: SPEC.md §1–§2 written plainly, one ray at a time, by
//! recursion. It is the thesis's algorithm and the correctness oracle of the packet
//! tracer, so it favours being easy to check against the formulas over speed: every
//! ray tests every object (no acceleration structure, as in the thesis). The shading
//! step itself is [`whitted`]'s, shared with the packet tracer; this file only decides
//! the order — depth first, each feeler and secondary ray traced the moment it appears.
//!
//! Its arithmetic is the build's [`crate::math::Vec3`]: loop-written, hand-unrolled or
//! glam's ([`crate::math::vector`], the thesis's experiment).

use crate::geometry::Shape;
use crate::math::{Ray, Rgb, SampleRng, Vec2};
use crate::scene::{Hit, Kind, Object, Objects, Scene};
use crate::stats::RayCounts;
use crate::whitted::{self, Bounce, PathRay, Sink};

/// Tests `ray` against every object of one kind, keeping the nearest hit in `best`.
fn closest_of<S: Shape>(objects: &[Object<S>], kind: Kind, ray: &Ray, best: &mut Option<Hit>) {
    for (index, o) in objects.iter().enumerate() {
        let t_max = best.map_or(f32::INFINITY, |h| h.t);
        if let Some(t) = o.intersect(ray, t_max) {
            *best = Some(Hit {
                t,
                kind,
                index: index as u32,
            });
        }
    }
}

/// The nearest hit of `ray`, if any.
pub fn closest_hit(objects: &Objects, ray: &Ray) -> Option<Hit> {
    let mut best = None;
    closest_of(&objects.spheres, Kind::Sphere, ray, &mut best);
    closest_of(&objects.planes, Kind::Plane, ray, &mut best);
    closest_of(&objects.boxes, Kind::Box, ray, &mut best);
    closest_of(&objects.cylinders, Kind::Cylinder, ray, &mut best);
    closest_of(&objects.triangles, Kind::Triangle, ray, &mut best);
    best
}

/// Whether anything lies on `ray` before `t_max` (opaque shadows, as in the thesis).
pub fn occluded(objects: &Objects, ray: &Ray, t_max: f32) -> bool {
    fn any<S: Shape>(objects: &[Object<S>], ray: &Ray, t_max: f32) -> bool {
        objects.iter().any(|o| o.intersect(ray, t_max).is_some())
    }
    any(&objects.spheres, ray, t_max)
        || any(&objects.planes, ray, t_max)
        || any(&objects.boxes, ray, t_max)
        || any(&objects.cylinders, ray, t_max)
        || any(&objects.triangles, ray, t_max)
}

/// The sink of the recursive tracer: feelers are tested and secondary rays traced on the
/// spot, their radiance summed into `color`.
struct Recurse<'a> {
    scene: &'a Scene,
    counts: &'a mut RayCounts,
    color: Rgb,
}

impl Sink for Recurse<'_> {
    fn radiance(&mut self, radiance: Rgb) {
        self.color += radiance;
    }

    fn feeler(&mut self, ray: Ray, distance: f32, radiance: impl FnOnce() -> Rgb) {
        self.counts.shadow += 1;
        if !occluded(&self.scene.objects, &ray, distance) {
            self.color += radiance();
        }
    }

    fn secondary(&mut self, path: PathRay, weight: Rgb, bounce: Bounce) {
        match bounce {
            Bounce::Reflection => self.counts.reflection += 1,
            Bounce::Refraction => self.counts.refraction += 1,
        }
        self.color += weight * trace(self.scene, &path, self.counts);
    }
}

/// The radiance arriving along `path`.
fn trace(scene: &Scene, path: &PathRay, counts: &mut RayCounts) -> Rgb {
    let Some(hit) = closest_hit(&scene.objects, &path.ray) else {
        return whitted::miss(scene, &path.ray);
    };
    let mut sink = Recurse {
        scene,
        counts,
        color: Rgb::ZERO,
    };
    whitted::shade(scene, path, hit, &mut sink);
    sink.color
}

/// The radiance of one camera sample at `film` (pixel units, y down): the mean over the
/// lens samples (one for a pinhole), each a ray from a point on the lens.
pub fn render_sample(scene: &Scene, film: Vec2, rng: SampleRng, counts: &mut RayCounts) -> Rgb {
    let mut sum = Rgb::ZERO;
    whitted::camera_rays(scene, film, rng, |path, weight| {
        counts.primary += 1;
        sum += weight * trace(scene, &path, counts);
    });
    sum
}
