//! `vitrine report`: the error of every relighting method against its run time, for one
//! artwork under a set of environments, and the checks of the numerics.
//!
//! Each environment (a map, or a scene rasterised at its artwork) gets a sweep of every
//! method of [`crate::relight`] and its parameters, each compared with `reference` (every
//! texel of the full-size map a light through `per-light`) on an evaluation grid of the
//! artwork's pixels ([`subsample`]): relative RMSE and maximum in linear light, CIEDE2000
//! on the display image at one exposure ([`crate::relight::metrics`]). Run times are medians of repeats
//! ([`crate::stats::timed`]), light preparation (sampling, sums, rasterising for the grid)
//! apart from the per-pixel work, which is timed on a grid of [`TIMING_SIDE`] pixels a side and scaled to the whole
//! artwork.
//!
//! Beside the sweep: the artwork's HSH twin ([`twin`]: an HSH fitted to the PTM's own
//! renderings at its capture's lights) for the paper's claim about HSH, a synthetic capture
//! with known reflectance for the error of the fit itself, the stiff cases of [`stiff`],
//! and what each scene let the pipeline leave out. [`output`] writes CSV, JSON, plots and
//! the markdown summary.
//!
//! This file holds the report's types, its options, its sources and [`run`]; the work is
//! in `sweep` (the method and grid sweeps), `claim` (the HSH claim and its diagnosis),
//! `recommend` (the settings to use) and `skipped` (what a scene let the pipeline skip).

mod claim;
pub mod output;
mod recommend;
mod skipped;
pub mod stiff;
mod sweep;
pub mod twin;

use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::envmap::{rasterise, LatLong};
use crate::relight::frame::ArtworkFrame;
use crate::relight::metrics::{subsample, Errors};
use crate::relight::pipeline::{self, PipelineError};
use crate::rti::{Encoding, Rti};
use crate::scene::model::SceneError;
use crate::scene::Scene;
use sweep::{map_sizes, size_of, Env, Model};
pub use sweep::{Retiming, RETIME_ROUNDS, RETIME_WITHIN_BUDGETS};

/// The image metrics, which live in [`crate::relight::metrics`] (the adaptive light count
/// measures with them too); re-exported under their old path for `board`.
pub use crate::relight::metrics;
pub use crate::stats::timed;
pub use sweep::method_error;

/// Lights swept for `lights` and `per-light` (512: broad probes are invisible between
/// 256 and 1024).
pub const LIGHT_COUNTS: [usize; 7] = [4, 16, 64, 256, 512, 1024, 4096];
/// Budgets the adaptive light count is swept at (ΔE95): the `--count auto` default and a
/// strict one on the display's quantisation.
pub const AUTO_BUDGETS_DE95: [f64; 2] = [crate::relight::adaptive::DEFAULT_BUDGET_DE95, 0.5];
/// Merge angles swept for `lights` at 256 (degrees; 0 is in the light-count sweep).
pub const MIN_ANGLES_DEG: [f64; 4] = [2.0, 5.0, 10.0, 20.0];
/// The smallest map width swept, texels.
pub const MIN_MAP_WIDTH: usize = 32;
/// Grid sizes swept for scenes, against [`GRID_REFERENCE`].
pub const GRIDS: [usize; 5] = [1, 2, 3, 4, 5];
/// The grid the grid sweep is compared with (no per-pixel truth is affordable).
pub const GRID_REFERENCE: usize = 7;
/// Map height of the grid sweep's rasterisations, texels (the width is twice).
pub const GRID_MAP_HEIGHT: usize = 64;
/// The merge angle used where neither the scene nor the map states the capture light's
/// width (the bundled scenes' 3°).
pub const DEFAULT_CAPTURE_WIDTH_DEG: f64 = 3.0;
/// A setting below this ΔE95 (CIEDE2000) is invisible: a ΔE00 of 1 is the figure commonly
/// taken as just noticeable side by side.
pub const INVISIBLE_DE: f64 = 1.0;
/// Pixels on the longer edge of the grid the per-pixel work is timed on (the errors are
/// measured on the evaluation grid, `--side`): a few milliseconds of work per setting, so
/// that what a call costs once (threads woken, rows laid out) is not scaled to the whole
/// artwork as if it were per pixel, as a 32-pixel grid would (×165 for the icon).
pub const TIMING_SIDE: usize = 128;
/// Pixels on the longer edge of the grid a method's error is measured on where one
/// lighting is shown (boards' panels, the app's readout; [`method_error`]).
pub const METHOD_ERROR_SIDE: usize = 32;
/// A frame budget for live previews on the CPU, milliseconds (30 frames a second).
pub const LIVE_FRAME_MS: f64 = 1000.0 / 30.0;

