//! Results for people: `report`, `board`, `bench`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use indicatif::{ProgressBar, ProgressStyle};
use vitrine::bench;
use vitrine::output::Input;
use vitrine::rti::RtiFile;
use vitrine::scene::Scene;

use crate::args::{self, LightingArgs};

/// `vitrine report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// The artwork: a .ptm or .rti file, or a folder in Relight's web format (or its info.json).
    artwork: PathBuf,
    /// Environment maps (.exr, .hdr); repeat --env, or give several.
    #[arg(long, num_args = 1..)]
    env: Vec<PathBuf>,
    /// Scenes; each with every preset and as saved, unless --preset.
    #[arg(long, num_args = 1..)]
    scene: Vec<PathBuf>,
    /// The one preset of each scene to report on.
    #[arg(long)]
    preset: Option<String>,
    /// The work of each scene the artwork is placed as, by its id (default: each scene's
    /// first).
    #[arg(long = "artwork", value_name = "ID", requires = "scene")]
    artwork_id: Option<String>,
    /// Pixels on the longer side of the evaluation grid over the artwork.
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u16).range(4..=1024))]
    pixels: u16,
    /// Timing repeats per setting (fewer where one run takes over 0.15 s).
    #[arg(long, default_value_t = 3, value_parser = args::repeats)]
    repeats: usize,
    /// The capture light's angular width for the merge (degrees; default the scene's or
    /// map's, else 3).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, value_parser = args::angle_deg)]
    capture_width: Option<f64>,
    /// Height of the maps scenes are rasterised at: the sweep's largest map (width twice).
    #[arg(long, value_name = "TEXELS", default_value_t = vitrine::relight::pipeline::DEFAULT_MAP_HEIGHT, value_parser = args::map_height)]
    map_height: usize,
    /// K of the K×K grids of environments the scenes' grid sweep measures, comma-separated
    /// (default 1,2,3,4,5, each against a 7×7 grid).
    #[arg(long, value_name = "K", value_delimiter = ',', value_parser = args::env_grid)]
    env_grid: Vec<usize>,
    /// Leave out the stiff cases.
    #[arg(long)]
    no_stiff: bool,
    /// Output folder.
    #[arg(short, long)]
    output: PathBuf,
}

/// `vitrine board`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("which").required(true).args(["presets", "all"])))]
pub struct BoardArgs {
    /// The scene file (*.scene.json).
    scene: PathBuf,
    /// The presets to compare, comma-separated, one panel each (`--presets "full,left only"`).
    #[arg(long, value_delimiter = ',')]
    presets: Vec<String>,
    /// Every preset of the scene.
    #[arg(long)]
    all: bool,
    /// The work to show, by its id among the scene's artworks (default: the first); or an
    /// RTI (.ptm, .rti, a Relight web folder) to relight instead of the one the scene names.
    #[arg(long, value_name = "ID|FILE")]
    artwork: Option<String>,
    /// A panel per work and preset, for these works by id, comma-separated (a row each,
    /// each relit from the RTI the scene names for it).
    #[arg(long, value_delimiter = ',', value_name = "IDS", conflicts_with = "artwork")]
    artworks: Vec<String>,
    /// A panel per work and preset for every work of the scene.
    #[arg(long, conflicts_with_all = ["artwork", "artworks"])]
    every_artwork: bool,
    /// The illuminance (lux) that shows as the capture's level on every panel; default the
    /// median of the panels' centres.
    #[arg(long, value_name = "LUX", conflicts_with = "own_exposure", allow_negative_numbers = true, value_parser = args::lux)]
    exposure_lux: Option<f64>,
    /// Expose each panel for its own centre instead (hides the brightness differences).
    #[arg(long)]
    own_exposure: bool,
    /// Panels per row (default: one row up to four panels).
    #[arg(long, value_parser = args::at_least_one)]
    columns: Option<usize>,
    #[command(flatten)]
    lighting: LightingArgs,
    /// Page size WxH in pixels at 300 dpi (default A3 landscape, 4961x3508).
    #[arg(long, value_parser = args::page)]
    page: Option<(usize, usize)>,
    /// The units the sheet shows: metric (lux, metres) or us (foot-candles, feet);
    /// BOARD.json stays SI.
    #[arg(long, default_value = "metric", value_parser = args::choice::<vitrine::units::Units>())]
    units: vitrine::units::Units,
    /// Output: BOARD.png or BOARD.pdf; the figures go to BOARD.json beside it.
    #[arg(short, long)]
    output: PathBuf,
}

