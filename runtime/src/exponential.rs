//! Exponential Runge–Kutta for stiff elastic modes: Cox & Matthews' ETDRK4 (J. Comput. Phys.
//! 176, 2002) with a fixed step.
//!
//! The system is split as `ż = F(t, z) = L z + N(t, z)` where `L` is the Jacobian of `F` at the
//! initial state (central differences, once per run). The stiff part of a flexible body, the
//! modal stiffness `Λ` with frequencies far above the rigid motion, sits in `L` and is
//! integrated exactly through `e^{hL}` and the `φ` functions; what is left in `N` (rotation of
//! the kinematics, gyroscopic and centrifugal terms, loads) varies on the rigid time scale and is
//! what limits the step. With `L = 0` the scheme is a fourth-order Runge–Kutta method.
//!
//! Any `L` gives a consistent method (`N` absorbs the difference); only its stiffness matters.
//! That is why freezing it at `t0` is sound while the rigid rates stay small against the elastic
//! frequencies (THEORY 6.2), the same condition under which the perturbation model holds.
//!
//! Cost: `L` is block diagonal after a permutation when modes do not couple through it (the
//! mass-centre beam: one 2×2 block per mode), so the operators are stored on that pattern and
//! their exponentials are taken block by block; a step costs four right-hand sides plus eight
//! passes over the pattern.

use crate::ode::{
    IntegrateError, Integrator, OdeSystem, Outcome, Stats, check_outputs, first_non_finite,
};
use nalgebra::{DMatrix, SVector};
use std::ops::ControlFlow;

/// Fixed-step ETDRK4 with `L` frozen at the initial state.
///
/// Each interval between output times is split into `⌈Δt/h⌉` equal steps, as in
/// [`crate::Rk4`]. Global error `O(h⁴)` in the non-stiff part, exact on `ż = L z`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpRk4 {
    /// Maximum step, s.
    pub h: f64,
    /// Step budget for the whole run.
    pub max_steps: usize,
}

impl ExpRk4 {
    /// ETDRK4 with step `h` (s) and the default step budget of [`crate::Rk4`].
    pub fn new(h: f64) -> Self {
        Self {
            h,
            max_steps: crate::Rk4::DEFAULT_MAX_STEPS,
        }
    }
}

/// Indices into [`Operators`]'s values: `L`, `e^{hL}`, `e^{hL/2}`, `(h/2) φ1(hL/2)` and the
/// final-stage weights `h(φ1 − 3φ2 + 4φ3)`, `2h(φ2 − 2φ3)`, `h(4φ3 − φ2)` (all at `hL`).
const L: usize = 0;
const E: usize = 1;
const E_HALF: usize = 2;
const P_HALF: usize = 3;
const W_U: usize = 4;
const W_AB: usize = 5;
const W_C: usize = 6;
const N_OPS: usize = 7;

/// The operators of one step size, all on the block pattern of `L` (dense within a block,
/// zero across blocks), in compressed rows with the seven values side by side, so that a
/// stage's sum of products is one pass over the pattern.
struct Operators {
    h: f64,
    row_start: Vec<usize>,
    col: Vec<usize>,
    val: Vec<[f64; N_OPS]>,
}

impl Operators {
    /// `Σ_k op_k x_k` for the `K` (operator, vector) pairs, in one pass.
    fn apply<const N: usize, const K: usize>(
        &self,
        terms: [(usize, &SVector<f64, N>); K],
    ) -> SVector<f64, N> {
        let mut out = SVector::<f64, N>::zeros();
        for (i, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for k in self.row_start[i]..self.row_start[i + 1] {
                let (j, v) = (self.col[k], &self.val[k]);
                for (op, x) in &terms {
                    acc += v[*op] * x[j];
                }
            }
            *o = acc;
        }
        out
    }
}

