//! The display kernel for LRGB PTMs (the common museum file): coefficient bytes to RGBA in
//! one pass — Eq. 3's three sums, times the colour bytes, then exposure, the filmic curve
//! and sRGB.
//!
//! The file's interleaved bytes (six coefficients, then three colours per pixel) are laid
//! out once per artwork in planes ([`LrgbPlanes`]), as the GPU path uploads them once, so
//! that a SIMD step loads each plane's bytes for its pixels without shuffles. Three
//! builds, chosen at run time ([`Build`]):
//! - AVX-512 (F, BW, VNNI), sixteen pixels per step: the sums as 16-bit integer dot
//!   products (`vpdpwssd`, two terms per instruction, the offset riding in the
//!   accumulator and a power-of-two scale, so no float rescaling), the tone curve as cubic
//!   pieces selected by vector permutes (table gathers cost more than all the
//!   arithmetic);
//! - AVX2 + FMA, eight pixels per step: the same integer sums (`vpmaddwd`) and the display
//!   tables by gathers;
//! - portable: float sums and the display tables, per pixel.
//!
//! The integer sums quantise each channel's six weights to 16 bits of its largest (15 to
//! 16 for AVX-512's power-of-two scale): an error of at most `6·255/2 / 16384` of that
//! weight, far below a display level. All builds agree with the tables to one level
//! (tested).
//!
//! Measured (`vitrine bench relight`, 4096² on the 2-core Xeon of this project, five
//! runs): 0.72–0.76 ns per pixel against 0.53–0.57 for a bare pass over the same planes
//! (median ratio per run 1.26–1.38; a bare pass over the file's interleaved bytes takes
//! 0.91–1.03). On one thread in cache: AVX-512 0.8–1.3, AVX2 1.6–2.1, portable 14–20 ns
//! per pixel.

use rayon::prelude::*;

use super::tone::{DisplayLut, LUT_SIZE};
use super::weights::Weights;
use crate::rti::Rti;

/// Pixels per widest SIMD step; plane rows are padded to a multiple of it.
const LANES: usize = 16;

/// A table padded by three bytes, so a four-byte gather at any index stays inside.
type GatherLut = [u8; LUT_SIZE + 4];

/// Cubic pieces standing in for a display table where table gathers are slow (AVX-512):
/// the curve over `v = t / t_max`, one cubic per octave in the mantissa `m` ∈ [1, 2) of
/// `v = m·2^e`, for the sixteen octaves below white (below them the curve is under 0.1
/// level: black). The exponent and mantissa come out of the float in one instruction
/// each and sixteen pieces sit in one register per coefficient. Worst error about a
/// quarter level on the tone curves here, so the bytes agree with the table's to one
/// level.
const PIECES: usize = 16;

/// Per channel the pieces' coefficients, `coef[j][slot]` for `m^j` (see [`slot`]).
type Pieces = [[f32; PIECES]; 4];

/// Which build of the kernel runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Build {
    /// AVX-512 F, BW and VNNI: sixteen pixels per step, `vpdpwssd` sums, cubic tone pieces.
    Avx512,
    /// AVX2 and FMA: eight pixels per step, `vpmaddwd` sums, table gathers.
    Avx2,
    /// Any CPU: float sums and the tables, per pixel.
    Portable,
}

impl Build {
    /// The fastest build this CPU runs.
    pub fn best() -> Self {
        Self::available()[0]
    }

    /// The builds this CPU runs, fastest first (the portable one always).
    pub fn available() -> Vec<Self> {
        let mut out = Vec::new();
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx512f") && has!("avx512bw") && has!("avx512vnni") {
                out.push(Self::Avx512);
            }
            if has!("avx2") && has!("fma") {
                out.push(Self::Avx2);
            }
        }
        out.push(Self::Portable);
        out
    }
}

