//! The per-artwork light sums of Ludwig & Meyer's Eq. 3: an RTI pixel lit by many lights is
//! `Σ_i a_i S_i` with `S_i = Σ_k (E_k / E_c) φ_i(l_k)` independent of the pixel, so each
//! environment (or lighting point on the artwork) costs one set of sums, and every pixel a
//! dot product.
//!
//! Directions are in the artwork frame (x image right, y image up, z the normal); only
//! light in front of the artwork (z > 0) counts. `E_c` is the capture light's illuminance
//! at normal incidence, so a single light of `E_c` reproduces the capture.
//!
//! Ways to the sums, each a method of `vitrine relight`:
//! - [`Sums::from_lights`]: sampled directional lights (the paper's method);
//! - [`Sums::ptm_moments`]: the PTM sums integrated exactly over every texel of a map from
//!   its zeroth, first and second moments (texels straddling the artwork's horizon are cut
//!   into 8×8 parts), no sampling;
//! - [`Sums::from_texels`]: any basis summed over the map's texels (`hsh-direct`: the map
//!   projected onto the HSH basis over the upper hemisphere);
//! - [`Sums::hsh_from_sh`]: the paper's HSH pipeline — order-3 SH of the map, rotated into
//!   the artwork frame, through Gautron's change of basis `T_ij = ∫_{Ω+} H_i Y_j dω`.

use glam::DVec3;

use super::frame::ArtworkFrame;
use crate::color::luminance;
use crate::envmap::{sh, LatLong};
use crate::quadrature::gauss_legendre;
use crate::rti::basis::{hsh_basis_angles, Basis};
use crate::sampling::DirLight;

/// Light sums for one RTI basis, RGB, already divided by `E_c`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sums {
    /// The basis the terms are of (the six PTM monomials, or HSH of 4, 9 or 16 terms).
    pub basis: Basis,
    /// `S_i` per basis function (PTM: u², v², uv, u, v, 1; HSH: RTIViewer's order).
    pub terms: Vec<DVec3>,
    /// `Σ_k E_k / E_c` over the lights in front: the weight that normalises the sRGB decode.
    pub weight: DVec3,
    /// `Σ_k (E_k / E_c) l_k·z`: the illuminance on the artwork over `E_c` (for exposure).
    pub illuminance: DVec3,
}

/// Scratch for one light's basis values, per channel and shared.
struct Phi {
    rgb: Vec<DVec3>,
    scalar: Vec<f64>,
}

impl Phi {
    fn of(basis: &Basis) -> Self {
        Self { rgb: vec![DVec3::ZERO; basis.terms()], scalar: vec![0.0; basis.terms()] }
    }
}

/// Split of a texel against the artwork's plane.
enum Side {
    Front,
    Behind,
    Straddles,
}

/// Which side of the artwork's plane (normal `n`) each texel of a map lies on, from its
/// corners, edge midpoints and centre: the nine directions of every texel come from
/// tables of the half-texel steps in φ and θ (the same values `latlong::direction` gives,
/// without its trigonometry per texel).
struct Sides {
    n: DVec3,
    /// `(sin, cos)` of φ at column `k / 2`, `k` in `0..=2w`.
    phi: Vec<(f64, f64)>,
    /// `(sin, cos)` of θ at row `k / 2`, `k` in `0..=2h`.
    theta: Vec<(f64, f64)>,
}

impl Sides {
    fn new(map: &LatLong, n: DVec3) -> Self {
        let (w, h) = (map.width() as f64, map.height() as f64);
        let phi = (0..=2 * map.width())
            .map(|k| (std::f64::consts::TAU * (k as f64 * 0.5 / w)).sin_cos())
            .collect();
        let theta = (0..=2 * map.height())
            .map(|k| (std::f64::consts::PI * (k as f64 * 0.5 / h)).sin_cos())
            .collect();
        Self { n, phi, theta }
    }

