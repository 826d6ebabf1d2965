//! The artwork frame: x = image right, y = image up, z = the artwork's normal (toward the
//! viewer), the frame RTI light vectors are written in.

use glam::{DMat3, DVec3};

use crate::scene::model::Artwork;

/// An orthonormal frame at the artwork, in world directions: the frame RTI light vectors
/// are written in. Right-handed (`right = up × normal`) but for a mirrored capture
/// (`artwork.mirrored`), whose image x runs the other way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArtworkFrame {
    /// World direction of image x.
    pub right: DVec3,
    /// World direction of image y.
    pub up: DVec3,
    /// World direction of the normal (image z).
    pub normal: DVec3,
}

impl ArtworkFrame {
    /// The frame of a scene's artwork.
    pub fn of(artwork: &Artwork) -> Self {
        Self { right: artwork.right, up: artwork.up, normal: artwork.normal }
    }

    /// The frame of an artwork facing `normal` with `up` as near its y axis as the normal
    /// allows (`right = up × normal`); `None` if they are parallel or zero. A bare map's
    /// artwork faces the panorama's centre: `facing(−Z, +Y)`, so its right is −X.
    pub fn facing(normal: DVec3, up: DVec3) -> Option<Self> {
        let normal = normal.try_normalize()?;
        let right = up.cross(normal).try_normalize()?;
        Some(Self { right, up: normal.cross(right), normal })
    }

    /// The frame of a work as its scene file gives it (`normal`, `up`, `mirrored`),
    /// before validation; `None` where its up is parallel to its normal or either is zero.
    pub fn of_file(a: &crate::scene::document::ArtworkFile) -> Option<Self> {
        let f = Self::facing(DVec3::from_array(a.normal), DVec3::from_array(a.up))?;
        Some(Self { right: if a.mirrored { -f.right } else { f.right }, ..f })
    }

    /// `artwork_from_world`: rows right, up, normal.
    pub fn artwork_from_world(&self) -> DMat3 {
        DMat3::from_cols(self.right, self.up, self.normal).transpose()
    }

    /// A world direction in the artwork frame (`artwork_from_world · world`).
    pub fn to_artwork(&self, world: DVec3) -> DVec3 {
        DVec3::new(world.dot(self.right), world.dot(self.up), world.dot(self.normal))
    }
}

/// How a capture is shown as it hangs: mirrored left to right (a capture whose frame is
/// left-handed, `artwork.mirrored`), then turned clockwise by quarter turns so that the
/// wall's vertical (world +Y, projected on the artwork) points up the picture. A work
/// facing straight up or down (a table) has no wall vertical and is shown as captured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Hang {
    /// Clockwise quarter turns, 0..=3.
    pub turns: u8,
    /// Mirrored left to right before turning.
    pub mirror: bool,
}

impl Hang {
    /// As captured.
    pub const UPRIGHT: Hang = Hang { turns: 0, mirror: false };

    /// The hang of an artwork in `frame`: the quarter turn nearest to the wall's vertical.
    /// The (mirrored) picture's image x and y are the frame's `up × normal` and `up`.
    pub fn of(frame: &ArtworkFrame) -> Self {
        let true_right = frame.up.cross(frame.normal);
        let mirror = frame.right.dot(true_right) < 0.0;
        let g = DVec3::Y - frame.normal * frame.normal.y;
        // Within 5° of facing straight up or down (a table, a ceiling), the wall's
        // vertical barely lies in the work: shown as captured, not by a quarter turn
        // a slight tilt would pick.
        if g.length() < 5f64.to_radians().sin() {
            return Self { turns: 0, mirror };
        }
        // The wall's vertical in the (mirrored) image's axes: +y upright, −x one turn
        // clockwise (image +x runs down), −y two, +x three.
        let (gx, gy) = (g.dot(true_right), g.dot(frame.up));
        let turns = if gy.abs() >= gx.abs() {
            if gy >= 0.0 {
                0
            } else {
                2
            }
        } else if gx < 0.0 {
            1
        } else {
            3
        };
        Self { turns, mirror }
    }

