//! Saves that cannot lose work (issue 16, 'faults'): `vitrine preset` killed at random
//! moments leaves the scene old or new and, after one more save, no stray file; two
//! `preset` runs at once on one scene both land (or one fails saying why); a scene saved
//! through a symlink updates the link's target and keeps the link; an editor whose file
//! changed on disk since it was read does not overwrite it and keeps its edits.
//! `cargo test --no-default-features --test faults_saves`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use vitrine::scene::document::SceneFile;
use vitrine::scene::edit::Editor;
use vitrine::scene::Scene;

/// Every entry under `dir`, relative, folders included.
fn listing(dir: &Path) -> BTreeSet<PathBuf> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeSet<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            out.insert(p.strip_prefix(root).unwrap().to_path_buf());
            if p.is_dir() {
                walk(root, &p, out);
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(dir, dir, &mut out);
    out
}

fn document(path: &Path) -> SceneFile {
    Scene::load(path).unwrap_or_else(|e| panic!("{e}")).document
}

fn preset_names(path: &Path) -> BTreeSet<String> {
    document(path).presets.into_iter().map(|p| p.name).collect()
}

fn preset_command(scene: &Path, name: &str) -> Command {
    let mut c = Command::new(common::vitrine_bin());
    c.arg("preset").arg(scene).arg(name).args(["--set", "spot-left=off"]);
    c.stdout(Stdio::null()).stderr(Stdio::piped());
    c
}

/// 200 SIGKILLs at random moments of `vitrine preset` runs (each adding its own preset):
/// after every kill the scene loads and is the scene before the run or the scene with the
/// run's preset added, nothing else; after one more save the folder holds exactly what it
/// held before the first run.
#[test]
fn two_hundred_kills_leave_the_scene_old_or_new_and_no_stray_file() {
    let started = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let path = common::default_scene_copy(dir.path());
    // A longer description makes the write a larger part of a run, for more kills in it.
    let mut doc = document(&path);
    doc.description = Some("x".repeat(1 << 18));
    Scene::save_document(&doc, &path).unwrap();
    // Whole runs, to know how long one takes (the fastest, so that kills land inside runs
    // even where the first, cold, one is slow).
    let mut run = Duration::MAX;
    for n in 0..3 {
        let t = Instant::now();
        let out = preset_command(&path, &format!("warm-up {n}")).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        run = run.min(t.elapsed());
    }
    let files = listing(dir.path());
    // A new seed each run (printed, and VITRINE_SEED=N repeats it).
    let seed: u64 =
        std::env::var("VITRINE_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or_else(|| {
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos()
                as u64
        });
    eprintln!("seed {seed}, one run {run:?}");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut old = document(&path);
    let (mut finished, mut killed_before, mut killed_after, mut mid_save) = (0, 0, 0, 0);
    for i in 0..200 {
        let name = format!("k{i}");
        let mut child = preset_command(&path, &name).stderr(Stdio::null()).spawn().unwrap();
        // A moment anywhere in the run.
        let at = run.mul_f64(rng.random_range(0.0..1.0));
        let deadline = Instant::now() + at;
        while Instant::now() < deadline {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        let exited_first = child.try_wait().unwrap().is_some();
        let _ = child.kill();
        child.wait().unwrap();
        let now = Scene::load(&path).unwrap_or_else(|e| panic!("kill {i} ({at:?}): {e}"));
        let mut new = old.clone();
        vitrine::scene::model::set_preset(
            &mut new,
            &name,
            &[("spot-left".into(), vitrine::scene::model::PresetChange::Off)],
        );
        if now.document == new {
            old = new;
            if exited_first {
                finished += 1;
            } else {
                killed_after += 1;
            }
        } else {
            assert!(now.document == old, "kill {i} ({at:?}): the scene is neither old nor new");
            killed_before += 1;
        }
        // At most one leftover, never more: the next save clears what a killed one left.
        let stray = listing(dir.path()).difference(&files).count();
        assert!(stray <= 1, "kill {i}: {stray} stray files");
        mid_save += stray; // the same name each time: the next save to get that far clears it
    }
    eprintln!(
        "{killed_before} killed before the rename, {killed_after} after it, {finished} \
         finished; a leftover temporary file seen after {mid_save} kills"
    );
    assert!(killed_before >= 10, "too few kills landed inside a run: {killed_before}");
    let out = preset_command(&path, "after").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(listing(dir.path()), files, "stray files after the next save");
    eprintln!("200 kills in {:?}", started.elapsed());
}

