//! Integrating `ż = F(t, z)` with fixed-size state: the system ([`OdeSystem`]), a run you can
//! step ([`Solver`]), and the integrators that start one ([`Integrator`]): classical RK4 with a
//! fixed step ([`Rk4`]) and adaptive Dormand–Prince 5(4) with dense output ([`Dopri5`]; Hairer,
//! Nørsett & Wanner, *Solving ODEs I*, II.4–II.6, the coefficients of `dopri5.f`) live here; the
//! exponential, implicit and split schemes in their own modules start solvers of the same kind.
//!
//! Every integrator runs forward from `t0`. A state that is not finite is never returned: it is
//! either rejected (adaptive) or reported as [`IntegrateError::NonFinite`]. After every accepted
//! step (and never inside one) the system's [`OdeSystem::project`] puts the state back on its
//! constraint (a spatial body's unit quaternion); [`Stats::max_norm_error`] keeps the largest
//! error it removed. [`Integrator::integrate`] is one loop over a [`Solver`]: whatever a run
//! reports through it, a caller stepping the solver itself gets bit for bit.

use nalgebra::SVector;
use std::ops::ControlFlow;

mod any;
mod dopri5;
mod fixed;
mod rk4;

pub use any::AnySolver;
#[cfg(test)]
use dopri5::dp5_step;
pub use dopri5::{Dopri5, Dopri5Solver};
pub use fixed::{FixedMethod, FixedStep};
pub use rk4::{Rk4, Rk4Method};

/// Why a right-hand side could not be evaluated. The integrator adds the time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RhsError {
    /// The mass matrix could be factorised neither by Cholesky nor by LU.
    #[error("mass matrix is singular (Cholesky and LU both failed)")]
    SingularMassMatrix,
    /// A value that must be finite is NaN or infinite.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// What was not finite, e.g. `"ẋ"`.
        what: &'static str,
    },
    /// Any other model-specific failure.
    #[error("{reason}")]
    Model {
        /// Human-readable reason.
        reason: String,
    },
}

/// An ODE `ż = F(t, z)` with `N` states.
pub trait OdeSystem<const N: usize> {
    /// Write `F(t, y)` into `dy`. Must not allocate; `dy`'s previous contents are unspecified.
    fn rhs(
        &mut self,
        t: f64,
        y: &SVector<f64, N>,
        dy: &mut SVector<f64, N>,
    ) -> Result<(), RhsError>;

    /// Number of matrix factorisations performed so far (for [`Stats`]); 0 if none.
    fn factorizations(&self) -> usize {
        0
    }

    /// `∂F/∂z` at `(t, z)` into `jac` (every entry written), for implicit integrators.
    /// `Ok(false)`: the system has no Jacobian of its own and an implicit integrator forms one
    /// by central differences.
    fn jacobian(
        &mut self,
        _t: f64,
        _z: &SVector<f64, N>,
        _jac: &mut nalgebra::SMatrix<f64, N, N>,
    ) -> Result<bool, RhsError> {
        Ok(false)
    }

    /// Times at which `F` or its time derivative jumps (load breakpoints), sorted. Every
    /// integrator ends a step at each instead of stepping across the kink.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Puts the state back on its constraint manifold; every integrator calls it once after
    /// each accepted step, never inside the stages (a spatial model renormalises its
    /// quaternion, [`crate::model::FullModel::project`]). Returns the constraint error from
    /// before the projection (`| |e| − 1 |`), which [`Stats::max_norm_error`] collects. The
    /// default changes nothing and returns 0, so an unconstrained system's numerics are those
    /// without the hook.
    fn project(&mut self, _z: &mut SVector<f64, N>) -> f64 {
        0.0
    }
}

/// A system borrowed mutably is the system: [`Integrator::integrate`] runs its solver on
/// `&mut S`, and a caller keeps the system when the run ends.
impl<const N: usize, S: OdeSystem<N> + ?Sized> OdeSystem<N> for &mut S {
    fn rhs(
        &mut self,
        t: f64,
        y: &SVector<f64, N>,
        dy: &mut SVector<f64, N>,
    ) -> Result<(), RhsError> {
        (**self).rhs(t, y, dy)
    }
    fn factorizations(&self) -> usize {
        (**self).factorizations()
    }
    fn jacobian(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        jac: &mut nalgebra::SMatrix<f64, N, N>,
    ) -> Result<bool, RhsError> {
        (**self).jacobian(t, z, jac)
    }
    fn breakpoints(&self) -> Vec<f64> {
        (**self).breakpoints()
    }
    fn project(&mut self, z: &mut SVector<f64, N>) -> f64 {
        (**self).project(z)
    }
}

