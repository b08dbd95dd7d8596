//! 1-D spherically symmetric Lagrangian compressible solver for Tait water around a vacuum
//! bubble: the reference for the SPH bubble cases (physics-notes §5.2, §7.1).
//!
//! Scheme: staggered Lagrangian finite differences of von Neumann–Richtmyer type
//! (J. von Neumann & R. D. Richtmyer, J. Appl. Phys. 21 (1950) 232; spherical form as in
//! M. L. Wilkins, "Calculation of elastic-plastic flow", UCRL-7322 (1963), and Caramana,
//! Burton, Shashkov & Whalen, J. Comput. Phys. 146 (1998) 227 for the compatible
//! ("area-weighted") nodal force):
//!
//! * nodes j = 0..=n at radii r_j with radial velocities u_j (positive outward); node 0 is the
//!   bubble wall, R(t) = r_0; cells i = 0..n between nodes i and i+1;
//! * cell masses m_i = 4 pi/3 (r_{i+1}^3 - r_i^3) rho_i, fixed at t = 0 (mass is conserved
//!   exactly); cell density rho_i = m_i / V_i from the node radii; p_i = Tait(rho_i), clipped
//!   below at `p_min` (each clipped cell-step is counted);
//! * artificial viscosity only in compression (u_{i+1} < u_i):
//!   q_i = rho_i (q_quad (du)^2 + q_lin c_i |du|), du = u_{i+1} - u_i (von Neumann & Richtmyer
//!   1950 quadratic term plus Landshoff's linear term, Landshoff LA-1930 (1955));
//!   radial stretching of a converging shell (du > 0) does not trigger it;
//! * momentum on the dual (node) mass M_j = (m_{j-1} + m_j)/2:
//!   M_j du_j/dt = 4 pi r_j^2 [(p + q)_{j-1} - (p + q)_j], with (p + q)_{-1} = 0 (vacuum inside
//!   the bubble) and M_0 = m_0/2; this is -dE/dr_j of the discrete internal energy, i.e.
//!   the energy-compatible force;
//! * time integration: kick–drift–kick leapfrog (velocity Verlet), q evaluated with the
//!   half-step velocities; dt = cfl min_i dr_i / s_i with the cell signal speed
//!   s_i = c_i + max(|u_i|, |u_{i+1}|) + 2 (q_quad |du| + q_lin c_i) [last term only in
//!   compression] (c + |u| as requested, conservative for a Lagrangian mesh);
//! * graded mesh: dr_i = dr_0 g^i, geometric ratio g = `growth`, smallest cells at the wall;
//!   a k-times refined mesh uses k n cells with ratio g^(1/k), i.e. every cell split in k;
//! * outer node: rigid wall (u_n = 0) or a characteristic wavemaker (see [`Outer`]).
//!
//! Integration stops at the first rebound of the wall (u_0 > 0 once R has fallen below
//! 0.999 R0, so that round-off precursors do not count), when
//! R < `stop_radius_fraction` R0, or at `t_end`.

use crate::physics::eos::Tait;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Initial state of the liquid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Initial {
    /// Liquid at rest with the incompressible Rayleigh–Plesset field at t = 0+,
    /// p(r) = p_inf (1 - R0/r) (physics-notes §7.1 with R' = 0, p_B = 0), density from Tait.
    IncompressibleField { p_inf: f64 },
    /// Liquid at rest, p = 0, rho = rho0 everywhere.
    Rest,
}

/// Outer boundary (node n).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Outer {
    /// u_n = 0.
    RigidWall,
    /// Characteristic wavemaker: the incoming invariant J- = u - F(p) is held at
    /// S(t) (-2 F(p_w)), S(t) = (1 - cos(pi t/t_ramp))/2 for t < t_ramp and 1 after; the
    /// outgoing invariant J+ = u + F(p) is taken from the adjacent interior node/cell
    /// (u_{n-1}, p_{n-1}), and u_n = (J+ + J-)/2. F is the Tait Riemann variable
    /// [`Tait::riemann_f`] (Riemann invariants of 1-D isentropic flow, Courant & Friedrichs,
    /// "Supersonic flow and shock waves", 1948; physics-notes §5.2). Into liquid at rest it
    /// sends a simple wave of pressure p_w (u = -F(p_w) = -38.07 m/s at 60 MPa) and lets
    /// outgoing waves leave, in the planar, local-characteristic sense: the spherical
    /// -2cu/r source is not included at the boundary.
    ///
    /// Consequence (spherical geometry): the converging wave that satisfies this condition is
    /// not a constant-pressure wave. In linear acoustics p = F(t - (r_o - r)/c0)/r with
    /// F - (c0/(2 r_o)) int F dt = p_w r_o S(t), so behind the front the pressure rises as
    /// exp(c0 t/(2 r_o)) (e-folding 0.89 us at r_o = 7 R0); at 60 MPa the outermost cell
    /// carries 60 MPa at the front and about 105 MPa by the time the bubble collapses.
    Wavemaker { p_w: f64, t_ramp: f64 },
}

