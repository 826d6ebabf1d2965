//! Helpers shared by the integration tests (test code: panicking on a broken harness is fine).
#![allow(dead_code, clippy::expect_used, clippy::unwrap_used)]

use std::path::PathBuf;

use vitrine::scene::document::*;
use vitrine::scene::Scene;

/// `../shared/data/<rel>` from the project root, or `None` (after saying why) when the
/// shared data folder is absent, so tests that need real files skip instead of failing —
/// except under `VITRINE_REQUIRE_DATA=1` (CI sets it), where an absent file fails the test.
pub fn shared_data(rel: &str) -> Option<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    let path = root.join(rel);
    if path.exists() {
        Some(path)
    } else {
        assert!(
            std::env::var("VITRINE_REQUIRE_DATA").map_or(true, |v| v != "1"),
            "{} is absent and VITRINE_REQUIRE_DATA=1: the tests need ../shared/data",
            path.display()
        );
        eprintln!(
            "SKIP: {} is absent (the shared test data is not beside this checkout)",
            path.display()
        );
        None
    }
}

/// Pearson correlation of two equally long sequences.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Path of the built `vitrine` binary.
pub fn vitrine_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_vitrine"))
}

/// Run the binary; returns (exit code, stdout, stderr).
pub fn run_vitrine(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(vitrine_bin()).args(args).output().expect("run vitrine");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs vitrine expecting failure: exit code 1 (not a panic's 101), one line on stderr
/// that contains every `needle`.
pub fn expect_error(args: &[&str], needles: &[&str]) {
    let (code, _, err) = run_vitrine(args);
    assert_eq!(code, 1, "{args:?}: exit {code}, stderr: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: not one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: '{n}' missing from: {err}");
    }
}

/// Runs vitrine expecting a usage error: clap's exit code 2, no panic, `needle` in the
/// first line.
pub fn expect_usage_error(args: &[&str], needle: &str) {
    let (code, _, err) = run_vitrine(args);
    assert_eq!(code, 2, "{args:?}: exit {code}, stderr: {err}");
    assert!(!err.contains("panicked"));
    assert!(err.lines().next().unwrap_or("").contains(needle), "{args:?}: {err}");
}

/// The default scene with its fixture library and artwork copied into `dir` (so a test
/// may save it); returns the scene's path there.
pub fn default_scene_copy(dir: &std::path::Path) -> PathBuf {
    let root = scenes_dir();
    std::fs::create_dir_all(dir.join("artworks")).unwrap();
    for f in [
        "a-small-gallery.scene.json",
        "fixtures.json",
        "artworks/gilded-icon.ptm",
        "artworks/gilded-icon.ptm.json",
    ] {
        std::fs::copy(root.join(f), dir.join(f)).unwrap();
    }
    dir.join("a-small-gallery.scene.json")
}

/// The default scene copied into `dir` with a plain white-grey photograph (sRGB 200,
/// neutral) as its artwork; every fixture is a 3 000 K spot and the room is grey.
pub fn white_in_the_default_scene(dir: &std::path::Path) -> PathBuf {
    let scene = default_scene_copy(dir);
    let white = dir.join("white.png");
    image::RgbImage::from_pixel(40, 40, image::Rgb([200, 200, 200])).save(&white).unwrap();
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&scene).unwrap()).unwrap();
    doc["artwork"]["rti"] = serde_json::Value::from("white.png");
    doc["artwork"]["height_m"] = serde_json::Value::from(0.8);
    for f in doc["fixtures"].as_array_mut().unwrap() {
        assert_eq!(f["color"]["cct_k"], 3000.0, "the default scene's spots are 3000 K");
    }
    for wall in ["wall_reflectance", "floor_reflectance", "ceiling_reflectance"] {
        assert!(doc["room"]["box"][wall].is_f64(), "a grey room: one reflectance per surface");
    }
    std::fs::write(&scene, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    scene
}

/// The bundled fixture library and the IES files it names copied into `dir`, so that a
/// scene written there finds its library types.
pub fn copy_fixture_library(dir: &std::path::Path) {
    let root = scenes_dir();
    std::fs::copy(root.join("fixtures.json"), dir.join("fixtures.json")).unwrap();
    std::fs::create_dir_all(dir.join("ies")).unwrap();
    for f in std::fs::read_dir(root.join("ies")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, dir.join("ies").join(f.file_name().unwrap())).unwrap();
    }
}

pub fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// A scene with the artwork at the origin facing +Z and the given fixtures.
pub fn scene_with(fixtures: Vec<FixtureFile>) -> Scene {
    let doc = SceneFile {
        name: "test".into(),
        description: None,
        site: None,
        room: None,
        artwork: Some(ArtworkFile {
            id: None,
            center: [0.0, 0.0, 0.0],
            normal: [0.0, 0.0, 1.0],
            up: [0.0, 1.0, 0.0],
            width_m: 1.0,
            height_m: 1.0,
            mirrored: false,
            rti: None,
            capture: CaptureFile::default(),
            conservation: Conservation::Medium,
            display_hours_per_year: 1000.0,
            uv_limit_uw_per_lm: None,
            cri_floor_ra: None,
        }),
        artworks: Vec::new(),
        calculation_surfaces: Vec::new(),
        fixtures,
        presets: vec![],
    };
    Scene::from_document(&scenes_dir().join("test.scene.json"), doc).unwrap()
}

pub fn fixture(light: LightFile) -> FixtureFile {
    FixtureFile {
        id: "f".into(),
        name: "f".into(),
        on: true,
        dimming: 1.0,
        color: None,
        power_w: None,
        uv_uw_per_lm: None,
        cri_ra: None,
        cri_r9: None,
        light,
    }
}

pub fn spot(position: [f64; 3], aim: [f64; 3], peak: f64) -> FixtureFile {
    fixture(LightFile::Track(TrackFile {
        position,
        aim: AimFile::Point(aim),
        aperture_diameter_m: 0.05,
        photometry: PhotometryFile::Beam(BeamFile {
            peak_cd: peak,
            beam_angle_deg: 24.0,
            field_angle_deg: 40.0,
        }),
        intensity_scale: 1.0,
    }))
}
