//! Lagrange's equations and the perturbation split, derived symbolically for a planar body.
//!
//! Nothing here is a transcribed formula: the kinetic energy is the integral of
//! `½|v_P|²` over the material points, built from the kinematics of one point (THEORY 1.1–1.2)
//! as a polynomial in the point's station `X` and mode values `φ_i`, and integrated monomial by
//! monomial with the body's quadrature (`∫ X^a φ_i φ_j dm`, named constants). Generalised forces
//! come from the virtual work of each declared load. The equations are then
//! - ordinary Lagrange equations in the inertial coordinates `(Rx, Ry, θ, q)` (THEORY S3), and
//! - Lagrange's equations in quasi-coordinates `(Vx, Vy, ω, p)` (THEORY L1–L3, planar),
//!
//! each split into zero order (rigid, `q0 = p0 = 0`, eq. 15 / S4), the elastic residual `d`
//! (P4), and first order: the directional derivative of the full equations at the zero-order
//! motion (THEORY 4.7 rule 1), whose matrices are read off by differentiation.

use crate::body::{BodyIntegrals, LoadPointKind};
use crate::expr::{Arena, Id, Sym};
use crate::spec::{Axis, ForceDir};
use std::collections::BTreeMap;

/// A body constant that enters the equations: a symbol, its value and how the emitter spells
/// it (an array element of a named constant table).
#[derive(Clone, Debug)]
pub struct BodyConst {
    pub sym: Sym,
    pub value: f64,
    /// The constant table (`M_TOTAL`, `PHI_BAR`, `M_QQ`, …).
    pub table: String,
    /// Index into the table (empty for scalars).
    pub index: Vec<usize>,
}

/// The symbols of one form of the equations: positions `y`, velocities `x` (generalised
/// rates or quasi-velocities) and their time derivatives `xd`.
#[derive(Clone, Debug)]
pub struct StateSyms {
    pub y: Vec<Sym>,
    pub x: Vec<Sym>,
    pub xd: Vec<Sym>,
}

/// Zero-order (rigid) equations `M0 ẋ0 = f0(y0, x0, u)` and the elastic residual `d(y0, x0, ẋ0, u)`.
#[derive(Clone, Debug)]
pub struct ZeroOrder {
    /// Rigid states: `y0 = (Rx0, Ry0, θ0)`, `x0`, `ẋ0`.
    pub syms: StateSyms,
    /// 3×3, row-major.
    pub mass: Vec<Id>,
    pub forcing: Vec<Id>,
    /// `d_q = Q0 − f_in`: the net modal load of the rigid motion (THEORY P4), `n` entries.
    pub elastic_load: Vec<Id>,
    /// Kinematics `ẏ0 = S(y0) x0`.
    pub kinematics: Vec<Id>,
}

/// First-order equations `M1 ẋ1 + D1 x1 + K1 y1 = d` about the zero-order motion.
#[derive(Clone, Debug)]
pub struct FirstOrder {
    /// First-order states `y1 = (Rx1, Ry1, θ1, q1)`, `x1`, `ẋ1`.
    pub syms: StateSyms,
    /// `∂E1/∂ẋ1`, `∂E1/∂x1`, `∂E1/∂y1`: NQ×NQ row-major each.
    pub mass: Vec<Id>,
    pub damping: Vec<Id>,
    pub stiffness: Vec<Id>,
    /// `d` in every row (rigid rows are zero: the zero-order equations hold exactly).
    pub forcing: Vec<Id>,
    /// The residual `E1 = D E(z0)[z1]` itself, one per row (for `expand` and checks).
    pub residual: Vec<Id>,
    /// `ẏ1`: the linearised kinematics.
    pub kinematics: Vec<Id>,
    /// `ẋ1` solved symbolically with the numeric factor of a constant first-order mass matrix
    /// (quasi-coordinates); `None` where it depends on the state (inertial coordinates).
    pub accel: Option<Vec<Id>>,
}

