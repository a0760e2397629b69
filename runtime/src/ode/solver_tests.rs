//! The stepping API: a run stepped by hand is the run `integrate` makes, bit for bit, for
//! every scheme; interpolation has its order; inputs changed between steps (a zero-order hold)
//! give the exact piecewise solution; a replaced state restarts the scheme.

use super::*;
use crate::{ExpRk4, GeneralizedAlpha};
use nalgebra::{Vector1, Vector2, Vector4};

/// Kepler problem, eccentricity 0.5 (period 2π).
struct Kepler;
impl OdeSystem<4> for Kepler {
    fn rhs(&mut self, _t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) -> Result<(), RhsError> {
        let r3 = (y[0] * y[0] + y[1] * y[1]).powf(1.5);
        *dy = Vector4::new(y[2], y[3], -y[0] / r3, -y[1] / r3);
        Ok(())
    }
}

fn kepler0() -> Vector4<f64> {
    let e = 0.5;
    Vector4::new(1.0 - e, 0.0, 0.0, ((1.0 + e) / (1.0 - e)).sqrt())
}

/// A damped oscillator forced by a held input: `ẍ + 0.2 ẋ + 4 x = u`, with a breakpoint at
/// 0.35 s where the forcing's slope jumps (`u + t` before, `u` after).
struct Held {
    u: f64,
}
impl OdeSystem<2> for Held {
    fn rhs(&mut self, t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) -> Result<(), RhsError> {
        let ramp = if t < 0.35 { t } else { 0.0 };
        *dy = Vector2::new(y[1], self.u + ramp - 0.2 * y[1] - 4.0 * y[0]);
        Ok(())
    }
    fn breakpoints(&self) -> Vec<f64> {
        vec![0.35]
    }
}

/// Outputs by `integrate` and by a hand loop of `advance_to` over the same solver kind.
fn same_by_hand<I: Integrator, const N: usize, S: OdeSystem<N>>(
    integ: &I,
    mut make: impl FnMut() -> S,
    y0: SVector<f64, N>,
    t_out: &[f64],
) {
    let mut by_integrate = Vec::new();
    let outcome = integ
        .integrate(&mut make(), 0.0, y0, t_out, |t, y| {
            by_integrate.push((t, *y));
            ControlFlow::Continue(())
        })
        .unwrap();
    let mut solver = integ
        .solver(make(), 0.0, y0, *t_out.last().unwrap())
        .unwrap();
    let by_hand: Vec<_> = t_out
        .iter()
        .map(|&t| (t, solver.advance_to(t).unwrap()))
        .collect();
    assert_eq!(by_integrate, by_hand);
    assert_eq!(outcome.stats, solver.stats());
    assert_eq!((outcome.t, outcome.y), (solver.time(), *solver.state()));
}

#[test]
fn stepping_by_hand_is_integrate_bit_for_bit() {
    let t_out: Vec<f64> = (0..=40).map(|i| 0.05 * i as f64).collect();
    same_by_hand(&Rk4::new(0.013), || Kepler, kepler0(), &t_out);
    same_by_hand(&Dopri5::new(1e-8, 1e-10), || Kepler, kepler0(), &t_out);
    same_by_hand(&ExpRk4::new(0.02), || Kepler, kepler0(), &t_out);
    same_by_hand(
        &GeneralizedAlpha::new(0.01, 0.6),
        || Kepler,
        kepler0(),
        &t_out,
    );
    let held = || Held { u: 1.0 };
    let y0 = Vector2::new(0.1, 0.0);
    same_by_hand(&Rk4::new(0.013), held, y0, &t_out);
    same_by_hand(&Dopri5::new(1e-8, 1e-10), held, y0, &t_out);
    same_by_hand(&GeneralizedAlpha::trapezoidal(0.01), held, y0, &t_out);
}

/// `step()` never passes a breakpoint or the stop time, and lands on both.
#[test]
fn steps_end_at_breakpoints_and_the_stop_time() {
    for mut solver in [
        AnySolverKind::Dopri5.start(0.8),
        AnySolverKind::Rk4.start(0.8),
    ] {
        let mut times = vec![solver.time()];
        while solver.time() < solver.stop_time() {
            times.push(solver.step().unwrap());
        }
        assert!(times.contains(&0.35), "{times:?}");
        assert_eq!(*times.last().unwrap(), 0.8);
        assert!(times.windows(2).all(|w| w[0] < w[1]));
        assert!(solver.step().is_err(), "a step past the stop time");
    }
}

enum AnySolverKind {
    Dopri5,
    Rk4,
}

impl AnySolverKind {
    fn start(&self, t_stop: f64) -> AnySolver<2, Held> {
        let spec = match self {
            Self::Dopri5 => crate::IntegratorSpec::Dopri5 {
                rtol: 1e-8,
                atol: 1e-10,
                h_max: None,
                max_steps: None,
            },
            Self::Rk4 => crate::IntegratorSpec::Rk4 { step: 0.03 },
        };
        spec.solver(Held { u: 1.0 }, 0.0, Vector2::new(0.1, 0.0), t_stop)
            .unwrap()
    }
}

/// `ẏ = u` held over samples of 0.1 s, `u_k = sin(k)`: every scheme is exact on it, so the
/// state at each sample is the sum of the held inputs times the sample time.
struct Integrate {
    u: f64,
}
impl OdeSystem<1> for Integrate {
    fn rhs(&mut self, _t: f64, _y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
        dy[0] = self.u;
        Ok(())
    }
}

