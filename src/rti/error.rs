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
    /// A problem at `place` ("header line 3 (width)", "byte 0").
    pub fn new(place: impl Into<String>, problem: impl Into<String>) -> Self {
        Self { place: place.into(), problem: problem.into() }
    }
}

/// Why reading, fitting or writing an RTI failed; each message names the file and the fix.
#[derive(Debug, thiserror::Error)]
pub enum RtiError {
    /// The file could not be read or written (missing, unreadable, too large, disk full).
    #[error(transparent)]
    File(#[from] FileError),
    /// The file was read but its bytes are not a valid RTI; `problem` says where and why.
    #[error("{}: {problem}", path.display())]
    Parse {
        /// The RTI file whose bytes are wrong.
        path: PathBuf,
        /// Shown in the message, so deliberately not `#[source]` (it would print twice).
        problem: ParseError,
    },
    /// A capture photograph could not be decoded or does not match the others' size.
    #[error("{}: {message}", path.display())]
    Image {
        /// The photograph.
        path: PathBuf,
        /// What is wrong with it ("cannot read: ...", its size against the first one's).
        message: String,
    },
    /// The fit cannot go on: no lights, a bad ridge.
    #[error("fit: {0}")]
    Fit(String),
    /// The capture's lights do not determine the model's coefficients.
    #[error(
        "fit: {0}; use a capture with more varied lights, a model with fewer terms, or \
         regularise the fit (a ridge such as 1e-3)"
    )]
    Underdetermined(String),
    /// Anything else the input or an output does not allow: a sidecar that does not parse,
    /// an `.lp` entry naming an image that is not there, a synthetic capture's image or JSON
    /// that could not be encoded. The message is complete on its own.
    #[error("{0}")]
    Invalid(String),
}

impl RtiError {
    /// [`RtiError::Parse`] for `path`.
    pub fn parse(path: &Path, problem: ParseError) -> Self {
        Self::Parse { path: path.to_path_buf(), problem }
    }
    /// [`RtiError::Image`] for the photograph at `path`.
    pub fn image(path: &Path, message: impl Into<String>) -> Self {
        Self::Image { path: path.to_path_buf(), message: message.into() }
    }
}
