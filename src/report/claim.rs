//! The paper's claim about HSH, measured: the PTM's and the HSH twin's rows side by side
//! ([`ClaimRow`]), a diagnosis of where the HSH error comes from (truncation to SH, light
//! near the horizon, the normalisation of the SH → HSH change of basis, or the model
//! itself: [`HshDiagnosis`]) and the normalisation check on a map order-3 SH holds exactly.

use glam::DVec3;

use super::sweep::{degrees, size_of, Env, Model, Prepared};
use super::{ClaimRow, HshDiagnosis, Normalisation, Row, INVISIBLE_DE};
use crate::envmap::LatLong;
use crate::relight::frame::ArtworkFrame;
use crate::relight::grid::{linear_image, SumGrid};
use crate::relight::metrics::in_artwork;
use crate::relight::metrics::Reference;
use crate::relight::{self, Environment, Method, Options, RelightError};
use crate::rti::{Encoding, Rti};

/// The map with every texel further than `max_deg` from the normal set to zero.
fn without_horizon(map: &LatLong, normal: DVec3, max_deg: f64) -> LatLong {
    let mut out = map.clone();
    let c = max_deg.to_radians().cos();
    for j in 0..map.height() {
        for i in 0..map.width() {
            if map.texel_direction(i, j).dot(normal) < c {
                out.set(i, j, glam::Vec3::ZERO);
            }
        }
    }
    out
}

/// The row of `model`, `method` and `setting`, where the sweep ran it.
fn find<'a>(rows: &'a [Row], model: &str, method: &str, setting: &str) -> Option<&'a Row> {
    rows.iter().find(|r| r.model == model && r.method == method && r.setting == setting)
}

/// The claim table and the diagnosis of the HSH error.
pub(super) fn hsh_claim(
    env: &Env,
    rows: &[Row],
    ptm_name: &str,
    hsh: &Model,
    ptm_ref: &Reference,
    hsh_ref: &Reference,
) -> Result<(Vec<ClaimRow>, HshDiagnosis), RelightError> {
    let hsh_name = hsh.name;
    let base = format!("map {}", size_of(&env.base));
    let cw = env.capture_width_rad.to_degrees();
    let picks = [
        ("PTM moments", ptm_name, "moments", base.clone()),
        (
            "PTM lights N=256, no merge",
            ptm_name,
            "lights",
            format!("N=256, median cut, {}", degrees(0.0)),
        ),
        (
            "PTM lights N=256, merged at the capture width",
            ptm_name,
            "lights",
            format!("N=256, median cut, {}", degrees(cw)),
        ),
        ("HSH hsh-sh order 3 (the paper's)", hsh_name, "hsh-sh", "order 3".into()),
        ("HSH hsh-sh order 4", hsh_name, "hsh-sh", "order 4".into()),
        ("HSH hsh-sh order 5", hsh_name, "hsh-sh", "order 5".into()),
        ("HSH hsh-direct", hsh_name, "hsh-direct", base.clone()),
    ];
    let mut claim = Vec::new();
    for (label, model, method, setting) in picks {
        if let Some(r) = find(rows, model, method, &setting) {
            claim.push(ClaimRow { label: label.into(), errors: r.errors });
        }
    }
    let de = |method: &str, setting: &str| {
        find(rows, hsh_name, method, setting).map_or(f64::NAN, |r| r.errors.de95)
    };
    let de95_sh = [de("hsh-sh", "order 3"), de("hsh-sh", "order 4"), de("hsh-sh", "order 5")];
    let de95_direct = de("hsh-direct", &base);
    // The horizon: 75° and beyond removed from both the method and the reference (the
    // reference of what remains is the full one less the removed texels' lights).
    let cut = without_horizon(&env.base, env.frame.normal, 75.0);
    let removed = {
        let mut m = env.base.clone();
        for (t, c) in m.texels_mut().iter_mut().zip(cut.texels()) {
            if *c != glam::Vec3::ZERO {
                *t = glam::Vec3::ZERO;
            }
        }
        m
    };
    let removed_img = hsh.pixels(&Prepared::Lights(in_artwork(
        &relight::texel_lights(&removed, env.frame.normal),
        &env.frame,
        env.e_c,
    )));
    let cut_linear: Vec<f32> =
        hsh_ref.linear.iter().zip(&removed_img).map(|(a, b)| (a - b).max(0.0)).collect();
    let cut_ref = Reference::new(cut_linear, hsh_ref.exposure);
    let o = env.options(Method::HshDirect, hsh.encoding);
    let cut_row = env.sums_row(hsh, &cut_ref, &o, &cut, "hsh-direct", "no horizon".into())?;
    let brightness = |method: &str, setting: &str| {
        find(rows, hsh_name, method, setting).map_or(f64::NAN, |r| r.errors.brightness_ratio)
    };
    let hsh_over_ptm = ptm_ref.compare(&hsh_ref.linear).brightness_ratio;
    let sh5_over_direct = brightness("hsh-sh", "order 5") / brightness("hsh-direct", &base);
    let d = HshDiagnosis {
        de95_sh,
        de95_direct,
        de95_direct_no_horizon: cut_row.errors.de95,
        hsh_over_ptm_brightness: hsh_over_ptm,
        sh5_over_direct_brightness: sh5_over_direct,
        verdict: String::new(),
    };
    let verdict = hsh_verdict(&d, brightness("hsh-sh", "order 3"));
    claim.push(ClaimRow {
        label: "HSH hsh-direct, texels beyond 75° removed".into(),
        errors: cut_row.errors,
    });
    Ok((claim, HshDiagnosis { verdict, ..d }))
}

