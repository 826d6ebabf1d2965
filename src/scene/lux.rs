//! Illuminance at the artwork, straight from the fixtures (no environment map): the figures
//! a lighting designer checks with a lux meter, and the conservation verdict.
//!
//! - Track lights: `E = I(θ, φ) cos α / d²`, θ from the aim axis, φ the C-plane (C0 lies in
//!   the plane of the aim and world +Y, or +X for a vertical aim), α the incidence angle.
//! - Area lights and diffusing skylights: Lambert's polygon formula for uniform emitters.
//! - Clear skylights: the sky's luminance integrated over the opening by quadrature, plus
//!   the sun where its ray passes through the opening.
//! - Distant lights: `E = E⊥ cos α`.
//!
//! Light from behind the artwork's plane contributes nothing.

use glam::DVec3;
use serde::Serialize;

use super::document::Conservation;
use super::model::{conservation_limits, Fixture, Light, Scene, Skylight};
use super::photometry::{
    disc_fraction, polygon_integral, polygon_irradiance, SkyShape, SUN_ANGULAR_RADIUS_RAD,
};
use crate::envmap::shares::{LightKey, RasterCache};

/// Quadrature order per triangle of a skylight opening (Gauss–Legendre, squared), the
/// opening subdivided toward the point lit ([`super::photometry::polygon_solid_integral`]).
const SKY_ORDER: usize = 16;

/// The frame of a track light: (C0, C90) orthogonal to the aim.
pub fn c_plane_frame(aim: DVec3) -> (DVec3, DVec3) {
    let reject = |v: DVec3| (v - aim * v.dot(aim)).try_normalize();
    let c0 = reject(DVec3::Y).or_else(|| reject(DVec3::X)).unwrap_or(DVec3::Z);
    (c0, aim.cross(c0))
}

/// Illuminance (lux) at point `p` on a surface with unit normal `n` from one fixture,
/// including its on/off state and dimming.
pub fn fixture_illuminance(f: &Fixture, p: DVec3, n: DVec3) -> f64 {
    fixture_illuminance_with(f, p, n, SKY_ORDER)
}

/// [`fixture_illuminance`] with the quadrature order for clear skies given: the bounce of
/// [`crate::envmap::raster`] lights coarse patches and needs far fewer nodes.
pub fn fixture_illuminance_with(f: &Fixture, p: DVec3, n: DVec3, sky_order: usize) -> f64 {
    let out = f.output();
    if out == 0.0 {
        return 0.0;
    }
    out * unit_illuminance(f, p, n, sky_order)
}

/// [`fixture_illuminance_with`] at unit output (as if on and undimmed): what it scales.
fn unit_illuminance(f: &Fixture, p: DVec3, n: DVec3, sky_order: usize) -> f64 {
    match &f.light {
        Light::Track { position, aim, photometry, intensity_scale, .. } => {
            let v = p - *position;
            let d2 = v.length_squared();
            let Some(dir) = v.try_normalize() else { return 0.0 };
            let cos_alpha = -n.dot(dir);
            if cos_alpha <= 0.0 {
                return 0.0;
            }
            let theta = aim.dot(dir).clamp(-1.0, 1.0).acos();
            let (c0, c90) = c_plane_frame(*aim);
            let phi = dir.dot(c90).atan2(dir.dot(c0));
            intensity_scale * photometry.intensity_cd(theta, phi) * cos_alpha / d2
        }
        Light::Area { polygon, normal, luminance_nits, two_sided } => {
            let front = normal.dot(p - polygon[0]) > 0.0;
            if !front && !two_sided {
                return 0.0;
            }
            luminance_nits * polygon_irradiance(p, n, polygon)
        }
        Light::Distant { direction, illuminance_lux } => {
            illuminance_lux * (-n.dot(*direction)).max(0.0)
        }
        Light::Skylight(s) => skylight_illuminance(s, p, n, sky_order),
    }
}

fn skylight_illuminance(s: &Skylight, p: DVec3, n: DVec3, sky_order: usize) -> f64 {
    if s.normal.dot(p - s.polygon[0]) <= 0.0 {
        return 0.0; // outside the room
    }
    if s.diffusing {
        // Lambertian glow of luminance τ E_h / π.
        return s.transmittance * s.horizontal_lux() / std::f64::consts::PI
            * polygon_irradiance(p, n, &s.polygon);
    }
    let sky = match s.sky {
        SkyShape::Uniform => polygon_irradiance(p, n, &s.polygon),
        shape => {
            polygon_integral(p, n, &s.polygon, sky_order, |omega| shape.relative_luminance(omega))
        }
    };
    // The sun's disc, the part of it seen through the opening.
    let sun = s.sun.map_or(0.0, |(dir, e)| {
        let cos = n.dot(dir);
        if cos <= 0.0 || dir.y <= 0.0 {
            return 0.0;
        }
        let seen =
            disc_fraction(dir, SUN_ANGULAR_RADIUS_RAD, |d| ray_hits_rectangle(p, d, &s.polygon));
        e * cos * seen
    });
    s.transmittance * (s.zenith_nits * sky + sun)
}

