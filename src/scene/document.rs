//! The scene file `*.scene.json` as written on disk: serde types with
//! `deny_unknown_fields`, from which scenes/schema.json is generated (schemars). Units:
//! metres, candela, cd/m² (nits), lux, lumens, kelvin; angles in degrees. World frame
//! right-handed, +Y up, as glTF. [`super::model`] validates these into the typed scene.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A point or direction in world space, metres.
pub type Vec3File = [f64; 3];

/// A whole scene file: the room, the artwork, the fixtures and the named presets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Shown in the app and on boards.
    pub name: String,
    /// Free text for the people who use the scene; Vitrine does not interpret it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Where the building stands: the annual daylight exposure follows the sun over it
    /// through the year. Without it, the first sun given by `position` stands for the
    /// site; with neither, daylight counts at its design level for every display hour.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub site: Option<SiteFile>,
    /// Room surfaces with diffuse reflectance (for inter-reflection); none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub room: Option<RoomFile>,
    /// The one artwork being lit: where it hangs, its RTI and its conservation category
    /// (a scene of one work; `artworks` holds several).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub artwork: Option<ArtworkFile>,
    /// The works of a wall or a room, each with its `id`; give this or `artwork`, not both.
    /// The first is the one lit where a command is not told which (`--artwork ID`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub artworks: Vec<ArtworkFile>,
    /// Planes whose illuminance is reported (the artwork wall, the floor for circulation,
    /// a work plane): a grid over each with its minimum, mean, maximum and uniformity.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub calculation_surfaces: Vec<CalcSurfaceFile>,
    /// Every light source of the scene, daylight included, each as it is without a preset.
    pub fixtures: Vec<FixtureFile>,
    /// Named lighting states.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub presets: Vec<PresetFile>,
}

/// A building's place on the Earth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SiteFile {
    /// Degrees north of the equator, −90..90 (Florence: 43.77).
    pub latitude_deg: f64,
    /// Degrees east of Greenwich, −180..180 (Florence: 11.25).
    pub longitude_deg: f64,
    /// The world direction of north (horizontal); −Z by default, so east is +X.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub north: Option<Vec3File>,
}

/// The room's reflecting surfaces, which give the one bounce of inter-reflection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum RoomFile {
    /// An axis-aligned box room: floor, ceiling and four walls.
    Box {
        /// The corner with the smallest x, y and z, metres (usually on the floor).
        min: Vec3File,
        /// The opposite corner, metres; larger than `min` on every axis.
        max: Vec3File,
        /// Diffuse reflectance 0..1 of walls (a white gallery wall is about 0.8).
        wall_reflectance: f64,
        /// Diffuse reflectance 0..1 of the floor (typically 0.2 to 0.3).
        floor_reflectance: f64,
        /// Diffuse reflectance 0..1 of the ceiling (white paint about 0.8).
        ceiling_reflectance: f64,
    },
    /// Individual rectangles.
    Surfaces(Vec<SurfaceFile>),
}

/// One reflecting rectangle of a room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SurfaceFile {
    /// A label for messages and the app ("north wall").
    pub name: String,
    /// One corner, and the two edges from it (metres); the front faces `edge_u × edge_v`.
    pub corner: Vec3File,
    /// The first edge from `corner`, metres (its length is the rectangle's side).
    pub edge_u: Vec3File,
    /// The second edge from `corner`, metres; at right angles to `edge_u`.
    pub edge_v: Vec3File,
    /// Diffuse reflectance 0..1 (white wall about 0.8, dark grey fabric 0.1).
    pub reflectance: f64,
}

