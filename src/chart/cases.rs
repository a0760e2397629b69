//! The chart's grid: every model × integrator ladder (RK4 steps, Dormand–Prince tolerances,
//! exponential RK4 steps, the split schemes' steps, the full model's implicit schemes' steps)
//! and the reference's settings.

use quasiflex_runtime::{IntegratorSpec, ModelKind, Scheme};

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

/// One run of the chart.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    pub model: ModelKind,
    pub integrator: &'static str,
    pub setting: f64,
    pub scheme: Scheme,
}

pub fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for model in [ModelKind::Rigid, ModelKind::Perturbation, ModelKind::Full] {
        for h in RK4_STEPS {
            out.push(Case {
                model,
                integrator: "rk4",
                setting: h,
                scheme: Scheme::Spec(IntegratorSpec::Rk4 { step: h }),
            });
        }
        for r in DP_RTOLS {
            out.push(Case {
                model,
                integrator: "dopri5",
                setting: r,
                scheme: Scheme::Spec(dopri(r)),
            });
        }
        for h in EXP_STEPS {
            out.push(Case {
                model,
                integrator: "exp_rk4",
                setting: h,
                scheme: Scheme::Spec(IntegratorSpec::ExpRk4 { step: h }),
            });
        }
        if model == ModelKind::Perturbation {
            for h in SPLIT_STEPS {
                out.push(Case {
                    model,
                    integrator: "split",
                    setting: h,
                    scheme: Scheme::Split { h },
                });
            }
            // The perturbation model runs an implicit spec split (RK4 + generalized-α).
            for h in SPLIT_STEPS {
                out.push(Case {
                    model,
                    integrator: "split_alpha_0.8",
                    setting: h,
                    scheme: Scheme::Spec(generalized_alpha(h)),
                });
            }
        }
        if model == ModelKind::Full {
            for h in IMPLICIT_STEPS {
                out.push(Case {
                    model,
                    integrator: "trapezoidal",
                    setting: h,
                    scheme: Scheme::Spec(IntegratorSpec::Trapezoidal { step: h }),
                });
            }
            for h in IMPLICIT_STEPS {
                out.push(Case {
                    model,
                    integrator: "gen_alpha_0.8",
                    setting: h,
                    scheme: Scheme::Spec(generalized_alpha(h)),
                });
            }
        }
    }
    out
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
