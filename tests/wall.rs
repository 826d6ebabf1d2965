//! A wall of works: the bundled three-work scene's per-work figures against three scenes
//! of one work each, the spill of one work's spot onto its neighbours, calculation
//! surfaces against sums written here (inverse square and cosine, by hand) and their
//! bounce against the environment map's, and the commands that name a work or a surface.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use glam::DVec3;
use serde_json::Value;
use vitrine::envmap::raster::{illuminance_lux, rasterise, RasterOptions};
use vitrine::envmap::shares::RasterCache;
use vitrine::scene::document::*;
use vitrine::scene::lux::{lux_report, scene_lux_with, LuxReport, SurfaceLux, DEFAULT_GRID};
use vitrine::scene::Scene;

const WALL: &str = "e-wall-of-three.scene.json";

fn wall_path() -> std::path::PathBuf {
    common::scenes_dir().join(WALL)
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol * b.abs().max(1e-9), "{what}: {a} vs {b}");
}

/// Every work's figures, as `vitrine lux` gives them with every work asked for.
fn every_work(scene: &Scene, preset: Option<&str>) -> Vec<(String, LuxReport)> {
    let (cols, rows) = DEFAULT_GRID;
    let s = match preset {
        Some(p) => scene.with_preset(p).unwrap(),
        None => scene.clone(),
    };
    scene_lux_with(&s, preset, cols, rows, true, &mut RasterCache::default())
        .artworks
        .into_iter()
        .map(|a| (a.id, a.lux))
        .collect()
}

/// Each work of the wall, in every preset, has the figures of a scene that holds it alone
/// (the same room and fixtures): centre, extremes and where they are, mean, annual dose,
/// each fixture's share and the verdict.
#[test]
fn each_work_of_the_wall_has_the_figures_of_a_scene_of_it_alone() {
    let scene = Scene::load(&wall_path()).unwrap();
    let ids: Vec<&str> = scene.artworks.iter().map(|a| a.id.as_str()).collect();
    assert_eq!(ids, ["left", "centre", "right"]);
    let presets: Vec<String> = scene.document.presets.iter().map(|p| p.name.clone()).collect();
    assert_eq!(presets.len(), 3);
    for preset in presets.iter().map(|p| Some(p.as_str())).chain([None]) {
        let all = every_work(&scene, preset);
        assert_eq!(all.iter().map(|(id, _)| id.as_str()).collect::<Vec<_>>(), ids);
        for (i, (id, got)) in all.iter().enumerate() {
            let mut doc = scene.document.clone();
            doc.artwork = Some(doc.artworks[i].clone());
            doc.artworks.clear();
            doc.calculation_surfaces.clear();
            let alone = Scene::from_document(&wall_path(), doc).unwrap();
            let alone = match preset {
                Some(p) => alone.with_preset(p).unwrap(),
                None => alone,
            };
            let (cols, rows) = DEFAULT_GRID;
            let want = lux_report(&alone, preset, cols, rows);
            let what = format!("{id} in {preset:?}");
            assert_eq!(got.artwork, *id);
            for (a, b, name) in [
                (got.center_lux, want.center_lux, "centre"),
                (got.min_lux, want.min_lux, "min"),
                (got.max_lux, want.max_lux, "max"),
                (got.mean_lux, want.mean_lux, "mean"),
                (got.annual_lux_hours, want.annual_lux_hours, "annual"),
                (got.max_at.world_m[0], want.max_at.world_m[0], "max at x"),
            ] {
                close(a, b, 1e-12, &format!("{what} {name}"));
            }
            assert_eq!(got.per_fixture.len(), want.per_fixture.len());
            for (g, w) in got.per_fixture.iter().zip(&want.per_fixture) {
                assert_eq!(g.id, w.id);
                close(g.center_lux, w.center_lux, 1e-12, &format!("{what} {}", g.id));
            }
            assert_eq!(got.limit_lux, want.limit_lux, "{what}");
            assert_eq!(got.passes, want.passes, "{what}");
        }
    }
    // The works differ: the centre one is medium (50 lx), its neighbours low (200 lx).
    let all = every_work(&scene, Some("exhibition"));
    let limits: Vec<Option<f64>> = all.iter().map(|(_, l)| l.limit_lux).collect();
    assert_eq!(limits, [Some(200.0), Some(50.0), Some(200.0)]);
}

