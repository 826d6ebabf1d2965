//! From linear relit values to display bytes: exposure, a filmic tone curve, the sRGB
//! transfer function — folded into lookup tables so the per-pixel cost is one square root
//! and one load per channel.

use crate::color;

/// Narkowicz's fit of the ACES filmic curve (2015), applied to `0.6 x` as he suggests so
/// that exposure 1 keeps mid-tones near their linear value:
/// `f(x) = x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, clamped to [0, 1].
pub fn filmic(x: f64) -> f64 {
    let x = 0.6 * x.max(0.0);
    (x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// The linear value at which [`filmic`] reaches white (1.0).
pub fn filmic_white() -> f64 {
    // Root of 0.08 x² − 0.56 x − 0.14 = 0, undone for the 0.6 pre-scale.
    (0.56 + (0.56f64 * 0.56 + 4.0 * 0.08 * 0.14).sqrt()) / 0.16 / 0.6
}

/// Entries per channel table; indexed by `√(t / t_max)` so dark tones get fine steps. A
/// power of two: the portable LRGB kernel masks its index with `LUT_SIZE − 1`.
pub const LUT_SIZE: usize = 4096;

/// A display table for one channel over its byte-scale sum `t ∈ [0, t_max]`, spaced in
/// `√t` so dark tones get fine steps: entry `k` of the `N` ([`LUT_SIZE`]) holds the display
/// byte of `t_k = (k / (N − 1))² · t_max`, and [`DisplayLut::get`] returns entry
/// `⌊√(t / t_max) · (N − 1)⌋` (truncated, not rounded, as the SIMD kernels and the shader
/// index it too), the last entry for every `t ≥ t_max`.
#[derive(Debug, Clone)]
pub struct DisplayLut {
    /// The display bytes (sRGB-encoded 0..=255), `N` entries: `levels` rounded half up.
    pub table: Vec<u8>,
    /// The same levels before rounding (0 ..= 255), for kernels that fit a curve to them.
    pub levels: Vec<f32>,
    /// `(N − 1)² / t_max`, so the index is `√(t · inv)`.
    pub inv: f32,
}

impl DisplayLut {
    /// The table of a channel whose linear value at sum `t` is `linear(t)`: entry `k`'s
    /// level is `255 · srgb(filmic(exposure · linear(t_k)))`. Callers choose `t_max` where
    /// that reaches white ([`filmic_white`]), so the last entry is white and no entries are
    /// spent past it; a `t_max` that is not finite and positive is taken as 1.
    pub fn new(t_max: f64, exposure: f64, linear: impl Fn(f64) -> f64 + Sync) -> Self {
        use rayon::prelude::*;
        let n = LUT_SIZE;
        let t_max = if t_max.is_finite() && t_max > 0.0 { t_max } else { 1.0 };
        // Two powers per entry make this about 0.2 ms per channel on one core: on all
        // cores, since a live preview rebuilds the tables whenever the light changes.
        let levels: Vec<f32> = (0..n)
            .into_par_iter()
            .with_min_len(256)
            .map(|k| {
                let f = k as f64 / (n - 1) as f64;
                let lin = linear(f * f * t_max);
                255.0 * color::linear_to_srgb(filmic(exposure * lin) as f32)
            })
            .collect();
        let table = levels.iter().map(|v| color::to_byte_f64(*v as f64)).collect();
        Self { table, levels, inv: (((n - 1) * (n - 1)) as f64 / t_max) as f32 }
    }

    /// The byte for `t`: entry `⌊√(t · inv)⌋`; negative and NaN `t` give entry 0 (that of
    /// `t = 0`, black for every table here), `t ≥ t_max` the last entry.
    #[inline(always)]
    pub fn get(&self, t: f32) -> u8 {
        let k = (t.max(0.0) * self.inv).sqrt() as usize;
        self.table[k.min(LUT_SIZE - 1)]
    }
}

/// The table for linear relit values themselves (`t = lin`), for paths that produce
/// linear floats first.
pub fn linear_lut(exposure: f64) -> DisplayLut {
    let e = if exposure > 0.0 && exposure.is_finite() { exposure } else { 1.0 };
    DisplayLut::new(filmic_white() / e, e, |t| t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filmic_is_monotone_and_reaches_white() {
        let mut last = -1.0;
        for k in 0..1000 {
            let v = filmic(k as f64 * 0.02);
            assert!(v >= last);
            last = v;
        }
        assert_eq!(filmic(0.0), 0.0);
        assert!((filmic(filmic_white()) - 1.0).abs() < 1e-9);
        assert!(filmic(filmic_white() * 0.99) < 1.0);
    }

    #[test]
    fn lut_matches_the_direct_curve() {
        let lut = linear_lut(1.0);
        for x in [0.0f64, 1e-4, 0.01, 0.18, 0.5, 1.0, 3.0, 20.0] {
            let direct = color::to_byte_f64(255.0 * color::linear_to_srgb(filmic(x) as f32) as f64);
            let got = lut.get(x as f32);
            assert!((got as i32 - direct as i32).abs() <= 1, "{x}: {got} vs {direct}");
        }
        assert_eq!(lut.get(f32::NAN), 0);
        assert_eq!(lut.get(-1.0), 0);
    }
}
