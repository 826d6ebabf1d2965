//! Chromatic adaptation of what is shown: the relit artwork as a camera balanced for
//! daylight records it, or as the eye of a visitor in the room sees it.
//!
//! Linear RGB in Vitrine is Rec. 709 / sRGB with a D65 white, so a display image is what a
//! camera with a daylight white balance would record: under a 3 000 K lamp a white sheet
//! shows orange. A visitor's eye adapts to the light of the room and sees it nearly white.
//! [`Cat`] is the one 3 × 3 matrix on linear RGB that every display path applies before
//! the exposure and tone curve (`relight::display`, the GPU preview's shader, boards, PNGs):
//! von Kries scaling in the CAT02 cone space (CIE 159:2004, CIECAM02) from the white of the
//! light on the work to D65, by CIECAM02's degree of adaptation `D` at that light's level
//! ([`Adaptation::Visitor`]) or wholly (`D` = 1, [`Adaptation::Full`]). EXR files and every
//! figure (lux, the methods' ΔE95) stay as lit: adaptation is a way of looking, not light.

use glam::{DMat3, DVec3};

/// How the colours of a display image are adapted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Adaptation {
    /// None: as a camera balanced for daylight (D65) records it.
    None,
    /// As a visitor sees it: adapted to the light on the work by CIECAM02's degree of
    /// adaptation at its level (0.83 at 50 lx, 0.85 at 200 lx, 0.99 at 5 000 lx).
    #[default]
    Visitor,
    /// Fully adapted to the light on the work: its white shows white.
    Full,
}

impl crate::choice::Choice for Adaptation {
    const ALL: &'static [Self] = &[Self::Visitor, Self::None, Self::Full];

    fn label(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Visitor => "visitor",
            Self::Full => "full",
        }
    }

    fn about(self) -> &'static str {
        match self {
            Self::None => {
                "as a camera balanced for daylight (D65) records it: warm light shows warm"
            }
            Self::Visitor => {
                "as a visitor sees it: adapted to the light on the work as far as the eye adapts \
                 at its level (CIECAM02's degree of adaptation, von Kries in CAT02)"
            }
            Self::Full => {
                "fully adapted to the light on the work: a white surface shows white (von Kries \
                 in CAT02)"
            }
        }
    }
}

impl Adaptation {
    /// A few words for captions and status lines ("as a visitor sees it").
    pub fn words(self) -> &'static str {
        match self {
            Self::None => "as a daylight camera sees it",
            Self::Visitor => "as a visitor sees it",
            Self::Full => "fully adapted",
        }
    }
}

/// Linear sRGB (D65) to CIE XYZ, IEC 61966-2-1 (the inverse of the matrix
/// `scene::photometry::cct_to_rgb` uses), as columns.
const RGB_TO_XYZ: DMat3 = DMat3::from_cols(
    DVec3::new(0.412_456_4, 0.212_672_9, 0.019_333_9),
    DVec3::new(0.357_576_1, 0.715_152_2, 0.119_192_0),
    DVec3::new(0.180_437_5, 0.072_175_0, 0.950_304_1),
);

/// CIE XYZ to linear sRGB (D65), IEC 61966-2-1's published inverse of [`RGB_TO_XYZ`], as
/// columns.
const XYZ_TO_RGB: DMat3 = DMat3::from_cols(
    DVec3::new(3.240_454_2, -0.969_266_0, 0.055_643_4),
    DVec3::new(-1.537_138_5, 1.876_010_8, -0.204_025_9),
    DVec3::new(-0.498_531_4, 0.041_556_0, 1.057_225_2),
);

/// CIECAM02's CAT02: XYZ to its sharpened cone responses (CIE 159:2004), as columns.
const CAT02: DMat3 = DMat3::from_cols(
    DVec3::new(0.7328, -0.7036, 0.0030),
    DVec3::new(0.4296, 1.6975, 0.0136),
    DVec3::new(-0.1624, 0.0061, 0.9834),
);

