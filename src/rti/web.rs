//! Relight's web format (CNR-ISTI Relight, shown by OpenLIME): a folder holding
//! `info.json` and `plane_N.jpg`, or deep-zoom tiles of each plane
//! (`plane_N.dzi` with `plane_N_files/LEVEL/X_Y.jpg`).
//!
//! Conventions (those of Relight's `Rti::load` and `Rti::render`):
//! - plane `p` is channel `p mod 3` of `plane_⌊p/3⌋.jpg`; its byte `b` means
//!   `d_p = 255 (b/255 − bias_p) scale_p = (b − 255 bias_p) scale_p`, on the 0..255 scale;
//! - light `(lx, ly)` in the image frame (x right, y up), `lz = √(1 − lx² − ly²)`;
//! - `ptm`: the monomials by degree, `[1, lx, ly, lx², lx·ly, ly²]`; `hsh`: RTIViewer's
//!   functions with θ clamped at π/2 − 0.01; `sh`: the real SH of order 2 in Cartesian
//!   form; `rgb`: plane `3j + c` is term `j` of channel `c` (coefficient-major);
//! - `lrgb`: planes 0–2 are a colour `B_c` (raw bytes), the rest one luminance polynomial
//!   `l = Σ w_j d_{3+j} / 255`, and the pixel is `l · B_c`;
//! - `rbf`: Gaussian weights `exp(−|n − L_i|² / σ²)` over the fit's lights, normalised,
//!   those ≤ 0.001 dropped and the rest normalised again; `bilinear`: the light on a
//!   45°-rotated octahedral map of the `resolution²` grid, its four nodes blended. Both
//!   weight a PCA basis (`basis`: the mean as is, the other rows `(v − 127) / range`), per
//!   channel: `c_k = L_0k + Σ_p d_p L_{p+1,k}` (`mrgb`);
//! - `mycc`: the same sums in YCoCg (the first `3·chroma` planes interleave Y, Co, Cg, the
//!   rest are Y), converted after: `G = Y + Cg/2`, `B = Y − Cg/2 − Co/2`, `R = B + Co`;
//! - the output is truncated toward zero and clamped to 0..255.
//!
//! Every model but `lrgb` is linear in the plane bytes, with weights that depend on the
//! light alone: [`WebModel::weights`] gives them, and every relighting path (Eq. 3's sums
//! over any lights, `per-light`, point lights) uses them. `lrgb` is linear once its colour
//! is factored out, as PTM LRGB is.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DVec3, Vec3};
use image::ImageDecoder;
use serde::Deserialize;

use super::basis::hsh_basis_angles;
use super::error::{ParseError, RtiError};
use super::sidecar::Encoding;
use crate::fsutil;

/// Largest width or height accepted from `info.json` (twice PTM's: stitched captures
/// served as web RTIs are the largest there are).
pub const MAX_SIDE: usize = 1 << 17;
/// Largest number of coefficient planes accepted (Relight writes at most a few dozen).
pub const MAX_PLANES: usize = 96;
/// Largest `info.json` read (the RBF basis of a big fit is some hundred kilobytes).
const MAX_INFO_BYTES: u64 = 64 << 20;
/// Largest scale or bias magnitude accepted (real files: scales of a few units, biases
/// within 0..1 and a few units beyond).
const MAX_DEQUANT: f32 = 1e6;
/// Largest RBF light count or bilinear grid side accepted.
const MAX_BASIS_NODES: usize = 4096;

/// The basis family of a web RTI (`type` in `info.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WebType {
    /// Polynomial texture map terms, by degree.
    Ptm,
    /// Hemispherical harmonics (RTIViewer's functions).
    Hsh,
    /// Real spherical harmonics of order 2.
    Sh,
    /// A PCA basis interpolated over the fit's lights by Gaussian radial basis functions.
    Rbf,
    /// A PCA basis on an octahedral grid of light directions, blended bilinearly.
    Bilinear,
}

impl WebType {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "ptm" => Self::Ptm,
            "hsh" => Self::Hsh,
            "sh" => Self::Sh,
            "rbf" => Self::Rbf,
            "bilinear" | "bln" => Self::Bilinear,
            _ => return None,
        })
    }

    /// The name `info.json` gives it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ptm => "ptm",
            Self::Hsh => "hsh",
            Self::Sh => "sh",
            Self::Rbf => "rbf",
            Self::Bilinear => "bilinear",
        }
    }
}

/// The colour space of a web RTI's planes (`colorspace` in `info.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WebColour {
    /// Every term per channel.
    Rgb,
    /// A colour (planes 0–2) times one luminance function.
    Lrgb,
    /// One set of PCA coefficients, a basis per channel.
    Mrgb,
    /// PCA coefficients of YCoCg: `chroma` interleaved Y, Co, Cg planes, then Y alone.
    Mycc {
        /// Luma planes.
        luma: usize,
        /// Planes of each chroma component.
        chroma: usize,
    },
}

impl WebColour {
    /// The name `info.json` gives it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rgb => "rgb",
            Self::Lrgb => "lrgb",
            Self::Mrgb => "mrgb",
            Self::Mycc { .. } => "mycc",
        }
    }
}

/// Where the planes were read from.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(tag = "layout", rename_all = "kebab-case")]
pub enum WebLayout {
    /// `plane_N.jpg` (or the `format` given), whole images.
    Image,
    /// Deep-zoom tiles (`plane_N.dzi`): the finest level's tiles were assembled.
    Deepzoom {
        /// Tile side in pixels.
        tile_size: usize,
        /// Pixels each tile overlaps its neighbours by.
        overlap: usize,
        /// Levels found on disk (the finest was read).
        levels: usize,
    },
}

/// What turns a pixel's plane bytes into colour for a light direction: the model without
/// the pixels (shared, through an `Arc`, by the RTI and its [`super::Basis`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WebModel {
    /// The basis family.
    pub kind: WebType,
    /// The colour space.
    pub colour: WebColour,
    /// Coefficient planes per pixel.
    pub planes: usize,
    /// Per-plane dequantisation scale.
    pub scale: Vec<f32>,
    /// Per-plane dequantisation bias (on the 0..1 scale of the byte).
    pub bias: Vec<f32>,
    /// RBF and bilinear: the PCA basis dequantised, `[(q · nodes + i) · 3 + k]` for row
    /// `q` in `0..=planes` (0 the mean), node `i`, channel `k`.
    basis: Vec<f32>,
    /// RBF: the lights the basis is given at (unit vectors, as the file has them).
    rbf_lights: Vec<DVec3>,
    /// RBF: σ of the Gaussian weights.
    sigma: f64,
    /// Bilinear: the grid's side.
    resolution: usize,
}

