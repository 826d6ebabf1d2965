//! Photometric building blocks: beam models, colour temperature, irradiance from polygons
//! (Lambert's formula and quadrature), and sky luminance models.

use std::f64::consts::PI;

use glam::DVec3;

pub use crate::quadrature::gauss_legendre;

/// A smooth rotationally symmetric beam `I(θ) = I₀ exp(−a θ^p)` through the two points a
/// datasheet gives: 50 % of peak at half the beam angle, 10 % at half the field angle;
/// zero from 90° on (a spot shines forward only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamModel {
    /// On-axis intensity I₀, candela (a 35 W halogen 24° spot peaks near 7 400 cd).
    pub peak_cd: f64,
    /// Half the beam angle, radians: where the intensity is 50 % of peak (0.21 for a 24°
    /// spot).
    pub beam_half_rad: f64,
    /// Half the field angle, radians: where the intensity is 10 % of peak (0.35 for a 40°
    /// field).
    pub field_half_rad: f64,
    a: f64,
    p: f64,
}

impl BeamModel {
    /// Requires 0 < beam < field < 180° (full angles, radians here).
    pub fn new(peak_cd: f64, beam_rad: f64, field_rad: f64) -> Self {
        let (b, f) = (beam_rad / 2.0, field_rad / 2.0);
        // ln 2 = a b^p, ln 10 = a f^p.
        let p = (10f64.ln() / 2f64.ln()).ln() / (f / b).ln();
        let a = 2f64.ln() / b.powf(p);
        Self { peak_cd, beam_half_rad: b, field_half_rad: f, a, p }
    }

    /// Intensity at angle `theta` (radians) from the beam axis, candela.
    pub fn intensity_cd(&self, theta: f64) -> f64 {
        if !(0.0..PI / 2.0).contains(&theta) {
            return 0.0;
        }
        self.peak_cd * (-self.a * theta.powf(self.p)).exp()
    }

    /// Luminous flux, lumens: 2π ∫ I(θ) sin θ dθ by Gauss–Legendre quadrature.
    pub fn flux_lm(&self) -> f64 {
        let (x, w) = gauss_legendre(64);
        let half = PI / 4.0;
        2.0 * PI
            * x.iter()
                .zip(&w)
                .map(|(x, w)| {
                    let t = half * (x + 1.0);
                    w * half * self.intensity_cd(t) * t.sin()
                })
                .sum::<f64>()
    }
}

/// Linear Rec. 709 RGB of a blackbody-like source of correlated colour temperature `cct_k`,
/// scaled to unit luminance (Y = 1). CIE xy on the Planckian locus from the cubic
/// approximation of Kim et al. (2002), valid 1 667–25 000 K
/// ([`crate::color::adapt::planckian_xy`]).
pub fn cct_to_rgb(cct_k: f64) -> DVec3 {
    let (x, y) = crate::color::adapt::planckian_xy(cct_k);
    crate::color::adapt::xy_to_rgb(x, y)
}

