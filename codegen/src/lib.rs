//! quasiflex-codegen: from a declared flexible body to specialised Rust equations of motion.
//!
//! Owns the DSL (`dsl`), body integrals by quadrature (`body`), the symbolic engine (`expr`),
//! Lagrange's equations and the perturbation split (`lagrange`), code emission (`emit`) and the
//! public build API (`Builder`). It must not depend on the runtime crate nor do numerics at
//! the generated model's run time: everything here runs at build time.

pub mod body;
mod builder;
pub mod dsl;
pub mod emit;
pub mod error;
pub mod expr;
pub mod generate;
pub mod lagrange;
pub mod modes;
pub mod quadrature;
#[doc(hidden)]
pub mod samples;
pub mod spec;

pub use builder::{
    BuildError, Builder, Generated, generate_source, generate_with_modes, module_name,
};
