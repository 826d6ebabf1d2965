//! The `vitrine` command line: parses arguments, calls the library, maps errors to a
//! one-line message and a non-zero exit.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use glam::Vec3;
use indicatif::{ProgressBar, ProgressStyle};

use vitrine::envmap::raster::{rasterise, RasterOptions};
use vitrine::envmap::LatLong;
use vitrine::rti::capture::Capture;
use vitrine::rti::eval::{Decode, PointLight};
use vitrine::rti::fit::{fit, fmt_condition, FitOptions, Model};
use vitrine::rti::synth::{SynthCapture, SynthOptions};
use vitrine::rti::{Encoding, RtiFile};
use vitrine::sampling::Method;
use vitrine::scene::lux::lux_report;
use vitrine::scene::model::PresetChange;
use vitrine::scene::Scene;
use vitrine::{bench, imageio, info, DEFAULT_SCENE, SAMPLE_ARTWORK};

#[derive(Parser)]
#[command(name = "vitrine", version, about = "Gallery lighting design for RTI artworks")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Open the design app (what `vitrine` with no command does): SCENE, or the bundled
    /// default scene with its sample artwork.
    App {
        scene: Option<PathBuf>,
        /// Show this RTI (.ptm, .rti) instead of the one the scene names.
        #[arg(long)]
        artwork: Option<PathBuf>,
    },
    /// The main job without a window: the default scene's environment map, its sampled
    /// lights and the sample artwork relit in it, written to out/.
    Demo,
    /// Fit an RTI (PTM or HSH) to a capture's photographs.
    Fit {
        /// The capture's light positions (.lp); images are found beside it.
        capture: PathBuf,
        #[arg(long, value_enum)]
        model: Model,
        /// Output file: .ptm for PTM models, .rti for HSH.
        #[arg(short, long)]
        output: PathBuf,
        /// Tikhonov regularisation, added to the squared singular values (e.g. 1e-3).
        #[arg(long)]
        ridge: Option<f64>,
        /// Fit in linear light (photographs decoded from sRGB first).
        #[arg(long)]
        linear: bool,
    },
    /// Relight an RTI with one distant point light.
    /// Relight an RTI: by one point light (--light), an environment map (--env), a light
    /// list (--lights) or a scene (--scene).
    Relight(Box<RelightArgs>),
    /// Describe a file Vitrine reads (.ptm, .rti, .lp).
    Info {
        file: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Render a synthetic capture with known normals and albedo.
    Synth {
        #[arg(short, long)]
        output: PathBuf,
        #[arg(long, default_value_t = 48)]
        lights: usize,
        /// WxH in pixels.
        #[arg(long, default_value = "256x256", value_parser = parse_size)]
        size: (usize, usize),
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Illuminance at the artwork from the scene's fixtures, with the conservation verdict.
    Lux {
        scene: PathBuf,
        #[arg(long)]
        preset: Option<String>,
        /// Columns x rows of the grid over the artwork.
        #[arg(long, default_value = "5x3", value_parser = parse_size)]
        grid: (usize, usize),
        #[arg(long)]
        json: bool,
    },
    /// Import a glTF room (.gltf or .glb) as a scene file.
    Import {
        room: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        /// Where to place the artwork if the file has no artwork node.
        #[arg(long, allow_hyphen_values = true, value_parser = parse_point, default_value = "0,0,0")]
        artwork_at: glam::DVec3,
        /// Its normal (into the room), if the file has no artwork node.
        #[arg(long, allow_hyphen_values = true, value_parser = parse_point, default_value = "0,1,0")]
        artwork_normal: glam::DVec3,
    },
    /// Add or update a preset of a scene and save the scene atomically.
    Preset {
        scene: PathBuf,
        /// The preset's name (created if missing).
        name: String,
        /// Overrides: ID=on, ID=off, or ID=DIMMING (0..1). Repeatable.
        #[arg(long = "set", value_name = "ID=on|off|DIMMING")]
        set: Vec<String>,
    },
    /// Write the JSON Schema of scene files (scenes/schema.json).
    Schema {
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Rasterise a scene into a lat-long HDR map of the radiance seen from the artwork.
    Envmap {
        scene: PathBuf,
        #[arg(long)]
        preset: Option<String>,
        /// Where to look from (world metres); the artwork's centre by default.
        #[arg(long, allow_hyphen_values = true, value_parser = parse_point)]
        at: Option<glam::DVec3>,
        /// Map height in texels (the width is twice it).
        #[arg(long, default_value_t = vitrine::envmap::raster::DEFAULT_HEIGHT, value_parser = parse_height)]
        size: usize,
        /// Leave out the bounce off the room's surfaces (direct light only).
        #[arg(long)]
        no_bounce: bool,
        /// Output map: .exr (32-bit float) or .hdr (Radiance RGBE).
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Sample directional lights from a map (.exr, .hdr) or a scene (.json).
    Sample {
        input: PathBuf,
        #[arg(long, default_value_t = 256)]
        count: usize,
        #[arg(long, value_enum, default_value_t = Method::MedianCut)]
        method: Method,
        /// Merge lights closer than this (degrees); default the capture light's angular
        /// width where the scene or map states it, else no merge.
        #[arg(long, allow_hyphen_values = true)]
        min_angle: Option<f64>,
        /// Normal of the plane for the illuminance figures; default the artwork's (−Z for a
        /// bare map).
        #[arg(long, allow_hyphen_values = true, value_parser = parse_point)]
        normal: Option<glam::DVec3>,
        /// For scenes: the preset, map height and bounce of `vitrine envmap`.
        #[arg(long)]
        preset: Option<String>,
        #[arg(long, default_value_t = vitrine::envmap::raster::DEFAULT_HEIGHT, value_parser = parse_height)]
        size: usize,
        #[arg(long)]
        no_bounce: bool,
        /// Output lights (.json).
        #[arg(short, long)]
        output: PathBuf,
        /// Also draw the map with the lights as dots (.png).
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Spherical-harmonic coefficients of a map (.exr, .hdr) or a scene (.json).
    Sh {
        input: PathBuf,
        /// Number of bands: 3 (9 coefficients), 4 or 5.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=5))]
        order: u8,
        #[arg(long)]
        json: bool,
        #[arg(long)]
        preset: Option<String>,
        #[arg(long, default_value_t = vitrine::envmap::raster::DEFAULT_HEIGHT, value_parser = parse_height)]
        size: usize,
        #[arg(long)]
        no_bounce: bool,
    },
    /// Error against run time of every relighting method and setting, against `reference`,
    /// under maps and scenes; the HSH claim, the model error, the stiff cases: CSV, JSON,
    /// plots and a markdown summary in DIR.
    Report(Box<ReportArgs>),
    /// A preview board: the presets side by side, relit at one exposure, with their maps,
    /// plans and figures, as PNG or PDF (A3 landscape at 300 dpi), and BOARD.json beside it.
    Board(Box<BoardArgs>),
    /// Measure a hot path and print JSON.
    Bench {
        #[arg(value_enum)]
        what: BenchKind,
        /// Print one JSON line (the default output is JSON too, pretty-printed).
        #[arg(long)]
        json: bool,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
}

#[derive(clap::Args)]
struct RelightArgs {
    /// A .ptm or .rti file.
    artwork: PathBuf,
    /// One distant point light: the direction toward it, image frame (x right, y up, z
    /// toward the viewer).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3)]
    light: Option<Vec3>,
    /// An environment map (.exr, .hdr); the artwork faces its centre (−Z) unless --normal.
    #[arg(long)]
    env: Option<PathBuf>,
    /// Directional lights (LIGHTS.json of `vitrine sample`).
    #[arg(long)]
    lights: Option<PathBuf>,
    /// A scene: maps rasterised at a grid of points over its artwork.
    #[arg(long)]
    scene: Option<PathBuf>,
    #[arg(long)]
    preset: Option<String>,
    /// How the environment reaches the pixels (default: moments for PTMs, hsh-direct for
    /// HSH, lights for a light list).
    #[arg(long, value_enum)]
    method: Option<vitrine::relight::Method>,
    /// Lights to sample for the lights and per-light methods.
    #[arg(long, default_value_t = 256)]
    count: usize,
    #[arg(long, value_enum, default_value_t = Method::MedianCut)]
    sampler: Method,
    /// Merge sampled lights closer than this (degrees); default the capture light's
    /// measured angular width where the scene or map states it, else no merge.
    #[arg(long, allow_hyphen_values = true)]
    min_angle: Option<f64>,
    /// Bands of the map's SH for --method hsh-sh (the paper's 3; up to 8).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=8))]
    sh_order: u8,
    /// Turn the environment about world +Y (degrees).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
    rotate: f64,
    /// The artwork's normal in the map's world (--env, --lights); default −Z, the
    /// panorama's centre.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_point)]
    normal: Option<glam::DVec3>,
    /// PNG exposure: this illuminance (lux) shows as the capture did. A fixed value makes
    /// presets comparable; by default each image is exposed for its own centre.
    #[arg(long, conflicts_with = "exposure_ev")]
    exposure_lux: Option<f64>,
    /// PNG exposure in stops relative to the automatic one (+1 is twice as bright).
    #[arg(long, allow_hyphen_values = true)]
    exposure_ev: Option<f64>,
    /// The capture light's illuminance at normal incidence, in the environment's units
    /// (default: the scene's capture settings, else 1).
    #[arg(long)]
    capture_lux: Option<f64>,
    /// Grid of environments over the artwork (K for K×K; scenes only; default 3 when a
    /// fixture is nearer than five artwork diagonals, else 1).
    #[arg(long)]
    grid: Option<usize>,
    /// Height of the maps rasterised from a scene.
    #[arg(long, default_value_t = vitrine::envmap::raster::DEFAULT_HEIGHT, value_parser = parse_height)]
    size: usize,
    /// Output: .png (display: exposure, filmic curve, sRGB) or .exr (linear light,
    /// 1.0 = full scale under the capture light, before exposure).
    #[arg(short, long)]
    output: PathBuf,
    /// Override the sidecar's statement of how the values are encoded.
    #[arg(long, value_enum)]
    encoding: Option<Encoding>,
    /// Point light PNG only: RTIViewer's integer truncation (default) or exact floats.
    #[arg(long, value_enum, default_value_t = Decode::Viewer)]
    decode: Decode,
}

#[derive(clap::Args)]
struct ReportArgs {
    /// A .ptm or .rti file.
    artwork: PathBuf,
    /// Environment maps (.exr, .hdr); repeat --env, or give several.
    #[arg(long, num_args = 1..)]
    env: Vec<PathBuf>,
    /// Scenes; each with every preset and as saved, unless --preset.
    #[arg(long, num_args = 1..)]
    scene: Vec<PathBuf>,
    #[arg(long)]
    preset: Option<String>,
    /// Pixels on the longer side of the evaluation grid over the artwork.
    #[arg(long, default_value_t = 32)]
    pixels: usize,
    /// Timing repeats per setting (fewer where one run takes over 0.15 s).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// The capture light's angular width for the merge (degrees; default the scene's or
    /// map's, else 3).
    #[arg(long)]
    capture_width: Option<f64>,
    /// Height of the maps scenes are rasterised at: the sweep's largest map (width twice).
    #[arg(long, default_value_t = vitrine::report::SCENE_MAP_HEIGHT, value_parser = parse_height)]
    map_height: usize,
    /// Leave out the stiff cases.
    #[arg(long)]
    no_stiff: bool,
    /// Output folder.
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("which").required(true).args(["presets", "all"])))]
struct BoardArgs {
    scene: PathBuf,
    /// The presets to compare, comma-separated, one panel each (`--presets "full,left only"`).
    #[arg(long, value_delimiter = ',')]
    presets: Vec<String>,
    /// Every preset of the scene.
    #[arg(long)]
    all: bool,
    /// The RTI (.ptm, .rti) to relight, instead of the one the scene names.
    #[arg(long)]
    artwork: Option<PathBuf>,
    /// The illuminance (lux) that shows as the capture's level on every panel; default the
    /// median of the panels' centres.
    #[arg(long, conflicts_with = "own_exposure", allow_hyphen_values = true)]
    exposure_lux: Option<f64>,
    /// Expose each panel for its own centre instead (hides the brightness differences).
    #[arg(long)]
    own_exposure: bool,
    /// Panels per row (default: one row up to four panels).
    #[arg(long)]
    columns: Option<usize>,
    /// How the environment reaches the pixels (default: moments for PTMs, hsh-direct for
    /// HSH).
    #[arg(long, value_enum)]
    method: Option<vitrine::relight::Method>,
    /// Lights for the lights and per-light methods.
    #[arg(long, default_value_t = 256)]
    count: usize,
    /// Height of the maps rasterised at the artwork (width twice).
    #[arg(long, default_value_t = vitrine::report::SCENE_MAP_HEIGHT, value_parser = parse_height)]
    size: usize,
    /// K of the K×K grid of maps over the artwork (default: what each preset needs).
    #[arg(long)]
    grid: Option<usize>,
    /// Leave out the bounce off the room's surfaces.
    #[arg(long)]
    no_bounce: bool,
    /// Page size WxH in pixels at 300 dpi (default A3 landscape, 4961x3508).
    #[arg(long, value_parser = parse_size)]
    page: Option<(usize, usize)>,
    /// Output: BOARD.png or BOARD.pdf; the figures go to BOARD.json beside it.
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Clone, Copy, ValueEnum)]
enum BenchKind {
    Fit,
    Relight,
    /// Rasterise every preset of the bundled scenes at two sizes.
    Envmap,
    /// Sample 64, 256 and 1024 lights from a 1024×512 map, both methods.
    Sample,
    /// A board of every preset of each bundled scene (lighting, drawing, PNG encoding).
    Board,
    /// The app while dragging in a 20-fixture scene: the lighting thread's step and the
    /// GPU preview's frame (4-megapixel artwork).
    #[cfg(feature = "app")]
    App,
}

fn parse_height(s: &str) -> Result<usize, String> {
    s.parse::<usize>().ok().filter(|n| (1..=8192).contains(n)).ok_or_else(|| {
        format!("'{s}': the map height must be 1..8192 texels (the width is twice it)")
    })
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("'{s}': expected X,Y,Z, e.g. -0.5,0.2,0.8"));
    }
    let mut v = [0f32; 3];
    for (o, p) in v.iter_mut().zip(&parts) {
        *o = p
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("'{p}' is not a finite number"))?;
    }
    Vec3::from(v).try_normalize().ok_or_else(|| format!("'{s}': the light vector is zero"))
}

