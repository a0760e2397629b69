//! Generalized-α and the trapezoidal rule on small systems with known solutions: second order
//! for every `ρ∞` (with a Jacobian of the system's own and with differences), exactness of
//! `ρ∞ = 1` as the trapezoidal rule, typed errors.

use super::*;
use nalgebra::{Vector1, Vector2};
use std::ops::ControlFlow;

/// The pendulum `θ̈ = −sin θ`, with its Jacobian or without.
struct Pendulum {
    own_jacobian: bool,
}

impl OdeSystem<2> for Pendulum {
    fn rhs(&mut self, _t: f64, z: &Vector2<f64>, dz: &mut Vector2<f64>) -> Result<(), RhsError> {
        *dz = Vector2::new(z[1], -z[0].sin());
        Ok(())
    }
    fn jacobian(
        &mut self,
        _t: f64,
        z: &Vector2<f64>,
        jac: &mut SMatrix<f64, 2, 2>,
    ) -> Result<bool, RhsError> {
        *jac = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -z[0].cos(), 0.0);
        Ok(self.own_jacobian)
    }
}

fn end_state(integ: &impl Integrator, sys: &mut impl OdeSystem<2>, t: f64) -> Vector2<f64> {
    integ
        .integrate(sys, 0.0, Vector2::new(1.0, 0.0), &[t], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap()
        .y
}

#[test]
fn second_order_for_every_rho_inf() {
    let reference = end_state(
        &crate::Dopri5::new(1e-13, 1e-15),
        &mut Pendulum { own_jacobian: true },
        5.0,
    );
    for own_jacobian in [true, false] {
        for rho in [1.0, 0.8, 0.5, 0.0] {
            let errs: Vec<f64> = [0.04, 0.02, 0.01]
                .iter()
                .map(|&h| {
                    let mut s = GeneralizedAlpha::new(h, rho);
                    s.newton.rtol = 1e-13;
                    (end_state(&s, &mut Pendulum { own_jacobian }, 5.0) - reference).amax()
                })
                .collect();
            for w in errs.windows(2) {
                let order = (w[0] / w[1]).log2();
                assert!(
                    (order - 2.0).abs() < 0.1,
                    "ρ∞ = {rho}, own Jacobian {own_jacobian}: order {order} ({errs:?})"
                );
            }
        }
    }
}

/// On `ż = A z` the trapezoidal rule is `z₊ = (I − hA/2)⁻¹ (I + hA/2) z` exactly.
#[test]
fn rho_one_is_the_trapezoidal_rule() {
    struct Linear;
    impl OdeSystem<2> for Linear {
        fn rhs(
            &mut self,
            _t: f64,
            z: &Vector2<f64>,
            dz: &mut Vector2<f64>,
        ) -> Result<(), RhsError> {
            *dz = Vector2::new(z[1], -100.0 * z[0] - 0.3 * z[1]);
            Ok(())
        }
    }
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -100.0, -0.3);
    let h = 0.5; // hω = 5
    let eye = SMatrix::<f64, 2, 2>::identity();
    let step = (eye - a * (h / 2.0)).try_inverse().unwrap() * (eye + a * (h / 2.0));
    let mut z = Vector2::new(1.0, 0.0);
    for _ in 0..8 {
        z = step * z;
    }
    let got = end_state(&GeneralizedAlpha::trapezoidal(h), &mut Linear, 4.0);
    assert!((got - z).amax() < 1e-9 * z.amax(), "{got} vs {z}");
}

/// `ż = z²` from 1 with `h = 2`: the trapezoidal equation `z₊ − 1 = 1 + z₊²` has no real
/// root, so Newton cannot converge: an error at the step's end time, not a panic.
#[test]
fn a_step_without_solution_is_newton_failed_at_its_time() {
    struct Blowup;
    impl OdeSystem<1> for Blowup {
        fn rhs(
            &mut self,
            _t: f64,
            z: &Vector1<f64>,
            dz: &mut Vector1<f64>,
        ) -> Result<(), RhsError> {
            dz[0] = z[0] * z[0];
            Ok(())
        }
    }
    let r = GeneralizedAlpha::trapezoidal(2.0).integrate(
        &mut Blowup,
        0.0,
        Vector1::new(1.0),
        &[2.0],
        |_, _| ControlFlow::Continue(()),
    );
    match r {
        Err(IntegrateError::NewtonFailed { t, iterations, .. }) => {
            assert_eq!(t, 2.0);
            assert!(iterations >= 2);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_settings_are_refused() {
    for (h, rho) in [
        (0.0, 0.5),
        (f64::NAN, 0.5),
        (0.1, -0.1),
        (0.1, 1.5),
        (0.1, f64::NAN),
    ] {
        let r = GeneralizedAlpha::new(h, rho).integrate(
            &mut Pendulum { own_jacobian: true },
            0.0,
            Vector2::new(1.0, 0.0),
            &[1.0],
            |_, _| ControlFlow::Continue(()),
        );
        assert!(
            matches!(r, Err(IntegrateError::InvalidSetting { .. })),
            "h = {h}, ρ∞ = {rho}: {r:?}"
        );
    }
}

/// The parameters of JWH: `ρ∞ = 1` is `α_m = α_f = γ = ½`; `ρ∞ = 0` is `α_m = 3/2`, `α_f = 1`.
#[test]
fn parameters_of_the_extremes() {
    assert_eq!(
        AlphaParameters::new(1.0),
        AlphaParameters {
            alpha_m: 0.5,
            alpha_f: 0.5,
            gamma: 0.5
        }
    );
    assert_eq!(
        AlphaParameters::new(0.0),
        AlphaParameters {
            alpha_m: 1.5,
            alpha_f: 1.0,
            gamma: 1.0
        }
    );
}
