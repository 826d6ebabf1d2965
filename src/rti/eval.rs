//! Point-light evaluation of an RTI: what RTIViewer shows for one light direction.
//!
//! Every model here is linear in its coefficient bytes: a pixel channel is
//! `c0 + Σ_k byte_k · w_k` with weights fixed by the light, so one [`PointLight`] per light
//! serves all pixels (PTM: `w_i = scale_i φ_i`, `c0 = −Σ bias_i w_i`; HSH:
//! `w_k = scale_k H_k`, `c0 = 255 Σ bias_k H_k`). LRGB multiplies the result by `rgb/255`.
//!
//! Two decodes:
//! - [`Decode::Exact`]: the format's arithmetic in floats, rounded to the nearest level;
//!   the input of every environment-lighting path.
//! - [`Decode::Viewer`]: for Relight's web format, Relight's `Rti::render` (floats, the
//!   output truncated); otherwise RTIViewer's (`ptm.cpp`, `defaultrendering.h`): PTM coefficients
//!   truncated to integers, `int((byte − bias) · scale)` with the product in single
//!   precision (the scale is a C `float`), and outputs truncated, not rounded. The PNG of `vitrine relight` uses it, so it shows what RTIViewer shows.

use glam::Vec3;
use rayon::prelude::*;

use super::{Encoding, Rti};
use crate::color;

/// How a point-light image is decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Decode {
    /// The format's arithmetic, in floats.
    Exact,
    /// RTIViewer's integer truncation of PTM coefficients and of output bytes.
    #[default]
    Viewer,
}

impl crate::choice::Choice for Decode {
    const ALL: &'static [Self] = &[Self::Exact, Self::Viewer];

    fn label(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Viewer => "viewer",
        }
    }

    fn about(self) -> &'static str {
        match self {
            Self::Exact => "the format's arithmetic, in floats",
            Self::Viewer => "RTIViewer's integer truncation of coefficients and output bytes",
        }
    }
}

/// The weights of one light direction for one RTI.
pub struct PointLight<'a> {
    rti: &'a Rti,
    /// Per coefficient byte value, the contribution to the sum: `lut[i][byte]`.
    /// (For the exact decode this is `byte · w_i + c0/n`; a table keeps both decodes on one
    /// fast path.)
    lut: Vec<[f32; 256]>,
    /// A web-format RTI's weights (`c0`, per channel per plane), dequantisation folded in.
    web: ([f32; 3], [Vec<f32>; 3]),
    decode: Decode,
}

impl<'a> PointLight<'a> {
    /// Weights for the unit light vector `dir` (image frame: x right, y up, z to camera).
    pub fn new(rti: &'a Rti, dir: Vec3, decode: Decode) -> Self {
        let basis = rti.basis();
        let mut phi = vec![0.0f64; basis.terms()];
        let mut web = Default::default();
        if let Rti::Web(r) = rti {
            web = super::web::dot_weights(&r.model.weights(dir), glam::DVec3::ONE);
        } else {
            basis.eval(dir, &mut phi);
        }
        let lut = match rti {
            Rti::Ptm(p) => (0..6)
                .map(|i| {
                    std::array::from_fn(|b| {
                        let n = b as i32 - p.bias[i];
                        let a = match decode {
                            Decode::Exact => n as f64 * p.scale[i] as f64,
                            // RTIViewer's scale is a C float: the product is rounded to
                            // single precision before it is truncated, which moves it onto
                            // an integer where the exact product falls just short of one.
                            Decode::Viewer => (n as f32 * p.scale[i]).trunc() as f64,
                        };
                        (a * phi[i]) as f32
                    })
                })
                .collect(),
            Rti::Hsh(h) => (0..h.terms)
                .map(|k| {
                    std::array::from_fn(|b| {
                        let v = b as f64 / 255.0 * h.scale[k] as f64 + h.bias[k] as f64;
                        (255.0 * v * phi[k]) as f32
                    })
                })
                .collect(),
            Rti::Web(_) => Vec::new(),
        };
        Self { rti, lut, web, decode }
    }

    #[inline]
    fn sum(&self, bytes: &[u8]) -> f32 {
        bytes.iter().zip(&self.lut).map(|(&b, t)| t[b as usize]).sum()
    }

