//! The spin-up benchmark (Kane, Ryan and Banerjee 1987) on `spin_arm.body`, hub angle
//! prescribed by the scenes `scenes/spinup_{4,6,10}.toml`, against the geometrically exact
//! co-rotational finite-element witness (`hand::corotational`, no modal assumption) and the
//! closed-form divergence of the model without stiffening.

use quasiflex_bodies::REGISTRY;
use quasiflex_bodies::hand::corotational::SpinUp;
use quasiflex_runtime::monitor::ValidityReason;
use quasiflex_runtime::nalgebra::SVector;
use quasiflex_runtime::prescribed::PrescribedPerturbationOde;
use quasiflex_runtime::simulate::{Observation, Run, RunOutcome, Scheme};
use quasiflex_runtime::{LoadProfile, LoadSet, ModelKind, Scene, spectral};
use std::ops::ControlFlow;
use std::path::Path;

/// `(t, tip deflection in the rotating frame)` of `scenes/spinup_<rate>.toml` on the module
/// `body` (`spin_arm`, `spin_arm_n8`, …), with or without stiffening, model `model`.
fn tip_history(rate: u32, body: &str, stiffening: bool, model: ModelKind) -> Vec<(f64, f64)> {
    run(rate, body, stiffening, model).0
}

/// [`tip_history`] and what the run reported (its validity crossings).
fn run(rate: u32, body: &str, stiffening: bool, model: ModelKind) -> (Vec<(f64, f64)>, RunOutcome) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(format!("scenes/spinup_{rate}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut scene = Scene::from_toml_str(&text, &path.display().to_string()).unwrap();
    scene.body = body.to_string();
    scene.stiffening = stiffening;
    let b = REGISTRY.get(&scene.module()).unwrap();
    let info = b.info();
    let (y, x) = b.initial_state(
        &scene.initial,
        &scene.initial_q(info.n_modes),
        &scene.initial_p(info.n_modes),
    );
    let t_out = scene.output_times();
    let mut out = Vec::new();
    let mut observer = |o: &Observation<'_>| {
        out.push((o.t, info.tip_deflection(o.y)));
        ControlFlow::Continue(())
    };
    let outcome = b
        .simulate(
            Run {
                model,
                scheme: Scheme::Spec(scene.integrator),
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
    (out, outcome)
}

fn max_abs(h: &[(f64, f64)]) -> f64 {
    h.iter().map(|s| s.1.abs()).fold(0.0, f64::max)
}

#[test]
fn stiffened_spin_up_matches_the_finite_element_witness_at_6_rad_s() {
    let modal = tip_history(6, "spin_arm", true, ModelKind::Perturbation);
    // 16 elements at dt = 5 ms is within 1 mm of 32 elements at 2.5 ms (the witness's
    // convergence test); samples every 0.01 s like the scene.
    let fe = SpinUp::kane_1987(6.0)
        .simulate(16, 0.005, 20.0, 0.01)
        .unwrap();
    assert_eq!(fe.len(), modal.len());
    let peak = max_abs(&modal);
    let worst = modal
        .iter()
        .zip(&fe)
        .map(|(m, f)| {
            assert!((m.0 - f.t).abs() < 1e-9);
            (m.1 - f.tip_deflection).abs()
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 0.02 * peak,
        "max |modal − FE| = {worst} m against a peak of {peak} m"
    );
    assert!((peak - 0.574).abs() < 0.005, "peak {peak}");
}

#[test]
fn stiffened_spin_up_is_bounded_and_converged_in_the_modes() {
    for (rate, peak_fe) in [(4, 0.400), (6, 0.574), (10, 0.858)] {
        let four = tip_history(rate, "spin_arm", true, ModelKind::Perturbation);
        let eight = tip_history(rate, "spin_arm_n8", true, ModelKind::Perturbation);
        let peak = max_abs(&four);
        let change = four
            .iter()
            .zip(&eight)
            .map(|(a, b)| (a.1 - b.1).abs())
            .fold(0.0, f64::max);
        assert!(
            change < 0.01 * peak,
            "Ω_s = {rate}: 4 → 8 modes changes the tip by {change} m of {peak} m"
        );
        // Bounded: the peak is the FE witness's (within 1 %), and once the spin is steady the
        // beam settles to a small fraction of it.
        assert!(
            (peak / peak_fe - 1.0).abs() < 0.01,
            "Ω_s = {rate}: peak {peak} vs {peak_fe}"
        );
        let late = four
            .iter()
            .filter(|s| s.0 >= 15.0)
            .map(|s| s.1.abs())
            .fold(0.0, f64::max);
        assert!(late < 0.02 * peak, "Ω_s = {rate}: after T_s {late}");
    }
}

/// Without geometric stiffening the first-order elastic equations about the prescribed spin
/// are `q̈ + (ω_i² − Ω²) q = 0` (S9 without K_G, mass-normalised cantilever modes): once Ω
/// passes ω1 = 3.798 rad/s the first mode grows as `exp(√(Ω² − ω1²) t)`.
#[test]
fn without_stiffening_the_spin_up_diverges_at_the_closed_form_rate() {
    let w1 = 1.875_104_068_711_961_f64.powi(2) * (1.4e4_f64 / (1.2 * 1e4)).sqrt();
    let mut first_metre = Vec::new();
    for rate in [4, 6, 10] {
        let h = tip_history(rate, "spin_arm", false, ModelKind::Perturbation);
        let t1 = h.iter().find(|s| s.1.abs() > 1.0).map(|s| s.0).unwrap();
        first_metre.push(t1);
        // The full model carries the same defect (theory §6.1): the same history.
        let full = tip_history(rate, "spin_arm", false, ModelKind::Full);
        let tf = full.iter().find(|s| s.1.abs() > 1.0).map(|s| s.0).unwrap();
        assert!(
            (tf - t1).abs() < 0.011,
            "Ω_s = {rate}: full model {tf} s vs {t1} s"
        );
    }
    // The results page's table (docs/guide/results.md): first |tip| > 1 m.
    for (t, want) in first_metre.iter().zip([9.83, 6.78, 4.95]) {
        assert!(
            (t - want).abs() < 0.011,
            "first metre at {t} s, recorded {want} s"
        );
    }
    // Growth after T_s at Ω_s = 4, fitted over 17–20 s, against the closed form.
    let h = tip_history(4, "spin_arm", false, ModelKind::Perturbation);
    let at = |t: f64| h.iter().find(|s| (s.0 - t).abs() < 1e-9).unwrap().1.abs();
    let fitted = (at(20.0).ln() - at(17.0).ln()) / 3.0;
    let want = (16.0 - w1 * w1).sqrt();
    assert!(
        (fitted / want - 1.0).abs() < 1e-3,
        "fitted {fitted} vs {want}"
    );
}

/// The monitors of the model without stiffening: the spin rule (theory §6.1, Ω²/ω1²) warns
/// before the tip passes 1 m, and once the spin passes ω1 the spectral monitor reports the
/// divergence; after T_s its growth rate (the frozen first-order system of the free rows at
/// the steady spin, what the monitor samples) equals the run's fitted growth within 1 %. The
/// stiffened model's monitors stay silent.
#[test]
fn the_monitors_see_the_divergence_coming() {
    for rate in [4, 6, 10] {
        let (h, outcome) = run(rate, "spin_arm", false, ModelKind::Perturbation);
        let metre = h.iter().find(|s| s.1.abs() > 1.0).unwrap().0;
        let at = |reason: fn(&ValidityReason) -> bool| {
            outcome
                .violations
                .iter()
                .find(|v| reason(&v.reason))
                .map(|v| v.t)
        };
        let spin = at(|r| *r == ValidityReason::Spin).expect("spin rule");
        let growth = at(|r| matches!(r, ValidityReason::Growth { mode: 0 })).expect("growth");
        assert!(
            spin < metre,
            "Ω_s = {rate}: spin rule at {spin} s, 1 m at {metre} s"
        );
        // The spectrum is sampled every 0.5 s (the default interval): the growth is reported
        // at the first sample after the spin passes ω1.
        let law = quasiflex_runtime::prescribed::AngleLaw::SpinUp {
            rate: f64::from(rate),
            ramp: 15.0,
        };
        let w1 = 1.875_104_068_711_961_f64.powi(2) * (1.4e4_f64 / (1.2 * 1e4)).sqrt();
        let passes = (0..20_000)
            .map(|k| k as f64 * 1e-3)
            .find(|&t| law.at(t).1 > w1)
            .unwrap();
        assert!(
            growth > passes && growth <= passes + 0.5 + 1e-9,
            "Ω_s = {rate}: growth reported at {growth} s, the spin passes ω1 at {passes} s"
        );
        let (_, stiff) = run(rate, "spin_arm", true, ModelKind::Perturbation);
        assert!(
            stiff.violations.is_empty(),
            "Ω_s = {rate}: {:?}",
            stiff.violations
        );
    }
    // The monitor's spectrum at the steady spin after T_s against the fitted growth.
    let h = tip_history(4, "spin_arm", false, ModelKind::Perturbation);
    let at = |t: f64| h.iter().find(|s| (s.0 - t).abs() < 1e-9).unwrap().1.abs();
    let fitted = (at(20.0).ln() - at(17.0).ln()) / 3.0;
    let scene = Scene::from_toml_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenes/spinup_4.toml"
        ))
        .unwrap(),
        "spinup_4.toml",
    )
    .unwrap();
    let loads = LoadSet::new(vec![LoadProfile::zero()]);
    let mut ode = PrescribedPerturbationOde::<_, _, 3, 3, 7, 7, 20>::new(
        quasiflex_bodies::spin_arm::SpinArm,
        loads,
        scene.prescribed,
        [0.0; 3],
    )
    .unwrap();
    let t = 17.0;
    let e = ode.eval(t, &SVector::zeros(), false).unwrap();
    let a = ode
        .frozen_matrix(t, &e.state.0, &e.state.1, &e.rates.1)
        .unwrap();
    // y1 and x1 without their rigid entries (all prescribed).
    let retained: Vec<usize> = (3..7).chain(10..14).collect();
    let u = spectral::unstable(&a, &retained, &ode.layout(4), 1e-2).unwrap();
    assert_eq!(u.len(), 1, "{u:?}");
    assert_eq!(u[0].mode, Some(0));
    let lambda = u[0].value.re;
    assert!(
        (lambda / fitted - 1.0).abs() < 0.01,
        "spectral {lambda} vs fitted {fitted}"
    );
}
