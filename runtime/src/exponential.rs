//! Exponential Runge–Kutta for stiff elastic modes: the five-stage method of stiff order 4 of
//! Hochbruck & Ostermann (SIAM J. Numer. Anal. 43, 2005, eq. 5.19), with a fixed step.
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
//! frequencies (theory §6.2), the same condition under which the perturbation model holds.
//!
//! Why stiff order 4: Cox & Matthews' ETDRK4 (four stages) has classical order 4 but stiff order
//! 2. On the end-origin beam, whose rigid rows couple to the stiff modes through `L`, it erred by
//! 1.3e-3 m in R on the slew at h = 1e-2 s, converging at order 2.3; this scheme errs by 1e-7 m
//! there (`tests/integrator_order.rs`).
//!
//! theory §4.10 suggests an implicit (trapezoidal) scheme for a stiff first-order part
//! (`runtime::split`); this integrator is the alternative that keeps order 4 and needs no
//! solve per step, and it applies to the full model as much as to the perturbation model.
//!
//! Cost: `L` is block diagonal after a permutation when modes do not couple through it (the
//! mass-centre beam: one 2×2 block per mode), so the operators are stored by block and their
//! exponentials are taken block by block; a step costs five right-hand sides and eight passes
//! over the blocks (four of them products with `L`).

use crate::ode::{
    FixedMethod, FixedStep, IntegrateError, Integrator, OdeSystem, Stats, check_step,
};
use nalgebra::allocator::Allocator;
use nalgebra::linalg::balancing::{balance_parlett_reinsch, unbalance};
use nalgebra::{DMatrix, DefaultAllocator, Dim, Matrix1, Matrix2, OMatrix, SVector};
use std::ops::{Add, Mul, Sub};

/// Fixed-step exponential Runge–Kutta of stiff order 4 with `L` frozen at the initial state.
///
/// With `φ_j = φ_j(hL)`, `φ_j,½ = φ_j(hL/2)`, nodes `c = (0, ½, ½, 1, ½)` and stages
/// `U_i = e^{c_i hL} u + h Σ_j a_ij N(t + c_j h, U_j)`:
/// `a21 = ½φ1,½`; `a31 = ½φ1,½ − φ2,½`, `a32 = φ2,½`; `a41 = φ1 − 2φ2`, `a42 = a43 = φ2`;
/// `a52 = a53 = ½φ2,½ − φ3 + ¼φ2 − ½φ3,½`, `a54 = ¼φ2,½ − a52`, `a51 = ½φ1,½ − 2a52 − a54`;
/// `u₊ = e^{hL} u + h (b1 N1 + b4 N4 + b5 N5)` with `b1 = φ1 − 3φ2 + 4φ3`, `b4 = 4φ3 − φ2`,
/// `b5 = 4φ2 − 8φ3`.
///
/// Each interval between output times and load breakpoints is split into `⌈Δt/h⌉` equal
/// steps, as in [`crate::Rk4`]. Global error `O(h⁴)` in the non-stiff part, exact on `ż = L z`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpRk4 {
    /// Maximum step, s.
    pub h: f64,
    /// Step budget for the whole run.
    pub max_steps: usize,
}

impl ExpRk4 {
    /// The scheme with step `h` (s) and the default step budget of [`crate::Rk4`].
    pub fn new(h: f64) -> Self {
        Self {
            h,
            max_steps: crate::Rk4::DEFAULT_MAX_STEPS,
        }
    }
}

/// Indices into [`Operators`]'s values: `−L`, then `h a_ij` and `h b_i` of the
/// Hochbruck–Ostermann tableau (see [`ExpRk4`]; the step never needs `e^{hL}` itself).
const L_NEG: usize = 0;
const A21: usize = 1;
const A31: usize = 2;
const A32: usize = 3;
const A41: usize = 4;
const A42: usize = 5;
const A51: usize = 6;
const A52: usize = 7;
const A54: usize = 8;
const B1: usize = 9;
const B4: usize = 10;
const B5: usize = 11;
const N_OPS: usize = 12;

/// The operators of one step size, all block diagonal on the blocks of `L` (dense within a
/// block, zero across). Blocks are grouped by size: a mode uncoupled from the rest is a 2×2
/// block, a coordinate nothing acts on is 1×1, and both are applied with their entries in
/// registers and each state entry read once per block; larger blocks (modes coupled through
/// the rigid rows) are dense row-major. Each operator's values sit in their own arrays, so a
/// pass streams only the operators it uses.
struct Operators {
    h: f64,
    /// State index of each 1×1 block.
    singles: Vec<usize>,
    /// State indices `(i, j)` of each 2×2 block.
    pairs: Vec<[usize; 2]>,
    /// State indices of each larger block, sorted, and the offset of its values.
    dense: Vec<(Vec<usize>, usize)>,
    /// Per operator: 1×1 values, 2×2 values `[a_ii, a_ij, a_ji, a_jj]`, larger blocks row-major.
    single_val: [Vec<f64>; N_OPS],
    pair_val: [Vec<[f64; 4]>; N_OPS],
    dense_val: [Vec<f64>; N_OPS],
}

