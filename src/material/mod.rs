//! The material-point layer of the elastic–plastic solid (physics-notes §3): stress tensors and
//! the Jaumann rate (`tensor`), Johnson–Cook flow stress and failure strain (`johnson_cook`),
//! the J2 radial return (`plasticity`) and the named material library (`library`, data in
//! materials/library.toml from materials.md).
//!
//! Nothing here knows about particles: the SPH engine supplies the velocity gradient and the
//! time step per particle and keeps (p, S, eps_p) as particle fields.

pub mod damage;
pub mod johnson_cook;
pub mod library;
pub mod plasticity;
pub mod tensor;

pub use damage::{triaxiality, DamageModel};
pub use johnson_cook::{jc_failure_strain, JohnsonCook};
pub use library::{MaterialError, MaterialLibrary, SolidEos, SolidMaterial};
pub use plasticity::{radial_return, ReturnResult, Strength};
pub use tensor::{deviatoric_stress_rate, heun_stress_step, SymTensor, VelocityGradient};
