//! The recommendation: from every environment's rows, the setting to use for stills and
//! exports (the fastest invisible one) and for a live preview (the least visible within a
//! frame budget).

use super::{EnvReport, Recommendation, Row, INVISIBLE_DE};

/// Settings the per-environment summary and the recommendation choose from: the
/// artwork's own rows of the sweeps that run at a single point.
pub(super) fn candidates<'a>(rows: &'a [Row], artwork: &'a str) -> impl Iterator<Item = &'a Row> {
    rows.iter().filter(move |r| r.model == artwork && !r.curve.starts_with("grid"))
}

/// "under all 25 environments", or "under its one environment".
fn under_all(n: usize) -> String {
    if n == 1 {
        "under its one environment".into()
    } else {
        format!("under all {n} environments")
    }
}

/// The setting to choose. Without a budget: the fastest with ΔE95 < 1 under every
/// environment (else the one with the smallest worst ΔE95). With `max_frame_ms`: among the
/// settings within it under every environment, those invisible under every one (worst
/// ΔE95 < [`INVISIBLE_DE`]) first, and of them (else of all within it) the one with the
/// smallest mean ΔE95 (the worst is often one environment's, shared by every fast
/// setting), the faster on a tie. With `gpu` (the adapter a GPU timed the `per-light`
/// rows on, [`super::ReportOptions::gpu`]) the live budget reads their GPU frame, as the
/// app draws per-light there; the other methods keep the CPU's time.
pub(super) fn recommend(
    envs: &[EnvReport],
    artwork: &str,
    max_frame_ms: Option<f64>,
    gpu: Option<&str>,
) -> Recommendation {
    use std::collections::BTreeMap;
    // setting -> (worst ΔE95, worst frame ms, environments seen, summed ΔE95)
    let mut by: BTreeMap<String, (f64, f64, usize, f64)> = BTreeMap::new();
    for e in envs {
        for r in candidates(&e.rows, artwork) {
            let key = format!("{} {}", r.method, r.setting);
            let v = by.entry(key).or_insert((0.0, 0.0, 0, 0.0));
            v.0 = v.0.max(r.errors.de95);
            let frame_ms = match (max_frame_ms, gpu) {
                (Some(_), Some(_)) => r.gpu_frame_ms.unwrap_or(r.frame_ms),
                _ => r.frame_ms,
            };
            v.1 = v.1.max(frame_ms);
            v.2 += 1;
            v.3 += r.errors.de95;
        }
    }
    let n = envs.len();
    // Map sizes differ between environments; a setting must have run everywhere.
    let all: Vec<_> = by.into_iter().filter(|(_, v)| v.2 == n).collect();
    let pick = |k: &String, v: &(f64, f64, usize, f64), why: String| Recommendation {
        setting: Some(k.clone()),
        worst_de95: v.0,
        worst_frame_ms: v.1,
        why,
    };
    let none = |why: &str| Recommendation {
        setting: None,
        worst_de95: f64::NAN,
        worst_frame_ms: f64::NAN,
        why: why.into(),
    };
    let device = match gpu {
        Some(g) => format!("on the GPU ({g}) for per-light, this CPU for the rest"),
        None => "on this CPU".to_string(),
    };
    if let Some(budget) = max_frame_ms {
        let within: Vec<_> = all.iter().filter(|(_, v)| v.1 <= budget).collect();
        let invisible: Vec<_> =
            within.iter().copied().filter(|(_, v)| v.0 < INVISIBLE_DE).collect();
        let pool = if invisible.is_empty() { &within } else { &invisible };
        let least =
            pool.iter().min_by(|a, b| a.1 .3.total_cmp(&b.1 .3).then(a.1 .1.total_cmp(&b.1 .1)));
        return match least {
            Some((k, v)) if !invisible.is_empty() => pick(
                k,
                v,
                format!(
                    "of the {} within {budget:.0} ms a frame {device} {}, {} invisible under every one (worst ΔE95 < {INVISIBLE_DE}); this is the least visible of those on average (mean ΔE95 {:.2}, worst {:.2}, at most {:.1} ms)",
                    crate::units::plural(within.len(), "setting", "settings"),
                    under_all(n),
                    match invisible.len() {
                        1 => "1 is".to_string(),
                        k => format!("{k} are"),
                    },
                    v.3 / n as f64,
                    v.0,
                    v.1
                ),
            ),
            Some((k, v)) => pick(
                k,
                v,
                format!(
                    "none of the {} within {budget:.0} ms a frame {device} is invisible {}; this is the least visible on average (mean ΔE95 {:.2}, worst {:.2}, at most {:.1} ms)",
                    crate::units::plural(within.len(), "setting", "settings"),
                    under_all(n),
                    v.3 / n as f64,
                    v.0,
                    v.1
                ),
            ),
            None => none("no setting keeps within the frame budget under every environment"),
        };
    }
    let invisible =
        all.iter().filter(|(_, v)| v.0 < INVISIBLE_DE).min_by(|a, b| a.1 .1.total_cmp(&b.1 .1));
    match invisible {
        Some((k, v)) => pick(
            k,
            v,
            format!(
                "the fastest setting whose ΔE95 stays below {INVISIBLE_DE} {} (worst {:.2}, at most {:.1} ms a frame on this machine)",
                under_all(n),
                v.0,
                v.1
            ),
        ),
        None => match all.iter().min_by(|a, b| a.1 .0.total_cmp(&b.1 .0)) {
            Some((k, v)) => pick(
                k,
                v,
                "no setting is invisible under every environment; this one has the smallest worst ΔE95".into(),
            ),
            None => none("no setting ran under every environment"),
        },
    }
}

/// The fastest of `artwork`'s candidate settings under one environment whose ΔE95 is below
/// [`INVISIBLE_DE`], as `method setting`.
pub(super) fn fastest_invisible(rows: &[Row], artwork: &str) -> Option<String> {
    candidates(rows, artwork)
        .filter(|r| r.errors.de95 < INVISIBLE_DE)
        .min_by(|a, b| a.frame_ms.total_cmp(&b.frame_ms))
        .map(|r| format!("{} {}", r.method, r.setting))
}
