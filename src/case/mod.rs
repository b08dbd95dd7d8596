//! Case files (TOML): schema with defaults, validation with one-line messages naming the key
//! and value, and the builder that turns a case into a `Setup` and particles.
//!
//! Every key, its unit, default and meaning is documented in docs/case-keys.md; the fully
//! resolved case (every default filled in) is written next to the results.

use crate::boundary::indenter::Indenter;
use crate::boundary::piston::Piston;
use crate::boundary::wavemaker::{Wavemaker, WavemakerSpec};
use crate::geometry::Geometry;
use crate::material::{MaterialLibrary, SolidMaterial};
use crate::messages::{flatten_toml_error, one_line};
use crate::particles::{Kind, Particles};
use crate::physics::eos::Tait;
use crate::scene::{InitialPressure, SceneBuilder, Shape};
use crate::simulation::{DamageSpec, Numerics, Setup, SolidNumerics, SolidSetup};
use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// A bad case: one line naming the key and the value.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("cannot read case file {path}: {cause}")]
    Io {
        /// File.
        path: String,
        /// Cause (in the message, not chained as a source: the one-line report would
        /// print it twice).
        cause: std::io::Error,
    },
    /// TOML syntax, unknown key or wrong type (the message carries line and column).
    #[error("{path}: {message}")]
    Parse {
        /// File.
        path: String,
        /// The parser's message, flattened to one line.
        message: String,
    },
    /// A value out of range or inconsistent with the rest of the case.
    #[error("invalid value for `{key}` = {value}: {reason}")]
    Invalid {
        /// Dotted key path.
        key: String,
        /// The value as written.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
}

/// A `CaseError::Invalid` with its parts flattened to one line (also for command-line
/// flags: the benchmark's `--case` and `--steps`).
pub(crate) fn invalid(
    key: impl Into<String>,
    value: impl std::fmt::Display,
    reason: impl Into<String>,
) -> CaseError {
    CaseError::Invalid {
        key: one_line(&key.into()),
        value: one_line(&value.to_string()),
        reason: one_line(&reason.into()),
    }
}

/// The liquid (Tait water by default; materials.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FluidSpec {
    /// Reference density rho0, kg/m^3 (default 1000).
    pub rho0: f64,
    /// Sound speed c0, m/s (default 1500, the real speed of sound).
    pub c0: f64,
    /// Tait exponent gamma (default 7).
    pub gamma: f64,
    /// Pressure floor, Pa (default -10 MPa); pressures below are clipped and counted.
    pub p_min: f64,
}

impl Default for FluidSpec {
    fn default() -> Self {
        FluidSpec {
            rho0: 1000.0,
            c0: 1500.0,
            gamma: 7.0,
            p_min: -10e6,
        }
    }
}

/// The solid (case table `[solid]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidSpec {
    /// Material name in the library (built-in `materials/library.toml`, plus `library`).
    pub material: String,
    /// Optional user material file (TOML, same format) whose entries add to or replace the
    /// built-in ones by name.
    #[serde(default)]
    pub library: Option<String>,
    /// Numerical parameters of the solid.
    #[serde(default)]
    pub numerics: SolidNumerics,
    /// Use the material's strength law (default true); false makes the solid purely elastic
    /// (the elastic variant of the indentation validation).
    #[serde(default = "default_true")]
    pub plasticity: bool,
    /// Damage criterion and removal.
    #[serde(default)]
    pub damage: DamageSpec,
    /// Absorbing (Lysmer–Kuhlemeyer dashpot) faces.
    #[serde(default)]
    pub absorbing: Option<crate::simulation::Absorbing>,
}

impl SolidSpec {
    /// The material this spec names, from the built-in library merged with the user's file.
    pub fn resolve_material(&self) -> Result<SolidMaterial, CaseError> {
        let mut lib = MaterialLibrary::builtin();
        if let Some(path) = &self.library {
            let user = MaterialLibrary::from_file(Path::new(path))
                .map_err(|e| invalid("solid.library", format!("\"{path}\""), e.to_string()))?;
            lib = lib.merged(user);
        }
        let m = lib.get(&self.material).map_err(|e| {
            invalid(
                "solid.material",
                format!("\"{}\"", self.material),
                e.to_string(),
            )
        })?;
        m.validate().map_err(|e| {
            invalid(
                "solid.material",
                format!("\"{}\"", self.material),
                e.to_string(),
            )
        })?;
        let mut m = m.clone();
        if !self.plasticity {
            m.strength = crate::material::Strength::Elastic;
        }
        Ok(m)
    }
}

/// Named particle spacings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResolutionSpec {
    /// Name used when none is given on the command line.
    pub default: String,
    /// Name -> particle spacing dx, m.
    pub dx: BTreeMap<String, f64>,
}

/// When a run ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StopRule {
    /// At `run.end_time`.
    #[default]
    EndTime,
    /// At the first rebound of the (first) bubble, or at `run.end_time`.
    FirstRebound,
}

