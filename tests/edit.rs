//! The document being edited (`vitrine::scene::edit`) without a window: the rules the app
//! relies on, tested without the `app` feature (`cargo test --no-default-features --test
//! edit`). The app driving the same editor through its UI is in `tests/app.rs`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use vitrine::scene::edit::{Editor, PaletteItem};

/// The editor without a window: presets take on/dim/aim edits, the layout takes moves,
/// one gesture is one undo step, every palette kind (and an IES fixture) validates and
/// lights, deleting a fixture leaves no preset entry behind, and saves are whole.
#[test]
fn editor_presets_undo_palette_and_saves() {
    let dir = tempfile::tempdir().unwrap();
    let path = common::default_scene_copy(dir.path());
    let mut ed = Editor::open(&path).unwrap();
    let left = ed.index_of("spot-left").unwrap();
    // As saved, dimming edits the layout.
    ed.checkpoint("dim");
    ed.set_dimming(left, 0.5);
    ed.checkpoint("dim"); // the same gesture: no new step
    ed.set_dimming(left, 0.25);
    ed.end_gesture();
    assert_eq!(ed.undo_depth(), 1);
    assert_eq!(ed.doc.fixtures[left].dimming, 0.25);
    // Under a preset it edits the preset only.
    ed.checkpoint("preset");
    ed.preset = Some("full".into());
    ed.end_gesture();
    assert_eq!(ed.dimming(left), 1.0, "the 'full' preset sets 1.0");
    ed.checkpoint("dim full");
    ed.set_dimming(left, 0.8);
    ed.set_on(ed.index_of("spot-right").unwrap(), false);
    ed.end_gesture();
    assert_eq!(ed.dimming(left), 0.8);
    assert_eq!(ed.doc.fixtures[left].dimming, 0.25, "the layout keeps its own");
    let full = ed.scene().unwrap();
    assert_eq!(full.fixtures.iter().filter(|f| f.output() > 0.0).count(), 1);
    // A new preset captures every fixture's current state.
    ed.save_preset_as("evening").unwrap();
    assert_eq!(ed.preset.as_deref(), Some("evening"));
    assert_eq!(ed.doc.presets.last().unwrap().fixtures.len(), 3);
    ed.rename_preset("evening", "late").unwrap();
    assert!(ed.rename_preset("late", "full").is_err(), "names stay unique");
    assert!(ed.save_preset_as("  ").is_err());
    ed.delete_preset("late");
    assert_eq!(ed.preset, None);
    // Undo walks back through the preset switch and the dimming, redo forward.
    while ed.undo() {}
    assert_eq!(ed.doc.fixtures[left].dimming, 0.044);
    assert_eq!(ed.preset, None);
    assert!(!ed.unsaved());
    assert!(ed.redo());
    assert_eq!(ed.doc.fixtures[left].dimming, 0.25);

    // Every palette kind validates and lights the artwork; IES from the bundled file.
    let ies = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/ies/erco-par38-display.ies");
    let mut kinds = PaletteItem::BUILT_IN.to_vec();
    kinds.push(PaletteItem::Ies(ies));
    for k in &kinds {
        let i = ed.add(k).unwrap();
        let s = ed.scene().unwrap();
        let f = &s.fixtures[i];
        let lux = vitrine::scene::lux::fixture_illuminance(f, s.artwork.center, s.artwork.normal);
        assert!(lux > 0.0, "{}: {lux} lx at the artwork", k.label());
    }
    let ids: std::collections::BTreeSet<_> = ed.doc.fixtures.iter().map(|f| f.id.clone()).collect();
    assert_eq!(ids.len(), ed.doc.fixtures.len(), "ids are unique");
    // A spot added on the 30° line sees the artwork centre at 30° from vertical.
    let s = ed.index_of("track-spot-24-1").unwrap();
    let (p, c) = (ed.position(s).unwrap(), glam::DVec3::from_array(ed.art().center));
    let d = c - p;
    let from_vertical = (-d.y / d.length()).acos().to_degrees();
    let sideways = (d.x / d.length()).asin().to_degrees();
    assert!((from_vertical - 30.0).abs() < 4.0 + sideways.abs(), "{from_vertical}° from vertical");
    // Duplicate and delete carry the preset entries.
    let dup = ed.duplicate(left);
    let dup_id = ed.doc.fixtures[dup].id.clone();
    assert!(ed.doc.presets.iter().any(|p| p.fixtures.contains_key(&dup_id)));
    ed.delete(dup);
    assert!(ed.doc.presets.iter().all(|p| !p.fixtures.contains_key(&dup_id)));

    // Saving: an invalid document is refused and the file is untouched; a valid one is
    // written whole and reads back equal.
    let before = std::fs::read(&path).unwrap();
    let mut bad = ed.clone();
    bad.doc.fixtures[0].dimming = f64::NAN;
    assert!(bad.save().is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    ed.save().unwrap();
    assert!(!ed.unsaved());
    let back = vitrine::scene::Scene::load(&path).unwrap();
    assert_eq!(back.document, ed.doc);
}

/// Turning the capture a quarter clockwise as seen from the room turns its `up` to the
/// world's right of it (up × normal) and swaps its width and height, so the work keeps its
/// footprint; the hang then reads one turn clockwise; four turns are the start again;
/// mirroring toggles `mirrored`; each is one undo step.
#[test]
fn the_capture_turns_by_quarters_and_mirrors() {
    use vitrine::relight::frame::Hang;
    let dir = tempfile::tempdir().unwrap();
    let path = common::default_scene_copy(dir.path());
    let mut ed = Editor::open(&path).unwrap();
    let start = ed.art().clone();
    assert_eq!((start.normal, start.up), ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]));
    assert!(Hang::of_file(ed.art()).is_upright());
    ed.checkpoint("turn");
    ed.turn_artwork(1);
    ed.end_gesture();
    let a = ed.art().clone();
    assert_eq!(a.up, [1.0, 0.0, 0.0], "the capture's top now points right on the wall");
    assert_eq!((a.width_m, a.height_m), (start.height_m, start.width_m));
    assert_eq!(Hang::of_file(&a), Hang { turns: 1, mirror: false });
    // The validated scene agrees: its frame's hang is the file's.
    let scene = ed.scene().unwrap();
    let frame = vitrine::relight::frame::ArtworkFrame::of(&scene.artwork);
    assert_eq!(Hang::of(&frame), Hang { turns: 1, mirror: false });
    ed.checkpoint("turn");
    ed.turn_artwork(-2);
    ed.end_gesture();
    assert_eq!(ed.art().up, [-1.0, 0.0, 0.0]);
    assert_eq!(Hang::of_file(ed.art()), Hang { turns: 3, mirror: false });
    ed.checkpoint("turn");
    ed.turn_artwork(5);
    ed.end_gesture();
    assert_eq!(ed.art().up, start.up, "1 − 2 + 5 = 4 quarters: a whole turn");
    assert_eq!((ed.art().width_m, ed.art().height_m), (start.width_m, start.height_m));
    ed.checkpoint("mirror");
    ed.mirror_artwork();
    ed.end_gesture();
    assert!(ed.art().mirrored);
    assert_eq!(Hang::of_file(ed.art()), Hang { turns: 0, mirror: true });
    assert!(ed.scene().unwrap().artwork.right.x < 0.0, "a mirrored capture's x runs left");
    // Four undo steps back to the start.
    for _ in 0..4 {
        assert!(ed.undo());
    }
    assert_eq!(ed.art(), &start);
}
