//! Generates the shipped bodies with the same public API a user's build script calls.
fn main() {
    let generated = quasiflex_codegen::Builder::new()
        .body("planar_beam.body")
        .body("planar_beam_end.body")
        // Mode-count variants for convergence studies and charts over the number of modes.
        .body_with_modes("planar_beam.body", &[1, 2, 8, 16])
        .body_with_modes("planar_beam_end.body", &[1, 2, 8])
        .generate();
    if let Err(e) = generated {
        // The error already names file:line:col; show it whole and fail the build.
        eprintln!("{e}");
        std::process::exit(1);
    }
}
