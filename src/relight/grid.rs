//! Light that changes across the artwork: sums at a K × K grid of nodes ([`SumGrid`]) and
//! the relit image in linear light, each pixel blended between its neighbouring nodes
//! ([`linear_image`]).

use rayon::prelude::*;

use super::sums::Sums;
use super::weights::{for_each_sum, Weights};
use crate::rti::pyramid::Window;
use crate::rti::{Encoding, Rti};

/// Sums at a K × K grid of points over the artwork, rows from the top: node `(r, k)` sits at
/// `s = −½ + k/(K−1)`, `t = ½ − r/(K−1)` of the artwork (its centre for K = 1), so the
/// grid spans the artwork edge to edge and pixels between nodes blend them bilinearly.
#[derive(Debug, Clone)]
pub struct SumGrid {
    /// K: nodes per side (1: one set of sums for the whole artwork).
    pub k: usize,
    /// K × K sums, row by row from the top, left to right.
    pub nodes: Vec<Sums>,
}

impl SumGrid {
    /// A 1 × 1 grid: `sums` for every pixel.
    pub fn single(sums: Sums) -> Self {
        Self { k: 1, nodes: vec![sums] }
    }

    /// Artwork coordinates `(s, t)` of node `(r, k)`.
    pub fn node_position(k_grid: usize, r: usize, k: usize) -> (f64, f64) {
        if k_grid <= 1 {
            return (0.0, 0.0);
        }
        let step = 1.0 / (k_grid - 1) as f64;
        (-0.5 + k as f64 * step, 0.5 - r as f64 * step)
    }

    /// The sums of the row of nodes blended at pixel row `y` of `h`.
    fn row_sums(&self, y: usize, h: usize) -> Vec<Sums> {
        let k = self.k;
        if k == 1 {
            return vec![self.nodes[0].clone()];
        }
        let g = ((y as f64 + 0.5) / h as f64 * (k - 1) as f64).clamp(0.0, (k - 1) as f64);
        let r0 = (g.floor() as usize).min(k - 2);
        let f = g - r0 as f64;
        (0..k)
            .map(|c| {
                let (a, b) = (&self.nodes[r0 * k + c], &self.nodes[(r0 + 1) * k + c]);
                Sums::bilinear([a, a, b, b], 0.0, f)
            })
            .collect()
    }
}

/// The relit image in linear light (RGB floats, rows top-down, 1.0 = full scale). Between
/// grid columns each pixel is evaluated with both neighbouring columns' sums and blended
/// (the pixel value is linear in the sums, so this is the bilinear blend of the sums
/// exactly for linear files).
pub fn linear_image(rti: &Rti, grid: &SumGrid, encoding: Encoding) -> Vec<f32> {
    linear_image_at(rti, &Window::whole(rti, 0), grid, encoding)
}

/// [`linear_image`] for `rti` holding the pixels of `at`, a window of a pyramid level
/// ([`crate::rti::pyramid`]): the nodes blend by where those pixels lie on the level, so a
/// window relights exactly as those pixels of its whole level do.
pub fn linear_image_at(rti: &Rti, at: &Window, grid: &SumGrid, encoding: Encoding) -> Vec<f32> {
    let (w, h) = (rti.width(), rti.height());
    let (full_w, full_h) = (at.level_width.max(w), at.level_height.max(h));
    let mut out = vec![0f32; w * h * 3];
    out.par_chunks_mut(w * 3).enumerate().for_each(|(y, dst)| {
        let (dst, _) = dst.as_chunks_mut::<3>();
        let row = grid.row_sums(at.y0 + y, full_h);
        let weights: Vec<Weights> = row.iter().map(|s| Weights::new(rti, s, encoding)).collect();
        if weights.len() == 1 {
            let wt = &weights[0];
            for_each_sum(rti, wt, y, 0..w, |x, t| {
                dst[x] = std::array::from_fn(|c| wt.linear(c, t[c]))
            });
            return;
        }
        let k = weights.len();
        // Node columns in this window's pixels (the level's, shifted by its first column).
        let node_x = |c: usize| c as f64 / (k - 1) as f64 * full_w as f64 - 0.5 - at.x0 as f64;
        for c in 0..k - 1 {
            let (a, b) = (node_x(c), node_x(c + 1));
            let lo = if c == 0 { 0 } else { (a.ceil().max(0.0)) as usize };
            let hi = if c + 2 == k { w } else { ((b.ceil()).max(0.0) as usize).min(w) };
            if lo >= hi {
                continue;
            }
            let (wa, wb) = (&weights[c], &weights[c + 1]);
            for_each_sum(rti, wa, y, lo..hi, |x, t| {
                dst[x] = std::array::from_fn(|ch| wa.linear(ch, t[ch]))
            });
            for_each_sum(rti, wb, y, lo..hi, |x, t| {
                let f = ((x as f64 - a) / (b - a)).clamp(0.0, 1.0) as f32;
                for ch in 0..3 {
                    let right = wb.linear(ch, t[ch]);
                    dst[x][ch] += (right - dst[x][ch]) * f;
                }
            });
        }
    });
    out
}
