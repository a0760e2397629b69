//! theory §7.3 (C2): the first-order momenta P_I1 and H_O1 are exact invariants of the free
//! first-order system (P7) + (P11), despite the forcing d, which acts on the elastic rows only.
//! An independent check of the generated first-order equations in quasi-coordinates: the
//! invariants are the generator's linearisation of the full model's momenta, the dynamics are
//! its first-order matrices, and nothing ties the two but mechanics.

use nalgebra::SVector;
use quasiflex_bodies::planar_beam::PlanarBeam;
use quasiflex_bodies::planar_beam_end::PlanarBeamEnd;
use quasiflex_bodies::{planar_beam, planar_beam_end};
use quasiflex_runtime::{Dopri5, Integrator, LoadProfile, LoadSet, PerturbationOde};
use std::ops::ControlFlow;

const NQ: usize = 7;
type P<B> = PerturbationOde<B, B, LoadSet, 3, 3, NQ, NQ, 20>;

macro_rules! drift {
    ($model:ty, $m:ident) => {{
        let loads = LoadSet::new(vec![LoadProfile::zero(), LoadProfile::zero()]);
        let mut ode =
            P::<$model>::new(<$model>::default(), <$model>::default(), loads, None).unwrap();
        // A tumbling rigid motion (about a point that is not the mass centre, for the end body),
        // the beam initially bent in its first two shapes,
        let y0 = SVector::<f64, 3>::new(0.4, -0.3, 0.2);
        let x0 = SVector::<f64, 3>::new(0.3, -0.2, 1.1);
        let mut y1 = SVector::<f64, NQ>::zeros();
        y1[3] = 0.004;
        y1[4] = -0.002;
        // and a perturbed rigid motion (in mean axes that is all the first-order momenta see).
        let mut x1 = SVector::<f64, NQ>::zeros();
        x1[0] = 0.01;
        x1[1] = -0.02;
        x1[2] = 0.03;
        let z0 = P::<$model>::state(&y0, &x0, &y1, &x1);
        let times: Vec<f64> = (0..=200).map(|i| i as f64 * 0.01).collect();
        let mut first: Option<SVector<f64, 3>> = None;
        let (mut drift, mut scale) = (0.0f64, 0.0f64);
        Dopri5::new(1e-12, 1e-15)
            .integrate(&mut ode, 0.0, z0, &times, |_, z| {
                let (y0, x0, y1, x1) = P::<$model>::parts(z);
                let mut m1 = SVector::<f64, 3>::zeros();
                $m::momentum_1(&y0, &x0, &y1, &x1, &mut m1);
                let m0 = *first.get_or_insert(m1);
                drift = drift.max((m1 - m0).amax());
                scale = scale.max(m1.amax());
                ControlFlow::Continue(())
            })
            .unwrap();
        (drift, scale)
    }};
}

#[test]
fn first_order_momenta_are_invariants() {
    for (name, (d, s)) in [
        ("planar_beam", drift!(PlanarBeam, planar_beam)),
        ("planar_beam_end", drift!(PlanarBeamEnd, planar_beam_end)),
    ] {
        eprintln!("{name}: max drift of (P_I1, H_O1) {d:.2e}, size {s:.2e}");
        assert!(s > 1e-4, "{name}: the first-order momenta must not vanish");
        assert!(d < 1e-9 * s.max(1.0), "{name}: drift {d:e} of {s:e}");
    }
}
