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
