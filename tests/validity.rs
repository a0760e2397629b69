//! The validity monitors on real runs (theory §6.1–6.2): the spectral monitor's growth rate
//! against the fitted growth of actual runs, and the messages of a slew driven far beyond the
//! linear deformation field, for the full and the perturbation model.

use quasiflex::record::Sink;
use quasiflex::run::simulate;
use quasiflex_bodies::REGISTRY;
use quasiflex_runtime::{
    Body, ModelKind, Observation, Scene, Scheme, SimulateError, ValidityReason, Violation,
};

fn body(name: &str) -> &'static dyn Body {
    REGISTRY.get(name).unwrap()
}

/// Records `(t, y)` at every output time.
#[derive(Default)]
struct Trace(Vec<(f64, Vec<f64>)>);

impl Sink for Trace {
    fn record(&mut self, _: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()> {
        self.0.push((o.t, o.y.to_vec()));
        Ok(())
    }
}

fn scene(text: &str) -> Scene {
    Scene::from_toml_str(text, "test.toml").unwrap()
}

/// Least-squares slope of `ln |v|` against `t`.
fn log_slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (st, sl) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, v)| (a + t, b + v.abs().ln()));
    let (mt, ml) = (st / n, sl / n);
    let (num, den) = points.iter().fold((0.0, 0.0), |(a, b), (t, v)| {
        (a + (t - mt) * (v.abs().ln() - ml), b + (t - mt) * (t - mt))
    });
    num / den
}

/// theory §6.1: the mass-centre beam spinning freely at Ω = 100 rad/s, above its first
/// free–free frequency (≈ 90 rad/s): without geometric stiffening the first mode diverges at
/// `√(Ω² − ω1²)`. The spectral monitor's growth rate (eigenvalues of the frozen first-order
/// system, rigid ones excluded by their eigenvectors) equals the exponential growth fitted to
/// the first mode of the perturbation run and of the full model's run within 1 %, and the
/// closed form to 1e-6; the carrying mode is `q_0`.
#[test]
fn spectral_growth_rate_is_the_runs_growth() {
    let b = body("planar_beam");
    let spin = 100.0;
    let w1 = b.info().first_frequency;
    assert!((w1 - 90.06).abs() < 0.1, "first free-free frequency {w1}");
    let closed = (spin * spin - w1 * w1).sqrt();
    let text = |model: &str| {
        format!(
            "body = \"planar_beam\"\nduration = 0.5\noutput_interval = 0.005\nmodel = \"{model}\"\n\
             [integrator]\nmethod = \"dopri5\"\nrtol = 1e-11\natol = 1e-20\n\
             [initial]\nomega = {spin}\nq = [1e-12, 0.0, 0.0, 0.0]\n"
        )
    };
    let mut rates = Vec::new();
    let mut spectral = None;
    for model in ["perturbation", "full"] {
        let s = scene(&text(model));
        let mut trace = Trace::default();
        let kind = s.model;
        let sim = simulate(
            &s,
            "test.toml",
            b,
            kind,
            Scheme::Spec(s.integrator),
            &mut trace,
        )
        .unwrap();
        // The linear phase after the decaying e^{−λt} half of cosh has gone (t > 0.2 s: e^{−2λt}
        // < 1e-7), modal amplitude still below 1e-2 (a 9 mm tip deflection).
        let q0: Vec<(f64, f64)> = trace
            .0
            .iter()
            .filter(|(t, _)| *t >= 0.2)
            .map(|(t, y)| (*t, y[3]))
            .collect();
        assert!(q0.last().unwrap().1.abs() < 1e-2, "{:?}", q0.last());
        rates.push((model, log_slope(&q0)));
        if kind == ModelKind::Perturbation {
            let growth: Vec<&Violation> = sim
                .violations
                .iter()
                .filter(|v| matches!(v.reason, ValidityReason::Growth { .. }))
                .collect();
            assert_eq!(growth.len(), 1, "{:?}", sim.violations);
            assert_eq!(growth[0].t, 0.0, "unstable from the start");
            assert_eq!(growth[0].reason, ValidityReason::Growth { mode: 0 });
            spectral = Some(growth[0].value);
        } else {
            assert!(
                sim.violations
                    .iter()
                    .all(|v| v.reason != ValidityReason::Deflection)
            );
        }
    }
    let spectral = spectral.unwrap();
    eprintln!(
        "spectral {spectral:.6} 1/s, closed form √(Ω² − ω1²) = {closed:.6}, fitted {rates:?}"
    );
    assert!(
        (spectral / closed - 1.0).abs() < 1e-6,
        "{spectral} vs {closed}"
    );
    for (model, fitted) in rates {
        assert!(
            (fitted / spectral - 1.0).abs() < 1e-4, // the brief asks 1 %; measured 3e-8
            "{model}: fitted {fitted} vs spectral {spectral}"
        );
    }
}

