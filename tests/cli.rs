//! The command line as a user meets it: argument forms, outputs, and bad input ending in a
//! one-line error that names the file, a non-zero exit and no panic.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::path::Path;

use common::{expect_error, expect_usage_error, run_vitrine, shared_data};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p.display().to_string()
}

fn ptm_header(w: usize, h: usize, scale0: &str) -> Vec<u8> {
    format!("PTM_1.2\nPTM_FORMAT_LRGB\n{w}\n{h}\n{scale0} 1 1 1 1 1\n0 0 0 0 0 0\n").into_bytes()
}

#[test]
fn negative_light_components_parse_in_both_forms() {
    let dir = tempfile::tempdir().unwrap();
    let mut ptm = ptm_header(3, 2, "1");
    ptm.extend((0..3 * 2 * 9).map(|i| (i * 7) as u8));
    let art = write(dir.path(), "a.ptm", &ptm);
    let a = dir.path().join("a.png").display().to_string();
    let b = dir.path().join("b.png").display().to_string();
    let (c1, _, e1) = run_vitrine(&["relight", &art, "--light", "-0.5,0.2,0.8", "-o", &a]);
    let (c2, _, e2) = run_vitrine(&["relight", &art, "--light=-0.5,0.2,0.8", "-o", &b]);
    assert_eq!((c1, c2), (0, 0), "{e1} {e2}");
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let img = image::open(&a).unwrap();
    assert_eq!((img.width(), img.height()), (3, 2));
    expect_usage_error(&["relight", &art, "--light", "0,0,0", "-o", &a], "zero");
    expect_usage_error(&["relight", &art, "--light", "1,2", "-o", &a], "X,Y,Z");
    expect_usage_error(&["relight", &art, "--light", "1,NaN,1", "-o", &a], "finite");
}

/// The EXR holds linear light: the sRGB decode of the exact 8-bit values.
#[test]
fn exr_is_linear_light() {
    let dir = tempfile::tempdir().unwrap();
    let mut ptm = ptm_header(4, 3, "1");
    ptm.extend((0..4 * 3 * 9).map(|i| (40 + i * 3) as u8));
    let art = write(dir.path(), "a.ptm", &ptm);
    let png = dir.path().join("a.png").display().to_string();
    let exr = dir.path().join("a.exr").display().to_string();
    assert_eq!(
        run_vitrine(&["relight", &art, "--light", "0.2,0.3,0.9", "--decode", "exact", "-o", &png])
            .0,
        0
    );
    assert_eq!(run_vitrine(&["relight", &art, "--light", "0.2,0.3,0.9", "-o", &exr]).0, 0);
    let bytes = image::open(&png).unwrap().to_rgb8().into_raw();
    let (w, h, lin) = vitrine::imageio::read_exr(Path::new(&exr)).unwrap();
    assert_eq!((w, h), (4, 3));
    let mut nonzero = 0;
    for (b, l) in bytes.iter().zip(&lin) {
        if *b > 0 && *b < 255 {
            nonzero += 1;
            // Within one 8-bit level of the decode (the PNG is rounded).
            let lo = vitrine::color::srgb_to_linear((*b as f32 - 0.5) / 255.0);
            let hi = vitrine::color::srgb_to_linear((*b as f32 + 0.5) / 255.0);
            assert!(*l >= lo - 1e-6 && *l <= hi + 1e-6, "byte {b}: linear {l}");
        }
    }
    assert!(nonzero > 10);
    // Overriding the encoding to linear gives value/255.
    let exr2 = dir.path().join("b.exr").display().to_string();
    assert_eq!(
        run_vitrine(&[
            "relight",
            &art,
            "--light",
            "0.2,0.3,0.9",
            "--encoding",
            "linear",
            "-o",
            &exr2
        ])
        .0,
        0
    );
    let (_, _, lin2) = vitrine::imageio::read_exr(Path::new(&exr2)).unwrap();
    for (b, l) in bytes.iter().zip(&lin2) {
        if *b > 0 && *b < 255 {
            assert!((*l * 255.0 - *b as f32).abs() <= 0.5 + 1e-3);
        }
    }
}

