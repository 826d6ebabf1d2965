//! The lat-long (equirectangular) environment map: linear RGB radiance per texel, in world
//! directions, with exact texel solid angles and exact first moments.
//!
//! # Convention
//! Texel `(i, j)` (column `i` of `width`, row `j` of `height`, rows top-down) has its centre
//! at `(u, v) = ((i + ½) / width, (j + ½) / height)`. A point `(u, v)` of the map looks along
//!
//! ```text
//! θ = π v (from +Y),  φ = 2π u,  ω = (−sin θ sin φ, cos θ, sin θ cos φ)
//! ```
//!
//! so the top row is +Y (the zenith), the image's left edge looks toward +Z, its centre
//! toward −Z, three quarters across toward +X (and one quarter across toward −X). The texel
//! spans `θ ∈ [πj/H, π(j+1)/H]`, `φ ∈ [2πi/W, 2π(i+1)/W]`; its solid angle is exactly
//! `(2π/W)(cos θ₀ − cos θ₁)` and the texels sum to 4π.
//!
//! For maps rasterised from a scene the Rec. 709 luminance Y of a texel is in cd/m², so the
//! cosine-weighted integral is illuminance in lux.

use std::f64::consts::{PI, TAU};

use glam::{DVec3, Vec3};

pub use crate::color::{luminance, LUMA};

/// What a map knows about where it came from (kept in the file's header).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MapMeta {
    /// The artwork's normal (world, unit) for maps rasterised at an artwork.
    pub artwork_normal: Option<DVec3>,
    /// The capture light's angular width (radians), where the scene stated it.
    pub capture_width_rad: Option<f64>,
}

/// A lat-long map of linear RGB radiance (see the module docs for the convention).
#[derive(Debug, Clone, PartialEq)]
pub struct LatLong {
    width: usize,
    height: usize,
    texels: Vec<Vec3>,
    /// Where the map came from; written to and read from the file's header.
    pub meta: MapMeta,
}

/// The direction of the map point `(u, v)` ∈ [0, 1]².
pub fn direction(u: f64, v: f64) -> DVec3 {
    let (st, ct) = (PI * v).sin_cos();
    let (sp, cp) = (TAU * u).sin_cos();
    DVec3::new(-st * sp, ct, st * cp)
}

/// The map point `(u, v)` of a unit direction: `u ∈ [0, 1)`, `v ∈ [0, 1]`. At the poles,
/// where φ is undefined, `u = 0`.
pub fn uv_of(dir: DVec3) -> (f64, f64) {
    let v = dir.y.clamp(-1.0, 1.0).acos() / PI;
    let phi = (-dir.x).atan2(dir.z); // (−π, π]
    let mut u = phi / TAU;
    if u < 0.0 {
        u += 1.0;
    }
    if u >= 1.0 {
        u = 0.0;
    }
    (u, v)
}

/// The texels' solid angles and exact first and second moments as per-row and per-column
/// factors, so hot loops over a map need no trigonometry: `moment(i, j) = (−a_j Δcos_i,
/// b_j Δφ, a_j Δsin_i)` with the row integrals `a = ∫ sin²θ dθ`, `b = ∫ cos θ sin θ dθ`,
/// and likewise `∫ ω ωᵀ dω` from `∫ sin³θ`, `∫ cos²θ sin θ`, `∫ sin²θ cos θ` and the
/// column integrals of `sin²φ`, `cos²φ`, `sin φ cos φ`.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Per row: (solid angle of a texel, a, b, ∫ sin³θ, ∫ cos²θ sin θ, ∫ sin²θ cos θ).
    rows: Vec<[f64; 6]>,
    /// Per column: (cos φ₀ − cos φ₁, sin φ₁ − sin φ₀, ∫ sin²φ, ∫ cos²φ, ∫ sin φ cos φ).
    cols: Vec<[f64; 5]>,
    dphi: f64,
}

impl Geometry {
    /// The table of a `width × height` lat-long map.
    pub fn new(width: usize, height: usize) -> Self {
        let dphi = TAU / width as f64;
        let rows = (0..height)
            .map(|j| {
                let (t0, t1) = (PI * j as f64 / height as f64, PI * (j + 1) as f64 / height as f64);
                let a = 0.5 * (t1 - t0) - 0.25 * ((2.0 * t1).sin() - (2.0 * t0).sin());
                let b = 0.5 * (t1.sin().powi(2) - t0.sin().powi(2));
                let s3 = |t: f64| -t.cos() + t.cos().powi(3) / 3.0;
                let c2s = |t: f64| -t.cos().powi(3) / 3.0;
                let s2c = |t: f64| t.sin().powi(3) / 3.0;
                [
                    dphi * (t0.cos() - t1.cos()),
                    a,
                    b,
                    s3(t1) - s3(t0),
                    c2s(t1) - c2s(t0),
                    s2c(t1) - s2c(t0),
                ]
            })
            .collect();
        let cols = (0..width)
            .map(|i| {
                let (p0, p1) = (dphi * i as f64, dphi * (i + 1) as f64);
                let ss = |p: f64| 0.5 * p - 0.25 * (2.0 * p).sin();
                let cc = |p: f64| 0.5 * p + 0.25 * (2.0 * p).sin();
                let sc = |p: f64| 0.5 * p.sin().powi(2);
                [
                    p0.cos() - p1.cos(),
                    p1.sin() - p0.sin(),
                    ss(p1) - ss(p0),
                    cc(p1) - cc(p0),
                    sc(p1) - sc(p0),
                ]
            })
            .collect();
        Self { rows, cols, dphi }
    }