impl Operators {
    /// `out += Σ_k op_k x_k` for the `K` (operator, vector) pairs, in one pass.
    fn add_to<const N: usize, const K: usize>(
        &self,
        out: &mut SVector<f64, N>,
        terms: [(usize, &SVector<f64, N>); K],
    ) {
        for (b, &i) in self.singles.iter().enumerate() {
            let mut acc = out[i];
            for &(op, x) in &terms {
                acc += self.single_val[op][b] * x[i];
            }
            out[i] = acc;
        }
        for (b, &[i, j]) in self.pairs.iter().enumerate() {
            let (mut ai, mut aj) = (out[i], out[j]);
            for &(op, x) in &terms {
                let [a, bb, c, d] = self.pair_val[op][b];
                let (xi, xj) = (x[i], x[j]);
                ai += a * xi + bb * xj;
                aj += c * xi + d * xj;
            }
            out[i] = ai;
            out[j] = aj;
        }
        for (idx, offset) in &self.dense {
            let m = idx.len();
            // Gather the block's entries of each vector once, so that every row is a dot
            // product of two contiguous slices.
            let mut gathered = [[0.0; N]; K];
            for (g, &(_, x)) in gathered.iter_mut().zip(&terms) {
                for (gc, &j) in g.iter_mut().zip(idx) {
                    *gc = x[j];
                }
            }
            for (r, &i) in idx.iter().enumerate() {
                let mut acc = out[i];
                for (g, &(op, _)) in gathered.iter().zip(&terms) {
                    let row = &self.dense_val[op][offset + r * m..offset + (r + 1) * m];
                    acc += dot(row, &g[..m]);
                }
                out[i] = acc;
            }
        }
    }

    /// `f −= L z` in place (the nonlinear remainder from a right-hand side).
    fn subtract_linear<const N: usize>(&self, z: &SVector<f64, N>, f: &mut SVector<f64, N>) {
        self.add_to(f, [(L_NEG, z)]);
    }
}

/// `Σ a_k b_k` in four independent lanes, which the compiler vectorises (a single running sum
/// must keep its order and does not).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let lanes = a4.zip(b4).fold([0.0; 4], |mut acc, (x, y)| {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
        acc
    });
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + tail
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

/// `[e^{2A}, φ1(2A), φ2(2A), φ3(2A)]` from the functions of `A`, by the doubling formulas
/// `φ_k(2A) = 2^{-k} (e^A φ_k(A) + Σ_{j=1..k} φ_j(A) / (k−j)!)`.
fn double<T>([e, p1, p2, p3]: [T; 4]) -> [T; 4]
where
    T: Clone + Add<Output = T> + Mul<Output = T> + Mul<f64, Output = T>,
{
    [
        e.clone() * e.clone(),
        (e.clone() * p1.clone() + p1.clone()) * 0.5,
        (e.clone() * p2.clone() + p1.clone() + p2.clone()) * 0.25,
        (e * p3.clone() + p1 * 0.5 + p2 + p3) * 0.125,
    ]
}

