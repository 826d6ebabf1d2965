//! Environment maps: the direction ↔ texel mapping's failure modes, cube maps, HDR I/O,
//! rasterised scenes against the direct lux computation, spherical harmonics.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use std::f64::consts::{PI, TAU};

use common::{fixture, run_vitrine, scene_with, shared_data};
use glam::{DMat3, DVec3, Vec3};
use vitrine::bench::bundled_presets;
use vitrine::envmap::cube::{face_of, CubeMap};
use vitrine::envmap::latlong::{direction, uv_of};
use vitrine::envmap::raster::{rasterise, RasterOptions, DEFAULT_HEIGHT};
use vitrine::envmap::{luminance, read_map, sh, write_map, LatLong, MapMeta};
use vitrine::scene::document::*;
use vitrine::scene::lux::illuminance;
use vitrine::scene::photometry::polygon_irradiance;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn rel3(a: DVec3, b: DVec3) -> f64 {
    (a - b).abs().max_element() / b.abs().max_element().max(1e-300)
}

// ---------------------------------------------------------------- mapping failure modes

/// Half-texel shift: a ramp map read at texel centres returns each texel's own value, and
/// halfway between two centres their mean. A half-texel error in either direction of the
/// mapping moves these by ½.
#[test]
fn ramp_reads_back_exactly_at_texel_centres() {
    let (w, h) = (16, 8);
    let mut map = LatLong::new(w, h);
    for j in 0..h {
        for i in 0..w {
            map.set(i, j, Vec3::new(i as f32, j as f32, 0.0));
        }
    }
    for j in 0..h {
        for i in 0..w {
            let d = map.texel_direction(i, j);
            assert_eq!(map.texel_of(d), (i, j));
            let (u, v) = uv_of(d);
            assert!((u - (i as f64 + 0.5) / w as f64).abs() < 1e-12);
            assert!((v - (j as f64 + 0.5) / h as f64).abs() < 1e-12);
            let s = map.sample(d);
            assert!((s.x - i as f64).abs() < 1e-9 && (s.y - j as f64).abs() < 1e-9, "{i},{j}: {s}");
        }
    }
    // Halfway between column centres 3 and 4, and between row centres 2 and 3.
    let s = map.sample(direction(4.0 / w as f64, 3.0 / h as f64));
    assert!((s.x - 3.5).abs() < 1e-9 && (s.y - 2.5).abs() < 1e-9, "{s}");
}

/// The φ seam: u just below 1 is the last column, just above 0 the first; a lookup on the
/// seam averages the two; a splat on it conserves energy and splits evenly.
#[test]
fn phi_seam_wraps() {
    let (w, h) = (32, 16);
    let mut map = LatLong::new(w, h);
    for j in 0..h {
        map.set(0, j, Vec3::splat(2.0));
        map.set(w - 1, j, Vec3::splat(4.0));
    }
    let v = 0.5 + 0.5 / h as f64;
    assert_eq!(map.texel_of(direction(1.0 - 1e-9, v)).0, w - 1);
    assert_eq!(map.texel_of(direction(1e-9, v)).0, 0);
    assert_eq!(map.texel_of(direction(1.0, v)).0, 0, "φ = 2π is φ = 0");
    let s = map.sample(direction(0.0, v));
    assert!((s.x - 3.0).abs() < 1e-6, "seam lookup {s}");
    let mut splat = LatLong::new(w, h);
    let shares = splat.splat(direction(0.0, v), DVec3::ONE);
    assert!(rel3(splat.integral(), DVec3::ONE) < 1e-6);
    let cols: Vec<usize> = shares.iter().filter(|s| s.1.x > 0.0).map(|s| s.0 % w).collect();
    assert!(cols.iter().all(|c| *c == 0 || *c == w - 1), "{cols:?}");
    let left: f64 = shares.iter().filter(|s| s.0 % w == w - 1).map(|s| s.1.x).sum();
    assert!((left - 0.5).abs() < 1e-9, "{left}");
}

