//! `vitrine relight`: one point light, a map, a light list, or a scene through the one
//! lighting pipeline.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use glam::{DVec3, Vec3};
use vitrine::imageio;
use vitrine::output::Input;
use vitrine::relight::frame::ArtworkFrame;
use vitrine::relight::pipeline::{self, Want};
use vitrine::relight::{self, Environment, Exposure, Relit};
use vitrine::rti::eval::{Decode, PointLight};
use vitrine::rti::RtiFile;

use crate::args::{self, LightingArgs};

/// `vitrine relight`.
#[derive(clap::Args)]
pub struct RelightArgs {
    /// The artwork: a .ptm or .rti file.
    artwork: PathBuf,
    /// One distant point light: the direction toward it, image frame (x right, y up, z
    /// toward the viewer).
    #[arg(long, allow_hyphen_values = true, value_parser = args::light_vector)]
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
    /// The scene's preset to light (default: the scene as saved).
    #[arg(long)]
    preset: Option<String>,
    #[command(flatten)]
    lighting: LightingArgs,
    /// Bands of the map's SH for --method hsh-sh (the paper's 3; up to 8).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=8))]
    sh_order: u8,
    /// Turn the environment about world +Y (degrees; --env and --lights).
    #[arg(long, allow_hyphen_values = true, value_parser = args::finite)]
    rotate: Option<f64>,
    /// The artwork's normal in the map's world (--env, --lights); default −Z, the
    /// panorama's centre.
    #[arg(long, allow_hyphen_values = true, value_parser = args::direction)]
    normal: Option<DVec3>,
    /// PNG exposure: this illuminance (lux) shows as the capture did. A fixed value makes
    /// presets comparable; by default each image is exposed for its own centre.
    #[arg(long, value_name = "LUX", conflicts_with = "exposure_ev", allow_negative_numbers = true, value_parser = args::lux)]
    exposure_lux: Option<f64>,
    /// PNG exposure in stops relative to the automatic one (+1 is twice as bright).
    #[arg(long, allow_hyphen_values = true, value_parser = args::exposure_ev)]
    exposure_ev: Option<f64>,
    /// The capture light's illuminance at normal incidence, in the environment's units
    /// (default: the scene's capture settings, else 1).
    #[arg(long, value_name = "LUX", allow_negative_numbers = true, value_parser = args::lux)]
    capture_lux: Option<f64>,
    /// Output: .png (display: exposure, filmic curve, sRGB) or .exr (linear light,
    /// 1.0 = full scale under the capture light, before exposure).
    #[arg(short, long)]
    output: PathBuf,
    /// Point light PNG only: RTIViewer's integer truncation (default) or exact floats.
    #[arg(long, default_value = "viewer", value_parser = args::choice::<Decode>())]
    decode: Decode,
}

/// The output's kind, by its extension.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Out {
    Png,
    Exr,
}

fn out_kind(a: &RelightArgs) -> Result<Out> {
    let ext = a.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => Ok(Out::Png),
        Some("exr") => Ok(Out::Exr),
        _ => bail!("{}: write .png (display) or .exr (linear float)", a.output.display()),
    }
}

/// `vitrine relight`.
pub fn run(a: &RelightArgs) -> Result<()> {
    let sources = [a.light.is_some(), a.env.is_some(), a.lights.is_some(), a.scene.is_some()];
    if sources.iter().filter(|b| **b).count() != 1 {
        bail!("relight needs exactly one of --light, --env, --lights or --scene");
    }
    let out = out_kind(a)?;
    if a.preset.is_some() && a.scene.is_none() {
        bail!("--preset applies to --scene");
    }
    if a.lighting.env_grid.is_some() && a.scene.is_none() {
        bail!("--env-grid applies to --scene: a map or light list is one point");
    }
    if a.rotate.is_some() && a.scene.is_some() {
        bail!("--rotate turns a map or light list; a scene's fixtures are placed in its file");
    }
    let exposure = match (a.exposure_lux, a.exposure_ev) {
        (Some(l), _) => Exposure::Lux(l),
        (None, ev) => Exposure::Auto { ev: ev.unwrap_or(0.0) },
    };
    let mut inputs = vitrine::output::rti_inputs(&a.artwork, "the artwork");
    inputs.extend(a.env.iter().map(|p| Input::new(p, "the environment map")));
    inputs.extend(a.lights.iter().map(|p| Input::new(p, "the light list")));
    inputs.extend(a.scene.iter().map(|p| Input::new(p, "the scene")));
    crate::guard::outputs(&[&a.output], &inputs)?;
    let file = RtiFile::load(&a.artwork)?;
    let (w, h) = (file.rti.width(), file.rti.height());
    vitrine::limits::check(
        format!("{} ({w}x{h})", a.artwork.display()),
        vitrine::limits::relit_bytes(w, h),
        "relight a smaller RTI",
    )?;
    if let Some(light) = a.light {
        return point_light(a, &file, light, out);
    }
    let (relit, k, capture_lux, capture_known) = match &a.scene {
        Some(path) => {
            let scene = crate::scene::load_scene(path, None)?;
            crate::guard::outputs(&[&a.output], &vitrine::output::scene_inputs(&scene))?;
            crate::guard::grid(a.lighting.map_height, a.lighting.env_grid)?;
            let ov = pipeline::Overrides {
                sh_order: Some(a.sh_order as usize),
                capture_lux: a.capture_lux,
                exposure: Some(exposure),
                ..a.lighting.overrides()
            };
            let settings =
                pipeline::Settings::resolve(&scene, &file.rti, file.sidecar.encoding, &ov)?;
            let want = Want { image: true, ..Want::default() };
            let lit =
                pipeline::light_preset(&scene, a.preset.as_deref(), &file.rti, &settings, &want)?;
            let relit = lit.relit.context("the pipeline returned no image")?;
            (relit, lit.k, settings.capture_lux, settings.capture_lux_known)
        }
        None => {
            let (relit, e_c) = environment(a, &file)?;
            (relit, 1, e_c, a.capture_lux.is_some())
        }
    };
    let (w, h) = (relit.width, relit.height);
    write(&relit, out, a, exposure, capture_lux)?;
    eprintln!(
        "wrote {} ({w}x{h}, {}, {k}x{k} grid{}): {:.2} on the artwork's centre against {} for the capture{}, exposure x{:.4}",
        a.output.display(),
        relit.method.name(),
        if relit.lights_per_node > 0 {
            let auto = match a.lighting.auto_de95() {
                Some(b) if relit.method == relight::Method::PerLight => {
                    format!(" (chosen for ΔE95 ≤ {b})")
                }
                _ => String::new(),
            };
            format!(", {} lights{auto}", relit.lights_per_node)
        } else {
            String::new()
        },
        relit.centre_ratio * capture_lux,
        capture_lux,
        if capture_known { "" } else { " (unknown: set capture.illuminance_lux or --capture-lux)" },
        relit.exposure_factor(exposure, capture_lux)
    );
    Ok(())
}

