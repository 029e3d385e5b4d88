//! The Whitted step both tracers share (SPEC.md §1–§2): what a camera sample shoots, and
//! what a hit contributes — ambient light, a shadow feeler per light sample, and the
//! reflection, glossy and refraction rays it spawns with their weights. It hands each of
//! these to a [`Sink`]: the reference tracer's sink traces feelers and secondary rays at
//! once, by recursion; the packet tracer's writes them to queues and traces them later,
//! in batches. The decisions and formulas therefore exist once, and both tracers see the
//! same random numbers for the same path. The packet tracer also takes the steps of
//! [`shade`] for a whole packet at once (`packet::shade`): it calls the same functions
//! on lanes, adds the ambient light of its hits and the background of its misses to
//! their samples and writes the point lights' feelers and the rays [`bounce`] spawns to
//! its queues itself, as its sink would, so a change to `direct_light`,
//! [`light_sample`] or [`bounce`] must be made there too (`packet::shade`,
//! `packet::bounce_lanes`; [`light_geometry`], [`light_radiance`], [`split`],
//! [`survives`] and the random streams of the bounces are shared).

pub mod media;

pub use media::{MAX_NESTING, Media};

use wide::f32x4;

use crate::light::AreaLight;
use crate::math::lanes::{LaneMask, Lanes, V3};
use crate::math::sampling::phong_lobe;
use crate::math::{Ray, Rgb, SampleRng, Vec2, Vec3};
use crate::scene::{Hit, ObjectId, Scene};
use crate::shading::optics::{Filter, fresnel_lanes, reflect_lanes, refract_lanes};
use crate::shading::{Material, MaterialId, ambient_lanes, blinn_lanes, lambert_lanes};

/// A ray of a path: where it goes, how deep in the tree of rays it is, how much of what
/// it finds reaches the camera, which media it is travelling through and the random
/// stream it draws from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathRay {
    pub ray: Ray,
    pub depth: u32,
    /// The path's attenuation: the product of the reflectances, transmittances, Fresnel
    /// factors and Beer absorptions since the camera (not of the averaging over lens or
    /// glossy samples). Adaptive depth control ends the path when it is negligible.
    pub attenuation: Rgb,
    /// Whether the path has split into the samples of a glossy lobe; its later glossy
    /// bounces then follow one lobe sample each (see [`shade`]).
    pub split: bool,
    pub media: Media,
    /// The stream the path's random numbers come from, at its start: a path draws only
    /// from its forks (by bounce, light, lobe sample), never from it, so its key is all
    /// of it (all that the packet tracer's queues keep).
    pub rng: SampleRng,
}

impl PathRay {
    /// A secondary ray of this path that leaves along `ray` with attenuation `weight`,
    /// or none when adaptive depth control ends it there (`weight` times the path's
    /// attenuation below the scene's [`cutoff`](Scene::cutoff) in every channel).
    fn spawn(
        &self,
        scene: &Scene,
        ray: Ray,
        weight: Rgb,
        media: Media,
        rng: SampleRng,
    ) -> Option<PathRay> {
        let attenuation = self.attenuation * weight;
        survives::<f32>(attenuation.into(), scene.cutoff()).then_some(PathRay {
            ray,
            depth: self.depth + 1,
            attenuation,
            split: self.split,
            media,
            rng,
        })
    }
}

/// Whether paths of attenuation `attenuation` go on: adaptive depth control ends those
/// below `cutoff` ([`Scene::cutoff`]) in every channel.
#[inline(always)]
pub fn survives<L: Lanes>(attenuation: V3<L>, cutoff: f32) -> L::Mask {
    attenuation.max_coordinate().ge(L::splat(cutoff))
}

/// The random stream of the ray reflected (or of a glossy sample's ray) at a hit of a
/// path of stream `rng`.
#[inline(always)]
pub fn reflected_rng(rng: &SampleRng) -> SampleRng {
    rng.fork(stream::REFLECT)
}

/// The random stream of the ray refracted at a hit of a path of stream `rng`.
#[inline(always)]
pub fn refracted_rng(rng: &SampleRng) -> SampleRng {
    rng.fork(stream::REFRACT)
}

/// [`reflected_rng`] of the first `lanes` streams at once, as their keys' words
/// ([`SampleRng::fork_keys`]).
#[inline(always)]
pub fn reflected_rng_keys(keys: &[[u32; 16]; 2], lanes: usize) -> [[u32; 16]; 2] {
    SampleRng::fork_keys(keys, lanes, stream::REFLECT)
}

/// [`refracted_rng`] of the first `lanes` streams at once, as their keys' words.
#[inline(always)]
pub fn refracted_rng_keys(keys: &[[u32; 16]; 2], lanes: usize) -> [[u32; 16]; 2] {
    SampleRng::fork_keys(keys, lanes, stream::REFRACT)
}

/// Why a secondary ray was spawned (for the ray counts).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bounce {
    Reflection,
    Refraction,
}

