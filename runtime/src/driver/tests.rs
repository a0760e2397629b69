//! Adapters and the perturbation driver on hand-written toy models.

use super::*;
use crate::loads::{LoadProfile, LoadSet, NoLoads};
use crate::model::{Momentum, Reconstruct, ValiditySample};
use crate::monitor::ConservationMonitor;
use crate::ode::{Dopri5, Integrator, Rk4};
use nalgebra::{Matrix1, Matrix2, Matrix3, Vector1, Vector2, Vector3, Vector4};
use std::ops::ControlFlow;

/// Rigid planar body, origin `o` on the body x axis at distance `s/m` from the mass centre
/// (first moment `S = s e_x`), inertia `i` about `o`; one load: torque about `o`.
/// theory (S2) with `q = 0`, body components, `a_x = V̇x − ωVy`, `a_y = V̇y + ωVx`:
/// `m a_x − s ω² = 0`, `m a_y + s ω̇ = 0`, `s a_y + i ω̇ = M`.
/// `y = (Rx, Ry, θ)`, `x = (Vx, Vy, ω)`.
struct RigidPlanar {
    m: f64,
    s: f64,
    i: f64,
}

impl RigidPlanar {
    fn mass(&self) -> Matrix3<f64> {
        Matrix3::new(self.m, 0.0, 0.0, 0.0, self.m, self.s, 0.0, self.s, self.i)
    }
    fn rhs_f(&self, x: &Vector3<f64>, u: &[f64]) -> Vector3<f64> {
        let (vx, vy, w) = (x[0], x[1], x[2]);
        let torque = u.first().copied().unwrap_or(0.0);
        Vector3::new(
            self.m * w * vy + self.s * w * w,
            -self.m * w * vx,
            torque - self.s * w * vx,
        )
    }
    fn kin(y: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
        let (s, c) = y[2].sin_cos();
        Vector3::new(c * x[0] - s * x[1], s * x[0] + c * x[1], x[2])
    }
}

impl FullModel<3, 3> for RigidPlanar {
    fn kinematics(&self, y: &Vector3<f64>, x: &Vector3<f64>, ydot: &mut Vector3<f64>) {
        *ydot = Self::kin(y, x);
    }
    fn mass_matrix(&self, _y: &Vector3<f64>, m: &mut Matrix3<f64>) {
        *m = self.mass();
    }
    fn forcing(&self, _y: &Vector3<f64>, x: &Vector3<f64>, u: &[f64], f: &mut Vector3<f64>) {
        *f = self.rhs_f(x, u);
    }
    fn energy(&self, _y: &Vector3<f64>, x: &Vector3<f64>) -> f64 {
        0.5 * x.dot(&(self.mass() * x))
    }
    fn momentum(&self, y: &Vector3<f64>, x: &Vector3<f64>) -> Momentum {
        // P_b = m V + ω × S; H_b = S × V + I ω (z); H_O = R × P_I + H_b.
        let pb = Vector2::new(self.m * x[0], self.m * x[1] + self.s * x[2]);
        let (s, c) = y[2].sin_cos();
        let pi = Vector2::new(c * pb[0] - s * pb[1], s * pb[0] + c * pb[1]);
        let hb = self.s * x[1] + self.i * x[2];
        Momentum {
            linear: [pi[0], pi[1], 0.0],
            angular: [0.0, 0.0, y[0] * pi[1] - y[1] * pi[0] + hb],
        }
    }
}

impl ZeroOrderModel<3, 3> for RigidPlanar {
    fn kinematics(&self, y0: &Vector3<f64>, x0: &Vector3<f64>, ydot0: &mut Vector3<f64>) {
        *ydot0 = Self::kin(y0, x0);
    }
    fn mass_matrix(&self, m0: &mut Matrix3<f64>) {
        *m0 = self.mass();
    }
    fn forcing(&self, _y0: &Vector3<f64>, x0: &Vector3<f64>, u: &[f64], f0: &mut Vector3<f64>) {
        *f0 = self.rhs_f(x0, u);
    }
}

const BODY: RigidPlanar = RigidPlanar {
    m: 2.0,
    s: 0.7,
    i: 1.1,
};

