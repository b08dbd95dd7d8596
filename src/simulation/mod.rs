//! The time-step loop: neighbours -> pair interactions -> per-particle updates -> boundaries
//! -> time step. One pair loop and one integrator serve every particle kind.
//!
//! Integrator: kick–drift–kick leapfrog (velocity Verlet) with one force evaluation per step;
//! the evaluation at x_{n+1} uses velocities and densities predicted to t_{n+1} from the
//! previous rates (Monaghan 2005, Rep. Prog. Phys. 68, §9; second order, time-reversible for
//! the conservative part):
//!
//!   v_{n+1/2} = v_n + dt/2 a_n,    rho_{n+1/2} = rho_n + dt/2 D_n,   x_{n+1} = x_n + dt v_{n+1/2}
//!   (a, D)_{n+1} = f(x_{n+1}, v_{n+1/2} + dt/2 a_n, rho_{n+1/2} + dt/2 D_n)
//!   v_{n+1} = v_{n+1/2} + dt/2 a_{n+1},  rho_{n+1} = rho_{n+1/2} + dt/2 D_{n+1}
//!
//! Time step: dt = CFL h / max(c + |v|) and 0.25 sqrt(h / max|a|) (Monaghan 1992 §10).
//! Every gather loop sums each particle's neighbours in a fixed order, so results are bitwise
//! independent of the number of threads.

mod boundary_sums;
mod checks;
mod energy;
mod kick_lanes;
mod liquid_pairs;
pub mod profile;
mod pulse_pass;
mod restart;
mod solid_pass;
mod solid_setup;

use boundary_sums::{boundary_sums, shell_sums, BoundaryFields};
use checks::{density_ok, rates_finite, stress_finite, ParticleState, StateTests, StepSummary};
pub use energy::{EnergyLedger, StateEnergy, LEDGER_TERMS};
use kick_lanes::{
    all_liquid, all_walls, first_kick_liquid4, first_kick_walls4, second_kick_liquid4,
    second_kick_walls4, LaneMaxima,
};
use liquid_pairs::{LaneSums, LiquidA, LiquidPairs, LiquidSums, PairFields};
use profile::Stage;
use solid_pass::SolidPairs;
pub use solid_setup::{
    Absorbing, Coupling, DamageSpec, KahanSum, RemovedParticle, SolidNumerics, SolidSetup,
};

use crate::boundary::indenter::IndentPhase;
use crate::boundary::piston::Piston;
use crate::boundary::wall::WallSums;
use crate::boundary::wavemaker::Wavemaker;
use crate::geometry::Geometry;
use crate::kernel::Kernel;
use crate::lanes::{F4, LANES};
use crate::material::{DamageModel, SymTensor};
use crate::neighbours::{CellGrid, NeighbourBuffer};
use crate::particles::{
    chunks_per_task, compact, opt_slot, par_opt_chunks_mut, permute, reserve_total, HaloMap, Kind,
    Particles, PermuteScratch,
};
use crate::physics::continuity::{exp_of_small, exp_of_small4};
use crate::physics::diffusion::{renormalisation_matrix, sym_apply};
use crate::physics::eos::{tension_clamp, Tait};
use crate::physics::solid::{artificial_stress, Contact};
use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Form of the pressure term (case key `numerics.momentum_form`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MomentumForm {
    /// Symmetric, momentum-conserving (see physics::momentum).
    #[default]
    Symmetric,
    /// Difference form: exact for uniform pressure, not conservative.
    Difference,
    /// GS09 ring-weighted symmetric form with explicit hoop term (experimental).
    RingWeighted,
    /// The area-weighted symmetric form plus `Geometry::self_hoop_acceleration`, paired
    /// with the continuity equation of `Geometry::adjoint_divergence_weight` and the hoop
    /// compression m0 v_r/r: energy-consistent in RZ (with the plain divergence exactly,
    /// up to the floor within 0.25 h of the axis). Experimental: see docs/case-keys.md.
    AreaAdjoint,
}

/// Hoop term of the liquid's continuity equation (case key `numerics.hoop`), used with the
/// area-weighted symmetric pressure force; the ring-weighted and area-adjoint forms always
/// pair with their own adjoint, the particle form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HoopForm {
    /// Flux form (1/r) div_2D(r v), with the gradient of the 2-D divergence (renormalised by
    /// default), handing over to dv_r/dr within h of the axis (`Geometry::hoop_compression`).
    /// With `corrected_divergence = false` it is the exact adjoint of the area-weighted force.
    #[default]
    Flux,
    /// The flux form down to the axis, without the dv_r/dr band (F_a / r_a with r_a
    /// floored at `AXIS_FLOOR_H` h). With `corrected_divergence = false` it is the adjoint
    /// of the area-weighted force at every radius: a lone droplet flying onto the axis keeps
    /// its energy to 1e-3 (tests/energy.rs), where the band lets it compress itself to
    /// 1.6 rho0 and creates two thirds of its kinetic energy. Not for production: in the
    /// medium bubble-near-wall case (energy-consistent numerics) a particle at rest 1.3 dx
    /// from the axis was ejected at 25 km/s (F_a / r_a is noisy on a disordered set near
    /// the axis, which is why `Flux` hands over to dv_r/dr there). Session 9: the ejection
    /// follows a particle at r = 0.011 dx in tension; resumed at half the CFL the event
    /// still comes at 1.095 us, so it is not the time step. A repulsive layer keeping every
    /// particle beyond 0.2 dx of the axis (a conservative penalty potential, tried, not
    /// kept) closed the lone droplet's budget, but the medium case then stopped at 0.948 us
    /// on a particle 1.2 dx from the axis at 2.02 rho0 (density band).
    FluxToAxis,
    /// The particle's own v_r / r (sessions 1-4): not the adjoint of any pressure force
    /// used here with the area-weighted form; kept for comparison.
    Particle,
}

/// Numerical parameters (case table `[numerics]`). The same values are used at every
/// resolution: no per-resolution tuning.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Numerics {
    /// Smoothing kernel.
    pub kernel: Kernel,
    /// Smoothing length over particle spacing, h/dx (default 1.6, physics-notes §2.3).
    pub h_over_dx: f64,
    /// Acoustic Courant number on h: dt = cfl h / max(c + |v|) (default 0.25).
    pub cfl: f64,
    /// Monaghan artificial viscosity alpha (default 0.1).
    pub alpha: f64,
    /// Monaghan artificial viscosity beta (default 0).
    pub beta: f64,
    /// Shock switch (Morris & Monaghan 1997, J. Comput. Phys. 136, eq. 9): each particle's
    /// alpha evolves as d alpha/dt = -(alpha - alpha_min)/tau + max(-div v, 0)(alpha_max -
    /// alpha), tau = h/(0.1 c), alpha_min = `alpha`, pairs use the mean. 0 turns it off.
    pub alpha_max: f64,
    /// Weak-shock switch (0: off, the Morris & Monaghan source above). With alpha_mach =
    /// S0 > 0 each liquid particle's alpha rises at once to
    /// alpha + (alpha_max - alpha) S / (S + S0), S = h max(-div v, 0) / c, the Mach number
    /// of its compression over one smoothing length, and decays from there with the tau
    /// above (this project, session 9). Why: the Morris-Monaghan source integrated over a
    /// front's passage (about h/c) gives only Delta u / c, 0.03-0.13 for the 60 MPa wave of
    /// the wavemaker case, so alpha stays near its floor behind that weak shock, which rings
    /// as an undular bore (+45 % at the 1.5 R0 probe). S is 0.03-0.13 in that front and about
    /// 6e-6 in the 0.1 MPa acoustic pulse of the 1/r test: with S0 = 0.005 the pulse keeps
    /// its decay to 1e-4 and the medium probes come within 3.4 % (tests/fluid_engine.rs,
    /// docs/notes/2026-12-18-session-9.md). Default 0: the validated cases ran without it.
    pub alpha_mach: f64,
    /// delta-SPH density diffusion coefficient (default 0.1; 0 turns it off).
    pub delta: f64,
    /// XSPH velocity smoothing epsilon for the particle drift (Monaghan 1989, J. Comput.
    /// Phys. 82, eq. 2.4): dx/dt = v + eps sum_b V_b (v_b - v_a) W_ab over liquid neighbours
    /// (default 0: off).
    pub xsph: f64,
    /// Particle shifting factor (0: off). The shift per step is
    /// dr_a = -shifting CFL Ma (2h)^2 sum_b [1 + 0.2 (W_ab/W(dx))^4] V_b grad_a W_ab
    /// (Sun, Colagrossi, Marrone & Zhang 2017, J. Comput. Phys. 337, eq. 13 at shifting = 1),
    /// Ma = max|v|/c0, capped at 0.1 dx; at a free surface (smallest eigenvalue of the
    /// renormalisation moment < 0.75) the component towards the void is removed, and the
    /// density is corrected to first order, rho += dr . grad rho. Default 1.
    ///
    /// The shift is not a Hamiltonian motion (the budget books only its density
    /// correction). Measured on the coupled coarse bubble-near-wall case (session 6): energy
    /// error 1.31 % of the boundary work with the defaults, 1.76 % without shifting, 1.87 %
    /// with the plain divergence, 0.55 % with the plain divergence and no shifting. That
    /// last pair (with liquid_gradient_scale) also improves the clean coarse Rayleigh
    /// collapse (t_02 error +0.15 %, RMS 0.18 %, against -1.37 %, 2.05 %), but without the
    /// shift a jet-tip particle of the medium bubble-near-wall case expands to 8 % of rho0 at
    /// the -10 MPa clip, its area grows twelvefold and the run diverges at 1.025 us; with the
    /// particle area floored at the p_min density it stops at 1.092 us (penetration), with
    /// the contact four times stiffer at 0.945 us (density band). With the tension clamp
    /// and spray removal as well (sessions 8-9) that case runs to its end at medium and fine
    /// and closes its budget to 0.30 and 0.16 %: cases/bubble_near_wall.toml ships with
    /// these numerics. The bubble cases (cases/bubble_clean.toml,
    /// cases/bubble_collapse.toml, session 10) run without shifting too (with the
    /// renormalised divergence and `alpha_mach`): the shift moves particles without the
    /// volume change of that motion, so the particle volumes m/rho stop tracking the space
    /// the liquid fills and R_eq depended on its control sphere by 0.10 R0
    /// (tests/fluid_engine.rs). The engine's defaults stay for the other cases.
    pub shifting: f64,
    /// Velocity divergence of the continuity equation with the renormalised gradient
    /// L_a grad W (first-order consistent also at free surfaces, where the plain SPH sum
    /// misses half the kernel; Bonet & Lok 1999, Vila 1999). Default true. false: the plain
    /// divergence with grad W normalised by the lattice moment (liquid_gradient_scale), the
    /// exact adjoint of the area-weighted pressure force together with the flux-form hoop
    /// (see `shifting` for what it measured).
    pub corrected_divergence: bool,
    /// ALE-consistent shift (Sun, Colagrossi, Marrone, Antuono & Zhang 2019, CMAME 348,
    /// eq. 20): the shifted particle also carries the velocity of the field at its new
    /// position, v += (dr . grad) v, the momentum counterpart of the density correction
    /// rho += dr . grad rho (the terms div(rho v (x) du) - v div(rho du) of their momentum
    /// equation for the shifting velocity du). grad v is the renormalised gradient over the
    /// liquid neighbours of the previous evaluation, from a gather loop of its own that runs
    /// only with this option (no memory or time when it is off). Its kinetic energy is
    /// booked with the shifting. Default false: on the coupled coarse bubble-near-wall case
    /// it lowers the energy error from 1.31 % to 1.23 % of the boundary work (with the plain
    /// divergence from 1.47 % to 1.30 %), not enough for issue 7's 1 %, and the validations
    /// were run without it.
    pub shift_velocity_correction: bool,
    /// Tension clamp (physics::eos::tension_clamp): a liquid particle's density is kept at
    /// or above rho(p_min), so that a cavitating particle keeps its volume and the void opens
    /// between the particles; the energy the tension puts into the voids leaves the particles
    /// as the `cavitation` term of the energy budget (<= 0). Default false: the defaults'
    /// shifting keeps the medium bubble-near-wall case clear of such particles. With the energy-consistent pair
    /// (corrected_divergence = false, shifting = 0; see `shifting`) the clamp closes the
    /// coupled coarse budget to 0.56 % of the boundary work, and the medium case, which
    /// without it diverged at 1.025 us, runs to 1.081 us, where a lone spray particle
    /// converging on the axis at 714 m/s is compressed to 2 rho0 by the hoop term (density
    /// band; session 7); with spray removal (`run.spray_removal`) it runs to its end, also
    /// at fine (session 9).
    pub tension_clamp: bool,
    /// Pressure term form.
    pub momentum_form: MomentumForm,
    /// Apply the renormalised kernel gradient L_a grad W (Bonet & Lok 1999, CMAME 180, eq. 62)
    /// to each particle's own stress in the symmetric pressure term (keeps it antisymmetric).
    /// With `corrected_divergence` the continuity equation uses the same L_a, so the pair is
    /// the adjoint of the force (energy-consistent in planar form). At a free surface
    /// (moment eigenvalue below `FREE_SURFACE_LAMBDA`) L_a is the identity, in both terms.
    pub kernel_correction: bool,
    /// Hoop term of the continuity equation with the area-weighted symmetric form
    /// (default flux).
    pub hoop: HoopForm,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            kernel: Kernel::WendlandC2,
            h_over_dx: 1.6,
            cfl: 0.25,
            alpha: 0.1,
            beta: 0.0,
            alpha_max: 1.0,
            alpha_mach: 0.0,
            delta: 0.1,
            xsph: 0.0,
            shifting: 1.0,
            corrected_divergence: true,
            shift_velocity_correction: false,
            tension_clamp: false,
            momentum_form: MomentumForm::Symmetric,
            kernel_correction: false,
            hoop: HoopForm::Flux,
        }
    }
}

/// A run that cannot go on, with a diagnosis.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// NaN/Inf, an escaped particle or a collapsed time step.
    #[error(
        "run diverged at step {step}, t = {time:.6e} s: particle id {id} ({kind:?}) at \
         ({x:.6e}, {y:.6e}) m has {quantity} = {value:e}"
    )]
    Diverged {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Particle id.
        id: u32,
        /// Particle kind.
        kind: Kind,
        /// Position x (or r), m.
        x: f64,
        /// Position y (or z), m.
        y: f64,
        /// What went wrong.
        quantity: String,
        /// The offending value.
        value: f64,
    },
    /// The time step fell below the floor.
    #[error(
        "time step collapsed at step {step}, t = {time:.6e} s: dt = {dt:e} s < floor {floor:e} \
         s (limited by {cause}; the limiting particle is id {id} ({kind:?}) at ({x:.6e}, \
         {y:.6e}) m)"
    )]
    DtCollapse {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// The step.
        dt: f64,
        /// The floor.
        floor: f64,
        /// What limited it.
        cause: String,
        /// The particle with the largest signal speed or acceleration (whichever limited).
        id: u32,
        /// Its kind.
        kind: Kind,
        /// Its position x (or r), m.
        x: f64,
        /// Its position y (or z), m.
        y: f64,
    },
}

impl SimError {
    /// Where it happened (the offending particle's position), m.
    pub fn location(&self) -> DVec2 {
        match self {
            SimError::Diverged { x, y, .. } | SimError::DtCollapse { x, y, .. } => {
                DVec2::new(*x, *y)
            }
        }
    }
}

/// Default sane band of rho / rho0 (liquid: Tait rho0; solid: its reference density) outside
/// which a run is stopped. Upper 2: Tait water at 41 GPa, far beyond any load of this code
/// (5 GPa gives 1.49; a metal at 50 GPa about 1.2); a blow-up passes it within a few steps.
/// Lower 0.01: a liquid particle flung off a free surface or torn from a rebounding collapse
/// keeps the density it had when it lost its neighbours, which the continuity equation takes
/// far below rho0 while its pressure is clipped at p_min (0.46 within 3 steps for a particle
/// leaving at 4 km/s; 0.198 after the coarse Rayleigh collapse next to the wall, issue 6).
/// Such spray is legitimate, so only a density near zero is stopped (a negative one already is).
pub const DEFAULT_DENSITY_BAND: (f64, f64) = (0.01, 2.0);

/// A liquid particle closer than this fraction of dx to a solid particle has entered the
/// solid (the interface keeps them about dx apart: closest approach 0.96 dx in the 100 m/s
/// impact test of issue 5).
pub const PENETRATION_DISTANCE_DX: f64 = 0.5;

/// Counters reported in summary.json.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Stats {
    /// Number of (particle, evaluation) pairs whose pressure was clipped at p_min.
    pub pressure_clippings: u64,
    /// Number of axis crossings reflected back to r >= 0.
    pub axis_reflections: u64,
    /// Number of force evaluations.
    pub force_evaluations: u64,
}

