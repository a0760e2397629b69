use quasiflex_codegen::dsl::{parse_body, parse_file};
use std::path::Path;

fn errs(src: &str) -> String {
    match parse_body(Path::new("t.body"), src) {
        Ok(_) => "OK".into(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn scratch() {
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../bodies/planar_beam.body"
    ))
    .unwrap();
    let (spec, _) = parse_file(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../bodies/planar_beam_end.body"
    )))
    .unwrap();
    println!("{spec:#?}");
    for (from, to) in [
        ("param L = 2.0;", "param L = 2.0"),
        ("motion: planar;", "motion: planar; motoin: planar;"),
        ("rho_a;", "rho_a * dx(w);"),
        ("modes = 4", "modes = 0"),
        ("free_free_beam", "free_fre_beam"),
        ("0.5 * ei", "0.5 % ei"),
        ("0.5 * ei", "ei.powi(2)"),
        ("0.5 * ei", "if x { 1.0 } else { 2.0 }"),
        ("param ei = 700.0;", "param ei = 700.0 * rho + x;"),
        ("motion: planar;", "motion: planar; motion: spatial;"),
        ("load push", "load torque"),
        ("body PlanarBeam {", "body PlanarBeam {{"),
        ("mass_per_length = rho_a;", ""),
        (
            "strain_energy = 0.5",
            "strain_energy = 0.5 * sinn(x) * powi(x, -2) * ",
        ),
    ] {
        let src = base.replacen(from, to, 1);
        println!("=== {to}\n{}", errs(&src));
    }
    for src in [
        "",
        "body",
        "body X",
        "body X {",
        "body X {}",
        "garbage \u{0} bytes",
        "body X { motion: planar; } extra",
        "/// doc\n#[foo] body X {}",
        "(((((",
    ] {
        println!("=== {src:?}\n{}", errs(src));
    }
}
