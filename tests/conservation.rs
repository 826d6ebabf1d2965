//! Conservation figures a conservator signs: CIE 157:2004's categories, the true maximum
//! and minimum on the artwork whatever the grid, the annual exposure with daylight summed
//! over the year, UV and colour rendering, and the scene checks' warnings.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use glam::DVec3;
use serde_json::{json, Value};
use vitrine::scene::document::SceneFile;
use vitrine::scene::lux::{lux_report, DEFAULT_GRID};
use vitrine::scene::Scene;

/// A scene from JSON: a 4 × 3 × 5 m box room, the artwork on the wall z = 0 facing +Z,
/// `artwork` merged into the default artwork, and `fixtures`.
fn scene(artwork: Value, fixtures: Value, extra: Value) -> Scene {
    let mut art = json!({
        "center": [0.0, 1.5, 0.0], "normal": [0.0, 0.0, 1.0], "up": [0.0, 1.0, 0.0],
        "width_m": 1.2, "height_m": 0.9, "conservation": "medium",
        "display_hours_per_year": 2500.0
    });
    for (k, v) in artwork.as_object().unwrap() {
        art[k] = v.clone();
    }
    let mut doc = json!({
        "name": "test",
        "room": {"box": {"min": [-2.0, 0.0, 0.0], "max": [2.0, 3.0, 5.0],
            "wall_reflectance": 0.0, "floor_reflectance": 0.0, "ceiling_reflectance": 0.0}},
        "artwork": art,
        "fixtures": fixtures,
    });
    for (k, v) in extra.as_object().unwrap() {
        doc[k] = v.clone();
    }
    let doc: SceneFile = serde_json::from_value(doc).unwrap();
    Scene::from_document(&common::scenes_dir().join("test.scene.json"), doc).unwrap()
}

fn spot(id: &str, position: [f64; 3], aim: [f64; 3], beam: f64, field: f64) -> Value {
    json!({"id": id, "name": id, "light": {"track": {"position": position,
        "aim": {"point": aim}, "aperture_diameter_m": 0.05,
        "photometry": {"beam": {"peak_cd": 5000.0, "beam_angle_deg": beam,
        "field_angle_deg": field}}}}})
}

/// The largest and smallest total illuminance over a `cols × rows` grid of nodes, edges
/// included, each point summed here from the public per-point formula.
fn grid_extremes(s: &Scene, cols: usize, rows: usize) -> (f64, f64) {
    let a = &s.artwork;
    let (mut hi, mut lo) = (0.0f64, f64::INFINITY);
    for j in 0..rows {
        for i in 0..cols {
            let (u, v) = (i as f64 / (cols - 1) as f64 - 0.5, 0.5 - j as f64 / (rows - 1) as f64);
            let e = vitrine::scene::lux::illuminance(s, a.point(u, v));
            hi = hi.max(e);
            lo = lo.min(e);
        }
    }
    (hi, lo)
}

#[test]
fn lux_json_gives_cie_157_limits_for_each_category() {
    for (category, lux, hours) in
        [("low", 200.0, 600_000.0), ("medium", 50.0, 150_000.0), ("high", 50.0, 15_000.0)]
    {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.scene.json");
        common::copy_fixture_library(dir.path());
        let mut doc: Value = serde_json::from_slice(
            &std::fs::read(common::scenes_dir().join("a-small-gallery.scene.json")).unwrap(),
        )
        .unwrap();
        doc["artwork"]["conservation"] = json!(category);
        doc["artwork"]["rti"] = json!(null);
        std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
        let (code, out, err) = common::run_vitrine(&["lux", path.to_str().unwrap(), "--json"]);
        assert_eq!(code, 0, "{err}");
        let r: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(r["limit_lux"], json!(lux), "{category}");
        assert_eq!(r["annual_limit_lux_hours"], json!(hours), "{category}");
        assert_eq!(r["conservation"], json!(category));
    }
    // The schema's descriptions file oil and tempera under low.
    let schema: Value = serde_json::from_str(&vitrine::scene::document::schema_json()).unwrap();
    let text = schema.to_string();
    let low = text.find("Low responsivity: oil and tempera paintings").expect("low names oil");
    assert!(text[..low].contains("Medium responsivity: watercolours"));
    // Every bundled scene's artwork is the tempera icon: low.
    for name in ["a-small-gallery", "b-wall-washers", "c-skylit-room", "d-mixed-room"] {
        let s = Scene::load(&common::scenes_dir().join(format!("{name}.scene.json"))).unwrap();
        assert_eq!(s.artwork.conservation, vitrine::scene::document::Conservation::Low, "{name}");
    }
}

