//! `vitrine info` describes every kind of file Vitrine reads — RTIs, photographs, maps,
//! IES and EULUMDAT files, scenes, LIGHTS.json, light positions — as text and as JSON,
//! each figure against what the test reads from the file itself; and no output of the
//! commands people read prints a signed zero.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::f64::consts::PI;
use std::path::Path;

use common::{run_vitrine, scenes_dir, shared_data};
use serde_json::Value;

/// The first signed zero in `text` ("-0", "-0.0", "-0.000" not followed by a digit), if
/// any.
fn signed_zero(text: &str) -> Option<String> {
    let b = text.as_bytes();
    for (i, _) in text.match_indices("-0") {
        let before_ok = i == 0 || !b[i - 1].is_ascii_alphanumeric();
        let mut k = i + 2;
        while k < b.len() && (b[k] == b'0' || b[k] == b'.') {
            k += 1;
        }
        if before_ok && (k == b.len() || !b[k].is_ascii_digit()) {
            return Some(text[i..k].to_string());
        }
    }
    None
}

#[test]
fn the_signed_zero_check_finds_them() {
    assert_eq!(signed_zero("at -0.000 m right").as_deref(), Some("-0.000"));
    assert_eq!(signed_zero("[-0.0, 1]").as_deref(), Some("-0.0"));
    assert_eq!(signed_zero("-0.400 m, -0.05, 10-0"), None);
}

