//! One right-hand side of the perturbation model (zero order + first order, theory §4.10)
//! against one of the full model, for the shipped free-free beam at 4 and 16 modes, through
//! the runtime's drivers (what one integrator stage costs). A loaded, spinning, deflected
//! state so that no term is trivially zero. `full_dense` is the same full model through the
//! driver's generic path, `M(y)` assembled and factorised every call: what the full model costs
//! where its mass matrix cannot be eliminated at build time. `spacecraft/*` is the same pair for
//! the spatial spacecraft (18 modes), where that is the full model's only path.

use divan::{Bencher, black_box};
use nalgebra::SMatrix;
use nalgebra::SVector;
use quasiflex_bodies::planar_beam::PlanarBeam;
use quasiflex_bodies::planar_beam_n16::PlanarBeamN16;
use quasiflex_runtime::loads::{LoadProfile, LoadSet};
use quasiflex_runtime::{FullModel, FullOde, Momentum, OdeSystem, PerturbationOde};

/// A full model without its build-time block elimination: every `FullModel` method but
/// `accelerations` forwards, so the driver assembles and factorises `M(y)` itself.
#[derive(Clone, Copy, Default)]
struct Dense<M>(M);

impl<M: FullModel<NQ, NQ>, const NQ: usize> FullModel<NQ, NQ> for Dense<M> {
    fn kinematics(&self, y: &SVector<f64, NQ>, x: &SVector<f64, NQ>, yd: &mut SVector<f64, NQ>) {
        self.0.kinematics(y, x, yd);
    }
    fn mass_matrix(&self, y: &SVector<f64, NQ>, m: &mut SMatrix<f64, NQ, NQ>) {
        self.0.mass_matrix(y, m);
    }
    fn forcing(
        &self,
        y: &SVector<f64, NQ>,
        x: &SVector<f64, NQ>,
        u: &[f64],
        f: &mut SVector<f64, NQ>,
    ) {
        self.0.forcing(y, x, u, f);
    }
    fn energy(&self, y: &SVector<f64, NQ>, x: &SVector<f64, NQ>) -> f64 {
        self.0.energy(y, x)
    }
    fn momentum(&self, y: &SVector<f64, NQ>, x: &SVector<f64, NQ>) -> Momentum {
        self.0.momentum(y, x)
    }
}

fn main() {
    divan::main();
}

fn loads() -> LoadSet {
    LoadSet::new(vec![
        LoadProfile::Constant { value: 0.7 },
        LoadProfile::Constant { value: 0.3 },
    ])
}

fn state<const N: usize>() -> SVector<f64, N> {
    SVector::from_fn(|i, _| {
        0.01 * ((i * 7919 % 97) as f64 / 97.0 - 0.5) + if i % 5 == 2 { 0.8 } else { 0.0 }
    })
}

/// Times one right-hand side of `ode` at the bench state.
fn bench_rhs<const N: usize, S: OdeSystem<N>>(b: Bencher, mut ode: S) {
    let z = state::<N>();
    let mut dz = SVector::<f64, N>::zeros();
    b.bench_local(|| {
        ode.rhs(0.5, black_box(&z), &mut dz).unwrap();
        dz
    });
}

macro_rules! pair {
    ($name:ident, $model:ty, $nq:literal) => {
        mod $name {
            use super::*;

            #[divan::bench]
            fn full(b: Bencher) {
                let ode = FullOde::<$model, LoadSet, $nq, $nq, { 2 * $nq }>::new(
                    <$model>::default(),
                    loads(),
                    Some(2),
                )
                .unwrap();
                bench_rhs(b, ode);
            }

            #[divan::bench]
            fn full_dense(b: Bencher) {
                let ode = FullOde::<Dense<$model>, LoadSet, $nq, $nq, { 2 * $nq }>::new(
                    Dense(<$model>::default()),
                    loads(),
                    Some(2),
                )
                .unwrap();
                bench_rhs(b, ode);
            }

            #[divan::bench]
            fn perturbation(b: Bencher) {
                type Pert =
                    PerturbationOde<$model, $model, LoadSet, 3, 3, $nq, $nq, { 6 + 2 * $nq }>;
                let ode =
                    Pert::new(Default::default(), Default::default(), loads(), Some(2)).unwrap();
                bench_rhs(b, ode);
            }
        }
    };
}

pair!(n04, PlanarBeam, 7);
pair!(n16, PlanarBeamN16, 19);

/// The spacecraft (18 elastic coordinates): its full mass matrix varies with the
/// deformation, so the full model assembles and factorises `M(y)` (24×24) every call, while the
/// perturbation model's `M0` and `M̂0` are factored at build time.
mod spacecraft {
    use super::*;
    use quasiflex_bodies::spacecraft::Spacecraft;

    #[divan::bench]
    fn full(b: Bencher) {
        let ode =
            FullOde::<Spacecraft, LoadSet, 25, 24, 49>::new(Spacecraft, loads(), Some(2)).unwrap();
        bench_rhs(b, ode);
    }

    #[divan::bench]
    fn perturbation(b: Bencher) {
        type Pert = PerturbationOde<Spacecraft, Spacecraft, LoadSet, 7, 6, 24, 24, 61>;
        let ode = Pert::new(Spacecraft, Spacecraft, loads(), Some(2)).unwrap();
        bench_rhs(b, ode);
    }
}

/// Exponential RK4 (the chart's cheapest scheme on the slew) on the 16-mode beam under a
/// constant torque: at t_end = 0.01 s the Jacobian and block exponentials plus one step, at
/// t_end = 6 s the slew's 600 steps at h = 1e-2 s, so a step costs about `(t6 − t0.01) / 599`.
mod exp_rk4 {
    use super::*;
    use quasiflex_runtime::{ExpRk4, Integrator};
    use std::ops::ControlFlow;

    type Pert = PerturbationOde<PlanarBeamN16, PlanarBeamN16, LoadSet, 3, 3, 19, 19, 44>;
    type Full = FullOde<PlanarBeamN16, LoadSet, 19, 19, 38>;

    fn run<const N: usize, S: OdeSystem<N>>(sys: &mut S, t_end: f64) -> SVector<f64, N> {
        ExpRk4::new(1e-2)
            .integrate(sys, 0.0, SVector::zeros(), &[t_end], |_, _| {
                ControlFlow::Continue(())
            })
            .expect("a constant torque on the free beam integrates")
            .y
    }

    fn pert() -> Pert {
        Pert::new(Default::default(), Default::default(), loads(), Some(2)).unwrap()
    }

    fn full() -> Full {
        Full::new(Default::default(), loads(), Some(2)).unwrap()
    }

    #[divan::bench(args = [0.01, 6.0])]
    fn perturbation(b: Bencher, t_end: f64) {
        let mut ode = pert();
        b.bench_local(|| run(&mut ode, black_box(t_end)));
    }

    #[divan::bench(args = [0.01, 6.0])]
    fn full_model(b: Bencher, t_end: f64) {
        let mut ode = full();
        b.bench_local(|| run(&mut ode, black_box(t_end)));
    }
}
