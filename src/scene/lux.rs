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

use rayon::prelude::*;

use super::document::Conservation;
use super::exposure::{self, DaylightCount};
use super::model::{conservation_limits, Artwork, Fixture, Light, Photometry, Scene, Skylight};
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
            // The C-plane matters only to a table that varies around its axis.
            let phi = match photometry {
                Photometry::Ies(_) => {
                    let (c0, c90) = c_plane_frame(*aim);
                    dir.dot(c90).atan2(dir.dot(c0))
                }
                _ => 0.0,
            };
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

/// Illuminance at `p` (normal `n`) from skylight `s`: its sky and its sun, through the
/// glazing.
pub(crate) fn skylight_illuminance(s: &Skylight, p: DVec3, n: DVec3, sky_order: usize) -> f64 {
    if s.normal.dot(p - s.polygon[0]) <= 0.0 {
        return 0.0; // outside the room
    }
    if s.diffusing {
        // Lambertian glow of luminance τ E_h / π.
        return s.transmittance * s.horizontal_lux() / std::f64::consts::PI
            * polygon_irradiance(p, n, &s.polygon);
    }
    skylight_sky(s, p, n, sky_order) + skylight_sun(s, p, n)
}

/// The sky's part of a clear-glazed skylight's illuminance at `p`, through the glazing.
pub(crate) fn skylight_sky(s: &Skylight, p: DVec3, n: DVec3, sky_order: usize) -> f64 {
    if s.normal.dot(p - s.polygon[0]) <= 0.0 || s.zenith_nits == 0.0 {
        return 0.0;
    }
    let sky = match s.sky {
        SkyShape::Uniform => polygon_irradiance(p, n, &s.polygon),
        shape => {
            polygon_integral(p, n, &s.polygon, sky_order, |omega| shape.relative_luminance(omega))
        }
    };
    s.transmittance * s.zenith_nits * sky
}

/// The sun's part of a clear-glazed skylight's illuminance at `p`: the part of its disc
/// seen through the opening, through the glazing.
pub(crate) fn skylight_sun(s: &Skylight, p: DVec3, n: DVec3) -> f64 {
    if s.normal.dot(p - s.polygon[0]) <= 0.0 {
        return 0.0;
    }
    s.sun.map_or(0.0, |(dir, e)| {
        let cos = n.dot(dir);
        if cos <= 0.0 || dir.y <= 0.0 {
            return 0.0;
        }
        let seen =
            disc_fraction(dir, SUN_ANGULAR_RADIUS_RAD, |d| ray_hits_rectangle(p, d, &s.polygon));
        s.transmittance * e * cos * seen
    })
}

/// Whether the ray `p + t·dir`, t > 0, passes through the rectangle `r` (corners in order).
fn ray_hits_rectangle(p: DVec3, dir: DVec3, r: &[DVec3]) -> bool {
    ray_parallelogram(p, dir, r[0], r[1] - r[0], r[3] - r[0]).is_some()
}

/// Where the ray `p + t·dir`, t > 0, meets the parallelogram `corner + a·u + b·v`
/// (a, b ∈ [0, 1]), from either side: its t.
pub(crate) fn ray_parallelogram(
    p: DVec3,
    dir: DVec3,
    corner: DVec3,
    u: DVec3,
    v: DVec3,
) -> Option<f64> {
    let normal = u.cross(v);
    let denom = normal.dot(dir);
    if denom.abs() < 1e-300 {
        return None;
    }
    let t = normal.dot(corner - p) / denom;
    if t <= 0.0 {
        return None;
    }
    let q = p + dir * t - corner;
    let (a, b) = (q.dot(u) / u.length_squared(), q.dot(v) / v.length_squared());
    ((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)).then_some(t)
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
    /// Whether it gives light in this state (on, dimmed above zero).
    pub lit: bool,
    /// Daylight (a skylight or a distant light): no power, the reference colour rendering.
    pub daylight: bool,
    /// Its illuminance at the brightest point ([`LuxReport::max_at`]), lux; the fixtures'
    /// values sum to `max_lux`.
    pub max_point_lux: f64,
    /// Its UV content, µW per lumen, where known.
    pub uv_uw_per_lm: Option<f64>,
    /// Its colour rendering index Ra, where known.
    pub cri_ra: Option<f64>,
    /// Its R9 (saturated red), where known.
    pub cri_r9: Option<f64>,
}

/// A point of the artwork: where an extreme lies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArtworkPoint {
    /// Metres along the artwork's image x from its centre (to the right seen from the
    /// room; to the left for a mirrored capture, whose image x runs the other way).
    pub right_m: f64,
    /// Metres up from the artwork's centre.
    pub up_m: f64,
    /// The point in the world, metres.
    pub world_m: [f64; 3],
}

/// The annual exposure of the brightest point and how it was computed.
#[derive(Debug, Clone, Serialize)]
pub struct AnnualExposure {
    /// Illuminance × hours a year at the brightest point, lx·h: electric plus daylight
    /// (the same figure as [`LuxReport::annual_lux_hours`]).
    pub lux_hours: f64,
    /// The electric fixtures' part: their illuminance at the brightest point × the
    /// display hours, lx·h.
    pub electric_lux_hours: f64,
    /// Daylight's part, lx·h: summed over the year's display hours at the site, or its
    /// design level × the display hours where the scene has no site (`daylight` says).
    pub daylight_lux_hours: f64,
    /// Hours on display a year.
    pub display_hours_per_year: f64,
    /// How daylight was counted: `"none"` (no daylight lit), `"year"` (the sun's
    /// positions over the year at the site), `"design_level"` (no site).
    pub daylight: &'static str,
    /// The method in words, as boards and `vitrine lux` print it.
    pub method: String,
}

