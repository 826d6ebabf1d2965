//! Museum-size captures: files far larger than the work Vitrine needs from them.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use common::vitrine_bin;

/// The bundled scene, its icon, and the icon tiled 3 × 3 (1206 × 1185, the icon's sidecar).
fn gallery_and_tiled_icon() -> (vitrine::scene::Scene, vitrine::rti::RtiFile, vitrine::rti::RtiFile)
{
    let root = common::scenes_dir();
    let scene = vitrine::scene::Scene::load(&root.join("a-small-gallery.scene.json")).unwrap();
    let icon = vitrine::rti::RtiFile::load(&root.join("artworks/gilded-icon.ptm")).unwrap();
    let art = vitrine::rti::RtiFile { rti: tiled(&icon.rti, 3), sidecar: icon.sidecar.clone() };
    (scene, icon, art)
}

/// `rti` tiled `n × n`: a larger capture of real coefficients.
fn tiled(rti: &vitrine::rti::Rti, n: usize) -> vitrine::rti::Rti {
    let (w, h) = (rti.width(), rti.height());
    rti.with_pixels(n * w, n * h, |bytes, per| {
        let mut out = Vec::with_capacity(n * n * w * h * per);
        for y in 0..n * h {
            for _ in 0..n {
                out.extend_from_slice(&bytes[(y % h) * w * per..(y % h + 1) * w * per]);
            }
        }
        out
    })
}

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

/// Under one environment every pixel is lit alike: relit band by band (the lights or sums
/// made once, `relight::prepare`), the rows equal the whole image's to the bit, for a PTM,
/// an HSH and a web-format RTI, per-light and sums.
#[test]
fn bands_of_rows_relight_as_the_whole_image() {
    use glam::DVec3;
    use vitrine::relight::frame::ArtworkFrame;
    use vitrine::relight::{prepare, Environment, Method, Options};
    use vitrine::rti::{Encoding, RtiFile};
    let icon = RtiFile::load(&common::scenes_dir().join("artworks/gilded-icon.ptm")).unwrap().rti;
    let mut arts = vec![("icon", vitrine::relight::metrics::subsample(&icon, 150))];
    if let Some(d) = common::shared_data("rti/relight_cli_fits") {
        let hsh = RtiFile::load(&d.join("full72_hsh9.rti")).unwrap().rti;
        arts.push(("hsh9", vitrine::relight::metrics::subsample(&hsh, 120)));
        let web = RtiFile::load(&d.join("web/bilinear_mycc")).unwrap().rti;
        arts.push(("web", vitrine::relight::metrics::subsample(&web, 120)));
    }
    let Some(probes) = common::shared_data("lighting/hdr/probulator") else { return };
    let map = vitrine::envmap::read_map(&probes.join("grace.hdr")).unwrap();
    let frame = ArtworkFrame::facing(DVec3::new(0.1, 0.2, -1.0), DVec3::Y).unwrap();
    for (name, rti) in &arts {
        for method in [Method::PerLight, Method::Lights] {
            let opts = Options { count: 32, ..Options::new(method, Encoding::Srgb, 1.0) };
            let p = prepare(rti, &[Environment::Map(map.clone())], &frame, &opts).unwrap();
            let whole = p.relit(rti, &opts);
            let w3 = rti.width() * 3;
            let mut stitched = Vec::new();
            for y0 in (0..rti.height()).step_by(17) {
                let band = p.relit(&rti.rows(y0, y0 + 17), &opts);
                assert_eq!(band.centre_rgb, whole.centre_rgb);
                stitched.extend(band.linear);
            }
            assert_eq!(stitched.len(), rti.height() * w3);
            assert!(stitched == whole.linear, "{name} {}: bands differ", method.name());
        }
    }
}

