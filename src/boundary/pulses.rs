//! Repeated impact loads (issue 4): N surface pressure pulses on the solid's top surface,
//!
//!   p(x, t) = p_k exp(-(x - x_k)^2 / (2 s^2)) sin^2(pi (t - t_k) / tau),  t_k <= t <= t_k + tau,
//!
//! the idealised impact of a collapsing cavitation bubble as used to reproduce pits
//! (Gaussian pressure field of a given peak and width: Roy, Franc & Fivel 2015, J. Appl.
//! Phys. 118, 164905). Defaults p_max = 2 GPa, s = 25 um, tau = 50 ns (issue 4).
//!
//! Placement (case key `pulses.placement`):
//! - `spot`: every pulse at x = `x` with the amplitude `p_max`. In an axisymmetric case the
//!   spot must be the axis (x = 0): an off-axis pulse in an (r, z) model is a ring load, not a
//!   spot, so it is rejected rather than mislabelled.
//! - `random`: positions uniform over the segment [center - radius, center + radius], peak
//!   amplitudes p_k = p_max X_k with X_k exponentially distributed (mean 1), truncated at
//!   `amplitude_cap` (inverse CDF of the truncated law, one draw per pulse), from a seeded
//!   generator (splitmix64, Steele, Lea & Flood 2014, OOPSLA '14), so a run is reproducible.
//!   Impact-load spectra measured in erosive cavitating flows are close to exponential
//!   (Franc, Riondet, Karimi & Chahine 2011, J. Fluids Eng. 133, 121301). This placement
//!   needs `geometry = "planar"`: in an axisymmetric model a pulse at r > 0 loads the whole
//!   ring of radius r (its total force grows with r and every ring is centred on the axis),
//!   which is not a random field of spots; the planar model (plane strain) turns each pulse
//!   into a line load along the depth direction, but its positions are statistically
//!   homogeneous along the surface, as random impacts are. The "disc" of the issue is the
//!   segment here.
//!
//! The pulse acts as a surface traction -p n on the top surface. It reuses the solid's
//! per-particle surface normal n_a = -h sum_b V_b grad W_ab over solid neighbours (the one
//! computed in the solid pair loop, ~0.5 at a flat surface, ~0 in the bulk): a solid particle
//! whose normal points up (n_y > 0) gets the body acceleration
//!
//!   a_a = -p(x_a, t) n_a / (rho_a h K),   K = (dx / h) sum_j n_j,y,
//!
//! K the sum of the normals down one column of the flat lattice (`flat_surface_moment`), so
//! that on a flat surface sum_a m_a a_a = -integral p dA exactly (the discrete form of the
//! continuum identity that grad of the colour function is -n delta_surface; the particle sum
//! only sees about half the jump, which K corrects). The load follows the surface (also into a
//! pit) and needs no extra pair loop.
//!
//! Between pulses the solid relaxes: mass-proportional damping a -= zeta v (`damping`) acts
//! only in the relaxation phases, until the kinetic energy of the solid is at most
//! `energy_ratio` (1e-3) times its elastic strain energy, continuously over `relax_window`
//! (a single time at which KE/E_el dips below the bar can be the turning point of a standing
//! mode); stress, eps_p and damage are carried on to the next pulse. A relaxation that has not
//! met the bar after `relax_max` ends anyway and is flagged (`relaxed = false`).
//!
//! The same relaxation, without any pulse, is the train of `PulseTrain::relaxation_only`
//! (case table `[relaxation]`, `RelaxSpec`): it starts in its relaxation phase at t = 0 and
//! finishes when that ends. The repeated collapses of issue 6 run it on the solid between two
//! collapses (validate::bubble_near_wall::relaxation_case), so that both uses share one
//! state machine, one damping term in the solid pass and one checkpoint record.

use crate::kernel::{Kernel, KernelEval};
use crate::output::bytes::{Dec, Persist};
use crate::random;
use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Where the pulses hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// Every pulse at `x` with amplitude `p_max`.
    #[default]
    Spot,
    /// Uniform positions over [center - radius, center + radius], exponential amplitudes.
    Random,
}

