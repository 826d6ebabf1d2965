//! Errors of the RTI stage. Every message is one line that names the file, the place in it
//! and what would fix it.

use std::path::{Path, PathBuf};

use crate::fsutil::FileError;

/// What is wrong inside a file's bytes, and where. The file name is added by [`RtiError`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{place}: {problem}")]
pub struct ParseError {
    /// Where: "header line 3 (width)", "payload", "byte 1234".
    pub place: String,
    /// What is wrong, with the allowed values or the fix.
    pub problem: String,
}

impl ParseError {
    pub fn new(place: impl Into<String>, problem: impl Into<String>) -> Self {
        Self { place: place.into(), problem: problem.into() }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RtiError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{}: {problem}", path.display())]
    Parse {
        path: PathBuf,
        /// Shown in the message, so deliberately not `#[source]` (it would print twice).
        problem: ParseError,
    },
    #[error("{}: {message}", path.display())]
    Image { path: PathBuf, message: String },
    /// The fit cannot go on: no lights, a bad ridge.
    #[error("fit: {0}")]
    Fit(String),
    /// The capture's lights do not determine the model's coefficients.
    #[error(
        "fit: {0}; use a capture with more varied lights, a model with fewer terms, or \
         regularise the fit (a ridge such as 1e-3)"
    )]
    Underdetermined(String),
    #[error("{0}")]
    Invalid(String),
}

impl RtiError {
    pub fn parse(path: &Path, problem: ParseError) -> Self {
        Self::Parse { path: path.to_path_buf(), problem }
    }
    pub fn image(path: &Path, message: impl Into<String>) -> Self {
        Self::Image { path: path.to_path_buf(), message: message.into() }
    }
}
