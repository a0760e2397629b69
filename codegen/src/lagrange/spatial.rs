//! The kinematics of a material point of a spatial body and what follows from it: the kinetic
//! energy `½∫|v_P|² dm + ½∫(ω·D + ψ̇)² dJ_p` (theory §2.3, 2.5), the strain energy, the
//! generalised forces of the loads by virtual power, and the momenta. The equations are then
//! Hamel's rows of [`super::hamel`], the same as for the plane.

use super::consts::Consts;
use super::rigid::{RigidMotion, declare, quaternion_matrix, quaternion_rates};
use super::vector::{V3, add, cross, dot, mat_t_vec, mat_vec};
use super::{StateSyms, ids};
use crate::body::{SpatialIntegrals, SpatialLoadKind};
use crate::expr::{Arena, Id, Sym};

/// The point symbols of the integrands: undeformed position `s0 = (X, Y, Z)` and mode values
/// `φ_k` (translational; the direction of each is a number of the body); for the rotary
/// integrand the section's axis `D` and torsion values `ψ_k`.
pub(super) struct SpatialPointSyms {
    pub(super) s: [Sym; 3],
    pub(super) phi: Vec<Sym>,
    pub(super) d: [Sym; 3],
    pub(super) psi: Vec<Sym>,
}

impl SpatialPointSyms {
    pub(super) fn new(a: &mut Arena, n: usize) -> Self {
        SpatialPointSyms {
            s: [a.symbol("X"), a.symbol("Y"), a.symbol("Z")],
            phi: (0..n).map(|k| a.symbol(&format!("phi_{k}"))).collect(),
            d: [a.symbol("DX"), a.symbol("DY"), a.symbol("DZ")],
            psi: (0..n).map(|k| a.symbol(&format!("psi_{k}"))).collect(),
        }
    }
}

/// Monomial exponents `[X, Y, Z]` and the repeated mode indices of one term.
fn split_exps(exps: &[i32]) -> Result<([u32; 3], Vec<usize>), String> {
    if exps.iter().any(|&e| e < 0) {
        return Err("negative power of a point coordinate in an integrand".into());
    }
    let e = [exps[0] as u32, exps[1] as u32, exps[2] as u32];
    let mut modes = Vec::new();
    for (k, &p) in exps[3..].iter().enumerate() {
        for _ in 0..p {
            modes.push(k);
        }
    }
    Ok((e, modes))
}

/// `∫ f dm` for `f` polynomial in `(X, Y, Z, φ)`.
pub(super) fn integrate_mass(
    a: &mut Arena,
    c: &mut Consts,
    pts: &SpatialPointSyms,
    f: Id,
) -> Result<Id, String> {
    let mut vars = pts.s.to_vec();
    vars.extend_from_slice(&pts.phi);
    let monos = a.monomials(f, &vars)?;
    let mut terms = Vec::with_capacity(monos.len());
    for (exps, coef) in monos {
        let (e, modes) = split_exps(&exps)?;
        let m = c.moment3(a, e, &modes)?;
        terms.push(a.mul2(m, coef));
    }
    Ok(a.add(&terms))
}

/// `∫ f dJ_p` for `f` polynomial in `(D, ψ)`.
fn integrate_rotary(
    a: &mut Arena,
    c: &mut Consts,
    pts: &SpatialPointSyms,
    f: Id,
) -> Result<Id, String> {
    let mut vars = pts.d.to_vec();
    vars.extend_from_slice(&pts.psi);
    let monos = a.monomials(f, &vars)?;
    let mut terms = Vec::with_capacity(monos.len());
    for (exps, coef) in monos {
        let (e, modes) = split_exps(&exps)?;
        let m = c.rot_moment3(a, e, &modes)?;
        terms.push(a.mul2(m, coef));
    }
    Ok(a.add(&terms))
}

