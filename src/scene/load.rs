//! From TOML text to a validated [`Scene`]: parse, check every value a renderer cannot
//! use (with the file, line and column of the value), resolve material and texture
//! names, and flatten groups by composing their transforms over their children.

use std::collections::HashMap;
use std::io::Read;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use toml::Spanned;

use super::desc::{
    AreaLightDesc, BackgroundDesc, BoxDesc, BumpDesc, CameraDesc, Children, CylinderDesc,
    GroupDesc, ImageDesc, MappingName, MaterialDesc, MeshDesc, PlaneDesc, ProjectionName,
    RenderDesc, SceneDesc, SphereDesc, TextureDesc, ToneMapName, TransformDesc, TransformStep,
    TriangleDesc, Triple, WrapName,
};
use super::error::SceneError;
use super::model::{MAX_RADIANCE, Object, Objects, RenderSettings, Scene, ToneMap};
use crate::background::{Background, Mapping};
use crate::budget::{Bytes, Estimate, Limits};
use crate::camera::{Camera, Lens, Projection};
use crate::geometry::{Cuboid, Cylinder, Plane, Sphere, Triangle};
use crate::light::{AreaLight, PointLight};
use crate::math::{Mat4, Rgb, Transform, Unusable, Vec2, Vec3, to_glam};
use crate::render::Threads;
use crate::sampler::{Sampler, SamplerParam, SamplerParams};
use crate::shading::bump::{Bump, BumpPattern};
use crate::shading::optics::Filter;
use crate::shading::{Material, MaterialId};
use crate::texture::{Encoding, ImageMap, ImageTexture, Texture, Wrap};

type Result<T> = std::result::Result<T, SceneError>;

/// The largest image `scale` a scene may give, in repeats per unit of uv: beyond it the
/// texel coordinates of ordinary uv lose their fraction in f32 (and soon overflow).
const MAX_IMAGE_SCALE: f32 = 1e6;

/// The sine of the angle between an area light's edges below which they count as
/// parallel, and the width of a triangle for its length below which its vertices count
/// as collinear.
const PARALLEL_SINE: f32 = 1e-6;

/// The least twice-area of a triangle, and area of an area light, in the units of their
/// coordinates: the products of edge lengths that a hit point's barycentrics and a
/// normal are computed from (their squares) then stay normal f32 numbers, with room to
/// spare. A triangle 10⁻⁶ across is 10⁻¹² of it; one 10⁻⁹ across is too small. (A tiny
/// shape under a transform is intersected in its object space, where it is its own
/// size.)
const MIN_AREA: f32 = 1e-15;

fn to_f64(v: Vec3) -> glam::DVec3 {
    glam::DVec3::new(v.x.into(), v.y.into(), v.z.into())
}

/// Whether the edges `a` and `b` are zero or at an angle whose sine is below
/// [`PARALLEL_SINE`]: in f64, where neither the cross product nor the product of the
/// lengths of finite f32 edges overflows.
fn nearly_parallel(a: Vec3, b: Vec3) -> bool {
    let (a, b) = (to_f64(a), to_f64(b));
    a.cross(b).length() <= f64::from(PARALLEL_SINE) * a.length() * b.length()
}

/// Whether the triangle's vertices are collinear, or nearly: its width (its height over
/// its longest edge) below [`PARALLEL_SINE`] times that edge's length, whatever the order
/// of its vertices; in f64, as [`nearly_parallel`].
fn nearly_collinear(t: &Triangle) -> bool {
    let [v0, v1, v2] = [t.v0, t.v1, t.v2].map(to_f64);
    let double_area = (v1 - v0).cross(v2 - v0).length();
    let longest = [v1 - v0, v2 - v1, v0 - v2]
        .map(|e| e.length())
        .into_iter()
        .fold(0.0, f64::max);
    double_area <= f64::from(PARALLEL_SINE) * longest * longest
}

/// Why a triangle of finite vertices cannot be intersected, if it cannot: its vertices
/// so far apart that its edges' cross product overflows into NaN (∞ − ∞; an infinite
/// area alone is a large triangle, which the watertight test handles); collinear, or
/// nearly ([`nearly_collinear`]), whatever its size; or too small for f32
/// ([`MIN_AREA`]).
fn degenerate(t: &Triangle) -> Option<&'static str> {
    let area = t.double_area();
    if area.is_nan() {
        return Some("its vertices are too far apart: its area overflows f32");
    }
    if nearly_collinear(t) {
        return Some(
            "its vertices are collinear, or nearly (it is narrower than a millionth of its length)",
        );
    }
    (area < MIN_AREA).then_some("it is too small for f32 arithmetic (twice its area below 1e-15)")
}

/// Reads and validates the scene file at `path` within the default [`Limits`].
pub fn load_scene(path: &Path) -> Result<Scene> {
    load_scene_within(path, &Limits::default())
}

/// Reads and validates the scene file at `path`, refusing a file or a render estimated to
/// need more memory than `limits` allow (before reading the file, and before anything of
/// the render is allocated).
pub fn load_scene_within(path: &Path, limits: &Limits) -> Result<Scene> {
    load(path, limits, RenderCheck::Here)
}

/// [`load_scene_within`] without the check of what rendering the scene at its own
/// settings would take: for a caller that changes the settings first (the command line's
/// `--width`, `--spp`, …) and then checks the render it will make, so that flags can
/// bring an over-large scene within the limit. The file and its images are checked.
pub fn load_scene_to_adjust(path: &Path, limits: &Limits) -> Result<Scene> {
    load(path, limits, RenderCheck::ByCaller)
}

