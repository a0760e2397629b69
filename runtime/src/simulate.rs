//! One run of a scene on a body, behind an interface without const sizes: the state comes in
//! and goes out as slices in the full model's coordinates, once per output time, and between
//! output times the drivers and integrators run monomorphised on fixed-size vectors.
//!
//! The functions here are generic over every size; a generated body's [`crate::Body::simulate`]
//! calls them with its concrete sizes (the generator knows them, stable Rust cannot derive them).

use crate::driver::{DriverError, FullOde, PerturbationOde, RigidOde};
use crate::loads::LoadSet;
use crate::model::{
    FirstOrderModel, FullModel, PerturbationParts, Reconstruct, ValiditySample, ZeroOrderModel,
};
use crate::ode::{IntegrateError, Integrator, Outcome, Stats};
use crate::prescribed::{PrescribedFullOde, PrescribedPerturbationOde, Prescription};
use crate::scene::{IntegratorSpec, ModelKind};
use crate::split::SplitTrapezoid;
use nalgebra::SVector;
use std::ops::ControlFlow;

/// How a run is integrated: a scene's integrator, or the split scheme of the perturbation
/// model (RK4 zero order + trapezoidal first order, [`crate::split`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scheme {
    /// RK4, Dormand–Prince or exponential RK4, as in a scene file.
    Spec(IntegratorSpec),
    /// [`SplitTrapezoid`] with largest step `h`, s (perturbation model only).
    Split {
        /// Step, s.
        h: f64,
    },
}

/// What to integrate: model, scheme, loads (in the body's load order), the initial full state
/// and the output times (from `t = 0`).
#[derive(Clone, Debug)]
pub struct Run<'a> {
    /// Which equations.
    pub model: ModelKind,
    /// How.
    pub scheme: Scheme,
    /// Load profiles, one per declared load.
    pub loads: LoadSet,
    /// Initial coordinates `y` of the full model.
    pub y: &'a [f64],
    /// Initial quasi-velocities `x` of the full model.
    pub x: &'a [f64],
    /// Output times.
    pub t_out: &'a [f64],
    /// Rigid coordinates that follow a law of time instead of their equations (THEORY 3.5;
    /// [`crate::prescribed`]). Inactive by default.
    pub prescribed: Prescription,
}

/// The motion at one output time, in the full model's coordinates.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// Time, s.
    pub t: f64,
    /// Coordinates `y`.
    pub y: &'a [f64],
    /// Quasi-velocities `x`.
    pub x: &'a [f64],
    /// The first-order motion's size measures (perturbation model only; THEORY 6.2).
    pub validity: Option<ValiditySample>,
    /// With prescribed rigid motion: the generalised reactions the drive supplies, one per
    /// rigid quasi-velocity (planar: body force `Fx`, `Fy`, N, and torque about z at the
    /// origin, N m), zero where the motion is free.
    pub reactions: Option<&'a [f64]>,
}

/// Receives every output time; `Break` stops the run there.
pub type Observer<'a> = dyn FnMut(&Observation<'_>) -> ControlFlow<()> + 'a;

/// What a run that did not fail reports.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutcome {
    /// Last time reached, s.
    pub t_end: f64,
    /// Integrator statistics.
    pub stats: Stats,
    /// Whether the observer stopped the run.
    pub stopped: bool,
    /// What the run ignored of its input (e.g. a rigid run's initial deformation).
    pub warnings: Vec<String>,
}

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulateError {
    /// The driver could not be built.
    #[error(transparent)]
    Driver(#[from] DriverError),
    /// The integration failed (with its time and reason).
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
    /// The initial state does not have the body's sizes.
    #[error(
        "initial state has {got_y} coordinates and {got_x} velocities; the body has {ny} and {nx}"
    )]
    StateSize {
        /// The body's coordinate count.
        ny: usize,
        /// The body's velocity count.
        nx: usize,
        /// Coordinates given.
        got_y: usize,
        /// Velocities given.
        got_x: usize,
    },
    /// The scheme does not apply to the model.
    #[error("the split scheme applies to the perturbation model only, not the {0:?} model")]
    SchemeNotForModel(ModelKind),
    /// Prescribed motion is run by the full and the perturbation models.
    #[error(
        "prescribed rigid motion is run by the full and the perturbation models, not the {0:?} model (or the split scheme)"
    )]
    PrescribedNotForModel(ModelKind),
    /// A masked mass matrix of the prescribed-motion model is singular.
    #[error(
        "with the prescribed coordinates removed, the rigid or first-order mass matrix is singular"
    )]
    PrescribedSingular,
}

