//! The ray queues between the packet tracer's passes, structure-of-arrays: coordinates in
//! one array each (what the intersection and occlusion passes read, a packet at a time),
//! and beside them what the shading pass needs per ray. Queues are filled by pushing only
//! live rays, so they are always compact: after a bounce the survivors are packed densely
//! and every packet but the last is full.

use crate::math::lanes::{Lanes, Rays, V3};
use crate::math::{Ray, Rgb};
use crate::whitted::PathRay;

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
    pub fn packet<L: Lanes>(&self, start: usize) -> Rays<L> {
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
