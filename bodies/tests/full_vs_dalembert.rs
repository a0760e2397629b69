//! The generated full nonlinear equations against an independent evaluation of the same
//! mechanics: d'Alembert's principle summed over the beam's quadrature points
//! (`hand::dalembert`, no Lagrangian, no body integrals), at random states, with loads whose
//! generalised forces come from the virtual work of the load point.

use nalgebra::{SMatrix, SVector};
use quasiflex_bodies::hand::dalembert::{self, Point};
use quasiflex_bodies::hand::witness::Rng;
use quasiflex_bodies::{planar_beam, planar_beam_end};
use quasiflex_codegen::body::{BodyIntegrals, LoadPointKind};
use quasiflex_codegen::spec::ForceDir;

fn integrals(file: &str) -> BodyIntegrals {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let src = std::fs::read_to_string(&path).unwrap();
    let spec = quasiflex_codegen::dsl::parse_body(std::path::Path::new(file), &src).unwrap();
    quasiflex_codegen::body::integrate(&spec, &src).unwrap()
}

fn points(b: &BodyIntegrals) -> Vec<Point> {
    b.points
        .iter()
        .map(|p| (p.mass, p.x, p.phi.clone()))
        .collect()
}

/// Generalised forces `Q_j = f · ∂R_P/∂g_j` in inertial coordinates.
fn generalised_forces(b: &BodyIntegrals, g: &[f64], u: &[f64]) -> Vec<f64> {
    let nq = 3 + b.n_modes;
    let mut out = vec![0.0; nq];
    for (lp, &u) in b.loads.iter().zip(u) {
        match &lp.kind {
            LoadPointKind::Torque { at, .. } => {
                out[2] += u;
                // A couple at a station also turns the element: δW = τ (δθ + Σ φ_i' δq_i).
                if let Some((_, dphi)) = at {
                    for (o, d) in out[3..].iter_mut().zip(dphi) {
                        *o += d * u;
                    }
                }
            }
            LoadPointKind::Force { dir, x, phi, .. } => {
                let (s, c) = g[2].sin_cos();
                let f = match dir {
                    ForceDir::InertialX => [u, 0.0],
                    ForceDir::InertialY => [0.0, u],
                    ForceDir::BodyX => [c * u, s * u],
                    ForceDir::BodyY => [-s * u, c * u],
                    ForceDir::BodyZ | ForceDir::InertialZ => unreachable!("out of the plane"),
                };
                // ∂R_P/∂R = I, ∂R_P/∂θ = C E s, ∂R_P/∂q_j = C e_y φ_j (theory §3.2 virtual work).
                let w: f64 = phi.iter().zip(&g[3..]).map(|(a, b)| a * b).sum();
                let mut dr = vec![[1.0, 0.0], [0.0, 1.0], [-s * x - c * w, c * x - s * w]];
                dr.extend(phi.iter().map(|ph| [-s * ph, c * ph]));
                for (o, d) in out.iter_mut().zip(&dr) {
                    *o += f[0] * d[0] + f[1] * d[1];
                }
            }
        }
    }
    out
}