fn full_state<const NY: usize, const NX: usize>(
    y: &[f64],
    x: &[f64],
) -> Result<(SVector<f64, NY>, SVector<f64, NX>), SimulateError> {
    if y.len() != NY || x.len() != NX {
        return Err(SimulateError::StateSize {
            ny: NY,
            nx: NX,
            got_y: y.len(),
            got_x: x.len(),
        });
    }
    Ok((SVector::from_column_slice(y), SVector::from_column_slice(x)))
}

/// The initial full state of `run` split into zero and first order (THEORY 4.6).
fn split_initial<
    B: Reconstruct<NY0, NX0, NY1, NX1, NY, NX>,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const NY: usize,
    const NX: usize,
>(
    body: &B,
    run: &Run<'_>,
) -> Result<PerturbationParts<NY0, NX0, NY1, NX1>, SimulateError> {
    let (y, x) = full_state::<NY, NX>(run.y, run.x)?;
    let (mut y0, mut x0) = (SVector::zeros(), SVector::zeros());
    let (mut y1, mut x1) = (SVector::zeros(), SVector::zeros());
    body.split(&y, &x, &mut y0, &mut x0, &mut y1, &mut x1);
    Ok((y0, x0, y1, x1))
}

/// Reports the total motion `z0 + z1` (THEORY P12) of a perturbation state at `t`.
fn observe_total<
    B: Reconstruct<NY0, NX0, NY1, NX1, NY, NX>,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const NY: usize,
    const NX: usize,
>(
    body: &B,
    t: f64,
    (y0, x0, y1, x1): (
        &SVector<f64, NY0>,
        &SVector<f64, NX0>,
        &SVector<f64, NY1>,
        &SVector<f64, NX1>,
    ),
    validity: Option<ValiditySample>,
    observer: &mut Observer<'_>,
) -> ControlFlow<()> {
    let (mut y, mut x) = (SVector::<f64, NY>::zeros(), SVector::<f64, NX>::zeros());
    body.reconstruct(y0, x0, y1, x1, &mut y, &mut x);
    observer(&Observation {
        t,
        y: y.as_slice(),
        x: x.as_slice(),
        validity,
        reactions: None,
    })
}

fn spec(run: &Run<'_>) -> Result<IntegratorSpec, SimulateError> {
    match run.scheme {
        Scheme::Spec(spec) => Ok(spec),
        Scheme::Split { .. } => Err(SimulateError::SchemeNotForModel(run.model)),
    }
}

fn outcome<const N: usize>(o: Outcome<N>, warnings: Vec<String>) -> RunOutcome {
    RunOutcome {
        t_end: o.t,
        stats: o.stats,
        stopped: o.stopped,
        warnings,
    }
}

/// The full nonlinear model `model` (`N = NY + NX`).
pub fn full<M, const NY: usize, const NX: usize, const N: usize>(
    model: M,
    n_loads: usize,
    run: Run<'_>,
    observer: &mut Observer<'_>,
) -> Result<RunOutcome, SimulateError>
where
    M: FullModel<NY, NX> + Copy,
{
    let spec = spec(&run)?;
    if run.prescribed.is_active() {
        return prescribed_full::<M, NY, NX, N>(model, n_loads, spec, run, observer);
    }
    let (y, x) = full_state::<NY, NX>(run.y, run.x)?;
    let mut ode = FullOde::<M, LoadSet, NY, NX, N>::new(model, run.loads, Some(n_loads))?;
    let z0 = FullOde::<M, LoadSet, NY, NX, N>::state(&y, &x);
    let o = spec.integrate(&mut ode, 0.0, z0, run.t_out, |t, z| {
        let (y, x) = z.as_slice().split_at(NY);
        observer(&Observation {
            t,
            y,
            x,
            validity: None,
            reactions: None,
        })
    })?;
    Ok(outcome(o, Vec::new()))
}

/// The zero-order (rigid) model of `body` (`N0 = NY0 + NX0`); reported with zero deformation
/// through the body's reconstruction.
pub fn rigid<
    B,
    const NY0: usize,
    const NX0: usize,
    const N0: usize,
    const NY1: usize,
    const NX1: usize,
    const NY: usize,
    const NX: usize,