/// One form of the equations (inertial or quasi-coordinates).
#[derive(Clone, Debug)]
pub struct Form {
    pub syms: StateSyms,
    /// `E(y, x, ẋ, u) = 0`, one per row: Lagrange's equations, loads moved left.
    pub residual: Vec<Id>,
    /// `M = ∂E/∂ẋ` (NQ×NQ row-major) and `f = −E|ẋ=0`, so that `M ẋ = f`.
    pub mass: Vec<Id>,
    pub forcing: Vec<Id>,
    /// `ẏ` in terms of `(y, x)`.
    pub kinematics: Vec<Id>,
    pub kinetic_energy: Id,
    pub zero: ZeroOrder,
    pub first: FirstOrder,
}

/// The perturbation expansion of the energies, `T = T0 + εT1 + ε²T2`, `V = V0 + εV1 + ε²V2`,
/// in quasi-coordinates, as functions of `(y0, x0, y1, x1)` with `q0 = p0 = 0`.
#[derive(Clone, Debug)]
pub struct Energies {
    pub t: [Id; 3],
    pub v: [Id; 3],
}

/// The structured solve of the quasi-coordinate full model `M(q) ẋ = f` (planar bodies): the
/// elastic block `M_ee = M_qq` and the rigid–elastic coupling `M_re` do not depend on the
/// state, so block elimination needs only numbers computed here, at build time,
/// `C1 = M_ee⁻¹ M_reᵀ` (n×3) and the Cholesky factor of `M_ee`, and a 3×3 Schur complement per
/// call: `S a = g` with `S = M_rr(q) − M_re C1`, `g = f_r − C1ᵀ f_e`; then `ẋ_e = h − C1 a`,
/// `h = M_ee⁻¹ f_e` by substitution with the numeric factor.
#[derive(Clone, Debug)]
pub struct SchurSolve {
    /// `S`, 3×3 row-major.
    pub s: Vec<Id>,
    pub g: Vec<Id>,
    pub h: Vec<Id>,
    /// `C1`, one row of three per elastic coordinate.
    pub c1: Vec<[f64; 3]>,
}

/// Everything derived for a planar body.
#[derive(Debug)]
pub struct PlanarModel {
    pub arena: Arena,
    pub name: String,
    pub n_modes: usize,
    pub load_names: Vec<String>,
    pub load_syms: Vec<Sym>,
    pub consts: Vec<BodyConst>,
    pub inertial: Form,
    pub quasi: Form,
    /// Strain energy `½ qᵀKq` in the full state.
    pub potential: Id,
    pub energies: Energies,
    /// Inertial linear momentum (X, Y) and angular momentum about O (z), in `(y, x)` of the
    /// quasi form.
    pub momentum: [Id; 3],
    /// The first-order part of `momentum` about the zero-order motion, in `(y0, x0, y1, x1)`
    /// (THEORY C2): exact invariants of the free first-order system.
    pub momentum_1: [Id; 3],
    /// Block elimination for the quasi full model, when its structure allows (it always does
    /// for planar bodies; `None` would mean the generic factorisation).
    pub schur: Option<SchurSolve>,
    /// The whole perturbation right-hand side `[ẏ0; ẋ0; ẏ1; ẋ1]` (THEORY 4.10) in
    /// `(y0, x0, y1, x1, u)`: `ẋ0 = M0⁻¹ f0` with the constant `M0` factored here and put in
    /// for the `ẋ0` that the first-order coefficients read, so that one function shares every
    /// subexpression of both orders (the attitude's sine and cosine, `ω0²`, the loads). `None`
    /// unless both `M0` and `M̂0` are state-free and positive definite.
    pub perturbation_rates: Option<Vec<Id>>,
}

impl PlanarModel {
    /// Number of generalised coordinates: 3 rigid + n elastic.
    pub fn nq(&self) -> usize {
        3 + self.n_modes
    }
}

/// Builds body constants from the quadrature, pruning structural zeros.
struct Consts<'b> {
    body: &'b BodyIntegrals,
    list: Vec<BodyConst>,
    by_key: BTreeMap<(String, Vec<usize>), Id>,
}

