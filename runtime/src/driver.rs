//! Adapters that turn models into [`OdeSystem`]s: the full model, the rigid (zero-order) model
//! alone, and the perturbation driver that advances zero and first order together
//! (theory §4.10).
//!
//! Stable Rust cannot write `{NY + NX}` in a type, so the state size `N` is a separate const
//! parameter; a compile-time assertion in each constructor rejects a wrong `N`.

use crate::linalg::Factorization;
use crate::loads::Loads;
use crate::model::{FirstOrderModel, FullModel, OperatingPoint, PerturbationParts, ZeroOrderModel};
use crate::ode::{OdeSystem, RhsError};
use nalgebra::{SMatrix, SVector};

/// A driver could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DriverError {
    /// A constant mass matrix (`M0r` or `M̂0`) is singular.
    #[error("constant mass matrix {which} is singular (check the body's admissible functions)")]
    SingularMassMatrix {
        /// Which matrix.
        which: &'static str,
    },
    /// The load set does not match the model.
    #[error("the model takes {expected} loads, the load set has {got}")]
    LoadCount {
        /// Loads the model declares.
        expected: usize,
        /// Loads given.
        got: usize,
    },
}

/// No entry is infinite or NaN. `|x| ≤ f64::MAX` is false for both; as a branch-free AND of
/// float comparisons it vectorises on baseline x86-64 (SSE2 has no 64-bit integer compare, so
/// an exponent-bits test did not: 131 instructions for 44 entries, this 103), and it runs on
/// every right-hand side.
fn all_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.as_slice()
        .iter()
        .fold(true, |ok, x| ok & (x.abs() <= f64::MAX))
}

pub(crate) fn check_finite<const N: usize>(
    v: &SVector<f64, N>,
    what: &'static str,
) -> Result<(), RhsError> {
    if all_finite(v) {
        Ok(())
    } else {
        Err(RhsError::NonFinite { what })
    }
}

pub(crate) fn check_loads<L: Loads>(
    loads: &L,
    expected: Option<usize>,
) -> Result<Vec<f64>, DriverError> {
    if let Some(expected) = expected
        && loads.len() != expected
    {
        return Err(DriverError::LoadCount {
            expected,
            got: loads.len(),
        });
    }
    Ok(vec![0.0; loads.len()])
}

/// The full model as an ODE with state `z = [y; x]`, `N = NY + NX`:
/// `ẏ = S(y) x`, `ẋ = M(y)⁻¹ f(y, x, u(t))`, with `M(y)` factorised (Cholesky, else LU) at every
/// evaluation, never inverted.
pub struct FullOde<M, L, const NY: usize, const NX: usize, const N: usize> {
    /// The model.
    pub model: M,
    /// The load profiles.
    pub loads: L,
    u: Vec<f64>,
    factorizations: usize,
}

impl<M, L, const NY: usize, const NX: usize, const N: usize> FullOde<M, L, NY, NX, N>
where
    M: FullModel<NY, NX>,
    L: Loads,
{
    const SIZE_OK: () = assert!(N == NY + NX, "FullOde: N must equal NY + NX");

    /// Wrap `model` with its loads. `n_loads`, if given, is the number of loads the model
    /// declares and is checked against `loads`.
    pub fn new(model: M, loads: L, n_loads: Option<usize>) -> Result<Self, DriverError> {
        let () = Self::SIZE_OK;
        let u = check_loads(&loads, n_loads)?;
        Ok(Self {
            model,
            loads,
            u,
            factorizations: 0,
        })
    }

    /// `z = [y; x]`.
    pub fn state(y: &SVector<f64, NY>, x: &SVector<f64, NX>) -> SVector<f64, N> {
        let mut z = SVector::<f64, N>::zeros();
        z.fixed_rows_mut::<NY>(0).copy_from(y);
        z.fixed_rows_mut::<NX>(NY).copy_from(x);
        z
    }

    /// `(y, x)` from `z`.
    pub fn parts(z: &SVector<f64, N>) -> (SVector<f64, NY>, SVector<f64, NX>) {
        (
            z.fixed_rows::<NY>(0).into_owned(),
            z.fixed_rows::<NX>(NY).into_owned(),
        )
    }

    /// Energy of the model at `z`.
    pub fn energy(&self, z: &SVector<f64, N>) -> f64 {
        let (y, x) = Self::parts(z);
        self.model.energy(&y, &x)
    }

    /// Momentum of the model at `z`.
    pub fn momentum(&self, z: &SVector<f64, N>) -> crate::Momentum {
        let (y, x) = Self::parts(z);
        self.model.momentum(&y, &x)
    }
}

