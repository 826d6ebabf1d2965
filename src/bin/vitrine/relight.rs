//! `vitrine relight`: one point light, a map, a light list, or a scene through the one
//! lighting pipeline; `--gpu` makes the per-light image on the GPU.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use glam::{DVec3, Vec3};
use vitrine::imageio;
use vitrine::output::Input;
use vitrine::relight::frame::{ArtworkFrame, Hang};
use vitrine::relight::pipeline::{self, Want};
use vitrine::relight::{self, Environment, Exposure, Relit};
use vitrine::rti::eval::{Decode, PointLight};
use vitrine::rti::RtiFile;

use crate::args::{self, LightingArgs};

/// `vitrine relight`.
#[derive(clap::Args)]
pub struct RelightArgs {
    /// The artwork: a .ptm or .rti file, or a folder in Relight's web format (or its info.json).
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
    /// The scene's work the RTI is placed as, by its id (default: the first).
    #[arg(long = "artwork", value_name = "ID", requires = "scene")]
    artwork_id: Option<String>,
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
    /// Make the image on the GPU (--method per-light or reference): every light evaluated
    /// per pixel by a compute pass, the image the CPU makes.
    #[arg(long)]
    gpu: bool,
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

/// `--gpu` with a method it does not compute: a usage error (exit 2) naming the methods.
fn check_gpu(a: &RelightArgs) -> Result<()> {
    if !a.gpu || a.light.is_none() && a.lighting.method.is_some_and(relight::Method::is_per_light) {
        return Ok(());
    }
    let (what, fix) = match (a.light.is_some(), a.lighting.method) {
        (true, _) => ("--light".to_string(), "drop --gpu (a point light is one pass on the CPU)"),
        (false, Some(m)) => (format!("--method {}", m.name()), "pick one of those or drop --gpu"),
        (false, None) => ("the default method".to_string(), "add --method per-light or drop --gpu"),
    };
    Err(clap::Error::raw(
        clap::error::ErrorKind::ArgumentConflict,
        format!("--gpu computes --method per-light or reference, not {what}: {fix}\n"),
    )
    .into())
}

/// What `--gpu` relights: a scene's preset with its resolved settings, or one environment
/// (a map or a light list) with the flags' options.
#[cfg_attr(not(feature = "gpu"), allow(dead_code))] // built without the GPU, only refused
enum GpuJob<'a> {
    Scene {
        scene: &'a vitrine::scene::Scene,
        preset: Option<&'a str>,
        settings: &'a pipeline::Settings,
    },
    Environment {
        env: Environment,
        frame: ArtworkFrame,
        opts: &'a relight::Options,
    },
}

/// The per-light image of `job` on the GPU, as the CPU would make it: the nodes' lights
/// the CPU would evaluate (a scene through the pipeline on a one-pixel stand-in, whose CPU
/// image costs nothing), the linear image from `gpu::PerLightRelighter`. Returns it, K and
/// the adapter's name; errors name `--gpu` and the way back to the CPU.
#[cfg(feature = "gpu")]
fn relight_on_gpu(
    file: &RtiFile,
    artwork: &std::path::Path,
    job: GpuJob<'_>,
) -> Result<(Relit, usize, String)> {
    use anyhow::anyhow;
    use vitrine::gpu::{GpuContext, PerLightRelighter};
    let (grid, k, encoding, method) = match job {
        GpuJob::Scene { scene, preset, settings } => {
            let want = Want { image: false, nodes: true, ..Want::default() };
            let lit = pipeline::light_preset(scene, preset, &file.rti, settings, &want)?;
            let grid = relight::NodeLights {
                nodes: lit.node_lights,
                centre_rgb: lit.centre_rgb,
                lights_per_node: 0,
                centre_lights: Vec::new(),
            };
            (grid, lit.k, settings.encoding, settings.method)
        }
        GpuJob::Environment { env, frame, opts } => (
            relight::per_light_nodes(&file.rti, &[env], &frame, opts)?,
            1,
            opts.encoding,
            opts.method,
        ),
    };
    let one_line = |s: String| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let ctx = GpuContext::new().map_err(|e| {
        anyhow!("--gpu: {}; or drop --gpu to relight on the CPU", one_line(e.to_string()))
    })?;
    let gpu = PerLightRelighter::new(ctx, &file.rti).map_err(|e| {
        anyhow!(
            "--gpu: {}: {} (drop --gpu to relight on the CPU)",
            artwork.display(),
            one_line(e.to_string())
        )
    })?;
    let linear = gpu.linear(&grid.nodes, encoding).map_err(|e| {
        anyhow!(
            "--gpu: {} (fewer lights with --count, or drop --gpu to relight on the CPU)",
            one_line(e.to_string())
        )
    })?;
    Ok((grid.relit(&file.rti, linear, method), k, gpu.adapter().to_string()))
}

