//! Shared helpers for the workspace tests: run a shipped body with the full or the
//! perturbation model and collect the trajectory in full-model coordinates.
#![allow(dead_code)] // each test binary uses a different subset

use nalgebra::SVector;
use quasiflex_bodies::planar_beam::{PlanarBeam, PlanarBeamInertial};
use quasiflex_bodies::planar_beam_end::{PlanarBeamEnd, PlanarBeamEndInertial};
use quasiflex_runtime::{
    Body, BodyInfo, Dopri5, FirstOrderModel, FullModel, FullOde, Integrator, LoadProfile, LoadSet,
    PerturbationOde, Reconstruct, Stats, ZeroOrderModel,
};
use std::ops::ControlFlow;

/// Both shipped bodies have 4 modes: `NQ = 7` coordinates.
pub const NQ: usize = 7;
pub type V = SVector<f64, NQ>;

/// A trajectory sampled at the output times: `(t, y, x)`.
pub type Traj = Vec<(f64, V, V)>;

/// Initial state from rigid rates and modal coordinates (`p = 0`).
pub fn state(v: [f64; 2], omega: f64, q: [f64; 4]) -> (V, V) {
    let mut y = V::zeros();
    let mut x = V::zeros();
    x[0] = v[0];
    x[1] = v[1];
    x[2] = omega;
    for k in 0..4 {
        y[3 + k] = q[k];
    }
    (y, x)
}

/// `0, dt, …, t_end`.
pub fn times(t_end: f64, dt: f64) -> Vec<f64> {
    let n = (t_end / dt).round() as usize;
    (0..=n).map(|i| i as f64 * dt).collect()
}

/// What the tests need of a shipped 4-mode body: its generated models in both coordinate
/// forms and its declared facts.
pub trait ShippedBody:
    FullModel<NQ, NQ>
    + ZeroOrderModel<3, 3>
    + FirstOrderModel<3, 3, NQ, NQ>
    + Reconstruct<3, 3, NQ, NQ, NQ, NQ>
    + Body
    + Copy
    + Default
{
    /// The same body's full model in inertial coordinates.
    type Inertial: FullModel<NQ, NQ> + Copy + Default;
    /// What the body declares.
    fn declared() -> &'static BodyInfo {
        Self::default().info()
    }
    /// Tip deflection of a full state's coordinates.
    fn tip_deflection(y: &V) -> f64 {
        Self::declared().tip_deflection(y.as_slice())
    }
}

impl ShippedBody for PlanarBeam {
    type Inertial = PlanarBeamInertial;
}

impl ShippedBody for PlanarBeamEnd {
    type Inertial = PlanarBeamEndInertial;
}

/// One load profile for the body's load `name`, the others zero.
pub fn one_load<B: ShippedBody>(name: &str, p: LoadProfile) -> LoadSet {
    LoadSet::new(
        B::declared()
            .loads
            .iter()
            .map(|n| {
                if *n == name {
                    p.clone()
                } else {
                    LoadProfile::zero()
                }
            })
            .collect(),
    )
}

/// A full model (quasi or inertial coordinates) integrated with any integrator.
pub fn run_full<M: FullModel<NQ, NQ>>(
    model: M,
    loads: LoadSet,
    y: V,
    x: V,
    t_out: &[f64],
    integ: &impl Integrator,
) -> (Traj, Stats) {
    let mut ode = FullOde::<M, LoadSet, NQ, NQ, 14>::new(model, loads, None).unwrap();
    let z0 = FullOde::<M, LoadSet, NQ, NQ, 14>::state(&y, &x);
    let mut out = Vec::new();
    let o = integ
        .integrate(&mut ode, 0.0, z0, t_out, |t, z| {
            let (y, x) = FullOde::<M, LoadSet, NQ, NQ, 14>::parts(z);
            out.push((t, y, x));
            ControlFlow::Continue(())
        })
        .unwrap();
    (out, o.stats)
}

/// The perturbation model from the split of theory §4.6, reconstructed (P12) at every output.
pub fn run_perturbation<B: ShippedBody>(
    body: B,
    loads: LoadSet,
    y: V,
    x: V,
    t_out: &[f64],
    integ: &impl Integrator,
) -> (Traj, Stats) {
    type P<B> = PerturbationOde<B, B, LoadSet, 3, 3, NQ, NQ, 20>;
    let mut ode = P::<B>::new(body, body, loads, None).unwrap();
    let (mut y0, mut x0, mut y1, mut x1) = (
        SVector::zeros(),
        SVector::zeros(),
        SVector::zeros(),
        SVector::zeros(),
    );
    body.split(&y, &x, &mut y0, &mut x0, &mut y1, &mut x1);
    let z0 = P::<B>::state(&y0, &x0, &y1, &x1);
    let mut out = Vec::new();
    let o = integ
        .integrate(&mut ode, 0.0, z0, t_out, |t, z| {
            let (y0, x0, y1, x1) = P::<B>::parts(z);
            let (mut y, mut x) = (V::zeros(), V::zeros());
            body.reconstruct(&y0, &x0, &y1, &x1, &mut y, &mut x);
            out.push((t, y, x));
            ControlFlow::Continue(())
        })
        .unwrap();
    (out, o.stats)
}

/// Tight Dormand–Prince for reference solutions.
pub fn tight(rtol: f64) -> Dopri5 {
    Dopri5::new(rtol, rtol * 1e-3)
}

/// `max_t |f(a) − f(b)|` over two trajectories on the same output times.
pub fn max_diff(a: &Traj, b: &Traj, f: impl Fn(&V, &V) -> f64) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|((ta, ya, xa), (tb, yb, xb))| {
            assert_eq!(ta, tb);
            (f(ya, xa) - f(yb, xb)).abs()
        })
        .fold(0.0, f64::max)
}

/// Least-squares slope of `log e` against `log h`.
pub fn slope(h: &[f64], e: &[f64]) -> f64 {
    let n = h.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = h.iter().zip(e).map(|(a, b)| (a.ln(), b.ln())).unzip();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}
