//! EULUMDAT: every real IES file in ../shared/data/lighting/ies, rewritten here as an LDT
//! file (by a writer of this test, in each symmetry and both dialects), reads with the
//! same peak, flux, beam and field as its IES twin, gives the same intensity in every
//! direction, lights a scene alike and imports from glTF `EXT_lights_ies`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use serde_json::json;
use vitrine::scene::document::SceneFile;
use vitrine::scene::ies::{Ies, Symmetry};
use vitrine::scene::lux::lux_report;
use vitrine::scene::Scene;

/// How the LDT text is written: the spec's one value a line with '.' decimals (the 1990
/// format), or EULUMDAT/2 as DIALux-era writers leave it: absolute photometry (a negative
/// lamp count), ',' decimals, CRLF line ends, the tables several numbers to a line.
#[derive(Clone, Copy, Debug)]
enum Dialect {
    Strict,
    Wild,
}

/// Which planes the file keeps.
#[derive(Clone, Copy, Debug)]
enum Keep {
    /// The IES table's own symmetry: Isym 1 (rotational), 4 (quadrant), 2 (bilateral).
    Own,
    /// Every plane, 0..360 (Isym 0), unfolded here from the IES table.
    All,
    /// The distribution turned by 90° about the axis and written with Isym 3 (symmetric
    /// about C90–C270), for a bilateral or quadrant table.
    Turned,
}

/// The IES intensity at (γ, C) of the plane `c` of the LDT: turned by 90° for `Keep::Turned`.
fn source_cd(ies: &Ies, keep: Keep, gamma: f64, c: f64) -> f64 {
    match keep {
        Keep::Turned => ies.intensity_cd(gamma, c - 90.0),
        _ => ies.intensity_cd(gamma, c),
    }
}

/// Write `ies` as EULUMDAT text. Returns (text, isym); `None` for `Keep::Turned` where the
/// turned planes do not fall at the quarters Isym 3 needs (C0, C90, C270 at 0, Mc/4, 3Mc/4).
fn to_ldt(ies: &Ies, keep: Keep, dialect: Dialect) -> Option<(String, u8)> {
    let h = &ies.horizontal_deg;
    // The full list of C-planes over 0..360 the IES planes imply, by their symmetry.
    let mut planes: Vec<f64> = match ies.symmetry {
        Symmetry::Rotational => (0..24).map(|i| i as f64 * 15.0).collect(),
        Symmetry::Quadrant => {
            h.iter().flat_map(|&c| [c, 180.0 - c, 180.0 + c, 360.0 - c]).collect()
        }
        Symmetry::Bilateral => h.iter().flat_map(|&c| [c, 360.0 - c]).collect(),
        Symmetry::None => h.clone(),
    };
    if let Keep::Turned = keep {
        planes = planes.iter().map(|c| c + 90.0).collect();
    }
    let mut planes: Vec<f64> = planes.iter().map(|c| c.rem_euclid(360.0)).collect();
    planes.sort_by(f64::total_cmp);
    planes.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let mc = planes.len();
    let isym: u8 = match (keep, ies.symmetry) {
        (Keep::All, _) => 0,
        (Keep::Turned, _) => 3,
        (Keep::Own, Symmetry::Rotational) => 1,
        (Keep::Own, Symmetry::Quadrant) => 4,
        (Keep::Own, Symmetry::Bilateral) => 2,
        (Keep::Own, Symmetry::None) => 0,
    };
    let at = |i: usize, c: f64| (planes[i] - c).abs() < 1e-9;
    if isym == 3
        && !(at(0, 0.0) && mc.is_multiple_of(4) && at(mc / 4, 90.0) && at(3 * mc / 4, 270.0))
    {
        return None;
    }
    let stored: Vec<f64> = match isym {
        0 => planes.clone(),
        1 => vec![0.0],
        2 => planes.iter().copied().filter(|c| *c <= 180.0).collect(),
        4 => planes.iter().copied().filter(|c| *c <= 90.0).collect(),
        _ => planes
            .iter()
            .copied()
            .filter(|c| *c >= 270.0)
            .chain(planes.iter().copied().filter(|c| *c <= 90.0))
            .collect(),
    };
    // The intensities are per 1000 lm of the lamps' flux: the file's rated lumens, or
    // (absolute photometry) any flux, here 1234 lm.
    let rated = ies.lumens_per_lamp.map(|l| l * ies.lamps.max(1) as f64);
    let (lamps, flux) = match (dialect, rated) {
        (Dialect::Strict, Some(f)) => (ies.lamps.max(1) as i64, f),
        _ => (-1, 1234.0),
    };
    let gammas = &ies.vertical_deg;
    let num = |v: f64| match dialect {
        Dialect::Strict => format!("{v}"),
        Dialect::Wild => format!("{v:.4}").replace('.', ","),
    };
    let mut lines: Vec<String> = vec![
        "Vitrine test writer".into(),
        "1".into(),
        isym.to_string(),
        mc.to_string(),
        "0".into(), // Dc 0: not equidistant (the list says)
        gammas.len().to_string(),
        "0".into(),
        "report".into(),
        "twin".into(),
        "1".into(),
        "twin.ldt".into(),
        "2026-12-22".into(),
    ];
    for v in [100.0, 0.0, 50.0, 80.0, 0.0, 10.0, 10.0, 10.0, 10.0, 100.0, 80.0, 1.0, 0.0] {
        lines.push(num(v));
    }
    lines.extend(["1".into(), lamps.to_string(), "LED".into(), num(flux)]);
    lines.extend(["3000K".into(), "90".into(), num(ies.input_watts)]);
    let mut tables: Vec<f64> = vec![0.5; 10];
    tables.extend(&planes);
    tables.extend(gammas);
    for &c in &stored {
        tables.extend(gammas.iter().map(|&g| source_cd(ies, keep, g, c) * 1000.0 / flux));
    }
    match dialect {
        Dialect::Strict => lines.extend(tables.iter().map(|v| num(*v))),
        Dialect::Wild => lines.extend(
            tables.chunks(7).map(|c| c.iter().map(|v| num(*v)).collect::<Vec<_>>().join(" ")),
        ),
    }
    let end = match dialect {
        Dialect::Strict => "\n",
        Dialect::Wild => "\r\n",
    };
    Some((lines.join(end) + end, isym))
}

