//! Collapse metrics of a bubble on the axis near a wall (issue 6, `observe.collapse = true`):
//! the arrival of the front, the re-entrant jet on the axis, the void volume, the local
//! driving pressure, and on the solid's surface the plastic strain. Written to
//! `collapse.csv`, `surface.csv`, `bubble_shape.png`, `surface_eps_p.png` and summary.json.
//!
//! Definitions (the same for every variant, so that runs compare):
//! - `t_arrival`: time the incident front reaches the bubble apex (r = 0, z = z_c + R0):
//!   the first time the liquid pressure at a probe R0 above the apex reaches half the driving
//!   amplitude p_drive (the Tait-Hugoniot pressure of the piston velocity), plus R0/U_s (U_s
//!   the Hugoniot shock speed). The apex itself is a free surface (p = 0 there at all times),
//!   so it cannot be probed directly. 0 when the liquid starts at its driving pressure (no
//!   piston).
//! - `t_jet`: the first time at which the axis column of liquid particles (r < 2 dx) has no
//!   gap wider than 3 dx that continues the void's gap of the previous sample (followed from
//!   the initial bubble, z_c +- R0): the jet tip has crossed the lower bubble surface on the
//!   axis (NaN if the column never closes before the end).
//! - `max_jet_velocity`: largest downward speed -v_z of the liquid particle at the top of
//!   the axis gap, from t_arrival up to the earlier of t_jet and t_minvol (after t_minvol the
//!   void is gone and the axis gap that may remain is a needle of negligible volume whose
//!   top moves with the collapse shock, not with a jet).
//! - Void volume: V = V0 - [S(t) - S(0)], S = sum phi(|x - c|) m/rho over the liquid AND
//!   solid particles (ring volumes), phi = 1 within 1.5 R0 of the centre, a cosine taper to 0
//!   at 2 R0 (the control volume of observe::BubbleObserver, made to include the solid so
//!   that the displacement of the wall under load does not count as void). A vacuum bubble's
//!   minimum volume is zero; at closure the SPH void volume then fluctuates by a few % of V0
//!   about zero (particle volumes m/rho do not tile space exactly in the collapse shock), so
//!   `t_minvol` is the first time V falls to 1 % of V0 (R_eq = 0.215 R0), or the time of its
//!   minimum if it never gets there. `t_02_void`: the first time R_eq = (3V/4pi)^(1/3)
//!   reaches 0.2 R0.
//! - `p_local`: the mean liquid pressure at a side probe (r, z) = (3 R0, z_c), at the
//!   height of the bubble centre, from its own half-amplitude crossing (from t = 0 without a
//!   piston) to t_minvol: the pressure the bubble collapses against, incident plus the wave
//!   reflected by the wall. `collapse_time_rp_local` = 0.914681 R0 sqrt(rho0 / p_local)
//!   (Rayleigh 1917), compared with the measured `collapse_time` = t_minvol - t_arrival.
//! - `axis_top_travel`, `axis_bottom_travel`: how far the upper surface of the axis gap moved
//!   down and the lower one up, from t_arrival to the last sample before t_jet.
//! - `pitted_radius`: the radius of the zone around the axis, on the top row of the solid
//!   (reference configuration), where the Shepard-interpolated eps_p exceeds 1e-4 without
//!   interruption from r = 0 (0 if not on the axis); `plastic_extent`: the largest r where it
//!   exceeds 1e-4 (rings further out count there).

use crate::case::Case;
use crate::observe::first_crossing;
use crate::observe::solid::LineSampler;
use crate::output::{line_plot, write_csv, Series, Style, Summary};
use crate::particles::Kind;
use crate::simulation::Simulation;
use glam::DVec2;
use std::path::Path;

/// One sample of the collapse.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t: f64,
    p_apex: f64,
    p_side: f64,
    void: f64,
    top: f64,
    bottom: f64,
    v_jet: f64,
}

/// Fraction of V0 whose first crossing marks the minimum volume (see the module doc).
pub const MINVOL_FRACTION: f64 = 0.01;

/// Threshold of plastic strain for `pitted_radius`.
pub const PIT_EPS_P: f64 = 1e-4;

