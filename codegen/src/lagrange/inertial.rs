//! Ordinary Lagrange equations in the inertial coordinates `(Rx, Ry, θ, q)` (theory (S3): the
//! inertial position of a material point, its velocity by time differentiation, the kinetic
//! energy, the generalised forces of the loads by virtual work, and the Lagrange rows.

use super::consts::{
    Consts, PointSyms, couple_modal_load, foreshortening, integrate, station_fore, station_modes,
    truncate_degree,
};
use super::quasi::Quasi;
use super::{StateSyms, add_into, dot, ids, names, syms};
use crate::body::{BodyIntegrals, LoadPointKind};
use crate::expr::{Arena, Id, Sym};
use crate::spec::ForceDir;

/// The inertial-coordinate equations.
pub(super) struct Inertial {
    /// Positions (those of the quasi form), generalised rates and their rates.
    pub(super) syms: StateSyms,
    /// Residual rows, one per generalised coordinate.
    pub(super) rows: Vec<Id>,
    /// `ẏ` (the generalised rates themselves).
    pub(super) kin: Vec<Id>,
    /// Kinetic energy.
    pub(super) t: Id,
}

/// The inertial-coordinate equations of `body`, sharing the positions, the strain energy and
/// `sin θ`, `cos θ` of the quasi form.
pub(super) fn inertial_form(
    a: &mut Arena,
    c: &mut Consts,
    pts: &PointSyms,
    body: &BodyIntegrals,
    load_syms: &[Sym],
    quasi: &Quasi,
) -> Result<Inertial, String> {
    let n = body.n_modes;
    let (qy, y, w, potential) = (&quasi.syms.y, &quasi.y, quasi.w, quasi.potential);
    let (s_th, c_th) = quasi.sin_cos;
    let q = &y[3..];
    let gy = qy.clone();
    let gx = syms(a, &names(&["drx", "dry", "dtheta"], "dq", n));
    let gxd = syms(a, &names(&["ddrx", "ddry", "ddtheta"], "ddq", n));
    let gdot = ids(a, &gx);
    let ry_ = y[1];
    let rx_ = y[0];
    // R_P = R + C (X, w): inertial components (X + u with the foreshortening u).
    let xp = quasi.sx;
    let cx = a.mul2(c_th, xp);
    let sw = a.mul2(s_th, w);
    let sx = a.mul2(s_th, xp);
    let cw = a.mul2(c_th, w);
    let rpx = a.add(&[rx_, cx]);
    let rpx = a.sub(rpx, sw);
    let rpy = a.add(&[ry_, sx, cw]);
    let pos_rates: Vec<(Sym, Id)> = gy.iter().zip(&gdot).map(|(&s, &d)| (s, d)).collect();
    let vpx_i = a.time_derivative(rpx, &pos_rates);
    let vpy_i = a.time_derivative(rpy, &pos_rates);
    let t_inertial = {
        let a2 = a.pow(vpx_i, 2);
        let b2 = a.pow(vpy_i, 2);
        let s = a.add2(a2, b2);
        let half = a.scaled(0.5, s);
        let half = a.reduce_sin_squares(half);
        let half = match &quasi.second_order_in {
            Some(_) => {
                let mut vars = gy[3..].to_vec();
                vars.extend_from_slice(&gx[3..]);
                truncate_degree(a, half, &vars, 2)?
            }
            None => half,
        };
        integrate(a, c, pts, half)?
    };
    // Generalised forces: Q_k = f_I · ∂R_P/∂g_k (virtual work).
    let mut gen_in = vec![a.zero(); 3 + n];
    for (k, lp) in body.loads.iter().enumerate() {
        let u = a.sym(load_syms[k]);
        match &lp.kind {
            LoadPointKind::Torque { at, .. } => {
                gen_in[2] = a.add2(gen_in[2], u);
                let modal = couple_modal_load(a, c, &lp.name, at.as_ref(), u);
                add_into(a, &mut gen_in[3..], &modal);
            }
            LoadPointKind::Force {
                dir, x: xs, phi, ..
            } => {
                let phi_p = station_modes(a, c, &lp.name, phi);
                let xs_c = a.num(*xs);
                let g_pt = station_fore(a, c, &lp.name, k);
                let xs_c = match foreshortening(a, &g_pt, q) {
                    Some(u) => a.add2(xs_c, u),
                    None => xs_c,
                };
                let wpt = dot(a, &phi_p, q);
                let cxp = a.mul2(c_th, xs_c);
                let swp = a.mul2(s_th, wpt);
                let sxp = a.mul2(s_th, xs_c);
                let cwp = a.mul2(c_th, wpt);
                let px_ = a.add(&[rx_, cxp]);
                let px_ = a.sub(px_, swp);
                let py_ = a.add(&[ry_, sxp, cwp]);
                let (fx, fy) = match dir {
                    ForceDir::InertialX => (u, a.zero()),
                    ForceDir::InertialY => (a.zero(), u),
                    // C e_x = (c, s), C e_y = (−s, c).
                    ForceDir::BodyX => (a.mul2(c_th, u), a.mul2(s_th, u)),
                    ForceDir::BodyY => {
                        let ms = a.neg(s_th);
                        (a.mul2(ms, u), a.mul2(c_th, u))
                    }
                    ForceDir::BodyZ | ForceDir::InertialZ => {
                        return Err(format!("load `{}`: out of the plane", lp.name));
                    }
                };
                for (kk, &g) in gy.iter().enumerate() {
                    let dx = a.diff(px_, g);
                    let dy = a.diff(py_, g);
                    let t1 = a.mul2(fx, dx);
                    let t2 = a.mul2(fy, dy);
                    let s = a.add2(t1, t2);
                    let s = a.reduce_sin_squares(s);
                    gen_in[kk] = a.add2(gen_in[kk], s);
                }
            }
        }
    }
    let in_rates: Vec<(Sym, Id)> = {
        let mut r = pos_rates.clone();
        for (k, &s) in gx.iter().enumerate() {
            let dd = a.sym(gxd[k]);
            r.push((s, dd));
        }
        r
    };
    let mut in_rows = Vec::with_capacity(3 + n);
    for k in 0..3 + n {
        let pk = a.diff(t_inertial, gx[k]);
        let dpk = a.time_derivative(pk, &in_rates);
        let dtk = a.diff(t_inertial, gy[k]);
        let dvk = a.diff(potential, gy[k]);
        let r = a.add2(dpk, dvk);
        let r = a.sub(r, dtk);
        let r = a.sub(r, gen_in[k]);
        in_rows.push(a.reduce_sin_squares(r));
    }
    let in_kin = gdot.clone();

    Ok(Inertial {
        syms: StateSyms {
            y: gy,
            x: gx,
            xd: gxd,
        },
        rows: in_rows,
        kin: in_kin,
        t: t_inertial,
    })
}