/// The centre work's spot alone, at full output, spills onto both neighbours — most at
/// each neighbour's edge nearer the centre — and with it off too, nothing reaches them.
#[test]
fn a_spot_on_one_work_spills_onto_its_neighbours() {
    let scene = Scene::load(&wall_path()).unwrap();
    let all = every_work(&scene, Some("centre only"));
    let (left, centre, right) = (&all[0].1, &all[1].1, &all[2].1);
    assert!(centre.center_lux > 300.0, "centre {}", centre.center_lux);
    for (side, l, toward) in [("left", left, 1.0), ("right", right, -1.0)] {
        let spill = l.per_fixture.iter().find(|f| f.id == "spot-centre").unwrap();
        assert!(l.max_lux > 5.0, "{side}: max {}", l.max_lux);
        assert!(spill.max_point_lux > 5.0, "{side}: the spill is the centre spot's");
        assert!(l.max_lux < centre.max_lux / 5.0, "{side}: spill, not a beam");
        // Brightest at the edge toward the centre work (its `right_m` runs to the work's
        // right, the world's +X for a work facing +Z).
        assert!(l.max_at.right_m * toward > 0.25, "{side}: max at {:?}", l.max_at);
        assert!(l.min_lux < l.max_lux / 3.0, "{side}: falls off across the work");
        // The other spots are off in this preset: they give nothing.
        for f in l.per_fixture.iter().filter(|f| f.id != "spot-centre") {
            assert_eq!(f.max_point_lux, 0.0, "{side}: {}", f.id);
        }
    }
    // Every fixture off: the works see nothing.
    let mut dark = scene.with_preset("centre only").unwrap().document;
    for f in &mut dark.fixtures {
        f.on = false;
    }
    let dark = Scene::from_document(&wall_path(), dark).unwrap();
    for (id, l) in every_work(&dark, None) {
        assert_eq!((l.max_lux, l.center_lux), (0.0, 0.0), "{id}");
    }
}

/// A room without reflectance (no bounce) lit by two bare lamps of the same intensity
/// every way, a real IES downlight and a distant light; its floor, a work plane and a
/// tilted rectangle.
fn sum_scene(ies: Option<&std::path::Path>) -> SceneFile {
    let mut doc = common::scene_with(vec![]).document;
    let track = |id: &str, position: [f64; 3], photometry: PhotometryFile| {
        let mut f = common::fixture(LightFile::Track(TrackFile {
            position,
            aim: AimFile::Direction([0.0, -1.0, 0.0]),
            aperture_diameter_m: 0.05,
            photometry,
            intensity_scale: 1.0,
        }));
        f.id = id.into();
        f
    };
    doc.fixtures = vec![
        track("bare-a", [0.5, 2.5, 1.0], PhotometryFile::IsotropicCd(800.0)),
        track("bare-b", [-1.2, 2.8, 3.0], PhotometryFile::IsotropicCd(300.0)),
    ];
    doc.fixtures[1].dimming = 0.5;
    let mut sun = common::fixture(LightFile::Distant(DistantFile {
        direction: [0.3, -0.9, -0.3],
        illuminance_lux: 50.0,
    }));
    sun.id = "sun".into();
    doc.fixtures.push(sun);
    if let Some(p) = ies {
        doc.fixtures.push(track(
            "downlight",
            [1.0, 2.9, 2.5],
            PhotometryFile::Ies(p.to_str().unwrap().into()),
        ));
    }
    let a = doc.artwork.as_mut().unwrap();
    a.center = [0.0, 1.5, 0.0];
    doc.room = Some(RoomFile::Box {
        min: [-2.0, 0.0, 0.0],
        max: [2.0, 3.0, 4.0],
        wall_reflectance: 0.0,
        floor_reflectance: 0.0,
        ceiling_reflectance: 0.0,
    });
    let surface = |name: &str, plane: CalcPlaneFile, spacing: f64| CalcSurfaceFile {
        name: name.into(),
        plane,
        spacing_m: Some(spacing),
    };
    doc.calculation_surfaces = vec![
        surface("floor", CalcPlaneFile::Floor, 0.5),
        surface("desk", CalcPlaneFile::WorkPlane { height_m: 0.8 }, 0.4),
        surface(
            "slope",
            CalcPlaneFile::Rectangle {
                corner: [-1.0, 1.0, 2.0],
                edge_u: [2.0, 0.0, 0.0],
                edge_v: [0.0, 1.0, -1.0],
            },
            0.25,
        ),
        surface("wall", CalcPlaneFile::Wall { artwork: None }, 0.5),
    ];
    doc
}