/// The cone gains are held within this factor of 1: a light of one saturated primary has a
/// cone response near zero, and its full adaptation would amplify noise without bound.
const MAX_GAIN: f64 = 64.0;

/// The adapting luminance of a room whose work receives `illuminance_lux`: 20 % of the
/// luminance of a white Lambertian surface there (`E / π`), CIECAM02's usual `L_A`, cd/m².
pub fn adapting_luminance(illuminance_lux: f64) -> f64 {
    illuminance_lux.max(0.0) / (5.0 * std::f64::consts::PI)
}

/// CIECAM02's degree of adaptation for an average surround (`F` = 1) at the adapting
/// luminance `l_a` (cd/m²): `D = F (1 − e^((−L_A − 42) / 92) / 3.6)`, in [0.82, 1].
pub fn degree_of_adaptation(l_a: f64) -> f64 {
    let l_a = if l_a.is_finite() { l_a.max(0.0) } else { 0.0 };
    (1.0 - (-(l_a + 42.0) / 92.0).exp() / 3.6).clamp(0.0, 1.0)
}

/// CIE 1931 xy chromaticity of linear sRGB; `None` for black or a value with no positive
/// X + Y + Z.
pub fn chromaticity(rgb: DVec3) -> Option<(f64, f64)> {
    let xyz = RGB_TO_XYZ * rgb;
    let s = xyz.x + xyz.y + xyz.z;
    (s.is_finite() && s > 0.0).then(|| (xyz.x / s, xyz.y / s))
}

/// CIE 1931 xy on the Planckian locus at `cct_k` by the cubic approximation of Kim et
/// al. (2002), valid 1 667 – 25 000 K (clamped there).
pub fn planckian_xy(cct_k: f64) -> (f64, f64) {
    let t = cct_k.clamp(1667.0, 25_000.0);
    let (t2, t3) = (t * t, t * t * t);
    let x = if t <= 4000.0 {
        -0.266_123_9e9 / t3 - 0.234_358_9e6 / t2 + 0.877_695_6e3 / t + 0.179_910
    } else {
        -3.025_846_9e9 / t3 + 2.107_037_9e6 / t2 + 0.222_634_7e3 / t + 0.240_390
    };
    let (x2, x3) = (x * x, x * x * x);
    let y = if t <= 2222.0 {
        -1.106_381_4 * x3 - 1.348_110_20 * x2 + 2.185_558_32 * x - 0.202_196_83
    } else if t <= 4000.0 {
        -0.954_947_6 * x3 - 1.374_185_93 * x2 + 2.091_370_15 * x - 0.167_488_67
    } else {
        3.081_758_0 * x3 - 5.873_386_70 * x2 + 3.751_129_97 * x - 0.370_014_83
    };
    (x, y)
}

/// Linear sRGB of chromaticity `xy` at Y = 1 (IEC 61966-2-1's XYZ → RGB).
pub fn xy_to_rgb(x: f64, y: f64) -> DVec3 {
    XYZ_TO_RGB * DVec3::new(x / y, 1.0, (1.0 - x - y) / y)
}

/// How far a chromaticity may lie from the Planckian locus (Δuv in CIE 1960 uv) and still
/// be given a colour temperature: CIE 15's ± 0.05.
pub const MAX_DUV: f64 = 0.05;

