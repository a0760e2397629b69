//! Emits the codegen sample expressions into OUT_DIR; the crate compiles them under
//! `#![deny(warnings)]` and its test calls them.
fn main() {
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let text = quasiflex_codegen::samples::emit_samples().expect("samples emit");
    std::fs::write(out.join("samples.rs"), text).expect("write samples.rs");
    println!("cargo:rerun-if-changed=build.rs");
}
