//! `quasiflex expand BODY`: the derived equations as text, then the generated Rust, exactly as
//! `cargo build` writes it.
use anyhow::Context;
use std::path::Path;

pub fn run(body: &Path, equations_only: bool) -> anyhow::Result<()> {
    let source =
        std::fs::read_to_string(body).with_context(|| format!("reading {}", body.display()))?;
    let spec = quasiflex_codegen::dsl::parse_body(body, &source)?;
    let integrals = quasiflex_codegen::body::integrate(&spec, &source)?;
    let names: Vec<String> = integrals.loads.iter().map(|l| l.name.clone()).collect();
    let model = quasiflex_codegen::lagrange::derive_planar(&integrals, &names)
        .map_err(anyhow::Error::msg)?;
    print!(
        "{}",
        quasiflex_codegen::generate::describe_planar(&model, &integrals)
    );
    if !equations_only {
        let (code, ops) = quasiflex_codegen::generate_source(body, &source)?;
        println!("\n== generated Rust ({ops}) ==\n{code}");
    }
    Ok(())
}
