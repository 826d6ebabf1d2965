//! Synthetic captures with a known answer: a procedural relief (a height field with
//! albedo variation, a glossy patch and cast shadows) rendered under N dome lights.
//!
//! Frames: image x right, y up, z toward the camera (an orthographic camera looking down
//! −z). The height field is in pixel units. Radiance of a pixel under a unit-irradiance
//! distant light `l`:
//! `albedo · max(0, n·l) · visible + k_s · max(0, n·h)^e · visible` (Blinn–Phong with
//! the half vector `h = normalize(l + z)`, only inside the glossy patch), `visible` from a
//! ray march of the height field toward the light. Images are written sRGB-encoded, as a
//! camera would.

use std::path::Path;

use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use super::capture::Capture;
use super::error::RtiError;
use crate::{color, imageio};

/// Specular coefficient of the glossy patch (linear, of a white reflector's 1.0).
pub const GLOSS_KS: f32 = 0.45;
/// Blinn–Phong exponent of the glossy patch.
pub const GLOSS_EXPONENT: f32 = 40.0;
/// Exposure: linear radiance scaled so an albedo-1 surface facing a light is at 0.85.
const EXPOSURE: f32 = 0.85;

/// What to render: `vitrine capture synth`'s `--size`, `--lights` and `--seed`.
#[derive(Debug, Clone, Serialize)]
pub struct SynthOptions {
    /// Image width in pixels (a zero is rendered as 1).
    pub width: usize,
    /// Image height in pixels (a zero is rendered as 1).
    pub height: usize,
    /// Number of dome lights, hence of photographs (the bundled icon's real dome
    /// has 72; `vitrine bench fit` renders 48).
    pub lights: usize,
    /// Seed of the relief, the albedo blobs' placement and the dome's rotation; one seed
    /// always renders the same capture.
    pub seed: u64,
}

struct Bump {
    x: f32,
    y: f32,
    radius: f32,
    height: f32,
}

/// A rendered synthetic capture with its ground truth.
pub struct SynthCapture {
    /// The options it was rendered with.
    pub options: SynthOptions,
    /// Unit vectors toward each light.
    pub lights: Vec<Vec3>,
    /// Per light, sRGB-encoded 8-bit RGB, rows top-down.
    pub images: Vec<Vec<u8>>,
    /// True unit normals per pixel, rows top-down.
    pub normals: Vec<Vec3>,
    /// True diffuse albedo per pixel (linear RGB), rows top-down.
    pub albedo: Vec<Vec3>,
    /// Heights in pixels, rows top-down.
    pub heights: Vec<f32>,
    /// The glossy patch as (x0, y0, x1, y1) in pixels, rows from the top.
    pub glossy_rect: [usize; 4],
    max_h: f32,
    max_slope: f32,
}

