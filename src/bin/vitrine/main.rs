//! The `vitrine` command line: parses arguments (checking every value before any work),
//! calls the library, and maps its errors to one line naming the flags that would fix
//! them, with a non-zero exit. One module per family of commands.

mod app;
mod args;
mod capture;
mod guard;
mod relight;
mod report;
mod scene;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "vitrine", version, about = "Gallery lighting design for RTI artworks")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Open the design app (what `vitrine` with no command does) on SCENE, or on the
    /// bundled default scene with its sample artwork.
    App {
        /// The scene file (*.scene.json) to open.
        scene: Option<PathBuf>,
        /// Show this RTI (.ptm, .rti, or a Relight web folder) instead of the one the scene names.
        #[arg(long)]
        artwork: Option<PathBuf>,
    },
    /// The main job without a window: the default scene's environment map, its sampled
    /// lights and the sample artwork relit in it, written to out/.
    Demo,
    /// Fit an RTI (PTM or HSH) to a capture's photographs.
    Fit(capture::FitArgs),
    /// Relight an RTI by one point light (--light), an environment map (--env), a light
    /// list (--lights) or a scene (--scene).
    Relight(Box<relight::RelightArgs>),
    /// Describe a file Vitrine reads (.ptm, .rti, a Relight web folder, .lp, .ies, .ldt).
    Info {
        /// The file to describe.
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Render a synthetic capture with known normals and albedo.
    Synth(capture::SynthArgs),
    /// Illuminance at the artwork from the scene's fixtures, with the conservation verdict.
    Lux(scene::LuxArgs),
    /// Import a glTF room (.gltf or .glb) as a scene file.
    Import(scene::ImportArgs),
    /// Add or update a preset of a scene and save the scene atomically.
    Preset(scene::PresetArgs),
    /// Write the JSON Schema of scene files (scenes/schema.json).
    Schema {
        /// Where to write it (default: standard output).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Rasterise a scene into a lat-long HDR map of the radiance seen from the artwork.
    Envmap(scene::EnvmapArgs),
    /// Sample directional lights from a map (.exr, .hdr) or a scene (.json).
    Sample(scene::SampleArgs),
    /// Spherical-harmonic coefficients of a map (.exr, .hdr) or a scene (.json).
    Sh(scene::ShArgs),
    /// Error against run time of every relighting method and setting, against `reference`,
    /// under maps and scenes; the HSH claim, the model error, the stiff cases: CSV, JSON,
    /// plots and a markdown summary in a folder.
    Report(Box<report::ReportArgs>),
    /// A preview board: the presets side by side, relit at one exposure, with their maps,
    /// plans and figures, as PNG or PDF (A3 landscape at 300 dpi), and BOARD.json beside it.
    Board(Box<report::BoardArgs>),
    /// Measure a hot path and print JSON.
    Bench(report::BenchArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            eprintln!("vitrine: {}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // A combination of flags clap cannot check (`relight --gpu` with a sum method): a
        // usage error like clap's own.
        Err(e) if e.downcast_ref::<clap::Error>().is_some() => {
            let text = e.downcast_ref::<clap::Error>().map(|c| c.render().to_string());
            eprintln!("vitrine: {}", one_line(&text.unwrap_or_default()));
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("vitrine: error: {}", explain(&e));
            ExitCode::FAILURE
        }
    }
}

/// A usage error as one line: clap's message up to its usage and help hints, joined.
fn one_line(text: &str) -> String {
    let kept: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
        .collect();
    format!("{} (see --help)", kept.join(" "))
}

/// The error as one line, with the flags that would fix it where the library's words
/// cannot name them.
fn explain(e: &anyhow::Error) -> String {
    use vitrine::relight::pipeline::PipelineError;
    use vitrine::rti::RtiError;
    let mut line = format!("{e:#}");
    for cause in e.chain() {
        if let Some(RtiError::Underdetermined(_)) = cause.downcast_ref::<RtiError>() {
            line.push_str(" (vitrine fit --ridge 1e-3)");
        }
        if let Some(PipelineError::Setting { why, .. }) = cause.downcast_ref::<PipelineError>() {
            if why.starts_with("method") {
                line.push_str(" (--method)");
            }
        }
    }
    line
}

/// Run one parsed command line.
fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => app::open(None, None),
        Some(Command::App { scene, artwork }) => app::open(scene, artwork),
        Some(Command::Demo) => app::demo(),
        Some(Command::Fit(a)) => capture::fit(&a),
        Some(Command::Relight(a)) => relight::run(&a),
        Some(Command::Info { file, json }) => {
            scene::print_report(&vitrine::info::describe(&file)?, json)
        }
        Some(Command::Synth(a)) => capture::synth(&a),
        Some(Command::Lux(a)) => scene::lux(&a),
        Some(Command::Import(a)) => scene::import(&a),
        Some(Command::Preset(a)) => scene::preset(&a),
        Some(Command::Schema { output }) => scene::schema(output.as_deref()),
        Some(Command::Envmap(a)) => scene::envmap(&a),
        Some(Command::Sample(a)) => scene::sample(&a),
        Some(Command::Sh(a)) => scene::sh(&a),
        Some(Command::Report(a)) => report::report(&a),
        Some(Command::Board(a)) => report::board(&a),
        Some(Command::Bench(a)) => report::bench(&a),
    }
}

/// Run a command line given as words (the demo runs the commands a user would type).
fn run_words(words: &[&str]) -> Result<()> {
    run(Cli::try_parse_from(std::iter::once("vitrine").chain(words.iter().copied()))?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }

    #[test]
    fn every_flag_and_positional_has_help() {
        use clap::CommandFactory;
        fn walk(cmd: &clap::Command, path: &str) {
            for a in cmd.get_arguments() {
                let id = a.get_id().as_str();
                if id == "help" || id == "version" {
                    continue;
                }
                assert!(a.get_help().is_some(), "{path} {id} has no help text");
            }
            for sub in cmd.get_subcommands() {
                assert!(sub.get_about().is_some(), "{path} {} has no help", sub.get_name());
                walk(sub, &format!("{path} {}", sub.get_name()));
            }
        }
        walk(&Cli::command(), "vitrine");
    }
}
