//! A calculation surface's illuminance drawn as false colour with isolux lines: the plot of
//! `vitrine lux --surface NAME --plot out.png` and the surface panel of boards.
//!
//! The grid's values (at its cells' centres) are interpolated bilinearly to the pixels;
//! the colour runs from black through blue, green and yellow to white over 0 … the
//! grid's maximum (a scale that stays readable in grey); the isolux lines are drawn where
//! a pixel and its neighbour fall on either side of a level, at a round step giving
//! about eight levels, each marked on the colour bar. A vertical surface is drawn with
//! world up at the top; a horizontal one as a plan (+X right, +Z down).

use glam::DVec3;

use super::text::Type;
use crate::scene::lux::{figure, SurfaceLux};
use crate::units::Units;

/// Pixels of the plot's drawing of the surface along its longer side.
const FIELD: usize = 1200;
/// Margins around the field, pixels.
const LEFT: usize = 110;
const TOP: usize = 120;
const BOTTOM: usize = 110;
const BAR: usize = 48;
const RIGHT: usize = 260;
const TEXT: f64 = 30.0;

/// Colour stops of the false colour scale, from 0 to the maximum.
const STOPS: [[f64; 3]; 6] = [
    [0.0, 0.0, 0.0],
    [40.0, 30.0, 140.0],
    [20.0, 130.0, 190.0],
    [60.0, 180.0, 80.0],
    [240.0, 220.0, 40.0],
    [255.0, 255.0, 255.0],
];

/// The colour of `f` ∈ [0, 1] on the scale.
pub fn false_colour(f: f64) -> [u8; 3] {
    let x = f.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let t = x - i as f64;
    let c = |k: usize| (STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * t).round() as u8;
    [c(0), c(1), c(2)]
}

/// An isolux level or step: as many decimals as a round step needs ("0.25", "20").
pub fn level_words(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A round step (1, 2, 2.5 or 5 × 10ⁿ lx) giving about `levels` isolux lines up to `max`.
pub fn isolux_step(max: f64, levels: f64) -> f64 {
    if max.is_nan() || max <= 0.0 {
        return 1.0;
    }
    let raw = max / levels;
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * p).find(|s| *s >= raw).unwrap_or(10.0 * p)
}

/// How the surface's grid lies on the picture: which edge runs across, and whether each
/// image axis runs against its edge.
#[derive(Debug, Clone, Copy)]
struct Axes {
    /// The picture's x runs along edge_v (and y along edge_u).
    transposed: bool,
    /// The picture's x runs against its edge.
    flip_x: bool,
    /// The picture's y (down) runs against its edge.
    flip_y: bool,
    /// Drawn as a plan (the surface faces up or down), else as an elevation.
    plan: bool,
}

impl Axes {
    fn of(s: &SurfaceLux) -> Self {
        let (u, v) = (DVec3::from_array(s.edge_u_m), DVec3::from_array(s.edge_v_m));
        let vertical = |e: DVec3| e.normalize_or_zero().y.abs();
        let n = DVec3::from_array(s.normal);
        if n.y.abs() > 0.7 {
            // A plan: +X right, +Z down; the edge nearer X across.
            let transposed = v.x.abs() > u.x.abs();
            let (across, down) = if transposed { (v, u) } else { (u, v) };
            Self { transposed, flip_x: across.x < 0.0, flip_y: down.z < 0.0, plan: true }
        } else {
            // An elevation seen from the front: up at the top, right as the viewer's right
            // (up × normal).
            let transposed = vertical(u) > vertical(v);
            let (across, down) = if transposed { (v, u) } else { (u, v) };
            let right = DVec3::Y.cross(n);
            Self { transposed, flip_x: across.dot(right) < 0.0, flip_y: down.y > 0.0, plan: false }
        }
    }

    /// Grid (u, v) ∈ [0, 1]² of the picture's (x, y) ∈ [0, 1]².
    fn uv(self, x: f64, y: f64) -> (f64, f64) {
        let (x, y) = (if self.flip_x { 1.0 - x } else { x }, if self.flip_y { 1.0 - y } else { y });
        if self.transposed {
            (y, x)
        } else {
            (x, y)
        }
    }
}

