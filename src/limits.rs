//! Bounds on the work one command may ask for, checked before anything is allocated, so
//! that the largest values the command line and the app accept run on a 24 GiB machine.
//! The ranges of the lighting settings are [`crate::relight::pipeline`]'s
//! ([`MAP_HEIGHTS`](crate::relight::pipeline::MAP_HEIGHTS) and the rest); this module adds
//! what their products may cost, and the ranges of the numbers the command line takes.
//!
//! Bytes per element are measured (peak resident memory of the command at two sizes, the
//! difference divided by the elements added) and rounded up.

use std::ops::RangeInclusive;

/// The most memory one run may plan to use: a third of a 24 GiB machine, leaving the rest
/// to the system, the app and a second run.
pub const MEMORY_BUDGET_BYTES: u64 = 8_000_000_000;
/// Timing repeats (`report --repeats`, `bench --repeats`): each repeat is a full run.
pub const REPEATS: RangeInclusive<usize> = 1..=1000;
/// Coordinates of points given in world metres (`--at`, `--artwork-at`): the bound a scene's
/// own coordinates have ([`crate::scene::model::MAX_COORD_M`], 1 000 km), so a
/// point the command line takes is one a scene could hold.
pub const MAX_COORDINATE_M: f64 = crate::scene::model::MAX_COORD_M;
/// Exposure relative to the automatic one, stops (`--exposure-ev`): ±32 is a factor of
/// 4·10⁹ either way, beyond which a display image is black or white.
pub const EXPOSURE_EV: RangeInclusive<f64> = -32.0..=32.0;
/// Illuminances given on the command line, lux or the environment's units (`--exposure-lux`,
/// `--capture-lux`): nine decades either side of 1, so that their ratio (the exposure) and
/// its products stay finite in `f32`.
pub const ILLUMINANCE_LUX: RangeInclusive<f64> = 1e-9..=1e9;

/// One lux grid point: its position, and per fixture and in total an `f64` and the JSON
/// or text that prints it (measured 200 bytes a point with four fixtures).
pub const LUX_POINT_BYTES: u64 = 24;
/// Per grid point and fixture (and once more for the total).
pub const LUX_POINT_FIXTURE_BYTES: u64 = 48;
/// A lat-long map's texel held (RGB `f32`).
pub const MAP_TEXEL_BYTES: u64 = 12;
/// A texel while a map is rasterised (the map, the bounce, the EXR being encoded;
/// measured 60).
pub const RASTER_TEXEL_BYTES: u64 = 64;
/// A pixel of a synthetic capture, apart from its photographs: heights, normals, albedo
/// and the ground-truth images (measured 50).
pub const SYNTH_PIXEL_BYTES: u64 = 64;
/// A pixel of each photograph of a synthetic capture (RGB8, and its PNG; measured 3).
pub const SYNTH_PIXEL_LIGHT_BYTES: u64 = 4;
/// A pixel of a board's sheet (RGB8, the drawing and the encoded file; measured 3 to 6).
pub const BOARD_PIXEL_BYTES: u64 = 8;
/// A pixel of a relit image (the linear image, the display image and the encoded file).
pub const RELIT_PIXEL_BYTES: u64 = 64;

/// A run that would need more memory than [`MEMORY_BUDGET_BYTES`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{what}: needs {} GB, more than the {} GB one run may take; {fix}",
    gb(*needs),
    gb(MEMORY_BUDGET_BYTES)
)]
pub struct TooBig {
    /// The flag or file whose value asks for it: "--grid 16384x16384".
    pub what: String,
    /// Bytes it would need.
    pub needs: u64,
    /// What to give instead: "give at most 4096x4096".
    pub fix: String,
}

/// Bytes as gigabytes with one decimal (10⁹ bytes).
pub fn gb(bytes: u64) -> String {
    format!("{:.1}", bytes as f64 / 1e9)
}

/// `Err` where `needs` is over the budget.
pub fn check(what: impl Into<String>, needs: u64, fix: impl Into<String>) -> Result<(), TooBig> {
    if needs > MEMORY_BUDGET_BYTES {
        Err(TooBig { what: what.into(), needs, fix: fix.into() })
    } else {
        Ok(())
    }
}

