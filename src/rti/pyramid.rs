//! The coefficient pyramid of an artwork: levels of halved resolution, each pixel the
//! average of the 2 × 2 pixels above it, byte by byte, in every byte array of the file.
//! Every model whose value is linear in its bytes (PTM RGB and LUM, HSH, Relight's web
//! planes but lrgb) relights a coarse pixel by the sums as the average of its finer pixels
//! relit, to the rounding of the mean to a byte and the clamp at zero. An LRGB PTM's value
//! is a colour times a luminance polynomial: its coarse pixel is the rank-one colour ×
//! polynomial nearest the block's mean product ([`halve_lrgb`]); web lrgb planes are
//! averaged one by one (the product of the means). `tests/museum.rs` measures both. The preview draws the region in view
//! from the level nearest the screen's resolution ([`level_for`], [`Window`]), so its cost
//! follows the view, not the capture.

use rayon::prelude::*;

use super::Rti;

/// Levels are made until the longer side is at most this many pixels.
pub const MIN_SIDE: usize = 256;

/// The coarser levels of an artwork (level 0 is the artwork itself, not held here).
#[derive(Debug, Clone, Default)]
pub struct Pyramid {
    /// Levels 1, 2, …: each half the one before, rounded up.
    coarser: Vec<Rti>,
}

impl Pyramid {
    /// The levels of `rti` down to [`MIN_SIDE`], each from the one before (a pass over the
    /// artwork's bytes and a third more); `progress(level, of)` after each.
    pub fn build(rti: &Rti, mut progress: impl FnMut(usize, usize)) -> Self {
        let count = level_sizes(rti.width(), rti.height()).len() - 1;
        let mut coarser: Vec<Rti> = Vec::with_capacity(count);
        for l in 0..count {
            let next = halve(coarser.last().unwrap_or(rti));
            coarser.push(next);
            progress(l + 1, count);
        }
        Self { coarser }
    }

    /// The levels of `rti` by point sampling: level `l`'s pixel (x, y) is the artwork's
    /// pixel (2ˡx, 2ˡy), no average — a copy of a fraction of the bytes, for the first
    /// frames of a large artwork while [`Pyramid::build`] runs.
    pub fn sampled(rti: &Rti) -> Self {
        let (w, h) = (rti.width(), rti.height());
        let coarser = level_sizes(w, h)
            .into_iter()
            .enumerate()
            .skip(1)
            .map(|(l, (lw, lh))| {
                rti.with_pixels(lw, lh, |bytes, per| {
                    let mut out = Vec::with_capacity(lw * lh * per);
                    for y in 0..lh {
                        let row = ((y << l).min(h - 1)) * w;
                        for x in 0..lw {
                            let i = (row + (x << l).min(w - 1)) * per;
                            out.extend_from_slice(&bytes[i..i + per]);
                        }
                    }
                    out
                })
            })
            .collect();
        Self { coarser }
    }

    /// Levels, the artwork's own included (1 where it is already small).
    pub fn levels(&self) -> usize {
        self.coarser.len() + 1
    }

    /// Level `l` (clamped to the coarsest) of the artwork `base` this pyramid was built on.
    pub fn level<'a>(&'a self, base: &'a Rti, l: usize) -> &'a Rti {
        match l.min(self.coarser.len()) {
            0 => base,
            l => &self.coarser[l - 1],
        }
    }

    /// Bytes the coarser levels hold (about a third of the artwork's).
    pub fn bytes(&self) -> usize {
        self.coarser.iter().map(Rti::bytes).sum()
    }
}

/// Width and height of every level of a `width × height` artwork, level 0 first: each
/// half the one before (rounded up) until the longer side is at most [`MIN_SIDE`].
pub fn level_sizes(width: usize, height: usize) -> Vec<(usize, usize)> {
    let mut sizes = vec![(width, height)];
    let (mut w, mut h) = (width, height);
    while w.max(h) > MIN_SIDE {
        (w, h) = (w.div_ceil(2), h.div_ceil(2));
        sizes.push((w, h));
    }
    sizes
}

