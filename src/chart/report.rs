//! What a chart writes: the CSV of every run, the markdown summary of the cheapest run per
//! error band, and the work–precision and error-against-modes charts.

use super::cases::{DP_RTOLS, Setting, lines, model_name};
use super::measure::{Measured, Row};
use crate::plot::{Chart, Series};
use quasiflex_runtime::{ModelKind, MotionKind};
use std::fmt::Write as _;
use std::path::Path;

/// What the chart's columns, tables and axes measure, by the body's motion kind.
pub struct Labels {
    /// The attitude error in running text: `θ` in the plane, `attitude` in space.
    pub attitude: &'static str,
    /// The attitude error where it is tabled: `θ`; in space the angle of the rotation between
    /// the run's attitude and the reference's.
    pub attitude_what: &'static str,
    /// What the `modes` column counts, in a run's description (`4 modes`, `18 coordinates`).
    pub modes: &'static str,
    /// The tip deflection whose error is charted.
    pub tip: &'static str,
    /// The error-against-modes chart's x axis.
    pub mode_axis: String,
}

impl Labels {
    /// The labels for a body of `motion` whose charted variants and reference are `(elastic
    /// coordinates, registry name)`; the mode axis names their counts.
    pub fn new(motion: MotionKind, variants: &[(usize, &str)], reference: (usize, &str)) -> Self {
        match motion {
            MotionKind::Planar => Labels {
                attitude: "θ",
                attitude_what: "θ",
                modes: "modes",
                tip: "tip-deflection",
                mode_axis: format!(
                    "number of modes ({}; reference: {} modes, full model)",
                    counts(&variants.iter().map(|v| v.0).collect::<Vec<_>>()),
                    reference.0
                ),
            },
            MotionKind::Spatial => Labels {
                attitude: "attitude",
                attitude_what: "rotation angle between attitudes",
                modes: "coordinates",
                tip: "tip-deflection (first appendage's end, along its first field)",
                // A variant sets every field's count (torsion too), so its coordinate count is
                // not a multiple of the declaration's: name each.
                mode_axis: format!(
                    "elastic coordinates ({}; reference: {}: {}, full model)",
                    variants
                        .iter()
                        .map(|(n, name)| format!("{name}: {n}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    reference.1,
                    reference.0
                ),
            },
        }
    }
}

pub fn write_csv(path: &Path, rows: &[Row]) -> anyhow::Result<()> {
    // Built in memory and written with a rename: never a half-written CSV.
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "method",
        "integrator",
        "setting",
        "modes",
        "body",
        "tip_error_m",
        "tip_error_rel",
        "tip_error_same_modes_m",
        "attitude_error_rad",
        "attitude_error_same_modes_rad",
        "wall_s",
        "rhs_evals",
        "steps",
        "status",
        "reason",
    ])?;
    for r in rows {
        let head = [
            model_name(r.case.model).to_string(),
            r.case.integrator.to_string(),
            format!("{:e}", r.case.setting),
            r.modes.to_string(),
            r.body.to_string(),
        ];
        let tail: Vec<String> = match &r.result {
            Ok(m) => vec![
                format!("{:.6e}", m.tip_err),
                format!("{:.6e}", m.tip_rel),
                format!("{:.6e}", m.tip_err_same),
                format!("{:.6e}", m.theta_err),
                format!("{:.6e}", m.theta_err_same),
                format!("{:.6e}", m.wall),
                m.rhs.to_string(),
                m.steps.to_string(),
                "ok".into(),
                String::new(),
            ],
            Err(e) => {
                let mut v = vec![String::new(); 8];
                v.push("failed".into());
                v.push(e.clone());
                v
            }
        };
        w.write_record(head.iter().chain(&tail))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| anyhow::anyhow!("building the CSV: {e}"))?;
    crate::run::write_atomic(path, &bytes)
}

