//! RTI captures: an `.lp` light-position file and its photographs.
//!
//! `.lp` format (RTIBuilder, HSH Fitter, PTMfitter): the first line is the number of
//! lights N, then N lines `filename x y z`. Filenames may contain spaces (the last three
//! tokens are the vector); paths are relative to the `.lp` file's folder; vectors point
//! toward the light, x to the image's right, y to its top, z toward the camera, and are
//! normalised on reading.

use std::path::{Path, PathBuf};

use glam::Vec3;
use rayon::prelude::*;

use super::error::{ParseError, RtiError};
use crate::fsutil;

/// One line of an `.lp` file.
#[derive(Debug, Clone, PartialEq)]
pub struct LightEntry {
    /// The image name as written in the file.
    pub file: String,
    /// Unit vector toward the light, image frame.
    pub dir: Vec3,
}

/// Parse the text of an `.lp` file.
pub fn parse_lp(text: &str) -> Result<Vec<LightEntry>, ParseError> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let Some((n0, first)) = lines.next() else {
        return Err(ParseError::new("line 1", "empty file; expected the number of lights"));
    };
    let count: usize = first.trim().parse().map_err(|_| {
        ParseError::new(
            format!("line {}", n0 + 1),
            format!("'{}' is not the number of lights", first.trim()),
        )
    })?;
    if count == 0 {
        return Err(ParseError::new(
            format!("line {}", n0 + 1),
            "the capture has no lights; list at least one 'filename x y z'",
        ));
    }
    let mut entries = Vec::new();
    for (n, line) in lines {
        let place = || format!("line {}", n + 1);
        let tokens: Vec<&str> = line.split_whitespace().collect();
        if tokens.len() < 4 {
            return Err(ParseError::new(
                place(),
                format!("expected 'filename x y z', found '{}'", line.trim()),
            ));
        }
        let mut v = [0f32; 3];
        for (i, t) in tokens[tokens.len() - 3..].iter().enumerate() {
            v[i] =
                t.parse::<f32>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                    ParseError::new(place(), format!("'{t}' is not a finite number"))
                })?;
        }
        let dir = Vec3::from(v).try_normalize().ok_or_else(|| {
            ParseError::new(
                place(),
                "the light vector is zero; give the direction toward the light",
            )
        })?;
        // The name is everything before the vector, as written (it may hold spaces).
        let name_end = {
            let mut rest = line.trim_end();
            for _ in 0..3 {
                rest = rest.trim_end();
                let cut = rest.rfind(char::is_whitespace).unwrap_or(0);
                rest = &rest[..cut];
            }
            rest.trim()
        };
        entries.push(LightEntry { file: name_end.to_string(), dir });
        if entries.len() > count {
            break;
        }
    }
    if entries.len() != count {
        // The loop stops at the first entry past the count, so `len` is at most count + 1.
        return Err(ParseError::new(
            format!("line {}", n0 + 1),
            format!(
                "the file says {} but lists {}{} (fix the count or the list)",
                crate::units::plural(count, "light", "lights"),
                entries.len(),
                if entries.len() > count { " or more" } else { "" }
            ),
        ));
    }
    Ok(entries)
}

/// Photographs of a capture, decoded. Values are the photographs' own (sRGB-encoded) levels.
pub struct Capture {
    /// The `.lp` file it was read from; image paths are relative to its folder.
    pub lp_path: PathBuf,
    /// Width of every photograph in pixels (all must match the first).
    pub width: usize,
    /// Height of every photograph in pixels.
    pub height: usize,
    /// Unit vectors toward each light.
    pub lights: Vec<Vec3>,
    /// Per image, RGB rows top-down, 16-bit (8-bit photographs are scaled by 257), so that
    /// `value / 65535 · 255` is the level on the 8-bit scale.
    pub images: Vec<Vec<u16>>,
    /// Bits per sample of the first image (8 or 16).
    pub bit_depth: u8,
}

impl Capture {
    /// Read the `.lp` file only.
    pub fn read_lp(lp_path: &Path) -> Result<Vec<LightEntry>, RtiError> {
        let bytes = fsutil::read(lp_path)?;
        let text = String::from_utf8_lossy(&bytes);
        parse_lp(&text).map_err(|e| RtiError::parse(lp_path, e))
    }

    /// The image paths of an `.lp` file, resolved against its folder.
    pub fn image_paths(lp_path: &Path, entries: &[LightEntry]) -> Vec<PathBuf> {
        let dir = lp_path.parent().unwrap_or(Path::new(""));
        entries.iter().map(|e| dir.join(&e.file)).collect()
    }

