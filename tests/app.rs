//! The app as a user drives it: the real `VitrineApp` in egui_kittest's headless harness on
//! wgpu (lavapipe in CI) — load a scene, drag a fixture in the plan, switch presets with a
//! click, undo with Ctrl+Z — checking that the GPU preview's pixels change and that nothing
//! is logged at error level; and the real binary started with no arguments under Xvfb, as a
//! new user would, checking that it draws its window.
#![cfg(feature = "app")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use eframe::egui;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use vitrine::app::{AppOptions, VitrineApp};

/// Every record at warn level or above, so a test can say nothing went wrong.
struct Capture;
static RECORDS: Mutex<Vec<(log::Level, String)>> = Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Warn
    }
    fn log(&self, r: &log::Record<'_>) {
        if self.enabled(r.metadata()) {
            if let Ok(mut v) = RECORDS.lock() {
                v.push((r.level(), format!("{}: {}", r.target(), r.args())));
            }
        }
    }
    fn flush(&self) {}
}
static CAPTURE: Capture = Capture;

fn errors() -> Vec<String> {
    RECORDS
        .lock()
        .unwrap()
        .iter()
        .filter(|(l, _)| *l == log::Level::Error)
        .map(|(_, m)| m.clone())
        .collect()
}

fn harness(scene: PathBuf) -> Harness<'static, VitrineApp> {
    if log::set_logger(&CAPTURE).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
    // Vulkan only (lavapipe here), unless WGPU_BACKEND says otherwise: probing GL where
    // there is no EGL display logs an error that is not the app's.
    let mut setup = egui_kittest::wgpu::default_wgpu_setup();
    if let eframe::egui_wgpu::WgpuSetup::CreateNew(s) = &mut setup {
        s.instance_descriptor.backends =
            eframe::wgpu::Backends::from_env().unwrap_or(eframe::wgpu::Backends::VULKAN);
    }
    Harness::builder().with_size(egui::Vec2::new(1400.0, 900.0)).wgpu_setup(setup).build_eframe(
        move |cc| {
            VitrineApp::new(cc, AppOptions { scene: Some(scene), ..Default::default() }).unwrap()
        },
    )
}

/// Step until the lighting thread has answered for the current state.
fn settle(h: &mut Harness<'_, VitrineApp>) {
    let start = Instant::now();
    while !h.state().idle() {
        assert!(start.elapsed() < Duration::from_secs(120), "the lighting thread never answered");
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    h.step();
    h.step();
}

/// The preview sampled at a 96 × 96 grid over the artwork (RGBA), from a render of the
/// whole window: comparable between frames whatever the layout around it.
fn preview_pixels(h: &mut Harness<'_, VitrineApp>) -> Vec<u8> {
    let art = h.state().artwork_rect.expect("the artwork was laid out");
    let clip = h.state().preview_rect.expect("the preview was laid out");
    let image = h.render().expect("render");
    let ppp = image.width() as f32 / 1400.0;
    let n = 96;
    let mut out = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let p = art.min
                + egui::vec2(
                    (i as f32 + 0.5) / n as f32 * art.width(),
                    (j as f32 + 0.5) / n as f32 * art.height(),
                );
            assert!(clip.contains(p), "the whole artwork is in view");
            let (x, y) = ((p.x * ppp) as u32, (p.y * ppp) as u32);
            out.extend_from_slice(&image.get_pixel(x, y).0);
        }
    }
    out
}

/// Mean absolute difference of two equal-sized pixel buffers, per channel value.
fn mean_diff(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (*x as f64 - *y as f64).abs()).sum::<f64>() / a.len() as f64
}

/// How many pixels differ from the background: an artwork is drawn.
fn lit_pixels(p: &[u8]) -> usize {
    p.chunks_exact(4).filter(|c| c[0] > 40 || c[1] > 40 || c[2] > 40).count()
}

