//! Per-light evaluation: every light evaluated at every pixel, clamped and decoded before
//! it is weighted and summed (`per-light`, and through it `reference`, the truth every
//! other method is measured against).
//!
//! The kernel runs pixels in lanes and lights in turn, in three builds chosen at run time
//! (those of [`super::fast::Build`]): AVX-512, sixteen pixels a step; AVX2 + FMA, eight;
//! portable, the same arithmetic lane by lane. Per light and pixel it is a dot product of
//! the basis (broadcast from the light) with the pixel's coefficients (held in registers),
//! a clamp at 0, the sRGB decode and a multiply-add of the light's colour — no tables per
//! light, so `reference`'s 10⁵ lights cost what 256 cost per light.
//!
//! The decode is a cubic per octave ([`Pieces`]), picked by the float's exponent bits with
//! a vector permute (the display kernel's trick): the value `x` (0..1 = full scale) is
//! shifted to `z = α·x + ½` with `α = ½ / 0.04045`, so that the knee of the sRGB curve
//! falls on `z = 1`, an octave boundary. The octave below, `z ∈ [½, 1)`, is the linear
//! segment (exact), each octave above a least-squares cubic fit to the relative error of
//! the power segment (worst relative error below [`MAX_DECODE_ERROR`], tested). Pixels
//! whose values could leave the fitted octaves (`x` above 660, or 10 for AVX2's eight
//! slots: bounded per pixel from its coefficients and the lights' largest basis values)
//! take the exact formula instead, so nothing is ever wrong, only slower.
//!
//! Each lane sums its lights in f32 over chunks of [`CHUNK`] lights and the chunks in
//! f64, so 10⁵ lights add no visible rounding.

use glam::DVec3;
use rayon::prelude::*;

use super::fast::Build;
use crate::color;
use crate::rti::pyramid::Window;
use crate::rti::{Encoding, Rti};

/// Lights summed in f32 before the sum moves to f64.
pub const CHUNK: usize = 256;
/// The decode's worst relative error against the sRGB formula (tested).
pub const MAX_DECODE_ERROR: f64 = 2e-4;
/// Pixels per lane group of the widest build; rows are padded to a multiple of it.
const LANES: usize = 16;
/// `α`: the knee of the sRGB curve (0.04045) maps to `z = 1`.
const ALPHA: f32 = 0.5 / 0.040_45;

/// Every light evaluated per pixel, clamped at 0, decoded from sRGB where the file is
/// encoded, weighted by `rgb / E_c` and summed: linear RGB, rows top-down. `lights` are
/// `(direction in the artwork frame, rgb / E_c)`; lights behind the artwork (z ≤ 0) or of
/// no colour are left out.
pub fn per_light_image(rti: &Rti, lights: &[(DVec3, DVec3)], encoding: Encoding) -> Vec<f32> {
    by_build(Build::best(), rti, &Window::whole(rti, 0), &[lights], encoding)
}

/// `per-light` across the artwork: each node of a K × K grid (`nodes.len()` = K², rows
/// from the top, [`super::grid::SumGrid::node_position`]) has its own lights, and each
/// pixel is the bilinear blend of its neighbouring nodes' per-light sums, blended as
/// [`super::grid::linear_image`] blends sums (per-light is linear in the lights'
/// strengths, so this is the per-light sum of the blended light set). K = 1 is
/// [`per_light_image`]; a node count that is not a square lights every pixel by the
/// first node.
pub fn per_light_grid(rti: &Rti, nodes: &[Vec<(DVec3, DVec3)>], encoding: Encoding) -> Vec<f32> {
    per_light_with(Build::best(), rti, nodes, encoding)
}

/// [`per_light_grid`] with a given build (one of [`Build::available`]; others run the
/// portable one), for tests and `vitrine bench per-light`.
pub fn per_light_with(
    build: Build,
    rti: &Rti,
    nodes: &[Vec<(DVec3, DVec3)>],
    encoding: Encoding,
) -> Vec<f32> {
    per_light_at(build, rti, &Window::whole(rti, 0), nodes, encoding)
}

/// [`per_light_with`] for `rti` holding the pixels of `at`, a window of a pyramid level
/// ([`crate::rti::pyramid`]): the grid's nodes blend by where those pixels lie on the
/// level, so a window relights exactly as those pixels of its whole level do.
pub fn per_light_at(
    build: Build,
    rti: &Rti,
    at: &Window,
    nodes: &[Vec<(DVec3, DVec3)>],
    encoding: Encoding,
) -> Vec<f32> {
    let nodes: Vec<&[(DVec3, DVec3)]> = nodes.iter().map(Vec::as_slice).collect();
    by_build(build, rti, at, &nodes, encoding)
}

/// [`per_light_at`] over borrowed light lists (no copy of a node's lights).
fn by_build(
    build: Build,
    rti: &Rti,
    at: &Window,
    nodes: &[&[(DVec3, DVec3)]],
    encoding: Encoding,
) -> Vec<f32> {
    let build = if Build::available().contains(&build) { build } else { Build::Portable };
    let srgb = encoding == Encoding::Srgb;
    if let Rti::Web(r) = rti {
        return grid_web(build, r, at, nodes, srgb);
    }
    match rti.basis().terms() {
        4 => grid_terms::<4>(build, rti, at, nodes, srgb),
        9 => grid_terms::<9>(build, rti, at, nodes, srgb),
        16 => grid_terms::<16>(build, rti, at, nodes, srgb),
        _ => grid_terms::<6>(build, rti, at, nodes, srgb),
    }
}