/// Everything the loop needs besides the particles.
#[derive(Clone, Debug)]
pub struct Setup {
    /// Planar or axisymmetric.
    pub geometry: Geometry,
    /// Particle spacing dx, m.
    pub dx: f64,
    /// The liquid.
    pub tait: Tait,
    /// Pressure floor of the liquid, Pa (clipped there; every clipping is counted).
    pub p_min: f64,
    /// Numerical parameters.
    pub numerics: Numerics,
    /// Body force per unit mass, m/s^2.
    pub gravity: DVec2,
    /// Periodic intervals in x and y.
    pub periodic: [Option<(f64, f64)>; 2],
    /// Wavemaker shell, if any.
    pub wavemaker: Option<Wavemaker>,
    /// Piston motion for `Kind::Piston` particles, if any.
    pub piston: Option<Piston>,
    /// The solid, if the case has solid particles.
    pub solid: Option<SolidSetup>,
    /// A free-slip symmetry plane x = X (or r = R): particles within one support of it see
    /// their mirror images, so it acts as a frictionless wall for liquid and solid alike.
    pub slip_plane_x: Option<f64>,
    /// Box outside which a particle is reported as escaped.
    pub domain: (DVec2, DVec2),
    /// Worker threads (1 = serial).
    pub threads: usize,
    /// Sane band of rho / rho0 for dynamic particles (case key `run.density_band`).
    pub density_band: (f64, f64),
    /// Spray removal (case key `run.spray_removal`): a liquid particle at a free surface
    /// (moment eigenvalue below `FREE_SURFACE_LAMBDA`) that leaves the density band is
    /// removed, up to this fraction of the initial liquid mass in all; 0 turns it off, and
    /// then (or beyond the cap, or for a particle inside the liquid) the band stops the run.
    /// Cases default to 1e-4 (`run.spray_removal`); setups built in code start at 0.
    pub spray_removal: f64,
}

impl Setup {
    /// Tait water (materials.md) with p_min = -10 MPa and the default numerics, no gravity, no
    /// boundaries, no solid, no periodicity, an unbounded domain, one thread: the start for
    /// setups built in code (cases build theirs from the case file).
    pub fn new(geometry: Geometry, dx: f64) -> Self {
        Setup {
            geometry,
            dx,
            tait: Tait::default(),
            p_min: -10e6,
            numerics: Numerics::default(),
            gravity: DVec2::ZERO,
            periodic: [None, None],
            wavemaker: None,
            piston: None,
            solid: None,
            slip_plane_x: None,
            domain: (DVec2::splat(f64::NEG_INFINITY), DVec2::splat(f64::INFINITY)),
            threads: 1,
            density_band: DEFAULT_DENSITY_BAND,
            spray_removal: 0.0,
        }
    }
}

/// The simulation state and its reusable buffers.
pub struct Simulation {
    /// Configuration.
    pub setup: Setup,
    /// Smoothing length, m.
    pub h: f64,
    /// Particles (owned + halo during an evaluation).
    pub parts: Particles,
    /// Simulated time, s.
    pub t: f64,
    /// Steps taken.
    pub step: u64,
    /// Time step to be used by the next step, s.
    pub dt: f64,
    /// Counters.
    pub stats: Stats,
    /// Liquid pressure at the last evaluation, Pa (owned + halo).
    pub p: Vec<f64>,
    /// Densities used at the last evaluation (owned + halo).
    pub rho_eval: Vec<f64>,
    v_eval: Vec<DVec2>,
    c: Vec<f64>,
    area: Vec<f64>,
    lmat: Vec<[f64; 3]>,
    grad_rho: Vec<DVec2>,
    /// Acceleration of owned particles at the last evaluation, m/s^2.
    pub acc: Vec<DVec2>,
    /// Density rate of owned particles at the last evaluation, kg/m^3/s.
    pub drho: Vec<f64>,
    xsph_dv: Vec<DVec2>,
    /// Artificial-viscosity alpha per particle (owned + halo) and 3-D velocity divergence of
    /// the owned particles at the last evaluation (1/s).
    alpha: Vec<f64>,
    divv: Vec<f64>,
    /// Smallest eigenvalue of the kernel moment of the last evaluation (owned): the free-
    /// surface indicator of the density diffusion and of the shifting.
    lambda: Vec<f64>,
    /// Shifting gradient of the last evaluation (owned): sum_b [1 + 0.2 (W/W(dx))^4] V_b
    /// grad W; empty when the shifting is off.
    shift_grad: Vec<DVec2>,
    /// Renormalised velocity gradient of the owned liquid particles at the last evaluation
    /// (dvx/dx, dvx/dy, dvy/dx, dvy/dy; 1/s) for `shift_velocity_correction`; empty when
    /// that option is off, so that it costs no memory then.
    grad_v: Vec<[f64; 4]>,
    /// Solid: predicted deviatoric stress of the evaluation (owned + halo), Pa.
    stress_eval: Vec<SymTensor>,
    /// Solid: total stress -p I + S of the evaluation (owned + halo), Pa.
    pub sigma: Vec<SymTensor>,
    /// Solid: Gray–Monaghan–Swift artificial stress (owned + halo), Pa.
    astress: Vec<SymTensor>,
    /// Solid: outward surface direction -h sum_b V_b grad W over solid neighbours (owned +
    /// halo; from the previous evaluation, like the renormalisation matrix), dimensionless:
    /// about 0.5 at a surface, ~0 in the bulk.
    snormal: Vec<DVec2>,
    snormal_next: Vec<DVec2>,
    /// Liquid pressure extrapolated to each solid particle (`Coupling::Extrapolated`), Pa.
    p_ext: Vec<f64>,
    /// Solid: deviatoric stress rate of the owned particles at the last evaluation, Pa/s.
    pub dstress: Vec<SymTensor>,
    /// The scene has solid particles: the solid's per-particle buffers (`stress_eval` to
    /// `layer_next`) exist. In a liquid-only case they stay empty (no memory; loops see them
    /// through `par_opt_chunks_mut`).
    solid_buffers: bool,
    /// Halo entries of the last evaluation (the capacity to reserve for the next one).
    halo_hint: usize,
    /// One bit per owned particle, set where it has halo images (`build_halo`).
    halo_marks: Vec<u64>,
    /// The indenter layer has been removed after its release.
    layer_removed: bool,
    /// Specimen particles: acceleration due to the indenter layer at the last driving
    /// evaluation (owned), m/s^2; ramped to zero during the release.
    layer_acc: Vec<DVec2>,
    layer_next: Vec<DVec2>,
    /// Solid particles removed by damage, in order of removal.
    pub removed: Vec<RemovedParticle>,
    /// Liquid spray particles removed on leaving the density band (`Setup::spray_removal`),
    /// in order of removal (eps_p holds rho / rho0 at removal).
    pub spray_removed: Vec<RemovedParticle>,
    /// Initial liquid mass, kg (the spray removal's cap is a fraction of it).
    liquid_mass0: f64,
    keep: Vec<bool>,
    /// Per-particle scratch of the passes (owned), the twins of `lmat` and `grad_rho`: the
    /// boundary pass's pressure and velocity of each boundary particle ([p, -, -] and v;
    /// entry k for the particle `perm[k]`), then the force pass's renormalisation matrix
    /// and density gradient of every owned particle for the next evaluation (L, grad rho;
    /// written here, as the neighbours read the current ones, and then swapped with them:
    /// no copy).
    next_lmat: Vec<[f64; 3]>,
    next_grad: Vec<DVec2>,
    /// With kernel correction, the boundary particles' renormalisation matrices in the order
    /// of their indices in `perm` (boundary pass).
    boundary_l: Vec<[f64; 3]>,
    /// One bit per cell of `grid`: the 5 x 5 cells around it hold a liquid particle (marked
    /// and spread by the grid's build in `evaluate`, `CellGrid::build_marking`; read by the
    /// boundary pass, `CellGrid::block_is_marked`). Not kept with kernel correction, where
    /// it stays empty: empty means every particle searches.
    liquid_cells: Vec<u64>,
    grid: CellGrid,
    /// Scratch of u32s: the sort's permutation (`sort_owned`), then the cells of the
    /// positions (owned and halo) for the grid's build (`CellGrid::build_marking`), then,
    /// from the boundary pass of the same evaluation on, the owned boundary particles (walls,
    /// pistons, wavemaker) in increasing index (rebuilt by every boundary pass; the sort
    /// leaves it with a capacity of the owned count and the build of the owned and halo
    /// count, so neither the cells nor the list take memory of their own).
    perm: Vec<u32>,
    scratch: PermuteScratch,
    /// The visited flags of the second half of the sort's permutations (`sort_owned`).
    scratch_b: PermuteScratch,
    pool: Option<rayon::ThreadPool>,
    dt_floor: f64,
    dt_cause: &'static str,
    /// Energy budget: the powers of the last evaluation (viscous, external, diffusion,
    /// artificial stress; W, summed in chunks of `LEDGER_CHUNK` particles, `power_chunks`),
    /// the chunk sums of the per-step increments (plastic, constraint, shifting, damage,
    /// cavitation; J) and the integrated ledger.
    power_sum: [f64; 4],
    end_chunks: Vec<StepSummary>,
    /// The force pass's chunk sums: the four powers and the contact potential (J).
    force_chunks: Vec<[f64; 5]>,
    /// Liquid-solid penalty contact potential sum_pairs mu phi(r) at the last evaluation
    /// (physics::solid::contact_potential), J: state energy of the budget.
    contact_energy: f64,
    kick_chunks: Vec<(u64, [f64; 5])>,
    energy: EnergyLedger,
    /// The cell grid indexes the current particles (false after a compaction until the next
    /// evaluation).
    grid_current: bool,
    /// Test hook: when true, positions and velocities are frozen and only densities evolve
    /// (used to test the density diffusion on a fixed field). Never set by a case.
    pub frozen: bool,
    /// Repeated surface pressure pulses on the solid (`[pulses]`, boundary::pulses), if any.
    pub pulses: Option<crate::boundary::pulses::PulseTrain>,
    /// Wall-clock seconds per stage of the step (for the benchmark's profile).
    pub clock: profile::StageClock,
}

impl Simulation {
    /// Builds a simulation from owned particles and evaluates the initial rates; fails if
    /// the initial state is not sane (see `check_state`).
    pub fn new(setup: Setup, parts: Particles) -> Result<Self, SimError> {
        let mut sim = Self::new_unchecked(setup, parts);
        sim.check_state()?;
        Ok(sim)
    }

    /// Checks the current state as every step does (finite fields, density band, domain,
    /// no liquid inside the solid), naming the first offender.
    pub fn check_state(&mut self) -> Result<(), SimError> {
        self.in_pool(|s| s.check_finite())
    }

    /// Like `new`, without the check (a run checks itself so that it can write a diagnosis).
    pub fn new_unchecked(setup: Setup, parts: Particles) -> Self {
        let h = setup.numerics.h_over_dx * setup.dx;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(setup.threads.max(1))
            .build()
            .expect("thread pool");
        let n = parts.n_owned;
        let solid_buffers = setup.solid.is_some() || parts.kind.iter().any(|k| k.is_solid());
        let mut parts = parts;
        if !solid_buffers {
            parts.drop_solid_state();
        }
        let ns = if solid_buffers { n } else { 0 };
        let nx = if setup.numerics.xsph != 0.0 { n } else { 0 };
        let mut sim = Simulation {
            h,
            solid_buffers,
            halo_hint: 0,
            halo_marks: Vec::new(),
            // the buffers the halo extends are made below, with room for it
            v_eval: Vec::new(),
            rho_eval: Vec::new(),
            acc: vec![DVec2::ZERO; n],
            drho: vec![0.0; n],
            p: Vec::new(),
            c: Vec::new(),
            area: Vec::new(),
            lmat: Vec::new(),
            grad_rho: Vec::new(),
            stress_eval: Vec::new(),
            sigma: Vec::new(),
            astress: Vec::new(),
            snormal: Vec::new(),
            snormal_next: vec![DVec2::ZERO; ns],
            p_ext: Vec::new(),
            dstress: vec![SymTensor::default(); ns],
            layer_removed: false,
            layer_acc: vec![DVec2::ZERO; ns],
            layer_next: vec![DVec2::ZERO; ns],
            removed: Vec::new(),
            spray_removed: Vec::new(),
            liquid_mass0: 0.0,
            keep: Vec::new(),
            xsph_dv: vec![DVec2::ZERO; nx],
            alpha: Vec::new(),
            divv: vec![0.0; n],
            lambda: vec![1.0; n],
            shift_grad: vec![DVec2::ZERO; if setup.numerics.shifting > 0.0 { n } else { 0 }],
            grad_v: Vec::new(),
            // made below, with the halo's room (the force pass swaps them with lmat and
            // grad_rho)
            next_lmat: Vec::new(),
            next_grad: Vec::new(),
            boundary_l: Vec::new(),
            liquid_cells: Vec::new(),
            parts,
            setup,
            t: 0.0,
            step: 0,
            dt: 0.0,
            stats: Stats::default(),
            clock: profile::StageClock::default(),
            grid: CellGrid::default(),
            perm: Vec::new(),
            scratch: PermuteScratch::default(),
            scratch_b: PermuteScratch::default(),
            pool: Some(pool),
            dt_floor: 0.0,
            dt_cause: restart::DT_ACOUSTIC,
            grid_current: false,
            power_sum: [0.0; 4],
            end_chunks: Vec::new(),
            force_chunks: Vec::new(),
            contact_energy: 0.0,
            kick_chunks: Vec::new(),
            energy: EnergyLedger::default(),
            frozen: false,
            pulses: None,
        };
        sim.allocate_halo_buffers(ns);
        // boundary particles start with the pressure of their initial density
        for i in 0..n {
            if sim.parts.kind[i].is_boundary() {
                sim.p[i] = sim.setup.tait.pressure(sim.parts.rho[i]);
            }
        }
        // twice: the second evaluation uses the renormalisation data of the first
        sim.in_pool(|s| {
            s.evaluate();
            s.evaluate()
        });
        sim.stats.force_evaluations = 1;
        sim.energy.start(sim.power_sum);
        sim.dt = sim.in_pool(|s| s.stable_dt());
        sim.dt_floor = 1e-4 * sim.dt;
        sim.liquid_mass0 = (0..sim.parts.n_owned)
            .filter(|&i| sim.parts.kind[i] == Kind::Fluid)
            .map(|i| sim.parts.mass[i])
            .sum();
        sim
    }

    /// Makes the buffers that the halo extends (owned + halo entries), with room for the
    /// halo of the initial positions plus a quarter: growing them at the first evaluation
    /// would reallocate each one and leave its old block behind, about 100 bytes per
    /// particle of resident memory the run never uses. `ns` is n with solid buffers, else 0.
    fn allocate_halo_buffers(&mut self, ns: usize) {
        let n = self.parts.n_owned;
        self.build_halo();
        let halo = self.parts.len() - n;
        self.parts.clear_halo();
        self.halo_hint = halo;
        let cap = n + halo + halo / 4 + 64;
        // the particle fields with the same room (the scene's pushes left them with up to
        // twice their length)
        self.parts.fit_capacity(cap);
        fn filled<T: Clone>(len: usize, cap: usize, value: T) -> Vec<T> {
            let mut v = Vec::with_capacity(cap);
            v.resize(len, value);
            v
        }
        fn copied<T: Copy>(src: &[T], cap: usize) -> Vec<T> {
            let mut v = Vec::with_capacity(cap);
            v.extend_from_slice(src);
            v
        }
        let capn = |len: usize| if len > 0 { cap } else { 0 };
        self.v_eval = copied(&self.parts.v[..n], cap);
        self.rho_eval = copied(&self.parts.rho[..n], cap);
        self.p = filled(n, cap, 0.0);
        self.c = filled(n, cap, self.setup.tait.c0);
        self.area = filled(n, cap, 0.0);
        self.alpha = filled(n, cap, self.setup.numerics.alpha);
        self.lmat = filled(n, cap, [1.0, 0.0, 1.0]);
        self.grad_rho = filled(n, cap, DVec2::ZERO);
        self.next_lmat = filled(n, cap, [1.0, 0.0, 1.0]);
        self.next_grad = filled(n, cap, DVec2::ZERO);
        self.stress_eval = copied(&self.parts.stress[..ns], capn(ns));
        self.sigma = filled(ns, capn(ns), SymTensor::default());
        self.astress = filled(ns, capn(ns), SymTensor::default());
        self.snormal = filled(ns, capn(ns), DVec2::ZERO);
        self.p_ext = filled(ns, capn(ns), 0.0);
    }