#[test]
fn full_ode_conserves_energy_and_momentum_of_a_free_rigid_body() {
    let mut ode = FullOde::<_, _, 3, 3, 6>::new(BODY, NoLoads, Some(0)).unwrap();
    let z0 = FullOde::<RigidPlanar, NoLoads, 3, 3, 6>::state(
        &Vector3::new(0.3, -0.2, 0.4),
        &Vector3::new(0.5, -0.3, 2.0),
    );
    let mut mon = ConservationMonitor::new(ode.energy(&z0), ode.momentum(&z0));
    let times: Vec<f64> = (0..=200).map(|i| i as f64 * 0.1).collect();
    let mut zs = vec![];
    let out = Dopri5::new(1e-11, 1e-13)
        .integrate(&mut ode, 0.0, z0, &times, |t, z| {
            let (y, x) = FullOde::<RigidPlanar, NoLoads, 3, 3, 6>::parts(z);
            mon.observe(t, BODY.energy(&y, &x), &BODY.momentum(&y, &x));
            zs.push(*z);
            ControlFlow::Continue(())
        })
        .unwrap();
    let d = mon.max();
    eprintln!("FullOde rigid planar, 20 s: drift {d:?}, {:?}", out.stats);
    assert!(
        d.energy < 1e-9 && d.linear < 1e-9 && d.angular < 1e-9,
        "{d:?}"
    );
    // One factorisation per right-hand side evaluation.
    assert_eq!(out.stats.factorizations, out.stats.rhs_evals);

    // The rigid adapter runs the same equations with M0r factorised once.
    let mut rigid = RigidOde::<_, _, 3, 3, 6>::new(BODY, NoLoads, None).unwrap();
    let mut k = 0;
    let mut worst: f64 = 0.0;
    let out_r = Dopri5::new(1e-11, 1e-13)
        .integrate(&mut rigid, 0.0, z0, &times, |_, z| {
            worst = worst.max((z - zs[k]).norm());
            k += 1;
            ControlFlow::Continue(())
        })
        .unwrap();
    eprintln!("RigidOde vs FullOde: {worst:.2e}, {:?}", out_r.stats);
    assert!(worst < 1e-12, "{worst}");
    assert_eq!(out_r.stats.factorizations, 0);
}

#[test]
fn bang_bang_torque_is_rest_to_rest() {
    // Origin at the mass centre (s = 0): ω̇ = M/I. For the versine bang-bang of amplitude A and
    // duration T the final angle is θ = A T² / (8 I) and the final rate is zero.
    let body = RigidPlanar {
        m: 1.0,
        s: 0.0,
        i: 2.0,
    };
    let loads = LoadSet::new(vec![LoadProfile::BangBang {
        amplitude: 5.0,
        start: 1.0,
        duration: 4.0,
        ramp: None,
    }]);
    let mut ode = RigidOde::<_, _, 3, 3, 6>::new(body, loads, Some(1)).unwrap();
    let out = Dopri5 {
        h_max: 0.1,
        ..Dopri5::new(1e-11, 1e-13)
    }
    .integrate(&mut ode, 0.0, nalgebra::SVector::zeros(), &[6.0], |_, _| {
        ControlFlow::Continue(())
    })
    .unwrap();
    let theta = 5.0 * 16.0 / (8.0 * 2.0);
    eprintln!(
        "bang-bang: θ = {} (exact {theta}), ω = {:e}",
        out.y[2], out.y[5]
    );
    assert!((out.y[2] - theta).abs() < 1e-9);
    assert!(out.y[5].abs() < 1e-9);
}

/// A linear "flexible" toy: a body translating along a line (X, V) with one elastic mode
/// (q, p), coupled through the mass matrix, on a ground spring `kx`, with modal damping `c`:
/// `m V̇ + φ ṗ + kx X = F(t)`, `φ V̇ + μ ṗ + c p + k q = Q(t)`.
/// Because it is linear, the perturbation split is exact: zero order `m V̇0 + kx X0 = F`,
/// first order `m V̇1 + φ ṗ1 + kx X1 = 0`, `φ V̇1 + μ ṗ1 + c p1 + k q1 = Q − φ V̇0`, and
/// `(X0 + X1, V0 + V1, q1, p1)` solves the full problem.
#[derive(Clone, Copy)]
struct Toy {
    m: f64,
    phi: f64,
    mu: f64,
    kx: f64,
    k: f64,
    c: f64,
}