/// The grid cell of pixel `i` of `n` along one axis of a K-node grid spanning the artwork
/// edge to edge: the lower node and the blend toward the next.
pub fn grid_cell(i: usize, n: usize, k: usize) -> (usize, f32) {
    if k < 2 {
        return (0, 0.0);
    }
    let g = ((i as f64 + 0.5) / n as f64 * (k - 1) as f64).clamp(0.0, (k - 1) as f64);
    let lo = (g.floor() as usize).min(k - 2);
    (lo, (g - lo as f64) as f32)
}

/// How a file's values become light: one shared polynomial times a colour (LRGB, LUM,
/// JPEG-LRGB) or a polynomial per channel; decoded from sRGB or linear.
#[derive(Clone, Copy, PartialEq, Eq)]
struct Mode {
    shared: bool,
    srgb: bool,
}

/// One node's lights in front of the artwork, ready for the kernel: per light its `T`
/// basis values (times `α` where the kernel decodes per channel, so the shifted value
/// comes out of the dot product) and then its colour, `T + 3` floats a light.
struct LightSet {
    /// `T + 3` floats per light.
    data: Vec<f32>,
    /// Per term the largest |basis value| over the lights (unscaled): bounds a pixel's
    /// values for the range check.
    phi_max: Vec<f32>,
}

impl LightSet {
    fn new<const T: usize>(rti: &Rti, lights: &[(DVec3, DVec3)], mode: Mode) -> Self {
        let basis = rti.basis();
        let scale = if mode.srgb && !mode.shared { ALPHA } else { 1.0 };
        let mut data = Vec::new();
        let mut phi_max = vec![0f32; T];
        for (d, rgb) in lights.iter().filter(|(d, rgb)| d.z > 0.0 && *rgb != DVec3::ZERO) {
            let mut phi = [0f64; T];
            basis.eval(d.as_vec3(), &mut phi);
            for (m, v) in phi_max.iter_mut().zip(&phi) {
                *m = m.max(v.abs() as f32);
            }
            data.extend(phi.iter().map(|v| *v as f32 * scale));
            data.extend(rgb.as_vec3().to_array());
        }
        Self { data, phi_max }
    }

    fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
}

/// One row's pixels in planes (structure of arrays, padded to [`LANES`] with zeros): per
/// channel (one where shared) `T` coefficient planes on the 0..1 scale (the constant
/// term raised by `½ / (α·φ_const)` where the kernel decodes per channel, so the dot
/// product is already `z`), the colour planes (`α`·colour for shared sRGB, colour for
/// shared linear, unused otherwise), and per pixel the bound of its values' reach.
struct RowPixels {
    /// Padded width.
    wp: usize,
    /// `channels × T` planes of `wp`.
    coef: Vec<f32>,
    /// Three planes of `wp`.
    colour: Vec<f32>,
    /// Per pixel, `Σ_j |a_j| · (largest |φ_j| over every node's lights)` times the largest
    /// colour: no light gives this pixel a value above it.
    reach: Vec<f32>,
}

impl RowPixels {
    fn new<const T: usize>(rti: &Rti, y: usize, mode: Mode, phi_max: &[f32]) -> Self {
        let w = rti.width();
        let wp = w.div_ceil(LANES) * LANES;
        let channels = if mode.shared { 1 } else { 3 };
        let mut coef = vec![0f32; channels * T * wp];
        let mut colour = vec![0f32; 3 * wp];
        let mut reach = vec![0f32; wp];
        // The constant basis term (PTM's last, HSH's first) and its value.
        let k0 = match rti {
            Rti::Ptm(_) => 5,
            Rti::Hsh(_) | Rti::Web(_) => 0,
        };
        let phi0 = {
            let mut phi = [0f64; T];
            rti.basis().eval(glam::Vec3::Z, &mut phi);
            phi[k0] as f32
        };
        let lift = if mode.srgb && !mode.shared { 0.5 / (ALPHA * phi0) } else { 0.0 };
        // Dequantisation folded per term: value = byte · m + b on the 0..1 scale.
        let (m, b): (Vec<f32>, Vec<f32>) = match rti {
            Rti::Ptm(p) => (0..T)
                .map(|j| (p.scale[j] / 255.0, -(p.bias[j] as f32) * p.scale[j] / 255.0))
                .unzip(),
            Rti::Hsh(h) => (0..T).map(|j| (h.scale[j] / 255.0, h.bias[j])).unzip(),
            // Web RTIs take `grid_web`.
            Rti::Web(_) => (vec![0.0; T], vec![0.0; T]),
        };
        let (bytes, per, rgb): (&[u8], usize, &[u8]) = match rti {
            Rti::Ptm(p) => {
                let per = p.coeffs_per_pixel();
                let rgb =
                    if p.rgb.is_empty() { &[][..] } else { &p.rgb[y * w * 3..(y + 1) * w * 3] };
                (&p.coeffs[y * w * per..(y + 1) * w * per], per, rgb)
            }
            Rti::Hsh(h) => {
                let per = 3 * h.terms;
                (&h.data[y * w * per..(y + 1) * w * per], per, &[][..])
            }
            Rti::Web(_) => return Self { wp, coef, colour, reach },
        };
        for x in 0..w {
            let px = &bytes[x * per..(x + 1) * per];
            let col: [f32; 3] = if rgb.is_empty() {
                [1.0; 3]
            } else {
                std::array::from_fn(|c| rgb[x * 3 + c] as f32 / 255.0)
            };
            let mut bound = 0f32;
            for c in 0..channels {
                let mut reach_c = 0f32;
                for j in 0..T {
                    let v = px[c * T + j] as f32 * m[j] + b[j];
                    reach_c += v.abs() * phi_max[j];
                    coef[(c * T + j) * wp + x] = if j == k0 { v + lift } else { v };
                }
                bound = bound.max(reach_c);
            }
            let cmax = if mode.shared { col[0].max(col[1]).max(col[2]) } else { 1.0 };
            reach[x] = if bound.is_finite() { bound * cmax } else { f32::INFINITY };
            for c in 0..3 {
                colour[c * wp + x] = if mode.srgb { ALPHA * col[c] } else { col[c] };
            }
        }
        Self { wp, coef, colour, reach }
    }
}