/// Where a shading step puts what it finds. Every radiance handed over is already
/// weighted for the pixel sample's estimate by the step's own factors (Beer absorption,
/// reflectance, Fresnel, glossy and lens averaging); the sink multiplies by the weight of
/// the path that led there.
pub trait Sink {
    /// Radiance that arrives as it is (ambient light).
    fn radiance(&mut self, radiance: Rgb);
    /// Radiance that arrives unless something lies on `ray` before `distance`; the sink
    /// evaluates `radiance` when it needs it (a tracer that tests the feeler first may
    /// skip it for a blocked one).
    fn feeler(&mut self, ray: Ray, distance: f32, radiance: impl FnOnce() -> Rgb);
    /// The radiance along `path`, times `weight`, arrives.
    fn secondary(&mut self, path: PathRay, weight: Rgb, bounce: Bounce);

    /// A feeler from `at` to every point light of the scene. By default one
    /// [`Sink::feeler`] per light, in order ([`light_sample`]); a sink may instead keep
    /// each light's feelers apart, or light many points at once with
    /// [`light_geometry`] and [`light_radiance`].
    fn point_lights(&mut self, scene: &Scene, at: &LitPoint)
    where
        Self: Sized,
    {
        for light in &scene.lights {
            light_sample(at, light.position, light.color, self);
        }
    }

    /// A feeler from `at` to every sample of the area light `light` that shines on it
    /// ([`area_light_samples`], jittered by `jitter`). By default one [`Sink::feeler`] per
    /// sample, in order; a sink may instead light many samples at once with
    /// [`light_geometry`] and [`light_radiance`], skipping the samples [`light_sample`]
    /// skips: those whose light is behind the surface (`ns·l ≤ 0`).
    fn area_light(&mut self, at: &LitPoint, light: &AreaLight, jitter: SampleRng)
    where
        Self: Sized,
    {
        area_light_samples(light, jitter, |x| {
            if light.shines_on(x, at.p) {
                light_sample(at, x, light.sample_color(), self);
            }
        });
    }
}

/// The sample points of `light`, cell by cell (rows of cells in turn), each jittered by
/// the next two numbers of `jitter`.
pub fn area_light_samples(light: &AreaLight, mut jitter: SampleRng, mut f: impl FnMut(Vec3)) {
    for j in 0..light.samples {
        for i in 0..light.samples {
            f(light.sample_point(i, j, jitter.next_2d()));
        }
    }
}

/// What direct lighting needs of a shading point.
#[derive(Clone, Copy, Debug)]
pub struct LitPoint {
    pub p: Vec3,
    /// Where feelers start: `p` moved off the surface to the viewer's side.
    pub origin: Vec3,
    /// Shading normal, on the viewer's side.
    pub ns: Vec3,
    /// Towards the viewer.
    pub v: Vec3,
    pub diffuse: Rgb,
    pub specular: Rgb,
    pub shininess: f32,
    /// Beer absorption of the segment that reached the point; it scales all it sends.
    pub absorbed: Rgb,
}

/// The unit direction `l` from points `p` to light samples `x`, and their distance: the
/// offset times the distance's reciprocal (one division for the three coordinates).
#[inline(always)]
pub fn light_geometry<L: Lanes>(p: V3<L>, x: V3<L>) -> (V3<L>, L) {
    let to_light = x - p;
    let distance = to_light.length();
    (to_light.scale(L::splat(1.0) / distance), distance)
}

/// The radiance a light sample of colour `light` in direction `l` sends the viewer if
/// nothing blocks it: `absorbed ⊗ (Lambert + Blinn)`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn light_radiance<L: Lanes>(
    ns: V3<L>,
    l: V3<L>,
    v: V3<L>,
    diffuse: V3<L>,
    specular: V3<L>,
    shininess: L,
    light: V3<L>,
    absorbed: V3<L>,
) -> V3<L> {
    absorbed
        * (lambert_lanes(ns, l, diffuse, light) + blinn_lanes(ns, l, v, shininess, specular, light))
}

/// Labels of the random streams a sample and a shading point fork (see
/// [`SampleRng::fork`]).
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

/// The camera rays of one camera sample at `film` (pixel units, y down), each with its
/// weight in the sample's estimate: one ray for a pinhole ([`pinhole_path`]), else one
/// per lens sample, the mean of them.
pub fn camera_rays(scene: &Scene, film: Vec2, rng: SampleRng, mut emit: impl FnMut(PathRay, f32)) {
    let (s, camera) = (&scene.settings, &scene.camera);
    if camera.lens.is_pinhole() {
        let (path, weight) = pinhole_path(camera.generate_ray(film, s.width, s.height), rng);
        return emit(path, weight);
    }
    let weight = 1.0 / camera.lens.samples as f32;
    for j in 0..camera.lens.samples {
        let mut lens_rng = rng.fork(stream::LENS + j as u64);
        let ray = camera.generate_lens_ray(film, lens_rng.next_2d(), s.width, s.height);
        emit(camera_path(ray, lens_rng), weight);
    }
}

