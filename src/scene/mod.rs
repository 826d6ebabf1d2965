//! Scene stage: fixtures and their photometry (IES, EULUMDAT, beam models), rooms, skylights,
//! presets, glTF import, the light at the artwork, and the document being edited
//! ([`edit`]: undo, the palette, preset rules).

pub mod document;
pub mod edit;
pub mod exposure;
pub mod gltf_import;
pub mod ies;
pub mod ldt;
pub mod lux;
pub mod model;
pub mod photometry;
pub mod schedule;

pub use model::{Scene, SceneError};
