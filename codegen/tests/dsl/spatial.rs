//! Spatial bodies: a spacecraft-like body parsed into its spec, and the spatial refusals.

use super::show;
use quasiflex_codegen::dsl::{parse_body, parse_declared};
use quasiflex_codegen::spec::{
    Axis, Declared, Family, FieldKind, ForceDir, LoadKind, SpatialBodySpec,
};
use std::path::Path;

/// Two appendages along ±x with bending along y and z, torsion and axial fields; a hub with a
/// full tensor; the three spatial loads; the origin off the hub's centre. Line numbers are
/// asserted below.
pub(super) const CRAFT: &str = "// A spacecraft-like body.
body Craft {
    motion: spatial;
    origin: at([1.0, 0.0, 0.0]);
    param L = 6.0;
    param rho_a = 3.0;
    hub(mass = 400.0, center = [0.0, 0.0, 0.0],
        inertia = [[300.0, 5.0, 0.0], [5.0, 250.0, 0.0], [0.0, 0.0, 350.0]]);
    appendage right {
        root = [1.0, 0.0, 0.0];
        direction = x;
        line s in 0.0 .. L;
        mass_per_length = rho_a * (1.0 - 0.1 * s / L);
        polar_mass_moment = 0.4;
        field v: transverse(y) = clamped_free_beam(modes = 4);
        field w: transverse(z) = clamped_free_beam(modes = 3);
        field phi: torsion = clamped_free_rod(modes = 1);
        field u: axial = clamped_free_rod(modes = 2);
        strain_energy = 0.5 * 12000.0 * dx2(v) * dx2(v) + 0.5 * 1200.0 * dx2(w) * dx2(w)
            + 0.5 * 900.0 * dx(phi) * dx(phi) + 0.5 * 1.0e6 * dx(u) * dx(u);
    }
    appendage left {
        direction = -x;
        root = [-1.0, 0.0, 0.0];
        line r in 0.0 .. L;
        mass_per_length = rho_a;
        field vl: transverse(y) = polynomial(degree = 3);
        strain_energy = 0.5 * 12000.0 * dx2(vl) * dx2(vl) + vl * r;
    }
    load slew: torque(z);
    load push: force(body_z) at right(s = L);
    load drag: force(inertial_x) at left(r = L / 2.0);
    load g: gravity(inertial_z);
    variants: modes = [1, 2];
}
";