/// Rayleigh's collapse-time factor 0.914681 (Rayleigh 1917, Phil. Mag. 34).
pub const RAYLEIGH_FACTOR: f64 = 0.914681;

/// The collapse observer (see the module doc for the definitions).
pub struct CollapseObserver {
    r0: f64,
    center: DVec2,
    dx: f64,
    geometry: crate::geometry::Geometry,
    rho0: f64,
    p_drive: f64,
    apex: DVec2,
    u_s: f64,
    side: DVec2,
    s0: f64,
    samples: Vec<Sample>,
    /// The void's axis gap (top, bottom) at the last sample; None once it has closed.
    gap: Option<(f64, f64)>,
    t_closed: f64,
    shapes: Vec<(f64, Vec<DVec2>)>,
    next_shape: f64,
    shape_every: f64,
    surface: Option<LineSampler>,
}

impl CollapseObserver {
    /// An observer for a case with `observe.collapse = true` and a bubble (None otherwise).
    pub fn new(case: &Case, sim: &Simulation) -> Option<Self> {
        if !case.observe.collapse {
            return None;
        }
        let b = case.bubble.first()?;
        let (r0, center) = (b.radius, DVec2::from(b.center));
        let tait = case.tait();
        let p_drive = case.piston.map_or(0.0, |p| {
            hugoniot_pressure(&tait, p.velocity_at(f64::MAX).length())
        });
        let p = &sim.parts;
        let surface = sim.setup.solid.as_ref().and_then(|_| {
            let top = (0..p.n_owned)
                .filter(|&i| p.kind[i] == Kind::Solid)
                .map(|i| p.x[i].y)
                .fold(f64::NEG_INFINITY, f64::max);
            let r_max = (0..p.n_owned)
                .filter(|&i| p.kind[i] == Kind::Fluid)
                .map(|i| p.x[i].x)
                .fold(0.0, f64::max);
            top.is_finite().then(|| {
                let n = (r_max / (0.5 * sim.setup.dx)).ceil() as usize;
                let r = (0..=n)
                    .map(|k| r_max * k as f64 / n.max(1) as f64)
                    .collect();
                LineSampler::new(sim, top, r)
            })
        });
        let mut o = CollapseObserver {
            r0,
            center,
            dx: sim.setup.dx,
            geometry: sim.setup.geometry,
            rho0: case.fluid.rho0,
            p_drive,
            apex: center + DVec2::new(0.0, 2.0 * r0),
            u_s: if p_drive > 0.0 {
                tait.hugoniot(p_drive).2
            } else {
                f64::INFINITY
            },
            side: center + DVec2::new(3.0 * r0, 0.0),
            s0: 0.0,
            samples: Vec::new(),
            gap: Some((center.y + r0, center.y - r0)),
            t_closed: f64::NAN,
            shapes: Vec::new(),
            next_shape: 0.0,
            shape_every: case.run.end_time / 8.0,
            surface,
        };
        o.s0 = o.control_sum(sim);
        o.sample(sim);
        Some(o)
    }

    /// Control-volume weight phi(d): 1 within 1.5 R0, cosine taper to 0 at 2 R0.
    fn weight(&self, d: f64) -> f64 {
        super::control_weight(d, 1.5 * self.r0, 0.5 * self.r0)
    }

    /// S = sum phi m/rho over liquid and solid particles, m^3.
    fn control_sum(&self, sim: &Simulation) -> f64 {
        let p = &sim.parts;
        let geom = sim.setup.geometry;
        let reach = 2.0 * self.r0;
        (0..p.n_owned)
            .filter(|&i| p.kind[i] == Kind::Fluid || p.kind[i] == Kind::Solid)
            .filter(|&i| p.x[i].distance(self.center) < reach)
            .map(|i| {
                self.weight(p.x[i].distance(self.center))
                    * geom.particle_volume(p.rho[i], p.mass[i])
            })
            .sum()
    }

