//! One run of a scene on a body, behind an interface without const sizes: the state comes in
//! and goes out as slices in the full model's coordinates, once per output time, and between
//! output times the drivers and integrators run monomorphised on fixed-size vectors.
//!
//! The functions here are generic over every size; a generated body's [`crate::Body::simulate`]
//! calls them with its concrete sizes (the generator knows them, stable Rust cannot derive them).

use crate::body::{BodyInfo, MotionKind};
use crate::driver::{DriverError, FullOde, PerturbationOde, RigidOde};
use crate::linalg::Factorization;
use crate::loads::{LoadSet, Loads};
use crate::model::{
    FirstOrderModel, FullModel, OperatingPoint, PerturbationParts, Reconstruct, ValiditySample,
    ZeroOrderModel,
};
use crate::monitor::{ValidityAction, ValidityMonitor, ValidityThresholds, Violation};
use crate::ode::{IntegrateError, Integrator, Outcome, Stats};
use crate::prescribed::{PrescribedFullOde, PrescribedPerturbationOde, Prescription};
use crate::scene::{IntegratorSpec, ModelKind};
use crate::spectral::{self, Layout};
use crate::split::{SplitGeneralizedAlpha, SplitTrapezoid};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use std::ops::ControlFlow;

/// How a run is integrated: a scene's integrator, or the split scheme of the perturbation
/// model (RK4 zero order + trapezoidal first order, [`crate::split`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scheme {
    /// RK4, Dormand–Prince, exponential RK4, trapezoidal or generalized-α, as in a scene file
    /// (the perturbation model runs the implicit two split, [`crate::split`]).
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
    /// Rigid coordinates that follow a law of time instead of their equations (theory §3.5;
    /// [`crate::prescribed`]). Inactive by default.
    pub prescribed: Prescription,
    /// The validity monitors' thresholds and what to do at a crossing (a scene's
    /// `[validity]`; theory §6.1–6.2).
    pub validity: ValidityThresholds,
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
    /// The first-order motion's size measures (perturbation model only; theory §6.2).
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
    /// Validity crossings, each reason once at its first time (theory §6.1–6.2), in time order.
    pub violations: Vec<Violation>,
    /// Times at which a relinearising run restarted its zero-order motion, s.
    pub restarts: Vec<f64>,
}

impl RunOutcome {
    /// The largest `| |e| − 1 |` of the quaternion before each renormalisation
    /// ([`Stats::max_norm_error`]) for a spatial body; `None` for a planar one, which has no
    /// constraint to keep.
    pub fn max_norm_error(&self, info: &BodyInfo) -> Option<f64> {
        match info.motion {
            MotionKind::Planar => None,
            MotionKind::Spatial => Some(self.stats.max_norm_error),
        }
    }

    /// The solver's work in one phrase, `steps = 120 (3 rejected), rhs = 722`, and for a
    /// spatial body `, max | |e| − 1 | = 3.1e-14` (before each renormalisation).
    pub fn summary(&self, info: &BodyInfo) -> String {
        let s = &self.stats;
        let mut text = format!(
            "steps = {} ({} rejected), rhs = {}",
            s.steps, s.rejected, s.rhs_evals
        );
        if let Some(e) = self.max_norm_error(info) {
            text.push_str(&format!(", max | |e| − 1 | = {e:.1e}"));
        }
        text
    }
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
    /// The body's build did not generate this model (its `.body` lists other `orders`).
    #[error("the {0:?} model was not generated for this body: its `orders:` leave it out")]
    NotGenerated(ModelKind),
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
    /// A validity measure passed its bound and the scene's `[validity]` action is `stop`.
    #[error("{violation} (stopped: the scene's [validity] action is \"stop\")")]
    Validity {
        /// Time of the crossing, s.
        t: f64,
        /// The crossing: measure, value and bound.
        violation: Violation,
    },
    /// The integration failed after the model had left its validity: the failure is the
    /// model's, not the integrator's.
    #[error("{error}; but the model had left its validity before: {}", list(.violations))]
    Invalidated {
        /// The integration failure.
        error: IntegrateError,
        /// The earlier crossings.
        violations: Vec<Violation>,
    },
}

