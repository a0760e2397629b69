//! theory §4.2's central point, made a test. The first-order equations cannot be had from T1
//! and V1 with q0 = p0 = 0 substituted first: the elastic rows then vanish altogether, losing
//! the modal mass, the stiffness K and the centrifugal softening θ̇0²M. Keeping q0 and p0
//! symbolic until after differentiation (theory §4.7 rule 2) recovers exactly what the
//! generator's directional derivative of the full equations gives.

use quasiflex_codegen::expr::{Arena, Id, Sym};
use std::collections::BTreeMap;
use std::path::Path;

fn model() -> quasiflex_codegen::lagrange::PlanarModel {
    let rel = "bodies/planar_beam_end.body";
    let src = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel))
        .unwrap();
    let spec = quasiflex_codegen::dsl::parse_body(Path::new(rel), &src).unwrap();
    let body = quasiflex_codegen::body::integrate(&spec, &src).unwrap();
    let names: Vec<String> = body.loads.iter().map(|l| l.name.clone()).collect();
    quasiflex_codegen::lagrange::derive_planar(&body, &names).unwrap()
}

fn renamed(a: &mut Arena, s: Sym, order: &str) -> Sym {
    let base = a.sym_name(s).to_string();
    let name = match base.split_once('_') {
        Some((stem, idx)) => format!("{stem}{order}_{idx}"),
        None => format!("{base}{order}"),
    };
    a.symbol(&name)
}

#[test]
fn t1_v1_with_q0_p0_zero_lose_the_elastic_rows_and_rule_2_recovers_them() {
    let mut m = model();
    let n = m.n_modes;
    let q = m.quasi.clone();
    let (s, z, f) = (&q.syms, &q.zero.syms, &q.first.syms);
    let a = &mut m.arena;

    // Naive: L1 = T1 − V1 as expanded with q0 = p0 = 0 (theory (P3)b). Its elastic rows
    // d/dt ∂L1/∂p0 − ∂L1/∂q0 are identically zero: there is no q0, p0 left to differentiate by.
    let l1 = a.sub(m.energies.t[1], m.energies.v[1]);
    for i in 0..n {
        let p0 = renamed(a, s.x[3 + i], "0");
        let q0 = renamed(a, s.y[3 + i], "0");
        let dp = a.diff(l1, p0);
        let dq = a.diff(l1, q0);
        assert!(
            a.is_zero(dp) && a.is_zero(dq),
            "the naive elastic row has terms"
        );
    }

    // Rule 2: the same expansion with q0, p0 symbolic.
    let eps = a.symbol("eps_rule2");
    let e = a.sym(eps);
    let mut map = BTreeMap::new();
    let mut rates: Vec<(Sym, Id)> = Vec::new();
    let mut zero_el = BTreeMap::new();
    // Each varied symbol: (full symbol, zero-order symbol, its rate, first-order symbol, its
    // rate). Positions: rates are the velocities (q̇ = p; the rigid positions do not enter T).
    let mut vars = Vec::new();
    for k in 0..s.y.len() {
        let (z0, dz0) = if k < 3 {
            (z.y[k], z.x[k])
        } else {
            (renamed(a, s.y[k], "0"), renamed(a, s.x[k], "0"))
        };
        vars.push((s.y[k], z0, dz0, f.y[k], f.x[k], k >= 3));
    }
    for k in 0..s.x.len() {
        let (z0, dz0) = if k < 3 {
            (z.x[k], z.xd[k])
        } else {
            (renamed(a, s.x[k], "0"), renamed(a, s.xd[k], "0"))
        };
        vars.push((s.x[k], z0, dz0, f.x[k], f.xd[k], k >= 3));
    }
    for (sym, z0, dz0, f1, df1, elastic) in vars {
        let (ze, fe) = (a.sym(z0), a.sym(f1));
        let pert = a.mul2(e, fe);
        map.insert(sym, a.add2(ze, pert));
        let (dze, dfe) = (a.sym(dz0), a.sym(df1));
        rates.push((z0, dze));
        rates.push((f1, dfe));
        if elastic {
            let zero = a.zero();
            zero_el.insert(z0, zero);
            zero_el.insert(dz0, zero);
        }
    }
    let at0 = BTreeMap::from([(eps, a.zero())]);
    let first = |a: &mut Arena, g: Id| {
        let ge = a.subs(g, &map);
        let d = a.diff(ge, eps);
        a.subs(d, &at0)
    };
    let t1 = first(a, q.kinetic_energy);
    let v1 = first(a, m.potential);
    for i in 0..n {
        let (p0, q0) = (renamed(a, s.x[3 + i], "0"), renamed(a, s.y[3 + i], "0"));
        let dtp = a.diff(t1, p0);
        let ddt = a.time_derivative(dtp, &rates);
        let dtq = a.diff(t1, q0);
        let dvq = a.diff(v1, q0);
        let row = a.add2(ddt, dvq);
        let row = a.sub(row, dtq);
        let rule2 = a.subs(row, &zero_el);
        // The generator's row with the loads switched off.
        let u0: BTreeMap<Sym, Id> = m.load_syms.iter().map(|&u| (u, a.zero())).collect();
        let generated = a.subs(q.first.residual[3 + i], &u0);
        let diff = a.sub(rule2, generated);
        let diff = a.expand(diff);
        // Numerically zero at a random point (coefficients may differ by round-off only).
        let env: Vec<f64> = (0..a.n_syms())
            .map(|k| ((k * 7919) % 1000) as f64 / 500.0 - 1.0)
            .collect();
        let mut env = env;
        for c in &m.consts {
            env[c.sym.index()] = c.value;
        }
        let v = a.eval(diff, &env).unwrap();
        let scale = a.eval(generated, &env).unwrap().abs() + 1.0;
        assert!(
            v.abs() < 1e-12 * scale,
            "rule 2 and the directional derivative differ in row {i}: {v}"
        );
    }
}

#[test]
fn generated_first_order_stiffness_carries_k_minus_centrifugal_softening() {
    // Quasi-coordinates, end-origin body: the (q, q) block of ∂E1/∂y1 is K − ω0² M (theory §5.5).
    let m = model();
    let n = m.n_modes;
    let a = &m.arena;
    let mut env = vec![0.0; a.n_syms()];
    for c in &m.consts {
        env[c.sym.index()] = c.value;
    }
    let omega0 = 1.7;
    env[m.quasi.zero.syms.x[2].index()] = omega0;
    let k = a.eval_many(&m.quasi.first.stiffness, &env).unwrap();
    let nq = 3 + n;
    let val = |name: &str| {
        m.consts
            .iter()
            .find(|c| a.sym_name(c.sym) == name)
            .map_or(0.0, |c| c.value)
    };
    for i in 0..n {
        for j in 0..n {
            let (lo, hi) = (i.min(j), i.max(j));
            let want =
                val(&format!("K_{lo}_{hi}")) - omega0 * omega0 * val(&format!("M_QQ_{lo}_{hi}"));
            let got = k[(3 + i) * nq + 3 + j];
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "({i},{j}): {got} vs {want}"
            );
        }
    }
}
