//! Works hung upright: a capture whose `up` is not the wall's vertical (the bundled icon
//! hung with `up` = +X, image x down the wall) or that is mirror-imaged is shown as it
//! hangs by `relight` (PNG and EXR, written in bands) and boards; the pixels are the
//! capture's relit pixels moved by the turn written out here, not by the library's map.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::path::Path;

use serde_json::Value;
use vitrine::relight::pipeline::{self, Overrides, Settings, Want};
use vitrine::relight::{Exposure, Method};
use vitrine::rti::RtiFile;
use vitrine::scene::Scene;

/// The bundled scene copied into `dir` with its artwork's `up` and `mirrored` set.
fn hung_scene(dir: &Path, up: [f64; 3], mirrored: bool) -> std::path::PathBuf {
    let path = common::default_scene_copy(dir);
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    doc["artwork"]["up"] = serde_json::json!(up);
    if mirrored {
        doc["artwork"]["mirrored"] = Value::Bool(true);
    }
    std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    path
}

/// The scene's artwork relit in the capture's own orientation by the library: (w, h,
/// RGBA display bytes at automatic exposure, linear RGB).
fn as_captured(scene: &Path) -> (usize, usize, Vec<u8>, Vec<f32>) {
    let scene = Scene::load(scene).unwrap();
    let art = RtiFile::load(scene.artwork.rti.as_ref().unwrap()).unwrap();
    let ov =
        Overrides { method: Some(Method::Moments), map_height: Some(32), ..Overrides::default() };
    let st = Settings::resolve(&scene, &art.rti, art.sidecar.encoding, &ov).unwrap();
    let want = Want { image: true, ..Want::default() };
    let lit = pipeline::light_preset(&scene, None, &art.rti, &st, &want).unwrap();
    let relit = lit.relit.unwrap();
    let rgba = relit.display(Exposure::Auto { ev: 0.0 }, st.capture_lux, st.adaptation);
    (relit.width, relit.height, rgba, relit.linear)
}

/// `vitrine relight` of the scene's icon (moments, small maps), `extra` flags after the
/// scene; returns what it said.
fn relight_with(scene: &Path, out: &Path, extra: &[&str]) -> String {
    let art = scene.parent().unwrap().join("artworks/gilded-icon.ptm");
    let mut args = vec!["relight", art.to_str().unwrap(), "--scene", scene.to_str().unwrap()];
    args.extend_from_slice(extra);
    args.extend(["--method", "moments", "--map-height", "32", "-o", out.to_str().unwrap()]);
    let (code, _, err) = common::run_vitrine(&args);
    assert_eq!(code, 0, "{err}");
    err
}

fn relight(scene: &Path, out: &Path) -> String {
    relight_with(scene, out, &[])
}

#[test]
fn a_sideways_capture_hung_with_up_x_is_written_upright() {
    let dir = tempfile::tempdir().unwrap();
    let scene = hung_scene(dir.path(), [1.0, 0.0, 0.0], false);
    let (w, h, rgba, linear) = as_captured(&scene);
    assert_eq!((w, h), (402, 395));
    let png = dir.path().join("hung.png");
    let said = relight(&scene, &png);
    assert!(said.contains("395x402 as it hangs, turned 90° clockwise"), "{said}");
    let img = image::open(&png).unwrap().to_rgb8();
    // The hung width and height: the capture's height and width.
    assert_eq!((img.width() as usize, img.height() as usize), (h, w));
    // Image +x runs down the wall: hung pixel (u, v) is capture pixel (x = v, y = h−1−u)
    // (its up, +y, runs along world +X, to the right seen from the room).
    let mut worst = 0i32;
    for v in 0..w {
        for u in 0..h {
            let (x, y) = (v, h - 1 - u);
            let p = img.get_pixel(u as u32, v as u32).0;
            let q = &rgba[(y * w + x) * 4..(y * w + x) * 4 + 3];
            for c in 0..3 {
                worst = worst.max((i32::from(p[c]) - i32::from(q[c])).abs());
            }
        }
    }
    assert!(worst <= 1, "hung PNG against the capture's pixels turned here: {worst} levels");
    // Not the capture as it was: the unturned picture differs.
    let same_place = (0..h.min(w))
        .filter(|&i| {
            img.get_pixel(i as u32, i as u32).0[..] != rgba[(i * w + i) * 4..(i * w + i) * 4 + 3]
        })
        .count();
    assert!(same_place > h / 4, "the diagonal should move: {same_place} of {h} differ");

    // The EXR (linear light) is hung the same way.
    let exr = dir.path().join("hung.exr");
    relight(&scene, &exr);
    let (ew, eh, e) = vitrine::imageio::read_exr(&exr).unwrap();
    assert_eq!((ew, eh), (h, w));
    let mut worst = 0f32;
    for v in 0..w {
        for u in 0..h {
            let (x, y) = (v, h - 1 - u);
            for c in 0..3 {
                let p = e[(v * ew + u) * 3 + c];
                let q = linear[(y * w + x) * 3 + c];
                worst = worst.max((p - q).abs() / q.abs().max(1e-3));
            }
        }
    }
    assert!(worst < 1e-4, "hung EXR: worst relative difference {worst}");
}

