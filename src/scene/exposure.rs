//! The daylight a work receives over a year of display: the design sky of each skylight
//! moved through the year's display hours at the scene's site, the sun where it stands at
//! each hour and the sky's level following the sun's altitude.
//!
//! - **Hours**: `display_hours_per_year / 365` hours each day of a common year, centred on
//!   that day's solar noon at the site (NOAA's equation of time), summed by the midpoint
//!   rule in steps of at most [`STEP_H`]; hours with the sun below the horizon add nothing.
//! - **Levels**, each relative to the design sky of the scene file (the level it states is
//!   the level at its design sun, or, for a sky without a sun, at noon of an equinox at
//!   the site):
//!   - CIE overcast and uniform skies: horizontal illuminance `300 + 21 000 sin γ` lx
//!     (Krochmann's overcast formula, γ the sun's altitude);
//!   - CIE clear sky: diffuse horizontal illuminance `800 + 15 500 √sin γ` lx (Krochmann
//!     and Seidl), its luminance distribution following the sun;
//!   - the sun: direct normal illuminance `127 500 (1 + 0.034 cos(2π (d − 2) / 365))
//!     e^(−0.21 m)` lx (the IES clear-atmosphere extinction, m the relative air mass of
//!     Kasten and Young).
//! - Distant lights have no site model: they count at their design illuminance for every
//!   display hour.
//!
//! Without a site every daylight fixture counts at its design level for every display
//! hour (the report says so). Every hour keeps the design sky's kind: a clear design sky
//! is sunny all year, an overcast one never; a design sun low in the sky scales the year's
//! levels up from it (the sun never past its level above the atmosphere). The exposure is
//! taken at the design state's brightest point; a sun patch that crosses the work in
//! another season may peak elsewhere.

use std::f64::consts::TAU;
use std::sync::OnceLock;

use glam::DVec3;
use rayon::prelude::*;

use super::lux::{skylight_illuminance, skylight_sky, skylight_sun};
use super::model::{sun_world_direction, Site, Skylight};
use super::photometry::SkyShape;

/// 2026-01-01T00:00:00Z in Unix milliseconds: the start of the common year summed over.
pub const YEAR_START_MS: i64 = 1_767_225_600_000;

/// Days of the year summed over.
pub const DAYS: usize = 365;

/// The longest step of a day's sum over its display hours, hours.
pub const STEP_H: f64 = 0.5;

/// Quadrature order of a clear sky's luminance over an opening for each hour of the sum
/// (the design figure uses 16; a sum over thousands of hours needs fewer nodes each).
const YEAR_SKY_ORDER: usize = 8;

/// Solar noon of day `day` (0 = 1 January) at longitude `lon_deg`, hours UTC (NOAA's
/// equation of time, good to about a minute).
pub fn solar_noon_utc_h(day: usize, lon_deg: f64) -> f64 {
    let g = TAU / 365.0 * day as f64;
    let eot_min = 229.18
        * (0.000075 + 0.001868 * g.cos()
            - 0.032077 * g.sin()
            - 0.014615 * (2.0 * g).cos()
            - 0.040849 * (2.0 * g).sin());
    12.0 - lon_deg / 15.0 - eot_min / 60.0
}

/// The instants (Unix ms) and lengths (hours) of the display hours' steps over the year:
/// each day `hours_per_year / 365` hours centred on solar noon at `lon_deg`.
pub fn display_steps(hours_per_year: f64, lon_deg: f64) -> Vec<(i64, f64)> {
    let per_day = (hours_per_year / DAYS as f64).clamp(0.0, 24.0);
    if per_day <= 0.0 {
        return Vec::new();
    }
    let n = (per_day / STEP_H).ceil().max(1.0) as usize;
    let dt = per_day / n as f64;
    let mut steps = Vec::with_capacity(DAYS * n);
    for day in 0..DAYS {
        let start = solar_noon_utc_h(day, lon_deg) - per_day / 2.0;
        for k in 0..n {
            let h = day as f64 * 24.0 + start + (k as f64 + 0.5) * dt;
            steps.push((YEAR_START_MS + (h * 3_600_000.0).round() as i64, dt));
        }
    }
    steps
}

/// Horizontal illuminance of a CIE overcast (or uniform) sky at solar altitude `alt`
/// (radians), lux; 0 with the sun down.
pub fn overcast_lux(alt: f64) -> f64 {
    if alt <= 0.0 {
        0.0
    } else {
        300.0 + 21_000.0 * alt.sin()
    }
}

