//! Factorisation of fixed-size mass matrices: Cholesky, falling back to LU.
//!
//! The LU is written here rather than taken from nalgebra because nalgebra's `LU` needs
//! `Const<N>: DimMin<Const<N>>`, which a generic `const N: usize` cannot satisfy on stable.

use nalgebra::{Cholesky, Const, SMatrix, SVector};

/// Relative symmetry tolerance below which Cholesky is tried (`‖M − Mᵀ‖∞ ≤ tol ‖M‖∞`).
/// Cholesky reads only the lower triangle, so an unsymmetric matrix must go to LU instead of
/// being silently symmetrised.
const SYMMETRY_TOL: f64 = 1e-12;

/// LU pivots smaller than this times the largest pivot count as zero (singular matrix).
const PIVOT_TOL: f64 = 1e-14;

/// A factorised `N × N` matrix `A`, used to solve `A z = b` without forming `A⁻¹`.
#[derive(Debug, Clone)]
pub enum Factorization<const N: usize> {
    /// `A = L Lᵀ`, for symmetric positive definite `A`.
    Cholesky(Cholesky<f64, Const<N>>),
    /// `P A = L U` with partial (row) pivoting, for any nonsingular `A`.
    Lu(Lu<N>),
}

/// `P A = L U`: unit lower `L` and upper `U` packed in one matrix, `perm[i]` the original row
/// of row `i`.
#[derive(Debug, Clone)]
pub struct Lu<const N: usize> {
    lu: SMatrix<f64, N, N>,
    perm: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Gaussian elimination with partial pivoting; `None` if a pivot is below `PIVOT_TOL`
    /// times the largest entry of `a`.
    pub fn new(mut a: SMatrix<f64, N, N>) -> Option<Self> {
        let scale = a.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        let mut perm = [0; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..N {
            let (mut piv, mut best) = (k, a[(k, k)].abs());
            for i in k + 1..N {
                if a[(i, k)].abs() > best {
                    piv = i;
                    best = a[(i, k)].abs();
                }
            }
            if !(best > PIVOT_TOL * scale) {
                return None;
            }
            if piv != k {
                a.swap_rows(piv, k);
                perm.swap(piv, k);
            }
            let d = a[(k, k)];
            for i in k + 1..N {
                let l = a[(i, k)] / d;
                a[(i, k)] = l;
                for j in k + 1..N {
                    a[(i, j)] -= l * a[(k, j)];
                }
            }
        }
        Some(Self { lu: a, perm })
    }

    /// Overwrite `b` with `A⁻¹ b`.
    pub fn solve_mut(&self, b: &mut SVector<f64, N>) {
        let mut z = SVector::<f64, N>::from_fn(|i, _| b[self.perm[i]]);
        for i in 0..N {
            for j in 0..i {
                z[i] -= self.lu[(i, j)] * z[j];
            }
        }
        for i in (0..N).rev() {
            for j in i + 1..N {
                z[i] -= self.lu[(i, j)] * z[j];
            }
            z[i] /= self.lu[(i, i)];
        }
        *b = z;
    }
}

impl<const N: usize> Factorization<N> {
    /// Cholesky if `a` is symmetric positive definite, else LU; `None` if `a` is singular
    /// (to `PIVOT_TOL` relative to its largest pivot) or not finite.
    pub fn new(a: SMatrix<f64, N, N>) -> Option<Self> {
        if !a.iter().all(|v| v.is_finite()) {
            return None;
        }
        let scale = a.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        if scale == 0.0 {
            return None;
        }
        let asym = (a - a.transpose())
            .iter()
            .fold(0.0_f64, |s, v| s.max(v.abs()));
        if asym <= SYMMETRY_TOL * scale
            && let Some(c) = a.cholesky()
        {
            return Some(Self::Cholesky(c));
        }
        Lu::new(a).map(Self::Lu)
    }

    /// The hot-path form of [`Factorization::new`] for a matrix known to be symmetric (every
    /// mass matrix is: the Hessian of `T`). Cholesky reads only the lower triangle, so symmetry
    /// and scale are not re-scanned: those scans cost more than the factorisation itself at
    /// n = 16 (`docs/BENCHMARKS.md`). Debug builds still assert symmetry. Non-finite input
    /// gives a non-positive or non-finite pivot and falls to LU, whose pivot test refuses it.
    pub fn symmetric(a: SMatrix<f64, N, N>) -> Option<Self> {
        debug_assert!(
            {
                let scale = a.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
                let asym = (a - a.transpose())
                    .iter()
                    .fold(0.0_f64, |s, v| s.max(v.abs()));
                !(asym > SYMMETRY_TOL * scale)
            },
            "Factorization::symmetric wants a symmetric matrix"
        );
        if let Some(c) = a.cholesky()
            && c.l_dirty()
                .diagonal()
                .iter()
                .all(|d| d.is_finite() && *d > 0.0)
        {
            return Some(Self::Cholesky(c));
        }
        Lu::new(a).map(Self::Lu)
    }

    /// Overwrite `b` with `A⁻¹ b`. Always `true` (kept fallible for other factorisations).
    pub fn solve_mut(&self, b: &mut SVector<f64, N>) -> bool {
        match self {
            Self::Cholesky(c) => c.solve_mut(b),
            Self::Lu(lu) => lu.solve_mut(b),
        }
        true
    }