/// `ID=on`, `ID=off` or `ID=DIMMING` of `vitrine preset --set`.
fn parse_preset_change(s: &str) -> Result<(String, PresetChange)> {
    let (id, value) = s
        .split_once('=')
        .with_context(|| format!("--set {s}: expected ID=on, ID=off or ID=DIMMING"))?;
    let change =
        match value {
            "on" => PresetChange::On,
            "off" => PresetChange::Off,
            v => PresetChange::Dimming(v.parse().with_context(|| {
                format!("--set {s}: '{v}' is not on, off or a dimming level 0..1")
            })?),
        };
    Ok((id.to_string(), change))
}

/// Print a report as pretty JSON or as its text form.
fn print_report(report: &(impl serde::Serialize + std::fmt::Display), json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        println!("{report}");
    }
    Ok(())
}

fn parse_point(s: &str) -> Result<glam::DVec3, String> {
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("'{s}': expected X,Y,Z with finite numbers"))?;
    match parts[..] {
        [x, y, z] => Ok(glam::DVec3::new(x, y, z)),
        _ => Err(format!("'{s}': expected X,Y,Z")),
    }
}

fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let (w, h) =
        s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}': expected WxH, e.g. 256x256"))?;
    let p = |t: &str| t.trim().parse::<usize>().ok().filter(|&n| (1..=16384).contains(&n));
    match (p(w), p(h)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err(format!("'{s}': width and height must be 1..16384")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vitrine: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => open_app(None, None),
        Some(Command::App { scene, artwork }) => open_app(scene, artwork),
        Some(Command::Demo) => default_job(),
        Some(Command::Fit { capture, model, output, ridge, linear }) => {
            cmd_fit(&capture, model, &output, ridge, linear)
        }
        Some(Command::Relight(args)) => match args.light {
            Some(light) => {
                if args.env.is_some() || args.lights.is_some() || args.scene.is_some() {
                    bail!("--light is one point light: leave out --env, --lights and --scene");
                }
                cmd_relight(&args.artwork, light, &args.output, args.encoding, args.decode)
            }
            None => cmd_relight_environment(&args),
        },
        Some(Command::Info { file, json }) => print_report(&info::describe(&file)?, json),
        Some(Command::Synth { output, lights, size, seed }) => {
            if lights == 0 {
                bail!("--lights 0: a capture needs at least one light");
            }
            let synth =
                SynthCapture::render(&SynthOptions { width: size.0, height: size.1, lights, seed });
            synth.write(&output)?;
            eprintln!("wrote {} images, synth.lp and ground truth to {}", lights, output.display());
            Ok(())
        }
        Some(Command::Lux { scene, preset, grid, json }) => {
            let scene = load_scene(&scene, preset.as_deref())?;
            print_report(&lux_report(&scene, preset.as_deref(), grid.0, grid.1), json)
        }
        Some(Command::Import { room, output, artwork_at, artwork_normal }) => {
            let Some(normal) = artwork_normal.try_normalize() else {
                bail!("--artwork-normal: must be a non-zero direction");
            };
            let placement =
                vitrine::scene::gltf_import::ArtworkPlacement { center: artwork_at, normal };
            let imported = vitrine::scene::gltf_import::import(&room, placement)?;
            for note in &imported.notes {
                eprintln!("note: {note}");
            }
            Scene::from_document(&output, imported.document.clone())?;
            Scene::save_document(&imported.document, &output)?;
            eprintln!("wrote {} ({} fixtures)", output.display(), imported.document.fixtures.len());
            Ok(())
        }
        Some(Command::Preset { scene, name, set }) => {
            let mut doc = Scene::load(&scene)?.document;
            let changes = set.iter().map(|s| parse_preset_change(s)).collect::<Result<Vec<_>>>()?;
            vitrine::scene::model::set_preset(&mut doc, &name, &changes);
            // Validate before anything touches the file.
            Scene::from_document(&scene, doc.clone())?;
            Scene::save_document(&doc, &scene)?;
            eprintln!("saved preset '{name}' in {}", scene.display());
            Ok(())
        }
        Some(Command::Schema { output }) => {
            let schema = vitrine::scene::document::schema_json();
            match output {
                Some(path) => vitrine::fsutil::write_atomic(&path, schema.as_bytes())?,
                None => print!("{schema}"),
            }
            Ok(())
        }
        Some(Command::Envmap { scene, preset, at, size, no_bounce, output }) => {
            cmd_envmap(&scene, preset.as_deref(), at, size, !no_bounce, &output)
        }
        Some(Command::Sample {
            input,
            count,
            method,
            min_angle,
            normal,
            preset,
            size,
            no_bounce,
            output,
            plot,
        }) => {
            let map = load_environment(&input, preset.as_deref(), size, !no_bounce)?;
            cmd_sample(&map, count, method, min_angle, normal, &output, plot.as_deref())
        }
        Some(Command::Sh { input, order, json, preset, size, no_bounce }) => {
            let map = load_environment(&input, preset.as_deref(), size, !no_bounce)?;
            let coefficients = vitrine::envmap::sh::project(&map, order as usize);
            let report = ShReport { order: order as usize, coefficients };
            print_report(&report, json)
        }
        Some(Command::Report(args)) => cmd_report(&args),
        Some(Command::Board(args)) => cmd_board(&args),
        Some(Command::Bench { what, json, repeats }) => {
            let repeats = repeats.max(1);
            let results = match what {
                BenchKind::Fit => vec![serde_json::to_value(bench::bench_fit(repeats))?],
                BenchKind::Relight => vec![serde_json::to_value(bench::bench_relight(repeats))?],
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
                BenchKind::App => {
                    vec![serde_json::to_value(
                        bench::bench_app(repeats).map_err(anyhow::Error::msg)?,
                    )?]
                }
            };
            for result in results {
                if json {
                    println!("{}", serde_json::to_string(&result)?);
                } else {
                    println!("{}", serde_json::to_string_pretty(&result)?);
                }
            }
            Ok(())
        }
    }
}

