//! The correct planar equations, written by hand from theory §5.
//!
//! Inertial coordinates `(Rx, Ry, θ, q)`; every equation is returned as the terms of
//! `LHS − RHS` (key scheme: [`super`]). `s0`, `c0` are sin θ0, cos θ0.

use super::{Ctx, FirstOrder, PlanarBeamData, PlanarLoads, Term, ZeroOrder};

fn ctx0<'a>(data: &'a PlanarBeamData, z: &'a ZeroOrder, l: &'a PlanarLoads) -> Ctx<'a> {
    Ctx {
        data,
        z,
        f: None,
        l,
        row: None,
    }
}

fn ctx1<'a>(
    data: &'a PlanarBeamData,
    z: &'a ZeroOrder,
    f: &'a FirstOrder,
    l: &'a PlanarLoads,
) -> Ctx<'a> {
    Ctx {
        data,
        z,
        f: Some(f),
        l,
        row: None,
    }
}

/// (S4) first row: `m R̈x0 − S_o s0 θ̈0 − S_o c0 θ̇0² = F_x0`.
pub fn eq17(data: &PlanarBeamData, z: &ZeroOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx0(data, z, l);
    vec![
        c.term(1.0, &["m", "ddRx0"]),
        c.term(-1.0, &["S_o", "s0", "ddtheta0"]),
        c.term(-1.0, &["S_o", "c0", "dtheta0", "dtheta0"]),
        c.term(-1.0, &["F_x0"]),
    ]
}

/// (S4) second row: `m R̈y0 + S_o c0 θ̈0 − S_o s0 θ̇0² = F_y0`.
pub fn eq18(data: &PlanarBeamData, z: &ZeroOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx0(data, z, l);
    vec![
        c.term(1.0, &["m", "ddRy0"]),
        c.term(1.0, &["S_o", "c0", "ddtheta0"]),
        c.term(-1.0, &["S_o", "s0", "dtheta0", "dtheta0"]),
        c.term(-1.0, &["F_y0"]),
    ]
}

/// (S4) third row: `−S_o s0 R̈x0 + S_o c0 R̈y0 + I_o θ̈0 = M_o0`.
pub fn eq19(data: &PlanarBeamData, z: &ZeroOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx0(data, z, l);
    vec![
        c.term(-1.0, &["S_o", "s0", "ddRx0"]),
        c.term(1.0, &["S_o", "c0", "ddRy0"]),
        c.term(1.0, &["I_o", "ddtheta0"]),
        c.term(-1.0, &["M_o0"]),
    ]
}

/// (S5):
/// ```text
/// m R̈x1 − S_o s0 θ̈1 − s0 Φ̄q̈ − 2 S_o c0 θ̇0 θ̇1 − 2 c0 θ̇0 Φ̄q̇
/// + S_o(−c0 θ̈0 + s0 θ̇0²) θ1 + (θ̇0² s0 − θ̈0 c0) Φ̄q = F_x1
/// ```
pub fn eq20(data: &PlanarBeamData, z: &ZeroOrder, f: &FirstOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx1(data, z, f, l);
    vec![
        c.term(1.0, &["m", "ddRx1"]),
        c.term(-1.0, &["S_o", "s0", "ddtheta1"]),
        c.term(-1.0, &["s0", "Phi_bar*ddq"]),
        c.term(-2.0, &["S_o", "c0", "dtheta0", "dtheta1"]),
        c.term(-2.0, &["c0", "dtheta0", "Phi_bar*dq"]),
        c.term(-1.0, &["S_o", "c0", "ddtheta0", "theta1"]),
        c.term(1.0, &["S_o", "s0", "dtheta0", "dtheta0", "theta1"]),
        c.term(1.0, &["s0", "dtheta0", "dtheta0", "Phi_bar*q"]),
        c.term(-1.0, &["c0", "ddtheta0", "Phi_bar*q"]),
        c.term(-1.0, &["F_x1"]),
    ]
}

/// (S6):
/// ```text
/// m R̈y1 + S_o c0 θ̈1 − S_o s0 θ̈0 θ1 − 2 S_o s0 θ̇0 θ̇1 − S_o c0 θ̇0² θ1 + c0 Φ̄q̈
/// − 2 θ̇0 s0 Φ̄q̇ − (θ̇0² c0 + θ̈0 s0) Φ̄q = F_y1
/// ```
pub fn eq21(data: &PlanarBeamData, z: &ZeroOrder, f: &FirstOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx1(data, z, f, l);
    vec![
        c.term(1.0, &["m", "ddRy1"]),
        c.term(1.0, &["S_o", "c0", "ddtheta1"]),
        c.term(-1.0, &["S_o", "s0", "ddtheta0", "theta1"]),
        c.term(-2.0, &["S_o", "s0", "dtheta0", "dtheta1"]),
        c.term(-1.0, &["S_o", "c0", "dtheta0", "dtheta0", "theta1"]),
        c.term(1.0, &["c0", "Phi_bar*ddq"]),
        c.term(-2.0, &["s0", "dtheta0", "Phi_bar*dq"]),
        c.term(-1.0, &["c0", "dtheta0", "dtheta0", "Phi_bar*q"]),
        c.term(-1.0, &["s0", "ddtheta0", "Phi_bar*q"]),
        c.term(-1.0, &["F_y1"]),
    ]
}