/// `[e^A, φ1(A), φ2(A), φ3(A)]` of one block: balanced, scaled by `2^{-s}` to norm ≤ ½,
/// summed as Taylor series `φ_k(X) = Σ_j X^j / (j+k)!` (16 terms, truncation ≲ 1e-19), then
/// doubled `s` times. For blocks of one or two coordinates (one per mode: almost all of a
/// flexible body's) `D` is a fixed size and all of it is on the stack; a larger block costs
/// about `16 + 4s` products of its size, against the augmented exponential's products of
/// four times its size (Al-Mohy & Higham), whose allocations had dominated the set-up.
fn phi_scaled_taylor<D: Dim>(a: &OMatrix<f64, D, D>) -> [OMatrix<f64, D, D>; 4]
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let (rows, cols) = a.shape_generic();
    // Balancing never ends on a non-finite entry, nor on one whose square overflows (nalgebra's
    // loops halve an infinite column norm for ever): a state that ran away must reach the
    // caller's finiteness check, not hang. No model's `h L` comes near 1e150.
    if a.iter().any(|v| !(v.abs() < 1e150)) {
        return std::array::from_fn(|_| OMatrix::from_element_generic(rows, cols, f64::NAN));
    }
    let mut b = a.clone();
    let d = balance_parlett_reinsch(&mut b);
    // ‖B‖∞, the largest absolute row sum.
    let norm = b
        .row_iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if !norm.is_finite() {
        // Reported by the caller's finiteness check.
        return std::array::from_fn(|_| OMatrix::from_element_generic(rows, cols, f64::NAN));
    }
    let doublings = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let x = b * 0.5f64.powi(doublings);
    const TERMS: usize = 16;
    // 1/(j+k)! for j < TERMS, k ≤ 3.
    let mut inv_fact = [1.0; TERMS + 3];
    for i in 1..inv_fact.len() {
        inv_fact[i] = inv_fact[i - 1] / i as f64;
    }
    let mut phi: [OMatrix<f64, D, D>; 4] =
        std::array::from_fn(|_| OMatrix::zeros_generic(rows, cols));
    let mut power = OMatrix::<f64, D, D>::identity_generic(rows, cols);
    for j in 0..TERMS {
        for (k, p) in phi.iter_mut().enumerate() {
            *p += &power * inv_fact[j + k];
        }
        power = &power * &x;
    }
    for _ in 0..doublings {
        phi = double(phi);
    }
    for p in &mut phi {
        unbalance(p, &d);
    }
    phi
}

/// The operators `[−L, h a_ij…, h b_i…]` of one block from its `L` and the φ-functions of
/// `hL/2` (those of `hL` follow by doubling).
fn tableau<T>(lb: T, half: [T; 4], h: f64) -> [T; N_OPS]
where
    T: Clone + Add<Output = T> + Sub<Output = T> + Mul<Output = T> + Mul<f64, Output = T>,
{
    let [_, p1, p2, p3] = double(half.clone());
    let [_, p1h, p2h, p3h] = half;
    let a52 = p2h.clone() * 0.5 - p3.clone() + p2.clone() * 0.25 - p3h * 0.5;
    let a54 = p2h.clone() * 0.25 - a52.clone();
    [
        lb * -1.0,
        p1h.clone() * (0.5 * h),
        (p1h.clone() * 0.5 - p2h.clone()) * h,
        p2h.clone() * h,
        (p1.clone() - p2.clone() * 2.0) * h,
        p2.clone() * h,
        (p1h * 0.5 - a52.clone() * 2.0 - a54.clone()) * h,
        a52 * h,
        a54 * h,
        (p1.clone() - p2.clone() * 3.0 + p3.clone() * 4.0) * h,
        (p3.clone() * 4.0 - p2.clone()) * h,
        (p2 * 4.0 - p3 * 8.0) * h,
    ]
}

