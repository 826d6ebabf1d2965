//! Deterministic workloads for `vitrine bench` and `benches/`: each prints or measures one
//! hot path on inputs generated in memory.

use std::time::Instant;

use glam::Vec3;
use serde::Serialize;

use crate::rti::eval::{Decode, PointLight};
use crate::rti::fit::{fit, FitOptions, Model};
use crate::rti::ptm::{Ptm, PtmFormat, PtmVersion};
use crate::rti::synth::{SynthCapture, SynthOptions};
use crate::rti::Rti;

/// One benchmark figure, printed as one JSON line.
#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    pub bench: String,
    /// Median over the repeats, nanoseconds per pixel.
    pub ns_per_px: f64,
    pub width: usize,
    pub height: usize,
    pub threads: usize,
    pub repeats: usize,
    /// All repeats, milliseconds.
    pub times_ms: Vec<f64>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn measure(name: &str, w: usize, h: usize, repeats: usize, mut f: impl FnMut()) -> BenchResult {
    f(); // warm-up
    let mut times: Vec<f64> = (0..repeats)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    let times_ms = times.clone();
    let med = median(&mut times);
    BenchResult {
        bench: name.into(),
        ns_per_px: med * 1e6 / (w * h) as f64,
        width: w,
        height: h,
        threads: rayon::current_num_threads(),
        repeats,
        times_ms,
    }
}

/// A synthetic 48-light capture of `w × h`.
pub fn fit_workload(w: usize, h: usize) -> crate::rti::capture::Capture {
    SynthCapture::render(&SynthOptions { width: w, height: h, lights: 48, seed: 7 }).to_capture()
}

/// A deterministic LRGB PTM of `w × h` with varied bytes.
pub fn relight_workload(w: usize, h: usize) -> Rti {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 24) as u8
    };
    Rti::Ptm(Ptm {
        version: PtmVersion::V1_2,
        format: PtmFormat::Lrgb,
        width: w,
        height: h,
        scale: [0.5, 0.5, 0.25, 0.5, 0.25, 1.0],
        bias: [167, 97, 0, 0, 0, 0],
        coeffs: (0..w * h * 6).map(|_| next()).collect(),
        rgb: (0..w * h * 3).map(|_| next()).collect(),
    })
}

/// `vitrine bench fit`: fit a synthetic 48-light 512×512 capture as PTM LRGB.
pub fn bench_fit(repeats: usize) -> BenchResult {
    let (w, h) = (512, 512);
    let capture = fit_workload(w, h);
    let opts = FitOptions { model: Model::PtmLrgb, ridge: None, linear: false };
    measure("fit-ptm-lrgb-48", w, h, repeats, || {
        let _ = std::hint::black_box(fit(&capture, &opts, &|_| {}));
    })
}

/// `vitrine bench relight`: relight a 4096×4096 LRGB PTM for one point light to 8-bit RGB.
pub fn bench_relight(repeats: usize) -> BenchResult {
    let (w, h) = (4096, 4096);
    let rti = relight_workload(w, h);
    let light = Vec3::new(-0.5, 0.2, 0.8).normalize();
    measure("relight-point-lrgb", w, h, repeats, || {
        let pl = PointLight::new(&rti, light, Decode::Viewer);
        std::hint::black_box(pl.image_8bit());
    })
}

/// The bundled scenes (scenes/*.scene.json), sorted by name.
pub fn bundled_scenes() -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    paths.retain(|p| p.to_string_lossy().ends_with(".scene.json"));
    paths.sort();
    paths
}

/// Every bundled scene with each of its presets (`None`: as saved).
pub fn bundled_presets(
) -> Result<Vec<(String, crate::scene::Scene)>, crate::scene::model::SceneError> {
    let mut out = Vec::new();
    for path in bundled_scenes() {
        let scene = crate::scene::Scene::load(&path)?;
        let stem = path
            .file_name()
            .map(|n| n.to_string_lossy().replace(".scene.json", ""))
            .unwrap_or_default();
        for preset in scene.document.presets.iter().map(|p| p.name.clone()).collect::<Vec<_>>() {
            out.push((format!("{stem}/{preset}"), scene.with_preset(&preset)?));
        }
        out.push((stem, scene));
    }
    Ok(out)
}

/// `vitrine bench envmap`: rasterise every bundled scene and preset (with the bounce) at
/// heights 128 and 256.
pub fn bench_envmap(repeats: usize) -> Result<Vec<BenchResult>, crate::scene::model::SceneError> {
    use crate::envmap::raster::{rasterise, RasterOptions};
    let mut results = Vec::new();
    for (name, scene) in bundled_presets()? {
        for height in [128, 256] {
            let opts = RasterOptions { height, ..RasterOptions::default() };
            results.push(measure(
                &format!("envmap-{name}-{height}"),
                2 * height,
                height,
                repeats,
                || {
                    std::hint::black_box(rasterise(&scene, &opts));
                },
            ));
        }
    }
    Ok(results)
}

/// The 1024×512 map the sampling benchmarks use: the sunny preset of the skylit room,
/// with the bounce (so every texel in front has light).
pub fn sample_workload() -> crate::envmap::LatLong {
    use crate::envmap::raster::{rasterise, RasterOptions};
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/c-skylit-room.scene.json");
    let scene = crate::scene::Scene::load(&path).and_then(|s| s.with_preset("sunny"));
    match scene {
        Ok(scene) => {
            rasterise(&scene, &RasterOptions { height: 512, ..RasterOptions::default() }).0
        }
        // Without the bundled scene: a procedural sky with a sun.
        Err(_) => crate::envmap::LatLong::from_fn(1024, 512, |d| {
            let sun = glam::DVec3::new(0.3, 0.8, -0.5).normalize();
            glam::DVec3::splat(d.y.max(0.0) + if d.dot(sun) > 0.9999 { 1e5 } else { 0.0 })
        }),
    }
}

/// `vitrine bench sample`: 64, 256 and 1024 lights from a 1024×512 map by each method, and
/// the minimum-angle merge of the 1024 median-cut lights at 5°.
pub fn bench_sample(repeats: usize) -> Vec<BenchResult> {
    use crate::sampling::{
        median_cut::median_cut, merge::merge_min_angle, sis::structured_importance,
    };
    let map = sample_workload();
    let (w, h) = (map.width(), map.height());
    let mut results = Vec::new();
    for count in [64, 256, 1024] {
        results.push(measure(&format!("sample-median-cut-{count}"), w, h, repeats, || {
            std::hint::black_box(median_cut(&map, count));
        }));
        results.push(measure(&format!("sample-sis-{count}"), w, h, repeats, || {
            std::hint::black_box(structured_importance(&map, count));
        }));
    }
    let lights = median_cut(&map, 1024);
    results.push(measure("merge-1024-at-5deg", w, h, repeats, || {
        std::hint::black_box(merge_min_angle(lights.clone(), 5f64.to_radians()));
    }));
    results
}
