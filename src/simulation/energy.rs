//! The energy budget (issue 7): the state energies of the liquid and solid particles and the
//! ledger of every work and dissipation term the integrator applies, so that
//!
//!   kinetic + internal - (sum of the ledger) = the initial energy
//!
//! holds up to the discretisation error, which `energy.csv` reports as `error`.
//!
//! Ledger terms, each the energy given to the particles' kinetic + internal energy (J; per
//! metre of depth in the planar geometry, per full ring in the axisymmetric one):
//! - `viscous`: artificial viscosity and solid damping (<= 0, dissipated);
//! - `external`: forces of wall, piston and wavemaker particles on the liquid, gravity, and
//!   the indenter layer's frozen traction during its release;
//! - `diffusion`: the density-diffusion term's change of the Tait internal energy;
//! - `artificial_stress`: the Gray–Monaghan–Swift pair forces;
//! - `plastic`: minus the plastic work S : d eps^p (dissipated);
//! - `constraint`: kinetic energy changed by the prescribed velocities of roller and
//!   indenter layers;
//! - `shifting`: Tait internal energy changed by the particle-shifting density correction;
//! - `removed`: minus the energy of particles removed by damage or with the released layer;
//! - `damage`: minus the stored energy a failing particle gives up as its stress is ramped
//!   to zero (its stored energy counts with the factor of its ramped stress,
//!   DamageSpec::energy_factor; each step books the factor's change times the stored energy,
//!   trapezoid over the step). The removal then takes only its kinetic energy;
//! - `cavitation`: with `numerics.tension_clamp`, minus the energy -p_min dV that the
//!   tension p_min puts into the voids opening inside the liquid (<= 0: the Tait internal
//!   energy a liquid particle would have gained below the clamp density goes to the voids;
//!   physics::eos::tension_clamp).
//!
//! Power terms (the first four) are computed in the one pair loop at every evaluation and
//! integrated with the trapezoid rule over each step, like the KDK kicks; the others are
//! exact per-step increments. The loops that compute them sum each fixed chunk of particles
//! (in memory order) and the chunk sums in order, with no per-particle buffer, so the budget
//! is bitwise independent of the thread count.

use super::{KahanSum, Simulation};
use crate::particles::Kind;
use crate::physics::energy::{
    deviatoric_energy_density, solid_volumetric_energy, tait_specific_energy,
};

/// Names of the ledger terms, in order.
pub const LEDGER_TERMS: [&str; 10] = [
    "viscous",
    "external",
    "diffusion",
    "artificial_stress",
    "plastic",
    "constraint",
    "shifting",
    "removed",
    "damage",
    "cavitation",
];

/// Per-particle increments of one step, in the order of `EnergyLedger::close_step`.
const INCREMENTS: [usize; 5] = [4, 5, 6, 8, 9];

/// Integrated work and dissipation.
#[derive(Clone, Copy, Debug, Default)]
pub struct EnergyLedger {
    /// Power sums of the last evaluation: viscous, external, diffusion, artificial stress, W.
    pub(super) last: [f64; 4],
    /// The terms of `LEDGER_TERMS`, J.
    pub(super) work: [KahanSum; 10],
}

impl EnergyLedger {
    /// Starts from the (summed) powers of the first evaluation.
    pub(super) fn start(&mut self, power: [f64; 4]) {
        self.last = power;
    }

    /// Adds one step: trapezoid rule on the summed powers (those of the step's evaluation,
    /// `now`, and of the previous one), plus the step's summed increments (plastic,
    /// constraint, shifting, damage, cavitation).
    pub(super) fn close_step(&mut self, dt: f64, now: [f64; 4], increments: [f64; 5]) {
        for ((w, last), now) in self.work.iter_mut().zip(self.last).zip(now) {
            w.add(0.5 * dt * (last + now));
        }
        self.last = now;
        // one step's increments: a plain sum (its round-off is far below the step's own
        // integration error); the running totals are compensated
        for (k, v) in INCREMENTS.into_iter().zip(increments) {
            self.work[k].add(v);
        }
    }

    /// Energy leaving with removed particles, J.
    pub(super) fn remove(&mut self, energy: f64) {
        self.work[7].add(-energy);
    }

    /// The ledger terms, J.
    pub fn terms(&self) -> [f64; 10] {
        self.work.map(|k| k.value())
    }
}

/// The state energies of the liquid and solid particles, J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateEnergy {
    /// sum m |v|^2 / 2 over liquid and solid particles (constrained layers included).
    pub kinetic: f64,
    /// sum m e_Tait(rho) over the liquid.
    pub tait: f64,
    /// sum m e_vol(rho) over the solid.
    pub solid_volumetric: f64,
    /// sum (m/rho) S:S/(4G) over the solid.
    pub solid_deviatoric: f64,
    /// Liquid-solid penalty contact potential sum mu phi(r) over the pairs in contact
    /// (physics::solid::contact_potential), a pair energy: `particle_energy` leaves it 0.
    pub contact: f64,
}

impl StateEnergy {
    /// Kinetic plus internal plus contact, J.
    pub fn total(&self) -> f64 {
        self.kinetic + self.tait + self.solid_volumetric + self.solid_deviatoric + self.contact
    }
}

impl Simulation {
    /// Kinetic, Tait, solid volumetric and deviatoric elastic energy of particle i, J (zero
    /// for boundary particles, which are outside the budget).
    pub fn particle_energy(&self, i: usize) -> StateEnergy {
        let p = &self.parts;
        let (m, rho) = (p.mass[i], p.rho[i]);
        let kind = p.kind[i];
        let kinetic = 0.5 * m * p.v[i].length_squared();
        match (kind, self.setup.solid.as_ref()) {
            (Kind::Fluid, _) => StateEnergy {
                kinetic,
                tait: m * tait_specific_energy(&self.setup.tait, self.setup.p_min, rho),
                ..Default::default()
            },
            (k, Some(sd)) if k.is_solid() => {
                // a failing particle stores only what its ramped stress can give back
                let phi = sd.damage.energy_factor(p.failing[i]);
                StateEnergy {
                    kinetic,
                    solid_volumetric: phi * m * solid_volumetric_energy(&sd.material, rho),
                    solid_deviatoric: phi * m / rho
                        * deviatoric_energy_density(&p.stress[i], sd.material.shear_modulus()),
                    ..Default::default()
                }
            }
            _ => StateEnergy::default(),
        }
    }

    /// The state energies summed over the owned particles (memory order), J.
    pub fn state_energy(&self) -> StateEnergy {
        let mut s = [KahanSum::default(); 4];
        for i in 0..self.parts.n_owned {
            let e = self.particle_energy(i);
            for (k, v) in
                s.iter_mut()
                    .zip([e.kinetic, e.tait, e.solid_volumetric, e.solid_deviatoric])
            {
                k.add(v);
            }
        }
        StateEnergy {
            kinetic: s[0].value(),
            tait: s[1].value(),
            solid_volumetric: s[2].value(),
            solid_deviatoric: s[3].value(),
            contact: self.contact_energy,
        }
    }

    /// The energy ledger.
    pub fn energy_ledger(&self) -> &EnergyLedger {
        &self.energy
    }
}