/// The pulse train (case table `[pulses]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulseSpec {
    /// Number of pulses N (>= 1).
    pub count: u32,
    /// Peak pressure (spot) or mean peak pressure (random, before truncation), Pa.
    #[serde(default = "default_p_max")]
    pub p_max: f64,
    /// Gaussian width s, m.
    #[serde(default = "default_s")]
    pub s: f64,
    /// Pulse duration tau, s.
    #[serde(default = "default_tau")]
    pub tau: f64,
    /// `spot` or `random`.
    #[serde(default)]
    pub placement: Placement,
    /// Spot position x (or r), m.
    #[serde(default)]
    pub x: f64,
    /// Random: centre of the segment, m.
    #[serde(default)]
    pub center: f64,
    /// Random: half-length of the segment, m.
    #[serde(default)]
    pub radius: f64,
    /// Random: seed of the generator.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Random: amplitudes are truncated at amplitude_cap p_max.
    #[serde(default = "default_cap")]
    pub amplitude_cap: f64,
    /// Mass-proportional damping rate of the relaxation phases, 1/s. Default 5e7: it
    /// overdamps the lowest modes of the sub-millimetre blocks of the impact cases (damping
    /// ratio zeta/(2 omega) >= 1 for omega <= 2.5e7 rad/s; a 0.3 mm A-2205 block's lowest
    /// modes are near pi c_T / (2 H) = 1.6e7 rad/s) and leaves the higher ones to the
    /// artificial viscosity. Measured (cases/repeated_impacts.toml, dx = 6.25 um): the bar is
    /// first met about 0.3 us after the pulse with 5e7 and 0.5 us with 2e7. An elastic
    /// specimen has no residual stress, E_el -> 0 with KE, and its relaxations end at
    /// `relax_max` (flagged).
    #[serde(default = "default_damping")]
    pub damping: f64,
    /// Relaxed when kinetic / elastic strain energy of the solid is at most this.
    #[serde(default = "default_ratio")]
    pub energy_ratio: f64,
    /// ... continuously over this time, s.
    #[serde(default = "default_window")]
    pub relax_window: f64,
    /// Longest relaxation, s; after it the next pulse starts anyway (flagged).
    #[serde(default = "default_relax_max")]
    pub relax_max: f64,
}

fn default_p_max() -> f64 {
    2e9
}
fn default_s() -> f64 {
    25e-6
}
fn default_tau() -> f64 {
    50e-9
}
fn default_seed() -> u64 {
    1
}
fn default_cap() -> f64 {
    2.5
}
fn default_damping() -> f64 {
    5e7
}
fn default_ratio() -> f64 {
    1e-3
}
fn default_window() -> f64 {
    0.1e-6
}
fn default_relax_max() -> f64 {
    5e-6
}

/// A bad `[pulses]` value: (key below `pulses.`, value as written, reason).
pub type PulseError = (&'static str, String, String);

/// The damped relaxation of the solid (case table `[relaxation]` or `[repeat.relaxation]`;
/// the same keys and defaults as the relaxation keys of `[pulses]`, see `PulseSpec`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RelaxSpec {
    /// Mass-proportional damping rate, 1/s (a -= damping v).
    #[serde(default = "default_damping")]
    pub damping: f64,
    /// Relaxed when kinetic / elastic strain energy of the solid is at most this.
    #[serde(default = "default_ratio")]
    pub energy_ratio: f64,
    /// ... continuously over this time, s.
    #[serde(default = "default_window")]
    pub relax_window: f64,
    /// Longest relaxation, s; after it the relaxation ends anyway (flagged).
    #[serde(default = "default_relax_max")]
    pub relax_max: f64,
}

impl Default for RelaxSpec {
    fn default() -> Self {
        RelaxSpec {
            damping: default_damping(),
            energy_ratio: default_ratio(),
            relax_window: default_window(),
            relax_max: default_relax_max(),
        }
    }
}

/// One step of the relaxation bar: whether it is met, and the stretch below it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RelaxStep {
    /// Still relaxing; first time of the current stretch below the bar.
    Continue {
        /// Start of the stretch below the bar (None: above it now).
        below: Option<f64>,
    },
    /// The relaxation is over at this step.
    Done {
        /// Kinetic / elastic energy at the end.
        ratio: f64,
        /// The bar was met (false: ended by `relax_max`).
        relaxed: bool,
    },
}