impl<'b> Consts<'b> {
    /// A named constant, or the number 0 for a structural zero (the body integrals return
    /// those as exact zeros, see `BodyIntegrals::moment`).
    fn get(&mut self, a: &mut Arena, table: &str, index: &[usize], value: f64) -> Id {
        if value == 0.0 {
            return a.zero();
        }
        let key = (table.to_string(), index.to_vec());
        if let Some(&id) = self.by_key.get(&key) {
            return id;
        }
        let mut name = table.to_string();
        for i in index {
            name.push('_');
            name.push_str(&i.to_string());
        }
        let sym = a.symbol(&name);
        self.list.push(BodyConst {
            sym,
            value,
            table: table.to_string(),
            index: index.to_vec(),
        });
        let id = a.sym(sym);
        self.by_key.insert(key, id);
        id
    }

    /// `∫ X^k Π φ_modes dm` as a named constant (THEORY S1 names where there is one).
    fn moment(&mut self, a: &mut Arena, k: u32, modes: &[usize]) -> Id {
        let (v, _) = self.body.moment(k, modes);
        let mut ms = modes.to_vec();
        ms.sort_unstable();
        match (k, ms.as_slice()) {
            (0, []) => self.get(a, "M_TOTAL", &[], v),
            (1, []) => self.get(a, "S_O", &[], v),
            // The hub's rotary inertia rotates with the frame: it adds to ∫X²dm wherever that
            // appears (only beside ω² in T and ω in H), see the module notes.
            (2, []) => {
                let hub = self.body.hub_inertia;
                self.get(a, "I_O", &[], v + hub)
            }
            (0, [i]) => self.get(a, "PHI_BAR", &[*i], v),
            (1, [i]) => self.get(a, "PHI_TILDE", &[*i], v),
            (0, [i, j]) => self.get(a, "M_QQ", &[*i, *j], v),
            _ => {
                let table = format!("MOMENT_X{k}");
                self.get(a, &table, &ms, v)
            }
        }
    }
}

/// The material-point symbols of the integrand: station `X` and mode values `φ_i`.
struct PointSyms {
    x: Sym,
    phi: Vec<Sym>,
}

/// `∫ f dm` for an integrand polynomial in the point symbols.
fn integrate(a: &mut Arena, c: &mut Consts, pts: &PointSyms, f: Id) -> Result<Id, String> {
    let mut vars = vec![pts.x];
    vars.extend_from_slice(&pts.phi);
    let monos = a.monomials(f, &vars)?;
    let mut terms = Vec::with_capacity(monos.len());
    for (exps, coef) in monos {
        if exps.iter().any(|&e| e < 0) {
            return Err("negative power of a point coordinate in an integrand".into());
        }
        let k = exps[0] as u32;
        let mut modes = Vec::new();
        for (i, &e) in exps[1..].iter().enumerate() {
            for _ in 0..e {
                modes.push(i);
            }
        }
        let m = c.moment(a, k, &modes);
        terms.push(a.mul2(m, coef));
    }
    Ok(a.add(&terms))
}

fn syms(a: &mut Arena, names: &[String]) -> Vec<Sym> {
    names.iter().map(|n| a.symbol(n)).collect()
}

fn names(prefix: &[&str], elastic: &str, n: usize) -> Vec<String> {
    let mut v: Vec<String> = prefix.iter().map(|s| s.to_string()).collect();
    v.extend((0..n).map(|i| format!("{elastic}_{i}")));
    v
}

fn ids(a: &mut Arena, s: &[Sym]) -> Vec<Id> {
    s.iter().map(|&s| a.sym(s)).collect()
}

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