    /// The hang of a work as its scene file gives it (`normal`, `up`, `mirrored`), before
    /// validation: upright where they are parallel or zero.
    pub fn of_file(a: &crate::scene::document::ArtworkFile) -> Self {
        ArtworkFrame::of_file(a).map_or(Self::UPRIGHT, |f| Self::of(&f))
    }

    /// Whether it changes nothing.
    pub fn is_upright(self) -> bool {
        self == Self::UPRIGHT
    }

    /// The hung picture's width and height, pixels, of a `w × h` capture.
    pub fn size(self, w: usize, h: usize) -> (usize, usize) {
        if self.turns % 2 == 1 {
            (h, w)
        } else {
            (w, h)
        }
    }

    /// The capture pixel shown at hung pixel (u, v) (column, row from the top) of a
    /// `w × h` capture.
    pub fn source(self, u: usize, v: usize, w: usize, h: usize) -> (usize, usize) {
        let (x, y) = match self.turns % 4 {
            0 => (u, v),
            1 => (v, h - 1 - u),
            2 => (w - 1 - u, h - 1 - v),
            _ => (w - 1 - v, u),
        };
        (if self.mirror { w - 1 - x } else { x }, y)
    }

    /// The capture's uv (0..1 across and down) shown at hung uv (u, v): [`Hang::source`]
    /// for points between pixels too (the preview's mapping).
    pub fn source_uv(self, u: f64, v: f64) -> (f64, f64) {
        let (x, y) = match self.turns % 4 {
            0 => (u, v),
            1 => (v, 1.0 - u),
            2 => (1.0 - u, 1.0 - v),
            _ => (1.0 - v, u),
        };
        (if self.mirror { 1.0 - x } else { x }, y)
    }

    /// Where the capture's uv (x, y) shows in the hung picture: [`Hang::source_uv`]
    /// undone.
    pub fn hung_uv(self, x: f64, y: f64) -> (f64, f64) {
        let x = if self.mirror { 1.0 - x } else { x };
        match self.turns % 4 {
            0 => (x, y),
            1 => (1.0 - y, x),
            2 => (1.0 - x, 1.0 - y),
            _ => (y, 1.0 - x),
        }
    }

    /// The capture's uv rectangle `[u0, v0, u1, v1]` under the hung picture's `r`.
    pub fn source_rect_uv(self, r: [f64; 4]) -> [f64; 4] {
        let (a, b) = (self.source_uv(r[0], r[1]), self.source_uv(r[2], r[3]));
        [a.0.min(b.0), a.1.min(b.1), a.0.max(b.0), a.1.max(b.1)]
    }

    /// The preview shader's `View.hang`: the clockwise turns, plus 4 when mirrored.
    pub fn code(self) -> u32 {
        u32::from(self.turns % 4) | if self.mirror { 4 } else { 0 }
    }

    /// The capture's columns and rows `(x0, y0, width, height)` whose pixels make hung
    /// rows `v0..v0 + n` of a `w × h` capture: a band of rows upright or half turned, of
    /// columns for a quarter turn.
    pub fn source_rect(
        self,
        v0: usize,
        n: usize,
        w: usize,
        h: usize,
    ) -> (usize, usize, usize, usize) {
        let (hw, hh) = self.size(w, h);
        let n = n.min(hh.saturating_sub(v0));
        if hw == 0 || n == 0 {
            return (0, 0, 0, 0);
        }
        let (a, b) = (self.source(0, v0, w, h), self.source(hw - 1, v0 + n - 1, w, h));
        let (x0, x1) = (a.0.min(b.0), a.0.max(b.0));
        let (y0, y1) = (a.1.min(b.1), a.1.max(b.1));
        (x0, y0, x1 - x0 + 1, y1 - y0 + 1)
    }

