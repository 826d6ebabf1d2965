//! How many lights `per-light` needs under one environment: the light count chosen from
//! the map and the artwork against an error budget in CIEDE2000 ΔE95 (the report's figure,
//! [`super::metrics`]).
//!
//! **The estimate.** `per-light` at N lights is compared with `reference` itself (every
//! texel of the map a light, [`super::texel_lights`]) on a small grid of the artwork's own
//! pixels ([`ESTIMATE_SIDE`] on the longer edge, [`super::metrics::subsample`]), both
//! displayed at the reference's exposure (1 / the texel lights' illuminance ratio), exactly
//! as the report measures. The lights are those the options sample (sampler, merge angle,
//! the environment's turn), from the map as it is: a coarser copy of the map converges
//! faster than the map itself and was measured to under-estimate the error, and
//! self-convergence (N against 4N) cannot see what every N shares (the merge at the
//! capture light's width, lights straddling the horizon), which was measured to leave
//! ΔE95 1.1 behind an estimate of 0. The reference is made once per environment; every
//! candidate N costs one `per-light` on the grid.
//!
//! **The safety.** The grid is small, so the estimate is the ΔE00 at the
//! [`ESTIMATE_QUANTILE`] (97.5th percentile, the second worst of 64 pixels) rather than the
//! 95th the budget is stated in, and it must be within the budget by [`SAFETY_MARGIN_DE`]:
//! the smallest candidate with `estimate + SAFETY_MARGIN_DE ≤ budget` is chosen. Measured
//! on the gilded icon under the five probes (each turned 0°, 90°, 200° about the vertical),
//! every bundled preset, a sun 10³ and 10⁵ times its sky and the three glTF rooms of
//! `atteneder_Lights`, at map heights 64 and 128, with and without the 3° merge, for
//! budgets 0.5 to 2: no choice was over its budget on the report's 32-pixel grid (the 95th
//! percentile of the grid without the margin was over a budget of 0.75 in 6 to 8 of the 69
//! cases).
//!
//! **Where no candidate is within the budget** (the merge at the capture light's width
//! leaves ΔE95 0.8 under some probes whatever N), the most lights among the candidates whose
//! estimate is within [`SAFETY_MARGIN_DE`] of the least are taken (closer than that the
//! estimates are noise, and there more lights were measured no worse: uffizi's least
//! estimate, at 128 lights, was ΔE95 0.88 against 0.76 at 512), and
//! [`Choice::within_budget`] says so.
//!
//! **The cost** is the reference on the grid, `texels × 4 × 64` light-pixel evaluations
//! through [`super::per_light::per_light_image`] (about 24 000 texel lights at map height
//! 64, 82 000 at 128), plus one `per-light` and one sampling per candidate; the candidates
//! stop at the first within the budget.
//!
//! Only `per-light` is chosen for: `lights` decodes the sum of its lights, and for an
//! sRGB-encoded artwork that bias (the convex decode of a sum) stays whatever N, so a
//! budget below it would always end at the maximum.

use std::ops::RangeInclusive;
use std::time::Instant;

use super::frame::ArtworkFrame;
use super::metrics::{in_artwork, map_reference, subsample};
use super::per_light::per_light_image;
use super::{rotated_frame, Options};
use crate::envmap::LatLong;
use crate::rti::Rti;
use crate::sampling::{self, DirLight};
use crate::stats::quantile;

/// The budget `--count auto` aims at: ΔE95 0.75, a quarter below the just-noticeable 1
/// ([`crate::report::INVISIBLE_DE`]). A budget of 0.5 sits on the display's own
/// quantisation: one 8-bit level is ΔE00 0.3–0.5, and a relative error of 0.1 % already
/// flips enough pixels by one level to give ΔE95 ≈ 0.5, so 0.5 is met under broad probes
/// only near one light per texel.
pub const DEFAULT_BUDGET_DE95: f64 = 0.75;
/// Budgets a caller may ask for (ΔE95): below 0.1 nothing but `reference` itself is
/// within (the quantisation of the display image), above 10 any light count is.
pub const BUDGETS_DE95: RangeInclusive<f64> = 0.1..=10.0;
/// The most lights `--count auto` samples unless told otherwise: broad probes need 512 to
/// 1024 for [`DEFAULT_BUDGET_DE95`].
pub const DEFAULT_MAX_COUNT: usize = 1024;
/// The fewest lights a choice starts from.
pub const MIN_COUNT: usize = 4;
/// Pixels on the longer edge of the grid the estimate is made on (8 × 8 on a square
/// artwork).
pub const ESTIMATE_SIDE: usize = 8;
/// The quantile of the grid's ΔE00 that stands for the artwork's ΔE95: stricter than 0.95,
/// so that a few pixels of the grid cannot hide the tail.
pub const ESTIMATE_QUANTILE: f64 = 0.975;
/// How far within the budget the estimate must be (ΔE00).
pub const SAFETY_MARGIN_DE: f64 = 0.1;