#[test]
fn drag_a_fixture_and_switch_presets_as_a_user_would() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::default_scene_copy(dir.path());
    let mut h = harness(scene.clone());
    settle(&mut h);
    assert!(h.state().gpu_preview, "the preview should draw on the GPU ({})", h.state().status);
    let first = preview_pixels(&mut h);
    assert!(lit_pixels(&first) > first.len() / 4 / 10, "the preview shows the artwork");
    if let Some(dir) = std::env::var_os("VITRINE_DOCS_SCREENSHOTS") {
        // The README's A/B picture: two presets at one locked exposure, lux overlay on.
        h.state_mut().switch_preset(Some("conservation".into()));
        h.state_mut().compare = Some(Some("full".into()));
        h.state_mut().overlay = true;
        settle(&mut h);
        h.get_by_label("lock exposure").click();
        h.step();
        h.remove_cursor();
        settle(&mut h);
        h.render().unwrap().save(Path::new(&dir).join("app-ab-overlay.png")).unwrap();
        h.get_by_label("lock exposure").click();
        h.state_mut().overlay = false;
        h.state_mut().compare = None;
        while h.state_mut().editor.undo() {}
        settle(&mut h);
        assert_eq!(mean_diff(&first, &preview_pixels(&mut h)), 0.0);
    }

    // Drag the left spot 60 px along the plan (toward +x).
    let (_, at) =
        h.state().drawn.fixtures.iter().find(|(id, _)| id == "spot-left").cloned().unwrap();
    let before = h.state().editor.position(0).unwrap();
    h.hover_at(at);
    h.step();
    h.drag_at(at);
    h.step();
    for k in 1..=6 {
        h.hover_at(at + egui::vec2(10.0 * k as f32, 0.0));
        h.step();
    }
    h.drop_at(at + egui::vec2(60.0, 0.0));
    h.step();
    settle(&mut h);
    let after = h.state().editor.position(0).unwrap();
    assert!(after.x > before.x + 0.2, "the drag moved the fixture: {before} -> {after}");
    assert!((after.z - before.z).abs() < 1e-9 && after.y == before.y, "only along x");
    assert!(h.state().editor.unsaved());
    let dragged = preview_pixels(&mut h);
    let d = mean_diff(&first, &dragged);
    assert!(d > 0.2, "moving a spot changes the preview (mean difference {d})");

    // One drag is one undo step.
    assert_eq!(h.state().editor.undo_depth(), 1, "one drag, one step");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.step();
    settle(&mut h);
    assert_eq!(h.state().editor.position(0).unwrap(), before);
    let undone = preview_pixels(&mut h);
    let du = mean_diff(&first, &undone);
    assert!(du < 1e-9, "undo restores the preview exactly (mean difference {du})");
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    h.step();
    settle(&mut h);
    assert_eq!(h.state().editor.position(0).unwrap(), after);

    // Switch to the brighter preset by clicking it.
    h.get_by_label("full").click();
    h.step();
    settle(&mut h);
    assert_eq!(h.state().editor.preset.as_deref(), Some("full"));
    let lux_full = h.state().frame.as_ref().unwrap().sides[0].lux.center_lux;
    h.state_mut().switch_preset(Some("conservation".into()));
    settle(&mut h);
    let lux_cons = h.state().frame.as_ref().unwrap().sides[0].lux.center_lux;
    assert!(lux_full > 10.0 * lux_cons, "full {lux_full} lx against conservation {lux_cons} lx");
    // The readout is the figure `vitrine lux` gives for the preset.
    let s = h.state().editor.scene().unwrap();
    let expect = vitrine::scene::lux::lux_report(&s, Some("conservation"), 12, 12).center_lux;
    assert!((lux_cons - expect).abs() <= 1e-9 * expect.max(1.0));

    // With exposure locked, the brighter preset shows brighter.
    h.state_mut().switch_preset(Some("full".into()));
    settle(&mut h);
    let full_auto = preview_pixels(&mut h);
    h.get_by_label("lock exposure").click();
    h.step();
    h.state_mut().switch_preset(Some("conservation".into()));
    settle(&mut h);
    let cons_locked = preview_pixels(&mut h);
    let mean = |p: &[u8]| p.iter().map(|v| *v as f64).sum::<f64>() / p.len() as f64;
    assert!(mean(&cons_locked) < mean(&full_auto) - 5.0, "dimmer preset at one exposure is darker");

    // The lux overlay and the A/B split draw something else again.
    h.state_mut().overlay = true;
    settle(&mut h);
    let overlay = preview_pixels(&mut h);
    assert!(mean_diff(&overlay, &cons_locked) > 1.0);
    h.state_mut().overlay = false;
    h.state_mut().compare = Some(Some("full".into()));
    settle(&mut h);
    assert_eq!(h.state().frame.as_ref().unwrap().sides.len(), 2);
    let split = preview_pixels(&mut h);
    assert!(mean_diff(&split, &cons_locked) > 1.0, "side B differs");

    // Export: the lighting thread writes the view at the artwork's resolution.
    let png = dir.path().join("export.png");
    h.state_mut().export_png(&png);
    h.step();
    settle(&mut h);
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (402, 395));
    assert!(h.state().status.contains("exported"), "{}", h.state().status);

    // Saving writes the scene atomically and it reads back with the moved fixture.
    h.state_mut().save();
    assert!(!h.state().editor.unsaved(), "{}", h.state().status);
    let back = vitrine::scene::Scene::load(&scene).unwrap();
    let vitrine::scene::document::LightFile::Track(t) = &back.document.fixtures[0].light else {
        panic!("spot-left is a track light")
    };
    assert!((t.position[0] - after.x).abs() < 1e-12);

    // Another program saves the scene (a `vitrine preset` run); an edit here is then not
    // saved over it: the status line says so, offers merge, save-as and reload, and the
    // edit stays. The merge takes in the other's preset and keeps the edit; both land.
    let (code, _, err) = common::run_vitrine(&[
        "preset",
        scene.to_str().unwrap(),
        "from a script",
        "--set",
        "spot-left=off",
    ]);
    assert_eq!(code, 0, "{err}");
    let theirs = std::fs::read(&scene).unwrap();
    h.state_mut().editor.set_dimming(0, 0.25);
    h.state_mut().save();
    assert!(h.state().status.contains("changed on disk"), "{}", h.state().status);
    for offer in ["Merge", "Save scene as", "Reload"] {
        assert!(h.state().status.contains(offer), "{offer}: {}", h.state().status);
    }
    assert!(h.state().editor.unsaved(), "the edit is kept");
    assert_eq!(std::fs::read(&scene).unwrap(), theirs, "the other save was overwritten");
    h.state_mut().merge();
    settle(&mut h);
    assert!(h.state().status.starts_with("merged"), "{}", h.state().status);
    assert!(h.state().editor.preset_names().contains(&"from a script".to_string()));
    assert_eq!(h.state().editor.dimming(0), 0.25);
    h.state_mut().save();
    assert!(h.state().status.starts_with("saved"), "{}", h.state().status);
    // Read back as the app would open it, in the preset the edit was made in.
    let mut back = vitrine::scene::edit::Editor::open(&scene).unwrap();
    assert!(back.preset_names().contains(&"from a script".to_string()), "theirs landed");
    back.preset = h.state().editor.preset.clone();
    assert_eq!(back.dimming(0), 0.25, "the edit landed");
    assert!(errors().is_empty(), "errors were logged: {:?}", errors());
}

