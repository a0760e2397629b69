//! Lagrange's equations and the perturbation split, derived symbolically for a planar or a
//! spatial body (one derivation: [`RigidMotion`] supplies what differs, `hamel` writes the
//! quasi-coordinate rows once in vector form).
//!
//! Nothing here is a transcribed formula: the kinetic energy is the integral of
//! `½|v_P|²` over the material points, built from the kinematics of one point (theory §1.1–1.2)
//! as a polynomial in the point's station `X` and mode values `φ_i`, and integrated monomial by
//! monomial with the body's quadrature (`∫ X^a φ_i φ_j dm`, named constants). Generalised forces
//! come from the virtual work of each declared load. The equations are then
//! - ordinary Lagrange equations in the inertial coordinates `(Rx, Ry, θ, q)` (theory (S3), and
//! - Lagrange's equations in quasi-coordinates `(Vx, Vy, ω, p)` (theory (L1)–(L3), planar),
//!
//! each split into zero order (rigid, `q0 = p0 = 0`, eq. 15 / S4), the elastic residual `d`
//! (P4), and first order: the directional derivative of the full equations at the zero-order
//! motion (theory §4.7 rule 1), whose matrices are read off by differentiation.
//!
//! Files by concept: body constants and integrals over the body (`consts`), the derivation
//! of both forms (`derive`), the zero/first-order split of a form (`form`), the build-time
//! solves (`solve`: structured Schur solve, first-order accelerations, fused perturbation
//! rates), the energy expansion in ε (`energy`) and the full model's Jacobian for implicit
//! integrators (`jacobian`).

mod consts;
mod derive;
mod energy;
mod form;
mod hamel;
mod inertial;
mod jacobian;
mod quasi;
mod rigid;
mod solve;
mod spatial;
mod vector;

pub use derive::{derive_planar, derive_spatial};
pub use jacobian::FullJacobian;
pub use rigid::RigidMotion;

use crate::expr::{Arena, Id, Sym};

/// A body constant that enters the equations: a symbol, its value and how the emitter spells
/// it (an array element of a named constant table).
#[derive(Clone, Debug)]
pub struct BodyConst {
    pub sym: Sym,
    pub value: f64,
    /// The constant table (`M_TOTAL`, `PHI_BAR`, `M_QQ`, …).
    pub table: String,
    /// Index into the table (empty for scalars).
    pub index: Vec<usize>,
}

/// The symbols of one form of the equations: positions `y`, velocities `x` (generalised
/// rates or quasi-velocities) and their time derivatives `xd`.
#[derive(Clone, Debug)]
pub struct StateSyms {
    pub y: Vec<Sym>,
    pub x: Vec<Sym>,
    pub xd: Vec<Sym>,
}

/// Zero-order (rigid) equations `M0 ẋ0 = f0(y0, x0, u)` and the elastic residual `d(y0, x0, ẋ0, u)`.
#[derive(Clone, Debug)]
pub struct ZeroOrder {
    /// Rigid states: `y0 = (Rx0, Ry0, θ0)`, `x0`, `ẋ0`.
    pub syms: StateSyms,
    /// 3×3, row-major.
    pub mass: Vec<Id>,
    pub forcing: Vec<Id>,
    /// `d_q = Q0 − f_in`: the net modal load of the rigid motion (theory (P4), `n` entries.
    pub elastic_load: Vec<Id>,
    /// Kinematics `ẏ0 = S(y0) x0`.
    pub kinematics: Vec<Id>,
}

/// First-order equations `M1 ẋ1 + D1 x1 + K1 y1 = d` about the zero-order motion.
#[derive(Clone, Debug)]
pub struct FirstOrder {
    /// First-order states `y1 = (Rx1, Ry1, θ1, q1)`, `x1`, `ẋ1`.
    pub syms: StateSyms,
    /// `∂E1/∂ẋ1`, `∂E1/∂x1`, `∂E1/∂y1`: NQ×NQ row-major each.
    pub mass: Vec<Id>,
    pub damping: Vec<Id>,
    pub stiffness: Vec<Id>,
    /// `d` in every row (rigid rows are zero: the zero-order equations hold exactly).
    pub forcing: Vec<Id>,
    /// The residual `E1 = D E(z0)[z1]` itself, one per row (for `expand` and checks).
    pub residual: Vec<Id>,
    /// `ẏ1`: the linearised kinematics.
    pub kinematics: Vec<Id>,
    /// `ẋ1` solved symbolically with the numeric factor of a constant first-order mass matrix
    /// (quasi-coordinates); `None` where it depends on the state (inertial coordinates).
    pub accel: Option<Vec<Id>>,
}

/// One form of the equations (inertial or quasi-coordinates).
#[derive(Clone, Debug)]
pub struct Form {
    pub syms: StateSyms,
    /// `E(y, x, ẋ, u) = 0`, one per row: Lagrange's equations, loads moved left.
    pub residual: Vec<Id>,
    /// `M = ∂E/∂ẋ` (NQ×NQ row-major) and `f = −E|ẋ=0`, so that `M ẋ = f`.
    pub mass: Vec<Id>,
    pub forcing: Vec<Id>,
    /// `ẏ` in terms of `(y, x)`.
    pub kinematics: Vec<Id>,
    pub kinetic_energy: Id,
    pub zero: ZeroOrder,
    pub first: FirstOrder,
}

