//! `quasiflex expand BODY`: the derived equations as text, then the generated Rust, exactly as
//! `cargo build` writes it; with `--stats`, the size of each generated function instead.
use quasiflex_codegen::emit::FnStats;
use quasiflex_codegen::generate::Orders;
use quasiflex_codegen::pipeline::{self, Source};
use quasiflex_codegen::spec::Declared;
use std::path::Path;

/// What `expand` prints, and for which variant.
pub struct Options {
    pub equations_only: bool,
    pub stiffening: bool,
    pub stats: bool,
    pub modes: Option<usize>,
    /// `zero,first,full` or a part of it (with `stats`).
    pub orders: Option<String>,
}

pub fn run(body: &Path, o: Options) -> anyhow::Result<()> {
    let orders = match &o.orders {
        Some(list) => Orders::parse(list).map_err(|e| anyhow::anyhow!("--orders {list}: {e}"))?,
        None => Orders::ALL,
    };
    let source = Source::read(body)?;
    if let Declared::Spatial(spec) = source.parse_declared()? {
        anyhow::ensure!(
            !o.stiffening,
            "{}: geometric stiffening is generated for planar bodies only",
            body.display()
        );
        let derived = pipeline::derive_spatial(source, spec, o.modes)?;
        if o.stats {
            let e = derived.emit_orders(orders)?;
            print!("{}", stats_table(&e.functions, e.code.len()));
            return Ok(());
        }
        print!("{}", describe_spatial(&derived));
        if !o.equations_only {
            let e = derived.emit()?;
            println!("\n== generated Rust ({}) ==\n{}", e.ops, e.code);
        }
        return Ok(());
    }
    let derived = if o.stiffening {
        pipeline::derive_stiffened(source, o.modes)?
    } else {
        pipeline::derive(source, o.modes)?
    };
    if o.stats {
        let e = derived.emit_orders(orders)?;
        print!("{}", stats_table(&e.functions, e.code.len()));
        return Ok(());
    }
    print!("{}", derived.describe());
    if !o.equations_only {
        let e = derived.emit()?;
        println!("\n== generated Rust ({}) ==\n{}", e.ops, e.code);
    }
    Ok(())
}

/// One row per generated function: operations as emitted (adds, multiplications, divisions,
/// calls; shared subexpressions as `let`s), the same written out as trees (before sharing),
/// their ratio and the function's bytes; then the totals and the file's size.
pub fn stats_table(functions: &[FnStats], file_bytes: usize) -> String {
    let mut s = format!(
        "{:<36} {:>8} {:>8} {:>6} {:>6} {:>6} {:>9} {:>11} {:>7} {:>9}\n",
        "function", "adds", "muls", "divs", "calls", "lets", "ops", "unshared", "ratio", "bytes"
    );
    let (mut ops, mut unshared, mut bytes) = (0usize, 0.0f64, 0usize);
    for f in functions {
        let o = f.ops;
        let total = o.adds + o.muls + o.divs + o.calls;
        ops += total;
        unshared += f.unshared;
        bytes += f.bytes;
        s.push_str(&format!(
            "{:<36} {:>8} {:>8} {:>6} {:>6} {:>6} {:>9} {:>11} {:>7} {:>9}\n",
            f.name,
            o.adds,
            o.muls,
            o.divs,
            o.calls,
            o.lets,
            total,
            count(f.unshared),
            ratio(f.unshared, total),
            f.bytes
        ));
    }
    s.push_str(&format!(
        "{:<36} {:>8} {:>8} {:>6} {:>6} {:>6} {:>9} {:>11} {:>7} {:>9}\n",
        format!("total ({} functions)", functions.len()),
        "",
        "",
        "",
        "",
        "",
        ops,
        count(unshared),
        ratio(unshared, ops),
        bytes
    ));
    s.push_str(&format!(
        "file: {file_bytes} bytes (functions {bytes}, constants and glue {})\n",
        file_bytes - bytes.min(file_bytes)
    ));
    s
}
/// A tree's operation count: exact while it fits, then in scientific notation.
fn count(x: f64) -> String {
    if x < 1e12 {
        format!("{x:.0}")
    } else {
        format!("{x:.3e}")
    }
}

fn ratio(unshared: f64, shared: usize) -> String {
    if shared == 0 {
        "-".into()
    } else {
        format!("{:.1}", unshared / shared as f64)
    }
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
