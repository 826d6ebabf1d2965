//! `vitrine info`: a description of any file Vitrine reads.

use std::path::Path;

use serde::Serialize;

use crate::rti::capture::Capture;
use crate::rti::{Rti, RtiError, RtiFile, Sidecar};

/// What `vitrine info` prints about a file, as text ([`std::fmt::Display`]) or as JSON
/// tagged by `kind` (`ptm`, `hsh`, `web`, `photo`, `ies`, `ldt`, `light-positions`).
#[derive(Debug, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum FileInfo {
    /// A Polynomial Texture Map (`.ptm`): its header and sidecar.
    Ptm {
        /// The version line the file starts with.
        version: crate::rti::ptm::PtmVersion,
        /// The pixel format.
        format: crate::rti::PtmFormat,
        /// Width in texels.
        width: usize,
        /// Height in texels.
        height: usize,
        /// Coefficients per polynomial: always 6.
        terms: usize,
        /// Dequantisation scales, `a_i = (byte_i - bias_i) * scale_i`.
        scale: [f32; 6],
        /// Dequantisation biases, on the 0..255 byte scale.
        bias: [i32; 6],
        /// The sidecar as read, or the default (sRGB, no fit record) where there is none.
        sidecar: Sidecar,
        /// Whether `FILE.json` exists; when false, `sidecar` is an assumption.
        sidecar_present: bool,
    },
    /// An RTIViewer hemispherical-harmonics file (`.rti`): its header and sidecar.
    Hsh {
        /// Width in texels.
        width: usize,
        /// Height in texels.
        height: usize,
        /// Coefficients per colour channel: 4, 9 or 16.
        terms: usize,
        /// The header's basis-type field (RTIBuilder writes 2).
        basis_type: u32,
        /// Per-term scales, `value_k = byte / 255 · scale_k + bias_k`.
        scale: Vec<f32>,
        /// Per-term offsets, on the values' 0..1 scale.
        bias: Vec<f32>,
        /// The sidecar as read, or the default (sRGB, no fit record) where there is none.
        sidecar: Sidecar,
        /// Whether `FILE.json` exists; when false, `sidecar` is an assumption.
        sidecar_present: bool,
    },
    /// A folder in Relight's web format (`info.json` and its planes), as OpenLIME serves
    /// it: what `info.json` says, the planes' sizes checked from their headers alone.
    Web {
        /// Width in texels.
        width: usize,
        /// Height in texels.
        height: usize,
        /// The basis: `ptm`, `hsh`, `sh`, `rbf` or `bilinear`.
        #[serde(rename = "type")]
        basis: crate::rti::web::WebType,
        /// The colour space's name: `rgb`, `lrgb`, `mrgb` or `mycc`.
        colorspace: &'static str,
        /// Coefficient planes per pixel.
        planes: usize,
        /// The fit's lights `info.json` lists.
        lights: usize,
        /// Whole plane images or deep-zoom tiles.
        #[serde(flatten)]
        layout: crate::rti::web::WebLayout,
        /// The files holding the planes, relative to the folder.
        plane_files: Vec<String>,
        /// The sidecar (`vitrine.json` in the folder) or the encoding `colorprofile` says.
        sidecar: Sidecar,
        /// Whether `vitrine.json` exists; when false, `sidecar` is from `info.json`.
        sidecar_present: bool,
    },
    /// A plain photograph (`.jpg`, `.png`, `.tif`), relit as a flat diffuse surface.
    Photo {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
        /// How Vitrine relights it, in words.
        relit_as: &'static str,
    },
    /// An IES LM-63 photometric file.
    Ies(crate::scene::ies::IesSummary),
    /// A EULUMDAT photometric file (`.ldt`), with the keys of an IES file's.
    Ldt(crate::scene::ies::IesSummary),
    /// A capture's light-position file (`.lp`), checked against the images it names.
    LightPositions {
        /// Number of lights (photographs) listed.
        lights: usize,
        /// Width in pixels of the first image, if readable.
        image_width: Option<u32>,
        /// Height in pixels of the first image, if readable.
        image_height: Option<u32>,
        /// Lowest light above the artwork's plane, degrees (`asin z`; the synthetic domes
        /// of `vitrine capture synth` span 15° to 80°).
        min_elevation_deg: f32,
        /// Highest light above the artwork's plane, degrees (90° is straight above).
        max_elevation_deg: f32,
        /// Image names, as written in the `.lp` file, that are not on disk.
        missing_images: Vec<String>,
    },
}

