//! Lagrange's equations in quasi-coordinates (theory (L1)–(L3) in the plane): the velocity of a
//! material point in body components (K4), the kinetic and strain energies, the generalised
//! forces of the loads by virtual power, the hybrid Lagrange rows in `(Vx, Vy, ω, p)` and the
//! kinematics `ẏ(y, x)`.

use super::consts::{
    Consts, PointSyms, couple_modal_load, foreshortening, integrate, station_fore, station_modes,
    truncate_degree,
};
use super::hamel::hamel_rows;
use super::rigid::RigidMotion;
use super::{StateSyms, add_into, dot, ids, names, syms};
use crate::body::{BodyIntegrals, LoadPointKind};
use crate::expr::{Arena, Id, Sym};
use crate::spec::{Axis, ForceDir};

/// The quasi-coordinate equations, with what the inertial form and the momenta reuse.
pub(super) struct Quasi {
    /// Positions `(Rx, Ry, θ, q)`, quasi-velocities `(Vx, Vy, ω, p)` and their rates.
    pub(super) syms: StateSyms,
    /// The positions as expressions.
    pub(super) y: Vec<Id>,
    /// Residual rows, one per quasi-velocity.
    pub(super) rows: Vec<Id>,
    /// `ẏ` in terms of `(y, x)`.
    pub(super) kin: Vec<Id>,
    /// Kinetic energy.
    pub(super) t: Id,
    /// Strain energy `½ qᵀ K q`.
    pub(super) potential: Id,
    /// The material point's elastic deflection `w = Σ φ_i q_i`.
    pub(super) w: Id,
    /// The material point's velocity, body components.
    pub(super) vp: [Id; 2],
    /// The material point's body x coordinate: `X`, or `X + u` with the foreshortening `u`.
    pub(super) sx: Id,
    /// With geometric stiffening, the elastic symbols (`q`, `p`) in which integrands are kept
    /// to second order; `None` without it (nothing is truncated).
    pub(super) second_order_in: Option<Vec<Sym>>,
    /// `sin θ`, `cos θ`.
    pub(super) sin_cos: (Id, Id),
}