/// `vitrine bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// The hot path to measure.
    #[arg(value_enum)]
    what: BenchKind,
    /// Print one JSON line (the default output is JSON too, pretty-printed).
    #[arg(long)]
    json: bool,
    /// Repeats; the median is reported.
    #[arg(long, default_value_t = 5, value_parser = args::repeats)]
    repeats: usize,
    /// `app` only: open this artwork (any RTI Vitrine reads) in the default scene and time
    /// its first frame and lighting frames (`first_frame_ms`, `lighting_frame_ms`,
    /// `preview_path`) instead of the drag benchmark.
    #[arg(long)]
    artwork: Option<PathBuf>,
}

/// What `vitrine bench` measures.
#[derive(Clone, Copy, clap::ValueEnum)]
enum BenchKind {
    /// Fit a synthetic capture.
    Fit,
    /// Relight the bundled artwork (display kernels, every build).
    Relight,
    /// Rasterise every preset of the bundled scenes at two sizes.
    Envmap,
    /// Sample 64, 256 and 1024 lights from a 1024×512 map, both methods.
    Sample,
    /// The per-light kernel: 256 median-cut lights on a 1024×1024 sRGB LRGB PTM to
    /// display bytes, every build (`ns_per_light_pixel`).
    PerLight,
    /// A board of every preset of each bundled scene (lighting, drawing, PNG encoding).
    Board,
    /// The app while dragging in a 20-fixture scene: the lighting thread's step and the
    /// GPU preview's frame (4-megapixel artwork).
    #[cfg(feature = "app")]
    App,
}

/// A progress bar on standard error with `template`.
pub fn bar(len: usize, template: &str) -> ProgressBar {
    ProgressBar::new(len as u64)
        .with_style(ProgressStyle::with_template(template).unwrap_or(ProgressStyle::default_bar()))
}

const STEPS: &str = "{msg:40} [{bar:30}] {pos}/{len} {elapsed}";