/// The cell centres of a surface as its figures describe it.
fn centres(s: &SurfaceLux) -> Vec<DVec3> {
    let (c, u, v) = (
        DVec3::from_array(s.corner_m),
        DVec3::from_array(s.edge_u_m),
        DVec3::from_array(s.edge_v_m),
    );
    (0..s.rows)
        .flat_map(|j| {
            (0..s.cols).map(move |i| {
                c + u * ((i as f64 + 0.5) / s.cols as f64) + v * ((j as f64 + 0.5) / s.rows as f64)
            })
        })
        .collect()
}

/// Each surface's grid equals the sum, written here, of each lamp's `I cos α / d²` (the
/// IES file's intensity at the angle from its axis) and the distant light's `E⊥ cos`; its
/// placement is the room box's by hand, and its min, mean, max and uniformities are its
/// grid's.
#[test]
fn calculation_surfaces_equal_an_independent_sum() {
    let ies_path = common::shared_data("lighting/ies/renderpipeline/defined_spot.ies");
    let ies = ies_path.as_ref().map(|p| {
        let text = String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
        let ies = vitrine::scene::ies::Ies::parse(&text).unwrap();
        assert_eq!(ies.symmetry, vitrine::scene::ies::Symmetry::Rotational, "{}", p.display());
        ies
    });
    let scene = Scene::from_document(
        &common::scenes_dir().join("t.scene.json"),
        sum_scene(ies_path.as_deref()),
    )
    .unwrap();
    let lux = scene_lux_with(&scene, None, 5, 3, true, &mut RasterCache::default());
    let names: Vec<&str> = lux.surfaces.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["floor", "desk", "slope", "wall"]);
    // Placement: the floor and the desk face up across the whole box; the wall is the
    // artwork's (z = 0), 5 mm into the room, facing it; the slope faces (0, 1, 1)/√2.
    let s = |i: usize| &lux.surfaces[i];
    let v = |a: [f64; 3]| DVec3::from_array(a);
    let near = |a: [f64; 3], b: [f64; 3]| (v(a) - v(b)).length() < 1e-12;
    assert!(near(s(0).corner_m, [-2.0, 0.0, 4.0]) && near(s(0).normal, [0.0, 1.0, 0.0]));
    assert_eq!((s(0).cols, s(0).rows), (8, 8));
    assert!(near(s(1).corner_m, [-2.0, 0.8, 4.0]) && near(s(1).normal, [0.0, 1.0, 0.0]));
    assert_eq!((s(1).cols, s(1).rows), (10, 10));
    let r = std::f64::consts::FRAC_1_SQRT_2;
    assert!(near(s(2).normal, [0.0, r, r]));
    assert_eq!((s(2).cols, s(2).rows), (8, 6), "√2 m at 0.25 m: 6 rows");
    assert!(near(s(3).corner_m, [-2.0, 0.0, 0.005]) && near(s(3).normal, [0.0, 0.0, 1.0]));
    assert!(near(s(3).edge_u_m, [4.0, 0.0, 0.0]) && near(s(3).edge_v_m, [0.0, 3.0, 0.0]));
    assert_eq!((s(3).cols, s(3).rows), (8, 6));
    let sun = DVec3::new(0.3, -0.9, -0.3).normalize();
    for s in &lux.surfaces {
        assert!(!s.bounce, "{}: the room reflects nothing", s.name);
        let n = DVec3::from_array(s.normal);
        let points = centres(s);
        assert_eq!(points.len(), s.grid_lux.len());
        for (k, p) in points.iter().enumerate() {
            let lamp = |at: DVec3, cd: f64| {
                let d = at - *p;
                cd * n.dot(d).max(0.0) / d.length().powi(3)
            };
            let mut want = lamp(DVec3::new(0.5, 2.5, 1.0), 800.0)
                + lamp(DVec3::new(-1.2, 2.8, 3.0), 0.5 * 300.0)
                + 50.0 * (-n.dot(sun)).max(0.0);
            if let Some(ies) = &ies {
                let at = DVec3::new(1.0, 2.9, 2.5);
                let gamma = (*p - at).normalize().dot(DVec3::NEG_Y).acos().to_degrees();
                want += lamp(at, ies.intensity_cd(gamma, 0.0));
            }
            close(s.grid_lux[k], want, 1e-9, &format!("{} cell {k}", s.name));
            assert_eq!(s.grid_lux[k], s.direct_lux[k]);
        }
        let min = s.grid_lux.iter().copied().fold(f64::INFINITY, f64::min);
        let max = s.grid_lux.iter().copied().fold(0.0, f64::max);
        let mean = s.grid_lux.iter().sum::<f64>() / s.grid_lux.len() as f64;
        close(s.min_lux, min, 1e-12, "min");
        close(s.max_lux, max, 1e-12, "max");
        close(s.mean_lux, mean, 1e-12, "mean");
        close(s.uniformity_min_mean, min / mean, 1e-12, "U0");
        close(s.uniformity_min_max, min / max, 1e-12, "Emin/Emax");
        assert!(max > 2.0 * min, "{}: the field varies", s.name);
    }
}

