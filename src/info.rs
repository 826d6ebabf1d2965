//! `vitrine info`: a description of any file Vitrine reads.

use std::path::Path;

use serde::Serialize;

use crate::rti::capture::Capture;
use crate::rti::{Rti, RtiError, RtiFile, Sidecar};

/// Why a file could not be described.
#[derive(Debug, thiserror::Error)]
pub enum InfoError {
    /// The file could not be read.
    #[error(transparent)]
    File(#[from] crate::fsutil::FileError),
    /// An RTI, photograph, photometric or light-position file that does not read.
    #[error(transparent)]
    Rti(#[from] RtiError),
    /// An environment map that does not read.
    #[error(transparent)]
    Map(#[from] crate::envmap::io::MapIoError),
    /// A scene file that does not load.
    #[error(transparent)]
    Scene(#[from] crate::scene::model::SceneError),
    /// A LIGHTS.json that does not read.
    #[error(transparent)]
    Lights(#[from] crate::sampling::LightsError),
    /// A JSON file that is none of those Vitrine reads.
    #[error(
        "{}: a JSON file Vitrine does not read: give a scene (*.scene.json, with fixtures) or a LIGHTS.json of `vitrine sample`",
        path.display()
    )]
    Json {
        /// The file.
        path: std::path::PathBuf,
    },
}

/// What `vitrine info` prints about a file, as text ([`std::fmt::Display`]) or as JSON
/// tagged by `kind` (`ptm`, `hsh`, `web`, `photo`, `ies`, `ldt`, `light-positions`, `map`,
/// `scene`, `lights`).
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
    /// A lat-long environment map (`.hdr`, `.exr`): its size, the normal its header names
    /// (Vitrine's maps are made at an artwork) and the illuminance on it.
    Map {
        /// "hdr" or "exr".
        format: &'static str,
        /// Width in texels (twice the height).
        width: usize,
        /// Height in texels.
        height: usize,
        /// The artwork's normal the header gives (world, unit); `null` for a map without one.
        artwork_normal: Option<[f64; 3]>,
        /// The normal `illuminance_lux` is on: the artwork's, else straight up (+y).
        illuminance_normal: [f64; 3],
        /// `∫ L max(0, n·ω) dω` on that normal, Rec. 709 luminance: lux for maps from scenes.
        illuminance_lux: f64,
        /// The same, RGB.
        illuminance_rgb: [f64; 3],
        /// `∫ L dω` over the sphere, Rec. 709 luminance.
        integral: f64,
        /// The brightest texel's luminance (a sun's disc, a lamp).
        peak_radiance: f64,
        /// The capture light's angular width the header gives, degrees.
        capture_width_deg: Option<f64>,
    },
    /// A scene file: what it holds.
    Scene {
        /// Its name.
        name: String,
        /// Its works' ids, in order.
        artworks: Vec<String>,
        /// Its fixtures' ids, in order.
        fixtures: Vec<String>,
        /// Its presets' names, in order.
        presets: Vec<String>,
        /// Its calculation surfaces' names.
        calculation_surfaces: Vec<String>,
        /// Whether it has a room that reflects (a box or glTF surfaces).
        room: bool,
        /// Whether it has a site (daylight and annual figures by the sun's path).
        site: bool,
        /// Electrical power of the fixtures on as saved, watts; `null` where one of them
        /// states none.
        power_w: Option<f64>,
        /// What the scene's checks found (fixtures outside the room, works off their wall).
        warnings: Vec<String>,
    },
    /// A LIGHTS.json of `vitrine sample`.
    Lights {
        /// The sampler that made them.
        method: crate::sampling::Method,
        /// Lights in the file (after the merge).
        lights: usize,
        /// Lights asked for, before the merge.
        count_requested: usize,
        /// The merge angle, degrees (0: none).
        min_angle_deg: f64,
        /// The plane's normal the illuminances are on.
        normal: [f64; 3],
        /// The map's illuminance on it, lux.
        map_illuminance_lux: f64,
        /// The lights' illuminance on it, lux: its gap to the map's is the sampling's error.
        lights_illuminance_lux: f64,
    },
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

/// A map's description ([`FileInfo::Map`]).
fn describe_map(path: &Path) -> Result<FileInfo, InfoError> {
    use crate::envmap::io::MapFormat;
    let map = crate::envmap::io::read_map(path)?;
    let normal = map.meta.artwork_normal;
    let on = normal.unwrap_or(glam::DVec3::Y);
    let e = map.illuminance(on);
    let mut peak = 0f64;
    for j in 0..map.height() {
        for t in map.row(j) {
            peak = peak.max(crate::color::luminance(t.as_dvec3()));
        }
    }
    Ok(FileInfo::Map {
        format: if MapFormat::of(path) == Some(MapFormat::Exr) { "exr" } else { "hdr" },
        width: map.width(),
        height: map.height(),
        artwork_normal: normal.map(|n| n.to_array()),
        illuminance_normal: on.to_array(),
        illuminance_lux: crate::color::luminance(e),
        illuminance_rgb: e.to_array(),
        integral: crate::color::luminance(map.integral()),
        peak_radiance: peak,
        capture_width_deg: map.meta.capture_width_rad.map(crate::units::degrees),
    })
}

/// A JSON file's description: a scene ([`FileInfo::Scene`]) or a LIGHTS.json
/// ([`FileInfo::Lights`]), told apart by their keys.
fn describe_json(path: &Path) -> Result<FileInfo, InfoError> {
    let bytes = crate::fsutil::read(path)?;
    let keys: serde_json::Value = serde_json::from_slice(&bytes).unwrap_or_default();
    let named_scene = path.to_string_lossy().to_ascii_lowercase().ends_with(".scene.json");
    if !named_scene && keys.get("count_requested").is_some() && keys.get("lights").is_some() {
        let l = crate::sampling::LightSet::from_json(path, &bytes)?;
        return Ok(FileInfo::Lights {
            method: l.method,
            lights: l.lights.len(),
            count_requested: l.count_requested,
            min_angle_deg: l.min_angle_deg,
            normal: l.normal.to_array(),
            map_illuminance_lux: l.map_illuminance_lux,
            lights_illuminance_lux: l.lights_illuminance_lux,
        });
    }
    if !named_scene && keys.get("fixtures").is_none() {
        return Err(InfoError::Json { path: path.to_path_buf() });
    }
    let s = crate::scene::Scene::load(path)?;
    let (power, known) = s.power_w();
    Ok(FileInfo::Scene {
        name: s.name.clone(),
        artworks: s.artworks.iter().map(|a| a.id.clone()).collect(),
        fixtures: s.document.fixtures.iter().map(|f| f.id.clone()).collect(),
        presets: s.document.presets.iter().map(|p| p.name.clone()).collect(),
        calculation_surfaces: s.surfaces.iter().map(|c| c.name.clone()).collect(),
        room: !s.room.is_empty(),
        site: s.site.is_some(),
        power_w: known.then_some(power + 0.0),
        warnings: s.warnings.clone(),
    })
}

/// Describe `path` by its content (RTI files) or extension (`.lp`, `.ies`, `.ldt`,
/// photographs, `.hdr`/`.exr` maps, scenes and LIGHTS.json).
pub fn describe(path: &Path) -> Result<FileInfo, InfoError> {
    let has_ext = |x: &str| path.extension().is_some_and(|e| e.eq_ignore_ascii_case(x));
    if crate::envmap::io::MapFormat::of(path).is_some() {
        return describe_map(path);
    }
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
    if has_ext("json") && !path.is_dir() {
        return describe_json(path);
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
            format!("{}{}", s.encoding.words(), if present { "" } else { " (no sidecar: assumed)" })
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
                writeln!(f, "{} {}", version.name(), format.name())?;
                writeln!(f, "size      {width} x {height}")?;
                let n = format.polynomials();
                writeln!(
                    f,
                    "terms     6 per polynomial, {n} {}",
                    if n == 1 { "polynomial" } else { "polynomials" }
                )?;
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
                let angle = |a: Option<f64>| match a {
                    Some(a) => format!("{a:.1}°"),
                    None if s.on_axis_cd > 0.0 => "no cut-off".to_string(),
                    None => "none (no light on the axis)".to_string(),
                };
                writeln!(
                    f,
                    "{}, photometric type {}, {}",
                    s.version.label(),
                    s.photometric_type,
                    s.symmetry.words()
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
                    "table     {} vertical x {} horizontal angles; {}",
                    s.vertical_angles,
                    s.horizontal_angles,
                    if s.input_watts > 0.0 {
                        format!("{} W", crate::scene::lux::figure(s.input_watts))
                    } else {
                        "power not stated".to_string()
                    }
                )
            }
            FileInfo::Map {
                format,
                width,
                height,
                artwork_normal,
                illuminance_normal: n,
                illuminance_lux,
                integral,
                peak_radiance,
                capture_width_deg,
                ..
            } => {
                let v = |n: &[f64; 3]| format!("({:.3}, {:.3}, {:.3})", n[0], n[1], n[2]);
                writeln!(f, "environment map (.{format}), lat-long")?;
                writeln!(f, "size      {width} x {height}")?;
                match artwork_normal {
                    Some(a) => writeln!(f, "normal    {} (the artwork's, from the header)", v(a))?,
                    None => writeln!(f, "normal    none in the file; illuminance on +y (up)")?,
                }
                writeln!(
                    f,
                    "on it     {} lx (the luminance of ∫ L cos θ dω on {}{})",
                    crate::scene::lux::figure(*illuminance_lux),
                    v(n),
                    if artwork_normal.is_some() { "" } else { "; a probe's units are its own" }
                )?;
                writeln!(f, "sphere    {} (∫ L dω)", crate::scene::lux::figure(*integral))?;
                write!(
                    f,
                    "peak      {} (brightest texel)",
                    crate::scene::lux::figure(*peak_radiance)
                )?;
                if let Some(w) = capture_width_deg {
                    write!(f, "\ncapture   lights merged at {w:.1}°")?;
                }
                Ok(())
            }
            FileInfo::Scene {
                name,
                artworks,
                fixtures,
                presets,
                calculation_surfaces,
                room,
                site,
                power_w,
                warnings,
            } => {
                let list = |v: &[String]| if v.is_empty() { "none".into() } else { v.join(", ") };
                writeln!(f, "scene     {name}")?;
                writeln!(f, "works     {}: {}", artworks.len(), list(artworks))?;
                writeln!(f, "fixtures  {}: {}", fixtures.len(), list(fixtures))?;
                writeln!(f, "presets   {}: {}", presets.len(), list(presets))?;
                if !calculation_surfaces.is_empty() {
                    writeln!(f, "surfaces  {}", list(calculation_surfaces))?;
                }
                writeln!(
                    f,
                    "room      {}{}",
                    if *room { "reflects (one bounce)" } else { "none (direct light only)" },
                    if *site { "; a site for daylight" } else { "" }
                )?;
                match power_w {
                    Some(w) => write!(f, "power     {} W as saved", crate::scene::lux::figure(*w))?,
                    None => write!(f, "power     not stated for every fixture on")?,
                }
                for w in warnings {
                    write!(f, "\nwarning   {w}")?;
                }
                Ok(())
            }
            FileInfo::Lights {
                method,
                lights,
                count_requested,
                min_angle_deg,
                map_illuminance_lux,
                lights_illuminance_lux,
                ..
            } => {
                writeln!(f, "LIGHTS.json of `vitrine sample`")?;
                writeln!(
                    f,
                    "lights    {lights} by {} ({count_requested} asked, merged at {min_angle_deg:.1}°)",
                    crate::choice::Choice::label(*method)
                )?;
                write!(
                    f,
                    "on plane  {} lx by the map, {} lx by the lights",
                    fine(*map_illuminance_lux),
                    fine(*lights_illuminance_lux)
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

/// An illuminance where its last hundredth matters (the sampling's error): two decimals
/// below 1 000, whole above.
fn fine(v: f64) -> String {
    let s = if v.abs() < 1000.0 { format!("{v:.2}") } else { format!("{v:.0}") };
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        "0".into()
    } else {
        s
    }
}