/// What `vitrine lux` reports: the direct illuminance on the artwork (no bounce) from
/// every fixture, on a grid, its true extremes, the annual exposure, UV and colour
/// rendering against the artwork's conservation limits, and the scene's warnings.
#[derive(Debug, Clone, Serialize)]
pub struct LuxReport {
    /// The work these figures are on (its `id`; "artwork" for a scene of one work), as
    /// `artwork_id` (BOARD.json's key for it; its `artwork` is the file).
    #[serde(rename = "artwork_id")]
    pub artwork: String,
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
    /// The lowest illuminance anywhere on the artwork, lux: found on a fine search grid
    /// (edges and corners included) and refined, so it does not depend on `grid_cols` ×
    /// `grid_rows`.
    pub min_lux: f64,
    /// Where `min_lux` lies.
    pub min_at: ArtworkPoint,
    /// The highest illuminance anywhere on the artwork, lux: the search grid's maxima, the
    /// narrow beams' axes and the points nearest to lights close to the work, each refined;
    /// what the limits are checked against.
    pub max_lux: f64,
    /// Where `max_lux` lies.
    pub max_at: ArtworkPoint,
    /// The mean illuminance over the artwork, lux: the area mean over the uniformity
    /// grid ([`Self::uniformity_grid`]).
    pub mean_lux: f64,
    /// Columns × rows of nodes (edges included) of the grid the mean and the search for
    /// the extremes use: about 2 400 nodes spaced alike on both sides.
    pub uniformity_grid: [usize; 2],
    /// E_min / E_avg (true minimum over the mean).
    pub uniformity_min_mean: f64,
    /// E_min / E_max (true extremes).
    pub uniformity_min_max: f64,
    /// Each fixture's share, in scene order; they sum to `center_lux` and `grid_lux`.
    pub per_fixture: Vec<FixtureLux>,
    /// The artwork's CIE 157:2004 responsivity category.
    pub conservation: Conservation,
    /// The category's illuminance limit, lux (50 for high and medium, 200 for low); `None`
    /// for irresponsive works.
    pub limit_lux: Option<f64>,
    /// Annual exposure of the brightest point, lx·h ([`Self::annual`] says how).
    pub annual_lux_hours: f64,
    /// The category's annual exposure limit, lx·h per year (15 000 high, 150 000 medium,
    /// 600 000 low); `None` for irresponsive works.
    pub annual_limit_lux_hours: Option<f64>,
    /// The annual exposure's parts and method.
    pub annual: AnnualExposure,
    /// The most UV a lit fixture may carry, µW/lm (the artwork's, 75 by default).
    pub uv_limit_uw_per_lm: f64,
    /// The least Ra a lit electric fixture should have (the artwork's, 90 by default).
    pub cri_floor_ra: f64,
    /// The UV of the light falling on the brightest point, µW/lm: the lit fixtures that
    /// state their UV, weighted by their lux there (CIE 157 judges the light on the
    /// object); `None` where none states it.
    pub uv_mix_uw_per_lm: Option<f64>,
    /// `uv_mix_uw_per_lm` is within the limit (or unknown).
    pub uv_passes: bool,
    /// No lit electric fixture's stated Ra is below the floor.
    pub cri_passes: bool,
    /// UV and colour rendering findings, one line each naming the fixture.
    pub flags: Vec<String>,
    /// Mistakes the scene seems to hold (a fixture outside the room, an artwork off its
    /// wall), one line each; see [`crate::scene::model::Scene::warnings`].
    pub warnings: Vec<String>,
    /// The lux limit, the annual limit and (for a responsive work) the UV limit all hold
    /// (true for an irresponsive work).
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
            // Past the lux or annual limit, or (for a responsive work) UV above its limit.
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

/// About how many nodes the search grid over the artwork has: the mean, and the search
/// for the extremes, start on it.
const SEARCH_NODES: f64 = 2400.0;

/// Columns × rows of nodes (edges and corners included) of the search grid over an
/// artwork of `width_m` × `height_m`: about [`SEARCH_NODES`], spaced alike on both sides.
pub fn search_grid(width_m: f64, height_m: f64) -> (usize, usize) {
    let aspect = (width_m / height_m).clamp(1e-3, 1e3);
    let n = |v: f64| (v.sqrt().round() as usize).clamp(9, 401);
    (n(SEARCH_NODES * aspect), n(SEARCH_NODES / aspect))
}

/// (s, t) of node (`i`, `j`) of a `cols × rows` search grid, rows from the top.
fn node(cols: usize, rows: usize, i: usize, j: usize) -> (f64, f64) {
    (i as f64 / (cols - 1) as f64 - 0.5, 0.5 - j as f64 / (rows - 1) as f64)
}

/// The lit fixtures' total illuminance over the artwork, point by point.
struct Field<'a> {
    artwork: &'a Artwork,
    /// Each lit fixture, its output, its key in the cache and the (s, t) where its own
    /// peak may be ([`fixture_seeds`]).
    lit: Vec<Lit<'a>>,
    /// Columns × rows of the search grid.
    grid: (usize, usize),
}

struct Lit<'a> {
    fixture: &'a Fixture,
    output: f64,
    key: LightKey,
    seeds: Vec<(f64, f64)>,
}

/// Points per side of the patch a start is refined on: a node either side of it at a
/// quarter of the node spacing.
const PATCH: usize = 9;

