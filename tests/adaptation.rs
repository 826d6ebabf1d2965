//! Chromatic adaptation, as a user meets it: a white surface under the default scene's
//! 3 000 K spots shows warm with no adaptation, neutral fully adapted and in between as a
//! visitor sees it (the default), by `vitrine relight`, `vitrine board` and its
//! `BOARD.json`; the degree a visitor's eye adapts by is CIECAM02's at the light's level,
//! computed here from the lux the command reports.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::path::Path;

use serde_json::Value;

/// Mean sRGB bytes of the middle fifth of an RGB image.
fn middle(img: &image::RgbImage) -> [f64; 3] {
    let (w, h) = img.dimensions();
    let mut sum = [0.0; 3];
    let mut n = 0.0;
    for y in 2 * h / 5..3 * h / 5 {
        for x in 2 * w / 5..3 * w / 5 {
            let p = img.get_pixel(x, y).0;
            for c in 0..3 {
                sum[c] += p[c] as f64;
            }
            n += 1.0;
        }
    }
    sum.map(|s| s / n)
}

/// CIECAM02's degree of adaptation for an average surround at a work lit by `lux`
/// (the adapting luminance 20 % of a white's, `E / π`), written out here.
fn ciecam02_degree(lux: f64) -> f64 {
    let l_a = 0.2 * lux / std::f64::consts::PI;
    1.0 - (-(l_a + 42.0) / 92.0).exp() / 3.6
}

