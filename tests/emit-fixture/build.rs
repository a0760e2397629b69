//! Emits the codegen sample expressions into OUT_DIR; the crate compiles them under
//! `#![deny(warnings)]` and its test calls them. Also generates the smallest pair of bodies that
//! shows a partial-orders module runs like the full one: `bodies/planar_beam.body` at 2 modes,
//! once with every order (`beam_all`) and once with `orders: [zero, first]` given through
//! `Builder::orders` (`beam_zf`), under the registry `fixture_bodies.rs`.
use quasiflex_codegen::{Builder, spec::Orders};

fn main() {
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let text = quasiflex_codegen::samples::emit_samples().expect("samples emit");
    std::fs::write(out.join("samples.rs"), text).expect("write samples.rs");
    println!("cargo:rerun-if-changed=build.rs");

    let shipped = "../../bodies/planar_beam.body";
    println!("cargo:rerun-if-changed={shipped}");
    let beam: String = std::fs::read_to_string(shipped)
        .expect("read planar_beam.body")
        .lines()
        .filter(|l| {
            let l = l.trim_start();
            !l.starts_with("variants:") && !l.starts_with("reference:")
        })
        .map(|l| format!("{l}\n"))
        .collect::<String>()
        .replace("free_free_beam(modes = 4)", "free_free_beam(modes = 2)");
    let dir = out.join("fixture");
    std::fs::create_dir_all(&dir).expect("fixture dir");
    for stem in ["beam_all", "beam_zf"] {
        std::fs::write(dir.join(format!("{stem}.body")), &beam).expect("write body");
    }
    let zero_first = Orders::parse("zero, first").expect("orders");
    if let Err(e) = Builder::new()
        .bodies_in(&dir)
        .orders("beam_zf", zero_first)
        .out_dir(&out)
        .registry_file("fixture_bodies.rs")
        .cargo_metadata(false)
        .generate()
    {
        eprintln!("{e}");
        std::process::exit(1);
    }
}
