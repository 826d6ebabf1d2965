//! Directional lights from an environment map.
//!
//! # Contract
//! Every sampler partitions the map's texels into regions and returns one light per region
//! with non-zero energy:
//! - `rgb` is the region's `∫ L dω` (RGB): its illuminance at normal incidence. The lights'
//!   `rgb` therefore sum to the map's `∫ L dω` exactly (to rounding, sums in f64).
//! - `direction` is the region's luminance-weighted mean direction `∫ Y ω dω`, normalised
//!   (texel first moments are exact, see [`crate::envmap::LatLong::texel_moment`]), so the
//!   cosine-weighted sum of the lights approaches the map's illuminance on any plane as the
//!   regions shrink.
//! - `solid_angle_sr` is the region's solid angle; `angular_width_deg` the diameter of the
//!   cap of equal solid angle (for merged lights, the smallest cap holding both parts).
//!
//! The minimum-angle merge ([`merge`]) keeps both sums: it replaces the closest pair closer
//! than the capture light's angular width by one light carrying their summed `rgb` at
//! their power-weighted mean direction (Ludwig & Meyer §III-B).

pub mod median_cut;
pub mod merge;
pub mod plot;
pub mod sis;

use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::envmap::latlong::Geometry;
use crate::envmap::{luminance, LatLong};
use crate::fsutil::{self, FileError};

/// One directional light.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirLight {
    /// World, unit, toward the light.
    pub direction: DVec3,
    /// `∫ L dω` over its region, linear RGB; Y in lux for maps from scenes (a gallery
    /// spot gives a few hundred, the sun near 10⁵).
    pub rgb: DVec3,
    /// Solid angle of its region, steradians (the lights of a whole map sum to 4π; median cut
    /// of a uniform map into 256 lights gives each 4π/256 ≈ 0.049 sr).
    pub solid_angle_sr: f64,
    /// Diameter of the spherical cap of [`DirLight::solid_angle_sr`], degrees (0.049 sr is a
    /// cap 14.3° across); for merged lights, the smallest cap holding both parts.
    pub angular_width_deg: f64,
}

impl DirLight {
    /// Its illuminance on a plane with unit normal `n` (RGB).
    pub fn illuminance(&self, n: DVec3) -> DVec3 {
        self.rgb * n.dot(self.direction).max(0.0)
    }
}

/// The diameter (degrees) of the spherical cap of solid angle `omega`.
pub fn cap_width_deg(omega: f64) -> f64 {
    (2.0 * (1.0 - omega / std::f64::consts::TAU).clamp(-1.0, 1.0).acos()).to_degrees()
}

/// A region's sums, accumulated texel by texel.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct RegionSums {
    pub rgb: DVec3,
    pub moment: DVec3,
    pub solid_angle: f64,
}

impl RegionSums {
    pub fn add(&mut self, map: &LatLong, geometry: &Geometry, i: usize, j: usize) {
        let l = map.get(i, j).as_dvec3();
        let omega = geometry.solid_angle(j);
        self.solid_angle += omega;
        if l != DVec3::ZERO {
            self.rgb += l * omega;
            self.moment += geometry.moment(i, j) * luminance(l);
        }
    }

    /// The light, or `None` for a region without energy. `fallback` gives the direction
    /// used when the moment cancels (a region covering the whole sphere evenly).
    pub fn light(&self, fallback: impl FnOnce() -> DVec3) -> Option<DirLight> {
        self.light_shaped(fallback, || (self.solid_angle, cap_width_deg(self.solid_angle)))
    }

    /// [`RegionSums::light`] with the region's solid angle and width from `shape` (a
    /// [`Partition`] keeps them: they do not change with the map).
    fn light_shaped(
        &self,
        fallback: impl FnOnce() -> DVec3,
        shape: impl FnOnce() -> (f64, f64),
    ) -> Option<DirLight> {
        if luminance(self.rgb) <= 0.0 {
            return None;
        }
        let (solid_angle_sr, angular_width_deg) = shape();
        Some(DirLight {
            direction: self.moment.try_normalize().unwrap_or_else(fallback),
            rgb: self.rgb,
            solid_angle_sr,
            angular_width_deg,
        })
    }
}

