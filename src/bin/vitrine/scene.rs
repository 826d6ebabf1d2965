//! Scenes and maps: `lux`, `import`, `preset`, `schema`, `envmap`, `sample`, `sh`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use glam::DVec3;
use vitrine::envmap::raster::{rasterise, RasterOptions};
use vitrine::envmap::LatLong;
use vitrine::output::Input;
use vitrine::scene::model::PresetChange;
use vitrine::scene::Scene;
use vitrine::units::plural;

use crate::args::{self, MapArgs};

/// `vitrine lux`.
#[derive(clap::Args)]
pub struct LuxArgs {
    /// The scene file (*.scene.json).
    scene: PathBuf,
    /// The preset to light (default: the scene as saved).
    #[arg(long)]
    preset: Option<String>,
    /// The one work to report on, by its id (default: every work of the scene).
    #[arg(long, value_name = "ID")]
    artwork: Option<String>,
    /// Columns x rows of the calculation grid over the artwork.
    #[arg(long, default_value = "5x3", value_parser = args::size)]
    grid: (usize, usize),
    /// Report on this calculation surface alone (its name in calculation_surfaces).
    #[arg(long, value_name = "NAME")]
    surface: Option<String>,
    /// With --surface: draw its illuminance as false colour with isolux lines to this PNG.
    #[arg(long, value_name = "PNG", requires = "surface")]
    plot: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// The units of the text: metric (lux, metres) or us (foot-candles, feet); --json
    /// stays SI.
    #[arg(long, default_value = "metric", value_parser = args::choice::<vitrine::units::Units>())]
    units: vitrine::units::Units,
}

/// `vitrine import`.
#[derive(clap::Args)]
pub struct ImportArgs {
    /// The glTF room (.gltf or .glb).
    room: PathBuf,
    /// The scene file to write.
    #[arg(short, long)]
    output: PathBuf,
    /// Where to place the artwork (world metres X,Y,Z) if the file has no artwork node.
    #[arg(long, allow_hyphen_values = true, value_parser = args::point, default_value = "0,0,0")]
    artwork_at: DVec3,
    /// Its normal (into the room), if the file has no artwork node.
    #[arg(long, allow_hyphen_values = true, value_parser = args::direction, default_value = "0,1,0")]
    artwork_normal: DVec3,
}

/// `vitrine preset`.
#[derive(clap::Args)]
pub struct PresetArgs {
    /// The scene file to update.
    scene: PathBuf,
    /// The preset's name (created if missing).
    name: String,
    /// Overrides: ID=on, ID=off, ID=DIMMING (0..1) or ID=PERCENT% (0..100 %). Repeatable.
    #[arg(long = "set", value_name = "ID=on|off|DIMMING|PERCENT%", value_parser = preset_change)]
    set: Vec<(String, PresetChange)>,
}

/// `vitrine envmap`.
#[derive(clap::Args)]
pub struct EnvmapArgs {
    /// The scene file (*.scene.json).
    scene: PathBuf,
    /// Where to look from (world metres X,Y,Z); the artwork's centre by default.
    #[arg(long, allow_hyphen_values = true, value_parser = args::point)]
    at: Option<DVec3>,
    #[command(flatten)]
    map: MapArgs,
    /// Output map: .exr (32-bit float) or .hdr (Radiance RGBE).
    #[arg(short, long)]
    output: PathBuf,
}

