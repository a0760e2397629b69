//! Per-call cost of the full planar beam model for 1 to 32 modes:
//! `nNN/full_rhs/{generated, hand, assembled, assembled_alloc}` is `ẋ = M(y)⁻¹ f(y, x, u)`
//! (mass matrix, factorisation, solve): `generated` and `hand` through the runtime's
//! `Factorization` (checks, Cholesky), `*_chol` and `assembled*` through plain Cholesky; `nNN/parts/*` splits it into mass matrix, forcing and
//! factorisation + solve; `nNN/zero_order/*` is the zero-order `ẋ0 = M0⁻¹ f0` and
//! `nNN/first_order/*` the first-order matrices `D`, `K̂`, `d` at one zero-order point. Inputs
//! are one fixed random state, behind `black_box` so nothing is folded at compile time. Run:
//! `cargo bench -p quasiflex-bench --bench percall`.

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
                    let model = Hand::<$n, $nq>::new(&quasiflex_bench::integrals_of!(g));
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
                    let model = Hand::<$n, $nq>::new(&quasiflex_bench::integrals_of!(g));
                    let (y, x, u) = state::<$nq>();
                    b.bench_local(|| {
                        full_rhs_cholesky(&model, black_box(&y), black_box(&x), black_box(&u[..]))
                    });
                }

                /// Reused buffers: no allocation per call.
                #[divan::bench]
                fn assembled(b: Bencher) {
                    let model = Assembled::new(&quasiflex_bench::integrals_of!(g));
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
                    let model = Assembled::new(&quasiflex_bench::integrals_of!(g));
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
                    let model = Hand::<$n, $nq>::new(&quasiflex_bench::integrals_of!(g));
                    let (y, _, _) = state::<$nq>();
                    b.bench_local(|| {
                        let mut m = SMatrix::<f64, $nq, $nq>::zeros();
                        model.mass_matrix(black_box(&y), &mut m);
                        m
                    });
                }

                #[divan::bench]
                fn hand_forcing(b: Bencher) {
                    let model = Hand::<$n, $nq>::new(&quasiflex_bench::integrals_of!(g));
                    let (y, x, u) = state::<$nq>();
                    b.bench_local(|| {
                        let mut f = SVector::<f64, $nq>::zeros();
                        model.forcing(black_box(&y), black_box(&x), black_box(&u[..]), &mut f);
                        f
                    });
                }

                #[divan::bench]
                fn assembled_mass(b: Bencher) {
                    let model = Assembled::new(&quasiflex_bench::integrals_of!(g));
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
                    let model = Assembled::new(&quasiflex_bench::integrals_of!(g));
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

            /// Zero-order terms: `ẋ0 = M0⁻¹ f0(x0, u)`, the constant `M0` factored once outside
            /// the loop (as the perturbation driver does).
            mod zero_order {
                use super::*;

                fn point() -> (SVector<f64, 3>, SVector<f64, 3>, [f64; 1]) {
                    let (y, x, u) = state::<$nq>();
                    (y.fixed_rows::<3>(0).into(), x.fixed_rows::<3>(0).into(), u)
                }

                #[divan::bench]
                fn generated(b: Bencher) {
                    let (y0, x0, u) = point();
                    let mut m0 = SMatrix::<f64, 3, 3>::zeros();
                    g::zero_mass(&y0, &mut m0);
                    let fac = Factorization::new(m0).unwrap();
                    let mut f = SVector::<f64, 3>::zeros();
                    b.bench_local(|| {
                        g::zero_forcing(black_box(&y0), black_box(&x0), black_box(&u[..]), &mut f);
                        fac.solve_mut(&mut f);
                        f
                    });
                }

                #[divan::bench]
                fn hand(b: Bencher) {
                    let model = Hand::<$n, $nq>::new(&quasiflex_bench::integrals_of!(g));
                    let (_, x0, u) = point();
                    let fac = Factorization::new(model.zero_mass()).unwrap();
                    b.bench_local(|| {
                        let mut f = model.zero_forcing(black_box(&x0), black_box(&u[..]));
                        fac.solve_mut(&mut f);
                        f
                    });
                }

                #[divan::bench]
                fn assembled(b: Bencher) {
                    let model = Assembled::new(&quasiflex_bench::integrals_of!(g));
                    let (_, x0, u) = point();
                    let a0 = [x0[0], x0[1], x0[2]];
                    let m0 = Hand::<$n, $nq>::new(&quasiflex_bench::integrals_of!(g)).zero_mass();
                    let chol = DMatrix::from_column_slice(3, 3, m0.as_slice())
                        .cholesky()
                        .unwrap();
                    let mut f = DVector::zeros(3);
                    b.bench_local(|| {
                        model.zero_forcing(black_box(&a0), black_box(&u[..]), &mut f);
                        chol.solve_mut(&mut f);
                        black_box(&f);
                    });
                }
            }

            /// First-order matrices at one zero-order point: `D(x0)`, `K̂(x0, ẋ0)`, `d(x0, ẋ0)`,
            /// the coefficients a first-order step needs.
            mod first_order {
                use super::*;

                fn point() -> (SVector<f64, 3>, SVector<f64, 3>, SVector<f64, 3>, [f64; 1]) {
                    let (y, x, u) = state::<$nq>();
                    let xd = SVector::<f64, 3>::new(0.3, -0.2, 0.7);
                    (
                        y.fixed_rows::<3>(0).into(),
                        x.fixed_rows::<3>(0).into(),
                        xd,
                        u,
                    )
                }

                #[divan::bench]
                fn generated(b: Bencher) {
                    let (y0, x0, xd0, u) = point();
                    let (mut d, mut k, mut f) = (
                        SMatrix::<f64, $nq, $nq>::zeros(),
                        SMatrix::<f64, $nq, $nq>::zeros(),
                        SVector::<f64, $nq>::zeros(),
                    );
                    b.bench_local(|| {
                        let (y0, x0, xd0, u) = (
                            black_box(&y0),
                            black_box(&x0),
                            black_box(&xd0),
                            black_box(&u[..]),
                        );
                        g::first_damping(y0, x0, xd0, u, &mut d);
                        g::first_stiffness(y0, x0, xd0, u, &mut k);
                        g::first_forcing(y0, x0, xd0, u, &mut f);
                        // Every entry is an output: keep all of them observable.
                        black_box((&d, &k, &f));
                    });
                }

                #[divan::bench]
                fn hand(b: Bencher) {
                    let model = Hand::<$n, $nq>::new(&quasiflex_bench::integrals_of!(g));
                    let (_, x0, xd0, _) = point();
                    b.bench_local(|| {
                        let (x0, xd0) = (black_box(&x0), black_box(&xd0));
                        let d = model.first_damping(x0);
                        let k = model.first_stiffness(x0, xd0);
                        let f = model.first_forcing(x0, xd0);
                        black_box((&d, &k, &f));
                    });
                }

                #[divan::bench]
                fn assembled(b: Bencher) {
                    let model = Assembled::new(&quasiflex_bench::integrals_of!(g));
                    let (_, x0, xd0, _) = point();
                    let (a0, ad0) = ([x0[0], x0[1], x0[2]], [xd0[0], xd0[1], xd0[2]]);
                    let (mut d, mut k, mut f) = (
                        DMatrix::zeros($nq, $nq),
                        DMatrix::zeros($nq, $nq),
                        DVector::zeros($nq),
                    );
                    b.bench_local(|| {
                        let (a0, ad0) = (black_box(&a0), black_box(&ad0));
                        model.first_damping(a0, &mut d);
                        model.first_stiffness(a0, ad0, &mut k);
                        model.first_forcing(a0, ad0, &mut f);
                        black_box((&d, &k, &f));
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