/// Run control.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// End time, s.
    pub end_time: f64,
    /// Stop rule (default end_time).
    #[serde(default)]
    pub stop: StopRule,
    /// Hard cap on steps (default 10 000 000).
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// Sane band of rho / rho0 for liquid and solid particles; a run outside it stops with
    /// a diagnosis (default [0.01, 2], see simulation::DEFAULT_DENSITY_BAND).
    #[serde(default = "default_density_band")]
    pub density_band: [f64; 2],
    /// Spray removal: a liquid particle at a free surface that leaves the density band is
    /// removed (its energy booked), up to this fraction of the initial liquid mass in all;
    /// 0 turns it off (default 1e-4, see simulation::Setup::spray_removal).
    #[serde(default = "default_spray_removal")]
    pub spray_removal: f64,
}

fn default_density_band() -> [f64; 2] {
    let (lo, hi) = crate::simulation::DEFAULT_DENSITY_BAND;
    [lo, hi]
}

/// Default cap of the spray removal: 1e-4 of the liquid mass. The runs that needed it
/// removed 1.6e-7 (the medium bubble near a wall with the energy-consistent numerics, one
/// particle) and 1.3e-5 (the medium wavemaker bubble, six particles); a run that would
/// remove more is not losing spray but diverging, and the band stops it.
fn default_spray_removal() -> f64 {
    1e-4
}

fn default_max_steps() -> u64 {
    10_000_000
}

/// Thickness of a generated boundary shell in lattice layers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Layers {
    /// A fixed number of layers.
    Count(u32),
    /// "auto": ceil(2h/dx) + 1 layers, i.e. more than one kernel support.
    Auto(AutoWord),
}

/// The word "auto".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AutoWord {
    /// Automatic.
    Auto,
}

/// One generated particle set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSetSpec {
    /// Optional label used in messages.
    #[serde(default)]
    pub name: Option<String>,
    /// Particle kind: fluid, wall, wavemaker, piston (with `from`: the kind loaded).
    pub kind: Kind,
    /// Region filled on the lattice (exactly one of `shape` and `from`).
    #[serde(default)]
    pub shape: Option<Shape>,
    /// Particles of `kind` loaded from an earlier run's `checkpoint.bin` instead.
    #[serde(default)]
    pub from: Option<FromState>,
    /// For an annulus: replace r_outer by r_inner + layers dx ("auto" or a count).
    #[serde(default)]
    pub layers: Option<Layers>,
    /// Initial pressure (default uniform 0).
    #[serde(default = "default_pressure")]
    pub pressure: InitialPressure,
    /// Initial velocity, m/s (default 0).
    #[serde(default)]
    pub velocity: [f64; 2],
}

fn default_pressure() -> InitialPressure {
    InitialPressure::Uniform { pressure: 0.0 }
}

impl ParticleSetSpec {
    /// The region a generated set fills at spacing dx (None for a loaded set): its `shape`,
    /// with an annulus's `layers` turned into r_outer = r_inner + layers dx ("auto": ceil(2h /
    /// dx) + 1 layers, more than one kernel support `support`).
    pub fn generated_shape(&self, dx: f64, support: f64) -> Option<Shape> {
        let mut shape = self.shape?;
        if let (
            Some(layers),
            Shape::Annulus {
                r_inner, r_outer, ..
            },
        ) = (self.layers, &mut shape)
        {
            let count = match layers {
                Layers::Count(c) => c as f64,
                Layers::Auto(_) => (support / dx).ceil() + 1.0,
            };
            *r_outer = *r_inner + count * dx;
        }
        Some(shape)
    }
}

/// Particles loaded from an earlier run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FromState {
    /// Path of a `checkpoint.bin` written by `cavisph run`.
    pub file: String,
    /// Keep the loaded velocities (default false: start at rest).
    #[serde(default)]
    pub keep_velocity: bool,
}

/// A vacuum bubble: a void with no particles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BubbleSpec {
    /// Centre, m (axisymmetric: on the axis, r = 0).
    pub center: [f64; 2],
    /// Radius R0, m.
    pub radius: f64,
}

/// Periodic directions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PeriodicSpec {
    /// Periodic interval in x, m.
    #[serde(default)]
    pub x: Option<[f64; 2]>,
    /// Periodic interval in y (or z), m.
    #[serde(default)]
    pub y: Option<[f64; 2]>,
}

/// Repeated runs over the same solid (case table `[repeat]`, issue 6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RepeatSpec {
    /// Number of runs (collapses), >= 1.
    pub count: u32,
    /// Relax the solid between two runs (default true): before run k >= 2 the solid of run
    /// k - 1 is damped alone until it is at rest (a `[relaxation]` run, see
    /// validate::bubble_near_wall::relaxation_case); false loads it as run k - 1 left it,
    /// still ringing, with its velocities set to zero.
    #[serde(default = "default_true")]
    pub relax: bool,
    /// The relaxation's damping and bar (`[repeat.relaxation]`; defaults of `[pulses]`).
    #[serde(default)]
    pub relaxation: crate::boundary::pulses::RelaxSpec,
}