const TOY: Toy = Toy {
    m: 3.0,
    phi: 0.8,
    mu: 0.5,
    kx: 2.0,
    k: 400.0,
    c: 0.3,
};

impl Toy {
    fn mhat(&self) -> Matrix2<f64> {
        Matrix2::new(self.m, self.phi, self.phi, self.mu)
    }
}

impl FullModel<2, 2> for Toy {
    fn kinematics(&self, _y: &Vector2<f64>, x: &Vector2<f64>, ydot: &mut Vector2<f64>) {
        *ydot = *x;
    }
    fn mass_matrix(&self, _y: &Vector2<f64>, m: &mut Matrix2<f64>) {
        *m = self.mhat();
    }
    fn forcing(&self, y: &Vector2<f64>, x: &Vector2<f64>, u: &[f64], f: &mut Vector2<f64>) {
        f[0] = u[0] - self.kx * y[0];
        f[1] = u[1] - self.c * x[1] - self.k * y[1];
    }
    fn energy(&self, y: &Vector2<f64>, x: &Vector2<f64>) -> f64 {
        0.5 * x.dot(&(self.mhat() * x)) + 0.5 * self.kx * y[0] * y[0] + 0.5 * self.k * y[1] * y[1]
    }
    fn momentum(&self, _y: &Vector2<f64>, x: &Vector2<f64>) -> Momentum {
        Momentum {
            linear: [self.m * x[0] + self.phi * x[1], 0.0, 0.0],
            angular: [0.0; 3],
        }
    }
}

impl ZeroOrderModel<1, 1> for Toy {
    fn kinematics(&self, _y0: &Vector1<f64>, x0: &Vector1<f64>, ydot0: &mut Vector1<f64>) {
        *ydot0 = *x0;
    }
    fn mass_matrix(&self, m0: &mut Matrix1<f64>) {
        m0[0] = self.m;
    }
    fn forcing(&self, y0: &Vector1<f64>, _x0: &Vector1<f64>, u: &[f64], f0: &mut Vector1<f64>) {
        f0[0] = u[0] - self.kx * y0[0];
    }
}

impl FirstOrderModel<1, 1, 2, 2> for Toy {
    fn mass_matrix(&self, m: &mut Matrix2<f64>) {
        *m = self.mhat();
    }
    fn damping(&self, _at: &OperatingPoint<'_, 1, 1>, d: &mut Matrix2<f64>) {
        d[(1, 1)] = self.c;
    }
    fn stiffness(&self, _at: &OperatingPoint<'_, 1, 1>, k: &mut Matrix2<f64>) {
        k[(0, 0)] = self.kx;
        k[(1, 1)] = self.k;
    }
    fn forcing(&self, at: &OperatingPoint<'_, 1, 1>, d: &mut Vector2<f64>) {
        d[1] = at.u[1] - self.phi * at.xdot0[0];
    }
    fn kinematics(
        &self,
        _at: &OperatingPoint<'_, 1, 1>,
        _y1: &Vector2<f64>,
        x1: &Vector2<f64>,
        ydot1: &mut Vector2<f64>,
    ) {
        *ydot1 = *x1;
    }
}