/// `vitrine report`.
pub fn report(a: &ReportArgs) -> Result<()> {
    use vitrine::report::{Source, SourceKind};
    if a.env.is_empty() && a.scene.is_empty() {
        bail!("report needs at least one --env MAP or --scene SCENE");
    }
    if a.preset.is_some() && a.scene.is_empty() {
        bail!("--preset applies to --scene");
    }
    if !a.env_grid.is_empty() && a.scene.is_empty() {
        bail!("--env-grid applies to --scene: a map is one point");
    }
    vitrine::output::check_folder_target(&a.output)?;
    crate::guard::map_height(a.map_height)?;
    let mut inputs = vitrine::output::rti_inputs(&a.artwork, "the artwork");
    inputs.extend(a.env.iter().map(|p| Input::new(p, "an environment map")));
    let file = RtiFile::load(&a.artwork)?;
    let mut sources = Vec::new();
    for path in &a.env {
        let map = vitrine::envmap::read_map(path)?;
        sources.push(Source {
            name: vitrine::report::map_source_name(path),
            kind: SourceKind::Map(map),
        });
    }
    for path in &a.scene {
        let scene = crate::scene::load_scene(path, None, a.artwork_id.as_deref())?;
        inputs.extend(vitrine::output::scene_inputs(&scene));
        sources.extend(vitrine::report::scene_sources(&scene, a.preset.as_deref())?);
    }
    // The files the report will write, so far as its environments' names tell them now;
    // the writer refuses any other input it meets.
    let planned: Vec<PathBuf> =
        vitrine::report::output::file_names(sources.iter().map(|s| s.name.as_str()))
            .into_iter()
            .map(|n| a.output.join(n))
            .collect();
    vitrine::output::refuse_overlap(
        &planned.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
        &inputs,
    )?;
    let opts = vitrine::report::ReportOptions {
        side: a.pixels as usize,
        repeats: a.repeats,
        capture_width_rad: a.capture_width.map(f64::to_radians),
        synthetic: true,
        stiff: !a.no_stiff,
        map_height: a.map_height,
        grids: if a.env_grid.is_empty() {
            vitrine::report::GRIDS.to_vec()
        } else {
            a.env_grid.clone()
        },
        gpu: gpu_timer(),
    };
    let capture_lights = vitrine::report::capture_lights(&file, &a.artwork);
    let bar = bar(1, STEPS);
    let name = a.artwork.file_name().map_or("artwork".into(), |n| n.to_string_lossy().into_owned());
    let report = vitrine::report::run(
        &name,
        &file.rti,
        file.sidecar.encoding,
        &capture_lights,
        &sources,
        &opts,
        &|done, total, what| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
            bar.set_message(what.to_string());
        },
    )?;
    bar.finish_and_clear();
    let written = vitrine::report::output::write_guarded(&report, &a.output, inputs)?;
    let failed: Vec<&str> =
        report.stiff.iter().filter(|c| !c.holds()).map(|c| c.name.as_str()).collect();
    eprintln!(
        "wrote {} to {} in {:.1} s ({}); live preview: {}; stills: {}",
        vitrine::units::plural(written.len(), "file", "files"),
        a.output.display(),
        report.total_s,
        vitrine::units::plural(report.environments.len(), "environment", "environments"),
        report.live.setting.as_deref().unwrap_or("none"),
        report.recommendation.setting.as_deref().unwrap_or("none")
    );
    if !failed.is_empty() {
        bail!("stiff cases over their bound: {}", failed.join(", "));
    }
    Ok(())
}

/// The report's GPU frame timer where a hardware adapter exists (a software one's frames
/// say nothing of a GPU's); `None` without one or without the `gpu` feature.
fn gpu_timer() -> Option<std::sync::Arc<dyn vitrine::report::GpuFrameTimer>> {
    #[cfg(feature = "gpu")]
    {
        let ctx = vitrine::gpu::GpuContext::new().ok().filter(|c| !c.software)?;
        Some(std::sync::Arc::new(GpuTimer { ctx, timers: Default::default() }))
    }
    #[cfg(not(feature = "gpu"))]
    None
}

/// [`gpu_timer`]'s timer: one `gpu::PreviewFrameTimer` per encoding met, drawing the whole
/// artwork at its own size (at most 4096 pixels a side).
#[cfg(feature = "gpu")]
struct GpuTimer {
    ctx: vitrine::gpu::GpuContext,
    timers: std::sync::Mutex<Vec<(vitrine::rti::Encoding, vitrine::gpu::PreviewFrameTimer)>>,
}

#[cfg(feature = "gpu")]
impl std::fmt::Debug for GpuTimer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GpuTimer({})", self.ctx.adapter)
    }
}

#[cfg(feature = "gpu")]
impl vitrine::report::GpuFrameTimer for GpuTimer {
    fn adapter(&self) -> String {
        self.ctx.adapter.clone()
    }

    fn per_light_ms(
        &self,
        rti: &vitrine::rti::Rti,
        encoding: vitrine::rti::Encoding,
        lights: &[(glam::DVec3, glam::DVec3)],
    ) -> Option<f64> {
        const REPEATS: usize = 5;
        let mut timers = self.timers.lock().ok()?;
        if !timers.iter().any(|(e, _)| *e == encoding) {
            let side = |n: usize| n.clamp(1, 4096) as u32;
            let size = [side(rti.width()), side(rti.height())];
            let t = vitrine::gpu::PreviewFrameTimer::new(self.ctx.clone(), rti, encoding, size)?;
            timers.push((encoding, t));
        }
        let (_, t) = timers.iter().find(|(e, _)| *e == encoding)?;
        t.per_light_ms(1, &[lights.to_vec()], REPEATS)
    }
}