    /// Whether the Cholesky path was taken.
    pub fn is_cholesky(&self) -> bool {
        matches!(self, Self::Cholesky(_))
    }
}

/// Central-difference Jacobian `J_ij ≈ ∂f_i/∂x_j` at `x`, with step `h_j = h · max(1, |x_j|)`.
/// Truncation error `O(h²)`, round-off `O(ε/h)`: `h ≈ 1e-6` gives about 1e-9 relative accuracy.
/// The oracle for generated analytic matrices (theory §4.7 rule 3, 7.4).
pub fn jacobian_fd<const M: usize, const N: usize>(
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, M>,
    x: &SVector<f64, N>,
    h: f64,
) -> SMatrix<f64, M, N> {
    let mut j = SMatrix::<f64, M, N>::zeros();
    for k in 0..N {
        let hk = h * x[k].abs().max(1.0);
        let mut xp = *x;
        let mut xm = *x;
        xp[k] += hk;
        xm[k] -= hk;
        j.set_column(k, &((f(&xp) - f(&xm)) / (2.0 * hk)));
    }
    j
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn spd_uses_cholesky_and_solves() {
        let a = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let f = Factorization::new(a).unwrap();
        assert!(f.is_cholesky());
        let mut b = Vector3::new(1.0, 2.0, 3.0);
        assert!(f.solve_mut(&mut b));
        approx::assert_relative_eq!(a * b, Vector3::new(1.0, 2.0, 3.0), epsilon = 1e-13);
    }

    #[test]
    fn unsymmetric_and_indefinite_fall_back_to_lu() {
        let a = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        assert!(!Factorization::new(a).unwrap().is_cholesky());
        let b = Matrix3::new(1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let f = Factorization::new(b).unwrap();
        assert!(!f.is_cholesky());
        let mut z = Vector3::new(1.0, 1.0, 1.0);
        assert!(f.solve_mut(&mut z));
        approx::assert_relative_eq!(b * z, Vector3::new(1.0, 1.0, 1.0), epsilon = 1e-14);
    }

    #[test]
    fn fd_jacobian_of_a_known_map() {
        // f(x) = (x0 x1, sin x2, x0²): J = [[x1, x0, 0], [0, 0, cos x2], [2 x0, 0, 0]].
        let x = Vector3::new(0.7, -1.3, 0.4);
        let j = jacobian_fd(
            |x: &Vector3<f64>| Vector3::new(x[0] * x[1], x[2].sin(), x[0] * x[0]),
            &x,
            1e-6,
        );
        let exact = Matrix3::new(x[1], x[0], 0.0, 0.0, 0.0, x[2].cos(), 2.0 * x[0], 0.0, 0.0);
        approx::assert_relative_eq!(j, exact, epsilon = 1e-8);
    }

    #[test]
    fn singular_is_none() {
        let a = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1.0);
        assert!(Factorization::new(a).is_none());
        assert!(Factorization::new(Matrix3::<f64>::zeros()).is_none());
        let mut n = Matrix3::<f64>::identity();
        n[(1, 1)] = f64::NAN;
        assert!(Factorization::new(n).is_none());
        // The hot-path constructor refuses the same symmetric inputs.
        let s = Matrix3::new(1.0, 2.0, 0.0, 2.0, 4.0, 0.0, 0.0, 0.0, 1.0);
        assert!(Factorization::symmetric(s).is_none());
        assert!(Factorization::symmetric(Matrix3::<f64>::zeros()).is_none());
        assert!(Factorization::symmetric(n).is_none());
        let spd = Matrix3::new(4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0);
        let f = Factorization::symmetric(spd).unwrap();
        assert!(f.is_cholesky());
        let mut b = nalgebra::Vector3::new(1.0, -2.0, 0.5);
        let want = spd.lu().solve(&b).unwrap();
        f.solve_mut(&mut b);
        assert!((b - want).amax() < 1e-14);
    }
}

#[cfg(test)]
mod props {
    use super::*;
    use nalgebra::{Matrix4, Vector4};
    use proptest::prelude::*;

    fn mat4() -> impl Strategy<Value = Matrix4<f64>> {
        proptest::collection::vec(-1.0..1.0_f64, 16).prop_map(Matrix4::from_iterator)
    }

    proptest! {
        // A fixed seed keeps CI reproducible.
        #![proptest_config(proptest::test_runner::Config {
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
            ..proptest::test_runner::Config::default()
        })]
        /// SPD `B Bᵀ + I` goes through Cholesky; residual at round-off.
        #[test]
        fn spd_solve_residual(b in mat4(), r in proptest::collection::vec(-1.0..1.0_f64, 4)) {
            let a = b * b.transpose() + Matrix4::identity();
            let f = Factorization::new(a).unwrap();
            prop_assert!(f.is_cholesky());
            let rhs = Vector4::from_vec(r);
            let mut z = rhs;
            f.solve_mut(&mut z);
            prop_assert!((a * z - rhs).amax() < 1e-12);
        }

        /// A general, diagonally shifted matrix goes through LU; residual at round-off.
        #[test]
        fn lu_solve_residual(b in mat4(), r in proptest::collection::vec(-1.0..1.0_f64, 4)) {
            let a = b + Matrix4::from_diagonal_element(5.0) + Matrix4::new(
                0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            let f = Factorization::new(a).unwrap();
            let rhs = Vector4::from_vec(r);
            let mut z = rhs;
            f.solve_mut(&mut z);
            prop_assert!((a * z - rhs).amax() < 1e-12);
        }
    }
}