/// The quasi-coordinate equations of `body`, for the point symbols `pts` (station `xp`, mode
/// values `phis`) and one magnitude symbol per load.
pub(super) fn quasi_form(
    a: &mut Arena,
    c: &mut Consts,
    pts: &PointSyms,
    body: &BodyIntegrals,
    load_syms: &[Sym],
    xp: Id,
    phis: &[Id],
) -> Result<Quasi, String> {
    let n = body.n_modes;
    let qy = syms(a, &names(&["rx", "ry", "theta"], "q", n));
    let qx = syms(a, &names(&["vx", "vy", "omega"], "p", n));
    let qxd = syms(a, &names(&["dvx", "dvy", "domega"], "dp", n));
    let y = ids(a, &qy);
    let x = ids(a, &qx);
    let (theta, q) = (y[2], &y[3..]);
    let (vx, vy, omega, p) = (x[0], x[1], x[2], &x[3..]);
    let w = dot(a, phis, q);
    let wp = dot(a, phis, p);
    let q_rates: Vec<(Sym, Id)> = (0..n).map(|i| (qy[3 + i], p[i])).collect();
    let second_order_in = body.foreshortening.as_ref().map(|_| {
        let mut v = qy[3..].to_vec();
        v.extend_from_slice(&qx[3..]);
        v
    });
    // With geometric stiffening the point also moves back along the line by the
    // foreshortening u (theory §6.1): s = (X + u, w), and ṡ gains u̇ along x.
    let gs = ids(a, &pts.g);
    let u_axial = foreshortening(a, &gs, q);
    let sx = match u_axial {
        Some(u) => a.add2(xp, u),
        None => xp,
    };
    // v_P = V + ω × s + ṡ with s = (X, w), ṡ = Φ p: body components (theory (K4).
    let ow = a.mul2(omega, w);
    let vpx = a.sub(vx, ow);
    let vpx = match u_axial {
        Some(u) => {
            let ud = a.time_derivative(u, &q_rates);
            a.add2(vpx, ud)
        }
        None => vpx,
    };
    let ox = a.mul2(omega, sx);
    let vpy = a.add(&[vy, ox, wp]);
    let t_quasi = {
        let sx = a.pow(vpx, 2);
        let sy = a.pow(vpy, 2);
        let s = a.add2(sx, sy);
        let half = a.scaled(0.5, s);
        let half = match &second_order_in {
            Some(vars) => truncate_degree(a, half, vars, 2)?,
            None => half,
        };
        integrate(a, c, pts, half)?
    };
    // Strain energy ½ qᵀ K q (K from the declared strain energy, by quadrature).
    let potential = {
        let mut terms = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (lo, hi) = (i.min(j), i.max(j));
                let kij = c.get(a, "K", &[lo, hi], body.k[i][j]);
                let t = a.mul(&[kij, q[i], q[j]]);
                terms.push(t);
            }
        }
        let s = a.add(&terms);
        a.scaled(0.5, s)
    };
    let (s_th, c_th) = (a.sin(theta), a.cos(theta));

    // Generalised forces for the quasi-velocities: f_b · ∂v_P/∂x_k (virtual power).
    let mut gen_quasi = vec![a.zero(); 3 + n];
    for (k, lp) in body.loads.iter().enumerate() {
        let u = a.sym(load_syms[k]);
        match &lp.kind {
            LoadPointKind::Torque { axis, at } => {
                if *axis != Axis::Z {
                    return Err(format!(
                        "load `{}`: planar bodies take torques about z only",
                        lp.name
                    ));
                }
                // Virtual power τ (ω + Σ φ_i'(x_P) p_i): the frame's rotation plus, for a
                // couple applied at a station, the element's slope rotation (theory §3.2).
                gen_quasi[2] = a.add2(gen_quasi[2], u);
                let modal = couple_modal_load(a, c, &lp.name, at.as_ref(), u);
                add_into(a, &mut gen_quasi[3..], &modal);
            }
            LoadPointKind::Force {
                dir, x: xs, phi, ..
            } => {
                let phi_p = station_modes(a, c, &lp.name, phi);
                let xs_c = a.num(*xs);
                let wp_pt = dot(a, &phi_p, q);
                let pp_pt = dot(a, &phi_p, p);
                let owp = a.mul2(omega, wp_pt);
                let vx_pt = a.sub(vx, owp);
                // The foreshortening moves the load's point too (its work on u is K_G^ext).
                let g_pt = station_fore(a, c, &lp.name, k);
                let (vx_pt, xs_c) = match foreshortening(a, &g_pt, q) {
                    Some(u) => {
                        let ud = a.time_derivative(u, &q_rates);
                        (a.add2(vx_pt, ud), a.add2(xs_c, u))
                    }
                    None => (vx_pt, xs_c),
                };
                let oxp = a.mul2(omega, xs_c);
                let vy_pt = a.add(&[vy, oxp, pp_pt]);
                let (fbx, fby) = match dir {
                    ForceDir::BodyX => (u, a.zero()),
                    ForceDir::BodyY => (a.zero(), u),
                    // Cᵀ e_X = (c, −s), Cᵀ e_Y = (s, c).
                    ForceDir::InertialX => {
                        let ms = a.neg(s_th);
                        (a.mul2(c_th, u), a.mul2(ms, u))
                    }
                    ForceDir::InertialY => (a.mul2(s_th, u), a.mul2(c_th, u)),
                    ForceDir::BodyZ | ForceDir::InertialZ => {
                        return Err(format!("load `{}`: out of the plane", lp.name));
                    }
                };
                let power = {
                    let t1 = a.mul2(fbx, vx_pt);
                    let t2 = a.mul2(fby, vy_pt);
                    a.add2(t1, t2)
                };
                for (kk, &xs_k) in qx.iter().enumerate() {
                    let g = a.diff(power, xs_k);
                    gen_quasi[kk] = a.add2(gen_quasi[kk], g);
                }
            }
        }
    }

    // Hybrid Lagrange equations (theory (L1)–(L3)), in vector form.
    let syms_all = StateSyms {
        y: qy.clone(),
        x: qx.clone(),
        xd: qxd.clone(),
    };
    let quasi_rows = hamel_rows(
        a,
        RigidMotion::Planar,
        &syms_all,
        n,
        t_quasi,
        potential,
        &gen_quasi,
    );
    let quasi_kin = {
        let cv = a.mul2(c_th, vx);
        let sv = a.mul2(s_th, vy);
        let rxd = a.sub(cv, sv);
        let sv2 = a.mul2(s_th, vx);
        let cv2 = a.mul2(c_th, vy);
        let ryd = a.add2(sv2, cv2);
        let mut k = vec![rxd, ryd, omega];
        k.extend_from_slice(p);
        k
    };

    Ok(Quasi {
        syms: StateSyms {
            y: qy,
            x: qx,
            xd: qxd,
        },
        y,
        rows: quasi_rows,
        kin: quasi_kin,
        t: t_quasi,
        potential,
        w,
        vp: [vpx, vpy],
        sx,
        second_order_in,
        sin_cos: (s_th, c_th),
    })
}
