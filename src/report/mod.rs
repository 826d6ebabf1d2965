//! `vitrine report`: the error of every relighting method against its run time, for one
//! artwork under a set of environments, and the checks of the numerics.
//!
//! Each environment (a map, or a scene rasterised at its artwork) gets a sweep of every
//! method of [`crate::relight`] and its parameters, each compared with `reference` (every
//! texel of the full-size map a light through `per-light`) on an evaluation grid of the
//! artwork's pixels ([`subsample`]): relative RMSE and maximum in linear light, CIEDE2000
//! on the display image at one exposure ([`metrics`]). Run times are medians of repeats,
//! light preparation (sampling, sums, rasterising for the grid) apart from the per-pixel
//! work, which is measured per pixel and scaled to the whole artwork.
//!
//! Beside the sweep: the artwork's HSH twin ([`twin`]: an HSH fitted to the PTM's own
//! renderings at its capture's lights) for the paper's claim about HSH, a synthetic capture
//! with known reflectance for the error of the fit itself, the stiff cases of [`stiff`],
//! and what each scene let the pipeline leave out. [`output`] writes CSV, JSON, plots and
//! the markdown summary.

pub mod metrics;
pub mod output;
pub mod stiff;
pub mod twin;

use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::color::luminance;
use crate::envmap::{rasterise, LatLong, RasterOptions};
use crate::relight::frame::ArtworkFrame;
use crate::relight::pipeline::{self, PipelineError};
use crate::relight::grid::{linear_image, SumGrid};
use crate::relight::per_light::per_light_image;
use crate::relight::{self, Environment, Method, Options, RelightError};
use crate::rti::{Encoding, Rti};
use crate::sampling::{self, DirLight};
use crate::scene::model::SceneError;
use crate::scene::Scene;
use metrics::{Errors, Reference};

/// Lights swept for `lights` and `per-light`.
pub const LIGHT_COUNTS: [usize; 6] = [4, 16, 64, 256, 1024, 4096];
/// Merge angles swept for `lights` at 256 (degrees; 0 is in the light-count sweep).
pub const MIN_ANGLES_DEG: [f64; 4] = [2.0, 5.0, 10.0, 20.0];
/// The smallest map width swept.
pub const MIN_MAP_WIDTH: usize = 32;
/// Grid sizes swept for scenes, against [`GRID_REFERENCE`].
pub const GRIDS: [usize; 5] = [1, 2, 3, 4, 5];
/// The grid the grid sweep is compared with (no per-pixel truth is affordable).
pub const GRID_REFERENCE: usize = 7;
/// Map height of the grid sweep's rasterisations.
pub const GRID_MAP_HEIGHT: usize = 64;
/// Map height scenes are rasterised at for the sweep by default (the probes' 128).
pub const SCENE_MAP_HEIGHT: usize = 128;
/// The merge angle used where neither the scene nor the map states the capture light's
/// width (the bundled scenes' 3°).
pub const DEFAULT_CAPTURE_WIDTH_DEG: f64 = 3.0;
/// A setting below this ΔE95 is invisible.
pub const INVISIBLE_DE: f64 = 1.0;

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
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self {
            side: 32,
            repeats: 3,
            capture_width_rad: None,
            synthetic: true,
            stiff: true,
            map_height: SCENE_MAP_HEIGHT,
            grids: GRIDS.to_vec(),
        }
    }
}

/// One method × setting under one environment.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub environment: String,
    /// `ptm` (the artwork), `hsh-twin` (its HSH twin).
    pub model: &'static str,
    pub method: &'static str,
    /// The plot's curve this row lies on.
    pub curve: String,
    pub setting: String,
    /// The map the method read (`512x256`).
    pub map: String,
    /// Lights per grid node (0: no sampling).
    pub lights: usize,
    pub grid: usize,
    /// Light preparation: sampling, merging, sums (and rasterising, for the grid sweep).
    pub prep_ms: f64,
    /// Per-pixel work per pixel.
    pub pixel_ns: f64,
    /// `prep_ms` plus the per-pixel work over the whole artwork.
    pub frame_ms: f64,
    #[serde(flatten)]
    pub errors: Errors,
}

/// The paper's HSH claim under one environment: each row against its own model's
/// reference.
#[derive(Debug, Clone, Serialize)]
pub struct ClaimRow {
    pub label: String,
    #[serde(flatten)]
    pub errors: Errors,
}

