//! Image files: PNG (8-bit, tone mapped, sRGB transfer), Radiance HDR and OpenEXR
//! (linear float). Files are written atomically: to a temporary file beside the target,
//! flushed to disk, then renamed over it, so a failed or interrupted write never leaves a
//! truncated file or destroys an existing one. A file replaced keeps its permissions, a
//! read-only one is refused, and a symbolic link stays one: the file it names is
//! replaced.

use std::ffi::{OsStr, OsString};
use std::fs::File;
use std::hash::{Hash, Hasher};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use image::{ImageFormat, Rgb32FImage, RgbImage};

use crate::framebuffer::ImageMemory;
use crate::math::color::Srgb8;
use crate::math::{Rgb, luminance};
use crate::render::Framebuffer;
use crate::scene::ToneMap;

/// The file formats raypack writes, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileFormat {
    Png,
    Hdr,
    Exr,
}

impl FileFormat {
    pub fn from_path(path: &Path) -> Result<FileFormat> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(FileFormat::Png),
            Some("hdr") => Ok(FileFormat::Hdr),
            Some("exr") => Ok(FileFormat::Exr),
            _ => bail!(
                "{}: unknown image format; the output must end in .png, .hdr or .exr",
                path.display()
            ),
        }
    }
}

/// Linear radiance to display-referred [0, 1] (before the sRGB transfer).
pub fn tone_map(c: Rgb, tone_map: ToneMap) -> Rgb {
    match tone_map {
        ToneMap::Clamp { exposure } => (c * exposure).clamp(Rgb::ZERO, Rgb::ONE),
        ToneMap::Reinhard { exposure } => {
            let c = c * exposure;
            let l = luminance(c);
            if l <= 0.0 {
                return Rgb::ZERO;
            }
            (c * (1.0 / (1.0 + l))).clamp(Rgb::ZERO, Rgb::ONE)
        }
    }
}

/// The 8-bit sRGB image of `fb`, or the error of an allocator that has not the memory
/// for it (reported, not aborted on, as for the framebuffer).
pub fn to_srgb8(fb: &Framebuffer, tm: ToneMap) -> Result<RgbImage, ImageMemory> {
    let codes = Srgb8::get();
    let mut bytes = ImageMemory::reserve(fb.width, fb.height, 3)?;
    bytes.extend(
        fb.pixels
            .iter()
            .flat_map(|&c| tone_map(c, tm).to_array())
            .map(|x| codes.code(x)),
    );
    Ok(
        RgbImage::from_raw(fb.width, fb.height, bytes)
            .expect("buffer matches the framebuffer size"),
    )
}

/// Writes `fb` to `path`, atomically, in the format its extension names.
pub fn write_image(path: &Path, fb: &Framebuffer, tm: ToneMap) -> Result<()> {
    let format = FileFormat::from_path(path)?;
    write_atomically(path, |w| {
        match format {
            FileFormat::Png => to_srgb8(fb, tm)?.write_to(w, ImageFormat::Png)?,
            FileFormat::Hdr | FileFormat::Exr => {
                let mut floats = ImageMemory::reserve(fb.width, fb.height, 3)?;
                floats.extend(fb.pixels.iter().flat_map(|c| c.to_array()));
                let img = Rgb32FImage::from_raw(fb.width, fb.height, floats)
                    .expect("buffer matches the framebuffer size");
                let f = if format == FileFormat::Hdr {
                    ImageFormat::Hdr
                } else {
                    ImageFormat::OpenExr
                };
                img.write_to(w, f)?;
            }
        }
        Ok(())
    })
}

/// Where a write to `path` lands: `path` itself, or for a symbolic link the file it
/// names (links followed to the end), so that the link stays a link. A loop of links
/// (or a chain of more than 40) is an error, as the system's own lookup makes it.
fn write_target(path: &Path) -> Result<PathBuf> {
    let mut target = path.to_path_buf();
    // 40 links followed, and the 41st lookup finds the file.
    for _ in 0..=40 {
        match std::fs::read_link(&target) {
            Ok(next) => {
                target = match target.parent() {
                    Some(dir) => dir.join(next),
                    None => next,
                }
            }
            Err(_) => return Ok(target),
        }
    }
    bail!(
        "cannot write {}: too many levels of symbolic links",
        path.display()
    )
}

/// The longest file name most file systems take, in bytes.
const NAME_MAX: usize = 255;

/// The temporary file `write_atomically` writes before renaming: hidden, beside the
/// target (a rename is atomic only within one file system), unique per process and
/// target. A name too long to take the decoration gives a short one, by a hash of it.
fn temporary_path(target: &Path) -> PathBuf {
    let name = target.file_name().unwrap_or(OsStr::new("out"));
    let pid = std::process::id();
    let mut tmp = OsString::from(".");
    tmp.push(name);
    tmp.push(format!(".{pid}.tmp"));
    if tmp.len() > NAME_MAX {
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        name.hash(&mut hasher);
        tmp = format!(".raypack-{:016x}.{pid}.tmp", hasher.finish()).into();
    }
    target.with_file_name(tmp)
}

/// Refuses to replace a read-only file: its owner meant it to stay as it is (a rename
/// would replace it all the same, where the folder is writable).
fn check_not_read_only(path: &Path, target: &Path) -> Result<()> {
    match std::fs::metadata(target) {
        Ok(m) if m.permissions().readonly() => {
            bail!("cannot write {}: the file is read-only", path.display())
        }
        _ => Ok(()),
    }
}