impl Field<'_> {
    fn at(&self, s: f64, t: f64) -> f64 {
        let p = self.artwork.point(s, t);
        self.lit
            .iter()
            .map(|l| l.output * unit_illuminance(l.fixture, p, self.artwork.normal, SKY_ORDER))
            .sum()
    }

    /// The extreme (`sign` 1: the maximum) around `start`: the total on a
    /// [`PATCH`]² patch of points a quarter node apart reaching a node either side of it
    /// (each fixture's unit figures there kept in `cache` under its light, so a dimming
    /// only re-weights them), its most extreme point and the vertex of the parabolas
    /// through it and its neighbours along s and t, whichever is more extreme valued
    /// with every fixture.
    fn refine(
        &self,
        start: (f64, f64),
        sign: f64,
        placement: &[DVec3],
        cache: &mut RasterCache,
    ) -> (f64, f64, f64) {
        let (cols, rows) = self.grid;
        let (qs, qt) = (0.25 / (cols - 1) as f64, 0.25 / (rows - 1) as f64);
        let half = (PATCH / 2) as f64;
        let points: Vec<(f64, f64)> = (0..PATCH * PATCH)
            .map(|k| {
                let (i, j) = ((k % PATCH) as f64 - half, (k / PATCH) as f64 - half);
                ((start.0 + i * qs).clamp(-0.5, 0.5), (start.1 + j * qt).clamp(-0.5, 0.5))
            })
            .collect();
        let a = self.artwork;
        let what = [6, start.0.to_bits(), start.1.to_bits(), qs.to_bits(), qt.to_bits()];
        let mut total = vec![0.0; points.len()];
        for l in &self.lit {
            let unit = cache.lux(&l.key, placement, &what, || {
                points
                    .iter()
                    .map(|&(s, t)| unit_illuminance(l.fixture, a.point(s, t), a.normal, SKY_ORDER))
                    .collect()
            });
            for (v, u) in total.iter_mut().zip(unit.iter()) {
                *v += l.output * u;
            }
        }
        let k = (0..total.len())
            .max_by(|&x, &y| (sign * total[x]).total_cmp(&(sign * total[y])))
            .unwrap_or(0);
        let (i, j) = (k % PATCH, k / PATCH);
        // The parabola through three points a step apart: its vertex, in steps, where it
        // curves the extreme's way.
        let vertex = |lo: f64, mid: f64, hi: f64| {
            let curve = lo - 2.0 * mid + hi;
            if sign * curve < 0.0 {
                (0.5 * (lo - hi) / curve).clamp(-0.5, 0.5)
            } else {
                0.0
            }
        };
        let ds =
            if i > 0 && i + 1 < PATCH { vertex(total[k - 1], total[k], total[k + 1]) } else { 0.0 };
        let dt = if j > 0 && j + 1 < PATCH {
            vertex(total[k - PATCH], total[k], total[k + PATCH])
        } else {
            0.0
        };
        let best = (points[k].0, points[k].1, total[k]);
        if ds == 0.0 && dt == 0.0 {
            return best;
        }
        let (s, t) = ((best.0 + ds * qs).clamp(-0.5, 0.5), (best.1 + dt * qt).clamp(-0.5, 0.5));
        let v = self.at(s, t);
        if sign * (v - best.2) > 0.0 {
            (s, t, v)
        } else {
            best
        }
    }
}

/// (s, t) of the artwork point nearest to world point `q` in the artwork's plane.
fn artwork_st(a: &Artwork, q: DVec3) -> (f64, f64) {
    let d = q - a.center;
    ((d.dot(a.right) / a.width_m).clamp(-0.5, 0.5), (d.dot(a.up) / a.height_m).clamp(-0.5, 0.5))
}

/// Where a lit fixture's own peak on the artwork may be narrower than the search grid
/// (whose nodes are `spacing_m` apart): a track light's beam axis on the artwork's plane
/// where its beam (50 %) is under four nodes across there, and for every IES table (its
/// peak may lie off the axis); and the point nearest to any track or area light closer to
/// the artwork's plane than four nodes (its 1/d² peak is about as wide as it is near), each
/// clamped into the artwork. Broader light, from floods, far panels and skylights, varies
/// little between nodes: the grid's own extremes find it.
fn fixture_seeds(a: &Artwork, f: &Fixture, spacing_m: f64) -> Vec<(f64, f64)> {
    let mut seeds = Vec::new();
    let near = |q: DVec3, seeds: &mut Vec<(f64, f64)>| {
        let d = (q - a.center).dot(a.normal);
        if d > 0.0 && d < 4.0 * spacing_m {
            seeds.push(artwork_st(a, q));
        }
    };
    match &f.light {
        Light::Track { position, aim, photometry, .. } => {
            let along = aim.dot(a.normal);
            if along < 0.0 {
                let t = (a.center - *position).dot(a.normal) / along;
                let narrow = match photometry {
                    Photometry::Beam(b) => t * b.beam_half_rad.tan() < 2.0 * spacing_m,
                    Photometry::Ies(_) => true,
                    Photometry::Isotropic(_) => false,
                };
                if narrow {
                    seeds.push(artwork_st(a, *position + *aim * t));
                }
            }
            near(*position, &mut seeds);
        }
        Light::Area { polygon, .. } => {
            near(polygon.iter().copied().sum::<DVec3>() / polygon.len().max(1) as f64, &mut seeds)
        }
        Light::Skylight(_) | Light::Distant { .. } => {}
    }
    seeds
}

/// Nodes of a `cols × rows` grid of `values` that `keep` accepts and no neighbour of
/// which is above (`sign` 1) or below (`sign` −1) it, as (s, t, value), the most extreme
/// first.
fn grid_extremes(
    values: &[f64],
    cols: usize,
    rows: usize,
    sign: f64,
    keep: impl Fn(f64) -> bool,
) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    for j in 0..rows {
        for i in 0..cols {
            let v = values[j * cols + i];
            if !keep(v) {
                continue;
            }
            let mut extreme = true;
            for (dj, di) in
                [(-1i64, -1i64), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]
            {
                let (jj, ii) = (j as i64 + dj, i as i64 + di);
                if jj < 0 || ii < 0 || jj >= rows as i64 || ii >= cols as i64 {
                    continue;
                }
                if sign * (values[jj as usize * cols + ii as usize] - v) > 0.0 {
                    extreme = false;
                    break;
                }
            }
            if extreme {
                let (s, t) = node(cols, rows, i, j);
                out.push((s, t, v));
            }
        }
    }
    out.sort_by(|a, b| (sign * b.2).total_cmp(&(sign * a.2)));
    out
}