/// `sys.project(z)` folded into `stats`: the one call every integrator makes after a step.
pub(crate) fn project_step<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    z: &mut SVector<f64, N>,
    stats: &mut Stats,
) {
    let e = sys.project(z);
    // `f64::max` drops a NaN; a non-finite state is reported by the finiteness check.
    stats.max_norm_error = stats.max_norm_error.max(e);
}

/// Solver statistics of one run. Worth snapshotting in tests: a change in step control shows.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected step attempts (error too large, or a failed trial stage).
    pub rejected: usize,
    /// Right-hand side evaluations.
    pub rhs_evals: usize,
    /// Matrix factorisations reported by the system during the run.
    pub factorizations: usize,
    /// The largest constraint error [`OdeSystem::project`] found after a step (a spatial
    /// body: `| |e| − 1 |` of the quaternion before its renormalisation); 0 without one.
    pub max_norm_error: f64,
}

/// Integration failure, with the time at which it happened.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// The adaptive step fell below the resolvable size: the problem is stiff or singular
    /// near `t`. Loosen the tolerance, use the full model, or check the model at `t`.
    #[error(
        "step size {h:e} too small at t = {t} s (stiff or singular problem; loosen rtol/atol or check the model)"
    )]
    StepSizeTooSmall {
        /// Time, s.
        t: f64,
        /// Last step size tried, s.
        h: f64,
    },
    /// The state or a derivative became NaN or infinite.
    #[error(
        "non-finite {what} at t = {t} s (unstable step or model; reduce the step or tolerance)"
    )]
    NonFinite {
        /// Time, s.
        t: f64,
        /// What was not finite.
        what: String,
    },
    /// The mass matrix could not be factorised.
    #[error("singular mass matrix at t = {t} s (check the body's admissible functions and state)")]
    SingularMassMatrix {
        /// Time, s.
        t: f64,
    },
    /// The step budget was used up before the end time.
    #[error(
        "maximum number of steps ({max_steps}) reached at t = {t} s (raise max_steps or loosen the tolerance)"
    )]
    MaxSteps {
        /// Time reached, s.
        t: f64,
        /// The budget.
        max_steps: usize,
    },
    /// Any other failure of the right-hand side.
    #[error("model error at t = {t} s: {reason}")]
    Model {
        /// Time, s.
        t: f64,
        /// Reason given by the model.
        reason: String,
    },
    /// The Newton iteration of an implicit step did not converge (it diverged, stalled, or
    /// ran out of iterations with the Jacobian refreshed).
    #[error(
        "Newton iteration failed at t = {t} s after {iterations} iterations (last correction {residual:e} of the tolerance; reduce the step)"
    )]
    NewtonFailed {
        /// End time of the failed step, s.
        t: f64,
        /// Iterations spent on the step.
        iterations: usize,
        /// The last Newton correction in units of the tolerance (≤ 1 would have converged).
        residual: f64,
    },
    /// The integrator settings or output times are invalid.
    #[error("invalid integrator setting: {reason}")]
    InvalidSetting {
        /// What is wrong.
        reason: String,
    },
}

impl IntegrateError {
    pub(crate) fn from_rhs(e: RhsError, t: f64) -> Self {
        match e {
            RhsError::SingularMassMatrix => Self::SingularMassMatrix { t },
            RhsError::NonFinite { what } => Self::NonFinite {
                t,
                what: what.to_string(),
            },
            RhsError::Model { reason } => Self::Model { t, reason },
        }
    }
}

/// Result of a run that did not fail.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome<const N: usize> {
    /// Last time reached: the last output time, or the output time at which the observer stopped.
    pub t: f64,
    /// State at `t`.
    pub y: SVector<f64, N>,
    /// Statistics.
    pub stats: Stats,
    /// Whether the observer stopped the run early.
    pub stopped: bool,
}

/// A run in progress: one integrator bound to one system and its state, advanced by its
/// owner (in the spirit of diffsol's `OdeSolverMethod`). Between steps the owner may read the
/// state, replace it ([`Solver::set_state`]), or change the system's inputs through
/// [`Solver::system_mut`] (then [`Solver::restart`], since the right-hand side may jump).
///
/// Steps never pass the *stop time* ([`Solver::stop_time`]) nor a load breakpoint of the
/// system: a step that would is shortened to end there, so a caller that must act at `t`
/// exactly (a sampled controller) sets the stop time to `t` and advances to it.
pub trait Solver<const N: usize> {
    /// The system being integrated.
    type System: OdeSystem<N>;

