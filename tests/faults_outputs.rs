//! Issue 16 (faults), outputs: no output over an input (through links and `..` too),
//! multi-file outputs all or nothing, sizes checked against memory before any work,
//! non-finite or absurd numbers refused at parse time, and messages that name the file.
//! Each failure is made to happen for real: a folder where a file goes, a file-size limit,
//! an output that is a link to an input.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::{expect_error, expect_usage_error, run_vitrine, shared_data};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Names in `dir`, sorted (temporary files included: none may be left).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    v.sort();
    v
}

/// A tiny PTM (3x2, LRGB).
fn tiny_ptm(dir: &Path) -> PathBuf {
    let mut ptm = b"PTM_1.2\nPTM_FORMAT_LRGB\n3\n2\n1 1 1 1 1 1\n0 0 0 0 0 0\n".to_vec();
    ptm.extend((0..3 * 2 * 9).map(|i| (40 + i * 3) as u8));
    let p = dir.join("tiny.ptm");
    fs::write(&p, ptm).unwrap();
    p
}

/// A small map of the default scene, `name` in `dir`.
fn small_map(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    let scene = common::scenes_dir().join("a-small-gallery.scene.json");
    let (code, _, err) = run_vitrine(&["envmap", s(&scene), "--map-height", "8", "-o", s(&p)]);
    assert_eq!(code, 0, "{err}");
    p
}

/// A synthetic capture of `lights` lights, 8x8, in `dir/cap`; returns its `.lp`.
fn capture(dir: &Path, lights: usize) -> PathBuf {
    let cap = dir.join("cap");
    let (code, _, err) =
        run_vitrine(&["synth", "-o", s(&cap), "--size", "8x8", "--lights", &lights.to_string()]);
    assert_eq!(code, 0, "{err}");
    cap.join("synth.lp")
}

/// The shared glTF with an external buffer, copied into `dir` (so a test may lose it).
fn spot_gltf(dir: &Path) -> Option<(PathBuf, PathBuf)> {
    let src = shared_data("lighting/gltf/atteneder_Lights/Spot")?;
    for f in ["LightsSpot.gltf", "LightsSpot.bin"] {
        fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    Some((dir.join("LightsSpot.gltf"), dir.join("LightsSpot.bin")))
}

// ---- 1. Outputs never touch inputs ----

#[test]
fn import_refuses_to_write_over_the_gltf_or_its_buffer() {
    let dir = tempfile::tempdir().unwrap();
    let Some((gltf, bin)) = spot_gltf(dir.path()) else { return };
    let (g0, b0) = (fs::read(&gltf).unwrap(), fs::read(&bin).unwrap());
    expect_error(&["import", s(&gltf), "-o", s(&gltf)], &["LightsSpot.gltf", "the glTF"]);
    expect_error(
        &["import", s(&gltf), "-o", s(&bin)],
        &["LightsSpot.bin", "the glTF's buffer", "choose another output"],
    );
    // Through `..`.
    fs::create_dir(dir.path().join("sub")).unwrap();
    let dotted = dir.path().join("sub/../LightsSpot.bin");
    expect_error(&["import", s(&gltf), "-o", s(&dotted)], &["LightsSpot.bin", "buffer"]);
    assert_eq!(fs::read(&gltf).unwrap(), g0);
    assert_eq!(fs::read(&bin).unwrap(), b0);
    assert_eq!(names(dir.path()), ["LightsSpot.bin", "LightsSpot.gltf", "sub"]);
}

#[test]
fn sample_refuses_its_own_map_as_lights_or_plot() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path(), "g.hdr");
    let before = fs::read(&map).unwrap();
    expect_error(&["sample", s(&map), "--count", "4", "-o", s(&map)], &["g.hdr", "the input"]);
    let lights = dir.path().join("l.json");
    expect_error(
        &["sample", s(&map), "--count", "4", "-o", s(&lights), "--plot", s(&map)],
        &["g.hdr", "the input"],
    );
    // The lights and the plot as one file.
    let plot = dir.path().join("p.png");
    expect_error(
        &["sample", s(&map), "--count", "4", "-o", s(&plot), "--plot", s(&plot)],
        &["p.png", "same file"],
    );
    assert_eq!(fs::read(&map).unwrap(), before);
    assert_eq!(names(dir.path()), ["g.hdr"]);
}

