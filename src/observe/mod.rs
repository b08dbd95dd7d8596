//! Observers: quantities measured from the particle state during a run.

pub mod collapse;
pub mod impacts;
pub mod solid;

use crate::particles::Kind;
use crate::simulation::Simulation;
use glam::DVec2;

/// Equivalent-volume radius of the void (vacuum bubble): R_eq = (3 V_void / 4 pi)^(1/3).
///
/// V_void = V_enclosed - (sum of particle volumes), the particle volumes being true ring
/// volumes m/rho. The enclosing volume is a control sphere fixed in space around the bubble
/// centre, with a smooth edge: particle a counts with weight phi(|x_a - c|), phi = 1 inside
/// `a`, a cosine taper to 0 over `w` (defaults a = 2.5 R0, w = R0, well inside the liquid).
/// Since the control volume does not move, V_void(t) = V0 - [S(t) - S(0)] with
/// S = sum_a phi_a m_a/rho_a over the liquid: exact at t = 0, independent of how the outer
/// boundary (wall, wavemaker shell) moves or compresses, and free of jumps when particles
/// cross its edge. (With the whole domain as the enclosing volume, the void -- 1/343 of the
/// domain -- is the difference of two large numbers; at a moving wavemaker shell the
/// boundary gap compresses with the pressure and drifted V_void by 10 % of V0 at coarse.)
#[derive(Clone, Debug)]
pub struct BubbleObserver {
    /// Initial radius R0, m.
    pub r0: f64,
    /// Bubble centre, m.
    pub center: DVec2,
    /// Samples (t, R_eq).
    pub history: Vec<(f64, f64)>,
    /// Smallest R_eq so far and its time.
    pub r_min: (f64, f64),
    /// Control sphere: full-weight radius and taper width, m.
    pub control: (f64, f64),
    s0: f64,
}

/// Weight of a control sphere around a bubble: 1 within radius a, a cosine taper to 0 over
/// the width w beyond it (smooth, so particles crossing its edge add no jumps to the sums).
#[inline]
pub fn control_weight(d: f64, a: f64, w: f64) -> f64 {
    if d <= a {
        1.0
    } else if d >= a + w {
        0.0
    } else {
        0.5 * (1.0 + (std::f64::consts::PI * (d - a) / w).cos())
    }
}

impl BubbleObserver {
    /// Starts observing a bubble of radius r0 centred at `center`, with the default control
    /// sphere (2.5 R0, taper R0).
    pub fn new(sim: &Simulation, r0: f64, center: DVec2) -> Self {
        Self::with_control(sim, r0, center, (2.5 * r0, r0))
    }

    /// The same with the control sphere `control` (full-weight radius, taper width; m), which
    /// must enclose the bubble at t = 0: two control spheres give the same R_eq only where the
    /// particle volumes m/rho track the space the liquid fills between them.
    pub fn with_control(sim: &Simulation, r0: f64, center: DVec2, control: (f64, f64)) -> Self {
        assert!(
            control.0 >= r0 && control.1 >= 0.0,
            "the control sphere must enclose the bubble"
        );
        let mut o = BubbleObserver {
            r0,
            center,
            history: Vec::new(),
            r_min: (f64::MAX, 0.0),
            control,
            s0: 0.0,
        };
        o.s0 = o.weighted_liquid_volume(sim);
        o.sample(sim);
        o
    }

    /// Control-sphere weight phi(d).
    #[inline]
    fn weight(&self, d: f64) -> f64 {
        control_weight(d, self.control.0, self.control.1)
    }