fn default_true() -> bool {
    true
}

/// Observers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ObserveSpec {
    /// Pressure probes (Shepard-interpolated liquid pressure), m.
    #[serde(default)]
    pub probes: Vec<[f64; 2]>,
    /// Compute the 1-D spherical reference of the same problem (one bubble at the centre of
    /// a wavemaker shell or of a circular wall) and compare t(0.2 R0) (default false).
    #[serde(default)]
    pub reference_1d: bool,
    /// Measure the collapse of the first bubble near a wall (observe::collapse: arrival,
    /// jet, void volume, local pressure, surface plastic strain; default false).
    #[serde(default)]
    pub collapse: bool,
}

/// Output control.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSpec {
    /// Simulated time between VTU snapshots, s (0: first and last only).
    pub snapshot_every: f64,
    /// Wall-clock seconds between plain status lines when stderr is not a terminal.
    pub status_every: f64,
    /// Simulated time between restart checkpoints, s (0: every tenth of run.end_time).
    pub checkpoint_every: f64,
    /// Also a checkpoint after this many wall-clock seconds since the last one (0: off).
    pub checkpoint_wall: f64,
    /// Number of newest checkpoints kept (>= 2, so a corrupt newest one has a fallback).
    pub checkpoint_keep: u32,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            snapshot_every: 0.0,
            status_every: 10.0,
            checkpoint_every: 0.0,
            checkpoint_wall: 0.0,
            checkpoint_keep: 3,
        }
    }
}

/// A whole case file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Case name (used in summaries).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// planar or axisymmetric.
    pub geometry: Geometry,
    /// Named resolutions.
    pub resolution: ResolutionSpec,
    /// The liquid.
    #[serde(default)]
    pub fluid: FluidSpec,
    /// Numerical parameters.
    #[serde(default)]
    pub numerics: Numerics,
    /// Run control.
    pub run: RunSpec,
    /// Body force per unit mass, m/s^2 (default 0).
    #[serde(default)]
    pub gravity: [f64; 2],
    /// Vacuum bubbles.
    #[serde(default)]
    pub bubble: Vec<BubbleSpec>,
    /// Particle sets, generated in order.
    pub particles: Vec<ParticleSetSpec>,
    /// Wavemaker shell law (needed by `wavemaker` particles).
    #[serde(default)]
    pub wavemaker: Option<WavemakerSpec>,
    /// Piston motion (needed by `piston` particles).
    #[serde(default)]
    pub piston: Option<Piston>,
    /// The solid (needed by `solid`, `indenter` and `roller` particles).
    #[serde(default)]
    pub solid: Option<SolidSpec>,
    /// Motion of the `indenter` layer (needed by `indenter` particles).
    #[serde(default)]
    pub indenter: Option<Indenter>,
    /// Repeated surface pressure pulses on the solid (boundary::pulses).
    #[serde(default)]
    pub pulses: Option<crate::boundary::pulses::PulseSpec>,
    /// A damped relaxation of the solid from its initial state alone (no load): the run ends
    /// when the solid is at rest (boundary::pulses::PulseTrain::relaxation_only).
    #[serde(default)]
    pub relaxation: Option<crate::boundary::pulses::RelaxSpec>,
    /// Periodic directions.
    #[serde(default)]
    pub periodic: PeriodicSpec,
    /// x (or r) of a free-slip symmetry plane, m: particles within one support of it see
    /// their mirror images (v_x, sigma_xy odd), a frictionless wall without corners.
    #[serde(default)]
    pub slip_plane_x: Option<f64>,
    /// Repeated collapses (`cavisph run` runs the case `repeat.count` times, each time over
    /// the solid as the previous run left it).
    #[serde(default)]
    pub repeat: Option<RepeatSpec>,
    /// Observers.
    #[serde(default)]
    pub observe: ObserveSpec,
    /// Output control.
    #[serde(default)]
    pub output: OutputSpec,
}

/// A case reduced to what the loop needs, for one resolution.
pub struct Built {
    /// Loop configuration.
    pub setup: Setup,
    /// Owned particles.
    pub particles: Particles,
    /// Resolution name.
    pub resolution: String,
    /// The surface pressure pulses, if the case has `[pulses]`, or the relaxation-only train
    /// of `[relaxation]`.
    pub pulses: Option<crate::boundary::pulses::PulseTrain>,
}

impl Case {
    /// Parses a case from TOML text; `path` is used in messages.
    pub fn from_toml(text: &str, path: &str) -> Result<Case, CaseError> {
        let case: Case = toml::from_str(text).map_err(|e| CaseError::Parse {
            path: path.to_string(),
            message: flatten_toml_error(&e.to_string()),
        })?;
        case.validate()?;
        Ok(case)
    }

