//! Test zoo for the integrators; each problem's mathematics in its comment.

use super::*;
use nalgebra::{Matrix3, Vector1, Vector2, Vector3, Vector4};

/// Riccati `y' = −y²`, `y(0) = 1`: `y(t) = 1 / (1 + t)`.
struct Riccati;
impl OdeSystem<1> for Riccati {
    fn rhs(&mut self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
        dy[0] = -y[0] * y[0];
        Ok(())
    }
}

/// Kepler problem `q̈ = −q/|q|³` with eccentricity `e`, starting at pericentre
/// `q = (1 − e, 0)`, `p = (0, √((1 + e)/(1 − e)))`: period `2π`, so the exact state after one
/// period is the initial state; energy `−1/2`.
struct Kepler;
impl OdeSystem<4> for Kepler {
    fn rhs(&mut self, _t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) -> Result<(), RhsError> {
        let r3 = (y[0] * y[0] + y[1] * y[1]).powf(1.5);
        *dy = Vector4::new(y[2], y[3], -y[0] / r3, -y[1] / r3);
        Ok(())
    }
}

fn kepler_start(e: f64) -> Vector4<f64> {
    Vector4::new(1.0 - e, 0.0, 0.0, ((1.0 + e) / (1.0 - e)).sqrt())
}

/// Torque-free rigid body in principal axes (Euler): `J ω̇ = −ω × J ω`. Invariants:
/// `E = ½ ωᵀ J ω` and `|H| = |J ω|`. `J = diag(2.5, 5, 6.5)` (theory §6.3); spin about the
/// intermediate axis flips periodically.
struct Euler {
    j: Vector3<f64>,
}
impl OdeSystem<3> for Euler {
    fn rhs(&mut self, _t: f64, w: &Vector3<f64>, dw: &mut Vector3<f64>) -> Result<(), RhsError> {
        let h = w.component_mul(&self.j);
        *dw = (-w.cross(&h)).component_div(&self.j);
        Ok(())
    }
}

fn run<I: Integrator, const N: usize, S: OdeSystem<N>>(
    i: &I,
    sys: &mut S,
    y0: SVector<f64, N>,
    t_end: f64,
) -> Outcome<N> {
    i.integrate(sys, 0.0, y0, &[t_end], |_, _| ControlFlow::Continue(()))
        .unwrap()
}