    /// Time of the current state, s.
    fn time(&self) -> f64;

    /// The current state (after the last accepted step, projected).
    fn state(&self) -> &SVector<f64, N>;

    /// Statistics of the run so far (factorisations include the system's own).
    fn stats(&self) -> Stats;

    /// The system.
    fn system(&self) -> &Self::System;

    /// The system, to change its inputs between steps. A change that makes `F` jump must be
    /// followed by [`Solver::restart`], so that no history of the old `F` is carried on.
    fn system_mut(&mut self) -> &mut Self::System;

    /// The time no step passes, s.
    fn stop_time(&self) -> f64;

    /// Move the stop time (to any time after the current one).
    fn set_stop_time(&mut self, t_stop: f64) -> Result<(), IntegrateError>;

    /// Continue from state `y` at time `t` (finite): what the scheme carried between steps
    /// (Dormand–Prince's first stage and step size history aside, generalized-α's rates, the
    /// split scheme's coefficients) is discarded; the stop time moves to `t` if it was before.
    fn set_state(&mut self, t: f64, y: SVector<f64, N>) -> Result<(), IntegrateError>;

    /// Discard what the scheme carried between steps and re-read the system's breakpoints:
    /// the next step starts as a run does. Call it after changing the system's inputs.
    fn restart(&mut self);

    /// One accepted step (of the scheme's own size, shortened at the stop time and at
    /// breakpoints); returns the new time. At the stop time it is an error.
    fn step(&mut self) -> Result<f64, IntegrateError>;

    /// The state at `t` within the last step (`t` between its start and [`Solver::time`]):
    /// Dormand–Prince's continuous extension (order 4); the fixed-step schemes interpolate by a
    /// cubic Hermite polynomial on the step's end states and rates (order 3, two evaluations of
    /// `F`, counted in [`Stats::rhs_evals`]).
    fn interpolate(&mut self, t: f64) -> Result<SVector<f64, N>, IntegrateError>;

    /// Advance until `t` and return the state there (the stop time moves to `t` if it was
    /// before). The fixed-step schemes end a step on `t` (each stretch between requested times
    /// and breakpoints in equal steps no longer than `h`); Dormand–Prince steps on and returns
    /// its continuous extension at `t`, so its [`Solver::time`] may then be past `t` (but never
    /// past the stop time).
    fn advance_to(&mut self, t: f64) -> Result<SVector<f64, N>, IntegrateError>;
}

/// The [`Solver`] methods that only read or move what every solver holds by the same names
/// (`sys`, `t`, `y`, `t_stop`, `stats`, `factorizations0`: the system's factorisation count
/// at the start, since its counter runs over the system's whole life).
macro_rules! common_solver_methods {
    () => {
        fn time(&self) -> f64 {
            self.t
        }

        fn state(&self) -> &SVector<f64, N> {
            &self.y
        }

        fn stats(&self) -> Stats {
            let mut stats = self.stats;
            stats.factorizations += self.sys.factorizations() - self.factorizations0;
            stats
        }

        fn system(&self) -> &S {
            &self.sys
        }

        fn system_mut(&mut self) -> &mut S {
            &mut self.sys
        }

        fn stop_time(&self) -> f64 {
            self.t_stop
        }

        fn set_stop_time(&mut self, t_stop: f64) -> Result<(), IntegrateError> {
            check_request(t_stop, self.t)?;
            self.t_stop = t_stop;
            Ok(())
        }
    };
}
use common_solver_methods;

/// An integrator: settings from which a [`Solver`] starts.
pub trait Integrator {
    /// The solver it starts on a system `S` of `N` states.
    type Solver<const N: usize, S: OdeSystem<N>>: Solver<N, System = S>;

    /// A solver on `sys` from `(t0, y0)` that steps no further than `t_stop`. Checks the
    /// settings; a scheme that needs set-up work at the initial state (the exponential one's
    /// linear part) does it here.
    fn solver<const N: usize, S: OdeSystem<N>>(
        &self,
        sys: S,
        t0: f64,
        y0: SVector<f64, N>,
        t_stop: f64,
    ) -> Result<Self::Solver<N, S>, IntegrateError>;

