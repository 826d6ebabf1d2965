//! The validated scene: [`super::document`]'s file types checked and converted into the
//! types the pipeline uses (glam `DVec3`, radians, resolved photometry). Every error names
//! the file, the JSON path, the value and the allowed range.
//!
//! This file holds the types, the JSON parsing every file of a scene shares and the
//! canonical, atomic, locked saves (one that refuses to overwrite a file changed since it
//! was read, one that reads, edits and writes under one lock); `validate` turns a document
//! into a [`Scene`], `library` reads the fixture library, `presets` applies and edits
//! presets. Units as in the files: metres, candela, cd/m², lux; angles in radians once
//! validated.

mod checks;
mod library;
mod presets;
mod validate;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DVec3;

use super::document::{Conservation, SceneFile};
use super::ies::Ies;
use super::photometry::{BeamModel, SkyShape};
use crate::fsutil;

pub use library::{library_path, load_library, Library, LibraryEntry, LibraryLight};
pub use presets::{set_preset, PresetChange};
pub use validate::{
    disc_polygon, sun_world_direction, DEFAULT_SURFACE_SPACING_M, MAX_COORD_M, MAX_MAGNITUDE,
    MAX_SURFACE_POINTS,
};

/// Limits of CIE 157:2004 (Table 4.3) by responsivity category: (illuminance, lux; annual
/// exposure, lx·h per year). None for irresponsive objects.
pub fn conservation_limits(c: Conservation) -> Option<(f64, f64)> {
    match c {
        Conservation::High => Some((50.0, 15_000.0)),
        Conservation::Medium => Some((50.0, 150_000.0)),
        Conservation::Low => Some((200.0, 600_000.0)),
        Conservation::None => None,
    }
}

/// What can go wrong reading, validating or saving a scene.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// Reading or writing the file failed (missing, unreadable, too large, disk full).
    #[error(transparent)]
    File(#[from] fsutil::FileError),
    /// A value out of range or inconsistent with another:
    /// `gallery.scene.json: fixtures[3].beam_angle_deg = 190: must be in (0, 180)`
    #[error("{}: {path} = {value}: {problem}", file.display())]
    Invalid {
        /// The scene (or fixture library) file.
        file: PathBuf,
        /// The JSON path of the value: `fixtures[3].light.track.aim`.
        path: String,
        /// The value as written.
        value: String,
        /// What is wrong and what is allowed.
        problem: String,
    },
    /// The file is not JSON of the scene format (a typo in a field name, a missing field).
    #[error("{}: {message}", file.display())]
    Syntax {
        /// The file.
        file: PathBuf,
        /// serde's message with the JSON path, line and column.
        message: String,
    },
    /// The file changed on disk since the document was read from it (another program or
    /// window saved it): nothing was written.
    #[error(
        "{}: not saved: the file changed on disk since it was read (another program or window \
         saved it); your edits are kept: merge them with the file, save as another file, or \
         reload the file",
        file.display()
    )]
    Changed {
        /// The file.
        file: PathBuf,
    },
    /// The document could not be written as JSON; nothing was saved.
    #[error("{}: not saved: the scene cannot be written as JSON ({message})", file.display())]
    Serialise {
        /// The file that was to be written.
        file: PathBuf,
        /// serde_json's message.
        message: String,
    },
}

/// A work on its wall: the wall's horizontal across it, the viewer's right facing it
/// (`Y × normal`; the capture's `right` for a work facing within 5° of straight up or
/// down), and its width and height as it hangs (the capture's `width_m` along `right` and
/// `height_m` along `up` projected on that horizontal and the wall's vertical: swapped
/// for a capture turned a quarter). Plans, elevations and fixture placement use it.
pub fn on_wall(
    normal: DVec3,
    right: DVec3,
    up: DVec3,
    width_m: f64,
    height_m: f64,
) -> (DVec3, f64, f64) {
    let across = match DVec3::Y.cross(normal).try_normalize() {
        Some(a) if normal.y.abs() < 5f64.to_radians().cos() => a,
        _ => right,
    };
    let vertical = normal.cross(across);
    let w = width_m * right.dot(across).abs() + height_m * up.dot(across).abs();
    let h = width_m * right.dot(vertical).abs() + height_m * up.dot(vertical).abs();
    (across, w, h)
}