/// Everything the kernel reads besides the pixels, as fixed-size arrays (no bounds checks
/// in the loop).
pub struct LrgbKernel {
    /// Per channel the six weights in eight lanes (two zero), and the offsets (the GPU
    /// path's and [`relight_pixel`]'s form).
    pub(crate) w8: [[f32; 8]; 3],
    /// Per channel the offset `c0` of the dot product (the fourth lane zero).
    pub(crate) c0: [f32; 4],
    /// Per channel the display-table scale, the colour byte's 1/255 included.
    pub(crate) inv: [f32; 4],
    /// Per channel the display table's bytes ([`DisplayLut::table`]).
    pub(crate) lut: [[u8; LUT_SIZE]; 3],
    /// The portable build's form: weights and offsets times `inv`, so a channel's table
    /// index is `√(max(0, t·rgb))`.
    wi: [[f32; 6]; 3],
    ci: [f32; 3],
    /// The AVX2 build's integer weights, per channel three pairs `(w_2k, w_2k+1)` of 16
    /// bits packed as one i32 (the low half first, as `vpmaddwd` reads them), and the
    /// factor from the integer sum to the table-index form (`wi`).
    wp: [[i32; 3]; 3],
    to_index: [f32; 3],
    gather: [GatherLut; 3],
    /// The AVX-512 build's: pairs of weights scaled by `2^K / white` and the offset in the
    /// same units (so `(sum + offset)·rgb` is `2^K` at white and needs no float scaling:
    /// the power of two only moves the octaves), `K` per channel, and the pieces with
    /// their slots turned by `K`.
    wq: [[i32; 3]; 3],
    cq: [i32; 3],
    kq: [i32; 3],
    pieces: [Pieces; 3],
}

impl LrgbKernel {
    /// `None` unless the weights are a PTM's six terms.
    pub fn new(weights: &Weights, luts: &[DisplayLut; 3]) -> Option<Box<Self>> {
        let mut k = Box::new(Self {
            w8: [[0.0; 8]; 3],
            c0: [weights.c0[0], weights.c0[1], weights.c0[2], 0.0],
            inv: [0.0; 4],
            lut: [[0; LUT_SIZE]; 3],
            wi: [[0.0; 6]; 3],
            ci: [0.0; 3],
            wp: [[0; 3]; 3],
            to_index: [0.0; 3],
            gather: [[0; LUT_SIZE + 4]; 3],
            wq: [[0; 3]; 3],
            cq: [0; 3],
            kq: [0; 3],
            pieces: [[[0.0; PIECES]; 4]; 3],
        });
        // The table index runs to N − 1 = √((N − 1)² · t/t_max): white is (N − 1)².
        let unit = 1.0 / ((LUT_SIZE - 1) * (LUT_SIZE - 1)) as f32;
        for (c, lut) in luts.iter().enumerate() {
            let w = <[f32; 6]>::try_from(&weights.w[c][..]).ok()?;
            let table = lut.table.get(..LUT_SIZE)?;
            k.w8[c][..6].copy_from_slice(&w);
            k.inv[c] = lut.inv * (1.0 / 255.0);
            k.lut[c].copy_from_slice(table);
            k.wi[c] = w.map(|v| v * k.inv[c]);
            k.ci[c] = weights.c0[c] * k.inv[c];
            // 16-bit weights, scaled so the largest is ±32767 (all zero: any scale).
            let big = w.iter().fold(0f32, |m, v| if v.is_finite() { m.max(v.abs()) } else { m });
            let scale = if big > 0.0 { 32767.0 / big } else { 1.0 };
            k.wp[c] = pairs(w.map(|v| v * scale));
            k.to_index[c] = k.inv[c] / scale;
            k.gather[c][..LUT_SIZE].copy_from_slice(table);
            // The same with a power-of-two scale over the unit form: the largest weight
            // between 16384 and 32767 (K kept where 2^(K − 16) and 2^K are normal floats).
            let to_unit = k.inv[c] as f64 * unit as f64;
            let big_unit = big as f64 * to_unit;
            let kq = if big_unit > 0.0 && big_unit.is_finite() {
                (32767.0 / big_unit).log2().floor().clamp(-100.0, 100.0) as i32
            } else {
                0
            };
            let sigma = to_unit * 2f64.powi(kq);
            k.wq[c] = pairs(w.map(|v| (v as f64 * sigma) as f32));
            k.cq[c] = (weights.c0[c] as f64 * sigma).clamp(-1e9, 1e9).round() as i32;
            k.kq[c] = kq;
            let pieces = fit_pieces(lut.levels.get(..LUT_SIZE)?);
            for (turned, piece) in k.pieces[c].iter_mut().zip(&pieces) {
                for (s, v) in piece.iter().enumerate() {
                    turned[(s as i32 + kq).rem_euclid(PIECES as i32) as usize] = *v;
                }
            }
        }
        Some(k)
    }
}