/// Correlated colour temperature of the chromaticity `xy`: the temperature whose point
/// of the locus ([`planckian_xy`]) is nearest in CIE 1960 uv (CIE 15's definition),
/// searched from McCamy's cubic (1992) within a factor of 1.3 either side, so a light of
/// `cct_to_rgb(t)` reads `t` back. `None` outside 1 667 – 25 000 K or farther than
/// [`MAX_DUV`] from the locus, where a colour temperature means little (a red or blue
/// light).
pub fn cct_of_xy(x: f64, y: f64) -> Option<f64> {
    let n = (x - 0.3320) / (0.1858 - y);
    let guess = 449.0 * n.powi(3) + 3525.0 * n.powi(2) + 6823.3 * n + 5520.33;
    if !(guess.is_finite() && (1667.0..=25_000.0).contains(&guess)) {
        return None;
    }
    let uv = |x: f64, y: f64| {
        let d = -2.0 * x + 12.0 * y + 3.0;
        (4.0 * x / d, 6.0 * y / d)
    };
    let (u, v) = uv(x, y);
    let distance = |t: f64| {
        let (lx, ly) = planckian_xy(t);
        let (lu, lv) = uv(lx, ly);
        (u - lu).hypot(v - lv)
    };
    // Golden-section search in ln t (the distance is unimodal along the locus here).
    let (mut a, mut b) = ((guess / 1.3).max(1667.0).ln(), (guess * 1.3).min(25_000.0).ln());
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if distance(c.exp()) < distance(d.exp()) {
            b = d;
        } else {
            a = c;
        }
    }
    let t = ((a + b) / 2.0).exp();
    (distance(t) <= MAX_DUV).then_some(t)
}

/// The chromatic adaptation of one display image: a 3 × 3 matrix on linear sRGB from the
/// white of the light on the work toward D65.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cat {
    /// What was asked.
    pub adaptation: Adaptation,
    /// The matrix on linear RGB, rows (`out_r = rows[0] · rgb`).
    pub rows: [[f32; 3]; 3],
    /// The degree of adaptation applied (0 for none; CIECAM02's `D` for a visitor; 1 full).
    pub degree: f64,
    /// The white adapted from: the light on the work's linear RGB at unit luminance (CIE
    /// Y; zero where no light reaches it).
    pub white: DVec3,
}

impl Cat {
    /// No adaptation.
    pub const IDENTITY: Cat = Cat {
        adaptation: Adaptation::None,
        rows: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        degree: 0.0,
        white: DVec3::ZERO,
    };

    /// The adaptation `adaptation` to a work lit by light of linear RGB `light_rgb` (any
    /// scale: its chromaticity counts) giving `illuminance_lux` (the visitor's degree of
    /// adaptation follows its level). No light, or a light of no positive luminance, is
    /// adapted to nothing.
    pub fn new(adaptation: Adaptation, light_rgb: DVec3, illuminance_lux: f64) -> Cat {
        // Its Y as CIE XYZ has it (D65's, linear (1, 1, 1), is 1 there): the white then
        // goes to (1, 1, 1) exactly.
        let y = (RGB_TO_XYZ * light_rgb).y;
        if !(y.is_finite() && y > 0.0) {
            return Cat { adaptation, ..Cat::IDENTITY };
        }
        let white = light_rgb / y;
        let degree = match adaptation {
            Adaptation::None => 0.0,
            Adaptation::Visitor => degree_of_adaptation(adapting_luminance(illuminance_lux)),
            Adaptation::Full => 1.0,
        };
        if degree == 0.0 {
            return Cat { adaptation, white, ..Cat::IDENTITY };
        }
        // Cone responses of the source white and of D65 (linear RGB (1, 1, 1)), both at Y = 1.
        let to_cone = CAT02 * RGB_TO_XYZ;
        let source = to_cone * white;
        let target = to_cone * DVec3::ONE;
        let gain = |t: f64, s: f64| {
            let full = if s > 0.0 { (t / s).clamp(1.0 / MAX_GAIN, MAX_GAIN) } else { MAX_GAIN };
            degree * full + (1.0 - degree)
        };
        let scale = DMat3::from_diagonal(DVec3::new(
            gain(target.x, source.x),
            gain(target.y, source.y),
            gain(target.z, source.z),
        ));
        let m = to_cone.inverse() * scale * to_cone;
        let row = |i: usize| [m.row(i).x as f32, m.row(i).y as f32, m.row(i).z as f32];
        Cat { adaptation, rows: [row(0), row(1), row(2)], degree, white }
    }