    /// Heap bytes held by the per-particle buffers (capacity x element size), by name: the
    /// benchmark's memory breakdown (`cavisph bench`, `buffer_bytes`).
    pub fn buffer_bytes(&self) -> Vec<(&'static str, usize)> {
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        let q = &self.parts;
        vec![
            ("x", b(&q.x)),
            ("v", b(&q.v)),
            ("rho", b(&q.rho)),
            ("mass", b(&q.mass)),
            ("kind", b(&q.kind)),
            ("id", b(&q.id)),
            ("area0", b(&q.area0)),
            ("stress", b(&q.stress)),
            ("eps_p", b(&q.eps_p)),
            ("damage", b(&q.damage)),
            ("failing", b(&q.failing)),
            ("halo_src", b(&q.halo_src)),
            ("p", b(&self.p)),
            ("rho_eval", b(&self.rho_eval)),
            ("v_eval", b(&self.v_eval)),
            ("c", b(&self.c)),
            ("area", b(&self.area)),
            ("lmat", b(&self.lmat)),
            ("grad_rho", b(&self.grad_rho)),
            ("acc", b(&self.acc)),
            ("drho", b(&self.drho)),
            ("xsph_dv", b(&self.xsph_dv)),
            ("alpha", b(&self.alpha)),
            ("divv", b(&self.divv)),
            ("lambda", b(&self.lambda)),
            ("shift_grad", b(&self.shift_grad)),
            ("grad_v", b(&self.grad_v)),
            ("stress_eval", b(&self.stress_eval)),
            ("sigma", b(&self.sigma)),
            ("astress", b(&self.astress)),
            ("snormal", b(&self.snormal)),
            ("snormal_next", b(&self.snormal_next)),
            ("p_ext", b(&self.p_ext)),
            ("dstress", b(&self.dstress)),
            ("layer_acc", b(&self.layer_acc)),
            ("layer_next", b(&self.layer_next)),
            ("keep", b(&self.keep)),
            ("next_lmat", b(&self.next_lmat)),
            ("next_grad", b(&self.next_grad)),
            ("boundary_l", b(&self.boundary_l)),
            ("perm", b(&self.perm)),
            (
                "permute_flags",
                self.scratch.heap_bytes() + self.scratch_b.heap_bytes(),
            ),
            ("grid", self.grid.heap_bytes()),
            ("liquid_cells", b(&self.liquid_cells)),
            ("halo_marks", b(&self.halo_marks)),
        ]
    }

    /// Exchanges this simulation's thread pool with `pool` (`bench --interleave` takes
    /// steps on two pools in turn). The state is the same bits for any thread count, so
    /// the steps' results do not change; only their speed.
    pub fn swap_pool(&mut self, pool: &mut rayon::ThreadPool) {
        std::mem::swap(
            self.pool
                .as_mut()
                .expect("not inside the simulation's pool"),
            pool,
        );
    }

    /// One step timed from inside the thread pool after every pool thread has run (a
    /// `rayon::broadcast`), so that the time holds no wake-up of a thread that slept
    /// (`bench --interleave`, where each pool idles while the other steps).
    pub fn timed_step(&mut self) -> Result<f64, SimError> {
        self.in_pool(|s| {
            rayon::broadcast(|_| ());
            let t0 = std::time::Instant::now();
            s.step_in_pool()?;
            Ok(t0.elapsed().as_secs_f64())
        })
    }

    /// Runs `f` with this simulation inside its thread pool, so that the parallel loops of
    /// `f` (the steps it takes, `step`) run on the pool's threads. Nested, `f` runs at once:
    /// within a call the pool is out of the simulation, and the caller is one of its
    /// threads. Each `step` called from outside hands the step to the pool and its end
    /// back, and where the threads sleep between steps (a run's observers and output sit
    /// there) each hand-over wakes one: 30-40 us per wake-up on the development machine (a
    /// KVM guest), 3 % of a two-thread dam-break step for two. A driver that takes many
    /// steps runs its loop in here.
    pub fn in_pool<R: Send>(&mut self, f: impl FnOnce(&mut Self) -> R + Send) -> R {
        let Some(pool) = self.pool.take() else {
            return f(self);
        };
        let r = pool.install(|| f(self));
        self.pool = Some(pool);
        r
    }

    /// Kernel support radius 2h, m.
    #[inline]
    pub fn support(&self) -> f64 {
        self.setup.numerics.kernel.support(self.h)
    }

    /// Advances one time step.
    pub fn step(&mut self) -> Result<(), SimError> {
        self.in_pool(|s| s.step_in_pool())
    }

    /// The step, inside this simulation's thread pool (every parallel loop is a gather over
    /// owned particles writing only its own slot: deterministic for any thread count).
    fn step_in_pool(&mut self) -> Result<(), SimError> {
        self.clock.start();
        let dt = self.dt;
        let t_mid = self.t + 0.5 * dt;
        let geom = self.setup.geometry;
        let n = self.parts.n_owned;
        let piston_v = self
            .setup
            .piston
            .map(|p| p.velocity_at(t_mid))
            .unwrap_or(DVec2::ZERO);
        let frozen = self.frozen;
        let shift_scale = self.shift_scale();
        let cap = 0.1 * self.setup.dx;
        let shift_v = self.setup.numerics.shift_velocity_correction;
        let rho_clamp = self.tension_clamp_density();
        let periodic = self.setup.periodic;
        let slip_plane = self.setup.slip_plane_x;
        // kick and drift
        let (acc, drho, xsph, lambda, shift_grad, grad, grad_v) = (
            &self.acc,
            &self.drho,
            &self.xsph_dv,
            &self.lambda,
            &self.shift_grad,
            &self.grad_rho,
            &self.grad_v,
        );
        let kind = &self.parts.kind;
        let (dstress, solid) = (&self.dstress, self.setup.solid.as_ref());
        let (mass, tait, p_min) = (&self.parts.mass, self.setup.tait, self.setup.p_min);
        let failing = &self.parts.failing;
        // energy increments (J) summed in fixed chunks of particles: the same sums for any
        // thread count, with no per-particle buffer
        // the predicted state for the evaluation at the end of the step, t + dt
        let (stress_eval, eps_p, t1) = (&mut self.stress_eval, &self.parts.eps_p, self.t + dt);
        let (v_eval, rho_eval) = (&mut self.v_eval, &mut self.rho_eval);
        // a lean run: no freeze, shift, XSPH, slip plane or periodic wrap (its liquid
        // particles take the short path of the kick)
        let lean = !frozen
            && !(shift_scale > 0.0)
            && xsph.is_empty()
            && slip_plane.is_none()
            && periodic.iter().all(Option::is_none);
        // the four-lane path of the lean liquid particles (kick_lanes), without the clamp
        let four_lanes = lean && rho_clamp.is_none();
        const C: usize = LEDGER_CHUNK;
        self.parts.x[..n]
            .par_chunks_mut(C)
            .zip(self.parts.v[..n].par_chunks_mut(C))
            .zip(self.parts.rho[..n].par_chunks_mut(C))
            .zip(par_opt_chunks_mut(&mut self.parts.stress, n, C))
            .zip(v_eval[..n].par_chunks_mut(C))
            .zip(rho_eval[..n].par_chunks_mut(C))
            .zip(par_opt_chunks_mut(stress_eval, n, C))
            .enumerate()
            .map(
                |(k, ((((((xc, vc), rhoc), mut stc), vec), rec), mut sec))| {
                    let (mut refl, mut sum) = (0u64, [0.0; 5]);
                    // the fields every run has, cut to this chunk (as in the second kick) and
                    // indexed by j; the optional ones stay whole, indexed by i = k C + j (a
                    // chunk-cut field indexed by i past the first chunk fails its bounds test)
                    let r = k * C..k * C + xc.len();
                    let (drho, kind, acc, mass) = (
                        &drho[r.clone()],
                        &kind[r.clone()],
                        &acc[r.clone()],
                        &mass[r.clone()],
                    );
                    for g in (0..xc.len()).step_by(LANES) {
                        let end = (g + LANES).min(xc.len());
                        if four_lanes
                            && all_liquid(&kind[g..end])
                            && first_kick_liquid4(
                                geom,
                                dt,
                                four(&mut xc[g..]),
                                four(&mut vc[g..]),
                                four(&mut rhoc[g..]),
                                (four_ref(&acc[g..]), four_ref(&drho[g..])),
                                four(&mut vec[g..]),
                                four(&mut rec[g..]),
                            )
                        {
                            continue;
                        }
                        if lean
                            && all_walls(&kind[g..end])
                            && first_kick_walls4(
                                geom,
                                dt,
                                four(&mut xc[g..]),
                                four(&mut vc[g..]),
                                four(&mut vec[g..]),
                            )
                        {
                            continue;
                        }
                        for j in g..end {
                            let i = k * C + j;
                            if lean && kind[j] == Kind::Fluid {
                                // the general path below for a liquid particle in a lean run,
                                // operation for operation
                                let (x, v, rho) = (&mut xc[j], &mut vc[j], &mut rhoc[j]);
                                let mut wk = [0.0; 5];
                                half_kick(v, rho, acc[j], drho[j], dt);
                                wk[4] += clamp_tension(rho, rho_clamp, p_min, mass[j]);
                                // the XSPH term's + 0 kept: a -0 velocity then gives the same bits
                                let mut xn = *x + dt * (*v + DVec2::ZERO);
                                refl += geom.reflect_at_axis(&mut xn, v) as u64;
                                *x = xn;
                                sum = add_entries(sum, wk);
                                let (ve, re) = predicted(*v, *rho, acc[j], drho[j], dt);
                                vec[j] = ve;
                                rec[j] = rho_clamp.map_or(re, |rc| re.max(rc));
                                continue;
                            }
                            if lean && kind[j] == Kind::Wall {
                                // the general path below for a fixed wall particle, operation for
                                // operation (its ledger entry, zero, left out: adding +0 to a sum
                                // that is never -0 changes nothing)
                                let (x, v) = (&mut xc[j], &mut vc[j]);
                                *v = DVec2::ZERO;
                                let mut xn = *x + dt * (*v + DVec2::ZERO);
                                refl += geom.reflect_at_axis(&mut xn, v) as u64;
                                *x = xn;
                                vec[j] = *v;
                                continue;
                            }
                            let (x, v, rho) = (&mut xc[j], &mut vc[j], &mut rhoc[j]);
                            let mut st = opt_slot(&mut stc, j);
                            let (ve, re) = (&mut vec[j], &mut rec[j]);
                            let se = opt_slot(&mut sec, j);
                            let mut wk = [0.0; 5];
                            if frozen {
                                *rho = continuity_update(*rho, drho[j], 0.5 * dt);
                                *re = continuity_update(*rho, drho[j], 0.5 * dt);
                                continue;
                            }
                            match kind[j] {
                                Kind::Fluid => {
                                    half_kick(v, rho, acc[j], drho[j], dt);
                                    wk[4] += clamp_tension(rho, rho_clamp, p_min, mass[j]);
                                }
                                Kind::Solid | Kind::Indenter | Kind::Roller => {
                                    let st = st
                                        .as_deref_mut()
                                        .expect("a solid particle has its solid state");
                                    if let (true, Some(sd)) = (failing[i] > 0, solid) {
                                        // the ramp's release, trapezoid in the stored energy: the
                                        // half at the start of the step (the other half after the
                                        // kick)
                                        wk[3] = 0.5
                                            * damage_factor_change(&sd.damage, failing[i])
                                            * sd.stored_energy(mass[j], *rho, st);
                                    }
                                    half_kick(v, rho, acc[j], drho[j], dt);
                                    *st += dstress[i] * (0.5 * dt);
                                    if let Some(sd) = solid {
                                        let before = v.length_squared();
                                        sd.constrain(kind[j], *x, v, t_mid);
                                        wk[1] = 0.5 * mass[j] * (v.length_squared() - before);
                                    }
                                }
                                Kind::Piston => *v = piston_v,
                                Kind::Wall => *v = DVec2::ZERO,
                                Kind::Wavemaker => {}
                            }
                            let mut xn = *x + dt * (*v + xsph.get(i).copied().unwrap_or_default());
                            if shift_scale > 0.0 && kind[j] == Kind::Fluid {
                                let dr = shifting_displacement(
                                    shift_grad[i],
                                    lambda[i],
                                    shift_scale,
                                    cap,
                                );
                                xn += dr;
                                let d_rho = shift_density_correction(dr, grad[i], *rho);
                                if shift_v {
                                    // kinetic energy of the velocity correction, booked with the
                                    // shift
                                    let dv = shift_velocity_change(dr, grad_v[i]);
                                    wk[2] +=
                                        mass[j] * v.dot(dv) + 0.5 * mass[j] * dv.length_squared();
                                    *v += dv;
                                }
                                // its internal energy m p/rho^2 d_rho at the midpoint density
                                // (second order in d_rho <= 1 % rho, and without the powf of the
                                // exact e(rho))
                                let mid = *rho + 0.5 * d_rho;
                                wk[2] +=
                                    mass[j] * tait.pressure(mid).max(p_min) / (mid * mid) * d_rho;
                                *rho += d_rho;
                                wk[4] += clamp_tension(rho, rho_clamp, p_min, mass[j]);
                            }
                            let reflected = geom.reflect_at_axis(&mut xn, v);
                            if let Some(xp) = slip_plane {
                                if xn.x > xp {
                                    xn.x = 2.0 * xp - xn.x;
                                    v.x = -v.x;
                                }
                            }
                            *x = wrap_periodic(xn, &periodic);
                            refl += reflected as u64;
                            sum = add_entries(sum, wk);
                            // the predictor: the second half kick with the rates of the step's
                            // start
                            if kind[j].is_dynamic() {
                                (*ve, *re) = predicted(*v, *rho, acc[j], drho[j], dt);
                                if let (Kind::Fluid, Some(rc)) = (kind[j], rho_clamp) {
                                    *re = re.max(rc);
                                }
                                if let (true, Some(sd), Some(se), Some(st)) =
                                    (kind[j].is_solid(), solid, se, st)
                                {
                                    sd.constrain(kind[j], *x, ve, t1);
                                    // predicted trial stress, projected on the yield surface (the
                                    // plastic strain is updated only at the end of the step)
                                    let trial = *st + dstress[i] * (0.5 * dt);
                                    *se = sd.return_map(trial, eps_p[i], dt).s;
                                }
                            } else if kind[j] != Kind::Wavemaker {
                                *ve = *v;
                            }
                        }
                    }
                    (refl, sum)
                },
            )
            .collect_into_vec(&mut self.kick_chunks);
        let reflections: u64 = self.kick_chunks.iter().map(|c| c.0).sum();
        let mut increments = sum_entries(self.kick_chunks.iter().map(|c| c.1));
        self.stats.axis_reflections += reflections;
        let u_face = self.wavemaker_mean_u();
        if let Some(wm) = self.setup.wavemaker.as_mut() {
            wm.face_radius += dt * u_face;
        }
        self.t += dt;
        self.clock.lap(Stage::KickDrift);
        self.evaluate();
        // second kick
        let (acc, drho, v_eval, rho_eval, kind) = (
            &self.acc,
            &self.drho,
            &self.v_eval,
            &self.rho_eval,
            &self.parts.kind,
        );
        let (dstress, solid, x) = (&self.dstress, self.setup.solid.as_ref(), &self.parts.x);
        let (mass2, c, lambda) = (&self.parts.mass, &self.c, &self.lambda);
        let tests = self.state_tests();
        self.parts.v[..n]
            .par_chunks_mut(C)
            .zip(self.parts.rho[..n].par_chunks_mut(C))
            .zip(par_opt_chunks_mut(&mut self.parts.stress, n, C))
            .zip(par_opt_chunks_mut(&mut self.parts.eps_p, n, C))
            .zip(par_opt_chunks_mut(&mut self.parts.damage, n, C))
            .zip(par_opt_chunks_mut(&mut self.parts.failing, n, C))
            .enumerate()
            .map(
                |(k, (((((vc, rhoc), mut stc), mut epc), mut dmgc), mut failc))| {
                    let mut sum = StepSummary::default();
                    // the per-particle fields cut to this chunk: indexed by j < vc.len(), their
                    // bounds tests fold into the loop's own
                    let r = k * C..k * C + vc.len();
                    let (acc, drho, v_eval, rho_eval) = (
                        &acc[r.clone()],
                        &drho[r.clone()],
                        &v_eval[r.clone()],
                        &rho_eval[r.clone()],
                    );
                    let (kind, x, mass2, c, lambda) = (
                        &kind[r.clone()],
                        &x[r.clone()],
                        &mass2[r.clone()],
                        &c[r.clone()],
                        &lambda[r.clone()],
                    );
                    // the end-of-step state of particle j, of kind `of` (checks::StepSummary's
                    // tests read it)
                    let state_of =
                        |of: Kind, j: usize, v: DVec2, rho: f64, stress: Option<&SymTensor>| {
                            ParticleState {
                                kind: of,
                                x: x[j],
                                v,
                                rho,
                                acc: acc[j],
                                drho: drho[j],
                                stress: stress.copied().unwrap_or_default(),
                            }
                        };
                    let mut maxima = LaneMaxima::default();
                    let lanes_here = four_lanes && stc.is_none();
                    for g in (0..vc.len()).step_by(LANES) {
                        let end = (g + LANES).min(vc.len());
                        if lanes_here
                            && all_liquid(&kind[g..end])
                            && second_kick_liquid4(
                                dt,
                                four(&mut vc[g..]),
                                four(&mut rhoc[g..]),
                                (four_ref(&acc[g..]), four_ref(&drho[g..])),
                                (four_ref(&x[g..]), four_ref(&c[g..]), four_ref(&lambda[g..])),
                                &tests,
                                &mut sum,
                                &mut maxima,
                            )
                        {
                            continue;
                        }
                        if lanes_here && all_walls(&kind[g..end]) {
                            second_kick_walls4(
                                four(&mut vc[g..]),
                                four(&mut rhoc[g..]),
                                (four_ref(&v_eval[g..]), four_ref(&rho_eval[g..])),
                                (four_ref(&x[g..]), four_ref(&acc[g..]), four_ref(&drho[g..])),
                                &tests,
                                &mut sum,
                            );
                            continue;
                        }
                        for j in g..end {
                            let i = k * C + j;
                            if lean && kind[j] == Kind::Fluid {
                                // the general path below for a liquid particle, operation for
                                // operation (it would need only `!frozen`; it takes the first
                                // kick's `lean` so that one test, a run made not lean, holds both
                                // short paths to the general one)
                                let (v, rho) = (&mut vc[j], &mut rhoc[j]);
                                let mut wk = [0.0; 5];
                                half_kick(v, rho, acc[j], drho[j], dt);
                                wk[4] += clamp_tension(rho, rho_clamp, p_min, mass2[j]);
                                let state = state_of(
                                    Kind::Fluid,
                                    j,
                                    *v,
                                    *rho,
                                    opt_slot(&mut stc, j).as_deref(),
                                );
                                tally(&tests, &mut sum, &state, lambda[j], c[j], wk);
                                continue;
                            }
                            if lean && kind[j] == Kind::Wall {
                                // the general path below for a fixed wall particle: its tally is
                                // the screen alone (no spray, no time-step criteria, a zero ledger
                                // entry)
                                let (v, rho) = (&mut vc[j], &mut rhoc[j]);
                                (*v, *rho) = (v_eval[j], rho_eval[j]);
                                let state = state_of(
                                    Kind::Wall,
                                    j,
                                    *v,
                                    *rho,
                                    opt_slot(&mut stc, j).as_deref(),
                                );
                                sum.offenders += u32::from(tests.may_offend(&state));
                                continue;
                            }
                            let (v, rho) = (&mut vc[j], &mut rhoc[j]);
                            let mut st = opt_slot(&mut stc, j);
                            let ep = opt_slot(&mut epc, j);
                            let dmg = opt_slot(&mut dmgc, j);
                            let failing = opt_slot(&mut failc, j);
                            let mut wk = [0.0; 5];
                            if frozen {
                                *rho = continuity_update(*rho, drho[j], 0.5 * dt);
                            } else if kind[j].is_dynamic() {
                                half_kick(v, rho, acc[j], drho[j], dt);
                                if kind[j] == Kind::Fluid {
                                    wk[4] += clamp_tension(rho, rho_clamp, p_min, mass2[j]);
                                }
                                if let (
                                    true,
                                    Some(sd),
                                    Some(st),
                                    Some(ep),
                                    Some(dmg),
                                    Some(failing),
                                ) = (
                                    kind[j].is_solid(),
                                    solid,
                                    st.as_deref_mut(),
                                    ep,
                                    dmg,
                                    failing,
                                ) {
                                    let before = v.length_squared();
                                    sd.constrain(kind[j], x[j], v, t1);
                                    wk[1] += 0.5 * mass2[j] * (v.length_squared() - before);
                                    // Heun (trapezoid) deviatoric update, then the J2 radial return
                                    let rr = sd.return_map(*st + dstress[i] * (0.5 * dt), *ep, dt);
                                    *st = rr.s;
                                    *ep += rr.d_eps_p;
                                    // plastic work S:d(eps^p) = sigma_eq d(eps_p) per unit volume;
                                    // of a failing particle only the share its stored energy still
                                    // counts (mean energy factor over the step)
                                    let d_phi = damage_factor_change(&sd.damage, *failing);
                                    let phi = sd.damage.energy_factor(*failing) + 0.5 * d_phi;
                                    wk[0] = -phi * mass2[j] / *rho * st.von_mises() * rr.d_eps_p;
                                    if *failing > 0 {
                                        wk[3] += 0.5 * d_phi * sd.stored_energy(mass2[j], *rho, st);
                                        *failing = failing.saturating_add(1);
                                    } else if sd.damage.model != DamageModel::None
                                        && kind[j] == Kind::Solid
                                    {
                                        let sigma =
                                            *st + SymTensor::isotropic(-sd.material.pressure(*rho));
                                        *dmg += sd.damage.model.increment(
                                            &sd.material,
                                            rr.d_eps_p,
                                            &sigma,
                                            rr.d_eps_p / dt,
                                        );
                                        if *dmg >= 1.0 {
                                            *failing = 1;
                                        }
                                    }
                                }
                            } else {
                                *v = v_eval[j];
                                *rho = rho_eval[j];
                            }
                            // the end-of-step tests on the new state (checks::StepSummary)
                            let state = state_of(kind[j], j, *v, *rho, st.as_deref());
                            tally(&tests, &mut sum, &state, lambda[j], c[j], wk);
                        }
                    }
                    maxima.fold_into(&mut sum);
                    sum
                },
            )
            .collect_into_vec(&mut self.end_chunks);
        let summary = StepSummary::merged(&self.end_chunks);
        increments = add_entries(increments, summary.work);
        self.energy.close_step(dt, self.power_sum, increments);
        // the summary stands for the scans while no removal or re-evaluation has changed the
        // particles since the kick
        let evaluations = self.stats.force_evaluations;
        let unchanged = |s: &Self| s.stats.force_evaluations == evaluations && s.parts.n_owned == n;
        self.remove_released_layer();
        self.remove_failed();
        if !(unchanged(self) && summary.spray == 0) {
            self.remove_spray();
        }
        self.advance_pulses();
        self.evolve_alpha(dt);
        self.step += 1;
        if unchanged(self) && summary.offenders == 0 {
            self.check_penetration()?;
        } else {
            self.check_finite()?;
        }
        self.dt = if unchanged(self) {
            self.dt_from_criteria(summary.signal, summary.acc_max)
        } else {
            self.stable_dt()
        };
        if self.dt < self.dt_floor {
            let i = self.dt_limiting_particle();
            return Err(SimError::DtCollapse {
                step: self.step,
                time: self.t,
                dt: self.dt,
                floor: self.dt_floor,
                cause: self.dt_cause.to_string(),
                id: self.parts.id[i],
                kind: self.parts.kind[i],
                x: self.parts.x[i].x,
                y: self.parts.x[i].y,
            });
        }
        self.clock.lap(Stage::KickCheck);
        Ok(())
    }

