//! The linear float framebuffer both tracers render into, and the unwritten one a render
//! fills tile by tile.
//!
//! An image of 640×480 takes 3.5 MiB. A render takes its memory unwritten
//! ([`Unwritten`]): each tile writes each of its pixels once, on its own thread, so no
//! pass of ours writes the image black first. That matters in a process that renders
//! again and again (a benchmark): after the first images are freed, glibc keeps such
//! blocks in its heap, and memory taken zeroed from there is cleared by `calloc` on the
//! calling thread while the workers wait. In a fresh process the pages come from the
//! system either way and are first touched by the tile that writes them. Huge pages
//! (`madvise(MADV_HUGEPAGE)`) were tried and dropped: their first touch could stall a
//! render while the kernel compacted memory, and in alternated renders of scene 3 they
//! were no faster.

use std::alloc::{self, Layout};
use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::math::Rgb;

/// Linear float RGB, row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    pub width: u32,
    pub height: u32,
    pub pixels: Box<[Rgb]>,
}

impl Framebuffer {
    /// A black image, or the error of an allocator that has not the memory for it.
    pub fn new(width: u32, height: u32) -> Result<Framebuffer, ImageMemory> {
        Ok(Framebuffer {
            width,
            height,
            pixels: zeroed(width, height)?,
        })
    }

    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        self.pixels[y as usize * self.width as usize + x as usize]
    }
}

/// A framebuffer being rendered: its pixels not written yet, handed out once, in
/// disjoint chunks, each of which is written whole, once ([`UnwrittenChunk::write_each`]).
pub struct Unwritten {
    width: u32,
    height: u32,
    pixels: Box<[MaybeUninit<Rgb>]>,
    /// Whether the pixels have been handed out.
    handed_out: bool,
    /// Pixels the chunks have written.
    written: AtomicUsize,
}

/// The memory for an image's pixels was not to be had.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("cannot allocate the {width}×{height} image: {bytes} bytes are not to be had")]
pub struct ImageMemory {
    pub width: u32,
    pub height: u32,
    pub bytes: u64,
}

impl ImageMemory {
    /// How many values of type `T` `per_pixel` of them a pixel of a `width` × `height`
    /// image are, if the address space holds them, and the error that names their bytes
    /// (up to 2⁶⁴ · `per_pixel` values, more than a u64 holds: the bytes saturate).
    fn values<T>(
        width: u32,
        height: u32,
        per_pixel: u64,
    ) -> (Result<usize, ImageMemory>, ImageMemory) {
        let len = u128::from(per_pixel) * u128::from(width) * u128::from(height);
        let error = ImageMemory {
            width,
            height,
            bytes: (len.saturating_mul(size_of::<T>() as u128)).min(u64::MAX as u128) as u64,
        };
        (usize::try_from(len).map_err(|_| error), error)
    }

    /// An empty vector with room for (at least) `per_pixel` values of type `T` for each
    /// pixel of a `width` × `height` image (an image's pixels, or its channels), or the
    /// error of an allocator that has not that much memory.
    pub fn reserve<T>(width: u32, height: u32, per_pixel: u64) -> Result<Vec<T>, ImageMemory> {
        let (len, error) = ImageMemory::values::<T>(width, height, per_pixel);
        let len = len?;
        let mut v = Vec::new();
        v.try_reserve_exact(len).map_err(|_| error)?;
        Ok(v)
    }
}

impl Unwritten {
    /// The pixels, or the error of an allocator that has not that much memory (a huge
    /// image under a raised `--memory-limit`), which is reported, not aborted on.
    pub fn new(width: u32, height: u32) -> Result<Unwritten, ImageMemory> {
        let mut pixels = ImageMemory::reserve::<MaybeUninit<Rgb>>(width, height, 1)?;
        // The room for them was had: the count is within the address space.
        pixels.resize_with(width as usize * height as usize, MaybeUninit::uninit);
        Ok(Unwritten {
            width,
            height,
            pixels: pixels.into_boxed_slice(),
            handed_out: false,
            written: AtomicUsize::new(0),
        })
    }

