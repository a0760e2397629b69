//! The tutorial's scene as a newcomer runs it: the arm's slew from rest, both models, says
//! nothing is wrong (nothing is: the full model agrees with the perturbation model to 2e-4 of
//! the largest deflection), and the two models agree at the tip.

use quasiflex::record::Sink;
use quasiflex::run::{load_scene, simulate};
use quasiflex_runtime::{Body, ModelKind, Observation, Scheme};

quasiflex_runtime::include_bodies!();

/// The tip deflection at every output time.
#[derive(Default)]
struct Tip(Vec<f64>);

impl Sink for Tip {
    fn record(&mut self, body: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()> {
        self.0.push(body.info().tip_deflection(o.y));
        Ok(())
    }
}

#[test]
fn the_tutorial_slew_warns_of_nothing_and_the_models_agree() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/arm.toml");
    let (scene, body, name) = load_scene(&REGISTRY, std::path::Path::new(path)).unwrap();
    let mut tips = Vec::new();
    for model in [ModelKind::Perturbation, ModelKind::Full] {
        let mut tip = Tip::default();
        let sim = simulate(
            &scene,
            &name,
            body,
            model,
            Scheme::Spec(scene.integrator),
            &mut tip,
        )
        .unwrap();
        assert!(sim.warnings.is_empty(), "{model:?}: {:?}", sim.warnings);
        tips.push(tip.0);
    }
    let peak = tips[1].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let gap = tips[0]
        .iter()
        .zip(&tips[1])
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(peak > 1e-3, "the arm bends: {peak} m");
    assert!(
        gap < 1e-3 * peak,
        "perturbation vs full: {gap} m of {peak} m"
    );
}
