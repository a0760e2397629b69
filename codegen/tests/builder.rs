//! `Builder::bodies_in`: a folder of bodies becomes one module per body and variant and a
//! registry naming them; every failing body of a build is reported, and nothing is written.

use quasiflex_codegen::{BuildError, Builder, REGISTRY_FILE};
use std::path::Path;

/// A shipped body's source without its declared variants and reference (tests declare their
/// own).
fn shipped(name: &str) -> String {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../bodies")
            .join(name),
    )
    .unwrap();
    text.lines()
        .filter(|l| {
            let l = l.trim_start();
            !l.starts_with("variants:") && !l.starts_with("reference:")
        })
        .map(|l| format!("{l}\n"))
        .collect()
}

#[test]
fn a_folder_becomes_modules_and_a_registry() {
    let dir = tempfile::tempdir().unwrap();
    let (src, out) = (dir.path().join("bodies"), dir.path().join("out"));
    std::fs::create_dir(&src).unwrap();
    std::fs::write(src.join("b_end.body"), shipped("planar_beam_end.body")).unwrap();
    // One variant declared in the file, one given to the builder, one given twice, and the
    // body's own count (4: the body itself, not a second module).
    let mid = shipped("planar_beam.body").replace(
        "    strain_energy",
        "    variants: modes = [2];\n    strain_energy",
    );
    std::fs::write(src.join("a_mid.body"), mid).unwrap();
    std::fs::write(src.join("notes.txt"), "not a body").unwrap();
    let done = Builder::new()
        .bodies_in(&src)
        .variants("a_mid", &[3, 2, 4])
        .out_dir(&out)
        .cargo_metadata(false)
        .generate()
        .unwrap();
    let modules: Vec<&str> = done.iter().map(|g| g.module.as_str()).collect();
    assert_eq!(modules, ["a_mid", "a_mid_n2", "a_mid_n3", "b_end"]);
    let types: Vec<&str> = done.iter().map(|g| g.type_name.as_str()).collect();
    assert_eq!(
        types,
        [
            "PlanarBeam",
            "PlanarBeamN2",
            "PlanarBeamN3",
            "PlanarBeamEnd"
        ]
    );
    let registry = std::fs::read_to_string(out.join(REGISTRY_FILE)).unwrap();
    for m in &modules {
        assert!(registry.contains(&format!("pub mod {m} {{")), "{registry}");
        assert!(registry.contains(&format!("include!(\"{m}.rs\")")));
    }
    assert!(registry.contains("&a_mid_n2::PlanarBeamN2,"));
    let n2 = std::fs::read_to_string(out.join("a_mid_n2.rs")).unwrap();
    assert!(n2.contains("pub const N_MODES: usize = 2;"));
    // A second run with nothing changed rewrites nothing.
    let again = Builder::new()
        .bodies_in(&src)
        .variants("a_mid", &[3, 2, 4])
        .out_dir(&out)
        .cargo_metadata(false)
        .generate()
        .unwrap();
    assert!(again.iter().all(|g| !g.written));
}

#[test]
fn every_failing_body_is_reported_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let (src, out) = (dir.path().join("bodies"), dir.path().join("out"));
    std::fs::create_dir(&src).unwrap();
    let good = shipped("planar_beam.body");
    std::fs::write(src.join("good.body"), &good).unwrap();
    std::fs::write(
        src.join("bad_family.body"),
        good.replace("free_free_beam(modes = 4)", "free_beam(modes = 4)"),
    )
    .unwrap();
    std::fs::write(
        src.join("bad_syntax.body"),
        good.replace("param L = 2.0;", "param L = ;"),
    )
    .unwrap();
    let err = Builder::new()
        .bodies_in(&src)
        .out_dir(&out)
        .cargo_metadata(false)
        .generate()
        .unwrap_err();
    let BuildError::Many(errors) = &err else {
        panic!("expected both bodies' errors, got {err}");
    };
    assert_eq!(errors.len(), 2);
    let text = err.to_string();
    assert!(text.starts_with("2 bodies failed to generate:"), "{text}");
    assert!(text.contains("bad_family.body:") && text.contains("unknown family `free_beam`"));
    assert!(text.contains("bad_syntax.body:"), "{text}");
    assert!(!out.exists(), "a failed build writes nothing");
}

