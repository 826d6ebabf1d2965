//! Polynomial Texture Map files (Malzbender, Gelb & Wolters 2001; HP's "PTM File Format"
//! 1.2). Reads PTM_1.1 and PTM_1.2; writes PTM_1.2.
//!
//! Conventions (all from the format):
//! - header fields are whitespace-separated ASCII tokens; width and height may share a line;
//! - six float scales and six integer biases: `a_i = (byte_i - bias_i) * scale_i`;
//! - rows are stored bottom-up; in memory Vitrine keeps them top-down;
//! - `L(u,v) = a0 u² + a1 v² + a2 uv + a3 u + a4 v + a5`, (u, v) the x, y of the unit
//!   vector toward the light (x image right, y image up, z toward the camera);
//! - RGB: three channel blocks of w·h·6 bytes; LRGB 1.2: a w·h·6 coefficient block then a
//!   w·h·3 RGB block; LRGB 1.1: 9 bytes per pixel (6 coefficients, then R, G, B);
//!   LUM: one w·h·6 block. Output of LRGB is `rgb · L / 255`.

use super::error::ParseError;
use super::header::{checked_size, require_payload, HeaderReader};
use super::ptm_jpeg;

/// Largest width or height accepted from a file header. Real PTMs are at most a few
/// ten thousand pixels wide; anything larger is a corrupt or lying header.
pub const MAX_SIDE: usize = 1 << 16;

/// Largest scale magnitude accepted from a header.
const MAX_SCALE: f32 = 1e6;

/// Largest bias magnitude accepted from a header (biases are byte levels, 0 to 255).
const MAX_BIAS: u32 = 1_000_000;

/// The version line a PTM file starts with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum PtmVersion {
    /// `PTM_1.1`: LRGB pixels interleave 6 coefficients and R, G, B (9 bytes each).
    #[serde(rename = "PTM_1.1")]
    V1_1,
    /// `PTM_1.2`: LRGB stores the coefficient block, then the RGB block.
    #[serde(rename = "PTM_1.2")]
    V1_2,
}

impl PtmVersion {
    /// The version line's text: "PTM_1.1", "PTM_1.2".
    pub fn name(self) -> &'static str {
        match self {
            Self::V1_1 => "PTM_1.1",
            Self::V1_2 => "PTM_1.2",
        }
    }
}

/// The pixel formats Vitrine reads. `JpegLrgb` is read only; it is written as `Lrgb`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum PtmFormat {
    /// `PTM_FORMAT_RGB`: one polynomial per colour channel (18 coefficient bytes a pixel).
    #[serde(rename = "PTM_FORMAT_RGB")]
    Rgb,
    /// `PTM_FORMAT_LRGB`: one luminance polynomial scaling a per-pixel RGB colour.
    #[serde(rename = "PTM_FORMAT_LRGB")]
    Lrgb,
    /// `PTM_FORMAT_LUM`: one grey polynomial, no colour.
    #[serde(rename = "PTM_FORMAT_LUM")]
    Lum,
    /// `PTM_FORMAT_JPEG_LRGB`: LRGB as nine JPEG-compressed grey planes (read only).
    #[serde(rename = "PTM_FORMAT_JPEG_LRGB")]
    JpegLrgb,
}

impl PtmFormat {
    /// The format's name as the header spells it ("PTM_FORMAT_LRGB").
    pub fn name(self) -> &'static str {
        match self {
            Self::Rgb => "PTM_FORMAT_RGB",
            Self::Lrgb => "PTM_FORMAT_LRGB",
            Self::Lum => "PTM_FORMAT_LUM",
            Self::JpegLrgb => "PTM_FORMAT_JPEG_LRGB",
        }
    }

    /// Polynomials per pixel: 3 for RGB, 1 otherwise.
    pub fn polynomials(self) -> usize {
        match self {
            Self::Rgb => 3,
            _ => 1,
        }
    }

    /// Whether pixels carry a separate unscaled RGB colour multiplied by the polynomial.
    pub fn has_rgb(self) -> bool {
        matches!(self, Self::Lrgb | Self::JpegLrgb)
    }
}

