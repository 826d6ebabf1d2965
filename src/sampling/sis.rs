//! Structured importance sampling, after Agarwal, Ramamoorthi, Belongie & Jensen,
//! "Structured importance sampling of environment maps" (SIGGRAPH 2003).
//!
//! 1. **Layers.** Texels with energy are stratified by luminance at thresholds
//!    `μ, μ + σ, μ + 2σ, …` (μ, σ the solid-angle-weighted mean and deviation of Y, at most
//!    [`MAX_LAYERS`] layers; the last is open above).
//! 2. **Counts.** Layer `i` of mean luminance `L_i` and solid angle `Δω_i` gets samples in
//!    proportion to `Γ_i = L_i Δω_i^{1/4}` (the paper's §4.2) for three quarters of the
//!    count and to `Δω_i` for the rest ([`AREA_SHARE`], our change), by largest remainder,
//!    at least one per layer while the count allows.
//! 3. **Placement.** Within a layer, samples are placed by farthest-point clustering
//!    (Hochbaum & Shmoys, as the paper does per connected component; here over the whole
//!    layer, which spreads samples over its components the same way): the brightest
//!    texel first, then repeatedly the texel farthest from all chosen samples.
//! 4. **Lights.** Each texel belongs to its layer's nearest sample (the Voronoi regions the
//!    clustering leaves); each region gives one light (as the [contract](super) says).

use rayon::prelude::*;

use super::{DirLight, RegionSums};
use crate::envmap::{luminance, LatLong};

/// Most luminance layers a map is stratified into: below μ, then one per σ above it, the
/// sixth holding everything from μ + 4σ up (the sun of a daylit map lands there).
pub const MAX_LAYERS: usize = 6;

/// The share of samples given out by solid angle alone rather than by `Γ`. The paper's
/// `Γ` leaves a dim layer covering half the sky with a handful of huge regions, and a
/// region straddling the artwork's horizon then misplaces its light: on the Uffizi and
/// Wells probes at 256 lights the cosine-weighted sum missed the map's illuminance by 10 %
/// and 18 %. A quarter by area bounds every region's size.
pub const AREA_SHARE: f64 = 0.25;

/// At most `count` lights by structured importance sampling.
pub fn structured_importance(map: &LatLong, count: usize) -> Vec<DirLight> {
    let (w, h) = (map.width(), map.height());
    let lum: Vec<f64> = map.texels().iter().map(|t| luminance(t.as_dvec3())).collect();
    let geometry = map.geometry();
    let omega = |k: usize| geometry.solid_angle(k / w);
    let lit: Vec<usize> = (0..w * h).filter(|&k| lum[k] > 0.0).collect();
    if lit.is_empty() || count == 0 {
        return Vec::new();
    }
    let area: f64 = lit.iter().map(|&k| omega(k)).sum();
    let mean = lit.iter().map(|&k| lum[k] * omega(k)).sum::<f64>() / area;
    let var = lit.iter().map(|&k| (lum[k] - mean).powi(2) * omega(k)).sum::<f64>() / area;
    let sigma = var.sqrt();
    let layer_of = |y: f64| -> usize {
        if y < mean || sigma <= 0.0 {
            0
        } else {
            (((y - mean) / sigma).floor() as usize + 1).min(MAX_LAYERS - 1)
        }
    };
    let mut layers: Vec<Vec<usize>> = vec![Vec::new(); MAX_LAYERS];
    for &k in &lit {
        layers[layer_of(lum[k])].push(k);
    }
    layers.retain(|l| !l.is_empty());
    let (gamma, dw): (Vec<f64>, Vec<f64>) = layers
        .iter()
        .map(|l| {
            let dw: f64 = l.iter().map(|&k| omega(k)).sum();
            let e: f64 = l.iter().map(|&k| lum[k] * omega(k)).sum();
            ((e / dw) * dw.powf(0.25), dw)
        })
        .unzip();
    let (g_sum, dw_sum) = (gamma.iter().sum::<f64>(), dw.iter().sum::<f64>());
    let weight: Vec<f64> = gamma
        .iter()
        .zip(&dw)
        .map(|(g, d)| (1.0 - AREA_SHARE) * g / g_sum + AREA_SHARE * d / dw_sum)
        .collect();
    let counts = allocate(&weight, count, &layers);
    // Fewer samples than layers: a layer left without one joins the nearest layer that has
    // one, so that its energy still reaches a light.
    for k in 0..layers.len() {
        if counts[k] == 0 {
            let to = (0..layers.len()).filter(|&o| counts[o] > 0).min_by_key(|&o| o.abs_diff(k));
            if let Some(to) = to {
                let moved = std::mem::take(&mut layers[k]);
                layers[to].extend(moved);
            }
        }
    }
    let mut lights = Vec::with_capacity(count);
    for (layer, n) in layers.iter().zip(counts) {
        if n == 0 {
            continue;
        }
        let owner = farthest_point(map, &lum, layer, n);
        let mut sums = vec![RegionSums::default(); n];
        for (&k, &o) in layer.iter().zip(&owner) {
            sums[o].add(map, &geometry, k % w, k / w);
        }
        lights.extend(sums.iter().filter_map(|s| s.light(|| glam::DVec3::Y)));
    }
    lights
}