    /// The gap of the liquid column r < 2 dx that continues the void's axis gap of the last
    /// sample (`prev`: its (top, bottom)): among the gaps wider than 3 dx, the one overlapping
    /// `prev` most, as (top, bottom, -v_z of the top particle); None when none overlaps (the
    /// void is closed on the axis). Following the gap from the initial bubble on avoids
    /// taking for the void the random holes of the disordered column after the collapse.
    fn axis_gap(&self, sim: &Simulation, prev: (f64, f64)) -> Option<(f64, f64, f64)> {
        let p = &sim.parts;
        let mut col: Vec<(f64, f64)> = (0..p.n_owned)
            .filter(|&i| p.kind[i] == Kind::Fluid && p.x[i].x < 2.0 * self.dx)
            .map(|i| (p.x[i].y, -p.v[i].y))
            .collect();
        col.sort_by(|a, b| a.0.total_cmp(&b.0));
        let overlap = |w: &[(f64, f64)]| w[1].0.min(prev.0) - w[0].0.max(prev.1);
        col.windows(2)
            .filter(|w| w[1].0 - w[0].0 > 3.0 * self.dx && overlap(w) > 0.0)
            .max_by(|a, b| overlap(a).total_cmp(&overlap(b)))
            .map(|w| (w[1].0, w[0].0, w[1].1))
    }

    /// Points on the void's boundary: in each row of height 2 dx within 2 R0 of the centre,
    /// the ends of the gaps (> 3 dx) between liquid particles along r, from the axis on.
    fn void_outline(&self, sim: &Simulation) -> Vec<DVec2> {
        let p = &sim.parts;
        let (z0, r_max) = (self.center.y - 2.0 * self.r0, 2.0 * self.r0);
        let bin = 2.0 * self.dx; // at least one lattice row per bin
        let rows = (4.0 * self.r0 / bin).ceil() as usize;
        let mut bins: Vec<Vec<f64>> = vec![Vec::new(); rows];
        for i in 0..p.n_owned {
            let x = p.x[i];
            if p.kind[i] != Kind::Fluid || x.x > r_max {
                continue;
            }
            let k = ((x.y - z0) / bin).floor();
            if k >= 0.0 && (k as usize) < rows {
                bins[k as usize].push(x.x);
            }
        }
        let mut out = Vec::new();
        for (k, rs) in bins.iter_mut().enumerate() {
            let z = z0 + (k as f64 + 0.5) * bin;
            rs.push(0.0); // the axis bounds a void that touches it
            rs.sort_by(f64::total_cmp);
            for w in rs.windows(2) {
                if w[1] - w[0] > 3.0 * self.dx {
                    if w[0] > 0.0 {
                        out.push(DVec2::new(w[0], z));
                    }
                    out.push(DVec2::new(w[1], z));
                }
            }
        }
        out
    }

    /// Records the current state.
    pub fn sample(&mut self, sim: &Simulation) {
        let (top, bottom, v_jet) = match self.gap {
            Some(prev) => self.axis_gap(sim, prev),
            None => None,
        }
        .unwrap_or((f64::NAN, f64::NAN, f64::NAN));
        if self.gap.is_some() {
            self.gap = top.is_finite().then_some((top, bottom));
            if self.gap.is_none() {
                self.t_closed = sim.t;
            }
        }
        let void = sim.setup.geometry.ball_volume(self.r0) - (self.control_sum(sim) - self.s0);
        self.samples.push(Sample {
            t: sim.t,
            p_apex: sim.sample_pressure(self.apex).unwrap_or(f64::NAN),
            p_side: sim.sample_pressure(self.side).unwrap_or(f64::NAN),
            void,
            top,
            bottom,
            v_jet,
        });
        if sim.t >= self.next_shape {
            self.next_shape += self.shape_every;
            self.shapes.push((sim.t, self.void_outline(sim)));
        }
    }

    fn r_eq(&self, v: f64) -> f64 {
        self.geometry.equivalent_radius(v.max(0.0))
    }

