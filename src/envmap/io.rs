//! Reading and writing lat-long maps as Radiance `.hdr` (RGBE) and OpenEXR (32-bit float).
//!
//! Both carry the map's [`MapMeta`] in their headers: `.hdr` as `VITRINE_ARTWORK_NORMAL=x y z`
//! and `VITRINE_CAPTURE_WIDTH_DEG=w` lines, EXR as the attributes `vitrineArtworkNormal`
//! (v3f) and `vitrineCaptureWidthDeg` (float). Radiance's `EXPOSURE` is honoured on read
//! (values are divided by it).

use std::io::Cursor;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};

use super::latlong::{LatLong, MapMeta};
use crate::fsutil::{self, FileError};

/// The largest side accepted from a file (a 32k × 16k map is 6 GiB of f32).
pub const MAX_SIDE: usize = 32_768;

/// The largest radiance accepted in a texel. The sun's disc is about 1.6e9 cd/m²; values
/// far above it (an RGBE exponent of 255 decodes to 1.7e38, next to `f32::MAX`) overflow to
/// infinity as soon as they are weighted, summed or written.
pub const MAX_RADIANCE: f32 = 1e30;

/// Why a map could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum MapIoError {
    /// The file could not be read or written (missing, unreadable, too large, disk full).
    #[error(transparent)]
    File(#[from] FileError),
    /// The bytes are not a map Vitrine accepts: unknown extension, a bad header, a size
    /// over [`MAX_SIDE`], not 2:1, a negative or non-finite value. For example
    /// `probe.hdr: not a Radiance RGBE file (…): convert it to .hdr or .exr`.
    #[error("{}: {problem}", path.display())]
    Format {
        /// The map file.
        path: PathBuf,
        /// What is wrong and how to fix it.
        problem: String,
    },
}

fn format_err(path: &Path, problem: impl Into<String>) -> MapIoError {
    MapIoError::Format { path: path.to_path_buf(), problem: problem.into() }
}

/// Which file type a path names, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapFormat {
    /// Radiance RGBE: `.hdr`, `.pic` or `.rgbe`.
    Hdr,
    /// OpenEXR, 32-bit float: `.exr`.
    Exr,
}

impl MapFormat {
    /// The format named by `path`'s extension (any case), or `None` for any other.
    pub fn of(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "hdr" | "pic" | "rgbe" => Some(Self::Hdr),
            "exr" => Some(Self::Exr),
            _ => None,
        }
    }
}

/// Read a lat-long map (`.hdr` or `.exr`), checking that it is twice as wide as high and
/// that every value is finite, non-negative and at most [`MAX_RADIANCE`].
pub fn read_map(path: &Path) -> Result<LatLong, MapIoError> {
    if MapFormat::of(path).is_none() {
        return Err(format_err(path, "unknown map type: give a Radiance .hdr or an OpenEXR .exr"));
    }
    decode_map(path, &fsutil::read(path)?)
}

/// [`read_map`] on the bytes of a file; `path` gives the type (by extension) and names the
/// file in errors.
pub fn decode_map(path: &Path, bytes: &[u8]) -> Result<LatLong, MapIoError> {
    let map = match MapFormat::of(path) {
        Some(MapFormat::Hdr) => read_hdr(path, bytes)?,
        Some(MapFormat::Exr) => read_exr(path, bytes)?,
        None => {
            return Err(format_err(
                path,
                "unknown map type: give a Radiance .hdr or an OpenEXR .exr",
            ))
        }
    };
    if map.width() != 2 * map.height() {
        return Err(format_err(
            path,
            format!(
                "{}x{} is not a lat-long map: its width must be twice its height (e.g. 512x256)",
                map.width(),
                map.height()
            ),
        ));
    }
    let bad =
        |t: &Vec3| !(t.is_finite() && t.min_element() >= 0.0 && t.max_element() <= MAX_RADIANCE);
    if let Some(k) = map.texels().iter().position(bad) {
        let (i, j) = (k % map.width(), k / map.width());
        return Err(format_err(
            path,
            format!(
                "texel ({i}, {j}) (column, row from the top) is {}: radiance must be finite, \
                 non-negative and at most {MAX_RADIANCE:e} (larger values overflow f32 when \
                 summed); repair the map",
                map.texels()[k]
            ),
        ));
    }
    Ok(map)
}