#[cfg(unix)]
#[test]
fn relight_refuses_an_output_linked_to_the_scenes_artwork() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::default_scene_copy(dir.path());
    let rti = dir.path().join("artworks/gilded-icon.ptm");
    let before = fs::read(&rti).unwrap();
    let link = dir.path().join("relit.png");
    std::os::unix::fs::symlink(&rti, &link).unwrap();
    let art = tiny_ptm(dir.path());
    expect_error(
        &["relight", s(&art), "--scene", s(&scene), "-o", s(&link)],
        &["relit.png", "gilded-icon.ptm", "the scene's artwork"],
    );
    // The same through a linked folder and `..`.
    std::os::unix::fs::symlink(dir.path().join("artworks"), dir.path().join("art")).unwrap();
    let dotted = dir.path().join("art/../art/relit2.png");
    std::os::unix::fs::symlink(&rti, dir.path().join("artworks/relit2.png")).unwrap();
    expect_error(
        &["relight", s(&art), "--scene", s(&scene), "-o", s(&dotted)],
        &["relit2.png", "gilded-icon.ptm"],
    );
    assert_eq!(fs::read(&rti).unwrap(), before);
    assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
}

/// `board SCENE -o a-small-gallery.scene.png` would write its BOARD.json over the scene.
#[test]
fn board_refuses_a_sidecar_over_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::default_scene_copy(dir.path());
    let before = fs::read(&scene).unwrap();
    let out = dir.path().join("a-small-gallery.scene.png");
    expect_error(
        &["board", s(&scene), "--all", "--page", "1200x800", "-o", s(&out)],
        &["a-small-gallery.scene.json", "the scene"],
    );
    assert_eq!(fs::read(&scene).unwrap(), before);
    assert!(!out.exists());
}

#[cfg(unix)]
#[test]
fn fit_refuses_an_output_linked_to_a_photograph() {
    let dir = tempfile::tempdir().unwrap();
    let lp = capture(dir.path(), 8);
    let photo = lp.with_file_name("synth_0001.png");
    let before = fs::read(&photo).unwrap();
    let out = dir.path().join("out.ptm");
    std::os::unix::fs::symlink(&photo, &out).unwrap();
    expect_error(
        &["fit", s(&lp), "--model", "ptm-lrgb", "-o", s(&out)],
        &["out.ptm", "synth_0001.png", "a photograph of the capture"],
    );
    assert_eq!(fs::read(&photo).unwrap(), before);
}

/// A scene saved as `OUT/report.json` is not overwritten by the report written to OUT.
#[test]
fn report_refuses_to_write_over_a_scene_in_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    let copied = common::default_scene_copy(dir.path());
    let scene = dir.path().join("report.json");
    fs::rename(&copied, &scene).unwrap();
    let before = fs::read(&scene).unwrap();
    let art = tiny_ptm(dir.path());
    expect_error(
        &[
            "report",
            s(&art),
            "--scene",
            s(&scene),
            "--pixels",
            "4",
            "--repeats",
            "1",
            "--no-stiff",
            "-o",
            s(dir.path()),
        ],
        &["report.json", "the scene"],
    );
    assert_eq!(fs::read(&scene).unwrap(), before);
}

// ---- 4. All-or-nothing outputs ----

#[test]
fn fit_leaves_no_rti_when_its_sidecar_cannot_be_written() {
    let dir = tempfile::tempdir().unwrap();
    let lp = capture(dir.path(), 8);
    let out = dir.path().join("out");
    fs::create_dir(&out).unwrap();
    fs::create_dir(out.join("a.ptm.json")).unwrap();
    expect_error(
        &["fit", s(&lp), "--model", "ptm-lrgb", "-o", s(&out.join("a.ptm"))],
        &["a.ptm.json", "is a folder"],
    );
    assert_eq!(names(&out), ["a.ptm.json"]);
}

#[test]
fn board_leaves_no_image_when_its_json_cannot_be_written() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scenes_dir().join("a-small-gallery.scene.json");
    fs::create_dir(dir.path().join("b.json")).unwrap();
    let out = dir.path().join("b.png");
    expect_error(
        &["board", s(&scene), "--all", "--page", "1200x800", "-o", s(&out)],
        &["b.json", "is a folder"],
    );
    assert_eq!(names(dir.path()), ["b.json"]);
}