/// A run as the summary names it: `full + exp_rk4 h = 1e-2 s, 16 modes, 1.33 ms`.
fn describe(r: &Row, m: &Measured, modes: &str) -> String {
    let setting = if r.case.kind == Setting::Tolerance {
        format!("rtol {:.0e}", r.case.setting)
    } else {
        format!("h = {:.0e} s", r.case.setting)
    };
    format!(
        "{} + {} {setting}, {} {modes}, {:.2} ms",
        model_name(r.case.model),
        r.case.integrator,
        r.modes,
        m.wall * 1e3
    )
}

/// The cheapest successful run among `rows` that `keep` accepts.
fn cheapest(rows: &[Row], keep: impl Fn(&Row, &Measured) -> bool) -> Option<(&Row, &Measured)> {
    rows.iter()
        .filter_map(|r| r.result.as_ref().ok().map(|m| (r, m)))
        .filter(|(r, m)| keep(r, m))
        .min_by(|a, b| a.1.wall.total_cmp(&b.1.wall))
}

/// `a`'s wall time over `b`'s, to two decimals, or a dash if either run is missing.
fn wall_ratio(a: Option<(&Row, &Measured)>, b: Option<(&Row, &Measured)>) -> String {
    match (a, b) {
        (Some((_, a)), Some((_, b))) => format!("{:.2}", a.wall / b.wall),
        _ => "—".into(),
    }
}

/// What the runs were measured against.
pub struct Reference {
    /// Its mode count (elastic coordinates) and registry name.
    pub modes: usize,
    pub name: &'static str,
    /// The mode counts charted.
    pub candidates: Vec<usize>,
    /// Whether every candidate has fewer modes than the reference (with a single variant the
    /// reference is its own candidate, and truncation is not measured).
    pub truncation_measured: bool,
}