#[test]
fn a_white_surface_under_3000_k_shows_neutral_adapted_and_warm_not() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::white_in_the_default_scene(dir.path());
    let white = dir.path().join("white.png");
    let relight = |adapt: Option<&str>| -> (image::RgbImage, String) {
        let name = format!("out-{}.png", adapt.unwrap_or("default"));
        let out = dir.path().join(name);
        let mut args = vec![
            "relight",
            white.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
            "--preset",
            "left only",
            "--map-height",
            "32",
            "--count",
            "64",
            "-o",
            out.to_str().unwrap(),
        ];
        if let Some(a) = adapt {
            args.extend(["--adapt", a]);
        }
        let (code, _, err) = common::run_vitrine(&args);
        assert_eq!(code, 0, "{err}");
        (image::open(&out).unwrap().to_rgb8(), err)
    };
    let (none, said_none) = relight(Some("none"));
    let (full, said_full) = relight(Some("full"));
    let (visitor, said) = relight(Some("visitor"));
    let (default, _) = relight(None);
    let [nr, ng, nb] = middle(&none);
    let [fr, fg, fb] = middle(&full);
    let [vr, vg, vb] = middle(&visitor);
    eprintln!("none {nr:.1} {ng:.1} {nb:.1}; visitor {vr:.1} {vg:.1} {vb:.1}; full {fr:.1} {fg:.1} {fb:.1}");
    // No adaptation: a daylight camera's orange.
    assert!(nr > 1.25 * nb && nr > ng && ng > nb, "unadapted 3000 K is warm: {nr} {ng} {nb}");
    // Fully adapted: neutral to a level or two of 255 (the tone curve keeps grey grey).
    assert!(
        (fr - fg).abs() < 2.0 && (fg - fb).abs() < 2.0,
        "adapted white is neutral: {fr} {fg} {fb}"
    );
    // A visitor: most of the way, a little warmth kept.
    assert!(vr > vb + 2.0, "a visitor still sees some warmth: {vr} {vb}");
    assert!(vr - vb < 0.4 * (nr - nb), "but far less than a camera: {vr} {vb} vs {nr} {nb}");
    // Brightness kept: adaptation moves colour, not exposure. The luminance of the decoded
    // bytes within 8 % (the tone curve, per channel, presses the unadapted red more).
    let lum = |c: [f64; 3]| {
        let lin = c.map(|v| vitrine::color::srgb_to_linear((v / 255.0) as f32) as f64);
        0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]
    };
    let (ln, lf) = (lum([nr, ng, nb]), lum([fr, fg, fb]));
    assert!((lf / ln - 1.0).abs() < 0.08, "luminance {ln} unadapted, {lf} adapted");
    // The default is the visitor's, byte for byte.
    assert_eq!(default.as_raw(), visitor.as_raw(), "the default adaptation is the visitor's");
    // The message says what the PNG was adapted to, and by how much: CIECAM02's D at the
    // centre's illuminance, which the same line reports.
    let lux: f64 = said
        .split("the artwork's centre gets ")
        .nth(1)
        .and_then(|s| s.split(" lx").next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no centre lux in: {said}"));
    let d = ciecam02_degree(lux);
    assert!((0.8..0.9).contains(&d), "a gallery's level: {lux} lx, D {d}");
    assert!(said.contains(&format!("D {d:.2}")), "D {d:.2} at {lux} lx: {said}");
    let kelvin: f64 = said
        .split("adapted to ")
        .nth(1)
        .and_then(|s| s.split(" K").next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no light temperature in: {said}"));
    assert!((kelvin - 3000.0).abs() <= 10.0, "the 3000 K spots read as {kelvin} K");
    assert!(said_none.contains("not adapted"), "{said_none}");
    assert!(said_full.contains("colours fully adapted to 3000 K"), "{said_full}");
    // EXR stays as lit whatever is asked: the same floats.
    let exr = |adapt: &str| {
        let out = dir.path().join(format!("lit-{adapt}.exr"));
        let (code, _, err) = common::run_vitrine(&[
            "relight",
            white.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
            "--map-height",
            "16",
            "--count",
            "16",
            "--adapt",
            adapt,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(!err.contains("adapted"), "an EXR is not adapted: {err}");
        vitrine::imageio::read_exr(&out).unwrap().2
    };
    assert_eq!(exr("none"), exr("full"), "EXR holds the light as lit");
    common::expect_usage_error(
        &[
            "relight",
            white.to_str().unwrap(),
            "--light",
            "0,0,1",
            "--adapt",
            "daylight",
            "-o",
            "x.png",
        ],
        "visitor",
    );
}

#[test]
fn a_board_states_its_adaptation_and_each_panel_is_adapted_to_its_own_light() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::white_in_the_default_scene(dir.path());
    let board = |adapt: &str| -> (image::RgbImage, Value) {
        let out = dir.path().join(format!("board-{adapt}.png"));
        let (code, _, err) = common::run_vitrine(&[
            "board",
            scene.to_str().unwrap(),
            "--presets",
            "left only,full",
            "--map-height",
            "16",
            "--count",
            "32",
            "--page",
            "1600x1131",
            "--adapt",
            adapt,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        let json = dir.path().join(format!("board-{adapt}.json"));
        let json: Value = serde_json::from_slice(&std::fs::read(json).unwrap()).unwrap();
        (image::open(&out).unwrap().to_rgb8(), json)
    };
    let (none, none_json) = board("none");
    let (full, full_json) = board("full");
    assert_eq!(none_json["adaptation"], "none");
    assert_eq!(full_json["adaptation"], "full");
    for (k, (pn, pf)) in none_json["panels"]
        .as_array()
        .unwrap()
        .iter()
        .zip(full_json["panels"].as_array().unwrap())
        .enumerate()
    {
        let rect = |p: &Value| -> Vec<u32> {
            p["image_rect"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as u32).collect()
        };
        let crop = |img: &image::RgbImage, r: &[u32]| {
            image::imageops::crop_imm(img, r[0], r[1], r[2], r[3]).to_image()
        };
        let [nr, _, nb] = middle(&crop(&none, &rect(pn)));
        let [fr, fg, fb] = middle(&crop(&full, &rect(pf)));
        assert!(nr > 1.25 * nb, "panel {k}: unadapted is warm: {nr} {nb}");
        assert!((fr - fb).abs() < 3.0 && (fr - fg).abs() < 3.0, "panel {k}: {fr} {fg} {fb}");
        assert_eq!(pn["adaptation"]["degree"], 0.0);
        assert_eq!(pf["adaptation"]["degree"], 1.0);
        let cct = pf["adaptation"]["white_cct_k"].as_f64().unwrap();
        assert!((cct - 3000.0).abs() < 5.0, "panel {k}: the light reads {cct} K");
        // The white is the light's colour at unit luminance (CIE Y of IEC 61966-2-1): warm.
        let w: Vec<f64> = pf["adaptation"]["white_rgb"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let y = 0.212_672_9 * w[0] + 0.715_152_2 * w[1] + 0.072_175 * w[2];
        assert!((y - 1.0).abs() < 1e-9 && w[0] > 1.5 * w[2], "{w:?}");
        // The matrix takes that white to neutral (D65, linear (1, 1, 1)).
        let m = &pf["adaptation"]["matrix"];
        for i in 0..3 {
            let row: f64 = (0..3).map(|j| m[i][j].as_f64().unwrap() * w[j]).sum();
            assert!((row - 1.0).abs() < 1e-3, "row {i}: {row}");
        }
    }
}

#[test]
fn a_board_says_how_its_colours_are_shown() {
    use vitrine::color::adapt::Adaptation;
    let scene = vitrine::scene::Scene::load(Path::new(vitrine::DEFAULT_SCENE)).unwrap();
    let art = vitrine::rti::RtiFile::load(scene.artwork.rti.as_ref().unwrap()).unwrap();
    for (adaptation, title, panel) in [
        (Adaptation::Visitor, "Colour: as a visitor sees it", ", D 0.8"),
        (Adaptation::Full, "Colour: each panel fully adapted", "adapted to 30"),
        (Adaptation::None, "Colour: as a camera balanced for daylight", " K, not adapted"),
    ] {
        let opts = vitrine::board::BoardOptions {
            presets: vec![Some("left only".into())],
            lighting: vitrine::relight::pipeline::Overrides {
                map_height: Some(16),
                count: Some(16),
                auto_de95: Some(None),
                adaptation: Some(adaptation),
                ..Default::default()
            },
            page: (1600, 1131),
            ..Default::default()
        };
        let b =
            vitrine::board::build(&scene, &art, "gilded-icon.ptm", &opts, &|_, _, _| {}).unwrap();
        assert_eq!(b.adaptation, adaptation);
        let sheet = vitrine::board::draw::render(&b).unwrap();
        assert!(
            sheet.spans.iter().any(|s| s.text.starts_with(title)),
            "{adaptation:?}: no '{title}'"
        );
        assert!(
            sheet.spans.iter().any(|s| s.text.starts_with("Shown at") || s.text.contains(panel)),
            "{adaptation:?}: no panel line with '{panel}'"
        );
        let shown = sheet.spans.iter().find(|s| s.text.contains(panel));
        assert!(shown.is_some(), "{adaptation:?}: '{panel}' on no panel line");
    }
}
