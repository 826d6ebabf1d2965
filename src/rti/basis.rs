//! The per-pixel reflectance bases of RTI: the PTM biquadratic and RTIViewer's
//! hemispherical harmonics (HSH).
//!
//! Light vectors point from the surface toward the light, in the image frame:
//! x = image right, y = image up, z = toward the camera (the surface normal of a flat
//! artwork).
//!
//! # HSH basis
//! Gautron, Křivánek, Pattanaik & Bouatouch, "A novel hemispherical basis for accurate and
//! efficient rendering", EGSR 2004: the real spherical harmonics with cos θ replaced by
//! 2 cos θ − 1, scaled by √2 so they are orthonormal over the upper hemisphere. Vitrine uses
//! exactly the functions RTIViewer evaluates (`hshrti.cpp`), which differ from Gautron's
//! paper in the sign of the |m| = 2 terms, which carry (cos²θ − cos θ). Within band l the
//! index is l² + l + m; m < 0 are the cos(|m|φ) terms, m > 0 the sin(mφ) terms.
//! φ = atan2(l_y, l_x) in [0, 2π), θ = acos(l_z) clamped to at most π/2 − 0.04 (RTIViewer's
//! guard against the horizon).
//! With c = cos θ, s = √(c − c²):
//!
//! | k | l, m | H_k |
//! |---|------|-----|
//! | 0 | 0, 0 | 1/√(2π) |
//! | 1 | 1,−1 | √(6/π) cos φ · s |
//! | 2 | 1, 0 | √(3/(2π)) (2c − 1) |
//! | 3 | 1, 1 | √(6/π) sin φ · s |
//! | 4 | 2,−2 | √(30/π) cos 2φ (c² − c) |
//! | 5 | 2,−1 | √(30/π) cos φ (2c − 1) s |
//! | 6 | 2, 0 | √(5/(2π)) (6c² − 6c + 1) |
//! | 7 | 2, 1 | √(30/π) sin φ (2c − 1) s |
//! | 8 | 2, 2 | √(30/π) sin 2φ (c² − c) |
//! | 9 | 3,−3 | 2√(35/π) cos 3φ s³ |
//! | 10 | 3,−2 | √(210/π) cos 2φ (2c − 1)(c² − c) |
//! | 11 | 3,−1 | 2√(21/π) cos φ · s (5c² − 5c + 1) |
//! | 12 | 3, 0 | √(7/(2π)) (20c³ − 30c² + 12c − 1) |
//! | 13 | 3, 1 | 2√(21/π) sin φ · s (5c² − 5c + 1) |
//! | 14 | 3, 2 | √(210/π) sin 2φ (2c − 1)(c² − c) |
//! | 15 | 3, 3 | 2√(35/π) sin 3φ s³ |

use std::f64::consts::PI;

use std::sync::Arc;

use glam::{DVec3, Vec3};

use super::web::WebModel;

/// RTIViewer's clamp on the polar angle of HSH lights, in radians below the horizon.
pub const HSH_HORIZON_GUARD_RAD: f64 = 0.04;

/// The reflectance model of an RTI file: which functions of the light direction its
/// per-pixel coefficients weight.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Basis {
    /// The six PTM monomials (u², v², uv, u, v, 1).
    Ptm,
    /// Hemispherical harmonics with 4, 9 or 16 terms (orders 2, 3, 4).
    Hsh {
        /// Number of coefficients per colour channel: 4, 9 or 16 (`order²`).
        terms: usize,
    },
    /// A Relight web-format model ([`super::web`]): per channel, a constant and one weight
    /// per plane byte (dequantisation folded in), [`WebModel::weights`].
    Web(#[serde(skip)] Arc<WebModel>),
}

impl Basis {
    /// Coefficients per colour channel: 6 for PTM, the term count for HSH, the constant
    /// and one per plane for a web model.
    pub fn terms(&self) -> usize {
        match self {
            Self::Ptm => 6,
            Self::Hsh { terms } => *terms,
            Self::Web(m) => m.terms(),
        }
    }

    /// Evaluate every basis function for the unit light vector `dir` into `out`
    /// (`out.len() == self.terms()`). A web model's functions differ per channel; this
    /// gives their Rec. 709 luminance ([`Basis::eval_rgb`] gives each channel's).
    pub fn eval(&self, dir: Vec3, out: &mut [f64]) {
        match self {
            Self::Ptm => out.copy_from_slice(&ptm_basis(dir)),
            Self::Hsh { terms } => hsh_basis(dir, &mut out[..*terms]),
            Self::Web(m) => {
                for (o, w) in out.iter_mut().zip(m.weights(dir)) {
                    *o = crate::color::luminance(w);
                }
            }
        }
    }

    /// Every basis function per channel for the unit light vector `dir` into `out`
    /// (`out.len() == self.terms()`): the same in every channel but for web models.
    pub fn eval_rgb(&self, dir: Vec3, out: &mut [DVec3], scratch: &mut [f64]) {
        match self {
            Self::Web(m) => {
                for (o, w) in out.iter_mut().zip(m.weights(dir)) {
                    *o = w;
                }
            }
            _ => {
                self.eval(dir, scratch);
                for (o, v) in out.iter_mut().zip(scratch.iter()) {
                    *o = DVec3::splat(*v);
                }
            }
        }
    }
}

/// The PTM monomials `(u², v², uv, u, v, 1)` for a unit light vector (u = x, v = y).
/// Malzbender et al. 2001, Eq. 2.
pub fn ptm_basis(dir: Vec3) -> [f64; 6] {
    let (u, v) = (dir.x as f64, dir.y as f64);
    [u * u, v * v, u * v, u, v, 1.0]
}