/// [`parse_scene_within`] without the render's check, as [`load_scene_to_adjust`].
pub fn parse_scene_to_adjust(source: &str, path: &Path, limits: &Limits) -> Result<Scene> {
    parse(source, path, limits, RenderCheck::ByCaller)
}

/// Whether loading checks the memory the render at the scene's own settings would take.
#[derive(Clone, Copy, PartialEq, Eq)]
enum RenderCheck {
    Here,
    ByCaller,
}

fn load(path: &Path, limits: &Limits, check: RenderCheck) -> Result<Scene> {
    let read_error = |error| SceneError::Read {
        path: path.display().to_string(),
        error,
    };
    let bytes = std::fs::metadata(path).map_err(read_error)?.len();
    check_file_size(bytes, path, limits)?;
    // Read no more than the limit allows, plus a byte to tell that there was more: a
    // device or a pipe (`/dev/zero`, a FIFO) has no size to check beforehand.
    let most = limits.memory / crate::budget::PARSE_BYTES_PER_BYTE + 1;
    let mut raw = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(most).read_to_end(&mut raw))
        .map_err(read_error)?;
    if raw.len() as u64 == most {
        return Err(SceneError::TooLarge {
            path: path.display().to_string(),
            message: format!(
                "the scene file has more than the {} that the memory limit of {} lets \
                 raypack parse ({} bytes of memory a byte of text); raise the limit with \
                 --memory-limit",
                Bytes(most - 1),
                Bytes(limits.memory),
                crate::budget::PARSE_BYTES_PER_BYTE
            ),
        });
    }
    let source = String::from_utf8(raw).map_err(|e| not_utf8(path, e))?;
    parse(&source, path, limits, check)
}

/// The error for a scene file that is not UTF-8 text, at its first byte that is not.
fn not_utf8(path: &Path, e: std::string::FromUtf8Error) -> SceneError {
    let at = e.utf8_error().valid_up_to();
    let bytes = e.as_bytes();
    // The text before the byte is UTF-8: it gives the line, the column and the snippet.
    let before = std::str::from_utf8(&bytes[..at]).expect("UTF-8 up to valid_up_to");
    let message = format!(
        "the scene file is not UTF-8 text: byte 0x{:02x} (byte {at} of the file) is not valid here",
        bytes[at]
    );
    SceneError::at(path, before, at..at, message)
}

/// Validates the scene text `source` within the default [`Limits`]; `path` names it in
/// messages.
pub fn parse_scene(source: &str, path: &Path) -> Result<Scene> {
    parse_scene_within(source, path, &Limits::default())
}

fn check_file_size(bytes: u64, path: &Path, limits: &Limits) -> Result<()> {
    limits
        .check(&Estimate::scene_file(bytes))
        .map_err(|message| SceneError::TooLarge {
            path: path.display().to_string(),
            message: format!("{message} (the file is {})", Bytes(bytes)),
        })
}

/// [`parse_scene`] within `limits`.
pub fn parse_scene_within(source: &str, path: &Path, limits: &Limits) -> Result<Scene> {
    parse(source, path, limits, RenderCheck::Here)
}

fn parse(source: &str, path: &Path, limits: &Limits, check: RenderCheck) -> Result<Scene> {
    check_file_size(source.len() as u64, path, limits)?;
    let toml_error = |e: toml::de::Error, prefix: &str| {
        let span = e.span().unwrap_or(0..0);
        SceneError::at(
            path,
            source,
            span,
            format!("{prefix}{}", e.message().trim_end()),
        )
    };
    // Syntax first, so that a file that is not TOML at all says so.
    source
        .parse::<toml::Table>()
        .map_err(|e| toml_error(e, "not valid TOML: "))?;
    let desc: SceneDesc = toml::from_str(source).map_err(|e| toml_error(e, ""))?;
    Loader {
        path,
        source,
        limits: *limits,
        materials: Vec::new(),
        material_ids: HashMap::new(),
        default_material: None,
        textures: Vec::new(),
        objects: Objects::default(),
        maps: HashMap::new(),
    }
    .scene(desc, check)
}

struct Loader<'a> {
    path: &'a Path,
    source: &'a str,
    limits: Limits,
    materials: Vec<Material>,
    material_ids: HashMap<String, MaterialId>,
    default_material: Option<MaterialId>,
    textures: Vec<Texture>,
    objects: Objects,
    /// The image maps loaded so far, by file and encoding: textures, height maps and
    /// probes that name one file share its map.
    maps: HashMap<(PathBuf, Encoding), Arc<ImageMap>>,
}

/// A group's contribution to its children: the transform into world space and the
/// material of children that name none.
#[derive(Clone, Copy)]
struct Inherited {
    transform: Option<Transform>,
    material: Option<MaterialId>,
    /// How many groups enclose the children.
    depth: u32,
}

/// Groups nest at most this deep (the loader recurses once per level).
const MAX_GROUP_DEPTH: u32 = 64;
/// An area light's n is at most this (n² shadow rays per shading point).
const MAX_AREA_SAMPLES: u32 = 64;