/// The artwork on its wall: where it hangs, which way it faces, and what its capture and
/// conservation category say about lighting it.
#[derive(Debug, Clone)]
pub struct Artwork {
    /// Its name in commands and reports ("artwork" for a scene's single work).
    pub id: String,
    /// Centre of the artwork's surface (world, metres).
    pub center: DVec3,
    /// Unit normal into the room.
    pub normal: DVec3,
    /// Unit up, orthogonal to the normal.
    pub up: DVec3,
    /// Unit right, the world direction of image x: up × normal, or normal × up for a
    /// mirrored capture.
    pub right: DVec3,
    /// Width along `right`, metres (the bundled scenes' artwork: 0.8).
    pub width_m: f64,
    /// Height along `up`, metres.
    pub height_m: f64,
    /// The RTI file (.ptm or .rti), resolved beside the scene file and checked to exist.
    pub rti: Option<PathBuf>,
    /// The capture light's angular width as the artwork saw it, radians (a 50 mm flash at
    /// 1 m: about 3°, 0.05 rad).
    pub capture_angular_width_rad: Option<f64>,
    /// The capture light's illuminance at the artwork at normal incidence, lux, where
    /// known: relit values are in units of it (the pipeline takes 1 where it is absent).
    pub capture_illuminance_lux: Option<f64>,
    /// Overrides the RTI sidecar's encoding (sRGB or linear values).
    pub encoding: Option<crate::rti::Encoding>,
    /// The CIE 157 responsivity category ([`conservation_limits`]).
    pub conservation: Conservation,
    /// Hours on display per year, 0..8 784 (a museum open 8 h a day, 6 days a week: about
    /// 2 500).
    pub display_hours_per_year: f64,
    /// The most UV a lit fixture may carry, µW/lm (75 unless the scene says otherwise).
    pub uv_limit_uw_per_lm: f64,
    /// The least colour rendering index Ra a lit electric fixture should have (90 unless
    /// the scene says otherwise).
    pub cri_floor_ra: f64,
}

/// The UV limit of a scene that states none, µW/lm: the long-standing museum figure
/// (Thomson, *The Museum Environment*; CIE 157:2004 §4.3 asks for UV to be removed).
pub const DEFAULT_UV_LIMIT_UW_PER_LM: f64 = 75.0;

/// The colour rendering floor of a scene that states none, Ra.
pub const DEFAULT_CRI_FLOOR_RA: f64 = 90.0;

impl Artwork {
    /// [`on_wall`] of this work: the wall's horizontal, its hung width and height.
    pub fn on_wall(&self) -> (DVec3, f64, f64) {
        on_wall(self.normal, self.right, self.up, self.width_m, self.height_m)
    }

    /// The point at (s, t) ∈ [−½, ½]² of the artwork (s right, t up).
    pub fn point(&self, s: f64, t: f64) -> DVec3 {
        self.center + self.right * (s * self.width_m) + self.up * (t * self.height_m)
    }
}

/// How a track light's intensity varies with direction.
#[derive(Debug, Clone)]
pub enum Photometry {
    /// A smooth beam through its datasheet's beam (50 %) and field (10 %) angles.
    Beam(BeamModel),
    /// An IES LM-63 file's candela table, read once and shared.
    Ies(Arc<Ies>),
    /// The same intensity in every direction, candela (glTF point lights).
    Isotropic(f64),
}

impl Photometry {
    /// Intensity (cd) at angle `theta` from the axis in C-plane `phi` (radians).
    pub fn intensity_cd(&self, theta: f64, phi: f64) -> f64 {
        match self {
            Self::Beam(b) => b.intensity_cd(theta),
            Self::Ies(ies) => ies.intensity_cd(theta.to_degrees(), phi.to_degrees()),
            Self::Isotropic(cd) => *cd,
        }
    }
}

