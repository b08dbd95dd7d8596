//! The solid's configuration: numerics, coupling law, damage settings, the prescribed
//! layers' constraints, and the compensated sum of the removed mass.

use crate::boundary::indenter::{IndentPhase, Indenter};
use crate::material::{DamageModel, ReturnResult, SolidMaterial, SymTensor};
use crate::particles::Kind;
use crate::physics::energy::{deviatoric_energy_density, solid_volumetric_energy};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Numerical parameters of the solid (case table `[solid.numerics]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolidNumerics {
    /// Monaghan artificial viscosity alpha of solid pairs, with c = c_L (default 0.2).
    /// physics-notes §3.8 suggests alpha = beta = 1; measured on the longitudinal-wave test
    /// (tests/solid_engine.rs, a 60 dx sin^2 pulse over 100 dx) that loses 7.9 % of the peak,
    /// above the 5 % bar, while alpha = 0.2, beta = 0 loses 2.1 % and keeps c_L within 0.4 %.
    pub alpha: f64,
    /// Monaghan artificial viscosity beta of solid pairs (default 0).
    pub beta: f64,
    /// Gray–Monaghan–Swift artificial stress epsilon (default 0.3; 0 turns it off).
    pub artificial_stress: f64,
    /// Exponent n of the artificial-stress pair weight (W/W(dx))^n (default 4).
    pub artificial_stress_power: i32,
    /// Axisymmetric: alpha of pairs with a member within `axis_band` of the axis (default 1).
    ///
    /// Why: the area-weighted stress divergence with explicit hoop terms
    /// ((S_rr - S_tt)/r, S_rz/r) is not the adjoint of the velocity gradient with D_tt = v_r/r,
    /// so the discrete system is not energy-conserving near the axis, where the hoop terms
    /// scale with 1/r. Measured on the coarse seed indentation (elastic, dx = 10 um): with
    /// alpha = 0.2 everywhere a mode with v_r alternating along z grows from the first row
    /// (S_tt +-1.3 GPa, divergence at 0.78 us); switching the hoop terms off removes it; alpha
    /// = beta = 1 within 2h still diverges (the mode moves to r = 1.5-2.2 h), within 6h the
    /// run stays at rest to round-off apart from the prescribed motion. In the spirit of the
    /// near-axis regularisations of Spheral (XSPH near the axis) and AxisSPHYNX (v_r of r < 2h
    /// replaced by the neighbour mean), physics-notes §2.8; it acts only on approaching pairs,
    /// so quasi-static stresses are unaffected.
    pub axis_alpha: f64,
    /// Axisymmetric: beta of those pairs (default 1).
    pub axis_beta: f64,
    /// Width of the axis band in units of h (default 6).
    pub axis_band: f64,
    /// Liquid-solid pair law (default `extrapolated`).
    pub coupling: Coupling,
    /// Velocity gradient with the renormalisation matrix L (Randles & Libersky 1996;
    /// default true: first-order consistent at free surfaces, which the indentation needs).
    /// false: the plain gradient, the exact adjoint of the symmetric stress divergence, so
    /// that the scheme conserves energy (issue 7's budget closes to 1e-4; see tests/energy.rs).
    pub renormalised_gradient: bool,
    /// Range r_c of the liquid-solid penalty contact in units of dx (default 0.75; 0 turns
    /// it off): physics::solid::contact_potential.
    pub contact_range: f64,
    /// Strength phi0 of that contact in units of c0^2, c0 the liquid's sound speed (default
    /// 1): a pair closing at speed u stops where phi0 ((r_c - r)/(r - r_0))^2 = u^2/2.
    pub contact_strength: f64,
    /// Core r_0 of that contact in units of dx, where its potential diverges (default 0.3;
    /// 0: the session-6 form phi0 (r_c/r - 1)^2); below `contact_range`.
    pub contact_core: f64,
}

/// How a liquid-solid pair couples (case key `solid.numerics.coupling`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// The solid acts with its normal stress along the pair line, -e.sigma.e: a central
    /// force, so no shear reaches the liquid (free slip) and the normal traction is
    /// continuous (physics::solid::coupling_pressure).
    Normal,
    /// The solid acts with its pressure p_s only (isotropic part of its stress).
    Isotropic,
    /// The full solid stress acts on the liquid (no slip).
    NoSlip,
    /// The solid particle enters the liquid-solid pairs with the liquid pressure
    /// extrapolated to it as to a moving wall (Adami, Hu & Adams 2012, JCP 231, eq. 27:
    /// p_s = (sum_f p_f W_sf + (g - a_s) . sum_f rho_f x_sf W_sf) / sum_f W_sf, a_s the
    /// solid particle's acceleration of the previous evaluation). A central force (free
    /// slip), and the solid's own stress never enters a liquid pair, so a lattice-scale
    /// ripple of the surface stress cannot feed back into the first liquid row
    /// (physics::solid::coupling_pressure has the measurement).
    #[default]
    Extrapolated,
}

impl Default for SolidNumerics {
    fn default() -> Self {
        SolidNumerics {
            alpha: 0.2,
            beta: 0.0,
            artificial_stress: 0.3,
            artificial_stress_power: 4,
            axis_alpha: 1.0,
            axis_beta: 1.0,
            axis_band: 6.0,
            coupling: Coupling::Extrapolated,
            renormalised_gradient: true,
            contact_range: 0.75,
            contact_strength: 1.0,
            contact_core: 0.3,
        }
    }
}

/// Damage and removal of the solid (case table `[solid.damage]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DamageSpec {
    /// Criterion: none, fracture_strain (D = eps_p / eps_f), johnson_cook (1985).
    pub model: DamageModel,
    /// Steps over which a failed particle's stress is ramped to zero before it is removed
    /// (default 5; no shock is injected).
    pub ramp_steps: u16,
}

impl DamageSpec {
    /// Factor on the stress of a particle `failing` steps into its ramp (0: intact):
    /// 1 - failing / ramp_steps, at least 0. The stress ramp releases the particle's load
    /// gradually so that no shock is injected.
    pub fn stress_factor(&self, failing: u16) -> f64 {
        (1.0 - f64::from(failing) / f64::from(self.ramp_steps.max(1))).max(0.0)
    }

    /// Factor on the stored (elastic and volumetric) energy of a particle with the counter
    /// `failing`: the stress factor of the last evaluation, which ran before the counter's
    /// latest increment, so that the particle's stored energy is what its ramped stress can
    /// still give back to its neighbours (the energy budget, simulation::energy). The
    /// difference the ramp makes is the `damage` ledger term.
    pub fn energy_factor(&self, failing: u16) -> f64 {
        self.stress_factor(failing.saturating_sub(1))
    }
}

impl Default for DamageSpec {
    fn default() -> Self {
        DamageSpec {
            model: DamageModel::None,
            ramp_steps: 5,
        }
    }
}

/// Absorbing faces of the solid (case table `[solid.absorbing]`): a Lysmer–Kuhlemeyer
/// viscous boundary (Lysmer & Kuhlemeyer 1969, J. Eng. Mech. Div. ASCE 95(EM4), 859-877),
/// the traction of an elastic half-space beyond the face for waves leaving it at normal
/// incidence:
///
///   t = sigma_ref . n - rho0 c_L (v . n) n - rho0 c_S (v - (v . n) n),
///
/// plus the far-field stress sigma_ref = -p_ref I the exterior holds (so a prestressed block
/// stays at rest). Exact for a plane longitudinal or shear wave at normal incidence, of any
/// shape including a step (a graded damping layer would stop the steady motion behind a
/// sustained load and reflect it). How it enters the SPH sums: see
/// `physics::solid::dashpot_acceleration`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Absorbing {
    /// z of an absorbing bottom face (outward normal -z), m.
    #[serde(default)]
    pub bottom: Option<f64>,
    /// r (or x) of an absorbing outer face (outward normal +r), m.
    #[serde(default)]
    pub outer: Option<f64>,
    /// Far-field pressure p_ref held by the exterior, Pa (default 0; sigma_ref = -p_ref I).
    #[serde(default)]
    pub pressure: f64,
}