/// Dome light directions: a Fibonacci spiral over elevations 15°..80°, rotated by the seed.
pub fn dome_lights(count: usize, rng: &mut impl Rng) -> Vec<Vec3> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    let offset: f32 = rng.random::<f32>() * std::f32::consts::TAU;
    let (lo, hi) = (15f32.to_radians().sin(), 80f32.to_radians().sin());
    (0..count)
        .map(|i| {
            let f = (i as f32 + 0.5) / count as f32;
            let z = lo + (hi - lo) * f;
            let r = (1.0 - z * z).sqrt();
            let a = offset + golden * i as f32;
            Vec3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

impl SynthCapture {
    /// Render the relief under `options.lights` lights from [`dome_lights`], the lights in
    /// parallel; the same options always give the same images.
    pub fn render(options: &SynthOptions) -> Self {
        let (w, h) = (options.width.max(1), options.height.max(1));
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        let lights = dome_lights(options.lights, &mut rng);
        let scale = w.min(h) as f32;
        let bumps: Vec<Bump> = (0..8)
            .map(|_| Bump {
                x: rng.random::<f32>() * w as f32,
                y: rng.random::<f32>() * h as f32,
                radius: scale * (0.06 + 0.12 * rng.random::<f32>()),
                height: scale * (0.03 + 0.07 * rng.random::<f32>()),
            })
            .collect();
        let ripple = 2.0 * std::f32::consts::PI / (scale * 0.15);
        let height_at = |x: f32, y: f32| -> f32 {
            let mut z = 0.004 * scale * (ripple * x).sin() * (ripple * 0.7 * y).cos();
            for b in &bumps {
                let d2 = (x - b.x).powi(2) + (y - b.y).powi(2);
                z += b.height * (-d2 / (b.radius * b.radius)).exp();
            }
            z
        };
        let mut heights = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                heights[y * w + x] = height_at(x as f32, y as f32);
            }
        }
        // Normals from the analytic field by central differences; the frame's y is up,
        // i.e. minus the row direction.
        let normals: Vec<Vec3> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                let e = 0.5;
                let dx = (height_at(x + e, y) - height_at(x - e, y)) / (2.0 * e);
                let drow = (height_at(x, y + e) - height_at(x, y - e)) / (2.0 * e);
                Vec3::new(-dx, drow, 1.0).normalize_or(Vec3::Z)
            })
            .collect();
        let albedo: Vec<Vec3> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32 / scale, (i / w) as f32 / scale);
                let stripes = 0.5 + 0.5 * (9.0 * x + 4.0 * y).sin();
                let blob = (-((x - 0.3).powi(2) + (y - 0.6).powi(2)) * 12.0).exp();
                Vec3::new(
                    0.25 + 0.55 * stripes,
                    0.30 + 0.35 * (1.0 - stripes) + 0.2 * blob,
                    0.20 + 0.60 * blob,
                )
            })
            .collect();
        let glossy_rect = [w / 2, h / 8, w / 2 + w / 3, h / 8 + h / 3];
        let max_h = heights.iter().copied().fold(0.0, f32::max);
        // Lipschitz bound of the height field (max |∇h|), for the shadow march's safe steps.
        let max_slope = normals
            .iter()
            .map(|n| (n.x * n.x + n.y * n.y).sqrt() / n.z.max(1e-6))
            .fold(0.0, f32::max)
            * 1.05
            + 1e-3;
        let mut synth = Self {
            options: options.clone(),
            lights,
            images: Vec::new(),
            normals,
            albedo,
            heights,
            glossy_rect,
            max_h,
            max_slope,
        };
        synth.images = synth
            .lights
            .par_iter()
            .map(|l| {
                let mut img = vec![0u8; w * h * 3];
                for y in 0..h {
                    for x in 0..w {
                        let radiance = synth.radiance(x, y, *l) * EXPOSURE;
                        let i = y * w + x;
                        for c in 0..3 {
                            img[i * 3 + c] =
                                color::to_byte(255.0 * color::linear_to_srgb(radiance[c]));
                        }
                    }
                }
                img
            })
            .collect();
        synth
    }

    /// The surface's true radiance at pixel (x, y, rows from the top) under a distant light
    /// of unit irradiance at normal incidence from the unit direction `l` (image frame),
    /// before the camera's exposure: `visible · (albedo · max(0, n·l) + k_s · max(0, n·h)^e)`.
    pub fn radiance(&self, x: usize, y: usize, l: Vec3) -> Vec3 {
        let (w, h) = (self.options.width.max(1), self.options.height.max(1));
        let i = y * w + x;
        let n = self.normals[i];
        let ndl = n.dot(l).max(0.0);
        if ndl <= 0.0 || !lit(&self.heights, w, h, x, y, l, self.max_h, self.max_slope) {
            return Vec3::ZERO;
        }
        let r = self.glossy_rect;
        let spec = if x >= r[0] && x < r[2] && y >= r[1] && y < r[3] {
            let half = (l + Vec3::Z).normalize_or(Vec3::Z);
            GLOSS_KS * n.dot(half).max(0.0).powf(GLOSS_EXPONENT)
        } else {
            0.0
        };
        self.albedo[i] * ndl + Vec3::splat(spec)
    }

    /// The camera's exposure: linear radiance × this is the image value (1.0 = 255).
    pub fn exposure(&self) -> f32 {
        EXPOSURE
    }

    /// The capture as the fitter sees it, without touching disk.
    pub fn to_capture(&self) -> Capture {
        Capture {
            lp_path: "synthetic.lp".into(),
            width: self.options.width,
            height: self.options.height,
            lights: self.lights.clone(),
            images: self
                .images
                .iter()
                .map(|img| img.iter().map(|&b| b as u16 * 257).collect())
                .collect(),
            bit_depth: 8,
        }
    }

    /// Write images, `synth.lp`, the ground truth (`normals.exr`, `normals.png`,
    /// `albedo.exr`, `albedo.png`) and `truth.json` into `dir`, all or none
    /// ([`crate::output::Staged`]: a new folder appears only whole).
    pub fn write(&self, dir: &Path) -> Result<(), RtiError> {
        let mut staged = crate::output::Staged::folder(dir)?;
        let (w, h) = (self.options.width, self.options.height);
        let encode = |name: &str, e: String| {
            RtiError::Invalid(format!("{}: cannot encode: {e}", dir.join(name).display()))
        };
        let mut png = |name: &str, rgb: &[u8]| -> Result<(), RtiError> {
            let bytes = imageio::png_bytes(w, h, rgb).map_err(|e| encode(name, e))?;
            staged.add(Path::new(name), &bytes)?;
            Ok(())
        };
        let mut lp = format!("{}\n", self.lights.len());
        for (k, (img, l)) in self.images.iter().zip(&self.lights).enumerate() {
            let name = format!("synth_{:04}.png", k + 1);
            png(&name, img)?;
            lp.push_str(&format!("{name} {} {} {}\n", l.x, l.y, l.z));
        }
        let normals8: Vec<u8> = self
            .normals
            .iter()
            .flat_map(|n| (*n * 0.5 + 0.5).to_array())
            .map(|v| color::to_byte(v * 255.0))
            .collect();
        png("normals.png", &normals8)?;
        let albedo8: Vec<u8> = self
            .albedo
            .iter()
            .flat_map(|a| a.to_array())
            .map(|v| color::to_byte(255.0 * color::linear_to_srgb(v)))
            .collect();
        png("albedo.png", &albedo8)?;
        staged.add(Path::new("synth.lp"), lp.as_bytes())?;
        let flat = |v: &[Vec3]| v.iter().flat_map(|n| n.to_array()).collect::<Vec<f32>>();
        for (name, v) in [("normals.exr", &self.normals), ("albedo.exr", &self.albedo)] {
            let bytes = imageio::exr_bytes(w, h, &flat(v)).map_err(|e| encode(name, e))?;
            staged.add(Path::new(name), &bytes)?;
        }
        #[derive(Serialize)]
        struct Truth<'a> {
            options: &'a SynthOptions,
            glossy_rect_xyxy_top_down: [usize; 4],
            gloss_ks: f32,
            gloss_exponent: f32,
            exposure: f32,
            model: &'static str,
        }
        let truth = Truth {
            options: &self.options,
            glossy_rect_xyxy_top_down: self.glossy_rect,
            gloss_ks: GLOSS_KS,
            gloss_exponent: GLOSS_EXPONENT,
            exposure: EXPOSURE,
            model: "srgb_encode(exposure * visible * (albedo * max(0, n.l) + ks * max(0, n.h)^e [glossy patch]))",
        };
        let json =
            serde_json::to_vec_pretty(&truth).map_err(|e| RtiError::Invalid(e.to_string()))?;
        staged.add(Path::new("truth.json"), &json)?;
        staged.commit()?;
        Ok(())
    }
}