/// [`by_build`] for a basis of `T` terms.
fn grid_terms<const T: usize>(
    build: Build,
    rti: &Rti,
    at: &Window,
    nodes: &[&[(DVec3, DVec3)]],
    srgb: bool,
) -> Vec<f32> {
    let mode = Mode { shared: matches!(rti, Rti::Ptm(p) if p.format.polynomials() == 1), srgb };
    let sets: Vec<LightSet> = nodes.iter().map(|l| LightSet::new::<T>(rti, l, mode)).collect();
    let mut phi_max = vec![0f32; T];
    for s in &sets {
        for (m, v) in phi_max.iter_mut().zip(&s.phi_max) {
            *m = m.max(*v);
        }
    }
    let pieces = Pieces::get();
    let live: Vec<bool> = sets.iter().map(|s| !s.is_empty()).collect();
    let wp = rti.width().div_ceil(LANES) * LANES;
    blend_nodes(
        at,
        rti.width(),
        rti.height(),
        wp,
        &live,
        |y| (RowPixels::new::<T>(rti, y, mode, &phi_max), vec![0f32; 3 * wp]),
        |(px, part), node, lo, hi, sums| {
            span_sums::<T>(build, px, lo, hi, &sets[node], mode, pieces, sums, part)
        },
    )
}

/// The K × K blend every per-light kernel shares, over the `w × h` pixels of window `at`
/// (nodes placed across its whole level): each row prepared once (`prepare(y)`),
/// then per span of columns between nodes and per corner node `span(row, node, lo, hi,
/// sums)` fills pixels `lo..hi` of `sums` (three planes of `wp`, f64) with that node's
/// per-light sums, blended bilinearly; nodes not `live` (no light) are skipped. A node
/// count that is not a square lights every pixel by the first node.
fn blend_nodes<R>(
    at: &Window,
    w: usize,
    h: usize,
    wp: usize,
    live: &[bool],
    prepare: impl Fn(usize) -> R + Sync,
    span: impl Fn(&mut R, usize, usize, usize, &mut [f64]) + Sync,
) -> Vec<f32> {
    let mut out = vec![0f32; w * h * 3];
    if w == 0 || h == 0 || live.is_empty() {
        return out;
    }
    let k = (live.len() as f64).sqrt().round() as usize;
    let k = if k * k == live.len() { k } else { 1 };
    // Columns' cells, and the spans of columns between neighbouring nodes (the whole row
    // for K = 1), the same for every row.
    let cells: Vec<(usize, f32)> =
        (0..w).map(|x| grid_cell(at.x0 + x, at.level_width.max(w), k)).collect();
    let mut spans: Vec<(usize, usize, usize)> = Vec::new();
    for (x, &(c, _)) in cells.iter().enumerate() {
        match spans.last_mut() {
            Some(last) if last.0 == c => last.2 = x + 1,
            _ => spans.push((c, x, x + 1)),
        }
    }
    let corners: &[(usize, usize)] =
        if k == 1 { &[(0, 0)] } else { &[(0, 0), (0, 1), (1, 0), (1, 1)] };
    out.par_chunks_mut(w * 3).enumerate().for_each(|(y, dst)| {
        let mut row = prepare(y);
        let mut sums = vec![0f64; 3 * wp];
        if k == 1 {
            if live[0] {
                span(&mut row, 0, 0, w, &mut sums);
                for (x, d) in dst.chunks_exact_mut(3).enumerate() {
                    for (c, v) in d.iter_mut().enumerate() {
                        *v = sums[c * wp + x] as f32;
                    }
                }
            }
            return;
        }
        let (r0, fy) = grid_cell(at.y0 + y, at.level_height.max(h), k);
        let mut acc = vec![0f64; 3 * wp];
        for &(c0, lo, hi) in &spans {
            for &(dr, dc) in corners {
                let node = (r0 + dr) * k + c0 + dc;
                let wy = if dr == 0 { 1.0 - fy } else { fy };
                if !live[node] || wy == 0.0 {
                    continue;
                }
                span(&mut row, node, lo, hi, &mut sums);
                for (x, &(_, fx)) in cells.iter().enumerate().take(hi).skip(lo) {
                    let wgt = ((if dc == 0 { 1.0 - fx } else { fx }) * wy) as f64;
                    for c in 0..3 {
                        acc[c * wp + x] += wgt * sums[c * wp + x];
                    }
                }
            }
        }
        for (x, d) in dst.chunks_exact_mut(3).enumerate() {
            for (c, v) in d.iter_mut().enumerate() {
                *v = acc[c * wp + x] as f32;
            }
        }
    });
    out
}