/// One candidate light count and what the estimate made of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trial {
    /// Lights asked of the sampler.
    pub count: usize,
    /// Lights it gave (fewer after a merge, or where the map has fewer texels with energy).
    pub lights: usize,
    /// The estimate: ΔE00 at [`ESTIMATE_QUANTILE`] over the grid, against `reference`.
    pub de: f64,
}

/// The light count chosen for one environment, with the lights.
#[derive(Debug, Clone)]
pub struct Choice {
    /// Lights asked of the sampler: a power of two from [`MIN_COUNT`], or the maximum.
    pub count: usize,
    /// The lights sampled (and merged) at that count, in world directions.
    pub lights: Vec<DirLight>,
    /// The budget it was chosen against (ΔE95).
    pub budget_de95: f64,
    /// The estimate at the chosen count ([`Trial::de`]).
    pub estimate_de: f64,
    /// Whether the estimate is within the budget by [`SAFETY_MARGIN_DE`]; false where no
    /// candidate up to the maximum was (see the module's docs for what is taken then).
    pub within_budget: bool,
    /// Every candidate tried, in order.
    pub trials: Vec<Trial>,
    /// The choice's wall-clock time, milliseconds (reference, sampling and candidates).
    pub cost_ms: f64,
}

/// The candidate counts up to `max`: powers of two from [`MIN_COUNT`], then `max` itself
/// where it is not one (only `max` where it is below [`MIN_COUNT`]).
pub fn candidates(max: usize) -> Vec<usize> {
    let max = max.max(1);
    let mut out: Vec<usize> = std::iter::successors(Some(MIN_COUNT), |n| n.checked_mul(2))
        .take_while(|n| *n <= max)
        .collect();
    if out.last() != Some(&max) {
        out.push(max);
    }
    out
}

