//! PTM_FORMAT_JPEG_LRGB (read only): nine grayscale JPEG planes (a0..a5, R, G, B).
//!
//! After the six biases the header holds: the JPEG quality (1 token), then 9 tokens each of
//! transforms, motion vectors x, motion vectors y, decode order, reference planes (−1 =
//! none), compressed sizes and side-information sizes. The payload is, for each plane k in
//! file order, `compressed_size[k]` bytes of JPEG then `side_size[k]` bytes of side
//! information. Planes are rebuilt in `order`: a plane with a reference is a delta,
//! `P = (P + ref' − 128) mod 256` with `ref' = 255 − ref` when `transform & 1`; then each
//! 5-byte side record (big-endian u32 pixel index in the plane's raster order, new value)
//! overwrites one pixel. JPEG rows run bottom-up like the raw format. Motion compensation
//! (transform 2, non-zero motion vectors) is in the format but no known writer or reader
//! implements it; such files are refused. Sources: HP's PTM format 1.2; RTIViewer
//! `JPEGLRGBPtm::load`; Perathoner's ptmlib `ptm_read_compressed_blocks`.

use std::io::Cursor;

use image::ImageDecoder;

use super::error::ParseError;
use super::header::{require_payload, HeaderReader};

const PLANES: usize = 9;

/// A JPEG stream this small cannot hold more than this many pixels per byte; larger
/// claims are a lying header, refused before decoding allocates.
const MAX_PIXELS_PER_JPEG_BYTE: usize = 4096;

pub struct Planes {
    /// Per pixel a0..a5, rows top-down.
    pub coeffs: Vec<u8>,
    /// Per pixel R, G, B, rows top-down.
    pub rgb: Vec<u8>,
}

fn nine(r: &mut HeaderReader, what: &str) -> Result<[i64; PLANES], ParseError> {
    let mut out = [0i64; PLANES];
    for (k, v) in out.iter_mut().enumerate() {
        let name = format!("{what} {k}");
        let token = r.token(&name)?;
        *v = token.parse().map_err(|_| {
            ParseError::new(
                format!("header line {} ({name})", r.line()),
                format!("'{token}' is not an integer"),
            )
        })?;
    }
    Ok(out)
}