impl RelaxSpec {
    /// Checks the values (keys as below the table).
    pub fn check(&self) -> Result<(), PulseError> {
        let bad = |k: &'static str, v: f64, why: &str| Err((k, v.to_string(), why.to_string()));
        if !(self.relax_max > 0.0 && self.relax_max.is_finite()) {
            return bad(
                "relax_max",
                self.relax_max,
                "must be a positive finite number",
            );
        }
        for (k, v) in [
            ("damping", self.damping),
            ("relax_window", self.relax_window),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(k, v, "must be finite and >= 0");
            }
        }
        if !(self.energy_ratio > 0.0 && self.energy_ratio < 1.0) {
            return bad("energy_ratio", self.energy_ratio, "must lie in (0, 1)");
        }
        Ok(())
    }

    /// The bar at the end of a step at time t of a relaxation that began at t0, below the bar
    /// since `below`: KE <= energy_ratio E_el held for `relax_window`, or t - t0 >= relax_max.
    /// An unstressed solid (E_el = 0) counts as above the bar (its ratio is infinite).
    pub fn step(
        &self,
        t: f64,
        t0: f64,
        below: Option<f64>,
        kinetic: f64,
        elastic: f64,
    ) -> RelaxStep {
        let ratio = if elastic > 0.0 {
            kinetic / elastic
        } else {
            f64::INFINITY
        };
        let below = if ratio <= self.energy_ratio {
            Some(below.unwrap_or(t))
        } else {
            None
        };
        let relaxed = below.is_some_and(|b| t - b >= self.relax_window);
        if relaxed || t - t0 >= self.relax_max {
            RelaxStep::Done { ratio, relaxed }
        } else {
            RelaxStep::Continue { below }
        }
    }
}

