//! The sweep: every method and setting of [`crate::relight`] on one model (the artwork or
//! its twin) under one environment, timed and compared with `reference`, and for scenes the
//! grid sweep of K × K environments across the artwork. One [`Row`] per setting.

use glam::DVec3;

use super::{
    AutoChoice, Row, AUTO_BUDGETS_DE95, GRID_MAP_HEIGHT, GRID_REFERENCE, LIGHT_COUNTS,
    MIN_ANGLES_DEG, MIN_MAP_WIDTH,
};
use crate::envmap::{LatLong, RasterOptions};
use crate::relight::frame::ArtworkFrame;
use crate::relight::grid::{linear_image, SumGrid};
use crate::relight::metrics::{in_artwork, map_reference, subsample, Errors, Reference};
use crate::relight::per_light::per_light_image;
use crate::relight::pipeline;
use crate::relight::{self, adaptive, Environment, Method, Options, RelightError};
use crate::rti::{Encoding, Rti};
use crate::sampling;
use crate::scene::Scene;
use crate::stats::timed;

/// What a method prepares before the per-pixel work.
pub(super) enum Prepared {
    /// Sums at a K × K grid of nodes (K = 1 for a single map), for the pixel dot product.
    Grid(SumGrid),
    /// Lights for `per-light`: `(direction in the artwork frame, rgb / E_c)`.
    Lights(Vec<(DVec3, DVec3)>),
}

/// One model (the artwork or its twin) on its evaluation grid.
pub(super) struct Model<'a> {
    /// The rows' `model`: `ptm`, `hsh` (the artwork) or `hsh-twin`, `ptm-twin`.
    pub(super) name: &'static str,
    /// The model subsampled to the evaluation grid.
    pub(super) rti: &'a Rti,
    /// The model at its full size, where the adaptive light count is chosen (as the
    /// pipeline chooses it for the whole artwork; the twin exists only on the grid).
    pub(super) full: &'a Rti,
    /// The model subsampled to the timing grid ([`super::TIMING_SIDE`]): the per-pixel
    /// work is timed there, on enough pixels that a call's fixed cost (threads woken,
    /// rows laid out) is not scaled up to the whole artwork as if it were per pixel.
    pub(super) timing: &'a Rti,
    /// Whether its values are sRGB-encoded or linear.
    pub(super) encoding: Encoding,
    /// Pixels of the whole artwork, for the frame time.
    pub(super) full_px: usize,
    /// Whether its rows that could be live are kept for [`retime`] (the artwork's; the
    /// twin is never recommended).
    pub(super) retime: bool,
}

impl Model<'_> {
    /// The linear image (RGB floats, rows top-down) of what `p` prepared.
    pub(super) fn pixels(&self, p: &Prepared) -> Vec<f32> {
        self.pixels_of(self.rti, p)
    }

    /// The same for `rti` (the evaluation or the timing grid of this model).
    fn pixels_of(&self, rti: &Rti, p: &Prepared) -> Vec<f32> {
        match p {
            Prepared::Grid(g) => linear_image(rti, g, self.encoding),
            Prepared::Lights(l) => per_light_image(rti, l, self.encoding),
        }
    }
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
    let truth = map_reference(&sub, opts.encoding, map, frame, opts.capture_lux);
    let relit = relight::relight(&sub, &[Environment::Map(map.clone())], frame, opts)?;
    Ok(truth.compare(&relit.linear))
}

/// The map at every size from `base` down to [`MIN_MAP_WIDTH`] wide.
pub(super) fn map_sizes(base: &LatLong) -> Vec<LatLong> {
    let mut out = vec![base.clone()];
    while let Some(m) =
        out.last().filter(|m| m.width() / 2 >= MIN_MAP_WIDTH).and_then(LatLong::halved)
    {
        out.push(m);
    }
    out
}

/// A map's size as the tables give it: `512x256`.
pub(super) fn size_of(m: &LatLong) -> String {
    format!("{}x{}", m.width(), m.height())
}

/// One environment's context shared by its settings.
pub(super) struct Env<'a> {
    /// The environment's name in the tables (`grace`, `a-small-gallery/evening`).
    pub(super) name: &'a str,
    /// The map at its full size (a map file's, or the scene rasterised at the artwork).
    pub(super) base: LatLong,
    /// [`map_sizes`] of `base`: every size the sums are swept at.
    pub(super) sizes: Vec<LatLong>,
    /// The artwork's frame (x right, y up, z its normal).
    pub(super) frame: ArtworkFrame,
    /// The capture's illuminance `E_c`: every light enters as `E_k / E_c` (a scene's
    /// `capture.illuminance_lux` in lux, else 1; 1 for maps, whose units are the file's).
    pub(super) e_c: f64,
    /// The capture light's angular width, the merge angle of the claim's rows (radians;
    /// the bundled scenes' 3° is 0.052).
    pub(super) capture_width_rad: f64,
    /// Timing repeats per setting.
    pub(super) repeats: usize,
    /// What [`Env::row`] kept for [`retime`]: the rows that could be live.
    pub(super) kept: std::cell::RefCell<Vec<Kept>>,
}