/// Configuration of [`solve`] (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spherical1dConfig {
    /// Initial bubble radius R0, m.
    pub r_bubble: f64,
    /// Initial radius of the outer boundary, m.
    pub r_outer: f64,
    /// Liquid EOS.
    pub tait: Tait,
    /// Number of cells.
    pub n_cells: usize,
    /// Geometric growth ratio of adjacent cell widths (1 = uniform).
    pub growth: f64,
    pub initial: Initial,
    pub outer: Outer,
    /// CFL number (<= ~0.5).
    pub cfl: f64,
    /// Linear (Landshoff) artificial-viscosity coefficient (default 0.1). It acts on
    /// infinitesimal compressions too (a numerical viscosity ~ q_lin c dr that diffuses
    /// acoustic fronts); 0 is right for purely acoustic runs, 0.5 removes the post-shock
    /// ringing at the bubble wall but visibly smears a small-amplitude front.
    pub q_lin: f64,
    /// Quadratic (von Neumann–Richtmyer) artificial-viscosity coefficient (default 1.0).
    pub q_quad: f64,
    /// Pressure floor, Pa (clipped cells are counted).
    pub p_min: f64,
    /// End time, s.
    pub t_end: f64,
    /// Stop when R < stop_radius_fraction R0.
    pub stop_radius_fraction: f64,
    /// Eulerian probe radii (distance from the bubble centre), m.
    pub probe_radii: Vec<f64>,
    /// Sampling interval of `t`, `r`, `v`, `probe_p`, s.
    pub sample_dt: f64,
}

/// R0 of the issue's bubble cases, m.
pub const ISSUE_R0: f64 = 0.095e-3;

impl Spherical1dConfig {
    /// Clean case: `Initial::IncompressibleField { p_inf: 60 MPa }`, R0 = 0.095 mm, rigid wall
    /// at 7 R0, mesh n = 150 cells with growth 1.03 (dr_0 = 0.21 um, dr_max = 17 um; the
    /// error is dominated by the wall cells, which a converging shell stretches as (R0/R)^2),
    /// probes at 1.5, 3.5, 6 R0, stop at 0.05 R0. With [`converged_reference`] (150/300/600
    /// cells) t(0.2 R0) agrees to 0.015 % between the two finest meshes.
    pub fn clean_case() -> Self {
        let r0 = ISSUE_R0;
        Spherical1dConfig {
            r_bubble: r0,
            r_outer: 7.0 * r0,
            tait: Tait::default(),
            n_cells: 150,
            growth: 1.03,
            initial: Initial::IncompressibleField { p_inf: 60e6 },
            outer: Outer::RigidWall,
            cfl: 0.4,
            q_lin: 0.1,
            q_quad: 1.0,
            p_min: -10e6,
            t_end: 2e-6,
            stop_radius_fraction: 0.05,
            probe_radii: vec![1.5 * r0, 3.5 * r0, 6.0 * r0],
            sample_dt: 0.5e-9,
        }
    }

    /// Wavemaker case: liquid at rest, `Outer::Wavemaker { p_w: 60 MPa, t_ramp: 12.7 ns }` at
    /// 7 R0, otherwise as [`Self::clean_case`] but on a nearly uniform mesh that carries the
    /// 19 um ramp and the converging shock everywhere: n = 400, growth 1.003
    /// (dr_0 = 0.74 um, dr_max = 2.4 um). When the ~330 MPa converging shock reaches the
    /// free wall, the first few cells overshoot into tension for ~5 ns (post-shock ringing
    /// of the staggered scheme, q_lin = 0.1) and are clipped at p_min: a few hundred
    /// cell-steps, with no effect on R(t) (p_min = -1 GPa gives the same t(0.2 R0) to 1e-5).
    pub fn wavemaker_case() -> Self {
        Spherical1dConfig {
            initial: Initial::Rest,
            outer: Outer::Wavemaker {
                p_w: 60e6,
                t_ramp: 12.7e-9,
            },
            n_cells: 400,
            growth: 1.003,
            ..Self::clean_case()
        }
    }

