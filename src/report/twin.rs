//! The models the report compares beside the artwork itself.
//!
//! - The **twin**: the paper's claim compares HSH with PTM, an artwork is one of them. The
//!   twin is the other (an HSH of 9 terms, RTIBuilder's default, for a PTM; a PTM LRGB for
//!   an HSH) fitted to the artwork's own renderings at its capture's light directions, so
//!   it is the same surface, constrained where the capture was and free elsewhere, as a
//!   real fit is.
//! - The **synthetic capture** of [`crate::rti::synth`]: PTM and HSH fitted to its
//!   photographs, relit under the map, and compared with the surface's true rendering under
//!   that map (its reflectance integrated over every texel, shadows included), so the report
//!   separates what the fit loses from what the method loses.

use glam::Vec3;
use rand::SeedableRng;
use rayon::prelude::*;
use serde::Serialize;

use super::SynthRow;
use crate::envmap::LatLong;
use crate::relight::frame::ArtworkFrame;
use crate::relight::grid::{linear_image, SumGrid};
use crate::relight::metrics::Reference;
use crate::relight::metrics::{illuminance_ratio, in_artwork};
use crate::relight::per_light::per_light_image;
use crate::relight::{self, Environment, Method, Options, RelightError};
use crate::rti::capture::Capture;
use crate::rti::eval::{Decode, PointLight};
use crate::rti::fit::{fit, FitOptions, Model};
use crate::rti::synth::{dome_lights, SynthCapture, SynthOptions};
use crate::rti::{Encoding, Rti};

/// How the twin was made.
#[derive(Debug, Clone, Serialize)]
pub struct TwinInfo {
    /// `hsh9` or `ptm-lrgb`.
    pub model: &'static str,
    /// The light directions it was fitted at.
    pub lights: usize,
    /// `capture` (the artwork's own capture directions) or `dome` (72 dome lights, 15–80°).
    pub lights_from: &'static str,
    /// σ_max / σ_min of the fit's design matrix at those lights (infinite when they do
    /// not determine the coefficients).
    pub condition_number: f64,
    /// RMS of the twin against the PTM's renderings at those lights (8-bit levels).
    pub rms_error_levels: f64,
}

fn fit_err(e: crate::rti::RtiError) -> RelightError {
    RelightError::Unsupported(format!("fitting the report's models: {e}"))
}

/// The capture of `rti` rendered at `lights` (exact decode, clamped to the 8-bit range).
fn rendered_capture(rti: &Rti, lights: &[Vec3]) -> Capture {
    let (w, h) = (rti.width(), rti.height());
    let images = lights
        .par_iter()
        .map(|l| {
            let pl = PointLight::new(rti, *l, Decode::Exact);
            let mut img = vec![0u16; w * h * 3];
            let mut row = vec![0f32; w * 3];
            for y in 0..h {
                pl.row(y, &mut row);
                for (d, v) in img[y * w * 3..(y + 1) * w * 3].iter_mut().zip(&row) {
                    *d = (v.clamp(0.0, 255.0) / 255.0 * 65535.0).round() as u16;
                }
            }
            img
        })
        .collect();
    Capture {
        lp_path: "rendered.lp".into(),
        width: w,
        height: h,
        lights: lights.to_vec(),
        images,
        bit_depth: 16,
    }
}

/// The twin of an artwork in the other family: for a PTM an HSH of 9 terms, for an HSH a
/// PTM LRGB, fitted to the artwork's renderings at its capture's lights (72 dome lights
/// where those are not known).
pub fn twin(rti: &Rti, capture_lights: &[Vec3]) -> Result<(Rti, TwinInfo), RelightError> {
    let (lights, from) = if capture_lights.len() >= 9 {
        (capture_lights.to_vec(), "capture")
    } else {
        (dome_lights(72, &mut rand_chacha::ChaCha8Rng::seed_from_u64(1)), "dome")
    };
    let model = match rti {
        Rti::Ptm(_) | Rti::Web(_) => Model::Hsh9,
        Rti::Hsh(_) => Model::PtmLrgb,
    };
    let cap = rendered_capture(rti, &lights);
    let (file, report) =
        fit(&cap, &FitOptions { model, ridge: None, linear: false }, &|_| {}).map_err(fit_err)?;
    let info = TwinInfo {
        model: model.name(),
        lights: lights.len(),
        lights_from: from,
        condition_number: report.condition_number,
        rms_error_levels: report.rms_error_levels,
    };
    Ok((file.rti, info))
}

