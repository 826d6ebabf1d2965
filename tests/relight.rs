//! Environment relighting: moments against brute force, lights converging to moments on
//! the real probes, HSH against brute force, rotation, per-light, the light grid, edge
//! cases, the CLI.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::f64::consts::{PI, TAU};

use common::{run_vitrine, shared_data};
use glam::{DVec3, Vec3};
use rand::{Rng, SeedableRng};
use vitrine::envmap::latlong::direction;
use vitrine::envmap::{read_map, LatLong};
use vitrine::relight::frame::ArtworkFrame;
use vitrine::relight::{relight, Environment, Method, Options};
use vitrine::rti::hsh::Hsh;
use vitrine::rti::ptm::{Ptm, PtmFormat, PtmVersion};
use vitrine::rti::{Encoding, Rti};
use vitrine::sampling::DirLight;

fn opts(method: Method) -> Options {
    Options::new(method, Encoding::Linear, 1.0)
}

fn random_ptm(w: usize, h: usize, format: PtmFormat, seed: u64) -> Rti {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let polys = format.polynomials();
    Rti::Ptm(Ptm {
        version: PtmVersion::V1_2,
        format,
        width: w,
        height: h,
        scale: [0.6, 0.55, 0.4, 0.9, 0.8, 1.1],
        bias: [140, 130, 128, 100, 110, 20],
        coeffs: (0..w * h * 6 * polys).map(|_| rng.random()).collect(),
        rgb: if format.has_rgb() {
            (0..w * h * 3).map(|_| rng.random()).collect()
        } else {
            Vec::new()
        },
    })
}

fn random_hsh(w: usize, h: usize, terms: usize, seed: u64) -> Rti {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    Rti::Hsh(Hsh {
        width: w,
        height: h,
        terms,
        basis_type: 2,
        scale: (0..terms).map(|k| 1.5 - 0.05 * k as f32).collect(),
        bias: (0..terms).map(|k| -0.7 + 0.02 * k as f32).collect(),
        data: (0..w * h * 3 * terms).map(|_| rng.random()).collect(),
    })
}

/// A random map that is zero on every texel reaching behind the plane of `n`, so exact
/// and brute-force integrals agree without a horizon approximation.
fn random_front_map(w: usize, h: usize, n: DVec3, seed: u64) -> LatLong {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let margin = (2.0 * PI / h as f64).sin();
    let mut map = LatLong::new(w, h);
    for j in 0..h {
        for i in 0..w {
            if n.dot(map.texel_direction(i, j)) > margin {
                map.set(
                    i,
                    j,
                    Vec3::new(
                        rng.random_range(0.0..2.0),
                        rng.random_range(0.0..2.0),
                        rng.random_range(0.0..2.0),
                    ),
                );
            }
        }
    }
    map
}

fn dequantised(p: &Ptm, x: usize, y: usize, group: usize) -> [f64; 6] {
    let stride = p.coeffs_per_pixel();
    let base = (y * p.width + x) * stride + group * 6;
    std::array::from_fn(|i| (p.coeffs[base + i] as f64 - p.bias[i] as f64) * p.scale[i] as f64)
}

