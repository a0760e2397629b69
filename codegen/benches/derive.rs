//! Benchmarks of the symbolic engine and the whole generator (`cargo bench -p
//! quasiflex-codegen --bench derive`; figures and machine in `docs/BENCHMARKS.md`).
//!
//! `derive`: for n elastic modes, a fresh `Arena` → kinetic energy of a planar beam in its
//! rotating body frame → Lagrange's equations in quasi-coordinates → mass matrix and forcing read
//! off by differentiation → `RustModule::function` ×3 → `render`. The body integrals are symbols
//! bound to named constants, so the generated code reads `PHI_BAR[i]`, `M_QQ[i][j]`, … like the
//! shipped modules do.
//!
//! `generate_source`: the shipped `.body` files through the public pipeline (parse, quadrature
//! of the integrals, derivation of both forms with the perturbation split, emission);
//! `generate_spacecraft` the same for the spatial spacecraft.
//!
//! Before divan runs, `main` builds every n once, checks the derived equations against theory
//! (S2) and (T3) numerically, and prints the emitted operation count and a per-phase time split.

use divan::Bencher;
use proc_macro2::Literal;
use quasiflex_codegen::emit::{Arg, FnSpec, OpCount, Output, RustModule, Shape};
use quasiflex_codegen::expr::{Arena, Id, Sym};
use quote::quote;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

const MODES: [usize; 7] = [1, 2, 4, 8, 16, 32, 64];

/// Numeric stand-ins for the body integrals: the uniform beam of theory §7.5 (`L = ρA = EI = 1`,
/// origin at the end `x = 0`, `φ_i = x^(i+1)`, i = 1..n), continued to any n. Only their role as
/// named constants matters for the benchmark; nothing is solved with them.
struct Integrals {
    m: f64,
    s_o: f64,
    i_o: f64,
    phi_bar: Vec<f64>,
    phi_tilde: Vec<f64>,
    m_qq: Vec<Vec<f64>>,
    k: Vec<Vec<f64>>,
}

impl Integrals {
    fn uniform_beam(n: usize) -> Self {
        let f = |i: usize| i as f64;
        let idx = 1..=n;
        Integrals {
            m: 1.0,
            s_o: 0.5,
            i_o: 1.0 / 3.0,
            phi_bar: idx.clone().map(|i| 1.0 / f(i + 2)).collect(),
            phi_tilde: idx.clone().map(|i| 1.0 / f(i + 3)).collect(),
            m_qq: idx
                .clone()
                .map(|i| (1..=n).map(|j| 1.0 / f(i + j + 3)).collect())
                .collect(),
            k: idx
                .map(|i| {
                    (1..=n)
                        .map(|j| f(i * (i + 1) * j * (j + 1)) / f(i + j - 1))
                        .collect()
                })
                .collect(),
        }
    }
}

/// Symbols of the integrals (one per distinct value: `M_QQ`, `K` use `i ≤ j`).
struct ConstSyms {
    m: Sym,
    s_o: Sym,
    i_o: Sym,
    phi_bar: Vec<Sym>,
    phi_tilde: Vec<Sym>,
    /// `[i][j]`, symmetric: `m_qq[i][j] == m_qq[j][i]`.
    m_qq: Vec<Vec<Sym>>,
    k: Vec<Vec<Sym>>,
}

/// The state symbols of the quasi-coordinate form.
struct States {
    q: Vec<Sym>,
    /// `x = (Vx, Vy, ω, p)`.
    x: Vec<Sym>,
    /// `ẋ`.
    xd: Vec<Sym>,
    /// Generalised forces `(F_x, F_y, N_z, Q)`, body frame, moment about `o`.
    u: Vec<Sym>,
}

