//! quasiflex-bodies: the shipped bodies and the reference equations they are checked against.
//!
//! Owns the `.body` files of this folder, their generated modules (written by `build.rs` through
//! the public `quasiflex_codegen::Builder`, never committed; each module defines its body type
//! and the runtime glue, and `REGISTRY` lists them all), and, as `hand`, the witnesses
//! they are checked against (the `quasiflex-witnesses` crate, re-exported). It must not contain generated code in git,
//! per-body code outside the `.body` files, nor physics that the generator should derive.
//!
//! `theory §x.y` and `theory (label)` in this crate cite `docs/theory.md`.

#![deny(missing_docs)]

/// The witnesses (`quasiflex-witnesses`), under the name the bodies' tests use.
pub use quasiflex_witnesses as hand;

quasiflex_runtime::include_bodies!();
