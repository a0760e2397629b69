//! The fixed-step solver shared by RK4, exponential RK4, generalized-α and the split schemes:
//! a run cut into [`Stretch`]es of equal steps between requested times and load breakpoints,
//! each step taken by the scheme's [`FixedMethod`].

use super::{
    IntegrateError, OdeSystem, Solver, Stats, check_request, check_start, first_non_finite,
    flush_subnormals, project_step,
};
use nalgebra::SVector;

/// Equal steps of a fixed-step scheme from `t` to a requested time, cut at the load
/// breakpoints on the way.
pub(crate) struct Stretch {
    /// Where the stretch starts.
    start: f64,
    /// Where it ends (a requested time or a breakpoint): the time after its last step.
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

    /// The end time of step `i`: the next step's start, the stretch's end after the last.
    fn end_of(&self, i: usize) -> f64 {
        if i + 1 == self.steps {
            self.end
        } else {
            self.time(i + 1)
        }
    }
}

/// Cuts the run into [`Stretch`]es: each interval between requested times and load
/// breakpoints in `⌈Δt/h_max⌉` equal steps, so that no step straddles a kink of the loads
/// (which would cost a scheme its order) and requested times are hit exactly.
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

/// One fixed-step scheme: how a step of length `h` advances the state, and what it carries
/// from one step to the next.
pub trait FixedMethod<const N: usize, S: OdeSystem<N>> {
    /// The state after a step of length `h` from `(t, y)` (unprojected: the solver projects).
    fn step(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &SVector<f64, N>,
        h: f64,
        stats: &mut Stats,
    ) -> Result<SVector<f64, N>, IntegrateError>;

    /// Forget what is carried between steps: the right-hand side may have jumped (a load
    /// breakpoint, new inputs). Nothing by default.
    fn restart(&mut self) {}

    /// Forget what was carried for the old state too (a Jacobian): the state was replaced.
    fn new_state(&mut self) {
        self.restart();
    }
}

/// A fixed-step run of the scheme `M` on the system `S`: the [`Solver`] of [`super::Rk4`],
/// [`crate::ExpRk4`], [`crate::GeneralizedAlpha`] and the split schemes.
pub struct FixedStep<const N: usize, S, M> {
    sys: S,
    method: M,
    h_max: f64,
    max_steps: usize,
    t: f64,
    y: SVector<f64, N>,
    t_stop: f64,
    stats: Stats,
    /// The system's factorisations at the start (its counter runs over its whole life).
    factorizations0: usize,
    stretches: Stretches,
    /// Start of the last step, for [`Solver::interpolate`].
    last: Option<(f64, SVector<f64, N>)>,
}

impl<const N: usize, S: OdeSystem<N>, M: FixedMethod<N, S>> FixedStep<N, S, M> {
    /// A run of `method` with steps no longer than `h_max` and at most `max_steps` of them;
    /// `stats` carries set-up work already done (the exponential scheme's linear part).
    pub(crate) fn new(
        sys: S,
        method: M,
        (h_max, max_steps): (f64, usize),
        (t0, y0, t_stop): (f64, SVector<f64, N>, f64),
        stats: Stats,
    ) -> Self {
        let stretches = Stretches::new(sys.breakpoints(), t0, h_max);
        Self {
            factorizations0: sys.factorizations(),
            sys,
            method,
            h_max,
            max_steps,
            t: t0,
            y: y0,
            t_stop: t_stop.max(t0),
            stats,
            stretches,
            last: None,
        }
    }

    /// The scheme, e.g. to read what it carries.
    pub fn method(&self) -> &M {
        &self.method
    }

    /// The system, once the run is over.
    pub fn into_system(self) -> S {
        self.sys
    }