    /// Solid angle (sr) of each texel of row `j`.
    #[inline]
    pub fn solid_angle(&self, j: usize) -> f64 {
        self.rows[j][0]
    }

    /// `∫ ω dω` over texel `(i, j)`.
    #[inline]
    pub fn moment(&self, i: usize, j: usize) -> DVec3 {
        let [_, a, b, ..] = self.rows[j];
        let [dc, ds, ..] = self.cols[i];
        DVec3::new(-a * dc, b * self.dphi, a * ds)
    }

    /// `∫ ω ωᵀ dω` over texel `(i, j)`, as `(xx, yy, zz, xy, xz, yz)`.
    #[inline]
    pub fn second_moment(&self, i: usize, j: usize) -> [f64; 6] {
        let [_, _, _, s3, c2s, s2c] = self.rows[j];
        let [dc, ds, ss, cc, sc] = self.cols[i];
        [s3 * ss, c2s * self.dphi, s3 * cc, -s2c * dc, -s3 * sc, s2c * ds]
    }
}

impl LatLong {
    /// The map's [`Geometry`] table.
    pub fn geometry(&self) -> Geometry {
        Geometry::new(self.width, self.height)
    }

    /// A black map of `width × height` texels.
    pub fn new(width: usize, height: usize) -> Self {
        Self { width, height, texels: vec![Vec3::ZERO; width * height], meta: MapMeta::default() }
    }

    /// A map from rows top-down. `texels.len()` must be `width × height` (checked by the
    /// readers, which name the file).
    pub fn from_texels(width: usize, height: usize, texels: Vec<Vec3>) -> Self {
        debug_assert_eq!(texels.len(), width * height);
        Self { width, height, texels, meta: MapMeta::default() }
    }

    /// A map whose texel `(i, j)` is `f(direction of its centre)`.
    pub fn from_fn(width: usize, height: usize, f: impl Fn(DVec3) -> DVec3) -> Self {
        let mut map = Self::new(width, height);
        for j in 0..height {
            for i in 0..width {
                map.texels[j * width + i] = f(map.texel_direction(i, j)).as_vec3();
            }
        }
        map
    }

    /// The map at half the resolution (each texel the solid-angle-weighted mean of its
    /// 2 × 2 children), so that `∫ L dω` is kept exactly; `None` for an odd size.
    pub fn halved(&self) -> Option<Self> {
        if self.width % 2 == 1 || self.height % 2 == 1 || self.height < 2 {
            return None;
        }
        let (w, h) = (self.width / 2, self.height / 2);
        let mut out = Self::new(w, h);
        for j in 0..h {
            let (wa, wb) = (self.texel_solid_angle(2 * j), self.texel_solid_angle(2 * j + 1));
            let total = 2.0 * (wa + wb);
            for i in 0..w {
                let sum = (self.get(2 * i, 2 * j) + self.get(2 * i + 1, 2 * j)).as_dvec3() * wa
                    + (self.get(2 * i, 2 * j + 1) + self.get(2 * i + 1, 2 * j + 1)).as_dvec3() * wb;
                out.texels[j * w + i] = (sum / total).as_vec3();
            }
        }
        out.meta = self.meta.clone();
        Some(out)
    }

    /// Texels across: `2 × height` for every map the readers accept (512 for a 512×256
    /// map, whose texels are 0.7° wide).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Texel rows, pole to pole (top row +Y).
    pub fn height(&self) -> usize {
        self.height
    }

    /// Rows top-down, `width × height` texels.
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// The texels to edit in place, rows top-down as in [`LatLong::texels`].
    pub fn texels_mut(&mut self) -> &mut [Vec3] {
        &mut self.texels
    }

    /// Radiance of texel `(i, j)`: column `i` from the left, row `j` from the top.
    /// Panics outside the map.
    pub fn get(&self, i: usize, j: usize) -> Vec3 {
        self.texels[j * self.width + i]
    }

