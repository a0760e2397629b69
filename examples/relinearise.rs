//! The chart of `scenes/thrust_swing.toml`: attitude error against the full model of the plain
//! and the re-linearised perturbation run, with restarts and wall times (one plain measurement
//! each, not a benchmark). `cargo run --release --example relinearise` writes
//! `docs/relinearise.svg` and `.png`.

use quasiflex::plot::{Chart, Series, write_chart};
use quasiflex::record::Sink;
use quasiflex::run::simulate;
use quasiflex_bodies::REGISTRY;
use quasiflex_runtime::{Body, ModelKind, Observation, Scene, Scheme, ValidityAction};
use std::time::Instant;

/// `(t, θ)` at every output time, the restarts and the wall time of one run.
type Measured = (Vec<(f64, f64)>, usize, f64);

#[derive(Default)]
struct Attitude(Vec<(f64, f64)>);

impl Sink for Attitude {
    fn record(&mut self, body: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()> {
        self.0.push((o.t, body.attitude(o.y)));
        Ok(())
    }
}

fn main() -> anyhow::Result<()> {
    let root = env!("CARGO_MANIFEST_DIR");
    let path = format!("{root}/scenes/thrust_swing.toml");
    let scene = Scene::from_toml_str(&std::fs::read_to_string(&path)?, &path)?;
    let body = REGISTRY.get(&scene.body).expect("the scene's body");
    let run = |model, action| -> anyhow::Result<Measured> {
        let mut s = scene.clone();
        s.validity.action = action;
        let mut a = Attitude::default();
        let start = Instant::now();
        let sim = simulate(&s, &path, body, model, Scheme::Spec(s.integrator), &mut a)?;
        Ok((a.0, sim.restarts.len(), start.elapsed().as_secs_f64()))
    };
    let (full, _, w_full) = run(ModelKind::Full, ValidityAction::Warn)?;
    let (plain, _, w_plain) = run(ModelKind::Perturbation, ValidityAction::Warn)?;
    let (relin, restarts, w_relin) = run(ModelKind::Perturbation, ValidityAction::Relinearise)?;
    let error = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
        v.iter()
            .zip(&full)
            .map(|((t, a), (_, b))| (*t, (a - b).abs().max(1e-9)))
            .collect()
    };
    let (ep, er) = (error(&plain), error(&relin));
    println!(
        "attitude error at t = {} s: plain {:.3e} rad ({w_plain:.3} s), re-linearised {:.3e} rad \
         ({restarts} restarts, {w_relin:.3} s); full model {w_full:.3} s",
        scene.duration,
        ep.last().unwrap().1,
        er.last().unwrap().1
    );
    let chart = Chart {
        title: format!(
            "thrust_swing: |θ − θ_full|; re-linearised: {restarts} restarts, {w_relin:.2} s vs plain {w_plain:.2} s"
        ),
        x_label: "t (s)".into(),
        y_label: "attitude error (rad)".into(),
        log_x: false,
        log_y: true,
        series: vec![
            Series {
                name: "plain perturbation".into(),
                points: ep,
                markers: false,
            },
            Series {
                name: "re-linearised at |θ1| > 0.01 rad".into(),
                points: er,
                markers: false,
            },
        ],
    };
    let (svg, png) = write_chart(
        &chart,
        std::path::Path::new(&format!("{root}/docs/relinearise")),
    )?;
    println!("{} {}", svg.display(), png.display());
    Ok(())
}