    /// Removes the indenter layer once its release is complete (issue 3: the surface is then
    /// traction-free), and re-evaluates the rates at the current state.
    fn remove_released_layer(&mut self) {
        if self.layer_removed {
            return;
        }
        let Some(sd) = self.setup.solid.as_ref() else {
            return;
        };
        if sd.phase(self.t) != IndentPhase::Released {
            return;
        }
        self.layer_removed = true;
        let mut keep = std::mem::take(&mut self.keep);
        keep.clear();
        keep.extend(
            self.parts.kind[..self.parts.n_owned]
                .iter()
                .map(|&k| k != Kind::Indenter),
        );
        let any = !keep.iter().all(|&k| k);
        if any {
            for i in (0..keep.len()).filter(|&i| !keep[i]) {
                let e = self.particle_energy(i).total();
                self.energy.remove(e);
            }
            self.compact_owned(&keep);
        }
        self.keep = keep;
        if !any {
            return;
        }
        self.reevaluate_at_the_current_state();
    }

    /// Removes failed solid particles whose stress ramp is complete (issue 4): their mass,
    /// position and time go to `removed`; the owned buffers are compacted in order, so the
    /// rates of every other particle stay exactly those of the last evaluation (the failed
    /// particle's stress was already zero there).
    fn remove_failed(&mut self) {
        let Some(sd) = self.setup.solid.as_ref() else {
            return;
        };
        if sd.damage.model == DamageModel::None {
            return;
        }
        let ramp = sd.damage.ramp_steps;
        let n = self.parts.n_owned;
        if !self.parts.failing[..n].iter().any(|&f| f > ramp) {
            return;
        }
        let mut keep = std::mem::take(&mut self.keep);
        keep.clear();
        keep.extend(self.parts.failing[..n].iter().map(|&f| f <= ramp));
        let out = self.book_removal(&keep, |p, i| p.eps_p[i]);
        self.removed.extend(out);
        self.drop_particles(&keep);
        self.keep = keep;
    }

    /// Removes the liquid spray particles that have left the density band
    /// (`Setup::spray_removal`; DualSPHysics's RhopOut limits do the same for every
    /// particle, Dominguez et al. 2022, Comput. Part. Mech. 9, sec. 5). A particle qualifies
    /// only at a free surface (its moment eigenvalue of the last evaluation below
    /// `FREE_SURFACE_LAMBDA`): a droplet or a void-surface particle with a few neighbours,
    /// whose density the continuity equation no longer resolves (a ring of spray converging
    /// on the axis is compressed as 1/r with nothing to spread into). Its energy goes to the
    /// ledger's `removed` term, and the rates of the others are evaluated again without it.
    /// Particles inside the liquid, non-finite states, and removals beyond the
    /// cap are left to `check_finite`, which stops the run with its diagnosis.
    fn remove_spray(&mut self) {
        if self.setup.spray_removal <= 0.0 {
            return;
        }
        let n = self.parts.n_owned;
        let tests = self.state_tests();
        if !(0..n)
            .into_par_iter()
            .any(|i| self.is_spray_out_of_band(&tests, i))
        {
            return;
        }
        let mut keep = std::mem::take(&mut self.keep);
        keep.clear();
        keep.extend((0..n).map(|i| !self.is_spray_out_of_band(&tests, i)));
        let mass: f64 = (0..n)
            .filter(|&i| !keep[i])
            .map(|i| self.parts.mass[i])
            .sum();
        if self.spray_removed_mass() + mass > self.spray_cap() {
            self.keep = keep;
            return; // the band stops the run (check_finite names the cap)
        }
        let rho0 = self.setup.tait.rho0;
        let out = self.book_removal(&keep, |p, i| p.rho[i] / rho0);
        self.spray_removed.extend(out);
        self.drop_particles(&keep);
        self.keep = keep;
        // the others' rates without the removed ones (as after the indenter's release): else
        // their pair forces would act for one more half step, on energy no term books
        self.reevaluate_at_the_current_state();
    }

    /// Whether owned particle i is liquid spray out of the density band: a liquid particle
    /// at a free surface (moment eigenvalue of the last evaluation below
    /// `FREE_SURFACE_LAMBDA`) with a finite state and rho / rho0 outside the band.
    fn is_spray_out_of_band(&self, tests: &StateTests, i: usize) -> bool {
        tests.is_spray(&self.particle_state(i), self.lambda[i], FREE_SURFACE_LAMBDA)
    }

    /// What the end-of-step tests read of owned particle i (checks::ParticleState).
    fn particle_state(&self, i: usize) -> ParticleState {
        let p = &self.parts;
        ParticleState {
            kind: p.kind[i],
            x: p.x[i],
            v: p.v[i],
            rho: p.rho[i],
            acc: self.acc[i],
            drho: self.drho[i],
            stress: p.stress_at(i),
        }
    }

    /// The bounds of a sane state (checks::StateTests) of this setup.
    fn state_tests(&self) -> StateTests {
        StateTests {
            lo: self.setup.domain.0,
            hi: self.setup.domain.1,
            band: self.setup.density_band,
            rho0_liquid: self.setup.tait.rho0,
            rho0_solid: self.setup.solid.as_ref().map(|sd| sd.material.density),
            spray: self.setup.spray_removal > 0.0,
        }
    }

    /// Mass of the spray removed so far, kg.
    fn spray_removed_mass(&self) -> f64 {
        self.spray_removed.iter().map(|r| r.mass).sum()
    }

    /// The spray removal's cap: `Setup::spray_removal` of the initial liquid mass, kg.
    fn spray_cap(&self) -> f64 {
        self.setup.spray_removal * self.liquid_mass0
    }

    /// Evaluates the rates again at the current (integer-level) state, after particles were
    /// taken out between steps, and restarts the ledger's power integration from them.
    fn reevaluate_at_the_current_state(&mut self) {
        let n = self.parts.n_owned;
        self.v_eval[..n].copy_from_slice(&self.parts.v[..n]);
        self.rho_eval[..n].copy_from_slice(&self.parts.rho[..n]);
        if self.solid_buffers {
            self.stress_eval[..n].copy_from_slice(&self.parts.stress[..n]);
        }
        self.evaluate();
        self.energy.start(self.power_sum);
    }

    /// Books the energy of the owned particles with keep[i] = false in the ledger's `removed`
    /// term and returns their records; `last` gives the record's last field (eps_p of a
    /// solid, rho / rho0 of spray).
    fn book_removal(
        &mut self,
        keep: &[bool],
        last: impl Fn(&Particles, usize) -> f64,
    ) -> Vec<RemovedParticle> {
        let mut out = Vec::new();
        for i in (0..keep.len()).filter(|&i| !keep[i]) {
            let e = self.particle_energy(i).total();
            self.energy.remove(e);
            out.push(RemovedParticle {
                id: self.parts.id[i],
                x: self.parts.x[i],
                time: self.t,
                mass: self.parts.mass[i],
                eps_p: last(&self.parts, i),
            });
        }
        out
    }

    /// Drops the owned particles with keep[i] = false between steps, and rebuilds the halo
    /// and the neighbour grid at the positions of the last evaluation, so that the
    /// observers sampling between steps (probes, wall sensor) see consistent indices; the
    /// next evaluation rebuilds them anyway, so the results do not change.
    fn drop_particles(&mut self, keep: &[bool]) {
        self.compact_owned(keep);
        self.build_halo();
        self.grid.build(&self.parts.x);
        self.grid_current = true;
        self.refresh_halo();
    }

    /// Drops the owned particles with keep[i] = false from the particles and from every
    /// per-particle buffer, keeping the order of the rest.
    fn compact_owned(&mut self, keep: &[bool]) {
        self.grid_current = false;
        compact(&mut self.acc, keep);
        compact(&mut self.drho, keep);
        compact(&mut self.xsph_dv, keep);
        compact(&mut self.alpha, keep);
        compact(&mut self.divv, keep);
        compact(&mut self.grad_rho, keep);
        compact(&mut self.lmat, keep);
        compact(&mut self.lambda, keep);
        compact(&mut self.shift_grad, keep);
        compact(&mut self.grad_v, keep);
        compact(&mut self.dstress, keep);
        compact(&mut self.layer_acc, keep);
        compact(&mut self.snormal, keep);
        compact(&mut self.p, keep);
        compact(&mut self.c, keep);
        compact(&mut self.area, keep);
        compact(&mut self.v_eval, keep);
        compact(&mut self.rho_eval, keep);
        compact(&mut self.stress_eval, keep);
        compact(&mut self.sigma, keep);
        compact(&mut self.astress, keep);
        self.parts.retain_owned(keep);
    }

