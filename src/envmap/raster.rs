//! Rasterising a scene into the lat-long map of radiance seen from the artwork.
//!
//! What each fixture becomes (world directions, luminance in cd/m²):
//! - **area lights and skylight openings**: their polygon, with its luminance (uniform, or
//!   the sky's seen through the opening, CIE models of [`crate::scene::photometry`]);
//! - **track lights**: the disc of their aperture, with the luminance `I(θ, φ) / A⊥` that
//!   yields their intensity toward the artwork;
//! - **the sun, distant lights and track lights without an aperture**: sources smaller than
//!   a texel, splatted bilinearly with their exact `∫ L dω`.
//!
//! Polygons and discs are supersampled (4×4 to 16×16 per texel by their size) and then
//! scaled so that each one's `∫ L dω` equals its exact value (Van Oosterom–Strackee's solid
//! angle for uniform emitters, Gauss–Legendre quadrature for skies): energy is conserved
//! to rounding whatever the resolution, and the illuminance on the artwork converges to
//! the direct computation of [`crate::scene::lux`] as the map grows.
//!
//! Work a scene does not need is left out: texels behind the artwork's plane are never
//! visited, fixtures off, dimmed to zero, facing away or wholly behind the plane are
//! skipped (and listed in [`RasterStats::skipped`]), and the bounce runs only where a
//! surface has reflectance. The bounce is one bounce of the direct light: each surface is
//! cut into patches of about [`RasterOptions::patch_m`], each patch Lambertian with
//! luminance `ρ E / π` from the direct illuminance at its centre, drawn behind the
//! fixtures.

use std::f64::consts::{PI, TAU};

use std::sync::Arc;

use glam::{DVec2, DVec3};
use rayon::prelude::*;
use serde::Serialize;

use super::latlong::{luminance, LatLong, MapMeta};
use super::shares::{LightKey, RasterCache, RoomKey};
use crate::scene::lux::{c_plane_frame, fixture_illuminance_with};
use crate::scene::model::{Fixture, Light, Scene, Surface};
use crate::scene::photometry::{
    clip_to_halfspace, disc_fraction, polygon_irradiance, polygon_solid_angle,
    polygon_solid_integral, SkyShape, SUN_ANGULAR_RADIUS_RAD,
};

/// The map height (texels; the width is twice it) a scene is rasterised at unless asked
/// otherwise: the report's probes are 128 high, and it measures every method's error at
/// this size. The one default of every command and of the lighting pipeline.
pub const DEFAULT_HEIGHT: usize = 128;

/// Quadrature order per triangle (of the opening, subdivided toward the artwork) for a
/// sky's `∫ L dω` over an opening.
const SKY_ORDER: usize = 16;

/// The same for the direct light on a bounce patch: patches are coarse already, and 6²
/// nodes per subdivided triangle hold a smooth sky to well under 1 %.
const BOUNCE_SKY_ORDER: usize = 6;

/// How to rasterise a scene: resolution, viewpoint, bounce, and whether to skip hidden work.
#[derive(Debug, Clone)]
pub struct RasterOptions {
    /// Map height in texels; the width is twice it.
    pub height: usize,
    /// Where the map is seen from; the artwork's centre if `None`. The artwork's plane
    /// (through this point, with the artwork's normal) bounds what is seen.
    pub at: Option<DVec3>,
    /// Add one bounce of the direct light off the room's surfaces.
    pub bounce: bool,
    /// Side of a bounce patch, metres (default 0.25: a 4 m wall is 16 patches across).
    pub patch_m: f64,
    /// Visit every texel and keep emitters behind the artwork's plane: the work
    /// `rasterise` leaves out, done anyway, so that the report can measure what leaving it
    /// out saves. The map's front half is the same either way.
    pub whole_sphere: bool,
}

impl Default for RasterOptions {
    fn default() -> Self {
        Self { height: DEFAULT_HEIGHT, at: None, bounce: true, patch_m: 0.25, whole_sphere: false }
    }
}

/// A fixture the rasteriser did not draw, and why.
#[derive(Debug, Clone, Serialize)]
pub struct Skipped {
    /// The fixture's `id` in the scene file.
    pub id: String,
    /// Why, in words: "off", "dimmed to 0", "behind the artwork's plane", "faces away
    /// from the artwork", "sends no light toward the artwork" and the like.
    pub reason: &'static str,
}

/// What the rasteriser did, for the CLI and for tests that check work was left out.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RasterStats {
    /// Width of the map drawn, texels (twice the height).
    pub width: usize,
    /// Height of the map drawn, texels.
    pub height: usize,
    /// Texels in front of the artwork's plane (the only ones visited).
    pub texels_visited: usize,
    /// Fixtures drawn as polygons or discs.
    pub areas: usize,
    /// Sources splatted as smaller than a texel.
    pub splats: usize,
    /// Fixtures left out, in scene order, each with its reason.
    pub skipped: Vec<Skipped>,
    /// Patches of the bounce (0 when it did not run).
    pub bounce_patches: usize,
    /// Exact `∫ L dω` of the direct light, RGB: what the map's direct part sums to.
    pub direct_integral_rgb: DVec3,
}