fn check_size(
    path: &Path,
    w: usize,
    h: usize,
    file_len: u64,
    min_bytes_per_px: f64,
) -> Result<(), MapIoError> {
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
        return Err(format_err(path, format!("size {w}x{h}: each side must be 1..{MAX_SIDE}")));
    }
    if (w * h) as f64 * min_bytes_per_px > file_len as f64 {
        return Err(format_err(
            path,
            format!("header says {w}x{h} but the file has only {file_len} bytes: it is truncated"),
        ));
    }
    Ok(())
}

fn read_hdr(path: &Path, bytes: &[u8]) -> Result<LatLong, MapIoError> {
    use image::codecs::hdr::HdrDecoder;
    use image::ImageDecoder;
    let len = bytes.len() as u64;
    // Strict first (it checks the `#?RADIANCE` signature and every header line); files
    // from older writers (`#?RGBE`, `#?AUTOPANO`) are read leniently.
    let decoder = match HdrDecoder::new(Cursor::new(bytes)) {
        Ok(d) => d,
        Err(_) if bytes.starts_with(b"#?") => HdrDecoder::new_nonstrict(Cursor::new(bytes))
            .map_err(|e| format_err(path, format!("not a readable Radiance RGBE file: {e}")))?,
        Err(e) => return Err(format_err(path, format!("not a readable Radiance RGBE file: {e}"))),
    };
    let meta = decoder.metadata();
    let (w, h) = (meta.width as usize, meta.height as usize);
    // Run-length encoding packs a flat scanline channel into 2 bytes per 128 pixels.
    check_size(path, w, h, len, 4.0 / 64.0)?;
    let mut pixels = vec![0u8; w * h * 12];
    decoder.read_image(&mut pixels).map_err(|e| format_err(path, format!("pixel data: {e}")))?;
    let exposure = meta.exposure.filter(|e| e.is_finite() && *e > 0.0).unwrap_or(1.0);
    let texels = pixels
        .chunks_exact(12)
        .map(|c| {
            let f = |k: usize| f32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
            // The decoder writes native-endian f32; every supported target is little-endian.
            Vec3::new(f(0), f(4), f(8)) / exposure
        })
        .collect();
    let mut map = LatLong::from_texels(w, h, texels);
    for (key, value) in &meta.custom_attributes {
        match key.as_str() {
            "VITRINE_ARTWORK_NORMAL" => map.meta.artwork_normal = parse_vec3(value),
            "VITRINE_CAPTURE_WIDTH_DEG" => {
                map.meta.capture_width_rad = value
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v > 0.0)
                    .map(f64::to_radians)
            }
            _ => {}
        }
    }
    Ok(map)
}

fn parse_vec3(s: &str) -> Option<DVec3> {
    let v: Vec<f64> = s.split_whitespace().map(|t| t.parse().ok()).collect::<Option<_>>()?;
    match v[..] {
        [x, y, z] => DVec3::new(x, y, z).try_normalize(),
        _ => None,
    }
}

fn read_exr(path: &Path, bytes: &[u8]) -> Result<LatLong, MapIoError> {
    use exr::prelude::*;
    let len = bytes.len() as u64;
    // Check the header's size before the reader allocates the pixels.
    let header = MetaData::read_from_buffered(Cursor::new(bytes), false)
        .map_err(|e| format_err(path, format!("not a readable OpenEXR file: {e}")))?;
    let size = header.headers.first().map(|h| h.layer_size).unwrap_or(Vec2(0, 0));
    // Compressed EXR can be small; 1/64 byte per pixel is beyond any codec on real data.
    check_size(path, size.width(), size.height(), len, 1.0 / 64.0)?;
    let image = read_first_rgba_layer_from_file(
        path,
        |resolution, _| {
            (resolution.width(), vec![Vec3::ZERO; resolution.width() * resolution.height()])
        },
        |(w, px), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = Vec3::new(r, g, b)
        },
    )
    .map_err(|e| format_err(path, format!("needs an RGB(A) layer of floats: {e}")))?;
    let layer = &image.layer_data;
    let (w, h) = (layer.size.width(), layer.size.height());
    let mut meta = MapMeta::default();
    for (key, value) in &layer.attributes.other {
        match (key.to_string().as_str(), value) {
            ("vitrineArtworkNormal", AttributeValue::FloatVec3((x, y, z))) => {
                meta.artwork_normal = DVec3::new(*x as f64, *y as f64, *z as f64).try_normalize()
            }
            ("vitrineCaptureWidthDeg", AttributeValue::F32(v)) if v.is_finite() && *v > 0.0 => {
                meta.capture_width_rad = Some((*v as f64).to_radians())
            }
            _ => {}
        }
    }
    let mut map = LatLong::from_texels(w, h, image.layer_data.channel_data.pixels.1);
    map.meta = meta;
    Ok(map)
}

