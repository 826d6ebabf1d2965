//! Daylight through openings of any size: CIE overcast and clear skies through square roof
//! openings 2 m to 20 km wide, 1 m above upward-facing and vertical artworks, against a
//! quadrature over the solid angle written here — in polar coordinates about the foot of
//! the perpendicular, `ρ = h tan ψ`, so `dω = sin ψ dψ dα` and nothing is lost where the
//! opening is nearest — both by `vitrine lux` and by the rasterised map's illuminance; and
//! the sun's disc just inside, on and just outside an opening's edge.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;
use std::path::PathBuf;

use glam::DVec3;
use vitrine::envmap::{luminance, rasterise, RasterOptions};
use vitrine::quadrature::gauss_legendre;
use vitrine::scene::document::*;
use vitrine::scene::lux::illuminance;
use vitrine::scene::Scene;

/// Height of the opening above the artwork, metres.
const H: f64 = 1.0;
/// Zenith luminance, cd/m².
const LZ: f64 = 4000.0;
const TAU_GLAZING: f64 = 0.8;

#[derive(Clone, Copy)]
enum Sky {
    Overcast,
    /// Clear sky with the sun toward this direction, of this normal illuminance (lux).
    Clear(DVec3, f64),
}

/// The sky's luminance relative to the zenith, written out from CIE S 003 (overcast) and
/// CIE 110 / Kittler (clear), independently of the library's.
fn relative(sky: Sky, w: DVec3) -> f64 {
    if w.y <= 0.0 {
        return 0.0;
    }
    match sky {
        Sky::Overcast => (1.0 + 2.0 * w.y) / 3.0,
        Sky::Clear(sun, _) => {
            let f = |chi: f64| 0.91 + 10.0 * (-3.0 * chi).exp() + 0.45 * chi.cos() * chi.cos();
            let phi = |cos_z: f64| 1.0 - (-0.32 / cos_z).exp();
            let chi = w.dot(sun).clamp(-1.0, 1.0).acos();
            let zs = sun.y.acos();
            f(chi) * phi(w.y) / (f(zs) * phi(1.0))
        }
    }
}

/// `τ ∫ L(ω) max(0, n·ω) dω` over a square opening of side `a`, `H` above the point, in
/// polar coordinates about the foot of the perpendicular: eight sectors of α (the square's
/// edge is smooth in each, and a vertical normal's cut at α = 0, π is a sector boundary),
/// Gauss–Legendre in α and in ψ up to the edge, `ψ_max = atan(ρ_max(α) / H)`.
fn sky_quadrature(a: f64, n: DVec3, sky: Sky) -> f64 {
    let (x, w) = gauss_legendre(96);
    let mut total = 0.0;
    for sector in 0..8 {
        let (a0, a1) = (sector as f64 * PI / 4.0, (sector + 1) as f64 * PI / 4.0);
        for (xi, wi) in x.iter().zip(&w) {
            let alpha = a0 + (a1 - a0) * 0.5 * (xi + 1.0);
            let rho_max = 0.5 * a / alpha.cos().abs().max(alpha.sin().abs());
            let psi_max = (rho_max / H).atan();
            for (xj, wj) in x.iter().zip(&w) {
                let psi = psi_max * 0.5 * (xj + 1.0);
                let omega = DVec3::new(psi.sin() * alpha.cos(), psi.cos(), psi.sin() * alpha.sin());
                let cos_n = n.dot(omega).max(0.0);
                let weight = (a1 - a0) * 0.5 * wi * psi_max * 0.5 * wj * psi.sin();
                total += weight * LZ * relative(sky, omega) * cos_n;
            }
        }
    }
    TAU_GLAZING * total
}

/// A scene of one artwork at the origin with normal `n` and a square opening of side `a`
/// `H` above it.
fn scene(a: f64, n: DVec3, sky: Sky) -> Scene {
    let up = if n.y.abs() > 0.5 { [0.0, 0.0, -1.0] } else { [0.0, 1.0, 0.0] };
    let sun = match sky {
        Sky::Overcast => None,
        Sky::Clear(d, e) => Some(SunFile {
            direction: Some(d.to_array()),
            position: None,
            normal_illuminance_lux: e,
        }),
    };
    let model = match sky {
        Sky::Overcast => SkyModel::CieOvercast,
        Sky::Clear(..) => SkyModel::CieClear,
    };
    let doc = SceneFile {
        name: "opening".into(),
        description: None,
        site: None,
        room: None,
        artwork: Some(ArtworkFile {
            id: None,
            center: [0.0, 0.0, 0.0],
            normal: n.to_array(),
            up,
            width_m: 0.5,
            height_m: 0.5,
            mirrored: false,
            rti: None,
            capture: CaptureFile::default(),
            conservation: Conservation::Medium,
            display_hours_per_year: 1000.0,
            uv_limit_uw_per_lm: None,
            cri_floor_ra: None,
        }),
        artworks: Vec::new(),
        calculation_surfaces: Vec::new(),
        fixtures: vec![FixtureFile {
            id: "roof".into(),
            name: "roof".into(),
            on: true,
            dimming: 1.0,
            color: None,
            power_w: None,
            uv_uw_per_lm: None,
            cri_ra: None,
            cri_r9: None,
            light: LightFile::Skylight(SkylightFile {
                center: [0.0, H, 0.0],
                normal: [0.0, -1.0, 0.0],
                up: [0.0, 0.0, 1.0],
                width_m: a,
                height_m: a,
                sky: SkyFile { model, level: SkyLevel::ZenithNits(LZ), sun },
                transmittance: TAU_GLAZING,
                diffusing: false,
            }),
        }],
        presets: vec![],
    };
    Scene::from_document(&PathBuf::from("opening.scene.json"), doc).unwrap()
}