/// Where the HSH error comes from, measured.
#[derive(Debug, Clone, Serialize)]
pub struct HshDiagnosis {
    /// ΔE95 of `hsh-sh` at orders 3, 4, 5 and of `hsh-direct` (base map).
    pub de95_sh: [f64; 3],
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
    pub texels_total: usize,
    pub texels_visited: usize,
    /// Rasterising the whole sphere (every texel, emitters behind kept) minus what runs.
    pub raster_ms: f64,
    pub raster_whole_sphere_ms: f64,
    pub fixtures_skipped: Vec<String>,
    /// Patches of the bounce (0: no surface reflects, the bounce is left out).
    pub bounce_patches: usize,
    pub raster_no_bounce_ms: f64,
    /// The grid the scene needs (`pipeline::default_grid`) and the prep time of 3 × 3 and
    /// 1 × 1 grids from the sweep.
    pub grid_needed: usize,
    pub grid3_prep_ms: f64,
    pub grid1_prep_ms: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct EnvReport {
    pub name: String,
    pub kind: &'static str,
    pub map: String,
    pub capture_lux: f64,
    pub capture_width_deg: f64,
    pub reference_ms: f64,
    pub rows: Vec<Row>,
    /// The fastest PTM setting with ΔE95 < 1.
    pub fastest_invisible: Option<String>,
    pub claim: Vec<ClaimRow>,
    pub hsh: Option<HshDiagnosis>,
    pub synthetic: Vec<SynthRow>,
    pub skipped: Option<Skipped>,
    /// This environment's share of the report's run time.
    pub elapsed_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Recommendation {
    /// The setting with ΔE95 < 1 under every environment and the least worst frame time.
    pub setting: Option<String>,
    pub worst_de95: f64,
    pub worst_frame_ms: f64,
    pub why: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub artwork: String,
    /// The artwork's rows' `model`: `ptm` or `hsh` (the twin's: `hsh-twin`, `ptm-twin`).
    pub artwork_model: &'static str,
    pub artwork_size: [usize; 2],
    pub evaluated_size: [usize; 2],
    pub encoding: Encoding,
    pub machine: String,
    pub threads: usize,
    pub twin: twin::TwinInfo,
    pub environments: Vec<EnvReport>,
    pub stiff: Vec<stiff::StiffCase>,
    /// For stills and exports: the fastest invisible setting.
    pub recommendation: Recommendation,
    /// For the live preview: the least visible within [`LIVE_FRAME_MS`].
    pub live: Recommendation,
    /// The HSH twin under a map SH of order 3 holds exactly: `hsh-sh` against `hsh-direct`.
    pub normalisation: Normalisation,
    pub total_s: f64,
}

/// `hsh-sh` (order 3) against `hsh-direct` on a map that order-3 SH represents exactly:
/// all that can differ is the normalisation of the SH → HSH change of basis.
#[derive(Debug, Clone, Serialize)]
pub struct Normalisation {
    pub brightness_ratio: f64,
    pub rel_rmse: f64,
}

fn normalisation(twin: &Rti, encoding: Encoding) -> Result<Normalisation, RelightError> {
    // Band-limited (degree ≤ 2 in the direction), positive: 1 + 0.4 y + 0.3 x + 0.2 x z.
    let map =
        LatLong::from_fn(128, 64, |d| DVec3::splat(1.0 + 0.4 * d.y + 0.3 * d.x + 0.2 * d.x * d.z));
    let env = Environment::Map(map);
    let frame = ArtworkFrame { right: DVec3::X, up: DVec3::Y, normal: DVec3::Z };
    let image = |method| -> Result<Vec<f32>, RelightError> {
        let o = Options::new(method, encoding, 1.0);
        let (sums, _) = relight::sums_of(twin, &env, &frame, &o)?;
        Ok(linear_image(twin, &SumGrid::single(sums), encoding))
    };
    let direct = Reference::new(image(Method::HshDirect)?, 1.0);
    let e = direct.compare(&image(Method::HshSh)?);
    Ok(Normalisation { brightness_ratio: e.brightness_ratio, rel_rmse: e.rel_rmse })
}

/// Progress: `(done, total, what)`.
pub type Progress<'a> = &'a (dyn Fn(usize, usize, &str) + Sync);

/// Every `step`-th pixel of `rti` (rows and columns) as an RTI of its own, so that any
/// method runs on it unchanged; `step` is chosen so the grid has about `side` pixels on its
/// longer edge.
pub fn subsample(rti: &Rti, side: usize) -> Rti {
    let (w, h) = (rti.width(), rti.height());
    let step = w.max(h).div_ceil(side.max(1)).max(1);
    let xs: Vec<usize> = (0..w).step_by(step).map(|x| x + (step / 2).min(w - 1 - x)).collect();
    let ys: Vec<usize> = (0..h).step_by(step).map(|y| y + (step / 2).min(h - 1 - y)).collect();
    let pick = |bytes: &[u8], per: usize| -> Vec<u8> {
        let mut out = Vec::with_capacity(xs.len() * ys.len() * per);
        for &y in &ys {
            for &x in &xs {
                let i = (y * w + x) * per;
                out.extend_from_slice(&bytes[i..i + per]);
            }
        }
        out
    };
    match rti {
        Rti::Ptm(p) => {
            let mut q = p.clone();
            q.width = xs.len();
            q.height = ys.len();
            q.coeffs = pick(&p.coeffs, p.coeffs_per_pixel());
            q.rgb = if p.rgb.is_empty() { Vec::new() } else { pick(&p.rgb, 3) };
            Rti::Ptm(q)
        }
        Rti::Hsh(hs) => {
            let mut q = hs.clone();
            q.width = xs.len();
            q.height = ys.len();
            q.data = pick(&hs.data, 3 * hs.terms);
            Rti::Hsh(q)
        }
    }
}

pub use crate::stats::timed;

/// What a method prepares before the per-pixel work.
enum Prepared {
    Grid(SumGrid),
    /// `(direction in the artwork frame, rgb / E_c)`.
    Lights(Vec<(DVec3, DVec3)>),
}

/// One model (the artwork or its twin) on its evaluation grid.
struct Model<'a> {
    name: &'static str,
    rti: &'a Rti,
    encoding: Encoding,
    /// Pixels of the whole artwork, for the frame time.
    full_px: usize,
}

impl Model<'_> {
    fn pixels(&self, p: &Prepared) -> Vec<f32> {
        match p {
            Prepared::Grid(g) => linear_image(self.rti, g, self.encoding),
            Prepared::Lights(l) => per_light_image(self.rti, l, self.encoding),
        }
    }
}