/// `vitrine sample`.
#[derive(clap::Args)]
pub struct SampleArgs {
    /// A map (.exr, .hdr) or a scene (.json), rasterised as `vitrine envmap` does.
    input: PathBuf,
    /// Lights to sample.
    #[arg(long, default_value_t = vitrine::relight::pipeline::DEFAULT_LIGHT_COUNT, value_parser = args::light_count)]
    count: usize,
    /// How lights are sampled.
    #[arg(long, default_value = "median-cut", value_parser = args::choice::<vitrine::sampling::Method>())]
    sampler: vitrine::sampling::Method,
    /// Merge lights closer than this (degrees); default the capture light's angular
    /// width where the scene or map states it, else no merge.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, value_parser = args::angle_deg)]
    min_angle: Option<f64>,
    /// Normal of the plane for the illuminance figures; default the artwork's (−Z for a
    /// bare map).
    #[arg(long, allow_hyphen_values = true, value_parser = args::direction)]
    normal: Option<DVec3>,
    #[command(flatten)]
    map: MapArgs,
    /// Output lights (.json).
    #[arg(short, long)]
    output: PathBuf,
    /// Also draw the map with the lights as dots (.png).
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// `vitrine sh`.
#[derive(clap::Args)]
pub struct ShArgs {
    /// A map (.exr, .hdr) or a scene (.json).
    input: PathBuf,
    /// Number of bands: 3 (9 coefficients), 4 or 5.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=5))]
    order: u8,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    map: MapArgs,
}

/// `ID=on`, `ID=off`, `ID=DIMMING` or `ID=PERCENT%` of `vitrine preset --set`.
fn preset_change(s: &str) -> Result<(String, PresetChange), String> {
    let (id, value) =
        s.split_once('=').ok_or_else(|| format!("'{s}': expected ID=on, ID=off or ID=DIMMING"))?;
    let level = |v: &str| {
        let (number, scale) = match v.trim().strip_suffix('%') {
            Some(p) => (p.trim(), 0.01),
            None => (v.trim(), 1.0),
        };
        number.parse::<f64>().ok().map(|d| d * scale).filter(|d| d.is_finite())
    };
    let change = match value {
        "on" => PresetChange::On,
        "off" => PresetChange::Off,
        v => PresetChange::Dimming(level(v).ok_or_else(|| {
            format!("'{s}': '{v}' is not on, off or a dimming level 0..1 (or 0..100 %)")
        })?),
    };
    Ok((id.to_string(), change))
}

/// Print a report as pretty JSON or as its text form.
pub fn print_report(
    report: &(impl serde::Serialize + std::fmt::Display),
    json: bool,
) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        println!("{report}");
    }
    Ok(())
}

/// A scene with work `artwork` selected (the first where `None`) and `preset` applied.
pub fn load_scene(path: &Path, preset: Option<&str>, artwork: Option<&str>) -> Result<Scene> {
    let mut loaded = Scene::load(path)?;
    if let Some(id) = artwork {
        loaded = loaded.with_artwork(id)?;
    }
    Ok(match preset {
        Some(p) => loaded.with_preset(p)?,
        None => loaded,
    })
}

/// A map file, or a scene (`.json`) to rasterise.
enum Environment {
    Map(LatLong),
    Scene(Box<Scene>),
}

/// Open a map (`.exr`, `.hdr`) or a scene (`.json`), with the files it is made from (for
/// the outputs to be checked against) and the map height checked against memory.
fn open_environment(input: &Path, m: &MapArgs) -> Result<(Environment, Vec<Input>)> {
    if input.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
        let scene = load_scene(input, m.preset.as_deref(), m.artwork.as_deref())?;
        crate::guard::map_height(m.map_height)?;
        let inputs = vitrine::output::scene_inputs(&scene);
        Ok((Environment::Scene(Box::new(scene)), inputs))
    } else {
        if m.preset.is_some() {
            bail!("{}: --preset applies to scenes, not to maps", input.display());
        }
        if m.artwork.is_some() {
            bail!("{}: --artwork applies to scenes, not to maps", input.display());
        }
        let map = vitrine::envmap::read_map(input)?;
        Ok((Environment::Map(map), vec![Input::new(input, "the input map")]))
    }
}

/// The map of an [`Environment`]: read, or rasterised as `vitrine envmap` does.
fn environment_map(env: Environment, m: &MapArgs) -> LatLong {
    match env {
        Environment::Map(map) => map,
        Environment::Scene(scene) => rasterise(&scene, &raster(m, None)).0,
    }
}

fn raster(m: &MapArgs, at: Option<DVec3>) -> RasterOptions {
    RasterOptions { height: m.map_height, at, bounce: !m.no_bounce, ..RasterOptions::default() }
}

/// `vitrine lux`.
pub fn lux(a: &LuxArgs) -> Result<()> {
    let scene = load_scene(&a.scene, a.preset.as_deref(), a.artwork.as_deref())?;
    if let Some(name) = &a.surface {
        return surface(a, &scene, name);
    }
    let (cols, rows) = a.grid;
    let per_point = vitrine::limits::lux_point_bytes(scene.fixtures.len());
    let side = vitrine::limits::max_square_side(per_point);
    vitrine::limits::check(
        format!("--grid {cols}x{rows}"),
        vitrine::limits::lux_grid_bytes(cols, rows, scene.fixtures.len()),
        format!(
            "give at most {side}x{side} points for this scene's {}",
            plural(scene.fixtures.len(), "fixture", "fixtures")
        ),
    )?;
    let lux = vitrine::scene::lux::scene_lux_with(
        &scene,
        a.preset.as_deref(),
        cols,
        rows,
        a.artwork.is_none(),
        &mut vitrine::envmap::shares::RasterCache::default(),
    );
    print_lux(&lux, a)
}