/// The level the preview keeps whole beneath the view's window: the finest with at most
/// `max_pixels` pixels (the coarsest where none is that small), of `sizes`.
pub fn base_level(sizes: &[(usize, usize)], max_pixels: usize) -> usize {
    sizes.iter().position(|(w, h)| w * h <= max_pixels).unwrap_or(sizes.len().saturating_sub(1))
}

/// The level to draw at `texels_per_pixel` artwork texels (level 0) per screen pixel: the
/// coarsest whose texels are still no larger than a pixel, of `levels`.
pub fn level_for(texels_per_pixel: f64, levels: usize) -> usize {
    if texels_per_pixel.is_nan() || texels_per_pixel <= 1.0 {
        return 0;
    }
    (texels_per_pixel.log2().floor() as usize).min(levels.saturating_sub(1))
}

/// The level of a `width × height` artwork that draws it into at most `room` pixels
/// (across, down) at its aspect: the coarsest whose texels are no larger than the drawn
/// pixels ([`level_for`]), so that resampling to the drawing only ever averages.
pub fn level_to_draw(width: usize, height: usize, room: (usize, usize)) -> usize {
    if width == 0 || height == 0 {
        return 0;
    }
    let across = (room.0 as f64).min(room.1 as f64 * width as f64 / height as f64).max(1.0);
    level_for(width as f64 / across, level_sizes(width, height).len())
}

/// Level `l` of `rti` alone (clamped to the coarsest): halved level by level as
/// [`Pyramid::build`] does, each finer level dropped once the next is made, so that at most
/// a quarter of the artwork's bytes are made besides it.
pub fn level_alone(rti: &Rti, l: usize) -> std::borrow::Cow<'_, Rti> {
    let l = l.min(level_sizes(rti.width(), rti.height()).len() - 1);
    let mut out = std::borrow::Cow::Borrowed(rti);
    for _ in 0..l {
        out = std::borrow::Cow::Owned(halve(&out));
    }
    out
}

/// `rti` at half the resolution (rounded up): each pixel's bytes the rounded mean of the
/// 2 × 2 pixels above it (of the 2 or 1 there are along an odd edge); for LRGB PTMs, whose
/// value is a colour times a luminance polynomial, the colour and polynomial nearest the
/// block's mean product ([`halve_lrgb`]).
pub fn halve(rti: &Rti) -> Rti {
    if let Rti::Ptm(p) = rti {
        if p.format.has_rgb() {
            return Rti::Ptm(halve_lrgb(p));
        }
    }
    let (w, h) = (rti.width(), rti.height());
    let (w2, h2) = (w.div_ceil(2), h.div_ceil(2));
    rti.with_pixels(w2, h2, |bytes, per| {
        let mut out = vec![0u8; w2 * h2 * per];
        if w == 0 || h == 0 {
            return out;
        }
        out.par_chunks_mut(w2 * per).enumerate().for_each(|(y, dst)| {
            for x in 0..w2 {
                let (idx, n) = block(x, y, w, h);
                for b in 0..per {
                    let sum: u32 = idx[..n].iter().map(|i| u32::from(bytes[i * per + b])).sum();
                    dst[x * per + b] = ((sum + n as u32 / 2) / n as u32) as u8;
                }
            }
        });
        out
    })
}

/// The 2 × 2 blocks of each pixel of a `w × h` image at half resolution (rounded up):
/// the pixel indices of the block (1, 2 or 4 of them).
fn block(x: usize, y: usize, w: usize, h: usize) -> ([usize; 4], usize) {
    let cols = if 2 * x + 1 < w { 2 } else { 1 };
    let rows = if 2 * y + 1 < h { 2 } else { 1 };
    let mut out = [0; 4];
    let mut n = 0;
    for dy in 0..rows {
        for dx in 0..cols {
            out[n] = (2 * y + dy) * w + 2 * x + dx;
            n += 1;
        }
    }
    (out, n)
}

