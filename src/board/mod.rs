//! Preview boards: the presets of a scene side by side on one sheet, for the meetings where
//! curators, conservators and designers choose a layout.
//!
//! One panel per preset: the artwork relit at one common exposure (so brightness
//! differences show), the environment map at its centre with sampled lights as dots, the
//! plan of the fixtures, and the figures that decide — lux at the centre, minimum, maximum,
//! uniformity, the annual exposure against the CIE 157 category's limit, fixtures on and
//! electrical power — with the relighting method's error against `reference` as
//! [`crate::report::method_error`] measures it. A title block names the scene, the artwork,
//! the date, the method and its error.
//!
//! [`build`] lights every panel (the slow part: rasterising, sums, the reference);
//! [`draw::render`] lays the sheet out and draws it with a real font (egui's Ubuntu Light,
//! rasterised by [`text::Type`] with `ab_glyph`, not by plotters), A3 landscape at 300 dpi
//! by default; [`write()`] saves it as PNG or PDF (the raster with an invisible text layer,
//! so the PDF is searchable) with the figures beside it as `BOARD.json`. The lux figures
//! are `vitrine lux`'s, preset by preset ([`LUX_GRID`]).

pub mod draw;
pub mod isolux;
pub mod pdf;
pub mod text;

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::color::adapt::{Adaptation, Cat};
use crate::fsutil::FileError;
use crate::relight::frame::{ArtworkFrame, Hang};
use crate::relight::pipeline::{self, PipelineError};
use crate::relight::{self, Exposure, Method, RelightError};
use crate::report::metrics::Errors;
use crate::rti::{pyramid, Encoding, Rti, RtiFile};
use crate::sampling::DirLight;
use crate::scene::lux::{AnnualExposure, ArtworkPoint, LuxReport, Verdict};
use crate::scene::model::{Light, SceneError};
use crate::scene::Scene;

/// The lux grid of every panel's figures: `vitrine lux`'s default, so a panel's figures are
/// that command's for its preset.
pub const LUX_GRID: (usize, usize) = crate::scene::lux::DEFAULT_GRID;
/// A3 landscape at 300 dpi.
pub const A3_300DPI: (usize, usize) = (4961, 3508);
/// Print resolution the page size is given at (pixels per inch).
pub const DPI: f64 = 300.0;
/// Pixels on the longer side of the grid the method's error is measured on (the report's).
pub const ERROR_SIDE: usize = crate::report::METHOD_ERROR_SIDE;
/// Lights drawn as dots on each environment thumbnail.
pub const THUMBNAIL_LIGHTS: usize = 48;

