//! The generated spatial full model against an independent evaluation of the same mechanics:
//! d'Alembert's principle summed over the appendages' quadrature points, the sections' rotary
//! inertia and the hub (`hand::spatial`, no Lagrangian, no body integrals), at random states,
//! with every kind of load; and the first-order matrices against finite-difference Jacobians
//! of the full model about the zero-order motion (theory §4.7).

use nalgebra::{SMatrix, SVector};
use quasiflex_bodies::hand::spatial::{self as witness, Load, MassPoint, RigidPart, RotaryElement};
use quasiflex_bodies::hand::witness::Rng;
use quasiflex_bodies::{spacecraft, spacecraft_offset};
use quasiflex_codegen::body::{SpatialIntegrals, SpatialLoadKind};
use quasiflex_codegen::spec::Declared;

fn integrals(file: &str) -> SpatialIntegrals {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let src = std::fs::read_to_string(&path).unwrap();
    match quasiflex_codegen::dsl::parse_declared(std::path::Path::new(file), &src).unwrap() {
        Declared::Spatial(spec) => quasiflex_codegen::body::integrate_spatial(&spec, &src).unwrap(),
        Declared::Planar(_) => panic!("{file} is planar"),
    }
}

/// The witness body of the same points the generator integrated over.
fn witness_body(b: &SpatialIntegrals) -> witness::SpatialBody {
    let n = b.n_modes;
    let vec_modes = |phi: &[f64]| -> Vec<[f64; 3]> {
        (0..n).map(|k| b.mode_dirs[k].map(|d| d * phi[k])).collect()
    };
    let points = b
        .points
        .iter()
        .map(|p| MassPoint {
            mass: p.mass,
            s0: p.s0,
            modes: vec_modes(&p.phi),
        })
        .collect();
    let rotary = b
        .rotary
        .iter()
        .map(|r| RotaryElement {
            jp: r.jp,
            axis: r.axis,
            psi: r.psi.clone(),
        })
        .collect();
    let rigid = b
        .hub
        .iter()
        .map(|h| RigidPart {
            mass: h.mass,
            center: h.center,
            inertia: h.inertia,
        })
        .collect();
    let loads = b
        .loads
        .iter()
        .map(|l| match &l.kind {
            SpatialLoadKind::Torque { axis } => Load::BodyTorque { axis: *axis },
            SpatialLoadKind::Force {
                inertial,
                dir,
                s0,
                phi,
            } => {
                let modes = vec_modes(phi);
                if *inertial {
                    Load::InertialForce {
                        s0: *s0,
                        modes,
                        dir: *dir,
                    }
                } else {
                    Load::FollowerForce {
                        s0: *s0,
                        modes,
                        dir: *dir,
                    }
                }
            }
            SpatialLoadKind::Gravity { dir } => Load::Gravity { dir: *dir },
        })
        .collect();
    witness::SpatialBody {
        points,
        rotary,
        rigid,
        k: b.k.clone(),
        loads,
    }
}

