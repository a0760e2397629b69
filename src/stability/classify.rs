//! How a cell of a stability map is classed: accurate, stable but inaccurate, or failed with
//! its kind. Every failure is classed by its error variant in one place, [`failure`].

use crate::chart::measure::{DIVERGED_TIP, Trace, max_diff};
use quasiflex_runtime::{IntegrateError, SimulateError};

/// Why a run failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// The state became non-finite, or the tip error grew past `DIVERGED_TIP` (10) × the tip
    /// scale ([`tip_scale`]).
    BlowUp,
    /// A validity monitor stopped the run (a [`SimulateError`] other than integration).
    MonitorStop,
    /// The adaptive step control gave up: the step fell below the resolvable size, or the
    /// step budget was used up (the reason says which).
    StepLimit,
    /// An implicit step's Newton iteration did not converge.
    Newton,
    /// Anything else (a model error, a setting the scheme refuses).
    Other,
}

/// A cell's class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// Error at most the tolerance.
    Accurate,
    /// Completed without growth, error above the tolerance.
    Inaccurate,
    /// Completed, but the reference at its parameter value failed: nothing to measure against.
    Unchecked,
    Failed(Failure),
}

impl Class {
    /// Every class, in legend order.
    pub const ALL: [Class; 8] = [
        Class::Accurate,
        Class::Inaccurate,
        Class::Failed(Failure::BlowUp),
        Class::Failed(Failure::MonitorStop),
        Class::Failed(Failure::StepLimit),
        Class::Failed(Failure::Newton),
        Class::Failed(Failure::Other),
        Class::Unchecked,
    ];

    /// The name in the CSV's `class` column and the summary.
    pub fn name(self) -> &'static str {
        match self {
            Class::Accurate => "accurate",
            Class::Inaccurate => "inaccurate",
            Class::Unchecked => "unchecked",
            Class::Failed(f) => match f {
                Failure::BlowUp => "blow-up",
                Failure::MonitorStop => "monitor-stop",
                Failure::StepLimit => "step-limit",
                Failure::Newton => "newton",
                Failure::Other => "other-failure",
            },
        }
    }

    /// The legend's words.
    pub fn legend(self) -> &'static str {
        match self {
            Class::Accurate => "accurate",
            Class::Inaccurate => "stable, inaccurate",
            Class::Unchecked => "completed, no reference",
            Class::Failed(f) => match f {
                Failure::BlowUp => "blow-up (non-finite / growth)",
                Failure::MonitorStop => "validity monitor stop",
                Failure::StepLimit => "step collapse / step budget",
                Failure::Newton => "Newton failure",
                Failure::Other => "other failure",
            },
        }
    }

    /// One letter drawn in the cell, so that the map reads without colour.
    pub fn letter(self) -> &'static str {
        match self {
            Class::Accurate => "A",
            Class::Inaccurate => "i",
            Class::Unchecked => "?",
            Class::Failed(f) => match f {
                Failure::BlowUp => "B",
                Failure::MonitorStop => "M",
                Failure::StepLimit => "S",
                Failure::Newton => "N",
                Failure::Other => "X",
            },
        }
    }

    pub fn is_failure(self) -> bool {
        matches!(self, Class::Failed(_))
    }
}

/// The kind of a failed run and the time it failed at, s (if the error says).
pub fn failure(e: &SimulateError) -> (Failure, Option<f64>) {
    match e {
        SimulateError::Integrate(e) => match e {
            IntegrateError::NonFinite { t, .. } | IntegrateError::SingularMassMatrix { t } => {
                (Failure::BlowUp, Some(*t))
            }
            IntegrateError::StepSizeTooSmall { t, .. } | IntegrateError::MaxSteps { t, .. } => {
                (Failure::StepLimit, Some(*t))
            }
            IntegrateError::NewtonFailed { t, .. } => (Failure::Newton, Some(*t)),
            IntegrateError::Model { t, .. } => (Failure::Other, Some(*t)),
            IntegrateError::InvalidSetting { .. } => (Failure::Other, None),
        },
        SimulateError::Validity { t, .. } => (Failure::MonitorStop, Some(*t)),
        // A failure after the model left its validity (the monitors warned, the run went on):
        // classed by how the integration failed; the reason column carries the warnings.
        SimulateError::Invalidated { error, .. } => {
            failure(&SimulateError::Integrate(error.clone()))
        }
        SimulateError::Driver(_)
        | SimulateError::StateSize { .. }
        | SimulateError::SchemeNotForModel(_)
        | SimulateError::PrescribedNotForModel(_)
        | SimulateError::PrescribedSingular
        | SimulateError::NotGenerated(_) => (Failure::Other, None),
    }
}

