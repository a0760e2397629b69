//! quasiflex: the command line, as a library over a registry of generated bodies.
//!
//! A crate of one's own generates its bodies in `build.rs` (`quasiflex_codegen::Builder`),
//! includes them with `quasiflex_runtime::include_bodies!()`, and gets the whole command line
//! over them with one call:
//!
//! ```ignore
//! quasiflex_runtime::include_bodies!();
//! fn main() -> std::process::ExitCode {
//!     quasiflex::main(&REGISTRY)
//! }
//! ```
//!
//! Owns the CLI (`run`, `chart`, `plan`, `stability`, `sweep`, `expand`, `check`, `bodies`),
//! scene runs and their reports; it must not re-implement physics that belongs to a crate
//! (derivation: `quasiflex-codegen`; integration: `quasiflex-runtime`; reference equations:
//! `quasiflex-witnesses`) nor name a body: bodies come from the registry it is given. The
//! shipped bodies (`quasiflex-bodies`) are linked only into this package's own binary (the
//! default feature `shipped-bodies`); a crate of one's own depends on this one with
//! `default-features = false` and compiles none of them.
//!
//! `theory §x.y` and `theory (label)` in this crate cite `docs/theory.md`.

pub mod chart;
pub mod check;
pub mod cli;
pub mod expand;
pub mod plan;
pub mod plot;
pub mod plots;
pub mod record;
pub mod run;
pub mod stability;
pub mod sweep;

pub use cli::main;
