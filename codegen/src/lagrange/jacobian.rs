//! The Jacobian of the full quasi-coordinate model, for implicit integrators: one more symbolic
//! derivative of the residual rows, not finite differences.
//!
//! The residual `E(y, x, ẋ, u) = M(y) ẋ − f(y, x, u)` is linear in `ẋ`, so `∂E/∂ẋ = M` is
//! already emitted; what is new is `∂E/∂y` (which carries `∂M/∂y · ẋ`, hence its `ẋ` argument),
//! `∂E/∂x = −∂f/∂x`, and `∂(S(y) x)/∂y` of the kinematics (`∂(S x)/∂x = S`, read off the
//! kinematics itself, which is linear in `x`). Structural zeros stay exact zeros (the derivative
//! of an expression free of a symbol is the zero node) and are never written.

use super::Form;
use crate::expr::{Arena, Id, Sym};

/// See the module documentation; every matrix row-major.
#[derive(Clone, Debug)]
pub struct FullJacobian {
    /// `∂E/∂y`, NX×NY, in `(y, x, ẋ, u)`.
    pub residual_y: Vec<Id>,
    /// `∂E/∂x`, NX×NX, in `(y, x, u)`.
    pub residual_x: Vec<Id>,
    /// `∂(S(y) x)/∂y`, NY×NY, in `(y, x)`.
    pub kinematics_y: Vec<Id>,
}

/// `∂rows/∂vars`, row-major, each entry factored for emission.
fn factored_jacobian(a: &mut Arena, rows: &[Id], vars: &[Sym]) -> Vec<Id> {
    let mut out = Vec::with_capacity(rows.len() * vars.len());
    for &r in rows {
        for &v in vars {
            let d = a.diff(r, v);
            let ex = a.expand(d);
            out.push(a.factor(ex));
        }
    }
    out
}

/// The full model's Jacobian blocks of `form` (its residual rows are the expanded ones, one
/// monomial per term, so each derivative is a sum of monomials before factoring).
pub(super) fn full_jacobian(a: &mut Arena, form: &Form) -> FullJacobian {
    let s = &form.syms;
    FullJacobian {
        residual_y: factored_jacobian(a, &form.residual, &s.y),
        residual_x: factored_jacobian(a, &form.residual, &s.x),
        kinematics_y: factored_jacobian(a, &form.kinematics, &s.y),
    }
}
