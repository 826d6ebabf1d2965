//! Writing images: 8-bit PNG and linear float OpenEXR, each atomically.

use std::io::Cursor;
use std::path::Path;

use crate::fsutil::{self, FileError};

/// Why an image could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ImageWriteError {
    /// Encoded, but the atomic write failed (folder missing, no permission, disk full).
    #[error(transparent)]
    File(#[from] FileError),
    /// The encoder refused the pixels, e.g. a buffer whose length is not
    /// `width × height × 3`, or a size PNG cannot hold.
    #[error("{}: cannot encode: {message}", path.display())]
    Encode {
        /// The image that was to be written.
        path: std::path::PathBuf,
        /// The encoder's message.
        message: String,
    },
}

fn encode_err(path: &Path, e: impl std::fmt::Display) -> ImageWriteError {
    ImageWriteError::Encode { path: path.to_path_buf(), message: e.to_string() }
}

/// Encode RGB8 pixels (rows top-down) as PNG bytes.
pub fn png_bytes(width: usize, height: usize, rgb: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    image::write_buffer_with_format(
        &mut Cursor::new(&mut out),
        rgb,
        width as u32,
        height as u32,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| e.to_string())?;
    Ok(out)
}

/// Write RGB8 pixels (rows top-down) as a PNG.
pub fn write_png(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[u8],
) -> Result<(), ImageWriteError> {
    let bytes = png_bytes(width, height, rgb).map_err(|e| encode_err(path, e))?;
    fsutil::write_atomic(path, &bytes)?;
    Ok(())
}

/// Write a PNG of `height` rows of RGB8 handed over in bands: `band(y0)` gives the rows
/// from `y0` (at least one; the last band what is left), each encoded as it comes, so
/// that neither the image nor its encoding is held whole; atomic as [`write_png`].
pub fn write_png_bands(
    path: &Path,
    width: usize,
    height: usize,
    mut band: impl FnMut(usize) -> Result<Vec<u8>, String>,
) -> Result<(), ImageWriteError> {
    let mut failed = None;
    let written = fsutil::write_atomic_with(path, |f| {
        let other = |e: String| std::io::Error::other(e);
        let mut enc = png::Encoder::new(std::io::BufWriter::new(f), width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut header = enc.write_header().map_err(|e| other(e.to_string()))?;
        let mut rows = header.stream_writer().map_err(|e| other(e.to_string()))?;
        let mut y = 0;
        while y < height {
            let rgb = band(y).inspect_err(|e| failed = Some(e.clone())).map_err(other)?;
            let n = rgb.len() / (3 * width).max(1);
            if n == 0 || rgb.len() % (3 * width).max(1) != 0 {
                let e = format!("a band from row {y} of {} bytes", rgb.len());
                failed = Some(e.clone());
                return Err(other(e));
            }
            std::io::Write::write_all(&mut rows, &rgb)?;
            y += n;
        }
        // The stream's last data, then IEND and the flush: errors in either fail the
        // write (dropping the writers would ignore them).
        rows.finish().map_err(|e| other(e.to_string()))?;
        header.finish().map_err(|e| other(e.to_string()))
    });
    match (written, failed) {
        (Err(_), Some(e)) => Err(encode_err(path, e)),
        (Err(e), None) => Err(e.into()),
        (Ok(()), _) => Ok(()),
    }
}

/// Encode linear RGB f32 pixels (rows top-down) as 32-bit float OpenEXR bytes.
pub fn exr_bytes(width: usize, height: usize, rgb: &[f32]) -> Result<Vec<u8>, String> {
    use exr::prelude::*;
    let want = width.checked_mul(height).and_then(|n| n.checked_mul(3));
    if want != Some(rgb.len()) {
        return Err(format!("{} values for {width}x{height} RGB pixels", rgb.len()));
    }
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let i = (y * width + x) * 3;
        (rgb[i], rgb[i + 1], rgb[i + 2])
    });
    let image = Image::from_channels((width, height), channels);
    let mut bytes = Vec::new();
    image.write().non_parallel().to_buffered(Cursor::new(&mut bytes)).map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// Write linear RGB f32 pixels (rows top-down) as a 32-bit float OpenEXR.
pub fn write_exr(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[f32],
) -> Result<(), ImageWriteError> {
    let bytes = exr_bytes(width, height, rgb).map_err(|e| encode_err(path, e))?;
    fsutil::write_atomic(path, &bytes)?;
    Ok(())
}

/// Rows of the encoder's tiles ([`write_exr_bands`]: `Encoding::FAST_LOSSLESS`, RLE in
/// 64 × 64 tiles): bands are at least this tall.
const EXR_TILE_ROWS: usize = 64;

