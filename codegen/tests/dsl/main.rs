//! The `.body` parser: shipped bodies, expression shapes, one test per error class (position
//! and message), several errors at once, and malformed input that must fail without panicking.

use proptest::prelude::*;
use quasiflex_codegen::dsl::{parse_body, parse_file};
use quasiflex_codegen::spec::{
    Axis, BinOp, BodySpec, Family, ForceDir, Func, LoadKind, Motion, Origin, ScalarExpr,
};
use std::path::Path;

mod errors;
mod spatial;

fn body_path(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../bodies")
        .join(name)
}

/// An expression as a prefix s-expression, spans dropped: `(* 0.5 ei)`.
fn show(e: &ScalarExpr) -> String {
    match e {
        ScalarExpr::Num(v, _) => format!("{v}"),
        ScalarExpr::Name(n, _) => n.clone(),
        ScalarExpr::Neg(a, _) => format!("(- {})", show(a)),
        ScalarExpr::Bin(op, a, b, _) => {
            let op = match op {
                BinOp::Add => "+",
                BinOp::Sub => "-",
                BinOp::Mul => "*",
                BinOp::Div => "/",
            };
            format!("({op} {} {})", show(a), show(b))
        }
        ScalarExpr::Call(f, args, _) => {
            let f = match f {
                Func::Sin => "sin",
                Func::Cos => "cos",
                Func::Sqrt => "sqrt",
                Func::Exp => "exp",
                Func::Powi => "powi",
            };
            let args: Vec<String> = args.iter().map(show).collect();
            format!("({f} {})", args.join(" "))
        }
        ScalarExpr::FieldDeriv { field, order, .. } => match order {
            0 => format!("{field}@"),
            1 => format!("(dx {field})"),
            _ => format!("(dx2 {field})"),
        },
    }
}

fn param(spec: &BodySpec, name: &str) -> String {
    show(&spec.params.iter().find(|p| p.name == name).unwrap().value)
}

#[test]
fn shipped_planar_beam() {
    let (spec, src) = parse_file(&body_path("planar_beam.body")).unwrap();
    assert_eq!(spec.name, "PlanarBeam");
    assert_eq!(&src[spec.name_span.start..spec.name_span.end], "PlanarBeam");
    assert_eq!((spec.name_span.line, spec.name_span.column), (2, 6));
    assert_eq!(spec.motion, Motion::Planar);
    assert_eq!(spec.origin, Origin::MassCenter);
    let names: Vec<&str> = spec.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["L", "rho_a", "ei"]);
    assert_eq!(param(&spec, "L"), "2");
    assert_eq!(param(&spec, "rho_a"), "2.7");
    assert_eq!(param(&spec, "ei"), "700");
    assert_eq!(spec.line.var, "x");
    assert_eq!(show(&spec.line.start), "(/ (- L) 2)");
    assert_eq!(show(&spec.line.end), "(/ L 2)");
    assert_eq!(show(&spec.mass_per_length), "rho_a");
    assert_eq!(spec.fields.len(), 1);
    assert_eq!(spec.fields[0].name, "w");
    assert_eq!(spec.fields[0].direction, Axis::Y);
    assert_eq!(spec.fields[0].family, Family::FreeFreeBeam { modes: 4 });
    assert_eq!(
        show(&spec.strain_energy),
        "(* (* (* 0.5 ei) (dx2 w)) (dx2 w))"
    );
    assert_eq!(spec.hub, None);
    assert_eq!(spec.loads.len(), 2);
    assert_eq!(spec.loads[0].name, "torque");
    match &spec.loads[0].kind {
        LoadKind::Torque { axis, at: Some(at) } => {
            assert_eq!(*axis, Axis::Z);
            assert_eq!(show(at), "0");
        }
        k => panic!("expected a couple at a station, got {k:?}"),
    }
    assert_eq!(spec.loads[1].name, "push");
    match &spec.loads[1].kind {
        LoadKind::Force { dir, at, .. } => {
            assert_eq!(*dir, ForceDir::BodyY);
            assert_eq!(show(at), "(/ L 2)");
        }
        k => panic!("expected a force, got {k:?}"),
    }
    // Spans slice the source and carry 1-based columns.
    let p = &spec.params[1];
    assert_eq!(&src[p.span.start..p.span.end], "rho_a");
    assert_eq!((p.span.line, p.span.column), (6, 11));
    assert_eq!(spec.path, body_path("planar_beam.body"));
}