/// The path of a pinhole camera's one ray for the camera sample of random stream `rng`,
/// and its weight in the sample's estimate (all of it): `ray` is
/// [`crate::camera::Camera::generate_ray`]'s, or its lanes' (the same bits), so a
/// packet tracer may make the rays of many samples at once and still shoot what
/// [`camera_rays`] shoots.
pub fn pinhole_path(ray: Ray, rng: SampleRng) -> (PathRay, f32) {
    (camera_path(ray, pinhole_rng(&rng)), PINHOLE_WEIGHT)
}

/// The random stream of [`pinhole_path`]'s path for a sample of stream `rng`.
#[inline(always)]
pub fn pinhole_rng(rng: &SampleRng) -> SampleRng {
    rng.fork(stream::LENS)
}

/// The weight of a pinhole camera's ray in its sample's estimate: all of it.
pub const PINHOLE_WEIGHT: f32 = 1.0;

/// The path a camera ray starts, forking from the lens sample's stream `rng` (at its
/// start: what the lens sample drew is not the path's).
fn camera_path(ray: Ray, rng: SampleRng) -> PathRay {
    PathRay {
        ray,
        depth: 0,
        attenuation: Rgb::ONE,
        split: false,
        media: Media::default(),
        rng: rng.restarted(),
    }
}

/// The radiance of a ray that hits nothing: the background.
pub fn miss(scene: &Scene, ray: &Ray) -> Rgb {
    scene.background.radiance(ray.dir)
}

/// Where new rays leaving the surface at `p` start (SPEC.md §4, "shadow acne"): towards
/// the side of `n`, and towards the other side. `p` moves off the surface by a fixed
/// number of units in the last place of each coordinate, so by an amount that grows with
/// the point's distance from the origin exactly as its rounding error does — Wächter and
/// Binder's offset (Ray Tracing Gems, ch. 6). Coordinates within 1/32 of zero, whose ulps
/// are too fine, move by a small fixed distance instead. The two sides move by opposite
/// amounts, computed once, by [`offset_coordinates`] without a branch; for points in
/// lanes, or one point (`L = f32`), which moves its three coordinates at once, in the
/// lanes of one register.
#[inline(always)]
pub fn offset_points<L: Lanes>(p: V3<L>, n: V3<L>) -> (V3<L>, V3<L>) {
    if L::WIDTH == 1 {
        // One point: its three coordinates in the lanes of one register instead.
        let (mut pa, mut na) = ([0.0; 4], [0.0; 4]);
        for (i, (pc, nc)) in [(p.x, n.x), (p.y, n.y), (p.z, n.z)].into_iter().enumerate() {
            pc.store(&mut pa[i..]);
            nc.store(&mut na[i..]);
        }
        let (above, below) = offset_coordinates(f32x4::new(pa), f32x4::new(na));
        let lanes = |v: f32x4| {
            let a = v.to_array();
            V3::new(L::load(&a[0..]), L::load(&a[1..]), L::load(&a[2..]))
        };
        return (lanes(above), lanes(below));
    }
    let (x, y, z) = (
        offset_coordinates(p.x, n.x),
        offset_coordinates(p.y, n.y),
        offset_coordinates(p.z, n.z),
    );
    (V3::new(x.0, y.0, z.0), V3::new(x.1, y.1, z.1))
}

/// The rule of [`offset_points`] for one coordinate `p` of a point and `n` of its
/// normal, lane by lane: `p` moved towards the side of `n`, and away from it.
#[inline(always)]
pub fn offset_coordinates<L: Lanes>(p: L, n: L) -> (L, L) {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    let d = L::splat(FLOAT_SCALE) * n;
    let ulps = (L::splat(INT_SCALE) * n).trunc_int();
    let ulps = L::select_int(p.lt(L::splat(0.0)), -ulps, ulps);
    let bits = p.to_int_bits();
    let near = p.abs().lt(L::splat(ORIGIN));
    (
        L::select(near, p + d, L::from_int_bits(bits + ulps)),
        L::select(near, p - d, L::from_int_bits(bits - ulps)),
    )
}

/// Lambert + Blinn from a point light (or light sample) of colour `light` at `x`, as a
/// shadow feeler from the shading point; nothing when the light is behind the surface.
pub fn light_sample(at: &LitPoint, x: Vec3, light: Rgb, sink: &mut impl Sink) {
    let (l, distance) = light_geometry::<f32>(at.p.into(), x.into());
    let l = Vec3::from(l);
    if at.ns.dot(l) <= 0.0 {
        return; // the light is behind the surface: no feeler needed
    }
    sink.feeler(Ray::new(at.origin, l), distance, || {
        let [ns, l, v, diffuse, specular, light, absorbed] =
            [at.ns, l, at.v, at.diffuse, at.specular, light, at.absorbed].map(V3::from);
        light_radiance::<f32>(ns, l, v, diffuse, specular, at.shininess, light, absorbed).into()
    });
}