/// Where the room reflects, a surface's bounce (its grid less its direct part) equals the
/// bounce of an environment map rasterised at its points, integrated over the map's upper
/// hemisphere (the same patches, gathered texel by texel instead of by Lambert's formula).
#[test]
fn a_surfaces_bounce_matches_the_environment_maps() {
    let mut doc = Scene::load(&wall_path()).unwrap().document;
    doc.calculation_surfaces = vec![CalcSurfaceFile {
        name: "desk".into(),
        plane: CalcPlaneFile::WorkPlane { height_m: 0.85 },
        spacing_m: Some(2.0),
    }];
    let scene = Scene::from_document(&wall_path(), doc).unwrap();
    let lux = scene_lux_with(&scene, None, 5, 3, false, &mut RasterCache::default());
    let desk = &lux.surfaces[0];
    assert!(desk.bounce);
    assert_eq!((desk.cols, desk.rows), (4, 3));
    let points = centres(desk);
    for k in [1, 5, 10] {
        let bounce = desk.grid_lux[k] - desk.direct_lux[k];
        let map = |bounce: bool| {
            let opts = RasterOptions {
                height: 96,
                at: Some(points[k]),
                bounce,
                whole_sphere: true,
                ..RasterOptions::default()
            };
            illuminance_lux(&rasterise(&scene, &opts).0, DVec3::Y)
        };
        let by_map = map(true) - map(false);
        eprintln!(
            "cell {k}: bounce {bounce:.4} lx, by the map {by_map:.4} lx ({:+.2} %)",
            100.0 * (bounce / by_map - 1.0)
        );
        assert!(bounce > 0.02 * desk.direct_lux[k], "cell {k}: bounce {bounce} is a real share");
        close(bounce, by_map, 0.03, &format!("cell {k} at {:?}", points[k]));
    }
}

