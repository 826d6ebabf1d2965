//! The GPU path: every shader validates with naga (no GPU needed), the uniform blocks'
//! layouts match naga's, and on whatever adapter wgpu finds (lavapipe in CI) the compute
//! pass equals its Rust twin and the app's preview shader equals the CPU relight it twins,
//! for every byte layout. Without an adapter those tests skip, saying why.
#![cfg(feature = "gpu")]
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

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
        ("pad", 92),
    ];
    assert_eq!(members, expect.map(|(n, o)| (n.to_string(), o)));
    let (stride, members) = span_of("nodes");
    assert_eq!(stride as usize, NodeGpu::SIZE);
    assert_eq!(members, [("u", 0), ("c0", 256), ("weight", 272)].map(|(n, o)| (n.to_string(), o)));
}

/// The preview shader against the CPU path it twins (`linear_image` over a K × K grid, then
/// `display_from_linear`), one fragment per texel, for every byte layout it reads.
#[test]
fn gpu_preview_equals_the_cpu_relight() {
    use vitrine::envmap::raster::RasterOptions;
    use vitrine::gpu::preview::{Lighting, NodeGpu, PreviewRenderer, ViewGpu};
    use vitrine::relight::display::display_from_linear;
    use vitrine::relight::grid::{linear_image, SumGrid};
    use vitrine::rti::hsh::Hsh;
    use vitrine::rti::RtiFile;
    let Some(ctx) = context() else { return };
    // The bundled icon in the default scene's 3 × 3 grid of maps (spots near the artwork,
    // so the nodes differ).
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let icon = RtiFile::load(&root.join("artworks/gilded-icon.ptm")).unwrap().rti;
    let scene = vitrine::scene::Scene::load(&root.join("a-small-gallery.scene.json")).unwrap();
    let envs = vitrine::relight::pipeline::environments(
        &scene,
        3,
        &RasterOptions { height: 32, ..Default::default() },
    );
    let frame = ArtworkFrame::of(&scene.artwork);
    let grid_for = |rti: &Rti| -> SumGrid {
        let nodes = envs
            .iter()
            .map(|env| {
                let vitrine::relight::Environment::Map(m) = env else { panic!() };
                match rti {
                    Rti::Ptm(_) => Sums::ptm_moments(m, &frame, 40.0),
                    Rti::Hsh(_) => Sums::from_texels(m, &frame, rti.basis(), 40.0),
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
    let cases = vec![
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
        let gpu = r.render_offscreen(&ctx.device, &ctx.queue, &view, rw as u32, rh as u32).unwrap();
        let cpu = display_from_linear(&linear_image(&rti, &grid, encoding), exposure);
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
        eprintln!("{name}: worst {worst} levels, {off} of {channels} channels off by more than 1");
        assert!(lit * 2 > channels, "{name}: most of the image is neither black nor white");
        assert!(worst <= 1, "{name}: worst {worst} levels, {off} channels > 1 level");
    }
}
