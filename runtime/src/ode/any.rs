//! One solver type for every integrator a scene can name ([`crate::IntegratorSpec`]).

use super::{Dopri5Solver, FixedStep, IntegrateError, OdeSystem, Rk4Method, Solver, Stats};
use crate::exponential::ExpMethod;
use crate::implicit::AlphaMethod;
use nalgebra::SVector;

/// The solver of any integrator a scene names: what [`crate::IntegratorSpec`] starts.
// One per run, built once and stepped in place: the variants' sizes cost nothing.
#[allow(clippy::large_enum_variant)]
pub enum AnySolver<const N: usize, S> {
    /// Dormand–Prince 5(4).
    Dopri5(Dopri5Solver<N, S>),
    /// Classical RK4.
    Rk4(FixedStep<N, S, Rk4Method<N>>),
    /// Exponential RK4.
    ExpRk4(FixedStep<N, S, ExpMethod>),
    /// Generalized-α (the trapezoidal rule at `ρ∞ = 1`).
    GeneralizedAlpha(FixedStep<N, S, AlphaMethod<N>>),
}

/// `$body` with `$s` bound to the solver inside whichever variant `$self` is.
macro_rules! each {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            AnySolver::Dopri5($s) => $body,
            AnySolver::Rk4($s) => $body,
            AnySolver::ExpRk4($s) => $body,
            AnySolver::GeneralizedAlpha($s) => $body,
        }
    };
}

impl<const N: usize, S: OdeSystem<N>> Solver<N> for AnySolver<N, S> {
    type System = S;

    fn time(&self) -> f64 {
        each!(self, s => s.time())
    }
    fn state(&self) -> &SVector<f64, N> {
        each!(self, s => s.state())
    }
    fn stats(&self) -> Stats {
        each!(self, s => s.stats())
    }
    fn system(&self) -> &S {
        each!(self, s => s.system())
    }
    fn system_mut(&mut self) -> &mut S {
        each!(self, s => s.system_mut())
    }
    fn stop_time(&self) -> f64 {
        each!(self, s => s.stop_time())
    }
    fn set_stop_time(&mut self, t_stop: f64) -> Result<(), IntegrateError> {
        each!(self, s => s.set_stop_time(t_stop))
    }
    fn set_state(&mut self, t: f64, y: SVector<f64, N>) -> Result<(), IntegrateError> {
        each!(self, s => s.set_state(t, y))
    }
    fn restart(&mut self) {
        each!(self, s => s.restart())
    }
    fn step(&mut self) -> Result<f64, IntegrateError> {
        each!(self, s => s.step())
    }
    fn interpolate(&mut self, t: f64) -> Result<SVector<f64, N>, IntegrateError> {
        each!(self, s => s.interpolate(t))
    }
    fn advance_to(&mut self, t: f64) -> Result<SVector<f64, N>, IntegrateError> {
        each!(self, s => s.advance_to(t))
    }
}
