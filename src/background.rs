//! The background shader: the radiance of a ray that hits nothing — a constant colour,
//! or an HDR environment probe looked up by direction (lat-long or Debevec's angular map).

use std::sync::Arc;

use wide::f32x16;

use crate::math::lanes::{Lanes, V3};
use crate::math::spherical::{angular_from_directions, latlong_from_directions};
use crate::math::{Mat3, Rgb, Vec2, Vec3, from_glam, to_glam};
use crate::texture::{Footprint, ImageMap, Wrap};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mapping {
    LatLong,
    Angular,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Background {
    Constant(Rgb),
    Probe {
        map: Arc<ImageMap>,
        mapping: Mapping,
        /// World direction → probe direction (the inverse of the probe's rotation).
        to_probe: Mat3,
        intensity: f32,
    },
}

impl Background {
    /// An environment probe turned by `degrees` about +y (counter-clockwise seen from above).
    pub fn probe(map: Arc<ImageMap>, mapping: Mapping, degrees: f32, intensity: f32) -> Background {
        Background::Probe {
            map,
            mapping,
            to_probe: Mat3::from_rotation_y(-degrees.to_radians()),
            intensity,
        }
    }

    /// The radiance of every direction, if that is one.
    pub fn constant(&self) -> Option<Rgb> {
        match self {
            Background::Constant(c) => Some(*c),
            Background::Probe { .. } => None,
        }
    }

    /// Radiance arriving along `-dir` from infinitely far away (`dir` unit length).
    /// Inlined, so that a constant background costs a tracer nothing but a load.
    #[inline(always)]
    pub fn radiance(&self, dir: Vec3) -> Rgb {
        self.constant().unwrap_or_else(|| self.probe_radiance(dir))
    }

    /// [`Background::radiance`] of each direction of `dirs`, into `out` (the same bits).
    /// A probe finds the map coordinates of 16 directions at once (lanes of
    /// [`latlong_from_directions`] or [`angular_from_directions`]), then their texels,
    /// asking the caches for them, then filters them: a lookup into a large probe (6 MiB
    /// at 1024 × 512) mostly misses the caches, and this way the misses overlap instead
    /// of each waiting for the last.
    pub fn radiance_of_each(&self, dirs: &[Vec3], out: &mut [Rgb]) {
        assert_eq!(dirs.len(), out.len(), "a radiance for each direction");
        let Some((map, mapping, intensity)) = self.probe_parts() else {
            return out.fill(self.constant().expect("a constant background"));
        };
        const BATCH: usize = 16;
        let mut footprints = [Footprint::default(); BATCH];
        for (dirs, out) in dirs.chunks(BATCH).zip(out.chunks_mut(BATCH)) {
            let mut columns = [[0.0f32; BATCH]; 3];
            for (i, &dir) in dirs.iter().enumerate() {
                let d = self.in_probe(dir);
                (columns[0][i], columns[1][i], columns[2][i]) = (d.x, d.y, d.z);
            }
            let [x, y, z] = columns.map(|c| f32x16::load(&c));
            let (u, v) = mapping.coordinates(V3::new(x, y, z));
            let (u, v) = (u.to_array(), v.to_array());
            for (i, f) in footprints.iter_mut().enumerate().take(dirs.len()) {
                *f = map.footprint(Vec2::new(u[i], v[i]), mapping.wrap_u(), Wrap::Clamp);
                map.prefetch(*f);
            }
            for (out, &f) in out.iter_mut().zip(&footprints) {
                *out = intensity * map.filter(f);
            }
        }
    }

    /// [`Background::radiance`] of a probe: its filtered texels at `dir`, scaled.
    #[inline(never)]
    fn probe_radiance(&self, dir: Vec3) -> Rgb {
        let (map, mapping, intensity) = self.probe_parts().expect("a probe");
        let (u, v) = mapping.coordinates::<f32>(self.in_probe(dir).into());
        let footprint = map.footprint(Vec2::new(u, v), mapping.wrap_u(), Wrap::Clamp);
        intensity * map.filter(footprint)
    }

    /// A probe's map, mapping and intensity; `None` for a constant background.
    #[inline(always)]
    fn probe_parts(&self) -> Option<(&ImageMap, Mapping, f32)> {
        match self {
            Background::Probe {
                map,
                mapping,
                intensity,
                ..
            } => Some((map, *mapping, *intensity)),
            Background::Constant(_) => None,
        }
    }

    /// World direction `dir` in the probe's frame.
    #[inline(always)]
    fn in_probe(&self, dir: Vec3) -> Vec3 {
        let Background::Probe { to_probe, .. } = self else {
            unreachable!("a probe");
        };
        from_glam(*to_probe * to_glam(dir))
    }
}

impl Mapping {
    /// The map coordinates (u, v) of each lane's direction (in the probe's frame): one
    /// function for a probe's lookups alone and 16 at a time, so both take the same.
    #[inline(always)]
    fn coordinates<L: Lanes>(self, d: V3<L>) -> (L, L) {
        match self {
            Mapping::LatLong => latlong_from_directions(d),
            Mapping::Angular => angular_from_directions(d),
        }
    }

    /// How the map's u wraps: round for lat-long, whose u is the longitude; clamped for
    /// the angular map, whose u is a coordinate on its disc.
    fn wrap_u(self) -> Wrap {
        match self {
            Mapping::LatLong => Wrap::Repeat,
            Mapping::Angular => Wrap::Clamp,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A probe whose texel (x, y) holds (x, y, 0): the lookup says where it landed.
    fn coordinates(width: u32, height: u32) -> Arc<ImageMap> {
        let texels = (0..height)
            .flat_map(|y| (0..width).map(move |x| Rgb::new(x as f32, y as f32, 0.0)))
            .collect();
        Arc::new(ImageMap::new(width, height, texels))
    }

    /// The texel a direction's lookup lands on: the bilinear weights are all on it when
    /// the uv is that texel's centre.
    fn landed(bg: &Background, d: Vec3) -> Vec2 {
        let c = bg.radiance(d);
        Vec2::new(c.x, c.y)
    }

    #[test]
    fn axis_directions_land_on_the_texels_the_mappings_define() {
        // Odd sizes put texel centres at u, v = ½ and the lat-long ¼ / ¾ points on
        // centres too: 2k + 1 = 4j + 2 has no solution, so use 9 × 5 for the centre
        // and a size of 4m + 2 columns (here 10) for ±x.
        let ll = Background::probe(coordinates(9, 5), Mapping::LatLong, 0.0, 1.0);
        assert_eq!(landed(&ll, -Vec3::Z), Vec2::new(4.0, 2.0));
        let ll = Background::probe(coordinates(10, 5), Mapping::LatLong, 0.0, 1.0);
        assert_eq!(landed(&ll, Vec3::X), Vec2::new(7.0, 2.0));
        assert_eq!(landed(&ll, -Vec3::X), Vec2::new(2.0, 2.0));
        // Poles: the top and bottom rows (clamped).
        assert_eq!(landed(&ll, Vec3::Y).y, 0.0);
        assert_eq!(landed(&ll, -Vec3::Y).y, 4.0);
        // +z is the lat-long seam (u = 0 ≡ 1): half-way between the last and first columns.
        assert_eq!(landed(&ll, Vec3::Z), Vec2::new(4.5, 2.0));
        // Angular map: −z at the centre (9 × 9), ±x and ±y half-way to the rim (10 × 10).
        let ang = Background::probe(coordinates(9, 9), Mapping::Angular, 0.0, 1.0);
        assert_eq!(landed(&ang, -Vec3::Z), Vec2::new(4.0, 4.0));
        let ang = Background::probe(coordinates(10, 10), Mapping::Angular, 0.0, 1.0);
        assert_eq!(landed(&ang, Vec3::X), Vec2::new(7.0, 4.5));
        assert_eq!(landed(&ang, Vec3::Y), Vec2::new(4.5, 2.0));
        assert_eq!(landed(&ang, -Vec3::Y), Vec2::new(4.5, 7.0));
        // +z is the rim: the bottom row, clamped.
        assert_eq!(landed(&ang, Vec3::Z), Vec2::new(4.5, 9.0));
    }

    #[test]
    fn the_radiance_of_each_direction_is_its_radiance() {
        // A map with different texels everywhere, so that any wrong texel or weight shows.
        let texels = (0..64 * 32)
            .map(|i| Rgb::new((i % 97) as f32, (i % 89) as f32 * 0.5, (i / 64) as f32))
            .collect();
        let map = Arc::new(ImageMap::new(64, 32, texels));
        // Directions everywhere, the poles, the seam and the axes among them; more than
        // one batch, and a last one that is not full.
        let mut dirs: Vec<Vec3> = (0..237)
            .map(|i| {
                let (a, b) = (i as f32 * 0.731, i as f32 * 0.377);
                Vec3::new(a.cos() * b.sin(), b.cos(), a.sin() * b.sin()).normalize()
            })
            .collect();
        dirs.extend([Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]);
        // Signed zeros, and NaN directions of either sign (a degenerate ray's).
        let nan = f32::NAN;
        dirs.extend([
            Vec3::new(-0.0, 1.0, -0.0),
            Vec3::new(0.0, -0.0, -1.0),
            Vec3::new(nan, 0.0, -1.0),
            Vec3::new(-nan, 0.5, 0.5),
            Vec3::splat(nan),
            Vec3::splat(-nan),
        ]);
        for mapping in [Mapping::LatLong, Mapping::Angular] {
            let bg = Background::probe(Arc::clone(&map), mapping, 33.0, 1.5);
            for n in [0, 1, 16, dirs.len()] {
                let mut out = vec![Rgb::splat(-1.0); n];
                bg.radiance_of_each(&dirs[..n], &mut out);
                for (d, c) in dirs.iter().zip(&out) {
                    let one = bg.radiance(*d);
                    assert_eq!(
                        c.to_array().map(f32::to_bits),
                        one.to_array().map(f32::to_bits)
                    );
                }
            }
        }
        let sky = Background::Constant(Rgb::new(0.1, 0.2, 0.3));
        let mut out = vec![Rgb::ZERO; 20];
        sky.radiance_of_each(&dirs[..20], &mut out);
        assert!(out.iter().all(|&c| c == Rgb::new(0.1, 0.2, 0.3)));
    }

    #[test]
    fn rotation_and_intensity() {
        let ll = Background::probe(coordinates(10, 5), Mapping::LatLong, 90.0, 2.0);
        // Turned 90° counter-clockwise from above, the probe's −z now lies towards −x.
        let c = ll.radiance(-Vec3::X);
        assert!(
            (Vec2::new(c.x, c.y) / 2.0 - Vec2::new(4.5, 2.0)).length() < 1e-4,
            "{c}"
        );
    }
}
