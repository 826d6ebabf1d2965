//! Captures and files: `fit`, `synth`.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Result};
use vitrine::rti::capture::Capture;
use vitrine::rti::fit::{fit as fit_capture, fmt_condition, FitOptions, Model};
use vitrine::rti::synth::{SynthCapture, SynthOptions};
use vitrine::rti::RtiError;

use crate::args;
use crate::report::bar;

/// `vitrine fit`.
#[derive(clap::Args)]
pub struct FitArgs {
    /// The capture's light positions (.lp); images are found beside it.
    capture: PathBuf,
    /// The model to fit.
    #[arg(long, value_parser = args::choice::<Model>())]
    model: Model,
    /// Output file: .ptm for PTM models, .rti for HSH; with --web, a folder.
    #[arg(short, long)]
    output: PathBuf,
    /// Write Relight's web format (info.json and plane_N.jpg, JPEG quality 95) into the
    /// folder OUTPUT, as relight-cli does, for OpenLIME to show (ptm-* and hsh4/hsh9).
    #[arg(long)]
    web: bool,
    /// Tikhonov regularisation, added to the squared singular values (e.g. 1e-3).
    #[arg(long, value_parser = args::positive)]
    ridge: Option<f64>,
    /// Fit in linear light (photographs decoded from sRGB first).
    #[arg(long)]
    linear: bool,
}

/// `vitrine synth`.
#[derive(clap::Args)]
pub struct SynthArgs {
    /// Output folder for the images, synth.lp and the ground truth.
    #[arg(short, long)]
    output: PathBuf,
    /// Lights of the capture.
    #[arg(long, default_value_t = 48, value_parser = args::at_least_one)]
    lights: usize,
    /// Image size WxH in pixels.
    #[arg(long, default_value = "256x256", value_parser = args::size)]
    size: (usize, usize),
    /// Seed of the random normals and albedo.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Fit a capture and save the RTI with its sidecar.
pub fn fit(a: &FitArgs) -> Result<()> {
    let want = a.model.extension();
    let ext = a.output.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    if a.web && matches!(ext.as_deref(), Some("ptm" | "rti" | "json")) {
        bail!(
            "{}: --web writes a folder (info.json and its planes); name a folder, not a .{} file",
            a.output.display(),
            ext.unwrap_or_default()
        );
    }
    if !a.web && !a.output.extension().is_some_and(|e| e.eq_ignore_ascii_case(want)) {
        bail!(
            "{}: model {} is written as .{want}; name the output accordingly",
            a.output.display(),
            a.model.name()
        );
    }
    let sidecar = if a.web {
        vitrine::rti::web::sidecar_path(&a.output)
    } else {
        vitrine::rti::Sidecar::path_for(&a.output)
    };
    if a.web {
        vitrine::output::check_folder_target(&a.output)?;
        vitrine::output::refuse_overlap(
            &[&a.output, &sidecar],
            &vitrine::output::capture_inputs(&a.capture),
        )?;
    } else {
        crate::guard::outputs(
            &[&a.output, &sidecar],
            &vitrine::output::capture_inputs(&a.capture),
        )?;
    }
    let entries = Capture::read_lp(&a.capture)?;
    let bar = bar(entries.len(), "{msg:>10} [{bar:40}] {pos}/{len} {eta}");
    bar.set_message("images");
    let cap = Capture::load(&a.capture, &|| bar.inc(1))?;
    bar.set_length(cap.height as u64);
    bar.set_position(0);
    bar.set_message("fitting");
    let opts = FitOptions { model: a.model, ridge: a.ridge, linear: a.linear };
    let (file, report) = fit_capture(&cap, &opts, &|done| bar.set_position(done as u64))
        .map_err(|e| fit_error(&a.capture, e))?;
    bar.finish_and_clear();
    eprintln!("condition number {}", fmt_condition(report.condition_number));
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    if a.web {
        let mut web = vitrine::rti::WebRti::from_rti(&file.rti)
            .map_err(|e| anyhow!("{}: {e}", a.output.display()))?;
        web.lights = cap.lights.clone();
        let out = vitrine::rti::RtiFile { rti: vitrine::rti::Rti::Web(web), sidecar: file.sidecar };
        out.save(&a.output)?;
        // The planes are JPEGs, as Relight writes them: the error of what was written.
        let written = vitrine::rti::RtiFile::load(&a.output)?;
        let rms = vitrine::rti::fit::rms_error(&written.rti, &cap, a.linear);
        eprintln!(
            "RMS fit error {:.2} levels (8-bit) over {} lights, {rms:.2} as written in JPEG \
             planes; wrote {} (info.json, planes, vitrine.json)",
            report.rms_error_levels,
            cap.lights.len(),
            a.output.display()
        );
        return Ok(());
    }
    file.save(&a.output)?;
    eprintln!(
        "RMS fit error {:.2} levels (8-bit) over {} lights; wrote {} and {}",
        report.rms_error_levels,
        cap.lights.len(),
        a.output.display(),
        sidecar.display()
    );
    Ok(())
}

/// A fit's error naming the capture it is about, where the library's says only "fit:".
fn fit_error(lp: &Path, e: RtiError) -> anyhow::Error {
    match e {
        RtiError::Fit(m) => anyhow!("{}: {m}", lp.display()),
        RtiError::Underdetermined(m) => anyhow!(
            "{}: {m}; use a capture with more varied lights, a model with fewer terms, or \
             regularise the fit (a ridge such as 1e-3: vitrine fit --ridge 1e-3)",
            lp.display()
        ),
        other => other.into(),
    }
}

/// Render and write a synthetic capture.
pub fn synth(a: &SynthArgs) -> Result<()> {
    vitrine::output::check_folder_target(&a.output)?;
    let (w, h) = a.size;
    let per_pixel = vitrine::limits::synth_bytes(1, 1, a.lights);
    let side = vitrine::limits::max_square_side(per_pixel);
    vitrine::limits::check(
        format!("--size {w}x{h} with --lights {}", a.lights),
        vitrine::limits::synth_bytes(w, h, a.lights),
        format!("give at most {side}x{side} pixels at {} lights", a.lights),
    )?;
    let opts = SynthOptions { width: w, height: h, lights: a.lights, seed: a.seed };
    SynthCapture::render(&opts).write(&a.output)?;
    eprintln!("wrote {} images, synth.lp and ground truth to {}", a.lights, a.output.display());
    Ok(())
}