/// `vitrine sh` output.
#[derive(serde::Serialize)]
struct ShReport {
    order: usize,
    coefficients: Vec<glam::DVec3>,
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

/// A map from a file, or rasterised from a scene (`.json`).
fn load_environment(
    input: &Path,
    preset: Option<&str>,
    size: usize,
    bounce: bool,
) -> Result<LatLong> {
    if input.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
        let scene = load_scene(input, preset)?;
        let opts = RasterOptions { height: size, bounce, ..RasterOptions::default() };
        Ok(rasterise(&scene, &opts).0)
    } else {
        if preset.is_some() {
            bail!("{}: --preset applies to scenes, not to maps", input.display());
        }
        Ok(vitrine::envmap::read_map(input)?)
    }
}

fn load_scene(path: &Path, preset: Option<&str>) -> Result<Scene> {
    let loaded = Scene::load(path)?;
    Ok(match preset {
        Some(p) => loaded.with_preset(p)?,
        None => loaded,
    })
}

fn cmd_envmap(
    scene_path: &Path,
    preset: Option<&str>,
    at: Option<glam::DVec3>,
    size: usize,
    bounce: bool,
    output: &Path,
) -> Result<()> {
    if vitrine::envmap::io::MapFormat::of(output).is_none() {
        bail!("{}: write the map as .exr (32-bit float) or .hdr (Radiance RGBE)", output.display());
    }
    let scene = load_scene(scene_path, preset)?;
    let (map, stats) =
        rasterise(&scene, &RasterOptions { height: size, at, bounce, ..Default::default() });
    vitrine::envmap::write_map(output, &map)?;
    let n = scene.artwork.normal;
    let lux = vitrine::envmap::luminance(map.illuminance(n));
    let direct = vitrine::scene::lux::illuminance(&scene, at.unwrap_or(scene.artwork.center));
    eprintln!(
        "wrote {} ({}x{}): {:.1} lx on the artwork plane ({:.1} lx direct by `vitrine lux`{}), \
         {} areas, {} point sources, {} of {} texels in front",
        output.display(),
        map.width(),
        map.height(),
        lux,
        direct,
        if stats.bounce_patches > 0 {
            format!(", plus one bounce off {} patches", stats.bounce_patches)
        } else {
            String::new()
        },
        stats.areas,
        stats.splats,
        stats.texels_visited,
        map.width() * map.height()
    );
    for s in &stats.skipped {
        eprintln!("  skipped {}: {}", s.id, s.reason);
    }
    Ok(())
}

