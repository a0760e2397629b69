//! Three witnesses of the paper's planar example: the generated equations (compiled, and the
//! generator's symbolic result for other mode counts), the hand-derived equations of theory §5
//! (`hand::planar_beam`) and, in `check`, the equations as printed. Here: generated = hand, to
//! 1e-12 relative to the size of the terms, at 1000 random states, with loads.

use nalgebra::{SMatrix, SVector};
use quasiflex_bodies::hand::witness::{self, Rng, Sample, planar_loads};
use quasiflex_bodies::hand::{self, PlanarBeamData, PlanarLoads, Term};
use quasiflex_bodies::{planar_beam, planar_beam_end};
use quasiflex_codegen::body::BodyIntegrals;

fn hand_loads(body: &BodyIntegrals, s: &Sample) -> PlanarLoads {
    planar_loads(
        &quasiflex::check::point_loads(body),
        s.z.theta,
        s.f.theta,
        &s.u,
        body.n_modes,
    )
}

fn hand_rows(d: &PlanarBeamData, s: &Sample, l: &PlanarLoads) -> (Vec<Vec<Term>>, Vec<Vec<Term>>) {
    let rows = witness::hand_rows(d, s, l);
    (rows.zero, rows.first)
}

fn compare(what: &str, got: f64, terms: &[Term]) -> f64 {
    let want = hand::residual(terms);
    let scale = witness::magnitude(terms).max(1e-300);
    let err = (got - want).abs() / scale;
    assert!(
        err <= 1e-12,
        "{what}: generated {got} vs hand {want} (relative {err:e}); terms {terms:?}"
    );
    err
}

fn load_body(file: &str, modes: Option<usize>) -> (BodyIntegrals, String) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("bodies")
        .join(file);
    let mut src = std::fs::read_to_string(&path).unwrap();
    if let Some(n) = modes {
        src = src.replace("modes = 4", &format!("modes = {n}"));
    }
    let spec = quasiflex_codegen::dsl::parse_body(std::path::Path::new(file), &src).unwrap();
    (
        quasiflex_codegen::body::integrate(&spec, &src).unwrap(),
        src,
    )
}

macro_rules! compiled_check {
    ($m:ident, $file:literal) => {{
        const NQ: usize = $m::NQ;
        let (body, _) = load_body($file, None);
        let d = quasiflex::check::data_of(&body);
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut worst = 0.0f64;
        for _ in 0..1000 {
            let s = Sample::random(&mut rng, $m::N_MODES, $m::LOAD_NAMES.len());
            let l = hand_loads(&body, &s);
            let (hz, hf) = hand_rows(&d, &s, &l);
            let (y0, yd0, ydd0) = s.zero_inertial();
            let (g0, gd0, gdd0) = (SVector::from(y0), SVector::from(yd0), SVector::from(ydd0));
            // Zero order: M0(θ0) g̈0 − f0 = LHS − RHS of (17)–(19).
            let mut m0 = SMatrix::<f64, 3, 3>::zeros();
            let mut f0 = SVector::<f64, 3>::zeros();
            $m::inertial_zero_mass(&g0, &mut m0);
            $m::inertial_zero_forcing(&g0, &gd0, &s.u, &mut f0);
            let r0 = m0 * gdd0 - f0;
            for k in 0..3 {
                worst = worst.max(compare(&format!("{} eq{}", $file, 17 + k), r0[k], &hz[k]));
            }
            // First order: M1 g̈1 + D1 ġ1 + K1 g1 − d = LHS − RHS of (20)–(23).
            let (y1, yd1, ydd1) = s.first_inertial();
            let g1 = SVector::<f64, NQ>::from_column_slice(&y1);
            let gd1 = SVector::<f64, NQ>::from_column_slice(&yd1);
            let gdd1 = SVector::<f64, NQ>::from_column_slice(&ydd1);
            let mut m1 = SMatrix::<f64, NQ, NQ>::zeros();
            let mut d1 = SMatrix::<f64, NQ, NQ>::zeros();
            let mut k1 = SMatrix::<f64, NQ, NQ>::zeros();
            let mut f1 = SVector::<f64, NQ>::zeros();
            $m::inertial_first_mass(&g0, &mut m1);
            $m::inertial_first_damping(&g0, &gd0, &gdd0, &s.u, &mut d1);
            $m::inertial_first_stiffness(&g0, &gd0, &gdd0, &s.u, &mut k1);
            $m::inertial_first_forcing(&g0, &gd0, &gdd0, &s.u, &mut f1);
            let r1 = m1 * gdd1 + d1 * gd1 + k1 * g1 - f1;
            for k in 0..NQ {
                worst = worst.max(compare(
                    &format!("{} eq{}", $file, 20 + k.min(3)),
                    r1[k],
                    &hf[k],
                ));
            }
        }
        worst
    }};
}

#[test]
fn compiled_generated_equations_equal_hand_derived_mass_centre_body() {
    let worst = compiled_check!(planar_beam, "planar_beam.body");
    assert!(worst < 1e-12);
}

#[test]
fn compiled_generated_equations_equal_hand_derived_end_origin_body() {
    let worst = compiled_check!(planar_beam_end, "planar_beam_end.body");
    assert!(worst < 1e-12);
}

/// For other mode counts the generator's symbolic result is evaluated directly (the compiled
/// path is the same emitter, checked against `eval` by the emitter fixture).
#[test]
fn derived_equations_equal_hand_derived_for_1_2_4_modes() {
    for file in ["planar_beam.body", "planar_beam_end.body"] {
        for n in [1usize, 2, 4] {
            let (body, _) = load_body(file, Some(n));
            let names: Vec<String> = body.loads.iter().map(|l| l.name.clone()).collect();
            let model = quasiflex_codegen::lagrange::derive_planar(&body, &names).unwrap();
            let d = quasiflex::check::data_of(&body);
            let mut rng = Rng(0x2545_f491_4f6c_dd1d ^ n as u64);
            for _ in 0..300 {
                let s = Sample::random(&mut rng, n, names.len());
                let l = hand_loads(&body, &s);
                let (hz, hf) = hand_rows(&d, &s, &l);
                // The generator's symbolic rows: (17)–(19) as M0 ẍ0 − f0, then E1 − d.
                let rows = quasiflex::check::symbolic_rows(&model, &s);
                for (r, terms) in hz.iter().chain(hf.iter()).enumerate() {
                    let eq = if r < 3 { 17 + r } else { 20 + (r - 3).min(3) };
                    compare(&format!("{file} n={n} eq{eq}"), rows[r], terms);
                }
            }
        }
    }
}
