//! Writing a [`Report`]: `report.json`, `rows.csv` (one row per environment × method ×
//! setting), `stiff.csv`, one log-log plot of error against frame time per environment
//! (`plots/NAME.png` and `.svg`, plotters; `plots/NAME-de95.*` for ΔE95) and `summary.md`. The folder gains every file or
//! none.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::{EnvReport, Report, Row, INVISIBLE_DE, LIVE_FRAME_MS};
use crate::fsutil::FileError;

/// What can go wrong writing a report.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Creating a folder or writing a file failed.
    #[error(transparent)]
    File(#[from] FileError),
    /// plotters could not draw a plot.
    #[error("{path}: drawing the plot failed ({why})")]
    Plot {
        /// The plot's file.
        path: PathBuf,
        /// plotters' message.
        why: String,
    },
    /// The report could not be encoded as JSON (serde_json's message).
    #[error("{0}")]
    Encode(String),
}

/// A file-name-safe form of an environment's name.
pub fn slug(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' })
        .collect();
    s.split('-').filter(|p| !p.is_empty()).collect::<Vec<_>>().join("-")
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The header line of `rows.csv`: [`Row`]'s fields, the errors flattened.
pub const CSV_HEADER: &str = "environment,model,method,curve,setting,map,lights,grid,prep_ms,pixel_ns,frame_ms,rel_rmse,max_error,de95,de_mean,brightness_ratio,da,db,finite,gpu_frame_ms";

/// `rows.csv`: [`CSV_HEADER`], then one line per row of every environment.
pub fn rows_csv(report: &Report) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for e in &report.environments {
        for r in &e.rows {
            let x = &r.errors;
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{:.4},{:.3},{:.4},{:.6e},{:.6e},{:.4},{:.4},{:.6},{:.4},{:.4},{},{}",
                csv_field(&r.environment),
                r.model,
                r.method,
                csv_field(&r.curve),
                csv_field(&r.setting),
                r.map,
                r.lights,
                r.grid,
                r.prep_ms,
                r.pixel_ns,
                r.frame_ms,
                x.rel_rmse,
                x.max_error,
                x.de95,
                x.de_mean,
                x.brightness_ratio,
                x.da,
                x.db,
                x.finite,
                r.gpu_frame_ms.map_or(String::new(), |g| format!("{g:.4}"))
            );
        }
    }
    out
}

fn stiff_csv(report: &Report) -> String {
    let mut out = String::from("case,finite,error,bound,holds,what\n");
    for c in &report.stiff {
        let _ = writeln!(
            out,
            "{},{},{:.3e},{:.3e},{},{}",
            csv_field(&c.name),
            c.finite,
            c.error,
            c.bound,
            c.holds(),
            csv_field(&c.what)
        );
    }
    out
}

const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // Ubuntu Light, as bundled with egui (Ubuntu Font Licence); it always parses.
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// What a plot's y axis shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// Relative RMSE against reference, linear light.
    RelRmse,
    /// ΔE95 of the display images (invisible below [`INVISIBLE_DE`]).
    De95,
}

impl Measure {
    fn of(self, r: &Row) -> f64 {
        match self {
            Self::RelRmse => r.errors.rel_rmse.max(1e-7),
            Self::De95 => r.errors.de95.max(1e-3),
        }
    }
}

/// One plotted setting: frame time (ms), its error, its setting's words.
#[derive(Debug, Clone)]
struct Point {
    ms: f64,
    err: f64,
    setting: String,
}

/// Curves of one environment: `(label, points)`, the points sorted by time.
fn curves(rows: &[Row], m: Measure) -> Vec<(String, Vec<Point>)> {
    let mut out: Vec<(String, Vec<Point>)> = Vec::new();
    for r in rows {
        let label = if r.model.ends_with("-twin") {
            format!("{} (twin)", r.curve)
        } else {
            r.curve.clone()
        };
        let p = Point { ms: r.frame_ms.max(1e-4), err: m.of(r), setting: r.setting.clone() };
        match out.iter_mut().find(|c| c.0 == label) {
            Some(c) => c.1.push(p),
            None => out.push((label, vec![p])),
        }
    }
    for c in &mut out {
        c.1.sort_by(|a, b| a.ms.total_cmp(&b.ms).then(a.err.total_cmp(&b.err)));
    }
    out
}

