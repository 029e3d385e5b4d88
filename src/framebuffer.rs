//! The linear float framebuffer both tracers render into, and the memory it lives in.
//!
//! An image of 640×480 takes 3.5 MiB. Its memory is taken zeroed from the system
//! (fresh pages are zero), not written black by a pass of ours: each page is faulted in
//! by the tile that first writes it, on that tile's thread. In pages of 4 KiB that is
//! some 900 faults; a framebuffer of 2 MiB or more is therefore mapped aligned to 2 MiB
//! and, on Linux, offered to the kernel's transparent huge pages
//! (`madvise(MADV_HUGEPAGE)`), which fault it in 2 MiB at a time wherever the system
//! allows (`/sys/kernel/mm/transparent_hugepage/enabled` set to `madvise` or `always`);
//! elsewhere it is ordinary zeroed memory.

use std::alloc::{self, Layout};
use std::fmt;
use std::ops::{Deref, DerefMut};
use std::ptr::NonNull;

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
            pixels: Pixels::zeroed(width as usize * height as usize),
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
    memory: Memory,
}

/// Where a [`Pixels`]' memory came from, to give it back there.
enum Memory {
    /// Nothing: no pixels.
    None,
    /// The global allocator, with this layout.
    Heap(Layout),
    /// `mmap`: the mapping's start and length (the pixels start at the first huge page
    /// boundary in it).
    #[cfg(target_os = "linux")]
    Mapped(NonNull<u8>, usize),
}

// SAFETY: `Pixels` owns its memory as a `Vec<Rgb>` would; nothing else refers to it.
unsafe impl Send for Pixels {}
// SAFETY: shared access only reads.
unsafe impl Sync for Pixels {}

/// Huge pages' size and alignment (x86-64 and AArch64 with 4 KiB base pages).
const HUGE_PAGE: usize = 2 << 20;

impl Pixels {
    /// `len` black pixels.
    pub fn zeroed(len: usize) -> Pixels {
        let bytes = len
            .checked_mul(size_of::<Rgb>())
            .expect("a framebuffer within the address space");
        if bytes == 0 {
            return Pixels {
                ptr: NonNull::dangling(),
                len,
                memory: Memory::None,
            };
        }
        #[cfg(target_os = "linux")]
        if bytes >= HUGE_PAGE
            && let Some((ptr, memory)) = map_huge(bytes)
        {
            return Pixels {
                ptr: ptr.cast(),
                len,
                memory,
            };
        }
        let layout = Layout::array::<Rgb>(len).expect("a framebuffer within the address space");
        // SAFETY: the layout's size is not zero.
        let raw = unsafe { alloc::alloc_zeroed(layout) };
        let Some(ptr) = NonNull::new(raw.cast::<Rgb>()) else {
            alloc::handle_alloc_error(layout);
        };
        // All bits zero is black: every pixel is an `Rgb`.
        Pixels {
            ptr,
            len,
            memory: Memory::Heap(layout),
        }
    }
}

/// A fresh, zeroed mapping holding `bytes` from a huge page boundary, offered to the
/// kernel's huge pages: the start of the bytes, and the mapping.
/// `None` where the system refuses the mapping (the caller then allocates).
#[cfg(target_os = "linux")]
fn map_huge(bytes: usize) -> Option<(NonNull<u8>, Memory)> {
    let wanted = bytes.checked_next_multiple_of(HUGE_PAGE)?;
    // Room to start at a boundary: mappings start at a page, not a huge page.
    let len = wanted.checked_add(HUGE_PAGE)?;
    // SAFETY: a new private anonymous mapping, which aliases nothing.
    let raw = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            len,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        )
    };
    if raw == libc::MAP_FAILED {
        return None;
    }
    let base = NonNull::new(raw.cast::<u8>())?;
    let offset = base.as_ptr().align_offset(HUGE_PAGE);
    // SAFETY: `offset` < HUGE_PAGE, so the bytes from it lie in the mapping.
    let start = unsafe { base.add(offset) };
    // SAFETY: a range of our mapping; madvise neither reads nor moves it. Advice only:
    // where it is refused, the memory stays in ordinary pages.
    unsafe {
        libc::madvise(start.as_ptr().cast(), wanted, libc::MADV_HUGEPAGE);
    }
    Some((start, Memory::Mapped(base, len)))
}

impl Drop for Pixels {
    fn drop(&mut self) {
        match self.memory {
            Memory::None => {}
            // SAFETY: allocated in `zeroed` with this layout; Rgb needs no drop.
            Memory::Heap(layout) => unsafe { alloc::dealloc(self.ptr.as_ptr().cast(), layout) },
            // SAFETY: mapped in `map_huge`, with this start and length; nothing refers
            // to it any more.
            #[cfg(target_os = "linux")]
            Memory::Mapped(base, len) => unsafe {
                libc::munmap(base.as_ptr().cast(), len);
            },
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
        let mut copy = Pixels::zeroed(self.len);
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
            let mut p = Pixels::zeroed(len);
            assert_eq!(p.len(), len);
            assert!(p.iter().all(|&c| c == Rgb::ZERO), "{len} pixels");
            // Every pixel can be written.
            p.fill(Rgb::ONE);
            assert!(p.iter().all(|&c| c == Rgb::ONE), "{len} pixels");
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