fn mul(v: &[u64]) -> u64 {
    v.iter().fold(1u64, |a, b| a.saturating_mul(*b))
}

/// The largest side `s` with `s · s · per_item ≤` the budget.
pub fn max_square_side(per_item: u64) -> u64 {
    ((MEMORY_BUDGET_BYTES / per_item.max(1)) as f64).sqrt().floor() as u64
}

/// `vitrine lux`'s grid of `cols × rows` points over `fixtures` fixtures.
pub fn lux_grid_bytes(cols: usize, rows: usize, fixtures: usize) -> u64 {
    mul(&[cols as u64, rows as u64, lux_point_bytes(fixtures)])
}

/// Bytes one lux grid point takes with `fixtures` fixtures.
pub fn lux_point_bytes(fixtures: usize) -> u64 {
    LUX_POINT_BYTES
        .saturating_add(mul(&[(fixtures as u64).saturating_add(1), LUX_POINT_FIXTURE_BYTES]))
}

/// Rasterising one map of `height` texels (width twice it).
pub fn raster_bytes(height: usize) -> u64 {
    mul(&[2, height as u64, height as u64, MAP_TEXEL_BYTES + RASTER_TEXEL_BYTES])
}

/// Lighting from a scene on a `grid × grid` of maps of `height`: every map held, and
/// `threads` being rasterised at once.
pub fn grid_bytes(height: usize, grid: usize, threads: usize) -> u64 {
    let texels = mul(&[2, height as u64, height as u64]);
    let held = mul(&[texels, grid as u64, grid as u64, MAP_TEXEL_BYTES]);
    let busy = mul(&[
        texels,
        threads.max(1).min(grid.saturating_mul(grid).max(1)) as u64,
        RASTER_TEXEL_BYTES,
    ]);
    held.saturating_add(busy)
}

/// A synthetic capture of `width × height` pixels under `lights` lights.
pub fn synth_bytes(width: usize, height: usize, lights: usize) -> u64 {
    let per_pixel =
        SYNTH_PIXEL_BYTES.saturating_add(mul(&[lights as u64, SYNTH_PIXEL_LIGHT_BYTES]));
    mul(&[width as u64, height as u64, per_pixel])
}

/// A board's sheet of `width × height` pixels.
pub fn board_bytes(width: usize, height: usize) -> u64 {
    mul(&[width as u64, height as u64, BOARD_PIXEL_BYTES])
}

/// A relit image of `width × height` pixels.
pub fn relit_bytes(width: usize, height: usize) -> u64 {
    mul(&[width as u64, height as u64, RELIT_PIXEL_BYTES])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::relight::pipeline;

    #[test]
    fn the_largest_settings_fit_or_are_refused_with_the_bytes() {
        // The largest single map is within the budget; the largest grid of them is not.
        assert!(check("m", raster_bytes(*pipeline::MAP_HEIGHTS.end()), "").is_ok());
        let e = check("--env-grid 9", grid_bytes(2048, 9, 2), "give less").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--env-grid 9: needs 9.2 GB, more than the 8.0 GB one run may take; give less"
        );
        assert!(check("g", lux_grid_bytes(16384, 16384, 3), "").is_err());
        assert!(check("g", lux_grid_bytes(usize::MAX, usize::MAX, usize::MAX), "").is_err());
        assert!(check("g", grid_bytes(usize::MAX, usize::MAX, 0), "").is_err());
        assert!(check("g", grid_bytes(8, 0, 0), "").is_ok());
        assert!(check("s", synth_bytes(256, 256, 48), "").is_ok());
        assert!(check("s", synth_bytes(16384, 16384, 48), "").is_err());
        assert!(check("b", board_bytes(20_000, 20_000), "").is_ok());
        let side = max_square_side(lux_point_bytes(3));
        assert!(check("g", lux_grid_bytes(side as usize, side as usize, 3), "").is_ok());
        assert!(check("g", lux_grid_bytes(side as usize + 1, side as usize + 1, 3), "").is_err());
    }
}
