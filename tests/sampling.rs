//! Light sampling: energy kept exactly, illuminance on the artwork plane within 1 % at 256
//! lights, on the real probes and on every rasterised scene; the minimum-angle merge; a
//! sun 10⁵ times the sky.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;

use common::{run_vitrine, shared_data};
use glam::{DVec3, Vec3};
use rand::{Rng, SeedableRng};
use vitrine::bench::bundled_presets;
use vitrine::envmap::raster::{rasterise, RasterOptions};
use vitrine::envmap::{luminance, read_map, LatLong};
use vitrine::sampling::merge::{merge_min_angle, merge_pair};
use vitrine::sampling::{sample, DirLight, LightSet, Method};

const METHODS: [Method; 2] = [Method::MedianCut, Method::Sis];

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn lights_sum(set: &LightSet) -> DVec3 {
    set.lights.iter().map(|l| l.rgb).sum()
}

/// The contract on one map: rgb sums to ∫L dω to 1e-6, cosine-weighted sum within `tol`
/// of the map's illuminance on `n`, every light finite with a unit direction.
fn check_contract(
    name: &str,
    map: &LatLong,
    n: DVec3,
    count: usize,
    min_angle: f64,
    tol: f64,
) -> [f64; 2] {
    let mut errors = [0.0; 2];
    for (k, method) in METHODS.into_iter().enumerate() {
        let set = sample(map, method, count, min_angle, n);
        assert!(set.lights.len() <= count && !set.lights.is_empty(), "{name}");
        let total = map.integral();
        let sum = lights_sum(&set);
        for c in 0..3 {
            assert!(
                rel(sum[c], total[c]) < 1e-6,
                "{name} {method:?}: channel {c}: {} vs {}",
                sum[c],
                total[c]
            );
        }
        for l in &set.lights {
            assert!(l.rgb.is_finite() && l.rgb.min_element() >= 0.0, "{name}: {l:?}");
            assert!((l.direction.length() - 1.0).abs() < 1e-9, "{name}: {l:?}");
            assert!(l.solid_angle_sr > 0.0 && l.angular_width_deg > 0.0);
        }
        let e = luminance(set.lights_illuminance_rgb);
        let err = rel(e, set.map_illuminance_lux);
        assert!(
            err < tol,
            "{name} {method:?}: lights give {e}, the map {} ({:.3} %)",
            set.map_illuminance_lux,
            100.0 * err
        );
        errors[k] = err;
    }
    errors
}

#[test]
fn real_probes_keep_energy_and_illuminance() {
    let Some(dir) = shared_data("lighting/hdr/probulator") else { return };
    for name in ["uffizi", "grace", "pisa", "ennis", "wells"] {
        let map = read_map(&dir.join(format!("{name}.hdr"))).unwrap();
        let e = check_contract(name, &map, DVec3::NEG_Z, 256, 0.0, 0.01);
        eprintln!(
            "{name}: −Z illuminance error at 256 lights: median cut {:.3} %, SIS {:.3} %",
            e[0] * 100.0,
            e[1] * 100.0
        );
        // Merged at a 3° capture light, energy still exact (illuminance then looser).
        let merged = sample(&map, Method::MedianCut, 256, 3f64.to_radians(), DVec3::NEG_Z);
        assert!(rel(luminance(lights_sum(&merged)), luminance(map.integral())) < 1e-6);
        assert_min_angle(&merged.lights, 3f64.to_radians());
    }
}

#[test]
fn rasterised_scenes_keep_energy_and_illuminance() {
    for (name, scene) in bundled_presets().unwrap() {
        let (map, _) = rasterise(&scene, &RasterOptions::default());
        check_contract(&name, &map, scene.artwork.normal, 256, 0.0, 0.01);
    }
}

fn assert_min_angle(lights: &[DirLight], min: f64) {
    for (a, x) in lights.iter().enumerate() {
        for y in &lights[a + 1..] {
            let angle = x.direction.dot(y.direction).clamp(-1.0, 1.0).acos();
            assert!(angle >= min - 1e-12, "two lights {:.4}° apart", angle.to_degrees());
        }
    }
}

#[test]
fn merge_keeps_power_and_spaces_lights() {
    let light = |d: DVec3, y: f64| DirLight {
        direction: d.normalize(),
        rgb: DVec3::splat(y),
        solid_angle_sr: 0.01,
        angular_width_deg: 1.0,
    };
    // Power-weighted mean: 3:1 toward the brighter.
    let a = light(DVec3::new(0.0, 0.0, 1.0), 3.0);
    let b = light(DVec3::new(0.1, 0.0, 1.0), 1.0);
    let m = merge_pair(&a, &b);
    let expect = (a.direction * 3.0 + b.direction).normalize();
    assert!((m.direction - expect).length() < 1e-12);
    assert_eq!(m.rgb, DVec3::splat(4.0));
    assert!((m.solid_angle_sr - 0.02).abs() < 1e-15);
    assert!(m.angular_width_deg > b.direction.dot(m.direction).acos().to_degrees());
    // A seeded cloud of 500 lights at 10°: no pair closer, power kept.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let cloud: Vec<DirLight> = (0..500)
        .map(|_| {
            let d = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            light(d.try_normalize().unwrap_or(DVec3::Y), rng.random_range(0.0..5.0))
        })
        .collect();
    let before: DVec3 = cloud.iter().map(|l| l.rgb).sum();
    let merged = merge_min_angle(cloud, 10f64.to_radians());
    let after: DVec3 = merged.iter().map(|l| l.rgb).sum();
    assert!(rel(after.x, before.x) < 1e-12);
    assert_min_angle(&merged, 10f64.to_radians());
    assert!(merged.len() < 500 && merged.len() > 20, "{}", merged.len());
}