/// Diffuse horizontal illuminance of a CIE clear sky at solar altitude `alt`, lux.
pub fn clear_sky_lux(alt: f64) -> f64 {
    if alt <= 0.0 {
        0.0
    } else {
        800.0 + 15_500.0 * alt.sin().sqrt()
    }
}

/// The sun's illuminance above the atmosphere at its nearest (early January), lux: no
/// hour's sun is brighter.
const SOLAR_LUX: f64 = 127_500.0 * 1.034;

/// The sun's direct normal illuminance at altitude `alt` on day `day`, lux.
pub fn sun_normal_lux(alt: f64, day: usize) -> f64 {
    if alt <= 0.0 {
        return 0.0;
    }
    let deg = alt.to_degrees();
    let air_mass = 1.0 / (alt.sin() + 0.50572 * (deg + 6.07995).powf(-1.6364));
    127_500.0 * (1.0 + 0.034 * (TAU * (day as f64 - 2.0) / 365.0).cos()) * (-0.21 * air_mass).exp()
}

/// Horizontal illuminance per zenith nit of the CIE clear sky with the sun at altitude
/// `alt`, tabulated once at 1° and interpolated (the integral depends on the altitude
/// alone).
fn clear_per_zenith_nit(alt: f64) -> f64 {
    static TABLE: OnceLock<Vec<f64>> = OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..=90)
            .map(|d| {
                let a = (d as f64).to_radians();
                let sun = DVec3::new(a.cos(), a.sin(), 0.0);
                SkyShape::Clear { sun }.horizontal_illuminance_per_zenith_nit()
            })
            .collect()
    });
    let x = alt.to_degrees().clamp(0.0, 90.0);
    let i = (x.floor() as usize).min(89);
    let f = x - i as f64;
    table[i] * (1.0 - f) + table[i + 1] * f
}

/// How daylight was counted in an annual exposure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DaylightCount {
    /// The scene has no daylight fixture lit.
    None,
    /// Summed over the year's display hours at the site.
    Year(Site),
    /// No site: daylight at its design level for every display hour.
    DesignLevel,
}

impl DaylightCount {
    /// One line for reports and boards: how the exposure was counted, `electric` saying
    /// whether electric light is lit.
    pub fn describe(&self, hours_per_year: f64, electric: bool) -> String {
        let hours = super::lux::thousands(hours_per_year);
        let lamps = if electric {
            format!("electric light at the brightest point × {hours} display hours")
        } else {
            String::new()
        };
        let join = |daylight: String| {
            if electric {
                format!("{lamps}, plus {daylight}")
            } else {
                daylight
            }
        };
        match self {
            Self::None => {
                if electric {
                    lamps
                } else {
                    "no light lit".to_string()
                }
            }
            Self::Year(s) => join(format!(
                "daylight at the brightest point summed over the {hours} display hours ({:.1} h \
                 a day around solar noon) with the sun's positions at {:.2}° {}, {:.2}° {}",
                (hours_per_year / DAYS as f64).min(24.0),
                s.latitude_deg.abs(),
                if s.latitude_deg >= 0.0 { "N" } else { "S" },
                s.longitude_deg.abs(),
                if s.longitude_deg >= 0.0 { "E" } else { "W" },
            )),
            Self::DesignLevel => join(format!(
                "daylight at the brightest point at its design level for every one of the \
                 {hours} display hours (the scene has no site: give `site` for the year's sum)"
            )),
        }
    }
}

/// The design sun's altitude of `s`, radians: its sun's, else noon of an equinox at
/// `site` (the altitude a design sky without a sun is taken at).
fn design_altitude(s: &Skylight, site: &Site) -> f64 {
    let min = 2f64.to_radians();
    let sun = match (s.sun, s.sky) {
        (Some((d, _)), _) | (None, SkyShape::Clear { sun: d }) => Some(d.y.clamp(-1.0, 1.0).asin()),
        _ => None,
    };
    sun.unwrap_or((90.0 - site.latitude_deg.abs()).to_radians()).max(min)
}