fn list(v: &[Violation]) -> String {
    v.iter()
        .map(Violation::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// The validity monitors of one run: size measures at every output time, the spectrum at
/// [`ValidityThresholds::spectral_interval`], and the action at a crossing.
struct Watch {
    monitor: ValidityMonitor,
    next_spectrum: f64,
    stop: Option<Violation>,
}

impl Watch {
    fn new(policy: ValidityThresholds, info: &BodyInfo) -> Self {
        Self {
            monitor: ValidityMonitor::for_body(policy, info),
            next_spectrum: 0.0,
            stop: None,
        }
    }

    fn act(&mut self, new: impl IntoIterator<Item = Violation>) -> ControlFlow<()> {
        for v in new {
            if self.monitor.thresholds.action == ValidityAction::Stop && self.stop.is_none() {
                self.stop = Some(v);
            }
        }
        if self.stop.is_some() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    /// Whether the monitors run at all (`[validity] action = "off"` turns them off).
    fn on(&self) -> bool {
        self.monitor.thresholds.action != ValidityAction::Off
    }

    /// The size measures at an output time, evaluated only if the monitors run.
    fn sample(&self, measure: impl FnOnce() -> ValiditySample) -> Option<ValiditySample> {
        self.on().then(measure)
    }

    /// Checks the size measures `s` at `t`, if there are any.
    fn sizes(&mut self, t: f64, s: Option<&ValiditySample>) -> ControlFlow<()> {
        let Some(s) = s else {
            return ControlFlow::Continue(());
        };
        let new = self.monitor.observe(t, s);
        self.act(new)
    }

    /// Whether a spectrum is due at `t` (and schedule the next); never with the monitors off.
    fn spectrum_due(&mut self, t: f64) -> bool {
        if !self.on() {
            return false;
        }
        let dt = self.monitor.thresholds.spectral_interval;
        if t + 1e-9 * dt < self.next_spectrum {
            return false;
        }
        self.next_spectrum = ((t / dt + 1e-9).floor() + 1.0) * dt;
        true
    }

    fn growth(&mut self, t: f64, unstable: &[spectral::Eigen]) -> ControlFlow<()> {
        // The fastest growth is reported (`unstable` sorts it first).
        let new = unstable.first().and_then(|e| {
            self.monitor
                .observe_growth(t, e.value.re, e.mode.unwrap_or(0))
        });
        self.act(new)
    }

    /// The run's result with the monitors' verdict.
    fn finish<const N: usize>(
        self,
        result: Result<Outcome<N>, IntegrateError>,
    ) -> Result<(Outcome<N>, Vec<Violation>), SimulateError> {
        let violations = self.monitor.violations().to_vec();
        match (result, self.stop) {
            (_, Some(v)) => Err(SimulateError::Validity {
                t: v.t,
                violation: v,
            }),
            (Ok(o), None) => Ok((o, violations)),
            (Err(error), None) if violations.is_empty() => Err(error.into()),
            (Err(error), None) => Err(SimulateError::Invalidated { error, violations }),
        }
    }
}

/// The size measures of a full state: the deformation field against the body and the spin.
fn full_sample(info: &BodyInfo, y: &[f64], x: &[f64]) -> ValiditySample {
    let (deflection, slope) = info.deformation(info.modal(y));
    let omega = match info.motion {
        MotionKind::Planar => x[2].abs(),
        MotionKind::Spatial => (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]).sqrt(),
    };
    ValiditySample {
        omega0: omega,
        omega1: 0.0,
        rotation1: 0.0,
        deflection_ratio: deflection / info.length,
        slope,
    }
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

/// The initial full state of `run` split into zero and first order (theory §4.6).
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

/// Reports the total motion `z0 + z1` (theory (P12) of a perturbation state at `t`.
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
        violations: Vec::new(),
        restarts: Vec::new(),
    }
}

/// The full nonlinear model `model` (`N = NY + NX`) of the body `info` describes; the
/// deformation field and the spin are monitored at every output time.
pub fn full<M, const NY: usize, const NX: usize, const N: usize>(
    model: M,
    info: &BodyInfo,
    n_loads: usize,
    run: Run<'_>,
    observer: &mut Observer<'_>,
) -> Result<RunOutcome, SimulateError>
where
    M: FullModel<NY, NX> + Copy,
{
    let spec = spec(&run)?;
    if run.prescribed.is_active() {
        return prescribed_full::<M, NY, NX, N>(model, info, n_loads, spec, run, observer);
    }
    let (y, x) = full_state::<NY, NX>(run.y, run.x)?;
    let mut watch = Watch::new(run.validity, info);
    let mut ode = FullOde::<M, LoadSet, NY, NX, N>::new(model, run.loads, Some(n_loads))?;
    let z0 = FullOde::<M, LoadSet, NY, NX, N>::state(&y, &x);
    let result = spec.integrate(&mut ode, 0.0, z0, run.t_out, |t, z| {
        let (y, x) = z.as_slice().split_at(NY);
        let sample = watch.sample(|| full_sample(info, y, x));
        if watch.sizes(t, sample.as_ref()).is_break() {
            return ControlFlow::Break(());
        }
        observer(&Observation {
            t,
            y,
            x,
            validity: None,
            reactions: None,
        })
    });
    let (o, violations) = watch.finish(result)?;
    Ok(RunOutcome {
        violations,
        ..outcome(o, Vec::new())
    })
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

/// The spectra of the frozen first-order system along a perturbation run: the driver's
/// constant factorisations and its loads, copied, so that the observer can evaluate the
/// operating point while the integrator holds the driver.
struct Spectra<B, const NX0: usize, const NX1: usize> {
    body: B,
    loads: LoadSet,
    m0r: Factorization<NX0>,
    m0hat: Factorization<NX1>,
    layout: Layout,
    retained: Vec<usize>,
    u: Vec<f64>,
    /// The last operating point `(y0, x0, u)` and its result: a coasting body's spectrum does
    /// not change, and is not recomputed.
    last: Option<(Vec<f64>, Vec<spectral::Eigen>)>,
    /// The body, for the spectral gate's driving ratio, and the gate.
    info: BodyInfo,
    gate: f64,
}

impl<B: Copy, const NX0: usize, const NX1: usize> Spectra<B, NX0, NX1> {
    fn new<const NY0: usize, const NY1: usize>(
        body: B,
        loads: &LoadSet,
        info: &BodyInfo,
        gate: f64,
    ) -> Result<Self, SimulateError>
    where
        B: ZeroOrderModel<NY0, NX0> + FirstOrderModel<NY0, NX0, NY1, NX1>,
    {
        let mut m = SMatrix::<f64, NX0, NX0>::zeros();
        ZeroOrderModel::mass_matrix(&body, &mut m);
        let m0r = Factorization::new(m).ok_or(DriverError::SingularMassMatrix { which: "M0r" })?;
        let mut m = SMatrix::<f64, NX1, NX1>::zeros();
        FirstOrderModel::mass_matrix(&body, &mut m);
        let dense = DMatrix::from_column_slice(NX1, NX1, m.as_slice());
        let m0hat =
            Factorization::new(m).ok_or(DriverError::SingularMassMatrix { which: "M̂0" })?;
        let layout = if NY1 == NX1 {
            Layout::matched(NX1 - info.n_modes, &dense)
        } else {
            // No shared coordinate layout: unit weights, the modes last in y1 and in x1.
            let tagged = |n: usize| (0..n).map(move |i| (i + info.n_modes).checked_sub(n));
            Layout {
                mode: tagged(NY1).chain(tagged(NX1)).collect(),
                weight: vec![1.0; NY1 + NX1],
            }
        };
        Ok(Self {
            body,
            loads: loads.clone(),
            m0r,
            m0hat,
            layout,
            retained: (0..NY1 + NX1).collect(),
            u: vec![0.0; loads.len()],
            last: None,
            info: *info,
            gate,
        })
    }

    /// The unstable elastic eigenvalues at the zero-order state `(y0, x0)` at `t`; `None` if
    /// the spectrum could not be computed (a non-finite state: the integrator reports it).
    fn unstable<const NY0: usize, const NY1: usize>(
        &mut self,
        t: f64,
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
        tolerance: f64,
    ) -> Option<Vec<spectral::Eigen>>
    where
        B: ZeroOrderModel<NY0, NX0> + FirstOrderModel<NY0, NX0, NY1, NX1>,
    {
        self.loads.eval_into(t, &mut self.u);
        let key: Vec<f64> = y0.iter().chain(x0.iter()).chain(&self.u).copied().collect();
        if let Some((k, u)) = &self.last
            && *k == key
        {
            return Some(u.clone());
        }
        let mut f0 = SVector::<f64, NX0>::zeros();
        ZeroOrderModel::forcing(&self.body, y0, x0, &self.u, &mut f0);
        if !self.m0r.solve_mut(&mut f0) {
            return None;
        }
        if crate::monitor::driving_ratio(&self.info, x0.as_slice(), f0.as_slice()) < self.gate {
            // Barely driven: the elastic eigenvalues are the free ones, on the axis.
            return Some(Vec::new());
        }
        let at = OperatingPoint {
            t,
            y0,
            x0,
            xdot0: &f0,
            u: &self.u,
        };
        let a = spectral::first_order_matrix(&self.body, &self.m0hat, &at)?;
        let u = spectral::unstable(&a, &self.retained, &self.layout, tolerance)?;
        self.last = Some((key, u.clone()));
        Some(u)
    }
}

/// Re-linearisation (theory §6.2) at `t`: the zero-order motion restarts from the total rigid
/// state, `q1`, `p1` are kept and `R1`, `θ1`, `V1`, `ω1` reset. The new `x0` makes the new zero
/// order move as the old zero plus first order did: its coordinate rates `S0(y0') x0'` equal the
/// rigid rows of `ẏ0 + ẏ1` (P11: `Ṙ0 + C0 (V1 + π1 × V0)`, `θ̇0 + θ̇1`), solved in least
/// squares (a square solve in the plane). In space the attitude rows are the rate of
/// `e0 ⊗ exp(π1/2)` (seven rates for six velocities, consistent since the rate is tangent).
///
/// Why not the rigid rows of `M(y) x` of the reconstructed state (the body-frame momenta): at
/// the unchanged total `y` they give `x0' = x0 + x1` exactly (the mass matrix cancels), and the
/// reconstruction `V0 + V1` differs from the body-frame components of the rates the model
/// integrated, `C(θ)ᵀ C0 (V0 + V1 + π1 × V0)`, by `O(|π1|² |V0|)`. For a body that translates
/// fast those jumps add up restart after restart (measured: the end-origin beam under a 200 N
/// thrust, 10⁴ m/s velocity error after 24 s); the model's own rates carry none.
fn relinearise<
    B,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const NY: usize,
    const NX: usize,
>(
    frozen: &mut Spectra<B, NX0, NX1>,
    t: f64,
    (y0, x0, y1, x1): &PerturbationParts<NY0, NX0, NY1, NX1>,
) -> Option<PerturbationParts<NY0, NX0, NY1, NX1>>
where
    B: ZeroOrderModel<NY0, NX0>
        + FirstOrderModel<NY0, NX0, NY1, NX1>
        + Reconstruct<NY0, NX0, NY1, NX1, NY, NX>
        + Copy,
{
    let body = frozen.body;
    let (mut y, mut x) = (SVector::<f64, NY>::zeros(), SVector::<f64, NX>::zeros());
    body.reconstruct(y0, x0, y1, x1, &mut y, &mut x);
    let (mut ny0, mut nx0) = (SVector::zeros(), SVector::zeros());
    let (mut ny1, mut nx1) = (SVector::zeros(), SVector::zeros());
    body.split(&y, &x, &mut ny0, &mut nx0, &mut ny1, &mut nx1);
    // The rates the model integrates at this instant.
    frozen.loads.eval_into(t, &mut frozen.u);
    let mut xd0 = SVector::<f64, NX0>::zeros();
    ZeroOrderModel::forcing(&body, y0, x0, &frozen.u, &mut xd0);
    if !frozen.m0r.solve_mut(&mut xd0) {
        return None;
    }
    let at = OperatingPoint {
        t,
        y0,
        x0,
        xdot0: &xd0,
        u: &frozen.u,
    };
    let mut yd0 = SVector::<f64, NY0>::zeros();
    ZeroOrderModel::kinematics(&body, y0, x0, &mut yd0);
    let mut yd1 = SVector::<f64, NY1>::zeros();
    FirstOrderModel::kinematics(&body, &at, y1, x1, &mut yd1);
    let target = if NY0 == NX0 {
        // In the plane the rigid rows of ẏ1 are its first NY0 entries (y1 = [R1; θ1; q1]).
        DVector::from_fn(NY0, |i, _| yd0[i] + yd1[i])
    } else if NY0 == 7 && NX0 == 6 && NY1 >= 6 {
        // In space the total attitude is e0 ⊗ exp(π1/2) (R = R0 + R1 as in the plane): its
        // rate is ė0 ⊗ exp(π1/2) + e0 ⊗ d/dt exp(π1/2), with π̇1 from the first order.
        use crate::attitude::{quat_exp, quat_exp_rate, quat_mul};
        let pi1 = [y1[3], y1[4], y1[5]];
        let e0 = [y0[3], y0[4], y0[5], y0[6]];
        let ed0 = [yd0[3], yd0[4], yd0[5], yd0[6]];
        let a = quat_mul(&ed0, &quat_exp(&pi1));
        let b = quat_mul(&e0, &quat_exp_rate(&pi1, &[yd1[3], yd1[4], yd1[5]]));
        DVector::from_fn(7, |i, _| {
            if i < 3 {
                yd0[i] + yd1[i]
            } else {
                a[i - 3] + b[i - 3]
            }
        })
    } else {
        // A layout the runtime does not know: no restart rather than a wrong one.
        return None;
    };
    // S0(y0') column by column: the zero-order kinematics is linear in x0.
    let mut s0 = DMatrix::<f64>::zeros(NY0, NX0);
    for c in 0..NX0 {
        let mut e = SVector::<f64, NX0>::zeros();
        e[c] = 1.0;
        let mut col = SVector::<f64, NY0>::zeros();
        ZeroOrderModel::kinematics(&body, &ny0, &e, &mut col);
        s0.set_column(c, &DVector::from_column_slice(col.as_slice()));
    }
    let solved = s0.svd(true, true).solve(&target, 1e-14).ok()?;
    if !solved.iter().all(|v| v.is_finite()) {
        return None;
    }
    nx0.copy_from_slice(solved.as_slice());
    Some((ny0, nx0, ny1, nx1))
}

/// The perturbation model of `body`: zero and first order advanced together (theory §4.10),
/// `N = NY0 + NX0 + NY1 + NX1`, `N1 = NY1 + NX1` (the split scheme's first-order size). The
/// size measures are monitored at every output time and the spectrum of the frozen
/// first-order system every [`ValidityThresholds::spectral_interval`]; a relinearising run
/// restarts the zero-order motion where `|θ1|` passes its bound.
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
    info: &BodyInfo,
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
            body, info, n_loads, spec, run, observer,
        );
    }
    type P<B, const A: usize, const C: usize, const D: usize, const E: usize, const F: usize> =
        PerturbationOde<B, B, LoadSet, A, C, D, E, F>;
    let parts0 = split_initial::<B, NY0, NX0, NY1, NX1, NY, NX>(&body, &run)?;
    let policy = run.validity;
    let mut spectra =
        Spectra::<B, NX0, NX1>::new::<NY0, NY1>(body, &run.loads, info, policy.spectral_gate)?;
    let mut ode = P::<B, NY0, NX0, NY1, NX1, N>::new(body, body, run.loads, Some(n_loads))?;
    let mut watch = Watch::new(policy, info);
    let relinearising = policy.action == ValidityAction::Relinearise;
    let (mut t0, mut parts, mut t_out) = (0.0, parts0, run.t_out);
    let (mut stats, mut restarts) = (Stats::default(), Vec::new());
    loop {
        let z0 = P::<B, NY0, NX0, NY1, NX1, N>::state(&parts.0, &parts.1, &parts.2, &parts.3);
        let mut restart: Option<(f64, PerturbationParts<NY0, NX0, NY1, NX1>)> = None;
        let record = |t: f64, z: &SVector<f64, N>| {
            let state = P::<B, NY0, NX0, NY1, NX1, N>::parts(z);
            let (y0, x0, y1, x1) = &state;
            let validity = watch.sample(|| body.validity(y0, x0, y1, x1));
            if watch.sizes(t, validity.as_ref()).is_break() {
                return ControlFlow::Break(());
            }
            if watch.spectrum_due(t) {
                // No spectrum of a non-finite state: the integrator reports that state.
                if let Some(u) = spectra.unstable::<NY0, NY1>(t, y0, x0, policy.growth_rate)
                    && watch.growth(t, &u).is_break()
                {
                    return ControlFlow::Break(());
                }
            }
            let flow = observe_total(&body, t, (y0, x0, y1, x1), validity, observer);
            if flow.is_continue()
                && relinearising
                && t > t0
                && validity.is_some_and(|v| policy.restart_reason(&v).is_some())
            {
                restart = Some((t, state));
                return ControlFlow::Break(());
            }
            flow
        };
        let result = match run.scheme {
            // The implicit schemes run split: the first order is linear, one solve per step.
            Scheme::Spec(IntegratorSpec::Trapezoidal { step }) => {
                ode.integrate_split::<N1, _>(SplitTrapezoid { h: step }, t0, z0, t_out, record)
            }
            Scheme::Spec(IntegratorSpec::GeneralizedAlpha { step, rho_inf }) => ode
                .integrate_split_alpha::<N1, _>(
                    SplitGeneralizedAlpha { h: step, rho_inf },
                    t0,
                    z0,
                    t_out,
                    record,
                ),
            Scheme::Spec(spec) => spec.integrate(&mut ode, t0, z0, t_out, record),
            Scheme::Split { h } => {
                ode.integrate_split::<N1, _>(SplitTrapezoid { h }, t0, z0, t_out, record)
            }
        };
        if let Ok(o) = &result {
            stats.steps += o.stats.steps;
            stats.rejected += o.stats.rejected;
            stats.rhs_evals += o.stats.rhs_evals;
            stats.factorizations += o.stats.factorizations;
            stats.max_norm_error = stats.max_norm_error.max(o.stats.max_norm_error);
        }
        let next = match (&result, restart) {
            (Ok(_), Some((t, state))) => Some(
                relinearise::<B, NY0, NX0, NY1, NX1, NY, NX>(&mut spectra, t, &state)
                    .map(|p| (t, p))
                    .ok_or(IntegrateError::Model {
                        t,
                        reason: "re-linearisation failed: the zero-order kinematics cannot \
                                 carry the total rigid rates (singular or non-finite)"
                            .into(),
                    })?,
            ),
            _ => None,
        };
        match next {
            Some((t, p)) if t_out.iter().any(|&to| to > t) => {
                restarts.push(t);
                t_out = &t_out[t_out.partition_point(|&to| to <= t)..];
                (t0, parts) = (t, p);
            }
            _ => {
                let stopped_for_restart = next.is_some();
                let (o, violations) = watch.finish(result)?;
                return Ok(RunOutcome {
                    stats,
                    stopped: o.stopped && !stopped_for_restart,
                    violations,
                    restarts,
                    ..outcome(o, Vec::new())
                });
            }
        }
    }
}

