//! The report: errors behave as they must (against `reference`, itself checked against an
//! f64 sum written here), the synthetic capture's model error, the stiff cases' bounds,
//! and the files a run writes.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use glam::DVec3;
use vitrine::envmap::LatLong;
use vitrine::relight::frame::ArtworkFrame;
use vitrine::relight::metrics::Reference;
use vitrine::relight::{relight, Environment, Method, Options};
use vitrine::report::{self, stiff, twin, Source, SourceKind};
use vitrine::rti::basis::ptm_basis;
use vitrine::rti::{Encoding, Rti};

const PROBES: [&str; 5] = ["uffizi", "grace", "pisa", "ennis", "wells"];

/// The five probes halved to 128 × 64 (the reference passes every texel), or, without the
/// shared data, one sky with a sun.
fn maps() -> Vec<(String, LatLong)> {
    let mut out = Vec::new();
    for p in PROBES {
        if let Some(path) = common::shared_data(&format!("lighting/hdr/probulator/{p}.hdr")) {
            let m = vitrine::envmap::read_map(&path).unwrap();
            out.push((p.to_string(), m.halved().unwrap()));
        }
    }
    if out.is_empty() {
        out.push(("sky with sun".into(), stiff::sky_with_sun(1e3)));
    }
    out
}

fn frame() -> ArtworkFrame {
    ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap()
}

fn opts(method: Method) -> Options {
    Options::new(method, Encoding::Linear, 1.0)
}

fn rel(a: &[f32], b: &[f32]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (*x as f64 - *y as f64).powi(2)).sum();
    let den: f64 = b.iter().map(|y| (*y as f64).powi(2)).sum();
    (num / den).sqrt()
}

fn image(rti: &Rti, map: &LatLong, o: &Options) -> Vec<f32> {
    relight(rti, &[Environment::Map(map.clone())], &frame(), o).unwrap().linear
}

#[test]
fn reference_is_the_f64_sum_over_every_texel() {
    // The reference against a brute force written here: each texel's centre, f64.
    let rti = stiff::positive_ptm();
    let map = stiff::sky_with_sun(10.0).halved().unwrap();
    let reference = image(&rti, &map, &opts(Method::Reference));
    let Rti::Ptm(p) = &rti else { unreachable!() };
    let f = frame();
    let mut brute = vec![0f32; reference.len()];
    for j in 0..map.height() {
        for i in 0..map.width() {
            let d = f.to_artwork(map.texel_direction(i, j));
            if d.z <= 0.0 {
                continue;
            }
            let l = map.get(i, j).as_dvec3() * map.texel_solid_angle(j);
            let b = ptm_basis(d.as_vec3());
            for y in 0..p.height {
                for x in 0..p.width {
                    let a = p.coefficients(x, y, 0);
                    let v = (0..6).map(|k| a[k] as f64 * b[k]).sum::<f64>().max(0.0) / 255.0;
                    let k = (y * p.width + x) * 3;
                    for c in 0..3 {
                        brute[k + c] += (p.rgb[k + c] as f64 / 255.0 * v * l[c]) as f32;
                    }
                }
            }
        }
    }
    // A midpoint rule at 64 × 32 against the reference's Gauss rule: they differ by the
    // midpoint's quadrature error, well under 1 %, and by far more than rounding.
    let e = rel(&reference, &brute);
    assert!(e < 1e-2 && e > 1e-7, "{e}");
}

#[test]
fn moments_is_the_reference_at_rounding_level_for_a_linear_ptm() {
    let rti = stiff::positive_ptm();
    for (name, map) in maps() {
        let m = image(&rti, &map, &opts(Method::Moments));
        let r = image(&rti, &map, &opts(Method::Reference));
        let e = rel(&m, &r);
        eprintln!("{name}: moments vs reference {e:.2e}");
        assert!(e < 2e-6, "{name}: {e}");
    }
}