    /// Set the radiance of texel `(i, j)` (column, row from the top).
    pub fn set(&mut self, i: usize, j: usize, value: Vec3) {
        self.texels[j * self.width + i] = value;
    }

    /// The direction through the centre of texel `(i, j)`.
    pub fn texel_direction(&self, i: usize, j: usize) -> DVec3 {
        direction((i as f64 + 0.5) / self.width as f64, (j as f64 + 0.5) / self.height as f64)
    }

    /// `(θ₀, θ₁)` of row `j`.
    pub fn row_theta(&self, j: usize) -> (f64, f64) {
        (PI * j as f64 / self.height as f64, PI * (j + 1) as f64 / self.height as f64)
    }

    /// Exact solid angle (sr) of each texel in row `j`.
    pub fn texel_solid_angle(&self, j: usize) -> f64 {
        let (t0, t1) = self.row_theta(j);
        TAU / self.width as f64 * (t0.cos() - t1.cos())
    }

    /// `∫ ω dω` over texel `(i, j)`: exact, so `n · moment` is the texel's exact
    /// cosine-weighted solid angle where the texel lies wholly in front of `n`.
    pub fn texel_moment(&self, i: usize, j: usize) -> DVec3 {
        let (t0, t1) = self.row_theta(j);
        let (p0, p1) =
            (TAU * i as f64 / self.width as f64, TAU * (i + 1) as f64 / self.width as f64);
        // ∫ sin²θ dθ and ∫ cos θ sin θ dθ over the row.
        let a = 0.5 * (t1 - t0) - 0.25 * ((2.0 * t1).sin() - (2.0 * t0).sin());
        let b = 0.5 * (t1.sin().powi(2) - t0.sin().powi(2));
        DVec3::new(-a * (p0.cos() - p1.cos()), b * (p1 - p0), a * (p1.sin() - p0.sin()))
    }

    /// The texel containing a unit direction (the poles fall in the first and last rows,
    /// φ = 2π in the first column).
    pub fn texel_of(&self, dir: DVec3) -> (usize, usize) {
        let (u, v) = uv_of(dir);
        let i = ((u * self.width as f64) as usize).min(self.width - 1);
        let j = ((v * self.height as f64) as usize).min(self.height - 1);
        (i, j)
    }

    /// Bilinear weights of a direction over texel centres: four `(texel index, weight)`,
    /// wrapping across the φ seam and clamping at the poles. The weights sum to 1.
    pub fn bilinear(&self, dir: DVec3) -> [(usize, f64); 4] {
        let (u, v) = uv_of(dir);
        let (w, h) = (self.width, self.height);
        let x = u * w as f64 - 0.5;
        let y = (v * h as f64 - 0.5).clamp(0.0, (h - 1) as f64);
        let x0 = x.floor();
        let fx = x - x0;
        let i0 = (x0 as isize).rem_euclid(w as isize) as usize;
        let i1 = (i0 + 1) % w;
        let j0 = (y.floor() as usize).min(h - 1);
        let j1 = (j0 + 1).min(h - 1);
        let fy = y - j0 as f64;
        [
            (j0 * w + i0, (1.0 - fx) * (1.0 - fy)),
            (j0 * w + i1, fx * (1.0 - fy)),
            (j1 * w + i0, (1.0 - fx) * fy),
            (j1 * w + i1, fx * fy),
        ]
    }

    /// Radiance toward `dir`, interpolated bilinearly between texel centres.
    pub fn sample(&self, dir: DVec3) -> DVec3 {
        self.bilinear(dir).iter().map(|&(k, wgt)| self.texels[k].as_dvec3() * wgt).sum()
    }

    /// Add a source smaller than a texel: `integral_rgb` is its `∫ L dω` (its illuminance at
    /// normal incidence), spread bilinearly over the four nearest texel centres so that the
    /// map's `∫ L dω` grows by exactly `integral_rgb` and the direction's first moment is
    /// kept to second order. Returns the four `(texel, ∫ L dω)` shares.
    pub fn splat(&mut self, dir: DVec3, integral_rgb: DVec3) -> [(usize, DVec3); 4] {
        let weights = self.bilinear(dir);
        weights.map(|(k, wgt)| {
            let share = integral_rgb * wgt;
            let omega = self.texel_solid_angle(k / self.width);
            self.texels[k] += (share / omega).as_vec3();
            (k, share)
        })
    }

    /// `∫ L dω` over the sphere, RGB (compensated by summing rows in f64).
    pub fn integral(&self) -> DVec3 {
        (0..self.height)
            .map(|j| {
                let row: DVec3 = self.row(j).iter().map(|t| t.as_dvec3()).sum();
                row * self.texel_solid_angle(j)
            })
            .sum()
    }

