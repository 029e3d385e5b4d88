//! The scalar reference tracer: SPEC.md §1–§2 written plainly, one ray at a time, by
//! recursion. It is the thesis's algorithm and the correctness oracle of the packet
//! tracer, so it favours being easy to check against the formulas over speed: every
//! ray tests every object (no acceleration structure, as in the thesis).

mod media;

use media::Media;

use crate::geometry::{Shape, Tangents};
use crate::math::sampling::phong_lobe;
use crate::math::{Ray, Rgb, SampleRng, Vec2, Vec3};
use crate::scene::model::WorldSurface;
use crate::scene::{Object, ObjectId, Objects, Scene};
use crate::shading::optics::{beer, fresnel, reflect, refract};
use crate::shading::{Material, MaterialId, blinn, lambert};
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

/// The world-space ∂p/∂u, ∂p/∂v of a hit (for bump maps).
fn tangents(objects: &Objects, ray: &Ray, hit: Hit) -> Tangents {
    match hit.kind {
        Kind::Sphere => objects.spheres[hit.index].tangents(ray, hit.t),
        Kind::Plane => objects.planes[hit.index].tangents(ray, hit.t),
        Kind::Box => objects.boxes[hit.index].tangents(ray, hit.t),
        Kind::Cylinder => objects.cylinders[hit.index].tangents(ray, hit.t),
        Kind::Triangle => objects.triangles[hit.index].tangents(ray, hit.t),
    }
}

/// How far new rays start off the surface (SPEC.md §4, "shadow acne"): a relative
/// offset, since f32 spacing grows with the magnitude of the hit point.
fn origin_offset(p: Vec3) -> f32 {
    1e-4 * (1.0 + p.abs().max_element())
}

/// Labels of the random streams a shading point forks (see [`SampleRng::fork`]).
mod stream {
    pub const REFLECT: u64 = 1;
    pub const REFRACT: u64 = 2;
    /// + the lens sample's index.
    pub const LENS: u64 = 1 << 32;
    /// + the area light's index.
    pub const AREA_LIGHT: u64 = 2 << 32;
    /// + the glossy sample's index.
    pub const GLOSSY: u64 = 3 << 32;
}

/// The radiance arriving along `ray`, a ray of recursion depth `depth` travelling
/// through `media` (the transmitting objects it is inside, innermost last), drawing its
/// random numbers from `rng`.
fn trace(
    scene: &Scene,
    ray: &Ray,
    depth: u32,
    media: Media,
    rng: SampleRng,
    counts: &mut RayCounts,
) -> Rgb {
    let Some(hit) = closest_hit(&scene.objects, ray) else {
        return scene.background.radiance(ray.dir);
    };
    // Beer's law over the segment just travelled, in the medium it travelled through.
    let absorbed = match media.current() {
        Some(m) => beer(scene.materials[m as usize].filter, hit.t * ray.dir.length()),
        None => Rgb::ONE,
    };
    absorbed * shade(scene, ray, hit, depth, media, rng, counts)
}

/// A point being shaded: where it is, which way it faces, where it is seen from.
#[derive(Clone, Copy, Debug)]
struct ShadingPoint {
    p: Vec3,
    /// Geometric normal on the side the ray came from; new rays start off it.
    n: Vec3,
    /// Shading normal (bumped), same side.
    ns: Vec3,
    /// Towards the viewer.
    v: Vec3,
    /// `p + offset` starts rays leaving on the ray's side, `p − offset` on the other.
    offset: Vec3,
}

/// Lambert + Blinn from a point light (or light sample) of colour `light` at `x`, if the
/// shadow feeler from the shading point reaches it.
fn light_sample(
    scene: &Scene,
    at: &ShadingPoint,
    x: Vec3,
    light: Rgb,
    diffuse: Rgb,
    material: &Material,
    counts: &mut RayCounts,
) -> Rgb {
    let to_light = x - at.p;
    let distance = to_light.length();
    let l = to_light / distance;
    if at.ns.dot(l) <= 0.0 {
        return Rgb::ZERO; // the light is behind the surface: no feeler needed
    }
    counts.shadow += 1;
    if occluded(&scene.objects, &Ray::new(at.p + at.offset, l), distance) {
        return Rgb::ZERO;
    }
    lambert(at.ns, l, diffuse, light)
        + blinn(at.ns, l, at.v, material.shininess, material.specular, light)
}

/// Ambient + Lambert + Blinn from every light sample the point sees (SPEC.md §2):
/// point lights, and each area light as n × n jittered point samples.
fn direct_light(
    scene: &Scene,
    at: &ShadingPoint,
    diffuse: Rgb,
    material: &Material,
    rng: SampleRng,
    counts: &mut RayCounts,
) -> Rgb {
    let mut color = scene.ambient * diffuse;
    for light in &scene.lights {
        color += light_sample(
            scene,
            at,
            light.position,
            light.color,
            diffuse,
            material,
            counts,
        );
    }
    for (index, light) in scene.area_lights.iter().enumerate() {
        let mut jitter = rng.fork(stream::AREA_LIGHT + index as u64);
        for j in 0..light.samples {
            for i in 0..light.samples {
                let x = light.sample_point(i, j, jitter.next_2d());
                if light.shines_on(x, at.p) {
                    color += light_sample(
                        scene,
                        at,
                        x,
                        light.sample_color(),
                        diffuse,
                        material,
                        counts,
                    );
                }
            }
        }
    }
    color
}

