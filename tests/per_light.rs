//! The per-light kernel, every build, against an independent f64 per-light sum written
//! here: every PTM layout and HSH 4/9/16, linear and sRGB files, widths around the SIMD
//! steps, one node and a 3 × 3 grid, lights behind the artwork and of no colour, values
//! beyond the decode's fitted range, and the real Relight fits of `../shared/data`.

mod common;

use glam::DVec3;
use vitrine::relight::display::display_from_linear;
use vitrine::relight::fast::Build;
use vitrine::relight::per_light::per_light_with;
use vitrine::rti::hsh::{Hsh, BASIS_TYPE_HSH};
use vitrine::rti::ptm::{Ptm, PtmFormat, PtmVersion};
use vitrine::rti::{Encoding, Rti};

/// xorshift bytes.
struct Bytes(u64);
impl Bytes {
    fn next(&mut self) -> u8 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 24) as u8
    }
    fn unit(&mut self) -> f64 {
        self.next() as f64 / 255.0
    }
}

fn ptm(format: PtmFormat, w: usize, h: usize, seed: u64, gain: f32) -> Rti {
    let mut b = Bytes(seed);
    let polys = if format == PtmFormat::Rgb { 3 } else { 1 };
    let rgb = if format == PtmFormat::Lrgb {
        (0..w * h * 3).map(|_| b.next()).collect()
    } else {
        Vec::new()
    };
    Rti::Ptm(Ptm {
        version: PtmVersion::V1_2,
        format,
        width: w,
        height: h,
        // The shape of a real fit (gilded-icon.ptm's biases), scaled by `gain`.
        scale: [0.5, 0.5, 0.25, 0.5, 0.25, 1.0].map(|s| s * gain),
        bias: [254, 254, 121, 34, 107, 0],
        coeffs: (0..w * h * 6 * polys).map(|_| b.next()).collect(),
        rgb,
    })
}

fn hsh(terms: usize, w: usize, h: usize, seed: u64) -> Rti {
    let mut b = Bytes(seed);
    // Term 0 carries the albedo; the others vary it (the ranges of a real fit).
    let scale: Vec<f32> = (0..terms).map(|k| if k == 0 { 2.0 } else { 1.2 }).collect();
    let bias: Vec<f32> = (0..terms).map(|k| if k == 0 { 0.0 } else { -0.6 }).collect();
    Rti::Hsh(Hsh {
        width: w,
        height: h,
        terms,
        basis_type: BASIS_TYPE_HSH,
        scale,
        bias,
        data: (0..w * h * 3 * terms).map(|_| b.next()).collect(),
    })
}

/// `n` lights over the whole sphere (some behind the artwork), every seventh of no colour,
/// the first a sun 10⁵ times the others, one grazing.
fn lights(n: usize, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut b = Bytes(seed);
    (0..n)
        .map(|i| {
            let d = DVec3::new(b.unit() - 0.5, b.unit() - 0.5, b.unit() - 0.3).normalize();
            let d = if i == 1 { DVec3::new(1.0, 0.0, 0.01).normalize() } else { d };
            let rgb = if i % 7 == 6 {
                DVec3::ZERO
            } else {
                DVec3::new(b.unit(), b.unit(), b.unit()) * 0.02
            };
            (d, if i == 0 { rgb * 1e5 / n as f64 } else { rgb })
        })
        .collect()
}