    /// `∫ L max(0, n·ω) dω`: the illuminance (RGB; Y in lux for maps from scenes) on a
    /// plane with unit normal `n`, using each texel's exact first moment.
    pub fn illuminance(&self, n: DVec3) -> DVec3 {
        let g = self.geometry();
        (0..self.height)
            .map(|j| {
                (0..self.width)
                    .map(|i| {
                        let cos_omega = n.dot(g.moment(i, j));
                        if cos_omega > 0.0 {
                            self.get(i, j).as_dvec3() * cos_omega
                        } else {
                            DVec3::ZERO
                        }
                    })
                    .sum::<DVec3>()
            })
            .sum()
    }

    /// Row `j`'s texels.
    pub fn row(&self, j: usize) -> &[Vec3] {
        &self.texels[j * self.width..(j + 1) * self.width]
    }

    /// The largest texel luminance and its texel.
    pub fn peak(&self) -> (f64, usize) {
        self.texels.iter().enumerate().fold((0.0, 0), |best, (k, t)| {
            let y = luminance(t.as_dvec3());
            if y > best.0 {
                (y, k)
            } else {
                best
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convention_of_the_issue() {
        // Centre looks toward −Z, three quarters across toward +X, top row +Y.
        assert!((direction(0.5, 0.5) - DVec3::NEG_Z).length() < 1e-15);
        assert!((direction(0.75, 0.5) - DVec3::X).length() < 1e-15);
        assert!((direction(0.25, 0.5) - DVec3::NEG_X).length() < 1e-15);
        assert!((direction(0.0, 0.5) - DVec3::Z).length() < 1e-15);
        assert!((direction(0.3, 0.0) - DVec3::Y).length() < 1e-15);
        assert!((direction(0.3, 1.0) - DVec3::NEG_Y).length() < 1e-15);
    }

    #[test]
    fn solid_angles_and_moments_are_exact() {
        let map = LatLong::new(36, 18);
        let total: f64 = (0..18).map(|j| map.texel_solid_angle(j) * 36.0).sum();
        assert!((total - 4.0 * PI).abs() < 1e-12);
        // The moments of the upper hemisphere sum to π ŷ (∫ cos θ dω).
        let m: DVec3 = (0..9)
            .flat_map(|j| (0..36).map(move |i| (i, j)))
            .map(|(i, j)| map.texel_moment(i, j))
            .sum();
        assert!((m - DVec3::Y * PI).length() < 1e-12, "{m}");
        // One texel's moment by brute-force quadrature.
        let (i, j) = (7, 4);
        let n = 400;
        let mut q = DVec3::ZERO;
        for a in 0..n {
            for b in 0..n {
                let u = (i as f64 + (a as f64 + 0.5) / n as f64) / 36.0;
                let v = (j as f64 + (b as f64 + 0.5) / n as f64) / 18.0;
                q += direction(u, v)
                    * (PI * v).sin()
                    * (TAU / 36.0 / n as f64)
                    * (PI / 18.0 / n as f64);
            }
        }
        assert!(
            (q - map.texel_moment(i, j)).length() < 1e-7 * q.length(),
            "{q} vs {}",
            map.texel_moment(i, j)
        );
    }

    #[test]
    fn geometry_table_matches_brute_force() {
        let (w, h) = (36, 18);
        let g = Geometry::new(w, h);
        let map = LatLong::new(w, h);
        let (i, j) = (7, 4);
        assert!((g.moment(i, j) - map.texel_moment(i, j)).length() < 1e-15);
        assert!((g.solid_angle(j) - map.texel_solid_angle(j)).abs() < 1e-15);
        let n = 300;
        let mut q2 = [0.0; 6];
        for a in 0..n {
            for b in 0..n {
                let u = (i as f64 + (a as f64 + 0.5) / n as f64) / w as f64;
                let v = (j as f64 + (b as f64 + 0.5) / n as f64) / h as f64;
                let d = direction(u, v);
                let wt = (PI * v).sin() * (TAU / w as f64 / n as f64) * (PI / h as f64 / n as f64);
                let p = [d.x * d.x, d.y * d.y, d.z * d.z, d.x * d.y, d.x * d.z, d.y * d.z];
                for k in 0..6 {
                    q2[k] += p[k] * wt;
                }
            }
        }
        let m2 = g.second_moment(i, j);
        for k in 0..6 {
            assert!((q2[k] - m2[k]).abs() < 1e-7 * g.solid_angle(j), "{k}: {} vs {}", q2[k], m2[k]);
        }
        assert!((m2[0] + m2[1] + m2[2] - g.solid_angle(j)).abs() < 1e-15);
        let xx: f64 = (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| g.second_moment(i, j)[0])
            .sum();
        assert!((xx - 4.0 * PI / 3.0).abs() < 1e-12);
    }
}
