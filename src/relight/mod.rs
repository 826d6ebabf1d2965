//! Relighting an RTI in its environment (Ludwig & Meyer §III).
//!
//! Units: the relit image is in the units of the point-light EXR — 1.0 is the full scale
//! of the file under one light of the capture's illuminance `E_c` at normal incidence —
//! because every light enters as `E_k / E_c`. The display image then maps the artwork
//! centre's illuminance to the capture's exposure (or a fixed exposure; see
//! [`Exposure`]), applies a filmic tone curve and the sRGB transfer.
//!
//! Methods ([`Method`]): `moments` (exact texel integrals, no sampling), `lights` (sampled
//! lights, the paper's), `per-light` (each light decoded before summing), `hsh-sh` and
//! `hsh-direct` (the paper's HSH pipeline and its exact variant), `reference` (every
//! texel a light through `per-light`).

pub mod adaptive;
pub mod display;
pub mod fast;
pub mod frame;
pub mod grid;
pub mod metrics;
pub mod per_light;
pub mod pipeline;
pub mod sums;
pub mod tone;
pub mod weights;

use glam::{DMat3, DVec3};
use serde::Serialize;

use crate::color::adapt::{Adaptation, Cat};
use crate::color::luminance;
use crate::envmap::{sh, LatLong};
use crate::rti::pyramid::Window;
use crate::rti::{Encoding, Rti};
use crate::sampling::{self, DirLight};
use frame::{ArtworkFrame, Hang};
use grid::SumGrid;
use sums::Sums;

/// How the RTI is relit by its environment (`--method`; see the module's docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Eq. 3's sums integrated exactly over every texel of the map (PTM): no sampling.
    Moments,
    /// Eq. 3's sums over N sampled lights (median cut or SIS, optional merge).
    Lights,
    /// Every sampled light evaluated per pixel, clamped and decoded before weighting.
    PerLight,
    /// HSH: SH of the map (order 3 unless asked), rotated, through Gautron's SH→HSH
    /// change of basis.
    HshSh,
    /// HSH: the map projected straight onto the HSH basis over the upper hemisphere.
    HshDirect,
    /// Every texel of the map as lights (a 2 × 2 Gauss rule, horizon texels cut) through
    /// `per-light`: the model's truth.
    Reference,
}

impl crate::choice::Choice for Method {
    const ALL: &'static [Self] = &[
        Self::Moments,
        Self::Lights,
        Self::PerLight,
        Self::HshSh,
        Self::HshDirect,
        Self::Reference,
    ];

    fn label(self) -> &'static str {
        Self::name(self)
    }

    fn about(self) -> &'static str {
        match self {
            Self::Moments => "Eq. 3's sums integrated exactly over every texel (PTM)",
            Self::Lights => "Eq. 3's sums over N sampled lights (the paper's)",
            Self::PerLight => "every sampled light decoded per pixel before summing",
            Self::HshSh => "HSH: the map's SH through Gautron's SH-to-HSH change of basis",
            Self::HshDirect => "HSH: the map projected straight onto the HSH basis",
            Self::Reference => "every texel of the map a light through per-light: the truth",
        }
    }
}

impl Method {
    /// This method where `rti` can take it, else the exact one it can: `moments` is for
    /// PTMs (and Relight's web format, whose sums it takes over every texel),
    /// `hsh-direct` and `hsh-sh` for HSH.
    pub fn applicable(self, rti: &Rti) -> Self {
        match (self, matches!(rti, Rti::Hsh(_))) {
            (Self::Moments, true) => Self::HshDirect,
            (Self::HshSh | Self::HshDirect, false) => Self::Moments,
            (m, _) => m,
        }
    }

    /// Whether the method evaluates each light per pixel (`per-light`, `reference`): no
    /// sums, one environment.
    pub fn is_per_light(self) -> bool {
        matches!(self, Self::PerLight | Self::Reference)
    }

    /// The method's name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Moments => "moments",
            Self::Lights => "lights",
            Self::PerLight => "per-light",
            Self::HshSh => "hsh-sh",
            Self::HshDirect => "hsh-direct",
            Self::Reference => "reference",
        }
    }
}

/// Why an artwork could not be relit.
#[derive(Debug, thiserror::Error)]
pub enum RelightError {
    /// The method cannot take this artwork or environment, e.g. "moments needs an
    /// environment map, not a light list"; the CLI adds the flags that would do.
    #[error("{0}")]
    Unsupported(String),
}

