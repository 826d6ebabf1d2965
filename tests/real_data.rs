//! Tests on real files from ../shared/data (see its SOURCES.md); each skips when absent.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use common::{correlation, shared_data};
use vitrine::rti::capture::Capture;
use vitrine::rti::eval::{Decode, PointLight};
use vitrine::rti::fit::{fit, rms_error, FitOptions, Model};
use vitrine::rti::{Rti, RtiFile};

/// HP PTMfitter's real output, relit at each of its 12 capture lights, reproduces the
/// photographs it was fitted from. A flipped row order or swapped u/v fails this.
#[test]
fn ptmfitter_reference_reproduces_its_photographs() {
    let Some(dir) = shared_data("rti/ptmfitter_reference_8x5") else {
        return;
    };
    let file = RtiFile::load(&dir.join("reference_8x5.ptm")).unwrap();
    assert_eq!(file.rti.kind(), "PTM_FORMAT_LRGB");
    let capture = Capture::load(&dir.join("reference_8x5.lp"), &|| {}).unwrap();
    assert_eq!((capture.width, capture.height), (8, 5));
    let (mut model, mut photo) = (Vec::new(), Vec::new());
    for (k, light) in capture.lights.iter().enumerate() {
        let img = PointLight::new(&file.rti, *light, Decode::Viewer).image_8bit();
        let mut m1 = Vec::new();
        let mut p1 = Vec::new();
        for (i, &v) in img.iter().enumerate() {
            m1.push(v as f64);
            p1.push(capture.images[k][i] as f64 / 257.0);
        }
        let r = correlation(&m1, &p1);
        eprintln!("light {k}: correlation {r:.4}");
        assert!(r > 0.99, "light {k}: correlation {r}");
        model.extend(m1);
        photo.extend(p1);
    }
    // A vertically flipped image must not also pass: the test can fail.
    let flipped: Vec<f64> = (0..model.len())
        .map(|i| {
            let (img, rest) = (i / 120, i % 120);
            let (y, xc) = (rest / 24, rest % 24);
            model[img * 120 + (4 - y) * 24 + xc]
        })
        .collect();
    assert!(correlation(&flipped, &photo) < correlation(&model, &photo) - 0.05);
}

/// RTIViewer's LRGB arithmetic written out here from the file's bytes (header tokens,
/// bottom-up rows, `int((byte − bias)·scale)`, `tobyte(rgb · L / 255)` truncating), as an
/// oracle for the PNG path: ours must agree to within one 8-bit level at every light.
#[test]
fn ptmfitter_reference_matches_rtiviewer_arithmetic() {
    let Some(dir) = shared_data("rti/ptmfitter_reference_8x5") else {
        return;
    };
    let bytes = std::fs::read(dir.join("reference_8x5.ptm")).unwrap();
    // Header: 16 whitespace-separated tokens, then one newline (after optional spaces).
    let mut pos = 0;
    let mut tokens = Vec::new();
    while tokens.len() < 16 {
        while bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        tokens.push(String::from_utf8(bytes[start..pos].to_vec()).unwrap());
    }
    while bytes[pos] == b' ' {
        pos += 1;
    }
    pos += 1; // the newline
    let (w, h): (usize, usize) = (tokens[2].parse().unwrap(), tokens[3].parse().unwrap());
    let scale: Vec<f32> = tokens[4..10].iter().map(|t| t.parse().unwrap()).collect();
    let bias: Vec<i32> = tokens[10..16].iter().map(|t| t.parse().unwrap()).collect();
    let coeffs = &bytes[pos..pos + w * h * 6];
    let rgb = &bytes[pos + w * h * 6..pos + w * h * 9];
    let file = RtiFile::load(&dir.join("reference_8x5.ptm")).unwrap();
    let lp = Capture::read_lp(&dir.join("reference_8x5.lp")).unwrap();
    for entry in &lp {
        let (u, v) = (entry.dir.x, entry.dir.y);
        let ours = PointLight::new(&file.rti, entry.dir, Decode::Viewer).image_8bit();
        for y in 0..h {
            let file_row = h - 1 - y;
            for x in 0..w {
                let p = file_row * w + x;
                let a: Vec<f32> = (0..6)
                    .map(|i| ((coeffs[p * 6 + i] as i32 - bias[i]) as f32 * scale[i]) as i32 as f32)
                    .collect();
                let lum = (a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5])
                    / 255.0;
                for c in 0..3 {
                    let viewer = (rgb[p * 3 + c] as f32 * lum).clamp(0.0, 255.0) as i32;
                    let got = ours[(y * w + x) * 3 + c] as i32;
                    assert!(
                        (got - viewer).abs() <= 1,
                        "{} ({x},{y}) c{c}: {got} vs {viewer}",
                        entry.file
                    );
                }
            }
        }
    }
}