/// A flat emitter: a polygon in its plane, or a disc.
enum Shape {
    Polygon { origin: DVec3, u: DVec3, v: DVec3, normal: DVec3, pts: Vec<DVec2> },
    Disc { center: DVec3, normal: DVec3, radius2: f64 },
}

impl Shape {
    fn polygon(vertices: &[DVec3], normal: DVec3) -> Self {
        let origin = vertices[0];
        let (u, _) = c_plane_frame(normal);
        let v = normal.cross(u);
        let pts = vertices
            .iter()
            .map(|q| DVec2::new((*q - origin).dot(u), (*q - origin).dot(v)))
            .collect();
        Self::Polygon { origin, u, v, normal, pts }
    }

    /// Whether the ray `p + t ω`, t > 0, meets the shape.
    fn hit(&self, p: DVec3, omega: DVec3) -> bool {
        let (point, normal) = match self {
            Self::Polygon { origin, normal, .. } => (*origin, *normal),
            Self::Disc { center, normal, .. } => (*center, *normal),
        };
        let denom = normal.dot(omega);
        if denom.abs() < 1e-300 {
            return false;
        }
        let t = normal.dot(point - p) / denom;
        if t <= 0.0 {
            return false;
        }
        let q = p + omega * t;
        match self {
            Self::Polygon { origin, u, v, pts, .. } => {
                point_in_polygon(DVec2::new((q - *origin).dot(*u), (q - *origin).dot(*v)), pts)
            }
            Self::Disc { center, radius2, .. } => (q - *center).length_squared() <= *radius2,
        }
    }
}