#[test]
fn the_board_export_runs_beside_the_lighting_and_writes_every_preset() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(common::default_scene_copy(dir.path()));
    settle(&mut h);
    // An unsaved edit goes onto the board: dim the first fixture in the scene as saved.
    h.state_mut().editor.checkpoint("dim");
    h.state_mut().editor.set_dimming(0, 0.5);
    h.state_mut().editor.end_gesture();
    let pdf = dir.path().join("board.pdf");
    h.state_mut().export_board(&pdf, false);
    assert!(!h.state().board_idle(), "{}", h.state().status);
    // The lighting goes on meanwhile: a preset switch gets its frame.
    h.state_mut().switch_preset(Some("full".into()));
    settle(&mut h);
    assert_eq!(h.state().frame.as_ref().unwrap().sides[0].preset.as_deref(), Some("full"));
    let start = std::time::Instant::now();
    while !h.state().board_idle() && start.elapsed().as_secs() < 120 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(h.state().status.contains("wrote"), "{}", h.state().status);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("board.json")).unwrap()).unwrap();
    let doc = &h.state().editor.doc;
    let panels = json["panels"].as_array().unwrap();
    assert_eq!(panels.len(), doc.presets.len());
    assert!(std::fs::read(&pdf).unwrap().starts_with(b"%PDF-"));
    // The figures are the editor's document's, unsaved dimming included.
    let scene = vitrine::scene::Scene::from_document(&h.state().editor.path, doc.clone()).unwrap();
    for p in panels {
        let name = p["preset"].as_str().unwrap();
        let lux =
            vitrine::scene::lux::lux_report(&scene.with_preset(name).unwrap(), Some(name), 5, 3);
        assert_eq!(p["center_lux"].as_f64(), Some(lux.center_lux), "{name}");
    }
    // A bad name is refused at once.
    h.state_mut().export_board(&dir.path().join("board.jpg"), false);
    assert!(h.state().board_idle() && h.state().status.contains(".png or .pdf"));
    assert!(errors().is_empty(), "errors were logged: {:?}", errors());
}

