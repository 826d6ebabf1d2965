//! How far one relit image is from another: in linear light (relative RMSE, maximum) and
//! as the eye sees the display image (CIEDE2000 through `palette`, brightness and colour
//! shift in CIELAB), on an evaluation grid of the artwork's pixels ([`subsample`]).

use palette::color_difference::Ciede2000;
use palette::{IntoColor, Lab, Srgb};
use serde::Serialize;

use glam::DVec3;

use super::display::display_from_linear;
use super::frame::ArtworkFrame;
use super::per_light::per_light_image;
use crate::color::luminance;
use crate::envmap::LatLong;
use crate::rti::{Encoding, Rti};
use crate::sampling::DirLight;
pub use crate::stats::quantile;

/// A reference image prepared once for many comparisons.
pub struct Reference {
    /// The reference image in linear light (RGB floats, rows top-down, 1.0 = full scale
    /// under `E_c`).
    pub linear: Vec<f32>,
    /// The multiplier every compared image is displayed with (one fixed exposure).
    pub exposure: f64,
    lab: Vec<Lab>,
    sum_sq: f64,
    peak: f64,
    luminance_sum: f64,
}

/// The differences of one image from a [`Reference`].
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct Errors {
    /// `‖x − r‖₂ / ‖r‖₂` over every channel of every pixel (linear light).
    pub rel_rmse: f64,
    /// `max |x − r| / max r` (linear light).
    pub max_error: f64,
    /// 95th percentile of CIEDE2000 between the display images (below 1: invisible).
    pub de95: f64,
    /// Mean CIEDE2000 between the display images.
    pub de_mean: f64,
    /// Mean luminance of the image over the reference's (1: as bright).
    pub brightness_ratio: f64,
    /// Mean Δa* of the display images (image − reference): the red–green shift.
    pub da: f64,
    /// Mean Δb* of the display images (image − reference): the yellow–blue shift.
    pub db: f64,
    /// Every value finite.
    pub finite: bool,
}

/// CIELAB (D65) of RGBA8 display pixels.
pub fn lab_of_display(rgba: &[u8]) -> Vec<Lab> {
    rgba.chunks_exact(4)
        .map(|p| Srgb::new(p[0], p[1], p[2]).into_format::<f32>().into_color())
        .collect()
}

fn image_luminance(linear: &[f32]) -> f64 {
    linear
        .chunks_exact(3)
        .map(|p| luminance(glam::DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)))
        .sum()
}

impl Reference {
    /// `exposure` multiplies the linear image before the display curve.
    pub fn new(linear: Vec<f32>, exposure: f64) -> Self {
        let lab = lab_of_display(&display_from_linear(&linear, exposure));
        let sum_sq = linear.iter().map(|v| (*v as f64).powi(2)).sum();
        let peak = linear.iter().fold(0.0f64, |m, v| m.max(*v as f64));
        let luminance_sum = image_luminance(&linear);
        Self { linear, exposure, lab, sum_sq, peak, luminance_sum }
    }

    /// CIEDE2000 of every pixel of `image` (linear RGB, the reference's size) against the
    /// reference, both displayed at the reference's exposure, in pixel order; `None` for an
    /// image of another size or with a non-finite value.
    pub fn delta_e(&self, image: &[f32]) -> Option<Vec<f64>> {
        if image.len() != self.linear.len() || !image.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(self.delta_e_of(&lab_of_display(&display_from_linear(image, self.exposure))))
    }

    /// CIEDE2000 of display pixels (CIELAB) against the reference's.
    fn delta_e_of(&self, lab: &[Lab]) -> Vec<f64> {
        lab.iter().zip(&self.lab).map(|(a, b)| a.difference(*b) as f64).collect()
    }

    /// The errors of `image` (linear RGB, the reference's size) against the reference, both
    /// displayed at the reference's exposure for the CIELAB figures. An image of another
    /// size or with a non-finite value gives `finite: false` and zeros.
    pub fn compare(&self, image: &[f32]) -> Errors {
        let finite = image.iter().all(|v| v.is_finite());
        if !finite || image.len() != self.linear.len() {
            return Errors { finite: false, ..Errors::default() };
        }
        let (mut sq, mut max) = (0.0f64, 0.0f64);
        for (x, r) in image.iter().zip(&self.linear) {
            let d = (*x as f64 - *r as f64).abs();
            sq += d * d;
            max = max.max(d);
        }
        let lab = lab_of_display(&display_from_linear(image, self.exposure));
        let mut de = self.delta_e_of(&lab);
        let n = de.len().max(1) as f64;
        let de_mean = de.iter().sum::<f64>() / n;
        let (da, db) = lab.iter().zip(&self.lab).fold((0.0, 0.0), |(sa, sb), (a, b)| {
            (sa + (a.a - b.a) as f64, sb + (a.b - b.b) as f64)
        });
        let ratio = |num: f64, den: f64| if den > 0.0 { num / den } else { 0.0 };
        Errors {
            rel_rmse: if self.sum_sq > 0.0 { (sq / self.sum_sq).sqrt() } else { sq.sqrt() },
            max_error: ratio(max, self.peak),
            de95: quantile(&mut de, 0.95),
            de_mean,
            brightness_ratio: ratio(image_luminance(image), self.luminance_sum),
            da: da / n,
            db: db / n,
            finite,
        }
    }
}

