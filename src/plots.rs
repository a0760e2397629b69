//! `quasiflex run SCENE.toml --plot DIR`: charts of one run (SVG + PNG each).
//!
//! * `attitude`: θ(t);
//! * `tip`: tip deflection Φ(x_tip) q along body y;
//! * `modes`: the modal coordinates q_i(t);
//! * `drift`: energy and momentum drift relative to the initial values;
//! * `shapes`: the deflected centre line in the body frame at seven evenly spaced times, the deflection multiplied by a stated factor.

use crate::plot::{Chart, Series, write_chart};
use crate::record::Recorder;
use quasiflex_runtime::{Body, MotionKind, Scene};
use std::path::Path;

/// Number of deformed shapes drawn.
const SHAPES: usize = 7;

fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
    Series {
        name: name.into(),
        points,
        markers: false,
    }
}

/// `v` rounded up to 1, 2 or 5 times a power of ten.
fn nice(v: f64) -> f64 {
    if !(v > 0.0 && v.is_finite()) {
        return 1.0;
    }
    let p = 10f64.powf(v.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|c| *c >= v * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// Writes the charts of a recorded run into `dir`; returns the number of files written.
pub fn write_run_plots(
    scene: &Scene,
    body: &dyn Body,
    rec: &Recorder,
    dir: &Path,
) -> anyhow::Result<usize> {
    std::fs::create_dir_all(dir)?;
    let info = body.info();
    let model = format!("{:?}", scene.model).to_lowercase();
    let what = format!("{}, {model} model", info.name);
    let n = info.n_modes;
    let mut charts = vec![
        (
            "attitude",
            Chart {
                title: format!("Attitude θ — {what}"),
                x_label: "time t (s)".into(),
                y_label: "θ (rad)".into(),
                log_x: false,
                log_y: false,
                series: vec![line(
                    "θ",
                    rec.rows
                        .iter()
                        .map(|r| (r[0], body.attitude(&r[1..1 + info.coordinates.len()])))
                        .collect(),
                )],
            },
        ),
        (
            "tip",
            Chart {
                title: format!("Tip deflection — {what}"),
                x_label: "time t (s)".into(),
                y_label: match info.motion {
                    MotionKind::Planar => "tip deflection along body y (m)".into(),
                    MotionKind::Spatial => {
                        "tip deflection, first appendage along its first field's axis (m)".into()
                    }
                },
                log_x: false,
                log_y: false,
                series: vec![line("Φ(x_tip) q", rec.series("tip_deflection"))],
            },
        ),
        (
            "modes",
            Chart {
                title: format!("Modal coordinates — {what}"),
                x_label: "time t (s)".into(),
                y_label: "q_i (modal units)".into(),
                log_x: false,
                log_y: false,
                series: (0..n)
                    .map(|k| {
                        let column = info.coordinates[info.rigid_coordinates + k];
                        line(format!("q_{}", k + 1), rec.series(column))
                    })
                    .collect(),
            },
        ),
        (
            "drift",
            Chart {
                title: format!("Energy and momentum relative to t = 0 — {what}"),
                x_label: "time t (s)".into(),
                y_label: "|change| / |initial value| (absolute if initially 0)".into(),
                log_x: false,
                log_y: false,
                series: vec![
                    line("energy", rec.series("energy_drift")),
                    line("linear momentum", rec.series("linear_momentum_drift")),
                    line("angular momentum", rec.series("angular_momentum_drift")),
                ],
            },
        ),
    ];
    charts.push(("shapes", shapes_chart(body, &what, rec)?));
    for (stem, chart) in &charts {
        write_chart(chart, &dir.join(stem))?;
    }
    Ok(2 * charts.len())
}

/// The deformed shapes at [`SHAPES`] evenly spaced times of the run.
fn shapes_chart(body: &dyn Body, what: &str, rec: &Recorder) -> anyhow::Result<Chart> {
    let info = body.info();
    let rows = &rec.rows;
    anyhow::ensure!(rows.len() >= 2, "too few output times to draw shapes");
    let ny = info.coordinates.len();
    // Evenly spaced times from start to end (the nearest output times).
    let mut picks: Vec<usize> = (0..SHAPES)
        .map(|k| k * (rows.len() - 1) / (SHAPES - 1))
        .collect();
    picks.dedup();
    // A spatial body tabulates one block of stations per appendage and axis; the drawing is
    // of the first block (the line whose end is the tip), where the stations run monotonically.
    let block = 1
        + info
            .stations
            .windows(3)
            .take_while(|w| (w[1] - w[0]) * (w[2] - w[1]) > 0.0)
            .count()
        + 1;
    let block = block.min(info.stations.len());
    let stations = &info.stations[..block];
    let defl: Vec<(f64, Vec<f64>)> = picks
        .iter()
        .map(|&i| {
            let mut d = info.deflection(&rows[i][1..1 + ny]);
            d.truncate(block);
            (rows[i][0], d)
        })
        .collect();
    let max = defl
        .iter()
        .flat_map(|(_, d)| d.iter().map(|v| v.abs()))
        .fold(0.0, f64::max);
    let length = (stations.last().copied().unwrap_or(1.0) - stations[0]).abs();
    // Exaggerate so that the largest drawn deflection is at most a tenth of the length.
    let factor = if max > 0.0 {
        nice(0.1 * length / max)
    } else {
        1.0
    };
    let factor = if factor > 1.0 { factor } else { 1.0 };
    Ok(Chart {
        title: format!("Deflected centre line, body frame, deflection ×{factor:.0e} — {what}"),
        x_label: match info.motion {
            MotionKind::Planar => "body-frame X (m)".into(),
            MotionKind::Spatial => "body-frame coordinate along the first appendage (m)".into(),
        },
        y_label: match info.motion {
            MotionKind::Planar => format!("deflection along body y × {factor:.0e} (m)"),
            MotionKind::Spatial => {
                format!("deflection along its first field's axis × {factor:.0e} (m)")
            }
        },
        log_x: false,
        log_y: false,
        series: defl
            .into_iter()
            .map(|(t, d)| {
                line(
                    format!("t = {t:.2} s"),
                    stations
                        .iter()
                        .zip(&d)
                        .map(|(x, v)| (*x, v * factor))
                        .collect(),
                )
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::nice;

    #[test]
    fn nice_rounds_up_to_1_2_5() {
        assert_eq!(nice(3.0), 5.0);
        assert_eq!(nice(1000.0), 1000.0);
        assert!((nice(0.012) - 0.02).abs() < 1e-15);
        assert_eq!(nice(6000.0), 10000.0);
    }
}
