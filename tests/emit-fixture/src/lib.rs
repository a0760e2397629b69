//! Emitted sample code, compiled with every warning an error.
#![deny(warnings)]

use nalgebra::SVector;

include!(concat!(env!("OUT_DIR"), "/samples.rs"));
