//! Pixel samplers (SCENES.md, "Samplers"): where in a pixel's unit square (y down) the
//! camera samples go. Every sampler here weights its samples equally (a box filter); the
//! random ones draw from the counter-based generator keyed by (pixel, sample index, seed).
//!
//! The samplers that share corners between pixels or adapt to the image (`quincunx`,
//! `adaptive`, `statistical`) need the tracer's help and come with the sampler issue.

use crate::math::{SampleRng, Vec2};

/// SCENES.md's 8-rooks permutation: sample i sits in row p[i] of the 8×8 grid.
const ROOKS8: [u32; 8] = [0, 4, 7, 5, 2, 6, 1, 3];
/// Rotated-grid supersampling, 4 samples.
const RGSS: [(f32, f32); 4] = [
    (0.375, 0.125),
    (0.875, 0.375),
    (0.625, 0.875),
    (0.125, 0.625),
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampler {
    /// One ray through the pixel centre.
    Single,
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
}

impl Sampler {
    /// The names the CLI and scene files use, in the order of SCENES.md's table.
    pub const NAMES: [&'static str; 7] = [
        "single", "rgss", "rooks8", "grid4", "checker4", "jitter4", "random",
    ];

    /// The sampler called `name`; `spp` is the sample count of `random` (default 16)
    /// and must be absent for the fixed patterns.
    pub fn from_name(name: &str, spp: Option<u32>) -> Result<Sampler, String> {
        let fixed = |s: Sampler| match spp {
            Some(n) if n != s.samples_per_pixel() => Err(format!(
                "the {name} sampler always takes {} samples per pixel; a sample count \
                 applies only to `random`",
                s.samples_per_pixel()
            )),
            _ => Ok(s),
        };
        match name {
            "single" => fixed(Sampler::Single),
            "rgss" => fixed(Sampler::Rgss),
            "rooks8" => fixed(Sampler::Rooks8),
            "grid4" => fixed(Sampler::Grid4),
            "checker4" => fixed(Sampler::Checker4),
            "jitter4" => fixed(Sampler::Jitter4),
            "random" => Ok(Sampler::Random {
                samples: spp.unwrap_or(16),
            }),
            "quincunx" | "adaptive" | "statistical" => Err(format!(
                "the {name} sampler is not implemented yet (it comes with the sampler issue); \
                 available: {}",
                Self::NAMES.join(", ")
            )),
            _ => Err(format!(
                "unknown sampler `{name}`; available: {}",
                Self::NAMES.join(", ")
            )),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Sampler::Single => "single",
            Sampler::Rgss => "rgss",
            Sampler::Rooks8 => "rooks8",
            Sampler::Grid4 => "grid4",
            Sampler::Checker4 => "checker4",
            Sampler::Jitter4 => "jitter4",
            Sampler::Random { .. } => "random",
        }
    }

    pub fn samples_per_pixel(&self) -> u32 {
        match *self {
            Sampler::Single => 1,
            Sampler::Rgss => 4,
            Sampler::Rooks8 | Sampler::Checker4 => 8,
            Sampler::Grid4 | Sampler::Jitter4 => 16,
            Sampler::Random { samples } => samples,
        }
    }

    /// Writes the sample positions of pixel `pixel` (row-major index) into `out`,
    /// replacing what it held.
    pub fn positions(&self, pixel: u64, seed: u64, out: &mut Vec<Vec2>) {
        out.clear();
        let cell4 = |k: u32| ((k % 4) as f32, (k / 4) as f32);
        match *self {
            Sampler::Single => out.push(Vec2::splat(0.5)),
            Sampler::Rgss => out.extend(RGSS.iter().map(|&(x, y)| Vec2::new(x, y))),
            Sampler::Rooks8 => out.extend(
                (0..8).map(|i| Vec2::new((i as f32 + 0.5) / 8.0, (ROOKS8[i] as f32 + 0.5) / 8.0)),
            ),
            Sampler::Grid4 => out.extend((0..16).map(|k| {
                let (c, r) = cell4(k);
                Vec2::new((c + 0.5) / 4.0, (r + 0.5) / 4.0)
            })),
            Sampler::Checker4 => {
                out.extend((0..16).filter(|k| (k % 4 + k / 4) % 2 == 0).map(|k| {
                    let (c, r) = cell4(k);
                    Vec2::new((c + 0.5) / 4.0, (r + 0.5) / 4.0)
                }))
            }
            Sampler::Jitter4 => out.extend((0..16).map(|k| {
                let (c, r) = cell4(k);
                let mut rng = SampleRng::new(pixel, k as u64, seed);
                Vec2::new((c + rng.next_f32()) / 4.0, (r + rng.next_f32()) / 4.0)
            })),
            Sampler::Random { samples } => out.extend((0..samples).map(|s| {
                let mut rng = SampleRng::new(pixel, s as u64, seed);
                Vec2::new(rng.next_f32(), rng.next_f32())
            })),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn positions(s: Sampler) -> Vec<Vec2> {
        let mut out = Vec::new();
        s.positions(17, 3, &mut out);
        out
    }

    #[test]
    fn counts_match_the_table_and_all_points_lie_in_the_pixel() {
        for name in Sampler::NAMES {
            let s = Sampler::from_name(name, None).unwrap();
            let p = positions(s);
            assert_eq!(p.len() as u32, s.samples_per_pixel(), "{name}");
            assert!(
                p.iter()
                    .all(|q| (0.0..1.0).contains(&q.x) && (0.0..1.0).contains(&q.y))
            );
        }
    }

    #[test]
    fn rooks8_has_one_sample_per_row_and_column() {
        let p = positions(Sampler::Rooks8);
        let mut rows = [false; 8];
        let mut cols = [false; 8];
        for q in p {
            cols[(q.x * 8.0) as usize] = true;
            rows[(q.y * 8.0) as usize] = true;
        }
        assert!(rows.iter().all(|&r| r) && cols.iter().all(|&c| c));
    }

    #[test]
    fn checker4_takes_the_even_cells() {
        let p = positions(Sampler::Checker4);
        assert_eq!(p[0], Vec2::new(0.125, 0.125));
        assert_eq!(p[1], Vec2::new(0.625, 0.125));
        assert_eq!(p[2], Vec2::new(0.375, 0.375));
    }

    #[test]
    fn jitter4_puts_one_point_in_each_cell_and_is_repeatable() {
        let p = positions(Sampler::Jitter4);
        for (k, q) in p.iter().enumerate() {
            assert_eq!(((q.x * 4.0) as usize, (q.y * 4.0) as usize), (k % 4, k / 4));
        }
        assert_eq!(p, positions(Sampler::Jitter4));
    }

    #[test]
    fn a_sample_count_is_refused_for_fixed_patterns() {
        assert!(Sampler::from_name("rgss", Some(8)).is_err());
        assert_eq!(
            Sampler::from_name("random", Some(32))
                .unwrap()
                .samples_per_pixel(),
            32
        );
        assert!(
            Sampler::from_name("adaptive", None)
                .unwrap_err()
                .contains("not implemented")
        );
    }
}
