//! Per-pixel evaluation: the dot product of each pixel's coefficients with the sums
//! ([`Weights`]), and the per-light path that evaluates every light separately.
//!
//! Every format is linear in its bytes: channel `c` of a pixel is
//! `t_c = c0_c + Σ_i byte_i · w_ci` (PTM: `w_ci = scale_i S_ci`, `c0_c = −Σ bias_i w_ci`;
//! HSH: `w_ck = scale_k S_ck`, `c0_c = 255 Σ bias_k S_ck`), times `rgb_c / 255` for LRGB,
//! on the file's 0..255 scale. Linear files give `t / 255`. For sRGB-encoded files the sums
//! are first divided by their weight `W_c = Σ E_k / E_c` and the result decoded and scaled
//! back, `W_c · srgb⁻¹(t_c / 255)`: exact for one light of any strength and for lights that
//! agree, where decoding a plain sum would brighten every mix of lights. The per-light
//! path decodes each light before adding (the reference for both).

use glam::DVec3;
use rayon::prelude::*;

use super::sums::Sums;
use super::tone::DisplayLut;
use crate::color;
use crate::rti::{Encoding, PtmFormat, Rti};

/// Per-channel weights of the pixel dot product for one set of sums.
#[derive(Debug, Clone)]
pub struct Weights {
    /// `w[c][i]`, as f32 for the pixel loops.
    pub w: [Vec<f32>; 3],
    pub c0: [f32; 3],
    /// The sRGB normaliser `W_c` (1 for linear files).
    pub norm: [f32; 3],
    pub encoding: Encoding,
}

impl Weights {
    pub fn new(rti: &Rti, sums: &Sums, encoding: Encoding) -> Self {
        let norm: [f64; 3] = match encoding {
            Encoding::Linear => [1.0; 3],
            Encoding::Srgb => sums.weight.to_array().map(|w| if w > 0.0 { w } else { 1.0 }),
        };
        let s = |i: usize, c: usize| sums.terms[i][c] / norm[c];
        let mut w: [Vec<f32>; 3] = Default::default();
        let mut c0 = [0f32; 3];
        for c in 0..3 {
            match rti {
                Rti::Ptm(p) => {
                    let wc: Vec<f64> = (0..6).map(|i| p.scale[i] as f64 * s(i, c)).collect();
                    c0[c] = -(0..6).map(|i| p.bias[i] as f64 * wc[i]).sum::<f64>() as f32;
                    w[c] = wc.iter().map(|v| *v as f32).collect();
                }
                Rti::Hsh(h) => {
                    w[c] = (0..h.terms).map(|k| (h.scale[k] as f64 * s(k, c)) as f32).collect();
                    c0[c] = (255.0 * (0..h.terms).map(|k| h.bias[k] as f64 * s(k, c)).sum::<f64>())
                        as f32;
                }
            }
        }
        Self { w, c0, norm: norm.map(|v| v as f32), encoding }
    }

    /// Linear value of channel `c` for its byte-scale sum `t`.
    #[inline(always)]
    pub fn linear(&self, c: usize, t: f32) -> f32 {
        let x = t.max(0.0) / 255.0;
        match self.encoding {
            Encoding::Linear => x,
            Encoding::Srgb => self.norm[c] * color::srgb_to_linear(x),
        }
    }

    /// Display tables folding the linear value, `exposure`, the tone curve and sRGB.
    pub fn display_luts(&self, exposure: f64) -> [DisplayLut; 3] {
        let white = super::tone::filmic_white() / exposure.max(1e-300);
        std::array::from_fn(|c| {
            let norm = self.norm[c] as f64;
            let t_max = match self.encoding {
                Encoding::Linear => 255.0 * white,
                Encoding::Srgb => 255.0 * color::linear_to_srgb((white / norm) as f32) as f64,
            };
            DisplayLut::new(t_max, exposure, |t| self.linear(c, t as f32) as f64)
        })
    }
}

