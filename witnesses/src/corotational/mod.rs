//! An independent witness for the planar beam that shares no modal assumption: a
//! co-rotational finite-element cantilever (Crisfield 1991; Battini 2002, planar case) clamped
//! to a hub whose angle θ(t) is prescribed, integrated by the generalised-α scheme
//! (Chung & Hulbert 1993) with Newton iterations on the exact tangent.
//!
//! Why it is a witness: rotations and displacements of the nodes are exact (nothing is
//! linearised about a reference frame), only the strains are small. The centrifugal tension
//! and the geometric stiffening it causes (theory §6.1, `K_G`) come out of the element
//! kinematics by themselves, so the spin-up benchmark (Kane, Ryan & Banerjee 1987; Simo &
//! Vu-Quoc 1986) can be solved without the modal field (K1) whose missing `K_G` makes the
//! linear modal model diverge.
//!
//! # Model
//! * Nodes `0..=n` on the body x-axis, dofs (x, y, φ) in the inertial plane (m, m, rad).
//!   Node 0 is the root: x = y = 0, φ = θ(t); its dofs are eliminated (prescribed).
//! * Element: chord length `l`, chord angle `β`; local strains `u = l − l0` (axial) and
//!   `θ̄ᵢ = φᵢ − β` (nodal rotations relative to the chord, wrapped to (−π, π] so hub angles of
//!   many turns are fine). Local forces `N = EA u / l0`, `[M1, M2] = (2EI/l0)[2 1; 1 2][θ̄1, θ̄2]`
//!   (linear Euler–Bernoulli element in the co-rotated frame). Global force `f = Bᵀ f_l`,
//!   tangent `K = BᵀK_lB + N zzᵀ/l + (M1+M2)(rzᵀ + zrᵀ)/l²` (exact, Battini's planar form).
//! * Mass: constant in inertial coordinates, hence no gyroscopic or centrifugal inertia
//!   terms. Translations: the consistent mass of linear interpolation, `ρA l0/6 [2 1; 1 2]`
//!   per direction (exact kinetic energy of a linearly interpolated velocity field, invariant
//!   under rotation). The root's mass rows are dropped with its dofs: its translations are
//!   fixed and its rotary inertia couples to nothing, so θ̇, θ̈ enter only through the initial
//!   state (the hub torque is not computed).
//!   Rotations: a lumped rotary inertia `ρA l0³/420` per element end, a small numerical
//!   regularisation (1/35 of the chord's own `ρA l0³/12` per end), not the section's ρI
//!   (which the benchmark neglects). With 10 elements the first cantilever frequency is then
//!   within 0.1 % of Euler–Bernoulli (test `first_frequency_matches_euler_bernoulli`).
//!
//! # Scheme
//! Generalised-α with spectral radius `ρ∞` at infinite frequency (`ρ∞ = 1` is Newmark's
//! average acceleration: second order, no numerical dissipation). Each step solves
//! `M a_{n+1−αm} + (1 − αf) f_int(d_{n+1}) + αf f_int(d_n) = 0` (forces averaged) by Newton on the
//! exact tangent; converged when `‖r‖∞ ≤ 1e-9 (1 + ‖f_int‖∞)` (N) or, at the round-off floor
//! of the stiff axial forces, when the Newton step is below `1e-12 (L + ‖d‖∞)` (m); an error
//! after 30 iterations.
//!
//! Units: SI throughout (m, kg, s, N, rad).

use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use std::fmt;

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum FeError {
    /// Newton did not reach the tolerance within the iteration limit at time `t` (s).
    NewtonFailed {
        t: f64,
        iterations: usize,
        residual: f64,
    },
    /// A non-positive or non-finite parameter, step or mesh.
    InvalidInput(String),
}

impl fmt::Display for FeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FeError::NewtonFailed {
                t,
                iterations,
                residual,
            } => write!(
                f,
                "Newton failed at t = {t} s after {iterations} iterations (residual {residual:e} N)"
            ),
            FeError::InvalidInput(s) => write!(f, "invalid input: {s}"),
        }
    }
}