/// (S7):
/// ```text
/// −S_o s0 R̈x1 + S_o c0 R̈y1 + I_o θ̈1 + Φ̃q̈ + [M̄_o0 − S_o(c0 R̈x0 + s0 R̈y0)] θ1
/// + [M̃_o0 − (c0 R̈x0 + s0 R̈y0) Φ̄] q = M_o1
/// ```
pub fn eq22(data: &PlanarBeamData, z: &ZeroOrder, f: &FirstOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx1(data, z, f, l);
    vec![
        c.term(-1.0, &["S_o", "s0", "ddRx1"]),
        c.term(1.0, &["S_o", "c0", "ddRy1"]),
        c.term(1.0, &["I_o", "ddtheta1"]),
        c.term(1.0, &["Phi_tilde*ddq"]),
        c.term(1.0, &["Mbar_o0", "theta1"]),
        c.term(-1.0, &["S_o", "c0", "ddRx0", "theta1"]),
        c.term(-1.0, &["S_o", "s0", "ddRy0", "theta1"]),
        c.term(1.0, &["Mtilde_o0*q"]),
        c.term(-1.0, &["c0", "ddRx0", "Phi_bar*q"]),
        c.term(-1.0, &["s0", "ddRy0", "Phi_bar*q"]),
        c.term(-1.0, &["M_o1"]),
    ]
}

/// (S8), one row per mode `i`:
/// ```text
/// −Φ̄ᵀs0 R̈x1 + Φ̄ᵀc0 R̈y1 + Φ̃ᵀθ̈1 + Mq̈
/// + (Q̄ − Φ̄ᵀc0 R̈x0 − Φ̄ᵀs0 R̈y0) θ1 + (K − θ̇0²M) q
/// = Q0 + Q1 − Φ̃ᵀθ̈0 + Φ̄ᵀs0 R̈x0 − Φ̄ᵀc0 R̈y0
/// ```
/// The right side is `Q1 + d_q`; all terms are moved left.
pub fn eq23(
    data: &PlanarBeamData,
    z: &ZeroOrder,
    f: &FirstOrder,
    l: &PlanarLoads,
) -> Vec<Vec<Term>> {
    (0..data.n())
        .map(|i| {
            let c = Ctx {
                row: Some(i),
                ..ctx1(data, z, f, l)
            };
            vec![
                c.term(-1.0, &["s0", "ddRx1", "Phi_bar^T"]),
                c.term(1.0, &["c0", "ddRy1", "Phi_bar^T"]),
                c.term(1.0, &["ddtheta1", "Phi_tilde^T"]),
                c.term(1.0, &["M*ddq"]),
                c.term(1.0, &["theta1", "Qbar"]),
                c.term(-1.0, &["c0", "ddRx0", "theta1", "Phi_bar^T"]),
                c.term(-1.0, &["s0", "ddRy0", "theta1", "Phi_bar^T"]),
                c.term(1.0, &["K*q"]),
                c.term(-1.0, &["dtheta0", "dtheta0", "M*q"]),
                c.term(-1.0, &["Q0"]),
                c.term(-1.0, &["Q1"]),
                c.term(1.0, &["ddtheta0", "Phi_tilde^T"]),
                c.term(-1.0, &["s0", "ddRx0", "Phi_bar^T"]),
                c.term(1.0, &["c0", "ddRy0", "Phi_bar^T"]),
            ]
        })
        .collect()
}

/// Zero-order elastic inertia load (5.3): `f_in = Φ̄ᵀ(−s0 R̈x0 + c0 R̈y0) + Φ̃ᵀ θ̈0`.
pub fn zero_elastic_residual(data: &PlanarBeamData, z: &ZeroOrder) -> Vec<f64> {
    let (s, c) = z.theta.sin_cos();
    let a_y = -s * z.ddrx + c * z.ddry;
    (0..data.n())
        .map(|i| data.phi_bar[i] * a_y + data.phi_tilde[i] * z.ddtheta)
        .collect()
}

