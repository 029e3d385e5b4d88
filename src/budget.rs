//! What a render will cost in memory, estimated before anything is allocated, and the
//! limit it must stay within. An absurd request — a 100000 × 100000 image, 10⁶ samples
//! per pixel, a scene file of 10⁸ primitives — is refused up front with the estimate and
//! its parts, rather than attempted until the machine runs out of memory; a user who
//! means it raises the limit (`--memory-limit` on the command line).
//!
//! The estimate is an upper bound of the large buffers, each from its element's size:
//! the framebuffer and its encoded copy, the sampler's samples (a tile round per busy
//! worker, or the whole-image block of the samplers that share samples), each worker's
//! packet-tracer queues for one batch (a generation, or a chunk of one, per bounce down
//! to the depth limit; the hits and feelers of the rays traced at once; the samples'
//! radiance and film points; the table of media), counted as the room they can grow to
//! (twice their rows and about 1100 rows a queue, and the old room of the one growing;
//! the media table's sets of media, bounded by the stacks of transmissive objects and
//! by the refracted rays),
//! the primitives (scene model and SoA copy), and the texture and probe images; an image
//! file is checked before it is decoded.

use std::fmt;
use std::mem::size_of;

use crate::geometry::{Cuboid, Cylinder, Plane, Sphere, Triangle};
use crate::math::Rgb;
use crate::packet;
use crate::sampler::Sample;
use crate::scene::{Object, Scene};
use crate::shading::MaterialId;
use crate::whitted::{MAX_NESTING, Media};

/// Bytes of memory a scene file's parse takes per byte of text, at most: the peak of
/// loading the densest texts, per byte, with a margin of half. Measured (peak resident
/// memory of an 8 MB file, rendered at 4×4): `[[sphere]]\nradius=1\n` 400 000 times, 78;
/// a mesh of 10⁶ faces `[0,1,2]`, 85; looser text takes less (43 to 55).
pub const PARSE_BYTES_PER_BYTE: u64 = 128;

/// Bytes an image file's decoding takes per pixel, at most: the decoder's pixels (four
/// f32 channels for EXR), their f32 RGB copy (`into_rgb32f`) and the map's RGB texels.
pub const DECODE_BYTES_PER_TEXEL: u64 = (4 + 3 + 3) * 4;

/// How much memory a render may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Bytes; renders (and scene files) estimated to need more are refused.
    pub memory: u64,
}

impl Limits {
    /// The default memory limit, 8 GiB: a third of this machine's memory.
    pub const DEFAULT_MEMORY: u64 = 8 << 30;

    /// Refuses `estimate` if it exceeds the limit, saying what needs the memory.
    pub fn check(&self, estimate: &Estimate) -> Result<(), String> {
        if estimate.total() <= self.memory {
            return Ok(());
        }
        Err(format!(
            "{} needs an estimated {} of memory ({estimate}), more than the limit of {}; \
             make it smaller, or raise the limit with --memory-limit",
            estimate.what,
            Bytes(estimate.total()),
            Bytes(self.memory)
        ))
    }
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            memory: Self::DEFAULT_MEMORY,
        }
    }
}

/// A memory estimate: what it is of, and its parts.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Estimate {
    pub what: &'static str,
    pub parts: Vec<(&'static str, u64)>,
}

impl Estimate {
    pub fn total(&self) -> u64 {
        self.parts.iter().fold(0, |sum, p| sum.saturating_add(p.1))
    }

    /// Parsing a scene file of `bytes` bytes.
    pub fn scene_file(bytes: u64) -> Estimate {
        Estimate {
            what: "the scene file",
            parts: vec![("parsing", bytes.saturating_mul(PARSE_BYTES_PER_BYTE))],
        }
    }

    /// An image of `width × height` pixels: the float framebuffer and its encoded copy
    /// (at most float RGB again, for HDR output).
    pub fn image(width: u32, height: u32) -> Estimate {
        Estimate {
            what: "the image",
            parts: vec![("image", image_bytes(width, height))],
        }
    }

    /// Decoding an image file of `width × height` pixels into an image map
    /// ([`DECODE_BYTES_PER_TEXEL`]), with `loaded` bytes of maps held already.
    pub fn image_map(width: u32, height: u32, loaded: u64) -> Estimate {
        let pixels = width as u64 * height as u64;
        Estimate {
            what: "the image file",
            parts: vec![
                ("decoding", pixels.saturating_mul(DECODE_BYTES_PER_TEXEL)),
                ("images loaded before it", loaded),
            ],
        }
    }