#[test]
fn palette_adds_every_fixture_kind_and_the_scene_still_lights() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(common::default_scene_copy(dir.path()));
    settle(&mut h);
    let n0 = h.state().editor.doc.fixtures.len();
    for label in ["Spot 10°", "Spot 24°", "Flood 36°", "Wall-washer", "LED panel", "Skylight"] {
        h.get_by_label(label).click();
        h.step();
    }
    settle(&mut h);
    let n = h.state().editor.doc.fixtures.len();
    assert_eq!(n, n0 + 6);
    assert!(
        h.state().status.is_empty() || !h.state().status.contains("error"),
        "{}",
        h.state().status
    );
    let f = h.state().frame.as_ref().unwrap();
    assert_eq!(f.sides[0].fixtures_on, 2 + 6, "the two spots on as saved and the six new ones");
    // Undo takes the six additions back one by one.
    for _ in 0..6 {
        h.state_mut().undo();
    }
    assert_eq!(h.state().editor.doc.fixtures.len(), n0);
    assert!(errors().is_empty(), "errors were logged: {:?}", errors());
}

/// `vitrine` with no arguments under Xvfb: it opens the default scene and draws the lit
/// artwork (the window's screenshot, taken by the app itself once its first lit frame is
/// drawn, is not blank), and exits cleanly with nothing logged at error level.
#[test]
fn vitrine_with_no_arguments_draws_its_window() {
    if std::process::Command::new("xvfb-run").arg("--help").output().is_err() {
        eprintln!("skipped: xvfb-run is not installed (apt-get install xvfb); .ci/run installs it");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("window.png");
    let out = std::process::Command::new("timeout")
        .args(["240", "xvfb-run", "-a", "-s", "-screen 0 1600x1000x24"])
        .arg(env!("CARGO_BIN_EXE_vitrine"))
        .current_dir(dir.path())
        .env("VITRINE_SCREENSHOT", &shot)
        .env("VITRINE_EXIT_AFTER_SCREENSHOT", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "vitrine exited with {}: {stderr}", out.status);
    assert!(!stderr.lines().any(|l| l.starts_with("ERROR")), "errors: {stderr}");
    let img = image::open(&shot).unwrap().to_rgb8();
    assert!(img.width() >= 1000 && img.height() >= 600, "{}×{}", img.width(), img.height());
    let mut colours = std::collections::HashSet::new();
    for p in img.pixels() {
        colours.insert(p.0);
    }
    assert!(colours.len() > 2000, "the window shows an image ({} colours)", colours.len());
}

/// File menu actions on real files: a glTF room from the shared data replaces the fixtures
/// and lights; another RTI (a real PTM) replaces the artwork and the preview redraws it.
#[test]
fn import_a_gltf_room_and_open_another_rti() {
    let Some(gltf) = common::shared_data("lighting/gltf/atteneder_Lights/Spot/LightsSpot.gltf")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(common::default_scene_copy(dir.path()));
    settle(&mut h);
    h.state_mut().import_gltf(&gltf);
    assert!(h.state().status.starts_with("imported"), "{}", h.state().status);
    assert_eq!(h.state().editor.doc.fixtures.len(), 3, "the file's three spots");
    assert!(h.state().editor.unsaved(), "an import is not saved until asked");
    h.step();
    settle(&mut h);
    let lit =
        h.state().editor.scene().unwrap().fixtures.iter().filter(|f| f.output() > 0.0).count();
    assert!(lit >= 1);
    assert_eq!(h.state().frame.as_ref().unwrap().sides[0].fixtures_on, lit);
    if let Some(ptm) = common::shared_data("rti/ptmfitter_reference_8x5") {
        let file = std::fs::read_dir(&ptm)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .find(|p| p.extension().is_some_and(|x| x == "ptm"));
        if let Some(file) = file {
            h.state_mut().open_rti(&file);
            h.step();
            settle(&mut h);
            let art = h.state().artwork_rect.unwrap();
            assert!(
                (art.width() / art.height() - 8.0 / 5.0).abs() < 0.05,
                "an 8 × 5 artwork: {art:?}"
            );
        }
    }
    assert!(errors().is_empty(), "errors were logged: {:?}", errors());
}

/// A folder in Relight's web format opens as the artwork (File ▸ Open RTI takes the
/// folder's path): the preview shows it at its aspect, lit, no error.
#[test]
fn a_relight_web_folder_opens_as_the_artwork() {
    let Some(folder) = common::shared_data("rti/relight_cli_fits/web/bilinear_mycc") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(common::default_scene_copy(dir.path()));
    settle(&mut h);
    let before = preview_pixels(&mut h);
    h.state_mut().open_rti(&folder);
    assert!(h.state().status.starts_with("opened"), "{}", h.state().status);
    let named = h.state().editor.art().rti.clone();
    assert!(named.is_some_and(|r| r.ends_with("bilinear_mycc")), "the scene names the folder");
    h.step();
    settle(&mut h);
    let art = h.state().artwork_rect.unwrap();
    assert!((art.width() / art.height() - 402.0 / 395.0).abs() < 0.02, "402 × 395: {art:?}");
    let after = preview_pixels(&mut h);
    assert!(lit_pixels(&after) > after.len() / 4 / 10, "the preview shows the artwork");
    assert!(mean_diff(&before, &after) > 2.0, "another artwork is drawn");
    let f = h.state().frame.as_ref().unwrap();
    assert!(f.sides[0].lux.center_lux > 0.0);
    assert!(errors().is_empty(), "errors were logged: {:?}", errors());
}

/// The readouts carry the conservation figures of `vitrine lux`: the true maximum, UV and
/// colour rendering, and the scene's warnings (here a spot hung above the ceiling).
#[test]
fn readouts_show_the_scenes_warnings_and_uv_and_colour() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::default_scene_copy(dir.path());
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&scene).unwrap()).unwrap();
    for f in doc["fixtures"].as_array_mut().unwrap() {
        if f["id"] == "spot-narrow" {
            f["light"]["track"]["position"][1] = serde_json::json!(3.5);
        }
    }
    std::fs::write(&scene, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    let mut h = harness(scene.clone());
    settle(&mut h);
    assert!(
        h.query_by_label_contains("warning: fixture 'spot-narrow'").is_some(),
        "no warning shown"
    );
    assert!(h.query_by_label_contains("UV within 75 µW/lm").is_some(), "no UV readout");
    let s = vitrine::scene::Scene::load(&scene).unwrap();
    let lux = vitrine::scene::lux::lux_report(&s, None, 12, 12);
    let shown = format!("{:.1} / {:.1} lx", lux.min_lux, lux.max_lux);
    assert!(h.query_by_label(&shown).is_some(), "min / max {shown} not shown");
    assert!(errors().is_empty(), "{:?}", errors());
}

