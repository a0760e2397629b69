//! Emitted sample code, compiled with every warning an error.
#![deny(warnings)]

use nalgebra::SVector;

include!(concat!(env!("OUT_DIR"), "/samples.rs"));

// `beam_all` and `beam_zf`: one 2-mode beam with every order and with the zero and first only
// (build.rs), for `tests/orders.rs`.
quasiflex_runtime::include_bodies!("fixture_bodies.rs");
