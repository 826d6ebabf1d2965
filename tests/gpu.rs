//! The GPU path: every shader validates with naga (no GPU needed), the uniform block's
//! layout matches naga's, and on whatever adapter wgpu finds (lavapipe in CI) the compute
//! pass equals its Rust twin. Without an adapter the last test skips, saying why.
#![cfg(feature = "gpu")]
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use glam::DVec3;
use rand::{Rng, SeedableRng};
use vitrine::envmap::LatLong;
use vitrine::gpu::relight::ParamsGpu;
use vitrine::gpu::{shaders, GpuContext, GpuRelighter};
use vitrine::relight::fast::{relight_pixel, LrgbKernel};
use vitrine::relight::frame::ArtworkFrame;
use vitrine::relight::render::{display_image, Weights};
use vitrine::relight::sums::Sums;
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

#[test]
fn gpu_relight_equals_its_twin() {
    let ctx = match GpuContext::new() {
        Ok(c) => c,
        Err(e) if std::env::var_os("VITRINE_REQUIRE_GPU").is_none() => {
            eprintln!("SKIP: {e}");
            return;
        }
        Err(e) => panic!("VITRINE_REQUIRE_GPU is set but: {e}"),
    };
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
