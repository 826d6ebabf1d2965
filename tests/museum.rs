//! Museum-size captures: files far larger than the work Vitrine needs from them.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use common::vitrine_bin;

/// A sparse PTM: the header of a `w × h` LRGB file and `missing` bytes short of its
/// payload (no disk used for the zeros).
fn sparse_ptm(
    dir: &std::path::Path,
    name: &str,
    w: usize,
    h: usize,
    missing: u64,
) -> std::path::PathBuf {
    let header = format!("PTM_1.2\nPTM_FORMAT_LRGB\n{w}\n{h}\n0.5 1 1 1 1 1\n0 0 0 0 0 3\n");
    let path = dir.join(name);
    std::fs::write(&path, &header).unwrap();
    let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    f.set_len(header.len() as u64 + (w * h * 9) as u64 - missing).unwrap();
    path
}

/// `vitrine info` under a 512 MiB address-space limit (`ulimit -v`), so that reading the
/// payload of a 2.7 GB file cannot pass.
fn info_bounded(path: &std::path::Path, json: bool) -> (i32, String, String) {
    let cmd = format!(
        "ulimit -v 524288 && exec '{}' info '{}'{}",
        vitrine_bin().display(),
        path.display(),
        if json { " --json" } else { "" }
    );
    let out = std::process::Command::new("sh").arg("-c").arg(cmd).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `info` on a 20000 × 15000 LRGB PTM (2.7 GB) reads its header, checks the size against
/// the file and stays within 512 MiB of address space; a file one byte short is refused in
/// one line naming the size.
#[test]
fn info_reads_the_header_of_a_huge_ptm_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = sparse_ptm(tmp.path(), "huge.ptm", 20_000, 15_000, 0);
    let (code, out, err) = info_bounded(&whole, true);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!((j["width"].as_u64(), j["height"].as_u64()), (Some(20_000), Some(15_000)));
    assert_eq!(j["format"], "PTM_FORMAT_LRGB");
    assert_eq!(j["scale"][0], 0.5);
    assert_eq!(j["bias"][5], 3);
    let short = sparse_ptm(tmp.path(), "short.ptm", 20_000, 15_000, 1);
    let (code, _, err) = info_bounded(&short, false);
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("short.ptm") && err.contains("2700000000 bytes"), "{err}");
}

/// The same for an HSH `.rti`: its scales and biases are read, not its coefficients.
#[test]
fn info_reads_the_header_of_a_huge_hsh_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let (w, h, t) = (16_000usize, 12_000usize, 9usize);
    let mut bytes = format!("#HSH1.2\n3\n{w} {h} 3\n{t} 2 1\n").into_bytes();
    for k in 0..2 * t {
        bytes.extend_from_slice(&(0.25f32 * (k % 5) as f32).to_le_bytes());
    }
    let path = tmp.path().join("huge.rti");
    std::fs::write(&path, &bytes).unwrap();
    let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    f.set_len((bytes.len() + w * h * 3 * t) as u64).unwrap();
    let (code, out, err) = info_bounded(&path, true);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!((j["width"].as_u64(), j["terms"].as_u64()), (Some(w as u64), Some(9)));
    assert_eq!(j["scale"][1], 0.25);
    f.set_len((bytes.len() + w * h * 3 * t - 7) as u64).unwrap();
    let (code, _, err) = info_bounded(&path, false);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("huge.rti") && err.contains("truncated"), "{err}");
}