#[test]
fn lights_error_falls_as_n_grows() {
    let rti = stiff::positive_ptm();
    for (name, map) in maps() {
        let truth = image(&rti, &map, &opts(Method::Moments));
        for sampler in [vitrine::sampling::Method::MedianCut, vitrine::sampling::Method::Sis] {
            let errs: Vec<f64> = [16, 256, 4096]
                .iter()
                .map(|&count| {
                    rel(
                        &image(&rti, &map, &Options { count, sampler, ..opts(Method::Lights) }),
                        &truth,
                    )
                })
                .collect();
            eprintln!("{name} {}: {errs:?}", sampler.name());
            assert!(errs[0] > errs[1] && errs[1] > errs[2], "{name} {}: {errs:?}", sampler.name());
        }
    }
}

#[test]
fn hsh_direct_is_never_worse_than_hsh_sh_at_equal_order() {
    // HSH fits (4, 9, 16 terms: orders 2, 3, 4) of a PTM's renderings at dome lights.
    let ptm = stiff::positive_ptm();
    let lights = vitrine::rti::synth::dome_lights(
        48,
        &mut <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(4),
    );
    let (nine, _) = twin::twin(&ptm, &lights).unwrap();
    for (name, map) in maps() {
        let reference = Reference::new(image(&nine, &map, &opts(Method::Reference)), 1.0);
        let direct = reference.compare(&image(&nine, &map, &opts(Method::HshDirect)));
        for order in [3, 4, 5] {
            let sh = reference.compare(&image(
                &nine,
                &map,
                &Options { sh_order: order, ..opts(Method::HshSh) },
            ));
            eprintln!(
                "{name}: order {order} SH {:.2e}, direct {:.2e}",
                sh.rel_rmse, direct.rel_rmse
            );
            assert!(direct.rel_rmse <= sh.rel_rmse * (1.0 + 1e-9), "{name} order {order}");
        }
    }
}

#[test]
fn the_synthetic_capture_reports_model_error_for_ptm_and_hsh() {
    let (_, map) = maps().remove(0);
    let rows = twin::Synthetic::new().unwrap().rows(&map, &frame(), 1.0).unwrap();
    for model in ["ptm-lrgb", "hsh9"] {
        let r = rows.iter().find(|r| r.model == model && r.method == "reference").unwrap();
        // The fit's own reference has no method error, and some model error.
        assert_eq!(r.vs_reference.rel_rmse, 0.0);
        assert!(
            r.vs_truth.finite && r.vs_truth.rel_rmse > 1e-3 && r.vs_truth.rel_rmse < 0.5,
            "{model}: {r:?}"
        );
        assert!(rows.iter().filter(|r| r.model == model).count() >= 2);
    }
}

#[test]
fn every_stiff_case_is_finite_and_within_its_bound() {
    let cases = stiff::all();
    assert!(cases.len() >= 29, "{}", cases.len());
    // The bounds this test holds each case to, stated here (not read from the case): by
    // the start of its name, the largest error the case may show.
    let bound_of = |name: &str| -> f64 {
        let table: [(&str, f64); 13] = [
            // Sky quadrature against Lambert's formula, openings of any size.
            ("opening ", 1e-5),
            // Within one of the 64 points the sun's disc is sampled at.
            ("the sun's disc", 1.0 / 64.0),
            ("sun 1e", if name.ends_with("moments") { 1e-4 } else { 2e-2 }),
            // Behind the plane a light must give exactly nothing.
            ("one light at 90.1°", 0.0),
            ("one light at 89.9°", 1e-5),
            ("a track light", 5e-3),
            ("min-angle", 1e-9),
            ("10⁶ lights", 1e-5),
            ("10⁶ texels", 1e-12),
            ("HSH light at 89.94°", 1e-5),
            ("PTM fit from nearly coplanar", 255.0),
            ("one light", 1e-5),
            // The clamping cases are named after their PTM.
            ("", 2e-4),
        ];
        table.iter().find(|(p, _)| name.starts_with(p)).map_or(0.0, |(_, b)| *b)
    };
    for c in &cases {
        let bound = bound_of(&c.name);
        assert!(
            c.finite && c.error <= bound,
            "{}: error {} over the test's bound {bound} ({})",
            c.name,
            c.error,
            c.what
        );
        assert!(c.holds() == (c.finite && c.error <= c.bound), "{}", c.name);
    }
    // The digits f32 loses are real: naive f32 is far worse than Kahan, which is near f32's ε.
    let (naive, kahan, f64sum) = stiff::summation();
    assert!(naive > 100.0 * kahan && kahan < 1e-6 && f64sum < 1e-12, "{naive} {kahan} {f64sum}");
    // Nearly coplanar lights: the condition number grows as the ring narrows.
    let fits = stiff::coplanar_fits();
    assert!(fits.windows(2).all(|w| w[1].1 > w[0].1), "{fits:?}");
}

