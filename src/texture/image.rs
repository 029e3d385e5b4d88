//! Image maps: a grid of linear RGB texels loaded from PNG, Radiance HDR or OpenEXR,
//! looked up with bilinear filtering. Textures, height maps and environment probes all
//! read through this one lookup.

use std::path::Path;

use crate::math::color::srgb_decode;
use crate::math::{Rgb, Vec2};
use crate::scene::MAX_RADIANCE;

/// What happens outside [0, 1) along one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// Tile the image.
    Repeat,
    /// Extend the edge texels.
    Clamp,
}

/// How stored values become texel values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// Colour: integer (8- and 16-bit) files are sRGB-encoded and are decoded to linear;
    /// float files (HDR, EXR) are linear already.
    Color,
    /// Data (height maps): values as stored, scaled to [0, 1] for integer files.
    Data,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ImageMap {
    pub width: u32,
    pub height: u32,
    /// Row-major, top row first.
    texels: Vec<Rgb>,
}

impl ImageMap {
    /// An image of `width × height` texels, row-major from the top.
    pub fn new(width: u32, height: u32, texels: Vec<Rgb>) -> ImageMap {
        assert!(width > 0 && height > 0, "an image map has texels");
        assert_eq!(texels.len(), width as usize * height as usize);
        ImageMap {
            width,
            height,
            texels,
        }
    }

    /// Reads `path` (format by its extension) into linear texels. Without the image
    /// crate's own cap on what a decoder may allocate (512 MiB): the scene loader checks
    /// the decoded size against `--memory-limit` before it asks for this.
    pub fn load(path: &Path, encoding: Encoding) -> Result<ImageMap, String> {
        let mut reader = image::ImageReader::open(path).map_err(|e| e.to_string())?;
        reader.no_limits();
        let img = reader.decode().map_err(|e| e.to_string())?;
        let float_file = matches!(
            img.color(),
            image::ColorType::Rgb32F | image::ColorType::Rgba32F
        );
        let rgb = img.into_rgb32f();
        let decode = encoding == Encoding::Color && !float_file;
        let texels = rgb
            .pixels()
            .map(|p| {
                let c = Rgb::from(p.0);
                if decode {
                    Rgb::new(srgb_decode(c.x), srgb_decode(c.y), srgb_decode(c.z))
                } else {
                    c
                }
            })
            .collect::<Vec<_>>();
        if !texels.iter().all(|t| t.is_finite()) {
            return Err("the image holds values that are not finite numbers".to_string());
        }
        if let Some(t) = texels
            .iter()
            .find(|t| t.min_element() < 0.0 || t.max_element() > MAX_RADIANCE)
        {
            return Err(format!(
                "the image holds the value {t}; texels must lie in [0, {MAX_RADIANCE}]"
            ));
        }
        if rgb.width() == 0 || rgb.height() == 0 {
            return Err("the image is empty".to_string());
        }
        Ok(ImageMap::new(rgb.width(), rgb.height(), texels))
    }

    /// Bytes its texels take.
    pub fn bytes(&self) -> u64 {
        (self.texels.len() * std::mem::size_of::<Rgb>()) as u64
    }

    /// The per-channel maximum over all texels.
    pub fn max_texel(&self) -> Rgb {
        self.texels.iter().fold(Rgb::ZERO, |m, &t| m.max(t))
    }

    /// Texel (x, y): column x, row y from the top.
    pub fn texel(&self, x: u32, y: u32) -> Rgb {
        self.texels[y as usize * self.width as usize + x as usize]
    }

    /// The bilinearly filtered value at `uv` (v down; texel (x, y) has its centre at
    /// ((x + ½)/width, (y + ½)/height), where the lookup returns it exactly).
    pub fn bilinear(&self, uv: Vec2, wrap_u: Wrap, wrap_v: Wrap) -> Rgb {
        self.filter(self.footprint(uv, wrap_u, wrap_v))
    }

