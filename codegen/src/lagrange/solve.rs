//! Solves done at build time with the body's numbers: the state-free mass blocks are
//! evaluated and factored here, so the emitted code only substitutes (the structured Schur
//! solve of the full model, the first-order accelerations, the fused perturbation rates).

use super::{BodyConst, Form, SchurSolve};
use crate::expr::{Arena, Id, Sym};
use std::collections::BTreeMap;

/// The numeric value of a square state-free matrix (row-major exprs), `None` if it depends on
/// the state.
fn constant_matrix(a: &Arena, consts: &[BodyConst], m: &[Id], n: usize) -> Option<Vec<Vec<f64>>> {
    let mut env = vec![0.0; a.n_syms()];
    let mut is_const = vec![false; a.n_syms()];
    for c in consts {
        env[c.sym.index()] = c.value;
        is_const[c.sym.index()] = true;
    }
    let entries = &m[..n * n];
    if !entries
        .iter()
        .all(|&e| a.free_syms(e).iter().all(|s| is_const[s.index()]))
    {
        return None;
    }
    let values = a.eval_many(entries, &env).ok()?;
    Some(values.chunks(n).map(<[f64]>::to_vec).collect())
}

/// See [`super::PlanarModel::perturbation_rates`].
pub(super) fn perturbation_rates(
    a: &mut Arena,
    consts: &[BodyConst],
    form: &Form,
) -> Option<Vec<Id>> {
    let z = &form.zero;
    let accel1 = form.first.accel.as_ref()?;
    let l = crate::body::cholesky(&constant_matrix(a, consts, &z.mass, z.syms.x.len())?)?;
    let xdot0 = solve_with_factor(a, &l, &z.forcing);
    let map: BTreeMap<Sym, Id> = z
        .syms
        .xd
        .iter()
        .copied()
        .zip(xdot0.iter().copied())
        .collect();
    let mut out = z.kinematics.clone();
    out.extend(&xdot0);
    out.extend(&form.first.kinematics);
    out.extend(a.subs_all(accel1, &map));
    Some(out)
}

/// `A⁻¹ b` for symbolic `b`, with `A = L Lᵀ` numeric: forward and back substitution (backward
/// stable, unlike an explicit inverse; zeros of `L` are skipped, so a diagonal `A` costs n).
fn solve_with_factor(a: &mut Arena, l: &[Vec<f64>], b: &[Id]) -> Vec<Id> {
    let n = b.len();
    let mut z: Vec<Id> = Vec::with_capacity(n);
    for i in 0..n {
        let mut terms = vec![b[i]];
        for (k, &zk) in z.iter().enumerate() {
            if l[i][k] != 0.0 {
                terms.push(a.scaled(-l[i][k], zk));
            }
        }
        let sum = a.add(&terms);
        z.push(a.scaled(1.0 / l[i][i], sum));
    }
    let mut x: Vec<Id> = vec![a.zero(); n];
    for i in (0..n).rev() {
        let mut terms = vec![z[i]];
        for k in i + 1..n {
            if l[k][i] != 0.0 {
                terms.push(a.scaled(-l[k][i], x[k]));
            }
        }
        let sum = a.add(&terms);
        // Kept in substitution form: expanding would reassociate the sums and lose the
        // backward stability that makes this worth doing for ill-conditioned bases.
        x[i] = a.scaled(1.0 / l[i][i], sum);
    }
    x
}