/// Which of `points` (time, error), sorted by time, lie on the Pareto front: no point at
/// most as slow has an error as low. The front, in time order, only ever falls.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<bool> {
    let mut best = f64::INFINITY;
    points
        .iter()
        .map(|&(_, e)| {
            let on = e < best;
            best = best.min(e);
            on
        })
        .collect()
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    env: &EnvReport,
    m: Measure,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let cs = curves(&env.rows, m);
    let all = cs.iter().flat_map(|c| c.1.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in all {
        x0 = x0.min(p.ms);
        x1 = x1.max(p.ms);
        y0 = y0.min(p.err);
        y1 = y1.max(p.err);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (1e-3, 1.0, 1e-6, 1.0);
    }
    // The marks stay in view: the live budget, and ΔE95 = 1 on the ΔE plot.
    x0 = x0.min(LIVE_FRAME_MS);
    x1 = x1.max(LIVE_FRAME_MS);
    if m == Measure::De95 {
        y0 = y0.min(INVISIBLE_DE);
        y1 = y1.max(INVISIBLE_DE);
    }
    let (title, y_desc) = match m {
        Measure::RelRmse => ("relative RMSE", "relative RMSE against reference (linear light)"),
        Measure::De95 => ("ΔE95", "ΔE95 against reference (display images; invisible below 1)"),
    };
    let (xr, yr) = (x0 / 1.5..x1 * 1.5, y0 / 2.0..y1 * 2.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: {title} against frame time", env.name), (FONT, 26))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(xr.clone().log_scale(), yr.clone().log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("frame time, ms (light preparation + per-pixel work over the whole artwork)")
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()
        .map_err(e)?;
    let mark = RGBColor(120, 120, 128);
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(LIVE_FRAME_MS, yr.start), (LIVE_FRAME_MS, yr.end)],
            mark.stroke_width(2),
        )))
        .map_err(e)?;
    chart
        .draw_series(std::iter::once(Text::new(
            format!("live budget {LIVE_FRAME_MS:.0} ms"),
            (LIVE_FRAME_MS * 1.05, yr.end / 1.3),
            (FONT, 14).into_font().color(&mark),
        )))
        .map_err(e)?;
    if m == Measure::De95 {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(xr.start, INVISIBLE_DE), (xr.end, INVISIBLE_DE)],
                mark.stroke_width(2),
            )))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                "ΔE95 = 1: invisible below",
                (xr.start * 1.1, INVISIBLE_DE / 1.25),
                (FONT, 14).into_font().color(&mark),
            )))
            .map_err(e)?;
    }
    for (k, (label, pts)) in cs.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let front = pareto_front(&pts.iter().map(|p| (p.ms, p.err)).collect::<Vec<_>>());
        // The front as the curve; dominated settings (slower and no better) faint.
        let on: Vec<(f64, f64)> =
            pts.iter().zip(&front).filter(|(_, f)| **f).map(|(p, _)| (p.ms, p.err)).collect();
        chart
            .draw_series(LineSeries::new(on.iter().copied(), color.stroke_width(2)))
            .map_err(e)?
            .label(label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
        for (p, f) in pts.iter().zip(&front) {
            let c = if *f { color } else { color.mix(0.3) };
            chart
                .draw_series(std::iter::once(Circle::new((p.ms, p.err), 4, c.filled())))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    p.setting.clone(),
                    (p.ms * 1.04, p.err * 1.04),
                    (FONT, 11).into_font().color(&c),
                )))
                .map_err(e)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}

/// A plot of one environment, `m` against frame time, as PNG bytes (RGB) and SVG text:
/// each method's Pareto front (dominated settings faint), every point labelled with its
/// setting, the live budget marked (and ΔE95 = 1 on the ΔE plot).
pub fn plot_of(env: &EnvReport, m: Measure) -> Result<(Vec<u8>, String), String> {
    register_font();
    let (w, h) = (1400u32, 900u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    draw(BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area(), env, m)?;
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area(), env, m)?;
    let png = crate::imageio::png_bytes(w as usize, h as usize, &rgb).map_err(|e| e.to_string())?;
    Ok((png, svg))
}

/// The plot of one environment's relative RMSE against frame time ([`plot_of`]).
pub fn plot(env: &EnvReport) -> Result<(Vec<u8>, String), String> {
    plot_of(env, Measure::RelRmse)
}

fn f2(x: f64) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{x:.2}")
    }
}

