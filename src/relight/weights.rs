//! The pixel dot product: each pixel's coefficient bytes against one set of sums
//! ([`Weights`]), on the file's 0..255 scale, then the sRGB-normalised decode to linear
//! light.
//!
//! Every format is linear in its bytes: channel `c` of a pixel is
//! `t_c = c0_c + Σ_i byte_i · w_ci` (PTM: `w_ci = scale_i S_ci`, `c0_c = −Σ bias_i w_ci`;
//! HSH: `w_ck = scale_k S_ck`, `c0_c = 255 Σ bias_k S_ck`), times `rgb_c / 255` for LRGB,
//! on the file's 0..255 scale. Linear files give `t / 255`. For sRGB-encoded files the sums
//! are first divided by their weight `W_c = Σ E_k / E_c` and the result decoded and scaled
//! back, `W_c · srgb⁻¹(t_c / 255)`: exact for one light of any strength and for lights that
//! agree, where decoding a plain sum would brighten every mix of lights. The per-light
//! path ([`super::per_light`]) decodes each light before adding (the reference for both).

use glam::DVec3;

use super::sums::Sums;
use super::tone::{filmic_white, DisplayLut};
use crate::color;
use crate::rti::{Encoding, PtmFormat, Rti};

/// Per-channel weights of the pixel dot product for one set of sums.
#[derive(Debug, Clone)]
pub struct Weights {
    /// `w[c][i]`, as f32 for the pixel loops.
    pub w: [Vec<f32>; 3],
    /// `c0[c]`: the offset of channel `c`'s dot product, on the 0..255 scale.
    pub c0: [f32; 3],
    /// The sRGB normaliser `W_c` (1 for linear files).
    pub norm: [f32; 3],
    /// How the file's values decode to linear light.
    pub encoding: Encoding,
}

impl Weights {
    /// The weights of `rti`'s layout (its scales and biases folded in) for `sums`, with the
    /// sRGB normaliser where `encoding` is sRGB.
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
                Rti::Web(_) => {}
            }
        }
        if let Rti::Web(_) = rti {
            (c0, w) = crate::rti::web::dot_weights(&sums.terms, DVec3::from_array(norm));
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
        let white = filmic_white() / exposure.max(1e-300);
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
pub(super) fn for_each_sum(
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
        Rti::Web(r) => r.for_each_dot(&wt.c0, &wt.w, y, xs, sink),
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
