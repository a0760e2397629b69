//! What the validity monitors cost: the shipped slew on the 16-mode beam, perturbation and full
//! model, exponential RK4 at h = 1e-2 s and Dormand–Prince at rtol 1e-6, each with the monitors
//! as a scene has them by default (`on`) and with `[validity] action = "off"` (`off`), in one
//! process so that the ratio reads from one run. The observer does nothing: what is timed is
//! the integration and the monitors. `cargo bench -p quasiflex --bench monitors`.

use divan::Bencher;
use quasiflex_bodies::REGISTRY;
use quasiflex_runtime::{Body, Run, Scene, Scheme, ValidityAction};
use std::ops::ControlFlow;

fn main() {
    divan::main();
}

const SCHEMES: [&str; 2] = [
    "method = \"exp_rk4\"\nstep = 1e-2",
    "method = \"dopri5\"\nrtol = 1e-6\natol = 1e-9",
];

fn scene(model: &str, scheme: usize, monitors: bool) -> Scene {
    let shipped = include_str!("../scenes/slew.toml");
    let text = shipped
        .replace("body = \"planar_beam\"", "body = \"planar_beam_n16\"")
        .replace("model = \"perturbation\"", &format!("model = \"{model}\""))
        .replace("method = \"exp_rk4\"\nstep = 5e-3", SCHEMES[scheme]);
    let mut scene = Scene::from_toml_str(&text, "slew.toml").expect("the slew");
    if !monitors {
        scene.validity.action = ValidityAction::Off;
    }
    scene
}

fn slew(bencher: Bencher, model: &str, scheme: usize, monitors: bool) {
    let scene = scene(model, scheme, monitors);
    let body: &dyn Body = REGISTRY.get("planar_beam_n16").expect("the 16-mode beam");
    let info = body.info();
    let loads = scene.load_set(info.loads);
    let t_out = scene.output_times();
    let (y, x) = body.initial_state(
        &scene.initial,
        &scene.initial_q(info.n_modes),
        &scene.initial_p(info.n_modes),
    );
    bencher.bench_local(|| {
        let run = Run {
            model: scene.model,
            scheme: Scheme::Spec(scene.integrator),
            loads: loads.clone(),
            y: &y,
            x: &x,
            t_out: &t_out,
            prescribed: scene.prescribed,
            validity: scene.validity,
        };
        body.simulate(run, &mut |_| ControlFlow::Continue(()))
            .expect("the slew runs")
    });
}

/// `[exp_rk4, dopri5]` × monitors `[on, off]`, perturbation model.
#[divan::bench(args = [(0, true), (0, false), (1, true), (1, false)], sample_count = 60)]
fn perturbation(bencher: Bencher, (scheme, monitors): (usize, bool)) {
    slew(bencher, "perturbation", scheme, monitors);
}

/// The same for the full model (size measures only; it has no spectrum).
#[divan::bench(args = [(0, true), (0, false), (1, true), (1, false)], sample_count = 60)]
fn full(bencher: Bencher, (scheme, monitors): (usize, bool)) {
    slew(bencher, "full", scheme, monitors);
}