/// Per-light for Relight's web format ([`crate::rti::web`]): no shared basis, so each
/// light carries its weights per channel and plane ([`crate::rti::web::WebModel::weights`])
/// and each pixel's value per channel is their dot product with its plane bytes, then the
/// same clamp, decode (the kernel's cubic pieces where they hold, else the formula) and
/// weighting as the SIMD kernel's; pixels in a row's span run in the inner loop.
fn grid_web(
    build: Build,
    rti: &crate::rti::WebRti,
    at: &Window,
    nodes: &[&[(DVec3, DVec3)]],
    srgb: bool,
) -> Vec<f32> {
    let p = rti.planes();
    let lrgb = rti.model.has_rgb();
    // Each channel's planes (those its weights can reach: a third for rgb).
    let idx: [Vec<usize>; 3] = std::array::from_fn(|c| rti.model.channel_planes(c));
    let idx_ref: [&[usize]; 3] = std::array::from_fn(|c| idx[c].as_slice());
    // Per light: c0 (3), each channel's weights over its planes, colour (3).
    let sets: Vec<Vec<f32>> = nodes
        .iter()
        .map(|lights| {
            let mut data = Vec::new();
            for (d, rgb) in lights.iter().filter(|(d, rgb)| d.z > 0.0 && *rgb != DVec3::ZERO) {
                let (c0, w) =
                    crate::rti::web::dot_weights(&rti.model.weights(d.as_vec3()), DVec3::ONE);
                data.extend(c0);
                for (wc, ic) in w.iter().zip(&idx) {
                    data.extend(ic.iter().map(|&i| wc[i]));
                }
                data.extend(rgb.as_vec3().to_array());
            }
            data
        })
        .collect();
    let stride = 6 + idx.iter().map(Vec::len).sum::<usize>();
    let live: Vec<bool> = sets.iter().map(|s| !s.is_empty()).collect();
    let w = rti.width;
    let wp = w.div_ceil(WEB_LANES) * WEB_LANES;
    let pieces = Pieces::get();
    // The AVX2 lanes for the AVX2 and AVX-512 builds (`by_build` checked the CPU runs it).
    let avx2 = build != Build::Portable && Build::available().contains(&Build::Avx2);
    blend_nodes(
        at,
        w,
        rti.height,
        wp,
        &live,
        |y| {
            // Per block of WEB_LANES pixels, each plane's bytes as floats:
            // `blocks[b·p + i][lane]`.
            let mut blocks = vec![[0f32; WEB_LANES]; wp / WEB_LANES * p];
            for x in 0..w {
                let (b, lane) = (x / WEB_LANES, x % WEB_LANES);
                for (i, v) in rti.pixel(x, y).iter().enumerate() {
                    blocks[b * p + i][lane] = *v as f32;
                }
            }
            blocks
        },
        |blocks, node, lo, hi, sums| {
            for c in 0..3 {
                sums[c * wp + lo..c * wp + hi].fill(0.0);
            }
            for b in lo / WEB_LANES..hi.div_ceil(WEB_LANES) {
                let planes = &blocks[b * p..(b + 1) * p];
                for chunk in sets[node].chunks(CHUNK * stride) {
                    let mut acc = [[0f32; WEB_LANES]; 3];
                    #[cfg(target_arch = "x86_64")]
                    if avx2 {
                        // SAFETY: the CPU runs AVX2 and FMA (`Build::available`).
                        unsafe {
                            web_lanes_avx2(planes, chunk, idx_ref, lrgb, srgb, pieces, &mut acc)
                        };
                    } else {
                        web_lanes(planes, chunk, idx_ref, lrgb, srgb, pieces, &mut acc);
                    }
                    #[cfg(not(target_arch = "x86_64"))]
                    {
                        let _ = avx2;
                        web_lanes(planes, chunk, idx_ref, lrgb, srgb, pieces, &mut acc);
                    }
                    for (c, a) in acc.iter().enumerate() {
                        for (lane, v) in a.iter().enumerate() {
                            sums[c * wp + b * WEB_LANES + lane] += *v as f64;
                        }
                    }
                }
            }
        },
    )
}

/// Pixels a step of the web-format per-light kernel.
const WEB_LANES: usize = 8;