    fn of(&self, i: usize, j: usize) -> Side {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for a in 0..3 {
            let (sp, cp) = self.phi[2 * i + a];
            for b in 0..3 {
                let (st, ct) = self.theta[2 * j + b];
                let c = self.n.dot(DVec3::new(-st * sp, ct, st * cp));
                lo = lo.min(c);
                hi = hi.max(c);
            }
        }
        if lo > 0.0 {
            Side::Front
        } else if hi <= 0.0 {
            Side::Behind
        } else {
            Side::Straddles
        }
    }
}

/// The geometry [`Sums::ptm_moments`] weighs each texel's radiance by, for maps of one size
/// seen against one plane: per texel not wholly behind it, the solid angle, first moment
/// (3) and second moment (xx yy zz xy xz yz) of its part in front — the whole texel in
/// closed form, or a straddling texel's parts summed. The same for every node of a grid
/// (one size, one normal): the last table made is kept.
struct MomentTable {
    size: (usize, usize),
    n: DVec3,
    texels: Vec<(u32, [f64; 10])>,
}

impl MomentTable {
    fn of(map: &LatLong, n: DVec3) -> std::sync::Arc<Self> {
        use std::sync::{Arc, Mutex};
        static LAST: Mutex<Option<Arc<MomentTable>>> = Mutex::new(None);
        let size = (map.width(), map.height());
        let kept = LAST.lock().ok().and_then(|last| last.clone());
        if let Some(t) = kept.filter(|t| t.size == size && t.n == n) {
            return t;
        }
        let t = Arc::new(Self::new(map, n));
        if let Ok(mut last) = LAST.lock() {
            *last = Some(t.clone());
        }
        t
    }

    fn new(map: &LatLong, n: DVec3) -> Self {
        let g = map.geometry();
        let sides = Sides::new(map, n);
        let mut texels = Vec::new();
        for j in 0..map.height() {
            for i in 0..map.width() {
                let mut e = [0.0; 10];
                match sides.of(i, j) {
                    Side::Behind => continue,
                    Side::Front => {
                        e[0] = g.solid_angle(j);
                        e[1..4].copy_from_slice(&g.moment(i, j).to_array());
                        e[4..].copy_from_slice(&g.second_moment(i, j));
                    }
                    Side::Straddles => straddling_parts(map, i, j, n, |d, omega| {
                        e[0] += omega;
                        for a in 0..3 {
                            e[1 + a] += d[a] * omega;
                        }
                        let q = [d.x * d.x, d.y * d.y, d.z * d.z, d.x * d.y, d.x * d.z, d.y * d.z];
                        for (acc, q) in e[4..].iter_mut().zip(q) {
                            *acc += q * omega;
                        }
                    }),
                }
                texels.push(((j * map.width() + i) as u32, e));
            }
        }
        Self { size: (map.width(), map.height()), n, texels }
    }
}

/// Parts per side of a texel straddling the artwork's horizon.
const STRADDLE_PARTS: usize = 8;

/// Call `f(direction, solid angle)` for the parts in front of the plane of a straddling
/// texel (midpoints of an 8×8 split, exact part solid angles).
fn straddling_parts(map: &LatLong, i: usize, j: usize, n: DVec3, mut f: impl FnMut(DVec3, f64)) {
    let (t0, t1) = map.row_theta(j);
    let k = STRADDLE_PARTS;
    let dphi = std::f64::consts::TAU / (map.width() * k) as f64;
    for b in 0..k {
        let ta = t0 + (t1 - t0) * b as f64 / k as f64;
        let tb = t0 + (t1 - t0) * (b + 1) as f64 / k as f64;
        let omega = dphi * (ta.cos() - tb.cos());
        for a in 0..k {
            let u = (i as f64 + (a as f64 + 0.5) / k as f64) / map.width() as f64;
            let d = crate::envmap::latlong::direction(u, 0.5 * (ta + tb) / std::f64::consts::PI);
            if n.dot(d) > 0.0 {
                f(d, omega);
            }
        }
    }
}