/// An LRGB PTM at half the resolution. A pixel's value is its colour `c` (0..1) times its
/// luminance polynomial `a · φ`, so a block's mean value is `(Σ c_k a_kᵀ / n) · φ`: a 3 × 6
/// matrix `M` times the basis. Averaging colours and polynomials apart gives `c̄ āᵀ`, far
/// from `M` where colour and shading vary together (relight-cli's LRGB fit of
/// `full72_ptm_lrgb.ptm` is off by half its RMS so). Here the coarse pixel is `M`'s
/// nearest rank-one `c' a'ᵀ` (power iteration on `M Mᵀ`, exact where the block has one
/// colour or one polynomial), the colour scaled to the block's mean brightness, then
/// `a' = Mᵀ c' / |c'|²` for the colour as quantised, in the file's scale and bias.
pub fn halve_lrgb(p: &super::Ptm) -> super::Ptm {
    let (w, h) = (p.width, p.height);
    let (w2, h2) = (w.div_ceil(2), h.div_ceil(2));
    let mut coeffs = vec![0u8; w2 * h2 * 6];
    let mut rgb = vec![0u8; w2 * h2 * 3];
    if w > 0 && h > 0 {
        coeffs.par_chunks_mut(w2 * 6).zip(rgb.par_chunks_mut(w2 * 3)).enumerate().for_each(
            |(y, (cd, rd))| {
                for x in 0..w2 {
                    let (idx, n) = block(x, y, w, h);
                    let mut m = [[0f64; 6]; 3];
                    let mut mean_c = [0f64; 3];
                    for &i in &idx[..n] {
                        let c: [f64; 3] = std::array::from_fn(|k| p.rgb[i * 3 + k] as f64 / 255.0);
                        for j in 0..6 {
                            let a =
                                (p.coeffs[i * 6 + j] as f64 - p.bias[j] as f64) * p.scale[j] as f64;
                            for (row, ck) in m.iter_mut().zip(c) {
                                row[j] += ck * a / n as f64;
                            }
                        }
                        for k in 0..3 {
                            mean_c[k] += c[k] / n as f64;
                        }
                    }
                    // M Mᵀ's leading eigenvector, from the mean colour.
                    let mut mmt = [[0f64; 3]; 3];
                    for r in 0..3 {
                        for c in 0..3 {
                            mmt[r][c] = (0..6).map(|j| m[r][j] * m[c][j]).sum();
                        }
                    }
                    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    let bright = norm(mean_c);
                    let mut u = if bright > 0.0 { mean_c } else { [1.0; 3] };
                    // From the mean colour, which a block of one hue already is: a few
                    // steps settle it (the two leading eigenvalues of real blocks are far
                    // apart).
                    for _ in 0..4 {
                        let next: [f64; 3] =
                            std::array::from_fn(|r| (0..3).map(|c| mmt[r][c] * u[c]).sum::<f64>());
                        let l = norm(next);
                        if l.is_nan() || l <= 0.0 {
                            break;
                        }
                        u = next.map(|v| v / l);
                    }
                    if u.iter().sum::<f64>() < 0.0 {
                        u = u.map(|v| -v);
                    }
                    let lu = norm(u).max(f64::MIN_POSITIVE);
                    // The colour: the eigenvector's hue at the block's mean brightness.
                    let colour: [u8; 3] = std::array::from_fn(|k| {
                        (u[k].max(0.0) / lu * bright * 255.0).round().clamp(0.0, 255.0) as u8
                    });
                    let cq: [f64; 3] = colour.map(|v| v as f64 / 255.0);
                    let cc = cq.iter().map(|v| v * v).sum::<f64>();
                    for j in 0..6 {
                        let a = if cc > 0.0 {
                            (0..3).map(|k| m[k][j] * cq[k]).sum::<f64>() / cc
                        } else {
                            // Black: any polynomial; the block's mean keeps it smooth.
                            idx[..n]
                                .iter()
                                .map(|&i| {
                                    (p.coeffs[i * 6 + j] as f64 - p.bias[j] as f64)
                                        * p.scale[j] as f64
                                })
                                .sum::<f64>()
                                / n as f64
                        };
                        let s = p.scale[j] as f64;
                        let b = if s != 0.0 { a / s + p.bias[j] as f64 } else { p.bias[j] as f64 };
                        cd[x * 6 + j] = b.round().clamp(0.0, 255.0) as u8;
                    }
                    rd[x * 3..x * 3 + 3].copy_from_slice(&colour);
                }
            },
        );
    }
    super::Ptm { width: w2, height: h2, coeffs, rgb, ..p.clone_header() }
}

