//! Property tests of the symbolic engine over random expression trees: derivatives agree with
//! central finite differences, simplification preserves values, the product and chain rules
//! hold symbolically, and hash-consing shares equal subtrees.

use proptest::prelude::*;
use quasiflex_codegen::expr::{Arena, Fun, Id, Sym};

/// A random expression tree, built into an arena only when a test runs.
#[derive(Clone, Debug)]
enum Tree {
    Num(f64),
    Var(usize),
    Add(Vec<Tree>),
    Mul(Vec<Tree>),
    Pow(Box<Tree>, i32),
    Call(Fun, Box<Tree>),
}

const NVARS: usize = 3;

fn tree() -> impl Strategy<Value = Tree> {
    let leaf = prop_oneof![
        (-3.0f64..3.0).prop_map(|x| Tree::Num((x * 4.0).round() / 4.0)),
        (0..NVARS).prop_map(Tree::Var),
    ];
    leaf.prop_recursive(5, 40, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 2..4).prop_map(Tree::Add),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Tree::Mul),
            (inner.clone(), 2i32..4).prop_map(|(t, k)| Tree::Pow(Box::new(t), k)),
            (
                inner.clone(),
                prop_oneof![
                    Just(Fun::Sin),
                    Just(Fun::Cos),
                    Just(Fun::Sinh),
                    Just(Fun::Cosh)
                ]
            )
                .prop_map(|(t, f)| Tree::Call(f, Box::new(t))),
        ]
    })
}

fn build(a: &mut Arena, vars: &[Sym], t: &Tree) -> Id {
    match t {
        Tree::Num(x) => a.num(*x),
        Tree::Var(i) => a.sym(vars[*i]),
        Tree::Add(ts) => {
            let ids: Vec<Id> = ts.iter().map(|t| build(a, vars, t)).collect();
            a.add(&ids)
        }
        Tree::Mul(ts) => {
            let ids: Vec<Id> = ts.iter().map(|t| build(a, vars, t)).collect();
            a.mul(&ids)
        }
        Tree::Pow(b, k) => {
            let b = build(a, vars, b);
            a.pow(b, *k)
        }
        Tree::Call(f, x) => {
            let x = build(a, vars, x);
            a.call(*f, x)
        }
    }
}

/// Direct recursive evaluation of the tree, without the arena: the independent reference.
fn eval_tree(t: &Tree, env: &[f64]) -> f64 {
    match t {
        Tree::Num(x) => *x,
        Tree::Var(i) => env[*i],
        Tree::Add(ts) => ts.iter().map(|t| eval_tree(t, env)).sum(),
        Tree::Mul(ts) => ts.iter().map(|t| eval_tree(t, env)).product(),
        Tree::Pow(b, k) => eval_tree(b, env).powi(*k),
        Tree::Call(f, x) => f.apply(eval_tree(x, env)),
    }
}

fn setup() -> (Arena, Vec<Sym>) {
    let mut a = Arena::new();
    let vars = (0..NVARS).map(|i| a.symbol(&format!("x{i}"))).collect();
    (a, vars)
}

/// Sum of the absolute numeric coefficients of the expanded expression.
fn coeff_mass(a: &mut Arena, e: Id) -> f64 {
    use quasiflex_codegen::expr::Node;
    let ex = a.expand(e);
    let terms: Vec<Id> = match a.node(ex) {
        Node::Add(xs) => xs.to_vec(),
        _ => vec![ex],
    };
    terms
        .iter()
        .map(|&t| match a.node(t) {
            Node::Const(_) => a.as_const(t).unwrap().abs(),
            Node::Mul(xs) => a.as_const(xs[0]).unwrap_or(1.0).abs(),
            _ => 1.0,
        })
        .sum()
}

/// A symbolic residual vanishes: after expansion nothing is left but float round-off in the
/// coefficients (relative to the size of the expression it was derived from).
fn vanishes(a: &mut Arena, residual: Id, reference: Id) -> bool {
    let r = coeff_mass(a, residual);
    let s = coeff_mass(a, reference);
    r <= 1e-12 * s.max(1.0)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / (1.0 + a.abs().max(b.abs()))
}

fn point() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-1.2f64..1.2, NVARS)
}