    /// Node radii of the graded mesh: dr_i = dr_0 growth^i, sum = r_outer - r_bubble.
    pub fn mesh(&self) -> Vec<f64> {
        let n = self.n_cells;
        let l = self.r_outer - self.r_bubble;
        let g = self.growth;
        let dr0 = if (g - 1.0).abs() < 1e-14 {
            l / n as f64
        } else {
            l * (g - 1.0) / (g.powi(n as i32) - 1.0)
        };
        let mut r = Vec::with_capacity(n + 1);
        r.push(self.r_bubble);
        let mut dr = dr0;
        for _ in 0..n {
            let last = *r.last().unwrap();
            r.push(last + dr);
            dr *= g;
        }
        r[n] = self.r_outer;
        r
    }

    /// The same problem on a mesh refined k times (k n cells, ratio growth^(1/k)).
    pub fn refined(&self, k: usize) -> Self {
        Spherical1dConfig {
            n_cells: self.n_cells * k,
            growth: self.growth.powf(1.0 / k as f64),
            ..self.clone()
        }
    }
}

impl Default for Spherical1dConfig {
    fn default() -> Self {
        Self::clean_case()
    }
}

/// Why [`solve`] stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// R < stop_radius_fraction R0.
    RadiusFraction,
    /// First rebound of the wall (u_0 > 0 once R < 0.999 R0).
    Rebound,
    /// t_end reached.
    EndTime,
    /// Tangled mesh or non-finite state.
    Failure,
}

/// Result of [`solve`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Spherical1dSolution {
    /// Sample times (every `sample_dt`, plus the last step), s.
    pub t: Vec<f64>,
    /// Bubble radius R = r_0 at `t`, m.
    pub r: Vec<f64>,
    /// Wall velocity u_0 at `t`, m/s.
    pub v: Vec<f64>,
    /// Probe radii, m.
    pub probe_radii: Vec<f64>,
    /// Pressure at each probe radius (outer index = probe) at `t`, Pa; linear in r between
    /// cell centres, p = 0 inside the bubble (vacuum).
    pub probe_p: Vec<Vec<f64>>,
    /// Pressure of the outermost cell at `t` (the pressure the outer boundary actually
    /// carries), Pa.
    pub p_outer: Vec<f64>,
    /// Radius of the outer node at `t`, m.
    pub r_outer: Vec<f64>,
    /// Peak pressure of each probe over all time steps: (time, pressure).
    pub probe_peak: Vec<(f64, f64)>,
    /// Wall history at every time step (for accurate crossing times): time, R.
    pub step_t: Vec<f64>,
    pub step_r: Vec<f64>,
    /// Number of cell-steps whose pressure was clipped at p_min.
    pub clipped: u64,
    /// First clipping: (time, cell-centre radius), if any.
    pub first_clip: Option<(f64, f64)>,
    /// Number of time steps.
    pub steps: u64,
    pub stop: StopReason,
    /// R0, m.
    pub r0: f64,
    pub n_cells: usize,
    /// Total liquid mass at t = 0 and at the end (sum rho_i V_i), kg.
    pub mass_initial: f64,
    pub mass_final: f64,
    /// Largest cell pressure seen anywhere (time, radius, p).
    pub p_max: (f64, f64, f64),
}

impl Spherical1dSolution {
    /// First time R = fraction R0 (linear interpolation between time steps).
    pub fn time_to_radius(&self, fraction: f64) -> Option<f64> {
        let target = fraction * self.r0;
        let i = self.step_r.iter().position(|&r| r <= target)?;
        if i == 0 {
            return Some(self.step_t[0]);
        }
        let (t0, t1, r0, r1) = (
            self.step_t[i - 1],
            self.step_t[i],
            self.step_r[i - 1],
            self.step_r[i],
        );
        Some(t0 + (t1 - t0) * (r0 - target) / (r0 - r1))
    }

    /// First sample time at which probe `k` reaches pressure `p` (linear interpolation between
    /// samples of `t`), s.
    pub fn probe_first_crossing(&self, k: usize, p: f64) -> Option<f64> {
        let v = &self.probe_p[k];
        let i = v.iter().position(|&x| x >= p)?;
        if i == 0 {
            return Some(self.t[0]);
        }
        Some(self.t[i - 1] + (self.t[i] - self.t[i - 1]) * (p - v[i - 1]) / (v[i] - v[i - 1]))
    }

    /// Minimum radius reached and its time: (t, R).
    pub fn min_radius(&self) -> (f64, f64) {
        let (i, r) = self
            .step_r
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |a, (i, &r)| if r < a.1 { (i, r) } else { a },
            );
        (self.step_t[i], r)
    }
}

