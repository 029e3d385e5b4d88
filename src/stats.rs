//! Ray counts and timings of a render, as `--stats` reports them.

use std::ops::AddAssign;

use serde::Serialize;

/// Rays shot, by kind. `primary` counts camera samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RayCounts {
    pub primary: u64,
    pub shadow: u64,
    pub reflection: u64,
    pub refraction: u64,
}

impl RayCounts {
    pub fn total(&self) -> u64 {
        self.primary + self.shadow + self.reflection + self.refraction
    }
}

impl AddAssign for RayCounts {
    fn add_assign(&mut self, o: RayCounts) {
        self.primary += o.primary;
        self.shadow += o.shadow;
        self.reflection += o.reflection;
        self.refraction += o.refraction;
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Seconds {
    /// Loading, rendering and writing.
    pub total: f64,
    pub load: f64,
    pub render: f64,
    pub write: f64,
}

/// The `--stats json` object.
#[derive(Clone, Debug, Serialize)]
pub struct Stats {
    pub scene: String,
    pub tracer: &'static str,
    pub sampler: &'static str,
    pub threads: usize,
    pub width: u32,
    pub height: u32,
    /// Rays shot from the camera.
    pub samples: u64,
    pub rays: RayCounts,
    pub seconds: Seconds,
    /// All rays (camera, shadow, reflection, refraction) per second of rendering, in millions.
    pub mrays_per_s: f64,
}
