//! The GPU path: every shader validates with naga (no GPU needed), the uniform blocks'
//! layouts match naga's, and on whatever adapter wgpu finds (lavapipe in CI) the compute
//! pass equals its Rust twin and the app's preview shader equals the CPU relight it twins,
//! for every byte layout, by sums and per light; `relight --gpu` writes the CPU's image.
//! Without an adapter those tests skip, saying why.
#![cfg(feature = "gpu")]
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use vitrine::envmap::LatLong;
use vitrine::gpu::relight::ParamsGpu;
use vitrine::gpu::{shaders, GpuContext, GpuRelighter};
use vitrine::relight::display::display_image;
use vitrine::relight::fast::{relight_pixel, LrgbKernel};
use vitrine::relight::frame::ArtworkFrame;
use vitrine::relight::sums::Sums;
use vitrine::relight::weights::Weights;
use vitrine::rti::ptm::{Ptm, PtmFormat, PtmVersion};
use vitrine::rti::{Encoding, Rti};

#[test]
fn every_shader_validates() {
    for (name, source) in shaders::all() {
        shaders::validate(name, source).unwrap();
    }
    // Every entry point the GPU paths build pipelines from is there.
    let entries = |source: &str| -> Vec<String> {
        shaders::validate("", source).unwrap().entry_points.iter().map(|e| e.name.clone()).collect()
    };
    assert_eq!(entries(shaders::RELIGHT), ["main"]);
    let mut preview = entries(shaders::PREVIEW);
    preview.sort();
    assert_eq!(preview, ["cs_per_light", "fs_blit", "fs_main", "vs_main"]);
    // A broken shader is caught, naming the file.
    let e = shaders::validate("broken.wgsl", "fn main( {").unwrap_err();
    assert!(e.contains("broken.wgsl"), "{e}");
}

#[test]
fn params_layout_matches_naga() {
    let module = shaders::validate("relight.wgsl", shaders::RELIGHT).unwrap();
    let (_, var) =
        module.global_variables.iter().find(|(_, v)| v.name.as_deref() == Some("params")).unwrap();
    let naga::TypeInner::Struct { members, span } = &module.types[var.ty].inner else {
        panic!("params is not a struct")
    };
    assert_eq!(*span as usize, ParamsGpu::SIZE);
    assert_eq!(std::mem::size_of::<ParamsGpu>(), ParamsGpu::SIZE);
    let offsets: Vec<(String, u32)> =
        members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset)).collect();
    assert_eq!(
        offsets,
        [
            ("w", 0),
            ("c0", 96),
            ("inv", 112),
            ("width", 128),
            ("height", 132),
            ("pad0", 136),
            ("pad1", 140)
        ]
        .map(|(n, o)| (n.to_string(), o))
    );
    assert_eq!(std::mem::offset_of!(ParamsGpu, c0), 96);
    assert_eq!(std::mem::offset_of!(ParamsGpu, inv), 112);
    assert_eq!(std::mem::offset_of!(ParamsGpu, width), 128);
}

fn workload(w: usize, h: usize) -> (Rti, Box<LrgbKernel>, Weights) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let rti = Rti::Ptm(Ptm {
        version: PtmVersion::V1_2,
        format: PtmFormat::Lrgb,
        width: w,
        height: h,
        scale: [0.6, 0.55, 0.4, 0.9, 0.8, 1.1],
        bias: [140, 130, 128, 100, 110, 20],
        coeffs: (0..w * h * 6).map(|_| rng.random()).collect(),
        rgb: (0..w * h * 3).map(|_| rng.random()).collect(),
    });
    let frame = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
    let map =
        LatLong::from_fn(64, 32, |d| DVec3::new(1.0 + 2.0 * d.y.max(0.0), 1.1, 0.9 + d.x.abs()));
    let sums = Sums::ptm_moments(&map, &frame, 1.0);
    let weights = Weights::new(&rti, &sums, Encoding::Srgb);
    let kernel =
        LrgbKernel::new(&weights, &weights.display_luts(0.8 / sums.illuminance_ratio())).unwrap();
    (rti, kernel, weights)
}

/// The Rust twin against the CPU display kernel (both on the CPU): the same image to one
/// level (their sums add in different orders).
#[test]
fn twin_matches_the_cpu_kernel() {
    let (rti, _, weights) = workload(37, 23);
    let Rti::Ptm(p) = &rti else { panic!() };
    let luts = weights.display_luts(0.8);
    let k2 = LrgbKernel::new(&weights, &luts).unwrap();
    let cpu = display_image(&rti, &weights, 0.8);
    for i in 0..p.width * p.height {
        let a: [u8; 6] = p.coeffs[i * 6..i * 6 + 6].try_into().unwrap();
        let c: [u8; 3] = p.rgb[i * 3..i * 3 + 3].try_into().unwrap();
        let twin = relight_pixel(&k2, &a, &c);
        for ch in 0..4 {
            assert!(
                (twin[ch] as i32 - cpu[i * 4 + ch] as i32).abs() <= 1,
                "pixel {i}: {twin:?} vs {:?}",
                &cpu[i * 4..i * 4 + 4]
            );
        }
    }
}

/// The adapter wgpu finds; without one `None` after saying why, unless
/// `VITRINE_REQUIRE_GPU` is set (CI), where that is a failure.
fn context() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(c) => Some(c),
        Err(e) if std::env::var_os("VITRINE_REQUIRE_GPU").is_none() => {
            eprintln!("SKIP: {e}");
            None
        }
        Err(e) => panic!("VITRINE_REQUIRE_GPU is set but: {e}"),
    }
}