impl std::error::Error for FeError {}

/// A uniform planar cantilever discretised into `elements` co-rotational elements, root at
/// the origin, undeformed along the inertial x-axis.
#[derive(Clone, Debug)]
pub struct Beam {
    /// Length L (m).
    pub length: f64,
    /// Mass per length ρA (kg/m).
    pub rho_a: f64,
    /// Bending stiffness EI (N m²).
    pub ei: f64,
    /// Axial stiffness EA (N).
    pub ea: f64,
    /// Number of elements.
    pub elements: usize,
}

/// Local forces and the rigid chord data of one element, shared by force, tangent, energy.
struct Local {
    c: f64,
    s: f64,
    l: f64,
    u: f64,
    t1: f64,
    t2: f64,
}

fn wrap(a: f64) -> f64 {
    a.sin().atan2(a.cos())
}

impl Beam {
    fn check(&self) -> Result<(), FeError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(self.length) && ok(self.rho_a) && ok(self.ei) && ok(self.ea)) || self.elements == 0
        {
            return Err(FeError::InvalidInput(format!("{self:?}")));
        }
        Ok(())
    }

    fn le(&self) -> f64 {
        self.length / self.elements as f64
    }

    /// Number of free dofs, `3 n` (the root's three are prescribed).
    pub fn dofs(&self) -> usize {
        3 * self.elements
    }

    /// Undeformed free dofs: node i at (i l0, 0), rotation 0.
    pub fn reference(&self) -> DVector<f64> {
        let mut d = DVector::zeros(self.dofs());
        for i in 1..=self.elements {
            d[3 * (i - 1)] = i as f64 * self.le();
        }
        d
    }

    /// Mass matrix of the free dofs (module docs), kg and kg m².
    pub fn mass(&self) -> DMatrix<f64> {
        let (n, le) = (self.dofs(), self.le());
        let mut m = DMatrix::zeros(n, n);
        let (diag, off, rot) = (self.rho_a * le / 3.0, self.rho_a * le / 6.0, {
            self.rho_a * le.powi(3) / 420.0
        });
        for e in 0..self.elements {
            // Element e joins node e and e+1; free index of node k ≥ 1 is 3(k−1).
            for (a, b) in [(e, e), (e + 1, e + 1), (e, e + 1), (e + 1, e)] {
                if a == 0 || b == 0 {
                    continue;
                }
                let v = if a == b { diag } else { off };
                for k in 0..2 {
                    m[(3 * (a - 1) + k, 3 * (b - 1) + k)] += v;
                }
                if a == b {
                    m[(3 * (a - 1) + 2, 3 * (a - 1) + 2)] += rot;
                }
            }
        }
        m
    }

    /// Node k's (x, y, φ) from the free dofs and the root angle.
    fn node(&self, d: &DVector<f64>, theta: f64, k: usize) -> [f64; 3] {
        if k == 0 {
            [0.0, 0.0, theta]
        } else {
            [d[3 * (k - 1)], d[3 * (k - 1) + 1], d[3 * (k - 1) + 2]]
        }
    }

    fn local(&self, a: [f64; 3], b: [f64; 3]) -> Local {
        let l0 = self.le();
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy);
        let (c, s) = (dx / l, dy / l);
        let beta = dy.atan2(dx);
        Local {
            c,
            s,
            l,
            // (l² − l0²)/(l + l0): no cancellation for tiny strains.
            u: (dx * dx + dy * dy - l0 * l0) / (l + l0),
            t1: wrap(a[2] - beta),
            t2: wrap(b[2] - beta),
        }
    }

    /// Internal force (N, N m) and, if `tangent`, its exact Jacobian, on the free dofs, for
    /// free dofs `d` and root angle `theta`.
    pub fn internal(
        &self,
        d: &DVector<f64>,
        theta: f64,
        tangent: bool,
    ) -> (DVector<f64>, Option<DMatrix<f64>>) {
        let n = self.dofs();
        let l0 = self.le();
        let (ka, kb) = (self.ea / l0, 2.0 * self.ei / l0);
        let mut f = DVector::zeros(n);
        let mut k = tangent.then(|| DMatrix::zeros(n, n));
        for e in 0..self.elements {
            let lc = self.local(self.node(d, theta, e), self.node(d, theta, e + 1));
            let (c, s, l) = (lc.c, lc.s, lc.l);
            let nf = ka * lc.u;
            let m1 = kb * (2.0 * lc.t1 + lc.t2);
            let m2 = kb * (lc.t1 + 2.0 * lc.t2);
            let r = [-c, -s, 0.0, c, s, 0.0];
            let z = [s, -c, 0.0, -s, c, 0.0];
            // B rows: r; −z/l + e3; −z/l + e6.
            let mut b = [[0.0; 6]; 3];
            for j in 0..6 {
                b[0][j] = r[j];
                b[1][j] = -z[j] / l;
                b[2][j] = -z[j] / l;
            }
            b[1][2] += 1.0;
            b[2][5] += 1.0;
            let fl = [nf, m1, m2];
            let kl = [[ka, 0.0, 0.0], [0.0, 2.0 * kb, kb], [0.0, kb, 2.0 * kb]];
            // Global index of local dof j, None for the root.
            let idx = |j: usize| {
                let node = e + j / 3;
                (node > 0).then(|| 3 * (node - 1) + j % 3)
            };
            for i in 0..6 {
                let Some(gi) = idx(i) else { continue };
                f[gi] += (0..3).map(|a| b[a][i] * fl[a]).sum::<f64>();
                if let Some(k) = k.as_mut() {
                    for j in 0..6 {
                        let Some(gj) = idx(j) else { continue };
                        let mut v = nf * z[i] * z[j] / l
                            + (m1 + m2) * (r[i] * z[j] + z[i] * r[j]) / (l * l);
                        for a in 0..3 {
                            for bb in 0..3 {
                                v += b[a][i] * kl[a][bb] * b[bb][j];
                            }
                        }
                        k[(gi, gj)] += v;
                    }
                }
            }
        }
        (f, k)
    }

    /// Strain energy (J).
    pub fn strain_energy(&self, d: &DVector<f64>, theta: f64) -> f64 {
        let l0 = self.le();
        (0..self.elements)
            .map(|e| {
                let lc = self.local(self.node(d, theta, e), self.node(d, theta, e + 1));
                0.5 * self.ea / l0 * lc.u * lc.u
                    + self.ei / l0 * 2.0 * (lc.t1 * lc.t1 + lc.t1 * lc.t2 + lc.t2 * lc.t2)
            })
            .sum()
    }

    /// Tip position in the hub frame rotated by `theta`: (axial x, transverse y) (m).
    pub fn tip_in_hub_frame(&self, d: &DVector<f64>, theta: f64) -> (f64, f64) {
        let [x, y, _] = self.node(d, theta, self.elements);
        let (c, s) = (theta.cos(), theta.sin());
        (c * x + s * y, -s * x + c * y)
    }
}

