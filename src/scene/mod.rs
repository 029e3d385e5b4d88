//! Scenes: the TOML file format ([`desc`]), its loading and validation with
//! `file:line:column` errors ([`load`], [`error`]), and the validated model both tracers
//! render ([`model`]). The format is documented key by key in `scenes/README.md`.

pub mod desc;
pub mod error;
pub mod load;
pub mod model;

pub use error::SceneError;
pub use load::{
    load_scene, load_scene_to_adjust, load_scene_within, parse_scene, parse_scene_to_adjust,
    parse_scene_within,
};
pub use model::{
    Hit, Kind, MAX_RADIANCE, Object, ObjectId, Objects, RenderSettings, Scene, ToneMap,
};
