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
    /// Loading, rendering (every render, under `--repeat`) and writing.
    pub total: f64,
    pub load: f64,
    /// The render, or the fastest of the renders under `--repeat`.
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
    /// Each render's seconds, in order: one, or `--repeat`'s count. The first of a
    /// process pays for starting its threads and first touching its memory.
    pub renders: Vec<f64>,
    /// Rays per packet (1 for the reference tracer).
    pub simd_width: usize,
    /// The vector arithmetic this build computes with ([`crate::math::VECTOR_MATH`]).
    pub vector_math: &'static str,
    pub isa: Isa,
    /// The packet tracer's passes (of the fastest render); absent for the reference
    /// tracer.
    pub passes: Option<PassStats>,
}

/// The renders of `raypack render --repeat`: each one's time, in order, and the passes of
/// the fastest.
#[derive(Clone, Debug, Default)]
pub struct Repeats {
    renders: Vec<f64>,
    fastest: Option<(f64, PassStats)>,
}

impl Repeats {
    /// One more render, of `seconds`, whose passes were `passes`.
    pub fn add(&mut self, seconds: f64, passes: PassStats) {
        if self.fastest.as_ref().is_none_or(|&(s, _)| seconds < s) {
            self.fastest = Some((seconds, passes));
        }
        self.renders.push(seconds);
    }

    /// Each render's seconds, in order.
    pub fn into_renders(self) -> Vec<f64> {
        self.renders
    }

    /// The seconds and passes of the fastest render (of equally fast ones, the first);
    /// `None` before the first.
    pub fn fastest(&self) -> Option<(f64, PassStats)> {
        self.fastest
    }
}

/// The x86 vector extensions the CPU offers (detected at run time) and those this build
/// compiled for (`-C target-cpu`); `wide` picks its instructions at compile time, so the
/// second list is what the packets run on.
#[derive(Clone, Debug, Serialize)]
pub struct Isa {
    pub cpu: Vec<&'static str>,
    pub build: Vec<&'static str>,
}

/// Calls the macro `$m` with the vector extensions [`Isa`] reports, so that both of its
/// lists name the same ones.
macro_rules! each_extension {
    ($m:ident) => {
        $m!(
            "sse2", "sse4.1", "avx", "avx2", "fma", "avx512f", "avx512vl"
        )
    };
}

impl Isa {
    pub fn detect() -> Isa {
        let mut cpu = Vec::new();
        macro_rules! detect {
            ($($f:tt),*) => {$(
                #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
                if std::arch::is_x86_feature_detected!($f) {
                    cpu.push($f);
                }
            )*};
        }
        each_extension!(detect);
        Isa {
            cpu,
            build: Isa::built_for(),
        }
    }

    /// The extensions this build was compiled for (known at compile time: nothing is
    /// detected).
    pub fn built_for() -> Vec<&'static str> {
        let mut build = Vec::new();
        macro_rules! built {
            ($($f:tt),*) => {$(
                if cfg!(target_feature = $f) {
                    build.push($f);
                }
            )*};
        }
        each_extension!(built);
        build
    }
}

/// Time and rays of one pass of the packet tracer, summed over worker threads (so the
/// seconds are thread-seconds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Pass {
    /// `ticks` in seconds, once the render has ended ([`PassStats::ticks_to_seconds`]).
    pub seconds: f64,
    pub rays: u64,
    /// The time, in ticks of [`crate::clock`].
    #[serde(skip)]
    pub ticks: u64,
}

impl AddAssign for Pass {
    fn add_assign(&mut self, o: Pass) {
        self.seconds += o.seconds;
        self.rays += o.rays;
        self.ticks += o.ticks;
    }
}

/// SIMD lane occupancy: lanes that carried a ray ÷ lanes issued.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Occupancy {
    pub active: u64,
    pub issued: u64,
}

impl Occupancy {
    /// The ratio; none when nothing was issued (a pass that never ran has no
    /// occupancy, not a full one).
    pub fn ratio(&self) -> Option<f64> {
        (self.issued > 0).then(|| self.active as f64 / self.issued as f64)
    }
}

impl Serialize for Occupancy {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Occupancy", 3)?;
        st.serialize_field("ratio", &self.ratio())?;
        st.serialize_field("active_lanes", &self.active)?;
        st.serialize_field("issued_lanes", &self.issued)?;
        st.end()
    }
}

impl AddAssign for Occupancy {
    fn add_assign(&mut self, o: Occupancy) {
        self.active += o.active;
        self.issued += o.issued;
    }
}

