//! Advancing the repeated-impact pulse train (boundary::pulses) once per step: the relaxation
//! bar compares the kinetic energy of the solid with its elastic strain energy
//! (observe::solid::solid_energy); each completed impact records its max eps_p and the
//! removed mass, so the whole record is part of the simulation state (and of a restart).

use super::Simulation;

impl Simulation {
    /// Moves the pulse train on at the end of a step (pulse -> relaxation -> next pulse).
    pub(super) fn advance_pulses(&mut self) {
        if self.pulses.is_none() {
            return;
        }
        let e = crate::observe::solid::solid_energy(self);
        let t = self.t;
        let Some(p) = self.pulses.as_mut() else {
            return;
        };
        if p.advance(t, e.kinetic, e.elastic) {
            // an impact completed: its plastic strain and mass-loss record
            let remaining = crate::observe::impacts::max_plastic_strain_remaining(self);
            let max = self
                .removed
                .iter()
                .map(|r| r.eps_p)
                .fold(remaining, f64::max);
            let loss = self.removed_mass();
            if let Some(l) = self.pulses.as_mut().and_then(|p| p.log.last_mut()) {
                l.max_eps_p = max;
                l.max_eps_p_remaining = remaining;
                l.mass_loss = loss;
            }
        }
    }
}