/// RTIViewer's (θ, φ) for a light vector: φ = atan2(y, x) in [0, 2π), θ = acos(z) clamped
/// to at most π/2 − 0.04.
pub fn hsh_angles(dir: Vec3) -> (f64, f64) {
    let mut phi = (dir.y as f64).atan2(dir.x as f64);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    let theta = (dir.z as f64).clamp(-1.0, 1.0).acos().min(PI / 2.0 - HSH_HORIZON_GUARD_RAD);
    (theta, phi)
}

/// RTIViewer's HSH basis (see the module table) for a unit light vector.
pub fn hsh_basis(dir: Vec3, out: &mut [f64]) {
    let (theta, phi) = hsh_angles(dir);
    hsh_basis_angles(theta, phi, out);
}

/// The HSH basis at polar angle `theta` (from the normal) and azimuth `phi`, without the
/// horizon clamp. `out.len()` is 1, 4, 9 or 16 (or any prefix length).
pub fn hsh_basis_angles(theta: f64, phi: f64, out: &mut [f64]) {
    let c = theta.cos();
    let c2 = c * c;
    let cs = (c - c2).max(0.0);
    let s = cs.sqrt();
    let t = 2.0 * c - 1.0;
    let (s1, c1) = phi.sin_cos();
    let (s2, c2p) = (2.0 * phi).sin_cos();
    let (s3, c3) = (3.0 * phi).sin_cos();
    let all = [
        1.0 / (2.0 * PI).sqrt(),
        (6.0 / PI).sqrt() * c1 * s,
        (3.0 / (2.0 * PI)).sqrt() * t,
        (6.0 / PI).sqrt() * s1 * s,
        (30.0 / PI).sqrt() * c2p * (c2 - c),
        (30.0 / PI).sqrt() * c1 * t * s,
        (5.0 / (2.0 * PI)).sqrt() * (1.0 - 6.0 * c + 6.0 * c2),
        (30.0 / PI).sqrt() * s1 * t * s,
        (30.0 / PI).sqrt() * s2 * (c2 - c),
        2.0 * (35.0 / PI).sqrt() * c3 * cs * s,
        (210.0 / PI).sqrt() * c2p * t * (c2 - c),
        2.0 * (21.0 / PI).sqrt() * c1 * s * (1.0 - 5.0 * c + 5.0 * c2),
        (7.0 / (2.0 * PI)).sqrt() * (-1.0 + 12.0 * c - 30.0 * c2 + 20.0 * c2 * c),
        2.0 * (21.0 / PI).sqrt() * s1 * s * (1.0 - 5.0 * c + 5.0 * c2),
        (210.0 / PI).sqrt() * s2 * t * (c2 - c),
        2.0 * (35.0 / PI).sqrt() * s3 * cs * s,
    ];
    let n = out.len().min(16);
    out[..n].copy_from_slice(&all[..n]);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gram matrix of the 16 HSH functions over the upper hemisphere by Gauss–Legendre
    /// quadrature in cos θ and the trapezoid rule in φ (exact for these trigonometric
    /// polynomials); it must be the identity.
    #[test]
    fn hsh_gram_matrix_is_identity_over_the_hemisphere() {
        let (nodes, weights) = crate::quadrature::gauss_legendre(48);
        let n_phi = 64;
        let mut gram = [[0.0f64; 16]; 16];
        let mut h = [0.0f64; 16];
        for (x, w) in nodes.iter().zip(&weights) {
            // Map [-1, 1] to cos θ in [0, 1]; dω = d(cos θ) dφ.
            let c = 0.5 * (x + 1.0);
            let theta = c.acos();
            for j in 0..n_phi {
                let phi = 2.0 * PI * j as f64 / n_phi as f64;
                hsh_basis_angles(theta, phi, &mut h);
                let dw = 0.5 * w * 2.0 * PI / n_phi as f64;
                for a in 0..16 {
                    for b in 0..16 {
                        gram[a][b] += h[a] * h[b] * dw;
                    }
                }
            }
        }
        for (a, row) in gram.iter().enumerate() {
            for (b, g) in row.iter().enumerate() {
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((g - want).abs() < 1e-9, "G[{a}][{b}] = {g}");
            }
        }
    }

    #[test]
    fn hsh_matches_gautron_band_structure() {
        // At the pole (θ = 0) only the m = 0 terms are non-zero, each sqrt((2l+1)/(2π)).
        let mut h = [0.0; 16];
        hsh_basis_angles(0.0, 0.3, &mut h);
        for (k, v) in h.iter().enumerate() {
            let expected = match k {
                0 => (1.0 / (2.0 * PI)).sqrt(),
                2 => (3.0 / (2.0 * PI)).sqrt(),
                6 => (5.0 / (2.0 * PI)).sqrt(),
                12 => (7.0 / (2.0 * PI)).sqrt(),
                _ => 0.0,
            };
            assert!((v - expected).abs() < 1e-12, "H_{k}(pole) = {v}");
        }
    }

    #[test]
    fn hsh_angles_follow_rtiviewer() {
        let (theta, phi) = hsh_angles(Vec3::new(0.0, -1.0, 0.0));
        assert!((phi - 1.5 * PI).abs() < 1e-6);
        assert!((theta - (PI / 2.0 - 0.04)).abs() < 1e-12);
        let (theta, _) = hsh_angles(Vec3::Z);
        assert_eq!(theta, 0.0);
    }

    #[test]
    fn ptm_basis_monomials() {
        let b = ptm_basis(Vec3::new(0.6, -0.8, 0.0));
        let want = [0.36, 0.64, -0.48, 0.6, -0.8, 1.0];
        for (a, w) in b.iter().zip(want) {
            assert!((a - w).abs() < 1e-6);
        }
    }
}