/// Ambient + Lambert + Blinn from every light sample the point sees (SPEC.md §2): point
/// lights, and each area light as n × n jittered point samples. The packet tracer's
/// lane-wise shading (`packet::shade`) takes these steps in the same order for each
/// ray, and fills each queue in the order of the rays.
fn direct_light(scene: &Scene, at: &LitPoint, rng: SampleRng, sink: &mut impl Sink) {
    sink.radiance(
        ambient_lanes::<f32>(at.absorbed.into(), scene.ambient, at.diffuse.into()).into(),
    );
    sink.point_lights(scene, at);
    area_lights(scene, at, rng, sink);
}

/// The feelers from `at` to the samples of every area light ([`Sink::area_light`]), the
/// jitter of each drawn from its own fork of the shading point's stream `rng`.
pub fn area_lights(scene: &Scene, at: &LitPoint, rng: SampleRng, sink: &mut impl Sink) {
    for (index, light) in scene.area_lights.iter().enumerate() {
        sink.area_light(at, light, rng.fork(stream::AREA_LIGHT + index as u64));
    }
}

/// The shading function (SPEC.md §2) at `hit`, the nearest hit of `path`: Beer's law over
/// the segment just travelled, direct light, then mirror or glossy reflection and
/// refraction (Bec, Fresnel, total internal reflection). In steps which a packet tracer
/// may take for many rays at once: what is at the hit ([`hit_point`]), the frame of the
/// ray's side ([`frame`], written over lanes, here one), the direct light
/// (`direct_light`), then the bounces ([`bounce`]).
pub fn shade(scene: &Scene, path: &PathRay, hit: Hit, sink: &mut impl Sink) {
    let h = hit_point(scene, path, hit);
    let f = frame::<f32>(
        h.p.into(),
        h.normal.into(),
        h.shading_normal.into(),
        path.ray.dir.into(),
    );
    let material = &scene.materials[h.material as usize];
    let lit = LitPoint {
        p: h.p,
        origin: f.above.into(),
        ns: f.ns.into(),
        v: f.v.into(),
        diffuse: h.diffuse,
        specular: material.specular,
        shininess: material.shininess,
        absorbed: h.absorbed,
    };
    direct_light(scene, &lit, path.rng, sink);
    bounce(scene, path, h.material, h.object, h.absorbed, &f, sink);
}

/// What is at the nearest hit of a path, whichever side the ray came from.
#[derive(Clone, Copy, Debug)]
pub struct HitPoint {
    pub material: MaterialId,
    pub object: ObjectId,
    pub p: Vec3,
    /// Unit outward geometric normal: it places new ray origins.
    pub normal: Vec3,
    /// Unit outward shading normal: the geometric one, or bump-mapped.
    pub shading_normal: Vec3,
    pub diffuse: Rgb,
    /// Beer's law over the segment just travelled, in the medium it travelled through.
    pub absorbed: Rgb,
}

/// The surface, material and absorption at `hit`, the nearest hit of `path`.
#[inline(always)]
pub fn hit_point(scene: &Scene, path: &PathRay, hit: Hit) -> HitPoint {
    let ray = &path.ray;
    let (material_id, object_id) = scene.objects.material(hit);
    let material = &scene.materials[material_id as usize];
    let surface = scene.objects.surface(ray, hit, material.needs_uv());
    let absorbed = absorption(scene, path, hit.t);
    let shading_normal = match &material.bump {
        None => surface.normal,
        Some(bump) => bump.shading_normal(&surface, || scene.objects.tangents(ray, hit)),
    };
    HitPoint {
        material: material_id,
        object: object_id,
        p: surface.point,
        normal: surface.normal,
        shading_normal,
        diffuse: scene.diffuse(material, surface.uv),
        absorbed,
    }
}

/// Beer's law over the segment of `path` up to `t`, in the medium it travels through.
#[inline(always)]
pub fn absorption(scene: &Scene, path: &PathRay, t: f32) -> Rgb {
    let length = segment_lengths::<f32>(t, path.ray.dir.into());
    absorption_in(scene, path.media.current(), length)
}

/// The lengths of the segments up to `t` of rays of direction `dir` (not unit length),
/// lane by lane.
#[inline(always)]
pub fn segment_lengths<L: Lanes>(t: L, dir: V3<L>) -> L {
    t * dir.length()
}

/// Beer's law over a segment of length `length` ([`segment_lengths`]) travelled
/// through the medium of material `medium` (`None`: the open, which absorbs nothing).
#[inline(always)]
pub fn absorption_in(scene: &Scene, medium: Option<MaterialId>, length: f32) -> Rgb {
    medium_filter(scene, medium).map_or(Rgb::ONE, |f| f.over(length))
}

/// The filter of the medium of material `medium`; `None` for the open.
#[inline(always)]
pub fn medium_filter(scene: &Scene, medium: Option<MaterialId>) -> Option<&Filter> {
    medium.map(|m| &scene.materials[m as usize].filter)
}

