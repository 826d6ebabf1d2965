//! Fitting an RTI to a capture.
//!
//! All pixels share one light set, so the design matrix `A` (lights × terms, row k the basis
//! at light k) is factored once by a one-sided Jacobi SVD (never the normal equations, whose
//! condition number is the square of A's; and not nalgebra's bidiagonal SVD, whose default
//! tolerance left 1e-8 relative errors and which failed to converge on clustered lights) and
//! its pseudo-inverse `P = V Σ⁺ Uᵀ` — or with `--ridge λ` the Tikhonov projector
//! `V diag(σ/(σ²+λ)) Uᵀ` — is applied to every pixel in parallel.
//!
//! Quantisation is chosen from the data so that every coefficient is within half a
//! quantisation step of its fitted value:
//! - PTM: `a = (byte − bias)·scale`; the range [min(lo, 0), max(hi, 0)] spans 254 steps and
//!   the integer bias (the byte of a = 0) stays in 0..=254, so readers that keep biases in
//!   a byte (RTIViewer, Relight) decode it;
//! - HSH: `value = byte/255·scale + bias` with `bias = lo`, `scale = hi − lo`.
//!
//! PTM LRGB (Malzbender et al. 2001, section 3.1): the polynomial L is fitted to the
//! per-light mean of R, G, B; the colour is then the least-squares `rgb_c = 255 Σ_k I_ck L_k
//! / Σ_k L_k²` and both are rescaled so that max(rgb) = 255 (the product `rgb·L/255` is
//! unchanged; colour keeps all 8 bits of precision).

use glam::Vec3;
use rayon::prelude::*;

use super::basis::Basis;
use super::capture::Capture;
use super::error::RtiError;
use super::eval::PlanarRow;
use super::hsh::Hsh;
use super::ptm::{Ptm, PtmFormat, PtmVersion};
use super::sidecar::{Encoding, FitRecord, Sidecar};
use super::{Rti, RtiFile};
use crate::color;

/// Above this condition number a fit is unreliable: noise in the photographs is amplified
/// by up to this factor. `vitrine fit` warns.
pub const WARN_CONDITION: f64 = 1e4;

/// Below this ratio σ_min/σ_max the design matrix is treated as rank-deficient. Light
/// vectors come from text files with about 6 to 7 significant digits, so a matrix singular
/// to that precision (e.g. all lights on the horizon, where u² + v² = 1) has σ_min/σ_max
/// near 1e-7, not at machine epsilon.
pub const RANK_TOLERANCE: f64 = 1e-6;

/// A light set whose lights all lie within this angle of their mean direction covers too
/// little of the hemisphere: the fit extrapolates for every other light. `vitrine fit` warns.
pub const NARROW_COVERAGE_DEG: f32 = 20.0;

/// The largest angle, in degrees, between a light and the light set's mean direction.
pub fn angular_radius_deg(lights: &[Vec3]) -> f32 {
    let Some(mean) = lights.iter().copied().sum::<Vec3>().try_normalize() else {
        return 180.0;
    };
    lights.iter().map(|l| l.dot(mean).clamp(-1.0, 1.0).acos().to_degrees()).fold(0.0, f32::max)
}

/// The model to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// PTM_FORMAT_LRGB: one luminance polynomial and an RGB colour per pixel (9 bytes).
    PtmLrgb,
    /// PTM_FORMAT_RGB: a polynomial per channel (18 bytes).
    PtmRgb,
    /// PTM_FORMAT_LUM: one polynomial of luminance, grey output (6 bytes).
    PtmLum,
    /// Hemispherical harmonics, 4 terms per channel.
    Hsh4,
    /// Hemispherical harmonics, 9 terms per channel.
    Hsh9,
    /// Hemispherical harmonics, 16 terms per channel.
    Hsh16,
}

impl crate::choice::Choice for Model {
    const ALL: &'static [Self] =
        &[Self::PtmLrgb, Self::PtmRgb, Self::PtmLum, Self::Hsh4, Self::Hsh9, Self::Hsh16];

