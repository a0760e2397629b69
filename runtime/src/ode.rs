//! Explicit integrators for `ż = F(t, z)` with fixed-size state: classical RK4 with a fixed step
//! and adaptive Dormand–Prince 5(4) with dense output (Hairer, Nørsett & Wanner, *Solving ODEs I*,
//! II.4–II.6; the coefficients are those of `dopri5.f`).
//!
//! Both integrate forward from `t0` and report the state at requested output times through an
//! observer that may stop the run. A state that is not finite is never returned: it is either
//! rejected (adaptive) or reported as [`IntegrateError::NonFinite`]. After every accepted step
//! (and never inside one) the system's [`OdeSystem::project`] puts the state back on its
//! constraint (a spatial body's unit quaternion); [`Stats::max_norm_error`] keeps the largest
//! error it removed.

use nalgebra::SVector;
use std::ops::ControlFlow;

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

/// An integrator advancing an [`OdeSystem`] forward in time.
pub trait Integrator {
    /// Integrate from `(t0, y0)` and call `observer(t, y)` at every time of `t_out`
    /// (non-decreasing, all `≥ t0`; a time equal to `t0` reports `y0`). The run ends at the last
    /// output time, or earlier if the observer returns `ControlFlow::Break(())`.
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
        O: FnMut(f64, &SVector<f64, N>) -> ControlFlow<()>;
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

/// Classical fourth-order Runge–Kutta with a fixed step.
///
/// Each interval between output times and load breakpoints is split into `⌈Δt/h⌉` equal steps,
/// so output times are hit exactly, no step straddles a jump of the loads and the step never
/// exceeds `h`. Global error `O(h⁴)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    /// Maximum step, s.
    pub h: f64,
    /// Step budget for the whole run.
    pub max_steps: usize,
}

impl Rk4 {
    /// Default step budget: ten million steps.
    pub const DEFAULT_MAX_STEPS: usize = 10_000_000;

    /// RK4 with step `h` (s) and the default step budget.
    pub fn new(h: f64) -> Self {
        Self {
            h,
            max_steps: Self::DEFAULT_MAX_STEPS,
        }
    }
}

/// One classical RK4 step from `(t, y)` with `k1 = F(t, y)` already known.
fn rk4_step<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
    evals: &mut usize,
) -> Result<SVector<f64, N>, IntegrateError> {
    let mut k2 = SVector::zeros();
    let mut k3 = SVector::zeros();
    let mut k4 = SVector::zeros();
    let th = t + 0.5 * h;
    sys.rhs(th, &(y + k1 * (0.5 * h)), &mut k2)
        .map_err(|e| IntegrateError::from_rhs(e, th))?;
    sys.rhs(th, &(y + k2 * (0.5 * h)), &mut k3)
        .map_err(|e| IntegrateError::from_rhs(e, th))?;
    sys.rhs(t + h, &(y + k3 * h), &mut k4)
        .map_err(|e| IntegrateError::from_rhs(e, t + h))?;
    *evals += 3;
    Ok(y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0))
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

/// Equal steps of a fixed-step scheme from `t` to an output time, cut at the load
/// breakpoints on the way.
pub(crate) struct Stretch {
    /// Where the stretch starts.
    start: f64,
    /// Where it ends (an output time or a breakpoint): the time after its last step.
    pub end: f64,
    /// Number of equal steps.
    pub steps: usize,
    /// Their length: `(end − start) / steps`, or a few ulps shorter if `end` is a breakpoint,
    /// so that the last stage samples the loads before the jump (their value at a breakpoint is
    /// already the one after it). Every step has this length: correcting the last one by the
    /// drift of accumulated times would move the state off the time it is reported at (by
    /// ~1e-14 s per output interval: 2e-13 rad in the slew's θ under RK4).
    pub h: f64,
    /// `end` is a load breakpoint: the loads may jump there.
    pub at_break: bool,
}

