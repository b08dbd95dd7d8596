//! `cavisph bench`: full time steps (neighbour search, every SPH term, integration) timed on a
//! built-in case; prints one JSON line.

use crate::case::Case;
use crate::simulation::Simulation;

/// Runs the benchmark; returns the JSON line.
pub fn run(
    _case: &str,
    _resolution: Option<&str>,
    _threads: usize,
    _steps: u64,
) -> anyhow::Result<String> {
    anyhow::bail!("bench: not built yet")
}

#[allow(dead_code)]
fn _uses(_: &Case, _: &Simulation) {}