#[test]
fn gpu_relight_equals_its_twin() {
    let Some(ctx) = context() else { return };
    let (rti, kernel, _) = workload(129, 67);
    let Rti::Ptm(p) = &rti else { panic!() };
    let gpu = GpuRelighter::new(ctx, p).unwrap();
    eprintln!("adapter: {}", gpu.adapter());
    let out = gpu.render(&kernel).unwrap();
    assert_eq!(out.len(), 129 * 67 * 4);
    let mut off = 0;
    for i in 0..p.width * p.height {
        let a: [u8; 6] = p.coeffs[i * 6..i * 6 + 6].try_into().unwrap();
        let c: [u8; 3] = p.rgb[i * 3..i * 3 + 3].try_into().unwrap();
        let twin = relight_pixel(&kernel, &a, &c);
        for ch in 0..4 {
            let d = (twin[ch] as i32 - out[i * 4 + ch] as i32).abs();
            assert!(d <= 1, "pixel {i}: twin {twin:?} gpu {:?}", &out[i * 4..i * 4 + 4]);
            off += (d > 0) as usize;
        }
    }
    assert!(off * 100 < p.width * p.height * 4, "{off} channels off by one");
}

#[test]
fn preview_layouts_match_naga() {
    use vitrine::gpu::preview::{NodeGpu, VIEW_SIZE};
    let module = shaders::validate("preview.wgsl", shaders::PREVIEW).unwrap();
    let span_of = |name: &str| {
        let (_, var) =
            module.global_variables.iter().find(|(_, v)| v.name.as_deref() == Some(name)).unwrap();
        match &module.types[var.ty].inner {
            naga::TypeInner::Struct { members, span } => (
                *span,
                members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect::<Vec<_>>(),
            ),
            naga::TypeInner::Array { base, stride, .. } => match &module.types[*base].inner {
                naga::TypeInner::Struct { members, .. } => (
                    *stride,
                    members
                        .iter()
                        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                        .collect(),
                ),
                _ => (*stride, Vec::new()),
            },
            _ => panic!("{name}: not a struct or array"),
        }
    };
    let (span, members) = span_of("view");
    assert_eq!(span as usize, VIEW_SIZE);
    // The order and offsets `PreviewRenderer::view_bytes` writes.
    let expect = [
        ("offset", 0),
        ("scale", 8),
        ("width", 16),
        ("height", 20),
        ("stride", 24),
        ("terms", 28),
        ("channel_offset", 32),
        ("has_rgb", 48),
        ("srgb", 52),
        ("k", 56),
        ("sides", 60),
        ("exposure", 64),
        ("split", 72),
        ("overlay", 76),
        ("lux_grid", 80),
        ("lux_scale", 84),
        ("target_srgb", 88),
        ("per_light", 92),
        ("row0", 96),
        ("channel_phi", 100),
        ("colour_inline", 104),
        ("hang", 108),
        ("regions", 112),
        ("adapt", 176),
    ];
    assert_eq!(members, expect.map(|(n, o)| (n.to_string(), o)));
    let (stride, members) = span_of("nodes");
    assert_eq!(stride as usize, NodeGpu::SIZE);
    assert_eq!(members, [("u", 0), ("c0", 256), ("weight", 272)].map(|(n, o)| (n.to_string(), o)));
}

/// The bundled icon, the default scene's 3 × 3 grid of maps at height 32 and the
/// artwork's frame.
fn icon_in_the_default_scene() -> (Rti, Vec<vitrine::relight::Environment>, ArtworkFrame) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let icon = vitrine::rti::RtiFile::load(&root.join("artworks/gilded-icon.ptm")).unwrap().rti;
    let scene = vitrine::scene::Scene::load(&root.join("a-small-gallery.scene.json")).unwrap();
    let envs = vitrine::relight::pipeline::environments(
        &scene,
        3,
        &vitrine::envmap::raster::RasterOptions { height: 32, ..Default::default() },
    );
    (icon, envs, ArtworkFrame::of(&scene.artwork))
}