    /// Reads and parses a case file.
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|e| CaseError::Io {
            path: path.display().to_string(),
            cause: e,
        })?;
        Case::from_toml(&text, &path.display().to_string())
    }

    /// The case with every default filled in, as TOML.
    pub fn resolved_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# could not serialise: {e}\n"))
    }

    /// Checks ranges and consistency; the first problem is reported.
    pub fn validate(&self) -> Result<(), CaseError> {
        positive("fluid.rho0", self.fluid.rho0)?;
        positive("fluid.c0", self.fluid.c0)?;
        if !(self.fluid.gamma > 1.0) {
            return Err(invalid("fluid.gamma", self.fluid.gamma, "must be > 1"));
        }
        if !(self.fluid.p_min <= 0.0) || !self.fluid.p_min.is_finite() {
            return Err(invalid(
                "fluid.p_min",
                self.fluid.p_min,
                "must be finite and <= 0",
            ));
        }
        let b = self.fluid.rho0 * self.fluid.c0.powi(2) / self.fluid.gamma;
        if !b.is_finite() {
            return Err(invalid(
                "fluid.c0",
                self.fluid.c0,
                "rho0 c0^2 / gamma overflows: not a liquid",
            ));
        }
        if self.fluid.p_min <= -b {
            return Err(invalid(
                "fluid.p_min",
                self.fluid.p_min,
                format!("must be > -B = {:.4e} Pa", -b),
            ));
        }
        let n = &self.numerics;
        positive("numerics.h_over_dx", n.h_over_dx)?;
        if !(n.h_over_dx >= 1.0 && n.h_over_dx <= 3.0) {
            return Err(invalid(
                "numerics.h_over_dx",
                n.h_over_dx,
                "must lie in [1, 3]",
            ));
        }
        if !(n.cfl > 0.0 && n.cfl <= 1.0) {
            return Err(invalid("numerics.cfl", n.cfl, "must lie in (0, 1]"));
        }
        nonneg("numerics.alpha", n.alpha)?;
        nonneg("numerics.beta", n.beta)?;
        nonneg("numerics.delta", n.delta)?;
        nonneg("numerics.alpha_max", n.alpha_max)?;
        nonneg("numerics.alpha_mach", n.alpha_mach)?;
        nonneg("numerics.xsph", n.xsph)?;
        nonneg("numerics.shifting", n.shifting)?;
        finite_vec("gravity", &self.gravity)?;
        for (i, set) in self.particles.iter().enumerate() {
            finite_vec(&format!("particles[{i}].velocity"), &set.velocity)?;
            if let InitialPressure::Uniform { pressure } = set.pressure {
                if !pressure.is_finite() {
                    return Err(invalid(
                        format!("particles[{i}].pressure.pressure"),
                        pressure,
                        "must be finite",
                    ));
                }
            }
        }
        for (i, pr) in self.observe.probes.iter().enumerate() {
            finite_vec(&format!("observe.probes[{i}]"), pr)?;
        }
        if let Some(p) = &self.piston {
            finite_vec("piston.velocity", &p.velocity)?;
        }
        if let Some(w) = &self.wavemaker {
            finite_vec("wavemaker.center", &w.center)?;
        }
        positive("run.end_time", self.run.end_time)?;
        if self.run.max_steps == 0 {
            return Err(invalid("run.max_steps", 0, "must be >= 1"));
        }
        if self.resolution.dx.is_empty() {
            return Err(invalid(
                "resolution.dx",
                "{}",
                "name at least one resolution",
            ));
        }
        for (name, dx) in &self.resolution.dx {
            positive(&format!("resolution.dx.{name}"), *dx)?;
        }
        if !self.resolution.dx.contains_key(&self.resolution.default) {
            return Err(invalid(
                "resolution.default",
                format!("\"{}\"", self.resolution.default),
                format!("not among resolution.dx ({})", self.resolution_names()),
            ));
        }
        if self.particles.is_empty() {
            return Err(invalid(
                "particles",
                "[]",
                "a case needs at least one particle set",
            ));
        }
        let axi = self.geometry.is_axisymmetric();
        for (i, set) in self.particles.iter().enumerate() {
            let key = format!("particles[{i}].shape");
            let shape = match (&set.shape, &set.from) {
                (Some(s), None) => *s,
                (None, Some(f)) => {
                    if !Path::new(&f.file).is_file() {
                        return Err(invalid(
                            format!("particles[{i}].from.file"),
                            format!("\"{}\"", f.file),
                            "no such file",
                        ));
                    }
                    if set.layers.is_some() {
                        return Err(invalid(
                            format!("particles[{i}].layers"),
                            "set",
                            "a loaded set takes no `layers`",
                        ));
                    }
                    continue;
                }
                (Some(_), Some(_)) => {
                    return Err(invalid(
                        format!("particles[{i}]"),
                        "shape and from",
                        "give one of `shape` and `from`, not both",
                    ))
                }
                (None, None) => {
                    return Err(invalid(
                        format!("particles[{i}]"),
                        "{}",
                        "needs a `shape` or a `from`",
                    ))
                }
            };
            match (set.layers, shape) {
                (Some(_), Shape::Annulus { r_inner, .. }) => {
                    nonneg(&format!("{key}.r_inner"), r_inner)?
                }
                _ => shape.validate().map_err(|(k, v)| {
                    invalid(format!("{key}.{k}"), v, "must be positive (and max > min)")
                })?,
            }
            if axi {
                if let Shape::Disc { center, .. } | Shape::Annulus { center, .. } = shape {
                    if center[0] != 0.0 {
                        return Err(invalid(
                            format!("{key}.center[0]"),
                            center[0],
                            "axisymmetric discs and shells are centred on the axis (r = 0)",
                        ));
                    }
                }
                if let Shape::Rectangle { min, .. } = shape {
                    if min[0] < 0.0 {
                        return Err(invalid(
                            format!("{key}.min[0]"),
                            min[0],
                            "axisymmetric: r >= 0",
                        ));
                    }
                }
            }
            if let Some(Layers::Count(0)) = set.layers {
                return Err(invalid(
                    format!("particles[{i}].layers"),
                    0,
                    "must be >= 1 or \"auto\"",
                ));
            }
            if set.layers.is_some() && !matches!(shape, Shape::Annulus { .. }) {
                return Err(invalid(
                    format!("particles[{i}].layers"),
                    "set",
                    "only an annulus takes `layers`",
                ));
            }
            if let InitialPressure::BubbleField { radius, .. } = set.pressure {
                positive(&format!("particles[{i}].pressure.radius"), radius)?;
            }
            if set.kind == Kind::Wavemaker && self.wavemaker.is_none() {
                return Err(invalid(
                    format!("particles[{i}].kind"),
                    "\"wavemaker\"",
                    "needs a [wavemaker] table",
                ));
            }
            if set.kind.is_solid() && self.solid.is_none() {
                return Err(invalid(
                    format!("particles[{i}].kind"),
                    format!("\"{:?}\"", set.kind).to_lowercase(),
                    "needs a [solid] table",
                ));
            }
            if set.kind == Kind::Indenter && self.indenter.is_none() {
                return Err(invalid(
                    format!("particles[{i}].kind"),
                    "\"indenter\"",
                    "needs an [indenter] table",
                ));
            }
            if set.kind == Kind::Piston && self.piston.is_none() {
                return Err(invalid(
                    format!("particles[{i}].kind"),
                    "\"piston\"",
                    "needs a [piston] table",
                ));
            }
        }
        for (name, &dx) in &self.resolution.dx {
            let n = self.lattice_points(dx);
            if !(n <= MAX_LATTICE_POINTS) {
                return Err(invalid(
                    format!("resolution.dx.{name}"),
                    dx,
                    format!("the particle sets span {n:.3e} lattice points at this spacing (at most {MAX_LATTICE_POINTS:e}; coordinates within 2^53 dx of the origin)"),
                ));
            }
        }
        if let Some(w) = &self.wavemaker {
            positive("wavemaker.radius", w.radius)?;
            nonneg("wavemaker.t_ramp", w.t_ramp)?;
            if !w.pressure.is_finite() || w.pressure <= self.fluid.p_min {
                return Err(invalid(
                    "wavemaker.pressure",
                    w.pressure,
                    "must be finite and above fluid.p_min",
                ));
            }
        }
        if let Some(p) = &self.piston {
            nonneg("piston.t_ramp", p.t_ramp)?;
        }
        if let Some(r) = &self.repeat {
            if !(1..=1000).contains(&r.count) {
                return Err(invalid("repeat.count", r.count, "must lie in 1..=1000"));
            }
            if !self.particles.iter().any(|s| s.kind == Kind::Solid) {
                return Err(invalid(
                    "repeat.count",
                    r.count,
                    "needs solid particles to carry from one run to the next",
                ));
            }
            r.relaxation
                .check()
                .map_err(|(k, v, why)| invalid(format!("repeat.relaxation.{k}"), v, why))?;
        }
        if let Some(r) = &self.relaxation {
            r.check()
                .map_err(|(k, v, why)| invalid(format!("relaxation.{k}"), v, why))?;
            if self.pulses.is_some() {
                return Err(invalid(
                    "relaxation",
                    "[relaxation]",
                    "cannot be combined with [pulses] (which relaxes after each pulse itself)",
                ));
            }
            if !self.particles.iter().any(|s| s.kind == Kind::Solid) {
                return Err(invalid(
                    "relaxation",
                    "[relaxation]",
                    "needs solid particles to relax",
                ));
            }
        }
        if let Some(sd) = &self.solid {
            let m = sd.resolve_material()?;
            sd.damage.model.check(&m).map_err(|e| {
                invalid(
                    "solid.damage.model",
                    format!("{:?}", sd.damage.model).to_lowercase(),
                    e,
                )
            })?;
            if sd.damage.ramp_steps == 0 {
                return Err(invalid(
                    "solid.damage.ramp_steps",
                    0,
                    "must be >= 1 (a failed particle's stress is ramped to zero first)",
                ));
            }
            let sn = &sd.numerics;
            nonneg("solid.numerics.alpha", sn.alpha)?;
            nonneg("solid.numerics.beta", sn.beta)?;
            nonneg("solid.numerics.artificial_stress", sn.artificial_stress)?;
            nonneg("solid.numerics.axis_alpha", sn.axis_alpha)?;
            nonneg("solid.numerics.axis_beta", sn.axis_beta)?;
            nonneg("solid.numerics.axis_band", sn.axis_band)?;
            nonneg("solid.numerics.contact_strength", sn.contact_strength)?;
            if !(0.0..=0.95).contains(&sn.contact_range) {
                return Err(invalid(
                    "solid.numerics.contact_range",
                    sn.contact_range,
                    "must lie in [0, 0.95] (units of dx; the lattice spacing dx must stay free)",
                ));
            }
            if sn.contact_range > 0.0 && !(0.0..sn.contact_range).contains(&sn.contact_core) {
                return Err(invalid(
                    "solid.numerics.contact_core",
                    sn.contact_core,
                    "must lie in [0, contact_range) (units of dx)",
                ));
            }
            if let Some(ab) = &sd.absorbing {
                for (key, v) in [
                    ("solid.absorbing.bottom", ab.bottom),
                    ("solid.absorbing.outer", ab.outer),
                    ("solid.absorbing.pressure", Some(ab.pressure)),
                ] {
                    if let Some(v) = v.filter(|v| !v.is_finite()) {
                        return Err(invalid(key, v, "must be finite"));
                    }
                }
            }
            if !(1..=8).contains(&sn.artificial_stress_power) {
                return Err(invalid(
                    "solid.numerics.artificial_stress_power",
                    sn.artificial_stress_power,
                    "must lie in 1..=8",
                ));
            }
        }
        if let Some(ind) = &self.indenter {
            ind.validate().map_err(|(k, v)| {
                invalid(
                    format!("indenter.{k}"),
                    v,
                    "must be finite and positive (t_hold, t_release, release_damping: >= 0)",
                )
            })?;
            // the indent must fit on the solid's surface
            let r_max = self
                .particles
                .iter()
                .filter(|s| s.kind == Kind::Solid)
                .filter_map(|s| s.shape.map(|sh| sh.bounds().1.x))
                .fold(f64::NEG_INFINITY, f64::max);
            if r_max.is_finite() && ind.radius >= r_max {
                return Err(invalid(
                    "indenter.radius",
                    ind.radius,
                    format!("the indent must be smaller than the solid block (outer radius {r_max:e} m)"),
                ));
            }
        }
        self.validate_pulses()?;
        for (i, bub) in self.bubble.iter().enumerate() {
            positive(&format!("bubble[{i}].radius"), bub.radius)?;
            if axi && bub.center[0] != 0.0 {
                return Err(invalid(
                    format!("bubble[{i}].center[0]"),
                    bub.center[0],
                    "axisymmetric bubbles sit on the axis (r = 0)",
                ));
            }
            // every point of the bubble's surface must lie inside the liquid
            let c = DVec2::from(bub.center);
            let outside = (0..64)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 64.0;
                    c + DVec2::new(a.cos(), a.sin()) * (bub.radius * 1.0001)
                })
                .filter(|p| !(axi && p.x < 0.0))
                .find(|&p| {
                    !self
                        .particles
                        .iter()
                        .any(|s| s.kind == Kind::Fluid && s.shape.is_some_and(|sh| sh.contains(p)))
                });
            if let Some(p) = outside {
                return Err(invalid(
                    format!("bubble[{i}]"),
                    format!(
                        "{{ center = [{}, {}], radius = {} }}",
                        bub.center[0], bub.center[1], bub.radius
                    ),
                    format!(
                        "the bubble reaches outside the liquid (at ({:.4e}, {:.4e}) m)",
                        p.x, p.y
                    ),
                ));
            }
        }
        for (i, per) in [self.periodic.x, self.periodic.y].iter().enumerate() {
            if let Some([a, b]) = per {
                if !(b > a) {
                    return Err(invalid(
                        format!("periodic.{}", ["x", "y"][i]),
                        format!("[{a}, {b}]"),
                        "needs max > min",
                    ));
                }
                if axi && i == 0 {
                    return Err(invalid(
                        "periodic.x",
                        format!("[{a}, {b}]"),
                        "axisymmetric cases cannot be periodic in r",
                    ));
                }
            }
        }
        if self.run.stop == StopRule::FirstRebound && self.bubble.is_empty() {
            return Err(invalid(
                "run.stop",
                "\"first_rebound\"",
                "needs a [[bubble]]",
            ));
        }
        if let Some(xp) = self.slip_plane_x {
            positive("slip_plane_x", xp)?;
            if self.periodic.x.is_some() {
                return Err(invalid(
                    "slip_plane_x",
                    xp,
                    "cannot be combined with periodic.x",
                ));
            }
        }
        nonneg("output.snapshot_every", self.output.snapshot_every)?;
        positive("output.status_every", self.output.status_every)?;
        nonneg("output.checkpoint_every", self.output.checkpoint_every)?;
        let [lo, hi] = self.run.density_band;
        if !(lo > 0.0 && lo < 1.0 && hi > 1.0 && hi.is_finite()) {
            return Err(CaseError::Invalid {
                key: "run.density_band".into(),
                value: format!("[{lo}, {hi}]"),
                reason: "must be [lo, hi] with 0 < lo < 1 < hi < inf".into(),
            });
        }
        nonneg("output.checkpoint_wall", self.output.checkpoint_wall)?;
        if !(self.run.spray_removal >= 0.0 && self.run.spray_removal < 1.0) {
            return Err(invalid(
                "run.spray_removal",
                self.run.spray_removal,
                "must be a fraction of the liquid mass in [0, 1)",
            ));
        }
        if self.output.checkpoint_keep < 2 {
            return Err(CaseError::Invalid {
                key: "output.checkpoint_keep".into(),
                value: self.output.checkpoint_keep.to_string(),
                reason: "must be at least 2 (a corrupt newest checkpoint needs a fallback)".into(),
            });
        }
        Ok(())
    }

    /// `[pulses]`: values in range, a solid to load, and every pulse on the solid's top
    /// surface (its lateral extent: the x (or r) range of the `solid` sets).
    fn validate_pulses(&self) -> Result<(), CaseError> {
        let Some(p) = &self.pulses else {
            return Ok(());
        };
        let (lo, hi) = self
            .particles
            .iter()
            .filter(|s| s.kind == Kind::Solid)
            .filter_map(|s| s.shape.map(|sh| sh.bounds()))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (l, h)| {
                (a.min(l.x), b.max(h.x))
            });
        if !(lo <= hi) {
            return Err(invalid(
                "pulses",
                "[pulses]",
                "needs a generated `solid` particle set to load",
            ));
        }
        let axi = self.geometry.is_axisymmetric();
        p.check(axi, if axi { lo.max(0.0) } else { lo }, hi)
            .map_err(|(k, v, why)| invalid(format!("pulses.{k}"), v, why))
    }

    /// Upper estimate of the work of `build` at spacing dx: the number of lattice points the
    /// scene builder visits, summed over the generated sets (bounding box of each shape, with
    /// `layers` applied, plus the builder's one-point margin; axisymmetric: r >= 0 only).
    /// Infinite when a bound is not finite or lies beyond 2^53 dx (lattice indices stop being
    /// exact there). Loaded (`from`) sets are not counted.
    pub fn lattice_points(&self, dx: f64) -> f64 {
        let axi = self.geometry.is_axisymmetric();
        let support = self.numerics.kernel.support(self.numerics.h_over_dx * dx);
        let mut total = 0.0;
        for set in &self.particles {
            let Some(shape) = set.generated_shape(dx, support) else {
                continue;
            };
            let (lo, hi) = shape.bounds();
            let idx = |v: f64| v / dx - 0.5;
            let (i0, i1) = (idx(lo.x).floor() - 1.0, idx(hi.x).ceil() + 1.0);
            let (j0, j1) = (idx(lo.y).floor() - 1.0, idx(hi.y).ceil() + 1.0);
            if ![i0, i1, j0, j1].iter().all(|v| v.abs() < 2f64.powi(53)) {
                return f64::INFINITY;
            }
            let i0 = if axi { i0.max(0.0) } else { i0 };
            total += (i1 - i0 + 1.0).max(0.0) * (j1 - j0 + 1.0).max(0.0);
        }
        total
    }

    /// Comma-separated resolution names.
    pub fn resolution_names(&self) -> String {
        self.resolution
            .dx
            .keys()
            .cloned()
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The particle spacing of a named resolution (or of the default).
    pub fn dx(&self, resolution: Option<&str>) -> Result<(String, f64), CaseError> {
        let name = resolution.unwrap_or(&self.resolution.default).to_string();
        match self.resolution.dx.get(&name) {
            Some(&dx) => Ok((name, dx)),
            None => Err(invalid(
                "--resolution",
                format!("\"{name}\""),
                format!("this case names: {}", self.resolution_names()),
            )),
        }
    }

    /// The liquid's equation of state.
    pub fn tait(&self) -> Tait {
        Tait {
            rho0: self.fluid.rho0,
            c0: self.fluid.c0,
            gamma: self.fluid.gamma,
        }
    }

    /// Generates the particles and the loop configuration for one resolution.
    pub fn build(&self, resolution: Option<&str>, threads: usize) -> Result<Built, CaseError> {
        let (res_name, dx) = self.dx(resolution)?;
        let tait = self.tait();
        let h = self.numerics.h_over_dx * dx;
        let support = self.numerics.kernel.support(h);
        let solid = match &self.solid {
            Some(sd) => Some(SolidSetup {
                material: sd.resolve_material()?,
                numerics: sd.numerics,
                indenter: self.indenter,
                damage: sd.damage,
                absorbing: sd.absorbing,
            }),
            None => None,
        };
        let mut sb = SceneBuilder::new(self.geometry, dx, tait);
        sb.voids = self
            .bubble
            .iter()
            .map(|b| Shape::Disc {
                center: b.center,
                radius: b.radius,
            })
            .collect();
        for (i, set) in self.particles.iter().enumerate() {
            if let Some(from) = &set.from {
                let key = format!("particles[{i}].from.file");
                let state = crate::output::checkpoint::read_state(Path::new(&from.file))
                    .map_err(|e| invalid(&key, format!("\"{}\"", from.file), e.to_string()))?;
                if state.geometry != self.geometry {
                    return Err(invalid(
                        &key,
                        format!("\"{}\"", from.file),
                        format!("was written by a {:?} run", state.geometry),
                    ));
                }
                if (state
                    .particles
                    .area0
                    .iter()
                    .find(|&&a| a > 0.0)
                    .copied()
                    .unwrap_or(dx * dx)
                    - dx * dx)
                    .abs()
                    > 1e-9 * dx * dx
                {
                    return Err(invalid(
                        &key,
                        format!("\"{}\"", from.file),
                        format!("was written at another particle spacing than dx = {dx:e} m"),
                    ));
                }
                let added = sb.add_loaded(&state.particles, |k| k == set.kind, from.keep_velocity);
                if added == 0 {
                    return Err(invalid(
                        &key,
                        format!("\"{}\"", from.file),
                        format!("holds no {:?} particles", set.kind),
                    ));
                }
                continue;
            }
            let Some(shape) = set.generated_shape(dx, support) else {
                continue;
            };
            let v0 = DVec2::from(set.velocity);
            let added = match &solid {
                Some(sd) if set.kind.is_solid() => {
                    let rho0 = prestressed_density(&sd.material, &set.pressure).map_err(|r| {
                        invalid(
                            format!("particles[{i}].pressure"),
                            format!("{:?}", set.pressure),
                            r,
                        )
                    })?;
                    sb.fill_with_density(&shape, set.kind, v0, |_| rho0)
                }
                _ => sb.fill(&shape, set.kind, v0, &set.pressure),
            };
            if added == 0 {
                return Err(invalid(
                    format!("particles[{i}].shape"),
                    format!("{:?}", set.shape),
                    format!("holds no lattice point at dx = {dx:e} m (resolution {res_name})"),
                ));
            }
        }
        let parts = sb.parts;
        let (lo, hi) = crate::simulation::bounds(&parts.x);
        let margin = DVec2::splat(0.5 * (hi - lo).max_element() + 10.0 * dx);
        let periodic = [
            self.periodic.x.map(|[a, b]| (a, b)),
            self.periodic.y.map(|[a, b]| (a, b)),
        ];
        let setup = Setup {
            geometry: self.geometry,
            dx,
            tait,
            p_min: self.fluid.p_min,
            numerics: self.numerics,
            gravity: DVec2::from(self.gravity),
            periodic,
            wavemaker: self.wavemaker.map(Wavemaker::new),
            piston: self.piston,
            solid,
            slip_plane_x: self.slip_plane_x,
            domain: (lo - margin, hi + margin),
            threads,
            density_band: (self.run.density_band[0], self.run.density_band[1]),
            spray_removal: self.run.spray_removal,
        };
        use crate::boundary::pulses::PulseTrain;
        let pulses = self
            .pulses
            .map(|p| PulseTrain::new(p, self.numerics.kernel, h, dx))
            .or_else(|| self.relaxation.map(PulseTrain::relaxation_only));
        Ok(Built {
            setup,
            particles: parts,
            resolution: res_name,
            pulses,
        })
    }
}