/// The artwork: a flat rectangle in the world carrying an RTI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArtworkFile {
    /// The work's name in commands (`--artwork ID`), messages and reports; required in
    /// `artworks`, "artwork" where absent from a single `artwork`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// Centre of the artwork's surface, metres.
    pub center: Vec3File,
    /// Unit normal pointing into the room.
    pub normal: Vec3File,
    /// The artwork's up direction (its image y axis); made orthogonal to `normal`, so it
    /// need only not be parallel to it.
    pub up: Vec3File,
    /// Width along the image's x axis (`up × normal`), metres (the bundled icon: 0.8).
    pub width_m: f64,
    /// Height along `up`, metres.
    pub height_m: f64,
    /// The capture is mirror-imaged: its image x runs along `normal × up`, not
    /// `up × normal` (a capture flipped left to right). It is lit in that frame and shown
    /// flipped back, as it hangs.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirrored: bool,
    /// The RTI, relative to the scene file: a `.ptm`, an HSH `.rti`, or a folder in
    /// Relight's web format (`info.json` and its planes, or that `info.json`); or a plain
    /// photograph (`.jpg`, `.png`, `.tif`), relit as a flat diffuse surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rti: Option<String>,
    /// What is known about the light the RTI was captured under; nothing by default.
    #[serde(default)]
    pub capture: CaptureFile,
    /// The artwork's light responsivity (CIE 157:2004), which sets its illuminance and
    /// exposure limits: `low` for oil and tempera paintings, `medium` for watercolours,
    /// prints, drawings and textiles, `high` for silk and fugitive colorants.
    pub conservation: Conservation,
    /// Hours on display per year (a museum open 8 h a day, 6 days a week: about 2 500).
    /// Daylight is counted over them spread evenly through the year, centred on solar noon.
    pub display_hours_per_year: f64,
    /// The most ultraviolet a lit fixture may carry, µW per lumen; 75 when absent (the
    /// long-standing museum figure; UV-filtered sources give under 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uv_limit_uw_per_lm: Option<f64>,
    /// The least colour rendering index (Ra) a lit electric fixture should have; 90 when
    /// absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cri_floor_ra: Option<f64>,
}

/// A calculation surface: a named rectangle with a grid of points where illuminance is
/// computed from every fixture (direct, plus one bounce where the room reflects).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CalcSurfaceFile {
    /// Its name in commands (`vitrine lux --surface NAME`) and reports: "floor".
    pub name: String,
    /// Which plane.
    pub plane: CalcPlaneFile,
    /// Grid spacing, metres (0.25 by default); points sit at the cells' centres, at most
    /// 200 a side.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing_m: Option<f64>,
}

/// The plane of a calculation surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum CalcPlaneFile {
    /// The room box's floor, facing up (needs `room.box`).
    Floor,
    /// A horizontal plane across the room box at this height above its floor, metres,
    /// facing up (a desk or a showcase top: 0.75 to 0.85).
    WorkPlane {
        /// Height above the floor, metres.
        height_m: f64,
    },
    /// The wall the first artwork (or the one named) hangs on, across the room box, facing
    /// into the room, a few millimetres in front of the wall.
    Wall {
        /// The artwork whose wall it is; the first where absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        artwork: Option<String>,
    },
    /// Any rectangle: a corner and two edges (metres); it faces `edge_u × edge_v`.
    Rectangle {
        /// One corner, metres.
        corner: Vec3File,
        /// The first edge from `corner`, metres.
        edge_u: Vec3File,
        /// The second edge from `corner`, metres; at right angles to `edge_u`.
        edge_v: Vec3File,
    },
}

/// The RTI capture's light, where known: it fixes the scale of the relit images.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaptureFile {
    /// Measured angular width of the capture light as the artwork saw it, degrees
    /// (a 50 mm flash at 1 m: about 3°).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_angular_width_deg: Option<f64>,
    /// The capture light's illuminance at the artwork at normal incidence, lux.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub illuminance_lux: Option<f64>,
    /// Overrides the RTI sidecar's encoding.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoding: Option<crate::rti::Encoding>,
}