/// One state of a run: time (s), free dofs, their rates, root angle (rad).
#[derive(Clone, Debug)]
pub struct State {
    pub t: f64,
    pub d: DVector<f64>,
    pub v: DVector<f64>,
    pub theta: f64,
}

/// Generalised-α integration of the beam with prescribed root angle `theta(t)` (rad) from
/// `(d0, v0)` at t = 0, step `dt` (s) up to `t_end`. `observe` sees every accepted state,
/// the initial one included.
#[allow(clippy::too_many_arguments)]
pub fn integrate(
    beam: &Beam,
    theta: &dyn Fn(f64) -> f64,
    d0: DVector<f64>,
    v0: DVector<f64>,
    dt: f64,
    t_end: f64,
    rho_inf: f64,
    observe: &mut dyn FnMut(&State),
) -> Result<(), FeError> {
    beam.check()?;
    if !(dt.is_finite() && dt > 0.0 && t_end.is_finite() && (0.0..=1.0).contains(&rho_inf)) {
        return Err(FeError::InvalidInput(format!(
            "dt = {dt}, t_end = {t_end}, rho_inf = {rho_inf}"
        )));
    }
    let am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
    let af = rho_inf / (rho_inf + 1.0);
    let gamma = 0.5 - am + af;
    let beta = 0.25 * (1.0 - am + af).powi(2);
    let m = beam.mass();
    let chol_m = m
        .clone()
        .cholesky()
        .ok_or_else(|| FeError::InvalidInput("mass not positive definite".into()))?;
    let mut st = State {
        t: 0.0,
        theta: theta(0.0),
        d: d0,
        v: v0,
    };
    let (mut f_old, _) = beam.internal(&st.d, st.theta, false);
    let mut a = -chol_m.solve(&f_old);
    observe(&st);
    let steps = (t_end / dt - 1e-9).ceil().max(0.0) as usize;
    for step in 1..=steps {
        let t1 = step as f64 * dt;
        let th1 = theta(t1);
        let pred = &st.d + &st.v * dt + &a * (dt * dt * (0.5 - beta));
        let mut d = st.d.clone() + &st.v * dt + &a * (dt * dt * 0.5);
        let mut converged = false;
        let mut res = f64::INFINITY;
        for it in 0..30 {
            let a1 = (&d - &pred) / (beta * dt * dt);
            let (f1, k1) = beam.internal(&d, th1, true);
            let r = &m * (&a1 * (1.0 - am) + &a * am) + &f1 * (1.0 - af) + &f_old * af;
            res = r.amax();
            if res <= 1e-9 * (1.0 + f1.amax()) {
                converged = true;
                break;
            }
            let jac = &m * ((1.0 - am) / (beta * dt * dt)) + k1.unwrap() * (1.0 - af);
            let delta = jac.lu().solve(&r).ok_or(FeError::NewtonFailed {
                t: t1,
                iterations: it,
                residual: res,
            })?;
            d -= &delta;
            // Near the round-off floor of the axial forces (EA/l0 times the last bit of a
            // coordinate) the residual cannot fall further; a vanishing Newton step is then
            // convergence.
            if delta.amax() <= 1e-12 * (beam.length + d.amax()) {
                converged = true;
                break;
            }
        }
        if !converged || !res.is_finite() {
            return Err(FeError::NewtonFailed {
                t: t1,
                iterations: 30,
                residual: res,
            });
        }
        let a1 = (&d - &pred) / (beta * dt * dt);
        st.v += (&a * (1.0 - gamma) + &a1 * gamma) * dt;
        st.d = d;
        st.t = t1;
        st.theta = th1;
        a = a1;
        f_old = beam.internal(&st.d, st.theta, false).0;
        observe(&st);
    }
    Ok(())
}

