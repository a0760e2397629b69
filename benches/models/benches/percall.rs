//! Per-call cost of the full planar beam model for 1 to 32 modes (issue 5):
//! `nNN/full_rhs/{generated, hand, assembled, assembled_alloc}` is `ẋ = M(y)⁻¹ f(y, x, u)`
//! (mass matrix, factorisation, solve): `generated` and `hand` through the runtime's
//! `Factorization` (checks, Cholesky), `*_chol` and `assembled*` through plain Cholesky; `nNN/parts/*` splits it into mass matrix, forcing and
//! factorisation + solve. Inputs are one fixed random state, behind `black_box` so nothing is
//! folded at compile time. Run: `cargo bench -p quasiflex-bench`.

use divan::{Bencher, black_box};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use quasiflex_bench::assembled::Assembled;
use quasiflex_bench::hand::Hand;
use quasiflex_bench::{SplitMix, full_rhs, full_rhs_cholesky, sample_state};
use quasiflex_runtime::linalg::Factorization;
use quasiflex_runtime::model::FullModel;

fn main() {
    divan::main();
}

/// The benchmark state for `NQ` coordinates (the same seed for every model).
fn state<const NQ: usize>() -> (SVector<f64, NQ>, SVector<f64, NQ>, [f64; 1]) {
    sample_state::<NQ>(&mut SplitMix::new(2024))
}

fn dynamic<const NQ: usize>(v: &SVector<f64, NQ>) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}

