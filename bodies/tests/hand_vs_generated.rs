//! Three witnesses of the paper's planar example: the generated equations (compiled, and the
//! generator's symbolic result for other mode counts), the hand-derived equations of THEORY 5
//! (`hand::planar_beam`) and, in `check`, the equations as printed. Here: generated = hand, to
//! 1e-12 relative to the size of the terms, at 1000 random states, with loads.

use nalgebra::{SMatrix, SVector};
use quasiflex_bodies::hand::{self, FirstOrder, PlanarBeamData, PlanarLoads, Term, ZeroOrder};
use quasiflex_bodies::{planar_beam, planar_beam_end};
use quasiflex_codegen::body::{BodyIntegrals, LoadPointKind};
use quasiflex_codegen::spec::ForceDir;

/// A small deterministic generator (xorshift), uniform in [lo, hi).
struct Rng(u64);
impl Rng {
    fn u(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn v(&mut self, n: usize, s: f64) -> Vec<f64> {
        (0..n).map(|_| self.u(-s, s)).collect()
    }
}

struct Sample {
    z: ZeroOrder,
    f: FirstOrder,
    r1: [f64; 2],
    dr1: [f64; 2],
    u: Vec<f64>,
}

fn sample(rng: &mut Rng, n: usize, n_loads: usize) -> Sample {
    let z = ZeroOrder {
        theta: rng.u(-3.2, 3.2),
        dtheta: rng.u(-2.0, 2.0),
        ddtheta: rng.u(-3.0, 3.0),
        ddrx: rng.u(-3.0, 3.0),
        ddry: rng.u(-3.0, 3.0),
    };
    let f = FirstOrder {
        theta: rng.u(-0.1, 0.1),
        dtheta: rng.u(-0.3, 0.3),
        ddtheta: rng.u(-1.0, 1.0),
        ddrx: rng.u(-1.0, 1.0),
        ddry: rng.u(-1.0, 1.0),
        q: rng.v(n, 0.05),
        dq: rng.v(n, 0.5),
        ddq: rng.v(n, 5.0),
    };
    Sample {
        z,
        f,
        r1: [rng.u(-0.1, 0.1), rng.u(-0.1, 0.1)],
        dr1: [rng.u(-0.3, 0.3), rng.u(-0.3, 0.3)],
        u: rng.v(n_loads, 5.0),
    }
}

/// THEORY 5.4's generalised loads of the declared loads (written here from their definitions,
/// not from the generator): torque about z; follower force along body y; force of fixed
/// inertial direction (M̄_o0 = x_P f∥, M̃_o0 = φ_P f∥, Q̄ = φ_Pᵀ f∥).
fn hand_loads(body: &BodyIntegrals, s: &Sample) -> PlanarLoads {
    let n = body.n_modes;
    let mut l = PlanarLoads::zero(n);
    let (sn, cs) = s.z.theta.sin_cos();
    for (lp, &u) in body.loads.iter().zip(&s.u) {
        match &lp.kind {
            LoadPointKind::Torque(_) => l.mo0 += u,
            LoadPointKind::Force { dir, x, phi, .. } => {
                let (fx, fy) = match dir {
                    ForceDir::InertialX => (u, 0.0),
                    ForceDir::InertialY => (0.0, u),
                    ForceDir::BodyX => (cs * u, sn * u),
                    ForceDir::BodyY => (-sn * u, cs * u),
                };
                l.fx0 += fx;
                l.fy0 += fy;
                match dir {
                    ForceDir::InertialX | ForceDir::InertialY => {
                        let f_par = cs * fx + sn * fy;
                        let f_perp = -sn * fx + cs * fy;
                        l.mo0 += x * f_perp;
                        l.mbar_o0 += x * f_par;
                        for i in 0..n {
                            l.q0[i] += phi[i] * f_perp;
                            l.mtilde_o0[i] += phi[i] * f_par;
                            l.qbar[i] += phi[i] * f_par;
                        }
                    }
                    ForceDir::BodyX | ForceDir::BodyY => {
                        // The force turns with θ: first-order inertial components.
                        l.fx1 += -fy * s.f.theta;
                        l.fy1 += fx * s.f.theta;
                        let (fbx, fby) = if *dir == ForceDir::BodyX {
                            (u, 0.0)
                        } else {
                            (0.0, u)
                        };
                        l.mo0 += x * fby;
                        for i in 0..n {
                            l.q0[i] += phi[i] * fby;
                            // Lever-arm change of a body-x force: M_o = −w_P f_bx.
                            l.mtilde_o0[i] += phi[i] * fbx;
                        }
                    }
                }
            }
        }
    }
    l
}

fn data_of(body: &BodyIntegrals) -> PlanarBeamData {
    PlanarBeamData {
        m: body.m,
        s_o: body.s_o,
        i_o: body.i_o,
        phi_bar: body.phi_bar.clone(),
        phi_tilde: body.phi_tilde.clone(),
        m_qq: body.m_qq.clone(),
        k: body.k.clone(),
    }
}

/// Hand rows (17)–(19) and (20)–(23) as term lists.
fn hand_rows(d: &PlanarBeamData, s: &Sample, l: &PlanarLoads) -> (Vec<Vec<Term>>, Vec<Vec<Term>>) {
    let zero = vec![
        hand::planar_beam::eq17(d, &s.z, l),
        hand::planar_beam::eq18(d, &s.z, l),
        hand::planar_beam::eq19(d, &s.z, l),
    ];
    let mut first = vec![
        hand::planar_beam::eq20(d, &s.z, &s.f, l),
        hand::planar_beam::eq21(d, &s.z, &s.f, l),
        hand::planar_beam::eq22(d, &s.z, &s.f, l),
    ];
    first.extend(hand::planar_beam::eq23(d, &s.z, &s.f, l));
    (zero, first)
}

fn compare(what: &str, got: f64, terms: &[Term]) -> f64 {
    let want = hand::residual(terms);
    let scale: f64 = terms.iter().map(|t| t.value.abs()).sum::<f64>().max(1e-300);
    let err = (got - want).abs() / scale;
    assert!(
        err <= 1e-12,
        "{what}: generated {got} vs hand {want} (relative {err:e}); terms {terms:?}"
    );
    err
}

fn load_body(file: &str, modes: Option<usize>) -> (BodyIntegrals, String) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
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
        let d = data_of(&body);
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut worst = 0.0f64;
        for _ in 0..1000 {
            let s = sample(&mut rng, $m::N_MODES, $m::LOAD_NAMES.len());
            let l = hand_loads(&body, &s);
            let (hz, hf) = hand_rows(&d, &s, &l);
            let g0 = SVector::<f64, 3>::new(0.3, -0.2, s.z.theta);
            let gd0 = SVector::<f64, 3>::new(0.7, -0.4, s.z.dtheta);
            let gdd0 = SVector::<f64, 3>::new(s.z.ddrx, s.z.ddry, s.z.ddtheta);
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
            let mut g1 = SVector::<f64, NQ>::zeros();
            let mut gd1 = SVector::<f64, NQ>::zeros();
            let mut gdd1 = SVector::<f64, NQ>::zeros();
            g1[0] = s.r1[0];
            g1[1] = s.r1[1];
            g1[2] = s.f.theta;
            gd1[0] = s.dr1[0];
            gd1[1] = s.dr1[1];
            gd1[2] = s.f.dtheta;
            gdd1[0] = s.f.ddrx;
            gdd1[1] = s.f.ddry;
            gdd1[2] = s.f.ddtheta;
            for i in 0..$m::N_MODES {
                g1[3 + i] = s.f.q[i];
                gd1[3 + i] = s.f.dq[i];
                gdd1[3 + i] = s.f.ddq[i];
            }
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
            let a = &model.arena;
            let d = data_of(&body);
            let mut rng = Rng(0x2545_f491_4f6c_dd1d ^ n as u64);
            let nq = 3 + n;
            let form = &model.inertial;
            let (zs, fs) = (&form.zero.syms, &form.first.syms);
            for _ in 0..300 {
                let s = sample(&mut rng, n, names.len());
                let l = hand_loads(&body, &s);
                let (hz, hf) = hand_rows(&d, &s, &l);
                let mut env = vec![0.0; a.n_syms()];
                for c in &model.consts {
                    env[c.sym.index()] = c.value;
                }
                for (k, &u) in s.u.iter().enumerate() {
                    env[model.load_syms[k].index()] = u;
                }
                let z = [
                    (0.3, 0.7, s.z.ddrx),
                    (-0.2, -0.4, s.z.ddry),
                    (s.z.theta, s.z.dtheta, s.z.ddtheta),
                ];
                for k in 0..3 {
                    env[zs.y[k].index()] = z[k].0;
                    env[zs.x[k].index()] = z[k].1;
                    env[zs.xd[k].index()] = z[k].2;
                }
                let mut y1 = vec![s.r1[0], s.r1[1], s.f.theta];
                y1.extend(&s.f.q);
                let mut x1 = vec![s.dr1[0], s.dr1[1], s.f.dtheta];
                x1.extend(&s.f.dq);
                let mut xd1 = vec![s.f.ddrx, s.f.ddry, s.f.ddtheta];
                xd1.extend(&s.f.ddq);
                for k in 0..nq {
                    env[fs.y[k].index()] = y1[k];
                    env[fs.x[k].index()] = x1[k];
                    env[fs.xd[k].index()] = xd1[k];
                }
                // Zero order: the zero-order rows are the full rows at q = 0 (M0 ẍ0 − f0).
                let zm = a.eval_many(&form.zero.mass, &env).unwrap();
                let zf = a.eval_many(&form.zero.forcing, &env).unwrap();
                for r in 0..3 {
                    let v: f64 = (0..3).map(|c| zm[r * 3 + c] * z[c].2).sum::<f64>() - zf[r];
                    compare(&format!("{file} n={n} eq{}", 17 + r), v, &hz[r]);
                }
                let res = a.eval_many(&form.first.residual, &env).unwrap();
                let force = a.eval_many(&form.first.forcing, &env).unwrap();
                for r in 0..nq {
                    compare(
                        &format!("{file} n={n} eq{}", 20 + r.min(3)),
                        res[r] - force[r],
                        &hf[r],
                    );
                }
            }
        }
    }
}