/// [`web_lanes`] in AVX2 and FMA: the planes held in registers (up to 32; more take the
/// portable loop), the decode's cubic picked per lane by a permute of the eight-slot
/// table, as the PTM kernel's AVX2 build does; a block with a lane past the table's
/// octaves decodes all its lanes by the formula.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
fn web_lanes_avx2(
    planes: &[[f32; WEB_LANES]],
    lights: &[f32],
    idx: [&[usize]; 3],
    lrgb: bool,
    srgb: bool,
    pieces: &Pieces,
    acc: &mut [[f32; WEB_LANES]; 3],
) {
    use std::arch::x86_64::*;
    const MOST: usize = 32;
    let p = planes.len();
    if p > MOST || idx.iter().any(|ic| ic.iter().any(|&i| i >= p)) {
        return web_lanes(planes, lights, idx, lrgb, srgb, pieces, acc);
    }
    // SAFETY (every load and store below): each pointer is to eight f32 of an array of
    // eight ([f32; WEB_LANES]) or of the table's eight slots.
    let load = |v: &[f32; WEB_LANES]| unsafe { _mm256_loadu_ps(v.as_ptr()) };
    let zero = _mm256_setzero_ps();
    let mut pl = [zero; MOST];
    for (r, v) in pl.iter_mut().zip(&planes[..p]) {
        *r = load(v);
    }
    let table: [__m256; 4] = std::array::from_fn(|j| load(&pieces.p8[j]));
    let decode = |z: __m256| {
        let idx = _mm256_srli_epi32::<23>(_mm256_castps_si256(z));
        let mut d = _mm256_permutevar8x32_ps(table[3], idx);
        d = _mm256_fmadd_ps(d, z, _mm256_permutevar8x32_ps(table[2], idx));
        d = _mm256_fmadd_ps(d, z, _mm256_permutevar8x32_ps(table[1], idx));
        _mm256_fmadd_ps(d, z, _mm256_permutevar8x32_ps(table[0], idx))
    };
    let (half, limit) = (_mm256_set1_ps(0.5), _mm256_set1_ps(Pieces::Z_LIMIT_8));
    let (shift, inv) = (_mm256_set1_ps(ALPHA / 255.0), _mm256_set1_ps(1.0 / 255.0));
    let mut a: [__m256; 3] = std::array::from_fn(|c| load(&acc[c]));
    let n = idx[0].len() + idx[1].len() + idx[2].len();
    let stride = n + 6;
    for light in lights.chunks_exact(stride) {
        let mut at = 3;
        for c in 0..3 {
            let mut z = _mm256_set1_ps(light[c]);
            for (&i, wi) in idx[c].iter().zip(&light[at..at + idx[c].len()]) {
                z = _mm256_fmadd_ps(_mm256_set1_ps(*wi), pl[i], z);
            }
            at += idx[c].len();
            if lrgb {
                z = _mm256_mul_ps(z, _mm256_mul_ps(pl[c], inv));
            }
            let z = _mm256_max_ps(z, zero);
            let v = if srgb {
                let zz = _mm256_fmadd_ps(z, shift, half);
                if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(zz, limit)) == 0xff {
                    decode(zz)
                } else {
                    let mut lanes = [0f32; WEB_LANES];
                    // SAFETY: eight f32.
                    unsafe { _mm256_storeu_ps(lanes.as_mut_ptr(), z) };
                    for x in lanes.iter_mut() {
                        *x = color::srgb_to_linear(*x / 255.0);
                    }
                    load(&lanes)
                }
            } else {
                _mm256_mul_ps(z, inv)
            };
            a[c] = _mm256_fmadd_ps(v, _mm256_set1_ps(light[3 + n + c]), a[c]);
        }
    }
    for (c, out) in acc.iter_mut().enumerate() {
        // SAFETY: eight f32.
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), a[c]) };
    }
}

/// One block of [`WEB_LANES`] pixels (`planes[i]`: plane `i`'s values) under `lights`
/// (per light `c0` (3), each channel's weights over its planes `idx[c]`, colour (3)), added into
/// `acc` per channel: each light's dot product, the colour for `lrgb`, the clamp at 0,
/// the decode (the cubic pieces where every lane is within them, else the formula) and
/// the light's colour.
#[inline(always)]
fn web_lanes(
    planes: &[[f32; WEB_LANES]],
    lights: &[f32],
    idx: [&[usize]; 3],
    lrgb: bool,
    srgb: bool,
    pieces: &Pieces,
    acc: &mut [[f32; WEB_LANES]; 3],
) {
    let n = idx[0].len() + idx[1].len() + idx[2].len();
    for light in lights.chunks_exact(n + 6) {
        let (c0, rest) = light.split_at(3);
        let (wts, colour) = rest.split_at(n);
        let mut at = 0;
        for c in 0..3 {
            let mut z = [c0[c]; WEB_LANES];
            for (&i, wi) in idx[c].iter().zip(&wts[at..at + idx[c].len()]) {
                let Some(pl) = planes.get(i) else { continue };
                for l in 0..WEB_LANES {
                    z[l] = wi.mul_add(pl[l], z[l]);
                }
            }
            at += idx[c].len();
            if lrgb {
                for l in 0..WEB_LANES {
                    z[l] *= planes[c][l] * (1.0 / 255.0);
                }
            }
            let mut v = [0f32; WEB_LANES];
            if srgb {
                let mut fits = true;
                for l in 0..WEB_LANES {
                    v[l] = ALPHA * (z[l].max(0.0) * (1.0 / 255.0)) + 0.5;
                    fits &= v[l] < Pieces::Z_LIMIT_16;
                }
                for x in v.iter_mut() {
                    *x = if fits {
                        pieces.eval(*x)
                    } else {
                        color::srgb_to_linear((*x - 0.5) / ALPHA)
                    };
                }
            } else {
                for l in 0..WEB_LANES {
                    v[l] = z[l].max(0.0) * (1.0 / 255.0);
                }
            }
            for l in 0..WEB_LANES {
                acc[c][l] = v[l].mul_add(colour[c], acc[c][l]);
            }
        }
    }
}