/// The initial full state with the prescribed rigid entries set to the law at `t = 0`, the
/// rigid coordinates the laws start from, and what the law overrode.
fn prescribed_initial(run: &Run<'_>) -> (Vec<f64>, Vec<f64>, [f64; 3], Vec<String>) {
    let (mut y, mut x) = (run.y.to_vec(), run.x.to_vec());
    let r0 = [y[0], y[1], y[2]];
    let warnings = run.prescribed.apply_initial(&mut y, &mut x);
    (y, x, r0, warnings)
}

/// The full model with prescribed rigid motion ([`crate::prescribed`]); the deformation field
/// and the spin are monitored as in [`full`].
fn prescribed_full<M, const NY: usize, const NX: usize, const N: usize>(
    model: M,
    info: &BodyInfo,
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
    let mut watch = Watch::new(run.validity, info);
    let mut failure = None;
    let result = spec.integrate(&mut ode, 0.0, z0, run.t_out, |t, z| {
        match probe.observed(t, z) {
            Ok((y, x, r)) => {
                let sample = watch.sample(|| full_sample(info, y.as_slice(), x.as_slice()));
                if watch.sizes(t, sample.as_ref()).is_break() {
                    return ControlFlow::Break(());
                }
                observer(&Observation {
                    t,
                    y: y.as_slice(),
                    x: x.as_slice(),
                    validity: None,
                    reactions: Some(&r),
                })
            }
            Err(e) => {
                failure = Some(IntegrateError::from_rhs(e, t));
                ControlFlow::Break(())
            }
        }
    });
    finish_prescribed(watch, failure.map_or(result, Err), warnings)
}

