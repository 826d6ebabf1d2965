//! glTF import (`vitrine import`): any bytes as a `.gltf` or `.glb` give a scene document or
//! an error, never a panic, a hang or a huge allocation (node cycles, deep trees, huge
//! counts); what imports and validates gives finite illuminance at the artwork.
#![no_main]
use libfuzzer_sys::fuzz_target;
use vitrine::scene::gltf_import::{import, ArtworkPlacement};
use vitrine::scene::Scene;

fuzz_target!(|data: &[u8]| {
    // The importer reads a path (buffers and IES files resolve beside it): one scratch
    // file per process, its extension picked by the first byte.
    let Some((&kind, bytes)) = data.split_first() else { return };
    let ext = if kind % 2 == 0 { "gltf" } else { "glb" };
    let dir = std::env::temp_dir().join(format!("vitrine-fuzz-gltf-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("room.{ext}"));
    if std::fs::write(&path, bytes).is_err() {
        return;
    }
    let placement =
        ArtworkPlacement { center: glam::DVec3::new(0.0, 1.5, 0.0), normal: glam::DVec3::Z };
    let Ok(imported) = import(&path, placement) else { return };
    assert!(imported.notes.iter().all(|n| !n.is_empty()));
    if let Ok(scene) = Scene::from_document(&path, imported.document) {
        let lux = vitrine::scene::lux::illuminance(&scene, scene.artwork.center);
        assert!(lux.is_finite() && lux >= 0.0, "{lux}");
    }
});
