//! Preview boards: the panels are the presets asked for, each panel's figures are what
//! `vitrine lux` says for its preset, panels differ where their presets do (and the
//! brightness of each relit artwork follows its lux at the common exposure), the PDF is
//! one A3 page with its text searchable, bad requests are one-line errors.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::path::Path;

use common::{expect_error, expect_usage_error, run_vitrine};
use serde_json::Value;
use vitrine::board::{self, BoardOptions};
use vitrine::relight::{frame::ArtworkFrame, Method, Options};
use vitrine::scene::Scene;
use vitrine::{DEFAULT_SCENE, SAMPLE_ARTWORK};

/// A page where the A3 size is not the point: a tenth of its pixels, the same aspect.
const SMALL_PAGE: &str = "1600x1131";

fn sidecar(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// Mean Rec. 709 luma (of the sRGB bytes) and the pixels of `rect` of an RGB image.
fn crop(img: &image::RgbImage, rect: &Value) -> (f64, Vec<u8>) {
    let r: Vec<u32> = rect.as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as u32).collect();
    let mut px = Vec::new();
    let mut sum = 0.0;
    for y in r[1]..r[1] + r[3] {
        for x in r[0]..r[0] + r[2] {
            let p = img.get_pixel(x, y).0;
            sum += 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
            px.extend_from_slice(&p);
        }
    }
    (sum / (r[2] * r[3]) as f64, px)
}

