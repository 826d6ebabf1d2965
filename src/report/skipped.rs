//! What a scene let the pipeline leave out, and what that saved: texels outside the
//! artwork's front hemisphere, fixtures that are off or behind it, the bounce where no
//! surface reflects, and the grid a uniform scene does not need ([`Skipped`]).

use super::{Row, Skipped};
use crate::envmap::{rasterise, RasterOptions};
use crate::relight::pipeline;
use crate::scene::Scene;
use crate::stats::timed;

/// What a scene let the pipeline leave out, timed.
pub(super) fn skipped(scene: &Scene, rows: &[Row], repeats: usize, height: usize) -> Skipped {
    let opts = RasterOptions { height, ..RasterOptions::default() };
    let (raster_ms, (map, stats)) = timed(repeats, || rasterise(scene, &opts));
    let whole = RasterOptions { whole_sphere: true, ..opts.clone() };
    let (raster_whole_sphere_ms, _) = timed(repeats, || rasterise(scene, &whole));
    let nb = RasterOptions { bounce: false, ..opts.clone() };
    let (raster_no_bounce_ms, _) = timed(repeats, || rasterise(scene, &nb));
    let grid_prep = |k: usize| {
        rows.iter()
            .find(|r| r.curve.starts_with("grid") && r.grid == k)
            .map_or(f64::NAN, |r| r.prep_ms)
    };
    Skipped {
        texels_total: map.width() * map.height(),
        texels_visited: stats.texels_visited,
        raster_ms,
        raster_whole_sphere_ms,
        fixtures_skipped: stats
            .skipped
            .iter()
            .map(|s| format!("{} ({})", s.id, s.reason))
            .collect(),
        bounce_patches: stats.bounce_patches,
        raster_no_bounce_ms,
        grid_needed: pipeline::default_grid(scene),
        grid3_prep_ms: grid_prep(3),
        grid1_prep_ms: grid_prep(1),
    }
}