    /// Puts the metrics into `summary` and writes the files into `dir` (if any).
    pub fn finish(mut self, sim: &Simulation, summary: &mut Summary, dir: Option<&Path>) {
        let s = &self.samples;
        let half = 0.5 * self.p_drive;
        let rising = |f: &dyn Fn(&Sample) -> f64| -> f64 {
            if self.p_drive <= 0.0 {
                return 0.0;
            }
            let h: Vec<(f64, f64)> = s.iter().map(|x| (x.t, -f(x))).collect();
            first_crossing(&h, -half).unwrap_or(f64::NAN)
        };
        let t_arrival = rising(&|x| x.p_apex) + self.r0 / self.u_s;
        let t_side = rising(&|x| x.p_side);
        let v0 = sim.setup.geometry.ball_volume(self.r0);
        let (t_vmin, v_min) = s
            .iter()
            .filter(|x| x.t >= t_arrival.max(0.0))
            .map(|x| (x.t, x.void))
            .fold(
                (f64::NAN, f64::INFINITY),
                |a, b| if b.1 < a.1 { b } else { a },
            );
        let vol: Vec<(f64, f64)> = s.iter().map(|x| (x.t, x.void)).collect();
        let t_minvol = first_crossing(&vol, MINVOL_FRACTION * v0).unwrap_or(t_vmin);
        let req: Vec<(f64, f64)> = s.iter().map(|x| (x.t, self.r_eq(x.void))).collect();
        let t_02 = first_crossing(&req, 0.2 * self.r0).unwrap_or(f64::NAN);
        let t_jet = self.t_closed;
        let t_jet_end = t_minvol.min(t_jet); // NaN-safe: min ignores a NaN operand
        let v_jet_max = s
            .iter()
            .filter(|x| !(x.t < t_arrival) && !(x.t > t_jet_end) && x.v_jet.is_finite())
            .map(|x| x.v_jet)
            .fold(0.0, f64::max);
        // travel of the two axis surfaces of the void from t_arrival to the last sample
        // with a gap before t_jet (the jet points at the wall when the top travels further)
        let gaps: Vec<&Sample> = s
            .iter()
            .filter(|x| !(x.t < t_arrival) && !(x.t >= t_jet) && x.top.is_finite())
            .collect();
        if let (Some(f), Some(l)) = (gaps.first(), gaps.last()) {
            summary.set("axis_top_travel", f.top - l.top);
            summary.set("axis_bottom_travel", l.bottom - f.bottom);
        }
        let side: Vec<f64> = s
            .iter()
            .filter(|x| x.t >= t_side && x.t <= t_minvol && x.p_side.is_finite())
            .map(|x| x.p_side)
            .collect();
        let p_local = side.iter().sum::<f64>() / side.len().max(1) as f64;
        let t_rp = RAYLEIGH_FACTOR * self.r0 * (self.rho0 / p_local).sqrt();
        summary.set("p_drive", self.p_drive);
        summary.set("t_arrival", t_arrival);
        summary.set("t_jet", t_jet);
        summary.set("max_jet_velocity", v_jet_max);
        summary.set("t_minvol", t_minvol);
        summary.set("r_eq_min", self.r_eq(v_min));
        summary.set("t_void_min", t_vmin);
        summary.set("t_02_void", t_02);
        summary.set("p_local", p_local);
        summary.set("collapse_time", t_minvol - t_arrival);
        summary.set("collapse_time_rp_local", t_rp);
        let mut profile = Vec::new();
        if let Some(ls) = self.surface.as_mut() {
            ls.reset();
            ls.accumulate(sim);
            let pr = ls.profile();
            profile = ls.r.iter().copied().zip(pr.eps_p.iter().copied()).collect();
            let pitted = profile
                .iter()
                .take_while(|(_, e)| *e > PIT_EPS_P)
                .map(|(r, _)| *r)
                .fold(0.0, f64::max);
            let extent = profile
                .iter()
                .filter(|(_, e)| *e > PIT_EPS_P)
                .map(|(r, _)| *r)
                .fold(0.0, f64::max);
            summary.set("pitted_radius", pitted);
            summary.set("plastic_extent", extent);
        }
        if let Some(dir) = dir {
            if let Err(e) = self.write(dir, &profile) {
                eprintln!("warning: could not write the collapse files: {e}");
            }
        }
    }