/// Where the piece of octave `e = piece − 16` sits in its register: the low four bits of
/// the float's biased exponent `127 + e`, which the kernel takes as the permute index.
fn slot(piece: usize) -> usize {
    (127 + piece - PIECES) % PIECES
}

/// Six weights rounded to 16 bits (saturating) as three pairs packed in i32, the low
/// half first.
fn pairs(w: [f32; 6]) -> [i32; 3] {
    let q = w.map(|v| v.clamp(-32767.0, 32767.0).round() as i16);
    std::array::from_fn(|p| (q[2 * p] as u16 as u32 | (q[2 * p + 1] as u16 as u32) << 16) as i32)
}

/// Least-squares cubics in `m` over each octave, through the levels at `v` (the table's
/// index is `√v·(N − 1)`, interpolated), from 65 samples of `m` ∈ [1, 2] per octave.
fn fit_pieces(levels: &[f32]) -> Pieces {
    const SAMPLES: usize = 64;
    let last = (levels.len() - 1) as f64;
    let level = |v: f64| {
        let f = (v.sqrt() * last).clamp(0.0, last);
        let i = (f as usize).min(levels.len() - 2);
        let w = f - i as f64;
        levels[i] as f64 * (1.0 - w) + levels[i + 1] as f64 * w
    };
    let mut out = [[0f32; PIECES]; 4];
    for piece in 0..PIECES {
        let octave = 2f64.powi(piece as i32 - PIECES as i32);
        // Normal equations of the cubic in m ∈ [1, 2].
        let mut m = [[0f64; 5]; 4];
        for k in 0..=SAMPLES {
            let x = 1.0 + k as f64 / SAMPLES as f64;
            let y = level(x * octave);
            let p = [1.0, x, x * x, x * x * x];
            for r in 0..4 {
                for c in 0..4 {
                    m[r][c] += p[r] * p[c];
                }
                m[r][4] += p[r] * y;
            }
        }
        let coef = solve4(m);
        for j in 0..4 {
            out[j][slot(piece)] = coef[j] as f32;
        }
    }
    out
}

/// Gaussian elimination with partial pivoting on an augmented 4×4 system. Here it solves
/// [`fit_pieces`]' normal equations of a cubic in `m` over [1, 2] (65 samples), which are
/// poorly conditioned (about 5·10⁶: the monomials are nearly parallel on [1, 2]); in f64
/// that still leaves some nine digits, far more than the f32 pieces keep.
fn solve4(mut m: [[f64; 5]; 4]) -> [f64; 4] {
    for col in 0..4 {
        let pivot = (col..4).max_by(|a, b| m[*a][col].abs().total_cmp(&m[*b][col].abs()));
        m.swap(col, pivot.unwrap_or(col));
        let d = m[col][col];
        if d == 0.0 {
            return [0.0; 4];
        }
        let pivot_row = m[col];
        for row in m.iter_mut().skip(col + 1) {
            let f = row[col] / d;
            for (a, b) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *a -= f * b;
            }
        }
    }
    let mut x = [0f64; 4];
    for r in (0..4).rev() {
        let s: f64 = (r + 1..4).map(|c| m[r][c] * x[c]).sum();
        x[r] = (m[r][4] - s) / m[r][r];
    }
    x
}

/// Twin of WGSL `lut_index` (shaders/relight.wgsl).
#[inline(always)]
pub fn lut_index(t: f32, inv: f32) -> usize {
    (t.max(0.0) * inv).sqrt().min((LUT_SIZE - 1) as f32) as usize
}

