//! quasiflex-bodies: the shipped bodies.