fn info_json(path: &Path) -> Value {
    let (code, out, err) = run_vitrine(&["info", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{}: {err}", path.display());
    assert!(signed_zero(&out).is_none(), "{}: a signed zero: {out}", path.display());
    serde_json::from_str(&out).unwrap()
}

fn info_text(path: &Path) -> String {
    let (code, out, err) = run_vitrine(&["info", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{}: {err}", path.display());
    out
}

/// `∫ L max(0, n·ω) dω` on +y, summed here texel by texel over the lat-long rows: each
/// texel's solid angle `Δφ (cos θ₀ − cos θ₁)` and its centre's cosine.
fn illuminance_up(map: &vitrine::envmap::latlong::LatLong) -> f64 {
    let (w, h) = (map.width(), map.height());
    let mut e = 0.0;
    for j in 0..h {
        let (t0, t1) = (PI * j as f64 / h as f64, PI * (j + 1) as f64 / h as f64);
        let omega = 2.0 * PI / w as f64 * (t0.cos() - t1.cos());
        let cos = (PI * (j as f64 + 0.5) / h as f64).cos();
        if cos <= 0.0 {
            continue;
        }
        for i in 0..w {
            let t = map.get(i, j).as_dvec3();
            e += (0.2126 * t.x + 0.7152 * t.y + 0.0722 * t.z) * cos * omega;
        }
    }
    e
}

#[test]
fn info_describes_maps_scenes_and_lights() {
    let dir = tempfile::tempdir().unwrap();
    // A map Vitrine made at the default scene's artwork: its normal from the header, the
    // illuminance on it equal to the map's own.
    let scene = scenes_dir().join("a-small-gallery.scene.json");
    let hdr = dir.path().join("m.hdr");
    let (code, _, err) = run_vitrine(&[
        "envmap",
        scene.to_str().unwrap(),
        "--map-height",
        "64",
        "-o",
        hdr.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v = info_json(&hdr);
    assert_eq!((v["kind"].as_str(), v["format"].as_str()), (Some("map"), Some("hdr")));
    assert_eq!((v["width"].as_u64(), v["height"].as_u64()), (Some(128), Some(64)));
    let doc: Value = serde_json::from_slice(&std::fs::read(&scene).unwrap()).unwrap();
    for k in 0..3 {
        let n = doc["artwork"]["normal"][k].as_f64().unwrap();
        assert!((v["artwork_normal"][k].as_f64().unwrap() - n).abs() < 1e-9);
    }
    assert_eq!(v["capture_width_deg"], 3.0, "the width as given, not 3.0000000000000004");
    let map = vitrine::envmap::io::read_map(&hdr).unwrap();
    let n = map.meta.artwork_normal.unwrap();
    let want = vitrine::color::luminance(map.illuminance(n));
    assert!((v["illuminance_lux"].as_f64().unwrap() - want).abs() <= 1e-9 * want);
    let text = info_text(&hdr);
    assert!(text.contains("environment map (.hdr)") && text.contains("the artwork's"), "{text}");
    // A real probe has no normal: its illuminance is on +y, against the sum above.
    if let Some(probe) = shared_data("lighting/hdr/probulator/grace.hdr") {
        let v = info_json(&probe);
        assert!(v["artwork_normal"].is_null());
        assert_eq!(v["illuminance_normal"], serde_json::json!([0.0, 1.0, 0.0]));
        let map = vitrine::envmap::io::read_map(&probe).unwrap();
        let want = illuminance_up(&map);
        let got = v["illuminance_lux"].as_f64().unwrap();
        assert!((got / want - 1.0).abs() < 0.01, "grace.hdr on +y: {got} vs {want}");
        assert!(info_text(&probe).contains("a probe's units are its own"));
    }
    // Its LIGHTS.json: the lights counted, the illuminances as the file gives them.
    let lights = dir.path().join("lights.json");
    let (code, _, err) =
        run_vitrine(&["sample", hdr.to_str().unwrap(), "-o", lights.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let file: Value = serde_json::from_slice(&std::fs::read(&lights).unwrap()).unwrap();
    let v = info_json(&lights);
    assert_eq!(v["kind"], "lights");
    assert_eq!(v["lights"].as_u64(), Some(file["lights"].as_array().unwrap().len() as u64));
    assert_eq!(v["map_illuminance_lux"], file["map_illuminance_lux"]);
    assert_eq!(v["lights_illuminance_lux"], file["lights_illuminance_lux"]);
    // Merged at the map's 3° capture width, written as given in the file and by `info`.
    assert_eq!(file["min_angle_deg"], 3.0, "not 3.0000000000000004");
    assert_eq!(v["min_angle_deg"], 3.0);
    assert!(info_text(&lights).starts_with("LIGHTS.json of `vitrine sample`"));
    // Every bundled scene: its works, fixtures and presets as the file lists them.
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if !path.to_string_lossy().ends_with(".scene.json") {
            continue;
        }
        let doc: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        let v = info_json(&path);
        assert_eq!(v["kind"], "scene");
        assert_eq!(v["name"], doc["name"]);
        let ids = |key: &str, field: &str| -> Vec<Value> {
            doc[key].as_array().map_or(Vec::new(), |a| a.iter().map(|x| x[field].clone()).collect())
        };
        assert_eq!(v["fixtures"].as_array().unwrap(), &ids("fixtures", "id"));
        assert_eq!(v["presets"].as_array().unwrap(), &ids("presets", "name"));
        let works = v["artworks"].as_array().unwrap().len();
        assert_eq!(works, doc["artworks"].as_array().map_or(1, Vec::len), "{}", path.display());
        let text = info_text(&path);
        assert!(text.contains(&format!("fixtures  {}:", ids("fixtures", "id").len())), "{text}");
    }
    // Any other JSON is refused with what Vitrine reads.
    let other = dir.path().join("other.json");
    std::fs::write(&other, b"{\"a\": 1}").unwrap();
    common::expect_error(&["info", other.to_str().unwrap()], &["other.json", "*.scene.json"]);
}

/// A post-top lantern lights as much sideways as down: its "beam" has no cut-off, said so
/// (null in JSON, words in text, on a board's schedule) rather than printed as 196.9°; a
/// spot's beam is an angle; a file without wattage says "power not stated".
#[test]
fn beams_without_a_cut_off_are_said_so() {
    let Some(post) = shared_data("lighting/ies/renderpipeline/top_post.ies") else { return };
    let v = info_json(&post);
    assert!(v["beam_angle_deg"].is_null() && v["field_angle_deg"].is_null(), "{v}");
    assert_eq!(
        (v["beam_cut_off"].as_bool(), v["field_cut_off"].as_bool()),
        (Some(false), Some(false))
    );
    let text = info_text(&post);
    assert!(text.contains("beam      no cut-off (50 %), field no cut-off (10 %)"), "{text}");
    assert!(text.contains("rotational symmetry"), "{text}");
    let spot = shared_data("lighting/ies/renderpipeline/defined_spot.ies").unwrap();
    let v = info_json(&spot);
    assert_eq!(v["beam_cut_off"], true);
    let beam = v["beam_angle_deg"].as_f64().unwrap();
    assert!(beam > 1.0 && beam < 180.0, "{beam}");
    // The same file without its wattage.
    let text = String::from_utf8_lossy(&std::fs::read(&spot).unwrap()).into_owned();
    let dir = tempfile::tempdir().unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The line after TILT= holds the lamp data; the next, "1 1 watts": zero the watts.
    let tilt = lines.iter().position(|l| l.starts_with("TILT=")).unwrap();
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    let mut f: Vec<String> = out[tilt + 2].split_whitespace().map(str::to_string).collect();
    *f.last_mut().unwrap() = "0".into();
    out[tilt + 2] = f.join(" ");
    let unpowered = dir.path().join("unpowered.ies");
    std::fs::write(&unpowered, out.join("\n")).unwrap();
    assert!(info_text(&unpowered).contains("power not stated"), "{}", info_text(&unpowered));
}

/// No signed zero in a board's figures: `BOARD.json` of every preset of every bundled
/// scene (a daylight-only panel used to say `"power_w": -0.0`), and the sheet's text.
#[test]
fn no_board_prints_a_signed_zero() {
    use vitrine::board::{self, BoardOptions};
    let art = vitrine::rti::RtiFile::load(&scenes_dir().join("artworks/gilded-icon.ptm")).unwrap();
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if !path.to_string_lossy().ends_with(".scene.json") {
            continue;
        }
        let scene = vitrine::scene::Scene::load(&path).unwrap();
        let opts = BoardOptions {
            presets: board::resolve_presets(&scene, &[], true).unwrap(),
            lighting: vitrine::relight::pipeline::Overrides {
                map_height: Some(16),
                method: Some(vitrine::relight::Method::Moments),
                ..Default::default()
            },
            page: (1600, 1131),
            date: "2026-12-22 15:00 UTC".into(),
            ..Default::default()
        };
        let b = board::build(&scene, &art, "gilded-icon.ptm", &opts, &|_, _, _| {}).unwrap();
        let sheet = board::draw::render(&b).unwrap();
        let json = serde_json::to_string(&board::Sidecar::of(&b, &sheet)).unwrap();
        assert!(
            signed_zero(&json).is_none(),
            "{}: {:?} in BOARD.json",
            path.display(),
            signed_zero(&json)
        );
        for s in &sheet.spans {
            assert!(
                signed_zero(&s.text).is_none(),
                "{}: {:?} on the sheet",
                path.display(),
                s.text
            );
        }
    }
}

/// No signed zero in what people read: `vitrine lux` (text and JSON) of every preset of
/// every bundled scene.
#[test]
fn no_output_prints_a_signed_zero() {
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if !path.to_string_lossy().ends_with(".scene.json") {
            continue;
        }
        let doc: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        let mut presets: Vec<Option<String>> = vec![None];
        if let Some(list) = doc["presets"].as_array() {
            presets.extend(list.iter().map(|p| Some(p["name"].as_str().unwrap().to_string())));
        }
        for preset in &presets {
            for json in [false, true] {
                let mut args = vec!["lux", path.to_str().unwrap()];
                if let Some(p) = preset {
                    args.extend(["--preset", p.as_str()]);
                }
                if json {
                    args.push("--json");
                }
                let (code, out, err) = run_vitrine(&args);
                assert_eq!(code, 0, "{args:?}: {err}");
                if let Some(z) = signed_zero(&out) {
                    panic!("{args:?}: a signed zero, '{z}', in {out}");
                }
            }
        }
    }
}