/// Byte-scale sums `t_c` for the pixels `xs` of row `y`, handed to `sink(x, t)`.
#[inline(always)]
fn for_each_sum(
    rti: &Rti,
    wt: &Weights,
    y: usize,
    xs: std::ops::Range<usize>,
    mut sink: impl FnMut(usize, [f32; 3]),
) {
    let w = rti.width();
    let x0 = xs.start;
    match rti {
        Rti::Ptm(p) => {
            let (Ok(w0), Ok(w1), Ok(w2)) = (
                <&[f32; 6]>::try_from(&wt.w[0][..]),
                <&[f32; 6]>::try_from(&wt.w[1][..]),
                <&[f32; 6]>::try_from(&wt.w[2][..]),
            ) else {
                return;
            };
            let dot = |a: &[u8; 6], k: &[f32; 6]| -> f32 {
                (a[0] as f32 * k[0] + a[1] as f32 * k[1])
                    + (a[2] as f32 * k[2] + a[3] as f32 * k[3])
                    + (a[4] as f32 * k[4] + a[5] as f32 * k[5])
            };
            let [c0, c1, c2] = wt.c0;
            let stride = p.coeffs_per_pixel();
            let coeffs = &p.coeffs[(y * w + xs.start) * stride..(y * w + xs.end) * stride];
            match p.format {
                PtmFormat::Rgb => {
                    let (px, _) = coeffs.as_chunks::<18>();
                    for (x, c) in px.iter().enumerate() {
                        let (r, rest) = c.split_at(6);
                        let (g, b) = rest.split_at(6);
                        let (Ok(r), Ok(g), Ok(b)) = (
                            <&[u8; 6]>::try_from(r),
                            <&[u8; 6]>::try_from(g),
                            <&[u8; 6]>::try_from(b),
                        ) else {
                            continue;
                        };
                        sink(x0 + x, [c0 + dot(r, w0), c1 + dot(g, w1), c2 + dot(b, w2)]);
                    }
                }
                PtmFormat::Lum => {
                    let (px, _) = coeffs.as_chunks::<6>();
                    for (x, a) in px.iter().enumerate() {
                        sink(x0 + x, [c0 + dot(a, w0), c1 + dot(a, w1), c2 + dot(a, w2)]);
                    }
                }
                PtmFormat::Lrgb | PtmFormat::JpegLrgb => {
                    let (px, _) = coeffs.as_chunks::<6>();
                    let (rgb, _) =
                        p.rgb[(y * w + xs.start) * 3..(y * w + xs.end) * 3].as_chunks::<3>();
                    for (x, (a, c)) in px.iter().zip(rgb).enumerate() {
                        let k = 1.0 / 255.0;
                        sink(
                            x0 + x,
                            [
                                (c0 + dot(a, w0)) * (c[0] as f32 * k),
                                (c1 + dot(a, w1)) * (c[1] as f32 * k),
                                (c2 + dot(a, w2)) * (c[2] as f32 * k),
                            ],
                        );
                    }
                }
            }
        }
        Rti::Hsh(h) => {
            let t = h.terms;
            let data = &h.data[(y * w + xs.start) * 3 * t..(y * w + xs.end) * 3 * t];
            for (x, px) in data.chunks_exact(3 * t).enumerate() {
                let v: [f32; 3] = std::array::from_fn(|c| {
                    wt.c0[c]
                        + px[c * t..(c + 1) * t]
                            .iter()
                            .zip(&wt.w[c])
                            .map(|(b, k)| *b as f32 * k)
                            .sum::<f32>()
                });
                sink(x0 + x, v);
            }
        }
    }
}

/// Sums at a K × K grid of points over the artwork, rows from the top: node `(r, k)` sits at
/// `s = −½ + k/(K−1)`, `t = ½ − r/(K−1)` of the artwork (its centre for K = 1), so the
/// grid spans the artwork edge to edge and pixels between nodes blend them bilinearly.
#[derive(Debug, Clone)]
pub struct SumGrid {
    pub k: usize,
    pub nodes: Vec<Sums>,
}

impl SumGrid {
    pub fn single(sums: Sums) -> Self {
        Self { k: 1, nodes: vec![sums] }
    }

    /// Artwork coordinates `(s, t)` of node `(r, k)`.
    pub fn node_position(k_grid: usize, r: usize, k: usize) -> (f64, f64) {
        if k_grid <= 1 {
            return (0.0, 0.0);
        }
        let step = 1.0 / (k_grid - 1) as f64;
        (-0.5 + k as f64 * step, 0.5 - r as f64 * step)
    }

    /// The sums of the row of nodes blended at pixel row `y` of `h`.
    fn row_sums(&self, y: usize, h: usize) -> Vec<Sums> {
        let k = self.k;
        if k == 1 {
            return vec![self.nodes[0].clone()];
        }
        let g = ((y as f64 + 0.5) / h as f64 * (k - 1) as f64).clamp(0.0, (k - 1) as f64);
        let r0 = (g.floor() as usize).min(k - 2);
        let f = g - r0 as f64;
        (0..k)
            .map(|c| {
                let (a, b) = (&self.nodes[r0 * k + c], &self.nodes[(r0 + 1) * k + c]);
                Sums::bilinear([a, a, b, b], 0.0, f)
            })
            .collect()
    }
}