/// Derives every equation of a planar body from its integrals.
pub fn derive_planar(
    body: &BodyIntegrals,
    load_names_in_order: &[String],
) -> Result<PlanarModel, String> {
    let n = body.n_modes;
    let mut a = Arena::new();
    let mut c = Consts {
        body,
        list: Vec::new(),
        by_key: BTreeMap::new(),
    };
    let pts = PointSyms {
        x: a.symbol("X"),
        phi: (0..n).map(|i| a.symbol(&format!("phi_{i}"))).collect(),
    };
    let xp = a.sym(pts.x);
    let phis = ids(&mut a, &pts.phi);

    // Loads: one magnitude symbol each.
    let load_syms: Vec<Sym> = load_names_in_order
        .iter()
        .map(|l| a.symbol(&format!("u_{l}")))
        .collect();

    // ---------------- quasi-coordinate form (body-frame velocities)
    let qy = syms(&mut a, &names(&["rx", "ry", "theta"], "q", n));
    let qx = syms(&mut a, &names(&["vx", "vy", "omega"], "p", n));
    let qxd = syms(&mut a, &names(&["dvx", "dvy", "domega"], "dp", n));
    let y = ids(&mut a, &qy);
    let x = ids(&mut a, &qx);
    let (theta, q) = (y[2], &y[3..]);
    let (vx, vy, omega, p) = (x[0], x[1], x[2], &x[3..]);
    let w = dot(&mut a, &phis, q);
    let wp = dot(&mut a, &phis, p);
    // v_P = V + ω × s + Φ p with s = (X, w): body components (THEORY K4).
    let ow = a.mul2(omega, w);
    let vpx = a.sub(vx, ow);
    let ox = a.mul2(omega, xp);
    let vpy = a.add(&[vy, ox, wp]);
    let t_quasi = {
        let sx = a.pow(vpx, 2);
        let sy = a.pow(vpy, 2);
        let s = a.add2(sx, sy);
        let half = a.scaled(0.5, s);
        integrate(&mut a, &mut c, &pts, half)?
    };
    // Strain energy ½ qᵀ K q (K from the declared strain energy, by quadrature).
    let potential = {
        let mut terms = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (lo, hi) = (i.min(j), i.max(j));
                let kij = c.get(&mut a, "K", &[lo, hi], body.k[i][j]);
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
                // couple applied at a station, the element's slope rotation (THEORY 3.2).
                gen_quasi[2] = a.add2(gen_quasi[2], u);
                let modal = couple_modal_load(&mut a, &mut c, &lp.name, at.as_ref(), u);
                add_into(&mut a, &mut gen_quasi[3..], &modal);
            }
            LoadPointKind::Force {
                dir, x: xs, phi, ..
            } => {
                let phi_p = station_modes(&mut a, &mut c, &lp.name, phi);
                let xs_c = a.num(*xs);
                let wp_pt = dot(&mut a, &phi_p, q);
                let pp_pt = dot(&mut a, &phi_p, p);
                let owp = a.mul2(omega, wp_pt);
                let vx_pt = a.sub(vx, owp);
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

    // Hybrid Lagrange equations (THEORY L1–L3 in the plane).
    let quasi_rates: Vec<(Sym, Id)> = {
        let mut r = Vec::new();
        for i in 0..n {
            r.push((qy[3 + i], p[i]));
        }
        for (k, &s) in qx.iter().enumerate() {
            let xd = a.sym(qxd[k]);
            r.push((s, xd));
        }
        r
    };
    let mom: Vec<Id> = qx.iter().map(|&s| a.diff(t_quasi, s)).collect();
    let dmom: Vec<Id> = mom
        .iter()
        .map(|&m| a.time_derivative(m, &quasi_rates))
        .collect();
    let mut quasi_rows = Vec::with_capacity(3 + n);
    {
        let (px, py) = (mom[0], mom[1]);
        let opy = a.mul2(omega, py);
        let opx = a.mul2(omega, px);
        let r0 = a.sub(dmom[0], opy);
        let r1 = a.add2(dmom[1], opx);
        let vpy_ = a.mul2(vx, py);
        let vpx_ = a.mul2(vy, px);
        let cross = a.sub(vpy_, vpx_);
        let r2 = a.add2(dmom[2], cross);
        // Rows are expanded so that like terms from different routes (the two halves of the
        // Coriolis term, the cancelling V × P pieces) combine before emission.
        for (k, r) in [r0, r1, r2].into_iter().enumerate() {
            let r = a.sub(r, gen_quasi[k]);
            quasi_rows.push(a.expand(r));
        }
        for i in 0..n {
            let dtq = a.diff(t_quasi, qy[3 + i]);
            let dvq = a.diff(potential, qy[3 + i]);
            let r = a.add(&[dmom[3 + i], dvq]);
            let r = a.sub(r, dtq);
            let r = a.sub(r, gen_quasi[3 + i]);
            quasi_rows.push(a.expand(r));
        }
    }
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

    // ---------------- inertial form (ordinary Lagrange equations in (Rx, Ry, θ, q))
    let gy = qy.clone();
    let gx = syms(&mut a, &names(&["drx", "dry", "dtheta"], "dq", n));
    let gxd = syms(&mut a, &names(&["ddrx", "ddry", "ddtheta"], "ddq", n));
    let gdot = ids(&mut a, &gx);
    let ry_ = y[1];
    let rx_ = y[0];
    // R_P = R + C (X, w): inertial components.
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
        integrate(&mut a, &mut c, &pts, half)?
    };
    // Generalised forces: Q_k = f_I · ∂R_P/∂g_k (virtual work).
    let mut gen_in = vec![a.zero(); 3 + n];
    for (k, lp) in body.loads.iter().enumerate() {
        let u = a.sym(load_syms[k]);
        match &lp.kind {
            LoadPointKind::Torque { at, .. } => {
                gen_in[2] = a.add2(gen_in[2], u);
                let modal = couple_modal_load(&mut a, &mut c, &lp.name, at.as_ref(), u);
                add_into(&mut a, &mut gen_in[3..], &modal);
            }
            LoadPointKind::Force {
                dir, x: xs, phi, ..
            } => {
                let phi_p = station_modes(&mut a, &mut c, &lp.name, phi);
                let xs_c = a.num(*xs);
                let wpt = dot(&mut a, &phi_p, q);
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

    let quasi_syms = StateSyms {
        y: qy.clone(),
        x: qx.clone(),
        xd: qxd.clone(),
    };
    let in_syms = StateSyms {
        y: gy.clone(),
        x: gx.clone(),
        xd: gxd.clone(),
    };
    let quasi = build_form(&mut a, quasi_syms, quasi_rows, quasi_kin, t_quasi);
    let inertial = build_form(&mut a, in_syms, in_rows, in_kin, t_inertial);

    // ---------------- energies in ε and momenta
    let energies = expand_energies(&mut a, &quasi, t_quasi, potential);
    let momentum = {
        // P_I = C ∫ v_P dm, H_O = (R × P_I)_z + ∫ (s × v_P)_z dm.
        let pbx = integrate(&mut a, &mut c, &pts, vpx)?;
        let pby = integrate(&mut a, &mut c, &pts, vpy)?;
        let cpx = a.mul2(c_th, pbx);
        let spy = a.mul2(s_th, pby);
        let pix = a.sub(cpx, spy);
        let spx = a.mul2(s_th, pbx);
        let cpy = a.mul2(c_th, pby);
        let piy = a.add2(spx, cpy);
        let s_cross_v = {
            let t1 = a.mul2(xp, vpy);
            let t2 = a.mul2(w, vpx);
            let d = a.sub(t1, t2);
            integrate(&mut a, &mut c, &pts, d)?
        };
        let r_cross_p = {
            let t1 = a.mul2(rx_, piy);
            let t2 = a.mul2(ry_, pix);
            a.sub(t1, t2)
        };
        let h = a.add2(r_cross_p, s_cross_v);
        [pix, piy, h]
    };

    // What is emitted is factored (grouped sums, fewer multiplications); the residual rows
    // stay expanded, one monomial per term, for `expand` and the checks.
    let mut quasi = quasi;
    let mut inertial = inertial;
    for form in [&mut quasi, &mut inertial] {
        for v in [
            &mut form.mass,
            &mut form.forcing,
            &mut form.zero.forcing,
            &mut form.zero.elastic_load,
            &mut form.first.damping,
            &mut form.first.stiffness,
            &mut form.first.forcing,
        ] {
            for e in v.iter_mut() {
                *e = a.factor(*e);
            }
        }
    }

    let schur = schur_solve(&mut a, &c.list, &quasi, n);
    let momentum_1 = momentum.map(|m| first_order_part(&mut a, &quasi, m));
    quasi.first.accel = first_order_accel(&mut a, &c.list, &quasi);
    let perturbation_rates = perturbation_rates(&mut a, &c.list, &quasi);

    Ok(PlanarModel {
        arena: a,
        name: body.name.clone(),
        n_modes: n,
        load_names: load_names_in_order.to_vec(),
        load_syms,
        consts: c.list,
        inertial,
        quasi,
        potential,
        energies,
        momentum,
        momentum_1,
        schur,
        perturbation_rates,
    })
}

/// The numeric value of a square state-free matrix (row-major exprs), `None` if it depends on
/// the state.
fn constant_matrix(a: &Arena, consts: &[BodyConst], m: &[Id], n: usize) -> Option<Vec<Vec<f64>>> {
    let mut env = vec![0.0; a.n_syms()];
    let mut is_const = vec![false; a.n_syms()];
    for c in consts {
        env[c.sym.index()] = c.value;
        is_const[c.sym.index()] = true;
    }
    let mut out = vec![vec![0.0; n]; n];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, slot) in row.iter_mut().enumerate() {
            let e = m[r * n + c];
            if !a.free_syms(e).iter().all(|s| is_const[s.index()]) {
                return None;
            }
            *slot = a.eval(e, &env).ok()?;
        }
    }
    Some(out)
}

/// See [`PlanarModel::perturbation_rates`].
fn perturbation_rates(a: &mut Arena, consts: &[BodyConst], form: &Form) -> Option<Vec<Id>> {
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
/// factored here (THEORY 4.5: "M̂0 factored once" — at build time), as expressions in
/// `(y0, x0, ẋ0, u, y1, x1)`; `None` if `M̂0` is not state-free or not positive definite.
fn first_order_accel(a: &mut Arena, consts: &[BodyConst], form: &Form) -> Option<Vec<Id>> {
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
fn schur_solve(a: &mut Arena, consts: &[BodyConst], form: &Form, n: usize) -> Option<SchurSolve> {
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

/// The mode values at a load's station as named constants (`PHI_AT_<LOAD>[i]`).
fn station_modes(a: &mut Arena, c: &mut Consts, name: &str, phi: &[f64]) -> Vec<Id> {
    let table = format!("PHI_AT_{}", name.to_uppercase());
    phi.iter()
        .enumerate()
        .map(|(i, &v)| c.get(a, &table, &[i], v))
        .collect()
}

/// `acc[i] += add[i]`.
fn add_into(a: &mut Arena, acc: &mut [Id], add: &[Id]) {
    for (x, &y) in acc.iter_mut().zip(add) {
        *x = a.add2(*x, y);
    }
}

/// Modal loads `φ_i'(x_P) τ` of a couple applied at a station (none for a couple on the body
/// as a whole).
fn couple_modal_load(
    a: &mut Arena,
    c: &mut Consts,
    name: &str,
    at: Option<&(f64, Vec<f64>)>,
    u: Id,
) -> Vec<Id> {
    let Some((_, dphi)) = at else {
        return Vec::new();
    };
    let table = format!("DPHI_AT_{}", name.to_uppercase());
    dphi.iter()
        .enumerate()
        .map(|(i, &v)| {
            let k = c.get(a, &table, &[i], v);
            a.mul2(k, u)
        })
        .collect()
}

fn dot(a: &mut Arena, xs: &[Id], ys: &[Id]) -> Id {
    let ts: Vec<Id> = xs.iter().zip(ys).map(|(&x, &y)| a.mul2(x, y)).collect();
    a.add(&ts)
}

/// Full, zero-order and first-order equations of one form from its residual rows.
fn build_form(a: &mut Arena, s: StateSyms, rows: Vec<Id>, kin: Vec<Id>, t: Id) -> Form {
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

    // Zero-order and first-order symbols.
    // `theta` → `theta0`, `q_2` → `q1_2`.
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
    let z = StateSyms {
        y: sfx(a, &s.y[..3], "0"),
        x: sfx(a, &s.x[..3], "0"),
        xd: sfx(a, &s.xd[..3], "0"),
    };
    let f = StateSyms {
        y: sfx(a, &s.y, "1"),
        x: sfx(a, &s.x, "1"),
        xd: sfx(a, &s.xd, "1"),
    };

    // Expansion point: rigid states at their zero-order values, elastic ones at zero.
    let mut base = BTreeMap::new();
    for (all, zs) in [(&s.y, &z.y), (&s.x, &z.x), (&s.xd, &z.xd)] {
        for (k, &v) in all.iter().enumerate() {
            let to = if k < 3 { a.sym(zs[k]) } else { a.zero() };
            base.insert(v, to);
        }
    }
    let mut dir = Vec::new();
    for (all, fs) in [(&s.y, &f.y), (&s.x, &f.x), (&s.xd, &f.xd)] {
        for (k, &v) in all.iter().enumerate() {
            dir.push((v, a.sym(fs[k])));
        }
    }

    // Zero order: rigid rows at q = p = 0; the elastic rows' residual is −d.
    let rows0: Vec<Id> = a.subs_all(&rows, &base);
    let zero_rigid = &rows0[..3];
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
    let elastic_load: Vec<Id> = rows0[3..]
        .iter()
        .map(|&r| {
            let n = a.neg(r);
            a.expand(n)
        })
        .collect();
    let zkin: Vec<Id> = a.subs_all(&kin[..3], &base);

    // First order: D E(z0)[z1] (THEORY 4.7, rule 1).
    let residual: Vec<Id> = rows
        .iter()
        .map(|&r| a.linearize(r, &base, &dir).1)
        .collect();
    let fmass = jacobian(a, &residual, &f.xd);
    let fdamp = jacobian(a, &residual, &f.x);
    let fstiff = jacobian(a, &residual, &f.y);
    let mut fforce = vec![a.zero(); 3];
    fforce.extend_from_slice(&elastic_load);
    let fkin: Vec<Id> = kin.iter().map(|&k| a.linearize(k, &base, &dir).1).collect();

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
fn first_order_part(a: &mut Arena, form: &Form, e: Id) -> Id {
    let (s, z, f) = (&form.syms, &form.zero.syms, &form.first.syms);
    let mut base = BTreeMap::new();
    let mut dir = Vec::new();
    for (all, zs, fs) in [(&s.y, &z.y, &f.y), (&s.x, &z.x, &f.x)] {
        for (k, &v) in all.iter().enumerate() {
            let to = if k < 3 { a.sym(zs[k]) } else { a.zero() };
            base.insert(v, to);
            dir.push((v, a.sym(fs[k])));
        }
    }
    let (_, e1) = a.linearize(e, &base, &dir);
    let ex = a.expand(e1);
    a.factor(ex)
}

/// `T(z0 + ε z1)` and `V(z0 + ε z1)` expanded to second order in ε (THEORY 4.2).
fn expand_energies(a: &mut Arena, form: &Form, t: Id, v: Id) -> Energies {
    let eps = a.symbol("eps");
    let e = a.sym(eps);
    let (s, z, f) = (&form.syms, &form.zero.syms, &form.first.syms);
    let mut map = BTreeMap::new();
    for (all, zs, fs) in [(&s.y, &z.y, &f.y), (&s.x, &z.x, &f.x)] {
        for (k, &sym) in all.iter().enumerate() {
            let one = a.sym(fs[k]);
            let pert = a.mul2(e, one);
            let to = if k < 3 {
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
