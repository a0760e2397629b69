//! Integrals against closed forms and beam frequencies.

use super::*;

/// theory §7.5: L = ρA = EI = 1, origin at x = 0, φ_i = x^{i+1}.
#[test]
fn theory_7_5_reference_data() {
    let spec = beam(
        1.0,
        1.0,
        1.0,
        Family::Polynomial { modes: 3 },
        Origin::At(num(0.0)),
    );
    let b = ok(&spec);
    let tol = 1e-13;
    assert!((b.m - 1.0).abs() < tol);
    assert!((b.s_o - 0.5).abs() < tol);
    assert!((b.i_o - 1.0 / 3.0).abs() < tol);
    let kref = [[4.0, 6.0, 8.0], [6.0, 12.0, 18.0], [8.0, 18.0, 28.8]];
    for i in 0..3 {
        let (fi, fj) = (i as f64 + 1.0, |j: usize| j as f64 + 1.0);
        assert!((b.phi_bar[i] - 1.0 / (fi + 2.0)).abs() < tol);
        assert!((b.phi_tilde[i] - 1.0 / (fi + 3.0)).abs() < tol);
        for j in 0..3 {
            assert!(
                (b.m_qq[i][j] - 1.0 / (fi + fj(j) + 3.0)).abs() < tol,
                "M {i}{j}"
            );
            assert!(
                (b.k[i][j] - kref[i][j]).abs() < tol,
                "K {i}{j}: {}",
                b.k[i][j]
            );
            // K_ij = i(i+1)j(j+1)/(i+j−1)
            let kf = fi * (fi + 1.0) * fj(j) * (fj(j) + 1.0) / (fi + fj(j) - 1.0);
            assert!((b.k[i][j] - kf).abs() < tol);
        }
    }
    assert_eq!(b.tip.0, 1.0);
    assert_eq!(b.tip.1, vec![1.0, 1.0, 1.0]);
    // moment() reproduces the named integrals and reports a scale.
    let (v, s) = b.moment(1, &[2]);
    assert!((v - 1.0 / 6.0).abs() < tol && (s - 1.0 / 6.0).abs() < tol);
    let (v, _) = b.moment(2, &[0, 1]);
    assert!((v - 1.0 / 8.0).abs() < tol); // ∫ x² x² x³ dx
}

/// theory §7.5: the free body's lowest elastic frequency with the three polynomial
/// functions is 22.564 (Ritz value above the exact 22.373): eigenvalues of (K, M_s) with
/// the rigid motions condensed out, M_s = M − [Φ̄;Φ̃]ᵀ [[m, S_o],[S_o, I_o]]⁻¹ [Φ̄;Φ̃].
#[test]
fn theory_7_5_free_body_ritz_frequency() {
    let spec = beam(
        1.0,
        1.0,
        1.0,
        Family::Polynomial { modes: 3 },
        Origin::At(num(0.0)),
    );
    let b = ok(&spec);
    let det = b.m * b.i_o - b.s_o * b.s_o;
    let inv = [[b.i_o / det, -b.s_o / det], [-b.s_o / det, b.m / det]];
    let mut ms = b.m_qq.clone();
    for i in 0..3 {
        for j in 0..3 {
            let (ci, cj) = (
                [b.phi_bar[i], b.phi_tilde[i]],
                [b.phi_bar[j], b.phi_tilde[j]],
            );
            for r in 0..2 {
                for c in 0..2 {
                    ms[i][j] -= ci[r] * inv[r][c] * cj[c];
                }
            }
        }
    }
    let w1 = gen_eig(&b.k, &ms)[0].sqrt();
    eprintln!("free-body Ritz frequency {w1}");
    assert!((w1 - 22.564).abs() < 5e-4, "{w1}");
    // Exact free–free value for comparison: (4.7300…)² = 22.373.
    assert!((free_free_roots(1)[0].powi(2) - 22.373).abs() < 5e-4);
}

/// Uniform free–free beam, L = 2, ρA = 2.7, EI = 700, mean axes.
#[test]
fn free_free_beam_mean_axes_and_frequencies() {
    let (len, rho_a, ei) = (2.0, 2.7, 700.0);
    for modes in [4, 16, 40] {
        let spec = beam(
            len,
            rho_a,
            ei,
            Family::FreeFreeBeam { modes },
            Origin::MassCenter,
        );
        let b = ok(&spec);
        assert!((b.origin_station - 1.0).abs() < 1e-14);
        assert!((b.m - len * rho_a).abs() < 1e-13);
        assert!((b.i_o - rho_a * len.powi(3) / 12.0).abs() < 1e-13);
        assert!(b.s_o.abs() < 1e-12, "S_o = {}", b.s_o);
        let mut worst_m: f64 = 0.0;
        for i in 0..modes {
            assert!(b.phi_bar[i].abs() < 1e-12, "Φ̄ {i} = {}", b.phi_bar[i]);
            assert!(b.phi_tilde[i].abs() < 1e-12, "Φ̃ {i} = {}", b.phi_tilde[i]);
            for j in 0..modes {
                let d = if i == j { 1.0 } else { 0.0 };
                worst_m = worst_m.max((b.m_qq[i][j] - d).abs());
            }
        }
        assert!(worst_m < 1e-10, "|M − I| = {worst_m:e}");
        let ev = gen_eig(&b.k, &b.m_qq);
        let roots = free_free_roots(modes);
        let mut worst: f64 = 0.0;
        for i in 0..modes {
            let exact = roots[i].powi(4) * ei / (rho_a * len.powi(4));
            worst = worst.max((ev[i] - exact).abs() / exact);
        }
        eprintln!("free-free {modes}: |M−I| {worst_m:e}, worst rel. eigenvalue error {worst:e}");
        assert!(worst < 1e-8, "{modes} modes: {worst:e}");
    }
}