/// Where an environment comes from.
pub enum SourceKind {
    /// A map read from a file.
    Map(LatLong),
    /// A scene (a preset applied), rasterised at its artwork.
    Scene(Box<Scene>),
}

/// One environment of the report, named as its tables name it.
pub struct Source {
    /// `grace`, `a-small-gallery/evening`.
    pub name: String,
    /// The map or scene.
    pub kind: SourceKind,
}

/// A map file's name in the report: its stem (`grace` for `grace.hdr`).
pub fn map_source_name(path: &std::path::Path) -> String {
    path.file_stem().map_or("map".into(), |s| s.to_string_lossy().into_owned())
}

/// A scene's environments in the report: the scene as saved and each preset (or only
/// `preset`), named `stem` and `stem/preset`.
pub fn scene_sources(scene: &Scene, preset: Option<&str>) -> Result<Vec<Source>, SceneError> {
    let stem = scene.path.file_name().map_or("scene".into(), |n| {
        n.to_string_lossy().replace(".scene.json", "").replace(".json", "")
    });
    let presets: Vec<Option<String>> = match preset {
        Some(p) => vec![Some(p.to_string())],
        None => std::iter::once(None)
            .chain(scene.document.presets.iter().map(|p| Some(p.name.clone())))
            .collect(),
    };
    presets
        .into_iter()
        .map(|p| {
            Ok(match &p {
                Some(p) => Source {
                    name: format!("{stem}/{p}"),
                    kind: SourceKind::Scene(Box::new(scene.with_preset(p)?)),
                },
                None => {
                    Source { name: stem.clone(), kind: SourceKind::Scene(Box::new(scene.clone())) }
                }
            })
        })
        .collect()
}

/// The light directions of the capture an artwork was fitted from, where its sidecar names
/// a capture (.lp) that is there (as given, or beside the artwork at `artwork_path`);
/// empty otherwise. The twin is fitted at these.
pub fn capture_lights(
    file: &crate::rti::RtiFile,
    artwork_path: &std::path::Path,
) -> Vec<glam::Vec3> {
    file.sidecar
        .fit
        .as_ref()
        .and_then(|f| {
            let p = std::path::PathBuf::from(&f.capture);
            let beside = artwork_path.parent().map(|d| d.join(&p));
            [Some(p), beside].into_iter().flatten().find(|c| c.is_file())
        })
        .and_then(|lp| crate::rti::capture::Capture::read_lp(&lp).ok())
        .map(|entries| entries.iter().map(|e| e.dir).collect())
        .unwrap_or_default()
}

/// What a report measures and how hard it tries.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// Pixels per side of the evaluation grid over the artwork.
    pub side: usize,
    /// Timing repeats (fewer where one run takes long).
    pub repeats: usize,
    /// The capture light's angular width for the merge (else the scene's or map's).
    pub capture_width_rad: Option<f64>,
    /// The synthetic capture's model error (part of every environment).
    pub synthetic: bool,
    /// The stiff and extreme cases.
    pub stiff: bool,
    /// Height of the map scenes are rasterised at (the sweep's largest; the width is twice).
    pub map_height: usize,
    /// K of the K × K grids the grid sweep of a scene measures (against
    /// [`GRID_REFERENCE`]).
    pub grids: Vec<usize>,
    /// Where a hardware GPU exists: its preview frame of `per-light`, which the live
    /// budget then reads instead of the CPU's time.
    pub gpu: Option<std::sync::Arc<dyn GpuFrameTimer>>,
}