/// Why a board could not be built or written.
#[derive(Debug, thiserror::Error)]
pub enum BoardError {
    /// A preset asked for does not exist, or applying it gave an invalid scene.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Relighting a panel failed, or the pipeline gave no map or image to draw.
    #[error(transparent)]
    Relight(#[from] RelightError),
    /// The lighting settings could not be resolved for this scene and artwork.
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
    /// Writing the board or its `BOARD.json` failed.
    #[error(transparent)]
    File(#[from] FileError),
    /// The output path ends in neither `.png` nor `.pdf`.
    #[error("{}: write the board as .png or .pdf", .0.display())]
    Format(PathBuf),
    /// Laying out, drawing or encoding the sheet failed.
    #[error("{}: drawing the board failed ({why})", path.display())]
    Draw {
        /// The board (or sidecar) being written.
        path: PathBuf,
        /// What failed: the font, the drawing backend, the PNG or JSON encoder.
        why: String,
    },
    /// The options ask for no panel: no presets named, none asked for.
    #[error("{}: {why}", scene.display())]
    Options {
        /// The scene file the board is of.
        scene: PathBuf,
        /// What to ask for instead.
        why: String,
    },
}

/// The exposure the panels share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoardExposure {
    /// This illuminance (lux) shows as the capture's level on every panel; `None`: the
    /// median of the panels' centres.
    Common(Option<f64>),
    /// Each panel exposed for its own centre (brightness differences hidden).
    PerPanel,
}

/// What a board shows and how it lights.
#[derive(Debug, Clone)]
pub struct BoardOptions {
    /// The lighting states, one panel each (`None`: the scene as saved).
    pub presets: Vec<Option<String>>,
    /// The exposure the panels share.
    pub exposure: BoardExposure,
    /// Panels per row (default: all in one row up to four, then two rows, ...).
    pub columns: Option<usize>,
    /// How the panels are lit, over the one pipeline's defaults ([`pipeline::Overrides`];
    /// its exposure is the board's, above).
    pub lighting: pipeline::Overrides,
    /// Page in pixels (at [`DPI`]).
    pub page: (usize, usize),
    /// Printed in the title block (see [`date_now`]).
    pub date: String,
    /// The units the sheet shows figures in (`BOARD.json` stays SI).
    pub units: crate::units::Units,
    /// Where a work's capture is of a kind the method asked for does not apply to (an HSH
    /// beside PTMs), relight it by that method's nearest for its kind
    /// ([`Method::applicable`]) rather than refuse it: the app's boards of every work.
    pub nearest_method: bool,
}

impl Default for BoardOptions {
    fn default() -> Self {
        Self {
            presets: Vec::new(),
            exposure: BoardExposure::Common(None),
            columns: None,
            lighting: pipeline::Overrides::default(),
            page: A3_300DPI,
            date: date_now(),
            units: crate::units::Units::Metric,
            nearest_method: false,
        }
    }
}

/// Now (UTC, to the minute), or `SOURCE_DATE_EPOCH` where it is set, so a board can be
/// made reproducibly.
pub fn date_now() -> String {
    let t = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
        .map(|s| std::time::UNIX_EPOCH + std::time::Duration::from_secs(s))
        .unwrap_or_else(std::time::SystemTime::now);
    let s = humantime::format_rfc3339_seconds(t).to_string();
    // 2026-12-12T20:31:35Z → 2026-12-12 20:31 UTC
    format!("{} {} UTC", &s[..10], &s[11..16])
}

/// What the plan shows of one fixture, in plan coordinates (world x, world z; metres).
#[derive(Debug, Clone)]
pub enum PlanShape {
    /// A track light and where its aim meets the artwork's plane (or a metre along it).
    Track {
        /// The lamp's position on the plan.
        at: (f64, f64),
        /// Where its aim meets the artwork's plane, or a metre along the aim where it
        /// points away from it (at most 50 m from the lamp).
        aim_to: (f64, f64),
    },
    /// An area light or skylight opening, projected onto the floor.
    Area {
        /// Its polygon's vertices on the plan, in order.
        outline: Vec<(f64, f64)>,
        /// True for a skylight opening, false for an area light.
        sky: bool,
    },
    /// Distant light: no place in the room.
    Distant,
}

/// One fixture on the plan.
#[derive(Debug, Clone)]
pub struct PlanFixture {
    /// The fixture's `id` in the scene file.
    pub id: String,
    /// Its output as a fraction of full, 0..1: the dimming level, 0 when off.
    pub output: f64,
    /// What to draw, and where.
    pub shape: PlanShape,
}

/// A work's footprint on the plan: its left end and right end (x, z), metres.
pub type Footprint = ((f64, f64), (f64, f64));

/// The plan of one lighting state.
#[derive(Debug, Clone)]
pub struct Plan {
    /// (min x, min z), (max x, max z) of what is drawn.
    pub bounds: ((f64, f64), (f64, f64)),
    /// Room surfaces projected onto the floor.
    pub room: Vec<Vec<(f64, f64)>>,
    /// The artwork's horizontal extent through its centre, left end then right end (its
    /// footprint on the plan).
    pub artwork: ((f64, f64), (f64, f64)),
    /// The scene's other works, by id, with their footprints as `artwork`'s.
    pub others: Vec<(String, Footprint)>,
    /// Every fixture of the scene, in scene order, off ones included.
    pub fixtures: Vec<PlanFixture>,
}

fn xz(p: DVec3) -> (f64, f64) {
    (p.x, p.z)
}

impl Plan {
    /// The plan of `scene` as lit: bounded 0.7 m around the artwork and fixtures, cut to
    /// the room (with 0.3 m to spare) where it has one.
    pub fn of(scene: &Scene) -> Self {
        let a = &scene.artwork;
        let bounds_of = |pts: &mut dyn Iterator<Item = (f64, f64)>| {
            pts.fold(
                ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY)),
                |(lo, hi), p| ((lo.0.min(p.0), lo.1.min(p.1)), (hi.0.max(p.0), hi.1.max(p.1))),
            )
        };
        let room: Vec<Vec<(f64, f64)>> = scene
            .room
            .iter()
            .map(|s| {
                [s.corner, s.corner + s.edge_u, s.corner + s.edge_u + s.edge_v, s.corner + s.edge_v]
                    .map(xz)
                    .to_vec()
            })
            .collect();
        // Each work's extent along its wall, as it hangs.
        let footprint = |a: &crate::scene::model::Artwork| {
            let (across, w, _) = a.on_wall();
            let half = across * (w / 2.0);
            (xz(a.center - half), xz(a.center + half))
        };
        let artwork = footprint(a);
        let others: Vec<(String, Footprint)> = scene
            .artworks
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != scene.selected)
            .map(|(_, o)| (o.id.clone(), footprint(o)))
            .collect();
        let fixtures: Vec<PlanFixture> = scene
            .fixtures
            .iter()
            .map(|f| {
                let shape = match &f.light {
                    Light::Track { position, aim, .. } => {
                        // Where the aim meets the artwork's plane, if it does ahead.
                        let denom = aim.dot(a.normal);
                        let t = if denom < -1e-9 {
                            (a.center - *position).dot(a.normal) / denom
                        } else {
                            1.0
                        };
                        let to = *position + *aim * t.clamp(0.0, 50.0);
                        PlanShape::Track { at: xz(*position), aim_to: xz(to) }
                    }
                    Light::Area { polygon, .. } => PlanShape::Area {
                        outline: polygon.iter().map(|p| xz(*p)).collect(),
                        sky: false,
                    },
                    Light::Skylight(s) => PlanShape::Area {
                        outline: s.polygon.iter().map(|p| xz(*p)).collect(),
                        sky: true,
                    },
                    Light::Distant { .. } => PlanShape::Distant,
                };
                PlanFixture { id: f.id.clone(), output: f.output(), shape }
            })
            .collect();
        // What matters: the artwork and the fixtures, 0.7 m around them, within the room.
        let mut core = [artwork.0, artwork.1]
            .into_iter()
            .chain(others.iter().flat_map(|(_, (l, r))| [*l, *r]))
            .chain(fixtures.iter().flat_map(|f| match &f.shape {
                PlanShape::Track { at, .. } => vec![*at],
                PlanShape::Area { outline, .. } => outline.clone(),
                PlanShape::Distant => Vec::new(),
            }));
        let (mut lo, mut hi) = bounds_of(&mut core);
        lo = (lo.0 - 0.7, lo.1 - 0.7);
        hi = (hi.0 + 0.7, hi.1 + 0.7);
        let (rlo, rhi) = bounds_of(&mut room.iter().flatten().copied());
        if rlo.0.is_finite() {
            let m = 0.3;
            lo = (lo.0.max(rlo.0 - m), lo.1.max(rlo.1 - m));
            hi = (hi.0.min(rhi.0 + m), hi.1.min(rhi.1 + m));
        }
        Self { bounds: (lo, hi), room, artwork, others, fixtures }
    }
}

/// One lit panel.
#[derive(Debug, Clone)]
pub struct Panel {
    /// The preset this panel shows (`None`: the scene as saved).
    pub preset: Option<String>,
    /// The work it shows: an index into [`Board::works`].
    pub work: usize,
    /// `vitrine lux` for this preset ([`LUX_GRID`]).
    pub lux: LuxReport,
    /// Every work's figures in this preset, where the scene has several (the shown work's
    /// among them); else empty.
    pub artworks_lux: Vec<crate::scene::lux::ArtworkLux>,
    /// Each calculation surface's figures in this preset.
    pub surfaces: Vec<crate::scene::lux::SurfaceLux>,
    /// Fixtures on in this preset.
    pub fixtures_on: usize,
    /// Fixtures in the scene.
    pub fixtures: usize,
    /// Electrical power of the fixtures on, dimmed, watts (two 35 W spots at full: 70 W).
    pub power_w: f64,
    /// Whether every electric fixture on states its power (daylight draws none and is not
    /// counted).
    pub power_known: bool,
    /// K of the K × K grid this panel was lit with.
    pub grid: usize,
    /// The centre's illuminance by its environment map (bounce included), lux.
    pub centre_map_lux: f64,
    /// The relit artwork (linear, before exposure), at the board's `artwork_level`.
    pub relit: relight::Relit,
    /// The centre map tone-mapped and seen out of the artwork: the whole hemisphere in
    /// front of it, its normal in the middle ([`FrontView`]; RGB8, square).
    pub map_plot: (usize, usize, Vec<u8>),
    /// The view's axes (for the dots of the lights).
    pub view: FrontView,
    /// [`THUMBNAIL_LIGHTS`] sampled lights, drawn as dots on the map.
    pub lights: Vec<DirLight>,
    /// The method against `reference` on the centre map ([`crate::report::method_error`]).
    pub error: Errors,
    /// The plan of the fixtures in this preset.
    pub plan: Plan,
    /// The exposure this panel is displayed at (lux shown as the capture's level).
    pub exposure_lux: f64,
    /// Its chromatic adaptation: to the light on its work in its preset
    /// ([`crate::relight::pipeline::Lit::cat`]).
    pub cat: Cat,
}

