//! The fixed per-pixel patterns of SCENES.md: positions in the pixel's unit square (y
//! down), each sample weighted alike.

use super::Sampler;
use crate::math::{SampleRng, Vec2};

/// SCENES.md's 8-rooks permutation: sample i sits in row `p[i]` of the 8×8 grid.
const ROOKS8: [u32; 8] = [0, 4, 7, 5, 2, 6, 1, 3];
/// Rotated-grid supersampling, 4 samples.
const RGSS: [(f32, f32); 4] = [
    (0.375, 0.125),
    (0.875, 0.375),
    (0.625, 0.875),
    (0.125, 0.625),
];

/// A uniform random point in the pixel: sample `k` of pixel `pixel` (`random`,
/// `statistical`).
pub fn random_position(pixel: u64, k: u64, seed: u64) -> Vec2 {
    SampleRng::new(pixel, k, seed).next_2d()
}

/// Whether the fixed pattern of `sampler` differs from pixel to pixel (its positions are
/// random), so that [`fixed_positions`] must be asked for every pixel, not once; true
/// also of the samplers that have no fixed pattern.
pub fn varies_by_pixel(sampler: &Sampler) -> bool {
    // Every sampler named, so that a new one has to be placed here.
    match sampler {
        Sampler::Jitter4 | Sampler::Random { .. } => true,
        Sampler::Single | Sampler::Rgss | Sampler::Rooks8 | Sampler::Grid4 | Sampler::Checker4 => {
            false
        }
        // Not fixed patterns: they sample pixel by pixel as they refine.
        Sampler::Quincunx | Sampler::Adaptive { .. } | Sampler::Statistical { .. } => true,
    }
}

