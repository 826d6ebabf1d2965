//! Relight's web format (`info.json` + planes): the real folders relight-cli wrote in
//! ../shared/data/rti/relight_cli_fits/web/, relit at their capture's lights against the
//! photographs, under environments by every method, tiled, written and refused.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::path::{Path, PathBuf};

use common::{run_vitrine, shared_data};
use glam::{DVec3, Vec3};
use vitrine::envmap::read_map;
use vitrine::relight::frame::ArtworkFrame;
use vitrine::relight::metrics::{map_reference, subsample};
use vitrine::relight::per_light::per_light_image;
use vitrine::relight::{relight, Environment, Method, Options};
use vitrine::rti::capture::Capture;
use vitrine::rti::eval::{Decode, PointLight};
use vitrine::rti::{Encoding, Rti, RtiFile, WebRti};

/// The folders and the RMS (8-bit levels, all 72 lights, all pixels and channels) that
/// the data's README measured with relight-cli's own renderer (`-L x:y:z -D`).
const FOLDERS: [(&str, f64); 6] = [
    ("ptm_lrgb", 24.02),
    ("ptm_rgb", 23.69),
    ("hsh_rgb", 16.62),
    ("rbf_mrgb", 5.77),
    ("bilinear_mycc", 8.96),
    ("bilinear_mrgb", 8.63),
];

fn web_dir() -> Option<PathBuf> {
    shared_data("rti/relight_cli_fits/web")
}

fn load(dir: &Path, name: &str) -> Rti {
    RtiFile::load(&dir.join(name)).unwrap().rti
}

/// RMS in 8-bit levels of `rti` rendered as Relight renders (floats, truncated) at every
/// capture light against the photographs.
fn rms_against_photos(rti: &Rti, cap: &Capture) -> f64 {
    rms_at(rti, cap, &cap.lights)
}

/// [`rms_against_photos`] with the capture's photographs taken at `lights`.
fn rms_at(rti: &Rti, cap: &Capture, lights: &[Vec3]) -> f64 {
    let (mut se, mut n) = (0.0f64, 0.0f64);
    for (k, l) in lights.iter().enumerate() {
        let img = PointLight::new(rti, *l, Decode::Viewer).image_8bit();
        for (a, b) in img.iter().zip(&cap.images[k]) {
            let d = *a as f64 - *b as f64 / 257.0;
            se += d * d;
            n += 1.0;
        }
    }
    (se / n).sqrt()
}

/// Every folder loads, and relit at the capture's 72 lights it is as far from the
/// photographs as relight-cli's own renderer is (the README's figures, to 0.03 levels);
/// a light mirrored left-right must not also pass.
#[test]
fn every_relight_cli_folder_reproduces_relights_own_error() {
    let Some(dir) = web_dir() else { return };
    let Some(photos) = shared_data("rti/neuralrti_exampledataset") else { return };
    let cap = Capture::load(&photos.join("dirs.lp"), &|| {}).unwrap();
    for (name, want) in FOLDERS {
        let rti = load(&dir, name);
        assert_eq!((rti.width(), rti.height()), (402, 395), "{name}");
        let rms = rms_against_photos(&rti, &cap);
        eprintln!("{name}: {} RMS {rms:.3} levels (relight-cli {want})", rti.kind());
        assert!((rms - want).abs() < 0.03, "{name}: RMS {rms} against relight-cli's {want}");
        let mirrored: Vec<Vec3> = cap.lights.iter().map(|l| Vec3::new(-l.x, l.y, l.z)).collect();
        let wrong = rms_at(&rti, &cap, &mirrored);
        assert!(wrong > want + 3.0, "{name}: mirrored lights give {wrong}");
    }
}

/// The fit's lights and plane count are read as info.json has them, and `vitrine info`
/// describes a folder from `info.json` and the planes' headers.
#[test]
fn info_describes_each_folder() {
    let Some(dir) = web_dir() else { return };
    for (name, _) in FOLDERS {
        let path = dir.join(name);
        let (code, out, err) = run_vitrine(&["info", path.to_str().unwrap(), "--json"]);
        assert_eq!(code, 0, "{name}: {err}");
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(j["kind"], "web");
        assert_eq!((j["width"].as_u64(), j["height"].as_u64()), (Some(402), Some(395)));
        assert_eq!(j["lights"], 72, "{name}");
        let want_planes: usize = match name {
            "ptm_rgb" => 18,
            "hsh_rgb" => 27,
            _ => 9,
        };
        assert_eq!(j["planes"], want_planes, "{name}");
        assert_eq!(j["plane_files"].as_array().unwrap().len(), want_planes.div_ceil(3));
        assert_eq!(j["sidecar"]["encoding"], "srgb", "{name}: colorprofile sRGB");
        let info = dir.join(name).join("info.json");
        let (code, text, _) = run_vitrine(&["info", info.to_str().unwrap()]);
        assert_eq!(code, 0);
        assert!(text.starts_with("Relight web format"), "{text}");
    }
}

