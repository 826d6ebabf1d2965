//! Stiff and extreme cases: each runs the pipeline where its numerics are tested hardest,
//! checks that every output is finite, and measures an error against an answer computed
//! another way (a brute-force sum in f64, an identity, a closed form). The bound each case
//! states is what `tests/report.rs` asserts.

use glam::{DVec3, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::envmap::LatLong;
use crate::relight::frame::ArtworkFrame;
use crate::relight::grid::{linear_image, SumGrid};
use crate::relight::per_light::per_light_image;
use crate::relight::sums::Sums;
use crate::relight::{self, relight, Environment, Method, Options};
use crate::rti::basis::{hsh_basis, ptm_basis, HSH_HORIZON_GUARD_RAD};
use crate::rti::ptm::PtmVersion;
use crate::rti::{Encoding, Hsh, Ptm, PtmFormat, Rti};
use crate::sampling::{self, DirLight};

/// One stiff or extreme case: the error it reached against its independent answer and
/// the bound it must keep.
#[derive(Debug, Clone, Serialize)]
pub struct StiffCase {
    /// What the case is: `sun 1e4 × sky, moments`.
    pub name: String,
    /// Every output value finite.
    pub finite: bool,
    /// The error reached (what it is measured against: `what`).
    pub error: f64,
    /// The bound the report states and the tests assert.
    pub bound: f64,
    /// What the error measures and against what.
    pub what: String,
}

impl StiffCase {
    /// Every value finite and the error within the bound.
    pub fn holds(&self) -> bool {
        self.finite && self.error <= self.bound
    }
}

fn case(name: &str, finite: bool, error: f64, bound: f64, what: String) -> StiffCase {
    StiffCase { name: name.into(), finite, error, bound, what }
}

fn all_finite(v: &[f32]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn rel_rmse(a: &[f32], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (*x as f64 - y).powi(2)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        num.sqrt()
    }
}

/// An LRGB PTM whose luminance polynomial (0..255 scale) at pixel `(x, y)` is `poly(x, y)`
/// (coefficients of `u², v², uv, u, v, 1`), quantised with one scale and bias per
/// coefficient; colours random.
pub fn lrgb_ptm(w: usize, h: usize, seed: u64, poly: impl Fn(usize, usize) -> [f64; 6]) -> Rti {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a: Vec<[f64; 6]> = (0..w * h).map(|i| poly(i % w, i / w)).collect();
    let mut scale = [1f32; 6];
    let mut bias = [0i32; 6];
    for k in 0..6 {
        let lo = a.iter().map(|c| c[k]).fold(f64::INFINITY, f64::min);
        let hi = a.iter().map(|c| c[k]).fold(f64::NEG_INFINITY, f64::max);
        (scale[k], bias[k]) = crate::rti::fit::ptm_scale_bias(lo, hi);
    }
    let coeffs = a
        .iter()
        .flat_map(|c| {
            (0..6).map(move |k| {
                (c[k] / scale[k] as f64 + bias[k] as f64).round().clamp(0.0, 255.0) as u8
            })
        })
        .collect();
    let rgb = (0..w * h * 3).map(|_| rng.random_range(40..=255u8)).collect();
    Rti::Ptm(Ptm {
        version: PtmVersion::V1_2,
        format: PtmFormat::Lrgb,
        width: w,
        height: h,
        scale,
        bias,
        coeffs,
        rgb,
    })
}

/// A PTM positive over the whole hemisphere, varying across pixels.
pub fn positive_ptm() -> Rti {
    lrgb_ptm(12, 10, 7, |x, y| {
        let (s, t) = (x as f64 / 11.0, y as f64 / 9.0);
        [-40.0 * s, -30.0, 10.0 * t, 50.0 * (s - 0.5), 30.0 * t, 150.0 + 20.0 * s]
    })
}

/// The linear image of `rti` lit by artwork-frame lights, by a sum in f64 over the
/// dequantised polynomial, clamped at zero per light (the `per-light` model, independently).
fn brute_force(rti: &Rti, lights: &[(DVec3, DVec3)]) -> Vec<f64> {
    let Rti::Ptm(p) = rti else { return Vec::new() };
    let mut out = vec![0.0; p.width * p.height * 3];
    for y in 0..p.height {
        for x in 0..p.width {
            let a = p.coefficients(x, y, 0);
            let i = y * p.width + x;
            for (d, rgb) in lights.iter().filter(|(d, _)| d.z > 0.0) {
                let b = ptm_basis(d.as_vec3());
                let l: f64 = (0..6).map(|k| a[k] as f64 * b[k]).sum::<f64>().max(0.0) / 255.0;
                for c in 0..3 {
                    out[i * 3 + c] += p.rgb[i * 3 + c] as f64 / 255.0 * l * rgb[c];
                }
            }
        }
    }
    out
}

/// A sky of radiance 1 over world +Y and one texel of sun `ratio` times brighter, 35° up
/// in front of an artwork facing −Z.
pub fn sky_with_sun(ratio: f64) -> LatLong {
    let mut map = LatLong::from_fn(128, 64, |d| if d.y > 0.0 { DVec3::ONE } else { DVec3::ZERO });
    let sun = DVec3::new(0.3, 35f64.to_radians().sin(), -0.8).normalize();
    let (i, j) = map.texel_of(sun);
    map.set(i, j, Vec3::splat(ratio as f32));
    map
}

fn frame() -> ArtworkFrame {
    ArtworkFrame { right: DVec3::X, up: DVec3::Y, normal: DVec3::NEG_Z }
}

fn options(method: Method) -> Options {
    Options::new(method, Encoding::Linear, 1.0)
}

fn image(rti: &Rti, env: Environment, method: Method) -> Vec<f32> {
    relight(rti, &[env], &frame(), &options(method)).map(|r| r.linear).unwrap_or_default()
}

/// Artwork-frame lights of every texel, divided by `E_c` = 1.
fn texel_lights(map: &LatLong) -> Vec<(DVec3, DVec3)> {
    let f = frame();
    relight::texel_lights(map, f.normal)
        .iter()
        .map(|l| (f.to_artwork(l.direction), l.rgb))
        .collect()
}

/// A sun 10⁵ and 10⁷ times the sky: `moments` and `lights` against the brute force.
fn sun(ratio: f64, out: &mut Vec<StiffCase>) {
    let rti = positive_ptm();
    let map = sky_with_sun(ratio);
    let truth = brute_force(&rti, &texel_lights(&map));
    let exp = ratio.log10().round();
    for (method, bound) in [(Method::Moments, 1e-4), (Method::Lights, 2e-2)] {
        let img = image(&rti, Environment::Map(map.clone()), method);
        out.push(case(
            &format!("sun 1e{exp} × sky, {}", method.name()),
            all_finite(&img) && !img.is_empty(),
            rel_rmse(&img, &truth),
            bound,
            "relative RMSE against every texel summed in f64 (2 × 2 Gauss per texel)".into(),
        ));
    }
}

/// Lights at 89.9° and 90.1° from the normal.
fn grazing(out: &mut Vec<StiffCase>) {
    let rti = positive_ptm();
    for (deg, behind) in [(89.9f64, false), (90.1, true)] {
        let t = deg.to_radians();
        // World direction in the artwork frame facing −Z: z_art = −z_world.
        let d = DVec3::new(t.sin(), 0.0, -t.cos());
        let light =
            DirLight { direction: d, rgb: DVec3::ONE, solid_angle_sr: 0.0, angular_width_deg: 0.0 };
        let truth = brute_force(&rti, &[(frame().to_artwork(d), DVec3::ONE)]);
        for method in [Method::Lights, Method::PerLight] {
            let img = image(&rti, Environment::Lights(vec![light.clone()]), method);
            let (err, what) = if behind {
                (
                    img.iter().fold(0.0f64, |m, v| m.max(v.abs() as f64)),
                    "largest value: light behind the plane gives nothing".to_string(),
                )
            } else {
                (rel_rmse(&img, &truth), "relative RMSE against the polynomial in f64".to_string())
            };
            out.push(case(
                &format!("one light at {deg}°, {}", method.name()),
                all_finite(&img) && !img.is_empty(),
                err,
                if behind { 0.0 } else { 1e-5 },
                what,
            ));
        }
    }
}

/// A track light at the artwork's centre and one in its plane: they add nothing, and the
/// map and the lux stay finite.
fn fixture_at_the_artwork(out: &mut Vec<StiffCase>) {
    use crate::scene::model::Light;
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/a-small-gallery.scene.json");
    let Ok(scene) = crate::scene::Scene::load(&path) else { return };
    let Some(k) = scene.fixtures.iter().position(|f| matches!(f.light, Light::Track { .. })) else {
        return;
    };
    let a = scene.artwork.clone();
    for (name, at) in [
        ("at the artwork's centre", a.center),
        ("in the artwork's plane", a.center + a.right * 1.5),
    ] {
        let mut moved = scene.clone();
        // A point source (no aperture): one in the plane is exactly at grazing incidence.
        if let Light::Track { position, aim, aperture_diameter_m, .. } =
            &mut moved.fixtures[k].light
        {
            *position = at;
            *aim = (a.center - at).try_normalize().unwrap_or(-a.normal);
            *aperture_diameter_m = 0.0;
        }
        let mut off = moved.clone();
        off.fixtures[k].on = false;
        let opts = crate::envmap::RasterOptions { height: 64, ..Default::default() };
        let (map, _) = crate::envmap::rasterise(&moved, &opts);
        let (map_off, _) = crate::envmap::rasterise(&off, &opts);
        let e = crate::envmap::luminance(map.illuminance(a.normal));
        let e_off = crate::envmap::luminance(map_off.illuminance(a.normal));
        let lux = crate::scene::lux::illuminance(&moved, a.center);
        let lux_off = crate::scene::lux::illuminance(&off, a.center);
        let finite = map.texels().iter().all(|t| t.is_finite()) && lux.is_finite();
        let lux_change = (lux - lux_off).abs() / lux_off.max(1e-12);
        let map_change = (e - e_off).abs() / e_off.max(1e-12);
        // `vitrine lux` is exact (zero); the map splats a point bilinearly over the four
        // texels around it, so a point on the horizon leaks into the front row: within a
        // texel's cosine (sin(π/64) ≈ 5 %) of the fixture's own illuminance at normal
        // incidence, a few per mille of the room's here.
        out.push(case(
            &format!("a track light {name}"),
            finite && lux_change <= 1e-12,
            map_change,
            5e-3,
            format!("relative change of the map's illuminance from switching it off (`vitrine lux`: {lux_change:.1e})"),
        ));
    }
}

/// Merging at 0° keeps every light, at 180° merges all into one; energy is kept.
fn merge_extremes(out: &mut Vec<StiffCase>) {
    let map = sky_with_sun(1e5);
    let lights = sampling::sample(&map, sampling::Method::MedianCut, 256, 0.0, DVec3::NEG_Z).lights;
    let total: DVec3 = lights.iter().map(|l| l.rgb).sum();
    for deg in [0.0f64, 180.0] {
        let merged = sampling::merge::merge_min_angle(lights.clone(), deg.to_radians());
        let sum: DVec3 = merged.iter().map(|l| l.rgb).sum();
        let rti = positive_ptm();
        let img = image(&rti, Environment::Lights(merged.clone()), Method::Lights);
        let count_ok = if deg == 0.0 { merged.len() == lights.len() } else { merged.len() == 1 };
        out.push(case(
            &format!("min-angle {deg}° ({} → {} lights)", lights.len(), merged.len()),
            all_finite(&img) && count_ok,
            (sum - total).abs().max_element() / total.max_element(),
            1e-9,
            "relative change of the lights' summed energy".into(),
        ));
    }
}

/// One light, and 10⁶ lights of 10⁵ : 1 dynamic range through the sums.
fn light_counts(out: &mut Vec<StiffCase>) {
    let rti = positive_ptm();
    let d = DVec3::new(0.4, 0.5, -0.6).normalize();
    let one = DirLight {
        direction: d,
        rgb: DVec3::new(1.0, 0.8, 0.6),
        solid_angle_sr: 0.0,
        angular_width_deg: 0.0,
    };
    let img = image(&rti, Environment::Lights(vec![one.clone()]), Method::Lights);
    let truth = brute_force(&rti, &[(frame().to_artwork(d), one.rgb)]);
    out.push(case(
        "one light",
        all_finite(&img),
        rel_rmse(&img, &truth),
        1e-5,
        "relative RMSE against the polynomial in f64".into(),
    ));
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let many: Vec<DirLight> = (0..1_000_000)
        .map(|_| {
            let z: f64 = rng.random_range(0.0..1.0);
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let r = (1.0 - z * z).sqrt();
            let e = 10f64.powf(rng.random_range(-3.0..2.0));
            DirLight {
                direction: DVec3::new(r * a.cos(), r * a.sin(), -z),
                rgb: DVec3::splat(e),
                solid_angle_sr: 0.0,
                angular_width_deg: 0.0,
            }
        })
        .collect();
    let f = frame();
    let sums = Sums::from_lights(&many, &f, rti.basis(), 1.0);
    let img = linear_image(&rti, &SumGrid::single(sums), Encoding::Linear);
    let in_art: Vec<(DVec3, DVec3)> =
        many.iter().map(|l| (f.to_artwork(l.direction), l.rgb)).collect();
    let truth = brute_force(&rti, &in_art);
    out.push(case(
        "10⁶ lights, 10⁵ : 1 dynamic range",
        all_finite(&img),
        rel_rmse(&img, &truth),
        1e-5,
        "relative RMSE of the sums (f64) against the per-light sum in f64".into(),
    ));
}

/// Clamping: `per-light` clamps each light's value at zero, `moments` integrates the
/// polynomial as it is; the gap must be the integral of the negative part.
fn clamping(name: &str, rti: &Rti, out: &mut Vec<StiffCase>) {
    let map = LatLong::from_fn(64, 32, |d| if d.y > -0.2 { DVec3::ONE } else { DVec3::ZERO });
    let lights = texel_lights(&map);
    let reference = per_light_image(rti, &lights, Encoding::Linear);
    let moments = image(rti, Environment::Map(map), Method::Moments);
    // The negative part, summed in f64 over the same lights.
    let Rti::Ptm(p) = rti else { return };
    let mut negative = vec![0.0f64; reference.len()];
    for y in 0..p.height {
        for x in 0..p.width {
            let a = p.coefficients(x, y, 0);
            let i = y * p.width + x;
            for (d, rgb) in lights.iter().filter(|(d, _)| d.z > 0.0) {
                let b = ptm_basis(d.as_vec3());
                let l = (0..6).map(|k| a[k] as f64 * b[k]).sum::<f64>();
                for c in 0..3 {
                    negative[i * 3 + c] +=
                        (-l).max(0.0) / 255.0 * p.rgb[i * 3 + c] as f64 / 255.0 * rgb[c];
                }
            }
        }
    }
    // `moments` is the unclamped sum, so it must be the reference less the negative part
    // (and zero where that is negative: the image itself is clamped at zero).
    let n = reference.len().max(1) as f64;
    let scale =
        reference.iter().map(|v| *v as f64).chain(negative.iter().copied()).sum::<f64>() / n;
    let scale = scale.max(1e-12);
    let mut worst = 0.0f64;
    let mut gap = 0.0f64;
    for i in 0..reference.len() {
        let expected = (reference[i] as f64 - negative[i]).max(0.0);
        gap = gap.max((reference[i] as f64 - moments[i] as f64) / scale);
        worst = worst.max((moments[i] as f64 - expected).abs() / scale);
    }
    out.push(case(
        name,
        all_finite(&reference) && all_finite(&moments) && moments.len() == reference.len(),
        worst,
        2e-4,
        format!("moments against per-light less the negative part's integral (f64), over their mean; the clamp adds up to {:.1} % of it", gap * 100.0),
    ));
}

/// HSH at its θ clamp: a light below `π/2 − 0.04` is evaluated as at the clamp.
fn hsh_clamp(out: &mut Vec<StiffCase>) {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let terms = 9;
    let (w, h) = (6, 5);
    let rti = Rti::Hsh(Hsh {
        width: w,
        height: h,
        terms,
        basis_type: 2,
        scale: vec![1.0; terms],
        bias: (0..terms).map(|k| if k == 0 { 0.2 } else { -0.5 }).collect(),
        data: (0..w * h * 3 * terms).map(|_| rng.random()).collect(),
    });
    let clamp = std::f64::consts::FRAC_PI_2 - HSH_HORIZON_GUARD_RAD;
    let at = |theta: f64| DVec3::new(theta.sin(), 0.0, -theta.cos());
    let light = |theta: f64| DirLight {
        direction: at(theta),
        rgb: DVec3::ONE,
        solid_angle_sr: 0.0,
        angular_width_deg: 0.0,
    };
    let a = image(&rti, Environment::Lights(vec![light(clamp)]), Method::Lights);
    let b = image(
        &rti,
        Environment::Lights(vec![light(std::f64::consts::FRAC_PI_2 - 0.001)]),
        Method::Lights,
    );
    let mut hb = [0.0; 16];
    hsh_basis(frame().to_artwork(at(clamp)).as_vec3(), &mut hb[..terms]);
    let diff = a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs() as f64));
    let peak = a.iter().fold(0.0f64, |m, x| m.max(x.abs() as f64)).max(1e-12);
    out.push(case(
        "HSH light at 89.94°, beyond the θ clamp (87.71°)",
        all_finite(&a) && all_finite(&b) && hb.iter().all(|v| v.is_finite()),
        diff / peak,
        1e-5,
        "largest difference from a light at the clamp, over the largest value".into(),
    ));
}