    fn label(self) -> &'static str {
        Self::name(self)
    }

    fn about(self) -> &'static str {
        match self {
            Self::PtmLrgb => "PTM LRGB: a luminance polynomial and an RGB colour per pixel",
            Self::PtmRgb => "PTM RGB: a polynomial per channel",
            Self::PtmLum => "PTM LUM: one polynomial of luminance, grey output",
            Self::Hsh4 => "hemispherical harmonics, 4 terms per channel",
            Self::Hsh9 => "hemispherical harmonics, 9 terms per channel",
            Self::Hsh16 => "hemispherical harmonics, 16 terms per channel",
        }
    }
}

impl Model {
    /// The basis whose coefficients this model fits.
    pub fn basis(self) -> Basis {
        match self {
            Self::PtmLrgb | Self::PtmRgb | Self::PtmLum => Basis::Ptm,
            Self::Hsh4 => Basis::Hsh { terms: 4 },
            Self::Hsh9 => Basis::Hsh { terms: 9 },
            Self::Hsh16 => Basis::Hsh { terms: 16 },
        }
    }

    /// The model's name in `--model` and in the sidecar's fit record ("ptm-lrgb", "hsh9").
    pub fn name(self) -> &'static str {
        match self {
            Self::PtmLrgb => "ptm-lrgb",
            Self::PtmRgb => "ptm-rgb",
            Self::PtmLum => "ptm-lum",
            Self::Hsh4 => "hsh4",
            Self::Hsh9 => "hsh9",
            Self::Hsh16 => "hsh16",
        }
    }

    /// The file extension this model is written with.
    pub fn extension(self) -> &'static str {
        match self {
            Self::PtmLrgb | Self::PtmRgb | Self::PtmLum => "ptm",
            Self::Hsh4 | Self::Hsh9 | Self::Hsh16 => "rti",
        }
    }
}

/// The least-squares projector of one light set.
#[derive(Debug, Clone)]
pub struct Projector {
    /// The basis the design matrix was built from.
    pub basis: Basis,
    /// `terms × lights`, row-major: coefficient t = Σ_k p[t·n + k] · observation_k.
    pub p: Vec<f64>,
    /// Number of lights n, the length of an observation vector.
    pub lights: usize,
    /// The design matrix's singular values σ_j, one per term, in no particular order.
    pub singular_values: Vec<f64>,
    /// σ_max / σ_min (infinite when rank-deficient).
    pub condition_number: f64,
}

/// A dense row-major matrix, just enough for the design matrix of a light set.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    /// Number of rows (lights, for a design matrix).
    pub rows: usize,
    /// Number of columns (basis terms, for a design matrix).
    pub cols: usize,
    /// `rows × cols` entries, row-major: entry (r, c) is `data[r·cols + c]`.
    pub data: Vec<f64>,
}

impl std::ops::Index<(usize, usize)> for Matrix {
    type Output = f64;
    fn index(&self, (r, c): (usize, usize)) -> &f64 {
        &self.data[r * self.cols + c]
    }
}

impl std::ops::IndexMut<(usize, usize)> for Matrix {
    fn index_mut(&mut self, (r, c): (usize, usize)) -> &mut f64 {
        &mut self.data[r * self.cols + c]
    }
}

/// The design matrix: row k is the basis evaluated at light k.
pub fn design_matrix(basis: &Basis, lights: &[Vec3]) -> Matrix {
    let t = basis.terms();
    let mut a = Matrix { rows: lights.len(), cols: t, data: vec![0.0; lights.len() * t] };
    for (k, l) in lights.iter().enumerate() {
        basis.eval(*l, &mut a.data[k * t..(k + 1) * t]);
    }
    a
}

