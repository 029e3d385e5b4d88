//! An analytic sky to light scenes 1 and 2 with: a gradient by elevation from horizon to
//! zenith, a glow and a disc of high radiance for the sun, and a ground below the
//! horizon — rendered into a lat-long or angular HDR environment map (`raypack probe`).

use crate::background::Mapping;
use crate::framebuffer::ImageMemory;
use crate::math::spherical::{direction_from_angular, direction_from_latlong};
use crate::math::{Rgb, Vec2, Vec3};
use crate::render::Framebuffer;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sky {
    /// Unit direction towards the sun.
    pub sun: Vec3,
    /// Angular radius of the sun disc, degrees.
    pub sun_radius_degrees: f32,
    pub sun_radiance: Rgb,
    pub zenith: Rgb,
    pub horizon: Rgb,
    pub ground: Rgb,
}

impl Default for Sky {
    /// A clear afternoon sky; the sun stands where scene 2's point light is, seen from
    /// the origin, so highlights and sun glints agree.
    fn default() -> Sky {
        Sky {
            sun: Vec3::new(4.0, 6.0, 5.0).normalize(),
            sun_radius_degrees: 2.0,
            sun_radiance: Rgb::new(60.0, 56.0, 48.0),
            zenith: Rgb::new(0.16, 0.32, 0.80),
            horizon: Rgb::new(0.78, 0.85, 0.98),
            ground: Rgb::new(0.24, 0.21, 0.17),
        }
    }
}

impl Sky {
    /// Radiance arriving from the unit direction `d`.
    pub fn radiance(&self, d: Vec3) -> Rgb {
        let cos_sun = d.dot(self.sun);
        if cos_sun >= self.sun_radius_degrees.to_radians().cos() {
            return self.sun_radiance;
        }
        if d.y < 0.0 {
            // The ground, fading into a hazy band just below the horizon.
            let haze = (d.y * 25.0).exp();
            return self.ground.lerp(0.6 * self.horizon, haze);
        }
        let sky = self.horizon.lerp(self.zenith, d.y.powf(0.45));
        // A soft glow around the sun.
        let glow = 0.6 * cos_sun.max(0.0).powi(48) * Rgb::new(1.0, 0.9, 0.7);
        sky + glow
    }

    /// The sky as an environment map of `width × height` texels, each the mean of a 2 × 2
    /// grid of directions inside it (so the sun's rim is anti-aliased). Texels of an
    /// angular map outside its disc are black. An error if the allocator has not the
    /// memory for it.
    pub fn render(
        &self,
        mapping: Mapping,
        width: u32,
        height: u32,
    ) -> Result<Framebuffer, ImageMemory> {
        let mut fb = Framebuffer::new(width, height)?;
        for y in 0..height {
            for x in 0..width {
                let mut sum = Rgb::ZERO;
                for (sx, sy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                    let uv = Vec2::new(
                        (x as f32 + sx) / width as f32,
                        (y as f32 + sy) / height as f32,
                    );
                    let inside =
                        mapping == Mapping::LatLong || (2.0 * uv - Vec2::ONE).length() <= 1.0;
                    if inside {
                        let d = match mapping {
                            Mapping::LatLong => direction_from_latlong(uv),
                            Mapping::Angular => direction_from_angular(uv),
                        };
                        sum += self.radiance(d);
                    }
                }
                fb.pixels[y as usize * width as usize + x as usize] = 0.25 * sum;
            }
        }
        Ok(fb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sun_sky_and_ground_are_where_they_belong() {
        let sky = Sky::default();
        assert_eq!(sky.radiance(sky.sun), sky.sun_radiance);
        let up = sky.radiance(Vec3::Y);
        let horizon = sky.radiance(Vec3::new(0.0, 0.01, -1.0).normalize());
        assert!(up.z > up.x, "the zenith is blue");
        assert!(horizon.x > up.x, "the horizon is paler");
        let ground = sky.radiance(-Vec3::Y);
        assert!((ground - sky.ground).length() < 1e-3);
    }

    #[test]
    fn the_sun_lands_in_the_lat_long_map_where_the_mapping_puts_it() {
        let sky = Sky::default();
        let fb = sky.render(Mapping::LatLong, 256, 128).unwrap();
        let brightest = (0..fb.pixels.len())
            .max_by(|&a, &b| fb.pixels[a].x.total_cmp(&fb.pixels[b].x))
            .unwrap();
        let uv = crate::math::spherical::latlong_from_direction(sky.sun);
        let (x, y) = ((brightest % 256) as f32, (brightest / 256) as f32);
        assert!((x + 0.5 - uv.x * 256.0).abs() <= 2.0 && (y + 0.5 - uv.y * 128.0).abs() <= 2.0);
    }
}
