//! Plain photographs as artworks: a PNG written here and a real capture photograph
//! (`../shared/data/rti/neuralrti_exampledataset/image01.jpg`) read as flat diffuse
//! surfaces — the photograph's linear albedo times the cosine of the light, whatever the
//! angle, its colour kept, lit in a scene alike at every pixel — and described by `info`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use glam::Vec3;
use serde_json::Value;
use vitrine::rti::eval::{Decode, PointLight};
use vitrine::rti::{Encoding, Rti, RtiFile};

/// sRGB decoding as IEC 61966-2-1 writes it, here, for the check.
fn decode(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// A 32 × 16 PNG of eight flat 8 × 8 patches of known colours, dark ones among them.
fn patches(dir: &std::path::Path) -> (std::path::PathBuf, Vec<[u8; 3]>) {
    let colours: Vec<[u8; 3]> = vec![
        [255, 255, 255],
        [128, 128, 128],
        [200, 60, 20],
        [20, 90, 210],
        [10, 10, 10],
        [3, 40, 1],
        [0, 0, 0],
        [90, 200, 140],
    ];
    let mut img = image::RgbImage::new(32, 16);
    for (x, y, p) in img.enumerate_pixels_mut() {
        p.0 = colours[(y as usize / 8) * 4 + x as usize / 8];
    }
    let path = dir.join("patches.png");
    img.save(&path).unwrap();
    (path, colours)
}

/// Each patch, lit by a point light at any angle, is its colour's linear value times the
/// light's cosine: the mean over the patch within a tenth of a level (the dither keeps the
/// mean), every pixel within a level.
#[test]
fn a_photograph_is_a_flat_diffuse_surface_at_every_angle() {
    let dir = tempfile::tempdir().unwrap();
    let (path, colours) = patches(dir.path());
    let file = RtiFile::load(&path).unwrap();
    assert_eq!(file.sidecar.encoding, Encoding::Linear);
    let Rti::Hsh(h) = &file.rti else { panic!("an HSH") };
    assert_eq!((h.width, h.height, h.terms), (32, 16, 4));
    for (theta_deg, phi) in [(0.0f32, 0.0f32), (35.0, 1.0), (60.0, 3.0), (80.0, 5.0)] {
        let (t, p) = (theta_deg.to_radians(), phi);
        let dir = Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos());
        let lit = PointLight::new(&file.rti, dir, Decode::Exact).image_linear(Encoding::Linear);
        for (k, c) in colours.iter().enumerate() {
            let (px, py) = ((k % 4) * 8, (k / 4) * 8);
            for ch in 0..3 {
                let want = decode(c[ch] as f64 / 255.0) * (theta_deg as f64).to_radians().cos();
                let mut sum = 0.0;
                for y in py..py + 8 {
                    for x in px..px + 8 {
                        let v = lit[(y * 32 + x) * 3 + ch] as f64;
                        assert!(
                            (v - want).abs() <= 1.0 / 255.0 + 1e-6,
                            "{theta_deg}° patch {k} ch {ch}: {v} against {want}"
                        );
                        sum += v;
                    }
                }
                let mean = sum / 64.0;
                assert!(
                    (mean - want).abs() <= 0.1 / 255.0,
                    "{theta_deg}° patch {k} ch {ch}: mean {mean} against {want}"
                );
            }
        }
    }
}

/// A real capture photograph: `info` describes it; in a scene lit by one distant light it
/// relights at every pixel as its albedo times one factor, and that factor follows the
/// light's cosine (60° gives half of 0°), as a flat diffuse surface must.
#[test]
fn a_real_photograph_lights_alike_at_every_pixel_and_by_the_cosine() {
    let Some(jpg) = common::shared_data("rti/neuralrti_exampledataset/image01.jpg") else {
        return;
    };
    let (w, h) = image::image_dimensions(&jpg).unwrap();
    let (code, out, err) = common::run_vitrine(&["info", jpg.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let info: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(info["kind"], "photo");
    assert_eq!((info["width"].as_u64(), info["height"].as_u64()), (Some(w as u64), Some(h as u64)));
    // The photograph's own linear albedo, decoded here.
    let albedo: Vec<f64> = image::open(&jpg)
        .unwrap()
        .into_rgb8()
        .into_raw()
        .iter()
        .map(|&b| decode(b as f64 / 255.0))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let mut factors = Vec::new();
    for deg in [0.0f64, 60.0] {
        let r = deg.to_radians();
        let mut doc = common::scene_with(vec![common::fixture(
            vitrine::scene::document::LightFile::Distant(vitrine::scene::document::DistantFile {
                direction: [0.0, -r.sin(), -r.cos()],
                illuminance_lux: 1000.0,
            }),
        )])
        .document;
        let a = doc.artwork.as_mut().unwrap();
        a.width_m = w as f64 / 1000.0;
        a.height_m = h as f64 / 1000.0;
        a.rti = Some(jpg.to_str().unwrap().into());
        let scene = dir.path().join(format!("d{deg}.scene.json"));
        std::fs::write(&scene, serde_json::to_string(&doc).unwrap()).unwrap();
        let exr = dir.path().join(format!("d{deg}.exr"));
        let (code, _, err) = common::run_vitrine(&[
            "relight",
            jpg.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
            "-o",
            exr.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        let (ew, eh, px) = vitrine::imageio::read_exr(&exr).unwrap();
        assert_eq!((ew, eh), (w as usize, h as usize));
        // One factor a channel for the whole image (the light's colour): Σ relit / Σ
        // albedo; each bright pixel within 2 % of it (a level of the byte scale).
        let k: [f64; 3] = std::array::from_fn(|ch| {
            let (s, t) = px
                .iter()
                .zip(&albedo)
                .skip(ch)
                .step_by(3)
                .fold((0.0, 0.0), |(s, t), (v, a)| (s + *v as f64, t + a));
            s / t
        });
        let mut worst = 0.0f64;
        let mut bright = 0;
        for (i, (v, a)) in px.iter().zip(&albedo).enumerate().filter(|(_, (_, a))| **a > 0.3) {
            worst = worst.max((*v as f64 / (k[i % 3] * a) - 1.0).abs());
            bright += 1;
        }
        assert!(bright > 1000, "the photograph has bright pixels to check ({bright})");
        assert!(worst < 0.02, "{deg}°: a pixel is {worst} off its channel's factor");
        factors.push(k);
    }
    for (ch, (at60, at0)) in factors[1].iter().zip(&factors[0]).enumerate() {
        let ratio = at60 / at0;
        assert!((ratio - 0.5).abs() < 0.01, "channel {ch}, 60° against 0°: {ratio}");
    }
}