fn write(relit: &Relit, out: Out, a: &RelightArgs, exposure: Exposure, e_c: f64) -> Result<()> {
    let (w, h) = (relit.width, relit.height);
    match out {
        Out::Exr => imageio::write_exr(&a.output, w, h, &relit.linear)?,
        Out::Png => {
            let rgba = relit.display(exposure, e_c);
            let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
            imageio::write_png(&a.output, w, h, &rgb)?;
        }
    }
    Ok(())
}

/// A map or a light list: one environment at the artwork, options from the flags.
fn environment(a: &RelightArgs, file: &RtiFile) -> Result<(Relit, f64)> {
    let normal = a.normal.unwrap_or(DVec3::NEG_Z);
    let frame = ArtworkFrame::facing(normal, DVec3::Y)
        .or_else(|| ArtworkFrame::facing(normal, DVec3::NEG_Z))
        .context("--normal: must be a non-zero direction")?;
    let mut capture_width = None;
    let env = match (&a.env, &a.lights) {
        (Some(path), _) => {
            let map = vitrine::envmap::read_map(path)?;
            capture_width = map.meta.capture_width_rad;
            Environment::Map(map)
        }
        (None, Some(path)) => Environment::Lights(vitrine::sampling::LightSet::read(path)?.lights),
        (None, None) => bail!("relight needs exactly one of --light, --env, --lights or --scene"),
    };
    let l = &a.lighting;
    let method = l.method.unwrap_or(match env {
        Environment::Lights(_) => relight::Method::Lights,
        Environment::Map(_) => pipeline::default_method(&file.rti),
    });
    let e_c = a.capture_lux.unwrap_or(1.0);
    let opts = relight::Options {
        method,
        count: l.count(),
        sampler: l.sampler,
        min_angle_rad: l.min_angle.map(f64::to_radians).or(capture_width).unwrap_or(0.0),
        encoding: l.encoding.unwrap_or(file.sidecar.encoding),
        capture_lux: e_c,
        rotate_rad: a.rotate.unwrap_or(0.0).to_radians(),
        sh_order: a.sh_order as usize,
        auto_de95: l.auto_de95(),
    };
    Ok((relight::relight(&file.rti, &[env], &frame, &opts)?, e_c))
}

/// `--light`: one distant point light, as RTIViewer shows it.
fn point_light(a: &RelightArgs, file: &RtiFile, light: Vec3, out: Out) -> Result<()> {
    let encoding = a.lighting.encoding.unwrap_or(file.sidecar.encoding);
    let (w, h) = (file.rti.width(), file.rti.height());
    match out {
        Out::Png => {
            let pl = PointLight::new(&file.rti, light, a.decode);
            imageio::write_png(&a.output, w, h, &pl.image_display(encoding))?;
        }
        Out::Exr => {
            let pl = PointLight::new(&file.rti, light, Decode::Exact);
            imageio::write_exr(&a.output, w, h, &pl.image_linear(encoding))?;
        }
    }
    eprintln!(
        "wrote {} ({w}x{h}, light {:.3},{:.3},{:.3})",
        a.output.display(),
        light.x,
        light.y,
        light.z
    );
    Ok(())
}