/// What lights the artwork at one point.
#[derive(Debug, Clone)]
pub enum Environment {
    /// An environment map (world directions, linear RGB radiance; cd/m² for scenes).
    Map(LatLong),
    /// Directional lights already sampled (or a light list from a file).
    Lights(Vec<DirLight>),
}

/// A method and its settings.
#[derive(Debug, Clone)]
pub struct Options {
    /// The method.
    pub method: Method,
    /// Lights sampled for `lights` and `per-light` from a map (the most, where
    /// [`Options::auto_de95`] chooses the count).
    pub count: usize,
    /// How lights are sampled from a map (median cut or SIS).
    pub sampler: sampling::Method,
    /// Merge sampled lights closer than this (0: no merge).
    pub min_angle_rad: f64,
    /// Whether the RTI's values are sRGB-encoded or linear.
    pub encoding: Encoding,
    /// `E_c`, in the environment's units (lux for scenes).
    pub capture_lux: f64,
    /// Turn the environment about world +Y by this angle (radians).
    pub rotate_rad: f64,
    /// Bands of the SH projection for `hsh-sh` (the paper's 3; up to 8).
    pub sh_order: usize,
    /// `Some(budget)`: `per-light` samples as few lights as keep its ΔE95 against
    /// `reference` within `budget` under each map ([`adaptive::choose`]; `count` is the
    /// most), e.g. [`adaptive::DEFAULT_BUDGET_DE95`]; `None`: always `count`.
    pub auto_de95: Option<f64>,
}

impl Options {
    /// `method` with the paper's defaults: 256 median-cut lights (a fixed count), no merge,
    /// no turn, SH of order 3.
    pub fn new(method: Method, encoding: Encoding, capture_lux: f64) -> Self {
        Self {
            method,
            count: 256,
            sampler: sampling::Method::MedianCut,
            min_angle_rad: 0.0,
            encoding,
            capture_lux,
            rotate_rad: 0.0,
            sh_order: 3,
            auto_de95: None,
        }
    }
}

/// How bright the display image is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exposure {
    /// The artwork centre's illuminance shows as the capture's (`E_c / E_centre`), shifted
    /// by `ev` stops: every preset looks correctly exposed.
    Auto {
        /// Stops above (positive) or below the automatic exposure.
        ev: f64,
    },
    /// A fixed illuminance shows as the capture's (`E_c / lux`): presets keep their
    /// differences, so they can be compared.
    Lux(f64),
}

/// A relit artwork.
#[derive(Debug, Clone)]
pub struct Relit {
    /// Width of the image, pixels (the RTI's).
    pub width: usize,
    /// Height of the image, pixels.
    pub height: usize,
    /// Linear RGB, rows top-down, 1.0 = full scale under `E_c`.
    pub linear: Vec<f32>,
    /// The artwork centre's illuminance over `E_c`, linear RGB (its luminance:
    /// [`Relit::centre_ratio`]; its colour: the white [`Cat`] adapts from).
    pub centre_rgb: DVec3,
    /// Lights used per grid node (0 for methods that sample none).
    pub lights_per_node: usize,
    /// The method that made it (the options' method).
    pub method: Method,
}

impl Relit {
    /// The artwork centre's illuminance over `E_c` (luminance).
    pub fn centre_ratio(&self) -> f64 {
        luminance(self.centre_rgb)
    }

    /// The multiplier the exposure applies to the linear image.
    pub fn exposure_factor(&self, exposure: Exposure, capture_lux: f64) -> f64 {
        let f = match exposure {
            Exposure::Auto { ev } => {
                let ratio = self.centre_ratio();
                let base = if ratio > 0.0 { 1.0 / ratio } else { 1.0 };
                base * 2f64.powf(ev)
            }
            Exposure::Lux(lux) => capture_lux / lux,
        };
        if f.is_finite() && f > 0.0 {
            f
        } else {
            1.0
        }
    }

    /// The chromatic adaptation `adaptation` asks for this image: to the light on the
    /// artwork's centre, at its illuminance (`E_c` = `capture_lux`).
    pub fn cat(&self, adaptation: Adaptation, capture_lux: f64) -> Cat {
        Cat::at_centre(adaptation, self.centre_rgb, capture_lux)
    }