/// V(a, b) = 4 pi/3 (b^3 - a^3) = 4 pi/3 (b - a)(b^2 + a b + a^2) (no cancellation).
#[inline]
fn shell_volume(a: f64, b: f64) -> f64 {
    4.0 / 3.0 * PI * (b - a) * (b * b + a * b + a * a)
}

/// Pressure at Eulerian radius `x`: linear between cell centres, p = 0 at and inside the wall.
fn probe_pressure(r: &[f64], p: &[f64], x: f64) -> f64 {
    let n = p.len();
    if x <= r[0] {
        return 0.0;
    }
    if x >= r[n] {
        return f64::NAN;
    }
    let k = r.partition_point(|&ri| ri <= x) - 1; // cell containing x
    let xc = |i: usize| 0.5 * (r[i] + r[i + 1]);
    let (j, jn) = if x < xc(k) {
        if k == 0 {
            // between the wall (p = 0) and the first centre
            return p[0] * (x - r[0]) / (xc(0) - r[0]);
        }
        (k - 1, k)
    } else {
        if k + 1 >= n {
            return p[n - 1];
        }
        (k, k + 1)
    };
    let w = (x - xc(j)) / (xc(jn) - xc(j));
    p[j] + w * (p[jn] - p[j])
}

/// Mutable solver state.
struct State {
    r: Vec<f64>,
    u: Vec<f64>,
    m: Vec<f64>,
    node_m: Vec<f64>,
    rho: Vec<f64>,
    p: Vec<f64>,
    c: Vec<f64>,
    pq: Vec<f64>,
    a: Vec<f64>,
}

impl State {
    /// Density, pressure (clipped), sound speed, viscosity and nodal accelerations from the
    /// current radii and velocities; returns (number clipped, stable dt / cfl).
    fn evaluate(&mut self, cfg: &Spherical1dConfig) -> (u64, f64) {
        let n = self.m.len();
        let t = &cfg.tait;
        let mut clipped = 0;
        let mut dt = f64::INFINITY;
        for i in 0..n {
            let (a, b) = (self.r[i], self.r[i + 1]);
            let rho = self.m[i] / shell_volume(a, b);
            let mut p = t.pressure(rho);
            if p < cfg.p_min {
                p = cfg.p_min;
                clipped += 1;
            }
            let c = t.sound_speed(rho);
            let du = self.u[i + 1] - self.u[i];
            let (q, sq) = if du < 0.0 {
                (
                    rho * (cfg.q_quad * du * du - cfg.q_lin * c * du),
                    2.0 * (cfg.q_quad * -du + cfg.q_lin * c),
                )
            } else {
                (0.0, 0.0)
            };
            self.rho[i] = rho;
            self.p[i] = p;
            self.c[i] = c;
            self.pq[i] = p + q;
            let s = c + self.u[i].abs().max(self.u[i + 1].abs()) + sq;
            dt = dt.min((b - a) / s);
        }
        let four_pi = 4.0 * PI;
        self.a[0] = -four_pi * self.r[0] * self.r[0] * self.pq[0] / self.node_m[0];
        for j in 1..n {
            self.a[j] =
                four_pi * self.r[j] * self.r[j] * (self.pq[j - 1] - self.pq[j]) / self.node_m[j];
        }
        self.a[n] = 0.0;
        (clipped, dt)
    }

    /// Velocity of the outer node at time `time` (boundary condition).
    fn outer_velocity(&self, cfg: &Spherical1dConfig, time: f64) -> f64 {
        let n = self.m.len();
        match cfg.outer {
            Outer::RigidWall => 0.0,
            Outer::Wavemaker { p_w, t_ramp } => {
                let s = if time < t_ramp {
                    0.5 * (1.0 - (PI * time / t_ramp).cos())
                } else {
                    1.0
                };
                let j_minus = -2.0 * s * cfg.tait.riemann_f(p_w);
                let j_plus = self.u[n - 1] + cfg.tait.riemann_f(self.p[n - 1]);
                0.5 * (j_plus + j_minus)
            }
        }
    }
}