/// The preview shader against the CPU path it twins (`linear_image` over a K × K grid, then
/// `display_from_linear`), one fragment per texel, for every byte layout it reads.
#[test]
fn gpu_preview_equals_the_cpu_relight() {
    use vitrine::color::adapt::{Adaptation, Cat};
    use vitrine::gpu::preview::{Lighting, NodeGpu, PreviewRenderer, ViewGpu};
    use vitrine::relight::display::display_adapted;
    use vitrine::relight::grid::{linear_image, SumGrid};
    use vitrine::rti::hsh::Hsh;
    let Some(ctx) = context() else { return };
    // The bundled icon in the default scene's 3 × 3 grid of maps (spots near the artwork,
    // so the nodes differ).
    let (icon, envs, frame) = icon_in_the_default_scene();
    let grid_for = |rti: &Rti| -> SumGrid {
        let nodes = envs
            .iter()
            .map(|env| {
                let vitrine::relight::Environment::Map(m) = env else { panic!() };
                match rti {
                    Rti::Ptm(_) => Sums::ptm_moments(m, &frame, 40.0),
                    Rti::Hsh(_) | Rti::Web(_) => Sums::from_texels(m, &frame, rti.basis(), 40.0),
                }
            })
            .collect();
        SumGrid { k: 3, nodes }
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let (w, h) = (61, 47);
    let mut bytes = |n: usize| -> Vec<u8> { (0..n).map(|_| rng.random_range(60..200)).collect() };
    let ptm = |format: PtmFormat, coeffs: Vec<u8>, rgb: Vec<u8>| {
        Rti::Ptm(Ptm {
            version: PtmVersion::V1_2,
            format,
            width: w,
            height: h,
            scale: [0.6, 0.6, 0.3, 0.6, 0.6, 1.0],
            bias: [127, 127, 127, 127, 127, 0],
            coeffs,
            rgb,
        })
    };
    let mut cases = vec![
        ("icon LRGB sRGB", icon, Encoding::Srgb),
        ("PTM RGB linear", ptm(PtmFormat::Rgb, bytes(w * h * 18), Vec::new()), Encoding::Linear),
        ("PTM LUM sRGB", ptm(PtmFormat::Lum, bytes(w * h * 6), Vec::new()), Encoding::Srgb),
        (
            "HSH 9 sRGB",
            Rti::Hsh(Hsh {
                width: w,
                height: h,
                terms: 9,
                basis_type: 2,
                scale: vec![1.0, 0.4, 0.4, 0.4, 0.2, 0.2, 0.2, 0.2, 0.2],
                bias: vec![0.0, -0.2, -0.2, -0.2, -0.1, -0.1, -0.1, -0.1, -0.1],
                data: bytes(w * h * 27),
            }),
            Encoding::Srgb,
        ),
    ];
    // Relight's web format, every basis and colour space relight-cli writes (sRGB).
    for (name, rti) in web_folders() {
        cases.push((name, rti, Encoding::Srgb));
    }
    for (name, rti, encoding) in cases {
        let grid = grid_for(&rti);
        let mut r =
            PreviewRenderer::new(&ctx.device, wgpu::TextureFormat::Rgba8Unorm, &rti, encoding)
                .unwrap();
        let nodes = grid.nodes.iter().map(|s| NodeGpu::new(&rti, s)).collect();
        r.set_lighting(
            &ctx.device,
            &ctx.queue,
            &Lighting { k: 3, nodes, lux_grid: 1, lux: vec![0.0] },
        );
        let exposure = 1.0 / grid.nodes[4].illuminance_ratio();
        let view = ViewGpu { exposure: [exposure as f32; 2], ..ViewGpu::default() };
        let (rw, rh) = (rti.width(), rti.height());
        let linear = linear_image(&rti, &grid, encoding);
        // As a camera sees it, then adapted wholly to the centre's 3000 K light (a matrix
        // far from the identity): the shader's `adapt` is the CPU's `Cat`.
        let warm = grid.nodes[4].illuminance;
        let adapted = Cat::new(Adaptation::Full, warm, 200.0);
        assert!(warm.x > 1.5 * warm.z && !adapted.is_identity(), "{warm}");
        for (how, cat) in [("", Cat::IDENTITY), (", adapted", adapted)] {
            let view = ViewGpu { adapt: [cat.columns(); 2], ..view };
            let gpu =
                r.render_offscreen(&ctx.device, &ctx.queue, &view, rw as u32, rh as u32).unwrap();
            let cpu = display_adapted(&linear, exposure, &cat);
            assert_eq!(gpu.len(), cpu.len());
            let mut worst = 0;
            let mut off = 0usize;
            let mut lit = 0usize;
            for (k, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
                if k % 4 == 3 {
                    continue;
                }
                let d = (*g as i32 - *c as i32).abs();
                worst = worst.max(d);
                off += (d > 1) as usize;
                lit += (*c > 10 && *c < 245) as usize;
            }
            let channels = rw * rh * 3;
            eprintln!("{name}{how}: worst {worst} levels, {off} of {channels} channels off by more than 1");
            assert!(
                lit * 2 > channels,
                "{name}{how}: most of the image is neither black nor white"
            );
            assert!(worst <= 1, "{name}{how}: worst {worst} levels, {off} channels > 1 level");
        }
    }
}

/// A capture hung turned or mirrored: the preview drawn over the hung picture (its `hang`
/// code, offset and scale in the hung picture's uv) is the upright preview turned and
/// mirrored pixel for pixel, as `Hang::apply` turns the PNGs.
#[test]
fn the_preview_shows_a_capture_as_it_hangs() {
    use vitrine::gpu::preview::{Lighting, NodeGpu, PreviewRenderer, ViewGpu};
    use vitrine::relight::frame::Hang;
    use vitrine::relight::grid::SumGrid;
    let Some(ctx) = context() else { return };
    let (rti, envs, frame) = icon_in_the_default_scene();
    let nodes: Vec<Sums> = envs
        .iter()
        .map(|env| {
            let vitrine::relight::Environment::Map(m) = env else { panic!() };
            Sums::ptm_moments(m, &frame, 40.0)
        })
        .collect();
    let grid = SumGrid { k: 3, nodes };
    let mut r =
        PreviewRenderer::new(&ctx.device, wgpu::TextureFormat::Rgba8Unorm, &rti, Encoding::Srgb)
            .unwrap();
    let gpu_nodes = grid.nodes.iter().map(|s| NodeGpu::new(&rti, s)).collect();
    r.set_lighting(
        &ctx.device,
        &ctx.queue,
        &Lighting { k: 3, nodes: gpu_nodes, lux_grid: 1, lux: vec![0.0] },
    );
    let e = (1.0 / grid.nodes[4].illuminance_ratio()) as f32;
    let (w, h) = (rti.width(), rti.height());
    let upright = r
        .render_offscreen(
            &ctx.device,
            &ctx.queue,
            &ViewGpu { exposure: [e; 2], ..ViewGpu::default() },
            w as u32,
            h as u32,
        )
        .unwrap();
    for turns in 0..4u8 {
        for mirror in [false, true] {
            let hang = Hang { turns, mirror };
            let (hw, hh) = hang.size(w, h);
            let view = ViewGpu { exposure: [e; 2], hang: hang.code(), ..ViewGpu::default() };
            let hung =
                r.render_offscreen(&ctx.device, &ctx.queue, &view, hw as u32, hh as u32).unwrap();
            let want = hang.apply(&upright, 4, w, h);
            assert_eq!(hung.len(), want.len());
            let worst = hung.iter().zip(&want).map(|(a, b)| (*a as i32 - *b as i32).abs()).max();
            assert!(worst <= Some(1), "{}: worst {worst:?} levels", hang.describe());
        }
    }
    // Not a picture that a turn leaves alone: the quarter turn differs from upright.
    assert_ne!(w, h, "a non-square capture shows the swap of width and height");
}

// ---- per-light ----

use vitrine::gpu::per_light::{NodeLight, PackedLights, PerLightRelighter};
use vitrine::gpu::preview::{PerLightLighting, PreviewRenderer, ViewGpu};
use vitrine::relight::display::display_from_linear;
use vitrine::relight::per_light::per_light_grid;
use vitrine::rti::hsh::Hsh;

/// The largest difference of two RGBA8 images over their colour channels, and the share of
/// the reference's channels neither black nor white (a lit, varied image, so that the
/// agreement is not vacuous).
fn compare(gpu: &[u8], cpu: &[u8]) -> (i32, f64) {
    assert_eq!(gpu.len(), cpu.len());
    let (mut worst, mut lit, mut n) = (0, 0usize, 0usize);
    for (k, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        if k % 4 == 3 {
            continue;
        }
        worst = worst.max((*g as i32 - *c as i32).abs());
        lit += (*c > 10 && *c < 245) as usize;
        n += 1;
    }
    (worst, lit as f64 / n as f64)
}

/// An exposure that shows the image's mean at about a fifth of full scale.
fn exposure_for(linear: &[f32]) -> f64 {
    let mean = linear.iter().map(|v| *v as f64).sum::<f64>() / linear.len() as f64;
    if mean > 0.0 {
        0.2 / mean
    } else {
        1.0
    }
}

/// Small PTMs and HSHs of every layout, through the crate's writers and readers (JPEG-LRGB,
/// which is read only, as the reader leaves it in memory: the LRGB layout), with
/// deterministic varied bytes about each coefficient's bias, so that lights from every
/// side give values from black to past white.
fn per_light_models() -> Vec<(&'static str, Rti)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(29);
    let (w, h) = (23, 17);
    let mut ptm = |format: PtmFormat| {
        let n = w * h * if format == PtmFormat::Rgb { 18 } else { 6 };
        // a0..a2 (the quadratic terms) about their bias, a5 (the constant) high.
        let coeffs = (0..n)
            .map(|i| match i % 6 {
                5 => rng.random_range(150..255),
                3 | 4 => rng.random_range(40..215),
                _ => rng.random_range(90..165),
            })
            .collect();
        let rgb = if format.has_rgb() {
            (0..w * h * 3).map(|_| rng.random_range(40..255)).collect()
        } else {
            Vec::new()
        };
        Ptm {
            version: PtmVersion::V1_2,
            format,
            width: w,
            height: h,
            scale: [0.9, 0.8, 0.7, 1.2, 1.1, 1.0],
            bias: [127, 127, 127, 127, 127, 60],
            coeffs,
            rgb,
        }
    };
    let written = |p: Ptm| Rti::parse(&Rti::Ptm(p).to_bytes().unwrap()).unwrap();
    let mut models = vec![
        ("PTM RGB", written(ptm(PtmFormat::Rgb))),
        ("PTM LRGB", written(ptm(PtmFormat::Lrgb))),
        ("PTM LUM", written(ptm(PtmFormat::Lum))),
        ("PTM JPEG-LRGB", Rti::Ptm(Ptm { format: PtmFormat::JpegLrgb, ..ptm(PtmFormat::Lrgb) })),
    ];
    for (name, terms) in [("HSH 4", 4usize), ("HSH 9", 9), ("HSH 16", 16)] {
        // Term 0 (the constant) high, the rest about zero, smaller with the order.
        let scale: Vec<f32> =
            (0..terms).map(|k| if k == 0 { 1.2 } else { 0.9 / (k as f32).sqrt() }).collect();
        let bias: Vec<f32> =
            scale.iter().enumerate().map(|(k, s)| if k == 0 { 0.2 } else { -0.5 * s }).collect();
        let data = (0..w * h * 3 * terms).map(|_| rng.random()).collect();
        let hsh = Hsh { width: w, height: h, terms, basis_type: 2, scale, bias, data };
        models.push((name, Rti::parse(&Rti::Hsh(hsh).to_bytes().unwrap()).unwrap()));
    }
    models
}

/// K² nodes of lights, each its own: mostly in front, some behind the artwork (z ≤ 0, on
/// the horizon too) and some of no colour, all of which per-light leaves out.
fn per_light_nodes(k: usize, seed: u64) -> Vec<Vec<NodeLight>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..k * k)
        .map(|_| {
            (0..24)
                .map(|i| {
                    let z = match i % 8 {
                        6 => -rng.random_range(0.05..0.9),
                        7 => 0.0,
                        _ => rng.random_range(0.05..1.0),
                    };
                    let phi = rng.random_range(0.0..std::f64::consts::TAU);
                    let r = (1.0f64 - z * z).max(0.0).sqrt();
                    let d = DVec3::new(r * phi.cos(), r * phi.sin(), z);
                    let rgb = if i % 5 == 4 {
                        DVec3::ZERO
                    } else {
                        DVec3::new(
                            rng.random_range(0.0..0.2),
                            rng.random_range(0.0..0.2),
                            rng.random_range(0.0..0.2),
                        )
                    };
                    (d, rgb)
                })
                .collect()
        })
        .collect()
}

