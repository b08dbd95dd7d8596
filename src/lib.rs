//! cavisph: axisymmetric and planar SPH for cavitation erosion.
//!
//! One particle system carries the liquid (Tait, weakly compressible with the real sound speed)
//! and, in later modules, the elastic–plastic solid. See README.md for the code map.

pub mod physics;
pub mod output;
pub mod reference;
pub mod geometry;
pub mod kernel;
pub mod neighbours;
pub mod particles;
pub mod boundary;
pub mod simulation;
pub mod scene;
pub mod case;
pub mod observe;
pub mod run;
pub mod validate;
pub mod bench;