/// Choose `per-light`'s light count for `rti` under `map` (the artwork's `frame`, turned by
/// `opts.rotate_rad` as [`super::relight`] turns it): the smallest of [`candidates`]`(
/// opts.count)` whose estimate is within `budget_de95` by [`SAFETY_MARGIN_DE`], sampled as
/// `opts` samples (sampler, merge angle), decoded with `opts.encoding` and divided by
/// `opts.capture_lux`. See the module's docs for the estimate.
pub fn choose(
    rti: &Rti,
    map: &LatLong,
    frame: &ArtworkFrame,
    opts: &Options,
    budget_de95: f64,
) -> Choice {
    let start = Instant::now();
    let frame = rotated_frame(frame, opts.rotate_rad);
    let grid = subsample(rti, ESTIMATE_SIDE);
    let truth = map_reference(&grid, opts.encoding, map, &frame, opts.capture_lux);
    let mut trials = Vec::new();
    let mut sampled = Vec::new();
    let mut within_budget = false;
    for count in candidates(opts.count) {
        let lights =
            sampling::sample(map, opts.sampler, count, opts.min_angle_rad, frame.normal).lights;
        let image =
            per_light_image(&grid, &in_artwork(&lights, &frame, opts.capture_lux), opts.encoding);
        // An image that cannot be compared (non-finite) counts as over every budget.
        let de = truth
            .delta_e(&image)
            .map_or(f64::INFINITY, |mut de| quantile(&mut de, ESTIMATE_QUANTILE));
        trials.push(Trial { count, lights: lights.len(), de });
        sampled.push(lights);
        if de + SAFETY_MARGIN_DE <= budget_de95 {
            within_budget = true;
            break;
        }
    }
    // Within the budget: the last tried. Else the most lights among those whose estimate is
    // within the margin of the least: nearer than that the estimates are noise, and where
    // they are, more lights were measured no worse.
    let pick = if within_budget {
        trials.len() - 1
    } else {
        let least = trials.iter().map(|t| t.de).fold(f64::INFINITY, f64::min);
        trials.iter().rposition(|t| t.de <= least + SAFETY_MARGIN_DE).unwrap_or(trials.len() - 1)
    };
    let Trial { count, de: estimate_de, .. } = trials[pick];
    let lights = sampled.swap_remove(pick);
    Choice {
        count,
        lights,
        budget_de95,
        estimate_de,
        within_budget,
        trials,
        cost_ms: start.elapsed().as_secs_f64() * 1e3,
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Vec3};

    use super::*;
    use crate::relight::Method;
    use crate::rti::ptm::PtmVersion;
    use crate::rti::{Encoding, Ptm, PtmFormat};

    fn frame() -> ArtworkFrame {
        ArtworkFrame { right: DVec3::X, up: DVec3::Y, normal: DVec3::NEG_Z }
    }

    /// A 12 × 10 LRGB PTM brightest toward the normal, its colours varied.
    fn artwork() -> Rti {
        let (w, h) = (12, 10);
        let coeffs = (0..w * h)
            .flat_map(|i| [60, 60, 128, 128 + (i % 7) as u8 * 8, 128, 220 - (i % 5) as u8 * 10])
            .collect();
        let rgb = (0..w * h * 3).map(|i| 80 + (i * 37 % 170) as u8).collect();
        Rti::Ptm(Ptm {
            version: PtmVersion::V1_2,
            format: PtmFormat::Lrgb,
            width: w,
            height: h,
            scale: [1.0; 6],
            bias: [128, 128, 128, 128, 128, 0],
            coeffs,
            rgb,
        })
    }

    /// A sky brighter toward the zenith (nothing below the horizon) with one hot texel.
    fn sky_with_sun(sun: f32) -> LatLong {
        let mut map = LatLong::from_fn(64, 32, |d| {
            DVec3::splat(d.y.max(0.0) + 0.2 * (d.y > 0.0) as u8 as f64)
        });
        let (i, j) = map.texel_of(DVec3::new(0.3, 0.57, -0.8).normalize());
        map.set(i, j, Vec3::splat(sun));
        map
    }

    #[test]
    fn candidates_are_powers_of_two_up_to_the_maximum() {
        assert_eq!(candidates(256), vec![4, 8, 16, 32, 64, 128, 256]);
        assert_eq!(candidates(300), vec![4, 8, 16, 32, 64, 128, 256, 300]);
        assert_eq!(candidates(4), vec![4]);
        assert_eq!(candidates(2), vec![2]);
        assert_eq!(candidates(0), vec![1]);
    }

    #[test]
    fn one_hot_texel_needs_the_fewest_lights_and_a_broad_sky_more() {
        let rti = artwork();
        let opts = Options::new(Method::PerLight, Encoding::Srgb, 1.0);
        // A single bright texel in front: every light count is that texel.
        let mut spot = LatLong::new(64, 32);
        let (i, j) = spot.texel_of(DVec3::new(0.2, 0.3, -0.9).normalize());
        spot.set(i, j, Vec3::splat(1e3));
        let c = choose(&rti, &spot, &frame(), &opts, DEFAULT_BUDGET_DE95);
        assert!(c.within_budget && c.count == MIN_COUNT, "{c:?}");
        // A broad sky: more than the fewest, the candidates in order.
        let c = choose(&rti, &sky_with_sun(5.0), &frame(), &opts, 0.3);
        assert!(c.count > MIN_COUNT, "{:?}", c.trials);
        assert!(c.trials.windows(2).all(|w| w[0].count < w[1].count));
    }

    #[test]
    fn a_dark_map_and_a_budget_no_count_meets_are_answered() {
        let rti = artwork();
        let opts = Options { count: 64, ..Options::new(Method::PerLight, Encoding::Linear, 1.0) };
        // Nothing in front of the artwork: all black, the fewest lights do.
        let behind = LatLong::from_fn(32, 16, |d| DVec3::splat(if d.z > 0.5 { 1.0 } else { 0.0 }));
        let c = choose(&rti, &behind, &frame(), &opts, DEFAULT_BUDGET_DE95);
        assert!(c.within_budget && c.count == MIN_COUNT, "{c:?}");
        // A budget below the margin: none is within; every candidate is tried, and the most
        // lights within the margin of the least estimate are taken.
        let c = choose(&rti, &sky_with_sun(1e3), &frame(), &opts, 0.05);
        assert!(!c.within_budget, "{c:?}");
        assert_eq!(c.trials.len(), candidates(64).len());
        let least = c.trials.iter().map(|t| t.de).fold(f64::INFINITY, f64::min);
        assert!(c.estimate_de <= least + SAFETY_MARGIN_DE, "{c:?}");
        assert!(c.trials.iter().all(|t| t.count <= c.count || t.de > least + SAFETY_MARGIN_DE));
        assert!(c.trials.iter().any(|t| t.count == c.count && t.lights == c.lights.len()));
    }
}