/// What one build produced.
struct Built {
    code: String,
    ops: OpCount,
    phases: Vec<(&'static str, Duration)>,
    /// Kept for the correctness check.
    arena: Arena,
    consts: ConstSyms,
    states: States,
    mass: Vec<Id>,
    forcing: Vec<Id>,
}

fn lit(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

fn dot(a: &mut Arena, xs: &[Id], ys: &[Id]) -> Id {
    let ts: Vec<Id> = xs.iter().zip(ys).map(|(&x, &y)| a.mul2(x, y)).collect();
    a.add(&ts)
}

/// `Σ_ij c_ij x_i y_j`.
fn bilinear(a: &mut Arena, c: &[Vec<Id>], xs: &[Id], ys: &[Id]) -> Id {
    let mut ts = Vec::with_capacity(xs.len() * ys.len());
    for (i, &x) in xs.iter().enumerate() {
        for (j, &y) in ys.iter().enumerate() {
            ts.push(a.mul(&[c[i][j], x, y]));
        }
    }
    a.add(&ts)
}

/// The whole benchmarked pipeline for `n` modes, from a fresh arena to the rendered file.
fn derive_and_emit(n: usize, body: &Integrals) -> Built {
    let mut phases = Vec::with_capacity(8);
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, phases: &mut Vec<(&'static str, Duration)>| {
        let now = Instant::now();
        phases.push((name, now - clock));
        clock = now;
    };
    let nq = 3 + n;
    let mut a = Arena::new();

    // ---- symbols
    let sym_vec = |a: &mut Arena, stem: &str| -> Vec<Sym> {
        (0..n).map(|i| a.symbol(&format!("{stem}_{i}"))).collect()
    };
    let sym_mat = |a: &mut Arena, stem: &str| -> Vec<Vec<Sym>> {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| a.symbol(&format!("{stem}_{}_{}", i.min(j), i.max(j))))
                    .collect()
            })
            .collect()
    };
    let cs = ConstSyms {
        m: a.symbol("m"),
        s_o: a.symbol("s_o"),
        i_o: a.symbol("i_o"),
        phi_bar: sym_vec(&mut a, "phi_bar"),
        phi_tilde: sym_vec(&mut a, "phi_tilde"),
        m_qq: sym_mat(&mut a, "m_qq"),
        k: sym_mat(&mut a, "k"),
    };
    let with_elastic = |a: &mut Arena, rigid: [&str; 3], stem: &str| -> Vec<Sym> {
        let mut v: Vec<Sym> = rigid.iter().map(|s| a.symbol(s)).collect();
        v.extend((0..n).map(|i| a.symbol(&format!("{stem}_{i}"))));
        v
    };
    let st = States {
        q: sym_vec(&mut a, "q"),
        x: with_elastic(&mut a, ["vx", "vy", "omega"], "p"),
        xd: with_elastic(&mut a, ["dvx", "dvy", "domega"], "dp"),
        u: with_elastic(&mut a, ["f_x", "f_y", "n_z"], "qf"),
    };
    let ids = |a: &mut Arena, s: &[Sym]| -> Vec<Id> { s.iter().map(|&s| a.sym(s)).collect() };
    let idm =
        |a: &mut Arena, s: &[Vec<Sym>]| -> Vec<Vec<Id>> { s.iter().map(|r| ids(a, r)).collect() };
    let (m, s_o, i_o) = (a.sym(cs.m), a.sym(cs.s_o), a.sym(cs.i_o));
    let phi_bar = ids(&mut a, &cs.phi_bar);
    let phi_tilde = ids(&mut a, &cs.phi_tilde);
    let m_qq = idm(&mut a, &cs.m_qq);
    let k = idm(&mut a, &cs.k);
    let q = ids(&mut a, &st.q);
    let x = ids(&mut a, &st.x);
    let u = ids(&mut a, &st.u);
    let (vx, vy, omega, p) = (x[0], x[1], x[2], &x[3..]);

    // ---- kinetic and strain energy
    // (T4) with the planar embedding of theory §5.1 (V = (Vx, Vy, 0), ω = ω e_z, Φ = e_y φ,
    // r = X e_x): s̄ = (S_o, Φ̄q, 0), so V·(ω × s̄) = ω (S_o Vy − Vx Φ̄q); VᵀΦ̄p = Vy Φ̄p;
    // J_zz(q) = I_o + qᵀMq (J⁽¹⁾_i has no zz entry, J⁽²⁾_ij = M_ij diag(1, 0, 1));
    // Ĵ(q) = e_z Φ̃ (h_ij = 0). Hence
    //   T = ½m(Vx² + Vy²) + ω(S_o Vy − Vx Φ̄q) + Vy Φ̄p + ½ω²(I_o + qᵀMq) + ω Φ̃p + ½pᵀMp,
    // which is also ½∫|v_P|² dm with v_P = (Vx − ω w, Vy + ω X + ẇ), w = φq.
    let half = a.num(0.5);
    let t = {
        let phib_q = dot(&mut a, &phi_bar, &q);
        let phib_p = dot(&mut a, &phi_bar, p);
        let phit_p = dot(&mut a, &phi_tilde, p);
        let qmq = bilinear(&mut a, &m_qq, &q, &q);
        let pmp = bilinear(&mut a, &m_qq, p, p);
        let vx2 = a.pow(vx, 2);
        let vy2 = a.pow(vy, 2);
        let v2 = a.add2(vx2, vy2);
        let trans = a.mul(&[half, m, v2]);
        let so_vy = a.mul2(s_o, vy);
        let vx_pq = a.mul2(vx, phib_q);
        let cross_in = a.sub(so_vy, vx_pq);
        let cross = a.mul2(omega, cross_in);
        let vy_pp = a.mul2(vy, phib_p);
        let j_zz = a.add2(i_o, qmq);
        let om2 = a.pow(omega, 2);
        let rot = a.mul(&[half, om2, j_zz]);
        let om_pt = a.mul2(omega, phit_p);
        let elastic = a.scaled(0.5, pmp);
        a.add(&[trans, cross, vy_pp, rot, om_pt, elastic])
    };
    let v = {
        let qkq = bilinear(&mut a, &k, &q, &q);
        a.scaled(0.5, qkq)
    };
    lap("energy", &mut phases);
    // The integrals deliver T as a polynomial in the states (lagrange/consts.rs integrates monomials);
    // expand the factored form into the same shape.
    let t = a.expand(t);
    lap("expand", &mut phases);

    // ---- Lagrange's equations in quasi-coordinates, planar (L1)–(L3):
    //   d/dt P_x − ω P_y = F_x,  d/dt P_y + ω P_x = F_y,  d/dt H + Vx P_y − Vy P_x = N_z,
    //   d/dt ∂T/∂p − ∂T/∂q + ∂V/∂q = Q,
    // with P = ∂T/∂V, H = ∂T/∂ω and d/dt by the chain rule over q̇ = p and x → ẋ.
    let mut rates: Vec<(Sym, Id)> = st.q.iter().zip(p).map(|(&s, &r)| (s, r)).collect();
    for (&s, &d) in st.x.iter().zip(&st.xd) {
        let r = a.sym(d);
        rates.push((s, r));
    }
    let mom: Vec<Id> = st.x.iter().map(|&s| a.diff(t, s)).collect();
    let dmom: Vec<Id> = mom.iter().map(|&e| a.time_derivative(e, &rates)).collect();
    let mut rows = Vec::with_capacity(nq);
    {
        let (px, py) = (mom[0], mom[1]);
        let opy = a.mul2(omega, py);
        let opx = a.mul2(omega, px);
        let r0 = a.sub(dmom[0], opy);
        let r1 = a.add2(dmom[1], opx);
        let vxpy = a.mul2(vx, py);
        let vypx = a.mul2(vy, px);
        let vxp = a.sub(vxpy, vypx);
        let r2 = a.add2(dmom[2], vxp);
        for (kk, r) in [r0, r1, r2].into_iter().enumerate() {
            rows.push(a.sub(r, u[kk]));
        }
        for i in 0..n {
            let dtq = a.diff(t, st.q[i]);
            let dvq = a.diff(v, st.q[i]);
            let r = a.add2(dmom[3 + i], dvq);
            let r = a.sub(r, dtq);
            rows.push(a.sub(r, u[3 + i]));
        }
    }
    lap("lagrange", &mut phases);

    // ---- read off M = ∂E/∂ẋ and f = −E|ẋ=0, so that M ẋ = f.
    let mut mass = Vec::with_capacity(nq * nq);
    for &r in &rows {
        for &s in &st.xd {
            mass.push(a.diff(r, s));
        }
    }
    let zero = a.zero();
    let at_rest: BTreeMap<Sym, Id> = st.xd.iter().map(|&s| (s, zero)).collect();
    let forcing: Vec<Id> = a
        .subs_all(&rows, &at_rest)
        .into_iter()
        .map(|r| a.neg(r))
        .collect();
    lap("mass+forcing", &mut phases);

    // ---- emit
    let mut module = RustModule::new(&[format!(
        "Benchmark module: planar beam, {n} modes, quasi-coordinates."
    )]);
    let consts = (|| {
        module.const_scalar("M_TOTAL", body.m, "Mass.")?;
        module.const_scalar("S_O", body.s_o, "First moment about o.")?;
        module.const_scalar("I_O", body.i_o, "Moment of inertia about o.")?;
        module.const_array("PHI_BAR", &body.phi_bar, "∫φ dm.")?;
        module.const_array("PHI_TILDE", &body.phi_tilde, "∫Xφ dm.")?;
        module.const_table("M_QQ", &body.m_qq, "∫φᵀφ dm.")?;
        module.const_table("K", &body.k, "Stiffness.")
    })();
    consts.expect("finite constants");
    module.bind_const(cs.m, quote!(M_TOTAL));
    module.bind_const(cs.s_o, quote!(S_O));
    module.bind_const(cs.i_o, quote!(I_O));
    for i in 0..n {
        let li = lit(i);
        module.bind_const(cs.phi_bar[i], quote!(PHI_BAR[#li]));
        module.bind_const(cs.phi_tilde[i], quote!(PHI_TILDE[#li]));
        for j in i..n {
            let lj = lit(j);
            module.bind_const(cs.m_qq[i][j], quote!(M_QQ[#li][#lj]));
            module.bind_const(cs.k[i][j], quote!(K[#li][#lj]));
        }
    }
    let vec_arg = |name: &str, syms: &[Sym], slice: bool| Arg {
        name: name.into(),
        shape: if slice {
            Shape::Slice(syms.len())
        } else {
            Shape::Vector(syms.len())
        },
        syms: syms.iter().map(|&s| Some(s)).collect(),
    };
    let (q_arg, x_arg, u_arg) = (
        vec_arg("q", &st.q, false),
        vec_arg("x", &st.x, false),
        vec_arg("u", &st.u, true),
    );
    let specs = [
        FnSpec {
            name: "mass_matrix".into(),
            doc: "`M(q) = ∂E/∂ẋ`.".into(),
            args: vec![q_arg.clone()],
            outputs: vec![Output {
                name: "m".into(),
                shape: Shape::Matrix(nq, nq),
                entries: mass.clone(),
            }],
        },
        FnSpec {
            name: "forcing".into(),
            doc: "`f(q, x, u) = −E(q, x, ẋ = 0, u)`.".into(),
            args: vec![q_arg.clone(), x_arg.clone(), u_arg],
            outputs: vec![Output {
                name: "f".into(),
                shape: Shape::Vector(nq),
                entries: forcing.clone(),
            }],
        },
        FnSpec {
            name: "kinetic_energy".into(),
            doc: "`T(q, x)`.".into(),
            args: vec![q_arg, x_arg],
            outputs: vec![Output {
                name: "value".into(),
                shape: Shape::Scalar,
                entries: vec![t],
            }],
        },
    ];
    for spec in &specs {
        module.function(&a, spec).expect("emission");
    }
    lap("function", &mut phases);
    let code = module.render().expect("render");
    lap("render", &mut phases);
    Built {
        code,
        ops: module.total_ops(),
        phases,
        arena: a,
        consts: cs,
        states: st,
        mass,
        forcing,
    }
}

/// Checks the derived `M(q)` against the planar (T3) and `f` against theory (S2) at ẋ = 0, at
/// one pseudo-random state.
fn check(b: &Built, body: &Integrals, n: usize) {
    let (a, cs, st) = (&b.arena, &b.consts, &b.states);
    let mut env = vec![0.0; a.n_syms()];
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    env[cs.m.index()] = body.m;
    env[cs.s_o.index()] = body.s_o;
    env[cs.i_o.index()] = body.i_o;
    for i in 0..n {
        env[cs.phi_bar[i].index()] = body.phi_bar[i];
        env[cs.phi_tilde[i].index()] = body.phi_tilde[i];
        for j in 0..n {
            env[cs.m_qq[i][j].index()] = body.m_qq[i][j];
            env[cs.k[i][j].index()] = body.k[i][j];
        }
    }
    let mut val = |syms: &[Sym]| -> Vec<f64> {
        syms.iter()
            .map(|s| {
                let v = rnd();
                env[s.index()] = v;
                v
            })
            .collect()
    };
    let (q, x, u) = (val(&st.q), val(&st.x), val(&st.u));
    let (vx, vy, om, p) = (x[0], x[1], x[2], &x[3..]);
    let d = |c: &[f64], y: &[f64]| c.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
    let mq: Vec<f64> = body.m_qq.iter().map(|r| d(r, &q)).collect();
    let kq: Vec<f64> = body.k.iter().map(|r| d(r, &q)).collect();
    let (pbq, pbp, qmq, qmp) = (
        d(&body.phi_bar, &q),
        d(&body.phi_bar, p),
        d(&q, &mq),
        d(p, &mq),
    );
    let nq = 3 + n;
    let mut m_ref = vec![0.0; nq * nq];
    m_ref[0] = body.m;
    m_ref[2] = -pbq;
    m_ref[nq + 1] = body.m;
    m_ref[nq + 2] = body.s_o;
    m_ref[2 * nq] = -pbq;
    m_ref[2 * nq + 1] = body.s_o;
    m_ref[2 * nq + 2] = body.i_o + qmq;
    for i in 0..n {
        m_ref[nq + 3 + i] = body.phi_bar[i];
        m_ref[2 * nq + 3 + i] = body.phi_tilde[i];
        m_ref[(3 + i) * nq + 1] = body.phi_bar[i];
        m_ref[(3 + i) * nq + 2] = body.phi_tilde[i];
        for j in 0..n {
            m_ref[(3 + i) * nq + 3 + j] = body.m_qq[i][j];
        }
    }
    // (S2) at ẋ = 0: a_x = −ωVy, a_y = ωVx.
    let mut f_ref = vec![
        u[0] + body.m * om * vy + body.s_o * om * om + 2.0 * om * pbp,
        u[1] - body.m * om * vx + om * om * pbq,
        u[2] - body.s_o * om * vx - om * vy * pbq - 2.0 * om * qmp,
    ];
    for i in 0..n {
        f_ref.push(u[3 + i] - kq[i] + om * om * mq[i] - body.phi_bar[i] * om * vx);
    }
    let got_m = a.eval_many(&b.mass, &env).expect("eval mass");
    let got_f = a.eval_many(&b.forcing, &env).expect("eval forcing");
    for (k, (g, r)) in got_m.iter().zip(&m_ref).enumerate() {
        assert!(
            (g - r).abs() <= 1e-12 * (1.0 + r.abs()),
            "n={n} M[{k}]: {g} vs {r}"
        );
    }
    for (k, (g, r)) in got_f.iter().zip(&f_ref).enumerate() {
        assert!(
            (g - r).abs() <= 1e-9 * (1.0 + r.abs()),
            "n={n} f[{k}]: {g} vs {r}"
        );
    }
}

/// Construction from a fresh arena through the rendered `String`.
#[divan::bench(args = MODES)]
fn derive(bencher: Bencher, n: usize) {
    let body = Integrals::uniform_beam(n);
    bencher.bench(|| derive_and_emit(divan::black_box(n), &body).code);
}

fn bodies_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../bodies")
}

/// Parse + integrals + derivation + emission of one shipped body.
#[divan::bench(args = ["planar_beam.body", "planar_beam_end.body"])]
fn generate_source(bencher: Bencher, file: &str) {
    let path = bodies_dir().join(file);
    let source = std::fs::read_to_string(&path).expect("read body");
    bencher.bench(|| {
        quasiflex_codegen::generate_source(&path, divan::black_box(&source))
            .expect("generate")
            .0
    });
}

/// The real pipeline (`generate_with_modes`: parse, integrals, both forms, the perturbation
/// split, factoring, the structured solves, emission) on `planar_beam.body` with n modes.
#[divan::bench(args = [16, 32, 64], sample_count = 10, sample_size = 1)]
fn generate_planar_beam(bencher: Bencher, n: usize) {
    let path = bodies_dir().join("planar_beam.body");
    let source = std::fs::read_to_string(&path).expect("read body");
    bencher.bench(|| {
        quasiflex_codegen::generate_with_modes(&path, divan::black_box(&source), Some(n))
            .expect("generate")
            .0
    });
}

/// The spacecraft (18 elastic coordinates, spatial): the whole pipeline, whose
/// target is under 1 s. Few samples: one run takes most of a second.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn generate_spacecraft(bencher: Bencher) {
    let path = bodies_dir().join("spacecraft.body");
    let source = std::fs::read_to_string(&path).expect("read body");
    bencher.bench(|| {
        quasiflex_codegen::generate_source(&path, divan::black_box(&source))
            .expect("generate")
            .0
    });
}

fn main() {
    // One build per n outside the timing: correctness, op counts, a rough phase split.
    // Skipped with QF_BENCH_QUIET=1; QF_BENCH_N=16 (or 8,16,32) restricts it to those n, e.g.
    // for `valgrind --tool=callgrind` with a divan filter that matches nothing.
    if std::env::var_os("QF_BENCH_QUIET").is_none() {
        let only: Option<Vec<usize>> = std::env::var("QF_BENCH_N")
            .ok()
            .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect());
        let modes = only.unwrap_or_else(|| MODES.to_vec());
        for n in modes {
            let body = Integrals::uniform_beam(n);
            let b = derive_and_emit(n, &body);
            check(&b, &body, n);
            let split: Vec<String> = b
                .phases
                .iter()
                .map(|(name, d)| format!("{name} {:.2} ms", d.as_secs_f64() * 1e3))
                .collect();
            eprintln!(
                "n={n}: {} ({} nodes, {} bytes); {}",
                b.ops,
                b.arena.len(),
                b.code.len(),
                split.join(", ")
            );
        }
        for file in ["planar_beam.body", "planar_beam_end.body"] {
            let path = bodies_dir().join(file);
            let source = std::fs::read_to_string(&path).expect("read body");
            let (_, ops) = quasiflex_codegen::generate_source(&path, &source).expect("generate");
            eprintln!("{file}: {ops}");
        }
    }
    divan::main();
}
