//! Numerical quadrature shared by the stages.

use std::f64::consts::PI;

/// Gauss–Legendre nodes and weights on [−1, 1]: `Σ w_i f(x_i)` is exact for polynomials
/// of degree up to 2n − 1. Nodes by Newton's method on the Legendre polynomial P_n from the
/// guesses `cos(π(i + ¾)/(n + ½))`, in descending order (Press et al., *Numerical Recipes*,
/// §4.6 `gauleg`); the weights are `2 / ((1 − x²) P_n′(x)²)`.
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let legendre = |x: f64| {
        let (mut p0, mut p1) = (1.0, x);
        for k in 2..=n {
            let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
            p0 = p1;
            p1 = p2;
        }
        (p1, n as f64 * (x * p1 - p0) / (x * x - 1.0))
    };
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (p, dp) = legendre(x);
                let dx = p / dp;
                x -= dx;
                if dx.abs() < 1e-15 {
                    break;
                }
            }
            let (_, dp) = legendre(x);
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .unzip()
}
