//! The split of one form of the equations into full, zero-order and first-order parts: the
//! mass matrix and forcing read off by differentiation, the zero-order motion (`q0 = p0 = 0`)
//! and the first order as the directional derivative at it (theory §4.7, rule 1).

use super::rigid::RigidMotion;
use super::{FirstOrder, Form, StateSyms, ZeroOrder};
use crate::expr::{Arena, Id, Sym};
use std::collections::BTreeMap;

/// Jacobian `∂rows/∂vars`, row-major.
fn jacobian(a: &mut Arena, rows: &[Id], vars: &[Sym]) -> Vec<Id> {
    let mut out = Vec::with_capacity(rows.len() * vars.len());
    for &r in rows {
        for &v in vars {
            out.push(a.diff(r, v));
        }
    }
    out
}

/// The zero- and first-order symbols of a form: rigid ones suffixed `0`, all suffixed `1`
/// (`theta` → `theta0`, `q_2` → `q1_2`); in space the first-order rigid coordinates are `R1` and
/// the small rotation `π1` instead (theory §4.6).
fn order_syms(a: &mut Arena, motion: RigidMotion, s: &StateSyms) -> (StateSyms, StateSyms) {
    let sfx = |a: &mut Arena, v: &[Sym], order: &str| -> Vec<Sym> {
        v.iter()
            .map(|&x| {
                let base = a.sym_name(x).to_string();
                let name = match base.split_once('_') {
                    Some((stem, idx)) => format!("{stem}{order}_{idx}"),
                    None => format!("{base}{order}"),
                };
                a.symbol(&name)
            })
            .collect()
    };
    let (nyr, nxr) = (motion.ny(), motion.nx());
    let z = StateSyms {
        y: sfx(a, &s.y[..nyr], "0"),
        x: sfx(a, &s.x[..nxr], "0"),
        xd: sfx(a, &s.xd[..nxr], "0"),
    };
    let y1 = match motion.first_names() {
        None => sfx(a, &s.y, "1"),
        Some(rigid) => {
            let mut v = super::rigid::declare(a, rigid);
            v.extend(sfx(a, &s.y[nyr..], "1"));
            v
        }
    };
    let f = StateSyms {
        y: y1,
        x: sfx(a, &s.x, "1"),
        xd: sfx(a, &s.xd, "1"),
    };
    (z, f)
}

/// The expansion point (rigid states at their zero-order values, elastic ones at zero) and
/// the direction of the perturbation of every symbol of `(y, x, ẋ)` (`with_rates`: also `ẋ`).
pub(super) fn expansion(
    a: &mut Arena,
    motion: RigidMotion,
    s: &StateSyms,
    z: &StateSyms,
    f: &StateSyms,
    with_rates: bool,
) -> (BTreeMap<Sym, Id>, Vec<(Sym, Id)>) {
    let (nyr, nxr) = (motion.ny(), motion.nx());
    let mut base = BTreeMap::new();
    let mut dir = Vec::new();
    let groups: Vec<(&Vec<Sym>, &Vec<Sym>, usize)> = if with_rates {
        vec![(&s.y, &z.y, nyr), (&s.x, &z.x, nxr), (&s.xd, &z.xd, nxr)]
    } else {
        vec![(&s.y, &z.y, nyr), (&s.x, &z.x, nxr)]
    };
    for &(all, zs, nr) in &groups {
        for (k, &v) in all.iter().enumerate() {
            let to = if k < nr { a.sym(zs[k]) } else { a.zero() };
            base.insert(v, to);
        }
    }
    let f_groups: Vec<(&Vec<Sym>, &Vec<Sym>)> = if with_rates {
        vec![(&s.y, &f.y), (&s.x, &f.x), (&s.xd, &f.xd)]
    } else {
        vec![(&s.y, &f.y), (&s.x, &f.x)]
    };
    for (gi, &(all, fs)) in f_groups.iter().enumerate() {
        match motion {
            RigidMotion::Spatial if gi == 0 => {
                // R additively; the quaternion along δe = ½ e0 ⊗ (0, π1); q additively.
                for k in 0..3 {
                    dir.push((all[k], a.sym(fs[k])));
                }
                let e0: Vec<Id> = z.y[3..7].iter().map(|&v| a.sym(v)).collect();
                let pi: [Id; 3] = [3, 4, 5].map(|k| a.sym(fs[k]));
                let de = super::rigid::quaternion_variation(a, &e0, &pi);
                for k in 0..4 {
                    dir.push((all[3 + k], de[k]));
                }
                for k in 7..all.len() {
                    dir.push((all[k], a.sym(fs[k - 1])));
                }
            }
            _ => {
                for (k, &v) in all.iter().enumerate() {
                    dir.push((v, a.sym(fs[k])));
                }
            }
        }
    }
    (base, dir)
}