impl Sums {
    fn zero(basis: Basis) -> Self {
        Self {
            terms: vec![DVec3::ZERO; basis.terms()],
            basis,
            weight: DVec3::ZERO,
            illuminance: DVec3::ZERO,
        }
    }

    /// Add a light of `rgb / E_c` toward `dir_in_artwork` (unit).
    fn add(&mut self, dir_in_artwork: DVec3, rgb: DVec3, phi: &mut Phi) {
        if dir_in_artwork.z <= 0.0 {
            return;
        }
        self.basis.eval_rgb(dir_in_artwork.as_vec3(), &mut phi.rgb, &mut phi.scalar);
        for (t, p) in self.terms.iter_mut().zip(phi.rgb.iter()) {
            *t += rgb * *p;
        }
        self.weight += rgb;
        self.illuminance += rgb * dir_in_artwork.z;
    }

    /// The sums of sampled lights (world directions, `rgb` = illuminance at normal
    /// incidence), for capture illuminance `e_c`.
    pub fn from_lights(lights: &[DirLight], frame: &ArtworkFrame, basis: Basis, e_c: f64) -> Self {
        let mut phi = Phi::of(&basis);
        let mut s = Self::zero(basis);
        for l in lights {
            s.add(frame.to_artwork(l.direction), l.rgb / e_c, &mut phi);
        }
        s
    }

    /// Every texel of the map as a light at its centre (parts of texels straddling the
    /// horizon at their own centres), any basis: `∫_{Ω+} L φ_i dω / E_c` by the midpoint
    /// rule on texels.
    pub fn from_texels(map: &LatLong, frame: &ArtworkFrame, basis: Basis, e_c: f64) -> Self {
        let mut phi = Phi::of(&basis);
        let mut s = Self::zero(basis);
        let g = map.geometry();
        let n = frame.normal;
        let sides = Sides::new(map, n);
        for j in 0..map.height() {
            for i in 0..map.width() {
                let l = map.get(i, j).as_dvec3() / e_c;
                if l == DVec3::ZERO {
                    continue;
                }
                match sides.of(i, j) {
                    Side::Behind => {}
                    Side::Front => s.add(
                        frame.to_artwork(map.texel_direction(i, j)),
                        l * g.solid_angle(j),
                        &mut phi,
                    ),
                    Side::Straddles => straddling_parts(map, i, j, n, |d, omega| {
                        s.add(frame.to_artwork(d), l * omega, &mut phi);
                    }),
                }
            }
        }
        s
    }

    /// The PTM sums integrated exactly over the texels of a map: `∫ L dω`, `∫ L ω dω` and
    /// `∫ L ω ωᵀ dω` per texel in closed form, projected on the artwork's axes
    /// (u = ω·x, v = ω·y). Texels straddling the horizon are split into parts.
    pub fn ptm_moments(map: &LatLong, frame: &ArtworkFrame, e_c: f64) -> Self {
        let n = frame.normal;
        // World moments of the front part, per channel: m0, m1 (3), m2 (xx yy zz xy xz yz),
        // and the cosine moment (n·m1): each texel's radiance times its geometry.
        let table = MomentTable::of(map, n);
        let mut m0 = DVec3::ZERO;
        let mut m1 = [DVec3::ZERO; 3];
        let mut m2 = [DVec3::ZERO; 6];
        let texels = map.texels();
        for (t, g) in &table.texels {
            let l = texels[*t as usize].as_dvec3();
            if l == DVec3::ZERO {
                continue;
            }
            m0 += l * g[0];
            for a in 0..3 {
                m1[a] += l * g[1 + a];
            }
            for (acc, q) in m2.iter_mut().zip(&g[4..]) {
                *acc += l * *q;
            }
        }
        let first = |axis: DVec3| -> DVec3 { m1[0] * axis.x + m1[1] * axis.y + m1[2] * axis.z };
        let second = |a: DVec3, b: DVec3| -> DVec3 {
            m2[0] * (a.x * b.x)
                + m2[1] * (a.y * b.y)
                + m2[2] * (a.z * b.z)
                + m2[3] * (a.x * b.y + a.y * b.x)
                + m2[4] * (a.x * b.z + a.z * b.x)
                + m2[5] * (a.y * b.z + a.z * b.y)
        };
        let (x, y) = (frame.right, frame.up);
        let terms = vec![second(x, x), second(y, y), second(x, y), first(x), first(y), m0];
        Self {
            basis: Basis::Ptm,
            terms: terms.into_iter().map(|t| t / e_c).collect(),
            weight: m0 / e_c,
            illuminance: first(n) / e_c,
        }
    }