/// Turning the capture with the preview bar's buttons: the scene's artwork turns, the
/// preview draws the hung picture (width and height swapped: the icon is 402 × 395) lit,
/// the bar says how it hangs, and one undo each brings it back.
#[test]
fn the_capture_turns_and_mirrors_from_the_preview_bar() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(common::default_scene_copy(dir.path()));
    settle(&mut h);
    let upright = h.state().artwork_rect.unwrap();
    assert!((upright.width() / upright.height() - 402.0 / 395.0).abs() < 0.01);
    h.get_by_label("Turn right").click();
    h.step();
    settle(&mut h);
    assert_eq!(h.state().editor.art().up, [1.0, 0.0, 0.0]);
    let turned = h.state().artwork_rect.unwrap();
    assert!((turned.width() / turned.height() - 395.0 / 402.0).abs() < 0.01, "{turned:?}");
    assert!(h.query_by_label("turned 90° clockwise").is_some());
    let pixels = preview_pixels(&mut h);
    assert!(lit_pixels(&pixels) > pixels.len() / 4 / 10, "the hung preview is lit");
    h.get_by_label("Mirror").click();
    h.step();
    settle(&mut h);
    assert!(h.state().editor.art().mirrored);
    assert!(h.query_by_label("mirrored, turned 90° clockwise").is_some());
    h.state_mut().editor.undo();
    h.state_mut().editor.undo();
    h.step();
    settle(&mut h);
    assert_eq!(h.state().editor.art().up, [0.0, 1.0, 0.0]);
    assert!(!h.state().editor.art().mirrored);
    assert!(h.query_by_label("upright").is_some());
    assert!(errors().is_empty(), "errors were logged: {:?}", errors());
}