/// Brute force written here: every texel split into `sub × sub` midpoint parts, each a
/// light through the PTM polynomial, linear file.
fn brute_force_ptm(rti: &Rti, map: &LatLong, frame: &ArtworkFrame, sub: usize) -> Vec<f64> {
    let Rti::Ptm(p) = rti else { panic!() };
    let (w, h) = (p.width, p.height);
    let mut out = vec![0.0; w * h * 3];
    for j in 0..map.height() {
        let (t0, t1) =
            (PI * j as f64 / map.height() as f64, PI * (j + 1) as f64 / map.height() as f64);
        for i in 0..map.width() {
            let l = map.get(i, j).as_dvec3();
            if l == DVec3::ZERO {
                continue;
            }
            for b in 0..sub {
                let ta = t0 + (t1 - t0) * b as f64 / sub as f64;
                let tb = t0 + (t1 - t0) * (b + 1) as f64 / sub as f64;
                let omega = TAU / (map.width() * sub) as f64 * (ta.cos() - tb.cos());
                for a in 0..sub {
                    let u = (i as f64 + (a as f64 + 0.5) / sub as f64) / map.width() as f64;
                    let d = frame.to_artwork(direction(u, 0.5 * (ta + tb) / PI));
                    if d.z <= 0.0 {
                        continue;
                    }
                    let phi = [d.x * d.x, d.y * d.y, d.x * d.y, d.x, d.y, 1.0];
                    for y in 0..h {
                        for x in 0..w {
                            for c in 0..3 {
                                let g = if p.format == PtmFormat::Rgb { c } else { 0 };
                                let a = dequantised(p, x, y, g);
                                let mut v: f64 = a.iter().zip(phi).map(|(a, f)| a * f).sum();
                                if p.format.has_rgb() {
                                    v *= p.rgb[(y * w + x) * 3 + c] as f64 / 255.0;
                                }
                                out[(y * w + x) * 3 + c] += l[c] * omega * v / 255.0;
                            }
                        }
                    }
                }
            }
        }
    }
    out
}

/// Largest difference relative to the largest value, the reference clamped at 0 as the
/// relit image is (a negative sum is no light).
fn max_rel(a: &[f32], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).map(|(x, y)| (*x as f64 - y.max(0.0)).abs() / scale).fold(0.0, f64::max)
}

#[test]
fn moments_equal_brute_force_on_random_ptms() {
    let frame = ArtworkFrame::facing(DVec3::new(0.3, 0.2, -1.0), DVec3::Y).unwrap();
    for (k, (format, w, h)) in
        [(PtmFormat::Lrgb, 7, 5), (PtmFormat::Rgb, 3, 9), (PtmFormat::Lum, 5, 1)]
            .into_iter()
            .enumerate()
    {
        let rti = random_ptm(w, h, format, k as u64);
        let map = random_front_map(32, 16, frame.normal, 40 + k as u64);
        let relit = relight(&rti, &[Environment::Map(map.clone())], &frame, &opts(Method::Moments))
            .unwrap();
        let brute = brute_force_ptm(&rti, &map, &frame, 24);
        let err = max_rel(&relit.linear, &brute);
        assert!(err < 1e-5, "{format:?} {w}x{h}: {err:e}");
    }
}

/// Texels straddling the artwork's horizon are split; against a finer brute force.
#[test]
fn moments_handle_the_horizon() {
    let frame = ArtworkFrame::facing(DVec3::new(0.2, -0.1, -1.0), DVec3::Y).unwrap();
    let rti = random_ptm(3, 3, PtmFormat::Lrgb, 9);
    let map = LatLong::from_fn(32, 16, |d| DVec3::new(1.0 + d.x, 1.5 + d.y, 2.0 - d.z));
    let relit =
        relight(&rti, &[Environment::Map(map.clone())], &frame, &opts(Method::Moments)).unwrap();
    let brute = brute_force_ptm(&rti, &map, &frame, 48);
    let err = max_rel(&relit.linear, &brute);
    assert!(err < 2e-3, "{err:e}");
}

fn rms_rel(a: &[f32], b: &[f32]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| ((x - y) as f64).powi(2)).sum();
    let den: f64 = b.iter().map(|y| (*y as f64).powi(2)).sum();
    (num / den).sqrt()
}

fn icon() -> Rti {
    vitrine::rti::RtiFile::load(&common::scenes_dir().join("artworks/gilded-icon.ptm")).unwrap().rti
}

