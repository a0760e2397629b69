//! Prescribed rigid motion (theory §3.5): a scene drives some rigid coordinates by a law of time
//! (a hub spun up by a motor, a base held fixed) instead of loading them.
//!
//! The equations of the remaining coordinates are the generated model's rows of the free
//! quasi-velocities, with the prescribed velocities and accelerations substituted: they enter
//! like loads, `M_FF ẋ_F = f_F − M_FP ẋ_P`. The rows of the prescribed quasi-velocities,
//! evaluated along the solution, are the generalised reactions the drive supplies,
//! `H_P = (M ẋ − f)_P` (the applied loads are in `f`, so this is the drive alone). The mask is
//! a scene's choice made at run time, so the partition is done here on the generated `M` and
//! `f` (one code path for every subset), with the masked mass matrix factorised like the
//! full one.
//!
//! In the perturbation method the prescribed motion is zero order (theory §3.5): its rows of the
//! zero-order equations are replaced by the law, the first-order perturbations of the
//! prescribed coordinates are zero, and only the free rows of the first-order equations
//! remain.
//!
//! Planar bodies: the hub angle `θ` (quasi-velocity `ω`, index 2) and the position `R` as a
//! pair (`Vx`, `Vy`, indices 0 and 1). A single inertial component of `R` is not a subset of
//! the body-frame quasi-velocities (it constrains `c Vx − s Vy`) and is refused by the scene.

use crate::driver::check_finite;
use crate::linalg::Factorization;
use crate::loads::Loads;
use crate::model::{FirstOrderModel, FullModel, OperatingPoint, PerturbationParts, ZeroOrderModel};
use crate::ode::{OdeSystem, RhsError};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A law for the hub angle `θ(t)`, from the scene's initial angle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum AngleLaw {
    /// Held at the initial angle.
    Fixed,
    /// Constant rate `ω = rate` from `t = 0`.
    Spin {
        /// rad/s.
        rate: f64,
    },
    /// The spin-up of Kane, Ryan and Banerjee (1987): from rest to `rate` over `ramp` by
    /// `ω(t) = (Ω_s/T_s)(t − (T_s/2π) sin(2πt/T_s))`, then held at `Ω_s`. Its acceleration
    /// `(Ω_s/T_s)(1 − cos(2πt/T_s))` starts and ends at zero.
    SpinUp {
        /// `Ω_s`, rad/s.
        rate: f64,
        /// `T_s`, s.
        ramp: f64,
    },
}

impl AngleLaw {
    /// `(θ − θ(0), θ̇, θ̈)` at `t`.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            Self::Fixed => (0.0, 0.0, 0.0),
            Self::Spin { rate } => (rate * t, rate, 0.0),
            Self::SpinUp { rate, ramp } => {
                if t >= ramp {
                    (0.5 * rate * ramp + rate * (t - ramp), rate, 0.0)
                } else {
                    let k = rate / ramp;
                    let w = 2.0 * PI / ramp;
                    let angle = k * (0.5 * t * t + ((w * t).cos() - 1.0) / (w * w));
                    (
                        angle,
                        k * (t - (w * t).sin() / w),
                        k * (1.0 - (w * t).cos()),
                    )
                }
            }
        }
    }

    /// Times where the law's acceleration has a kink (integrators end a step there).
    pub fn breakpoints(&self) -> Vec<f64> {
        match *self {
            Self::SpinUp { ramp, .. } => vec![ramp],
            Self::Fixed | Self::Spin { .. } => Vec::new(),
        }
    }
}

/// A law for the position `R(t)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PositionLaw {
    /// Held at the initial position (`V = 0`).
    Fixed,
}

/// The scene's `[prescribed]` table: which rigid coordinates follow a law.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prescription {
    /// The hub angle.
    #[serde(default)]
    pub theta: Option<AngleLaw>,
    /// The position, both components.
    #[serde(default)]
    pub r: Option<PositionLaw>,
}

/// Planar rigid indices: `Vx`, `Vy` (and `Rx`, `Ry`) are 0 and 1, `ω` (and `θ`) is 2.
const THETA: usize = 2;

/// The prescribed part of the rigid motion at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Driven {
    /// Which of the three rigid indices are prescribed.
    mask: [bool; 3],
    /// Coordinates, velocities and accelerations of the prescribed indices (others unused).
    y: [f64; 3],
    x: [f64; 3],
    xdot: [f64; 3],
}

impl Prescription {
    /// Whether anything is prescribed.
    pub fn is_active(&self) -> bool {
        self.theta.is_some() || self.r.is_some()
    }

