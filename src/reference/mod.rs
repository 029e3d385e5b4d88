//! The scalar reference tracer: SPEC.md §1–§2 written plainly, one ray at a time, by
//! recursion. It is the thesis's algorithm and the correctness oracle of the packet
//! tracer, so it favours being easy to check against the formulas over speed: every
//! ray tests every object (no acceleration structure, as in the thesis).

mod media;

use media::Media;

use crate::geometry::Shape;
use crate::math::{Ray, Rgb, Vec2};
use crate::scene::model::WorldSurface;
use crate::scene::{Object, ObjectId, Objects, Scene};
use crate::shading::optics::{beer, fresnel, reflect, refract};
use crate::shading::{MaterialId, blinn, lambert};
use crate::stats::RayCounts;

/// The nearest hit of a ray: which object, and where along the ray.
#[derive(Clone, Copy, Debug)]
struct Hit {
    t: f32,
    kind: Kind,
    index: usize,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Sphere,
    Plane,
    Box,
    Cylinder,
    Triangle,
}

/// Tests `ray` against every object of one kind, keeping the nearest hit in `best`.
fn closest_of<S: Shape>(objects: &[Object<S>], kind: Kind, ray: &Ray, best: &mut Option<Hit>) {
    for (index, o) in objects.iter().enumerate() {
        let t_max = best.map_or(f32::INFINITY, |h| h.t);
        if let Some(t) = o.intersect(ray, t_max) {
            *best = Some(Hit { t, kind, index });
        }
    }
}

fn closest_hit(objects: &Objects, ray: &Ray) -> Option<Hit> {
    let mut best = None;
    closest_of(&objects.spheres, Kind::Sphere, ray, &mut best);
    closest_of(&objects.planes, Kind::Plane, ray, &mut best);
    closest_of(&objects.boxes, Kind::Box, ray, &mut best);
    closest_of(&objects.cylinders, Kind::Cylinder, ray, &mut best);
    closest_of(&objects.triangles, Kind::Triangle, ray, &mut best);
    best
}

/// Whether anything lies on `ray` before `t_max` (opaque shadows, as in the thesis).
fn occluded(objects: &Objects, ray: &Ray, t_max: f32) -> bool {
    fn any<S: Shape>(objects: &[Object<S>], ray: &Ray, t_max: f32) -> bool {
        objects.iter().any(|o| o.intersect(ray, t_max).is_some())
    }
    any(&objects.spheres, ray, t_max)
        || any(&objects.planes, ray, t_max)
        || any(&objects.boxes, ray, t_max)
        || any(&objects.cylinders, ray, t_max)
        || any(&objects.triangles, ray, t_max)
}

/// The world surface, material and object id of a hit.
fn resolve(objects: &Objects, ray: &Ray, hit: Hit) -> (WorldSurface, MaterialId, ObjectId) {
    fn get<S: Shape>(o: &Object<S>, ray: &Ray, t: f32) -> (WorldSurface, MaterialId, ObjectId) {
        (o.surface(ray, t), o.material, o.id)
    }
    match hit.kind {
        Kind::Sphere => get(&objects.spheres[hit.index], ray, hit.t),
        Kind::Plane => get(&objects.planes[hit.index], ray, hit.t),
        Kind::Box => get(&objects.boxes[hit.index], ray, hit.t),
        Kind::Cylinder => get(&objects.cylinders[hit.index], ray, hit.t),
        Kind::Triangle => get(&objects.triangles[hit.index], ray, hit.t),
    }
}

/// How far new rays start off the surface (SPEC.md §4, "shadow acne"): a relative
/// offset, since f32 spacing grows with the magnitude of the hit point.
fn origin_offset(p: crate::math::Vec3) -> f32 {
    1e-4 * (1.0 + p.abs().max_element())
}

/// The radiance arriving along `ray`, a ray of recursion depth `depth` travelling
/// through `media` (the transmitting objects it is inside, innermost last).
fn trace(scene: &Scene, ray: &Ray, depth: u32, media: Media, counts: &mut RayCounts) -> Rgb {
    let Some(hit) = closest_hit(&scene.objects, ray) else {
        return scene.background.radiance(ray.dir);
    };
    // Beer's law over the segment just travelled, in the medium it travelled through.
    let absorbed = match media.current() {
        Some(m) => beer(scene.materials[m as usize].filter, hit.t * ray.dir.length()),
        None => Rgb::ONE,
    };
    absorbed * shade(scene, ray, hit, depth, media, counts)
}