/// A rectangle of pixels of one level: what the preview relights or uploads for the view,
/// and where it lies on the artwork.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// The level (0: the artwork's own pixels).
    pub level: usize,
    /// Its first column and row in the level.
    pub x0: usize,
    /// First row, from the top.
    pub y0: usize,
    /// Its width and height, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// The whole level's width and height, pixels.
    pub level_width: usize,
    /// The whole level's height.
    pub level_height: usize,
}

impl Window {
    /// All of `rti` as level `level`.
    pub fn whole(rti: &Rti, level: usize) -> Self {
        let (w, h) = (rti.width(), rti.height());
        Self { level, x0: 0, y0: 0, width: w, height: h, level_width: w, level_height: h }
    }

    /// The pixels of level `level` (`size` pixels) covering artwork uv `[u0, v0, u1, v1]`
    /// (0..1, rows from the top), grown by `margin` of its size on every side and clipped
    /// to the level.
    pub fn covering(size: (usize, usize), level: usize, uv: [f64; 4], margin: f64) -> Self {
        let (lw, lh) = size;
        let (du, dv) = ((uv[2] - uv[0]).max(0.0) * margin, (uv[3] - uv[1]).max(0.0) * margin);
        let clip = |v: f64, n: usize| v.clamp(0.0, 1.0) * n as f64;
        // Edges within 10⁻⁶ of a pixel boundary are on it (a window's own uv, multiplied
        // back, lands a rounding either side).
        const ON: f64 = 1e-6;
        // At most the last pixel: a view that leaves a sliver of the artwork still has one.
        let x0 = ((clip(uv[0] - du, lw) + ON).floor() as usize).min(lw.saturating_sub(1));
        let y0 = ((clip(uv[1] - dv, lh) + ON).floor() as usize).min(lh.saturating_sub(1));
        let x1 = ((clip(uv[2] + du, lw) - ON).ceil() as usize).clamp(x0 + 1, lw.max(1));
        let y1 = ((clip(uv[3] + dv, lh) - ON).ceil() as usize).clamp(y0 + 1, lh.max(1));
        Self { level, x0, y0, width: x1 - x0, height: y1 - y0, level_width: lw, level_height: lh }
    }

    /// Whether it is its whole level.
    pub fn is_whole(&self) -> bool {
        self.x0 == 0
            && self.y0 == 0
            && self.width == self.level_width
            && self.height == self.level_height
    }

