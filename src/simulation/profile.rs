//! Wall-clock time spent in each stage of the time step, for `cavisph bench`'s profile.
//! Reading the clock never feeds back into the state: the trajectory is independent of it.

use std::time::Instant;

/// The stages of one time step, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// First half kick, drift and shift, and the predicted velocity, density and stress
    /// for the evaluation (owned particles, one pass).
    KickDrift = 0,
    /// Cell sort of the owned particles (when enough have changed cell).
    Sort,
    /// Halo (periodic, axis and slip-plane images) built and refreshed.
    Halo,
    /// Cell-linked list, with the equation of state run beside its sequential counting
    /// sort (the two overlap, so this stage's time holds both).
    Grid,
    /// Equation of state (pressure, sound speed, area, solid stress): since session 16 it
    /// runs inside the Grid stage, and nothing is booked here (0; the stage stays so that
    /// the bench's profile keeps its keys).
    EquationOfState,
    /// Boundary particles' pressures (walls, pistons, wavemaker).
    BoundaryPass,
    /// The pair loop of liquid and solid (forces, continuity, stress rates).
    ForcePass,
    /// Second half kick, return mapping, damage, removal, diagnostics and the next dt.
    KickCheck,
}

/// Names of the stages, in `Stage` order.
pub const STAGE_NAMES: [&str; 8] = [
    "kick_drift",
    "sort",
    "halo",
    "grid",
    "equation_of_state",
    "boundary_pass",
    "force_pass",
    "kick_check",
];

/// Seconds accumulated per stage since the last reset.
#[derive(Clone, Debug)]
pub struct StageClock {
    seconds: [f64; 8],
    last: Instant,
}

impl Default for StageClock {
    fn default() -> Self {
        Self {
            seconds: [0.0; 8],
            last: Instant::now(),
        }
    }
}

impl StageClock {
    /// Starts timing the next stage from now.
    #[inline]
    pub fn start(&mut self) {
        self.last = Instant::now();
    }

    /// Books the time since the last lap (or start) to `stage`.
    #[inline]
    pub fn lap(&mut self, stage: Stage) {
        let now = Instant::now();
        self.seconds[stage as usize] += (now - self.last).as_secs_f64();
        self.last = now;
    }

    /// Clears the accumulated times.
    pub fn reset(&mut self) {
        self.seconds = [0.0; 8];
    }

    /// (name, seconds) of every stage.
    pub fn stages(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        STAGE_NAMES
            .iter()
            .copied()
            .zip(self.seconds.iter().copied())
    }
}
