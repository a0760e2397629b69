//! Implicit fixed-step integrators for stiff elastic modes: the first-order generalized-α method
//! of Jansen, Whiting & Hulbert (2000) with user-set high-frequency damping `ρ∞ ∈ [0, 1]`, and
//! its `ρ∞ = 1` member, the trapezoidal rule. Newton iterations on the system's Jacobian (the
//! generated one for the full model, [`full_ode_jacobian`]).
//!
//! For `ż = F(t, z)` the method carries `z_n` and an algorithmic rate `ż_n` and solves, per step,
//!
//! ```text
//! z_{n+1} = z_n + h ż_n + h γ (ż_{n+1} − ż_n)
//! ż_n + α_m (ż_{n+1} − ż_n) = (1 − α_f) F(t_n, z_n) + α_f F(t_{n+1}, z_{n+1})
//! α_m = ½ (3 − ρ∞)/(1 + ρ∞),  α_f = 1/(1 + ρ∞),  γ = ½ + α_m − α_f
//! ```
//!
//! `F` is weighted at the step's ends (as Hilber–Hughes–Taylor and Chung–Hulbert weight their
//! forces) rather than evaluated at the interpolated state `z_n + α_f (z_{n+1} − z_n)` of JWH.
//! On a linear system with constant coefficients the two are the same scheme, so the spectral
//! radius is JWH's (both roots tend to `−ρ∞` as `hλ → ∞`: L-stable at `ρ∞ = 0`, no damping at
//! `ρ∞ = 1`) and second order holds (the difference is `O(h²)` in the rate equation); the
//! end-point form makes `ρ∞ = 1` (`α_m = α_f = γ = ½`) exactly the trapezoidal rule
//! `z_{n+1} = z_n + h/2 (F_n + F_{n+1})`, which is why the trapezoidal rule is offered rather
//! than the implicit midpoint rule: with it the loads are sampled only at step ends, where the
//! stretches already cut at load breakpoints, and `F_{n+1}` is the next step's `F_n`.
//!
//! Each step is `G(z₁) = c (z₁ − z_n) − (α_m/γ − 1) ż_n − (1 − α_f) F_n − α_f F(z₁) = 0`,
//! `c = α_m/(hγ)`, solved by Newton with the iteration matrix `c I − α_f J`. The Jacobian `J`
//! and the matrix's LU are kept across steps (modified Newton) and refreshed at the current
//! iterate when the contraction slows (`θ > ½`) or the iteration count runs out; a step that
//! still does not converge with a fresh Jacobian is [`IntegrateError::NewtonFailed`] with its
//! time. [`Refresh::EveryIteration`] is full Newton (quadratic convergence).
//!
//! At a load breakpoint `F` jumps: the next step restarts from `ż_n = F_n` after the jump.

use crate::linalg::{Factorization, Lu};
use crate::model::FullModel;
use crate::ode::{
    FixedMethod, FixedStep, IntegrateError, Integrator, OdeSystem, RhsError, Stats, check_step,
};
use nalgebra::{SMatrix, SVector};

#[cfg(test)]
mod tests;

/// When the Newton iteration re-evaluates the Jacobian.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refresh {
    /// Modified Newton: keep `J` (and the factored iteration matrix) across iterations and
    /// steps, refresh it when the contraction slows.
    WhenSlow,
    /// Full Newton: `J` at every iterate (quadratic convergence; for tests and hard problems).
    EveryIteration,
}

/// Settings of the Newton iteration of an implicit step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newton {
    /// Relative tolerance on the Newton correction, per component.
    pub rtol: f64,
    /// Absolute tolerance on the Newton correction, in each component's units.
    pub atol: f64,
    /// Iterations allowed with one Jacobian before it is refreshed (and, with a fresh one,
    /// before the step fails).
    pub max_iterations: usize,
    /// When the Jacobian is re-evaluated.
    pub refresh: Refresh,
}

impl Default for Newton {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-13,
            max_iterations: 10,
            refresh: Refresh::WhenSlow,
        }
    }
}