/// Times the app's preview frame on a GPU, for the live budget where one exists. The
/// binary supplies it with a hardware adapter (`gpu::PreviewFrameTimer`; the library's
/// core names no wgpu type); a software adapter is never asked, its frames say nothing of
/// a GPU's.
pub trait GpuFrameTimer: Send + Sync + std::fmt::Debug {
    /// The adapter, "name (backend)".
    fn adapter(&self) -> String;
    /// The preview's frame of the whole artwork `rti` (values `encoding`) lit per light
    /// by `lights` (directions in the artwork's frame, rgb / E_c), milliseconds; `None`
    /// where the adapter cannot draw it.
    fn per_light_ms(&self, rti: &Rti, encoding: Encoding, lights: &[(DVec3, DVec3)])
        -> Option<f64>;
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self {
            side: 32,
            repeats: 3,
            capture_width_rad: None,
            synthetic: true,
            stiff: true,
            map_height: pipeline::DEFAULT_MAP_HEIGHT,
            grids: GRIDS.to_vec(),
            gpu: None,
        }
    }
}

/// One method × setting under one environment.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// The environment's name ([`Source::name`]).
    pub environment: String,
    /// `ptm` or `hsh` (the artwork), `hsh-twin` or `ptm-twin` (its twin).
    pub model: &'static str,
    /// The method's name ([`crate::relight::Method::name`]: `moments`, `lights`, …).
    pub method: &'static str,
    /// The plot's curve this row lies on.
    pub curve: String,
    /// The setting within the method: `map 256x128`, `N=256, median cut, 3°`, `order 4`,
    /// `K=3 (vs K=7)`.
    pub setting: String,
    /// The map the method read (`512x256`).
    pub map: String,
    /// Lights per grid node (0: no sampling).
    pub lights: usize,
    /// K of the K × K grid of environments across the artwork (1: one map at its centre).
    pub grid: usize,
    /// Light preparation: sampling, merging, sums (and rasterising, for the grid sweep),
    /// milliseconds (median of the repeats).
    pub prep_ms: f64,
    /// Per-pixel work, nanoseconds per pixel (median of the repeats over the evaluation
    /// grid; the fused LRGB display path runs near 1 ns).
    pub pixel_ns: f64,
    /// `prep_ms` plus the per-pixel work over the whole artwork, milliseconds.
    pub frame_ms: f64,
    /// `prep_ms` plus the preview's frame of the whole artwork on the GPU
    /// ([`ReportOptions::gpu`]), milliseconds; `None` where it was not timed there (no
    /// hardware adapter, or not a `per-light` setting that could be live).
    pub gpu_frame_ms: Option<f64>,
    /// The errors against the row's reference (`reference`, or K = [`GRID_REFERENCE`] for
    /// the grid sweep).
    #[serde(flatten)]
    pub errors: Errors,
}

/// What the adaptive light count chose under one environment at one budget.
#[derive(Debug, Clone, Serialize)]
pub struct AutoChoice {
    /// The budget (ΔE95).
    pub budget_de95: f64,
    /// Lights asked of the sampler.
    pub count: usize,
    /// Lights it gave (the row's `lights`).
    pub lights: usize,
    /// The choice's own estimate (ΔE00 at the 97.5th percentile of its 8 × 8 grid).
    pub estimate_de: f64,
    /// Whether the estimate was within the budget (else the least estimate was taken).
    pub within_budget: bool,
    /// The choice's time, milliseconds (part of the row's `prep_ms`).
    pub choice_ms: f64,
    /// The row's measured ΔE95 against `reference` on the evaluation grid.
    pub de95: f64,
}

/// The paper's HSH claim under one environment: each row against its own model's
/// reference.
#[derive(Debug, Clone, Serialize)]
pub struct ClaimRow {
    /// What the row is: `PTM moments`, `HSH hsh-sh order 3 (the paper's)`, ….
    pub label: String,
    /// The errors against its own model's `reference`.
    #[serde(flatten)]
    pub errors: Errors,
}

