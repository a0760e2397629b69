//! Classical fourth-order Runge–Kutta with a fixed step.

use super::{FixedMethod, FixedStep, IntegrateError, Integrator, OdeSystem, Stats, check_step};
use nalgebra::SVector;

/// Classical fourth-order Runge–Kutta with a fixed step.
///
/// Each interval between requested times and load breakpoints is split into `⌈Δt/h⌉` equal
/// steps, so requested times are hit exactly, no step straddles a jump of the loads and the
/// step never exceeds `h`. Global error `O(h⁴)`.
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

/// The RK4 step as a [`FixedMethod`]: nothing carried between steps.
#[derive(Debug, Clone)]
pub struct Rk4Method<const N: usize> {
    k1: SVector<f64, N>,
}

impl<const N: usize> Default for Rk4Method<N> {
    fn default() -> Self {
        Self {
            k1: SVector::zeros(),
        }
    }
}

impl<const N: usize, S: OdeSystem<N>> FixedMethod<N, S> for Rk4Method<N> {
    fn step(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &SVector<f64, N>,
        h: f64,
        stats: &mut Stats,
    ) -> Result<SVector<f64, N>, IntegrateError> {
        sys.rhs(t, y, &mut self.k1)
            .map_err(|e| IntegrateError::from_rhs(e, t))?;
        stats.rhs_evals += 1;
        rk4_step(sys, t, y, &self.k1, h, &mut stats.rhs_evals)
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

impl Integrator for Rk4 {
    type Solver<const N: usize, S: OdeSystem<N>> = FixedStep<N, S, Rk4Method<N>>;

    fn solver<const N: usize, S: OdeSystem<N>>(
        &self,
        sys: S,
        t0: f64,
        y0: SVector<f64, N>,
        t_stop: f64,
    ) -> Result<Self::Solver<N, S>, IntegrateError> {
        check_step("RK4", self.h)?;
        Ok(FixedStep::new(
            sys,
            Rk4Method::default(),
            (self.h, self.max_steps),
            (t0, y0, t_stop),
            Stats::default(),
        ))
    }
}