/// Density of a solid set under a uniform initial `pressure` (a hydrostatic prestress
/// sigma = -p I, deviator 0): the root of the material's equation of state p(rho) = p, by
/// bisection on [rho0/2, 2 rho0] (rho0 itself at p = 0).
fn prestressed_density(
    m: &crate::material::SolidMaterial,
    pressure: &InitialPressure,
) -> Result<f64, String> {
    let InitialPressure::Uniform { pressure: p } = *pressure else {
        return Err("a solid set takes a uniform pressure only".into());
    };
    if p == 0.0 {
        return Ok(m.density);
    }
    let (mut lo, mut hi) = (0.5 * m.density, 2.0 * m.density);
    if !p.is_finite() || m.pressure(lo) > p || m.pressure(hi) < p {
        return Err("is outside the range of the material's equation of state".into());
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if m.pressure(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Most lattice points a case may ask the builder to visit at any of its resolutions
/// (`Case::lattice_points`; ~5e7 particles is several GB of state).
pub const MAX_LATTICE_POINTS: f64 = 5e7;

fn positive(key: &str, v: f64) -> Result<(), CaseError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(invalid(key, v, "must be a positive finite number"))
    }
}

fn finite_vec(key: &str, v: &[f64; 2]) -> Result<(), CaseError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(
            key,
            format!("[{}, {}]", v[0], v[1]),
            "must be finite",
        ))
    }
}

fn nonneg(key: &str, v: f64) -> Result<(), CaseError> {
    if v >= 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(invalid(key, v, "must be finite and >= 0"))
    }
}