impl Loader<'_> {
    fn err(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        SceneError::at(self.path, self.source, span, message)
    }

    fn positive(&self, v: &Spanned<f32>, what: &str) -> Result<f32> {
        let x = *v.get_ref();
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(v.span(), format!("{what} must be greater than 0, got {x}")))
        }
    }

    /// A sphere's or cylinder's radius, which the intersectors square and multiply by a
    /// ray's squared length in object space (up to the square of the largest stretch
    /// of `xf`'s world-to-object map): refused where that product could overflow, and
    /// the shape would vanish.
    fn check_radius(
        &self,
        span: Range<usize>,
        what: &str,
        radius: f32,
        xf: &Option<Transform>,
    ) -> Result<()> {
        let stretch = xf.map_or(1.0, |t| {
            let m = t.to_object;
            let axes = [m.x_axis, m.y_axis, m.z_axis].map(|a| a.truncate().length());
            axes[0] + axes[1] + axes[2]
        });
        // A margin of 16 for the products beside it (|l|², the quadratic's terms).
        match (16.0 * (radius * stretch).powi(2)).is_finite() {
            true => Ok(()),
            false => Err(self.err(
                span,
                format!(
                    "{what} radius {radius} is too large for f32 in its object space (at \
                     most about 1e18 for an untransformed {what}): its square overflows"
                ),
            )),
        }
    }

    fn positive_or(&self, v: &Option<Spanned<f32>>, default: f32, what: &str) -> Result<f32> {
        v.as_ref().map_or(Ok(default), |v| self.positive(v, what))
    }

    fn non_negative_or(&self, v: &Option<Spanned<f32>>, default: f32, what: &str) -> Result<f32> {
        match v {
            None => Ok(default),
            Some(x) if x.get_ref().is_finite() && *x.get_ref() >= 0.0 => Ok(*x.get_ref()),
            Some(x) => Err(self.err(
                x.span(),
                format!("{what} must be 0 or more, got {}", x.get_ref()),
            )),
        }
    }

    fn unit_interval_or(&self, v: &Option<Spanned<f32>>, default: f32, what: &str) -> Result<f32> {
        match v {
            None => Ok(default),
            Some(x) if (0.0..=1.0).contains(x.get_ref()) => Ok(*x.get_ref()),
            Some(x) => Err(self.err(
                x.span(),
                format!("{what} must lie in [0, 1], got {}", x.get_ref()),
            )),
        }
    }

    /// A colour: finite, no channel negative, each at most `max` where given, else at
    /// most [`MAX_RADIANCE`].
    fn color(
        &self,
        v: &Option<Spanned<Triple>>,
        default: Rgb,
        what: &str,
        max: Option<f32>,
    ) -> Result<Rgb> {
        let Some(v) = v else { return Ok(default) };
        let c = Rgb::from(v.get_ref().0);
        if !c.is_finite() || c.min_element() < 0.0 {
            return Err(self.err(
                v.span(),
                format!("{what} must be finite and not negative, got {c}"),
            ));
        }
        let max = max.unwrap_or(MAX_RADIANCE);
        if c.max_element() > max {
            return Err(self.err(
                v.span(),
                format!("{what} must be at most {max} per channel, got {c}"),
            ));
        }
        Ok(c)
    }

    /// `v`, which `is_finite` says all of is finite, else an error at `span`.
    fn finite<V: std::fmt::Display>(
        &self,
        v: V,
        is_finite: bool,
        span: Range<usize>,
        what: &str,
    ) -> Result<V> {
        match is_finite {
            true => Ok(v),
            false => Err(self.err(span, format!("{what} must be finite, got {v}"))),
        }
    }

    fn finite_vec(&self, v: [f32; 3], span: Range<usize>, what: &str) -> Result<Vec3> {
        let v = Vec3::from(v);
        self.finite(v, v.is_finite(), span, what)
    }

    /// A texture coordinate pair, which must be finite (a NaN one would make every
    /// texel lookup of its triangle NaN).
    fn finite_uv(&self, uv: [f32; 2], span: Range<usize>, what: &str) -> Result<Vec2> {
        let uv = Vec2::from(uv);
        self.finite(uv, uv.is_finite(), span, what)
    }

    fn scene(mut self, desc: SceneDesc, check: RenderCheck) -> Result<Scene> {
        let default_render = RenderDesc::default();
        let render = desc
            .render
            .as_ref()
            .map_or(&default_render, |r| r.get_ref());
        let settings = self.render_settings(render)?;
        let camera = self.camera(&desc.camera)?;
        let ambient = self.color(&desc.ambient, Rgb::ZERO, "ambient", None)?;
        let background = self.background(&desc.background)?;
        let lights = desc
            .light
            .iter()
            .map(|l| {
                Ok(PointLight {
                    position: self.finite_vec(l.get_ref().position, l.span(), "light position")?,
                    color: self.color(&l.get_ref().color, Rgb::ONE, "light color", None)?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let area_lights = desc
            .area_light
            .iter()
            .map(|l| self.area_light(l))
            .collect::<Result<Vec<_>>>()?;

        let texture_ids = self.textures(&desc)?;
        for (name, m) in &desc.material {
            let material = self.material(name, m, &texture_ids)?;
            self.material_ids
                .insert(name.clone(), self.materials.len() as MaterialId);
            self.materials.push(material);
        }

        let root = Inherited {
            transform: None,
            material: None,
            depth: 0,
        };
        self.children(root, desc.children())?;

        let (path, source, limits) = (self.path, self.source, self.limits);
        let brightest =
            Scene::brightest_of(ambient, &background, &lights, &area_lights, &self.materials);
        let scene = Scene {
            brightest,
            settings,
            camera,
            ambient,
            background,
            lights,
            area_lights,
            materials: self.materials,
            textures: self.textures,
            objects: self.objects,
        };
        if check == RenderCheck::ByCaller {
            return Ok(scene);
        }
        // What rendering it would take, on the default threads and tiles.
        let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
        let estimate = Estimate::render(&scene, workers, Threads::TILE_ROWS);
        limits.check(&estimate).map_err(|msg| {
            let at = desc.render.as_ref().map_or(0..0, |r| r.span());
            SceneError::at(path, source, at, msg)
        })?;
        Ok(scene)
    }

    /// Where relative file names in the scene point from: the scene file's folder.
    fn resolve(&self, file: &str) -> PathBuf {
        self.path.parent().unwrap_or(Path::new("")).join(file)
    }

    /// Loads the image file named at `file` (relative to the scene file).
    /// Each file is decoded once per encoding, and only if its decoding, with the maps
    /// loaded before it, stays within the memory limit.
    fn image_map(&mut self, file: &Spanned<String>, encoding: Encoding) -> Result<Arc<ImageMap>> {
        let path = self.resolve(file.get_ref());
        let key = (path, encoding);
        if let Some(map) = self.maps.get(&key) {
            return Ok(Arc::clone(map));
        }
        let path = &key.0;
        let cannot = |e: String| {
            self.err(
                file.span(),
                format!(
                    "cannot load image `{}` ({}): {e}",
                    file.get_ref(),
                    path.display()
                ),
            )
        };
        // The format by the extension, as `ImageMap::load` decodes it.
        let (width, height) = image::ImageReader::open(path)
            .map_err(|e| cannot(e.to_string()))?
            .into_dimensions()
            .map_err(|e| cannot(e.to_string()))?;
        let loaded = self.maps.values().map(|m| m.bytes()).sum();
        self.limits
            .check(&Estimate::image_map(width, height, loaded))
            .map_err(|e| cannot(format!("{width} × {height} pixels: {e}")))?;
        let map = Arc::new(ImageMap::load(path, encoding).map_err(cannot)?);
        self.maps.insert(key, Arc::clone(&map));
        Ok(map)
    }

    fn image_texture(&mut self, d: &ImageDesc, encoding: Encoding) -> Result<ImageTexture> {
        let scale = match &d.scale {
            None => Vec2::ONE,
            Some(s) => {
                let v = Vec2::from(*s.get_ref());
                let within = |c: f32| c != 0.0 && c.abs() <= MAX_IMAGE_SCALE;
                if !(within(v.x) && within(v.y)) {
                    return Err(self.err(
                        s.span(),
                        format!(
                            "image scale must be non-zero and at most {MAX_IMAGE_SCALE:e} in \
                             size (repeats per unit of uv), got {v}"
                        ),
                    ));
                }
                v
            }
        };
        let offset = Vec2::from(d.offset.unwrap_or([0.0, 0.0]));
        if !offset.is_finite() {
            return Err(self.err(d.file.span(), "image offset must be finite"));
        }
        Ok(ImageTexture {
            map: self.image_map(&d.file, encoding)?,
            scale,
            offset,
            wrap: match d.wrap.unwrap_or(WrapName::Repeat) {
                WrapName::Repeat => Wrap::Repeat,
                WrapName::Clamp => Wrap::Clamp,
            },
        })
    }

    fn background(&mut self, b: &BackgroundDesc) -> Result<Background> {
        match (&b.color, &b.probe) {
            (Some(_), Some(p)) => Err(self.err(
                p.span(),
                "the background is either a color or a probe, not both",
            )),
            (_, None) => Ok(Background::Constant(self.color(
                &b.color,
                Rgb::ZERO,
                "background color",
                None,
            )?)),
            (None, Some(p)) => {
                let p = p.get_ref();
                let rotation = p.rotation.as_ref().map_or(0.0, |r| *r.get_ref());
                if !rotation.is_finite() {
                    let at = p.rotation.as_ref().map_or(0..0, |r| r.span());
                    return Err(self.err(at, "probe rotation must be a finite number of degrees"));
                }
                let mapping = match p.mapping.unwrap_or(MappingName::LatLong) {
                    MappingName::LatLong => Mapping::LatLong,
                    MappingName::Angular => Mapping::Angular,
                };
                let intensity = self.positive_or(&p.intensity, 1.0, "probe intensity")?;
                let map = self.image_map(&p.file, Encoding::Color)?;
                let brightest = intensity * map.max_texel().max_element();
                if brightest > MAX_RADIANCE {
                    let at = p.intensity.as_ref().map_or(p.file.span(), |i| i.span());
                    return Err(self.err(
                        at,
                        format!(
                            "probe intensity {intensity} makes its brightest texel {brightest}; \
                             at most {MAX_RADIANCE} is allowed"
                        ),
                    ));
                }
                Ok(Background::probe(map, mapping, rotation, intensity))
            }
        }
    }

    fn area_light(&self, l: &Spanned<AreaLightDesc>) -> Result<AreaLight> {
        let span = l.span();
        let l = l.get_ref();
        let center = self.finite_vec(l.center, span.clone(), "area light center")?;
        let u = self.finite_vec(l.u, span.clone(), "area light u")?;
        let v = self.finite_vec(l.v, span.clone(), "area light v")?;
        let area = u.cross(v).length();
        // NaN, or an infinite length: either leaves the light without a normal.
        if !area.is_finite() {
            return Err(self.err(
                span,
                "area light edges u and v are too long: their cross product overflows f32",
            ));
        }
        if nearly_parallel(u, v) {
            return Err(self.err(
                span,
                "area light edges u and v must span a rectangle (not zero or parallel)",
            ));
        }
        if area < MIN_AREA {
            return Err(self.err(
                span,
                "area light is too small for f32 arithmetic (its area below 1e-15)",
            ));
        }
        let samples = self.count(
            &l.samples,
            4,
            MAX_AREA_SAMPLES,
            "area light samples (n of n × n)",
        )?;
        let color = self.color(&l.color, Rgb::ONE, "area light color", None)?;
        Ok(AreaLight::new(center, u, v, color, samples))
    }

    /// A count in 1..=max, `default` when absent.
    fn count(&self, v: &Option<Spanned<u32>>, default: u32, max: u32, what: &str) -> Result<u32> {
        match v {
            None => Ok(default),
            Some(n) if (1..=max).contains(n.get_ref()) => Ok(*n.get_ref()),
            Some(n) => Err(self.err(
                n.span(),
                format!("{what} must be 1 to {max}, got {}", n.get_ref()),
            )),
        }
    }

    fn render_settings(&self, r: &RenderDesc) -> Result<RenderSettings> {
        let width = r.width.as_ref().map_or(640, |w| *w.get_ref());
        let height = r.height.as_ref().map_or(480, |h| *h.get_ref());
        for (what, side) in [("width", &r.width), ("height", &r.height)] {
            if let Some(side) = side {
                RenderSettings::check_side(what, *side.get_ref())
                    .map_err(|msg| self.err(side.span(), msg))?;
            }
        }
        let max_depth = r.max_depth.as_ref().map_or(Ok(5), |d| {
            RenderSettings::check_depth(*d.get_ref())
                .map(|()| *d.get_ref())
                .map_err(|msg| self.err(d.span(), msg))
        })?;
        let bailout = match &r.adc_bailout {
            None => RenderSettings::BAILOUT,
            Some(b) if *b.get_ref() > 0.0 && *b.get_ref() <= 1.0 => *b.get_ref(),
            Some(b) => {
                return Err(self.err(
                    b.span(),
                    format!(
                        "adc_bailout must lie in (0, 1], got {} (0 would let the ray tree of \
                         a scene of mirrors and glass grow as 2^max_depth)",
                        b.get_ref()
                    ),
                ));
            }
        };
        if let Some(spp) = &r.spp {
            RenderSettings::check_samples(*spp.get_ref())
                .map_err(|msg| self.err(spp.span(), msg))?;
        }
        let params = SamplerParams {
            spp: r.spp.as_ref().map(|s| *s.get_ref()),
            threshold: r.threshold.as_ref().map(|s| *s.get_ref()),
            depth: r.refine_depth.as_ref().map(|s| *s.get_ref()),
        };
        let name = r
            .sampler
            .as_ref()
            .map_or("single", |s| s.get_ref().as_str());
        let sampler = Sampler::from_name(name, params).map_err(|e| {
            // Point at the parameter at fault, else at the sampler's name.
            let name = r.sampler.as_ref().map(Spanned::span);
            let param = match e.param {
                SamplerParam::Name => None,
                SamplerParam::Spp => r.spp.as_ref().map(Spanned::span),
                SamplerParam::Threshold => r.threshold.as_ref().map(Spanned::span),
                SamplerParam::Depth => r.refine_depth.as_ref().map(Spanned::span),
            };
            self.err(param.or(name).unwrap_or(0..0), e.message)
        })?;
        sampler.check_fits(width, height).map_err(|msg| {
            let at = r.sampler.as_ref().map(Spanned::span);
            let at = at.or(r.width.as_ref().map(Spanned::span));
            self.err(at.unwrap_or(0..0), msg)
        })?;
        let exposure = self.positive_or(&r.exposure, 1.0, "exposure")?;
        let tone_map = match r.tonemap.unwrap_or(ToneMapName::Clamp) {
            ToneMapName::Clamp => ToneMap::Clamp { exposure },
            ToneMapName::Reinhard => ToneMap::Reinhard { exposure },
        };
        Ok(RenderSettings {
            width,
            height,
            max_depth,
            bailout,
            sampler,
            seed: r.seed.unwrap_or(0),
            tone_map,
        })
    }

    fn camera(&self, c: &Spanned<CameraDesc>) -> Result<Camera> {
        let span = c.span();
        let c = c.get_ref();
        let position = self.finite_vec(c.position, span.clone(), "camera position")?;
        let look_at = self.finite_vec(c.look_at, span.clone(), "camera look_at")?;
        let up = self.finite_vec(c.up.unwrap_or([0.0, 1.0, 0.0]), span.clone(), "camera up")?;
        let forward = look_at - position;
        if !forward.length_squared().is_finite() {
            return Err(self.err(
                span,
                "camera position and look_at are too far apart: the square of their \
                 distance overflows (keep coordinates within about 1e18)",
            ));
        }
        if forward.length_squared() < 1e-12 {
            return Err(self.err(
                span,
                "camera position and look_at coincide: no view direction",
            ));
        }
        if forward
            .normalize()
            .cross(up.normalize_or_zero())
            .length_squared()
            < 1e-10
        {
            return Err(self.err(span, "camera up is zero or parallel to the view direction"));
        }
        let projection = match c.projection {
            ProjectionName::Perspective => {
                if let Some(h) = &c.view_height {
                    return Err(self.err(
                        h.span(),
                        "view_height applies to orthographic cameras; use fov",
                    ));
                }
                let fov = c.fov.as_ref().map_or(45.0, |f| *f.get_ref());
                if !(fov > 0.0 && fov < 180.0) {
                    let at = c.fov.as_ref().map_or(span.clone(), |f| f.span());
                    return Err(self.err(
                        at,
                        format!("fov must lie strictly between 0 and 180 degrees, got {fov}"),
                    ));
                }
                Projection::perspective(fov)
            }
            ProjectionName::Orthographic => {
                if let Some(f) = &c.fov {
                    return Err(self.err(
                        f.span(),
                        "fov applies to perspective cameras; use view_height",
                    ));
                }
                Projection::Orthographic {
                    view_height: self.positive_or(&c.view_height, 2.0, "view_height")?,
                }
            }
        };
        let aperture = self.non_negative_or(&c.aperture, 0.0, "aperture")?;
        let focus_distance =
            self.positive_or(&c.focus_distance, forward.length(), "focus_distance")?;
        let samples = self.count(
            &c.lens_samples,
            1,
            RenderSettings::MAX_SAMPLES,
            "lens_samples",
        )?;
        let mut camera = Camera::look_at(projection, position, look_at, up);
        camera.lens = Lens {
            aperture,
            focus_distance,
            // A pinhole has one point to sample.
            samples: if aperture > 0.0 { samples } else { 1 },
        };
        Ok(camera)
    }

    fn textures(&mut self, desc: &SceneDesc) -> Result<HashMap<String, u32>> {
        let mut ids = HashMap::new();
        for (name, t) in &desc.texture {
            let texture = match t.get_ref() {
                TextureDesc::Solid(c) => {
                    let c = Some(Spanned::new(t.span(), *c));
                    Texture::Solid(self.color(&c, Rgb::ZERO, "solid texture colour", None)?)
                }
                TextureDesc::Image(image) => {
                    Texture::Image(self.image_texture(image, Encoding::Color)?)
                }
                TextureDesc::Checker { size, a, b } => Texture::Checker {
                    size: self.positive(size, "checker size")?,
                    a: self.color(&Some(a.clone()), Rgb::ZERO, "checker colour a", None)?,
                    b: self.color(&Some(b.clone()), Rgb::ZERO, "checker colour b", None)?,
                },
            };
            ids.insert(name.clone(), self.textures.len() as u32);
            self.textures.push(texture);
        }
        Ok(ids)
    }

    fn material(
        &mut self,
        name: &str,
        m: &Spanned<MaterialDesc>,
        textures: &HashMap<String, u32>,
    ) -> Result<Material> {
        let span = m.span();
        let m = m.get_ref();
        let texture = match &m.texture {
            None => None,
            Some(t) => Some(*textures.get(t.get_ref()).ok_or_else(|| {
                self.err(
                    t.span(),
                    format!(
                        "unknown texture `{}`{}",
                        t.get_ref(),
                        known(textures.keys())
                    ),
                )
            })?),
        };
        let transmit = self.unit_interval_or(&m.transmit, 0.0, "transmit")?;
        let shininess = self.non_negative_or(&m.shininess, 20.0, "shininess")?;
        let material = Material {
            name: name.to_string(),
            diffuse: self.color(&m.diffuse, Rgb::ZERO, "diffuse", Some(1.0))?,
            texture,
            specular: self.color(&m.specular, Rgb::ZERO, "specular", None)?,
            shininess,
            reflect: self.color(&m.reflect, Rgb::ZERO, "reflect", Some(1.0))?,
            transmit,
            ior: self.positive_or(&m.ior, 1.0, "ior")?,
            filter: Filter::new(self.color(&m.filter, Rgb::ONE, "filter", Some(1.0))?),
            fresnel: m.fresnel,
            roughness: self.unit_interval_or(&m.roughness, 0.0, "roughness")?,
            glossy_samples: self.count(
                &m.glossy_samples,
                8,
                RenderSettings::MAX_SAMPLES,
                "glossy_samples",
            )?,
            bump: match &m.bump {
                Some(b) => Some(self.bump(b)?),
                None => None,
            },
        };
        // SPEC.md §2: the weights of the parts together stay within 100 %.
        let diffuse_max = match material.texture {
            Some(t) => self.textures[t as usize].max_value(),
            None => material.diffuse,
        };
        let total = diffuse_max + material.reflect + Rgb::splat(material.transmit);
        if total.max_element() > 1.0 + 1e-4 {
            return Err(self.err(
                span,
                format!(
                    "material `{name}`: diffuse + reflect + transmit is {total} and must stay \
                     at most 1 in every channel (SPEC.md §2)"
                ),
            ));
        }
        Ok(material)
    }

    fn bump(&mut self, b: &Spanned<BumpDesc>) -> Result<Bump> {
        let span = b.span();
        let b = b.get_ref();
        let strength = self.non_negative_or(&b.strength, 1.0, "bump strength")?;
        let pattern = match (&b.grout, &b.image) {
            (Some(g), None) => {
                let size = self.positive(&g.size, "grout size")?;
                let width = self.positive(&g.width, "grout width")?;
                if width >= size {
                    return Err(self.err(
                        g.width.span(),
                        format!("grout width {width} must be less than the tile size {size}"),
                    ));
                }
                BumpPattern::Grout { size, width }
            }
            (None, Some(image)) => {
                BumpPattern::HeightMap(self.image_texture(image, Encoding::Data)?)
            }
            _ => return Err(self.err(span, "a bump map needs exactly one of `grout` or `image`")),
        };
        Ok(Bump { pattern, strength })
    }

    fn material_ref(
        &mut self,
        name: &Option<Spanned<String>>,
        inherited: Option<MaterialId>,
    ) -> Result<MaterialId> {
        match name {
            Some(n) => self.material_ids.get(n.get_ref()).copied().ok_or_else(|| {
                self.err(
                    n.span(),
                    format!(
                        "unknown material `{}`{}",
                        n.get_ref(),
                        known(self.material_ids.keys())
                    ),
                )
            }),
            None => Ok(inherited.unwrap_or_else(|| {
                *self.default_material.get_or_insert_with(|| {
                    self.materials.push(Material::default_matte());
                    (self.materials.len() - 1) as MaterialId
                })
            })),
        }
    }

    /// The transform of a list of steps, applied in order, composed under `parent`.
    fn transform(
        &self,
        steps: &Option<TransformDesc>,
        parent: Option<Transform>,
    ) -> Result<Option<Transform>> {
        let Some(steps) = steps else {
            return Ok(parent);
        };
        let mut m = Mat4::IDENTITY;
        for step in steps.get_ref() {
            let finite = match step {
                TransformStep::Scale(Triple(v)) | TransformStep::Translate(v) => {
                    v.iter().all(|x| x.is_finite())
                }
                TransformStep::Rotate { axis, degrees } => {
                    axis.iter().all(|x| x.is_finite()) && degrees.is_finite()
                }
                TransformStep::Matrix(rows) => rows.iter().flatten().all(|x| x.is_finite()),
            };
            if !finite {
                return Err(self.err(steps.span(), "transform values must be finite numbers"));
            }
            let s = match step {
                TransformStep::Scale(Triple(v)) => Mat4::from_scale(glam::Vec3::from(*v)),
                TransformStep::Translate(v) => Mat4::from_translation(glam::Vec3::from(*v)),
                TransformStep::Rotate { axis, degrees } => {
                    let axis = Vec3::from(*axis);
                    if !axis.is_finite() || axis.length_squared() < 1e-12 {
                        return Err(
                            self.err(steps.span(), "rotation axis must be a non-zero vector")
                        );
                    }
                    Mat4::from_axis_angle(to_glam(axis.normalize()), degrees.to_radians())
                }
                TransformStep::Matrix(rows) => {
                    if rows[3] != [0.0, 0.0, 0.0, 1.0] {
                        return Err(self.err(
                            steps.span(),
                            "a matrix's last row must be [0, 0, 0, 1]: transforms are affine",
                        ));
                    }
                    Mat4::from_cols_array_2d(rows).transpose()
                }
            };
            m = s * m;
        }
        let own = Transform::try_from_matrix(m).map_err(|why| {
            let message = match why {
                Unusable::Flat { determinant } => {
                    format!(
                        "singular transform (determinant {determinant}): it flattens the object"
                    )
                }
                Unusable::OutOfRange => "transform out of f32's range: its matrix, scale or \
                                         inverse overflows (scales between about 1e-12 and \
                                         1e12 are safe)"
                    .to_string(),
            };
            self.err(steps.span(), message)
        })?;
        let Some(parent) = parent else {
            return Ok((!own.is_identity()).then_some(own));
        };
        let world = own.then(&parent);
        // Each group's transform can pass alone and their product not: two nested scales
        // of 1e-9 shrink volumes by 1e-54, below f32's range (their inverse, further
        // nested, beyond it).
        if Transform::from_matrix(world.to_world).is_none() || !world.to_object.is_finite() {
            return Err(self.err(
                steps.span(),
                "with the transforms of the groups around it, this transform is singular \
                 or out of f32's range",
            ));
        }
        Ok((!world.is_identity()).then_some(world))
    }

    fn place<S>(
        &mut self,
        shape: S,
        transform: Option<Transform>,
        material: MaterialId,
    ) -> Object<S> {
        let id = self.objects.len() as u32;
        Object {
            shape,
            transform,
            material,
            id,
        }
    }

    fn children(&mut self, inherited: Inherited, children: Children<'_>) -> Result<()> {
        let Children {
            spheres,
            planes,
            boxes,
            cylinders,
            triangles,
            meshes,
            groups,
        } = children;
        for s in spheres {
            let (span, s): (_, &SphereDesc) = (s.span(), s.get_ref());
            let shape = Sphere {
                center: self.finite_vec(s.center, span, "sphere center")?,
                radius: self.positive(&s.radius, "sphere radius")?,
            };
            let (xf, mat) = self.placement(&s.transform, &s.material, inherited)?;
            self.check_radius(s.radius.span(), "sphere", shape.radius, &xf)?;
            let o = self.place(shape, xf, mat);
            self.objects.spheres.push(o);
        }
        for p in planes {
            let (span, p): (_, &PlaneDesc) = (p.span(), p.get_ref());
            let normal = match &p.normal {
                None => Vec3::Y,
                Some(n) => {
                    let v = Vec3::from(*n.get_ref());
                    if !v.is_finite() || v.length_squared() < 1e-12 {
                        return Err(self.err(n.span(), "plane normal must be a non-zero vector"));
                    }
                    v
                }
            };
            let shape = Plane::new(normal, self.finite_vec(p.point, span, "plane point")?);
            let (xf, mat) = self.placement(&p.transform, &p.material, inherited)?;
            let o = self.place(shape, xf, mat);
            self.objects.planes.push(o);
        }
        for b in boxes {
            let (span, b): (_, &BoxDesc) = (b.span(), b.get_ref());
            let size = match &b.size {
                None => Vec3::ONE,
                Some(s) => {
                    let v = Vec3::from(*s.get_ref());
                    if !(v.is_finite() && v.min_element() > 0.0) {
                        return Err(self.err(
                            s.span(),
                            format!("box size must be greater than 0 on every axis, got {v}"),
                        ));
                    }
                    v
                }
            };
            let shape =
                Cuboid::from_center_size(self.finite_vec(b.center, span, "box center")?, size);
            let (xf, mat) = self.placement(&b.transform, &b.material, inherited)?;
            let o = self.place(shape, xf, mat);
            self.objects.boxes.push(o);
        }
        for c in cylinders {
            let (span, c): (_, &CylinderDesc) = (c.span(), c.get_ref());
            let shape = Cylinder {
                center: self.finite_vec(c.center, span.clone(), "cylinder center")?,
                radius: self.positive_or(&c.radius, 1.0, "cylinder radius")?,
                half_height: 0.5 * self.positive_or(&c.height, 1.0, "cylinder height")?,
                open: c.open,
            };
            let (xf, mat) = self.placement(&c.transform, &c.material, inherited)?;
            let at = c.radius.as_ref().map_or(span.clone(), |r| r.span());
            self.check_radius(at, "cylinder", shape.radius, &xf)?;
            let o = self.place(shape, xf, mat);
            self.objects.cylinders.push(o);
        }
        for t in triangles {
            let (span, t): (_, &TriangleDesc) = (t.span(), t.get_ref());
            let [v0, v1, v2] = t.vertices;
            let mut shape = Triangle::new(
                self.finite_vec(v0, span.clone(), "triangle vertex")?,
                self.finite_vec(v1, span.clone(), "triangle vertex")?,
                self.finite_vec(v2, span.clone(), "triangle vertex")?,
            );
            if let Some(why) = degenerate(&shape) {
                return Err(self.err(span, format!("degenerate triangle: {why}")));
            }
            if let Some(uv) = t.uv {
                let mut checked = [Vec2::ZERO; 3];
                for (c, &pair) in checked.iter_mut().zip(&uv) {
                    *c = self.finite_uv(pair, span.clone(), "triangle uv")?;
                }
                shape.uv = checked;
            }
            let (xf, mat) = self.placement(&t.transform, &t.material, inherited)?;
            let o = self.place(shape, xf, mat);
            self.objects.triangles.push(o);
        }
        for m in meshes {
            self.mesh(m, inherited)?;
        }
        for g in groups {
            if inherited.depth >= MAX_GROUP_DEPTH {
                return Err(self.err(
                    g.span(),
                    format!("groups nest deeper than {MAX_GROUP_DEPTH} levels"),
                ));
            }
            let g: &GroupDesc = g.get_ref();
            let inner = Inherited {
                depth: inherited.depth + 1,
                transform: self.transform(&g.transform, inherited.transform)?,
                material: match &g.material {
                    None => inherited.material,
                    Some(_) => Some(self.material_ref(&g.material, None)?),
                },
            };
            self.children(inner, g.children())?;
        }
        Ok(())
    }

    /// A mesh becomes one triangle object per face, sharing its transform and material.
    fn mesh(&mut self, m: &Spanned<MeshDesc>, inherited: Inherited) -> Result<()> {
        let span = m.span();
        let m = m.get_ref();
        let vertices = m
            .vertices
            .iter()
            .map(|&v| self.finite_vec(v, span.clone(), "mesh vertex"))
            .collect::<Result<Vec<_>>>()?;
        if let Some(uv) = &m.uv
            && uv.len() != vertices.len()
        {
            return Err(self.err(
                span,
                format!(
                    "mesh has {} vertices but {} uv pairs",
                    vertices.len(),
                    uv.len()
                ),
            ));
        }
        let uv =
            m.uv.iter()
                .flatten()
                .map(|&pair| self.finite_uv(pair, span.clone(), "mesh uv"))
                .collect::<Result<Vec<_>>>()?;
        let (xf, mat) = self.placement(&m.transform, &m.material, inherited)?;
        for (k, face) in m.faces.iter().enumerate() {
            let corner = |i: u32| {
                vertices.get(i as usize).copied().ok_or_else(|| {
                    self.err(
                        span.clone(),
                        format!(
                            "mesh face {k} names vertex {i}, but there are {}",
                            vertices.len()
                        ),
                    )
                })
            };
            let mut shape = Triangle::new(corner(face[0])?, corner(face[1])?, corner(face[2])?);
            if let Some(why) = degenerate(&shape) {
                return Err(self.err(span.clone(), format!("mesh face {k} is degenerate: {why}")));
            }
            if m.uv.is_some() {
                shape.uv = face.map(|i| uv[i as usize]);
            }
            let o = self.place(shape, xf, mat);
            self.objects.triangles.push(o);
        }
        Ok(())
    }

    fn placement(
        &mut self,
        transform: &Option<TransformDesc>,
        material: &Option<Spanned<String>>,
        inherited: Inherited,
    ) -> Result<(Option<Transform>, MaterialId)> {
        Ok((
            self.transform(transform, inherited.transform)?,
            self.material_ref(material, inherited.material)?,
        ))
    }
}

/// ", known: a, b, c" for a message about an unknown name.
fn known<'a>(names: impl Iterator<Item = &'a String>) -> String {
    let mut names: Vec<&str> = names.map(String::as_str).collect();
    names.sort_unstable();
    if names.is_empty() {
        " (none are defined)".to_string()
    } else {
        format!(" (defined: {})", names.join(", "))
    }
}
