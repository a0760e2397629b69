//! quasiflex-runtime: what generated models run on.
//!
//! Owns
//! * the model traits that generated code implements ([`model`]): the full nonlinear model in
//!   quasi-coordinates, the zero-order (rigid) model, the first-order (linear time-varying) model
//!   and the reconstruction of the total motion (theory §3.4, 4.4–4.6);
//! * integrators ([`ode`]) and the runs they start, which their owner steps ([`Solver`]: step,
//!   advance to a time, interpolate, read and replace the state, change the inputs between
//!   steps): fixed-step RK4 and adaptive Dormand–Prince 5(4) with dense output;
//!   the exponential RK4 that integrates the stiff linear part exactly ([`exponential`]);
//!   implicit generalized-α and the trapezoidal rule with Newton on the system's Jacobian (the
//!   generated one for the full model) ([`implicit`]);
//! * adapters that turn models into ODEs, including the perturbation driver that advances zero
//!   and first order together as one system (theory §4.10) ([`driver`]);
//! * unit-quaternion attitude of a spatial body ([`attitude`]): direction cosines, products,
//!   rotation angles and vectors between attitudes, the small-rotation composition;
//! * the object-safe view of a generated body ([`body`]: its declared names, sizes and shapes,
//!   the registry a build script writes, and [`include_bodies!`]) and one run of a scene on it
//!   behind an interface without const sizes ([`simulate`]);
//! * load profiles ([`loads`]), monitors of conservation and validity ([`monitor`], theory §6.2, 7),
//!   the spectral monitor of the frozen first-order system ([`spectral`], 6.1), re-linearisation
//!   of a perturbation run ([`simulate`], 6.2) and the scene file types ([`scene`]).
//!
//! Must not touch: any particular body (bodies reach the runtime only through the traits) or the
//! symbolic engine (`quasiflex-codegen`); generated code depends on this crate, never the reverse.
//!
//! `theory §x.y` and `theory (label)` in this crate cite `docs/theory.md`.

// `!(x > 0.0)` is deliberate throughout: it also rejects NaN, which `x <= 0.0` would let through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod attitude;
pub mod body;
pub mod driver;
pub mod exponential;
pub mod implicit;
pub mod linalg;
pub mod loads;
pub mod model;
pub mod monitor;
pub mod ode;
pub mod prescribed;
pub mod scene;
pub mod simulate;
pub mod spectral;
pub mod split;

/// The linear algebra generated code is written in, re-exported so that a generated module
/// needs no dependency of its own.
pub use nalgebra;

pub use body::{Body, BodyInfo, MotionKind, Registry};
pub use driver::{DriverError, FullOde, PerturbationOde, RigidOde};
pub use exponential::ExpRk4;
pub use implicit::{GeneralizedAlpha, Newton, Refresh};
pub use linalg::{Factorization, jacobian_fd};
pub use loads::{LoadProfile, LoadSet, Loads, NoLoads};
pub use model::{
    FirstOrderModel, FullModel, Momentum, OperatingPoint, PerturbationParts, Reconstruct,
    ValiditySample, ZeroOrderModel,
};
pub use monitor::{
    ConservationMonitor, Drift, ValidityAction, ValidityMonitor, ValidityReason,
    ValidityThresholds, Violation,
};
pub use ode::{
    AnySolver, Dopri5, Dopri5Solver, FixedMethod, FixedStep, IntegrateError, Integrator, OdeSystem,
    Outcome, RhsError, Rk4, Solver, Stats,
};
pub use scene::{IntegratorSpec, ModelKind, Scene, SceneError};
pub use simulate::{Observation, Observer, Run, RunOutcome, Scheme, SimulateError};
pub use split::{SplitGeneralizedAlpha, SplitSolver, SplitTrapezoid};
