//! RTI stage: files (PTM, HSH), captures, fitting, point-light evaluation, synthetic
//! captures.

pub mod basis;
pub mod capture;
pub mod error;
pub mod eval;
pub mod fit;
mod header;
pub mod hsh;
pub mod photo;
pub mod ptm;
mod ptm_jpeg;
pub mod pyramid;
pub mod sidecar;
pub mod synth;
pub mod web;

use std::path::Path;

pub use basis::Basis;
pub use error::{ParseError, RtiError};
pub use hsh::Hsh;
pub use ptm::{Ptm, PtmFormat};
pub use sidecar::{Encoding, Sidecar};
pub use web::WebRti;

use crate::fsutil;

/// Bytes read from the start of an RTI for its header: PTM and HSH headers (JPEG-LRGB's
/// 70 tokens, HSH's scales and biases included) are far shorter.
pub const HEADER_PREFIX_BYTES: u64 = 1 << 20;

/// What a file that is no RTI gets told.
fn not_an_rti() -> ParseError {
    ParseError::new(
        "byte 0",
        "not an RTI file: a PTM starts with 'PTM_1.x', an HSH .rti with '#HSH1.2' (Relight's \
         web format is a folder with an info.json)",
    )
}

/// An RTI of either family, held as its quantised bytes.
#[derive(Debug, Clone, PartialEq)]
pub enum Rti {
    /// A Polynomial Texture Map (`.ptm`, Malzbender et al. 2001).
    Ptm(Ptm),
    /// An RTIViewer hemispherical-harmonics file (`.rti`, `#HSH1.2`).
    Hsh(Hsh),
    /// A Relight web-format folder (`info.json` and its planes), as OpenLIME serves them.
    Web(WebRti),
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
            Err(not_an_rti())
        }
    }

    /// The header of a PTM or HSH file from its first bytes `prefix` (enough to hold the
    /// header, scales and biases), the payload's size checked against the file's length
    /// `file_len` and not read: the RTI with no coefficients, for `vitrine info`.
    pub fn header(prefix: &[u8], file_len: usize) -> Result<Self, ParseError> {
        let start = prefix.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(0);
        let head = &prefix[start..];
        if head.starts_with(b"PTM_") {
            Ptm::header(prefix, file_len).map(Rti::Ptm)
        } else if head.starts_with(b"#") {
            Hsh::header(prefix, file_len).map(Rti::Hsh)
        } else {
            Err(not_an_rti())
        }
    }

    /// The file's bytes, in the format it was parsed from (what [`Rti::parse`] reads back);
    /// `None` for a web-format RTI, which is a folder ([`web::WebRti::save`]).
    pub fn to_bytes(&self) -> Option<Vec<u8>> {
        match self {
            Rti::Ptm(p) => Some(p.to_bytes()),
            Rti::Hsh(h) => Some(h.to_bytes()),
            Rti::Web(_) => None,
        }
    }

    /// Rows `y0..y1` (from the top, clamped to the image) as an RTI of their own: a band
    /// of a large capture relit by itself (a single environment lights every pixel alike).
    pub fn rows(&self, y0: usize, y1: usize) -> Rti {
        let (w, h) = (self.width(), self.height());
        let (y0, y1) = (y0.min(h), y1.clamp(y0.min(h), h));
        self.with_pixels(w, y1 - y0, |bytes, per| bytes[y0 * w * per..y1 * w * per].to_vec())
    }

    /// This RTI's header on `width × height` pixels whose bytes `pick(bytes, per_pixel)`
    /// takes from each of its byte arrays (coefficients, colours): a band of rows, a
    /// subsampled grid. Only the picked bytes are copied.
    pub fn with_pixels(
        &self,
        width: usize,
        height: usize,
        pick: impl Fn(&[u8], usize) -> Vec<u8>,
    ) -> Rti {
        match self {
            Rti::Ptm(p) => Rti::Ptm(Ptm {
                width,
                height,
                coeffs: pick(&p.coeffs, p.coeffs_per_pixel()),
                rgb: if p.rgb.is_empty() { Vec::new() } else { pick(&p.rgb, 3) },
                ..p.clone_header()
            }),
            Rti::Hsh(hs) => Rti::Hsh(Hsh {
                width,
                height,
                data: pick(&hs.data, 3 * hs.terms),
                scale: hs.scale.clone(),
                bias: hs.bias.clone(),
                ..*hs
            }),
            Rti::Web(r) => Rti::Web(WebRti {
                width,
                height,
                data: pick(&r.data, r.planes()),
                model: r.model.clone(),
                lights: r.lights.clone(),
                color_profile: r.color_profile.clone(),
                layout: r.layout.clone(),
            }),
        }
    }

    /// Bytes of its pixels (coefficients, and colours where it has them).
    pub fn bytes(&self) -> usize {
        match self {
            Rti::Ptm(p) => p.coeffs.len() + p.rgb.len(),
            Rti::Hsh(h) => h.data.len(),
            Rti::Web(r) => r.data.len(),
        }
    }

    /// Width of the image in texels.
    pub fn width(&self) -> usize {
        match self {
            Rti::Ptm(p) => p.width,
            Rti::Hsh(h) => h.width,
            Rti::Web(r) => r.width,
        }
    }

    /// Height of the image in texels (rows, stored top-down in memory).
    pub fn height(&self) -> usize {
        match self {
            Rti::Ptm(p) => p.height,
            Rti::Hsh(h) => h.height,
            Rti::Web(r) => r.height,
        }
    }

    /// The reflectance basis its coefficients weight: PTM, HSH with the file's term count,
    /// or a web model.
    pub fn basis(&self) -> Basis {
        match self {
            Rti::Ptm(_) => Basis::Ptm,
            Rti::Hsh(h) => Basis::Hsh { terms: h.terms },
            Rti::Web(r) => Basis::Web(r.model.clone()),
        }
    }

    /// The family's name in messages: "PTM", "HSH" or "Relight web-format".
    pub fn family(&self) -> &'static str {
        match self {
            Rti::Ptm(_) => "PTM",
            Rti::Hsh(_) => "HSH",
            Rti::Web(_) => "Relight web-format",
        }
    }

    /// A short name of the file kind: "PTM_FORMAT_LRGB", "HSH 9 terms".
    pub fn kind(&self) -> String {
        match self {
            Rti::Ptm(p) => p.format.name().to_string(),
            Rti::Hsh(h) => format!("HSH {} terms", h.terms),
            Rti::Web(r) => r.kind(),
        }
    }
}