impl<M, L, const NY: usize, const NX: usize, const N: usize> OdeSystem<N>
    for FullOde<M, L, NY, NX, N>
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
        let (y, x) = Self::parts(z);
        self.loads.eval_into(t, &mut self.u);
        let mut ydot = SVector::<f64, NY>::zeros();
        self.model.kinematics(&y, &x, &mut ydot);
        let mut f = SVector::<f64, NX>::zeros();
        match self.model.accelerations(&y, &x, &self.u, &mut f) {
            Some(true) => {}
            Some(false) => {
                // Cold path: tell an unstable step (a non-finite or overflowing state) from a
                // singular M.
                check_finite(z, "state")?;
                let mut m = SMatrix::<f64, NX, NX>::zeros();
                self.model.mass_matrix(&y, &mut m);
                // Entries whose squares overflow break any factorisation: that is the state
                // running away, not a singular body.
                if !m.norm_squared().is_finite() {
                    return Err(RhsError::NonFinite {
                        what: "M(y) or x (the state overflowed)",
                    });
                }
                return Err(RhsError::SingularMassMatrix);
            }
            None => {
                let mut m = SMatrix::<f64, NX, NX>::zeros();
                self.model.mass_matrix(&y, &mut m);
                self.model.forcing(&y, &x, &self.u, &mut f);
                self.factorizations += 1;
                let solved = Factorization::symmetric(m).is_some_and(|fac| fac.solve_mut(&mut f));
                if !solved {
                    check_finite(z, "state")?;
                    return Err(RhsError::SingularMassMatrix);
                }
            }
        }
        dz.fixed_rows_mut::<NY>(0).copy_from(&ydot);
        dz.fixed_rows_mut::<NX>(NY).copy_from(&f);
        // One pass over the result; only if it fails, say where (and whether the state was
        // already bad: an unstable step). A non-finite coordinate that no rate depends on
        // (a position) is caught by the integrator's check of each new state.
        if !all_finite(dz) {
            check_finite(z, "state")?;
            check_finite(&ydot, "ẏ")?;
            check_finite(&f, "ẋ")?;
        }
        Ok(())
    }

    /// The generated Jacobian (`crate::implicit::full_ode_jacobian`), not differences.
    fn jacobian(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        jac: &mut SMatrix<f64, N, N>,
    ) -> Result<bool, RhsError> {
        let mut dz = SVector::<f64, N>::zeros();
        self.rhs(t, z, &mut dz)?; // ẋ at z, and the loads at t into `self.u`
        self.factorizations += 1;
        crate::implicit::full_ode_jacobian::<M, NY, NX, N>(&self.model, z, &dz, &self.u, jac)
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.loads.breakpoints()
    }

    fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// [`FullModel::project`] on the coordinates `y`.
    fn project(&mut self, z: &mut SVector<f64, N>) -> f64 {
        project_rows::<NY, N>(z, 0, |y| self.model.project(y))
    }
}

/// `project` applied to the `K` rows of `z` from `start`, written back (unchanged rows are
/// written back as they were, so a projection that changes nothing changes no bit).
pub(crate) fn project_rows<const K: usize, const N: usize>(
    z: &mut SVector<f64, N>,
    start: usize,
    project: impl FnOnce(&mut SVector<f64, K>) -> f64,
) -> f64 {
    let mut y = z.fixed_rows::<K>(start).into_owned();
    let e = project(&mut y);
    z.fixed_rows_mut::<K>(start).copy_from(&y);
    e
}

