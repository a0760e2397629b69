//! The energies expanded in ε (theory §4.2) and the momenta, the quantities the run-time
//! monitors check.

use super::consts::{Consts, PointSyms, integrate, truncate_degree};
use super::quasi::Quasi;
use super::rigid::RigidMotion;
use super::{Energies, Form};
use crate::expr::{Arena, Id};
use std::collections::BTreeMap;

/// `T(z0 + ε z1)` and `V(z0 + ε z1)` expanded to second order in ε (theory §4.2).
pub(super) fn expand_energies(
    a: &mut Arena,
    motion: RigidMotion,
    form: &Form,
    t: Id,
    v: Id,
) -> Energies {
    let eps = a.symbol("eps");
    let e = a.sym(eps);
    let (s, z, f) = (&form.syms, &form.zero.syms, &form.first.syms);
    let mut map = BTreeMap::new();
    // In space the first-order coordinates have one fewer rigid entry (π1 for the quaternion);
    // the energies do not depend on the attitude, which stays at its zero-order value.
    let (nyr, nxr) = (motion.ny(), motion.nx());
    let shift = nyr - motion.first_names().map_or(nyr, <[_]>::len);
    for (gi, (all, zs, fs)) in [(&s.y, &z.y, &f.y), (&s.x, &z.x, &f.x)]
        .into_iter()
        .enumerate()
    {
        let nr = if gi == 0 { nyr } else { nxr };
        for (k, &sym) in all.iter().enumerate() {
            if motion == RigidMotion::Spatial && gi == 0 && (3..7).contains(&k) {
                let to = a.sym(zs[k]);
                map.insert(sym, to);
                continue;
            }
            let k1 = if gi == 0 && k >= nr { k - shift } else { k };
            let one = a.sym(fs[k1]);
            let pert = a.mul2(e, one);
            let to = if k < nr {
                let zero = a.sym(zs[k]);
                a.add2(zero, pert)
            } else {
                pert
            };
            map.insert(sym, to);
        }
    }
    let at0 = BTreeMap::from([(eps, a.zero())]);
    let mut series = |g: Id| -> [Id; 3] {
        let ge = a.subs(g, &map);
        let g0 = a.subs(ge, &at0);
        let d1 = a.diff(ge, eps);
        let g1 = a.subs(d1, &at0);
        let d2 = a.diff(d1, eps);
        let g2 = a.subs(d2, &at0);
        let g2 = a.scaled(0.5, g2);
        [g0, g1, g2]
    };
    let ts = series(t);
    let vs = series(v);
    Energies { t: ts, v: vs }
}

/// Linear momentum (inertial components) and angular momentum about the inertial origin of
/// the body in the quasi form's state, for the point symbols `pts`.
pub(super) fn momentum(
    a: &mut Arena,
    c: &mut Consts,
    pts: &PointSyms,
    quasi: &Quasi,
) -> Result<[Id; 3], String> {
    let [vpx, vpy] = quasi.vp;
    let (s_th, c_th) = quasi.sin_cos;
    let (rx_, ry_, w) = (quasi.y[0], quasi.y[1], quasi.w);
    // P_I = C ∫ v_P dm, H_O = (R × P_I)_z + ∫ (s × v_P)_z dm.
    let pbx = integrate(a, c, pts, vpx)?;
    let pby = integrate(a, c, pts, vpy)?;
    let cpx = a.mul2(c_th, pbx);
    let spy = a.mul2(s_th, pby);
    let pix = a.sub(cpx, spy);
    let spx = a.mul2(s_th, pbx);
    let cpy = a.mul2(c_th, pby);
    let piy = a.add2(spx, cpy);
    // With the foreshortening, s = (X + u, w) and H is ∂T/∂ω of the kinetic energy kept to
    // second order in the deformation, so s × v is kept to that order too.
    let s_cross_v = {
        let t1 = a.mul2(quasi.sx, vpy);
        let t2 = a.mul2(w, vpx);
        let d = a.sub(t1, t2);
        let d = match &quasi.second_order_in {
            Some(vars) => truncate_degree(a, d, vars, 2)?,
            None => d,
        };
        integrate(a, c, pts, d)?
    };
    let r_cross_p = {
        let t1 = a.mul2(rx_, piy);
        let t2 = a.mul2(ry_, pix);
        a.sub(t1, t2)
    };
    let h = a.add2(r_cross_p, s_cross_v);
    Ok([pix, piy, h])
}