/// A PTM or HSH file's header and sidecar, the payload's size checked against the file's
/// length but not read: `info` on a gigapixel capture reads a megabyte.
fn header_of(path: &Path) -> Result<RtiFile, RtiError> {
    let (_, meta, prefix) = crate::fsutil::read_prefix(path, crate::rti::HEADER_PREFIX_BYTES)?;
    if !meta.is_file() {
        // A pipe or device: read whole, as there is no length to check the header against.
        return RtiFile::load(path);
    }
    let rti = Rti::header(&prefix, usize::try_from(meta.len()).unwrap_or(usize::MAX))
        .map_err(|e| RtiError::parse(path, e))?;
    let sidecar = Sidecar::load_beside(path)?.unwrap_or_default();
    Ok(RtiFile { rti, sidecar })
}

/// How a photograph artwork is relit, as `vitrine info` says it.
const PHOTO_RELIT_AS: &str =
    "a flat diffuse surface: albedo × cos θ (sRGB decoded to linear), as a 4-term HSH";

/// Describe `path` by its content (RTI files) or extension (`.lp`, `.ies`, `.ldt`, photographs).
pub fn describe(path: &Path) -> Result<FileInfo, RtiError> {
    let has_ext = |x: &str| path.extension().is_some_and(|e| e.eq_ignore_ascii_case(x));
    if has_ext("ies") || has_ext("ldt") {
        let bytes = crate::fsutil::read(path)?;
        let ies = crate::scene::ies::Ies::parse_file(path, &String::from_utf8_lossy(&bytes))
            .map_err(|e| RtiError::parse(path, e))?;
        return Ok(if has_ext("ldt") {
            FileInfo::Ldt(ies.summary())
        } else {
            FileInfo::Ies(ies.summary())
        });
    }
    if crate::rti::photo::is_photo(path) {
        let (width, height) = crate::rti::dimensions(path)?;
        return Ok(FileInfo::Photo { width, height, relit_as: PHOTO_RELIT_AS });
    }
    let is_lp = has_ext("lp");
    if is_lp {
        let entries = Capture::read_lp(path)?;
        let paths = Capture::image_paths(path, &entries);
        let dims = paths.first().and_then(|p| image::image_dimensions(p).ok());
        let elev = |d: &glam::Vec3| d.z.clamp(-1.0, 1.0).asin().to_degrees();
        return Ok(FileInfo::LightPositions {
            lights: entries.len(),
            image_width: dims.map(|d| d.0),
            image_height: dims.map(|d| d.1),
            min_elevation_deg: entries.iter().map(|e| elev(&e.dir)).fold(f32::INFINITY, f32::min),
            max_elevation_deg: entries
                .iter()
                .map(|e| elev(&e.dir))
                .fold(f32::NEG_INFINITY, f32::max),
            missing_images: entries
                .iter()
                .zip(&paths)
                .filter(|(_, p)| !p.is_file())
                .map(|(e, _)| e.file.clone())
                .collect(),
        });
    }
    if crate::rti::web::is_web(path) {
        let s = crate::rti::web::WebRti::summary(path)?;
        let sidecar_present = crate::rti::web::sidecar_path(path).exists();
        let sidecar = s.rti.sidecar(path)?;
        return Ok(FileInfo::Web {
            width: s.rti.width,
            height: s.rti.height,
            basis: s.rti.model.kind,
            colorspace: s.rti.model.colour.name(),
            planes: s.rti.planes(),
            lights: s.rti.lights.len(),
            layout: s.layout,
            plane_files: s.files,
            sidecar,
            sidecar_present,
        });
    }
    let sidecar_present = Sidecar::path_for(path).exists();
    let file = header_of(path)?;
    Ok(match file.rti {
        Rti::Ptm(p) => FileInfo::Ptm {
            version: p.version,
            format: p.format,
            width: p.width,
            height: p.height,
            terms: 6,
            scale: p.scale,
            bias: p.bias,
            sidecar: file.sidecar,
            sidecar_present,
        },
        // Described above, from `info.json` and the planes' headers.
        Rti::Web(r) => FileInfo::Web {
            width: r.width,
            height: r.height,
            basis: r.model.kind,
            colorspace: r.model.colour.name(),
            planes: r.planes(),
            lights: r.lights.len(),
            layout: r.layout,
            plane_files: Vec::new(),
            sidecar: file.sidecar,
            sidecar_present,
        },
        Rti::Hsh(h) => FileInfo::Hsh {
            width: h.width,
            height: h.height,
            terms: h.terms,
            basis_type: h.basis_type,
            scale: h.scale,
            bias: h.bias,
            sidecar: file.sidecar,
            sidecar_present,
        },
    })
}

