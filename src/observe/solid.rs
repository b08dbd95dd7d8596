//! Solid observers: stresses and plastic strain Shepard-interpolated on a line of the
//! reference configuration, time-averaged over a window, and the solid's energies.

use crate::geometry::Geometry;
use crate::material::SymTensor;
use crate::particles::Kind;
use crate::reference::profile::LineProfile;
use crate::simulation::Simulation;
use glam::DVec2;

/// Stresses and eps_p on the points (r_i, z) of the REFERENCE configuration (the particles'
/// initial positions X_b), as small-strain FEM reports them:
///
///   f(X) = sum_b W(X - X_b) A_b f_b / sum_b W(X - X_b) A_b   (Shepard, over `Kind::Solid`),
///
/// A_b the particle's initial area. Axisymmetric: near the axis the mirror images of the
/// particles (r -> -r, sigma_rz -> -sigma_rz) are included, so sigma_rz vanishes on the
/// axis. The stencil is built once; each sample is a gather by particle id. Samples are
/// summed until `profile()` returns their mean (a time average over the sampled steps).
#[derive(Clone, Debug)]
pub struct LineSampler {
    /// Radii of the points, m.
    pub r: Vec<f64>,
    /// Height of the line, m.
    pub z: f64,
    stencil: Vec<Vec<(u32, f64, f64)>>,
    sums: Vec<[f64; 5]>,
    count: usize,
    index_of: Vec<u32>,
}

impl LineSampler {
    /// Builds the stencil from the current positions of the solid particles (call at t = 0).
    pub fn new(sim: &Simulation, z: f64, r: Vec<f64>) -> Self {
        let ke = crate::kernel::KernelEval::new(sim.setup.numerics.kernel, sim.h);
        let s = sim.support();
        let axi = sim.setup.geometry == Geometry::Axisymmetric;
        let p = &sim.parts;
        let mut stencil = Vec::with_capacity(r.len());
        for &ri in &r {
            let xp = DVec2::new(ri, z);
            let mut entries = Vec::new();
            for b in 0..p.n_owned {
                if p.kind[b] != Kind::Solid {
                    continue;
                }
                let images: &[f64] = if axi { &[1.0, -1.0] } else { &[1.0] };
                for &sign in images {
                    let xb = DVec2::new(sign * p.x[b].x, p.x[b].y);
                    let d = xp.distance(xb);
                    if d < s {
                        entries.push((p.id[b], ke.w_and_f(d).0 * p.area0[b], sign));
                    }
                }
            }
            let sw: f64 = entries.iter().map(|e| e.1).sum();
            if sw > 0.0 {
                entries.iter_mut().for_each(|e| e.1 /= sw);
            }
            stencil.push(entries);
        }
        let n = r.len();
        LineSampler {
            r,
            z,
            stencil,
            sums: vec![[0.0; 5]; n],
            count: 0,
            index_of: Vec::new(),
        }
    }

    /// Adds one sample of the current state.
    pub fn accumulate(&mut self, sim: &Simulation) {
        let p = &sim.parts;
        let Some(sd) = sim.setup.solid.as_ref() else {
            return;
        };
        let max_id = p.id[..p.n_owned].iter().copied().max().unwrap_or(0) as usize;
        self.index_of.clear();
        self.index_of.resize(max_id + 1, u32::MAX);
        for i in 0..p.n_owned {
            self.index_of[p.id[i] as usize] = i as u32;
        }
        for (k, entries) in self.stencil.iter().enumerate() {
            let mut acc = [0.0; 5];
            for &(id, w, sign) in entries {
                let i = self.index_of.get(id as usize).copied().unwrap_or(u32::MAX);
                if i == u32::MAX {
                    continue; // removed particle
                }
                let i = i as usize;
                let sig = p.stress[i] + SymTensor::isotropic(-sd.material.pressure(p.rho[i]));
                acc[0] += w * sig.rr;
                acc[1] += w * sig.zz;
                acc[2] += w * sig.tt;
                acc[3] += w * sign * sig.rz;
                acc[4] += w * p.eps_p[i];
            }
            for (sum, a) in self.sums[k].iter_mut().zip(acc) {
                *sum += a;
            }
        }
        self.count += 1;
    }

