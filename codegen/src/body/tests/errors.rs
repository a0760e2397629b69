//! User errors: each at the span it comes from, all of a file at once.

use super::*;

#[test]
fn negative_mass_is_reported_at_its_span() {
    let mut s = base();
    s.mass_per_length = ScalarExpr::Num(-2.7, span_of("0.0 - 2.7"));
    let msg = err(&s);
    assert!(
        msg.starts_with("bad.body:4:19: error: the mass per length must be positive"),
        "{msg}"
    );
}

#[test]
fn load_off_the_line_is_reported_at_its_station() {
    let mut s = base();
    s.loads = vec![LoadSpec {
        name: "push".into(),
        kind: LoadKind::Force {
            dir: ForceDir::InertialY,
            at: bin(BinOp::Mul, num(3.0), name("len")).with_span(span_of("3.0 * L")),
            on: None,
        },
        span: span_of("load push"),
    }];
    let msg = err(&s);
    assert!(
        msg.starts_with("bad.body:6:37: error: the load station x = 6 is not on the line"),
        "{msg}"
    );
}

#[test]
fn cubic_strain_energy_is_rejected() {
    let mut s = base();
    s.strain_energy = mul(bending(), dx(2)).with_span(span_of("0.5 * ei"));
    let msg = err(&s);
    assert!(
        msg.starts_with("bad.body:7:21: error: strain_energy must be a quadratic form"),
        "{msg}"
    );
    // A cubic term that vanishes on every unit probe (w·w'·w'') is caught by the
    // generic probe.
    s.strain_energy =
        bin(BinOp::Add, bending(), mul(mul(dx(0), dx(1)), dx(2))).with_span(span_of("0.5 * ei"));
    assert!(err(&s).starts_with("bad.body:7:21: error: strain_energy must be a quadratic"));
}

#[test]
fn unknown_parameter_is_reported_at_its_use() {
    let mut s = base();
    s.params.push(param(
        "q",
        mul(
            name("len"),
            ScalarExpr::Name("nope".into(), span_of("nope")),
        ),
    ));
    // A later parameter using the failed one is not reported a second time.
    s.params.push(param("r", mul(name("q"), num(2.0))));
    let e = integrate(&s, SRC).unwrap_err();
    assert_eq!(e.diagnostics.len(), 1);
    let msg = e.to_string();
    assert!(
        msg.starts_with("bad.body:8:19: error: unknown name `nope`"),
        "{msg}"
    );
}

#[test]
fn other_user_errors() {
    let mut s = base();
    s.motion = Motion::Spatial;
    assert!(err(&s).contains("spatial bodies are not supported yet"));
    let mut s = base();
    s.fields[0].direction = Axis::Z;
    assert!(err(&s).contains("along y"));
    let mut s = base();
    s.line.end = num(-1.0);
    assert!(err(&s).contains("smaller to a larger"));
    let mut s = base();
    s.origin = Origin::At(num(5.0));
    assert!(err(&s).contains("origin x = 5 is not on the line"));
    let mut s = base();
    s.mass_per_length = ScalarExpr::Call(Func::Sqrt, vec![num(-1.0)], sp());
    assert!(err(&s).contains("`sqrt` of a negative number (-1)"));
    let mut s = base();
    s.mass_per_length = dx(0);
    assert!(err(&s).contains("only in strain_energy"));
    let mut s = base();
    s.line.end = name("x");
    assert!(err(&s).contains("line coordinate `x` is only available"));
    let mut s = base();
    s.hub = Some(Hub {
        mass: num(-1.0),
        inertia: num(0.0),
        span: sp(),
    });
    assert!(err(&s).contains("hub mass must be positive (it is -1)"));
    for (mass, inertia, words) in [
        (0.0, 0.1, "hub mass must be positive (it is 0)"),
        (1.0, -0.1, "hub inertia must not be negative (it is -0.1)"),
    ] {
        s.hub = Some(Hub {
            mass: num(mass),
            inertia: num(inertia),
            span: sp(),
        });
        assert!(err(&s).contains(words), "{words}");
    }
}

/// Independent problems are reported together, each at its own span.
#[test]
fn independent_errors_are_reported_at_once() {
    let mut s = base();
    s.mass_per_length = ScalarExpr::Num(-2.7, span_of("0.0 - 2.7"));
    s.loads = vec![LoadSpec {
        name: "push".into(),
        kind: LoadKind::Force {
            dir: ForceDir::BodyY,
            at: bin(BinOp::Mul, num(3.0), name("len")).with_span(span_of("3.0 * L")),
            on: None,
        },
        span: span_of("load push"),
    }];
    let e = integrate(&s, SRC).unwrap_err();
    let at: Vec<(usize, usize)> = e
        .diagnostics
        .iter()
        .map(|d| (d.span.line, d.span.column))
        .collect();
    assert_eq!(at, vec![(4, 19), (6, 37)]);
}

impl ScalarExpr {
    fn with_span(self, s: SrcSpan) -> ScalarExpr {
        match self {
            ScalarExpr::Bin(op, a, b, _) => ScalarExpr::Bin(op, a, b, s),
            other => other,
        }
    }
}

/// Numbers in messages: 8 significant digits, no float noise, exponents outside 1e-4..1e8.
#[test]
fn numbers_in_messages_read_well() {
    use super::super::eval::shown;
    let cases = [
        (0.1 + 0.2, "0.3"),
        (-0.0, "0"),
        (2.0, "2"),
        (-2.7, "-2.7"),
        (1.2 * 1.1, "1.32"),
        (-1136.410123456, "-1136.4101"),
        (-0.9983454106873972, "-0.99834541"),
        (123_456_789.0, "123456789"),
        (1e300, "1e300"),
        (1.8446744073709552e19, "1.8446744e19"),
        (-1e-308, "-1e-308"),
        (2.5e-5, "2.5e-5"),
        (f64::INFINITY, "inf"),
        (f64::NAN, "NaN"),
    ];
    for (v, want) in cases {
        assert_eq!(shown(v), want, "{v:e}");
    }
}