    /// The adaptation `adaptation` asks for an image whose artwork centre receives
    /// `centre_rgb` times `capture_lux` (its illuminance over the capture's, linear RGB, as
    /// `Relit`, `Lit` and the app's sides carry it): to that light, at its level.
    pub fn at_centre(adaptation: Adaptation, centre_rgb: DVec3, capture_lux: f64) -> Cat {
        Cat::new(adaptation, centre_rgb, crate::color::luminance(centre_rgb) * capture_lux)
    }

    /// Whether the matrix is the identity (nothing to apply).
    pub fn is_identity(&self) -> bool {
        self.rows == Cat::IDENTITY.rows
    }

    /// The adapted linear RGB of `rgb`.
    #[inline]
    pub fn apply(&self, rgb: [f32; 3]) -> [f32; 3] {
        let r = &self.rows;
        let dot = |row: &[f32; 3]| row[0] * rgb[0] + row[1] * rgb[1] + row[2] * rgb[2];
        [dot(&r[0]), dot(&r[1]), dot(&r[2])]
    }

    /// The matrix as three columns of four floats (the fourth 0), as WGSL lays out a
    /// `mat3x3<f32>` in a uniform.
    pub fn columns(&self) -> [[f32; 4]; 3] {
        let r = &self.rows;
        std::array::from_fn(|c| [r[0][c], r[1][c], r[2][c], 0.0])
    }

    /// The correlated colour temperature of the white adapted from, where it has one.
    pub fn white_cct_k(&self) -> Option<f64> {
        chromaticity(self.white).and_then(|(x, y)| cct_of_xy(x, y))
    }

    /// What was adapted to, in a few words (a board panel's): "adapted to 2990 K, D 0.84",
    /// "adapted to 2990 K" (full), "2990 K, not adapted", "no light, not adapted",
    /// "adapted to a coloured light, D 0.84". The temperature to 10 K.
    pub fn brief(&self) -> String {
        let light = match self.white_cct_k() {
            Some(t) => format!("{:.0} K", (t / 10.0).round() * 10.0),
            None if self.white == DVec3::ZERO => "no light".to_string(),
            None => "a coloured light".to_string(),
        };
        match self.adaptation {
            _ if self.degree == 0.0 => format!("{light}, not adapted"),
            Adaptation::Full => format!("adapted to {light}"),
            _ => format!("adapted to {light}, D {:.2}", self.degree),
        }
    }