/// Where the HSH error comes from, measured.
#[derive(Debug, Clone, Serialize)]
pub struct HshDiagnosis {
    /// ΔE95 of `hsh-sh` at SH orders 3, 4 and 5 (base map).
    pub de95_sh: [f64; 3],
    /// ΔE95 of `hsh-direct` (base map).
    pub de95_direct: f64,
    /// ΔE95 of `hsh-direct` with every texel more than 75° from the normal removed (from
    /// the method and from the reference alike).
    pub de95_direct_no_horizon: f64,
    /// The HSH model's reference over the PTM's (mean luminance): the models' brightness.
    pub hsh_over_ptm_brightness: f64,
    /// `hsh-sh` order 5 brightness over `hsh-direct`'s (1: the SH→HSH change of basis is
    /// normalised as the direct projection).
    pub sh5_over_direct_brightness: f64,
    /// Plain words: which of truncation, horizon, normalisation or the model it is.
    pub verdict: String,
}

/// The synthetic capture under one environment: the fits against the true rendering.
#[derive(Debug, Clone, Serialize)]
pub struct SynthRow {
    /// The fit to the synthetic capture: `ptm-lrgb` or `hsh9`.
    pub model: &'static str,
    /// `reference` (the fit's own truth: all of it is model error) or a method.
    pub method: &'static str,
    /// Against the surface's true rendering under the map: what the fit and the method lose.
    pub vs_truth: Errors,
    /// Against the fit's `reference`: what the method loses.
    pub vs_reference: Errors,
}

/// What the pipeline left out for a scene, and what that saved.
#[derive(Debug, Clone, Serialize)]
pub struct Skipped {
    /// Texels of the scene's map (width × height).
    pub texels_total: usize,
    /// Texels in front of the artwork's plane, the only ones the rasteriser visits.
    pub texels_visited: usize,
    /// Rasterising as the pipeline does (front hemisphere only, emitters that are off or
    /// behind the artwork left out), milliseconds (median of the repeats).
    pub raster_ms: f64,
    /// Rasterising the whole sphere (every texel, emitters behind kept), milliseconds:
    /// minus [`Skipped::raster_ms`], what leaving them out saves.
    pub raster_whole_sphere_ms: f64,
    /// The fixtures the rasteriser left out, as `id (reason)`: `spot-2 (off)`.
    pub fixtures_skipped: Vec<String>,
    /// Patches of the bounce (0: no surface reflects, the bounce is left out).
    pub bounce_patches: usize,
    /// Rasterising without the bounce, milliseconds: [`Skipped::raster_ms`] minus this
    /// is the bounce's cost.
    pub raster_no_bounce_ms: f64,
    /// Fixtures whose beam reaches none of the grid's nodes (field angle or the IES
    /// table's zero region): their direct light is left out of every node's map (their
    /// light on the room still feeds the bounce).
    pub beams_missing_nodes: Vec<String>,
    /// K of the K × K grid the scene needs (`pipeline::default_grid`; 1 where the light
    /// barely changes across the artwork).
    pub grid_needed: usize,
    /// Rasterising that grid's maps with nothing kept, milliseconds (median of the
    /// repeats).
    pub grid_raster_ms: f64,
    /// The same with every fixture's parts kept ([`crate::envmap::RasterCache`]): what a
    /// dimming or switching step leaves to do.
    pub grid_raster_kept_ms: f64,
    /// The same with one track light moved each time (a drag step: its parts drawn again,
    /// the rest kept); `None` where no track light is on.
    pub grid_raster_moved_ms: Option<f64>,
    /// Light preparation of a 3 × 3 grid in the grid sweep, milliseconds (NaN where the
    /// sweep did not run K = 3).
    pub grid3_prep_ms: f64,
    /// Light preparation of a 1 × 1 grid in the grid sweep, milliseconds (NaN where the
    /// sweep did not run K = 1).
    pub grid1_prep_ms: f64,
}