#[test]
fn shipped_planar_beam_end() {
    let (spec, _) = parse_file(&body_path("planar_beam_end.body")).unwrap();
    assert_eq!(spec.name, "PlanarBeamEnd");
    match &spec.origin {
        Origin::At(e) => assert_eq!(show(e), "0"),
        o => panic!("expected at(..), got {o:?}"),
    }
    assert_eq!(show(&spec.line.start), "0");
    assert_eq!(show(&spec.line.end), "L");
    assert_eq!(spec.fields[0].family, Family::Polynomial { modes: 4 });
    assert_eq!(spec.loads[1].name, "thrust");
    match &spec.loads[1].kind {
        LoadKind::Force { dir, at, .. } => {
            assert_eq!(*dir, ForceDir::InertialY);
            assert_eq!(show(at), "L");
        }
        k => panic!("expected a force, got {k:?}"),
    }
}

/// A small valid body; error tests edit one line of it. Line numbers: 1 `body`, 2 motion,
/// 3 origin, 4 param a, 5 param b, 6 line, 7 mass_per_length, 8 field, 9 strain_energy, 10 `}`.
const T: &str = "body B {
    motion: planar;
    origin: mass_center;
    param a = 1.0;
    param b = 2.0;
    line x in 0.0 .. a;
    mass_per_length = b;
    field w: transverse(y) = free_free_beam(modes = 4);
    strain_energy = b * dx2(w) * dx2(w);
}
";

fn parse(src: &str) -> Result<BodySpec, String> {
    parse_body(Path::new("t.body"), src).map_err(|e| e.to_string())
}

fn edit(from: &str, to: &str) -> String {
    assert!(T.contains(from), "{from:?} not in the template");
    T.replacen(from, to, 1)
}

#[test]
fn template_is_valid() {
    let spec = parse(T).unwrap();
    assert_eq!(show(&spec.strain_energy), "(* (* b (dx2 w)) (dx2 w))");
}

#[test]
fn expressions() {
    let cases = [
        ("a + b * 2", "(+ a (* b 2))"),
        ("a - b - 1", "(- (- a b) 1)"),
        ("a / b * 2", "(* (/ a b) 2)"),
        ("-a * b", "(* (- a) b)"),
        ("a * -b", "(* a (- b))"),
        ("- -a", "(- (- a))"),
        ("-2.5", "(- 2.5)"),
        ("(a + b) * x", "(* (+ a b) x)"),
        ("sqrt(a + b) / cos(x)", "(/ (sqrt (+ a b)) (cos x))"),
        ("exp(sin(x))", "(exp (sin x))"),
        ("powi(a, 3)", "(powi a 3)"),
        ("powi(a + x, -2)", "(powi (+ a x) -2)"),
        ("1e-3 + 2", "(+ 0.001 2)"),
        ("1_000.5", "1000.5"),
    ];
    for (src, want) in cases {
        let body = edit("mass_per_length = b;", &format!("mass_per_length = {src};"));
        let spec = parse(&body).unwrap_or_else(|e| panic!("{src}: {e}"));
        assert_eq!(show(&spec.mass_per_length), want, "{src}");
    }
    // A bare field in strain_energy is the field's value.
    let body = edit("b * dx2(w) * dx2(w)", "w * dx(w) + x");
    let spec = parse(&body).unwrap();
    assert_eq!(show(&spec.strain_energy), "(+ (* w@ (dx w)) x)");
}