    /// RGBA8 for display: adapted ([`Relit::cat`]), exposed, tone-mapped, sRGB.
    pub fn display(&self, exposure: Exposure, capture_lux: f64, adaptation: Adaptation) -> Vec<u8> {
        display::display_adapted(
            &self.linear,
            self.exposure_factor(exposure, capture_lux),
            &self.cat(adaptation, capture_lux),
        )
    }

    /// The image as the artwork hangs ([`Hang`]): turned and mirrored, width and height
    /// swapped for a quarter turn.
    pub fn hung(self, hang: Hang) -> Relit {
        if hang.is_upright() {
            return self;
        }
        let (width, height) = hang.size(self.width, self.height);
        let linear = hang.apply(&self.linear, 3, self.width, self.height);
        Relit { width, height, linear, ..self }
    }
}

/// The frame turned so that an environment rotated by `rotate_rad` about world +Y is seen
/// as the unrotated one: `to_artwork(R d) = (Rᵀ frame) · d`.
fn rotated_frame(frame: &ArtworkFrame, rotate_rad: f64) -> ArtworkFrame {
    if rotate_rad == 0.0 {
        return *frame;
    }
    let inv = DMat3::from_rotation_y(-rotate_rad);
    ArtworkFrame { right: inv * frame.right, up: inv * frame.up, normal: inv * frame.normal }
}

/// The sampled (and merged) lights of an environment.
pub fn lights_of(env: &Environment, opts: &Options) -> Vec<DirLight> {
    match env {
        Environment::Lights(l) if opts.min_angle_rad > 0.0 => {
            sampling::merge::merge_min_angle(l.clone(), opts.min_angle_rad)
        }
        Environment::Lights(l) => l.clone(),
        Environment::Map(m) => sampling::lights(m, opts.sampler, opts.count, opts.min_angle_rad),
    }
}

/// The lights `rti` is lit with under `env` (the artwork's `frame`, turned as `opts`
/// turns the environment): for `per-light` under a map with [`Options::auto_de95`] set, the
/// count [`adaptive::choose`] finds within the budget (`lights.len()` is what it chose,
/// after any merge); else [`lights_of`].
pub fn lights_for(
    rti: &Rti,
    env: &Environment,
    frame: &ArtworkFrame,
    opts: &Options,
) -> Vec<DirLight> {
    match (opts.method, opts.auto_de95, env) {
        (Method::PerLight, Some(budget), Environment::Map(map)) => {
            adaptive::choose(rti, map, frame, opts, budget).lights
        }
        _ => lights_of(env, opts),
    }
}

/// Every front texel of a map as lights, for `reference`: four lights at the nodes of a
/// 2 × 2 Gauss–Legendre rule in (θ, φ) (weights scaled to the texel's exact solid angle),
/// so a smooth reflectance is integrated over each texel to fourth order, as `moments` does
/// exactly for a PTM; texels straddling the horizon are cut into 4 × 4 parts at their
/// centres and only the parts in front are kept.
pub fn texel_lights(map: &LatLong, normal: DVec3) -> Vec<DirLight> {
    use crate::envmap::latlong::direction;
    let (w, h) = (map.width(), map.height());
    let g = map.geometry();
    let margin = (1.5 * std::f64::consts::PI / h as f64).sin();
    let gauss = [0.5 - 0.5 / 3f64.sqrt(), 0.5 + 0.5 / 3f64.sqrt()];
    let mut out = Vec::new();
    let mut push = |d: DVec3, l: DVec3, omega: f64| {
        out.push(DirLight {
            direction: d,
            rgb: l * omega,
            solid_angle_sr: omega,
            angular_width_deg: 0.0,
        });
    };
    for j in 0..h {
        let (t0, t1) = map.row_theta(j);
        let omega = g.solid_angle(j);
        for i in 0..w {
            let l = map.get(i, j).as_dvec3();
            if l == DVec3::ZERO {
                continue;
            }
            let c = normal.dot(map.texel_direction(i, j));
            if c <= -margin {
                continue;
            }
            let at =
                |a: f64, b: f64| direction((i as f64 + a) / w as f64, (j as f64 + b) / h as f64);
            if c < margin {
                // Straddling the horizon: 4 × 4 parts, each its exact share of the row.
                let n = 4;
                for b in 0..n {
                    let (ta, tb) = (
                        t0 + (t1 - t0) * b as f64 / n as f64,
                        t0 + (t1 - t0) * (b + 1) as f64 / n as f64,
                    );
                    let part = std::f64::consts::TAU / (w * n) as f64 * (ta.cos() - tb.cos());
                    for a in 0..n {
                        let d = at((a as f64 + 0.5) / n as f64, (b as f64 + 0.5) / n as f64);
                        if normal.dot(d) > 0.0 {
                            push(d, l, part);
                        }
                    }
                }
                continue;
            }
            let weights: Vec<f64> = gauss.iter().map(|&b| (t0 + (t1 - t0) * b).sin()).collect();
            let total: f64 = 2.0 * weights.iter().sum::<f64>();
            for (bi, &b) in gauss.iter().enumerate() {
                for &a in &gauss {
                    push(at(a, b), l, omega * weights[bi] / total);
                }
            }
        }
    }
    out
}

