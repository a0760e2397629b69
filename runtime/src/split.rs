//! A split scheme for the perturbation model when the elastic part is stiff (theory §4.10, last
//! paragraph): classical RK4 for the nonlinear, non-stiff zero-order problem, and the
//! trapezoidal rule (A-stable, order 2) for the linear first-order problem with its
//! coefficients taken at the zero-order states at both ends of the step. Because the
//! first-order system is linear, each implicit step is one linear solve: no Newton iteration.
//!
//! [`SplitGeneralizedAlpha`] is the same split with the first order advanced by the
//! first-order generalized-α method of [`crate::implicit`] (`F` weighted at the step's ends, so
//! the same end coefficients serve): `(c I − α_f A₊) z₊ = c z + (α_m/γ − 1) ż + (1 − α_f)
//! (A z + b) + α_f b₊`, `c = α_m/(hγ)`, with the algorithmic rate `ż` carried between steps
//! (restarted as `A z + b` at a load breakpoint); `ρ∞ = 1` is the trapezoidal rule.

use crate::driver::PerturbationOde;
use crate::implicit::AlphaParameters;
use crate::linalg::Lu;
use crate::loads::Loads;
use crate::model::{FirstOrderModel, OperatingPoint, ZeroOrderModel};
use crate::ode::{FixedMethod, FixedStep, IntegrateError, OdeSystem, Outcome, Stats};
use nalgebra::{SMatrix, SVector};
use std::borrow::BorrowMut;
use std::marker::PhantomData;

/// Fixed-step split integrator: RK4 (zero order) + trapezoidal rule (first order).
#[derive(Debug, Clone, Copy)]
pub struct SplitTrapezoid {
    /// Largest step, s; each interval between output times and load breakpoints is divided
    /// into equal steps no longer than this.
    pub h: f64,
}

/// Fixed-step split integrator: RK4 (zero order) + first-order generalized-α (first order).
#[derive(Debug, Clone, Copy)]
pub struct SplitGeneralizedAlpha {
    /// Largest step, s, as for [`SplitTrapezoid`].
    pub h: f64,
    /// High-frequency spectral radius of the first-order step, `0 ≤ ρ∞ ≤ 1`.
    pub rho_inf: f64,
}

/// The first-order system `ż1 = A z1 + b` at one operating point, `z1 = [y1; x1]`.
struct Linear<const N1: usize> {
    a: SMatrix<f64, N1, N1>,
    b: SVector<f64, N1>,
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
    /// Zero-order right-hand side `(ẏ0, ẋ0)` at time `t` (loads evaluated into `self.u`).
    fn zero_rates(
        &mut self,
        t: f64,
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
    ) -> (SVector<f64, NY0>, SVector<f64, NX0>) {
        self.loads.eval_into(t, &mut self.u);
        self.zero_order(y0, x0)
    }

