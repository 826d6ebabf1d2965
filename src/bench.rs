//! Deterministic workloads for `vitrine bench` and `benches/`: each prints or measures one
//! hot path on inputs generated in memory.

use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;

use crate::rti::eval::{Decode, PointLight};
use crate::rti::fit::{fit, FitOptions, Model};
use crate::rti::ptm::{Ptm, PtmFormat, PtmVersion};
use crate::rti::synth::{SynthCapture, SynthOptions};
use crate::rti::Rti;
use crate::stats::median;

/// One benchmark figure, printed as one JSON line.
#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    /// Which workload: "fit-ptm-lrgb-48", "envmap-a-small-gallery-256", "sample-sis-256".
    pub bench: String,
    /// Median over the repeats, nanoseconds per pixel.
    pub ns_per_px: f64,
    /// Width of the workload's image or map in pixels; `ns_per_px` divides by
    /// `width × height`.
    pub width: usize,
    /// Height of the workload's image or map in pixels.
    pub height: usize,
    /// Threads in rayon's pool when it ran (2 on this project's shared build machine).
    pub threads: usize,
    /// Timed runs after the one warm-up run.
    pub repeats: usize,
    /// All repeats, milliseconds.
    pub times_ms: Vec<f64>,
}

fn measure(name: &str, w: usize, h: usize, repeats: usize, mut f: impl FnMut()) -> BenchResult {
    f(); // warm-up
    let mut times = crate::stats::times_ms(repeats, &mut f);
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

/// `vitrine bench relight`: figures of the relight hot paths on one 4096×4096 LRGB PTM.
#[derive(Debug, Clone, Serialize)]
pub struct RelightBench {
    /// The `moments` relight into 8-bit RGBA display pixels (exposure and tone curve
    /// included), its fields at the top level of the JSON line.
    #[serde(flatten)]
    pub main: BenchResult,
    /// A bare streaming pass over the same bytes (9 read, 4 written per pixel): the
    /// faster of the two below.
    pub streaming_ns_per_px: f64,
    /// Over the file's interleaved bytes.
    pub streaming_file_ns_per_px: f64,
    /// Over the kernel's planes ([`crate::relight::fast::LrgbPlanes`]).
    pub streaming_planes_ns_per_px: Option<f64>,
    /// The kernel's time over the faster streaming pass's, the median over rounds that
    /// run the three passes in turn (the target is at most 1.5).
    pub ratio_to_streaming: f64,
    /// The same sums into linear RGB floats (the EXR path).
    pub linear_ns_per_px: f64,
    /// One point light to 8-bit RGB, RTIViewer's decode.
    pub point_light_ns_per_px: f64,
    /// New lights: the sums, pixel weights and display tables for 1024 lights, µs.
    pub light_update_us_1024: f64,
    /// Of which the sums alone (Eq. 3's six per channel), µs.
    pub sums_update_us_1024: f64,
    /// And the kernel for new weights and tables (integer weights, tone pieces), µs.
    pub kernel_update_us: f64,
    /// New map: the exact moments of a 512×256 map, µs.
    pub moments_update_us_512x256: f64,
    /// The same display image by the wgpu compute pass (upload of weights and tables,
    /// dispatch, read-back), where an adapter exists.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu_ns_per_px: Option<f64>,
    /// The adapter `gpu_ns_per_px` ran on, as wgpu names it ("llvmpipe", a GPU's name).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu_adapter: Option<String>,
    /// The kernel build `ns_per_px` ran (see [`crate::relight::fast::Build`]).
    pub build: String,
    /// Each build this CPU runs on one thread over one 4096-pixel row held in cache: the
    /// kernel's arithmetic without the memory traffic.
    pub in_cache_ns_per_px: Vec<BuildFigure>,
}

/// One kernel build's in-cache figure in [`RelightBench::in_cache_ns_per_px`].
#[derive(Debug, Clone, Serialize)]
pub struct BuildFigure {
    /// The build, as [`crate::relight::fast::Build`]'s `Debug` names it ("Avx2").
    pub build: String,
    /// Median nanoseconds per pixel, one thread, the row in cache.
    pub ns_per_px: f64,
}

/// [`RelightBench::in_cache_ns_per_px`]: the median of nine rounds of 200 frames of one
/// 4096 × 2 image on a one-thread pool.
fn bench_builds(weights: &crate::relight::weights::Weights, exposure: f64) -> Vec<BuildFigure> {
    use crate::relight::fast::{Build, LrgbKernel, LrgbPlanes};
    let (w, h) = (4096, 2);
    let rti = relight_workload(w, h);
    let (Some(planes), Some(k), Ok(pool)) = (
        LrgbPlanes::new(&rti),
        LrgbKernel::new(weights, &weights.display_luts(exposure)),
        rayon::ThreadPoolBuilder::new().num_threads(1).build(),
    ) else {
        return Vec::new();
    };
    let mut out = vec![0u8; w * h * 4];
    pool.install(|| {
        Build::available()
            .into_iter()
            .map(|build| {
                let mut rounds: Vec<f64> = (0..9)
                    .map(|_| {
                        let t = Instant::now();
                        for _ in 0..200 {
                            planes.display_with(build, &k, &mut out);
                            std::hint::black_box(&out);
                        }
                        t.elapsed().as_secs_f64() * 1e9 / (200 * w * h) as f64
                    })
                    .collect();
                BuildFigure { build: format!("{build:?}"), ns_per_px: median(&mut rounds) }
            })
            .collect()
    })
}

/// The bare streaming pass of [`RelightBench::streaming_ns_per_px`]: reads every
/// coefficient and colour byte, writes RGBA.
pub fn streaming_pass(rti: &Rti, out: &mut [u8]) {
    let Rti::Ptm(p) = rti else { return };
    let w = p.width;
    out.par_chunks_mut(w * 4).enumerate().for_each(|(y, dst)| {
        let (dst, _) = dst.as_chunks_mut::<4>();
        let (c, _) = p.coeffs[y * w * 6..(y + 1) * w * 6].as_chunks::<6>();
        let (rgb, _) = p.rgb[y * w * 3..(y + 1) * w * 3].as_chunks::<3>();
        for ((d, a), c3) in dst.iter_mut().zip(c).zip(rgb) {
            *d = [c3[0] ^ a[0], c3[1] ^ a[1], c3[2] ^ a[2], a[3] ^ a[4] ^ a[5]];
        }
    });
}

/// `vitrine bench relight`: the figures of [`RelightBench`] for a 4096 × 4096
/// [`relight_workload`] lit by [`sample_workload_small`]. The kernel and the two streaming
/// passes run interleaved for `repeats` rounds (at least one) after a warm-up round; the
/// linear and point-light paths at most 3 times.
pub fn bench_relight(repeats: usize) -> RelightBench {
    use crate::relight::display::display_image_into;
    use crate::relight::fast::{LrgbKernel, LrgbPlanes};
    use crate::relight::frame::ArtworkFrame;
    use crate::relight::grid::{linear_image, SumGrid};
    use crate::relight::sums::Sums;
    use crate::relight::weights::Weights;
    let (w, h) = (4096, 4096);
    let rti = relight_workload(w, h);
    let map = sample_workload_small();
    let frame = ArtworkFrame::facing(glam::DVec3::NEG_Z, glam::DVec3::Y).unwrap_or(ArtworkFrame {
        right: glam::DVec3::NEG_X,
        up: glam::DVec3::Y,
        normal: glam::DVec3::NEG_Z,
    });
    let sums = Sums::ptm_moments(&map, &frame, 1.0);
    let weights = Weights::new(&rti, &sums, crate::rti::Encoding::Srgb);
    let exposure = 1.0 / sums.illuminance_ratio().max(1e-12);
    // The artwork's bytes laid out once, as a live preview (and the GPU upload) does; both
    // passes write into one reused buffer, as a preview does each frame. Each frame builds
    // its kernel (display tables included) from the weights.
    let planes = LrgbPlanes::new(&rti);
    let mut out = vec![0u8; w * h * 4];
    // Three passes, interleaved round by round so that the noise of a shared machine hits
    // them alike: the kernel, and the floor, a bare pass over the file's interleaved bytes
    // and one over the kernel's planes (the faster of the two counts).
    let mut pass = |which: usize| {
        match (which, &planes) {
            (0, Some(p)) => match LrgbKernel::new(&weights, &weights.display_luts(exposure)) {
                Some(k) => p.display_into(&k, &mut out),
                None => display_image_into(&rti, &weights, exposure, &mut out),
            },
            (0, None) => display_image_into(&rti, &weights, exposure, &mut out),
            (1, _) => streaming_pass(&rti, &mut out),
            (_, Some(p)) => p.stream_into(&mut out),
            (_, None) => streaming_pass(&rti, &mut out),
        }
        std::hint::black_box(&out);
    };
    let rounds: Vec<[f64; 3]> = (0..=repeats.max(1))
        .map(|_| {
            std::array::from_fn(|which| {
                let t = Instant::now();
                pass(which);
                t.elapsed().as_secs_f64() * 1e3
            })
        })
        .skip(1) // warm-up
        .collect();
    let per_px = |ms: f64| ms * 1e6 / (w * h) as f64;
    let column = |k: usize| {
        let mut v: Vec<f64> = rounds.iter().map(|r| r[k]).collect();
        per_px(median(&mut v))
    };
    let mut ratios: Vec<f64> = rounds.iter().map(|r| r[0] / r[1].min(r[2])).collect();
    let ratio = median(&mut ratios);
    let main = BenchResult {
        bench: "relight-moments-lrgb-rgba8".into(),
        ns_per_px: column(0),
        width: w,
        height: h,
        threads: rayon::current_num_threads(),
        repeats,
        times_ms: rounds.iter().map(|r| r[0]).collect(),
    };
    let (stream_file, stream_planes) = (column(1), column(2));
    let grid = SumGrid::single(sums.clone());
    let linear = measure("linear", w, h, repeats.min(3), || {
        std::hint::black_box(linear_image(&rti, &grid, crate::rti::Encoding::Srgb));
    });
    let light = Vec3::new(-0.5, 0.2, 0.8).normalize();
    let point = measure("relight-point-lrgb", w, h, repeats.min(3), || {
        let pl = PointLight::new(&rti, light, Decode::Viewer);
        std::hint::black_box(pl.image_8bit());
    });
    let lights = crate::sampling::median_cut::median_cut(&map, 1024);
    let time_us = |f: &mut dyn FnMut()| {
        let mut t: Vec<f64> = (0..repeats.max(3))
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        median(&mut t)
    };
    let light_update = time_us(&mut || {
        let s = Sums::from_lights(&lights, &frame, crate::rti::basis::Basis::Ptm, 1.0);
        let wt = Weights::new(&rti, &s, crate::rti::Encoding::Srgb);
        std::hint::black_box(wt.display_luts(1.0));
    });
    let sums_update = time_us(&mut || {
        std::hint::black_box(Sums::from_lights(
            &lights,
            &frame,
            crate::rti::basis::Basis::Ptm,
            1.0,
        ));
    });
    let luts = weights.display_luts(exposure);
    let kernel_update = time_us(&mut || {
        std::hint::black_box(LrgbKernel::new(&weights, &luts));
    });
    let moments_update = time_us(&mut || {
        std::hint::black_box(Sums::ptm_moments(&map, &frame, 1.0));
    });
    let (gpu_ns_per_px, gpu_adapter) = bench_gpu(&rti, &weights, exposure, repeats);
    RelightBench {
        gpu_ns_per_px,
        gpu_adapter,
        build: format!("{:?}", crate::relight::fast::Build::best()),
        in_cache_ns_per_px: bench_builds(&weights, exposure),
        main,
        streaming_ns_per_px: stream_file.min(stream_planes),
        streaming_file_ns_per_px: stream_file,
        streaming_planes_ns_per_px: planes.as_ref().map(|_| stream_planes),
        ratio_to_streaming: ratio,
        linear_ns_per_px: linear.ns_per_px,
        point_light_ns_per_px: point.ns_per_px,
        light_update_us_1024: light_update,
        sums_update_us_1024: sums_update,
        kernel_update_us: kernel_update,
        moments_update_us_512x256: moments_update,
    }
}

/// `vitrine bench per-light`: the per-light kernel on the workload of issue
/// 'live-and-right' — 256 median-cut lights of [`sample_workload_small`] on a 1024 × 1024
/// sRGB-encoded LRGB PTM ([`relight_workload`]) generated in memory, to display bytes
/// (exposure, tone curve, sRGB), on every core. One JSON line.
#[derive(Debug, Clone, Serialize)]
pub struct PerLightBench {
    /// The workload's name.
    pub bench: String,
    /// Median nanoseconds per light per pixel of the fastest build (the one the product
    /// runs), lights counted as those evaluated (in front of the artwork, of some colour).
    pub ns_per_light_pixel: f64,
    /// The build `ns_per_light_pixel` ran.
    pub build: String,
    /// Each build this CPU runs, on every core.
    pub builds: Vec<PerLightBuild>,
    /// Lights sampled (median cut).
    pub lights_sampled: usize,
    /// Of which in front of the artwork and evaluated per pixel.
    pub lights: usize,
    /// Width of the artwork, pixels.
    pub width: usize,
    /// Height of the artwork, pixels.
    pub height: usize,
    /// Threads in rayon's pool.
    pub threads: usize,
    /// Timed runs per build after one warm-up.
    pub repeats: usize,
    /// The fastest build's runs, milliseconds (a frame: lights to display bytes).
    pub times_ms: Vec<f64>,
    /// The same frame with a 3 × 3 grid of nodes, each with its own 256 lights (every
    /// pixel blends four nodes), milliseconds (median).
    pub grid3_frame_ms: f64,
    /// The frame's cost that does not grow with the lights (rows laid out, the output and
    /// the display bytes): the frame with one light, nanoseconds per pixel (median).
    pub fixed_ns_per_px: f64,
    /// One 1280 × 800 preview frame of a 2048 × 2048 artwork, 3 × 3 grid, 256 lights per
    /// node, on a hardware GPU, milliseconds ([`PerLightBench::gpu_adapter`]; none on a
    /// software adapter).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu_frame_ms: Option<f64>,
    /// The adapter `gpu_frame_ms` ran on, or the software adapter that was not timed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu_adapter: Option<String>,
}

/// One build's figure in [`PerLightBench::builds`].
#[derive(Debug, Clone, Serialize)]
pub struct PerLightBuild {
    /// The build, as [`crate::relight::fast::Build`]'s `Debug` names it ("Avx512").
    pub build: String,
    /// Median nanoseconds per light per pixel, every core.
    pub ns_per_light_pixel: f64,
}

/// [`PerLightBench`]: every build in turn, `repeats` runs each after a warm-up.
pub fn bench_per_light(repeats: usize) -> PerLightBench {
    use crate::relight::display::display_from_linear;
    use crate::relight::fast::Build;
    use crate::relight::frame::ArtworkFrame;
    use crate::relight::per_light::per_light_with;
    let (w, h) = (1024, 1024);
    let rti = relight_workload(w, h);
    let map = sample_workload_small();
    // The skylit room's artwork frame (the map is rasterised at it), else one facing the
    // procedural sky's horizon.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/c-skylit-room.scene.json");
    let frame = match crate::scene::Scene::load(&path) {
        Ok(scene) => ArtworkFrame::of(&scene.artwork),
        Err(_) => {
            ArtworkFrame { right: glam::DVec3::X, up: glam::DVec3::Z, normal: glam::DVec3::Y }
        }
    };
    let sampled = crate::sampling::median_cut::median_cut(&map, 256);
    let lights: Vec<(glam::DVec3, glam::DVec3)> =
        sampled.iter().map(|l| (frame.to_artwork(l.direction), l.rgb)).collect();
    let evaluated = lights.iter().filter(|(d, c)| d.z > 0.0 && *c != glam::DVec3::ZERO).count();
    let ratio = crate::color::luminance(lights.iter().map(|(d, c)| *c * d.z.max(0.0)).sum());
    let exposure = if ratio > 0.0 { 1.0 / ratio } else { 1.0 };
    let nodes = vec![lights.clone()];
    let frame_ms = |build: Build, nodes: &[Vec<(glam::DVec3, glam::DVec3)>]| {
        let t = Instant::now();
        let linear = per_light_with(build, &rti, nodes, crate::rti::Encoding::Srgb);
        std::hint::black_box(display_from_linear(&linear, exposure));
        t.elapsed().as_secs_f64() * 1e3
    };
    let per = |ms: f64| ms * 1e6 / (evaluated.max(1) * w * h) as f64;
    let mut best_times = Vec::new();
    let builds: Vec<PerLightBuild> = Build::available()
        .into_iter()
        .map(|build| {
            frame_ms(build, &nodes); // warm-up
            let times: Vec<f64> = (0..repeats.max(1)).map(|_| frame_ms(build, &nodes)).collect();
            if best_times.is_empty() {
                best_times = times.clone();
            }
            let mut t = times;
            PerLightBuild { build: format!("{build:?}"), ns_per_light_pixel: per(median(&mut t)) }
        })
        .collect();
    // Nine nodes: the map turned a little per node, so each has lights of its own.
    let grid: Vec<Vec<(glam::DVec3, glam::DVec3)>> = (0..9)
        .map(|n| {
            let turn = glam::DQuat::from_rotation_y((n as f64 - 4.0) * 0.05);
            lights.iter().map(|(d, c)| (turn * *d, *c)).collect()
        })
        .collect();
    let mut grid_times: Vec<f64> =
        (0..repeats.clamp(1, 3)).map(|_| frame_ms(Build::best(), &grid)).collect();
    let one = vec![lights.iter().copied().filter(|(d, _)| d.z > 0.0).take(1).collect()];
    let mut fixed: Vec<f64> =
        (0..repeats.clamp(1, 5)).map(|_| frame_ms(Build::best(), &one)).collect();
    let (gpu_frame_ms, gpu_adapter) = bench_gpu_per_light(repeats);
    let mut t = best_times.clone();
    PerLightBench {
        bench: "per-light-lrgb-srgb-256".into(),
        ns_per_light_pixel: per(median(&mut t)),
        build: format!("{:?}", Build::best()),
        builds,
        lights_sampled: sampled.len(),
        lights: evaluated,
        width: w,
        height: h,
        threads: rayon::current_num_threads(),
        repeats: repeats.max(1),
        times_ms: best_times,
        grid3_frame_ms: median(&mut grid_times),
        fixed_ns_per_px: median(&mut fixed) * 1e6 / (w * h) as f64,
        gpu_frame_ms,
        gpu_adapter,
    }
}

/// The GPU preview's per-light frame ([`crate::gpu::bench_per_light_frame`]) where the
/// GPU path and a hardware adapter exist; a software adapter (lavapipe: half a minute a
/// frame) is named with no figure.
#[cfg(feature = "gpu")]
fn bench_gpu_per_light(repeats: usize) -> (Option<f64>, Option<String>) {
    match crate::gpu::GpuContext::new() {
        Ok(ctx) if ctx.software => (None, Some(format!("{} (software: not timed)", ctx.adapter))),
        Ok(_) => match crate::gpu::bench_per_light_frame(repeats) {
            Some((ms, adapter)) => (Some(ms), Some(adapter)),
            None => (None, None),
        },
        Err(_) => (None, None),
    }
}

#[cfg(not(feature = "gpu"))]
fn bench_gpu_per_light(_repeats: usize) -> (Option<f64>, Option<String>) {
    (None, None)
}

#[cfg(feature = "gpu")]
fn bench_gpu(
    rti: &Rti,
    weights: &crate::relight::weights::Weights,
    exposure: f64,
    repeats: usize,
) -> (Option<f64>, Option<String>) {
    let Rti::Ptm(p) = rti else { return (None, None) };
    let Ok(ctx) = crate::gpu::GpuContext::new() else { return (None, None) };
    let Ok(gpu) = crate::gpu::GpuRelighter::new(ctx, p) else { return (None, None) };
    let Some(kernel) =
        crate::relight::fast::LrgbKernel::new(weights, &weights.display_luts(exposure))
    else {
        return (None, None);
    };
    let r = measure("gpu", p.width, p.height, repeats.min(3), || {
        std::hint::black_box(gpu.render(&kernel).ok());
    });
    (Some(r.ns_per_px), Some(gpu.adapter().to_string()))
}

#[cfg(not(feature = "gpu"))]
fn bench_gpu(
    _: &Rti,
    _: &crate::relight::weights::Weights,
    _: f64,
    _: usize,
) -> (Option<f64>, Option<String>) {
    (None, None)
}

/// A 512×256 map for the relight benchmark: the skylit room's sunny preset, or a
/// procedural sky without the bundled scene.
pub fn sample_workload_small() -> crate::envmap::LatLong {
    use crate::envmap::raster::{rasterise, RasterOptions};
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/c-skylit-room.scene.json");
    match crate::scene::Scene::load(&path).and_then(|s| s.with_preset("sunny")) {
        Ok(scene) => rasterise(&scene, &RasterOptions::default()).0,
        Err(_) => {
            crate::envmap::LatLong::from_fn(512, 256, |d| glam::DVec3::splat(d.y.max(0.0) + 0.1))
        }
    }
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

/// `vitrine bench app`: the live app's two costs while a fixture is dragged in a
/// 20-fixture scene — the lighting thread's work per drag step (CPU: rasterising the grid,
/// sums, lux), and the GPU preview's draw of a 4-megapixel artwork (on whatever adapter
/// wgpu finds).
#[cfg(feature = "app")]
#[derive(Debug, Clone, Serialize)]
pub struct AppBench {
    /// Fixtures in the dragged scene: the default scene filled up to 20.
    pub fixtures: usize,
    /// Per map height `[height, ms]`: median milliseconds of the lighting thread per drag
    /// step (one fixture of the 20 at a new position each time), through the thread's
    /// cache of per-fixture shares as the app runs it.
    pub drag_step_ms: Vec<(usize, f64)>,
    /// Per map height `[height, ms]`: the same steps with everything rasterised anew (an
    /// empty cache each step: what a drag cost before the cache).
    pub full_relight_ms: Vec<(usize, f64)>,
    /// Per map height `[height, ms]`: one fixture's dimming changed each step, through the
    /// cache.
    pub dimming_step_ms: Vec<(usize, f64)>,
    /// Per map height `[height, ms]`: of a drag step, the rasterising of the grid's maps
    /// alone (the rest: sampling or sums, the lux figures, the method's error readout).
    pub drag_raster_ms: Vec<(usize, f64)>,
    /// Per map height `[height, ms]`: the method's error readout of a drag step's frame,
    /// which the lighting thread measures after sending the frame (and skips when the
    /// next step is already waiting).
    pub error_readout_ms: Vec<(usize, f64)>,
    /// The cache's bytes after the drag steps at the largest height, and its bound.
    pub cache_bytes: (usize, usize),
    /// Side k of the k × k grid of relighting nodes across the artwork (3 for 3 × 3).
    pub grid: usize,
    /// The adapter the preview ran on, as wgpu names it; `None` where none was found
    /// and the preview figures are `None` too.
    pub preview_adapter: Option<String>,
    /// Median milliseconds to draw a 1280×800 preview of a 2048×2048 LRGB PTM (3×3 grid)
    /// into an offscreen texture, read-back included.
    pub preview_frame_ms: Option<f64>,
    /// The same 30 frames submitted back to back, one read-back at the end: per frame.
    pub preview_frame_ms_pipelined: Option<f64>,
    /// Uploading new lighting (the 3×3 grid of sums and the lux grid).
    pub lighting_upload_us: Option<f64>,
}

/// `vitrine bench app`: [`AppBench`]'s figures, each the median of at least three runs
/// (`repeats` or more); an error where the default scene or sample artwork cannot be read.
#[cfg(feature = "app")]
pub fn bench_app(repeats: usize) -> Result<AppBench, String> {
    use crate::app::worker::{light_reweighting, light_with, Job, Settings};
    use crate::scene::edit::{Editor, PaletteItem};
    let mut ed =
        Editor::open(std::path::Path::new(crate::DEFAULT_SCENE)).map_err(|e| e.to_string())?;
    let kinds =
        [PaletteItem::Spot10, PaletteItem::Spot24, PaletteItem::Spot36, PaletteItem::WallWasher];
    let mut k = 0;
    while ed.doc.fixtures.len() < 20 {
        ed.add(&kinds[k % kinds.len()])?;
        k += 1;
    }
    let art = crate::rti::RtiFile::load(std::path::Path::new(crate::SAMPLE_ARTWORK))
        .map_err(|e| e.to_string())?;
    let mut drag_step_ms = Vec::new();
    let mut full_relight_ms = Vec::new();
    let mut dimming_step_ms = Vec::new();
    let mut drag_raster_ms = Vec::new();
    let mut error_readout_ms = Vec::new();
    let mut cache_bytes = (0, 0);
    let mut grid = 1;
    #[derive(Clone, Copy, PartialEq)]
    enum Step {
        Drag,
        Full,
        Dim,
    }
    for height in [32, 64, 128] {
        let mut cache = crate::envmap::RasterCache::default();
        for step in [Step::Full, Step::Drag, Step::Dim] {
            let mut times = Vec::new();
            let mut raster = Vec::new();
            let mut readout = Vec::new();
            for r in 0..repeats.max(3) + 1 {
                match step {
                    Step::Drag | Step::Full => {
                        if let Some(p) = ed.position(0) {
                            ed.set_position(0, p + glam::DVec3::new(0.01, 0.0, 0.0));
                        }
                    }
                    Step::Dim => {
                        let d = ed.dimming(1);
                        ed.set_dimming(1, if d > 0.5 { d - 0.05 } else { d + 0.05 });
                    }
                }
                let job = Job {
                    generation: r as u64,
                    doc: ed.doc.clone(),
                    artwork: ed.artwork,
                    path: ed.path.clone(),
                    sides: vec![None],
                    settings: Settings { map_height: height, ..Settings::default() },
                    exposure: crate::relight::Exposure::Auto { ev: 0.0 },
                    adaptation: crate::color::adapt::Adaptation::default(),
                    cpu_image: false,
                    export: None,
                    view: None,
                };
                let t = Instant::now();
                // As the lighting thread answers a step during a gesture (the frame it
                // sends at rest, sampled afresh, follows only when no step waits).
                let (f, check) = if step == Step::Full {
                    light_with(&job, &art, &mut crate::envmap::RasterCache::default())?
                } else {
                    light_reweighting(&job, &art, &mut cache)?
                };
                let elapsed = t.elapsed().as_secs_f64() * 1e3;
                if step == Step::Drag && r > 0 {
                    let t = Instant::now();
                    std::hint::black_box(check.and_then(|c| c.de95(&art.rti)));
                    readout.push(t.elapsed().as_secs_f64() * 1e3);
                }
                // The first step of each kind warms the cache (and the caches of the CPU).
                if r > 0 {
                    times.push(elapsed);
                    raster.push(f.timings.lighting.raster_ms);
                }
                grid = f.k;
            }
            let row = (height, median(&mut times));
            match step {
                Step::Drag => {
                    drag_step_ms.push(row);
                    drag_raster_ms.push((height, median(&mut raster)));
                    error_readout_ms.push((height, median(&mut readout)));
                }
                Step::Full => full_relight_ms.push(row),
                Step::Dim => dimming_step_ms.push(row),
            }
        }
        cache_bytes = (cache.bytes(), cache.limit());
    }
    let (adapter, frame, pipelined, upload) =
        bench_preview(repeats).unwrap_or((None, None, None, None));
    Ok(AppBench {
        fixtures: ed.doc.fixtures.len(),
        drag_step_ms,
        full_relight_ms,
        dimming_step_ms,
        drag_raster_ms,
        error_readout_ms,
        cache_bytes,
        grid,
        preview_adapter: adapter,
        preview_frame_ms: frame,
        preview_frame_ms_pipelined: pipelined,
        lighting_upload_us: upload,
    })
}

/// `vitrine bench app --artwork FILE`: one artwork in the app as it opens and as its
/// lighting changes, on the path the app takes for it (the GPU preview relighting per
/// fragment, or the lighting thread's CPU image where the adapter cannot draw the layout,
/// or draws `per-light` in software).
#[cfg(feature = "app")]
#[derive(Debug, Clone, Serialize)]
pub struct AppArtworkBench {
    /// The artwork as given.
    pub artwork: String,
    /// Its kind ("PTM_FORMAT_LRGB", "Relight web rbf mrgb, 9 planes").
    pub kind: String,
    /// Width and height, pixels.
    pub size_px: (usize, usize),
    /// `"gpu"`: the preview relights on the GPU; `"cpu"`: the lighting thread's image is
    /// what the preview shows.
    pub preview_path: &'static str,
    /// Why the CPU path, where it is taken.
    pub cpu_because: Option<String>,
    /// The adapter wgpu found ("name (backend)"), and whether it is a software one.
    pub adapter: Option<String>,
    /// Whether the adapter is a CPU implementation (lavapipe): its figures are not a GPU's.
    pub software_adapter: bool,
    /// The live method and light count (the app's defaults).
    pub method: String,
    /// The preview's size, pixels.
    pub view_px: (u32, u32),
    /// Opening: the file read, the default scene lit by the lighting thread (a cold
    /// cache) and, on the GPU path, the preview built and a 1280 × 800 frame drawn and
    /// read back; on the CPU path the lighting thread's frame carries the image.
    pub first_frame_ms: f64,
    /// A lighting change (one fixture's dimming, as a slider step): the lighting thread's
    /// answer through its cache and the finished 1280 × 800 preview frame, median.
    pub lighting_frame_ms: f64,
    /// The frame at rest that follows a step whose lights were re-weighted (sampled afresh
    /// and, on the CPU path, the view's window at its full level where the step drew it a
    /// level coarser), median; `None` where no step was re-weighted.
    pub rest_frame_ms: Option<f64>,
    /// Levels of the artwork's pyramid ([`crate::rti::pyramid`]), its own included.
    pub pyramid_levels: usize,
    /// Building the averaged levels, ms: part of the first frame for artworks up to
    /// [`crate::app::worker::PYRAMID_AT_ONCE_PIXELS`], after it (from point-sampled levels)
    /// for larger ones.
    pub pyramid_ms: f64,
    /// Pixels the CPU path relights a frame at rest: its base level whole and the view's
    /// window (0 on the GPU path).
    pub cpu_pixels_relit: usize,
    /// Of which the lighting thread (median).
    pub lighting_thread_ms: f64,
    /// Of which the preview's upload, draw and read-back (median; 0 on the CPU path).
    pub draw_ms: f64,
    /// Lighting changes timed.
    pub repeats: usize,
}

/// [`AppArtworkBench`] for the artwork at `path` in the default scene.
#[cfg(feature = "app")]
pub fn bench_app_artwork(
    path: &std::path::Path,
    repeats: usize,
) -> Result<AppArtworkBench, String> {
    use crate::app::worker::{light_levels, Job, Settings};
    use crate::gpu::preview::{Layout, PreviewRenderer, ViewGpu};
    let ed = crate::scene::edit::Editor::open(std::path::Path::new(crate::DEFAULT_SCENE))
        .map_err(|e| e.to_string())?;
    let ctx = crate::gpu::GpuContext::new().ok();
    let settings = Settings::default();
    let (vw, vh) = (1280u32, 800u32);
    let t0 = Instant::now();
    let art = crate::rti::RtiFile::load(path).map_err(|e| e.to_string())?;
    // The lighting thread builds the pyramid as it loads the artwork.
    // As the lighting thread: the averaged pyramid at once for small artworks, else the
    // first frame from a point-sampled one and the averaged one built after it (timed
    // apart, not in the first frame).
    use crate::rti::pyramid::Pyramid;
    let at_once = art.rti.width() * art.rti.height() <= crate::app::worker::PYRAMID_AT_ONCE_PIXELS;
    let t = Instant::now();
    let mut levels =
        if at_once { Pyramid::build(&art.rti, |_, _| {}) } else { Pyramid::sampled(&art.rti) };
    let mut pyramid_ms = t.elapsed().as_secs_f64() * 1e3;
    let enc = art.sidecar.encoding;
    // The app's choice (`VitrineApp::cpu_image`): a preview where the adapter draws the
    // layout, per-light's image on the CPU where the adapter is software.
    let mut cpu_because = None;
    let mut renderer = None;
    match &ctx {
        None => cpu_because = Some("no GPU adapter".to_string()),
        Some(c) => {
            let fmt = wgpu::TextureFormat::Rgba8Unorm;
            match PreviewRenderer::with_levels(&c.device, fmt, &art.rti, &levels, enc, None) {
                Ok(r) if Layout::of(&art.rti).is_some() => renderer = Some(r),
                Ok(_) => {
                    cpu_because =
                        Some(format!("the GPU preview has no layout for {}", art.rti.kind()))
                }
                Err(e) => cpu_because = Some(e.to_string()),
            }
        }
    }
    let software = ctx.as_ref().is_some_and(|c| c.software);
    if renderer.is_some() && software && settings.method.is_per_light() {
        cpu_because = Some(format!(
            "{} on a software adapter is drawn by the CPU kernel",
            settings.method.name()
        ));
        renderer = None;
    }
    let mut ed = ed;
    let cpu_image = renderer.is_none();
    // The app's windows of the artwork's pyramid for the view fitted in 1280 × 800.
    use eframe::egui;
    let panel = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(vw as f32, vh as f32));
    let (aw, ah) = (art.rti.width() as f32, art.rti.height() as f32);
    let fit = (vw as f32 / aw).min(vh as f32 / ah);
    let art_rect = egui::Rect::from_center_size(panel.center(), egui::vec2(aw, ah) * fit);
    let window = crate::app::preview::cpu_view_window(
        &art.rti,
        crate::relight::frame::Hang::UPRIGHT,
        panel,
        art_rect,
        1.0,
    )
    .1;
    if let (Some(r), Some(c)) = (renderer.as_mut(), &ctx) {
        let base = r.residency().base_level;
        if let Some((_, w)) = crate::app::preview::view_window(
            &art.rti,
            crate::relight::frame::Hang::UPRIGHT,
            base,
            panel,
            art_rect,
            1.0,
        ) {
            r.set_window(&c.queue, levels.level(&art.rti, w.level), Some(&w))
                .map_err(|e| e.to_string())?;
        }
    }
    let job = |ed: &crate::scene::edit::Editor, generation: u64| Job {
        generation,
        doc: ed.doc.clone(),
        artwork: ed.artwork,
        path: ed.path.clone(),
        sides: vec![None],
        settings: settings.clone(),
        exposure: crate::relight::Exposure::Auto { ev: 0.0 },
        adaptation: crate::color::adapt::Adaptation::default(),
        cpu_image,
        export: None,
        view: Some(window),
    };
    let view = ViewGpu { exposure: [1.0, 1.0], ..ViewGpu::default() };
    let draw = |r: &mut PreviewRenderer, f: &crate::app::worker::Frame| -> Result<(), String> {
        let (Some(c), Some(l)) = (&ctx, &f.lighting) else { return Ok(()) };
        r.set(&c.device, &c.queue, l).map_err(|e| e.to_string())?;
        let px =
            r.render_offscreen(&c.device, &c.queue, &view, vw, vh).map_err(|e| e.to_string())?;
        std::hint::black_box(px);
        Ok(())
    };
    let mut cache = crate::envmap::RasterCache::default();
    let (first, _) = light_levels(&job(&ed, 0), &art, &levels, &mut cache, false)?;
    if let Some(r) = renderer.as_mut() {
        draw(r, &first)?;
    }
    let first_frame_ms = t0.elapsed().as_secs_f64() * 1e3;
    if !at_once {
        let t = Instant::now();
        levels = Pyramid::build(&art.rti, |_, _| {});
        pyramid_ms = t.elapsed().as_secs_f64() * 1e3;
        if let (Some(r), Some(c)) = (renderer.as_mut(), &ctx) {
            r.set_levels(&c.queue, &art.rti, &levels);
        }
    }
    let (mut total, mut thread, mut drawn, mut rest) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut pixels = 0;
    for i in 0..repeats.max(3) + 1 {
        let d = ed.dimming(0);
        ed.set_dimming(0, if d > 0.5 { d - 0.05 } else { d + 0.05 });
        let t = Instant::now();
        let (f, _) = light_levels(&job(&ed, i as u64 + 1), &art, &levels, &mut cache, true)?;
        let lit = t.elapsed().as_secs_f64() * 1e3;
        if let Some(r) = renderer.as_mut() {
            draw(r, &f)?;
        }
        let all = t.elapsed().as_secs_f64() * 1e3;
        // The frame at rest that follows a re-weighted one, as the lighting thread sends it.
        let t = Instant::now();
        if f.lights_reweighted {
            let (g, _) = light_levels(&job(&ed, i as u64 + 1), &art, &levels, &mut cache, false)?;
            if let Some(r) = renderer.as_mut() {
                draw(r, &g)?;
            }
            pixels = relit_pixels(&g);
        }
        // The first step fills the kept partitions.
        if i > 0 {
            total.push(all);
            thread.push(lit);
            drawn.push(all - lit);
            if f.lights_reweighted {
                rest.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
    }
    let first_pixels = relit_pixels(&first);
    Ok(AppArtworkBench {
        artwork: path.display().to_string(),
        kind: art.rti.kind(),
        size_px: (art.rti.width(), art.rti.height()),
        preview_path: if renderer.is_some() { "gpu" } else { "cpu" },
        cpu_because,
        adapter: ctx.as_ref().map(|c| c.adapter.clone()),
        software_adapter: software,
        method: format!("{} {}", settings.method.name(), settings.count),
        view_px: (vw, vh),
        first_frame_ms,
        lighting_frame_ms: median(&mut total),
        rest_frame_ms: (!rest.is_empty()).then(|| median(&mut rest)),
        pyramid_levels: levels.levels(),
        pyramid_ms,
        cpu_pixels_relit: pixels.max(first_pixels),
        lighting_thread_ms: median(&mut thread),
        draw_ms: median(&mut drawn),
        repeats: total.len(),
    })
}

/// Pixels a frame's CPU images hold (every side's base level and window).
#[cfg(feature = "app")]
fn relit_pixels(f: &crate::app::worker::Frame) -> usize {
    f.sides
        .iter()
        .map(|s| {
            s.image_window.map_or(0, |w| w.pixels()) + s.detail.as_ref().map_or(0, |d| d.0.pixels())
        })
        .sum()
}

#[cfg(feature = "app")]
type PreviewFigures = (Option<String>, Option<f64>, Option<f64>, Option<f64>);

#[cfg(feature = "app")]
fn bench_preview(repeats: usize) -> Option<PreviewFigures> {
    use crate::gpu::preview::{Lighting, NodeGpu, PreviewRenderer, ViewGpu};
    let ctx = crate::gpu::GpuContext::new().ok()?;
    let rti = relight_workload(2048, 2048);
    let mut r = PreviewRenderer::new(
        &ctx.device,
        wgpu::TextureFormat::Rgba8Unorm,
        &rti,
        crate::rti::Encoding::Srgb,
    )
    .ok()?;
    let map = sample_workload_small();
    let frame = crate::relight::frame::ArtworkFrame::facing(glam::DVec3::Z, glam::DVec3::Y)?;
    let sums = crate::relight::sums::Sums::ptm_moments(&map, &frame, 1.0);
    let node = NodeGpu::new(&rti, &sums);
    let lighting = Lighting { k: 3, nodes: vec![node; 9], lux_grid: 12, lux: vec![100.0; 144] };
    let mut up = Vec::new();
    for _ in 0..repeats.max(3) {
        let t = Instant::now();
        r.set_lighting(&ctx.device, &ctx.queue, &lighting);
        up.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let view = ViewGpu { scale: [1.0, 1.0], exposure: [2.0, 2.0], ..ViewGpu::default() };
    r.render_offscreen(&ctx.device, &ctx.queue, &view, 1280, 800).ok()?;
    let mut times = Vec::new();
    for _ in 0..repeats.max(3) {
        let t = Instant::now();
        r.render_offscreen(&ctx.device, &ctx.queue, &view, 1280, 800).ok()?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let t = Instant::now();
    let n = 30;
    r.render_frames(&ctx.device, &ctx.queue, &view, 1280, 800, n).ok()?;
    let pipelined = t.elapsed().as_secs_f64() * 1e3 / n as f64;
    Some((
        Some(ctx.adapter.clone()),
        Some(median(&mut times)),
        Some(pipelined),
        Some(median(&mut up)),
    ))
}

/// One bundled scene's board in `vitrine bench board`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BoardBench {
    /// `board-` and the scene's name ("board-a-small-gallery").
    pub bench: String,
    /// Panels on the board: one per preset (2 to 4 for the bundled scenes).
    pub panels: usize,
    /// The sheet's size in pixels, width then height (A3 at 300 dpi: 4961 × 3508).
    pub page_px: (usize, usize),
    /// The whole board: lighting, drawing and PNG encoding (the disk write aside), median
    /// of the repeats, seconds.
    pub median_s: f64,
    /// Of which lighting the panels (rasterising, sums, images, the reference).
    pub lighting_median_s: f64,
    /// Threads in rayon's pool when it ran.
    pub threads: usize,
    /// Boards built (at least one).
    pub repeats: usize,
    /// Every repeat's whole-board time, seconds (the 10 s target applies to each).
    pub times_s: Vec<f64>,
}

/// `vitrine bench board`: a board of every preset of each bundled scene with the bundled
/// artwork, as `vitrine board SCENE --all -o BOARD.png` makes it.
pub fn bench_board(repeats: usize) -> Result<Vec<BoardBench>, String> {
    use crate::board::{self, BoardOptions};
    let art = crate::rti::RtiFile::load(std::path::Path::new(crate::SAMPLE_ARTWORK))
        .map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for path in bundled_scenes() {
        let scene = crate::scene::Scene::load(&path).map_err(|e| e.to_string())?;
        let presets = board::resolve_presets(&scene, &[], true).map_err(|e| e.to_string())?;
        let opts = BoardOptions { presets, date: "bench".into(), ..BoardOptions::default() };
        let mut times = Vec::new();
        let mut lighting = Vec::new();
        let mut panels = 0;
        let mut page = (0, 0);
        for _ in 0..repeats.max(1) {
            let t = Instant::now();
            let b = board::build(&scene, &art, "gilded-icon.ptm", &opts, &|_, _, _| {})
                .map_err(|e| e.to_string())?;
            let sheet = board::draw::render(&b)?;
            std::hint::black_box(crate::imageio::png_bytes(sheet.width, sheet.height, &sheet.rgb)?);
            times.push(t.elapsed().as_secs_f64());
            lighting.push(b.build_s);
            panels = b.panels.len();
            page = (sheet.width, sheet.height);
        }
        let name = path
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().replace(".scene.json", ""));
        out.push(BoardBench {
            bench: format!("board-{name}"),
            panels,
            page_px: page,
            times_s: times.clone(),
            median_s: median(&mut times),
            lighting_median_s: median(&mut lighting),
            threads: rayon::current_num_threads(),
            repeats: repeats.max(1),
        });
    }
    Ok(out)
}
