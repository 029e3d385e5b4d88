//! A surface's material (SCENES.md): the weights of its local, mirror and transmitted
//! parts, which stay within 100 % per channel (SPEC.md §2; the scene loader checks it).

use super::bump::Bump;
use super::optics::Filter;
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
    pub filter: Filter,
    /// Split `transmit` into reflection F and refraction 1 − F by the Fresnel term.
    pub fresnel: bool,
    /// Glossy reflection: 0 is a perfect mirror; otherwise reflection rays spread in the
    /// Phong lobe of exponent `2/roughness² − 2` about the mirror direction.
    pub roughness: f32,
    /// Rays averaged per glossy reflection.
    pub glossy_samples: u32,
    pub bump: Option<Bump>,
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
            filter: Filter::new(Rgb::ONE),
            fresnel: false,
            roughness: 0.0,
            glossy_samples: 1,
            bump: None,
        }
    }

    /// The Phong exponent of the glossy lobe (Walter et al.'s Beckmann–Phong
    /// correspondence `α_p = 2/α_b² − 2`); infinite for a mirror.
    pub fn glossy_exponent(&self) -> f32 {
        2.0 / (self.roughness * self.roughness) - 2.0
    }

    pub fn is_transmissive(&self) -> bool {
        self.transmit > 0.0
    }

    /// Whether its reflection is glossy: a lobe of rays about the mirror direction.
    pub fn is_glossy(&self) -> bool {
        self.roughness != 0.0
    }

    /// Whether a hit on it can spawn secondary rays: it reflects or transmits (the cases
    /// in which [`crate::whitted::bounce`] spawns any).
    pub fn may_spawn(&self) -> bool {
        self.reflect.max_element() > 0.0 || self.is_transmissive()
    }

    /// Whether shading it looks at texture coordinates (a texture or a bump map does).
    pub fn needs_uv(&self) -> bool {
        self.texture.is_some() || self.bump.is_some()
    }
}