fn need_map(env: &Environment, method: Method) -> Result<&LatLong, RelightError> {
    match env {
        Environment::Map(m) => Ok(m),
        Environment::Lights(_) => Err(RelightError::Unsupported(format!(
            "{} needs an environment map, not a light list",
            method.name()
        ))),
    }
}

/// The sums of one environment for the sum-based methods.
pub fn sums_of(
    rti: &Rti,
    env: &Environment,
    frame: &ArtworkFrame,
    opts: &Options,
) -> Result<(Sums, usize), RelightError> {
    let frame = rotated_frame(frame, opts.rotate_rad);
    let e_c = opts.capture_lux;
    let hsh_terms = match rti {
        Rti::Hsh(h) => Some(h.terms),
        Rti::Ptm(_) | Rti::Web(_) => None,
    };
    match opts.method {
        // Any basis but PTM's: Eq. 3's sums over every texel, as hsh-direct takes them.
        Method::Moments if matches!(rti, Rti::Web(_)) => {
            Ok((Sums::from_texels(need_map(env, opts.method)?, &frame, rti.basis(), e_c), 0))
        }
        Method::Moments => {
            if hsh_terms.is_some() {
                return Err(RelightError::Unsupported(
                    "moments is for PTMs; for HSH use hsh-direct (exact) or hsh-sh".into(),
                ));
            }
            Ok((Sums::ptm_moments(need_map(env, opts.method)?, &frame, e_c), 0))
        }
        Method::Lights => {
            let lights = lights_of(env, opts);
            Ok((Sums::from_lights(&lights, &frame, rti.basis(), e_c), lights.len()))
        }
        Method::HshSh | Method::HshDirect => {
            let Some(terms) = hsh_terms else {
                return Err(RelightError::Unsupported(format!(
                    "{} is for HSH files (.rti); for PTMs use moments or lights",
                    opts.method.name()
                )));
            };
            let map = need_map(env, opts.method)?;
            Ok(if opts.method == Method::HshSh {
                (
                    Sums::hsh_from_sh(
                        &sh::project(map, opts.sh_order.clamp(1, 8)),
                        &frame,
                        terms,
                        e_c,
                    ),
                    0,
                )
            } else {
                (Sums::from_texels(map, &frame, rti.basis(), e_c), 0)
            })
        }
        Method::PerLight | Method::Reference => {
            Err(RelightError::Unsupported("per-light methods have no sums".into()))
        }
    }
}

/// Relight `rti` by environments at a K × K grid over the artwork (`envs.len()` = K²,
/// rows from the top; one for the paper's single point).
pub fn relight(
    rti: &Rti,
    envs: &[Environment],
    frame: &ArtworkFrame,
    opts: &Options,
) -> Result<Relit, RelightError> {
    Ok(prepare(rti, envs, frame, opts)?.relit(rti, opts))
}

/// What a method makes of its environments before any pixel: the grid of sums, or each
/// node's lights for the per-light methods ([`prepare`]); then [`Prepared::relit`] lights
/// any pixels, the whole artwork or a band of its rows.
#[derive(Debug, Clone)]
pub enum Prepared {
    /// Eq. 3's sums per node, and the lights each sampled (0 for exact sums).
    Sums(SumGrid, usize),
    /// Each node's lights.
    PerLight(NodeLights),
}