impl PulseSpec {
    /// Checks the values against the geometry and the lateral extent [lo, hi] of the solid's
    /// top surface (x, or r).
    pub fn check(&self, axisymmetric: bool, lo: f64, hi: f64) -> Result<(), PulseError> {
        let bad = |k: &'static str, v: f64, why: &str| Err((k, v.to_string(), why.to_string()));
        if self.count == 0 {
            return Err(("count", "0".into(), "must be >= 1".into()));
        }
        for (k, v) in [
            ("p_max", self.p_max),
            ("s", self.s),
            ("tau", self.tau),
            ("amplitude_cap", self.amplitude_cap),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(k, v, "must be a positive finite number");
            }
        }
        self.relaxation().check()?;
        let outside = |v: f64| !(v >= lo && v <= hi);
        let extent = format!("the solid's top surface spans [{lo:e}, {hi:e}] m");
        match self.placement {
            Placement::Spot => {
                if axisymmetric && self.x != 0.0 {
                    return bad(
                        "x",
                        self.x,
                        "an axisymmetric spot must be the axis (x = 0): off the axis a pulse is a ring load (use geometry = \"planar\")",
                    );
                }
                if !self.x.is_finite() || outside(self.x) {
                    return bad(
                        "x",
                        self.x,
                        &format!("the pulse lies outside the surface: {extent}"),
                    );
                }
            }
            Placement::Random => {
                if axisymmetric {
                    return Err((
                        "placement",
                        "\"random\"".into(),
                        "needs geometry = \"planar\": off the axis an axisymmetric pulse is a ring load".into(),
                    ));
                }
                if !(self.radius > 0.0 && self.radius.is_finite()) {
                    return bad("radius", self.radius, "must be a positive finite number");
                }
                if !self.center.is_finite() || outside(self.center) {
                    return bad(
                        "center",
                        self.center,
                        &format!("the pulses lie outside the surface: {extent}"),
                    );
                }
                if outside(self.center - self.radius) || outside(self.center + self.radius) {
                    return bad(
                        "radius",
                        self.radius,
                        &format!(
                            "pulses at center +- radius = [{:e}, {:e}] m would lie outside the surface: {extent}",
                            self.center - self.radius,
                            self.center + self.radius
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    /// The relaxation keys of the table.
    pub fn relaxation(&self) -> RelaxSpec {
        RelaxSpec {
            damping: self.damping,
            energy_ratio: self.energy_ratio,
            relax_window: self.relax_window,
            relax_max: self.relax_max,
        }
    }

    /// The N pulses (position, peak amplitude), drawn once from the seed.
    pub fn draw(&self) -> Vec<Impact> {
        match self.placement {
            Placement::Spot => vec![
                Impact {
                    x: self.x,
                    p_max: self.p_max
                };
                self.count as usize
            ],
            Placement::Random => {
                let mut rng = self.seed;
                let tail = 1.0 - (-self.amplitude_cap).exp();
                (0..self.count)
                    .map(|_| {
                        let u = random::unit(&mut rng);
                        let v = random::unit(&mut rng);
                        Impact {
                            x: self.center + self.radius * (2.0 * u - 1.0),
                            p_max: self.p_max * truncated_exponential(v, tail),
                        }
                    })
                    .collect()
            }
        }
    }

    /// Total impulse of one pulse of peak p on a flat surface, N s (planar: per m of depth;
    /// axisymmetric on the axis: of the whole spot):
    /// planar p sqrt(2 pi) s tau / 2, axisymmetric p 2 pi s^2 tau / 2 (mean of sin^2 is 1/2).
    pub fn impulse(&self, p: f64, axisymmetric: bool) -> f64 {
        let area = if axisymmetric {
            2.0 * PI * self.s * self.s
        } else {
            (2.0 * PI).sqrt() * self.s
        };
        p * area * 0.5 * self.tau
    }
}

/// X = -ln(1 - v (1 - e^-c)): the inverse CDF of the unit exponential truncated at c, with
/// tail = 1 - e^-c and v uniform in [0, 1).
#[inline]
pub fn truncated_exponential(v: f64, tail: f64) -> f64 {
    -(1.0 - v * tail).ln()
}

/// One pulse: where and how strong.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impact {
    /// Position x (or r), m.
    pub x: f64,
    /// Peak pressure p_k, Pa.
    pub p_max: f64,
}

/// K = (dx / h) sum_j n_j,y of the flat lattice: rows j = 0, 1, ... below a flat free surface,
/// n_j = -h sum_b V_b grad W over the half-lattice (V_b = dx^2), so that sum_j dx^2 n_j,y /
/// (h K) = dx: the traction of one column is p dx (per unit depth) exactly at rest.
pub fn flat_surface_moment(kernel: Kernel, h: f64, dx: f64) -> f64 {
    let ke = KernelEval::new(kernel, h);
    let support = kernel.support(h);
    let reach = (support / dx).ceil() as i64 + 1;
    let mut k = 0.0;
    for j in 0..=reach {
        let xa = DVec2::new(0.0, -(j as f64) * dx);
        let mut g = DVec2::ZERO;
        for jb in 0..=(j + reach) {
            for ib in -reach..=reach {
                let xb = DVec2::new(ib as f64 * dx, -(jb as f64) * dx);
                let xab = xa - xb;
                let r = xab.length();
                if r == 0.0 || r >= support {
                    continue;
                }
                g += xab * (ke.w_and_f(r).1 * dx * dx);
            }
        }
        k += -h * g.y;
    }
    k * dx / h
}

/// The load of the active pulse at one time: what the solid pair loop needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulseLoad {
    /// Pulse position, m.
    pub x0: f64,
    /// Amplitude p_k sin^2(pi (t - t_k)/tau) at this time, Pa.
    pub p: f64,
    /// 1 / (2 s^2), 1/m^2.
    pub inv_2s2: f64,
    /// 1 / (h K), 1/m.
    pub inv_hk: f64,
}

impl PulseLoad {
    /// Body acceleration of a solid particle at x with surface normal n (-h sum V grad W) and
    /// density rho: -p(x) n / (rho h K) where the surface faces up (n_y > 0), else 0.
    #[inline]
    pub fn acceleration(&self, x: DVec2, normal: DVec2, rho: f64) -> DVec2 {
        if normal.y <= 0.0 {
            return DVec2::ZERO;
        }
        let d = x.x - self.x0;
        let p = self.p * (-d * d * self.inv_2s2).exp();
        -normal * (p * self.inv_hk / rho)
    }
}

/// Where the train is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PulsePhase {
    /// Pulse `index` is on since t0.
    Loading {
        /// Start of the pulse, s.
        t0: f64,
    },
    /// Relaxing after pulse `index` since t0; below the energy bar since `below`.
    Relaxing {
        /// Start of the relaxation, s.
        t0: f64,
        /// First time of the current stretch below the bar, s.
        below: Option<f64>,
    },
    /// All pulses applied and relaxed.
    Finished,
}

/// One completed impact (pulse and relaxation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactLog {
    /// Start of the pulse, s.
    pub t_start: f64,
    /// End of the relaxation, s.
    pub t_end: f64,
    /// Kinetic / elastic energy of the solid at the end of the relaxation.
    pub energy_ratio: f64,
    /// Elastic strain energy of the solid at the end of the relaxation, J.
    pub elastic: f64,
    /// Max eps_p of the specimen at the end, removed particles included (set by the
    /// simulation when the impact completes).
    pub max_eps_p: f64,
    /// Max eps_p of the particles still in the specimen at the end.
    pub max_eps_p_remaining: f64,
    /// Cumulative removed mass at the end, kg.
    pub mass_loss: f64,
    /// The energy bar was met (false: ended by `relax_max`).
    pub relaxed: bool,
}

/// The pulse train of a run: the drawn pulses and the state machine pulse -> relaxation ->
/// next pulse, advanced once per step by the simulation.
#[derive(Clone, Debug)]
pub struct PulseTrain {
    /// The case's table.
    pub spec: PulseSpec,
    /// The pulses, in order.
    pub impacts: Vec<Impact>,
    /// Index of the current pulse.
    pub index: usize,
    /// Current phase.
    pub phase: PulsePhase,
    /// Completed impacts.
    pub log: Vec<ImpactLog>,
    inv_hk: f64,
}

impl PulseTrain {
    /// The train of a case at smoothing length h and spacing dx, first pulse starting at t = 0.
    pub fn new(spec: PulseSpec, kernel: Kernel, h: f64, dx: f64) -> Self {
        PulseTrain {
            impacts: spec.draw(),
            spec,
            index: 0,
            phase: PulsePhase::Loading { t0: 0.0 },
            log: Vec::new(),
            inv_hk: 1.0 / (h * flat_surface_moment(kernel, h, dx)),
        }
    }

