//! The adaptive light count (`relight::adaptive`): under every environment of the report
//! (the five probes, every bundled preset rasterised at its artwork) and under environments
//! it has never seen (the probes turned about the vertical, a sun 10⁵ times its sky, the
//! glTF rooms of `atteneder_Lights`), `per-light` at the count chosen is within the budget
//! against `reference` on the report's evaluation grid of the bundled artwork, whenever the
//! choice says it is; a spot-lit preset gets few lights and a broad probe many; the
//! pipeline and the command line carry the setting.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use glam::{DMat3, DVec3};
use vitrine::envmap::{rasterise, LatLong};
use vitrine::relight::adaptive::{self, Choice, DEFAULT_BUDGET_DE95};
use vitrine::relight::frame::ArtworkFrame;
use vitrine::relight::metrics::{map_reference, subsample};
use vitrine::relight::pipeline::{self, Overrides, Settings};
use vitrine::relight::{relight, Environment, Method, Options};
use vitrine::rti::{Encoding, Rti, RtiFile};
use vitrine::scene::document::{AimFile, LightFile};
use vitrine::scene::gltf_import::{import, ArtworkPlacement};
use vitrine::scene::Scene;

/// The report's evaluation grid (pixels on the longer edge, `ReportOptions::default()`).
const SIDE: usize = 32;
/// Map height of the environments (the probes halved to 128 × 64, scenes rasterised so).
const MAP_HEIGHT: usize = 64;
const PROBES: [&str; 5] = ["uffizi", "grace", "pisa", "ennis", "wells"];

/// One environment as the report lights the artwork under it.
struct Case {
    name: String,
    map: LatLong,
    frame: ArtworkFrame,
    opts: Options,
}

fn artwork() -> RtiFile {
    RtiFile::load(&common::scenes_dir().join("artworks/gilded-icon.ptm")).unwrap()
}

fn facing_neg_z() -> ArtworkFrame {
    ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap()
}

/// `per-light` with the default budget, up to the `--count auto` maximum.
fn auto(encoding: Encoding, capture_lux: f64, min_angle_rad: f64) -> Options {
    Options {
        count: adaptive::DEFAULT_MAX_COUNT,
        min_angle_rad,
        auto_de95: Some(DEFAULT_BUDGET_DE95),
        ..Options::new(Method::PerLight, encoding, capture_lux)
    }
}

/// The probes as the report reads them (no merge), halved to [`MAP_HEIGHT`].
fn probes(art: &RtiFile) -> Vec<Case> {
    PROBES
        .iter()
        .filter_map(|p| common::shared_data(&format!("lighting/hdr/probulator/{p}.hdr")))
        .map(|path| {
            let mut map = vitrine::envmap::read_map(&path).unwrap();
            while map.height() > MAP_HEIGHT {
                map = map.halved().unwrap();
            }
            Case {
                name: path.file_stem().unwrap().to_string_lossy().into_owned(),
                map,
                frame: facing_neg_z(),
                opts: auto(art.sidecar.encoding, 1.0, 0.0),
            }
        })
        .collect()
}

/// A scene as `vitrine relight --scene` lights it: its capture settings (encoding,
/// illuminance, the merge at the capture light's width), rasterised at its artwork.
fn scene_case(name: String, scene: &Scene, art: &RtiFile) -> Case {
    let ov = Overrides { map_height: Some(MAP_HEIGHT), ..Overrides::default() };
    let st = Settings::resolve(scene, &art.rti, art.sidecar.encoding, &ov).unwrap();
    Case {
        name,
        map: rasterise(scene, &st.raster()).0,
        frame: ArtworkFrame::of(&scene.artwork),
        opts: auto(st.encoding, st.capture_lux, st.min_angle_rad),
    }
}

/// Every bundled scene and preset.
fn presets(art: &RtiFile) -> Vec<Case> {
    vitrine::bench::bundled_presets()
        .unwrap()
        .into_iter()
        .map(|(name, scene)| scene_case(name, &scene, art))
        .collect()
}