/// The relit image in linear light (RGB floats, rows top-down, 1.0 = full scale). Between
/// grid columns each pixel is evaluated with both neighbouring columns' sums and blended
/// (the pixel value is linear in the sums, so this is the bilinear blend of the sums
/// exactly for linear files).
pub fn linear_image(rti: &Rti, grid: &SumGrid, encoding: Encoding) -> Vec<f32> {
    let (w, h) = (rti.width(), rti.height());
    let mut out = vec![0f32; w * h * 3];
    out.par_chunks_mut(w * 3).enumerate().for_each(|(y, dst)| {
        let (dst, _) = dst.as_chunks_mut::<3>();
        let row = grid.row_sums(y, h);
        let weights: Vec<Weights> = row.iter().map(|s| Weights::new(rti, s, encoding)).collect();
        if weights.len() == 1 {
            let wt = &weights[0];
            for_each_sum(rti, wt, y, 0..w, |x, t| {
                dst[x] = std::array::from_fn(|c| wt.linear(c, t[c]))
            });
            return;
        }
        let k = weights.len();
        let node_x = |c: usize| c as f64 / (k - 1) as f64 * w as f64 - 0.5;
        for c in 0..k - 1 {
            let (a, b) = (node_x(c), node_x(c + 1));
            let lo = if c == 0 { 0 } else { (a.ceil().max(0.0)) as usize };
            let hi = if c + 2 == k { w } else { ((b.ceil()).max(0.0) as usize).min(w) };
            if lo >= hi {
                continue;
            }
            let (wa, wb) = (&weights[c], &weights[c + 1]);
            for_each_sum(rti, wa, y, lo..hi, |x, t| {
                dst[x] = std::array::from_fn(|ch| wa.linear(ch, t[ch]))
            });
            for_each_sum(rti, wb, y, lo..hi, |x, t| {
                let f = ((x as f64 - a) / (b - a)).clamp(0.0, 1.0) as f32;
                for ch in 0..3 {
                    let right = wb.linear(ch, t[ch]);
                    dst[x][ch] += (right - dst[x][ch]) * f;
                }
            });
        }
    });
    out
}

/// The display image (RGBA8, rows top-down) for one set of weights: the sum, the linear
/// value, exposure, tone curve and sRGB all in one pass through per-channel tables.
pub fn display_image(rti: &Rti, wt: &Weights, exposure: f64) -> Vec<u8> {
    let mut out = vec![0u8; rti.width() * rti.height() * 4];
    display_image_into(rti, wt, exposure, &mut out);
    out
}

/// [`display_image`] into a caller's buffer (`width × height × 4` bytes), as a live
/// preview reuses one per frame.
pub fn display_image_into(rti: &Rti, wt: &Weights, exposure: f64, out: &mut [u8]) {
    let (w, h) = (rti.width(), rti.height());
    debug_assert_eq!(out.len(), w * h * 4);
    let luts = wt.display_luts(exposure);
    // LRGB PTMs: the fused kernel, on planes laid out for this call (a live preview keeps
    // its `LrgbPlanes` from frame to frame).
    if let Some(planes) = super::fast::LrgbPlanes::new(rti) {
        if let Some(kernel) = super::fast::LrgbKernel::new(wt, &luts) {
            planes.display_into(&kernel, out);
            return;
        }
    }
    out.par_chunks_mut(w * 4).take(h).enumerate().for_each(|(y, dst)| {
        let (dst, _) = dst.as_chunks_mut::<4>();
        for_each_sum(rti, wt, y, 0..w, |x, t| {
            dst[x] = [luts[0].get(t[0]), luts[1].get(t[1]), luts[2].get(t[2]), 255];
        });
    });
}

/// Linear floats (RGB) to display RGBA8 with `exposure`, the tone curve and sRGB.
pub fn display_from_linear(linear: &[f32], exposure: f64) -> Vec<u8> {
    let lut = super::tone::linear_lut(exposure);
    let mut out = Vec::with_capacity(linear.len() / 3 * 4);
    for px in linear.chunks_exact(3) {
        out.extend_from_slice(&[lut.get(px[0]), lut.get(px[1]), lut.get(px[2]), 255]);
    }
    out
}

