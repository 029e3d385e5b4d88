//! The validated scene both tracers render: objects grouped by primitive kind (one list
//! per kind, no per-object dynamic dispatch), each with its world transform and material.

use std::sync::Arc;

use crate::background::Background;
use crate::camera::Camera;
use crate::geometry::{
    Cuboid, Cylinder, LaneSurface, Plane, Shape, Sphere, Surface, Tangents, Triangle,
};
use crate::light::{AreaLight, PointLight};
use crate::math::lanes::{Lanes, Rays, V3};
use crate::math::{Ray, Rgb, Transform, Vec2, Vec3};
use crate::sampler::Sampler;
use crate::shading::bump::{Bump, BumpPattern};
use crate::shading::{Material, MaterialId};
use crate::texture::{ImageMap, Texture};

/// A unique index of an object over all kinds (for the stack of media a ray is inside).
pub type ObjectId = u32;

/// A primitive placed in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Object<S> {
    pub shape: S,
    /// Object-to-world; `None` when the primitive is given in world space.
    pub transform: Option<Transform>,
    pub material: MaterialId,
    pub id: ObjectId,
}

/// The surface at a world-space hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldSurface {
    pub point: Vec3,
    /// Unit outward (geometric) normal in world space.
    pub normal: Vec3,
    pub uv: Vec2,
}

impl<S: Shape> Object<S> {
    /// The nearest hit `0 < t < t_max` of the world-space `ray`; intersected in object
    /// space, where `t` means the same as in world space.
    #[inline(always)] // the innermost call of every traversal loop
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        match &self.transform {
            None => self.shape.intersect(ray, t_max),
            Some(xf) => self.shape.intersect(&xf.ray_to_object(ray), t_max),
        }
    }

    /// The world-space surface where `ray` meets the object at `t`; its uv are (0, 0)
    /// unless `with_uv` asks for them.
    #[inline(always)]
    pub fn surface(&self, ray: &Ray, t: f32, with_uv: bool) -> WorldSurface {
        let at = |p| match with_uv {
            true => self.shape.surface(p),
            false => Surface {
                normal: self.shape.normal(p),
                uv: Vec2::ZERO,
            },
        };
        match &self.transform {
            None => {
                let point = ray.at(t);
                let Surface { normal, uv } = at(point);
                WorldSurface { point, normal, uv }
            }
            Some(xf) => {
                let local = xf.ray_to_object(ray).at(t);
                let Surface { normal, uv } = at(local);
                WorldSurface {
                    point: xf.point_to_world(local),
                    normal: xf.normal_to_world(normal),
                    uv,
                }
            }
        }
    }

    /// [`Object::surface`] where rays in lanes meet the object at `t`, for an object in
    /// world space whose shape has a lane-wise surface ([`Shape::surface_lanes`]).
    #[inline(always)]
    pub fn surface_lanes<L: Lanes>(
        &self,
        rays: &Rays<V3<L>>,
        t: L,
        with_uv: bool,
    ) -> Option<(V3<L>, LaneSurface<L>)> {
        if self.transform.is_some() {
            return None;
        }
        let point = rays.at(t);
        Some((point, self.shape.surface_lanes(point, with_uv)?))
    }

    /// ∂p/∂u and ∂p/∂v in world space where `ray` meets the object at `t`.
    pub fn tangents(&self, ray: &Ray, t: f32) -> Tangents {
        match &self.transform {
            None => self.shape.tangents(ray.at(t)),
            Some(xf) => {
                let Tangents { dpdu, dpdv } = self.shape.tangents(xf.ray_to_object(ray).at(t));
                Tangents {
                    dpdu: xf.vector_to_world(dpdu),
                    dpdv: xf.vector_to_world(dpdv),
                }
            }
        }
    }
}

/// All objects of a scene, one list per primitive kind.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Objects {
    pub spheres: Vec<Object<Sphere>>,
    pub planes: Vec<Object<Plane>>,
    pub boxes: Vec<Object<Cuboid>>,
    pub cylinders: Vec<Object<Cylinder>>,
    pub triangles: Vec<Object<Triangle>>,
}