/// The bundled wall of three works in the app: every work's verdict and both calculation
/// surfaces in the readouts, each surface's figures those of `vitrine lux`; choosing
/// another work lights and reports that one.
#[test]
fn the_wall_of_three_shows_every_work_and_its_surfaces() {
    let dir = tempfile::tempdir().unwrap();
    let root = common::scenes_dir();
    std::fs::create_dir_all(dir.path().join("artworks")).unwrap();
    for f in [
        "e-wall-of-three.scene.json",
        "fixtures.json",
        "artworks/gilded-icon.ptm",
        "artworks/gilded-icon.ptm.json",
    ] {
        std::fs::copy(root.join(f), dir.path().join(f)).unwrap();
    }
    let path = dir.path().join("e-wall-of-three.scene.json");
    let mut h = harness(path.clone());
    settle(&mut h);
    for label in ["every work", "calculation surfaces", "floor", "wall"] {
        assert!(h.query_all_by_label(label).next().is_some(), "the readouts show {label}");
    }
    let want = vitrine::scene::lux::scene_lux_with(
        &vitrine::scene::Scene::load(&path).unwrap(),
        None,
        5,
        3,
        true,
        &mut vitrine::envmap::shares::RasterCache::default(),
    );
    {
        let f = h.state().frame.as_ref().unwrap();
        let side = &f.sides[0];
        let ids: Vec<&str> = side.artworks_lux.iter().map(|a| a.id.as_str()).collect();
        assert_eq!(ids, ["left", "centre", "right"]);
        assert_eq!(side.lux.artwork, "left");
        assert_eq!(side.surfaces.len(), 2);
        for (got, want) in side.surfaces.iter().zip(&want.surfaces) {
            assert_eq!(got.name, want.name);
            assert!((got.mean_lux - want.mean_lux).abs() <= 1e-9 * want.mean_lux.max(1.0));
        }
    }
    // A work with no capture of its own says so when chosen.
    h.state_mut().editor.doc.artworks[1].rti = None;
    h.state_mut().select_artwork(1);
    assert!(
        h.state().status.contains("'centre' names no RTI: the preview shows gilded-icon.ptm"),
        "{}",
        h.state().status
    );
    h.state_mut().editor.doc.artworks[1].rti = Some("artworks/gilded-icon.ptm".into());
    h.state_mut().select_artwork(2);
    h.step();
    settle(&mut h);
    let f = h.state().frame.as_ref().unwrap();
    assert_eq!(f.sides[0].lux.artwork, "right");
    let right = &want.artworks[2].lux;
    assert!((f.sides[0].lux.center_lux - right.center_lux).abs() <= 1e-9 * right.center_lux);
    // US units: the readouts in foot-candles, the centre the SI figure converted.
    let centre_fc = right.center_lux * 0.3048 * 0.3048;
    h.get_by_label("us").click();
    h.step();
    h.step();
    assert_eq!(h.state().units, vitrine::units::Units::Us);
    let shown = format!("{centre_fc:.2} fc");
    assert!(h.query_all_by_label(&shown).next().is_some(), "the centre as {shown}");
    assert!(h.query_by_label_contains("fc shows as captured").is_some(), "the exposure in fc");
    // A board of every work and preset, from the File menu's entry for it.
    h.get_by_label("File").click();
    h.step();
    h.step();
    assert!(h.query_by_label("Export board of every work…").is_some(), "the menu offers it");
    h.key_press(egui::Key::Escape);
    h.step();
    let board = dir.path().join("works.png");
    h.state_mut().export_board(&board, true);
    let start = std::time::Instant::now();
    while !h.state().board_idle() && start.elapsed().as_secs() < 300 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(h.state().status.contains("wrote"), "{}", h.state().status);
    eprintln!("board of every work: {:.1} s", start.elapsed().as_secs_f64());
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("works.json")).unwrap()).unwrap();
    let presets = h.state().editor.preset_names();
    let panels = json["panels"].as_array().unwrap();
    assert_eq!(panels.len(), 3 * presets.len());
    let scene = vitrine::scene::Scene::load(&path).unwrap();
    for (k, p) in panels.iter().enumerate() {
        let (work, preset) = (k / presets.len(), &presets[k % presets.len()]);
        assert_eq!(p["artwork_id"], want.artworks[work].id.as_str(), "{k}");
        assert_eq!(p["preset"], preset.as_str(), "{k}");
        let lit = scene.with_preset(preset).unwrap().with_artwork_index(work);
        let lux = vitrine::scene::lux::lux_report(&lit, Some(preset), 5, 3);
        let got = p["center_lux"].as_f64().unwrap();
        assert!((got - lux.center_lux).abs() <= 1e-9 * lux.center_lux.max(1.0), "{k}");
    }
    assert_eq!(json["works"].as_array().unwrap().len(), 3);
    assert!(errors().is_empty(), "errors were logged: {:?}", errors());
}

