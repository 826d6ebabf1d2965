//! What a scene let the pipeline leave out, and what that saved: texels outside the
//! artwork's front hemisphere, fixtures that are off or behind it, beams that reach none
//! of the grid's nodes, the bounce where no surface reflects, the grid a uniform scene
//! does not need, and the parts of the maps an edit does not change ([`Skipped`]).

use super::{Row, Skipped};
use crate::envmap::{rasterise, rasterise_nodes, RasterCache, RasterOptions};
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
    // The grid the scene needs, rasterised as the lighting pipeline does: from nothing,
    // then with every part kept (what dimming or switching a fixture leaves to do), then
    // with one fixture moved each time (a drag step).
    let k = pipeline::default_grid(scene);
    let nodes = pipeline::grid_nodes(scene, k, &opts);
    let (grid_raster_ms, maps) =
        timed(repeats, || rasterise_nodes(scene, &nodes, &mut RasterCache::default()));
    let mut cache = RasterCache::default();
    rasterise_nodes(scene, &nodes, &mut cache);
    let (grid_raster_kept_ms, _) = timed(repeats, || rasterise_nodes(scene, &nodes, &mut cache));
    let movable = scene
        .fixtures
        .iter()
        .position(|f| f.on && matches!(f.light, crate::scene::model::Light::Track { .. }));
    let grid_raster_moved_ms = movable.map(|i| {
        let mut moved = scene.clone();
        let mut step = 0.0;
        timed(repeats, || {
            step += 0.01;
            if let crate::scene::model::Light::Track { position, .. } = &mut moved.fixtures[i].light
            {
                position.x += step;
            }
            rasterise_nodes(&moved, &nodes, &mut cache)
        })
        .0
    });
    // Beams that reach none of the nodes: left out of every map (their light on the room
    // still feeds the bounce).
    let per_node: Vec<Vec<&str>> =
        maps.iter().map(|(_, st)| st.skipped.iter().map(|s| s.id.as_str()).collect()).collect();
    let beams_missing_nodes = stats
        .skipped
        .iter()
        .filter(|s| s.reason != "off" && s.reason != "dimmed to 0")
        .filter(|s| per_node.iter().all(|ids| ids.contains(&s.id.as_str())))
        .map(|s| s.id.clone())
        .collect();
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
        beams_missing_nodes,
        grid_needed: k,
        grid_raster_ms,
        grid_raster_kept_ms,
        grid_raster_moved_ms,
        grid3_prep_ms: grid_prep(3),
        grid1_prep_ms: grid_prep(1),
    }
}