/// Full, zero-order and first-order equations of one form from its residual rows.
pub(super) fn build_form(
    a: &mut Arena,
    motion: RigidMotion,
    s: StateSyms,
    rows: Vec<Id>,
    kin: Vec<Id>,
    t: Id,
) -> Form {
    let zero_acc: BTreeMap<Sym, Id> = s.xd.iter().map(|&v| (v, a.zero())).collect();
    let mass = jacobian(a, &rows, &s.xd);
    // Negations are distributed (expand) so the emitted forcing reads as loads minus terms.
    let forcing: Vec<Id> = rows
        .iter()
        .map(|&r| {
            let r0 = a.subs(r, &zero_acc);
            let n = a.neg(r0);
            a.expand(n)
        })
        .collect();
    let (nyr, nxr) = (motion.ny(), motion.nx());
    let (z, f) = order_syms(a, motion, &s);
    let (base, dir) = expansion(a, motion, &s, &z, &f, true);

    // Zero order: rigid rows at q = p = 0; the elastic rows' residual is −d.
    let rows0: Vec<Id> = a.subs_all(&rows, &base);
    let zero_rigid = &rows0[..nxr];
    let zmass = jacobian(a, zero_rigid, &z.xd);
    let zacc: BTreeMap<Sym, Id> = z.xd.iter().map(|&v| (v, a.zero())).collect();
    let zforcing: Vec<Id> = zero_rigid
        .iter()
        .map(|&r| {
            let r0 = a.subs(r, &zacc);
            let n = a.neg(r0);
            a.expand(n)
        })
        .collect();
    let elastic_load: Vec<Id> = rows0[nxr..]
        .iter()
        .map(|&r| {
            let n = a.neg(r);
            a.expand(n)
        })
        .collect();
    let zkin: Vec<Id> = a.subs_all(&kin[..nyr], &base);

    // First order: D E(z0)[z1] (theory §4.7, rule 1).
    let residual: Vec<Id> = rows
        .iter()
        .map(|&r| a.linearize(r, &base, &dir).1)
        .collect();
    let fmass = jacobian(a, &residual, &f.xd);
    let fdamp = jacobian(a, &residual, &f.x);
    let fstiff = jacobian(a, &residual, &f.y);
    let mut fforce = vec![a.zero(); nxr];
    fforce.extend_from_slice(&elastic_load);
    let fkin: Vec<Id> = match motion {
        RigidMotion::Planar => kin.iter().map(|&k| a.linearize(k, &base, &dir).1).collect(),
        RigidMotion::Spatial => spatial_first_kinematics(a, &z, &f),
    };

    Form {
        syms: s,
        residual: rows,
        mass,
        forcing,
        kinematics: kin,
        kinetic_energy: t,
        zero: ZeroOrder {
            syms: z,
            mass: zmass,
            forcing: zforcing,
            elastic_load,
            kinematics: zkin,
        },
        first: FirstOrder {
            syms: f,
            mass: fmass,
            damping: fdamp,
            stiffness: fstiff,
            forcing: fforce,
            residual,
            kinematics: fkin,
            accel: None,
        },
    }
}

/// The first-order part `D e(z0)[z1]` of an expression `e(y, x)` of a form's full state, at the
/// zero-order motion (rigid states at their zero-order values, elastic ones at zero).
pub(super) fn first_order_part(a: &mut Arena, motion: RigidMotion, form: &Form, e: Id) -> Id {
    let (s, z, f) = (&form.syms, &form.zero.syms, &form.first.syms);
    let (base, dir) = expansion(a, motion, s, z, f, false);
    let (_, e1) = a.linearize(e, &base, &dir);
    let ex = a.expand(e1);
    a.factor(ex)
}

/// `ẏ1 = (C0 (V1 + π1 × V0), ω1 − ω0 × π1, p1)` (theory §4.6).
fn spatial_first_kinematics(a: &mut Arena, z: &StateSyms, f: &StateSyms) -> Vec<Id> {
    let e0: Vec<Id> = z.y[3..7].iter().map(|&v| a.sym(v)).collect();
    let c0 = super::rigid::quaternion_matrix(a, &e0);
    let x0: Vec<Id> = z.x.iter().map(|&v| a.sym(v)).collect();
    let (v0, w0) = RigidMotion::Spatial.velocities(a, &x0);
    let y1: Vec<Id> = f.y.iter().map(|&v| a.sym(v)).collect();
    let x1: Vec<Id> = f.x.iter().map(|&v| a.sym(v)).collect();
    let (v1, w1) = RigidMotion::Spatial.velocities(a, &x1[..6]);
    let pi1 = [y1[3], y1[4], y1[5]];
    let mut out = super::rigid::spatial_first_kinematics(a, &c0, &v0, &w0, &pi1, &v1, &w1).to_vec();
    out.extend_from_slice(&x1[6..]);
    out
}