/// `reference` on a map: every texel a light through `per-light`, displayed at the
/// exposure that shows its own centre at the capture's level (the display comparison's
/// one exposure).
fn reference(
    rti: &Rti,
    encoding: Encoding,
    map: &LatLong,
    frame: &ArtworkFrame,
    e_c: f64,
) -> Reference {
    let lights = in_artwork(&relight::texel_lights(map, frame.normal), frame, e_c);
    let ratio = illuminance_ratio(&lights);
    let linear = per_light_image(rti, &lights, encoding);
    let exposure = if ratio > 0.0 && ratio.is_finite() { 1.0 / ratio } else { 1.0 };
    Reference::new(linear, exposure)
}

/// The error of `opts` (its method and settings) on one map against `reference` on the
/// same map, over the report's evaluation grid of `side` pixels: the figure a report row
/// gives for this setting under this map. Boards print it per panel.
pub fn method_error(
    rti: &Rti,
    map: &LatLong,
    frame: &ArtworkFrame,
    opts: &Options,
    side: usize,
) -> Result<Errors, RelightError> {
    let sub = subsample(rti, side);
    let truth = reference(&sub, opts.encoding, map, frame, opts.capture_lux);
    let relit = relight::relight(&sub, &[Environment::Map(map.clone())], frame, opts)?;
    Ok(truth.compare(&relit.linear))
}

/// Lights in the artwork frame, divided by `E_c`.
fn in_artwork(lights: &[DirLight], frame: &ArtworkFrame, e_c: f64) -> Vec<(DVec3, DVec3)> {
    lights.iter().map(|l| (frame.to_artwork(l.direction), l.rgb / e_c)).collect()
}

/// The illuminance of artwork-frame lights over `E_c` (luminance).
fn illuminance_ratio(lights: &[(DVec3, DVec3)]) -> f64 {
    luminance(lights.iter().map(|(d, rgb)| *rgb * d.z.max(0.0)).sum())
}

/// The map at every size from `base` down to [`MIN_MAP_WIDTH`] wide.
fn map_sizes(base: &LatLong) -> Vec<LatLong> {
    let mut out = vec![base.clone()];
    while let Some(m) =
        out.last().filter(|m| m.width() / 2 >= MIN_MAP_WIDTH).and_then(LatLong::halved)
    {
        out.push(m);
    }
    out
}

fn size_of(m: &LatLong) -> String {
    format!("{}x{}", m.width(), m.height())
}

/// One environment's context shared by its settings.
struct Env<'a> {
    name: &'a str,
    base: LatLong,
    sizes: Vec<LatLong>,
    frame: ArtworkFrame,
    e_c: f64,
    capture_width_rad: f64,
    repeats: usize,
}