    /// Which rigid quasi-velocities (planar: `Vx`, `Vy`, `ω`) are prescribed.
    pub fn mask(&self) -> [bool; 3] {
        let r = self.r.is_some();
        [r, r, self.theta.is_some()]
    }

    /// Times where a law's acceleration has a kink.
    pub fn breakpoints(&self) -> Vec<f64> {
        self.theta.map(|l| l.breakpoints()).unwrap_or_default()
    }

    /// The law at `t` from the initial rigid coordinates `r0 = (Rx, Ry, θ)`.
    fn at(&self, t: f64, r0: [f64; 3]) -> Driven {
        let mut d = Driven {
            mask: self.mask(),
            y: r0,
            x: [0.0; 3],
            xdot: [0.0; 3],
        };
        if let Some(law) = self.theta {
            let (angle, rate, acc) = law.at(t);
            d.y[THETA] = r0[THETA] + angle;
            d.x[THETA] = rate;
            d.xdot[THETA] = acc;
        }
        d
    }

    /// The initial rigid state `(y, x)` with the prescribed entries set to the law at `t = 0`;
    /// returns what the scene gave that the law overrides (for a warning).
    pub fn apply_initial(&self, y: &mut [f64], x: &mut [f64]) -> Vec<String> {
        let r0 = [y[0], y[1], y[2]];
        let d = self.at(0.0, r0);
        let names = ["Vx", "Vy", "omega"];
        let mut overridden = Vec::new();
        for k in 0..3 {
            if d.mask[k] {
                if x[k] != d.x[k] {
                    overridden.push(format!(
                        "initial {} = {} is overridden by the prescribed law ({} at t = 0)",
                        names[k], x[k], d.x[k]
                    ));
                }
                y[k] = d.y[k];
                x[k] = d.x[k];
            }
        }
        overridden
    }
}

/// `M'` with the prescribed rows and columns replaced by the identity: `M_FF` stays, so `M'` is
/// symmetric positive definite whenever `M` is.
fn masked<const N: usize>(m: &SMatrix<f64, N, N>, mask: &[bool; 3]) -> SMatrix<f64, N, N> {
    let mut out = *m;
    for (k, &p) in mask.iter().enumerate() {
        if p {
            out.row_mut(k).fill(0.0);
            out.column_mut(k).fill(0.0);
            out[(k, k)] = 1.0;
        }
    }
    out
}

/// Right-hand side of the masked system: `f_F − M_FP a_P` in the free rows, `a_P` in the
/// prescribed ones.
fn masked_rhs<const N: usize>(m: &SMatrix<f64, N, N>, f: &mut SVector<f64, N>, d: &Driven) {
    for (k, &p) in d.mask.iter().enumerate() {
        if p {
            for r in 0..N {
                f[r] -= m[(r, k)] * d.xdot[k];
            }
        }
    }
    for (k, &p) in d.mask.iter().enumerate() {
        if p {
            f[k] = d.xdot[k];
        }
    }
}

fn overwrite<const NY: usize, const NX: usize>(
    y: &mut SVector<f64, NY>,
    x: &mut SVector<f64, NX>,
    d: &Driven,
) {
    for k in 0..3 {
        if d.mask[k] {
            y[k] = d.y[k];
            x[k] = d.x[k];
        }
    }
}

/// The full model with prescribed rigid motion, state `z = [y; x]` of the full size (the
/// prescribed entries follow the law; the state's own copies are overwritten at every
/// evaluation and in [`PrescribedFullOde::observed`]).
pub struct PrescribedFullOde<M, L, const NY: usize, const NX: usize, const N: usize> {
    model: M,
    loads: L,
    law: Prescription,
    r0: [f64; 3],
    u: Vec<f64>,
    factorizations: usize,
}

