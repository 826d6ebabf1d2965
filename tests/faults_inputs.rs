//! Issue 16 ('faults'), the parsers: every input value finite and in range or refused with
//! its file and place named in one line; glTF traversal bounded; what an import drops is
//! said. Each test builds its hostile input here (tiny glTF, RGBE, IES, HSH, LIGHTS.json).
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::path::{Path, PathBuf};

use common::expect_error;
use glam::DVec3;
use vitrine::scene::gltf_import::{import, ArtworkPlacement};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

// ---------------------------------------------------------------- environment maps

/// A flat (uncompressed) 2x1 Radiance RGBE map of the given pixels.
fn rgbe(pixels: [[u8; 4]; 2]) -> Vec<u8> {
    let mut b = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 2\n".to_vec();
    for p in pixels {
        b.extend_from_slice(&p);
    }
    b
}

/// The largest RGBE exponent decodes to 255 · 2¹¹⁹ ≈ 1.7e38, finite in f32 but overflowing
/// as soon as it is summed or scaled: refused, naming the map and the texel.
#[test]
fn rgbe_texels_at_the_largest_exponent_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = write(dir.path(), "bright.hdr", rgbe([[128, 128, 128, 129], [255, 255, 255, 255]]));
    expect_error(&["sh", s(&map)], &["bright.hdr", "texel (1, 0)", "1e30"]);
    // A sane map of the same shape is read.
    let ok = write(dir.path(), "ok.hdr", rgbe([[128, 128, 128, 129], [128, 64, 32, 140]]));
    let (code, _, err) = common::run_vitrine(&["sh", s(&ok)]);
    assert_eq!(code, 0, "{err}");
}

// ---------------------------------------------------------------- LIGHTS.json

fn lights_json(direction: &str, rgb: &str) -> String {
    format!(
        r#"{{"method": "median-cut", "count_requested": 1, "min_angle_deg": 0.0,
        "normal": [0.0, 0.0, 1.0], "map_integral_rgb": [1.0, 1.0, 1.0],
        "map_illuminance_rgb": [1.0, 1.0, 1.0], "map_illuminance_lux": 1.0,
        "lights_illuminance_rgb": [1.0, 1.0, 1.0], "lights_illuminance_lux": 1.0,
        "lights": [
          {{"direction": [0.0, 0.0, 1.0], "rgb": [1.0, 1.0, 1.0], "solid_angle_sr": 0.1, "angular_width_deg": 20.5}},
          {{"direction": {direction}, "rgb": {rgb}, "solid_angle_sr": 0.1, "angular_width_deg": 20.5}}
        ]}}"#
    )
}

/// Zero, overflowing (1e308: its length is infinite) or non-finite directions and negative
/// colours are refused, naming the file, the light and the field.
#[test]
fn lights_json_with_bad_directions_or_colours_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let art = common::scenes_dir().join("artworks/gilded-icon.ptm");
    let out = dir.path().join("out.exr");
    for (name, direction, rgb, field) in [
        ("zero.json", "[0.0, 0.0, 0.0]", "[1.0, 1.0, 1.0]", "lights[1].direction"),
        ("huge.json", "[1e308, 0.0, 0.0]", "[1.0, 1.0, 1.0]", "lights[1].direction"),
        ("negative.json", "[0.0, 0.6, 0.8]", "[1.0, -0.5, 1.0]", "lights[1].rgb"),
        ("bright.json", "[0.0, 0.6, 0.8]", "[1e300, 1.0, 1.0]", "lights[1].rgb"),
    ] {
        let p = write(dir.path(), name, lights_json(direction, rgb));
        expect_error(&["relight", s(&art), "--lights", s(&p), "-o", s(&out)], &[name, field]);
        assert!(!out.exists(), "{name}: an output was written");
    }
    // The same file with sane values relights.
    let p = write(dir.path(), "ok.json", lights_json("[0.0, 0.6, 0.8]", "[1.0, 0.5, 1.0]"));
    let (code, _, err) =
        common::run_vitrine(&["relight", s(&art), "--lights", s(&p), "-o", s(&out)]);
    assert_eq!(code, 0, "{err}");
}