impl Absorbing {
    /// Outward normals of the absorbing faces within `reach` of x (at most two: a corner).
    #[inline]
    pub fn faces_near(&self, x: DVec2, reach: f64) -> [Option<DVec2>; 2] {
        [
            self.bottom
                .filter(|&zb| x.y - zb < reach)
                .map(|_| DVec2::new(0.0, -1.0)),
            self.outer
                .filter(|&rb| rb - x.x < reach)
                .map(|_| DVec2::new(1.0, 0.0)),
        ]
    }
}

/// A solid particle removed by damage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RemovedParticle {
    /// Its id.
    pub id: u32,
    /// Position at removal, m.
    pub x: DVec2,
    /// Time of removal, s.
    pub time: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Plastic strain at removal.
    pub eps_p: f64,
}

/// Compensated (Kahan–Babuska) sum, so that removed + remaining mass equals the initial mass
/// to round-off however many particles are removed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KahanSum {
    sum: f64,
    c: f64,
}

impl KahanSum {
    /// Adds x.
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.c += (self.sum - t) + x;
        } else {
            self.c += (x - t) + self.sum;
        }
        self.sum = t;
    }
    /// The sum.
    pub fn value(&self) -> f64 {
        self.sum + self.c
    }
}

impl crate::output::bytes::Persist for KahanSum {
    fn put(&self, b: &mut Vec<u8>) {
        (self.sum, self.c).put(b);
    }
    fn get(d: &mut crate::output::bytes::Dec) -> Result<Self, String> {
        let (sum, c) = d.get()?;
        Ok(KahanSum { sum, c })
    }
}