    /// Integrate from `(t0, y0)` and call `observer(t, y)` at every time of `t_out`
    /// (non-decreasing, all `≥ t0`; a time equal to `t0` reports `y0`). The run ends at the last
    /// output time, or earlier if the observer returns `ControlFlow::Break(())`. One loop of
    /// [`Solver::advance_to`] over the output times.
    fn integrate<const N: usize, S, O>(
        &self,
        sys: &mut S,
        t0: f64,
        y0: SVector<f64, N>,
        t_out: &[f64],
        observer: O,
    ) -> Result<Outcome<N>, IntegrateError>
    where
        S: OdeSystem<N>,
        O: FnMut(f64, &SVector<f64, N>) -> ControlFlow<()>,
    {
        check_outputs(t0, t_out)?;
        let t_stop = t_out.last().copied().unwrap_or(t0);
        run_outputs(self.solver(sys, t0, y0, t_stop)?, t_out, observer)
    }
}

/// `solver` advanced to each time of `t_out` (checked), `observer` called there; the loop
/// behind [`Integrator::integrate`].
pub(crate) fn run_outputs<const N: usize, V, O>(
    mut solver: V,
    t_out: &[f64],
    mut observer: O,
) -> Result<Outcome<N>, IntegrateError>
where
    V: Solver<N>,
    O: FnMut(f64, &SVector<f64, N>) -> ControlFlow<()>,
{
    for &t in t_out {
        let y = solver.advance_to(t)?;
        if observer(t, &y).is_break() {
            return Ok(Outcome {
                t,
                y,
                stats: solver.stats(),
                stopped: true,
            });
        }
    }
    Ok(Outcome {
        t: solver.time(),
        y: *solver.state(),
        stats: solver.stats(),
        stopped: false,
    })
}

pub(crate) fn check_outputs(t0: f64, t_out: &[f64]) -> Result<(), IntegrateError> {
    if !t0.is_finite() {
        return Err(IntegrateError::InvalidSetting {
            reason: format!("start time {t0} is not finite"),
        });
    }
    let mut prev = t0;
    for &t in t_out {
        if !(t.is_finite() && t >= prev) {
            return Err(IntegrateError::InvalidSetting {
                reason: format!(
                    "output times must be finite, non-decreasing and ≥ t0 = {t0}; got {t} after {prev}"
                ),
            });
        }
        prev = t;
    }
    Ok(())
}

/// `InvalidSetting` unless `(t, y)` is a finite state to start from.
pub(crate) fn check_start<const N: usize>(
    t: f64,
    y: &SVector<f64, N>,
) -> Result<(), IntegrateError> {
    if !t.is_finite() {
        return Err(IntegrateError::InvalidSetting {
            reason: format!("start time {t} is not finite"),
        });
    }
    match first_non_finite(y) {
        Some(i) => Err(IntegrateError::NonFinite {
            t,
            what: format!("initial state component {i}"),
        }),
        None => Ok(()),
    }
}

/// `InvalidSetting` unless a requested time `t` is finite and not before `t_min`.
pub(crate) fn check_request(t: f64, t_min: f64) -> Result<(), IntegrateError> {
    if t.is_finite() && t >= t_min {
        Ok(())
    } else {
        Err(IntegrateError::InvalidSetting {
            reason: format!("requested time {t} is not finite or before {t_min}"),
        })
    }
}

/// Sets subnormal components (|v| < 2.2e-308) to zero. A mode that is never excited decays
/// through the subnormal range under a damping step (RK4 near its stability limit), and
/// subnormal arithmetic is about a hundred times slower on x86: on a 60 s run of the 16-mode
/// slew it made the last 55 s cost four times the first 5. Such values carry no physics.
#[inline]
pub(crate) fn flush_subnormals<const N: usize>(y: &mut SVector<f64, N>) {
    for v in y.iter_mut() {
        if v.is_subnormal() {
            *v = 0.0;
        }
    }
}

pub(crate) fn first_non_finite<const N: usize>(y: &SVector<f64, N>) -> Option<usize> {
    y.iter().position(|v| !v.is_finite())
}

/// `InvalidSetting` unless the fixed step `h` of the scheme `name` is positive and finite.
pub(crate) fn check_step(name: &str, h: f64) -> Result<(), IntegrateError> {
    if h.is_finite() && h > 0.0 {
        Ok(())
    } else {
        Err(IntegrateError::InvalidSetting {
            reason: format!("{name} step must be positive and finite, got {h}"),
        })
    }
}

#[cfg(test)]
mod solver_tests;
#[cfg(test)]
mod tests;