/// The shading frame at hit points in lanes, on the side each ray came from.
#[derive(Clone, Copy, Debug)]
pub struct Frame<L: Lanes> {
    /// Whether the ray came from outside (the side the outward normal points to).
    pub front: L::Mask,
    /// Geometric normal, on the ray's side.
    pub n: V3<L>,
    /// Shading normal, on the ray's side.
    pub ns: V3<L>,
    /// Towards the viewer.
    pub v: V3<L>,
    /// Where rays leaving on the ray's side start ([`offset_points`]).
    pub above: V3<L>,
    /// Where rays going through start.
    pub below: V3<L>,
}

/// The frame at points `p` of outward normals `normal` (geometric) and `shading_normal`,
/// hit by rays of direction `dir`: normals face the side the ray comes from.
#[inline(always)]
pub fn frame<L: Lanes>(p: V3<L>, normal: V3<L>, shading_normal: V3<L>, dir: V3<L>) -> Frame<L> {
    let front = normal.dot(dir).lt(L::splat(0.0));
    let side = L::select(front, L::splat(1.0), L::splat(-1.0));
    let n = normal.scale(side);
    let (above, below) = offset_points(p, n);
    Frame {
        front,
        n,
        ns: shading_normal.scale(side),
        v: V3::new(-dir.x, -dir.y, -dir.z),
        above,
        below,
    }
}

/// The rays `path` spawns at its hit point of frame `f`, below the depth limit:
/// mirror or glossy reflection and refraction (Bec, Fresnel, total internal reflection).
/// None unless the material reflects or transmits ([`Material::may_spawn`], which must
/// stay in step with this function).
/// `material` and `object` are the hit's ([`HitPoint`]), `absorbed` the Beer absorption
/// that reached it.
#[inline(always)]
pub fn bounce(
    scene: &Scene,
    path: &PathRay,
    material_id: MaterialId,
    object_id: ObjectId,
    absorbed: Rgb,
    f: &Frame<f32>,
    sink: &mut impl Sink,
) {
    if path.depth >= scene.settings.max_depth {
        return;
    }
    let material = &scene.materials[material_id as usize];
    let s = split::<f32>(path.ray.dir.into(), f, &Optics::of(material));
    let spawned = s.spawned(absorbed.into());
    if spawned.reflects {
        let weight = spawned.reflect_weight.into();
        let (origin, n, mirror) = (f.above.into(), f.n.into(), s.mirror.into());
        reflection(scene, origin, n, mirror, weight, path, material, sink);
    }
    if spawned.refracts {
        let mut media = path.media;
        media.cross(f.front, object_id, material_id);
        let weight = spawned.refract_weight.into();
        let ray = Ray::new(f.below.into(), Vec3::from(s.refracted).normalize());
        if let Some(refracted) = path.spawn(scene, ray, weight, media, refracted_rng(&path.rng)) {
            sink.secondary(refracted, weight, Bounce::Refraction);
        }
    }
}

/// What [`split`] needs of a material, in lanes (each lane its hit's material).
#[derive(Clone, Copy, Debug)]
pub struct Optics<L: Lanes> {
    pub reflect: V3<L>,
    pub transmit: L,
    pub ior: L,
    /// The lanes whose material splits by the Fresnel term.
    pub fresnel: L::Mask,
}

impl Optics<f32> {
    pub fn of(m: &Material) -> Optics<f32> {
        Optics {
            reflect: m.reflect.into(),
            transmit: m.transmit,
            ior: m.ior,
            fresnel: m.fresnel,
        }
    }
}

/// How hits split what they pass on between reflection and refraction, in lanes.
#[derive(Clone, Copy, Debug)]
pub struct Split<L: Lanes> {
    /// The mirror direction about the shading normal.
    pub mirror: V3<L>,
    /// The material's reflectance, plus the share of the transmitted weight that
    /// reflects: all of it under total internal reflection, the Fresnel share else.
    pub reflect_weight: V3<L>,
    /// The lanes that refract (a transmissive material, no total internal reflection),
    /// the refracted direction (not of unit length) and its weight.
    pub refracts: L::Mask,
    pub refracted: V3<L>,
    pub refract_weight: L,
}

