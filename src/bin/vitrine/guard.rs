//! Checks every command makes before its work: its outputs against its inputs
//! ([`vitrine::output`]) and what its sizes would cost in memory ([`vitrine::limits`]).

use std::path::Path;

use anyhow::Result;
use vitrine::limits;
use vitrine::output::{self, Input};

/// Refuse outputs that cannot be files (a folder there, no folder to put them in) or that
/// are one of `inputs`, before any work and before anything is written.
pub fn outputs(outputs: &[&Path], inputs: &[Input]) -> Result<()> {
    output::check_file_targets(outputs)?;
    output::refuse_overlap(outputs, inputs)?;
    Ok(())
}

/// Refuse a map height whose rasterising would take more than the memory budget.
pub fn map_height(height: usize) -> Result<()> {
    limits::check(
        format!("--map-height {height}"),
        limits::raster_bytes(height),
        "give a smaller --map-height",
    )?;
    Ok(())
}

/// Refuse a grid of maps (`--env-grid`, or the pipeline's largest default of 3 where not
/// given) at `height` that would take more than the memory budget.
pub fn grid(height: usize, grid: Option<usize>) -> Result<()> {
    let k = grid.unwrap_or(3);
    let threads = rayon::current_num_threads();
    let needs = limits::grid_bytes(height, k, threads);
    let what = match grid {
        Some(k) => format!("--env-grid {k} with --map-height {height}"),
        None => format!("--map-height {height} (with a 3x3 grid of maps near fixtures)"),
    };
    limits::check(what, needs, "give a smaller --map-height or --env-grid")?;
    Ok(())
}
