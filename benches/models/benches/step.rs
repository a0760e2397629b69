//! One right-hand side of the perturbation model (zero order + first order, THEORY 4.10)
//! against one of the full model, for the shipped free-free beam at 4 and 16 modes, through
//! the runtime's drivers (what one integrator stage costs). A loaded, spinning, deflected
//! state so that no term is trivially zero.

use divan::{Bencher, black_box};
use nalgebra::SVector;
use quasiflex_bodies::models::{PlanarBeam, PlanarBeamN16};
use quasiflex_runtime::loads::{LoadProfile, LoadSet};
use quasiflex_runtime::{FullOde, OdeSystem, PerturbationOde};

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

macro_rules! pair {
    ($name:ident, $model:ty, $nq:literal) => {
        mod $name {
            use super::*;

            #[divan::bench]
            fn full(b: Bencher) {
                let mut ode = FullOde::<$model, LoadSet, $nq, $nq, { 2 * $nq }>::new(
                    <$model>::default(),
                    loads(),
                    Some(2),
                )
                .unwrap();
                let z = state::<{ 2 * $nq }>();
                let mut dz = SVector::<f64, { 2 * $nq }>::zeros();
                b.bench_local(|| {
                    ode.rhs(0.5, black_box(&z), &mut dz).unwrap();
                    dz
                });
            }

            #[divan::bench]
            fn perturbation(b: Bencher) {
                let mut ode = PerturbationOde::<
                    $model,
                    $model,
                    LoadSet,
                    3,
                    3,
                    $nq,
                    $nq,
                    { 6 + 2 * $nq },
                >::new(
                    <$model>::default(), <$model>::default(), loads(), Some(2)
                )
                .unwrap();
                let z = state::<{ 6 + 2 * $nq }>();
                let mut dz = SVector::<f64, { 6 + 2 * $nq }>::zeros();
                b.bench_local(|| {
                    ode.rhs(0.5, black_box(&z), &mut dz).unwrap();
                    dz
                });
            }
        }
    };
}

pair!(n04, PlanarBeam, 7);
pair!(n16, PlanarBeamN16, 19);