impl Panel {
    /// The panel's caption: the preset's name, or "as saved".
    pub fn label(&self) -> String {
        self.preset.clone().unwrap_or_else(|| "as saved".into())
    }

    /// The relit artwork as RGB8 at the level it was lit at, at the panel's exposure and
    /// chromatic adaptation.
    pub fn image_rgb(&self, capture_lux: f64) -> Vec<u8> {
        let f = self.relit.exposure_factor(Exposure::Lux(self.exposure_lux), capture_lux);
        let rgba = relight::display::display_adapted(&self.relit.linear, f, &self.cat);
        rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
    }

    /// The relit artwork drawn `width × height`: resampled in linear light, before the
    /// display curve (light averages as light, not as encoded bytes: a gilded edge keeps
    /// its brightness drawn small), by a tent filter the footprint's width (Catmull–Rom
    /// where the panel is larger than the image), then as RGB8 at the panel's exposure and
    /// adaptation.
    pub fn image_rgb_sized(&self, capture_lux: f64, width: usize, height: usize) -> Vec<u8> {
        use image::imageops::{resize, FilterType};
        let r = &self.relit;
        if (width, height) == (r.width, r.height) {
            return self.image_rgb(capture_lux);
        }
        let filter = if width > r.width { FilterType::CatmullRom } else { FilterType::Triangle };
        // `resize` clamps float pixels to 0..1: the image goes through scaled by its peak.
        let peak = r.linear.iter().fold(0f32, |m, v| m.max(*v));
        if peak == 0.0 {
            return vec![0; width * height * 3]; // no light: black, at any size
        }
        let img = image::ImageBuffer::<image::Rgb<f32>, Vec<f32>>::from_raw(
            r.width as u32,
            r.height as u32,
            r.linear.iter().map(|v| v / peak).collect(),
        );
        let Some(img) = img.filter(|_| peak.is_normal()) else {
            // A peak past f32 (or a size mismatch): the display bytes resampled instead.
            let shown = image::RgbImage::from_raw(
                r.width as u32,
                r.height as u32,
                self.image_rgb(capture_lux),
            );
            return match shown {
                Some(img) => resize(&img, width as u32, height as u32, filter).into_raw(),
                None => vec![0; width * height * 3],
            };
        };
        let scaled = resize(&img, width as u32, height as u32, filter);
        // Catmull–Rom rings below zero at edges; light does not.
        let linear: Vec<f32> = scaled.into_raw().into_iter().map(|v| (v * peak).max(0.0)).collect();
        let f = r.exposure_factor(Exposure::Lux(self.exposure_lux), capture_lux);
        let rgba = relight::display::display_adapted(&linear, f, &self.cat);
        rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
    }
}

/// Everything a board shows.
/// A work a board shows, with how its panels were lit.
#[derive(Debug, Clone)]
pub struct Work {
    /// Its id in the scene ("artwork" for a scene of one work).
    pub id: String,
    /// Its name as the caller gives it (usually its file name).
    pub name: String,
    /// "PTM LRGB 402 × 395 px, sRGB-encoded"
    pub desc: String,
    /// Its width and height as it hangs, metres (the scene's, swapped for a capture turned
    /// a quarter).
    pub size_m: (f64, f64),
    /// How the capture is shown to hang upright ([`Hang::of`] the artwork's frame).
    pub hang: Hang,
    /// The level of its pyramid the panels were lit at (0: its own resolution; each level
    /// halves it), the coarsest still as fine as the panels draw it.
    pub level: usize,
    /// The relighting method its panels used (the capture's kind decides the default).
    pub method: Method,
    /// Lights sampled per map for the methods that sample them (the most, where the count
    /// is chosen per map: [`Work::auto_de95`]).
    pub count: usize,
    /// `per-light`'s ΔE95 budget where its light count is chosen per map; `None`: always
    /// `count`.
    pub auto_de95: Option<f64>,
    /// E_c: the capture light's illuminance at normal incidence, lux (1 where unknown).
    pub capture_lux: f64,
    /// Whether `capture_lux` was stated rather than assumed.
    pub capture_lux_known: bool,
    /// The capture light's angular width, degrees, where the scene states it.
    pub capture_width_deg: Option<f64>,
}

/// A work to put on a board ([`build_works`]): the scene's work `index` with its capture
/// and the name the sheet gives it.
#[derive(Debug, Clone, Copy)]
pub struct WorkToShow<'a> {
    /// Its index in the scene's works.
    pub index: usize,
    /// Its RTI (or photograph).
    pub art: &'a RtiFile,
    /// Its name on the sheet (usually the file's).
    pub name: &'a str,
}

/// Everything a board shows.
#[derive(Debug, Clone)]
pub struct Board {
    /// The scene's name, for the title block.
    pub scene_name: String,
    /// The scene file's name (no folder).
    pub scene_file: String,
    /// The works shown, in the order their panels come: one, or every work asked for on a
    /// board of a panel per work and preset ([`build_works`]).
    pub works: Vec<Work>,
    /// The luminaire schedule, with each fixture's state in each preset shown.
    pub schedule: Vec<crate::scene::schedule::ScheduleRow>,
    /// Printed in the title block (see [`date_now`]).
    pub date: String,
    /// Height of the environment maps, texels (the width is twice it).
    pub map_height: usize,
    /// Whether the maps include one bounce off the room.
    pub bounce: bool,
    /// The exposure the panels share, with the median resolved to its value.
    pub exposure: BoardExposure,
    /// How the panels' colours are adapted (each panel to the light on its work:
    /// [`Panel::cat`]).
    pub adaptation: Adaptation,
    /// The units the sheet shows figures in.
    pub units: crate::units::Units,
    /// Panels per row, if the caller fixed it (a board of several works and presets: one
    /// row per work, unless asked otherwise).
    pub columns: Option<usize>,
    /// Page size in pixels at [`DPI`].
    pub page: (usize, usize),
    /// One per work and preset, the presets in the order asked for within each work.
    pub panels: Vec<Panel>,
    /// Seconds [`build`] took to light the panels (a few seconds per board, see the
    /// README's benchmark).
    pub build_s: f64,
}

impl Board {
    /// The work `p` shows.
    pub fn work(&self, p: &Panel) -> &Work {
        &self.works[p.work.min(self.works.len() - 1)]
    }

