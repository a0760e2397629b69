//! quasiflex-runtime: what generated models run on.