    /// Call `sink(x, rgb)` for every pixel of row `y` (from the top), values on the 0..255
    /// scale, unclamped. Inlined into each caller so the per-pixel work fuses with the
    /// output conversion.
    #[inline(always)]
    fn for_each_pixel(&self, y: usize, mut sink: impl FnMut(usize, [f32; 3])) {
        let w = self.rti.width();
        match self.rti {
            Rti::Ptm(p) => {
                let stride = p.coeffs_per_pixel();
                let coeffs = &p.coeffs[y * w * stride..(y + 1) * w * stride];
                let Ok(lut) = <&[[f32; 256]; 6]>::try_from(&self.lut[..]) else {
                    return;
                };
                let poly = |a: &[u8]| {
                    (lut[0][a[0] as usize] + lut[1][a[1] as usize])
                        + (lut[2][a[2] as usize] + lut[3][a[3] as usize])
                        + (lut[4][a[4] as usize] + lut[5][a[5] as usize])
                };
                match p.format {
                    super::PtmFormat::Rgb => {
                        let (px, _) = coeffs.as_chunks::<18>();
                        for (x, c) in px.iter().enumerate() {
                            sink(x, [poly(&c[0..6]), poly(&c[6..12]), poly(&c[12..18])]);
                        }
                    }
                    super::PtmFormat::Lum => {
                        let (px, _) = coeffs.as_chunks::<6>();
                        for (x, a) in px.iter().enumerate() {
                            let l = poly(a);
                            sink(x, [l, l, l]);
                        }
                    }
                    super::PtmFormat::Lrgb | super::PtmFormat::JpegLrgb => {
                        let (px, _) = coeffs.as_chunks::<6>();
                        let (rgb, _) = p.rgb[y * w * 3..(y + 1) * w * 3].as_chunks::<3>();
                        for (x, (a, c)) in px.iter().zip(rgb).enumerate() {
                            let l = poly(a) * (1.0 / 255.0);
                            sink(x, [c[0] as f32 * l, c[1] as f32 * l, c[2] as f32 * l]);
                        }
                    }
                }
            }
            Rti::Web(r) => r.for_each_dot(&self.web.0, &self.web.1, y, 0..w, sink),
            Rti::Hsh(h) => {
                let t = h.terms;
                let data = &h.data[y * w * 3 * t..(y + 1) * w * 3 * t];
                for (x, px) in data.chunks_exact(3 * t).enumerate() {
                    let (r, rest) = px.split_at(t);
                    let (g, b) = rest.split_at(t);
                    sink(x, [self.sum(r), self.sum(g), self.sum(b)]);
                }
            }
        }
    }

    /// Evaluate one row (y from the top) into `out` (width × 3 floats, 0..255 scale,
    /// unclamped).
    pub fn row(&self, y: usize, out: &mut [f32]) {
        self.for_each_pixel(y, |x, v| out[x * 3..x * 3 + 3].copy_from_slice(&v));
    }

    /// The 8-bit RGB image (rows top-down), as the decode says: rounded or truncated.
    pub fn image_8bit(&self) -> Vec<u8> {
        let (w, h) = (self.rti.width(), self.rti.height());
        let mut out = vec![0u8; w * h * 3];
        let truncate = self.decode == Decode::Viewer;
        out.par_chunks_mut(w * 3).enumerate().for_each(|(y, dst)| {
            let (dst, _) = dst.as_chunks_mut::<3>();
            if truncate {
                // RTIViewer's tobyte: clamp, then truncate (`as` saturates, NaN to 0).
                self.for_each_pixel(y, |x, v| dst[x] = v.map(|c| c as u8));
            } else {
                self.for_each_pixel(y, |x, v| dst[x] = v.map(color::to_byte));
            }
        });
        out
    }

    /// The 8-bit image a display shows: sRGB-encoded files as [`Self::image_8bit`], linear
    /// files encoded to sRGB from their float values.
    pub fn image_display(&self, encoding: Encoding) -> Vec<u8> {
        match encoding {
            Encoding::Srgb => self.image_8bit(),
            Encoding::Linear => self
                .image_linear(Encoding::Linear)
                .into_iter()
                .map(|v| color::to_byte(255.0 * color::linear_to_srgb(v)))
                .collect(),
        }
    }

    /// Linear-light RGB floats, rows top-down, 1.0 = full scale: sRGB-encoded values are
    /// decoded (the curve extends past 1 for values over 255), negatives clamp to 0.
    pub fn image_linear(&self, encoding: Encoding) -> Vec<f32> {
        let (w, h) = (self.rti.width(), self.rti.height());
        let mut out = vec![0f32; w * h * 3];
        out.par_chunks_mut(w * 3).enumerate().for_each(|(y, dst)| {
            self.row(y, dst);
            for v in dst.iter_mut() {
                let x = v.max(0.0) / 255.0;
                *v = match encoding {
                    Encoding::Srgb => color::srgb_to_linear(x),
                    Encoding::Linear => x,
                };
            }
        });
        out
    }
}