/// A list of counts: `1, 2, 4, 8, 16`.
fn counts(n: &[usize]) -> String {
    n.iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Markdown: which run is cheapest at each tip-error band, and the perturbation model against
/// the full one at ten times the perturbation model's own error (the perturbation-against-full comparison), at
/// `top_modes`, the most modes charted.
pub fn summary(rows: &[Row], top_modes: usize, reference: &Reference, labels: &Labels) -> String {
    let mut out = String::new();
    let name = |x: Option<(&Row, &Measured)>| {
        x.map_or("none".to_string(), |(r, m)| describe(r, m, labels.modes))
    };
    let _ = writeln!(
        out,
        "\n{} {}; reference: {} {}, full model (`{}`, exponential RK4 h = 1e-4 s){}",
        labels.modes,
        counts(&reference.candidates),
        reference.modes,
        labels.modes,
        reference.name,
        if reference.truncation_measured {
            ""
        } else {
            ". The body has a single variant: the reference is its own full model, so the \
             truncation of the mode count is not measured"
        }
    );
    let _ = writeln!(
        out,
        "\n| tip error ≤ (relative) | cheapest run | cheapest perturbation-model run | \
         cheapest full-model run | full / perturbation |\n|---|---|---|---|---|"
    );
    for band in [1e-1, 1e-2, 1e-3, 1e-5, 1e-7, 1e-9, 1e-11] {
        let all = cheapest(rows, |_, m| m.tip_rel <= band);
        let of = |model: ModelKind| {
            cheapest(rows, move |r, m| r.case.model == model && m.tip_rel <= band)
        };
        let (pert, full) = (of(ModelKind::Perturbation), of(ModelKind::Full));
        let ratio = wall_ratio(full, pert);
        let _ = writeln!(
            out,
            "| {band:.0e} | {} | {} | {} | {ratio} |",
            name(all),
            name(pert),
            name(full)
        );
    }
    // The perturbation model's own error: its smallest difference from the full model with
    // the same modes, at the most modes charted (a bound: integrator error is in it too).
    let _ = writeln!(
        out,
        "\n| at {top_modes} {} | perturbation's own error | level (×10) | cheapest perturbation run | \
         cheapest full run | full / perturbation wall |\n|---|---|---|---|---|---|",
        labels.modes
    );
    let at_ref = |r: &Row, model: ModelKind| r.modes == top_modes && r.case.model == model;
    let attitude = format!("{} (rad)", labels.attitude_what);
    let metrics = [
        ("tip (m)", (|m: &Measured| m.tip_err_same) as ErrorOf),
        (attitude.as_str(), |m: &Measured| m.theta_err_same),
    ];
    for &(what, err) in &metrics {
        let own = rows
            .iter()
            .filter(|r| at_ref(r, ModelKind::Perturbation))
            .filter_map(|r| r.result.as_ref().ok())
            .map(err)
            .fold(f64::INFINITY, f64::min);
        let level = 10.0 * own;
        let pert = cheapest(rows, |r, m| {
            at_ref(r, ModelKind::Perturbation) && err(m) <= level
        });
        let full = cheapest(rows, |r, m| at_ref(r, ModelKind::Full) && err(m) <= level);
        let ratio = wall_ratio(full, pert);
        let _ = writeln!(
            out,
            "| {what} | {own:.2e} | {level:.2e} | {} | {} | {ratio} |",
            name(pert),
            name(full)
        );
    }
    crossover(&mut out, rows, top_modes, labels, &metrics);
    truncation(&mut out, rows, reference, labels);
    out
}

/// The truncation error of each mode count: the full model's (Dormand–Prince at the tightest
/// tolerance charted) error against the reference, tip relative and attitude.
fn truncation(out: &mut String, rows: &[Row], reference: &Reference, labels: &Labels) {
    let tight = *DP_RTOLS.last().expect("non-empty");
    let _ = writeln!(
        out,
        "\n| {} | full model's tip error (relative) against {} {} | {} error (rad) |\n|---|---|---|",
        labels.modes, reference.modes, labels.modes, labels.attitude_what
    );
    for &n in &reference.candidates {
        let m = rows
            .iter()
            .find(|r| {
                r.modes == n
                    && r.case.model == ModelKind::Full
                    && r.case.integrator == "dopri5"
                    && r.case.setting == tight
            })
            .and_then(|r| r.result.as_ref().ok());
        let _ = match m {
            Some(m) => writeln!(out, "| {n} | {:.2e} | {:.2e} |", m.tip_rel, m.theta_err),
            None => writeln!(out, "| {n} | — | — |"),
        };
    }
}

/// A row's error as one table column measures it.
type ErrorOf = fn(&Measured) -> f64;

/// Where the perturbation model becomes cheaper than the full one for the same error, at the
/// reference's mode count: over every error level a run reached, the cheapest run of each model
/// within it; the crossover is the smallest level from which on the perturbation model's
/// cheapest run is the cheaper one at every looser level.
fn crossover(
    out: &mut String,
    rows: &[Row],
    ref_modes: usize,
    labels: &Labels,
    metrics: &[(&str, ErrorOf)],
) {
    let _ = writeln!(
        out,
        "\n| crossover at {ref_modes} {} | perturbation cheaper from error | full / perturbation wall there | \
         cheapest perturbation run | cheapest full run |\n|---|---|---|---|---|",
        labels.modes
    );
    for &(what, err) in metrics {
        let at_ref = |r: &Row, model: ModelKind| r.modes == ref_modes && r.case.model == model;
        let mut levels: Vec<f64> = rows
            .iter()
            .filter(|r| r.modes == ref_modes)
            .filter_map(|r| r.result.as_ref().ok())
            .map(err)
            .filter(|e| e.is_finite())
            .collect();
        levels.sort_by(f64::total_cmp);
        levels.dedup();
        let best = |level: f64, model: ModelKind| {
            cheapest(rows, |r, m| at_ref(r, model) && err(m) <= level)
        };
        // Scanning from the loosest level down, the last level at which the perturbation model
        // is still the cheaper one without a break.
        let mut from = None;
        for &level in levels.iter().rev() {
            match (
                best(level, ModelKind::Perturbation),
                best(level, ModelKind::Full),
            ) {
                (Some(p), Some(f)) if p.1.wall < f.1.wall => from = Some(level),
                (Some(_), None) => from = Some(level),
                _ => break,
            }
        }
        let row = match from {
            Some(level) => {
                let (p, f) = (
                    best(level, ModelKind::Perturbation),
                    best(level, ModelKind::Full),
                );
                let name = |x: Option<(&Row, &Measured)>| {
                    x.map_or("none".to_string(), |(r, m)| describe(r, m, labels.modes))
                };
                format!(
                    "{level:.2e} | {} | {} | {}",
                    wall_ratio(f, p),
                    name(p),
                    name(f)
                )
            }
            None => "never | — | — | —".into(),
        };
        let _ = writeln!(out, "| {what} | {row} |");
    }
}

/// What a work–precision chart puts on its error axis.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// The tip-deflection error over the reference's largest |tip|.
    Tip,
    /// The attitude error, rad.
    Attitude,
}

