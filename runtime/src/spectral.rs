//! The spectral monitor (theory §6.1, 6.3): eigenvalues of the frozen-coefficient first-order
//! system `ż1 = A z1 + b`, `z1 = [y1; x1]`, at one operating point of the zero-order motion,
//!
//! ```text
//! A = [[∂ẏ1/∂y1, ∂ẏ1/∂x1], [−M̂0⁻¹ K̂, −M̂0⁻¹ D]]
//! ```
//!
//! (the same `A` as [`crate::split`]). An eigenvalue other than the rigid-body ones with
//! `Re λ > tolerance` is a growing first-order solution: the spin-softening divergence of a
//! body without geometric stiffening (6.1) or an unstable rigid motion (6.3).
//!
//! **Which eigenvalues are rigid.** A free body's first-order system has, per rigid degree of
//! freedom, a shift and a momentum change (planar spin Ω: `0` four times, `±iΩ` for the linear
//! momentum seen in the body frame). They are told apart from the elastic ones by their
//! eigenvectors, not by their values: the mass-weighted share of the rigid coordinates
//! `Σ_rigid w_i (|y1_i|² + |x1_i|²) / Σ w_i (…)` (with `w_i = M̂0_ii`) is above one half for a
//! rigid eigenvector and below for an elastic one. Comparing with the rigid system's spectrum
//! would need a match of values, which breaks exactly when a rigid and an elastic eigenvalue
//! come close; the share does not, and it also names the carrying mode (the elastic coordinate
//! with the largest weighted component).
//!
//! The analysis works on any subset of the first-order coordinates (indices into `z1`): a run
//! with prescribed rigid coordinates removes their `y1` and `x1` entries (they are zero) and
//! passes the rest.

use crate::linalg::Factorization;
use crate::model::{FirstOrderModel, OperatingPoint};
use nalgebra::{Complex, DMatrix, DVector, SMatrix, SVector};

/// An eigenvalue of the first-order system with its classification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eigen {
    /// The eigenvalue, 1/s.
    pub value: Complex<f64>,
    /// Mass-weighted share of the rigid coordinates in its eigenvector (0 to 1).
    pub rigid_share: f64,
    /// The elastic coordinate with the largest weighted component (index into `q`), if the
    /// eigenvector has any elastic part.
    pub mode: Option<usize>,
}

impl Eigen {
    /// Whether this is a rigid-body eigenvalue (`rigid_share > ½`).
    pub fn is_rigid(&self) -> bool {
        self.rigid_share > 0.5
    }
}

/// What each entry of `z1 = [y1; x1]` is: rigid (`None`) or elastic coordinate `q_m` /
/// velocity `p_m` (`Some(m)`), and its weight (`M̂0_ii` of its coordinate).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Per entry of `z1`: the mode it belongs to, `None` for a rigid entry.
    pub mode: Vec<Option<usize>>,
    /// Per entry of `z1`: the weight of its coordinate.
    pub weight: Vec<f64>,
}

impl Layout {
    /// The layout of a body whose `y1` and `x1` both list `rigid` rigid entries and then the
    /// modes in order (planar: `[Rx1, Ry1, θ1, q1]`, `[Vx1, Vy1, ω1, p1]`), weights from the
    /// diagonal of `M̂0` (`m0hat`, `n × n` with `n = y1.len() = x1.len()`).
    pub fn matched(rigid: usize, m0hat: &DMatrix<f64>) -> Self {
        let n = m0hat.nrows();
        let one = (0..n).map(|i| i.checked_sub(rigid));
        Self {
            mode: one.clone().chain(one).collect(),
            weight: (0..2 * n).map(|i| m0hat[(i % n, i % n)].abs()).collect(),
        }
    }
}

/// `A` of the first-order system at `at`, with `M̂0` factorised in `m0hat`; `None` if a
/// solve with `M̂0` fails or an entry is not finite.
pub fn first_order_matrix<
    F,
    const NY0: usize,
    const NX0: usize,
    const NY1: usize,
    const NX1: usize,