impl Env<'_> {
    fn options(&self, method: Method, encoding: Encoding) -> Options {
        Options::new(method, encoding, self.e_c)
    }

    /// `reference` for a model on a map: the image, its time and the exposure of the
    /// display comparison (the reference's own centre at the capture's level).
    fn reference(&self, model: &Model, map: &LatLong) -> (Reference, f64) {
        let (ms, r) = timed(1, || reference(model.rti, model.encoding, map, &self.frame, self.e_c));
        (r, ms)
    }

    #[allow(clippy::too_many_arguments)]
    fn row(
        &self,
        model: &Model,
        reference: &Reference,
        method: Method,
        curve: &str,
        setting: String,
        map: String,
        grid: usize,
        mut prepare: impl FnMut() -> Result<(Prepared, usize), RelightError>,
    ) -> Result<Row, RelightError> {
        let (prep_ms, prepared) = timed(self.repeats, &mut prepare);
        let (prepared, lights) = prepared?;
        let (pixel_ms, linear) = timed(self.repeats, || model.pixels(&prepared));
        let px = (model.rti.width() * model.rti.height()).max(1) as f64;
        let pixel_ns = pixel_ms * 1e6 / px;
        Ok(Row {
            environment: self.name.to_string(),
            model: model.name,
            method: method.name(),
            curve: curve.to_string(),
            setting,
            map,
            lights,
            grid,
            prep_ms,
            pixel_ns,
            frame_ms: prep_ms + pixel_ns * model.full_px as f64 * 1e-6,
            errors: reference.compare(&linear),
        })
    }

    fn sums_row(
        &self,
        model: &Model,
        reference: &Reference,
        opts: &Options,
        map: &LatLong,
        curve: &str,
        setting: String,
    ) -> Result<Row, RelightError> {
        let env = Environment::Map(map.clone());
        self.row(model, reference, opts.method, curve, setting, size_of(map), 1, || {
            let (s, n) = relight::sums_of(model.rti, &env, &self.frame, opts)?;
            Ok((Prepared::Grid(SumGrid::single(s)), n))
        })
    }

    fn per_light_row(
        &self,
        model: &Model,
        reference: &Reference,
        opts: &Options,
        setting: String,
    ) -> Result<Row, RelightError> {
        let env = Environment::Map(self.base.clone());
        self.row(
            model,
            reference,
            Method::PerLight,
            "per-light",
            setting,
            size_of(&self.base),
            1,
            || {
                let lights = relight::lights_of(&env, self.frame.normal, opts);
                let n = lights.len();
                Ok((Prepared::Lights(in_artwork(&lights, &self.frame, self.e_c)), n))
            },
        )
    }
}

/// An angle in a setting's label (degrees, as few digits as it needs).
fn degrees(a: f64) -> String {
    let r = (a * 10.0).round() / 10.0;
    format!("{r}°")
}

fn sampler_name(s: sampling::Method) -> &'static str {
    match s {
        sampling::Method::MedianCut => "median cut",
        sampling::Method::Sis => "SIS",
    }
}

/// The exact sum method of a model's family: `moments` for PTMs, `hsh-direct` for HSH.
fn exact_method(rti: &Rti) -> Method {
    match rti {
        Rti::Ptm(_) => Method::Moments,
        Rti::Hsh(_) => Method::HshDirect,
    }
}

/// The sweep of one model under one environment: its family's sums (PTM: `moments` at
/// every map size; HSH: `hsh-sh` at SH orders 3–5 and `hsh-direct` at every map size),
/// then for the artwork (`full`) sampled lights by both samplers, merge angles and
/// `per-light`; a PTM twin gets only the two `lights` rows the claim table reads.
fn sweep(
    env: &Env,
    model: &Model,
    reference: &Reference,
    full: bool,
    tick: &mut dyn FnMut(&str),
) -> Result<Vec<Row>, RelightError> {
    let mut rows = Vec::new();
    let exact = exact_method(model.rti);
    let base = env.options(exact, model.encoding);
    if exact == Method::HshDirect {
        for order in 3..=5 {
            tick("hsh-sh");
            let o = Options { sh_order: order, ..env.options(Method::HshSh, model.encoding) };
            let setting = format!("order {order}");
            rows.push(env.sums_row(model, reference, &o, &env.base, "hsh-sh", setting)?);
        }
    }
    for m in &env.sizes {
        tick(exact.name());
        let setting = format!("map {}", size_of(m));
        rows.push(env.sums_row(model, reference, &base, m, exact.name(), setting)?);
    }
    let cw = env.capture_width_rad.to_degrees();
    let merged = |a: f64| {
        let o = Options { method: Method::Lights, min_angle_rad: a.to_radians(), ..base.clone() };
        let setting = format!("N=256, median cut, {}", degrees(a));
        env.sums_row(model, reference, &o, &env.base, "lights (merge angle)", setting)
    };
    if !full {
        if exact == Method::Moments {
            for a in [0.0, cw] {
                tick("lights");
                rows.push(merged(a)?);
            }
        }
        return Ok(rows);
    }
    for sampler in [sampling::Method::MedianCut, sampling::Method::Sis] {
        for n in LIGHT_COUNTS {
            tick("lights");
            let o = Options { method: Method::Lights, count: n, sampler, ..base.clone() };
            let curve = format!("lights ({})", sampler_name(sampler));
            let setting = format!("N={n}, {}, {}", sampler_name(sampler), degrees(0.0));
            rows.push(env.sums_row(model, reference, &o, &env.base, &curve, setting)?);
        }
    }
    let mut angles: Vec<f64> = MIN_ANGLES_DEG.to_vec();
    if cw > 0.0 && !angles.iter().any(|a| degrees(*a) == degrees(cw)) {
        angles.push(cw);
        angles.sort_by(f64::total_cmp);
    }
    for a in angles {
        tick("merge");
        rows.push(merged(a)?);
    }
    for n in LIGHT_COUNTS {
        tick("per-light");
        let o = Options { method: Method::PerLight, count: n, ..base.clone() };
        rows.push(env.per_light_row(model, reference, &o, format!("N={n}, median cut"))?);
    }
    Ok(rows)
}