/// Connected components of the sparsity graph of `L` (union–find), each sorted.
fn blocks(pattern: &[Vec<(usize, f64)>]) -> Vec<Vec<usize>> {
    let n = pattern.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for (i, row) in pattern.iter().enumerate() {
        for &(j, _) in row {
            let (a, b) = (root(&mut parent, i), root(&mut parent, j));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        let r = root(&mut parent, i);
        groups[r].push(i);
    }
    groups.into_iter().filter(|g| !g.is_empty()).collect()
}

/// `[e^A, φ1(A), …, φp(A)]` from one exponential of the augmented matrix
/// `[[A, I, 0…], [0, 0, I…], …, [0…0]]` of size `(p+1)m` (Al-Mohy & Higham 2011, Thm 2.1).
fn phi_functions(a: &DMatrix<f64>, p: usize) -> Vec<DMatrix<f64>> {
    let m = a.nrows();
    let mut aug = DMatrix::<f64>::zeros((p + 1) * m, (p + 1) * m);
    aug.view_mut((0, 0), (m, m)).copy_from(a);
    for k in 0..p {
        for i in 0..m {
            aug[(k * m + i, (k + 1) * m + i)] = 1.0;
        }
    }
    let ex = aug.exp();
    (0..=p)
        .map(|k| ex.view((0, k * m), (m, m)).into_owned())
        .collect()
}

impl Operators {
    /// The operators for step `h` from `L` given as sparse rows.
    fn new(l_rows: &[Vec<(usize, f64)>], h: f64) -> Result<Self, IntegrateError> {
        let n = l_rows.len();
        let mut rows: Vec<Vec<(usize, [f64; N_OPS])>> = vec![Vec::new(); n];
        for idx in blocks(l_rows) {
            let m = idx.len();
            let pos = |j: usize| {
                idx.binary_search(&j)
                    .expect("L couples only within a block")
            };
            let mut lb = DMatrix::<f64>::zeros(m, m);
            for (r, &i) in idx.iter().enumerate() {
                for &(j, v) in &l_rows[i] {
                    lb[(r, pos(j))] = v;
                }
            }
            let full = phi_functions(&(&lb * h), 3);
            let half = phi_functions(&(&lb * (0.5 * h)), 1);
            let ops = [
                lb.clone(),
                full[0].clone(),
                half[0].clone(),
                &half[1] * (0.5 * h),
                (&full[1] - &full[2] * 3.0 + &full[3] * 4.0) * h,
                (&full[2] - &full[3] * 2.0) * (2.0 * h),
                (&full[3] * 4.0 - &full[2]) * h,
            ];
            if ops.iter().any(|op| op.iter().any(|v| !v.is_finite())) {
                return Err(IntegrateError::InvalidSetting {
                    reason: format!(
                        "exponential of h·L is not finite at h = {h} (L has an unstable \
                         eigenvalue of size ≳ 700/h)"
                    ),
                });
            }
            for (r, &i) in idx.iter().enumerate() {
                rows[i] = idx
                    .iter()
                    .enumerate()
                    .map(|(c, &j)| (j, std::array::from_fn(|k| ops[k][(r, c)])))
                    .filter(|(_, v)| v.iter().any(|x| *x != 0.0))
                    .collect();
            }
        }
        let mut out = Self {
            h,
            row_start: Vec::with_capacity(n + 1),
            col: Vec::new(),
            val: Vec::new(),
        };
        for row in rows {
            out.row_start.push(out.col.len());
            for (j, v) in row {
                out.col.push(j);
                out.val.push(v);
            }
        }
        out.row_start.push(out.col.len());
        Ok(out)
    }
}

/// `L = ∂F/∂z` at `(t, z)` by central differences, as sparse rows. Entries at the round-off
/// level of the differences are dropped, so that uncoupled coordinates stay in separate blocks
/// (generated models prune structural zeros, so most absent entries are exact zeros already).
fn linear_part<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    z: &SVector<f64, N>,
    evals: &mut usize,
) -> Result<Vec<Vec<(usize, f64)>>, IntegrateError> {
    let mut rows = vec![Vec::new(); N];
    let (mut fp, mut fm) = (SVector::<f64, N>::zeros(), SVector::<f64, N>::zeros());
    for j in 0..N {
        let dj = 1e-6 * z[j].abs().max(1.0);
        let (mut zp, mut zm) = (*z, *z);
        zp[j] += dj;
        zm[j] -= dj;
        sys.rhs(t, &zp, &mut fp)
            .and_then(|()| sys.rhs(t, &zm, &mut fm))
            .map_err(|e| IntegrateError::from_rhs(e, t))?;
        *evals += 2;
        for i in 0..N {
            let d = (fp[i] - fm[i]) / (2.0 * dj);
            let noise = 1e3 * f64::EPSILON * (fp[i].abs() + fm[i].abs()) / (2.0 * dj);
            if !d.is_finite() {
                return Err(IntegrateError::NonFinite {
                    t,
                    what: format!("Jacobian entry ({i}, {j})"),
                });
            }
            if d.abs() > noise {
                rows[i].push((j, d));
            }
        }
    }
    for row in &mut rows {
        row.sort_by_key(|&(j, _)| j);
    }
    Ok(rows)
}