/// A fixture's emitter, in world coordinates.
#[derive(Debug, Clone)]
pub enum Light {
    /// A spot, wall-washer or projector on the track: a small disc with photometry.
    Track {
        /// Centre of the lamp's aperture (world, metres).
        position: DVec3,
        /// Unit aim direction (the photometric axis, C-plane θ = 0).
        aim: DVec3,
        /// Diameter of the lamp's visible disc, metres (an MR16 about 0.05).
        aperture_diameter_m: f64,
        /// Intensity by direction.
        photometry: Photometry,
        /// Multiplies the photometry's intensities.
        intensity_scale: f64,
    },
    /// A Lambertian emitter of uniform luminance: an LED panel, a light box.
    Area {
        /// Vertices, counter-clockwise seen from the front.
        polygon: Vec<DVec3>,
        /// Unit normal of the emitting (front) side.
        normal: DVec3,
        /// Luminance, cd/m² (an LED panel about 3 000 cd/m²).
        luminance_nits: f64,
        /// Whether the back emits as well.
        two_sided: bool,
    },
    /// A light from infinitely far: parallel rays of one illuminance.
    Distant {
        /// Unit direction the light travels.
        direction: DVec3,
        /// Illuminance on a surface facing the light, lux (sunlight about 100 000 lx).
        illuminance_lux: f64,
    },
    /// An opening to the sky.
    Skylight(Skylight),
}

/// A roof light or window: a rectangle of glazing through which a sky model (and, for a
/// clear sky, the sun) shines into the room.
#[derive(Debug, Clone)]
pub struct Skylight {
    /// The opening's corners (world, metres), counter-clockwise seen from the room.
    pub polygon: Vec<DVec3>,
    /// Unit normal into the room.
    pub normal: DVec3,
    /// The sky's luminance relative to its zenith.
    pub sky: SkyShape,
    /// Zenith luminance, cd/m² (an overcast sky about 3 000 cd/m²).
    pub zenith_nits: f64,
    /// Toward the sun and its direct normal illuminance (clear sky only).
    pub sun: Option<(DVec3, f64)>,
    /// Glazing transmittance, 0..1 (clear double glazing about 0.75).
    pub transmittance: f64,
    /// Diffusing glazing: the opening glows as a Lambertian area of luminance τ·E_h/π.
    pub diffusing: bool,
}

impl Skylight {
    /// Horizontal illuminance outside: sky plus sun.
    pub fn horizontal_lux(&self) -> f64 {
        let sky = self.zenith_nits * self.sky.horizontal_illuminance_per_zenith_nit();
        let sun = self.sun.map_or(0.0, |(d, e)| e * d.y.max(0.0));
        sky + sun
    }
}

/// One fixture of the scene: its emitter, colour, state and power.
#[derive(Debug, Clone)]
pub struct Fixture {
    /// Unique within the scene; presets refer to it.
    pub id: String,
    /// Shown in the app and on boards.
    pub name: String,
    /// Switched on.
    pub on: bool,
    /// Fraction of full output, 0..1.
    pub dimming: f64,
    /// Linear RGB of unit luminance.
    pub color: DVec3,
    /// Electrical power at full output, watts (an LED track spot about 12 W), where known.
    pub power_w: Option<f64>,
    /// Its UV content and colour rendering, where known.
    pub quality: LightQuality,
    /// The emitter.
    pub light: Light,
}

/// What a fixture's spectrum means for the work: its UV content and colour rendering,
/// each where known (the fixture's own figure, else its library type's, else its IES
/// file's `[_UV]`, `[_CRI]`, `[_R9]` keywords).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LightQuality {
    /// Ultraviolet content, µW per lumen.
    pub uv_uw_per_lm: Option<f64>,
    /// General colour rendering index Ra.
    pub cri_ra: Option<f64>,
    /// Special colour rendering index R9 (saturated red).
    pub cri_r9: Option<f64>,
}

impl Light {
    /// Daylight (skylights and distant lights): what the sun and sky give, drawing no
    /// power, following the sun through the year.
    pub fn is_daylight(&self) -> bool {
        matches!(self, Light::Skylight(_) | Light::Distant { .. })
    }
}

impl Fixture {
    /// The factor on its photometry: 0 when off.
    pub fn output(&self) -> f64 {
        if self.on {
            self.dimming
        } else {
            0.0
        }
    }
}

/// A place on the Earth and the world's north there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Degrees north of the equator.
    pub latitude_deg: f64,
    /// Degrees east of Greenwich.
    pub longitude_deg: f64,
    /// Unit horizontal world direction of north.
    pub north: DVec3,
}

