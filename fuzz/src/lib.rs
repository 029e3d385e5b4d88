//! What the fuzz targets share: the check of a scene text.

mod check;

pub use check::check;
