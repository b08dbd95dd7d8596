//! References computed in the project: bubble ODEs (RP, KM, Gilmore), a 1-D spherical
//! compressible solver, the elastic half-space under a Gaussian indent and the CalculiX
//! indentation deck, with their line profiles.
pub mod bubble_odes;
pub mod calculix;
pub mod halfspace;
pub mod impedance;
pub mod ode;
pub mod profile;
pub mod spherical1d;