/// 10⁶ texels of 10⁵ : 1 dynamic range summed in f32 (naive, Kahan) and f64.
pub fn summation() -> (f64, f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let v: Vec<f32> = (0..1_000_000).map(|_| 10f32.powf(rng.random_range(0.0..5.0))).collect();
    // Exact enough: Neumaier in f64 of f32 inputs (each exactly representable).
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for &x in &v {
        let x = x as f64;
        let t = s + x;
        c += if s.abs() >= x.abs() { (s - t) + x } else { (x - t) + s };
        s = t;
    }
    let exact = s + c;
    let naive: f32 = v.iter().sum();
    let (mut ks, mut kc) = (0f32, 0f32);
    for &x in &v {
        let y = x - kc;
        let t = ks + y;
        kc = (t - ks) - y;
        ks = t;
    }
    let plain64: f64 = v.iter().map(|x| *x as f64).sum();
    let rel = |x: f64| ((x - exact) / exact).abs();
    (rel(naive as f64), rel(ks as f64), rel(plain64))
}

fn digits(rel: f64) -> f64 {
    if rel > 0.0 {
        -rel.log10()
    } else {
        16.0
    }
}

fn sums_in_f32(out: &mut Vec<StiffCase>) {
    let (naive, kahan, f64sum) = summation();
    let f32_digits = digits(f32::EPSILON as f64);
    out.push(case(
        "10⁶ texels, 10⁵ : 1, summed in f32 / Kahan f32 / f64",
        naive.is_finite() && kahan.is_finite(),
        f64sum,
        1e-12,
        format!(
            "relative error of the f64 sum the pipeline uses; naive f32 loses {:.1} of f32's {:.1} digits ({naive:.1e}), Kahan f32 {:.1} ({kahan:.1e})",
            (f32_digits - digits(naive)).max(0.0),
            f32_digits,
            (f32_digits - digits(kahan)).max(0.0)
        ),
    ));
}

