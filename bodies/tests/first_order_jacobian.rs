//! theory §7.4's oracle for the generated first-order blocks: they are the Jacobians of the
//! full model's residual `E(y, x, ẋ) = M(y) ẋ − f(y, x, u)` at the zero-order motion
//! (q = p = ṗ = 0), here by central finite differences of the compiled full model; and the
//! first-order forcing is `d = −E(z0)` (elastic rows).

use nalgebra::{SMatrix, SVector};
use quasiflex_bodies::hand::witness::Rng;
use quasiflex_bodies::{planar_beam, planar_beam_end, spin_arm_stiff};

macro_rules! jacobian_check {
    ($m:ident) => {{
        const NQ: usize = $m::NQ;
        let residual =
            |y: &SVector<f64, NQ>, x: &SVector<f64, NQ>, xd: &SVector<f64, NQ>, u: &[f64]| {
                let mut m = SMatrix::<f64, NQ, NQ>::zeros();
                let mut f = SVector::<f64, NQ>::zeros();
                $m::full_mass(y, &mut m);
                $m::full_forcing(y, x, u, &mut f);
                m * xd - f
            };
        let mut rng = Rng(0x0123_4567_89ab_cdef);
        let mut worst = 0.0f64;
        for _ in 0..50 {
            let y0 = SVector::<f64, 3>::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-3.0, 3.0),
            );
            let x0 = SVector::<f64, 3>::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-2.0, 2.0),
            );
            let xd0 = SVector::<f64, 3>::new(
                rng.uniform(-2.0, 2.0),
                rng.uniform(-2.0, 2.0),
                rng.uniform(-2.0, 2.0),
            );
            let u = rng.vector($m::LOAD_NAMES.len(), 3.0);
            let (mut y, mut x, mut xd) = (
                SVector::<f64, NQ>::zeros(),
                SVector::<f64, NQ>::zeros(),
                SVector::<f64, NQ>::zeros(),
            );
            for k in 0..3 {
                y[k] = y0[k];
                x[k] = x0[k];
                xd[k] = xd0[k];
            }
            let (mut m1, mut d1, mut k1, mut f1) = (
                SMatrix::<f64, NQ, NQ>::zeros(),
                SMatrix::<f64, NQ, NQ>::zeros(),
                SMatrix::<f64, NQ, NQ>::zeros(),
                SVector::<f64, NQ>::zeros(),
            );
            $m::first_mass(&y0, &mut m1);
            $m::first_damping(&y0, &x0, &xd0, &u, &mut d1);
            $m::first_stiffness(&y0, &x0, &xd0, &u, &mut k1);
            $m::first_forcing(&y0, &x0, &xd0, &u, &mut f1);
            let e0 = residual(&y, &x, &xd, &u);
            for r in 3..NQ {
                let err = (f1[r] + e0[r]).abs() / (1.0 + e0[r].abs());
                assert!(err < 1e-12, "forcing row {r}: {} vs {}", f1[r], -e0[r]);
            }
            let h = 1e-6;
            for (which, block) in [(0usize, &k1), (1, &d1), (2, &m1)] {
                for c in 0..NQ {
                    let (mut yp, mut ym, mut xp, mut xm, mut xdp, mut xdm) = (y, y, x, x, xd, xd);
                    match which {
                        0 => {
                            yp[c] += h;
                            ym[c] -= h;
                        }
                        1 => {
                            xp[c] += h;
                            xm[c] -= h;
                        }
                        _ => {
                            xdp[c] += h;
                            xdm[c] -= h;
                        }
                    }
                    let col =
                        (residual(&yp, &xp, &xdp, &u) - residual(&ym, &xm, &xdm, &u)) / (2.0 * h);
                    for r in 0..NQ {
                        let err = (block[(r, c)] - col[r]).abs() / (1.0 + col[r].abs());
                        worst = worst.max(err);
                        assert!(
                            err < 1e-6,
                            "{} block {which} ({r},{c}): generated {} vs FD {}",
                            stringify!($m),
                            block[(r, c)],
                            col[r]
                        );
                    }
                }
            }
        }
        worst
    }};
}

#[test]
fn first_order_blocks_are_jacobians_of_the_full_model_mass_centre() {
    let w = jacobian_check!(planar_beam);
    assert!(w < 1e-6);
}

#[test]
fn first_order_blocks_are_jacobians_of_the_full_model_end_origin() {
    let w = jacobian_check!(planar_beam_end);
    assert!(w < 1e-6);
}

#[test]
fn first_order_blocks_are_jacobians_of_the_full_model_with_geometric_stiffening() {
    let w = jacobian_check!(spin_arm_stiff);
    assert!(w < 1e-6, "worst {w:e}");
}