#[test]
fn lights_converge_to_moments_on_the_probes() {
    let Some(dir) = shared_data("lighting/hdr/probulator") else { return };
    let rti = icon();
    let frame = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
    for name in ["uffizi", "grace", "pisa", "ennis", "wells"] {
        let env = [Environment::Map(read_map(&dir.join(format!("{name}.hdr"))).unwrap())];
        let exact = relight(&rti, &env, &frame, &opts(Method::Moments)).unwrap();
        let mut errors = Vec::new();
        for count in [16, 64, 256] {
            for sampler in [vitrine::sampling::Method::MedianCut, vitrine::sampling::Method::Sis] {
                let o = Options { count, sampler, ..opts(Method::Lights) };
                let lit = relight(&rti, &env, &frame, &o).unwrap();
                errors.push((count, sampler, rms_rel(&lit.linear, &exact.linear)));
            }
        }
        eprintln!("{name}: {errors:?}");
        for (count, sampler, e) in &errors {
            if *count == 256 {
                assert!(*e < 0.02, "{name} {sampler:?} at 256: {e}");
            }
        }
        // Converging: 256 lights beat 16 for each sampler.
        assert!(errors[4].2 < errors[0].2 && errors[5].2 < errors[1].2, "{name}: {errors:?}");
    }
}

#[test]
fn hsh_direct_equals_brute_force() {
    let frame = ArtworkFrame::facing(DVec3::new(-0.2, 0.3, -1.0), DVec3::Y).unwrap();
    for terms in [4, 9, 16] {
        let rti = random_hsh(5, 3, terms, terms as u64);
        let map = random_front_map(32, 16, frame.normal, 7);
        let relit =
            relight(&rti, &[Environment::Map(map.clone())], &frame, &opts(Method::HshDirect))
                .unwrap();
        // Brute force: every texel a light through the point-light evaluation.
        let mut brute = vec![0.0f64; 5 * 3 * 3];
        let g = map.geometry();
        for j in 0..map.height() {
            for i in 0..map.width() {
                let l = map.get(i, j).as_dvec3();
                if l == DVec3::ZERO {
                    continue;
                }
                let d = frame.to_artwork(map.texel_direction(i, j));
                let pl = vitrine::rti::eval::PointLight::new(
                    &rti,
                    d.as_vec3(),
                    vitrine::rti::eval::Decode::Exact,
                );
                for y in 0..3 {
                    let mut row = vec![0f32; 15];
                    pl.row(y, &mut row);
                    for (k, v) in row.iter().enumerate() {
                        brute[y * 15 + k] += l[k % 3] * g.solid_angle(j) * *v as f64 / 255.0;
                    }
                }
            }
        }
        let err = max_rel(&relit.linear, &brute);
        assert!(err < 1e-5, "{terms} terms: {err:e}");
    }
}

/// hsh-sh equals hsh-direct where the map is band-limited to order 3 (the SH projection is
/// then exact), up to the texel quadrature.
#[test]
fn hsh_sh_agrees_with_direct_for_band_limited_maps() {
    let frame = ArtworkFrame::facing(DVec3::new(0.1, 0.2, -1.0), DVec3::Y).unwrap();
    let rti = random_hsh(4, 4, 9, 3);
    let map = LatLong::from_fn(256, 128, |d| {
        DVec3::new(2.0 + d.y + 0.5 * d.x * d.z, 2.0 - 0.3 * d.x, 1.5 + 0.4 * d.z * d.z)
    });
    let direct =
        relight(&rti, &[Environment::Map(map.clone())], &frame, &opts(Method::HshDirect)).unwrap();
    let via_sh = relight(&rti, &[Environment::Map(map)], &frame, &opts(Method::HshSh)).unwrap();
    let e = rms_rel(&via_sh.linear, &direct.linear);
    assert!(e < 0.01, "{e}");
}