/// Even–odd crossing test (any simple polygon, convex or not).
fn point_in_polygon(q: DVec2, pts: &[DVec2]) -> bool {
    let mut inside = false;
    let mut j = pts.len() - 1;
    for i in 0..pts.len() {
        let (a, b) = (pts[i], pts[j]);
        if (a.y > q.y) != (b.y > q.y) && q.x < (b.x - a.x) * (q.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// An emitter with an extent: its shape, how its luminance varies, its exact `∫ L dω`,
/// and the directions (from the artwork) of its visible outline for bounding.
struct Area {
    shape: Shape,
    sky: Option<SkyShape>,
    target: DVec3,
    outline: Vec<DVec3>,
}

/// A fixture's emitters with an extent, and its points `(direction, ∫ L dω)`.
type Gathered = (Vec<Area>, Vec<(DVec3, DVec3)>);

/// One fixture's emitters seen from `p` in front of the plane with normal `n` (`n` zero:
/// the whole sphere, nothing behind a plane is left out), at unit output and white: its
/// dimming and colour scale them ([`Share`]). `Err` says why it sends nothing.
fn gather_one(f: &Fixture, p: DVec3, n: DVec3) -> Result<Gathered, &'static str> {
    let mut areas = Vec::new();
    let mut points = Vec::new();
    let whole = n == DVec3::ZERO;
    let behind = |cos: f64| !whole && cos <= 0.0;
    let clip = |poly: &[DVec3]| if whole { poly.to_vec() } else { clip_to_halfspace(poly, p, n) };
    let dirs = |poly: &[DVec3]| -> Vec<DVec3> {
        poly.iter().filter_map(|q| (*q - p).try_normalize()).collect()
    };
    let out = DVec3::ONE;
    match &f.light {
        Light::Track { position, aim, aperture_diameter_m, photometry, intensity_scale } => {
            let v = p - *position;
            let d2 = v.length_squared();
            let Some(toward_art) = v.try_normalize() else {
                return Err("at the artwork's centre");
            };
            if behind(n.dot(-toward_art)) {
                return Err("behind the artwork's plane");
            }
            let cos_theta = aim.dot(toward_art).clamp(-1.0, 1.0);
            let (c0, c90) = c_plane_frame(*aim);
            let phi = toward_art.dot(c90).atan2(toward_art.dot(c0));
            let intensity = intensity_scale * photometry.intensity_cd(cos_theta.acos(), phi);
            if intensity <= 0.0 {
                return Err("sends no light toward the artwork");
            }
            let target = out * (intensity / d2);
            let radius = 0.5 * aperture_diameter_m;
            if radius > 0.0 && cos_theta > 0.05 {
                let rim = crate::scene::model::disc_polygon(
                    *position,
                    *aim,
                    c_plane_frame(*aim).0,
                    radius,
                );
                let clipped = clip(&rim);
                areas.push(Area {
                    shape: Shape::Disc {
                        center: *position,
                        normal: *aim,
                        radius2: radius * radius,
                    },
                    sky: None,
                    target,
                    outline: dirs(&clipped),
                });
            } else {
                points.push((-toward_art, target));
            }
        }
        Light::Area { polygon, normal, luminance_nits, two_sided } => {
            if normal.dot(p - polygon[0]) <= 0.0 && !two_sided {
                return Err("faces away from the artwork");
            }
            let clipped = clip(polygon);
            if clipped.len() < 3 {
                return Err("behind the artwork's plane");
            }
            areas.push(Area {
                shape: Shape::polygon(polygon, *normal),
                sky: None,
                target: out * (luminance_nits * polygon_solid_angle(p, &clipped)),
                outline: dirs(&clipped),
            });
        }
        Light::Distant { direction, illuminance_lux } => {
            if behind(n.dot(-*direction)) {
                return Err("behind the artwork's plane");
            }
            points.push((-*direction, out * *illuminance_lux));
        }
        Light::Skylight(s) => {
            if s.normal.dot(p - s.polygon[0]) <= 0.0 {
                return Err("the artwork is not below it");
            }
            let clipped = clip(&s.polygon);
            if clipped.len() < 3 {
                return Err("behind the artwork's plane");
            }
            let shape = Shape::polygon(&s.polygon, s.normal);
            let outline = dirs(&clipped);
            if s.diffusing {
                let l = s.transmittance * s.horizontal_lux() / PI;
                let target = out * (l * polygon_solid_angle(p, &clipped));
                areas.push(Area { shape, sky: None, target, outline });
            } else {
                let rel =
                    polygon_solid_integral(p, &clipped, SKY_ORDER, |w| s.sky.relative_luminance(w));
                let target = out * (s.transmittance * s.zenith_nits * rel);
                areas.push(Area { shape, sky: Some(s.sky), target, outline });
                if let Some((sun, e_sun)) = s.sun {
                    // The part of the sun's disc seen through the opening.
                    let opening = Shape::polygon(&s.polygon, s.normal);
                    let seen = disc_fraction(sun, SUN_ANGULAR_RADIUS_RAD, |d| opening.hit(p, d));
                    if sun.y > 0.0 && !behind(n.dot(sun)) && seen > 0.0 {
                        points.push((sun, out * (s.transmittance * e_sun * seen)));
                    }
                }
            }
        }
    }
    Ok((areas, points))
}

/// One fixture's share of the map seen from one point, at unit output and white (the
/// scene's dimming and colour scale it when the shares are summed): the texels it
/// touches, each with its radiance and the fraction of the texel it covers (which the
/// bounce does not shine through), and what it counts for [`RasterStats`].
#[derive(Debug, Clone, Default)]
pub(crate) struct Share {
    /// `(texel, radiance per unit output, covered fraction)`.
    cells: Vec<(u32, DVec3, f64)>,
    areas: usize,
    splats: usize,
    /// Exact `∫ L dω` per unit output.
    integral: DVec3,
}

impl Share {
    pub(crate) fn bytes(&self) -> usize {
        std::mem::size_of::<Self>() + self.cells.len() * std::mem::size_of::<(u32, DVec3, f64)>()
    }
}

/// A fixture drawn from one point: its share, or why it sends nothing there.
pub(crate) type Drawn = Result<Share, &'static str>;

/// Draw one fixture (at unit output) into a share of `map`'s texels, seen from `p`.
fn draw(f: &Fixture, map: &LatLong, p: DVec3, n: DVec3) -> Drawn {
    let (areas, mut points) = gather_one(f, p, n)?;
    let w = map.width();
    let mut share = Share::default();
    for area in &areas {
        let cells = rasterise_area(map, area, p, n);
        let total: f64 = cells.iter().map(|c| c.2).sum();
        if total <= 0.0 {
            // Thinner than the supersampling: a point at its outline's centre.
            if let Some(c) = area.outline.iter().sum::<DVec3>().try_normalize() {
                points.push((c, area.target));
            }
            continue;
        }
        share.areas += 1;
        let scale = area.target / total;
        for (k, covered, weighted) in cells {
            let omega = map.texel_solid_angle(k / w);
            share.cells.push((k as u32, scale * (weighted / omega), covered / omega));
        }
        share.integral += area.target;
    }
    for (dir, rgb) in &points {
        for (k, wgt) in map.bilinear(*dir) {
            share.cells.push((k as u32, *rgb * (wgt / map.texel_solid_angle(k / w)), 0.0));
        }
        share.integral += *rgb;
        share.splats += 1;
    }
    Ok(share)
}

/// The texel rectangle (rows, and columns possibly wrapping) that can meet a cap of
/// angular radius `r` around unit `c`; `None` columns means all of them.
fn cap_texels(map: &LatLong, c: DVec3, r: f64) -> (std::ops::Range<usize>, Option<(isize, isize)>) {
    let (w, h) = (map.width() as f64, map.height() as f64);
    let theta = c.y.clamp(-1.0, 1.0).acos();
    let row = |t: f64| ((t / PI * h).floor().clamp(0.0, h - 1.0)) as usize;
    let rows = row(theta - r)..row(theta + r) + 1;
    if theta - r <= 0.0 || theta + r >= PI || r >= 0.5 * PI {
        return (rows, None);
    }
    let half = (r.sin() / theta.sin()).min(1.0).asin();
    let phi = (-c.x).atan2(c.z);
    let col = |a: f64| (a / TAU * w).floor() as isize;
    let (lo, hi) = (col(phi - half), col(phi + half));
    if hi - lo + 1 >= map.width() as isize {
        return (rows, None);
    }
    (rows, Some((lo, hi)))
}

/// Supersample one emitter over the texels of its bounding cap: `(texel, covered sr,
/// ∫ relative luminance dω)` for every texel it touches.
fn rasterise_area(map: &LatLong, area: &Area, p: DVec3, n: DVec3) -> Vec<(usize, f64, f64)> {
    let Some(c) = area.outline.iter().sum::<DVec3>().try_normalize() else { return Vec::new() };
    let r = area.outline.iter().map(|d| d.dot(c).clamp(-1.0, 1.0).acos()).fold(0.0, f64::max);
    let texel = PI / map.height() as f64;
    let r = r + texel; // outlines are great-arc polygons; one texel of margin for the rest
    let k = if r < 3.0 * texel {
        16
    } else if r < 10.0 * texel {
        8
    } else {
        4
    };
    let (rows, cols) = cap_texels(map, c, r);
    let w = map.width();
    let cols: Vec<usize> = match cols {
        None => (0..w).collect(),
        Some((lo, hi)) => (lo..=hi).map(|i| i.rem_euclid(w as isize) as usize).collect(),
    };
    rows.into_par_iter()
        .flat_map_iter(|j| {
            let (t0, t1) = map.row_theta(j);
            let dphi = TAU / w as f64 / k as f64;
            let subrows: Vec<(f64, f64)> = (0..k)
                .map(|b| {
                    let ta = t0 + (t1 - t0) * b as f64 / k as f64;
                    let tb = t0 + (t1 - t0) * (b + 1) as f64 / k as f64;
                    (0.5 * (ta + tb), dphi * (ta.cos() - tb.cos()))
                })
                .collect();
            let mut out = Vec::new();
            for &i in &cols {
                if !in_front(map, i, j, n) {
                    continue;
                }
                let (mut covered, mut weighted) = (0.0, 0.0);
                for &(theta, sub_omega) in &subrows {
                    for a in 0..k {
                        let phi = (i as f64 + (a as f64 + 0.5) / k as f64) * TAU / w as f64;
                        let omega = super::latlong::direction(phi / TAU, theta / PI);
                        if (n != DVec3::ZERO && n.dot(omega) <= 0.0) || !area.shape.hit(p, omega) {
                            continue;
                        }
                        covered += sub_omega;
                        weighted +=
                            sub_omega * area.sky.map_or(1.0, |s| s.relative_luminance(omega));
                    }
                }
                if covered > 0.0 {
                    out.push((j * w + i, covered, weighted));
                }
            }
            out
        })
        .collect()
}

/// Whether any of texel `(i, j)` can lie in front of the plane with normal `n`: its
/// centre is within its half-diagonal of the horizon (always, for `n` zero).
fn in_front(map: &LatLong, i: usize, j: usize, n: DVec3) -> bool {
    n.dot(map.texel_direction(i, j)) > -(1.5 * PI / map.height() as f64).sin()
}

/// Rasterise `scene` into a lat-long map seen from its artwork (or `opts.at`).
pub fn rasterise(scene: &Scene, opts: &RasterOptions) -> (LatLong, RasterStats) {
    rasterise_with(scene, opts, &mut RasterCache::default())
}

/// [`rasterise`] through `cache`: each fixture's share of the map (at unit output, so
/// that dimming, switching and colour only rescale it), its direct light on the bounce
/// patches and the room's patch table are taken from the cache where an earlier call
/// made them for the same geometry, and made and kept otherwise. The map is the same
/// either way, to the bit: the shares are summed in scene order by one path.
pub fn rasterise_with(
    scene: &Scene,
    opts: &RasterOptions,
    cache: &mut RasterCache,
) -> (LatLong, RasterStats) {
    let mut maps = rasterise_nodes(scene, std::slice::from_ref(opts), cache);
    maps.swap_remove(0)
}

/// One map per entry of `nodes` (the same scene seen from several points, as the
/// lighting pipeline's grid asks), through `cache` as [`rasterise_with`]: the parts the
/// cache lacks are drawn in parallel, the bounce's patch light is summed once for all
/// nodes, and the maps are summed from their parts in parallel. Each map equals
/// [`rasterise_with`]'s for its node, to the bit.
pub fn rasterise_nodes(
    scene: &Scene,
    nodes: &[RasterOptions],
    cache: &mut RasterCache,
) -> Vec<(LatLong, RasterStats)> {
    let normal = scene.artwork.normal;
    // Per node: an empty map of its size (the geometry `draw` reads), its point and the
    // plane's normal (zero: the whole sphere).
    let views: Vec<(LatLong, DVec3, DVec3)> = nodes
        .iter()
        .map(|o| {
            let h = o.height.max(1);
            let n = if o.whole_sphere { DVec3::ZERO } else { normal };
            (LatLong::new(2 * h, h), o.at.unwrap_or(scene.artwork.center), n)
        })
        .collect();
    // The fixtures that give light, with their keys: the bounce reads them too.
    let lit: Vec<(usize, &Fixture, LightKey)> = scene
        .fixtures
        .iter()
        .enumerate()
        .filter(|(_, f)| f.on && f.output() > 0.0)
        .map(|(i, f)| (i, f, LightKey::of(f)))
        .collect();
    // Each node's shares, by lit fixture: kept ones now, missing ones drawn in parallel.
    let mut shares: Vec<Vec<Option<Arc<Drawn>>>> = Vec::with_capacity(views.len());
    let mut missing = Vec::new();
    for (v, (map, p, n)) in views.iter().enumerate() {
        let row = lit
            .iter()
            .enumerate()
            .map(|(l, (_, _, light))| {
                let key = RasterCache::share_key(light, *p, *n, map.height());
                let found = cache.find_share(key);
                if found.is_none() {
                    missing.push((v, l, key));
                }
                found
            })
            .collect();
        shares.push(row);
    }
    let drawn: Vec<Arc<Drawn>> = missing
        .par_iter()
        .map(|&(v, l, _)| {
            let (map, p, n) = &views[v];
            Arc::new(draw(lit[l].1, map, *p, *n))
        })
        .collect();
    for ((v, l, key), d) in missing.into_iter().zip(drawn) {
        cache.keep_share(key, d.clone());
        shares[v][l] = Some(d);
    }
    // The bounce: each patch's luminance summed once from the fixtures' cached parts, then
    // per node the patches its point faces and, where any shines, its patch table.
    let bounces: Vec<Option<NodeBounce>> = {
        let mut light: Option<(f64, Vec<PatchGeom>, Vec<DVec3>)> = None;
        nodes
            .iter()
            .zip(&views)
            .map(|(o, (map, p, n))| {
                if !(o.bounce && scene.room.iter().any(|s| s.reflectance > 0.0)) {
                    return None;
                }
                if light.as_ref().is_none_or(|l| l.0 != o.patch_m) {
                    let (geoms, luminance) = patch_luminance(scene, &lit, o.patch_m, cache);
                    light = Some((o.patch_m, geoms, luminance));
                }
                let (_, geoms, all) = light.as_ref()?;
                let mut luminance = vec![DVec3::ZERO; all.len()];
                let mut shining = 0;
                for g in geoms {
                    let s = &scene.room[g.surface];
                    if !(s.reflectance > 0.0 && g.normal.dot(*p - s.corner) > 0.0) {
                        continue;
                    }
                    let k = g.offset..g.offset + g.nu * g.nv;
                    luminance[k.clone()].copy_from_slice(&all[k.clone()]);
                    if all[k].iter().any(|l| *l != DVec3::ZERO) {
                        shining += g.nu * g.nv;
                    }
                }
                if shining == 0 {
                    return None;
                }
                let room = RoomKey::of(scene, o.patch_m);
                let table = cache
                    .table(&room, *p, *n, map.height(), || patch_table(scene, geoms, map, *p, *n));
                Some(NodeBounce { shining, luminance, table })
            })
            .collect()
    };
    let visited: Vec<usize> = views
        .iter()
        .map(|(map, _, n)| {
            cache.visited(*n, map.height(), || {
                let (w, h) = (map.width(), map.height());
                (0..h).map(|j| (0..w).filter(|&i| in_front(map, i, j, *n)).count()).sum()
            })
        })
        .collect();
    views
        .into_par_iter()
        .zip(shares)
        .zip(bounces)
        .zip(visited)
        .map(|((((map, _, _), shares), bounce), visited)| {
            compose(scene, &lit, map, &shares, bounce, visited)
        })
        .collect()
}

/// One node's bounce, as [`compose`] adds it: the patches that shine, each patch's
/// luminance (zero on surfaces the node's point does not face) and the room's patch table
/// from the point.
struct NodeBounce {
    shining: usize,
    luminance: Vec<DVec3>,
    table: Arc<PatchTable>,
}

/// One node's map summed from its parts: the lit fixtures' shares (`shares`, by `lit`)
/// scaled by their output and colour, then the bounce behind what they cover.
fn compose(
    scene: &Scene,
    lit: &[(usize, &Fixture, LightKey)],
    mut map: LatLong,
    shares: &[Option<Arc<Drawn>>],
    bounce: Option<NodeBounce>,
    visited: usize,
) -> (LatLong, RasterStats) {
    let (w, h) = (map.width(), map.height());
    let mut acc = vec![DVec3::ZERO; w * h];
    let mut cover = vec![0.0f64; w * h];
    let mut stats =
        RasterStats { width: w, height: h, texels_visited: visited, ..Default::default() };
    let mut next = lit.iter().zip(shares).peekable();
    for (i, f) in scene.fixtures.iter().enumerate() {
        let skip = |reason| Skipped { id: f.id.clone(), reason };
        let Some(((_, _, _), drawn)) = next.next_if(|((at, _, _), _)| *at == i) else {
            stats.skipped.push(skip(if f.on { "dimmed to 0" } else { "off" }));
            continue;
        };
        match drawn.as_deref() {
            None => stats.skipped.push(skip("not drawn")),
            Some(Err(reason)) => stats.skipped.push(skip(reason)),
            Some(Ok(share)) => {
                let out = f.output() * f.color;
                for &(k, v, c) in &share.cells {
                    acc[k as usize] += out * v;
                    cover[k as usize] += c;
                }
                stats.areas += share.areas;
                stats.splats += share.splats;
                stats.direct_integral_rgb += out * share.integral;
            }
        }
    }
    if let Some(b) = bounce {
        gather_bounce(&map, &b.luminance, &b.table, &cover, &mut acc);
        stats.bounce_patches = b.shining;
    }
    for (t, a) in map.texels_mut().iter_mut().zip(&acc) {
        *t = a.as_vec3();
    }
    map.meta = MapMeta {
        artwork_normal: Some(scene.artwork.normal),
        capture_width_rad: scene.artwork.capture_angular_width_rad,
    };
    (map, stats)
}

/// The room cut into patches of about `patch_m` (surfaces without a normal left out):
/// each surface's index in the room, its normal, its patches across each edge and the
/// index of its first patch among all of them; and the count of all.
fn patch_geometry(scene: &Scene, patch_m: f64) -> (Vec<PatchGeom>, usize) {
    let count = |edge: DVec3| ((edge.length() / patch_m.max(1e-3)).ceil() as usize).clamp(1, 64);
    let mut offset = 0;
    let geoms = scene
        .room
        .iter()
        .enumerate()
        .filter_map(|(surface, s)| {
            let normal = s.edge_u.cross(s.edge_v).try_normalize()?;
            let (nu, nv) = (count(s.edge_u), count(s.edge_v));
            let g = PatchGeom { surface, normal, nu, nv, offset };
            offset += nu * nv;
            Some(g)
        })
        .collect();
    (geoms, offset)
}

/// One surface's patches ([`patch_geometry`]).
struct PatchGeom {
    surface: usize,
    normal: DVec3,
    nu: usize,
    nv: usize,
    offset: usize,
}

impl PatchGeom {
    /// The centre of patch `k` of this surface.
    fn centre(&self, s: &Surface, k: usize) -> DVec3 {
        let (a, b) = ((k % self.nu) as f64 + 0.5, (k / self.nu) as f64 + 0.5);
        s.corner + s.edge_u * (a / self.nu as f64) + s.edge_v * (b / self.nv as f64)
    }
}

/// Subsamples per texel side of the bounce's gather.
const BOUNCE_K: usize = 2;

/// The room's geometry seen from one point, the same whatever the fixtures do: per texel,
/// the patches its [`BOUNCE_K`]² subsamples see (nearest along each), each once, with the
/// solid angle of the subsamples that see it over the texel's (subsamples that see
/// nothing, or lie behind the plane, are left out).
pub(crate) struct PatchTable {
    /// Texel `t`'s patches are `seen[start[t]..start[t + 1]]`.
    start: Vec<u32>,
    /// `(patch, weight)`.
    seen: Vec<(u32, f64)>,
}

impl PatchTable {
    /// Bytes held.
    pub(crate) fn bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.start.len() * std::mem::size_of::<u32>()
            + self.seen.len() * std::mem::size_of::<(u32, f64)>()
    }

    /// The patches texel `t` sees, with their weights.
    fn of(&self, t: usize) -> &[(u32, f64)] {
        &self.seen[self.start[t] as usize..self.start[t + 1] as usize]
    }
}

fn patch_table(
    scene: &Scene,
    geoms: &[PatchGeom],
    map: &LatLong,
    p: DVec3,
    n: DVec3,
) -> PatchTable {
    let w = map.width();
    let texels: Vec<Vec<(u32, f64)>> = (0..map.height())
        .into_par_iter()
        .flat_map_iter(|j| {
            let (t0, t1) = map.row_theta(j);
            let omega_texel = map.texel_solid_angle(j);
            (0..w).map(move |i| {
                let mut cell: Vec<(u32, f64)> = Vec::new();
                if !in_front(map, i, j, n) {
                    return cell;
                }
                for b in 0..BOUNCE_K {
                    let ta = t0 + (t1 - t0) * b as f64 / BOUNCE_K as f64;
                    let tb = t0 + (t1 - t0) * (b + 1) as f64 / BOUNCE_K as f64;
                    let sub = TAU / (w * BOUNCE_K) as f64 * (ta.cos() - tb.cos());
                    for a in 0..BOUNCE_K {
                        let u = (i as f64 + (a as f64 + 0.5) / BOUNCE_K as f64) / w as f64;
                        let omega = super::latlong::direction(u, 0.5 * (ta + tb) / PI);
                        if !(n == DVec3::ZERO || n.dot(omega) > 0.0) {
                            continue;
                        }
                        let k = nearest_patch(scene, geoms, p, omega);
                        if k == u32::MAX {
                            continue;
                        }
                        match cell.iter_mut().find(|(seen, _)| *seen == k) {
                            Some(e) => e.1 += sub,
                            None => cell.push((k, sub)),
                        }
                    }
                }
                for e in &mut cell {
                    e.1 /= omega_texel;
                }
                cell
            })
        })
        .collect();
    let mut start = Vec::with_capacity(texels.len() + 1);
    start.push(0u32);
    let mut seen = Vec::with_capacity(texels.iter().map(Vec::len).sum());
    for cell in texels {
        seen.extend(cell);
        start.push(seen.len() as u32);
    }
    PatchTable { start, seen }
}

/// The direct illuminance of `f` at unit output on every patch of the reflecting surfaces
/// (0 on the others), by patch index: the same from wherever the artwork sees the room.
fn patch_illuminance(scene: &Scene, geoms: &[PatchGeom], patches: usize, f: &Fixture) -> Vec<f64> {
    let unit = Fixture { on: true, dimming: 1.0, ..f.clone() };
    let mut e = vec![0.0; patches];
    for g in geoms {
        let s = &scene.room[g.surface];
        if s.reflectance <= 0.0 {
            continue;
        }
        e[g.offset..g.offset + g.nu * g.nv].par_iter_mut().enumerate().for_each(|(k, v)| {
            *v = fixture_illuminance_with(&unit, g.centre(s, k), g.normal, BOUNCE_SKY_ORDER);
        });
    }
    e
}

/// The room's patches ([`patch_geometry`]) and each one's luminance `ρ E / π` (zero where
/// the surface does not reflect), `E` its centre's direct illuminance summed over the
/// fixtures that give light (`lit`) from their cached unit parts ([`patch_illuminance`]).
fn patch_luminance(
    scene: &Scene,
    lit: &[(usize, &Fixture, LightKey)],
    patch_m: f64,
    cache: &mut RasterCache,
) -> (Vec<PatchGeom>, Vec<DVec3>) {
    let (geoms, patches) = patch_geometry(scene, patch_m);
    let room = RoomKey::of(scene, patch_m);
    let parts: Vec<_> = lit
        .iter()
        .map(|(_, f, light)| {
            cache.patches(light, &room, || patch_illuminance(scene, &geoms, patches, f))
        })
        .collect();
    let mut luminance = vec![DVec3::ZERO; patches];
    for g in &geoms {
        let s = &scene.room[g.surface];
        if s.reflectance <= 0.0 {
            continue;
        }
        for k in g.offset..g.offset + g.nu * g.nv {
            let e: DVec3 = lit
                .iter()
                .zip(&parts)
                .map(|((_, f, _), part)| f.color * (f.output() * part[k]))
                .sum();
            luminance[k] = e * (s.reflectance / PI);
        }
    }
    (geoms, luminance)
}

/// One bounce of the lit fixtures' direct light off the room at each of `points`, on a
/// surface of unit normal `n`, lux (Rec. 709 luminance): each patch of about `patch_m` a
/// Lambertian rectangle of its luminance `ρ E / π` ([`patch_luminance`], the same patches
/// the maps' bounce gathers), by Lambert's polygon formula. A patch in the plane of the
/// point (its own surface) or facing away from it gives nothing; nothing between is taken
/// to block, which is exact in a box room (convex). The factors (the room's geometry
/// alone) are kept in `cache` for the points, so a dimming or a drag only re-weights them.
/// The calculation surfaces' bounce.
pub(crate) fn bounce_lux(
    scene: &Scene,
    points: &[DVec3],
    n: DVec3,
    patch_m: f64,
    cache: &mut RasterCache,
) -> Vec<f64> {
    if !scene.room.iter().any(|s| s.reflectance > 0.0) {
        return vec![0.0; points.len()];
    }
    let lit: Vec<(usize, &Fixture, LightKey)> = scene
        .fixtures
        .iter()
        .enumerate()
        .filter(|(_, f)| f.output() > 0.0)
        .map(|(i, f)| (i, f, LightKey::of(f)))
        .collect();
    let (geoms, luminance_rgb) = patch_luminance(scene, &lit, patch_m, cache);
    // Each reflecting patch's corners and normal, and its luminance (cd/m², Rec. 709).
    let mut quads: Vec<([DVec3; 4], DVec3)> = Vec::new();
    let mut y: Vec<f64> = Vec::new();
    for g in &geoms {
        let s = &scene.room[g.surface];
        if s.reflectance <= 0.0 {
            continue;
        }
        for k in 0..g.nu * g.nv {
            let (du, dv) = (s.edge_u / g.nu as f64, s.edge_v / g.nv as f64);
            let c = s.corner + du * (k % g.nu) as f64 + dv * (k / g.nu) as f64;
            quads.push(([c, c + du, c + du + dv, c + dv], g.normal));
            y.push(luminance(luminance_rgb[g.offset + k]));
        }
    }
    if quads.is_empty() {
        return vec![0.0; points.len()];
    }
    // A patch lights a point in front of it, not one in its plane or behind it.
    let scale = patch_m.max(1e-3);
    let form = |p: DVec3, (q, normal): &([DVec3; 4], DVec3)| {
        if normal.dot(p - q[0]) > 1e-6 * scale {
            polygon_irradiance(p, n, q)
        } else {
            0.0
        }
    };
    if points.len().saturating_mul(quads.len()) <= MAX_KEPT_FORMS {
        // The factors kept (they are the room's geometry alone), the luminances new.
        let room = RoomKey::of(scene, patch_m);
        let forms = cache.forms(&room, points, n, || {
            points
                .par_iter()
                .flat_map_iter(|&p| {
                    quads.iter().map(move |q| form(p, q) as f32).collect::<Vec<_>>()
                })
                .collect()
        });
        forms
            .par_chunks(quads.len())
            .map(|row| row.iter().zip(&y).map(|(f, y)| *f as f64 * y).sum())
            .collect()
    } else {
        points
            .par_iter()
            .map(|&p| {
                quads.iter().zip(&y).filter(|(_, y)| **y > 0.0).map(|(q, y)| y * form(p, q)).sum()
            })
            .collect()
    }
}

/// The most patch-by-point factors of a calculation surface's bounce kept in the cache
/// (4 bytes each: 32 MB; the bundled wall's floor, 640 points by 2 632 patches, is 1.7 M).
const MAX_KEPT_FORMS: usize = 8 << 20;

/// One bounce of the direct light into `acc`, behind what the fixtures `cover`: each
/// texel gathers the `luminance` of the patches it sees (`table`, the room's
/// [`PatchTable`] from the map's point), weighted by their share of its solid angle.
fn gather_bounce(
    map: &LatLong,
    luminance: &[DVec3],
    table: &PatchTable,
    cover: &[f64],
    acc: &mut [DVec3],
) {
    let w = map.width();
    let row = |(j, row): (usize, &mut [DVec3])| {
        for (i, a) in row.iter_mut().enumerate() {
            let t = j * w + i;
            let seen = table.of(t);
            if seen.is_empty() {
                continue;
            }
            let free = (1.0 - cover[t]).max(0.0);
            if free == 0.0 {
                continue;
            }
            let sum: DVec3 = seen.iter().map(|&(k, wgt)| luminance[k as usize] * wgt).sum();
            *a += sum * free;
        }
    };
    // Within the pool (the grid's nodes summed in parallel) the rows go in turn; alone, in
    // parallel.
    if rayon::current_thread_index().is_some() {
        acc.chunks_mut(w).enumerate().for_each(row);
    } else {
        acc.par_chunks_mut(w).enumerate().for_each(row);
    }
}

/// The index of the nearest surface patch along `p + t ω` (`u32::MAX` if none is hit).
fn nearest_patch(scene: &Scene, geoms: &[PatchGeom], p: DVec3, omega: DVec3) -> u32 {
    let mut best = (f64::INFINITY, u32::MAX);
    for g in geoms {
        let s = &scene.room[g.surface];
        let denom = g.normal.dot(omega);
        if denom.abs() < 1e-300 {
            continue;
        }
        let t = g.normal.dot(s.corner - p) / denom;
        if t <= 0.0 || t >= best.0 {
            continue;
        }
        let q = p + omega * t - s.corner;
        let a = q.dot(s.edge_u) / s.edge_u.length_squared();
        let b = q.dot(s.edge_v) / s.edge_v.length_squared();
        if !(0.0..=1.0).contains(&a) || !(0.0..=1.0).contains(&b) {
            continue;
        }
        let (iu, iv) = (
            ((a * g.nu as f64) as usize).min(g.nu - 1),
            ((b * g.nv as f64) as usize).min(g.nv - 1),
        );
        best = (t, (g.offset + iv * g.nu + iu) as u32);
    }
    best.1
}

/// Rec. 709 luminance of the map's illuminance on the artwork plane: lux for maps from
/// scenes.
pub fn illuminance_lux(map: &LatLong, n: DVec3) -> f64 {
    luminance(map.illuminance(n))
}