/// The frame `relight` sees a map turned by `rotate_rad` about +Y with.
fn turned(frame: &ArtworkFrame, rotate_rad: f64) -> ArtworkFrame {
    let inv = DMat3::from_rotation_y(-rotate_rad);
    ArtworkFrame { right: inv * frame.right, up: inv * frame.up, normal: inv * frame.normal }
}

/// The choice, and `per-light` at its count against `reference` on the report's grid
/// (ΔE95), both under the case's turn.
fn choose_and_measure(rti: &Rti, sub: &Rti, c: &Case) -> (Choice, f64) {
    let choice = adaptive::choose(rti, &c.map, &c.frame, &c.opts, DEFAULT_BUDGET_DE95);
    let fixed = Options { count: choice.count, auto_de95: None, ..c.opts.clone() };
    let frame = turned(&c.frame, c.opts.rotate_rad);
    let truth = map_reference(sub, fixed.encoding, &c.map, &frame, fixed.capture_lux);
    let relit = relight(sub, &[Environment::Map(c.map.clone())], &c.frame, &fixed).unwrap();
    assert_eq!(relit.lights_per_node, choice.lights.len(), "{}: the same lights", c.name);
    (choice, truth.compare(&relit.linear).de95)
}

/// Every case within the budget whenever the choice says so; returns the choices.
fn hold_to_budget(cases: &[Case], art: &RtiFile) -> Vec<(String, Choice, f64)> {
    let sub = subsample(&art.rti, SIDE);
    let mut out = Vec::new();
    for c in cases {
        let (choice, de95) = choose_and_measure(&art.rti, &sub, c);
        eprintln!(
            "{:34} N={:5} ({:4} lights) estimate {:.2}{} true ΔE95 {:.2} ({:.1} ms)",
            c.name,
            choice.count,
            choice.lights.len(),
            choice.estimate_de,
            if choice.within_budget { "" } else { " (budget not reached)" },
            de95,
            choice.cost_ms
        );
        if choice.within_budget {
            assert!(
                de95 <= DEFAULT_BUDGET_DE95,
                "{}: N={} gives ΔE95 {de95:.2} over the budget {DEFAULT_BUDGET_DE95} (estimate {:.2}, trials {:?})",
                c.name,
                choice.count,
                choice.estimate_de,
                choice.trials
            );
        }
        out.push((c.name.clone(), choice, de95));
    }
    out
}

#[test]
fn the_chosen_count_is_within_the_budget_under_the_reports_environments() {
    let art = artwork();
    let mut cases = probes(&art);
    let probes = cases.len();
    cases.extend(presets(&art));
    let got = hold_to_budget(&cases, &art);
    // Not vacuous: every bundled preset reaches the budget, and most probes do.
    let reached = |r: &[(String, Choice, f64)]| r.iter().filter(|c| c.1.within_budget).count();
    assert_eq!(reached(&got[probes..]), cases.len() - probes, "every preset");
    assert!(reached(&got[..probes]) * 2 >= probes, "most probes");
    // A spot-lit preset needs few lights; a broad probe many.
    let n = |name: &str| got.iter().find(|c| c.0 == name).map(|c| c.1.count);
    assert!(n("a-small-gallery/accent").unwrap() <= 16, "{:?}", n("a-small-gallery/accent"));
    if probes == PROBES.len() {
        let broad = PROBES.iter().filter_map(|p| n(p)).max().unwrap();
        assert!(broad >= 256, "the broadest probe got {broad} lights");
    }
}