impl Reconstruct<1, 1, 2, 2, 2, 2> for Toy {
    fn reconstruct(
        &self,
        y0: &Vector1<f64>,
        x0: &Vector1<f64>,
        y1: &Vector2<f64>,
        x1: &Vector2<f64>,
        y: &mut Vector2<f64>,
        x: &mut Vector2<f64>,
    ) {
        *y = Vector2::new(y0[0] + y1[0], y1[1]);
        *x = Vector2::new(x0[0] + x1[0], x1[1]);
    }
    fn split(
        &self,
        y: &Vector2<f64>,
        x: &Vector2<f64>,
        y0: &mut Vector1<f64>,
        x0: &mut Vector1<f64>,
        y1: &mut Vector2<f64>,
        x1: &mut Vector2<f64>,
    ) {
        *y0 = Vector1::new(y[0]);
        *x0 = Vector1::new(x[0]);
        *y1 = Vector2::new(0.0, y[1]);
        *x1 = Vector2::new(0.0, x[1]);
    }
    fn validity(
        &self,
        _y0: &Vector1<f64>,
        x0: &Vector1<f64>,
        _y1: &Vector2<f64>,
        x1: &Vector2<f64>,
    ) -> ValiditySample {
        ValiditySample {
            omega0: x0[0].abs(),
            omega1: x1[0].abs(),
            rotation1: 0.0,
            deflection_ratio: 0.0,
            slope: 0.0,
        }
    }
}

fn toy_loads() -> LoadSet {
    LoadSet::new(vec![
        LoadProfile::BangBang {
            amplitude: 4.0,
            start: 0.2,
            duration: 2.0,
            ramp: Some(0.3),
        },
        LoadProfile::Sine {
            amplitude: 1.5,
            frequency: 0.7,
            phase: 0.3,
            offset: 0.1,
            start: 0.0,
        },
    ])
}

type ToyFull = FullOde<Toy, LoadSet, 2, 2, 4>;
type ToyPert = PerturbationOde<Toy, Toy, LoadSet, 1, 1, 2, 2, 6>;

fn compare_toy<I: Integrator>(integ: &I) -> f64 {
    let (y, x) = (Vector2::new(0.1, 0.02), Vector2::new(-0.3, 0.5));
    let mut full = ToyFull::new(TOY, toy_loads(), Some(2)).unwrap();
    let mut pert = ToyPert::new(TOY, TOY, toy_loads(), Some(2)).unwrap();
    let (mut y0, mut x0, mut y1, mut x1) = Default::default();
    TOY.split(&y, &x, &mut y0, &mut x0, &mut y1, &mut x1);
    let (mut yr, mut xr) = (Vector2::zeros(), Vector2::zeros());
    TOY.reconstruct(&y0, &x0, &y1, &x1, &mut yr, &mut xr);
    assert_eq!((yr, xr), (y, x), "split then reconstruct is the identity");

    let times: Vec<f64> = (0..=100).map(|i| i as f64 * 0.05).collect();
    let mut full_states = vec![];
    integ
        .integrate(&mut full, 0.0, ToyFull::state(&y, &x), &times, |_, z| {
            full_states.push(*z);
            ControlFlow::Continue(())
        })
        .unwrap();
    let mut k = 0;
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    let out = integ
        .integrate(
            &mut pert,
            0.0,
            ToyPert::state(&y0, &x0, &y1, &x1),
            &times,
            |_, z| {
                let (y0, x0, y1, x1) = ToyPert::parts(z);
                let (mut y, mut x) = (Vector2::zeros(), Vector2::zeros());
                TOY.reconstruct(&y0, &x0, &y1, &x1, &mut y, &mut x);
                let zr = ToyFull::state(&y, &x);
                worst = worst.max((zr - full_states[k]).amax());
                scale = scale.max(full_states[k].amax());
                k += 1;
                ControlFlow::Continue(())
            },
        )
        .unwrap();
    eprintln!(
        "toy: max |z0 + z1 − z_full| = {worst:.2e} (state scale {scale:.2}), {:?}",
        out.stats
    );
    assert!(scale > 0.1, "the toy must actually move");
    worst
}

#[test]
fn perturbation_reproduces_a_linear_full_model() {
    // RK4 is linear and the split commutes with the right-hand side: agreement to round-off.
    assert!(compare_toy(&Rk4::new(1e-3)) < 1e-12);
    // Dormand–Prince takes different steps on the two systems: agreement to the tolerance.
    assert!(compare_toy(&Dopri5::new(1e-12, 1e-14)) < 1e-10);
}