/// The solid of a case: its material, numerics and prescribed-motion layers.
#[derive(Clone, Debug)]
pub struct SolidSetup {
    /// Material (strength, equation of state).
    pub material: SolidMaterial,
    /// Numerical parameters.
    pub numerics: SolidNumerics,
    /// Motion of the `indenter` layer, if any.
    pub indenter: Option<Indenter>,
    /// Damage and removal.
    pub damage: DamageSpec,
    /// Absorbing (dashpot) faces, if any.
    pub absorbing: Option<Absorbing>,
}

impl SolidSetup {
    /// Elastic energy a solid particle stores at density rho with deviatoric stress s, J:
    /// m e_vol(rho) + (m / rho) S:S / (4 G) (physics::energy), before any damage factor.
    pub fn stored_energy(&self, mass: f64, rho: f64, s: &SymTensor) -> f64 {
        let m = &self.material;
        mass * solid_volumetric_energy(m, rho)
            + mass / rho * deviatoric_energy_density(s, m.shear_modulus())
    }

    /// A solid of `material` with the default numerics, no indenter and no damage.
    pub fn new(material: SolidMaterial) -> Self {
        SolidSetup {
            material,
            numerics: SolidNumerics::default(),
            indenter: None,
            damage: DamageSpec::default(),
            absorbing: None,
        }
    }

    /// Phase of the indenter schedule at time t (always driving without an indenter).
    #[inline]
    pub fn phase(&self, t: f64) -> IndentPhase {
        self.indenter
            .map(|l| l.phase(t))
            .unwrap_or(IndentPhase::Driving)
    }

    /// J2 radial return of a trial deviator with the material's strength law at the room
    /// temperature (the thermal term is off by default, physics-notes §3.5-5).
    #[inline]
    pub fn return_map(&self, s_trial: SymTensor, eps_p: f64, dt: f64) -> ReturnResult {
        let m = &self.material;
        m.strength
            .return_map(s_trial, eps_p, dt, m.shear_modulus(), room_temperature(m))
    }

    /// Applies the prescribed components of a constrained layer's velocity at time t.
    #[inline]
    pub fn constrain(&self, kind: Kind, x: DVec2, v: &mut DVec2, t: f64) {
        match kind {
            Kind::Roller => v.y = 0.0,
            Kind::Indenter => {
                let Some(law) = self.indenter.as_ref() else {
                    return;
                };
                match law.phase(t) {
                    IndentPhase::Driving => {
                        v.y = law.velocity_z(x.x, t);
                        if law.sticking {
                            v.x = 0.0;
                        }
                    }
                    _ => *v = DVec2::ZERO,
                }
            }
            _ => {}
        }
    }
}

/// Temperature at which the strength law is evaluated, K (the Johnson–Cook room temperature;
/// the thermal term is off by default, so it only matters when a case turns it on).
fn room_temperature(m: &SolidMaterial) -> f64 {
    m.strength.johnson_cook().map_or(293.0, |jc| jc.t_room)
}