/// Both dome captures fit to every model, report a sane RMS error, and read back
/// identically (bytes and values).
#[test]
fn dome_captures_fit_every_model_and_read_back() {
    for (rel, max_rms) in [
        ("rti/neuralrti_exampledataset/dirs.lp", [25.0, 25.0, 24.5, 17.0, 12.5]),
        ("rti/loewenkopf_64x43/dirs.lp", [12.0, 12.0, 12.5, 10.0, 8.5]),
    ] {
        let Some(lp) = shared_data(rel) else { continue };
        let capture = Capture::load(&lp, &|| {}).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let models = [Model::PtmLrgb, Model::PtmRgb, Model::Hsh4, Model::Hsh9, Model::Hsh16];
        let mut rms_of = Vec::new();
        for (model, bound) in models.into_iter().zip(max_rms) {
            let (file, report) =
                fit(&capture, &FitOptions { model, ridge: None, linear: false }, &|_| {}).unwrap();
            eprintln!(
                "{rel} {}: RMS {:.2} levels, condition {:.2}",
                model.name(),
                report.rms_error_levels,
                report.condition_number
            );
            assert!(report.rms_error_levels.is_finite() && report.rms_error_levels < bound);
            // The reported error is the error of what was written.
            let recomputed = rms_error(&file.rti, &capture, false);
            assert!((recomputed - report.rms_error_levels).abs() < 1e-9);
            let path = dir.path().join(format!("fit.{}", model.extension()));
            file.save(&path).unwrap();
            let back = RtiFile::load(&path).unwrap();
            assert_eq!(back.rti, file.rti);
            assert_eq!(back.sidecar, file.sidecar);
            assert_eq!(back.rti.to_bytes().unwrap(), std::fs::read(&path).unwrap());
            rms_of.push(report.rms_error_levels);
        }
        // More HSH terms never fit worse.
        assert!(rms_of[2] >= rms_of[3] && rms_of[3] >= rms_of[4], "{rms_of:?}");
    }
}

/// Files written by another tool (Relight's relight-cli) decode per the format: the HSH
/// file is a sound fit of the 72 photographs; the two PTMs decode to the poor fits their
/// faulty writer produced (see data/rti/relight_cli_fits/README.md).
#[test]
fn relight_cli_files_decode_per_the_format() {
    let Some(dir) = shared_data("rti/relight_cli_fits") else {
        return;
    };
    let Some(lp) = shared_data("rti/neuralrti_exampledataset/dirs.lp") else {
        return;
    };
    let capture = Capture::load(&lp, &|| {}).unwrap();
    let hsh = RtiFile::load(&dir.join("full72_hsh9.rti")).unwrap();
    assert_eq!(hsh.rti.kind(), "HSH 9 terms");
    let hsh_rms = rms_error(&hsh.rti, &capture, false);
    eprintln!("relight-cli HSH9: RMS {hsh_rms:.2} levels over all 72 photographs");
    assert!(hsh_rms < 17.0, "HSH9 from relight-cli: RMS {hsh_rms}");
    // Both are least-squares HSH9 fits of the same photographs: ours must be as good,
    // which holds only if basis, layout and quantisation all agree with Relight's.
    let (ours, _) =
        fit(&capture, &FitOptions { model: Model::Hsh9, ridge: None, linear: false }, &|_| {})
            .unwrap();
    let ours_rms = rms_error(&ours.rti, &capture, false);
    eprintln!("vitrine HSH9: RMS {ours_rms:.2} levels");
    assert!(
        ours_rms <= hsh_rms + 0.05 && ours_rms > hsh_rms - 1.0,
        "ours {ours_rms} vs relight-cli {hsh_rms}"
    );

    let rgb = RtiFile::load(&dir.join("full72_ptm_rgb.ptm")).unwrap();
    assert_eq!((rgb.rti.width(), rgb.rti.height()), (402, 395));
    let rgb_rms = rms_error(&rgb.rti, &capture, false);
    eprintln!("relight-cli PTM RGB: RMS {rgb_rms:.2} levels");
    assert!(rgb_rms > 30.0 && rgb_rms < 130.0, "{rgb_rms}");

    let jpeg = RtiFile::load(&dir.join("full72_ptm_lrgb.ptm")).unwrap();
    assert_eq!(jpeg.rti.kind(), "PTM_FORMAT_JPEG_LRGB");
    assert_eq!((jpeg.rti.width(), jpeg.rti.height()), (400, 395));
    // The file's width is cropped to 400: compare against the photographs' left 400 columns.
    let cropped = Capture {
        width: 400,
        images: capture
            .images
            .iter()
            .map(|img| img.chunks(402 * 3).flat_map(|row| row[..400 * 3].to_vec()).collect())
            .collect(),
        lp_path: capture.lp_path.clone(),
        height: capture.height,
        lights: capture.lights.clone(),
        bit_depth: 8,
    };
    let jpeg_rms = rms_error(&jpeg.rti, &cropped, false);
    eprintln!("relight-cli PTM JPEG_LRGB: RMS {jpeg_rms:.2} levels");
    assert!(jpeg_rms > 30.0 && jpeg_rms < 130.0, "{jpeg_rms}");
    // Read as JPEG, written as raw LRGB: write → read → write is byte-identical.
    let once = jpeg.rti.to_bytes().unwrap();
    let again = Rti::parse(&once).unwrap();
    assert_eq!(again.to_bytes().unwrap(), once);
}