/// The rigid (zero-order) model alone, state `[y0; x0]`, `N = NY0 + NX0`. `M0r` is
/// factorised once, at construction.
pub struct RigidOde<Z, L, const NY0: usize, const NX0: usize, const N: usize> {
    /// The model.
    pub zero: Z,
    /// The load profiles.
    pub loads: L,
    m0: Factorization<NX0>,
    u: Vec<f64>,
}

impl<Z, L, const NY0: usize, const NX0: usize, const N: usize> RigidOde<Z, L, NY0, NX0, N>
where
    Z: ZeroOrderModel<NY0, NX0>,
    L: Loads,
{
    const SIZE_OK: () = assert!(N == NY0 + NX0, "RigidOde: N must equal NY0 + NX0");

    /// Wrap `zero`, factorising `M0r`. `n_loads` as in [`FullOde::new`].
    pub fn new(zero: Z, loads: L, n_loads: Option<usize>) -> Result<Self, DriverError> {
        let () = Self::SIZE_OK;
        let u = check_loads(&loads, n_loads)?;
        let mut m = SMatrix::zeros();
        zero.mass_matrix(&mut m);
        let m0 = Factorization::new(m).ok_or(DriverError::SingularMassMatrix { which: "M0r" })?;
        Ok(Self { zero, loads, m0, u })
    }

    /// `z = [y0; x0]`.
    pub fn state(y0: &SVector<f64, NY0>, x0: &SVector<f64, NX0>) -> SVector<f64, N> {
        let mut z = SVector::<f64, N>::zeros();
        z.fixed_rows_mut::<NY0>(0).copy_from(y0);
        z.fixed_rows_mut::<NX0>(NY0).copy_from(x0);
        z
    }

    /// `(y0, x0)` from `z`.
    pub fn parts(z: &SVector<f64, N>) -> (SVector<f64, NY0>, SVector<f64, NX0>) {
        (
            z.fixed_rows::<NY0>(0).into_owned(),
            z.fixed_rows::<NX0>(NY0).into_owned(),
        )
    }
}

impl<Z, L, const NY0: usize, const NX0: usize, const N: usize> OdeSystem<N>
    for RigidOde<Z, L, NY0, NX0, N>
where
    Z: ZeroOrderModel<NY0, NX0>,
    L: Loads,
{
    fn rhs(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        dz: &mut SVector<f64, N>,
    ) -> Result<(), RhsError> {
        let (y0, x0) = Self::parts(z);
        self.loads.eval_into(t, &mut self.u);
        let mut ydot = SVector::<f64, NY0>::zeros();
        self.zero.kinematics(&y0, &x0, &mut ydot);
        let mut f = SVector::<f64, NX0>::zeros();
        self.zero.forcing(&y0, &x0, &self.u, &mut f);
        if !self.m0.solve_mut(&mut f) {
            return Err(RhsError::SingularMassMatrix);
        }
        dz.fixed_rows_mut::<NY0>(0).copy_from(&ydot);
        dz.fixed_rows_mut::<NX0>(NY0).copy_from(&f);
        if !all_finite(dz) {
            check_finite(z, "state")?;
            check_finite(&ydot, "ẏ0")?;
            check_finite(&f, "ẋ0")?;
        }
        Ok(())
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.loads.breakpoints()
    }

    fn factorizations(&self) -> usize {
        1
    }

    /// [`ZeroOrderModel::project`] on `y0`.
    fn project(&mut self, z: &mut SVector<f64, N>) -> f64 {
        project_rows::<NY0, N>(z, 0, |y0| self.zero.project(y0))
    }
}