// ---------------------------------------------------------------- scene JSON

/// JSON followed by anything but whitespace is refused (line and column named), so that
/// `preset` cannot rewrite the file and drop what followed.
#[test]
fn scene_json_with_trailing_data_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::default_scene_copy(dir.path());
    let mut text = std::fs::read_to_string(&scene).unwrap();
    let lines = text.lines().count() + 1;
    text.push_str("{\"name\": \"my notes\"}\n");
    std::fs::write(&scene, &text).unwrap();
    let name = scene.file_name().unwrap().to_str().unwrap();
    let at = format!("line {lines} column 1");
    expect_error(&["lux", s(&scene)], &[name, &at, "trailing"]);
    expect_error(&["preset", s(&scene), "evening", "--set", "spot-left=off"], &[name, &at]);
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), text, "preset rewrote the file");
}

fn scene_json(track_position: &str, area_vertices: &str) -> String {
    format!(
        r#"{{"name": "t",
        "artwork": {{"center": [0.0, 1.5, 0.0], "normal": [0.0, 0.0, 1.0], "up": [0.0, 1.0, 0.0],
                    "width_m": 1.0, "height_m": 1.0, "conservation": "medium",
                    "display_hours_per_year": 2500.0}},
        "fixtures": [
          {{"id": "spot", "name": "spot", "light": {{"track": {{"position": {track_position},
            "aim": {{"point": [0.0, 1.5, 0.0]}}, "aperture_diameter_m": 0.05,
            "photometry": {{"isotropic_cd": 100.0}}}}}}}},
          {{"id": "panel", "name": "panel", "light": {{"area": {{
            "shape": {{"polygon": {{"vertices": {area_vertices}}}}},
            "center": [0.0, 3.0, 1.0], "normal": [0.0, -1.0, 0.0], "up": [0.0, 0.0, 1.0],
            "emission": {{"luminance_nits": 100.0}}}}}}}}
        ]}}"#
    )
}

const GOOD_PANEL: &str = "[[0.0, 3.0, 0.0], [1.0, 3.0, 0.0], [0.0, 3.0, 1.0]]";

/// A light at 1e300 m is refused for its position (the stated range), not told that its
/// aim point equals its position.
#[test]
fn coordinates_beyond_the_stated_range_are_refused_for_themselves() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "far.scene.json", scene_json("[1e300, 3.0, 1.0]", GOOD_PANEL));
    expect_error(
        &["lux", s(&p)],
        &["far.scene.json", "fixtures[0].light.track.position[0]", "1e6"],
    );
    let ok = write(dir.path(), "ok.scene.json", scene_json("[0.0, 3.0, 1.0]", GOOD_PANEL));
    let (code, _, err) = common::run_vitrine(&["lux", s(&ok)]);
    assert_eq!(code, 0, "{err}");
}

/// Collinear polygon vertices are told the polygon has no area, not that the normal is
/// wrong.
#[test]
fn collinear_polygon_vertices_are_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let line = "[[0.0, 3.0, 0.0], [1.0, 3.0, 0.0], [2.0, 3.0, 0.0]]";
    let p = write(dir.path(), "line.scene.json", scene_json("[0.0, 3.0, 1.0]", line));
    expect_error(
        &["lux", s(&p)],
        &["line.scene.json", "fixtures[1].light.area.shape.polygon.vertices", "collinear"],
    );
}

/// An empty preset name is refused before anything is saved.
#[test]
fn an_empty_preset_name_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::default_scene_copy(dir.path());
    let before = std::fs::read(&scene).unwrap();
    for name in ["", "  "] {
        expect_error(
            &["preset", s(&scene), name, "--set", "spot-left=off"],
            &["a-small-gallery.scene.json", "presets[", ".name"],
        );
    }
    assert_eq!(std::fs::read(&scene).unwrap(), before);
}

// ---------------------------------------------------------------- IES

