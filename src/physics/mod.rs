//! The SPH equations, one concept per file.
pub mod eos;