/// How lights are sampled from a map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Debevec 2005, "A median cut algorithm for light probe sampling".
    MedianCut,
    /// Agarwal, Ramamoorthi, Belongie & Jensen 2003, "Structured importance sampling of
    /// environment maps".
    Sis,
}

impl crate::choice::Choice for Method {
    const ALL: &'static [Self] = &[Self::MedianCut, Self::Sis];

    fn label(self) -> &'static str {
        Self::name(self)
    }

    fn about(self) -> &'static str {
        match self {
            Self::MedianCut => "median cut (Debevec 2005): regions of equal energy",
            Self::Sis => "structured importance sampling (Agarwal et al. 2003)",
        }
    }
}

impl Method {
    /// The sampler's name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::MedianCut => "median-cut",
            Self::Sis => "sis",
        }
    }
}

/// What `vitrine sample` writes (LIGHTS.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSet {
    /// The sampler that made the lights.
    pub method: Method,
    /// Lights asked for, before the merge.
    pub count_requested: usize,
    /// Minimum angle between lights after the merge, degrees (0: no merge).
    pub min_angle_deg: f64,
    /// Normal of the plane the illuminances are given on (world, unit).
    pub normal: DVec3,
    /// The map's `∫ L dω`, RGB.
    pub map_integral_rgb: DVec3,
    /// The map's `∫ L max(0, n·ω) dω` on the plane, RGB.
    pub map_illuminance_rgb: DVec3,
    /// Its Rec. 709 luminance: lux for maps from scenes.
    pub map_illuminance_lux: f64,
    /// `Σ rgb max(0, n·direction)` over the lights, RGB.
    pub lights_illuminance_rgb: DVec3,
    /// Its Rec. 709 luminance: lux for maps from scenes. Its gap to
    /// [`LightSet::map_illuminance_lux`] is the sampling's error on this plane.
    pub lights_illuminance_lux: f64,
    /// The lights after the merge, their `rgb` summing to [`LightSet::map_integral_rgb`].
    pub lights: Vec<DirLight>,
}

/// The largest `rgb` component accepted in a LIGHTS.json: a light's `∫ L dω` (the sun gives
/// about 1e5 lx; beyond 1e30 the relit sums overflow f32).
pub const MAX_LIGHT_RGB: f64 = 1e30;

/// Why a LIGHTS.json could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LightsError {
    /// The file could not be read (missing, unreadable).
    #[error(transparent)]
    File(#[from] FileError),
    /// It is not JSON of a [`LightSet`] (a typo in a field name, a missing field).
    #[error("{}: not a LIGHTS.json of `vitrine sample`: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// serde's message with the JSON path, line and column.
        message: String,
    },
    /// A value out of range: `lights.json: lights[3].direction = [0.0, 0.0, 0.0]: must be
    /// a non-zero direction`.
    #[error("{}: {field} = {value}: {problem}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The JSON path of the value: `lights[3].rgb`.
        field: String,
        /// The value as read.
        value: String,
        /// What is wrong and what is allowed.
        problem: String,
    },
}

impl LightSet {
    /// Read a LIGHTS.json (as [`sample`] writes it) and check it: [`LightSet::from_json`].
    pub fn read(path: &Path) -> Result<Self, LightsError> {
        Self::from_json(path, &fsutil::read(path)?)
    }