#[test]
fn inputs_held_between_samples_give_the_piecewise_solution() {
    let schemes = [
        crate::IntegratorSpec::Dopri5 {
            rtol: 1e-9,
            atol: 1e-12,
            h_max: None,
            max_steps: None,
        },
        crate::IntegratorSpec::Rk4 { step: 0.03 },
        crate::IntegratorSpec::ExpRk4 { step: 0.03 },
        crate::IntegratorSpec::Trapezoidal { step: 0.03 },
        crate::IntegratorSpec::GeneralizedAlpha {
            step: 0.03,
            rho_inf: 0.5,
        },
    ];
    for spec in schemes {
        let mut solver = spec
            .solver(Integrate { u: 0.0 }, 0.0, Vector1::new(0.0), 0.0)
            .unwrap();
        let mut exact = 0.0;
        for k in 0..20 {
            let u = (k as f64).sin();
            solver.system_mut().u = u;
            solver.restart();
            let t = 0.1 * (k + 1) as f64;
            solver.set_stop_time(t).unwrap();
            let y = solver.advance_to(t).unwrap();
            exact += 0.1 * u;
            // The sample is reached exactly: the next input starts there.
            assert_eq!(solver.time(), t, "{spec:?}");
            assert!(
                (y[0] - exact).abs() < 1e-13,
                "{spec:?}: {} vs {exact}",
                y[0]
            );
        }
    }
}

/// Continuing from a replaced state is a fresh run from that state.
#[test]
fn a_replaced_state_is_a_fresh_start() {
    let integ = Dopri5::new(1e-9, 1e-12);
    let mut solver = integ.solver(Kepler, 0.0, kepler0(), 1.0).unwrap();
    solver.advance_to(1.0).unwrap();
    let y_mid = Vector4::new(0.3, 0.4, -0.9, 0.6);
    solver.set_state(1.5, y_mid).unwrap();
    solver.set_stop_time(3.0).unwrap();
    let continued = solver.advance_to(3.0).unwrap();
    // A fresh solver from (1.5, y_mid) differs only by the step-size history kept.
    let fresh = integ
        .solver(Kepler, 1.5, y_mid, 3.0)
        .unwrap()
        .advance_to(3.0)
        .unwrap();
    assert!((continued - fresh).norm() < 1e-7, "{continued} vs {fresh}");
    // And generalized-α, which carries rates: restarted, it is the fresh run bit for bit.
    let alpha = GeneralizedAlpha::new(0.01, 0.5);
    let mut s = alpha.solver(Kepler, 0.0, kepler0(), 1.0).unwrap();
    s.advance_to(1.0).unwrap();
    s.set_state(1.5, y_mid).unwrap();
    let a = s.advance_to(3.0).unwrap();
    let b = alpha
        .solver(Kepler, 1.5, y_mid, 3.0)
        .unwrap()
        .advance_to(3.0)
        .unwrap();
    assert_eq!(a, b);
    assert!(
        s.set_state(0.0, Vector4::new(f64::NAN, 0.0, 0.0, 0.0))
            .is_err()
    );
}

/// Interpolation inside a step: Dormand–Prince's continuous extension and the fixed-step
/// schemes' Hermite cubic converge at their orders (local error `O(h⁵)` and `O(h⁴)`) on
/// `ẏ = cos t`, `y = sin t`.
struct Cos;
impl OdeSystem<1> for Cos {
    fn rhs(&mut self, t: f64, _y: &Vector1<f64>, dy: &mut Vector1<f64>) -> Result<(), RhsError> {
        dy[0] = t.cos();
        Ok(())
    }
}

#[test]
fn interpolation_inside_a_step_has_its_order() {
    let mid_error = |h: f64, dopri: bool| {
        let t0 = 0.3;
        let (t_mid, t1) = (t0 + 0.37 * h, t0 + h);
        let y0 = Vector1::new(t0.sin());
        let y = if dopri {
            let mut s = Dopri5 {
                h_init: Some(h),
                fac_max: 1.0 + 1e-9,
                ..Dopri5::new(1.0, 1.0)
            }
            .solver(Cos, t0, y0, t1)
            .unwrap();
            s.step().unwrap();
            s.interpolate(t_mid).unwrap()
        } else {
            let mut s = Rk4::new(h).solver(Cos, t0, y0, t1).unwrap();
            s.step().unwrap();
            s.interpolate(t_mid).unwrap()
        };
        (y[0] - t_mid.sin()).abs()
    };
    for (dopri, order) in [(true, 5.0), (false, 4.0)] {
        let (e1, e2) = (mid_error(0.2, dopri), mid_error(0.1, dopri));
        let observed = (e1 / e2).log2();
        assert!(
            (observed - order).abs() < 0.35,
            "dopri = {dopri}: local order {observed:.2} ({e1:.2e}, {e2:.2e})"
        );
    }
    // Outside the last step is an error, not an extrapolation.
    let mut s = Rk4::new(0.1)
        .solver(Cos, 0.0, Vector1::new(0.0), 1.0)
        .unwrap();
    s.step().unwrap();
    assert!(s.interpolate(0.5).is_err());
}