/// The per-light sums of pixels `lo..hi` of a row under one light set into `sums` (three
/// planes of the row's padded width, f64; lanes of the same lane groups outside `lo..hi`
/// get sums too, which callers ignore), by `build`, in chunks of [`CHUNK`] lights through
/// `part`.
#[allow(clippy::too_many_arguments)]
fn span_sums<const T: usize>(
    build: Build,
    px: &RowPixels,
    lo: usize,
    hi: usize,
    set: &LightSet,
    mode: Mode,
    pieces: &Pieces,
    sums: &mut [f64],
    part: &mut [f32],
) {
    let wp = px.wp;
    for c in 0..3 {
        sums[c * wp + lo..c * wp + hi].fill(0.0);
    }
    let stride = T + 3;
    // Lane groups covering lo..hi, aligned to LANES (the planes are padded).
    let g0 = lo / LANES * LANES;
    let g1 = hi.div_ceil(LANES) * LANES;
    let fits =
        |x: usize, n: usize, limit: f32| px.reach[x..x + n].iter().all(|r| ALPHA * r + 0.5 < limit);
    for chunk in set.data.chunks(CHUNK * stride) {
        let mut x = g0;
        while x < g1 {
            let n = match build {
                #[cfg(target_arch = "x86_64")]
                Build::Avx512 if x + LANES <= g1 && fits(x, LANES, Pieces::Z_LIMIT_16) => {
                    // SAFETY: the build is one this CPU runs (checked by the caller); the
                    // kernel checks its lanes against the planes.
                    unsafe { lanes_avx512::<T>(px, x, chunk, mode, pieces, part) };
                    LANES
                }
                #[cfg(target_arch = "x86_64")]
                Build::Avx2 | Build::Avx512 if fits(x, 8, Pieces::Z_LIMIT_8) => {
                    // SAFETY: as above.
                    unsafe { lanes_avx2::<T>(px, x, chunk, mode, pieces, part) };
                    8
                }
                _ => {
                    let exact = !fits(x, 8, Pieces::Z_LIMIT_16);
                    lanes_portable::<T, 8>(px, x, chunk, mode, pieces, part, exact);
                    8
                }
            };
            add_part(part, sums, x, n, wp);
            x += n;
        }
    }
}

/// `part`'s lanes `x..x + n` (three planes of `wp`) added into `sums`.
fn add_part(part: &[f32], sums: &mut [f64], x: usize, n: usize, wp: usize) {
    for c in 0..3 {
        for i in x..x + n {
            sums[c * wp + i] += part[c * wp + i] as f64;
        }
    }
}

/// The decode's pieces: per octave of `z` the cubic's four coefficients, in the slot its
/// float's biased exponent selects — `exponent & 15` (sixteen slots: octaves 2⁻¹ … 2¹²)
/// and `exponent & 7` (eight: 2⁻¹ … 2⁶, AVX2's one-register permute).
struct Pieces {
    /// `c[j][exponent & 15]` of `z^j`.
    p16: [[f32; 16]; 4],
    /// `c[j][exponent & 7]`.
    p8: [[f32; 8]; 4],
}

impl Pieces {
    /// `z` below this stays in the sixteen-slot table's octaves.
    const Z_LIMIT_16: f32 = 8192.0;
    /// And in the eight-slot table's.
    const Z_LIMIT_8: f32 = 128.0;

    /// The pieces, fitted once per process (about 0.1 ms: a tiny image must not pay it
    /// per frame).
    fn get() -> &'static Self {
        static PIECES: std::sync::OnceLock<Pieces> = std::sync::OnceLock::new();
        PIECES.get_or_init(Self::new)
    }

    fn new() -> Self {
        let mut p16 = [[0f32; 16]; 4];
        let mut p8 = [[0f32; 8]; 4];
        for e in -1i32..=12 {
            let c = octave_cubic(e);
            let exp = (127 + e) as usize;
            for j in 0..4 {
                p16[j][exp & 15] = c[j] as f32;
                if e <= 6 {
                    p8[j][exp & 7] = c[j] as f32;
                }
            }
        }
        Self { p16, p8 }
    }

    /// The decode of `z` by the sixteen-slot table (the portable build's, scalar).
    #[inline(always)]
    fn eval(&self, z: f32) -> f32 {
        let s = ((z.to_bits() >> 23) & 15) as usize;
        let p = &self.p16;
        ((p[3][s] * z + p[2][s]) * z + p[1][s]) * z + p[0][s]
    }
}

/// The decode as a function of the shifted value `z = α·x + ½` (`z ≥ ½`).
fn decode_of_z(z: f64) -> f64 {
    let x = (z - 0.5) / ALPHA as f64;
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// The cubic in `z` over the octave `[2^e, 2^(e+1))`: the linear segment exactly for
/// `e = −1`, else the least-squares fit of the relative error at 257 points (in
/// `u = z / 2^e`, then scaled to `z`).
fn octave_cubic(e: i32) -> [f64; 4] {
    let a = 2f64.powi(e);
    if e < 0 {
        let s = 1.0 / (ALPHA as f64 * 12.92);
        return [-0.5 * s, s, 0.0, 0.0];
    }
    // Normal equations of the weighted fit in u ∈ [1, 2].
    let mut m = [[0f64; 5]; 4];
    for i in 0..=256 {
        let u = 1.0 + i as f64 / 256.0;
        let f = decode_of_z(u * a);
        let wgt = 1.0 / (f * f);
        let pw = [1.0, u, u * u, u * u * u];
        for r in 0..4 {
            for c in 0..4 {
                m[r][c] += wgt * pw[r] * pw[c];
            }
            m[r][4] += wgt * pw[r] * f;
        }
    }
    let c = solve4(m);
    [c[0], c[1] / a, c[2] / (a * a), c[3] / (a * a * a)]
}

/// Gaussian elimination with partial pivoting on an augmented 4 × 5 system.
#[allow(clippy::needless_range_loop)] // rows and columns: the indices are the layout
fn solve4(mut m: [[f64; 5]; 4]) -> [f64; 4] {
    for col in 0..4 {
        let piv = (col..4).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()));
        m.swap(col, piv.unwrap_or(col));
        for r in 0..4 {
            if r != col && m[col][col] != 0.0 {
                let f = m[r][col] / m[col][col];
                for c in col..5 {
                    m[r][c] -= f * m[col][c];
                }
            }
        }
    }
    std::array::from_fn(|r| if m[r][r] != 0.0 { m[r][4] / m[r][r] } else { 0.0 })
}