/// Whether `path` can be written as [`write_atomically`] writes it: not a folder nor a
/// read-only file, in a folder that exists and takes a new file (its temporary file is
/// created and removed). For a command to ask before the work whose result goes there,
/// not after.
pub fn check_writable(path: &Path) -> Result<()> {
    let target = write_target(path)?;
    if target.is_dir() {
        bail!("cannot write {}: it is a folder", path.display());
    }
    let name = target.file_name().map_or(0, |n| n.len());
    if name > NAME_MAX {
        bail!(
            "cannot write {}: its name is {name} bytes, more than the {NAME_MAX} a file \
             system takes",
            path.display()
        );
    }
    check_not_read_only(path, &target)?;
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        bail!(
            "cannot write {}: there is no folder {}",
            path.display(),
            parent.display()
        );
    }
    let tmp = temporary_path(&target);
    File::create(&tmp).with_context(|| {
        format!(
            "cannot write {}: cannot create a file in {}",
            path.display(),
            parent.display()
        )
    })?;
    std::fs::remove_file(&tmp)
        .with_context(|| format!("cannot remove the trial file {}", tmp.display()))
}

/// Writes through `write` into a temporary file, flushes it to disk and renames it to
/// `path`; on any error the temporary file is removed and `path` is left untouched. A
/// file that `path` replaces keeps its permissions (not its owner); a read-only one is
/// not replaced; a symbolic link stays, and the file it names is replaced.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let target = write_target(path)?;
    check_not_read_only(path, &target)?;
    let tmp = temporary_path(&target);
    let result = (|| {
        let file = File::create(&tmp).with_context(|| {
            format!(
                "cannot write {}: cannot create its temporary file {}",
                path.display(),
                tmp.display()
            )
        })?;
        if let Ok(old) = std::fs::metadata(&target) {
            file.set_permissions(old.permissions())
                .with_context(|| format!("cannot give {} its permissions", path.display()))?;
        }
        let mut w = BufWriter::new(file);
        write(&mut w).with_context(|| format!("cannot encode {}", path.display()))?;
        w.flush()?;
        w.get_ref().sync_all()?;
        std::fs::rename(&tmp, &target).with_context(|| format!("cannot write {}", path.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of 40 symbolic links is followed to its file, as the system's lookup
    /// follows it; one of 41 is an error.
    #[test]
    fn links_are_followed_forty_deep() {
        let dir = std::env::temp_dir().join(format!("raypack-links-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("file.png"), "").unwrap();
        let link = |k: usize| dir.join(format!("link{k}.png"));
        for k in 0..41 {
            let to = match k {
                0 => PathBuf::from("file.png"),
                _ => PathBuf::from(format!("link{}.png", k - 1)),
            };
            std::os::unix::fs::symlink(to, link(k)).unwrap();
        }
        // link39 is 40 links from the file, link40 41.
        assert_eq!(write_target(&link(39)).unwrap(), dir.join("file.png"));
        assert!(write_target(&link(40)).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn reinhard_compresses_luminance() {
        let out = tone_map(Rgb::splat(1.0), ToneMap::Reinhard { exposure: 1.0 });
        assert!((out - Rgb::splat(0.5)).length() < 1e-6);
        let bright = tone_map(Rgb::splat(100.0), ToneMap::Reinhard { exposure: 1.0 });
        assert!(bright.x < 1.0 && bright.x > 0.99);
    }

    /// Reinhard scales the colour by 1/(1 + L) of its luminance (Rec. 709 weights), so
    /// that hue is kept, not each channel by its own 1/(1 + c); exposure scales the
    /// radiance first; a channel still above 1 clamps.
    #[test]
    fn reinhard_scales_colour_by_its_luminance_after_exposure() {
        let l = 0.2126 * 2.0 + 0.7152 * 0.5; // of (2, 0.5, 0)
        let expected = Rgb::new(1.0, 0.5 / (1.0 + l), 0.0);
        let out = tone_map(Rgb::new(2.0, 0.5, 0.0), ToneMap::Reinhard { exposure: 1.0 });
        assert!((out - expected).length() < 1e-6, "{out}");
        let exposed = tone_map(
            Rgb::new(1.0, 0.25, 0.0),
            ToneMap::Reinhard { exposure: 2.0 },
        );
        assert!((exposed - expected).length() < 1e-6, "{exposed}");
        // Not per channel: that would give 0.5 / 1.5 for the green.
        assert!((out.y - 0.5 / 1.5).abs() > 0.05);
        let clamped = tone_map(Rgb::new(0.5, 0.25, 2.0), ToneMap::Clamp { exposure: 2.0 });
        assert_eq!(clamped, Rgb::new(1.0, 0.5, 1.0));
    }

    #[test]
    fn unknown_extension_is_refused() {
        assert!(FileFormat::from_path(Path::new("a.jpg")).is_err());
        assert_eq!(
            FileFormat::from_path(Path::new("a.EXR")).unwrap(),
            FileFormat::Exr
        );
    }

    #[test]
    fn a_failed_write_keeps_the_old_file() {
        let dir = std::env::temp_dir().join(format!("raypack-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("keep.png");
        std::fs::write(&target, b"old").unwrap();
        let r = write_atomically(&target, |w| {
            w.write_all(b"partial")?;
            bail!("encoder failed")
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "temporary file removed"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
