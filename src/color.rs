//! Colour transfer functions and luminance, shared by every stage.
//!
//! Photographs and most RTI files hold sRGB-encoded values (IEC 61966-2-1); every light
//! sum in Vitrine happens in linear light. The curves here extend past 1.0 by the same
//! formula so HDR values survive a round trip. Linear RGB is Rec. 709 / sRGB primaries
//! with a D65 white throughout, so [`luminance`] is the one Y of the whole pipeline.

use glam::DVec3;

pub mod adapt;

/// Rec. 709 luminance weights (linear R, G, B → Y): ITU-R BT.709-6, item 3.2 (the
/// weights of the D65 white's primaries; IEC 61966-2-1 uses the same for sRGB).
pub const LUMA: DVec3 = DVec3::new(0.2126, 0.7152, 0.0722);

/// Rec. 709 luminance Y of linear RGB ([`LUMA`] · rgb). Same units as the input: for
/// radiance in the maps of a scene, cd/m²; for a light's `∫ L dω`, lux.
#[inline]
pub fn luminance(rgb: DVec3) -> f64 {
    rgb.dot(LUMA)
}

/// sRGB encoded value (0..1 for the display range) to linear light (0..1 = full scale).
/// IEC 61966-2-1:1999, section 5.2. Negative inputs map to 0.
pub fn srgb_to_linear(encoded: f32) -> f32 {
    if encoded <= 0.0 {
        0.0
    } else if encoded <= 0.040_45 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light (0..1 = full scale) to sRGB encoded (0..1). Inverse of [`srgb_to_linear`].
pub fn linear_to_srgb(linear: f32) -> f32 {
    if linear <= 0.0 {
        0.0
    } else if linear <= 0.003_130_8 {
        linear * 12.92
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// `to_byte(255 · linear_to_srgb(linear))` ([`to_byte`], [`linear_to_srgb`]) by a search
/// of the 256 thresholds where the byte steps up, for hot loops that encode to bytes.
pub fn linear_to_srgb_byte(linear: f32) -> u8 {
    static STEPS: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    let steps = STEPS.get_or_init(|| {
        // steps[b]: the least non-negative f32 that encodes to byte b or more (bisection
        // on the bits of non-negative floats, which order as the floats do).
        let byte = |v: f32| to_byte(255.0 * linear_to_srgb(v));
        let mut steps = [0.0f32; 256];
        for (b, step) in steps.iter_mut().enumerate().skip(1) {
            let (mut lo, mut hi) = (0u32, 2.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if usize::from(byte(f32::from_bits(mid))) >= b {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *step = f32::from_bits(lo);
        }
        steps
    });
    if linear.is_nan() || linear <= 0.0 {
        return 0;
    }
    (steps.partition_point(|s| *s <= linear) - 1) as u8
}

/// Lookup table of [`srgb_to_linear`] for the 256 byte values, for hot loops over 8-bit
/// photographs.
pub fn srgb_byte_to_linear_table() -> [f32; 256] {
    let mut table = [0.0; 256];
    for (byte, value) in table.iter_mut().enumerate() {
        *value = srgb_to_linear(byte as f32 / 255.0);
    }
    table
}

/// Quantise a 0..255 float to a byte: clamp to 0..=255, round half up. NaN maps to 0.
#[inline]
pub fn to_byte(value: f32) -> u8 {
    // `f32::round` is a libm call on baseline x86-64 (no SSE4.1); clamping first and
    // truncating `v + 0.5` is one conversion instruction. NaN stays NaN and `as` maps it to 0.
    (value.clamp(0.0, 255.0) + 0.5) as u8
}

/// [`to_byte`] for f64 values (quantisation of fitted coefficients).
#[inline]
pub fn to_byte_f64(value: f64) -> u8 {
    (value.clamp(0.0, 255.0) + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_byte_search_encodes_as_the_formula_does() {
        let mut v = 0.0f32;
        let mut n = 0;
        while v < 1.5 {
            assert_eq!(linear_to_srgb_byte(v), to_byte(255.0 * linear_to_srgb(v)), "{v}");
            v = v * 1.0007 + 1e-7;
            n += 1;
        }
        assert!(n > 10_000, "{n}");
        for v in [-1.0, 0.0, f32::NAN, f32::INFINITY, 1.0, 1e-30] {
            assert_eq!(linear_to_srgb_byte(v), to_byte(255.0 * linear_to_srgb(v)), "{v}");
        }
    }

    #[test]
    fn srgb_round_trips_every_byte() {
        for byte in 0..=255u8 {
            let encoded = byte as f32 / 255.0;
            let back = linear_to_srgb(srgb_to_linear(encoded));
            assert!((back - encoded).abs() < 1e-5, "byte {byte}: {back} vs {encoded}");
        }
    }

    #[test]
    fn srgb_known_values() {
        // Mid-grey 0.5 encoded is 0.2140 linear (IEC 61966-2-1 tables).
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-5);
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        // The two branches meet at the threshold.
        let t = 0.040_45f32;
        assert!((t / 12.92 - ((t + 0.055) / 1.055).powf(2.4)).abs() < 1e-6);
    }

    #[test]
    fn luminance_of_white_is_one_and_green_dominates() {
        assert!((luminance(DVec3::ONE) - 1.0).abs() < 1e-12);
        assert_eq!(luminance(DVec3::Y), 0.7152);
        assert_eq!(luminance(DVec3::ZERO), 0.0);
    }

    #[test]
    fn to_byte_rounds_and_clamps() {
        assert_eq!(to_byte(-3.0), 0);
        assert_eq!(to_byte(254.5), 255);
        assert_eq!(to_byte(254.49), 254);
        assert_eq!(to_byte(300.0), 255);
        assert_eq!(to_byte(f32::NAN), 0);
        assert_eq!(to_byte(-0.4), 0);
        assert_eq!(to_byte(0.5), 1);
        for i in 0..=2550 {
            let v = i as f32 / 10.0;
            assert_eq!(to_byte(v), v.round() as u8, "{v}");
            assert_eq!(to_byte_f64(v as f64), (v as f64).round() as u8, "{v}");
        }
    }
}