/// A PTM held as its quantised bytes, so that write → read → write is byte-identical.
#[derive(Debug, Clone, PartialEq)]
pub struct Ptm {
    /// The version the file was read as; [`Ptm::to_bytes`] always writes PTM_1.2.
    pub version: PtmVersion,
    /// The pixel format, which fixes how many polynomials a pixel has and whether it has
    /// an RGB colour.
    pub format: PtmFormat,
    /// Width in texels, at most [`MAX_SIDE`].
    pub width: usize,
    /// Height in texels, at most [`MAX_SIDE`].
    pub height: usize,
    /// Per-coefficient scale of the dequantisation `a_i = (byte_i - bias_i) * scale_i`;
    /// the bundled `gilded-icon.ptm` has scales from 0.30 to 1.09.
    pub scale: [f32; 6],
    /// Per-coefficient bias: the byte at which the coefficient is zero, on the 0..255
    /// byte scale (`gilded-icon.ptm`: 254 254 121 34 107 0).
    pub bias: [i32; 6],
    /// Coefficient bytes, rows top-down, per pixel `polynomials × 6` bytes
    /// (RGB: R a0..a5, G a0..a5, B a0..a5).
    pub coeffs: Vec<u8>,
    /// LRGB only: per-pixel R, G, B bytes, rows top-down; empty otherwise.
    pub rgb: Vec<u8>,
}

impl Ptm {
    /// Bytes of coefficients per pixel.
    pub fn coeffs_per_pixel(&self) -> usize {
        self.format.polynomials() * 6
    }

    /// The dequantised coefficients `a_i = (byte - bias_i) * scale_i` of polynomial
    /// `poly` at pixel (x, y), y counted from the top.
    pub fn coefficients(&self, x: usize, y: usize, poly: usize) -> [f32; 6] {
        let stride = self.coeffs_per_pixel();
        let base = (y * self.width + x) * stride + poly * 6;
        std::array::from_fn(|i| {
            (self.coeffs[base + i] as f32 - self.bias[i] as f32) * self.scale[i]
        })
    }

    /// Parse a PTM file's bytes.
    pub fn parse(bytes: &[u8]) -> Result<Self, ParseError> {
        Self::parse_with(bytes, None).map(|(p, _)| p)
    }

    /// The header from the file's first bytes `prefix`, the payload's size checked
    /// against the file's length `file_len` but not read (`coeffs` and `rgb` empty).
    pub fn header(prefix: &[u8], file_len: usize) -> Result<Self, ParseError> {
        Self::parse_with(prefix, Some(file_len)).map(|(p, _)| p)
    }

    /// The header alone (no coefficients): what a band of rows is built on.
    pub fn clone_header(&self) -> Self {
        Self { coeffs: Vec::new(), rgb: Vec::new(), ..*self }
    }

    /// [`Ptm::header`] and where the payload starts, for a raw (not JPEG) format: what
    /// [`Ptm::read_payload`] continues from. `None` for JPEG-LRGB.
    pub fn header_at(prefix: &[u8], file_len: usize) -> Result<(Self, Option<usize>), ParseError> {
        let (p, offset) = Self::parse_with(prefix, Some(file_len))?;
        let raw = p.format != PtmFormat::JpegLrgb;
        Ok((p, offset.filter(|_| raw)))
    }

