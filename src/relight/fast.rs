//! The display kernel for LRGB PTMs (the common museum file), one pass from coefficient
//! bytes to RGBA: Eq. 3's three sums, times the colour bytes, then the display tables
//! (exposure, filmic curve, sRGB) indexed by `√(t/t_max)`. Two builds, chosen at run time:
//! AVX2 + FMA intrinsics (the six bytes widened in one instruction, three products and a
//! horizontal add), and a portable one with per-byte tables (six four-lane loads and adds,
//! like [`crate::rti::eval::PointLight`]).
//!
//! Measured (`vitrine bench relight`, 4096² on the 2-core Xeon of this project): about
//! 4 ns per pixel against 1.0–1.2 ns for a bare pass over the same bytes; the issue's
//! target of 1.5× that pass is not reached yet.

use super::render::Weights;
use super::tone::{DisplayLut, LUT_SIZE};

/// Everything the kernel reads besides the pixels, as fixed-size arrays (no bounds
/// checks in the loop): per coefficient and byte value its RGB contribution to the sum
/// (`tab[j][b] = (b − bias_j) scale_j S_j`, the constant folded into term 5), so a pixel
/// is six four-lane loads and adds, like [`crate::rti::eval::PointLight`]'s tables.
pub struct LrgbKernel {
    tab: [[[f32; 4]; 256]; 6],
    /// Per channel the six weights in eight lanes (two zero), and the offsets.
    pub(crate) w8: [[f32; 8]; 3],
    pub(crate) c0: [f32; 4],
    /// Per channel the display-table scale, the colour byte's 1/255 included.
    pub(crate) inv: [f32; 4],
    pub(crate) lut: [[u8; LUT_SIZE]; 3],
}

impl LrgbKernel {
    /// `None` unless the weights are a PTM's six terms.
    pub fn new(weights: &Weights, luts: &[DisplayLut; 3]) -> Option<Box<Self>> {
        let mut k = Box::new(Self {
            tab: [[[0.0; 4]; 256]; 6],
            w8: [[0.0; 8]; 3],
            c0: [weights.c0[0], weights.c0[1], weights.c0[2], 0.0],
            inv: [0.0; 4],
            lut: [[0; LUT_SIZE]; 3],
        });
        for (c, lut) in luts.iter().enumerate() {
            let w = <[f32; 6]>::try_from(&weights.w[c][..]).ok()?;
            k.w8[c][..6].copy_from_slice(&w);
            for (j, wj) in w.iter().enumerate() {
                for b in 0..256 {
                    // The offset c0 rides on the constant term's table.
                    let offset = if j == 5 { weights.c0[c] } else { 0.0 };
                    k.tab[j][b][c] = b as f32 * wj + offset;
                }
            }
            k.inv[c] = lut.inv * (1.0 / 255.0);
            k.lut[c].copy_from_slice(lut.table.get(..LUT_SIZE)?);
        }
        Some(k)
    }
}