/// A header whose counts disagree with its table (3 vertical angles said, 5 given) is
/// refused naming the counts and what the file holds, not misread.
#[test]
fn ies_counts_that_disagree_with_the_table_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    // 5 vertical angles and 5 candela values, but the header says 3.
    let ies = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 10\n\
               0 22.5 45 67.5 90\n0\n1000 800 500 200 0\n";
    write(dir.path(), "spot.ies", ies);
    let scene = scene_json("[0.0, 3.0, 1.0]", GOOD_PANEL).replace(
        r#""photometry": {"isotropic_cd": 100.0}"#,
        r#""photometry": {"ies": "spot.ies"}"#,
    );
    let p = write(dir.path(), "ies.scene.json", scene);
    expect_error(
        &["lux", s(&p)],
        &["ies.scene.json", "spot.ies", "3 vertical", "1 horizontal", "disagree"],
    );
}

/// A folder where a scene names a file is called a folder, not "not found".
#[test]
fn a_folder_named_as_a_scene_file_is_called_a_folder() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("spot.ies")).unwrap();
    let scene = scene_json("[0.0, 3.0, 1.0]", GOOD_PANEL).replace(
        r#""photometry": {"isotropic_cd": 100.0}"#,
        r#""photometry": {"ies": "spot.ies"}"#,
    );
    let p = write(dir.path(), "ies.scene.json", scene);
    let (_, _, err) = common::run_vitrine(&["lux", s(&p)]);
    assert!(!err.contains("not found"), "{err}");
    expect_error(&["lux", s(&p)], &["ies.scene.json", "photometry", "spot.ies", "is a folder"]);
}

// ---------------------------------------------------------------- HSH

/// Basis types other than RTIBuilder's 2 are refused, naming the type and what is read.
#[test]
fn hsh_files_of_an_unknown_basis_type_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = b"#HSH1.2\n3\n1 1 3\n4 9 1\n".to_vec();
    for v in [1.0f32, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&[128; 12]);
    let p = write(dir.path(), "odd.rti", &b);
    expect_error(&["info", s(&p)], &["odd.rti", "basis type", "9", "2"]);
}

// ---------------------------------------------------------------- glTF

fn gltf_file(dir: &Path, json: serde_json::Value) -> PathBuf {
    write(dir, "room.gltf", serde_json::to_vec(&json).unwrap())
}

fn import_args<'a>(gltf: &'a Path, out: &'a Path) -> [&'a str; 4] {
    ["import", s(gltf), "-o", s(out)]
}

fn with_nodes(nodes: serde_json::Value, roots: serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 10.0}]}},
        "nodes": nodes,
        "scenes": [{"nodes": roots}]
    })
}

/// A node that is its own child, nodes forming a cycle, a node with two parents and a
/// hierarchy deeper than the bound are refused (today they grow memory to gigabytes).
#[test]
fn gltf_node_cycles_and_depth_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.scene.json");
    let own = with_nodes(serde_json::json!([{"name": "loop", "children": [0]}]), [0].into());
    expect_error(
        &import_args(&gltf_file(dir.path(), own), &out),
        &["room.gltf", "'loop' (index 0)", "cycle"],
    );
    let pair = with_nodes(
        serde_json::json!([{"name": "a", "children": [1]}, {"name": "b", "children": [0]}]),
        [0].into(),
    );
    expect_error(
        &import_args(&gltf_file(dir.path(), pair), &out),
        &["room.gltf", "(index 0)", "cycle"],
    );
    // A diamond: node 2 under both 0 and 1 (glTF nodes form trees).
    let diamond = with_nodes(
        serde_json::json!([{"children": [1, 2]}, {"children": [2]}, {"name": "shared"}]),
        [0].into(),
    );
    expect_error(
        &import_args(&gltf_file(dir.path(), diamond), &out),
        &["room.gltf", "'shared' (index 2)", "parent"],
    );
    // A chain of 2 000 nodes, one under the other.
    let chain: Vec<serde_json::Value> = (0..2000)
        .map(|i| {
            if i < 1999 {
                serde_json::json!({"children": [i + 1]})
            } else {
                serde_json::json!({})
            }
        })
        .collect();
    expect_error(
        &import_args(&gltf_file(dir.path(), with_nodes(chain.into(), [0].into())), &out),
        &["room.gltf", "deeper than"],
    );
    assert!(!out.exists());
}