fn cmd_sample(
    map: &LatLong,
    count: usize,
    method: Method,
    min_angle_deg: Option<f64>,
    normal: Option<glam::DVec3>,
    output: &Path,
    plot: Option<&Path>,
) -> Result<()> {
    if count == 0 {
        bail!("--count 0: ask for at least one light");
    }
    let min_angle = match min_angle_deg {
        Some(a) if a.is_finite() && (0.0..180.0).contains(&a) => a.to_radians(),
        Some(a) => bail!("--min-angle {a}: must be 0..180 degrees"),
        None => match map.meta.capture_width_rad {
            Some(w) => w,
            None => {
                eprintln!("note: no --min-angle and no capture width known: lights are not merged");
                0.0
            }
        },
    };
    let n = match normal {
        Some(v) => v.try_normalize().context("--normal: must be a non-zero direction")?,
        None => map.meta.artwork_normal.unwrap_or(glam::DVec3::NEG_Z),
    };
    let set = vitrine::sampling::sample(map, method, count, min_angle, n);
    let mut bytes = serde_json::to_vec_pretty(&set)?;
    bytes.push(b'\n');
    vitrine::fsutil::write_atomic(output, &bytes)?;
    if let Some(plot) = plot {
        vitrine::sampling::plot::write_plot(plot, map, &set.lights)?;
        eprintln!("wrote the plot to {}", plot.display());
    }
    eprintln!(
        "wrote {} lights to {} ({}, {} asked, merged at {:.2}°): {:.2} lx from the lights, {:.2} lx from the map",
        set.lights.len(),
        output.display(),
        method.name(),
        count,
        min_angle.to_degrees(),
        set.lights_illuminance_lux,
        set.map_illuminance_lux
    );
    Ok(())
}