impl Stretch {
    /// The start time of step `i` (a product, so that it does not drift with `i`).
    pub(crate) fn time(&self, i: usize) -> f64 {
        self.start + i as f64 * self.h
    }
}

/// Cuts the run into [`Stretch`]es: each interval between output times and load breakpoints
/// in `⌈Δt/h_max⌉` equal steps, so that no step straddles a kink of the loads (which would cost
/// a scheme its order) and output times are hit exactly.
pub(crate) struct Stretches {
    breakpoints: Vec<f64>,
    next_break: usize,
    h_max: f64,
}

impl Stretches {
    pub(crate) fn new(breakpoints: Vec<f64>, t0: f64, h_max: f64) -> Self {
        let next_break = breakpoints.partition_point(|&b| b <= t0);
        Self {
            breakpoints,
            next_break,
            h_max,
        }
    }

    /// The next stretch from `t` towards `tout`; `None` once `t` has reached it.
    pub(crate) fn next(&mut self, t: f64, tout: f64) -> Option<Stretch> {
        loop {
            if t >= tout {
                return None;
            }
            let bps = &self.breakpoints;
            while self.next_break < bps.len() && bps[self.next_break] <= t {
                self.next_break += 1;
            }
            let (end, at_break) = match bps.get(self.next_break) {
                Some(&b) if b < tout => (b, true),
                _ => (tout, bps.get(self.next_break) == Some(&tout)),
            };
            // `start + steps·h` is within two ulps of the target: four keep it before a jump.
            let target = if at_break {
                end - 4.0 * f64::EPSILON * end.abs()
            } else {
                end
            };
            if target <= t {
                // A breakpoint within a few ulps of `t` is passed already.
                self.next_break += 1;
                continue;
            }
            let span = target - t;
            // Shave a relative 1e-12 so that span = n·h does not become n + 1 steps.
            let steps = ((span / self.h_max) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
            return Some(Stretch {
                start: t,
                end,
                steps,
                h: span / steps as f64,
                at_break,
            });
        }
    }
}

/// The fixed-step run shared by RK4 and the exponential scheme, in [`Stretches`]:
/// `step(sys, t, y, h, stats)` advances one step, and every new state is checked (finite,
/// subnormals flushed) before the next. `stats` may carry set-up work already counted.
// `Integrator::integrate`'s parameters plus the scheme's step, budget, counters and stepper.
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_fixed<const N: usize, S, O>(
    h_max: f64,
    max_steps: usize,
    sys: &mut S,
    t0: f64,
    y0: SVector<f64, N>,
    t_out: &[f64],
    mut observer: O,
    mut stats: Stats,
    mut step: impl FnMut(
        &mut S,
        f64,
        &SVector<f64, N>,
        f64,
        &mut Stats,
    ) -> Result<SVector<f64, N>, IntegrateError>,
) -> Result<Outcome<N>, IntegrateError>
where
    S: OdeSystem<N>,
    O: FnMut(f64, &SVector<f64, N>) -> ControlFlow<()>,
{
    let f0 = sys.factorizations();
    let mut stretches = Stretches::new(sys.breakpoints(), t0, h_max);
    let (mut t, mut y) = (t0, y0);
    let mut stopped = false;
    for &tout in t_out {
        while let Some(stretch) = stretches.next(t, tout) {
            for i in 0..stretch.steps {
                if stats.steps >= max_steps {
                    return Err(IntegrateError::MaxSteps { t, max_steps });
                }
                let y1 = step(sys, stretch.time(i), &y, stretch.h, &mut stats)?;
                let t1 = if i + 1 == stretch.steps {
                    stretch.end
                } else {
                    stretch.time(i + 1)
                };
                if let Some(k) = first_non_finite(&y1) {
                    return Err(IntegrateError::NonFinite {
                        t: t1,
                        what: format!("state component {k}"),
                    });
                }
                t = t1;
                y = y1;
                project_step(sys, &mut y, &mut stats);
                flush_subnormals(&mut y);
                stats.steps += 1;
            }
        }
        if observer(t, &y).is_break() {
            stopped = true;
            break;
        }
    }
    stats.factorizations = sys.factorizations() - f0;
    Ok(Outcome {
        t,
        y,
        stats,
        stopped,
    })
}

impl Integrator for Rk4 {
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
        check_step("RK4", self.h)?;
        check_outputs(t0, t_out)?;
        let mut k1 = SVector::zeros();
        integrate_fixed(
            self.h,
            self.max_steps,
            sys,
            t0,
            y0,
            t_out,
            observer,
            Stats::default(),
            |sys, t, y, h, stats| {
                sys.rhs(t, y, &mut k1)
                    .map_err(|e| IntegrateError::from_rhs(e, t))?;
                stats.rhs_evals += 1;
                rk4_step(sys, t, y, &k1, h, &mut stats.rhs_evals)
            },
        )
    }
}