/// `ẋ1 = M̂0⁻¹ (d − D x1 − K y1)` of the quasi first-order equations, with the constant `M̂0`
/// factored here (theory §4.5: "M̂0 factored once" — at build time), as expressions in
/// `(y0, x0, ẋ0, u, y1, x1)`; `None` if `M̂0` is not state-free or not positive definite.
pub(super) fn first_order_accel(
    a: &mut Arena,
    consts: &[BodyConst],
    form: &Form,
) -> Option<Vec<Id>> {
    let f = &form.first;
    let nq = f.syms.x.len();
    let m = constant_matrix(a, consts, &f.mass, nq)?;
    let l = crate::body::cholesky(&m)?;
    let y1: Vec<Id> = f.syms.y.iter().map(|&s| a.sym(s)).collect();
    let x1: Vec<Id> = f.syms.x.iter().map(|&s| a.sym(s)).collect();
    let mut rhs = Vec::with_capacity(nq);
    for r in 0..nq {
        let mut terms = vec![f.forcing[r]];
        for c in 0..nq {
            for (mat, v) in [(&f.damping, x1[c]), (&f.stiffness, y1[c])] {
                let e = mat[r * nq + c];
                if !a.is_zero(e) {
                    let t = a.mul2(e, v);
                    terms.push(a.neg(t));
                }
            }
        }
        rhs.push(a.add(&terms));
    }
    Some(solve_with_factor(a, &l, &rhs))
}

/// Builds [`SchurSolve`] if `M_ee` and `M_re` are state-free and `M_ee` is positive definite.
pub(super) fn schur_solve(
    a: &mut Arena,
    consts: &[BodyConst],
    form: &Form,
    n: usize,
) -> Option<SchurSolve> {
    let nq = 3 + n;
    let mut env = vec![0.0; a.n_syms()];
    let mut is_const = vec![false; a.n_syms()];
    for c in consts {
        env[c.sym.index()] = c.value;
        is_const[c.sym.index()] = true;
    }
    let entry = |a: &Arena, r: usize, c: usize| -> Option<f64> {
        let e = form.mass[r * nq + c];
        if a.free_syms(e).iter().all(|s| is_const[s.index()]) {
            a.eval(e, &env).ok()
        } else {
            None
        }
    };
    let mut m_ee = vec![vec![0.0; n]; n];
    let mut m_re = vec![[0.0; 3]; n];
    for i in 0..n {
        for (j, slot) in m_ee[i].iter_mut().enumerate() {
            *slot = entry(a, 3 + i, 3 + j)?;
        }
        for (k, slot) in m_re[i].iter_mut().enumerate() {
            *slot = entry(a, k, 3 + i)?;
        }
    }
    let l = crate::body::cholesky(&m_ee)?;
    let solve = |b: &[f64]| -> Vec<f64> {
        let mut z = b.to_vec();
        for i in 0..n {
            for k in 0..i {
                z[i] -= l[i][k] * z[k];
            }
            z[i] /= l[i][i];
        }
        for i in (0..n).rev() {
            for k in i + 1..n {
                z[i] -= l[k][i] * z[k];
            }
            z[i] /= l[i][i];
        }
        z
    };
    let mut c1 = vec![[0.0; 3]; n];
    for k in 0..3 {
        let col: Vec<f64> = m_re.iter().map(|r| r[k]).collect();
        for (i, v) in solve(&col).into_iter().enumerate() {
            c1[i][k] = v;
        }
    }
    let fr = &form.forcing[..3];
    let fe = &form.forcing[3..];
    let mut s = Vec::with_capacity(9);
    for r in 0..3 {
        for c in 0..3 {
            let s0: f64 = m_re.iter().zip(&c1).map(|(mr, cc)| mr[r] * cc[c]).sum();
            let k = a.num(s0);
            let d = a.sub(form.mass[r * nq + c], k);
            s.push(a.factor(d));
        }
    }
    let mut g = Vec::with_capacity(3);
    for k in 0..3 {
        let mut terms = vec![fr[k]];
        for i in 0..n {
            if c1[i][k] != 0.0 {
                terms.push(a.scaled(-c1[i][k], fe[i]));
            }
        }
        let sum = a.add(&terms);
        let ex = a.expand(sum);
        g.push(a.factor(ex));
    }
    // h = M_ee⁻¹ f_e by substitution with the numeric factor.
    let h = solve_with_factor(a, &l, fe);
    Some(SchurSolve { s, g, h, c1 })
}