/// `asset.version` 1.0 is refused with the fix; `{}` is said to be no glTF 2.0 (no asset),
/// not "failed to fill whole buffer".
#[test]
fn gltf_versions_and_files_without_an_asset_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.scene.json");
    let mut v1 = with_nodes(serde_json::json!([{"name": "n"}]), [0].into());
    v1["asset"]["version"] = "1.0".into();
    expect_error(
        &import_args(&gltf_file(dir.path(), v1), &out),
        &["room.gltf", "asset.version", "1.0", "re-export as glTF 2.0"],
    );
    let empty = write(dir.path(), "empty.gltf", "{}");
    expect_error(&import_args(&empty, &out), &["empty.gltf", "not a glTF 2.0 file", "no asset"]);
    let junk = write(dir.path(), "junk.gltf", "[]");
    expect_error(&import_args(&junk, &out), &["junk.gltf", "not a glTF 2.0 file"]);
    assert!(!out.exists());
}

/// A zero (or otherwise non-unit) quaternion, a non-finite or out-of-range translation and
/// a light the scene cannot hold are refused naming the glTF node by name and index.
#[test]
fn gltf_node_errors_name_the_node() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.scene.json");
    let light = serde_json::json!({"KHR_lights_punctual": {"light": 0}});
    for (node, needle) in [
        (
            serde_json::json!({"name": "lamp", "rotation": [0.0, 0.0, 0.0, 0.0], "extensions": light}),
            "rotation",
        ),
        (
            serde_json::json!({"name": "lamp", "rotation": [0.0, 0.0, 0.0, 2.0], "extensions": light}),
            "unit quaternion",
        ),
        (
            serde_json::json!({"name": "lamp", "translation": [2e6, 0.0, 0.0], "extensions": light}),
            "1e6",
        ),
    ] {
        let g =
            with_nodes(serde_json::json!([{"name": "room", "children": [1]}, node]), [0].into());
        expect_error(
            &import_args(&gltf_file(dir.path(), g), &out),
            &["room.gltf", "node 'lamp' (index 1)", needle],
        );
    }
    // Beyond f32: the glTF reader refuses it, naming the line and column.
    let far = serde_json::json!({"name": "lamp", "translation": [1e300, 0.0, 0.0]});
    let g = with_nodes(serde_json::json!([far]), [0].into());
    expect_error(
        &import_args(&gltf_file(dir.path(), g), &out),
        &["room.gltf", "out of range at line 1"],
    );
    // A spot whose inner cone exceeds its outer cone.
    let mut g = with_nodes(serde_json::json!([{"name": "lamp", "extensions": light}]), [0].into());
    g["extensions"]["KHR_lights_punctual"]["lights"][0] = serde_json::json!({"type": "spot", "intensity": 10.0, "spot": {"innerConeAngle": 0.6, "outerConeAngle": 0.5}});
    expect_error(
        &import_args(&gltf_file(dir.path(), g), &out),
        &["room.gltf", "node 'lamp' (index 0)", "cone"],
    );
    // An artwork node with a negative width in its extras.
    let g = with_nodes(
        serde_json::json!([{"name": "painting", "extras": {"vitrine": {"role": "artwork", "width_m": -1.0, "height_m": 1.0}}}]),
        [0].into(),
    );
    expect_error(
        &import_args(&gltf_file(dir.path(), g), &out),
        &["room.gltf", "node 'painting' (index 0)", "width_m"],
    );
    assert!(!out.exists());
}