    /// The raw payload of the PTM whose header this is (read by [`Ptm::header_at`]), from
    /// `src` positioned at its start, row by row into place (rows flipped to top-down as
    /// [`Ptm::parse`] places them), no copy of the file held.
    pub fn read_payload(mut self, src: &mut impl std::io::Read) -> std::io::Result<Self> {
        let (w, h) = (self.width, self.height);
        let polys = self.format.polynomials();
        self.coeffs = vec![0u8; w * h * polys * 6];
        self.rgb = if self.format.has_rgb() { vec![0u8; w * h * 3] } else { Vec::new() };
        if (self.format, self.version) == (PtmFormat::Lrgb, PtmVersion::V1_1) {
            let mut row = vec![0u8; w * 9];
            for fy in 0..h {
                src.read_exact(&mut row)?;
                let my = h - 1 - fy;
                for (x, px) in row.chunks_exact(9).enumerate() {
                    let p = my * w + x;
                    self.coeffs[p * 6..p * 6 + 6].copy_from_slice(&px[..6]);
                    self.rgb[p * 3..p * 3 + 3].copy_from_slice(&px[6..9]);
                }
            }
            return Ok(self);
        }
        let mut row = vec![0u8; w * 6];
        for poly in 0..polys {
            for fy in 0..h {
                let my = h - 1 - fy;
                if polys == 1 {
                    src.read_exact(&mut self.coeffs[my * w * 6..(my + 1) * w * 6])?;
                    continue;
                }
                src.read_exact(&mut row)?;
                for (x, px) in row.chunks_exact(6).enumerate() {
                    let dst = (my * w + x) * polys * 6 + poly * 6;
                    self.coeffs[dst..dst + 6].copy_from_slice(px);
                }
            }
        }
        if self.format.has_rgb() {
            for fy in 0..h {
                let my = h - 1 - fy;
                src.read_exact(&mut self.rgb[my * w * 3..(my + 1) * w * 3])?;
            }
        }
        Ok(self)
    }

    /// The PTM and, for raw formats, the offset of its payload.
    fn parse_with(
        bytes: &[u8],
        header_only: Option<usize>,
    ) -> Result<(Self, Option<usize>), ParseError> {
        let mut r = HeaderReader::new(bytes);
        let version = match r.token("version")? {
            "PTM_1.1" => PtmVersion::V1_1,
            "PTM_1.2" => PtmVersion::V1_2,
            other => {
                return Err(ParseError::new(
                    "header line 1 (version)",
                    format!("'{other}' is not a PTM version this reader knows (PTM_1.1, PTM_1.2)"),
                ))
            }
        };
        let format = match r.token("format")? {
            "PTM_FORMAT_RGB" => PtmFormat::Rgb,
            "PTM_FORMAT_LRGB" => PtmFormat::Lrgb,
            "PTM_FORMAT_LUM" => PtmFormat::Lum,
            "PTM_FORMAT_JPEG_LRGB" => PtmFormat::JpegLrgb,
            other => {
                return Err(ParseError::new(
                    format!("header line {} (format)", r.line()),
                    format!(
                        "'{other}' is not supported; Vitrine reads PTM_FORMAT_RGB, \
                         PTM_FORMAT_LRGB, PTM_FORMAT_LUM and PTM_FORMAT_JPEG_LRGB \
                         (re-export the file in one of these)"
                    ),
                ))
            }
        };
        let width = r.usize("width", MAX_SIDE)?;
        let height = r.usize("height", MAX_SIDE)?;
        if width == 0 || height == 0 {
            return Err(ParseError::new("header (size)", format!("empty image {width}x{height}")));
        }
        // Bounded so that `(byte - bias) · scale` and the polynomial stay finite in f32
        // (real files: scales 0.1 to 10, biases 0 to 255).
        let mut scale = [0.0f32; 6];
        for (i, s) in scale.iter_mut().enumerate() {
            let what = format!("scale {i}");
            *s = r.f32(&what)?;
            if s.abs() > MAX_SCALE {
                return Err(ParseError::new(
                    format!("header line {} ({what})", r.line()),
                    format!("{s} is out of range: PTM scales are at most 1e6 in magnitude"),
                ));
            }
        }
        let mut bias = [0i32; 6];
        for (i, b) in bias.iter_mut().enumerate() {
            let what = format!("bias {i}");
            *b = r.i32(&what)?;
            if b.unsigned_abs() > MAX_BIAS {
                return Err(ParseError::new(
                    format!("header line {} ({what})", r.line()),
                    format!("{b} is out of range: PTM biases are at most {MAX_BIAS} in magnitude"),
                ));
            }
        }
        let (coeffs, rgb, offset) = if format == PtmFormat::JpegLrgb {
            let planes = ptm_jpeg::decode(&mut r, bytes, width, height, header_only)?;
            (planes.coeffs, planes.rgb, None)
        } else {
            let (c, g, o) = read_raw(&mut r, bytes, version, format, width, height, header_only)?;
            (c, g, Some(o))
        };
        Ok((Self { version, format, width, height, scale, bias, coeffs, rgb }, offset))
    }