/// The responsivity categories of CIE 157:2004, *Control of damage to museum objects by
/// optical radiation*, Table 4.3: how fast an object's materials fade or change under light,
/// which sets the illuminance and the annual exposure it may receive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Conservation {
    /// Highly responsive: silk, highly fugitive colorants and dyes, most graphic art
    /// (newspapers and other poor papers), some photographs. 50 lx and 15 000 lx·h a year.
    High,
    /// Medium responsivity: watercolours, prints and drawings, manuscripts, textiles and
    /// costumes, tapestries, most natural-history objects (botanical specimens, fur,
    /// feathers), wallpapers. 50 lx and 150 000 lx·h a year.
    Medium,
    /// Low responsivity: oil and tempera paintings, fresco, undyed leather and wood, horn,
    /// bone, ivory, lacquerware, some plastics. 200 lx and 600 000 lx·h a year.
    Low,
    /// Irresponsive: metal, stone, most glass, ceramics, enamel, most minerals. No limit
    /// from light (heat and UV still matter).
    None,
}

/// One light source: a track light, an area light, a distant light or a skylight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FixtureFile {
    /// Unique within the scene; presets refer to it.
    pub id: String,
    /// Shown in the app, on boards and in reports ("Spot over the icon").
    pub name: String,
    /// Whether it is lit without a preset; true when absent.
    #[serde(default = "yes")]
    pub on: bool,
    /// 0..1 of full output.
    #[serde(default = "one")]
    pub dimming: f64,
    /// The light's colour; white (equal linear RGB) when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<ColorFile>,
    /// Electrical power in watts, where known (boards total it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power_w: Option<f64>,
    /// Ultraviolet content, µW per lumen (radiant power below 400 nm per lumen), where
    /// known; else the library type's or the IES file's `[_UV]` figure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uv_uw_per_lm: Option<f64>,
    /// General colour rendering index Ra (CIE 13.3), 0..100, where known; else the
    /// library type's or the IES file's `[_CRI]` (or `[_RA]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cri_ra: Option<f64>,
    /// Special colour rendering index R9 (saturated red), at most 100 (a poor source's can
    /// be far below 0; −500 is the least accepted), where known; else the library type's
    /// or the IES file's `[_R9]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cri_r9: Option<f64>,
    /// What kind of source it is, where, and how much light it gives.
    pub light: LightFile,
}

fn yes() -> bool {
    true
}
fn one() -> f64 {
    1.0
}

/// A fixture's colour; either form keeps the photometry's luminous quantities unchanged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum ColorFile {
    /// Correlated colour temperature, kelvin (halogen 3 000 K, daylight 6 500 K).
    CctK(f64),
    /// Linear Rec. 709 RGB, scaled so that luminance is unchanged.
    Rgb(Vec3File),
}

/// The kinds of light source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum LightFile {
    /// A spot or wall-washer on a track: a small aimed source with a photometric beam.
    Track(TrackFile),
    /// A flat emitter of uniform luminance (LED panel, lightbox, glTF emissive mesh).
    Area(AreaFile),
    /// A source at infinity (the sun without a sky, a glTF directional light).
    Distant(DistantFile),
    /// A rectangular opening to the sky (roof light, window), optionally with the sun.
    Skylight(SkylightFile),
}

/// A track light: position, aim, aperture and photometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackFile {
    /// The lamp's position (centre of its aperture), metres.
    pub position: Vec3File,
    /// Where it points: a point (metres) or a direction.
    pub aim: AimFile,
    /// Diameter of the lamp's visible disc (its aperture), metres (an MR16 about 0.05).
    pub aperture_diameter_m: f64,
    /// Its intensity distribution, in candela: a beam model, an IES file or a library type.
    pub photometry: PhotometryFile,
    /// Multiplies the photometry's intensities (EXT_lights_ies `multiplier`; a lamp of
    /// higher output in the same optic). 1 when absent.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub intensity_scale: f64,
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// Where a track light points: the axis of its photometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum AimFile {
    /// A world point the beam's axis passes through, metres (usually the artwork's centre);
    /// must differ from the light's position.
    Point(Vec3File),
    /// A world direction the light shines along (from the lamp outward); need not be unit
    /// length.
    Direction(Vec3File),
}