/// Environments the report never sees: the probes turned about the vertical (other parts
/// of each in front of the artwork), a sun 10⁵ times its sky in one texel, and the glTF
/// rooms of `atteneder_Lights` with the artwork 2 m down the first light's axis facing it.
fn never_seen(art: &RtiFile) -> Vec<Case> {
    let mut cases = Vec::new();
    for p in probes(art) {
        for deg in [90.0f64, 200.0] {
            let opts = Options { rotate_rad: deg.to_radians(), ..p.opts.clone() };
            cases.push(Case { name: format!("{} turned {deg}°", p.name), opts, ..clone(&p) });
        }
    }
    cases.push(Case {
        name: "sun 1e5 × sky".into(),
        map: vitrine::report::stiff::sky_with_sun(1e5).halved().unwrap(),
        frame: facing_neg_z(),
        opts: auto(art.sidecar.encoding, 1.0, 0.0),
    });
    for rel in
        ["Spot/LightsSpot.gltf", "Point/LightsPoint.gltf", "Directional/LightsDirectional.gltf"]
    {
        let Some(path) = common::shared_data(&format!("lighting/gltf/atteneder_Lights/{rel}"))
        else {
            continue;
        };
        let probe = ArtworkPlacement { center: DVec3::ZERO, normal: DVec3::Y };
        let first = import(&path, probe).unwrap().document;
        let placement = match &first.fixtures[0].light {
            LightFile::Track(t) => {
                let AimFile::Direction(aim) = t.aim else { panic!("{rel}: aim") };
                let (at, aim) = (DVec3::from(t.position), DVec3::from(aim));
                ArtworkPlacement { center: at + 2.0 * aim, normal: -aim }
            }
            LightFile::Distant(d) => {
                ArtworkPlacement { center: DVec3::ZERO, normal: -DVec3::from(d.direction) }
            }
            other => panic!("{rel}: {other:?}"),
        };
        let doc = import(&path, placement).unwrap().document;
        let scene = Scene::from_document(&path.with_extension("scene.json"), doc).unwrap();
        cases.push(scene_case(format!("glTF {rel}"), &scene, art));
    }
    cases
}

#[test]
fn the_chosen_count_is_within_the_budget_under_environments_the_report_never_saw() {
    let art = artwork();
    let cases = never_seen(&art);
    let got = hold_to_budget(&cases, &art);
    assert!(got.iter().filter(|c| c.1.within_budget).count() * 2 >= got.len());
}

/// `per-light` at a fixed count against `reference` on the report's grid (ΔE95), under
/// the case's turn and capture settings.
fn fixed_de95(sub: &Rti, c: &Case, count: usize) -> f64 {
    let fixed = Options { count, auto_de95: None, ..c.opts.clone() };
    let frame = turned(&c.frame, c.opts.rotate_rad);
    let truth = map_reference(sub, fixed.encoding, &c.map, &frame, fixed.capture_lux);
    let relit = relight(sub, &[Environment::Map(c.map.clone())], &c.frame, &fixed).unwrap();
    truth.compare(&relit.linear).de95
}

#[test]
fn the_live_setting_is_invisible_under_environments_the_report_never_saw() {
    // The app's live default (the report's live pick, a fixed count) must hold under
    // environments the report never saw, and under the presets with the pipeline's own
    // capture settings (the merge at the capture light's width, which the report's
    // per-light rows leave out). 256 lights, the pick of a noisier run, were measured at
    // ΔE95 1.82 under ennis turned 200°.
    let art = artwork();
    let sub = subsample(&art.rti, SIDE);
    let mut cases = never_seen(&art);
    cases.extend(presets(&art));
    assert!(cases.len() > 10, "{} cases", cases.len());
    for c in &cases {
        let de95 = fixed_de95(&sub, c, pipeline::LIVE_COUNT);
        eprintln!("{:34} per-light N={} ΔE95 {de95:.2}", c.name, pipeline::LIVE_COUNT);
        assert!(de95 < 1.0, "{}: per-light N={} ΔE95 {de95:.2}", c.name, pipeline::LIVE_COUNT);
    }
}

fn clone(c: &Case) -> Case {
    Case { name: c.name.clone(), map: c.map.clone(), frame: c.frame, opts: c.opts.clone() }
}