/// A row's prepared lighting, kept for [`retime`].
pub(super) struct Kept {
    /// The row's environment, method, curve, setting, map and grid, which find it again.
    key: (String, &'static str, String, String, String, usize),
    /// What the row's method prepared.
    prepared: Prepared,
    /// The values' encoding under this environment.
    encoding: Encoding,
}

/// Rows whose first frame time is within this many live frame budgets are re-timed by
/// [`retime`]: the others cannot be live whatever the noise.
pub const RETIME_WITHIN_BUDGETS: f64 = 3.0;
/// The most rounds of [`retime`].
pub const RETIME_ROUNDS: usize = 7;

/// What [`retime`] did, for the summary.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Retiming {
    /// Rows re-timed.
    pub rows: usize,
    /// Rounds over all of them.
    pub rounds: usize,
    /// Its run time, seconds.
    pub seconds: f64,
    /// The GPU the `per-light` rows among them were also timed on
    /// ([`super::ReportOptions::gpu`]), "name (backend)".
    pub gpu_adapter: Option<String>,
    /// Rows timed on it.
    pub gpu_rows: usize,
}

/// The per-pixel work of every kept row timed again, in `rounds` interleaved rounds (each
/// round times every row once, environment after environment), and each row's `pixel_ns`
/// and `frame_ms` set from the median over the rounds. Timed one after the other, a
/// setting's repeats all fall in the same second, and on a shared machine a second can be
/// twice as slow as the next (another guest takes a core); interleaved, a slow second
/// costs each setting one round of its median, so the live budget compares settings, not
/// seconds. The light preparation keeps its first timing (small beside the pixels for
/// the settings that could be live). With a GPU, each `per-light` row's preview frame of
/// the whole artwork (`full`) is timed there too, into `gpu_frame_ms`.
pub(super) fn retime(
    envs: &mut [super::EnvReport],
    kept: &[Kept],
    (timing, full): (&Rti, &Rti),
    rounds: usize,
    gpu: Option<&dyn super::GpuFrameTimer>,
) -> Retiming {
    let start = std::time::Instant::now();
    let full_px = full.width() * full.height();
    let rounds = rounds.max(1);
    let px = (timing.width() * timing.height()).max(1) as f64;
    let mut times = vec![Vec::with_capacity(rounds); kept.len()];
    for _ in 0..rounds {
        for (k, t) in kept.iter().zip(&mut times) {
            let (ms, image) = crate::stats::time_ms(|| match &k.prepared {
                Prepared::Grid(g) => linear_image(timing, g, k.encoding),
                Prepared::Lights(l) => per_light_image(timing, l, k.encoding),
            });
            std::hint::black_box(image);
            t.push(ms);
        }
    }
    let mut gpu_rows = 0;
    for (k, mut t) in kept.iter().zip(times) {
        let gpu_ms = match (&k.prepared, gpu) {
            (Prepared::Lights(l), Some(g)) => g.per_light_ms(full, k.encoding, l),
            _ => None,
        };
        gpu_rows += usize::from(gpu_ms.is_some());
        let (env, method, curve, setting, map, grid) = &k.key;
        let rows = envs.iter_mut().filter(|e| &e.name == env).flat_map(|e| e.rows.iter_mut());
        for r in rows.filter(|r| {
            r.method == *method
                && &r.curve == curve
                && &r.setting == setting
                && &r.map == map
                && r.grid == *grid
        }) {
            r.pixel_ns = crate::stats::median(&mut t) * 1e6 / px;
            r.frame_ms = r.prep_ms + r.pixel_ns * full_px as f64 * 1e-6;
            r.gpu_frame_ms = gpu_ms.map(|g| r.prep_ms + g);
        }
    }
    Retiming {
        rows: kept.len(),
        rounds,
        seconds: start.elapsed().as_secs_f64(),
        gpu_adapter: gpu.filter(|_| gpu_rows > 0).map(|g| g.adapter()),
        gpu_rows,
    }
}