/// 100 pairs of `vitrine preset` runs at once on one scene, each adding its own preset:
/// every run that reports success has its preset in the scene afterwards; a run that fails
/// says why on one line with exit 1 and its preset is absent.
#[test]
fn a_hundred_concurrent_preset_pairs_lose_no_update() {
    let started = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let path = common::default_scene_copy(dir.path());
    let files = listing(dir.path());
    let (mut lost, mut refused) = (Vec::new(), 0);
    for i in 0..100 {
        let names = [format!("a{i}"), format!("b{i}")];
        let children: Vec<_> =
            names.iter().map(|n| preset_command(&path, n).spawn().unwrap()).collect();
        let outs: Vec<_> = children.into_iter().map(|c| c.wait_with_output().unwrap()).collect();
        let present = preset_names(&path);
        for (n, o) in names.iter().zip(&outs) {
            let err = String::from_utf8_lossy(&o.stderr);
            match o.status.code() {
                Some(0) => {
                    if !present.contains(n) {
                        lost.push(n.clone());
                    }
                }
                Some(1) => {
                    refused += 1;
                    assert_eq!(err.trim().lines().count(), 1, "pair {i}: not one line: {err}");
                    assert!(!present.contains(n), "pair {i}: '{n}' failed yet saved: {err}");
                }
                c => panic!("pair {i}: '{n}' exited {c:?}: {err}"),
            }
        }
    }
    assert!(lost.is_empty(), "{} updates reported saved were lost: {lost:?}", lost.len());
    assert!(refused <= 100, "{refused} runs refused");
    assert_eq!(listing(dir.path()), files, "stray files after the saves");
    eprintln!("100 pairs in {:?}, {refused} refused", started.elapsed());
}

/// A scene named through a symlink: `vitrine preset` and the editor write the link's
/// target, and the link stays a link.
#[cfg(unix)]
#[test]
fn saving_through_a_symlink_updates_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let real = common::default_scene_copy(dir.path());
    let link = dir.path().join("linked.scene.json");
    std::os::unix::fs::symlink(real.file_name().unwrap(), &link).unwrap();
    let (code, _, err) = common::run_vitrine(&["preset", link.to_str().unwrap(), "through"]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "not a link");
    assert!(preset_names(&real).contains("through"), "the target was not updated");
    // The editor too.
    let mut ed = Editor::open(&link).unwrap();
    ed.save_preset_as("edited").unwrap();
    ed.save().unwrap();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "not a link");
    assert!(preset_names(&real).contains("edited"), "the editor did not update the target");
}