/// Adaptive Dormand–Prince 5(4) (FSAL, local extrapolation) with the order-4 continuous
/// extension of Hairer's `dopri5` for output between steps.
///
/// Error control: the embedded error `err_i` of each step is scaled by
/// `sc_i = atol + rtol · max(|y_i|, |y_new,i|)`, and the step is accepted if the RMS norm
/// `‖err/sc‖ ≤ 1`. After an accepted step the next is
/// `h · clamp(safety · err^(−(1/5 − 0.75 β)) · err_prev^β, fac_min, fac_max)` — Gustafsson's PI
/// controller as in Hairer's `dopri5` (β = 0.04; β = 0 is the classical controller), which keeps
/// a stability-limited run (stiff elastic modes) from oscillating between accepted and rejected
/// steps — with `fac_max = 1` right after a rejection; after a rejection
/// `h · max(fac_min, safety · err^(−1/5))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5 {
    /// Relative tolerance (dimensionless).
    pub rtol: f64,
    /// Absolute tolerance, in the units of each state component.
    pub atol: f64,
    /// First step, s; `None` chooses it from the problem (Hairer's `hinit`).
    pub h_init: Option<f64>,
    /// Largest step, s (`∞` by default). Set it below the shortest load pulse so no pulse is
    /// stepped over.
    pub h_max: f64,
    /// Budget of step attempts (accepted + rejected) for the whole run.
    pub max_steps: usize,
    /// Safety factor of the step-size controller (0.9).
    pub safety: f64,
    /// Smallest step-size ratio (0.2).
    pub fac_min: f64,
    /// Largest step-size ratio (10).
    pub fac_max: f64,
    /// Weight of the previous error in the PI step-size controller (0.04; 0 disables it).
    pub beta: f64,
}

impl Dopri5 {
    /// Default step budget: one million attempts.
    pub const DEFAULT_MAX_STEPS: usize = 1_000_000;

    /// Dormand–Prince with the given tolerances and the standard controller constants.
    pub fn new(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            h_init: None,
            h_max: f64::INFINITY,
            max_steps: Self::DEFAULT_MAX_STEPS,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 10.0,
            beta: 0.04,
        }
    }

    fn check(&self) -> Result<(), IntegrateError> {
        let bad = |reason: String| Err(IntegrateError::InvalidSetting { reason });
        if !(self.rtol >= 0.0 && self.atol >= 0.0 && self.rtol + self.atol > 0.0) {
            return bad(format!(
                "tolerances must be ≥ 0 and not both 0, got rtol = {}, atol = {}",
                self.rtol, self.atol
            ));
        }
        if self.rtol > 0.0 && self.rtol < 10.0 * f64::EPSILON {
            return bad(format!(
                "rtol = {:e} is below 10·machine epsilon",
                self.rtol
            ));
        }
        if !(self.h_max > 0.0) || self.h_init.is_some_and(|h| !(h > 0.0 && h.is_finite())) {
            return bad("h_max and h_init must be positive".to_string());
        }
        if !(0.0 < self.fac_min && self.fac_min < 1.0 && self.fac_max > 1.0) {
            return bad("need 0 < fac_min < 1 < fac_max".to_string());
        }
        Ok(())
    }
}