/// `vitrine board`.
pub fn board(a: &BoardArgs) -> Result<()> {
    use vitrine::board::{self, BoardExposure, BoardOptions};
    if board::Format::of(&a.output).is_none() {
        bail!("{}: write the board as .png or .pdf", a.output.display());
    }
    let exposure = match (a.exposure_lux, a.own_exposure) {
        (Some(l), _) => BoardExposure::Common(Some(l)),
        (None, true) => BoardExposure::PerPanel,
        (None, false) => BoardExposure::Common(None),
    };
    let sidecar = board::sidecar_path(&a.output);
    let schedule_sheet = board::schedule_sheet_path(&a.output);
    let written_paths = [a.output.as_path(), sidecar.as_path(), schedule_sheet.as_path()];
    crate::guard::outputs(&written_paths, &[Input::new(&a.scene, "the scene")])?;
    let page = a.page.unwrap_or(board::A3_300DPI);
    vitrine::limits::check(
        format!("--page {}x{}", page.0, page.1),
        vitrine::limits::board_bytes(page.0, page.1),
        "give a smaller --page",
    )?;
    crate::guard::grid(a.lighting.map_height, a.lighting.env_grid)?;
    let mut scene = Scene::load(&a.scene)?;
    // An id of the scene's works selects it; anything else is a file.
    let mut art_file = None;
    if let Some(given) = &a.artwork {
        if scene.artworks.iter().any(|w| &w.id == given) {
            scene = scene.with_artwork(given)?;
        } else if scene.artworks.len() > 1 && !Path::new(given).exists() {
            scene.with_artwork(given)?;
        } else {
            art_file = Some(PathBuf::from(given));
        }
    }
    let presets = board::resolve_presets(&scene, &a.presets, a.all)?;
    // The works shown, by index, with the capture each is relit from.
    let mut shown: Vec<(usize, PathBuf)> = Vec::new();
    let ids: Vec<String> = if a.every_artwork {
        scene.artworks.iter().map(|w| w.id.clone()).collect()
    } else {
        a.artworks.clone()
    };
    for id in &ids {
        let i = scene.with_artwork(id)?.selected;
        if shown.iter().any(|(j, _)| *j == i) {
            bail!("--artworks: '{id}' is named twice: name each work once");
        }
        let Some(rti) = &scene.artworks[i].rti else {
            bail!(
                "{}: {}.rti: the work '{id}' names no RTI: give it one, or leave it off the board (--artworks)",
                a.scene.display(),
                scene.document.artwork_path(i)
            );
        };
        shown.push((i, rti.clone()));
    }
    if shown.is_empty() {
        shown.push(match (&art_file, &scene.artwork.rti) {
            (Some(p), _) => (scene.selected, p.clone()),
            (None, Some(p)) => (scene.selected, p.clone()),
            (None, None) => bail!(
                "{}: the scene names no RTI for its work ({}.rti): give --artwork FILE",
                a.scene.display(),
                scene.document.artwork_path(scene.selected)
            ),
        });
    }
    let mut inputs = vitrine::output::scene_inputs(&scene);
    for (_, p) in &shown {
        inputs.extend(vitrine::output::rti_inputs(p, "the artwork"));
    }
    crate::guard::outputs(&written_paths, &inputs)?;
    let files = shown.iter().map(|(_, p)| RtiFile::load(p)).collect::<Result<Vec<_>, _>>()?;
    let names: Vec<String> = shown
        .iter()
        .map(|(_, p)| p.file_name().map_or("artwork".into(), |n| n.to_string_lossy().into_owned()))
        .collect();
    let works: Vec<board::WorkToShow> = shown
        .iter()
        .zip(&files)
        .zip(&names)
        .map(|(((index, _), art), name)| board::WorkToShow { index: *index, art, name })
        .collect();
    let opts = BoardOptions {
        presets,
        exposure,
        columns: a.columns,
        lighting: a.lighting.overrides(),
        page,
        units: a.units,
        ..BoardOptions::default()
    };
    let bar = bar(1, STEPS);
    let built = board::build_works(&scene, &works, &opts, &|done, total, what| {
        bar.set_length(total as u64 + 1);
        bar.set_position(done as u64);
        bar.set_message(what.to_string());
    })?;
    bar.set_message("drawing and writing");
    let written = board::write(&built, &a.output)?;
    bar.finish_and_clear();
    eprintln!(
        "wrote {} ({}x{} px, {} panels) and {} in {:.1} s (lighting {:.1} s, drawing and writing {:.1} s)",
        written.board.display(),
        written.size_px.0,
        written.size_px.1,
        built.panels.len(),
        written.sidecar.display(),
        built.build_s + written.draw_s,
        built.build_s,
        written.draw_s
    );
    if let Some(p) = &written.schedule_sheet {
        eprintln!("wrote the luminaire schedule on a sheet of its own: {}", p.display());
    }
    let u = a.units;
    let (lx, xh) = (u.lux_unit(), u.exposure_unit());
    let labels: Vec<String> = built.panels.iter().map(|p| built.panel_label(p)).collect();
    let width = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0).max(16);
    for (p, label) in built.panels.iter().zip(&labels) {
        eprintln!(
            "  {label:<width$} centre {:>7.1} {lx}  min {:>7.1} {lx}  max {:>7.1} {lx}  Emin/Eavg {:.2}  {:>9} {xh} a year  {}",
            u.illuminance(p.lux.center_lux),
            u.illuminance(p.lux.min_lux),
            u.illuminance(p.lux.max_lux),
            p.lux.uniformity_min_mean,
            vitrine::scene::lux::thousands(u.illuminance(p.lux.annual_lux_hours)),
            p.lux.verdict().words()
        );
    }
    Ok(())
}