/// One row of an RTI's coefficients, dequantised exactly and laid out planar for
/// vectorised light sums: `coeffs[j·(G·w) + g·w + x]` is term j of polynomial group g at
/// pixel x, on the 0..255 scale, so that a light with basis values φ gives
/// `Σ_j φ_j · coeffs[j][g·w + x]` (PTM LRGB: times `rgb[x·3 + c] / 255`).
pub struct PlanarRow {
    /// Polynomial groups G per pixel: 3 for PTM RGB and HSH (one per channel), 1 for PTM
    /// LRGB and LUM.
    pub groups: usize,
    /// Basis terms per group: 6 for PTM, 4, 9 or 16 for HSH.
    pub terms: usize,
    /// Pixels in the row (the RTI's width in texels).
    pub width: usize,
    /// `terms · groups · width` dequantised coefficients, term-major as above, 0..255 scale.
    pub coeffs: Vec<f32>,
    /// LRGB only: per pixel R, G, B bytes as floats; empty otherwise.
    pub rgb: Vec<f32>,
}

impl PlanarRow {
    /// A zeroed row sized for `rti`; fill it with [`PlanarRow::load`].
    pub fn new(rti: &Rti) -> Self {
        let (groups, terms) = match rti {
            Rti::Ptm(p) => (p.format.polynomials(), 6),
            Rti::Hsh(h) => (3, h.terms),
            // No shared basis: web RTIs are shaded through `PointLight`.
            Rti::Web(_) => (3, 0),
        };
        let width = rti.width();
        let has_rgb = matches!(rti, Rti::Ptm(p) if p.format.has_rgb());
        Self {
            groups,
            terms,
            width,
            coeffs: vec![0.0; groups * terms * width],
            rgb: vec![0.0; if has_rgb { 3 * width } else { 0 }],
        }
    }

    /// Fill with row `y` (from the top) of `rti`.
    pub fn load(&mut self, rti: &Rti, y: usize) {
        let (w, g, t) = (self.width, self.groups, self.terms);
        let m = g * w;
        match rti {
            Rti::Ptm(p) => {
                let stride = g * 6;
                let row = &p.coeffs[y * w * stride..(y + 1) * w * stride];
                for (x, px) in row.chunks_exact(stride).enumerate() {
                    for gi in 0..g {
                        for j in 0..6 {
                            let b = px[gi * 6 + j] as f32;
                            self.coeffs[j * m + gi * w + x] = (b - p.bias[j] as f32) * p.scale[j];
                        }
                    }
                }
                if p.format.has_rgb() {
                    for (d, s) in self.rgb.iter_mut().zip(&p.rgb[y * w * 3..(y + 1) * w * 3]) {
                        *d = *s as f32;
                    }
                }
            }
            Rti::Hsh(h) => {
                let row = &h.data[y * w * 3 * t..(y + 1) * w * 3 * t];
                for (x, px) in row.chunks_exact(3 * t).enumerate() {
                    for gi in 0..3 {
                        for j in 0..t {
                            let b = px[gi * t + j] as f32;
                            self.coeffs[j * m + gi * w + x] =
                                (b / 255.0 * h.scale[j] + h.bias[j]) * 255.0;
                        }
                    }
                }
            }
            Rti::Web(_) => {}
        }
    }

    /// The row under a light with basis values `phi`, as channel planes `out[c·w + x]`
    /// (0..255 scale, unclamped). `scratch` holds `groups · w` floats.
    pub fn shade(&self, phi: &[f32], scratch: &mut [f32], out: &mut [f32]) {
        let (w, g) = (self.width, self.groups);
        let m = g * w;
        scratch[..m].fill(0.0);
        for (j, &ph) in phi.iter().enumerate().take(self.terms) {
            for (s, c) in scratch[..m].iter_mut().zip(&self.coeffs[j * m..(j + 1) * m]) {
                *s += ph * c;
            }
        }
        if g == 3 {
            out[..3 * w].copy_from_slice(&scratch[..3 * w]);
        } else if self.rgb.is_empty() {
            for c in 0..3 {
                out[c * w..(c + 1) * w].copy_from_slice(&scratch[..w]);
            }
        } else {
            for c in 0..3 {
                for x in 0..w {
                    out[c * w + x] = self.rgb[x * 3 + c] * scratch[x] * (1.0 / 255.0);
                }
            }
        }
    }
}
