//! Real spherical harmonics of an environment map, and their rotation.
//!
//! Basis: Ramamoorthi & Hanrahan, "An efficient representation for irradiance environment
//! maps" (SIGGRAPH 2001), real, orthonormal on the sphere, **without** the Condon–Shortley
//! phase, written in the world x, y, z of the direction (z is the polar axis of the basis,
//! whatever the world's up). Coefficient `l² + l + m` holds `Y_lm`, so order 3 runs
//! Y00, Y1−1 (∝ y), Y10 (∝ z), Y11 (∝ x), Y2−2 (∝ xy), Y2−1 (∝ yz), Y20 (∝ 3z² − 1),
//! Y21 (∝ xz), Y22 (∝ x² − y²). "Order" counts bands: order n has n² coefficients.
//!
//! `Y_lm = √2 K_lm P_l^|m|(z) · {cos, sin}(|m| φ)` for m ≷ 0 and `K_l0 P_l^0(z)`, with
//! `K_lm = √((2l+1)/(4π) · (l−m)!/(l+m)!)`; `P_l^m(z) sin^m` parts are evaluated as
//! `Q_l^m(z) · {Re, Im}((x + iy)^m)` so no trigonometry is needed.

use std::f64::consts::PI;

use glam::{DMat3, DVec3};

use super::latlong::LatLong;
use crate::quadrature::gauss_legendre;

/// The largest order (number of bands) supported.
pub const MAX_ORDER: usize = 8;

/// Evaluate the `order²` basis functions at a unit direction into `out`.
pub fn basis(order: usize, d: DVec3, out: &mut [f64]) {
    debug_assert!(order <= MAX_ORDER && out.len() >= order * order);
    let (x, y, z) = (d.x, d.y, d.z);
    // (x + iy)^m as (re, im).
    let mut re = [0.0; MAX_ORDER];
    let mut im = [0.0; MAX_ORDER];
    re[0] = 1.0;
    for m in 1..order {
        re[m] = re[m - 1] * x - im[m - 1] * y;
        im[m] = re[m - 1] * y + im[m - 1] * x;
    }
    for m in 0..order {
        // Q_m^m = (2m − 1)!!, then the upward recurrence in l.
        let mut q_prev = 0.0;
        let mut q = (1..=m).map(|k| (2 * k - 1) as f64).product::<f64>();
        for l in m..order {
            if l == m + 1 {
                q_prev = q;
                q *= z * (2 * m + 1) as f64;
            } else if l > m + 1 {
                let next =
                    (z * (2 * l - 1) as f64 * q - (l + m - 1) as f64 * q_prev) / (l - m) as f64;
                q_prev = q;
                q = next;
            }
            let k = norm(l, m);
            let base = l * l + l;
            if m == 0 {
                out[base] = k * q;
            } else {
                let s = std::f64::consts::SQRT_2 * k * q;
                out[base + m] = s * re[m];
                out[base - m] = s * im[m];
            }
        }
    }
}

/// `K_lm`.
fn norm(l: usize, m: usize) -> f64 {
    let ratio: f64 = ((l - m + 1)..=(l + m)).map(|k| k as f64).product::<f64>().recip();
    ((2 * l + 1) as f64 / (4.0 * PI) * ratio).sqrt()
}

/// Project a map: `c_i = ∫ L(ω) Y_i(ω) dω`, each texel taken at its centre with its exact
/// solid angle. RGB per coefficient.
pub fn project(map: &LatLong, order: usize) -> Vec<DVec3> {
    let n = order * order;
    let mut coeffs = vec![DVec3::ZERO; n];
    let mut y = vec![0.0; n];
    for j in 0..map.height() {
        let omega = map.texel_solid_angle(j);
        for i in 0..map.width() {
            let l = map.get(i, j).as_dvec3();
            if l == DVec3::ZERO {
                continue;
            }
            basis(order, map.texel_direction(i, j), &mut y);
            for (c, yk) in coeffs.iter_mut().zip(&y) {
                *c += l * (yk * omega);
            }
        }
    }
    coeffs
}

/// Evaluate the expansion at a unit direction.
pub fn evaluate(coeffs: &[DVec3], d: DVec3) -> DVec3 {
    let order = (coeffs.len() as f64).sqrt().round() as usize;
    let mut y = vec![0.0; order * order];
    basis(order, d, &mut y);
    coeffs.iter().zip(&y).map(|(c, yk)| *c * *yk).sum()
}

