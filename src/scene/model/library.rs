//! The fixture library (scenes/fixtures.json): the fixture types a gallery buys, with the
//! photometry and figures the app's palette and boards use. Scenes refer to track types by
//! id (`"photometry": {"library": "track-spot-24"}`); [`super::validate`] resolves them.

use std::path::{Path, PathBuf};

use super::{parse_json, SceneError};
use crate::fsutil;
use crate::scene::document::PhotometryFile;

/// A fixture type of the library (scenes/fixtures.json): what a gallery buys, with the
/// photometry and figures the app and boards use. Scenes refer to track types by id
/// (`"photometry": {"library": "track-spot-24"}`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LibraryEntry {
    /// Unique within the library; scenes name it (`track-spot-24`).
    pub id: String,
    /// Shown in the app's palette: `LED track spot 24°`.
    pub name: String,
    /// Correlated colour temperature, kelvin (LED track spots 3 000 K, daylight 6 500 K).
    pub cct_k: f64,
    /// Electrical power, watts (an LED track spot 12 W; none for daylight openings).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power_w: Option<f64>,
    /// Ultraviolet content, µW per lumen, where the maker states it (museum LEDs: about 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uv_uw_per_lm: Option<f64>,
    /// Colour rendering index Ra, where stated (museum LEDs: 95 and above).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cri_ra: Option<f64>,
    /// Special colour rendering index R9 (saturated red), where stated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cri_r9: Option<f64>,
    /// What kind of emitter it is, with its figures.
    pub light: LibraryLight,
}

/// A library type's emitter: the figures a placed fixture of the type starts from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum LibraryLight {
    /// Track spots, wall-washers, framing projectors.
    Track {
        /// Intensity by direction (a beam, an IES file beside the library; not another
        /// library entry).
        photometry: PhotometryFile,
        /// Diameter of the lamp's visible disc, metres (an LED spot about 0.06).
        aperture_diameter_m: f64,
    },
    /// LED panels and other area emitters.
    Panel {
        /// Width, metres (a 600 × 600 panel: 0.6).
        width_m: f64,
        /// Height, metres.
        height_m: f64,
        /// Luminance, cd/m² (an LED panel about 3 000 cd/m²).
        luminance_nits: f64,
    },
    /// Roof lights.
    Skylight {
        /// Width of the opening, metres.
        width_m: f64,
        /// Height of the opening, metres.
        height_m: f64,
        /// Glazing transmittance, 0..1 (a diffusing roof light about 0.6).
        transmittance: f64,
        /// Diffusing glazing: the opening glows as a Lambertian area.
        diffusing: bool,
    },
}

/// The fixture library file: every type, in the palette's order.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Library {
    /// The fixture types.
    pub fixtures: Vec<LibraryEntry>,
}

/// The fixture library beside a scene (`fixtures.json` in the scene's folder).
pub fn library_path(scene_path: &Path) -> PathBuf {
    scene_path.parent().unwrap_or(Path::new("")).join("fixtures.json")
}

/// Read and parse the fixture library at `path` (its entries are validated where a scene
/// uses them).
pub fn load_library(path: &Path) -> Result<Library, SceneError> {
    let bytes = fsutil::read(path)?;
    parse_json(path, &bytes)
}