/// How many starts of each kind the search refines at most.
const MAX_STARTS: usize = 6;

/// The true extremes of `field` over the artwork, from the search grid's `values` and
/// `candidates` (points already evaluated: the centre and the lux grid): the grid's local
/// extremes within 20 % of its best (30 % for a minimum above zero) and, for the maximum,
/// the narrow beams' axes, each refined by [`Field::refine`]. `sign` 1 gives the maximum.
fn extreme(
    field: &Field,
    values: &[f64],
    candidates: &[(f64, f64, f64)],
    sign: f64,
    placement: &[DVec3],
    cache: &mut RasterCache,
) -> (f64, f64, f64) {
    let (cols, rows) = field.grid;
    let (hs, ht) = (1.0 / (cols - 1) as f64, 1.0 / (rows - 1) as f64);
    let node_best =
        values.iter().fold(-sign * f64::INFINITY, |b, &v| if sign * (v - b) > 0.0 { v } else { b });
    let promising = |v: f64| {
        if sign > 0.0 {
            v >= 0.8 * node_best
        } else {
            node_best > 0.0 && v <= 1.3 * node_best
        }
    };
    let mut starts: Vec<(f64, f64)> = grid_extremes(values, cols, rows, sign, promising)
        .into_iter()
        .take(MAX_STARTS)
        .map(|(s, t, _)| (s, t))
        .collect();
    if sign > 0.0 {
        // The narrow beams' axes, those within a node of another start once.
        let mut seeds = 0;
        for &(s, t) in field.lit.iter().flat_map(|l| &l.seeds) {
            if seeds < MAX_STARTS
                && !starts.iter().any(|q| (q.0 - s).abs() < hs && (q.1 - t).abs() < ht)
            {
                starts.push((s, t));
                seeds += 1;
            }
        }
    }
    // The grid's own most extreme node is a candidate too (a minimum of zero there needs
    // no refining).
    let node_at = values.iter().position(|&v| v == node_best).map(|k| {
        let (s, t) = node(cols, rows, k % cols, k / cols);
        (s, t, node_best)
    });
    let best = candidates
        .iter()
        .copied()
        .chain(node_at)
        .fold(None, |b: Option<(f64, f64, f64)>, c| match b {
            Some(b) if sign * (b.2 - c.2) >= 0.0 => Some(b),
            _ => Some(c),
        })
        .unwrap_or((0.0, 0.0, field.at(0.0, 0.0)));
    starts
        .into_iter()
        .map(|start| field.refine(start, sign, placement, cache))
        .fold(best, |b, c| if sign * (c.2 - b.2) > 0.0 { c } else { b })
}

/// The lux figures of `scene` (with `preset` applied, named in the report) on a grid of
/// `cols × rows` points over its artwork: centre, true minimum and maximum, mean,
/// uniformity, the annual exposure, UV and colour rendering and the CIE 157 verdict.
pub fn lux_report(scene: &Scene, preset: Option<&str>, cols: usize, rows: usize) -> LuxReport {
    lux_report_with(scene, preset, cols, rows, &mut RasterCache::default())
}