    /// S = sum over liquid particles of phi m / rho, m^3.
    fn weighted_liquid_volume(&self, sim: &Simulation) -> f64 {
        let geom = sim.setup.geometry;
        let p = &sim.parts;
        (0..p.n_owned)
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| {
                self.weight(p.x[i].distance(self.center))
                    * geom.particle_volume(p.rho[i], p.mass[i])
            })
            .sum()
    }

    /// Void volume now, m^3.
    pub fn void_volume(&self, sim: &Simulation) -> f64 {
        sim.setup.geometry.ball_volume(self.r0) - (self.weighted_liquid_volume(sim) - self.s0)
    }

    /// Records R_eq at the current time and returns it, m.
    pub fn sample(&mut self, sim: &Simulation) -> f64 {
        let r = sim.setup.geometry.equivalent_radius(self.void_volume(sim));
        self.history.push((sim.t, r));
        if r < self.r_min.0 {
            self.r_min = (r, sim.t);
        }
        r
    }

    /// First rebound or closure: the radius went below 0.5 R0 and has since grown by more
    /// than 0.02 R0 above its minimum (a margin above the measurement noise of R_eq), or the
    /// void has closed (R_eq <= 0.01 R0: nothing is left to measure, and the collapse shock
    /// then drives the time step down by orders of magnitude).
    pub fn rebounded(&self) -> bool {
        let last = self.history.last().map(|h| h.1).unwrap_or(self.r0);
        self.r_min.0 < 0.5 * self.r0
            && (last > self.r_min.0 + 0.02 * self.r0 || last <= 0.01 * self.r0)
    }

    /// Time at which R_eq first reaches `fraction` R0 (linear interpolation), s.
    pub fn time_to(&self, fraction: f64) -> Option<f64> {
        first_crossing(&self.history, fraction * self.r0)
    }
}

/// First time a sampled curve (t, y) falls to `level` (linear interpolation).
pub fn first_crossing(h: &[(f64, f64)], level: f64) -> Option<f64> {
    h.windows(2)
        .find(|w| w[0].1 > level && w[1].1 <= level)
        .map(|w| {
            let (t0, y0, t1, y1) = (w[0].0, w[0].1, w[1].0, w[1].1);
            t0 + (y0 - level) / (y0 - y1) * (t1 - t0)
        })
}

/// Pressure probes (Shepard-interpolated liquid pressure).
#[derive(Clone, Debug, Default)]
pub struct Probes {
    /// Probe positions, m.
    pub points: Vec<DVec2>,
    /// Samples: time and one pressure per probe (NaN where no liquid is in reach), Pa.
    pub history: Vec<(f64, Vec<f64>)>,
}

impl Probes {
    /// Records every probe at the current time and returns the values.
    pub fn sample(&mut self, sim: &Simulation) -> &[f64] {
        let vals = self
            .points
            .iter()
            .map(|&x| sim.sample_pressure(x).unwrap_or(f64::NAN))
            .collect();
        self.history.push((sim.t, vals));
        &self.history.last().expect("just pushed").1
    }

    /// Probe k's samples as (t in ns, p in MPa), where liquid was in reach (for plots).
    pub fn curve_ns_mpa(&self, k: usize) -> Vec<(f64, f64)> {
        self.history
            .iter()
            .filter(|h| h.1[k].is_finite())
            .map(|h| (h.0 * 1e9, h.1[k] / 1e6))
            .collect()
    }

    /// Peak pressure of probe k over the run, Pa.
    pub fn peak(&self, k: usize) -> f64 {
        self.peak_until(k, f64::INFINITY)
    }

    /// Peak pressure of probe k over t <= t_end, Pa.
    pub fn peak_until(&self, k: usize, t_end: f64) -> f64 {
        self.history
            .iter()
            .filter(|h| h.0 <= t_end)
            .map(|h| h.1[k])
            .filter(|v| v.is_finite())
            .fold(f64::NAN, f64::max)
    }
}

impl crate::output::bytes::Persist for BubbleObserver {
    fn put(&self, b: &mut Vec<u8>) {
        (self.r0, self.center, self.history.clone()).put(b);
        (self.r_min, self.control, self.s0).put(b);
    }
    fn get(d: &mut crate::output::bytes::Dec) -> Result<Self, String> {
        let (r0, center, history) = d.get()?;
        let (r_min, control, s0) = d.get()?;
        Ok(BubbleObserver {
            r0,
            center,
            history,
            r_min,
            control,
            s0,
        })
    }
}

impl crate::output::bytes::Persist for Probes {
    fn put(&self, b: &mut Vec<u8>) {
        self.points.put(b);
        self.history.put(b);
    }
    fn get(d: &mut crate::output::bytes::Dec) -> Result<Self, String> {
        Ok(Probes {
            points: d.get()?,
            history: d.get()?,
        })
    }
}