/// Every bundled preset's maximum (and minimum) on the default grid within 1 % (here 0.25 %) of a
/// 301 × 226 grid's; the grid alone misses one by more (so this test can fail).
#[test]
fn bundled_presets_max_is_the_fine_grids_within_one_percent() {
    let mut grid_only_worst = 0.0f64;
    let names =
        ["a-small-gallery", "b-wall-washers", "c-skylit-room", "d-mixed-room", "e-wall-of-three"];
    for name in names {
        let scene = Scene::load(&common::scenes_dir().join(format!("{name}.scene.json"))).unwrap();
        let presets: Vec<Option<String>> = std::iter::once(None)
            .chain(scene.document.presets.iter().map(|p| Some(p.name.clone())))
            .collect();
        // Every work of the scene, in every preset.
        let works = (0..scene.artworks.len()).map(|i| scene.with_artwork_index(i));
        for (base, preset) in works.flat_map(|b| presets.iter().map(move |p| (b.clone(), p))) {
            let name = format!("{name} '{}'", base.artwork.id);
            let s = match &preset {
                Some(p) => base.with_preset(p).unwrap(),
                None => base.clone(),
            };
            let r = lux_report(&s, preset.as_deref(), DEFAULT_GRID.0, DEFAULT_GRID.1);
            let (hi, lo) = grid_extremes(&s, 301, 226);
            let at = format!("{name} {preset:?}: {} against {hi}", r.max_lux);
            eprintln!(
                "{name} {preset:?}: max {:+.4} %, min {:+.4} % against 301 × 226",
                100.0 * (r.max_lux / hi - 1.0),
                100.0 * (r.min_lux / lo.max(1e-300) - 1.0)
            );
            assert!((r.max_lux - hi).abs() <= 0.0025 * hi, "{at}"); // the issue asks 1 %
            assert!(
                r.min_lux <= lo * 1.0001 + 1e-9 && r.min_lux >= 0.99 * lo,
                "{name} {preset:?} min {} against {lo}",
                r.min_lux
            );
            // The point named is where that illuminance is.
            let p = DVec3::from(r.max_at.world_m);
            assert!(
                (vitrine::scene::lux::illuminance(&s, p) - r.max_lux).abs() < 1e-9 * hi.max(1.0)
            );
            let grid_max = r.grid_lux.iter().copied().fold(r.center_lux, f64::max);
            grid_only_worst = grid_only_worst.max(1.0 - grid_max / hi);
        }
    }
    assert!(grid_only_worst > 0.01, "the 5 × 3 grid alone is within 1 % everywhere");
}