/// Eq. 3's sums generalise to every web basis: one light's sums give the point-light
/// image (linear values), two lights' sums the sum of their images, and `per-light` of one
/// light the decode of the point light's values, for every folder.
#[test]
fn sums_and_per_light_agree_with_point_lights_on_every_basis() {
    let Some(dir) = web_dir() else { return };
    let frame = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
    // Directions in the artwork frame, and the world directions that give them.
    let d1 = DVec3::new(0.35, -0.2, 0.915).normalize();
    let d2 = DVec3::new(-0.5, 0.4, 0.768).normalize();
    let world = |d: DVec3| frame.right * d.x + frame.up * d.y + frame.normal * d.z;
    let light = |d: DVec3, e: f64| vitrine::sampling::DirLight {
        direction: world(d),
        rgb: DVec3::splat(e),
        solid_angle_sr: 0.0,
        angular_width_deg: 0.0,
    };
    for (name, _) in FOLDERS {
        let rti = subsample(&load(&dir, name), 60);
        let point = |d: DVec3| {
            let p = PointLight::new(&rti, d.as_vec3(), Decode::Exact);
            let mut out = vec![0f32; rti.width() * rti.height() * 3];
            for y in 0..rti.height() {
                let w3 = rti.width() * 3;
                p.row(y, &mut out[y * w3..(y + 1) * w3]);
            }
            out
        };
        let (p1, p2) = (point(d1), point(d2));
        let opts = |m| Options { count: 2, ..Options::new(m, Encoding::Linear, 1.0) };
        let one = relight(
            &rti,
            &[Environment::Lights(vec![light(d1, 1.0)])],
            &frame,
            &opts(Method::Lights),
        )
        .unwrap();
        let two = relight(
            &rti,
            &[Environment::Lights(vec![light(d1, 1.0), light(d2, 0.5)])],
            &frame,
            &opts(Method::Lights),
        )
        .unwrap();
        let mut worst = (0f64, 0f64);
        for i in 0..p1.len() {
            let a = (p1[i].max(0.0) / 255.0) as f64;
            worst.0 = worst.0.max((one.linear[i] as f64 - a).abs());
            // Linear in the lights: unclamped sums add (no pixel here is negative under
            // either light alone and the sum).
            if p1[i] >= 0.0 && p2[i] >= 0.0 {
                let b = (p1[i] + 0.5 * p2[i]) as f64 / 255.0;
                worst.1 = worst.1.max((two.linear[i] as f64 - b).abs());
            }
        }
        assert!(worst.0 < 1e-4 && worst.1 < 1e-4, "{name}: sums against point lights {worst:?}");
        // per-light, sRGB: each light decoded before it is weighted.
        let lights = [(d1, DVec3::ONE), (d2, DVec3::splat(0.5))];
        let pl = per_light_image(&rti, &lights, Encoding::Srgb);
        let dec = |v: f32| vitrine::color::srgb_to_linear(v.max(0.0) / 255.0);
        let mut rel = 0f64;
        for i in 0..p1.len() {
            let want = dec(p1[i]) as f64 + 0.5 * dec(p2[i]) as f64;
            rel = rel.max((pl[i] as f64 - want).abs() / want.max(1e-3));
        }
        assert!(rel < 1e-3, "{name}: per-light against decoded point lights, {rel}");
    }
}

