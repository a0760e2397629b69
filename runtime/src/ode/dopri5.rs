//! Adaptive Dormand–Prince 5(4) with Hairer's continuous extension and a PI step-size
//! controller, as a [`Solver`] that can be stepped.

use super::{
    IntegrateError, Integrator, OdeSystem, RhsError, Solver, Stats, check_request, check_start,
    first_non_finite, flush_subnormals, project_step,
};
use nalgebra::SVector;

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

impl<const N: usize> Dp5Step<N> {
    fn zeros() -> Self {
        Self {
            y1: SVector::zeros(),
            err: SVector::zeros(),
            k: [SVector::zeros(); 7],
        }
    }
}

/// Attempt one step of size `h` from `(t, y)` with `k1 = F(t, y)`; `k[6] = F(t + h, y1)` (FSAL).
/// On a right-hand-side failure returns the error and the stage time.
#[cfg(test)]
pub(crate) fn dp5_step<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
) -> Result<Dp5Step<N>, (RhsError, f64)> {
    let mut out = Dp5Step::zeros();
    dp5_step_into(sys, t, y, k1, h, &mut out)?;
    Ok(out)
}

/// [`dp5_step`] into a buffer the solver keeps (a step's stages are 9 state vectors: moving
/// them into place each step cost 3 % of a Dormand–Prince run).
fn dp5_step_into<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
    out: &mut Dp5Step<N>,
) -> Result<(), (RhsError, f64)> {
    let k = &mut out.k;
    k[0] = *k1;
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
    out.err = (k1 * E1 + *k3 * E3 + *k4 * E4 + *k5 * E5 + *k6 * E6 + *k7 * E7) * h;
    out.y1 = y1;
    Ok(())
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

/// The last accepted step, for the continuous extension.
struct LastStep<const N: usize> {
    /// Its start time.
    t: f64,
    /// Its start state (as carried: projected, subnormals flushed).
    y: SVector<f64, N>,
    /// Its stages; `y1` is the end state projected but not flushed, the value reported at the
    /// step's end.
    step: Box<Dp5Step<N>>,
    /// Its length as taken (into a breakpoint: up to the float before it).
    h: f64,
}

/// A Dormand–Prince run: the [`Solver`] of [`Dopri5`].
pub struct Dopri5Solver<const N: usize, S> {
    settings: Dopri5,
    sys: S,
    t: f64,
    y: SVector<f64, N>,
    t_start: f64,
    t_stop: f64,
    stats: Stats,
    factorizations0: usize,
    /// `F(t, y)`, the first stage of the next step (FSAL); `None`: evaluate it first.
    k1: Option<SVector<f64, N>>,
    /// The next step size; `None` before the first step (Hairer's starting step then).
    h: Option<f64>,
    /// The system's load breakpoints, sorted, and the first one not passed.
    breakpoints: Vec<f64>,
    next_stop: usize,
    just_rejected: bool,
    /// Error of the last accepted step, for the PI controller (Hairer's `facold`).
    err_prev: f64,
    stage_failures: usize,
    /// Why the latest trial failed, if it failed for a reason other than its error estimate;
    /// reported instead of StepSizeTooSmall when the step shrinks to nothing because of it.
    failure: Option<IntegrateError>,
    last: Option<LastStep<N>>,
    /// The trial step's buffer; swapped with the last step's when accepted.
    trial: Box<Dp5Step<N>>,
}

impl<const N: usize, S: OdeSystem<N>> Dopri5Solver<N, S> {
    /// The system, once the run is over.
    pub fn into_system(self) -> S {
        self.sys
    }

    /// The step size the controller proposes next, s (`None` before the first step).
    pub fn next_step_size(&self) -> Option<f64> {
        self.h
    }

    fn rhs_at(&mut self, t: f64, y: &SVector<f64, N>) -> Result<SVector<f64, N>, IntegrateError> {
        let mut f = SVector::zeros();
        self.sys
            .rhs(t, y, &mut f)
            .map_err(|e| IntegrateError::from_rhs(e, t))?;
        self.stats.rhs_evals += 1;
        Ok(f)
    }

    /// `k1` at the current state, and the first step size if none yet.
    fn start(&mut self) -> Result<(SVector<f64, N>, f64), IntegrateError> {
        let k1 = match self.k1 {
            Some(k1) => k1,
            None => self.rhs_at(self.t, &self.y.clone())?,
        };
        let s = &self.settings;
        let h = match self.h {
            Some(h) => h,
            None => match s.h_init {
                Some(h) => h.min(s.h_max).min(self.t_stop - self.t_start),
                None => {
                    let span = self.t_stop - self.t_start;
                    let (t, y) = (self.t, self.y);
                    let mut evals = 0;
                    let h = s.initial_step(&mut self.sys, t, &y, &k1, span, &mut evals);
                    self.stats.rhs_evals += evals;
                    h?
                }
            },
        };
        self.k1 = Some(k1);
        self.h = Some(h);
        Ok((k1, h))
    }
}

impl<const N: usize, S: OdeSystem<N>> Solver<N> for Dopri5Solver<N, S> {
    type System = S;

    super::common_solver_methods!();

    fn set_state(&mut self, t: f64, y: SVector<f64, N>) -> Result<(), IntegrateError> {
        check_start(t, &y)?;
        self.t = t;
        self.y = y;
        self.t_stop = self.t_stop.max(t);
        self.restart();
        Ok(())
    }

    fn restart(&mut self) {
        self.k1 = None;
        self.breakpoints = self.sys.breakpoints();
        self.next_stop = 0;
        self.stage_failures = 0;
        self.failure = None;
        self.last = None;
    }

    fn step(&mut self) -> Result<f64, IntegrateError> {
        if self.t >= self.t_stop {
            return Err(IntegrateError::InvalidSetting {
                reason: format!("no step past the stop time {} s", self.t_stop),
            });
        }
        let (mut k1, mut h) = self.start()?;
        let s = self.settings;
        loop {
            let t = self.t;
            if self.stats.steps + self.stats.rejected >= s.max_steps {
                return Err(IntegrateError::MaxSteps {
                    t,
                    max_steps: s.max_steps,
                });
            }
            h = h.min(s.h_max);
            // The step ends at the next load breakpoint or at the stop time, and is stretched
            // to it when within 1 % (no sliver of a step after it). A breakpoint within
            // round-off of `t` counts as passed (no zero-length step).
            let stops = &self.breakpoints;
            while self.next_stop < stops.len()
                && stops[self.next_stop] <= t + 16.0 * f64::EPSILON * t.abs().max(1.0)
            {
                self.next_stop += 1;
            }
            let (target, is_break) = match stops.get(self.next_stop) {
                Some(&b) if b < self.t_stop => (b, true),
                _ => (self.t_stop, false),
            };
            let at_target = t + 1.01 * h >= target;
            let at_stop = at_target && is_break;
            if at_target {
                // A step into a breakpoint samples the loads just before it: their value at
                // the breakpoint is already the one after the jump.
                h = if at_stop { target.next_down() } else { target } - t;
            }
            if h <= 16.0 * f64::EPSILON * t.abs() || h < 1e-300 {
                let e = self
                    .failure
                    .take()
                    .unwrap_or(IntegrateError::StepSizeTooSmall { t, h });
                return Err(e);
            }

            match dp5_step_into(&mut self.sys, t, &self.y, &k1, h, &mut self.trial) {
                Ok(()) => self.stats.rhs_evals += 6,
                Err((e, tc)) => {
                    // A trial stage may leave the region where the model is defined (e.g. a
                    // blow-up with a too-large step): retry smaller, report if it persists.
                    self.stats.rhs_evals += 1;
                    self.reject_failed(IntegrateError::from_rhs(e, tc))?;
                    h *= 0.1;
                    self.h = Some(h);
                    continue;
                }
            }
            let step = &mut self.trial;
            let y = &self.y;
            let sc = SVector::<f64, N>::from_fn(|i, _| {
                s.atol + s.rtol * y[i].abs().max(step.y1[i].abs())
            });
            let err = rms_scaled(&step.err, &sc);
            if !err.is_finite() || first_non_finite(&step.y1).is_some() {
                let e = IntegrateError::NonFinite {
                    t: t + h,
                    what: match first_non_finite(&step.y1) {
                        Some(i) => format!("state component {i}"),
                        None => "error estimate".to_string(),
                    },
                };
                self.reject_failed(e)?;
                h *= 0.1;
                self.h = Some(h);
                continue;
            }

            self.stage_failures = 0;
            self.failure = None;
            if err <= 1.0 {
                // Projected before it is reported, so that the state reported at the step's
                // end is the one the next step starts from; the dense output between
                // interpolates towards it. The FSAL stage `k7` stays the one at the
                // unprojected end: the two differ by the projection, which is within the
                // tolerance, and a fresh evaluation would cost a seventh right-hand side.
                project_step(&mut self.sys, &mut self.trial.y1, &mut self.stats);
                let t_new = if at_target { target } else { t + h };
                let mut y_new = self.trial.y1;
                flush_subnormals(&mut y_new);
                k1 = self.trial.k[6];
                let y_old = std::mem::replace(&mut self.y, y_new);
                match &mut self.last {
                    Some(last) => {
                        std::mem::swap(&mut last.step, &mut self.trial);
                        (last.t, last.y, last.h) = (t, y_old, h);
                    }
                    None => {
                        let step = std::mem::replace(&mut self.trial, Box::new(Dp5Step::zeros()));
                        self.last = Some(LastStep {
                            t,
                            y: y_old,
                            step,
                            h,
                        });
                    }
                }
                self.t = t_new;
                if at_stop {
                    // The first stage of the next step sees the loads after the jump.
                    k1 = self.rhs_at(t_new, &y_new)?;
                }
                self.k1 = Some(k1);
                self.stats.steps += 1;
                let fac_max = if self.just_rejected { 1.0 } else { s.fac_max };
                let fac = if err == 0.0 {
                    fac_max
                } else {
                    let pi = err.powf(-(0.2 - 0.75 * s.beta)) * self.err_prev.powf(s.beta);
                    (s.safety * pi).clamp(s.fac_min, fac_max)
                };
                self.err_prev = err.max(1e-4);
                self.h = Some(h * fac);
                self.just_rejected = false;
                return Ok(self.t);
            }
            self.stats.rejected += 1;
            h *= (s.safety * err.powf(-0.2)).max(s.fac_min);
            self.h = Some(h);
            self.just_rejected = true;
        }
    }

    fn interpolate(&mut self, t: f64) -> Result<SVector<f64, N>, IntegrateError> {
        match &self.last {
            Some(last) if t == self.t => Ok(last.step.y1),
            None if t == self.t => Ok(self.y),
            Some(last) if last.t <= t && t < self.t => Ok(dp5_dense(
                &last.y,
                &last.step,
                last.h,
                (t - last.t) / last.h,
            )),
            _ => Err(IntegrateError::InvalidSetting {
                reason: format!(
                    "t = {t} s is outside the last step (it ends at {} s)",
                    self.t
                ),
            }),
        }
    }

    fn advance_to(&mut self, t: f64) -> Result<SVector<f64, N>, IntegrateError> {
        if !t.is_finite() {
            check_request(t, self.t)?;
        }
        self.t_stop = self.t_stop.max(t);
        while self.t < t {
            self.step()?;
        }
        self.interpolate(t)
    }
}

impl<const N: usize, S: OdeSystem<N>> Dopri5Solver<N, S> {
    /// A trial that failed for a reason other than its error estimate: counted, the step to
    /// be shrunk, the failure reported once it persists.
    fn reject_failed(&mut self, e: IntegrateError) -> Result<(), IntegrateError> {
        self.stats.rejected += 1;
        self.stage_failures += 1;
        if self.stage_failures > MAX_STAGE_FAILURES {
            return Err(e);
        }
        self.failure = Some(e);
        self.just_rejected = true;
        Ok(())
    }
}

impl Integrator for Dopri5 {
    type Solver<const N: usize, S: OdeSystem<N>> = Dopri5Solver<N, S>;

    fn solver<const N: usize, S: OdeSystem<N>>(
        &self,
        sys: S,
        t0: f64,
        y0: SVector<f64, N>,
        t_stop: f64,
    ) -> Result<Self::Solver<N, S>, IntegrateError> {
        self.check()?;
        check_start(t0, &y0)?;
        Ok(Dopri5Solver {
            settings: *self,
            factorizations0: sys.factorizations(),
            breakpoints: sys.breakpoints(),
            sys,
            t: t0,
            y: y0,
            t_start: t0,
            t_stop: t_stop.max(t0),
            stats: Stats::default(),
            k1: None,
            h: None,
            next_stop: 0,
            just_rejected: false,
            err_prev: 1e-4,
            stage_failures: 0,
            failure: None,
            last: None,
            trial: Box::new(Dp5Step::zeros()),
        })
    }
}