/// The five primitive kinds, one list each in [`Objects`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Sphere,
    Plane,
    Box,
    Cylinder,
    Triangle,
}

/// The nearest hit of a ray: which object (by kind and index in its list), and where
/// along the ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub kind: Kind,
    pub index: u32,
}

impl Objects {
    /// The material and object id of the object of `hit`.
    #[inline(always)]
    pub fn material(&self, hit: Hit) -> (MaterialId, ObjectId) {
        fn get<S>(o: &Object<S>) -> (MaterialId, ObjectId) {
            (o.material, o.id)
        }
        let i = hit.index as usize;
        match hit.kind {
            Kind::Sphere => get(&self.spheres[i]),
            Kind::Plane => get(&self.planes[i]),
            Kind::Box => get(&self.boxes[i]),
            Kind::Cylinder => get(&self.cylinders[i]),
            Kind::Triangle => get(&self.triangles[i]),
        }
    }

    /// The world surface where `ray` meets the object of `hit` (uv only `with_uv`).
    #[inline(always)]
    pub fn surface(&self, ray: &Ray, hit: Hit, with_uv: bool) -> WorldSurface {
        let (i, t) = (hit.index as usize, hit.t);
        match hit.kind {
            Kind::Sphere => self.spheres[i].surface(ray, t, with_uv),
            Kind::Plane => self.planes[i].surface(ray, t, with_uv),
            Kind::Box => self.boxes[i].surface(ray, t, with_uv),
            Kind::Cylinder => self.cylinders[i].surface(ray, t, with_uv),
            Kind::Triangle => self.triangles[i].surface(ray, t, with_uv),
        }
    }

    /// The world points and surface where rays in lanes meet object `index` of `kind`
    /// at `t`, if that has a lane-wise surface ([`Object::surface_lanes`]).
    #[inline(always)]
    pub fn surface_lanes<L: Lanes>(
        &self,
        kind: Kind,
        index: u32,
        rays: &Rays<V3<L>>,
        t: L,
        with_uv: bool,
    ) -> Option<(V3<L>, LaneSurface<L>)> {
        let i = index as usize;
        match kind {
            Kind::Sphere => self.spheres[i].surface_lanes(rays, t, with_uv),
            Kind::Plane => self.planes[i].surface_lanes(rays, t, with_uv),
            Kind::Box => self.boxes[i].surface_lanes(rays, t, with_uv),
            Kind::Cylinder => self.cylinders[i].surface_lanes(rays, t, with_uv),
            Kind::Triangle => self.triangles[i].surface_lanes(rays, t, with_uv),
        }
    }

    /// The world-space ∂p/∂u, ∂p/∂v where `ray` meets the object of `hit` (for bump maps).
    pub fn tangents(&self, ray: &Ray, hit: Hit) -> Tangents {
        let i = hit.index as usize;
        match hit.kind {
            Kind::Sphere => self.spheres[i].tangents(ray, hit.t),
            Kind::Plane => self.planes[i].tangents(ray, hit.t),
            Kind::Box => self.boxes[i].tangents(ray, hit.t),
            Kind::Cylinder => self.cylinders[i].tangents(ray, hit.t),
            Kind::Triangle => self.triangles[i].tangents(ray, hit.t),
        }
    }

    pub fn len(&self) -> usize {
        self.spheres.len()
            + self.planes.len()
            + self.boxes.len()
            + self.cylinders.len()
            + self.triangles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Each object's material, kind by kind.
    pub fn materials(&self) -> impl Iterator<Item = MaterialId> + '_ {
        fn of<S>(objects: &[Object<S>]) -> impl Iterator<Item = MaterialId> + '_ {
            objects.iter().map(|o| o.material)
        }
        of(&self.spheres)
            .chain(of(&self.planes))
            .chain(of(&self.boxes))
            .chain(of(&self.cylinders))
            .chain(of(&self.triangles))
    }
}

/// How linear radiance becomes display values for 8-bit output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ToneMap {
    /// Clamp to [0, 1] (times the exposure).
    Clamp { exposure: f32 },
    /// Reinhard's `L/(1+L)` on luminance after the exposure (SCENES.md, HDR scenes).
    Reinhard { exposure: f32 },
}

