//! `quasiflex expand BODY`: the derived equations as text, then the generated Rust, exactly as
//! `cargo build` writes it.
use quasiflex_codegen::pipeline::{self, Source};
use std::path::Path;

pub fn run(body: &Path, equations_only: bool, stiffening: bool) -> anyhow::Result<()> {
    let source = Source::read(body)?;
    let derived = if stiffening {
        pipeline::derive_stiffened(source, None)?
    } else {
        pipeline::derive(source, None)?
    };
    print!("{}", derived.describe());
    if !equations_only {
        let e = derived.emit()?;
        println!("\n== generated Rust ({}) ==\n{}", e.ops, e.code);
    }
    Ok(())
}