/// Everything measured under one environment.
#[derive(Debug, Clone, Serialize)]
pub struct EnvReport {
    /// The environment's name ([`Source::name`]).
    pub name: String,
    /// `map` or `scene`.
    pub kind: &'static str,
    /// The size of the map the sweep started from (`512x256`).
    pub map: String,
    /// The capture's illuminance `E_c` lights are divided by: a scene's
    /// `capture.illuminance_lux` (lux), else 1 (and 1 for maps, whose units are the file's).
    pub capture_lux: f64,
    /// The capture light's angular width, the merge angle of the claim (degrees).
    pub capture_width_deg: f64,
    /// The time of `reference` for the artwork on the base map, milliseconds.
    pub reference_ms: f64,
    /// Every setting of the sweeps, the artwork's and its twin's.
    pub rows: Vec<Row>,
    /// The fastest of the artwork's settings with ΔE95 below [`INVISIBLE_DE`], as
    /// `method setting`.
    pub fastest_invisible: Option<String>,
    /// The adaptive light count at each budget of [`AUTO_BUDGETS_DE95`].
    pub auto: Vec<AutoChoice>,
    /// The HSH claim's rows.
    pub claim: Vec<ClaimRow>,
    /// Where the HSH error comes from.
    pub hsh: Option<HshDiagnosis>,
    /// The synthetic capture's fits (empty unless [`ReportOptions::synthetic`]).
    pub synthetic: Vec<SynthRow>,
    /// What the scene let the pipeline leave out (scenes only).
    pub skipped: Option<Skipped>,
    /// This environment's share of the report's run time.
    pub elapsed_s: f64,
}

/// A setting to use, chosen from the rows of every environment.
#[derive(Debug, Clone, Serialize)]
pub struct Recommendation {
    /// The setting as `method setting` (for stills: the fastest with ΔE95 below
    /// [`INVISIBLE_DE`] under every environment; for the live preview: the least visible
    /// within [`LIVE_FRAME_MS`]); `None` where no setting qualifies.
    pub setting: Option<String>,
    /// Its worst ΔE95 over the environments (NaN without a setting).
    pub worst_de95: f64,
    /// Its worst frame time over the environments, milliseconds (NaN without a setting).
    pub worst_frame_ms: f64,
    /// Why, in one sentence for the summary.
    pub why: String,
}

/// The whole report, as `report.json` holds it.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The artwork's name as given (its file name).
    pub artwork: String,
    /// The artwork's rows' `model`: `ptm`, `hsh` or `web` (the twin's: `hsh-twin`, `ptm-twin`).
    pub artwork_model: &'static str,
    /// The artwork's width and height, pixels.
    pub artwork_size: [usize; 2],
    /// The evaluation grid's width and height ([`subsample`]), pixels.
    pub evaluated_size: [usize; 2],
    /// Whether the artwork's values are sRGB-encoded or linear.
    pub encoding: Encoding,
    /// The CPU the times were taken on, and its thread count.
    pub machine: String,
    /// Threads of rayon's pool while timing.
    pub threads: usize,
    /// How the twin was made.
    pub twin: twin::TwinInfo,
    /// One report per environment, in the order of the sources.
    pub environments: Vec<EnvReport>,
    /// The stiff and extreme cases (empty unless [`ReportOptions::stiff`]).
    pub stiff: Vec<stiff::StiffCase>,
    /// For stills and exports: the fastest invisible setting.
    pub recommendation: Recommendation,
    /// For the live preview: the least visible within [`LIVE_FRAME_MS`].
    pub live: Recommendation,
    /// The second timing of the rows that could be live ([`sweep::retime`]).
    pub retiming: Retiming,
    /// The HSH twin under a map SH of order 3 holds exactly: `hsh-sh` against `hsh-direct`.
    pub normalisation: Normalisation,
    /// The report's run time, seconds.
    pub total_s: f64,
}

/// `hsh-sh` (order 3) against `hsh-direct` on a map that order-3 SH represents exactly:
/// all that can differ is the normalisation of the SH → HSH change of basis.
#[derive(Debug, Clone, Serialize)]
pub struct Normalisation {
    /// `hsh-sh`'s mean luminance over `hsh-direct`'s (1: normalised alike).
    pub brightness_ratio: f64,
    /// Relative RMSE of `hsh-sh` against `hsh-direct` (0 for an exact change of basis).
    pub rel_rmse: f64,
}

