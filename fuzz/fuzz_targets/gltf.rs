//! glTF import (`vitrine import`): any bytes as a `.gltf` or `.glb` give a scene document or
//! an error, never a panic, a hang or a huge allocation (node cycles, deep trees, huge
//! counts); what imports and validates gives finite illuminance at the artwork.
#![no_main]
use libfuzzer_sys::fuzz_target;
use vitrine::scene::gltf_import::{import_bytes, ArtworkPlacement};
use vitrine::scene::Scene;

fuzz_target!(|data: &[u8]| {
    // The first byte picks the container; files the glTF names resolve in a folder that
    // does not exist, so they are never read.
    let Some((&kind, bytes)) = data.split_first() else { return };
    let ext = if kind % 2 == 0 { "gltf" } else { "glb" };
    let path = std::path::PathBuf::from(format!("/nonexistent-vitrine-fuzz/room.{ext}"));
    let placement =
        ArtworkPlacement { center: glam::DVec3::new(0.0, 1.5, 0.0), normal: glam::DVec3::Z };
    let Ok(imported) = import_bytes(&path, bytes, placement) else { return };
    assert!(imported.notes.iter().all(|n| !n.is_empty()));
    if let Ok(scene) = Scene::from_document(&path, imported.document) {
        let lux = vitrine::scene::lux::illuminance(&scene, scene.artwork.center);
        assert!(lux.is_finite() && lux >= 0.0, "{lux}");
    }
});
