//! RTI stage: files (PTM, HSH), captures, fitting, point-light evaluation, synthetic
//! captures.

pub mod basis;
pub mod capture;
pub mod error;
pub mod eval;
pub mod fit;
mod header;
pub mod hsh;
pub mod ptm;
mod ptm_jpeg;
pub mod sidecar;
pub mod synth;

use std::path::Path;

pub use basis::Basis;
pub use error::{ParseError, RtiError};
pub use hsh::Hsh;
pub use ptm::{Ptm, PtmFormat};
pub use sidecar::{Encoding, Sidecar};

use crate::fsutil;

/// An RTI of either family, held as its quantised bytes.
#[derive(Debug, Clone, PartialEq)]
pub enum Rti {
    /// A Polynomial Texture Map (`.ptm`, Malzbender et al. 2001).
    Ptm(Ptm),
    /// An RTIViewer hemispherical-harmonics file (`.rti`, `#HSH1.2`).
    Hsh(Hsh),
}

impl Rti {
    /// Parse a file's bytes, telling PTM from HSH by the first bytes.
    pub fn parse(bytes: &[u8]) -> Result<Self, ParseError> {
        let start = bytes.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(0);
        let head = &bytes[start..];
        if head.starts_with(b"PTM_") {
            Ptm::parse(bytes).map(Rti::Ptm)
        } else if head.starts_with(b"#") {
            Hsh::parse(bytes).map(Rti::Hsh)
        } else {
            Err(ParseError::new(
                "byte 0",
                "not an RTI file: a PTM starts with 'PTM_1.x', an HSH .rti with '#HSH1.2'",
            ))
        }
    }

    /// The file's bytes, in the format it was parsed from (what [`Rti::parse`] reads back).
    pub fn to_bytes(&self) -> Vec<u8> {
        match self {
            Rti::Ptm(p) => p.to_bytes(),
            Rti::Hsh(h) => h.to_bytes(),
        }
    }

    /// Width of the image in texels.
    pub fn width(&self) -> usize {
        match self {
            Rti::Ptm(p) => p.width,
            Rti::Hsh(h) => h.width,
        }
    }

    /// Height of the image in texels (rows, stored top-down in memory).
    pub fn height(&self) -> usize {
        match self {
            Rti::Ptm(p) => p.height,
            Rti::Hsh(h) => h.height,
        }
    }

    /// The reflectance basis its coefficients weight: PTM, or HSH with the file's term count.
    pub fn basis(&self) -> Basis {
        match self {
            Rti::Ptm(_) => Basis::Ptm,
            Rti::Hsh(h) => Basis::Hsh { terms: h.terms },
        }
    }

    /// A short name of the file kind: "PTM_FORMAT_LRGB", "HSH 9 terms".
    pub fn kind(&self) -> String {
        match self {
            Rti::Ptm(p) => p.format.name().to_string(),
            Rti::Hsh(h) => format!("HSH {} terms", h.terms),
        }
    }
}

/// The width and height in texels of the RTI at `path`, from its header alone (the
/// first 16 KiB are read, not the coefficients): what the scene's checks compare with the
/// artwork's size.
pub fn dimensions(path: &Path) -> Result<(usize, usize), RtiError> {
    use std::io::Read;
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(16 * 1024).read_to_end(&mut head))
        .map_err(|e| fsutil::FileError::new(path, e))?;
    header_dimensions(&head).map_err(|e| RtiError::parse(path, e))
}

/// [`dimensions`] of a file's first bytes.
fn header_dimensions(bytes: &[u8]) -> Result<(usize, usize), ParseError> {
    let start = bytes.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(0);
    let mut r = header::HeaderReader::new(bytes);
    if bytes[start..].starts_with(b"PTM_") {
        r.token("version")?;
        r.token("format")?;
    } else if bytes[start..].starts_with(b"#") {
        while r.peek_nonspace() == Some(b'#') {
            r.rest_of_line();
        }
        r.usize("RTI type", 1000)?;
    } else {
        return Err(ParseError::new(
            "byte 0",
            "not an RTI file: a PTM starts with 'PTM_1.x', an HSH .rti with '#HSH1.2'",
        ));
    }
    let width = r.usize("width", ptm::MAX_SIDE)?;
    let height = r.usize("height", ptm::MAX_SIDE)?;
    Ok((width, height))
}

/// An RTI file with what its sidecar says about it.
#[derive(Debug, Clone)]
pub struct RtiFile {
    /// The RTI itself, its coefficients on the file's 0..255 scale.
    pub rti: Rti,
    /// `FILE.json` beside it: the values' encoding and the fit's provenance; the default
    /// (sRGB, no fit record) where the file has none.
    pub sidecar: Sidecar,
}

impl RtiFile {
    /// Read an RTI file and its sidecar (`FILE.json`); without a sidecar the values are
    /// taken as sRGB-encoded, as photographs are.
    pub fn load(path: &Path) -> Result<Self, RtiError> {
        let bytes = fsutil::read(path)?;
        let rti = Rti::parse(&bytes).map_err(|e| RtiError::parse(path, e))?;
        let sidecar = Sidecar::load_beside(path)?.unwrap_or_default();
        Ok(Self { rti, sidecar })
    }

    /// Write the file and its sidecar, together or not at all
    /// ([`crate::output::Staged`]): a failure leaves neither, and any old pair as it was.
    pub fn save(&self, path: &Path) -> Result<(), RtiError> {
        let json = self.sidecar.to_json()?;
        let mut staged = crate::output::Staged::files();
        staged.add(path, &self.rti.to_bytes())?;
        staged.add(&Sidecar::path_for(path), &json)?;
        staged.commit()?;
        Ok(())
    }
}
