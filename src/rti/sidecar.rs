//! The sidecar `FILE.ptm.json` / `FILE.rti.json`: what the RTI formats have no field for.
//! Above all, whether the values are sRGB-encoded (as photographs are) or linear light.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::RtiError;
use crate::fsutil::{self, with_appended_extension};

/// How an RTI's values relate to light.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Encoding {
    /// sRGB-encoded, like the photographs the RTI was fitted from (the default).
    #[default]
    Srgb,
    /// Linear light, 255 = full scale.
    Linear,
}

impl Encoding {
    /// In words, as sheets and reports print it: "sRGB", "linear".
    pub fn words(self) -> &'static str {
        match self {
            Self::Srgb => "sRGB",
            Self::Linear => "linear",
        }
    }
}

impl crate::choice::Choice for Encoding {
    const ALL: &'static [Self] = &[Self::Srgb, Self::Linear];

    fn label(self) -> &'static str {
        match self {
            Self::Srgb => "srgb",
            Self::Linear => "linear",
        }
    }

    fn about(self) -> &'static str {
        match self {
            Self::Srgb => "sRGB-encoded, like the photographs the RTI was fitted from",
            Self::Linear => "linear light, 255 = full scale",
        }
    }
}

/// Provenance of a fit, written by `vitrine fit`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitRecord {
    /// The model: ptm-lrgb, ptm-rgb, ptm-lum, hsh4, hsh9, hsh16.
    pub model: String,
    /// The capture's .lp file, as given.
    pub capture: String,
    /// How many photographs (lights) the fit used (72 for the bundled icon's dome).
    pub lights: usize,
    /// Ratio of the largest to the smallest singular value of the design matrix (6.6 for
    /// the bundled icon's 72-light dome; above 1e4 the fit is unreliable).
    pub condition_number: f64,
    /// Tikhonov regularisation used, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ridge: Option<f64>,
    /// RMS difference between the quantised fit and the photographs, in 8-bit levels
    /// (23.9 for the bundled gilded icon, whose gold a PTM cannot follow).
    pub rms_error_levels: f64,
}

/// The contents of `FILE.ptm.json` / `FILE.rti.json` beside an RTI. A missing sidecar reads
/// as the default: sRGB-encoded values, no fit record.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// Whether the RTI's 0..255 values are sRGB-encoded or linear light.
    pub encoding: Encoding,
    /// How the RTI was fitted, when `vitrine fit` made it; `None` for files from elsewhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<FitRecord>,
}

impl Sidecar {
    /// Where the sidecar of `rti_path` lives: the RTI's name with `.json` appended
    /// (`icon.ptm` -> `icon.ptm.json`).
    pub fn path_for(rti_path: &Path) -> PathBuf {
        with_appended_extension(rti_path, ".json")
    }

    /// The sidecar of `rti_path`, if there is one.
    pub fn load_beside(rti_path: &Path) -> Result<Option<Self>, RtiError> {
        Self::load_from(&Self::path_for(rti_path))
    }

    /// The sidecar at `path` itself, if there is one.
    pub fn load_from(path: &Path) -> Result<Option<Self>, RtiError> {
        if !path.exists() {
            return Ok(None);
        }
        let bytes = fsutil::read(path)?;
        serde_json::from_slice(&bytes).map(Some).map_err(|e| {
            RtiError::Invalid(format!(
                "{}: line {} column {}: {e} (fix or delete the sidecar; without it the RTI \
                 is taken as sRGB)",
                path.display(),
                e.line(),
                e.column()
            ))
        })
    }

    /// The sidecar as the pretty JSON [`Sidecar::save_beside`] writes.
    pub fn to_json(&self) -> Result<Vec<u8>, RtiError> {
        let mut json = serde_json::to_vec_pretty(self)
            .map_err(|e| RtiError::Invalid(format!("sidecar: {e}")))?;
        json.push(b'\n');
        Ok(json)
    }

    /// Write the sidecar beside `rti_path` as pretty JSON, atomically.
    pub fn save_beside(&self, rti_path: &Path) -> Result<(), RtiError> {
        fsutil::write_atomic(&Self::path_for(rti_path), &self.to_json()?)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_sidecar_means_srgb_and_typos_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let rti = dir.path().join("a.ptm");
        assert_eq!(Sidecar::load_beside(&rti).unwrap(), None);
        std::fs::write(Sidecar::path_for(&rti), br#"{"encodng":"linear"}"#).unwrap();
        let err = Sidecar::load_beside(&rti).unwrap_err().to_string();
        assert!(err.contains("a.ptm.json") && err.contains("encodng"), "{err}");
        let linear = Sidecar { encoding: Encoding::Linear, fit: None };
        linear.save_beside(&rti).unwrap();
        assert_eq!(Sidecar::load_beside(&rti).unwrap(), Some(linear));
    }
}
