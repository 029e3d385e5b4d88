//! The linear float framebuffer both tracers render into, and the memory it lives in.
//!
//! An image of 640×480 takes 3.5 MiB; in pages of 4 KiB its first touch costs some 900
//! page faults, about a millisecond of a render of 20 ms. A framebuffer of 2 MiB or more
//! is therefore allocated aligned to 2 MiB and, on Linux, offered to the kernel's
//! transparent huge pages (`madvise(MADV_HUGEPAGE)`), which fault it in 2 MiB at a time
//! wherever the system allows (`/sys/kernel/mm/transparent_hugepage/enabled` set to
//! `madvise` or `always`); elsewhere it is ordinary memory.

use std::alloc::{self, Layout};
use std::fmt;
use std::mem::MaybeUninit;
use std::ops::{Deref, DerefMut};
use std::ptr::NonNull;

use rayon::prelude::*;

use crate::math::Rgb;

/// Linear float RGB, row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    pub width: u32,
    pub height: u32,
    pub pixels: Pixels,
}

impl Framebuffer {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Framebuffer {
        Framebuffer {
            width,
            height,
            pixels: Pixels::zeroed(width as usize * height as usize, false),
        }
    }

    /// [`new`](Framebuffer::new), its zeros written by the current rayon pool's threads.
    /// The image's pages are first touched (and faulted in) on every core at once, not
    /// serially before the tiles start.
    pub fn new_in_parallel(width: u32, height: u32) -> Framebuffer {
        Framebuffer {
            width,
            height,
            pixels: Pixels::zeroed(width as usize * height as usize, true),
        }
    }

    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        self.pixels[y as usize * self.width as usize + x as usize]
    }
}

/// The pixels of a [`Framebuffer`]: a slice of [`Rgb`] that owns its memory, in huge
/// pages where it is large enough (see the module's text).
pub struct Pixels {
    ptr: NonNull<Rgb>,
    len: usize,
    /// The allocation; `None` for no pixels (nothing allocated).
    layout: Option<Layout>,
}

// SAFETY: `Pixels` owns its memory as a `Vec<Rgb>` would; nothing else refers to it.
unsafe impl Send for Pixels {}
// SAFETY: shared access only reads.
unsafe impl Sync for Pixels {}

/// Huge pages' size and alignment (x86-64 and AArch64 with 4 KiB base pages).
const HUGE_PAGE: usize = 2 << 20;

impl Pixels {
    /// `len` black pixels, zeroed by the current rayon pool's threads if `parallel`.
    pub fn zeroed(len: usize, parallel: bool) -> Pixels {
        let bytes = len
            .checked_mul(size_of::<Rgb>())
            .expect("a framebuffer within the address space");
        if bytes == 0 {
            return Pixels {
                ptr: NonNull::dangling(),
                len,
                layout: None,
            };
        }
        let layout = if bytes >= HUGE_PAGE {
            Layout::from_size_align(bytes.next_multiple_of(HUGE_PAGE), HUGE_PAGE)
        } else {
            Layout::array::<Rgb>(len)
        }
        .expect("a framebuffer within the address space");
        // SAFETY: the layout's size is not zero.
        let raw = unsafe { alloc::alloc(layout) };
        let Some(ptr) = NonNull::new(raw.cast::<Rgb>()) else {
            alloc::handle_alloc_error(layout);
        };
        if layout.align() == HUGE_PAGE {
            advise_huge_pages(raw, layout.size());
        }
        // SAFETY: the allocation holds `len` pixels, as yet uninitialised.
        let memory: &mut [MaybeUninit<Rgb>] =
            unsafe { std::slice::from_raw_parts_mut(ptr.as_ptr().cast(), len) };
        let black = MaybeUninit::new(Rgb::ZERO);
        if parallel {
            memory
                .par_chunks_mut(1 << 14)
                .for_each(|chunk| chunk.fill(black));
        } else {
            memory.fill(black);
        }
        // Every pixel is written: from here on they are `Rgb`s.
        Pixels {
            ptr,
            len,
            layout: Some(layout),
        }
    }
}

/// Asks the kernel to back `len` bytes from `addr` (aligned to [`HUGE_PAGE`]) with huge
/// pages. Advice only: where it is refused, the memory stays in ordinary pages.
#[cfg(target_os = "linux")]
fn advise_huge_pages(addr: *mut u8, len: usize) {
    // SAFETY: the range is one allocation of ours; madvise neither reads nor moves it.
    unsafe {
        libc::madvise(addr.cast(), len, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_addr: *mut u8, _len: usize) {}

impl Drop for Pixels {
    fn drop(&mut self) {
        if let Some(layout) = self.layout {
            // SAFETY: allocated in `zeroed` with this layout; Rgb needs no drop.
            unsafe { alloc::dealloc(self.ptr.as_ptr().cast(), layout) }
        }
    }
}

impl Deref for Pixels {
    type Target = [Rgb];

    fn deref(&self) -> &[Rgb] {
        // SAFETY: `len` pixels, all written in `zeroed`.
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl DerefMut for Pixels {
    fn deref_mut(&mut self) -> &mut [Rgb] {
        // SAFETY: as in `deref`, and `&mut self` is the only reference.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.as_ptr(), self.len) }
    }
}

impl Clone for Pixels {
    fn clone(&self) -> Pixels {
        let mut copy = Pixels::zeroed(self.len, false);
        copy.copy_from_slice(self);
        copy
    }
}

impl PartialEq for Pixels {
    fn eq(&self, other: &Pixels) -> bool {
        **self == **other
    }
}

impl fmt::Debug for Pixels {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl<'a> IntoIterator for &'a Pixels {
    type Item = &'a Rgb;
    type IntoIter = std::slice::Iter<'a, Rgb>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framebuffers_start_black_at_every_size() {
        // Below, at and above a huge page's worth of pixels, and none.
        let huge = HUGE_PAGE / size_of::<Rgb>();
        for len in [0, 1, 1000, huge - 1, huge, huge + 1, 3 * huge + 77] {
            for parallel in [false, true] {
                let p = Pixels::zeroed(len, parallel);
                assert_eq!(p.len(), len);
                assert!(p.iter().all(|&c| c == Rgb::ZERO), "{len} pixels");
            }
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
