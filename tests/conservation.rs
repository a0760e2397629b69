//! theory §7.1: the free full model conserves energy, linear momentum and angular momentum about
//! the inertial origin. Spinning, translating, initially deflected, 10 s, rtol 1e-10.
mod common;

use common::*;
use quasiflex_bodies::planar_beam::PlanarBeam;
use quasiflex_bodies::planar_beam_end::PlanarBeamEnd;
use quasiflex_runtime::{ConservationMonitor, Dopri5, LoadProfile};

fn max_drift<B: ShippedBody>(body: B, v: [f64; 2], q: [f64; 4]) -> [f64; 3] {
    let (mut y, x) = state(v, 1.0, q);
    // Off the origin and turned, so that R × P enters H_O.
    y[0] = 0.7;
    y[1] = -0.4;
    y[2] = 0.3;
    let loads = one_load::<B>("torque", LoadProfile::zero());
    let (traj, stats) = run_full(
        body,
        loads,
        y,
        x,
        &times(10.0, 0.01),
        &Dopri5::new(1e-10, 1e-13),
    );
    let mut m = ConservationMonitor::new(body.energy(&y, &x), body.momentum(&y, &x));
    for (t, y, x) in &traj {
        m.observe(*t, body.energy(y, x), &body.momentum(y, x));
    }
    let d = m.max();
    eprintln!(
        "{}: max drift E {:.2e}, P {:.2e}, H {:.2e} ({} steps)",
        B::declared().name,
        d.energy,
        d.linear,
        d.angular,
        stats.steps
    );
    [d.energy, d.linear, d.angular]
}

#[test]
fn free_full_model_conserves_energy_and_momentum() {
    let xc = quasiflex_bodies::planar_beam_end::S_O / quasiflex_bodies::planar_beam_end::M_TOTAL;
    for d in [
        max_drift(PlanarBeam, [0.3, -0.2], [0.005, 0.0, 0.0, 0.0]),
        max_drift(PlanarBeamEnd, [0.3, -0.2 - xc], [0.005, 0.0, 0.0, 0.0]),
    ] {
        for v in d {
            assert!(v < 1e-8, "drift {d:?}");
        }
    }
}