/// `reference` on a map over `rti`'s pixels: every texel a light
/// ([`super::texel_lights`]) through `per-light`, displayed at the exposure that shows its
/// own centre at the capture's level (`1 / ` its [`illuminance_ratio`]; the one exposure
/// every image compared with it is displayed at).
pub fn map_reference(
    rti: &Rti,
    encoding: Encoding,
    map: &LatLong,
    frame: &ArtworkFrame,
    e_c: f64,
) -> Reference {
    let lights = in_artwork(&super::texel_lights(map, frame.normal), frame, e_c);
    let ratio = illuminance_ratio(&lights);
    let linear = per_light_image(rti, &lights, encoding);
    let exposure = if ratio > 0.0 && ratio.is_finite() { 1.0 / ratio } else { 1.0 };
    Reference::new(linear, exposure)
}

/// Lights in the artwork frame, divided by `E_c`: what `per-light` takes.
pub fn in_artwork(lights: &[DirLight], frame: &ArtworkFrame, e_c: f64) -> Vec<(DVec3, DVec3)> {
    lights.iter().map(|l| (frame.to_artwork(l.direction), l.rgb / e_c)).collect()
}

/// The illuminance of artwork-frame lights over `E_c` (luminance; lights behind the
/// artwork give none).
pub fn illuminance_ratio(lights: &[(DVec3, DVec3)]) -> f64 {
    luminance(lights.iter().map(|(d, rgb)| *rgb * d.z.max(0.0)).sum())
}

/// Every `step`-th pixel of `rti` (rows and columns) as an RTI of its own, so that any
/// method runs on it unchanged; `step` is chosen so the grid has about `side` pixels on its
/// longer edge.
pub fn subsample(rti: &Rti, side: usize) -> Rti {
    let (w, h) = (rti.width(), rti.height());
    let step = w.max(h).div_ceil(side.max(1)).max(1);
    let xs: Vec<usize> = (0..w).step_by(step).map(|x| x + (step / 2).min(w - 1 - x)).collect();
    let ys: Vec<usize> = (0..h).step_by(step).map(|y| y + (step / 2).min(h - 1 - y)).collect();
    let pick = |bytes: &[u8], per: usize| -> Vec<u8> {
        let mut out = Vec::with_capacity(xs.len() * ys.len() * per);
        for &y in &ys {
            for &x in &xs {
                let i = (y * w + x) * per;
                out.extend_from_slice(&bytes[i..i + per]);
            }
        }
        out
    };
    rti.with_pixels(xs.len(), ys.len(), pick)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_matches_itself_and_a_brighter_one_does_not() {
        let img: Vec<f32> = (0..300).map(|i| 0.1 + (i % 7) as f32 * 0.05).collect();
        let r = Reference::new(img.clone(), 1.0);
        let same = r.compare(&img);
        assert_eq!((same.rel_rmse, same.de95, same.max_error), (0.0, 0.0, 0.0));
        assert!((same.brightness_ratio - 1.0).abs() < 1e-12);
        let brighter: Vec<f32> = img.iter().map(|v| v * 1.1).collect();
        let e = r.compare(&brighter);
        assert!((e.rel_rmse - 0.1).abs() < 1e-6, "{e:?}");
        assert!((e.brightness_ratio - 1.1).abs() < 1e-6);
        assert!(e.de95 > 1.0, "10 % brighter is visible: {e:?}");
        let nan = vec![f32::NAN; 300];
        assert!(!r.compare(&nan).finite);
    }

    #[test]
    fn ciede2000_matches_sharma_pair_one() {
        // Sharma, Wu & Dalal (2005), test pair 1: ΔE00 = 2.0425.
        let a: Lab = Lab::new(50.0, 2.6772, -79.7751);
        let b = Lab::new(50.0, 0.0, -82.7485);
        let de: f32 = a.difference(b);
        assert!((de - 2.0425).abs() < 1e-3, "{de}");
    }
}
