//! The spatial free flexible body from lumped material points: d'Alembert's principle in
//! quasi-coordinates, no Lagrangian and no body integrals. The independent witness for the
//! generated spatial models (the planar one is [`super::dalembert`]).
//!
//! State layout (the runtime's contract): `y = (R, e, q)` with `e` a unit quaternion, scalar
//! first, `C(e)` body → inertial; `x = (V, ω, p)` in body components, `p = q̇`. Rows of every
//! residual are in the order of `x`: force, moment about the body origin `O`, elastic.
//!
//! Row `k` of the residual is the virtual work of the inertial forces and the loads along the
//! quasi-velocity `x_k`:
//! `Σ_P m_P (∂v_P/∂x_k)·a_P + (rotary, hub terms) + (Kq)_k − Q_k`, with
//! `v_P = V + ω×s + ṡ`, `a_P = V̇ + ω×V + ω̇×s + ω×(ω×s) + 2ω×ṡ + s̈` (body components),
//! `s = s0 + Σ modes_i q_i`. `C(e)` is the contract's polynomial formula, so a quaternion off
//! the unit sphere is used as given (it scales `C` by `|e|²`), exactly as generated code does.

use nalgebra::DMatrix;

type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

/// A lumped material point: undeformed body-frame position `s0` and the displacement
/// `modes[i]` per unit `q_i`, so `s = s0 + Σ modes[i] q_i`.
#[derive(Clone, Debug, PartialEq)]
pub struct MassPoint {
    pub mass: f64,
    pub s0: V3,
    pub modes: Vec<V3>,
}

/// A section's rotary inertia about its beam axis (theory §2.5): polar moment `jp` (already
/// times its quadrature weight) about the unit body direction `axis`, twisted by `Σ psi_i q_i`.
/// Angular velocity `ω + (Σ psi_i p_i) axis`, inertia tensor `jp axis axisᵀ`.
#[derive(Clone, Debug, PartialEq)]
pub struct RotaryElement {
    pub jp: f64,
    pub axis: V3,
    pub psi: Vec<f64>,
}

/// A rigid part (the hub): mass, centre and inertia (symmetric) about that centre, body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidPart {
    pub mass: f64,
    pub center: V3,
    pub inertia: M3,
}

/// A load; its magnitude is the matching entry of `u`.
#[derive(Clone, Debug, PartialEq)]
pub enum Load {
    /// Couple `u axis`, body components, on the frame (no work on the modes).
    BodyTorque { axis: V3 },
    /// Force `u dir`, body components, at the material point `s0 + Σ modes_i q_i`.
    FollowerForce { s0: V3, modes: Vec<V3>, dir: V3 },
    /// Force `u dir`, inertial components, at the material point `s0 + Σ modes_i q_i`.
    InertialForce { s0: V3, modes: Vec<V3>, dir: V3 },
    /// Uniform field `u dir` (acceleration, inertial components) on every mass point and
    /// every rigid part; rotary elements carry no mass.
    Gravity { dir: V3 },
}

/// A lumped spatial body: points, section rotary inertias, rigid parts, stiffness `k`
/// (`V = ½ qᵀKq`), loads.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SpatialBody {
    pub points: Vec<MassPoint>,
    pub rotary: Vec<RotaryElement>,
    pub rigid: Vec<RigidPart>,
    pub k: Vec<Vec<f64>>,
    pub loads: Vec<Load>,
}

impl SpatialBody {
    /// Number of elastic coordinates.
    pub fn n(&self) -> usize {
        self.k.len()
    }

    /// Panics with a message if a field's length disagrees with `n` (a malformed witness
    /// body is a bug in the test that built it).
    fn check(&self, y: &[f64], x: Option<&[f64]>, u: Option<&[f64]>) {
        let n = self.n();
        assert!(self.k.iter().all(|r| r.len() == n), "k is not n×n");
        assert!(
            self.points.iter().all(|p| p.modes.len() == n),
            "point modes ≠ n"
        );
        assert!(
            self.rotary.iter().all(|r| r.psi.len() == n),
            "rotary psi ≠ n"
        );
        for l in &self.loads {
            if let Load::FollowerForce { modes, .. } | Load::InertialForce { modes, .. } = l {
                assert_eq!(modes.len(), n, "load modes ≠ n");
            }
        }
        assert_eq!(y.len(), 7 + n, "y must have 7 + n entries");
        if let Some(x) = x {
            assert_eq!(x.len(), 6 + n, "x must have 6 + n entries");
        }
        if let Some(u) = u {
            assert_eq!(u.len(), self.loads.len(), "one magnitude per load");
        }
    }
}

pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(crate) fn scale(k: f64, a: V3) -> V3 {
    [k * a[0], k * a[1], k * a[2]]
}

pub(crate) fn dot3(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn mat_vec(m: &M3, v: V3) -> V3 {
    std::array::from_fn(|i| dot3(m[i], v))
}

pub(crate) fn mat_t_vec(m: &M3, v: V3) -> V3 {
    std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
}

fn v3(s: &[f64]) -> V3 {
    [s[0], s[1], s[2]]
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `Σ modes_i c_i`.
fn combine(modes: &[V3], c: &[f64]) -> V3 {
    modes
        .iter()
        .zip(c)
        .fold([0.0; 3], |acc, (m, ci)| add(acc, scale(*ci, *m)))
}

/// `C(e) = (e0² − e_v·e_v) I + 2 e_v e_vᵀ + 2 e0 ẽ_v` (body → inertial), `e` scalar first.
pub fn dcm(e: [f64; 4]) -> M3 {
    let [e0, e1, e2, e3] = e;
    let d = e0 * e0 - (e1 * e1 + e2 * e2 + e3 * e3);
    [
        [
            d + 2.0 * e1 * e1,
            2.0 * (e1 * e2 - e0 * e3),
            2.0 * (e1 * e3 + e0 * e2),
        ],
        [
            2.0 * (e2 * e1 + e0 * e3),
            d + 2.0 * e2 * e2,
            2.0 * (e2 * e3 - e0 * e1),
        ],
        [
            2.0 * (e3 * e1 - e0 * e2),
            2.0 * (e3 * e2 + e0 * e1),
            d + 2.0 * e3 * e3,
        ],
    ]
}

fn quat(y: &[f64]) -> [f64; 4] {
    [y[3], y[4], y[5], y[6]]
}

/// Mass points of a line body from `root` along the unit body direction `dir`, one per
/// station `(ξ, w)` (a quadrature node on `[0, L]` and its weight, e.g. what
/// `quasiflex_codegen::quadrature::GaussLegendre::composite` returns): mass `rho_a(ξ) w`,
/// `s0 = root + ξ dir`, displacements `modes(ξ)` (one vector per elastic coordinate).
pub fn line_points(
    root: V3,
    dir: V3,
    stations: &[(f64, f64)],
    rho_a: impl Fn(f64) -> f64,
    modes: impl Fn(f64) -> Vec<V3>,
) -> Vec<MassPoint> {
    stations
        .iter()
        .map(|&(xi, w)| MassPoint {
            mass: rho_a(xi) * w,
            s0: add(root, scale(xi, dir)),
            modes: modes(xi),
        })
        .collect()
}

/// The sections' rotary inertia of the same line body: `jp = rho_ip(ξ) w` about `dir`,
/// twist field `psi(ξ)` (one entry per elastic coordinate).
pub fn line_sections(
    dir: V3,
    stations: &[(f64, f64)],
    rho_ip: impl Fn(f64) -> f64,
    psi: impl Fn(f64) -> Vec<f64>,
) -> Vec<RotaryElement> {
    stations
        .iter()
        .map(|&(xi, w)| RotaryElement {
            jp: rho_ip(xi) * w,
            axis: dir,
            psi: psi(xi),
        })
        .collect()
}

/// Hamilton product `a ⊗ b`, scalar first (the product of `ė = ½ e ⊗ (0, ω)`).
pub fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let (av, bv) = ([a[1], a[2], a[3]], [b[1], b[2], b[3]]);
    let v = add(add(scale(a[0], bv), scale(b[0], av)), cross(av, bv));
    [a[0] * b[0] - dot3(av, bv), v[0], v[1], v[2]]
}

/// The quaternion of `C(e) exp(π̃)`: `e ⊗ (cos(|π|/2), sin(|π|/2) π/|π|)`, the body-fixed
/// small rotation of the first-order layout (`C = C0 exp(π̃1)`).
pub fn compose_rotation(e: [f64; 4], pi: V3) -> [f64; 4] {
    let th = dot3(pi, pi).sqrt();
    // sin(θ/2)/θ, by its series where the quotient loses digits.
    let k = if th < 1e-4 {
        0.5 - th * th / 48.0
    } else {
        (0.5 * th).sin() / th
    };
    quat_mul(e, [(0.5 * th).cos(), k * pi[0], k * pi[1], k * pi[2]])
}

/// The full `y` of a zero-order `y0 = (R0, e0)` (7) perturbed by `ε y1`, `y1 = (R1, π1, q1)`
/// (6 + n): `(R0 + ε R1, e0 ⊗ exp(ε π1), ε q1)`. For finite differences of the first order.
pub fn perturbed_y(y0: &[f64], y1: &[f64], eps: f64) -> Vec<f64> {
    assert!(
        y0.len() == 7 && y1.len() >= 6,
        "y0 = (R0, e0), y1 = (R1, π1, q1)"
    );
    let mut y: Vec<f64> = (0..3).map(|i| y0[i] + eps * y1[i]).collect();
    y.extend(compose_rotation(quat(y0), scale(eps, v3(&y1[3..6]))));
    y.extend(y1[6..].iter().map(|v| eps * v));
    y
}

/// Generalised loads `[F; N; Q]` (body components, moment about `O`) at `y` for magnitudes
/// `u`, by virtual work: a force `f` at `s` gives `F += f`, `N += s×f`, `Q_i += modes_i·f`.
pub fn generalized_forces(body: &SpatialBody, y: &[f64], u: &[f64]) -> Vec<f64> {
    body.check(y, None, Some(u));
    let n = body.n();
    let q = &y[7..];
    let c = dcm(quat(y));
    let mut r = vec![0.0; 6 + n];
    let point_force = |r: &mut Vec<f64>, f: V3, s0: V3, modes: &[V3]| {
        let s = add(s0, combine(modes, q));
        let mo = cross(s, f);
        for a in 0..3 {
            r[a] += f[a];
            r[3 + a] += mo[a];
        }
        for (i, mi) in modes.iter().enumerate() {
            r[6 + i] += dot3(*mi, f);
        }
    };
    for (load, &uk) in body.loads.iter().zip(u) {
        match load {
            Load::BodyTorque { axis } => {
                for a in 0..3 {
                    r[3 + a] += uk * axis[a];
                }
            }
            Load::FollowerForce { s0, modes, dir } => {
                point_force(&mut r, scale(uk, *dir), *s0, modes)
            }
            Load::InertialForce { s0, modes, dir } => {
                point_force(&mut r, mat_t_vec(&c, scale(uk, *dir)), *s0, modes)
            }
            Load::Gravity { dir } => {
                let g = mat_t_vec(&c, scale(uk, *dir));
                for p in &body.points {
                    point_force(&mut r, scale(p.mass, g), p.s0, &p.modes);
                }
                let none: Vec<V3> = Vec::new();
                for h in &body.rigid {
                    // A rigid part has no modes: pass an empty list (zip stops at once).
                    point_force(&mut r, scale(h.mass, g), h.center, &none);
                }
            }
        }
    }
    r
}

/// The d'Alembert residual (module docs), NX = 6 + n entries, for `ẋ = xd`.
pub fn residual(body: &SpatialBody, y: &[f64], x: &[f64], xd: &[f64], u: &[f64]) -> Vec<f64> {
    body.check(y, Some(x), Some(u));
    assert_eq!(xd.len(), x.len(), "xd must have 6 + n entries");
    let n = body.n();
    let q = &y[7..];
    let (v, w, p) = (v3(&x[0..3]), v3(&x[3..6]), &x[6..]);
    let (vd, wd, pd) = (v3(&xd[0..3]), v3(&xd[3..6]), &xd[6..]);
    // Acceleration of O, body components.
    let a0 = add(vd, cross(w, v));
    let mut r = vec![0.0; 6 + n];
    let add_rows = |r: &mut Vec<f64>, f: V3, mo: V3| {
        for a in 0..3 {
            r[a] += f[a];
            r[3 + a] += mo[a];
        }
    };
    for pt in &body.points {
        let s = add(pt.s0, combine(&pt.modes, q));
        let sd = combine(&pt.modes, p);
        let sdd = combine(&pt.modes, pd);
        let acc = add(
            add(add(a0, cross(wd, s)), cross(w, cross(w, s))),
            add(scale(2.0, cross(w, sd)), sdd),
        );
        let f = scale(pt.mass, acc);
        // ∂v/∂V = I, ∂v/∂ω_j = e_j × s, ∂v/∂p_i = modes_i.
        add_rows(&mut r, f, cross(s, f));
        for (i, mi) in pt.modes.iter().enumerate() {
            r[6 + i] += dot3(*mi, f);
        }
    }
    for re in &body.rotary {
        let a = re.axis;
        // Spin of the section about its axis and its rate (body-frame derivative).
        let spin = dot3(a, w) + dot(&re.psi, p);
        let spin_d = dot3(a, wd) + dot(&re.psi, pd);
        // Inertial rate of h = jp a aᵀ Ω in body components: ḣ + ω×h (a is body-fixed).
        let hdot = add(scale(re.jp * spin_d, a), cross(w, scale(re.jp * spin, a)));
        add_rows(&mut r, [0.0; 3], hdot);
        // The twist's virtual rotation is psi_i a.
        let along = dot3(a, hdot);
        for (i, psi) in re.psi.iter().enumerate() {
            r[6 + i] += psi * along;
        }
    }
    for h in &body.rigid {
        let c = h.center;
        let acc = add(add(a0, cross(wd, c)), cross(w, cross(w, c)));
        let f = scale(h.mass, acc);
        let jw = mat_vec(&h.inertia, w);
        let mo = add(cross(c, f), add(mat_vec(&h.inertia, wd), cross(w, jw)));
        add_rows(&mut r, f, mo);
    }
    for i in 0..n {
        r[6 + i] += dot(&body.k[i], q);
    }
    let gf = generalized_forces(body, y, u);
    for (ri, qi) in r.iter_mut().zip(&gf) {
        *ri -= qi;
    }
    r
}

/// `∂residual/∂ẋ`, row-major (6+n)², built directly: `Σ m ΛᵀΛ` with `Λ = [I, −s̃, Φ]` per
/// point, `jp bbᵀ` with `b = [0; axis; psi]` per section, `m Λ_cᵀΛ_c + diag(0, J_c, 0)` per
/// rigid part. Symmetric; its agreement with the residual is tested, not assumed.
pub fn mass_matrix(body: &SpatialBody, y: &[f64]) -> Vec<f64> {
    body.check(y, None, None);
    let n = body.n();
    let nx = 6 + n;
    let q = &y[7..];
    let mut m = vec![0.0; nx * nx];
    // Λ as 3 rows of length nx.
    let lambda = |s: V3, modes: &[V3]| -> [Vec<f64>; 3] {
        std::array::from_fn(|a| {
            let mut row = vec![0.0; nx];
            row[a] = 1.0;
            // −s̃ row a: (−s̃)_{ab} = −ε_{a c b} s_c, i.e. (−s̃ w)_a = (w × s)_a.
            for b in 0..3 {
                let mut eb = [0.0; 3];
                eb[b] = 1.0;
                row[3 + b] = cross(eb, s)[a];
            }
            for (i, mi) in modes.iter().enumerate() {
                row[6 + i] = mi[a];
            }
            row
        })
    };
    let add_gram = |m: &mut Vec<f64>, w: f64, rows: &[Vec<f64>]| {
        for row in rows {
            for i in 0..nx {
                if row[i] == 0.0 {
                    continue;
                }
                for j in 0..nx {
                    m[i * nx + j] += w * row[i] * row[j];
                }
            }
        }
    };
    for pt in &body.points {
        let s = add(pt.s0, combine(&pt.modes, q));
        add_gram(&mut m, pt.mass, &lambda(s, &pt.modes));
    }
    for re in &body.rotary {
        let mut b = vec![0.0; nx];
        b[3..6].copy_from_slice(&re.axis);
        b[6..].copy_from_slice(&re.psi);
        add_gram(&mut m, re.jp, &[b]);
    }
    for h in &body.rigid {
        add_gram(&mut m, h.mass, &lambda(h.center, &[]));
        for a in 0..3 {
            for b in 0..3 {
                m[(3 + a) * nx + 3 + b] += h.inertia[a][b];
            }
        }
    }
    // The products above round differently in (i, j) and (j, i): keep the upper triangle so
    // that M is symmetric to the bit.
    for i in 0..nx {
        for j in 0..i {
            m[i * nx + j] = m[j * nx + i];
        }
    }
    m
}

/// `f = −residual(y, x, ẋ = 0, u)`, so `M ẋ = f`.
pub fn forcing(body: &SpatialBody, y: &[f64], x: &[f64], u: &[f64]) -> Vec<f64> {
    let zero = vec![0.0; x.len()];
    residual(body, y, x, &zero, u)
        .into_iter()
        .map(|v| -v)
        .collect()
}

/// `ẋ = M⁻¹ f` by Cholesky; `None` if `M` is not positive definite.
pub fn accelerations(body: &SpatialBody, y: &[f64], x: &[f64], u: &[f64]) -> Option<Vec<f64>> {
    let nx = x.len();
    let m = DMatrix::from_row_slice(nx, nx, &mass_matrix(body, y));
    let f = nalgebra::DVector::from_vec(forcing(body, y, x, u));
    m.cholesky().map(|c| c.solve(&f).as_slice().to_vec())
}

/// `ẏ = (C V, ½ e ⊗ (0, ω), p)`: `ė0 = −½ e_v·ω`, `ė_v = ½ (e0 ω + e_v × ω)`.
pub fn kinematics(y: &[f64], x: &[f64]) -> Vec<f64> {
    assert!(
        y.len() >= 7 && x.len() + 1 == y.len(),
        "y = 7 + n, x = 6 + n"
    );
    let e = quat(y);
    let ev = [e[1], e[2], e[3]];
    let (v, w) = (v3(&x[0..3]), v3(&x[3..6]));
    let rd = mat_vec(&dcm(e), v);
    let evd = scale(0.5, add(scale(e[0], w), cross(ev, w)));
    let mut out = Vec::with_capacity(y.len());
    out.extend_from_slice(&rd);
    out.push(-0.5 * dot3(ev, w));
    out.extend_from_slice(&evd);
    out.extend_from_slice(&x[6..]);
    out
}

/// `T + V`: `T = ½ Σ m |v_P|² + ½ Σ jp (axis·Ω)² + Σ_hub (½ m |V + ω×c|² + ½ ωᵀJω)`,
/// `V = ½ qᵀKq` (gravity is a load here, not a potential).
pub fn energy(body: &SpatialBody, y: &[f64], x: &[f64]) -> f64 {
    body.check(y, Some(x), None);
    let q = &y[7..];
    let (v, w, p) = (v3(&x[0..3]), v3(&x[3..6]), &x[6..]);
    let mut t = 0.0;
    for pt in &body.points {
        let vp = point_velocity(pt, q, v, w, p);
        t += 0.5 * pt.mass * dot3(vp, vp);
    }
    for re in &body.rotary {
        let spin = dot3(re.axis, w) + dot(&re.psi, p);
        t += 0.5 * re.jp * spin * spin;
    }
    for h in &body.rigid {
        let vc = add(v, cross(w, h.center));
        t += 0.5 * h.mass * dot3(vc, vc) + 0.5 * dot3(w, mat_vec(&h.inertia, w));
    }
    let vpot: f64 = (0..body.n()).map(|i| 0.5 * q[i] * dot(&body.k[i], q)).sum();
    t + vpot
}

fn point_velocity(pt: &MassPoint, q: &[f64], v: V3, w: V3, p: &[f64]) -> V3 {
    let s = add(pt.s0, combine(&pt.modes, q));
    add(add(v, cross(w, s)), combine(&pt.modes, p))
}

/// Inertial linear momentum `C (Σ m v_P + Σ_hub m (V + ω×c))`.
pub fn linear_momentum(body: &SpatialBody, y: &[f64], x: &[f64]) -> V3 {
    body.check(y, Some(x), None);
    let q = &y[7..];
    let (v, w, p) = (v3(&x[0..3]), v3(&x[3..6]), &x[6..]);
    let mut pb = [0.0; 3];
    for pt in &body.points {
        pb = add(pb, scale(pt.mass, point_velocity(pt, q, v, w, p)));
    }
    for h in &body.rigid {
        pb = add(pb, scale(h.mass, add(v, cross(w, h.center))));
    }
    mat_vec(&dcm(quat(y)), pb)
}

/// Angular momentum about the inertial origin:
/// `Σ m (R + C s) × C v_P + Σ_hub m (R + C c) × C (V + ω×c) + C (Σ_hub J ω + Σ jp (axis·Ω) axis)`.
pub fn angular_momentum(body: &SpatialBody, y: &[f64], x: &[f64]) -> V3 {
    body.check(y, Some(x), None);
    let q = &y[7..];
    let r0 = v3(&y[0..3]);
    let c = dcm(quat(y));
    let (v, w, p) = (v3(&x[0..3]), v3(&x[3..6]), &x[6..]);
    let mut h = [0.0; 3];
    let mut own = [0.0; 3];
    for pt in &body.points {
        let s = add(pt.s0, combine(&pt.modes, q));
        let rp = add(r0, mat_vec(&c, s));
        let vp = mat_vec(&c, point_velocity(pt, q, v, w, p));
        h = add(h, scale(pt.mass, cross(rp, vp)));
    }
    for re in &body.rotary {
        let spin = dot3(re.axis, w) + dot(&re.psi, p);
        own = add(own, scale(re.jp * spin, re.axis));
    }
    for hub in &body.rigid {
        let rp = add(r0, mat_vec(&c, hub.center));
        let vp = mat_vec(&c, add(v, cross(w, hub.center)));
        h = add(h, scale(hub.mass, cross(rp, vp)));
        own = add(own, mat_vec(&hub.inertia, w));
    }
    add(h, mat_vec(&c, own))
}

/// `ω̇` of a torque-free rigid body: `J⁻¹ (−ω × Jω)` (`J` about a fixed point or the centre).
/// Non-finite if `J` is singular.
pub fn euler_rigid_rates(inertia: M3, w: V3) -> V3 {
    let j = nalgebra::Matrix3::from_fn(|a, b| inertia[a][b]);
    let rhs = cross(mat_vec(&inertia, w), w);
    match j
        .lu()
        .solve(&nalgebra::Vector3::new(rhs[0], rhs[1], rhs[2]))
    {
        Some(s) => [s[0], s[1], s[2]],
        None => [f64::NAN; 3],
    }
}

/// Body-frame `ω(t)` of a torque-free axisymmetric body, `J = diag(i_t, i_t, i_a)`, from
/// `w0`: `ω_z` is constant and the transverse part turns about `+z` at
/// `λ = (i_a − i_t)/i_t · ω_z` (from `i_t ω̇_x = −(i_a − i_t) ω_z ω_y`,
/// `i_t ω̇_y = (i_a − i_t) ω_z ω_x`).
pub fn axisymmetric_precession(i_t: f64, i_a: f64, w0: V3, t: f64) -> V3 {
    let lam = (i_a - i_t) / i_t * w0[2];
    let (s, c) = (lam * t).sin_cos();
    [w0[0] * c - w0[1] * s, w0[0] * s + w0[1] * c, w0[2]]
}

/// theory §6.3: growth rate of a small perturbation of steady spin `w2` about principal axis 2,
/// `λ = |w2| √((i2 − i1)(i3 − i2)/(i1 i3))`; 0 when axis 2 is the minor or major axis
/// (the linearised motion is then oscillatory).
pub fn intermediate_axis_growth(i1: f64, i2: f64, i3: f64, w2: f64) -> f64 {
    let r = (i2 - i1) * (i3 - i2) / (i1 * i3);
    if r > 0.0 { w2.abs() * r.sqrt() } else { 0.0 }
}

#[cfg(test)]
mod tests;
