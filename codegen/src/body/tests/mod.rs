//! Closed forms (theory §7.5, uniform beams), frequencies against the beam equations, point
//! masses, and the position of every error; shared builders of specs here.

mod errors;
mod integrals;
mod point_masses;

use super::linalg::cholesky;
use super::{BodyIntegrals, LoadPointKind, integrate};
use crate::modes::{clamped_free_roots, free_free_roots};
use crate::spec::{
    Axis, BinOp, BodySpec, Family, FieldSpec, ForceDir, Func, Hub, LineDomain, LoadKind, LoadSpec,
    Motion, Origin, Param, ScalarExpr, SrcSpan,
};
use std::path::PathBuf;

fn sp() -> SrcSpan {
    SrcSpan::default()
}
fn num(v: f64) -> ScalarExpr {
    ScalarExpr::Num(v, sp())
}
fn name(n: &str) -> ScalarExpr {
    ScalarExpr::Name(n.into(), sp())
}
fn bin(op: BinOp, a: ScalarExpr, b: ScalarExpr) -> ScalarExpr {
    ScalarExpr::Bin(op, Box::new(a), Box::new(b), sp())
}
fn mul(a: ScalarExpr, b: ScalarExpr) -> ScalarExpr {
    bin(BinOp::Mul, a, b)
}
fn dx(order: u8) -> ScalarExpr {
    ScalarExpr::FieldDeriv {
        field: "w".into(),
        order,
        span: sp(),
    }
}
fn param(n: &str, v: ScalarExpr) -> Param {
    Param {
        name: n.into(),
        value: v,
        span: sp(),
    }
}
/// `0.5 * ei * dx2(w) * dx2(w)`
fn bending() -> ScalarExpr {
    mul(mul(mul(num(0.5), name("ei")), dx(2)), dx(2))
}

/// A uniform beam on [0, len]: params len, rho_a, ei; `0.5 ei w''²`.
fn beam(len: f64, rho_a: f64, ei: f64, family: Family, origin: Origin) -> BodySpec {
    BodySpec {
        name: "Beam".into(),
        name_span: sp(),
        path: PathBuf::from("beam.body"),
        motion: Motion::Planar,
        origin,
        params: vec![
            param("len", num(len)),
            param("rho_a", num(rho_a)),
            param("ei", num(ei)),
        ],
        line: LineDomain {
            var: "x".into(),
            start: num(0.0),
            end: name("len"),
            span: sp(),
        },
        mass_per_length: name("rho_a"),
        fields: vec![FieldSpec {
            name: "w".into(),
            direction: Axis::Y,
            family,
            span: sp(),
            kind: Default::default(),
        }],
        strain_energy: bending(),
        hub: None,
        point_masses: vec![],
        loads: vec![],
        mode_variants: vec![],
        mode_variants_span: None,
        orders: crate::spec::Orders::ALL,
        orders_span: None,
        reference: None,
        stiffening: None,
    }
}

fn ok(spec: &BodySpec) -> BodyIntegrals {
    match integrate(spec, "") {
        Ok(b) => b,
        Err(e) => panic!("{e}"),
    }
}

/// Eigenvalues of K v = λ M v (M symmetric positive definite), ascending: Cholesky
/// M = LLᵀ, then cyclic Jacobi on L⁻¹KL⁻ᵀ.
fn gen_eig(k: &[Vec<f64>], m: &[Vec<f64>]) -> Vec<f64> {
    let n = k.len();
    let l = cholesky(m).expect("M positive definite");
    // Y = L⁻¹ K, then C = L⁻¹ Yᵀ (K symmetric).
    let solve = |b: &Vec<Vec<f64>>| {
        let mut y = vec![vec![0.0; n]; n];
        for c in 0..n {
            for r in 0..n {
                let mut s = b[r][c];
                for q in 0..r {
                    s -= l[r][q] * y[q][c];
                }
                y[r][c] = s / l[r][r];
            }
        }
        y
    };
    let y = solve(&k.to_vec());
    let yt: Vec<Vec<f64>> = (0..n).map(|r| (0..n).map(|c| y[c][r]).collect()).collect();
    let mut a = solve(&yt);
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for r in 0..n {
                    let (arp, arq) = (a[r][p], a[r][q]);
                    a[r][p] = c * arp - s * arq;
                    a[r][q] = s * arp + c * arq;
                }
                for r in 0..n {
                    let (apr, aqr) = (a[p][r], a[q][r]);
                    a[p][r] = c * apr - s * aqr;
                    a[q][r] = s * apr + c * aqr;
                }
            }
        }
    }
    let mut ev: Vec<f64> = (0..n).map(|i| a[i][i]).collect();
    ev.sort_by(f64::total_cmp);
    ev
}

/// Error tests: a file whose spans the specs below borrow.
const SRC: &str = "body Bad {\n    motion: planar;\n    param L = 2.0;\n    param rho_a = 0.0 - 2.7;\n    line x in 0.0 .. L;\n    load push: force(body_y) at x = 3.0 * L;\n    strain_energy = 0.5 * ei * dx2(w) * dx2(w) * dx2(w);\n    param q = L * nope;\n}\n";

/// The span of the first occurrence of `needle` in `SRC`.
fn span_of(needle: &str) -> SrcSpan {
    let start = SRC.find(needle).expect("needle in SRC");
    let before = &SRC[..start];
    let line = before.matches('\n').count() + 1;
    let column = start - before.rfind('\n').map_or(0, |p| p + 1) + 1;
    SrcSpan {
        start,
        end: start + needle.len(),
        line,
        column,
    }
}

fn err(spec: &BodySpec) -> String {
    match integrate(spec, SRC) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn base() -> BodySpec {
    let mut s = beam(
        2.0,
        2.7,
        700.0,
        Family::FreeFreeBeam { modes: 4 },
        Origin::MassCenter,
    );
    s.path = PathBuf::from("bad.body");
    s
}