/// The preview's per-light frame of `nodes` (one fragment per texel) and the compute path's
/// linear image, each against the CPU's `per_light_grid` shown by `display_from_linear`:
/// the worst level difference of each (preview, compute) and the share of the image lit.
fn per_light_case(
    ctx: &GpuContext,
    rti: &Rti,
    nodes: &[Vec<NodeLight>],
    encoding: Encoding,
) -> (i32, i32, f64) {
    let k = (nodes.len() as f64).sqrt().round() as usize;
    let (w, h) = (rti.width(), rti.height());
    let cpu_linear = per_light_grid(rti, nodes, encoding);
    let exposure = exposure_for(&cpu_linear);
    let cpu = display_from_linear(&cpu_linear, exposure);
    // The compute path, on its own context (it takes one).
    let gpu = PerLightRelighter::new(GpuContext::new().unwrap(), rti).unwrap();
    let linear = gpu.linear(nodes, encoding).unwrap();
    assert_eq!(linear.len(), w * h * 3);
    let (compute, lit) = compare(&display_from_linear(&linear, exposure), &cpu);
    // The preview.
    let mut r =
        PreviewRenderer::new(&ctx.device, wgpu::TextureFormat::Rgba8Unorm, rti, encoding).unwrap();
    let lighting =
        PerLightLighting { lights: PackedLights::new(rti, k, nodes), lux_grid: 1, lux: vec![0.0] };
    r.set_per_light_lighting(&ctx.device, &ctx.queue, &lighting).unwrap();
    assert!(r.is_per_light());
    let view = ViewGpu { exposure: [exposure as f32; 2], ..ViewGpu::default() };
    let frame = r.render_offscreen(&ctx.device, &ctx.queue, &view, w as u32, h as u32).unwrap();
    let (preview, _) = compare(&frame, &cpu);
    (preview, compute, lit)
}

