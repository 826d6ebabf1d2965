//! The minimum-angle filter of Ludwig & Meyer §III-B: repeatedly merge the closest pair of
//! lights closer than the capture light's angular width into one light at their
//! power-weighted mean direction carrying their summed power, until no pair is closer.
//!
//! Pairs closer than the threshold wait in a max-heap on their cosine; a merged light
//! retires both parts and enters with its own pairs, so each step costs O(n log n) rather
//! than a fresh O(n²) search.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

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
            if alive[o] {
                let cos = light.direction.dot(merged.direction);
                if cos > threshold {
                    heap.push(Pair { cos, a: o, b: k });
                }
            }
        }
        all.push(merged);
        alive.push(true);
    }
    all.into_iter().zip(alive).filter_map(|(l, keep)| keep.then_some(l)).collect()
}