#[test]
fn items_optional_and_variants() {
    let body = edit(
        "    strain_energy",
        "    /// rigid hub at the origin\n    hub(inertia = 0.2 * b, mass = 5.0);\n    \
         param c = a / 2.0;\n    load f: force(inertial_x) at x = c;\n    strain_energy",
    )
    .replace("free_free_beam(modes = 4)", "polynomial(degree = 5)");
    let spec = parse(&body).unwrap();
    let hub = spec.hub.as_ref().unwrap();
    assert_eq!(
        (show(&hub.mass), show(&hub.inertia)),
        ("5".into(), "(* 0.2 b)".into())
    );
    assert_eq!(spec.fields[0].family, Family::Polynomial { modes: 4 });
    assert_eq!(spec.motion, Motion::Planar);
    assert_eq!(param(&spec, "c"), "(/ a 2)");
    let body = edit("free_free_beam(modes = 4)", "clamped_free_beam(modes = 64)");
    assert_eq!(
        parse(&body).unwrap().fields[0].family,
        Family::ClampedFreeBeam { modes: 64 }
    );
}

#[test]
fn point_masses_and_variants() {
    let body = edit(
        "    strain_energy",
        "    mass tip: point(mass = 0.5 * b) at x = a;\n    mass mid: point(mass = 0.1) at x = a / 2.0;\n    \
         variants: modes = [1, 2, 8, 16,];\n    strain_energy",
    );
    let spec = parse(&body).unwrap();
    let pm: Vec<(&str, String, String)> = spec
        .point_masses
        .iter()
        .map(|p| (p.name.as_str(), show(&p.mass), show(&p.at)))
        .collect();
    assert_eq!(
        pm,
        [
            ("tip", "(* 0.5 b)".into(), "a".into()),
            ("mid", "0.1".into(), "(/ a 2)".into())
        ]
    );
    assert_eq!(spec.mode_variants, [1, 2, 8, 16]);
    let vs = spec.mode_variants_span.unwrap();
    assert_eq!((vs.line, vs.column), (11, 5));
    assert!(body[vs.start..vs.end].starts_with("variants: modes = [1"));
    assert!(body[vs.start..vs.end].ends_with(']'));
    // Absent items: no point masses, no variants.
    let spec = parse(T).unwrap();
    assert!(spec.point_masses.is_empty() && spec.mode_variants.is_empty());
    assert_eq!(spec.mode_variants_span, None);
}

/// `with_modes` sets every field's count and keeps the rest; the family kind is kept.
#[test]
fn with_modes_replaces_every_fields_count() {
    let body = edit(
        "    strain_energy",
        "    variants: modes = [2];\n    strain_energy",
    );
    let spec = parse(&body).unwrap();
    let v = spec.with_modes(7);
    assert_eq!(v.fields[0].family, Family::FreeFreeBeam { modes: 7 });
    assert_eq!(v.mode_variants, [2]);
    let mut back = v.with_modes(4);
    assert_eq!(back, spec);
    back.fields.push(back.fields[0].clone());
    back.fields[1].family = Family::Polynomial { modes: 3 };
    let two = back.with_modes(9);
    assert_eq!(two.fields[0].family, Family::FreeFreeBeam { modes: 9 });
    assert_eq!(two.fields[1].family, Family::Polynomial { modes: 9 });
    assert_eq!(
        Family::ClampedFreeBeam { modes: 1 }.with_modes(5),
        Family::ClampedFreeBeam { modes: 5 }
    );
}

#[test]
fn doc_comments_and_unicode_columns() {
    // `///` becomes `#[doc]` and is ignored; a non-ASCII comment before the error shifts bytes
    // but not the char column.
    let body = format!(
        "//! file doc\n/// body doc\n{}",
        edit("    param b", "    /* π² */ param b")
    )
    .replace("mass_per_length = b;", "mass_per_length = é;");
    let err = parse_body(Path::new("t.body"), &body).unwrap_err();
    assert_eq!(err.diagnostics.len(), 1, "{err}");
    let d = &err.diagnostics[0];
    assert_eq!((d.span.line, d.span.column), (9, 23));
    assert_eq!(&body[d.span.start..d.span.end], "é");
}

