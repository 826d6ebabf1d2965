//! The plot of Ludwig & Meyer's Fig. 1: the tone-mapped lat-long map with each light
//! drawn as a red dot.

use std::path::Path;

use glam::DVec3;

use super::DirLight;
use crate::envmap::latlong::uv_of;
use crate::envmap::{luminance, LatLong};
use crate::imageio::{self, ImageWriteError};

/// Width [`plot_rgb`] enlarges a map to (at least): boards print it.
pub const PLOT_WIDTH: usize = 1024;

/// Tone-map (Reinhard's global operator keyed to 0.18 at the log-average luminance, then
/// sRGB), enlarged to at least [`PLOT_WIDTH`] texels across, with the lights as dots.
pub fn plot_rgb(map: &LatLong, lights: &[DirLight]) -> (usize, usize, Vec<u8>) {
    plot_rgb_across(map, lights, PLOT_WIDTH)
}

/// [`plot_rgb`] enlarged to at least `width` texels across (the app's panel asks for
/// less than a board, each lighting frame).
pub fn plot_rgb_across(
    map: &LatLong,
    lights: &[DirLight],
    width: usize,
) -> (usize, usize, Vec<u8>) {
    let (sum, lit) = map.texels().iter().fold((0.0f64, 0usize), |(sum, n), t| {
        let y = luminance(t.as_dvec3()) as f32;
        if y > 0.0 {
            (sum + f64::from(y.ln()), n + 1)
        } else {
            (sum, n)
        }
    });
    let log_avg = if lit == 0 { 1.0 } else { (sum / lit as f64).exp() };
    let key = 0.18 / log_avg;
    let scale = (width / map.width()).max(1);
    let (w, h) = (map.width() * scale, map.height() * scale);
    // Each texel tone-mapped once, then enlarged.
    let bytes: Vec<[u8; 3]> = map
        .texels()
        .iter()
        .map(|t| {
            let l = t.as_dvec3() * key;
            let yl = luminance(l);
            let mapped = if yl > 0.0 { l * (1.0 / (1.0 + yl)) } else { DVec3::ZERO };
            [mapped.x, mapped.y, mapped.z].map(|v| crate::color::linear_to_srgb_byte(v as f32))
        })
        .collect();
    let mut rgb = vec![0u8; w * h * 3];
    for (j, band) in rgb.chunks_exact_mut(w * 3 * scale).enumerate() {
        let (first, rest) = band.split_at_mut(w * 3);
        for (x, px) in first.chunks_exact_mut(3).enumerate() {
            px.copy_from_slice(&bytes[j * map.width() + x / scale]);
        }
        for row in rest.chunks_exact_mut(w * 3) {
            row.copy_from_slice(first);
        }
    }
    let radius = (w as f64 / 256.0).max(2.5);
    for light in lights {
        let (u, v) = uv_of(light.direction);
        let (cx, cy) = (u * w as f64, v * h as f64);
        let reach = radius + 1.5;
        let (r2, reach2) = (radius * radius, reach * reach);
        let (w_i, x0) = (w as i64, cx.floor() as i64);
        for y in ((cy - reach).floor().max(0.0) as usize)..((cy + reach).ceil() as usize).min(h) {
            let dy2 = (y as f64 + 0.5 - cy).powi(2);
            for dx in -(reach.ceil() as i64)..=(reach.ceil() as i64) {
                // Dots wrap across the φ seam (a dot is far narrower than the map).
                let x = match x0 + dx {
                    x if x < 0 => x + w_i,
                    x if x >= w_i => x - w_i,
                    x => x,
                } as usize;
                let d2 = (x0 as f64 + dx as f64 + 0.5 - cx).powi(2) + dy2;
                let k = (y * w + x) * 3;
                if d2 <= r2 {
                    rgb[k..k + 3].copy_from_slice(&[255, 0, 0]);
                } else if d2 <= reach2 {
                    rgb[k..k + 3].copy_from_slice(&[0, 0, 0]);
                }
            }
        }
    }
    (w, h, rgb)
}

/// [`plot_rgb`]'s image of `map` and `lights` encoded as an 8-bit sRGB PNG.
pub fn plot_png(map: &LatLong, lights: &[DirLight]) -> Result<Vec<u8>, String> {
    let (w, h, rgb) = plot_rgb(map, lights);
    imageio::png_bytes(w, h, &rgb)
}

/// Write [`plot_rgb`]'s image of `map` and `lights` as an 8-bit sRGB PNG at `path`.
pub fn write_plot(path: &Path, map: &LatLong, lights: &[DirLight]) -> Result<(), ImageWriteError> {
    let (w, h, rgb) = plot_rgb(map, lights);
    imageio::write_png(path, w, h, &rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pixel_is_its_texel_tone_mapped() {
        let mut map = LatLong::new(16, 8);
        for (k, t) in map.texels_mut().iter_mut().enumerate() {
            *t = glam::Vec3::new(k as f32 * 0.1, 1.0 + (k % 5) as f32, 0.5 * (k % 3) as f32);
        }
        let (w, h, rgb) = plot_rgb(&map, &[]);
        let scale = 1024 / 16;
        assert_eq!((w, h), (16 * scale, 8 * scale));
        let lit: Vec<f64> = map.texels().iter().map(|t| luminance(t.as_dvec3())).collect();
        let key = 0.18 / (lit.iter().map(|y| y.ln()).sum::<f64>() / lit.len() as f64).exp();
        for (x, y) in [(0, 0), (w - 1, h - 1), (scale, 3 * scale - 1), (5 * scale + 7, 2 * scale)] {
            let l = map.get(x / scale, y / scale).as_dvec3() * key;
            let m = l / (1.0 + luminance(l));
            let want = [m.x, m.y, m.z]
                .map(|v| crate::color::to_byte(255.0 * crate::color::linear_to_srgb(v as f32)));
            assert_eq!(rgb[(y * w + x) * 3..(y * w + x) * 3 + 3], want, "({x}, {y})");
        }
    }
}
