//! quasiflex-codegen: from a declared flexible body to specialised Rust equations of motion.
//!
//! Owns the stages of [`pipeline`], in order: the DSL (`dsl`, `spec`), body integrals by
//! quadrature or from a modal table (`body`, `body::table`, `modes`, `quadrature`), the symbolic engine (`expr`), Lagrange's
//! equations and the perturbation split (`lagrange`), code emission (`emit`, `generate`) with
//! the runtime glue of each motion kind (`glue`), and the public build API (`Builder`), which
//! also writes the registry of a build's bodies. It must not depend on the runtime crate nor do numerics at
//! the generated model's run time: everything here runs at build time.
//!
//! `theory §x.y` and `theory (label)` in this crate cite `docs/theory.md`.

pub mod body;
mod builder;
pub mod dsl;
pub mod emit;
pub mod error;
pub mod expr;
pub mod generate;
pub mod glue;
pub mod lagrange;
pub mod modes;
pub mod pipeline;
pub mod quadrature;
#[doc(hidden)]
pub mod samples;
pub mod spec;

pub use builder::{
    BuildError, Builder, Generated, REGISTRY_FILE, generate_source, generate_with_modes,
};
pub use pipeline::module_name;