/// The portable build over `N` lanes from `x`: the kernel's arithmetic lane by lane
/// (`exact`: the sRGB formula instead of the pieces, for pixels out of their range).
#[allow(clippy::needless_range_loop)] // lanes and terms: the indices are the layout
fn lanes_portable<const T: usize, const N: usize>(
    px: &RowPixels,
    x: usize,
    chunk: &[f32],
    mode: Mode,
    pieces: &Pieces,
    part: &mut [f32],
    exact: bool,
) {
    let wp = px.wp;
    let stride = T + 3;
    let decode = |z: f32| {
        if exact {
            color::srgb_to_linear((z - 0.5) / ALPHA)
        } else {
            pieces.eval(z)
        }
    };
    let plane = |c: usize, j: usize| -> [f32; N] {
        std::array::from_fn(|i| px.coef[(c * T + j) * wp + x + i])
    };
    let mut acc = [[0f32; N]; 3];
    if mode.shared {
        let a: [[f32; N]; T] = std::array::from_fn(|j| plane(0, j));
        let col: [[f32; N]; 3] =
            std::array::from_fn(|c| std::array::from_fn(|i| px.colour[c * wp + x + i]));
        for l in chunk.chunks_exact(stride) {
            for i in 0..N {
                let mut v = 0f32;
                for j in 0..T {
                    v += a[j][i] * l[j];
                }
                let v = v.max(0.0);
                for c in 0..3 {
                    let d = if mode.srgb { decode(col[c][i] * v + 0.5) } else { v };
                    acc[c][i] += d * l[T + c];
                }
            }
        }
        if !mode.srgb {
            for c in 0..3 {
                for i in 0..N {
                    acc[c][i] *= col[c][i];
                }
            }
        }
    } else {
        for c in 0..3 {
            let a: [[f32; N]; T] = std::array::from_fn(|j| plane(c, j));
            for l in chunk.chunks_exact(stride) {
                for i in 0..N {
                    let mut v = 0f32;
                    for j in 0..T {
                        v += a[j][i] * l[j];
                    }
                    let d = if mode.srgb { decode(v.max(0.5)) } else { v.max(0.0) };
                    acc[c][i] += d * l[T + c];
                }
            }
        }
    }
    for c in 0..3 {
        part[c * wp + x..c * wp + x + N].copy_from_slice(&acc[c]);
    }
}

/// The AVX2 + FMA build: eight pixels from `x`.
#[allow(clippy::needless_range_loop)] // lanes and terms: the indices are the layout
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn lanes_avx2<const T: usize>(
    px: &RowPixels,
    x: usize,
    chunk: &[f32],
    mode: Mode,
    pieces: &Pieces,
    part: &mut [f32],
) {
    use std::arch::x86_64::*;
    let wp = px.wp;
    let stride = T + 3;
    assert!(x + 8 <= wp && px.coef.len() >= (if mode.shared { 1 } else { 3 }) * T * wp);
    assert!(part.len() >= 3 * wp && px.colour.len() >= 3 * wp);
    // SAFETY (every load below): indices are within the planes, checked above.
    let load = |v: &[f32], i: usize| unsafe { _mm256_loadu_ps(v.as_ptr().add(i)) };
    let p: [__m256; 4] = std::array::from_fn(|j| load(&pieces.p8[j], 0));
    let half = _mm256_set1_ps(0.5);
    let zero = _mm256_setzero_ps();
    let decode = |z: __m256| {
        let idx = _mm256_srli_epi32::<23>(_mm256_castps_si256(z));
        let mut d = _mm256_permutevar8x32_ps(p[3], idx);
        d = _mm256_fmadd_ps(d, z, _mm256_permutevar8x32_ps(p[2], idx));
        d = _mm256_fmadd_ps(d, z, _mm256_permutevar8x32_ps(p[1], idx));
        _mm256_fmadd_ps(d, z, _mm256_permutevar8x32_ps(p[0], idx))
    };
    let mut acc = [zero; 3];
    if mode.shared {
        let a: [__m256; T] = std::array::from_fn(|j| load(&px.coef, j * wp + x));
        let col: [__m256; 3] = std::array::from_fn(|c| load(&px.colour, c * wp + x));
        for l in chunk.chunks_exact(stride) {
            let mut v = _mm256_mul_ps(a[0], _mm256_set1_ps(l[0]));
            for j in 1..T {
                v = _mm256_fmadd_ps(a[j], _mm256_set1_ps(l[j]), v);
            }
            let v = _mm256_max_ps(v, zero);
            for c in 0..3 {
                let d = if mode.srgb { decode(_mm256_fmadd_ps(col[c], v, half)) } else { v };
                acc[c] = _mm256_fmadd_ps(d, _mm256_set1_ps(l[T + c]), acc[c]);
            }
        }
        if !mode.srgb {
            for c in 0..3 {
                acc[c] = _mm256_mul_ps(acc[c], col[c]);
            }
        }
    } else {
        for c in 0..3 {
            let a: [__m256; T] = std::array::from_fn(|j| load(&px.coef, (c * T + j) * wp + x));
            for l in chunk.chunks_exact(stride) {
                let mut v = _mm256_mul_ps(a[0], _mm256_set1_ps(l[0]));
                for j in 1..T {
                    v = _mm256_fmadd_ps(a[j], _mm256_set1_ps(l[j]), v);
                }
                let d =
                    if mode.srgb { decode(_mm256_max_ps(v, half)) } else { _mm256_max_ps(v, zero) };
                acc[c] = _mm256_fmadd_ps(d, _mm256_set1_ps(l[T + c]), acc[c]);
            }
        }
    }
    for c in 0..3 {
        // SAFETY: within `part`, checked above.
        unsafe { _mm256_storeu_ps(part.as_mut_ptr().add(c * wp + x), acc[c]) };
    }
}