fn random_state(rng: &mut Rng, n: usize, q_scale: f64) -> (Vec<f64>, Vec<f64>) {
    let mut y: Vec<f64> = (0..7 + n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let norm = y[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
    for v in &mut y[3..7] {
        *v /= norm;
    }
    for v in &mut y[7..] {
        *v *= q_scale;
    }
    let x: Vec<f64> = (0..6 + n).map(|_| rng.uniform(-0.5, 0.5)).collect();
    (y, x)
}

fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

macro_rules! full_vs_witness {
    ($m:ident, $file:expr) => {{
        use $m as m;
        const NY: usize = m::NY;
        const NX: usize = m::NX;
        let b = integrals($file);
        let w = witness_body(&b);
        let mut rng = Rng(0x5ba7_1a1e_0000_0001);
        let (mut worst_m, mut worst_f) = (0.0f64, 0.0f64);
        for _ in 0..50 {
            let (y, x) = random_state(&mut rng, b.n_modes, 0.05);
            let u: Vec<f64> = (0..m::LOAD_NAMES.len())
                .map(|_| rng.uniform(-50.0, 50.0))
                .collect();
            let ys = SVector::<f64, NY>::from_column_slice(&y);
            let xs = SVector::<f64, NX>::from_column_slice(&x);
            let mut mm = SMatrix::<f64, NX, NX>::zeros();
            let mut f = SVector::<f64, NX>::zeros();
            m::full_mass(&ys, &mut mm);
            m::full_forcing(&ys, &xs, &u, &mut f);
            let mw = witness::mass_matrix(&w, &y);
            let fw = witness::forcing(&w, &y, &x, &u);
            // Row-major witness vs nalgebra's column-major.
            let mg: Vec<f64> = (0..NX * NX).map(|k| mm[(k / NX, k % NX)]).collect();
            worst_m = worst_m.max(rel_diff(&mg, &mw));
            worst_f = worst_f.max(rel_diff(f.as_slice(), &fw));
            let mut yd = SVector::<f64, NY>::zeros();
            m::full_kinematics(&ys, &xs, &mut yd);
            assert!(rel_diff(yd.as_slice(), &witness::kinematics(&y, &x)) < 1e-13);
            let e = m::kinetic_energy(&ys, &xs) + m::potential_energy(&ys);
            let ew = witness::energy(&w, &y, &x);
            assert!(
                (e - ew).abs() <= 1e-12 * ew.abs(),
                "{}: energy {e} vs {ew}",
                $file
            );
            let mut mo = SVector::<f64, 6>::zeros();
            m::momentum(&ys, &xs, &mut mo);
            let (pw, hw) = (
                witness::linear_momentum(&w, &y, &x),
                witness::angular_momentum(&w, &y, &x),
            );
            let want: Vec<f64> = pw.iter().chain(hw.iter()).copied().collect();
            assert!(
                rel_diff(mo.as_slice(), &want) < 1e-12,
                "{}: momentum {mo:?} vs {want:?}",
                $file
            );
        }
        eprintln!(
            "{}: max relative |M − M_w| = {worst_m:.1e}, |f − f_w| = {worst_f:.1e}",
            $file
        );
        assert!(
            worst_m < 1e-11 && worst_f < 1e-11,
            "{}: {worst_m:.1e} {worst_f:.1e}",
            $file
        );
    }};
}

/// Full model = 3-D d'Alembert over the same quadrature points, to 1e-11, on the
/// spacecraft and its offset variant (S ≠ 0, Φ̄ ≠ 0, four kinds of load).
#[test]
fn full_model_equals_dalembert() {
    full_vs_witness!(spacecraft, "spacecraft.body");
    full_vs_witness!(spacecraft_offset, "spacecraft_offset.body");
}

/// The J_xy variant (`variants/spacecraft_jxy.body`, not compiled into the registry to keep
/// the build short): its derived full model, evaluated symbolically (the arena's evaluation
/// performs the emitted code's operations), = the d'Alembert witness to 1e-11.
#[test]
fn symbolic_full_model_of_the_jxy_variant_equals_dalembert() {
    let b = integrals("variants/spacecraft_jxy.body");
    assert_eq!(b.hub.as_ref().unwrap().inertia[0][1], 5.0);
    let names: Vec<String> = b.loads.iter().map(|l| l.name.clone()).collect();
    let model = quasiflex_codegen::lagrange::derive_spatial(&b, &names).unwrap();
    let w = witness_body(&b);
    let a = &model.arena;
    let q = &model.quasi;
    let (nx, n) = (q.syms.x.len(), b.n_modes);
    let mut rng = Rng(0x5ba7_1a1e_0000_0002);
    let (mut worst_m, mut worst_f) = (0.0f64, 0.0f64);
    for _ in 0..20 {
        let (y, x) = random_state(&mut rng, n, 0.05);
        let u: Vec<f64> = (0..names.len()).map(|_| rng.uniform(-50.0, 50.0)).collect();
        let mut env = vec![0.0; a.n_syms()];
        for (s, v) in q.syms.y.iter().zip(&y).chain(q.syms.x.iter().zip(&x)) {
            env[s.index()] = *v;
        }
        for (s, v) in model.load_syms.iter().zip(&u) {
            env[s.index()] = *v;
        }
        for c in &model.consts {
            env[c.sym.index()] = c.value;
        }
        let mm = a.eval_many(&q.mass, &env).unwrap();
        let f = a.eval_many(&q.forcing, &env).unwrap();
        worst_m = worst_m.max(rel_diff(&mm, &witness::mass_matrix(&w, &y)));
        worst_f = worst_f.max(rel_diff(&f, &witness::forcing(&w, &y, &x, &u)));
        assert_eq!(mm.len(), nx * nx);
    }
    eprintln!("spacecraft_jxy (symbolic): |M − M_w| = {worst_m:.1e}, |f − f_w| = {worst_f:.1e}");
    assert!(worst_m < 1e-11 && worst_f < 1e-11);
}