/// (5.3): `d_q = Q0 − f_in`, the part of the zero-order elastic equation the rigid motion
/// leaves unbalanced; it forces the first-order elastic equation.
pub fn d_q(data: &PlanarBeamData, z: &ZeroOrder, l: &PlanarLoads) -> Vec<f64> {
    zero_elastic_residual(data, z)
        .iter()
        .zip(&l.q0)
        .map(|(f, q0)| q0 - f)
        .collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn mat_vec(a: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    a.iter().map(|r| dot(r, x)).collect()
}

/// Exact nonlinear planar equations (S3a)–(S3d) as the residual `LHS − RHS`.
///
/// `g = [Rx, Ry, θ, q…]` with `gd`, `gdd` its first and second time derivatives;
/// `loads = (F_x, F_y, M_o, Q)`: inertial force components, moment about `o`, modal load.
/// Returns `[r_x, r_y, r_θ, r_q…]` (length `3 + n`).
pub fn full_residual(
    data: &PlanarBeamData,
    g: &[f64],
    gd: &[f64],
    gdd: &[f64],
    loads: (f64, f64, f64, &[f64]),
) -> Vec<f64> {
    let n = data.n();
    let (s, c) = g[2].sin_cos();
    let (th_d, th_dd) = (gd[2], gdd[2]);
    let (rx_dd, ry_dd) = (gdd[0], gdd[1]);
    let (q, qd, qdd) = (&g[3..3 + n], &gd[3..3 + n], &gdd[3..3 + n]);
    let (fx, fy, mo, qf) = loads;
    let (pq, pqd, pqdd) = (
        dot(&data.phi_bar, q),
        dot(&data.phi_bar, qd),
        dot(&data.phi_bar, qdd),
    );
    let mq = mat_vec(&data.m_qq, q);
    let mqdd = mat_vec(&data.m_qq, qdd);
    let kq = mat_vec(&data.k, q);
    // Body-frame acceleration of o: a = Cᵀ R̈.
    let a_x = c * rx_dd + s * ry_dd;
    let a_y = -s * rx_dd + c * ry_dd;
    let mut r = Vec::with_capacity(3 + n);
    r.push(
        data.m * rx_dd
            - data.s_o * s * th_dd
            - data.s_o * c * th_d * th_d
            - (c * th_dd - s * th_d * th_d) * pq
            - 2.0 * c * th_d * pqd
            - s * pqdd
            - fx,
    );
    r.push(
        data.m * ry_dd + data.s_o * c * th_dd
            - data.s_o * s * th_d * th_d
            - (s * th_dd + c * th_d * th_d) * pq
            - 2.0 * s * th_d * pqd
            + c * pqdd
            - fy,
    );
    r.push(
        data.s_o * a_y - a_x * pq
            + (data.i_o + dot(q, &mq)) * th_dd
            + 2.0 * th_d * dot(&mq, qd)
            + dot(&data.phi_tilde, qdd)
            - mo,
    );
    for i in 0..n {
        r.push(
            mqdd[i] + kq[i] - th_d * th_d * mq[i]
                + data.phi_bar[i] * a_y
                + data.phi_tilde[i] * th_dd
                - qf[i],
        );
    }
    r
}

/// Body-frame form (S2) as the residual `LHS − RHS`.
///
/// `v = [V_x, V_y, ω, p…]` (body components of the velocity of `o`, angular velocity,
/// elastic velocities `p = q̇`), `vd` its time derivative, `q` the elastic coordinates,
/// `loads_body = (F^b_x, F^b_y, M_o, Q)` in body components. Returns `3 + n` rows.
pub fn full_residual_body(
    data: &PlanarBeamData,
    v: &[f64],
    vd: &[f64],
    q: &[f64],
    loads_body: (f64, f64, f64, &[f64]),
) -> Vec<f64> {
    let n = data.n();
    let (w, wd) = (v[2], vd[2]);
    let (p, pd) = (&v[3..3 + n], &vd[3..3 + n]);
    let a_x = vd[0] - w * v[1];
    let a_y = vd[1] + w * v[0];
    let (fx, fy, mo, qf) = loads_body;
    let pq = dot(&data.phi_bar, q);
    let mq = mat_vec(&data.m_qq, q);
    let mpd = mat_vec(&data.m_qq, pd);
    let kq = mat_vec(&data.k, q);
    let mut r = Vec::with_capacity(3 + n);
    r.push(data.m * a_x - data.s_o * w * w - wd * pq - 2.0 * w * dot(&data.phi_bar, p) - fx);
    r.push(data.m * a_y + data.s_o * wd - w * w * pq + dot(&data.phi_bar, pd) - fy);
    r.push(
        data.s_o * a_y - a_x * pq
            + (data.i_o + dot(q, &mq)) * wd
            + 2.0 * w * dot(&mq, p)
            + dot(&data.phi_tilde, pd)
            - mo,
    );
    for i in 0..n {
        r.push(
            mpd[i] + kq[i] - w * w * mq[i] + data.phi_bar[i] * a_y + data.phi_tilde[i] * wd - qf[i],
        );
    }
    r
}
