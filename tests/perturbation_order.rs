//! Order of the perturbation method (theory §6.2): the reconstructed solution `z0 + z1` (P12)
//! differs from the full model by `O(k²)` when the first-order motion is scaled by `k`.
//!
//! Measured (`cargo test --release --test perturbation_order -- --nocapture`), errors are
//! `max_t |Δθ|`, `max_t |Δ tip|` for k = 1, 1/2, 1/4, 1/8:
//! * spin, mass centre, q0 = 5 mm: θ slope 2.00; tip slope 3.0 — the mean-axis equations are
//!   invariant under `q → −q`, so the tip error is odd in k and its k² term vanishes exactly.
//! * spin, end origin, q0 = 5 mm: θ slope 2.89, tip 2.95. The error is `a k² + b k³` with
//!   `b/a ≈ 25`: the k³ term is the amplitude-dependent phase drift of the vibration (secular,
//!   grows with t), the k² term the change of the mean spin rate. With q0 = 20 µm the θ slope
//!   is 2.07 (noise-free: identical at rtol 1e-12 and 1e-13); the tip slope stays 2.93.
//! * slew, end origin, torque × k: θ 3.00, tip 2.91 (the motion is odd in k, so is the error).
//! * slew, mass centre, torque × k: no elastic motion at all (Φ̃ = Φ̄ = 0 and `torque(z)` is a
//!   rigid couple without modal load), so full = rigid to integration error; with the tip
//!   follower force `push` × k instead: θ slope 3.02, tip error at round-off (≈1e-13).
mod common;

use common::*;
use quasiflex_bodies::planar_beam::PlanarBeam;
use quasiflex_bodies::planar_beam_end;
use quasiflex_bodies::planar_beam_end::PlanarBeamEnd;
use quasiflex_runtime::{Dopri5, LoadProfile, LoadSet};

const KS: [f64; 4] = [1.0, 0.5, 0.25, 0.125];

struct Errors {
    theta: Vec<f64>,
    tip: Vec<f64>,
}

/// Max |Δθ| and max |Δ tip| between the perturbation and the full runs for each `k`.
fn errors<B: ShippedBody>(
    body: B,
    init: impl Fn(f64) -> (V, V),
    loads: impl Fn(f64) -> LoadSet,
    t_end: f64,
    rtol: f64,
) -> Errors {
    let t = times(t_end, 0.01);
    let integ = Dopri5::new(rtol, 1e-15);
    let mut e = Errors {
        theta: vec![],
        tip: vec![],
    };
    for k in KS {
        let (y, x) = init(k);
        let (full, _) = run_full(body, loads(k), y, x, &t, &integ);
        let (pert, _) = run_perturbation(body, loads(k), y, x, &t, &integ);
        e.theta.push(max_diff(&full, &pert, |y, _| y[2]));
        e.tip
            .push(max_diff(&full, &pert, |y, _| B::tip_deflection(y)));
    }
    e
}

fn measured(what: &str, e: &[f64]) -> f64 {
    let s = slope(&KS, e);
    let es: Vec<String> = e.iter().map(|v| format!("{v:.3e}")).collect();
    eprintln!("{what}: errors [{}], slope {s:.3}", es.join(", "));
    s
}

fn assert_slope(what: &str, e: &[f64], expected: f64, tol: f64) {
    let s = measured(what, e);
    assert!(
        (s - expected).abs() <= tol,
        "{what}: slope {s:.3}, expected {expected} ± {tol} (errors {e:?})"
    );
}

fn no_loads<B: ShippedBody>() -> LoadSet {
    one_load::<B>("torque", LoadProfile::zero())
}

fn bang(amplitude: f64) -> LoadProfile {
    LoadProfile::BangBang {
        amplitude,
        start: 0.0,
        duration: 4.0,
        ramp: None,
    }
}

