//! cavisph: axisymmetric and planar SPH for cavitation erosion.
//!
//! One particle system carries the liquid (Tait, weakly compressible with the real sound speed)
//! and, in later modules, the elastic–plastic solid. See README.md for the code map.

// Input validation writes `!(x > 0.0)` on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod boundary;
pub mod case;
pub mod geometry;
pub mod kernel;
pub mod lanes;
pub mod material;
pub mod memory;
pub mod messages;
pub mod neighbours;
pub mod observe;
pub mod output;
pub mod particles;
pub mod physics;
pub mod random;
pub mod reference;
pub mod run;
pub mod scene;
pub mod simulation;
pub mod validate;