/// The diagnosis in plain words, from the measured figures.
fn hsh_verdict(d: &HshDiagnosis, sh3_brightness: f64) -> String {
    let mut out = Vec::new();
    let gap = d.de95_sh[0] - d.de95_direct;
    if gap > 0.5 * d.de95_sh[0].max(1e-9) && d.de95_sh[0] >= INVISIBLE_DE {
        out.push(format!(
            "truncating the map to order-3 SH is most of HSH's error here (ΔE95 {:.2} with SH against {:.2} projected directly; order 5 gives {:.2}), and it makes the artwork {:.0} % {}",
            d.de95_sh[0],
            d.de95_direct,
            d.de95_sh[2],
            (sh3_brightness - 1.0).abs() * 100.0,
            if sh3_brightness >= 1.0 { "too bright" } else { "too dark" }
        ));
    } else {
        out.push(format!(
            "truncation to SH costs little here (ΔE95 {:.2} with order-3 SH, {:.2} direct)",
            d.de95_sh[0], d.de95_direct
        ));
    }
    if d.de95_direct >= INVISIBLE_DE && d.de95_direct_no_horizon < 0.5 * d.de95_direct {
        out.push(format!(
            "what remains comes from light near the horizon, where the HSH basis was never constrained by the capture (ΔE95 {:.2}, {:.2} with texels beyond 75° removed)",
            d.de95_direct, d.de95_direct_no_horizon
        ));
    } else {
        out.push(format!(
            "light near the horizon is not the cause (ΔE95 {:.2} direct, {:.2} without texels beyond 75°)",
            d.de95_direct, d.de95_direct_no_horizon
        ));
    }
    if (d.sh5_over_direct_brightness - 1.0).abs() >= 0.01 {
        out.push(format!(
            "even at order 5 the SH route's brightness is {:+.1} % off the direct projection's (truncation left over: see the normalisation check on a band-limited map)",
            (d.sh5_over_direct_brightness - 1.0) * 100.0
        ));
    }
    out.push(format!(
        "the HSH model itself (of the same surface) is {:.1} % {} than the PTM under this light",
        (d.hsh_over_ptm_brightness - 1.0).abs() * 100.0,
        if d.hsh_over_ptm_brightness >= 1.0 { "brighter" } else { "darker" }
    ));
    let mut s = out.join("; ");
    s.push('.');
    s[..1].to_uppercase() + &s[1..]
}

/// `hsh-sh` (order 3) against `hsh-direct` for `twin` (an HSH) on a positive map of degree
/// ≤ 2 in the direction, which order-3 SH holds exactly: see [`Normalisation`].
pub(super) fn normalisation(twin: &Rti, encoding: Encoding) -> Result<Normalisation, RelightError> {
    // Band-limited (degree ≤ 2 in the direction), positive: 1 + 0.4 y + 0.3 x + 0.2 x z.
    let map =
        LatLong::from_fn(128, 64, |d| DVec3::splat(1.0 + 0.4 * d.y + 0.3 * d.x + 0.2 * d.x * d.z));
    let env = Environment::Map(map);
    let frame = ArtworkFrame { right: DVec3::X, up: DVec3::Y, normal: DVec3::Z };
    let image = |method| -> Result<Vec<f32>, RelightError> {
        let o = Options::new(method, encoding, 1.0);
        let (sums, _) = relight::sums_of(twin, &env, &frame, &o)?;
        Ok(linear_image(twin, &SumGrid::single(sums), encoding))
    };
    let direct = Reference::new(image(Method::HshDirect)?, 1.0);
    let e = direct.compare(&image(Method::HshSh)?);
    Ok(Normalisation { brightness_ratio: e.brightness_ratio, rel_rmse: e.rel_rmse })
}