/// Relative difference.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

#[test]
fn every_real_ies_file_rewritten_as_ldt_reads_as_its_twin() {
    let Some(dir) = common::shared_data("lighting/ies/renderpipeline") else {
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ies"))
        .collect();
    files.sort();
    let mut seen = std::collections::BTreeSet::new();
    let mut worst: f64 = 0.0;
    for path in &files {
        let ies = Ies::parse(&String::from_utf8_lossy(&std::fs::read(path).unwrap())).unwrap();
        let twin = ies.summary();
        let mut keeps = vec![Keep::Own, Keep::All];
        if matches!(ies.symmetry, Symmetry::Bilateral | Symmetry::Quadrant) {
            keeps.push(Keep::Turned);
        }
        for keep in keeps {
            for dialect in [Dialect::Strict, Dialect::Wild] {
                let Some((text, isym)) = to_ldt(&ies, keep, dialect) else {
                    continue;
                };
                seen.insert(isym);
                let what = format!("{} as Isym {isym} ({dialect:?})", path.display());
                let ldt =
                    vitrine::scene::ldt::parse(&text).unwrap_or_else(|e| panic!("{what}: {e}"));
                let s = ldt.summary();
                // Peak and flux are the same in any symmetry; the turned table reads at
                // C + 90°.
                let e = rel(s.peak_cd, twin.peak_cd).max(rel(s.flux_lm, twin.flux_lm));
                assert!(
                    e < 0.005,
                    "{what}: peak {} vs {}, flux {} vs {}",
                    s.peak_cd,
                    twin.peak_cd,
                    s.flux_lm,
                    twin.flux_lm
                );
                worst = worst.max(e);
                if let Keep::Own = keep {
                    // Beam and field average the file's planes, which the LDT keeps
                    // as the IES does.
                    for (a, b) in [
                        (s.beam_angle_deg, twin.beam_angle_deg),
                        (s.field_angle_deg, twin.field_angle_deg),
                    ] {
                        match (a, b) {
                            (Some(a), Some(b)) => {
                                assert!(rel(a, b) < 0.005, "{what}: {a}° vs {b}°");
                                worst = worst.max(rel(a, b));
                            }
                            (a, b) => assert_eq!(a, b, "{what}"),
                        }
                    }
                    assert_eq!(ldt.symmetry, ies.symmetry, "{what}");
                    assert_eq!(s.input_watts, twin.input_watts, "{what}");
                }
                // Every direction: within 0.5 % of the peak, at γ and C off the nodes too.
                for gi in 0..=36 {
                    let g = gi as f64 * 5.0 + 1.3;
                    for ci in 0..24 {
                        let c = ci as f64 * 15.0 + 7.1;
                        let want = source_cd(&ies, keep, g, c);
                        let got = ldt.intensity_cd(g, c);
                        assert!(
                            (got - want).abs() <= 0.005 * twin.peak_cd,
                            "{what}: γ {g} C {c}: {got} vs {want}"
                        );
                    }
                }
            }
        }
    }
    assert!(files.len() >= 29, "only {} IES files", files.len());
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), vec![0, 1, 2, 3, 4], "every Isym written");
    eprintln!("worst relative difference of peak, flux, beam, field: {worst:.2e}");
}

