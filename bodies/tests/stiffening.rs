//! Geometric stiffening (theory §6.1, G1, S9) on the spin-up beam, against integrals computed
//! here by quadrature of the mode shapes, independently of the foreshortening tables and the
//! derivation: the stiffened first-order stiffness about a steady spin Ω is
//! `K − Ω² M_qq + Ω² K_G^spin`, `K_G^spin = ∫ ½ μ (L² − x²) Φ'ᵀΦ' dx` (S9); about a frame
//! accelerating along the beam it is `K + a ∫ −μ (L − x) Φ'ᵀΦ' dx`; and the first frequency
//! rises with the spin by Southwell's coefficient.

use nalgebra::{DMatrix, SMatrix, SVector};
use quasiflex_bodies::{spin_arm, spin_arm_n8_stiff, spin_arm_stiff};
use quasiflex_codegen::pipeline::{Source, derive};
use std::path::Path;

const L: f64 = 10.0;
const RHO_A: f64 = 1.2;

/// `∫_0^L w(x) φ_i'φ_j' dx` with the body's own (mass-normalised) mode shapes, by a fine
/// composite Simpson rule.
fn weighted_slopes(modes: usize, w: impl Fn(f64) -> f64) -> DMatrix<f64> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("spin_arm.body");
    let k = Some(modes).filter(|&k| k != 4);
    let d = derive(Source::read(&path).unwrap(), k).unwrap();
    let set = &d.integrals().modes;
    let panels = 4000;
    let h = L / panels as f64;
    let mut out = DMatrix::zeros(modes, modes);
    for s in 0..=panels {
        let x = s as f64 * h;
        let c = if s == 0 || s == panels {
            1.0
        } else if s % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let v = set.eval(x);
        for i in 0..modes {
            for j in 0..modes {
                out[(i, j)] += c * h / 3.0 * w(x) * v.dphi[i] * v.dphi[j];
            }
        }
    }
    out
}

/// A generated `first_stiffness(y0, x0, ẋ0, u, K̂)`.
type FirstStiffness<const NQ: usize> =
    fn(&SVector<f64, 3>, &SVector<f64, 3>, &SVector<f64, 3>, &[f64], &mut SMatrix<f64, NQ, NQ>);

fn elastic_stiffness<const NQ: usize>(
    stiffness: FirstStiffness<NQ>,
    x0: [f64; 3],
    xd0: [f64; 3],
) -> DMatrix<f64> {
    let mut k = SMatrix::<f64, NQ, NQ>::zeros();
    stiffness(
        &SVector::zeros(),
        &SVector::from(x0),
        &SVector::from(xd0),
        &[0.0],
        &mut k,
    );
    DMatrix::from_fn(NQ - 3, NQ - 3, |i, j| k[(3 + i, 3 + j)])
}

fn rel_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn spin_stiffness_is_s9_with_and_without_stiffening() {
    let omega = 4.0;
    let kg_spin = weighted_slopes(4, |x| 0.5 * RHO_A * (L * L - x * x));
    let k_rest = elastic_stiffness(spin_arm::first_stiffness, [0.0; 3], [0.0; 3]);
    let plain = elastic_stiffness(spin_arm::first_stiffness, [0.0, 0.0, omega], [0.0; 3]);
    let stiff = elastic_stiffness(spin_arm_stiff::first_stiffness, [0.0, 0.0, omega], [0.0; 3]);
    // Modes are mass-normalised: M_qq = I.
    let want_plain = &k_rest - DMatrix::identity(4, 4) * omega * omega;
    let want_stiff = &want_plain + &kg_spin * omega * omega;
    let (e_plain, e_stiff) = (rel_diff(&plain, &want_plain), rel_diff(&stiff, &want_stiff));
    assert!(e_plain < 1e-12, "without stiffening: {e_plain:e}");
    assert!(e_stiff < 1e-9, "with stiffening: {e_stiff:e}");
    // The stiffened body at rest is the plain one.
    let stiff_rest = elastic_stiffness(spin_arm_stiff::first_stiffness, [0.0; 3], [0.0; 3]);
    assert!(rel_diff(&stiff_rest, &k_rest) < 1e-14);
}

