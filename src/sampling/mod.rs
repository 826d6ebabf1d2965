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

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::envmap::latlong::Geometry;
use crate::envmap::{luminance, LatLong};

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

    /// The light, or `None` for a region without energy. `fallback` is the direction used
    /// when the moment cancels (a region covering the whole sphere evenly).
    pub fn light(&self, fallback: DVec3) -> Option<DirLight> {
        if luminance(self.rgb) <= 0.0 {
            return None;
        }
        Some(DirLight {
            direction: self.moment.try_normalize().unwrap_or(fallback),
            rgb: self.rgb,
            solid_angle_sr: self.solid_angle,
            angular_width_deg: cap_width_deg(self.solid_angle),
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

/// Sample `count` lights by `method`, merge those closer than `min_angle_rad`, and report
/// the sums on the plane of unit normal `n`.
pub fn sample(
    map: &LatLong,
    method: Method,
    count: usize,
    min_angle_rad: f64,
    n: DVec3,
) -> LightSet {
    let raw = match method {
        Method::MedianCut => median_cut::median_cut(map, count),
        Method::Sis => sis::structured_importance(map, count),
    };
    let lights = if min_angle_rad > 0.0 { merge::merge_min_angle(raw, min_angle_rad) } else { raw };
    let map_e = map.illuminance(n);
    let lights_e: DVec3 = lights.iter().map(|l| l.illuminance(n)).sum();
    LightSet {
        method,
        count_requested: count,
        min_angle_deg: min_angle_rad.to_degrees(),
        normal: n,
        map_integral_rgb: map.integral(),
        map_illuminance_rgb: map_e,
        map_illuminance_lux: luminance(map_e),
        lights_illuminance_rgb: lights_e,
        lights_illuminance_lux: luminance(lights_e),
        lights,
    }
}