    /// Parse the bytes of the LIGHTS.json at `path` (named in errors) and check every
    /// light: a finite, non-zero `direction` (normalised here), a finite non-negative `rgb`
    /// of at most [`MAX_LIGHT_RGB`], a solid angle in [0, 4π] and an angular width in
    /// [0°, 360°]; the set's own figures must be finite.
    pub fn from_json(path: &Path, bytes: &[u8]) -> Result<Self, LightsError> {
        let de = &mut serde_json::Deserializer::from_slice(bytes);
        let syntax = |message: String| LightsError::Syntax { path: path.to_path_buf(), message };
        let mut set: Self = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let at = e.path().to_string();
            let inner = e.into_inner();
            syntax(format!(
                "{}line {} column {}: {inner}",
                if at == "." { String::new() } else { format!("{at}: ") },
                inner.line(),
                inner.column()
            ))
        })?;
        de.end().map_err(|e| {
            syntax(format!(
                "line {} column {}: trailing data after the JSON document; remove it",
                e.line(),
                e.column()
            ))
        })?;
        let invalid = |field: String, value: String, problem: &str| LightsError::Invalid {
            path: path.to_path_buf(),
            field,
            value,
            problem: problem.to_string(),
        };
        let finite3 = |field: &str, v: DVec3| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(invalid(field.to_string(), format!("{:?}", v.to_array()), "must be finite"))
            }
        };
        let finite = |field: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(invalid(field.to_string(), v.to_string(), "must be finite"))
            }
        };
        finite("min_angle_deg", set.min_angle_deg)?;
        finite3("normal", set.normal)?;
        finite3("map_integral_rgb", set.map_integral_rgb)?;
        finite3("map_illuminance_rgb", set.map_illuminance_rgb)?;
        finite("map_illuminance_lux", set.map_illuminance_lux)?;
        finite3("lights_illuminance_rgb", set.lights_illuminance_rgb)?;
        finite("lights_illuminance_lux", set.lights_illuminance_lux)?;
        for (i, l) in set.lights.iter_mut().enumerate() {
            let at = |f: &str| format!("lights[{i}].{f}");
            let d = l.direction;
            // Components bounded so that the squared length cannot overflow.
            if !(d.is_finite() && d.abs().max_element() <= 1e100) {
                return Err(invalid(
                    at("direction"),
                    format!("{:?}", d.to_array()),
                    "must be a finite direction (components within ±1e100)",
                ));
            }
            l.direction = d.try_normalize().ok_or_else(|| {
                invalid(
                    at("direction"),
                    format!("{:?}", d.to_array()),
                    "must be a non-zero direction",
                )
            })?;
            let c = l.rgb;
            if !(c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= MAX_LIGHT_RGB) {
                return Err(invalid(
                    at("rgb"),
                    format!("{:?}", c.to_array()),
                    &format!("must be finite, non-negative and at most {MAX_LIGHT_RGB:e}"),
                ));
            }
            // The whole sphere, with room for the rounding of a sum of texel solid angles.
            let four_pi = 4.0 * std::f64::consts::PI * (1.0 + 1e-9);
            if !(l.solid_angle_sr.is_finite() && (0.0..=four_pi).contains(&l.solid_angle_sr)) {
                return Err(invalid(
                    at("solid_angle_sr"),
                    l.solid_angle_sr.to_string(),
                    "must be in [0, 4π]",
                ));
            }
            if !(0.0..=360.0).contains(&l.angular_width_deg) {
                return Err(invalid(
                    at("angular_width_deg"),
                    l.angular_width_deg.to_string(),
                    "must be in [0, 360]",
                ));
            }
        }
        Ok(set)
    }
}

/// How [`lights`] cut a map by median cut and merged the regions' lights, kept so that the
/// same cut and merges can be made of another map of the same size
/// ([`Partition::lights`]): each light is then the exact `∫ L dω` of the new map over the
/// same regions. The app re-weights a node's lights this way while a fixture is dimmed,
/// and samples afresh when the gesture rests.
#[derive(Debug, Clone)]
pub struct Partition {
    width: usize,
    height: usize,
    /// The regions that held energy, in the order of the lights before the merge.
    regions: Vec<median_cut::Rect>,
    /// Each region's solid angle and width ([`DirLight::solid_angle_sr`],
    /// [`DirLight::angular_width_deg`]).
    shapes: Vec<(f64, f64)>,
    /// [`merge::merge_traced`]'s merges.
    merges: Vec<(u32, u32)>,
}