#[test]
fn an_axial_frame_acceleration_compresses_the_cantilever() {
    // dN0/dx = μ a along the beam, N0(L) = 0: N0 = −μ a (L − x), compression for a > 0 (G1).
    let a = 3.0;
    let kg0 = weighted_slopes(4, |x| -RHO_A * (L - x));
    let k_rest = elastic_stiffness(spin_arm::first_stiffness, [0.0; 3], [0.0; 3]);
    let stiff = elastic_stiffness(spin_arm_stiff::first_stiffness, [0.0; 3], [a, 0.0, 0.0]);
    let want = &k_rest + &kg0 * a;
    let e = rel_diff(&stiff, &want);
    assert!(e < 1e-9, "{e:e}");
}

#[test]
fn first_frequency_rises_by_southwells_coefficient() {
    // In the plane of rotation ω² = ω1² + (k_S − 1) Ω² for small Ω, with Southwell's
    // coefficient k_S = 1.1932 of the uniform cantilever's first mode (out-of-plane value;
    // the in-plane centrifugal softening takes away Ω²).
    let lowest = |omega: f64| -> f64 {
        let k = elastic_stiffness(
            spin_arm_n8_stiff::first_stiffness,
            [0.0, 0.0, omega],
            [0.0; 3],
        );
        let k = (&k + k.transpose()) * 0.5;
        k.symmetric_eigen().eigenvalues.min()
    };
    let w1 = lowest(0.0);
    let omega = 0.5;
    let coefficient = (lowest(omega) - w1) / (omega * omega);
    assert!(
        (coefficient - 0.1932).abs() < 0.002,
        "in-plane Southwell coefficient {coefficient}"
    );
    // ω1 of the clamped-free beam: 1.8751² √(EI/(ρA L⁴)).
    let want = 1.875_104_068_711_961_f64.powi(2) * (1.4e4 / (RHO_A * L.powi(4))).sqrt();
    assert!(
        (w1.sqrt() / want - 1.0).abs() < 1e-9,
        "ω1 {} vs {want}",
        w1.sqrt()
    );
}

/// The stiffened full model is Lagrangian (the kinetic energy of the foreshortened field, kept
/// to second order, and the strain energy): a free spinning, deflected arm keeps its energy and
/// inertial angular momentum to the integrator's tolerance, and the momentum the generated code
/// reports is the one its equations conserve.
#[test]
fn stiffened_full_model_conserves_energy_and_momentum_in_free_motion() {
    use quasiflex_bodies::REGISTRY;
    use quasiflex_runtime::scene::Initial;
    use quasiflex_runtime::simulate::{Observation, Run, Scheme};
    use quasiflex_runtime::{IntegratorSpec, LoadProfile, LoadSet, ModelKind};
    use std::ops::ControlFlow;
    let b = REGISTRY.get("spin_arm_stiff").unwrap();
    let initial = Initial {
        r: vec![0.3, -0.2],
        theta: 0.4,
        v: vec![0.1, 0.05],
        omega: 3.0,
        q: Vec::new(),
        p: Vec::new(),
        ..Initial::default()
    };
    let (y, x) = b.initial_state(&initial, &[0.05, -0.01, 0.002, 0.0], &[0.0, 0.1, 0.0, 0.0]);
    let (e0, h0) = (b.state_energy(&y, &x), b.state_momentum(&y, &x));
    let t_out: Vec<f64> = (0..=200).map(|k| k as f64 * 0.01).collect();
    let (mut de, mut dp, mut dh) = (0.0f64, 0.0f64, 0.0f64);
    let mut observer = |o: &Observation<'_>| {
        let (e, m) = (b.state_energy(o.y, o.x), b.state_momentum(o.y, o.x));
        de = de.max((e / e0 - 1.0).abs());
        dp = dp
            .max((m.linear[0] - h0.linear[0]).hypot(m.linear[1] - h0.linear[1]) / h0.linear_norm());
        dh = dh.max((m.angular[2] / h0.angular[2] - 1.0).abs());
        ControlFlow::Continue(())
    };
    b.simulate(
        Run {
            model: ModelKind::Full,
            scheme: Scheme::Spec(IntegratorSpec::Dopri5 {
                rtol: 1e-11,
                atol: 1e-13,
                h_max: None,
                max_steps: None,
            }),
            loads: LoadSet::new(vec![LoadProfile::zero()]),
            y: &y,
            x: &x,
            t_out: &t_out,
            prescribed: Default::default(),
            validity: Default::default(),
        },
        &mut observer,
    )
    .unwrap();
    assert!(
        de < 1e-8 && dp < 1e-8 && dh < 1e-8,
        "drift E {de:e}, P {dp:e}, H {dh:e}"
    );
}