/// An emissive mesh in a glTF of its own: `positions` (f32 xyz) in `mesh.bin`, the
/// accessor's `count` as given.
fn emissive_gltf(dir: &Path, positions: &[[f32; 3]], count: usize) -> PathBuf {
    let bytes: Vec<u8> = positions.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    write(dir, "mesh.bin", &bytes);
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": bytes.len(), "uri": "mesh.bin"}],
        "bufferViews": [{"buffer": 0, "byteLength": bytes.len()}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3",
                       "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]}],
        "materials": [{"emissiveFactor": [1.0, 1.0, 1.0]}],
        "meshes": [{"name": "panel", "primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
        "nodes": [{"name": "glow", "mesh": 0}],
        "scenes": [{"nodes": [0]}]
    });
    write(dir, "glow.gltf", serde_json::to_vec(&json).unwrap())
}

fn notes_of(path: &Path) -> (usize, Vec<String>) {
    let imported =
        import(path, ArtworkPlacement { center: DVec3::ZERO, normal: DVec3::Y }).unwrap();
    let areas = imported
        .document
        .fixtures
        .iter()
        .filter(|f| matches!(f.light, vitrine::scene::document::LightFile::Area(_)))
        .count();
    (areas, imported.notes)
}

/// Emissive triangles with NaN, degenerate, too many or out-of-range vertices are dropped
/// with a note naming the node and the mesh and saying why.
#[test]
fn dropped_emissive_geometry_is_noted() {
    let dir = tempfile::tempdir().unwrap();
    let good = [[0.0, 3.0, 0.0], [1.0, 3.0, 0.0], [0.0, 3.0, 1.0]];
    let (areas, notes) = notes_of(&emissive_gltf(dir.path(), &good, 3));
    assert_eq!(areas, 1, "{notes:?}");
    let cases: [(&str, Vec<[f32; 3]>, usize); 4] = [
        ("non-finite", vec![[f32::NAN, 3.0, 0.0], [1.0, 3.0, 0.0], [0.0, 3.0, 1.0]], 3),
        ("degenerate", vec![[0.0, 3.0, 0.0], [1.0, 3.0, 0.0], [2.0, 3.0, 0.0]], 3),
        ("count", good.to_vec(), 3_000_000_000),
        ("1e6", vec![[0.0, 3.0, 0.0], [1e7, 3.0, 0.0], [0.0, 3.0, 1.0]], 3),
    ];
    for (why, positions, count) in cases {
        let (areas, notes) = notes_of(&emissive_gltf(dir.path(), &positions, count));
        assert_eq!(areas, 0, "{why}: {notes:?}");
        assert!(
            notes.iter().any(|n| n.contains("glow") && n.contains("panel") && n.contains(why)),
            "{why}: {notes:?}"
        );
    }
}

/// Files that made the gltf crate panic or read without end (found by fuzzing and by
/// reading its importer): a primitive naming an accessor the file lacks is refused naming
/// the attribute; a buffer URI whose escapes are not UTF-8, or that names a device rather
/// than a file, drops the geometry with a note instead of panicking or reading forever.
#[test]
fn gltf_files_that_crashed_the_reader_are_refused_or_noted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.scene.json");
    let missing = serde_json::json!({
        "asset": {"version": "2.0"},
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}]
    });
    let p = gltf_file(dir.path(), missing);
    expect_error(
        &import_args(&p, &out),
        &["room.gltf", "meshes[0].primitives[0].attributes.POSITION", "accessor 0", "0 accessors"],
    );
    assert!(!out.exists());
    // A GLB whose declared length is shorter than its own header (the crate's subtraction
    // overflowed).
    let mut glb = b"glTF".to_vec();
    glb.extend(2u32.to_le_bytes());
    glb.extend(4u32.to_le_bytes());
    glb.extend([0u8; 16]);
    let p = write(dir.path(), "short.glb", &glb);
    expect_error(&import_args(&p, &out), &["short.glb", "GLB header", "4 bytes"]);
    for (uri, why) in [("%FF.bin", "not UTF-8"), ("/dev/zero", "not a regular file")] {
        let json = serde_json::json!({
            "asset": {"version": "2.0"},
            "buffers": [{"byteLength": 36, "uri": uri}],
            "bufferViews": [{"buffer": 0, "byteLength": 36}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                           "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]}],
            "materials": [{"emissiveFactor": [1.0, 1.0, 1.0]}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
            "nodes": [{"name": "glow", "mesh": 0}],
            "scenes": [{"nodes": [0]}]
        });
        let (areas, notes) = notes_of(&gltf_file(dir.path(), json));
        assert_eq!(areas, 0, "{uri}: {notes:?}");
        assert!(
            notes.iter().any(|n| n.contains("buffers unreadable") && n.contains(why)),
            "{notes:?}"
        );
    }
}