/// The shading function (SPEC.md §2): direct light, then mirror or glossy reflection and
/// refraction (Bec, Fresnel, total internal reflection).
#[allow(clippy::too_many_arguments)]
fn shade(
    scene: &Scene,
    ray: &Ray,
    hit: Hit,
    depth: u32,
    media: Media,
    rng: SampleRng,
    counts: &mut RayCounts,
) -> Rgb {
    let (surface, material_id, object_id) = resolve(&scene.objects, ray, hit);
    let material = &scene.materials[material_id as usize];
    let p = surface.point;
    // Normals face the side the ray comes from; `front` says whether that is outside.
    // `n` is geometric (it places new ray origins), `ns` the shading normal (bumped).
    let front = surface.normal.dot(ray.dir) < 0.0;
    let side = if front { 1.0 } else { -1.0 };
    let n = side * surface.normal;
    let ns = side
        * match &material.bump {
            None => surface.normal,
            Some(bump) => bump.shading_normal(&surface, || tangents(&scene.objects, ray, hit)),
        };
    let v = -ray.dir;
    let offset = origin_offset(p) * n;
    let at = ShadingPoint {
        p,
        n,
        ns,
        v,
        offset,
    };

    let diffuse = scene.diffuse(material, surface.uv);
    let mut color = direct_light(scene, &at, diffuse, material, rng, counts);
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
        match refract(ray.dir, ns, 1.0 / eta) {
            None => reflect_weight += Rgb::splat(material.transmit), // total internal reflection
            Some(t) if material.fresnel => {
                let f = fresnel(v.dot(ns), eta);
                reflect_weight += Rgb::splat(f * material.transmit);
                refraction = Some((t, (1.0 - f) * material.transmit));
            }
            Some(t) => refraction = Some((t, material.transmit)),
        }
    }

    if reflect_weight.max_element() > 0.0 {
        let mirror = reflect(ray.dir, ns);
        color +=
            reflect_weight * reflection(scene, &at, mirror, material, depth, media, rng, counts);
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
        let r = Ray::new(p - offset, t.normalize());
        color += weight
            * trace(
                scene,
                &r,
                depth + 1,
                inside,
                rng.fork(stream::REFRACT),
                counts,
            );
    }
    color
}

/// `dir` if it leaves the surface on the side of `n`, else mirrored about the surface
/// plane: a bumped normal or a glossy lobe may point a reflection into the surface.
fn above(dir: Vec3, n: Vec3) -> Vec3 {
    let d = dir.dot(n);
    if d <= 0.0 { dir - 2.0 * d * n } else { dir }
}

/// The radiance reflected towards the viewer, per unit reflect weight: the mirror ray, or
/// for a rough material the mean of `glossy_samples` rays from the Phong lobe about the
/// mirror direction (SPEC.md §2, blurry reflections). Directions below the geometric
/// surface are mirrored back above it.
#[allow(clippy::too_many_arguments)]
fn reflection(
    scene: &Scene,
    at: &ShadingPoint,
    mirror: Vec3,
    material: &Material,
    depth: u32,
    media: Media,
    rng: SampleRng,
    counts: &mut RayCounts,
) -> Rgb {
    let (origin, n) = (at.p + at.offset, at.n);
    if material.roughness == 0.0 {
        counts.reflection += 1;
        let r = Ray::new(origin, above(mirror, n));
        return trace(
            scene,
            &r,
            depth + 1,
            media,
            rng.fork(stream::REFLECT),
            counts,
        );
    }
    let exponent = material.glossy_exponent();
    let mut sum = Rgb::ZERO;
    for k in 0..material.glossy_samples {
        let mut sample_rng = rng.fork(stream::GLOSSY + k as u64);
        let dir = above(phong_lobe(mirror, exponent, sample_rng.next_2d()), n);
        counts.reflection += 1;
        sum += trace(
            scene,
            &Ray::new(origin, dir),
            depth + 1,
            media,
            sample_rng.fork(stream::REFLECT),
            counts,
        );
    }
    sum / material.glossy_samples as f32
}

/// The radiance of one camera sample at `film` (pixel units, y down): the mean over the
/// lens samples (one for a pinhole), each a ray from a point on the lens.
pub fn render_sample(scene: &Scene, film: Vec2, rng: SampleRng, counts: &mut RayCounts) -> Rgb {
    let s = &scene.settings;
    let lens = &scene.camera.lens;
    let mut sum = Rgb::ZERO;
    for j in 0..lens.samples {
        let mut lens_rng = rng.fork(stream::LENS + j as u64);
        let ray = if lens.is_pinhole() {
            scene.camera.generate_ray(film, s.width, s.height)
        } else {
            scene
                .camera
                .generate_lens_ray(film, lens_rng.next_2d(), s.width, s.height)
        };
        counts.primary += 1;
        sum += trace(scene, &ray, 0, Media::default(), lens_rng, counts);
    }
    sum / lens.samples as f32
}