/// Writes the positions of a fixed-pattern sampler for pixel `pixel` (row-major index)
/// into `out`, replacing what it held; `None` for the samplers whose samples are not a
/// per-pixel pattern (`quincunx`, `adaptive`, `statistical`).
pub fn fixed_positions(
    sampler: &Sampler,
    pixel: u64,
    seed: u64,
    out: &mut Vec<Vec2>,
) -> Option<()> {
    out.clear();
    let cell4 = |k: u32| ((k % 4) as f32, (k / 4) as f32);
    let centre4 = |k: u32| {
        let (c, r) = cell4(k);
        Vec2::new((c + 0.5) / 4.0, (r + 0.5) / 4.0)
    };
    match *sampler {
        Sampler::Single => out.push(Vec2::splat(0.5)),
        Sampler::Rgss => out.extend(RGSS.iter().map(|&(x, y)| Vec2::new(x, y))),
        Sampler::Rooks8 => out.extend(
            (0..8).map(|i| Vec2::new((i as f32 + 0.5) / 8.0, (ROOKS8[i] as f32 + 0.5) / 8.0)),
        ),
        Sampler::Grid4 => out.extend((0..16).map(centre4)),
        Sampler::Checker4 => out.extend((0..16).filter(|k| (k % 4 + k / 4) % 2 == 0).map(centre4)),
        Sampler::Jitter4 => out.extend((0..16).map(|k| {
            let (c, r) = cell4(k);
            let j = SampleRng::new(pixel, k as u64, seed).next_2d();
            Vec2::new((c + j.x) / 4.0, (r + j.y) / 4.0)
        })),
        Sampler::Random { samples } => {
            out.extend((0..samples as u64).map(|k| random_position(pixel, k, seed)))
        }
        Sampler::Quincunx | Sampler::Adaptive { .. } | Sampler::Statistical { .. } => return None,
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::SamplerParams;

    fn positions(name: &str, seed: u64) -> Vec<Vec2> {
        let s = Sampler::from_name(name, SamplerParams::default()).unwrap();
        let mut out = Vec::new();
        fixed_positions(&s, 17, seed, &mut out).unwrap();
        out
    }

    #[test]
    fn counts_match_the_table_and_all_points_lie_in_the_pixel() {
        for name in [
            "single", "rgss", "rooks8", "grid4", "checker4", "jitter4", "random",
        ] {
            let s = Sampler::from_name(name, SamplerParams::default()).unwrap();
            let p = positions(name, 3);
            assert_eq!(p.len() as u32, s.max_samples_per_pixel(), "{name}");
            assert!(
                p.iter()
                    .all(|q| (0.0..1.0).contains(&q.x) && (0.0..1.0).contains(&q.y))
            );
        }
    }

    #[test]
    fn rgss_grid4_and_checker4_sit_exactly_where_scenes_md_says() {
        let rgss = positions("rgss", 0);
        assert_eq!(
            rgss,
            [
                (0.375, 0.125),
                (0.875, 0.375),
                (0.625, 0.875),
                (0.125, 0.625)
            ]
            .map(|(x, y)| Vec2::new(x, y))
        );
        let grid = positions("grid4", 0);
        for (k, q) in grid.iter().enumerate() {
            assert_eq!(
                *q,
                Vec2::new((k % 4) as f32 * 0.25 + 0.125, (k / 4) as f32 * 0.25 + 0.125)
            );
        }
        // SCENES.md: the cell centres where column + row is even, written out.
        let checker = positions("checker4", 0);
        let (a, b, c, d) = (0.125, 0.375, 0.625, 0.875);
        let expected = [
            (a, a),
            (c, a),
            (b, b),
            (d, b),
            (a, c),
            (c, c),
            (b, d),
            (d, d),
        ]
        .map(|(x, y)| Vec2::new(x, y));
        assert_eq!(checker, expected);
    }

    #[test]
    fn rooks8_has_one_sample_per_row_and_column_in_the_scenes_permutation() {
        let rooks = positions("rooks8", 0);
        let mut rows = [0; 8];
        let mut cols = [0; 8];
        for q in &rooks {
            cols[(q.x * 8.0) as usize] += 1;
            rows[(q.y * 8.0) as usize] += 1;
        }
        assert_eq!((rows, cols), ([1; 8], [1; 8]));
        // SCENES.md: ((i + 0.5)/8, (p_i + 0.5)/8) for p = [0, 4, 7, 5, 2, 6, 1, 3], written
        // out in eighths.
        let expected = [
            (1, 1),
            (3, 9),
            (5, 15),
            (7, 11),
            (9, 5),
            (11, 13),
            (13, 3),
            (15, 7),
        ]
        .map(|(x, y)| Vec2::new(x as f32 / 16.0, y as f32 / 16.0));
        assert_eq!(rooks, expected);
    }

    #[test]
    fn jitter4_puts_one_point_in_each_cell_repeatably_and_moves_with_the_seed() {
        let p = positions("jitter4", 3);
        for (k, q) in p.iter().enumerate() {
            assert_eq!(((q.x * 4.0) as usize, (q.y * 4.0) as usize), (k % 4, k / 4));
        }
        assert_eq!(p, positions("jitter4", 3));
        assert_ne!(p, positions("jitter4", 4));
    }

    /// What lets the block sampler make a pattern once per block: the patterns that
    /// [`varies_by_pixel`] calls fixed are the same in every pixel under every seed, and
    /// the others do differ.
    #[test]
    fn only_the_random_patterns_vary_by_pixel() {
        for name in Sampler::NAMES {
            let s = Sampler::from_name(name, SamplerParams::default()).unwrap();
            if fixed_positions(&s, 0, 0, &mut Vec::new()).is_none() {
                assert!(varies_by_pixel(&s), "{name} is not one fixed pattern");
                continue;
            }
            let at = |pixel, seed| {
                let mut out = Vec::new();
                fixed_positions(&s, pixel, seed, &mut out).unwrap();
                out
            };
            let same = (0..64).all(|pixel| at(pixel, pixel + 1) == at(0, 0));
            assert_eq!(same, !varies_by_pixel(&s), "{name}");
        }
    }
}