    /// A relaxation alone (case table `[relaxation]`): one null impact (p_max = 0) whose
    /// relaxation phase starts at t = 0, so the train damps the solid from its initial state
    /// until the bar of `relax` is met (or `relax_max`), then finishes with one log record.
    pub fn relaxation_only(relax: RelaxSpec) -> Self {
        let spec = PulseSpec {
            count: 1,
            p_max: 0.0,
            s: default_s(),
            tau: default_tau(),
            placement: Placement::Spot,
            x: 0.0,
            center: 0.0,
            radius: 0.0,
            seed: default_seed(),
            amplitude_cap: default_cap(),
            damping: relax.damping,
            energy_ratio: relax.energy_ratio,
            relax_window: relax.relax_window,
            relax_max: relax.relax_max,
        };
        PulseTrain {
            impacts: vec![Impact { x: 0.0, p_max: 0.0 }],
            spec,
            index: 0,
            phase: PulsePhase::Relaxing {
                t0: 0.0,
                below: None,
            },
            log: Vec::new(),
            inv_hk: 0.0,
        }
    }

    /// The load at time t (None outside a pulse).
    pub fn load_at(&self, t: f64) -> Option<PulseLoad> {
        let PulsePhase::Loading { t0 } = self.phase else {
            return None;
        };
        let imp = self.impacts[self.index];
        let tl = (t - t0).clamp(0.0, self.spec.tau);
        Some(PulseLoad {
            x0: imp.x,
            p: imp.p_max * (PI * tl / self.spec.tau).sin().powi(2),
            inv_2s2: 0.5 / (self.spec.s * self.spec.s),
            inv_hk: self.inv_hk,
        })
    }