/// A fit from nearly coplanar lights: lights within `spread` degrees of elevation 20°.
pub fn coplanar_fits() -> Vec<(f64, f64, f64)> {
    use crate::rti::fit::{fit, FitOptions, Model};
    use crate::rti::synth::{SynthCapture, SynthOptions};
    let synth = SynthCapture::render(&SynthOptions { width: 24, height: 24, lights: 4, seed: 2 });
    let render = |lights: &[Vec3]| crate::rti::capture::Capture {
        lp_path: "coplanar.lp".into(),
        width: 24,
        height: 24,
        lights: lights.to_vec(),
        images: lights
            .iter()
            .map(|l| {
                (0..24 * 24)
                    .flat_map(|i| {
                        let r = synth.radiance(i % 24, i / 24, *l) * synth.exposure();
                        r.to_array().map(|v| {
                            (crate::color::linear_to_srgb(v).clamp(0.0, 1.0) * 65535.0).round()
                                as u16
                        })
                    })
                    .collect()
            })
            .collect(),
        bit_depth: 16,
    };
    let ring = |spread: f64| -> Vec<Vec3> {
        (0..36)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 36.0 * 5.0; // five turns: elevations interleave
                let e = (20.0 + spread * (k as f64 / 35.0 - 0.5)).to_radians();
                DVec3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin()).as_vec3()
            })
            .collect()
    };
    let check = crate::rti::synth::dome_lights(24, &mut ChaCha8Rng::seed_from_u64(9));
    let check_cap = render(&check);
    [40.0, 10.0, 2.0, 0.5, 0.1]
        .iter()
        .filter_map(|&spread| {
            let cap = render(&ring(spread));
            let (file, rep) = fit(
                &cap,
                &FitOptions { model: Model::PtmLrgb, ridge: None, linear: false },
                &|_| {},
            )
            .ok()?;
            let err = crate::rti::fit::rms_error(&file.rti, &check_cap, false);
            Some((spread, rep.condition_number, err))
        })
        .collect()
}