/// Every light evaluated per pixel (exact decode), clamped at 0, decoded from sRGB where
/// the file is encoded, weighted by `rgb / E_c` and summed (in f64): linear RGB, rows
/// top-down. `lights` are `(direction in the artwork frame, rgb / E_c)`; lights behind the
/// artwork (z ≤ 0) are left out. Each light's basis is evaluated once and each pixel's
/// coefficients dequantised once, so the cost is a dot product per light per pixel (no
/// per-light tables: `reference` passes ~10⁵ lights).
pub fn per_light_image(rti: &Rti, lights: &[(DVec3, DVec3)], encoding: Encoding) -> Vec<f32> {
    let srgb = encoding == Encoding::Srgb;
    match rti.basis().terms() {
        4 => per_light_terms::<4>(rti, lights, srgb),
        9 => per_light_terms::<9>(rti, lights, srgb),
        16 => per_light_terms::<16>(rti, lights, srgb),
        _ => per_light_terms::<6>(rti, lights, srgb),
    }
}

/// [`per_light_image`] for a basis of `T` terms.
#[allow(clippy::needless_range_loop)] // lane-major blocks: the indices are the layout
fn per_light_terms<const T: usize>(rti: &Rti, lights: &[(DVec3, DVec3)], srgb: bool) -> Vec<f32> {
    let (w, h) = (rti.width(), rti.height());
    let basis = rti.basis();
    let front: Vec<([f32; T], [f32; 3])> = lights
        .iter()
        .filter(|(d, rgb)| d.z > 0.0 && *rgb != DVec3::ZERO)
        .map(|(d, rgb)| {
            let mut phi = [0f64; T];
            basis.eval(d.as_vec3(), &mut phi);
            (phi.map(|v| v as f32), rgb.as_vec3().to_array())
        })
        .collect();
    // Lights in blocks of LANES, structure of arrays, so the dot products vectorise; the
    // last block is padded with lights of no colour.
    let blocks: Vec<LightBlock<T>> = front
        .chunks(LANES)
        .map(|chunk| {
            let mut b = LightBlock { phi: [[0.0; LANES]; T], rgb: [[0.0; LANES]; 3] };
            for (j, (phi, rgb)) in chunk.iter().enumerate() {
                for k in 0..T {
                    b.phi[k][j] = phi[k];
                }
                for c in 0..3 {
                    b.rgb[c][j] = rgb[c];
                }
            }
            b
        })
        .collect();
    let decode = SrgbDecode::new();
    let mut out = vec![0f32; w * h * 3];
    out.par_chunks_mut(w * 3).enumerate().for_each(|(y, dst)| {
        // Per pixel and channel: coefficients (on the 0..255 scale) and a colour factor.
        let pixels: Vec<([[f32; T]; 3], [f32; 3])> = (0..w)
            .map(|x| {
                let mut coef = [[0f32; T]; 3];
                let mut colour = [1f32; 3];
                match rti {
                    Rti::Ptm(p) => {
                        for (c, row) in coef.iter_mut().enumerate().take(p.format.polynomials()) {
                            for (v, a) in row.iter_mut().zip(p.coefficients(x, y, c)) {
                                *v = a;
                            }
                        }
                        if !p.rgb.is_empty() {
                            let k = (y * w + x) * 3;
                            colour = std::array::from_fn(|c| p.rgb[k + c] as f32 / 255.0);
                        }
                    }
                    Rti::Hsh(hs) => {
                        for (c, row) in coef.iter_mut().enumerate() {
                            for (k, v) in row.iter_mut().enumerate() {
                                *v = 255.0 * hs.coefficient(x, y, c, k);
                            }
                        }
                    }
                }
                (coef, colour)
            })
            .collect();
        let shared = matches!(rti, Rti::Ptm(p) if p.format.polynomials() == 1);
        let mut acc = vec![[0f64; 3]; w];
        // Lights in blocks that stay in cache while every pixel of the row passes over them.
        for block in blocks.chunks(256) {
            for ((coef, colour), a) in pixels.iter().zip(&mut acc) {
                let s = match (shared, srgb) {
                    (true, true) => accumulate::<T, true>(block, coef, *colour, |v| decode.get(v)),
                    (true, false) => accumulate::<T, true>(block, coef, *colour, |v| v),
                    (false, true) => {
                        accumulate::<T, false>(block, coef, *colour, |v| decode.get(v))
                    }
                    (false, false) => accumulate::<T, false>(block, coef, *colour, |v| v),
                };
                for c in 0..3 {
                    a[c] += s[c];
                }
            }
        }
        for (d, a) in dst.chunks_exact_mut(3).zip(&acc) {
            for c in 0..3 {
                d[c] = a[c] as f32;
            }
        }
    });
    out
}