/// The weights of one light direction: a pixel's channel `c` is
/// `terms[0][c] + Σ_p byte_p · terms[1 + p][c]` on the 0..255 scale (for `lrgb` then
/// times the colour byte `B_c / 255`; its colour planes have weight 0).
pub type WebWeights = Vec<DVec3>;

/// The PTM terms Relight evaluates, by degree: `1, lx, ly, lx², lx·ly, ly²`.
fn ptm_terms(lx: f64, ly: f64) -> [f64; 6] {
    [1.0, lx, ly, lx * lx, lx * ly, ly * ly]
}

/// Relight's order-2 real SH in Cartesian form.
fn sh_terms(lx: f64, ly: f64, lz: f64) -> [f64; 9] {
    let (c0, c1, c2, c3, c4) = (0.282095, 0.488603, 1.092548, 0.315392, 0.546274);
    [
        c0,
        c1 * ly,
        c1 * lz,
        c1 * lx,
        c2 * lx * ly,
        c2 * ly * lz,
        c3 * (3.0 * lz * lz - 1.0),
        c2 * lx * lz,
        c4 * (lx * lx - ly * ly),
    ]
}

/// Relight's θ clamp for HSH, below the horizon.
pub const HSH_GUARD_RAD: f64 = 0.01;

impl WebModel {
    /// Terms of [`WebWeights`]: the constant, then one per plane.
    pub fn terms(&self) -> usize {
        self.planes + 1
    }

    /// The planes whose weights may be non-zero in channel `c` under some light: for
    /// `rgb` the channel's own (`3j + c`), for `lrgb` the luminance planes, otherwise all.
    pub fn channel_planes(&self, c: usize) -> Vec<usize> {
        match self.colour {
            WebColour::Rgb => (c..self.planes).step_by(3).collect(),
            WebColour::Lrgb => (3..self.planes).collect(),
            _ => (0..self.planes).collect(),
        }
    }

    /// Whether the pixel is a colour (planes 0–2) times the light-dependent sum.
    pub fn has_rgb(&self) -> bool {
        self.colour == WebColour::Lrgb
    }

    /// Terms per channel of a polynomial/harmonic basis, and where they start: `(first
    /// plane, terms)`.
    fn function_planes(&self) -> (usize, usize) {
        match self.colour {
            WebColour::Lrgb => (3, self.planes.saturating_sub(3)),
            _ => (0, self.planes / 3),
        }
    }

    /// The basis functions of a ptm/hsh/sh model at the light, `n` of them.
    fn functions(&self, lx: f64, ly: f64, lz: f64, n: usize) -> Vec<f64> {
        match self.kind {
            WebType::Ptm => ptm_terms(lx, ly).iter().copied().take(n).collect(),
            WebType::Sh => sh_terms(lx, ly, lz).iter().copied().take(n).collect(),
            _ => {
                let mut phi = ly.atan2(lx);
                if phi < 0.0 {
                    phi += std::f64::consts::TAU;
                }
                let theta =
                    lz.clamp(-1.0, 1.0).acos().min(std::f64::consts::FRAC_PI_2 - HSH_GUARD_RAD);
                let mut out = vec![0.0; 16];
                hsh_basis_angles(theta, phi, &mut out);
                out.truncate(n);
                out
            }
        }
    }

    /// The PCA basis rows at the light (RBF or bilinear), `[q][k]` for `q` in `0..=planes`.
    fn pca_rows(&self, lx: f64, ly: f64, lz: f64) -> Vec<DVec3> {
        let rows = self.planes + 1;
        let mut out = vec![DVec3::ZERO; rows];
        let nodes = match self.kind {
            WebType::Rbf => self.rbf_lights.len(),
            _ => self.resolution * self.resolution,
        };
        let mut add = |i: usize, w: f64| {
            for (q, o) in out.iter_mut().enumerate() {
                let at = (q * nodes + i) * 3;
                if let Some(b) = self.basis.get(at..at + 3) {
                    *o += DVec3::new(b[0] as f64, b[1] as f64, b[2] as f64) * w;
                }
            }
        };
        if self.kind == WebType::Rbf {
            let n = DVec3::new(lx, ly, lz);
            let radius = 1.0 / (self.sigma * self.sigma);
            let w: Vec<f64> = self
                .rbf_lights
                .iter()
                .map(|l| (-radius * (n - *l).length_squared()).exp())
                .collect();
            let total: f64 = w.iter().sum();
            if total > 0.0 && total.is_finite() {
                let kept: Vec<(usize, f64)> =
                    w.iter().map(|v| v / total).enumerate().filter(|(_, v)| *v > 0.001).collect();
                let again: f64 = kept.iter().map(|(_, v)| v).sum();
                for (i, v) in kept {
                    add(i, v / again);
                }
            }
        } else {
            let r = self.resolution;
            let s = lx.abs() + ly.abs() + lz.abs();
            let (u, v) = if s > 0.0 { ((lx + ly) / s, (ly - lx) / s) } else { (0.0, 0.0) };
            let x = (u + 1.0) / 2.0 * (r - 1) as f64;
            let y = (v + 1.0) / 2.0 * (r - 1) as f64;
            let sx = (x.floor().max(0.0) as usize).min(r.saturating_sub(2));
            let sy = (y.floor().max(0.0) as usize).min(r.saturating_sub(2));
            let (dx, dy) = (x - sx as f64, y - sy as f64);
            let g = |gx: usize, gy: usize| gx + gy * r;
            add(g(sx, sy), (1.0 - dx) * (1.0 - dy));
            add(g(sx + 1, sy), dx * (1.0 - dy));
            add(g(sx, sy + 1), (1.0 - dx) * dy);
            add(g(sx + 1, sy + 1), dx * dy);
        }
        out
    }

