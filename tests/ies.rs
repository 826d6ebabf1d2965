//! IES LM-63: every real file in ../shared/data/lighting/ies parses, and its peak, flux,
//! beam and field angles match figures computed here independently from the raw tokens
//! (trapezoid integration over the file's own table).
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::f64::consts::PI;

use vitrine::scene::ies::Ies;

/// The numbers after TILT=NONE, straight from the text.
struct Raw {
    multiplier: f64,
    ballast: f64,
    second: f64,
    vertical: Vec<f64>,
    horizontal: Vec<f64>,
    table: Vec<Vec<f64>>,
    old: bool,
}

fn raw(text: &str) -> Raw {
    let after = text.split_once("TILT=NONE").expect("TILT=NONE").1;
    let n: Vec<f64> = after
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        // Numbers up to the first word (one real file ends with 'END').
        .map_while(|t| t.parse().ok())
        .collect();
    let (nv, nh) = (n[3] as usize, n[4] as usize);
    let vertical = n[13..13 + nv].to_vec();
    let horizontal = n[13 + nv..13 + nv + nh].to_vec();
    let start = 13 + nv + nh;
    let table = (0..nh).map(|h| n[start + h * nv..start + (h + 1) * nv].to_vec()).collect();
    let first = text.trim_start().lines().next().unwrap().trim().to_string();
    let old = !first.contains("2002") && !first.contains("2019");
    Raw { multiplier: n[2], ballast: n[10], second: n[11], vertical, horizontal, table, old }
}

impl Raw {
    fn factor(&self) -> f64 {
        self.multiplier * self.ballast * if self.old { self.second } else { 1.0 }
    }

    /// Trapezoid in θ of I sin θ, with each table interval cut into `sub` steps (I linear
    /// between nodes), then in φ over the unfolded planes. `sub = 1` is the plain rule on
    /// the table's nodes; large `sub` converges to the integral of the interpolant.
    fn flux(&self, sub: usize) -> f64 {
        let v: Vec<f64> = self.vertical.iter().map(|d| d.to_radians()).collect();
        let plane = |row: &Vec<f64>| -> f64 {
            let mut total = 0.0;
            for i in 1..v.len() {
                let at = |k: usize| {
                    let t = k as f64 / sub as f64;
                    let theta = v[i - 1] + t * (v[i] - v[i - 1]);
                    (row[i - 1] + t * (row[i] - row[i - 1])) * theta.sin()
                };
                let step = (v[i] - v[i - 1]) / sub as f64;
                total += (0..sub).map(|k| 0.5 * (at(k) + at(k + 1)) * step).sum::<f64>();
            }
            total
        };
        let h = &self.horizontal;
        let last = *h.last().unwrap();
        let per_plane: Vec<f64> = self.table.iter().map(plane).collect();
        let f = if h.len() == 1 {
            2.0 * PI * per_plane[0]
        } else {
            let mut phis: Vec<f64> = h.iter().map(|d| d.to_radians()).collect();
            let mut vals = per_plane.clone();
            let copies = if h[0] == 0.0 && last == 90.0 {
                4.0
            } else if h[0] == 0.0 && last == 180.0 {
                2.0
            } else {
                // Close the full turn back to the first plane.
                if last < h[0] + 360.0 {
                    phis.push((h[0] + 360.0).to_radians());
                    vals.push(per_plane[0]);
                }
                1.0
            };
            copies
                * (1..phis.len())
                    .map(|i| 0.5 * (vals[i - 1] + vals[i]) * (phis[i] - phis[i - 1]))
                    .sum::<f64>()
        };
        f * self.factor()
    }

    /// Mean over planes of the first crossing of `fraction` × on-axis, doubled.
    fn spread(&self, fraction: f64) -> Option<f64> {
        if self.vertical[0] != 0.0 {
            return None;
        }
        let axis = self.table[0][0];
        if axis <= 0.0 {
            return None;
        }
        let mut sum = 0.0;
        for row in &self.table {
            let i = (1..row.len()).find(|&i| row[i] <= fraction * axis)?;
            let t = (row[i - 1] - fraction * axis) / (row[i - 1] - row[i]);
            sum += self.vertical[i - 1] + t * (self.vertical[i] - self.vertical[i - 1]);
        }
        Some(2.0 * sum / self.table.len() as f64)
    }
}