/// The sun's direct share: `τ E_sun max(0, n·s)` when the whole disc is inside.
fn sun_direct(n: DVec3, sky: Sky) -> f64 {
    match sky {
        Sky::Overcast => 0.0,
        Sky::Clear(d, e) => TAU_GLAZING * e * n.dot(d).max(0.0),
    }
}

#[test]
fn skies_through_openings_of_any_size_match_the_solid_angle_quadrature() {
    // A sun at 60° altitude: inside even the 2 m opening (0.58 m from the foot).
    let (alt, az) = (60f64.to_radians(), 0.4f64.atan2(0.3));
    let sun = DVec3::new(alt.cos() * az.cos(), alt.sin(), alt.cos() * az.sin());
    let mut worst_lux: f64 = 0.0;
    let mut worst_map: f64 = 0.0;
    for a in [2.0, 20.0, 200.0, 2000.0, 20_000.0] {
        for n in [DVec3::Y, DVec3::Z] {
            for sky in [Sky::Overcast, Sky::Clear(sun, 60_000.0)] {
                let want = sky_quadrature(a, n, sky) + sun_direct(n, sky);
                let s = scene(a, n, sky);
                let lux = illuminance(&s, DVec3::ZERO);
                let opts = RasterOptions { bounce: false, ..RasterOptions::default() };
                let (map, _) = rasterise(&s, &opts);
                let by_map = luminance(map.illuminance(n));
                let (e_lux, e_map) = ((lux - want).abs() / want, (by_map - want).abs() / want);
                eprintln!(
                    "{a:>6} m, normal {n:?}, {}: quadrature {want:.1} lx, lux {lux:.1} ({:.3} %), map {by_map:.1} ({:.3} %)",
                    if matches!(sky, Sky::Overcast) { "overcast" } else { "clear" },
                    100.0 * e_lux,
                    100.0 * e_map
                );
                assert!(e_lux < 0.01, "{a} m {n:?}: lux {lux} vs {want}");
                assert!(e_map < 0.01, "{a} m {n:?}: map {by_map} vs {want}");
                worst_lux = worst_lux.max(e_lux);
                worst_map = worst_map.max(e_map);
            }
        }
    }
    // The whole sky: an overcast sky gives 7π/9 L_z τ on a horizontal artwork.
    let whole = sky_quadrature(1e9, DVec3::Y, Sky::Overcast);
    assert!((whole - 7.0 * PI / 9.0 * LZ * TAU_GLAZING).abs() < 1e-6 * whole, "{whole}");
    // The largest opening a scene takes (lengths are at most 1 000 km) is that whole sky.
    let huge = illuminance(&scene(1e6, DVec3::Y, Sky::Overcast), DVec3::ZERO);
    assert!((huge - whole).abs() < 0.01 * whole, "a 1 000 km opening: {huge} vs {whole}");
    eprintln!("worst: lux {:.3} %, map {:.3} %", 100.0 * worst_lux, 100.0 * worst_map);
}

#[test]
fn the_suns_disc_counts_the_part_seen_through_the_opening() {
    // A 2 m opening 1 m up: its edge toward +x is seen at 45° from the zenith. A sun far
    // brighter than its sky (10⁵ : 1), just inside, on and just outside that edge.
    let r = vitrine::scene::photometry::SUN_ANGULAR_RADIUS_RAD;
    let edge = 45f64.to_radians();
    for (psi, seen) in [(edge - 2.0 * r, 1.0), (edge, 0.5), (edge + 2.0 * r, 0.0)] {
        let sun = DVec3::new(psi.sin(), psi.cos(), 0.0);
        let sky = Sky::Clear(sun, 1e5 * LZ);
        let n = DVec3::Y;
        let want = sky_quadrature(2.0, n, sky) + seen * sun_direct(n, sky);
        let s = scene(2.0, n, sky);
        let lux = illuminance(&s, DVec3::ZERO);
        // Within a sixty-fourth of the sun (its disc is sampled at 64 points).
        let tol = sun_direct(n, sky) / 60.0;
        assert!((lux - want).abs() < tol, "sun at {:.3}°: {lux} vs {want}", psi.to_degrees());
        let (map, _) = rasterise(&s, &RasterOptions { bounce: false, ..RasterOptions::default() });
        let by_map = luminance(map.illuminance(n));
        assert!(
            (by_map - want).abs() < tol + 0.01 * want,
            "map, sun at {:.3}°: {by_map} vs {want}",
            psi.to_degrees()
        );
    }
}