    /// The whole image as one chunk.
    ///
    /// # Panics
    /// If the pixels were handed out before.
    pub fn all(&mut self) -> UnwrittenChunk<'_> {
        self.hand_out();
        UnwrittenChunk {
            pixels: &mut self.pixels,
            written: &self.written,
        }
    }

    /// The image in chunks of `len` pixels (the last may be shorter), in parallel.
    ///
    /// # Panics
    /// If the pixels were handed out before.
    pub fn par_chunks(
        &mut self,
        len: usize,
    ) -> impl IndexedParallelIterator<Item = UnwrittenChunk<'_>> {
        self.hand_out();
        let written = &self.written;
        self.pixels
            .par_chunks_mut(len)
            .map(move |pixels| UnwrittenChunk { pixels, written })
    }

    /// Once only: a chunk handed out twice could be written twice, and the count of
    /// pixels written would then no longer say that each was.
    fn hand_out(&mut self) {
        assert!(
            !self.handed_out,
            "an unwritten image's pixels are handed out once"
        );
        self.handed_out = true;
    }

    /// The image, once every pixel is written.
    ///
    /// # Panics
    /// If a chunk of it was not written.
    pub fn finish(self) -> Framebuffer {
        let len = self.pixels.len();
        let written = self.written.into_inner();
        assert_eq!(written, len, "every pixel of the image written");
        // SAFETY: the pixels were handed out once (`hand_out`), so the chunks are
        // disjoint, and each is written by `UnwrittenChunk::write_each`, which takes it by
        // value, so at most once, and counts the pixels it wrote, from the first of the
        // chunk on; those counts add up to every pixel of the image, so each was written.
        let pixels = unsafe { self.pixels.assume_init() };
        Framebuffer {
            width: self.width,
            height: self.height,
            pixels,
        }
    }
}

/// Pixels of an [`Unwritten`] framebuffer, row-major.
pub struct UnwrittenChunk<'a> {
    pixels: &'a mut [MaybeUninit<Rgb>],
    written: &'a AtomicUsize,
}

impl UnwrittenChunk<'_> {
    /// Writes pixel `i` of the chunk as `pixel(i)`, for every `i`, in order.
    pub fn write(self, pixel: impl FnMut(usize) -> Rgb) {
        let len = self.pixels.len();
        self.write_each((0..len).map(pixel));
    }

    /// Writes the chunk's pixels from `pixels`, in order: one colour for each.
    ///
    /// # Panics
    /// If `pixels` gives fewer colours or more. The pixels counted as written are those
    /// this wrote, not what the iterator says its length is.
    pub fn write_each(self, pixels: impl IntoIterator<Item = Rgb>) {
        let mut pixels = pixels.into_iter();
        let mut written = 0;
        for (p, c) in self.pixels.iter_mut().zip(&mut pixels) {
            p.write(c);
            written += 1;
        }
        let exact = written == self.pixels.len() && pixels.next().is_none();
        assert!(exact, "a colour for each pixel");
        self.written.fetch_add(written, Ordering::Relaxed);
    }
}

