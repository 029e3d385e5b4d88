//! The ray queues between the packet tracer's passes, structure-of-arrays: coordinates in
//! one array each (what the intersection and occlusion passes read, a packet at a time),
//! and beside them what the shading pass needs per ray. Queues are filled by pushing only
//! live rays, so they are always compact: after a bounce the survivors are packed densely
//! and every packet but the last is full.

use std::mem::size_of;

use crate::math::lanes::{Lanes, Rays, V3};
use crate::math::{Ray, Rgb};
use crate::whitted::{LitPoint, PathRay};

/// Bytes of a ray in a [`RayQueue`] and its nearest hit.
pub const RAY_BYTES: usize =
    size_of::<Queued>() + 6 * size_of::<f32>() + size_of::<Option<crate::scene::Hit>>();
/// Bytes of a feeler in a [`ShadowQueue`] with its occlusion flag, and of a shading
/// point in a [`LitQueue`] (counted per feeler, as an upper bound).
pub const FEELER_BYTES: usize = 8 * size_of::<f32>()
    + size_of::<Rgb>()
    + size_of::<bool>()
    + 22 * size_of::<f32>()
    + size_of::<u32>()
    + size_of::<Rgb>();

/// Origins and directions, one array per coordinate.
#[derive(Clone, Debug, Default)]
pub struct RayArrays {
    pub ox: Vec<f32>,
    pub oy: Vec<f32>,
    pub oz: Vec<f32>,
    pub dx: Vec<f32>,
    pub dy: Vec<f32>,
    pub dz: Vec<f32>,
}

impl RayArrays {
    fn push(&mut self, r: &Ray) {
        self.ox.push(r.origin.x);
        self.oy.push(r.origin.y);
        self.oz.push(r.origin.z);
        self.dx.push(r.dir.x);
        self.dy.push(r.dir.y);
        self.dz.push(r.dir.z);
    }

    fn clear(&mut self) {
        for a in self.arrays_mut() {
            a.clear();
        }
    }

    fn arrays_mut(&mut self) -> [&mut Vec<f32>; 6] {
        [
            &mut self.ox,
            &mut self.oy,
            &mut self.oz,
            &mut self.dx,
            &mut self.dy,
            &mut self.dz,
        ]
    }

    /// Pads every array with zeros to `len` (a whole number of packets).
    pub fn pad(&mut self, len: usize) {
        for a in self.arrays_mut() {
            a.resize(len, 0.0);
        }
    }

    pub fn truncate(&mut self, len: usize) {
        for a in self.arrays_mut() {
            a.truncate(len);
        }
    }

    /// The packet of rays `start .. start + L::WIDTH`.
    #[inline(always)]
    pub fn packet<L: Lanes>(&self, start: usize) -> Rays<V3<L>> {
        Rays {
            origin: V3::new(
                L::load(&self.ox[start..]),
                L::load(&self.oy[start..]),
                L::load(&self.oz[start..]),
            ),
            dir: V3::new(
                L::load(&self.dx[start..]),
                L::load(&self.dy[start..]),
                L::load(&self.dz[start..]),
            ),
        }
    }
}

/// A path ray waiting to be traced, with the camera sample it adds to and the weight it
/// adds with.
#[derive(Clone, Copy, Debug)]
pub struct Queued {
    pub path: PathRay,
    /// Index of the camera sample in the batch.
    pub slot: u32,
    /// The product of every weight along the path so far.
    pub weight: Rgb,
}

/// Rays to find the nearest hit of.
#[derive(Clone, Debug, Default)]
pub struct RayQueue {
    pub rays: RayArrays,
    pub paths: Vec<Queued>,
}

impl RayQueue {
    pub fn push(&mut self, path: PathRay, slot: u32, weight: Rgb) {
        self.rays.push(&path.ray);
        self.paths.push(Queued { path, slot, weight });
    }

    pub fn len(&self) -> usize {
        self.paths.len()
    }

    pub fn is_empty(&self) -> bool {
        self.paths.is_empty()
    }

    pub fn clear(&mut self) {
        self.rays.clear();
        self.paths.clear();
    }
}

/// Shadow feelers: rays to test for any hit before their distance, each with the
/// radiance it lets through to its camera sample when nothing is in the way.
#[derive(Clone, Debug, Default)]
pub struct ShadowQueue {
    pub rays: RayArrays,
    pub t_max: Vec<f32>,
    pub slot: Vec<u32>,
    pub radiance: Vec<Rgb>,
}

impl ShadowQueue {
    pub fn push(&mut self, ray: &Ray, distance: f32, slot: u32, radiance: Rgb) {
        self.rays.push(ray);
        self.t_max.push(distance);
        self.slot.push(slot);
        self.radiance.push(radiance);
    }

    pub fn len(&self) -> usize {
        self.slot.len()
    }

    pub fn clear(&mut self) {
        self.rays.clear();
        self.t_max.clear();
        self.slot.clear();
        self.radiance.clear();
    }
}

/// Shading points waiting for their point lights: what [`crate::whitted::LitPoint`] holds,
/// one array per coordinate, with the sample each adds to and the weight it adds with.
#[derive(Clone, Debug, Default)]
pub struct LitQueue {
    pub p: [Vec<f32>; 3],
    pub origin: [Vec<f32>; 3],
    pub ns: [Vec<f32>; 3],
    pub v: [Vec<f32>; 3],
    pub diffuse: [Vec<f32>; 3],
    pub specular: [Vec<f32>; 3],
    pub absorbed: [Vec<f32>; 3],
    pub shininess: Vec<f32>,
    pub slot: Vec<u32>,
    pub weight: Vec<Rgb>,
}

impl LitQueue {
    pub fn push(&mut self, at: &LitPoint, slot: u32, weight: Rgb) {
        let vectors = [
            (&mut self.p, at.p),
            (&mut self.origin, at.origin),
            (&mut self.ns, at.ns),
            (&mut self.v, at.v),
            (&mut self.diffuse, at.diffuse),
            (&mut self.specular, at.specular),
            (&mut self.absorbed, at.absorbed),
        ];
        for (arrays, value) in vectors {
            for (a, x) in arrays.iter_mut().zip(value.to_array()) {
                a.push(x);
            }
        }
        self.shininess.push(at.shininess);
        self.slot.push(slot);
        self.weight.push(weight);
    }

    pub fn len(&self) -> usize {
        self.slot.len()
    }

    /// Pads the lane arrays with zeros to `len` (a whole number of packets), or cuts them
    /// back.
    pub fn resize(&mut self, len: usize) {
        for arrays in [
            &mut self.p,
            &mut self.origin,
            &mut self.ns,
            &mut self.v,
            &mut self.diffuse,
            &mut self.specular,
            &mut self.absorbed,
        ] {
            for a in arrays {
                a.resize(len, 0.0);
            }
        }
        self.shininess.resize(len, 0.0);
    }

    pub fn clear(&mut self) {
        self.resize(0);
        self.slot.clear();
        self.weight.clear();
    }

    /// Lanes `start .. start + L::WIDTH` of a vector field.
    #[inline(always)]
    pub fn lanes<L: Lanes>(field: &[Vec<f32>; 3], start: usize) -> V3<L> {
        V3::new(
            L::load(&field[0][start..]),
            L::load(&field[1][start..]),
            L::load(&field[2][start..]),
        )
    }
}
