//! Generates the shipped bodies with the same public API a user's build script calls.
fn main() {
    let generated = quasiflex_codegen::Builder::new()
        .body("planar_beam.body")
        .body("planar_beam_end.body")
        .generate();
    if let Err(e) = generated {
        // The error already names file:line:col; show it whole and fail the build.
        eprintln!("{e}");
        std::process::exit(1);
    }
}