#[test]
fn a_report_writes_its_tables_plots_and_summary() {
    let map = stiff::sky_with_sun(100.0).halved().unwrap();
    let scene =
        vitrine::scene::Scene::load(&common::scenes_dir().join("a-small-gallery.scene.json"))
            .unwrap();
    let sources = vec![
        Source { name: "sky".into(), kind: SourceKind::Map(map) },
        Source { name: "gallery".into(), kind: SourceKind::Scene(Box::new(scene)) },
    ];
    let art = vitrine::rti::RtiFile::load(&common::scenes_dir().join("artworks/gilded-icon.ptm"))
        .unwrap();
    let o = report::ReportOptions {
        side: 10,
        repeats: 1,
        stiff: false,
        map_height: 32,
        ..Default::default()
    };
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let rep = report::run(
        "gilded-icon.ptm",
        &art.rti,
        art.sidecar.encoding,
        &[],
        &sources,
        &o,
        &|d, t, _| {
            assert!(d <= t);
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        },
    )
    .unwrap();
    assert!(calls.into_inner() > 40);
    assert_eq!(rep.environments.len(), 2);
    // On a band-limited map the SH route and the direct projection agree: the normalisation.
    assert!((rep.normalisation.brightness_ratio - 1.0).abs() < 0.01, "{:?}", rep.normalisation);
    let dir = tempfile::tempdir().unwrap();
    report::output::write(&rep, dir.path()).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("rows.csv")).unwrap();
    let rows: usize = rep.environments.iter().map(|e| e.rows.len()).sum();
    assert_eq!(csv.lines().count(), rows + 1);
    assert!(csv.starts_with(report::output::CSV_HEADER));
    // Every method of the sweep is there; the grid only for the scene.
    for m in ["moments", "lights", "per-light", "hsh-sh", "hsh-direct"] {
        assert!(rep.environments.iter().all(|e| e.rows.iter().any(|r| r.method == m)), "{m}");
    }
    assert!(rep.environments[1].rows.iter().any(|r| r.curve.starts_with("grid")));
    assert!(!rep.environments[0].rows.iter().any(|r| r.curve.starts_with("grid")));
    assert!(rep.environments.iter().all(|e| e.rows.iter().all(|r| r.errors.finite)));
    let png = image::open(dir.path().join("plots/sky.png")).unwrap();
    assert_eq!((png.width(), png.height()), (1400, 900));
    // The plot is not blank: its curves are coloured.
    let coloured = png.to_rgb8().pixels().filter(|p| p[0] != p[1] || p[1] != p[2]).count();
    assert!(coloured > 1000, "{coloured}");
    let svg = std::fs::read_to_string(dir.path().join("plots/gallery.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("moments"));
    // The ΔE95 plot beside it, with the threshold and the live budget marked, and every
    // point labelled with its setting.
    let de = std::fs::read_to_string(dir.path().join("plots/gallery-de95.svg")).unwrap();
    assert!(de.contains("invisible below") && de.contains("live budget 33 ms"));
    assert!(svg.contains("live budget 33 ms") && !svg.contains("invisible below"));
    for r in &rep.environments[1].rows {
        assert!(de.contains(&r.setting.replace('&', "&amp;")), "{} labelled", r.setting);
    }
    assert!(image::open(dir.path().join("plots/sky-de95.png")).is_ok());
    let summary = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(summary.contains("(plots/sky-de95.png)"), "{summary}");
    // The adaptive light count: one row per budget under every environment, its count the
    // choice's, its preparation the choice's time at least; the summary sets it beside the
    // fixed counts.
    for e in &rep.environments {
        assert_eq!(e.auto.len(), report::AUTO_BUDGETS_DE95.len(), "{}", e.name);
        for a in &e.auto {
            let setting = format!("auto ΔE95≤{}", a.budget_de95);
            let row = e.rows.iter().find(|r| r.setting == setting).unwrap();
            assert_eq!((row.curve.as_str(), row.method), ("per-light (auto)", "per-light"));
            assert_eq!((row.lights, row.errors.de95), (a.lights, a.de95));
            assert!(row.prep_ms > 0.0 && a.choice_ms > 0.0, "{a:?}");
        }
    }
    // The live pick says whether it is invisible under every environment.
    assert!(rep.live.why.contains("invisible"), "{}", rep.live.why);
    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    for needle in [
        "default to",
        "HSH claim",
        "Model error",
        "leave out",
        "gallery",
        "adaptive light count",
        "smallest fixed N invisible",
    ] {
        assert!(md.contains(needle), "{needle}");
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("report.json")).unwrap()).unwrap();
    assert_eq!(json["environments"].as_array().unwrap().len(), 2);
}