/// The perturbation driver (theory §4.10): zero and first order as one ODE with state
/// `z = [y0; x0; y1; x1]`, `N = NY0 + NX0 + NY1 + NX1`. Each evaluation
/// 1. solves the zero order `M0r ẋ0 = f0(y0, x0, u)` and its kinematics,
/// 2. evaluates the first-order coefficients at `(y0, x0, ẋ0, u)` and solves
///    `M̂0 ẋ1 = d − D x1 − K̂ y1` (P7), plus the kinematics (P11).
///
/// `M0r` and `M̂0` are constant in quasi-coordinates and factorised once, at construction;
/// the rigid `M0r` (at most 6×6) is kept as its inverse, so a zero-order solve is one product.
pub struct PerturbationOde<
    Z,
    F,
    L,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const N: usize,
> {
    /// Zero-order model.
    pub zero: Z,
    /// First-order model.
    pub first: F,
    /// The load profiles.
    pub loads: L,
    pub(crate) m0r_inv: SMatrix<f64, NX0, NX0>,
    pub(crate) m0hat: Factorization<NX1>,
    pub(crate) u: Vec<f64>,
}

impl<
    Z,
    F,
    L,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const N: usize,
> PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>
where
    Z: ZeroOrderModel<NY0, NX0>,
    F: FirstOrderModel<NY0, NX0, NY1, NX1>,
    L: Loads,
{
    const SIZE_OK: () = assert!(
        N == NY0 + NX0 + NY1 + NX1,
        "PerturbationOde: N must equal NY0 + NX0 + NY1 + NX1"
    );

    /// Build the driver, factorising `M0r` and `M̂0` once. `n_loads` as in [`FullOde::new`].
    pub fn new(zero: Z, first: F, loads: L, n_loads: Option<usize>) -> Result<Self, DriverError> {
        let () = Self::SIZE_OK;
        let u = check_loads(&loads, n_loads)?;
        let mut m = SMatrix::zeros();
        zero.mass_matrix(&mut m);
        let m0r = Factorization::new(m).ok_or(DriverError::SingularMassMatrix { which: "M0r" })?;
        let mut m0r_inv = SMatrix::<f64, NX0, NX0>::identity();
        for mut c in m0r_inv.column_iter_mut() {
            let mut col = c.clone_owned();
            if !m0r.solve_mut(&mut col) {
                return Err(DriverError::SingularMassMatrix { which: "M0r" });
            }
            c.copy_from(&col);
        }
        let mut m = SMatrix::zeros();
        first.mass_matrix(&mut m);
        let m0hat =
            Factorization::new(m).ok_or(DriverError::SingularMassMatrix { which: "M̂0" })?;
        Ok(Self {
            zero,
            first,
            loads,
            m0r_inv,
            m0hat,
            u,
        })
    }

    /// `z = [y0; x0; y1; x1]`.
    pub fn state(
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
        y1: &SVector<f64, NY1>,
        x1: &SVector<f64, NX1>,
    ) -> SVector<f64, N> {
        let mut z = SVector::<f64, N>::zeros();
        z.fixed_rows_mut::<NY0>(0).copy_from(y0);
        z.fixed_rows_mut::<NX0>(NY0).copy_from(x0);
        z.fixed_rows_mut::<NY1>(NY0 + NX0).copy_from(y1);
        z.fixed_rows_mut::<NX1>(NY0 + NX0 + NY1).copy_from(x1);
        z
    }

    /// `(y0, x0, y1, x1)` from `z`.
    pub fn parts(z: &SVector<f64, N>) -> PerturbationParts<NY0, NX0, NY1, NX1> {
        (
            z.fixed_rows::<NY0>(0).into_owned(),
            z.fixed_rows::<NX0>(NY0).into_owned(),
            z.fixed_rows::<NY1>(NY0 + NX0).into_owned(),
            z.fixed_rows::<NX1>(NY0 + NX0 + NY1).into_owned(),
        )
    }
}

impl<
    Z,
    F,
    L,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const N: usize,