/// The part of a planar polygon on the positive side of the plane through `p` with
/// normal `n` (Sutherland–Hodgman).
pub fn clip_to_halfspace(polygon: &[DVec3], p: DVec3, n: DVec3) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(polygon.len() + 2);
    let side = |v: DVec3| n.dot(v - p);
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
        let (da, db) = (side(a), side(b));
        if da > 0.0 {
            out.push(a);
        }
        if (da > 0.0) != (db > 0.0) && da != db {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

/// Illuminance at `p` (surface normal `n`) from a uniform Lambertian polygon of luminance 1
/// cd/m²: Lambert's formula `E = ½ |Σ_i β_i (n · ĝ_i)|` with β_i the angle subtended by
/// edge i and ĝ_i the unit normal of the plane through `p` and that edge. The polygon is
/// first clipped to the half-space in front of the surface, so light from behind it
/// contributes nothing. Multiply by the luminance for lux.
pub fn polygon_irradiance(p: DVec3, n: DVec3, polygon: &[DVec3]) -> f64 {
    let clipped = clip_to_halfspace(polygon, p, n);
    if clipped.len() < 3 {
        return 0.0;
    }
    let mut sum = 0.0;
    for i in 0..clipped.len() {
        let a = clipped[i] - p;
        let b = clipped[(i + 1) % clipped.len()] - p;
        let cross = a.cross(b);
        let len = cross.length();
        if len < 1e-300 {
            continue;
        }
        let beta = len.atan2(a.dot(b));
        sum += beta * n.dot(cross / len);
    }
    0.5 * sum.abs()
}

/// Illuminance at `p` (normal `n`) from a planar polygon whose luminance depends on the
/// direction of view: `E = ∫ L(ω) (n·ω) dω` over the part in front of the surface, by
/// [`polygon_solid_integral`].
pub fn polygon_integral(
    p: DVec3,
    n: DVec3,
    polygon: &[DVec3],
    order: usize,
    luminance: impl Fn(DVec3) -> f64,
) -> f64 {
    let clipped = clip_to_halfspace(polygon, p, n);
    polygon_solid_integral(p, &clipped, order, |omega| luminance(omega) * n.dot(omega).max(0.0))
}

/// `∫ f(ω) dω` over the directions from `p` through a planar polygon, integrated over its
/// area with the Jacobian `cos β / r²` by Gauss–Legendre quadrature (`order` nodes a side)
/// on the triangles of a fan (Duffy's collapse maps each to a square).
///
/// The Jacobian varies on the scale of the distance from `p`, so a triangle is quartered
/// (at its edges' midpoints) while it is larger than [`SUBDIVIDE_RATIO`] times its distance
/// from `p`: the triangles shrink toward the foot of the perpendicular from `p`, and an
/// opening 20 km wide 1 m above `p` is integrated as well as one 2 m wide (a fixed rule
/// over the area put almost no nodes where the opening is nearest). Smooth integrands
/// converge exponentially in `order` on every triangle.
pub fn polygon_solid_integral(
    p: DVec3,
    polygon: &[DVec3],
    order: usize,
    f: impl Fn(DVec3) -> f64,
) -> f64 {
    if polygon.len() < 3 {
        return 0.0;
    }
    let rule = gauss_legendre(order);
    let a = polygon[0];
    let mut total = 0.0;
    for i in 1..polygon.len() - 1 {
        total += triangle_solid_integral(p, [a, polygon[i], polygon[i + 1]], &rule, &f, 0);
    }
    total
}

/// A triangle is quartered while its circumradius (about its centroid) exceeds this
/// fraction of its least distance from the point it is seen from.
pub const SUBDIVIDE_RATIO: f64 = 0.5;

/// Quarterings at most (an opening 10⁸ times its distance still resolves).
const MAX_SUBDIVISIONS: usize = 40;

fn triangle_solid_integral(
    p: DVec3,
    [a, b, c]: [DVec3; 3],
    rule: &(Vec<f64>, Vec<f64>),
    f: &impl Fn(DVec3) -> f64,
    depth: usize,
) -> f64 {
    let normal2 = (b - a).cross(c - a);
    let area2 = normal2.length();
    if area2.is_nan() || area2 <= 1e-300 {
        return 0.0;
    }
    let plane_n = normal2 / area2;
    let centroid = (a + b + c) / 3.0;
    let radius = [a, b, c].iter().map(|v| v.distance(centroid)).fold(0.0, f64::max);
    let height = plane_n.dot(p - a).abs();
    let near = (p.distance(centroid) - radius).max(height);
    if radius > SUBDIVIDE_RATIO * near && depth < MAX_SUBDIVISIONS {
        let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
        return [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            .into_iter()
            .map(|t| triangle_solid_integral(p, t, rule, f, depth + 1))
            .sum();
    }
    let (x, w) = rule;
    let mut total = 0.0;
    for (xi, wi) in x.iter().zip(w) {
        let u = 0.5 * (xi + 1.0);
        for (xj, wj) in x.iter().zip(w) {
            let v = 0.5 * (xj + 1.0);
            // Duffy: (u, v) in the square to the triangle; Jacobian u.
            let q = a + (b - a) * u * (1.0 - v) + (c - a) * u * v;
            let d = q - p;
            let r2 = d.length_squared();
            if r2.is_nan() || r2 <= 0.0 {
                continue;
            }
            let omega = d / r2.sqrt();
            let cos_emitter = plane_n.dot(omega).abs();
            let jac = area2 * u * 0.25;
            total += wi * wj * jac * f(omega) * cos_emitter / r2;
        }
    }
    total
}

/// The sun's mean angular radius (half its 0.533° diameter, the Astronomical Almanac's
/// mean), radians.
pub const SUN_ANGULAR_RADIUS_RAD: f64 = 0.2666 * PI / 180.0;

/// Points of the disc pattern of [`disc_fraction`].
const DISC_POINTS: usize = 64;

/// The fraction of a disc of angular radius `radius_rad` around the unit direction
/// `centre` whose directions pass `hit` (the part of the sun seen through an opening):
/// [`DISC_POINTS`] directions in a sunflower pattern of equal areas, so a disc cut by an
/// opening's edge counts the part inside to within 1/64.
pub fn disc_fraction(centre: DVec3, radius_rad: f64, hit: impl Fn(DVec3) -> bool) -> f64 {
    let (t, b) = centre.any_orthonormal_pair();
    let golden = PI * (3.0 - 5f64.sqrt());
    let inside = (0..DISC_POINTS)
        .filter(|&i| {
            let r = radius_rad * ((i as f64 + 0.5) / DISC_POINTS as f64).sqrt();
            let a = golden * i as f64;
            let d = (centre + (t * a.cos() + b * a.sin()) * r.tan()).normalize_or_zero();
            hit(d)
        })
        .count();
    inside as f64 / DISC_POINTS as f64
}

/// Solid angle (sr) of a planar polygon seen from `p`: Van Oosterom & Strackee's triangle
/// formula (IEEE Trans. Biomed. Eng. 30, 1983) summed over a fan, signed so that concave
/// polygons come out right.
pub fn polygon_solid_angle(p: DVec3, polygon: &[DVec3]) -> f64 {
    if polygon.len() < 3 {
        return 0.0;
    }
    let a = polygon[0] - p;
    let mut total = 0.0;
    for i in 1..polygon.len() - 1 {
        let (b, c) = (polygon[i] - p, polygon[i + 1] - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c));
        let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
        total += 2.0 * num.atan2(den);
    }
    total.abs()
}

/// Sky luminance relative to the zenith, for a view direction `omega` (world, +Y up) and,
/// for the clear sky, the direction toward the sun. Below the horizon the sky is black.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SkyShape {
    /// The same luminance in every direction above the horizon: 1.
    Uniform,
    /// CIE standard overcast (Moon & Spencer 1942; CIE S 003): (1 + 2 sin γ) / 3.
    Overcast,
    /// CIE clear sky (CIE 110-1994 / Kittler 1967):
    /// `f(χ) φ(ζ) / (f(Z_s) φ(0))`, `f(χ) = 0.91 + 10 e^{−3χ} + 0.45 cos²χ`,
    /// `φ(ζ) = 1 − e^{−0.32 / cos ζ}`.
    Clear {
        /// Unit vector toward the sun, world (+Y up).
        sun: DVec3,
    },
}

