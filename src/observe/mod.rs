//! Observers: quantities measured from the particle state during a run.

use crate::particles::Kind;
use crate::simulation::Simulation;
use glam::DVec2;

/// Equivalent-volume radius of the void (vacuum bubble):
/// R_eq = (3 V_void / 4 pi)^(1/3), V_void = V_enclosed(t) - sum of particle volumes (true
/// ring volumes m/rho). V_enclosed(0) is the liquid volume plus the bubble volume at t = 0, so
/// R_eq(0) = R0 exactly; a wavemaker shell changes V_enclosed by the volume its face sweeps.
#[derive(Clone, Debug)]
pub struct BubbleObserver {
    /// V_enclosed at t = 0, m^3.
    pub enclosed0: f64,
    /// Initial radius R0, m.
    pub r0: f64,
    /// Samples (t, R_eq).
    pub history: Vec<(f64, f64)>,
    /// Smallest R_eq so far and its time.
    pub r_min: (f64, f64),
    face0: Option<f64>,
}

impl BubbleObserver {
    /// Starts observing a bubble of radius r0 in a scene with V_enclosed(0) = enclosed0.
    pub fn new(sim: &Simulation, enclosed0: f64, r0: f64) -> Self {
        let face0 = sim.setup.wavemaker.map(|w| w.face_radius);
        let mut o = BubbleObserver {
            enclosed0,
            r0,
            history: Vec::new(),
            r_min: (f64::MAX, 0.0),
            face0,
        };
        o.sample(sim);
        o
    }

    /// Void volume now, m^3.
    pub fn void_volume(&self, sim: &Simulation) -> f64 {
        let geom = sim.setup.geometry;
        let p = &sim.parts;
        let liquid: f64 = (0..p.n_owned)
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| geom.particle_volume(p.rho[i], p.mass[i]))
            .sum();
        let mut enclosed = self.enclosed0;
        if let (Some(f0), Some(w)) = (self.face0, sim.setup.wavemaker) {
            enclosed += geom.ball_volume(w.face_radius) - geom.ball_volume(f0);
        }
        enclosed - liquid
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

    /// First rebound: the radius went below 0.5 R0 and has since grown by more than
    /// 0.02 R0 above its minimum (a margin above the measurement noise of R_eq).
    pub fn rebounded(&self) -> bool {
        let last = self.history.last().map(|h| h.1).unwrap_or(self.r0);
        self.r_min.0 < 0.5 * self.r0 && last > self.r_min.0 + 0.02 * self.r0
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

    /// Peak pressure of probe k over the run, Pa.
    pub fn peak(&self, k: usize) -> f64 {
        self.history
            .iter()
            .map(|h| h.1[k])
            .filter(|v| v.is_finite())
            .fold(f64::NAN, f64::max)
    }
}