/// The largest radiance or colour channel a scene may give (lights, ambient, background,
/// texels, specular): sums of such values along a path of any allowed depth stay far
/// from `f32::MAX`, so no pixel overflows to infinity.
pub const MAX_RADIANCE: f32 = 1e9;

/// Image size, sampling and recursion; the CLI may override each.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Bounces a path may take: a ray of depth `max_depth` is shaded without spawning
    /// reflection or refraction rays.
    pub max_depth: u32,
    /// Adaptive depth control (POV-Ray's `adc_bailout`): a reflection or refraction ray
    /// is not traced when every channel of its path's attenuation — the product of the
    /// reflectances, transmittances and absorptions since the camera — times the scene's
    /// [`brightest`](Scene::brightest) radiance and the exposure is below this
    /// ([`Scene::cutoff`]).
    pub bailout: f32,
    pub sampler: Sampler,
    pub seed: u64,
    pub tone_map: ToneMap,
}

impl RenderSettings {
    /// Lens samples per camera sample and glossy samples per reflection are at most this
    /// (each multiplies the rays a hit spawns). Image size and samples per pixel have no
    /// fixed bound: what they cost is estimated and checked against the memory limit
    /// ([`crate::budget`]).
    pub const MAX_SAMPLES: u32 = 4_096;
    /// Deeper recursion than this is refused (the reference tracer recurses on the stack).
    pub const MAX_DEPTH: u32 = 64;
    /// The default [`RenderSettings::bailout`]: a path that can no longer add a whole
    /// code value of linear 8-bit to a pixel ends (brighter light, an HDR probe's sun
    /// say, lowers the cutoff in proportion: [`Scene::cutoff`]).
    pub const BAILOUT: f32 = 1.0 / 255.0;

    /// Checks one side of the image (`what` is "width" or "height").
    pub fn check_side(what: &str, pixels: u32) -> Result<(), String> {
        if pixels == 0 {
            return Err(format!("image {what} must be at least 1 pixel"));
        }
        Ok(())
    }

    pub fn check_samples(spp: u32) -> Result<(), String> {
        if spp == 0 {
            return Err("sample count must be at least 1 per pixel".to_string());
        }
        Ok(())
    }

    pub fn check_depth(depth: u32) -> Result<(), String> {
        if depth > Self::MAX_DEPTH {
            return Err(format!(
                "maximum recursion depth {depth} is out of range: it must be 0 to {}",
                Self::MAX_DEPTH
            ));
        }
        Ok(())
    }
}

/// A scene ready to render.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub settings: RenderSettings,
    pub camera: Camera,
    /// Ambient light; the ambient term is `ambient ⊗ diffuse`.
    pub ambient: Rgb,
    pub background: Background,
    pub lights: Vec<PointLight>,
    pub area_lights: Vec<AreaLight>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub objects: Objects,
    /// A bound on the radiance a ray can bring back, as the scale of adaptive depth
    /// control: the larger of 1, the background's brightest channel (a probe's brightest
    /// texel times its intensity) and the lights' brightest channels summed (ambient,
    /// point and area lights: a surface may see them all) times one plus the brightest
    /// specular channel of any material (Lambert's share is at most 1, Blinn's highlight
    /// adds up to the specular colour). From [`Scene::brightest_of`].
    pub brightest: f32,
}

impl Scene {
    /// [`Scene::brightest`] of a scene lit by `ambient`, `lights` and `area_lights`
    /// under `background`, whose materials are `materials`.
    pub fn brightest_of(
        ambient: Rgb,
        background: &Background,
        lights: &[PointLight],
        area_lights: &[AreaLight],
        materials: &[Material],
    ) -> f32 {
        let sky = match background {
            Background::Constant(c) => c.max_element(),
            Background::Probe { map, intensity, .. } => map.max_texel().max_element() * intensity,
        };
        let lights = ambient.max_element()
            + lights.iter().map(|l| l.color.max_element()).sum::<f32>()
            + area_lights
                .iter()
                .map(|l| l.color.max_element())
                .sum::<f32>();
        let specular = materials
            .iter()
            .map(|m| m.specular.max_element())
            .fold(0.0, f32::max);
        1.0f32.max(sky).max(lights * (1.0 + specular))
    }