/// The table index of `t`: clamped in floats first, so the conversion is a plain
/// truncation (`max` maps NaN to 0).
#[inline(always)]
fn index(t: f32, inv: f32) -> usize {
    ((t.max(0.0) * inv).sqrt().min((LUT_SIZE - 1) as f32) as i32) as usize & (LUT_SIZE - 1)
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

#[inline(always)]
fn add4(a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

#[inline(always)]
fn row_body(k: &LrgbKernel, coeffs: &[u8], rgb: &[u8], dst: &mut [[u8; 4]]) {
    let (c, _) = coeffs.as_chunks::<6>();
    let (r, _) = rgb.as_chunks::<3>();
    for ((a, r), d) in c.iter().zip(r).zip(dst.iter_mut()) {
        let t = add4(
            add4(
                add4(k.tab[0][a[0] as usize], k.tab[1][a[1] as usize]),
                add4(k.tab[2][a[2] as usize], k.tab[3][a[3] as usize]),
            ),
            add4(k.tab[4][a[4] as usize], k.tab[5][a[5] as usize]),
        );
        // The colour bytes' 1/255 and the table's 1/255 scale sit in `inv`.
        let v = [t[0] * r[0] as f32, t[1] * r[1] as f32, t[2] * r[2] as f32];
        *d = [
            k.lut[0][index(v[0], k.inv[0])],
            k.lut[1][index(v[1], k.inv[1])],
            k.lut[2][index(v[2], k.inv[2])],
            255,
        ];
    }
}

fn row_baseline(k: &LrgbKernel, coeffs: &[u8], rgb: &[u8], dst: &mut [[u8; 4]]) {
    row_body(k, coeffs, rgb, dst);
}

/// The same per pixel with explicit SSE4.1/AVX2 intrinsics: six table loads and adds in
/// one register, the colour bytes widened in one instruction, the three indices converted
/// together.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn row_avx2(k: &LrgbKernel, coeffs: &[u8], rgb: &[u8], dst: &mut [[u8; 4]]) {
    use std::arch::x86_64::*;
    let n = dst.len().min(coeffs.len() / 6).min(rgb.len() / 3);
    // SAFETY: `inv` is four f32.
    let inv = unsafe { _mm_loadu_ps(k.inv.as_ptr()) };
    let zero = _mm_setzero_ps();
    let top = _mm_set1_ps((LUT_SIZE - 1) as f32);
    // The coefficient load reads eight bytes: the last two pixels take the scalar path.
    let vector_px = n.saturating_sub(2);
    // SAFETY (all loads below): the arrays named are at least as long as each load.
    let (w0, w1, w2) = unsafe {
        (
            _mm256_loadu_ps(k.w8[0].as_ptr()),
            _mm256_loadu_ps(k.w8[1].as_ptr()),
            _mm256_loadu_ps(k.w8[2].as_ptr()),
        )
    };
    let c0 = unsafe { _mm_loadu_ps(k.c0.as_ptr()) };
    let mut lanes = [0i32; 4];
    for (x, d) in dst[..vector_px].iter_mut().enumerate() {
        // SAFETY: x + 2 < n, so bytes 6x .. 6x + 8 lie inside `coeffs` and 3x .. 3x + 4
        // inside `rgb`.
        let (a, c) = unsafe {
            (
                _mm_loadl_epi64(coeffs.as_ptr().add(x * 6).cast()),
                _mm_loadu_si32(rgb.as_ptr().add(x * 3)),
            )
        };
        let af = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(a));
        let (p0, p1, p2) = (_mm256_mul_ps(af, w0), _mm256_mul_ps(af, w1), _mm256_mul_ps(af, w2));
        let h = _mm256_hadd_ps(_mm256_hadd_ps(p0, p1), _mm256_hadd_ps(p2, _mm256_setzero_ps()));
        let t =
            _mm_add_ps(_mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps::<1>(h)), c0);
        let cf = _mm_cvtepi32_ps(_mm_cvtepu8_epi32(c));
        let v = _mm_sqrt_ps(_mm_mul_ps(_mm_max_ps(_mm_mul_ps(t, cf), zero), inv));
        let i = _mm_cvttps_epi32(_mm_min_ps(v, top));
        // SAFETY: `lanes` holds four i32.
        unsafe { _mm_storeu_si128(lanes.as_mut_ptr().cast(), i) };
        let m = LUT_SIZE - 1;
        *d = [
            k.lut[0][lanes[0] as usize & m],
            k.lut[1][lanes[1] as usize & m],
            k.lut[2][lanes[2] as usize & m],
            255,
        ];
    }
    row_body(k, &coeffs[vector_px * 6..], &rgb[vector_px * 3..], &mut dst[vector_px..]);
}

/// One row: `coeffs` 6 bytes and `rgb` 3 bytes per pixel, into RGBA.
pub fn display_row(k: &LrgbKernel, coeffs: &[u8], rgb: &[u8], dst: &mut [[u8; 4]]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has just been found to support AVX2 and FMA.
        unsafe { row_avx2(k, coeffs, rgb, dst) };
        return;
    }
    row_baseline(k, coeffs, rgb, dst);
}