fn spatial(src: &str) -> SpatialBodySpec {
    match parse_declared(Path::new("c.body"), src) {
        Ok(Declared::Spatial(s)) => s,
        Ok(Declared::Planar(_)) => panic!("parsed as planar"),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn spacecraft_spec() {
    let s = spatial(CRAFT);
    assert_eq!(s.name, "Craft");
    assert_eq!((s.name_span.line, s.name_span.column), (2, 6));
    assert_eq!(s.path, Path::new("c.body"));
    let origin: Vec<String> = s.origin.as_ref().unwrap().iter().map(show).collect();
    assert_eq!(origin, ["1", "0", "0"]);
    let names: Vec<(&str, String)> = s
        .params
        .iter()
        .map(|p| (p.name.as_str(), show(&p.value)))
        .collect();
    assert_eq!(names, [("L", "6".into()), ("rho_a", "3".into())]);

    let hub = s.hub.as_ref().unwrap();
    assert_eq!(show(&hub.mass), "400");
    assert_eq!(
        hub.center.iter().map(show).collect::<Vec<_>>(),
        ["0", "0", "0"]
    );
    let t: Vec<Vec<String>> = hub
        .inertia
        .iter()
        .map(|r| r.iter().map(show).collect())
        .collect();
    assert_eq!(t, [["300", "5", "0"], ["5", "250", "0"], ["0", "0", "350"]]);
    assert_eq!((hub.span.line, hub.span.column), (7, 5));
    assert!(CRAFT[hub.span.start..hub.span.end].ends_with("350.0]])"));

    assert_eq!(s.appendages.len(), 2);
    let r = &s.appendages[0];
    assert_eq!(r.name, "right");
    assert_eq!((r.name_span.line, r.name_span.column), (9, 15));
    assert!(CRAFT[r.span.start..r.span.end].starts_with("appendage right {"));
    assert!(CRAFT[r.span.start..r.span.end].ends_with('}'));
    assert_eq!(r.root.iter().map(show).collect::<Vec<_>>(), ["1", "0", "0"]);
    assert_eq!(r.direction, (Axis::X, 1.0));
    assert_eq!(
        (r.line.var.as_str(), show(&r.line.start), show(&r.line.end)),
        ("s", "0".into(), "L".into())
    );
    assert_eq!(show(&r.mass_per_length), "(* rho_a (- 1 (/ (* 0.1 s) L)))");
    assert_eq!(
        r.polar_mass_moment.as_ref().map(show).as_deref(),
        Some("0.4")
    );
    let fields: Vec<(&str, FieldKind, Axis, Family)> = r
        .fields
        .iter()
        .map(|f| (f.name.as_str(), f.kind, f.direction, f.family))
        .collect();
    assert_eq!(
        fields,
        [
            (
                "v",
                FieldKind::Transverse,
                Axis::Y,
                Family::ClampedFreeBeam { modes: 4 }
            ),
            (
                "w",
                FieldKind::Transverse,
                Axis::Z,
                Family::ClampedFreeBeam { modes: 3 }
            ),
            // Torsion and axial fields take the line's axis.
            (
                "phi",
                FieldKind::Torsion,
                Axis::X,
                Family::ClampedFreeRod { modes: 1 }
            ),
            (
                "u",
                FieldKind::Axial,
                Axis::X,
                Family::ClampedFreeRod { modes: 2 }
            ),
        ]
    );
    let phi = &r.fields[2];
    assert_eq!((phi.span.line, phi.span.column), (17, 15));
    assert_eq!(
        show(&r.strain_energy),
        "(+ (+ (+ (* (* (* 0.5 12000) (dx2 v)) (dx2 v)) (* (* (* 0.5 1200) (dx2 w)) (dx2 w))) \
         (* (* (* 0.5 900) (dx phi)) (dx phi))) (* (* (* 0.5 1000000) (dx u)) (dx u)))"
    );

    let l = &s.appendages[1];
    assert_eq!(l.name, "left");
    assert_eq!(l.direction, (Axis::X, -1.0));
    assert_eq!(
        l.root.iter().map(show).collect::<Vec<_>>(),
        ["(- 1)", "0", "0"]
    );
    assert_eq!(l.line.var, "r");
    assert_eq!(l.polar_mass_moment, None);
    assert_eq!(l.fields.len(), 1);
    assert_eq!(l.fields[0].family, Family::Polynomial { modes: 2 });
    // A bare field is its value, as in planar bodies.
    assert_eq!(
        show(&l.strain_energy),
        "(+ (* (* (* 0.5 12000) (dx2 vl)) (dx2 vl)) (* vl@ r))"
    );

    let loads: Vec<(&str, String)> = s
        .loads
        .iter()
        .map(|l| {
            let k = match &l.kind {
                LoadKind::Torque { axis, at } => format!("torque {axis:?} {}", at.is_some()),
                LoadKind::Force { dir, at, on } => format!(
                    "force {dir:?} {} {}",
                    show(at),
                    on.as_ref().map(|o| o.0.as_str()).unwrap_or("-")
                ),
                LoadKind::Gravity { dir } => format!("gravity {dir:?}"),
            };
            (l.name.as_str(), k)
        })
        .collect();
    assert_eq!(
        loads,
        [
            ("slew", "torque Z false".into()),
            ("push", "force BodyZ L right".into()),
            ("drag", "force InertialX (/ L 2) left".into()),
            ("g", "gravity InertialZ".into()),
        ]
    );
    match &s.loads[1].kind {
        LoadKind::Force {
            on: Some((_, span)),
            ..
        } => {
            assert_eq!((span.line, span.column), (31, 33));
            assert_eq!(&CRAFT[span.start..span.end], "right");
        }
        k => panic!("{k:?}"),
    }
    assert!(matches!(
        s.loads[3].kind,
        LoadKind::Gravity {
            dir: ForceDir::InertialZ
        }
    ));
    assert_eq!(s.mode_variants, [1, 2]);
    assert_eq!(s.mode_variants_span.map(|v| v.line), Some(34));

    // `with_modes` reaches every field of every appendage.
    let v = s.with_modes(5);
    assert!(
        v.appendages
            .iter()
            .flat_map(|a| &a.fields)
            .all(|f| f.family.modes() == 5)
    );
}

/// Defaults: no origin, no hub; items in any order; the planar reader refuses a spatial file
/// at its `motion`.
#[test]
fn optional_items_and_the_planar_reader() {
    let src = CRAFT
        .replace("    origin: at([1.0, 0.0, 0.0]);\n", "")
        .replace(
            "    hub(mass = 400.0, center = [0.0, 0.0, 0.0],\n        inertia = [[300.0, 5.0, 0.0], [5.0, 250.0, 0.0], [0.0, 0.0, 350.0]]);\n",
            "",
        );
    let s = spatial(&src);
    assert_eq!((s.origin.is_none(), s.hub.is_none()), (true, true));
    // `motion` last: the same spec.
    let moved = CRAFT.replacen("    motion: spatial;\n", "", 1).replacen(
        "    variants",
        "    motion: spatial;\n    variants",
        1,
    );
    let m = spatial(&moved);
    let shape = |s: &SpatialBodySpec| -> Vec<String> {
        s.appendages
            .iter()
            .flat_map(|a| {
                a.fields.iter().map(move |f| {
                    format!(
                        "{} {:?} {:?} {:?} {:?}",
                        a.name, a.direction, f.kind, f.direction, f.family
                    )
                })
            })
            .chain(s.loads.iter().map(|l| l.name.clone()))
            .collect()
    };
    assert_eq!(shape(&m), shape(&spatial(CRAFT)));
    assert_eq!(shape(&m).len(), 5 + 4);

    let e = parse_body(Path::new("c.body"), CRAFT).unwrap_err();
    assert_eq!(e.diagnostics.len(), 1, "{e}");
    let d = &e.diagnostics[0];
    assert_eq!((d.span.line, d.span.column), (3, 13));
    assert!(d.message.contains("dsl::parse_declared"), "{e}");
    // A planar file through `parse_declared` is what `parse_body` gives.
    let planar = super::T;
    match parse_declared(Path::new("t.body"), planar).unwrap() {
        Declared::Planar(p) => assert_eq!(p, parse_body(Path::new("t.body"), planar).unwrap()),
        Declared::Spatial(_) => panic!("a planar body read as spatial"),
    }
}

/// The errors of a source, as (line, column, message).
fn errors(src: &str) -> Vec<(usize, usize, String)> {
    let e = parse_declared(Path::new("c.body"), src).expect_err("refused");
    e.diagnostics
        .iter()
        .map(|d| (d.span.line, d.span.column, d.message.clone()))
        .collect()
}

/// A body whose `motion` item is missing is judged by what it declares: with appendages as
/// spatial, and the item is reported missing, once.
#[test]
fn missing_motion_with_appendages() {
    let src = CRAFT.replacen("    motion: spatial;\n", "", 1);
    let e = errors(&src);
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!((e[0].0, e[0].1), (34, 1));
    assert!(e[0].2.contains("is missing `motion: spatial;`"), "{e:?}");
}

/// An appendage along y bends along x and z; a transverse field along y is refused there, and
/// the planar reader reports a broken spatial file's own errors, not the motion.
#[test]
fn axes_follow_the_direction() {
    let src = CRAFT
        .replacen("direction = x;", "direction = -y;", 1)
        .replacen("field v: transverse(y)", "field v: transverse(x)", 1);
    let s = spatial(&src);
    let r = &s.appendages[0];
    assert_eq!(r.direction, (Axis::Y, -1.0));
    let dirs: Vec<Axis> = r.fields.iter().map(|f| f.direction).collect();
    assert_eq!(dirs, [Axis::X, Axis::Z, Axis::Y, Axis::Y]);

    let bad = CRAFT.replacen("direction = x;", "direction = z;", 1);
    let e = errors(&bad);
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!((e[0].0, e[0].1), (16, 28));
    assert!(
        e[0].2.contains("the transverse field `w` is along z"),
        "{e:?}"
    );
    assert!(
        e[0].2.contains("write `transverse(x)` or `transverse(y)`"),
        "{e:?}"
    );
    let p = parse_body(Path::new("c.body"), &bad).unwrap_err();
    assert_eq!(p.diagnostics.len(), 1);
    assert!(p.diagnostics[0].message.contains("is along z"), "{p}");
}

/// Messages about an unknown word list what a spatial body takes once `motion: spatial;` has
/// been read, and keep the planar lists otherwise.
#[test]
fn spatial_lists_in_messages() {
    let e = errors(&CRAFT.replacen("    param L", "    lnie s in 0.0 .. 1.0;\n    param L", 1));
    assert!(
        e[0].2.ends_with(
            "expected one of `motion`, `origin`, `param`, `hub`, `appendage`, `load`, `variants`, `reference`, `orders`"
        ),
        "{e:?}"
    );
    let e = errors(&CRAFT.replacen("force(body_z)", "force(body_w)", 1));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(
        e[0].2.contains(
            "(`body_x`, `body_y`, `body_z`, `inertial_x`, `inertial_y`, `inertial_z`), found \
             `body_w` (did you mean `body_x`?)"
        ),
        "{e:?}"
    );
    // Inside an appendage: its own items, and a torsion field's families include the rod's.
    let e = errors(&CRAFT.replacen("torsion = clamped_free_rod", "torsion = clamped_free_rd", 1));
    assert!(
        e[0].2.contains(
            "unknown family `clamped_free_rd` (did you mean `clamped_free_rod`?); expected one \
             of `free_free_beam`, `clamped_free_beam`, `polynomial`, `clamped_free_rod`"
        ),
        "{e:?}"
    );
    let e = errors(&CRAFT.replacen("field u: axial", "field u: axial(x)", 1));
    assert!(e[0].2.starts_with("`axial` takes no axis"), "{e:?}");
    // A torsion field at the top of a planar body.
    let planar = super::T.replace("field w: transverse(y)", "field w: torsion");
    let e = errors(&planar);
    assert_eq!((e[0].0, e[0].1), (8, 14));
    assert!(
        e[0].2
            .starts_with("a `torsion` field belongs to an appendage"),
        "{e:?}"
    );
}
