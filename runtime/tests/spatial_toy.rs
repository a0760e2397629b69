//! The runtime's spatial support on hand-written toy models (no spatial body is generated yet):
//! a torque-free rigid body in the spatial state layout, `y = (R, e)`, `x = (V, ω)`,
//! `M = diag(m, m, m, J)`, `f = (−m ω×V, −ω×Jω)`, `Ṙ = C V`, `ė = ½ e ⊗ (0, ω)`.
//!
//! Pinned: the conservation laws over 100 turns under Dormand–Prince; the axisymmetric body's
//! body-frame rates against the closed form; the quaternion projection after every accepted
//! step of every integrator (and only then), through every driver; and that for a planar
//! model the hook changes no bit.

use nalgebra::{SMatrix, SVector, Vector3};
use quasiflex_runtime::attitude::{quat_normalise, quat_to_matrix, rotation_angle_between};
use quasiflex_runtime::ode::RhsError;
use quasiflex_runtime::split::{SplitGeneralizedAlpha, SplitTrapezoid};
use quasiflex_runtime::{
    Dopri5, ExpRk4, FirstOrderModel, FullModel, FullOde, GeneralizedAlpha, Integrator, Momentum,
    NoLoads, OdeSystem, OperatingPoint, Outcome, PerturbationOde, RigidOde, Rk4, ZeroOrderModel,
};
use std::ops::ControlFlow;

/// The torque-free rigid body: mass `m`, principal inertia `J` about O (the mass centre).
#[derive(Clone, Copy)]
struct Rigid {
    m: f64,
    j: [f64; 3],
    /// Whether `project` renormalises (`false`: the trait's default, no projection).
    project: bool,
}

fn split(y: &[f64]) -> ([f64; 4], Vector3<f64>) {
    ([y[3], y[4], y[5], y[6]], Vector3::new(y[0], y[1], y[2]))
}

fn c_of(e: &[f64; 4]) -> SMatrix<f64, 3, 3> {
    let c = quat_to_matrix(e);
    SMatrix::<f64, 3, 3>::from_fn(|i, k| c[i][k])
}

impl Rigid {
    fn kin(&self, y: &[f64], x: &[f64], ydot: &mut [f64]) {
        let (e, _) = split(y);
        let v = Vector3::new(x[0], x[1], x[2]);
        let rdot = c_of(&e) * v;
        let (w0, w1, w2) = (x[3], x[4], x[5]);
        ydot[..3].copy_from_slice(rdot.as_slice());
        // ė = ½ e ⊗ (0, ω).
        ydot[3] = -0.5 * (e[1] * w0 + e[2] * w1 + e[3] * w2);
        ydot[4] = 0.5 * (e[0] * w0 + e[2] * w2 - e[3] * w1);
        ydot[5] = 0.5 * (e[0] * w1 + e[3] * w0 - e[1] * w2);
        ydot[6] = 0.5 * (e[0] * w2 + e[1] * w1 - e[2] * w0);
    }
    fn mass(&self) -> SMatrix<f64, 6, 6> {
        let (m, j) = (self.m, self.j);
        SMatrix::<f64, 6, 6>::from_diagonal(&SVector::<f64, 6>::from([m, m, m, j[0], j[1], j[2]]))
    }
    fn force(&self, x: &[f64]) -> SVector<f64, 6> {
        let v = Vector3::new(x[0], x[1], x[2]);
        let w = Vector3::new(x[3], x[4], x[5]);
        let jw = Vector3::new(self.j[0] * w[0], self.j[1] * w[1], self.j[2] * w[2]);
        let fv = -(w.cross(&v)) * self.m;
        let fw = -w.cross(&jw);
        SVector::<f64, 6>::from([fv[0], fv[1], fv[2], fw[0], fw[1], fw[2]])
    }
    fn energy_of(&self, x: &[f64]) -> f64 {
        let j = self.j;
        0.5 * self.m * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
            + 0.5 * (j[0] * x[3] * x[3] + j[1] * x[4] * x[4] + j[2] * x[5] * x[5])
    }
    fn momentum_of(&self, y: &[f64], x: &[f64]) -> Momentum {
        let (e, r) = split(y);
        let c = c_of(&e);
        let p = c * Vector3::new(x[0], x[1], x[2]) * self.m;
        let jw = Vector3::new(self.j[0] * x[3], self.j[1] * x[4], self.j[2] * x[5]);
        let h = r.cross(&p) + c * jw;
        Momentum {
            linear: [p[0], p[1], p[2]],
            angular: [h[0], h[1], h[2]],
        }
    }
    fn proj(&self, y: &mut [f64]) -> f64 {
        if self.project {
            quat_normalise(&mut y[3..7])
        } else {
            0.0
        }
    }
}

