//! glTF import: the real KHR_lights_punctual files in ../shared/data/lighting/gltf import,
//! and each light's illuminance follows the inverse-square law.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use glam::DVec3;
use vitrine::scene::document::{AimFile, LightFile};
use vitrine::scene::gltf_import::{import, ArtworkPlacement};
use vitrine::scene::lux::fixture_illuminance;
use vitrine::scene::Scene;

/// For every light: the artwork placed on the light's axis at d = 1, 2, 3 m, facing it,
/// gets E = I/d² (point, spot: 450 cd) or E = E⊥ (directional: 20 000 lx).
#[test]
fn real_gltf_lights_follow_the_inverse_square_law() {
    for (rel, lights) in [
        ("lighting/gltf/atteneder_Lights/Spot/LightsSpot.gltf", 3),
        ("lighting/gltf/atteneder_Lights/Point/LightsPoint.gltf", 3),
        ("lighting/gltf/atteneder_Lights/Directional/LightsDirectional.gltf", 1),
    ] {
        let Some(path) = common::shared_data(rel) else { return };
        let first =
            import(&path, ArtworkPlacement { center: DVec3::ZERO, normal: DVec3::Y }).unwrap();
        assert_eq!(first.document.fixtures.len(), lights, "{rel}");
        assert!(first.notes.iter().any(|n| n.contains("no artwork node")), "{:?}", first.notes);
        for (k, f) in first.document.fixtures.iter().enumerate() {
            match &f.light {
                LightFile::Track(t) => {
                    let AimFile::Direction(aim) = t.aim else { panic!("aim") };
                    let (pos, aim) = (DVec3::from(t.position), DVec3::from(aim));
                    for d in [1.0, 2.0, 3.0] {
                        let placement = ArtworkPlacement { center: pos + aim * d, normal: -aim };
                        let doc = import(&path, placement).unwrap().document;
                        let scene =
                            Scene::from_document(&path.with_extension("scene.json"), doc).unwrap();
                        let fx = &scene.fixtures[k];
                        let e = fixture_illuminance(fx, scene.artwork.center, scene.artwork.normal);
                        let want = 450.0 / (d * d);
                        assert!(
                            (e - want).abs() < 1e-9 * want,
                            "{rel} {}: {e} vs {want} at {d} m",
                            f.name
                        );
                    }
                }
                LightFile::Distant(dl) => {
                    let dir = DVec3::from(dl.direction);
                    let placement = ArtworkPlacement { center: DVec3::ZERO, normal: -dir };
                    let doc = import(&path, placement).unwrap().document;
                    let scene =
                        Scene::from_document(&path.with_extension("scene.json"), doc).unwrap();
                    let e = fixture_illuminance(
                        &scene.fixtures[k],
                        scene.artwork.center,
                        scene.artwork.normal,
                    );
                    assert!((e - 20_000.0).abs() < 1e-9 * 20_000.0, "{e}");
                    // The sun node shines down its local −Z: mostly downward here.
                    assert!(dir.y < -0.5, "{dir}");
                }
                other => panic!("{rel}: unexpected {other:?}"),
            }
        }
    }
}