>(
    first: &F,
    m0hat: &Factorization<NX1>,
    at: &OperatingPoint<'_, NY0, NX0>,
) -> Option<DMatrix<f64>>
where
    F: FirstOrderModel<NY0, NX0, NY1, NX1>,
{
    let mut d = SMatrix::<f64, NX1, NX1>::zeros();
    first.damping(at, &mut d);
    let mut k = SMatrix::<f64, NX1, NY1>::zeros();
    first.stiffness(at, &mut k);
    let n1 = NY1 + NX1;
    let mut a = DMatrix::<f64>::zeros(n1, n1);
    // The kinematics is linear in (y1, x1): its columns are its values at unit vectors.
    for c in 0..n1 {
        let (mut y1, mut x1) = (SVector::<f64, NY1>::zeros(), SVector::<f64, NX1>::zeros());
        if c < NY1 {
            y1[c] = 1.0;
        } else {
            x1[c - NY1] = 1.0;
        }
        let mut yd1 = SVector::<f64, NY1>::zeros();
        first.kinematics(at, &y1, &x1, &mut yd1);
        let mut col = if c < NY1 {
            -k.column(c).into_owned()
        } else {
            -d.column(c - NY1).into_owned()
        };
        if !m0hat.solve_mut(&mut col) {
            return None;
        }
        for r in 0..NY1 {
            a[(r, c)] = yd1[r];
        }
        for r in 0..NX1 {
            a[(NY1 + r, c)] = col[r];
        }
    }
    a.iter().all(|v| v.is_finite()).then_some(a)
}

/// The eigenvalues of `a` restricted to the entries `retained` (indices into `z1`), `None` if
/// the real Schur iteration does not converge or `a` is not finite.
pub fn eigenvalues(a: &DMatrix<f64>, retained: &[usize]) -> Option<Vec<Complex<f64>>> {
    let r = a.select_rows(retained).select_columns(retained);
    if !r.iter().all(|v| v.is_finite()) {
        return None;
    }
    let schur = nalgebra::Schur::try_new(r, f64::EPSILON, 100 * retained.len().max(10))?;
    Some(schur.complex_eigenvalues().iter().copied().collect())
}

/// The eigenvector of `a[retained, retained]` for the eigenvalue `lambda`, by two steps of
/// inverse iteration with a shift just off `lambda` (the matrix is small; no library offers
/// eigenvectors of a general real matrix).
fn eigenvector(
    a: &DMatrix<f64>,
    retained: &[usize],
    lambda: Complex<f64>,
) -> Option<DVector<Complex<f64>>> {
    let r = a.select_rows(retained).select_columns(retained);
    let n = r.nrows();
    let scale = r.amax().max(1.0);
    let shift = lambda + Complex::new(1e-10, 1e-10) * scale;
    let mut b = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| Complex::new(r[(i, j)], 0.0));
    for i in 0..n {
        b[(i, i)] -= shift;
    }
    let lu = b.lu();
    let mut v = DVector::<Complex<f64>>::from_fn(n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
    for _ in 0..3 {
        v = lu.solve(&v)?;
        let norm = v.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        v /= Complex::new(norm, 0.0);
    }
    Some(v)
}

/// Classify `lambda` (an eigenvalue of `a[retained, retained]`) by its eigenvector.
pub fn classify(
    a: &DMatrix<f64>,
    retained: &[usize],
    layout: &Layout,
    lambda: Complex<f64>,
) -> Option<Eigen> {
    let v = eigenvector(a, retained, lambda)?;
    let (mut rigid, mut total) = (0.0, 0.0);
    let mut per_mode: Vec<f64> = Vec::new();
    for (k, &i) in retained.iter().enumerate() {
        let e = layout.weight[i] * v[k].norm_sqr();
        total += e;
        match layout.mode[i] {
            None => rigid += e,
            Some(m) => {
                if per_mode.len() <= m {
                    per_mode.resize(m + 1, 0.0);
                }
                per_mode[m] += e;
            }
        }
    }
    let mode = per_mode
        .iter()
        .enumerate()
        .filter(|(_, e)| **e > 0.0)
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(m, _)| m);
    Some(Eigen {
        value: lambda,
        rigid_share: if total > 0.0 { rigid / total } else { 0.0 },
        mode,
    })
}