#[test]
fn a_mirrored_capture_is_flipped_back_and_turned_ones_turned() {
    let dir = tempfile::tempdir().unwrap();
    // (up, mirrored, what relight says, whether width and height swap)
    let cases = [
        ([0.0, 1.0, 0.0], true, "mirrored", false),
        ([0.0, -1.0, 0.0], false, "turned 180°", false),
        ([-1.0, 0.0, 0.0], false, "turned 90° anticlockwise", true),
    ];
    for (up, mirrored, name, swap) in cases {
        let scene = hung_scene(dir.path(), up, mirrored);
        let (w, h, rgba, _) = as_captured(&scene);
        let png = dir.path().join(format!("{name}.png"));
        let said = relight(&scene, &png);
        let (hw, hh) = if swap { (h, w) } else { (w, h) };
        assert!(said.contains(&format!("{hw}x{hh} as it hangs, {name}")), "{said}");
        let img = image::open(&png).unwrap().to_rgb8();
        assert_eq!((img.width() as usize, img.height() as usize), (hw, hh));
        let mut worst = 0i32;
        for v in 0..hh {
            for u in 0..hw {
                // Mirrored: left and right swap; half turned: both axes reverse; a turn
                // anticlockwise (up along −X: image +x runs up the wall) puts the
                // capture's right edge at the top.
                let (x, y) = match (mirrored, swap) {
                    (true, _) => (w - 1 - u, v),
                    (false, false) => (w - 1 - u, h - 1 - v),
                    (false, true) => (w - 1 - v, u),
                };
                let p = img.get_pixel(u as u32, v as u32).0;
                let q = &rgba[(y * w + x) * 4..(y * w + x) * 4 + 3];
                for c in 0..3 {
                    worst = worst.max((i32::from(p[c]) - i32::from(q[c])).abs());
                }
            }
        }
        assert!(worst <= 1, "{name}: {worst} levels");
    }
}

#[test]
fn a_board_of_a_sideways_capture_draws_it_upright() {
    let dir = tempfile::tempdir().unwrap();
    let scene = hung_scene(dir.path(), [1.0, 0.0, 0.0], false);
    let out = dir.path().join("board.png");
    let (code, _, err) = common::run_vitrine(&[
        "board",
        scene.to_str().unwrap(),
        "--all",
        "--map-height",
        "32",
        "--method",
        "moments",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("board.json")).unwrap())
            .unwrap();
    assert_eq!(json["artwork_hang"], "turned 90° clockwise");
    let px = json["artwork_relit_px"].as_array().unwrap();
    let (pw, ph) = (px[0].as_u64().unwrap(), px[1].as_u64().unwrap());
    let level = json["artwork_level"].as_u64().unwrap();
    // The capture is 402 × 395; hung, 395 wide and 402 high (halved per level).
    assert_eq!((pw, ph), (395u64.div_ceil(1 << level), 402u64.div_ceil(1 << level)), "{px:?}");
    for p in json["panels"].as_array().unwrap() {
        let r: Vec<u64> =
            p["image_rect"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
        let aspect = r[2] as f64 / r[3] as f64;
        assert!((aspect - 395.0 / 402.0).abs() < 0.02, "image {r:?}: aspect {aspect}");
    }
}

#[test]
fn the_aspect_check_speaks_of_the_hung_work() {
    let dir = tempfile::tempdir().unwrap();
    let scene = hung_scene(dir.path(), [1.0, 0.0, 0.0], false);
    // As bundled (0.8 m along the capture's x, 0.79 m along its up): no warning.
    assert!(Scene::load(&scene).unwrap().warnings.is_empty());
    // Stretched: the capture's x (down the wall) given 0.4 m.
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(&scene).unwrap()).unwrap();
    doc["artwork"]["width_m"] = serde_json::json!(0.4);
    std::fs::write(&scene, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    let w = Scene::load(&scene).unwrap().warnings.join("\n");
    assert!(
        w.contains("hangs turned 90° clockwise: 395 × 402 px")
            && w.contains("0.79 × 0.40 m")
            && w.contains("stretched"),
        "{w}"
    );
}

/// A mirrored capture is lit in its own (mirrored) frame and flipped back: the spot on the
/// viewer's left still lights the left of the picture, as for the capture hung plainly.
/// Each half's brightness under the left spot over that under the right one cancels the
/// picture's own content.
#[test]
fn a_mirrored_capture_keeps_the_left_spot_on_the_left() {
    let dir = tempfile::tempdir().unwrap();
    for mirrored in [false, true] {
        let scene = hung_scene(dir.path(), [0.0, 1.0, 0.0], mirrored);
        let mut doc: Value =
            serde_json::from_str(&std::fs::read_to_string(&scene).unwrap()).unwrap();
        doc["presets"].as_array_mut().unwrap().push(serde_json::json!({
            "name": "right only", "fixtures": {"spot-left": {"on": false}}
        }));
        std::fs::write(&scene, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
        let halves = |preset: &str| {
            let out = dir.path().join(format!("{preset}-{mirrored}.exr"));
            relight_with(&scene, &out, &["--preset", preset]);
            let (w, h, px) = vitrine::imageio::read_exr(&out).unwrap();
            let mut sum = [0f64; 2];
            for y in 0..h {
                for x in 0..w {
                    let i = (y * w + x) * 3;
                    sum[usize::from(x >= w / 2)] += f64::from(px[i] + px[i + 1] + px[i + 2]);
                }
            }
            sum
        };
        let (l, r) = (halves("left only"), halves("right only"));
        let (left, right) = (l[0] / r[0], l[1] / r[1]);
        assert!(
            left > 1.1 * right,
            "mirrored {mirrored}: left spot over right spot, left half {left:.3}, right half {right:.3}"
        );
    }
}
