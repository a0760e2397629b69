//! `quasiflex expand BODY`: the derived equations as text, then the generated Rust, exactly as
//! `cargo build` writes it.
use quasiflex_codegen::pipeline::{self, Source};
use quasiflex_codegen::spec::Declared;
use std::path::Path;

pub fn run(body: &Path, equations_only: bool, stiffening: bool) -> anyhow::Result<()> {
    let source = Source::read(body)?;
    if let Declared::Spatial(spec) = source.parse_declared()? {
        anyhow::ensure!(
            !stiffening,
            "{}: geometric stiffening is generated for planar bodies only",
            body.display()
        );
        let derived = pipeline::derive_spatial(source, spec, None)?;
        print!("{}", describe_spatial(&derived));
        if !equations_only {
            let e = derived.emit()?;
            println!("\n== generated Rust ({}) ==\n{}", e.ops, e.code);
        }
        return Ok(());
    }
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

/// The spatial model's residual rows (Hamel's equations, expanded) and its kinetic energy.
fn describe_spatial(d: &pipeline::SpatialDerived) -> String {
    let (m, a) = (&d.model, &d.model.arena);
    let q = &m.quasi;
    let mut s = format!(
        "== {}: spatial, {} elastic coordinates ({}), y = (R, e, q), x = (V, ω, p) ==\n\nT = {}\n",
        m.name,
        m.n_modes,
        d.integrals.coord_names.join(", "),
        a.display(q.kinetic_energy)
    );
    for (k, (&x, &r)) in q.syms.x.iter().zip(&q.residual).enumerate() {
        s.push_str(&format!(
            "\nrow {k} ({}): {} = 0\n",
            a.sym_name(x),
            a.display(r)
        ));
    }
    s
}