    /// The paper's HSH pipeline: SH coefficients of the map (world, order 3 or more),
    /// rotated into the artwork frame, then `S_i = Σ_j T_ij c_j` with Gautron et al.'s
    /// `T_ij = ∫_{Ω+} H_i Y_j dω` (quadrature: 32 Gauss–Legendre nodes in cos θ × 64 in φ).
    pub fn hsh_from_sh(coeffs: &[DVec3], frame: &ArtworkFrame, terms: usize, e_c: f64) -> Self {
        let rotated = sh::rotate(coeffs, frame.artwork_from_world());
        let order = (coeffs.len() as f64).sqrt().round() as usize;
        let (zs, ws) = gauss_legendre(32);
        let n_phi = 64;
        let mut s = Self::zero(Basis::Hsh { terms });
        let mut y = vec![0.0; order * order];
        let mut hb = [0.0; 16];
        for (z, w) in zs.iter().zip(&ws) {
            let c = 0.5 * (z + 1.0); // cos θ on [0, 1]
            let st = (1.0 - c * c).max(0.0).sqrt();
            for k in 0..n_phi {
                let phi = std::f64::consts::TAU * (k as f64 + 0.5) / n_phi as f64;
                let d = DVec3::new(st * phi.cos(), st * phi.sin(), c);
                let weight = 0.5 * w * std::f64::consts::TAU / n_phi as f64;
                sh::basis(order, d, &mut y);
                let radiance: DVec3 =
                    rotated.iter().zip(&y).map(|(cj, yj)| *cj * *yj).sum::<DVec3>() / e_c;
                hsh_basis_angles(c.acos(), phi, &mut hb[..terms]);
                for (t, h) in s.terms.iter_mut().zip(&hb[..terms]) {
                    *t += radiance * (h * weight);
                }
                s.weight += radiance * weight;
                s.illuminance += radiance * (c * weight);
            }
        }
        s
    }

    /// The sums with every term scaled (dimming, exposure studies).
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            basis: self.basis.clone(),
            terms: self.terms.iter().map(|t| *t * k).collect(),
            weight: self.weight * k,
            illuminance: self.illuminance * k,
        }
    }

    /// Luminance of the illuminance over `E_c`.
    pub fn illuminance_ratio(&self) -> f64 {
        luminance(self.illuminance)
    }

    /// Bilinear blend of four sums (corner order: top-left, top-right, bottom-left,
    /// bottom-right) at `(fx, fy)` ∈ [0, 1]².
    pub fn bilinear(c: [&Sums; 4], fx: f64, fy: f64) -> Sums {
        let w = [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy];
        let mix = |f: &dyn Fn(&Sums) -> DVec3| -> DVec3 { (0..4).map(|k| f(c[k]) * w[k]).sum() };
        Sums {
            basis: c[0].basis.clone(),
            terms: (0..c[0].terms.len()).map(|t| mix(&|s: &Sums| s.terms[t])).collect(),
            weight: mix(&|s: &Sums| s.weight),
            illuminance: mix(&|s: &Sums| s.illuminance),
        }
    }
}