/// The spin-up benchmark (Kane, Ryan & Banerjee 1987; Simo & Vu-Quoc 1986): the hub angle
/// rises smoothly to the rate `omega_s` in `t_s`, then spins at constant rate.
#[derive(Clone, Debug, PartialEq)]
pub struct SpinUp {
    /// Length L (m).
    pub length: f64,
    /// Mass per length ρA (kg/m).
    pub rho_a: f64,
    /// Bending stiffness EI (N m²).
    pub ei: f64,
    /// Axial stiffness EA (N).
    pub ea: f64,
    /// Final spin rate Ω_s (rad/s).
    pub omega_s: f64,
    /// Spin-up time T_s (s).
    pub t_s: f64,
    /// Generalised-α spectral radius ρ∞ ∈ [0, 1]; 1 = average acceleration.
    pub rho_inf: f64,
}

/// One output sample: time (s), tip deflection perpendicular to the hub's x-axis (m, negative
/// when the tip lags), axial tip displacement along it (m, positive = stretched).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub tip_deflection: f64,
    pub tip_axial: f64,
}

impl SpinUp {
    /// The published data set: L = 10 m, ρA = 1.2 kg/m, EI = 1.4e4 N m², EA = 2.8e7 N,
    /// T_s = 15 s, with ρ∞ = 0.9: average acceleration (ρ∞ = 1) blows up in the unresolved
    /// axial modes on this problem (10 elements, dt = 0.01 s: Newton fails at t = 17.67,
    /// 13.50, 10.62 s for Ω_s = 4, 6, 10; see also the test
    /// `average_acceleration_blows_up_at_large_amplitude`). With dt = 0.002 s it survives and
    /// gives minima −0.4011, −0.5756, −0.8619 m, within 1 mm of ρ∞ = 0.9 at dt = 0.01 s; and
    /// below 1 the tip deflection barely depends on ρ∞ (Ω_s = 6: minimum −0.57590, −0.57595,
    /// −0.57607 m for ρ∞ = 0.9, 0.7, 0.5).
    pub fn kane_1987(omega_s: f64) -> Self {
        Self {
            length: 10.0,
            rho_a: 1.2,
            ei: 1.4e4,
            ea: 2.8e7,
            omega_s,
            t_s: 15.0,
            rho_inf: 0.9,
        }
    }