#[test]
fn construction_errors() {
    let singular = Toy {
        mu: TOY.phi * TOY.phi / TOY.m,
        ..TOY
    };
    let e = ToyPert::new(singular, singular, toy_loads(), Some(2))
        .err()
        .unwrap();
    assert_eq!(e, DriverError::SingularMassMatrix { which: "M̂0" });
    let e = ToyFull::new(TOY, LoadSet::default(), Some(2))
        .err()
        .unwrap();
    assert_eq!(
        e,
        DriverError::LoadCount {
            expected: 2,
            got: 0
        }
    );
}

/// First-order model of [`RigidPlanar`] about its own (nonlinear) motion: the linearisation
/// `M ẋ1 = (∂f/∂x)(x0) x1` (so `D = −∂f/∂x`, `K̂ = 0`, `d = 0` for a free body) with the planar
/// kinematics (P11) `Ṙ1 = C0 (V1 + θ1 ẑ × V0)`, `θ̇1 = ω1`. Not exact: `z0 + z1` differs from
/// the full motion by `O(δ²)` for an initial perturbation of size `δ`.
struct RigidFirst(RigidPlanar);

impl FirstOrderModel<3, 3, 3, 3> for RigidFirst {
    fn mass_matrix(&self, m: &mut Matrix3<f64>) {
        *m = self.0.mass();
    }
    fn damping(&self, at: &OperatingPoint<'_, 3, 3>, d: &mut Matrix3<f64>) {
        let RigidPlanar { m, s, .. } = self.0;
        let (vx, vy, w) = (at.x0[0], at.x0[1], at.x0[2]);
        *d = -Matrix3::new(
            0.0,
            m * w,
            m * vy + 2.0 * s * w,
            -m * w,
            0.0,
            -m * vx,
            -s * w,
            0.0,
            -s * vx,
        );
    }
    fn stiffness(&self, _at: &OperatingPoint<'_, 3, 3>, _k: &mut Matrix3<f64>) {}
    fn forcing(&self, _at: &OperatingPoint<'_, 3, 3>, _d: &mut Vector3<f64>) {}
    fn kinematics(
        &self,
        at: &OperatingPoint<'_, 3, 3>,
        y1: &Vector3<f64>,
        x1: &Vector3<f64>,
        ydot1: &mut Vector3<f64>,
    ) {
        let (s, c) = at.y0[2].sin_cos();
        let (vx, vy) = (x1[0] - y1[2] * at.x0[1], x1[1] + y1[2] * at.x0[0]);
        *ydot1 = Vector3::new(c * vx - s * vy, s * vx + c * vy, x1[2]);
    }
}

#[test]
fn rigid_first_order_damping_equals_finite_difference_jacobian() {
    let x0 = Vector3::new(0.5, -0.3, 2.0);
    let y0 = Vector3::new(0.1, 0.2, 0.3);
    let xdot0 = Vector3::zeros();
    let at = OperatingPoint {
        t: 0.0,
        y0: &y0,
        x0: &x0,
        xdot0: &xdot0,
        u: &[],
    };
    let mut d = Matrix3::zeros();
    RigidFirst(BODY).damping(&at, &mut d);
    let j = crate::jacobian_fd(|x: &Vector3<f64>| BODY.rhs_f(x, &[]), &x0, 1e-6);
    approx::assert_relative_eq!(d, -j, epsilon = 1e-8);
}

#[test]
fn perturbation_error_is_second_order_on_a_nonlinear_rigid_motion() {
    type Full = FullOde<RigidPlanar, NoLoads, 3, 3, 6>;
    type Pert = PerturbationOde<RigidPlanar, RigidFirst, NoLoads, 3, 3, 3, 3, 12>;
    let (y0, x0) = (Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.5, -0.3, 2.0));
    let dir = Vector3::new(0.2, 0.5, -1.0);
    let times: Vec<f64> = (0..=50).map(|i| i as f64 * 0.1).collect();
    let dp = Dopri5::new(1e-12, 1e-14);
    let mut errs = vec![];
    let mut rigid_errs = vec![];
    for delta in [4e-3, 2e-3, 1e-3] {
        let mut full_states = vec![];
        dp.integrate(
            &mut Full::new(BODY, NoLoads, None).unwrap(),
            0.0,
            Full::state(&y0, &(x0 + dir * delta)),
            &times,
            |_, z| {
                full_states.push(*z);
                ControlFlow::Continue(())
            },
        )
        .unwrap();
        let mut pert = Pert::new(BODY, RigidFirst(BODY), NoLoads, None).unwrap();
        let z = Pert::state(&y0, &x0, &Vector3::zeros(), &(dir * delta));
        let (mut k, mut err, mut rigid_err) = (0, 0.0_f64, 0.0_f64);
        dp.integrate(&mut pert, 0.0, z, &times, |_, z| {
            let (y0, x0, y1, x1) = Pert::parts(z);
            let total = Full::state(&(y0 + y1), &(x0 + x1));
            err = err.max((total - full_states[k]).amax());
            rigid_err = rigid_err.max((Full::state(&y0, &x0) - full_states[k]).amax());
            k += 1;
            ControlFlow::Continue(())
        })
        .unwrap();
        errs.push(err);
        rigid_errs.push(rigid_err);
    }
    eprintln!(
        "max |z0 + z1 − z_full| for δ = 4e-3, 2e-3, 1e-3: {errs:?}; rigid only: {rigid_errs:?}"
    );
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (3.6..4.4).contains(&ratio),
            "halving δ should quarter the error: {ratio}"
        );
    }
    // The first-order correction must beat the rigid solution by far.
    assert!(errs[2] < 1e-2 * rigid_errs[2]);
}