/// The claim over every environment, in plain words, from the measured figures.
pub fn plain_words(report: &Report) -> String {
    let diagnoses: Vec<(&str, &super::HshDiagnosis)> = report
        .environments
        .iter()
        .filter_map(|e| e.hsh.as_ref().map(|d| (e.name.as_str(), d)))
        .collect();
    let n = diagnoses.len();
    if n == 0 {
        return String::new();
    }
    let truncation: Vec<&str> = diagnoses
        .iter()
        .filter(|(_, d)| {
            d.de95_sh[0] >= INVISIBLE_DE && d.de95_sh[0] - d.de95_direct > 0.5 * d.de95_sh[0]
        })
        .map(|(n, _)| *n)
        .collect();
    let horizon: Vec<&str> = diagnoses
        .iter()
        .filter(|(_, d)| {
            d.de95_direct >= INVISIBLE_DE && d.de95_direct_no_horizon < 0.5 * d.de95_direct
        })
        .map(|(n, _)| *n)
        .collect();
    let norm = &report.normalisation;
    let norm_words = if (norm.brightness_ratio - 1.0).abs() < 0.01 {
        format!(
            "normalisation is not the cause (on a map order-3 SH represents exactly, the SH route is within {:.2} % of the direct projection's brightness, relative RMSE {:.1e})",
            (norm.brightness_ratio - 1.0).abs() * 100.0,
            norm.rel_rmse
        )
    } else {
        format!(
            "normalisation is suspect (on a map order-3 SH represents exactly, the SH route is {:+.1} % off the direct projection's brightness)",
            (norm.brightness_ratio - 1.0) * 100.0
        )
    };
    let (lo, hi) = diagnoses.iter().fold((f64::MAX, f64::MIN), |(lo, hi), (_, d)| {
        (lo.min(d.hsh_over_ptm_brightness), hi.max(d.hsh_over_ptm_brightness))
    });
    // The sum methods' brightness against `reference`, for the sRGB decode's share.
    let sums: Vec<f64> = report
        .environments
        .iter()
        .flat_map(|e| {
            e.claim.iter().filter(|c| c.label == "PTM moments").map(|c| c.errors.brightness_ratio)
        })
        .collect();
    let dark = sums.iter().fold(f64::MAX, |m, v| m.min(*v));
    let list = |v: &[&str]| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    let trunc_words = if truncation.is_empty() {
        "truncating the map to order-3 SH is not most of HSH's error under any of them".to_string()
    } else {
        format!(
            "truncating the map to order-3 SH is most of HSH's error under {} of them ({}): the SH of a bright, small source rings, and order 5 removes most of it",
            truncation.len(),
            list(&truncation)
        )
    };
    let horizon_words = if horizon.is_empty() {
        "light near the horizon is not most of what remains under any".to_string()
    } else {
        format!(
            "the basis near the horizon is most of what remains under {} ({})",
            horizon.len(),
            list(&horizon)
        )
    };
    let srgb_words = if report.encoding == crate::rti::Encoding::Srgb {
        format!(
            " The larger error of every sum-based method here (PTM and HSH alike) is the sRGB decode of a sum: \
             the file is sRGB-encoded, `reference` decodes each light, the sums decode their total, and the \
             decode is convex, so sums come out dark (down to {:.0} % of the reference's brightness for \
             `moments`) wherever light arrives from many directions at once.",
            dark * 100.0
        )
    } else {
        String::new()
    };
    format!(
        "**In plain words.** Over {n} environments: {trunc_words}; {horizon_words}; {norm_words}; \
         and the HSH surface itself is about as bright as the PTM's ({:+.1} to {:+.1} %).{srgb_words}",
        (lo - 1.0) * 100.0,
        (hi - 1.0) * 100.0
    )
}

/// The asked count of a fixed `per-light` row (`N=256, median cut`).
fn asked_count(r: &Row) -> Option<usize> {
    r.setting.strip_prefix("N=")?.split(',').next()?.trim().parse().ok()
}

/// A fixed count and its ΔE95 as the adaptive table gives them: `256 (0.48)`.
fn fixed_cell(r: Option<&Row>) -> String {
    r.map_or("none".into(), |r| {
        format!("{} ({})", asked_count(r).map_or("?".into(), |n| n.to_string()), f2(r.errors.de95))
    })
}