/// The grid's value at (u, v) ∈ [0, 1]², bilinear between cell centres (constant beyond
/// the outer centres).
fn sample(s: &SurfaceLux, u: f64, v: f64) -> f64 {
    if s.cols == 0 || s.rows == 0 || s.grid_lux.len() < s.cols * s.rows {
        return 0.0;
    }
    let fx = (u * s.cols as f64 - 0.5).clamp(0.0, (s.cols - 1) as f64);
    let fy = (v * s.rows as f64 - 0.5).clamp(0.0, (s.rows - 1) as f64);
    let (i, j) = (fx.floor() as usize, fy.floor() as usize);
    let (i1, j1) = ((i + 1).min(s.cols - 1), (j + 1).min(s.rows - 1));
    let (tx, ty) = (fx - i as f64, fy - j as f64);
    let g = |i: usize, j: usize| s.grid_lux[j * s.cols + i];
    let top = g(i, j) * (1.0 - tx) + g(i1, j) * tx;
    let bottom = g(i, j1) * (1.0 - tx) + g(i1, j1) * tx;
    top * (1.0 - ty) + bottom * ty
}

/// How the surface is drawn, in words: a plan or an elevation.
pub fn view_words(s: &SurfaceLux) -> &'static str {
    if Axes::of(s).plan {
        "plan from above: +X right, +Z down"
    } else {
        "elevation seen from the room: up at the top"
    }
}

/// The surface's sides as drawn, metres: across, then down the picture.
fn sides_m(s: &SurfaceLux) -> (f64, f64) {
    let (lu, lv) = (DVec3::from_array(s.edge_u_m).length(), DVec3::from_array(s.edge_v_m).length());
    if Axes::of(s).transposed {
        (lv, lu)
    } else {
        (lu, lv)
    }
}

/// Pixels (across, down) of the surface drawn `long` pixels along its longer side, to
/// scale (at least 8 either way): the size to ask [`field_rgb`] for.
pub fn field_size(s: &SurfaceLux, long: usize) -> (usize, usize) {
    let (across_m, down_m) = sides_m(s);
    let scale = long as f64 / across_m.max(down_m).max(1e-9);
    let side = |m: f64| ((m * scale).round() as usize).max(8);
    (side(across_m), side(down_m))
}

/// The isolux step, lux, of a field white at `top` lx: about eight levels at a round step
/// in the units shown (5 lx, or 0.5 fc).
pub fn step_in(u: Units, top: f64) -> f64 {
    u.to_lux(isolux_step(u.illuminance(top), 8.0))
}

/// The surface as false colour with isolux lines at [`step_in`]'s step in `u`, `w × h` RGB
/// pixels, white at `top` lx (the grid's maximum, or a scale shared with other grids),
/// and the isolux step used, lux: the field alone (boards and the app place it).
pub fn field_rgb(s: &SurfaceLux, w: usize, h: usize, top: f64, u: Units) -> (Vec<u8>, f64) {
    let step = step_in(u, top);
    (field_rgb_stepped(s, w, h, top, step), step)
}

/// [`field_rgb`] with the isolux lines every `step` lx (a round step in other units).
pub fn field_rgb_stepped(s: &SurfaceLux, w: usize, h: usize, top: f64, step: f64) -> Vec<u8> {
    let axes = Axes::of(s);
    let step = step.max(1e-12);
    let top = top.max(1e-12);
    let values: Vec<f64> = (0..w * h)
        .map(|k| {
            let (x, y) = ((k % w) as f64 + 0.5, (k / w) as f64 + 0.5);
            let (u, v) = axes.uv(x / w as f64, y / h as f64);
            sample(s, u, v)
        })
        .collect();
    let level = |v: f64| (v / step).floor() as i64;
    let mut rgb = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let k = y * w + x;
            let here = level(values[k]);
            let edge = (x + 1 < w && level(values[k + 1]) != here)
                || (y + 1 < h && level(values[k + w]) != here)
                || (x > 0 && level(values[k - 1]) != here)
                || (y > 0 && level(values[k - w]) != here);
            let c =
                if edge && s.max_lux > 0.0 { [20, 20, 24] } else { false_colour(values[k] / top) };
            rgb[k * 3..k * 3 + 3].copy_from_slice(&c);
        }
    }
    rgb
}