/// Narrow spots aimed between any grid's points, and clusters of them, in scenes no test
/// has seen: the maximum within 1 % of a 301 × 226 grid's.
#[test]
fn narrow_spots_between_grid_points_do_not_hide_the_peak() {
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut missed_by_grid = 0;
    for case in 0..12 {
        let n = 1 + case % 4;
        let fixtures: Vec<Value> = (0..n)
            .map(|k| {
                let beam = 2.0 + 8.0 * next();
                let aim = [1.1 * (next() - 0.5), 1.5 + 0.8 * (next() - 0.5), 0.0];
                let pos = [3.0 * (next() - 0.5), 2.9, 0.5 + 2.5 * next()];
                spot(&format!("s{k}"), pos, aim, beam, beam * (1.3 + next()))
            })
            .collect();
        let s = scene(json!({}), Value::Array(fixtures), json!({}));
        let r = lux_report(&s, None, DEFAULT_GRID.0, DEFAULT_GRID.1);
        let (hi, _) = grid_extremes(&s, 301, 226);
        assert!((r.max_lux - hi).abs() <= 0.0025 * hi, "case {case}: {} against {hi}", r.max_lux);
        eprintln!(
            "case {case}: max {:+.4} % against 301 × 226 (the 5 × 3 grid alone: {:+.1} %)",
            100.0 * (r.max_lux / hi - 1.0),
            100.0 * (r.grid_lux.iter().copied().fold(r.center_lux, f64::max) / hi - 1.0)
        );
        let grid_max = r.grid_lux.iter().copied().fold(r.center_lux, f64::max);
        if grid_max < 0.99 * hi {
            missed_by_grid += 1;
        }
        // The same maximum whatever grid the report is asked for.
        for (c, rr) in [(12, 12), (2, 7), (40, 30)] {
            let other = lux_report(&s, None, c, rr);
            assert!(
                (other.max_lux - r.max_lux).abs() <= 1e-3 * r.max_lux,
                "case {case} grid {c}x{rr}"
            );
        }
    }
    assert!(missed_by_grid >= 6, "only {missed_by_grid} cases fool the 5 × 3 grid");
}

fn warnings_of(s: &Scene) -> String {
    s.warnings.join("\n")
}