/// Below the first frequency the same spin is stable: the monitor is silent.
#[test]
fn spectral_monitor_is_silent_below_the_first_frequency() {
    let b = body("planar_beam");
    let s = scene(
        "body = \"planar_beam\"\nduration = 0.5\noutput_interval = 0.01\nmodel = \"perturbation\"\n\
         [integrator]\nmethod = \"dopri5\"\nrtol = 1e-9\natol = 1e-14\n\
         [initial]\nomega = 80.0\nq = [1e-6, 0.0, 0.0, 0.0]\n[validity]\nspin_ratio = 1.0\n",
    );
    let sim = simulate(
        &s,
        "t",
        b,
        s.model,
        Scheme::Spec(s.integrator),
        &mut Trace::default(),
    )
    .unwrap();
    assert!(sim.violations.is_empty(), "{:?}", sim.violations);
}

/// The shipped slew with the torque raised to 5e4 N m on the 16-mode beam: `model`
/// and its integrator, and the `[validity]` lines to append.
fn hard_slew(model: &str, validity: &str) -> Scene {
    let shipped =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/slew.toml")).unwrap();
    let mut text = shipped
        .replace("body = \"planar_beam\"", "body = \"planar_beam_n16\"")
        .replace("amplitude = 0.9", "amplitude = 5e4");
    if model == "full" {
        text = text
            .replace("model = \"perturbation\"", "model = \"full\"")
            .replace(
                "method = \"exp_rk4\"\nstep = 5e-3",
                "method = \"dopri5\"\nrtol = 1e-8\natol = 1e-10",
            );
    }
    assert!(text.contains("5e4") && text.contains(model), "{text}");
    scene(&format!("{text}\n{validity}"))
}

const SLOPE: &str =
    "linear deformation field invalid at t = 0.08 s: max|∂u/∂x| = 1.192e-1 exceeds 1.000e-1";