impl Partition {
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.regions.len() * std::mem::size_of::<median_cut::Rect>()
            + self.shapes.len() * std::mem::size_of::<(f64, f64)>()
            + self.merges.len() * std::mem::size_of::<(u32, u32)>()
    }

    /// The lights of the same regions and merges on `map` (`None` where its size
    /// differs); regions dark on `map` give no light.
    pub fn lights(&self, map: &LatLong) -> Option<Vec<DirLight>> {
        if (map.width(), map.height()) != (self.width, self.height) {
            return None;
        }
        // A region's solid angle and width do not change with the map: kept, not
        // computed again.
        let base = median_cut::region_sums(map, &self.regions)
            .iter()
            .zip(&self.regions)
            .zip(&self.shapes)
            .map(|((sums, r), &shape)| {
                // A region dark on this map stays in its place, with no light, for the
                // merges to be made as before.
                sums.light_shaped(|| r.centre(map), || shape).unwrap_or(DirLight {
                    direction: r.centre(map),
                    rgb: DVec3::ZERO,
                    solid_angle_sr: shape.0,
                    angular_width_deg: shape.1,
                })
            })
            .collect();
        let mut lights = merge::replay(base, &self.merges);
        lights.retain(|l| luminance(l.rgb) > 0.0);
        Some(lights)
    }
}

/// [`lights`] by median cut, with the [`Partition`] that made them.
pub fn lights_partitioned(
    map: &LatLong,
    count: usize,
    min_angle_rad: f64,
) -> (Vec<DirLight>, Partition) {
    let all = median_cut::median_cut_regions(map, count);
    let lit = median_cut::region_lights(map, &all);
    let (regions, base): (Vec<_>, Vec<_>) =
        all.into_iter().zip(lit).filter_map(|(r, l)| l.map(|l| (r, l))).unzip();
    let shapes = base.iter().map(|l| (l.solid_angle_sr, l.angular_width_deg)).collect();
    let (lights, merges) = if min_angle_rad > 0.0 {
        merge::merge_traced(base, min_angle_rad)
    } else {
        (base, Vec::new())
    };
    (lights, Partition { width: map.width(), height: map.height(), regions, shapes, merges })
}

/// The lights of [`sample`] alone (without its figures): `count` lights by `method`,
/// merged at `min_angle_rad` where it is positive.
pub fn lights(map: &LatLong, method: Method, count: usize, min_angle_rad: f64) -> Vec<DirLight> {
    let raw = match method {
        Method::MedianCut => median_cut::median_cut(map, count),
        Method::Sis => sis::structured_importance(map, count),
    };
    if min_angle_rad > 0.0 {
        merge::merge_min_angle(raw, min_angle_rad)
    } else {
        raw
    }
}

/// Sample `count` lights by `method`, merge those closer than `min_angle_rad`, and report
/// the sums on the plane of unit normal `n`.
pub fn sample(
    map: &LatLong,
    method: Method,
    count: usize,
    min_angle_rad: f64,
    n: DVec3,
) -> LightSet {
    let lights = lights(map, method, count, min_angle_rad);
    let map_e = map.illuminance(n);
    let lights_e: DVec3 = lights.iter().map(|l| l.illuminance(n)).sum();
    LightSet {
        method,
        count_requested: count,
        min_angle_deg: crate::units::degrees(min_angle_rad),
        normal: n,
        map_integral_rgb: map.integral(),
        map_illuminance_rgb: map_e,
        map_illuminance_lux: luminance(map_e),
        lights_illuminance_rgb: lights_e,
        lights_illuminance_lux: luminance(lights_e),
        lights,
    }
}
