//! The SPH equations, one concept per file; each function is the contribution of one pair
//! (or one particle) with its source in the doc comment.
pub mod continuity;
pub mod diffusion;
pub mod energy;
pub mod eos;
pub mod momentum;
pub mod solid;
pub mod viscosity;