/// A lux report as `vitrine lux` prints it: SI JSON, or text in the units asked.
fn print_lux<T>(report: &T, a: &LuxArgs) -> Result<()>
where
    T: serde::Serialize,
    for<'r> vitrine::scene::lux::InUnits<'r, T>: std::fmt::Display,
{
    if a.json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        println!("{}", vitrine::scene::lux::InUnits(report, a.units));
    }
    Ok(())
}

/// `vitrine lux --surface NAME [--plot PNG]`.
fn surface(a: &LuxArgs, scene: &Scene, name: &str) -> Result<()> {
    let Some(s) = scene.surfaces.iter().find(|s| s.name == name) else {
        let names: Vec<&str> = scene.surfaces.iter().map(|s| s.name.as_str()).collect();
        bail!(
            "{}: --surface {name}: no such calculation surface ({})",
            a.scene.display(),
            if names.is_empty() {
                "the scene has none: add calculation_surfaces to it".to_string()
            } else {
                format!("the scene has: {}", names.join(", "))
            }
        );
    };
    if let Some(out) = &a.plot {
        let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if ext.as_deref() != Some("png") {
            bail!("{}: --plot writes a PNG: give a name ending in .png", out.display());
        }
        crate::guard::outputs(&[out], &vitrine::output::scene_inputs(scene))?;
    }
    let lux = vitrine::scene::lux::surface_lux(
        scene,
        s,
        &mut vitrine::envmap::shares::RasterCache::default(),
    );
    if let Some(out) = &a.plot {
        let title = format!(
            "{}{} — surface '{}'",
            scene.name,
            a.preset.as_ref().map_or(String::new(), |p| format!(", preset {p}")),
            lux.name
        );
        vitrine::board::isolux::write_plot(&lux, &title, a.units, out)?;
        eprintln!("wrote {}", out.display());
    }
    print_lux(&lux, a)
}

/// `vitrine import`.
pub fn import(a: &ImportArgs) -> Result<()> {
    let placement = vitrine::scene::gltf_import::ArtworkPlacement {
        center: a.artwork_at,
        normal: a.artwork_normal,
    };
    crate::guard::outputs(&[&a.output], &vitrine::output::gltf_inputs(&a.room))?;
    let imported = vitrine::scene::gltf_import::import(&a.room, placement)?;
    for note in &imported.notes {
        eprintln!("note: {note}");
    }
    if imported.artwork_placed {
        eprintln!("note: place the artwork with --artwork-at X,Y,Z --artwork-normal X,Y,Z");
    }
    // Checked as the file it will be (paths in it resolve beside the output), told as what
    // it is: the glTF's content.
    if let Err(e) = Scene::from_document(&a.output, imported.document.clone()) {
        let out = format!("{}: ", a.output.display());
        let msg = e.to_string();
        bail!(
            "{}: the scene imported from it is not valid: {}; nothing written to {}",
            a.room.display(),
            msg.strip_prefix(&out).unwrap_or(&msg),
            a.output.display()
        );
    }
    Scene::save_document(&imported.document, &a.output)?;
    eprintln!(
        "wrote {} ({})",
        a.output.display(),
        plural(imported.document.fixtures.len(), "fixture", "fixtures")
    );
    Ok(())
}

/// `vitrine preset`.
///
/// Read, edit, validate and write under one lock of the scene's folder, so that two runs at
/// once both land (the validation refuses an empty name, and nothing is written).
pub fn preset(a: &PresetArgs) -> Result<()> {
    Scene::update_document(&a.scene, |doc| {
        vitrine::scene::model::set_preset(doc, &a.name, &a.set);
        Ok(())
    })?;
    eprintln!("saved preset '{}' in {}", a.name, a.scene.display());
    Ok(())
}

/// `vitrine schema`.
pub fn schema(output: Option<&Path>) -> Result<()> {
    let schema = vitrine::scene::document::schema_json();
    match output {
        Some(path) => vitrine::fsutil::write_atomic(path, schema.as_bytes())?,
        None => print!("{schema}"),
    }
    Ok(())
}