fn cmd_relight_environment(a: &RelightArgs) -> Result<()> {
    use vitrine::relight::{self, frame::ArtworkFrame, Environment, Exposure};
    let sources =
        [a.env.is_some(), a.lights.is_some(), a.scene.is_some()].iter().filter(|b| **b).count();
    if sources != 1 {
        bail!("relight needs exactly one of --light, --env, --lights or --scene");
    }
    let ext = a.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png" | "exr")) {
        bail!("{}: write .png (display) or .exr (linear float)", a.output.display());
    }
    if a.preset.is_some() && a.scene.is_none() {
        bail!("--preset applies to --scene");
    }
    if a.grid.is_some() && a.scene.is_none() {
        bail!("--grid applies to --scene: a map or light list is one point");
    }
    let file = RtiFile::load(&a.artwork)?;
    let encoding = a.encoding.unwrap_or(file.sidecar.encoding);
    let mut capture_width = None;
    let mut capture_lux = None;
    let (envs, frame) = if let Some(path) = &a.scene {
        let scene = load_scene(path, a.preset.as_deref())?;
        capture_width = scene.artwork.capture_angular_width_rad;
        capture_lux = scene.artwork.capture_illuminance_lux;
        let k = match a.grid {
            Some(k) if (1..=9).contains(&k) => k,
            Some(k) => bail!("--grid {k}: must be 1..9"),
            None => relight::default_grid(&scene),
        };
        let raster = RasterOptions { height: a.size, ..RasterOptions::default() };
        (relight::scene_environments(&scene, k, &raster), ArtworkFrame::of(&scene.artwork))
    } else {
        let normal = a.normal.unwrap_or(glam::DVec3::NEG_Z);
        let frame = ArtworkFrame::facing(normal, glam::DVec3::Y)
            .or_else(|| ArtworkFrame::facing(normal, glam::DVec3::NEG_Z))
            .context("--normal: must be a non-zero direction")?;
        let env = match (&a.env, &a.lights) {
            (Some(path), _) => {
                let map = vitrine::envmap::read_map(path)?;
                capture_width = map.meta.capture_width_rad;
                Environment::Map(map)
            }
            (None, Some(path)) => {
                let bytes = vitrine::fsutil::read(path)?;
                let set: vitrine::sampling::LightSet = serde_json::from_slice(&bytes)
                    .with_context(|| {
                        format!("{}: not a LIGHTS.json of `vitrine sample`", path.display())
                    })?;
                Environment::Lights(set.lights)
            }
            (None, None) => {
                bail!("relight needs exactly one of --light, --env, --lights or --scene")
            }
        };
        (vec![env], frame)
    };
    let method = a.method.unwrap_or(match (&envs[0], &file.rti) {
        (Environment::Lights(_), _) => relight::Method::Lights,
        (_, vitrine::rti::Rti::Hsh(_)) => relight::Method::HshDirect,
        _ => relight::Method::Moments,
    });
    let min_angle = match a.min_angle {
        Some(d) if d.is_finite() && (0.0..=180.0).contains(&d) => d.to_radians(),
        Some(d) => bail!("--min-angle {d}: must be 0..180 degrees"),
        None => capture_width.unwrap_or(0.0),
    };
    let capture_known = a.capture_lux.is_some() || capture_lux.is_some();
    let capture_lux = match a.capture_lux {
        Some(v) if v.is_finite() && v > 0.0 => v,
        Some(v) => bail!("--capture-lux {v}: must be a positive illuminance"),
        None => capture_lux.unwrap_or(1.0),
    };
    if a.count == 0 {
        bail!("--count 0: sample at least one light");
    }
    let exposure = match (a.exposure_lux, a.exposure_ev) {
        (Some(l), _) if l.is_finite() && l > 0.0 => Exposure::Lux(l),
        (Some(l), _) => bail!("--exposure-lux {l}: must be a positive illuminance"),
        (None, Some(ev)) if ev.is_finite() => Exposure::Auto { ev },
        (None, Some(ev)) => bail!("--exposure-ev {ev}: must be a finite number of stops"),
        (None, None) => Exposure::Auto { ev: 0.0 },
    };
    let opts = relight::Options {
        method,
        count: a.count,
        sampler: a.sampler,
        min_angle_rad: min_angle,
        encoding,
        capture_lux,
        rotate_rad: a.rotate.to_radians(),
        sh_order: a.sh_order as usize,
    };
    let relit = relight::relight(&file.rti, &envs, &frame, &opts)?;
    let (w, h) = (relit.width, relit.height);
    if ext.as_deref() == Some("exr") {
        imageio::write_exr(&a.output, w, h, &relit.linear)?;
    } else {
        let rgba = relit.display(exposure, capture_lux);
        let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        imageio::write_png(&a.output, w, h, &rgb)?;
    }
    let k = (envs.len() as f64).sqrt().round() as usize;
    eprintln!(
        "wrote {} ({w}x{h}, {}, {}x{} grid{}): {:.2} on the artwork's centre against {} for the capture{}, exposure x{:.4}",
        a.output.display(),
        method.name(),
        k,
        k,
        if relit.lights_per_node > 0 { format!(", {} lights", relit.lights_per_node) } else { String::new() },
        relit.centre_ratio * capture_lux,
        capture_lux,
        if capture_known { "" } else { " (unknown: set capture.illuminance_lux or --capture-lux)" },
        relit.exposure_factor(exposure, capture_lux)
    );
    Ok(())
}