macro_rules! full_check {
    ($m:ident, $file:literal) => {{
        const NQ: usize = $m::NQ;
        let b = integrals($file);
        let pts = points(&b);
        let mut rng = Rng(0xdead_beef_0bad_f00d);
        let mut worst = (0.0f64, 0.0f64);
        for _ in 0..1000 {
            let mut g = vec![rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-3.2, 3.2)];
            g.extend(rng.vector($m::N_MODES, 0.05));
            let gd: Vec<f64> = (0..NQ).map(|k| rng.uniform(-1.0, 1.0) * if k < 3 { 1.5 } else { 0.5 }).collect();
            let gdd = rng.vector(NQ, 3.0);
            let u = rng.vector($m::LOAD_NAMES.len(), 5.0);
            // Inertial coordinates: M(g) g̈ − f(g, ġ, u) against Σ m R̈_P·∂R_P/∂g + Kq − Q.
            let (gv, gdv, gddv) = (
                SVector::<f64, NQ>::from_column_slice(&g),
                SVector::<f64, NQ>::from_column_slice(&gd),
                SVector::<f64, NQ>::from_column_slice(&gdd),
            );
            let mut m = SMatrix::<f64, NQ, NQ>::zeros();
            let mut f = SVector::<f64, NQ>::zeros();
            $m::inertial_full_mass(&gv, &mut m);
            $m::inertial_full_forcing(&gv, &gdv, &u, &mut f);
            let mg = m * gddv;
            let q = generalised_forces(&b, &g, &u);
            let want = dalembert::inertial_residual(&pts, &b.k, &g, &gd, &gdd, &q);
            for k in 0..NQ {
                let scale = (0..NQ).map(|j| (m[(k, j)] * gdd[j]).abs()).sum::<f64>() + f[k].abs() + 1.0;
                let err = (mg[k] - f[k] - want[k]).abs() / scale;
                worst.0 = worst.0.max(err);
                assert!(err < 1e-11, "{} inertial row {k}: {} vs {} ({err:e})", $file, mg[k] - f[k], want[k]);
            }
            // Quasi-coordinates, free body (body loads need the same virtual work in the body
            // frame; covered above through the inertial form): M(q) ẋ − f against (E1)–(E3).
            let (v, vd) = ([gd[0], gd[1], gd[2]], [gdd[0], gdd[1], gdd[2]]);
            let mut y = g.clone();
            y[0] = 0.0;
            let mut x = vec![v[0], v[1], v[2]];
            x.extend(&gd[3..]);
            let mut xd = vec![vd[0], vd[1], vd[2]];
            xd.extend(&gdd[3..]);
            let (yv, xv, xdv) = (
                SVector::<f64, NQ>::from_column_slice(&y),
                SVector::<f64, NQ>::from_column_slice(&x),
                SVector::<f64, NQ>::from_column_slice(&xd),
            );
            $m::full_mass(&yv, &mut m);
            let no_loads = [0.0; $m::LOAD_NAMES.len()];
            $m::full_forcing(&yv, &xv, &no_loads, &mut f);
            let mx = m * xdv;
            let want = dalembert::body_residual(&pts, &b.k, v, vd, &g[3..], &gd[3..], &gdd[3..], &[0.0; NQ]);
            for k in 0..NQ {
                let scale = (0..NQ).map(|j| (m[(k, j)] * xd[j]).abs()).sum::<f64>() + f[k].abs() + 1.0;
                let err = (mx[k] - f[k] - want[k]).abs() / scale;
                worst.1 = worst.1.max(err);
                assert!(err < 1e-11, "{} body row {k}: {} vs {} ({err:e})", $file, mx[k] - f[k], want[k]);
            }
        }
        worst
    }};
}

#[test]
fn full_equations_equal_dalembert_mass_centre_body() {
    let w = full_check!(planar_beam, "planar_beam.body");
    assert!(w.0 < 1e-11 && w.1 < 1e-11, "{w:?}");
}

#[test]
fn full_equations_equal_dalembert_end_origin_body() {
    let w = full_check!(planar_beam_end, "planar_beam_end.body");
    assert!(w.0 < 1e-11 && w.1 < 1e-11, "{w:?}");
}

/// Modal checks on the generated constants: mass-normalised free-free modes and the beam's
/// eigenvalues (βL)⁴ EI/(ρA L⁴) with the roots of cos βL cosh βL = 1.
#[test]
fn generated_modal_constants_match_the_free_free_beam() {
    let roots = [4.7300407449, 7.8532046241, 10.9956078380, 14.1371654913];
    let (l, rho_a, ei): (f64, f64, f64) = (2.0, 2.7, 700.0);
    for i in 0..4 {
        for j in 0..4 {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!(
                (planar_beam::M_QQ[i][j] - want).abs() < 1e-10,
                "M_QQ[{i}][{j}]"
            );
        }
    }
    let k = SMatrix::<f64, 4, 4>::from_fn(|i, j| planar_beam::K[i][j]);
    let mut eig: Vec<f64> = k.symmetric_eigenvalues().iter().copied().collect();
    eig.sort_by(f64::total_cmp);
    for (e, b) in eig.iter().zip(roots) {
        let want = f64::powi(b, 4) * ei / (rho_a * l.powi(4));
        assert!((e - want).abs() / want < 1e-8, "{e} vs {want}");
    }
}
