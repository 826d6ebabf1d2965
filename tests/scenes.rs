//! Scenes: closed-form illuminance, every bundled scene, validation messages, atomic saves.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::f64::consts::PI;
use std::path::Path;

use common::{fixture, scene_with, scenes_dir, spot};
use glam::DVec3;
use vitrine::scene::document::*;
use vitrine::scene::lux::{fixture_illuminance, lux_report};
use vitrine::scene::model::document_bytes;
use vitrine::scene::Scene;

fn centre_lux(s: &Scene) -> f64 {
    fixture_illuminance(&s.fixtures[0], s.artwork.center, s.artwork.normal)
}

#[test]
fn point_source_follows_the_inverse_square_and_cosine_laws() {
    for d in [0.5, 1.7, 4.0] {
        let s = scene_with(vec![spot([0.0, 0.0, d], [0.0, 0.0, 0.0], 2500.0)]);
        let want = 2500.0 / (d * d);
        assert!((centre_lux(&s) - want).abs() <= 1e-9 * want, "d = {d}");
    }
    for alpha_deg in [10.0f64, 45.0, 80.0] {
        let a = alpha_deg.to_radians();
        let d = 2.0;
        let s = scene_with(vec![spot([0.0, d * a.sin(), d * a.cos()], [0.0, 0.0, 0.0], 2500.0)]);
        let want = 2500.0 * a.cos() / (d * d);
        assert!((centre_lux(&s) - want).abs() <= 1e-9 * want, "α = {alpha_deg}");
    }
    // Off the beam axis the beam model applies: at half the beam angle, half the peak.
    let s = scene_with(vec![fixture(LightFile::Track(TrackFile {
        position: [0.0, 0.0, 2.0],
        aim: AimFile::Direction([0.0, (12f64).to_radians().sin(), -(12f64).to_radians().cos()]),
        aperture_diameter_m: 0.05,
        photometry: PhotometryFile::Beam(BeamFile {
            peak_cd: 1000.0,
            beam_angle_deg: 24.0,
            field_angle_deg: 40.0,
        }),
        intensity_scale: 1.0,
    }))]);
    assert!((centre_lux(&s) - 500.0 / 4.0).abs() < 1e-9);
}

#[test]
fn light_from_behind_the_plane_gives_nothing() {
    let s = scene_with(vec![spot([0.3, 0.2, -1.0], [0.0, 0.0, 0.0], 2500.0)]);
    assert_eq!(centre_lux(&s), 0.0);
    let panel = fixture(LightFile::Area(AreaFile {
        shape: AreaShape::Rectangle { width_m: 1.0, height_m: 1.0 },
        center: [0.0, 0.0, -1.0],
        normal: [0.0, 0.0, 1.0],
        up: [0.0, 1.0, 0.0],
        emission: EmissionFile::LuminanceNits(1000.0),
        two_sided: true,
    }));
    assert_eq!(centre_lux(&scene_with(vec![panel])), 0.0);
}

/// Differential area to a parallel rectangle a × b with one corner on its normal at
/// height c (Howell's catalogue, C-11).
fn corner_form_factor(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI)
}

#[test]
fn uniform_rectangle_matches_its_form_factor() {
    let (w, h, d, l) = (0.6, 1.2, 0.8, 2000.0);
    let panel = fixture(LightFile::Area(AreaFile {
        shape: AreaShape::Rectangle { width_m: w, height_m: h },
        center: [0.0, 0.0, d],
        normal: [0.0, 0.0, -1.0],
        up: [0.0, 1.0, 0.0],
        emission: EmissionFile::LuminanceNits(l),
        two_sided: false,
    }));
    let s = scene_with(vec![panel.clone()]);
    // The centred rectangle is four corner rectangles w/2 × h/2.
    let want = PI * l * 4.0 * corner_form_factor(w / 2.0, h / 2.0, d);
    assert!((centre_lux(&s) - want).abs() <= 1e-9 * want, "{} vs {want}", centre_lux(&s));
    // One-sided, facing away: nothing.
    let mut away = panel;
    if let LightFile::Area(a) = &mut away.light {
        a.normal = [0.0, 0.0, 1.0];
    }
    assert_eq!(centre_lux(&scene_with(vec![away])), 0.0);
    // Flux form: Φ = π L A.
    let flux = fixture(LightFile::Area(AreaFile {
        shape: AreaShape::Rectangle { width_m: w, height_m: h },
        center: [0.0, 0.0, d],
        normal: [0.0, 0.0, -1.0],
        up: [0.0, 1.0, 0.0],
        emission: EmissionFile::FluxLm(PI * l * w * h),
        two_sided: false,
    }));
    assert!((centre_lux(&scene_with(vec![flux])) - want).abs() <= 1e-9 * want);
}