    /// The file bytes of this PTM as PTM_1.2 (JPEG_LRGB is written as LRGB).
    pub fn to_bytes(&self) -> Vec<u8> {
        let format = match self.format {
            PtmFormat::JpegLrgb => PtmFormat::Lrgb,
            f => f,
        };
        let mut out = Vec::with_capacity(self.coeffs.len() + self.rgb.len() + 128);
        let join = |v: Vec<String>| v.join(" ");
        let header = format!(
            "PTM_1.2\n{}\n{}\n{}\n{}\n{}\n",
            format.name(),
            self.width,
            self.height,
            join(self.scale.iter().map(|s| format!("{s}")).collect()),
            join(self.bias.iter().map(|b| b.to_string()).collect()),
        );
        out.extend_from_slice(header.as_bytes());
        let polys = format.polynomials();
        let (w, h) = (self.width, self.height);
        for poly in 0..polys {
            for fy in 0..h {
                let my = h - 1 - fy;
                for x in 0..w {
                    let src = (my * w + x) * polys * 6 + poly * 6;
                    out.extend_from_slice(&self.coeffs[src..src + 6]);
                }
            }
        }
        if format.has_rgb() {
            for fy in 0..h {
                let my = h - 1 - fy;
                out.extend_from_slice(&self.rgb[my * w * 3..(my + 1) * w * 3]);
            }
        }
        out
    }
}