/// `α_m`, `α_f`, `γ` of the first-order generalized-α method for a given `ρ∞` (JWH 2000).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlphaParameters {
    /// Weight of the new rate in the rate equation.
    pub alpha_m: f64,
    /// Weight of the new end's `F`.
    pub alpha_f: f64,
    /// Weight of the new rate in the state update.
    pub gamma: f64,
}

impl AlphaParameters {
    /// The parameters for high-frequency spectral radius `rho_inf` (not checked here).
    pub fn new(rho_inf: f64) -> Self {
        let alpha_m = 0.5 * (3.0 - rho_inf) / (1.0 + rho_inf);
        let alpha_f = 1.0 / (1.0 + rho_inf);
        Self {
            alpha_m,
            alpha_f,
            gamma: 0.5 + alpha_m - alpha_f,
        }
    }
}

/// First-order generalized-α with a fixed step (see the module documentation). Each interval
/// between output times and load breakpoints is split into `⌈Δt/h⌉` equal steps, as for
/// [`crate::Rk4`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralizedAlpha {
    /// Maximum step, s.
    pub h: f64,
    /// High-frequency spectral radius, `0 ≤ ρ∞ ≤ 1` (1: the trapezoidal rule, no damping).
    pub rho_inf: f64,
    /// Step budget for the whole run.
    pub max_steps: usize,
    /// The Newton iteration.
    pub newton: Newton,
}

impl GeneralizedAlpha {
    /// Default step budget: ten million steps.
    pub const DEFAULT_MAX_STEPS: usize = 10_000_000;

    /// Generalized-α with step `h` (s), damping `rho_inf` and default Newton settings.
    pub fn new(h: f64, rho_inf: f64) -> Self {
        Self {
            h,
            rho_inf,
            max_steps: Self::DEFAULT_MAX_STEPS,
            newton: Newton::default(),
        }
    }

    /// The trapezoidal rule (`ρ∞ = 1`): A-stable, order 2, no numerical damping.
    pub fn trapezoidal(h: f64) -> Self {
        Self::new(h, 1.0)
    }

    fn check(&self) -> Result<(), IntegrateError> {
        check_step("generalized-α", self.h)?;
        if !(0.0..=1.0).contains(&self.rho_inf) {
            return Err(IntegrateError::InvalidSetting {
                reason: format!("rho_inf must be in [0, 1], got {}", self.rho_inf),
            });
        }
        let n = &self.newton;
        if !(n.rtol >= 0.0 && n.atol >= 0.0 && n.rtol + n.atol > 0.0) || n.max_iterations == 0 {
            return Err(IntegrateError::InvalidSetting {
                reason: format!(
                    "Newton settings must have tolerances ≥ 0, not both 0, and at least one iteration, got {n:?}"
                ),
            });
        }
        Ok(())
    }

    /// One step of length `h` from `(t, z)`, starting from `ż = F(t, z)` with the Jacobian at
    /// `z`, returning the new state and the scaled norm of every Newton correction (≤ 1 is
    /// converged): the convergence history that shows whether the Jacobian is exact (with
    /// [`Refresh::EveryIteration`], quadratic).
    pub fn newton_trace<const N: usize, S: OdeSystem<N>>(
        &self,
        sys: &mut S,
        t: f64,
        z: &SVector<f64, N>,
        h: f64,
    ) -> Result<(SVector<f64, N>, Vec<f64>), IntegrateError> {
        self.check()?;
        let mut fz = SVector::zeros();
        sys.rhs(t, z, &mut fz)
            .map_err(|e| IntegrateError::from_rhs(e, t))?;
        let scheme = *self;
        let mut work = Work::new();
        let mut trace = Vec::new();
        let mut stats = Stats::default();
        let (z1, ..) = scheme.step(
            sys,
            t,
            h,
            (z, &fz, &fz),
            &mut work,
            &mut stats,
            Some(&mut trace),
        )?;
        Ok((z1, trace))
    }

