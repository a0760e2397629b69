//! The generated block-elimination solve `full_accel` equals a dense solve of the generated
//! `full_mass` and `full_forcing` (nalgebra LU), at random states, for bodies with and without
//! mean axes and several mode counts.

use nalgebra::{SMatrix, SVector};
use quasiflex_bodies::hand::witness::Rng;

macro_rules! check {
    ($m:path) => {{
        use $m as m;
        const NQ: usize = m::NQ;
        let mut rng = Rng(0x5c4u64 + NQ as u64);
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let mut y = SVector::<f64, NQ>::from_column_slice(&rng.vector(NQ, 0.05));
            y[2] = rng.uniform(-3.0, 3.0);
            let x = SVector::<f64, NQ>::from_column_slice(&rng.vector(NQ, 2.0));
            let u = rng.vector(m::LOAD_NAMES.len(), 5.0);
            let mut mm = SMatrix::<f64, NQ, NQ>::zeros();
            let mut f = SVector::<f64, NQ>::zeros();
            m::full_mass(&y, &mut mm);
            m::full_forcing(&y, &x, &u, &mut f);
            let want = mm.lu().solve(&f).expect("M is regular");
            let mut got = SVector::<f64, NQ>::zeros();
            assert!(m::full_accel(&y, &x, &u, &mut got));
            // Judge by the residual of the dense system relative to its size, against the
            // dense LU's own residual (the polynomial bases are ill-conditioned: cond(M̂0) is
            // about 1e7 at 4 modes and grows fast).
            let scale = f.amax() + (mm.abs() * want.abs()).amax();
            let res = (mm * got - f).amax() / scale;
            let res_lu = (mm * want - f).amax() / scale;
            worst = worst.max(res);
            assert!(
                res < 1e-13 || res < 100.0 * res_lu,
                "{}: residual {res:e} (LU {res_lu:e})",
                stringify!($m)
            );
        }
        worst
    }};
}

#[test]
fn block_elimination_equals_dense_solve() {
    check!(quasiflex_bodies::planar_beam);
    check!(quasiflex_bodies::planar_beam_n16);
    check!(quasiflex_bodies::planar_beam_end);
    check!(quasiflex_bodies::planar_beam_end_n8);
    check!(quasiflex_bodies::planar_beam_end_n1);
}

/// The generated `first_accel` equals `M̂0⁻¹ (d − D x1 − K y1)` assembled from the generated
/// first-order matrices and solved densely.
macro_rules! check_first {
    ($m:path) => {{
        use $m as m;
        const NQ: usize = m::NQ;
        let mut rng = Rng(0xf1a5u64 + NQ as u64);
        for _ in 0..200 {
            let y0 = SVector::<f64, 3>::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-3.0, 3.0),
            );
            let x0 = SVector::<f64, 3>::from_column_slice(&rng.vector(3, 2.0));
            let xd0 = SVector::<f64, 3>::from_column_slice(&rng.vector(3, 2.0));
            let u = rng.vector(m::LOAD_NAMES.len(), 5.0);
            let y1 = SVector::<f64, NQ>::from_column_slice(&rng.vector(NQ, 0.05));
            let x1 = SVector::<f64, NQ>::from_column_slice(&rng.vector(NQ, 0.5));
            let (mut mm, mut d, mut k) = (
                SMatrix::<f64, NQ, NQ>::zeros(),
                SMatrix::<f64, NQ, NQ>::zeros(),
                SMatrix::<f64, NQ, NQ>::zeros(),
            );
            let mut f = SVector::<f64, NQ>::zeros();
            m::first_mass(&y0, &mut mm);
            m::first_damping(&y0, &x0, &xd0, &u, &mut d);
            m::first_stiffness(&y0, &x0, &xd0, &u, &mut k);
            m::first_forcing(&y0, &x0, &xd0, &u, &mut f);
            let r = f - d * x1 - k * y1;
            let want = mm.lu().solve(&r).expect("M̂0 is regular");
            let mut got = SVector::<f64, NQ>::zeros();
            m::first_accel(&y0, &x0, &xd0, &u, &y1, &x1, &mut got);
            let scale = r.amax() + (mm.abs() * want.abs()).amax();
            let res = (mm * got - r).amax() / scale;
            let res_lu = (mm * want - r).amax() / scale;
            assert!(
                res < 1e-13 || res < 100.0 * res_lu,
                "{}: residual {res:e} (LU {res_lu:e})",
                stringify!($m)
            );
        }
    }};
}

#[test]
fn first_order_accelerations_equal_dense_solve() {
    check_first!(quasiflex_bodies::planar_beam);
    check_first!(quasiflex_bodies::planar_beam_n16);
    check_first!(quasiflex_bodies::planar_beam_end);
    check_first!(quasiflex_bodies::planar_beam_end_n8);
}