impl std::fmt::Display for FileInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let enc = |s: &Sidecar, present: bool| {
            format!("{:?}{}", s.encoding, if present { "" } else { " (no sidecar: assumed)" })
                .to_lowercase()
        };
        match self {
            FileInfo::Ptm {
                version,
                format,
                width,
                height,
                scale,
                bias,
                sidecar,
                sidecar_present,
                ..
            } => {
                writeln!(f, "PTM {version:?} {}", format.name())?;
                writeln!(f, "size      {width} x {height}")?;
                writeln!(f, "terms     6 per polynomial, {} polynomial(s)", format.polynomials())?;
                writeln!(f, "scale     {scale:?}")?;
                writeln!(f, "bias      {bias:?}")?;
                write!(f, "encoding  {}", enc(sidecar, *sidecar_present))?;
                if let Some(fit) = &sidecar.fit {
                    write!(
                        f,
                        "\nfit       {} from {} lights, RMS {:.2} levels",
                        fit.model, fit.lights, fit.rms_error_levels
                    )?;
                }
                Ok(())
            }
            FileInfo::Photo { width, height, relit_as } => {
                writeln!(f, "photograph")?;
                writeln!(f, "size      {width} x {height}")?;
                write!(f, "relit as  {relit_as}")
            }
            FileInfo::Hsh {
                width, height, terms, scale, bias, sidecar, sidecar_present, ..
            } => {
                writeln!(f, "HSH .rti (type 3), RGB")?;
                writeln!(f, "size      {width} x {height}")?;
                writeln!(f, "terms     {terms}")?;
                writeln!(f, "scale     {scale:?}")?;
                writeln!(f, "bias      {bias:?}")?;
                write!(f, "encoding  {}", enc(sidecar, *sidecar_present))
            }
            FileInfo::Web {
                width,
                height,
                basis,
                colorspace,
                planes,
                lights,
                layout,
                plane_files,
                sidecar,
                sidecar_present,
            } => {
                writeln!(f, "Relight web format, {} {colorspace}", basis.name())?;
                writeln!(f, "size      {width} x {height}")?;
                writeln!(f, "planes    {planes} in {} files", plane_files.len())?;
                let fit = if *lights == 0 { "not listed".to_string() } else { lights.to_string() };
                writeln!(f, "lights    {fit}")?;
                match layout {
                    crate::rti::web::WebLayout::Image => writeln!(f, "layout    whole images")?,
                    crate::rti::web::WebLayout::Deepzoom { tile_size, overlap, levels } => writeln!(
                        f,
                        "layout    deep zoom, {levels} levels of {tile_size} px tiles, overlap {overlap}"
                    )?,
                }
                let how = if *sidecar_present { "" } else { " (from info.json's colorprofile)" };
                write!(f, "encoding  {}{how}", crate::choice::Choice::label(sidecar.encoding))
            }
            FileInfo::Ies(s) | FileInfo::Ldt(s) => {
                let angle = |a: Option<f64>| a.map_or("none".to_string(), |a| format!("{a:.1}°"));
                writeln!(
                    f,
                    "{}, photometric type {}, {:?} symmetry",
                    s.version.label(),
                    s.photometric_type,
                    s.symmetry
                )?;
                writeln!(f, "peak      {:.1} cd (on axis {:.1} cd)", s.peak_cd, s.on_axis_cd)?;
                writeln!(f, "flux      {:.1} lm", s.flux_lm)?;
                writeln!(
                    f,
                    "beam      {} (50 %), field {} (10 %)",
                    angle(s.beam_angle_deg),
                    angle(s.field_angle_deg)
                )?;
                write!(
                    f,
                    "table     {} vertical x {} horizontal angles; {} W",
                    s.vertical_angles, s.horizontal_angles, s.input_watts
                )
            }
            FileInfo::LightPositions {
                lights,
                image_width,
                image_height,
                min_elevation_deg,
                max_elevation_deg,
                missing_images,
            } => {
                writeln!(f, "light positions (.lp)")?;
                writeln!(f, "lights    {lights}")?;
                if let (Some(w), Some(h)) = (image_width, image_height) {
                    writeln!(f, "images    {w} x {h}")?;
                }
                write!(f, "elevation {min_elevation_deg:.1}° .. {max_elevation_deg:.1}°")?;
                if !missing_images.is_empty() {
                    write!(f, "\nmissing   {}", missing_images.join(", "))?;
                }
                Ok(())
            }
        }
    }
}