/// The perturbation model with prescribed rigid motion ([`crate::prescribed`]); monitored as
/// in [`perturbation`], the spectrum taken of the free rows alone.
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
    info: &BodyInfo,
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
    let (y, x, r0, mut warnings) = prescribed_initial(&run);
    let policy = run.validity;
    if policy.action == ValidityAction::Relinearise {
        warnings.push(
            "re-linearisation is not applied with prescribed motion (the prescribed motion is \
             the zero order); the monitors warn instead"
                .into(),
        );
    }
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
    let mut watch = Watch::new(policy, info);
    // The spectrum of the free rows only: the prescribed coordinates' first-order entries are
    // zero, and their rows of the masked system are the identity.
    let mask = run.prescribed.mask();
    let prescribed = |i: usize| i < 3 && mask[i];
    let retained: Vec<usize> = (0..NY1 + NX1)
        .filter(|&i| !(prescribed(i) || (i >= NY1 && prescribed(i - NY1))))
        .collect();
    let layout = probe.layout(info.n_modes);
    let mut failure = None;
    let result = spec.integrate(&mut ode, 0.0, z0, run.t_out, |t, z| {
        match probe.eval(t, z, true) {
            Ok(e) => {
                let (y0, x0, y1, x1) = &e.state;
                let validity = watch.sample(|| body.validity(y0, x0, y1, x1));
                if watch.sizes(t, validity.as_ref()).is_break() {
                    return ControlFlow::Break(());
                }
                if watch.spectrum_due(t)
                    && crate::monitor::driving_ratio(info, x0.as_slice(), e.rates.1.as_slice())
                        >= policy.spectral_gate
                    && let Some(a) = probe.frozen_matrix(t, y0, x0, &e.rates.1)
                    && let Some(u) = spectral::unstable(&a, &retained, &layout, policy.growth_rate)
                    && watch.growth(t, &u).is_break()
                {
                    return ControlFlow::Break(());
                }
                let (mut y, mut x) = (SVector::<f64, NY>::zeros(), SVector::<f64, NX>::zeros());
                body.reconstruct(y0, x0, y1, x1, &mut y, &mut x);
                observer(&Observation {
                    t,
                    y: y.as_slice(),
                    x: x.as_slice(),
                    validity,
                    reactions: Some(&e.reactions),
                })
            }
            Err(e) => {
                failure = Some(IntegrateError::from_rhs(e, t));
                ControlFlow::Break(())
            }
        }
    });
    finish_prescribed(watch, failure.map_or(result, Err), warnings)
}

/// A prescribed run's result: an evaluation failure the observer caught takes the place of the
/// integrator's result, then the monitors' verdict.
fn finish_prescribed<const N: usize>(
    watch: Watch,
    result: Result<Outcome<N>, IntegrateError>,
    warnings: Vec<String>,
) -> Result<RunOutcome, SimulateError> {
    let (o, violations) = watch.finish(result)?;
    Ok(RunOutcome {
        violations,
        ..outcome(o, warnings)
    })
}

#[cfg(test)]
mod tests;