#[test]
fn a_board_of_every_preset_has_lux_figures_and_differs_where_presets_do() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("board.png");
    let (code, _, err) = run_vitrine(&[
        "board",
        DEFAULT_SCENE,
        "--all",
        "--map-height",
        "64",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let scene = Scene::load(Path::new(DEFAULT_SCENE)).unwrap();
    let presets: Vec<String> = scene.document.presets.iter().map(|p| p.name.clone()).collect();
    assert!(presets.len() >= 4, "the default scene has its four presets");

    let json = sidecar(&dir.path().join("board.json"));
    let panels = json["panels"].as_array().unwrap();
    assert_eq!(panels.len(), presets.len());
    let img = image::open(&out).unwrap().to_rgb8();
    assert!(img.width() >= 2400, "{} px wide", img.width());
    assert_eq!((img.width(), img.height()), (4961, 3508), "A3 landscape at 300 dpi");
    let exposure = json["exposure_lux"].as_f64().unwrap();

    let mut looks = Vec::new();
    for (panel, name) in panels.iter().zip(&presets) {
        assert_eq!(panel["preset"].as_str(), Some(name.as_str()));
        let (code, lux, err) = run_vitrine(&["lux", DEFAULT_SCENE, "--preset", name, "--json"]);
        assert_eq!(code, 0, "{err}");
        let lux: Value = serde_json::from_str(&lux).unwrap();
        for (ours, theirs) in [
            ("center_lux", "center_lux"),
            ("min_lux", "min_lux"),
            ("max_lux", "max_lux"),
            ("mean_lux", "mean_lux"),
            ("uniformity", "uniformity_min_mean"),
            ("uniformity_min_max", "uniformity_min_max"),
            ("annual_lux_hours", "annual_lux_hours"),
            ("annual_limit_lux_hours", "annual_limit_lux_hours"),
            ("passes", "passes"),
        ] {
            assert_eq!(panel[ours], lux[theirs], "{name}: {ours}");
        }
        // One common exposure on every panel.
        assert_eq!(panel["exposure_lux"].as_f64(), Some(exposure));
        let e = &panel["method_error"];
        assert!(
            e["de95"].as_f64().unwrap() < 3.0 && e["rel_rmse"].as_f64().unwrap() < 0.1,
            "{name}: {e}"
        );
        let (mean, px) = crop(&img, &panel["image_rect"]);
        looks.push((name.clone(), panel["center_lux"].as_f64().unwrap(), mean, px));
    }
    // Panels differ where presets differ, and at one exposure the brighter preset looks
    // brighter: the order of mean luma is the order of centre lux.
    for (i, a) in looks.iter().enumerate() {
        for b in &looks[i + 1..] {
            let differing = a.3.iter().zip(&b.3).filter(|(x, y)| x.abs_diff(**y) > 8).count();
            assert!(
                differing > a.3.len() / 20,
                "{} and {} look alike ({differing} bytes differ)",
                a.0,
                b.0
            );
            if (a.1 / b.1).ln().abs() > 0.3 {
                assert_eq!(
                    a.1 > b.1,
                    a.2 > b.2,
                    "{} ({:.0} lx, luma {:.1}) vs {} ({:.0} lx, luma {:.1})",
                    a.0,
                    a.1,
                    a.2,
                    b.0,
                    b.1,
                    b.2
                );
            }
        }
    }
    // The verdict the lux figures give is the board's.
    for p in panels {
        let over = p["verdict"] == "over";
        assert_eq!(over, !p["passes"].as_bool().unwrap());
    }
}

#[test]
fn presets_can_be_chosen_and_exposed_as_asked() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("two.png");
    let o = out.to_str().unwrap();
    let (code, _, err) = run_vitrine(&[
        "board",
        DEFAULT_SCENE,
        "--presets",
        "left only,full",
        "--exposure-lux",
        "100",
        "--map-height",
        "32",
        "--page",
        SMALL_PAGE,
        "-o",
        o,
    ]);
    assert_eq!(code, 0, "{err}");
    let json = sidecar(&dir.path().join("two.json"));
    let names: Vec<&str> =
        json["panels"].as_array().unwrap().iter().map(|p| p["preset"].as_str().unwrap()).collect();
    assert_eq!(names, ["left only", "full"], "in the order asked");
    assert_eq!(json["exposure_lux"].as_f64(), Some(100.0));

    let (code, _, err) = run_vitrine(&[
        "board",
        DEFAULT_SCENE,
        "--presets",
        "left only,full",
        "--own-exposure",
        "--map-height",
        "32",
        "--page",
        SMALL_PAGE,
        "-o",
        o,
    ]);
    assert_eq!(code, 0, "{err}");
    let json = sidecar(&dir.path().join("two.json"));
    assert!(json["exposure_lux"].is_null());
    let e: Vec<f64> = json["panels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["exposure_lux"].as_f64().unwrap())
        .collect();
    assert!(e[1] > 10.0 * e[0], "each panel at its own centre: {e:?}");
}

#[test]
fn a_pdf_board_is_one_a3_page_with_searchable_text() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("board.pdf");
    let (code, _, err) = run_vitrine(&[
        "board",
        DEFAULT_SCENE,
        "--presets",
        "full,accent",
        "--map-height",
        "32",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let pdf = std::fs::read(&out).unwrap();
    assert!(pdf.starts_with(b"%PDF-"));
    assert!(pdf.trim_ascii_end().ends_with(b"%%EOF"));
    let text = String::from_utf8_lossy(&pdf);
    assert_eq!(
        text.matches("/Type /Page\n").count() + text.matches("/Type /Page ").count(),
        1,
        "one page"
    );
    // 4961 × 3508 px at 300 dpi in points: A3 landscape (420 × 297 mm).
    let mb = text.split("/MediaBox [").nth(1).unwrap();
    let v: Vec<f64> =
        mb.split(']').next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
    assert!(
        (v[2] - 420.0 / 25.4 * 72.0).abs() < 1.0 && (v[3] - 297.0 / 25.4 * 72.0).abs() < 1.0,
        "{v:?}"
    );
    assert!(text.contains("/Width 4961") && text.contains("/Height 3508"));
    for needle in ["(full)", "(accent)", "(Centre)", "(Method error)", "/Helvetica", "/Title"] {
        assert!(text.contains(needle), "{needle} not in the PDF");
    }
    assert_eq!(sidecar(&dir.path().join("board.json"))["panels"].as_array().unwrap().len(), 2);
}

#[test]
fn bad_board_requests_are_one_line_errors_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("b.png");
    let p = png.to_str().unwrap();
    expect_error(
        &["board", DEFAULT_SCENE, "--presets", "full,dusk", "-o", p],
        &["a-small-gallery.scene.json", "\"dusk\"", "no such preset"],
    );
    expect_error(&["board", DEFAULT_SCENE, "--all", "-o", "b.jpg"], &["b.jpg", ".png or .pdf"]);
    expect_usage_error(
        &["board", DEFAULT_SCENE, "--all", "--exposure-lux", "-3", "-o", p],
        "--exposure-lux",
    );
    expect_usage_error(&["board", DEFAULT_SCENE, "--all", "--columns", "0", "-o", p], "--columns");
    expect_usage_error(&["board", DEFAULT_SCENE, "--all", "--page", "800x600", "-o", p], "--page");
    expect_error(
        &["board", DEFAULT_SCENE, "--all", "--artwork", "missing.ptm", "-o", p],
        &["missing.ptm"],
    );
    expect_error(&["board", "missing.scene.json", "--all", "-o", p], &["missing.scene.json"]);
    expect_usage_error(&["board", DEFAULT_SCENE, "-o", p], "required arguments");
    expect_usage_error(
        &["board", DEFAULT_SCENE, "--all", "--presets", "full", "-o", p],
        "--presets",
    );
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none(), "nothing written");
}

