//! Traits that generated models implement.
//!
//! Notation follows docs/theory.md: `y` are coordinates (planar: `Rx, Ry, θ, q`), `x` are
//! quasi-velocities (planar: `Vx, Vy, ω, p`, body components), `u` are load magnitudes, one per
//! load the body declares, in declaration order. Subscripts 0 and 1 are the zero- and first-order
//! parts of the perturbation (theory §4.1).
//!
//! Conventions for every method that fills an output argument: the caller zeroes the output
//! before the call, so an implementation writes only the entries that are not structural zeros.
//! No method may allocate.
//!
//! The methods are autonomous in time: time enters only through the load magnitudes `u`, which
//! the driver evaluates from the scene's load profiles.

use nalgebra::{SMatrix, SVector};

/// The four parts of a perturbation state.
pub type PerturbationParts<const NY0: usize, const NX0: usize, const NY1: usize, const NX1: usize> = (
    SVector<f64, NY0>,
    SVector<f64, NX0>,
    SVector<f64, NY1>,
    SVector<f64, NX1>,
);

/// Linear and angular momentum of the body, inertial components.
///
/// `linear` is `P_I = C P_b` and `angular` is `H_O = R × P_I + C H_b`, the angular momentum
/// about the inertial origin `O` (theory (C1). A planar model fills the `x`, `y` components of
/// `linear` and the `z` component of `angular` and leaves the rest zero.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Momentum {
    /// `P_I`, kg m/s.
    pub linear: [f64; 3],
    /// `H_O`, kg m²/s.
    pub angular: [f64; 3],
}

impl Momentum {
    /// Euclidean norm of `linear`.
    pub fn linear_norm(&self) -> f64 {
        norm3(&self.linear)
    }
    /// Euclidean norm of `angular`.
    pub fn angular_norm(&self) -> f64 {
        norm3(&self.angular)
    }
}