pub fn work_precision(
    rows: &[Row],
    modes: usize,
    body: &str,
    scene: &str,
    metric: Metric,
    labels: &Labels,
) -> Chart {
    let series = lines()
        .into_iter()
        .map(|(model, method)| {
            let integ = method.name;
            // In ladder order, coarse to fine (rows are in that order).
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.modes == modes && r.case.model == model && r.case.integrator == integ)
                .filter_map(|r| r.result.as_ref().ok())
                .map(|m| {
                    let e = match metric {
                        Metric::Tip => m.tip_rel,
                        Metric::Attitude => m.theta_err,
                    };
                    (m.wall, e)
                })
                .collect();
            Series {
                name: format!("{} + {integ}", model_name(model)),
                points,
                markers: true,
            }
        })
        .collect();
    Chart {
        title: format!(
            "Work–precision, {scene}: {body} ({modes} {}) vs. reference",
            labels.modes
        ),
        x_label: "wall time per run (s, median)".into(),
        y_label: match metric {
            Metric::Tip => format!("max {} error / max |tip|", labels.tip),
            Metric::Attitude => format!("max attitude error, {} (rad)", labels.attitude_what),
        },
        log_x: true,
        log_y: true,
        series,
    }
}

pub fn error_vs_modes(rows: &[Row], scene: &str, ref_modes: usize, labels: &Labels) -> Chart {
    let tight = *DP_RTOLS.last().expect("non-empty");
    let mut series = Vec::new();
    for model in [ModelKind::Rigid, ModelKind::Perturbation, ModelKind::Full] {
        let pick = |f: fn(&Measured) -> f64| -> Vec<(f64, f64)> {
            rows.iter()
                .filter(|r| {
                    r.case.model == model
                        && r.case.integrator == "dopri5"
                        && r.case.setting == tight
                })
                .filter_map(|r| r.result.as_ref().ok().map(|m| (r.modes as f64, f(m))))
                .collect()
        };
        series.push(Series {
            name: format!("{}: tip (relative)", model_name(model)),
            points: pick(|m| m.tip_rel),
            markers: true,
        });
        series.push(Series {
            name: format!("{}: {} (rad)", model_name(model), labels.attitude_what),
            points: pick(|m| m.theta_err),
            markers: true,
        });
    }
    let mut title = String::new();
    let _ = write!(
        title,
        "Error vs. mode count, {scene}, Dormand–Prince rtol {tight:.0e}, against {ref_modes} {}",
        labels.modes
    );
    Chart {
        title,
        x_label: labels.mode_axis.clone(),
        y_label: format!("max error: tip / max|tip|, {} in rad", labels.attitude),
        log_x: true,
        log_y: true,
        series,
    }
}