/// Both poles: directions ±Y fall in the first and last rows, with finite coordinates; a
/// splat there keeps its energy, and the polar row's illuminance is the exact cap integral
/// `π sin²(π/H)`.
#[test]
fn both_poles() {
    let (w, h) = (64, 32);
    for (pole, row) in [(DVec3::Y, 0), (DVec3::NEG_Y, h - 1)] {
        let map = LatLong::new(w, h);
        let (u, v) = uv_of(pole);
        assert!(u.is_finite() && v.is_finite());
        assert_eq!(map.texel_of(pole).1, row);
        let mut splat = LatLong::new(w, h);
        let shares = splat.splat(pole, DVec3::new(1.0, 2.0, 3.0));
        assert!(
            shares.iter().filter(|s| s.1 != DVec3::ZERO).all(|s| s.0 / w == row),
            "splat left the polar row"
        );
        assert!(rel3(splat.integral(), DVec3::new(1.0, 2.0, 3.0)) < 1e-6);
        assert!(splat.texels().iter().all(|t| t.is_finite()));
        let mut cap = LatLong::new(w, h);
        for i in 0..w {
            cap.set(i, row, Vec3::ONE);
        }
        let e = cap.illuminance(pole).x;
        let exact = PI * (PI / h as f64).sin().powi(2);
        assert!(rel(e, exact) < 1e-9, "{e} vs {exact}");
        assert!(rel(cap.integral().x, TAU * (1.0 - (PI / h as f64).cos())) < 1e-6);
    }
}

/// Cube-face edges and corners: directions exactly on them land in a valid texel whose
/// direction is within a texel of them; every size's solid angles sum to 4π.
#[test]
fn cube_edges_and_corners() {
    for size in [1, 2, 7, 64] {
        let cube = CubeMap::new(size);
        let total: f64 = (0..size)
            .flat_map(|j| (0..size).map(move |i| (i, j)))
            .map(|(i, j)| cube.texel_solid_angle(i, j))
            .sum::<f64>()
            * 6.0;
        assert!(rel(total, 4.0 * PI) < 1e-12, "size {size}: {total}");
    }
    let cube = CubeMap::new(16);
    let texel_angle = 2.0 / 16.0; // on the face plane, at most this many radians
    for s in [-1.0, 1.0] {
        for t in [-1.0, 1.0] {
            for u in [-1.0, 0.0, 1.0] {
                for d in [DVec3::new(s, t, u), DVec3::new(u, s, t), DVec3::new(t, u, s)] {
                    let d = d.normalize();
                    let (face, fs, ft) = face_of(d);
                    assert!(face < 6 && (0.0..=1.0).contains(&fs) && (0.0..=1.0).contains(&ft));
                    let (f, i, j) = cube.texel_of(d);
                    assert!(i < 16 && j < 16 && f == face);
                    let back = cube.texel_direction(f, i, j);
                    assert!(back.dot(d).acos() < texel_angle, "{d} → face {f} ({i},{j})");
                }
            }
        }
    }
}

/// A single hot texel: its energy is `L ω` exactly, survives cube conversion, and its SH
/// projection is `Y(ω) L ω`.
#[test]
fn single_hot_texel() {
    let (w, h) = (64, 32);
    let mut map = LatLong::new(w, h);
    let (i, j) = (41, 9);
    map.set(i, j, Vec3::splat(1e6));
    let energy = 1e6 * map.texel_solid_angle(j);
    assert!(rel(map.integral().x, energy) < 1e-7);
    let cube = CubeMap::from_latlong(&map, 32);
    assert!(rel(cube.integral().x, energy) < 1e-6);
    let back = cube.to_latlong(w, h);
    assert!(rel(back.integral().x, energy) < 1e-6);
    // The energy stays near the texel.
    let d = map.texel_direction(i, j);
    let near: f64 = (0..h)
        .flat_map(|b| (0..w).map(move |a| (a, b)))
        .filter(|&(a, b)| back.texel_direction(a, b).dot(d) > (4.0 * PI / h as f64).cos())
        .map(|(a, b)| back.get(a, b).x as f64 * back.texel_solid_angle(b))
        .sum();
    assert!(near > 0.99 * energy, "{near} of {energy} stayed");
    let coeffs = sh::project(&map, 3);
    let mut y = [0.0; 9];
    sh::basis(3, d, &mut y);
    for (c, yk) in coeffs.iter().zip(y) {
        assert!((c.x - yk * energy).abs() < 1e-6 * energy);
    }
}