#[test]
fn every_real_ies_file_parses_and_matches_independent_figures() {
    let Some(dir) = common::shared_data("lighting/ies/renderpipeline") else {
        return;
    };
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "ies") {
            continue;
        }
        let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
        let ies = Ies::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let r = raw(&text);
        let s = ies.summary();
        let name = path.file_name().unwrap().to_string_lossy();
        let peak = r.table.iter().flatten().copied().fold(0.0, f64::max) * r.factor();
        assert!((s.peak_cd - peak).abs() <= 1e-9 * peak, "{name}: peak {} vs {peak}", s.peak_cd);
        // Vitrine integrates the linear interpolant exactly. The trapezoid rule on the
        // table's own nodes differs by its truncation error, which is large next to a sharp
        // peak (14 % for three_lobe_vee.ies: 68 000 cd on axis, 34 008 cd at 5°), so that
        // comparison is only a sanity bound; refined 256-fold it must agree to 1e-5.
        let flux = r.flux(1);
        let rel = (s.flux_lm - flux).abs() / flux;
        assert!(rel < 0.2, "{name}: flux {} vs trapezoid {flux} ({rel:.4})", s.flux_lm);
        let fine = r.flux(256);
        assert!(
            (s.flux_lm - fine).abs() < 1e-5 * fine,
            "{name}: flux {} vs refined {fine}",
            s.flux_lm
        );
        // A spread past 180° is no cone: no angle, and no cut-off said.
        let cone = |a: Option<f64>| a.filter(|a| *a <= 180.0);
        let (beam, field) = (cone(r.spread(0.5)), cone(r.spread(0.1)));
        assert_eq!((s.beam_cut_off, s.field_cut_off), (beam.is_some(), field.is_some()), "{name}");
        for (got, want, what) in
            [(s.beam_angle_deg, beam, "beam"), (s.field_angle_deg, field, "field")]
        {
            match (got, want) {
                (Some(g), Some(w)) => assert!((g - w).abs() < 1e-9, "{name}: {what} {g} vs {w}"),
                (None, None) => {}
                other => panic!("{name}: {what} {other:?}"),
            }
        }
        eprintln!(
            "{name}: peak {:.1} cd, flux {:.1} lm (trapezoid {flux:.1}), beam {:?}, field {:?}",
            s.peak_cd, s.flux_lm, s.beam_angle_deg, s.field_angle_deg
        );
        count += 1;
    }
    assert!(count >= 29, "only {count} IES files found");
}

#[test]
fn info_json_reports_photometry() {
    let Some(path) = common::shared_data("lighting/ies/renderpipeline/tight_focused.ies") else {
        return;
    };
    let (code, out, err) = common::run_vitrine(&["info", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["kind"], "ies");
    assert_eq!(v["version"], "LM-63-1995");
    assert_eq!(v["photometric_type"], "C");
    assert!((v["peak_cd"].as_f64().unwrap() - 25790.0).abs() < 1e-6);
    for key in ["flux_lm", "beam_angle_deg", "field_angle_deg"] {
        assert!(v[key].as_f64().unwrap() > 0.0, "{key}");
    }
}

#[test]
fn malformed_ies_corpus_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let ok = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 45 90\n0\n100 50 0\n";
    let cases = [
        ("empty.ies", String::new(), "TILT"),
        ("cut.ies", ok[..ok.len() - 6].to_string(), "ends early"),
        ("typeb.ies", ok.replace("1 1 2 0 0 0", "1 2 2 0 0 0"), "type B"),
        ("units.ies", ok.replace("1 1 2 0 0 0", "1 1 7 0 0 0"), "units"),
        ("word.ies", ok.replace("100 50", "100 abc"), "not a number"),
        ("huge.ies", ok.replace("1 -1 1 3 1", "1 -1 1 9000 9000"), "truncated"),
        ("negative.ies", ok.replace("100 50", "100 -50"), "negative"),
        ("order.ies", ok.replace("0 45 90", "0 90 45"), "ascend"),
    ];
    for (name, text, needle) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        let (code, _, err) = common::run_vitrine(&["info", p.to_str().unwrap()]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(
            err.contains(name) && err.contains(needle) && err.trim().lines().count() == 1,
            "{name}: {err}"
        );
    }
}