/// The plot of `vitrine lux --surface NAME --plot`: the field, a colour bar with the isolux
/// levels marked, the sides' lengths and `title` above.
pub fn plot(s: &SurfaceLux, title: &str, u: Units) -> Result<(usize, usize, Vec<u8>), String> {
    let font = Type::new()?;
    let (across_m, down_m) = sides_m(s);
    let (fw, fh) = field_size(s, FIELD);
    let (w, h) = (LEFT + fw + BAR + RIGHT, TOP + fh + BOTTOM);
    let mut rgb = vec![255u8; w * h * 3];
    // The isolux lines at a round step in the units shown.
    let (field, step) = field_rgb(s, fw, fh, s.max_lux, u);
    let num = |v: f64| u.number(v);
    for y in 0..fh {
        let at = ((TOP + y) * w + LEFT) * 3;
        rgb[at..at + fw * 3].copy_from_slice(&field[y * fw * 3..(y + 1) * fw * 3]);
    }
    // The colour bar: the maximum at the top.
    let bar_x = LEFT + fw + 40;
    for y in 0..fh {
        let c = false_colour(1.0 - (y as f64 + 0.5) / fh as f64);
        for x in bar_x..bar_x + BAR - 20 {
            rgb[((TOP + y) * w + x) * 3..((TOP + y) * w + x) * 3 + 3].copy_from_slice(&c);
        }
    }
    let ink = [30, 30, 34];
    let mut labels: Vec<(f64, f64, f64, String)> = Vec::new();
    let max = s.max_lux.max(1e-12);
    let mut lv_lux = step;
    let mut last_y = f64::INFINITY;
    while lv_lux <= s.max_lux && s.max_lux > 0.0 {
        let y = TOP as f64 + fh as f64 * (1.0 - lv_lux / max);
        if last_y - y >= TEXT * 1.1 {
            labels.push((
                bar_x as f64 + (BAR - 20) as f64 + 10.0,
                y + TEXT * 0.35,
                TEXT,
                level_words(u.illuminance(lv_lux)),
            ));
            last_y = y;
        }
        lv_lux += step;
    }
    labels.push((bar_x as f64, TOP as f64 - 16.0, TEXT, u.lux_unit().into()));
    // Tick marks of the levels across the bar, drawn as dark rows.
    let mut lv_lux = step;
    while lv_lux <= s.max_lux && s.max_lux > 0.0 {
        let y = TOP + ((fh as f64 * (1.0 - lv_lux / max)) as usize).min(fh - 1);
        for x in bar_x..bar_x + BAR - 10 {
            rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&[20, 20, 24]);
        }
        lv_lux += step;
    }
    let mut text = |x: f64, baseline: f64, size: f64, t: &str| {
        font.draw(&mut rgb, w, h, x, baseline, size, t, ink);
    };
    for (x, y, size, t) in &labels {
        text(*x, *y, *size, t);
    }
    // A line too long for the plot is cut at a word, with an ellipsis.
    let fit = |t: &str, size: f64| {
        let mut t = t.to_string();
        if font.width(&t, size) <= (w - 40) as f64 {
            return t;
        }
        while !t.is_empty() && font.width(&format!("{t} …"), size) > (w - 40) as f64 {
            match t.rfind(' ') {
                Some(i) => t.truncate(i),
                None => t.clear(),
            }
        }
        format!("{t} …")
    };
    text(20.0, 50.0, TEXT, &fit(title, TEXT));
    text(
        20.0,
        92.0,
        TEXT,
        &fit(
            &format!(
                "{}; isolux lines every {} {lx}; {} × {} points; min {} · mean {} · max {} {lx}; \
                 U0 {:.2}",
                if s.bounce { "direct and one bounce" } else { "direct" },
                level_words(u.illuminance(step)),
                s.cols,
                s.rows,
                num(s.min_lux),
                num(s.mean_lux),
                num(s.max_lux),
                s.uniformity_min_mean,
                lx = u.lux_unit()
            ),
            TEXT,
        ),
    );
    let across = format!("{} {} · {}", figure(u.length(across_m)), u.length_unit(), view_words(s));
    text(
        LEFT as f64 + fw as f64 / 2.0 - font.width(&across, TEXT) / 2.0,
        (TOP + fh) as f64 + 45.0,
        TEXT,
        &across,
    );
    let down = format!("{} {}", figure(u.length(down_m)), u.length_unit());
    text(10.0, TOP as f64 + fh as f64 / 2.0, TEXT, &down);
    Ok((w, h, rgb))
}

/// [`plot`] written to `out` as a PNG (atomically).
pub fn write_plot(
    s: &SurfaceLux,
    title: &str,
    u: Units,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let (w, h, rgb) = plot(s, title, u).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    crate::imageio::write_png(out, w, h, &rgb)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_round_and_give_about_the_levels_asked() {
        assert_eq!(isolux_step(100.0, 8.0), 20.0);
        assert_eq!(isolux_step(16.0, 8.0), 2.0);
        assert_eq!(isolux_step(1800.0, 8.0), 250.0);
        assert_eq!(isolux_step(0.0, 8.0), 1.0);
    }

    #[test]
    fn the_scale_runs_from_black_to_white() {
        assert_eq!(false_colour(0.0), [0, 0, 0]);
        assert_eq!(false_colour(1.0), [255, 255, 255]);
        let y = |c: [u8; 3]| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
        let mut last = -1.0;
        for k in 0..=50 {
            let v = y(false_colour(k as f64 / 50.0));
            assert!(v > last, "lightness rises along the scale ({k})");
            last = v;
        }
    }
}