/// The grid sweep of a scene: the exact sums (`moments`, `hsh-direct`) at K × K nodes (each
/// node's map rasterised), against [`GRID_REFERENCE`].
fn grid_sweep(
    env: &Env,
    model: &Model,
    scene: &Scene,
    grids: &[usize],
    tick: &mut dyn FnMut(&str),
) -> Result<Vec<Row>, RelightError> {
    let raster = RasterOptions { height: GRID_MAP_HEIGHT, ..RasterOptions::default() };
    let exact = exact_method(model.rti);
    let opts = env.options(exact, model.encoding);
    let image = |k: usize| -> Result<Prepared, RelightError> {
        let envs = pipeline::environments(scene, k, &raster);
        let nodes = envs
            .iter()
            .map(|e| relight::sums_of(model.rti, e, &env.frame, &opts).map(|s| s.0))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Prepared::Grid(SumGrid { k, nodes }))
    };
    tick("grid reference");
    let truth = model.pixels(&image(GRID_REFERENCE)?);
    let exposure = 1.0
        / relight::sums_of(model.rti, &Environment::Map(env.base.clone()), &env.frame, &opts)
            .map(|s| s.0.illuminance_ratio())
            .unwrap_or(1.0)
            .max(f64::MIN_POSITIVE);
    let reference = Reference::new(truth, exposure);
    let map = format!("{}x{}", 2 * GRID_MAP_HEIGHT, GRID_MAP_HEIGHT);
    let mut rows = Vec::new();
    for &k in grids {
        tick("grid");
        let setting = format!("K={k} (vs K={GRID_REFERENCE})");
        rows.push(env.row(
            model,
            &reference,
            exact,
            &format!("grid ({})", exact.name()),
            setting,
            map.clone(),
            k,
            || Ok((image(k)?, 0)),
        )?);
    }
    Ok(rows)
}

/// The map with every texel further than `max_deg` from the normal set to zero.
fn without_horizon(map: &LatLong, normal: DVec3, max_deg: f64) -> LatLong {
    let mut out = map.clone();
    let c = max_deg.to_radians().cos();
    for j in 0..map.height() {
        for i in 0..map.width() {
            if map.texel_direction(i, j).dot(normal) < c {
                out.set(i, j, glam::Vec3::ZERO);
            }
        }
    }
    out
}

fn find<'a>(rows: &'a [Row], model: &str, method: &str, setting: &str) -> Option<&'a Row> {
    rows.iter().find(|r| r.model == model && r.method == method && r.setting == setting)
}