/// The sums or lights of [`relight`] (sampling, the adaptive count, merging), made once.
pub fn prepare(
    rti: &Rti,
    envs: &[Environment],
    frame: &ArtworkFrame,
    opts: &Options,
) -> Result<Prepared, RelightError> {
    let k = (envs.len() as f64).sqrt().round() as usize;
    debug_assert_eq!(k * k, envs.len());
    match opts.method {
        Method::PerLight | Method::Reference => {
            Ok(Prepared::PerLight(per_light_nodes(rti, envs, frame, opts)?))
        }
        _ => {
            let mut nodes = Vec::with_capacity(envs.len());
            let mut count = 0;
            for env in envs {
                let (s, n) = sums_of(rti, env, frame, opts)?;
                nodes.push(s);
                count = n;
            }
            Ok(Prepared::Sums(SumGrid { k, nodes }, count))
        }
    }
}

impl Prepared {
    /// K of the K × K grid.
    pub fn k(&self) -> usize {
        match self {
            Self::Sums(g, _) => g.k,
            Self::PerLight(nl) => (nl.nodes.len() as f64).sqrt().round() as usize,
        }
    }

    /// The relit image of `rti`. With one environment (K = 1) every pixel is lit alike,
    /// so `rti` may be a band of the artwork's rows ([`Rti::rows`]) and the band's image
    /// is those rows of the whole one; a grid blends across the image it is given.
    pub fn relit(&self, rti: &Rti, opts: &Options) -> Relit {
        match self {
            Self::PerLight(nl) => {
                nl.relit(rti, per_light::per_light_grid(rti, &nl.nodes, opts.encoding), opts.method)
            }
            Self::Sums(grid, count) => relit_from_grid(rti, grid, *count, opts),
        }
    }

    /// The relit image of `rti` holding the pixels of `at`, a window of a level of the
    /// artwork's pyramid ([`crate::rti::pyramid`]; a band of rows of level 0 is one): the
    /// grid's nodes blend by where those pixels lie on the level, so the window's image is
    /// that part of the whole level's, for every K.
    pub fn relit_at(&self, rti: &Rti, at: &Window, opts: &Options) -> Relit {
        match self {
            Self::PerLight(nl) => nl.relit(
                rti,
                per_light::per_light_at(fast::Build::best(), rti, at, &nl.nodes, opts.encoding),
                opts.method,
            ),
            Self::Sums(grid, count) => Relit {
                width: rti.width(),
                height: rti.height(),
                linear: grid::linear_image_at(rti, at, grid, opts.encoding),
                centre_rgb: centre_rgb_of(&grid.nodes, grid.k),
                lights_per_node: *count,
                method: opts.method,
            },
        }
    }
}

/// Pixels per band of [`Prepared::write_png`]: 349 rows of a 12 000-pixel-wide capture,
/// 50 MB of linear light.
pub const BAND_PIXELS: usize = 1 << 22;

impl Prepared {
    /// Hung rows `v0..v0 + n` of `rti` relit ([`Hang::source_rect`]: rows of the
    /// capture upright, columns for a quarter turn), and the capture window they came from.
    fn hung_band(&self, rti: &Rti, hang: Hang, v0: usize, n: usize, opts: &Options) -> Relit {
        let (w, h) = (rti.width(), rti.height());
        let whole = Window::whole(rti, 0);
        let (x0, y0, width, height) = hang.source_rect(v0, n, w, h);
        let at = Window { x0, y0, width, height, ..whole };
        let band_rti = if width == w { rti.rows(y0, y0 + height) } else { at.cut(rti) };
        self.relit_at(&band_rti, &at, opts)
    }

    /// `rti` relit from these sums or lights (any K × K grid: each band is placed on the
    /// artwork, [`Prepared::relit_at`]), shown as it hangs (`hang`), displayed at
    /// `exposure` with `adaptation` ([`Relit::display`]) and encoded into the PNG at `output` a band of [`BAND_PIXELS`] at a
    /// time, so that the peak memory is the artwork's coefficients and one band, whatever
    /// the artwork's size (atomic, as [`crate::imageio::write_png`]). The `Relit` returned
    /// has the figures and the hung size, and no pixels.
    pub fn write_png(
        &self,
        output: &std::path::Path,
        rti: &Rti,
        opts: &Options,
        exposure: Exposure,
        adaptation: Adaptation,
        hang: Hang,
    ) -> Result<Relit, crate::imageio::ImageWriteError> {
        let (w, h) = (rti.width(), rti.height());
        let (hw, hh) = hang.size(w, h);
        let rows = (BAND_PIXELS / hw.max(1)).clamp(1, hh.max(1));
        let mut summary = None;
        crate::imageio::write_png_bands(output, hw, hh, |v0| {
            let n = rows.min(hh - v0);
            let band = self.hung_band(rti, hang, v0, n, opts);
            let rgba = band.display(exposure, opts.capture_lux, adaptation);
            let rgba = if hang.is_upright() { rgba } else { hang.band(&rgba, 4, v0, n, w, h) };
            let rgb = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
            summary.get_or_insert(Relit { linear: Vec::new(), width: hw, height: hh, ..band });
            Ok(rgb)
        })?;
        Ok(match summary {
            Some(r) => r,
            None => self.relit(&rti.rows(0, 0), opts),
        })
    }