fn cmd_report(a: &ReportArgs) -> Result<()> {
    use vitrine::report::{Source, SourceKind};
    if a.env.is_empty() && a.scene.is_empty() {
        bail!("report needs at least one --env MAP or --scene SCENE");
    }
    if a.preset.is_some() && a.scene.is_empty() {
        bail!("--preset applies to --scene");
    }
    if a.pixels < 4 || a.pixels > 1024 {
        bail!("--pixels {}: give 4..1024 pixels for the evaluation grid's longer side", a.pixels);
    }
    let capture_width_rad = match a.capture_width {
        Some(d) if d.is_finite() && (0.0..180.0).contains(&d) => Some(d.to_radians()),
        Some(d) => bail!("--capture-width {d}: must be 0..180 degrees"),
        None => None,
    };
    let file = RtiFile::load(&a.artwork)?;
    let mut sources = Vec::new();
    for path in &a.env {
        let map = vitrine::envmap::read_map(path)?;
        let name = path.file_stem().map_or("map".into(), |s| s.to_string_lossy().into_owned());
        sources.push(Source { name, kind: SourceKind::Map(map) });
    }
    for path in &a.scene {
        let scene = Scene::load(path)?;
        let stem = path.file_name().map_or("scene".into(), |n| {
            n.to_string_lossy().replace(".scene.json", "").replace(".json", "")
        });
        let presets: Vec<Option<String>> = match &a.preset {
            Some(p) => vec![Some(p.clone())],
            None => std::iter::once(None)
                .chain(scene.document.presets.iter().map(|p| Some(p.name.clone())))
                .collect(),
        };
        for p in presets {
            let (name, s) = match &p {
                Some(p) => (format!("{stem}/{p}"), scene.with_preset(p)?),
                None => (stem.clone(), scene.clone()),
            };
            sources.push(Source { name, kind: SourceKind::Scene(Box::new(s)) });
        }
    }
    // The capture's light directions, where the sidecar names a capture that is there.
    let capture_lights: Vec<glam::Vec3> = file
        .sidecar
        .fit
        .as_ref()
        .and_then(|f| {
            let p = PathBuf::from(&f.capture);
            let beside = a.artwork.parent().map(|d| d.join(&p));
            [Some(p), beside].into_iter().flatten().find(|c| c.is_file())
        })
        .and_then(|lp| Capture::read_lp(&lp).ok())
        .map(|entries| entries.iter().map(|e| e.dir).collect())
        .unwrap_or_default();
    let opts = vitrine::report::ReportOptions {
        side: a.pixels,
        repeats: a.repeats.max(1),
        capture_width_rad,
        synthetic: true,
        stiff: !a.no_stiff,
        map_height: a.map_height,
    };
    let bar = ProgressBar::new(1).with_style(
        ProgressStyle::with_template("{msg:40} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or(ProgressStyle::default_bar()),
    );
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
    let written = vitrine::report::output::write(&report, &a.output)?;
    let failed: Vec<&str> =
        report.stiff.iter().filter(|c| !c.holds()).map(|c| c.name.as_str()).collect();
    eprintln!(
        "wrote {} files to {} in {:.1} s ({} environments); live preview: {}; stills: {}",
        written.len(),
        a.output.display(),
        report.total_s,
        report.environments.len(),
        report.live.setting.as_deref().unwrap_or("none"),
        report.recommendation.setting.as_deref().unwrap_or("none")
    );
    if !failed.is_empty() {
        bail!("stiff cases over their bound: {}", failed.join(", "));
    }
    Ok(())
}

fn cmd_board(a: &BoardArgs) -> Result<()> {
    use vitrine::board::{self, BoardExposure, BoardOptions};
    if board::Format::of(&a.output).is_none() {
        bail!("{}: write the board as .png or .pdf", a.output.display());
    }
    let exposure = match (a.exposure_lux, a.own_exposure) {
        (Some(l), _) if l.is_finite() && l > 0.0 => BoardExposure::Common(Some(l)),
        (Some(l), _) => bail!("--exposure-lux {l}: must be a positive illuminance"),
        (None, true) => BoardExposure::PerPanel,
        (None, false) => BoardExposure::Common(None),
    };
    if a.columns == Some(0) {
        bail!("--columns 0: give at least one panel per row");
    }
    if let Some(k) = a.grid.filter(|k| !(1..=9).contains(k)) {
        bail!("--grid {k}: must be 1..9");
    }
    if a.count == 0 {
        bail!("--count 0: sample at least one light");
    }
    if let Some((w, h)) =
        a.page.filter(|(w, h)| *w < 1200 || *h < 800 || *w > 20_000 || *h > 20_000)
    {
        bail!("--page {w}x{h}: give 1200x800 to 20000x20000 pixels (A3 landscape at 300 dpi is 4961x3508)");
    }
    let scene = Scene::load(&a.scene)?;
    let presets = board::resolve_presets(&scene, &a.presets, a.all)?;
    let art_path = match (&a.artwork, &scene.artwork.rti) {
        (Some(p), _) => p.clone(),
        (None, Some(p)) => p.clone(),
        (None, None) => bail!(
            "{}: the scene names no artwork (artwork.rti): give --artwork FILE",
            a.scene.display()
        ),
    };
    let file = RtiFile::load(&art_path)?;
    let opts = BoardOptions {
        presets,
        exposure,
        columns: a.columns,
        method: a.method,
        count: a.count,
        map_height: a.size,
        grid: a.grid,
        bounce: !a.no_bounce,
        page: a.page.unwrap_or(board::A3_300DPI),
        ..BoardOptions::default()
    };
    let bar = ProgressBar::new(1).with_style(
        ProgressStyle::with_template("{msg:40} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or(ProgressStyle::default_bar()),
    );
    let name = art_path.file_name().map_or("artwork".into(), |n| n.to_string_lossy().into_owned());
    let built = board::build(&scene, &file, &name, &opts, &|done, total, what| {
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
    for p in &built.panels {
        eprintln!(
            "  {:<16} centre {:>7.1} lx  min {:>7.1}  max {:>7.1}  U0 {:.2}  {:>9} lx·h  {}",
            p.label(),
            p.lux.center_lux,
            p.lux.min_lux,
            p.lux.max_lux,
            p.lux.uniformity_min_mean,
            vitrine::scene::lux::thousands(p.lux.annual_lux_hours),
            p.lux.verdict().words()
        );
    }
    Ok(())
}

/// `vitrine` with no arguments (`cargo run --release`): the app on the default scene;
/// without the `app` feature, the headless main job.
fn open_app(scene: Option<PathBuf>, artwork: Option<PathBuf>) -> Result<()> {
    #[cfg(feature = "app")]
    {
        let screenshot = std::env::var_os("VITRINE_SCREENSHOT").map(PathBuf::from);
        let exit_after_screenshot = std::env::var_os("VITRINE_EXIT_AFTER_SCREENSHOT").is_some();
        let autodrag = std::env::var("VITRINE_AUTODRAG").ok().and_then(|v| v.parse().ok());
        // Bad files fail here, with the CLI's one-line errors, before a window opens.
        if let Some(s) = &scene {
            Scene::load(s)?;
        }
        if let Some(a) = &artwork {
            RtiFile::load(a)?;
        }
        vitrine::app::run(vitrine::app::AppOptions {
            scene,
            artwork,
            screenshot,
            exit_after_screenshot,
            autodrag,
        })
        .map_err(anyhow::Error::msg)
    }
    #[cfg(not(feature = "app"))]
    {
        if scene.is_some() || artwork.is_some() {
            bail!("this vitrine was built without the app (feature `app`)");
        }
        eprintln!("built without the app (feature `app`): running the headless main job");
        default_job()
    }
}

/// `vitrine demo`: the bundled artwork in the default scene — its environment map, its
/// lights (with the plot) and the relit artwork — each through the command a user would
/// type.
fn default_job() -> Result<()> {
    std::fs::create_dir_all("out").context("creating out/")?;
    let scene = DEFAULT_SCENE;
    let jobs: [&[&str]; 3] = [
        &["envmap", scene, "-o", "out/a-small-gallery.exr"],
        &[
            "sample",
            "out/a-small-gallery.exr",
            "--count",
            "256",
            "-o",
            "out/a-small-gallery-lights.json",
            "--plot",
            "out/a-small-gallery-lights.png",
        ],
        &[
            "relight",
            SAMPLE_ARTWORK,
            "--scene",
            scene,
            "-o",
            "out/gilded-icon-in-a-small-gallery.png",
        ],
    ];
    for args in jobs {
        run(Cli::try_parse_from(std::iter::once("vitrine").chain(args.iter().copied()))?)?;
    }
    Ok(())
}

fn cmd_fit(
    capture: &Path,
    model: Model,
    output: &Path,
    ridge: Option<f64>,
    linear: bool,
) -> Result<()> {
    let want = model.extension();
    if !output.extension().is_some_and(|e| e.eq_ignore_ascii_case(want)) {
        bail!(
            "{}: model {} is written as .{want}; name the output accordingly",
            output.display(),
            model.name()
        );
    }
    let entries = Capture::read_lp(capture)?;
    let bar = ProgressBar::new(entries.len() as u64).with_style(
        ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} {eta}")
            .unwrap_or(ProgressStyle::default_bar()),
    );
    bar.set_message("images");
    let cap = Capture::load(capture, &|| bar.inc(1))?;
    bar.set_length(cap.height as u64);
    bar.set_position(0);
    bar.set_message("fitting");
    let (file, report) =
        fit(&cap, &FitOptions { model, ridge, linear }, &|done| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    eprintln!("condition number {}", fmt_condition(report.condition_number));
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    file.save(output)?;
    eprintln!(
        "RMS fit error {:.2} levels (8-bit) over {} lights; wrote {} and {}",
        report.rms_error_levels,
        cap.lights.len(),
        output.display(),
        vitrine::rti::Sidecar::path_for(output).display()
    );
    Ok(())
}

fn cmd_relight(
    artwork: &Path,
    light: Vec3,
    output: &Path,
    encoding: Option<Encoding>,
    decode: Decode,
) -> Result<()> {
    let file = RtiFile::load(artwork)?;
    let encoding = encoding.unwrap_or(file.sidecar.encoding);
    let (w, h) = (file.rti.width(), file.rti.height());
    let ext = output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => {
            let pl = PointLight::new(&file.rti, light, decode);
            imageio::write_png(output, w, h, &pl.image_display(encoding))?;
        }
        Some("exr") => {
            let pl = PointLight::new(&file.rti, light, Decode::Exact);
            imageio::write_exr(output, w, h, &pl.image_linear(encoding))?;
        }
        _ => bail!("{}: write .png (8-bit) or .exr (linear float)", output.display()),
    }
    eprintln!(
        "wrote {} ({w}x{h}, light {:.3},{:.3},{:.3})",
        output.display(),
        light.x,
        light.y,
        light.z
    );
    Ok(())
}