/// Cube-map conversion keeps a uniform map uniform and a smooth one within 1 %.
#[test]
fn cube_round_trip_of_smooth_maps() {
    let f = |d: DVec3| DVec3::splat(1.5 + d.x + 0.5 * d.y * d.y - 0.3 * d.z);
    let map = LatLong::from_fn(128, 64, f);
    let cube = CubeMap::from_latlong(&map, 32);
    for face in 0..6 {
        for (a, b) in [(0, 0), (5, 17), (31, 31), (16, 0)] {
            let d = cube.texel_direction(face, a, b);
            assert!(rel(cube.get(face, a, b).x as f64, f(d).x) < 0.01, "face {face} ({a},{b})");
        }
    }
    let uniform = CubeMap::from_latlong(&LatLong::from_fn(64, 32, |_| DVec3::ONE), 8);
    assert!(uniform.texels().iter().all(|t| (t.x - 1.0).abs() < 1e-5));
    let back = cube.to_latlong(128, 64);
    assert!(rel3(back.integral(), map.integral()) < 1e-6);
}

// ---------------------------------------------------------------- files

#[test]
fn exr_and_hdr_round_trip_with_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let mut map =
        LatLong::from_fn(64, 32, |d| DVec3::new(1e-3 + d.y.max(0.0) * 7e4, 2.0 + d.x, 0.5));
    map.meta =
        MapMeta { artwork_normal: Some(DVec3::new(0.0, 0.6, 0.8)), capture_width_rad: Some(0.05) };
    let exr = dir.path().join("m.exr");
    write_map(&exr, &map).unwrap();
    let back = read_map(&exr).unwrap();
    assert_eq!(back.texels(), map.texels(), "EXR is lossless f32");
    assert!((back.meta.artwork_normal.unwrap() - DVec3::new(0.0, 0.6, 0.8)).length() < 1e-6);
    assert!((back.meta.capture_width_rad.unwrap() - 0.05).abs() < 1e-7);
    let hdr = dir.path().join("m.hdr");
    write_map(&hdr, &map).unwrap();
    let back = read_map(&hdr).unwrap();
    for (a, b) in back.texels().iter().zip(map.texels()) {
        assert!((*a - *b).abs().max_element() <= b.max_element() / 255.0, "{a} vs {b}");
    }
    assert_eq!(back.meta.artwork_normal, map.meta.artwork_normal);
    assert!((back.meta.capture_width_rad.unwrap() - 0.05).abs() < 1e-12);
    assert!(rel3(back.integral(), map.integral()) < 2e-3);
}

