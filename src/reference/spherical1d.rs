//! 1-D spherically symmetric Lagrangian compressible solver for Tait water around a vacuum
//! bubble: the reference for the SPH bubble cases (physics-notes §5.2, §7.1).
//!
//! Scheme: staggered Lagrangian finite differences of von Neumann–Richtmyer type
//! (J. von Neumann & R. D. Richtmyer, J. Appl. Phys. 21 (1950) 232; spherical form as in
//! M. L. Wilkins, "Calculation of elastic-plastic flow", UCRL-7322 (1963), and Caramana,
//! Shashkov & Whalen, J. Comput. Phys. 144 (1998) 70 for the compatible ("area-weighted")
//! nodal force):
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
    /// [`Tait::riemann_f`] (Courant & Friedrichs, "Supersonic flow and shock waves", 1948,
    /// §34–§37; physics-notes §5.2-2). Into liquid at rest it sends a simple wave of pressure
    /// p_w (u = -F(p_w) = -38.07 m/s at 60 MPa) and lets outgoing waves leave (in the planar,
    /// 1-D-characteristic sense; the spherical 2cu/r source is not included at the boundary).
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
    /// Linear (Landshoff) artificial-viscosity coefficient.
    pub q_lin: f64,
    /// Quadratic (von Neumann–Richtmyer) artificial-viscosity coefficient.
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
    /// at 7 R0, mesh n = 200 cells with growth 1.01 (dr_0 = 0.44 um, dr_max = 3.2 um),
    /// probes at 1.5, 3.5, 6 R0, stop at 0.05 R0.
    pub fn clean_case() -> Self {
        let r0 = ISSUE_R0;
        Spherical1dConfig {
            r_bubble: r0,
            r_outer: 7.0 * r0,
            tait: Tait::default(),
            n_cells: 200,
            growth: 1.01,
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
    /// 7 R0 (otherwise as [`Self::clean_case`], with a uniform-in-the-outer-part mesh able to
    /// carry the 19 um ramp: n = 400, growth 1.003).
    pub fn wavemaker_case() -> Self {
        Spherical1dConfig {
            initial: Initial::Rest,
            outer: Outer::Wavemaker { p_w: 60e6, t_ramp: 12.7e-9 },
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
        let dr0 = if (g - 1.0).abs() < 1e-14 { l / n as f64 } else { l * (g - 1.0) / (g.powi(n as i32) - 1.0) };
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
        Spherical1dConfig { n_cells: self.n_cells * k, growth: self.growth.powf(1.0 / k as f64), ..self.clone() }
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
    /// Peak pressure of each probe over all time steps: (time, pressure).
    pub probe_peak: Vec<(f64, f64)>,
    /// Wall history at every time step (for accurate crossing times): time, R.
    pub step_t: Vec<f64>,
    pub step_r: Vec<f64>,
    /// Number of cell-steps whose pressure was clipped at p_min.
    pub clipped: u64,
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
        let (t0, t1, r0, r1) = (self.step_t[i - 1], self.step_t[i], self.step_r[i - 1], self.step_r[i]);
        Some(t0 + (t1 - t0) * (r0 - target) / (r0 - r1))
    }

    /// Minimum radius reached and its time: (t, R).
    pub fn min_radius(&self) -> (f64, f64) {
        let (i, r) = self.step_r.iter().enumerate().fold((0, f64::INFINITY), |a, (i, &r)| if r < a.1 { (i, r) } else { a });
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
                (rho * (cfg.q_quad * du * du - cfg.q_lin * c * du), 2.0 * (cfg.q_quad * -du + cfg.q_lin * c))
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
            self.a[j] = four_pi * self.r[j] * self.r[j] * (self.pq[j - 1] - self.pq[j]) / self.node_m[j];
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
                let s = if time < t_ramp { 0.5 * (1.0 - (PI * time / t_ramp).cos()) } else { 1.0 };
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
    let gl = [(-(0.6f64).sqrt(), 5.0 / 9.0), (0.0, 8.0 / 9.0), ((0.6f64).sqrt(), 5.0 / 9.0)];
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
        probe_peak: vec![(0.0, f64::NEG_INFINITY); np],
        step_t: vec![0.0],
        step_r: vec![cfg.r_bubble],
        clipped: 0,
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
        let (imax, pmax) = st.p.iter().enumerate().fold((0, f64::NEG_INFINITY), |a, (i, &p)| if p > a.1 { (i, p) } else { a });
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
    sol.mass_final = (0..n).map(|i| st.rho[i] * shell_volume(st.r[i], st.r[i + 1])).sum();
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

    #[test]
    #[ignore]
    fn explore() {
        for cfg in [Spherical1dConfig::clean_case(), Spherical1dConfig::wavemaker_case()] {
            let (s, rep) = converged_reference(&cfg);
            eprintln!("{rep:#?}");
            eprintln!("stop {:?} steps {} clipped {} peaks {:?} pmax {:?}", s.stop, s.steps, s.clipped, s.probe_peak, s.p_max);
            for f in [0.5, 0.2, 0.1, 0.05] {
                eprintln!("t({f}) = {:?}", s.time_to_radius(f).map(|t| t * 1e9));
            }
        }
    }
}
#[cfg(test)]
mod explore2 {
    use super::*;
    #[test]
    #[ignore]
    fn sweep() {
        let base = Spherical1dConfig::clean_case();
        let mut vars: Vec<(String, Spherical1dConfig)> = vec![];
        for n in [100usize, 200] { for g in [1.02f64, 1.03, 1.04, 1.06] {
            vars.push((format!("n{n}g{g}"), Spherical1dConfig { n_cells: n, growth: g, ..base.clone() }));
        } }
        for (name, cfg) in vars {
            for k in [1usize, 2, 4, 8, 16] {
                let s = solve(&cfg.refined(k));
                let t0 = std::time::Instant::now(); let _ = t0; eprintln!("{name:8} k={k} {:?} steps {} t05 {:.4} t02 {:.4} t01 {:.4}", s.stop, s.steps, s.time_to_radius(0.5).unwrap()*1e9, s.time_to_radius(0.2).unwrap()*1e9, s.time_to_radius(0.1).unwrap()*1e9);
            }
        }
    }
}
