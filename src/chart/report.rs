//! What a chart writes: the CSV of every run, the markdown summary of the cheapest run per
//! error band, and the work–precision and error-against-modes charts.

use super::cases::{DP_RTOLS, Setting, lines, model_name};
use super::measure::{Measured, Row};
use crate::plot::{Chart, Series};
use quasiflex_runtime::ModelKind;
use std::fmt::Write as _;
use std::path::Path;

pub fn write_csv(path: &Path, rows: &[Row]) -> anyhow::Result<()> {
    // Built in memory and written with a rename: never a half-written CSV.
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "method",
        "integrator",
        "setting",
        "modes",
        "tip_error_m",
        "tip_error_rel",
        "tip_error_same_modes_m",
        "attitude_error_rad",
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
        ];
        let tail: Vec<String> = match &r.result {
            Ok(m) => vec![
                format!("{:.6e}", m.tip_err),
                format!("{:.6e}", m.tip_rel),
                format!("{:.6e}", m.tip_err_same),
                format!("{:.6e}", m.theta_err),
                format!("{:.6e}", m.wall),
                m.rhs.to_string(),
                m.steps.to_string(),
                "ok".into(),
                String::new(),
            ],
            Err(e) => {
                let mut v = vec![String::new(); 7];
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
fn describe(r: &Row, m: &Measured) -> String {
    let setting = if r.case.kind == Setting::Tolerance {
        format!("rtol {:.0e}", r.case.setting)
    } else {
        format!("h = {:.0e} s", r.case.setting)
    };
    format!(
        "{} + {} {setting}, {} modes, {:.2} ms",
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

/// Markdown: which run is cheapest at each tip-error band, and the perturbation model against
/// the full one at ten times the perturbation model's own error (issue 5's comparison).
pub fn summary(rows: &[Row], ref_modes: usize) -> String {
    let mut out = String::new();
    let name = |x: Option<(&Row, &Measured)>| x.map_or("none".to_string(), |(r, m)| describe(r, m));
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
    // The perturbation model's own error: its smallest difference from the full model at the
    // reference's mode count (a bound: integrator error is in it too).
    let _ = writeln!(
        out,
        "\n| at {ref_modes} modes | perturbation's own error | level (×10) | cheapest perturbation run | \
         cheapest full run | full / perturbation wall |\n|---|---|---|---|---|---|"
    );
    let at_ref = |r: &Row, model: ModelKind| r.modes == ref_modes && r.case.model == model;
    for (what, err) in [
        (
            "tip (m)",
            (|m: &Measured| m.tip_err_same) as fn(&Measured) -> f64,
        ),
        ("θ (rad)", |m: &Measured| m.theta_err),
    ] {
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
    out
}

pub fn work_precision(rows: &[Row], modes: usize, body: &str, scene: &str) -> Chart {
    let series = lines()
        .into_iter()
        .map(|(model, method)| {
            let integ = method.name;
            // In ladder order, coarse to fine (rows are in that order).
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.modes == modes && r.case.model == model && r.case.integrator == integ)
                .filter_map(|r| r.result.as_ref().ok())
                .map(|m| (m.wall, m.tip_rel))
                .collect();
            Series {
                name: format!("{} + {integ}", model_name(model)),
                points,
                markers: true,
            }
        })
        .collect();
    Chart {
        title: format!("Work–precision, {scene}: {body} ({modes} modes) vs. reference"),
        x_label: "wall time per run (s, median)".into(),
        y_label: "max tip-deflection error / max |tip|".into(),
        log_x: true,
        log_y: true,
        series,
    }
}

pub fn error_vs_modes(rows: &[Row], scene: &str) -> Chart {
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
            name: format!("{}: θ (rad)", model_name(model)),
            points: pick(|m| m.theta_err),
            markers: true,
        });
    }
    let mut title = String::new();
    let _ = write!(
        title,
        "Error vs. mode count, {scene}, Dormand–Prince rtol {tight:.0e}"
    );
    Chart {
        title,
        x_label: "number of modes".into(),
        y_label: "max error: tip / max|tip|, θ in rad".into(),
        log_x: true,
        log_y: true,
        series,
    }
}