    /// The weights of the unit light vector `dir` (image frame), dequantisation folded in.
    pub fn weights(&self, dir: Vec3) -> WebWeights {
        let (lx, ly) = (dir.x as f64, dir.y as f64);
        let lz = (1.0 - lx * lx - ly * ly).max(0.0).sqrt();
        // Per plane the weight of its dequantised value d_p, per channel, and a constant.
        let mut constant = DVec3::ZERO;
        let mut g = vec![DVec3::ZERO; self.planes];
        match self.kind {
            WebType::Ptm | WebType::Hsh | WebType::Sh => {
                let (first, n) = self.function_planes();
                let f = self.functions(lx, ly, lz, n);
                for (j, fj) in f.iter().enumerate() {
                    if self.colour == WebColour::Lrgb {
                        if let Some(gp) = g.get_mut(first + j) {
                            *gp = DVec3::splat(*fj);
                        }
                    } else {
                        for c in 0..3 {
                            if let Some(gp) = g.get_mut(3 * j + c) {
                                gp[c] = *fj;
                            }
                        }
                    }
                }
            }
            WebType::Rbf | WebType::Bilinear => {
                let rows = self.pca_rows(lx, ly, lz);
                match self.colour {
                    WebColour::Mycc { chroma, .. } => {
                        let to_rgb = |ycc: DVec3| {
                            let (y, co, cg) = (ycc.x, ycc.y, ycc.z);
                            let b = y - cg / 2.0 - co / 2.0;
                            DVec3::new(b + co, y + cg / 2.0, b)
                        };
                        constant = to_rgb(rows[0]);
                        for (p, gp) in g.iter_mut().enumerate() {
                            let k = if p < 3 * chroma { p % 3 } else { 0 };
                            let mut ycc = DVec3::ZERO;
                            ycc[k] = rows[p + 1][k];
                            *gp = to_rgb(ycc);
                        }
                    }
                    _ => {
                        constant = rows[0];
                        for (p, gp) in g.iter_mut().enumerate() {
                            *gp = rows[p + 1];
                        }
                    }
                }
            }
        }
        let mut out = Vec::with_capacity(self.planes + 1);
        out.push(constant);
        for (p, gp) in g.iter().enumerate() {
            let s = self.scale[p] as f64;
            out.push(*gp * s);
            out[0] -= *gp * (255.0 * self.bias[p] as f64 * s);
        }
        out
    }
}

/// A Relight web-format RTI, its plane bytes in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct WebRti {
    /// Width in texels.
    pub width: usize,
    /// Height in texels (rows top-down).
    pub height: usize,
    /// The basis, colour space and dequantisation.
    pub model: Arc<WebModel>,
    /// Rows top-down, `model.planes` bytes per pixel (plane order).
    pub data: Vec<u8>,
    /// The fit's lights as `info.json` lists them (image frame), where it does.
    pub lights: Vec<Vec3>,
    /// `colorprofile` of `info.json` (relight-cli writes "sRGB" for `-I srgb`).
    pub color_profile: Option<String>,
    /// Whether the planes were whole images or tiles.
    pub layout: WebLayout,
}

#[derive(Deserialize)]
struct InfoJson {
    width: usize,
    height: usize,
    #[serde(default)]
    format: Option<String>,
    #[serde(rename = "type")]
    kind: String,
    colorspace: String,
    #[serde(default)]
    lights: Option<Vec<f64>>,
    #[serde(default)]
    nplanes: Option<usize>,
    #[serde(default)]
    yccplanes: Option<Vec<usize>>,
    #[serde(default)]
    sigma: Option<f64>,
    #[serde(default)]
    resolution: Option<usize>,
    #[serde(default)]
    basis: Option<Vec<f64>>,
    #[serde(default)]
    materials: Vec<Material>,
    #[serde(default)]
    colorprofile: Option<String>,
}

#[derive(Deserialize)]
struct Material {
    scale: Vec<f32>,
    bias: Vec<f32>,
    #[serde(default)]
    range: Option<Vec<f32>>,
}

/// Whether `path` names a web-format RTI: a folder holding `info.json`, or `info.json`.
pub fn is_web(path: &Path) -> bool {
    info_path(path).is_some_and(|p| p.is_file())
}

/// The `info.json` of a folder or of the file itself.
fn info_path(path: &Path) -> Option<PathBuf> {
    if path.is_dir() {
        Some(path.join("info.json"))
    } else if path.file_name().is_some_and(|n| n == "info.json") {
        Some(path.to_path_buf())
    } else {
        None
    }
}

fn bad(place: impl Into<String>, problem: impl Into<String>) -> ParseError {
    ParseError::new(place, problem)
}

impl WebRti {
    /// The folder (or `info.json`) at `path`, its planes decoded.
    pub fn load(path: &Path) -> Result<Self, RtiError> {
        let info = info_path(path).unwrap_or_else(|| path.join("info.json"));
        let folder = info.parent().map(Path::to_path_buf).unwrap_or_default();
        let bytes = read_bounded(&info, MAX_INFO_BYTES)?;
        let (mut rti, format) = Self::from_info(&bytes).map_err(|e| RtiError::parse(&info, e))?;
        let (data, layout) =
            read_planes(&folder, &format, rti.width, rti.height, rti.model.planes)?;
        rti.data = data;
        rti.layout = layout;
        Ok(rti)
    }

    /// What `info.json` and the planes' headers say, no plane decoded: the RTI without its
    /// bytes (`data` empty), how the planes are stored and their files.
    pub fn summary(path: &Path) -> Result<WebSummary, RtiError> {
        let info = info_path(path).unwrap_or_else(|| path.join("info.json"));
        let folder = info.parent().map(Path::to_path_buf).unwrap_or_default();
        let bytes = read_bounded(&info, MAX_INFO_BYTES)?;
        let (rti, suffix) = Self::from_info(&bytes).map_err(|e| RtiError::parse(&info, e))?;
        let (w, h) = (rti.width, rti.height);
        let mut files = Vec::new();
        let mut layout = WebLayout::Image;
        for j in 0..rti.planes().div_ceil(3) {
            let name = format!("plane_{j}.{suffix}");
            let whole = folder.join(&name);
            let dzi = folder.join(format!("plane_{j}.dzi"));
            if whole.is_file() || !dzi.is_file() {
                let (iw, ih) = image::image_dimensions(&whole)
                    .map_err(|e| RtiError::image(&whole, format!("cannot read its header: {e}")))?;
                if (iw as usize, ih as usize) != (w, h) {
                    return Err(RtiError::image(
                        &whole,
                        format!(
                            "the image is {iw}x{ih} where {w}x{h} is expected; re-export the RTI"
                        ),
                    ));
                }
                files.push(name);
            } else {
                let pyramid = DeepZoom::read(folder.as_path(), j, &dzi, w, h)?;
                layout = pyramid.layout();
                files.push(format!("plane_{j}.dzi"));
            }
        }
        Ok(WebSummary { rti, layout, files })
    }