    /// Step `i` of `stretch`: the new state checked (finite), projected and flushed of
    /// subnormals; after a stretch's last step into a breakpoint the scheme restarts.
    fn take(&mut self, stretch: &Stretch, i: usize) -> Result<(), IntegrateError> {
        if self.stats.steps >= self.max_steps {
            return Err(IntegrateError::MaxSteps {
                t: self.t,
                max_steps: self.max_steps,
            });
        }
        let y1 = self.method.step(
            &mut self.sys,
            stretch.time(i),
            &self.y,
            stretch.h,
            &mut self.stats,
        )?;
        let t1 = stretch.end_of(i);
        if let Some(k) = first_non_finite(&y1) {
            return Err(IntegrateError::NonFinite {
                t: t1,
                what: format!("state component {k}"),
            });
        }
        let y0 = std::mem::replace(&mut self.y, y1);
        self.last = Some((self.t, y0));
        self.t = t1;
        project_step(&mut self.sys, &mut self.y, &mut self.stats);
        flush_subnormals(&mut self.y);
        self.stats.steps += 1;
        if i + 1 == stretch.steps && stretch.at_break {
            // The loads jump here: what the scheme carries is the old right-hand side's.
            self.method.restart();
        }
        Ok(())
    }

    fn rates(&mut self, t: f64, y: &SVector<f64, N>) -> Result<SVector<f64, N>, IntegrateError> {
        let mut f = SVector::zeros();
        self.sys
            .rhs(t, y, &mut f)
            .map_err(|e| IntegrateError::from_rhs(e, t))?;
        self.stats.rhs_evals += 1;
        Ok(f)
    }
}

impl<const N: usize, S: OdeSystem<N>, M: FixedMethod<N, S>> Solver<N> for FixedStep<N, S, M> {
    type System = S;

    super::common_solver_methods!();

    fn set_state(&mut self, t: f64, y: SVector<f64, N>) -> Result<(), IntegrateError> {
        check_start(t, &y)?;
        self.t = t;
        self.y = y;
        self.t_stop = self.t_stop.max(t);
        self.restart();
        self.method.new_state();
        Ok(())
    }

    fn restart(&mut self) {
        self.method.restart();
        self.stretches = Stretches::new(self.sys.breakpoints(), self.t, self.h_max);
        self.last = None;
    }

    fn step(&mut self) -> Result<f64, IntegrateError> {
        let Some(stretch) = self.stretches.next(self.t, self.t_stop) else {
            return Err(IntegrateError::InvalidSetting {
                reason: format!("no step past the stop time {} s", self.t_stop),
            });
        };
        self.take(&stretch, 0)?;
        Ok(self.t)
    }

    fn interpolate(&mut self, t: f64) -> Result<SVector<f64, N>, IntegrateError> {
        if t == self.t {
            return Ok(self.y);
        }
        let Some((t0, y0)) = self.last.filter(|&(t0, _)| t0 <= t && t < self.t) else {
            return Err(IntegrateError::InvalidSetting {
                reason: format!(
                    "t = {t} s is outside the last step (it ends at {} s)",
                    self.t
                ),
            });
        };
        let (t1, y1) = (self.t, self.y);
        let (f0, f1) = (self.rates(t0, &y0)?, self.rates(t1, &y1)?);
        Ok(hermite(t0, &y0, &f0, t1, &y1, &f1, t))
    }

    fn advance_to(&mut self, t: f64) -> Result<SVector<f64, N>, IntegrateError> {
        if t < self.t {
            return self.interpolate(t);
        }
        check_request(t, self.t)?;
        self.t_stop = self.t_stop.max(t);
        while let Some(stretch) = self.stretches.next(self.t, t) {
            for i in 0..stretch.steps {
                self.take(&stretch, i)?;
            }
        }
        Ok(self.y)
    }
}

/// The cubic Hermite interpolant through `(t0, y0, f0)` and `(t1, y1, f1)` at `t`.
fn hermite<const N: usize>(
    t0: f64,
    y0: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    t1: f64,
    y1: &SVector<f64, N>,
    f1: &SVector<f64, N>,
    t: f64,
) -> SVector<f64, N> {
    let h = t1 - t0;
    let s = (t - t0) / h;
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    y0 * h00 + f0 * (h10 * h) + y1 * h01 + f1 * (h11 * h)
}
