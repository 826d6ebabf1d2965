//! The minimum-angle filter of Ludwig & Meyer §III-B: repeatedly merge the closest pair of
//! lights closer than the capture light's angular width into one light at their
//! power-weighted mean direction carrying their summed power, until no pair is closer.
//!
//! Pairs closer than the threshold wait in a max-heap on their cosine; a merged light
//! retires both parts and enters with its own pairs, so each step costs O(n log n) rather
//! than a fresh O(n²) search. Pairs are looked for in cells of two coordinates across the
//! lights' mean direction, which hold only lights near enough to be near at all.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::DVec3;

use super::DirLight;
use crate::envmap::luminance;

struct Pair {
    cos: f64,
    a: usize,
    b: usize,
}

impl PartialEq for Pair {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Pair {}
impl PartialOrd for Pair {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pair {
    fn cmp(&self, other: &Self) -> Ordering {
        // Largest cosine first; ties by the lower indices, for determinism.
        self.cos.total_cmp(&other.cos).then_with(|| (other.a, other.b).cmp(&(self.a, self.b)))
    }
}

/// Two lights as one: summed `rgb` and solid angle, the power-weighted (luminance) mean
/// direction, and the width of the smallest cap around it holding both.
pub fn merge_pair(x: &DirLight, y: &DirLight) -> DirLight {
    let (wx, wy) = (luminance(x.rgb).max(0.0), luminance(y.rgb).max(0.0));
    let (wx, wy) = if wx + wy > 0.0 { (wx, wy) } else { (1.0, 1.0) };
    let direction = (x.direction * wx + y.direction * wy).try_normalize().unwrap_or(x.direction);
    let reach = |l: &DirLight| {
        direction.dot(l.direction).clamp(-1.0, 1.0).acos().to_degrees() + 0.5 * l.angular_width_deg
    };
    DirLight {
        direction,
        rgb: x.rgb + y.rgb,
        solid_angle_sr: x.solid_angle_sr + y.solid_angle_sr,
        angular_width_deg: (2.0 * reach(x).max(reach(y))).min(360.0),
    }
}

/// Merge until no two lights are closer than `min_angle_rad`.
pub fn merge_min_angle(lights: Vec<DirLight>, min_angle_rad: f64) -> Vec<DirLight> {
    merge_traced(lights, min_angle_rad).0
}

/// [`merge_min_angle`] with the merges it made, in order: each pair of indices into the
/// lights given followed by the merged ones as they were made (the `k`-th merge makes
/// light `n + k`). [`replay`] makes the same merges of other lights.
pub(crate) fn merge_traced(
    lights: Vec<DirLight>,
    min_angle_rad: f64,
) -> (Vec<DirLight>, Vec<(u32, u32)>) {
    let mut merges = Vec::new();
    let threshold = min_angle_rad.cos();
    let mut all = lights;
    let mut alive = vec![true; all.len()];
    // Two unit directions closer than the angle differ along any axis by less than their
    // chord, √(2 − 2 cos): in cells of two coordinates at least that wide, a light meets
    // only those of its own cell and the eight around it (the same pairs as every pair
    // tested, so the same merges: the heap orders them totally). The coordinates are
    // across the lights' mean direction, where they resolve the lights best.
    let reach = (2.0 - 2.0 * threshold).max(0.0).sqrt() + 1e-9;
    let side = ((2.0 / reach).floor() as usize).clamp(1, 64);
    let mean = all.iter().map(|l| l.direction).sum::<DVec3>().try_normalize().unwrap_or(DVec3::Z);
    let (u, v) = mean.any_orthonormal_pair();
    let cell_of = |c: f64| (((c + 1.0) * 0.5 * side as f64).max(0.0) as usize).min(side - 1);
    let home = |d: DVec3| (cell_of(d.dot(u)), cell_of(d.dot(v)));
    // The lights given, by cell (counted, then placed: `start[c]..start[c + 1]` of
    // `placed`); the merged ones in a list per cell (parts stay there and are passed over).
    let homes: Vec<usize> = all
        .iter()
        .map(|l| {
            let (x, y) = home(l.direction);
            y * side + x
        })
        .collect();
    let mut start = vec![0u32; side * side + 1];
    for &c in &homes {
        start[c + 1] += 1;
    }
    for c in 0..side * side {
        start[c + 1] += start[c];
    }
    let mut placed = vec![0u32; all.len()];
    let mut fill = start.clone();
    for (i, &c) in homes.iter().enumerate() {
        placed[fill[c] as usize] = i as u32;
        fill[c] += 1;
    }
    let mut merged_in: Vec<Vec<u32>> = vec![Vec::new(); side * side];
    // The lights in the nine cells around `(cx, cy)`: given ones, then merged ones.
    let near = |merged_in: &[Vec<u32>], (cx, cy): (usize, usize), out: &mut Vec<u32>| {
        out.clear();
        let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(side - 1));
        for y in cy.saturating_sub(1)..=(cy + 1).min(side - 1) {
            let run = start[y * side + x0] as usize..start[y * side + x1 + 1] as usize;
            out.extend_from_slice(&placed[run]);
            for x in x0..=x1 {
                out.extend_from_slice(&merged_in[y * side + x]);
            }
        }
    };
    let mut found = Vec::new();
    let mut pairs = Vec::new();
    for (i, l) in all.iter().enumerate() {
        near(&merged_in, home(l.direction), &mut found);
        for &o in found.iter().filter(|&&o| o as usize > i) {
            let cos = l.direction.dot(all[o as usize].direction);
            if cos > threshold {
                pairs.push(Pair { cos, a: i, b: o as usize });
            }
        }
    }
    let mut heap = BinaryHeap::from(pairs);
    while let Some(Pair { a, b, .. }) = heap.pop() {
        if !(alive[a] && alive[b]) {
            continue;
        }
        let merged = merge_pair(&all[a], &all[b]);
        alive[a] = false;
        alive[b] = false;
        merges.push((a as u32, b as u32));
        let k = all.len();
        let at = home(merged.direction);
        near(&merged_in, at, &mut found);
        for &o in found.iter().filter(|&&o| alive[o as usize]) {
            let cos = all[o as usize].direction.dot(merged.direction);
            if cos > threshold {
                heap.push(Pair { cos, a: o as usize, b: k });
            }
        }
        merged_in[at.1 * side + at.0].push(k as u32);
        all.push(merged);
        alive.push(true);
    }
    (all.into_iter().zip(alive).filter_map(|(l, keep)| keep.then_some(l)).collect(), merges)
}

/// The `merges` of [`merge_traced`] made again, in order, of `lights` (as many as it was
/// given): the lights left, in its order.
pub(crate) fn replay(lights: Vec<DirLight>, merges: &[(u32, u32)]) -> Vec<DirLight> {
    let mut all = lights;
    let mut alive = vec![true; all.len()];
    for &(a, b) in merges {
        let (a, b) = (a as usize, b as usize);
        let merged = merge_pair(&all[a], &all[b]);
        alive[a] = false;
        alive[b] = false;
        all.push(merged);
        alive.push(true);
    }
    all.into_iter().zip(alive).filter_map(|(l, keep)| keep.then_some(l)).collect()
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;

    /// The filter as first written: every pair tested.
    fn every_pair(lights: Vec<DirLight>, min_angle_rad: f64) -> Vec<DirLight> {
        let threshold = min_angle_rad.cos();
        let mut all = lights;
        let mut alive = vec![true; all.len()];
        let mut heap = BinaryHeap::new();
        for a in 0..all.len() {
            for b in a + 1..all.len() {
                let cos = all[a].direction.dot(all[b].direction);
                if cos > threshold {
                    heap.push(Pair { cos, a, b });
                }
            }
        }
        while let Some(Pair { a, b, .. }) = heap.pop() {
            if !(alive[a] && alive[b]) {
                continue;
            }
            let merged = merge_pair(&all[a], &all[b]);
            alive[a] = false;
            alive[b] = false;
            let k = all.len();
            for (o, light) in all.iter().enumerate() {
                if alive[o] && light.direction.dot(merged.direction) > threshold {
                    heap.push(Pair { cos: light.direction.dot(merged.direction), a: o, b: k });
                }
            }
            all.push(merged);
            alive.push(true);
        }
        all.into_iter().zip(alive).filter_map(|(l, keep)| keep.then_some(l)).collect()
    }

    #[test]
    fn the_sweep_merges_as_testing_every_pair_does() {
        // Clustered and scattered lights, some at the poles, at several angles.
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut lights = Vec::new();
        for i in 0..600 {
            let d = if i % 7 == 0 {
                DVec3::new(0.0, if i % 2 == 0 { 1.0 } else { -1.0 }, 0.0)
            } else if i % 3 == 0 {
                DVec3::new(0.3 + 0.02 * next(), 0.8 + 0.02 * next(), 0.5).normalize()
            } else {
                DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize()
            };
            let rgb = DVec3::new(next(), next(), next()) + 0.01;
            lights.push(DirLight {
                direction: d,
                rgb,
                solid_angle_sr: 0.01,
                angular_width_deg: 1.0,
            });
        }
        for deg in [0.5f64, 3.0, 10.0, 40.0] {
            let a = merge_min_angle(lights.clone(), deg.to_radians());
            let b = every_pair(lights.clone(), deg.to_radians());
            assert_eq!(a.len(), b.len(), "{deg}°");
            assert!(a.len() < lights.len(), "{deg}°: something merged");
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(x.direction, y.direction, "{deg}°");
                assert_eq!(x.rgb, y.rgb, "{deg}°");
            }
        }
    }
}