/// Progress: `(done, total, what)`.
pub type Progress<'a> = &'a (dyn Fn(usize, usize, &str) + Sync);

/// The CPU's model name (from /proc/cpuinfo; else the architecture) and the thread count.
fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    format!("{cpu}, {} threads", rayon::current_num_threads())
}

/// Settings per environment, for the progress bar.
fn steps_of(src: &Source, sizes: usize, grids: usize) -> usize {
    // The artwork's full sweep, the twin's family sweep, the grid, four more ticks.
    let full = sizes
        + 3
        + 2 * LIGHT_COUNTS.len()
        + MIN_ANGLES_DEG.len()
        + 1
        + LIGHT_COUNTS.len()
        + AUTO_BUDGETS_DE95.len();
    let twin = sizes + 3;
    let grid = match src.kind {
        SourceKind::Scene(_) => grids + 1,
        SourceKind::Map(_) => 0,
    };
    full + twin + grid + 4
}

/// Run the whole report: `rti` (the artwork, named `artwork_name`, its values `encoding`)
/// subsampled to [`ReportOptions::side`], its twin fitted at `capture_lights` (the dome's
/// where empty), every source swept, then the stiff cases, the normalisation check and the
/// recommendations. `progress` hears of every setting.
pub fn run(
    artwork_name: &str,
    rti: &Rti,
    encoding: Encoding,
    capture_lights: &[glam::Vec3],
    sources: &[Source],
    opts: &ReportOptions,
    progress: Progress,
) -> Result<Report, PipelineError> {
    let start = Instant::now();
    let sub = subsample(rti, opts.side);
    let timing_rti = subsample(rti, TIMING_SIDE.max(opts.side));
    let full_px = rti.width() * rti.height();
    let (twin_rti, twin_info) = twin::twin(&sub, capture_lights)?;
    // Web-format RTIs, whatever their basis, stand on the PTM side of the claim: they take
    // `moments` (summed over every texel), and the HSH methods are for HSH files; their
    // twin is an HSH of 9 terms.
    let is_ptm = !matches!(rti, Rti::Hsh(_));
    let art_name = match rti {
        Rti::Ptm(_) => "ptm",
        Rti::Hsh(_) => "hsh",
        Rti::Web(_) => "web",
    };
    let synthetic = if opts.synthetic { Some(twin::Synthetic::new()?) } else { None };
    let mut envs = Vec::new();
    let mut kept = Vec::new();
    let grids = opts.grids.len();
    let mut total: usize = sources.iter().map(|s| steps_of(s, 5, grids)).sum();
    let mut done = 0usize;
    for src in sources {
        let mut encoding_here = encoding;
        let (base, frame, e_c, width, scene) = match &src.kind {
            SourceKind::Map(m) => {
                let n = m.meta.artwork_normal.unwrap_or(DVec3::NEG_Z);
                let frame = ArtworkFrame::facing(n, DVec3::Y)
                    .or_else(|| ArtworkFrame::facing(n, DVec3::NEG_Z))
                    .unwrap_or(ArtworkFrame { right: DVec3::X, up: DVec3::Y, normal: DVec3::Z });
                (m.clone(), frame, 1.0, m.meta.capture_width_rad, None)
            }
            SourceKind::Scene(s) => {
                // The scene's own capture settings, through the one lighting pipeline.
                let ov = pipeline::Overrides {
                    map_height: Some(opts.map_height),
                    ..pipeline::Overrides::default()
                };
                let st = pipeline::Settings::resolve(s, rti, encoding, &ov)?;
                let map = rasterise(s, &st.raster()).0;
                encoding_here = st.encoding;
                let a = &s.artwork;
                (map, ArtworkFrame::of(a), st.capture_lux, a.capture_angular_width_rad, Some(s))
            }
        };
        let art = Model {
            name: art_name,
            rti: &sub,
            full: rti,
            timing: &timing_rti,
            encoding: encoding_here,
            full_px,
            retime: true,
        };
        let other = Model {
            name: if is_ptm { "hsh-twin" } else { "ptm-twin" },
            rti: &twin_rti,
            full: &twin_rti,
            timing: &twin_rti,
            encoding: encoding_here,
            full_px,
            retime: false,
        };
        let capture_width_rad =
            opts.capture_width_rad.or(width).unwrap_or(DEFAULT_CAPTURE_WIDTH_DEG.to_radians());
        let sizes = map_sizes(&base);
        total = total + steps_of(src, sizes.len(), grids) - steps_of(src, 5, grids);
        let env = Env {
            name: &src.name,
            base,
            sizes,
            frame,
            e_c,
            capture_width_rad,
            repeats: opts.repeats,
            kept: Default::default(),
        };
        let env_start = Instant::now();
        let mut tick = |what: &str| {
            done += 1;
            progress(done.min(total), total, &format!("{}: {what}", src.name));
        };
        tick("reference");
        let (art_ref, reference_ms) = env.reference(&art, &env.base);
        let (other_ref, _) = env.reference(&other, &env.base);
        let mut rows = sweep::method_sweep(&env, &art, &art_ref, true, &mut tick)?;
        let (auto_rows, auto) = sweep::auto_sweep(&env, &art, &art_ref, &mut tick)?;
        rows.extend(auto_rows);
        rows.extend(sweep::method_sweep(&env, &other, &other_ref, false, &mut tick)?);
        if let Some(scene) = scene {
            rows.extend(sweep::grid_sweep(&env, &art, scene, &opts.grids, &mut tick)?);
        }
        tick("HSH claim");
        let ((ptm, ptm_ref), (hsh, hsh_ref)) = if is_ptm {
            ((&art, &art_ref), (&other, &other_ref))
        } else {
            ((&other, &other_ref), (&art, &art_ref))
        };
        let (claim, diagnosis) = claim::hsh_claim(&env, &rows, ptm.name, hsh, ptm_ref, hsh_ref)?;
        tick("synthetic capture");
        let synthetic = match &synthetic {
            Some(s) => s.rows(&env.base, &env.frame, env.e_c)?,
            None => Vec::new(),
        };
        tick("skipped work");
        let skipped = scene.map(|s| skipped::skipped(s, &rows, opts.repeats, opts.map_height));
        let fastest_invisible = recommend::fastest_invisible(&rows, art.name);
        envs.push(EnvReport {
            name: src.name.clone(),
            kind: if scene.is_some() { "scene" } else { "map" },
            map: size_of(&env.base),
            capture_lux: e_c,
            capture_width_deg: capture_width_rad.to_degrees(),
            reference_ms,
            rows,
            fastest_invisible,
            auto,
            claim,
            hsh: Some(diagnosis),
            synthetic,
            skipped,
            elapsed_s: env_start.elapsed().as_secs_f64(),
        });
        kept.extend(env.kept.into_inner());
    }
    progress(total, total, "re-timing the settings that could be live");
    let retiming = sweep::retime(
        &mut envs,
        &kept,
        (&timing_rti, rti),
        (2 * opts.repeats + 1).min(RETIME_ROUNDS),
        opts.gpu.as_deref(),
    );
    drop(kept);
    for e in &mut envs {
        e.fastest_invisible = recommend::fastest_invisible(&e.rows, art_name);
    }
    progress(total, total, "stiff cases");
    let stiff = if opts.stiff { stiff::all() } else { Vec::new() };
    let normalisation = claim::normalisation(if is_ptm { &twin_rti } else { &sub }, encoding)?;
    let recommendation = recommend::recommend(&envs, art_name, None, None);
    let live =
        recommend::recommend(&envs, art_name, Some(LIVE_FRAME_MS), retiming.gpu_adapter.as_deref());
    Ok(Report {
        artwork: artwork_name.to_string(),
        artwork_model: art_name,
        artwork_size: [rti.width(), rti.height()],
        evaluated_size: [sub.width(), sub.height()],
        encoding,
        machine: machine(),
        threads: rayon::current_num_threads(),
        twin: twin_info,
        environments: envs,
        stiff,
        recommendation,
        live,
        retiming,
        normalisation,
        total_s: start.elapsed().as_secs_f64(),
    })
}