/// `vitrine lux` on the wall: every work's figures under `artworks` (the contract's keys),
/// the same as naming each with `--artwork`; each surface's under `surfaces`; a surface
/// alone with `--surface`, plotted with `--plot`; unknown names listed.
#[test]
fn the_lux_command_names_works_and_surfaces() {
    let scene = wall_path();
    let scene = scene.to_str().unwrap();
    let json = |args: &[&str]| -> Value {
        let (code, out, err) = common::run_vitrine(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        serde_json::from_str(&out).unwrap()
    };
    let all = json(&["lux", scene, "--preset", "centre only", "--json"]);
    let works = all["artworks"].as_array().unwrap();
    assert_eq!(works.len(), 3);
    for w in works {
        let id = w["id"].as_str().unwrap();
        for key in ["center_lux", "min_lux", "max_lux", "mean_lux", "annual_lux_hours", "passes"] {
            assert!(w.get(key).is_some(), "{id}: {key}");
        }
        let one = json(&["lux", scene, "--preset", "centre only", "--artwork", id, "--json"]);
        assert_eq!(one["artwork_id"], id);
        assert_eq!(one["center_lux"], w["center_lux"], "{id}");
        assert_eq!(one["max_lux"], w["max_lux"], "{id}");
        assert_eq!(one["passes"], w["passes"], "{id}");
    }
    // The first work is the selected one at the top.
    assert_eq!(all["artwork_id"], "left");
    assert_eq!(all["center_lux"], works[0]["center_lux"]);
    let surfaces: Vec<&str> =
        all["surfaces"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(surfaces, ["floor", "wall"]);
    // One surface, plotted.
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("floor.png");
    let floor =
        json(&["lux", scene, "--surface", "floor", "--plot", png.to_str().unwrap(), "--json"]);
    assert_eq!(floor["name"], "floor");
    assert_eq!((floor["cols"].as_u64(), floor["rows"].as_u64()), (Some(32), Some(20)));
    let img = image::open(&png).unwrap();
    assert!(img.width() > 1000 && img.height() > 600, "{}×{}", img.width(), img.height());
    let (code, out, err) = common::run_vitrine(&["lux", scene, "--surface", "wall"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("surface 'wall'") && out.contains("uniformity"), "{out}");
    common::expect_error(
        &["lux", scene, "--artwork", "middle"],
        &["middle", "left, centre, right"],
    );
    common::expect_error(&["lux", scene, "--surface", "ceiling"], &["ceiling", "floor, wall"]);
    common::expect_error(
        &["lux", scene, "--surface", "floor", "--plot", dir.path().join("f.jpg").to_str().unwrap()],
        &["f.jpg", ".png"],
    );
}

/// A scene that gets several works or a surface wrong says where and how to fix it.
#[test]
fn wrong_works_and_surfaces_are_refused_with_the_place_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let base: Value = serde_json::from_str(&std::fs::read_to_string(wall_path()).unwrap()).unwrap();
    type Change = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Change, Vec<&str>)> = vec![
        (
            "both",
            Box::new(|d| d["artwork"] = d["artworks"][0].clone()),
            vec!["artworks", "both artwork and artworks"],
        ),
        (
            "twice",
            Box::new(|d| d["artworks"][2]["id"] = "left".into()),
            vec!["artworks[2].id", "\"left\""],
        ),
        (
            "no-id",
            Box::new(|d| {
                d["artworks"][1].as_object_mut().unwrap().remove("id");
            }),
            vec!["artworks[1].id"],
        ),
        (
            "no-box",
            Box::new(|d| {
                d.as_object_mut().unwrap().remove("room");
            }),
            vec!["calculation_surfaces[0].plane", "room.box"],
        ),
        (
            "skew",
            Box::new(|d| {
                d["calculation_surfaces"][0]["plane"] = serde_json::json!({"rectangle": {
                    "corner": [0.0, 0.0, 1.0], "edge_u": [1.0, 0.0, 0.0], "edge_v": [1.0, 0.0, 1.0]
                }})
            }),
            vec!["calculation_surfaces[0].plane.rectangle.edge_v", "45.0°", "right angles"],
        ),
        (
            "whose-wall",
            Box::new(|d| {
                d["calculation_surfaces"][1]["plane"]["wall"]["artwork"] = "middle".into()
            }),
            vec!["calculation_surfaces[1].plane.wall.artwork", "middle"],
        ),
        (
            "partition",
            Box::new(|d| d["artworks"][1]["center"] = serde_json::json!([0.0, 1.6, 1.5])),
            vec!["calculation_surfaces[1].plane", "'centre' hangs 1.50 m", "rectangle"],
        ),
        (
            "fine",
            Box::new(|d| d["calculation_surfaces"][0]["spacing_m"] = 0.01.into()),
            vec!["calculation_surfaces[0].spacing_m", "at most 200"],
        ),
        (
            "same-name",
            Box::new(|d| d["calculation_surfaces"][1]["name"] = "floor".into()),
            vec!["calculation_surfaces[1].name", "floor"],
        ),
    ];
    for f in ["fixtures.json", "artworks"] {
        let from = common::scenes_dir().join(f);
        if from.is_dir() {
            std::os::unix::fs::symlink(&from, dir.path().join(f)).unwrap();
        } else {
            std::fs::copy(&from, dir.path().join(f)).unwrap();
        }
    }
    for (name, change, needles) in cases {
        let mut doc = base.clone();
        change(&mut doc);
        let path = dir.path().join(format!("{name}.scene.json"));
        std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
        let mut want = needles.clone();
        let file = format!("{name}.scene.json");
        want.push(&file);
        common::expect_error(&["lux", path.to_str().unwrap()], &want);
    }
}

/// The wall's board: each panel gives every work's figures and every surface's in
/// BOARD.json (equal to `vitrine lux`'s for its preset), names the works it does not show
/// under its figures, and draws each surface's field below the schedule.
#[test]
fn the_walls_board_gives_every_work_and_draws_every_surface() {
    use vitrine::board::{self, BoardOptions};
    let scene = Scene::load(&wall_path()).unwrap();
    let art = vitrine::rti::RtiFile::load(&common::scenes_dir().join("artworks/gilded-icon.ptm"))
        .unwrap();
    let presets = board::resolve_presets(&scene, &[], true).unwrap();
    let opts = BoardOptions {
        presets: presets.clone(),
        lighting: vitrine::relight::pipeline::Overrides {
            map_height: Some(16),
            method: Some(vitrine::relight::Method::Moments),
            ..Default::default()
        },
        page: (1600, 1131),
        date: "2026-12-22 10:00 UTC".into(),
        ..Default::default()
    };
    let b = board::build(&scene, &art, "gilded-icon.ptm", &opts, &|_, _, _| {}).unwrap();
    let sheet = board::draw::render(&b).unwrap();
    let json = serde_json::to_value(board::Sidecar::of(&b, &sheet)).unwrap();
    assert_eq!(json["artwork_id"], "left");
    let panels = json["panels"].as_array().unwrap();
    assert_eq!(panels.len(), presets.len());
    for (panel, preset) in panels.iter().zip(&presets) {
        let p = preset.as_deref();
        let lit = match p {
            Some(p) => scene.with_preset(p).unwrap(),
            None => scene.clone(),
        };
        let want = scene_lux_with(&lit, p, 5, 3, true, &mut RasterCache::default());
        let works = panel["artworks"].as_array().unwrap();
        assert_eq!(works.len(), 3, "{p:?}");
        for (w, a) in works.iter().zip(&want.artworks) {
            assert_eq!(w["id"], a.id.as_str());
            close(w["center_lux"].as_f64().unwrap(), a.lux.center_lux, 1e-9, &a.id);
            close(w["max_lux"].as_f64().unwrap(), a.lux.max_lux, 1e-9, &a.id);
            assert_eq!(w["passes"], a.lux.passes);
            assert!(w["verdict"].is_string() && w.get("annual_lux_hours").is_some());
        }
        let surfaces = panel["surfaces"].as_array().unwrap();
        assert_eq!(surfaces.len(), 2);
        for (s, t) in surfaces.iter().zip(&want.surfaces) {
            assert_eq!(s["name"], t.name.as_str());
            close(s["mean_lux"].as_f64().unwrap(), t.mean_lux, 1e-9, &t.name);
            close(s["max_lux"].as_f64().unwrap(), t.max_lux, 1e-9, &t.name);
            assert!(s.get("uniformity_min_mean").is_some());
        }
    }
    // Under each panel's figures, the works it does not show.
    let others: Vec<&str> = sheet
        .spans
        .iter()
        .filter(|s| s.text.starts_with("centre ") && s.text.contains(" · right "))
        .map(|s| s.text.as_str())
        .collect();
    assert_eq!(others.len(), presets.len(), "{others:?}");
    // 'centre only' puts the medium-responsivity centre work past its 50 lx: said so.
    assert!(others.iter().any(|t| t.contains(" lx OVER · right ")), "{others:?}");
    assert!(others.iter().any(|t| !t.contains("OVER")), "{others:?}");
    // The surfaces' section below the schedule, a caption per surface, its fields drawn.
    let find = |start: &str| {
        sheet.spans.iter().find(|s| s.text.starts_with(start)).unwrap_or_else(|| panic!("{start}"))
    };
    let schedule = find("Luminaire schedule");
    let heading = find("Calculation surfaces, lux (direct and one bounce");
    assert!(heading.baseline > schedule.baseline);
    let mut last = heading.baseline;
    for name in ["floor", "wall"] {
        let caption = find(&format!("{name}: false colour 0 …"));
        assert!(caption.baseline > last, "{name} below what comes before");
        last = caption.baseline;
        // Just below the caption, the first field: false colour, not the page's white.
        let (x0, y0) = (caption.x as usize + 20, caption.baseline as usize + 40);
        let coloured = (0..40)
            .flat_map(|dy| (0..40).map(move |dx| (x0 + dx, y0 + dy)))
            .filter(|&(x, y)| {
                let k = (y * sheet.width + x) * 3;
                sheet.rgb[k..k + 3] != [255, 255, 255]
            })
            .count();
        assert!(coloured > 1500, "{name}: the field is drawn ({coloured} of 1600)");
    }
    assert!(last < sheet.height as f64);
    let figures: Vec<&str> = sheet
        .spans
        .iter()
        .filter(|s| s.text.contains("lx, mean") && s.text.contains(", U0 "))
        .map(|s| s.text.as_str())
        .collect();
    assert_eq!(figures.len(), 2 * presets.len(), "{figures:?}");
}

/// `vitrine board --every-artwork`: a panel per work and preset, a row per work, each work
/// relit from its own capture (here a blue photograph for "right", the icon for the
/// others), each panel's figures those of its work in its preset, the schedule and the
/// surfaces once per preset; a work with no capture, or an unknown id, refused.
#[test]
fn a_board_of_every_work_has_a_panel_per_work_and_preset() {
    let dir = tempfile::tempdir().unwrap();
    let icon = common::scenes_dir().join("artworks/gilded-icon.ptm");
    let blue = dir.path().join("blue.png");
    image::RgbImage::from_pixel(48, 36, image::Rgb([30, 60, 200])).save(&blue).unwrap();
    let mut doc: Value = serde_json::from_slice(&std::fs::read(wall_path()).unwrap()).unwrap();
    let works = doc["artworks"].as_array_mut().unwrap();
    for w in works.iter_mut() {
        w["rti"] = Value::from(icon.to_str().unwrap());
    }
    works[2]["rti"] = Value::from(blue.to_str().unwrap());
    let scene_path = dir.path().join("wall.scene.json");
    std::fs::write(&scene_path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    // The fixture library beside it, its photometry where the library says.
    common::copy_fixture_library(dir.path());
    let out = dir.path().join("works.png");
    let presets = ["exhibition", "centre only"];
    let (code, _, err) = common::run_vitrine(&[
        "board",
        scene_path.to_str().unwrap(),
        "--every-artwork",
        "--presets",
        &presets.join(","),
        "--map-height",
        "16",
        "--count",
        "32",
        "--page",
        "1600x1131",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("right · centre only"), "the summary names work and preset: {err}");
    let json: Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("works.json")).unwrap()).unwrap();
    let shown: Vec<&str> =
        json["works"].as_array().unwrap().iter().map(|w| w["id"].as_str().unwrap()).collect();
    assert_eq!(shown, ["left", "centre", "right"]);
    assert_eq!(json["works"][2]["artwork"], "blue.png");
    assert_eq!(json["works"][0]["artwork"], "gilded-icon.ptm");
    let panels = json["panels"].as_array().unwrap();
    assert_eq!(panels.len(), 6);
    let scene = Scene::load(&scene_path).unwrap();
    let img = image::open(&out).unwrap().to_rgb8();
    for (k, panel) in panels.iter().enumerate() {
        let (id, preset) = (shown[k / 2], presets[k % 2]);
        assert_eq!(
            (panel["artwork_id"].as_str(), panel["preset"].as_str()),
            (Some(id), Some(preset))
        );
        // Its figures are its work's in its preset.
        let all = every_work(&scene, Some(preset));
        let (_, want) = all.iter().find(|(w, _)| w == id).unwrap();
        close(panel["center_lux"].as_f64().unwrap(), want.center_lux, 1e-9, id);
        close(panel["max_lux"].as_f64().unwrap(), want.max_lux, 1e-9, id);
        assert_eq!(panel["passes"], want.passes, "{id} {preset}");
        // A row per work: the presets side by side, the works one under the other.
        let r = |p: &Value, i: usize| p["panel_rect"][i].as_u64().unwrap();
        if k % 2 == 1 {
            assert_eq!(r(panel, 1), r(&panels[k - 1], 1), "{id}: one row");
            assert!(r(panel, 0) > r(&panels[k - 1], 0));
        } else if k > 0 {
            assert!(r(panel, 1) > r(&panels[k - 1], 1), "{id} below the work before");
        }
        // Each relit from its own capture: the blue photograph blue, the gilded icon warm.
        let rect = &panel["image_rect"];
        let (mut red, mut bluish) = (0f64, 0f64);
        let at = |i: usize| rect[i].as_u64().unwrap() as u32;
        for y in at(1)..at(1) + at(3) {
            for x in at(0)..at(0) + at(2) {
                let p = img.get_pixel(x, y).0;
                red += p[0] as f64;
                bluish += p[2] as f64;
            }
        }
        if id == "right" {
            assert!(bluish > 1.5 * red, "{id} {preset}: the photograph ({red} red, {bluish} blue)");
        } else if preset == "exhibition" || id == "centre" {
            assert!(red > bluish, "{id} {preset}: the icon ({red} red, {bluish} blue)");
        }
    }
    // The centre work's panel in "centre only" is lit far brighter than its neighbours'.
    let centre = |k: usize| panels[k]["center_lux"].as_f64().unwrap();
    assert!(centre(3) > 10.0 * centre(1).max(centre(5)));
    // The schedule and the surfaces are per preset, not per panel.
    for row in json["schedule"].as_array().unwrap() {
        assert_eq!(row["dimming"].as_array().unwrap().len(), presets.len(), "{row}");
    }
    // Refused: a work with no capture (with its place), an unknown id, a work named twice.
    let works = doc["artworks"].as_array_mut().unwrap();
    works[1].as_object_mut().unwrap().remove("rti");
    std::fs::write(&scene_path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    let s = scene_path.to_str().unwrap();
    let o = out.to_str().unwrap();
    common::expect_error(
        &["board", s, "--every-artwork", "--all", "-o", o],
        &["artworks[1].rti", "'centre' names no RTI", "--artworks"],
    );
    common::expect_error(
        &["board", s, "--artworks", "left,nope", "--all", "-o", o],
        &["no such artwork", "left, centre, right"],
    );
    common::expect_error(
        &["board", s, "--artworks", "left,left", "--all", "-o", o],
        &["'left' is named twice"],
    );
}