/// Run the 1-D spherical Lagrangian solver (scheme in the module documentation).
pub fn solve(cfg: &Spherical1dConfig) -> Spherical1dSolution {
    let n = cfg.n_cells;
    assert!(n >= 2 && cfg.r_outer > cfg.r_bubble && cfg.growth > 0.0);
    let r = cfg.mesh();
    let tait = cfg.tait;
    // Cell masses: 3-point Gauss–Legendre quadrature of int 4 pi r^2 rho(p(r)) dr.
    let rho_init = |x: f64| match cfg.initial {
        Initial::IncompressibleField { p_inf } => tait.density(p_inf * (1.0 - cfg.r_bubble / x)),
        Initial::Rest => tait.rho0,
    };
    let gl = [
        (-(0.6f64).sqrt(), 5.0 / 9.0),
        (0.0, 8.0 / 9.0),
        ((0.6f64).sqrt(), 5.0 / 9.0),
    ];
    let m: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = (r[i], r[i + 1]);
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            let mut s = 0.0;
            for &(xi, w) in &gl {
                let x = mid + half * xi;
                s += w * 4.0 * PI * x * x * rho_init(x);
            }
            s * half
        })
        .collect();
    let mut node_m = vec![0.0; n + 1];
    node_m[0] = 0.5 * m[0];
    for j in 1..n {
        node_m[j] = 0.5 * (m[j - 1] + m[j]);
    }
    node_m[n] = 0.5 * m[n - 1];
    let mut st = State {
        r,
        u: vec![0.0; n + 1],
        m,
        node_m,
        rho: vec![0.0; n],
        p: vec![0.0; n],
        c: vec![0.0; n],
        pq: vec![0.0; n],
        a: vec![0.0; n + 1],
    };
    let mass_initial: f64 = st.m.iter().sum();
    let (mut clipped, mut dt_stable) = st.evaluate(cfg);

    let np = cfg.probe_radii.len();
    let mut sol = Spherical1dSolution {
        t: Vec::new(),
        r: Vec::new(),
        v: Vec::new(),
        probe_radii: cfg.probe_radii.clone(),
        probe_p: vec![Vec::new(); np],
        p_outer: Vec::new(),
        r_outer: Vec::new(),
        probe_peak: vec![(0.0, f64::NEG_INFINITY); np],
        step_t: vec![0.0],
        step_r: vec![cfg.r_bubble],
        clipped: 0,
        first_clip: None,
        steps: 0,
        stop: StopReason::EndTime,
        r0: cfg.r_bubble,
        n_cells: n,
        mass_initial,
        mass_final: mass_initial,
        p_max: (0.0, 0.0, f64::NEG_INFINITY),
    };
    let record = |sol: &mut Spherical1dSolution, st: &State, t: f64| {
        sol.t.push(t);
        sol.r.push(st.r[0]);
        sol.v.push(st.u[0]);
        sol.p_outer.push(st.p[n - 1]);
        sol.r_outer.push(st.r[n]);
        for (k, &x) in cfg.probe_radii.iter().enumerate() {
            sol.probe_p[k].push(probe_pressure(&st.r, &st.p, x));
        }
    };
    record(&mut sol, &st, 0.0);
    let mut next_sample = cfg.sample_dt;
    let mut t = 0.0;
    let mut collapsing = false;
    let mut r_min = cfg.r_bubble;
    loop {
        let dt = (cfg.cfl * dt_stable).min(cfg.t_end - t);
        // kick (half step), outer node from the boundary condition
        for j in 0..n {
            st.u[j] += 0.5 * dt * st.a[j];
        }
        st.u[n] = st.outer_velocity(cfg, t + 0.5 * dt);
        // drift
        for j in 0..=n {
            st.r[j] += dt * st.u[j];
        }
        let tangled = st.r[0] <= 0.0 || st.r.windows(2).any(|w| w[1] <= w[0]);
        let (cl, dts) = st.evaluate(cfg);
        clipped += cl;
        if cl > 0 && sol.first_clip.is_none() {
            let i = st.p.iter().position(|&p| p <= cfg.p_min).unwrap_or(0);
            sol.first_clip = Some((t + dt, 0.5 * (st.r[i] + st.r[i + 1])));
        }
        dt_stable = dts;
        for j in 0..n {
            st.u[j] += 0.5 * dt * st.a[j];
        }
        t += dt;
        st.u[n] = st.outer_velocity(cfg, t);
        sol.steps += 1;
        sol.step_t.push(t);
        sol.step_r.push(st.r[0]);
        for (k, &x) in cfg.probe_radii.iter().enumerate() {
            let p = probe_pressure(&st.r, &st.p, x);
            if p > sol.probe_peak[k].1 {
                sol.probe_peak[k] = (t, p);
            }
        }
        let (imax, pmax) =
            st.p.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |a, (i, &p)| if p > a.1 { (i, p) } else { a },
            );
        if pmax > sol.p_max.2 {
            sol.p_max = (t, 0.5 * (st.r[imax] + st.r[imax + 1]), pmax);
        }
        r_min = r_min.min(st.r[0]);
        if r_min < (1.0 - 1e-3) * cfg.r_bubble {
            collapsing = true;
        }
        let stop = if tangled || !st.r[0].is_finite() || !st.u[0].is_finite() {
            Some(StopReason::Failure)
        } else if st.r[0] < cfg.stop_radius_fraction * cfg.r_bubble {
            Some(StopReason::RadiusFraction)
        } else if collapsing && st.u[0] > 0.0 {
            Some(StopReason::Rebound)
        } else if t >= cfg.t_end {
            Some(StopReason::EndTime)
        } else {
            None
        };
        if stop.is_some() || t >= next_sample {
            record(&mut sol, &st, t);
            while next_sample <= t {
                next_sample += cfg.sample_dt;
            }
        }
        if let Some(s) = stop {
            sol.stop = s;
            break;
        }
    }
    sol.clipped = clipped;
    sol.mass_final = (0..n)
        .map(|i| st.rho[i] * shell_volume(st.r[i], st.r[i + 1]))
        .sum();
    sol
}