// Dormand–Prince 5(4) tableau (Hairer's dopri5).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's contd5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// One Dormand–Prince trial step: the stages, the 5th-order solution and the error estimate.
pub(crate) struct Dp5Step<const N: usize> {
    pub y1: SVector<f64, N>,
    pub err: SVector<f64, N>,
    pub k: [SVector<f64, N>; 7],
}

/// Attempt one step of size `h` from `(t, y)` with `k1 = F(t, y)`; `k[6] = F(t + h, y1)` (FSAL).
/// On a right-hand-side failure returns the error and the stage time.
pub(crate) fn dp5_step<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
) -> Result<Dp5Step<N>, (RhsError, f64)> {
    let mut k = [*k1; 7];
    let stage = |sys: &mut S, tc: f64, yc: SVector<f64, N>, out: &mut SVector<f64, N>| {
        sys.rhs(tc, &yc, out).map_err(|e| (e, tc))
    };
    let (k1, rest) = k.split_at_mut(1);
    let k1 = &k1[0];
    let [k2, k3, k4, k5, k6, k7] = rest else {
        unreachable!()
    };
    stage(sys, t + C2 * h, y + k1 * (h * A21), k2)?;
    stage(sys, t + C3 * h, y + (k1 * A31 + *k2 * A32) * h, k3)?;
    stage(
        sys,
        t + C4 * h,
        y + (k1 * A41 + *k2 * A42 + *k3 * A43) * h,
        k4,
    )?;
    stage(
        sys,
        t + C5 * h,
        y + (k1 * A51 + *k2 * A52 + *k3 * A53 + *k4 * A54) * h,
        k5,
    )?;
    stage(
        sys,
        t + h,
        y + (k1 * A61 + *k2 * A62 + *k3 * A63 + *k4 * A64 + *k5 * A65) * h,
        k6,
    )?;
    let y1 = y + (k1 * A71 + *k3 * A73 + *k4 * A74 + *k5 * A75 + *k6 * A76) * h;
    stage(sys, t + h, y1, k7)?;
    let err = (k1 * E1 + *k3 * E3 + *k4 * E4 + *k5 * E5 + *k6 * E6 + *k7 * E7) * h;
    Ok(Dp5Step { y1, err, k })
}

/// Hairer's continuous extension: state at `t + θh`, `θ ∈ [0, 1]`, order 4 (exact at θ = 0, 1).
fn dp5_dense<const N: usize>(
    y: &SVector<f64, N>,
    s: &Dp5Step<N>,
    h: f64,
    theta: f64,
) -> SVector<f64, N> {
    let k = &s.k;
    let ydiff = s.y1 - y;
    let bspl = k[0] * h - ydiff;
    let r4 = ydiff - k[6] * h - bspl;
    let r5 = (k[0] * D1 + k[2] * D3 + k[3] * D4 + k[4] * D5 + k[5] * D6 + k[6] * D7) * h;
    let th1 = 1.0 - theta;
    y + (ydiff + (bspl + (r4 + r5 * th1) * theta) * th1) * theta
}

fn rms_scaled<const N: usize>(v: &SVector<f64, N>, sc: &SVector<f64, N>) -> f64 {
    if N == 0 {
        return 0.0;
    }
    (v.component_div(sc).norm_squared() / N as f64).sqrt()
}

impl Dopri5 {
    /// Hairer's starting step: an explicit Euler probe bounded by the local error estimate.
    fn initial_step<const N: usize, S: OdeSystem<N>>(
        &self,
        sys: &mut S,
        t0: f64,
        y0: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        span: f64,
        evals: &mut usize,
    ) -> Result<f64, IntegrateError> {
        let sc = y0.map(|v| self.atol + self.rtol * v.abs());
        let d0 = rms_scaled(y0, &sc);
        let d1 = rms_scaled(f0, &sc);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(self.h_max).min(span);
        let mut f1 = SVector::zeros();
        sys.rhs(t0 + h0, &(y0 + f0 * h0), &mut f1)
            .map_err(|e| IntegrateError::from_rhs(e, t0 + h0))?;
        *evals += 1;
        let d2 = rms_scaled(&(f1 - f0), &sc) / h0;
        let dm = d1.max(d2);
        let h1 = if dm <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dm).powf(0.2)
        };
        Ok((100.0 * h0).min(h1).min(self.h_max).min(span))
    }
}