/// Whether pixel (x, y) sees the distant light `l` over the height field: a march toward
/// the light until the ray is above the highest point or leaves the image. Steps are safe
/// (sphere tracing for height fields): with the ray `gap` above the terrain and the terrain
/// rising at most `max_slope` per unit while the ray rises `dz`, no hit can come sooner than
/// `gap / (max_slope − dz)`; a ray rising faster than any slope is never caught.
#[allow(clippy::too_many_arguments)]
fn lit(
    heights: &[f32],
    w: usize,
    h: usize,
    x: usize,
    y: usize,
    l: Vec3,
    max_h: f32,
    max_slope: f32,
) -> bool {
    let horiz = (l.x * l.x + l.y * l.y).sqrt();
    if horiz < 1e-6 {
        return true;
    }
    // Per unit of horizontal distance: x moves by l.x/horiz, rows by -l.y/horiz, z rises by
    // l.z/horiz.
    let (dx, drow, dz) = (l.x / horiz, -l.y / horiz, l.z / horiz);
    if dz >= max_slope {
        return true;
    }
    let z0 = heights[y * w + x];
    let mut t = 0.5f32;
    loop {
        let z = z0 + dz * t;
        if z > max_h {
            return true;
        }
        let (px, py) = (x as f32 + dx * t, y as f32 + drow * t);
        if px < 0.0 || py < 0.0 || px > (w - 1) as f32 || py > (h - 1) as f32 {
            return true;
        }
        // Non-negative here, so `+ 0.5` then truncation rounds (f32::round is a libm call).
        let gap = z - heights[(py + 0.5) as usize * w + (px + 0.5) as usize];
        if gap < -0.05 {
            return false;
        }
        // Nearest-pixel sampling is off by up to half a pixel of slope: keep steps ≥ 0.5.
        t += (gap / (max_slope - dz)).max(0.5);
    }
}