    /// A panel's caption: its preset's ("exhibition", "as saved"), with its work's id
    /// first on a board of several works ("centre · exhibition").
    pub fn panel_label(&self, p: &Panel) -> String {
        if self.works.len() > 1 {
            format!("{} · {}", self.work(p).id, p.label())
        } else {
            p.label()
        }
    }
}

/// The axes of the view out of an artwork (the hemisphere it faces): its normal, the
/// view's right and its up. Up is the world's up made square to the normal, or for a work
/// lying flat (facing up or down) its capture's top; right is `normal × up`, as a viewer
/// standing at the work and looking out sees it.
#[derive(Debug, Clone, Copy)]
pub struct FrontView {
    /// The middle of the view.
    pub normal: DVec3,
    /// The view's +x.
    pub right: DVec3,
    /// The view's +y (up on the sheet).
    pub up: DVec3,
}

impl FrontView {
    /// The view out of an artwork of frame `f`.
    pub fn of(f: &ArtworkFrame) -> Self {
        let n = f.normal.normalize_or(DVec3::Z);
        let world = DVec3::Y - n * n.dot(DVec3::Y);
        let up = if world.length() > 0.3 { world } else { f.up - n * n.dot(f.up) };
        let up = up.normalize_or(n.any_orthonormal_vector());
        Self { normal: n, right: n.cross(up), up }
    }

    /// Where direction `d` lies in the view, each axis −1..1 (+y up): the azimuthal
    /// equidistant projection about the normal (the rim is 90° from it); `None` behind.
    pub fn project(&self, d: DVec3) -> Option<(f64, f64)> {
        let d = d.normalize_or_zero();
        let c = d.dot(self.normal);
        if c < 0.0 || d == DVec3::ZERO {
            return None;
        }
        let (x, y) = (d.dot(self.right), d.dot(self.up));
        let s = (x * x + y * y).sqrt();
        if s < 1e-12 {
            return Some((0.0, 0.0));
        }
        let r = s.atan2(c) / std::f64::consts::FRAC_PI_2;
        Some((r * x / s, r * y / s))
    }

    /// The direction at view point `(x, y)` (each −1..1, +y up); `None` outside the rim.
    pub fn direction(&self, x: f64, y: f64) -> Option<DVec3> {
        let r = (x * x + y * y).sqrt();
        if r > 1.0 {
            return None;
        }
        let theta = r * std::f64::consts::FRAC_PI_2;
        let (sx, sy) = if r > 0.0 { (x / r, y / r) } else { (0.0, 0.0) };
        Some(self.normal * theta.cos() + (self.right * sx + self.up * sy) * theta.sin())
    }

    /// The lat-long image `(w, h, rgb)` (the tone-mapped map) seen in this view, `side`
    /// pixels square, bilinear; the corners outside the hemisphere the sheet's grey.
    pub fn render(&self, (w, h, rgb): &(usize, usize, Vec<u8>), side: usize) -> Vec<u8> {
        let mut out = vec![244u8; side * side * 3];
        if *w == 0 || *h == 0 || rgb.len() < w * h * 3 {
            return out;
        }
        let texel = |i: usize, j: usize, c: usize| rgb[(j.min(h - 1) * w + i % w) * 3 + c] as f64;
        for py in 0..side {
            for px in 0..side {
                let x = 2.0 * (px as f64 + 0.5) / side as f64 - 1.0;
                let y = 1.0 - 2.0 * (py as f64 + 0.5) / side as f64;
                let Some(d) = self.direction(x, y) else { continue };
                let (u, v) = crate::envmap::latlong::uv_of(d);
                let (fx, fy) = (u * *w as f64 - 0.5, (v * *h as f64 - 0.5).max(0.0));
                let (i0, j0) = (fx.floor(), fy.floor());
                let (tx, ty) = (fx - i0, fy - j0);
                let (i, j) = ((i0 as i64).rem_euclid(*w as i64) as usize, j0 as usize);
                for c in 0..3 {
                    let top = texel(i, j, c) * (1.0 - tx) + texel(i + 1, j, c) * tx;
                    let bottom = texel(i, j + 1, c) * (1.0 - tx) + texel(i + 1, j + 1, c) * tx;
                    out[(py * side + px) * 3 + c] = (top * (1.0 - ty) + bottom * ty).round() as u8;
                }
            }
        }
        out
    }
}

/// Pixels a side of each panel's view of the front hemisphere.
const FRONT_VIEW_PX: usize = 256;

/// The median of the panels' centre illuminances (by their maps), dark and non-finite
/// ones left out; `None` where none is left.
fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite() && *x > 0.0);
    (!v.is_empty()).then(|| crate::stats::median(&mut v))
}

/// The presets of `scene` by name, checked (`all`: every preset, or the scene as saved
/// where it has none).
pub fn resolve_presets(
    scene: &Scene,
    names: &[String],
    all: bool,
) -> Result<Vec<Option<String>>, BoardError> {
    if all {
        let p: Vec<Option<String>> =
            scene.document.presets.iter().map(|p| Some(p.name.clone())).collect();
        return Ok(if p.is_empty() { vec![None] } else { p });
    }
    if names.is_empty() {
        return Err(BoardError::Options {
            scene: scene.path.clone(),
            why: "no presets asked for: name the presets to compare, or ask for all".into(),
        });
    }
    for n in names {
        scene.with_preset(n)?;
    }
    Ok(names.iter().map(|n| Some(n.clone())).collect())
}

/// A short description of an artwork file.
fn describe(rti: &Rti, encoding: Encoding) -> String {
    format!(
        "{} {} × {} px, {}",
        rti.kind().replace("PTM_FORMAT_", "PTM ").replace('_', " "),
        rti.width(),
        rti.height(),
        match encoding {
            Encoding::Srgb => "sRGB-encoded",
            Encoding::Linear => "linear",
        }
    )
}

/// Light every panel of `scene`'s work as it is selected, one per preset.
/// `progress(done, total, what)` is called as each step finishes.
pub fn build(
    scene: &Scene,
    art: &RtiFile,
    artwork_name: &str,
    opts: &BoardOptions,
    progress: crate::report::Progress,
) -> Result<Board, BoardError> {
    let work = WorkToShow { index: scene.selected, art, name: artwork_name };
    build_works(scene, &[work], opts, progress)
}

