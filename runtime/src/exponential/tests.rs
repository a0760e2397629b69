//! The exponential scheme on problems with known solutions: exactness on stiff linear parts,
//! fourth order, every block layout, the φ-functions against the augmented exponential.

use super::*;
use crate::ode::RhsError;
use nalgebra::{Vector1, Vector2};
use std::ops::ControlFlow;

/// `[e^A, φ1(A), …, φp(A)]` from one exponential of the augmented matrix
/// `[[A, I, 0…], [0, 0, I…], …, [0…0]]` of size `(p+1)m` (Al-Mohy & Higham 2011, Thm 2.1).
///
/// `A` is balanced first (`B = D⁻¹AD` with powers of two, exact): a modal block
/// `h[[0, 1], [−ω², 0]]` has norm `hω²` but spectral radius `hω`, and the scaling and squaring
/// of the exponential works on the norm. The φ-functions of `A` are `D φ(B) D⁻¹`.
fn phi_functions(a: &DMatrix<f64>, p: usize) -> Vec<DMatrix<f64>> {
    let m = a.nrows();
    let mut b = a.clone();
    let d = balance_parlett_reinsch(&mut b);
    let mut aug = DMatrix::<f64>::zeros((p + 1) * m, (p + 1) * m);
    aug.view_mut((0, 0), (m, m)).copy_from(&b);
    for k in 0..p {
        for i in 0..m {
            aug[(k * m + i, (k + 1) * m + i)] = 1.0;
        }
    }
    let ex = aug.exp();
    (0..=p)
        .map(|k| {
            let mut f = ex.view((0, k * m), (m, m)).into_owned();
            unbalance(&mut f, &d);
            f
        })
        .collect()
}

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

/// A block with an infinite, NaN or overflowing-when-squared entry (a state that ran away)
/// gives NaN operators at once: balancing it loops forever (it did, in a planner probe of a
/// runaway re-linearising run), and the caller reports NaN operators as a non-finite state.
#[test]
fn a_non_finite_block_is_reported_not_balanced() {
    for bad in [f64::INFINITY, f64::NAN, f64::NEG_INFINITY, 1e170] {
        let a = Matrix2::new(0.0, 1.0, bad, 0.0);
        let ops = phi_scaled_taylor(&a);
        assert!(ops.iter().all(|m| m.iter().all(|v| v.is_nan())), "{bad}");
        let d = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -4.0, 0.0, bad, 0.0, 0.0, 1.0]);
        assert!(
            phi_scaled_taylor(&d)
                .iter()
                .all(|m| m.iter().all(|v| v.is_nan()))
        );
    }
    // A finite block is still balanced and summed: φ0 of [[0, 1], [−1, 0]] is the rotation.
    let ops = phi_scaled_taylor(&Matrix2::new(0.0, 1.0, -1.0, 0.0));
    assert!((ops[0][(0, 0)] - 1f64.cos()).abs() < 1e-15);
    assert!((ops[0][(0, 1)] - 1f64.sin()).abs() < 1e-15);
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
    eprintln!(
        "stiff oscillator: errors {:.2e} (q), {:.2e} (q̇)",
        (out.y[0] - exact[0]).abs(),
        (out.y[1] - exact[1]).abs()
    );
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
    assert_eq!(out.stats.rhs_evals, 4 + 5 * 10);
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

/// `ẏ = −y² + sin t`: no linear part at `y = 0`, so the scheme is a plain fourth-order RK.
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
    // hλ = 5 … 1.25, the stiff regime. Measured 3.9e-9, 1.4e-10, 1.3e-12 (slope 5.8; finer
    // steps reach the reference's round-off). Cox–Matthews' ETDRK4, stiff order 2, gave
    // 4.3e-8, 1.0e-8, 1.2e-9 here (slope 2.6): the reason this scheme is used.
    let stiff = errors(StiffRiccati, 0.1);
    let s = slope(stiff[0], stiff[2], 2);
    assert!(s > 3.8, "stiff-linear order {s}: {stiff:?}");
    assert!(stiff[0] < 1e-8, "{stiff:?}");
}

/// `ż = A z` with `A` a 3×3 block (dense path), a 2×2 block and a 1×1 one, interleaved:
/// the scheme is `e^{hA}` exactly, so it must match the matrix exponential to round-off
/// whatever the block layout.
struct Linear6(nalgebra::SMatrix<f64, 6, 6>);
impl OdeSystem<6> for Linear6 {
    fn rhs(
        &mut self,
        _t: f64,
        z: &SVector<f64, 6>,
        dz: &mut SVector<f64, 6>,
    ) -> Result<(), RhsError> {
        *dz = self.0 * z;
        Ok(())
    }
}