#[test]
fn bad_maps_are_one_line_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    // Not twice as wide as high.
    let square = dir.path().join("square.exr");
    write_map(&square, &LatLong::new(16, 16)).unwrap();
    let e = read_map(&square).unwrap_err().to_string();
    assert!(e.contains("square.exr") && e.contains("twice its height"), "{e}");
    // A NaN texel.
    let mut nan = LatLong::new(16, 8);
    nan.set(3, 5, Vec3::new(f32::NAN, 0.0, 0.0));
    let p = dir.path().join("nan.exr");
    write_map(&p, &nan).unwrap();
    let e = read_map(&p).unwrap_err().to_string();
    assert!(e.contains("nan.exr") && e.contains("(3, 5)"), "{e}");
    // A truncated .hdr.
    let hdr = dir.path().join("cut.hdr");
    write_map(&hdr, &LatLong::from_fn(64, 32, |_| DVec3::ONE)).unwrap();
    let bytes = std::fs::read(&hdr).unwrap();
    std::fs::write(&hdr, &bytes[..bytes.len() / 2]).unwrap();
    let e = read_map(&hdr).unwrap_err().to_string();
    assert!(e.contains("cut.hdr") && !e.contains('\n'), "{e}");
    // A huge header on a tiny file is refused before allocating.
    let huge = dir.path().join("huge.hdr");
    std::fs::write(&huge, b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 30000 +X 60000\n\x02\x02")
        .unwrap();
    let e = read_map(&huge).unwrap_err().to_string();
    assert!(e.contains("huge.hdr"), "{e}");
    let e = read_map(&dir.path().join("x.png")).unwrap_err().to_string();
    assert!(e.contains(".hdr") && e.contains(".exr"), "{e}");
}

#[test]
fn real_probes_read_as_lat_long_radiance() {
    let Some(dir) = shared_data("lighting/hdr/probulator") else { return };
    for name in ["uffizi", "grace", "pisa", "ennis", "wells"] {
        let map = read_map(&dir.join(format!("{name}.hdr"))).unwrap();
        assert_eq!((map.width(), map.height()), (256, 128), "{name}");
        let total = map.integral();
        assert!(total.min_element() > 0.0 && total.is_finite(), "{name}: {total}");
        // The zenith half is brighter than the nadir half in all five (top row at the zenith).
        let up = map.illuminance(DVec3::Y);
        let down = map.illuminance(DVec3::NEG_Y);
        assert!(luminance(up) > luminance(down), "{name}: up {up} down {down}");
        // Hemispheres add up to the cosine-weighted total.
        let both = map.illuminance(DVec3::X) + map.illuminance(DVec3::NEG_X);
        let abs_x: DVec3 = (0..map.height())
            .flat_map(|j| (0..map.width()).map(move |i| (i, j)))
            .map(|(i, j)| map.get(i, j).as_dvec3() * map.texel_moment(i, j).x.abs())
            .sum();
        assert!(rel3(both, abs_x) < 1e-9, "{name}");
    }
}

// ---------------------------------------------------------------- rasterised scenes

fn direct(height: usize) -> RasterOptions {
    RasterOptions { height, bounce: false, ..RasterOptions::default() }
}

/// Every bundled scene and preset: the map's illuminance on the artwork equals the direct
/// computation of `vitrine lux` within 0.5 % at the default size, and converges with size;
/// the map's `∫ L dω` equals the exact sum of its sources.
#[test]
fn rasterised_scenes_match_the_direct_lux_computation() {
    let mut worst = [0.0f64; 3];
    for (name, scene) in bundled_presets().unwrap() {
        let expect = illuminance(&scene, scene.artwork.center);
        let mut errors = Vec::new();
        for (k, height) in [64, 128, DEFAULT_HEIGHT].into_iter().enumerate() {
            let (map, stats) = rasterise(&scene, &direct(height));
            let got = luminance(map.illuminance(scene.artwork.normal));
            let err = rel(got, expect);
            errors.push(err);
            worst[k] = worst[k].max(err);
            assert!(
                rel3(map.integral(), stats.direct_integral_rgb) < 1e-5,
                "{name} at {height}: energy"
            );
        }
        assert!(
            errors[2] < 0.005,
            "{name}: {:.4} % at the default size ({expect} lx)",
            errors[2] * 100.0
        );
        assert!(errors[0] < 0.03 && errors[1] < 0.01, "{name}: {errors:?}");
        eprintln!(
            "{name}: {expect:.2} lx, errors {:?} %",
            errors.iter().map(|e| e * 100.0).collect::<Vec<_>>()
        );
    }
    // Converging: the worst error over all presets does not grow with the size.
    assert!(worst[2] <= worst[1] + 1e-4 && worst[1] <= worst[0] + 1e-4, "{worst:?}");
}