/// `vitrine envmap`.
pub fn envmap(a: &EnvmapArgs) -> Result<()> {
    if vitrine::envmap::io::MapFormat::of(&a.output).is_none() {
        bail!(
            "{}: write the map as .exr (32-bit float) or .hdr (Radiance RGBE)",
            a.output.display()
        );
    }
    let scene = load_scene(&a.scene, a.map.preset.as_deref(), a.map.artwork.as_deref())?;
    crate::guard::outputs(&[&a.output], &vitrine::output::scene_inputs(&scene))?;
    crate::guard::map_height(a.map.map_height)?;
    let (map, stats) = rasterise(&scene, &raster(&a.map, a.at));
    vitrine::envmap::write_map(&a.output, &map)?;
    let n = scene.artwork.normal;
    let lux = vitrine::envmap::luminance(map.illuminance(n));
    let direct = vitrine::scene::lux::illuminance(&scene, a.at.unwrap_or(scene.artwork.center));
    eprintln!(
        "wrote {} ({}x{}): {:.1} lx on the artwork plane ({:.1} lx direct by `vitrine lux`{}), \
         {}, {}, {} of {} texels in front",
        a.output.display(),
        map.width(),
        map.height(),
        lux,
        direct,
        if stats.bounce_patches > 0 {
            format!(", plus one bounce off {} patches", stats.bounce_patches)
        } else {
            String::new()
        },
        plural(stats.areas, "area", "areas"),
        plural(stats.splats, "point source", "point sources"),
        stats.texels_visited,
        map.width() * map.height()
    );
    for s in &stats.skipped {
        eprintln!("  skipped {}: {}", s.id, s.reason);
    }
    Ok(())
}

/// `vitrine sample`.
pub fn sample(a: &SampleArgs) -> Result<()> {
    let mut outputs = vec![a.output.as_path()];
    outputs.extend(a.plot.as_deref());
    crate::guard::outputs(&outputs, &[Input::new(&a.input, "the input")])?;
    let (env, inputs) = open_environment(&a.input, &a.map)?;
    crate::guard::outputs(&outputs, &inputs)?;
    let map = environment_map(env, &a.map);
    let min_angle = match a.min_angle {
        Some(d) => d.to_radians(),
        None => match map.meta.capture_width_rad {
            Some(w) => w,
            None => {
                eprintln!("note: no --min-angle and no capture width known: lights are not merged");
                0.0
            }
        },
    };
    let n = a.normal.unwrap_or_else(|| map.meta.artwork_normal.unwrap_or(DVec3::NEG_Z));
    let set = vitrine::sampling::sample(&map, a.sampler, a.count, min_angle, n);
    let mut bytes = serde_json::to_vec_pretty(&set)?;
    bytes.push(b'\n');
    // The lights and their plot appear together or not at all.
    let mut staged = vitrine::output::Staged::files();
    staged.add(&a.output, &bytes)?;
    if let Some(plot) = &a.plot {
        let png = vitrine::sampling::plot::plot_png(&map, &set.lights)
            .map_err(|e| anyhow::anyhow!("{}: cannot encode: {e}", plot.display()))?;
        staged.add(plot, &png)?;
    }
    staged.commit()?;
    if let Some(plot) = &a.plot {
        eprintln!("wrote the plot to {}", plot.display());
    }
    eprintln!(
        "wrote {} to {} ({}, {} asked, merged at {:.2}°): {:.2} lx from the lights, {:.2} lx from the map",
        plural(set.lights.len(), "light", "lights"),
        a.output.display(),
        a.sampler.name(),
        a.count,
        min_angle.to_degrees(),
        set.lights_illuminance_lux,
        set.map_illuminance_lux
    );
    Ok(())
}

/// `vitrine sh` output.
#[derive(serde::Serialize)]
struct ShReport {
    order: usize,
    coefficients: Vec<DVec3>,
}

impl std::fmt::Display for ShReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "order {} ({} coefficients, RGB):", self.order, self.coefficients.len())?;
        for l in 0..self.order {
            for m in -(l as i64)..=(l as i64) {
                let c = self.coefficients[((l * l + l) as i64 + m) as usize];
                writeln!(f, "  Y{l}{m:<3} {:>12.5} {:>12.5} {:>12.5}", c.x, c.y, c.z)?;
            }
        }
        Ok(())
    }
}

/// `vitrine sh`.
pub fn sh(a: &ShArgs) -> Result<()> {
    let (env, _) = open_environment(&a.input, &a.map)?;
    let map = environment_map(env, &a.map);
    let coefficients = vitrine::envmap::sh::project(&map, a.order as usize);
    print_report(&ShReport { order: a.order as usize, coefficients }, a.json)
}