/// The adaptive light count against the fixed-N sweep, environment by environment: the
/// count each budget chose and its measured ΔE95 beside the smallest fixed count that was
/// invisible there and the smallest within the budget.
pub fn auto_section(report: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## The adaptive light count (`--count auto`)\n");
    let _ = writeln!(
        s,
        "`per-light` chose its light count per environment (powers of two from {} up to {}): \
         the smallest whose ΔE00 at the 97.5th percentile of an {side} × {side} grid of the \
         artwork, against `reference` itself, is within the budget by {:.2}. Its ΔE95 here is \
         measured on the evaluation grid, as every row's; the fixed counts are the `per-light` \
         sweep's (median cut, no merge).\n",
        crate::relight::adaptive::MIN_COUNT,
        crate::relight::adaptive::DEFAULT_MAX_COUNT,
        crate::relight::adaptive::SAFETY_MARGIN_DE,
        side = crate::relight::adaptive::ESTIMATE_SIDE,
    );
    let _ = writeln!(
        s,
        "| environment | budget | lights chosen | its ΔE95 | within (measured / estimated) | choice ms | smallest fixed N invisible (ΔE95) | smallest fixed N within the budget (ΔE95) |\n|---|---|---|---|---|---|---|---|"
    );
    let yes = |b: bool| if b { "yes" } else { "**no**" };
    for e in &report.environments {
        let fixed: Vec<&Row> = e
            .rows
            .iter()
            .filter(|r| r.model == report.artwork_model && r.curve == "per-light")
            .collect();
        let invisible = fixed.iter().copied().find(|r| r.errors.de95 < INVISIBLE_DE);
        for a in &e.auto {
            let within = fixed.iter().copied().find(|r| r.errors.de95 <= a.budget_de95);
            let _ = writeln!(
                s,
                "| {} | {} | {} ({} asked) | {} | {} / {} | {:.1} | {} | {} |",
                e.name,
                a.budget_de95,
                a.lights,
                a.count,
                f2(a.de95),
                yes(a.de95 <= a.budget_de95),
                yes(a.within_budget),
                a.choice_ms,
                fixed_cell(invisible),
                fixed_cell(within)
            );
        }
    }
    for budget in super::AUTO_BUDGETS_DE95 {
        let autos: Vec<&super::AutoChoice> = report
            .environments
            .iter()
            .flat_map(|e| e.auto.iter().filter(|a| a.budget_de95 == budget))
            .collect();
        let n = autos.len();
        let measured = autos.iter().filter(|a| a.de95 <= budget).count();
        let estimated = autos.iter().filter(|a| a.within_budget).count();
        let over = autos.iter().filter(|a| a.within_budget && a.de95 > budget).count();
        let (lo, hi) =
            autos.iter().fold((usize::MAX, 0), |(lo, hi), a| (lo.min(a.lights), hi.max(a.lights)));
        let _ = writeln!(
            s,
            "\n- Budget {budget}: the choice expected to be within it under {estimated} of {n} environments and was under {measured} (over it where it expected to be within: {over}); {} to {} lights.",
            if n == 0 { 0 } else { lo },
            hi
        );
    }
    s
}