    /// Number of samples summed.
    pub fn samples(&self) -> usize {
        self.count
    }

    /// Forgets the samples (start of a new averaging window).
    pub fn reset(&mut self) {
        self.sums.iter_mut().for_each(|s| *s = [0.0; 5]);
        self.count = 0;
    }

    /// The time-averaged profile.
    pub fn profile(&self) -> LineProfile {
        let mut out = LineProfile::default();
        let k = 1.0 / self.count.max(1) as f64;
        for (i, s) in self.sums.iter().enumerate() {
            out.push(self.r[i], s[0] * k, s[1] * k, s[2] * k, s[3] * k, s[4] * k);
        }
        out
    }
}

/// Energies of the `Kind::Solid` particles, J (axisymmetric: of the whole body of
/// revolution; planar: per metre of depth).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolidEnergy {
    /// Kinetic energy sum m v^2 / 2.
    pub kinetic: f64,
    /// Elastic strain energy sum (m/rho) (S:S/(4G) + p^2/(2K)) (linear isotropic elasticity).
    pub elastic: f64,
}

impl SolidEnergy {
    /// Kinetic over elastic energy (infinite when nothing is strained).
    pub fn ratio(&self) -> f64 {
        if self.elastic > 0.0 {
            self.kinetic / self.elastic
        } else {
            f64::INFINITY
        }
    }
}

/// Energies of the specimen (the `Kind::Solid` particles).
pub fn solid_energy(sim: &Simulation) -> SolidEnergy {
    let Some(sd) = sim.setup.solid.as_ref() else {
        return SolidEnergy::default();
    };
    let (g, k) = (sd.material.shear_modulus(), sd.material.bulk_modulus());
    let p = &sim.parts;
    let mut e = SolidEnergy::default();
    for i in 0..p.n_owned {
        if p.kind[i] != Kind::Solid {
            continue;
        }
        let vol = sim.setup.geometry.particle_volume(p.rho[i], p.mass[i]);
        let pr = sd.material.pressure(p.rho[i]);
        e.kinetic += 0.5 * p.mass[i] * p.v[i].length_squared();
        e.elastic += vol * (p.stress[i].double_dot(&p.stress[i]) / (4.0 * g) + pr * pr / (2.0 * k));
    }
    e
}

/// A virtual pressure sensor on a solid surface wetted by liquid: the normal stress
/// p_wall = -sigma_zz Shepard-interpolated at `n` radii along the top row of the solid (the
/// highest solid row at t = 0, within the radial extent of the liquid), sampled every
/// `every` seconds; `peak` keeps the largest value seen at any time and radius.
/// Without solid particles (a rigid wall of fixed `wall` particles under the liquid) it reads
/// the pressure of the top row of those wall particles (the Adami et al. 2012 wall pressure,
/// extrapolated from the liquid), linearly interpolated along r; only where that row spans
/// at least half the liquid's width (a floor, not the bottom of a curved wall).
#[derive(Clone, Debug)]
pub struct WallSensor {
    /// Radii (or x) of the sensor points, m.
    pub r: Vec<f64>,
    /// Height of the sensor line (the top solid row), m.
    pub z: f64,
    /// Samples (t, p_wall at each radius), Pa.
    pub history: Vec<(f64, Vec<f64>)>,
    /// Largest p_wall seen and its (t, r).
    pub peak: (f64, f64, f64),
    every: f64,
    next: f64,
    /// Reads the top row of rigid wall particles instead of a solid.
    rigid: bool,
}