/// A completed run's errors against its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Errors {
    /// Largest tip error over the output times / the reference's largest |tip|.
    pub tip_rel: f64,
    /// Largest attitude error, rad.
    pub theta: f64,
    /// The first output time at which the tip error passed the growth bound, s.
    pub grew_at: Option<f64>,
}

impl Errors {
    /// The figure the class is decided on: the larger of the relative tip error and the
    /// attitude error in rad (an attitude off by 0.01 rad is as wrong as a tip off by 1 %).
    pub fn error(&self) -> f64 {
        self.tip_rel.max(self.theta)
    }
}

/// Tip errors are measured against at least this fraction of the body's length `ℓ`: a
/// reference that hardly deflects (a mode the loads do not excite, max|tip| ~1e-20 m) would
/// otherwise class an adaptive run's tolerance-sized noise as growth.
pub const TIP_FLOOR: f64 = 1e-6;

/// The scale of tip errors: the reference's largest |tip|, at least [`TIP_FLOOR`] · `length`.
pub fn tip_scale(reference: &Trace, length: f64) -> f64 {
    reference.tip_scale().max(TIP_FLOOR * length)
}

/// The errors of `run` against `reference` (same output times; a shorter run is measured on
/// the times it reached) for a body of length `length`, m.
pub fn errors(run: &Trace, reference: &Trace, length: f64) -> Errors {
    let scale = tip_scale(reference, length);
    let grew_at = run
        .tip
        .iter()
        .zip(&reference.tip)
        .zip(&run.t)
        // A NaN tip has grown too.
        .find(|((a, b), _)| (*a - *b).abs() > DIVERGED_TIP * scale || a.is_nan())
        .map(|(_, t)| *t);
    Errors {
        tip_rel: max_diff(&run.tip, &reference.tip) / scale,
        theta: run.attitude_error(reference),
        grew_at,
    }
}

/// The class of a completed run with errors `e` at tolerance `tol`.
pub fn completed(e: &Errors, tol: f64) -> Class {
    if e.grew_at.is_some() || !e.error().is_finite() {
        Class::Failed(Failure::BlowUp)
    } else if e.error() <= tol {
        Class::Accurate
    } else {
        Class::Inaccurate
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::measure::Attitude;

    fn trace(tip: &[f64], theta: &[f64]) -> Trace {
        Trace {
            t: (0..tip.len()).map(|k| k as f64).collect(),
            attitude: theta.iter().map(|&a| Attitude::Angle(a)).collect(),
            tip: tip.to_vec(),
        }
    }

    #[test]
    fn failures_are_classed_by_variant() {
        let kind = |e: IntegrateError| failure(&SimulateError::Integrate(e));
        assert_eq!(
            kind(IntegrateError::NonFinite {
                t: 1.5,
                what: "state".into()
            }),
            (Failure::BlowUp, Some(1.5))
        );
        assert_eq!(
            kind(IntegrateError::StepSizeTooSmall { t: 2.0, h: 1e-20 }),
            (Failure::StepLimit, Some(2.0))
        );
        assert_eq!(
            kind(IntegrateError::MaxSteps {
                t: 3.0,
                max_steps: 10
            }),
            (Failure::StepLimit, Some(3.0))
        );
    }

    #[test]
    fn errors_grow_and_classes() {
        let reference = trace(&[0.0, 1e-3, -2e-3], &[0.0, 0.1, 0.2]);
        // Tip off by 1e-5 m of max|tip| 2e-3 m: 0.5 %; θ off by 1e-3 rad.
        let close = trace(&[0.0, 1e-3 + 1e-5, -2e-3], &[0.0, 0.101, 0.2]);
        let e = errors(&close, &reference, 2.0);
        assert!((e.tip_rel - 5e-3).abs() < 1e-12 && (e.theta - 1e-3).abs() < 1e-12);
        assert_eq!(completed(&e, 1e-2), Class::Accurate);
        assert_eq!(completed(&e, 1e-3), Class::Inaccurate);
        // Past 10 × max|tip| at the third output time, and NaN (ignored by max) at the second.
        let grown = trace(&[0.0, f64::NAN, 1.0], &[0.0, 0.1, 0.2]);
        let e = errors(&grown, &reference, 2.0);
        assert_eq!(e.grew_at, Some(1.0));
        assert_eq!(completed(&e, 1e-2), Class::Failed(Failure::BlowUp));
        // A tip of round-off size is measured against TIP_FLOOR · ℓ, not against itself.
        let tiny = trace(&[1e-20, 0.0, 0.0], &[0.0; 3]);
        assert_eq!(tip_scale(&tiny, 2.0), 2e-6);
        let e = errors(&trace(&[0.0; 3], &[0.0; 3]), &tiny, 2.0);
        assert!(e.grew_at.is_none() && e.tip_rel == 1e-20 / (TIP_FLOOR * 2.0));
    }
}