/// `vitrine bench`.
pub fn bench(a: &BenchArgs) -> Result<()> {
    let repeats = a.repeats;
    #[cfg(feature = "app")]
    let is_app = matches!(a.what, BenchKind::App);
    #[cfg(not(feature = "app"))]
    let is_app = false;
    if a.artwork.is_some() && !is_app {
        bail!("--artwork applies to `vitrine bench app`");
    }
    let results: Vec<serde_json::Value> = match a.what {
        BenchKind::Fit => vec![serde_json::to_value(bench::bench_fit(repeats))?],
        BenchKind::Relight => vec![serde_json::to_value(bench::bench_relight(repeats))?],
        BenchKind::PerLight => vec![serde_json::to_value(bench::bench_per_light(repeats))?],
        BenchKind::Envmap => bench::bench_envmap(repeats)?
            .into_iter()
            .map(serde_json::to_value)
            .collect::<Result<_, _>>()?,
        BenchKind::Board => bench::bench_board(repeats)
            .map_err(anyhow::Error::msg)?
            .into_iter()
            .map(serde_json::to_value)
            .collect::<Result<_, _>>()?,
        BenchKind::Sample => bench::bench_sample(repeats)
            .into_iter()
            .map(serde_json::to_value)
            .collect::<Result<_, _>>()?,
        #[cfg(feature = "app")]
        BenchKind::App => match &a.artwork {
            Some(path) => vec![serde_json::to_value(
                bench::bench_app_artwork(path, repeats).map_err(anyhow::Error::msg)?,
            )?],
            None => {
                vec![serde_json::to_value(bench::bench_app(repeats).map_err(anyhow::Error::msg)?)?]
            }
        },
    };
    for result in results {
        if a.json {
            println!("{}", serde_json::to_string(&result)?);
        } else {
            println!("{}", serde_json::to_string_pretty(&result)?);
        }
    }
    Ok(())
}