    /// Read an `.lp` file and all its images (in parallel); `on_image` is called after each.
    pub fn load(lp_path: &Path, on_image: &(dyn Fn() + Sync)) -> Result<Self, RtiError> {
        let entries = Self::read_lp(lp_path)?;
        let paths = Self::image_paths(lp_path, &entries);
        for (i, p) in paths.iter().enumerate() {
            if !p.is_file() {
                let what = if p.is_dir() { "a folder, not a photograph" } else { "not there" };
                return Err(RtiError::Invalid(format!(
                    "{}: light {} names '{}', which is {what} ({}); paths are relative to \
                     the .lp file's folder",
                    lp_path.display(),
                    i + 1,
                    entries[i].file,
                    p.display()
                )));
            }
        }
        // Every photograph is held decoded (RGB, 16 bits a sample) for the fit: check what
        // that takes against the memory budget from the first one's header, before any
        // is decoded.
        if let Some(first) = paths.first() {
            let (w, h) = image::image_dimensions(first)
                .map_err(|e| RtiError::image(first, format!("cannot read: {e}")))?;
            let needs = (paths.len() as u64).saturating_mul(w as u64 * h as u64 * 6);
            crate::limits::check(
                format!("{}: {} photographs of {w}x{h}", lp_path.display(), paths.len()),
                needs,
                "fit a crop of the photographs, or fewer of them",
            )
            .map_err(|e| RtiError::Invalid(e.to_string()))?;
        }
        let decoded: Vec<(Vec<u16>, usize, usize, u8)> = paths
            .par_iter()
            .map(|p| {
                let img =
                    image::open(p).map_err(|e| RtiError::image(p, format!("cannot read: {e}")))?;
                let depth = if img.color().bytes_per_pixel() / img.color().channel_count() >= 2 {
                    16
                } else {
                    8
                };
                let (iw, ih) = (img.width() as usize, img.height() as usize);
                let rgb = img.into_rgb16().into_raw();
                on_image();
                Ok((rgb, iw, ih, depth))
            })
            .collect::<Result<_, RtiError>>()?;
        let (width, height, bit_depth) = (decoded[0].1, decoded[0].2, decoded[0].3);
        for (i, d) in decoded.iter().enumerate() {
            if (d.1, d.2) != (width, height) {
                return Err(RtiError::image(
                    &paths[i],
                    format!(
                        "is {}x{} but {} is {width}x{height}; all images of a capture must \
                         have one size",
                        d.1,
                        d.2,
                        paths[0].display()
                    ),
                ));
            }
        }
        Ok(Self {
            lp_path: lp_path.to_path_buf(),
            width,
            height,
            lights: entries.iter().map(|e| e.dir).collect(),
            images: decoded.into_iter().map(|d| d.0).collect(),
            bit_depth,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_with_spaces_and_normalisation() {
        let lp = "2\nmy photo 1.jpg 0 0 2\n  b.png 1e0 0 0 \n";
        let e = parse_lp(lp).unwrap();
        assert_eq!(e[0].file, "my photo 1.jpg");
        assert_eq!(e[0].dir, Vec3::Z);
        assert_eq!(e[1].file, "b.png");
        assert_eq!(e[1].dir, Vec3::X);
    }

    #[test]
    fn bad_lp_files() {
        assert!(parse_lp("").is_err());
        assert!(parse_lp("x\n").unwrap_err().problem.contains("number of lights"));
        // Zero lights would leave nothing to fit (and no first image to size the capture).
        assert!(parse_lp("0\n").unwrap_err().problem.contains("no lights"));
        let nan = parse_lp("1\na.jpg NaN 0 1\n").unwrap_err();
        assert_eq!(nan.place, "line 2");
        assert!(parse_lp("1\na.jpg 0 0 0\n").unwrap_err().problem.contains("zero"));
        assert!(parse_lp("3\na.jpg 0 0 1\n").unwrap_err().problem.contains("says 3"));
        assert!(parse_lp("1\na.jpg 0 0 1\nb.jpg 0 0 1\n").unwrap_err().problem.contains("says 1"));
        assert!(parse_lp("1\na.jpg 0 1\n").unwrap_err().problem.contains("filename x y z"));
        // A count at usize::MAX (found by fuzzing: `count + 1` overflowed) is told apart
        // from the one light listed, on the count's own line.
        let huge = parse_lp("\n18446744073709551615\na.jpg 0 0 1\n").unwrap_err();
        assert_eq!(huge.place, "line 2");
        assert!(huge.problem.contains("says 18446744073709551615 lights but lists 1"), "{huge}");
    }
}
