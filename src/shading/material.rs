//! A surface's material (SCENES.md): the weights of its local, mirror and transmitted
//! parts, which stay within 100 % per channel (SPEC.md §2; the scene loader checks it).

use crate::math::Rgb;

/// Index into the scene's material table.
pub type MaterialId = u32;
/// Index into the scene's texture table.
pub type TextureId = u32;

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Diffuse colour; replaced by `texture` where that is set.
    pub diffuse: Rgb,
    pub texture: Option<TextureId>,
    pub specular: Rgb,
    pub shininess: f32,
    /// Mirror weight.
    pub reflect: Rgb,
    /// Transmitted (refracted) weight.
    pub transmit: f32,
    /// Index of refraction relative to the medium outside the surface.
    pub ior: f32,
    /// Colour passed per metre travelled inside (Beer's law).
    pub filter: Rgb,
    /// Split `transmit` into reflection F and refraction 1 − F by the Fresnel term.
    pub fresnel: bool,
}

impl Material {
    /// The material of objects that name none: matte mid grey.
    pub fn default_matte() -> Material {
        Material {
            name: "default".to_string(),
            diffuse: Rgb::splat(0.8),
            texture: None,
            specular: Rgb::ZERO,
            shininess: 1.0,
            reflect: Rgb::ZERO,
            transmit: 0.0,
            ior: 1.0,
            filter: Rgb::ONE,
            fresnel: false,
        }
    }

    pub fn is_transmissive(&self) -> bool {
        self.transmit > 0.0
    }
}