>(
    body: B,
    n_loads: usize,
    run: Run<'_>,
    observer: &mut Observer<'_>,
) -> Result<RunOutcome, SimulateError>
where
    B: ZeroOrderModel<NY0, NX0> + Reconstruct<NY0, NX0, NY1, NX1, NY, NX> + Copy,
{
    let spec = spec(&run)?;
    if run.prescribed.is_active() {
        return Err(SimulateError::PrescribedNotForModel(ModelKind::Rigid));
    }
    let (y0, x0, y1, x1) = split_initial::<B, NY0, NX0, NY1, NX1, NY, NX>(&body, &run)?;
    let mut warnings = Vec::new();
    if y1.iter().chain(x1.iter()).any(|v| *v != 0.0) {
        warnings.push("the rigid model ignores the initial deformation and its rates".into());
    }
    let mut ode = RigidOde::<B, LoadSet, NY0, NX0, N0>::new(body, run.loads, Some(n_loads))?;
    let z0 = RigidOde::<B, LoadSet, NY0, NX0, N0>::state(&y0, &x0);
    let (zero1, zero_x1) = (SVector::<f64, NY1>::zeros(), SVector::<f64, NX1>::zeros());
    let o = spec.integrate(&mut ode, 0.0, z0, run.t_out, |t, z| {
        let (y0, x0) = RigidOde::<B, LoadSet, NY0, NX0, N0>::parts(z);
        observe_total(&body, t, (&y0, &x0, &zero1, &zero_x1), None, observer)
    })?;
    Ok(outcome(o, warnings))
}

/// The perturbation model of `body`: zero and first order advanced together (THEORY 4.10),
/// `N = NY0 + NX0 + NY1 + NX1`, `N1 = NY1 + NX1` (the split scheme's first-order size).
pub fn perturbation<
    B,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const NY: usize,
    const NX: usize,
    const N: usize,
    const N1: usize,
>(
    body: B,
    n_loads: usize,
    run: Run<'_>,
    observer: &mut Observer<'_>,
) -> Result<RunOutcome, SimulateError>
where
    B: ZeroOrderModel<NY0, NX0>
        + FirstOrderModel<NY0, NX0, NY1, NX1>
        + Reconstruct<NY0, NX0, NY1, NX1, NY, NX>
        + Copy,
{
    if run.prescribed.is_active() {
        let Scheme::Spec(spec) = run.scheme else {
            return Err(SimulateError::PrescribedNotForModel(
                ModelKind::Perturbation,
            ));
        };
        return prescribed_perturbation::<B, NY0, NX0, NY1, NX1, NY, NX, N>(
            body, n_loads, spec, run, observer,
        );
    }
    type P<B, const A: usize, const C: usize, const D: usize, const E: usize, const F: usize> =
        PerturbationOde<B, B, LoadSet, A, C, D, E, F>;
    let (y0, x0, y1, x1) = split_initial::<B, NY0, NX0, NY1, NX1, NY, NX>(&body, &run)?;
    let mut ode = P::<B, NY0, NX0, NY1, NX1, N>::new(body, body, run.loads, Some(n_loads))?;
    let z0 = P::<B, NY0, NX0, NY1, NX1, N>::state(&y0, &x0, &y1, &x1);
    let record = |t: f64, z: &SVector<f64, N>| {
        let (y0, x0, y1, x1) = P::<B, NY0, NX0, NY1, NX1, N>::parts(z);
        let validity = body.validity(&y0, &x0, &y1, &x1);
        observe_total(&body, t, (&y0, &x0, &y1, &x1), Some(validity), observer)
    };
    let o = match run.scheme {
        Scheme::Spec(spec) => spec.integrate(&mut ode, 0.0, z0, run.t_out, record)?,
        Scheme::Split { h } => {
            ode.integrate_split::<N1, _>(SplitTrapezoid { h }, 0.0, z0, run.t_out, record)?
        }
    };
    Ok(outcome(o, Vec::new()))
}

/// The initial full state with the prescribed rigid entries set to the law at `t = 0`, the
/// rigid coordinates the laws start from, and what the law overrode.
fn prescribed_initial(run: &Run<'_>) -> (Vec<f64>, Vec<f64>, [f64; 3], Vec<String>) {
    let (mut y, mut x) = (run.y.to_vec(), run.x.to_vec());
    let r0 = [y[0], y[1], y[2]];
    let warnings = run.prescribed.apply_initial(&mut y, &mut x);
    (y, x, r0, warnings)
}