    /// Shock switch: advances each liquid particle's alpha over dt (Morris & Monaghan 1997),
    /// decay implicit (exact for the linear decay), source from the last evaluation.
    fn evolve_alpha(&mut self, dt: f64) {
        let num = self.setup.numerics;
        if num.alpha_max <= num.alpha {
            return;
        }
        let n = self.parts.n_owned;
        let (h, divv, c, kind) = (self.h, &self.divv, &self.c, &self.parts.kind);
        let s0 = num.alpha_mach;
        self.alpha[..n]
            .par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, al)| {
                if kind[i] != Kind::Fluid {
                    return;
                }
                let tau = h / (0.1 * c[i]);
                let decay = 1.0 + dt / tau;
                let compression = (-divv[i]).max(0.0);
                let a = if s0 > 0.0 {
                    // the weak-shock switch: at once to its target, decaying from there
                    let target =
                        weak_shock_alpha(h * compression / c[i], s0, num.alpha, num.alpha_max);
                    target.max(num.alpha + (*al - num.alpha) / decay)
                } else {
                    let src = compression * (num.alpha_max - *al);
                    num.alpha + (*al - num.alpha + dt * src) / decay
                };
                *al = a.clamp(num.alpha, num.alpha_max);
            });
    }

    /// Shifting prefactor shifting CFL Ma (2h)^2 from the current state (0 when off).
    fn shift_scale(&self) -> f64 {
        let num = &self.setup.numerics;
        if num.shifting <= 0.0 {
            return 0.0;
        }
        let n = self.parts.n_owned;
        let vmax = (0..n)
            .filter(|&i| self.parts.kind[i] == Kind::Fluid)
            .map(|i| self.parts.v[i].length())
            .fold(0.0, f64::max);
        num.shifting * num.cfl * (vmax / self.setup.tait.c0) * (2.0 * self.h).powi(2)
    }

    /// Density rho(p_min) of the tension clamp (`Numerics::tension_clamp`), if it is on and
    /// the floor lies above the Tait limit -B.
    fn tension_clamp_density(&self) -> Option<f64> {
        let (tait, p_min) = (self.setup.tait, self.setup.p_min);
        (self.setup.numerics.tension_clamp && p_min > -tait.b()).then(|| tait.density(p_min))
    }

    /// Mean radial velocity of the wavemaker shell particles, m/s.
    fn wavemaker_mean_u(&self) -> f64 {
        let Some(wm) = self.setup.wavemaker.as_ref() else {
            return 0.0;
        };
        let (mut s, mut k) = (0.0, 0usize);
        for i in 0..self.parts.n_owned {
            if self.parts.kind[i] == Kind::Wavemaker {
                s += self.parts.v[i].dot(wm.normal(self.parts.x[i]));
                k += 1;
            }
        }
        if k == 0 {
            0.0
        } else {
            s / k as f64
        }
    }

    /// Stable time step from the current state (acoustic CFL and force criterion).
    fn stable_dt(&mut self) -> f64 {
        let n = self.parts.n_owned;
        let (kind, c, v, acc) = (
            &self.parts.kind[..n],
            &self.c[..n],
            &self.parts.v[..n],
            &self.acc[..n],
        );
        let (sig, amax) = (0..n)
            .into_par_iter()
            .with_min_len(1024)
            .filter(|&i| kind[i].is_dynamic())
            .map(|i| (c[i] + v[i].length(), acc[i].length()))
            .reduce(|| (0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        self.dt_from_criteria(sig, amax)
    }

    /// The time step from the maxima over dynamic particles of the signal speed c + |v|
    /// (m/s) and the acceleration (m/s^2): the acoustic CFL and force criteria (Monaghan
    /// 1992), whichever is smaller; sets `dt_cause`.
    fn dt_from_criteria(&mut self, sig: f64, amax: f64) -> f64 {
        let sig = sig.max(self.setup.tait.c0);
        let dt_cfl = self.setup.numerics.cfl * self.h / sig;
        let dt_f = if amax > 0.0 {
            0.25 * (self.h / amax).sqrt()
        } else {
            f64::INFINITY
        };
        if dt_f < dt_cfl {
            self.dt_cause = restart::DT_FORCE;
            dt_f
        } else {
            self.dt_cause = restart::DT_ACOUSTIC;
            dt_cfl
        }
    }

    fn diverged(&self, i: usize, quantity: &str, value: f64) -> SimError {
        SimError::Diverged {
            step: self.step,
            time: self.t,
            id: self.parts.id[i],
            kind: self.parts.kind[i],
            x: self.parts.x[i].x,
            y: self.parts.x[i].y,
            quantity: quantity.to_string(),
            value,
        }
    }

    /// Stops the run on NaN/Inf or an escaped particle, naming the first offender. Checked
    /// quantity by quantity (positions first), so the particle where a NaN entered is named
    /// rather than a neighbour it has already spread to.
    fn check_finite(&self) -> Result<(), SimError> {
        let n = self.parts.n_owned;
        let p = &self.parts;
        let tests = self.state_tests();
        let band = tests.band;
        let (lo, hi) = (tests.lo, tests.hi);
        let bad_x = |i: usize| !p.x[i].is_finite();
        let bad_v = |i: usize| !p.v[i].is_finite();
        let bad_rho = |i: usize| !density_ok(p.rho[i]);
        let bad_band = |i: usize| tests.out_of_band(p.kind[i], p.rho[i]);
        let bad_acc = |i: usize| !rates_finite(self.acc[i], self.drho[i]);
        let bad_stress = |i: usize| !stress_finite(&p.stress_at(i));
        let outside = |i: usize| tests.outside(p.x[i]);
        // one pass over every test (the common case: nothing is wrong); only a failing state
        // is searched quantity by quantity below. The step applies the same tests in its
        // second kick (StepSummary) and calls this only when that cannot stand for it.
        let offenders: usize = (0..n)
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| tests.offends(&self.particle_state(i)) as usize)
            .sum();
        if offenders == 0 {
            return self.check_penetration();
        }
        let first = |bad: &(dyn Fn(usize) -> bool + Sync)| {
            (0..n)
                .into_par_iter()
                .with_min_len(1024)
                .find_first(|&i| bad(i))
        };
        if let Some(i) = first(&bad_x) {
            let x = p.x[i];
            return Err(self.diverged(i, "position", if x.x.is_finite() { x.y } else { x.x }));
        }
        if let Some(i) = first(&bad_v) {
            let v = p.v[i];
            return Err(self.diverged(i, "velocity", if v.x.is_finite() { v.y } else { v.x }));
        }
        if let Some(i) = first(&bad_rho) {
            return Err(self.diverged(i, "density", p.rho[i]));
        }
        if let Some(i) = first(&bad_band) {
            // why the spray removal did not take it
            let liquid = p.kind[i] == Kind::Fluid;
            let why = match (
                self.setup.spray_removal > 0.0 && liquid,
                self.is_spray_out_of_band(&tests, i),
            ) {
                (false, _) => String::new(),
                (true, true) => format!(
                    "; spray removal declined: its cap run.spray_removal = {} of the liquid \
                     mass is reached",
                    self.setup.spray_removal
                ),
                (true, false) => "; not spray: the particle is inside the liquid".into(),
            };
            return Err(self.diverged(
                i,
                &format!(
                    "density ratio rho/rho0 outside the sane band [{}, {}] (run.density_band{why})",
                    band.0, band.1
                ),
                p.rho[i] / tests.rho_ref(p.kind[i]),
            ));
        }
        if let Some(i) = first(&bad_acc) {
            return Err(self.diverged(i, "acceleration", self.acc[i].length()));
        }
        if let Some(i) = first(&bad_stress) {
            return Err(self.diverged(i, "deviatoric stress", p.stress_at(i).von_mises()));
        }
        if let Some(i) = first(&outside) {
            let x = p.x[i];
            return Err(self.diverged(
                i,
                "distance outside the domain (m)",
                (x - x.clamp(lo, hi)).length(),
            ));
        }
        self.check_penetration()
    }

    /// Stops the run when a liquid particle has entered the solid: closer than
    /// `PENETRATION_DISTANCE_DX` dx to a solid particle (uses the grid of the last
    /// evaluation, whose positions are the current ones).
    fn check_penetration(&self) -> Result<(), SimError> {
        if self.setup.solid.is_none() || !self.grid_current {
            return Ok(());
        }
        let (p, grid) = (&self.parts, &self.grid);
        let d2 = (PENETRATION_DISTANCE_DX * self.setup.dx).powi(2);
        let closest = |i: usize| {
            let mut best = (f64::INFINITY, usize::MAX);
            grid.for_each_candidate(p.x[i], |b| {
                if b < p.len() && p.kind[b].is_solid() {
                    let r2 = (p.x[i] - p.x[b]).length_squared();
                    if r2 < best.0 {
                        best = (r2, b);
                    }
                }
            });
            best
        };
        // the solid particles' bounding box (halo images included, as the candidates are),
        // widened by the distance: a liquid particle outside it is farther than that from
        // every solid particle, so only those inside are searched (near-wall bubble bench:
        // the run 1,693.2 -> 1,609.5 M instructions over 5 steps, of which the check took 94.7)
        let (lo, hi) = (0..p.len())
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&b| p.kind[b].is_solid())
            .map(|b| (p.x[b], p.x[b]))
            .reduce(
                || (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        let reach = DVec2::splat(d2.sqrt());
        let (lo, hi) = (lo - reach, hi + reach);
        let near_solid = |x: DVec2| x.cmpge(lo).all() && x.cmple(hi).all();
        let n = p.n_owned;
        let found = (0..n)
            .into_par_iter()
            .with_min_len(1024)
            .find_first(|&i| p.kind[i] == Kind::Fluid && near_solid(p.x[i]) && closest(i).0 < d2);
        match found {
            Some(i) => {
                let (r2, b) = closest(i);
                Err(self.diverged(
                    i,
                    &format!(
                        "distance (m) to solid particle id {} (a liquid particle inside the solid)",
                        p.id[b]
                    ),
                    r2.sqrt(),
                ))
            }
            None => Ok(()),
        }
    }

    /// The particle that limits dt: the largest signal speed c + |v| (acoustic CFL) or the
    /// largest acceleration (force criterion), whichever `dt_cause` names.
    fn dt_limiting_particle(&self) -> usize {
        let force = self.dt_cause == restart::DT_FORCE;
        let score = |i: usize| {
            if force {
                self.acc[i].length()
            } else {
                self.c[i] + self.parts.v[i].length()
            }
        };
        (0..self.parts.n_owned)
            .filter(|&i| self.parts.kind[i].is_dynamic())
            .max_by(|&a, &b| score(a).total_cmp(&score(b)))
            .unwrap_or(0)
    }

    /// Sets the grid over the owned particles and sorts them by cell (with every owned-sized
    /// buffer) when more than `RESORT_FRACTION` of them are out of cell order, or always
    /// with `always`. The decision is a function of the positions and their memory order
    /// only, which a checkpoint saves, so a resumed run sorts when the uninterrupted one does.
    fn sort_owned_if_needed(&mut self, always: bool) {
        let n = self.parts.n_owned;
        let s = self.support();
        let (lo, hi) = bounds(&self.parts.x[..n]);
        self.grid
            .set_bounds(lo - DVec2::splat(s), hi + DVec2::splat(s), s);
        let breaks = self.grid.cell_order_breaks(&self.parts.x[..n]);
        if always || breaks as f64 > RESORT_FRACTION * n as f64 {
            self.sort_owned();
        }
    }

    /// Sorts owned particles by cell (grid bounds already set) and every owned-sized buffer
    /// with them.
    fn sort_owned(&mut self) {
        let n = self.parts.n_owned;
        let mut perm = std::mem::take(&mut self.perm);
        self.grid.sort_permutation(&self.parts.x[..n], &mut perm);
        let p = &perm[..];
        // the buffers in two groups of about equal bytes, one per side of a join, each with
        // its own visited flags (each permutation is sequential, cycle by cycle)
        let (sa, sb) = (&mut self.scratch, &mut self.scratch_b);
        rayon::join(
            || {
                self.parts.permute_owned(p, sa);
                permute(&mut self.v_eval, p, sa);
                permute(&mut self.acc, p, sa);
                permute(&mut self.xsph_dv, p, sa);
                permute(&mut self.alpha, p, sa);
                permute(&mut self.divv, p, sa);
            },
            || {
                permute(&mut self.grad_rho, p, sb);
                permute(&mut self.lmat, p, sb);
                permute(&mut self.lambda, p, sb);
                permute(&mut self.shift_grad, p, sb);
                if !self.grad_v.is_empty() {
                    permute(&mut self.grad_v, p, sb);
                }
                permute(&mut self.rho_eval, p, sb);
                permute(&mut self.drho, p, sb);
                permute(&mut self.p, p, sb);
                permute(&mut self.stress_eval, p, sb);
                permute(&mut self.dstress, p, sb);
                permute(&mut self.layer_acc, p, sb);
                permute(&mut self.snormal, p, sb);
            },
        );
        self.perm = perm;
    }

    /// Appends axis mirror ghosts and periodic images within one support of the boundaries.
    fn build_halo(&mut self) {
        let n = self.parts.n_owned;
        let s = self.support();
        let geom = self.setup.geometry;
        // nothing to mirror or wrap (a planar case without periodic or slip boundaries)
        if !geom.is_axisymmetric()
            && self.setup.periodic == [None, None]
            && self.setup.slip_plane_x.is_none()
        {
            return;
        }
        self.parts.reserve_halo(self.halo_hint);
        // the particles with images marked in parallel, one bit each, then their images
        // appended in particle order: the same halo as one sequential pass over all of
        // them, whose tests (a bubble case's 32 k particles for its ~1.5 k images) were 4 %
        // of a two-thread step, run on one thread
        let (periodic, slip) = (self.setup.periodic, self.setup.slip_plane_x);
        let maps = |x: DVec2, f: &mut dyn FnMut(HaloMap)| {
            halo_maps(geom, periodic, slip, s, x, f);
        };
        let x = &self.parts.x[..n];
        self.halo_marks.resize(n.div_ceil(64), 0);
        self.halo_marks
            .par_iter_mut()
            .enumerate()
            .with_min_len(16)
            .for_each(|(w, bits)| {
                *bits = 0;
                for (b, &xi) in x[64 * w..(64 * w + 64).min(n)].iter().enumerate() {
                    let mut any = false;
                    maps(xi, &mut |_| any = true);
                    *bits |= u64::from(any) << b;
                }
            });
        for w in 0..self.halo_marks.len() {
            let mut bits = self.halo_marks[w];
            while bits != 0 {
                let i = 64 * w + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let xi = self.parts.x[i];
                maps(xi, &mut |map| self.parts.push_halo(i, map));
            }
        }
    }

    /// Copies evaluation fields from owned sources to the halo.
    fn refresh_halo(&mut self) {
        let n = self.parts.n_owned;
        let total = self.parts.len();
        self.halo_hint = total - n;
        let slack = (total - n) / 4 + 64;
        for buf in [
            &mut self.rho_eval,
            &mut self.p,
            &mut self.c,
            &mut self.area,
            &mut self.alpha,
        ] {
            reserve_total(buf, total, slack);
            buf.resize(total, 0.0);
        }
        reserve_total(&mut self.v_eval, total, slack);
        self.v_eval.resize(total, DVec2::ZERO);
        let solid = self.solid_buffers;
        if solid {
            reserve_total(&mut self.p_ext, total, slack);
            self.p_ext.resize(total, 0.0);
            reserve_total(&mut self.snormal, total, slack);
            self.snormal.resize(total, DVec2::ZERO);
            for buf in [&mut self.stress_eval, &mut self.sigma, &mut self.astress] {
                reserve_total(buf, total, slack);
                buf.resize(total, SymTensor::default());
            }
        }
        reserve_total(&mut self.lmat, total, slack);
        self.lmat.resize(total, [1.0, 0.0, 1.0]);
        reserve_total(&mut self.grad_rho, total, slack);
        self.grad_rho.resize(total, DVec2::ZERO);
        for k in n..total {
            let (src, map) = self.parts.halo_src[k - n];
            let src = src as usize;
            self.rho_eval[k] = self.rho_eval[src];
            self.p[k] = self.p[src];
            self.c[k] = self.c[src];
            self.area[k] = self.area[src];
            self.alpha[k] = self.alpha[src];
            self.v_eval[k] = map.vector(self.v_eval[src]);
            self.lmat[k] = map.sym_tensor(self.lmat[src]);
            self.grad_rho[k] = map.vector(self.grad_rho[src]);
            if !solid {
                continue;
            }
            self.p_ext[k] = self.p_ext[src];
            let mirror = |t: SymTensor| if map.mirror { t.mirrored() } else { t };
            self.stress_eval[k] = mirror(self.stress_eval[src]);
            self.sigma[k] = mirror(self.sigma[src]);
            self.astress[k] = mirror(self.astress[src]);
            self.snormal[k] = map.vector(self.snormal[src]);
        }
    }

    /// One force evaluation at the current positions and predicted (v_eval, rho_eval).
    fn evaluate(&mut self) {
        self.parts.clear_halo();
        let n = self.parts.n_owned;
        self.v_eval.truncate(n);
        self.rho_eval.truncate(n);
        self.p.truncate(n);
        self.alpha.truncate(n);
        self.p_ext.truncate(n);
        self.stress_eval.truncate(n);
        self.snormal.truncate(n);
        // the first evaluation always sorts the particles as the scene made them
        self.sort_owned_if_needed(self.stats.force_evaluations == 0);
        self.clock.lap(Stage::Sort);
        self.build_halo();
        self.clock.lap(Stage::Halo);
        // the grid's counting sort is sequential, and the equation of state reads no grid:
        // it runs beside the sort (the Grid stage's time then holds both)
        self.size_state_buffers();
        let (rho, s_eval) = (&self.rho_eval, &self.stress_eval);
        let eos = EquationOfState::new(&self.setup, &self.parts, rho, s_eval, self.h, self.t);
        let out = EosFields {
            p: &mut self.p,
            c: &mut self.c,
            area: &mut self.area,
            sigma: &mut self.sigma,
            astress: &mut self.astress,
        };
        let (grid, x, kind) = (&mut self.grid, &self.parts.x, &self.parts.kind);
        // the cells that hold liquid, marked by the build (the boundary pass's walls whose
        // 5 x 5 cells hold none skip their search); with L every wall searches
        let (mark, liquid_cells) = (
            !self.setup.numerics.kernel_correction,
            &mut self.liquid_cells,
        );
        // the sort's idle permutation holds the positions' cells for the build (scratch
        // until the boundary pass makes it its list)
        let cells = &mut self.perm;
        let build = || {
            if mark {
                grid.build_marking(x, |i| kind[i] == Kind::Fluid, liquid_cells, cells);
            } else {
                grid.build(x);
            }
        };
        let ((), clipped) = rayon::join(build, || eos.apply(out));
        self.stats.pressure_clippings += clipped;
        self.clock.lap(Stage::Grid);
        self.refresh_halo();
        self.clock.lap(Stage::Halo);
        self.boundary_pass();
        self.clock.lap(Stage::BoundaryPass);
        self.refresh_halo();
        self.clock.lap(Stage::Halo);
        self.force_pass();
        self.clock.lap(Stage::ForcePass);
        self.grid_current = true;
        self.stats.force_evaluations += 1;
    }

    /// Sizes the buffers the equation of state writes to the owned particles.
    fn size_state_buffers(&mut self) {
        let n = self.parts.n_owned;
        self.c.resize(n, 0.0);
        self.area.resize(n, 0.0);
        if self.solid_buffers {
            self.sigma.resize(n, SymTensor::default());
            self.astress.resize(n, SymTensor::default());
        }
    }

    /// Pass 1 (boundary particles only): pressures of walls and pistons (Adami et al. 2012)
    /// and the wavemaker shell state; with `kernel_correction` also the boundary particles'
    /// renormalisation matrices.
    fn boundary_pass(&mut self) {
        let n = self.parts.n_owned;
        let h = self.h;
        let kernel = self.setup.numerics.kernel;
        let s2 = self.support().powi(2);
        let support = self.support();
        let tait = self.setup.tait;
        let t = self.t;
        let g = self.setup.gravity;
        let piston_a = self
            .setup
            .piston
            .map(|p| p.acceleration_at(t))
            .unwrap_or(DVec2::ZERO);
        let wm = self.setup.wavemaker;
        let with_l = self.setup.numerics.kernel_correction;
        let ke = crate::kernel::KernelEval::new(kernel, h);
        let (x, kind, rho, p, v, area, c) = (
            &self.parts.x,
            &self.parts.kind,
            &self.rho_eval,
            &self.p,
            &self.v_eval,
            &self.area,
            &self.c,
        );
        // the owned boundary particles in order (a scan of the kinds): the pass runs over
        // them alone, not over every particle with a branch on its kind (a dam break's
        // liquid is 71 % of its particles; `list_boundary_particles`)
        let ids = &mut self.perm;
        // sequential: the pool's other threads kept awake for the loop after it
        let nb =
            crate::particles::with_threads_spinning(|| list_boundary_particles(&kind[..n], ids));
        if with_l {
            self.boundary_l.resize(nb, [1.0, 0.0, 1.0]);
        }
        let (grid, liquid_cells, ids) = (&self.grid, &self.liquid_cells, &self.perm);
        // the wavemaker's incoming invariant at t, the same for all its particles (a cosine
        // and a powf, once rather than per particle)
        let j_minus = wm
            .as_ref()
            .map_or(0.0, |wm| wm.incoming_invariant(t, &tait));
        let fields = BoundaryFields {
            x,
            kind,
            p,
            rho,
            area,
        };
        // their pressures and velocities (and matrices) in order of `ids`, in
        // next_lmat[..nb][0] and next_grad[..nb] (scratch until the force pass), in chunks
        // of 64 (no sum runs over them), each its own task: the costly ones (the walls
        // beside the liquid, the wavemaker's shell) are a few hundred among thousands,
        // together in the order (bubble bench, two threads: 0.0246 -> 0.0225 s per 50 steps
        // against chunks of 256; the dam-break's the same)
        const B: usize = 64;
        self.next_lmat[..nb]
            .par_chunks_mut(B)
            .zip(self.next_grad[..nb].par_chunks_mut(B))
            .zip(ids.par_chunks(B))
            .zip(par_opt_chunks_mut(&mut self.boundary_l, nb, B))
            .with_max_len(chunks_per_task())
            .for_each(|(((bp, bv), ids), mut lm)| {
                for (j, ((bp, bv), &a)) in bp.iter_mut().zip(bv).zip(ids).enumerate() {
                    let a = a as usize;
                    let xa = x[a];
                    match kind[a] {
                        Kind::Fluid | Kind::Solid | Kind::Indenter | Kind::Roller => {
                            unreachable!("a boundary particle")
                        }
                        Kind::Wall | Kind::Piston => {
                            // the cells that hold liquid (marked by the grid's build,
                            // `evaluate`): a wall whose 5 x 5 cells hold none has no liquid
                            // neighbour, and its sums stay empty without a search (most of a
                            // thick tank wall); with L every wall searches (its moments take
                            // every neighbour)
                            let search = with_l || grid.block_is_marked(liquid_cells, xa);
                            let (sums, m) = if search {
                                boundary_sums(grid, &ke, fields, (a, xa), s2, with_l)
                            } else {
                                (WallSums::default(), [0.0; 3])
                            };
                            if let Some(lm) = opt_slot(&mut lm, j) {
                                *lm = renormalisation_matrix(m);
                            }
                            let aw = if kind[a] == Kind::Piston {
                                piston_a
                            } else {
                                DVec2::ZERO
                            };
                            (*bp, *bv) = ([sums.pressure(g - aw), 0.0, 0.0], v[a]);
                        }
                        Kind::Wavemaker => {
                            let wm = wm.as_ref().expect("wavemaker particles need a [wavemaker]");
                            let nrm = wm.normal(xa);
                            let xs = wm.sample_point(xa, support);
                            let (jp, sw) =
                                shell_sums(grid, &ke, fields, (v, c, &tait), (xs, nrm), s2);
                            let jp = if sw > 0.0 { jp / sw } else { 0.0 };
                            let (u, pw) = wm.shell_state(jp, j_minus, &tait);
                            (*bp, *bv) = ([pw, 0.0, 0.0], nrm * u);
                        }
                    }
                }
            });
        self.extrapolate_solid_pressure();
        // written to the boundary particles, in chunks of particles: chunk [lo, hi) takes
        // the entries of `ids` in it (found by bisection)
        const C: usize = LEDGER_CHUNK;
        let p_min = self.setup.p_min;
        let (kind, ids, l) = (&self.parts.kind, &self.perm, &self.boundary_l);
        let (bp, bv) = (&self.next_lmat, &self.next_grad);
        let lmat: &mut [[f64; 3]] = if with_l { &mut self.lmat } else { &mut [] };
        self.p[..n]
            .par_chunks_mut(C)
            .zip(self.rho_eval[..n].par_chunks_mut(C))
            .zip(self.c[..n].par_chunks_mut(C))
            .zip(self.v_eval[..n].par_chunks_mut(C))
            .zip(par_opt_chunks_mut(lmat, n, C))
            .enumerate()
            .for_each(|(k, ((((p, rho), c), v), mut lm))| {
                let (lo, hi) = (k * C, k * C + p.len());
                let first = ids.partition_point(|&a| (a as usize) < lo);
                let last = ids.partition_point(|&a| (a as usize) < hi);
                for q in first..last {
                    let a = ids[q] as usize;
                    let j = a - lo;
                    let (pb, vb) = (bp[q][0], bv[q]);
                    let pb = pb.max(p_min);
                    p[j] = pb;
                    rho[j] = tait.density(pb);
                    c[j] = tait.sound_speed(rho[j]);
                    v[j] = vb;
                    if let (Some(lm), true) = (opt_slot(&mut lm, j), kind[a] != Kind::Wavemaker) {
                        *lm = l[q];
                    }
                }
            });
    }

    /// With `Coupling::Extrapolated`: the liquid pressure at each solid particle, extrapolated
    /// from its liquid neighbours as to a moving wall (Adami, Hu & Adams 2012, JCP 231, eq. 27),
    /// with the particle's acceleration of the previous evaluation; 0 without liquid
    /// neighbours (it then enters no pair).
    fn extrapolate_solid_pressure(&mut self) {
        let n = self.parts.n_owned;
        if !self.solid_buffers {
            return;
        }
        self.p_ext.resize(n, 0.0);
        let extrapolated = self
            .setup
            .solid
            .as_ref()
            .is_some_and(|sd| sd.numerics.coupling == Coupling::Extrapolated);
        // a solid without liquid (the indentation) needs no neighbour loop here
        if !extrapolated || !self.parts.kind[..n].contains(&Kind::Fluid) {
            return;
        }
        let s2 = self.support().powi(2);
        let ke = crate::kernel::KernelEval::new(self.setup.numerics.kernel, self.h);
        let g = self.setup.gravity;
        let (x, acc, grid) = (&self.parts.x, &self.acc, &self.grid);
        let (kind, rho, p, area) = (&self.parts.kind, &self.rho_eval, &self.p, &self.area);
        let fields = BoundaryFields {
            x,
            kind,
            p,
            rho,
            area,
        };
        // the cells whose 5 x 5 block holds liquid (`liquid_cells`; none where the build
        // does not mark them): a solid particle outside them has no liquid neighbour, and
        // its sums stay empty without a search, as the walls' do (most of a thick plate;
        // near-wall bubble bench: 1,609.5 -> 1,484.7 M instructions over 5 steps)
        let liquid_cells = &self.liquid_cells;
        self.p_ext[..n]
            .par_iter_mut()
            .enumerate()
            .with_min_len(256)
            .for_each(|(a, pe)| {
                if !kind[a].is_solid() {
                    return;
                }
                // (the particle, a solid one, is no liquid neighbour of itself: its index
                // passed as the one to skip changes no sum)
                let sums = if liquid_cells.is_empty() || grid.block_is_marked(liquid_cells, x[a]) {
                    boundary_sums(grid, &ke, fields, (a, x[a]), s2, false).0
                } else {
                    WallSums::default()
                };
                *pe = sums.pressure(g - acc.get(a).copied().unwrap_or(DVec2::ZERO));
            });
    }

    /// Pass 2: accelerations and density rates of the dynamic particles. The same pair loop
    /// also gathers, for the NEXT evaluation, each liquid particle's renormalisation matrix
    /// L = M^-1, its renormalised density gradient, the shifting concentration gradient and
    /// the free-surface indicator (smallest eigenvalue of M). Using them one step late (their
    /// positions differ by < 0.1 dx) halves the neighbour loops per step; the first
    /// evaluation is done twice so that no step uses the identity start values.
    // never inlined into the step: its code was found to depend on the size of its callers
    // (a change to the kicks alone made it 12 % slower when it was inlined into them)
    #[inline(never)]
    fn force_pass(&mut self) {
        let n = self.parts.n_owned;
        let h = self.h;
        let num = self.setup.numerics;
        let kernel = num.kernel;
        let s2 = self.support().powi(2);
        let geom = self.setup.geometry;
        let c0 = self.setup.tait.c0;
        let g = self.setup.gravity;
        let diff_coef = num.delta * h * c0;
        let symmetric = num.momentum_form != MomentumForm::Difference;
        let ring = num.momentum_form == MomentumForm::RingWeighted;
        let corrected = num.kernel_correction;
        let corr_div = num.corrected_divergence;
        // the energy-consistent axisymmetric pair (MomentumForm::AreaAdjoint)
        let adjoint = num.momentum_form == MomentumForm::AreaAdjoint && geom.is_axisymmetric();
        let m0 = if adjoint {
            kernel.lattice_moment(h, self.setup.dx)
        } else {
            1.0
        };
        let adjoint_floor = crate::geometry::ADJOINT_FLOOR_H * h;
        // grad W of the liquid's pairs normalised by the lattice moment (plain divergence)
        let g_scale = liquid_gradient_scale(num, self.setup.dx, h);
        // the flux-form hoop of the continuity equation (Geometry::hoop_compression)
        let flux_hoop = geom.is_axisymmetric()
            && matches!(num.hoop, HoopForm::Flux | HoopForm::FluxToAxis)
            && num.momentum_form == MomentumForm::Symmetric;
        let r_floor = crate::geometry::AXIS_FLOOR_H * h;
        let axis_band = num.hoop == HoopForm::Flux;
        let eps_xsph = num.xsph;
        let shifting = num.shifting > 0.0;
        let inv_w_dx = 1.0 / kernel.w(self.setup.dx, h);
        let ke = crate::kernel::KernelEval::new(kernel, h);
        let beta = num.beta;
        let alpha = &self.alpha;
        let (x, kind, rho, p, v, area, c, grad, lmat) = (
            &self.parts.x,
            &self.parts.kind,
            &self.rho_eval,
            &self.p,
            &self.v_eval,
            &self.area,
            &self.c,
            &self.grad_rho,
            &self.lmat,
        );
        let grid = &self.grid;
        let sigma = &self.sigma;
        let snormal = &self.snormal;
        let p_ext = &self.p_ext;
        let coupling = self
            .setup
            .solid
            .as_ref()
            .map_or(Coupling::Extrapolated, |sd| sd.numerics.coupling);
        // liquid-solid penalty contact (physics::solid::contact_potential): range, phi0
        let contact = self
            .setup
            .solid
            .as_ref()
            .map_or(Contact::default(), |sd| Contact {
                range: sd.numerics.contact_range * self.setup.dx,
                core: sd.numerics.contact_core * self.setup.dx,
                phi0: sd.numerics.contact_strength * c0 * c0,
            });
        let solid_pairs = self.setup.solid.as_ref().map(|sd| SolidPairs {
            liquid_grad_scale: g_scale,
            mass: &self.parts.mass,
            contact,
            x,
            v,
            kind,
            rho,
            area,
            sigma: &self.sigma,
            astress: &self.astress,
            p,
            c,
            snormal,
            p_ext,
            stress: &self.stress_eval,
            lmat,
            grid,
            ke,
            s2,
            h,
            geom,
            r_floor,
            inv_w_dx,
            num: sd.numerics,
            shear_modulus: sd.material.shear_modulus(),
            c_l: sd.material.longitudinal_speed(),
            release: match sd.phase(self.t) {
                IndentPhase::Driving => None,
                IndentPhase::Releasing(f) => Some((f, &self.layer_acc[..])),
                IndentPhase::Released => Some((0.0, &self.layer_acc[..])),
            },
            damping: sd.indenter.map_or(0.0, |l| l.damping_at(self.t))
                + self.pulses.as_ref().map_or(0.0, |p| p.damping()),
            pulse: self.pulses.as_ref().and_then(|p| p.load_at(self.t)),
            axisymmetric: geom.is_axisymmetric(),
            axis_band: sd.numerics.axis_band * h,
            absorbing: sd.absorbing,
            rho0: sd.material.density,
            c_s: sd.material.shear_speed(),
            support: s2.sqrt(),
        });
        if self.solid_buffers {
            self.dstress.resize(n, SymTensor::default());
            self.layer_next.resize(n, DVec2::ZERO);
            self.snormal_next.resize(n, DVec2::ZERO);
        }
        let mass = &self.parts.mass;
        let liquid_pairs = LiquidPairs {
            b: PairFields {
                x,
                v,
                kind,
                rho,
                p,
                area,
                c,
                alpha,
                grad,
                lmat,
            },
            mass,
            sigma,
            snormal,
            p_ext,
            geom,
            h,
            eta2: 0.01 * h * h,
            beta,
            g_scale,
            symmetric,
            ring,
            corrected,
            corr_div,
            adjoint,
            flux_hoop,
            shifting,
            inv_w_dx,
            eps_xsph,
            coupling,
            contact,
            ke,
        };
        let form = liquid_pairs.form();
        // no solid particle in the run (its buffers exist whenever one does)
        let solid_free = !self.solid_buffers;
        // the rates of particle a, with its power terms added to pow_sum
        #[allow(clippy::type_complexity)]
        let particle = |pow_sum: [f64; 5],
                        a: usize,
                        (lanes, room): (&mut LaneSums, &mut NeighbourBuffer),
                        (acc_a, drho_a, xsph_a, next_a, divv_a): (
            &mut DVec2,
            &mut f64,
            Option<&mut DVec2>,
            (&mut [f64; 3], &mut DVec2),
            &mut f64,
        ),
                        (ds_a, layer_a, nrm_a, lambda_a, shift_a): (
            Option<&mut SymTensor>,
            Option<&mut DVec2>,
            Option<&mut DVec2>,
            &mut f64,
            Option<&mut DVec2>,
        )|
         -> [f64; 5] {
            if let (true, Some(sp)) = (kind[a].is_solid(), solid_pairs.as_ref()) {
                let out = sp.rates(a, room);
                let [p0, p1, p2, p3] = out.power.map(|w| w * mass[a]);
                let pow_a = [p0, p1, p2, p3, 0.0];
                // the solid's buffers exist whenever a solid particle does
                let (nrm_a, layer_a, ds_a) = (nrm_a.unwrap(), layer_a.unwrap(), ds_a.unwrap());
                *nrm_a = out.normal;
                *layer_a = out.layer_acc;
                *acc_a = out.acc;
                *drho_a = out.drho;
                if let Some(xs) = xsph_a {
                    *xs = DVec2::ZERO;
                }
                *divv_a = out.div;
                *ds_a = out.dstress;
                (*next_a.0, *next_a.1) = (out.lmat, DVec2::ZERO);
                *lambda_a = out.lambda;
                if let Some(sg) = shift_a {
                    *sg = DVec2::ZERO;
                }
                return add_entries(pow_sum, pow_a);
            }
            if !kind[a].is_dynamic() {
                *acc_a = DVec2::ZERO;
                *drho_a = 0.0;
                if let Some(xs) = xsph_a {
                    *xs = DVec2::ZERO;
                }
                *divv_a = 0.0;
                // a boundary particle keeps its L and density gradient (the buffers are
                // swapped after the pass)
                (*next_a.0, *next_a.1) = (lmat[a], grad[a]);
                return pow_sum;
            }
            let (xa, va, ra, pa) = (x[a], v[a], rho[a], p[a]);
            let la = LiquidA {
                index: a,
                x: xa,
                v: va,
                rho: ra,
                p: pa,
                c: c[a],
                alpha: alpha[a],
                grad: grad[a],
                lmat: lmat[a],
                // the three inverses only where a term reads them (three divisions per
                // particle otherwise spent for nothing in the planar and flux forms)
                inv_r_abs: if geom.is_axisymmetric() {
                    1.0 / xa.x.abs()
                } else {
                    1.0
                },
                inv_w: if ring {
                    1.0 / geom.radius_weight(xa)
                } else {
                    1.0
                },
                inv_r_floored: if adjoint {
                    1.0 / xa.x.max(adjoint_floor)
                } else {
                    1.0
                },
            };
            liquid_pairs.clear_lanes(lanes);
            let mut sums = LiquidSums::default();
            grid.for_each_neighbour_batch(xa, a, s2, room, |batch, len| {
                liquid_pairs.add_batch(form, &la, batch, len, lanes, &mut sums)
            });
            let LiquidSums {
                force,
                f_visc,
                f_ext,
                div,
                div_ext,
                hflux,
                dvr,
                hflux_ext,
                dvr_ext,
                diff,
                smooth,
                m,
                gr,
                gc,
                acc_contact,
                u_contact,
            } = if solid_free {
                // no solid pair was added: bitwise the same total (LiquidSums::with_lanes)
                LiquidSums::of_lanes(lanes)
            } else {
                sums.with_lanes(lanes)
            };
            let mut acc = -force / ra + g + acc_contact;
            if ring {
                acc += geom.hoop_pressure_acceleration(xa, pa, ra);
            } else if adjoint {
                acc += geom.self_hoop_acceleration(xa, pa, ra, DVec2::new(m[0], m[1]), m0, r_floor);
            }
            *acc_a = acc;
            if let Some(xs) = xsph_a {
                *xs = smooth * eps_xsph;
            }
            // the one-sided sum at a free surface (lambda < 0.75) is inconsistent: there it
            // acts like half a Laplacian on the steep near-wall field, so it is off
            let diff_on = if *lambda_a >= FREE_SURFACE_LAMBDA {
                1.0
            } else {
                0.0
            };
            // 3-D velocity divergence: div_2D v + hoop = -(div - hoop)
            let (hoop, hoop_ext) = if flux_hoop {
                (
                    geom.hoop_compression(xa.x, hflux, dvr, h, r_floor, axis_band),
                    geom.hoop_compression(xa.x, hflux_ext, dvr_ext, h, r_floor, axis_band),
                )
            } else {
                (m0 * geom.hoop_divergence(xa, va, r_floor), 0.0)
            };
            let div3 = -(div - hoop);
            let div_ext = div_ext - hoop_ext;
            *divv_a = div3;
            *drho_a = -ra * div3 + diff_coef * diff_on * diff;
            // powers (W) of viscosity; of the boundary particles (their pair forces
            // on v_a and their share of the continuity equation on the internal
            // energy m p/rho^2 drho) and gravity; of the density diffusion
            let ma = mass[a];
            let pow_a = [
                -ma / ra * va.dot(f_visc),
                ma * (va.dot(g - f_ext / ra) + pa / ra * div_ext),
                ma * pa / (ra * ra) * diff_coef * diff_on * diff,
                0.0,
                u_contact,
            ];
            // with the corrected pressure term, no correction at a free surface: a
            // truncated support makes L ill-conditioned there, and L p_a grad W then
            // over-drives the surface (bubble cases with L everywhere: t_02 -5.9 /
            // -4.7 % at coarse / medium against -0.5 / -0.5 % without it at the
            // surface). The same L_a serves the force and the divergence, so the
            // pair stays the force's adjoint. The density gradient of the diffusion
            // keeps the full L everywhere (its neighbours read it).
            let l = renormalisation_matrix(m);
            let lambda = smallest_eigenvalue(m);
            let l_pair = if corrected && lambda < FREE_SURFACE_LAMBDA {
                [1.0, 0.0, 1.0]
            } else {
                l
            };
            (*next_a.0, *next_a.1) = (l_pair, sym_apply(l, gr));
            // only particle a reads its own shifting data: updated in place
            *lambda_a = lambda;
            if let Some(sg) = shift_a {
                *sg = gc;
            }
            add_entries(pow_sum, pow_a)
        };
        const C: usize = LEDGER_CHUNK;
        self.acc[..n]
            .par_chunks_mut(C)
            .zip(self.drho[..n].par_chunks_mut(C))
            .zip(par_opt_chunks_mut(&mut self.xsph_dv, n, C))
            .zip(self.next_lmat[..n].par_chunks_mut(C))
            .zip(self.next_grad[..n].par_chunks_mut(C))
            .zip(self.divv[..n].par_chunks_mut(C))
            .zip(par_opt_chunks_mut(&mut self.dstress, n, C))
            .zip(par_opt_chunks_mut(&mut self.layer_next, n, C))
            .zip(par_opt_chunks_mut(&mut self.snormal_next, n, C))
            .zip(self.lambda[..n].par_chunks_mut(C))
            .zip(par_opt_chunks_mut(&mut self.shift_grad, n, C))
            .enumerate()
            .with_max_len(chunks_per_task())
            .map(|(k, chunks)| {
                let (
                    (
                        (
                            (
                                ((((((acc, drho), mut xsph), next_l), next_g), divv), mut ds),
                                mut layer,
                            ),
                            mut nrm,
                        ),
                        lambda,
                    ),
                    mut shift,
                ) = chunks;
                let mut pow_sum = [0.0; 5];
                // one set of lane sums for the chunk, cleared per particle, and one room for
                // the neighbour batches
                let (mut lanes, mut room) = (LaneSums::default(), NeighbourBuffer::default());
                for j in 0..acc.len() {
                    pow_sum = particle(
                        pow_sum,
                        k * C + j,
                        (&mut lanes, &mut room),
                        (
                            &mut acc[j],
                            &mut drho[j],
                            opt_slot(&mut xsph, j),
                            (&mut next_l[j], &mut next_g[j]),
                            &mut divv[j],
                        ),
                        (
                            opt_slot(&mut ds, j),
                            opt_slot(&mut layer, j),
                            opt_slot(&mut nrm, j),
                            &mut lambda[j],
                            opt_slot(&mut shift, j),
                        ),
                    );
                }
                pow_sum
            })
            .collect_into_vec(&mut self.force_chunks);
        let [p0, p1, p2, p3, u] = sum_entries(self.force_chunks.iter().copied());
        self.power_sum = [p0, p1, p2, p3];
        self.contact_energy = u;
        let driving = self
            .setup
            .solid
            .as_ref()
            .is_some_and(|sd| sd.phase(self.t) == IndentPhase::Driving);
        if self.solid_buffers {
            self.snormal.truncate(n);
            self.snormal.copy_from_slice(&self.snormal_next[..n]);
        }
        if driving {
            self.layer_acc.clear();
            self.layer_acc.extend_from_slice(&self.layer_next[..n]);
        }
        // the next evaluation's L and density gradients become the current ones (their
        // halo entries are refreshed from the owned ones before they are read,
        // `refresh_halo`; the old ones are the scratch of the next pass)
        std::mem::swap(&mut self.lmat, &mut self.next_lmat);
        std::mem::swap(&mut self.grad_rho, &mut self.next_grad);
        if shifting && num.shift_velocity_correction {
            self.velocity_gradients();
        }
    }

    /// Renormalised velocity gradient of owned particle `i` at the last evaluation
    /// (dvx/dx, dvx/dy, dvy/dx, dvy/dy; 1/s), computed for `shift_velocity_correction`
    /// (zero otherwise).
    pub fn shift_velocity_gradient(&self, i: usize) -> [f64; 4] {
        self.grad_v.get(i).copied().unwrap_or_default()
    }

    /// The renormalised velocity gradient of every owned liquid particle, L_a sum_b V_b
    /// (v_b - v_a) (x) grad_a W_ab over its liquid neighbours (the velocities and the
    /// renormalisation matrix of this evaluation), into `grad_v`: a gather loop of its own,
    /// run only with `shift_velocity_correction` and shifting on.
    fn velocity_gradients(&mut self) {
        let n = self.parts.n_owned;
        let (x, v, kind, area, lmat) = (
            &self.parts.x,
            &self.v_eval,
            &self.parts.kind,
            &self.area,
            &self.lmat,
        );
        let (grid, s2) = (&self.grid, self.support().powi(2));
        let ke = crate::kernel::KernelEval::new(self.setup.numerics.kernel, self.h);
        self.grad_v.resize(n, [0.0; 4]);
        self.grad_v[..n]
            .par_iter_mut()
            .enumerate()
            .with_min_len(512)
            .for_each(|(a, gv)| {
                if kind[a] != Kind::Fluid {
                    *gv = [0.0; 4];
                    return;
                }
                let (xa, va) = (x[a], v[a]);
                let (mut gx, mut gy) = (DVec2::ZERO, DVec2::ZERO);
                grid.for_each_neighbour(xa, s2, |b, xab, r2| {
                    if b == a || kind[b] != Kind::Fluid {
                        return;
                    }
                    let gw = xab * (ke.w_and_f(r2.sqrt()).1 * area[b]);
                    let dv = v[b] - va;
                    gx += gw * dv.x;
                    gy += gw * dv.y;
                });
                let (lx, ly) = (sym_apply(lmat[a], gx), sym_apply(lmat[a], gy));
                *gv = [lx.x, lx.y, ly.x, ly.y];
            });
    }

    /// Initial liquid mass, kg.
    pub fn liquid_mass0(&self) -> f64 {
        self.liquid_mass0
    }

    /// Total mass of the particles removed by damage (compensated sum, so that removed +
    /// remaining mass equals the initial mass to round-off), kg.
    pub fn removed_mass(&self) -> f64 {
        let mut k = KahanSum::default();
        for r in &self.removed {
            k.add(r.mass);
        }
        k.value()
    }

    /// Shepard-interpolated liquid pressure at a point, Pa (None if no liquid within reach).
    pub fn sample_pressure(&self, xs: DVec2) -> Option<f64> {
        let ke = crate::kernel::KernelEval::new(self.setup.numerics.kernel, self.h);
        let s2 = self.support().powi(2);
        let (mut sp, mut sw) = (0.0, 0.0);
        self.grid.for_each_candidate(xs, |b| {
            if self.parts.kind[b] != Kind::Fluid {
                return;
            }
            let r2 = (xs - self.parts.x[b]).length_squared();
            if r2 < s2 {
                let w = ke.w_and_f(r2.sqrt()).0 * self.area[b];
                sp += w * self.p[b];
                sw += w;
            }
        });
        (sw > 0.0).then(|| sp / sw)
    }

    /// Shepard-interpolated total stress of the solid (`Kind::Solid`) at a point, Pa (None if
    /// no solid particle within reach).
    pub fn sample_solid_stress(&self, xs: DVec2) -> Option<SymTensor> {
        let ke = crate::kernel::KernelEval::new(self.setup.numerics.kernel, self.h);
        let s2 = self.support().powi(2);
        let (mut st, mut sw) = (SymTensor::default(), 0.0);
        self.grid.for_each_candidate(xs, |b| {
            if self.parts.kind[b] != Kind::Solid {
                return;
            }
            let r2 = (xs - self.parts.x[b]).length_squared();
            if r2 < s2 {
                let w = ke.w_and_f(r2.sqrt()).0 * self.area[b];
                st += self.sigma[b] * w;
                sw += w;
            }
        });
        (sw > 0.0).then(|| st * (1.0 / sw))
    }
}

/// Change of a particle's stored-energy factor (SolidSetup::stored_energy,
/// DamageSpec::energy_factor) over the step that increments its counter `failing` (0 for an
/// intact particle, whose counter, if it fails in this step, starts at the factor 1).
fn damage_factor_change(damage: &DamageSpec, failing: u16) -> f64 {
    if failing == 0 {
        return 0.0;
    }
    damage.energy_factor(failing.saturating_add(1)) - damage.energy_factor(failing)
}

/// What the equation of state reads (pass 0): the owned particles, their predicted
/// densities and stresses, and the run's constants.
struct EquationOfState<'a> {
    parts: &'a Particles,
    rho: &'a [f64],
    s_eval: &'a [SymTensor],
    solid: Option<&'a SolidSetup>,
    tait: Tait,
    p_min: f64,
    geom: Geometry,
    r_floor: f64,
    layer_factor: f64,
}