/// Write a map as `.hdr` or `.exr` by the path's extension, atomically.
pub fn write_map(path: &Path, map: &LatLong) -> Result<(), MapIoError> {
    let bytes = match MapFormat::of(path) {
        Some(MapFormat::Hdr) => hdr_bytes(map),
        Some(MapFormat::Exr) => exr_bytes(map).map_err(|e| format_err(path, e))?,
        None => {
            return Err(format_err(path, "write the map as .hdr (Radiance RGBE) or .exr (OpenEXR)"))
        }
    };
    fsutil::write_atomic(path, &bytes)?;
    Ok(())
}

/// Radiance RGBE, flat (uncompressed) scanlines, which every reader accepts.
pub fn hdr_bytes(map: &LatLong) -> Vec<u8> {
    let mut out = Vec::with_capacity(map.texels().len() * 4 + 256);
    out.extend_from_slice(b"#?RADIANCE\n# Written by vitrine: lat-long, top row +Y, centre -Z\n");
    out.extend_from_slice(b"FORMAT=32-bit_rle_rgbe\n");
    if let Some(n) = map.meta.artwork_normal {
        out.extend_from_slice(
            format!("VITRINE_ARTWORK_NORMAL={} {} {}\n", n.x, n.y, n.z).as_bytes(),
        );
    }
    if let Some(w) = map.meta.capture_width_rad {
        let deg = crate::units::degrees(w);
        out.extend_from_slice(format!("VITRINE_CAPTURE_WIDTH_DEG={deg}\n").as_bytes());
    }
    out.extend_from_slice(format!("\n-Y {} +X {}\n", map.height(), map.width()).as_bytes());
    for t in map.texels() {
        out.extend_from_slice(&to_rgbe(*t));
    }
    out
}

/// Ward's RGBE: a shared exponent for the largest channel, 8-bit mantissas.
fn to_rgbe(c: Vec3) -> [u8; 4] {
    let m = c.max_element();
    if m.is_nan() || m < 1e-32 {
        return [0; 4];
    }
    // Round to nearest (readers decode `c · 2^(e − 136)`); a mantissa rounding up to 256
    // moves to the next exponent.
    let (_, mut e) = frexp(m);
    let mut scale = 256.0 / 2f32.powi(e);
    if (m * scale).round() > 255.0 {
        e += 1;
        scale *= 0.5;
    }
    let q = |v: f32| (v.max(0.0) * scale).round().min(255.0) as u8;
    [q(c.x), q(c.y), q(c.z), (e + 128).clamp(0, 255) as u8]
}

/// `x = f · 2^e` with `f ∈ [0.5, 1)`.
fn frexp(x: f32) -> (f32, i32) {
    let e = x.log2().floor() as i32 + 1;
    let f = x / 2f32.powi(e);
    // Guard the rounding of log2 near powers of two.
    if f >= 1.0 {
        (f / 2.0, e + 1)
    } else if f < 0.5 {
        (f * 2.0, e - 1)
    } else {
        (f, e)
    }
}

fn exr_bytes(map: &LatLong) -> Result<Vec<u8>, String> {
    use exr::prelude::*;
    let w = map.width();
    let texels = map.texels();
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let t = texels[y * w + x];
        (t.x, t.y, t.z)
    });
    let mut image = Image::from_channels((w, map.height()), channels);
    let other = &mut image.layer_data.attributes.other;
    if let (Some(n), Some(key)) =
        (map.meta.artwork_normal, Text::new_or_none("vitrineArtworkNormal"))
    {
        other.insert(key, AttributeValue::FloatVec3((n.x as f32, n.y as f32, n.z as f32)));
    }
    if let (Some(c), Some(key)) =
        (map.meta.capture_width_rad, Text::new_or_none("vitrineCaptureWidthDeg"))
    {
        other.insert(key, AttributeValue::F32(c.to_degrees() as f32));
    }
    let mut bytes = Vec::new();
    image.write().non_parallel().to_buffered(Cursor::new(&mut bytes)).map_err(|e| e.to_string())?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgbe_keeps_eight_bits_of_mantissa() {
        for v in [1e-6f32, 0.3, 1.0, 1.5, 255.0, 7.3e4, 1e9] {
            let e = to_rgbe(Vec3::new(v, v * 0.5, v * 0.25));
            let back = 2f32.powi(e[3] as i32 - 136) * e[0] as f32;
            assert!((back - v).abs() <= v / 255.0, "{v} -> {e:?} -> {back}");
        }
        assert_eq!(to_rgbe(Vec3::ZERO), [0; 4]);
    }
}