#[test]
fn malformed_rti_files_end_in_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png").display().to_string();
    let relight = |file: &str| {
        vec![
            "relight".to_string(),
            file.to_string(),
            "--light".into(),
            "0,0,1".into(),
            "-o".into(),
            out.clone(),
        ]
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("huge.ptm", ptm_header(100_000, 100_000, "1"), "out of range"),
        ("short.ptm", { let mut b = ptm_header(64, 64, "1"); b.extend([0u8; 100]); b }, "truncated"),
        ("nan.ptm", { let mut b = ptm_header(1, 1, "NaN"); b.extend([0u8; 9]); b }, "scale 0"),
        ("word.ptm", { let mut b = ptm_header(1, 1, "abc"); b.extend([0u8; 9]); b }, "not a number"),
        ("fmt.ptm", b"PTM_1.2\nPTM_FORMAT_WEIRD\n1 1\n".to_vec(), "not supported"),
        ("ver.ptm", b"PTM_7.0\nPTM_FORMAT_LRGB\n1 1\n".to_vec(), "version"),
        ("garbage.ptm", vec![0xff, 0xd8, 0, 1, 2, 3], "not an RTI file"),
        ("empty.ptm", Vec::new(), "not an RTI file"),
        ("hsh.rti", b"#HSH1.2\n3\n10 10 3\n9 2 1\n".to_vec(), "truncated"),
        ("hshterms.rti", b"#HSH1.2\n3\n10 10 3\n7 2 1\n".to_vec(), "terms"),
        ("jpeg.ptm", b"PTM_1.2\nPTM_FORMAT_JPEG_LRGB\n4 4\n1 1 1 1 1 1\n0 0 0 0 0 0\n95\n0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n0 1 2 3 4 5 6 7 8\n-1 -1 -1 -1 -1 -1 -1 -1 -1\n100 100 100 100 100 100 100 100 100\n0 0 0 0 0 0 0 0 0\n".to_vec(), "truncated"),
    ];
    for (name, bytes, needle) in cases {
        let path = write(dir.path(), name, &bytes);
        let args = relight(&path);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        expect_error(&args, &[name, needle]);
        expect_error(&["info", &path], &[name, needle]);
    }
    expect_error(
        &relight(&dir.path().join("absent.ptm").display().to_string())
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
        &["absent.ptm"],
    );
}

#[test]
fn malformed_captures_end_in_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let png = |name: &str, w: u32, h: u32| {
        image::RgbImage::from_pixel(w, h, image::Rgb([100, 120, 140])).save(d.join(name)).unwrap();
    };
    png("a.jpg.png", 8, 6);
    png("b c.png", 8, 6);
    png("small.png", 4, 6);
    let out = d.join("o.ptm").display().to_string();
    let cases = [
        (
            "missing.lp",
            "2\na.jpg.png 0 0 1\nnothere.png 0.5 0 0.8\n",
            vec!["missing.lp", "nothere.png"],
        ),
        ("count.lp", "3\na.jpg.png 0 0 1\nb c.png 0.5 0 0.8\n", vec!["count.lp", "says 3"]),
        ("nan.lp", "2\na.jpg.png 0 0 1\nb c.png NaN 0 0.8\n", vec!["nan.lp", "line 3", "finite"]),
        (
            "sizes.lp",
            "2\na.jpg.png 0 0 1\nsmall.png 0.5 0 0.8\n",
            vec!["small.png", "4x6", "one size"],
        ),
    ];
    for (name, text, needles) in cases {
        let lp = write(d, name, text.as_bytes());
        expect_error(&["fit", &lp, "--model", "ptm-lrgb", "-o", &out], &needles);
    }
    // Names with spaces resolve; two lights cannot fit six terms: refused with the fix.
    let ok = write(d, "ok.lp", b"2\na.jpg.png 0 0 1\nb c.png 0.5 0 0.8\n");
    expect_error(
        &["fit", &ok, "--model", "ptm-lrgb", "-o", &out],
        &["2 lights cannot determine 6", "--ridge"],
    );
    expect_error(&["fit", &ok, "--model", "hsh9", "-o", &out], &["o.ptm", ".rti"]);
    let (code, _, err) = run_vitrine(&["info", &ok]);
    assert_eq!(code, 0, "{err}");
}