/// `Σ_k dir_k[c] · v_k · w_k` per component: a displacement-like field `Σ dir_k φ_k q_k`.
fn modal_vector(a: &mut Arena, dirs: &[[f64; 3]], phi: &[Id], q: &[Id]) -> V3 {
    [0, 1, 2].map(|c| {
        let mut terms = Vec::new();
        for k in 0..q.len() {
            let d = dirs[k][c];
            if d != 0.0 {
                let t = a.mul2(phi[k], q[k]);
                terms.push(a.scaled(d, t));
            }
        }
        a.add(&terms)
    })
}

/// The spatial quasi-coordinate equations and what the momenta and the perturbation reuse.
pub(super) struct SpatialQuasi {
    pub(super) syms: StateSyms,
    pub(super) rows: Vec<Id>,
    pub(super) kin: Vec<Id>,
    pub(super) t: Id,
    pub(super) potential: Id,
    /// Inertial linear momentum `C P_b` and angular momentum about the inertial origin
    /// `R × C P_b + C H_b`.
    pub(super) momentum: Vec<Id>,
}

pub(super) fn spatial_quasi_form(
    a: &mut Arena,
    c: &mut Consts,
    pts: &SpatialPointSyms,
    body: &SpatialIntegrals,
    load_syms: &[Sym],
) -> Result<SpatialQuasi, String> {
    let n = body.n_modes;
    let motion = RigidMotion::Spatial;
    let (yn, xn, xdn) = motion.names();
    let mut qy = declare(a, yn);
    let mut qx = declare(a, xn);
    let mut qxd = declare(a, xdn);
    for k in 0..n {
        qy.push(a.symbol(&format!("q_{k}")));
        qx.push(a.symbol(&format!("p_{k}")));
        qxd.push(a.symbol(&format!("dp_{k}")));
    }
    let y = ids(a, &qy);
    let x = ids(a, &qx);
    let (r, e, q) = (&y[..3], &y[3..7], &y[7..]);
    let p = &x[6..];
    let (v, w) = motion.velocities(a, &x[..6]);
    let s0: V3 = pts.s.map(|s| a.sym(s));
    let phis = ids(a, &pts.phi);
    let u_el = modal_vector(a, &body.mode_dirs, &phis, q);
    let s = add(a, &s0, &u_el);
    let sdot = modal_vector(a, &body.mode_dirs, &phis, p);
    // v_P = V + ω × s + ṡ (body components, theory (K4).
    let wxs = cross(a, &w, &s);
    let vp: V3 = [0, 1, 2].map(|k| a.add(&[v[k], wxs[k], sdot[k]]));
    let t_trans = {
        let vv = dot(a, &vp, &vp);
        let half = a.scaled(0.5, vv);
        integrate_mass(a, c, pts, half)?
    };
    // Sections turn about their axis D at ω·D + ψ̇ (rotary inertia about the axis only).
    let (t_rot, omega_sec) = if body.rotary.is_empty() {
        (a.zero(), None)
    } else {
        let d: V3 = pts.d.map(|s| a.sym(s));
        let psis = ids(a, &pts.psi);
        let wd = dot(a, &w, &d);
        let mut terms = vec![wd];
        for k in 0..n {
            terms.push(a.mul2(psis[k], p[k]));
        }
        let om = a.add(&terms);
        let sq = a.pow(om, 2);
        let half = a.scaled(0.5, sq);
        (integrate_rotary(a, c, pts, half)?, Some((d, om)))
    };
    let t_quasi = a.add2(t_trans, t_rot);
    let potential = {
        let mut terms = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (lo, hi) = (i.min(j), i.max(j));
                let kij = c.get(a, "K", &[lo, hi], body.k[i][j]);
                terms.push(a.mul(&[kij, q[i], q[j]]));
            }
        }
        let s = a.add(&terms);
        a.scaled(0.5, s)
    };
    let cm = quaternion_matrix(a, e);

    // Generalised forces by virtual power `F · ∂v/∂x_k` (theory §3.2).
    let mut gen_quasi = vec![a.zero(); 6 + n];
    for (li, load) in body.loads.iter().enumerate() {
        let u = a.sym(load_syms[li]);
        let power = match &load.kind {
            SpatialLoadKind::Torque { axis } => {
                let tq: V3 = axis.map(|d| a.scaled(d, u));
                dot(a, &tq, &w)
            }
            SpatialLoadKind::Force {
                inertial,
                dir,
                s0: at,
                phi,
            } => {
                let table = format!("PHI_AT_{}", load.name.to_uppercase());
                let phi_pt: Vec<Id> = phi
                    .iter()
                    .enumerate()
                    .map(|(k, &val)| c.get(a, &table, &[k], val))
                    .collect();
                let s0p: V3 = at.map(|val| a.num(val));
                let up = modal_vector(a, &body.mode_dirs, &phi_pt, q);
                let sp = add(a, &s0p, &up);
                let spd = modal_vector(a, &body.mode_dirs, &phi_pt, p);
                let wxsp = cross(a, &w, &sp);
                let vpt: V3 = [0, 1, 2].map(|k| a.add(&[v[k], wxsp[k], spd[k]]));
                let f_dir: V3 = dir.map(|d| a.num(d));
                let fb = if *inertial {
                    mat_t_vec(a, &cm, &f_dir)
                } else {
                    f_dir
                };
                let fb: V3 = fb.map(|f| a.mul2(f, u));
                dot(a, &fb, &vpt)
            }
            SpatialLoadKind::Gravity { dir } => {
                let g_dir: V3 = dir.map(|d| a.num(d));
                let gb = mat_t_vec(a, &cm, &g_dir);
                let gb: V3 = gb.map(|g| a.mul2(g, u));
                let f = dot(a, &gb, &vp);
                integrate_mass(a, c, pts, f)?
            }
        };
        for (k, &xs) in qx.iter().enumerate() {
            let g = a.diff(power, xs);
            gen_quasi[k] = a.add2(gen_quasi[k], g);
        }
    }
    let syms = StateSyms {
        y: qy,
        x: qx,
        xd: qxd,
    };
    let rows = super::hamel::hamel_rows(a, motion, &syms, n, t_quasi, potential, &gen_quasi);

    // Kinematics: Ṙ = C V, ė = ½ e ⊗ (0, ω), q̇ = p.
    let rd = mat_vec(a, &cm, &v);
    let ed = quaternion_rates(a, e, &w);
    let mut kin = rd.to_vec();
    kin.extend_from_slice(&ed);
    kin.extend_from_slice(p);

    // Momenta: P_b = ∫ v_P dm, H_b = ∫ s × v_P dm + ∫ D (ω·D + ψ̇) dJ_p.
    let pb: Vec<Id> = vp
        .iter()
        .map(|&vc| integrate_mass(a, c, pts, vc))
        .collect::<Result<_, _>>()?;
    let pb: V3 = [pb[0], pb[1], pb[2]];
    let sxv = cross(a, &s, &vp);
    let mut hb: Vec<Id> = sxv
        .iter()
        .map(|&h| integrate_mass(a, c, pts, h))
        .collect::<Result<_, _>>()?;
    if let Some((d, om)) = omega_sec {
        for k in 0..3 {
            let f = a.mul2(d[k], om);
            let hr = integrate_rotary(a, c, pts, f)?;
            hb[k] = a.add2(hb[k], hr);
        }
    }
    let hb: V3 = [hb[0], hb[1], hb[2]];
    let pi = mat_vec(a, &cm, &pb);
    let rv: V3 = [r[0], r[1], r[2]];
    let rxp = cross(a, &rv, &pi);
    let chb = mat_vec(a, &cm, &hb);
    let ho = add(a, &rxp, &chb);
    // Kept as products (C times the body-frame momenta): expanded, the quaternion's quadratic
    // entries multiply every term and the emitted function triples in size.
    let mut momentum: Vec<Id> = pi.to_vec();
    momentum.extend_from_slice(&ho);

    Ok(SpatialQuasi {
        syms,
        rows,
        kin,
        t: t_quasi,
        potential,
        momentum,
    })
}
