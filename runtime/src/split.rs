//! A split scheme for the perturbation model when the elastic part is stiff (THEORY 4.10, last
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
use crate::ode::{IntegrateError, Outcome, Stats};
use nalgebra::{SMatrix, SVector};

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
        self.split_run::<N1, O>(scheme.h, None, t0, z0, t_out, observer)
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
        if !(0.0..=1.0).contains(&scheme.rho_inf) {
            return Err(IntegrateError::InvalidSetting {
                reason: format!("rho_inf must be in [0, 1], got {}", scheme.rho_inf),
            });
        }
        let p = AlphaParameters::new(scheme.rho_inf);
        self.split_run::<N1, O>(scheme.h, Some(p), t0, z0, t_out, observer)
    }

    /// The split run: first order by the trapezoidal rule (`alpha = None`) or generalized-α.
    fn split_run<const N1: usize, O>(
        &mut self,
        h_max: f64,
        alpha: Option<AlphaParameters>,
        t0: f64,
        z0: SVector<f64, N>,
        t_out: &[f64],
        mut observer: O,
    ) -> Result<Outcome<N>, IntegrateError>
    where
        O: FnMut(f64, &SVector<f64, N>) -> std::ops::ControlFlow<()>,
    {
        let scheme = SplitTrapezoid { h: h_max };
        if N1 != NY1 + NX1 {
            return Err(IntegrateError::InvalidSetting {
                reason: format!("N1 = {N1} but NY1 + NX1 = {}", NY1 + NX1),
            });
        }
        if !(scheme.h > 0.0 && scheme.h.is_finite()) {
            return Err(IntegrateError::InvalidSetting {
                reason: format!("step h = {} must be positive", scheme.h),
            });
        }
        let mut stats = Stats::default();
        let (mut t, mut z) = (t0, z0);
        let eye = SMatrix::<f64, N1, N1>::identity();
        let mut stopped = false;
        let mut carried: Option<Linear<N1>> = None;
        // Generalized-α's algorithmic first-order rate; `None`: restart with `A z1 + b`.
        let mut rate1: Option<SVector<f64, N1>> = None;
        crate::ode::check_outputs(t0, t_out)?;
        let mut stretches = crate::ode::Stretches::new(self.loads.breakpoints(), t0, scheme.h);
        for &to in t_out {
            while let Some(stretch) = stretches.next(t, to) {
                for i in 0..stretch.steps {
                    let h = stretch.h;
                    t = stretch.time(i);
                    let (y0, x0, y1, x1) = Self::parts(&z);
                    // Zero order: classical RK4.
                    let (k1y, k1x) = self.zero_rates(t, &y0, &x0);
                    let (k2y, k2x) = self.zero_rates(
                        t + h / 2.0,
                        &(y0 + k1y * (h / 2.0)),
                        &(x0 + k1x * (h / 2.0)),
                    );
                    let (k3y, k3x) = self.zero_rates(
                        t + h / 2.0,
                        &(y0 + k2y * (h / 2.0)),
                        &(x0 + k2x * (h / 2.0)),
                    );
                    let (k4y, k4x) = self.zero_rates(t + h, &(y0 + k3y * h), &(x0 + k3x * h));
                    let y0n = y0 + (k1y + k2y * 2.0 + k3y * 2.0 + k4y) * (h / 6.0);
                    let x0n = x0 + (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
                    // First order: (I − h/2 A₊) z₊ = (I + h/2 A) z + h/2 (b + b₊).
                    // The end of the last step is the start of this one: reuse its coefficients.
                    let now = match carried.take() {
                        Some(lin) => lin,
                        None => {
                            stats.rhs_evals += 1;
                            self.linear::<N1>(t, &y0, &x0)?
                        }
                    };
                    let next = self.linear::<N1>(t + h, &y0n, &x0n)?;
                    stats.rhs_evals += 5;
                    let mut z1 = SVector::<f64, N1>::zeros();
                    z1.fixed_rows_mut::<NY1>(0).copy_from(&y1);
                    z1.fixed_rows_mut::<NX1>(NY1).copy_from(&x1);
                    let rhs = match alpha {
                        None => {
                            let mut rhs =
                                (eye + now.a * (h / 2.0)) * z1 + (now.b + next.b) * (h / 2.0);
                            let lu = Lu::new(eye - next.a * (h / 2.0))
                                .ok_or(IntegrateError::SingularMassMatrix { t: t + h })?;
                            lu.solve_mut(&mut rhs);
                            rhs
                        }
                        Some(p) => {
                            let f_now = now.a * z1 + now.b;
                            let zd = rate1.take().unwrap_or(f_now);
                            let c = p.alpha_m / (h * p.gamma);
                            let mut rhs = z1 * c
                                + zd * (p.alpha_m / p.gamma - 1.0)
                                + f_now * (1.0 - p.alpha_f)
                                + next.b * p.alpha_f;
                            let lu = Lu::new(eye * c - next.a * p.alpha_f)
                                .ok_or(IntegrateError::SingularMassMatrix { t: t + h })?;
                            lu.solve_mut(&mut rhs);
                            rate1 = Some(zd + (rhs - z1 - zd * h) / (h * p.gamma));
                            rhs
                        }
                    };
                    stats.factorizations += 1;
                    carried = Some(next);
                    let y1n = rhs.fixed_rows::<NY1>(0).into_owned();
                    let x1n = rhs.fixed_rows::<NX1>(NY1).into_owned();
                    z = Self::state(&y0n, &x0n, &y1n, &x1n);
                    // The coefficients carried into the next step are those at the unprojected
                    // zero order: they differ by the projection, far below the step's error.
                    crate::ode::project_step(self, &mut z, &mut stats);
                    crate::ode::flush_subnormals(&mut z);
                    t = if i + 1 == stretch.steps {
                        stretch.end
                    } else {
                        stretch.time(i + 1)
                    };
                    stats.steps += 1;
                    if let Some(bad) = z.iter().position(|v| !v.is_finite()) {
                        return Err(IntegrateError::NonFinite {
                            t,
                            what: format!("state component {bad}"),
                        });
                    }
                }
                if stretch.at_break {
                    // The loads jump here: the next step's coefficients are not the last one's.
                    carried = None;
                    rate1 = None;
                }
            }
            if observer(t, &z).is_break() {
                stopped = true;
                break;
            }
        }
        Ok(Outcome {
            t,
            y: z,
            stats,
            stopped,
        })
    }
}