/// The width and height in texels of the RTI at `path`, from its header alone (the
/// first 16 KiB are read, not the coefficients; for Relight's web format `info.json` and
/// the planes' image headers): what the scene's checks compare with the
/// artwork's size.
pub fn dimensions(path: &Path) -> Result<(usize, usize), RtiError> {
    if photo::is_photo(path) {
        let (w, h) = image::image_dimensions(path)
            .map_err(|e| RtiError::image(path, format!("cannot read the photograph: {e}")))?;
        return Ok((w as usize, h as usize));
    }
    if web::is_web(path) {
        let s = WebRti::summary(path)?;
        return Ok((s.rti.width, s.rti.height));
    }
    let (_, _, head) = fsutil::read_prefix(path, 16 * 1024)?;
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
        return Err(not_an_rti());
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
    /// taken as sRGB-encoded, as photographs are. A plain photograph (`.jpg`, `.png`,
    /// `.tif`) is read as a flat diffuse surface ([`photo`]), linear, with no sidecar. A folder in Relight's web format (or its
    /// `info.json`) is read whole, its sidecar `vitrine.json` inside it; without one the
    /// encoding is what `info.json`'s `colorprofile` says.
    pub fn load(path: &Path) -> Result<Self, RtiError> {
        if photo::is_photo(path) {
            return photo::load(path);
        }
        if web::is_web(path) {
            let rti = WebRti::load(path)?;
            let sidecar = rti.sidecar(path)?;
            return Ok(Self { rti: Rti::Web(rti), sidecar });
        }
        let rti = match Self::stream(path)? {
            Some(rti) => rti,
            None => {
                let bytes = fsutil::read(path)?;
                Rti::parse(&bytes).map_err(|e| RtiError::parse(path, e))?
            }
        };
        let sidecar = Sidecar::load_beside(path)?.unwrap_or_default();
        Ok(Self { rti, sidecar })
    }

    /// A raw PTM or an HSH read header first and then its payload straight into place, so
    /// that loading holds the coefficients once, not the file beside them as well; `None`
    /// for what is read whole (JPEG-LRGB, whose compressed planes are small), and for what
    /// is no RTI, whose error [`Rti::parse`] gives.
    fn stream(path: &Path) -> Result<Option<Rti>, RtiError> {
        use std::io::{Seek, SeekFrom};
        let io = |e| RtiError::from(fsutil::FileError::new(path, e));
        let (mut f, meta, prefix) = fsutil::read_prefix(path, HEADER_PREFIX_BYTES)?;
        if !meta.is_file() {
            // A pipe or device has no length to check against nor a place to seek to.
            return Ok(None);
        }
        let len = usize::try_from(meta.len()).unwrap_or(usize::MAX);
        let start = prefix.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(0);
        let head = &prefix[start..];
        let parse = |e| RtiError::parse(path, e);
        if head.starts_with(b"PTM_") {
            let (ptm, offset) = Ptm::header_at(&prefix, len).map_err(parse)?;
            let Some(offset) = offset else { return Ok(None) };
            f.seek(SeekFrom::Start(offset as u64)).map_err(io)?;
            let mut src = std::io::BufReader::with_capacity(1 << 20, f);
            return Ok(Some(Rti::Ptm(ptm.read_payload(&mut src).map_err(io)?)));
        }
        if head.starts_with(b"#") {
            let (hsh, offset) = Hsh::header_at(&prefix, len).map_err(parse)?;
            f.seek(SeekFrom::Start(offset as u64)).map_err(io)?;
            let mut src = std::io::BufReader::with_capacity(1 << 20, f);
            return Ok(Some(Rti::Hsh(hsh.read_payload(&mut src).map_err(io)?)));
        }
        Ok(None)
    }

    /// Write the file and its sidecar, together or not at all
    /// ([`crate::output::Staged`]): a failure leaves neither, and any old pair as it was.
    /// A web-format RTI is written as its folder, the sidecar inside.
    pub fn save(&self, path: &Path) -> Result<(), RtiError> {
        let json = self.sidecar.to_json()?;
        match self.rti.to_bytes() {
            Some(bytes) => {
                let mut staged = crate::output::Staged::files();
                staged.add(path, &bytes)?;
                staged.add(&Sidecar::path_for(path), &json)?;
                staged.commit()?;
            }
            None => {
                let Rti::Web(w) = &self.rti else { return Ok(()) };
                w.save(path, &json)?;
            }
        }
        Ok(())
    }
}
