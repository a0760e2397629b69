//! The spin-up benchmark's table and chart for the results page: the tip deflection of
//! `bodies/spin_arm.body` under the prescribed hub law of `scenes/spinup_{4,6,10}.toml`, with
//! and without geometric stiffening, against the co-rotational finite-element witness.
//!
//! `cargo run --release --example spin_up -- docs` prints the table and writes
//! `docs/spin_up.svg` and `.png`.

use quasiflex::plot::{Chart, Series, write_chart};
use quasiflex::record::Recorder;
use quasiflex::run::{load_scene, simulate};
use quasiflex_bodies::REGISTRY;
use quasiflex_bodies::hand::corotational::SpinUp;
use quasiflex_runtime::{ModelKind, Scheme};
use std::path::{Path, PathBuf};

/// `(t, tip)` of one scene on the stiffened or plain module.
fn history(rate: u32, stiffening: bool) -> anyhow::Result<Vec<(f64, f64)>> {
    let file = PathBuf::from(format!("scenes/spinup_{rate}.toml"));
    let (mut scene, _, path) = load_scene(&REGISTRY, &file)?;
    scene.stiffening = stiffening;
    let body = REGISTRY
        .get(&scene.module())
        .ok_or_else(|| anyhow::anyhow!("no module {}", scene.module()))?;
    let mut rec = Recorder::default();
    simulate(
        &scene,
        &path,
        body,
        ModelKind::Perturbation,
        Scheme::Spec(scene.integrator),
        &mut rec,
    )?;
    Ok(rec.series("tip_deflection"))
}

fn main() -> anyhow::Result<()> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "docs".into());
    println!(
        r"| Ω_s (rad/s) | no stiffening: \|tip\| > 1 m at | stiffened: peak (m) | FE witness: peak (m) | max \|stiffened − FE\| (m) |"
    );
    println!("|---|---|---|---|---|");
    let mut series = Vec::new();
    for rate in [4u32, 6, 10] {
        let plain = history(rate, false)?;
        let stiff = history(rate, true)?;
        let fe = SpinUp::kane_1987(f64::from(rate)).simulate(16, 0.005, 20.0, 0.01)?;
        let first = plain.iter().find(|s| s.1.abs() > 1.0).map(|s| s.0);
        let peak = |h: &[(f64, f64)]| h.iter().map(|s| s.1.abs()).fold(0.0, f64::max);
        let fe_h: Vec<(f64, f64)> = fe.iter().map(|s| (s.t, s.tip_deflection)).collect();
        let diff = stiff
            .iter()
            .zip(&fe_h)
            .map(|(a, b)| (a.1 - b.1).abs())
            .fold(0.0, f64::max);
        println!(
            "| {rate} | {} | {:.4} | {:.4} | {:.1e} |",
            first.map_or("never".into(), |t| format!("{t:.2} s")),
            peak(&stiff),
            peak(&fe_h),
            diff
        );
        if rate == 6 {
            // The diverging model leaves the chart: drawn until |tip| passes 1.5 m.
            let shown: Vec<(f64, f64)> = plain
                .iter()
                .copied()
                .take_while(|s| s.1.abs() < 1.5)
                .collect();
            series.push(Series {
                name: "modal, no stiffening (diverges)".into(),
                points: shown,
                markers: false,
            });
            series.push(Series {
                name: "modal, geometric stiffening (4 modes)".into(),
                points: stiff,
                markers: false,
            });
            series.push(Series {
                name: "co-rotational FE witness (16 elements)".into(),
                points: fe_h,
                markers: false,
            });
        }
    }
    let chart = Chart {
        title: "Spin-up to 6 rad/s in 15 s: tip deflection in the rotating frame".into(),
        x_label: "t (s)".into(),
        y_label: "tip deflection (m)".into(),
        log_x: false,
        log_y: false,
        series,
    };
    std::fs::create_dir_all(&out)?;
    let (svg, png) = write_chart(&chart, &Path::new(&out).join("spin_up"))?;
    eprintln!("wrote {} and {}", svg.display(), png.display());
    Ok(())
}