/// `vitrine relight --env -o X.png`, written band by band, is the display of the image the
/// library relights whole (the same PNG pixels as the EXR's linear light displayed).
#[test]
fn relight_png_in_bands_is_the_whole_image_displayed() {
    let Some(probes) = common::shared_data("lighting/hdr/probulator") else { return };
    let tmp = tempfile::tempdir().unwrap();
    let art = common::scenes_dir().join("artworks/gilded-icon.ptm");
    let env = probes.join("uffizi.hdr");
    let png = tmp.path().join("lit.png");
    let exr = tmp.path().join("lit.exr");
    for out in [&png, &exr] {
        let (code, _, err) = common::run_vitrine(&[
            "relight",
            art.to_str().unwrap(),
            "--env",
            env.to_str().unwrap(),
            "--method",
            "per-light",
            "--count",
            "64",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let shown = image::open(&png).unwrap().to_rgb8();
    let (w, h, linear) = vitrine::imageio::read_exr(&exr).unwrap();
    assert_eq!((shown.width() as usize, shown.height() as usize), (w, h));
    let relit = vitrine::relight::Relit {
        width: w,
        height: h,
        linear,
        centre_rgb: glam::DVec3::ZERO,
        lights_per_node: 64,
        method: vitrine::relight::Method::PerLight,
    };
    // Auto exposure maps the centre to the capture's level: the ratio from the library's
    // own relight of the same settings.
    let map = vitrine::envmap::read_map(&env).unwrap();
    let frame =
        vitrine::relight::frame::ArtworkFrame::facing(glam::DVec3::NEG_Z, glam::DVec3::Y).unwrap();
    let opts = vitrine::relight::Options {
        count: 64,
        ..vitrine::relight::Options::new(
            vitrine::relight::Method::PerLight,
            vitrine::rti::Encoding::Srgb,
            1.0,
        )
    };
    let file = vitrine::rti::RtiFile::load(&art).unwrap();
    let whole = vitrine::relight::relight(
        &file.rti,
        &[vitrine::relight::Environment::Map(map)],
        &frame,
        &opts,
    )
    .unwrap();
    let relit = vitrine::relight::Relit { centre_rgb: whole.centre_rgb, ..relit };
    // The PNG's colours as a visitor sees them (the default), adapted to the same light.
    let want = relit.display(
        vitrine::relight::Exposure::Auto { ev: 0.0 },
        1.0,
        vitrine::color::adapt::Adaptation::Visitor,
    );
    let mut worst = 0i32;
    for (a, b) in shown.as_raw().chunks_exact(3).zip(want.chunks_exact(4)) {
        for c in 0..3 {
            worst = worst.max((a[c] as i32 - b[c] as i32).abs());
        }
    }
    // The EXR holds f32 exactly; the PNG is the same bytes.
    assert_eq!(worst, 0, "PNG against the EXR displayed: {worst} levels");
}

/// Lights over the front hemisphere, some grazing (`grazing`: every fifth at 1° above the
/// artwork), of varied colour: `(direction in the artwork frame, rgb / E_c)`, as the
/// per-light kernel takes them.
fn front_lights(n: usize, seed: u64, grazing: bool) -> Vec<(glam::DVec3, glam::DVec3)> {
    let mut s = seed;
    let mut unit = move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|i| {
            let z = if grazing && i % 5 == 0 { 0.02 } else { 0.3 + 0.7 * unit() };
            let a = std::f64::consts::TAU * unit();
            let r = (1.0 - z * z).sqrt();
            let d = glam::DVec3::new(r * a.cos(), r * a.sin(), z);
            (d, glam::DVec3::new(unit(), unit(), unit()) * 0.6 / n as f64)
        })
        .collect()
}

/// [`front_lights`] as world lights of an artwork facing +Z (its frame's directions are
/// the world's), for the sums.
fn dir_lights(lights: &[(glam::DVec3, glam::DVec3)]) -> Vec<vitrine::sampling::DirLight> {
    lights
        .iter()
        .map(|(d, rgb)| vitrine::sampling::DirLight {
            direction: *d,
            rgb: *rgb,
            solid_angle_sr: 0.01,
            angular_width_deg: 6.0,
        })
        .collect()
}

/// The captures the pyramid and window tests read: relight-cli's fits of one real capture
/// (PTM RGB, PTM LRGB, HSH 9) and the bundled icon (LRGB).
fn real_rtis() -> Vec<(String, vitrine::rti::Rti)> {
    let mut out = Vec::new();
    let icon = common::scenes_dir().join("artworks/gilded-icon.ptm");
    out.push(("gilded-icon.ptm".into(), vitrine::rti::RtiFile::load(&icon).unwrap().rti));
    if let Some(d) = common::shared_data("rti/relight_cli_fits") {
        for f in ["full72_ptm_rgb.ptm", "full72_ptm_lrgb.ptm", "full72_hsh9.rti"] {
            out.push((f.into(), vitrine::rti::RtiFile::load(&d.join(f)).unwrap().rti));
        }
        let web = d.join("web/rbf_mrgb");
        out.push(("web/rbf_mrgb".into(), vitrine::rti::RtiFile::load(&web).unwrap().rti));
    }
    out
}

#[test]
fn a_window_of_a_level_relights_exactly_as_that_part_of_the_whole_level() {
    use vitrine::relight::fast::Build;
    use vitrine::relight::grid::{linear_image, linear_image_at, SumGrid};
    use vitrine::relight::per_light::{per_light_at, per_light_grid};
    use vitrine::rti::pyramid::{Pyramid, Window};
    use vitrine::rti::Encoding;
    // A 3 × 3 grid of nodes, each lit differently: a window placed wrongly on the grid
    // blends other nodes and differs.
    let nodes: Vec<_> = (0..9).map(|i| front_lights(12, 7 + i, true)).collect();
    let frame =
        vitrine::relight::frame::ArtworkFrame::facing(glam::DVec3::Z, glam::DVec3::Y).unwrap();
    for (name, rti) in real_rtis() {
        let levels = Pyramid::build(&rti, |_, _| {});
        for level in [0, 1] {
            let lr = levels.level(&rti, level);
            let (w, h) = (lr.width(), lr.height());
            let win = Window::covering((w, h), level, [0.31, 0.17, 0.74, 0.6], 0.0);
            let cut = win.cut(lr);
            // Channels of the window's image not bit-equal to its part of the whole level's.
            let differing = |whole: &[f32], part: &[f32]| -> usize {
                (0..win.height * win.width * 3)
                    .filter(|i| {
                        let (y, x, c) = (i / 3 / win.width, i / 3 % win.width, i % 3);
                        let a = whole[((win.y0 + y) * w + win.x0 + x) * 3 + c];
                        a.to_bits() != part[*i].to_bits()
                    })
                    .count()
            };
            for enc in [Encoding::Srgb, Encoding::Linear] {
                let whole = per_light_grid(lr, &nodes, enc);
                let part = per_light_at(Build::best(), &cut, &win, &nodes, enc);
                let differ = differing(&whole, &part);
                assert_eq!(differ, 0, "{name} level {level} {enc:?}: per-light window differs");
                // The sums of the same nodes' lights (as world lights facing +Z).
                let sums: Vec<_> = nodes
                    .iter()
                    .map(|l| {
                        vitrine::relight::sums::Sums::from_lights(
                            &dir_lights(l),
                            &frame,
                            lr.basis(),
                            1.0,
                        )
                    })
                    .collect();
                let grid = SumGrid { k: 3, nodes: sums };
                let whole = linear_image(lr, &grid, enc);
                let part = linear_image_at(&cut, &win, &grid, enc);
                let differ = differing(&whole, &part);
                assert_eq!(differ, 0, "{name} level {level} {enc:?}: sums window differs");
            }
            // The same window placed at the level's origin is another part of the grid.
            if level == 0 {
                let wrong = Window { x0: 0, y0: 0, ..win };
                let a = per_light_at(Build::best(), &cut, &win, &nodes, Encoding::Srgb);
                let b = per_light_at(Build::best(), &cut, &wrong, &nodes, Encoding::Srgb);
                assert_ne!(a, b, "{name}: the window's place must matter");
            }
        }
    }
}

#[test]
fn coarser_levels_relit_are_the_average_of_the_finer_relit() {
    use vitrine::relight::grid::{linear_image, SumGrid};
    use vitrine::relight::per_light::per_light_grid;
    use vitrine::rti::pyramid::halve;
    use vitrine::rti::Encoding;
    let frame =
        vitrine::relight::frame::ArtworkFrame::facing(glam::DVec3::Z, glam::DVec3::Y).unwrap();
    // Lights where captures have theirs (30° and more above the artwork): grazing light
    // extrapolates the fits far below zero, and the clamp at zero is not linear.
    let lights = front_lights(40, 3, false);
    for (name, rti) in real_rtis() {
        let coarse = halve(&rti);
        let (w, h, w2) = (rti.width(), rti.height(), coarse.width());
        // The mean of each 2 × 2 block of the finer image (the even part of the image).
        let average = |img: &[f32]| -> Vec<f64> {
            let mut out = vec![0f64; (w / 2) * (h / 2) * 3];
            for y in 0..h / 2 {
                for x in 0..w / 2 {
                    for c in 0..3 {
                        let v = |dx: usize, dy: usize| img[((2 * y + dy) * w + 2 * x + dx) * 3 + c];
                        out[(y * (w / 2) + x) * 3 + c] =
                            (v(0, 0) + v(1, 0) + v(0, 1) + v(1, 1)) as f64 / 4.0;
                    }
                }
            }
            out
        };
        // Relative RMS and worst difference of the coarse image against the mean, over
        // the pixels of whole blocks, relative to the mean's RMS.
        let against = |img: &[f32], mean: &[f64]| -> (f64, f64) {
            let (mut se, mut ss, mut worst) = (0.0, 0.0, 0f64);
            for y in 0..h / 2 {
                for x in 0..w / 2 {
                    for c in 0..3 {
                        let m = mean[(y * (w / 2) + x) * 3 + c];
                        let d = img[(y * w2 + x) * 3 + c] as f64 - m;
                        se += d * d;
                        ss += m * m;
                        worst = worst.max(d.abs());
                    }
                }
            }
            ((se / ss).sqrt(), worst / (ss / mean.len() as f64).sqrt())
        };
        // The sums, in linear light: a coarse pixel is the mean of its block, to the
        // rounding of the mean to a byte (and for LRGB, the product of means).
        let grid = SumGrid::single(vitrine::relight::sums::Sums::from_lights(
            &dir_lights(&lights),
            &frame,
            rti.basis(),
            1.0,
        ));
        let fine = linear_image(&rti, &grid, Encoding::Linear);
        let mean = average(&fine);
        let (rms, worst) = against(&linear_image(&coarse, &grid, Encoding::Linear), &mean);
        // Measured: icon 2.9e-3, PTM RGB 4.4e-3, LRGB (relight-cli's noisy JPEG-LRGB fit,
        // whose pixels often clamp at zero within a block) 3.6e-2, HSH 9 and web below
        // those. Averaging colour and polynomial apart gave 3.5e-3 and 3.8e-2.
        let lrgb = name.contains("lrgb");
        eprintln!(
            "{name}: sums, coarse against the mean: relative RMS {rms:.2e}, worst {worst:.2e}"
        );
        let bound = if lrgb { 0.05 } else { 0.01 };
        assert!(rms < bound, "{name}: sums relative RMS {rms:.2e} (bound {bound})");
        // A pyramid of the wrong blocks (shifted by a pixel) is far off: the test sees it.
        let shifted = halve(&rti.rows(1, h));
        let (rms_shifted, _) = {
            let img = linear_image(&shifted, &grid, Encoding::Linear);
            against(&img, &mean)
        };
        assert!(rms_shifted > 3.0 * rms, "{name}: shifted blocks {rms_shifted:.2e} vs {rms:.2e}");
        // Per-light of sRGB files decodes each light's value before the sum: not linear in
        // the bytes, so within a stated tolerance.
        let nodes = vec![lights.clone()];
        let fine = per_light_grid(&rti, &nodes, Encoding::Srgb);
        let mean = average(&fine);
        let (rms, _) = against(&per_light_grid(&coarse, &nodes, Encoding::Srgb), &mean);
        eprintln!("{name}: per-light sRGB, coarse against the mean: relative RMS {rms:.2e}");
        assert!(rms < 0.05, "{name}: per-light relative RMS {rms:.2e}");
    }
}

/// The app's CPU preview of a capture larger than its base level: the lighting thread's
/// window of the view is, to the byte, that part of the whole artwork lit as the CLI and
/// boards light it, and its base level is the pyramid's level relit whole.
#[cfg(feature = "app")]
#[test]
fn the_lighting_threads_view_window_is_that_part_of_the_whole_image() {
    use vitrine::app::worker::{light_levels, Job, Settings as AppSettings, BASE_PIXELS};
    use vitrine::relight::{Exposure, Method};
    use vitrine::rti::pyramid::{self, Pyramid, Window};
    // The icon tiled 3 × 3: 1206 × 1185, past the base level's 2¹⁸ pixels.
    let (scene, _, art) = gallery_and_tiled_icon();
    let levels = Pyramid::build(&art.rti, |_, _| {});
    let sizes = pyramid::level_sizes(art.rti.width(), art.rti.height());
    let base = pyramid::base_level(&sizes, BASE_PIXELS);
    assert!(base >= 1, "{sizes:?}");
    let view = Window::covering(sizes[0], 0, [0.4, 0.35, 0.7, 0.6], 0.0);
    for method in [Method::PerLight, Method::Moments] {
        let job = |view: Option<Window>| Job {
            generation: 1,
            doc: scene.document.clone(),
            artwork: 0,
            path: scene.path.clone(),
            sides: vec![Some("left only".into())],
            settings: AppSettings {
                method,
                count: 24,
                map_height: 16,
                grid: Some(3),
                ..AppSettings::default()
            },
            exposure: Exposure::Lux(150.0),
            adaptation: Default::default(),
            cpu_image: true,
            export: None,
            view,
        };
        let mut cache = vitrine::envmap::RasterCache::default();
        let (whole, _) = light_levels(&job(None), &art, &levels, &mut cache, false).unwrap();
        let (seen, _) = light_levels(&job(Some(view)), &art, &levels, &mut cache, false).unwrap();
        let full = whole.sides[0].image.as_ref().unwrap();
        let side = &seen.sides[0];
        let (win, detail) = side.detail.as_ref().expect("a window finer than the base");
        assert_eq!(*win, view);
        let mut differ = 0;
        for y in 0..win.height {
            for x in 0..win.width {
                let a = &full[((win.y0 + y) * art.rti.width() + win.x0 + x) * 4..][..4];
                let b = &detail[(y * win.width + x) * 4..][..4];
                differ += usize::from(a != b);
            }
        }
        assert_eq!(differ, 0, "{method:?}: the window differs from the whole image");
        assert_eq!(side.image_window, Some(Window::whole(levels.level(&art.rti, base), base)));
        let b = side.image.as_ref().unwrap();
        assert_eq!(b.len(), sizes[base].0 * sizes[base].1 * 4);
    }
}

/// Linear RGB halved as the pyramid halves bytes: each pixel the mean of the 2 × 2 (or
/// fewer, along an odd edge) above it.
fn halve_linear(linear: &[f32], w: usize, h: usize) -> (Vec<f32>, usize, usize) {
    let (w2, h2) = (w.div_ceil(2), h.div_ceil(2));
    let mut out = vec![0f32; w2 * h2 * 3];
    for y in 0..h2 {
        for x in 0..w2 {
            for c in 0..3 {
                let (mut sum, mut n) = (0.0, 0.0);
                for (xx, yy) in [(2 * x, 2 * y), (2 * x + 1, 2 * y), (2 * x, 2 * y + 1)]
                    .into_iter()
                    .chain([(2 * x + 1, 2 * y + 1)])
                {
                    if xx < w && yy < h {
                        sum += linear[(yy * w + xx) * 3 + c];
                        n += 1.0;
                    }
                }
                out[(y * w2 + x) * 3 + c] = sum / n;
            }
        }
    }
    (out, w2, h2)
}

/// ΔE2000's 95th percentile between the same rectangle of two RGB8 sheets, and the share
/// of the first's pixels neither black nor white.
fn sheet_de95(
    a: &vitrine::board::draw::Sheet,
    b: &vitrine::board::draw::Sheet,
    rect: [usize; 4],
) -> (f32, f64) {
    use palette::color_difference::Ciede2000;
    use vitrine::relight::metrics::lab_of_display;
    let [x0, y0, w, h] = rect;
    let rgba = |s: &vitrine::board::draw::Sheet| -> Vec<u8> {
        let mut out = Vec::with_capacity(w * h * 4);
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                let i = (y * s.width + x) * 3;
                out.extend_from_slice(&s.rgb[i..i + 3]);
                out.push(255);
            }
        }
        out
    };
    let (pa, pb) = (rgba(a), rgba(b));
    let lit = pa.chunks_exact(4).filter(|p| p[..3].iter().any(|v| *v > 10 && *v < 245)).count();
    let mut de: Vec<f32> = lab_of_display(&pa)
        .iter()
        .zip(&lab_of_display(&pb))
        .map(|(x, y)| x.difference(*y))
        .collect();
    de.sort_by(f32::total_cmp);
    (de[de.len() * 95 / 100], lit as f64 / (w * h) as f64)
}