/// Light a panel per work and preset: each of `works` (the scene's works by index, with
/// their captures) under each preset of `opts`, the presets in order within each work. With
/// several works and presets the sheet has a row per work, unless `opts.columns` says
/// otherwise. `progress(done, total, what)` is called as each step finishes.
pub fn build_works(
    scene: &Scene,
    works: &[WorkToShow],
    opts: &BoardOptions,
    progress: crate::report::Progress,
) -> Result<Board, BoardError> {
    let start = Instant::now();
    let refuse = |why: &str| BoardError::Options { scene: scene.path.clone(), why: why.into() };
    if opts.presets.is_empty() {
        return Err(refuse("a board needs at least one preset"));
    }
    if works.is_empty() {
        return Err(refuse("a board needs at least one work"));
    }
    let n_panels = works.len() * opts.presets.len();
    let columns = opts
        .columns
        .or_else(|| (works.len() > 1 && opts.presets.len() > 1).then_some(opts.presets.len()));
    let want = pipeline::Want {
        image: true,
        nodes: false,
        centre_lights: Some(THUMBNAIL_LIGHTS),
        lux_grid: LUX_GRID,
        reweight_lights: false,
        every_work: scene.artworks.len() > 1 || !scene.surfaces.is_empty(),
    };
    let extra = draw::extra_rows(scene.artworks.len() > 1, !scene.surfaces.is_empty());
    let total = n_panels * 3 + 1;
    let mut done = 0;
    let mut step = |what: &str| {
        done += 1;
        progress(done, total, what);
    };
    let mut shown = Vec::with_capacity(works.len());
    let mut panels = Vec::with_capacity(n_panels);
    let mut states = Vec::with_capacity(opts.presets.len());
    let mut maps = (0, false);
    let mut adaptation = Adaptation::default();
    let mut first_scene = None;
    for (wi, w) in works.iter().enumerate() {
        let scene = &scene.with_artwork_index(w.index);
        let rti = &w.art.rti;
        let mut lighting = opts.lighting.clone();
        if opts.nearest_method {
            lighting.method = lighting.method.map(|m| m.applicable(rti));
        }
        let settings = pipeline::Settings::resolve(scene, rti, w.art.sidecar.encoding, &lighting)?;
        if wi == 0 {
            maps = (settings.map_height, settings.bounce);
            adaptation = settings.adaptation;
            first_scene = Some(scene.clone());
        }
        let ropts = settings.relight_options();
        let frame = ArtworkFrame::of(&scene.artwork);
        // Panels show the work as it hangs (turned, mirrored), and are lit at the level of
        // the artwork's pyramid their drawing needs, not at a large capture's full
        // resolution (the blit only averages down from it).
        let hang = Hang::of(&frame);
        let (hung_w, hung_h) = hang.size(rti.width(), rti.height());
        let aspect = hung_h as f64 / hung_w.max(1) as f64;
        let room = draw::artwork_room(opts.page, n_panels, columns, aspect, extra);
        let level = pyramid::level_to_draw(hung_w, hung_h, room);
        let drawn = pyramid::level_alone(rti, level);
        let id = &scene.artwork.id;
        for preset in &opts.presets {
            let mut label = preset.clone().unwrap_or_else(|| "as saved".into());
            if works.len() > 1 {
                label = format!("{id} · {label}");
            }
            step(&format!("{label}: lighting"));
            let lit = pipeline::light_preset(scene, preset.as_deref(), &drawn, &settings, &want)?;
            step(&format!("{label}: lit on a {0}×{0} grid", lit.k));
            let Some(map) = lit.centre_map() else {
                return Err(
                    RelightError::Unsupported("a scene's environment is a map".into()).into()
                );
            };
            let error = crate::report::method_error(rti, map, &frame, &ropts, ERROR_SIDE)?;
            let view = FrontView::of(&frame);
            let side = FRONT_VIEW_PX;
            let map_plot =
                (side, side, view.render(&crate::sampling::plot::plot_rgb(map, &[]), side));
            step(&format!("{label}: error against reference"));
            let Some(relit) = lit.relit.clone().map(|r| r.hung(hang)) else {
                return Err(
                    RelightError::Unsupported("the pipeline returned no image".into()).into()
                );
            };
            if wi == 0 {
                // The fixtures' states do not depend on the work shown.
                states.push((preset.clone(), lit.scene.clone()));
            }
            let cat = lit.cat(settings.adaptation, settings.capture_lux);
            panels.push(Panel {
                preset: preset.clone(),
                work: wi,
                plan: Plan::of(&lit.scene),
                lux: lit.lux,
                artworks_lux: if lit.artworks_lux.len() > 1 {
                    lit.artworks_lux
                } else {
                    Vec::new()
                },
                surfaces: lit.surfaces,
                fixtures_on: lit.fixtures_on,
                fixtures: lit.fixtures,
                power_w: lit.power_w,
                power_known: lit.power_known,
                grid: lit.k,
                centre_map_lux: lit.centre_map_lux,
                relit,
                map_plot,
                view,
                lights: lit.centre_lights,
                error,
                exposure_lux: 1.0,
                cat,
            });
        }
        shown.push(Work {
            id: id.clone(),
            name: w.name.to_string(),
            desc: describe(rti, settings.encoding),
            size_m: {
                let (w, h) = (scene.artwork.width_m, scene.artwork.height_m);
                if hang.turns % 2 == 1 {
                    (h, w)
                } else {
                    (w, h)
                }
            },
            hang,
            level,
            method: settings.method,
            count: settings.count,
            auto_de95: settings.auto_de95,
            capture_lux: settings.capture_lux,
            capture_lux_known: settings.capture_lux_known,
            capture_width_deg: scene.artwork.capture_angular_width_rad.map(f64::to_degrees),
        });
    }
    let common = match opts.exposure {
        BoardExposure::Common(Some(l)) => Some(l),
        BoardExposure::Common(None) => {
            Some(median(panels.iter().map(|p| p.centre_map_lux).collect()).unwrap_or(1.0))
        }
        BoardExposure::PerPanel => None,
    };
    for p in &mut panels {
        p.exposure_lux = match common {
            Some(l) => l,
            None if p.centre_map_lux > 0.0 => p.centre_map_lux,
            None => 1.0,
        };
    }
    let exposure = match (opts.exposure, common) {
        (BoardExposure::Common(_), Some(l)) => BoardExposure::Common(Some(l)),
        (e, _) => e,
    };
    step("lit");
    Ok(Board {
        scene_name: scene.name.clone(),
        scene_file: scene
            .path
            .file_name()
            .map_or_else(|| scene.path.display().to_string(), |n| n.to_string_lossy().into_owned()),
        works: shown,
        // Aims and sightlines to the first work shown (the scene's selected one, on a
        // board of one).
        schedule: crate::scene::schedule::schedule(
            first_scene.as_ref().unwrap_or(scene),
            &states.iter().map(|(p, s)| (p.clone(), s)).collect::<Vec<_>>(),
        ),
        date: opts.date.clone(),
        map_height: maps.0,
        bounce: maps.1,
        exposure,
        adaptation,
        units: opts.units,
        columns,
        page: opts.page,
        panels,
        build_s: start.elapsed().as_secs_f64(),
    })
}