    /// One step; `(z, ż, F)` at `t` in, `(z, ż, F)` at `t + h` out.
    #[allow(clippy::too_many_arguments)]
    fn step<const N: usize, S: OdeSystem<N>>(
        &self,
        sys: &mut S,
        t: f64,
        h: f64,
        (z, zd, fz): (&SVector<f64, N>, &SVector<f64, N>, &SVector<f64, N>),
        work: &mut Work<N>,
        stats: &mut Stats,
        mut trace: Option<&mut Vec<f64>>,
    ) -> Result<State<N>, IntegrateError> {
        let p = AlphaParameters::new(self.rho_inf);
        let nw = &self.newton;
        let c = p.alpha_m / (h * p.gamma);
        let t1 = t + h;
        let known = zd * (p.alpha_m / p.gamma - 1.0) + fz * (1.0 - p.alpha_f);
        // The old state predicts: an extrapolation along stiff rates would start far out.
        let mut z1 = *z;
        let mut fresh = false;
        if work.stale {
            work.refresh(sys, t1, &z1, stats)?;
            fresh = true;
        }
        // Stretches' steps differ by round-off between output intervals: such a `c` keeps the
        // factored matrix (modified Newton converges all the same).
        if work
            .lu
            .as_ref()
            .is_none_or(|(_, c0)| (c0 - c).abs() > 1e-9 * c)
        {
            work.factor(c, p.alpha_f, t1, stats)?;
        }
        let mut f1 = SVector::<f64, N>::zeros();
        let (mut total, mut since) = (0usize, 0usize);
        let mut prev = f64::INFINITY;
        loop {
            sys.rhs(t1, &z1, &mut f1)
                .map_err(|e| IntegrateError::from_rhs(e, t1))?;
            stats.rhs_evals += 1;
            let mut d = -((z1 - z) * c - known - f1 * p.alpha_f);
            let (lu, _) = work.lu.as_ref().expect("factored above");
            lu.solve_mut(&mut d);
            z1 += d;
            total += 1;
            since += 1;
            let norm = d
                .iter()
                .zip(z1.iter().zip(z.iter()))
                .map(|(d, (a, b))| d.abs() / (nw.atol + nw.rtol * a.abs().max(b.abs())))
                .fold(0.0_f64, f64::max);
            if let Some(tr) = trace.as_deref_mut() {
                tr.push(norm);
            }
            let failed = |iterations, residual| IntegrateError::NewtonFailed {
                t: t1,
                iterations,
                residual,
            };
            if !norm.is_finite() {
                return Err(failed(total, norm));
            }
            if norm <= 1.0 {
                // Slow convergence with a kept Jacobian: evaluate a new one for the next step.
                work.stale = nw.refresh == Refresh::EveryIteration || (!fresh && since > 4);
                break;
            }
            let theta = norm / prev;
            prev = norm;
            let slow = since >= 2 && theta > 0.5;
            if nw.refresh == Refresh::EveryIteration {
                if total >= nw.max_iterations {
                    return Err(failed(total, norm));
                }
                work.refresh(sys, t1, &z1, stats)?;
                work.factor(c, p.alpha_f, t1, stats)?;
            } else if slow || since >= nw.max_iterations {
                if fresh && (theta >= 1.0 || since >= nw.max_iterations) {
                    return Err(failed(total, norm));
                }
                if !fresh || since >= nw.max_iterations {
                    work.refresh(sys, t1, &z1, stats)?;
                    work.factor(c, p.alpha_f, t1, stats)?;
                    fresh = true;
                    since = 0;
                    prev = f64::INFINITY;
                }
            }
        }
        // F at the converged state: the next step's `F_n` (one evaluation more, so that the
        // rates carried are those of the state, not of the last iterate).
        sys.rhs(t1, &z1, &mut f1)
            .map_err(|e| IntegrateError::from_rhs(e, t1))?;
        stats.rhs_evals += 1;
        let zd1 = zd + (z1 - z - zd * h) / (h * p.gamma);
        Ok((z1, zd1, f1))
    }
}