#[test]
fn every_block_layout_is_exact_on_a_linear_system() {
    // Blocks {0, 2, 5} (3×3), {1, 4} (2×2), {3} (1×1).
    let mut a = nalgebra::SMatrix::<f64, 6, 6>::zeros();
    for (i, j, v) in [
        (0, 2, 2.0),
        (2, 0, -2.0),
        (0, 0, -0.5),
        (2, 5, 1.0),
        (5, 2, -1.5),
        (5, 5, -3.0),
        (1, 4, 1.0),
        (4, 1, -400.0),
        (3, 3, -0.25),
    ] {
        a[(i, j)] = v;
    }
    let z0 = SVector::<f64, 6>::from_column_slice(&[1.0, 0.3, -0.7, 2.0, 0.0, 0.4]);
    let out = ExpRk4::new(0.05)
        .integrate(&mut Linear6(a), 0.0, z0, &[1.0], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
    let exact = a.exp() * z0;
    let err = (out.y - exact).amax();
    assert!(err < 1e-12, "error {err:.2e}: {} vs {}", out.y, exact);
}

#[test]
fn scaled_taylor_phi_functions_match_the_augmented_exponential() {
    let modal = |hw: f64, zeta: f64| Matrix2::new(0.0, hw, -hw, -2.0 * zeta * hw);
    let blocks2 = [
        modal(1e-3, 0.0),
        modal(0.3, 0.02),
        modal(5.0, 0.0),
        modal(110.0, 0.0),
        modal(1000.0, 0.001),
        // Unbalanced: h[[0, 1], [−ω², 0]] with hω = 55, h = 5e-3.
        Matrix2::new(0.0, 5e-3, -605_000.0, 0.0),
        Matrix2::new(0.0, 0.01, 0.0, 0.0),
        Matrix2::new(-0.7, 2.0, 0.3, 0.4),
    ];
    let check = |small: Vec<DMatrix<f64>>, a: DMatrix<f64>| {
        for (k, (s, r)) in small.iter().zip(phi_functions(&a, 3)).enumerate() {
            let scale = r.amax().max(1e-300);
            let err = (s - &r).amax() / scale;
            assert!(err < 1e-12, "φ{k} of {a}: relative error {err:.2e}");
        }
    };
    for b in blocks2 {
        let small = phi_scaled_taylor(&b)
            .iter()
            .map(|m| DMatrix::from_fn(2, 2, |r, c| m[(r, c)]))
            .collect();
        check(small, DMatrix::from_fn(2, 2, |r, c| b[(r, c)]));
    }
    for v in [0.0, -3.0, 2.5, -700.0, 1e-9] {
        let small = phi_scaled_taylor(&Matrix1::new(v))
            .iter()
            .map(|m| DMatrix::from_element(1, 1, m[0]))
            .collect();
        check(small, DMatrix::from_element(1, 1, v));
    }
    // Dense blocks: rigid rows coupled to stiff modes (hω up to 110, as in the end-origin
    // beam at h = 1e-2 s) and a damped, unsymmetric 5×5.
    let coupled = |h: f64| {
        let (n, omegas) = (8, [30.0, 190.0, 530.0, 11_000.0]);
        let mut l = DMatrix::<f64>::zeros(n, n);
        for (i, w) in omegas.iter().enumerate() {
            l[(2 * i, 2 * i + 1)] = 1.0;
            l[(2 * i + 1, 2 * i)] = -w * w;
            l[(2 * i + 1, 2 * i + 1)] = -1e-3 * w;
            // Coupling of each mode's rate to the first ("rigid") coordinate pair.
            if i > 0 {
                l[(1, 2 * i)] = 0.3 * w;
                l[(2 * i + 1, 0)] = -0.2 * w;
            }
        }
        l * h
    };
    let other = DMatrix::from_fn(5, 5, |r, c| {
        ((r * 7 + c * 3) % 11) as f64 / 11.0 - 0.5 - if r == c { 2.0 } else { 0.0 }
    });
    for a in [coupled(1e-2), coupled(1e-3), other * 3.0] {
        check(phi_scaled_taylor(&a).to_vec(), a);
    }
}

#[test]
fn uncoupled_coordinates_stay_in_separate_blocks() {
    let pattern = vec![vec![(2, 1.0)], vec![(1, -3.0)], vec![(0, -4.0)], vec![]];
    assert_eq!(blocks(&pattern), vec![vec![0, 2], vec![1], vec![3]]);
}

#[test]
fn a_bad_step_is_an_error() {
    let r = ExpRk4::new(-1.0).integrate(&mut Riccati, 0.0, Vector1::new(0.0), &[1.0], |_, _| {
        ControlFlow::Continue(())
    });
    assert!(matches!(r, Err(IntegrateError::InvalidSetting { .. })));
}
