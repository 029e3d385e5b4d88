//! Pixel samplers (SCENES.md, "Samplers"): where camera samples go and how their
//! radiance is weighted back into pixels. Positions are in pixel units on the film
//! (pixel (x, y) spans [x, x+1) × [y, y+1), y down).
//!
//! Both tracers drive a sampler the same way, through [`BlockSampler`]: for a block of
//! image rows it hands out a *round* of samples to shade, takes their radiance back, and
//! decides on the next round — one round for the fixed patterns, as many as refinement
//! needs for `adaptive` and `statistical` — then reconstructs the block's pixels.
//! `quincunx` and `adaptive` share corner samples between neighbouring pixels (and
//! `adaptive` between refinement levels), so their blocks are whole images.
//!
//! Random positions and the random streams of each sample's path come from the
//! counter-based generator keyed by (pixel, sample index, seed).

mod block;
mod pattern;

pub use block::{Block, BlockSampler, Sample};
pub use pattern::fixed_positions;

/// A sampler with its settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sampler {
    /// One ray through the pixel centre.
    Single,
    /// The 4 corners (weight 1/8 each, shared with the neighbours) and the centre (1/2).
    Quincunx,
    /// Rotated grid, 4 samples.
    Rgss,
    /// 8 rooks (one sample in each row and column of an 8×8 grid).
    Rooks8,
    /// The 16 cell centres of a 4×4 grid.
    Grid4,
    /// The 8 cells of the 4×4 grid where column + row is even.
    Checker4,
    /// One uniform random point in each 4×4 cell (16).
    Jitter4,
    /// `samples` uniform random points.
    Random { samples: u32 },
    /// Quincunx, then recursion into each quarter (between the centre and a corner) whose
    /// corner differs from the centre by more than `threshold` in any channel, `depth`
    /// levels deep at most.
    Adaptive { threshold: f32, depth: u32 },
    /// Batches of 4 random samples until the standard error of the mean luminance is
    /// below `threshold`, at most `max` samples.
    Statistical { threshold: f32, max: u32 },
}

/// Optional settings named in a scene file or on the command line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SamplerParams {
    /// `random`: the sample count; `statistical`: the maximum count.
    pub spp: Option<u32>,
    /// `adaptive` and `statistical`: the decision threshold.
    pub threshold: Option<f32>,
    /// `adaptive`: the deepest refinement level.
    pub depth: Option<u32>,
}

/// A parameter of a sampler: its name, or one of [`SamplerParams`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerParam {
    Name,
    Spp,
    Threshold,
    Depth,
}

/// Why [`Sampler::from_name`] refused a sampler: the parameter at fault, and what is
/// wrong with it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct SamplerError {
    pub param: SamplerParam,
    pub message: String,
}

impl Sampler {
    /// The names the CLI and scene files use, in the order of SCENES.md's table.
    pub const NAMES: [&'static str; 10] = [
        "single",
        "quincunx",
        "rgss",
        "rooks8",
        "grid4",
        "checker4",
        "jitter4",
        "random",
        "adaptive",
        "statistical",
    ];
    pub const ADAPTIVE_THRESHOLD: f32 = 0.1;
    pub const ADAPTIVE_DEPTH: u32 = 3;
    pub const MAX_ADAPTIVE_DEPTH: u32 = 6;
    pub const STATISTICAL_THRESHOLD: f32 = 0.01;
    pub const STATISTICAL_MAX: u32 = 64;
    /// Statistical sampling draws in batches of this many.
    pub const STATISTICAL_BATCH: u32 = 4;