#[test]
fn rotation_by_a_full_turn_is_the_identity_and_a_quarter_turn_shifts_the_map() {
    let rti = random_ptm(6, 4, PtmFormat::Lrgb, 2);
    let frame = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
    let map = LatLong::from_fn(64, 32, |d| DVec3::splat(1.0 + d.x + (3.0 * d.z).sin().abs()));
    let env = [Environment::Map(map.clone())];
    let base = relight(&rti, &env, &frame, &opts(Method::Moments)).unwrap();
    let full =
        relight(&rti, &env, &frame, &Options { rotate_rad: TAU, ..opts(Method::Moments) }).unwrap();
    assert!(
        max_rel(&full.linear, &base.linear.iter().map(|v| *v as f64).collect::<Vec<_>>()) < 1e-5
    );
    // Rotating by 90° about +Y maps ω to R ω; the map shifted by a quarter of its width in
    // −u (φ − π/2 … see envmap tests) is the same environment.
    let quarter =
        relight(&rti, &env, &frame, &Options { rotate_rad: -PI / 2.0, ..opts(Method::Moments) })
            .unwrap();
    let (w, h) = (map.width(), map.height());
    let mut shifted = LatLong::new(w, h);
    for j in 0..h {
        for i in 0..w {
            shifted.set((i + w / 4) % w, j, map.get(i, j));
        }
    }
    let direct =
        relight(&rti, &[Environment::Map(shifted)], &frame, &opts(Method::Moments)).unwrap();
    assert!(
        max_rel(&quarter.linear, &direct.linear.iter().map(|v| *v as f64).collect::<Vec<_>>())
            < 1e-3
    );
}

/// A PTM whose polynomial is a positive constant plus small terms: no pixel clamps, so
/// sums and blends of it are exactly linear.
fn positive_ptm(w: usize, h: usize, seed: u64) -> Rti {
    let mut rti = random_ptm(w, h, PtmFormat::Lrgb, seed);
    if let Rti::Ptm(p) = &mut rti {
        for (k, b) in p.coeffs.iter_mut().enumerate() {
            *b = if k % 6 == 5 { 250 } else { 128 + (*b % 16) };
        }
        p.bias = [128, 128, 128, 128, 128, 0];
    }
    rti
}

fn light(d: DVec3, e: f64) -> DirLight {
    DirLight {
        direction: d.normalize(),
        rgb: DVec3::splat(e),
        solid_angle_sr: 1e-4,
        angular_width_deg: 0.5,
    }
}

/// For a linear file and lights where the polynomial stays positive, per-light equals the
/// sums; for an sRGB file one light gives the same either way.
#[test]
fn per_light_agrees_with_the_sums_where_it_should() {
    let frame = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
    let rti = positive_ptm(5, 3, 4);
    let lights = vec![
        light(DVec3::new(0.2, 0.3, -1.0), 2.0),
        light(DVec3::new(-0.5, 0.1, -0.8), 0.7),
        light(DVec3::NEG_Z, 1.0),
    ];
    let env = [Environment::Lights(lights.clone())];
    let sums = relight(&rti, &env, &frame, &opts(Method::Lights)).unwrap();
    let each = relight(&rti, &env, &frame, &opts(Method::PerLight)).unwrap();
    assert!(
        max_rel(&each.linear, &sums.linear.iter().map(|v| *v as f64).collect::<Vec<_>>()) < 1e-5
    );
    let one = [Environment::Lights(vec![light(DVec3::new(0.2, 0.3, -1.0), 3.0)])];
    let srgb = |m| Options { encoding: Encoding::Srgb, ..opts(m) };
    let a = relight(&rti, &one, &frame, &srgb(Method::Lights)).unwrap();
    let b = relight(&rti, &one, &frame, &srgb(Method::PerLight)).unwrap();
    // Within the per-light kernel's decode (a cubic per octave, 2e-4 at worst).
    let worst = max_rel(&a.linear, &b.linear.iter().map(|v| *v as f64).collect::<Vec<_>>());
    assert!(worst < vitrine::relight::per_light::MAX_DECODE_ERROR && worst > 0.0, "{worst}");
    // And the point-light EXR's units: one light of E_c straight on is the point light.
    let straight = [Environment::Lights(vec![light(DVec3::NEG_Z, 1.0)])];
    let env_lit = relight(&rti, &straight, &frame, &opts(Method::Lights)).unwrap();
    let pl = vitrine::rti::eval::PointLight::new(&rti, Vec3::Z, vitrine::rti::eval::Decode::Exact);
    let point = pl.image_linear(Encoding::Linear);
    assert!(max_rel(&env_lit.linear, &point.iter().map(|v| *v as f64).collect::<Vec<_>>()) < 1e-5);
}