    /// Rendering `scene` with `workers` worker threads over tiles of `tile_rows` rows.
    pub fn render(scene: &Scene, workers: usize, tile_rows: u32) -> Estimate {
        let s = &scene.settings;
        let pixels = s.width as u64 * s.height as u64;
        let per_pixel = s.sampler.max_samples_per_pixel() as u64;
        let sample = (size_of::<Sample>() + size_of::<Rgb>()) as u64;
        let rows = tile_rows.clamp(1, s.height);
        let tiles = s.height.div_ceil(rows) as u64;
        // The workers that hold a tile's samples at once; every worker keeps its own
        // queues (thread-local, kept from render to render), whether or not it has a
        // tile.
        let workers = (workers as u64).max(1);
        let busy = workers.min(tiles);
        let tile_samples = (s.width as u64 * rows as u64).saturating_mul(per_pixel);
        // Samplers that share samples hold the whole image's; the others a tile's round
        // per busy worker.
        let samples = if s.sampler.shares_samples() {
            s.sampler.block_bytes(pixels)
        } else {
            busy.saturating_mul(tile_samples).saturating_mul(sample)
        };
        // The packet tracer's queues for one batch: each generation's rays and, where
        // they are more than a chunk, the chunk being traced (`packet::CHUNK`), down to
        // the depth limit; and the feelers of the rays traced at once.
        let batch = tile_samples.min(packet::BATCH as u64);
        let lens = scene.camera.lens.samples as u64;
        // The rays a hit spawns, at most: on a material that reflects or transmits, a
        // reflection ray (or a glossy lobe's), and a refraction ray if it transmits.
        let spawned = scene
            .materials
            .iter()
            .filter(|m| m.may_spawn())
            .map(|m| {
                let reflected = if m.is_glossy() { m.glossy_samples } else { 1 };
                reflected as u64 + u64::from(m.is_transmissive())
            })
            .max()
            .unwrap_or(0);
        // Feelers per shaded ray: to each point light, and to each area light's samples.
        let area_feelers = scene
            .area_lights
            .iter()
            .map(|l| l.samples as u64 * l.samples as u64)
            .sum::<u64>();
        let feelers = scene.lights.len() as u64 + area_feelers;
        let chunk = packet::CHUNK as u64;
        // The rows of room of each generation's queues (`packet::most_room`): the two it
        // spawns into (reflected and refracted rays; the camera's rays are generation
        // 0) and, where the generation is more than a chunk, the chunk being traced.
        // Each later generation is at most a chunk's children.
        let mut generation = batch.saturating_mul(lens);
        let held = |generation: u64| {
            packet::most_room(generation, 2).saturating_add(match generation > chunk {
                true => packet::most_room(chunk, 1),
                false => 0,
            })
        };
        let (mut rays, mut largest) = (held(generation), generation);
        // And the rays the batch spawns over all its bounces, unchunked (for the media).
        let (mut spawned_in_all, mut unchunked) = (0u64, generation);
        for _ in 0..s.max_depth {
            generation = generation.min(chunk).saturating_mul(spawned);
            if generation == 0 {
                break; // a generation of no rays allocates nothing
            }
            rays = rays.saturating_add(held(generation));
            largest = largest.max(generation);
            unchunked = unchunked.saturating_mul(spawned);
            spawned_in_all = spawned_in_all.saturating_add(unchunked);
        }
        // The rays traced at once (a generation, or a chunk of one), in whole packets:
        // their hits, and their feelers, in a queue per point light and one for the
        // area lights.
        let packets = |rows: u64| rows.div_ceil(16).saturating_mul(16);
        let traced = packets(largest.min(chunk));
        let shadow_queues = 1 + scene.lights.len() as u64;
        let feelers = packet::most_room(traced.saturating_mul(feelers), shadow_queues);
        // The samples' radiance and film points, a batch of each (in whole packets).
        let samples_held = packet::most_room(packets(batch), 1);
        // And the batch's table of media, kept over all its bounces: an entry per set of
        // media a refracted ray is in, each set once. A set is a stack of at most
        // `MAX_NESTING` of the transmissive objects (the sum of `t^k` such stacks for `t`
        // objects), and a batch has no more sets than the rays it spawns (a bound of its
        // refracted ones). The table grows by doubling, holding its old entries while it
        // grows (three entries a set, at most), and so does the hash map that finds an
        // entry in a long table (its buckets, of an entry, its index and a control byte:
        // four a set, at most, while it grows).
        let transmissive = |m: MaterialId| scene.materials[m as usize].is_transmissive();
        let objects = scene
            .objects
            .materials()
            .filter(|&m| transmissive(m))
            .count() as u64;
        let stacks = (0..=MAX_NESTING)
            .fold((0u64, 1u64), |(sum, power), _| {
                (sum.saturating_add(power), power.saturating_mul(objects))
            })
            .0;
        let sets = match objects {
            0 => 0,
            _ => stacks.min(spawned_in_all.saturating_add(1)),
        };
        let entry = 3 * size_of::<Media>() + 4 * (size_of::<Media>() + size_of::<u32>() + 1);
        let media = sets.saturating_mul(entry as u64);
        // While a queue grows it holds its old room too: one queue at a time, the one
        // whose old room is the largest at most.
        let bytes = |rows: u64, row_bytes: usize| rows.saturating_mul(row_bytes as u64);
        let growing = [
            bytes(packet::growing_room(largest), packet::RAY_BYTES),
            bytes(packet::growing_room(traced), packet::HIT_BYTES),
            bytes(
                packet::growing_room(traced.saturating_mul(area_feelers.max(1))),
                packet::FEELER_BYTES,
            ),
            bytes(packet::growing_room(packets(batch)), packet::FILM_BYTES),
        ]
        .into_iter()
        .max()
        .unwrap_or(0);
        let queues = workers.saturating_mul(
            bytes(rays, packet::RAY_BYTES)
                .saturating_add(growing)
                .saturating_add(bytes(packet::most_room(traced, 1), packet::HIT_BYTES))
                .saturating_add(bytes(feelers, packet::FEELER_BYTES))
                .saturating_add(bytes(samples_held, packet::RADIANCE_BYTES))
                .saturating_add(bytes(samples_held, packet::FILM_BYTES))
                .saturating_add(media),
        );
        let o = &scene.objects;
        // The scene model's objects and, for the packet tracer, a copy in SoA buffers
        // (no larger than the objects).
        let primitives = 2
            * (o.spheres.len() * size_of::<Object<Sphere>>()
                + o.planes.len() * size_of::<Object<Plane>>()
                + o.boxes.len() * size_of::<Object<Cuboid>>()
                + o.cylinders.len() * size_of::<Object<Cylinder>>()
                + o.triangles.len() * size_of::<Object<Triangle>>()) as u64;
        // The image maps stay loaded through the render.
        let images = scene.image_maps().iter().map(|m| m.bytes()).sum::<u64>();
        Estimate {
            what: "the render",
            parts: vec![
                ("image", image_bytes(s.width, s.height)),
                ("samples", samples),
                ("ray queues", queues),
                ("primitives", primitives),
                ("texture and probe images", images),
            ],
        }
    }
}