    /// The attenuation below which, in every channel, a path ends (adaptive depth
    /// control): the bailout over the brightest radiance times the tone map's exposure,
    /// so that what a dropped path could still have added to a pixel, exposed and before
    /// the tone curve, stays below the bailout.
    #[inline]
    pub fn cutoff(&self) -> f32 {
        let exposure = match self.settings.tone_map {
            ToneMap::Clamp { exposure } | ToneMap::Reinhard { exposure } => exposure,
        };
        self.settings.bailout / (self.brightest * exposure)
    }

    /// Every image map the scene holds, each once (textures, height maps and the probe
    /// may share one file's map).
    pub fn image_maps(&self) -> Vec<&Arc<ImageMap>> {
        let textures = self.textures.iter().filter_map(|t| match t {
            Texture::Image(image) => Some(&image.map),
            Texture::Solid(_) | Texture::Checker { .. } => None,
        });
        let heights = self.materials.iter().filter_map(|m| match &m.bump {
            Some(Bump {
                pattern: BumpPattern::HeightMap(image),
                ..
            }) => Some(&image.map),
            _ => None,
        });
        let probe = match &self.background {
            Background::Probe { map, .. } => Some(map),
            Background::Constant(_) => None,
        };
        let mut maps: Vec<&Arc<ImageMap>> = Vec::new();
        for map in textures.chain(heights).chain(probe) {
            if !maps.iter().any(|m| Arc::ptr_eq(m, map)) {
                maps.push(map);
            }
        }
        maps
    }

    /// The diffuse colour of `material` at texture coordinates `uv`.
    pub fn diffuse(&self, material: &Material, uv: Vec2) -> Rgb {
        match material.texture {
            Some(t) => self.textures[t as usize].eval(uv),
            None => material.diffuse,
        }
    }

