//! The linear float framebuffer both tracers render into.
//!
//! An image of 640×480 takes 3.5 MiB. Its memory is taken zeroed from the allocator
//! (`calloc`: fresh pages from the system are zero already), not written black by a pass
//! of ours, so each page is first touched by the tile that writes its pixels, on that
//! tile's thread. Huge pages (`madvise(MADV_HUGEPAGE)`) were tried and dropped: on this
//! machine their first touch sometimes stalled a render for 15 ms while the kernel
//! compacted memory, and over 40 alternated renders of scene 3 (W = 8, one thread)
//! they were no faster: 14.6 against 14.4 ms at the fastest, 19.7 against 19.3 in the
//! median.

use std::alloc::{self, Layout};

use crate::math::Rgb;

/// Linear float RGB, row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    pub width: u32,
    pub height: u32,
    pub pixels: Box<[Rgb]>,
}

impl Framebuffer {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Framebuffer {
        Framebuffer {
            width,
            height,
            pixels: zeroed(width as usize * height as usize),
        }
    }

    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        self.pixels[y as usize * self.width as usize + x as usize]
    }
}

/// `len` black pixels, from `alloc_zeroed` (`Box::new_zeroed_slice` is younger than our
/// minimum Rust).
fn zeroed(len: usize) -> Box<[Rgb]> {
    if len == 0 {
        return Box::new([]);
    }
    let layout = Layout::array::<Rgb>(len).expect("a framebuffer within the address space");
    // SAFETY: the layout's size is not zero.
    let raw = unsafe { alloc::alloc_zeroed(layout) }.cast::<Rgb>();
    if raw.is_null() {
        alloc::handle_alloc_error(layout);
    }
    // SAFETY: `len` `Rgb`s from the global allocator, with the layout a `Box<[Rgb]>` of
    // them frees; all bits zero is an `Rgb` (three +0.0 floats), black.
    unsafe { Box::from_raw(std::ptr::slice_from_raw_parts_mut(raw, len)) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framebuffers_start_black_and_take_every_pixel() {
        for (width, height) in [(0, 0), (1, 1), (640, 480), (700, 1100), (3, 0)] {
            let mut fb = Framebuffer::new(width, height);
            assert_eq!(fb.pixels.len(), (width * height) as usize);
            assert!(
                fb.pixels.iter().all(|&c| c == Rgb::ZERO),
                "{width}×{height}"
            );
            fb.pixels.fill(Rgb::ONE);
            assert!(fb.pixels.iter().all(|&c| c == Rgb::ONE), "{width}×{height}");
        }
    }

    #[test]
    fn pixels_are_written_cloned_and_compared() {
        let mut fb = Framebuffer::new(700, 1100);
        fb.pixels[5] = Rgb::new(1.0, 2.0, 3.0);
        let last = fb.pixels.len() - 1;
        fb.pixels[last] = Rgb::ONE;
        let copy = fb.clone();
        assert_eq!(copy, fb);
        assert_eq!(copy.pixel(5, 0), Rgb::new(1.0, 2.0, 3.0));
        assert_eq!(copy.pixel(699, 1099), Rgb::ONE);
        let mut other = copy.clone();
        other.pixels[0].x = 0.5;
        assert_ne!(other, fb);
    }
}