/// Column of the balance in an `EnergyLog` row (after the state energies and the ledger).
const BALANCE: usize = STATE_COLUMNS + crate::simulation::LEDGER_TERMS.len();
/// Number of state-energy columns (kinetic, tait_internal, solid_volumetric,
/// solid_deviatoric, contact).
const STATE_COLUMNS: usize = 5;

/// The energy budget over time (`energy.csv`): state energies and the ledger terms
/// (simulation::energy), sampled every `every` of simulated time.
pub struct EnergyLog {
    /// Samples: time and the row of `EnergyLog::columns()` after t.
    pub history: Vec<(f64, Vec<f64>)>,
    every: f64,
    next: f64,
}

impl EnergyLog {
    /// Columns after t: the state energies, the ledger terms (simulation::LEDGER_TERMS, one
    /// list of names for both), the balance and its error.
    pub fn columns() -> Vec<&'static str> {
        let mut c = vec![
            "kinetic",
            "tait_internal",
            "solid_volumetric",
            "solid_deviatoric",
            "contact",
        ];
        c.extend(crate::simulation::LEDGER_TERMS);
        c.extend(["balance", "error"]);
        c
    }

    /// A log sampling every `every` seconds, starting with the current state.
    pub fn new(sim: &Simulation, every: f64) -> Self {
        let mut log = EnergyLog {
            history: Vec::new(),
            every,
            next: 0.0,
        };
        log.sample(sim);
        log
    }

    /// Records a row when the next sampling time has come (and always at the first call).
    pub fn sample(&mut self, sim: &Simulation) {
        if sim.t < self.next && !self.history.is_empty() {
            return;
        }
        self.record(sim);
        while self.next <= sim.t {
            self.next += self.every.max(f64::MIN_POSITIVE);
        }
    }

    /// Records a row now (the last state of a run).
    pub fn record(&mut self, sim: &Simulation) {
        if self.history.last().is_some_and(|h| h.0 == sim.t) {
            return;
        }
        let e = sim.state_energy();
        let terms = sim.energy_ledger().terms();
        let balance = e.total() - terms.iter().sum::<f64>();
        let error = balance - self.history.first().map_or(balance, |h| h.1[BALANCE]);
        let mut row = vec![
            e.kinetic,
            e.tait,
            e.solid_volumetric,
            e.solid_deviatoric,
            e.contact,
        ];
        row.extend_from_slice(&terms);
        row.push(balance);
        row.push(error);
        self.history.push((sim.t, row));
    }

    /// Largest |error| over the run, J.
    pub fn max_error(&self) -> f64 {
        self.history
            .iter()
            .map(|h| h.1[BALANCE + 1].abs())
            .fold(0.0, f64::max)
    }

    /// Kinetic plus internal (and contact) energy of the first sample, J.
    pub fn initial_energy(&self) -> f64 {
        self.history
            .first()
            .map_or(0.0, |h| h.1[..STATE_COLUMNS].iter().sum())
    }

    /// Index of column `name` (one of `columns()`) in a history row.
    pub fn column(name: &str) -> usize {
        Self::columns()
            .iter()
            .position(|&c| c == name)
            .expect("column")
    }

    /// The last sample's value of column `name` (one of `columns()`).
    pub fn last(&self, name: &str) -> f64 {
        let k = Self::column(name);
        self.history.last().map_or(f64::NAN, |h| h.1[k])
    }
}

impl crate::output::bytes::Persist for EnergyLog {
    fn put(&self, b: &mut Vec<u8>) {
        (self.history.clone(), self.every, self.next).put(b);
    }
    fn get(d: &mut crate::output::bytes::Dec) -> Result<Self, String> {
        let (history, every, next): (Vec<(f64, Vec<f64>)>, f64, f64) = d.get()?;
        let width = Self::columns().len();
        for (_, row) in history.iter() {
            if row.len() != width {
                return Err(format!(
                    "energy log row of {} columns, expected {width}",
                    row.len()
                ));
            }
        }
        Ok(EnergyLog {
            history,
            every,
            next,
        })
    }
}