/// A rectangle on the sheet, pixels: `[x, y, width, height]`.
pub type PxRect = [usize; 4];

/// The method's error of one panel, as the sidecar gives it.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorFigures {
    /// 95th percentile of CIEDE2000 between the method's and the reference's display
    /// images (below 1: invisible; the default scene's panels give 0.27 to 0.80).
    pub de95: f64,
    /// `‖x − r‖₂ / ‖r‖₂` over every channel of every pixel, linear light (0.017: 1.7 %).
    pub rel_rmse: f64,
    /// Mean luminance of the method's image over the reference's (1: as bright).
    pub brightness_ratio: f64,
}

/// A panel's chromatic adaptation in `BOARD.json`.
#[derive(Debug, Clone, Serialize)]
pub struct AdaptationFigures {
    /// The light on the work's centre, linear sRGB at unit luminance: the white adapted
    /// from (zeros where no light reaches it).
    pub white_rgb: [f64; 3],
    /// Its correlated colour temperature (`color::adapt::cct_of_xy`), kelvin; `null` far
    /// from the Planckian locus (a coloured light) or with no light.
    pub white_cct_k: Option<f64>,
    /// The degree of adaptation applied: 0 none, CIECAM02's D for a visitor, 1 full.
    pub degree: f64,
    /// The 3 × 3 matrix on linear sRGB, rows, applied before the exposure.
    pub matrix: [[f32; 3]; 3],
}

impl AdaptationFigures {
    fn of(cat: &Cat) -> Self {
        Self {
            white_rgb: cat.white.to_array(),
            white_cct_k: cat.white_cct_k(),
            degree: cat.degree,
            matrix: cat.rows,
        }
    }
}

/// One panel's figures in `BOARD.json`.
#[derive(Debug, Clone, Serialize)]
pub struct PanelFigures {
    /// The preset's name (`null`: the scene as saved).
    pub preset: Option<String>,
    /// The work the panel shows, by its id (the figures below are its).
    pub artwork_id: String,
    /// Illuminance at the artwork's centre, lux, direct light only (as `vitrine lux`).
    pub center_lux: f64,
    /// The lowest illuminance anywhere on the artwork, lux (as `vitrine lux`).
    pub min_lux: f64,
    /// Where it lies.
    pub min_at: ArtworkPoint,
    /// The highest illuminance anywhere on the artwork, lux: what the limits are checked
    /// against.
    pub max_lux: f64,
    /// Where it lies.
    pub max_at: ArtworkPoint,
    /// Area mean over the uniformity grid, lux.
    pub mean_lux: f64,
    /// Columns × rows of nodes of the grid the mean and uniformity are taken on.
    pub uniformity_grid: [usize; 2],
    /// E_min / E_avg.
    pub uniformity: f64,
    /// E_min / E_max.
    pub uniformity_min_max: f64,
    /// Annual exposure of the brightest point, lx·h per year (`annual` says how).
    pub annual_lux_hours: f64,
    /// The annual exposure's parts and method.
    pub annual: AnnualExposure,
    /// The UV of the light on the brightest point, µW/lm, over the fixtures that state it;
    /// `null` where none does.
    pub uv_mix_uw_per_lm: Option<f64>,
    /// `uv_mix_uw_per_lm` is within the artwork's limit (or unknown).
    pub uv_passes: bool,
    /// No lit electric fixture's stated Ra is below the artwork's floor.
    pub cri_passes: bool,
    /// UV and colour rendering findings, one line each.
    pub flags: Vec<String>,
    /// The conservation category's annual limit, lx·h per year; `null` for none.
    pub annual_limit_lux_hours: Option<f64>,
    /// The category's illuminance limit, lux; `null` for none.
    pub limit_lux: Option<f64>,
    /// The lux, annual and UV limits hold (true where there are none).
    pub passes: bool,
    /// Within, near (past 80 % of a limit) or over.
    pub verdict: Verdict,
    /// Fixtures on in this preset.
    pub fixtures_on: usize,
    /// Fixtures in the scene.
    pub fixtures: usize,
    /// Of the fixtures on (W); `power_known` false where one of them states none.
    pub power_w: f64,
    /// Whether every fixture on states its power.
    pub power_known: bool,
    /// K of the K × K grid of relighting nodes the panel was lit with.
    pub grid: usize,
    /// The lux shown as the capture's level on this panel.
    pub exposure_lux: f64,
    /// How its picture's colours are adapted to the light on its work.
    pub adaptation: AdaptationFigures,
    /// The method's error against `reference` at the centre.
    pub method_error: ErrorFigures,
    /// Every work's figures in this preset, where the scene has several (the shown one's
    /// among them): `[{id, center_lux, max_lux, min_lux, mean_lux, annual_lux_hours,
    /// limit_lux, passes, verdict}]`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub artworks: Vec<WorkFigures>,
    /// Each calculation surface's figures in this preset.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub surfaces: Vec<SurfaceFigures>,
    /// Where the panel lies on the sheet, pixels.
    pub panel_rect: PxRect,
    /// Where its relit artwork lies on the sheet, pixels.
    pub image_rect: PxRect,
    /// Where its lux table lies on the sheet, pixels (every panel has one).
    pub lux_table_rect: Option<PxRect>,
}

/// One work's figures in a panel of `BOARD.json` (a scene of several works).
#[derive(Debug, Clone, Serialize)]
pub struct WorkFigures {
    /// The work's id.
    pub id: String,
    /// Illuminance at its centre, lux (direct).
    pub center_lux: f64,
    /// The lowest anywhere on it, lux.
    pub min_lux: f64,
    /// The highest anywhere on it, lux.
    pub max_lux: f64,
    /// Its area mean, lux.
    pub mean_lux: f64,
    /// Its annual exposure at the brightest point, lx·h.
    pub annual_lux_hours: f64,
    /// Its CIE 157 limit, lux (`null` for an irresponsive work).
    pub limit_lux: Option<f64>,
    /// Whether it meets CIE 157.
    pub passes: bool,
    /// Within, near or over.
    pub verdict: Verdict,
}

/// A calculation surface's figures in a panel of `BOARD.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SurfaceFigures {
    /// The surface's name.
    pub name: String,
    /// The least of its grid, lux.
    pub min_lux: f64,
    /// The mean of its grid, lux.
    pub mean_lux: f64,
    /// The greatest of its grid, lux.
    pub max_lux: f64,
    /// Emin / Emean.
    pub uniformity_min_mean: f64,
    /// Emin / Emax.
    pub uniformity_min_max: f64,
}