    /// The RTI `info.json` describes, its planes not yet read (`data` empty), and the
    /// planes' file suffix.
    fn from_info(bytes: &[u8]) -> Result<(Self, String), ParseError> {
        let de = &mut serde_json::Deserializer::from_slice(bytes);
        let j: InfoJson = serde_path_to_error::deserialize(de).map_err(|e| {
            let at = e.path().to_string();
            bad(
                if at == "." { "info.json".to_string() } else { format!("key {at}") },
                format!("{}; Relight's info.json has width, height, type, colorspace, nplanes and materials", e.inner()),
            )
        })?;
        if j.width == 0 || j.height == 0 || j.width > MAX_SIDE || j.height > MAX_SIDE {
            return Err(bad(
                "key width/height",
                format!("{} x {} is not a size (1 to {MAX_SIDE} each)", j.width, j.height),
            ));
        }
        let kind = WebType::parse(&j.kind).ok_or_else(|| {
            bad("key type", format!("'{}' is not one of ptm, hsh, sh, rbf, bilinear", j.kind))
        })?;
        let (colour, planes) = match j.colorspace.as_str() {
            "rgb" | "lrgb" | "mrgb" => {
                let n = j.nplanes.ok_or_else(|| bad("key nplanes", "missing"))?;
                let c = match j.colorspace.as_str() {
                    "rgb" => WebColour::Rgb,
                    "lrgb" => WebColour::Lrgb,
                    _ => WebColour::Mrgb,
                };
                (c, n)
            }
            "mycc" => {
                let y = j.yccplanes.as_deref().unwrap_or_default();
                let [luma, c1, c2] = y else {
                    return Err(bad("key yccplanes", "mycc needs [luma, chroma, chroma]"));
                };
                if c1 != c2 || c1 > luma || *luma > MAX_PLANES {
                    return Err(bad(
                        "key yccplanes",
                        format!(
                            "{y:?}: the two chroma counts must agree and not exceed the luma \
                             count, at most {MAX_PLANES} planes"
                        ),
                    ));
                }
                (WebColour::Mycc { luma: *luma, chroma: *c1 }, luma + 2 * c1)
            }
            other => {
                return Err(bad(
                    "key colorspace",
                    format!("'{other}' is not one of rgb, lrgb, mrgb, mycc"),
                ))
            }
        };
        if planes == 0 || planes > MAX_PLANES {
            let key = if j.colorspace == "mycc" { "key yccplanes" } else { "key nplanes" };
            return Err(bad(key, format!("{planes} planes (1 to {MAX_PLANES})")));
        }
        match (kind, colour) {
            (WebType::Ptm | WebType::Hsh | WebType::Sh, WebColour::Rgb) if planes % 3 == 0 => {}
            (WebType::Ptm | WebType::Hsh | WebType::Sh, WebColour::Lrgb) if planes > 3 => {}
            (WebType::Rbf | WebType::Bilinear, WebColour::Mrgb | WebColour::Mycc { .. }) => {}
            _ => {
                return Err(bad(
                    "key colorspace",
                    format!(
                        "{} with {} in {planes} planes is not a layout Relight writes (ptm/hsh/sh: \
                         rgb in a multiple of 3 planes or lrgb; rbf/bilinear: mrgb or mycc)",
                        kind.name(),
                        colour.name()
                    ),
                ))
            }
        }
        let most = match kind {
            WebType::Ptm => 6,
            WebType::Hsh => 16,
            WebType::Sh => 9,
            _ => usize::MAX,
        };
        let functions = if colour == WebColour::Lrgb { planes - 3 } else { planes / 3 };
        if functions > most {
            return Err(bad(
                "key nplanes",
                format!("{planes} planes ask for {functions} {} terms; it has {most}", kind.name()),
            ));
        }
        let Some(m) = j.materials.first() else {
            return Err(bad("key materials", "missing: one material with scale and bias"));
        };
        if m.scale.len() != planes || m.bias.len() != planes {
            return Err(bad(
                "key materials[0]",
                format!("{} scales and {} biases for {planes} planes", m.scale.len(), m.bias.len()),
            ));
        }
        if m.scale.iter().chain(&m.bias).any(|v| !v.is_finite() || v.abs() > MAX_DEQUANT) {
            return Err(bad(
                "key materials[0]",
                format!("a scale or bias is not a finite number within ±{MAX_DEQUANT:e}"),
            ));
        }
        let mut lights = Vec::new();
        if let Some(l) = &j.lights {
            if l.len() % 3 != 0 || l.iter().any(|v| !v.is_finite()) {
                return Err(bad("key lights", "not a list of x, y, z triples"));
            }
            lights = l
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
                .collect();
        }
        let mut model = WebModel {
            kind,
            colour,
            planes,
            scale: m.scale.clone(),
            bias: m.bias.clone(),
            basis: Vec::new(),
            rbf_lights: Vec::new(),
            sigma: 0.0,
            resolution: 0,
        };
        if matches!(kind, WebType::Rbf | WebType::Bilinear) {
            let nodes = if kind == WebType::Rbf {
                let sigma = j.sigma.ok_or_else(|| bad("key sigma", "rbf needs sigma"))?;
                if !(sigma.is_finite() && sigma > 0.0) {
                    return Err(bad("key sigma", format!("{sigma} is not a positive width")));
                }
                model.sigma = sigma;
                model.rbf_lights = lights.iter().map(|l| l.as_dvec3()).collect();
                lights.len()
            } else {
                let r = j.resolution.ok_or_else(|| bad("key resolution", "bilinear needs it"))?;
                if !(2..=64).contains(&r) {
                    return Err(bad("key resolution", format!("{r} (2 to 64)")));
                }
                model.resolution = r;
                r * r
            };
            if nodes == 0 || nodes > MAX_BASIS_NODES {
                return Err(bad(
                    "key lights",
                    format!("{nodes} basis nodes (1 to {MAX_BASIS_NODES})"),
                ));
            }
            let basis = j.basis.as_deref().unwrap_or_default();
            let want = (planes + 1) * nodes * 3;
            if basis.len() != want {
                return Err(bad(
                    "key basis",
                    format!(
                        "{} values; {} planes over {nodes} nodes need {want}",
                        basis.len(),
                        planes
                    ),
                ));
            }
            let range = m.range.as_deref().unwrap_or_default();
            if range.len() != planes || range.iter().any(|r| !r.is_finite() || *r == 0.0) {
                return Err(bad(
                    "key materials[0].range",
                    format!("{} non-zero ranges needed, one per plane", planes),
                ));
            }
            model.basis = basis
                .iter()
                .enumerate()
                .map(|(o, &v)| {
                    let q = o / (nodes * 3);
                    if q == 0 {
                        v as f32
                    } else {
                        ((v - 127.0) / range[q - 1] as f64) as f32
                    }
                })
                .collect();
            if model.basis.iter().any(|v| !v.is_finite()) {
                return Err(bad("key basis", "a value is not a finite number"));
            }
        }
        let format = j.format.unwrap_or_else(|| "jpg".into());
        if !format.chars().all(|c| c.is_ascii_alphanumeric()) || format.is_empty() {
            return Err(bad("key format", format!("'{format}' is not a file suffix")));
        }
        Ok((
            Self {
                width: j.width,
                height: j.height,
                model: Arc::new(model),
                data: Vec::new(),
                lights,
                color_profile: j.colorprofile,
                layout: WebLayout::Image,
            },
            format,
        ))
    }

