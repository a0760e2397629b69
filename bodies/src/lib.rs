//! quasiflex-bodies: the shipped bodies.

pub mod hand;