#[test]
fn variants_of_a_missing_body_and_duplicate_modules_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("bodies");
    std::fs::create_dir(&src).unwrap();
    std::fs::write(src.join("beam.body"), shipped("planar_beam.body")).unwrap();
    let err = Builder::new()
        .bodies_in(&src)
        .variants("bean", &[2])
        .out_dir(dir.path().join("out"))
        .cargo_metadata(false)
        .generate()
        .unwrap_err();
    assert!(err.to_string().contains("`bean.body`"), "{err}");
    // `beam-x.body` and `beam_x.body` both make the module `beam_x`.
    std::fs::write(src.join("beam-x.body"), shipped("planar_beam.body")).unwrap();
    std::fs::write(src.join("beam_x.body"), shipped("planar_beam.body")).unwrap();
    let err = Builder::new()
        .bodies_in(&src)
        .out_dir(dir.path().join("out"))
        .cargo_metadata(false)
        .generate()
        .unwrap_err();
    assert!(err.to_string().contains("module `beam_x`"), "{err}");
}

/// `Builder::orders` and `Builder::reference`: applied where the file says nothing, refused at
/// the file's item where it says something else, and the reference checked against the
/// builder's variants too.
#[test]
fn builder_orders_and_reference_agree_with_the_file() {
    use quasiflex_codegen::spec::Orders;
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("bodies");
    std::fs::create_dir(&src).unwrap();
    let beam = shipped("planar_beam.body");
    std::fs::write(src.join("a.body"), &beam).unwrap();
    let build = |b: Builder| {
        b.bodies_in(&src)
            .out_dir(dir.path().join("out"))
            .cargo_metadata(false)
            .generate()
    };
    let zero_first = Orders::parse("zero, first").unwrap();
    let done = build(
        Builder::new()
            .orders("a", zero_first)
            .reference("a", 6)
            .variants("a", &[2]),
    )
    .unwrap();
    let modules: Vec<&str> = done.iter().map(|g| g.module.as_str()).collect();
    assert_eq!(modules, ["a", "a_n2", "a_n6"]);
    let read = |m: &str| std::fs::read_to_string(dir.path().join(format!("out/{m}.rs"))).unwrap();
    for m in ["a", "a_n2"] {
        assert!(!read(m).contains("pub fn full_mass("), "{m}");
        assert!(read(m).contains("pub fn first_accel("), "{m}");
    }
    // The reference keeps the full model alone, whatever the body's orders.
    assert!(read("a_n6").contains("pub fn full_mass("));
    assert!(!read("a_n6").contains("pub fn first_accel("));

    // The file's items against the builder's.
    let with = |item: &str| beam.replacen("    param L", &format!("    {item}\n    param L"), 1);
    let line = beam[..beam.find("    param L").unwrap()].lines().count() + 1;
    for (item, builder, message, col) in [
        (
            "orders: [zero, first];",
            Builder::new().orders("a", Orders::ALL),
            "asks for `orders: [zero, first, full]` for `a` (Builder::orders), but this file \
             declares `orders: [zero, first]`",
            5,
        ),
        (
            "reference: modes = 8;",
            Builder::new().reference("a", 6),
            "asks for a reference with 6 modes for `a` (Builder::reference), but this file \
             declares 8",
            5,
        ),
        (
            "reference: modes = 8;",
            Builder::new().variants("a", &[10]),
            "the reference's 8 modes must exceed every other mode count, but the build script \
             asks for variant 10",
            5,
        ),
    ] {
        std::fs::write(src.join("a.body"), with(item)).unwrap();
        let e = build(builder).unwrap_err().to_string();
        assert!(e.contains(message), "{item}: {e}");
        assert!(e.contains(&format!("a.body:{line}:{col}:")), "{item}: {e}");
    }
    // The same file agreeing with the builder builds.
    std::fs::write(src.join("a.body"), with("orders: [zero, first];")).unwrap();
    build(Builder::new().orders("a", zero_first)).unwrap();
    // A builder reference with no more modes than the body's field or a listed variant.
    std::fs::write(src.join("a.body"), with("variants: modes = [16];")).unwrap();
    for (n, message) in [(4, "but the field `w` has 4"), (12, "lists variant 16")] {
        let e = build(Builder::new().reference("a", n))
            .unwrap_err()
            .to_string();
        assert!(e.contains(message), "{n}: {e}");
        assert!(e.contains("a.body:"), "{n}: {e}");
    }
    let e = build(Builder::new().orders("b", Orders::ALL)).unwrap_err();
    assert!(matches!(e, BuildError::UnknownBody { .. }), "{e}");
    assert!(e.to_string().contains("`b.body`"), "{e}");
}