    /// `A`, `b` of the first-order system at the zero-order state `(y0, x0)` at `t`.
    fn linear<const N1: usize>(
        &mut self,
        t: f64,
        y0: &SVector<f64, NY0>,
        x0: &SVector<f64, NX0>,
    ) -> Result<Linear<N1>, IntegrateError> {
        let (_, xd0) = self.zero_rates(t, y0, x0);
        let at = OperatingPoint {
            t,
            y0,
            x0,
            xdot0: &xd0,
            u: &self.u,
        };
        let mut d = SMatrix::<f64, NX1, NX1>::zeros();
        self.first.damping(&at, &mut d);
        let mut k = SMatrix::<f64, NX1, NY1>::zeros();
        self.first.stiffness(&at, &mut k);
        let mut f = SVector::<f64, NX1>::zeros();
        self.first.forcing(&at, &mut f);
        let mut a = SMatrix::<f64, N1, N1>::zeros();
        let mut b = SVector::<f64, N1>::zeros();
        // Kinematics is linear in (y1, x1): its columns are its values at unit vectors.
        for c in 0..NY1 + NX1 {
            let (mut y1, mut x1) = (SVector::<f64, NY1>::zeros(), SVector::<f64, NX1>::zeros());
            if c < NY1 {
                y1[c] = 1.0;
            } else {
                x1[c - NY1] = 1.0;
            }
            let mut yd1 = SVector::<f64, NY1>::zeros();
            self.first.kinematics(&at, &y1, &x1, &mut yd1);
            for r in 0..NY1 {
                a[(r, c)] = yd1[r];
            }
            // ẋ1 = M̂0⁻¹(d − D x1 − K y1): column c of −M̂0⁻¹ [K | D].
            let mut col = if c < NY1 {
                -k.column(c).into_owned()
            } else {
                -d.column(c - NY1).into_owned()
            };
            if !self.m0hat.solve_mut(&mut col) {
                return Err(IntegrateError::SingularMassMatrix { t });
            }
            for r in 0..NX1 {
                a[(NY1 + r, c)] = col[r];
            }
        }
        if !self.m0hat.solve_mut(&mut f) {
            return Err(IntegrateError::SingularMassMatrix { t });
        }
        for r in 0..NX1 {
            b[NY1 + r] = f[r];
        }
        Ok(Linear { a, b })
    }

    /// Integrates with [`SplitTrapezoid`]. `N1` must equal `NY1 + NX1` (checked, since stable
    /// Rust cannot compute it from the other sizes). Reports the state at each `t_out` to
    /// `observer` (which may stop the run by returning `Break`).
    pub fn integrate_split<const N1: usize, O>(
        &mut self,
        scheme: SplitTrapezoid,
        t0: f64,
        z0: SVector<f64, N>,
        t_out: &[f64],
        observer: O,
    ) -> Result<Outcome<N>, IntegrateError>
    where
        O: FnMut(f64, &SVector<f64, N>) -> std::ops::ControlFlow<()>,
    {
        crate::ode::check_outputs(t0, t_out)?;
        let t_stop = t_out.last().copied().unwrap_or(t0);
        let solver = split_solver::<_, N1, _, _, _, NY0, NX0, NY1, NX1, N>(
            self, scheme.h, None, t0, z0, t_stop,
        )?;
        crate::ode::run_outputs(solver, t_out, observer)
    }

    /// Integrates with [`SplitGeneralizedAlpha`]; otherwise as [`Self::integrate_split`].
    pub fn integrate_split_alpha<const N1: usize, O>(
        &mut self,
        scheme: SplitGeneralizedAlpha,
        t0: f64,
        z0: SVector<f64, N>,
        t_out: &[f64],
        observer: O,
    ) -> Result<Outcome<N>, IntegrateError>
    where
        O: FnMut(f64, &SVector<f64, N>) -> std::ops::ControlFlow<()>,
    {
        let p = scheme.parameters()?;
        crate::ode::check_outputs(t0, t_out)?;
        let t_stop = t_out.last().copied().unwrap_or(t0);
        let solver = split_solver::<_, N1, _, _, _, NY0, NX0, NY1, NX1, N>(
            self,
            scheme.h,
            Some(p),
            t0,
            z0,
            t_stop,
        )?;
        crate::ode::run_outputs(solver, t_out, observer)
    }

    /// A split run of this system with [`SplitTrapezoid`] that can be stepped ([`crate::Solver`]).
    pub fn split_solver<const N1: usize>(
        self,
        scheme: SplitTrapezoid,
        t0: f64,
        z0: SVector<f64, N>,
        t_stop: f64,
    ) -> Result<SplitSolver<Self, N1, N>, IntegrateError> {
        split_solver::<_, N1, _, _, _, NY0, NX0, NY1, NX1, N>(self, scheme.h, None, t0, z0, t_stop)
    }