/// Lane occupancy of a pass, for primary rays (camera rays and the feelers of their
/// hits) and for secondary rays (every later bounce) apart.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Occupancies {
    pub primary: Occupancy,
    pub secondary: Occupancy,
}

impl AddAssign for Occupancies {
    fn add_assign(&mut self, o: Occupancies) {
        self.primary += o.primary;
        self.secondary += o.secondary;
    }
}

/// The packet tracer's passes, in the order they run for each batch of samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PassStats {
    /// The sampler's first round (sample positions and random streams); its rays are the
    /// camera samples of every round.
    pub sample: Pass,
    /// Camera rays from samples (and lens samples).
    pub camera: Pass,
    /// Closest hit of every queued ray (with what runs between the passes before it and
    /// it: a generation's set-up, a chunk's copy).
    pub intersect: Pass,
    /// Hit attributes, direct light, feelers and secondary rays written to queues.
    pub shade: Pass,
    /// Of the rays the shading pass processed, the hits it shaded lane-wise (in packets
    /// whose every object hit has a lane-wise surface and diffuse colour); the other hits
    /// it shaded one at a time, as it does every ray at W = 1 (misses take the
    /// background either way).
    pub shade_lanewise: u64,
    /// Of the secondary rays the shading pass spawned, those spawned lane-wise (by
    /// packets shaded lane-wise whose materials are not glossy).
    pub spawned_lanewise: u64,
    /// Rays of generations too large to trace whole, traced a chunk at a time
    /// (`packet::CHUNK`): a ray tree that grows with each bounce.
    pub chunked: u64,
    /// Any hit of every feeler; unblocked ones add their radiance.
    pub occlude: Pass,
    /// The sampler taking a round's radiance (for the feedback samplers the refinement
    /// decisions and the next round's samples), and the pixel estimates written into the
    /// framebuffer at the end (whose memory a fresh process first touches there).
    pub reconstruct: Pass,
    pub intersect_occupancy: Occupancies,
    pub occlude_occupancy: Occupancies,
}

impl PassStats {
    /// Sets each pass's seconds from its ticks, at `seconds_per_tick`
    /// ([`crate::clock::Rate`]).
    pub fn ticks_to_seconds(&mut self, seconds_per_tick: f64) {
        for (_, pass) in self.passes_mut() {
            pass.seconds = pass.ticks as f64 * seconds_per_tick;
        }
    }

    /// Each pass by name, in the order they run.
    pub fn passes(&self) -> [(&'static str, Pass); 6] {
        let mut copy = *self;
        copy.passes_mut().map(|(name, pass)| (name, *pass))
    }

    fn passes_mut(&mut self) -> [(&'static str, &mut Pass); 6] {
        [
            ("sample", &mut self.sample),
            ("camera", &mut self.camera),
            ("intersect", &mut self.intersect),
            ("shade", &mut self.shade),
            ("occlude", &mut self.occlude),
            ("reconstruct", &mut self.reconstruct),
        ]
    }
}

impl AddAssign for PassStats {
    fn add_assign(&mut self, o: PassStats) {
        self.sample += o.sample;
        self.camera += o.camera;
        self.intersect += o.intersect;
        self.shade += o.shade;
        self.shade_lanewise += o.shade_lanewise;
        self.chunked += o.chunked;
        self.spawned_lanewise += o.spawned_lanewise;
        self.occlude += o.occlude;
        self.reconstruct += o.reconstruct;
        self.intersect_occupancy += o.intersect_occupancy;
        self.occlude_occupancy += o.occlude_occupancy;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Passes told apart by their shading pass's rays.
    fn passes(rays: u64) -> PassStats {
        PassStats {
            shade: Pass {
                rays,
                ..Pass::default()
            },
            ..PassStats::default()
        }
    }

    #[test]
    fn repeats_keep_every_time_and_the_fastest_renders_passes() {
        let mut r = Repeats::default();
        assert_eq!(r.fastest(), None);
        for (seconds, rays) in [(3.0, 1), (1.0, 2), (2.0, 3), (1.0, 4), (5.0, 5)] {
            r.add(seconds, passes(rays));
        }
        // The fastest; of the two equally fast, the first.
        assert_eq!(r.fastest(), Some((1.0, passes(2))));
        assert_eq!(r.into_renders(), [3.0, 1.0, 2.0, 1.0, 5.0]);
    }
}