/// Work left out: texels behind the artwork plane stay black, fixtures off or dimmed to 0
/// are listed as skipped, and without reflectance no bounce runs.
#[test]
fn rasteriser_leaves_out_what_the_scene_does_not_need() {
    let spot = |id: &str, on: bool, dimming: f64, z: f64| FixtureFile {
        id: id.into(),
        on,
        dimming,
        ..common::spot([0.0, 1.5, z], [0.0, 0.0, 0.0], 5000.0)
    };
    let scene = scene_with(vec![
        spot("lit", true, 1.0, 2.0),
        spot("off", false, 1.0, 2.0),
        spot("zero", true, 0.0, 2.0),
        spot("behind", true, 1.0, -2.0),
    ]);
    let (map, stats) = rasterise(&scene, &RasterOptions::default());
    let reasons: Vec<(String, &str)> =
        stats.skipped.iter().map(|s| (s.id.clone(), s.reason)).collect();
    assert_eq!(
        reasons,
        vec![
            ("off".into(), "off"),
            ("zero".into(), "dimmed to 0"),
            ("behind".into(), "behind the artwork's plane")
        ]
    );
    assert_eq!(stats.areas, 1);
    assert_eq!(stats.bounce_patches, 0, "no room, no bounce");
    assert!(stats.texels_visited < map.width() * map.height() * 6 / 10);
    for j in 0..map.height() {
        for i in 0..map.width() {
            if map.texel_direction(i, j).z < -0.05 {
                assert_eq!(map.get(i, j), Vec3::ZERO, "texel ({i},{j}) behind the plane");
            }
        }
    }
    // The one lit spot: I/d² at normal incidence, to rounding.
    let e = 5000.0 / (1.5f64 * 1.5 + 4.0);
    let expect = illuminance(&scene, DVec3::ZERO);
    assert!(rel(luminance(map.integral()), e) < 1e-5, "{} vs {e}", luminance(map.integral()));
    assert!(rel(luminance(map.illuminance(DVec3::Z)), expect) < 0.005);
    // All off: black, and nothing rasterised.
    let dark = scene_with(vec![spot("off", false, 1.0, 2.0)]);
    let (map, stats) = rasterise(&dark, &RasterOptions::default());
    assert!(map.texels().iter().all(|t| *t == Vec3::ZERO));
    assert_eq!((stats.areas, stats.splats), (0, 0));
}

/// One bounce, against a closed form: a distant light of E⊥ on a floor of reflectance ρ
/// makes it a uniform Lambertian emitter of `ρ E cos / π`, whose illuminance at the artwork
/// is that times Lambert's polygon formula.
#[test]
fn bounce_off_a_floor_matches_lamberts_formula() {
    let mut doc = scene_with(vec![fixture(LightFile::Distant(DistantFile {
        direction: [0.0, -0.8, -0.6],
        illuminance_lux: 1000.0,
    }))])
    .document;
    let floor = SurfaceFile {
        name: "floor".into(),
        corner: [-4.0, -1.5, -0.01],
        edge_u: [0.0, 0.0, 6.0],
        edge_v: [8.0, 0.0, 0.0],
        reflectance: 0.5,
    };
    doc.room = Some(RoomFile::Surfaces(vec![floor]));
    let scene =
        vitrine::scene::Scene::from_document(&common::scenes_dir().join("t.scene.json"), doc)
            .unwrap();
    let (with, stats) = rasterise(&scene, &RasterOptions::default());
    let (without, _) = rasterise(&scene, &direct(DEFAULT_HEIGHT));
    assert!(stats.bounce_patches > 0);
    let bounce = luminance(with.illuminance(DVec3::Z)) - luminance(without.illuminance(DVec3::Z));
    let floor_poly = [
        DVec3::new(-4.0, -1.5, -0.01),
        DVec3::new(-4.0, -1.5, 5.99),
        DVec3::new(4.0, -1.5, 5.99),
        DVec3::new(4.0, -1.5, -0.01),
    ];
    let expect = 0.5 * 1000.0 * 0.8 / PI * polygon_irradiance(DVec3::ZERO, DVec3::Z, &floor_poly);
    assert!(rel(bounce, expect) < 0.01, "bounce {bounce} vs {expect}");
    // Reflectance 0: the bounce does not run.
    let mut dark = scene.clone();
    dark.room[0].reflectance = 0.0;
    assert_eq!(rasterise(&dark, &RasterOptions::default()).1.bounce_patches, 0);
}