/// A track light's intensity distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum PhotometryFile {
    /// A smooth beam through two measured points of its profile.
    Beam(BeamFile),
    /// An IES LM-63 file, relative to the scene file.
    Ies(String),
    /// A EULUMDAT file (`.ldt`), relative to the scene file.
    Ldt(String),
    /// A fixture type of the library (`fixtures.json` in the scene file's folder), by id.
    Library(String),
    /// The same intensity in every direction, candela (glTF point lights).
    IsotropicCd(f64),
}

impl PhotometryFile {
    /// The photometry of a file, by its extension: `{"ldt": …}` for `.ldt`, else
    /// `{"ies": …}`.
    pub fn of_file(path: &str) -> Self {
        if crate::scene::ies::is_ldt(std::path::Path::new(path)) {
            Self::Ldt(path.to_string())
        } else {
            Self::Ies(path.to_string())
        }
    }
}

/// A smooth rotationally symmetric beam through two points of a datasheet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BeamFile {
    /// On-axis intensity, candela (a 35 W halogen 24° spot: about 7 400 cd).
    pub peak_cd: f64,
    /// Full angle where the intensity is 50 % of peak, degrees, between 0 and 180 (24 for a narrow
    /// spot).
    pub beam_angle_deg: f64,
    /// Full angle where the intensity is 10 % of peak, degrees; larger than
    /// `beam_angle_deg` (about 40 for a 24° spot).
    pub field_angle_deg: f64,
}

/// A flat area light.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AreaFile {
    /// Its outline in its plane.
    pub shape: AreaShape,
    /// Centre, metres.
    pub center: Vec3File,
    /// The emitting side's normal.
    pub normal: Vec3File,
    /// In-plane up direction (orients rectangles).
    pub up: Vec3File,
    /// How bright it is: luminance, or total flux.
    pub emission: EmissionFile,
    /// Emits from both faces (a hanging lightbox); false: only toward `normal`.
    #[serde(default)]
    pub two_sided: bool,
}

/// The outline of an area light.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum AreaShape {
    /// Width (along up × normal) and height (along up), metres.
    Rectangle {
        /// Side along `up × normal`, metres (a 600 × 600 mm ceiling panel: 0.6).
        width_m: f64,
        /// Side along `up`, metres.
        height_m: f64,
    },
    /// A disc centred on `center`.
    Disc {
        /// Diameter, metres (a round downlight diffuser about 0.2).
        diameter_m: f64,
    },
    /// A planar convex polygon, world-space vertices in metres, counter-clockwise seen from
    /// the front (glTF emissive triangles); `normal` must be its normal, `center` and `up`
    /// are not used.
    Polygon {
        /// At least three coplanar vertices, metres, counter-clockwise seen from the front.
        vertices: Vec<Vec3File>,
    },
}

/// An area light's output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum EmissionFile {
    /// Luminance, cd/m² (an LED panel: about 3 000 cd/m²).
    LuminanceNits(f64),
    /// Total flux, lumens, spread as a Lambertian emitter (L = Φ / (π A) per face; a
    /// 600 × 600 mm LED panel gives about 3 000 lm).
    FluxLm(f64),
}

/// A light at infinity: parallel rays of one illuminance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DistantFile {
    /// Direction the light travels (glTF directional lights shine down their −Z).
    pub direction: Vec3File,
    /// Illuminance on a surface facing the light, lux (sunlight: about 100 000 lx).
    pub illuminance_lux: f64,
}

/// A rectangular opening through which the sky (and the sun) lights the room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SkylightFile {
    /// Centre of the opening, metres.
    pub center: Vec3File,
    /// Normal pointing into the room (down, for a roof light).
    pub normal: Vec3File,
    /// In-plane up direction of the rectangle.
    pub up: Vec3File,
    /// Side along `up × normal`, metres (the bundled skylit room's: 1.5).
    pub width_m: f64,
    /// Side along `up`, metres.
    pub height_m: f64,
    /// The sky seen through the opening.
    pub sky: SkyFile,
    /// Glazing transmittance 0..1 (clear double glazing about 0.75).
    pub transmittance: f64,
    /// Diffusing glazing: the opening glows as a Lambertian area of luminance τ·E_h/π.
    #[serde(default)]
    pub diffusing: bool,
}

