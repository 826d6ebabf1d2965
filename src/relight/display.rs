//! Display images (RGBA8, rows top-down): the linear value, exposure, the filmic curve and
//! sRGB folded into per-channel tables ([`super::tone`]). The dispatch is here: LRGB PTMs
//! go to the fused kernel of [`super::fast`], every other layout through the pixel dot
//! product of [`super::weights`] and the tables.

use rayon::prelude::*;

use super::fast::{LrgbKernel, LrgbPlanes};
use super::tone::linear_lut;
use super::weights::{for_each_sum, Weights};
use crate::color::adapt::Cat;
use crate::rti::Rti;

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
    if let Some(planes) = LrgbPlanes::new(rti) {
        if let Some(kernel) = LrgbKernel::new(wt, &luts) {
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

/// Linear floats (RGB) to display RGBA8 with `exposure`, the tone curve and sRGB, with no
/// chromatic adaptation ([`display_adapted`] with [`Cat::IDENTITY`]).
pub fn display_from_linear(linear: &[f32], exposure: f64) -> Vec<u8> {
    display_adapted(linear, exposure, &Cat::IDENTITY)
}

/// Linear floats (RGB) to display RGBA8: adapted by `cat`, then `exposure`, the tone curve
/// and sRGB (the GPU preview's twin: `view.adapt[s] * lin * view.exposure[s]`).
pub fn display_adapted(linear: &[f32], exposure: f64, cat: &Cat) -> Vec<u8> {
    let lut = linear_lut(exposure);
    let adapt = !cat.is_identity();
    let n = linear.len() / 3;
    let mut out = vec![0u8; n * 4];
    // In parallel blocks of pixels (a still of megapixels is several milliseconds alone).
    const BLOCK: usize = 4096;
    out.par_chunks_mut(4 * BLOCK).zip(linear[..n * 3].par_chunks(3 * BLOCK)).for_each(
        |(dst, src)| {
            for (d, px) in dst.chunks_exact_mut(4).zip(src.chunks_exact(3)) {
                let px =
                    if adapt { cat.apply([px[0], px[1], px[2]]) } else { [px[0], px[1], px[2]] };
                d.copy_from_slice(&[lut.get(px[0]), lut.get(px[1]), lut.get(px[2]), 255]);
            }
        },
    );
    out
}