#[test]
fn missing_file_is_an_error_not_a_panic() {
    let e = parse_file(Path::new("/nonexistent/x.body")).unwrap_err();
    assert!(e.diagnostics[0].message.contains("cannot read"), "{e}");
}

#[test]
fn malformed_inputs_fail_cleanly() {
    let deep_parens = format!(
        "body X {{ param a = {}1.0{}; }}",
        "(".repeat(100_000),
        ")".repeat(100_000)
    );
    let deep_neg = format!("body X {{ param a = {}1.0; }}", "-".repeat(100_000));
    let long_sum = format!("body X {{ param a = {}1.0; }}", "1.0 + ".repeat(100_000));
    let nested = format!(
        "body X {{ param a = {}1.0{}; }}",
        "(".repeat(60),
        ")".repeat(60)
    );
    let mut inputs: Vec<String> = [
        "",
        " ",
        "body",
        "body X",
        "body X {",
        "body X }",
        "body X {}",
        "{}",
        "body 1 {}",
        "body X { motion }",
        "body X { motion: }",
        "body X { param }",
        "body X { param a = }",
        "body X { param a = ( }",
        "body X { line x in }",
        "body X { line x in 0.0 .. }",
        "body X { field w: transverse(y) = polynomial(); }",
        "body X { hub(); }",
        "body X { load t: force(body_y) at; }",
        "body X { ; ; ; }",
        "\u{0}\u{1}\u{7f}",
        "body X { param a = \"s\"; }",
        "body X { param a = 'c'; }",
        "body X { param a = 1e999; }",
        "body X { param a = powi(a, 99999999999); }",
        "body X { param a = 0x; }",
        "body X { param a = 1.0; } }",
        "body X { /* unterminated",
        "\u{feff}body X {}",
        "body X { param a = sin(); }",
        "body X { param a = (); }",
        "body X { param a = dx(); }",
        "#",
        "#!",
        "#[",
        "///",
        "body X { /// }",
        "body X { param a = - ; }",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    inputs.extend([deep_parens, deep_neg, long_sum, nested]);
    let t = std::fs::read_to_string(body_path("planar_beam.body")).unwrap();
    // Every prefix of a shipped body (truncated files), on char boundaries.
    inputs.extend(
        t.char_indices()
            .map(|(i, _)| t[..i].to_string())
            .filter(|s| !s.is_empty() && s.len() < t.trim_end().len()),
    );
    for src in &inputs {
        let r = parse_body(Path::new("m.body"), src);
        let e = r.expect_err(src);
        assert!(!e.diagnostics.is_empty());
        let text = e.to_string();
        assert!(text.starts_with("m.body:"), "{text}");
        for d in &e.diagnostics {
            assert!(d.span.start <= d.span.end && d.span.end <= src.len());
            assert!(src.is_char_boundary(d.span.start) && src.is_char_boundary(d.span.end));
            assert!(d.span.line >= 1 && d.span.column >= 1);
        }
    }
}

proptest! {
    // A fixed seed keeps CI reproducible.
    #![proptest_config(proptest::test_runner::Config {
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
        ..proptest::test_runner::Config::default()
    })]
    #[test]
    fn never_panics_on_arbitrary_text(src in "\\PC{0,200}") {
        let _ = parse_body(Path::new("p.body"), &src).map_err(|e| e.to_string());
    }

    #[test]
    fn never_panics_on_mutated_bodies(at in 0usize..400, len in 0usize..20, with in "[(){};:=.,a-z0-9 +*/-]{0,6}") {
        let t = T;
        let a = at.min(t.len());
        let b = (a + len).min(t.len());
        let src = format!("{}{}{}", &t[..a], with, &t[b..]);
        if let Err(e) = parse_body(Path::new("p.body"), &src) {
            let _ = e.to_string();
            for d in &e.diagnostics {
                prop_assert!(d.span.end <= src.len() && d.span.line >= 1 && d.span.column >= 1);
            }
        }
    }
}
