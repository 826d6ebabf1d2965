//! The cube-map form of an environment map (what a GPU samples), with exact texel solid
//! angles, and conversion to and from lat-long.
//!
//! # Convention (Vulkan / wgpu cube textures)
//! Faces in the order +X, −X, +Y, −Y, +Z, −Z. A direction with major axis `ma` has face
//! coordinates `(s, t) = ((sc/|ma| + 1)/2, (tc/|ma| + 1)/2)` with
//!
//! | face | sc | tc |
//! |---|---|---|
//! | +X | −z | −y |
//! | −X | +z | −y |
//! | +Y | +x | +z |
//! | −Y | +x | −z |
//! | +Z | +x | −y |
//! | −Z | −x | −y |
//!
//! and texel `(i, j)` of a face covers `s ∈ [i/N, (i+1)/N]`, `t ∈ [j/N, (j+1)/N]` (rows
//! top-down). On the face plane at distance 1, the solid angle of the rectangle
//! `[a₀, a₁] × [b₀, b₁]` is `F(a₁,b₁) − F(a₀,b₁) − F(a₁,b₀) + F(a₀,b₀)` with
//! `F(a, b) = atan2(ab, √(a² + b² + 1))`, exact.

use glam::{DVec3, Vec3};

use super::latlong::LatLong;

/// A cube map of linear RGB radiance, `size × size` texels per face.
#[derive(Debug, Clone, PartialEq)]
pub struct CubeMap {
    size: usize,
    /// Face-major, rows top-down within a face.
    texels: Vec<Vec3>,
}

fn corner_area(a: f64, b: f64) -> f64 {
    (a * b).atan2((a * a + b * b + 1.0).sqrt())
}

/// Solid angle of `[a0, a1] × [b0, b1]` on a face plane at distance 1.
fn rect_solid_angle(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    corner_area(a1, b1) - corner_area(a0, b1) - corner_area(a1, b0) + corner_area(a0, b0)
}

/// The direction (not normalised) of face coordinates `a = 2s − 1`, `b = 2t − 1`.
fn face_point(face: usize, a: f64, b: f64) -> DVec3 {
    match face {
        0 => DVec3::new(1.0, -b, -a),
        1 => DVec3::new(-1.0, -b, a),
        2 => DVec3::new(a, 1.0, b),
        3 => DVec3::new(a, -1.0, -b),
        4 => DVec3::new(a, -b, 1.0),
        _ => DVec3::new(-a, -b, -1.0),
    }
}

/// The face and face coordinates `(s, t) ∈ [0, 1]²` of a direction. Ties between axes
/// (edges and corners) go to the first face in the order x, y, z.
pub fn face_of(dir: DVec3) -> (usize, f64, f64) {
    let a = dir.abs();
    let (face, ma, sc, tc) = if a.x >= a.y && a.x >= a.z {
        if dir.x >= 0.0 {
            (0, a.x, -dir.z, -dir.y)
        } else {
            (1, a.x, dir.z, -dir.y)
        }
    } else if a.y >= a.z {
        if dir.y >= 0.0 {
            (2, a.y, dir.x, dir.z)
        } else {
            (3, a.y, dir.x, -dir.z)
        }
    } else if dir.z >= 0.0 {
        (4, a.z, dir.x, -dir.y)
    } else {
        (5, a.z, -dir.x, -dir.y)
    };
    if ma <= 0.0 {
        return (4, 0.5, 0.5); // the zero vector: any texel will do
    }
    (face, (0.5 * (sc / ma + 1.0)).clamp(0.0, 1.0), (0.5 * (tc / ma + 1.0)).clamp(0.0, 1.0))
}

impl CubeMap {
    /// A black cube map with `size × size` texels per face.
    pub fn new(size: usize) -> Self {
        Self { size, texels: vec![Vec3::ZERO; 6 * size * size] }
    }

    /// Texels along a face's edge N; a texel at a face centre spans atan(2/N), 1.8° for 64.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Face-major texels (+X, −X, +Y, −Y, +Z, −Z), rows top-down.
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// Radiance of texel `(i, j)` (column, row from the top) of `face` (0..6 in the order
    /// +X, −X, +Y, −Y, +Z, −Z). Panics outside the map.
    pub fn get(&self, face: usize, i: usize, j: usize) -> Vec3 {
        self.texels[(face * self.size + j) * self.size + i]
    }

    /// Set the radiance of texel `(i, j)` of `face`, indexed as in [`CubeMap::get`].
    pub fn set(&mut self, face: usize, i: usize, j: usize, value: Vec3) {
        let n = self.size;
        self.texels[(face * n + j) * n + i] = value;
    }

    fn coord(&self, k: usize) -> f64 {
        2.0 * k as f64 / self.size as f64 - 1.0
    }

    /// Unit direction through the centre of texel `(i, j)` of `face`.
    pub fn texel_direction(&self, face: usize, i: usize, j: usize) -> DVec3 {
        let n = self.size as f64;
        face_point(face, 2.0 * (i as f64 + 0.5) / n - 1.0, 2.0 * (j as f64 + 0.5) / n - 1.0)
            .normalize()
    }

