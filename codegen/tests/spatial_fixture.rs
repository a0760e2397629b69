//! Spatial derivation smoke checks on a spec built in code (until the DSL reads the file).

use quasiflex_codegen::body::integrate_spatial;
use quasiflex_codegen::lagrange::derive_spatial;
use quasiflex_codegen::spec::*;
use std::time::Instant;

fn num(v: f64) -> ScalarExpr {
    ScalarExpr::Num(v, SrcSpan::default())
}
fn name(n: &str) -> ScalarExpr {
    ScalarExpr::Name(n.into(), SrcSpan::default())
}
fn mul(a: ScalarExpr, b: ScalarExpr) -> ScalarExpr {
    ScalarExpr::Bin(BinOp::Mul, Box::new(a), Box::new(b), SrcSpan::default())
}
fn addx(a: ScalarExpr, b: ScalarExpr) -> ScalarExpr {
    ScalarExpr::Bin(BinOp::Add, Box::new(a), Box::new(b), SrcSpan::default())
}
fn d(field: &str, order: u8) -> ScalarExpr {
    ScalarExpr::FieldDeriv {
        field: field.into(),
        order,
        span: SrcSpan::default(),
    }
}

fn field(n: &str, kind: FieldKind, dir: Axis, family: Family) -> FieldSpec {
    FieldSpec {
        name: n.into(),
        direction: dir,
        family,
        span: SrcSpan::default(),
        kind,
    }
}

fn appendage(nm: &str, sign: f64, modes: usize) -> Appendage {
    let v = format!("{nm}_v");
    let w = format!("{nm}_w");
    let t = format!("{nm}_t");
    let se = addx(
        addx(
            mul(num(6000.0), mul(d(&v, 2), d(&v, 2))),
            mul(num(600.0), mul(d(&w, 2), d(&w, 2))),
        ),
        mul(num(450.0), mul(d(&t, 1), d(&t, 1))),
    );
    Appendage {
        name: nm.into(),
        name_span: SrcSpan::default(),
        root: [num(sign), num(0.0), num(0.0)],
        direction: (Axis::X, sign),
        line: LineDomain {
            var: "s".into(),
            start: num(0.0),
            end: num(6.0),
            span: SrcSpan::default(),
        },
        mass_per_length: num(3.0),
        polar_mass_moment: Some(num(0.4)),
        fields: vec![
            field(
                &v,
                FieldKind::Transverse,
                Axis::Y,
                Family::ClampedFreeBeam { modes },
            ),
            field(
                &w,
                FieldKind::Transverse,
                Axis::Z,
                Family::ClampedFreeBeam { modes },
            ),
            field(
                &t,
                FieldKind::Torsion,
                Axis::X,
                Family::ClampedFreeRod { modes: 1 },
            ),
        ],
        strain_energy: se,
        span: SrcSpan::default(),
    }
}

pub fn spacecraft(modes: usize) -> SpatialBodySpec {
    let _ = name;
    let z = || num(0.0);
    SpatialBodySpec {
        name: "Spacecraft".into(),
        name_span: SrcSpan::default(),
        path: "spacecraft.body".into(),
        params: vec![],
        origin: None,
        hub: Some(SpatialHub {
            mass: num(400.0),
            center: [z(), z(), z()],
            inertia: [
                [num(300.0), z(), z()],
                [z(), num(250.0), z()],
                [z(), z(), num(350.0)],
            ],
            span: SrcSpan::default(),
        }),
        appendages: vec![
            appendage("right", 1.0, modes),
            appendage("left", -1.0, modes),
        ],
        loads: vec![LoadSpec {
            name: "slew".into(),
            kind: LoadKind::Torque {
                axis: Axis::Z,
                at: None,
            },
            span: SrcSpan::default(),
        }],
        mode_variants: vec![],
        mode_variants_span: None,
    }
}

#[test]
fn spacecraft_derives() {
    let spec = spacecraft(4);
    let t0 = Instant::now();
    let body = integrate_spatial(&spec, "").unwrap();
    let t1 = Instant::now();
    let model = derive_spatial(&body, &["slew".to_string()]).unwrap();
    let t2 = Instant::now();
    eprintln!(
        "n = {}, integrals {:?}, derivation {:?}, m = {}, consts {}, accel {}, rates {}",
        model.n_modes,
        t1 - t0,
        t2 - t1,
        body.m,
        model.consts.len(),
        model.quasi.first.accel.is_some(),
        model.perturbation_rates.is_some()
    );
    assert_eq!(model.n_modes, 18);
    assert!((body.m - (400.0 + 36.0)).abs() < 1e-9);
}

#[test]
fn spacecraft_emits() {
    let spec = spacecraft(4);
    let body = integrate_spatial(&spec, "").unwrap();
    let model = derive_spatial(&body, &["slew".to_string()]).unwrap();
    let naming = quasiflex_codegen::glue::Naming {
        module: "spacecraft".into(),
        base: "spacecraft".into(),
        type_name: "Spacecraft".into(),
        source: "spacecraft.body".into(),
        stiffened: false,
    };
    let t0 = Instant::now();
    let m = quasiflex_codegen::generate::emit_spatial(&model, &body, &["// test".into()], &naming)
        .unwrap();
    eprintln!(
        "emitted {} bytes in {:?}, ops {:?}",
        m.code.len(),
        t0.elapsed(),
        m.total
    );
    std::fs::write("/tmp/spacecraft_gen.rs", &m.code).unwrap();
}