/// Under the real probes every method relights every web basis: per-light within the
/// invisible (ΔE95 < 1) against reference, and for linear light the texel sums
/// (`moments`) equal to reference up to the quadrature.
#[test]
fn every_method_relights_web_folders_under_probes() {
    let Some(dir) = web_dir() else { return };
    let Some(probes) = shared_data("lighting/hdr/probulator") else { return };
    let frame = ArtworkFrame::facing(DVec3::new(0.2, -0.1, -1.0), DVec3::Y).unwrap();
    for (probe, names) in
        [("grace", ["rbf_mrgb", "bilinear_mycc"]), ("uffizi", ["ptm_lrgb", "hsh_rgb"])]
    {
        let map = read_map(&probes.join(format!("{probe}.hdr"))).unwrap();
        for name in names {
            let sub = subsample(&load(&dir, name), 40);
            let env = [Environment::Map(map.clone())];
            let srgb =
                Options { count: 1024, ..Options::new(Method::PerLight, Encoding::Srgb, 1.0) };
            let truth = map_reference(&sub, Encoding::Srgb, &map, &frame, 1.0);
            let pl = relight(&sub, &env, &frame, &srgb).unwrap();
            let de_pl = truth.compare(&pl.linear).de95;
            let lin = Options::new(Method::Moments, Encoding::Linear, 1.0);
            let truth_lin = map_reference(&sub, Encoding::Linear, &map, &frame, 1.0);
            let moments = relight(&sub, &env, &frame, &lin).unwrap();
            let e = truth_lin.compare(&moments.linear);
            let lights = relight(
                &sub,
                &env,
                &frame,
                &Options { count: 256, ..Options::new(Method::Lights, Encoding::Linear, 1.0) },
            )
            .unwrap();
            let de_lights = truth_lin.compare(&lights.linear).de95;
            eprintln!(
                "{probe} {name}: per-light 1024 ΔE95 {de_pl:.3}; linear: moments ΔE95 {:.3} \
                 rel RMSE {:.4}, lights 256 ΔE95 {de_lights:.3}",
                e.de95, e.rel_rmse
            );
            assert!(de_pl < 1.0, "{probe} {name}: per-light ΔE95 {de_pl}");
            assert!(e.de95 < 0.5 && e.rel_rmse < 0.01, "{probe} {name}: moments {e:?}");
            assert!(de_lights < 1.0, "{probe} {name}: lights ΔE95 {de_lights}");
        }
    }
}

/// A folder whose planes are deep-zoom tiles (the layout RelightLab writes: `plane_N.dzi`,
/// `plane_N_files/LEVEL/X_Y`, overlapping tiles) loads as its whole planes do, byte for
/// byte; here the tiles are written losslessly (PNG) from the real planes.
#[test]
fn deep_zoom_tiles_load_as_the_whole_planes() {
    let Some(dir) = web_dir() else { return };
    let src = dir.join("rbf_mrgb");
    let whole = RtiFile::load(&src).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("tiled");
    std::fs::create_dir(&out).unwrap();
    std::fs::copy(src.join("info.json"), out.join("info.json")).unwrap();
    let (tile, overlap) = (128usize, 2usize);
    for j in 0..3 {
        let img = image::open(src.join(format!("plane_{j}.jpg"))).unwrap().to_rgb8();
        let (w, h) = (img.width() as usize, img.height() as usize);
        std::fs::write(
            out.join(format!("plane_{j}.dzi")),
            format!(
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Image xmlns=\"http://schemas.microsoft.com/deepzoom/2008\" \
                 Format=\"png\" Overlap=\"{overlap}\" TileSize=\"{tile}\"><Size Width=\"{w}\" Height=\"{h}\"/></Image>\n"
            ),
        )
        .unwrap();
        // A coarse level (one tile) and the finest, numbered as deep zoom numbers them.
        let coarse = out.join(format!("plane_{j}_files/0"));
        std::fs::create_dir_all(&coarse).unwrap();
        image::imageops::thumbnail(&img, 101, 99).save(coarse.join("0_0.png")).unwrap();
        let fine = out.join(format!("plane_{j}_files/9"));
        std::fs::create_dir_all(&fine).unwrap();
        for ty in 0..h.div_ceil(tile) {
            for tx in 0..w.div_ceil(tile) {
                let x0 = (tx * tile).saturating_sub(overlap);
                let y0 = (ty * tile).saturating_sub(overlap);
                let x1 = ((tx + 1) * tile + overlap).min(w);
                let y1 = ((ty + 1) * tile + overlap).min(h);
                image::imageops::crop_imm(
                    &img,
                    x0 as u32,
                    y0 as u32,
                    (x1 - x0) as u32,
                    (y1 - y0) as u32,
                )
                .to_image()
                .save(fine.join(format!("{tx}_{ty}.png")))
                .unwrap();
            }
        }
    }
    let tiled = RtiFile::load(&out).unwrap();
    let (Rti::Web(a), Rti::Web(b)) = (&whole.rti, &tiled.rti) else { panic!("not web") };
    assert_eq!(
        b.layout,
        vitrine::rti::web::WebLayout::Deepzoom { tile_size: tile, overlap, levels: 2 }
    );
    assert!(a.data == b.data, "tiles assembled differ from the whole planes");
    // A missing tile is one error naming it.
    std::fs::remove_file(out.join("plane_1_files/9/2_1.png")).unwrap();
    let e = RtiFile::load(&out).unwrap_err().to_string();
    assert!(e.contains("2_1.png") && !e.contains('\n'), "{e}");
}