/// The perturbation expansion of the energies, `T = T0 + εT1 + ε²T2`, `V = V0 + εV1 + ε²V2`,
/// in quasi-coordinates, as functions of `(y0, x0, y1, x1)` with `q0 = p0 = 0`.
#[derive(Clone, Debug)]
pub struct Energies {
    pub t: [Id; 3],
    pub v: [Id; 3],
}

/// The structured solve of the quasi-coordinate full model `M(q) ẋ = f` (planar bodies): the
/// elastic block `M_ee = M_qq` and the rigid–elastic coupling `M_re` do not depend on the
/// state, so block elimination needs only numbers computed here, at build time,
/// `C1 = M_ee⁻¹ M_reᵀ` (n×3) and the Cholesky factor of `M_ee`, and a 3×3 Schur complement per
/// call: `S a = g` with `S = M_rr(q) − M_re C1`, `g = f_r − C1ᵀ f_e`; then `ẋ_e = h − C1 a`,
/// `h = M_ee⁻¹ f_e` by substitution with the numeric factor.
#[derive(Clone, Debug)]
pub struct SchurSolve {
    /// `S`, 3×3 row-major.
    pub s: Vec<Id>,
    pub g: Vec<Id>,
    pub h: Vec<Id>,
    /// `C1`, one row of three per elastic coordinate.
    pub c1: Vec<[f64; 3]>,
}

/// Everything derived for a planar body.
#[derive(Debug)]
pub struct PlanarModel {
    pub arena: Arena,
    pub name: String,
    pub n_modes: usize,
    pub load_names: Vec<String>,
    pub load_syms: Vec<Sym>,
    pub consts: Vec<BodyConst>,
    pub inertial: Form,
    pub quasi: Form,
    /// Strain energy `½ qᵀKq` in the full state.
    pub potential: Id,
    pub energies: Energies,
    /// Inertial linear momentum (X, Y) and angular momentum about O (z), in `(y, x)` of the
    /// quasi form.
    pub momentum: [Id; 3],
    /// The first-order part of `momentum` about the zero-order motion, in `(y0, x0, y1, x1)`
    /// (theory (C2): exact invariants of the free first-order system.
    pub momentum_1: [Id; 3],
    /// Block elimination for the quasi full model, when its structure allows (it always does
    /// for planar bodies; `None` would mean the generic factorisation).
    pub schur: Option<SchurSolve>,
    /// The whole perturbation right-hand side `[ẏ0; ẋ0; ẏ1; ẋ1]` (theory §4.10) in
    /// `(y0, x0, y1, x1, u)`: `ẋ0 = M0⁻¹ f0` with the constant `M0` factored here and put in
    /// for the `ẋ0` that the first-order coefficients read, so that one function shares every
    /// subexpression of both orders (the attitude's sine and cosine, `ω0²`, the loads). `None`
    /// unless both `M0` and `M̂0` are state-free and positive definite.
    pub perturbation_rates: Option<Vec<Id>>,
    /// The quasi full model's Jacobian blocks (implicit integrators).
    pub full_jacobian: FullJacobian,
}

/// Everything derived for a spatial body: the quasi-coordinate form only (theory §3: in space
/// the inertial Lagrange form has no use beside it), in the state layout
/// `y = (R, e, q)`, `x = (V, ω, p)`, first order `y1 = (R1, π1, q1)`.
#[derive(Debug)]
pub struct SpatialModel {
    pub arena: Arena,
    pub name: String,
    pub n_modes: usize,
    pub load_names: Vec<String>,
    pub load_syms: Vec<Sym>,
    pub consts: Vec<BodyConst>,
    pub quasi: Form,
    pub potential: Id,
    pub energies: Energies,
    /// Inertial linear momentum `P_I` (3) and angular momentum about the inertial origin
    /// `H_O` (3).
    pub momentum: Vec<Id>,
    /// Its first-order part about the zero-order motion.
    pub momentum_1: Vec<Id>,
    /// As [`PlanarModel::perturbation_rates`].
    pub perturbation_rates: Option<Vec<Id>>,
    pub full_jacobian: FullJacobian,
}

impl SpatialModel {
    /// Number of coordinates `y`: 7 rigid (R, quaternion) + n elastic.
    pub fn ny(&self) -> usize {
        7 + self.n_modes
    }
    /// Number of quasi-velocities `x`: 6 rigid + n elastic.
    pub fn nx(&self) -> usize {
        6 + self.n_modes
    }
}

impl PlanarModel {
    /// Number of generalised coordinates: 3 rigid + n elastic.
    pub fn nq(&self) -> usize {
        3 + self.n_modes
    }
}

fn syms(a: &mut Arena, names: &[String]) -> Vec<Sym> {
    names.iter().map(|n| a.symbol(n)).collect()
}

fn names(prefix: &[&str], elastic: &str, n: usize) -> Vec<String> {
    let mut v: Vec<String> = prefix.iter().map(|s| s.to_string()).collect();
    v.extend((0..n).map(|i| format!("{elastic}_{i}")));
    v
}

fn ids(a: &mut Arena, s: &[Sym]) -> Vec<Id> {
    s.iter().map(|&s| a.sym(s)).collect()
}

/// `acc[i] += add[i]`.
fn add_into(a: &mut Arena, acc: &mut [Id], add: &[Id]) {
    for (x, &y) in acc.iter_mut().zip(add) {
        *x = a.add2(*x, y);
    }
}

fn dot(a: &mut Arena, xs: &[Id], ys: &[Id]) -> Id {
    let ts: Vec<Id> = xs.iter().zip(ys).map(|(&x, &y)| a.mul2(x, y)).collect();
    a.add(&ts)
}