/// Max |z_split − z_ref| over the toy's output times, the reference from Dormand–Prince at
/// 1e-12.
fn split_error(
    toy: Toy,
    y: Vector2<f64>,
    x: Vector2<f64>,
    h: f64,
    t_end: f64,
) -> Result<f64, crate::IntegrateError> {
    split_error_under(toy, toy_loads, y, x, h, t_end)
}

fn split_error_under(
    toy: Toy,
    loads: fn() -> LoadSet,
    y: Vector2<f64>,
    x: Vector2<f64>,
    h: f64,
    t_end: f64,
) -> Result<f64, crate::IntegrateError> {
    use crate::split::SplitTrapezoid;
    let (mut y0, mut x0, mut y1, mut x1) = Default::default();
    toy.split(&y, &x, &mut y0, &mut x0, &mut y1, &mut x1);
    let z0 = ToyPert::state(&y0, &x0, &y1, &x1);
    let times: Vec<f64> = (1..=20).map(|i| i as f64 * t_end / 20.0).collect();
    let mut reference = vec![];
    let mut p = ToyPert::new(toy, toy, loads(), Some(2)).unwrap();
    Dopri5::new(1e-12, 1e-14)
        .integrate(&mut p, 0.0, z0, &times, |_, z| {
            reference.push(*z);
            ControlFlow::Continue(())
        })
        .unwrap();
    let mut p = ToyPert::new(toy, toy, loads(), Some(2)).unwrap();
    let mut k = 0;
    let mut worst: f64 = 0.0;
    p.integrate_split::<4, _>(SplitTrapezoid { h }, 0.0, z0, &times, |_, z| {
        worst = worst.max((z - reference[k]).amax());
        k += 1;
        ControlFlow::Continue(())
    })?;
    Ok(worst)
}

/// The split scheme's errors on the toy under `loads` for each step in `hs`.
fn split_errors(loads: fn() -> LoadSet, hs: &[f64]) -> Vec<f64> {
    let (y, x) = (Vector2::new(0.1, 0.02), Vector2::new(-0.3, 0.5));
    hs.iter()
        .map(|&h| split_error_under(TOY, loads, y, x, h, 2.0).unwrap())
        .collect()
}

#[test]
fn split_trapezoid_converges_at_order_two() {
    let hs = [4e-3, 2e-3, 1e-3];
    let errs = split_errors(toy_loads, &hs);
    let slope = (errs[0] / errs[2]).ln() / (hs[0] / hs[2]).ln();
    eprintln!("split trapezoid errors {errs:?}, slope {slope:.3}");
    assert!((slope - 2.0).abs() < 0.2, "slope {slope}");
}