/// The markdown summary.
pub fn summary(report: &Report, plots: &[(String, String)]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Vitrine report: {}\n", report.artwork);
    let _ = writeln!(
        s,
        "Artwork {}×{} px ({} encoding), errors measured on an evaluation grid of {}×{} px; \
         every method against `reference` (every texel of the map a light through `per-light`) \
         at one exposure (the reference's centre shown at the capture's level). Times: medians \
         on {}; frame time = light preparation + the per-pixel work scaled to the whole artwork; \
         the per-pixel work of the {} settings within {} live frames was timed again in {} \
         rounds interleaved across the environments ({:.1} s; medians), so that a slow second \
         of this shared machine cannot decide the live budget. ΔE95 is the 95th percentile of \
         CIEDE2000 on the display image; below {INVISIBLE_DE} the difference is invisible. \
         Report took {:.1} s.\n",
        report.artwork_size[0],
        report.artwork_size[1],
        report.encoding.words(),
        report.evaluated_size[0],
        report.evaluated_size[1],
        report.machine,
        report.retiming.rows,
        super::RETIME_WITHIN_BUDGETS,
        report.retiming.rounds,
        report.retiming.seconds,
        report.total_s
    );
    let (live, still) = (&report.live, &report.recommendation);
    let _ = writeln!(s, "## The setting the app should default to\n");
    let _ = writeln!(
        s,
        "- Live preview: **{}**: {}.\n- Stills and exports: **{}**: {}.\n",
        live.setting.as_deref().unwrap_or("none"),
        live.why,
        still.setting.as_deref().unwrap_or("none"),
        still.why
    );
    let _ = writeln!(s, "## Fastest invisible setting per environment\n");
    let _ = writeln!(s, "| environment | fastest with ΔE95 < 1 | its frame ms | its ΔE95 | reference ms | report s |\n|---|---|---|---|---|---|");
    for e in &report.environments {
        let best = e.fastest_invisible.as_deref().and_then(|b| {
            e.rows.iter().find(|r| {
                format!("{} {}", r.method, r.setting) == b && r.model == report.artwork_model
            })
        });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.0} | {:.1} |",
            e.name,
            e.fastest_invisible.as_deref().unwrap_or("none"),
            best.map_or("–".into(), |b| format!("{:.2}", b.frame_ms)),
            best.map_or("–".into(), |b| f2(b.errors.de95)),
            e.reference_ms,
            e.elapsed_s
        );
    }
    let _ = writeln!(s, "\n{}", auto_section(report));
    let _ = writeln!(s, "\n## The paper's HSH claim\n");
    let _ = writeln!(
        s,
        "Ludwig & Meyer report that HSH performs poorly under environment maps (too bright, wrong colour). \
         The artwork is {}; its twin in the other family ({}) is fitted to the artwork's renderings at {} light directions ({}), \
         condition number {:.1}, RMS {:.2} levels. Each row is against its own model's reference.\n",
        match report.artwork_model {
            "ptm" => "a PTM",
            "hsh" => "an HSH",
            _ => "a Relight web-format RTI",
        },
        report.twin.model,
        report.twin.lights,
        report.twin.lights_from,
        report.twin.condition_number,
        report.twin.rms_error_levels
    );
    let _ = writeln!(s, "{}\n", plain_words(report));
    for e in &report.environments {
        let _ = writeln!(s, "### {}\n", e.name);
        let _ = writeln!(
            s,
            "| method | brightness ratio | mean Δa* | mean Δb* | ΔE95 |\n|---|---|---|---|---|"
        );
        for c in &e.claim {
            let x = &c.errors;
            let _ = writeln!(
                s,
                "| {} | {:.3} | {} | {} | {} |",
                c.label,
                x.brightness_ratio,
                crate::scene::lux::signed(x.da, 2),
                crate::scene::lux::signed(x.db, 2),
                f2(x.de95)
            );
        }
        if let Some(d) = &e.hsh {
            let _ = writeln!(s, "\n{}\n", d.verdict);
        }
    }
    let _ = writeln!(s, "## Model error: the synthetic capture\n");
    let _ = writeln!(
        s,
        "A synthetic capture (`vitrine synth`, {n}×{n} px, 48 dome lights 15–80°, a glossy patch and cast shadows) \
         fitted as PTM and HSH, relit under each map (halved to {mh} texels high) and compared with the surface's true \
         rendering under the same map. `reference` against the truth is all model error (what the fit loses); a \
         method against `reference` is what the method loses.\n",
        n = super::twin::SYNTH_SIDE,
        mh = super::twin::SYNTH_MAP_HEIGHT
    );
    let _ = writeln!(s, "| environment | model | method | rel. RMSE vs truth | ΔE95 vs truth | rel. RMSE vs reference | ΔE95 vs reference |\n|---|---|---|---|---|---|---|");
    for e in &report.environments {
        for r in &e.synthetic {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.4} | {} | {:.2e} | {} |",
                e.name,
                r.model,
                r.method,
                r.vs_truth.rel_rmse,
                f2(r.vs_truth.de95),
                r.vs_reference.rel_rmse,
                f2(r.vs_reference.de95)
            );
        }
    }
    let _ = writeln!(s, "\n## Stiff and extreme cases\n");
    let _ = writeln!(
        s,
        "| case | finite | error | bound | holds | measured as |\n|---|---|---|---|---|---|"
    );
    for c in &report.stiff {
        let _ = writeln!(
            s,
            "| {} | {} | {:.2e} | {:.0e} | {} | {} |",
            c.name,
            c.finite,
            c.error,
            c.bound,
            if c.holds() { "yes" } else { "**no**" },
            c.what
        );
    }
    let _ = writeln!(s, "\n## What each scene let the pipeline leave out\n");
    let _ = writeln!(
        s,
        "| scene | texels visited | raster ms (whole sphere) | fixtures skipped | beams missing every node | bounce patches (ms without) | grid needed | grid prep 3×3 / 1×1 ms | grid raster ms: anew / parts kept / one moved |\n|---|---|---|---|---|---|---|---|---|"
    );
    let list = |v: &[String]| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    for e in &report.environments {
        if let Some(k) = &e.skipped {
            let _ = writeln!(
                s,
                "| {} | {} of {} | {:.1} ({:.1}) | {} | {} | {} ({:.1}) | {}×{} | {:.1} / {:.1} | {:.2} / {:.2} / {} |",
                e.name,
                k.texels_visited,
                k.texels_total,
                k.raster_ms,
                k.raster_whole_sphere_ms,
                list(&k.fixtures_skipped),
                list(&k.beams_missing_nodes),
                k.bounce_patches,
                k.raster_no_bounce_ms,
                k.grid_needed,
                k.grid_needed,
                k.grid3_prep_ms,
                k.grid1_prep_ms,
                k.grid_raster_ms,
                k.grid_raster_kept_ms,
                k.grid_raster_moved_ms.map_or("no track light".into(), |m| format!("{m:.2}"))
            );
        }
    }
    let _ = writeln!(s, "\n## Plots\n");
    for (name, file) in plots {
        let _ = writeln!(s, "- [{name}]({file})");
    }
    let _ = writeln!(s, "\nAll rows: `rows.csv`; everything: `report.json`.");
    s
}