/// Read the JPEG_LRGB fields after the biases and decode the planes.
pub fn decode(
    r: &mut HeaderReader,
    bytes: &[u8],
    width: usize,
    height: usize,
    header_only: Option<usize>,
) -> Result<Planes, ParseError> {
    let _quality = r.i32("JPEG quality")?;
    let transforms = nine(r, "transform")?;
    let motion_x = nine(r, "motion vector x")?;
    let motion_y = nine(r, "motion vector y")?;
    let order = nine(r, "order")?;
    let reference = nine(r, "reference plane")?;
    let sizes = nine(r, "compressed size")?;
    let side_sizes = nine(r, "side information size")?;
    let offset = r.end_of_header_line();

    if transforms.iter().any(|&t| t & !1 != 0) || motion_x.iter().chain(&motion_y).any(|&m| m != 0)
    {
        return Err(ParseError::new(
            "header (transforms, motion vectors)",
            "motion-compensated JPEG planes are not supported (no known PTM writer makes \
             them); re-export as PTM_FORMAT_LRGB",
        ));
    }
    let mut seen = [false; PLANES];
    for (k, &o) in order.iter().enumerate() {
        if !(0..PLANES as i64).contains(&o) || std::mem::replace(&mut seen[o as usize], true) {
            return Err(ParseError::new(
                format!("header (order {k})"),
                "the decode order must be a permutation of 0..8",
            ));
        }
    }
    for (k, &s) in sizes.iter().chain(&side_sizes).enumerate() {
        if s < 0 {
            return Err(ParseError::new(
                format!("header (size {})", k % PLANES),
                format!("negative size {s}"),
            ));
        }
    }
    let total: usize = sizes.iter().chain(&side_sizes).map(|&s| s as usize).sum();
    require_payload(header_only.unwrap_or(bytes.len()), offset, total, "the JPEG planes")?;
    if header_only.is_some() {
        return Ok(Planes { coeffs: Vec::new(), rgb: Vec::new() });
    }
    let pixels = width * height;

    // Decode every plane in file order.
    let mut planes: Vec<Vec<u8>> = Vec::with_capacity(PLANES);
    let mut sides: Vec<&[u8]> = Vec::with_capacity(PLANES);
    let mut at = offset;
    for k in 0..PLANES {
        let size = sizes[k] as usize;
        let stream = &bytes[at..at + size];
        at += size;
        let side = side_sizes[k] as usize;
        sides.push(&bytes[at..at + side]);
        at += side;
        let place = || format!("JPEG plane {k} (byte {})", at - size - side);
        if pixels > size.saturating_mul(MAX_PIXELS_PER_JPEG_BYTE) {
            return Err(ParseError::new(
                place(),
                format!("{size} bytes cannot hold a {width}x{height} plane (truncated file?)"),
            ));
        }
        let decoder = image::codecs::jpeg::JpegDecoder::new(Cursor::new(stream))
            .map_err(|e| ParseError::new(place(), format!("not a readable JPEG: {e}")))?;
        let (jw, jh) = decoder.dimensions();
        if (jw as usize, jh as usize) != (width, height) {
            return Err(ParseError::new(
                place(),
                format!("the JPEG is {jw}x{jh} but the header says {width}x{height}"),
            ));
        }
        if decoder.color_type() != image::ColorType::L8 {
            return Err(ParseError::new(
                place(),
                format!("expected a grayscale JPEG, found {:?}", decoder.color_type()),
            ));
        }
        let mut plane = vec![0u8; pixels];
        decoder
            .read_image(&mut plane)
            .map_err(|e| ParseError::new(place(), format!("JPEG data is corrupt: {e}")))?;
        planes.push(plane);
    }

    // Rebuild predicted planes in decode order, then apply side information.
    for step in 0..PLANES as i64 {
        let Some(k) = order.iter().position(|&o| o == step) else {
            continue;
        };
        let r = reference[k];
        if r >= 0 {
            let r = r as usize;
            if r >= PLANES || r == k || order[r] >= order[k] {
                return Err(ParseError::new(
                    format!("header (reference plane {k})"),
                    format!("plane {k} refers to plane {r}, which is not decoded before it"),
                ));
            }
            let invert = transforms[k] & 1 == 1;
            let (reference_plane, target) = if r < k {
                let (lo, hi) = planes.split_at_mut(k);
                (&lo[r], &mut hi[0])
            } else {
                let (lo, hi) = planes.split_at_mut(r);
                (&hi[0], &mut lo[k])
            };
            for (t, &rv) in target.iter_mut().zip(reference_plane.iter()) {
                let rv = if invert { 255 - rv } else { rv };
                *t = t.wrapping_add(rv).wrapping_sub(128);
            }
        }
        let side = sides[k];
        if !side.len().is_multiple_of(5) {
            return Err(ParseError::new(
                format!("side information of plane {k}"),
                format!("{} bytes is not a whole number of 5-byte records", side.len()),
            ));
        }
        for rec in side.chunks_exact(5) {
            let idx = u32::from_be_bytes([rec[0], rec[1], rec[2], rec[3]]) as usize;
            let Some(p) = planes[k].get_mut(idx) else {
                return Err(ParseError::new(
                    format!("side information of plane {k}"),
                    format!("pixel index {idx} is outside the {width}x{height} image"),
                ));
            };
            *p = rec[4];
        }
    }

    // Interleave, flipping rows (JPEG row 0 is the bottom of the image).
    let mut coeffs = vec![0u8; pixels * 6];
    let mut rgb = vec![0u8; pixels * 3];
    for jy in 0..height {
        let my = height - 1 - jy;
        for x in 0..width {
            let src = jy * width + x;
            let dst = my * width + x;
            for i in 0..6 {
                coeffs[dst * 6 + i] = planes[i][src];
            }
            for c in 0..3 {
                rgb[dst * 3 + c] = planes[6 + c][src];
            }
        }
    }
    Ok(Planes { coeffs, rgb })
}