/// Twin of WGSL `relight_pixel` (shaders/relight.wgsl): the reference for the GPU path,
/// in the shader's order of operations (`c0` first, then the terms in order).
pub fn relight_pixel(k: &LrgbKernel, a: &[u8; 6], colour: &[u8; 3]) -> [u8; 4] {
    let mut t = [k.c0[0], k.c0[1], k.c0[2]];
    for (j, aj) in a.iter().enumerate() {
        for (ch, tc) in t.iter_mut().enumerate() {
            *tc += *aj as f32 * k.w8[ch][j];
        }
    }
    let px = |ch: usize| k.lut[ch][lut_index(t[ch] * colour[ch] as f32, k.inv[ch])];
    [px(0), px(1), px(2), 255]
}

/// An LRGB PTM's bytes as the kernel reads them, per row three planes of coefficient pairs
/// (`a0 a1`, `a2 a3`, `a4 a5` for each pixel: `2·stride` bytes each) and three colour
/// planes (R, G, B: `stride` bytes each), the width rounded up to [`LANES`] pixels with
/// zero padding. Built once per artwork (one pass over the file's bytes); the same size
/// as the file.
pub struct LrgbPlanes {
    /// The artwork's width, pixels (the planes' rows are padded past it).
    pub width: usize,
    /// The artwork's height, pixels.
    pub height: usize,
    stride: usize,
    bytes: Vec<u8>,
}

/// Where plane `j` of a row starts: pairs first, then colours.
#[inline(always)]
fn plane(j: usize, stride: usize) -> usize {
    if j < 3 {
        j * 2 * stride
    } else {
        (3 + j) * stride
    }
}

impl LrgbPlanes {
    /// `None` unless `rti` is an LRGB PTM.
    pub fn new(rti: &Rti) -> Option<Self> {
        let Rti::Ptm(p) = rti else { return None };
        if !p.format.has_rgb() || p.coeffs_per_pixel() != 6 {
            return None;
        }
        let (w, h) = (p.width, p.height);
        if p.coeffs.len() < w * h * 6 || p.rgb.len() < w * h * 3 {
            return None;
        }
        let stride = w.div_ceil(LANES) * LANES;
        let mut bytes = vec![0u8; 9 * stride * h];
        if stride > 0 {
            bytes.par_chunks_mut(9 * stride).enumerate().for_each(|(y, row)| {
                let (coeffs, _) = p.coeffs[y * w * 6..(y + 1) * w * 6].as_chunks::<6>();
                let (rgb, _) = p.rgb[y * w * 3..(y + 1) * w * 3].as_chunks::<3>();
                let (pairs, colours) = row.split_at_mut(6 * stride);
                for (x, (a, c)) in coeffs.iter().zip(rgb).enumerate() {
                    for k in 0..3 {
                        pairs[k * 2 * stride + 2 * x] = a[2 * k];
                        pairs[k * 2 * stride + 2 * x + 1] = a[2 * k + 1];
                        colours[k * stride + x] = c[k];
                    }
                }
            });
        }
        Some(Self { width: w, height: h, stride, bytes })
    }

    /// The display image (RGBA8, rows top-down, `width × height × 4` bytes) into `out`
    /// with the fastest build, rows in parallel.
    pub fn display_into(&self, k: &LrgbKernel, out: &mut [u8]) {
        self.display_with(Build::best(), k, out);
    }

    /// The same with a given build (one of [`Build::available`]; others fall back to the
    /// portable one).
    pub fn display_with(&self, build: Build, k: &LrgbKernel, out: &mut [u8]) {
        let (w, stride) = (self.width, self.stride);
        if w == 0 {
            return;
        }
        let build = if Build::available().contains(&build) { build } else { Build::Portable };
        out.par_chunks_mut(w * 4).zip(self.bytes.par_chunks(9 * stride)).for_each(|(dst, row)| {
            let (dst, _) = dst.as_chunks_mut::<4>();
            match build {
                // SAFETY: `build` is one this CPU runs (checked above).
                #[cfg(target_arch = "x86_64")]
                Build::Avx512 => unsafe { row_avx512(k, row, stride, dst) },
                // SAFETY: as above.
                #[cfg(target_arch = "x86_64")]
                Build::Avx2 => unsafe { row_avx2(k, row, stride, dst) },
                _ => row_portable(k, row, stride, dst),
            }
        });
    }

