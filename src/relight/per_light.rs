//! Per-light evaluation: every light evaluated at every pixel, clamped and decoded before
//! it is weighted and summed (`per-light`, and through it `reference`, the truth every
//! other method is measured against).

use glam::DVec3;
use rayon::prelude::*;

use crate::color;
use crate::rti::{Encoding, Rti};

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

/// `per-light` across the artwork: each node of a K × K grid (`nodes.len()` = K², rows
/// from the top, [`super::grid::SumGrid::node_position`]) has its own lights, and each
/// pixel is the bilinear blend of its neighbouring nodes' per-light sums, blended as
/// [`super::grid::linear_image`] blends sums (per-light is linear in the lights'
/// strengths, so this is the per-light sum of the blended light set). K = 1 is
/// [`per_light_image`].
pub fn per_light_grid(rti: &Rti, nodes: &[Vec<(DVec3, DVec3)>], encoding: Encoding) -> Vec<f32> {
    let k = (nodes.len() as f64).sqrt().round() as usize;
    if k <= 1 || k * k != nodes.len() {
        return nodes.first().map_or_else(
            || vec![0f32; rti.width() * rti.height() * 3],
            |l| per_light_image(rti, l, encoding),
        );
    }
    let images: Vec<Vec<f32>> = nodes.iter().map(|l| per_light_image(rti, l, encoding)).collect();
    let (w, h) = (rti.width(), rti.height());
    let mut out = vec![0f32; w * h * 3];
    out.par_chunks_mut(w * 3).enumerate().for_each(|(y, dst)| {
        let (r0, fy) = grid_cell(y, h, k);
        for x in 0..w {
            let (c0, fx) = grid_cell(x, w, k);
            let wts = [
                ((r0, c0), (1.0 - fy) * (1.0 - fx)),
                ((r0, c0 + 1), (1.0 - fy) * fx),
                ((r0 + 1, c0), fy * (1.0 - fx)),
                ((r0 + 1, c0 + 1), fy * fx),
            ];
            for c in 0..3 {
                dst[x * 3 + c] = wts
                    .iter()
                    .map(|&((r, q), f)| f * images[r * k + q][(y * w + x) * 3 + c])
                    .sum();
            }
        }
    });
    out
}

/// The grid cell of pixel `i` of `n` along one axis of a K-node grid spanning the artwork
/// edge to edge: the lower node and the blend toward the next.
pub fn grid_cell(i: usize, n: usize, k: usize) -> (usize, f32) {
    let g = ((i as f64 + 0.5) / n as f64 * (k - 1) as f64).clamp(0.0, (k - 1) as f64);
    let lo = (g.floor() as usize).min(k - 2);
    (lo, (g - lo as f64) as f32)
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