/// The preview's colour choice: under the default scene's 3 000 K spots a white
/// photograph shows warm with no adaptation and neutral fully adapted, on the CPU's images
/// (per-light on a software adapter) and on the GPU preview's shader (moments), and the
/// bar says what it adapted to.
#[test]
fn the_preview_shows_a_white_surface_as_a_visitor_sees_it() {
    use vitrine::color::adapt::Adaptation;
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(common::white_in_the_default_scene(dir.path()));
    settle(&mut h);
    assert_eq!(h.state().adaptation, Adaptation::Visitor, "a visitor's view to start");
    assert!(h.query_by_label_contains(" K, D 0.8").is_some(), "the bar says the degree");
    // R − B and G of the preview's lit pixels.
    let warmth = |h: &mut Harness<'_, VitrineApp>| -> (f64, f64) {
        let p = preview_pixels(h);
        let lit: Vec<&[u8]> = p.chunks_exact(4).filter(|c| c[1] > 40).collect();
        assert!(lit.len() > p.len() / 8, "the white is drawn");
        let mean = |c: usize| lit.iter().map(|px| px[c] as f64).sum::<f64>() / lit.len() as f64;
        (mean(0) - mean(2), mean(1))
    };
    for method in [vitrine::relight::Method::PerLight, vitrine::relight::Method::Moments] {
        h.state_mut().settings.method = method;
        let mut seen = Vec::new();
        for a in [Adaptation::None, Adaptation::Visitor, Adaptation::Full] {
            h.state_mut().adaptation = a;
            h.step();
            settle(&mut h);
            seen.push(warmth(&mut h));
        }
        let [(none, g), (visitor, _), (full, _)] = seen[..] else { unreachable!() };
        assert!(none > 0.25 * g, "{method:?}: a daylight camera's orange: R − B {none}, G {g}");
        assert!(full.abs() < 3.0, "{method:?}: fully adapted white is neutral: R − B {full}");
        assert!(visitor > full && visitor < 0.4 * none, "{method:?}: {none} {visitor} {full}");
    }
    assert!(h.query_by_label_contains("adapted to 30").is_some(), "the bar names the light");
    // Chosen as a user would: open the Colour list, pick "as a daylight camera sees it".
    h.get_by_label("Colour").click();
    h.step();
    h.step();
    h.get_by_label(Adaptation::None.words()).click();
    h.step();
    settle(&mut h);
    assert_eq!(h.state().adaptation, Adaptation::None);
    assert!(h.query_by_label_contains("K, not adapted").is_some(), "the bar says so");
    assert!(errors().is_empty(), "errors were logged: {:?}", errors());
}