    /// A pass over the same bytes doing no work: each row's nine planes XORed into its
    /// RGBA bytes, elementwise (every input byte read once, every output byte written
    /// once): the memory-speed floor the kernel is measured against.
    pub fn stream_into(&self, out: &mut [u8]) {
        let (w, stride) = (self.width, self.stride);
        if w == 0 {
            return;
        }
        out.par_chunks_mut(w * 4).zip(self.bytes.par_chunks(9 * stride)).for_each(|(dst, row)| {
            let n = w;
            let at = |j: usize, len: usize| &row[plane(j, stride)..plane(j, stride) + len];
            let (p0, p1, p2) = (at(0, 2 * n), at(1, 2 * n), at(2, 2 * n));
            let (r, g, b) = (at(3, n), at(4, n), at(5, n));
            let (front, back) = dst.split_at_mut(2 * n);
            for ((d, a), c) in front.iter_mut().zip(p0).zip(p1) {
                *d = a ^ c;
            }
            let (third, fourth) = back.split_at_mut(n);
            for ((d, a), c) in third.iter_mut().zip(&p2[..n]).zip(r) {
                *d = a ^ c;
            }
            for (((d, a), c), e) in fourth.iter_mut().zip(&p2[n..]).zip(g).zip(b) {
                *d = a ^ c ^ e;
            }
        });
    }
}

/// The portable build: per pixel the three float dot products, then the tables.
fn row_portable(k: &LrgbKernel, row: &[u8], stride: usize, dst: &mut [[u8; 4]]) {
    let n = dst.len();
    let pair = |j: usize| row[plane(j, stride)..plane(j, stride) + 2 * n].as_chunks::<2>().0;
    let colour = |j: usize| &row[plane(3 + j, stride)..plane(3 + j, stride) + n];
    let (p0, p1, p2) = (pair(0), pair(1), pair(2));
    let rgb = [colour(0), colour(1), colour(2)];
    for (x, d) in dst.iter_mut().enumerate() {
        let a = [p0[x][0], p0[x][1], p1[x][0], p1[x][1], p2[x][0], p2[x][1]].map(f32::from);
        let mut px = [0, 0, 0, 255];
        for c in 0..3 {
            let w = &k.wi[c];
            let t = k.ci[c]
                + a[0] * w[0]
                + a[1] * w[1]
                + a[2] * w[2]
                + a[3] * w[3]
                + a[4] * w[4]
                + a[5] * w[5];
            // max(…, 0) maps NaN to 0; the minimum clamps +∞ to the last entry.
            let i = (t * rgb[c][x] as f32).max(0.0).sqrt().min((LUT_SIZE - 1) as f32) as usize;
            px[c] = k.lut[c][i & (LUT_SIZE - 1)];
        }
        *d = px;
    }
}