#[test]
fn coaxial_disc_matches_its_closed_form() {
    let (r, d, l) = (0.4, 1.1, 1500.0);
    let disc = fixture(LightFile::Area(AreaFile {
        shape: AreaShape::Disc { diameter_m: 2.0 * r },
        center: [0.0, 0.0, d],
        normal: [0.0, 0.0, -1.0],
        up: [0.0, 1.0, 0.0],
        emission: EmissionFile::LuminanceNits(l),
        two_sided: false,
    }));
    let want = PI * l * r * r / (r * r + d * d);
    let got = centre_lux(&scene_with(vec![disc]));
    assert!((got - want).abs() < 1e-5 * want, "{got} vs {want}");
}

#[test]
fn distant_light_is_cosine_weighted() {
    let a = 0.7f64;
    let s = scene_with(vec![fixture(LightFile::Distant(DistantFile {
        direction: [0.0, -a.sin(), -a.cos()],
        illuminance_lux: 20_000.0,
    }))]);
    assert!((centre_lux(&s) - 20_000.0 * a.cos()).abs() < 1e-9);
}

fn skylight(sky: SkyFile, diffusing: bool) -> FixtureFile {
    fixture(LightFile::Skylight(SkylightFile {
        center: [0.4, 2.0, 1.5],
        normal: [0.0, -1.0, 0.0],
        up: [0.0, 0.0, 1.0],
        width_m: 1.2,
        height_m: 0.8,
        sky,
        transmittance: 0.7,
        diffusing,
    }))
}

/// A CIE overcast sky through a roof opening against an independent midpoint-rule
/// quadrature over the opening's area, written here.
#[test]
fn overcast_sky_through_an_opening_matches_independent_quadrature() {
    let lz = 3000.0;
    let s = scene_with(vec![skylight(
        SkyFile { model: SkyModel::CieOvercast, level: SkyLevel::ZenithNits(lz), sun: None },
        false,
    )]);
    let got = centre_lux(&s);
    let (cx, cy, cz, w, h) = (0.4, 2.0, 1.5, 1.2, 0.8);
    let n = 1500;
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let x = cx - w / 2.0 + w * (i as f64 + 0.5) / n as f64;
            let z = cz - h / 2.0 + h * (j as f64 + 0.5) / n as f64;
            let v = DVec3::new(x, cy, z);
            let r2 = v.length_squared();
            let omega = v / r2.sqrt();
            let cos_art = omega.z; // artwork normal +Z
            let cos_open = omega.y; // opening normal −Y, seen from below
            if cos_art <= 0.0 {
                continue;
            }
            let l = lz * (1.0 + 2.0 * omega.y) / 3.0;
            sum += l * cos_art * cos_open / r2 * (w * h) / (n * n) as f64;
        }
    }
    let want = 0.7 * sum;
    assert!((got - want).abs() < 1e-4 * want, "{got} vs {want}");
    // Set by horizontal illuminance instead: E_h = 7π/9 L_z.
    let by_eh = scene_with(vec![skylight(
        SkyFile {
            model: SkyModel::CieOvercast,
            level: SkyLevel::HorizontalLux(7.0 * PI / 9.0 * lz),
            sun: None,
        },
        false,
    )]);
    assert!((centre_lux(&by_eh) - got).abs() < 1e-9 * got);
    // Diffusing glazing: a Lambertian opening of luminance τ E_h / π.
    let diffusing = scene_with(vec![skylight(
        SkyFile { model: SkyModel::Uniform, level: SkyLevel::ZenithNits(lz), sun: None },
        true,
    )]);
    let uniform = scene_with(vec![skylight(
        SkyFile { model: SkyModel::Uniform, level: SkyLevel::ZenithNits(lz), sun: None },
        false,
    )]);
    // Uniform sky, E_h = π L: diffusing and clear openings give the same light.
    assert!((centre_lux(&diffusing) - centre_lux(&uniform)).abs() < 1e-9 * centre_lux(&uniform));
}

