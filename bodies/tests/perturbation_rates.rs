//! The fused `perturbation_rates` (one generated function for both orders, theory §4.10) against
//! the same right-hand side composed from the separately generated zero-order and first-order
//! functions, with the zero-order mass matrix solved here at run time. Random rigid motions,
//! first-order states and loads; the end-origin body has rigid–elastic coupling, so its
//! first-order accelerations depend on `ẋ0` (what the fused function substitutes symbolically).

use nalgebra::{SMatrix, SVector};
use quasiflex_bodies::hand::witness::Rng;
use quasiflex_bodies::{planar_beam, planar_beam_end, planar_beam_n16};

macro_rules! fused_check {
    ($m:ident) => {{
        const NQ: usize = $m::NQ;
        let mut rng = Rng(0x5eed_f00d_1234_5678);
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let y0 = SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-3.0, 3.0));
            let x0 = SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-2.0, 2.0));
            let y1 = SVector::<f64, NQ>::from_fn(|_, _| rng.uniform(-1e-2, 1e-2));
            let x1 = SVector::<f64, NQ>::from_fn(|_, _| rng.uniform(-1e-1, 1e-1));
            let u = rng.vector($m::LOAD_NAMES.len(), 3.0);

            let (mut yd0, mut xd0, mut yd1, mut xd1) = (
                SVector::<f64, 3>::zeros(),
                SVector::<f64, 3>::zeros(),
                SVector::<f64, NQ>::zeros(),
                SVector::<f64, NQ>::zeros(),
            );
            $m::perturbation_rates(
                &y0, &x0, &y1, &x1, &u, &mut yd0, &mut xd0, &mut yd1, &mut xd1,
            );

            let mut m0 = SMatrix::<f64, 3, 3>::zeros();
            let mut f0 = SVector::<f64, 3>::zeros();
            let mut k0 = SVector::<f64, 3>::zeros();
            $m::zero_mass(&y0, &mut m0);
            $m::zero_forcing(&y0, &x0, &u, &mut f0);
            $m::zero_kinematics(&y0, &x0, &mut k0);
            let a0 = m0.lu().solve(&f0).expect("M0 is regular");
            let mut a1 = SVector::<f64, NQ>::zeros();
            let mut k1 = SVector::<f64, NQ>::zeros();
            $m::first_accel(&y0, &x0, &a0, &u, &y1, &x1, &mut a1);
            $m::first_kinematics(&y0, &x0, &y1, &x1, &mut k1);

            for (fused, composed) in [
                (yd0.as_slice(), k0.as_slice()),
                (xd0.as_slice(), a0.as_slice()),
                (yd1.as_slice(), k1.as_slice()),
                (xd1.as_slice(), a1.as_slice()),
            ] {
                let scale = composed.iter().fold(1.0f64, |s, v| s.max(v.abs()));
                for (f, c) in fused.iter().zip(composed) {
                    worst = worst.max((f - c).abs() / scale);
                }
            }
        }
        worst
    }};
}

#[test]
fn fused_rates_equal_the_composed_ones() {
    // Measured 2.2e-16, 5.5e-13 and 3.8e-16. The end-origin body's M̂0 has condition number
    // 2.4e7 (polynomial shape functions), and the two paths order its solve differently.
    for (name, worst, bound) in [
        ("planar_beam", fused_check!(planar_beam), 1e-14),
        ("planar_beam_end", fused_check!(planar_beam_end), 5e-12),
        ("planar_beam_n16", fused_check!(planar_beam_n16), 1e-14),
    ] {
        eprintln!("{name}: worst relative difference {worst:.2e}");
        assert!(worst < bound, "{name}: {worst:e}");
    }
}
