//! The one lighting pipeline: `vitrine relight --scene`, a board panel and the app's
//! lighting thread light the same scene, preset and settings to the same pixels; settings
//! resolve from the scene (encoding, merge angle, capture illuminance) the same way for
//! every caller, and bad settings are refused before any work.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use common::run_vitrine;
use vitrine::board::{self, BoardExposure, BoardOptions};
use vitrine::relight::pipeline::{self, Overrides, Settings};
use vitrine::relight::{Exposure, Method};
use vitrine::rti::{Encoding, RtiFile};
use vitrine::scene::Scene;
use vitrine::{DEFAULT_SCENE, SAMPLE_ARTWORK};

const PRESET: &str = "left only";
const MAP_HEIGHT: usize = 32;
const EXPOSURE_LUX: f64 = 150.0;

/// `vitrine relight --scene` as a user types it: the PNG's RGB bytes.
fn cli_png(extra: &[&str]) -> (Vec<u8>, (u32, u32)) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cli.png");
    let h = MAP_HEIGHT.to_string();
    let e = EXPOSURE_LUX.to_string();
    let mut args = vec![
        "relight",
        SAMPLE_ARTWORK,
        "--scene",
        DEFAULT_SCENE,
        "--preset",
        PRESET,
        "--map-height",
        &h,
        "--exposure-lux",
        &e,
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let (code, _, err) = run_vitrine(&args);
    assert_eq!(code, 0, "{err}");
    let img = image::open(&out).unwrap().to_rgb8();
    let size = img.dimensions();
    (img.into_raw(), size)
}

/// One board panel of the same preset at the same exposure.
fn board_rgb(scene: &Scene, art: &RtiFile) -> Vec<u8> {
    let opts = BoardOptions {
        presets: vec![Some(PRESET.into())],
        exposure: BoardExposure::Common(Some(EXPOSURE_LUX)),
        lighting: Overrides { map_height: Some(MAP_HEIGHT), ..Overrides::default() },
        date: "test".into(),
        ..BoardOptions::default()
    };
    let b = board::build(scene, art, "gilded-icon.ptm", &opts, &|_, _, _| {}).unwrap();
    b.panels[0].image_rgb(b.works[0].capture_lux)
}

#[test]
fn cli_board_and_app_light_a_preset_to_the_same_pixels() {
    let scene = Scene::load(Path::new(DEFAULT_SCENE)).unwrap();
    let art = RtiFile::load(Path::new(SAMPLE_ARTWORK)).unwrap();
    let (cli, (w, h)) = cli_png(&[]);
    assert_eq!((w as usize, h as usize), (art.rti.width(), art.rti.height()));
    let panel = board_rgb(&scene, &art);
    assert_eq!(cli.len(), panel.len());
    let differ = cli.iter().zip(&panel).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "CLI and board differ in {differ} of {} bytes", cli.len());
    // Not a vacuous equality: the image is lit and varies across the artwork.
    let mut levels = [false; 256];
    cli.iter().for_each(|v| levels[*v as usize] = true);
    let distinct = levels.iter().filter(|l| **l).count();
    let max = cli.iter().copied().max().unwrap_or(0);
    assert!(distinct >= 32 && max > 64, "{distinct} levels, max {max}");

    #[cfg(feature = "app")]
    {
        use vitrine::app::worker::{light, Job, Settings as AppSettings};
        let job = Job {
            generation: 1,
            doc: scene.document.clone(),
            artwork: 0,
            path: scene.path.clone(),
            sides: vec![Some(PRESET.into())],
            // The stills' count (chosen within the budget, at most STILL_MAX_COUNT) in
            // place of the live preview's fixed one: the same settings, the same pixels.
            settings: AppSettings {
                map_height: MAP_HEIGHT,
                auto: true,
                count: pipeline::STILL_MAX_COUNT,
                ..AppSettings::default()
            },
            exposure: Exposure::Lux(EXPOSURE_LUX),
            adaptation: Default::default(),
            cpu_image: true,
            export: None,
            view: None,
        };
        let frame = light(&job, &art).unwrap();
        let rgba = frame.sides[0].image.as_ref().expect("a CPU image was asked for");
        let app: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        let differ = cli.iter().zip(&app).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "CLI and the app's worker differ in {differ} bytes");
        // The worker's lux figures are the board's on their own grid: the same centre.
        let lit = pipeline::light_preset(
            &scene,
            Some(PRESET),
            &art.rti,
            &Settings::resolve(&scene, &art.rti, art.sidecar.encoding, &Overrides::default())
                .unwrap(),
            &pipeline::Want { image: false, ..pipeline::Want::default() },
        )
        .unwrap();
        assert_eq!(frame.sides[0].lux.center_lux, lit.lux.center_lux);
    }
}

#[test]
fn relight_scene_honours_the_scenes_capture_encoding() {
    // The same scene, stating that the capture's values are linear light.
    let mut scene = Scene::load(Path::new(DEFAULT_SCENE)).unwrap();
    scene.document.artwork_file_mut(0).unwrap().capture.encoding = Some(Encoding::Linear);
    scene.document.artwork_file_mut(0).unwrap().rti = Some(SAMPLE_ARTWORK.into());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("linear.scene.json");
    Scene::save_document(&scene.document, &path).unwrap();
    // Its fixture library beside it, as beside the bundled scene.
    let library = Path::new(DEFAULT_SCENE).with_file_name("fixtures.json");
    std::fs::copy(library, dir.path().join("fixtures.json")).unwrap();
    let run = |scene: &str, extra: &[&str]| {
        let out = dir.path().join("x.png");
        let mut args = vec![
            "relight",
            SAMPLE_ARTWORK,
            "--scene",
            scene,
            "--map-height",
            "32",
            "--exposure-lux",
            "150",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, _, err) = run_vitrine(&args);
        assert_eq!(code, 0, "{err}");
        image::open(&out).unwrap().to_rgb8().into_raw()
    };
    let stated = run(path.to_str().unwrap(), &[]);
    let flagged = run(DEFAULT_SCENE, &["--encoding", "linear"]);
    let srgb = run(DEFAULT_SCENE, &[]);
    // The room is the same (the scene's path only moves where its artwork is found).
    assert_eq!(stated, flagged, "the scene's capture.encoding is what --encoding says");
    let differ = stated.iter().zip(&srgb).filter(|(a, b)| a != b).count();
    assert!(differ > stated.len() / 4, "linear and sRGB decodes differ ({differ} bytes)");
}