/// Edge cases: grazing and just-behind lights, a light in the plane, min-angle 0° and 180°,
/// one light, coefficient bytes at 0 and 255: every output finite.
#[test]
fn edge_cases_give_finite_images() {
    let frame = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
    let graze = 89.9f64.to_radians();
    let behind = 90.1f64.to_radians();
    let toward = |a: f64| DVec3::new(a.sin(), 0.0, -a.cos());
    let lights = vec![
        light(toward(graze), 5.0),
        light(toward(behind), 5.0),
        light(DVec3::X, 1.0),
        light(DVec3::NEG_Z, 1.0),
    ];
    for bytes in [0u8, 255] {
        for rti in [random_ptm(3, 3, PtmFormat::Lrgb, 1), random_hsh(3, 3, 9, 1)] {
            let rti = match rti {
                Rti::Ptm(mut p) => {
                    p.coeffs.fill(bytes);
                    p.rgb.fill(bytes);
                    Rti::Ptm(p)
                }
                Rti::Hsh(mut h) => {
                    h.data.fill(bytes);
                    Rti::Hsh(h)
                }
                Rti::Web(mut w) => {
                    w.data.fill(bytes);
                    Rti::Web(w)
                }
            };
            for min_angle in [0.0, PI] {
                for method in [Method::Lights, Method::PerLight] {
                    for encoding in [Encoding::Linear, Encoding::Srgb] {
                        let o = Options { min_angle_rad: min_angle, encoding, ..opts(method) };
                        for env in [lights.clone(), vec![light(toward(graze), 1.0)]] {
                            let r = relight(&rti, &[Environment::Lights(env)], &frame, &o).unwrap();
                            // Both paths clamp each sum (or light) at zero before the
                            // decode: nothing negative or non-finite comes out.
                            let bad = r.linear.iter().find(|v| !(v.is_finite() && **v >= 0.0));
                            assert!(bad.is_none(), "{method:?} {encoding:?}: {bad:?}");
                            let png = r.display(
                                vitrine::relight::Exposure::Auto { ev: 0.0 },
                                1.0,
                                vitrine::color::adapt::Adaptation::Full,
                            );
                            assert_eq!(png.len(), 9 * 4);
                        }
                    }
                }
            }
        }
    }
    // Merging at 180° leaves one light carrying all the power.
    let merged = vitrine::sampling::merge::merge_min_angle(lights.clone(), PI);
    assert_eq!(merged.len(), 1);
    // A light at the artwork's centre in a scene is skipped, not divided by zero.
    let scene = common::scene_with(vec![common::spot([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 1000.0)]);
    let (map, stats) =
        vitrine::envmap::rasterise(&scene, &vitrine::envmap::RasterOptions::default());
    assert!(map.texels().iter().all(|t| t.is_finite()));
    assert_eq!(stats.skipped.len(), 1);
}

/// The light grid: with a spot near the artwork the default grid is 3×3, and each corner
/// pixel of the relit image is what a single-point relight at that corner gives.
#[test]
fn light_across_the_artwork_follows_the_grid() {
    let scene = common::scene_with(vec![common::spot([0.3, 0.6, 0.9], [0.0, 0.0, 0.0], 3000.0)]);
    assert_eq!(vitrine::relight::pipeline::default_grid(&scene), 3);
    let far = common::scene_with(vec![common::spot([0.3, 0.6, 30.0], [0.0, 0.0, 0.0], 3000.0)]);
    assert_eq!(vitrine::relight::pipeline::default_grid(&far), 1);
    let rti = positive_ptm(9, 7, 5);
    let frame = ArtworkFrame::of(&scene.artwork);
    let raster = vitrine::envmap::RasterOptions { height: 64, ..Default::default() };
    let envs = vitrine::relight::pipeline::environments(&scene, 3, &raster);
    let grid = relight(&rti, &envs, &frame, &opts(Method::Moments)).unwrap();
    // Each pixel is the bilinear blend of the nodes' own single-point images (exact for a
    // linear file, the pixel being linear in the sums), computed here node by node.
    let Rti::Ptm(p) = &rti else { panic!() };
    let (w, h) = (p.width, p.height);
    let singles: Vec<Vec<f32>> = (0..9)
        .map(|n| relight(&rti, &envs[n..n + 1], &frame, &opts(Method::Moments)).unwrap().linear)
        .collect();
    let mut worst = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let gx = (x as f64 + 0.5) / w as f64 * 2.0;
            let gy = (y as f64 + 0.5) / h as f64 * 2.0;
            let (c0, r0) = ((gx.floor() as usize).min(1), (gy.floor() as usize).min(1));
            let (fx, fy) = (gx - c0 as f64, gy - r0 as f64);
            for ch in 0..3 {
                let at = |r: usize, c: usize| singles[r * 3 + c][(y * w + x) * 3 + ch] as f64;
                let expect = (1.0 - fy) * ((1.0 - fx) * at(r0, c0) + fx * at(r0, c0 + 1))
                    + fy * ((1.0 - fx) * at(r0 + 1, c0) + fx * at(r0 + 1, c0 + 1));
                let got = grid.linear[(y * w + x) * 3 + ch] as f64;
                worst = worst.max((got - expect).abs() / expect.abs().max(1e-3));
            }
        }
    }
    assert!(worst < 1e-4, "{worst}");
    // The spot 0.9 m away: the grid shows a falloff across the artwork that the centre's
    // single point cannot (here the bottom-left corner lies in the beam, the top-right
    // beyond its field).
    let lum = |img: &[f32], x: usize, y: usize| img[(y * w + x) * 3..][..3].iter().sum::<f32>();
    let centre = &singles[4];
    let q = |x: usize, y: usize| lum(&grid.linear, x, y) / lum(centre, x, y);
    assert!(q(0, h - 1) / q(w - 1, 0) > 1.5, "{} vs {}", q(0, h - 1), q(w - 1, 0));
}