/// The preview per light and the compute path for stills against the CPU's per-light grid,
/// within one display level, on every model, linear and sRGB, K = 1 and 3, with lights
/// behind the artwork and of no colour among the nodes' (they must be left out).
#[test]
fn gpu_per_light_equals_the_cpu_on_every_model() {
    let Some(ctx) = context() else { return };
    eprintln!("adapter: {}", ctx.adapter);
    let mut worst_all = 0;
    for (name, rti) in per_light_models() {
        let mut worst = (0, 0);
        for encoding in [Encoding::Linear, Encoding::Srgb] {
            for k in [1, 3] {
                let nodes = per_light_nodes(k, 7 + k as u64);
                let (preview, compute, lit) = per_light_case(&ctx, &rti, &nodes, encoding);
                assert!(lit > 0.5, "{name} {encoding:?} K={k}: only {lit:.2} of the image is lit");
                assert!(
                    preview <= 1 && compute <= 1,
                    "{name} {encoding:?} K={k}: preview {preview}, compute {compute} levels"
                );
                worst = (worst.0.max(preview), worst.1.max(compute));
            }
        }
        eprintln!("{name}: worst {} levels (preview), {} (compute)", worst.0, worst.1);
        worst_all = worst_all.max(worst.0.max(worst.1));
    }
    assert!(worst_all <= 1);
}

/// Lights behind the artwork or of no colour give black, on the GPU as on the CPU; an
/// A/B split's second side relights with its own nodes.
#[test]
fn gpu_per_light_leaves_out_what_the_cpu_leaves_out() {
    let Some(ctx) = context() else { return };
    let (_, rti) = per_light_models().remove(1);
    let (w, h) = (rti.width() as u32, rti.height() as u32);
    let dark: Vec<NodeLight> = vec![
        (DVec3::new(0.0, 0.6, -0.8), DVec3::ONE),
        (DVec3::Z, DVec3::ZERO),
        (DVec3::X, DVec3::ONE),
    ];
    let front = per_light_nodes(1, 3).remove(0);
    assert!(per_light_grid(&rti, std::slice::from_ref(&dark), Encoding::Srgb)
        .iter()
        .all(|v| *v == 0.0));
    let gpu = PerLightRelighter::new(GpuContext::new().unwrap(), &rti).unwrap();
    assert!(gpu
        .linear(std::slice::from_ref(&dark), Encoding::Srgb)
        .unwrap()
        .iter()
        .all(|v| *v == 0.0));
    // Side A dark, side B lit: the split shows black left, the lit image right.
    let mut r =
        PreviewRenderer::new(&ctx.device, wgpu::TextureFormat::Rgba8Unorm, &rti, Encoding::Srgb)
            .unwrap();
    let lights = PackedLights::new(&rti, 1, &[dark, front.clone()]);
    assert_eq!(lights.sides(), 2);
    r.set_per_light_lighting(
        &ctx.device,
        &ctx.queue,
        &PerLightLighting { lights, lux_grid: 1, lux: vec![0.0; 2] },
    )
    .unwrap();
    let linear = per_light_grid(&rti, &[front], Encoding::Srgb);
    let e = exposure_for(&linear);
    let cpu = display_from_linear(&linear, e);
    let view = ViewGpu { exposure: [e as f32; 2], split: 0.5, ..ViewGpu::default() };
    let frame = r.render_offscreen(&ctx.device, &ctx.queue, &view, w, h).unwrap();
    for y in 0..h as usize {
        for x in 0..w as usize {
            let u = (x as f32 + 0.5) / w as f32;
            if (u - 0.5).abs() < 0.05 {
                continue; // the split's line
            }
            let i = (y * w as usize + x) * 4;
            let px = &frame[i..i + 3];
            if u < 0.5 {
                assert_eq!(px, [0, 0, 0], "({x}, {y}) side A");
            } else {
                for c in 0..3 {
                    let d = (px[c] as i32 - cpu[i + c] as i32).abs();
                    assert!(d <= 1, "({x}, {y}) side B: {px:?} vs {:?}", &cpu[i..i + 3]);
                }
            }
        }
    }
}