    /// Exact solid angle (sr) of texel `(i, j)` (the same on every face).
    pub fn texel_solid_angle(&self, i: usize, j: usize) -> f64 {
        rect_solid_angle(self.coord(i), self.coord(i + 1), self.coord(j), self.coord(j + 1))
    }

    /// The texel `(face, i, j)` containing a direction.
    pub fn texel_of(&self, dir: DVec3) -> (usize, usize, usize) {
        let (face, s, t) = face_of(dir);
        let n = self.size;
        (face, ((s * n as f64) as usize).min(n - 1), ((t * n as f64) as usize).min(n - 1))
    }

    /// `∫ L dω`, RGB.
    pub fn integral(&self) -> DVec3 {
        let n = self.size;
        let mut total = DVec3::ZERO;
        for face in 0..6 {
            for j in 0..n {
                for i in 0..n {
                    total += self.get(face, i, j).as_dvec3() * self.texel_solid_angle(i, j);
                }
            }
        }
        total
    }

    /// Resample a lat-long map: each cube texel averages `k × k` bilinear lookups weighted
    /// by their exact solid angles, `k` fine enough that the lookups are no further apart
    /// than half a source texel; then each channel is scaled so that `∫ L dω` equals the
    /// source's exactly.
    pub fn from_latlong(map: &LatLong, size: usize) -> Self {
        let mut cube = Self::new(size);
        // A cube texel spans at most π/(2N) rad; a lat-long texel π/H.
        let k = ((map.height() as f64 / size as f64).ceil() as usize).clamp(1, 8) * 2;
        for face in 0..6 {
            for j in 0..size {
                for i in 0..size {
                    let (a0, b0) = (cube.coord(i), cube.coord(j));
                    let step = 2.0 / (size * k) as f64;
                    let mut sum = DVec3::ZERO;
                    let mut omega = 0.0;
                    for sb in 0..k {
                        for sa in 0..k {
                            let (a, b) = (a0 + sa as f64 * step, b0 + sb as f64 * step);
                            let w = rect_solid_angle(a, a + step, b, b + step);
                            let d = face_point(face, a + 0.5 * step, b + 0.5 * step).normalize();
                            sum += map.sample(d) * w;
                            omega += w;
                        }
                    }
                    cube.set(face, i, j, (sum / omega).as_vec3());
                }
            }
        }
        let scale = ratio(map.integral(), cube.integral());
        cube.texels.iter_mut().for_each(|t| *t *= scale.as_vec3());
        cube
    }

    /// Resample to a lat-long map of `width × height` the same way (nearest cube texel per
    /// lookup, `k × k` lookups per texel), conserving `∫ L dω` per channel.
    pub fn to_latlong(&self, width: usize, height: usize) -> LatLong {
        let mut map = LatLong::new(width, height);
        let k = ((2 * self.size) as f64 / height as f64).ceil().clamp(1.0, 8.0) as usize * 2;
        for j in 0..height {
            let (t0, t1) = map.row_theta(j);
            for i in 0..width {
                let mut sum = DVec3::ZERO;
                let mut omega = 0.0;
                for sb in 0..k {
                    let ta = t0 + (t1 - t0) * sb as f64 / k as f64;
                    let tb = t0 + (t1 - t0) * (sb + 1) as f64 / k as f64;
                    let w = (ta.cos() - tb.cos()) / k as f64;
                    let v = 0.5 * (ta + tb) / std::f64::consts::PI;
                    for sa in 0..k {
                        let u = (i as f64 + (sa as f64 + 0.5) / k as f64) / width as f64;
                        let (f, ci, cj) = self.texel_of(super::latlong::direction(u, v));
                        sum += self.get(f, ci, cj).as_dvec3() * w;
                        omega += w;
                    }
                }
                map.set(i, j, (sum / omega).as_vec3());
            }
        }
        let scale = ratio(self.integral(), map.integral());
        map.texels_mut().iter_mut().for_each(|t| *t *= scale.as_vec3());
        map
    }
}

/// Per-channel `a / b`, 1 where `b` is zero.
fn ratio(a: DVec3, b: DVec3) -> DVec3 {
    let r = |x: f64, y: f64| if y > 0.0 { x / y } else { 1.0 };
    DVec3::new(r(a.x, b.x), r(a.y, b.y), r(a.z, b.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_mapping_round_trips_at_every_texel() {
        let cube = CubeMap::new(8);
        for face in 0..6 {
            for j in 0..8 {
                for i in 0..8 {
                    assert_eq!(cube.texel_of(cube.texel_direction(face, i, j)), (face, i, j));
                }
            }
        }
    }

    #[test]
    fn solid_angles_sum_to_four_pi() {
        let cube = CubeMap::new(16);
        let face: f64 = (0..16)
            .flat_map(|j| (0..16).map(move |i| (i, j)))
            .map(|(i, j)| cube.texel_solid_angle(i, j))
            .sum();
        assert!((face - 4.0 * std::f64::consts::PI / 6.0).abs() < 1e-12);
    }
}
