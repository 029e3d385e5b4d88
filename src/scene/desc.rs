//! The scene file as written: serde structures mirroring `scenes/README.md` one to one.
//! Unknown keys are errors (`deny_unknown_fields`); values that need a range check keep
//! their byte span (`Spanned`) so the loader can point at them.
//!
//! Objects are listed per kind (`[[sphere]]`, `[[box]]`, …) at the top level and inside
//! `[[group]]`s, which nest up to 64 deep (`[[group.group.box]]`).

use std::collections::BTreeMap;
use std::fmt;

use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use toml::Spanned;

pub type V3 = [f32; 3];

/// Three numbers written either as one number (all three equal) or as `[a, b, c]`:
/// colours (`ambient = 0.1`) and scales (`scale = 2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triple(pub V3);

impl<'de> Deserialize<'de> for Triple {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct TripleVisitor;
        impl<'de> Visitor<'de> for TripleVisitor {
            type Value = Triple;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of three numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Triple, E> {
                Ok(Triple([v as f32; 3]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Triple, E> {
                Ok(Triple([v as f32; 3]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Triple, E> {
                Ok(Triple([v as f32; 3]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Triple, A::Error> {
                let mut v = [0.0f32; 3];
                for (i, slot) in v.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<f32>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(Triple(v))
            }
        }
        d.deserialize_any(TripleVisitor)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    pub render: Option<Spanned<RenderDesc>>,
    pub camera: Spanned<CameraDesc>,
    pub ambient: Option<Spanned<Triple>>,
    #[serde(default)]
    pub background: BackgroundDesc,
    #[serde(default)]
    pub light: Vec<Spanned<PointLightDesc>>,
    #[serde(default)]
    pub area_light: Vec<Spanned<AreaLightDesc>>,
    #[serde(default)]
    pub material: BTreeMap<String, Spanned<MaterialDesc>>,
    #[serde(default)]
    pub texture: BTreeMap<String, Spanned<TextureDesc>>,
    #[serde(default)]
    pub sphere: Vec<Spanned<SphereDesc>>,
    #[serde(default)]
    pub plane: Vec<Spanned<PlaneDesc>>,
    #[serde(default, rename = "box")]
    pub boxes: Vec<Spanned<BoxDesc>>,
    #[serde(default)]
    pub cylinder: Vec<Spanned<CylinderDesc>>,
    #[serde(default)]
    pub triangle: Vec<Spanned<TriangleDesc>>,
    #[serde(default)]
    pub mesh: Vec<Spanned<MeshDesc>>,
    #[serde(default)]
    pub group: Vec<Spanned<GroupDesc>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    pub width: Option<Spanned<u32>>,
    pub height: Option<Spanned<u32>>,
    pub max_depth: Option<Spanned<u32>>,
    pub adc_bailout: Option<Spanned<f32>>,
    pub sampler: Option<Spanned<String>>,
    pub spp: Option<Spanned<u32>>,
    pub threshold: Option<Spanned<f32>>,
    pub refine_depth: Option<Spanned<u32>>,
    pub seed: Option<u64>,
    pub tonemap: Option<ToneMapName>,
    pub exposure: Option<Spanned<f32>>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum ToneMapName {
    Clamp,
    Reinhard,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum ProjectionName {
    #[default]
    Perspective,
    Orthographic,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    #[serde(default)]
    pub projection: ProjectionName,
    pub position: V3,
    pub look_at: V3,
    pub up: Option<V3>,
    pub fov: Option<Spanned<f32>>,
    pub view_height: Option<Spanned<f32>>,
    /// Thin-lens radius in metres; 0 is a pinhole.
    pub aperture: Option<Spanned<f32>>,
    pub focus_distance: Option<Spanned<f32>>,
    pub lens_samples: Option<Spanned<u32>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BackgroundDesc {
    pub color: Option<Spanned<Triple>>,
    pub probe: Option<Spanned<ProbeDesc>>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum MappingName {
    LatLong,
    Angular,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeDesc {
    pub file: Spanned<String>,
    pub mapping: Option<MappingName>,
    /// Degrees about +y.
    pub rotation: Option<Spanned<f32>>,
    pub intensity: Option<Spanned<f32>>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum WrapName {
    Repeat,
    Clamp,
}

/// An image file placed on surfaces by their uv.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageDesc {
    pub file: Spanned<String>,
    pub scale: Option<Spanned<[f32; 2]>>,
    pub offset: Option<[f32; 2]>,
    pub wrap: Option<WrapName>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLightDesc {
    pub position: V3,
    pub color: Option<Spanned<Triple>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaLightDesc {
    pub center: V3,
    /// Edge vectors; the light shines to the side of `u × v`.
    pub u: V3,
    pub v: V3,
    pub color: Option<Spanned<Triple>>,
    pub samples: Option<Spanned<u32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    pub diffuse: Option<Spanned<Triple>>,
    pub texture: Option<Spanned<String>>,
    pub specular: Option<Spanned<Triple>>,
    pub shininess: Option<Spanned<f32>>,
    pub reflect: Option<Spanned<Triple>>,
    pub transmit: Option<Spanned<f32>>,
    pub ior: Option<Spanned<f32>>,
    pub filter: Option<Spanned<Triple>>,
    #[serde(default)]
    pub fresnel: bool,
    pub roughness: Option<Spanned<f32>>,
    pub glossy_samples: Option<Spanned<u32>>,
    pub bump: Option<Spanned<BumpDesc>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BumpDesc {
    pub strength: Option<Spanned<f32>>,
    pub grout: Option<GroutDesc>,
    pub image: Option<ImageDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroutDesc {
    pub size: Spanned<f32>,
    pub width: Spanned<f32>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum TextureDesc {
    Solid(Triple),
    Checker {
        size: Spanned<f32>,
        a: Spanned<Triple>,
        b: Spanned<Triple>,
    },
    Image(ImageDesc),
}

/// One step of a transform list, applied in the order written.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum TransformStep {
    Scale(Triple),
    Rotate {
        axis: V3,
        degrees: f32,
    },
    Translate(V3),
    /// A raw 4×4 matrix, rows as written (column vectors: the last column translates).
    Matrix([[f32; 4]; 4]),
}

pub type TransformDesc = Spanned<Vec<TransformStep>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereDesc {
    #[serde(default)]
    pub center: V3,
    pub radius: Spanned<f32>,
    pub material: Option<Spanned<String>>,
    pub transform: Option<TransformDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneDesc {
    pub normal: Option<Spanned<V3>>,
    #[serde(default)]
    pub point: V3,
    pub material: Option<Spanned<String>>,
    pub transform: Option<TransformDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxDesc {
    #[serde(default)]
    pub center: V3,
    pub size: Option<Spanned<V3>>,
    pub material: Option<Spanned<String>>,
    pub transform: Option<TransformDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderDesc {
    #[serde(default)]
    pub center: V3,
    pub radius: Option<Spanned<f32>>,
    pub height: Option<Spanned<f32>>,
    #[serde(default)]
    pub open: bool,
    pub material: Option<Spanned<String>>,
    pub transform: Option<TransformDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TriangleDesc {
    pub vertices: [V3; 3],
    pub uv: Option<[[f32; 2]; 3]>,
    pub material: Option<Spanned<String>>,
    pub transform: Option<TransformDesc>,
}

/// A triangle mesh: shared vertices, faces as index triples (counter-clockwise faces
/// the viewer), optional per-vertex uv.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDesc {
    pub vertices: Vec<V3>,
    pub faces: Vec<[u32; 3]>,
    pub uv: Option<Vec<[f32; 2]>>,
    pub material: Option<Spanned<String>>,
    pub transform: Option<TransformDesc>,
}

/// A transform (and optionally a material) over child objects of every kind.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupDesc {
    pub transform: Option<TransformDesc>,
    /// The material of children that name none.
    pub material: Option<Spanned<String>>,
    #[serde(default)]
    pub sphere: Vec<Spanned<SphereDesc>>,
    #[serde(default)]
    pub plane: Vec<Spanned<PlaneDesc>>,
    #[serde(default, rename = "box")]
    pub boxes: Vec<Spanned<BoxDesc>>,
    #[serde(default)]
    pub cylinder: Vec<Spanned<CylinderDesc>>,
    #[serde(default)]
    pub triangle: Vec<Spanned<TriangleDesc>>,
    #[serde(default)]
    pub mesh: Vec<Spanned<MeshDesc>>,
    #[serde(default)]
    pub group: Vec<Spanned<GroupDesc>>,
}

/// The objects listed directly in the scene file or in one group, borrowed.
#[derive(Clone, Copy)]
pub struct Children<'a> {
    pub spheres: &'a [Spanned<SphereDesc>],
    pub planes: &'a [Spanned<PlaneDesc>],
    pub boxes: &'a [Spanned<BoxDesc>],
    pub cylinders: &'a [Spanned<CylinderDesc>],
    pub triangles: &'a [Spanned<TriangleDesc>],
    pub meshes: &'a [Spanned<MeshDesc>],
    pub groups: &'a [Spanned<GroupDesc>],
}

/// The top level and groups hold the same object lists (serde cannot flatten them into
/// one struct and still refuse unknown keys, so each spells them out).
macro_rules! impl_children {
    ($t:ty) => {
        impl $t {
            pub fn children(&self) -> Children<'_> {
                Children {
                    spheres: &self.sphere,
                    planes: &self.plane,
                    boxes: &self.boxes,
                    cylinders: &self.cylinder,
                    triangles: &self.triangle,
                    meshes: &self.mesh,
                    groups: &self.group,
                }
            }
        }
    };
}
impl_children!(SceneDesc);
impl_children!(GroupDesc);