impl<M, L, const NY: usize, const NX: usize, const N: usize> PrescribedFullOde<M, L, NY, NX, N>
where
    M: FullModel<NY, NX>,
    L: Loads,
{
    /// `r0`: the initial rigid coordinates `(Rx, Ry, θ)` the laws start from.
    pub fn new(model: M, loads: L, law: Prescription, r0: [f64; 3]) -> Self {
        let u = vec![0.0; loads.len()];
        Self {
            model,
            loads,
            law,
            r0,
            u,
            factorizations: 0,
        }
    }

    /// `(ẋ, M, f)` at `(t, y, x)` (with the law already substituted).
    #[allow(clippy::type_complexity)]
    fn accelerations(
        &mut self,
        t: f64,
        y: &SVector<f64, NY>,
        x: &SVector<f64, NX>,
    ) -> Result<(SVector<f64, NX>, SMatrix<f64, NX, NX>, SVector<f64, NX>), RhsError> {
        self.loads.eval_into(t, &mut self.u);
        let d = self.law.at(t, self.r0);
        let mut m = SMatrix::<f64, NX, NX>::zeros();
        let mut f = SVector::<f64, NX>::zeros();
        self.model.mass_matrix(y, &mut m);
        self.model.forcing(y, x, &self.u, &mut f);
        let applied = f;
        let mut xdot = f;
        masked_rhs(&m, &mut xdot, &d);
        self.factorizations += 1;
        let solved = Factorization::symmetric(masked(&m, &d.mask))
            .is_some_and(|fac| fac.solve_mut(&mut xdot));
        if !solved {
            check_finite(y, "state")?;
            check_finite(x, "state")?;
            return Err(RhsError::SingularMassMatrix);
        }
        Ok((xdot, m, applied))
    }

    /// The state at `t` with the prescribed entries set to the law, and the generalised
    /// reactions `(M ẋ − f)` of the prescribed quasi-velocities (zero where free).
    #[allow(clippy::type_complexity)]
    pub fn observed(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
    ) -> Result<(SVector<f64, NY>, SVector<f64, NX>, [f64; 3]), RhsError> {
        let (mut y, mut x) = crate::driver::FullOde::<M, L, NY, NX, N>::parts(z);
        let d = self.law.at(t, self.r0);
        overwrite(&mut y, &mut x, &d);
        let (xdot, m, f) = self.accelerations(t, &y, &x)?;
        let r = m * xdot - f;
        let mut reactions = [0.0; 3];
        for k in 0..3 {
            if d.mask[k] {
                reactions[k] = r[k];
            }
        }
        Ok((y, x, reactions))
    }
}

/// The loads' breakpoints and the law's, merged.
fn breakpoints(loads: &impl Loads, law: &Prescription) -> Vec<f64> {
    let mut b = loads.breakpoints();
    b.extend(law.breakpoints());
    b.sort_by(f64::total_cmp);
    b.dedup();
    b
}

impl<M, L, const NY: usize, const NX: usize, const N: usize> OdeSystem<N>
    for PrescribedFullOde<M, L, NY, NX, N>
where
    M: FullModel<NY, NX>,
    L: Loads,
{
    fn rhs(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        dz: &mut SVector<f64, N>,
    ) -> Result<(), RhsError> {
        let (mut y, mut x) = crate::driver::FullOde::<M, L, NY, NX, N>::parts(z);
        let d = self.law.at(t, self.r0);
        overwrite(&mut y, &mut x, &d);
        let mut ydot = SVector::<f64, NY>::zeros();
        self.model.kinematics(&y, &x, &mut ydot);
        let (xdot, _, _) = self.accelerations(t, &y, &x)?;
        dz.fixed_rows_mut::<NY>(0).copy_from(&ydot);
        dz.fixed_rows_mut::<NX>(NY).copy_from(&xdot);
        check_finite(dz, "ż")?;
        Ok(())
    }

    fn factorizations(&self) -> usize {
        self.factorizations
    }

    fn breakpoints(&self) -> Vec<f64> {
        breakpoints(&self.loads, &self.law)
    }

    /// [`FullModel::project`] on `y` (the prescribed entries are overwritten by the law at
    /// every evaluation anyway).
    fn project(&mut self, z: &mut SVector<f64, N>) -> f64 {
        crate::driver::project_rows::<NY, N>(z, 0, |y| self.model.project(y))
    }
}

/// The perturbation model with prescribed rigid motion, state `[y0; x0; y1; x1]`: the zero
/// order follows the law in the prescribed rows, the first-order perturbations of the
/// prescribed coordinates stay zero.
pub struct PrescribedPerturbationOde<
    B,
    L,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const N: usize,
> {
    body: B,
    loads: L,
    law: Prescription,
    r0: [f64; 3],
    u: Vec<f64>,
    m0r: SMatrix<f64, NX0, NX0>,
    m0r_masked: Factorization<NX0>,
    m1: SMatrix<f64, NX1, NX1>,
    m1_masked: Factorization<NX1>,
}

/// What one evaluation of the prescribed perturbation model yields.
pub struct PerturbationEval<const NY0: usize, const NX0: usize, const NY1: usize, const NX1: usize>
{
    /// The state with the law substituted.
    pub state: PerturbationParts<NY0, NX0, NY1, NX1>,
    /// Its rates.
    pub rates: PerturbationParts<NY0, NX0, NY1, NX1>,
    /// Generalised reactions of the prescribed quasi-velocities, zero plus first order.
    pub reactions: [f64; 3],
}

