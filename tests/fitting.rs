//! Fitting numerics: exact recovery, quantisation bounds, ill-conditioned light sets.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use glam::Vec3;
use vitrine::rti::basis::Basis;
use vitrine::rti::capture::Capture;
use vitrine::rti::fit::{design_matrix, fit, FitOptions, Model, Projector, WARN_CONDITION};
use vitrine::rti::synth::dome_lights;
use vitrine::rti::Rti;

fn lights(n: usize) -> Vec<Vec3> {
    use rand::SeedableRng;
    dome_lights(n, &mut rand_chacha::ChaCha8Rng::seed_from_u64(3))
}

/// A known polynomial (and a known HSH combination) is recovered to rounding error from
/// noise-free observations at the capture lights.
#[test]
fn projector_recovers_known_coefficients_exactly() {
    for basis in
        [Basis::Ptm, Basis::Hsh { terms: 4 }, Basis::Hsh { terms: 9 }, Basis::Hsh { terms: 16 }]
    {
        let t = basis.terms();
        let ls = lights(40);
        let truth: Vec<f64> = (0..t).map(|i| (i as f64 * 0.37).sin() * 50.0 + 3.0).collect();
        let a = design_matrix(&basis, &ls);
        let obs: Vec<f64> =
            (0..ls.len()).map(|k| (0..t).map(|j| a[(k, j)] * truth[j]).sum()).collect();
        let proj = Projector::new(basis.clone(), &ls, None).unwrap();
        let mut got = vec![0.0; t];
        proj.apply(&obs, &mut got);
        for (g, w) in got.iter().zip(&truth) {
            assert!((g - w).abs() < 1e-9 * 50.0, "{basis:?}: {got:?} vs {truth:?}");
        }
    }
}

/// End to end through 16-bit images and 8-bit quantisation: a capture rendered from a
/// known per-pixel polynomial fits back to it within half a quantisation step.
#[test]
fn ptm_fit_is_within_half_a_quantisation_step() {
    let (w, h) = (16, 8);
    let ls = lights(30);
    let coef_at = |x: usize, y: usize| -> [f64; 6] {
        let (fx, fy) = (x as f64 / w as f64, y as f64 / h as f64);
        [
            -40.0 * fx,
            -30.0 * fy,
            10.0 * (fx - fy),
            60.0 * fx - 20.0,
            50.0 * fy - 10.0,
            120.0 + 40.0 * fx,
        ]
    };
    let images: Vec<Vec<u16>> = ls
        .iter()
        .map(|l| {
            let phi = vitrine::rti::basis::ptm_basis(*l);
            let mut img = Vec::with_capacity(w * h * 3);
            for y in 0..h {
                for x in 0..w {
                    let v: f64 = coef_at(x, y).iter().zip(&phi).map(|(a, p)| a * p).sum();
                    let s = (v / 255.0 * 65535.0).round().clamp(0.0, 65535.0) as u16;
                    img.extend([s, s, s]);
                }
            }
            img
        })
        .collect();
    let capture = Capture {
        lp_path: "mem.lp".into(),
        width: w,
        height: h,
        lights: ls,
        images,
        bit_depth: 16,
    };
    let (file, report) = fit_with(&capture, Model::PtmRgb, None).unwrap();
    let Rti::Ptm(ptm) = &file.rti else { panic!("expected a PTM") };
    for y in 0..h {
        for x in 0..w {
            let truth = coef_at(x, y);
            for c in 0..3 {
                let got = ptm.coefficients(x, y, c);
                for i in 0..6 {
                    // Half a step of quantisation plus the 16-bit sampling of the images.
                    let tol = 0.5 * ptm.scale[i] as f64 * 1.0001 + 0.02;
                    assert!(
                        (got[i] as f64 - truth[i]).abs() <= tol,
                        "({x},{y}) a{i}: {} vs {}",
                        got[i],
                        truth[i]
                    );
                }
            }
            // Bias stays a byte and a = 0 is representable.
            assert!(ptm.bias.iter().all(|b| (0..=255).contains(b)));
        }
    }
    assert!(report.rms_error_levels < 0.5, "RMS {}", report.rms_error_levels);
}

/// Fit `capture` with `model` and optional ridge (sRGB, no progress).
fn fit_with(
    capture: &Capture,
    model: Model,
    ridge: Option<f64>,
) -> Result<(vitrine::rti::RtiFile, vitrine::rti::fit::FitReport), vitrine::rti::RtiError> {
    fit(capture, &FitOptions { model, ridge, linear: false }, &|_| {})
}

fn capture_with(ls: Vec<Vec3>) -> Capture {
    let n = ls.len();
    Capture {
        lp_path: "mem.lp".into(),
        width: 4,
        height: 3,
        images: (0..n).map(|k| vec![(1000 + 500 * k) as u16; 4 * 3 * 3]).collect(),
        lights: ls,
        bit_depth: 16,
    }
}

fn all_finite(file: &vitrine::rti::RtiFile) -> bool {
    match &file.rti {
        Rti::Ptm(p) => p.scale.iter().all(|s| s.is_finite()),
        Rti::Hsh(h) => h.scale.iter().chain(&h.bias).all(|s| s.is_finite()),
        Rti::Web(w) => w.model.scale.iter().chain(&w.model.bias).all(|s| s.is_finite()),
    }
}