/// Clamped at x = 0 (origin there, as for a hub-mounted arm): eigenvalues of (K, M) are
/// the cantilever's (βL)⁴EI/(ρAL⁴).
#[test]
fn clamped_free_frequencies() {
    let (len, rho_a, ei) = (1.5, 0.8, 30.0);
    let modes = 16;
    let spec = beam(
        len,
        rho_a,
        ei,
        Family::ClampedFreeBeam { modes },
        Origin::At(num(0.0)),
    );
    let b = ok(&spec);
    let ev = gen_eig(&b.k, &b.m_qq);
    let roots = clamped_free_roots(modes);
    let mut worst: f64 = 0.0;
    for i in 0..modes {
        let exact = roots[i].powi(4) * ei / (rho_a * len.powi(4));
        worst = worst.max((ev[i] - exact).abs() / exact);
        assert!((b.m_qq[i][i] - 1.0).abs() < 1e-12);
    }
    eprintln!("clamped-free {modes}: worst rel. eigenvalue error {worst:e}");
    assert!(worst < 1e-8, "{worst:e}");
    // Not mean axes: the clamped modes have a first moment about the root.
    assert!(b.phi_bar[0].abs() > 0.1 && b.phi_tilde[0].abs() > 0.1);
}

/// A hub adds a point mass at the origin's station and its rotary inertia to I_o; loads
/// carry their body X and mode values.
#[test]
fn hub_and_loads() {
    let mut spec = beam(
        1.0,
        1.0,
        1.0,
        Family::Polynomial { modes: 3 },
        Origin::At(num(0.25)),
    );
    spec.hub = Some(Hub {
        mass: num(2.0),
        inertia: num(0.5),
        span: sp(),
    });
    spec.loads = vec![
        LoadSpec {
            name: "torque".into(),
            kind: LoadKind::Torque {
                axis: Axis::Z,
                at: None,
            },
            span: sp(),
        },
        LoadSpec {
            name: "push".into(),
            kind: LoadKind::Force {
                dir: ForceDir::BodyY,
                at: name("len"),
                on: None,
            },
            span: sp(),
        },
    ];
    let b = ok(&spec);
    let tol = 1e-13;
    // Line [0,1] about x_o = 1/4 plus 2 kg at X = 0.
    assert!((b.m - 3.0).abs() < tol);
    assert!((b.s_o - 0.25).abs() < tol);
    // ∫(x − ¼)² dx = 1/3 − 1/4 + 1/16, plus the hub inertia.
    assert!((b.i_o - (1.0 / 3.0 - 0.25 + 0.0625 + 0.5)).abs() < tol);
    assert_eq!(b.hub_inertia, 0.5);
    // Φ̄_1 = 1/3 + 2·(1/4)²
    assert!((b.phi_bar[0] - (1.0 / 3.0 + 2.0 / 16.0)).abs() < tol);
    assert_eq!(
        b.loads[0].kind,
        LoadPointKind::Torque {
            axis: Axis::Z,
            at: None
        }
    );
    match &b.loads[1].kind {
        LoadPointKind::Force { dir, x, phi, dphi } => {
            assert_eq!(*dir, ForceDir::BodyY);
            assert!((x - 0.75).abs() < tol);
            assert_eq!(phi, &vec![1.0, 1.0, 1.0]);
            assert_eq!(dphi, &vec![2.0, 3.0, 4.0]);
        }
        k => panic!("{k:?}"),
    }
    assert!((b.tip.0 - 0.75).abs() < tol);
}

/// A mass per length that depends on x and a strain energy with a w'-term (e.g. tension).
#[test]
fn variable_section_and_general_quadratic_form() {
    let mut spec = beam(
        1.0,
        1.0,
        1.0,
        Family::Polynomial { modes: 2 },
        Origin::At(num(0.0)),
    );
    // μ = 1 + x, e = ½ w''² + ½·3·w'² + w·w''
    spec.mass_per_length = bin(BinOp::Add, num(1.0), name("x"));
    spec.strain_energy = bin(
        BinOp::Add,
        bin(BinOp::Add, bending(), mul(mul(num(1.5), dx(1)), dx(1))),
        mul(dx(0), dx(2)),
    );
    let b = ok(&spec);
    let tol = 1e-13;
    assert!((b.m - 1.5).abs() < tol);
    assert!((b.s_o - (0.5 + 1.0 / 3.0)).abs() < tol);
    // K_11 = ∫ (2)² + 3(2x)² + 2·x²·2 dx = 4 + 4 + 4/3
    assert!((b.k[0][0] - (8.0 + 4.0 / 3.0)).abs() < tol, "{}", b.k[0][0]);
    // K_12 = ∫ 2·6x + 3·2x·3x² + (x²·6x + x³·2) dx = 6 + 4.5 + 2
    assert!((b.k[0][1] - 12.5).abs() < tol, "{}", b.k[0][1]);
}

/// Admissible functions that contain a rigid motion make M̂0 singular.
#[test]
fn dependent_admissible_functions_are_rejected() {
    // Polynomials of high degree: the Hilbert-like Gram matrix is numerically singular.
    let spec = beam(
        1.0,
        1.0,
        1.0,
        Family::Polynomial { modes: 14 },
        Origin::At(num(0.0)),
    );
    let e = integrate(&spec, "").unwrap_err();
    assert!(e.to_string().contains("nearly) dependent"), "{e}");
}