/// synth → fit → info → relight through the binary, with the progress and the figures the
/// user reads.
#[test]
fn synth_fit_info_relight_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("synth");
    let ds = d.display().to_string();
    let (code, _, err) =
        run_vitrine(&["synth", "-o", &ds, "--lights", "24", "--size", "40x30", "--seed", "9"]);
    assert_eq!(code, 0, "{err}");
    for f in [
        "synth.lp",
        "synth_0001.png",
        "synth_0024.png",
        "normals.exr",
        "normals.png",
        "albedo.png",
        "albedo.exr",
        "truth.json",
    ] {
        assert!(d.join(f).is_file(), "{f} missing");
    }
    let lp = d.join("synth.lp").display().to_string();
    for (model, ext) in [
        ("ptm-lrgb", "ptm"),
        ("ptm-rgb", "ptm"),
        ("ptm-lum", "ptm"),
        ("hsh4", "rti"),
        ("hsh9", "rti"),
        ("hsh16", "rti"),
    ] {
        let out = dir.path().join(format!("fit-{model}.{ext}")).display().to_string();
        let (code, _, err) = run_vitrine(&["fit", &lp, "--model", model, "-o", &out]);
        assert_eq!(code, 0, "{model}: {err}");
        assert!(err.contains("condition number") && err.contains("RMS fit error"), "{err}");
        let (code, json, err) = run_vitrine(&["info", &out, "--json"]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["width"], 40);
        assert_eq!(v["sidecar"]["encoding"], "srgb");
        assert_eq!(v["sidecar"]["fit"]["model"], model);
        let png = dir.path().join(format!("fit-{model}.png")).display().to_string();
        assert_eq!(run_vitrine(&["relight", &out, "--light", "0.3,-0.4,0.87", "-o", &png]).0, 0);
    }
    let (code, json, _) = run_vitrine(&["info", &lp, "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["kind"], "light-positions");
    assert_eq!(v["lights"], 24);
    assert_eq!(v["image_width"], 40);
}

/// `vitrine demo` (and `vitrine` with no arguments when built without the app) puts the
/// bundled artwork in the default scene: its map, its lights and the relit artwork, and
/// says where each went. (With the app, no arguments open the window: tests/app.rs.)
#[test]
fn default_job_relights_the_artwork_in_the_default_scene() {
    let dir = tempfile::tempdir().unwrap();
    let args: &[&str] = if cfg!(feature = "app") { &["demo"] } else { &[] };
    let out = std::process::Command::new(common::vitrine_bin())
        .args(args)
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    for file in [
        "a-small-gallery.exr",
        "a-small-gallery-lights.json",
        "a-small-gallery-lights.png",
        "gilded-icon-in-a-small-gallery.png",
    ] {
        assert!(err.contains(&format!("out/{file}")), "{file}: {err}");
    }
    let img = image::open(dir.path().join("out/gilded-icon-in-a-small-gallery.png")).unwrap();
    assert_eq!((img.width(), img.height()), (402, 395));
    // Exposed for the centre: neither black nor blown out.
    let mean = img
        .to_rgb8()
        .pixels()
        .map(|p| p.0.iter().map(|v| *v as f64).sum::<f64>() / 3.0)
        .sum::<f64>()
        / (402.0 * 395.0);
    assert!((30.0..220.0).contains(&mean), "mean level {mean}");
}

#[test]
fn shared_reference_relights_through_the_binary() {
    let Some(dir) = shared_data("rti/ptmfitter_reference_8x5") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r.png").display().to_string();
    let ptm = dir.join("reference_8x5.ptm").display().to_string();
    let (code, _, err) =
        run_vitrine(&["relight", &ptm, "--light=-0.9458,-0.3073,0.1045", "-o", &out]);
    assert_eq!(code, 0, "{err}");
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (8, 5));
}

/// `vitrine app` with a bad scene or artwork says so in one line before any window opens
/// (so this needs no display).
#[cfg(feature = "app")]
#[test]
fn app_refuses_bad_files_before_opening_a_window() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.scene.json");
    expect_error(&["app", &missing.display().to_string()], &["missing.scene.json"]);
    let bad = write(dir.path(), "bad.ptm", b"PTM_1.2\nPTM_FORMAT_LRGB\n4 4\n");
    let scene = common::scenes_dir().join("a-small-gallery.scene.json").display().to_string();
    expect_error(&["app", &scene, "--artwork", &bad], &["bad.ptm"]);
}