    /// Hub angle, rate and acceleration (rad, rad/s, rad/s²):
    /// `θ̇ = (Ω_s/T_s)(t − (T_s/2π) sin(2πt/T_s))` for `t < T_s`, `θ̇ = Ω_s` after, so
    /// `θ = (Ω_s/T_s)(t²/2 + (T_s/2π)²(cos(2πt/T_s) − 1))`, then `Ω_s(t − T_s/2)`. θ, θ̇ and θ̈
    /// are continuous at `T_s` (θ̈ = (Ω_s/T_s)(1 − cos(2πt/T_s)) → 0). The sine expression is
    /// the rate, not the angle: read as the angle it would jump from Ω_s to Ω_s T_s/2 at T_s.
    pub fn hub(&self, t: f64) -> (f64, f64, f64) {
        let (w, ts) = (self.omega_s, self.t_s);
        if t < ts {
            let p = 2.0 * PI / ts;
            (
                w / ts * (0.5 * t * t + (p * t).cos().mul_add(1.0, -1.0) / (p * p)),
                w / ts * (t - (p * t).sin() / p),
                w / ts * (1.0 - (p * t).cos()),
            )
        } else {
            (w * (t - 0.5 * ts), w, 0.0)
        }
    }

    fn beam(&self, elements: usize) -> Beam {
        Beam {
            length: self.length,
            rho_a: self.rho_a,
            ei: self.ei,
            ea: self.ea,
            elements,
        }
    }

    /// Run from rest (undeformed, θ = θ̇ = 0) to `t_end` with `elements` elements and step
    /// `dt` (s); samples every `output_interval` (s, rounded to a whole number of steps),
    /// starting at t = 0.
    pub fn simulate(
        &self,
        elements: usize,
        dt: f64,
        t_end: f64,
        output_interval: f64,
    ) -> Result<Vec<Sample>, FeError> {
        if !(output_interval.is_finite() && output_interval > 0.0 && self.t_s > 0.0) {
            return Err(FeError::InvalidInput(format!(
                "output_interval = {output_interval}, t_s = {}",
                self.t_s
            )));
        }
        let beam = self.beam(elements);
        let every = ((output_interval / dt).round() as usize).max(1);
        let mut out = Vec::new();
        let mut count = 0usize;
        integrate(
            &beam,
            &|t| self.hub(t).0,
            beam.reference(),
            DVector::zeros(beam.dofs()),
            dt,
            t_end,
            self.rho_inf,
            &mut |s| {
                if count.is_multiple_of(every) {
                    let (x, y) = beam.tip_in_hub_frame(&s.d, s.theta);
                    out.push(Sample {
                        t: s.t,
                        tip_deflection: y,
                        tip_axial: x - beam.length,
                    });
                }
                count += 1;
            },
        )?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests;