pub(crate) fn norm3(a: &[f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Full nonlinear model in quasi-coordinates (theory §3.3–3.4, K7):
///
/// ```text
/// ẏ = S(y) x,        M(y) ẋ = f(y, x, u)
/// ```
///
/// `NY` coordinates, `NX` quasi-velocities. `M(y)` is the symmetric positive definite
/// mass matrix (T3); `f` collects everything else: gyroscopic and centrifugal terms
/// `-G(x) M x + 𝓡 ∂L/∂y`, elastic and gravity forces, damping and the applied loads.
pub trait FullModel<const NY: usize, const NX: usize> {
    /// `ẏ = S(y) x` (K7): `Ṙ = C V`, orientation rates, `q̇ = p`.
    fn kinematics(&self, y: &SVector<f64, NY>, x: &SVector<f64, NX>, ydot: &mut SVector<f64, NY>);

    /// `M(y)`, symmetric positive definite for an admissible basis (theory §7.4).
    fn mass_matrix(&self, y: &SVector<f64, NY>, m: &mut SMatrix<f64, NX, NX>);

    /// Right-hand side `f(y, x, u)` of `M(y) ẋ = f`, so that `ẋ = M⁻¹ f`.
    fn forcing(
        &self,
        y: &SVector<f64, NY>,
        x: &SVector<f64, NX>,
        u: &[f64],
        f: &mut SVector<f64, NX>,
    );

    /// Total mechanical energy `E = ½ xᵀ M(y) x + V(y)` (C1), J. Conserved for a free body
    /// without loads and damping.
    fn energy(&self, y: &SVector<f64, NY>, x: &SVector<f64, NX>) -> f64;

    /// Inertial linear and angular momentum (C1). Conserved for a free body without loads.
    fn momentum(&self, y: &SVector<f64, NY>, x: &SVector<f64, NX>) -> Momentum;

    /// `ẋ = M(y)⁻¹ f(y, x, u)` by a solve that exploits the model's structure (a generated
    /// model eliminates its constant elastic block at build time), written into `xdot`.
    /// `None`: the model has no such solve and the driver factors `M(y)`; `Some(false)`: the
    /// solve failed (singular).
    fn accelerations(
        &self,
        _y: &SVector<f64, NY>,
        _x: &SVector<f64, NX>,
        _u: &[f64],
        _xdot: &mut SVector<f64, NX>,
    ) -> Option<bool> {
        None
    }

    /// The residual's Jacobian blocks for implicit integrators: with `E = M(y) ẋ − f(y, x, u)`,
    /// `jy = ∂E/∂y` at the given `ẋ` (it carries `∂M/∂y · ẋ`) and `jx = ∂E/∂x = −∂f/∂x`
    /// (`∂E/∂ẋ` is `M`). Both outputs are zeroed by the caller. `None`: the model has none
    /// (a generated model always has, derived symbolically).
    fn residual_jacobian(
        &self,
        _y: &SVector<f64, NY>,
        _x: &SVector<f64, NX>,
        _xdot: &SVector<f64, NX>,
        _u: &[f64],
        _jy: &mut SMatrix<f64, NX, NY>,
        _jx: &mut SMatrix<f64, NX, NX>,
    ) -> Option<()> {
        None
    }

    /// Puts a coordinate vector back on its constraint after an accepted integrator step
    /// (never inside the stages): a spatial model renormalises its quaternion `y[3..7]`
    /// ([`crate::attitude::quat_normalise`]) and returns `| |e| − 1 |` from before. The
    /// default (a planar model, which has no constraint) changes nothing and returns 0.
    fn project(&self, _y: &mut SVector<f64, NY>) -> f64 {
        0.0
    }

    /// `∂(S(y) x)/∂y` into `jy` (zeroed by the caller); `∂(S x)/∂x = S(y)` is the kinematics at
    /// unit vectors. `None`: the model has none.
    fn kinematics_jacobian(
        &self,
        _y: &SVector<f64, NY>,
        _x: &SVector<f64, NX>,
        _jy: &mut SMatrix<f64, NY, NY>,
    ) -> Option<()> {
        None
    }
}

/// Zero-order (rigid) model (theory (P5):
///
/// ```text
/// ẏ0 = S0(y0) x0,    M0r ẋ0 = f0(y0, x0, u)
/// ```
///
/// `M0r` is the constant rigid mass matrix (`[[m I, S̃ᵀ], [S̃, J]]` in 3-D); `f0` is
/// `-G0r M0r x0` plus loads and gravity. Only `m`, `S`, `J` enter.
pub trait ZeroOrderModel<const NY0: usize, const NX0: usize> {
    /// `ẏ0 = S0(y0) x0`.
    fn kinematics(
        &self,
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
        ydot0: &mut SVector<f64, NY0>,
    );

    /// The constant, symmetric positive definite `M0r`. Called once, at driver construction.
    fn mass_matrix(&self, m0: &mut SMatrix<f64, NX0, NX0>);

    /// Right-hand side `f0(y0, x0, u)` of `M0r ẋ0 = f0`.
    fn forcing(
        &self,
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
        u: &[f64],
        f0: &mut SVector<f64, NX0>,
    );

    /// As [`FullModel::project`], for the zero-order coordinates: a spatial model
    /// renormalises the quaternion `y0[3..7]` and returns `| |e| − 1 |` from before; the
    /// default changes nothing and returns 0. The first-order coordinates need none (`π1` is
    /// a rotation vector).
    fn project(&self, _y0: &mut SVector<f64, NY0>) -> f64 {
        0.0
    }
}

/// The zero-order motion at one instant, the point about which the first-order model is
/// linearised. `xdot0` comes from the zero-order equations at the same `(t, y0, x0)`.
#[derive(Debug, Clone, Copy)]
pub struct OperatingPoint<'a, const NY0: usize, const NX0: usize> {
    /// Time, s.
    pub t: f64,
    /// Zero-order coordinates.
    pub y0: &'a SVector<f64, NY0>,
    /// Zero-order quasi-velocities.
    pub x0: &'a SVector<f64, NX0>,
    /// Zero-order accelerations `ẋ0` (P5); `K̂` and `d` depend on them (P10, P4).
    pub xdot0: &'a SVector<f64, NX0>,
    /// Load magnitudes at `t`, one per declared load.
    pub u: &'a [f64],
}

/// First-order model (theory (P7), P11): linear in `(y1, x1)`, coefficients from the zero-order
/// motion,
///
/// ```text
/// M̂0 ẋ1 + D(y0, x0, u) x1 + K̂(y0, x0, ẋ0, u) y1 = d(y0, x0, ẋ0, u)
/// ẏ1 = kinematics(y0, x0, y1, x1)      (linear in y1, x1)
/// ```
///
/// `NX1` first-order quasi-velocities `[V1; ω1; p1]`, `NY1` first-order coordinates
/// `[R1; π1; q1]` (planar: `[Rx1, Ry1, θ1, q1]`). Load linearisations `-∂H/∂x`, `-∂H/∂y` and modal
/// damping are part of `D` and `K̂` (theory §4.8); `d` includes the first-order applied loads
/// that do not depend on `(y1, x1)`.
pub trait FirstOrderModel<const NY0: usize, const NX0: usize, const NY1: usize, const NX1: usize> {
    /// `M̂0 = M(q = 0)`: constant in quasi-coordinates, symmetric positive definite. Called once,
    /// at driver construction.
    fn mass_matrix(&self, m: &mut SMatrix<f64, NX1, NX1>);

    /// `D = G0 M̂0 + B(x0) + G̃(x0)` (+ damping and `-∂H/∂x`), the coefficient of `x1` (P7–P9).
    fn damping(&self, at: &OperatingPoint<'_, NY0, NX0>, d: &mut SMatrix<f64, NX1, NX1>);

    /// `K̂ = [K̂_R | K̂_π | K̂_q]`, the coefficient of `y1` (P10), an `NX1 × NY1` matrix; the
    /// `R1` columns are zero for a free body.
    fn stiffness(&self, at: &OperatingPoint<'_, NY0, NX0>, k: &mut SMatrix<f64, NX1, NY1>);

    /// `H1|_{y1=x1=0} + d`: the forcing of the first-order equations, i.e. the residual of the
    /// full equations on the zero-order motion (P4, P13) plus applied first-order loads.
    fn forcing(&self, at: &OperatingPoint<'_, NY0, NX0>, d: &mut SVector<f64, NX1>);

    /// `ẋ1 = M̂0⁻¹ (d − D x1 − K̂ y1)` computed directly where the model can (a generated model
    /// folds the constant `M̂0` in at build time); `None`: the driver assembles `D`, `K̂` and
    /// `d` and solves with its own factorisation of `M̂0`.
    fn accelerations(
        &self,
        _at: &OperatingPoint<'_, NY0, NX0>,
        _y1: &SVector<f64, NY1>,
        _x1: &SVector<f64, NX1>,
        _xdot1: &mut SVector<f64, NX1>,
    ) -> Option<()> {
        None
    }

    /// `ẏ1` (P11): `Ṙ1 = C0 (V1 + π1 × V0)`, `π̇1 = ω1 − ω0 × π1`, `q̇1 = p1`.
    fn kinematics(
        &self,
        at: &OperatingPoint<'_, NY0, NX0>,
        y1: &SVector<f64, NY1>,
        x1: &SVector<f64, NX1>,
        ydot1: &mut SVector<f64, NY1>,
    );

    /// The whole perturbation right-hand side `(ẏ0, ẋ0, ẏ1, ẋ1)` at `(y0, x0, y1, x1)` in one
    /// call, for a model that is also the body's zero-order model (a generated body emits it
    /// as one function, so both orders share their subexpressions). It must equal what the
    /// driver composes from [`ZeroOrderModel`] and the methods above; `None`: compose.
    fn perturbation_rates(
        &self,
        _state: &PerturbationParts<NY0, NX0, NY1, NX1>,
        _u: &[f64],
        _rates: &mut PerturbationParts<NY0, NX0, NY1, NX1>,
    ) -> Option<()> {
        None
    }
}

/// Size measures of the first-order motion that decide whether it is still valid (theory §6.2).
/// [`crate::monitor::ValidityMonitor`] turns them into ratios and checks thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ValiditySample {
    /// `|ω0|`, rad/s.
    pub omega0: f64,
    /// `|ω1|`, rad/s.
    pub omega1: f64,
    /// `|π1|` (planar: `|θ1|`), rad.
    pub rotation1: f64,
    /// `max |Φ q1| / ℓ` over the body, with `ℓ` a characteristic body length; dimensionless.
    pub deflection_ratio: f64,
    /// `max |∂u/∂x|` of the deformation `u = Φ q1` over the body, rad (small-slope limit).
    pub slope: f64,
}

/// How a perturbation model combines its parts and splits a full state (theory (P12), 4.6).
///
/// `NY`, `NX` are the sizes of the full model's `y`, `x`.
pub trait Reconstruct<
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const NY: usize,
    const NX: usize,
>
{
    /// Total motion `y ≈ y0 + y1`, `x ≈ x0 + x1` in the full model's coordinates (planar:
    /// `Rx0 + Rx1`, `θ0 + θ1`, `q1`; spatial: `C0 exp(π̃1)` mapped to the full orientation).
    #[allow(clippy::too_many_arguments)]
    fn reconstruct(
        &self,
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
        y1: &SVector<f64, NY1>,
        x1: &SVector<f64, NX1>,
        y: &mut SVector<f64, NY>,
        x: &mut SVector<f64, NX>,
    );

    /// Initial split (4.6): the rigid part of `(y, x)` goes to zero order, the deformation and
    /// elastic velocity to first order, the first-order rigid perturbations start at zero.
    /// `reconstruct(split(y, x)) == (y, x)`.
    #[allow(clippy::too_many_arguments)]
    fn split(
        &self,
        y: &SVector<f64, NY>,
        x: &SVector<f64, NX>,
        y0: &mut SVector<f64, NY0>,
        x0: &mut SVector<f64, NX0>,
        y1: &mut SVector<f64, NY1>,
        x1: &mut SVector<f64, NX1>,
    );

    /// Validity measures of the first-order motion at this state (6.2).
    fn validity(
        &self,
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
        y1: &SVector<f64, NY1>,
        x1: &SVector<f64, NX1>,
    ) -> ValiditySample;
}