impl<B, L, const NY0: usize, const NX0: usize, const NY1: usize, const NX1: usize, const N: usize>
    PrescribedPerturbationOde<B, L, NY0, NX0, NY1, NX1, N>
where
    B: ZeroOrderModel<NY0, NX0> + FirstOrderModel<NY0, NX0, NY1, NX1>,
    L: Loads,
{
    /// `None` if a masked mass matrix is singular (the body's `M0r` or `M̂0` is).
    pub fn new(body: B, loads: L, law: Prescription, r0: [f64; 3]) -> Option<Self> {
        let mut m0r = SMatrix::<f64, NX0, NX0>::zeros();
        ZeroOrderModel::mass_matrix(&body, &mut m0r);
        let mut m1 = SMatrix::<f64, NX1, NX1>::zeros();
        FirstOrderModel::mass_matrix(&body, &mut m1);
        let mask = law.mask();
        let m0r_masked = Factorization::symmetric(masked(&m0r, &mask))?;
        let m1_masked = Factorization::symmetric(masked(&m1, &mask))?;
        let u = vec![0.0; loads.len()];
        Some(Self {
            body,
            loads,
            law,
            r0,
            u,
            m0r,
            m0r_masked,
            m1,
            m1_masked,
        })
    }

    /// The frozen-coefficient first-order matrix `A` at the zero-order state `(y0, x0, ẋ0)` at
    /// `t` (theory §6.1's spectral monitor), with the masked `M̂0`: its free rows are those of the
    /// prescribed system; the prescribed coordinates' rows and columns are to be left out.
    pub fn frozen_matrix(
        &mut self,
        t: f64,
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
        xdot0: &SVector<f64, NX0>,
    ) -> Option<nalgebra::DMatrix<f64>> {
        self.loads.eval_into(t, &mut self.u);
        let at = OperatingPoint {
            t,
            y0,
            x0,
            xdot0,
            u: &self.u,
        };
        crate::spectral::first_order_matrix(&self.body, &self.m1_masked, &at)
    }

    /// What each first-order entry is, for the spectral monitor (rigid entries first, weights
    /// from `M̂0`'s diagonal).
    pub fn layout(&self, n_modes: usize) -> crate::spectral::Layout {
        let dense = nalgebra::DMatrix::from_column_slice(NX1, NX1, self.m1.as_slice());
        crate::spectral::Layout::matched(NX1 - n_modes, &dense)
    }

    /// The state `[y0; x0; y1; x1]`.
    pub fn state(parts: &PerturbationParts<NY0, NX0, NY1, NX1>) -> SVector<f64, N> {
        let mut z = SVector::<f64, N>::zeros();
        z.fixed_rows_mut::<NY0>(0).copy_from(&parts.0);
        z.fixed_rows_mut::<NX0>(NY0).copy_from(&parts.1);
        z.fixed_rows_mut::<NY1>(NY0 + NX0).copy_from(&parts.2);
        z.fixed_rows_mut::<NX1>(NY0 + NX0 + NY1).copy_from(&parts.3);
        z
    }

    /// Evaluates the model at `(t, z)`: the state with the law substituted, the rates and,
    /// `with_reactions`, the reactions (zero otherwise: the integrator's evaluations skip them).
    pub fn eval(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        with_reactions: bool,
    ) -> Result<PerturbationEval<NY0, NX0, NY1, NX1>, RhsError> {
        let mut y0 = z.fixed_rows::<NY0>(0).into_owned();
        let mut x0 = z.fixed_rows::<NX0>(NY0).into_owned();
        let mut y1 = z.fixed_rows::<NY1>(NY0 + NX0).into_owned();
        let mut x1 = z.fixed_rows::<NX1>(NY0 + NX0 + NY1).into_owned();
        let d = self.law.at(t, self.r0);
        overwrite(&mut y0, &mut x0, &d);
        for k in 0..3 {
            if d.mask[k] {
                y1[k] = 0.0;
                x1[k] = 0.0;
            }
        }
        self.loads.eval_into(t, &mut self.u);

        // Zero order: free rigid rows solved, prescribed rows from the law.
        let mut f0 = SVector::<f64, NX0>::zeros();
        ZeroOrderModel::forcing(&self.body, &y0, &x0, &self.u, &mut f0);
        let applied0 = f0;
        let mut xdot0 = f0;
        masked_rhs(&self.m0r, &mut xdot0, &d);
        if !self.m0r_masked.solve_mut(&mut xdot0) {
            return Err(RhsError::SingularMassMatrix);
        }
        let mut ydot0 = SVector::<f64, NY0>::zeros();
        ZeroOrderModel::kinematics(&self.body, &y0, &x0, &mut ydot0);

        // First order: M̂0 ẋ1 = d − D x1 − K̂ y1 in the free rows.
        let at = OperatingPoint {
            t,
            y0: &y0,
            x0: &x0,
            xdot0: &xdot0,
            u: &self.u,
        };
        let mut damping = SMatrix::<f64, NX1, NX1>::zeros();
        let mut stiffness = SMatrix::<f64, NX1, NY1>::zeros();
        let mut forcing = SVector::<f64, NX1>::zeros();
        self.body.damping(&at, &mut damping);
        self.body.stiffness(&at, &mut stiffness);
        FirstOrderModel::forcing(&self.body, &at, &mut forcing);
        let rhs1 = forcing - damping * x1 - stiffness * y1;
        let mut xdot1 = rhs1;
        for k in 0..3 {
            if d.mask[k] {
                xdot1[k] = 0.0;
            }
        }
        if !self.m1_masked.solve_mut(&mut xdot1) {
            return Err(RhsError::SingularMassMatrix);
        }
        let mut ydot1 = SVector::<f64, NY1>::zeros();
        FirstOrderModel::kinematics(&self.body, &at, &y1, &x1, &mut ydot1);
        for k in 0..3 {
            if d.mask[k] {
                ydot1[k] = 0.0;
            }
        }
        let mut reactions = [0.0; 3];
        if with_reactions {
            let r0 = self.m0r * xdot0 - applied0;
            let r1 = self.m1 * xdot1 - rhs1;
            for k in 0..3 {
                if d.mask[k] {
                    reactions[k] = r0[k] + r1[k];
                }
            }
        }
        Ok(PerturbationEval {
            state: (y0, x0, y1, x1),
            rates: (ydot0, xdot0, ydot1, xdot1),
            reactions,
        })
    }
}