#[test]
fn every_line_of_a_board_has_its_glyphs_and_prints_at_least_8_pt() {
    let scene = Scene::load(Path::new(DEFAULT_SCENE)).unwrap();
    let art = vitrine::rti::RtiFile::load(Path::new(SAMPLE_ARTWORK)).unwrap();
    let presets = board::resolve_presets(&scene, &[], true).unwrap();
    let opts = BoardOptions {
        presets,
        lighting: vitrine::relight::pipeline::Overrides {
            map_height: Some(32),
            ..Default::default()
        },
        date: "2026-12-12 20:00 UTC".into(),
        ..Default::default()
    };
    let steps = std::sync::Mutex::new(Vec::new());
    let b = board::build(&scene, &art, "gilded-icon.ptm", &opts, &|done, total, _| {
        steps.lock().unwrap().push((done, total));
    })
    .unwrap();
    let steps = steps.into_inner().unwrap();
    assert!(steps.windows(2).all(|w| w[1].0 == w[0].0 + 1), "progress counts up one by one");
    assert_eq!(steps.last().map(|s| s.0), steps.last().map(|s| s.1), "and ends at its total");
    let sheet = board::draw::render(&b).unwrap();
    let font = board::text::Type::new().unwrap();
    let all: String = sheet.spans.iter().map(|s| s.text.as_str()).collect();
    assert!(font.missing(&all).is_empty(), "no glyph for {:?}", font.missing(&all));
    let smallest = sheet.spans.iter().map(|s| s.size).fold(f64::INFINITY, f64::min);
    assert!(smallest * 72.0 / board::DPI >= 7.5, "smallest text {smallest} px");
    // The figures printed are the lux report's.
    for p in &b.panels {
        let centre = format!("{:.1} lx direct", p.lux.center_lux);
        let centre_big = format!("{:.0} lx direct", p.lux.center_lux);
        assert!(
            all.contains(&centre) || all.contains(&centre_big),
            "{}: {centre} not printed",
            p.label()
        );
        assert!(all.contains(&p.label()));
    }
    assert!(
        all.contains("2026-12-12 20:00 UTC")
            && all.contains("gilded-icon.ptm")
            && all.contains("per-light")
            && all.contains("ΔE95 ≤ 0.75")
    );
}

#[test]
fn the_method_error_is_zero_for_reference_and_falls_with_more_lights() {
    // Broad light (an overcast roof light), where one light cannot stand for the sky.
    let path = common::scenes_dir().join("c-skylit-room.scene.json");
    let scene = Scene::load(&path).unwrap().with_preset("overcast").unwrap();
    let art = vitrine::rti::RtiFile::load(Path::new(SAMPLE_ARTWORK)).unwrap();
    let map = vitrine::envmap::rasterise(
        &scene,
        &vitrine::envmap::RasterOptions { height: 32, ..Default::default() },
    )
    .0;
    let frame = ArtworkFrame::of(&scene.artwork);
    let err = |method: Method, count: usize| {
        let mut o = Options::new(method, art.sidecar.encoding, 1.0);
        o.count = count;
        vitrine::report::method_error(&art.rti, &map, &frame, &o, 16).unwrap()
    };
    let exact = err(Method::Reference, 0);
    assert_eq!((exact.rel_rmse, exact.de95), (0.0, 0.0));
    let moments = err(Method::Moments, 0);
    let (few, many) = (err(Method::Lights, 1), err(Method::Lights, 512));
    // The sums decode their total from sRGB where `reference` decodes each light: a few
    // per cent under broad light for this sRGB artwork (the report's finding).
    assert!(moments.rel_rmse < 0.1 && moments.rel_rmse < few.rel_rmse, "{moments:?}");
    assert!(few.rel_rmse > many.rel_rmse, "1 light {:?} vs 512 {:?}", few.rel_rmse, many.rel_rmse);
}