    /// The sampler called `name` with `params`; a parameter the sampler does not take,
    /// or one out of range, is an error, which names the parameter at fault.
    pub fn from_name(name: &str, params: SamplerParams) -> Result<Sampler, SamplerError> {
        let fault = |param: SamplerParam| move |message: String| SamplerError { param, message };
        let (spp_fault, threshold_fault) =
            (fault(SamplerParam::Spp), fault(SamplerParam::Threshold));
        let (depth_fault, name_fault) = (fault(SamplerParam::Depth), fault(SamplerParam::Name));
        let SamplerParams {
            spp,
            threshold,
            depth,
        } = params;
        let refuse = |what: &str| format!("the {name} sampler takes no {what}");
        if let Some(t) = threshold
            && !(t.is_finite() && t > 0.0)
        {
            return Err(threshold_fault(format!(
                "threshold must be greater than 0, got {t}"
            )));
        }
        let sampler = match name {
            "single" => Sampler::Single,
            "quincunx" => Sampler::Quincunx,
            "rgss" => Sampler::Rgss,
            "rooks8" => Sampler::Rooks8,
            "grid4" => Sampler::Grid4,
            "checker4" => Sampler::Checker4,
            "jitter4" => Sampler::Jitter4,
            "random" => Sampler::Random {
                samples: spp.unwrap_or(16),
            },
            "adaptive" => {
                let depth = depth.unwrap_or(Self::ADAPTIVE_DEPTH);
                if !(1..=Self::MAX_ADAPTIVE_DEPTH).contains(&depth) {
                    return Err(depth_fault(format!(
                        "adaptive refinement depth must be 1 to {}, got {depth}",
                        Self::MAX_ADAPTIVE_DEPTH
                    )));
                }
                Sampler::Adaptive {
                    threshold: threshold.unwrap_or(Self::ADAPTIVE_THRESHOLD),
                    depth,
                }
            }
            "statistical" => {
                let max = spp.unwrap_or(Self::STATISTICAL_MAX);
                if max < Self::STATISTICAL_BATCH {
                    return Err(spp_fault(format!(
                        "the statistical sampler's maximum count must be at least {}, got {max}",
                        Self::STATISTICAL_BATCH
                    )));
                }
                Sampler::Statistical {
                    threshold: threshold.unwrap_or(Self::STATISTICAL_THRESHOLD),
                    max,
                }
            }
            _ => {
                return Err(name_fault(format!(
                    "unknown sampler `{name}`; available: {}",
                    Self::NAMES.join(", ")
                )));
            }
        };
        let takes_spp = matches!(
            sampler,
            Sampler::Random { .. } | Sampler::Statistical { .. }
        );
        let takes_threshold = matches!(
            sampler,
            Sampler::Adaptive { .. } | Sampler::Statistical { .. }
        );
        if spp.is_some() && !takes_spp {
            return Err(spp_fault(match sampler {
                Sampler::Quincunx | Sampler::Adaptive { .. } => format!(
                    "the {name} sampler takes no sample count (a sample count applies only \
                     to `random` and `statistical`)"
                ),
                _ => format!(
                    "the {name} sampler always takes {} samples per pixel; a sample count \
                     applies only to `random` and `statistical`",
                    sampler.max_samples_per_pixel()
                ),
            }));
        }
        if spp == Some(0) {
            return Err(spp_fault("a sample count must be at least 1".to_string()));
        }
        if threshold.is_some() && !takes_threshold {
            return Err(threshold_fault(refuse("threshold")));
        }
        if depth.is_some() && !matches!(sampler, Sampler::Adaptive { .. }) {
            return Err(depth_fault(refuse("refinement depth")));
        }
        Ok(sampler)
    }