    /// [`Scene::diffuse`] at texture coordinates in lanes, where the texture has a
    /// lane-wise form ([`Texture::eval_lanes`]).
    #[inline(always)]
    pub fn diffuse_lanes<L: Lanes>(&self, material: &Material, u: L, v: L) -> Option<V3<L>> {
        match material.texture {
            Some(t) => self.textures[t as usize].eval_lanes(u, v),
            None => Some(V3::broadcast(material.diffuse)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The brightest radiance is at least 1, else the larger of the background's
    /// brightest channel and the lights' brightest channels summed.
    #[test]
    fn the_brightest_radiance_bounds_lights_and_background() {
        let light = |c: Rgb| PointLight {
            position: Vec3::ZERO,
            color: c,
        };
        let area = AreaLight::new(Vec3::ZERO, Vec3::X, Vec3::Z, Rgb::new(0.2, 3.0, 0.1), 2);
        let sky = Background::Constant(Rgb::new(0.1, 0.2, 0.3));
        let dim = [light(Rgb::splat(0.2))];
        let shiny = |ks: Rgb| Material {
            specular: ks,
            ..Material::default_matte()
        };
        let matte = [Material::default_matte()];
        assert_eq!(
            Scene::brightest_of(Rgb::splat(0.1), &sky, &dim, &[], &matte),
            1.0
        );
        let lights = [light(Rgb::new(1.0, 0.5, 0.0)), light(Rgb::splat(0.4))];
        let lit = Scene::brightest_of(Rgb::splat(0.1), &sky, &lights, &[area], &matte);
        assert!((lit - (0.1 + 1.0 + 0.4 + 3.0)).abs() < 1e-6, "{lit}");
        // A highlight adds up to the brightest specular channel of any material.
        let materials = [shiny(Rgb::new(0.2, 0.5, 0.1)), Material::default_matte()];
        let lit = Scene::brightest_of(Rgb::splat(0.1), &sky, &lights, &[area], &materials);
        assert!((lit - 4.5 * 1.5).abs() < 1e-5, "{lit}");
        let sun = Background::Constant(Rgb::new(60.0, 50.0, 40.0));
        assert_eq!(
            Scene::brightest_of(Rgb::ZERO, &sun, &lights, &[], &matte),
            60.0
        );
    }
    use crate::math::Mat4;

    fn placed<S>(shape: S, m: Mat4) -> Object<S> {
        Object {
            shape,
            transform: Transform::from_matrix(m),
            material: 0,
            id: 0,
        }
    }

    /// The lanes of [`Object::surface_lanes`] hold the bits of [`Object::surface`] for
    /// each ray, with and without uv, at every packet width; transformed objects and a
    /// globe's uv have no lane-wise surface.
    #[test]
    fn lane_surfaces_are_the_surfaces_of_one_ray() {
        fn check<L: Lanes, S: Shape>(o: &Object<S>, rays: &[Ray]) {
            for chunk in rays.chunks(L::WIDTH) {
                let (mut columns, mut t) = ([[0.0f32; 16]; 6], [0.0f32; 16]);
                for (i, ray) in chunk.iter().enumerate() {
                    let [ox, oy, oz] = ray.origin.to_array();
                    let [dx, dy, dz] = ray.dir.to_array();
                    for (c, x) in [ox, oy, oz, dx, dy, dz].into_iter().enumerate() {
                        columns[c][i] = x;
                    }
                    t[i] = o
                        .intersect(ray, f32::INFINITY)
                        .expect("rays aim at the object");
                }
                let v = |c: usize| {
                    V3::new(
                        L::load(&columns[c]),
                        L::load(&columns[c + 1]),
                        L::load(&columns[c + 2]),
                    )
                };
                let rays_in_lanes = Rays {
                    origin: v(0),
                    dir: v(3),
                };
                for with_uv in [false, true] {
                    let Some((p, s)) = o.surface_lanes(&rays_in_lanes, L::load(&t), with_uv) else {
                        continue;
                    };
                    let mut out = [[0.0f32; 16]; 8];
                    for (c, lanes) in [p.x, p.y, p.z, s.normal.x, s.normal.y, s.normal.z, s.u, s.v]
                        .into_iter()
                        .enumerate()
                    {
                        lanes.store(&mut out[c]);
                    }
                    for (i, ray) in chunk.iter().enumerate() {
                        let one = o.surface(ray, t[i], with_uv);
                        let [x, y, z] = one.point.to_array();
                        let [nx, ny, nz] = one.normal.to_array();
                        let want = [x, y, z, nx, ny, nz, one.uv.x, one.uv.y].map(f32::to_bits);
                        let got: [u32; 8] = std::array::from_fn(|c| out[c][i].to_bits());
                        assert_eq!(got, want, "{ray:?}, uv {with_uv}, {} lanes", L::WIDTH);
                    }
                }
            }
        }
        let mut rng = crate::math::SampleRng::new(4, 5, 6);
        let mut aimed = |target: Vec3| -> Vec<Ray> {
            (0..48)
                .map(|_| {
                    let origin = Vec3::new(6.0 * rng.next_f32() - 3.0, 4.0, 7.0 * rng.next_f32());
                    let jitter = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
                    Ray::new(origin, target + 0.4 * jitter - origin)
                })
                .collect()
        };
        fn world<S>(shape: S) -> Object<S> {
            Object {
                shape,
                transform: None,
                material: 0,
                id: 0,
            }
        }
        let sphere = world(Sphere {
            center: Vec3::new(0.3, 1.1, -0.7),
            radius: 1.3,
        });
        let plane = world(Plane::new(
            Vec3::new(0.1, 1.0, 0.2),
            Vec3::new(0.0, -0.5, 0.0),
        ));
        let (at_sphere, at_plane) = (aimed(Vec3::new(0.3, 1.1, -0.7)), aimed(Vec3::ZERO));
        check::<f32, _>(&sphere, &at_sphere);
        check::<wide::f32x8, _>(&sphere, &at_sphere);
        check::<wide::f32x16, _>(&sphere, &at_sphere);
        check::<f32, _>(&plane, &at_plane);
        check::<wide::f32x4, _>(&plane, &at_plane);
        check::<wide::f32x16, _>(&plane, &at_plane);
        let rays = Rays::<V3<f32>>::from_ray(&at_sphere[0]);
        assert!(
            sphere.surface_lanes(&rays, 1.0, true).is_none(),
            "a globe's uv"
        );
        let moved = placed(sphere.shape, Mat4::from_translation(glam::Vec3::X));
        assert!(
            moved.surface_lanes(&rays, 1.0, false).is_none(),
            "a transform"
        );
    }

    #[test]
    fn a_scaled_sphere_is_an_ellipsoid() {
        let unit = Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        };
        let o = placed(unit, Mat4::from_scale(glam::Vec3::new(2.0, 1.0, 1.0)));
        let ray = Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X);
        assert!((o.intersect(&ray, f32::INFINITY).unwrap() - 3.0).abs() < 1e-5);
        // The point (√2, √0.5, 0) lies on the ellipsoid; its normal is ∝ (x/4, y, 0).
        let p = Vec3::new(2f32.sqrt(), 0.5f32.sqrt(), 0.0);
        let ray = Ray::new(p + Vec3::new(0.0, 3.0, 0.0), -Vec3::Y);
        let t = o.intersect(&ray, f32::INFINITY).unwrap();
        let s = o.surface(&ray, t, true);
        assert!((s.point - p).length() < 1e-5);
        let expected = Vec3::new(p.x / 4.0, p.y, 0.0).normalize();
        assert!((s.normal - expected).length() < 1e-5, "{}", s.normal);
    }

    #[test]
    fn a_rotated_translated_box_keeps_its_faces() {
        let cube = Cuboid::from_center_size(Vec3::ZERO, Vec3::ONE);
        let m = Mat4::from_translation(glam::Vec3::new(0.0, 0.0, -3.0))
            * Mat4::from_rotation_y(45f32.to_radians());
        let o = placed(cube, m);
        // Looking down −z at the box's vertical edge, which now points at the viewer.
        let ray = Ray::new(Vec3::ZERO, -Vec3::Z);
        let t = o.intersect(&ray, f32::INFINITY).unwrap();
        assert!((t - (3.0 - 0.5 * 2f32.sqrt())).abs() < 1e-5);
        // Slightly right of the edge: the face turned 45° to the right.
        let ray = Ray::new(Vec3::new(0.1, 0.0, 0.0), -Vec3::Z);
        let t = o.intersect(&ray, f32::INFINITY).unwrap();
        let n = o.surface(&ray, t, true).normal;
        assert!(
            (n - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-5,
            "{n}"
        );
    }

    #[test]
    fn a_transformed_triangle_and_cylinder_hit_where_expected() {
        let tri = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let o = placed(tri, Mat4::from_translation(glam::Vec3::new(0.0, 0.0, -2.0)));
        let ray = Ray::new(Vec3::new(0.2, 0.2, 0.0), -Vec3::Z);
        assert!((o.intersect(&ray, f32::INFINITY).unwrap() - 2.0).abs() < 1e-6);
        let cyl = Cylinder {
            center: Vec3::ZERO,
            radius: 1.0,
            half_height: 0.5,
            open: false,
        };
        // Lying along x (rotated 90° about z), stretched to 4 m long.
        let m = Mat4::from_rotation_z(90f32.to_radians())
            * Mat4::from_scale(glam::Vec3::new(0.5, 4.0, 0.5));
        let o = placed(cyl, m);
        let ray = Ray::new(Vec3::new(1.9, 0.0, 5.0), -Vec3::Z);
        assert!((o.intersect(&ray, f32::INFINITY).unwrap() - 4.5).abs() < 1e-5);
        let ray = Ray::new(Vec3::new(2.1, 0.0, 5.0), -Vec3::Z);
        assert!(o.intersect(&ray, f32::INFINITY).is_none());
        let ray = Ray::new(Vec3::new(5.0, 0.1, 0.0), -Vec3::X);
        let t = o.intersect(&ray, f32::INFINITY).unwrap();
        assert!((t - 3.0).abs() < 1e-5);
        assert!((o.surface(&ray, t, true).normal - Vec3::X).length() < 1e-5);
    }
}