/// The claim table and the diagnosis of the HSH error.
fn hsh_claim(
    env: &Env,
    rows: &[Row],
    ptm_name: &str,
    hsh: &Model,
    ptm_ref: &Reference,
    hsh_ref: &Reference,
) -> Result<(Vec<ClaimRow>, HshDiagnosis), RelightError> {
    let hsh_name = hsh.name;
    let base = format!("map {}", size_of(&env.base));
    let cw = env.capture_width_rad.to_degrees();
    let picks = [
        ("PTM moments", ptm_name, "moments", base.clone()),
        (
            "PTM lights N=256, no merge",
            ptm_name,
            "lights",
            format!("N=256, median cut, {}", degrees(0.0)),
        ),
        (
            "PTM lights N=256, merged at the capture width",
            ptm_name,
            "lights",
            format!("N=256, median cut, {}", degrees(cw)),
        ),
        ("HSH hsh-sh order 3 (the paper's)", hsh_name, "hsh-sh", "order 3".into()),
        ("HSH hsh-sh order 4", hsh_name, "hsh-sh", "order 4".into()),
        ("HSH hsh-sh order 5", hsh_name, "hsh-sh", "order 5".into()),
        ("HSH hsh-direct", hsh_name, "hsh-direct", base.clone()),
    ];
    let mut claim = Vec::new();
    for (label, model, method, setting) in picks {
        if let Some(r) = find(rows, model, method, &setting) {
            claim.push(ClaimRow { label: label.into(), errors: r.errors });
        }
    }
    let de = |method: &str, setting: &str| {
        find(rows, hsh_name, method, setting).map_or(f64::NAN, |r| r.errors.de95)
    };
    let de95_sh = [de("hsh-sh", "order 3"), de("hsh-sh", "order 4"), de("hsh-sh", "order 5")];
    let de95_direct = de("hsh-direct", &base);
    // The horizon: 75° and beyond removed from both the method and the reference (the
    // reference of what remains is the full one less the removed texels' lights).
    let cut = without_horizon(&env.base, env.frame.normal, 75.0);
    let removed = {
        let mut m = env.base.clone();
        for (t, c) in m.texels_mut().iter_mut().zip(cut.texels()) {
            if *c != glam::Vec3::ZERO {
                *t = glam::Vec3::ZERO;
            }
        }
        m
    };
    let removed_img = hsh.pixels(&Prepared::Lights(in_artwork(
        &relight::texel_lights(&removed, env.frame.normal),
        &env.frame,
        env.e_c,
    )));
    let cut_linear: Vec<f32> =
        hsh_ref.linear.iter().zip(&removed_img).map(|(a, b)| (a - b).max(0.0)).collect();
    let cut_ref = Reference::new(cut_linear, hsh_ref.exposure);
    let o = env.options(Method::HshDirect, hsh.encoding);
    let cut_row = env.sums_row(hsh, &cut_ref, &o, &cut, "hsh-direct", "no horizon".into())?;
    let brightness = |method: &str, setting: &str| {
        find(rows, hsh_name, method, setting).map_or(f64::NAN, |r| r.errors.brightness_ratio)
    };
    let hsh_over_ptm = ptm_ref.compare(&hsh_ref.linear).brightness_ratio;
    let sh5_over_direct = brightness("hsh-sh", "order 5") / brightness("hsh-direct", &base);
    let d = HshDiagnosis {
        de95_sh,
        de95_direct,
        de95_direct_no_horizon: cut_row.errors.de95,
        hsh_over_ptm_brightness: hsh_over_ptm,
        sh5_over_direct_brightness: sh5_over_direct,
        verdict: String::new(),
    };
    let verdict = hsh_verdict(&d, brightness("hsh-sh", "order 3"));
    claim.push(ClaimRow {
        label: "HSH hsh-direct, texels beyond 75° removed".into(),
        errors: cut_row.errors,
    });
    Ok((claim, HshDiagnosis { verdict, ..d }))
}

/// The diagnosis in plain words, from the measured figures.
fn hsh_verdict(d: &HshDiagnosis, sh3_brightness: f64) -> String {
    let mut out = Vec::new();
    let gap = d.de95_sh[0] - d.de95_direct;
    if gap > 0.5 * d.de95_sh[0].max(1e-9) && d.de95_sh[0] >= INVISIBLE_DE {
        out.push(format!(
            "truncating the map to order-3 SH is most of HSH's error here (ΔE95 {:.2} with SH against {:.2} projected directly; order 5 gives {:.2}), and it makes the artwork {:.0} % {}",
            d.de95_sh[0],
            d.de95_direct,
            d.de95_sh[2],
            (sh3_brightness - 1.0).abs() * 100.0,
            if sh3_brightness >= 1.0 { "too bright" } else { "too dark" }
        ));
    } else {
        out.push(format!(
            "truncation to SH costs little here (ΔE95 {:.2} with order-3 SH, {:.2} direct)",
            d.de95_sh[0], d.de95_direct
        ));
    }
    if d.de95_direct >= INVISIBLE_DE && d.de95_direct_no_horizon < 0.5 * d.de95_direct {
        out.push(format!(
            "what remains comes from light near the horizon, where the HSH basis was never constrained by the capture (ΔE95 {:.2}, {:.2} with texels beyond 75° removed)",
            d.de95_direct, d.de95_direct_no_horizon
        ));
    } else {
        out.push(format!(
            "light near the horizon is not the cause (ΔE95 {:.2} direct, {:.2} without texels beyond 75°)",
            d.de95_direct, d.de95_direct_no_horizon
        ));
    }
    if (d.sh5_over_direct_brightness - 1.0).abs() >= 0.01 {
        out.push(format!(
            "even at order 5 the SH route's brightness is {:+.1} % off the direct projection's (truncation left over: see the normalisation check on a band-limited map)",
            (d.sh5_over_direct_brightness - 1.0) * 100.0
        ));
    }
    out.push(format!(
        "the HSH model itself (of the same surface) is {:.1} % {} than the PTM under this light",
        (d.hsh_over_ptm_brightness - 1.0).abs() * 100.0,
        if d.hsh_over_ptm_brightness >= 1.0 { "brighter" } else { "darker" }
    ));
    let mut s = out.join("; ");
    s.push('.');
    s[..1].to_uppercase() + &s[1..]
}