/// The files [`write()`] puts in its folder for environments of these names, relative to
/// it: `report.json`, `rows.csv`, `stiff.csv`, `summary.md` and `plots/NAME.png`, `.svg`
/// (relative RMSE) and `plots/NAME-de95.png`, `.svg` (ΔE95).
pub fn file_names<'a>(environments: impl IntoIterator<Item = &'a str>) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> =
        ["report.json", "rows.csv", "stiff.csv", "summary.md"].iter().map(PathBuf::from).collect();
    for e in environments {
        for suffix in ["", "-de95"] {
            let base = format!("plots/{}{suffix}", slug(e));
            v.push(PathBuf::from(format!("{base}.png")));
            v.push(PathBuf::from(format!("{base}.svg")));
        }
    }
    v
}

/// Write every file of the report into `dir`, all or none ([`crate::output::Staged`]: a new
/// folder appears only whole, an existing one gains every file or none); returns the paths
/// written.
pub fn write(report: &Report, dir: &Path) -> Result<Vec<PathBuf>, OutputError> {
    write_guarded(report, dir, Vec::new())
}

/// [`write()`], refusing to write over any of `inputs` (the artwork, maps and scenes the
/// report read, where one lies in `dir` under a name the report writes).
pub fn write_guarded(
    report: &Report,
    dir: &Path,
    inputs: Vec<crate::output::Input>,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut staged = crate::output::Staged::folder(dir)?.guard(inputs);
    let mut written = Vec::new();
    let mut put = |name: &str, bytes: &[u8]| -> Result<(), OutputError> {
        written.push(staged.add(Path::new(name), bytes)?);
        Ok(())
    };
    let json = serde_json::to_vec_pretty(report).map_err(|e| OutputError::Encode(e.to_string()))?;
    put("report.json", &json)?;
    put("rows.csv", rows_csv(report).as_bytes())?;
    put("stiff.csv", stiff_csv(report).as_bytes())?;
    let mut plots = Vec::new();
    for e in &report.environments {
        for (m, suffix, what) in
            [(Measure::RelRmse, "", "relative RMSE"), (Measure::De95, "-de95", "ΔE95")]
        {
            let base = format!("plots/{}{suffix}", slug(&e.name));
            let (png, svg) = plot_of(e, m)
                .map_err(|why| OutputError::Plot { path: dir.join(format!("{base}.png")), why })?;
            put(&format!("{base}.png"), &png)?;
            put(&format!("{base}.svg"), svg.as_bytes())?;
            plots.push((format!("{}, {what}", e.name), format!("{base}.png")));
        }
    }
    put("summary.md", summary(report, &plots).as_bytes())?;
    staged.commit()?;
    Ok(written)
}

#[cfg(test)]
mod plot_tests {
    use super::pareto_front;

    #[test]
    fn the_front_keeps_each_setting_no_faster_one_beats() {
        // By time: 1 ms at 0.5, 2 ms at 0.6 (dominated), 3 ms at 0.2, 4 ms at 0.2 (ties are
        // no better), 5 ms at 0.1.
        let pts = [(1.0, 0.5), (2.0, 0.6), (3.0, 0.2), (4.0, 0.2), (5.0, 0.1)];
        assert_eq!(pareto_front(&pts), [true, false, true, false, true]);
        assert!(pareto_front(&[]).is_empty());
    }
}
