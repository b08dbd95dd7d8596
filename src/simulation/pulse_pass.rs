//! Advancing the repeated-impact pulse train (boundary::pulses) once per step: the relaxation
//! bar compares the kinetic energy of the solid with its elastic strain energy
//! (observe::solid::solid_energy).

use super::Simulation;

impl Simulation {
    /// Moves the pulse train on at the end of a step (pulse -> relaxation -> next pulse).
    pub(super) fn advance_pulses(&mut self) {
        if self.pulses.is_none() {
            return;
        }
        let e = crate::observe::solid::solid_energy(self);
        let t = self.t;
        if let Some(p) = self.pulses.as_mut() {
            p.advance(t, e.kinetic, e.elastic);
        }
    }
}