    /// The texels [`ImageMap::bilinear`] reads at `uv`, and their weights. A texel
    /// coordinate that overflows reads as the largest finite one of its sign (the last
    /// texel when clamped), a NaN one as 0: it has no fraction left to filter by, and
    /// must not make a NaN.
    #[inline]
    pub fn footprint(&self, uv: Vec2, wrap_u: Wrap, wrap_v: Wrap) -> Footprint {
        let finite = |c: f32| match c.is_nan() {
            true => 0.0,
            false => c.clamp(-f32::MAX, f32::MAX),
        };
        let x = finite(uv.x * self.width as f32 - 0.5);
        let y = finite(uv.y * self.height as f32 - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let index = |i: f32, n: u32, wrap: Wrap| -> u32 {
            let i = i as i64;
            match wrap {
                // Inside the image already (nearly always): no integer division.
                Wrap::Repeat if (0..n as i64).contains(&i) => i as u32,
                Wrap::Repeat => i.rem_euclid(n as i64) as u32,
                Wrap::Clamp => i.clamp(0, n as i64 - 1) as u32,
            }
        };
        Footprint {
            x: [
                index(x0, self.width, wrap_u),
                index(x0 + 1.0, self.width, wrap_u),
            ],
            y: [
                index(y0, self.height, wrap_v),
                index(y0 + 1.0, self.height, wrap_v),
            ],
            fx: x - x0,
            fy: y - y0,
        }
    }

    /// The weighted sum of a footprint's texels.
    #[inline]
    pub fn filter(&self, f: Footprint) -> Rgb {
        let ([xa, xb], [ya, yb], fx, fy) = (f.x, f.y, f.fx, f.fy);
        let top = self.texel(xa, ya) * (1.0 - fx) + self.texel(xb, ya) * fx;
        let bottom = self.texel(xa, yb) * (1.0 - fx) + self.texel(xb, yb) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Asks for a footprint's texels to be brought into the caches ahead of
    /// [`ImageMap::filter`], which does not then wait for them one lookup after another
    /// (x86-64; elsewhere nothing).
    #[inline]
    pub fn prefetch(&self, f: Footprint) {
        #[cfg(target_arch = "x86_64")]
        for y in f.y {
            for x in f.x {
                let texel: *const Rgb = &self.texels[y as usize * self.width as usize + x as usize];
                // SAFETY: a prefetch only hints; it reads nothing and cannot fault (and
                // the address is a texel's).
                unsafe {
                    std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                        texel.cast(),
                    )
                };
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = f;
    }
}

/// The four texels of a bilinear lookup, columns `x` and rows `y`, and the weights of
/// the second column and row.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Footprint {
    x: [u32; 2],
    y: [u32; 2],
    fx: f32,
    fy: f32,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> ImageMap {
        let texels = (0..12).map(|i| Rgb::splat(i as f32)).collect();
        ImageMap::new(4, 3, texels)
    }

    #[test]
    fn texel_centres_return_the_texel() {
        let m = ramp();
        for y in 0..3 {
            for x in 0..4 {
                let uv = Vec2::new((x as f32 + 0.5) / 4.0, (y as f32 + 0.5) / 3.0);
                for wrap in [Wrap::Repeat, Wrap::Clamp] {
                    assert_eq!(m.bilinear(uv, wrap, wrap), m.texel(x, y), "({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn between_centres_it_interpolates_and_wraps_or_clamps() {
        let m = ramp();
        // Halfway between texels (1, 0) and (2, 0).
        assert_eq!(
            m.bilinear(Vec2::new(0.5, 0.5 / 3.0), Wrap::Clamp, Wrap::Clamp),
            Rgb::splat(1.5)
        );
        // Left of the first centre: repeat blends with the last column, clamp holds.
        let uv = Vec2::new(0.0, 0.5 / 3.0);
        assert_eq!(m.bilinear(uv, Wrap::Repeat, Wrap::Clamp), Rgb::splat(1.5));
        assert_eq!(m.bilinear(uv, Wrap::Clamp, Wrap::Clamp), Rgb::splat(0.0));
    }

    /// A uv whose texel coordinate overflows, or is NaN, reads a texel, not a NaN; a
    /// huge finite one has no fraction left and reads a whole texel. Clamped, the far
    /// edges read the edge texels.
    #[test]
    fn uv_beyond_precision_reads_a_texel() {
        let m = ramp();
        let clamped = |u: f32| m.bilinear(Vec2::new(u, u), Wrap::Clamp, Wrap::Clamp);
        assert_eq!(clamped(f32::INFINITY), m.texel(3, 2));
        assert_eq!(clamped(f32::MAX), m.texel(3, 2));
        assert_eq!(clamped(f32::NEG_INFINITY), m.texel(0, 0));
        for u in [f32::MAX, -f32::MAX, f32::INFINITY, f32::NAN, 1e30] {
            for wrap in [Wrap::Repeat, Wrap::Clamp] {
                let c = m.bilinear(Vec2::new(u, u), wrap, wrap);
                assert!(c.is_finite(), "{u}: {c:?}");
                let texel = (0..3).any(|y| (0..4).any(|x| m.texel(x, y) == c));
                assert!(texel, "{u}: {c:?}");
            }
        }
    }
}