    /// Damping rate at the current phase, 1/s (only while relaxing).
    pub fn damping(&self) -> f64 {
        match self.phase {
            PulsePhase::Relaxing { .. } => self.spec.damping,
            _ => 0.0,
        }
    }

    /// All pulses applied and relaxed.
    pub fn finished(&self) -> bool {
        self.phase == PulsePhase::Finished
    }

    /// Advances the state machine at the end of a step at time t, with the solid's kinetic
    /// and elastic strain energies; true when an impact (pulse + relaxation) completed.
    pub fn advance(&mut self, t: f64, kinetic: f64, elastic: f64) -> bool {
        let done = self.log.len();
        self.step_phase(t, kinetic, elastic);
        self.log.len() > done
    }

    fn step_phase(&mut self, t: f64, kinetic: f64, elastic: f64) {
        match self.phase {
            PulsePhase::Loading { t0 } => {
                if t - t0 >= self.spec.tau {
                    self.phase = PulsePhase::Relaxing { t0: t, below: None };
                }
            }
            PulsePhase::Relaxing { t0, below } => {
                match self.spec.relaxation().step(t, t0, below, kinetic, elastic) {
                    RelaxStep::Continue { below } => {
                        self.phase = PulsePhase::Relaxing { t0, below };
                    }
                    RelaxStep::Done { ratio, relaxed } => {
                        let t_start = self.log.last().map_or(0.0, |l| l.t_end);
                        self.log.push(ImpactLog {
                            t_start,
                            t_end: t,
                            energy_ratio: ratio,
                            elastic,
                            max_eps_p: 0.0,
                            max_eps_p_remaining: 0.0,
                            mass_loss: 0.0,
                            relaxed,
                        });
                        self.index += 1;
                        self.phase = if self.index < self.impacts.len() {
                            PulsePhase::Loading { t0: t }
                        } else {
                            PulsePhase::Finished
                        };
                    }
                }
            }
            PulsePhase::Finished => {}
        }
    }
}

impl Persist for ImpactLog {
    fn put(&self, b: &mut Vec<u8>) {
        (self.t_start, self.t_end, self.energy_ratio).put(b);
        (self.elastic, self.max_eps_p, self.max_eps_p_remaining).put(b);
        (self.mass_loss, self.relaxed).put(b);
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        let (t_start, t_end, energy_ratio) = d.get()?;
        let (elastic, max_eps_p, max_eps_p_remaining) = d.get()?;
        let (mass_loss, relaxed) = d.get()?;
        Ok(ImpactLog {
            t_start,
            t_end,
            energy_ratio,
            elastic,
            max_eps_p,
            max_eps_p_remaining,
            mass_loss,
            relaxed,
        })
    }
}

impl PulseTrain {
    /// Appends the dynamic state (current pulse, phase, completed impacts) for a restart
    /// checkpoint; the pulses themselves are drawn again from the case.
    pub fn put_state(&self, b: &mut Vec<u8>) {
        self.index.put(b);
        let (tag, t0, below) = match self.phase {
            PulsePhase::Loading { t0 } => (0u32, t0, None),
            PulsePhase::Relaxing { t0, below } => (1, t0, below),
            PulsePhase::Finished => (2, 0.0, None),
        };
        (tag, t0, below).put(b);
        self.log.put(b);
    }