    fn write(&self, dir: &Path, profile: &[(f64, f64)]) -> Result<(), String> {
        let rows: Vec<Vec<f64>> = self
            .samples
            .iter()
            .map(|x| {
                vec![
                    x.t,
                    x.p_apex,
                    x.p_side,
                    x.void,
                    self.r_eq(x.void),
                    x.top,
                    x.bottom,
                    x.v_jet,
                ]
            })
            .collect();
        write_csv(
            &dir.join("surface.csv"),
            &["r", "eps_p"],
            &["plastic strain on the top row of the solid (reference configuration), end of run"],
            &profile.iter().map(|&(r, e)| vec![r, e]).collect::<Vec<_>>(),
        )
        .map_err(|e| e.to_string())?;
        write_csv(
            &dir.join("collapse.csv"),
            &["t", "p_apex", "p_side", "v_void", "r_eq", "axis_top", "axis_bottom", "v_jet"],
            &["bubble collapse near a wall (observe::collapse): apex and side probe pressures, void volume and R_eq, axis gap of the liquid and -v_z of its top; SI"],
            &rows,
        )
        .map_err(|e| e.to_string())?;
        let series: Vec<Series> = self
            .shapes
            .iter()
            .filter(|(_, pts)| !pts.is_empty())
            .map(|(t, pts)| {
                Series::new(
                    format!("t = {:.0} ns", t * 1e9),
                    pts.iter().map(|p| (p.x * 1e3, p.y * 1e3)).collect(),
                    Style::Points,
                )
            })
            .collect();
        if !series.is_empty() {
            line_plot(
                &dir.join("bubble_shape.png"),
                "Void outline (ends of liquid gaps per row)",
                "r (mm)",
                "z (mm)",
                &series,
            )
            .map_err(|e| e.to_string())?;
        }
        if !profile.is_empty() {
            line_plot(
                &dir.join("surface_eps_p.png"),
                "Plastic strain along the solid surface (end of run)",
                "r (mm)",
                "eps_p",
                &[Series::new(
                    "eps_p, top row",
                    profile.iter().map(|&(r, e)| (r * 1e3, e)).collect(),
                    Style::Line,
                )],
            )
            .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// Pressure behind a shock from rest whose particle velocity is u_p on the Tait Hugoniot
/// (physics::eos::Tait::hugoniot, inverted by bisection), Pa.
pub fn hugoniot_pressure(tait: &crate::physics::eos::Tait, u_p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1e10);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if tait.hugoniot(mid).1 < u_p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl crate::output::bytes::Persist for Sample {
    fn put(&self, b: &mut Vec<u8>) {
        [
            self.t,
            self.p_apex,
            self.p_side,
            self.void,
            self.top,
            self.bottom,
            self.v_jet,
        ]
        .put(b);
    }
    fn get(d: &mut crate::output::bytes::Dec) -> Result<Self, String> {
        let [t, p_apex, p_side, void, top, bottom, v_jet]: [f64; 7] = d.get()?;
        Ok(Sample {
            t,
            p_apex,
            p_side,
            void,
            top,
            bottom,
            v_jet,
        })
    }
}

/// Restart checkpoints carry the observer (a resumed run reports the same metrics).
impl crate::output::bytes::Persist for CollapseObserver {
    fn put(&self, b: &mut Vec<u8>) {
        (self.r0, self.center, self.dx).put(b);
        self.geometry.is_axisymmetric().put(b);
        (self.rho0, self.p_drive, self.apex).put(b);
        (self.u_s, self.side, self.s0).put(b);
        self.samples.put(b);
        (self.gap, self.t_closed, self.shapes.clone()).put(b);
        (self.next_shape, self.shape_every).put(b);
        self.surface.put(b);
    }
    fn get(d: &mut crate::output::bytes::Dec) -> Result<Self, String> {
        let (r0, center, dx) = d.get()?;
        let geometry = if d.get::<bool>()? {
            crate::geometry::Geometry::Axisymmetric
        } else {
            crate::geometry::Geometry::Planar
        };
        let (rho0, p_drive, apex) = d.get()?;
        let (u_s, side, s0) = d.get()?;
        let samples = d.get()?;
        let (gap, t_closed, shapes) = d.get()?;
        let (next_shape, shape_every) = d.get()?;
        let surface = d.get()?;
        Ok(CollapseObserver {
            r0,
            center,
            dx,
            geometry,
            rho0,
            p_drive,
            apex,
            u_s,
            side,
            s0,
            samples,
            gap,
            t_closed,
            shapes,
            next_shape,
            shape_every,
            surface,
        })
    }
}