#[test]
fn each_warning_comes_from_a_scene_with_the_mistake_and_only_there() {
    let good = spot("good", [0.0, 2.9, 1.5], [0.0, 1.5, 0.0], 24.0, 40.0);
    let sound = scene(json!({}), json!([good]), json!({}));
    assert!(sound.warnings.is_empty(), "{}", warnings_of(&sound));

    // A spot above the ceiling.
    let s = scene(
        json!({}),
        json!([spot("high", [0.0, 3.4, 1.5], [0.0, 1.5, 0.0], 24.0, 40.0)]),
        json!({}),
    );
    let w = warnings_of(&s);
    assert!(
        w.contains("'high'") && w.contains("outside the room") && w.contains("above the ceiling"),
        "{w}"
    );
    // Behind the artwork's wall.
    let s = scene(
        json!({}),
        json!([spot("behind", [0.0, 2.5, -0.5], [0.0, 1.5, 0.0], 24.0, 40.0)]),
        json!({}),
    );
    let w = warnings_of(&s);
    assert!(w.contains("'behind'") && w.contains("behind the artwork's wall"), "{w}");
    // Aimed into the ceiling it hangs from.
    let s = scene(
        json!({}),
        json!([spot("up", [0.0, 2.9, 1.5], [0.0, 3.0, 1.5], 24.0, 40.0)]),
        json!({}),
    );
    let w = warnings_of(&s);
    assert!(
        w.contains("'up'") && w.contains("aimed away") && w.contains("runs into 'ceiling'"),
        "{w}"
    );
    // Aimed at the side wall, far from the work.
    let s = scene(
        json!({}),
        json!([spot("side", [0.0, 2.9, 2.5], [2.0, 1.5, 4.0], 24.0, 40.0)]),
        json!({}),
    );
    let w = warnings_of(&s);
    assert!(w.contains("'side'") && w.contains("meets 'wall +x'"), "{w}");
    // A wide flood that reaches the work though its axis does not: no warning.
    let s = scene(
        json!({}),
        json!([spot("flood", [0.0, 2.9, 1.5], [0.0, 0.0, 1.8], 60.0, 110.0)]),
        json!({}),
    );
    assert!(s.warnings.is_empty(), "{}", warnings_of(&s));
    // A downlight for the floor is not a mistake, nor one recessed just above the ceiling.
    for y in [2.9, 3.03] {
        let s = scene(
            json!({}),
            json!([spot("down", [0.0, y, 2.5], [0.0, 0.0, 2.5], 24.0, 40.0)]),
            json!({}),
        );
        assert!(s.warnings.is_empty(), "{y}: {}", warnings_of(&s));
    }
    // A work lying face up on a table is not "off its wall".
    let table =
        json!({"center": [0.0, 0.9, 2.5], "normal": [0.0, 1.0, 0.0], "up": [0.0, 0.0, -1.0]});
    let s = scene(
        table,
        json!([spot("over", [0.0, 2.9, 2.5], [0.0, 0.9, 2.5], 24.0, 40.0)]),
        json!({}),
    );
    assert!(s.warnings.is_empty(), "{}", warnings_of(&s));
    // Without a room (a glTF import), lights elsewhere in the building are not mistakes.
    let doc = json!({"name": "bare", "artwork": {"center": [0.0, 1.5, 0.0], "normal": [0.0, 0.0, 1.0],
        "up": [0.0, 1.0, 0.0], "width_m": 1.2, "height_m": 0.9, "conservation": "low",
        "display_hours_per_year": 2500.0},
        "fixtures": [spot("elsewhere", [0.0, 2.5, -4.0], [0.0, 0.0, -4.0], 24.0, 40.0),
                     spot("away", [0.0, 2.5, 3.0], [5.0, 2.5, 3.0], 24.0, 40.0)]});
    let s = Scene::from_document(
        &common::scenes_dir().join("t.scene.json"),
        serde_json::from_value(doc).unwrap(),
    )
    .unwrap();
    assert!(s.warnings.is_empty(), "{}", warnings_of(&s));
    // The artwork floating 1 m off its wall; on it, or 5 cm off (a frame), none.
    let s = scene(json!({"center": [0.0, 1.5, 1.0]}), json!([good]), json!({}));
    let w = warnings_of(&s);
    assert!(w.contains("1.00 m in front of its wall 'wall -z'") && w.contains("mid-air"), "{w}");
    let s = scene(json!({"center": [0.0, 1.5, 0.05]}), json!([good]), json!({}));
    assert!(s.warnings.is_empty(), "{}", warnings_of(&s));
    // Facing a way no wall faces.
    let s = scene(json!({"normal": [1.0, 0.0, 1.0]}), json!([good]), json!({}));
    assert!(warnings_of(&s).contains("on no wall"), "{}", warnings_of(&s));
    // The 402 × 395 px icon stretched onto 1.2 × 0.9 m; on 0.8 × 0.79 m, none.
    let icon = json!({"rti": "artworks/gilded-icon.ptm"});
    let s = scene(icon.clone(), json!([good]), json!({}));
    let w = warnings_of(&s);
    assert!(w.contains("402 × 395 px") && w.contains("stretched 31 % wider"), "{w}");
    let mut fits = icon.clone();
    fits["width_m"] = json!(0.8);
    fits["height_m"] = json!(0.79);
    let s = scene(fits, json!([good]), json!({}));
    assert!(s.warnings.is_empty(), "{}", warnings_of(&s));
    // `vitrine lux` prints them, one line each.
    let (code, out, _) = common::run_vitrine(&[
        "lux",
        common::scenes_dir().join("d-mixed-room.scene.json").to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert!(!out.contains("warning:"), "the bundled scenes hold no mistakes: {out}");
}

#[test]
fn uv_and_colour_rendering_are_checked_against_the_limits() {
    let with = |uv: Option<f64>, ra: Option<f64>, artwork: Value| {
        let mut f = spot("s", [0.0, 2.9, 1.5], [0.0, 1.5, 0.0], 24.0, 40.0);
        if let Some(uv) = uv {
            f["uv_uw_per_lm"] = json!(uv);
        }
        if let Some(ra) = ra {
            f["cri_ra"] = json!(ra);
            f["cri_r9"] = json!(50.0);
        }
        // A dim spot on a low-responsivity work: within its lux and annual limits, so
        // that only UV can fail `passes`.
        f["light"]["track"]["photometry"]["beam"]["peak_cd"] = json!(100.0);
        let mut art = json!({"conservation": "low"});
        for (k, v) in artwork.as_object().unwrap() {
            art[k] = v.clone();
        }
        lux_report(&scene(art, json!([f]), json!({})), None, 5, 3)
    };
    let r = with(Some(10.0), Some(95.0), json!({}));
    assert!(r.uv_passes && r.cri_passes && r.passes && r.flags.is_empty(), "{:?}", r.flags);
    assert_eq!((r.uv_limit_uw_per_lm, r.cri_floor_ra), (75.0, 90.0));
    assert_eq!(r.per_fixture[0].cri_r9, Some(50.0));
    let r = with(Some(120.0), Some(95.0), json!({}));
    assert!(
        !r.uv_passes && !r.passes && r.flags[0].contains("UV 120 µW/lm, above the 75"),
        "{:?}",
        r.flags
    );
    assert!((r.uv_mix_uw_per_lm.unwrap() - 120.0).abs() < 1e-9);
    let r = with(Some(120.0), Some(95.0), json!({"uv_limit_uw_per_lm": 150.0}));
    assert!(r.uv_passes && r.passes);
    // An irresponsive work has no limit from light: UV is flagged but does not fail it.
    let r = with(Some(120.0), Some(95.0), json!({"conservation": "none"}));
    assert!(!r.uv_passes && r.passes && !r.flags.is_empty());
    // The light on the work is the mix: a weak 120 µW/lm lamp beside a strong 1 µW/lm one
    // is flagged, and the mix at the brightest point passes.
    let mut weak = spot("weak", [0.5, 2.9, 1.5], [0.3, 1.5, 0.0], 24.0, 40.0);
    weak["uv_uw_per_lm"] = json!(120.0);
    weak["light"]["track"]["photometry"]["beam"]["peak_cd"] = json!(20.0);
    let mut strong = spot("strong", [0.0, 2.9, 1.5], [0.0, 1.5, 0.0], 24.0, 40.0);
    strong["uv_uw_per_lm"] = json!(1.0);
    strong["light"]["track"]["photometry"]["beam"]["peak_cd"] = json!(100.0);
    let r = lux_report(
        &scene(json!({"conservation": "low"}), json!([weak, strong]), json!({})),
        None,
        5,
        3,
    );
    let (e_weak, e_strong) = (r.per_fixture[0].max_point_lux, r.per_fixture[1].max_point_lux);
    let mix = (120.0 * e_weak + e_strong) / (e_weak + e_strong);
    assert!((r.uv_mix_uw_per_lm.unwrap() - mix).abs() < 1e-9 && mix < 75.0, "{mix}");
    assert!(
        r.uv_passes && r.passes && r.flags.iter().any(|f| f.starts_with("weak: UV 120")),
        "{:?}",
        r.flags
    );
    let r = with(Some(10.0), Some(80.0), json!({}));
    assert!(
        r.uv_passes
            && !r.cri_passes
            && r.passes
            && r.flags[0].contains("Ra 80, below the floor of 90")
    );
    let r = with(Some(10.0), Some(80.0), json!({"cri_floor_ra": 80.0}));
    assert!(r.cri_passes);
    // Unknown figures are said so and fail nothing.
    let r = with(None, None, json!({}));
    assert!(r.uv_passes && r.cri_passes && r.per_fixture[0].uv_uw_per_lm.is_none());
    assert!(r.to_string().contains("UV not stated, Ra not stated"));

    // From the library type, and from an IES file's keywords.
    let lib = Scene::load(&common::scenes_dir().join("a-small-gallery.scene.json")).unwrap();
    let library =
        vitrine::scene::model::load_library(&common::scenes_dir().join("fixtures.json")).unwrap();
    let entry = library.fixtures.iter().find(|e| e.id == "track-spot-24").unwrap();
    assert!(entry.cri_ra.is_some() && entry.uv_uw_per_lm.is_some());
    let mut doc = lib.document.clone();
    let mut f: Value = serde_json::to_value(&doc.fixtures[0]).unwrap();
    f["light"]["track"]["photometry"] = json!({"library": "track-spot-24"});
    for k in ["uv_uw_per_lm", "cri_ra", "cri_r9"] {
        f.as_object_mut().unwrap().remove(k);
    }
    doc.fixtures[0] = serde_json::from_value(f).unwrap();
    let s = Scene::from_document(&lib.path, doc).unwrap();
    assert_eq!(s.fixtures[0].quality.cri_ra, entry.cri_ra);
    assert_eq!(s.fixtures[0].quality.uv_uw_per_lm, entry.uv_uw_per_lm);

    let dir = tempfile::tempdir().unwrap();
    let ies = std::fs::read(common::scenes_dir().join("ies/erco-lightcast-downlight.ies")).unwrap();
    let ies = String::from_utf8_lossy(&ies).replacen(
        "[MANUFAC]",
        "[_CRI] 83\n[_R9] -5\n[_UV] 160 uW/lm\n[MANUFAC]",
        1,
    );
    std::fs::write(dir.path().join("d.ies"), ies).unwrap();
    let doc: SceneFile = serde_json::from_value(json!({
        "name": "ies", "artwork": {"center": [0.0, 1.5, 0.0], "normal": [0.0, 0.0, 1.0],
        "up": [0.0, 1.0, 0.0], "width_m": 1.0, "height_m": 1.0, "conservation": "low",
        "display_hours_per_year": 2500.0},
        "fixtures": [{"id": "d", "name": "d", "light": {"track": {"position": [0.0, 2.9, 1.5],
        "aim": {"point": [0.0, 1.5, 0.0]}, "aperture_diameter_m": 0.1,
        "photometry": {"ies": "d.ies"}}}}]}))
    .unwrap();
    let s = Scene::from_document(&dir.path().join("s.scene.json"), doc).unwrap();
    let q = s.fixtures[0].quality;
    assert_eq!((q.cri_ra, q.cri_r9, q.uv_uw_per_lm), (Some(83.0), Some(-5.0), Some(160.0)));
    let r = lux_report(&s, None, 5, 3);
    assert!(!r.uv_passes && !r.cri_passes && r.flags.len() == 2, "{:?}", r.flags);
}

/// An overcast roof light lit for every hour of the year at Florence, and for 2 500 hours
/// around noon: the annual exposure against an independent sum over the year's hours
/// (10-minute steps; solar noon found here as the highest sun of the day).
#[test]
fn daylight_annual_exposure_is_the_sum_over_the_years_hours() {
    let (lat, lon) = (43.77, 11.25);
    let roof = json!({"id": "roof", "name": "roof", "light": {"skylight": {
        "center": [0.0, 3.0, 2.0], "normal": [0.0, -1.0, 0.0], "up": [0.0, 0.0, 1.0],
        "width_m": 1.5, "height_m": 1.5, "transmittance": 0.5,
        "sky": {"model": "cie_overcast", "level": {"horizontal_lux": 10000.0}}}}});
    let site = json!({"site": {"latitude_deg": lat, "longitude_deg": lon}});
    let year_start = 1_767_225_600_000i64; // 2026-01-01T00:00Z
    let altitude = |ms: i64| sun::pos(ms, lat, lon).altitude;
    let level = |alt: f64| if alt > 0.0 { 300.0 + 21_000.0 * alt.sin() } else { 0.0 };
    // The design level stands at the equinox noon's altitude, 90° − latitude.
    let design = level((90.0f64 - lat).to_radians());
    for hours in [8760.0, 2500.0] {
        let s = scene(json!({"display_hours_per_year": hours}), json!([roof]), site.clone());
        let r = lux_report(&s, None, 5, 3);
        assert_eq!(r.annual.daylight, "year");
        let e_design = r.max_lux; // all of it daylight
        let step_min = 10;
        let mut sum = 0.0;
        for day in 0..365i64 {
            let day_ms = year_start + day * 86_400_000;
            let window = if hours >= 8760.0 {
                (0.0, 24.0)
            } else {
                // The day's highest sun, to the minute.
                let noon = (0..1440)
                    .max_by(|&a, &b| {
                        altitude(day_ms + a * 60_000).total_cmp(&altitude(day_ms + b * 60_000))
                    })
                    .unwrap() as f64
                    / 60.0;
                let half = hours / 365.0 / 2.0;
                (noon - half, noon + half)
            };
            let n = ((window.1 - window.0) * 60.0 / step_min as f64).round() as i64;
            let dt = (window.1 - window.0) / n as f64;
            for k in 0..n {
                let h = window.0 + (k as f64 + 0.5) * dt;
                let ms = day_ms + (h * 3_600_000.0) as i64;
                sum += e_design * level(altitude(ms)) / design * dt;
            }
        }
        let got = r.annual.daylight_lux_hours;
        eprintln!(
            "{hours} h: {got:.0} lx·h against {sum:.0} summed here ({:+.3} %)",
            100.0 * (got / sum - 1.0)
        );
        assert!((got - sum).abs() < 0.01 * sum, "{hours} h: {got} against {sum}");
        assert_eq!(r.annual.electric_lux_hours, 0.0);
        assert_eq!(r.annual_lux_hours, got);
        // Not the design sky for every hour: that would be e × hours.
        assert!((got - e_design * hours).abs() > 0.05 * got);
        // Without a site, the design level for every hour, and the report says so.
        let plain = lux_report(
            &scene(json!({"display_hours_per_year": hours}), json!([roof]), json!({})),
            None,
            5,
            3,
        );
        assert_eq!(plain.annual.daylight, "design_level");
        assert!((plain.annual_lux_hours - e_design * hours).abs() < 1e-6 * plain.annual_lux_hours);
        assert!(plain.annual.method.contains("no site"));
    }
}

/// A clear sky with the sun at the site, and electric light beside it: the parts add, the
/// sun's year differs from its design hour, and the board's sidecar carries the method.
#[test]
fn clear_sky_and_electric_light_add_in_the_annual_exposure() {
    let sun = json!({"position": {"latitude_deg": 43.77, "longitude_deg": 11.25,
        "datetime_utc": "2026-06-21T09:30:00Z"}, "normal_illuminance_lux": 80000.0});
    let roof = json!({"id": "roof", "name": "roof", "light": {"skylight": {
        "center": [0.0, 3.0, 2.0], "normal": [0.0, -1.0, 0.0], "up": [0.0, 0.0, 1.0],
        "width_m": 1.5, "height_m": 1.5, "transmittance": 0.05,
        "sky": {"model": "cie_clear", "level": {"horizontal_lux": 15000.0}, "sun": sun}}}});
    let lamp = spot("lamp", [0.0, 2.9, 1.5], [0.0, 1.5, 0.0], 24.0, 40.0);
    let both = scene(json!({}), json!([roof, lamp]), json!({}));
    assert!(both.site.is_some(), "the sun's position gives the site");
    let r = lux_report(&both, None, 5, 3);
    assert_eq!(r.annual.daylight, "year");
    let lamp_at_max = r.per_fixture[1].max_point_lux;
    assert!((r.annual.electric_lux_hours - lamp_at_max * 2500.0).abs() < 1e-6 * r.annual_lux_hours);
    assert!(r.annual.daylight_lux_hours > 0.0);
    assert!(
        (r.annual_lux_hours - r.annual.electric_lux_hours - r.annual.daylight_lux_hours).abs()
            < 1e-6
    );
    let sum: f64 = r.per_fixture.iter().map(|f| f.max_point_lux).sum();
    assert!((sum - r.max_lux).abs() < 1e-9 * r.max_lux);
}

/// Figures said with their units: `preset --set ID=50%` is a dimming of 0.5, and
/// `relight` states the centre's illuminance in lux against the capture's.
#[test]
fn messages_and_settings_in_units() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.scene.json");
    let mut doc: Value = serde_json::from_slice(
        &std::fs::read(common::scenes_dir().join("c-skylit-room.scene.json")).unwrap(),
    )
    .unwrap();
    doc["artwork"]["rti"] = json!(null);
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let p = path.to_str().unwrap();
    let (code, _, err) = common::run_vitrine(&["preset", p, "half", "--set", "sky-overcast=50%"]);
    assert_eq!(code, 0, "{err}");
    let s = Scene::load(&path).unwrap();
    let preset = s.document.presets.iter().find(|p| p.name == "half").unwrap();
    assert_eq!(preset.fixtures["sky-overcast"].dimming, Some(0.5));
    let (code, _, err) = common::run_vitrine(&["preset", p, "bad", "--set", "sky-overcast=half"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("0..100 %"), "{err}");

    let out = dir.path().join("r.png");
    let (code, _, err) = common::run_vitrine(&[
        "relight",
        common::scenes_dir().join("artworks/gilded-icon.ptm").to_str().unwrap(),
        "--scene",
        common::scenes_dir().join("a-small-gallery.scene.json").to_str().unwrap(),
        "--map-height",
        "32",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("the artwork's centre gets")
            && err.contains(" lx, against 1 lx of the capture's light (assumed"),
        "{err}"
    );
}

/// A board of a scene with a mistake and unstated UV: `BOARD.json` carries the warning,
/// each panel's true extremes and where they are, the annual exposure's method and the UV
/// and colour findings, as `vitrine lux` gives them.
#[test]
fn boards_carry_the_warnings_extremes_and_methods() {
    let dir = tempfile::tempdir().unwrap();
    let library = "fixtures.json";
    std::fs::copy(common::scenes_dir().join(library), dir.path().join(library)).unwrap();
    std::fs::create_dir(dir.path().join("artworks")).unwrap();
    for f in ["gilded-icon.ptm", "gilded-icon.ptm.json"] {
        std::fs::copy(
            common::scenes_dir().join("artworks").join(f),
            dir.path().join("artworks").join(f),
        )
        .unwrap();
    }
    let mut doc: Value = serde_json::from_slice(
        &std::fs::read(common::scenes_dir().join("a-small-gallery.scene.json")).unwrap(),
    )
    .unwrap();
    // The narrow accent hung 0.5 m above the ceiling.
    let narrow = doc["fixtures"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|f| f["id"] == "spot-narrow")
        .unwrap();
    narrow["light"]["track"]["position"][1] = json!(3.5);
    narrow["on"] = json!(true);
    narrow["dimming"] = json!(0.2);
    let path = dir.path().join("s.scene.json");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let out = dir.path().join("b.png");
    let (code, _, err) = common::run_vitrine(&[
        "board",
        path.to_str().unwrap(),
        "--presets",
        "full",
        "--map-height",
        "32",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let board: Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("b.json")).unwrap()).unwrap();
    let warnings = board["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].as_str().unwrap().contains("'spot-narrow'")
            && warnings[0].as_str().unwrap().contains("above the ceiling")
    );
    let s = Scene::load(&path).unwrap().with_preset("full").unwrap();
    let lux = lux_report(&s, Some("full"), DEFAULT_GRID.0, DEFAULT_GRID.1);
    let panel = &board["panels"][0];
    assert_eq!(panel["max_lux"], json!(lux.max_lux));
    assert_eq!(panel["max_at"]["world_m"], json!(lux.max_at.world_m));
    assert_eq!(panel["annual"]["method"], json!(lux.annual.method));
    assert_eq!(panel["uniformity_grid"], json!(lux.uniformity_grid));
    assert_eq!(panel["uv_passes"], json!(true));
}