/// The split at hits of frame `f` of rays of direction `dir` on materials `m` (SPEC.md
/// §2): mirror reflection, and for transmissive materials refraction by Bec's formula,
/// total internal reflection and the Fresnel term. Lane by lane the same bits as for
/// one ray.
#[inline(always)]
pub fn split<L: Lanes>(dir: V3<L>, f: &Frame<L>, m: &Optics<L>) -> Split<L> {
    let zero = L::splat(0.0);
    let mut s = Split {
        mirror: reflect_lanes(dir, f.ns),
        reflect_weight: m.reflect,
        refracts: zero.lt(zero),
        refracted: V3::new(zero, zero, zero),
        refract_weight: zero,
    };
    let transmissive = m.transmit.gt(zero);
    if !transmissive.any() {
        return s;
    }
    // η = n2/n1 across this surface; the material's ior is relative to outside.
    let eta = L::select(f.front, m.ior, L::splat(1.0) / m.ior);
    let (t, total) = refract_lanes(dir, f.ns, L::splat(1.0) / eta);
    // Only where it is used (for one ray, a branch).
    let fresnel = match (m.fresnel & !total).any() {
        true => fresnel_lanes(f.v.dot(f.ns), eta),
        false => zero,
    };
    let reflected = L::select(total, m.transmit, fresnel * m.transmit);
    let adds = transmissive & (total | m.fresnel);
    s.reflect_weight = V3::select(
        adds,
        m.reflect + V3::new(reflected, reflected, reflected),
        m.reflect,
    );
    s.refracts = transmissive & !total;
    s.refracted = t;
    s.refract_weight = L::select(
        m.fresnel,
        (L::splat(1.0) - fresnel) * m.transmit,
        m.transmit,
    );
    s
}

/// The rays a [`Split`] spawns, before adaptive depth control ([`survives`]).
#[derive(Clone, Copy, Debug)]
pub struct Spawned<L: Lanes> {
    /// The lanes that reflect (their reflectance is above 0 in some channel), and the
    /// reflection's weight: the reflectance times the absorption that reached the hit.
    pub reflects: L::Mask,
    pub reflect_weight: V3<L>,
    /// The lanes that refract with a weight above 0, and the refraction's weight.
    pub refracts: L::Mask,
    pub refract_weight: V3<L>,
}

impl<L: Lanes> Split<L> {
    /// What the split spawns at hits that Beer's law reached with `absorbed`.
    #[inline(always)]
    pub fn spawned(&self, absorbed: V3<L>) -> Spawned<L> {
        let (zero, t) = (L::splat(0.0), self.refract_weight);
        Spawned {
            reflects: self.reflect_weight.max_coordinate().gt(zero),
            reflect_weight: absorbed * self.reflect_weight,
            refracts: self.refracts & t.gt(zero),
            refract_weight: absorbed * V3::new(t, t, t),
        }
    }
}

/// `dir` if it leaves the surface on the side of `n`, else mirrored about the surface
/// plane: a bumped normal or a glossy lobe may point a reflection into the surface.
fn above(dir: Vec3, n: Vec3) -> Vec3 {
    above_lanes::<f32>(dir.into(), n.into()).into()
}

/// `above` lane by lane.
#[inline(always)]
pub fn above_lanes<L: Lanes>(dir: V3<L>, n: V3<L>) -> V3<L> {
    let d = dir.dot(n);
    V3::select(d.le(L::splat(0.0)), dir - n.scale(L::splat(2.0) * d), dir)
}

