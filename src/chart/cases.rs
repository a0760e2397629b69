//! The integrators the chart and the stability maps run (one list, [`METHODS`]), the chart's
//! grid (every model × method ladder: RK4 steps, Dormand–Prince tolerances, exponential RK4
//! steps, the split schemes' steps, the full model's implicit schemes' steps) and the
//! reference's settings.

use quasiflex_runtime::{IntegratorSpec, ModelKind, MotionKind, Scheme};

/// RK4 steps, s.
pub const RK4_STEPS: [f64; 6] = [1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4];
/// Dormand–Prince relative tolerances (atol = 1e-3 · rtol).
/// (Not tighter than 1e-10: at 1e-12 Dormand–Prince agrees with the reference only to about
/// 2e-10 of the tip deflection.)
pub const DP_RTOLS: [f64; 8] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
/// Exponential RK4 steps, s. Finer steps reach the reference's own round-off (tip errors
/// ~1e-18 m on the slew), where the chart would measure the reference, not the run.
pub const EXP_STEPS: [f64; 4] = [1e-2, 5e-3, 2e-3, 1e-3];
/// Split-scheme steps, s.
pub const SPLIT_STEPS: [f64; 7] = [1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4];
/// Split-scheme steps on a spatial body, s: each step assembles and factors the dense
/// first-order matrix (48 × 48 for the spacecraft, 140 µs a step measured, five times the full
/// model's trapezoidal step), so the whole ladder on the 80 s slew would take about 12 minutes
/// (estimated from a 1 s chart); at 1e-3 s they reach 8e-5 of the peak tip, where other schemes are
/// cheaper.
pub const SPATIAL_SPLIT_STEPS: [f64; 4] = [1e-2, 5e-3, 2e-3, 1e-3];
/// Steps of the full model's implicit schemes (trapezoidal, generalized-α), s: they stay
/// stable far beyond RK4's limit, so the ladder starts at the output interval.
pub const IMPLICIT_STEPS: [f64; 6] = [1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4];
/// The generalized-α damping charted (a usual choice: the highest modes lose 20 % a step).
pub const RHO_INF: f64 = 0.8;
/// Reference step (exponential RK4 on the full model) and the halved one its convergence is
/// checked against. Exponential RK4 is the reference because it is the most accurate scheme
/// charted (the stiff modes are exact in it); Dormand–Prince at `DP_CHECK_RTOL`, an
/// independent integrator, is compared with it as well.
pub const REF_STEP: f64 = 1e-4;
pub const CHECK_STEP: f64 = 5e-5;
pub const DP_CHECK_RTOL: f64 = 1e-12;
/// Mode counts charted (where the body has a variant).
pub const MODE_LADDER: [usize; 5] = [1, 2, 4, 8, 16];

pub fn dopri(rtol: f64) -> IntegratorSpec {
    IntegratorSpec::Dopri5 {
        rtol,
        atol: 1e-3 * rtol,
        h_max: None,
        max_steps: None,
    }
}

/// What a method's setting is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setting {
    /// A fixed step, s.
    Step,
    /// A relative tolerance (adaptive step).
    Tolerance,
}

/// An integrator as `chart` and `stability` run it.
#[derive(Clone, Copy)]
pub struct Method {
    /// Name in CSVs, legends and `--integrators`.
    pub name: &'static str,
    pub setting: Setting,
    /// The models it integrates.
    pub models: &'static [ModelKind],
    /// The chart's ladder of settings.
    pub chart_ladder: &'static [f64],
    /// The chart's ladder on a spatial body, where it differs.
    pub spatial_ladder: Option<&'static [f64]>,
    /// Order of accuracy (of the solution for a step method; Dormand–Prince's fifth): the
    /// planner's Richardson estimate uses it.
    pub order: i32,
    /// The scheme at one setting.
    pub scheme: fn(f64) -> Scheme,
}

const ALL_MODELS: &[ModelKind] = &[ModelKind::Rigid, ModelKind::Perturbation, ModelKind::Full];