#[test]
fn relight_uses_the_choice_and_records_the_count() {
    let art = artwork();
    let sub = subsample(&art.rti, 48);
    let map = vitrine::report::stiff::sky_with_sun(1e3).halved().unwrap();
    let opts = auto(art.sidecar.encoding, 1.0, 0.0);
    let choice = adaptive::choose(&sub, &map, &facing_neg_z(), &opts, DEFAULT_BUDGET_DE95);
    let relit = relight(&sub, &[Environment::Map(map.clone())], &facing_neg_z(), &opts).unwrap();
    assert_eq!(relit.lights_per_node, choice.lights.len());
    assert!(choice.count > adaptive::MIN_COUNT, "{choice:?}");
    // A fixed count is untouched by a budget it does not ask for.
    let fixed = Options { auto_de95: None, count: 64, ..opts.clone() };
    let env = Environment::Map(map);
    let relit = relight(&sub, std::slice::from_ref(&env), &facing_neg_z(), &fixed).unwrap();
    let sampled = vitrine::relight::lights_of(&env, &fixed).len();
    assert_eq!(relit.lights_per_node, sampled);
    assert_ne!(sampled, choice.lights.len());
}

#[test]
fn the_pipeline_carries_the_budget_and_refuses_one_out_of_range() {
    let art = artwork();
    let scene = Scene::load(&common::scenes_dir().join("a-small-gallery.scene.json")).unwrap();
    let resolve = |auto_de95| {
        let ov = Overrides { auto_de95, method: Some(Method::PerLight), ..Overrides::default() };
        Settings::resolve(&scene, &art.rti, art.sidecar.encoding, &ov)
    };
    // The default for per-light: its count chosen within the default budget, at most the
    // stills' maximum.
    let default = resolve(None).unwrap();
    assert_eq!(default.relight_options().auto_de95, Some(DEFAULT_BUDGET_DE95));
    assert_eq!(default.count, pipeline::STILL_MAX_COUNT);
    assert_eq!(resolve(Some(None)).unwrap().relight_options().auto_de95, None);
    assert_eq!(resolve(Some(Some(0.5))).unwrap().relight_options().auto_de95, Some(0.5));
    let e = resolve(Some(Some(0.01))).unwrap_err().to_string();
    assert!(e.contains("a-small-gallery") && e.contains("budget"), "{e}");
    // Each node of a preset's grid chooses its own count, at most the maximum.
    let ov = Overrides {
        auto_de95: Some(Some(DEFAULT_BUDGET_DE95)),
        method: Some(Method::PerLight),
        map_height: Some(32),
        count: Some(64),
        ..Overrides::default()
    };
    let st =
        Settings::resolve(&scene, &subsample(&art.rti, 24), art.sidecar.encoding, &ov).unwrap();
    let want = pipeline::Want { image: true, ..pipeline::Want::default() };
    let lit = pipeline::light_preset(&scene, Some("accent"), &subsample(&art.rti, 24), &st, &want)
        .unwrap();
    let n = lit.relit.unwrap().lights_per_node;
    assert!((1..=16).contains(&n), "a spot-lit preset: {n} lights");
}

#[test]
fn count_auto_and_budget_on_the_command_line() {
    let art = common::scenes_dir().join("artworks/gilded-icon.ptm");
    let scene = common::scenes_dir().join("a-small-gallery.scene.json");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("auto.png");
    let (code, _, err) = common::run_vitrine(&[
        "relight",
        art.to_str().unwrap(),
        "--scene",
        scene.to_str().unwrap(),
        "--preset",
        "accent",
        "--method",
        "per-light",
        "--count",
        "auto",
        "--budget",
        "0.6",
        "--map-height",
        "32",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("chosen for ΔE95 ≤ 0.6"), "{err}");
    for (flag, value) in [("--budget", "0.01"), ("--budget", "nan"), ("--count", "autox")] {
        common::expect_usage_error(
            &["relight", art.to_str().unwrap(), "--scene", "x", flag, value, "-o", "x.png"],
            flag,
        );
    }
    let (_, help, _) = common::run_vitrine(&["relight", "--help"]);
    assert!(help.contains("--count <N|auto>") && help.contains("--budget <DE95>"), "{help}");
}