/// Built without the GPU paths: `--gpu` is refused.
#[cfg(not(feature = "gpu"))]
fn relight_on_gpu(
    _: &RtiFile,
    _: &std::path::Path,
    _: GpuJob<'_>,
) -> Result<(Relit, usize, String)> {
    bail!(
        "--gpu: this vitrine was built without the GPU paths (feature `gpu`): drop --gpu to \
         relight on the CPU"
    )
}

/// `vitrine relight`.
pub fn run(a: &RelightArgs) -> Result<()> {
    check_gpu(a)?;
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
    let mut adapter = None;
    // Whether the output was written on the way (band by band), not from a whole image.
    let mut written = false;
    // A scene's artwork is shown as it hangs; a bare map's or light list's as captured.
    let mut hang = Hang::UPRIGHT;
    let (relit, k, capture_lux, capture_known) = match &a.scene {
        Some(path) => {
            let scene = crate::scene::load_scene(path, None, a.artwork_id.as_deref())?;
            crate::guard::outputs(&[&a.output], &vitrine::output::scene_inputs(&scene))?;
            hang = Hang::of(&ArtworkFrame::of(&scene.artwork));
            crate::guard::grid(a.lighting.map_height, a.lighting.env_grid)?;
            let ov = pipeline::Overrides {
                sh_order: Some(a.sh_order as usize),
                capture_lux: a.capture_lux,
                exposure: Some(exposure),
                ..a.lighting.overrides()
            };
            let settings =
                pipeline::Settings::resolve(&scene, &file.rti, file.sidecar.encoding, &ov)?;
            let (relit, k) = if a.gpu {
                let job = GpuJob::Scene {
                    scene: &scene,
                    preset: a.preset.as_deref(),
                    settings: &settings,
                };
                let (relit, k, name) = relight_on_gpu(&file, &a.artwork, job)?;
                adapter = Some(name);
                (relit, k)
            } else {
                // The nodes' sums or lights, then the image written band by band.
                let want = Want { image: false, nodes: true, ..Want::default() };
                let mut lit = pipeline::light_preset(
                    &scene,
                    a.preset.as_deref(),
                    &file.rti,
                    &settings,
                    &want,
                )?;
                let prepared = lit.take_prepared(settings.method);
                let opts = settings.relight_options();
                written = true;
                (write_bands(a, out, &file.rti, &prepared, &opts, exposure, hang)?, lit.k)
            };
            (relit, k, settings.capture_lux, settings.capture_lux_known)
        }
        None if !a.gpu => {
            // Written band by band: the image is never held whole.
            let (relit, e_c) = environment_bands(a, &file, out, exposure)?;
            written = true;
            (relit, 1, e_c, a.capture_lux.is_some())
        }
        None => {
            let (relit, e_c, name) = environment(a, &file)?;
            adapter = name;
            (relit, 1, e_c, a.capture_lux.is_some())
        }
    };
    let relit = if written { relit } else { relit.hung(hang) };
    let (w, h) = (relit.width, relit.height);
    if !written {
        write(&relit, out, a, exposure, capture_lux)?;
    }
    eprintln!(
        "wrote {} ({w}x{h}{}, {}, {k}x{k} grid{}{}): the artwork's centre gets {} lx, against {} lx of the capture's light{}; the image is scaled ×{} for display{}",
        a.output.display(),
        if hang.is_upright() { String::new() } else { format!(" as it hangs, {}", hang.describe()) },
        relit.method.name(),
        if relit.lights_per_node > 0 {
            let auto = match a.lighting.auto_de95(relit.method) {
                Some(b) if relit.method == relight::Method::PerLight => {
                    format!(" (chosen for ΔE95 ≤ {b})")
                }
                _ => String::new(),
            };
            format!(", {}{auto}", vitrine::units::plural(relit.lights_per_node, "light", "lights"))
        } else {
            String::new()
        },
        adapter.map_or(String::new(), |n| format!(", on the GPU: {n}")),
        vitrine::scene::lux::figure(relit.centre_ratio() * capture_lux),
        vitrine::scene::lux::figure(capture_lux),
        if capture_known { "" } else { " (assumed: set capture.illuminance_lux or --capture-lux)" },
        sig(relit.exposure_factor(exposure, capture_lux)),
        match out {
            Out::Png => format!(
                "; colours {}",
                relit.cat(a.lighting.adapt.unwrap_or_default(), capture_lux).describe()
            ),
            Out::Exr => String::new(),
        }
    );
    Ok(())
}