    /// A split run with [`SplitGeneralizedAlpha`] that can be stepped ([`crate::Solver`]).
    pub fn split_alpha_solver<const N1: usize>(
        self,
        scheme: SplitGeneralizedAlpha,
        t0: f64,
        z0: SVector<f64, N>,
        t_stop: f64,
    ) -> Result<SplitSolver<Self, N1, N>, IntegrateError> {
        let p = scheme.parameters()?;
        split_solver::<_, N1, _, _, _, NY0, NX0, NY1, NX1, N>(
            self,
            scheme.h,
            Some(p),
            t0,
            z0,
            t_stop,
        )
    }
}

impl SplitGeneralizedAlpha {
    fn parameters(&self) -> Result<AlphaParameters, IntegrateError> {
        if !(0.0..=1.0).contains(&self.rho_inf) {
            return Err(IntegrateError::InvalidSetting {
                reason: format!("rho_inf must be in [0, 1], got {}", self.rho_inf),
            });
        }
        Ok(AlphaParameters::new(self.rho_inf))
    }
}

/// A split run on the perturbation system `S` (owned or borrowed): a [`FixedStep`] solver.
pub type SplitSolver<S, const N1: usize, const N: usize> =
    FixedStep<N, S, SplitMethod<<S as SplitSystem>::Ode, N1>>;