/// A sky: its luminance distribution, its level, and the sun.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SkyFile {
    /// How luminance varies over the sky.
    pub model: SkyModel,
    /// How bright the sky is.
    pub level: SkyLevel,
    /// The sun: required by the clear sky, optional with the others.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun: Option<SunFile>,
}

/// Sky luminance distributions, each relative to the zenith's luminance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SkyModel {
    /// The same luminance in every direction above the horizon.
    Uniform,
    /// CIE standard overcast sky: L(γ) = L_z (1 + 2 sin γ) / 3.
    CieOvercast,
    /// CIE clear sky (CIE 1973, Kittler), with the sun.
    CieClear,
}

/// A sky's level, given either way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum SkyLevel {
    /// Zenith luminance, cd/m² (overcast: about 3 000 cd/m²).
    ZenithNits(f64),
    /// Horizontal illuminance from the sky alone, lux (overcast: about 10 000 lx).
    HorizontalLux(f64),
}

/// The sun: give exactly one of `direction` and `position`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SunFile {
    /// Direction toward the sun (world, +Y up).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<Vec3File>,
    /// Where and when: the sun's direction is computed (suncalc's algorithm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<SunPositionFile>,
    /// Direct illuminance at normal incidence, lux (clear noon: about 90 000 lx).
    pub normal_illuminance_lux: f64,
}

/// A place and time, from which the sun's direction is computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SunPositionFile {
    /// Degrees north of the equator, −90..90 (Florence: 43.77).
    pub latitude_deg: f64,
    /// Degrees east of Greenwich, −180..180 (Florence: 11.25).
    pub longitude_deg: f64,
    /// RFC 3339 date-time in UTC, e.g. "2026-06-21T12:00:00Z".
    pub datetime_utc: String,
    /// The world direction of north (horizontal); −Z by default, so east is +X.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub north: Option<Vec3File>,
}

/// A named lighting state: changes to some fixtures on top of the scene's own state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PresetFile {
    /// Unique within the scene; `--preset NAME` and boards name it.
    pub name: String,
    /// Fixtures this preset changes, by id; fixtures not named keep their scene state.
    #[serde(default)]
    pub fixtures: std::collections::BTreeMap<String, PresetFixtureFile>,
}

/// What a preset changes in one fixture; fields left out keep the fixture's own value.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PresetFixtureFile {
    /// Switch it on or off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on: Option<bool>,
    /// A new dimming level, 0..1 of full output.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dimming: Option<f64>,
    /// A new aim for track lights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aim: Option<AimFile>,
}

impl SceneFile {
    /// The scene's works in file order: the one `artwork`, or every one of `artworks`.
    pub fn artwork_files(&self) -> impl Iterator<Item = &ArtworkFile> {
        self.artwork.iter().chain(self.artworks.iter())
    }

    /// Work `i` of [`Self::artwork_files`], where it exists.
    pub fn artwork_file(&self, i: usize) -> Option<&ArtworkFile> {
        self.artwork_files().nth(i)
    }

    /// Work `i` of [`Self::artwork_files`], to edit.
    pub fn artwork_file_mut(&mut self, i: usize) -> Option<&mut ArtworkFile> {
        self.artwork.iter_mut().chain(self.artworks.iter_mut()).nth(i)
    }

    /// The JSON path of work `i`: `artwork` or `artworks[i]`.
    pub fn artwork_path(&self, i: usize) -> String {
        if self.artwork.is_some() {
            "artwork".to_string()
        } else {
            format!("artworks[{i}]")
        }
    }
}

/// The JSON Schema of scene files, as committed at scenes/schema.json.
pub fn schema_json() -> String {
    let schema = schemars::schema_for!(SceneFile);
    let mut s = serde_json::to_string_pretty(&schema).unwrap_or_default();
    s.push('\n');
    s
}