/// The file changed on disk after the editor read it (a `vitrine preset` run, another
/// window): saving refuses to overwrite it, says so and how to go on, and keeps the edits;
/// save-as writes them elsewhere; reload takes the file as it is now, with the edits one
/// undo away, and saving then succeeds.
#[test]
fn a_scene_changed_on_disk_is_not_overwritten_by_the_editor() {
    let dir = tempfile::tempdir().unwrap();
    let path = common::default_scene_copy(dir.path());
    let mut ed = Editor::open(&path).unwrap();
    ed.checkpoint("preset");
    ed.save_preset_as("mine").unwrap();
    ed.end_gesture();
    let (code, _, err) = common::run_vitrine(&["preset", path.to_str().unwrap(), "theirs"]);
    assert_eq!(code, 0, "{err}");
    let theirs = std::fs::read(&path).unwrap();
    let e = ed.save().unwrap_err().to_string();
    assert!(e.contains(path.to_str().unwrap()), "{e}");
    assert!(e.contains("changed on disk"), "{e}");
    assert!(e.contains("save as") && e.contains("reload"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), theirs, "the other save was overwritten");
    assert!(ed.unsaved(), "the edits are kept as unsaved");
    assert!(ed.preset_names().contains(&"mine".to_string()), "the edits were lost");
    // Save as another file keeps them.
    let other = dir.path().join("mine.scene.json");
    ed.save_as(&other).unwrap();
    assert!(preset_names(&other).contains("mine"));
    // Back on the first file: reload takes theirs, undo brings the edits back on top.
    let mut ed = Editor::open(&path).unwrap();
    ed.save_preset_as("mine").unwrap();
    std::fs::write(&path, &theirs).unwrap(); // the same bytes: not a change
    ed.save().unwrap();
    let (code, _, err) = common::run_vitrine(&["preset", path.to_str().unwrap(), "later"]);
    assert_eq!(code, 0, "{err}");
    ed.save_preset_as("mine too").unwrap();
    assert!(ed.save().is_err(), "changed on disk: refused");
    ed.reload().unwrap();
    assert!(ed.preset_names().contains(&"later".to_string()), "reload reads the file");
    assert!(!ed.unsaved());
    assert!(ed.undo(), "the edits are one undo away");
    assert!(ed.preset_names().contains(&"mine too".to_string()));
    ed.save().unwrap();
    assert!(preset_names(&path).contains("mine too"));
}

/// Merge instead of choosing a side: the editor's edits (a preset added, a fixture dimmed,
/// one deleted) and another program's (a preset added, a fixture moved) both land; where
/// both changed one field, the edit made here wins and the field is named.
#[test]
fn the_editor_merges_a_scene_changed_on_disk_with_its_edits() {
    let dir = tempfile::tempdir().unwrap();
    let path = common::default_scene_copy(dir.path());
    let mut ed = Editor::open(&path).unwrap();
    let n = ed.doc.fixtures.len();
    assert!(n >= 3, "the default scene has {n} fixtures");
    let (moved, dimmed, deleted) = (
        ed.doc.fixtures[0].id.clone(),
        ed.doc.fixtures[1].id.clone(),
        ed.doc.fixtures[2].id.clone(),
    );
    assert_eq!(ed.preset, None, "edits go to the fixtures themselves");
    ed.set_dimming(1, 0.5);
    ed.delete(2);
    ed.save_preset_as("mine").unwrap();
    // Another program: a preset, and the first fixture moved, and the second dimmed too.
    let mut theirs = document(&path);
    theirs.presets.push(vitrine::scene::document::PresetFile {
        name: "theirs".into(),
        ..theirs.presets[0].clone()
    });
    let vitrine::scene::document::LightFile::Track(t) = &mut theirs.fixtures[0].light else {
        panic!("{moved} is a track light")
    };
    t.position[0] += 0.5;
    let moved_to = t.position;
    theirs.fixtures[1].dimming = 0.75;
    Scene::save_document(&theirs, &path).unwrap();
    assert!(ed.save().is_err(), "changed on disk: refused");
    let conflicts = ed.merge_from_disk().unwrap();
    assert_eq!(
        conflicts,
        [
            format!("fixtures[id=\"{dimmed}\"].dimming: both changed it; yours kept"),
            format!(
                "presets[name=\"theirs\"].fixtures.{deleted}: dropped, the fixture was deleted"
            ),
        ],
    );
    ed.save().unwrap();
    let back = document(&path);
    let names: BTreeSet<String> = back.presets.iter().map(|p| p.name.clone()).collect();
    assert!(names.contains("mine") && names.contains("theirs"), "{names:?}");
    let f = |id: &str| back.fixtures.iter().find(|f| f.id == id);
    let vitrine::scene::document::LightFile::Track(t) = &f(&moved).unwrap().light else {
        unreachable!()
    };
    assert_eq!(t.position, moved_to, "their move landed");
    assert_eq!(f(&dimmed).unwrap().dimming, 0.5, "mine wins where both changed");
    assert!(f(&deleted).is_none(), "my deletion landed");
    assert_eq!(back.fixtures.len(), n - 1);
    // One undo step takes the merge back.
    assert!(ed.undo());
    assert!(!ed.preset_names().contains(&"theirs".to_string()));
}