/// What a scene let the pipeline leave out, timed.
fn skipped(scene: &Scene, rows: &[Row], repeats: usize, height: usize) -> Skipped {
    let opts = RasterOptions { height, ..RasterOptions::default() };
    let (raster_ms, (map, stats)) = timed(repeats, || rasterise(scene, &opts));
    let whole = RasterOptions { whole_sphere: true, ..opts.clone() };
    let (raster_whole_sphere_ms, _) = timed(repeats, || rasterise(scene, &whole));
    let nb = RasterOptions { bounce: false, ..opts.clone() };
    let (raster_no_bounce_ms, _) = timed(repeats, || rasterise(scene, &nb));
    let grid_prep = |k: usize| {
        rows.iter()
            .find(|r| r.curve.starts_with("grid") && r.grid == k)
            .map_or(f64::NAN, |r| r.prep_ms)
    };
    Skipped {
        texels_total: map.width() * map.height(),
        texels_visited: stats.texels_visited,
        raster_ms,
        raster_whole_sphere_ms,
        fixtures_skipped: stats
            .skipped
            .iter()
            .map(|s| format!("{} ({})", s.id, s.reason))
            .collect(),
        bounce_patches: stats.bounce_patches,
        raster_no_bounce_ms,
        grid_needed: pipeline::default_grid(scene),
        grid3_prep_ms: grid_prep(3),
        grid1_prep_ms: grid_prep(1),
    }
}

/// Settings the per-environment summary and the recommendation choose from: the
/// artwork's own rows of the sweeps that run at a single point.
fn candidates<'a>(rows: &'a [Row], artwork: &'a str) -> impl Iterator<Item = &'a Row> {
    rows.iter().filter(move |r| r.model == artwork && !r.curve.starts_with("grid"))
}

/// A frame budget for live previews on the CPU (30 frames a second).
pub const LIVE_FRAME_MS: f64 = 1000.0 / 30.0;

/// The setting to choose. Without a budget: the fastest with ΔE95 < 1 under every
/// environment (else the one with the smallest worst ΔE95). With `max_frame_ms`: among the
/// settings within it under every environment, the one with the smallest mean ΔE95 (the
/// worst is often one environment's, shared by every fast setting).
fn recommend(envs: &[EnvReport], artwork: &str, max_frame_ms: Option<f64>) -> Recommendation {
    use std::collections::BTreeMap;
    // setting -> (worst ΔE95, worst frame ms, environments seen, summed ΔE95)
    let mut by: BTreeMap<String, (f64, f64, usize, f64)> = BTreeMap::new();
    for e in envs {
        for r in candidates(&e.rows, artwork) {
            let key = format!("{} {}", r.method, r.setting);
            let v = by.entry(key).or_insert((0.0, 0.0, 0, 0.0));
            v.0 = v.0.max(r.errors.de95);
            v.1 = v.1.max(r.frame_ms);
            v.2 += 1;
            v.3 += r.errors.de95;
        }
    }
    let n = envs.len();
    // Map sizes differ between environments; a setting must have run everywhere.
    let all: Vec<_> = by.into_iter().filter(|(_, v)| v.2 == n).collect();
    let pick = |k: &String, v: &(f64, f64, usize, f64), why: String| Recommendation {
        setting: Some(k.clone()),
        worst_de95: v.0,
        worst_frame_ms: v.1,
        why,
    };
    let none = |why: &str| Recommendation {
        setting: None,
        worst_de95: f64::NAN,
        worst_frame_ms: f64::NAN,
        why: why.into(),
    };
    if let Some(budget) = max_frame_ms {
        return match all
            .iter()
            .filter(|(_, v)| v.1 <= budget)
            .min_by(|a, b| a.1 .3.total_cmp(&b.1 .3).then(a.1 .1.total_cmp(&b.1 .1)))
        {
            Some((k, v)) => pick(
                k,
                v,
                format!(
                    "the least visible setting on average within {budget:.0} ms a frame on this CPU under all {n} environments (mean ΔE95 {:.2}, worst {:.2}{}, at most {:.1} ms)",
                    v.3 / n as f64,
                    v.0,
                    if v.0 < INVISIBLE_DE { ", invisible" } else { "" },
                    v.1
                ),
            ),
            None => none("no setting keeps within the frame budget under every environment"),
        };
    }
    let invisible =
        all.iter().filter(|(_, v)| v.0 < INVISIBLE_DE).min_by(|a, b| a.1 .1.total_cmp(&b.1 .1));
    match invisible {
        Some((k, v)) => pick(
            k,
            v,
            format!(
                "the fastest setting whose ΔE95 stays below {INVISIBLE_DE} under all {n} environments (worst {:.2}, at most {:.1} ms a frame on this machine)",
                v.0, v.1
            ),
        ),
        None => match all.iter().min_by(|a, b| a.1 .0.total_cmp(&b.1 .0)) {
            Some((k, v)) => pick(
                k,
                v,
                "no setting is invisible under every environment; this one has the smallest worst ΔE95".into(),
            ),
            None => none("no setting ran under every environment"),
        },
    }
}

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
    let full = sizes + 3 + 2 * LIGHT_COUNTS.len() + MIN_ANGLES_DEG.len() + 1 + LIGHT_COUNTS.len();
    let twin = sizes + 3;
    let grid = match src.kind {
        SourceKind::Scene(_) => grids + 1,
        SourceKind::Map(_) => 0,
    };
    full + twin + grid + 4
}