/// Write a 32-bit float OpenEXR of `height` rows of linear RGB handed over in bands of
/// about `rows` (at least the encoder's 64-row tiles): `band(y0, n)` gives the `n` rows
/// from `y0`, asked for once each, in order, as the encoder reaches them, so that the
/// image is never held whole — two bands and one row of tiles at a time; the same bytes
/// as [`exr_bytes`] of the whole image; atomic as [`write_exr`].
pub fn write_exr_bands(
    path: &Path,
    width: usize,
    height: usize,
    rows: usize,
    mut band: impl FnMut(usize, usize) -> Result<Vec<f32>, String> + Send,
) -> Result<(), ImageWriteError> {
    use exr::prelude::*;
    use std::sync::atomic::{AtomicBool, AtomicU32, AtomicUsize, Ordering};
    use std::sync::{Mutex, PoisonError};
    let rows = rows.max(EXR_TILE_ROWS).clamp(1, height.max(1));
    let row = 3 * width;
    // The encoder asks pixel by pixel through a shared `Fn`, one thread, tile by tile
    // along each row of 64 × 64 tiles: a row of tiles across a band edge asks the two
    // bands in turn, tile after tile. So two bands are held, band b in slot b % 2, each
    // read without a lock (f32 bits in atomics); the lock is taken only to make a band.
    let mut band = move |y0: usize| band(y0, rows.min(height - y0));
    let slots: [(Vec<AtomicU32>, AtomicUsize); 2] = std::array::from_fn(|_| {
        ((0..rows * row).map(|_| AtomicU32::new(0)).collect(), AtomicUsize::new(usize::MAX))
    });
    let failed = AtomicBool::new(false);
    let maker = Mutex::new((&mut band, None::<String>));
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        // One 32-bit division a pixel (rows and heights fit: EXR sizes are i32).
        let b = (y as u32 / rows as u32) as usize;
        let y0 = b * rows;
        let (held, loaded) = &slots[b & 1];
        if loaded.load(Ordering::Acquire) != y0 && !failed.load(Ordering::Relaxed) {
            let mut g = maker.lock().unwrap_or_else(PoisonError::into_inner);
            let (make, error) = &mut *g;
            if loaded.load(Ordering::Acquire) != y0 && error.is_none() {
                let want = rows.min(height - y0) * row;
                match make(y0) {
                    Ok(rgb) if rgb.len() == want => {
                        for (a, v) in held.iter().zip(rgb) {
                            a.store(v.to_bits(), Ordering::Relaxed);
                        }
                        loaded.store(y0, Ordering::Release);
                    }
                    Ok(rgb) => {
                        *error = Some(format!(
                            "a band from row {y0} of {} values, not {want}",
                            rgb.len()
                        ));
                    }
                    Err(e) => *error = Some(e),
                }
                failed.store(error.is_some(), Ordering::Relaxed);
            }
        }
        if failed.load(Ordering::Relaxed) {
            return (0f32, 0f32, 0f32);
        }
        let i = ((y - y0) * width + x) * 3;
        let at = |k: usize| f32::from_bits(held[k].load(Ordering::Relaxed));
        (at(i), at(i + 1), at(i + 2))
    });
    let image = Image::from_channels((width, height), channels);
    let mut encode = None;
    let written = fsutil::write_atomic_with(path, |f| {
        let r = image.write().non_parallel().to_buffered(std::io::BufWriter::new(f));
        let band_error = maker.lock().unwrap_or_else(PoisonError::into_inner).1.take();
        match (r, band_error) {
            (_, Some(e)) => {
                encode = Some(e.clone());
                Err(std::io::Error::other(e))
            }
            (Err(exr::error::Error::Io(e)), None) => Err(e),
            (Err(e), None) => {
                encode = Some(e.to_string());
                Err(std::io::Error::other(e.to_string()))
            }
            (Ok(()), None) => Ok(()),
        }
    });
    match (written, encode) {
        (Ok(()), _) => Ok(()),
        (Err(_), Some(e)) => Err(encode_err(path, e)),
        (Err(e), None) => Err(e.into()),
    }
}

/// Read an RGB float OpenEXR (for tests and tools): (width, height, rows top-down RGB).
pub fn read_exr(path: &Path) -> Result<(usize, usize, Vec<f32>), String> {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |resolution, _| {
            (
                resolution.width(),
                resolution.height(),
                vec![0f32; resolution.width() * resolution.height() * 3],
            )
        },
        |(w, _, px), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let i = (pos.y() * *w + pos.x()) * 3;
            px[i] = r;
            px[i + 1] = g;
            px[i + 2] = b;
        },
    )
    .map_err(|e| format!("{}: {e}", path.display()))?;
    let (w, h, px) = image.layer_data.channel_data.pixels;
    Ok((w, h, px))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test
    use super::*;

    /// An EXR written in bands of 104 rows (the encoder's rows of 64-row tiles cross band
    /// edges) is the whole image's bytes, each band made once, in order; bands asked
    /// shorter than a tile are a tile tall; a band that fails, or is of the wrong size,
    /// fails the write with its message and leaves no file.
    #[test]
    fn an_exr_in_bands_is_the_whole_image() {
        let (w, h) = (400, 300);
        let whole: Vec<f32> = (0..w * h * 3).map(|i| (i as f32 * 0.37).sin().abs() * 4.0).collect();
        let band = |y0: usize, n: usize| whole[y0 * w * 3..(y0 + n) * w * 3].to_vec();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bands.exr");
        for (rows, want) in [(104, vec![0, 104, 208]), (10, vec![0, 64, 128, 192, 256])] {
            let mut asked = Vec::new();
            write_exr_bands(&path, w, h, rows, |y0, n| {
                asked.push(y0);
                Ok(band(y0, n))
            })
            .unwrap();
            assert_eq!(asked, want, "bands of {rows}: each once, in order");
            let bytes = std::fs::read(&path).unwrap();
            assert!(bytes == exr_bytes(w, h, &whole).unwrap(), "the whole image's bytes");
        }
        assert!(read_exr(&path).unwrap() == (w, h, whole.clone()));
        let bad = dir.path().join("bad.exr");
        let e = write_exr_bands(&bad, w, h, 104, |y0, n| {
            if y0 >= 200 {
                return Err("the lights ran out".into());
            }
            Ok(band(y0, n))
        })
        .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("bad.exr") && msg.contains("the lights ran out"), "{msg}");
        assert!(!bad.exists(), "nothing written");
        let e = write_exr_bands(&bad, w, h, 104, |_, _| Ok(vec![0.0; 5])).unwrap_err();
        assert!(e.to_string().contains("5 values, not 124800"), "{e}");
        assert!(!bad.exists());
    }
}