/// Pixels per side of the synthetic capture (the truth marches a shadow ray per pixel per
/// texel, so it stays small).
pub const SYNTH_SIDE: usize = 32;
/// Height of the map the synthetic capture is lit by, texels (the width is twice).
pub const SYNTH_MAP_HEIGHT: usize = 16;

/// The synthetic capture and its PTM and HSH fits, made once for every environment.
pub struct Synthetic {
    synth: SynthCapture,
    fits: Vec<(&'static str, Rti, &'static [Method])>,
}

impl Synthetic {
    /// Render the synthetic capture (48 lights, seed 1) and fit a PTM LRGB and an
    /// HSH of 9 terms to it.
    pub fn new() -> Result<Self, RelightError> {
        let synth = SynthCapture::render(&SynthOptions {
            width: SYNTH_SIDE,
            height: SYNTH_SIDE,
            lights: 48,
            seed: 1,
        });
        let cap = synth.to_capture();
        let mut fits = Vec::new();
        for (name, model, methods) in [
            ("ptm-lrgb", Model::PtmLrgb, &[Method::Moments, Method::Lights][..]),
            ("hsh9", Model::Hsh9, &[Method::HshSh, Method::HshDirect][..]),
        ] {
            let (file, _) = fit(&cap, &FitOptions { model, ridge: None, linear: false }, &|_| {})
                .map_err(fit_err)?;
            fits.push((name, file.rti, methods));
        }
        Ok(Self { synth, fits })
    }

    /// The fits under `base` (halved to [`SYNTH_MAP_HEIGHT`]) against the surface's true
    /// rendering.
    pub fn rows(
        &self,
        base: &LatLong,
        frame: &ArtworkFrame,
        e_c: f64,
    ) -> Result<Vec<SynthRow>, RelightError> {
        let mut map = base.clone();
        while map.height() > SYNTH_MAP_HEIGHT {
            match map.halved() {
                Some(m) => map = m,
                None => break,
            }
        }
        let synth = &self.synth;
        let lights = in_artwork(&relight::texel_lights(&map, frame.normal), frame, e_c);
        let front: Vec<(Vec3, Vec3)> = lights
            .iter()
            .filter(|(d, _)| d.z > 0.0)
            .map(|(d, rgb)| (d.as_vec3(), rgb.as_vec3()))
            .collect();
        let k = synth.exposure();
        let truth: Vec<f32> = (0..SYNTH_SIDE * SYNTH_SIDE)
            .into_par_iter()
            .flat_map_iter(|i| {
                let (x, y) = (i % SYNTH_SIDE, i / SYNTH_SIDE);
                let sum: Vec3 = front.iter().map(|(d, rgb)| *rgb * synth.radiance(x, y, *d)).sum();
                (sum * k).to_array()
            })
            .collect();
        let ratio = illuminance_ratio(&lights);
        let exposure = if ratio > 0.0 { 1.0 / ratio } else { 1.0 };
        let truth = Reference::new(truth, exposure);
        let env = Environment::Map(map.clone());
        let mut rows = Vec::new();
        for (model, rti, methods) in &self.fits {
            let reference = per_light_image(rti, &lights, Encoding::Srgb);
            let fit_ref = Reference::new(reference.clone(), exposure);
            rows.push(SynthRow {
                model,
                method: "reference",
                vs_truth: truth.compare(&reference),
                vs_reference: fit_ref.compare(&reference),
            });
            for &method in methods.iter() {
                let opts = Options::new(method, Encoding::Srgb, e_c);
                let (sums, _) = relight::sums_of(rti, &env, frame, &opts)?;
                let img = linear_image(rti, &SumGrid::single(sums), Encoding::Srgb);
                rows.push(SynthRow {
                    model,
                    method: method.name(),
                    vs_truth: truth.compare(&img),
                    vs_reference: fit_ref.compare(&img),
                });
            }
        }
        Ok(rows)
    }
}