impl FullModel<7, 6> for Rigid {
    fn kinematics(&self, y: &SVector<f64, 7>, x: &SVector<f64, 6>, ydot: &mut SVector<f64, 7>) {
        self.kin(y.as_slice(), x.as_slice(), ydot.as_mut_slice());
    }
    fn mass_matrix(&self, _y: &SVector<f64, 7>, m: &mut SMatrix<f64, 6, 6>) {
        *m = self.mass();
    }
    fn forcing(
        &self,
        _y: &SVector<f64, 7>,
        x: &SVector<f64, 6>,
        _u: &[f64],
        f: &mut SVector<f64, 6>,
    ) {
        *f = self.force(x.as_slice());
    }
    fn energy(&self, _y: &SVector<f64, 7>, x: &SVector<f64, 6>) -> f64 {
        self.energy_of(x.as_slice())
    }
    fn momentum(&self, y: &SVector<f64, 7>, x: &SVector<f64, 6>) -> Momentum {
        self.momentum_of(y.as_slice(), x.as_slice())
    }
    fn project(&self, y: &mut SVector<f64, 7>) -> f64 {
        self.proj(y.as_mut_slice())
    }
}

impl ZeroOrderModel<7, 6> for Rigid {
    fn kinematics(&self, y0: &SVector<f64, 7>, x0: &SVector<f64, 6>, ydot0: &mut SVector<f64, 7>) {
        self.kin(y0.as_slice(), x0.as_slice(), ydot0.as_mut_slice());
    }
    fn mass_matrix(&self, m0: &mut SMatrix<f64, 6, 6>) {
        *m0 = self.mass();
    }
    fn forcing(
        &self,
        _y0: &SVector<f64, 7>,
        x0: &SVector<f64, 6>,
        _u: &[f64],
        f0: &mut SVector<f64, 6>,
    ) {
        *f0 = self.force(x0.as_slice());
    }
    fn project(&self, y0: &mut SVector<f64, 7>) -> f64 {
        self.proj(y0.as_mut_slice())
    }
}