/// One module of benchmarks per mode count; `$nq = $n + 3`.
macro_rules! per_n {
    ($group:ident, $beam:ident, $n:literal, $nq:literal) => {
        mod $group {
            use super::*;
            use quasiflex_bench::generated::$beam as g;

            mod full_rhs {
                use super::*;

                #[divan::bench]
                fn generated(b: Bencher) {
                    let (y, x, u) = state::<$nq>();
                    b.bench_local(|| {
                        full_rhs(&g::Model, black_box(&y), black_box(&x), black_box(&u[..]))
                    });
                }

                /// The generated block-elimination solve (`full_accel`): what the runtime's
                /// `FullOde` calls for generated models.
                #[divan::bench]
                fn generated_accel(b: Bencher) {
                    let (y, x, u) = state::<$nq>();
                    let mut xd = SVector::<f64, $nq>::zeros();
                    b.bench_local(|| {
                        g::full_accel(black_box(&y), black_box(&x), black_box(&u[..]), &mut xd);
                        xd
                    });
                }

                #[divan::bench]
                fn hand(b: Bencher) {
                    let model = Hand::<$n, $nq>::new(&g::integrals());
                    let (y, x, u) = state::<$nq>();
                    b.bench_local(|| {
                        full_rhs(&model, black_box(&y), black_box(&x), black_box(&u[..]))
                    });
                }

                /// Without the runtime's checks (plain Cholesky), like `assembled`.
                #[divan::bench]
                fn generated_chol(b: Bencher) {
                    let (y, x, u) = state::<$nq>();
                    b.bench_local(|| {
                        full_rhs_cholesky(
                            &g::Model,
                            black_box(&y),
                            black_box(&x),
                            black_box(&u[..]),
                        )
                    });
                }

                /// Without the runtime's checks (plain Cholesky), like `assembled`.
                #[divan::bench]
                fn hand_chol(b: Bencher) {
                    let model = Hand::<$n, $nq>::new(&g::integrals());
                    let (y, x, u) = state::<$nq>();
                    b.bench_local(|| {
                        full_rhs_cholesky(&model, black_box(&y), black_box(&x), black_box(&u[..]))
                    });
                }

                /// Reused buffers: no allocation per call.
                #[divan::bench]
                fn assembled(b: Bencher) {
                    let model = Assembled::new(&g::integrals());
                    let (y, x, u) = state::<$nq>();
                    let (y, x) = (dynamic(&y), dynamic(&x));
                    let mut ws = model.workspace();
                    let mut xdot = DVector::zeros($nq);
                    b.bench_local(|| {
                        model.rhs_into(
                            &mut ws,
                            black_box(&y),
                            black_box(&x),
                            black_box(&u[..]),
                            &mut xdot,
                        );
                        xdot[0]
                    });
                }

                /// Fresh buffers every call, as the simplest library call.
                #[divan::bench]
                fn assembled_alloc(b: Bencher) {
                    let model = Assembled::new(&g::integrals());
                    let (y, x, u) = state::<$nq>();
                    let (y, x) = (dynamic(&y), dynamic(&x));
                    b.bench_local(|| model.rhs(black_box(&y), black_box(&x), black_box(&u[..])));
                }
            }

            mod parts {
                use super::*;

                #[divan::bench]
                fn generated_mass(b: Bencher) {
                    let (y, _, _) = state::<$nq>();
                    b.bench_local(|| {
                        let mut m = SMatrix::<f64, $nq, $nq>::zeros();
                        g::full_mass(black_box(&y), &mut m);
                        m
                    });
                }

                #[divan::bench]
                fn generated_forcing(b: Bencher) {
                    let (y, x, u) = state::<$nq>();
                    b.bench_local(|| {
                        let mut f = SVector::<f64, $nq>::zeros();
                        g::full_forcing(black_box(&y), black_box(&x), black_box(&u[..]), &mut f);
                        f
                    });
                }

                #[divan::bench]
                fn hand_mass(b: Bencher) {
                    let model = Hand::<$n, $nq>::new(&g::integrals());
                    let (y, _, _) = state::<$nq>();
                    b.bench_local(|| {
                        let mut m = SMatrix::<f64, $nq, $nq>::zeros();
                        model.mass_matrix(black_box(&y), &mut m);
                        m
                    });
                }

                #[divan::bench]
                fn hand_forcing(b: Bencher) {
                    let model = Hand::<$n, $nq>::new(&g::integrals());
                    let (y, x, u) = state::<$nq>();
                    b.bench_local(|| {
                        let mut f = SVector::<f64, $nq>::zeros();
                        model.forcing(black_box(&y), black_box(&x), black_box(&u[..]), &mut f);
                        f
                    });
                }

                #[divan::bench]
                fn assembled_mass(b: Bencher) {
                    let model = Assembled::new(&g::integrals());
                    let (y, _, _) = state::<$nq>();
                    let y = dynamic(&y);
                    let (mut m, mut mq) = (DMatrix::zeros($nq, $nq), DVector::zeros($n));
                    b.bench_local(|| {
                        model.mass_matrix(black_box(&y), &mut m, &mut mq);
                        m[(2, 2)]
                    });
                }

                #[divan::bench]
                fn assembled_forcing(b: Bencher) {
                    let model = Assembled::new(&g::integrals());
                    let (y, x, u) = state::<$nq>();
                    let (y, x) = (dynamic(&y), dynamic(&x));
                    let (mut f, mut mq) = (DVector::zeros($nq), DVector::zeros($n));
                    b.bench_local(|| {
                        model.forcing(
                            black_box(&y),
                            black_box(&x),
                            black_box(&u[..]),
                            &mut f,
                            &mut mq,
                        );
                        f[2]
                    });
                }

                /// `Factorization::symmetric` (Cholesky, LU fallback) and the solve,
                /// on the generated `M` and `f`: the part no model's terms can change.
                #[divan::bench]
                fn factor_solve(b: Bencher) {
                    let (y, x, u) = state::<$nq>();
                    let mut m = SMatrix::<f64, $nq, $nq>::zeros();
                    g::full_mass(&y, &mut m);
                    let mut f = SVector::<f64, $nq>::zeros();
                    g::full_forcing(&y, &x, &u, &mut f);
                    b.bench_local(|| {
                        let mut z = *black_box(&f);
                        Factorization::symmetric(*black_box(&m)).map(|fa| {
                            fa.solve_mut(&mut z);
                            z
                        })
                    });
                }

                /// nalgebra's fixed-size Cholesky and solve alone, without the runtime's checks.
                #[divan::bench]
                fn cholesky_solve(b: Bencher) {
                    let (y, x, u) = state::<$nq>();
                    let mut m = SMatrix::<f64, $nq, $nq>::zeros();
                    g::full_mass(&y, &mut m);
                    let mut f = SVector::<f64, $nq>::zeros();
                    g::full_forcing(&y, &x, &u, &mut f);
                    b.bench_local(|| {
                        let mut z = *black_box(&f);
                        black_box(&m).cholesky().map(|c| {
                            c.solve_mut(&mut z);
                            z
                        })
                    });
                }
            }
        }
    };
}

per_n!(n01, beam_1, 1, 4);
per_n!(n02, beam_2, 2, 5);
per_n!(n04, beam_4, 4, 7);
per_n!(n08, beam_8, 8, 11);
per_n!(n16, beam_16, 16, 19);
per_n!(n32, beam_32, 32, 35);