/// Beyond validity, every model says so: the full model completes (a 24 m tip deflection of a
/// 2 m beam) but warns at 0.08 s that the slope and at 0.16 s that the deflection left the
/// linear field; the perturbation model's overflow at 0.62 s is reported with the same two
/// crossings before it (the model's failure, not the integrator's). With `action = "stop"`
/// both end at the first crossing with a typed error.
#[test]
fn a_slew_beyond_validity_says_so_in_both_models() {
    let b = body("planar_beam_n16");
    let full = hard_slew("full", "");
    let mut trace = Trace::default();
    let sim = simulate(
        &full,
        "slew.toml",
        b,
        ModelKind::Full,
        Scheme::Spec(full.integrator),
        &mut trace,
    )
    .unwrap();
    let max_tip = trace
        .0
        .iter()
        .map(|(_, y)| b.info().tip_deflection(y).abs())
        .fold(0.0, f64::max);
    assert!(
        max_tip > 20.0,
        "the full model runs to a {max_tip} m tip deflection"
    );
    let messages: Vec<String> = sim.violations.iter().map(|v| v.to_string()).collect();
    assert_eq!(messages[0], SLOPE, "{messages:?}");
    assert!(
        messages.contains(
            &"linear deformation field invalid at t = 0.16 s: max|Φq|/ℓ = 5.063e-2 exceeds 5.000e-2"
                .to_string()
        ),
        "{messages:?}"
    );
    assert!(sim.warnings.contains(&SLOPE.to_string()));

    let pert = hard_slew("perturbation", "");
    let e = simulate(
        &pert,
        "slew.toml",
        b,
        ModelKind::Perturbation,
        Scheme::Spec(pert.integrator),
        &mut Trace::default(),
    )
    .unwrap_err();
    let e = e
        .downcast::<SimulateError>()
        .unwrap_or_else(|e| panic!("{e:#}"));
    let SimulateError::Invalidated { error, violations } = &e else {
        panic!("{e}");
    };
    assert!(error.to_string().starts_with("non-finite"), "{error}");
    assert_eq!(violations[0].to_string(), SLOPE);
    let message = e.to_string();
    assert!(
        message.contains(
            "but the model had left its validity before: linear deformation field invalid at t = 0.08 s: max|∂u/∂x| = 1.192e-1"
        ) && message.contains("max|Φq|/ℓ = 5.079e-2 exceeds 5.000e-2"),
        "{message}"
    );

    for model in ["full", "perturbation"] {
        let s = hard_slew(model, "[validity]\naction = \"stop\"\n");
        let e = simulate(
            &s,
            "slew.toml",
            b,
            s.model,
            Scheme::Spec(s.integrator),
            &mut Trace::default(),
        )
        .unwrap_err()
        .downcast::<SimulateError>()
        .unwrap();
        let SimulateError::Validity { t, violation } = &e else {
            panic!("{model}: {e}");
        };
        assert_eq!(
            (*t, violation.reason),
            (0.08, ValidityReason::Slope),
            "{model}"
        );
        assert_eq!(
            e.to_string(),
            format!("{SLOPE} (stopped: the scene's [validity] action is \"stop\")")
        );
    }
}

/// `[validity] action = "off"`: no measure is taken and nothing is reported, and the motion is
/// the monitored run's bit for bit (the monitors only observe). The full model's run beyond
/// validity completes silently; the perturbation model's overflow is reported as the
/// integrator's own failure, not as one after a crossing.
#[test]
fn monitors_off_report_nothing_and_change_no_state() {
    let b = body("planar_beam_n16");
    let (warned, off) = (
        hard_slew("full", ""),
        hard_slew("full", "[validity]\naction = \"off\"\n"),
    );
    let (mut t_warned, mut t_off) = (Trace::default(), Trace::default());
    let run = |s: &Scene, trace: &mut Trace| {
        simulate(
            s,
            "slew.toml",
            b,
            s.model,
            Scheme::Spec(s.integrator),
            trace,
        )
        .unwrap()
    };
    let sim_warned = run(&warned, &mut t_warned);
    let sim_off = run(&off, &mut t_off);
    assert!(!sim_warned.violations.is_empty());
    assert!(sim_off.violations.is_empty() && sim_off.warnings.is_empty());
    assert_eq!(t_warned.0, t_off.0);

    let pert = hard_slew("perturbation", "[validity]\naction = \"off\"\n");
    let e = simulate(
        &pert,
        "slew.toml",
        b,
        ModelKind::Perturbation,
        Scheme::Spec(pert.integrator),
        &mut Trace::default(),
    )
    .unwrap_err()
    .downcast::<SimulateError>()
    .unwrap();
    let SimulateError::Integrate(error) = &e else {
        panic!("{e}");
    };
    assert!(error.to_string().starts_with("non-finite"), "{error}");
}

/// A rest-to-rest slew from rest (the shipped slew, 16 modes, both models) warns of nothing:
/// both rigid rates start at zero, and the rate ratio is measured against the first elastic
/// frequency there.
#[test]
fn a_slew_from_rest_warns_of_nothing() {
    let b = body("planar_beam_n16");
    let shipped =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/slew.toml")).unwrap();
    for model in [ModelKind::Perturbation, ModelKind::Full] {
        let s = scene(&shipped.replace("body = \"planar_beam\"", "body = \"planar_beam_n16\""));
        let sim = simulate(
            &s,
            "slew.toml",
            b,
            model,
            Scheme::Spec(s.integrator),
            &mut Trace::default(),
        )
        .unwrap();
        assert!(
            sim.warnings.is_empty() && sim.violations.is_empty(),
            "{model:?}: {:?}",
            sim.warnings
        );
    }
}