#[test]
fn sun_through_the_opening_adds_its_direct_light() {
    let opening = |sun_dir: [f64; 3]| {
        scene_with(vec![skylight(
            SkyFile {
                model: SkyModel::CieClear,
                level: SkyLevel::ZenithNits(2000.0),
                sun: Some(SunFile {
                    direction: Some(sun_dir),
                    position: None,
                    normal_illuminance_lux: 80_000.0,
                }),
            },
            false,
        )])
    };
    // Sun straight through the opening's centre from the artwork's centre.
    let through = DVec3::new(0.4, 2.0, 1.5).normalize();
    let lit = opening(through.to_array());
    // A sun at the same elevation but on the far side misses the opening.
    let missed = opening([-through.x, through.y, -through.z]);
    let direct = 0.7 * 80_000.0 * through.z;
    let diff = centre_lux(&lit) - centre_lux(&missed);
    // The two skies differ a little too (the circumsolar term), so compare loosely.
    assert!((diff - direct).abs() < 0.05 * direct, "{diff} vs {direct}");
}

#[test]
fn every_bundled_scene_loads_with_every_preset_and_saves_identically() {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if !path.to_string_lossy().ends_with(".scene.json") {
            continue;
        }
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(scene.document.presets.len() >= 2, "{}: needs several presets", path.display());
        let mut distinct = std::collections::BTreeSet::new();
        for p in &scene.document.presets {
            let s = scene.with_preset(&p.name).unwrap();
            let r = lux_report(&s, Some(&p.name), 5, 3);
            assert!(r.center_lux.is_finite() && r.center_lux >= 0.0);
            distinct.insert((r.center_lux * 1e6).round() as i64);
        }
        assert!(distinct.len() >= 2, "{}: presets give the same light", path.display());
        // save → load → save is byte-identical, and the committed file is canonical.
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(
            document_bytes(&scene.document).unwrap(),
            bytes,
            "{} is not canonical",
            path.display()
        );
        let tmp = tempfile::tempdir().unwrap();
        let copy = tmp.path().join("copy.scene.json");
        Scene::save_document(&scene.document, &copy).unwrap();
        assert_eq!(std::fs::read(&copy).unwrap(), bytes);
        names.push(path.file_name().unwrap().to_string_lossy().into_owned());
    }
    names.sort();
    assert!(names.len() >= 4, "{names:?}");
    assert_eq!(names[0], "a-small-gallery.scene.json", "the default scene sorts first");
}

#[test]
fn committed_schema_is_generated_from_the_types() {
    let committed = std::fs::read_to_string(scenes_dir().join("schema.json")).unwrap();
    // Compared without printing both (the schema is long).
    assert!(
        committed == schema_json(),
        "scenes/schema.json is stale: run cargo run -- schema -o scenes/schema.json"
    );
}

