//! Boundary laws: wall pressure extrapolation, the non-reflecting wavemaker shell, the planar
//! velocity piston, the prescribed-motion solid layer (indenter, roller).
pub mod indenter;
pub mod piston;
pub mod wall;
pub mod wavemaker;