/// A work a board shows, in `BOARD.json`.
#[derive(Debug, Clone, Serialize)]
pub struct WorkShown {
    /// Its id in the scene.
    pub id: String,
    /// Its name (its file's).
    pub artwork: String,
    /// "PTM LRGB 402 × 395 px, sRGB-encoded".
    pub description: String,
    /// Its width and height as it hangs, metres.
    pub size_m: (f64, f64),
    /// How the capture is shown as it hangs.
    pub artwork_hang: String,
    /// The pyramid level its panels were lit at.
    pub artwork_level: usize,
    /// The relighting method its panels used.
    pub method: &'static str,
}

/// `BOARD.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Sidecar {
    /// The scene's name.
    pub scene: String,
    /// The scene file's name.
    pub scene_file: String,
    /// The artwork's name (the first work's, where the board shows several: `works`).
    pub artwork: String,
    /// The scene's work shown, by its id ("artwork" for a scene of one work; the first's
    /// where the board shows several).
    pub artwork_id: String,
    /// Every work the board shows, in the panels' order: one, or several on a board of a
    /// panel per work and preset.
    pub works: Vec<WorkShown>,
    /// The units the sheet shows figures in: "metric" or "us" (this file is SI either
    /// way).
    pub units: &'static str,
    /// The date in the title block.
    pub date: String,
    /// The relighting method's name ("moments", "reference", ...; the first work's, where
    /// works differ: `works[].method`).
    pub method: &'static str,
    /// The environment maps' size, "512x256".
    pub map: String,
    /// Whether the maps include one bounce off the room.
    pub bounce: bool,
    /// The common exposure (lux shown as the capture's level); `null` when each panel is
    /// exposed for its own centre.
    pub exposure_lux: Option<f64>,
    /// How the panels' colours are adapted: "visitor" (each to the light on its work by
    /// CIECAM02's degree of adaptation), "full" or "none" (`panels[].adaptation`).
    pub adaptation: &'static str,
    /// The sheet's size in pixels, width then height (A3 at 300 dpi: 4961 × 3508).
    pub page_px: (usize, usize),
    /// The pyramid level the panels were lit at (0: the artwork's own resolution).
    pub artwork_level: usize,
    /// The size the panels were lit at, pixels (the artwork's, halved `artwork_level`
    /// times), as it hangs.
    pub artwork_relit_px: (usize, usize),
    /// How the capture is shown as it hangs: "as captured", "turned 90° clockwise",
    /// "mirrored, turned 180°".
    pub artwork_hang: String,
    /// Print resolution the page is laid out for, pixels per inch ([`DPI`]).
    pub dpi: f64,
    /// Seconds lighting the panels took.
    pub build_s: f64,
    /// One entry per panel, in the sheet's order.
    pub panels: Vec<PanelFigures>,
    /// The scene's warnings (a fixture outside the room, an artwork off its wall), one
    /// line each, as the sheet prints them.
    pub warnings: Vec<String>,
    /// The luminaire schedule as the sheet prints it: per fixture its type, photometry,
    /// beam and field, CCT, Ra, UV, power, mounting height, tilt, the sightline to the
    /// artwork's centre and the aim's offset from it, and its state in each preset.
    pub schedule: Vec<crate::scene::schedule::ScheduleRow>,
    /// Where the schedule is drawn when it is too long for the board (more than
    /// [`draw::SCHEDULE_ROWS_ON_BOARD`] fixtures): the PNG beside the board
    /// ("board-schedule.png") or "page 2" of a PDF; `null` where it is on the board.
    pub schedule_sheet: Option<String>,
}

impl Sidecar {
    /// The figures of `board` with where [`draw::render`] put each panel on `sheet`.
    pub fn of(board: &Board, sheet: &draw::Sheet) -> Self {
        let first = &board.works[0];
        let panels = board
            .panels
            .iter()
            .zip(&sheet.panels)
            .map(|(p, r)| {
                let l = &p.lux;
                PanelFigures {
                    preset: p.preset.clone(),
                    artwork_id: board.work(p).id.clone(),
                    center_lux: l.center_lux,
                    min_lux: l.min_lux,
                    min_at: l.min_at,
                    max_lux: l.max_lux,
                    max_at: l.max_at,
                    mean_lux: l.mean_lux,
                    uniformity_grid: l.uniformity_grid,
                    uniformity: l.uniformity_min_mean,
                    uniformity_min_max: l.uniformity_min_max,
                    annual_lux_hours: l.annual_lux_hours,
                    annual: l.annual.clone(),
                    uv_mix_uw_per_lm: l.uv_mix_uw_per_lm,
                    uv_passes: l.uv_passes,
                    cri_passes: l.cri_passes,
                    flags: l.flags.clone(),
                    annual_limit_lux_hours: l.annual_limit_lux_hours,
                    limit_lux: l.limit_lux,
                    passes: l.passes,
                    verdict: l.verdict(),
                    fixtures_on: p.fixtures_on,
                    fixtures: p.fixtures,
                    power_w: p.power_w,
                    power_known: p.power_known,
                    grid: p.grid,
                    exposure_lux: p.exposure_lux,
                    adaptation: AdaptationFigures::of(&p.cat),
                    method_error: ErrorFigures {
                        de95: p.error.de95,
                        rel_rmse: p.error.rel_rmse,
                        brightness_ratio: p.error.brightness_ratio,
                    },
                    artworks: p
                        .artworks_lux
                        .iter()
                        .map(|a| WorkFigures {
                            id: a.id.clone(),
                            center_lux: a.lux.center_lux,
                            min_lux: a.lux.min_lux,
                            max_lux: a.lux.max_lux,
                            mean_lux: a.lux.mean_lux,
                            annual_lux_hours: a.lux.annual_lux_hours,
                            limit_lux: a.lux.limit_lux,
                            passes: a.lux.passes,
                            verdict: a.lux.verdict(),
                        })
                        .collect(),
                    surfaces: p
                        .surfaces
                        .iter()
                        .map(|s| SurfaceFigures {
                            name: s.name.clone(),
                            min_lux: s.min_lux,
                            mean_lux: s.mean_lux,
                            max_lux: s.max_lux,
                            uniformity_min_mean: s.uniformity_min_mean,
                            uniformity_min_max: s.uniformity_min_max,
                        })
                        .collect(),
                    panel_rect: r.panel,
                    image_rect: r.image,
                    lux_table_rect: r.lux_table,
                }
            })
            .collect();
        Self {
            warnings: board.panels.first().map(|p| p.lux.warnings.clone()).unwrap_or_default(),
            schedule: board.schedule.clone(),
            schedule_sheet: None,
            scene: board.scene_name.clone(),
            scene_file: board.scene_file.clone(),
            artwork: first.name.clone(),
            artwork_id: first.id.clone(),
            works: board
                .works
                .iter()
                .map(|w| WorkShown {
                    id: w.id.clone(),
                    artwork: w.name.clone(),
                    description: w.desc.clone(),
                    size_m: w.size_m,
                    artwork_hang: w.hang.describe(),
                    artwork_level: w.level,
                    method: w.method.name(),
                })
                .collect(),
            units: crate::choice::Choice::label(board.units),
            date: board.date.clone(),
            method: first.method.name(),
            map: format!("{}x{}", board.map_height * 2, board.map_height),
            bounce: board.bounce,
            exposure_lux: match board.exposure {
                BoardExposure::Common(l) => l,
                BoardExposure::PerPanel => None,
            },
            adaptation: crate::choice::Choice::label(board.adaptation),
            page_px: (sheet.width, sheet.height),
            artwork_level: first.level,
            artwork_relit_px: board
                .panels
                .first()
                .map_or((0, 0), |p| (p.relit.width, p.relit.height)),
            artwork_hang: first.hang.describe(),
            dpi: DPI,
            build_s: board.build_s,
            panels,
        }
    }
}