fn write_scene(dir: &Path, name: &str, edit: impl Fn(&mut serde_json::Value)) -> String {
    let src = std::fs::read_to_string(scenes_dir().join("a-small-gallery.scene.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&src).unwrap();
    v["artwork"]["rti"] = serde_json::Value::Null;
    v["artwork"].as_object_mut().unwrap().remove("rti");
    edit(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
    // The library beside it.
    std::fs::copy(scenes_dir().join("fixtures.json"), dir.join("fixtures.json")).unwrap();
    path.display().to_string()
}

#[test]
fn invalid_scenes_name_the_file_path_value_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let beam = |v: &mut serde_json::Value, angle: f64| {
        v["fixtures"][0]["light"]["track"]["photometry"] = serde_json::json!({"beam": {"peak_cd": 1000.0, "beam_angle_deg": angle, "field_angle_deg": 200.0}});
    };
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "beam.scene.json",
            Box::new(move |v| beam(v, 190.0)),
            "fixtures[0].light.track.photometry.beam.beam_angle_deg = 190: must be in (0, 180)",
        ),
        (
            "negative.scene.json",
            Box::new(
                |v| v["fixtures"][0]["light"]["track"]["photometry"] = serde_json::json!({"beam": {"peak_cd": -5.0, "beam_angle_deg": 20.0, "field_angle_deg": 30.0}}),
            ),
            "peak_cd = -5: must not be negative",
        ),
        (
            "normal.scene.json",
            Box::new(|v| v["artwork"]["normal"] = serde_json::json!([0.0, 0.0, 0.0])),
            "artwork.normal = [0.0, 0.0, 0.0]: must be a non-zero direction",
        ),
        (
            "dimming.scene.json",
            Box::new(|v| v["fixtures"][1]["dimming"] = serde_json::json!(1.5)),
            "fixtures[1].dimming = 1.5: must be in [0, 1]",
        ),
        (
            "unknown.scene.json",
            Box::new(|v| v["artwork"]["colour"] = serde_json::json!(1)),
            "unknown field `colour`",
        ),
        (
            "ies.scene.json",
            Box::new(|v| {
                v["fixtures"][0]["light"]["track"]["photometry"] =
                    serde_json::json!({"ies": "nope.ies"})
            }),
            "nope.ies",
        ),
        (
            "rti.scene.json",
            Box::new(|v| v["artwork"]["rti"] = serde_json::json!("missing.ptm")),
            "artwork.rti = \"missing.ptm\": file not found",
        ),
        (
            "inf.scene.json",
            Box::new(|v| v["artwork"]["width_m"] = serde_json::json!(-1.0)),
            "artwork.width_m = -1: must be positive",
        ),
        (
            "preset.scene.json",
            Box::new(|v| v["presets"][0]["fixtures"]["ghost"] = serde_json::json!({"on": true})),
            "presets[0].fixtures.ghost = \"ghost\": names no fixture",
        ),
        (
            "library.scene.json",
            Box::new(|v| {
                v["fixtures"][0]["light"]["track"]["photometry"] =
                    serde_json::json!({"library": "no-such"})
            }),
            "not in",
        ),
    ];
    for (name, edit, needle) in cases {
        let path = write_scene(d, name, edit);
        let (code, _, err) = common::run_vitrine(&["lux", &path]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
    }
    // JSON cannot spell NaN; an overflowing number is refused at its place.
    let path = d.join("nan.scene.json");
    let text = std::fs::read_to_string(scenes_dir().join("a-small-gallery.scene.json")).unwrap();
    std::fs::write(&path, text.replacen("\"width_m\": 0.8", "\"width_m\": 1e999", 1)).unwrap();
    let (code, _, err) = common::run_vitrine(&["lux", path.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("artwork.width_m") && err.contains("line"), "{err}");
}

#[test]
fn lux_command_reports_json_and_presets() {
    let scene = scenes_dir().join("a-small-gallery.scene.json");
    let s = scene.to_str().unwrap();
    let (code, out, err) =
        common::run_vitrine(&["lux", s, "--preset", "full", "--grid", "4x2", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["grid_lux"].as_array().unwrap().len(), 8);
    assert!(v["center_lux"].as_f64().unwrap() > 500.0);
    assert_eq!(v["passes"], false);
    let (_, out, _) = common::run_vitrine(&["lux", s, "--preset", "conservation", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["max_lux"].as_f64().unwrap() <= 50.0);
    assert_eq!(v["passes"], true);
    let (code, _, err) = common::run_vitrine(&["lux", s, "--preset", "nope"]);
    assert_eq!(code, 1);
    assert!(err.contains("no such preset") && err.contains("conservation"), "{err}");
}

/// A `vitrine preset` save that dies mid-write, or with its temporary file whole but not
/// yet renamed (the process aborts there, as a SIGKILL or a power cut would stop it), leaves
/// the old scene byte for byte; the next save succeeds, writes the new one whole and clears
/// the temporary files the dead ones left.
#[test]
fn a_save_that_dies_leaves_the_old_scene_whole() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_scene(dir.path(), "big.scene.json", |v| {
        v["description"] = serde_json::Value::String("x".repeat(1 << 20));
    });
    // Canonical first, so "old" has a known form.
    let scene = Scene::load(Path::new(&path)).unwrap();
    Scene::save_document(&scene.document, Path::new(&path)).unwrap();
    let before = std::fs::read(&path).unwrap();
    for fault in ["mid-write", "before-rename"] {
        let status = std::process::Command::new(common::vitrine_bin())
            .args(["preset", &path, "dying", "--set", "spot-left=off"])
            .env("VITRINE_FAULT_SAVE", fault)
            .stderr(std::process::Stdio::null())
            .status()
            .unwrap();
        assert!(!status.success(), "{fault}: the save was made to die");
        assert_eq!(std::fs::read(&path).unwrap(), before, "{fault}: the old scene, whole");
    }
    let (code, _, err) = common::run_vitrine(&["preset", &path, "lived", "--set", "spot-left=off"]);
    assert_eq!(code, 0, "{err}");
    let scene = Scene::load(Path::new(&path)).unwrap();
    assert!(scene.document.presets.iter().any(|p| p.name == "lived"));
    assert!(!scene.document.presets.iter().any(|p| p.name == "dying"));
    // The temporary files the dead saves left are gone after the next one.
    let mut names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["big.scene.json", "fixtures.json"], "stray files");
}

/// The sun from place and time: due south at solar noon in the northern hemisphere, at
/// altitude 90° − latitude near an equinox; in the east in the morning.
#[test]
fn sun_position_from_latitude_longitude_and_time() {
    use vitrine::scene::model::sun_world_direction;
    let noon = humantime::parse_rfc3339("2026-03-20T12:07:00Z").unwrap();
    let ms = noon.duration_since(std::time::UNIX_EPOCH).unwrap().as_millis() as i64;
    let d = sun_world_direction(ms, 48.0, 0.0, DVec3::NEG_Z);
    let altitude = d.y.asin().to_degrees();
    assert!((altitude - 42.0).abs() < 1.0, "altitude {altitude}");
    // North is −Z, so south is +Z; east +X.
    let azimuth_from_south = d.x.atan2(d.z).to_degrees();
    assert!(azimuth_from_south.abs() < 2.0, "{azimuth_from_south}");
    let morning = ms - 5 * 3600 * 1000;
    let m = sun_world_direction(morning, 48.0, 0.0, DVec3::NEG_Z);
    assert!(m.x > 0.5 && m.y > 0.0, "{m}");
}

/// A preset re-aims a track light: pointing it away moves its beam off the artwork.
#[test]
fn presets_re_aim_track_lights() {
    let mut doc = Scene::load(&scenes_dir().join("a-small-gallery.scene.json")).unwrap().document;
    let away =
        PresetFixtureFile { on: None, dimming: None, aim: Some(AimFile::Point([-2.5, 0.0, 0.0])) };
    doc.presets.push(PresetFile {
        name: "away".into(),
        fixtures: [("spot-left".to_string(), away)].into(),
    });
    let path = scenes_dir().join("a-small-gallery.scene.json");
    let scene = Scene::from_document(&path, doc.clone()).unwrap();
    let before = lux_report(&scene, None, 1, 1).per_fixture[0].center_lux;
    let after =
        lux_report(&scene.with_preset("away").unwrap(), None, 1, 1).per_fixture[0].center_lux;
    assert!(after < 0.2 * before, "{before} -> {after}");
    // Aiming at its own position is refused, naming the preset.
    let own = PresetFixtureFile {
        on: None,
        dimming: None,
        aim: Some(AimFile::Point([-0.5, 3.0, 0.808])),
    };
    doc.presets.push(PresetFile {
        name: "self".into(),
        fixtures: [("spot-left".to_string(), own)].into(),
    });
    let err = Scene::from_document(&path, doc).unwrap_err().to_string();
    assert!(
        err.contains("presets[5].fixtures.spot-left.aim.point") && err.contains("must differ"),
        "{err}"
    );
}