> OdeSystem<N> for PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>
where
    Z: ZeroOrderModel<NY0, NX0>,
    F: FirstOrderModel<NY0, NX0, NY1, NX1>,
    L: Loads,
{
    fn rhs(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        dz: &mut SVector<f64, N>,
    ) -> Result<(), RhsError> {
        let state = Self::parts(z);
        self.loads.eval_into(t, &mut self.u);
        let mut rates = (
            SVector::zeros(),
            SVector::zeros(),
            SVector::zeros(),
            SVector::zeros(),
        );
        if self
            .first
            .perturbation_rates(&state, &self.u, &mut rates)
            .is_none()
            && let Err(e) = self.compose_rates(t, &state, &mut rates)
        {
            check_finite(z, "state")?;
            return Err(e);
        }
        let (ydot0, xdot0, ydot1, xdot1) = rates;
        dz.fixed_rows_mut::<NY0>(0).copy_from(&ydot0);
        dz.fixed_rows_mut::<NX0>(NY0).copy_from(&xdot0);
        dz.fixed_rows_mut::<NY1>(NY0 + NX0).copy_from(&ydot1);
        dz.fixed_rows_mut::<NX1>(NY0 + NX0 + NY1).copy_from(&xdot1);
        // As in `FullOde`: one pass, and the culprit named only on failure.
        if !all_finite(dz) {
            check_finite(z, "state")?;
            check_finite(&ydot0, "ẏ0")?;
            check_finite(&xdot0, "ẋ0")?;
            check_finite(&ydot1, "ẏ1")?;
            check_finite(&xdot1, "ẋ1")?;
        }
        Ok(())
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.loads.breakpoints()
    }

    fn factorizations(&self) -> usize {
        2
    }

    /// [`ZeroOrderModel::project`] on the zero order's `y0`, which holds the quaternion; the
    /// first order's `π1` is a rotation vector and needs none.
    fn project(&mut self, z: &mut SVector<f64, N>) -> f64 {
        project_rows::<NY0, N>(z, 0, |y0| self.zero.project(y0))
    }
}

impl<
    Z,
    F,
    L,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const N: usize,
> PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>
where
    Z: ZeroOrderModel<NY0, NX0>,
    F: FirstOrderModel<NY0, NX0, NY1, NX1>,
    L: Loads,
{
    /// `(ẏ0, ẋ0 = M0r⁻¹ f0)` at `(y0, x0)` with the loads already in `self.u`: the zero order
    /// of both [`OdeSystem::rhs`] and the split scheme.
    pub(crate) fn zero_order(
        &self,
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
    ) -> (SVector<f64, NY0>, SVector<f64, NX0>) {
        let mut ydot0 = SVector::zeros();
        self.zero.kinematics(y0, x0, &mut ydot0);
        let mut f0 = SVector::zeros();
        self.zero.forcing(y0, x0, &self.u, &mut f0);
        (ydot0, self.m0r_inv * f0)
    }

    /// The right-hand side from the zero-order model and the first-order one's terms, for
    /// models without [`FirstOrderModel::perturbation_rates`] (loads already in `self.u`).
    fn compose_rates(
        &mut self,
        t: f64,
        (y0, x0, y1, x1): &PerturbationParts<NY0, NX0, NY1, NX1>,
        (ydot0, xdot0, ydot1, xdot1): &mut PerturbationParts<NY0, NX0, NY1, NX1>,
    ) -> Result<(), RhsError> {
        // Zero order first: the first-order coefficients need ẋ0.
        (*ydot0, *xdot0) = self.zero_order(y0, x0);
        let at = OperatingPoint {
            t,
            y0,
            x0,
            xdot0,
            u: &self.u,
        };
        if self.first.accelerations(&at, y1, x1, xdot1).is_none() {
            let mut d = SMatrix::<f64, NX1, NX1>::zeros();
            self.first.damping(&at, &mut d);
            let mut k = SMatrix::<f64, NX1, NY1>::zeros();
            self.first.stiffness(&at, &mut k);
            self.first.forcing(&at, xdot1);
            *xdot1 -= d * x1 + k * y1;
            if !self.m0hat.solve_mut(xdot1) {
                return Err(RhsError::SingularMassMatrix);
            }
        }
        self.first.kinematics(&at, y1, x1, ydot1);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