/// Consecutive failed trial stages tolerated (each shrinks the step tenfold) before the
/// failure is reported.
const MAX_STAGE_FAILURES: usize = 12;

impl Integrator for Dopri5 {
    fn integrate<const N: usize, S, O>(
        &self,
        sys: &mut S,
        t0: f64,
        y0: SVector<f64, N>,
        t_out: &[f64],
        mut observer: O,
    ) -> Result<Outcome<N>, IntegrateError>
    where
        S: OdeSystem<N>,
        O: FnMut(f64, &SVector<f64, N>) -> ControlFlow<()>,
    {
        self.check()?;
        check_outputs(t0, t_out)?;
        let fact0 = sys.factorizations();
        let mut stats = Stats::default();
        let finish = |sys: &S, mut stats: Stats, t, y, stopped| {
            stats.factorizations = sys.factorizations() - fact0;
            Ok(Outcome {
                t,
                y,
                stats,
                stopped,
            })
        };
        if let Some(i) = first_non_finite(&y0) {
            return Err(IntegrateError::NonFinite {
                t: t0,
                what: format!("initial state component {i}"),
            });
        }
        let (mut t, mut y) = (t0, y0);
        let mut next_out = 0;
        while next_out < t_out.len() && t_out[next_out] <= t0 {
            if observer(t0, &y).is_break() {
                return finish(sys, stats, t0, y, true);
            }
            next_out += 1;
        }
        let Some(&t_end) = t_out.last() else {
            return finish(sys, stats, t0, y, false);
        };
        if t_end <= t0 {
            return finish(sys, stats, t0, y, false);
        }

        let mut k1 = SVector::zeros();
        sys.rhs(t, &y, &mut k1)
            .map_err(|e| IntegrateError::from_rhs(e, t))?;
        stats.rhs_evals += 1;
        let mut h = match self.h_init {
            Some(h) => h.min(self.h_max).min(t_end - t0),
            None => self.initial_step(sys, t0, &y, &k1, t_end - t0, &mut stats.rhs_evals)?,
        };
        // Load breakpoints inside the run: steps end there rather than straddle a kink, which
        // the error control would otherwise find by rejecting steps around it.
        let stops: Vec<f64> = sys
            .breakpoints()
            .into_iter()
            .filter(|&b| b > t0 && b < t_end)
            .collect();
        let mut next_stop = 0;
        let mut just_rejected = false;
        // Error of the last accepted step, for the PI controller (Hairer's `facold`).
        let mut err_prev: f64 = 1e-4;
        let mut stage_failures = 0;
        // Why the latest trial failed, if it failed for a reason other than its error estimate;
        // reported instead of StepSizeTooSmall when the step shrinks to nothing because of it.
        let mut failure: Option<IntegrateError> = None;

        while t < t_end {
            if stats.steps + stats.rejected >= self.max_steps {
                return Err(IntegrateError::MaxSteps {
                    t,
                    max_steps: self.max_steps,
                });
            }
            h = h.min(self.h_max);
            // The step ends at the next load breakpoint or at the end, and is stretched to
            // it when within 1 % (no sliver of a step after it).
            // A breakpoint within round-off of `t` counts as passed (no zero-length step).
            while next_stop < stops.len()
                && stops[next_stop] <= t + 16.0 * f64::EPSILON * t.abs().max(1.0)
            {
                next_stop += 1;
            }
            let target = stops.get(next_stop).copied().unwrap_or(t_end);
            let at_target = t + 1.01 * h >= target;
            let at_stop = at_target && next_stop < stops.len();
            if at_target {
                // A step into a breakpoint samples the loads just before it: their value at
                // the breakpoint is already the one after the jump.
                h = if at_stop { target.next_down() } else { target } - t;
            }
            if h <= 16.0 * f64::EPSILON * t.abs() || h < 1e-300 {
                return Err(failure.unwrap_or(IntegrateError::StepSizeTooSmall { t, h }));
            }

            let step = match dp5_step(sys, t, &y, &k1, h) {
                Ok(s) => {
                    stats.rhs_evals += 6;
                    s
                }
                Err((e, tc)) => {
                    // A trial stage may leave the region where the model is defined (e.g. a
                    // blow-up with a too-large step): retry smaller, report if it persists.
                    stats.rhs_evals += 1;
                    stats.rejected += 1;
                    stage_failures += 1;
                    let e = IntegrateError::from_rhs(e, tc);
                    if stage_failures > MAX_STAGE_FAILURES {
                        return Err(e);
                    }
                    failure = Some(e);
                    h *= 0.1;
                    just_rejected = true;
                    continue;
                }
            };

            let sc = SVector::<f64, N>::from_fn(|i, _| {
                self.atol + self.rtol * y[i].abs().max(step.y1[i].abs())
            });
            let err = rms_scaled(&step.err, &sc);
            if !err.is_finite() || first_non_finite(&step.y1).is_some() {
                stats.rejected += 1;
                stage_failures += 1;
                let e = IntegrateError::NonFinite {
                    t: t + h,
                    what: match first_non_finite(&step.y1) {
                        Some(i) => format!("state component {i}"),
                        None => "error estimate".to_string(),
                    },
                };
                if stage_failures > MAX_STAGE_FAILURES {
                    return Err(e);
                }
                failure = Some(e);
                h *= 0.1;
                just_rejected = true;
                continue;
            }

            stage_failures = 0;
            failure = None;
            if err <= 1.0 {
                let mut step = step;
                // Projected before the outputs, so that the state reported at the step's end
                // is the one the next step starts from; the dense output between interpolates
                // towards it. The FSAL stage `k7` stays the one at the unprojected end: the
                // two differ by the projection, which is within the tolerance, and a fresh
                // evaluation would cost a seventh right-hand side per step.
                project_step(sys, &mut step.y1, &mut stats);
                let t_new = if at_target { target } else { t + h };
                while next_out < t_out.len() && t_out[next_out] <= t_new {
                    let to = t_out[next_out];
                    let yo = if to == t_new {
                        step.y1
                    } else {
                        dp5_dense(&y, &step, h, (to - t) / h)
                    };
                    if observer(to, &yo).is_break() {
                        stats.steps += 1;
                        return finish(sys, stats, to, yo, true);
                    }
                    next_out += 1;
                }
                t = t_new;
                y = step.y1;
                flush_subnormals(&mut y);
                k1 = step.k[6];
                if at_stop {
                    // The first stage of the next step sees the loads after the jump.
                    sys.rhs(t, &y, &mut k1)
                        .map_err(|e| IntegrateError::from_rhs(e, t))?;
                    stats.rhs_evals += 1;
                }
                stats.steps += 1;
                let fac_max = if just_rejected { 1.0 } else { self.fac_max };
                let fac = if err == 0.0 {
                    fac_max
                } else {
                    let pi = err.powf(-(0.2 - 0.75 * self.beta)) * err_prev.powf(self.beta);
                    (self.safety * pi).clamp(self.fac_min, fac_max)
                };
                err_prev = err.max(1e-4);
                h *= fac;
                just_rejected = false;
            } else {
                stats.rejected += 1;
                h *= (self.safety * err.powf(-0.2)).max(self.fac_min);
                just_rejected = true;
            }
        }
        finish(sys, stats, t, y, false)
    }
}

#[cfg(test)]
mod tests;