    /// The adaptation in words, for messages: "as a visitor sees it, adapted to 2990 K,
    /// D 0.84", "fully adapted to 2990 K", "as a daylight camera sees it, 2990 K, not
    /// adapted".
    pub fn describe(&self) -> String {
        match self.adaptation {
            Adaptation::Full if self.degree > 0.0 => format!("fully {}", self.brief()),
            a => format!("{}, {}", a.words(), self.brief()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::photometry::cct_to_rgb;

    #[test]
    fn the_matrices_are_the_standards() {
        // D65 (linear RGB 1, 1, 1) is XYZ (0.95047, 1, 1.08883).
        let d65 = RGB_TO_XYZ * DVec3::ONE;
        assert!((d65 - DVec3::new(0.95047, 1.0, 1.08883)).abs().max_element() < 2e-6, "{d65}");
        // Its Y row is the luminance of colour::luminance (Rec. 709, to 4 digits).
        let y = RGB_TO_XYZ.row(1);
        assert!((y - crate::color::LUMA).abs().max_element() < 1e-4, "{y}");
        // CAT02's rows sum to 1: equal-energy white has equal cone responses.
        for i in 0..3 {
            let s = CAT02.row(i).element_sum();
            assert!((s - 1.0).abs() < 1e-9, "row {i}: {s}");
        }
        // The published XYZ → RGB (which cct_to_rgb uses) is this matrix's inverse, to its
        // 7 digits, in every entry.
        let back = RGB_TO_XYZ.inverse();
        assert!(
            (back.row(0) - DVec3::new(3.240_454_2, -1.537_138_5, -0.498_531_4)).abs().max_element()
                < 1e-5
        );
        let product = XYZ_TO_RGB * RGB_TO_XYZ;
        for (i, j) in (0..3).flat_map(|i| (0..3).map(move |j| (i, j))) {
            let want = f64::from(u8::from(i == j));
            assert!((product.col(j)[i] - want).abs() < 1e-6, "({i}, {j}): {}", product.col(j)[i]);
        }
    }

    #[test]
    fn colour_temperatures_read_back_the_planckian_locus() {
        // Illuminant A (2856 K: x 0.44757, y 0.40745) and D65 (x 0.31271, y 0.32902; 6504 K
        // by CIE 15), within the cubic locus's own error of the true one.
        assert!((cct_of_xy(0.44757, 0.40745).unwrap() - 2856.0).abs() < 15.0);
        assert!((cct_of_xy(0.31271, 0.32902).unwrap() - 6504.0).abs() < 30.0);
        // The locus of cct_to_rgb, through RGB and chromaticity, read back to 1 K.
        for t in [1800.0, 2700.0, 3000.0, 4000.0, 5000.0, 6500.0, 10_000.0] {
            let (x, y) = chromaticity(cct_to_rgb(t)).unwrap();
            let back = cct_of_xy(x, y).unwrap();
            assert!((back - t).abs() < 1.0, "{t} K read as {back}");
        }
        assert_eq!(chromaticity(DVec3::ZERO), None);
        // Off the locus: no colour temperature, though McCamy's cubic gives a number.
        assert_eq!(cct_of_xy(0.15, 0.06), None, "deep blue");
        assert_eq!(cct_of_xy(0.30, 0.60), None, "green");
        assert_eq!(chromaticity(DVec3::X).and_then(|(x, y)| cct_of_xy(x, y)), None, "red");
        // Just off it (Δuv about 0.006 from 3000 K's point, toward magenta): still near 3000 K.
        let (x, y) = planckian_xy(3000.0);
        assert!((cct_of_xy(x, y).unwrap() - 3000.0).abs() < 0.5);
        assert!((cct_of_xy(x + 0.004, y - 0.008).unwrap() - 3000.0).abs() < 200.0);
    }

    #[test]
    fn the_degree_of_adaptation_follows_ciecam02() {
        // D = 1 − e^(−(L_A + 42)/92) / 3.6: at L_A = 0, 1 − e^(−42/92)/3.6.
        assert!((degree_of_adaptation(0.0) - (1.0 - (-42.0f64 / 92.0).exp() / 3.6)).abs() < 1e-12);
        assert!((degree_of_adaptation(0.0) - 0.824).abs() < 1e-3);
        // A lit gallery (200 lx: L_A = 12.7 cd/m²) and daylight (10⁵ lx): towards 1.
        let gallery = degree_of_adaptation(adapting_luminance(200.0));
        assert!((adapting_luminance(200.0) - 200.0 / (5.0 * std::f64::consts::PI)).abs() < 1e-12);
        assert!((0.84..0.86).contains(&gallery), "{gallery}");
        assert!(degree_of_adaptation(adapting_luminance(1e5)) > 0.9999);
        assert_eq!(degree_of_adaptation(f64::NAN), degree_of_adaptation(0.0));
    }

    #[test]
    fn full_adaptation_shows_the_lights_white_as_white_and_keeps_its_luminance() {
        for t in [2200.0, 3000.0, 4000.0, 10_000.0] {
            let light = cct_to_rgb(t);
            let cat = Cat::new(Adaptation::Full, light * 300.0, 300.0);
            let out = cat.apply([light.x as f32, light.y as f32, light.z as f32]);
            for c in out {
                assert!((c - 1.0).abs() < 1e-5, "{t} K: {out:?}");
            }
            assert_eq!(cat.degree, 1.0);
            let cct = cat.white_cct_k().unwrap();
            assert!((cct - t).abs() < 1.0, "{t} K white read as {cct}");
        }
    }

    #[test]
    fn a_visitor_adapts_part_way_and_none_leaves_the_colour() {
        let light = cct_to_rgb(3000.0);
        let rgb = [light.x as f32, light.y as f32, light.z as f32];
        let rb = |c: [f32; 3]| c[0] / c[2];
        let none = Cat::new(Adaptation::None, light, 200.0);
        assert!(none.is_identity());
        assert_eq!(none.apply(rgb), rgb);
        let visitor = Cat::new(Adaptation::Visitor, light, 200.0);
        let full = Cat::new(Adaptation::Full, light, 200.0);
        let (n, v, f) = (rb(none.apply(rgb)), rb(visitor.apply(rgb)), rb(full.apply(rgb)));
        assert!(n > 2.0 && n > v && v > f && (f - 1.0).abs() < 1e-3, "{n} {v} {f}");
        // Von Kries blended by D moves the cone responses of the light's white a fraction
        // D of the way to D65's: being linear, so does its RGB (unit luminance here).
        let white = light / (RGB_TO_XYZ * light).y;
        let d = visitor.degree;
        let got = visitor.apply([white.x as f32, white.y as f32, white.z as f32]);
        for c in 0..3 {
            let want = d + (1.0 - d) * white[c];
            assert!((got[c] as f64 - want).abs() < 1e-5, "channel {c}: {} vs {want}", got[c]);
        }
        // D65 light needs no adaptation, at any degree.
        let d65 = Cat::new(Adaptation::Full, DVec3::ONE, 200.0);
        for (i, row) in d65.rows.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                assert!((v - f32::from(i == j)).abs() < 1e-5, "{:?}", d65.rows);
            }
        }
    }

    #[test]
    fn no_light_or_a_pure_primary_stays_finite() {
        assert!(Cat::new(Adaptation::Full, DVec3::ZERO, 0.0).is_identity());
        assert!(Cat::new(Adaptation::Visitor, DVec3::splat(f64::NAN), 1.0).is_identity());
        for light in [DVec3::X, DVec3::Y, DVec3::Z, DVec3::new(1.0, 0.0, 1e-9)] {
            let cat = Cat::new(Adaptation::Full, light, 100.0);
            assert!(cat.rows.iter().flatten().all(|v| v.is_finite()), "{light}: {:?}", cat.rows);
        }
    }

    #[test]
    fn describe_names_the_light_and_the_degree() {
        let cat = Cat::new(Adaptation::Visitor, cct_to_rgb(3000.0), 200.0);
        let words = cat.describe();
        assert!(words.starts_with("as a visitor sees it, adapted to 30"), "{words}");
        assert!(words.ends_with(" K, D 0.85"), "{words}");
        let none = Cat::new(Adaptation::None, cct_to_rgb(3000.0), 200.0).describe();
        assert!(none.starts_with("as a daylight camera sees it, 30"), "{none}");
        let full = Cat::new(Adaptation::Full, cct_to_rgb(3000.0), 200.0).describe();
        assert_eq!(full, "fully adapted to 3000 K");
        assert!(none.ends_with(" K, not adapted"), "{none}");
        let full = Cat::new(Adaptation::Full, cct_to_rgb(4000.0), 200.0).brief();
        assert!(full.starts_with("adapted to 40") && full.ends_with("0 K"), "{full}");
        let red = Cat::new(Adaptation::Visitor, DVec3::X, 200.0).brief();
        assert_eq!(red, "adapted to a coloured light, D 0.85");
        let dark = Cat::new(Adaptation::Full, DVec3::ZERO, 0.0).brief();
        assert_eq!(dark, "no light, not adapted");
        assert_eq!(Cat::IDENTITY.columns()[1], [0.0, 1.0, 0.0, 0.0]);
    }
}