/// The sidecar's path: `BOARD.json` beside `BOARD.png` / `BOARD.pdf`.
pub fn sidecar_path(out: &Path) -> PathBuf {
    out.with_extension("json")
}

/// Where a PNG board's schedule goes when it has a sheet of its own
/// ([`draw::schedule_on_own_sheet`]): `BOARD-schedule.png` beside `BOARD.png`. A PDF board
/// gives it a second page instead.
pub fn schedule_sheet_path(out: &Path) -> PathBuf {
    let stem = out.file_stem().map_or_else(|| "board".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}-schedule.png"))
}

/// What [`write()`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The board's path, as given.
    pub board: PathBuf,
    /// `BOARD.json` beside it.
    pub sidecar: PathBuf,
    /// The sheet's size, pixels.
    pub size_px: (usize, usize),
    /// The schedule's own sheet, where a PNG board's schedule was too long for it.
    pub schedule_sheet: Option<PathBuf>,
    /// Seconds drawing, encoding and writing took.
    pub draw_s: f64,
}

/// The file types a board is written as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// An 8-bit RGB PNG of the sheet.
    Png,
    /// One page holding the sheet as an image with every line again as invisible,
    /// searchable text.
    Pdf,
}

impl Format {
    /// The format named by `path`'s extension (any case), or `None`.
    pub fn of(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(Self::Png),
            "pdf" => Some(Self::Pdf),
            _ => None,
        }
    }
}

/// Draw the board and write it (PNG or PDF, by the extension) with its sidecar, together or
/// not at all ([`crate::output::Staged`]).
pub fn write(board: &Board, out: &Path) -> Result<Written, BoardError> {
    let format = Format::of(out).ok_or_else(|| BoardError::Format(out.to_path_buf()))?;
    let t = Instant::now();
    let drawing = |why| BoardError::Draw { path: out.to_path_buf(), why };
    let sheet = draw::render(board).map_err(drawing)?;
    let schedule = draw::render_schedule(board).map_err(drawing)?;
    let png = |s: &draw::Sheet| crate::imageio::png_bytes(s.width, s.height, &s.rgb);
    let (bytes, own_sheet) = match format {
        Format::Png => (
            png(&sheet).map_err(drawing)?,
            match &schedule {
                Some(s) => Some((schedule_sheet_path(out), png(s).map_err(drawing)?)),
                None => None,
            },
        ),
        Format::Pdf => {
            let sheets: Vec<&draw::Sheet> = std::iter::once(&sheet).chain(&schedule).collect();
            let title = format!("{} — lighting board", board.scene_name);
            (pdf::pdf_bytes(&sheets, &title, &board.date), None)
        }
    };
    let sidecar = sidecar_path(out);
    let mut figures = Sidecar::of(board, &sheet);
    figures.schedule_sheet = match (&own_sheet, &schedule) {
        (Some((p, _)), _) => p.file_name().map(|n| n.to_string_lossy().into_owned()),
        (None, Some(_)) => Some("page 2".into()),
        (None, None) => None,
    };
    let mut json = serde_json::to_vec_pretty(&figures)
        .map_err(|e| BoardError::Draw { path: sidecar.clone(), why: e.to_string() })?;
    json.push(b'\n');
    let mut staged = crate::output::Staged::files();
    staged.add(out, &bytes)?;
    if let Some((p, b)) = &own_sheet {
        staged.add(p, b)?;
    }
    staged.add(&sidecar, &json)?;
    staged.commit()?;
    Ok(Written {
        board: out.to_path_buf(),
        schedule_sheet: own_sheet.map(|(p, _)| p),
        sidecar,
        size_px: (sheet.width, sheet.height),
        draw_s: t.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts_ignores_dark_panels() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(vec![0.0, 5.0]), Some(5.0));
        assert_eq!(median(vec![0.0]), None);
    }

    #[test]
    fn the_front_view_centres_the_normal_whatever_the_work_faces() {
        use crate::relight::frame::ArtworkFrame;
        let wall = FrontView::of(&ArtworkFrame { right: DVec3::X, up: DVec3::Y, normal: DVec3::Z });
        assert_eq!(wall.project(DVec3::Z), Some((0.0, 0.0)));
        // Up is up; looking out of the work, its right (+x) is on the view's left.
        let (x, y) = wall.project(DVec3::new(0.0, 1.0, 1.0)).unwrap();
        assert!(x.abs() < 1e-12 && (y - 0.5).abs() < 1e-12);
        assert!(wall.project(DVec3::X).unwrap().0 < -0.99);
        assert_eq!(wall.project(-DVec3::Z), None, "behind the work");
        // A table: facing up, the capture's top at the view's top; all of the sky shown.
        let table =
            FrontView::of(&ArtworkFrame { right: DVec3::X, up: DVec3::NEG_Z, normal: DVec3::Y });
        assert_eq!(table.project(DVec3::Y), Some((0.0, 0.0)));
        let (_, y) = table.project(DVec3::NEG_Z).unwrap();
        assert!((y - 1.0).abs() < 1e-12);
        for (x, y) in [(0.3, -0.4), (-0.9, 0.1), (0.0, 0.99)] {
            let d = table.direction(x, y).unwrap();
            let (bx, by) = table.project(d).unwrap();
            assert!((bx - x).abs() < 1e-12 && (by - y).abs() < 1e-12, "round trip at {x}, {y}");
        }
        assert_eq!(table.direction(0.9, 0.9), None, "outside the rim");
    }

    #[test]
    fn the_sidecar_sits_beside_the_board() {
        assert_eq!(sidecar_path(Path::new("out/b.png")), PathBuf::from("out/b.json"));
        assert_eq!(Format::of(Path::new("B.PDF")), Some(Format::Pdf));
        assert_eq!(Format::of(Path::new("b.jpg")), None);
    }
}