/// [`lux_report`] through `cache`: each fixture's illuminance at unit output on the
/// centre, its lux grid, the search grid and the patches around the extremes (and a
/// skylight's year at the brightest point) is kept there under its light and the
/// artwork's placement, so that dimming or switching a fixture only rescales it and a
/// move recomputes the moved fixture alone (the app's lighting thread keeps one cache for
/// this and the maps). The figures are the same either way, to the bit.
pub fn lux_report_with(
    scene: &Scene,
    preset: Option<&str>,
    cols: usize,
    rows: usize,
    cache: &mut RasterCache,
) -> LuxReport {
    let a = &scene.artwork;
    let (cols, rows) = (cols.max(1), rows.max(1));
    let cell = |r: usize, c: usize| {
        ((c as f64 + 0.5) / cols as f64 - 0.5, 0.5 - (r as f64 + 0.5) / rows as f64)
    };
    let points: Vec<DVec3> = (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (r, c)))
        .map(|(r, c)| {
            let (s, t) = cell(r, c);
            a.point(s, t)
        })
        .collect();
    let search = search_grid(a.width_m, a.height_m);
    let nodes: Vec<DVec3> = (0..search.1)
        .flat_map(|j| (0..search.0).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (s, t) = node(search.0, search.1, i, j);
            a.point(s, t)
        })
        .collect();
    // The artwork's placement: its points are affine in (s, t).
    let placement = [a.point(0.0, 0.0), a.point(1.0, 0.0), a.point(0.0, 1.0), a.normal];
    let mut search_values = vec![0.0; nodes.len()];
    let spacing_m = (a.width_m / (search.0 - 1) as f64).max(a.height_m / (search.1 - 1) as f64);
    let mut lit = Vec::new();
    let mut per_fixture: Vec<FixtureLux> = Vec::with_capacity(scene.fixtures.len());
    for f in &scene.fixtures {
        let out = f.output();
        let key = LightKey::of(f);
        let (center_lux, grid_lux) = if out == 0.0 {
            (0.0, vec![0.0; points.len()])
        } else {
            let unit = cache.lux(&key, &placement, &[0, cols as u64, rows as u64], || {
                std::iter::once(a.center)
                    .chain(points.iter().copied())
                    .map(|p| unit_illuminance(f, p, a.normal, SKY_ORDER))
                    .collect()
            });
            let on_nodes =
                cache.lux(&key, &placement, &[1, search.0 as u64, search.1 as u64], || {
                    nodes.par_iter().map(|&p| unit_illuminance(f, p, a.normal, SKY_ORDER)).collect()
                });
            for (v, u) in search_values.iter_mut().zip(on_nodes.iter()) {
                *v += out * u;
            }
            lit.push(Lit { fixture: f, output: out, key, seeds: fixture_seeds(a, f, spacing_m) });
            (out * unit[0], unit[1..].iter().map(|u| out * u).collect())
        };
        per_fixture.push(FixtureLux {
            id: f.id.clone(),
            name: f.name.clone(),
            center_lux,
            grid_lux,
            lit: out > 0.0,
            daylight: f.light.is_daylight(),
            max_point_lux: 0.0,
            uv_uw_per_lm: f.quality.uv_uw_per_lm,
            cri_ra: f.quality.cri_ra,
            cri_r9: f.quality.cri_r9,
        });
    }
    let grid: Vec<f64> =
        (0..points.len()).map(|i| per_fixture.iter().map(|f| f.grid_lux[i]).sum()).collect();
    let center_lux: f64 = per_fixture.iter().map(|f| f.center_lux).sum();

    // The true extremes: every value already computed is a candidate, the search grid's
    // local extremes and the fixtures' own peaks are refined.
    let field = Field { artwork: a, lit, grid: search };
    let candidates: Vec<(f64, f64, f64)> = std::iter::once((0.0, 0.0, center_lux))
        .chain((0..rows).flat_map(|r| (0..cols).map(move |c| (r, c))).map(|(r, c)| {
            let (s, t) = cell(r, c);
            (s, t, grid[r * cols + c])
        }))
        .collect();
    let (max_s, max_t, max) = extreme(&field, &search_values, &candidates, 1.0, &placement, cache);
    let (min_s, min_t, min) = extreme(&field, &search_values, &candidates, -1.0, &placement, cache);
    let at = |s: f64, t: f64| ArtworkPoint {
        right_m: s * a.width_m,
        up_m: t * a.height_m,
        world_m: a.point(s, t).to_array(),
    };
    let p_max = a.point(max_s, max_t);
    for (fx, f) in per_fixture.iter_mut().zip(&scene.fixtures) {
        let out = f.output();
        if out > 0.0 {
            fx.max_point_lux = out * unit_illuminance(f, p_max, a.normal, SKY_ORDER);
        }
    }

    // The area mean over the search grid (trapezoid weights: edges half, corners a
    // quarter).
    let weight = |k: usize, n: usize| if k == 0 || k + 1 == n { 0.5 } else { 1.0 };
    let (mut sum, mut wsum) = (0.0, 0.0);
    for j in 0..search.1 {
        for i in 0..search.0 {
            let w = weight(i, search.0) * weight(j, search.1);
            sum += w * search_values[j * search.0 + i];
            wsum += w;
        }
    }
    let mean = sum / wsum;
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };

    let annual = annual_exposure(scene, &per_fixture, p_max, &placement, cache);
    let (uv_mix, uv_passes, cri_passes, flags) = quality_checks(scene, &per_fixture);
    let limits = conservation_limits(a.conservation);
    // UV fails a responsive work; an irresponsive one has no limit from light.
    let passes =
        limits.is_none_or(|(lux, hours)| uv_passes && max <= lux && annual.lux_hours <= hours);
    LuxReport {
        artwork: a.id.clone(),
        scene: scene.name.clone(),
        preset: preset.map(str::to_string),
        center_lux,
        grid_cols: cols,
        grid_rows: rows,
        grid_lux: grid,
        min_lux: min,
        min_at: at(min_s, min_t),
        max_lux: max,
        max_at: at(max_s, max_t),
        mean_lux: mean,
        uniformity_grid: [search.0, search.1],
        uniformity_min_mean: ratio(min, mean),
        uniformity_min_max: ratio(min, max),
        per_fixture,
        conservation: a.conservation,
        limit_lux: limits.map(|l| l.0),
        annual_lux_hours: annual.lux_hours,
        annual_limit_lux_hours: limits.map(|l| l.1),
        annual,
        uv_limit_uw_per_lm: a.uv_limit_uw_per_lm,
        cri_floor_ra: a.cri_floor_ra,
        uv_mix_uw_per_lm: uv_mix,
        uv_passes,
        cri_passes,
        flags,
        warnings: scene.warnings.clone(),
        passes,
    }
}

/// The annual exposure at the brightest point `p_max`, the fixtures' shares there given
/// by `per_fixture`: electric light × display hours, daylight over the year at the site
/// ([`crate::scene::exposure`]) or at its design level where there is no site.
fn annual_exposure(
    scene: &Scene,
    per_fixture: &[FixtureLux],
    p_max: DVec3,
    placement: &[DVec3],
    cache: &mut RasterCache,
) -> AnnualExposure {
    let a = &scene.artwork;
    let hours = a.display_hours_per_year;
    let (mut electric, mut daylight, mut any_daylight, mut summed) = (0.0, 0.0, false, false);
    let electric_lit = scene.fixtures.iter().any(|f| f.output() > 0.0 && !f.light.is_daylight());
    for (f, fx) in scene.fixtures.iter().zip(per_fixture) {
        let out = f.output();
        if out == 0.0 {
            continue;
        }
        if !f.light.is_daylight() {
            electric += fx.max_point_lux * hours;
            continue;
        }
        any_daylight = true;
        daylight += match (&f.light, &scene.site) {
            (Light::Skylight(sky), Some(site)) => {
                let at: Vec<DVec3> = placement.iter().copied().chain([p_max, site.north]).collect();
                let what =
                    [2, hours.to_bits(), site.latitude_deg.to_bits(), site.longitude_deg.to_bits()];
                let year = cache.lux(&LightKey::of(f), &at, &what, || {
                    vec![exposure::skylight_year_lux_hours(sky, p_max, a.normal, site, hours)]
                });
                summed = true;
                out * year[0]
            }
            _ => fx.max_point_lux * hours,
        };
    }
    let count = match (&scene.site, any_daylight, summed) {
        (_, false, _) => DaylightCount::None,
        (Some(site), true, true) => DaylightCount::Year(*site),
        // No site, or only distant lights (which have no site model).
        _ => DaylightCount::DesignLevel,
    };
    AnnualExposure {
        lux_hours: electric + daylight,
        electric_lux_hours: electric,
        daylight_lux_hours: daylight,
        display_hours_per_year: hours,
        daylight: match count {
            DaylightCount::None => "none",
            DaylightCount::Year(_) => "year",
            DaylightCount::DesignLevel => "design_level",
        },
        method: count.describe(hours, electric_lit),
    }
}