    /// [`Prepared::write_png`] to a 32-bit float OpenEXR of linear light (no exposure, no
    /// chromatic adaptation: the light as lit),
    /// a band of [`BAND_PIXELS`] at a time ([`crate::imageio::write_exr_bands`]).
    pub fn write_exr(
        &self,
        output: &std::path::Path,
        rti: &Rti,
        opts: &Options,
        hang: Hang,
    ) -> Result<Relit, crate::imageio::ImageWriteError> {
        let (w, h) = (rti.width(), rti.height());
        let (hw, hh) = hang.size(w, h);
        let rows = (BAND_PIXELS / hw.max(1)).clamp(1, hh.max(1));
        let mut summary = None;
        crate::imageio::write_exr_bands(output, hw, hh, rows, |v0, n| {
            let mut band = self.hung_band(rti, hang, v0, n, opts);
            let linear = std::mem::take(&mut band.linear);
            let linear =
                if hang.is_upright() { linear } else { hang.band(&linear, 3, v0, n, w, h) };
            summary.get_or_insert(Relit { width: hw, height: hh, ..band });
            Ok(linear)
        })?;
        Ok(summary.unwrap_or_else(|| self.relit(&rti.rows(0, 0), opts)))
    }
}

/// Each grid node's lights for the per-light methods, as they are evaluated per pixel.
#[derive(Debug, Clone, Default)]
pub struct NodeLights {
    /// Per node (K × K, rows from the top) its lights: `(direction in the artwork frame,
    /// rgb / E_c)` ([`per_light::per_light_grid`]'s input).
    pub nodes: Vec<Vec<(DVec3, DVec3)>>,
    /// The artwork centre's illuminance over `E_c`, linear RGB: the centre node's for odd
    /// K, the mean of the nodes for even K.
    pub centre_rgb: DVec3,
    /// Lights of the last node (sampled, merged), as [`Relit::lights_per_node`] counts.
    pub lights_per_node: usize,
    /// The lights of the grid's centre node (`pipeline::centre_index`) in world
    /// directions, as sampled (what the app's map plot marks).
    pub centre_lights: Vec<DirLight>,
}

impl NodeLights {
    /// The relit image of these lights with the linear image made from them (by
    /// [`per_light::per_light_grid`] or on the GPU).
    pub fn relit(&self, rti: &Rti, linear: Vec<f32>, method: Method) -> Relit {
        Relit {
            width: rti.width(),
            height: rti.height(),
            linear,
            centre_rgb: self.centre_rgb,
            lights_per_node: self.lights_per_node,
            method,
        }
    }
}

/// The lights `per-light` (sampled at each node) or `reference` (every texel; one
/// environment) evaluates per pixel for a K × K grid of environments (`envs.len()` = K²),
/// in the artwork frame turned by `opts.rotate_rad`: what [`relight`] hands the CPU kernel
/// and the GPU paths take instead.
pub fn per_light_nodes(
    rti: &Rti,
    envs: &[Environment],
    frame: &ArtworkFrame,
    opts: &Options,
) -> Result<NodeLights, RelightError> {
    Ok(per_light_nodes_with(rti, envs, frame, opts, None)?.0)
}

/// How [`per_light_nodes_with`] made a node's lights.
#[derive(Debug, Clone)]
pub enum NodeSampling {
    /// Sampled afresh, with the partition where the settings sample a fixed count of
    /// median-cut lights.
    Sampled(Option<sampling::Partition>),
    /// Made from the partition given.
    Reused,
}