/// The AVX2 + FMA build: eight pixels per step, integer sums, table gathers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn row_avx2(k: &LrgbKernel, row: &[u8], stride: usize, dst: &mut [[u8; 4]]) {
    use std::arch::x86_64::*;
    let n = dst.len();
    assert!(n <= stride && row.len() >= 9 * stride, "plane row too short");
    let wv: [[__m256i; 3]; 3] = k.wp.map(|c| c.map(|w| _mm256_set1_epi32(w)));
    let to_index = k.to_index.map(|f| _mm256_set1_ps(f));
    let ci = k.ci.map(|c| _mm256_set1_ps(c));
    let zero = _mm256_setzero_ps();
    let top = _mm256_set1_ps((LUT_SIZE - 1) as f32);
    let low = _mm256_set1_epi32(0xff);
    let alpha = _mm256_set1_epi32(0xff00_0000u32 as i32);
    let base = row.as_ptr();
    let mut x = 0;
    while x < n {
        // SAFETY: x < n ≤ stride and stride is a multiple of 16, so the 16 bytes of each
        // pair plane at 2x and the 8 of each colour plane at x lie inside `row`.
        let pair = |j: usize| unsafe {
            _mm256_cvtepu8_epi16(_mm_loadu_si128(base.add(plane(j, stride) + 2 * x).cast()))
        };
        let colour = |j: usize| unsafe {
            _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(
                base.add(plane(3 + j, stride) + x).cast(),
            )))
        };
        let a = [pair(0), pair(1), pair(2)];
        let channel = |c: usize| {
            let w = &wv[c];
            let s = _mm256_add_epi32(
                _mm256_add_epi32(_mm256_madd_epi16(a[0], w[0]), _mm256_madd_epi16(a[1], w[1])),
                _mm256_madd_epi16(a[2], w[2]),
            );
            let t = _mm256_fmadd_ps(_mm256_cvtepi32_ps(s), to_index[c], ci[c]);
            // max(v, 0) returns 0 for NaN; the minimum clamps +∞ to the last entry.
            let v = _mm256_max_ps(_mm256_mul_ps(t, colour(c)), zero);
            let i = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_sqrt_ps(v), top));
            // SAFETY: every index is in 0 ..= LUT_SIZE − 1 and the table has three bytes
            // past it, so each four-byte load lies inside `gather[c]`.
            let g = unsafe { _mm256_i32gather_epi32::<1>(k.gather[c].as_ptr().cast(), i) };
            _mm256_and_si256(g, low)
        };
        let (r, g, b) = (channel(0), channel(1), channel(2));
        let px = _mm256_or_si256(
            _mm256_or_si256(r, _mm256_slli_epi32::<8>(g)),
            _mm256_or_si256(_mm256_slli_epi32::<16>(b), alpha),
        );
        if x + 8 <= n {
            // SAFETY: pixels x .. x + 8 lie inside `dst` (four bytes each).
            unsafe { _mm256_storeu_si256(dst.as_mut_ptr().add(x).cast(), px) };
        } else {
            let mut last = [[0u8; 4]; 8];
            // SAFETY: `last` holds eight four-byte pixels.
            unsafe { _mm256_storeu_si256(last.as_mut_ptr().cast(), px) };
            dst[x..].copy_from_slice(&last[..n - x]);
        }
        x += 8;
    }
}