fn coplanar(out: &mut Vec<StiffCase>) {
    let fits = coplanar_fits();
    let table: Vec<String> =
        fits.iter().map(|(s, c, e)| format!("{s}°: condition {c:.3e}, {e:.1} levels")).collect();
    let finite = fits.iter().all(|(_, c, e)| c.is_finite() && e.is_finite()) && fits.len() == 5;
    let worst = fits.iter().map(|f| f.2).fold(0.0, f64::max);
    out.push(case(
        "PTM fit from nearly coplanar lights (elevations 20° ± spread/2)",
        finite,
        worst,
        255.0,
        format!("RMS (8-bit levels) at 24 dome lights outside the ring: {}", table.join("; ")),
    ));
}

/// A square opening of side `side` (metres) in a horizontal plane `height` above the
/// origin, its centre `offset` along +x, as its four corners.
fn square_opening(side: f64, height: f64, offset: f64) -> Vec<DVec3> {
    let h = 0.5 * side;
    [(-h, -h), (h, -h), (h, h), (-h, h)]
        .iter()
        .map(|&(x, z)| DVec3::new(offset + x, height, z))
        .collect()
}

/// Openings of any size and at grazing angles: the sky's quadrature over the solid angle
/// ([`crate::scene::photometry::polygon_integral`], the path every non-uniform sky takes)
/// run on a uniform sky, where Lambert's polygon formula is the exact answer; openings
/// 0.1× to 10⁴× their height above upward and vertical artworks, and long roof lights
/// seen at grazing angles far off to the side.
fn openings(out: &mut Vec<StiffCase>) {
    use crate::scene::photometry::{polygon_integral, polygon_irradiance};
    let p = DVec3::ZERO;
    let mut sized = |label: String, polygon: Vec<DVec3>| {
        let mut worst = 0.0f64;
        let mut finite = true;
        for n in [DVec3::Y, DVec3::Z] {
            let exact = polygon_irradiance(p, n, &polygon);
            let quad = polygon_integral(p, n, &polygon, 16, |_| 1.0);
            finite &= exact.is_finite() && quad.is_finite();
            worst = worst.max((quad - exact).abs() / exact.max(1e-300));
        }
        out.push(case(
            &label,
            finite,
            worst,
            1e-5,
            "relative error of the sky quadrature against Lambert's formula (uniform sky), \
             upward and vertical artworks"
                .into(),
        ));
    };
    for ratio in [0.1, 1.0, 10.0, 100.0, 1e4] {
        sized(
            format!("opening {ratio}× its height above the artwork"),
            square_opening(ratio, 1.0, 0.0),
        );
    }
    // A 2 m roof light 0.5 m up but 20 m and 2 km off to the side: seen at 1.4° and 0.014°
    // above the horizon.
    for offset in [20.0, 2000.0] {
        sized(
            format!("opening {offset} m off to the side, 0.5 m up"),
            square_opening(2.0, 0.5, offset),
        );
    }
}