impl WallSensor {
    /// A sensor for a case with both liquid and solid particles (None otherwise).
    pub fn new(sim: &Simulation, n: usize, every: f64) -> Option<Self> {
        let p = &sim.parts;
        let solid_top = (0..p.n_owned)
            .filter(|&i| p.kind[i] == Kind::Solid)
            .map(|i| p.x[i].y)
            .fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = (0..p.n_owned)
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.x[i].x)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        // without a solid: the highest row of wall particles below the liquid
        let liquid_bottom = (0..p.n_owned)
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.x[i].y)
            .fold(f64::INFINITY, f64::min);
        let rigid = !solid_top.is_finite();
        let solid_top = if rigid {
            (0..p.n_owned)
                .filter(|&i| p.kind[i] == Kind::Wall && p.x[i].y < liquid_bottom)
                .map(|i| p.x[i].y)
                .fold(f64::NEG_INFINITY, f64::max)
        } else {
            solid_top
        };
        if !solid_top.is_finite() || !lo.is_finite() {
            return None;
        }
        // a rigid floor must span the liquid: at least half its width in that row (else the
        // row is the bottom of a curved wall, e.g. the annulus around the bubble cases)
        if rigid {
            let dx = sim.setup.dx;
            let row = (0..p.n_owned)
                .filter(|&i| {
                    p.kind[i] == Kind::Wall
                        && (p.x[i].y - solid_top).abs() < 0.25 * dx
                        && (lo..=hi).contains(&p.x[i].x)
                })
                .count();
            if (row as f64) * dx < 0.5 * (hi - lo) {
                return None;
            }
        }
        let lo = if sim.setup.geometry.is_axisymmetric() {
            0.0
        } else {
            lo
        };
        let r = (0..n)
            .map(|k| lo + (hi - lo) * k as f64 / (n.max(2) - 1) as f64)
            .collect();
        Some(WallSensor {
            r,
            z: solid_top,
            history: Vec::new(),
            peak: (f64::NEG_INFINITY, 0.0, 0.0),
            every,
            next: 0.0,
            rigid,
        })
    }

    /// Samples when due.
    pub fn sample(&mut self, sim: &Simulation) {
        if sim.t < self.next {
            return;
        }
        self.next = sim.t + self.every;
        let row = if self.rigid {
            self.rigid_row(sim)
        } else {
            self.solid_row(sim)
        };
        for (k, &p) in row.iter().enumerate() {
            if p > self.peak.0 {
                self.peak = (p, sim.t, self.r[k]);
            }
        }
        self.history.push((sim.t, row));
    }

    /// Largest p_wall seen at sensor radii r >= `r_min` and its (t, r), from the history
    /// (NaN when no sensor point lies there). The off-axis peak of the bubble cases: the
    /// innermost sensor point under a jet on the axis reads one or two particles, whose
    /// peak grows with the resolution (seed case: 1.4 / 2.2 / 7.5 GPa at coarse / medium /
    /// fine), while at r >= R0/3 it converges to 15 % (session 9).
    pub fn peak_beyond(&self, r_min: f64) -> (f64, f64, f64) {
        let mut best = (f64::NAN, f64::NAN, f64::NAN);
        for (t, row) in &self.history {
            for (&r, &p) in self.r.iter().zip(row) {
                if r >= r_min && (best.0.is_nan() || p > best.0) {
                    best = (p, *t, r);
                }
            }
        }
        best
    }

    /// Pressure of the top row of wall particles at the sensor radii (linear in r).
    fn rigid_row(&self, sim: &Simulation) -> Vec<f64> {
        let p = &sim.parts;
        let dx = sim.setup.dx;
        let mut row: Vec<(f64, f64)> = (0..p.n_owned)
            .filter(|&i| p.kind[i] == Kind::Wall && (p.x[i].y - self.z).abs() < 0.25 * dx)
            .map(|i| (p.x[i].x, sim.p[i]))
            .collect();
        row.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.r
            .iter()
            .map(|&r| match row.iter().position(|q| q.0 >= r) {
                Some(0) => row[0].1,
                Some(k) => {
                    let (a, b) = (row[k - 1], row[k]);
                    a.1 + (b.1 - a.1) * (r - a.0) / (b.0 - a.0)
                }
                None => row.last().map_or(f64::NAN, |q| q.1),
            })
            .collect()
    }

    /// -sigma_zz of the solid at the sensor points.
    fn solid_row(&self, sim: &Simulation) -> Vec<f64> {
        self.r
            .iter()
            .map(|&r| {
                sim.sample_solid_stress(DVec2::new(r, self.z))
                    .map_or(f64::NAN, |s| -s.zz)
            })
            .collect()
    }
}