/// The elastic eigenvalues of `a[retained, retained]` with `Re λ > tolerance`, fastest growth
/// first, one of each complex-conjugate pair. `None` if the spectrum could not be computed.
pub fn unstable(
    a: &DMatrix<f64>,
    retained: &[usize],
    layout: &Layout,
    tolerance: f64,
) -> Option<Vec<Eigen>> {
    let mut out: Vec<Eigen> = eigenvalues(a, retained)?
        .into_iter()
        .filter(|l| l.re > tolerance && l.im >= 0.0)
        .filter_map(|l| classify(a, retained, layout, l))
        .filter(|e| !e.is_rigid())
        .collect();
    out.sort_by(|a, b| b.value.re.total_cmp(&a.value.re));
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mean-axis toy, one rigid rotation (θ1, ω1 free: eigenvalue 0 twice) and one mode
    /// softened by the spin, `q̈ = (Ω² − ω1²) q`: exactly one elastic eigenvalue
    /// `+√(Ω² − ω1²)`, carried by the mode; the rigid double zero is never reported, and with
    /// `Ω < ω1` nothing is.
    #[test]
    fn softened_mode_is_reported_rigid_ones_are_not() {
        for (spin, w1) in [(3.0_f64, 2.0_f64), (1.0, 2.0)] {
            // z1 = [θ1, q, ω1, p]
            let mut a = DMatrix::<f64>::zeros(4, 4);
            a[(0, 2)] = 1.0;
            a[(1, 3)] = 1.0;
            a[(3, 1)] = spin * spin - w1 * w1;
            let m0 = DMatrix::<f64>::from_diagonal(&DVector::from_vec(vec![1.8, 1.0]));
            let layout = Layout::matched(1, &m0);
            let all = [0, 1, 2, 3];
            let u = unstable(&a, &all, &layout, 1e-6).unwrap();
            if spin > w1 {
                assert_eq!(u.len(), 1, "{u:?}");
                let rate = (spin * spin - w1 * w1).sqrt();
                assert!((u[0].value.re - rate).abs() < 1e-12 * rate, "{u:?}");
                assert_eq!(u[0].mode, Some(0));
                assert!(u[0].rigid_share < 1e-12);
            } else {
                assert!(u.is_empty(), "{u:?}");
            }
            // The reduced system without the rigid entries has the same elastic spectrum.
            let u = unstable(&a, &[1, 3], &layout, 1e-6).unwrap();
            assert_eq!(u.len(), usize::from(spin > w1));
        }
    }

    /// A rigid eigenvalue with a positive real part (an unstable rigid motion that couples
    /// weakly to a stiff mode) is classified rigid by its eigenvector and not reported.
    #[test]
    fn an_unstable_rigid_eigenvalue_is_rigid() {
        // z1 = [θ1, q, ω1, p]; θ̈1 = 0.25 θ1 + 0.01 q, q̈ = −100 q + 0.01 θ1.
        let mut a = DMatrix::<f64>::zeros(4, 4);
        a[(0, 2)] = 1.0;
        a[(1, 3)] = 1.0;
        a[(2, 0)] = 0.25;
        a[(2, 1)] = 0.01;
        a[(3, 1)] = -100.0;
        a[(3, 0)] = 0.01;
        let m0 = DMatrix::<f64>::identity(2, 2);
        let layout = Layout::matched(1, &m0);
        let all = [0, 1, 2, 3];
        let l = eigenvalues(&a, &all).unwrap();
        let top = l
            .iter()
            .copied()
            .max_by(|a, b| a.re.total_cmp(&b.re))
            .unwrap();
        assert!((top.re - 0.5).abs() < 1e-4, "{l:?}");
        let e = classify(&a, &all, &layout, top).unwrap();
        assert!(e.is_rigid() && e.rigid_share > 0.99, "{e:?}");
        assert!(unstable(&a, &all, &layout, 1e-6).unwrap().is_empty());
    }
}