impl Operators {
    /// The operators for step `h` from `L` given as sparse rows.
    fn new(l_rows: &[Vec<(usize, f64)>], h: f64) -> Result<Self, IntegrateError> {
        let mut out = Self {
            h,
            singles: Vec::new(),
            pairs: Vec::new(),
            dense: Vec::new(),
            single_val: std::array::from_fn(|_| Vec::new()),
            pair_val: std::array::from_fn(|_| Vec::new()),
            dense_val: std::array::from_fn(|_| Vec::new()),
        };
        let not_finite = || IntegrateError::InvalidSetting {
            reason: format!(
                "exponential of h·L is not finite at h = {h} (L has an unstable eigenvalue of \
                 size ≳ 700/h)"
            ),
        };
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
            match m {
                1 => {
                    let l = Matrix1::new(lb[(0, 0)]);
                    let ops = tableau(l, phi_scaled_taylor(&(l * (0.5 * h))), h);
                    if ops.iter().any(|op| !op[0].is_finite()) {
                        return Err(not_finite());
                    }
                    out.singles.push(idx[0]);
                    for (dst, op) in out.single_val.iter_mut().zip(&ops) {
                        dst.push(op[0]);
                    }
                }
                2 => {
                    let l = Matrix2::from_fn(|r, c| lb[(r, c)]);
                    let ops = tableau(l, phi_scaled_taylor(&(l * (0.5 * h))), h);
                    if ops.iter().any(|op| op.iter().any(|v| !v.is_finite())) {
                        return Err(not_finite());
                    }
                    out.pairs.push([idx[0], idx[1]]);
                    for (dst, op) in out.pair_val.iter_mut().zip(&ops) {
                        dst.push([op[(0, 0)], op[(0, 1)], op[(1, 0)], op[(1, 1)]]);
                    }
                }
                _ => {
                    let ops = tableau(lb.clone(), phi_scaled_taylor(&(&lb * (0.5 * h))), h);
                    if ops.iter().any(|op| op.iter().any(|v| !v.is_finite())) {
                        return Err(not_finite());
                    }
                    out.dense.push((idx, out.dense_val[0].len()));
                    for (dst, op) in out.dense_val.iter_mut().zip(&ops) {
                        dst.extend(op.transpose().iter());
                    }
                }
            }
        }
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
    /// One step of length `h` from `(t, u)`, with operators built for a step within 1e-9 of
    /// `h` (the stage times use `h` itself, so that a step into a breakpoint ends before it).
    fn step<const N: usize, S: OdeSystem<N>>(
        ops: &Operators,
        sys: &mut S,
        t: f64,
        h: f64,
        u: &SVector<f64, N>,
        evals: &mut usize,
    ) -> Result<SVector<f64, N>, IntegrateError> {
        // In increments `d_i = U_i − u`: the rows of the tableau sum to `c_i φ1(c_i hL)`, and
        // `h c_i φ1(c_i hL) L = e^{c_i hL} − I`, so `U_i = u + Σ_j a_ij g_j` with
        // `g_j = F(U_j) − L d_j` (`g_1 = F(u)`). That needs neither `e^{hL}u` nor `e^{hL/2}u`
        // nor `L u`: eight passes over the blocks per step instead of twelve.
        let mut rhs = |t: f64, z: &SVector<f64, N>| -> Result<SVector<f64, N>, _> {
            let mut f = SVector::zeros();
            sys.rhs(t, z, &mut f)
                .map_err(|e| IntegrateError::from_rhs(e, t))?;
            *evals += 1;
            Ok(f)
        };
        let g1 = rhs(t, u)?;
        let mut rates = |t: f64, d: &SVector<f64, N>| -> Result<SVector<f64, N>, _> {
            let mut f = rhs(t, &(u + d))?;
            ops.subtract_linear(d, &mut f);
            Ok(f)
        };
        let mut d = SVector::zeros();
        ops.add_to(&mut d, [(A21, &g1)]);
        let g2 = rates(t + 0.5 * h, &d)?;
        d = SVector::zeros();
        ops.add_to(&mut d, [(A31, &g1), (A32, &g2)]);
        let g3 = rates(t + 0.5 * h, &d)?;
        let g23 = g2 + g3;
        d = SVector::zeros();
        ops.add_to(&mut d, [(A41, &g1), (A42, &g23)]);
        let g4 = rates(t + h, &d)?;
        d = SVector::zeros();
        ops.add_to(&mut d, [(A51, &g1), (A52, &g23), (A54, &g4)]);
        let g5 = rates(t + 0.5 * h, &d)?;
        let mut next = *u;
        ops.add_to(&mut next, [(B1, &g1), (B4, &g4), (B5, &g5)]);
        Ok(next)
    }
}

/// The exponential RK4 step as a [`FixedMethod`]: `L` frozen at the start (kept across a
/// restart: any `L` gives a consistent method), the operators of the last step length.
pub struct ExpMethod {
    l_rows: Vec<Vec<(usize, f64)>>,
    ops: Option<Operators>,
}

impl<const N: usize, S: OdeSystem<N>> FixedMethod<N, S> for ExpMethod {
    fn step(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &SVector<f64, N>,
        h: f64,
        stats: &mut Stats,
    ) -> Result<SVector<f64, N>, IntegrateError> {
        // Equal output intervals give steps equal to round-off: keep the operators.
        if self.ops.as_ref().is_none_or(|o| (o.h - h).abs() > 1e-9 * h) {
            self.ops = Some(Operators::new(&self.l_rows, h)?);
        }
        let ops = self.ops.as_ref().expect("operators were just built");
        ExpRk4::step(ops, sys, t, h, y, &mut stats.rhs_evals)
    }
}

impl Integrator for ExpRk4 {
    type Solver<const N: usize, S: OdeSystem<N>> = FixedStep<N, S, ExpMethod>;

    fn solver<const N: usize, S: OdeSystem<N>>(
        &self,
        mut sys: S,
        t0: f64,
        y0: SVector<f64, N>,
        t_stop: f64,
    ) -> Result<Self::Solver<N, S>, IntegrateError> {
        check_step("exponential RK4", self.h)?;
        let mut stats = Stats::default();
        let l_rows = linear_part(&mut sys, t0, &y0, &mut stats.rhs_evals)?;
        let method = ExpMethod { l_rows, ops: None };
        Ok(FixedStep::new(
            sys,
            method,
            (self.h, self.max_steps),
            (t0, y0, t_stop),
            stats,
        ))
    }
}

#[cfg(test)]
mod tests;