/// The UV and colour rendering checks of the lit fixtures against the artwork's limit and
/// floor, `per_fixture` giving each one's light at the brightest point: (the UV of the
/// mix falling there, µW/lm, over the fixtures that state theirs, weighted by their lux
/// there; whether it is within the limit; whether every Ra is at the floor; one line per
/// finding: each fixture above the UV limit, daylight without a stated UV, each Ra below
/// the floor).
fn quality_checks(
    scene: &Scene,
    per_fixture: &[FixtureLux],
) -> (Option<f64>, bool, bool, Vec<String>) {
    let a = &scene.artwork;
    let (mut cri_ok, mut flags) = (true, Vec::new());
    let (mut uv_lux, mut lux) = (0.0, 0.0);
    for (f, fx) in scene.fixtures.iter().zip(per_fixture) {
        if f.output() <= 0.0 {
            continue;
        }
        match f.quality.uv_uw_per_lm {
            Some(uv) => {
                uv_lux += uv * fx.max_point_lux;
                lux += fx.max_point_lux;
                if uv > a.uv_limit_uw_per_lm {
                    flags.push(format!(
                        "{}: UV {} µW/lm, above the {} µW/lm limit: filter it or choose a \
                         source without UV",
                        f.id,
                        figure(uv),
                        figure(a.uv_limit_uw_per_lm)
                    ));
                }
            }
            None if f.light.is_daylight() => flags.push(format!(
                "{}: UV not stated; daylight through glazing without a UV filter carries \
                 hundreds of µW/lm: state the glazing's figure (uv_uw_per_lm)",
                f.id
            )),
            None => {}
        }
        if f.light.is_daylight() {
            continue; // daylight is the reference colour rendering
        }
        if let Some(ra) = f.quality.cri_ra.filter(|&ra| ra < a.cri_floor_ra) {
            cri_ok = false;
            flags.push(format!(
                "{}: colour rendering Ra {}, below the floor of {}: colours on the work will \
                 look off",
                f.id,
                figure(ra),
                figure(a.cri_floor_ra)
            ));
        }
    }
    let mix = (lux > 0.0).then(|| uv_lux / lux);
    let uv_ok = mix.is_none_or(|m| m <= a.uv_limit_uw_per_lm);
    let stating = scene
        .fixtures
        .iter()
        .filter(|f| f.output() > 0.0 && f.quality.uv_uw_per_lm.is_some())
        .count();
    // (With one fixture stating its UV, its own line says it all.)
    if let Some(m) = mix.filter(|_| !uv_ok && stating > 1) {
        flags.push(format!(
            "the light on the work's brightest point carries {} µW/lm of UV, above the {} \
             µW/lm limit",
            figure(m),
            figure(a.uv_limit_uw_per_lm)
        ));
    }
    (mix, uv_ok, cri_ok, flags)
}

/// `v` with its sign and `decimals` decimals ("+0.335", "-0.400"), a value that rounds to
/// zero unsigned-negative: "+0.000", never "-0.000".
pub fn signed(v: f64, decimals: usize) -> String {
    let s = format!("{v:+.decimals$}");
    if s[1..].chars().all(|c| c == '0' || c == '.') {
        format!("{:+.decimals$}", 0.0)
    } else {
        s
    }
}

/// `v` with any −0.0 (a cross product's, an empty sum's) made 0.0, for files people read.
pub fn signed_zero_dropped(v: DVec3) -> [f64; 3] {
    (v + DVec3::ZERO).to_array()
}

/// A figure at the precision it is read at: whole above 100, one decimal below, no
/// signed zero.
pub fn figure(v: f64) -> String {
    let s = if v.abs() >= 100.0 { format!("{v:.0}") } else { format!("{v:.1}") };
    let s = s.strip_suffix(".0").map(str::to_string).unwrap_or(s);
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        "0".to_string()
    } else {
        s
    }
}

/// A report shown in `units` ([`crate::units::Units`]): `vitrine lux --units`. Its
/// `Display` is the report's text in those units; the report's own `Display` is metric.
pub struct InUnits<'a, T>(pub &'a T, pub crate::units::Units);

impl std::fmt::Display for LuxReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.write_in(f, crate::units::Units::Metric)
    }
}

impl std::fmt::Display for InUnits<'_, LuxReport> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.write_in(f, self.1)
    }
}