fn image_bytes(width: u32, height: u32) -> u64 {
    (width as u64 * height as u64).saturating_mul(2 * size_of::<Rgb>() as u64)
}

/// The parts, largest first, those under a tenth of a per cent of the total left out.
impl fmt::Display for Estimate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = self.parts.clone();
        parts.sort_by_key(|p| std::cmp::Reverse(p.1));
        let total = self.total();
        let shown: Vec<String> = parts
            .iter()
            .filter(|p| p.1 > 0 && p.1 >= total / 1000)
            .map(|(name, bytes)| format!("{name} {}", Bytes(*bytes)))
            .collect();
        f.write_str(&shown.join(", "))
    }
}

/// A byte count in binary units: `512 B`, `3.2 MiB`, `149.0 GiB`.
pub struct Bytes(pub u64);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
        if self.0 < 1024 {
            return write!(f, "{} B", self.0);
        }
        let mut value = self.0 as f64 / 1024.0;
        let mut unit = 0;
        while value >= 1024.0 && unit + 1 < UNITS.len() {
            value /= 1024.0;
            unit += 1;
        }
        write!(f, "{value:.1} {}", UNITS[unit])
    }
}

/// Parses a memory size: a number of bytes with an optional binary suffix `K`, `M`, `G`
/// or `T` (`KiB` … and `KB` … accepted, all meaning powers of 1024): `8G`, `1.5T`, `512MiB`.
pub fn parse_bytes(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let shift = match unit.trim().to_ascii_uppercase().as_str() {
        "" | "B" => 0,
        "K" | "KB" | "KIB" => 10,
        "M" | "MB" | "MIB" => 20,
        "G" | "GB" | "GIB" => 30,
        "T" | "TB" | "TIB" => 40,
        _ => {
            return Err(format!(
                "`{text}`: unknown unit `{unit}` (use K, M, G or T)"
            ));
        }
    };
    let value: f64 = number
        .parse()
        .map_err(|_| format!("`{text}` is not a memory size such as 8G or 512M"))?;
    let bytes = value * (1u64 << shift) as f64;
    if !(bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!("`{text}` is not a usable memory size"));
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_binary_units() {
        assert_eq!(parse_bytes("8G"), Ok(8 << 30));
        assert_eq!(parse_bytes("512MiB"), Ok(512 << 20));
        assert_eq!(parse_bytes("1.5 T"), Ok(3 << 39));
        assert_eq!(parse_bytes("4096"), Ok(4096));
        assert!(parse_bytes("8X").unwrap_err().contains("unknown unit"));
        assert!(parse_bytes("G").is_err() && parse_bytes("0").is_err());
    }

    #[test]
    fn bytes_print_in_the_largest_whole_unit() {
        assert_eq!(Bytes(512).to_string(), "512 B");
        assert_eq!(Bytes(3 << 19).to_string(), "1.5 MiB");
        assert_eq!(Bytes(149 << 30).to_string(), "149.0 GiB");
    }

    #[test]
    fn an_estimate_over_the_limit_is_refused_with_its_parts() {
        let e = Estimate::image(100_000, 100_000);
        assert_eq!(e.total(), 10_000_000_000 * 24);
        let msg = Limits::default().check(&e).unwrap_err();
        assert!(
            msg.contains("223.5 GiB") && msg.contains("8.0 GiB"),
            "{msg}"
        );
        let raised = Limits { memory: 1 << 40 };
        assert_eq!(raised.check(&e), Ok(()));
    }
}