#[test]
fn power_totals_the_dimmed_electric_fixtures_and_no_daylight() {
    let gallery = Scene::load(Path::new(DEFAULT_SCENE)).unwrap();
    // "full": the two 12 W spots at full output, the narrow spot off.
    assert_eq!(gallery.with_preset("full").unwrap().power_w(), (24.0, true));
    // "conservation": both spots dimmed to 4.4 %.
    let (w, known) = gallery.with_preset("conservation").unwrap().power_w();
    assert!((w - 2.0 * 12.0 * 0.044).abs() < 1e-12 && known);
    // A roof light draws no electricity and states none: still a known total.
    let skylit = Scene::load(&common::scenes_dir().join("c-skylit-room.scene.json")).unwrap();
    let overcast = skylit.with_preset("overcast").unwrap();
    assert_eq!(overcast.power_w(), (0.0, true));
    assert!(overcast.fixtures_on() >= 1);
}

#[test]
fn a_real_hsh_fit_boards_by_per_light_and_refuses_moments() {
    let Some(hsh) = common::shared_data("rti/relight_cli_fits/full72_hsh9.rti") else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("hsh.png");
    let (h, o) = (hsh.to_str().unwrap(), out.to_str().unwrap());
    let (code, _, err) = run_vitrine(&[
        "board",
        DEFAULT_SCENE,
        "--artwork",
        h,
        "--presets",
        "full,left only",
        "--map-height",
        "32",
        "--page",
        SMALL_PAGE,
        "-o",
        o,
    ]);
    assert_eq!(code, 0, "{err}");
    let json = sidecar(&dir.path().join("hsh.json"));
    // The default method, per-light with its count chosen, takes HSH files too.
    assert_eq!(json["method"], "per-light");
    assert_eq!(json["artwork"], "full72_hsh9.rti");
    let img = image::open(&out).unwrap().to_rgb8();
    let panels = json["panels"].as_array().unwrap();
    let (dim, _) = crop(&img, &panels[1]["image_rect"]);
    let (bright, _) = crop(&img, &panels[0]["image_rect"]);
    assert!(bright > dim + 20.0, "full ({bright:.0}) brighter than left only ({dim:.0})");
    for p in panels {
        let e = p["method_error"]["de95"].as_f64().unwrap();
        assert!(e.is_finite() && e < 1.0, "{e}: the default method is invisible");
    }
    expect_error(
        &["board", DEFAULT_SCENE, "--artwork", h, "--all", "--method", "moments", "-o", o],
        &["moments", "HSH", "hsh-direct"],
    );
}

