//! Generated, hand-derived and run-time-assembled models agree at random states: the hand and
//! the assembled model are a third and fourth independent check of the generated terms
//! (theory §7.4), on a body without mean axes where every (S2) term is non-zero.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use quasiflex_bench::assembled::Assembled;
use quasiflex_bench::generated::{beam_1, beam_4, beam_16};
use quasiflex_bench::hand::Hand;
use quasiflex_bench::{BeamIntegrals, SplitMix, full_rhs, full_rhs_cholesky, sample_state};
use quasiflex_runtime::model::FullModel;

const STATES: usize = 200;
/// Relative to the largest entry of the compared quantity.
const TOL: f64 = 1e-12;

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = a
        .iter()
        .fold(0.0_f64, |s, v| s.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    a.iter()
        .zip(b)
        .fold(0.0_f64, |s, (x, y)| s.max((x - y).abs()))
        / scale
}

/// Worst relative disagreements (mass, forcing, ẋ) over `STATES` random states, each pair of
/// models compared with the generated one.
fn check<const N: usize, const NQ: usize>(
    generated: &impl FullModel<NQ, NQ>,
    b: &BeamIntegrals<N>,
) -> [f64; 3] {
    let hand = Hand::<N, NQ>::new(b);
    let asm = Assembled::new(b);
    let mut ws = asm.workspace();
    let mut rng = SplitMix::new(0x5eed + N as u64);
    let mut worst = [0.0_f64; 3];
    for _ in 0..STATES {
        let (y, x, u) = sample_state::<NQ>(&mut rng);
        let (mut mg, mut mh) = (SMatrix::<f64, NQ, NQ>::zeros(), SMatrix::zeros());
        generated.mass_matrix(&y, &mut mg);
        hand.mass_matrix(&y, &mut mh);
        let (mut fg, mut fh) = (SVector::<f64, NQ>::zeros(), SVector::zeros());
        generated.forcing(&y, &x, &u, &mut fg);
        hand.forcing(&y, &x, &u, &mut fh);

        let (yd, xd) = (
            DVector::from_column_slice(y.as_slice()),
            DVector::from_column_slice(x.as_slice()),
        );
        let mut ma = DMatrix::zeros(NQ, NQ);
        let mut mq = DVector::zeros(N);
        asm.mass_matrix(&yd, &mut ma, &mut mq);
        let mut fa = DVector::zeros(NQ);
        asm.forcing(&yd, &xd, &u, &mut fa, &mut mq);
        let mut xa = DVector::zeros(NQ);
        assert!(asm.rhs_into(&mut ws, &yd, &xd, &u, &mut xa));
        assert_eq!(asm.rhs(&yd, &xd, &u).unwrap(), xa);

        let xg = full_rhs(generated, &y, &x, &u).unwrap();
        let xh = full_rhs(&hand, &y, &x, &u).unwrap();
        let xc = full_rhs_cholesky(generated, &y, &x, &u).unwrap();
        assert!(
            rel(xg.as_slice(), xc.as_slice()) <= TOL,
            "plain Cholesky path"
        );
        let pairs = [
            (mg.as_slice(), mh.as_slice(), ma.as_slice()),
            (fg.as_slice(), fh.as_slice(), fa.as_slice()),
            (xg.as_slice(), xh.as_slice(), xa.as_slice()),
        ];
        for (w, (g, h, a)) in worst.iter_mut().zip(pairs) {
            *w = w.max(rel(g, h)).max(rel(g, a));
        }
        // The energy and momentum of the hand model against the generated ones, too.
        let (eg, eh) = (generated.energy(&y, &x), hand.energy(&y, &x));
        assert!((eg - eh).abs() <= TOL * eg.abs(), "energy {eg} vs {eh}");
        let (pg, ph) = (generated.momentum(&y, &x), hand.momentum(&y, &x));
        let (gl, hl) = (
            [pg.linear, pg.angular].concat(),
            [ph.linear, ph.angular].concat(),
        );
        assert!(rel(&gl, &hl) <= TOL, "momentum {pg:?} vs {ph:?}");
    }
    eprintln!(
        "n = {N}: worst relative difference mass {:.1e}, forcing {:.1e}, rhs {:.1e}",
        worst[0], worst[1], worst[2]
    );
    worst
}

fn assert_agree(n: usize, worst: [f64; 3]) {
    for (what, w) in ["mass matrix", "forcing", "rhs ẋ"].iter().zip(worst) {
        assert!(w <= TOL, "n = {n}: {what} differs by {w:e} (relative)");
    }
}

#[test]
fn one_mode() {
    assert_agree(
        1,
        check::<1, 4>(&beam_1::Model, &quasiflex_bench::integrals_of!(beam_1)),
    );
}