/// Whether the ray `p + t·dir`, t > 0, passes through the rectangle `r` (corners in order).
fn ray_hits_rectangle(p: DVec3, dir: DVec3, r: &[DVec3]) -> bool {
    let (u, v) = (r[1] - r[0], r[3] - r[0]);
    let normal = u.cross(v);
    let denom = normal.dot(dir);
    if denom.abs() < 1e-300 {
        return false;
    }
    let t = normal.dot(r[0] - p) / denom;
    if t <= 0.0 {
        return false;
    }
    let q = p + dir * t - r[0];
    let (a, b) = (q.dot(u) / u.length_squared(), q.dot(v) / v.length_squared());
    (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)
}

/// One fixture's part of a [`LuxReport`].
#[derive(Debug, Clone, Serialize)]
pub struct FixtureLux {
    /// The fixture's `id` in the scene file.
    pub id: String,
    /// The fixture's display name.
    pub name: String,
    /// Its illuminance at the artwork's centre, lux, dimming and on/off included (0 when
    /// off).
    pub center_lux: f64,
    /// This fixture's share of the grid, same layout as [`LuxReport::grid_lux`].
    pub grid_lux: Vec<f64>,
}

/// What `vitrine lux` reports: the direct illuminance on the artwork (no bounce) from
/// every fixture, on a grid, against the artwork's conservation limits.
#[derive(Debug, Clone, Serialize)]
pub struct LuxReport {
    /// The scene's name.
    pub scene: String,
    /// The preset applied, if any.
    pub preset: Option<String>,
    /// Illuminance at the artwork's centre, lux (the default scene's full preset: about
    /// 870 lx; a paper-works gallery aims for 50).
    pub center_lux: f64,
    /// Columns of the grid over the artwork (along its x axis).
    pub grid_cols: usize,
    /// Rows of the grid (along its up axis).
    pub grid_rows: usize,
    /// Grid over the artwork at cell centres, lux, rows from the top, left to right:
    /// `grid_rows × grid_cols` values.
    pub grid_lux: Vec<f64>,
    /// Lowest illuminance over the grid and the centre, lux.
    pub min_lux: f64,
    /// Highest illuminance over the grid and the centre, lux: what the limits are
    /// checked against.
    pub max_lux: f64,
    /// Mean of the grid's values, lux.
    pub mean_lux: f64,
    /// E_min / E_avg.
    pub uniformity_min_mean: f64,
    /// E_min / E_max.
    pub uniformity_min_max: f64,
    /// Each fixture's share, in scene order; they sum to `center_lux` and `grid_lux`.
    pub per_fixture: Vec<FixtureLux>,
    /// The artwork's CIE 157 responsivity category.
    pub conservation: Conservation,
    /// The category's illuminance limit, lux (50 for high and medium, 200 for low); `None`
    /// for irresponsive works.
    pub limit_lux: Option<f64>,
    /// Annual exposure of the brightest point: max_lux × display hours.
    pub annual_lux_hours: f64,
    /// The category's annual exposure limit, lx·h per year (15 000 high, 150 000 medium,
    /// 600 000 low); `None` for irresponsive works.
    pub annual_limit_lux_hours: Option<f64>,
    /// Both the lux limit and the annual limit hold (true where there is no limit).
    pub passes: bool,
}

/// Where a lighting state stands against its conservation category's limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Below 80 % of both limits (or no limit).
    Within,
    /// Within the limits but past 80 % of one of them.
    Near,
    /// Past the lux limit or the annual limit.
    Over,
}

impl Verdict {
    /// The verdict in words, for text output: "within the limit".
    pub fn words(self) -> &'static str {
        match self {
            Self::Within => "within the limit",
            Self::Near => "near the limit",
            Self::Over => "over the limit",
        }
    }
}

impl LuxReport {
    /// Green within 80 % of the limits, amber up to them, red past either.
    pub fn verdict(&self) -> Verdict {
        let lux = self.limit_lux.map_or(0.0, |l| self.max_lux / l);
        let annual = self.annual_limit_lux_hours.map_or(0.0, |l| self.annual_lux_hours / l);
        let worst = lux.max(annual);
        if !self.passes || worst > 1.0 {
            Verdict::Over
        } else if worst > 0.8 {
            Verdict::Near
        } else {
            Verdict::Within
        }
    }
}

