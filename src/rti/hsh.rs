//! Hemispherical-harmonics RTI files (`.rti`, type 3) as written by RTIBuilder and read by
//! RTIViewer.
//!
//! Layout: `#` comment lines (the first `#HSH1.2`), the type (`3`), `width height 3`,
//! `terms basis_type element_size`, then raw little-endian float32 `scale[terms]` and
//! `bias[terms]`, then the payload: rows top-down, per pixel R terms, G terms, B terms,
//! one byte each. `value_k = byte / 255 · scale_k + bias_k`; the pixel is
//! `255 · Σ value_k · H_k` clamped to 0..255 (see [`super::basis`] for H_k).

use super::error::ParseError;
use super::header::{checked_size, require_payload, HeaderReader};
use super::ptm::MAX_SIDE;

/// RTI type of hemispherical harmonics in RTIBuilder's numbering.
pub const RTI_TYPE_HSH: usize = 3;

/// The basis type RTIBuilder and Relight write for HSH, the only one Vitrine reads (the
/// field names the basis the coefficients are in; another value is another basis).
pub const BASIS_TYPE_HSH: u32 = 2;

/// An HSH `.rti` held as its quantised bytes, so that write → read → write is
/// byte-identical.
#[derive(Debug, Clone, PartialEq)]
pub struct Hsh {
    /// Width in texels, at most [`MAX_SIDE`].
    pub width: usize,
    /// Height in texels, at most [`MAX_SIDE`].
    pub height: usize,
    /// 4, 9 or 16.
    pub terms: usize,
    /// The basis-type field of the header: [`BASIS_TYPE_HSH`] (RTIBuilder writes 2).
    pub basis_type: u32,
    /// Per-term scale of `value_k = byte / 255 · scale_k + bias_k` (`terms` entries):
    /// the span hi − lo of term k's values on the file's 0..1 scale.
    pub scale: Vec<f32>,
    /// Per-term offset (`terms` entries): the lowest value lo of term k, 0..1 scale.
    pub bias: Vec<f32>,
    /// Rows top-down; per pixel `3 × terms` bytes (R terms, G terms, B terms).
    pub data: Vec<u8>,
}

impl Hsh {
    /// The dequantised coefficient `byte / 255 · scale_k + bias_k` of channel `ch` at (x, y).
    pub fn coefficient(&self, x: usize, y: usize, ch: usize, k: usize) -> f32 {
        let byte = self.data[(y * self.width + x) * 3 * self.terms + ch * self.terms + k];
        byte as f32 / 255.0 * self.scale[k] + self.bias[k]
    }

    /// Parse an HSH `.rti` file's bytes, checking the header's sizes against the payload.
    pub fn parse(bytes: &[u8]) -> Result<Self, ParseError> {
        Self::parse_with(bytes, None).map(|(h, _)| h)
    }

    /// The header, scales and biases from the file's first bytes `prefix`, its size
    /// checked against the file's length `file_len`, no payload read (`data` empty).
    pub fn header(prefix: &[u8], file_len: usize) -> Result<Self, ParseError> {
        Self::parse_with(prefix, Some(file_len)).map(|(h, _)| h)
    }

    /// [`Hsh::header`] and where the coefficients start: what [`Hsh::read_payload`]
    /// continues from.
    pub fn header_at(prefix: &[u8], file_len: usize) -> Result<(Self, usize), ParseError> {
        Self::parse_with(prefix, Some(file_len))
    }

    /// The coefficients of the HSH whose header this is, from `src` positioned at their
    /// start, read straight into place.
    pub fn read_payload(mut self, src: &mut impl std::io::Read) -> std::io::Result<Self> {
        self.data = vec![0u8; self.width * self.height * 3 * self.terms];
        src.read_exact(&mut self.data)?;
        Ok(self)
    }