/// The AVX-512 build: sixteen pixels from `x`.
#[allow(clippy::needless_range_loop)] // lanes and terms: the indices are the layout
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn lanes_avx512<const T: usize>(
    px: &RowPixels,
    x: usize,
    chunk: &[f32],
    mode: Mode,
    pieces: &Pieces,
    part: &mut [f32],
) {
    use std::arch::x86_64::*;
    let wp = px.wp;
    let stride = T + 3;
    assert!(x + 16 <= wp && px.coef.len() >= (if mode.shared { 1 } else { 3 }) * T * wp);
    assert!(part.len() >= 3 * wp && px.colour.len() >= 3 * wp);
    // SAFETY (every load below): indices are within the planes, checked above.
    let load = |v: &[f32], i: usize| unsafe { _mm512_loadu_ps(v.as_ptr().add(i)) };
    let p: [__m512; 4] = std::array::from_fn(|j| load(&pieces.p16[j], 0));
    let half = _mm512_set1_ps(0.5);
    let zero = _mm512_setzero_ps();
    let decode = |z: __m512| {
        let idx = _mm512_srli_epi32::<23>(_mm512_castps_si512(z));
        let mut d = _mm512_permutexvar_ps(idx, p[3]);
        d = _mm512_fmadd_ps(d, z, _mm512_permutexvar_ps(idx, p[2]));
        d = _mm512_fmadd_ps(d, z, _mm512_permutexvar_ps(idx, p[1]));
        _mm512_fmadd_ps(d, z, _mm512_permutexvar_ps(idx, p[0]))
    };
    let mut acc = [zero; 3];
    if mode.shared {
        let a: [__m512; T] = std::array::from_fn(|j| load(&px.coef, j * wp + x));
        let col: [__m512; 3] = std::array::from_fn(|c| load(&px.colour, c * wp + x));
        for l in chunk.chunks_exact(stride) {
            let mut v = _mm512_mul_ps(a[0], _mm512_set1_ps(l[0]));
            for j in 1..T {
                v = _mm512_fmadd_ps(a[j], _mm512_set1_ps(l[j]), v);
            }
            let v = _mm512_max_ps(v, zero);
            for c in 0..3 {
                let d = if mode.srgb { decode(_mm512_fmadd_ps(col[c], v, half)) } else { v };
                acc[c] = _mm512_fmadd_ps(d, _mm512_set1_ps(l[T + c]), acc[c]);
            }
        }
        if !mode.srgb {
            for c in 0..3 {
                acc[c] = _mm512_mul_ps(acc[c], col[c]);
            }
        }
    } else {
        for c in 0..3 {
            let a: [__m512; T] = std::array::from_fn(|j| load(&px.coef, (c * T + j) * wp + x));
            for l in chunk.chunks_exact(stride) {
                let mut v = _mm512_mul_ps(a[0], _mm512_set1_ps(l[0]));
                for j in 1..T {
                    v = _mm512_fmadd_ps(a[j], _mm512_set1_ps(l[j]), v);
                }
                let d =
                    if mode.srgb { decode(_mm512_max_ps(v, half)) } else { _mm512_max_ps(v, zero) };
                acc[c] = _mm512_fmadd_ps(d, _mm512_set1_ps(l[T + c]), acc[c]);
            }
        }
    }
    for c in 0..3 {
        // SAFETY: within `part`, checked above.
        unsafe { _mm512_storeu_ps(part.as_mut_ptr().add(c * wp + x), acc[c]) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pieces_follow_the_decode() {
        let p = Pieces::new();
        let mut worst = 0f64;
        // x from 0 to 600 (z to 7400), dense near the knee and in every octave.
        for i in 0..=400_000 {
            let x = if i <= 200_000 {
                i as f64 / 100_000.0
            } else {
                2.0 + (i - 200_000) as f64 * 0.003
            };
            let z = (ALPHA as f64 * x + 0.5) as f32;
            let exact = decode_of_z(z as f64);
            let err = (p.eval(z) as f64 - exact).abs() / exact.max(1e-4);
            worst = worst.max(err);
        }
        assert!(worst < MAX_DECODE_ERROR, "{worst}");
        assert!(worst > 1e-6, "{worst}"); // the fit's error is real, not the formula's
                                          // The eight-slot table agrees with the sixteen where both are fitted.
        for e in -1i32..=6 {
            let exp = (127 + e) as usize;
            for j in 0..4 {
                assert_eq!(p.p8[j][exp & 7], p.p16[j][exp & 15]);
            }
        }
    }

    #[test]
    fn cells_cover_the_axis() {
        assert_eq!(grid_cell(0, 10, 1), (0, 0.0));
        assert_eq!(grid_cell(0, 10, 3).0, 0);
        assert_eq!(grid_cell(9, 10, 3).0, 1);
        let (c, f) = grid_cell(4, 10, 3); // pixel centre 4.5 of 10: node 1 at 5
        assert_eq!(c, 0);
        assert!((f - 0.9).abs() < 1e-6, "{f}");
    }
}