/// `1234567` as `1 234 567` (thin groups of three, as lx·h figures are read).
pub fn thousands(v: f64) -> String {
    let s = format!("{:.0}", v.max(0.0));
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// Total illuminance at a point of the artwork.
pub fn illuminance(scene: &Scene, p: DVec3) -> f64 {
    scene.fixtures.iter().map(|f| fixture_illuminance(f, p, scene.artwork.normal)).sum()
}

/// Columns × rows of the lux grid over the artwork unless asked otherwise (`vitrine lux`'s
/// and every board's figures).
pub const DEFAULT_GRID: (usize, usize) = (5, 3);

/// The lux figures of `scene` (with `preset` applied, named in the report) on a grid of
/// `cols × rows` points over its artwork: centre, minimum, maximum, mean, uniformity and
/// the CIE 157 verdict.
pub fn lux_report(scene: &Scene, preset: Option<&str>, cols: usize, rows: usize) -> LuxReport {
    lux_report_with(scene, preset, cols, rows, &mut RasterCache::default())
}

/// [`lux_report`] through `cache`: each fixture's illuminance at unit output on the
/// centre and the grid is kept there under its light and the artwork's placement, so
/// that dimming or switching a fixture only rescales it and a move recomputes the moved
/// fixture alone (the app's lighting thread keeps one cache for this and the maps). The
/// figures are the same either way, to the bit.
pub fn lux_report_with(
    scene: &Scene,
    preset: Option<&str>,
    cols: usize,
    rows: usize,
    cache: &mut RasterCache,
) -> LuxReport {
    let a = &scene.artwork;
    let (cols, rows) = (cols.max(1), rows.max(1));
    let points: Vec<DVec3> = (0..rows)
        .flat_map(|r| {
            let t = 0.5 - (r as f64 + 0.5) / rows as f64;
            (0..cols).map(move |c| ((c as f64 + 0.5) / cols as f64 - 0.5, t))
        })
        .map(|(s, t)| a.point(s, t))
        .collect();
    // The artwork's placement: its points are affine in (s, t).
    let placement = [a.point(0.0, 0.0), a.point(1.0, 0.0), a.point(0.0, 1.0), a.normal];
    let per_fixture: Vec<FixtureLux> = scene
        .fixtures
        .iter()
        .map(|f| {
            let out = f.output();
            let (center_lux, grid_lux) = if out == 0.0 {
                (0.0, vec![0.0; points.len()])
            } else {
                let unit = cache.lux(&LightKey::of(f), &placement, (cols, rows), || {
                    std::iter::once(a.center)
                        .chain(points.iter().copied())
                        .map(|p| unit_illuminance(f, p, a.normal, SKY_ORDER))
                        .collect()
                });
                (out * unit[0], unit[1..].iter().map(|u| out * u).collect())
            };
            FixtureLux { id: f.id.clone(), name: f.name.clone(), center_lux, grid_lux }
        })
        .collect();
    let grid: Vec<f64> =
        (0..points.len()).map(|i| per_fixture.iter().map(|f| f.grid_lux[i]).sum()).collect();
    let center_lux: f64 = per_fixture.iter().map(|f| f.center_lux).sum();
    let min = grid.iter().copied().fold(f64::INFINITY, f64::min).min(center_lux);
    let max = grid.iter().copied().fold(0.0, f64::max).max(center_lux);
    let mean = grid.iter().sum::<f64>() / grid.len() as f64;
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    let limits = conservation_limits(a.conservation);
    let annual = max * a.display_hours_per_year;
    let passes = limits.is_none_or(|(lux, hours)| max <= lux && annual <= hours);
    LuxReport {
        scene: scene.name.clone(),
        preset: preset.map(str::to_string),
        center_lux,
        grid_cols: cols,
        grid_rows: rows,
        grid_lux: grid,
        min_lux: min,
        max_lux: max,
        mean_lux: mean,
        uniformity_min_mean: ratio(min, mean),
        uniformity_min_max: ratio(min, max),
        per_fixture,
        conservation: a.conservation,
        limit_lux: limits.map(|l| l.0),
        annual_lux_hours: annual,
        annual_limit_lux_hours: limits.map(|l| l.1),
        passes,
    }
}

impl std::fmt::Display for LuxReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{}{}",
            self.scene,
            self.preset.as_ref().map_or(String::new(), |p| format!(" — preset {p}"))
        )?;
        writeln!(f, "centre      {:.1} lx", self.center_lux)?;
        for fx in &self.per_fixture {
            writeln!(f, "  {:<24} {:>9.1} lx", fx.id, fx.center_lux)?;
        }
        writeln!(f, "grid {}x{} (rows from the top):", self.grid_cols, self.grid_rows)?;
        for r in self.grid_lux.chunks(self.grid_cols) {
            writeln!(
                f,
                "  {}",
                r.iter().map(|v| format!("{v:8.1}")).collect::<Vec<_>>().join(" ")
            )?;
        }
        writeln!(
            f,
            "min / mean / max  {:.1} / {:.1} / {:.1} lx",
            self.min_lux, self.mean_lux, self.max_lux
        )?;
        writeln!(
            f,
            "uniformity  Emin/Eavg {:.3}, Emin/Emax {:.3}",
            self.uniformity_min_mean, self.uniformity_min_max
        )?;
        match (self.limit_lux, self.annual_limit_lux_hours) {
            (Some(l), Some(h)) => write!(
                f,
                "conservation {:?}: max {:.1} lx against {l} lx, {:.0} lx·h/year against {h} — {}",
                self.conservation,
                self.max_lux,
                self.annual_lux_hours,
                if self.passes { "PASS" } else { "FAIL" }
            ),
            _ => write!(f, "conservation none: {:.0} lx·h/year, no limit", self.annual_lux_hours),
        }
    }
}