fn rk4(h: f64) -> Scheme {
    Scheme::Spec(IntegratorSpec::Rk4 { step: h })
}
fn dopri_scheme(rtol: f64) -> Scheme {
    Scheme::Spec(dopri(rtol))
}
fn exp_rk4_scheme(h: f64) -> Scheme {
    Scheme::Spec(exp_rk4(h))
}
fn split(h: f64) -> Scheme {
    Scheme::Split { h }
}
fn trapezoidal(h: f64) -> Scheme {
    Scheme::Spec(IntegratorSpec::Trapezoidal { step: h })
}
fn gen_alpha(h: f64) -> Scheme {
    Scheme::Spec(generalized_alpha(h))
}

/// Every integrator charted and mapped, in chart order: adding a scheme is one line here.
#[rustfmt::skip]
pub const METHODS: &[Method] = &[
    Method { name: "rk4", setting: Setting::Step, models: ALL_MODELS, chart_ladder: &RK4_STEPS, spatial_ladder: None, order: 4, scheme: rk4 },
    Method { name: "dopri5", setting: Setting::Tolerance, models: ALL_MODELS, chart_ladder: &DP_RTOLS, spatial_ladder: None, order: 5, scheme: dopri_scheme },
    Method { name: "exp_rk4", setting: Setting::Step, models: ALL_MODELS, chart_ladder: &EXP_STEPS, spatial_ladder: None, order: 4, scheme: exp_rk4_scheme },
    Method { name: "split", setting: Setting::Step, models: &[ModelKind::Perturbation], chart_ladder: &SPLIT_STEPS, spatial_ladder: Some(&SPATIAL_SPLIT_STEPS), order: 2, scheme: split },
    // The perturbation model runs an implicit spec split (RK4 + generalized-α, one linear solve).
    Method { name: "split_alpha_0.8", setting: Setting::Step, models: &[ModelKind::Perturbation], chart_ladder: &SPLIT_STEPS, spatial_ladder: Some(&SPATIAL_SPLIT_STEPS), order: 2, scheme: gen_alpha },
    Method { name: "trapezoidal", setting: Setting::Step, models: &[ModelKind::Full], chart_ladder: &IMPLICIT_STEPS, spatial_ladder: None, order: 2, scheme: trapezoidal },
    Method { name: "gen_alpha_0.8", setting: Setting::Step, models: &[ModelKind::Full], chart_ladder: &IMPLICIT_STEPS, spatial_ladder: None, order: 2, scheme: gen_alpha },
];

/// One run of the chart.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    pub model: ModelKind,
    pub integrator: &'static str,
    pub kind: Setting,
    pub setting: f64,
    pub scheme: Scheme,
}

/// Every (model, method) pair, models outermost: the chart's lines and the stability maps.
pub fn lines() -> Vec<(ModelKind, &'static Method)> {
    ALL_MODELS
        .iter()
        .flat_map(|&model| {
            METHODS
                .iter()
                .filter(move |m| m.models.contains(&model))
                .map(move |m| (model, m))
        })
        .collect()
}

/// The chart's runs on a body of `motion`.
pub fn cases(motion: MotionKind) -> Vec<Case> {
    lines()
        .into_iter()
        .flat_map(move |(model, m)| {
            let ladder = match (motion, m.spatial_ladder) {
                (MotionKind::Spatial, Some(l)) => l,
                _ => m.chart_ladder,
            };
            ladder.iter().map(move |&s| Case {
                model,
                integrator: m.name,
                kind: m.setting,
                setting: s,
                scheme: (m.scheme)(s),
            })
        })
        .collect()
}

pub fn model_name(m: ModelKind) -> &'static str {
    match m {
        ModelKind::Rigid => "rigid",
        ModelKind::Perturbation => "perturbation",
        ModelKind::Full => "full",
    }
}

/// Exponential RK4 at step `step`, s.
pub fn exp_rk4(step: f64) -> IntegratorSpec {
    IntegratorSpec::ExpRk4 { step }
}

/// Generalized-α at step `step`, s, with the charted [`RHO_INF`].
pub fn generalized_alpha(step: f64) -> IntegratorSpec {
    IntegratorSpec::GeneralizedAlpha {
        step,
        rho_inf: RHO_INF,
    }
}