    /// The encoding `colorprofile` implies: linear where it says so, else sRGB (what
    /// relight-cli's `-I srgb` writes, and photographs are).
    pub fn encoding_hint(&self) -> Encoding {
        match self.color_profile.as_deref().map(str::to_ascii_lowercase).as_deref() {
            Some("linear" | "linear rgb" | "linearrgb") => Encoding::Linear,
            _ => Encoding::Srgb,
        }
    }

    /// The sidecar of the folder at `path` (`vitrine.json`), else what `colorprofile` says
    /// of the encoding.
    pub fn sidecar(&self, path: &Path) -> Result<super::Sidecar, RtiError> {
        Ok(super::Sidecar::load_from(&sidecar_path(path))?
            .unwrap_or(super::Sidecar { encoding: self.encoding_hint(), fit: None }))
    }

    /// Plane bytes per pixel.
    pub fn planes(&self) -> usize {
        self.model.planes
    }

    /// The bytes of pixel `(x, y)` (from the top).
    pub fn pixel(&self, x: usize, y: usize) -> &[u8] {
        let p = self.model.planes;
        let i = (y * self.width + x) * p;
        &self.data[i..i + p]
    }

    /// A short name: "Relight web rbf mrgb, 9 planes".
    pub fn kind(&self) -> String {
        format!(
            "Relight web {} {}, {} planes",
            self.model.kind.name(),
            self.model.colour.name(),
            self.model.planes
        )
    }
}

/// The sidecar of a web-format RTI: `vitrine.json` inside its folder.
pub fn sidecar_path(path: &Path) -> PathBuf {
    let folder = match info_path(path) {
        Some(info) => info.parent().map(Path::to_path_buf).unwrap_or_default(),
        None => path.to_path_buf(),
    };
    folder.join("vitrine.json")
}

/// JPEG quality of written planes: relight-cli's default.
pub const WRITE_QUALITY: u8 = 95;

impl WebRti {
    /// The web-format twin of a PTM or HSH: the same bytes in Relight's plane order with
    /// per-plane scales and biases, so that Relight and OpenLIME compute what Vitrine does
    /// (PTM LUM is written as LRGB of a white colour; HSH's horizon clamp is Relight's,
    /// π/2 − 0.01 where RTIViewer's is π/2 − 0.04). HSH of 16 terms is refused: Relight's
    /// HSH has at most 9.
    pub fn from_rti(rti: &super::Rti) -> Result<Self, RtiError> {
        use super::{PtmFormat, Rti};
        let (w, h) = (rti.width(), rti.height());
        // Relight's PTM order [1, lx, ly, lx², lx·ly, ly²] from ours [u², v², uv, u, v, 1].
        const FROM_OURS: [usize; 6] = [5, 3, 4, 0, 2, 1];
        let (kind, colour, scale, bias, data): (WebType, WebColour, Vec<f32>, Vec<f32>, Vec<u8>) =
            match rti {
                Rti::Ptm(p) => {
                    let sc: Vec<f32> = FROM_OURS.iter().map(|&i| p.scale[i]).collect();
                    let bi: Vec<f32> =
                        FROM_OURS.iter().map(|&i| p.bias[i] as f32 / 255.0).collect();
                    match p.format {
                        PtmFormat::Rgb => {
                            let mut data = Vec::with_capacity(w * h * 18);
                            for px in p.coeffs.chunks_exact(18) {
                                for &i in &FROM_OURS {
                                    for c in 0..3 {
                                        data.push(px[c * 6 + i]);
                                    }
                                }
                            }
                            let scale = sc.iter().flat_map(|v| [*v; 3]).collect();
                            let bias = bi.iter().flat_map(|v| [*v; 3]).collect();
                            (WebType::Ptm, WebColour::Rgb, scale, bias, data)
                        }
                        _ => {
                            let mut data = Vec::with_capacity(w * h * 9);
                            for (i, px) in p.coeffs.chunks_exact(6).enumerate() {
                                match p.rgb.get(i * 3..i * 3 + 3) {
                                    Some(rgb) if p.format.has_rgb() => data.extend_from_slice(rgb),
                                    _ => data.extend_from_slice(&[255; 3]),
                                }
                                data.extend(FROM_OURS.iter().map(|&k| px[k]));
                            }
                            let scale = [1.0; 3].into_iter().chain(sc).collect();
                            let bias = [0.0; 3].into_iter().chain(bi).collect();
                            (WebType::Ptm, WebColour::Lrgb, scale, bias, data)
                        }
                    }
                }
                Rti::Hsh(hs) => {
                    let t = hs.terms;
                    if t > 9 {
                        return Err(RtiError::Invalid(format!(
                            "Relight's web format has HSH of at most 9 terms; this one has {t} \
                             (fit hsh9 or ptm-rgb for the web)"
                        )));
                    }
                    // 255·value = byte·scale + 255·bias = (byte − 255·bias') · scale'.
                    let mut scale = Vec::with_capacity(3 * t);
                    let mut bias = Vec::with_capacity(3 * t);
                    let mut constant = vec![None; t];
                    for (k, fixed) in constant.iter_mut().enumerate() {
                        let (s, b) = (hs.scale[k], hs.bias[k]);
                        // A scale so small that the bias would leave the readable range is
                        // a constant term, as a zero scale is (it moves the value by less
                        // than 1e-6 of the bias).
                        let (s2, b2) = if s != 0.0 && (b / s).abs() <= MAX_DEQUANT / 2.0 {
                            (s, -b / s)
                        } else {
                            *fixed = Some(255u8);
                            (b, 0.0)
                        };
                        scale.extend([s2; 3]);
                        bias.extend([b2; 3]);
                    }
                    let mut data = Vec::with_capacity(w * h * 3 * t);
                    for px in hs.data.chunks_exact(3 * t) {
                        for k in 0..t {
                            for c in 0..3 {
                                data.push(constant[k].unwrap_or(px[c * t + k]));
                            }
                        }
                    }
                    (WebType::Hsh, WebColour::Rgb, scale, bias, data)
                }
                Rti::Web(r) => return Ok(r.clone()),
            };
        let planes = scale.len();
        Ok(Self {
            width: w,
            height: h,
            model: Arc::new(WebModel {
                kind,
                colour,
                planes,
                scale,
                bias,
                basis: Vec::new(),
                rbf_lights: Vec::new(),
                sigma: 0.0,
                resolution: 0,
            }),
            data,
            lights: Vec::new(),
            color_profile: None,
            layout: WebLayout::Image,
        })
    }