/// The illuminance × hours (lx·h) at `p` (normal `n`) from skylight `s` at unit output
/// over the year's display hours at `site`.
pub fn skylight_year_lux_hours(
    s: &Skylight,
    p: DVec3,
    n: DVec3,
    site: &Site,
    hours_per_year: f64,
) -> f64 {
    let steps = display_steps(hours_per_year, site.longitude_deg);
    let alt_d = design_altitude(s, site);
    let clear = matches!(s.sky, SkyShape::Clear { .. });
    // The sun's design altitude is taken as on 21 June for its air mass.
    let sun_design = sun_normal_lux(alt_d, 171);
    // The sky's horizontal illuminance outside at its design level, and how it follows
    // the sun's altitude.
    let sky_design = s.zenith_nits
        * if clear {
            clear_per_zenith_nit(alt_d)
        } else {
            s.sky.horizontal_illuminance_per_zenith_nit()
        };
    let level = |alt: f64| {
        if clear {
            clear_sky_lux(alt) / clear_sky_lux(alt_d)
        } else {
            overcast_lux(alt) / overcast_lux(alt_d)
        }
    };
    // Diffusing glazing glows in proportion to the outside horizontal illuminance; an
    // overcast or uniform sky keeps its distribution, so its part scales with its level.
    let glow = if s.diffusing {
        let h = s.horizontal_lux();
        if h > 0.0 {
            skylight_illuminance(s, p, n, 1) / h
        } else {
            0.0
        }
    } else {
        0.0
    };
    let fixed_sky = if clear || s.diffusing { 0.0 } else { skylight_sky(s, p, n, 16) };
    // The steps in parallel, summed in order (the same figure every time).
    let parts: Vec<f64> = steps
        .par_iter()
        .map(|&(ms, dt)| {
            let dir = sun_world_direction(ms, site.latitude_deg, site.longitude_deg, site.north);
            let alt = dir.y.clamp(-1.0, 1.0).asin();
            if alt <= 0.0 {
                return 0.0;
            }
            let day = ((ms - YEAR_START_MS) / 86_400_000).clamp(0, DAYS as i64 - 1) as usize;
            // Scaled from the design sun, never brighter than above the atmosphere.
            let sun = s
                .sun
                .map(|(_, e)| (dir, (e * sun_normal_lux(alt, day) / sun_design).min(SOLAR_LUX)));
            let hour = Skylight { sun, ..s.clone() };
            let e = if s.diffusing {
                glow * (sky_design * level(alt) + sun.map_or(0.0, |(d, e)| e * d.y))
            } else if clear {
                let zenith = sky_design * level(alt) / clear_per_zenith_nit(alt);
                let hour =
                    Skylight { sky: SkyShape::Clear { sun: dir }, zenith_nits: zenith, ..hour };
                skylight_sky(&hour, p, n, YEAR_SKY_ORDER) + skylight_sun(&hour, p, n)
            } else {
                fixed_sky * level(alt) + skylight_sun(&hour, p, n)
            };
            e * dt
        })
        .collect();
    parts.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_spreads_the_hours_over_the_year() {
        for hours in [1.0, 2500.0, 8760.0] {
            let steps = display_steps(hours, 11.25);
            let total: f64 = steps.iter().map(|s| s.1).sum();
            assert!((total - hours).abs() < 1e-6 * hours, "{hours}: {total}");
        }
        assert!(display_steps(0.0, 0.0).is_empty());
    }

    #[test]
    fn solar_noon_is_when_the_sun_is_highest() {
        // At Florence on four days, the altitude a minute either side of noon is lower.
        let north = DVec3::NEG_Z;
        for day in [10, 100, 200, 300] {
            let noon = solar_noon_utc_h(day, 11.25);
            let ms = |h: f64| YEAR_START_MS + ((day as f64 * 24.0 + h) * 3_600_000.0) as i64;
            let alt = |h: f64| sun_world_direction(ms(h), 43.77, 11.25, north).y;
            let step = 5.0 / 60.0;
            assert!(alt(noon) > alt(noon - step) && alt(noon) > alt(noon + step), "day {day}");
        }
    }

    #[test]
    fn levels_are_the_formulas() {
        let a = 30f64.to_radians();
        assert!((overcast_lux(a) - 10_800.0).abs() < 1e-6);
        assert!((clear_sky_lux(a) - (800.0 + 15_500.0 * 0.5f64.sqrt())).abs() < 1e-6);
        assert_eq!(overcast_lux(-0.1), 0.0);
        // At the zenith, air mass 1: about 103 klx at mean distance.
        let n = sun_normal_lux(std::f64::consts::FRAC_PI_2, 93);
        assert!((n - 127_500.0 * (-0.21f64).exp()).abs() < 0.01 * n, "{n}");
        // The table agrees with the direct integral between its knots.
        let alt = 37.5f64.to_radians();
        let direct = SkyShape::Clear { sun: DVec3::new(alt.cos(), alt.sin(), 0.0) }
            .horizontal_illuminance_per_zenith_nit();
        assert!((clear_per_zenith_nit(alt) - direct).abs() < 2e-3 * direct);
    }
}
