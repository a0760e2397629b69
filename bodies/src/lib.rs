//! quasiflex-bodies: the shipped bodies and the reference equations they are checked against.
//!
//! Owns the `.body` files of this folder, their generated modules (written by `build.rs` through
//! the public `quasiflex_codegen::Builder`, never committed), the runtime trait impls that expose
//! them, and the hand-derived and printed equations of the paper's planar example (`hand`).
//! It must not contain generated code in git nor physics that the generator should derive.

pub mod hand;
pub mod models;

/// Includes one generated module; the single place that owns the lint policy for generated code.
macro_rules! generated_module {
    ($(#[$doc:meta])* $name:ident, $file:literal) => {
        $(#[$doc])*
        pub mod $name {
            use nalgebra::{SMatrix, SVector};
            include!(concat!(env!("OUT_DIR"), "/", $file));
        }
    };
}

generated_module!(
    /// The uniform free-free beam of `planar_beam.body`, origin at the mass centre (mean axes).
    planar_beam,
    "planar_beam.rs"
);
generated_module!(
    /// The same beam with the origin at one end and polynomial shape functions
    /// (`planar_beam_end.body`): S_o, Φ̄ and Φ̃ are all non-zero.
    planar_beam_end,
    "planar_beam_end.rs"
);

/// Mode-count variants of the shipped bodies (`Builder::body_with_modes`), same declarations.
macro_rules! variants {
    ($($name:ident, $file:literal;)+) => {
        $(generated_module!(
            #[doc = concat!("Generated from a shipped body with another mode count (`", $file, "`).")]
            $name,
            $file
        );)+
    };
}

variants! {
    planar_beam_n1, "planar_beam_n1.rs";
    planar_beam_n2, "planar_beam_n2.rs";
    planar_beam_n8, "planar_beam_n8.rs";
    planar_beam_n16, "planar_beam_n16.rs";
    planar_beam_end_n1, "planar_beam_end_n1.rs";
    planar_beam_end_n2, "planar_beam_end_n2.rs";
    planar_beam_end_n8, "planar_beam_end_n8.rs";
}