impl LuxReport {
    /// The report's text, its figures in `u`.
    fn write_in(
        &self,
        f: &mut std::fmt::Formatter<'_>,
        u: crate::units::Units,
    ) -> std::fmt::Result {
        use crate::units::Units;
        // Foot-candles are about a tenth of lux: one more decimal keeps the precision.
        let d = if u == Units::Us { 2 } else { 1 };
        let e = |lux: f64| u.illuminance(lux);
        let lx = u.lux_unit();
        writeln!(
            f,
            "{}{} — direct illuminance on the artwork (no bounce)",
            self.scene,
            self.preset.as_ref().map_or(String::new(), |p| format!(", preset {p}"))
        )?;
        writeln!(f, "centre      {:.d$} {lx}", e(self.center_lux))?;
        for fx in &self.per_fixture {
            let mut notes = Vec::new();
            notes.push(match fx.uv_uw_per_lm {
                Some(uv) => format!("UV {} µW/lm", figure(uv)),
                None => "UV not stated".to_string(),
            });
            notes.push(match (fx.cri_ra, fx.cri_r9) {
                (Some(ra), Some(r9)) => format!("Ra {} R9 {}", figure(ra), figure(r9)),
                (Some(ra), None) => format!("Ra {}", figure(ra)),
                _ => "Ra not stated".to_string(),
            });
            writeln!(f, "  {:<24} {:>9.d$} {lx}   {}", fx.id, e(fx.center_lux), notes.join(", "))?;
        }
        writeln!(
            f,
            "grid {} × {} at cell centres, {lx} (rows from the top):",
            self.grid_cols, self.grid_rows
        )?;
        for r in self.grid_lux.chunks(self.grid_cols.max(1)) {
            writeln!(
                f,
                "  {}",
                r.iter().map(|v| format!("{:8.d$}", e(*v))).collect::<Vec<_>>().join(" ")
            )?;
        }
        let m = u.length_unit();
        let place = |p: &ArtworkPoint| {
            format!(
                "{} {m} right, {} {m} up of the centre",
                signed(u.length(p.right_m), 3),
                signed(u.length(p.up_m), 3)
            )
        };
        writeln!(f, "max  {:.d$} {lx} at {}", e(self.max_lux), place(&self.max_at))?;
        writeln!(f, "min  {:.d$} {lx} at {}", e(self.min_lux), place(&self.min_at))?;
        writeln!(
            f,
            "mean {:.d$} {lx} over a {} × {} grid (edges included); uniformity Emin/Eavg {:.3}, \
             Emin/Emax {:.3}",
            e(self.mean_lux),
            self.uniformity_grid[0],
            self.uniformity_grid[1],
            self.uniformity_min_mean,
            self.uniformity_min_max
        )?;
        let xh = u.exposure_unit();
        writeln!(
            f,
            "annual exposure {} {xh} ({})",
            thousands(e(self.annual_lux_hours)),
            self.annual.method
        )?;
        writeln!(
            f,
            "UV limit {} µW/lm: {}; colour rendering floor Ra {}: {}",
            figure(self.uv_limit_uw_per_lm),
            if self.uv_passes { "met" } else { "NOT MET" },
            figure(self.cri_floor_ra),
            if self.cri_passes { "met" } else { "NOT MET" }
        )?;
        for line in &self.flags {
            writeln!(f, "  {line}")?;
        }
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        match (self.limit_lux, self.annual_limit_lux_hours) {
            (Some(l), Some(h)) => write!(
                f,
                "CIE 157 {} responsivity: max {:.d$} {lx} against {}, {} {xh} a year against \
                 {} — {}",
                category_words(self.conservation),
                e(self.max_lux),
                u.limit(l),
                thousands(e(self.annual_lux_hours)),
                match u {
                    Units::Metric => thousands(h),
                    Units::Us => format!("{} fc·h ({} lx·h)", thousands(e(h)), thousands(h)),
                },
                if self.passes { "PASS" } else { "FAIL" }
            ),
            _ => write!(
                f,
                "CIE 157 irresponsive: {} {xh} a year, no limit — {}",
                thousands(e(self.annual_lux_hours)),
                if self.passes { "PASS" } else { "FAIL (UV)" }
            ),
        }
    }
}

/// The lux figures of a whole scene: the selected work's at the top (as for a scene of
/// one work), every work's (`artworks`), and every calculation surface's.
#[derive(Debug, Clone, Serialize)]
pub struct SceneLux {
    /// The selected work's figures.
    #[serde(flatten)]
    pub selected: LuxReport,
    /// Each work's figures, in the file's order (only the selected one where a command was
    /// told one).
    pub artworks: Vec<ArtworkLux>,
    /// Each calculation surface's figures, in the file's order.
    pub surfaces: Vec<SurfaceLux>,
}

/// One work's figures in [`SceneLux::artworks`].
#[derive(Debug, Clone, Serialize)]
pub struct ArtworkLux {
    /// The work's id.
    pub id: String,
    /// Its figures.
    #[serde(flatten)]
    pub lux: LuxReport,
}

/// The illuminance over a calculation surface ([`crate::scene::model::CalcSurface`]).
#[derive(Debug, Clone, Serialize)]
pub struct SurfaceLux {
    /// The surface's name.
    pub name: String,
    /// Grid points along `edge_u_m` (columns).
    pub cols: usize,
    /// Grid points along `edge_v_m` (rows).
    pub rows: usize,
    /// The surface's corner, metres.
    pub corner_m: [f64; 3],
    /// Its first edge, metres: the columns run along it.
    pub edge_u_m: [f64; 3],
    /// Its second edge, metres: the rows.
    pub edge_v_m: [f64; 3],
    /// The normal the illuminance is on.
    pub normal: [f64; 3],
    /// Illuminance at each cell's centre, lx: direct plus bounce, rows in turn (row `j`,
    /// column `i` at `j × cols + i`; cell centre `corner + edge_u (i + ½)/cols + edge_v
    /// (j + ½)/rows`).
    pub grid_lux: Vec<f64>,
    /// The direct part of `grid_lux`, lx.
    pub direct_lux: Vec<f64>,
    /// Whether a bounce off the room is included (the room reflects).
    pub bounce: bool,
    /// The least of the grid, lx.
    pub min_lux: f64,
    /// The mean of the grid (the area mean by cell centres), lx.
    pub mean_lux: f64,
    /// The greatest of the grid, lx.
    pub max_lux: f64,
    /// Uniformity U0 = Emin / Emean (0 where the mean is 0).
    pub uniformity_min_mean: f64,
    /// Emin / Emax (0 where the maximum is 0).
    pub uniformity_min_max: f64,
}

/// Side of the room's patches for a surface's bounce, metres: the maps' default.
const SURFACE_PATCH_M: f64 = 0.25;