impl crate::output::bytes::Persist for WallSensor {
    fn put(&self, b: &mut Vec<u8>) {
        (self.r.clone(), self.z, self.history.clone()).put(b);
        (self.peak, self.every, self.next).put(b);
        self.rigid.put(b);
    }
    fn get(d: &mut crate::output::bytes::Dec) -> Result<Self, String> {
        let (r, z, history) = d.get()?;
        let (peak, every, next) = d.get()?;
        let rigid = d.get()?;
        Ok(WallSensor {
            rigid,
            r,
            z,
            history,
            peak,
            every,
            next,
        })
    }
}

impl crate::output::bytes::Persist for LineSampler {
    fn put(&self, b: &mut Vec<u8>) {
        (self.r.clone(), self.z).put(b);
        self.stencil.put(b);
        (self.sums.clone(), self.count, self.index_of.clone()).put(b);
    }
    fn get(d: &mut crate::output::bytes::Dec) -> Result<Self, String> {
        let (r, z) = d.get()?;
        let stencil = d.get()?;
        let (sums, count, index_of) = d.get()?;
        Ok(LineSampler {
            r,
            z,
            stencil,
            sums,
            count,
            index_of,
        })
    }
}

/// Stress of the solid on its axis column (the `Kind::Solid` particles with x < dx: the
/// first lattice column, at r = dx/2 in an axisymmetric case), full Cauchy stress
/// sigma = S - p(rho) I, Pa: at the column's top particle (the surface on the axis) and the
/// extremes of sigma_zz down the column. A residual stress state at rest is read from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisStress {
    /// sigma_zz of the top particle of the axis column.
    pub surface_zz: f64,
    /// sigma_rr of the top particle of the axis column.
    pub surface_rr: f64,
    /// Smallest (most compressive) sigma_zz down the column.
    pub min_zz: f64,
    /// Largest sigma_zz down the column.
    pub max_zz: f64,
}

/// The axis-column stress of a simulation's solid (NaN without solid particles on the axis).
pub fn axis_stress(sim: &Simulation) -> AxisStress {
    let mut out = AxisStress {
        surface_zz: f64::NAN,
        surface_rr: f64::NAN,
        min_zz: f64::NAN,
        max_zz: f64::NAN,
    };
    let Some(sd) = sim.setup.solid.as_ref() else {
        return out;
    };
    let p = &sim.parts;
    let mut top = f64::NEG_INFINITY;
    for i in 0..p.n_owned {
        if p.kind[i] != Kind::Solid || p.x[i].x >= sim.setup.dx {
            continue;
        }
        let sig = p.stress[i] + SymTensor::isotropic(-sd.material.pressure(p.rho[i]));
        out.min_zz = out.min_zz.min(sig.zz);
        out.max_zz = out.max_zz.max(sig.zz);
        if p.x[i].y > top {
            top = p.x[i].y;
            out.surface_zz = sig.zz;
            out.surface_rr = sig.rr;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::WallSensor;

    /// The off-axis peak ignores the sensor points inside r_min, keeps its time and radius,
    /// and is NaN when no point lies beyond r_min.
    #[test]
    fn off_axis_peak_skips_the_axis_points() {
        let w = WallSensor {
            r: vec![0.0, 1.0, 2.0],
            z: 0.0,
            history: vec![(0.1, vec![9.0, 1.0, 2.0]), (0.2, vec![5.0, 3.0, 0.5])],
            peak: (9.0, 0.1, 0.0),
            every: 0.1,
            next: 0.3,
            rigid: false,
        };
        assert_eq!(w.peak_beyond(0.5), (3.0, 0.2, 1.0));
        assert_eq!(w.peak_beyond(0.0), (9.0, 0.1, 0.0));
        assert!(w.peak_beyond(2.5).0.is_nan());
    }
}