/// A diffuse rectangle of the room (for the bounce): `corner + u·edge_u + v·edge_v` for
/// u, v ∈ [0, 1], its front facing `edge_u × edge_v`.
#[derive(Debug, Clone)]
pub struct Surface {
    /// `floor`, `wall -x`, or the name in the file.
    pub name: String,
    /// One corner (world, metres).
    pub corner: DVec3,
    /// The first edge from the corner, metres.
    pub edge_u: DVec3,
    /// The second edge from the corner, metres.
    pub edge_v: DVec3,
    /// Diffuse reflectance, 0..1 (a white gallery wall about 0.8).
    pub reflectance: f64,
}

/// A calculation surface: a rectangle with a grid of `cols × rows` points at its cells'
/// centres, where illuminance is reported.
#[derive(Debug, Clone)]
pub struct CalcSurface {
    /// Its name (`vitrine lux --surface NAME`).
    pub name: String,
    /// One corner (world, metres).
    pub corner: DVec3,
    /// The first edge from the corner, metres (the grid's columns run along it).
    pub edge_u: DVec3,
    /// The second edge, metres (the grid's rows).
    pub edge_v: DVec3,
    /// The unit normal the illuminance is taken on: `edge_u × edge_v`, normalised.
    pub normal: DVec3,
    /// Points along `edge_u`.
    pub cols: usize,
    /// Points along `edge_v`.
    pub rows: usize,
}

impl CalcSurface {
    /// The centre of cell (`i`, `j`).
    pub fn point(&self, i: usize, j: usize) -> DVec3 {
        self.corner
            + self.edge_u * ((i as f64 + 0.5) / self.cols as f64)
            + self.edge_v * ((j as f64 + 0.5) / self.rows as f64)
    }

    /// Every grid point, row by row (`j` outer).
    pub fn points(&self) -> Vec<DVec3> {
        (0..self.rows).flat_map(|j| (0..self.cols).map(move |i| self.point(i, j))).collect()
    }
}

/// A validated scene: the room, the artwork and its fixtures, in the types the pipeline
/// uses, with the document it came from.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file it was read from.
    pub path: PathBuf,
    /// Shown in the app and on boards.
    pub name: String,
    /// The room's diffuse surfaces (empty: no bounce).
    pub room: Vec<Surface>,
    /// The artwork being lit: the one selected of `artworks` (the first unless
    /// [`Scene::with_artwork`] chose another).
    pub artwork: Artwork,
    /// Every work of the scene, in the file's order.
    pub artworks: Vec<Artwork>,
    /// The index of `artwork` in `artworks`.
    pub selected: usize,
    /// The calculation surfaces, in the file's order.
    pub surfaces: Vec<CalcSurface>,
    /// Where the building stands (the scene's `site`, else the first sun given by its
    /// position); `None` where neither is given.
    pub site: Option<Site>,
    /// Every fixture, in the file's order (off ones too).
    pub fixtures: Vec<Fixture>,
    /// Mistakes the scene seems to hold though it is valid, one line each naming the
    /// fixture and what is wrong: a fixture outside the room or behind the artwork's wall,
    /// a spot whose field misses the artwork, an artwork off its wall, a capture whose
    /// pixel aspect differs from width / height by more than 5 %.
    pub warnings: Vec<String>,
    /// The document as read, for saving.
    pub document: SceneFile,
}

/// Parse `bytes` of the file at `path` as JSON of type `T`; a syntax error or an unknown
/// field names the JSON path, line and column. Anything but whitespace after the JSON
/// value is refused (naming its line and column), so that a save cannot silently drop it.
pub fn parse_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    bytes: &[u8],
) -> Result<T, SceneError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let at = e.path().to_string();
        let inner = e.into_inner();
        SceneError::Syntax {
            file: path.to_path_buf(),
            message: format!(
                "{}line {} column {}: {inner}",
                if at == "." { String::new() } else { format!("{at}: ") },
                inner.line(),
                inner.column()
            ),
        }
    })?;
    de.end().map_err(|e| SceneError::Syntax {
        file: path.to_path_buf(),
        message: format!(
            "line {} column {}: trailing data after the JSON document; remove it (or \
             merge it into the document)",
            e.line(),
            e.column()
        ),
    })?;
    Ok(value)
}