/// Lights per block of [`LightBlock`].
const LANES: usize = 8;

/// `LANES` lights: basis values and colours, lane-major.
struct LightBlock<const T: usize> {
    phi: [[f32; LANES]; T],
    rgb: [[f32; LANES]; 3],
}

/// One pixel's sum over the lights: `Σ_k rgb_k · decode(max(0, a · φ_k) / 255)` per channel
/// (one shared polynomial times the colour when `SHARED`), each block's lanes summed in f32
/// and the blocks in f64.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane-major blocks: the indices are the layout
fn accumulate<const T: usize, const SHARED: bool>(
    blocks: &[LightBlock<T>],
    coef: &[[f32; T]; 3],
    colour: [f32; 3],
    decode: impl Fn(f32) -> f32,
) -> [f64; 3] {
    let dot = |a: &[f32; T], phi: &[[f32; LANES]; T]| -> [f32; LANES] {
        let mut l = [0f32; LANES];
        for k in 0..T {
            for j in 0..LANES {
                l[j] += a[k] * phi[k][j];
            }
        }
        l.map(|v| v.max(0.0) * (1.0 / 255.0))
    };
    let mut acc = [0f64; 3];
    for b in blocks {
        if SHARED {
            let l = dot(&coef[0], &b.phi);
            for c in 0..3 {
                let mut s = 0f32;
                for j in 0..LANES {
                    s += decode(colour[c] * l[j]) * b.rgb[c][j];
                }
                acc[c] += s as f64;
            }
        } else {
            for c in 0..3 {
                let l = dot(&coef[c], &b.phi);
                let mut s = 0f32;
                for j in 0..LANES {
                    s += decode(l[j]) * b.rgb[c][j];
                }
                acc[c] += s as f64;
            }
        }
    }
    acc
}

/// The sRGB decode of [`color::srgb_to_linear`] on 0..4 by a table with linear
/// interpolation and the formula beyond. The step is the knee (0.04045, where the linear
/// segment ends) over 166, about 1/4104, so the knee is a node: the linear segment is
/// exact and the power segment within 3e-8 (its second derivative stays below 5.2 there),
/// so the result is within three f32 ulps of the exact decode, as the formula in f32 is
/// (tested).
/// No branch on the knee: values straddle it at random, and a mispredicted branch per
/// channel per light per pixel was most of `per-light`'s time (as a power was before).
struct SrgbDecode {
    table: Vec<f32>,
}

impl SrgbDecode {
    const KNEE: f64 = 0.040_45;
    const KNEE_STEPS: usize = 166;
    const LIMIT: f32 = 4.0;

    fn step() -> f64 {
        Self::KNEE / Self::KNEE_STEPS as f64
    }

    fn new() -> Self {
        let n = (Self::LIMIT as f64 / Self::step()).ceil() as usize + 1;
        // In f64 at the exact node (a node rounded to f32 first would be off by its slope).
        let exact =
            |x: f64| if x <= Self::KNEE { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) };
        let table = (0..=n).map(|i| exact(i as f64 * Self::step()) as f32).collect();
        Self { table }
    }

    #[inline(always)]
    fn get(&self, x: f32) -> f32 {
        if x >= Self::LIMIT {
            return color::srgb_to_linear(x);
        }
        // The position in f64: in f32 its fraction would lose 2⁻¹¹ of a step at x ≈ 1.
        let f = x.max(0.0) as f64 * (1.0 / Self::step());
        // Through i32: one instruction each way (usize ↔ float are several); in bounds:
        // 0 ≤ f < LIMIT / step ≤ table.len() − 2.
        let k = f as i32;
        let i = k as usize;
        let (a, b) = (self.table[i], self.table[i + 1]);
        a + (b - a) * (f - k as f64) as f32
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_decode_table_follows_the_formula() {
        let d = super::SrgbDecode::new();
        let exact =
            |x: f64| if x <= 0.040_45 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) };
        let mut worst = 0f64;
        for i in 0..=100_000 {
            let x = i as f32 / 100_000.0 * 5.0;
            let e = exact(x as f64);
            let err = (d.get(x) as f64 - e).abs() / e.max(1.0);
            worst = worst.max(err);
            assert!(err <= 3.0 * f32::EPSILON as f64, "{x}: {err}"); // three f32 ulps
        }
        // The table's error is real (not the formula's own rounding everywhere).
        assert!(worst > 1e-9, "{worst}");
    }
}