/// The AVX-512 build: sixteen pixels per step, integer sums by `vpdpwssd`, the tone curve
/// as cubic pieces, saturating packs to bytes, the last pixels by a masked store.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
fn row_avx512(k: &LrgbKernel, row: &[u8], stride: usize, dst: &mut [[u8; 4]]) {
    use std::arch::x86_64::*;
    let n = dst.len();
    assert!(n <= stride && row.len() >= 9 * stride, "plane row too short");
    let wv: [[__m512i; 3]; 3] = k.wq.map(|c| c.map(|w| _mm512_set1_epi32(w)));
    let cv = k.cq.map(|c| _mm512_set1_epi32(c));
    // Per channel the sixteen octaves below white, which is 2^K.
    let floor = k.kq.map(|q| _mm512_set1_ps(2f32.powi(q - PIECES as i32)));
    let ceil = k.kq.map(|q| _mm512_set1_ps(2f32.powi(q) * (1.0 - f32::EPSILON)));
    let alpha = _mm512_set1_epi32(255);
    let interleave =
        _mm512_broadcast_i32x4(_mm_setr_epi8(0, 4, 8, 12, 1, 5, 9, 13, 2, 6, 10, 14, 3, 7, 11, 15));
    // Per channel and coefficient the sixteen pieces in one register.
    // SAFETY: each row of `pieces` holds 16 f32.
    let pv: [[__m512; 4]; 3] = std::array::from_fn(|c| {
        std::array::from_fn(|j| unsafe { _mm512_loadu_ps(k.pieces[c][j].as_ptr()) })
    });
    let base = row.as_ptr();
    let mut x = 0;
    while x < n {
        // SAFETY: x < n ≤ stride and stride is a multiple of 16, so the 32 bytes of each
        // pair plane at 2x and the 16 of each colour plane at x lie inside `row`.
        let pair = |j: usize| unsafe {
            _mm512_cvtepu8_epi16(_mm256_loadu_si256(base.add(plane(j, stride) + 2 * x).cast()))
        };
        let colour = |j: usize| unsafe {
            _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm_loadu_si128(
                base.add(plane(3 + j, stride) + x).cast(),
            )))
        };
        let a = [pair(0), pair(1), pair(2)];
        let channel = |c: usize| {
            let w = &wv[c];
            let s = _mm512_dpwssd_epi32(cv[c], a[0], w[0]);
            let s = _mm512_dpwssd_epi32(s, a[1], w[1]);
            let s = _mm512_dpwssd_epi32(s, a[2], w[2]);
            // v clamped to the sixteen octaves below white (max maps NaN and negatives to
            // the bottom one), then its biased exponent (whose low four bits pick the
            // piece: see `slot`, turned by K) and its mantissa.
            let v = _mm512_mul_ps(_mm512_cvtepi32_ps(s), colour(c));
            let v = _mm512_min_ps(_mm512_max_ps(v, floor[c]), ceil[c]);
            let piece = _mm512_srli_epi32::<23>(_mm512_castps_si512(v));
            let m = _mm512_getmant_ps::<_MM_MANT_NORM_1_2, _MM_MANT_SIGN_SRC>(v);
            let p = &pv[c];
            let coef = |j: usize| _mm512_permutexvar_ps(piece, p[j]);
            let y = _mm512_fmadd_ps(coef(3), m, coef(2));
            let y = _mm512_fmadd_ps(y, m, coef(1));
            let y = _mm512_fmadd_ps(y, m, coef(0));
            _mm512_cvtps_epi32(y)
        };
        let (r, g, b) = (channel(0), channel(1), channel(2));
        // Saturating packs clamp to 0 ..= 255 and leave each 128-bit lane holding its
        // four pixels as R0..3 G0..3 B0..3 A0..3; one byte shuffle interleaves them.
        let rgba = _mm512_packus_epi16(_mm512_packus_epi32(r, g), _mm512_packus_epi32(b, alpha));
        let px = _mm512_shuffle_epi8(rgba, interleave);
        let m: __mmask16 = if x + 16 <= n { 0xffff } else { (1u16 << (n - x)) - 1 };
        // SAFETY: the mask writes only pixels x .. n of `dst`.
        unsafe { _mm512_mask_storeu_epi32(dst.as_mut_ptr().add(x).cast(), m, px) };
        x += 16;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color;

    /// The pieces as the AVX-512 build reads them (slot from the float's exponent bits,
    /// Horner in the mantissa), in scalar code, against the table's unrounded levels:
    /// within a third of a level over every octave, for a linear and an sRGB-decoded
    /// channel at three exposures.
    #[test]
    fn tone_pieces_follow_the_levels() {
        for exposure in [0.1, 1.0, 30.0] {
            let white = super::super::tone::filmic_white() / exposure;
            let luts = [
                DisplayLut::new(255.0 * white, exposure, |t| t / 255.0),
                DisplayLut::new(
                    255.0 * color::linear_to_srgb((white / 2.5) as f32) as f64,
                    exposure,
                    |t| 2.5 * color::srgb_to_linear((t / 255.0) as f32) as f64,
                ),
            ];
            for lut in &luts {
                let pieces = fit_pieces(&lut.levels);
                let last = (LUT_SIZE - 1) as f64;
                let mut worst = 0f64;
                for k in 0..20_000 {
                    let v = 2f64.powf(-16.0 + 16.0 * k as f64 / 20_000.0).min(1.0 - 1e-7) as f32;
                    let bits = v.to_bits();
                    let s = ((bits >> 23) & 15) as usize;
                    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
                    let y =
                        ((pieces[3][s] * m + pieces[2][s]) * m + pieces[1][s]) * m + pieces[0][s];
                    let f = ((v as f64).sqrt() * last).min(last);
                    let i = (f as usize).min(LUT_SIZE - 2);
                    let level = lut.levels[i] as f64 * (1.0 - (f - i as f64))
                        + lut.levels[i + 1] as f64 * (f - i as f64);
                    worst = worst.max((y as f64 - level).abs());
                }
                assert!(worst < 0.34, "exposure {exposure}: worst {worst} levels");
            }
        }
    }

    #[test]
    fn slots_follow_the_exponent_bits() {
        for piece in 0..PIECES {
            let v = 1.5f32 * 2f32.powi(piece as i32 - PIECES as i32);
            assert_eq!(((v.to_bits() >> 23) & 15) as usize, slot(piece));
        }
    }
}