/// The full model with prescribed rigid motion ([`crate::prescribed`]).
fn prescribed_full<M, const NY: usize, const NX: usize, const N: usize>(
    model: M,
    n_loads: usize,
    spec: IntegratorSpec,
    run: Run<'_>,
    observer: &mut Observer<'_>,
) -> Result<RunOutcome, SimulateError>
where
    M: FullModel<NY, NX> + Copy,
{
    full_state::<NY, NX>(run.y, run.x)?;
    crate::driver::check_loads(&run.loads, Some(n_loads))?;
    let (y, x, r0, warnings) = prescribed_initial(&run);
    let (y, x) = full_state::<NY, NX>(&y, &x)?;
    type P<M, const A: usize, const B: usize, const C: usize> =
        PrescribedFullOde<M, LoadSet, A, B, C>;
    let mut ode = P::<M, NY, NX, N>::new(model, run.loads.clone(), run.prescribed, r0);
    // The observer reports the law's values and the reactions, from its own copy of the model
    // (the integrator holds the first).
    let mut probe = P::<M, NY, NX, N>::new(model, run.loads, run.prescribed, r0);
    let z0 = FullOde::<M, LoadSet, NY, NX, N>::state(&y, &x);
    let mut failure = None;
    let o = spec.integrate(&mut ode, 0.0, z0, run.t_out, |t, z| {
        match probe.observed(t, z) {
            Ok((y, x, r)) => observer(&Observation {
                t,
                y: y.as_slice(),
                x: x.as_slice(),
                validity: None,
                reactions: Some(&r),
            }),
            Err(e) => {
                failure = Some(IntegrateError::from_rhs(e, t));
                ControlFlow::Break(())
            }
        }
    })?;
    if let Some(e) = failure {
        return Err(e.into());
    }
    Ok(outcome(o, warnings))
}

/// The perturbation model with prescribed rigid motion ([`crate::prescribed`]).
#[allow(clippy::type_complexity)]
fn prescribed_perturbation<
    B,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const NY: usize,
    const NX: usize,
    const N: usize,
>(
    body: B,
    n_loads: usize,
    spec: IntegratorSpec,
    run: Run<'_>,
    observer: &mut Observer<'_>,
) -> Result<RunOutcome, SimulateError>
where
    B: ZeroOrderModel<NY0, NX0>
        + FirstOrderModel<NY0, NX0, NY1, NX1>
        + Reconstruct<NY0, NX0, NY1, NX1, NY, NX>
        + Copy,
{
    full_state::<NY, NX>(run.y, run.x)?;
    crate::driver::check_loads(&run.loads, Some(n_loads))?;
    let (y, x, r0, warnings) = prescribed_initial(&run);
    let (y, x) = full_state::<NY, NX>(&y, &x)?;
    let parts = {
        let (mut y0, mut x0) = (SVector::zeros(), SVector::zeros());
        let (mut y1, mut x1) = (SVector::zeros(), SVector::zeros());
        body.split(&y, &x, &mut y0, &mut x0, &mut y1, &mut x1);
        (y0, x0, y1, x1)
    };
    type P<B, const A: usize, const C: usize, const D: usize, const E: usize, const F: usize> =
        PrescribedPerturbationOde<B, LoadSet, A, C, D, E, F>;
    let build = |loads: LoadSet| {
        P::<B, NY0, NX0, NY1, NX1, N>::new(body, loads, run.prescribed, r0)
            .ok_or(SimulateError::PrescribedSingular)
    };
    let mut ode = build(run.loads.clone())?;
    let mut probe = build(run.loads.clone())?;
    let z0 = P::<B, NY0, NX0, NY1, NX1, N>::state(&parts);
    let mut failure = None;
    let o = spec.integrate(&mut ode, 0.0, z0, run.t_out, |t, z| {
        match probe.eval(t, z) {
            Ok(e) => {
                let (y0, x0, y1, x1) = &e.state;
                let validity = body.validity(y0, x0, y1, x1);
                let (mut y, mut x) = (SVector::<f64, NY>::zeros(), SVector::<f64, NX>::zeros());
                body.reconstruct(y0, x0, y1, x1, &mut y, &mut x);
                observer(&Observation {
                    t,
                    y: y.as_slice(),
                    x: x.as_slice(),
                    validity: Some(validity),
                    reactions: Some(&e.reactions),
                })
            }
            Err(e) => {
                failure = Some(IntegrateError::from_rhs(e, t));
                ControlFlow::Break(())
            }
        }
    })?;
    if let Some(e) = failure {
        return Err(e.into());
    }
    Ok(outcome(o, warnings))
}