#[test]
fn sample_leaves_no_lights_when_its_plot_cannot_be_written() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path(), "g.exr");
    let out = dir.path().join("out");
    fs::create_dir_all(out.join("plot.png")).unwrap();
    expect_error(
        &[
            "sample",
            s(&map),
            "--count",
            "4",
            "-o",
            s(&out.join("l.json")),
            "--plot",
            s(&out.join("plot.png")),
        ],
        &["plot.png", "is a folder"],
    );
    assert_eq!(names(&out), ["plot.png"]);
}

/// A later file of the capture cannot be written (a folder holds its name): the folder
/// that existed gains nothing, no first image, no temporary file.
#[test]
fn synth_into_a_folder_writes_every_file_or_none() {
    let dir = tempfile::tempdir().unwrap();
    fs::create_dir(dir.path().join("truth.json")).unwrap();
    let (code, _, err) =
        run_vitrine(&["synth", "-o", s(dir.path()), "--size", "8x8", "--lights", "4"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("truth.json") && err.trim().lines().count() == 1, "{err}");
    assert_eq!(names(dir.path()), ["truth.json"]);
}

/// Run `vitrine ARGS` with a file-size limit of `kib` KiB (writes past it fail with EFBIG,
/// the signal ignored): a disk that fills during the output.
#[cfg(unix)]
fn run_with_file_limit(kib: u64, args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("trap '' XFSZ; ulimit -f {}; exec \"$0\" \"$@\"", kib * 2))
        .arg(common::vitrine_bin())
        .args(args)
        .output()
        .unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The disk fills during a capture's output: no folder at all (neither half-filled nor
/// empty), no temporary one.
#[cfg(unix)]
#[test]
fn synth_leaves_no_folder_when_the_disk_fills() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new/cap");
    // Each 64x64 photograph is some kilobytes; the 48 KiB float EXRs pass no 40 KiB limit.
    let (code, err) =
        run_with_file_limit(40, &["synth", "-o", s(&out), "--size", "64x64", "--lights", "4"]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
    // And the first file failing leaves no empty folder either.
    let (code, err) =
        run_with_file_limit(0, &["synth", "-o", s(&out), "--size", "64x64", "--lights", "4"]);
    assert_eq!(code, 1, "{err}");
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
}

/// The disk fills while a report is written: no folder.
#[cfg(unix)]
#[test]
fn report_leaves_no_folder_when_the_disk_fills() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path(), "g.exr");
    let art = tiny_ptm(dir.path());
    let out = dir.path().join("rep");
    let (code, err) = run_with_file_limit(
        1,
        &[
            "report",
            s(&art),
            "--env",
            s(&map),
            "--pixels",
            "4",
            "--repeats",
            "1",
            "--no-stiff",
            "-o",
            s(&out),
        ],
    );
    assert_eq!(code, 1, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(names(dir.path()), ["g.exr", "tiny.ptm"]);
}

// ---- 3. Bounded work: sizes checked against memory before any work ----

#[test]
fn sizes_that_would_not_fit_in_memory_are_refused_with_the_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scenes_dir().join("a-small-gallery.scene.json");
    expect_error(
        &["lux", s(&scene), "--grid", "16384x16384"],
        &["--grid 16384x16384", "needs", "GB"],
    );
    let out = dir.path().join("cap");
    expect_error(
        &["synth", "-o", s(&out), "--size", "16384x16384"],
        &["--size 16384x16384", "needs", "GB", "give at most"],
    );
    assert!(!out.exists());
    let art = tiny_ptm(dir.path());
    let png = dir.path().join("r.png");
    expect_error(
        &[
            "relight",
            s(&art),
            "--scene",
            s(&scene),
            "--env-grid",
            "9",
            "--map-height",
            "2048",
            "-o",
            s(&png),
        ],
        &["--env-grid 9", "--map-height 2048", "needs", "GB"],
    );
    expect_error(
        &[
            "board",
            s(&scene),
            "--all",
            "--env-grid",
            "9",
            "--map-height",
            "2048",
            "-o",
            s(&dir.path().join("b.png")),
        ],
        &["--env-grid 9", "needs", "GB"],
    );
    assert_eq!(names(dir.path()), ["tiny.ptm"]);
    // Repeats are bounded too (each one is a whole run).
    expect_usage_error(&["bench", "fit", "--repeats", "100000000"], "--repeats");
}