    /// Reads the state written by `put_state`.
    pub fn get_state(&mut self, d: &mut Dec) -> Result<(), String> {
        self.index = d.get()?;
        let (tag, t0, below): (u32, f64, Option<f64>) = d.get()?;
        self.phase = match tag {
            0 => PulsePhase::Loading { t0 },
            1 => PulsePhase::Relaxing { t0, below },
            2 => PulsePhase::Finished,
            _ => return Err(format!("pulse train: unknown phase {tag}")),
        };
        self.log = d.get()?;
        if self.index > self.impacts.len() || self.log.len() != self.index {
            return Err("pulse train: state does not match the case's pulses".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> PulseSpec {
        toml::from_str("count = 3").unwrap()
    }

    #[test]
    fn flat_surface_traction_sums_to_the_pressure() {
        // the particle sums see about half the jump of the colour function at a flat
        // surface (the continuum half-space value is 1/2)
        let (dx, h) = (5e-6, 8e-6);
        let k = flat_surface_moment(Kernel::WendlandC2, h, dx);
        assert!(k > 0.3 && k < 0.7, "{k}");
    }

    #[test]
    fn truncated_exponential_has_the_closed_form_mean() {
        let c: f64 = 2.5;
        let tail = 1.0 - (-c).exp();
        let n = 200_000;
        let mean: f64 = (0..n)
            .map(|i| truncated_exponential((i as f64 + 0.5) / n as f64, tail))
            .sum::<f64>()
            / n as f64;
        let exact = (1.0 - (1.0 + c) * (-c).exp()) / tail;
        assert!((mean - exact).abs() < 1e-6, "{mean} vs {exact}");
        assert!(truncated_exponential(1.0 - 1e-16, tail) <= c + 1e-9);
    }

    #[test]
    fn random_draw_is_seeded_and_inside_the_segment() {
        let s = PulseSpec {
            placement: Placement::Random,
            radius: 1e-4,
            count: 50,
            ..spec()
        };
        let a = s.draw();
        assert_eq!(a, s.draw());
        assert!(a.iter().all(|i| i.x.abs() <= 1e-4 && i.p_max > 0.0));
        assert!(a.iter().all(|i| i.p_max <= 2.5 * s.p_max * (1.0 + 1e-12)));
        let b = PulseSpec { seed: 2, ..s }.draw();
        assert_ne!(a, b);
    }

    #[test]
    fn train_goes_pulse_relax_pulse_and_finishes() {
        let mut tr = PulseTrain::new(spec(), Kernel::WendlandC2, 8e-6, 5e-6);
        let tau = tr.spec.tau;
        assert!(tr.load_at(0.5 * tau).unwrap().p > 0.99 * tr.spec.p_max);
        tr.advance(tau, 1.0, 1.0);
        assert!(tr.load_at(1.1 * tau).is_none());
        assert_eq!(tr.damping(), tr.spec.damping);
        // below the bar, but not yet for the whole window
        tr.advance(2.0 * tau, 1e-4, 1.0);
        assert_eq!(tr.index, 0);
        tr.advance(2.0 * tau + tr.spec.relax_window, 1e-4, 1.0);
        assert_eq!(tr.index, 1);
        assert!(tr.log[0].relaxed);
        // the second never relaxes: ended by relax_max, flagged
        let t1 = 2.0 * tau + tr.spec.relax_window;
        tr.advance(t1 + tau, 1.0, 1.0);
        tr.advance(t1 + tau + tr.spec.relax_max, 1.0, 1.0);
        assert_eq!(tr.index, 2);
        assert!(!tr.log[1].relaxed);
        assert_eq!(tr.damping(), 0.0);
    }

    #[test]
    fn relaxation_only_train_damps_from_the_start_and_finishes_once() {
        let r = RelaxSpec::default();
        let mut tr = PulseTrain::relaxation_only(r);
        assert!(tr.load_at(0.0).is_none());
        assert_eq!(tr.damping(), r.damping);
        // above the bar: goes on
        assert!(!tr.advance(1e-8, 1.0, 1.0));
        // below the bar for the whole window: done, relaxed, finished
        assert!(!tr.advance(2e-8, 1e-4, 1.0));
        assert!(tr.advance(2e-8 + r.relax_window, 1e-4, 1.0));
        assert!(tr.finished() && tr.log.len() == 1 && tr.log[0].relaxed);
        assert_eq!(tr.damping(), 0.0);
        // and its state survives a checkpoint
        let mut b = Vec::new();
        tr.put_state(&mut b);
        let mut back = PulseTrain::relaxation_only(r);
        back.get_state(&mut Dec::new(&b)).unwrap();
        assert!(back.finished() && back.log == tr.log);
        // an unstressed solid never meets the bar: ended by relax_max, flagged
        let mut tr = PulseTrain::relaxation_only(r);
        assert!(tr.advance(r.relax_max, 0.0, 0.0));
        assert!(!tr.log[0].relaxed);
    }
}