#[test]
fn an_hsh_artwork_gets_the_hsh_sweep_and_a_ptm_twin() {
    let ptm = stiff::positive_ptm();
    let (hsh, _) = twin::twin(&ptm, &[]).unwrap();
    let sources = vec![Source {
        name: "sky".into(),
        kind: SourceKind::Map(stiff::sky_with_sun(30.0).halved().unwrap()),
    }];
    let o = report::ReportOptions {
        side: 8,
        repeats: 1,
        stiff: false,
        synthetic: false,
        ..Default::default()
    };
    let rep =
        report::run("twin.rti", &hsh, Encoding::Linear, &[], &sources, &o, &|_, _, _| {}).unwrap();
    assert_eq!(rep.artwork_model, "hsh");
    assert_eq!(rep.twin.model, "ptm-lrgb");
    let rows = &rep.environments[0].rows;
    for (model, method) in [
        ("hsh", "hsh-direct"),
        ("hsh", "hsh-sh"),
        ("hsh", "lights"),
        ("hsh", "per-light"),
        ("ptm-twin", "moments"),
        ("ptm-twin", "lights"),
    ] {
        assert!(rows.iter().any(|r| r.model == model && r.method == method), "{model} {method}");
    }
    assert_eq!(rep.environments[0].claim.len(), 8);
    assert!(rep.recommendation.setting.is_some());
}