/// All lights within 5° of each other (2.5° of a centre): warned about (or refused), never
/// NaN.
#[test]
fn lights_within_five_degrees_warn_or_refuse() {
    let centre = Vec3::new(0.3, 0.2, 0.93).normalize();
    let ls: Vec<Vec3> = (0..24)
        .map(|i| {
            let a = i as f32 * 0.7;
            let r = 2.5f32.to_radians() * ((i % 5) as f32 + 1.0) / 5.0;
            (centre + Vec3::new(a.cos(), a.sin(), 0.0) * r.tan()).normalize()
        })
        .collect();
    for model in [Model::PtmLrgb, Model::Hsh9, Model::Hsh16] {
        match fit_with(&capture_with(ls.clone()), model, None) {
            Ok((file, report)) => {
                eprintln!(
                    "{model:?}: condition {:.3e}, warnings {:?}",
                    report.condition_number, report.warnings
                );
                assert!(
                    report.warnings.iter().any(|w| w.contains("lie within")),
                    "{:?}",
                    report.warnings
                );
                if report.condition_number > WARN_CONDITION {
                    assert!(report.warnings.iter().any(|w| w.contains("ill-conditioned")));
                }
                assert!(all_finite(&file) && report.rms_error_levels.is_finite());
            }
            Err(e) => assert!(e.to_string().contains("a ridge such as 1e-3"), "{e}"),
        }
        let (file, report) = fit_with(&capture_with(ls.clone()), model, Some(1e-3)).unwrap();
        assert!(all_finite(&file) && report.rms_error_levels.is_finite());
    }
}

/// All lights on the horizon: u² + v² = 1 makes the PTM design singular; for HSH the
/// horizon clamp puts every light at one elevation. Refused, unless regularised.
#[test]
fn horizon_lights_are_refused() {
    let ls: Vec<Vec3> = (0..20)
        .map(|i| {
            let a = i as f32 * std::f32::consts::TAU / 20.0;
            Vec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    for model in [Model::PtmLrgb, Model::PtmRgb, Model::Hsh9] {
        let err = fit_with(&capture_with(ls.clone()), model, None)
            .err()
            .unwrap_or_else(|| panic!("{model:?} accepted horizon lights"));
        assert!(err.to_string().contains("do not determine"), "{err}");
        let (file, _) = fit_with(&capture_with(ls.clone()), model, Some(1e-2)).unwrap();
        assert!(all_finite(&file));
    }
}

/// Fewer lights than terms, and coincident lights, are refused with the fix named.
#[test]
fn too_few_or_coincident_lights_are_refused() {
    let err = fit_with(&capture_with(lights(5)), Model::PtmLrgb, None).err().unwrap();
    assert!(err.to_string().contains("5 lights cannot determine 6"), "{err}");
    let err = fit_with(&capture_with(lights(12)), Model::Hsh16, None).err().unwrap();
    assert!(err.to_string().contains("12 lights cannot determine 16"), "{err}");
    let same = vec![Vec3::new(0.1, 0.2, 0.97).normalize(); 10];
    let err = fit_with(&capture_with(same.clone()), Model::PtmRgb, None).err().unwrap();
    assert!(err.to_string().contains("coincident"), "{err}");
    let (file, report) = fit_with(&capture_with(lights(5)), Model::PtmLrgb, Some(1e-3)).unwrap();
    assert!(all_finite(&file) && report.rms_error_levels.is_finite());
    assert!(fit_with(&capture_with(lights(12)), Model::PtmLrgb, Some(-1.0)).is_err());
}

/// A synthetic capture fits with small error, and a linear fit is marked linear.
#[test]
fn synthetic_capture_fits_and_linear_is_recorded() {
    use vitrine::rti::synth::{SynthCapture, SynthOptions};
    let synth = SynthCapture::render(&SynthOptions { width: 48, height: 40, lights: 36, seed: 5 });
    let capture = synth.to_capture();
    let (srgb, r1) = fit_with(&capture, Model::Hsh16, None).unwrap();
    let (lin, r2) =
        fit(&capture, &FitOptions { model: Model::Hsh16, ridge: None, linear: true }, &|_| {})
            .unwrap();
    assert_eq!(srgb.sidecar.encoding, vitrine::rti::Encoding::Srgb);
    assert_eq!(lin.sidecar.encoding, vitrine::rti::Encoding::Linear);
    assert!(
        r1.rms_error_levels < 20.0 && r2.rms_error_levels < 20.0,
        "{} {}",
        r1.rms_error_levels,
        r2.rms_error_levels
    );
}

/// 16-bit PNG and TIFF photographs load at full depth (8-bit ones are scaled by 257), and
/// grey images become RGB.
#[test]
fn sixteen_bit_and_grey_photographs_load() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let img16 = image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_fn(3, 2, |x, y| {
        image::Rgb([1000 * x as u16 + 7, 30000 + y as u16, 65535])
    });
    img16.save(d.join("a.png")).unwrap();
    img16.save(d.join("b.tif")).unwrap();
    image::GrayImage::from_pixel(3, 2, image::Luma([200])).save(d.join("c.png")).unwrap();
    std::fs::write(d.join("cap.lp"), "3\na.png 0 0 1\nb.tif 0.5 0 0.8\nc.png 0 0.5 0.8\n").unwrap();
    let cap = Capture::load(&d.join("cap.lp"), &|| {}).unwrap();
    assert_eq!(cap.bit_depth, 16);
    assert_eq!(&cap.images[0][..6], &[7, 30000, 65535, 1007, 30000, 65535]);
    assert_eq!(cap.images[1], cap.images[0]);
    assert_eq!(&cap.images[2][..3], &[200 * 257; 3]);
}