impl ExpRk4 {
    /// One ETDRK4 step from `(t, u)`.
    fn step<const N: usize, S: OdeSystem<N>>(
        ops: &Operators,
        sys: &mut S,
        t: f64,
        u: &SVector<f64, N>,
        evals: &mut usize,
    ) -> Result<SVector<f64, N>, IntegrateError> {
        let h = ops.h;
        let mut nonlinear = |t: f64, z: &SVector<f64, N>| -> Result<SVector<f64, N>, _> {
            let mut f = SVector::zeros();
            sys.rhs(t, z, &mut f)
                .map_err(|e| IntegrateError::from_rhs(e, t))?;
            *evals += 1;
            Ok(f - ops.apply([(L, z)]))
        };
        let nu = nonlinear(t, u)?;
        let a = ops.apply([(E_HALF, u), (P_HALF, &nu)]);
        let na = nonlinear(t + 0.5 * h, &a)?;
        let b = ops.apply([(E_HALF, u), (P_HALF, &na)]);
        let nb = nonlinear(t + 0.5 * h, &b)?;
        let c = ops.apply([(E_HALF, &a), (P_HALF, &(nb * 2.0 - nu))]);
        let nc = nonlinear(t + h, &c)?;
        let next = ops.apply([(E, u), (W_U, &nu), (W_AB, &(na + nb)), (W_C, &nc)]);
        Ok(next)
    }
}