/// What the equation of state writes (sized by `Simulation::size_state_buffers`).
struct EosFields<'a> {
    p: &'a mut [f64],
    c: &'a mut [f64],
    area: &'a mut [f64],
    sigma: &'a mut [SymTensor],
    astress: &'a mut [SymTensor],
}

impl<'a> EquationOfState<'a> {
    /// The pass's inputs at time t: the predicted densities `rho` and stresses `s_eval`,
    /// the liquid's and the solid's constants, the indenter layer's release factor.
    fn new(
        setup: &'a Setup,
        parts: &'a Particles,
        rho: &'a [f64],
        s_eval: &'a [SymTensor],
        h: f64,
        t: f64,
    ) -> Self {
        let solid = setup.solid.as_ref();
        EquationOfState {
            parts,
            rho,
            s_eval,
            solid,
            tait: setup.tait,
            p_min: setup.p_min,
            geom: setup.geometry,
            r_floor: crate::geometry::AXIS_FLOOR_H * h,
            layer_factor: solid.map_or(1.0, |sd| match sd.phase(t) {
                IndentPhase::Releasing(f) => f,
                IndentPhase::Driving => 1.0,
                IndentPhase::Released => 0.0,
            }),
        }
    }

    /// Pass 0: pressure, sound speed and area of each owned particle (Tait, or the solid's
    /// equation of state with its total and artificial stress); returns the number of
    /// liquid pressures clipped at p_min. In chunks of particles, groups of four liquid
    /// particles in lanes (`liquid4`; water, gamma = 7): 0.23 of the 0.6 ms of a dam-break
    /// step went to this pass particle by particle.
    fn apply(&self, out: EosFields<'_>) -> u64 {
        let n = self.parts.n_owned;
        let lanes = self.tait.gamma == 7.0;
        const C: usize = LEDGER_CHUNK;
        out.p[..n]
            .par_chunks_mut(C)
            .zip(out.c[..n].par_chunks_mut(C))
            .zip(out.area[..n].par_chunks_mut(C))
            .zip(par_opt_chunks_mut(out.sigma, n, C))
            .zip(par_opt_chunks_mut(out.astress, n, C))
            .enumerate()
            .map(|(k, ((((p, c), area), mut sig), mut ast))| {
                let r = k * C..k * C + p.len();
                let (rho, kind) = (&self.rho[r.clone()], &self.parts.kind[r.clone()]);
                let (x, mass) = (&self.parts.x[r.clone()], &self.parts.mass[r]);
                let mut clipped = 0;
                for g in (0..p.len()).step_by(LANES) {
                    let end = (g + LANES).min(p.len());
                    if lanes && all_liquid(&kind[g..end]) {
                        let (pg, cg, ag) =
                            (four(&mut p[g..]), four(&mut c[g..]), four(&mut area[g..]));
                        clipped += self.liquid4(
                            (four_ref(&rho[g..]), four_ref(&x[g..]), four_ref(&mass[g..])),
                            (pg, cg, ag),
                        );
                        continue;
                    }
                    for j in g..end {
                        let out = (&mut p[j], &mut c[j], &mut area[j]);
                        let solid_out = (opt_slot(&mut sig, j), opt_slot(&mut ast, j));
                        clipped += self.particle(k * C + j, out, solid_out);
                    }
                }
                clipped
            })
            .sum()
    }