#[test]
fn report_without_an_environment_is_a_one_line_error() {
    let art = common::scenes_dir().join("artworks/gilded-icon.ptm");
    let (code, _, err) =
        common::run_vitrine(&["report", art.to_str().unwrap(), "-o", "/tmp/vitrine-no-report"]);
    assert_ne!(code, 0);
    assert!(err.contains("--env") && err.lines().count() == 1, "{err}");
    // A map that is not there: the file named, one line, no panic.
    let (code, _, err) = common::run_vitrine(&[
        "report",
        art.to_str().unwrap(),
        "--env",
        "/nonexistent/probe.hdr",
        "-o",
        "/tmp/vitrine-no-report",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("/nonexistent/probe.hdr")
            && err.lines().count() == 1
            && !err.contains("panicked"),
        "{err}"
    );
}

/// A GPU that takes `ms` for every per-light frame, counting its calls.
#[derive(Debug)]
struct FakeGpu {
    ms: f64,
    calls: std::sync::atomic::AtomicUsize,
}

impl report::GpuFrameTimer for FakeGpu {
    fn adapter(&self) -> String {
        "fake GPU (test)".into()
    }

    fn per_light_ms(&self, rti: &Rti, _: Encoding, lights: &[(DVec3, DVec3)]) -> Option<f64> {
        assert!(rti.width() > 0 && !lights.is_empty());
        self.calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Some(self.ms)
    }
}

#[test]
fn the_live_budget_reads_the_gpu_frame_where_a_gpu_timed_it() {
    let ptm = stiff::positive_ptm();
    let sources = vec![Source {
        name: "sky".into(),
        kind: SourceKind::Map(stiff::sky_with_sun(30.0).halved().unwrap()),
    }];
    let run = |gpu: Option<std::sync::Arc<FakeGpu>>| {
        let o = report::ReportOptions {
            side: 8,
            repeats: 1,
            stiff: false,
            synthetic: false,
            gpu: gpu.map(|g| g as std::sync::Arc<dyn report::GpuFrameTimer>),
            ..Default::default()
        };
        // sRGB-encoded: the sums decode their total and are visibly off; per-light is not.
        report::run("a.ptm", &ptm, Encoding::Srgb, &[], &sources, &o, &|_, _, _| {}).unwrap()
    };
    let cpu = run(None);
    let rows = &cpu.environments[0].rows;
    // Without a GPU nothing is timed there, and the rows that could be live were re-timed
    // in interleaved rounds: their frame is still preparation plus the pixels scaled.
    assert!(rows.iter().all(|r| r.gpu_frame_ms.is_none()));
    assert!(cpu.retiming.rows > 0 && cpu.retiming.rounds == 3, "{:?}", cpu.retiming);
    assert_eq!(cpu.retiming.gpu_adapter, None);
    let px = (ptm.width() * ptm.height()) as f64;
    for r in rows {
        let want = r.prep_ms + r.pixel_ns * px * 1e-6;
        assert!((r.frame_ms - want).abs() <= 1e-9 * want.max(1.0), "{r:?}");
    }
    // A GPU far too slow for a live frame: no per-light setting is live, and each per-light
    // row it timed reads its frame.
    let slow = std::sync::Arc::new(FakeGpu { ms: 1e4, calls: Default::default() });
    let rep = run(Some(slow.clone()));
    let timed: Vec<_> =
        rep.environments[0].rows.iter().filter(|r| r.gpu_frame_ms.is_some()).collect();
    assert!(!timed.is_empty());
    assert!(timed.iter().all(|r| r.method == "per-light" && r.model == "ptm"));
    assert!(timed.iter().all(|r| r.gpu_frame_ms.unwrap() >= 1e4 + r.prep_ms - 1e-9));
    assert_eq!(slow.calls.load(std::sync::atomic::Ordering::Relaxed), rep.retiming.gpu_rows);
    assert_eq!(rep.retiming.gpu_adapter.as_deref(), Some("fake GPU (test)"));
    let live = rep.live.setting.clone().unwrap();
    assert!(!live.starts_with("per-light"), "{live}");
    assert!(rep.live.why.contains("fake GPU"), "{}", rep.live.why);
    // Stills keep the CPU's time.
    assert!(rep.recommendation.why.contains("this machine"), "{}", rep.recommendation.why);
    // A GPU that draws any per-light frame in a microsecond: the live pick is per-light,
    // the least visible of the settings, within the budget at its GPU frame.
    let fast = std::sync::Arc::new(FakeGpu { ms: 1e-3, calls: Default::default() });
    let rep = run(Some(fast));
    let live = rep.live.setting.clone().unwrap();
    assert!(live.starts_with("per-light"), "{live}: {}", rep.live.why);
    assert!(rep.live.worst_frame_ms <= report::LIVE_FRAME_MS, "{:?}", rep.live);
    let csv = report::output::rows_csv(&rep);
    assert!(csv.lines().next().unwrap().ends_with(",gpu_frame_ms"));
}