/// `(z, ż, F)` at one step end.
type State<const N: usize> = (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>);

/// The Jacobian and the factored iteration matrix kept between steps.
struct Work<const N: usize> {
    jac: SMatrix<f64, N, N>,
    /// The LU of `c I − α_f J` and its `c`.
    lu: Option<(Lu<N>, f64)>,
    /// `J` must be evaluated before the next step.
    stale: bool,
}

impl<const N: usize> Work<N> {
    fn new() -> Self {
        Self {
            jac: SMatrix::zeros(),
            lu: None,
            stale: true,
        }
    }

    fn refresh<S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t: f64,
        z: &SVector<f64, N>,
        stats: &mut Stats,
    ) -> Result<(), IntegrateError> {
        let own = sys
            .jacobian(t, z, &mut self.jac)
            .map_err(|e| IntegrateError::from_rhs(e, t))?;
        if !own {
            fd_jacobian(sys, t, z, &mut self.jac, &mut stats.rhs_evals)?;
        }
        if !self.jac.iter().all(|v| v.is_finite()) {
            return Err(IntegrateError::NonFinite {
                t,
                what: "Jacobian".into(),
            });
        }
        self.stale = false;
        self.lu = None;
        Ok(())
    }

    fn factor(
        &mut self,
        c: f64,
        alpha_f: f64,
        t: f64,
        stats: &mut Stats,
    ) -> Result<(), IntegrateError> {
        let a = SMatrix::<f64, N, N>::identity() * c - self.jac * alpha_f;
        let lu = Lu::new(a).ok_or_else(|| IntegrateError::Model {
            t,
            reason: "the Newton iteration matrix c I − α_f J is singular".into(),
        })?;
        stats.factorizations += 1;
        self.lu = Some((lu, c));
        Ok(())
    }
}

/// `∂F/∂z` by central differences, for a system without a Jacobian of its own.
fn fd_jacobian<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    z: &SVector<f64, N>,
    jac: &mut SMatrix<f64, N, N>,
    evals: &mut usize,
) -> Result<(), IntegrateError> {
    let (mut fp, mut fm) = (SVector::<f64, N>::zeros(), SVector::<f64, N>::zeros());
    for j in 0..N {
        // ε^(1/3): the step that balances truncation and round-off of a central difference.
        let dj = 6e-6 * z[j].abs().max(1.0);
        let (mut zp, mut zm) = (*z, *z);
        zp[j] += dj;
        zm[j] -= dj;
        sys.rhs(t, &zp, &mut fp)
            .and_then(|()| sys.rhs(t, &zm, &mut fm))
            .map_err(|e| IntegrateError::from_rhs(e, t))?;
        *evals += 2;
        jac.set_column(j, &((fp - fm) / (2.0 * dj)));
    }
    Ok(())
}

/// The generalized-α step as a [`FixedMethod`]: the algorithmic rate `ż` and `F` carried from
/// one step's end to the next's start (restarted as `ż = F` at a breakpoint), the Jacobian and
/// the factored iteration matrix kept while they serve.
pub struct AlphaMethod<const N: usize> {
    scheme: GeneralizedAlpha,
    work: Work<N>,
    rates: Option<(SVector<f64, N>, SVector<f64, N>)>,
}

impl<const N: usize, S: OdeSystem<N>> FixedMethod<N, S> for AlphaMethod<N> {
    fn step(
        &mut self,
        sys: &mut S,
        t: f64,
        z: &SVector<f64, N>,
        h: f64,
        stats: &mut Stats,
    ) -> Result<SVector<f64, N>, IntegrateError> {
        let (zd, fz) = match self.rates.take() {
            Some(r) => r,
            None => {
                let mut f = SVector::zeros();
                sys.rhs(t, z, &mut f)
                    .map_err(|e| IntegrateError::from_rhs(e, t))?;
                stats.rhs_evals += 1;
                (f, f)
            }
        };
        let (z1, zd1, f1) =
            self.scheme
                .step(sys, t, h, (z, &zd, &fz), &mut self.work, stats, None)?;
        // The carried rates stay those of the unprojected state: they differ by the
        // projection, within the Newton tolerance.
        self.rates = Some((zd1, f1));
        Ok(z1)
    }

