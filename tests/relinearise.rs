//! Re-linearisation (theory §6.2) on `scenes/thrust_swing.toml`: the plain perturbation's
//! attitude error against the full model grows secularly (θ1 grows with the swing's period
//! change and the thrust direction is linearised in it); restarting the zero-order motion
//! whenever |θ1| passes 0.01 rad cuts the error at the end by more than 10.

use quasiflex::record::Sink;
use quasiflex::run::simulate;
use quasiflex_bodies::REGISTRY;
use quasiflex_runtime::{Body, ModelKind, Observation, Scene, Scheme, ValidityAction};

#[derive(Default)]
struct Attitude(Vec<f64>);

impl Sink for Attitude {
    fn record(&mut self, body: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()> {
        self.0.push(body.attitude(o.y));
        Ok(())
    }
}

#[test]
fn relinearised_attitude_error_is_a_tenth_of_the_plain_one() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/thrust_swing.toml");
    let scene = Scene::from_toml_str(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    assert_eq!(scene.validity.action, ValidityAction::Relinearise);
    let body = REGISTRY.get(&scene.body).unwrap();
    let run = |model: ModelKind, action: ValidityAction| {
        let mut s = scene.clone();
        s.validity.action = action;
        let mut a = Attitude::default();
        let sim = simulate(&s, path, body, model, Scheme::Spec(s.integrator), &mut a).unwrap();
        (a.0, sim.restarts.len())
    };
    let (full, _) = run(ModelKind::Full, ValidityAction::Warn);
    let (plain, none) = run(ModelKind::Perturbation, ValidityAction::Warn);
    let (relin, restarts) = run(ModelKind::Perturbation, ValidityAction::Relinearise);
    assert_eq!(none, 0);
    let error =
        |v: &[f64]| -> Vec<f64> { v.iter().zip(&full).map(|(a, b)| (a - b).abs()).collect() };
    let (ep, er) = (error(&plain), error(&relin));
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let n = ep.len();
    // Secular: the plain error of the last quarter is > 10× that of the first.
    assert!(
        max(&ep[3 * n / 4..]) > 10.0 * max(&ep[..n / 4]),
        "{:e} {:e}",
        max(&ep[3 * n / 4..]),
        max(&ep[..n / 4])
    );
    let (end_p, end_r) = (ep[n - 1], er[n - 1]);
    eprintln!(
        "attitude error at t = {} s: plain {end_p:.3e} rad, re-linearised {end_r:.3e} rad ({restarts} restarts); max over the run {:.3e} / {:.3e}",
        scene.duration,
        max(&ep),
        max(&er)
    );
    assert!(end_p > 1.0, "plain {end_p}");
    assert!(
        end_r <= end_p / 10.0,
        "plain {end_p}, re-linearised {end_r}"
    );
    // Not only at the last sample: over the whole run the largest error falls by 10 too.
    assert!(max(&er) <= max(&ep) / 10.0, "{} {}", max(&ep), max(&er));
    assert!(restarts > 10, "{restarts}");
}