/// Free spin at 1 rad/s (first elastic frequency ≈ 90 rad/s) with the deflection `q0 e_1`
/// scaled by k. The rigid part spins about the mass centre (a relative equilibrium, d = 0);
/// the deflection goes to the first-order problem (theory §4.6).
#[test]
fn spin_mass_centre_is_second_order() {
    let e = errors(
        PlanarBeam,
        |k| state([0.0, 0.0], 1.0, [0.005 * k, 0.0, 0.0, 0.0]),
        |_| no_loads::<PlanarBeam>(),
        5.0,
        1e-12,
    );
    assert_slope("spin planar_beam θ", &e.theta, 2.0, 0.15);
    // Odd in k by the q → −q symmetry of mean axes: the k² term is exactly zero.
    assert_slope("spin planar_beam tip", &e.tip, 3.0, 0.15);
}

#[test]
fn spin_end_origin_is_second_order() {
    // V_o = ω × (o − c) = (0, −ω x_c): the end circles the fixed mass centre.
    let xc = planar_beam_end::S_O / planar_beam_end::M_TOTAL;
    let spin = |q0: f64| move |k: f64| state([0.0, -xc], 1.0, [q0 * k, 0.0, 0.0, 0.0]);
    // 20 µm: deep enough in the asymptotic range for the k² term of Δθ to dominate.
    let small = errors(
        PlanarBeamEnd,
        spin(2e-5),
        |_| no_loads::<PlanarBeamEnd>(),
        2.0,
        1e-12,
    );
    assert_slope("spin planar_beam_end θ (20 µm)", &small.theta, 2.0, 0.15);
    assert_slope("spin planar_beam_end tip (20 µm)", &small.tip, 3.0, 0.15);
    // 5 mm: the k³ phase drift is 25× the k² term over this range; the slope is not 2 but the
    // error still falls at least as fast as k².
    let large = errors(
        PlanarBeamEnd,
        spin(5e-3),
        |_| no_loads::<PlanarBeamEnd>(),
        2.0,
        1e-11,
    );
    assert_slope("spin planar_beam_end θ (5 mm)", &large.theta, 2.9, 0.15);
    assert_slope("spin planar_beam_end tip (5 mm)", &large.tip, 3.0, 0.15);
}

/// Rest-to-rest slew by a bang-bang torque scaled by k: the motion is odd in k, so is the
/// error of `z0 + z1`, and it falls at least as k³.
#[test]
fn slew_end_origin_is_third_order() {
    // I_o = 7.2 kg m² about the end: amplitude I_o/2 turns the rigid body 1 rad in 4 s.
    let e = errors(
        PlanarBeamEnd,
        |_| state([0.0, 0.0], 0.0, [0.0; 4]),
        |k| one_load::<PlanarBeamEnd>("torque", bang(0.5 * planar_beam_end::I_O * k)),
        6.0,
        1e-11,
    );
    assert!(measured("slew planar_beam_end θ", &e.theta) >= 2.8);
    assert!(measured("slew planar_beam_end tip", &e.tip) >= 2.8);
}

#[test]
fn slew_mass_centre() {
    let rest = |_| state([0.0, 0.0], 0.0, [0.0; 4]);
    let i_o = quasiflex_bodies::planar_beam::I_O;
    // The couple at the hub turns the beam and, through the slopes of the antisymmetric modes
    // there, bends it.
    let e = errors(
        PlanarBeam,
        rest,
        |k| one_load::<PlanarBeam>("torque", bang(0.5 * i_o * k)),
        6.0,
        1e-11,
    );
    assert!(measured("slew (torque) planar_beam θ", &e.theta) >= 2.8);
    // Mean axes: the elastic rows of full and first order differ only by (ω² − ω0²) M q.
    measured("slew (torque) planar_beam tip", &e.tip);
    assert!(e.tip.iter().all(|&v| v < 1e-11), "{:?}", e.tip);
    // The tip follower force turns the beam (moment X_PUSH · F) and bends it.
    let e = errors(
        PlanarBeam,
        rest,
        |k| one_load::<PlanarBeam>("push", bang(0.5 * i_o * k)),
        6.0,
        1e-11,
    );
    assert!(measured("slew (push) planar_beam θ", &e.theta) >= 2.8);
    // Mean axes: the elastic rows of full and first order differ only by (ω² − ω0²) M q = O(k⁵).
    measured("slew (push) planar_beam tip", &e.tip);
    assert!(e.tip.iter().all(|&v| v < 1e-11), "{:?}", e.tip);
}
