//! Figures for `reports/images/`: every sampler's pattern drawn in a pixel square (the
//! thesis's figure of supersampling variants), and side-by-side crops of a render.

use image::{Rgb as Rgb8, RgbImage};

use crate::math::{Rgb, Vec2};
use crate::sampler::{Block, BlockSampler, Sampler, SamplerParams};

/// Side of one pattern panel, pixels; the pixel square spans its middle 80 %.
const PANEL: u32 = 200;
const MARGIN: f32 = 20.0;

/// The edge the feedback samplers see in the pattern figure: white below the line
/// y = 0.3 + 0.35 x across the pixel (y down), black above.
fn figure_edge(film: Vec2) -> Rgb {
    if film.y > 0.3 + 0.35 * film.x {
        Rgb::ONE
    } else {
        Rgb::ZERO
    }
}

/// Blends `color` into pixel (x, y) with coverage `alpha`.
fn blend(img: &mut RgbImage, x: i64, y: i64, color: [u8; 3], alpha: f32) {
    if x < 0 || y < 0 || x >= img.width() as i64 || y >= img.height() as i64 || alpha <= 0.0 {
        return;
    }
    let p = img.get_pixel_mut(x as u32, y as u32);
    for (c, &t) in p.0.iter_mut().zip(&color) {
        *c = (*c as f32 * (1.0 - alpha) + t as f32 * alpha).round() as u8;
    }
}

/// An anti-aliased filled disc.
fn disc(img: &mut RgbImage, cx: f32, cy: f32, r: f32, color: [u8; 3]) {
    let (x0, x1) = ((cx - r - 1.0).floor() as i64, (cx + r + 1.0).ceil() as i64);
    let (y0, y1) = ((cy - r - 1.0).floor() as i64, (cy + r + 1.0).ceil() as i64);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let d = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt();
            blend(img, x, y, color, (r + 0.5 - d).clamp(0.0, 1.0));
        }
    }
}

/// Every sampler of [`Sampler::NAMES`], in that order, five to a row: the pixel square
/// with a 4 × 4 grid, the edge the adaptive and statistical samplers react to (red), and a
/// dot per sample whose area is proportional to its reconstruction weight (a weight of 1
/// would be a disc of radius 40 px).
pub fn sampler_patterns(seed: u64) -> RgbImage {
    let cols = 5;
    let rows = Sampler::NAMES.len().div_ceil(cols) as u32;
    let mut img = RgbImage::from_pixel(cols as u32 * PANEL, rows * PANEL, Rgb8([255, 255, 255]));
    let side = PANEL as f32 - 2.0 * MARGIN;
    for (k, name) in Sampler::NAMES.iter().enumerate() {
        let sampler = Sampler::from_name(name, SamplerParams::default()).expect("a known sampler");
        let (ox, oy) = (
            (k % cols) as f32 * PANEL as f32 + MARGIN,
            (k / cols) as f32 * PANEL as f32 + MARGIN,
        );
        let to_panel = |q: Vec2| (ox + q.x * side, oy + q.y * side);
        // The pixel square, its 4 × 4 grid and the edge.
        for i in 0..=160 {
            let t = i as f32 / 160.0;
            for g in 0..=4 {
                let (grey, w) = if g == 0 || g == 4 {
                    ([90, 90, 90], 1.2)
                } else {
                    ([215, 215, 215], 0.6)
                };
                let s = g as f32 / 4.0;
                let (ax, ay) = to_panel(Vec2::new(s, t));
                disc(&mut img, ax, ay, w, grey);
                let (bx, by) = to_panel(Vec2::new(t, s));
                disc(&mut img, bx, by, w, grey);
            }
            let (ex, ey) = to_panel(Vec2::new(t, 0.3 + 0.35 * t));
            disc(&mut img, ex, ey, 0.8, [220, 60, 60]);
        }
        // Sample the one-pixel image and draw the samples by weight.
        let mut s = BlockSampler::new(&sampler, 1, Block { y0: 0, y1: 1 }, seed);
        while !s.is_done() {
            let radiance: Vec<Rgb> = s.round().iter().map(|q| figure_edge(q.film)).collect();
            s.submit(radiance);
        }
        for (q, w) in s.weights(0, 0) {
            let (px, py) = to_panel(q);
            disc(&mut img, px, py, (40.0 * w.sqrt()).max(1.5), [30, 60, 150]);
        }
    }
    img
}

/// The `w × h` region at (x, y) of `img`, each pixel blown up to `zoom × zoom`.
pub fn crop_zoom(img: &RgbImage, x: u32, y: u32, w: u32, h: u32, zoom: u32) -> RgbImage {
    RgbImage::from_fn(w * zoom, h * zoom, |i, j| {
        *img.get_pixel(x + i / zoom, y + j / zoom)
    })
}

/// The images in a grid of `columns`, in reading order, `gap` white pixels apart; cells
/// are as large as the largest image.
pub fn tile(images: &[RgbImage], columns: usize, gap: u32) -> RgbImage {
    let columns = columns.max(1);
    let rows = images.len().div_ceil(columns).max(1);
    let cell_w = images.iter().map(|i| i.width()).max().unwrap_or(1);
    let cell_h = images.iter().map(|i| i.height()).max().unwrap_or(1);
    let width = columns as u32 * cell_w + gap * (columns as u32 - 1);
    let height = rows as u32 * cell_h + gap * (rows as u32 - 1);
    let mut out = RgbImage::from_pixel(width, height, Rgb8([255, 255, 255]));
    for (k, img) in images.iter().enumerate() {
        let (x0, y0) = (
            (k % columns) as u32 * (cell_w + gap),
            (k / columns) as u32 * (cell_h + gap),
        );
        for (x, y, p) in img.enumerate_pixels() {
            out.put_pixel(x0 + x, y0 + y, *p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_land_in_reading_order() {
        let solid = |v: u8| RgbImage::from_pixel(2, 2, Rgb8([v, v, v]));
        let t = tile(&[solid(10), solid(20), solid(30)], 2, 1);
        assert_eq!((t.width(), t.height()), (5, 5));
        assert_eq!(t.get_pixel(0, 0).0[0], 10);
        assert_eq!(t.get_pixel(3, 0).0[0], 20);
        assert_eq!(t.get_pixel(0, 3).0[0], 30);
        assert_eq!(t.get_pixel(2, 0).0[0], 255, "the gap");
    }

    #[test]
    fn the_pattern_figure_has_a_panel_per_sampler() {
        let img = sampler_patterns(0);
        assert_eq!((img.width(), img.height()), (5 * PANEL, 2 * PANEL));
        // The single sampler's one dot (radius 40 px) covers a point off every grid line
        // near its panel's centre; the same point of the rgss panel is empty.
        let (x, y) = (PANEL / 2 + 15, PANEL / 2 + 15);
        assert_eq!(*img.get_pixel(x, y), Rgb8([30, 60, 150]));
        assert_eq!(*img.get_pixel(2 * PANEL + x, y), Rgb8([255, 255, 255]));
    }
}
