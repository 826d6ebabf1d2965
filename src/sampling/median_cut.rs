//! Median cut: Debevec, "A median cut algorithm for light probe sampling" (SIGGRAPH 2005
//! poster / technical report).
//!
//! Energy per texel is luminance × exact solid angle, held in a summed-area table (f64).
//! Each region is cut across its longest side, the width measured in radians along the
//! latitude (`Δφ sin θ` at the region's middle row) and the height as `Δθ`, at the energy
//! median. Every level cuts all regions that have energy and more than one texel along the
//! chosen side; when a full level would overshoot the count asked for, only the regions
//! with the most energy are cut. Each region gives one light (as the [contract](super) says).

use std::f64::consts::{PI, TAU};

use rayon::prelude::*;

use super::{DirLight, RegionSums};
use crate::envmap::{luminance, LatLong};

/// A summed-area table of texel energy (`Y · ω`): `s[(j)(w+1) + i]` sums rows `< j`,
/// columns `< i`.
struct Sat {
    w: usize,
    s: Vec<f64>,
}

impl Sat {
    fn new(map: &LatLong) -> Self {
        let (w, h) = (map.width(), map.height());
        let mut s = vec![0.0; (w + 1) * (h + 1)];
        for j in 0..h {
            let omega = map.texel_solid_angle(j);
            let mut row = 0.0;
            for i in 0..w {
                row += luminance(map.get(i, j).as_dvec3()) * omega;
                s[(j + 1) * (w + 1) + i + 1] = s[j * (w + 1) + i + 1] + row;
            }
        }
        Self { w, s }
    }

    fn at(&self, i: usize, j: usize) -> f64 {
        self.s[j * (self.w + 1) + i]
    }

    fn sum(&self, r: &Rect) -> f64 {
        (self.at(r.x1, r.y1) - self.at(r.x0, r.y1) - self.at(r.x1, r.y0) + self.at(r.x0, r.y0))
            .max(0.0)
    }
}

/// Texel rectangle `[x0, x1) × [y0, y1)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rect {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

impl Rect {
    /// The direction of its centre on `map`.
    pub(crate) fn centre(&self, map: &LatLong) -> glam::DVec3 {
        crate::envmap::latlong::direction(
            0.5 * (self.x0 + self.x1) as f64 / map.width() as f64,
            0.5 * (self.y0 + self.y1) as f64 / map.height() as f64,
        )
    }
}

/// Cut `r` at its energy median across its longest side; `None` if it cannot be cut.
fn cut(sat: &Sat, map: &LatLong, r: &Rect) -> Option<(Rect, Rect)> {
    let (w, h) = (map.width() as f64, map.height() as f64);
    let mid_theta = PI * 0.5 * (r.y0 + r.y1) as f64 / h;
    let width_rad = (r.x1 - r.x0) as f64 * TAU / w * mid_theta.sin();
    let height_rad = (r.y1 - r.y0) as f64 * PI / h;
    let can_x = r.x1 - r.x0 > 1;
    let can_y = r.y1 - r.y0 > 1;
    let along_x = match (can_x, can_y) {
        (false, false) => return None,
        (true, false) => true,
        (false, true) => false,
        (true, true) => width_rad >= height_rad,
    };
    let total = sat.sum(r);
    let half = 0.5 * total;
    // The first cut whose lower part holds at least half, then the nearer of it and its
    // predecessor (energy is monotone in the cut, so binary search).
    let (lo, hi) = if along_x { (r.x0 + 1, r.x1 - 1) } else { (r.y0 + 1, r.y1 - 1) };
    let lower = |c: usize| {
        let part = if along_x { Rect { x1: c, ..*r } } else { Rect { y1: c, ..*r } };
        sat.sum(&part)
    };
    let (mut a, mut b) = (lo, hi);
    while a < b {
        let m = (a + b) / 2;
        if lower(m) >= half {
            b = m;
        } else {
            a = m + 1;
        }
    }
    let mut c = a;
    if c > lo && (half - lower(c - 1)).abs() <= (lower(c) - half).abs() {
        c -= 1;
    }
    Some(if along_x {
        (Rect { x1: c, ..*r }, Rect { x0: c, ..*r })
    } else {
        (Rect { y1: c, ..*r }, Rect { y0: c, ..*r })
    })
}

/// At most `count` lights by median cut (fewer where the map has fewer texels with energy).
pub fn median_cut(map: &LatLong, count: usize) -> Vec<DirLight> {
    let regions = median_cut_regions(map, count);
    region_lights(map, &regions).into_iter().flatten().collect()
}

/// The regions of [`median_cut`], in order (its lights are theirs, less those without
/// energy).
pub(crate) fn median_cut_regions(map: &LatLong, count: usize) -> Vec<Rect> {
    let sat = Sat::new(map);
    let mut regions = vec![Rect { x0: 0, y0: 0, x1: map.width(), y1: map.height() }];
    let count = count.max(1);
    while regions.len() < count {
        // Regions that can be cut, the most energetic first, each with its cut.
        let mut order: Vec<(usize, f64, (Rect, Rect))> = regions
            .iter()
            .enumerate()
            .filter_map(|(k, r)| {
                let e = sat.sum(r);
                (e > 0.0).then(|| cut(&sat, map, r)).flatten().map(|halves| (k, e, halves))
            })
            .collect();
        if order.is_empty() {
            break;
        }
        if order.len() > count - regions.len() {
            order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            order.truncate(count - regions.len());
        }
        let mut cuts: Vec<Option<(Rect, Rect)>> = vec![None; regions.len()];
        for (k, _, halves) in order {
            cuts[k] = Some(halves);
        }
        let mut next = Vec::with_capacity(2 * regions.len());
        for (r, c) in regions.iter().zip(cuts) {
            match c {
                Some((a, b)) => {
                    next.push(a);
                    next.push(b);
                }
                None => next.push(*r),
            }
        }
        regions = next;
    }
    regions
}

/// Each region's light on `map` (`None` where it holds no energy there).
pub(crate) fn region_lights(map: &LatLong, regions: &[Rect]) -> Vec<Option<DirLight>> {
    region_sums(map, regions)
        .iter()
        .zip(regions)
        .map(|(sums, r)| sums.light(|| r.centre(map)))
        .collect()
}

/// Each region's sums on `map`.
pub(crate) fn region_sums(map: &LatLong, regions: &[Rect]) -> Vec<RegionSums> {
    let geometry = map.geometry();
    // Within the pool (the grid's nodes sampled in parallel) the regions are summed in
    // turn; alone, in parallel.
    let sum = |r: &Rect| {
        let mut sums = RegionSums::default();
        for j in r.y0..r.y1 {
            for i in r.x0..r.x1 {
                sums.add(map, &geometry, i, j);
            }
        }
        sums
    };
    if rayon::current_thread_index().is_some() {
        regions.iter().map(sum).collect()
    } else {
        regions.par_iter().with_min_len(64).map(sum).collect()
    }
}