impl Integrator for ExpRk4 {
    fn integrate<const N: usize, S, O>(
        &self,
        sys: &mut S,
        t0: f64,
        y0: SVector<f64, N>,
        t_out: &[f64],
        mut observer: O,
    ) -> Result<Outcome<N>, IntegrateError>
    where
        S: OdeSystem<N>,
        O: FnMut(f64, &SVector<f64, N>) -> ControlFlow<()>,
    {
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(IntegrateError::InvalidSetting {
                reason: format!(
                    "exponential RK4 step must be positive and finite, got {}",
                    self.h
                ),
            });
        }
        check_outputs(t0, t_out)?;
        let f0 = sys.factorizations();
        let mut stats = Stats::default();
        let l_rows = linear_part(sys, t0, &y0, &mut stats.rhs_evals)?;
        let mut ops: Option<Operators> = None;
        let (mut t, mut y) = (t0, y0);
        let mut stopped = false;
        for &tout in t_out {
            let span = tout - t;
            if span > 0.0 {
                let n = ((span / self.h) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
                let h = span / n as f64;
                // Equal output intervals give steps equal to round-off: keep the operators.
                let ops = match ops.take() {
                    Some(o) if (o.h - h).abs() <= 1e-9 * h => ops.insert(o),
                    _ => ops.insert(Operators::new(&l_rows, h)?),
                };
                for i in 0..n {
                    if stats.steps >= self.max_steps {
                        return Err(IntegrateError::MaxSteps {
                            t,
                            max_steps: self.max_steps,
                        });
                    }
                    let y1 = Self::step(ops, sys, t, &y, &mut stats.rhs_evals)?;
                    let t1 = if i + 1 == n { tout } else { t + h };
                    if let Some(k) = first_non_finite(&y1) {
                        return Err(IntegrateError::NonFinite {
                            t: t1,
                            what: format!("state component {k}"),
                        });
                    }
                    t = t1;
                    y = y1;
                    stats.steps += 1;
                }
            }
            if observer(t, &y).is_break() {
                stopped = true;
                break;
            }
        }
        stats.factorizations = sys.factorizations() - f0;
        Ok(Outcome {
            t,
            y,
            stats,
            stopped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::RhsError;
    use nalgebra::{Vector1, Vector2};

    /// `q̈ + ω² q = cos(t)` with `ω = 1e4`: exact solution
    /// `q = A cos ωt + B sin ωt + cos t / (ω² − 1)`.
    struct StiffForced {
        omega: f64,
    }
    impl OdeSystem<2> for StiffForced {
        fn rhs(&mut self, t: f64, z: &Vector2<f64>, dz: &mut Vector2<f64>) -> Result<(), RhsError> {
            dz[0] = z[1];
            dz[1] = -self.omega * self.omega * z[0] + t.cos();
            Ok(())
        }
    }

    fn stiff_exact(omega: f64, t: f64) -> Vector2<f64> {
        // q(0) = 1e-3, q̇(0) = 0.
        let p = 1.0 / (omega * omega - 1.0);
        let a = 1e-3 - p;
        Vector2::new(
            a * (omega * t).cos() + p * t.cos(),
            -a * omega * (omega * t).sin() - p * t.sin(),
        )
    }

    #[test]
    fn stiff_oscillator_is_integrated_at_steps_far_beyond_the_explicit_limit() {
        // ω h = 1000: RK4 is unstable for ω h > 2.8.
        let omega = 1e4;
        let z0 = Vector2::new(1e-3, 0.0);
        let out = ExpRk4::new(0.1)
            .integrate(&mut StiffForced { omega }, 0.0, z0, &[1.0], |_, _| {
                ControlFlow::Continue(())
            })
            .unwrap();
        let exact = stiff_exact(omega, 1.0);
        // Displacement to 1e-10 of the amplitude; the velocity is ω times larger.
        assert!(
            (out.y[0] - exact[0]).abs() < 1e-12,
            "{} vs {}",
            out.y[0],
            exact[0]
        );
        assert!(
            (out.y[1] - exact[1]).abs() < 1e-8,
            "{} vs {}",
            out.y[1],
            exact[1]
        );
        assert_eq!(out.stats.steps, 10);
        assert_eq!(out.stats.rhs_evals, 4 + 4 * 10);
    }

    #[test]
    fn rk4_diverges_on_the_same_problem() {
        let z0 = Vector2::new(1e-3, 0.0);
        let out = crate::Rk4::new(0.1)
            .integrate(&mut StiffForced { omega: 1e4 }, 0.0, z0, &[1.0], |_, _| {
                ControlFlow::Continue(())
            })
            .unwrap();
        assert!(out.y[0].abs() > 1e50, "{}", out.y[0]);
    }

    /// `ẏ = −y² + sin t`: no linear part at `y = 0`, so ETDRK4 is a plain fourth-order RK.
    struct Riccati;
    impl OdeSystem<1> for Riccati {
        fn rhs(&mut self, t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
            dy[0] = -y[0] * y[0] + t.sin();
            Ok(())
        }
    }

    /// `ẏ = −50 y + y² + sin t` from `y(0) = 0.1`: stiff linear part plus a nonlinearity.
    struct StiffRiccati;
    impl OdeSystem<1> for StiffRiccati {
        fn rhs(&mut self, t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
            dy[0] = -50.0 * y[0] + y[0] * y[0] + t.sin();
            Ok(())
        }
    }

    fn end<S: OdeSystem<1>>(sys: &mut S, y0: f64, integ: &impl Integrator) -> f64 {
        integ
            .integrate(sys, 0.0, Vector1::new(y0), &[2.0], |_, _| {
                ControlFlow::Continue(())
            })
            .unwrap()
            .y[0]
    }

    /// Errors at the end for h = 0.1 / 2^k, k = 0..4.
    fn errors<S: OdeSystem<1>>(mut sys: S, y0: f64) -> Vec<f64> {
        let reference = end(&mut sys, y0, &crate::Dopri5::new(1e-14, 1e-16));
        [0.1, 0.05, 0.025, 0.0125, 0.00625]
            .iter()
            .map(|&h| (end(&mut sys, y0, &ExpRk4::new(h)) - reference).abs())
            .collect()
    }

    fn slope(e_coarse: f64, e_fine: f64, halvings: i32) -> f64 {
        (e_coarse / e_fine).log2() / f64::from(halvings)
    }

    #[test]
    fn fourth_order_without_and_with_a_stiff_linear_part() {
        let plain = errors(Riccati, 0.0);
        let s = slope(plain[0], plain[4], 4);
        assert!((s - 4.0).abs() < 0.15, "non-stiff order {s}: {plain:?}");
        // Measured 4.3e-8 … 7.1e-12: while hλ ≥ 1 the error falls more slowly (the stiff order
        // reduction of Cox–Matthews, Hochbruck & Ostermann 2005) but is already 50× below the
        // non-stiff one at h = 0.1; order 4 returns as hλ → 0.
        let stiff = errors(StiffRiccati, 0.1);
        let s = slope(stiff[2], stiff[4], 2);
        assert!((s - 4.0).abs() < 0.4, "stiff-linear order {s}: {stiff:?}");
        assert!(stiff[0] < 1e-7, "{stiff:?}");
    }

    #[test]
    fn uncoupled_coordinates_stay_in_separate_blocks() {
        let pattern = vec![vec![(2, 1.0)], vec![(1, -3.0)], vec![(0, -4.0)], vec![]];
        assert_eq!(blocks(&pattern), vec![vec![0, 2], vec![1], vec![3]]);
    }

    #[test]
    fn a_bad_step_is_an_error() {
        let r =
            ExpRk4::new(-1.0).integrate(&mut Riccati, 0.0, Vector1::new(0.0), &[1.0], |_, _| {
                ControlFlow::Continue(())
            });
        assert!(matches!(r, Err(IntegrateError::InvalidSetting { .. })));
    }
}