/// The luminaire schedule of every bundled scene's board, row by row against the scene
/// file read here (positions, aims, the room's floor, the fixture library, each preset's
/// overrides applied by hand), and drawn on the sheet below the panels.
#[test]
fn boards_of_the_bundled_scenes_carry_the_luminaire_schedule() {
    use glam::DVec3;
    let dir = common::scenes_dir();
    let library: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fixtures.json")).unwrap()).unwrap();
    let entry = |id: &str| -> Value {
        library["fixtures"].as_array().unwrap().iter().find(|e| e["id"] == id).unwrap().clone()
    };
    let v3 = |v: &Value| {
        DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap())
    };
    let close = |a: Option<f64>, b: Option<f64>, what: &str| match (a, b) {
        (Some(a), Some(b)) => {
            assert!((a - b).abs() < 1e-4 * b.abs().max(1.0), "{what}: {a} vs {b}")
        }
        (a, b) => assert_eq!(a, b, "{what}"),
    };
    let art = vitrine::rti::RtiFile::load(Path::new(SAMPLE_ARTWORK)).unwrap();
    for name in
        ["a-small-gallery", "b-wall-washers", "c-skylit-room", "d-mixed-room", "e-wall-of-three"]
    {
        let path = dir.join(format!("{name}.scene.json"));
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let scene = Scene::load(&path).unwrap();
        let presets = board::resolve_presets(&scene, &[], true).unwrap();
        let opts = BoardOptions {
            presets: presets.clone(),
            lighting: vitrine::relight::pipeline::Overrides {
                map_height: Some(16),
                method: Some(Method::Moments),
                ..Default::default()
            },
            page: (1600, 1131),
            date: "2026-12-22 08:00 UTC".into(),
            ..Default::default()
        };
        let b = board::build(&scene, &art, "gilded-icon.ptm", &opts, &|_, _, _| {}).unwrap();
        let fixtures = doc["fixtures"].as_array().unwrap();
        assert_eq!(b.schedule.len(), fixtures.len(), "{name}");
        let floor = doc["room"]["box"]["min"][1].as_f64().unwrap_or(0.0);
        // The work the board shows: the single one, or the first of several.
        let work = doc.get("artwork").unwrap_or(&doc["artworks"][0]);
        let centre = v3(&work["center"]);
        let angle = |a: DVec3, b: DVec3| {
            a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos().to_degrees()
        };
        for (row, f) in b.schedule.iter().zip(fixtures) {
            let what = format!("{name}: {}", row.id);
            assert_eq!(row.id, f["id"].as_str().unwrap(), "{what}");
            assert_eq!(row.power_w, f["power_w"].as_f64(), "{what}");
            assert_eq!(row.cct_k, f["color"]["cct_k"].as_f64(), "{what}");
            if let Some(t) = f["light"].get("track") {
                assert_eq!(row.kind, "track light");
                let p = v3(&t["position"]);
                let aim = match t["aim"].get("point") {
                    Some(q) => v3(q) - p,
                    None => v3(&t["aim"]["direction"]),
                };
                close(row.mounting_height_m, Some(p.y - floor), &format!("{what} height"));
                close(row.tilt_deg, Some(angle(aim, DVec3::NEG_Y)), &format!("{what} tilt"));
                close(
                    row.angle_to_artwork_deg,
                    Some(angle(centre - p, DVec3::NEG_Y)),
                    &format!("{what} sightline"),
                );
                close(row.off_centre_deg, Some(angle(aim, centre - p)), &format!("{what} off aim"));
                let lib = t["photometry"]["library"].as_str().map(entry);
                let ph =
                    lib.as_ref().map_or(&t["photometry"], |e| &e["light"]["track"]["photometry"]);
                if let Some(beam) = ph.get("beam") {
                    close(
                        row.beam_angle_deg,
                        beam["beam_angle_deg"].as_f64(),
                        &format!("{what} beam"),
                    );
                    close(
                        row.field_angle_deg,
                        beam["field_angle_deg"].as_f64(),
                        &format!("{what} field"),
                    );
                } else {
                    let ies = dir.join(ph["ies"].as_str().unwrap());
                    let text = String::from_utf8_lossy(&std::fs::read(ies).unwrap()).into_owned();
                    let s = vitrine::scene::ies::Ies::parse(&text).unwrap().summary();
                    close(row.beam_angle_deg, s.beam_angle_deg, &format!("{what} beam"));
                    close(row.field_angle_deg, s.field_angle_deg, &format!("{what} field"));
                }
                if let Some(e) = &lib {
                    assert_eq!(row.photometry, format!("library {}", e["id"].as_str().unwrap()));
                    assert_eq!(row.cri_ra, e["cri_ra"].as_f64().or(f["cri_ra"].as_f64()), "{what}");
                }
            } else {
                assert!(
                    row.beam_angle_deg.is_none() && row.angle_to_artwork_deg.is_none(),
                    "{what}"
                );
            }
            // Each preset's state: the fixture as saved, overridden by what the preset says.
            assert_eq!(row.dimming.len(), presets.len());
            for (state, preset) in row.dimming.iter().zip(&presets) {
                let mut on = f.get("on").and_then(Value::as_bool).unwrap_or(true);
                let mut dim = f["dimming"].as_f64().unwrap_or(1.0);
                if let Some(p) = preset {
                    let o = &doc["presets"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .find(|x| x["name"] == *p)
                        .unwrap()["fixtures"][&row.id];
                    on = o["on"].as_bool().unwrap_or(on);
                    dim = o["dimming"].as_f64().unwrap_or(dim);
                }
                assert_eq!(state.preset, *preset);
                assert_eq!((state.on, state.dimming), (on, dim), "{what} in {preset:?}");
            }
        }
        // On the sheet: under its heading, every fixture a row with its states, below the
        // panels and within the sheet.
        let sheet = board::draw::render(&b).unwrap();
        let heading = sheet.spans.iter().find(|s| s.text == "Luminaire schedule").expect("heading");
        let lowest_panel = sheet.panels.iter().map(|p| p.panel[1] + p.panel[3]).max().unwrap();
        assert!(heading.baseline > lowest_panel as f64, "{name}: the schedule is below the panels");
        for row in &b.schedule {
            let line =
                sheet.spans.iter().find(|s| s.text.starts_with(&format!("{} (", row.id))).unwrap();
            // The row's cells left to right: the last ones are the presets' states, in
            // the panels' order.
            let mut cells: Vec<&board::draw::Span> =
                sheet.spans.iter().filter(|s| (s.baseline - line.baseline).abs() < 1.0).collect();
            cells.sort_by(|a, b| a.x.total_cmp(&b.x));
            let states: Vec<&str> =
                cells[cells.len() - row.dimming.len()..].iter().map(|s| s.text.as_str()).collect();
            let want: Vec<String> = row.dimming.iter().map(|s| s.label()).collect();
            assert_eq!(states, want, "{name}: {}", row.id);
            assert!(line.baseline < sheet.height as f64, "{name}: within the sheet");
        }
        let json = serde_json::to_value(board::Sidecar::of(&b, &sheet)).unwrap();
        assert_eq!(json["schedule"].as_array().unwrap().len(), fixtures.len());
        assert!(
            json["schedule"][0].get("mounting_height_m").is_some()
                && json["schedule"][0].get("type").is_some()
        );
    }
}