    /// The state of owned particle i: its pressure, sound speed and area (and a solid's
    /// total and artificial stress); 1 where a liquid pressure is clipped at p_min.
    #[inline(always)]
    fn particle(
        &self,
        i: usize,
        (p, c, area): (&mut f64, &mut f64, &mut f64),
        (sig, ast): (Option<&mut SymTensor>, Option<&mut SymTensor>),
    ) -> u64 {
        let parts = self.parts;
        let (tait, p_min, geom, r_floor) = (self.tait, self.p_min, self.geom, self.r_floor);
        let r = self.rho[i];
        let kind = parts.kind[i];
        if let (true, Some(sd), Some(sig), Some(ast)) = (kind.is_solid(), self.solid, sig, ast) {
            let m = &sd.material;
            *c = m.longitudinal_speed();
            *area = geom.particle_area(parts.x[i], r, parts.mass[i], r_floor);
            *p = m.pressure(r);
            let s = self.s_eval[i];
            let mut total = s + SymTensor::isotropic(-*p);
            if kind == Kind::Indenter {
                total = total * self.layer_factor;
            }
            let failing = parts.failing[i];
            if failing > 0 {
                total = total * sd.damage.stress_factor(failing);
            }
            *sig = total;
            *ast = artificial_stress(&total, sd.numerics.artificial_stress);
            return 0;
        }
        *c = tait.sound_speed(r);
        if kind.is_dynamic() {
            *area = geom.particle_area(parts.x[i], r, parts.mass[i], r_floor);
            let raw = tait.pressure(r);
            *p = raw.max(p_min);
            (raw < p_min) as u64
        } else {
            *area = parts.area0[i];
            0
        }
    }

    /// `particle` of four liquid particles (densities, positions, masses), lane by lane with
    /// the same operations (`four_lane_states_are_the_scalar_ones`); returns the number of
    /// pressures clipped.
    #[inline(always)]
    fn liquid4(
        &self,
        (rho, x, mass): (&[f64; LANES], &[DVec2; LANES], &[f64; LANES]),
        (p, c, area): (&mut [f64; LANES], &mut [f64; LANES], &mut [f64; LANES]),
    ) -> u64 {
        let rho = F4::new(*rho);
        let (raw, sound) = self.tait.pressure_and_sound_speed4(rho);
        let radius = F4::new(x.map(|q| q.x));
        let a = self
            .geom
            .particle_area4(radius, rho, F4::new(*mass), self.r_floor);
        // f64::max(raw, p_min): `max_with` with p_min first (a NaN pressure gives p_min)
        *p = F4::splat(self.p_min).max_with(raw).to_array();
        (*c, *area) = (sound.to_array(), a.to_array());
        raw.less_mask(F4::splat(self.p_min)).count() as u64
    }
}

