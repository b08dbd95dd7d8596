//! Boundary laws: wall pressure extrapolation, the non-reflecting wavemaker shell, the planar
//! velocity piston, the prescribed-motion solid layer (indenter, roller), the repeated surface
//! pressure pulses.
pub mod indenter;
pub mod piston;
pub mod pulses;
pub mod wall;
pub mod wavemaker;
