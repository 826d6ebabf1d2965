//! A plain photograph (JPEG, PNG, TIFF) as an artwork: a flat diffuse surface whose albedo
//! is the photograph, relit like any RTI.
//!
//! A Lambertian surface lit from `l` returns `albedo · cos θ`, and cos θ lies exactly in
//! the first two bands of the HSH basis ([`crate::rti::basis`]): with c = cos θ,
//! `H₀ = 1/√(2π)` and `H₂ = √(3/(2π)) (2c − 1)`, so `c = ½ √(2π) H₀ + ½ √(2π/3) H₂`. The
//! photograph becomes a four-term HSH whose terms 0 and 2 are the albedo times those
//! weights (terms 1 and 3 zero): under a frontal light it is the photograph again, and at
//! any other angle the same picture darkened by the cosine, through every method and the
//! GPU as any HSH is. Its values are linear light ([`Encoding::Linear`]): the photograph's
//! sRGB is decoded, then quantised to the RTI's bytes with an ordered dither, so that dark
//! areas keep their mean to well under a level instead of banding.

use std::path::Path;

use super::{Encoding, Hsh, Rti, RtiError, RtiFile, Sidecar};

/// Whether `path` names a photograph Vitrine relights as a flat diffuse surface, by its
/// extension.
pub fn is_photo(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| {
        ["jpg", "jpeg", "png", "tif", "tiff"].iter().any(|x| e.eq_ignore_ascii_case(x))
    })
}

/// The HSH weights of cos θ: terms 0 and 2 (see the module's note).
pub fn cosine_weights() -> [f32; 4] {
    let tau = 2.0 * std::f64::consts::PI;
    [(0.5 * tau.sqrt()) as f32, 0.0, (0.5 * (tau / 3.0).sqrt()) as f32, 0.0]
}

/// The 4 × 4 Bayer matrix's thresholds, (k + ½)/16.
fn dither(x: usize, y: usize) -> f32 {
    const BAYER: [[u8; 4]; 4] = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];
    (BAYER[y % 4][x % 4] as f32 + 0.5) / 16.0
}

/// The photograph at `path` as a flat diffuse artwork: its pixels' linear albedo in a
/// four-term HSH (see the module's note), linear.
pub fn load(path: &Path) -> Result<RtiFile, RtiError> {
    let (w, h) = image::image_dimensions(path)
        .map_err(|e| RtiError::image(path, format!("cannot read the photograph: {e}")))?;
    let (w, h) = (w as usize, h as usize);
    let max = super::ptm::MAX_SIDE;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(RtiError::image(
            path,
            format!("is {w}x{h}: a photograph artwork may be 1 to {max} pixels a side"),
        ));
    }
    // The decoded image (16 bits a sample at most) and the RTI's 12 bytes a pixel.
    crate::limits::check(
        format!("{}: a photograph of {w}x{h}", path.display()),
        (w as u64 * h as u64).saturating_mul(6 + 12),
        "use a smaller photograph",
    )
    .map_err(|e| RtiError::Invalid(e.to_string()))?;
    let img = image::open(path)
        .map_err(|e| RtiError::image(path, format!("cannot read the photograph: {e}")))?;
    let rgb = img.into_rgb16();
    let terms = 4;
    let mut data = vec![0u8; w * h * 3 * terms];
    // Each 16-bit sample's linear value on the byte scale, by table.
    let table: Vec<f32> =
        (0..=u16::MAX).map(|v| 255.0 * crate::color::srgb_to_linear(v as f32 / 65535.0)).collect();
    for (i, px) in rgb.pixels().enumerate() {
        let (x, y) = (i % w, i / w);
        let t = dither(x, y);
        for ch in 0..3 {
            let byte = (table[px.0[ch] as usize] + t).floor().clamp(0.0, 255.0) as u8;
            let at = i * 3 * terms + ch * terms;
            data[at] = byte;
            data[at + 2] = byte;
        }
    }
    let hsh = Hsh {
        width: w,
        height: h,
        terms,
        basis_type: super::hsh::BASIS_TYPE_HSH,
        scale: cosine_weights().to_vec(),
        bias: vec![0.0; terms],
        data,
    };
    Ok(RtiFile { rti: Rti::Hsh(hsh), sidecar: Sidecar { encoding: Encoding::Linear, fit: None } })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weights give cos θ exactly at every polar angle (the basis's own functions).
    #[test]
    fn the_weights_are_the_cosine() {
        let wts = cosine_weights();
        let mut basis = [0.0; 16];
        for deg in [0.0f64, 10.0, 30.0, 45.0, 60.0, 80.0, 87.0] {
            for phi in [0.0, 1.0, 2.5, 4.0] {
                crate::rti::basis::hsh_basis_angles(deg.to_radians(), phi, &mut basis);
                let v: f64 = (0..4).map(|k| wts[k] as f64 * basis[k]).sum();
                assert!((v - deg.to_radians().cos()).abs() < 1e-6, "{deg}° {phi}: {v}");
            }
        }
    }

    /// The dither's thresholds average ½: a flat area keeps its mean.
    #[test]
    fn the_dither_averages_a_half() {
        let mean: f32 = (0..16).map(|k| dither(k % 4, k / 4)).sum::<f32>() / 16.0;
        assert!((mean - 0.5).abs() < 1e-6);
        for v in [0.3f32, 2.7, 100.49] {
            let q: f32 = (0..16).map(|k| (v + dither(k % 4, k / 4)).floor()).sum::<f32>() / 16.0;
            assert!((q - v).abs() <= 1.0 / 32.0, "{v}: {q}");
        }
    }
}