/// Samples per layer in proportion to `gamma`, by largest remainder, never more than a
/// layer's texels: a layer that would get more keeps all its texels and the rest is shared
/// out again among the others (water-filling). Each layer gets at least one while the
/// count allows.
fn allocate(gamma: &[f64], count: usize, layers: &[Vec<usize>]) -> Vec<usize> {
    let cap: Vec<usize> = layers.iter().map(Vec::len).collect();
    let mut n = vec![0usize; gamma.len()];
    let mut capped = vec![false; gamma.len()];
    loop {
        let left =
            count.saturating_sub(capped.iter().zip(&n).filter(|(c, _)| **c).map(|(_, n)| n).sum());
        let open: Vec<usize> = (0..gamma.len()).filter(|&k| !capped[k]).collect();
        let total: f64 = open.iter().map(|&k| gamma[k]).sum();
        if open.is_empty() || total <= 0.0 {
            break;
        }
        let ideal: Vec<f64> = open.iter().map(|&k| left as f64 * gamma[k] / total).collect();
        for (o, &k) in open.iter().enumerate() {
            n[k] = ideal[o].floor() as usize;
        }
        let mut order: Vec<usize> = (0..open.len()).collect();
        order.sort_by(|&a, &b| {
            (ideal[b] - ideal[b].floor()).total_cmp(&(ideal[a] - ideal[a].floor()))
        });
        let rest = left.saturating_sub(open.iter().map(|&k| n[k]).sum());
        for &o in order.iter().take(rest) {
            n[open[o]] += 1;
        }
        let over: Vec<usize> = open.iter().copied().filter(|&k| n[k] > cap[k]).collect();
        if over.is_empty() {
            break;
        }
        for k in over {
            n[k] = cap[k];
            capped[k] = true;
        }
    }
    // At least one per layer, taken from the largest.
    for k in 0..n.len() {
        if n[k] == 0 {
            if let Some(big) = (0..n.len()).filter(|&b| n[b] > 1).max_by_key(|&b| n[b]) {
                n[big] -= 1;
                n[k] = 1;
            }
        }
    }
    n
}

/// Farthest-point clustering of a layer's texels into `n` samples; returns, per texel of
/// the layer, the index of its nearest sample.
fn farthest_point(map: &LatLong, lum: &[f64], layer: &[usize], n: usize) -> Vec<usize> {
    let w = map.width();
    let dirs: Vec<glam::DVec3> = layer.iter().map(|&k| map.texel_direction(k % w, k / w)).collect();
    let first = (0..layer.len())
        .max_by(|&a, &b| lum[layer[a]].total_cmp(&lum[layer[b]]).then(b.cmp(&a)))
        .unwrap_or(0);
    // best[t]: cosine to the nearest sample so far.
    let mut best: Vec<(f64, usize)> = dirs.iter().map(|d| (d.dot(dirs[first]), 0)).collect();
    for s in 1..n {
        let (far, cos) = best.par_iter().enumerate().map(|(t, b)| (t, b.0)).reduce(
            || (usize::MAX, f64::INFINITY),
            |a, b| if b.1 < a.1 || (b.1 == a.1 && b.0 < a.0) { b } else { a },
        );
        if far == usize::MAX || cos >= 1.0 - 1e-15 {
            break; // every texel already coincides with a sample
        }
        let d = dirs[far];
        best.par_iter_mut().zip(&dirs).for_each(|(b, t)| {
            let c = t.dot(d);
            if c > b.0 {
                *b = (c, s);
            }
        });
    }
    best.into_iter().map(|b| b.1).collect()
}