    /// `info.json` as Relight writes it (RBF and bilinear bases re-quantised as the file
    /// had them).
    fn info_json(&self, encoding: Encoding) -> serde_json::Value {
        let m = &self.model;
        let mut j = serde_json::json!({
            "width": self.width,
            "height": self.height,
            "format": "jpg",
            "type": m.kind.name(),
            "colorspace": m.colour.name(),
            "quality": WRITE_QUALITY,
            "colorprofile": match encoding { Encoding::Srgb => "sRGB", Encoding::Linear => "linear" },
        });
        let mut material = serde_json::json!({ "scale": m.scale, "bias": m.bias });
        if let WebColour::Mycc { luma, chroma } = m.colour {
            j["yccplanes"] = serde_json::json!([luma, chroma, chroma]);
        } else {
            j["nplanes"] = serde_json::json!(m.planes);
        }
        if !self.lights.is_empty() {
            let l: Vec<f64> = self
                .lights
                .iter()
                .flat_map(|v| v.to_array())
                .map(|v| (v as f64 * 1000.0).round() / 1000.0)
                .collect();
            j["lights"] = serde_json::json!(l);
        }
        if matches!(m.kind, WebType::Rbf | WebType::Bilinear) {
            let nodes = m.basis.len() / (3 * (m.planes + 1)).max(1);
            // Each row's range: what reproduces the stored integers, `127 + range · e`.
            let mut range = vec![0f64; m.planes];
            for (q, r) in range.iter_mut().enumerate() {
                let row = &m.basis[(q + 1) * nodes * 3..(q + 2) * nodes * 3];
                let most = row.iter().fold(0f64, |a, v| a.max(v.abs() as f64));
                *r = if most > 0.0 { 127.0 / most } else { 1.0 };
            }
            let basis: Vec<i64> = m
                .basis
                .iter()
                .enumerate()
                .map(|(o, &v)| {
                    let q = o / (nodes * 3);
                    if q == 0 {
                        (v as f64).round() as i64
                    } else {
                        (127.0 + range[q - 1] * v as f64).round() as i64
                    }
                })
                .collect();
            j["basis"] = serde_json::json!(basis);
            material["range"] = serde_json::json!(range);
            match m.kind {
                WebType::Rbf => j["sigma"] = serde_json::json!(m.sigma),
                _ => j["resolution"] = serde_json::json!(m.resolution),
            }
        }
        j["materials"] = serde_json::json!([material]);
        j
    }

    /// Write the folder `dir`: `info.json`, `plane_N.jpg` (quality [`WRITE_QUALITY`],
    /// 4:4:4) and the sidecar `vitrine.json` (`sidecar_json`), all or nothing.
    pub fn save(&self, dir: &Path, sidecar_json: &[u8]) -> Result<(), RtiError> {
        let encoding = serde_json::from_slice::<super::Sidecar>(sidecar_json)
            .map(|s| s.encoding)
            .unwrap_or_default();
        let mut info = serde_json::to_vec_pretty(&self.info_json(encoding))
            .map_err(|e| RtiError::Invalid(format!("{}: {e}", dir.display())))?;
        info.push(b'\n');
        let mut staged = crate::output::Staged::folder(dir)?;
        staged.add(Path::new("info.json"), &info)?;
        let p = self.model.planes;
        for j in 0..p.div_ceil(3) {
            let mut rgb = vec![0u8; self.width * self.height * 3];
            for (px, dst) in self.data.chunks_exact(p).zip(rgb.chunks_exact_mut(3)) {
                for (c, d) in dst.iter_mut().enumerate() {
                    *d = px.get(3 * j + c).copied().unwrap_or(0);
                }
            }
            let mut jpeg = Vec::new();
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, WRITE_QUALITY)
                .encode(&rgb, self.width as u32, self.height as u32, image::ExtendedColorType::Rgb8)
                .map_err(|e| RtiError::Invalid(format!("{}: plane {j}: {e}", dir.display())))?;
            staged.add(Path::new(&format!("plane_{j}.jpg")), &jpeg)?;
        }
        staged.add(Path::new("vitrine.json"), sidecar_json)?;
        staged.commit()?;
        Ok(())
    }
}

impl WebRti {
    /// Each pixel of `xs` in row `y` (from the top) as `t_c = c0_c + Σ_p byte_p · w[c][p]`
    /// (times the colour byte `B_c / 255` for `lrgb`), handed to `sink(x, t)`: the one
    /// pixel loop of point lights and of Eq. 3's sums for this format.
    #[inline(always)]
    pub fn for_each_dot(
        &self,
        c0: &[f32; 3],
        w: &[Vec<f32>; 3],
        y: usize,
        xs: std::ops::Range<usize>,
        mut sink: impl FnMut(usize, [f32; 3]),
    ) {
        let p = self.model.planes;
        let lrgb = self.model.has_rgb();
        let (Some(w0), Some(w1), Some(w2)) = (w[0].get(..p), w[1].get(..p), w[2].get(..p)) else {
            return;
        };
        let start = (y * self.width + xs.start) * p;
        let end = (y * self.width + xs.end) * p;
        let Some(row) = self.data.get(start..end) else { return };
        for (x, px) in row.chunks_exact(p).enumerate() {
            let mut t = *c0;
            for (i, &b) in px.iter().enumerate() {
                let b = b as f32;
                t[0] += b * w0[i];
                t[1] += b * w1[i];
                t[2] += b * w2[i];
            }
            if lrgb {
                for c in 0..3 {
                    t[c] *= px[c] as f32 * (1.0 / 255.0);
                }
            }
            sink(xs.start + x, t);
        }
    }
}

