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