/// A schedule longer than the board holds (more than 12 fixtures) goes on a sheet of its
/// own: a second PNG beside the board, or the PDF's second page, with every fixture's row;
/// the board says where, and `BOARD.json` names the sheet. Twelve stay on the board.
#[test]
fn a_long_schedule_gets_a_sheet_of_its_own() {
    let n = board::draw::SCHEDULE_ROWS_ON_BOARD + 2;
    let fixtures = (0..n)
        .map(|i| {
            let mut f = common::spot([i as f64 * 0.3 - 2.0, 2.5, 2.0], [0.0, 0.0, 0.0], 300.0);
            f.id = format!("spot-{i}");
            f.name = format!("Spot {i}");
            f
        })
        .collect();
    let scene = common::scene_with(fixtures);
    let art = vitrine::rti::RtiFile::load(Path::new(SAMPLE_ARTWORK)).unwrap();
    let opts = BoardOptions {
        presets: vec![None],
        lighting: vitrine::relight::pipeline::Overrides {
            map_height: Some(16),
            method: Some(Method::Moments),
            ..Default::default()
        },
        page: (3508, 2480), // A4 landscape
        date: "2026-12-22 08:00 UTC".into(),
        ..Default::default()
    };
    let b = board::build(&scene, &art, "gilded-icon.ptm", &opts, &|_, _, _| {}).unwrap();
    assert_eq!(b.schedule.len(), n);
    let row_of = |sheet: &board::draw::Sheet, i: usize| {
        sheet.spans.iter().find(|s| s.text.starts_with(&format!("spot-{i} ("))).cloned()
    };
    let sheet = board::draw::render(&b).unwrap();
    let note = format!("Luminaire schedule: {n} fixtures, on a sheet of its own");
    assert!(sheet.spans.iter().any(|s| s.text.starts_with(&note)), "the board says where");
    assert!(row_of(&sheet, 0).is_none(), "no rows on the board");
    let own = board::draw::render_schedule(&b).unwrap().expect("a sheet of its own");
    assert!(own.spans.iter().any(|s| s.text.contains("luminaire schedule")));
    let mut last = 0.0;
    for i in 0..n {
        let r = row_of(&own, i).unwrap_or_else(|| panic!("spot-{i}'s row"));
        assert!(r.baseline > last && r.baseline < own.height as f64, "spot-{i} in order");
        last = r.baseline;
    }
    for s in &own.spans {
        assert!(s.x >= 0.0 && s.x + s.width <= own.width as f64, "{} inside the sheet", s.text);
        assert!(!s.text.ends_with('…'), "cut: {}", s.text);
    }
    // Written: a second PNG beside the board, or a second page of the PDF.
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("long.png");
    let w = board::write(&b, &png).unwrap();
    let beside = dir.path().join("long-schedule.png");
    assert_eq!(w.schedule_sheet.as_deref(), Some(beside.as_path()));
    let img = image::open(&beside).unwrap();
    assert_eq!((img.width() as usize, img.height() as usize), (own.width, own.height));
    assert_eq!(sidecar(&dir.path().join("long.json"))["schedule_sheet"], "long-schedule.png");
    let pdf = dir.path().join("long.pdf");
    board::write(&b, &pdf).unwrap();
    let bytes = std::fs::read(&pdf).unwrap();
    let count = |needle: &[u8]| bytes.windows(needle.len()).filter(|w| *w == needle).count();
    assert_eq!(count(b"/Type /Page") - count(b"/Type /Pages"), 2, "two pages");
    assert_eq!(sidecar(&dir.path().join("long.json"))["schedule_sheet"], "page 2");
    // Twelve rows stay on the board.
    let mut short = b.clone();
    short.schedule.truncate(board::draw::SCHEDULE_ROWS_ON_BOARD);
    assert!(board::draw::render_schedule(&short).unwrap().is_none());
    let sheet = board::draw::render(&short).unwrap();
    assert!(row_of(&sheet, board::draw::SCHEDULE_ROWS_ON_BOARD - 1).is_some());
    board::write(&short, &png).unwrap();
    assert!(sidecar(&dir.path().join("long.json"))["schedule_sheet"].is_null());
}

