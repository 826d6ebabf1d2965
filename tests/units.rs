//! Units people read: `--units us` shows foot-candles and feet in `vitrine lux`'s text and on
//! boards, each figure the SI one divided by 10.7639 lx/fc or 0.3048 m/ft (written here),
//! while `--json` and `BOARD.json` stay SI and the default text is metric.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use serde_json::Value;

/// Lux in a foot-candle: a lumen on a square foot of 0.3048² m².
const LX_PER_FC: f64 = 1.0 / (0.3048 * 0.3048);

fn wall() -> String {
    common::scenes_dir().join("e-wall-of-three.scene.json").to_str().unwrap().to_string()
}

fn run(args: &[&str]) -> String {
    let (code, out, err) = common::run_vitrine(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    out
}

/// The number after `key` on the line starting with `start` of `text`.
fn number_after(text: &str, start: &str, key: &str) -> f64 {
    let line = text.lines().find(|l| l.trim_start().starts_with(start)).unwrap_or_else(|| {
        panic!("no line starting {start:?} in:\n{text}");
    });
    let at = line.find(key).unwrap_or_else(|| panic!("{key:?} not in {line:?}")) + key.len();
    line[at..].split_whitespace().next().unwrap().replace(' ', "").parse().unwrap()
}

#[test]
fn lux_text_in_us_units_is_the_si_figures_converted() {
    let scene = wall();
    let json: Value =
        serde_json::from_str(&run(&["lux", &scene, "--artwork", "centre", "--json"])).unwrap();
    let us = run(&["lux", &scene, "--artwork", "centre", "--units", "us"]);
    let metric = run(&["lux", &scene, "--artwork", "centre"]);
    assert_eq!(metric, run(&["lux", &scene, "--artwork", "centre", "--units", "metric"]));
    // The JSON is SI whatever is asked.
    assert_eq!(
        run(&["lux", &scene, "--artwork", "centre", "--json", "--units", "us"]),
        run(&["lux", &scene, "--artwork", "centre", "--json"])
    );
    let centre = json["center_lux"].as_f64().unwrap();
    let fc = number_after(&us, "centre", "centre");
    assert!((fc - centre / LX_PER_FC).abs() < 0.006, "{fc} fc against {centre} lx");
    assert!((number_after(&metric, "centre", "centre") - centre).abs() < 0.06);
    let max = json["max_lux"].as_f64().unwrap();
    assert!((number_after(&us, "max", "max") - max / LX_PER_FC).abs() < 0.006);
    // Where the maximum is, in feet.
    let right = json["max_at"]["right_m"].as_f64().unwrap();
    let line = us.lines().find(|l| l.starts_with("max")).unwrap();
    assert!(line.contains(" ft right") && line.contains(" ft up"), "{line}");
    let shown: f64 =
        line.split(" at ").nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap();
    assert!((shown - right / 0.3048).abs() < 0.001, "{line}");
    // The limit in both (CIE 157 sets it in lux), the year in fc·h.
    let cie = us.lines().find(|l| l.starts_with("CIE 157")).unwrap();
    assert!(cie.contains("against 4.65 fc (50 lx)") && cie.contains(" fc·h a year"), "{cie}");
    assert!(cie.contains("13 935 fc·h (150 000 lx·h)"), "the annual limit in both: {cie}");
    // The annual exposure, in fc·h (grouped in thousands).
    let annual = json["annual_lux_hours"].as_f64().unwrap();
    let line = us.lines().find(|l| l.starts_with("annual exposure")).unwrap();
    let shown: f64 = line["annual exposure ".len()..]
        .split(" fc·h")
        .next()
        .unwrap()
        .replace(' ', "")
        .parse()
        .unwrap();
    assert!((shown - annual / LX_PER_FC).abs() <= 0.5, "{line}");
    // No lux left but the limits said in both.
    let rest = us.replace("(50 lx)", "").replace("(150 000 lx·h)", "");
    assert!(!rest.contains("lx"), "a lux figure in the US text:\n{us}");
    // A calculation surface's line too.
    let floor_json: Value =
        serde_json::from_str(&run(&["lux", &scene, "--surface", "floor", "--json"])).unwrap();
    let floor = run(&["lux", &scene, "--surface", "floor", "--units", "us"]);
    let mean = floor_json["mean_lux"].as_f64().unwrap();
    let shown = number_after(&floor, "surface", "mean ");
    assert!((shown - mean / LX_PER_FC).abs() <= 0.05 + 0.001 * mean, "{floor}");
    assert!(floor.contains(" fc,"), "{floor}");
    // Its plot too: the same field, its labels in fc and ft.
    let dir = tempfile::tempdir().unwrap();
    let (m, f) = (dir.path().join("m.png"), dir.path().join("f.png"));
    run(&["lux", &scene, "--surface", "floor", "--plot", m.to_str().unwrap()]);
    run(&["lux", &scene, "--surface", "floor", "--plot", f.to_str().unwrap(), "--units", "us"]);
    let (m, f) = (image::open(&m).unwrap().into_rgb8(), image::open(&f).unwrap().into_rgb8());
    assert_eq!(m.dimensions(), f.dimensions());
    assert_ne!(m.as_raw(), f.as_raw(), "the US plot's labels differ");
    common::expect_usage_error(&["lux", &scene, "--units", "imperial"], "imperial");
}

/// A board in US units: its figures in foot-candles and feet on the sheet, its
/// `BOARD.json` the metric board's (SI) but for saying which units the sheet shows.
#[test]
fn a_board_in_us_units_shows_footcandles_and_keeps_its_figures_si() {
    use vitrine::board::{self, BoardOptions};
    use vitrine::scene::Scene;
    let path = common::scenes_dir().join("e-wall-of-three.scene.json");
    let scene = Scene::load(&path).unwrap().with_artwork("centre").unwrap();
    let art = vitrine::rti::RtiFile::load(&common::scenes_dir().join("artworks/gilded-icon.ptm"))
        .unwrap();
    let make = |units| {
        let opts = BoardOptions {
            presets: vec![Some("exhibition".into())],
            lighting: vitrine::relight::pipeline::Overrides {
                map_height: Some(16),
                method: Some(vitrine::relight::Method::Moments),
                ..Default::default()
            },
            date: "2026-12-22 12:00 UTC".into(),
            units,
            ..Default::default()
        };
        let b = board::build(&scene, &art, "gilded-icon.ptm", &opts, &|_, _, _| {}).unwrap();
        let sheet = board::draw::render(&b).unwrap();
        let json = serde_json::to_value(board::Sidecar::of(&b, &sheet)).unwrap();
        (sheet, json)
    };
    let (metric, mj) = make(vitrine::units::Units::Metric);
    let (us, uj) = make(vitrine::units::Units::Us);
    assert_eq!((mj["units"].as_str(), uj["units"].as_str()), (Some("metric"), Some("us")));
    assert_eq!(mj["panels"], uj["panels"], "BOARD.json is SI whatever the sheet shows");
    let centre = uj["panels"][0]["center_lux"].as_f64().unwrap();
    let row = |sheet: &board::draw::Sheet, start: &str| {
        sheet.spans.iter().find(|s| s.text.starts_with(start)).map(|s| s.text.clone())
    };
    let want = format!("{:.2} fc direct", centre / LX_PER_FC);
    assert!(row(&us, &want).is_some(), "no centre row '{want}…' on the US sheet");
    assert!(row(&metric, &format!("{centre:.1} lx direct")).is_some());
    // The title's limit in both units, the schedule's heights in feet.
    assert!(us.spans.iter().any(|s| s.text.contains("4.65 fc (50 lx)")));
    assert!(metric.spans.iter().any(|s| s.text.contains("responsivity: 50.0 lx, 150 000 lx·h")));
    assert!(
        us.spans.iter().any(|s| s.text == "9.84 ft"),
        "3.00 m mounting heights: {:?}",
        us.spans
            .iter()
            .filter(|s| s.text.contains("ft") || s.text.contains("…"))
            .map(|s| &s.text)
            .collect::<Vec<_>>()
    );
    assert!(metric.spans.iter().any(|s| s.text == "3.00 m"));
    assert!(us.spans.iter().any(|s| s.text.starts_with("Calculation surfaces, foot-candles")));
    // No lux left on the US sheet but the limits said in both.
    for s in &us.spans {
        let t = s.text.replace("(50 lx)", "").replace("(150 000 lx·h)", "");
        assert!(!t.contains("lx"), "a lux figure on the US sheet: {:?}", s.text);
    }
    // The plans' grid and scale bar: 2 ft on the US sheet, 1 m on the metric one; no
    // metre figure left on the US sheet.
    assert!(us.spans.iter().any(|s| s.text.ends_with("plan, 2 ft grid")));
    assert!(us.spans.iter().any(|s| s.text == "2 ft"), "the scale bar");
    assert!(metric.spans.iter().any(|s| s.text.ends_with("plan, 1 m grid")));
    assert!(metric.spans.iter().any(|s| s.text == "1 m"));
    // "3.00 m", "0.79 m)": a number, a space, an m standing alone.
    let has_metres = |text: &str| {
        let t: Vec<char> = text.chars().collect();
        (2..t.len()).any(|i| {
            t[i] == 'm'
                && t[i - 1] == ' '
                && t[i - 2].is_ascii_digit()
                && t.get(i + 1).is_none_or(|c| !c.is_alphanumeric())
        })
    };
    assert!(metric.spans.iter().any(|s| has_metres(&s.text)), "the check finds metres");
    for s in &us.spans {
        assert!(!has_metres(&s.text), "a metre figure on the US sheet: {:?}", s.text);
    }
}
