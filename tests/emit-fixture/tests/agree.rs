//! The compiled emitted function agrees with the symbolic evaluator on 1000 random inputs.
use nalgebra::SVector;
use quasiflex_codegen::expr::{Arena, Id, Node};
use quasiflex_codegen::samples::{N_INPUTS, N_OUTPUTS, sample_expressions};
use std::collections::HashMap;

/// The magnitude against which a rounding difference is measured: the value with every sum
/// taken over absolute values (so a result that cancels is judged by the size of what
/// cancelled, not by the tiny remainder).
fn magnitudes(a: &Arena, roots: &[Id], env: &[f64]) -> Vec<f64> {
    let mut v: HashMap<Id, f64> = HashMap::new();
    for id in a.reachable(roots) {
        let x = match a.node(id) {
            Node::Const(_) | Node::Sym(_) => a.eval(id, env).unwrap().abs(),
            Node::Add(xs) => xs.iter().map(|x| v[x]).sum(),
            Node::Mul(xs) => xs.iter().map(|x| v[x]).product(),
            Node::Pow(b, k) => v[b].powi(*k),
            // Arguments of functions: the function's own value, bounded by its argument's size.
            Node::Call(..) => a
                .eval(id, env)
                .unwrap()
                .abs()
                .max(v[&a.node(id).children()[0]]),
        };
        v.insert(id, x);
    }
    roots.iter().map(|r| v[r]).collect()
}

#[test]
fn compiled_samples_agree_with_eval() {
    let (arena, syms, outs) = sample_expressions();
    let mut state = 0x1234_5678_u64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.4 - 1.2
    };
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let x: SVector<f64, N_INPUTS> = SVector::from_fn(|_, _| uniform());
        let mut env = vec![0.0; arena.n_syms()];
        for (k, s) in syms.iter().enumerate() {
            env[s.index()] = x[k];
        }
        let want = arena.eval_many(&outs, &env).unwrap();
        let mag = magnitudes(&arena, &outs, &env);
        let mut got = SVector::<f64, N_OUTPUTS>::zeros();
        quasiflex_emit_fixture::samples(&x, &mut got);
        for k in 0..N_OUTPUTS {
            let err = (got[k] - want[k]).abs() / mag[k].max(f64::MIN_POSITIVE);
            worst = worst.max(err);
            assert!(
                err <= 1e-13,
                "output {k}: compiled {} vs eval {} (error {err:e} of magnitude {})",
                got[k],
                want[k],
                mag[k]
            );
        }
    }
    assert!(worst.is_finite());
}

#[test]
fn emission_is_deterministic() {
    let a = quasiflex_codegen::samples::emit_samples().unwrap();
    let b = quasiflex_codegen::samples::emit_samples().unwrap();
    assert_eq!(a, b);
}