/// `v` to four significant figures, no signed zero: 0.01234, 1.234, 1234.
fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{}", v.abs());
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{v:.digits$}")
}

fn write(relit: &Relit, out: Out, a: &RelightArgs, exposure: Exposure, e_c: f64) -> Result<()> {
    let (w, h) = (relit.width, relit.height);
    match out {
        Out::Exr => imageio::write_exr(&a.output, w, h, &relit.linear)?,
        Out::Png => {
            let rgba = relit.display(exposure, e_c, a.lighting.adapt.unwrap_or_default());
            let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
            imageio::write_png(&a.output, w, h, &rgb)?;
        }
    }
    Ok(())
}

/// [`environment`] without `--gpu`: the lights or sums made once, then the artwork relit
/// and encoded a band of rows at a time ([`write_bands`]), so that the peak memory is the
/// artwork's coefficients and one band. The `Relit` returned has the figures and no
/// pixels.
fn environment_bands(
    a: &RelightArgs,
    file: &RtiFile,
    out: Out,
    exposure: Exposure,
) -> Result<(Relit, f64)> {
    let (env, frame, opts) = environment_of(a, file)?;
    let prepared = relight::prepare(&file.rti, &[env], &frame, &opts)?;
    Ok((
        write_bands(a, out, &file.rti, &prepared, &opts, exposure, Hang::UPRIGHT)?,
        opts.capture_lux,
    ))
}

/// `rti` relit from `prepared` into `a.output` band by band: a display PNG, or linear
/// EXR.
fn write_bands(
    a: &RelightArgs,
    out: Out,
    rti: &vitrine::rti::Rti,
    prepared: &relight::Prepared,
    opts: &relight::Options,
    exposure: Exposure,
    hang: Hang,
) -> Result<Relit> {
    Ok(match out {
        Out::Png => prepared.write_png(
            &a.output,
            rti,
            opts,
            exposure,
            a.lighting.adapt.unwrap_or_default(),
            hang,
        )?,
        Out::Exr => prepared.write_exr(&a.output, rti, opts, hang)?,
    })
}

/// A map or a light list: one environment at the artwork, options from the flags; with
/// `--gpu` the image made on the GPU, whose adapter is named.
fn environment(a: &RelightArgs, file: &RtiFile) -> Result<(Relit, f64, Option<String>)> {
    let (env, frame, opts) = environment_of(a, file)?;
    let e_c = opts.capture_lux;
    if a.gpu {
        let job = GpuJob::Environment { env, frame, opts: &opts };
        let (relit, _, name) = relight_on_gpu(file, &a.artwork, job)?;
        return Ok((relit, e_c, Some(name)));
    }
    Ok((relight::relight(&file.rti, &[env], &frame, &opts)?, e_c, None))
}

/// The environment, the artwork's frame and the method's options the flags give.
fn environment_of(
    a: &RelightArgs,
    file: &RtiFile,
) -> Result<(Environment, ArtworkFrame, relight::Options)> {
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
        count: l.count(method),
        sampler: l.sampler,
        min_angle_rad: l.min_angle.map(f64::to_radians).or(capture_width).unwrap_or(0.0),
        encoding: l.encoding.unwrap_or(file.sidecar.encoding),
        capture_lux: e_c,
        rotate_rad: a.rotate.unwrap_or(0.0).to_radians(),
        sh_order: a.sh_order as usize,
        auto_de95: l.auto_de95(method),
    };
    Ok((env, frame, opts))
}

/// `--light`: one distant point light, as RTIViewer shows it.
fn point_light(a: &RelightArgs, file: &RtiFile, light: Vec3, out: Out) -> Result<()> {
    let encoding = a.lighting.encoding.unwrap_or(file.sidecar.encoding);
    let (w, h) = (file.rti.width(), file.rti.height());
    // Band by band, as `environment_bands`: each pixel depends on its own bytes.
    let rows = (relight::BAND_PIXELS / w.max(1)).clamp(1, h.max(1));
    match out {
        Out::Png => imageio::write_png_bands(&a.output, w, h, |y0| {
            let band = file.rti.rows(y0, y0 + rows);
            Ok(PointLight::new(&band, light, a.decode).image_display(encoding))
        })?,
        Out::Exr => imageio::write_exr_bands(&a.output, w, h, rows, |y0, n| {
            let band = file.rti.rows(y0, y0 + n);
            Ok(PointLight::new(&band, light, Decode::Exact).image_linear(encoding))
        })?,
    }
    eprintln!(
        "wrote {} ({w}x{h}, lit from the direction ({:.3}, {:.3}, {:.3}) in the artwork's frame)",
        a.output.display(),
        light.x,
        light.y,
        light.z
    );
    Ok(())
}