/// Irradiance on a plane with unit normal `n` from an expansion of order ≥ 3, by
/// Ramamoorthi & Hanrahan's convolution with the clamped cosine (Â₀ = π, Â₁ = 2π/3,
/// Â₂ = π/4; higher bands are dropped, as the cosine lobe's odd bands vanish and Â₄ is
/// −π/24).
pub fn irradiance(coeffs: &[DVec3], n: DVec3) -> DVec3 {
    let order = ((coeffs.len() as f64).sqrt().round() as usize).min(5);
    let a = [PI, 2.0 * PI / 3.0, PI / 4.0, 0.0, -PI / 24.0];
    let mut y = vec![0.0; order * order];
    basis(order, n, &mut y);
    (0..order)
        .map(|l| (l * l..(l + 1) * (l + 1)).map(|k| coeffs[k] * y[k]).sum::<DVec3>() * a[l])
        .sum()
}

/// Coefficients of the map rotated by `rotation` (the new map at `R ω` is the old at ω):
/// per band, `M_ij = ∫ Y_i(ω) Y_j(R⁻¹ω) dω`, integrated by a product Gauss–Legendre ×
/// uniform-φ rule exact for the band's polynomials, so the rotation is exact to rounding.
pub fn rotate(coeffs: &[DVec3], rotation: DMat3) -> Vec<DVec3> {
    let order = (coeffs.len() as f64).sqrt().round() as usize;
    let n = order * order;
    let inverse = rotation.transpose();
    let (zs, ws) = gauss_legendre(order + 1);
    let n_phi = 2 * order + 1;
    let mut y = vec![0.0; n];
    let mut yr = vec![0.0; n];
    let mut matrix = vec![0.0; n * n];
    for (z, w) in zs.iter().zip(&ws) {
        let s = (1.0 - z * z).max(0.0).sqrt();
        for k in 0..n_phi {
            let phi = 2.0 * PI * k as f64 / n_phi as f64;
            let d = DVec3::new(s * phi.cos(), s * phi.sin(), *z);
            let weight = w * 2.0 * PI / n_phi as f64;
            basis(order, d, &mut y);
            basis(order, inverse * d, &mut yr);
            for l in 0..order {
                for i in l * l..(l + 1) * (l + 1) {
                    for j in l * l..(l + 1) * (l + 1) {
                        matrix[i * n + j] += weight * y[i] * yr[j];
                    }
                }
            }
        }
    }
    (0..n).map(|i| (0..n).map(|j| coeffs[j] * matrix[i * n + j]).sum()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_three_matches_the_ramamoorthi_hanrahan_table() {
        let d = DVec3::new(0.3, -0.5, 0.7).normalize();
        let (x, y, z) = (d.x, d.y, d.z);
        let expect = [
            0.282095,
            0.488603 * y,
            0.488603 * z,
            0.488603 * x,
            1.092548 * x * y,
            1.092548 * y * z,
            0.315392 * (3.0 * z * z - 1.0),
            1.092548 * x * z,
            0.546274 * (x * x - y * y),
        ];
        let mut got = [0.0; 9];
        basis(3, d, &mut got);
        for (g, e) in got.iter().zip(expect) {
            assert!((g - e).abs() < 2e-6, "{got:?}");
        }
    }

    #[test]
    fn basis_is_orthonormal_to_order_five() {
        let order = 5;
        let n = order * order;
        let (zs, ws) = gauss_legendre(12);
        let n_phi = 24;
        let mut gram = vec![0.0; n * n];
        let mut y = vec![0.0; n];
        for (z, w) in zs.iter().zip(&ws) {
            let s = (1.0 - z * z).sqrt();
            for k in 0..n_phi {
                let phi = 2.0 * PI * (k as f64 + 0.3) / n_phi as f64;
                basis(order, DVec3::new(s * phi.cos(), s * phi.sin(), *z), &mut y);
                for i in 0..n {
                    for j in 0..n {
                        gram[i * n + j] += w * 2.0 * PI / n_phi as f64 * y[i] * y[j];
                    }
                }
            }
        }
        for i in 0..n {
            for j in 0..n {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((gram[i * n + j] - e).abs() < 1e-12, "G[{i}][{j}] = {}", gram[i * n + j]);
            }
        }
    }

    #[test]
    fn rotation_commutes_with_evaluation() {
        let coeffs: Vec<DVec3> =
            (0..25).map(|k| DVec3::new(k as f64 * 0.1 - 1.0, (k * k % 7) as f64, 0.5)).collect();
        let r = DMat3::from_axis_angle(DVec3::new(0.2, 1.0, -0.4).normalize(), 0.9);
        let rotated = rotate(&coeffs, r);
        for d in [
            DVec3::X,
            DVec3::new(0.3, -0.5, 0.7).normalize(),
            DVec3::new(-0.9, 0.1, 0.2).normalize(),
        ] {
            let a = evaluate(&rotated, r * d);
            let b = evaluate(&coeffs, d);
            assert!((a - b).length() < 1e-11, "{a} vs {b}");
        }
    }
}