impl Scene {
    /// Fixtures giving light (on, dimmed above zero).
    pub fn fixtures_on(&self) -> usize {
        self.fixtures.iter().filter(|f| f.output() > 0.0).count()
    }

    /// Electrical power of the electric fixtures giving light (track and area lights;
    /// daylight draws none), dimmed (W; dimming taken as linear in power), and whether
    /// every one of them states its power.
    pub fn power_w(&self) -> (f64, bool) {
        let on = self.fixtures.iter().filter(|f| f.output() > 0.0 && !f.light.is_daylight());
        let all_known = on.clone().all(|f| f.power_w.is_some());
        // `+ 0.0`: an empty f64 sum is −0.0, which would print as "-0.0 W".
        (on.filter_map(|f| f.power_w.map(|p| p * f.dimming)).sum::<f64>() + 0.0, all_known)
    }

    /// Write the scene document atomically (temporary file, fsync, rename, under the
    /// folder's lock; through a symlink, to its target) in its canonical form
    /// ([`document_bytes`]). If it cannot be serialised, nothing is written and the file at
    /// `path` is left as it was. This overwrites whatever is there: a document read from
    /// `path` is saved with [`Self::save_document_if_unchanged`] or [`Self::update_document`].
    pub fn save_document(document: &SceneFile, path: &Path) -> Result<(), SceneError> {
        let bytes = serialise(document, path)?;
        fsutil::write_atomic(path, &bytes)?;
        Ok(())
    }

    /// Load and validate the scene at `path`, with the file as read, for a later
    /// [`Self::save_document_if_unchanged`].
    pub fn load_with_snapshot(path: &Path) -> Result<(Self, fsutil::Snapshot), SceneError> {
        let (bytes, snapshot) = fsutil::read_snapshot(path)?;
        let document: SceneFile = parse_json(path, &bytes)?;
        Ok((Self::from_document(path, document)?, snapshot))
    }

    /// [`Self::save_document`], only if the file at `path` is still what `expected` says
    /// was read from it (compared under the folder's lock): else nothing is written and the
    /// error ([`SceneError::Changed`]) says so. Returns the snapshot of the file as saved.
    pub fn save_document_if_unchanged(
        document: &SceneFile,
        path: &Path,
        expected: &fsutil::Snapshot,
    ) -> Result<fsutil::Snapshot, SceneError> {
        let bytes = serialise(document, path)?;
        fsutil::save_if_unchanged(path, expected, &bytes).map_err(|e| match e {
            fsutil::SaveError::File(e) => SceneError::File(e),
            fsutil::SaveError::Changed { path } => SceneError::Changed { file: path },
        })
    }

    /// Read the scene at `path`, validate it, `edit` its document, validate the result and
    /// write it back, all under one lock of the folder, so that two updates at once (two
    /// `vitrine preset` runs) both land. Any error leaves the file as it was. Returns the
    /// document saved.
    pub fn update_document(
        path: &Path,
        edit: impl FnOnce(&mut SceneFile) -> Result<(), SceneError>,
    ) -> Result<SceneFile, SceneError> {
        fsutil::update(path, |bytes| {
            let document: SceneFile = parse_json(path, bytes)?;
            let mut doc = Self::from_document(path, document)?.document;
            edit(&mut doc)?;
            // Validate before anything touches the file.
            Self::from_document(path, doc.clone())?;
            Ok::<_, SceneError>((serialise(&doc, path)?, doc))
        })
    }
}

/// [`document_bytes`], its failure as the error of a save to `path`.
fn serialise(document: &SceneFile, path: &Path) -> Result<Vec<u8>, SceneError> {
    document_bytes(document)
        .map_err(|e| SceneError::Serialise { file: path.to_path_buf(), message: e.to_string() })
}

/// The canonical bytes of a scene document: pretty JSON and a final newline, so save →
/// load → save is byte-identical. Fails (rather than giving empty bytes) where the
/// document cannot be written as JSON.
pub fn document_bytes(document: &SceneFile) -> Result<Vec<u8>, serde_json::Error> {
    let mut bytes = serde_json::to_vec_pretty(document)?;
    bytes.push(b'\n');
    Ok(bytes)
}