fn fmt_errs(e: &[f64]) -> String {
    e.iter()
        .map(|v| format!("{v:.2e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Least-squares slope of log(err) against log(h).
fn slope(hs: &[f64], errs: &[f64]) -> f64 {
    let n = hs.len() as f64;
    let xs: Vec<f64> = hs.iter().map(|h| h.ln()).collect();
    let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

#[test]
fn rk4_is_order_four_on_kepler() {
    let period = 2.0 * std::f64::consts::PI;
    let y0 = kepler_start(0.5);
    let ns = [400, 800, 1600, 3200];
    let hs: Vec<f64> = ns.iter().map(|&n| period / n as f64).collect();
    let errs: Vec<f64> = hs
        .iter()
        .map(|&h| (run(&Rk4::new(h), &mut Kepler, y0, period).y - y0).norm())
        .collect();
    let p = slope(&hs, &errs);
    eprintln!("RK4 Kepler errors {}, slope {p:.3}", fmt_errs(&errs));
    assert!((p - 4.0).abs() < 0.2, "slope {p}");
}

#[test]
fn rk4_is_order_four_on_riccati() {
    let hs = [0.2, 0.1, 0.05, 0.025];
    let errs: Vec<f64> = hs
        .iter()
        .map(|&h| (run(&Rk4::new(h), &mut Riccati, Vector1::new(1.0), 4.0).y[0] - 0.2).abs())
        .collect();
    let p = slope(&hs, &errs);
    eprintln!("RK4 Riccati errors {}, slope {p:.3}", fmt_errs(&errs));
    assert!((p - 4.0).abs() < 0.2, "slope {p}");
}

#[test]
fn dopri5_is_order_five_with_fixed_steps() {
    let period = 2.0 * std::f64::consts::PI;
    let y0 = kepler_start(0.2);
    let ns = [100, 200, 400, 800];
    let mut hs = vec![];
    let mut errs = vec![];
    for n in ns {
        let h = period / n as f64;
        let mut y = y0;
        let mut k1 = Vector4::zeros();
        Kepler.rhs(0.0, &y, &mut k1).unwrap();
        for i in 0..n {
            let s = dp5_step(&mut Kepler, i as f64 * h, &y, &k1, h)
                .ok()
                .unwrap();
            y = s.y1;
            k1 = s.k[6];
        }
        hs.push(h);
        errs.push((y - y0).norm());
    }
    let p = slope(&hs, &errs);
    eprintln!("DP5 Kepler errors {}, slope {p:.3}", fmt_errs(&errs));
    assert!((p - 5.0).abs() < 0.2, "slope {p}");
}

/// `y' = y cos t`, `y(0) = 1`: `y = exp(sin t)`.
struct ExpSin;
impl OdeSystem<1> for ExpSin {
    fn rhs(&mut self, t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
        dy[0] = y[0] * t.cos();
        Ok(())
    }
}

/// Harmonic oscillator `ẍ = −x`, `x(0) = 1`, `ẋ(0) = 0`: `x = cos t`.
struct Oscillator;
impl OdeSystem<2> for Oscillator {
    fn rhs(&mut self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) -> Result<(), RhsError> {
        *dy = Vector2::new(y[1], -y[0]);
        Ok(())
    }
}

#[test]
fn dopri5_meets_tolerance_on_known_solutions() {
    let mut kepler_errs = vec![];
    for rtol in [1e-6, 1e-8, 1e-10] {
        let atol = rtol * 1e-3;
        let dp = Dopri5::new(rtol, atol);
        let r = run(&dp, &mut Riccati, Vector1::new(1.0), 10.0);
        let e_ric = ((r.y[0] - 1.0 / 11.0) / (1.0 / 11.0)).abs();
        let s = run(&dp, &mut ExpSin, Vector1::new(1.0), 10.0);
        let e_exp = (s.y[0] - 10f64.sin().exp()).abs() / 10f64.sin().exp();
        let o = run(&dp, &mut Oscillator, Vector2::new(1.0, 0.0), 10.0);
        let e_osc = (o.y - Vector2::new(10f64.cos(), -10f64.sin())).norm();
        let period = 2.0 * std::f64::consts::PI;
        let y0 = kepler_start(0.5);
        let k = run(&dp, &mut Kepler, y0, period);
        let e_kep = (k.y - y0).norm() / y0.norm();
        eprintln!(
            "rtol {rtol:e}: rel err Riccati {e_ric:.2e}, exp(sin) {e_exp:.2e}, oscillator {e_osc:.2e}, Kepler(e=0.5, 1 period) {e_kep:.2e}"
        );
        assert!(e_ric <= 10.0 * rtol, "Riccati {e_ric} > 10·{rtol}");
        assert!(e_exp <= 10.0 * rtol, "exp(sin) {e_exp} > 10·{rtol}");
        assert!(e_osc <= 10.0 * rtol, "oscillator {e_osc} > 10·{rtol}");
        kepler_errs.push(e_kep);
    }
    // Kepler amplifies local errors along the eccentric orbit (error in the period turns into a
    // phase error), so only proportionality is checked: each 100× tighter rtol gains ≥ 40×.
    assert!(kepler_errs[0] / kepler_errs[1] > 40.0 && kepler_errs[1] / kepler_errs[2] > 40.0);
}

#[test]
fn dense_output_matches_exact_solution() {
    let rtol = 1e-8;
    let dp = Dopri5::new(rtol, 1e-12);
    let times: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.01).collect();
    let mut worst: f64 = 0.0;
    let mut seen = 0;
    let out = dp
        .integrate(&mut Riccati, 0.0, Vector1::new(1.0), &times, |t, y| {
            let exact = 1.0 / (1.0 + t);
            worst = worst.max(((y[0] - exact) / exact).abs());
            seen += 1;
            ControlFlow::Continue(())
        })
        .unwrap();
    eprintln!("dense Riccati worst rel err {worst:.2e}, {:?}", out.stats);
    assert_eq!(seen, times.len());
    // Far fewer steps than outputs, so most outputs come from the continuous extension.
    assert!(out.stats.steps < 200, "{:?}", out.stats);
    assert!(worst <= 10.0 * rtol, "{worst}");

    let mut worst: f64 = 0.0;
    let out = dp
        .integrate(
            &mut Oscillator,
            0.0,
            Vector2::new(1.0, 0.0),
            &times,
            |t, y| {
                worst = worst.max((y - Vector2::new(t.cos(), -t.sin())).norm());
                ControlFlow::Continue(())
            },
        )
        .unwrap();
    eprintln!("dense oscillator worst err {worst:.2e}, {:?}", out.stats);
    assert!(out.stats.steps < 200, "{:?}", out.stats);
    assert!(worst <= 10.0 * rtol, "{worst}");
}

#[test]
fn torque_free_intermediate_axis_conserves_energy_and_momentum() {
    let j = Vector3::new(2.5, 5.0, 6.5);
    let mut sys = Euler { j };
    let w0 = Vector3::new(1e-3, 1.0, 1e-3);
    let energy = |w: &Vector3<f64>| 0.5 * w.dot(&w.component_mul(&j));
    let hnorm = |w: &Vector3<f64>| w.component_mul(&j).norm();
    let (e0, h0) = (energy(&w0), hnorm(&w0));
    let times: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.1).collect();
    let mut de: f64 = 0.0;
    let mut dh: f64 = 0.0;
    let mut min_wy: f64 = 1.0;
    let rtol = 1e-10;
    let out = Dopri5::new(rtol, 1e-13)
        .integrate(&mut sys, 0.0, w0, &times, |_, w| {
            de = de.max((energy(w) - e0).abs() / e0);
            dh = dh.max((hnorm(w) - h0).abs() / h0);
            min_wy = min_wy.min(w[1]);
            ControlFlow::Continue(())
        })
        .unwrap();
    eprintln!(
        "Euler body over 100 s: energy drift {de:.2e}, |H| drift {dh:.2e}, min ω_y {min_wy:.3}, {:?}",
        out.stats
    );
    assert!(min_wy < -0.9, "the spin must flip (intermediate axis)");
    assert!(de < 100.0 * rtol && dh < 100.0 * rtol, "{de} {dh}");

    // Same with RK4.
    let (mut de, mut dh) = (0.0_f64, 0.0_f64);
    Rk4::new(1e-3)
        .integrate(&mut sys, 0.0, w0, &times, |_, w| {
            de = de.max((energy(w) - e0).abs() / e0);
            dh = dh.max((hnorm(w) - h0).abs() / h0);
            ControlFlow::Continue(())
        })
        .unwrap();
    eprintln!("RK4 h=1e-3: energy drift {de:.2e}, |H| drift {dh:.2e}");
    assert!(de < 1e-9 && dh < 1e-9);
}

#[test]
fn dopri5_stats_snapshot_on_kepler() {
    let out = run(
        &Dopri5::new(1e-8, 1e-10),
        &mut Kepler,
        kepler_start(0.5),
        2.0 * std::f64::consts::PI,
    );
    eprintln!("{:?}", out.stats);
    // Snapshot: a change in the step controller shows here (the PI controller took 96 steps
    // with 3 rejections where the classical one took 90 with 7). FSAL: 6 evaluations per attempt,
    // plus 1 at the start and 1 for the initial-step probe.
    assert_eq!(
        out.stats.rhs_evals,
        6 * (out.stats.steps + out.stats.rejected) + 2
    );
    assert_eq!(
        out.stats,
        Stats {
            steps: 96,
            rejected: 3,
            rhs_evals: 596,
            factorizations: 0,
            max_norm_error: 0.0,
        }
    );
}

/// `y' = y²`, `y(0) = 1`, blows up at `t = 1`.
struct BlowUp;
impl OdeSystem<1> for BlowUp {
    fn rhs(&mut self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
        dy[0] = y[0] * y[0];
        Ok(())
    }
}

#[test]
fn blow_up_is_reported_near_the_singularity() {
    let e = Dopri5::new(1e-8, 1e-10)
        .integrate(&mut BlowUp, 0.0, Vector1::new(1.0), &[2.0], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap_err();
    eprintln!("{e}");
    match e {
        IntegrateError::StepSizeTooSmall { t, .. } | IntegrateError::NonFinite { t, .. } => {
            assert!((t - 1.0).abs() < 1e-3, "{t}")
        }
        IntegrateError::MaxSteps { t, .. } => assert!((t - 1.0).abs() < 1e-3, "{t}"),
        other => panic!("{other:?}"),
    }
    // RK4 marches straight through and must report, not return, the non-finite state.
    let e = Rk4::new(0.1)
        .integrate(&mut BlowUp, 0.0, Vector1::new(1.0), &[3.0], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap_err();
    assert!(matches!(e, IntegrateError::NonFinite { .. }), "{e:?}");
}

/// A system whose mass matrix becomes singular at `t = 0.5`.
struct SingularLater;
impl OdeSystem<1> for SingularLater {
    fn rhs(&mut self, t: f64, _y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
        let m = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, (0.5 - t).max(0.0));
        crate::Factorization::new(m).ok_or(RhsError::SingularMassMatrix)?;
        dy[0] = 1.0;
        Ok(())
    }
}

#[test]
fn singular_mass_matrix_is_reported_with_its_time() {
    let e = Dopri5::new(1e-8, 1e-10)
        .integrate(
            &mut SingularLater,
            0.0,
            Vector1::new(0.0),
            &[1.0],
            |_, _| ControlFlow::Continue(()),
        )
        .unwrap_err();
    eprintln!("{e}");
    match e {
        IntegrateError::SingularMassMatrix { t } => assert!((t - 0.5).abs() < 1e-6, "{t}"),
        other => panic!("{other:?}"),
    }
    let e = Rk4::new(0.01)
        .integrate(
            &mut SingularLater,
            0.0,
            Vector1::new(0.0),
            &[1.0],
            |_, _| ControlFlow::Continue(()),
        )
        .unwrap_err();
    assert!(
        matches!(e, IntegrateError::SingularMassMatrix { t } if (t - 0.5).abs() < 0.011),
        "{e:?}"
    );
}

#[test]
fn max_steps_and_observer_stop() {
    let dp = Dopri5 {
        max_steps: 5,
        ..Dopri5::new(1e-10, 1e-12)
    };
    let e = dp
        .integrate(&mut Kepler, 0.0, kepler_start(0.5), &[10.0], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap_err();
    assert!(
        matches!(e, IntegrateError::MaxSteps { max_steps: 5, .. }),
        "{e:?}"
    );

    let times = [0.0, 1.0, 2.0, 3.0];
    let out = Dopri5::new(1e-8, 1e-10)
        .integrate(&mut Riccati, 0.0, Vector1::new(1.0), &times, |t, _| {
            if t >= 2.0 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert!(out.stopped && out.t == 2.0);
    assert!((out.y[0] - 1.0 / 3.0).abs() < 1e-7);
}

#[test]
fn bad_settings_are_rejected() {
    let e = Dopri5::new(0.0, 0.0)
        .integrate(&mut Riccati, 0.0, Vector1::new(1.0), &[1.0], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap_err();
    assert!(matches!(e, IntegrateError::InvalidSetting { .. }));
    let e = Rk4::new(0.1)
        .integrate(&mut Riccati, 0.0, Vector1::new(1.0), &[1.0, 0.5], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap_err();
    assert!(matches!(e, IntegrateError::InvalidSetting { .. }));
}

/// `y' = −y` from 1: `e^{−t}` reaches the subnormal range (< 2.2e-308) after t ≈ 708. The
/// integrators flush it to zero rather than carry subnormals (a hundredfold slower on x86).
struct Decay;
impl OdeSystem<1> for Decay {
    fn rhs(&mut self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
        dy[0] = -y[0];
        Ok(())
    }
}

fn decay_outputs(integ: &impl Integrator, t_out: &[f64]) -> Vec<f64> {
    let mut seen = Vec::new();
    integ
        .integrate(&mut Decay, 0.0, Vector1::new(1.0), t_out, |_, y| {
            seen.push(y[0]);
            ControlFlow::Continue(())
        })
        .unwrap();
    seen
}

#[test]
fn states_never_become_subnormal() {
    let t_out: Vec<f64> = (1..=800).map(f64::from).collect();
    for (name, seen) in [
        ("rk4", decay_outputs(&Rk4::new(0.05), &t_out)),
        ("dopri5", decay_outputs(&Dopri5::new(1e-8, 1e-320), &t_out)),
        ("exp_rk4", decay_outputs(&crate::ExpRk4::new(0.05), &t_out)),
    ] {
        assert_eq!(seen.len(), t_out.len(), "{name}");
        assert!(
            seen.iter().all(|v| !v.is_subnormal()),
            "{name}: subnormal state"
        );
        // Normal down to the flush, then exactly zero (e^{−700} ≈ 1e-304 is still normal).
        assert!(
            seen[699] > 0.0 && seen[799] == 0.0,
            "{name}: {:e}, {:e}",
            seen[699],
            seen[799]
        );
    }
}

/// `ẏ = u(t)` with a unit step of `u` at `t = 0.3`: `y = max(0, t − 0.3)`. The system declares
/// the breakpoint, so Dormand–Prince ends a step there and is exact (the solution is piecewise
/// linear) without rejecting a step; the same problem without the declaration needs rejections
/// around the kink and is not exact.
struct StepInput {
    declare: bool,
}
impl OdeSystem<1> for StepInput {
    fn rhs(&mut self, t: f64, _y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
        dy[0] = if t >= 0.3 { 1.0 } else { 0.0 };
        Ok(())
    }
    fn breakpoints(&self) -> Vec<f64> {
        if self.declare { vec![0.3] } else { Vec::new() }
    }
}

#[test]
fn dopri5_ends_steps_at_declared_breakpoints() {
    let run = |declare: bool| {
        let mut last = 0.0;
        let out = Dopri5::new(1e-10, 1e-12)
            .integrate(
                &mut StepInput { declare },
                0.0,
                Vector1::new(0.0),
                &[1.0],
                |_, y| {
                    last = y[0];
                    ControlFlow::Continue(())
                },
            )
            .unwrap();
        ((last - 0.7_f64).abs(), out.stats.rejected)
    };
    let (err_declared, rejected_declared) = run(true);
    let (err_plain, rejected_plain) = run(false);
    assert!(err_declared < 1e-14, "{err_declared:e}");
    assert_eq!(rejected_declared, 0);
    assert!(
        rejected_plain > 0 && err_plain > 1e3 * err_declared.max(1e-16),
        "without the breakpoint: error {err_plain:e}, {rejected_plain} rejections"
    );
}

#[test]
fn fixed_step_schemes_end_steps_at_declared_breakpoints() {
    // h = 0.07 does not divide 0.3: without the declaration a step straddles the jump.
    fn run<I: Integrator>(integ: &I, declare: bool) -> (f64, usize) {
        let out = integ
            .integrate(
                &mut StepInput { declare },
                0.0,
                Vector1::new(0.0),
                &[0.5, 1.0],
                |_, _| ControlFlow::Continue(()),
            )
            .unwrap();
        ((out.y[0] - 0.7).abs(), out.stats.steps)
    }
    for (name, declared, plain) in [
        (
            "rk4",
            run(&Rk4::new(0.07), true),
            run(&Rk4::new(0.07), false),
        ),
        (
            "exp_rk4",
            run(&crate::ExpRk4::new(0.07), true),
            run(&crate::ExpRk4::new(0.07), false),
        ),
    ] {
        // Piecewise linear, and each piece is integrated exactly.
        assert!(declared.0 < 1e-14, "{name}: error {:e}", declared.0);
        assert!(
            plain.0 > 1e-3,
            "{name}: without the breakpoint the error {:e} should be of the step's order",
            plain.0
        );
        // [0, 0.3) in 5 steps and [0.3, 0.5] in 3, where [0, 0.5] alone takes 8; then 8.
        assert_eq!((declared.1, plain.1), (16, 16), "{name}");
    }
}
