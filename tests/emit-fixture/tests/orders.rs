//! A module generated with `orders: [zero, first]` runs the perturbation and rigid models bit
//! for bit like the same body generated with every order: dropping the full model's functions
//! changes nothing in the others (the two modules share no code; the comparison is `==` on
//! every output's state and the integrator's counts).

use quasiflex_emit_fixture::REGISTRY;
use quasiflex_runtime::{Body, IntegratorSpec, ModelKind, Observation, Run, Scene, Scheme};
use std::ops::ControlFlow;

/// One second of the shipped slew with its torque and a tip push.
const SCENE: &str = r#"
body = "beam_all"
duration = 1.0
output_interval = 0.01
model = "perturbation"

[integrator]
method = "dopri5"
rtol = 1e-9
atol = 1e-12

[initial]
theta = 0.0
omega = 0.0

[loads.torque]
kind = "bang_bang"
amplitude = 0.9
duration = 4.0

[loads.push]
kind = "sine_pulse"
amplitude = 0.05
period = 0.3
"#;

/// Every output `(t, y, x)` of `model` on `body` and the run's step and right-hand-side counts.
type Outputs = (Vec<(f64, Vec<f64>, Vec<f64>)>, usize, usize);

fn outputs(body: &dyn Body, model: ModelKind, scheme: Scheme) -> Outputs {
    let scene = Scene::from_toml_str(SCENE, "slew.toml").unwrap();
    let info = body.info();
    scene.validate_body("slew.toml", info).unwrap();
    let (y, x) = body.initial_state(
        &scene.initial,
        &scene.initial_q(info.n_modes),
        &scene.initial_p(info.n_modes),
    );
    let t_out = scene.output_times();
    let mut seen = Vec::new();
    let mut observer = |o: &Observation<'_>| {
        seen.push((o.t, o.y.to_vec(), o.x.to_vec()));
        ControlFlow::Continue(())
    };
    let outcome = body
        .simulate(
            Run {
                model,
                scheme,
                loads: scene.load_set(info.loads),
                y: &y,
                x: &x,
                t_out: &t_out,
                prescribed: scene.prescribed,
                validity: scene.validity,
            },
            &mut observer,
        )
        .unwrap();
    (seen, outcome.stats.steps, outcome.stats.rhs_evals)
}

#[test]
fn zero_first_module_runs_bit_for_bit_like_the_full_one() {
    let all = REGISTRY.get("beam_all").unwrap();
    let zf = REGISTRY.get("beam_zf").unwrap();
    assert!(!zf.generated(ModelKind::Full) && all.generated(ModelKind::Full));
    let schemes = [
        Scheme::Spec(IntegratorSpec::Dopri5 {
            rtol: 1e-9,
            atol: 1e-12,
            h_max: None,
            max_steps: None,
        }),
        Scheme::Spec(IntegratorSpec::Rk4 { step: 1e-3 }),
        Scheme::Split { h: 1e-3 },
    ];
    for (model, scheme) in [ModelKind::Perturbation, ModelKind::Rigid]
        .into_iter()
        .flat_map(|m| schemes.into_iter().map(move |s| (m, s)))
        .filter(|(m, s)| *m == ModelKind::Perturbation || !matches!(s, Scheme::Split { .. }))
    {
        let (a, b) = (outputs(all, model, scheme), outputs(zf, model, scheme));
        assert_eq!(a.0.len(), 101, "{model:?} {scheme:?}");
        // Bit for bit: f64 `==` on every coordinate, and NaN would fail it.
        assert!(a == b, "{model:?} {scheme:?}: the two modules' runs differ");
        // The run moved: the comparison is not of two zero traces.
        let last = &a.0.last().unwrap().1;
        assert!(last[2].abs() > 1e-3, "{model:?}: θ = {}", last[2]);
        if model == ModelKind::Perturbation {
            assert!(
                last[3..].iter().any(|q| q.abs() > 1e-9),
                "{model:?}: {last:?}"
            );
        }
    }
}