/// The reflected rays, of total weight `weight`: the mirror ray, or for a rough material
/// `glossy_samples` rays from the Phong lobe about the mirror direction, their mean
/// (SPEC.md §2, blurry reflections). Directions below the geometric surface are mirrored
/// back above the surface of geometric normal `n`; the rays start at `origin`.
///
/// A path splits into a lobe's samples at its first glossy bounce only; at later glossy
/// bounces each of the samples goes on as one ray drawn from the lobe, with the whole
/// weight — as in Cook's distributed ray tracing. Splitting at every bounce would
/// multiply the rays by `glossy_samples` per bounce (2⁶⁴ of them for two facing glossy
/// mirrors at depth 64), while the mean over the first split's samples already averages
/// the deeper lobes.
#[allow(clippy::too_many_arguments)]
fn reflection(
    scene: &Scene,
    origin: Vec3,
    n: Vec3,
    mirror: Vec3,
    weight: Rgb,
    path: &PathRay,
    material: &Material,
    sink: &mut impl Sink,
) {
    let reflected = |dir, rng: SampleRng| {
        let ray = Ray::new(origin, above(dir, n));
        path.spawn(scene, ray, weight, path.media, reflected_rng(&rng))
    };
    if !material.is_glossy() {
        if let Some(ray) = reflected(mirror, path.rng) {
            sink.secondary(ray, weight, Bounce::Reflection);
        }
        return;
    }
    let exponent = material.glossy_exponent();
    let samples = if path.split {
        1
    } else {
        material.glossy_samples
    };
    let share = weight / samples as f32;
    for k in 0..samples {
        let mut sample_rng = path.rng.fork(stream::GLOSSY + k as u64);
        let dir = phong_lobe(mirror, exponent, sample_rng.next_2d());
        if let Some(ray) = reflected(dir, sample_rng) {
            sink.secondary(PathRay { split: true, ..ray }, share, Bounce::Reflection);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference tracer copies a path ray with every ray it spawns ([`Media`] says
    /// why its nesting is kept small).
    #[test]
    fn a_path_ray_takes_96_bytes() {
        assert_eq!(std::mem::size_of::<PathRay>(), 96);
    }

    /// The split's weights are SPEC.md's: a Fresnel material reflects the share F of
    /// its transmittance (F from the Fresnel equations: 0.0892 at 60° into glass) and
    /// refracts 1 − F of it; under total internal reflection all of it reflects and
    /// nothing refracts; without the Fresnel term the fixed weights stay.
    #[test]
    fn the_split_shares_the_transmittance_by_the_fresnel_term() {
        let (sin, cos) = (60f32.to_radians().sin(), 60f32.to_radians().cos());
        let split_at = |dir: Vec3, reflect: f32, fresnel: bool| {
            let f = frame::<f32>(
                Vec3::ZERO.into(),
                Vec3::Y.into(),
                Vec3::Y.into(),
                dir.into(),
            );
            let m = Optics::<f32> {
                reflect: Vec3::splat(reflect).into(),
                transmit: 0.9,
                ior: 1.5,
                fresnel,
            };
            let s = split::<f32>(dir.into(), &f, &m);
            (Vec3::from(s.reflect_weight), s.refracts, s.refract_weight)
        };
        let close = |a: f32, b: f32| (a - b).abs() < 1e-4;
        // Into the glass at 60°.
        let (r, refracts, t) = split_at(Vec3::new(sin, -cos, 0.0), 0.0, true);
        assert!(refracts && close(t, (1.0 - 0.0892) * 0.9), "{t}");
        assert!(
            [r.x, r.y, r.z].iter().all(|&c| close(c, 0.0892 * 0.9)),
            "{r}"
        );
        // Out of it at 60°, beyond the critical angle (41.8°): all of it reflects.
        let (r, refracts, _) = split_at(Vec3::new(sin, cos, 0.0), 0.0, true);
        assert!(!refracts && r == Vec3::splat(0.9), "{r}");
        // Fixed weights without the Fresnel term.
        let (r, refracts, t) = split_at(Vec3::new(sin, -cos, 0.0), 0.1, false);
        assert!(refracts && t == 0.9 && r == Vec3::splat(0.1), "{r} {t}");
    }

    /// The split in the lanes of a packet gives each lane the bits it gives one ray:
    /// mirrors, glass with and without the Fresnel term, from outside and inside, total
    /// internal reflection among them, in packets of mixed materials.
    #[test]
    fn a_split_in_lanes_is_the_split_of_each_ray() {
        use wide::f32x8;
        /// A ray's direction, frame and material.
        type Case = (Vec3, Frame<f32>, Optics<f32>);
        let mut rng = SampleRng::new(5, 6, 7);
        let mut unit = || {
            let v = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            (2.0 * v - Vec3::ONE).normalize()
        };
        let materials = [
            (Vec3::splat(0.9), 0.0, 1.0, false),
            (Vec3::ZERO, 1.0, 1.5, true),
            (Vec3::splat(0.1), 0.9, 1.33, false),
            (Vec3::ZERO, 1.0, 1.0 / 1.5, true),
        ];
        let (mut total, mut refracted) = (0, 0);
        for packet in 0..200 {
            let lane = |i: usize| {
                let (dir, normal) = (unit(), unit());
                let f = frame::<f32>(Vec3::ONE.into(), normal.into(), normal.into(), dir.into());
                let (reflect, transmit, ior, fresnel) = materials[(packet + i * 3) % 4];
                let m = Optics::<f32> {
                    reflect: reflect.into(),
                    transmit,
                    ior,
                    fresnel,
                };
                (dir, f, m)
            };
            let rays: Vec<_> = (0..8).map(lane).collect();
            let column =
                |g: &dyn Fn(&Case) -> f32| f32x8::new(std::array::from_fn(|i| g(&rays[i])));
            let vector = |g: &dyn Fn(&Case) -> Vec3| {
                V3::new(
                    column(&|r| g(r).x),
                    column(&|r| g(r).y),
                    column(&|r| g(r).z),
                )
            };
            let mask = |g: &dyn Fn(&Case) -> bool| {
                column(&|r| if g(r) { 1.0 } else { 0.0 }).simd_gt(f32x8::splat(0.0))
            };
            let f = Frame::<f32x8> {
                front: mask(&|r| r.1.front),
                n: vector(&|r| r.1.n.into()),
                ns: vector(&|r| r.1.ns.into()),
                v: vector(&|r| r.1.v.into()),
                above: vector(&|r| r.1.above.into()),
                below: vector(&|r| r.1.below.into()),
            };
            let m = Optics::<f32x8> {
                reflect: vector(&|r| r.2.reflect.into()),
                transmit: column(&|r| r.2.transmit),
                ior: column(&|r| r.2.ior),
                fresnel: mask(&|r| r.2.fresnel),
            };
            let s = split(vector(&|r| r.0), &f, &m);
            let bits = |v: V3<f32x8>, i: usize| [v.x, v.y, v.z].map(|c| c.to_array()[i].to_bits());
            for (i, (dir, f, m)) in rays.iter().enumerate() {
                let one = split::<f32>((*dir).into(), f, m);
                let v = |v: V3<f32>| [v.x, v.y, v.z].map(f32::to_bits);
                assert_eq!(bits(s.mirror, i), v(one.mirror));
                assert_eq!(bits(s.reflect_weight, i), v(one.reflect_weight));
                assert_eq!(s.refracts.bits() >> i & 1 == 1, one.refracts);
                if one.refracts {
                    assert_eq!(bits(s.refracted, i), v(one.refracted));
                    let weight = s.refract_weight.to_array()[i];
                    assert_eq!(weight.to_bits(), one.refract_weight.to_bits());
                    refracted += 1;
                } else if m.transmit > 0.0 {
                    total += 1;
                }
            }
        }
        assert!(
            total > 20 && refracted > 200,
            "{total} total, {refracted} refracted"
        );
    }

    /// The offset against the rule written out one coordinate at a time, bit for bit,
    /// for one point and in the lanes of every packet width: near the origin and away
    /// from it, on both sides of zero, at ±0, for normals of every direction, huge and
    /// non-finite ones included.
    #[test]
    fn offset_points_move_each_coordinate_as_the_rule_says() {
        fn coordinate(p: f32, n: f32) -> (f32, f32) {
            if p.abs() < 1.0 / 32.0 {
                let d = n / 65536.0;
                return (p + d, p - d);
            }
            let ulps = (256.0 * n) as i32;
            let ulps = if p < 0.0 { ulps.wrapping_neg() } else { ulps };
            let moved = |u: i32| f32::from_bits((p.to_bits() as i32).wrapping_add(u) as u32);
            (moved(ulps), moved(ulps.wrapping_neg()))
        }
        let values = [
            0.0,
            -0.0,
            1e-30,
            -1e-30,
            1e-40,
            -1e-40,
            0.03125,
            -0.03125,
            0.03,
            -0.03,
            0.0313,
            -0.0313,
            0.5,
            -0.7,
            1.0,
            -1.0,
            3.75,
            -12.5,
            1e6,
            -3e7,
            1e30,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let mut rng = crate::math::SampleRng::new(1, 2, 3);
        let normals: Vec<f32> = (0..64)
            .map(|_| 2.0 * rng.next_f32() - 1.0)
            .chain([0.0, -0.0, 1.0, -1.0, 1e9, -1e9])
            .chain([f32::INFINITY, f32::NEG_INFINITY, f32::NAN])
            .collect();
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        let mut cases = Vec::new();
        for &p in &values {
            for n in normals.windows(3) {
                let (pv, nv) = (Vec3::new(p, -p, 0.5 * p), Vec3::new(n[0], n[1], n[2]));
                let (above, below) = offset_points::<f32>(pv.into(), nv.into());
                let (above, below): (Vec3, Vec3) = (above.into(), below.into());
                let want = [
                    coordinate(pv.x, nv.x),
                    coordinate(pv.y, nv.y),
                    coordinate(pv.z, nv.z),
                ];
                let above_want = Vec3::new(want[0].0, want[1].0, want[2].0);
                let below_want = Vec3::new(want[0].1, want[1].1, want[2].1);
                assert_eq!(bits(above), bits(above_want), "{pv} {nv}");
                assert_eq!(bits(below), bits(below_want), "{pv} {nv}");
                cases.push([pv, nv, above_want, below_want]);
            }
        }
        // The same cases in the lanes of every packet width: point, normal, and the
        // offsets wanted.
        fn lanes<L: Lanes>(cases: &[[Vec3; 4]]) {
            for chunk in cases.chunks(L::WIDTH) {
                // Vector `k` of the chunk's cases, in lanes.
                let vectors = |k: usize| {
                    let mut a = [[0.0; 16]; 3];
                    for (i, case) in chunk.iter().enumerate() {
                        (a[0][i], a[1][i], a[2][i]) = (case[k].x, case[k].y, case[k].z);
                    }
                    V3::new(L::load(&a[0]), L::load(&a[1]), L::load(&a[2]))
                };
                let (above, below) = offset_points::<L>(vectors(0), vectors(1));
                let lane = |v: V3<L>, i: usize| {
                    let mut a = [[0.0; 16]; 3];
                    v.x.store(&mut a[0]);
                    v.y.store(&mut a[1]);
                    v.z.store(&mut a[2]);
                    [a[0][i], a[1][i], a[2][i]].map(f32::to_bits)
                };
                for (i, [p, n, above_want, below_want]) in chunk.iter().enumerate() {
                    let what = format!("{p} {n}, {} lanes", L::WIDTH);
                    let want = |v: &Vec3| v.to_array().map(f32::to_bits);
                    assert_eq!(lane(above, i), want(above_want), "{what}");
                    assert_eq!(lane(below, i), want(below_want), "{what}");
                }
            }
        }
        lanes::<wide::f32x4>(&cases);
        lanes::<wide::f32x8>(&cases);
        lanes::<wide::f32x16>(&cases);
    }
}