/// `c0` and per-channel weights of [`WebRti::for_each_dot`] from one light's
/// [`WebWeights`] (or sums of them), each term divided by `norm`.
pub fn dot_weights(terms: &[DVec3], norm: DVec3) -> ([f32; 3], [Vec<f32>; 3]) {
    let c0 = std::array::from_fn(|c| (terms.first().map_or(0.0, |t| t[c]) / norm[c]) as f32);
    let w =
        std::array::from_fn(|c| terms.iter().skip(1).map(|t| (t[c] / norm[c]) as f32).collect());
    (c0, w)
}

fn read_bounded(path: &Path, most: u64) -> Result<Vec<u8>, RtiError> {
    let (_, _, out) = fsutil::read_prefix(path, most + 1)?;
    if out.len() as u64 > most {
        return Err(RtiError::parse(path, bad("file", format!("larger than {most} bytes"))));
    }
    Ok(out)
}

/// Decode one image file to RGB8, refusing a size other than `(w, h)` before decoding.
fn decode_rgb(path: &Path, w: usize, h: usize) -> Result<Vec<u8>, RtiError> {
    let bytes = fsutil::read(path)?;
    // A JPEG cut short decodes without complaint (the rest grey): its end marker, FF D9,
    // must be there (within the last bytes, which some writers pad).
    if bytes.starts_with(&[0xFF, 0xD8])
        && !bytes[bytes.len().saturating_sub(64)..].windows(2).any(|w| w == [0xFF, 0xD9])
    {
        return Err(RtiError::image(
            path,
            "the JPEG is truncated (no end-of-image marker): copy the file again",
        ));
    }
    let reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|e| RtiError::image(path, format!("cannot read: {e}")))?;
    let decoder = reader
        .into_decoder()
        .map_err(|e| RtiError::image(path, format!("not a readable image: {e}")))?;
    let (iw, ih) = decoder.dimensions();
    if (iw as usize, ih as usize) != (w, h) {
        return Err(RtiError::image(
            path,
            format!("the image is {iw}x{ih} where {w}x{h} is expected; re-export the RTI"),
        ));
    }
    let img = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| RtiError::image(path, format!("image data is corrupt: {e}")))?;
    Ok(img.into_rgb8().into_raw())
}

/// Every plane's bytes interleaved per pixel, from `plane_N.SUFFIX` or its deep-zoom tiles.
fn read_planes(
    folder: &Path,
    suffix: &str,
    w: usize,
    h: usize,
    planes: usize,
) -> Result<(Vec<u8>, WebLayout), RtiError> {
    // The planes, and one decoded plane image (or tiles' assembly) beside them.
    let total = w
        .checked_mul(h)
        .and_then(|n| n.checked_mul(planes))
        .filter(|n| {
            n.checked_add(w * h * 3).is_some_and(|t| t as u64 <= crate::limits::MEMORY_BUDGET_BYTES)
        })
        .filter(|n| (*n as u64) <= crate::limits::MEMORY_BUDGET_BYTES)
        .ok_or_else(|| {
            RtiError::parse(
                &folder.join("info.json"),
                bad(
                    "key width/height",
                    format!("{w} x {h} x {planes} planes is over the memory budget"),
                ),
            )
        })?;
    let mut data = vec![0u8; total];
    let mut layout = WebLayout::Image;
    for j in 0..planes.div_ceil(3) {
        let whole = folder.join(format!("plane_{j}.{suffix}"));
        let dzi = folder.join(format!("plane_{j}.dzi"));
        let rgb = if whole.is_file() || !dzi.is_file() {
            decode_rgb(&whole, w, h)?
        } else {
            let pyramid = DeepZoom::read(folder, j, &dzi, w, h)?;
            layout = pyramid.layout();
            pyramid.assemble()?
        };
        for (px, src) in rgb.chunks_exact(3).enumerate() {
            for (c, v) in src.iter().enumerate() {
                let p = 3 * j + c;
                if p < planes {
                    data[px * planes + p] = *v;
                }
            }
        }
    }
    Ok((data, layout))
}

/// An XML attribute's value in `text` (the first `name="…"`).
fn attribute<'a>(text: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let start = text.find(&key)? + key.len();
    let len = text[start..].find('"')?;
    Some(&text[start..start + len])
}

/// What [`WebRti::summary`] finds: the RTI without its bytes, the layout, the plane files.
#[derive(Debug, Clone)]
pub struct WebSummary {
    /// The RTI `info.json` describes (`data` empty).
    pub rti: WebRti,
    /// Whole images or deep-zoom tiles.
    pub layout: WebLayout,
    /// The files holding the planes, relative to the folder.
    pub files: Vec<String>,
}

/// One plane's deep-zoom pyramid: its `.dzi` and the level folders on disk.
struct DeepZoom {
    tile: usize,
    overlap: usize,
    format: String,
    /// Level folders found (numbers), the finest being the largest.
    levels: Vec<usize>,
    /// `plane_N_files`.
    files: PathBuf,
    width: usize,
    height: usize,
}

impl DeepZoom {
    /// Plane `j`'s pyramid, its `.dzi` checked against the RTI's size `(w, h)`.
    fn read(folder: &Path, j: usize, dzi: &Path, w: usize, h: usize) -> Result<Self, RtiError> {
        let text = String::from_utf8_lossy(&read_bounded(dzi, 1 << 20)?).into_owned();
        let num = |name: &str| -> Result<usize, RtiError> {
            attribute(&text, name).and_then(|v| v.trim().parse().ok()).ok_or_else(|| {
                RtiError::parse(
                    dzi,
                    bad(format!("attribute {name}"), "missing or not a whole number"),
                )
            })
        };
        let (tile, overlap, dw, dh) =
            (num("TileSize")?, num("Overlap")?, num("Width")?, num("Height")?);
        if (dw, dh) != (w, h) || tile == 0 || tile > MAX_SIDE || overlap > tile {
            return Err(RtiError::parse(
                dzi,
                bad(
                    "Image",
                    format!("{dw}x{dh}, tile {tile}, overlap {overlap}: info.json says {w}x{h}"),
                ),
            ));
        }
        let format = attribute(&text, "Format").unwrap_or("jpg").to_string();
        if format.is_empty() || !format.chars().all(|c| c.is_ascii_alphanumeric()) {
            return Err(RtiError::parse(dzi, bad("attribute Format", format!("'{format}'"))));
        }
        let files = folder.join(format!("plane_{j}_files"));
        let mut levels: Vec<usize> = std::fs::read_dir(&files)
            .map_err(|e| fsutil::FileError::new(&files, e))?
            .filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
            .collect();
        levels.sort_unstable();
        if levels.is_empty() {
            return Err(RtiError::parse(&files, bad("folder", "no level folders (0, 1, …)")));
        }
        Ok(Self { tile, overlap, format, levels, files, width: w, height: h })
    }