/// The exact sRGB decode in f64.
fn decode(x: f64) -> f64 {
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// Pixel (x, y)'s coefficients per channel on the 0..1 scale and its colour.
fn pixel(rti: &Rti, x: usize, y: usize) -> (Vec<Vec<f64>>, [f64; 3], bool) {
    match rti {
        Rti::Ptm(p) => {
            let polys = if p.format == PtmFormat::Rgb { 3 } else { 1 };
            let per = polys * 6;
            let base = (y * p.width + x) * per;
            let a = (0..polys)
                .map(|c| {
                    (0..6)
                        .map(|i| {
                            (p.coeffs[base + c * 6 + i] as f64 - p.bias[i] as f64)
                                * p.scale[i] as f64
                                / 255.0
                        })
                        .collect()
                })
                .collect();
            let col = if p.rgb.is_empty() {
                [1.0; 3]
            } else {
                let k = (y * p.width + x) * 3;
                [0, 1, 2].map(|c| p.rgb[k + c] as f64 / 255.0)
            };
            (a, col, polys == 1)
        }
        Rti::Hsh(h) => {
            let a = (0..3)
                .map(|c| {
                    (0..h.terms)
                        .map(|k| {
                            let byte = h.data[(y * h.width + x) * 3 * h.terms + c * h.terms + k];
                            byte as f64 / 255.0 * h.scale[k] as f64 + h.bias[k] as f64
                        })
                        .collect()
                })
                .collect();
            (a, [1.0; 3], false)
        }
        Rti::Web(_) => panic!("this oracle is for PTM and HSH; tests/web.rs checks web RTIs"),
    }
}

/// The f64 per-light sum with the grid's bilinear blend, written from the definitions.
fn exact(rti: &Rti, nodes: &[Vec<(DVec3, DVec3)>], srgb: bool) -> Vec<f64> {
    let (w, h) = (rti.width(), rti.height());
    let k = (nodes.len() as f64).sqrt() as usize;
    let terms = rti.basis().terms();
    let cell = |i: usize, n: usize| -> (usize, f64) {
        if k == 1 {
            return (0, 0.0);
        }
        let g = ((i as f64 + 0.5) / n as f64 * (k - 1) as f64).clamp(0.0, (k - 1) as f64);
        let lo = (g.floor() as usize).min(k - 2);
        (lo, g - lo as f64)
    };
    let phis: Vec<Vec<(Vec<f64>, DVec3)>> = nodes
        .iter()
        .map(|ls| {
            ls.iter()
                .filter(|(d, rgb)| d.z > 0.0 && *rgb != DVec3::ZERO)
                .map(|(d, rgb)| {
                    let mut phi = vec![0f64; terms];
                    rti.basis().eval(d.as_vec3(), &mut phi);
                    (phi, *rgb)
                })
                .collect()
        })
        .collect();
    let mut out = vec![0f64; w * h * 3];
    for y in 0..h {
        let (r0, fy) = cell(y, h);
        for x in 0..w {
            let (c0, fx) = cell(x, w);
            let (a, col, shared) = pixel(rti, x, y);
            let corners = [
                (r0, c0, (1.0 - fy) * (1.0 - fx)),
                (r0, c0 + 1, (1.0 - fy) * fx),
                (r0 + 1, c0, fy * (1.0 - fx)),
                (r0 + 1, c0 + 1, fy * fx),
            ];
            for (r, c, wgt) in corners {
                if wgt == 0.0 || r >= k || c >= k {
                    continue;
                }
                for (phi, rgb) in &phis[r * k + c] {
                    for ch in 0..3 {
                        let poly = &a[if shared { 0 } else { ch }];
                        let l: f64 = poly.iter().zip(phi).map(|(a, p)| a * p).sum::<f64>().max(0.0);
                        let v = if shared { col[ch] * l } else { l };
                        let v = if srgb { decode(v) } else { v };
                        out[(y * w + x) * 3 + ch] += wgt * rgb[ch] * v;
                    }
                }
            }
        }
    }
    out
}

/// The largest difference of the display bytes (at one exposure) and the largest
/// difference in linear light over the image's largest value.
fn differences(got: &[f32], want: &[f64]) -> (u8, f64) {
    let mean = want.iter().sum::<f64>() / want.len().max(1) as f64;
    let exposure = if mean > 0.0 { 0.18 / mean } else { 1.0 };
    let want32: Vec<f32> = want.iter().map(|v| *v as f32).collect();
    let (a, b) = (display_from_linear(got, exposure), display_from_linear(&want32, exposure));
    let levels = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0);
    let peak = want.iter().fold(0f64, |m, v| m.max(v.abs())).max(1e-30);
    let lin = got.iter().zip(want).map(|(g, w)| (*g as f64 - w).abs()).fold(0f64, f64::max) / peak;
    (levels, lin)
}