impl Env<'_> {
    /// Options of `method` at this environment's capture illuminance.
    pub(super) fn options(&self, method: Method, encoding: Encoding) -> Options {
        Options::new(method, encoding, self.e_c)
    }

    /// `reference` for a model on a map: the image, its time and the exposure of the
    /// display comparison (the reference's own centre at the capture's level).
    pub(super) fn reference(&self, model: &Model, map: &LatLong) -> (Reference, f64) {
        let (ms, r) =
            timed(1, || map_reference(model.rti, model.encoding, map, &self.frame, self.e_c));
        (r, ms)
    }

    /// One row: `prepare` timed (light preparation), then the per-pixel work timed and
    /// compared with `reference`.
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
        let linear = model.pixels(&prepared);
        let (pixel_ms, _) = timed(self.repeats, || model.pixels_of(model.timing, &prepared));
        let px = (model.timing.width() * model.timing.height()).max(1) as f64;
        let pixel_ns = pixel_ms * 1e6 / px;
        let frame_ms = prep_ms + pixel_ns * model.full_px as f64 * 1e-6;
        if model.retime
            && grid == 1
            && !curve.starts_with("grid")
            && frame_ms <= RETIME_WITHIN_BUDGETS * super::LIVE_FRAME_MS
        {
            self.kept.borrow_mut().push(Kept {
                key: (
                    self.name.to_string(),
                    method.name(),
                    curve.to_string(),
                    setting.clone(),
                    map.clone(),
                    grid,
                ),
                prepared,
                encoding: model.encoding,
            });
        }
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
            frame_ms,
            gpu_frame_ms: None,
            errors: reference.compare(&linear),
        })
    }

    /// The row of a method whose preparation is a single set of sums on `map`.
    pub(super) fn sums_row(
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

    /// The row of `per-light` with `opts`'s sampled lights on the base map.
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
                let lights = relight::lights_of(&env, opts);
                let n = lights.len();
                Ok((Prepared::Lights(in_artwork(&lights, &self.frame, self.e_c)), n))
            },
        )
    }
}

impl Env<'_> {
    /// The row of `per-light` with its light count chosen within `budget`
    /// ([`adaptive::choose`] on the whole artwork, up to [`adaptive::DEFAULT_MAX_COUNT`];
    /// the choice is part of the light preparation), and what the choice made of it.
    pub(super) fn auto_row(
        &self,
        model: &Model,
        reference: &Reference,
        base: &Options,
        budget: f64,
    ) -> Result<(Row, AutoChoice), RelightError> {
        let opts = Options {
            method: Method::PerLight,
            count: adaptive::DEFAULT_MAX_COUNT,
            auto_de95: Some(budget),
            ..base.clone()
        };
        let mut last = None;
        let row = self.row(
            model,
            reference,
            Method::PerLight,
            AUTO_CURVE,
            auto_setting(budget),
            size_of(&self.base),
            1,
            || {
                let c = adaptive::choose(model.full, &self.base, &self.frame, &opts, budget);
                let lights = in_artwork(&c.lights, &self.frame, self.e_c);
                let n = lights.len();
                last = Some(c);
                Ok((Prepared::Lights(lights), n))
            },
        )?;
        let c = last.ok_or_else(|| RelightError::Unsupported("no choice was made".into()))?;
        let choice = AutoChoice {
            budget_de95: budget,
            count: c.count,
            lights: c.lights.len(),
            estimate_de: c.estimate_de,
            within_budget: c.within_budget,
            choice_ms: c.cost_ms,
            de95: row.errors.de95,
        };
        Ok((row, choice))
    }
}

/// The plot's curve of the adaptive light count's rows.
pub(super) const AUTO_CURVE: &str = "per-light (auto)";

/// The setting of the adaptive rows at `budget`: `auto ΔE95≤0.75` (the same under every
/// environment, so the recommendation can compare it; the count is in `lights`).
pub(super) fn auto_setting(budget: f64) -> String {
    format!("auto ΔE95≤{budget}")
}

/// The adaptive light count's rows of one model (the artwork) under one environment, one
/// per budget of [`AUTO_BUDGETS_DE95`], with what each choice made.
pub(super) fn auto_sweep(
    env: &Env,
    model: &Model,
    reference: &Reference,
    tick: &mut dyn FnMut(&str),
) -> Result<(Vec<Row>, Vec<AutoChoice>), RelightError> {
    let base = env.options(Method::PerLight, model.encoding);
    let mut rows = Vec::new();
    let mut choices = Vec::new();
    for budget in AUTO_BUDGETS_DE95 {
        tick(AUTO_CURVE);
        let (row, choice) = env.auto_row(model, reference, &base, budget)?;
        rows.push(row);
        choices.push(choice);
    }
    Ok((rows, choices))
}

/// An angle in a setting's label (degrees, as few digits as it needs).
pub(super) fn degrees(a: f64) -> String {
    let r = (a * 10.0).round() / 10.0;
    format!("{r}°")
}

/// A sampler as the settings name it.
fn sampler_name(s: sampling::Method) -> &'static str {
    match s {
        sampling::Method::MedianCut => "median cut",
        sampling::Method::Sis => "SIS",
    }
}

/// The exact sum method of a model's family: `moments` for PTMs, `hsh-direct` for HSH.
fn exact_method(rti: &Rti) -> Method {
    match rti {
        Rti::Ptm(_) | Rti::Web(_) => Method::Moments,
        Rti::Hsh(_) => Method::HshDirect,
    }
}

/// The sweep of one model under one environment: its family's sums (PTM: `moments` at
/// every map size; HSH: `hsh-sh` at SH orders 3–5 and `hsh-direct` at every map size),
/// then for the artwork (`full`) sampled lights by both samplers, merge angles and
/// `per-light`; a PTM twin gets only the two `lights` rows the claim table reads.
pub(super) fn method_sweep(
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
pub(super) fn grid_sweep(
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