/// Singular value decomposition by one-sided Jacobi rotations (Hestenes 1958; Demmel &
/// Veselić, "Jacobi's method is more accurate than QR", SIAM J. Matrix Anal. Appl. 1992).
/// Returns `(σ, V, W)` with `W = A V` having orthogonal columns of norms σ (so
/// `A = W Σ⁻¹ Σ Vᵀ = U Σ Vᵀ`). Accurate to double precision even for ill-conditioned A,
/// which the design matrices of clustered light sets are. `V` is `cols × cols`, row-major.
pub fn jacobi_svd(a: &Matrix) -> (Vec<f64>, Matrix, Matrix) {
    let (n, t) = (a.rows, a.cols);
    let mut w = a.clone();
    let mut v = Matrix { rows: t, cols: t, data: vec![0.0; t * t] };
    for j in 0..t {
        v[(j, j)] = 1.0;
    }
    let col_dot =
        |m: &Matrix, p: usize, q: usize| (0..m.rows).map(|i| m[(i, p)] * m[(i, q)]).sum::<f64>();
    for _sweep in 0..80 {
        let mut rotated = false;
        for p in 0..t {
            for q in p + 1..t {
                let alpha = col_dot(&w, p, p);
                let beta = col_dot(&w, q, q);
                let gamma = col_dot(&w, p, q);
                if gamma == 0.0 || gamma.abs() <= 1e-15 * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let tan = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let cos = 1.0 / (1.0 + tan * tan).sqrt();
                let sin = cos * tan;
                for m in [&mut w, &mut v] {
                    for i in 0..m.rows {
                        let (x, y) = (m[(i, p)], m[(i, q)]);
                        m[(i, p)] = cos * x - sin * y;
                        m[(i, q)] = sin * x + cos * y;
                    }
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let sigma = (0..t).map(|j| col_dot(&w, j, j).sqrt()).collect();
    debug_assert_eq!(w.rows, n);
    (sigma, v, w)
}

impl Projector {
    /// Factor the design matrix of `lights`. Refuses rank-deficient light sets (fewer
    /// lights than terms, all lights coplanar or coincident) unless `ridge` is given.
    pub fn new(basis: Basis, lights: &[Vec3], ridge: Option<f64>) -> Result<Self, RtiError> {
        let t = basis.terms();
        let n = lights.len();
        if n == 0 {
            return Err(RtiError::Fit("the capture has no lights".into()));
        }
        if let Some(l) = ridge {
            if !(l.is_finite() && l > 0.0) {
                return Err(RtiError::Fit(format!(
                    "a ridge of {l}: give a positive number such as 1e-3"
                )));
            }
        }
        let a = design_matrix(&basis, lights);
        let (sigma, v, w) = jacobi_svd(&a);
        let s_max = sigma.iter().copied().fold(0.0, f64::max);
        let s_min = if n < t { 0.0 } else { sigma.iter().copied().fold(f64::INFINITY, f64::min) };
        let condition_number = if s_min > 0.0 { s_max / s_min } else { f64::INFINITY };
        // NaN-safe: a NaN σ counts as deficient.
        let deficient = n < t
            || s_min.partial_cmp(&(s_max * RANK_TOLERANCE)) != Some(std::cmp::Ordering::Greater);
        if deficient && ridge.is_none() {
            let why = if n < t {
                format!("{n} lights cannot determine {t} coefficients per pixel")
            } else {
                format!(
                    "the lights do not determine the {t} coefficients (condition number {}; \
                     lights coplanar, coincident or all at one elevation)",
                    fmt_condition(condition_number)
                )
            };
            return Err(RtiError::Underdetermined(why));
        }
        // P = V diag(f(σ)) Uᵀ = Σ_j f(σ_j)/σ_j · v_j w_jᵀ with f(σ) = 1/σ, or σ/(σ²+λ)
        // under ridge; directions with σ_j = 0 contribute nothing.
        let mut p = vec![0.0; t * n];
        for (j, &s) in sigma.iter().enumerate() {
            let g = match ridge {
                Some(l) => 1.0 / (s * s + l),
                None if s > 0.0 => 1.0 / (s * s),
                None => 0.0,
            };
            if g == 0.0 || !g.is_finite() {
                continue;
            }
            for row in 0..t {
                let vg = v[(row, j)] * g;
                for col in 0..n {
                    p[row * n + col] += vg * w[(col, j)];
                }
            }
        }
        Ok(Self { basis, p, lights: n, singular_values: sigma, condition_number })
    }

    /// Coefficients of one observation vector (one value per light).
    pub fn apply(&self, obs: &[f64], out: &mut [f64]) {
        let n = self.lights;
        for (t, o) in out.iter_mut().enumerate() {
            *o = self.p[t * n..(t + 1) * n].iter().zip(obs).map(|(a, b)| a * b).sum();
        }
    }
}

/// A condition number for messages: "3.2e4", or "infinite".
pub fn fmt_condition(c: f64) -> String {
    if c.is_finite() {
        format!("{c:.3e}")
    } else {
        "infinite".into()
    }
}

/// How to fit a capture: `vitrine fit`'s `--model`, `--ridge` and `--linear`.
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// The model, and so the file format written.
    pub model: Model,
    /// Tikhonov λ added to σ² (on the scale of the squared basis values; the error
    /// messages suggest 1e-3); `None` fits exactly and refuses rank-deficient light sets.
    pub ridge: Option<f64>,
    /// Fit in linear light (photographs decoded from sRGB first).
    pub linear: bool,
}

/// What a fit measured.
#[derive(Debug, Clone)]
pub struct FitReport {
    /// σ_max / σ_min of the design matrix (infinite when rank-deficient). The 72-light
    /// dome of the bundled `gilded-icon.ptm` gives 6.6; above [`WARN_CONDITION`] the fit warns.
    pub condition_number: f64,
    /// RMS difference between the quantised fit and the photographs, in levels of the
    /// 0..255 scale; `gilded-icon.ptm`'s PTM LRGB fit of a shiny gilded icon is 23.9.
    pub rms_error_levels: f64,
    /// Human-readable warnings (ill-conditioning).
    pub warnings: Vec<String>,
}

/// Fit `capture` with `options`. `progress(rows_done)` is called as rows finish.
pub fn fit(
    capture: &Capture,
    options: &FitOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(RtiFile, FitReport), RtiError> {
    let model = options.model;
    let proj = Projector::new(model.basis(), &capture.lights, options.ridge)?;
    let mut warnings = Vec::new();
    if proj.condition_number > WARN_CONDITION {
        warnings.push(format!(
            "the light set is ill-conditioned (condition number {} > {WARN_CONDITION:e}): \
             photograph noise is amplified up to that factor",
            fmt_condition(proj.condition_number)
        ));
    }
    let radius = angular_radius_deg(&capture.lights);
    if radius < NARROW_COVERAGE_DEG {
        warnings.push(format!(
            "all {} lights lie within {radius:.1}° of one direction: relighting from outside \
             that cone extrapolates the fit",
            capture.lights.len()
        ));
    }
    let (w, h) = (capture.width, capture.height);
    let encoding = if options.linear { Encoding::Linear } else { Encoding::Srgb };
    let obs = Observations::new(options.linear);
    let data = FitData { capture, proj: &proj, obs: &obs, model };
    let t = proj.basis.terms();
    let mut coeffs = vec![0f32; w * h * data.groups() * t];
    let mut rgb = vec![0f32; if model == Model::PtmLrgb { w * h * 3 } else { 0 }];
    data.fit_rows(&mut coeffs, &mut rgb, progress);
    let rti = match model {
        Model::PtmLrgb | Model::PtmRgb | Model::PtmLum => {
            Rti::Ptm(quantise_ptm(model, w, h, &coeffs, &rgb))
        }
        Model::Hsh4 | Model::Hsh9 | Model::Hsh16 => Rti::Hsh(quantise_hsh(w, h, t, &coeffs)),
    };
    drop(coeffs);
    let rms = rms_error(&rti, capture, options.linear);
    let record = FitRecord {
        model: model.name().to_string(),
        capture: capture.lp_path.display().to_string(),
        lights: capture.lights.len(),
        condition_number: proj.condition_number,
        ridge: options.ridge,
        rms_error_levels: rms,
    };
    let file = RtiFile { rti, sidecar: Sidecar { encoding, fit: Some(record) } };
    let report =
        FitReport { condition_number: proj.condition_number, rms_error_levels: rms, warnings };
    Ok((file, report))
}

/// Photograph samples (16-bit) to the 0..255 scale of the fitted file: a plain rescale
/// for sRGB-encoded fits, the sRGB decode for linear ones.
struct Observations {
    lut: Option<Vec<f32>>,
}

impl Observations {
    fn new(linear: bool) -> Self {
        let lut = linear.then(|| {
            (0..=u16::MAX).map(|v| 255.0 * color::srgb_to_linear(v as f32 / 65535.0)).collect()
        });
        Self { lut }
    }

    /// One image row (interleaved RGB) into channel planes `planes[c·w + x]`.
    #[inline]
    fn planes(&self, row: &[u16], planes: &mut [f32]) {
        let w = row.len() / 3;
        let (px, _) = row.as_chunks::<3>();
        let (r, rest) = planes.split_at_mut(w);
        let (g, b) = rest.split_at_mut(w);
        match &self.lut {
            Some(lut) => deinterleave(px, r, g, b, |v| lut[v as usize]),
            None => deinterleave(px, r, g, b, |v| v as f32 * (255.0 / 65535.0)),
        }
    }
}

#[inline(always)]
fn deinterleave(
    px: &[[u16; 3]],
    r: &mut [f32],
    g: &mut [f32],
    b: &mut [f32],
    f: impl Fn(u16) -> f32,
) {
    for (x, p) in px.iter().enumerate() {
        r[x] = f(p[0]);
        g[x] = f(p[1]);
        b[x] = f(p[2]);
    }
}

struct FitData<'a> {
    capture: &'a Capture,
    proj: &'a Projector,
    obs: &'a Observations,
    model: Model,
}

/// Per-row scratch buffers, reused across rows by each worker.
struct RowScratch {
    /// Per light, the channel planes of the row (`n × 3w`).
    planes: Vec<f32>,
    /// Per light, what the model fits (`n × G·w`): the planes, or their mean or luma.
    targets: Vec<f32>,
    /// Coefficients, planar: `t × G·w`.
    acc: Vec<f32>,
}

impl FitData<'_> {
    /// Polynomial groups per pixel: 3 for per-channel models, 1 for LRGB and LUM.
    fn groups(&self) -> usize {
        match self.model {
            Model::PtmLrgb | Model::PtmLum => 1,
            _ => 3,
        }
    }

    /// Per-row least squares, written as the small matrix product `coeffs = P · targets`
    /// (t × n times n × G·w) with the pixel index innermost so it vectorises. `coeffs` gets
    /// per pixel `groups × terms` floats; `rgb` (LRGB only) per pixel 3 floats on the 0..255
    /// scale.
    fn fit_rows(&self, coeffs: &mut [f32], rgb: &mut [f32], progress: &(dyn Fn(usize) + Sync)) {
        let cap = self.capture;
        let (w, n) = (cap.width, cap.lights.len());
        let t = self.proj.basis.terms();
        let g = self.groups();
        let m = g * w;
        let p: Vec<f32> = self.proj.p.iter().map(|&v| v as f32).collect();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let rgb_stride = if rgb.is_empty() { 0 } else { w * 3 };
        let mut rgb_rows: Vec<&mut [f32]> = if rgb_stride > 0 {
            rgb.chunks_mut(rgb_stride).collect()
        } else {
            (0..cap.height).map(|_| <&mut [f32]>::default()).collect()
        };
        coeffs.par_chunks_mut(w * g * t).zip(rgb_rows.par_iter_mut()).enumerate().for_each_init(
            || RowScratch {
                planes: vec![0.0; n * 3 * w],
                targets: vec![0.0; n * m],
                acc: vec![0.0; t * m],
            },
            |s, (y, (out, rgb_row))| {
                for k in 0..n {
                    let planes = &mut s.planes[k * 3 * w..(k + 1) * 3 * w];
                    self.obs.planes(&cap.images[k][y * w * 3..(y + 1) * w * 3], planes);
                    let target = &mut s.targets[k * m..(k + 1) * m];
                    let (r, rest) = planes.split_at(w);
                    let (gr, b) = rest.split_at(w);
                    match self.model {
                        Model::PtmLrgb => {
                            for x in 0..w {
                                target[x] = (r[x] + gr[x] + b[x]) * (1.0 / 3.0);
                            }
                        }
                        Model::PtmLum => {
                            for x in 0..w {
                                let rgb = Vec3::new(r[x], gr[x], b[x]).as_dvec3();
                                target[x] = crate::color::luminance(rgb) as f32;
                            }
                        }
                        _ => target.copy_from_slice(planes),
                    }
                }
                s.acc.fill(0.0);
                for j in 0..t {
                    let acc = &mut s.acc[j * m..(j + 1) * m];
                    for k in 0..n {
                        let pj = p[j * n + k];
                        for (a, o) in acc.iter_mut().zip(&s.targets[k * m..(k + 1) * m]) {
                            *a += pj * o;
                        }
                    }
                }
                if self.model == Model::PtmLrgb {
                    self.solve_colour(s, rgb_row);
                }
                // Planar [j][group·w + x] to the interleaved [x][group][j] of the output.
                for x in 0..w {
                    for gi in 0..g {
                        for j in 0..t {
                            out[(x * g + gi) * t + j] = s.acc[j * m + gi * w + x];
                        }
                    }
                }
                progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
            },
        );
    }

    /// LRGB: the colour given the luminance polynomial (`rgb_c = 255 Σ_k I_ck L_k / Σ_k L_k²`),
    /// then the rescaling to max(rgb) = 255, applied to the planar coefficients in `s.acc`.
    fn solve_colour(&self, s: &mut RowScratch, rgb: &mut [f32]) {
        let cap = self.capture;
        let w = cap.width;
        let mut phi = [0.0f64; 6];
        let mut num = vec![0f32; 3 * w];
        let mut den = vec![0f32; w];
        let mut lum = vec![0f32; w];
        for (k, light) in cap.lights.iter().enumerate() {
            self.proj.basis.eval(*light, &mut phi);
            lum.fill(0.0);
            for (j, ph) in phi.iter().enumerate() {
                let ph = *ph as f32;
                for (l, a) in lum.iter_mut().zip(&s.acc[j * w..(j + 1) * w]) {
                    *l += ph * a;
                }
            }
            let planes = &s.planes[k * 3 * w..(k + 1) * 3 * w];
            for x in 0..w {
                den[x] += lum[x] * lum[x];
            }
            for c in 0..3 {
                let (nc, pc) = (&mut num[c * w..(c + 1) * w], &planes[c * w..(c + 1) * w]);
                for x in 0..w {
                    nc[x] += pc[x] * lum[x];
                }
            }
        }
        for x in 0..w {
            let mut c = [0f32; 3];
            if den[x] > 0.0 {
                for (i, ci) in c.iter_mut().enumerate() {
                    *ci = (255.0 * num[i * w + x] / den[x]).max(0.0);
                }
            }
            let max = c.iter().copied().fold(0.0, f32::max);
            let f = if max > 0.0 { max / 255.0 } else { 0.0 };
            for (i, ci) in c.iter().enumerate() {
                rgb[x * 3 + i] = if f > 0.0 { ci / f } else { 0.0 };
            }
            for j in 0..6 {
                s.acc[j * w + x] *= f;
            }
        }
    }
}

/// RMS over pixels, lights and channels of `rti` against the capture's photographs, in
/// levels of the file's 0..255 scale (`linear`: the photographs decoded from sRGB first),
/// outputs clamped to 0..255 as a viewer shows them.
pub fn rms_error(rti: &Rti, cap: &Capture, linear: bool) -> f64 {
    let obs = Observations::new(linear);
    let (w, h) = (cap.width, cap.height);
    if let Rti::Web(_) = rti {
        // No shared basis: each light's weights through the point-light path.
        let sum: f64 = cap
            .lights
            .par_iter()
            .enumerate()
            .map(|(k, l)| {
                let light = super::eval::PointLight::new(rti, *l, super::eval::Decode::Exact);
                let (mut model, mut planes, mut interleaved) =
                    (vec![0f32; 3 * w], vec![0f32; 3 * w], vec![0f32; 3 * w]);
                let mut s = 0.0f64;
                for y in 0..h {
                    light.row(y, &mut interleaved);
                    for x in 0..w {
                        for c in 0..3 {
                            model[c * w + x] = interleaved[x * 3 + c];
                        }
                    }
                    obs.planes(&cap.images[k][y * w * 3..(y + 1) * w * 3], &mut planes);
                    s += clamped_squared_error(&model, &planes) as f64;
                }
                s
            })
            .sum();
        return (sum / (w * h * 3 * cap.lights.len()) as f64).sqrt();
    }
    let basis = rti.basis();
    let phis: Vec<Vec<f32>> = cap
        .lights
        .iter()
        .map(|l| {
            let mut phi = vec![0f64; basis.terms()];
            basis.eval(*l, &mut phi);
            phi.into_iter().map(|v| v as f32).collect()
        })
        .collect();
    let sum: f64 = (0..h)
        .into_par_iter()
        .map_init(
            || (PlanarRow::new(rti), vec![0f32; 3 * w], vec![0f32; 3 * w], vec![0f32; 3 * w]),
            |(row, scratch, model, planes), y| {
                row.load(rti, y);
                let mut s = 0.0f64;
                for (k, phi) in phis.iter().enumerate() {
                    row.shade(phi, scratch, model);
                    obs.planes(&cap.images[k][y * w * 3..(y + 1) * w * 3], planes);
                    s += clamped_squared_error(model, planes) as f64;
                }
                s
            },
        )
        .sum();
    (sum / (w * h * 3 * cap.lights.len()) as f64).sqrt()
}

/// Σ (clamp(model, 0, 255) − observed)², in eight independent lanes so the sum
/// vectorises (a single running f32 sum is one long dependency chain).
fn clamped_squared_error(model: &[f32], observed: &[f32]) -> f32 {
    let mut lanes = [0f32; 8];
    let (m8, m_rest) = model.as_chunks::<8>();
    let (o8, o_rest) = observed.as_chunks::<8>();
    for (m, o) in m8.iter().zip(o8) {
        for i in 0..8 {
            let d = m[i].clamp(0.0, 255.0) - o[i];
            lanes[i] += d * d;
        }
    }
    let tail: f32 = m_rest.iter().zip(o_rest).map(|(m, o)| (m.clamp(0.0, 255.0) - o).powi(2)).sum();
    lanes.iter().sum::<f32>() + tail
}

/// PTM scale and bias for a coefficient with values in [lo, hi]: see the module docs.
pub fn ptm_scale_bias(lo: f64, hi: f64) -> (f32, i32) {
    let (lo, hi) = (lo.min(0.0), hi.max(0.0));
    if hi - lo <= f64::MIN_POSITIVE {
        return (1.0, 0);
    }
    let scale = ((hi - lo) / 254.0) as f32;
    let bias = (-lo / scale as f64).round().clamp(0.0, 254.0) as i32;
    (scale, bias)
}

fn quantise_ptm(model: Model, w: usize, h: usize, coeffs: &[f32], rgb: &[f32]) -> Ptm {
    let mut lo = [f64::INFINITY; 6];
    let mut hi = [f64::NEG_INFINITY; 6];
    for px in coeffs.chunks_exact(6) {
        for i in 0..6 {
            lo[i] = lo[i].min(px[i] as f64);
            hi[i] = hi[i].max(px[i] as f64);
        }
    }
    let mut scale = [1f32; 6];
    let mut bias = [0i32; 6];
    for i in 0..6 {
        (scale[i], bias[i]) = ptm_scale_bias(lo[i], hi[i]);
    }
    let bytes = coeffs
        .par_chunks(6)
        .flat_map_iter(|px| {
            (0..6).map(move |i| color::to_byte_f64(px[i] as f64 / scale[i] as f64 + bias[i] as f64))
        })
        .collect();
    let format = match model {
        Model::PtmRgb => PtmFormat::Rgb,
        Model::PtmLum => PtmFormat::Lum,
        _ => PtmFormat::Lrgb,
    };
    Ptm {
        version: PtmVersion::V1_2,
        format,
        width: w,
        height: h,
        scale,
        bias,
        coeffs: bytes,
        rgb: rgb.iter().map(|&v| color::to_byte(v)).collect(),
    }
}

fn quantise_hsh(w: usize, h: usize, terms: usize, coeffs: &[f32]) -> Hsh {
    let mut lo = vec![f64::INFINITY; terms];
    let mut hi = vec![f64::NEG_INFINITY; terms];
    // Values on the file's 0..1 scale (the pixel is 255 · Σ value_k H_k).
    for group in coeffs.chunks_exact(terms) {
        for k in 0..terms {
            lo[k] = lo[k].min(group[k] as f64 / 255.0);
            hi[k] = hi[k].max(group[k] as f64 / 255.0);
        }
    }
    let bias: Vec<f32> = lo.iter().map(|&l| l as f32).collect();
    let scale: Vec<f32> = (0..terms).map(|k| ((hi[k] - bias[k] as f64).max(0.0)) as f32).collect();
    let data = coeffs
        .par_chunks(terms)
        .flat_map_iter(|group| {
            let (scale, bias) = (&scale, &bias);
            (0..terms).map(move |k| {
                if scale[k] > 0.0 {
                    color::to_byte_f64(
                        (group[k] as f64 / 255.0 - bias[k] as f64) / scale[k] as f64 * 255.0,
                    )
                } else {
                    0
                }
            })
        })
        .collect();
    Hsh { width: w, height: h, terms, basis_type: 2, scale, bias, data }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_svd_factors_exactly() {
        let lights: Vec<Vec3> = (0..30)
            .map(|i| {
                let a = i as f32 * 2.4;
                let z = 0.2 + 0.75 * (i as f32 / 30.0);
                let r = (1.0 - z * z).sqrt();
                Vec3::new(r * a.cos(), r * a.sin(), z)
            })
            .collect();
        let a = design_matrix(&Basis::Hsh { terms: 16 }, &lights);
        let (sigma, v, w) = jacobi_svd(&a);
        let t = a.cols;
        for p in 0..t {
            for q in 0..t {
                let vv: f64 = (0..t).map(|i| v[(i, p)] * v[(i, q)]).sum();
                assert!((vv - if p == q { 1.0 } else { 0.0 }).abs() < 1e-13);
                let ww: f64 = (0..a.rows).map(|i| w[(i, p)] * w[(i, q)]).sum();
                let want = if p == q { sigma[p] * sigma[p] } else { 0.0 };
                assert!((ww - want).abs() < 1e-12, "W columns {p},{q}: {ww}");
            }
        }
        // A = W Vᵀ
        for i in 0..a.rows {
            for j in 0..t {
                let r: f64 = (0..t).map(|k| w[(i, k)] * v[(j, k)]).sum();
                assert!((r - a[(i, j)]).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn quantisation_keeps_bias_a_byte_and_zero_exact() {
        for (lo, hi) in [(-3.0, 7.0), (50.0, 200.0), (-90.0, -10.0), (0.0, 0.0), (1e-9, 2e-9)] {
            let (scale, bias) = ptm_scale_bias(lo, hi);
            assert!((0..=254).contains(&bias) && scale > 0.0);
            for a in [lo, hi, 0.5 * (lo + hi)] {
                let byte = (a / scale as f64 + bias as f64).round().clamp(0.0, 255.0);
                let back = (byte - bias as f64) * scale as f64;
                assert!(
                    (back - a).abs() <= 0.5 * scale as f64 * 1.000_001,
                    "{lo}..{hi}: {a} -> {back}"
                );
            }
        }
    }
}
