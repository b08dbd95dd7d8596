//! References computed in the project: bubble ODEs (RP, KM, Gilmore) and a 1-D spherical compressible solver.
pub mod bubble_odes;
pub mod ode;
pub mod spherical1d;