    /// Hung rows `v0..v0 + n` of a `w × h` capture from `pixels`, the capture's pixels of
    /// [`Hang::source_rect`] (`per` values a pixel, row by row).
    pub fn band<T: Copy>(
        self,
        pixels: &[T],
        per: usize,
        v0: usize,
        n: usize,
        w: usize,
        h: usize,
    ) -> Vec<T> {
        let (hw, hh) = self.size(w, h);
        let n = n.min(hh.saturating_sub(v0));
        let (x0, y0, rw, _) = self.source_rect(v0, n, w, h);
        let mut out = Vec::with_capacity(hw * n * per);
        for v in v0..v0 + n {
            for u in 0..hw {
                let (x, y) = self.source(u, v, w, h);
                let at = ((y - y0) * rw + (x - x0)) * per;
                out.extend_from_slice(&pixels[at..at + per]);
            }
        }
        out
    }

    /// The whole hung picture of a `w × h` capture's `pixels` (`per` values a pixel).
    pub fn apply<T: Copy>(self, pixels: &[T], per: usize, w: usize, h: usize) -> Vec<T> {
        if self.is_upright() {
            return pixels.to_vec();
        }
        self.band(pixels, per, 0, self.size(w, h).1, w, h)
    }

    /// "upright", "turned 90° clockwise", "mirrored, turned 180°": for boards and logs.
    pub fn describe(self) -> String {
        let turn = match self.turns % 4 {
            0 => None,
            1 => Some("turned 90° clockwise"),
            2 => Some("turned 180°"),
            _ => Some("turned 90° anticlockwise"),
        };
        match (self.mirror, turn) {
            (false, None) => "as captured".into(),
            (false, Some(t)) => t.into(),
            (true, None) => "mirrored".into(),
            (true, Some(t)) => format!("mirrored, {t}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The continuous maps agree with the pixel map at every pixel's centre, for every
    /// turn and mirror, and undo each other; the shader's code packs both.
    #[test]
    fn the_uv_maps_are_the_pixel_map_between_pixels() {
        let (w, h) = (5usize, 3usize);
        for turns in 0..4u8 {
            for mirror in [false, true] {
                let hang = Hang { turns, mirror };
                let (hw, hh) = hang.size(w, h);
                for v in 0..hh {
                    for u in 0..hw {
                        let (x, y) = hang.source(u, v, w, h);
                        let (hu, hv) = ((u as f64 + 0.5) / hw as f64, (v as f64 + 0.5) / hh as f64);
                        let (cx, cy) = hang.source_uv(hu, hv);
                        let want = ((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
                        assert!((cx - want.0).abs() < 1e-12 && (cy - want.1).abs() < 1e-12);
                        let back = hang.hung_uv(cx, cy);
                        assert!((back.0 - hu).abs() < 1e-12 && (back.1 - hv).abs() < 1e-12);
                    }
                }
                assert_eq!(hang.code(), u32::from(turns) + if mirror { 4 } else { 0 });
                let r = hang.source_rect_uv([0.0, 0.0, 1.0, 1.0]);
                assert_eq!(r, [0.0, 0.0, 1.0, 1.0], "the whole picture is the whole capture");
            }
        }
    }

    #[test]
    fn a_sideways_capture_turns_so_its_x_runs_down() {
        // up = +X on a wall facing +Z: image x = up × normal = −Y, down the wall.
        let f = ArtworkFrame::facing(DVec3::Z, DVec3::X).unwrap();
        let hang = Hang::of(&f);
        assert_eq!(hang, Hang { turns: 1, mirror: false });
        // A 3 × 2 capture, pixels numbered row by row, hung 2 × 3.
        let px: Vec<u32> = (0..6).collect();
        assert_eq!(hang.size(3, 2), (2, 3));
        // Capture rows [0 1 2] over [3 4 5]; turned clockwise: [3 0] [4 1] [5 2].
        assert_eq!(hang.apply(&px, 1, 3, 2), vec![3, 0, 4, 1, 5, 2]);
        // Image +x runs down: hung column fixed, rows follow capture columns.
        for v in 0..3 {
            assert_eq!(hang.source(1, v, 3, 2), (v, 0));
        }
        // Every other quarter and mirror: a permutation, matching a rotation by hand.
        let up = |t: u8| Hang { turns: t, mirror: false };
        assert_eq!(Hang::of(&ArtworkFrame::facing(DVec3::Z, DVec3::Y).unwrap()), up(0));
        assert_eq!(Hang::of(&ArtworkFrame::facing(DVec3::Z, DVec3::NEG_Y).unwrap()), up(2));
        assert_eq!(Hang::of(&ArtworkFrame::facing(DVec3::Z, DVec3::NEG_X).unwrap()), up(3));
        assert_eq!(up(2).apply(&px, 1, 3, 2), vec![5, 4, 3, 2, 1, 0]);
        assert_eq!(up(3).apply(&px, 1, 3, 2), vec![2, 5, 1, 4, 0, 3]);
        let m = Hang { turns: 0, mirror: true };
        assert_eq!(m.apply(&px, 1, 3, 2), vec![2, 1, 0, 5, 4, 3]);
        // Mirrored [2 1 0] over [5 4 3], then turned clockwise and anticlockwise.
        let mt = |t: u8| Hang { turns: t, mirror: true };
        assert_eq!(mt(1).apply(&px, 1, 3, 2), vec![5, 2, 4, 1, 3, 0]);
        assert_eq!(mt(2).apply(&px, 1, 3, 2), vec![3, 4, 5, 0, 1, 2]);
        assert_eq!(mt(3).apply(&px, 1, 3, 2), vec![0, 3, 1, 4, 2, 5]);
        // Within 5° of facing up, no turn; at 10° the wall's vertical shows.
        let tilted = |deg: f64| {
            let n = DVec3::new(0.0, deg.to_radians().cos(), deg.to_radians().sin());
            Hang::of(&ArtworkFrame::facing(n, DVec3::X).unwrap())
        };
        assert!(tilted(3.0).is_upright());
        assert!(!tilted(80.0).is_upright());
        let mut mirrored = f;
        mirrored.right = -mirrored.right;
        assert_eq!(Hang::of(&mirrored), Hang { turns: 1, mirror: true });
        // A table top (facing up) is shown as captured.
        let table = ArtworkFrame::facing(DVec3::Y, DVec3::NEG_Z).unwrap();
        assert!(Hang::of(&table).is_upright());
        // Bands of hung rows put together are the whole.
        for t in 0..4 {
            for mirror in [false, true] {
                let h = Hang { turns: t, mirror };
                let (w0, h0) = (5, 3);
                let px: Vec<u32> = (0..15).flat_map(|i| [i, 100 + i]).collect();
                let whole = h.apply(&px, 2, w0, h0);
                let (_, hh) = h.size(w0, h0);
                let mut joined = Vec::new();
                for v0 in (0..hh).step_by(2) {
                    let (x0, y0, rw, rh) = h.source_rect(v0, 2, w0, h0);
                    let cut: Vec<u32> = (y0..y0 + rh)
                        .flat_map(|y| px[(y * w0 + x0) * 2..(y * w0 + x0 + rw) * 2].to_vec())
                        .collect();
                    joined.extend(h.band(&cut, 2, v0, 2, w0, h0));
                }
                assert_eq!(joined, whole, "{h:?}");
                let mut sorted = whole.clone();
                sorted.sort_unstable();
                let mut want = px.clone();
                want.sort_unstable();
                assert_eq!(sorted, want, "a permutation");
            }
        }
    }

    #[test]
    fn bare_map_frame_faces_the_panorama_centre() {
        let f = ArtworkFrame::facing(DVec3::NEG_Z, DVec3::Y).unwrap();
        assert_eq!(f.right, DVec3::NEG_X);
        assert_eq!(f.up, DVec3::Y);
        // A light straight at the artwork from the panorama's centre is its normal.
        assert!((f.to_artwork(DVec3::NEG_Z) - DVec3::Z).length() < 1e-15);
        let m = f.artwork_from_world();
        assert!((m * DVec3::NEG_X - DVec3::X).length() < 1e-15);
        assert!(ArtworkFrame::facing(DVec3::Y, DVec3::Y).is_none());
    }
}