    /// Pixels in it.
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }

    /// Its rectangle in artwork uv: `[u0, v0, u1, v1]`.
    pub fn uv(&self) -> [f64; 4] {
        let (lw, lh) = (self.level_width.max(1) as f64, self.level_height.max(1) as f64);
        [
            self.x0 as f64 / lw,
            self.y0 as f64 / lh,
            (self.x0 + self.width) as f64 / lw,
            (self.y0 + self.height) as f64 / lh,
        ]
    }

    /// Whether it holds every pixel of `other` (of the same level).
    pub fn contains(&self, other: &Window) -> bool {
        self.level == other.level
            && other.x0 >= self.x0
            && other.y0 >= self.y0
            && other.x0 + other.width <= self.x0 + self.width
            && other.y0 + other.height <= self.y0 + self.height
    }

    /// Its pixels of `level_rti` (which must be its level) as an RTI of its size.
    pub fn cut(&self, level_rti: &Rti) -> Rti {
        let (lw, w, x0, y0, h) = (level_rti.width(), self.width, self.x0, self.y0, self.height);
        debug_assert_eq!((lw, level_rti.height()), (self.level_width, self.level_height));
        level_rti.with_pixels(w, h, |bytes, per| {
            let mut out = Vec::with_capacity(w * h * per);
            for y in y0..y0 + h {
                let row = (y * lw + x0) * per;
                out.extend_from_slice(&bytes[row..row + w * per]);
            }
            out
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rti::ptm::PtmVersion;
    use crate::rti::{Ptm, PtmFormat};

    fn ptm(w: usize, h: usize) -> Rti {
        let coeffs = (0..w * h * 6).map(|i| (i * 37 % 251) as u8).collect();
        Rti::Ptm(Ptm {
            version: PtmVersion::V1_2,
            format: PtmFormat::Lum,
            width: w,
            height: h,
            scale: [1.0; 6],
            bias: [0; 6],
            coeffs,
            rgb: Vec::new(),
        })
    }

    fn lrgb(w: usize, h: usize, coeffs: Vec<u8>, rgb: Vec<u8>) -> Ptm {
        Ptm {
            version: PtmVersion::V1_2,
            format: PtmFormat::Lrgb,
            width: w,
            height: h,
            scale: [0.5, 0.5, 0.25, 0.25, 0.5, 1.0],
            bias: [128, 128, 100, 100, 128, 0],
            coeffs,
            rgb,
        }
    }

    /// The value of an LRGB pixel's channel `c` under basis values `phi`.
    fn value(p: &Ptm, i: usize, c: usize, phi: &[f64; 6]) -> f64 {
        let a = |j: usize| (p.coeffs[i * 6 + j] as f64 - p.bias[j] as f64) * p.scale[j] as f64;
        p.rgb[i * 3 + c] as f64 / 255.0 * (0..6).map(|j| a(j) * phi[j]).sum::<f64>()
    }

    #[test]
    fn lrgb_blocks_of_one_colour_or_one_polynomial_halve_to_their_mean_value() {
        let phi = [0.1, -0.2, 0.3, 0.05, 0.4, 1.0];
        // One colour, four polynomials; then one polynomial, four colours.
        let colours = [200, 120, 40].repeat(4);
        let polys: Vec<u8> = (0..24).map(|i| (90 + i * 7) as u8).collect();
        let one_poly = [140, 120, 110, 90, 150, 200].repeat(4);
        let hues: Vec<u8> = vec![250, 10, 10, 10, 250, 10, 10, 10, 250, 128, 128, 128];
        for p in [lrgb(2, 2, polys, colours), lrgb(2, 2, one_poly, hues)] {
            let half = halve_lrgb(&p);
            for c in 0..3 {
                let mean = (0..4).map(|i| value(&p, i, c, &phi)).sum::<f64>() / 4.0;
                let got = value(&half, 0, c, &phi);
                // The colour and the coefficients each rounded to a byte.
                assert!((got - mean).abs() < 0.02 * mean.abs().max(1.0), "{c}: {got} vs {mean}");
            }
        }
        // Averaging colour and polynomial apart is far off for a block whose colour and
        // shading vary together: bright red where lit, dark blue where not.
        let p = lrgb(
            2,
            1,
            vec![250, 250, 250, 250, 250, 250, 130, 130, 100, 100, 130, 10],
            vec![250, 0, 0, 0, 0, 60],
        );
        let half = halve_lrgb(&p);
        for c in 0..3 {
            let mean = (0..2).map(|i| value(&p, i, c, &phi)).sum::<f64>() / 2.0;
            let got = value(&half, 0, c, &phi);
            let apart = {
                let a = |j: usize| {
                    ((p.coeffs[j] as f64 + p.coeffs[6 + j] as f64) / 2.0 - p.bias[j] as f64)
                        * p.scale[j] as f64
                };
                (p.rgb[c] as f64 + p.rgb[3 + c] as f64) / 510.0
                    * (0..6).map(|j| a(j) * phi[j]).sum::<f64>()
            };
            assert!((got - mean).abs() <= (apart - mean).abs() + 1e-9, "{c}: {got} {apart} {mean}");
        }
    }

    #[test]
    fn halving_averages_each_byte_of_the_blocks_above() {
        let rti = ptm(5, 3);
        let half = halve(&rti);
        let (Rti::Ptm(a), Rti::Ptm(b)) = (&rti, &half) else { unreachable!() };
        assert_eq!((b.width, b.height), (3, 2));
        // Pixel (1, 0) averages (2..4, 0..2); pixel (2, 1) is pixel (4, 2) alone.
        for k in 0..6 {
            let s: u32 = [(2, 0), (3, 0), (2, 1), (3, 1)]
                .iter()
                .map(|(x, y)| u32::from(a.coeffs[(y * 5 + x) * 6 + k]))
                .sum();
            assert_eq!(u32::from(b.coeffs[6 + k]), (s + 2) / 4);
            assert_eq!(b.coeffs[(3 + 2) * 6 + k], a.coeffs[(2 * 5 + 4) * 6 + k]);
        }
    }

    #[test]
    fn levels_go_down_to_the_smallest_side_and_windows_cut_their_pixels() {
        let rti = ptm(1000, 300);
        let p = Pyramid::build(&rti, |_, _| {});
        // 1000 → 500 → 250: three levels in all.
        assert_eq!(p.levels(), 3);
        assert_eq!(p.level(&rti, 2).width(), 250);
        assert_eq!(p.level(&rti, 9).width(), 250, "clamped to the coarsest");
        assert_eq!(level_sizes(1000, 300), [(1000, 300), (500, 150), (250, 75)]);
        assert_eq!(base_level(&level_sizes(1000, 300), 100_000), 1);
        assert_eq!(base_level(&level_sizes(1000, 300), 10), 2);
        assert_eq!(level_for(0.5, 3), 0);
        assert_eq!(level_for(3.9, 3), 1);
        assert_eq!(level_for(100.0, 3), 2);
        let win = Window::covering((1000, 300), 0, [0.25, 0.5, 0.5, 1.0], 0.0);
        assert_eq!((win.x0, win.y0, win.width, win.height), (250, 150, 250, 150));
        assert!(!win.is_whole() && Window::whole(&rti, 0).is_whole());
        let cut = win.cut(&rti);
        let (Rti::Ptm(a), Rti::Ptm(c)) = (&rti, &cut) else { unreachable!() };
        assert_eq!(&c.coeffs[..6], &a.coeffs[(150 * 1000 + 250) * 6..][..6]);
        assert_eq!(win.uv(), [0.25, 0.5, 0.5, 1.0]);
        let grown = Window::covering((1000, 300), 0, [0.25, 0.5, 0.5, 1.0], 0.5);
        assert!(grown.contains(&win) && !win.contains(&grown));
        // A view at the artwork's very edge (uv 1.0) still has its last pixel.
        let edge = Window::covering((100, 50), 0, [1.0, 1.0, 1.0, 1.0], 0.0);
        assert_eq!((edge.x0, edge.y0, edge.width, edge.height), (99, 49, 1, 1));
        // A window's own uv gives it back, at any size.
        for (w, h) in [(1206, 1185), (12000, 8000), (997, 13)] {
            let a = Window::covering((w, h), 0, [0.4, 0.35, 0.7, 0.6], 0.0);
            assert_eq!(Window::covering((w, h), 0, a.uv(), 0.0), a);
        }
        assert_eq!((grown.y0 + grown.height, grown.x0), (300, 125));
    }
}