/// Run the whole report.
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
    let full_px = rti.width() * rti.height();
    let (twin_rti, twin_info) = twin::twin(&sub, capture_lights)?;
    let is_ptm = matches!(rti, Rti::Ptm(_));
    let art_name = if is_ptm { "ptm" } else { "hsh" };
    let synthetic = if opts.synthetic { Some(twin::Synthetic::new()?) } else { None };
    let mut envs = Vec::new();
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
        let art = Model { name: art_name, rti: &sub, encoding: encoding_here, full_px };
        let other = Model {
            name: if is_ptm { "hsh-twin" } else { "ptm-twin" },
            rti: &twin_rti,
            encoding: encoding_here,
            full_px,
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
        };
        let env_start = Instant::now();
        let mut tick = |what: &str| {
            done += 1;
            progress(done.min(total), total, &format!("{}: {what}", src.name));
        };
        tick("reference");
        let (art_ref, reference_ms) = env.reference(&art, &env.base);
        let (other_ref, _) = env.reference(&other, &env.base);
        let mut rows = sweep(&env, &art, &art_ref, true, &mut tick)?;
        rows.extend(sweep(&env, &other, &other_ref, false, &mut tick)?);
        if let Some(scene) = scene {
            rows.extend(grid_sweep(&env, &art, scene, &opts.grids, &mut tick)?);
        }
        tick("HSH claim");
        let ((ptm, ptm_ref), (hsh, hsh_ref)) = if is_ptm {
            ((&art, &art_ref), (&other, &other_ref))
        } else {
            ((&other, &other_ref), (&art, &art_ref))
        };
        let (claim, diagnosis) = hsh_claim(&env, &rows, ptm.name, hsh, ptm_ref, hsh_ref)?;
        tick("synthetic capture");
        let synthetic = match &synthetic {
            Some(s) => s.rows(&env.base, &env.frame, env.e_c)?,
            None => Vec::new(),
        };
        tick("skipped work");
        let skipped = scene.map(|s| skipped(s, &rows, opts.repeats, opts.map_height));
        let fastest_invisible = candidates(&rows, art.name)
            .filter(|r| r.errors.de95 < INVISIBLE_DE)
            .min_by(|a, b| a.frame_ms.total_cmp(&b.frame_ms))
            .map(|r| format!("{} {}", r.method, r.setting));
        envs.push(EnvReport {
            name: src.name.clone(),
            kind: if scene.is_some() { "scene" } else { "map" },
            map: size_of(&env.base),
            capture_lux: e_c,
            capture_width_deg: capture_width_rad.to_degrees(),
            reference_ms,
            rows,
            fastest_invisible,
            claim,
            hsh: Some(diagnosis),
            synthetic,
            skipped,
            elapsed_s: env_start.elapsed().as_secs_f64(),
        });
    }
    progress(total, total, "stiff cases");
    let stiff = if opts.stiff { stiff::all() } else { Vec::new() };
    let normalisation = normalisation(if is_ptm { &twin_rti } else { &sub }, encoding)?;
    let recommendation = recommend(&envs, art_name, None);
    let live = recommend(&envs, art_name, Some(LIVE_FRAME_MS));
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
        normalisation,
        total_s: start.elapsed().as_secs_f64(),
    })
}