proptest! {
    // A fixed seed keeps CI reproducible; failures found locally persist in the regressions file.
    #![proptest_config(ProptestConfig {
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x9e37_79b9),
        ..ProptestConfig::with_cases(400)
    })]

    #[test]
    fn simplification_preserves_value(t in tree(), env in point()) {
        let (mut a, vars) = setup();
        let e = build(&mut a, &vars, &t);
        let reference = eval_tree(&t, &env);
        prop_assume!(reference.is_finite() && reference.abs() < 1e8);
        let v = a.eval(e, &env).unwrap();
        prop_assert!(rel(v, reference) < 1e-12, "{} vs {} for {}", v, reference, a.display(e));
        a.check().unwrap();
    }

    #[test]
    fn expansion_preserves_value(t in tree(), env in point()) {
        let (mut a, vars) = setup();
        let e = build(&mut a, &vars, &t);
        let reference = eval_tree(&t, &env);
        prop_assume!(reference.is_finite() && reference.abs() < 1e6);
        let ex = a.expand(e);
        let v = a.eval(ex, &env).unwrap();
        prop_assert!(rel(v, reference) < 1e-10, "{} vs {}", v, reference);
        a.check().unwrap();
    }

    #[test]
    fn factoring_preserves_value(t in tree(), env in point()) {
        let (mut a, vars) = setup();
        let e = build(&mut a, &vars, &t);
        let ex = a.expand(e);
        let f = a.factor(ex);
        let reference = eval_tree(&t, &env);
        prop_assume!(reference.is_finite() && reference.abs() < 1e6);
        let v = a.eval(f, &env).unwrap();
        let scale = coeff_mass(&mut a, ex).max(1.0) * 1.2f64.powi(12);
        prop_assert!((v - reference).abs() <= 1e-10 * scale.max(reference.abs()), "{} vs {}", v, reference);
        a.check().unwrap();
    }

    #[test]
    fn derivative_matches_central_difference(t in tree(), env in point(), k in 0..NVARS) {
        let (mut a, vars) = setup();
        let e = build(&mut a, &vars, &t);
        let d = a.diff(e, vars[k]);
        let h = 1e-5;
        let mut ep = env.clone();
        ep[k] += h;
        let mut em = env.clone();
        em[k] -= h;
        let (fp, fm) = (eval_tree(&t, &ep), eval_tree(&t, &em));
        let fd = (fp - fm) / (2.0 * h);
        let scale = eval_tree(&t, &env).abs().max(1.0);
        prop_assume!(fp.is_finite() && fm.is_finite() && scale < 1e4);
        let v = a.eval(d, &env).unwrap();
        // Central differences carry O(h^2 f''') truncation; relative 1e-6 of the function's scale.
        prop_assert!((v - fd).abs() <= 1e-6 * scale.max(fd.abs()), "d = {} fd = {} e = {}", v, fd, a.display(e));
    }

    #[test]
    fn product_and_chain_rules_hold_symbolically(t1 in tree(), t2 in tree(), k in 0..NVARS) {
        let (mut a, vars) = setup();
        let f = build(&mut a, &vars, &t1);
        let g = build(&mut a, &vars, &t2);
        let s = vars[k];
        // (f g)' = f' g + f g'
        let fg = a.mul2(f, g);
        let lhs = a.diff(fg, s);
        let df = a.diff(f, s);
        let dg = a.diff(g, s);
        let t_a = a.mul2(df, g);
        let t_b = a.mul2(f, dg);
        let rhs = a.add2(t_a, t_b);
        let diff = a.sub(lhs, rhs);
        prop_assert!(vanishes(&mut a, diff, lhs), "product rule residual {}", a.display(diff));
        // sin(f)' = cos(f) f'
        let sf = a.sin(f);
        let lhs = a.diff(sf, s);
        let cf = a.cos(f);
        let rhs = a.mul2(cf, df);
        let r = a.sub(lhs, rhs);
        prop_assert!(vanishes(&mut a, r, lhs), "chain rule residual {}", a.display(r));
    }

    #[test]
    fn hash_consing_dedups(t in tree()) {
        let (mut a, vars) = setup();
        let e1 = build(&mut a, &vars, &t);
        let n = a.len();
        let e2 = build(&mut a, &vars, &t);
        prop_assert_eq!(e1, e2);
        prop_assert_eq!(a.len(), n, "building the same tree twice creates no node");
        // Shared subtrees are stored once: sin(e)*cos(e) reuses all of e.
        let s = a.sin(e1);
        let c = a.cos(e1);
        let sc = a.mul2(s, c);
        prop_assert!(a.dag_size(&[sc]) <= a.dag_size(&[e1]) + 6);
    }

    #[test]
    fn substitution_then_eval_equals_eval_at_substituted_point(t in tree(), env in point()) {
        let (mut a, vars) = setup();
        let e = build(&mut a, &vars, &t);
        let reference = eval_tree(&t, &env);
        prop_assume!(reference.is_finite() && reference.abs() < 1e8);
        let map = vars.iter().zip(&env).map(|(&s, &x)| (s, a.num(x))).collect();
        let c = a.subs(e, &map);
        let v = a.as_const(c).expect("all symbols substituted by numbers fold to a constant");
        prop_assert!(rel(v, reference) < 1e-12);
    }
}