/// The raw (uncompressed) payload after the header: coefficient blocks and, for LRGB, the
/// colour block (1.2) or 9 interleaved bytes per pixel (1.1); rows flipped to top-down.
fn read_raw(
    r: &mut HeaderReader,
    bytes: &[u8],
    version: PtmVersion,
    format: PtmFormat,
    width: usize,
    height: usize,
    header_only: Option<usize>,
) -> Result<(Vec<u8>, Vec<u8>, usize), ParseError> {
    let pixels = checked_size(width, height, 1)?;
    let offset = r.end_of_header_line();
    let polys = format.polynomials();
    let coeff_bytes = checked_size(width, height, polys * 6)?;
    let rgb_bytes = if format.has_rgb() { pixels * 3 } else { 0 };
    require_payload(
        header_only.unwrap_or(bytes.len()),
        offset,
        coeff_bytes + rgb_bytes,
        &format!("a {width}x{height} {}", format.name()),
    )?;
    if header_only.is_some() {
        return Ok((Vec::new(), Vec::new(), offset));
    }
    let payload = &bytes[offset..offset + coeff_bytes + rgb_bytes];
    let mut coeffs = vec![0u8; coeff_bytes];
    let mut rgb = vec![0u8; rgb_bytes];
    // File row `fy` (bottom-up) is memory row `height - 1 - fy`.
    match (format, version) {
        (PtmFormat::Lrgb, PtmVersion::V1_1) => {
            for fy in 0..height {
                let my = height - 1 - fy;
                for x in 0..width {
                    let src = &payload[(fy * width + x) * 9..][..9];
                    let p = my * width + x;
                    coeffs[p * 6..p * 6 + 6].copy_from_slice(&src[..6]);
                    rgb[p * 3..p * 3 + 3].copy_from_slice(&src[6..9]);
                }
            }
        }
        _ => {
            for poly in 0..polys {
                let block = &payload[poly * pixels * 6..(poly + 1) * pixels * 6];
                for fy in 0..height {
                    let my = height - 1 - fy;
                    for x in 0..width {
                        let src = &block[(fy * width + x) * 6..][..6];
                        let dst = (my * width + x) * polys * 6 + poly * 6;
                        coeffs[dst..dst + 6].copy_from_slice(src);
                    }
                }
            }
            if format.has_rgb() {
                let block = &payload[coeff_bytes..];
                for fy in 0..height {
                    let my = height - 1 - fy;
                    rgb[my * width * 3..(my + 1) * width * 3]
                        .copy_from_slice(&block[fy * width * 3..(fy + 1) * width * 3]);
                }
            }
        }
    }
    Ok((coeffs, rgb, offset))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(fmt: &str, w: usize, h: usize) -> Vec<u8> {
        format!("PTM_1.2\n{fmt}\n{w} {h}  \n1 1 1 1 1 1 \n0 0 0 0 0 0 \n").into_bytes()
    }

    #[test]
    fn lrgb_rows_are_flipped_and_blocks_split() {
        let mut bytes = header("PTM_FORMAT_LRGB", 1, 2);
        // Coefficient block: bottom row first.
        bytes.extend_from_slice(&[1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2]);
        bytes.extend_from_slice(&[10, 11, 12, 20, 21, 22]);
        let ptm = Ptm::parse(&bytes).unwrap();
        assert_eq!(ptm.coeffs, vec![2, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1, 1]);
        assert_eq!(ptm.rgb, vec![20, 21, 22, 10, 11, 12]);
        let written = ptm.to_bytes();
        assert_eq!(Ptm::parse(&written).unwrap(), ptm);
    }

    #[test]
    fn v1_1_lrgb_interleaves_nine_bytes() {
        let mut bytes = header("PTM_FORMAT_LRGB", 1, 1);
        bytes[6] = b'1';
        bytes.extend_from_slice(&[1, 2, 3, 4, 5, 6, 7, 8, 9]);
        let ptm = Ptm::parse(&bytes).unwrap();
        assert_eq!(ptm.version, PtmVersion::V1_1);
        assert_eq!(ptm.coeffs, vec![1, 2, 3, 4, 5, 6]);
        assert_eq!(ptm.rgb, vec![7, 8, 9]);
    }

    #[test]
    fn rgb_channel_blocks() {
        let mut bytes = header("PTM_FORMAT_RGB", 1, 1);
        bytes.extend((0..18).map(|i| i as u8));
        let ptm = Ptm::parse(&bytes).unwrap();
        assert_eq!(ptm.coeffs, (0..18).collect::<Vec<u8>>());
        assert_eq!(ptm.coefficients(0, 0, 2)[0], 12.0);
    }

    #[test]
    fn lying_headers_are_refused_without_allocating() {
        let huge = header("PTM_FORMAT_LRGB", 100_000, 100_000);
        assert!(Ptm::parse(&huge).unwrap_err().problem.contains("out of range"));
        let mut short = header("PTM_FORMAT_LRGB", 60_000, 60_000);
        short.extend_from_slice(&[0; 100]);
        assert!(Ptm::parse(&short).unwrap_err().problem.contains("truncated"));
        let nan = b"PTM_1.2\nPTM_FORMAT_LUM\n1 1\nNaN 1 1 1 1 1\n0 0 0 0 0 0\n".to_vec();
        assert!(Ptm::parse(&nan).unwrap_err().place.contains("scale 0"));
        let unknown = b"PTM_1.2\nPTM_FORMAT_PTM_LUT\n1 1\n".to_vec();
        assert!(Ptm::parse(&unknown).unwrap_err().problem.contains("not supported"));
        let version = b"PTM_9.9\n".to_vec();
        assert!(Ptm::parse(&version).unwrap_err().problem.contains("version"));
    }

    /// Scales and biases whose products overflow f32 (3e38 · 255 is infinite) are refused,
    /// naming the field.
    #[test]
    fn overflowing_scales_and_biases_are_refused() {
        let mut big = b"PTM_1.2\nPTM_FORMAT_LUM\n1 1\n1 3e38 1 1 1 1\n0 0 0 0 0 0\n".to_vec();
        big.extend_from_slice(&[255; 6]);
        let e = Ptm::parse(&big).unwrap_err();
        assert_eq!(e.place, "header line 4 (scale 1)", "{e}");
        assert!(e.problem.contains("1e6"), "{e}");
        let mut bias =
            b"PTM_1.2\nPTM_FORMAT_LUM\n1 1\n1 1 1 1 1 1\n0 0 0 0 0 2000000000\n".to_vec();
        bias.extend_from_slice(&[255; 6]);
        let e = Ptm::parse(&bias).unwrap_err();
        assert_eq!(e.place, "header line 5 (bias 5)", "{e}");
    }
}