// ---- 5. Finite or refused: the command line's numbers ----

#[test]
fn non_finite_and_overflowing_numbers_are_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path(), "g.exr");
    let art = tiny_ptm(dir.path());
    let out = dir.path().join("r.png");
    let relight = |extra: &[&str]| {
        let mut v = vec!["relight", s(&art), "--env", s(&map), "-o", s(&out)];
        v.extend_from_slice(extra);
        v.into_iter().map(String::from).collect::<Vec<_>>()
    };
    for bad in ["nan", "inf", "-inf"] {
        let a = relight(&["--rotate", bad]);
        expect_usage_error(&a.iter().map(String::as_str).collect::<Vec<_>>(), "--rotate");
    }
    for (flag, bad) in [
        ("--exposure-ev", "1e308"),
        ("--exposure-ev", "nan"),
        ("--capture-lux", "1e-300"),
        ("--exposure-lux", "1e300"),
    ] {
        let a = relight(&[flag, bad]);
        expect_usage_error(&a.iter().map(String::as_str).collect::<Vec<_>>(), flag);
    }
    let scene = common::scenes_dir().join("a-small-gallery.scene.json");
    expect_usage_error(
        &["envmap", s(&scene), "--at", "1e300,0,0", "-o", s(&dir.path().join("m.exr"))],
        "--at",
    );
    // A long but finite direction is a direction, not "zero".
    let a = relight(&["--normal", "1e300,0,1e300"]);
    let (code, _, err) = run_vitrine(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    let (code, _, err) =
        run_vitrine(&["relight", s(&art), "--light", "1e300,1e300,1e300", "-o", s(&out)]);
    assert_eq!(code, 0, "{err}");
}

// ---- 6. Messages that name the file ----

#[test]
fn fit_errors_name_the_capture_not_fit() {
    let dir = tempfile::tempdir().unwrap();
    let lp = capture(dir.path(), 4);
    let out = dir.path().join("a.ptm");
    let (code, _, err) = run_vitrine(&["fit", s(&lp), "--model", "ptm-lrgb", "-o", s(&out)]);
    assert_eq!(code, 1, "{err}");
    let line = err.trim().lines().last().unwrap();
    assert!(
        line.starts_with(&format!("vitrine: error: {}: 4 lights cannot determine 6", lp.display())),
        "{line}"
    );
    assert!(line.contains("--ridge 1e-3"), "{line}");
    assert!(!out.exists());
}

#[test]
fn a_folder_named_as_a_photograph_is_called_a_folder() {
    let dir = tempfile::tempdir().unwrap();
    fs::create_dir(dir.path().join("shot1.png")).unwrap();
    let lp = dir.path().join("c.lp");
    fs::write(&lp, "1\nshot1.png 0 0 1\n").unwrap();
    let out = dir.path().join("a.ptm");
    let (code, _, err) = run_vitrine(&["fit", s(&lp), "--model", "ptm-lum", "-o", s(&out)]);
    assert_eq!(code, 1, "{err}");
    assert!(!err.contains("not there"), "{err}");
    expect_error(
        &["fit", s(&lp), "--model", "ptm-lum", "-o", s(&out)],
        &["c.lp", "shot1.png", "is a folder"],
    );
}

/// An imported room whose content the scene format refuses: the message names the glTF,
/// not the scene file that was never written.
#[test]
fn import_errors_name_the_gltf_not_the_unwritten_output() {
    let dir = tempfile::tempdir().unwrap();
    let gltf = dir.path().join("room.gltf");
    fs::write(
        &gltf,
        r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_lights_punctual"],
            "extensions":{"KHR_lights_punctual":{"lights":[{"type":"point","intensity":-5}]}},
            "nodes":[{"name":"lamp","extensions":{"KHR_lights_punctual":{"light":0}}}],
            "scenes":[{"nodes":[0]}],"scene":0}"#,
    )
    .unwrap();
    let out = dir.path().join("room.scene.json");
    let (code, _, err) = run_vitrine(&["import", s(&gltf), "-o", s(&out)]);
    assert_eq!(code, 1, "{err}");
    let line = err.trim().lines().last().unwrap();
    assert!(line.starts_with(&format!("vitrine: error: {}: ", gltf.display())), "{line}");
    assert!(!out.exists());
}