/// Boards of 1 to 8 panels: every panel keeps its 5 × 3 lux table, and every line of text
/// fits the room it was given (measured span by span), shrunk where it must be, never cut.
#[test]
fn boards_of_one_to_eight_panels_keep_their_lux_tables_and_every_line_fits() {
    let scene = Scene::load(Path::new(DEFAULT_SCENE)).unwrap();
    let names: Vec<String> = scene.document.presets.iter().map(|p| p.name.clone()).collect();
    let presets: Vec<Option<String>> =
        (0..8).map(|i| Some(names[i % names.len()].clone())).collect();
    let art = vitrine::rti::RtiFile::load(Path::new(SAMPLE_ARTWORK)).unwrap();
    let opts = BoardOptions {
        presets,
        lighting: vitrine::relight::pipeline::Overrides {
            map_height: Some(16),
            method: Some(Method::Moments),
            ..Default::default()
        },
        page: (3508, 2480), // A4 landscape: type is sized for paper, not a tenth of it
        date: "2026-12-22 08:00 UTC".into(),
        ..Default::default()
    };
    let all = board::build(&scene, &art, "gilded-icon.ptm", &opts, &|_, _, _| {}).unwrap();
    for n in 1..=8 {
        let mut b = all.clone();
        b.panels.truncate(n);
        for row in &mut b.schedule {
            row.dimming.truncate(n);
        }
        let sheet = board::draw::render(&b).unwrap();
        assert_eq!(sheet.panels.len(), n);
        for (i, p) in sheet.panels.iter().enumerate() {
            let t = p.lux_table.unwrap_or_else(|| panic!("{n} panels: panel {i} has no lux table"));
            let cell = p.panel;
            assert!(t[1] + t[3] <= cell[1] + cell[3], "{n} panels: the table inside panel {i}");
        }
        let tables = sheet.spans.iter().filter(|s| s.text.starts_with("Lux over the artwork"));
        assert_eq!(tables.count(), n, "{n} panels: a table caption each");
        let mut fitted = 0;
        let cut: Vec<&str> =
            sheet.spans.iter().filter(|s| s.text.ends_with('…')).map(|s| s.text.as_str()).collect();
        assert!(cut.is_empty(), "{n} panels: cut: {cut:#?}");
        for s in &sheet.spans {
            if let Some(room) = s.room {
                assert!(
                    s.width <= room + 0.5,
                    "{n} panels: {:?} is {} px in {room}",
                    s.text,
                    s.width
                );
                fitted += 1;
            }
            assert!(
                s.x >= 0.0 && s.x + s.width <= sheet.width as f64,
                "{:?} off the sheet",
                s.text
            );
        }
        assert!(fitted > 20 * n, "{n} panels: the lines measured ({fitted})");
    }
}