/// A PTM or HSH written in the web format computes what it did: the bytes in Relight's
/// plane order, scales and biases per plane (exact before the planes are JPEG-encoded).
#[test]
fn ptm_and_hsh_convert_to_the_web_format_exactly() {
    let icon = RtiFile::load(&common::scenes_dir().join("artworks/gilded-icon.ptm")).unwrap().rti;
    let mut cases = vec![("icon ptm lrgb", subsample(&icon, 64))];
    if let Some(d) = shared_data("rti/relight_cli_fits") {
        for f in ["full72_ptm_rgb.ptm", "full72_hsh9.rti"] {
            cases.push((f, subsample(&RtiFile::load(&d.join(f)).unwrap().rti, 64)));
        }
    }
    for (name, rti) in cases {
        let web = Rti::Web(WebRti::from_rti(&rti).unwrap());
        let mut worst = 0f32;
        // Above 10° elevation, where RTIViewer's and Relight's HSH horizon clamps agree.
        for d in [
            Vec3::new(0.3, 0.2, 0.93),
            Vec3::new(-0.6, 0.5, 0.62),
            Vec3::new(0.0, -0.95, 0.31),
            Vec3::Z,
        ] {
            let d = d.normalize();
            let (mut a, mut b) = (vec![0f32; rti.width() * 3], vec![0f32; rti.width() * 3]);
            for y in 0..rti.height() {
                PointLight::new(&rti, d, Decode::Exact).row(y, &mut a);
                PointLight::new(&web, d, Decode::Exact).row(y, &mut b);
                for (x, z) in a.iter().zip(&b) {
                    worst = worst.max((x - z).abs());
                }
            }
        }
        eprintln!("{name}: worst difference {worst} levels");
        assert!(worst < 2e-3, "{name}: {worst} levels apart");
    }
}

