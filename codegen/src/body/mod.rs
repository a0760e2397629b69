//! Body integrals of a declared line body by composite Gauss–Legendre quadrature (theory §2.1,
//! planar form S1): parameters are evaluated, the body is checked (mass, stations, strain
//! energy, independence of the admissible functions from the rigid motions), and the mass and
//! stiffness integrals are summed over quadrature points that later stages can reuse. A
//! spatial appendage may instead be read from a modal table (`table`): its nodes are the
//! points, with the table's masses, shapes and stiffness.
// Index loops over modes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

mod eval;
mod foreshorten;
mod integrate;
mod linalg;
mod spatial;
mod strain;
pub mod table;
#[cfg(test)]
mod tests;

use crate::modes::ModeSet;
use crate::spec::{Axis, Family, ForceDir};
pub use foreshorten::Foreshortening;
pub use integrate::{integrate, integrate_variant};
pub(crate) use linalg::cholesky;
pub use spatial::{
    AppendageInfo, FieldInfo, RigidHub, RotaryPoint, SpatialIntegrals, SpatialLoad,
    SpatialLoadKind, SpatialPoint, TableSource, integrate_spatial, integrate_spatial_in,
};

/// Largest number of modes accepted per field (the parser's limit too, from `spec`): it also
/// bounds the quadrature work (≈ 2100 points × n² for K) on absurd input.
pub use crate::spec::MAX_MODES;

/// Relative tolerance of the quadratic-form test on the strain energy (theory: e(0) = 0,
/// e(2v) = 4e(v), polarisation consistent) and of station round-off at the line's ends.
const QUADRATIC_TOL: f64 = 1e-12;

/// A Cholesky pivot below this fraction of its diagonal entry counts as singular: the
/// admissible functions are then (nearly) dependent on the rigid-body fields.
const PIVOT_TOL: f64 = 1e-12;

/// Quadrature plan `(order, panels)` for a field of this family: Gauss–Legendre of order 8
/// (polynomials: max(8, n + 3), at most 20) on 4n + 8 equal panels. A panel then spans at
/// most ≈ 0.8 rad of the highest beam mode's wave (βL ≈ (n + ½)π over 4n + 8 panels), so the
/// 8-point rule's error term (h·β)^16/16! is below rounding: the K eigenvalues of 16 and 40
/// free–free modes come out to ~3e-15 relative (contract: 1e-10). The order n + 3 makes
/// ∫X²φ_iφ_j dm exact for polynomial modes on a uniform line; beyond 17 polynomial modes M̂0
/// is numerically singular anyway (Hilbert-like Gram matrix), hence the cap.
pub fn quadrature_plan(family: Family) -> (usize, usize) {
    let n = family.modes();
    let order = match family {
        Family::Polynomial { .. } => (n + 3).clamp(8, 20),
        Family::FreeFreeBeam { .. }
        | Family::ClampedFreeBeam { .. }
        | Family::ClampedFreeRod { .. }
        | Family::Table { .. } => 8,
    };
    (order, 4 * n + 8)
}

/// One mass point of the discretised body: a quadrature point of the line (mass μ·w), the
/// hub (its mass, at X = 0) or a point mass (at X = station − x_o). `phi`, `dphi`, `ddphi`
/// are φ_i, dφ_i/dx, d²φ_i/dx² there.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadPoint {
    /// Body-frame coordinate X = x − x_o.
    pub x: f64,
    pub mass: f64,
    pub phi: Vec<f64>,
    pub dphi: Vec<f64>,
    pub ddphi: Vec<f64>,
}

/// What a declared load needs from the body.
#[derive(Clone, Debug, PartialEq)]
pub enum LoadPointKind {
    /// A couple about the axis (z for planar bodies); applied at a station `Some((X, φ_i'))`
    /// it also loads the modes through the element's rotation.
    Torque {
        axis: Axis,
        at: Option<(f64, Vec<f64>)>,
    },
    /// A point force at body coordinate `x` (X = station − x_o), with φ_i and dφ_i/dx there.
    Force {
        dir: ForceDir,
        x: f64,
        phi: Vec<f64>,
        dphi: Vec<f64>,
    },
}

/// A declared load, in declaration order (its magnitude is input `u[k]`).
#[derive(Clone, Debug, PartialEq)]
pub struct LoadPoint {
    pub name: String,
    pub kind: LoadPointKind,
}

/// The integrals of a planar line body (theory (S1), with X = x − x_o the body-frame
/// coordinate along the line and φ_i the admissible functions of the transverse field:
/// m = ∫dm, S_o = ∫X dm, I_o = ∫X² dm + I_hub, Φ̄_i = ∫φ_i dm, Φ̃_i = ∫Xφ_i dm,
/// M_ij = ∫φ_iφ_j dm, K_ij = ∫ d_iᵀ H(x) d_j dx with d_i = (φ_i, φ_i', φ_i'') and H the Hessian
/// of the strain-energy density, so that V = ½qᵀKq. The hub's mass and the point masses are
/// points of `points` (after the quadrature points, hub first, then point masses in
/// declaration order), so every ∫ dm above includes them.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyIntegrals {
    pub name: String,
    pub n_modes: usize,
    /// Parameters in declaration order with their values.
    pub params: Vec<(String, f64)>,
    /// The line [a, b] in line coordinates.
    pub line: (f64, f64),
    /// x_o, the line coordinate of the body-frame origin.
    pub origin_station: f64,
    pub points: Vec<QuadPoint>,
    /// Rotary inertia of the hub about z (already included in `i_o`).
    pub hub_inertia: f64,
    pub m: f64,
    pub s_o: f64,
    pub i_o: f64,
    pub phi_bar: Vec<f64>,
    pub phi_tilde: Vec<f64>,
    pub m_qq: Vec<Vec<f64>>,
    pub k: Vec<Vec<f64>>,
    pub loads: Vec<LoadPoint>,
    /// Body X of the line end b and φ_i(b).
    pub tip: (f64, Vec<f64>),
    /// The admissible functions as integrated (beam modes mass-normalised), to evaluate at
    /// other stations of the line (line coordinate x, not body X).
    pub modes: ModeSet,
    /// Geometric stiffening (theory §6.1): the foreshortening tables, when generated with it.
    pub foreshortening: Option<Foreshortening>,
}

/// Relative size below which an integral that cancels is a structural zero.
pub const STRUCTURAL_ZERO: f64 = 1e-12;

impl BodyIntegrals {
    /// `(∫ X^k Π_{i∈modes} φ_i dm, ∫ |X^k Π φ_i| dm)` over `points` (hub mass included, hub
    /// rotary inertia not). The second value is the scale for deciding that the first is a
    /// structural zero: a value with |value| ≤ 1e-12·scale (cancellation to round-off, as for
    /// the first moments in mean axes) is returned as exactly 0. Repeated indices multiply.
    ///
    /// # Panics
    /// If a mode index is ≥ `n_modes` (a generator bug, not user input).
    pub fn moment(&self, x_power: u32, modes: &[usize]) -> (f64, f64) {
        let (mut value, mut scale) = (0.0, 0.0);
        for p in &self.points {
            let mut f = p.x.powi(x_power as i32);
            for &i in modes {
                f *= p.phi[i];
            }
            value += f * p.mass;
            scale += (f * p.mass).abs();
        }
        if value.abs() <= STRUCTURAL_ZERO * scale {
            value = 0.0;
        }
        (value, scale)
    }
}
