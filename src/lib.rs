//! The `quasiflex` command line's library half: the commands that workspace tests call
//! in-process. See `main.rs` for the CLI itself.

pub mod check;
pub mod expand;
pub mod plot;
