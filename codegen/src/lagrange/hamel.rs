//! Lagrange's equations in quasi-coordinates (Hamel's form, theory (L1)–(L3)), written once in
//! vector form for every motion kind:
//!
//! ```text
//! d/dt ∂T/∂V + ω × ∂T/∂V                 = F
//! d/dt ∂T/∂ω + ω × ∂T/∂ω + V × ∂T/∂V     = M_o
//! d/dt ∂T/∂p − ∂T/∂q + ∂V/∂q             = Q
//! ```
//!
//! with the components a motion kind has (the plane keeps `F_x`, `F_y`, `M_z`).

use super::StateSyms;
use super::rigid::RigidMotion;
use super::vector::{V3, cross};
use crate::expr::{Arena, Id, Sym};

/// The residual rows `E(y, x, ẋ, u) = 0`, one per quasi-velocity, expanded so that like terms
/// from different routes (the two halves of the Coriolis term, the cancelling `V × P` pieces)
/// combine before emission. `loads` are the generalised forces of the loads per quasi-velocity,
/// `n` the number of elastic coordinates (the last `n` of `y` and `x`).
pub(super) fn hamel_rows(
    a: &mut Arena,
    motion: RigidMotion,
    s: &StateSyms,
    n: usize,
    t: Id,
    potential: Id,
    loads: &[Id],
) -> Vec<Id> {
    let (nyr, nxr) = (motion.ny(), motion.nx());
    let quasi_rates: Vec<(Sym, Id)> = {
        let mut r = Vec::new();
        for i in 0..n {
            let p = a.sym(s.x[nxr + i]);
            r.push((s.y[nyr + i], p));
        }
        for (k, &x) in s.x.iter().enumerate() {
            let xd = a.sym(s.xd[k]);
            r.push((x, xd));
        }
        r
    };
    let mom: Vec<Id> = s.x.iter().map(|&v| a.diff(t, v)).collect();
    let dmom: Vec<Id> = mom
        .iter()
        .map(|&m| a.time_derivative(m, &quasi_rates))
        .collect();
    let x: Vec<Id> = s.x[..nxr].iter().map(|&v| a.sym(v)).collect();
    let (v, w) = motion.velocities(a, &x);
    let (lin, ang) = motion.components();
    let zero = a.zero();
    let pick = |vals: &[Id], idx: &[Option<usize>; 3]| -> V3 {
        [0, 1, 2].map(|c| idx[c].map_or(zero, |k| vals[k]))
    };
    let (p, h) = (pick(&mom, &lin), pick(&mom, &ang));
    let (dp, dh) = (pick(&dmom, &lin), pick(&dmom, &ang));
    let wxp = cross(a, &w, &p);
    let wxh = cross(a, &w, &h);
    let vxp = cross(a, &v, &p);
    let mut rows = vec![zero; nxr + n];
    for c in 0..3 {
        if let Some(k) = lin[c] {
            let r = a.add2(dp[c], wxp[c]);
            rows[k] = r;
        }
    }
    for c in 0..3 {
        if let Some(k) = ang[c] {
            let r = a.add(&[dh[c], wxh[c], vxp[c]]);
            rows[k] = r;
        }
    }
    let mut out = Vec::with_capacity(nxr + n);
    for (k, r) in rows.into_iter().take(nxr).enumerate() {
        let r = a.sub(r, loads[k]);
        out.push(a.expand(r));
    }
    for i in 0..n {
        let dtq = a.diff(t, s.y[nyr + i]);
        let dvq = a.diff(potential, s.y[nyr + i]);
        let r = a.add(&[dmom[nxr + i], dvq]);
        let r = a.sub(r, dtq);
        let r = a.sub(r, loads[nxr + i]);
        out.push(a.expand(r));
    }
    out
}