/// Real files written by another tool (Relight's relight-cli: JPEG-LRGB and RGB PTMs and a
/// 9-term HSH, sRGB values) lit per light by the default scene's 3 × 3 grid of maps: the
/// compute path and the preview against the CPU within one level.
#[test]
fn gpu_per_light_equals_the_cpu_on_real_files() {
    use vitrine::envmap::raster::RasterOptions;
    use vitrine::relight::{per_light_nodes, Method, Options};
    use vitrine::rti::RtiFile;
    let Some(dir) = common::shared_data("rti/relight_cli_fits") else { return };
    let Some(ctx) = context() else { return };
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let scene = vitrine::scene::Scene::load(&root.join("a-small-gallery.scene.json")).unwrap();
    let envs = vitrine::relight::pipeline::environments(
        &scene,
        3,
        &RasterOptions { height: 32, ..Default::default() },
    );
    let frame = ArtworkFrame::of(&scene.artwork);
    let opts = Options { count: 32, ..Options::new(Method::PerLight, Encoding::Srgb, 40.0) };
    for file in ["full72_ptm_lrgb.ptm", "full72_ptm_rgb.ptm", "full72_hsh9.rti"] {
        let rti = RtiFile::load(&dir.join(file)).unwrap().rti;
        let grid = per_light_nodes(&rti, &envs, &frame, &opts).unwrap();
        let (preview, compute, lit) = per_light_case(&ctx, &rti, &grid.nodes, Encoding::Srgb);
        eprintln!("{file} ({}): worst {preview} levels (preview), {compute} (compute)", rti.kind());
        assert!(lit > 0.3, "{file}: only {lit:.2} of the image is lit");
        assert!(preview <= 1 && compute <= 1, "{file}: preview {preview}, compute {compute}");
    }
    // Relight's web format: each light's weights per channel (`channel_phi`); a
    // 200 × 160 part of each, as an RTI of its own, keeps the test short.
    for (name, whole) in web_folders() {
        let part = vitrine::rti::pyramid::Window {
            level: 0,
            x0: 100,
            y0: 120,
            width: 200,
            height: 160,
            level_width: whole.width(),
            level_height: whole.height(),
        };
        let rti = part.cut(&whole);
        let grid = per_light_nodes(&rti, &envs, &frame, &opts).unwrap();
        let (preview, compute, lit) = per_light_case(&ctx, &rti, &grid.nodes, Encoding::Srgb);
        eprintln!("web {name}: worst {preview} levels (preview), {compute} (compute)");
        assert!(lit > 0.3, "web {name}: only {lit:.2} of the image is lit");
        assert!(preview <= 1 && compute <= 1, "web {name}: preview {preview}, compute {compute}");
    }
}

/// Every folder of relight-cli's web fits (`rti/relight_cli_fits/web/`), by name; none
/// where the data is absent (the helper says so, or fails under VITRINE_REQUIRE_DATA).
fn web_folders() -> Vec<(&'static str, Rti)> {
    use vitrine::rti::RtiFile;
    let Some(dir) = common::shared_data("rti/relight_cli_fits/web") else { return Vec::new() };
    let names = ["bilinear_mrgb", "bilinear_mycc", "hsh_rgb", "ptm_lrgb", "ptm_rgb", "rbf_mrgb"];
    names.iter().map(|n| (*n, RtiFile::load(&dir.join(n)).unwrap().rti)).collect()
}

/// `relight --gpu`: the image the CPU writes, within one level, for a map (per-light,
/// turned, and reference) and a scene (its 3 × 3 grid, a preset); `--gpu` with a sum
/// method or a point light is a usage error naming the methods it takes.
#[test]
fn relight_gpu_writes_the_cpus_image() {
    use common::{expect_usage_error, run_vitrine};
    let art = common::scenes_dir().join("artworks/gilded-icon.ptm");
    let art = art.to_str().unwrap();
    let scene = common::scenes_dir().join("a-small-gallery.scene.json");
    let scene = scene.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    expect_usage_error(
        &["relight", art, "--scene", scene, "--gpu", "-o", &out("m.png")],
        "--method per-light or reference",
    );
    expect_usage_error(
        &["relight", art, "--scene", scene, "--method", "lights", "--gpu", "-o", &out("m.png")],
        "not --method lights",
    );
    expect_usage_error(
        &["relight", art, "--light", "0,0,1", "--gpu", "-o", &out("l.png")],
        "not --light",
    );
    // Without an adapter (the Vulkan and GL drivers hidden from the loaders): one line,
    // exit 1, naming --gpu and the way back to the CPU.
    let no_gpu = std::process::Command::new(common::vitrine_bin())
        .args(["relight", art, "--scene", scene, "--method", "per-light", "--gpu"])
        .args(["--map-height", "16", "--count", "8", "-o", &out("n.png")])
        .env("VK_ICD_FILENAMES", "/nonexistent.json")
        .env("VK_DRIVER_FILES", "/nonexistent.json")
        .env("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent.json")
        .env("LIBGL_DRIVERS_PATH", "/nonexistent")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&no_gpu.stderr);
    if no_gpu.status.success() {
        eprintln!("SKIP the no-adapter case: an adapter was found with the drivers hidden");
    } else {
        let line = err.lines().filter(|l| !l.contains("XDG_RUNTIME_DIR")).collect::<Vec<_>>();
        assert_eq!(no_gpu.status.code(), Some(1), "{err}");
        assert_eq!(line.len(), 1, "{err}");
        assert!(
            line[0].contains("--gpu: no GPU adapter") && line[0].contains("drop --gpu"),
            "{err}"
        );
    }
    if context().is_none() {
        return;
    }
    let map = dir.path().join("sky.hdr");
    vitrine::envmap::write_map(
        &map,
        &LatLong::from_fn(32, 16, |d| DVec3::new(1.0 + 3.0 * d.y.max(0.0), 1.2, 0.8 + d.x.abs())),
    )
    .unwrap();
    let map = map.to_str().unwrap();
    let cases: [(&str, Vec<&str>); 5] = [
        ("map per-light", vec!["--env", map, "--method", "per-light", "--count", "32"]),
        ("map turned", vec!["--env", map, "--method", "per-light", "--rotate", "40"]),
        ("map reference", vec!["--env", map, "--method", "reference"]),
        (
            "scene per-light",
            vec!["--scene", scene, "--method", "per-light", "--env-grid", "3", "--count", "24"],
        ),
        (
            "scene preset",
            vec![
                "--scene",
                scene,
                "--method",
                "per-light",
                "--preset",
                "left only",
                "--count",
                "24",
            ],
        ),
    ];
    for (i, (name, flags)) in cases.iter().enumerate() {
        let mut imgs = Vec::new();
        for gpu in [false, true] {
            let o = out(&format!("{i}-{gpu}.png"));
            let mut args = vec!["relight", art, "-o", &o, "--map-height", "16"];
            args.extend(flags);
            if gpu {
                args.push("--gpu");
            }
            let (code, _, err) = run_vitrine(&args);
            assert_eq!(code, 0, "{name} gpu={gpu}: {err}");
            assert_eq!(gpu, err.contains("on the GPU"), "{err}");
            imgs.push(image::open(&o).unwrap().to_rgb8().into_raw());
        }
        let worst = imgs[0].iter().zip(&imgs[1]).map(|(a, b)| (*a as i32 - *b as i32).abs()).max();
        eprintln!("relight --gpu, {name}: worst {worst:?} levels");
        assert!(worst.is_some_and(|w| w <= 1), "{name}: {worst:?} levels");
    }
}