fn models(w: usize, h: usize, seed: u64) -> Vec<(&'static str, Rti)> {
    vec![
        ("ptm-rgb", ptm(PtmFormat::Rgb, w, h, seed, 1.0)),
        ("ptm-lrgb", ptm(PtmFormat::Lrgb, w, h, seed, 1.0)),
        ("ptm-lum", ptm(PtmFormat::Lum, w, h, seed, 1.0)),
        ("hsh4", hsh(4, w, h, seed)),
        ("hsh9", hsh(9, w, h, seed)),
        ("hsh16", hsh(16, w, h, seed)),
    ]
}

fn check(name: &str, rti: &Rti, nodes: &[Vec<(DVec3, DVec3)>], max_lin: f64) {
    for enc in [Encoding::Srgb, Encoding::Linear] {
        let want = exact(rti, nodes, enc == Encoding::Srgb);
        assert!(want.iter().any(|v| *v > 0.0), "{name}: a black test image tests nothing");
        for build in Build::available() {
            let got = per_light_with(build, rti, nodes, enc);
            let (levels, lin) = differences(&got, &want);
            assert!(
                levels <= 1 && lin <= max_lin,
                "{name} {enc:?} {build:?} {}x{} K={}: {levels} levels, {lin:e} linear",
                rti.width(),
                rti.height(),
                (nodes.len() as f64).sqrt()
            );
        }
    }
}

#[test]
fn every_build_matches_the_f64_sum_on_every_model_and_width() {
    // 300 lights: more than one f32 chunk of 256.
    let one = vec![lights(300, 11)];
    for w in [1, 7, 8, 9, 15, 16, 17, 40] {
        for (name, rti) in models(w, 2, w as u64 + 3) {
            check(name, &rti, &one, 5e-4);
        }
    }
}

#[test]
fn every_build_matches_the_f64_sum_across_a_grid() {
    let nine: Vec<_> = (0..9).map(|i| lights(40, 100 + i)).collect();
    for (name, rti) in models(37, 9, 5) {
        check(name, &rti, &nine, 5e-4);
    }
}

#[test]
fn values_beyond_the_fitted_octaves_take_the_exact_decode() {
    // Gains that put values above AVX2's eight octaves (x > 10) and above all sixteen
    // (x > 660): the range check must route them to the formula.
    let one = vec![lights(50, 21)];
    for gain in [30.0, 3000.0] {
        let rti = ptm(PtmFormat::Rgb, 19, 2, 9, gain);
        check("ptm-rgb (large)", &rti, &one, 5e-4);
        let rti = ptm(PtmFormat::Lrgb, 19, 2, 9, gain);
        check("ptm-lrgb (large)", &rti, &one, 5e-4);
    }
}

#[test]
fn no_lights_in_front_give_black() {
    let rti = ptm(PtmFormat::Lrgb, 9, 2, 1, 1.0);
    let behind = vec![vec![(DVec3::new(0.0, 0.0, -1.0), DVec3::ONE)]];
    for build in Build::available() {
        assert!(per_light_with(build, &rti, &behind, Encoding::Srgb).iter().all(|v| *v == 0.0));
    }
}

#[test]
fn real_relight_fits_match_the_f64_sum() {
    let Some(dir) = common::shared_data("rti/relight_cli_fits") else { return };
    let nodes = vec![lights(64, 31)];
    for file in ["full72_ptm_lrgb.ptm", "full72_ptm_rgb.ptm", "full72_hsh9.rti"] {
        let rti = vitrine::rti::RtiFile::load(&dir.join(file)).expect(file).rti;
        let sub = vitrine::relight::metrics::subsample(&rti, 24);
        let enc = Encoding::Srgb;
        let want = exact(&sub, &nodes, true);
        for build in Build::available() {
            let got = per_light_with(build, &sub, &nodes, enc);
            let (levels, lin) = differences(&got, &want);
            assert!(levels <= 1 && lin <= 5e-4, "{file} {build:?}: {levels} levels, {lin:e}");
        }
    }
}