impl SkyShape {
    /// Luminance toward `omega` (unit, world, pointing from the room to the sky) over the
    /// zenith's: 1 at the zenith, 0 at and below the horizon; γ is the elevation of `omega`,
    /// χ its angle to the sun, ζ its zenith angle.
    pub fn relative_luminance(&self, omega: DVec3) -> f64 {
        let sin_gamma = omega.y;
        if sin_gamma <= 0.0 {
            return 0.0;
        }
        match self {
            Self::Uniform => 1.0,
            Self::Overcast => (1.0 + 2.0 * sin_gamma) / 3.0,
            Self::Clear { sun } => {
                let f = |chi: f64| 0.91 + 10.0 * (-3.0 * chi).exp() + 0.45 * chi.cos().powi(2);
                let phi = |cos_zeta: f64| 1.0 - (-0.32 / cos_zeta).exp();
                let chi = omega.dot(*sun).clamp(-1.0, 1.0).acos();
                let zs = sun.y.clamp(-1.0, 1.0).acos();
                f(chi) * phi(sin_gamma) / (f(zs) * phi(1.0))
            }
        }
    }

    /// Horizontal illuminance of the sky for zenith luminance 1 cd/m²: ∫ L cos ζ dω over
    /// the upper hemisphere (π uniform, 7π/9 overcast; quadrature for the clear sky).
    pub fn horizontal_illuminance_per_zenith_nit(&self) -> f64 {
        match self {
            Self::Uniform => PI,
            Self::Overcast => 7.0 * PI / 9.0,
            Self::Clear { .. } => {
                let (x, w) = gauss_legendre(48);
                let n_phi = 192;
                let mut sum = 0.0;
                for (xi, wi) in x.iter().zip(&w) {
                    let mu = 0.5 * (xi + 1.0); // cos ζ
                    let s = (1.0 - mu * mu).sqrt();
                    for j in 0..n_phi {
                        let a = 2.0 * PI * (j as f64 + 0.5) / n_phi as f64;
                        let omega = DVec3::new(s * a.cos(), mu, s * a.sin());
                        sum += 0.5
                            * wi
                            * (2.0 * PI / n_phi as f64)
                            * self.relative_luminance(omega)
                            * mu;
                    }
                }
                sum
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beam_model_hits_its_two_points() {
        let b = BeamModel::new(7400.0, 24f64.to_radians(), 40f64.to_radians());
        assert!((b.intensity_cd(12f64.to_radians()) - 3700.0).abs() < 1e-9);
        assert!((b.intensity_cd(20f64.to_radians()) - 740.0).abs() < 1e-9);
        assert_eq!(b.intensity_cd(0.0), 7400.0);
        assert_eq!(b.intensity_cd(1.6), 0.0);
    }

    #[test]
    fn lambert_formula_known_answers() {
        // A huge polygon filling the hemisphere gives π.
        let big = 1e6;
        let poly = [
            DVec3::new(-big, -big, 1.0),
            DVec3::new(big, -big, 1.0),
            DVec3::new(big, big, 1.0),
            DVec3::new(-big, big, 1.0),
        ];
        let e = polygon_irradiance(DVec3::ZERO, DVec3::Z, &poly);
        assert!((e - PI).abs() < 1e-5, "{e}");
        // Behind the surface: nothing.
        let behind: Vec<DVec3> = poly.iter().map(|v| DVec3::new(v.x, v.y, -1.0)).collect();
        assert_eq!(polygon_irradiance(DVec3::ZERO, DVec3::Z, &behind), 0.0);
    }

    #[test]
    fn quadrature_agrees_with_lambert_for_uniform_polygons() {
        let poly = [
            DVec3::new(-0.3, 1.0, -0.2),
            DVec3::new(0.5, 1.2, -0.1),
            DVec3::new(0.4, 1.1, 0.6),
            DVec3::new(-0.2, 0.9, 0.5),
        ];
        let p = DVec3::ZERO;
        let n = DVec3::new(0.1, 1.0, 0.2).normalize();
        let exact = polygon_irradiance(p, n, &poly);
        let quad = polygon_integral(p, n, &poly, 24, |_| 1.0);
        assert!((exact - quad).abs() < 1e-10 * exact, "{exact} vs {quad}");
        // And the solid angle by quadrature against Van Oosterom–Strackee.
        let omega = polygon_solid_angle(p, &poly);
        let quad = polygon_solid_integral(p, &poly, 24, |_| 1.0);
        assert!((omega - quad).abs() < 1e-10 * omega, "{omega} vs {quad}");
        // A cube face seen from the centre: 4π/6.
        let face = [
            DVec3::new(-1.0, -1.0, 1.0),
            DVec3::new(1.0, -1.0, 1.0),
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(-1.0, 1.0, 1.0),
        ];
        assert!((polygon_solid_angle(p, &face) - 4.0 * PI / 6.0).abs() < 1e-12);
    }

    #[test]
    fn cct_is_white_at_d65_and_warm_at_3000() {
        // 6 504 K on the Planckian locus is near, not at, D65 (which lies slightly off the
        // locus, toward green): within 7 % of white per channel.
        let d65 = cct_to_rgb(6504.0);
        assert!((d65 / d65.max_element() - DVec3::ONE).abs().max_element() < 0.07, "{d65}");
        let warm = cct_to_rgb(3000.0);
        assert!(warm.x > warm.y && warm.y > warm.z);
        assert!((crate::color::luminance(warm) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn overcast_horizontal_illuminance_by_quadrature() {
        // 7π/9 for the overcast sky, checked against the clear-sky quadrature machinery
        // applied to the overcast formula.
        let (x, w) = gauss_legendre(32);
        let e: f64 = x
            .iter()
            .zip(&w)
            .map(|(x, w)| {
                let mu = 0.5 * (x + 1.0);
                0.5 * w
                    * 2.0
                    * PI
                    * SkyShape::Overcast.relative_luminance(DVec3::new(
                        (1.0 - mu * mu).sqrt(),
                        mu,
                        0.0,
                    ))
                    * mu
            })
            .sum();
        assert!((e - 7.0 * PI / 9.0).abs() < 1e-12);
    }
}