/// The app's lighting thread for `per-light` with the GPU preview: no CPU image, each
/// node's lights for the preview (the scene's 3 × 3 grid, an A/B split's two sides), which
/// the preview draws as the thread's CPU image of the same job shows it, within one level;
/// an export still writes the CPU's image.
#[cfg(feature = "app")]
#[test]
fn the_lighting_thread_sends_per_light_lights_to_the_preview() {
    use vitrine::app::worker::{light, Job, Settings as AppSettings};
    use vitrine::gpu::preview::PreviewLighting;
    use vitrine::relight::{Exposure, Method};
    use vitrine::rti::RtiFile;
    let Some(ctx) = context() else { return };
    let root = common::scenes_dir();
    let scene = vitrine::scene::Scene::load(&root.join("a-small-gallery.scene.json")).unwrap();
    let art = RtiFile::load(&root.join("artworks/gilded-icon.ptm")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let export = dir.path().join("a.png");
    let job = |cpu_image: bool, export: Option<std::path::PathBuf>| Job {
        generation: 1,
        doc: scene.document.clone(),
        artwork: 0,
        path: scene.path.clone(),
        sides: vec![Some("left only".into()), None],
        settings: AppSettings {
            method: Method::PerLight,
            count: 24,
            map_height: 16,
            grid: Some(3),
            ..AppSettings::default()
        },
        exposure: Exposure::Lux(150.0),
        adaptation: Default::default(),
        cpu_image,
        export,
        view: None,
    };
    let gpu = light(&job(false, Some(export.clone())), &art).unwrap();
    let cpu = light(&job(true, None), &art).unwrap();
    assert_eq!((gpu.k, cpu.k), (3, 3));
    let Some(PreviewLighting::PerLight(l)) = &gpu.lighting else {
        panic!("per-light lighting expected, got {:?}", gpu.lighting.as_ref().map(|_| "sums"))
    };
    assert!(cpu.lighting.is_none(), "CPU images asked: no GPU lighting");
    assert_eq!((l.lights.k(), l.lights.sides()), (3, 2));
    assert!(l.lights.lights() > 0 && l.lights.lights() <= 2 * 9 * 24);
    assert!(gpu.sides[1].image.is_none(), "no CPU image for the GPU preview");
    // The export is the CPU's image of side A.
    let exported = image::open(&export).unwrap().to_rgb8().into_raw();
    let cpu_a: Vec<u8> = cpu.sides[0]
        .image
        .as_ref()
        .unwrap()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    assert_eq!(exported, cpu_a);
    // The preview of the thread's lights against its CPU images, side by side.
    let rti = &art.rti;
    let (w, h) = (rti.width() as u32, rti.height() as u32);
    let encoding =
        vitrine::relight::pipeline::encoding_of(scene.artwork.encoding, art.sidecar.encoding);
    let mut r =
        PreviewRenderer::new(&ctx.device, wgpu::TextureFormat::Rgba8Unorm, rti, encoding).unwrap();
    r.set(&ctx.device, &ctx.queue, gpu.lighting.as_ref().unwrap()).unwrap();
    let e = (gpu.capture_lux / 150.0) as f32;
    for side in 0..2 {
        // Side B alone: the split at the left edge (its line is off the image).
        let split = if side == 0 { 2.0 } else { -1.0 };
        // Each side adapted to its own light, as the app's preview passes it (the CPU
        // images are, by the default adaptation).
        let adapt = std::array::from_fn(|n| {
            gpu.sides[n].cat(Default::default(), gpu.capture_lux).columns()
        });
        let view = ViewGpu { exposure: [e; 2], split, adapt, ..ViewGpu::default() };
        let frame = r.render_offscreen(&ctx.device, &ctx.queue, &view, w, h).unwrap();
        let (worst, lit) = compare(&frame, cpu.sides[side].image.as_ref().unwrap());
        eprintln!("lighting thread, side {side}: worst {worst} levels, {lit:.2} lit");
        assert!(lit > 0.2 && worst <= 1, "side {side}: {worst} levels, {lit:.2} lit");
    }
}

/// A capture larger than the preview's budget (forced low here: the adapter's limits are
/// far above the icon) is held as a coarser level whole and a window of a finer one over
/// the view: within the window the preview equals the one holding level 0 whole, to the
/// bit; outside it, the renderer of the coarser level alone; a window past the room is
/// refused and the last one kept.
#[test]
fn the_preview_splits_a_capture_past_its_budget_into_a_level_and_a_window() {
    let Some(ctx) = context() else { return };
    let art = vitrine::rti::RtiFile::load(&common::scenes_dir().join("artworks/gilded-icon.ptm"))
        .unwrap();
    split_case(&ctx, "icon", &art.rti);
    // Web planes uploaded as they are (colour inline) and reordered by channel (rgb).
    for (name, rti) in web_folders() {
        if matches!(name, "ptm_lrgb" | "hsh_rgb") {
            split_case(&ctx, name, &rti);
        }
    }
}

/// The split preview of `rti` under a budget below its coefficients against the renderer
/// holding it whole (`the_preview_splits_a_capture_past_its_budget_into_a_level_and_a_window`).
fn split_case(ctx: &GpuContext, name: &str, rti: &Rti) {
    use vitrine::gpu::preview::{Layout, PreviewLighting};
    use vitrine::rti::pyramid::{Pyramid, Window};
    eprintln!("split: {name}");
    let (w, h) = (rti.width(), rti.height());
    let levels = Pyramid::build(rti, |_, _| {});
    let fmt = wgpu::TextureFormat::Rgba8Unorm;
    let enc = Encoding::Srgb;
    let nodes = per_light_nodes(3, 5);
    let lighting = PreviewLighting::PerLight(PerLightLighting {
        lights: PackedLights::new(rti, 3, &nodes),
        lux_grid: 1,
        lux: vec![0.0],
    });
    let e = exposure_for(&per_light_grid(rti, &nodes, enc)) as f32;
    let mut whole =
        PreviewRenderer::with_levels(&ctx.device, fmt, rti, &levels, enc, None).unwrap();
    assert_eq!(whole.residency().base_level, 0);
    assert_eq!(whole.residency().window_bytes, (0, 0), "held whole: no room for a window");
    // A budget 10 % below the coefficients (w·h·stride bytes).
    let stride = Layout::of(rti).unwrap().stride as usize;
    let budget = (w * h * stride) as u64 * 9 / 10;
    let mut low =
        PreviewRenderer::with_levels(&ctx.device, fmt, rti, &levels, enc, Some(budget)).unwrap();
    let res = low.residency();
    assert_eq!(res.base_level, 1, "{res:?}");
    assert!(res.base_bytes.0 + res.window_bytes.0 <= budget, "{res:?}");
    assert!(res.base_bytes.1 + res.window_bytes.1 <= budget, "{res:?}");
    // Level 0 whole is more than the room: refused, nothing uploaded.
    assert!(low.set_window(&ctx.queue, rti, Some(&Window::whole(rti, 0))).is_err());
    assert!(low.window().is_none());
    for r in [&mut whole, &mut low] {
        r.set(&ctx.device, &ctx.queue, &lighting).unwrap();
    }
    // Zoomed in on uv [0.25, 0.3] – [0.65, 0.7], about a texel a pixel.
    let (vw, vh) = ((0.4 * w as f64) as u32, (0.4 * h as f64) as u32);
    let zoom =
        ViewGpu { offset: [0.25, 0.3], scale: [0.4, 0.4], exposure: [e; 2], ..ViewGpu::default() };
    let win = Window::covering((w, h), 0, [0.25, 0.3, 0.65, 0.7], 0.05);
    low.set_window(&ctx.queue, rti, Some(&win)).unwrap();
    assert_eq!(low.window(), Some(win));
    let a = whole.render_offscreen(&ctx.device, &ctx.queue, &zoom, vw, vh).unwrap();
    let b = low.render_offscreen(&ctx.device, &ctx.queue, &zoom, vw, vh).unwrap();
    let (worst, lit) = compare(&b, &a);
    assert!(lit > 0.3, "only {lit:.2} lit");
    assert_eq!(worst, 0, "within the window the split preview must equal level 0 whole");
    // A window past the room now: refused, the last one kept.
    assert!(low.set_window(&ctx.queue, rti, Some(&Window::whole(rti, 0))).is_err());
    assert_eq!(low.window(), Some(win));
    // The whole view: level 1 outside the window, as a renderer of level 1 alone draws it.
    let l1 = levels.level(rti, 1);
    let mut coarse = PreviewRenderer::new(&ctx.device, fmt, l1, enc).unwrap();
    coarse.set(&ctx.device, &ctx.queue, &lighting).unwrap();
    let full = ViewGpu { exposure: [e; 2], ..ViewGpu::default() };
    let (fw, fh) = (l1.width() as u32, l1.height() as u32);
    let c = coarse.render_offscreen(&ctx.device, &ctx.queue, &full, fw, fh).unwrap();
    let d = low.render_offscreen(&ctx.device, &ctx.queue, &full, fw, fh).unwrap();
    let [u0, v0, u1, v1] = win.uv();
    let (mut inside_differ, mut outside_differ) = (0, 0);
    for y in 0..fh as usize {
        for x in 0..fw as usize {
            let (u, v) = ((x as f64 + 0.5) / fw as f64, (y as f64 + 0.5) / fh as f64);
            let k = (y * fw as usize + x) * 4;
            let same = c[k..k + 3] == d[k..k + 3];
            let inside = u > u0 + 0.01 && u < u1 - 0.01 && v > v0 + 0.01 && v < v1 - 0.01;
            let outside = u < u0 - 0.01 || u > u1 + 0.01 || v < v0 - 0.01 || v > v1 + 0.01;
            inside_differ += usize::from(inside && !same);
            outside_differ += usize::from(outside && !same);
        }
    }
    assert_eq!(outside_differ, 0, "outside the window: level 1");
    assert!(inside_differ > 100, "inside the window: level 0's pixels ({inside_differ} differ)");
    // No window: level 1 everywhere.
    low.set_window(&ctx.queue, rti, None).unwrap();
    let d = low.render_offscreen(&ctx.device, &ctx.queue, &full, fw, fh).unwrap();
    assert_eq!(c, d);
}