/// A first order that only carries `ẏ1 = x1`, `ẋ1 = −y1` (so that the perturbation drivers run
/// on the rigid toy; it does not model anything).
impl FirstOrderModel<7, 6, 6, 6> for Rigid {
    fn mass_matrix(&self, m: &mut SMatrix<f64, 6, 6>) {
        *m = SMatrix::identity();
    }
    fn damping(&self, _at: &OperatingPoint<'_, 7, 6>, _d: &mut SMatrix<f64, 6, 6>) {}
    fn stiffness(&self, _at: &OperatingPoint<'_, 7, 6>, k: &mut SMatrix<f64, 6, 6>) {
        *k = SMatrix::identity();
    }
    fn forcing(&self, _at: &OperatingPoint<'_, 7, 6>, _d: &mut SVector<f64, 6>) {}
    fn kinematics(
        &self,
        _at: &OperatingPoint<'_, 7, 6>,
        _y1: &SVector<f64, 6>,
        x1: &SVector<f64, 6>,
        ydot1: &mut SVector<f64, 6>,
    ) {
        *ydot1 = *x1;
    }
}

const ASYMMETRIC: Rigid = Rigid {
    m: 10.0,
    j: [300.0, 250.0, 350.0],
    project: true,
};

/// `z = (R, e, V, ω)` with `R = (1, 2, 3)`, a generic attitude, `V` body components.
fn start(omega: [f64; 3]) -> SVector<f64, 13> {
    let mut e = [0.9, 0.1, -0.3, 0.2];
    quat_normalise(&mut e);
    let mut z = SVector::<f64, 13>::zeros();
    z.as_mut_slice()[..7].copy_from_slice(&[1.0, 2.0, 3.0, e[0], e[1], e[2], e[3]]);
    z.as_mut_slice()[7..].copy_from_slice(&[0.1, 0.0, 0.05, omega[0], omega[1], omega[2]]);
    z
}

const OMEGA0: [f64; 3] = [0.01, 0.3, 0.02];

fn norm_error(z: &[f64]) -> f64 {
    (z[3..7].iter().map(|v| v * v).sum::<f64>().sqrt() - 1.0).abs()
}

fn rel3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d = Vector3::from(*a) - Vector3::from(*b);
    d.norm() / Vector3::from(*b).norm()
}

/// Counts the projections a wrapped system is asked for.
struct Counted<S> {
    sys: S,
    projections: usize,
}

impl<const N: usize, S: OdeSystem<N>> OdeSystem<N> for Counted<S> {
    fn rhs(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        dz: &mut SVector<f64, N>,
    ) -> Result<(), RhsError> {
        self.sys.rhs(t, z, dz)
    }
    fn factorizations(&self) -> usize {
        self.sys.factorizations()
    }
    fn jacobian(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        jac: &mut SMatrix<f64, N, N>,
    ) -> Result<bool, RhsError> {
        self.sys.jacobian(t, z, jac)
    }
    fn breakpoints(&self) -> Vec<f64> {
        self.sys.breakpoints()
    }
    fn project(&mut self, z: &mut SVector<f64, N>) -> f64 {
        self.projections += 1;
        self.sys.project(z)
    }
}

/// The wrapped system without the hook: `project` is the trait's default.
struct NoHook<S>(S);

impl<const N: usize, S: OdeSystem<N>> OdeSystem<N> for NoHook<S> {
    fn rhs(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        dz: &mut SVector<f64, N>,
    ) -> Result<(), RhsError> {
        self.0.rhs(t, z, dz)
    }
    fn factorizations(&self) -> usize {
        self.0.factorizations()
    }
    fn jacobian(
        &mut self,
        t: f64,
        z: &SVector<f64, N>,
        jac: &mut SMatrix<f64, N, N>,
    ) -> Result<bool, RhsError> {
        self.0.jacobian(t, z, jac)
    }
    fn breakpoints(&self) -> Vec<f64> {
        self.0.breakpoints()
    }
}

type Full = FullOde<Rigid, NoLoads, 7, 6, 13>;

fn full(model: Rigid) -> Full {
    Full::new(model, NoLoads, Some(0)).unwrap()
}

#[test]
fn torque_free_body_keeps_its_invariants_over_a_hundred_turns() {
    let model = ASYMMETRIC;
    let z0 = start(OMEGA0);
    let w0 = Vector3::from(OMEGA0).norm();
    let t_end = 100.0 * 2.0 * std::f64::consts::PI / w0;
    let t_out: Vec<f64> = (0..=1000).map(|k| t_end * k as f64 / 1000.0).collect();
    let (e0, m0) = (
        model.energy_of(&z0.as_slice()[7..]),
        model.momentum_of(&z0.as_slice()[..7], &z0.as_slice()[7..]),
    );
    let (mut de, mut dp, mut dh, mut dn) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut ode = full(model);
    let out = Dopri5::new(1e-12, 1e-14)
        .integrate(&mut ode, 0.0, z0, &t_out, |_, z| {
            let (y, x) = z.as_slice().split_at(7);
            let m = model.momentum_of(y, x);
            de = de.max((model.energy_of(x) / e0 - 1.0).abs());
            dp = dp.max(rel3(&m.linear, &m0.linear));
            dh = dh.max(rel3(&m.angular, &m0.angular));
            dn = dn.max(norm_error(z.as_slice()));
            ControlFlow::Continue(())
        })
        .unwrap();
    let end = norm_error(out.y.as_slice());
    eprintln!(
        "100 turns ({t_end:.0} s, {} steps, {} rejected): energy {de:.1e}, momentum {dp:.1e}, \
         angular momentum {dh:.1e} (relative); | |e| − 1 | at the outputs {dn:.1e}, at the end \
         {end:.1e}, before each projection at most {:.1e}",
        out.stats.steps, out.stats.rejected, out.stats.max_norm_error
    );
    assert!(de < 1e-10 && dh < 1e-10, "{de:e} {dh:e}");
    // The linear momentum `C m V` also sees the phase error of the spin (a rotation about
    // `H` leaves `H` and `E` alone, not the direction of `P`): 100 turns at rtol 1e-12.
    assert!(dp < 1e-9, "{dp:e}");
    assert!(dn < 1e-10 && end < 4.0 * f64::EPSILON, "{dn:e} {end:e}");
    // The drift the projection removes is reported, and it is the integrator's (≈ tolerance),
    // not zero.
    assert!(
        out.stats.max_norm_error > 0.0 && out.stats.max_norm_error < 1e-11,
        "{:e}",
        out.stats.max_norm_error
    );

    // Without the projection the same run leaves the unit sphere by more than it drifts with.
    let mut free = full(Rigid {
        project: false,
        ..model
    });
    let off = Dopri5::new(1e-12, 1e-14)
        .integrate(&mut free, 0.0, z0, &[t_end], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
    eprintln!(
        "without projection: | |e| − 1 | = {:.1e} at the end",
        norm_error(off.y.as_slice())
    );
    assert_eq!(off.stats.max_norm_error, 0.0);
    assert!(norm_error(off.y.as_slice()) > 10.0 * end.max(f64::EPSILON));
}

#[test]
fn axisymmetric_body_rates_follow_the_closed_form() {
    // I_t = 300 about x and y, I_a = 450 about z: the transverse rate turns at
    // λ = (I_a − I_t)/I_t · ω_z about the body z axis, ω_z stays.
    let (it, ia) = (300.0, 450.0);
    let model = Rigid {
        m: 10.0,
        j: [it, it, ia],
        project: true,
    };
    let w = [0.05, -0.02, 0.3];
    let lambda = (ia - it) / it * w[2];
    let t_end = 100.0 * 2.0 * std::f64::consts::PI / lambda;
    let t_out: Vec<f64> = (0..=2000).map(|k| t_end * k as f64 / 2000.0).collect();
    let mut worst = 0.0f64;
    let mut ode = full(model);
    // Its axis keeps a fixed angle to the fixed angular momentum (the nutation angle).
    let (h0, mut cone) = (
        model.momentum_of(&start(w).as_slice()[..7], &start(w).as_slice()[7..]),
        0.0f64,
    );
    let nutation = |z: &[f64]| {
        let (e, r) = split(&z[..7]);
        let p = model.momentum_of(&z[..7], &z[7..]).linear;
        let h = Vector3::from(h0.angular) - r.cross(&Vector3::from(p));
        let axis = c_of(&e) * Vector3::z();
        (axis.dot(&h) / h.norm()).acos()
    };
    let nut0 = nutation(start(w).as_slice());
    Dopri5::new(1e-12, 1e-14)
        .integrate(&mut ode, 0.0, start(w), &t_out, |t, z| {
            let (c, s) = ((lambda * t).cos(), (lambda * t).sin());
            let exact = [w[0] * c - w[1] * s, w[0] * s + w[1] * c, w[2]];
            let got = &z.as_slice()[10..13];
            let err = (0..3)
                .map(|k| (got[k] - exact[k]).abs())
                .fold(0.0, f64::max);
            worst = worst.max(err);
            cone = cone.max((nutation(z.as_slice()) - nut0).abs());
            ControlFlow::Continue(())
        })
        .unwrap();
    eprintln!(
        "axisymmetric, 100 periods of the transverse rate ({t_end:.0} s): max |ω − ω_exact| = {worst:.1e} rad/s, nutation angle kept to {cone:.1e} rad"
    );
    assert!(worst < 1e-9, "{worst:e}");
    assert!(cone < 1e-9, "{cone:e}");
}

/// Runs `integrator` on a counted driver and checks the projection count and the norm.
fn projected_once_per_step<S: OdeSystem<13>>(
    name: &str,
    sys: S,
    integrator: &impl Integrator,
) -> Outcome<13> {
    let mut counted = Counted {
        sys,
        projections: 0,
    };
    let out = integrator
        .integrate(&mut counted, 0.0, start(OMEGA0), &[40.0], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
    eprintln!(
        "{name}: {} steps ({} rejected), {} projections, max | |e| − 1 | {:.1e}, at the end {:.1e}",
        out.stats.steps,
        out.stats.rejected,
        counted.projections,
        out.stats.max_norm_error,
        norm_error(out.y.as_slice())
    );
    assert_eq!(counted.projections, out.stats.steps, "{name}");
    assert!(out.stats.max_norm_error > 0.0, "{name}");
    assert!(norm_error(out.y.as_slice()) < 4.0 * f64::EPSILON, "{name}");
    out
}

#[test]
fn every_integrator_projects_after_each_accepted_step_and_only_then() {
    // A first step far too long: Dormand–Prince rejects it and projects only accepted steps.
    let dp = Dopri5 {
        h_init: Some(30.0),
        ..Dopri5::new(1e-6, 1e-9)
    };
    let out = projected_once_per_step("dopri5", full(ASYMMETRIC), &dp);
    assert!(out.stats.rejected > 0);
    projected_once_per_step("rk4", full(ASYMMETRIC), &Rk4::new(0.5));
    projected_once_per_step("exp_rk4", full(ASYMMETRIC), &ExpRk4::new(0.5));
    projected_once_per_step(
        "trapezoidal",
        full(ASYMMETRIC),
        &GeneralizedAlpha::trapezoidal(0.5),
    );
    projected_once_per_step(
        "generalized_alpha",
        full(ASYMMETRIC),
        &GeneralizedAlpha::new(0.5, 0.6),
    );
}

/// Counts the projections through the model (for the drivers that hold one).
struct CountingModel<'a> {
    inner: Rigid,
    count: &'a std::cell::Cell<usize>,
}

impl ZeroOrderModel<7, 6> for CountingModel<'_> {
    fn kinematics(&self, y0: &SVector<f64, 7>, x0: &SVector<f64, 6>, ydot0: &mut SVector<f64, 7>) {
        ZeroOrderModel::kinematics(&self.inner, y0, x0, ydot0);
    }
    fn mass_matrix(&self, m0: &mut SMatrix<f64, 6, 6>) {
        ZeroOrderModel::mass_matrix(&self.inner, m0);
    }
    fn forcing(
        &self,
        y0: &SVector<f64, 7>,
        x0: &SVector<f64, 6>,
        u: &[f64],
        f0: &mut SVector<f64, 6>,
    ) {
        ZeroOrderModel::forcing(&self.inner, y0, x0, u, f0);
    }
    fn project(&self, y0: &mut SVector<f64, 7>) -> f64 {
        self.count.set(self.count.get() + 1);
        ZeroOrderModel::project(&self.inner, y0)
    }
}

#[test]
fn the_drivers_forward_the_projection_to_the_quaternion() {
    // The rigid driver: the zero-order model's projection of `y0`.
    let count = std::cell::Cell::new(0);
    let zero = CountingModel {
        inner: ASYMMETRIC,
        count: &count,
    };
    let mut rigid = RigidOde::<_, NoLoads, 7, 6, 13>::new(zero, NoLoads, Some(0)).unwrap();
    let out = Rk4::new(0.5)
        .integrate(&mut rigid, 0.0, start(OMEGA0), &[40.0], |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(count.get(), out.stats.steps);
    assert!(norm_error(out.y.as_slice()) < 4.0 * f64::EPSILON && out.stats.max_norm_error > 0.0);

    // The perturbation driver: `y0` (the first 7 of 25) is projected, the first order is not
    // touched, under a scene integrator and under both split schemes.
    type P<'a> = PerturbationOde<CountingModel<'a>, Rigid, NoLoads, 7, 6, 6, 6, 25>;
    let mut z0 = SVector::<f64, 25>::zeros();
    z0.as_mut_slice()[..13].copy_from_slice(start(OMEGA0).as_slice());
    z0[13] = 1e-3;
    type RunFn<'f> = dyn Fn(&mut P<'_>) -> Outcome<25> + 'f;
    let runs: [(&str, &RunFn<'_>); 3] = [
        ("rk4", &|p| {
            Rk4::new(0.5)
                .integrate(p, 0.0, z0, &[40.0], |_, _| ControlFlow::Continue(()))
                .unwrap()
        }),
        ("split trapezoid", &|p| {
            p.integrate_split::<12, _>(SplitTrapezoid { h: 0.5 }, 0.0, z0, &[40.0], |_, _| {
                ControlFlow::Continue(())
            })
            .unwrap()
        }),
        ("split generalized-α", &|p| {
            p.integrate_split_alpha::<12, _>(
                SplitGeneralizedAlpha {
                    h: 0.5,
                    rho_inf: 0.5,
                },
                0.0,
                z0,
                &[40.0],
                |_, _| ControlFlow::Continue(()),
            )
            .unwrap()
        }),
    ];
    for (name, run) in runs {
        let unprojected = {
            let zero = CountingModel {
                inner: Rigid {
                    project: false,
                    ..ASYMMETRIC
                },
                count: &count,
            };
            run(&mut P::new(zero, ASYMMETRIC, NoLoads, Some(0)).unwrap())
        };
        count.set(0);
        let zero = CountingModel {
            inner: ASYMMETRIC,
            count: &count,
        };
        let mut p = P::new(zero, ASYMMETRIC, NoLoads, Some(0)).unwrap();
        let out = run(&mut p);
        eprintln!(
            "perturbation, {name}: {} steps, {} projections, max | |e0| − 1 | {:.1e}",
            out.stats.steps,
            count.get(),
            out.stats.max_norm_error
        );
        assert_eq!(count.get(), out.stats.steps, "{name}");
        assert!(norm_error(out.y.as_slice()) < 4.0 * f64::EPSILON, "{name}");
        assert!(out.stats.max_norm_error > 0.0, "{name}");
        // The toy's first order does not depend on the zero order: projecting `y0` leaves it
        // bit for bit as it is without the projection (and it moved: y1 = 1e-3 cos t).
        let tail = |o: &Outcome<25>| {
            o.y.as_slice()[13..]
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(tail(&out), tail(&unprojected), "{name}");
        // RK4 is close to 1e-3 cos 40; the trapezoid turns by 2 atan(h/2) a step, exactly.
        let expect = match name {
            "split trapezoid" => Some((1e-3 * (80.0 * 2.0 * 0.25f64.atan()).cos(), 1e-15)),
            "rk4" => Some((1e-3 * 40f64.cos(), 1e-4)),
            _ => None,
        };
        if let Some((value, tol)) = expect {
            assert!((out.y[13] - value).abs() < tol, "{name}: {}", out.y[13]);
        }
        assert_eq!(unprojected.stats.max_norm_error, 0.0);
        assert!(norm_error(unprojected.y.as_slice()) > 0.0);
    }
}

#[test]
fn the_prescribed_drivers_forward_the_projection() {
    use quasiflex_runtime::prescribed::{
        PrescribedFullOde, PrescribedPerturbationOde, Prescription,
    };
    // No law active: the prescribed drivers are the free ones, with their own projection hook.
    let law = Prescription::default();
    for project in [true, false] {
        let model = Rigid {
            project,
            ..ASYMMETRIC
        };
        let mut full = PrescribedFullOde::<_, _, 7, 6, 13>::new(model, NoLoads, law, [0.0; 3]);
        let a = Rk4::new(0.5)
            .integrate(&mut full, 0.0, start(OMEGA0), &[40.0], |_, _| {
                ControlFlow::Continue(())
            })
            .unwrap();
        let mut z0 = SVector::<f64, 25>::zeros();
        z0.as_mut_slice()[..13].copy_from_slice(start(OMEGA0).as_slice());
        let mut pert =
            PrescribedPerturbationOde::<_, _, 7, 6, 6, 6, 25>::new(model, NoLoads, law, [0.0; 3])
                .unwrap();
        let b = Rk4::new(0.5)
            .integrate(
                &mut pert,
                0.0,
                z0,
                &[40.0],
                |_, _| ControlFlow::Continue(()),
            )
            .unwrap();
        for (name, e, max) in [
            (
                "prescribed full",
                norm_error(a.y.as_slice()),
                a.stats.max_norm_error,
            ),
            (
                "prescribed perturbation",
                norm_error(b.y.as_slice()),
                b.stats.max_norm_error,
            ),
        ] {
            if project {
                assert!(
                    e < 4.0 * f64::EPSILON && max > 1e-10,
                    "{name}: {e:e} {max:e}"
                );
            } else {
                // RK4 at this step leaves the sphere by about what the projection removed.
                assert!(e > 1e-10 && max == 0.0, "{name}: {e:e} {max:e}");
            }
        }
    }
}

#[test]
fn the_projection_removes_a_drift_the_integrator_would_keep() {
    // RK4 at a coarse step: its attitude drifts off the unit sphere secularly without the
    // projection; with it the norm stays at round-off and the attitude stays as accurate.
    let t_end = 600.0;
    let reference = Dopri5::new(1e-12, 1e-14)
        .integrate(
            &mut full(ASYMMETRIC),
            0.0,
            start(OMEGA0),
            &[t_end],
            |_, _| ControlFlow::Continue(()),
        )
        .unwrap();
    let run = |project| {
        Rk4::new(1.0)
            .integrate(
                &mut full(Rigid {
                    project,
                    ..ASYMMETRIC
                }),
                0.0,
                start(OMEGA0),
                &[t_end],
                |_, _| ControlFlow::Continue(()),
            )
            .unwrap()
    };
    let (with, without) = (run(true), run(false));
    let angle = |o: &Outcome<13>| {
        let (a, _) = split(o.y.as_slice());
        let (b, _) = split(reference.y.as_slice());
        let mut a = a;
        quat_normalise(&mut a);
        rotation_angle_between(&a, &b)
    };
    eprintln!(
        "RK4 h = 1 s over {t_end} s: | |e| − 1 | = {:.1e} projected (largest before a projection \
         {:.1e}), {:.1e} not; attitude error {:.1e} / {:.1e} rad",
        norm_error(with.y.as_slice()),
        with.stats.max_norm_error,
        norm_error(without.y.as_slice()),
        angle(&with),
        angle(&without)
    );
    assert!(norm_error(with.y.as_slice()) < 4.0 * f64::EPSILON);
    assert!(norm_error(without.y.as_slice()) > 100.0 * with.stats.max_norm_error);
    assert!(angle(&with) < 2.0 * angle(&without));
}

/// A planar toy with one elastic coordinate: `y = (Rx, Ry, θ, q)`, `x = (Vx, Vy, ω, p)`,
/// `M = diag(m, m, J, 1)` plus a coupling, `f` gyroscopic, centrifugal and elastic.
#[derive(Clone, Copy)]
struct Planar;

impl FullModel<4, 4> for Planar {
    fn kinematics(&self, y: &SVector<f64, 4>, x: &SVector<f64, 4>, ydot: &mut SVector<f64, 4>) {
        let (c, s) = (y[2].cos(), y[2].sin());
        ydot[0] = c * x[0] - s * x[1];
        ydot[1] = s * x[0] + c * x[1];
        ydot[2] = x[2];
        ydot[3] = x[3];
    }
    fn mass_matrix(&self, y: &SVector<f64, 4>, m: &mut SMatrix<f64, 4, 4>) {
        *m = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::<f64, 4>::from([
            5.0,
            5.0,
            3.0 + y[3] * y[3],
            1.0,
        ]));
        m[(1, 3)] = 0.4;
        m[(3, 1)] = 0.4;
    }
    fn forcing(
        &self,
        y: &SVector<f64, 4>,
        x: &SVector<f64, 4>,
        _u: &[f64],
        f: &mut SVector<f64, 4>,
    ) {
        f[0] = 5.0 * x[2] * x[1];
        f[1] = -5.0 * x[2] * x[0];
        f[2] = -2.0 * y[3] * x[3] * x[2];
        f[3] = -400.0 * y[3] + x[2] * x[2] * y[3] - 0.3 * x[3];
    }
    fn energy(&self, _y: &SVector<f64, 4>, _x: &SVector<f64, 4>) -> f64 {
        0.0
    }
    fn momentum(&self, _y: &SVector<f64, 4>, _x: &SVector<f64, 4>) -> Momentum {
        Momentum::default()
    }
}

fn same_bits<const N: usize>(a: &Outcome<N>, b: &Outcome<N>) -> bool {
    a.y.iter()
        .zip(b.y.iter())
        .all(|(u, v)| u.to_bits() == v.to_bits())
        && a.stats == b.stats
}

#[test]
fn a_planar_model_runs_bit_identically_with_and_without_the_hook() {
    let mut z0 = SVector::<f64, 8>::zeros();
    z0.as_mut_slice()
        .copy_from_slice(&[0.1, -0.2, 0.3, 0.01, 0.5, 0.1, 2.0, 0.0]);
    let t_out: Vec<f64> = (0..=20).map(|k| 0.25 * k as f64).collect();
    type P = FullOde<Planar, NoLoads, 4, 4, 8>;
    fn both(name: &str, integrator: &impl Integrator, z0: SVector<f64, 8>, t_out: &[f64]) {
        let mut hooked = P::new(Planar, NoLoads, Some(0)).unwrap();
        let mut bare = NoHook(P::new(Planar, NoLoads, Some(0)).unwrap());
        let (mut seen_a, mut seen_b) = (Vec::new(), Vec::new());
        let a = integrator
            .integrate(&mut hooked, 0.0, z0, t_out, |_, z| {
                seen_a.push(*z);
                ControlFlow::Continue(())
            })
            .unwrap();
        let b = integrator
            .integrate(&mut bare, 0.0, z0, t_out, |_, z| {
                seen_b.push(*z);
                ControlFlow::Continue(())
            })
            .unwrap();
        assert!(same_bits(&a, &b), "{name}: {:?} vs {:?}", a.stats, b.stats);
        let bits = |v: &Vec<SVector<f64, 8>>| -> Vec<u64> {
            v.iter()
                .flat_map(|z| z.iter().map(|x| x.to_bits()))
                .collect()
        };
        assert_eq!(bits(&seen_a), bits(&seen_b), "{name}: outputs");
        assert_eq!(a.stats.max_norm_error, 0.0);
        // The run is not trivial: the state moved.
        assert!((a.y - z0).norm() > 0.1, "{name}");
    }
    both("dopri5", &Dopri5::new(1e-9, 1e-12), z0, &t_out);
    both("rk4", &Rk4::new(1e-3), z0, &t_out);
    both("exp_rk4", &ExpRk4::new(1e-2), z0, &t_out);
    both(
        "trapezoidal",
        &GeneralizedAlpha::trapezoidal(1e-2),
        z0,
        &t_out,
    );
    both(
        "generalized_alpha",
        &GeneralizedAlpha::new(1e-2, 0.5),
        z0,
        &t_out,
    );
}

#[test]
fn a_spatial_run_reports_its_norm_error_and_a_planar_one_does_not() {
    use quasiflex_runtime::simulate::{self, Observation, Run, Scheme};
    use quasiflex_runtime::{BodyInfo, IntegratorSpec, LoadSet, ModelKind, MotionKind};
    let info = |motion| BodyInfo {
        name: "toy",
        base: "toy",
        declared: "Toy",
        source: "toy.body",
        motion,
        n_modes: 0,
        rigid_coordinates: 7,
        rigid_velocities: 6,
        coordinates: &["Rx", "Ry", "Rz", "e0", "e1", "e2", "e3"],
        velocities: &["Vx", "Vy", "Vz", "wx", "wy", "wz"],
        loads: &[],
        length: 1.0,
        stations: &[],
        mode_shapes: &[],
        tip_modes: &[],
        mode_slopes: &[],
        first_frequency: 1e3,
        stiffening: false,
    };
    let z0 = start(OMEGA0);
    let (y, x) = z0.as_slice().split_at(7);
    let t_out: Vec<f64> = (0..=10).map(|k| k as f64).collect();
    let spatial = info(MotionKind::Spatial);
    let mut last = Vec::new();
    let mut observer = |o: &Observation<'_>| {
        last = o.y.to_vec();
        ControlFlow::Continue(())
    };
    let run = Run {
        model: ModelKind::Full,
        scheme: Scheme::Spec(IntegratorSpec::Rk4 { step: 0.5 }),
        loads: LoadSet::new(Vec::new()),
        y,
        x,
        t_out: &t_out,
        prescribed: Default::default(),
        validity: Default::default(),
    };
    let out =
        simulate::full::<Rigid, 7, 6, 13>(ASYMMETRIC, &spatial, 0, run.clone(), &mut observer)
            .unwrap();
    let e = out.max_norm_error(&spatial).unwrap();
    let summary = out.summary(&spatial);
    eprintln!("{summary}");
    assert!(e > 0.0 && e == out.stats.max_norm_error);
    assert!(
        summary.contains(&format!("max | |e| − 1 | = {e:.1e}")),
        "{summary}"
    );
    assert!(norm_error(&last) < 4.0 * f64::EPSILON);
    let planar = info(MotionKind::Planar);
    assert_eq!(out.max_norm_error(&planar), None);
    assert!(!out.summary(&planar).contains("|e|"));
}