/// Run `vitrine ARGS` made to die just before its output is renamed into place
/// (`VITRINE_FAULT_SAVE=before-rename`, an abort as a SIGKILL would stop it).
fn run_killed_before_rename(args: &[&str]) {
    let out = std::process::Command::new(common::vitrine_bin())
        .args(args)
        .env("VITRINE_FAULT_SAVE", "before-rename")
        .output()
        .unwrap();
    assert!(!out.status.success(), "{args:?} was not stopped");
}

/// Runs killed with their staged files and folders written (a synthetic capture's folder,
/// a board and its JSON) leave debris named for their process; the next run that writes
/// in that folder removes it, and the outputs that were never renamed in never appear.
#[test]
fn debris_of_killed_runs_is_removed_by_the_next_output_in_the_folder() {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("cap");
    run_killed_before_rename(&["synth", "-o", s(&cap), "--size", "8x8", "--lights", "4"]);
    let debris = |n: &String| n.starts_with(".vitrine-") && n.ends_with(".tmp");
    let left = names(dir.path());
    assert!(left.len() == 1 && debris(&left[0]), "the killed synth left {left:?}");
    assert!(names(&dir.path().join(&left[0])).contains(&"truth.json".to_string()));
    // The killed board clears the dead synth's folder, and leaves its own two files.
    let scene = common::scenes_dir().join("a-small-gallery.scene.json");
    let board = dir.path().join("b.png");
    run_killed_before_rename(&["board", s(&scene), "--all", "--page", "1200x800", "-o", s(&board)]);
    let after = names(dir.path());
    assert_eq!(after.len(), 2, "{after:?}");
    assert!(after.iter().all(debris) && !after.contains(&left[0]), "{after:?}");
    // A later output in the same folder clears what the dead runs left.
    let (code, _, err) = run_vitrine(&[
        "synth",
        "-o",
        s(&dir.path().join("cap2")),
        "--size",
        "8x8",
        "--lights",
        "4",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(names(dir.path()), ["cap2"]);
}

/// A PNG of `w × h` pixels as far as its header goes (signature, IHDR, an empty IDAT, IEND):
/// enough for a reader to size it, nothing to decode.
fn png_header_only(w: u32, h: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let mut chunk = b"IHDR".to_vec();
    chunk.extend(w.to_be_bytes());
    chunk.extend(h.to_be_bytes());
    chunk.extend([8, 2, 0, 0, 0]); // 8-bit RGB
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(13u32.to_be_bytes());
    png.extend(&chunk);
    png.extend(crc32(&chunk).to_be_bytes());
    // An empty IDAT: readers size the image when they reach the first one.
    png.extend(0u32.to_be_bytes());
    png.extend(b"IDAT");
    png.extend(crc32(b"IDAT").to_be_bytes());
    png.extend(0u32.to_be_bytes());
    png.extend(b"IEND");
    png.extend(crc32(b"IEND").to_be_bytes());
    png
}

/// A capture whose photographs, decoded, would not fit in memory (60 of 20000 × 15000
/// pixels: 108 GB) is refused from the first one's header, before any is decoded.
#[test]
fn a_capture_too_large_to_hold_is_refused_before_decoding() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("big.png"), png_header_only(20_000, 15_000)).unwrap();
    let mut lp = String::from("60\n");
    for i in 0..60 {
        let a = i as f64 * 0.1;
        lp.push_str(&format!("big.png {} {} 0.8\n", a.cos() * 0.5, a.sin() * 0.5));
    }
    let lp_path = dir.path().join("big.lp");
    fs::write(&lp_path, lp).unwrap();
    let out = dir.path().join("big.ptm");
    expect_error(
        &["fit", s(&lp_path), "--model", "ptm-lrgb", "-o", s(&out)],
        &["big.lp", "60 photographs of 20000x15000", "needs 108.0 GB"],
    );
    assert!(!out.exists());
}