    fn layout(&self) -> WebLayout {
        WebLayout::Deepzoom {
            tile_size: self.tile,
            overlap: self.overlap,
            levels: self.levels.len(),
        }
    }

    /// The finest level, its tiles assembled (RGB8, rows top-down): tile `(x, y)` covers
    /// columns `max(0, x·T − o) .. min((x + 1)·T + o, w)`, rows alike.
    fn assemble(&self) -> Result<Vec<u8>, RtiError> {
        let (w, h, tile, overlap) = (self.width, self.height, self.tile, self.overlap);
        let finest = self.levels.last().copied().unwrap_or(0);
        let dir = self.files.join(finest.to_string());
        let mut out = vec![0u8; w * h * 3];
        for ty in 0..h.div_ceil(tile) {
            for tx in 0..w.div_ceil(tile) {
                let path = dir.join(format!("{tx}_{ty}.{}", self.format));
                let x0 = (tx * tile).saturating_sub(overlap);
                let y0 = (ty * tile).saturating_sub(overlap);
                let x1 = ((tx + 1) * tile + overlap).min(w);
                let y1 = ((ty + 1) * tile + overlap).min(h);
                let (tw, th) = (x1 - x0, y1 - y0);
                let rgb = decode_rgb(&path, tw, th)?;
                for y in 0..th {
                    let at = ((y0 + y) * w + x0) * 3;
                    out[at..at + tw * 3].copy_from_slice(&rgb[y * tw * 3..(y + 1) * tw * 3]);
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(extra: &str) -> Vec<u8> {
        format!(
            r#"{{"width": 4, "height": 2, "type": "ptm", "colorspace": "lrgb", "nplanes": 9,
            "materials": [{{"scale": [1,1,1,1,1,1,1,1,1], "bias": [0,0,0,0,0,0,0,0,0]}}]{extra}}}"#
        )
        .into_bytes()
    }

    #[test]
    fn info_json_is_read_and_bad_keys_are_named() {
        let (r, suffix) = WebRti::from_info(&info("")).unwrap();
        assert_eq!((r.width, r.height, r.planes(), suffix.as_str()), (4, 2, 9, "jpg"));
        assert_eq!(r.model.colour, WebColour::Lrgb);
        let e = WebRti::from_info(&info(r#", "sigma": "x""#)).unwrap_err();
        assert!(e.place.contains("sigma"), "{e}");
        let e = WebRti::from_info(br#"{"width": 4}"#).unwrap_err();
        assert!(e.to_string().contains("height") || e.to_string().contains("missing"), "{e}");
        let bad_type = String::from_utf8(info("")).unwrap().replace("\"ptm\"", "\"neural\"");
        let e = WebRti::from_info(bad_type.as_bytes()).unwrap_err();
        assert!(e.to_string().contains("neural"), "{e}");
        // Plane counts that would overflow are refused, not wrapped.
        let huge = String::from_utf8(info("")).unwrap().replace(
            r#""colorspace": "lrgb", "nplanes": 9"#,
            r#""colorspace": "mycc", "yccplanes": [9223372036854775812, 4611686018427387904, 4611686018427387904]"#,
        );
        let e = WebRti::from_info(huge.as_bytes()).unwrap_err();
        assert!(e.place.contains("yccplanes"), "{e}");
    }

    #[test]
    fn ptm_lrgb_weights_are_relights_monomials_by_degree() {
        let (r, _) = WebRti::from_info(&info("")).unwrap();
        let d = Vec3::new(0.3, -0.4, (1.0f32 - 0.25).sqrt());
        let w = r.model.weights(d);
        let (lx, ly) = (d.x as f64, d.y as f64);
        let want = [1.0, lx, ly, lx * lx, lx * ly, ly * ly];
        assert_eq!(w[1..4], [DVec3::ZERO; 3]);
        for (k, v) in want.iter().enumerate() {
            assert!((w[4 + k].x - v).abs() < 1e-12, "term {k}");
        }
    }

    #[test]
    fn mycc_weights_convert_ycocg_to_rgb() {
        // One chroma plane each: Y0, Co0, Cg0, then Y1; a basis of ones on every node.
        let planes = 4;
        let nodes = 4; // resolution 2
        let basis: Vec<String> = (0..(planes + 1) * nodes * 3)
            .map(|o| if o < nodes * 3 { "10".into() } else { "137".into() })
            .collect();
        let text = format!(
            r#"{{"width": 1, "height": 1, "type": "bilinear", "resolution": 2, "colorspace": "mycc",
            "yccplanes": [2, 1, 1], "basis": [{}],
            "materials": [{{"scale": [1,1,1,1], "bias": [0,0,0,0], "range": [10,10,10,10]}}]}}"#,
            basis.join(",")
        );
        let (r, _) = WebRti::from_info(text.as_bytes()).unwrap();
        let w = r.model.weights(Vec3::Z);
        // Mean (10, 10, 10) in YCoCg: R = Y + Co/2 − Cg/2, G = Y + Cg/2, B = Y − Co/2 − Cg/2.
        let rgb = |y: f64, co: f64, cg: f64| {
            DVec3::new(y + co / 2.0 - cg / 2.0, y + cg / 2.0, y - co / 2.0 - cg / 2.0)
        };
        assert!((w[0] - rgb(10.0, 10.0, 10.0)).length() < 1e-9, "{:?}", w[0]);
        assert!((w[1] - rgb(1.0, 0.0, 0.0)).length() < 1e-9, "Y0 {:?}", w[1]);
        assert!((w[2] - rgb(0.0, 1.0, 0.0)).length() < 1e-9, "Co0 {:?}", w[2]);
        assert!((w[3] - rgb(0.0, 0.0, 1.0)).length() < 1e-9, "Cg0 {:?}", w[3]);
        assert!((w[4] - rgb(1.0, 0.0, 0.0)).length() < 1e-9, "Y1 {:?}", w[4]);
    }
}