    /// The HSH and where its coefficients start.
    fn parse_with(bytes: &[u8], header_only: Option<usize>) -> Result<(Self, usize), ParseError> {
        let mut r = HeaderReader::new(bytes);
        let mut saw_magic = false;
        while r.peek_nonspace() == Some(b'#') {
            let line = r.rest_of_line();
            if !saw_magic && line.starts_with(b"#HSH") {
                saw_magic = true;
            }
        }
        if !saw_magic {
            return Err(ParseError::new(
                "header line 1",
                "not an HSH .rti file: expected a first comment line '#HSH1.2'",
            ));
        }
        let kind = r.usize("RTI type", 1000)?;
        if kind != RTI_TYPE_HSH {
            return Err(ParseError::new(
                format!("header line {} (RTI type)", r.line()),
                format!(
                    "type {kind} is not supported; Vitrine reads type 3 \
                     (hemispherical harmonics)"
                ),
            ));
        }
        let width = r.usize("width", MAX_SIDE)?;
        let height = r.usize("height", MAX_SIDE)?;
        let channels = r.usize("channels", 1000)?;
        if width == 0 || height == 0 {
            return Err(ParseError::new("header (size)", format!("empty image {width}x{height}")));
        }
        if channels != 3 {
            return Err(ParseError::new(
                format!("header line {} (channels)", r.line()),
                format!("{channels} colour channels; Vitrine reads RGB (3)"),
            ));
        }
        let terms = r.usize("terms", 1000)?;
        if !matches!(terms, 4 | 9 | 16) {
            return Err(ParseError::new(
                format!("header line {} (terms)", r.line()),
                format!("{terms} terms; HSH files have 4, 9 or 16"),
            ));
        }
        let basis_type = r.usize("basis type", u32::MAX as usize)? as u32;
        if basis_type != BASIS_TYPE_HSH {
            return Err(ParseError::new(
                format!("header line {} (basis type)", r.line()),
                format!(
                    "basis type {basis_type} is not supported; Vitrine reads HSH files of basis \
                     type {BASIS_TYPE_HSH} (as RTIBuilder and Relight write them): re-export the \
                     file as HSH"
                ),
            ));
        }
        let element_size = r.usize("element size", 1000)?;
        if element_size != 1 {
            return Err(ParseError::new(
                format!("header line {} (element size)", r.line()),
                format!("element size {element_size}; Vitrine reads 1-byte coefficients"),
            ));
        }
        let offset = r.end_of_header_line();
        let data_len = checked_size(width, height, 3 * terms)?;
        let what = format!("a {width}x{height} HSH");
        require_payload(header_only.unwrap_or(bytes.len()), offset, 8 * terms + data_len, &what)?;
        require_payload(bytes.len(), offset, 8 * terms, "its scales and biases")?;
        let floats = |start: usize, what: &str| -> Result<Vec<f32>, ParseError> {
            (0..terms)
                .map(|k| {
                    let at = start + 4 * k;
                    let mut le = [0u8; 4];
                    le.copy_from_slice(&bytes[at..at + 4]);
                    let v = f32::from_le_bytes(le);
                    // Bounded so that coefficients times the basis stay finite in f32
                    // (real files: values of a few units on the 0..1 scale).
                    if v.is_finite() && v.abs() <= 1e6 {
                        Ok(v)
                    } else {
                        Err(ParseError::new(
                            format!("byte {at} ({what} {k})"),
                            format!("{v} is not a finite number within ±1e6 (corrupt file)"),
                        ))
                    }
                })
                .collect()
        };
        let scale = floats(offset, "scale")?;
        let bias = floats(offset + 4 * terms, "bias")?;
        let start = offset + 8 * terms;
        let data = if header_only.is_some() {
            Vec::new()
        } else {
            bytes[start..start + data_len].to_vec()
        };
        Ok((Self { width, height, terms, basis_type, scale, bias, data }, start))
    }

    /// The file bytes: a `#HSH1.2` header, element size 1, then scale, bias and payload.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.data.len() + 64 + 8 * self.terms);
        out.extend_from_slice(
            format!(
                "#HSH1.2\n{RTI_TYPE_HSH}\n{} {} 3\n{} {} 1\n",
                self.width, self.height, self.terms, self.basis_type
            )
            .as_bytes(),
        );
        for v in self.scale.iter().chain(&self.bias) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.data);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(terms: usize, w: usize, h: usize, payload: usize) -> Vec<u8> {
        let mut b = format!("#HSH1.2\n# made by hand\n3\n{w} {h} 3\n{terms} 2 1\n").into_bytes();
        for k in 0..terms {
            b.extend_from_slice(&(1.0f32 + k as f32).to_le_bytes());
        }
        for _ in 0..terms {
            b.extend_from_slice(&0.5f32.to_le_bytes());
        }
        b.extend((0..payload).map(|i| i as u8));
        b
    }

    #[test]
    fn parses_and_round_trips() {
        for terms in [4, 9, 16] {
            let bytes = file(terms, 2, 3, 2 * 3 * 3 * terms);
            let hsh = Hsh::parse(&bytes).unwrap();
            assert_eq!((hsh.width, hsh.height, hsh.terms), (2, 3, terms));
            let again = hsh.to_bytes();
            assert_eq!(Hsh::parse(&again).unwrap(), hsh);
            assert_eq!(Hsh::parse(&again).unwrap().to_bytes(), again);
            // pixel (1, 0), channel G, term 1: byte index (1*3*terms + terms + 1)
            let byte = (3 * terms + terms + 1) as f32;
            assert!((hsh.coefficient(1, 0, 1, 1) - (byte / 255.0 * 2.0 + 0.5)).abs() < 1e-6);
        }
    }

    #[test]
    fn refuses_bad_headers() {
        assert!(Hsh::parse(&file(9, 2, 2, 10)).unwrap_err().problem.contains("truncated"));
        assert!(Hsh::parse(&file(5, 2, 2, 1000)).unwrap_err().problem.contains("terms"));
        assert!(Hsh::parse(b"3\n1 1 3\n9 2 1\n").unwrap_err().problem.contains("#HSH1.2"));
        let mut nan = file(4, 1, 1, 12);
        let at = nan.len() - 12 - 32;
        nan[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(Hsh::parse(&nan).unwrap_err().problem.contains("finite"));
        assert!(Hsh::parse(b"#HSH1.2\n2\n1 1 3\n9 2 1\n").unwrap_err().problem.contains("type 2"));
        let mut other = file(4, 1, 1, 12);
        let at = other.windows(5).position(|w| w == b"4 2 1").unwrap();
        other[at + 2] = b'9';
        let e = Hsh::parse(&other).unwrap_err();
        assert_eq!(e.place, "header line 5 (basis type)");
        // A scale that overflows f32 once multiplied (3e38 · 255 / 255 · basis) is refused.
        let mut big = file(4, 1, 1, 12);
        let at = big.len() - 12 - 32;
        big[at..at + 4].copy_from_slice(&3e38f32.to_le_bytes());
        assert!(Hsh::parse(&big).unwrap_err().problem.contains("1e6"));
        assert!(e.problem.contains("basis type 9"), "{e}");
    }
}