/// A sun 10⁵ times the sky's ∫L dω, splatted into a sky map: energy kept to 1e-4 in the
/// f32 map and through an EXR file.
#[test]
fn sun_a_hundred_thousand_times_the_sky_keeps_its_energy() {
    let mut map = LatLong::from_fn(512, 256, |d| DVec3::splat(if d.y > 0.0 { 1.0 } else { 0.0 }));
    let sky = map.integral().x;
    let sun_dir = DVec3::new(0.3, 0.7, -0.5).normalize();
    map.splat(sun_dir, DVec3::splat(1e5 * sky));
    assert!(rel(map.integral().x, 1e5 * sky + sky) < 1e-4);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("sun.exr");
    write_map(&p, &map).unwrap();
    assert!(rel(read_map(&p).unwrap().integral().x, 1e5 * sky + sky) < 1e-4);
}

// ---------------------------------------------------------------- spherical harmonics

/// Order-3 projection of a real probe against an independent computation written here with
/// the Ramamoorthi–Hanrahan constants; rotation about +Y by 90° equals shifting the map by a
/// quarter of its width.
#[test]
fn sh_of_a_real_probe_and_its_rotation() {
    let Some(dir) = shared_data("lighting/hdr/probulator") else { return };
    let map = read_map(&dir.join("grace.hdr")).unwrap();
    let coeffs = sh::project(&map, 3);
    let mut mine = [DVec3::ZERO; 9];
    for j in 0..map.height() {
        for i in 0..map.width() {
            let d = map.texel_direction(i, j);
            let (x, y, z) = (d.x, d.y, d.z);
            let basis = [
                0.282095,
                0.488603 * y,
                0.488603 * z,
                0.488603 * x,
                1.092548 * x * y,
                1.092548 * y * z,
                0.315392 * (3.0 * z * z - 1.0),
                1.092548 * x * z,
                0.546274 * (x * x - y * y),
            ];
            for (m, b) in mine.iter_mut().zip(basis) {
                *m += map.get(i, j).as_dvec3() * (b * map.texel_solid_angle(j));
            }
        }
    }
    for (k, (a, b)) in coeffs.iter().zip(&mine).enumerate() {
        assert!((*a - *b).abs().max_element() < 1e-5 * mine[0].max_element(), "Y{k}: {a} vs {b}");
    }
    // Shift by W/4 columns: u → u + ¼, φ → φ + π/2, which is a rotation about +Y by −π/2
    // (ω's x = −sin θ sin φ): the new map at R ω is the old at ω.
    let (w, h) = (map.width(), map.height());
    let mut shifted = LatLong::new(w, h);
    for j in 0..h {
        for i in 0..w {
            shifted.set((i + w / 4) % w, j, map.get(i, j));
        }
    }
    let r = DMat3::from_rotation_y(-PI / 2.0);
    let d = map.texel_direction(3, 5);
    assert!((r * d - shifted.texel_direction((3 + w / 4) % w, 5)).length() < 1e-9);
    for order in [3, 4, 5] {
        let rotated = sh::rotate(&sh::project(&map, order), r);
        let direct = sh::project(&shifted, order);
        for (a, b) in rotated.iter().zip(&direct) {
            assert!(
                (*a - *b).abs().max_element() < 1e-6 * direct[0].max_element(),
                "order {order}: {a} vs {b}"
            );
        }
    }
    // Irradiance from order 3 against the map's own: Ramamoorthi & Hanrahan bound the
    // error of the order-3 clamped-cosine convolution by a few per cent of the largest
    // irradiance for real probes.
    let normals = [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z];
    let map_e: Vec<f64> = normals.iter().map(|n| luminance(map.illuminance(*n))).collect();
    let largest = map_e.iter().copied().fold(0.0, f64::max);
    for (n, e) in normals.iter().zip(&map_e) {
        let sh_e = luminance(sh::irradiance(&coeffs, *n));
        assert!((sh_e - e).abs() < 0.05 * largest, "{n}: {sh_e} vs {e} (largest {largest})");
    }
}