/// A system the split schemes can run: a [`PerturbationOde`], owned or borrowed.
pub trait SplitSystem {
    /// The perturbation system itself.
    type Ode;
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
> SplitSystem for PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>
{
    type Ode = Self;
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
> SplitSystem for &mut PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>
{
    type Ode = PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>;
}

// The sizes of the perturbation system, the first order's `N1`, and the run's settings.
#[allow(clippy::too_many_arguments)]
fn split_solver<
    S,
    const N1: usize,
    Z,
    F,
    L,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const N: usize,
>(
    sys: S,
    h_max: f64,
    alpha: Option<AlphaParameters>,
    t0: f64,
    z0: SVector<f64, N>,
    t_stop: f64,
) -> Result<SplitSolver<S, N1, N>, IntegrateError>
where
    S: OdeSystem<N>
        + BorrowMut<PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>>
        + SplitSystem<Ode = PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>>,
    Z: ZeroOrderModel<NY0, NX0>,
    F: FirstOrderModel<NY0, NX0, NY1, NX1>,
    L: Loads,
{
    if N1 != NY1 + NX1 {
        return Err(IntegrateError::InvalidSetting {
            reason: format!("N1 = {N1} but NY1 + NX1 = {}", NY1 + NX1),
        });
    }
    if !(h_max > 0.0 && h_max.is_finite()) {
        return Err(IntegrateError::InvalidSetting {
            reason: format!("step h = {h_max} must be positive"),
        });
    }
    let method = SplitMethod {
        alpha,
        carried: None,
        rate1: None,
        ode: PhantomData,
    };
    // No step budget: the split run never had one.
    Ok(FixedStep::new(
        sys,
        method,
        (h_max, usize::MAX),
        (t0, z0, t_stop),
        Stats::default(),
    ))
}

/// The split step as a [`FixedMethod`]: RK4 on the zero order, the trapezoidal rule
/// (`alpha = None`) or generalized-α on the first order, with the coefficients at the step's
/// end carried into the next step and generalized-α's first-order rate (both restarted at a
/// breakpoint).
pub struct SplitMethod<P, const N1: usize> {
    alpha: Option<AlphaParameters>,
    carried: Option<Linear<N1>>,
    /// Generalized-α's algorithmic first-order rate; `None`: restart with `A z1 + b`.
    rate1: Option<SVector<f64, N1>>,
    ode: PhantomData<fn() -> P>,
}

impl<
    S,
    Z,
    F,
    L,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
    const N: usize,
    const N1: usize,
> FixedMethod<N, S> for SplitMethod<PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>, N1>
where
    S: OdeSystem<N> + BorrowMut<PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N>>,
    Z: ZeroOrderModel<NY0, NX0>,
    F: FirstOrderModel<NY0, NX0, NY1, NX1>,
    L: Loads,
{
    fn step(
        &mut self,
        sys: &mut S,
        t: f64,
        z: &SVector<f64, N>,
        h: f64,
        stats: &mut Stats,
    ) -> Result<SVector<f64, N>, IntegrateError> {
        let ode: &mut PerturbationOde<Z, F, L, NY0, NX0, NY1, NX1, N> = sys.borrow_mut();
        let eye = SMatrix::<f64, N1, N1>::identity();
        let (y0, x0, y1, x1) = PerturbationOde::<Z, F, L, NY0, NX0, NY1, NX1, N>::parts(z);
        // Zero order: classical RK4.
        let (k1y, k1x) = ode.zero_rates(t, &y0, &x0);
        let (k2y, k2x) = ode.zero_rates(
            t + h / 2.0,
            &(y0 + k1y * (h / 2.0)),
            &(x0 + k1x * (h / 2.0)),
        );
        let (k3y, k3x) = ode.zero_rates(
            t + h / 2.0,
            &(y0 + k2y * (h / 2.0)),
            &(x0 + k2x * (h / 2.0)),
        );
        let (k4y, k4x) = ode.zero_rates(t + h, &(y0 + k3y * h), &(x0 + k3x * h));
        let y0n = y0 + (k1y + k2y * 2.0 + k3y * 2.0 + k4y) * (h / 6.0);
        let x0n = x0 + (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
        // First order: (I − h/2 A₊) z₊ = (I + h/2 A) z + h/2 (b + b₊).
        // The end of the last step is the start of this one: reuse its coefficients.
        let now = match self.carried.take() {
            Some(lin) => lin,
            None => {
                stats.rhs_evals += 1;
                ode.linear::<N1>(t, &y0, &x0)?
            }
        };
        let next = ode.linear::<N1>(t + h, &y0n, &x0n)?;
        stats.rhs_evals += 5;
        let mut z1 = SVector::<f64, N1>::zeros();
        z1.fixed_rows_mut::<NY1>(0).copy_from(&y1);
        z1.fixed_rows_mut::<NX1>(NY1).copy_from(&x1);
        let rhs = match self.alpha {
            None => {
                let mut rhs = (eye + now.a * (h / 2.0)) * z1 + (now.b + next.b) * (h / 2.0);
                let lu = Lu::new(eye - next.a * (h / 2.0))
                    .ok_or(IntegrateError::SingularMassMatrix { t: t + h })?;
                lu.solve_mut(&mut rhs);
                rhs
            }
            Some(p) => {
                let f_now = now.a * z1 + now.b;
                let zd = self.rate1.take().unwrap_or(f_now);
                let c = p.alpha_m / (h * p.gamma);
                let mut rhs = z1 * c
                    + zd * (p.alpha_m / p.gamma - 1.0)
                    + f_now * (1.0 - p.alpha_f)
                    + next.b * p.alpha_f;
                let lu = Lu::new(eye * c - next.a * p.alpha_f)
                    .ok_or(IntegrateError::SingularMassMatrix { t: t + h })?;
                lu.solve_mut(&mut rhs);
                self.rate1 = Some(zd + (rhs - z1 - zd * h) / (h * p.gamma));
                rhs
            }
        };
        stats.factorizations += 1;
        // The coefficients carried into the next step are those at the unprojected zero
        // order: they differ by the projection, far below the step's error.
        self.carried = Some(next);
        let y1n = rhs.fixed_rows::<NY1>(0).into_owned();
        let x1n = rhs.fixed_rows::<NX1>(NY1).into_owned();
        Ok(PerturbationOde::<Z, F, L, NY0, NX0, NY1, NX1, N>::state(
            &y0n, &x0n, &y1n, &x1n,
        ))
    }

    fn restart(&mut self) {
        // The loads jump (or the state was replaced): the next step's coefficients are not
        // the last one's.
        self.carried = None;
        self.rate1 = None;
    }
}