/// The shading function (SPEC.md §2): ambient + Lambert + Blinn per visible light, then
/// mirror reflection and refraction (Bec, Fresnel, total internal reflection).
fn shade(
    scene: &Scene,
    ray: &Ray,
    hit: Hit,
    depth: u32,
    media: Media,
    counts: &mut RayCounts,
) -> Rgb {
    let (surface, material_id, object_id) = resolve(&scene.objects, ray, hit);
    let material = &scene.materials[material_id as usize];
    let p = surface.point;
    // Normals face the side the ray comes from; `front` says whether that is outside.
    let front = surface.normal.dot(ray.dir) < 0.0;
    let n = if front {
        surface.normal
    } else {
        -surface.normal
    };
    let v = -ray.dir;
    let eps = origin_offset(p);

    let diffuse = scene.diffuse(material, surface.uv);
    let mut color = scene.ambient * diffuse;
    for light in &scene.lights {
        let to_light = light.position - p;
        let distance = to_light.length();
        let l = to_light / distance;
        if n.dot(l) <= 0.0 {
            continue; // the light is behind the surface: no feeler needed
        }
        counts.shadow += 1;
        if occluded(&scene.objects, &Ray::new(p + eps * n, l), distance) {
            continue;
        }
        color += lambert(n, l, diffuse, light.color);
        color += blinn(n, l, v, material.shininess, material.specular, light.color);
    }
    if depth >= scene.settings.max_depth {
        return color;
    }

    // Split the transmitted weight between reflection and refraction.
    let mut reflect_weight = material.reflect;
    let mut refraction = None;
    if material.is_transmissive() {
        // η = n2/n1 across this surface; the material's ior is relative to outside.
        let eta = if front {
            material.ior
        } else {
            1.0 / material.ior
        };
        match refract(ray.dir, n, 1.0 / eta) {
            None => reflect_weight += Rgb::splat(material.transmit), // total internal reflection
            Some(t) if material.fresnel => {
                let f = fresnel(v.dot(n), eta);
                reflect_weight += Rgb::splat(f * material.transmit);
                refraction = Some((t, (1.0 - f) * material.transmit));
            }
            Some(t) => refraction = Some((t, material.transmit)),
        }
    }

    if reflect_weight.max_element() > 0.0 {
        counts.reflection += 1;
        let r = Ray::new(p + eps * n, reflect(ray.dir, n));
        color += reflect_weight * trace(scene, &r, depth + 1, media, counts);
    }
    if let Some((t, weight)) = refraction
        && weight > 0.0
    {
        counts.refraction += 1;
        let inside = if front {
            media.entered(object_id, material_id)
        } else {
            media.left(object_id)
        };
        let r = Ray::new(p - eps * n, t.normalize());
        color += weight * trace(scene, &r, depth + 1, inside, counts);
    }
    color
}

/// The radiance of one camera sample at `film` (pixel units, y down).
pub fn render_sample(scene: &Scene, film: Vec2, counts: &mut RayCounts) -> Rgb {
    let s = &scene.settings;
    let ray = scene.camera.generate_ray(film, s.width, s.height);
    counts.primary += 1;
    trace(scene, &ray, 0, Media::default(), counts)
}

/// The colour of pixel (x, y): the box-filtered mean of its sampler's samples.
/// `positions` is scratch space, reused across pixels.
pub fn render_pixel(
    scene: &Scene,
    x: u32,
    y: u32,
    positions: &mut Vec<Vec2>,
    counts: &mut RayCounts,
) -> Rgb {
    let s = &scene.settings;
    let pixel = y as u64 * s.width as u64 + x as u64;
    s.sampler.positions(pixel, s.seed, positions);
    let corner = Vec2::new(x as f32, y as f32);
    let sum: Rgb = positions
        .iter()
        .map(|&q| render_sample(scene, corner + q, counts))
        .sum();
    sum / positions.len() as f32
}