/// Under one environment every pixel is lit alike: relit band by band (the lights or sums
/// made once, `relight::prepare`), the rows equal the whole image's to the bit, for a PTM,
/// an HSH and a web-format RTI, per-light and sums.
#[test]
fn bands_of_rows_relight_as_the_whole_image() {
    use glam::DVec3;
    use vitrine::relight::frame::ArtworkFrame;
    use vitrine::relight::{prepare, Environment, Method, Options};
    use vitrine::rti::{Encoding, RtiFile};
    let icon = RtiFile::load(&common::scenes_dir().join("artworks/gilded-icon.ptm")).unwrap().rti;
    let mut arts = vec![("icon", vitrine::relight::metrics::subsample(&icon, 150))];
    if let Some(d) = common::shared_data("rti/relight_cli_fits") {
        let hsh = RtiFile::load(&d.join("full72_hsh9.rti")).unwrap().rti;
        arts.push(("hsh9", vitrine::relight::metrics::subsample(&hsh, 120)));
        let web = RtiFile::load(&d.join("web/bilinear_mycc")).unwrap().rti;
        arts.push(("web", vitrine::relight::metrics::subsample(&web, 120)));
    }
    let Some(probes) = common::shared_data("lighting/hdr/probulator") else { return };
    let map = vitrine::envmap::read_map(&probes.join("grace.hdr")).unwrap();
    let frame = ArtworkFrame::facing(DVec3::new(0.1, 0.2, -1.0), DVec3::Y).unwrap();
    for (name, rti) in &arts {
        for method in [Method::PerLight, Method::Lights] {
            let opts = Options { count: 32, ..Options::new(method, Encoding::Srgb, 1.0) };
            let p = prepare(rti, &[Environment::Map(map.clone())], &frame, &opts).unwrap();
            let whole = p.relit(rti, &opts);
            let w3 = rti.width() * 3;
            let mut stitched = Vec::new();
            for y0 in (0..rti.height()).step_by(17) {
                let band = p.relit(&rti.rows(y0, y0 + 17), &opts);
                assert_eq!(band.centre_ratio, whole.centre_ratio);
                stitched.extend(band.linear);
            }
            assert_eq!(stitched.len(), rti.height() * w3);
            assert!(stitched == whole.linear, "{name} {}: bands differ", method.name());
        }
    }
}

/// `vitrine relight --env -o X.png`, written band by band, is the display of the image the
/// library relights whole (the same PNG pixels as the EXR's linear light displayed).
#[test]
fn relight_png_in_bands_is_the_whole_image_displayed() {
    let Some(probes) = common::shared_data("lighting/hdr/probulator") else { return };
    let tmp = tempfile::tempdir().unwrap();
    let art = common::scenes_dir().join("artworks/gilded-icon.ptm");
    let env = probes.join("uffizi.hdr");
    let png = tmp.path().join("lit.png");
    let exr = tmp.path().join("lit.exr");
    for out in [&png, &exr] {
        let (code, _, err) = common::run_vitrine(&[
            "relight",
            art.to_str().unwrap(),
            "--env",
            env.to_str().unwrap(),
            "--method",
            "per-light",
            "--count",
            "64",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let shown = image::open(&png).unwrap().to_rgb8();
    let (w, h, linear) = vitrine::imageio::read_exr(&exr).unwrap();
    assert_eq!((shown.width() as usize, shown.height() as usize), (w, h));
    let relit = vitrine::relight::Relit {
        width: w,
        height: h,
        linear,
        centre_ratio: 0.0,
        lights_per_node: 64,
        method: vitrine::relight::Method::PerLight,
    };
    // Auto exposure maps the centre to the capture's level: the ratio from the library's
    // own relight of the same settings.
    let map = vitrine::envmap::read_map(&env).unwrap();
    let frame =
        vitrine::relight::frame::ArtworkFrame::facing(glam::DVec3::NEG_Z, glam::DVec3::Y).unwrap();
    let opts = vitrine::relight::Options {
        count: 64,
        ..vitrine::relight::Options::new(
            vitrine::relight::Method::PerLight,
            vitrine::rti::Encoding::Srgb,
            1.0,
        )
    };
    let file = vitrine::rti::RtiFile::load(&art).unwrap();
    let whole = vitrine::relight::relight(
        &file.rti,
        &[vitrine::relight::Environment::Map(map)],
        &frame,
        &opts,
    )
    .unwrap();
    let relit = vitrine::relight::Relit { centre_ratio: whole.centre_ratio, ..relit };
    let want = relit.display(vitrine::relight::Exposure::Auto { ev: 0.0 }, 1.0);
    let mut worst = 0i32;
    for (a, b) in shown.as_raw().chunks_exact(3).zip(want.chunks_exact(4)) {
        for c in 0..3 {
            worst = worst.max((a[c] as i32 - b[c] as i32).abs());
        }
    }
    // The EXR holds f32 exactly; the PNG is the same bytes.
    assert_eq!(worst, 0, "PNG against the EXR displayed: {worst} levels");
}