/// The black pixels of a `width` × `height` image, from `alloc_zeroed`
/// (`Box::new_zeroed_slice` is younger than our minimum Rust), or the error of an
/// allocator that has not that much memory.
fn zeroed(width: u32, height: u32) -> Result<Box<[Rgb]>, ImageMemory> {
    let (len, error) = ImageMemory::values::<Rgb>(width, height, 1);
    let len = len?;
    if len == 0 {
        return Ok(Box::new([]));
    }
    let layout = Layout::array::<Rgb>(len).map_err(|_| error)?;
    // SAFETY: the layout's size is not zero.
    let raw = unsafe { alloc::alloc_zeroed(layout) }.cast::<Rgb>();
    if raw.is_null() {
        return Err(error);
    }
    // SAFETY: `len` `Rgb`s from the global allocator, with the layout a `Box<[Rgb]>` of
    // them frees; all bits zero is an `Rgb` (three +0.0 floats), black.
    Ok(unsafe { Box::from_raw(std::ptr::slice_from_raw_parts_mut(raw, len)) })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An image, or a copy of its channels, that the allocator cannot give is an error to
    /// report, not an abort.
    #[test]
    fn an_image_beyond_memory_is_an_error() {
        // A size whose bytes overflow, and one the allocator refuses (3 PB, beyond the
        // address space of x86-64 and AArch64).
        let e = Unwritten::new(u32::MAX, u32::MAX)
            .err()
            .expect("no such memory");
        assert_eq!((e.width, e.height, e.bytes), (u32::MAX, u32::MAX, u64::MAX));
        // Through `black_box`: an image that is dropped unused may be optimised away,
        // its allocation with it, which then "succeeds" (in release builds).
        let e = std::hint::black_box(Unwritten::new(1 << 24, 1 << 24))
            .err()
            .expect("no such memory");
        assert_eq!(e.bytes, 12 << 48);
        // A black image (a probe's), whose bytes overflow.
        let e = Framebuffer::new(u32::MAX, u32::MAX).expect_err("no such memory");
        assert_eq!((e.width, e.height, e.bytes), (u32::MAX, u32::MAX, u64::MAX));
        // The channels of the copies an image is written from (`crate::output`): 3 · 2⁶⁰
        // bytes, or floats, are beyond any address space.
        let e = std::hint::black_box(ImageMemory::reserve::<f32>(1 << 30, 1 << 30, 3))
            .expect_err("no such memory");
        assert_eq!(
            (e.width, e.height, e.bytes),
            (1 << 30, 1 << 30, (3 * 4) << 60)
        );
        let channels = ImageMemory::reserve::<u8>(4, 3, 3).expect("36 bytes");
        assert!(channels.is_empty() && channels.capacity() >= 36);
    }

    #[test]
    fn framebuffers_start_black_and_take_every_pixel() {
        for (width, height) in [(0, 0), (1, 1), (640, 480), (700, 1100), (3, 0)] {
            let mut fb = Framebuffer::new(width, height).expect("a small image");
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
    fn unwritten_framebuffers_take_each_chunks_pixels() {
        for (width, height, chunk) in [(640, 480, 640 * 4), (7, 5, 3), (3, 0, 2), (1, 1, 1)] {
            let mut image = Unwritten::new(width, height).unwrap();
            image
                .par_chunks(chunk)
                .enumerate()
                .for_each(|(c, pixels)| pixels.write(|i| Rgb::splat((c * chunk + i) as f32)));
            let fb = image.finish();
            assert_eq!((fb.width, fb.height), (width, height));
            assert!(
                fb.pixels
                    .iter()
                    .enumerate()
                    .all(|(i, &p)| p == Rgb::splat(i as f32))
            );
        }
        let mut whole = Unwritten::new(4, 2).unwrap();
        whole.all().write(|i| Rgb::splat(i as f32 + 0.5));
        assert_eq!(whole.finish().pixel(3, 1), Rgb::splat(7.5));
        let mut each = Unwritten::new(4, 2).unwrap();
        each.all()
            .write_each((0..8).map(|i| Rgb::splat(i as f32 - 0.5)));
        assert_eq!(each.finish().pixel(3, 1), Rgb::splat(6.5));
    }

    #[test]
    fn a_chunk_takes_a_colour_for_each_pixel_no_fewer_and_no_more() {
        for n in [7, 9] {
            let caught = std::panic::catch_unwind(|| {
                let mut image = Unwritten::new(4, 2).unwrap();
                image.all().write_each(std::iter::repeat_n(Rgb::ONE, n));
            });
            assert!(caught.is_err(), "{n} colours for 8 pixels");
        }
    }

    /// An iterator that says it has more items than it gives.
    struct Lying(usize);

    impl Iterator for Lying {
        type Item = Rgb;
        fn next(&mut self) -> Option<Rgb> {
            self.0 = self.0.checked_sub(1)?;
            Some(Rgb::ONE)
        }
        fn size_hint(&self) -> (usize, Option<usize>) {
            (8, Some(8))
        }
    }

    impl ExactSizeIterator for Lying {}

    #[test]
    #[should_panic(expected = "a colour for each pixel")]
    fn a_chunk_counts_the_colours_it_was_given_not_their_stated_length() {
        let mut image = Unwritten::new(4, 2).unwrap();
        image.all().write_each(Lying(7));
    }

    #[test]
    #[should_panic(expected = "every pixel of the image written")]
    fn an_unwritten_chunk_is_caught() {
        let mut image = Unwritten::new(8, 8).unwrap();
        image.par_chunks(16).enumerate().for_each(|(c, pixels)| {
            if c != 2 {
                pixels.write(|_| Rgb::ONE);
            }
        });
        image.finish();
    }

    #[test]
    #[should_panic(expected = "handed out once")]
    fn an_unwritten_image_is_handed_out_once() {
        // Half the chunks written twice would count as every pixel written.
        let mut image = Unwritten::new(8, 8).unwrap();
        for _ in 0..2 {
            image.par_chunks(16).enumerate().for_each(|(c, pixels)| {
                if c < 2 {
                    pixels.write(|_| Rgb::ONE);
                }
            });
        }
        image.finish();
    }

    #[test]
    fn pixels_are_written_cloned_and_compared() {
        let mut fb = Framebuffer::new(700, 1100).expect("a small image");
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