/// The figures of calculation surface `s` of `scene`: every fixture's direct light at each
/// grid point (kept in `cache` at unit output, so a dimming rescales it) and one bounce
/// off the room ([`crate::envmap::raster`]'s patches, each a Lambertian rectangle).
pub fn surface_lux(
    scene: &Scene,
    s: &crate::scene::model::CalcSurface,
    cache: &mut RasterCache,
) -> SurfaceLux {
    let points = s.points();
    let placement = [s.corner, s.edge_u, s.edge_v, s.normal];
    let mut direct = vec![0.0; points.len()];
    for f in &scene.fixtures {
        let out = f.output();
        if out == 0.0 {
            continue;
        }
        let unit =
            cache.lux(&LightKey::of(f), &placement, &[7, s.cols as u64, s.rows as u64], || {
                points.par_iter().map(|&p| unit_illuminance(f, p, s.normal, SKY_ORDER)).collect()
            });
        for (d, u) in direct.iter_mut().zip(unit.iter()) {
            *d += out * u;
        }
    }
    let bounce =
        crate::envmap::raster::bounce_lux(scene, &points, s.normal, SURFACE_PATCH_M, cache);
    let grid: Vec<f64> = direct.iter().zip(&bounce).map(|(d, b)| d + b).collect();
    let min = grid.iter().copied().fold(f64::INFINITY, f64::min);
    let max = grid.iter().copied().fold(0.0, f64::max);
    let mean = grid.iter().sum::<f64>() / grid.len() as f64;
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    SurfaceLux {
        name: s.name.clone(),
        cols: s.cols,
        rows: s.rows,
        corner_m: signed_zero_dropped(s.corner),
        edge_u_m: signed_zero_dropped(s.edge_u),
        edge_v_m: signed_zero_dropped(s.edge_v),
        normal: signed_zero_dropped(s.normal),
        grid_lux: grid,
        direct_lux: direct,
        bounce: scene.room.iter().any(|r| r.reflectance > 0.0),
        min_lux: min,
        mean_lux: mean,
        max_lux: max,
        uniformity_min_mean: ratio(min, mean),
        uniformity_min_max: ratio(min, max),
    }
}

/// The lux figures of `scene` (`preset` applied, named in the reports): its selected
/// work's, each work's where `every_work` (else the selected one's alone), and each
/// calculation surface's, through one `cache`.
pub fn scene_lux_with(
    scene: &Scene,
    preset: Option<&str>,
    cols: usize,
    rows: usize,
    every_work: bool,
    cache: &mut RasterCache,
) -> SceneLux {
    let selected = lux_report_with(scene, preset, cols, rows, cache);
    let artworks = if every_work && scene.artworks.len() > 1 {
        (0..scene.artworks.len())
            .map(|i| {
                let lux = if i == scene.selected {
                    selected.clone()
                } else {
                    lux_report_with(&scene.with_artwork_index(i), preset, cols, rows, cache)
                };
                ArtworkLux { id: lux.artwork.clone(), lux }
            })
            .collect()
    } else {
        vec![ArtworkLux { id: selected.artwork.clone(), lux: selected.clone() }]
    };
    let surfaces = scene.surfaces.iter().map(|s| surface_lux(scene, s, cache)).collect();
    SceneLux { selected, artworks, surfaces }
}

impl std::fmt::Display for SurfaceLux {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.write_in(f, crate::units::Units::Metric)
    }
}

impl std::fmt::Display for InUnits<'_, SurfaceLux> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.write_in(f, self.1)
    }
}

impl SurfaceLux {
    /// The surface's line, its figures in `u`.
    fn write_in(
        &self,
        f: &mut std::fmt::Formatter<'_>,
        u: crate::units::Units,
    ) -> std::fmt::Result {
        write!(
            f,
            "surface '{}': {} × {} points, {} — min {}, mean {}, max {}; uniformity \
             Emin/Emean {:.2}, Emin/Emax {:.2}",
            self.name,
            self.cols,
            self.rows,
            if self.bounce { "direct and one bounce" } else { "direct" },
            u.lux(self.min_lux),
            u.lux(self.mean_lux),
            u.lux(self.max_lux),
            self.uniformity_min_mean,
            self.uniformity_min_max
        )
    }
}

impl std::fmt::Display for SceneLux {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.write_in(f, crate::units::Units::Metric)
    }
}

impl std::fmt::Display for InUnits<'_, SceneLux> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.write_in(f, self.1)
    }
}

impl SceneLux {
    /// Every work's report and every surface's line, in `u`.
    fn write_in(
        &self,
        f: &mut std::fmt::Formatter<'_>,
        u: crate::units::Units,
    ) -> std::fmt::Result {
        if self.artworks.len() > 1 {
            for (k, a) in self.artworks.iter().enumerate() {
                if k > 0 {
                    writeln!(f)?;
                }
                writeln!(f, "── artwork '{}' ──", a.id)?;
                a.lux.write_in(f, u)?;
                writeln!(f)?;
            }
            let fails: Vec<&str> =
                self.artworks.iter().filter(|a| !a.lux.passes).map(|a| a.id.as_str()).collect();
            write!(
                f,
                "\n{} works: {}",
                self.artworks.len(),
                if fails.is_empty() {
                    "every one passes".to_string()
                } else {
                    format!("FAIL: {}", fails.join(", "))
                }
            )?;
        } else {
            self.selected.write_in(f, u)?;
        }
        for s in &self.surfaces {
            writeln!(f)?;
            s.write_in(f, u)?;
        }
        Ok(())
    }
}

/// The category as CIE 157 names it: "low", "medium", "high".
pub fn category_words(c: Conservation) -> &'static str {
    match c {
        Conservation::High => "high",
        Conservation::Medium => "medium",
        Conservation::Low => "low",
        Conservation::None => "irresponsive",
    }
}