/// A work lying face up on a table (the glTF rooms' case): its board's map is the whole
/// hemisphere above it with every lamp inside the disc and the lit room around them, not
/// the black lat-long strip of old; its lights' dots are in front of it; the panel is lit
/// and its figures those of `vitrine lux`.
#[test]
fn a_board_of_a_work_lying_face_up_shows_the_room_above_it() {
    let scene = Scene::load(Path::new(DEFAULT_SCENE)).unwrap();
    let art = vitrine::rti::RtiFile::load(scene.artwork.rti.as_ref().unwrap()).unwrap();
    let mut doc = scene.document.clone();
    let table = [0.0, 0.9, 2.5];
    {
        let a = doc.artwork.as_mut().unwrap();
        a.center = table;
        a.normal = [0.0, 1.0, 0.0];
        a.up = [0.0, 0.0, -1.0];
    }
    for f in &mut doc.fixtures {
        if let vitrine::scene::document::LightFile::Track(t) = &mut f.light {
            t.position[2] = 2.5 + (t.position[0] - 0.0) * 0.5;
            t.aim = vitrine::scene::document::AimFile::Point(table);
        }
    }
    let scene = Scene::from_document(&scene.path, doc).unwrap();
    let opts = BoardOptions {
        presets: vec![Some("full".into())],
        lighting: vitrine::relight::pipeline::Overrides {
            map_height: Some(32),
            count: Some(32),
            auto_de95: Some(None),
            ..Default::default()
        },
        page: (1600, 1131),
        ..Default::default()
    };
    let b = board::build(&scene, &art, "gilded-icon.ptm", &opts, &|_, _, _| {}).unwrap();
    let p = &b.panels[0];
    // Every lamp is above the table, inside the view's disc (none clipped at an edge, as
    // the lat-long strip of old clipped two of three); each one lit shows there as a bright
    // spot of the map, and every dot of the sampled lights is in front of the work.
    let lux = vitrine::scene::lux::lux_report(
        &scene.with_preset("full").unwrap(),
        Some("full"),
        board::LUX_GRID.0,
        board::LUX_GRID.1,
    );
    let (side, _, rgb) = &p.map_plot;
    let mut lit = 0;
    for (f, share) in scene.fixtures.iter().zip(&lux.per_fixture) {
        let vitrine::scene::model::Light::Track { position, .. } = &f.light else { continue };
        let d = (*position - scene.artwork.center).normalize();
        let (x, y) = p.view.project(d).expect("a lamp above a face-up work is in front of it");
        assert!(x.hypot(y) < 0.5, "{}: at ({x:.2}, {y:.2}), well inside the rim", f.id);
        if !share.lit {
            continue;
        }
        lit += 1;
        let (ci, cj) = ((x + 1.0) / 2.0 * *side as f64, (1.0 - y) / 2.0 * *side as f64);
        let mut peak = 0u8;
        for j in (cj as usize).saturating_sub(6)..(cj as usize + 7).min(*side) {
            for i in (ci as usize).saturating_sub(6)..(ci as usize + 7).min(*side) {
                peak = peak.max(rgb[(j * side + i) * 3..][..3].iter().copied().max().unwrap());
            }
        }
        assert!(peak > 150, "{}: its lamp is not seen where it is ({peak})", f.id);
    }
    assert_eq!(lit, 2, "'full' lights the two 24° spots");
    assert!(!p.lights.is_empty());
    for l in &p.lights {
        assert!(p.view.project(l.direction).is_some(), "a dot behind the work");
    }
    // The walls around the table, lit by the spots' spill, ring the disc near its rim
    // (the ceiling above is dark: the spots send it nothing, one bounce brings it little);
    // outside the disc the sheet's grey.
    let (mut ring, mut ring_lit) = (0, 0);
    for j in 0..*side {
        for i in 0..*side {
            let x = (i as f64 + 0.5) / *side as f64 * 2.0 - 1.0;
            let y = 1.0 - (j as f64 + 0.5) / *side as f64 * 2.0;
            let px = &rgb[(j * side + i) * 3..][..3];
            if (0.8..0.95).contains(&x.hypot(y)) {
                ring += 1;
                ring_lit += usize::from(px.iter().any(|c| *c > 60));
            }
        }
    }
    assert!(ring_lit * 2 > ring, "{ring_lit} of {ring} pixels near the horizon lit");
    let corner = &rgb[..3];
    assert!(
        corner.iter().all(|c| *c > 150) && corner[0] == corner[2],
        "the sheet's grey: {corner:?}"
    );
    // Lit, and the figures are `vitrine lux`'s for the preset.
    assert!(
        (p.lux.center_lux - lux.center_lux).abs() < 1e-9 * lux.center_lux.max(1.0),
        "{} against {}",
        p.lux.center_lux,
        lux.center_lux
    );
    assert!(lux.center_lux > 100.0, "{}", lux.center_lux);
    let shown = p.image_rgb(b.works[0].capture_lux);
    let mean = shown.iter().map(|v| *v as f64).sum::<f64>() / shown.len() as f64;
    assert!(mean > 30.0, "the panel is lit: mean {mean}");
    // Drawn, with every line inside the sheet.
    let sheet = board::draw::render(&b).unwrap();
    assert!(sheet.spans.iter().all(|s| s.x >= 0.0 && s.x + s.width <= sheet.width as f64));
}