#[test]
fn split_trapezoid_keeps_order_two_across_a_load_step() {
    // Steps in both loads at times off every step grid: the scheme ends a step at each (and
    // does not carry the coefficients across the jump), so it converges cleanly at order 2.
    fn steps() -> LoadSet {
        LoadSet::new(vec![
            LoadProfile::Step {
                amplitude: 3.0,
                start: 0.3337,
            },
            LoadProfile::Step {
                amplitude: -1.0,
                start: 1.2221,
            },
        ])
    }
    let errs = split_errors(steps, &[1e-3, 5e-4, 2.5e-4]);
    // Each halving divides the error by 4: measured 4.00 and 4.00. With the jumps inside
    // steps the ratios were 3.31 and 5.51 (the O(h) error of each straddled jump depends on
    // where in its step the jump falls).
    let ratios = [errs[0] / errs[1], errs[1] / errs[2]];
    eprintln!("split trapezoid across load steps: errors {errs:?}, ratios {ratios:?}");
    assert!(
        ratios.iter().all(|r| (r - 4.0).abs() < 0.1),
        "error ratios {ratios:?}"
    );
}

#[test]
fn split_trapezoid_is_stable_where_rk4_is_not() {
    // Elastic frequency √(k/μ') ≈ 4000 rad/s: RK4's stability limit is h ≈ 2.8/ω ≈ 7e-4 s.
    let stiff = Toy {
        k: 4.0e6,
        c: 20.0,
        ..TOY
    };
    let h = 5e-3;
    let (y, x) = (Vector2::new(0.1, 0.0), Vector2::new(-0.3, 0.0));
    let (mut y0, mut x0, mut y1, mut x1) = Default::default();
    stiff.split(&y, &x, &mut y0, &mut x0, &mut y1, &mut x1);
    let z0 = ToyPert::state(&y0, &x0, &y1, &x1);
    let times: Vec<f64> = (1..=20).map(|i| i as f64 * 0.1).collect();
    let mut p = ToyPert::new(stiff, stiff, toy_loads(), Some(2)).unwrap();
    let explicit = Rk4::new(h).integrate(&mut p, 0.0, z0, &times, |_, _| ControlFlow::Continue(()));
    let blew_up = match explicit {
        Err(_) => true,
        Ok(out) => !(out.y.amax() < 1e3),
    };
    assert!(blew_up, "RK4 at h = {h} should be unstable on this system");
    // Started without elastic transient (q = p = 0 with smooth loads), the fast mode stays
    // quasi-static; the trapezoidal rule follows it at a step 7× beyond RK4's limit.
    let err = split_error(stiff, y, x, h, 2.0).unwrap();
    eprintln!("stiff toy: split trapezoid at h = {h}: max error {err:.2e}");
    assert!(err < 1e-3, "{err}");
}

#[test]
fn a_non_finite_state_is_reported_as_the_state() {
    let mut full = ToyFull::new(TOY, toy_loads(), Some(2)).unwrap();
    let mut pert = ToyPert::new(TOY, TOY, toy_loads(), Some(2)).unwrap();
    // A velocity feeds every rate: the driver must blame the state, not a rate or M.
    let z = ToyFull::state(&Vector2::new(0.1, 0.0), &Vector2::new(f64::NAN, 0.5));
    let r = full.rhs(0.3, &z, &mut Vector4::zeros());
    assert_eq!(r, Err(RhsError::NonFinite { what: "state" }));
    let zp = ToyPert::state(
        &Vector1::new(0.1),
        &Vector1::new(f64::INFINITY),
        &Vector2::zeros(),
        &Vector2::zeros(),
    );
    let r = pert.rhs(0.3, &zp, &mut nalgebra::Vector6::zeros());
    assert_eq!(r, Err(RhsError::NonFinite { what: "state" }));
    // A finite state gives finite rates.
    let z = ToyFull::state(&Vector2::new(0.1, 0.0), &Vector2::new(0.2, 0.5));
    assert_eq!(full.rhs(0.3, &z, &mut Vector4::zeros()), Ok(()));
}