/// Mesh-convergence report of [`converged_reference`] (meshes n, 2n, 4n).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ConvergenceReport {
    pub n_cells: [usize; 3],
    pub growth: [f64; 3],
    /// Times to reach 0.5, 0.2 and 0.1 R0 on each mesh (NaN if not reached), s.
    pub t_05: [f64; 3],
    pub t_02: [f64; 3],
    pub t_01: [f64; 3],
    /// |t_02(n) - t_02(2n)| / t_02(2n) and |t_02(2n) - t_02(4n)| / t_02(4n).
    pub rel_diff_02: [f64; 2],
    /// Observed order log2(|t(n) - t(2n)| / |t(2n) - t(4n)|) for t(0.2 R0).
    pub order_02: f64,
    /// Richardson extrapolation of t(0.2 R0) from the two finest meshes with the observed
    /// order (falls back to the finest value when the order is not meaningful), s.
    pub t_02_extrapolated: f64,
    /// Wall-clock time of each run, s.
    pub wall_s: [f64; 3],
}

/// Run `config` on meshes n, 2n, 4n ([`Spherical1dConfig::refined`]) and return the finest
/// solution with the convergence report of the collapse times.
pub fn converged_reference(config: &Spherical1dConfig) -> (Spherical1dSolution, ConvergenceReport) {
    let mut sols = Vec::new();
    let mut wall = [0.0; 3];
    let mut rep = ConvergenceReport {
        n_cells: [0; 3],
        growth: [0.0; 3],
        t_05: [f64::NAN; 3],
        t_02: [f64::NAN; 3],
        t_01: [f64::NAN; 3],
        rel_diff_02: [f64::NAN; 2],
        order_02: f64::NAN,
        t_02_extrapolated: f64::NAN,
        wall_s: [0.0; 3],
    };
    for (k, &f) in [1usize, 2, 4].iter().enumerate() {
        let c = config.refined(f);
        let start = std::time::Instant::now();
        let s = solve(&c);
        wall[k] = start.elapsed().as_secs_f64();
        rep.n_cells[k] = c.n_cells;
        rep.growth[k] = c.growth;
        rep.t_05[k] = s.time_to_radius(0.5).unwrap_or(f64::NAN);
        rep.t_02[k] = s.time_to_radius(0.2).unwrap_or(f64::NAN);
        rep.t_01[k] = s.time_to_radius(0.1).unwrap_or(f64::NAN);
        sols.push(s);
    }
    rep.wall_s = wall;
    let t = rep.t_02;
    rep.rel_diff_02 = [((t[0] - t[1]) / t[1]).abs(), ((t[1] - t[2]) / t[2]).abs()];
    let (d1, d2) = (t[0] - t[1], t[1] - t[2]);
    rep.order_02 = (d1 / d2).abs().log2();
    rep.t_02_extrapolated = if d1 * d2 > 0.0 && rep.order_02 > 0.5 {
        t[2] - d2 / (2f64.powf(rep.order_02) - 1.0)
    } else {
        t[2]
    };
    (sols.pop().unwrap(), rep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::bubble_odes::{integrate_bubble, time_to_radius, BubbleModel};

    fn ns(t: f64) -> f64 {
        t * 1e9
    }

    #[test]
    fn clean_case_converged_and_matches_previous_check() {
        let (s, rep) = converged_reference(&Spherical1dConfig::clean_case());
        eprintln!("{rep:?}");
        assert_eq!(s.stop, StopReason::RadiusFraction);
        // three meshes agree to 0.1 % in t(0.2 R0)
        assert!(
            rep.rel_diff_02[0] < 1e-3 && rep.rel_diff_02[1] < 1e-3,
            "{:?}",
            rep.rel_diff_02
        );
        // previous independent check: 338 / 379 / 385 ns at 0.5 / 0.2 / 0.1 R0
        let t02 = s.time_to_radius(0.2).unwrap();
        assert!((t02 / 379e-9 - 1.0).abs() < 0.01, "{}", ns(t02));
        assert!((s.time_to_radius(0.5).unwrap() / 338e-9 - 1.0).abs() < 0.01);
        assert!((s.time_to_radius(0.1).unwrap() / 385e-9 - 1.0).abs() < 0.01);
        // compressible collapse is slower than RP and slightly faster than KM / Gilmore
        let km = integrate_bubble(
            BubbleModel::KellerMiksis { c: 1500.0 },
            &Tait::default(),
            ISSUE_R0,
            60e6,
            0.02,
        );
        let rp = integrate_bubble(
            BubbleModel::RayleighPlesset,
            &Tait::default(),
            ISSUE_R0,
            60e6,
            0.02,
        );
        let (t_km, t_rp) = (
            time_to_radius(&km, 0.2 * ISSUE_R0).unwrap(),
            time_to_radius(&rp, 0.2 * ISSUE_R0).unwrap(),
        );
        assert!(
            t_rp < t02 && t02 < t_km,
            "RP {} 1-D {} KM {}",
            ns(t_rp),
            ns(t02),
            ns(t_km)
        );
        assert_eq!(s.clipped, 0);
    }

    #[test]
    fn mass_conserved_exactly() {
        let cfg = Spherical1dConfig {
            n_cells: 60,
            growth: 1.05,
            ..Spherical1dConfig::wavemaker_case()
        };
        let s = solve(&cfg);
        assert!(s.steps > 100);
        assert!(
            (s.mass_final / s.mass_initial - 1.0).abs() < 1e-13,
            "{} {}",
            s.mass_final,
            s.mass_initial
        );
        // and the initial mass is the Tait-density integral: rho0 * shell volume for Initial::Rest
        let v = 4.0 / 3.0 * PI * (cfg.r_outer.powi(3) - cfg.r_bubble.powi(3));
        assert!((s.mass_initial / (1000.0 * v) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn linear_acoustics_converging_wave() {
        // Small-amplitude wavemaker pulse into liquid at rest. Linear acoustics: the converging
        // solution p = F(tau)/r, tau = t - (r_o - r)/c0, rho u = -F/(c0 r) + int F dt / r^2,
        // satisfies the boundary condition u - p/(rho c0) = -2 p_w S(t)/(rho c0) at r_o when
        // F - kappa int_0^tau F = p_w r_o S, kappa = c0/(2 r_o), i.e.
        // F(tau) = p_w r_o int_0^tau S'(s) exp(kappa (tau - s)) ds [derivation in the report].
        // So the front reaches r at (r_o - r)/c0 and its amplitude grows as r_o/r, with a slow
        // exp(kappa tau) rise behind it (the spherical near field).
        let r0 = ISSUE_R0;
        let (p_w, t_ramp) = (0.1e6, 12.7e-9);
        let cfg = Spherical1dConfig {
            initial: Initial::Rest,
            outer: Outer::Wavemaker { p_w, t_ramp },
            n_cells: 800,
            growth: 1.0,
            t_end: 6.0 * r0 / 1500.0 + 20e-9,
            sample_dt: 0.05e-9,
            // no shock: switch off the linear viscosity, which acts on infinitesimal
            // compressions too and would diffuse the front (nu ~ q_lin c dr)
            q_lin: 0.0,
            ..Spherical1dConfig::clean_case()
        };
        let s = solve(&cfg);
        assert_eq!(s.stop, StopReason::EndTime);
        let (c0, ro) = (cfg.tait.c0, cfg.r_outer);
        let kappa = c0 / (2.0 * ro);
        let f_exact = |tau: f64| {
            let m = 400;
            let smax = tau.min(t_ramp);
            if smax <= 0.0 {
                return 0.0;
            }
            (0..m)
                .map(|j| {
                    let sj = (j as f64 + 0.5) / m as f64 * smax;
                    0.5 * PI / t_ramp * (PI * sj / t_ramp).sin() * (kappa * (tau - sj)).exp()
                })
                .sum::<f64>()
                * smax
                / m as f64
                * p_w
                * ro
        };
        for (k, &x) in cfg.probe_radii.iter().enumerate() {
            let amp = p_w * ro / x;
            let t_arr = (ro - x) / c0;
            let t_half = s.probe_first_crossing(k, 0.5 * amp).unwrap() - 0.5 * t_ramp;
            // value one ramp time after the front has fully arrived
            let i = s.t.iter().position(|&t| t >= t_arr + 1.5 * t_ramp).unwrap();
            let p_after = s.probe_p[k][i];
            // largest deviation from the exact linear solution around the front
            let mut dev = 0.0f64;
            for (j, &t) in s.t.iter().enumerate() {
                if (t - t_arr).abs() < 2.0 * t_ramp {
                    dev = dev.max((s.probe_p[k][j] - f_exact(t - t_arr) / x).abs() / amp);
                }
            }
            eprintln!(
                "r = {:.1} R0: arrival {:.3} ns (expected {:.3}), p {:.4} x p_w r_o/r (exact linear {:.4}), max deviation {:.4}",
                x / r0,
                ns(t_half),
                ns(t_arr),
                p_after / amp,
                f_exact(s.t[i] - t_arr) / (p_w * ro),
                dev
            );
            assert!((t_half / t_arr - 1.0).abs() < 0.01);
            assert!((p_after / amp - 1.0).abs() < 0.03, "{}", p_after / amp);
            // plateau vs the exact linear solution; the front deviation is dominated by the
            // leapfrog phase lag (~(k dr)^2/24 ~ 6e-4 of the travel time here)
            assert!((p_after - f_exact(s.t[i] - t_arr) / x).abs() / amp < 0.01);
            assert!(dev < 0.05, "{dev}");
        }
    }

    #[test]
    fn wavemaker_case_converged_and_faster_than_rp() {
        let (s, rep) = converged_reference(&Spherical1dConfig::wavemaker_case());
        eprintln!("{rep:?}");
        assert_eq!(s.stop, StopReason::RadiusFraction);
        assert!(rep.rel_diff_02[1] < 1e-3, "{:?}", rep.rel_diff_02);
        // the wave arrives at the wall, then the focused wave collapses the bubble faster than
        // RP at 60 MPa from rest
        let t_arr = s.time_to_radius(1.0 - 1e-4).unwrap();
        let rp = integrate_bubble(
            BubbleModel::RayleighPlesset,
            &Tait::default(),
            ISSUE_R0,
            60e6,
            0.02,
        );
        let t_rp = time_to_radius(&rp, 0.2 * ISSUE_R0).unwrap();
        let t02 = s.time_to_radius(0.2).unwrap();
        assert!(
            t02 - t_arr < 0.5 * t_rp,
            "{} {} {}",
            ns(t_arr),
            ns(t02),
            ns(t_rp)
        );
        // front amplitudes ~ 60 MPa x 7R0/r (probe 1.5 R0 peak > 280 MPa, 6 R0 > 70 MPa)
        assert!(
            s.probe_peak[0].1 > 280e6 && s.probe_peak[2].1 > 70e6,
            "{:?}",
            s.probe_peak
        );
    }

    /// Prints the reference numbers: `cargo test --release --lib spherical1d::tests::print -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn print_reference_numbers() {
        for (name, cfg) in [
            ("clean", Spherical1dConfig::clean_case()),
            ("wavemaker", Spherical1dConfig::wavemaker_case()),
        ] {
            let (s, rep) = converged_reference(&cfg);
            eprintln!("== {name}: {rep:#?}");
            eprintln!(
                "stop {:?}, steps {}, clipped {} (first {:?}), p_max {:?}",
                s.stop, s.steps, s.clipped, s.first_clip, s.p_max
            );
            eprintln!(
                "wall starts moving (R < 0.9999 R0) at {:?} ns",
                s.time_to_radius(1.0 - 1e-4).map(ns)
            );
            for f in [0.5, 0.2, 0.1, 0.05] {
                eprintln!("t({f} R0) = {:?} ns", s.time_to_radius(f).map(ns));
            }
            for (k, &x) in s.probe_radii.iter().enumerate() {
                let first = s
                    .probe_first_crossing(k, 0.5 * 60e6 * 7.0 * ISSUE_R0 / x)
                    .map(ns);
                eprintln!(
                    "probe {:.1} R0: peak {:.1} MPa at {:.2} ns; half front-amplitude at {:?} ns",
                    x / ISSUE_R0,
                    s.probe_peak[k].1 / 1e6,
                    ns(s.probe_peak[k].0),
                    first
                );
            }
            for i in (0..s.t.len()).step_by(20) {
                eprintln!(
                    "{:8.2} R/R0 {:.5} u_wall {:9.2} p(1.5, 3.5, 6 R0) {:9.2} {:9.2} {:9.2} p_outer {:9.2} MPa",
                    ns(s.t[i]),
                    s.r[i] / s.r0,
                    s.v[i],
                    s.probe_p[0][i] / 1e6,
                    s.probe_p[1][i] / 1e6,
                    s.probe_p[2][i] / 1e6,
                    s.p_outer[i] / 1e6
                );
            }
        }
    }
}