    pub fn name(&self) -> &'static str {
        match self {
            Sampler::Single => "single",
            Sampler::Quincunx => "quincunx",
            Sampler::Rgss => "rgss",
            Sampler::Rooks8 => "rooks8",
            Sampler::Grid4 => "grid4",
            Sampler::Checker4 => "checker4",
            Sampler::Jitter4 => "jitter4",
            Sampler::Random { .. } => "random",
            Sampler::Adaptive { .. } => "adaptive",
            Sampler::Statistical { .. } => "statistical",
        }
    }

    /// The parameters that reproduce this sampler through [`Sampler::from_name`].
    pub fn params(&self) -> SamplerParams {
        match *self {
            Sampler::Random { samples } => SamplerParams {
                spp: Some(samples),
                ..SamplerParams::default()
            },
            Sampler::Adaptive { threshold, depth } => SamplerParams {
                threshold: Some(threshold),
                depth: Some(depth),
                ..SamplerParams::default()
            },
            Sampler::Statistical { threshold, max } => SamplerParams {
                spp: Some(max),
                threshold: Some(threshold),
                ..SamplerParams::default()
            },
            _ => SamplerParams::default(),
        }
    }

    /// The most camera samples one pixel can cost (quincunx and adaptive: counting shared
    /// corners once per pixel), for the loader's budget check.
    pub fn max_samples_per_pixel(&self) -> u32 {
        match *self {
            Sampler::Single => 1,
            Sampler::Quincunx => 2,
            Sampler::Rgss => 4,
            Sampler::Rooks8 | Sampler::Checker4 => 8,
            Sampler::Grid4 | Sampler::Jitter4 => 16,
            Sampler::Random { samples } => samples,
            // Level d refines at most 4^d quarters, each adding its centre and two edge
            // midpoints (its other corners are its parent's corner and centre).
            Sampler::Adaptive { depth, .. } => {
                2 + (1..=depth).map(|d| 3 * 4u32.pow(d)).sum::<u32>()
            }
            Sampler::Statistical { max, .. } => max,
        }
    }

    /// Lattice points per pixel side of a lattice sampler refined `depth` levels deep
    /// (quincunx is depth 0): a pixel's corners and centre, and the points of its squares'
    /// quarters.
    pub const fn lattice_scale(depth: u32) -> u32 {
        2 << depth
    }

    /// Whether a `width × height` image fits the 32-bit numbers the sampler keeps its
    /// samples in (`BlockSampler`): a lattice sampler's points (up to each side ×
    /// [`Sampler::lattice_scale`]; adaptive keys their random streams on the finest
    /// lattice any depth has), the pixels and samples of its whole-image block; the
    /// statistical sampler's pixels of a tile (here: of the image, a tile's bound). Others
    /// keep none. Only a memory limit raised far beyond the machine lets an image near.
    pub fn check_fits(&self, width: u32, height: u32) -> Result<(), String> {
        let (w, h) = (u64::from(width), u64::from(height));
        let max = u64::from(u32::MAX);
        let lattice = |scale: u32| {
            w.max(h) * u64::from(scale) <= max
                && (w + 1) * (h + 1) * u64::from(self.max_samples_per_pixel()) <= max
        };
        let fits = match *self {
            Sampler::Quincunx => lattice(Self::lattice_scale(0)),
            Sampler::Adaptive { .. } => lattice(Self::lattice_scale(Self::MAX_ADAPTIVE_DEPTH)),
            Sampler::Statistical { .. } => w * h <= max,
            _ => true,
        };
        match fits {
            true => Ok(()),
            false => Err(format!(
                "a {width}×{height} image is too large for the `{}` sampler, which numbers \
                 its samples' positions in 32 bits",
                self.name()
            )),
        }
    }

    /// Whether neighbouring pixels share samples, so that a block must span the image
    /// for every shared sample to be shot once.
    ///
    /// Such a block keeps every sample of the image until it reconstructs; see
    /// [`Sampler::block_bytes`].
    pub fn shares_samples(&self) -> bool {
        matches!(self, Sampler::Quincunx | Sampler::Adaptive { .. })
    }

    /// The most memory a whole-image block of `pixels` can hold for this sampler (a
    /// sample and its radiance are 36 bytes), or 0 where blocks are rows.
    pub fn block_bytes(&self, pixels: u64) -> u64 {
        if self.shares_samples() {
            pixels
                .saturating_mul(self.max_samples_per_pixel() as u64)
                .saturating_mul(36)
        } else {
            0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn images_must_fit_the_samplers_32_bit_numbers_exactly_to_the_bound() {
        let fits = |sampler: &Sampler, w, h| sampler.check_fits(w, h).is_ok();
        let adaptive = Sampler::Adaptive {
            threshold: 0.1,
            depth: 1,
        };
        // Adaptive's stream keys: side × 128 at any depth.
        assert!(fits(&adaptive, (1 << 25) - 1, 1));
        assert!(!fits(&adaptive, 1 << 25, 1));
        // Quincunx's samples in its block: (w + 1)(h + 1) corners and centres' worth.
        assert!(fits(&Sampler::Quincunx, 46339, 46339));
        assert!(!fits(&Sampler::Quincunx, 46340, 46340));
        // Its points: side × 2.
        assert!(!fits(&Sampler::Quincunx, 1 << 31, 1));
        // Statistical numbers pixels.
        let statistical = Sampler::Statistical {
            threshold: 0.01,
            max: 64,
        };
        assert!(fits(&statistical, 65535, 65537));
        assert!(!fits(&statistical, 65536, 65536));
        // Single keeps no such numbers.
        assert!(fits(&Sampler::Single, u32::MAX, u32::MAX));
        let message = Sampler::Quincunx.check_fits(1 << 31, 1).unwrap_err();
        assert_eq!(
            message,
            "a 2147483648×1 image is too large for the `quincunx` sampler, which numbers its \
             samples' positions in 32 bits"
        );
    }

    #[test]
    fn every_name_parses_and_round_trips() {
        for name in Sampler::NAMES {
            let s = Sampler::from_name(name, SamplerParams::default()).unwrap();
            assert_eq!(s.name(), name);
            assert_eq!(Sampler::from_name(name, s.params()).unwrap(), s);
        }
    }

    #[test]
    fn parameters_go_only_where_they_apply() {
        let spp = |n| SamplerParams {
            spp: Some(n),
            ..SamplerParams::default()
        };
        assert!(Sampler::from_name("rgss", spp(8)).is_err());
        assert_eq!(
            Sampler::from_name("random", spp(32))
                .unwrap()
                .max_samples_per_pixel(),
            32
        );
        assert_eq!(
            Sampler::from_name("statistical", spp(16)).unwrap(),
            Sampler::Statistical {
                threshold: 0.01,
                max: 16
            }
        );
        let threshold = SamplerParams {
            threshold: Some(0.2),
            ..SamplerParams::default()
        };
        assert!(Sampler::from_name("grid4", threshold).is_err());
        let deep = SamplerParams {
            depth: Some(9),
            ..SamplerParams::default()
        };
        let e = Sampler::from_name("adaptive", deep).unwrap_err();
        assert!(e.message.contains("1 to 6") && e.param == SamplerParam::Depth);
        let e = Sampler::from_name("bogus", SamplerParams::default()).unwrap_err();
        assert!(e.message.contains("unknown sampler") && e.param == SamplerParam::Name);
    }
}