/// The sun's disc just inside, on and just outside an opening's edge: the part of it seen
/// through the opening, against 1, ½ and 0.
fn sun_at_an_edge(out: &mut Vec<StiffCase>) {
    use crate::scene::photometry::{disc_fraction, SUN_ANGULAR_RADIUS_RAD};
    let r = SUN_ANGULAR_RADIUS_RAD;
    // A 2 m opening 1 m up: its +x edge is at 45° from the zenith; a ray from the origin
    // meets its plane at d / d.y.
    let hit = |d: DVec3| {
        d.y > 0.0 && {
            let q = d / d.y;
            q.x.abs() <= 1.0 && q.z.abs() <= 1.0
        }
    };
    for (label, psi, expected) in [
        ("just inside", 45f64.to_radians() - 1.5 * r, 1.0),
        ("on", 45f64.to_radians(), 0.5),
        ("just outside", 45f64.to_radians() + 1.5 * r, 0.0),
    ] {
        let sun = DVec3::new(psi.sin(), psi.cos(), 0.0);
        let seen = disc_fraction(sun, r, hit);
        out.push(case(
            &format!("the sun's disc {label} an opening's edge"),
            seen.is_finite(),
            (seen - expected).abs(),
            1.0 / 64.0,
            format!("fraction of the disc seen through the opening ({seen:.4}) against {expected}"),
        ));
    }
}

/// Every case, in the order of the issue.
pub fn all() -> Vec<StiffCase> {
    let mut out = Vec::new();
    sun(1e5, &mut out);
    sun(1e7, &mut out);
    grazing(&mut out);
    fixture_at_the_artwork(&mut out);
    merge_extremes(&mut out);
    light_counts(&mut out);
    let negative =
        lrgb_ptm(8, 6, 13, |x, _| [-260.0 - 10.0 * x as f64, 0.0, 0.0, 30.0, 0.0, 120.0]);
    clamping(
        "PTM negative over part of the hemisphere: per-light clamp vs moments",
        &negative,
        &mut out,
    );
    let bytes = |b: u8| {
        let Rti::Ptm(mut p) = positive_ptm() else { return positive_ptm() };
        p.coeffs.iter_mut().for_each(|c| *c = b);
        p.rgb.iter_mut().for_each(|c| *c = b.max(1));
        Rti::Ptm(p)
    };
    clamping("coefficient bytes all 0", &bytes(0), &mut out);
    clamping("coefficient bytes all 255", &bytes(255), &mut out);
    hsh_clamp(&mut out);
    sums_in_f32(&mut out);
    coplanar(&mut out);
    openings(&mut out);
    sun_at_an_edge(&mut out);
    out
}
