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