#[test]
fn import_command_writes_a_loadable_scene_and_lists_what_it_dropped() {
    let Some(path) = common::shared_data("lighting/gltf/atteneder_Lights/Spot/LightsSpot.gltf")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spots.scene.json");
    let (code, _, err) = common::run_vitrine(&[
        "import",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--artwork-at",
        "2,0,0",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("range 40 m ignored"), "{err}");
    assert!(err.contains("approximated by a beam"), "{err}");
    let scene = Scene::load(&out).unwrap();
    assert_eq!(scene.fixtures.len(), 3);
    // SpotRed hangs 5 m above (2, 0, 0) pointing straight down: 450 cd / 25 m².
    let (code, json, _) = common::run_vitrine(&["lux", out.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let red = v["per_fixture"].as_array().unwrap().iter().find(|f| f["name"] == "SpotRed").unwrap();
    assert!((red["center_lux"].as_f64().unwrap() - 18.0).abs() < 1e-6, "{red}");
}

/// A glTF written here with what the real files lack: an emissive triangle (with
/// KHR_materials_emissive_strength), an artwork node with extras, a skylight node, an
/// EXT_lights_ies profile and a parent transform.
#[test]
fn emissive_artwork_skylight_and_ies_nodes_import() {
    let Some(ies) = common::shared_data("lighting/ies/renderpipeline/tight_focused.ies") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(&ies, dir.path().join("spot.ies")).unwrap();
    // One triangle in the plane y = 3, counter-clockwise seen from below (front faces −Y).
    let verts: [[f32; 3]; 3] = [[0.0, 3.0, 0.0], [1.0, 3.0, 0.0], [0.0, 3.0, 1.0]];
    let bytes: Vec<u8> = verts.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(dir.path().join("tri.bin"), &bytes).unwrap();
    let uri = "tri.bin";
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength", "EXT_lights_ies"],
        "extensions": {
            "KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 100.0}]},
            "EXT_lights_ies": {"lights": [{"uri": "spot.ies"}]}
        },
        "buffers": [{"byteLength": 36, "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 3.0, 0.0], "max": [1.0, 3.0, 1.0]}],
        "materials": [{"emissiveFactor": [1.0, 1.0, 1.0], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 400.0}}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
        "nodes": [
            {"name": "room", "translation": [0.0, 0.0, 0.0], "children": [1, 2, 3, 4]},
            {"name": "glow", "mesh": 0},
            {"name": "painting", "translation": [0.3, 1.5, -0.5], "extras": {"vitrine": {"role": "artwork", "width_m": 0.6, "height_m": 0.4}}},
            {"name": "roof", "translation": [0.0, 3.0, 2.0], "rotation": [std::f64::consts::FRAC_1_SQRT_2, 0.0, 0.0, std::f64::consts::FRAC_1_SQRT_2], "extras": {"vitrine": {"role": "skylight", "width_m": 1.0, "height_m": 1.0}}},
            {"name": "ies-spot", "translation": [0.3, 2.5, 1.2], "extensions": {"KHR_lights_punctual": {"light": 0}, "EXT_lights_ies": {"light": 0}}}
        ],
        "scenes": [{"nodes": [0]}],
        "scene": 0
    });
    let path = dir.path().join("room.gltf");
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let imported =
        import(&path, ArtworkPlacement { center: DVec3::ZERO, normal: DVec3::Y }).unwrap();
    let doc = &imported.document;
    assert_eq!(doc.artwork_file(0).unwrap().center, [0.3, 1.5, -0.5]);
    assert_eq!(doc.artwork_file(0).unwrap().normal, [0.0, 0.0, 1.0]);
    assert_eq!(
        (doc.artwork_file(0).unwrap().width_m, doc.artwork_file(0).unwrap().height_m),
        (0.6, 0.4)
    );
    let kinds: Vec<&str> = doc
        .fixtures
        .iter()
        .map(|f| match f.light {
            LightFile::Track(_) => "track",
            LightFile::Area(_) => "area",
            LightFile::Skylight(_) => "skylight",
            LightFile::Distant(_) => "distant",
        })
        .collect();
    assert_eq!(kinds.iter().filter(|k| **k == "area").count(), 1, "{kinds:?}");
    assert_eq!(kinds.iter().filter(|k| **k == "skylight").count(), 1, "{kinds:?}");
    assert_eq!(kinds.iter().filter(|k| **k == "track").count(), 1, "{kinds:?}");
    let scene = Scene::from_document(&dir.path().join("room.scene.json"), doc.clone()).unwrap();
    // The triangle: 400 cd/m², facing down (−Y), wholly in front of the artwork plane;
    // Lambert's formula evaluated here by hand.
    let area = scene.fixtures.iter().find(|f| f.id.starts_with("emissive")).unwrap();
    let p = scene.artwork.center;
    let n = scene.artwork.normal;
    let tri: Vec<DVec3> =
        verts.iter().map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)).collect();
    let mut sum = 0.0;
    for i in 0..3 {
        let (a, b) = (tri[i] - p, tri[(i + 1) % 3] - p);
        let c = a.cross(b);
        sum += c.length().atan2(a.dot(b)) * n.dot(c.normalize());
    }
    let want = 400.0 * 0.5 * sum.abs();
    let got = fixture_illuminance(area, p, n);
    assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
    // The IES profile replaced the point light's isotropic photometry.
    let spot = scene
        .fixtures
        .iter()
        .find(|f| matches!(f.light, vitrine::scene::model::Light::Track { .. }))
        .unwrap();
    let vitrine::scene::model::Light::Track { photometry, .. } = &spot.light else {
        unreachable!()
    };
    assert!(matches!(photometry, vitrine::scene::model::Photometry::Ies(_)));
}

/// The binary container: a .glb with the JSON and BIN chunks imports like its .gltf.
#[test]
fn glb_files_import() {
    let verts: [[f32; 3]; 3] = [[0.0, 3.0, 0.0], [1.0, 3.0, 0.0], [0.0, 3.0, 1.0]];
    let bin: Vec<u8> = verts.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 80.0}]}},
        "buffers": [{"byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 3.0, 0.0], "max": [1.0, 3.0, 1.0]}],
        "materials": [{"emissiveFactor": [0.5, 0.5, 0.5]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
        "nodes": [{"mesh": 0}, {"translation": [0.0, 2.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}],
        "scenes": [{"nodes": [0, 1]}]
    });
    let mut j = serde_json::to_vec(&json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut glb = Vec::new();
    let total = 12 + 8 + j.len() + 8 + bin.len();
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(j.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&j);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("room.glb");
    std::fs::write(&path, glb).unwrap();
    let imported =
        import(&path, ArtworkPlacement { center: DVec3::ZERO, normal: DVec3::Y }).unwrap();
    assert_eq!(imported.document.fixtures.len(), 2, "{:?}", imported.notes);
    let scene =
        Scene::from_document(&dir.path().join("room.scene.json"), imported.document).unwrap();
    // The isotropic point 2 m above the artwork: 80 cd / 4 m².
    let point = scene.fixtures.iter().find(|f| f.id.starts_with("light")).unwrap();
    let e = fixture_illuminance(point, scene.artwork.center, scene.artwork.normal);
    assert!((e - 20.0).abs() < 1e-9, "{e}");
}

/// Several artwork nodes become the scene's `artworks`, each by its node's name (a name
/// used twice made unique, a nameless one numbered), placed as their nodes say; a node with
/// a negative x scale holds a mirrored capture; the scene validates and lights every work.
#[test]
fn several_artwork_nodes_become_the_scenes_works() {
    let dir = tempfile::tempdir().unwrap();
    let work = |name: Option<&str>, x: f64, scale: [f64; 3]| {
        let mut n = serde_json::json!({
            "translation": [x, 1.5, 0.0],
            "scale": scale,
            "extras": {"vitrine": {"role": "artwork", "width_m": 0.5, "height_m": 0.4}}
        });
        if let Some(name) = name {
            n["name"] = name.into();
        }
        n
    };
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 100.0}]}},
        "nodes": [
            work(Some("left"), -1.0, [1.0, 1.0, 1.0]),
            work(Some("left"), 0.0, [-1.0, 1.0, 1.0]),
            work(None, 1.0, [1.0, 1.0, 1.0]),
            {"name": "lamp", "translation": [0.0, 2.8, 1.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}
        ],
        "scenes": [{"nodes": [0, 1, 2, 3]}],
        "scene": 0
    });
    let path = dir.path().join("wall.gltf");
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let imported =
        import(&path, ArtworkPlacement { center: DVec3::ZERO, normal: DVec3::Z }).unwrap();
    assert!(!imported.artwork_placed);
    let doc = &imported.document;
    assert!(doc.artwork.is_none());
    let ids: Vec<&str> = doc.artworks.iter().map(|a| a.id.as_deref().unwrap()).collect();
    assert_eq!(ids, ["left", "left-2", "artwork-3"]);
    let xs: Vec<f64> = doc.artworks.iter().map(|a| a.center[0]).collect();
    assert_eq!(xs, [-1.0, 0.0, 1.0]);
    let mirrored: Vec<bool> = doc.artworks.iter().map(|a| a.mirrored).collect();
    assert_eq!(mirrored, [false, true, false]);
    for a in &doc.artworks {
        assert_eq!(
            (a.normal, a.up, a.width_m, a.height_m),
            ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], 0.5, 0.4)
        );
    }
    let scene = Scene::from_document(&dir.path().join("wall.scene.json"), doc.clone()).unwrap();
    assert_eq!(scene.artworks.len(), 3);
    assert!(scene.artworks[1].right.x < 0.0, "the mirrored work's x runs left");
    // Every work is lit by the lamp, the middle one (straight below it) the most.
    let lux: Vec<f64> = (0..3)
        .map(|i| {
            vitrine::scene::lux::lux_report(&scene.with_artwork_index(i), None, 3, 3).center_lux
        })
        .collect();
    assert!(lux[1] > lux[0] && lux[1] > lux[2] && lux[0] > 0.0, "{lux:?}");
}