#[test]
fn relight_command_from_maps_lights_and_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let art = common::scenes_dir().join("artworks/gilded-icon.ptm");
    let art = art.to_str().unwrap();
    let scene = common::scenes_dir().join("a-small-gallery.scene.json");
    let scene = scene.to_str().unwrap();
    let png = dir.path().join("a.png");
    let exr = dir.path().join("a.exr");
    let (code, _, err) = run_vitrine(&[
        "relight",
        art,
        "--scene",
        scene,
        "--preset",
        "accent",
        "--map-height",
        "64",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("per-light") && err.contains("3x3") && err.contains("chosen"), "{err}");
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (402, 395));
    let (code, _, err) = run_vitrine(&[
        "relight",
        art,
        "--scene",
        scene,
        "--env-grid",
        "1",
        "--map-height",
        "64",
        "--method",
        "lights",
        "-o",
        exr.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (w, h, px) = vitrine::imageio::read_exr(&exr).unwrap();
    assert_eq!((w, h), (402, 395));
    assert!(px.iter().all(|v| v.is_finite()));
    // Sample, then relight from the light list.
    let lights = dir.path().join("l.json");
    let (code, _, err) =
        run_vitrine(&["sample", scene, "--map-height", "64", "-o", lights.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run_vitrine(&[
        "relight",
        art,
        "--lights",
        lights.to_str().unwrap(),
        "--normal",
        "0,0,1",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    // Refusals: one line each, non-zero.
    for (args, needle) in [
        (vec!["--env", "x.exr", "--scene", scene], "exactly one"),
        (
            vec!["--lights", lights.to_str().unwrap(), "--method", "moments"],
            "needs an environment map",
        ),
        (vec!["--scene", scene, "--method", "hsh-sh"], "HSH"),
        (vec!["--lights", lights.to_str().unwrap(), "--env-grid", "3"], "--env-grid"),
        (vec!["--scene", scene, "--exposure-lux=-5"], "exposure"),
    ] {
        let mut all = vec!["relight", art, "-o", png.to_str().unwrap()];
        all.extend(args);
        let (code, _, err) = run_vitrine(&all);
        assert_ne!(code, 0);
        assert!(err.contains(needle) && err.lines().count() == 1, "{needle}: {err}");
    }
}

/// Every build of the display kernel this CPU runs (AVX-512 with integer sums and cubic
/// tone pieces, AVX2 with integer sums and table gathers, portable floats and tables)
/// against the display tables applied to an f64 sum per pixel: within one level
/// everywhere and exact for nearly all channels, at widths around the SIMD steps, for both
/// encodings, under a dim, a mid and an overexposed setting, with coloured light.
#[test]
fn every_kernel_build_agrees_with_the_tables() {
    use vitrine::relight::fast::{Build, LrgbKernel, LrgbPlanes};
    use vitrine::relight::weights::Weights;
    let frame = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
    let map =
        LatLong::from_fn(64, 32, |d| DVec3::new(1.0 + d.y.max(0.0) * 3.0, 1.2, 0.8 + d.x.abs()));
    let sums = vitrine::relight::sums::Sums::ptm_moments(&map, &frame, 1.0);
    let builds = Build::available();
    eprintln!("builds here: {builds:?}");
    let mut tallies = std::collections::BTreeMap::new();
    for (w, h) in [(1, 2), (15, 3), (16, 2), (17, 3), (33, 2), (100, 3)] {
        let rti = random_ptm(w, h, PtmFormat::Lrgb, 7 + w as u64);
        let Rti::Ptm(p) = &rti else { unreachable!() };
        let planes = LrgbPlanes::new(&rti).unwrap();
        for encoding in [Encoding::Linear, Encoding::Srgb] {
            let wt = Weights::new(&rti, &sums, encoding);
            for gain in [0.05, 0.7, 20.0] {
                let exposure = gain / sums.illuminance_ratio();
                let luts = wt.display_luts(exposure);
                let k = LrgbKernel::new(&wt, &luts).unwrap();
                // The truth: the f64 sum, through the same tables.
                let truth: Vec<u8> = (0..w * h)
                    .flat_map(|i| {
                        let a = &p.coeffs[i * 6..i * 6 + 6];
                        let rgb = &p.rgb[i * 3..i * 3 + 3];
                        let mut px = [0u8, 0, 0, 255];
                        for c in 0..3 {
                            let t: f64 = wt.c0[c] as f64
                                + (0..6).map(|j| a[j] as f64 * wt.w[c][j] as f64).sum::<f64>();
                            px[c] = luts[c].get((t * rgb[c] as f64 / 255.0) as f32);
                        }
                        px
                    })
                    .collect();
                for build in &builds {
                    let mut out = vec![7u8; w * h * 4];
                    planes.display_with(*build, &k, &mut out);
                    let diff: Vec<i32> = out
                        .iter()
                        .zip(&truth)
                        .map(|(a, b)| (*a as i32 - *b as i32).abs())
                        .collect();
                    let worst = diff.iter().max().copied().unwrap_or(0);
                    let off = diff.iter().filter(|d| **d > 0).count();
                    assert!(worst <= 1, "{build:?} {w}x{h} {encoding:?} ×{gain}: {worst} levels");
                    assert!(out.chunks(4).all(|px| px[3] == 255), "{build:?}: alpha");
                    let tally = tallies.entry(format!("{build:?}")).or_insert((0, 0));
                    tally.0 += off;
                    tally.1 += w * h * 3;
                }
            }
        }
    }
    // Off by one: the tables' own rounding, plus for AVX-512 the cubic pieces (a quarter
    // level at worst: measured 5 % of channels on this set, the others under 0.1 %).
    for (build, (off, total)) in tallies {
        let share = off as f64 / total as f64;
        eprintln!("{build}: {off} of {total} channels off by one ({:.2} %)", 100.0 * share);
        let bound = if build == "Avx512" { 0.08 } else { 0.01 };
        assert!(share <= bound, "{build}: {:.2} % off by one", 100.0 * share);
    }
}

/// Extreme weights through every build: all zero (black), enormous (white where the
/// polynomial is positive, black where negative), and negative everywhere — no build
/// writes anything but the table's ends, and none leaves a pixel unwritten.
#[test]
fn kernel_builds_hold_on_extreme_weights() {
    use vitrine::relight::fast::{Build, LrgbKernel, LrgbPlanes};
    use vitrine::relight::weights::Weights;
    let rti = random_ptm(37, 5, PtmFormat::Lrgb, 11);
    let planes = LrgbPlanes::new(&rti).unwrap();
    let frame = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
    let map = LatLong::from_fn(32, 16, |_| DVec3::ONE);
    let sums = vitrine::relight::sums::Sums::ptm_moments(&map, &frame, 1.0);
    let base = Weights::new(&rti, &sums, Encoding::Linear);
    for (name, f, expect) in
        [("zero", 0.0f32, Some(0u8)), ("huge", 1e30, None), ("negative", -1e6, None)]
    {
        let mut wt = base.clone();
        for c in 0..3 {
            for v in wt.w[c].iter_mut() {
                *v = if name == "negative" { -v.abs() * 1e6 } else { *v * f };
            }
            wt.c0[c] = if name == "negative" { -1e6 } else { wt.c0[c] * f };
        }
        let k = LrgbKernel::new(&wt, &wt.display_luts(1.0)).unwrap();
        for build in Build::available() {
            let mut out = vec![7u8; 37 * 5 * 4];
            planes.display_with(build, &k, &mut out);
            for px in out.chunks(4) {
                for c in 0..3 {
                    match expect {
                        Some(e) => assert_eq!(px[c], e, "{name} {build:?}"),
                        None => assert!(px[c] == 0 || px[c] == 255, "{name} {build:?}: {px:?}"),
                    }
                }
                if name == "negative" {
                    assert_eq!(&px[..3], &[0, 0, 0], "{build:?}");
                }
                assert_eq!(px[3], 255);
            }
        }
    }
}

/// The fused display kernel (LRGB fast path, SIMD where the CPU has it) against the
/// general path (linear image, then exposure, tone curve and sRGB), odd widths included.
#[test]
fn display_kernel_matches_the_general_path() {
    use vitrine::relight::display::{display_from_linear, display_image};
    use vitrine::relight::grid::{linear_image, SumGrid};
    use vitrine::relight::weights::Weights;
    let frame = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
    let map =
        LatLong::from_fn(64, 32, |d| DVec3::new(1.0 + d.y.max(0.0) * 3.0, 1.2, 0.8 + d.x.abs()));
    for (w, h) in [(13, 5), (1, 3), (2, 2), (64, 3)] {
        let rti = random_ptm(w, h, PtmFormat::Lrgb, w as u64);
        for encoding in [Encoding::Linear, Encoding::Srgb] {
            let sums = vitrine::relight::sums::Sums::ptm_moments(&map, &frame, 1.0);
            let wt = Weights::new(&rti, &sums, encoding);
            let exposure = 0.7 / sums.illuminance_ratio();
            let fast = display_image(&rti, &wt, exposure);
            let slow = display_from_linear(
                &linear_image(&rti, &SumGrid::single(sums.clone()), encoding),
                exposure,
            );
            let worst =
                fast.iter().zip(&slow).map(|(a, b)| (*a as i32 - *b as i32).abs()).max().unwrap();
            assert!(worst <= 2, "{w}x{h} {encoding:?}: {worst} levels");
            assert!(fast.chunks(4).all(|p| p[3] == 255));
        }
    }
}