/// A board of a capture larger than its panels lights them at the pyramid level the sheet
/// draws them at — at least as fine as the drawn image, not twice as fine — and that
/// lighting, drawn, is invisible (ΔE95 < 1) against the capture lit at full resolution
/// and averaged to the level, drawn alike.
#[test]
fn a_board_lights_a_large_capture_at_the_level_its_panels_draw() {
    use vitrine::board::{self, BoardOptions};
    use vitrine::relight::{pipeline, Method};
    let (scene, icon, art) = gallery_and_tiled_icon();
    let presets: Vec<Option<String>> =
        board::resolve_presets(&scene, &[], true).unwrap().into_iter().take(2).collect();
    let opts = BoardOptions {
        presets: presets.clone(),
        page: (1600, 1131),
        exposure: board::BoardExposure::PerPanel,
        lighting: pipeline::Overrides {
            method: Some(Method::PerLight),
            count: Some(32),
            auto_de95: Some(None),
            map_height: Some(16),
            ..Default::default()
        },
        date: "test".into(),
        ..BoardOptions::default()
    };
    let b = board::build(&scene, &art, "tiled", &opts, &|_, _, _| {}).unwrap();
    assert!(b.works[0].level >= 1, "a 1206 × 1185 capture in a panel of a 1600 px sheet");
    let sheet = board::draw::render(&b).unwrap();
    for (p, r) in b.panels.iter().zip(&sheet.panels) {
        let [_, _, dw, dh] = r.image;
        let (lw, lh) = (p.relit.width, p.relit.height);
        eprintln!("level {}: lit {lw} × {lh}, drawn {dw} × {dh}", b.works[0].level);
        assert!(lw >= dw && lh >= dh, "lit {lw} × {lh} is coarser than drawn {dw} × {dh}");
        assert!(lw < 2 * dw, "lit {lw} × {lh}: the next level would do for {dw} × {dh}");
    }
    // No light draws black at any size, reduced or enlarged (not the sheet's white); a
    // capture smaller than its panel is lit at its own resolution and enlarged.
    let assert_dark = |b: &board::Board| {
        let mut dark = b.clone();
        for p in &mut dark.panels {
            p.relit.linear.iter_mut().for_each(|v| *v = 0.0);
        }
        let sheet = board::draw::render(&dark).unwrap();
        for r in &sheet.panels {
            // Inside the frame drawn round the image.
            let [x0, y0, w, h] = [r.image[0] + 3, r.image[1] + 3, r.image[2] - 6, r.image[3] - 6];
            for y in y0..y0 + h {
                let row = &sheet.rgb[(y * sheet.width + x0) * 3..(y * sheet.width + x0 + w) * 3];
                assert!(row.iter().all(|v| *v == 0), "an unlit panel is black, row {y}");
            }
        }
    };
    assert_dark(&b);
    // The 402 × 395 icon on an A3 sheet's panels, larger than it.
    let a3 = BoardOptions { page: board::A3_300DPI, ..opts.clone() };
    let small = board::build(&scene, &icon, "icon", &a3, &|_, _, _| {}).unwrap();
    assert_eq!(small.works[0].level, 0);
    assert_dark(&small);
    let small_sheet = board::draw::render(&small).unwrap();
    for (p, r) in small.panels.iter().zip(&small_sheet.panels) {
        assert!(p.relit.width < r.image[2], "the icon is enlarged: {:?}", r.image);
        let (_, lit) = sheet_de95(&small_sheet, &small_sheet, r.image);
        assert!(lit > 0.5, "the enlarged icon is drawn ({lit:.2} lit)");
    }
    // The same panels lit at full resolution, then averaged to the level as the pyramid
    // averages (so that both are drawn by the same resampling).
    let settings =
        pipeline::Settings::resolve(&scene, &art.rti, art.sidecar.encoding, &opts.lighting)
            .unwrap();
    let want = pipeline::Want {
        image: true,
        nodes: false,
        centre_lights: None,
        lux_grid: (1, 1),
        ..pipeline::Want::default()
    };
    let mut full = b.clone();
    for (p, preset) in full.panels.iter_mut().zip(&presets) {
        let lit =
            pipeline::light_preset(&scene, preset.as_deref(), &art.rti, &settings, &want).unwrap();
        let mut relit = lit.relit.unwrap();
        assert_eq!((relit.width, relit.height), (1206, 1185));
        for _ in 0..b.works[0].level {
            (relit.linear, relit.width, relit.height) =
                halve_linear(&relit.linear, relit.width, relit.height);
        }
        assert_eq!((relit.width, relit.height), (p.relit.width, p.relit.height));
        p.relit = relit;
    }
    let averaged = board::draw::render(&full).unwrap();
    for r in &sheet.panels {
        let (de95, lit) = sheet_de95(&sheet, &averaged, r.image);
        eprintln!(
            "level {}: ΔE95 {de95:.3} against full resolution averaged, {lit:.2} lit",
            b.works[0].level
        );
        assert!(lit > 0.5, "only {lit:.2} of the panel is neither black nor white");
        assert!(de95 < 1.0, "ΔE95 {de95:.3}: visible");
    }
}