#[test]
fn four_modes() {
    assert_agree(
        4,
        check::<4, 7>(&beam_4::Model, &quasiflex_bench::integrals_of!(beam_4)),
    );
}

#[test]
fn sixteen_modes() {
    assert_agree(
        16,
        check::<16, 19>(&beam_16::Model, &quasiflex_bench::integrals_of!(beam_16)),
    );
}

/// The models really are exercised off mean axes: S_o, Φ̄, Φ̃ are all non-zero.
#[test]
fn body_has_no_mean_axes() {
    let b = quasiflex_bench::integrals_of!(beam_4);
    assert!(b.s_o.abs() > 1.0);
    assert!(b.phi_bar.iter().chain(&b.phi_tilde).all(|v| v.abs() > 1e-3));
}

/// The zero- and first-order terms: generated against hand-derived and run-time-assembled, at
/// random rigid motions `(x0, ẋ0)` and torques (theory §4.4–4.5; the first-order mass matrix
/// against the full mass matrix at `q = 0`).
macro_rules! perturbation_terms_agree {
    ($name:ident, $beam:ident, $n:literal, $nq:literal) => {
        #[test]
        fn $name() {
            use quasiflex_bench::generated::$beam as g;
            let b = quasiflex_bench::integrals_of!(g);
            let hand = Hand::<$n, $nq>::new(&b);
            let asm = Assembled::new(&b);
            let mut rng = SplitMix::new(0xf1_0000 + $n);
            let mut worst = 0.0_f64;
            for _ in 0..STATES {
                let y0 = SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-3.0, 3.0));
                let x0 = SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
                let xd0 = SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-2.0, 2.0));
                let u = [rng.uniform(-10.0, 10.0)];
                let (a0, ad0) = ([x0[0], x0[1], x0[2]], [xd0[0], xd0[1], xd0[2]]);

                let mut m0 = SMatrix::<f64, 3, 3>::zeros();
                g::zero_mass(&y0, &mut m0);
                let mut f0 = SVector::<f64, 3>::zeros();
                g::zero_forcing(&y0, &x0, &u, &mut f0);
                let mut fa0 = DVector::zeros(3);
                asm.zero_forcing(&a0, &u, &mut fa0);
                worst = worst
                    .max(rel(m0.as_slice(), hand.zero_mass().as_slice()))
                    .max(rel(f0.as_slice(), hand.zero_forcing(&x0, &u).as_slice()))
                    .max(rel(f0.as_slice(), fa0.as_slice()));

                let (mut m1, mut d1, mut k1, mut e1) = (
                    SMatrix::<f64, $nq, $nq>::zeros(),
                    SMatrix::<f64, $nq, $nq>::zeros(),
                    SMatrix::<f64, $nq, $nq>::zeros(),
                    SVector::<f64, $nq>::zeros(),
                );
                g::first_mass(&y0, &mut m1);
                g::first_damping(&y0, &x0, &xd0, &u, &mut d1);
                g::first_stiffness(&y0, &x0, &xd0, &u, &mut k1);
                g::first_forcing(&y0, &x0, &xd0, &u, &mut e1);
                let mut m_rest = SMatrix::<f64, $nq, $nq>::zeros();
                hand.mass_matrix(&SVector::zeros(), &mut m_rest);
                let (mut da, mut ka, mut ea) = (
                    DMatrix::zeros($nq, $nq),
                    DMatrix::zeros($nq, $nq),
                    DVector::zeros($nq),
                );
                asm.first_damping(&a0, &mut da);
                asm.first_stiffness(&a0, &ad0, &mut ka);
                asm.first_forcing(&a0, &ad0, &mut ea);
                let hd = hand.first_damping(&x0);
                let hk = hand.first_stiffness(&x0, &xd0);
                let he = hand.first_forcing(&x0, &xd0);
                for (generated, h, a) in [
                    (d1.as_slice(), hd.as_slice(), da.as_slice()),
                    (k1.as_slice(), hk.as_slice(), ka.as_slice()),
                    (e1.as_slice(), he.as_slice(), ea.as_slice()),
                ] {
                    worst = worst.max(rel(generated, h)).max(rel(generated, a));
                }
                worst = worst.max(rel(m1.as_slice(), m_rest.as_slice()));
            }
            eprintln!("n = {}: zero/first-order terms differ by {worst:.1e}", $n);
            assert!(worst <= TOL, "n = {}: {worst:e}", $n);
        }
    };
}

perturbation_terms_agree!(perturbation_terms_one_mode, beam_1, 1, 4);
perturbation_terms_agree!(perturbation_terms_four_modes, beam_4, 4, 7);
perturbation_terms_agree!(perturbation_terms_sixteen_modes, beam_16, 16, 19);
