//! The viewer decode (`Decode::Viewer`, the PNG of `vitrine relight`) against RTIViewer's
//! own arithmetic, written out here: the PTM scale is a C `float`, so
//! `(int)((byte − bias) · scale)` is a single-precision product truncated to an integer;
//! the polynomial is evaluated in `float` and `tobyte` clamps and truncates. Scales that
//! are not powers of two (0.3, 0.6, 0.7 — `gilded-icon.ptm` has 0.30 to 1.09) make the
//! float product land on an integer where the exact product falls just short of it.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use glam::Vec3;
use vitrine::rti::eval::{Decode, PointLight};
use vitrine::rti::ptm::{Ptm, PtmFormat, PtmVersion};
use vitrine::rti::Rti;

/// Every coefficient byte at every position: pixel x of row y has byte
/// `(x + 37·y + 11·i) mod 256` for coefficient i, so each byte value meets each scale.
fn ptm(format: PtmFormat, scale: [f32; 6], bias: [i32; 6]) -> Ptm {
    let (width, height) = (256, 4);
    let polys = format.polynomials();
    let mut coeffs = Vec::with_capacity(width * height * polys * 6);
    let mut rgb = Vec::new();
    for y in 0..height {
        for x in 0..width {
            for p in 0..polys {
                for i in 0..6 {
                    coeffs.push(((x + 37 * y + 11 * i + 83 * p) % 256) as u8);
                }
            }
            if format.has_rgb() {
                rgb.extend([(x % 256) as u8, ((x * 7 + y) % 256) as u8, 255 - x as u8]);
            }
        }
    }
    Ptm { version: PtmVersion::V1_2, format, width, height, scale, bias, coeffs, rgb }
}

/// RTIViewer's value of channel `c` at pixel `(x, y)` under the light (u, v).
fn rtiviewer(p: &Ptm, x: usize, y: usize, c: usize, u: f32, v: f32) -> i32 {
    let stride = p.format.polynomials() * 6;
    let poly = if p.format == PtmFormat::Rgb { c } else { 0 };
    let base = (y * p.width + x) * stride + poly * 6;
    let a: Vec<f32> = (0..6)
        .map(|i| ((p.coeffs[base + i] as i32 - p.bias[i]) as f32 * p.scale[i]) as i32 as f32)
        .collect();
    let l = a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5];
    let value =
        if p.format.has_rgb() { p.rgb[(y * p.width + x) * 3 + c] as f32 * (l / 255.0) } else { l };
    value.clamp(0.0, 255.0) as i32
}

/// Worst difference in levels between ours and RTIViewer's over every pixel, channel and
/// light, and how many channel values differ at all.
fn compare(p: &Ptm) -> (i32, usize) {
    let rti = Rti::Ptm(p.clone());
    let lights = [
        Vec3::Z,
        Vec3::new(0.3, 0.2, 1.0).normalize(),
        Vec3::new(-0.6, 0.5, 0.62).normalize(),
        Vec3::new(0.7, -0.7, 0.14).normalize(),
        Vec3::new(0.05, 0.9, 0.43).normalize(),
    ];
    let (mut worst, mut differ) = (0, 0);
    for light in lights {
        let ours = PointLight::new(&rti, light, Decode::Viewer).image_8bit();
        for y in 0..p.height {
            for x in 0..p.width {
                for c in 0..3 {
                    let theirs = rtiviewer(p, x, y, c, light.x, light.y);
                    let d = (ours[(y * p.width + x) * 3 + c] as i32 - theirs).abs();
                    worst = worst.max(d);
                    differ += usize::from(d > 0);
                }
            }
        }
    }
    (worst, differ)
}

#[test]
fn viewer_decode_is_rtiviewers_single_precision_product() {
    // Biases as in real files (gilded-icon.ptm: 254 254 121 34 107 0).
    let bias = [254, 254, 121, 34, 107, 0];
    for format in [PtmFormat::Lrgb, PtmFormat::Rgb, PtmFormat::Lum] {
        for scale in [
            [0.3, 0.6, 0.7, 0.3, 0.6, 0.7],
            [0.7, 0.7, 0.7, 0.7, 0.7, 0.7],
            [0.6, 0.3, 0.6, 0.3, 0.6, 0.3],
            [0.30517, 0.58, 0.71, 1.09, 0.4163, 0.9],
        ] {
            let p = ptm(format, scale, bias);
            let (worst, differ) = compare(&p);
            let total = p.width * p.height * 3 * 5;
            eprintln!("{format:?} {scale:?}: worst {worst} levels, {differ} of {total} differ");
            assert!(worst <= 1, "{format:?} scales {scale:?}: {worst} levels from RTIViewer");
            // Only float summation order may differ, rarely: not a systematic offset.
            assert!(differ * 100 < total, "{format:?} {scale:?}: {differ} of {total} differ");
        }
    }
}