impl<B, L, const NY0: usize, const NX0: usize, const NY1: usize, const NX1: usize, const N: usize>
    OdeSystem<N> for PrescribedPerturbationOde<B, L, NY0, NX0, NY1, NX1, N>
where
    B: ZeroOrderModel<NY0, NX0> + FirstOrderModel<NY0, NX0, NY1, NX1>,
    L: Loads,
{
    fn rhs(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        dz: &mut SVector<f64, N>,
    ) -> Result<(), RhsError> {
        let e = self.eval(t, z, false)?;
        *dz = Self::state(&e.rates);
        check_finite(dz, "ż")?;
        Ok(())
    }

    fn breakpoints(&self) -> Vec<f64> {
        breakpoints(&self.loads, &self.law)
    }

    /// [`ZeroOrderModel::project`] on `y0`.
    fn project(&mut self, z: &mut SVector<f64, N>) -> f64 {
        crate::driver::project_rows::<NY0, N>(z, 0, |y0| ZeroOrderModel::project(&self.body, y0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spin_up_law_is_consistent() {
        let law = AngleLaw::SpinUp {
            rate: 6.0,
            ramp: 15.0,
        };
        // Rate and acceleration are the derivatives of the angle (central differences).
        let h = 1e-5;
        for &t in &[0.3, 4.0, 7.5, 14.9, 15.0 + 2.0 * h, 18.0] {
            let (a, w, acc) = law.at(t);
            let (ap, wp, _) = law.at(t + h);
            let (am, wm, _) = law.at(t - h);
            assert!(((ap - am) / (2.0 * h) - w).abs() < 1e-8, "rate at {t}");
            assert!(
                ((wp - wm) / (2.0 * h) - acc).abs() < 1e-7,
                "acceleration at {t}"
            );
            assert!(a.is_finite());
        }
        // Continuous at the end of the ramp, where it holds Ω_s and θ = Ω_s T_s / 2.
        let (a, w, acc) = law.at(15.0);
        assert!((a - 45.0).abs() < 1e-12 && (w - 6.0).abs() < 1e-12 && acc.abs() < 1e-12);
        let (a, w, _) = law.at(15.0 - 1e-9);
        assert!((a - 45.0).abs() < 1e-7 && (w - 6.0).abs() < 1e-7);
        assert_eq!(law.at(0.0), (0.0, 0.0, 0.0));
    }
}