/// Density after a (half) step tau of the continuity equation, integrated in ln rho:
/// rho exp(tau drho/rho). Exact for the -rho div v part over the step, second-order
/// equivalent to rho + tau drho, and never negative: a particle close to the axis with a
/// large hoop strain rate v_r/r cannot be driven through zero density in one step. The
/// exponential of the step's small exponent by physics::continuity::exp_of_small (within
/// an ulp of exp; 5.9 % of a dam-break step went to glibc's exp, three calls per liquid
/// particle).
#[inline]
fn continuity_update(rho: f64, drho: f64, tau: f64) -> f64 {
    rho * exp_of_small(tau * drho / rho)
}

/// `continuity_update` of four particles, lane by lane (bitwise the scalar update), where
/// all four exponents take `exp_of_small`'s polynomial; None elsewhere.
#[inline(always)]
fn continuity_update4(rho: F4, drho: F4, tau: f64) -> Option<F4> {
    exp_of_small4(tau * drho / rho).map(|e| rho * e)
}

/// Wraps a position into the periodic intervals.
#[inline]
fn wrap_periodic(mut x: DVec2, periodic: &[Option<(f64, f64)>; 2]) -> DVec2 {
    for (d, per) in periodic.iter().enumerate() {
        if let Some((lo, hi)) = *per {
            let l = hi - lo;
            if x[d] < lo {
                x[d] += l;
            } else if x[d] >= hi {
                x[d] -= l;
            }
        }
    }
    x
}

/// A particle whose moment matrix has its smallest eigenvalue below this is at a free
/// surface (1 in the bulk, about 0.5 on a flat free surface; Marrone et al. 2010 use a
/// similar threshold on the renormalisation matrix).
pub const FREE_SURFACE_LAMBDA: f64 = 0.75;

/// Largest relative density change of the shifting correction in one step (a guard).
pub const SHIFT_DENSITY_CAP: f64 = 0.01;

/// First-order Taylor correction of the density of a particle shifted by dr (Xu et al.
/// 2009; Lind et al. 2012): drho = dr . grad(rho), limited to SHIFT_DENSITY_CAP rho. The
/// limit guards against the renormalised gradient of a particle at the edge of a void or a
/// splash (where it is one-sided and can be of order rho/dx): unguarded, it drove a liquid
/// particle to negative density after the medium bubble-near-wall collapse (issue 6); in
/// the bulk |dr . grad rho| is orders of magnitude below the limit, which never acts there.
pub fn shift_density_correction(dr: DVec2, grad_rho: DVec2, rho: f64) -> f64 {
    let cap = SHIFT_DENSITY_CAP * rho;
    dr.dot(grad_rho).clamp(-cap, cap)
}

/// Applies the tension clamp (`Numerics::tension_clamp`, clamp density `rho_c`, None when it
/// is off) to a liquid particle's density and returns the energy (J) the budget books for
/// it: minus the energy the tension puts into the opened void (physics::eos::tension_clamp).
#[inline]
fn clamp_tension(rho: &mut f64, rho_c: Option<f64>, p_min: f64, mass: f64) -> f64 {
    let Some(rc) = rho_c else {
        return 0.0;
    };
    let (r, e) = tension_clamp(*rho, rc, p_min);
    *rho = r;
    -mass * e
}

/// Velocity change (dr . grad) v of a particle shifted by dr, with grad v = (dvx/dx,
/// dvx/dy, dvy/dx, dvy/dy): the first-order Taylor transport of the ALE-consistent shift
/// (Sun et al. 2019, CMAME 348, eq. 20).
#[inline]
pub fn shift_velocity_change(dr: DVec2, grad_v: [f64; 4]) -> DVec2 {
    DVec2::new(
        grad_v[0] * dr.x + grad_v[1] * dr.y,
        grad_v[2] * dr.x + grad_v[3] * dr.y,
    )
}

/// Shift of one particle from its concentration gradient g = sum_b [..] V_b grad W (1/m) and
/// the smallest eigenvalue lambda of its moment matrix (1 in the bulk, about 0.5 at a free
/// surface): dr = -scale g, capped at `cap`; near a free surface (lambda < 0.75) the part
/// pointing out of the liquid (along -g) is removed, so no particle is pushed into a void.
#[inline]
pub fn shifting_displacement(g: DVec2, lambda: f64, scale: f64, cap: f64) -> DVec2 {
    let mut dr = -g * scale;
    if lambda < FREE_SURFACE_LAMBDA {
        let n = (-g).normalize_or_zero(); // outward normal of the liquid
        let out = dr.dot(n);
        if out > 0.0 {
            dr -= n * out;
        }
    }
    let len = dr.length();
    if len > cap {
        dr *= cap / len;
    }
    dr
}

/// Smallest eigenvalue of a symmetric 2x2 matrix (xx, xy, yy).
#[inline]
pub fn smallest_eigenvalue(m: [f64; 3]) -> f64 {
    let tr = 0.5 * (m[0] + m[2]);
    let d = (0.25 * (m[0] - m[2]).powi(2) + m[1] * m[1]).sqrt();
    tr - d
}

/// Fraction of the owned particles out of cell order (`CellGrid::cell_order_breaks`) above
/// which an evaluation sorts them by cell again. Sorting keeps the neighbours of a particle
/// close in memory; it changes no formula, only the order of the neighbour sums (round-off).
pub const RESORT_FRACTION: f64 = 0.05;

/// Particles per chunk of the energy-ledger sums (fixed, so the sums are the same for any
/// number of threads; also the parallel grain of the loops that compute them).
const LEDGER_CHUNK: usize = 256;

/// Factor 1/m_xx on grad W in every pair term of a liquid particle (pressure, viscosity,
/// continuity, hoop) and in the liquid-solid pairs seen from the solid, with the plain
/// divergence and the symmetric momentum form; 1 otherwise. m_xx is the moment
/// sum_b dx^2 x_ab,x (grad W)_x of a full regular lattice (Kernel::lattice_moment, 0.996 for
/// Wendland C2 at h = 1.6 dx), so that the pressure gradient and the velocity divergence are
/// exact for a linear field on the regular lattice, as the renormalised ones are, while a
/// constant factor keeps the pairs antisymmetric: momentum and the exact adjoint pairing of
/// the pressure force with the continuity equation (the energy budget) stay intact.
/// Measured: without it the plain divergence carries a 10 dx planar acoustic pulse at
/// 1484 m/s, 1.05 % below c0 (tests/fluid_engine.rs, bar 1 %); with it the pulse passes.
pub fn liquid_gradient_scale(num: Numerics, dx: f64, h: f64) -> f64 {
    if num.corrected_divergence || num.momentum_form != MomentumForm::Symmetric {
        1.0
    } else {
        1.0 / num.kernel.lattice_moment(h, dx)
    }
}

/// Adds a particle's new state to its chunk's summary: the end-of-step tests
/// (`StateTests::may_offend`, the spray test where the run removes spray), its time-step
/// criteria (dynamic particles) and its ledger increments `wk`.
#[inline(always)]
fn tally(
    tests: &StateTests,
    sum: &mut StepSummary,
    s: &ParticleState,
    lambda: f64,
    c: f64,
    wk: [f64; 5],
) {
    sum.offenders += u32::from(tests.may_offend(s));
    if tests.spray {
        sum.spray += u32::from(tests.is_spray(s, lambda, FREE_SURFACE_LAMBDA));
    }
    if s.kind.is_dynamic() {
        sum.add_dt_criteria(c, s.v, s.acc);
    }
    sum.work = add_entries(sum.work, wk);
}

/// The half kick of the KDK leapfrog: velocity and density advanced over dt/2 with the
/// rates `acc`, `drho` (the density in ln rho: `continuity_update`).
#[inline(always)]
fn half_kick(v: &mut DVec2, rho: &mut f64, acc: DVec2, drho: f64, dt: f64) {
    *v += 0.5 * dt * acc;
    *rho = continuity_update(*rho, drho, 0.5 * dt);
}

/// The predictor: velocity and density after the second half kick with the step's
/// starting rates (`half_kick` of a copy).
#[inline(always)]
fn predicted(mut v: DVec2, mut rho: f64, acc: DVec2, drho: f64, dt: f64) -> (DVec2, f64) {
    half_kick(&mut v, &mut rho, acc, drho, dt);
    (v, rho)
}

/// The four entries of a chunk from its start (a group of `kick_lanes`).
#[inline(always)]
fn four<T>(s: &mut [T]) -> &mut [T; LANES] {
    s.first_chunk_mut().expect("four entries")
}

/// The four entries of a chunk from its start, read only.
#[inline(always)]
fn four_ref<T>(s: &[T]) -> &[T; LANES] {
    s.first_chunk().expect("four entries")
}

/// Component-wise sum of two ledger entries.
#[inline]
fn add_entries<const N: usize>(a: [f64; N], b: [f64; N]) -> [f64; N] {
    std::array::from_fn(|k| a[k] + b[k])
}

/// Sum of ledger entries in order (sequential: deterministic).
fn sum_entries<const N: usize>(it: impl Iterator<Item = [f64; N]>) -> [f64; N] {
    it.fold([0.0; N], add_entries)
}

/// Calls `f` with each halo image of a particle at x, in the order the halo holds them:
/// its periodic images (x, then y; with the axis mirror the mirrored ones too, after the
/// plain ones) and the free-slip plane's image (`Simulation::build_halo`).
fn halo_maps(
    geom: Geometry,
    periodic: [Option<(f64, f64)>; 2],
    slip_plane_x: Option<f64>,
    s: f64,
    x: DVec2,
    f: &mut dyn FnMut(HaloMap),
) {
    let mirrors: &[bool] = if geom.needs_axis_ghost(x, s) {
        &[false, true]
    } else {
        &[false]
    };
    let shifts = |d: usize| -> [Option<f64>; 2] {
        match periodic[d] {
            Some((lo, hi)) if x[d] < lo + s => [Some(0.0), Some(hi - lo)],
            Some((lo, hi)) if x[d] >= hi - s => [Some(0.0), Some(lo - hi)],
            _ => [Some(0.0), None],
        }
    };
    let (sx, sy) = (shifts(0), shifts(1));
    for &mirror in mirrors {
        for ox in sx.iter().flatten() {
            for oy in sy.iter().flatten() {
                if !mirror && *ox == 0.0 && *oy == 0.0 {
                    continue;
                }
                f(HaloMap {
                    mirror,
                    shift: DVec2::new(*ox, *oy),
                });
            }
        }
    }
    // free-slip symmetry plane x = X: the image (2X - x, y), v_x and sigma_xy odd
    if let Some(xp) = slip_plane_x {
        if x.x > xp - s {
            f(HaloMap {
                mirror: true,
                shift: DVec2::new(2.0 * xp, 0.0),
            });
        }
    }
}

/// The indices of the boundary particles among `kind`, in order, into `ids` (resized to
/// their count, which it returns): written without a branch, each index stored and the end
/// moved on by one where it is a boundary particle's (a filtered extend, branching on a
/// mixed order of kinds, took 30 us of a 2 ms dam-break step). Called inside the spinner
/// (`boundary_pass`); out of line, as the grid's counting sort (whose loops, inlined into
/// the spinner's closure, took 13 % more instructions; this one's took the same).
#[inline(never)]
fn list_boundary_particles(kind: &[Kind], ids: &mut Vec<u32>) -> usize {
    ids.resize(kind.len(), 0);
    let mut nb = 0;
    for (a, k) in kind.iter().enumerate() {
        ids[nb] = a as u32;
        nb += usize::from(k.is_boundary());
    }
    ids.truncate(nb);
    nb
}

/// Bounding box of a set of positions.
pub fn bounds(x: &[DVec2]) -> (DVec2, DVec2) {
    x.iter().fold(
        (DVec2::splat(f64::MAX), DVec2::splat(f64::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// Viscosity coefficient of the weak-shock switch (`Numerics::alpha_mach`):
/// alpha_min + (alpha_max - alpha_min) S / (S + S0) for the compression Mach number
/// S = h max(-div v, 0) / c (this project, session 9).
#[inline]
fn weak_shock_alpha(s: f64, s0: f64, alpha_min: f64, alpha_max: f64) -> f64 {
    alpha_min + (alpha_max - alpha_min) * s / (s + s0)
}

/// The shipped dam break (`cases/dam_break.toml`) and the clean bubble of the
/// Rayleigh-Plesset validation (0.095 mm, 60 MPa): the planar and the axisymmetric case of
/// the tests that run whole steps.
#[cfg(test)]
fn shipped_dam_break_and_clean_bubble() -> (crate::case::Case, crate::case::Case) {
    let dam = crate::case::Case::from_toml(
        include_str!("../../cases/dam_break.toml"),
        "cases/dam_break.toml",
    )
    .unwrap();
    let bubble = crate::validate::rayleigh_plesset::clean_case(0.095e-3, 60e6).unwrap();
    (dam, bubble)
}

#[cfg(test)]
mod eos_tests {
    use super::*;
    use crate::random::unit;

    /// The equation-of-state pass in chunks, with groups of four liquid particles in lanes,
    /// is the particle-by-particle state, bitwise (pressure, sound speed, area) with the
    /// same count of clipped pressures: the coarse clean bubble (axisymmetric: the ring
    /// areas, with the radius floor near the axis) and the coarse dam break (planar), each
    /// after 5 steps, with the predicted densities redrawn in [990, 1010] kg/m^3 (below
    /// 995.5 the bubble's Tait pressure falls under p_min = -10 MPa and is clipped) and one
    /// NaN.
    #[test]
    fn four_lane_states_are_the_scalar_ones() {
        let (dam, bubble) = shipped_dam_break_and_clean_bubble();
        let mut seed = 11u64;
        for case in [bubble, dam] {
            let built = case.build(Some("coarse"), 1).unwrap();
            let mut sim = Simulation::new(built.setup, built.particles).unwrap();
            for _ in 0..5 {
                sim.step().unwrap();
            }
            let n = sim.parts.n_owned;
            for r in &mut sim.rho_eval[..n] {
                *r = 990.0 + 20.0 * unit(&mut seed);
            }
            sim.rho_eval[n / 2] = f64::NAN;
            let (mut p, mut c, mut area) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let eos = EquationOfState::new(
                &sim.setup,
                &sim.parts,
                &sim.rho_eval,
                &sim.stress_eval,
                sim.h,
                sim.t,
            );
            let fields = EosFields {
                p: &mut p,
                c: &mut c,
                area: &mut area,
                sigma: &mut [],
                astress: &mut [],
            };
            let clipped = eos.apply(fields);
            let (mut scalar_clipped, mut liquid) = (0, 0);
            for i in 0..n {
                let (mut ps, mut cs, mut a_s) = (p[i], 0.0, 0.0);
                scalar_clipped += eos.particle(i, (&mut ps, &mut cs, &mut a_s), (None, None));
                assert_eq!(ps.to_bits(), p[i].to_bits(), "{}: p of {i}", case.name);
                assert_eq!(cs.to_bits(), c[i].to_bits(), "{}: c of {i}", case.name);
                assert_eq!(
                    a_s.to_bits(),
                    area[i].to_bits(),
                    "{}: area of {i}",
                    case.name
                );
                liquid += usize::from(sim.parts.kind[i] == Kind::Fluid);
            }
            assert_eq!(clipped, scalar_clipped, "{}", case.name);
            // the bubble's draw clips about a quarter of its liquid (both branches of the
            // clip seen); the dam break's liquid cannot clip (c0 = 63 m/s: p >= -B = -0.57 MPa
            // > p_min)
            let clips = (liquid / 8..liquid / 2).contains(&(clipped as usize));
            assert!(
                if sim.setup.geometry.is_axisymmetric() {
                    clips
                } else {
                    clipped == 0
                },
                "{}: {clipped} of {liquid} clipped",
                case.name
            );
        }
    }
}

#[cfg(test)]
mod memory_tests {
    use super::*;

    /// The particle fields hold no more room than the buffers the halo extends: the pushes
    /// of the scene leave them with up to twice their length (a Vec grown by doubling),
    /// which `allocate_halo_buffers` gives back (`Particles::fit_capacity`). Checked on the
    /// coarse dam break (no halo) and the coarse clean bubble (axis mirrors), after steps
    /// that rebuild the halo; the bound is the halo room itself, n + halo + halo/4 + 64.
    #[test]
    fn particle_fields_keep_only_the_halo_room() {
        let (dam, bubble) = shipped_dam_break_and_clean_bubble();
        for case in [dam, bubble] {
            let built = case.build(Some("coarse"), 1).unwrap();
            let mut sim = Simulation::new(built.setup, built.particles).unwrap();
            for _ in 0..3 {
                sim.step().unwrap();
            }
            let room = sim.p.capacity();
            let n = sim.parts.n_owned;
            assert!(room < n + n / 2, "halo room {room} for {n} particles");
            let q = &sim.parts;
            for (name, cap) in [
                ("x", q.x.capacity()),
                ("v", q.v.capacity()),
                ("rho", q.rho.capacity()),
                ("mass", q.mass.capacity()),
                ("kind", q.kind.capacity()),
                ("id", q.id.capacity()),
                ("area0", q.area0.capacity()),
            ] {
                assert!(
                    cap <= room,
                    "{name}: capacity {cap} > halo room {room} (n = {n})"
                );
            }
        }
    }
}