#[test]
fn sh_command_prints_the_coefficients() {
    let Some(dir) = shared_data("lighting/hdr/probulator") else { return };
    let probe = dir.join("uffizi.hdr");
    let (code, out, err) = run_vitrine(&["sh", probe.to_str().unwrap(), "--order", "4", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["order"], 4);
    let c = v["coefficients"].as_array().unwrap();
    assert_eq!(c.len(), 16);
    let expect = sh::project(&read_map(&probe).unwrap(), 4);
    for (a, b) in c.iter().zip(&expect) {
        assert!((a[0].as_f64().unwrap() - b.x).abs() < 1e-9 * expect[0].x);
    }
    let (code, _, err) = run_vitrine(&["sh", probe.to_str().unwrap(), "--order", "9"]);
    assert_ne!(code, 0);
    assert!(err.contains("order"), "{err}");
}

#[test]
fn envmap_command_writes_maps_and_refuses_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scenes_dir().join("c-skylit-room.scene.json");
    let out = dir.path().join("c.exr");
    let (code, _, err) = run_vitrine(&[
        "envmap",
        scene.to_str().unwrap(),
        "--preset",
        "sunny",
        "--map-height",
        "64",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("lx on the artwork plane"), "{err}");
    let map = read_map(&out).unwrap();
    assert_eq!((map.width(), map.height()), (128, 64));
    assert_eq!(map.meta.artwork_normal, Some(DVec3::Z));
    let (code, _, err) = run_vitrine(&[
        "envmap",
        scene.to_str().unwrap(),
        "-o",
        dir.path().join("c.png").to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("c.png") && err.contains(".exr"), "{err}");
    let (code, _, err) = run_vitrine(&[
        "envmap",
        scene.to_str().unwrap(),
        "--map-height",
        "0",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("height"), "{err}");
    let (code, _, err) = run_vitrine(&[
        "envmap",
        scene.to_str().unwrap(),
        "--preset",
        "nope",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("nope"), "{err}");
}

/// What a texel shows: inside a panel its luminance; inside a track light's aperture the
/// luminance `I / (π r² cos θ)` that yields its intensity toward the artwork.
#[test]
fn texels_show_the_luminance_of_panels_and_apertures() {
    let panel = fixture(LightFile::Area(AreaFile {
        shape: AreaShape::Rectangle { width_m: 1.0, height_m: 0.6 },
        center: [0.3, 0.4, 1.5],
        normal: [0.0, 0.0, -1.0],
        up: [0.0, 1.0, 0.0],
        emission: EmissionFile::LuminanceNits(1500.0),
        two_sided: false,
    }));
    let scene = scene_with(vec![panel]);
    let (map, _) = rasterise(&scene, &RasterOptions::default());
    let centre = DVec3::new(0.3, 0.4, 1.5).normalize();
    let (i, j) = map.texel_of(centre);
    let y = luminance(map.get(i, j).as_dvec3());
    assert!(rel(y, 1500.0) < 0.01, "panel texel {y} cd/m²");
    // A 20 cm aperture 0.8 m away, aimed 30° off the line to the artwork.
    let position = DVec3::new(0.0, 0.4, 0.7);
    let toward_art = -position.normalize();
    let aim = DMat3::from_axis_angle(DVec3::X, 30f64.to_radians()) * toward_art;
    let aim_point = position + aim;
    let mut spot = common::spot(position.to_array(), aim_point.to_array(), 8000.0);
    if let LightFile::Track(t) = &mut spot.light {
        t.aperture_diameter_m = 0.2;
    }
    let scene = scene_with(vec![spot]);
    let (map, stats) =
        rasterise(&scene, &RasterOptions { height: 512, ..RasterOptions::default() });
    assert_eq!(stats.areas, 1);
    let f = &scene.fixtures[0];
    let vitrine::scene::model::Light::Track { photometry, .. } = &f.light else { panic!() };
    let intensity = photometry.intensity_cd(30f64.to_radians(), 0.0);
    let expect = intensity / (PI * 0.01 * 30f64.to_radians().cos());
    let (i, j) = map.texel_of(position.normalize());
    let y = luminance(map.get(i, j).as_dvec3());
    assert!(rel(y, expect) < 0.02, "aperture texel {y} vs {expect} cd/m²");
    assert!(rel(luminance(map.integral()), intensity / position.length_squared()) < 1e-5);
}

/// The sun through a clear skylight from the artwork: one splat, and the map's
/// illuminance still equals the direct computation.
#[test]
fn sun_seen_through_an_opening_is_splatted_and_matches_lux() {
    let through = DVec3::new(0.4, 2.0, 1.5).normalize();
    let sky = |sun: DVec3| {
        scene_with(vec![fixture(LightFile::Skylight(SkylightFile {
            center: [0.4, 2.0, 1.5],
            normal: [0.0, -1.0, 0.0],
            up: [0.0, 0.0, 1.0],
            width_m: 1.2,
            height_m: 0.8,
            sky: SkyFile {
                model: SkyModel::CieClear,
                level: SkyLevel::ZenithNits(2000.0),
                sun: Some(SunFile {
                    direction: Some(sun.to_array()),
                    position: None,
                    normal_illuminance_lux: 80_000.0,
                }),
            },
            transmittance: 0.7,
            diffusing: false,
        }))])
    };
    for (sun, splats) in [(through, 1), (DVec3::new(-through.x, through.y, -through.z), 0)] {
        let scene = sky(sun);
        let (map, stats) = rasterise(&scene, &direct(DEFAULT_HEIGHT));
        assert_eq!(stats.splats, splats);
        let expect = illuminance(&scene, DVec3::ZERO);
        let got = luminance(map.illuminance(DVec3::Z));
        assert!(rel(got, expect) < 0.005, "{got} vs {expect}");
    }
}

#[test]
fn the_whole_sphere_changes_nothing_in_front() {
    // `whole_sphere` (the work left out, done for the report's timing) visits texels behind
    // the plane and keeps emitters there; what lies in front must not move.
    for (name, scene) in bundled_presets().unwrap() {
        let opts = RasterOptions { height: 32, bounce: false, ..RasterOptions::default() };
        let (front, stats) = rasterise(&scene, &opts);
        let (whole, whole_stats) = rasterise(&scene, &RasterOptions { whole_sphere: true, ..opts });
        assert!(whole_stats.texels_visited > stats.texels_visited, "{name}");
        let n = scene.artwork.normal;
        let margin = (1.5 * PI / 32.0).sin();
        let (mut worst, mut peak) = (0.0f64, 0.0f64);
        for j in 0..32 {
            for i in 0..64 {
                if n.dot(front.texel_direction(i, j)) > margin {
                    let (a, b) = (front.get(i, j).as_dvec3(), whole.get(i, j).as_dvec3());
                    worst = worst.max((a - b).abs().max_element());
                    peak = peak.max(a.max_element());
                }
            }
        }
        eprintln!("{name}: {:.2e}", worst / peak.max(1e-30));
        assert!(worst <= 1e-3 * peak, "{name}: {worst} of {peak}");
    }
}