/// [`per_light_nodes`], each node's lights made again from `reuse`'s partition of that
/// node where given and it applies ([`sampling::Partition::lights`]: the same regions and
/// merges, the new map's light in them; the settings must sample a fixed count of
/// median-cut lights, the maps be of the partitions' size) and sampled afresh otherwise;
/// with how each node's lights were made.
pub fn per_light_nodes_with(
    rti: &Rti,
    envs: &[Environment],
    frame: &ArtworkFrame,
    opts: &Options,
    reuse: Option<&[sampling::Partition]>,
) -> Result<(NodeLights, Vec<NodeSampling>), RelightError> {
    let k = (envs.len() as f64).sqrt().round() as usize;
    match opts.method {
        Method::PerLight => {}
        Method::Reference if k == 1 => {}
        Method::Reference => {
            return Err(RelightError::Unsupported(
                "reference evaluates one environment: use a 1 × 1 grid".into(),
            ))
        }
        m => {
            return Err(RelightError::Unsupported(format!(
                "{} has sums, not lights evaluated per pixel",
                m.name()
            )))
        }
    }
    let rframe = rotated_frame(frame, opts.rotate_rad);
    // The nodes sample independently: in parallel.
    use rayon::prelude::*;
    let partitioned = opts.method == Method::PerLight
        && opts.auto_de95.is_none()
        && opts.sampler == sampling::Method::MedianCut;
    let reuse = reuse.filter(|r| partitioned && r.len() == envs.len());
    type Sampled = Result<(Vec<DirLight>, NodeSampling), RelightError>;
    let sampled: Vec<Sampled> = envs
        .par_iter()
        .enumerate()
        .map(|(i, env)| {
            if opts.method == Method::Reference {
                let lights = texel_lights(need_map(env, opts.method)?, rframe.normal);
                return Ok((lights, NodeSampling::Sampled(None)));
            }
            if let (Environment::Map(map), true) = (env, partitioned) {
                if let Some(lights) = reuse.and_then(|parts| parts[i].lights(map)) {
                    return Ok((lights, NodeSampling::Reused));
                }
                let (lights, part) =
                    sampling::lights_partitioned(map, opts.count, opts.min_angle_rad);
                return Ok((lights, NodeSampling::Sampled(Some(part))));
            }
            Ok((lights_for(rti, env, frame, opts), NodeSampling::Sampled(None)))
        })
        .collect();
    let mut nodes = Vec::with_capacity(envs.len());
    let mut ratios = Vec::with_capacity(envs.len());
    let mut count = 0;
    let mut centre_lights = Vec::new();
    let centre = pipeline::centre_index(k);
    let mut partitions = Vec::with_capacity(envs.len());
    for (i, lights) in sampled.into_iter().enumerate() {
        let (lights, partition) = lights?;
        partitions.push(partition);
        count = lights.len();
        let in_art: Vec<(DVec3, DVec3)> = lights
            .iter()
            .map(|l| (rframe.to_artwork(l.direction), l.rgb / opts.capture_lux))
            .collect();
        ratios.push(in_art.iter().map(|(d, rgb)| *rgb * d.z.max(0.0)).sum::<DVec3>());
        nodes.push(in_art);
        if i == centre {
            centre_lights = lights;
        }
    }
    let centre_rgb = if k % 2 == 1 {
        ratios.get(centre).copied().unwrap_or(DVec3::ZERO)
    } else {
        ratios.iter().sum::<DVec3>() / ratios.len().max(1) as f64
    };
    Ok((NodeLights { nodes, centre_rgb, lights_per_node: count, centre_lights }, partitions))
}

/// The artwork centre's illuminance over `E_c` (linear RGB) of a K × K grid of sums: the
/// centre node's for odd K, the mean of the nodes for even K.
pub fn centre_rgb_of(nodes: &[Sums], k: usize) -> DVec3 {
    if k % 2 == 1 {
        nodes[pipeline::centre_index(k)].illuminance
    } else {
        nodes.iter().map(|s| s.illuminance).sum::<DVec3>() / nodes.len().max(1) as f64
    }
}

/// The relit image of a grid of sums (`lights_per_node` sampled at each node, 0 for the
/// methods that sample none).
pub fn relit_from_grid(rti: &Rti, grid: &SumGrid, lights_per_node: usize, opts: &Options) -> Relit {
    Relit {
        width: rti.width(),
        height: rti.height(),
        linear: grid::linear_image(rti, grid, opts.encoding),
        centre_rgb: centre_rgb_of(&grid.nodes, grid.k),
        lights_per_node,
        method: opts.method,
    }
}