/// A sun 10⁵ times the sky: energy kept to 1e-4, lights finite and bounded, one light at
/// the sun carrying at least its energy.
#[test]
fn sun_a_hundred_thousand_times_the_sky_gives_bounded_lights() {
    let mut map = LatLong::from_fn(512, 256, |d| DVec3::splat(if d.y > 0.0 { 1.0 } else { 0.0 }));
    let sky = map.integral().x;
    let sun = DVec3::new(0.3, 0.7, -0.5).normalize();
    map.splat(sun, DVec3::splat(1e5 * sky));
    let total = map.integral().x;
    assert!(rel(total, 1e5 * sky + sky) < 1e-4);
    for method in METHODS {
        for count in [16, 256] {
            let set = sample(&map, method, count, 2f64.to_radians(), DVec3::NEG_Z);
            let sum = lights_sum(&set).x;
            assert!(rel(sum, total) < 1e-6, "{method:?} {count}");
            for l in &set.lights {
                assert!(
                    l.rgb.is_finite() && l.rgb.x <= total * (1.0 + 1e-9) && l.direction.is_finite()
                );
            }
            let brightest = set.lights.iter().max_by(|a, b| a.rgb.x.total_cmp(&b.rgb.x)).unwrap();
            assert!(brightest.rgb.x >= 1e5 * sky * (1.0 - 1e-6), "{method:?} {count}");
            assert!(brightest.direction.dot(sun).acos() < 2f64.to_radians(), "{method:?} {count}");
        }
    }
}

#[test]
fn single_hot_texel_is_one_light_at_its_centroid() {
    let mut map = LatLong::new(64, 32);
    map.set(13, 7, Vec3::new(10.0, 20.0, 30.0));
    let energy = map.integral();
    for method in METHODS {
        let set = sample(&map, method, 8, 0.0, DVec3::NEG_Z);
        assert_eq!(set.lights.len(), 1, "{method:?}");
        let l = &set.lights[0];
        assert!((l.rgb - energy).length() < 1e-9 * energy.length());
        let centroid = map.texel_moment(13, 7).normalize();
        assert!((l.direction - centroid).length() < 1e-12, "{method:?}");
    }
}

/// A uniform map: median cut splits it into regions of equal energy.
#[test]
fn median_cut_of_a_uniform_map_gives_equal_lights() {
    let map = LatLong::from_fn(512, 256, |_| DVec3::ONE);
    let set = sample(&map, Method::MedianCut, 64, 0.0, DVec3::NEG_Z);
    assert_eq!(set.lights.len(), 64);
    let (lo, hi) = set
        .lights
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), l| (lo.min(l.rgb.x), hi.max(l.rgb.x)));
    assert!(hi / lo < 1.05, "energies {lo}..{hi}");
    assert!(rel(set.map_illuminance_lux, std::f64::consts::PI) < 1e-9);
}

/// Seeded sweep over random maps with hot spots: the sums hold for every count.
#[test]
fn random_maps_keep_their_energy() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for round in 0..20 {
        let (w, h) = (2 * rng.random_range(2..40), 0);
        let h = if h == 0 { w / 2 } else { h };
        let mut map = LatLong::new(w, h);
        for t in map.texels_mut() {
            if rng.random_bool(0.7) {
                *t = Vec3::new(
                    rng.random_range(0.0..1.0),
                    rng.random_range(0.0..1.0),
                    rng.random_range(0.0..1.0),
                );
            }
        }
        let hot = rng.random_range(0..w * h);
        map.texels_mut()[hot] *= 1e5;
        let count = rng.random_range(1..300);
        for method in METHODS {
            let set = sample(&map, method, count, rng.random_range(0.0..0.3), DVec3::Y);
            let sum = lights_sum(&set);
            assert!(
                (sum - map.integral()).abs().max_element() <= 1e-9 * map.integral().max_element(),
                "round {round} {method:?} {w}x{h} count {count}: {sum} vs {}",
                map.integral()
            );
        }
    }
}

#[test]
fn sample_command_writes_lights_and_a_plot() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scenes_dir().join("a-small-gallery.scene.json");
    let json = dir.path().join("lights.json");
    let png = dir.path().join("lights.png");
    let (code, _, err) = run_vitrine(&[
        "sample",
        scene.to_str().unwrap(),
        "--count",
        "128",
        "--sampler",
        "sis",
        "--map-height",
        "128",
        "-o",
        json.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let set: LightSet = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    // The scene's capture light is 3° wide: the default merge.
    assert!((set.min_angle_deg - 3.0).abs() < 1e-9);
    assert_min_angle(&set.lights, 3f64.to_radians());
    assert_eq!(set.normal, DVec3::Z);
    assert!(set.map_illuminance_lux > 30.0);
    let plot = image::open(&png).unwrap();
    assert_eq!((plot.width(), plot.height()), (1024, 512));
    // Bad arguments.
    for (args, needle) in [
        (vec!["--count", "0"], "count"),
        (vec!["--min-angle", "-1"], "min-angle"),
        (vec!["--normal", "0,0,0"], "normal"),
    ] {
        let mut all = vec!["sample", scene.to_str().unwrap(), "-o", json.to_str().unwrap()];
        all.extend(args);
        let (code, _, err) = run_vitrine(&all);
        assert_ne!(code, 0);
        assert!(err.contains(needle) && err.lines().count() == 1, "{err}");
    }
    let (code, _, err) = run_vitrine(&["sample", "nowhere.exr", "-o", json.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("nowhere.exr"), "{err}");
}
