//! Boundary laws: wall pressure extrapolation, the non-reflecting wavemaker shell, the planar
//! velocity piston.
pub mod piston;
pub mod wall;
pub mod wavemaker;