#[test]
fn an_ldt_twin_lights_a_scene_as_its_ies_and_info_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let bundled = common::scenes_dir().join("ies/erco-lightcast-downlight.ies");
    let ies = Ies::parse(&String::from_utf8_lossy(&std::fs::read(&bundled).unwrap())).unwrap();
    std::fs::copy(&bundled, dir.path().join("d.ies")).unwrap();
    std::fs::write(dir.path().join("d.ldt"), to_ldt(&ies, Keep::Own, Dialect::Wild).unwrap().0)
        .unwrap();
    // One track light of `photometry` aimed at a 1 m work.
    let load = |photometry: serde_json::Value| {
        let doc: SceneFile = serde_json::from_value(json!({
            "name": "twin", "artwork": {"center": [0.0, 1.5, 0.0], "normal": [0.0, 0.0, 1.0],
            "up": [0.0, 1.0, 0.0], "width_m": 1.0, "height_m": 1.0, "conservation": "low",
            "display_hours_per_year": 2500.0},
            "fixtures": [{"id": "d", "name": "d", "light": {"track": {"position": [0.4, 2.9, 1.5],
            "aim": {"point": [0.0, 1.5, 0.0]}, "aperture_diameter_m": 0.1,
            "photometry": photometry}}}]}))
        .unwrap();
        Scene::from_document(&dir.path().join("s.scene.json"), doc)
    };
    let lux = |photometry: serde_json::Value| {
        let s = load(photometry).unwrap();
        let r = lux_report(&s, None, 5, 3);
        (r.center_lux, r.max_lux)
    };
    let (c_ies, m_ies) = lux(json!({"ies": "d.ies"}));
    let (c_ldt, m_ldt) = lux(json!({"ldt": "d.ldt"}));
    assert!(c_ies > 50.0, "{c_ies} lx");
    assert!(
        rel(c_ldt, c_ies) < 0.005 && rel(m_ldt, m_ies) < 0.005,
        "{c_ldt} vs {c_ies}, {m_ldt} vs {m_ies}"
    );

    // The wrong key names the right one.
    let Err(e) = load(json!({"ies": "d.ldt"})) else {
        panic!("an LDT file under the key ies loaded")
    };
    let e = e.to_string();
    assert!(e.contains("write {\"ldt\""), "{e}");

    // `vitrine info --json` gives the IES keys.
    let ldt_path = dir.path().join("d.ldt");
    let (code, out, err) = common::run_vitrine(&["info", ldt_path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!((v["kind"].as_str(), v["version"].as_str()), (Some("ldt"), Some("EULUMDAT")));
    let twin = ies.summary();
    for (key, want) in [
        ("peak_cd", twin.peak_cd),
        ("flux_lm", twin.flux_lm),
        ("beam_angle_deg", twin.beam_angle_deg.unwrap()),
        ("field_angle_deg", twin.field_angle_deg.unwrap()),
    ] {
        let got = v[key].as_f64().unwrap();
        assert!(rel(got, want) < 0.005, "{key}: {got} vs {want}");
    }
    // A damaged file: one line naming the file and the place, exit 1.
    let bad = dir.path().join("bad.ldt");
    std::fs::write(&bad, "maker\n1\n9\n").unwrap();
    let (code, _, err) = common::run_vitrine(&["info", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.ldt") && err.contains("line 3 (symmetry indicator Isym)"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn a_gltf_ies_profile_that_is_an_ldt_file_imports() {
    use vitrine::scene::gltf_import::{import, ArtworkPlacement};
    let dir = tempfile::tempdir().unwrap();
    let bundled = common::scenes_dir().join("ies/erco-par38-display.ies");
    let ies = Ies::parse(&String::from_utf8_lossy(&std::fs::read(&bundled).unwrap())).unwrap();
    std::fs::write(
        dir.path().join("spot.ldt"),
        to_ldt(&ies, Keep::Own, Dialect::Strict).unwrap().0,
    )
    .unwrap();
    let gltf = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual", "EXT_lights_ies"],
        "extensions": {
            "KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 100.0}]},
            "EXT_lights_ies": {"lights": [{"uri": "spot.ldt"}]}
        },
        "nodes": [
            {"name": "painting", "translation": [0.0, 1.5, 0.0], "extras": {"vitrine": {"role": "artwork", "width_m": 0.6, "height_m": 0.4}}},
            {"name": "spot", "translation": [0.0, 2.8, 1.2], "extensions": {"KHR_lights_punctual": {"light": 0}, "EXT_lights_ies": {"light": 0}}}
        ],
        "scenes": [{"nodes": [0, 1]}],
        "scene": 0
    });
    let path = dir.path().join("room.gltf");
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let imported =
        import(&path, ArtworkPlacement { center: glam::DVec3::ZERO, normal: glam::DVec3::Y })
            .unwrap();
    let json = serde_json::to_value(&imported.document).unwrap().to_string();
    assert!(json.contains("\"ldt\":") && json.contains("spot.ldt"), "{json}");
    let scene =
        Scene::from_document(&dir.path().join("room.scene.json"), imported.document).unwrap();
    let vitrine::scene::model::Light::Track { photometry, .. } = &scene.fixtures[0].light else {
        panic!("a track light")
    };
    let vitrine::scene::model::Photometry::Ies(read) = photometry else { panic!("a table") };
    assert!(rel(read.peak_cd(), ies.peak_cd()) < 0.005, "{} vs {}", read.peak_cd(), ies.peak_cd());
}