/// `vitrine fit --web` writes a folder Relight's reader takes (info.json's keys, JPEG
/// planes) that reads back within a level of the fit, and refuses a .ptm name.
#[test]
fn fit_writes_the_web_format() {
    let Some(photos) = shared_data("rti/neuralrti_exampledataset") else { return };
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("icon_web");
    let lp = photos.join("dirs.lp");
    let (code, _, err) = run_vitrine(&[
        "fit",
        lp.to_str().unwrap(),
        "--model",
        "ptm-rgb",
        "--web",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    eprintln!("{err}");
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("info.json")).unwrap()).unwrap();
    assert_eq!(
        (j["type"].as_str(), j["colorspace"].as_str(), j["nplanes"].as_u64()),
        (Some("ptm"), Some("rgb"), Some(18))
    );
    assert_eq!(j["lights"].as_array().unwrap().len(), 72 * 3);
    assert_eq!(j["materials"][0]["scale"].as_array().unwrap().len(), 18);
    for k in 0..6 {
        assert!(out.join(format!("plane_{k}.jpg")).is_file());
    }
    let cap = Capture::load(&lp, &|| {}).unwrap();
    let written = RtiFile::load(&out).unwrap();
    let rms = rms_against_photos(&written.rti, &cap);
    // relight-cli's own ptm rgb fit of these photos, also written in JPEG planes: 23.69.
    eprintln!("written: RMS {rms:.3} levels");
    assert!(rms < 23.69 + 0.5, "RMS {rms}");
    let (code, _, err) = run_vitrine(&[
        "fit",
        lp.to_str().unwrap(),
        "--model",
        "ptm-rgb",
        "--web",
        "-o",
        tmp.path().join("x.ptm").to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("--web writes a folder") && err.lines().count() == 1, "{err}");
}

/// Bad folders fail with one line that names the file and what is wrong, and no panic.
#[test]
fn bad_web_folders_fail_with_one_line() {
    let Some(dir) = web_dir() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let copy = |name: &str| {
        let to = tmp.path().join(name);
        std::fs::create_dir_all(&to).unwrap();
        for e in std::fs::read_dir(dir.join("rbf_mrgb")).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
        to
    };
    let truncated = copy("truncated");
    let bytes = std::fs::read(truncated.join("plane_2.jpg")).unwrap();
    std::fs::write(truncated.join("plane_2.jpg"), &bytes[..bytes.len() / 3]).unwrap();
    let missing = copy("missing");
    std::fs::remove_file(missing.join("plane_1.jpg")).unwrap();
    let basis = copy("basis");
    let mut j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(basis.join("info.json")).unwrap()).unwrap();
    j["basis"].as_array_mut().unwrap().truncate(100);
    std::fs::write(basis.join("info.json"), serde_json::to_vec(&j).unwrap()).unwrap();
    let kind = copy("kind");
    let text =
        std::fs::read_to_string(kind.join("info.json")).unwrap().replace("\"rbf\"", "\"neural\"");
    std::fs::write(kind.join("info.json"), text).unwrap();
    for (folder, needles) in [
        (&truncated, vec!["plane_2.jpg"]),
        (&missing, vec!["plane_1.jpg"]),
        (&basis, vec!["info.json", "basis", "100 values"]),
        (&kind, vec!["info.json", "type", "neural"]),
    ] {
        let out = tmp.path().join("out.png");
        let (code, _, err) = run_vitrine(&[
            "relight",
            folder.to_str().unwrap(),
            "--light",
            "0,0,1",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 1, "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        for n in needles {
            assert!(err.contains(n), "{n} not in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// `per-light` across a 2 × 2 grid of nodes on a web RTI is each pixel's bilinear blend of
/// its nodes' single-node images (the blend written here from `grid_cell`).
#[test]
fn per_light_grid_blends_web_nodes_as_written() {
    let Some(dir) = web_dir() else { return };
    use vitrine::relight::per_light::{grid_cell, per_light_grid};
    let rti = subsample(&load(&dir, "bilinear_mycc"), 37);
    let node = |i: usize| -> Vec<(DVec3, DVec3)> {
        (0..5)
            .map(|k| {
                let a = 0.7 * k as f64 + i as f64;
                let d = DVec3::new(0.5 * a.cos(), 0.5 * a.sin(), 0.7).normalize();
                (d, DVec3::new(0.2 + 0.1 * i as f64, 0.3, 0.25 + 0.05 * k as f64))
            })
            .collect()
    };
    let nodes: Vec<_> = (0..4).map(node).collect();
    let grid = per_light_grid(&rti, &nodes, Encoding::Srgb);
    let singles: Vec<Vec<f32>> =
        nodes.iter().map(|n| per_light_image(&rti, n, Encoding::Srgb)).collect();
    let (w, h) = (rti.width(), rti.height());
    let mut worst = 0f64;
    for y in 0..h {
        let (r0, fy) = grid_cell(y, h, 2);
        assert_eq!(r0, 0);
        for x in 0..w {
            let (_, fx) = grid_cell(x, w, 2);
            let (fx, fy) = (fx as f64, fy as f64);
            let wts = [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy];
            for c in 0..3 {
                let i = (y * w + x) * 3 + c;
                let want: f64 = (0..4).map(|n| wts[n] * singles[n][i] as f64).sum();
                worst = worst.max((grid[i] as f64 - want).abs() / want.max(1e-3));
            }
        }
    }
    assert!(worst < 1e-5, "grid against blended nodes: {worst}");
    // Every build of the kernel agrees (the portable loop and the AVX2 lanes).
    use vitrine::relight::fast::Build;
    for build in Build::available() {
        let other =
            vitrine::relight::per_light::per_light_with(build, &rti, &nodes, Encoding::Srgb);
        let d = other
            .iter()
            .zip(&grid)
            .map(|(a, b)| ((a - b) / b.max(1e-3)).abs())
            .fold(0f32, f32::max);
        assert!(d < 1e-4, "{build:?}: {d}");
    }
    let portable = vitrine::relight::per_light::per_light_with(
        Build::Portable,
        &rti,
        &nodes,
        Encoding::Linear,
    );
    let best = per_light_grid(&rti, &nodes, Encoding::Linear);
    let d = portable.iter().zip(&best).map(|(a, b)| (a - b).abs()).fold(0f32, f32::max);
    assert!(d < 1e-5, "linear, portable against best: {d}");
}