    fn restart(&mut self) {
        self.rates = None;
    }

    fn new_state(&mut self) {
        self.rates = None;
        self.work.stale = true;
    }
}

impl Integrator for GeneralizedAlpha {
    type Solver<const N: usize, S: OdeSystem<N>> = FixedStep<N, S, AlphaMethod<N>>;

    fn solver<const N: usize, S: OdeSystem<N>>(
        &self,
        sys: S,
        t0: f64,
        y0: SVector<f64, N>,
        t_stop: f64,
    ) -> Result<Self::Solver<N, S>, IntegrateError> {
        self.check()?;
        let method = AlphaMethod {
            scheme: *self,
            work: Work::new(),
            rates: None,
        };
        Ok(FixedStep::new(
            sys,
            method,
            (self.h, self.max_steps),
            (t0, y0, t_stop),
            Stats::default(),
        ))
    }
}

/// `J = ∂F/∂z` of the full model's ODE `ż = [S(y) x; M(y)⁻¹ f(y, x, u)]` at `z = [y; x]`, from
/// the model's generated residual and kinematics Jacobians:
///
/// ```text
/// J = [ ∂(S x)/∂y        S(y)          ]
///     [ −M⁻¹ ∂E/∂y|ẋ     −M⁻¹ ∂E/∂x    ]     (E = M ẋ − f, at ẋ = M⁻¹ f)
/// ```
///
/// `dz` is `F(z)` (its `ẋ` part enters `∂E/∂y` through `∂M/∂y · ẋ`), `u` the loads at that time.
/// `Ok(false)`: the model has no Jacobian.
pub fn full_ode_jacobian<M, const NY: usize, const NX: usize, const N: usize>(
    model: &M,
    z: &SVector<f64, N>,
    dz: &SVector<f64, N>,
    u: &[f64],
    jac: &mut SMatrix<f64, N, N>,
) -> Result<bool, RhsError>
where
    M: FullModel<NY, NX>,
{
    let y = z.fixed_rows::<NY>(0).into_owned();
    let x = z.fixed_rows::<NX>(NY).into_owned();
    let xdot = dz.fixed_rows::<NX>(NY).into_owned();
    let (mut ry, mut rx) = (
        SMatrix::<f64, NX, NY>::zeros(),
        SMatrix::<f64, NX, NX>::zeros(),
    );
    let mut ky = SMatrix::<f64, NY, NY>::zeros();
    if model
        .residual_jacobian(&y, &x, &xdot, u, &mut ry, &mut rx)
        .and_then(|()| model.kinematics_jacobian(&y, &x, &mut ky))
        .is_none()
    {
        return Ok(false);
    }
    let mut m = SMatrix::<f64, NX, NX>::zeros();
    model.mass_matrix(&y, &mut m);
    let fac = Factorization::symmetric(m).ok_or(RhsError::SingularMassMatrix)?;
    jac.fill(0.0);
    jac.fixed_view_mut::<NY, NY>(0, 0).copy_from(&ky);
    // S(y): the kinematics is linear in x, so its columns are its values at unit vectors.
    let mut col = SVector::<f64, NY>::zeros();
    for j in 0..NX {
        let mut e = SVector::<f64, NX>::zeros();
        e[j] = 1.0;
        col.fill(0.0);
        model.kinematics(&y, &e, &mut col);
        jac.fixed_view_mut::<NY, 1>(0, NY + j).copy_from(&col);
    }
    for j in 0..NY + NX {
        let mut c: SVector<f64, NX> = if j < NY {
            -ry.column(j)
        } else {
            -rx.column(j - NY)
        };
        if !fac.solve_mut(&mut c) {
            return Err(RhsError::SingularMassMatrix);
        }
        jac.fixed_view_mut::<NX, 1>(NY, j).copy_from(&c);
    }
    Ok(true)
}