#[test]
fn settings_resolve_from_the_scene_and_overrides() {
    let scene = Scene::load(Path::new(DEFAULT_SCENE)).unwrap();
    let art = RtiFile::load(Path::new(SAMPLE_ARTWORK)).unwrap();
    let s = Settings::resolve(&scene, &art.rti, Encoding::Srgb, &Overrides::default()).unwrap();
    assert_eq!(s.method, Method::PerLight, "per-light, its count chosen");
    assert_eq!(s.auto_de95, Some(pipeline::DEFAULT_BUDGET_DE95));
    // The bundled scene states a 3° capture light: the merge angle follows it.
    assert!((s.min_angle_rad.to_degrees() - 3.0).abs() < 1e-12);
    assert_eq!(s.map_height, pipeline::DEFAULT_MAP_HEIGHT);
    assert_eq!(s.count, pipeline::STILL_MAX_COUNT);
    assert!(s.bounce);
    assert_eq!(s.env_grid, None);
    assert_eq!(s.grid_for(&scene), pipeline::default_grid(&scene));
    assert!(!s.capture_lux_known && s.capture_lux == 1.0);
    // The file's own statement holds unless the scene states one.
    let lin = Settings::resolve(&scene, &art.rti, Encoding::Linear, &Overrides::default());
    assert_eq!(lin.unwrap().encoding, Encoding::Linear);
    let ov = Overrides {
        min_angle_rad: Some(0.0),
        env_grid: Some(2),
        capture_lux: Some(1000.0),
        ..Overrides::default()
    };
    let s = Settings::resolve(&scene, &art.rti, Encoding::Srgb, &ov).unwrap();
    assert_eq!((s.min_angle_rad, s.grid_for(&scene), s.capture_lux), (0.0, 2, 1000.0));
    assert!(s.capture_lux_known);
    // `reference` lights one environment; per-light takes the grid the scene needs.
    let r = Overrides { method: Some(Method::Reference), ..Overrides::default() };
    assert_eq!(
        Settings::resolve(&scene, &art.rti, Encoding::Srgb, &r).unwrap().grid_for(&scene),
        1
    );
    let pl = Overrides { method: Some(Method::PerLight), ..Overrides::default() };
    assert_eq!(
        Settings::resolve(&scene, &art.rti, Encoding::Srgb, &pl).unwrap().grid_for(&scene),
        vitrine::relight::pipeline::default_grid(&scene)
    );
    // Refusals name the scene and the setting.
    for (ov, needle) in [
        (Overrides { env_grid: Some(10), ..Overrides::default() }, "grid"),
        (Overrides { map_height: Some(4), ..Overrides::default() }, "map height"),
        (Overrides { count: Some(0), ..Overrides::default() }, "light count"),
        (Overrides { min_angle_rad: Some(f64::NAN), ..Overrides::default() }, "merge angle"),
        (Overrides { capture_lux: Some(-1.0), ..Overrides::default() }, "capture"),
        (Overrides { exposure: Some(Exposure::Lux(0.0)), ..Overrides::default() }, "exposure"),
        (Overrides { method: Some(Method::HshSh), ..Overrides::default() }, "HSH"),
        (
            Overrides {
                method: Some(Method::Reference),
                env_grid: Some(3),
                ..Overrides::default()
            },
            "one environment",
        ),
    ] {
        let e = Settings::resolve(&scene, &art.rti, Encoding::Srgb, &ov).unwrap_err().to_string();
        assert!(e.contains(needle) && e.contains("a-small-gallery"), "{e}");
    }
}

#[test]
fn bad_values_are_refused_before_any_work() {
    // A missing artwork would fail on load: these fail first, at the flag.
    for (args, needle) in [
        (vec!["--env-grid", "10"], "--env-grid"),
        (vec!["--env-grid", "0"], "--env-grid"),
        (vec!["--map-height", "4"], "--map-height"),
        (vec!["--count", "0"], "--count"),
        (vec!["--min-angle", "200"], "--min-angle"),
        (vec!["--min-angle", "nan"], "--min-angle"),
        (vec!["--exposure-lux", "0"], "--exposure-lux"),
        (vec!["--rotate", "inf"], "--rotate"),
        (vec!["--sampler", "best"], "--sampler"),
        (vec!["--method", "fast"], "--method"),
    ] {
        let mut all =
            vec!["relight", "missing.ptm", "--scene", "missing.scene.json", "-o", "x.png"];
        all.extend(args);
        common::expect_usage_error(&all, needle);
    }
    common::expect_usage_error(
        &["board", "missing.scene.json", "--all", "--env-grid", "12", "-o", "b.png"],
        "--env-grid",
    );
    common::expect_usage_error(
        &["sample", "missing.exr", "--sampler", "x", "-o", "l.json"],
        "--sampler",
    );
    common::expect_usage_error(
        &["envmap", "missing.json", "--map-height", "0", "-o", "m.exr"],
        "--map-height",
    );
}
