//! `cavisph validate bubble-near-wall` (issue 6): a vacuum bubble R0 = 0.15 mm, its centre
//! d = 0.2 mm above a wall (A-2205 block with absorbing bottom and outer faces, or a rigid
//! wall of fixed Adami particles), axisymmetric.
//!
//! - `--variant shock`: the seed's case (cases/bubble_near_wall.toml: a 50 MPa plane wave
//!   from a piston); at each resolution of `--resolution` (a comma list makes a resolution
//!   study) the run's collapse metrics (observe::collapse) and the relative change of
//!   max_jet_velocity, max_wall_pressure and max_wall_pressure_off_axis (r >= R0/3) between
//!   successive resolutions. Passes when
//!   every run ends and its jet points at the wall (the upper axis surface of the void
//!   travels more than 3 times as far as the lower one).
//! - `--variant rayleigh`: the liquid starts at rest at a uniform 50 MPa, the solid
//!   prestressed consistently (hydrostatic sigma = -50 MPa I, which matches the liquid's
//!   traction on the interface, with the same far-field stress on its absorbing faces), in a
//!   closed box: top wall 1.2 mm above the surface, lateral wall at r = 1 mm; the rarefaction
//!   the collapse sends out returns from the nearest box wall (0.85 mm from the bubble) only
//!   after 2 x 0.85 mm / c0 = 1.1 us, after the collapse (Rayleigh time 0.61 us). The free
//!   run replaces the solid by liquid down to z = -1 mm (a wall there), same box otherwise,
//!   same resolution. T is `t_minvol` (observe::collapse: the first time the void volume
//!   falls to 1 % of V0) in both runs; `wall_time_ratio` = T_wall / T_free must lie in
//!   [1.08, 1.30] (Rattray 1951: 1 + 0.205 R0/d = 1.154 for a rigid wall).

use crate::case::{Case, CaseError, FromState};
use crate::output::Summary;
use crate::particles::Kind;
use crate::run::{io_err, run_case, RunError, RunOptions};
use crate::scene::Shape;
use std::path::{Path, PathBuf};

/// What the wall is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WallKind {
    /// Fixed wall particles (Adami et al. 2012 boundary).
    Rigid,
    /// A-2205, elastic only.
    Elastic,
    /// A-2205 with its Johnson-Cook strength.
    Elastoplastic,
}

/// Which problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// The seed's shock-driven collapse.
    Shock,
    /// Liquid at rest at a uniform 50 MPa, with and without the wall.
    Rayleigh,
}

/// Options of the validation.
#[derive(Clone, Debug)]
pub struct WallOptions {
    /// Resolution names (comma list).
    pub resolution: String,
    /// Wall kind.
    pub wall: WallKind,
    /// Variant.
    pub variant: Variant,
    /// Output directory.
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
}

/// Bounds of wall_time_ratio (issue 6).
pub const RATIO_BOUNDS: (f64, f64) = (1.08, 1.30);
/// Bubble radius R0 and stand-off d, m.
pub const R0: f64 = 0.15e-3;
/// Stand-off of the bubble centre above the wall, m.
pub const STANDOFF: f64 = 0.2e-3;
/// Uniform driving pressure of the rayleigh variant, Pa.
pub const P_RAYLEIGH: f64 = 50e6;

const SEED_CASE: &str = include_str!("../../cases/bubble_near_wall.toml");

/// Rattray's (1951) first-order collapse-time ratio near a rigid wall, 1 + 0.205 R0/d.
pub fn rattray_ratio(r0: f64, d: f64) -> f64 {
    1.0 + 0.205 * r0 / d
}

/// Replaces the solid block of `case` by `wall` (rigid: 5 layers of fixed wall particles,
/// more than one kernel support, at the resolution's dx; elastic: plasticity off).
fn apply_wall(case: &mut Case, wall: WallKind, dx: f64) {
    match wall {
        WallKind::Elastoplastic => {}
        WallKind::Elastic => {
            if let Some(sd) = case.solid.as_mut() {
                sd.plasticity = false;
            }
        }
        WallKind::Rigid => {
            case.solid = None;
            for set in case.particles.iter_mut().filter(|s| s.kind == Kind::Solid) {
                set.kind = Kind::Wall;
                set.pressure = crate::scene::InitialPressure::Uniform { pressure: 0.0 };
                if let Some(Shape::Rectangle { min, .. }) = set.shape.as_mut() {
                    min[1] = -5.0 * dx;
                }
            }
        }
    }
}

/// The seed's case with the chosen wall.
pub fn shock_case(wall: WallKind, resolution: &str) -> Result<Case, CaseError> {
    let mut case = Case::from_toml(SEED_CASE, "cases/bubble_near_wall.toml")?;
    let dx = case.dx(Some(resolution))?.1;
    apply_wall(&mut case, wall, dx);
    case.name = format!("bubble_near_wall_shock_{wall:?}").to_lowercase();
    case.validate()?;
    Ok(case)
}

/// The rayleigh variant: `wall` None is the free bubble.
pub fn rayleigh_case(wall: Option<WallKind>, resolution: &str) -> Result<Case, CaseError> {
    let (top, r_wall, t_r) = (1.2e-3, 1.0e-3, 0.914681 * R0 * (1000.0 / P_RAYLEIGH).sqrt());
    let z_low = if wall.is_some() { 0.0 } else { -1.0e-3 };
    let solid = if wall.is_some() {
        format!(
            r#"
[solid]
material = "a2205"
absorbing = {{ bottom = -1.0e-3, outer = 1.04e-3, pressure = {P_RAYLEIGH:e} }}

[[particles]]
name = "specimen"
kind = "solid"
shape = {{ type = "rectangle", min = [0.0, -1.0e-3], max = [1.04e-3, 0.0] }}
pressure = {{ type = "uniform", pressure = {P_RAYLEIGH:e} }}
"#
        )
    } else {
        r#"
[[particles]]
name = "bottom wall"
kind = "wall"
shape = { type = "rectangle", min = [0.0, -1.04e-3], max = [1.04e-3, -1.0e-3] }
"#
        .to_string()
    };
    let text = format!(
        r#"
name = "bubble_near_wall_rayleigh_{name}"
description = "vacuum bubble R0 = 0.15 mm at 4/3 R0 from a wall, liquid at rest at 50 MPa"
geometry = "axisymmetric"

[resolution]
default = "coarse"
dx = {{ coarse = 10e-6, medium = 5e-6, fine = 2.5e-6 }}

[run]
end_time = {end:e}

[[bubble]]
center = [0.0, {STANDOFF:e}]
radius = {R0:e}

[[particles]]
name = "liquid"
kind = "fluid"
shape = {{ type = "rectangle", min = [0.0, {z_low:e}], max = [{r_wall:e}, {top:e}] }}
pressure = {{ type = "uniform", pressure = {P_RAYLEIGH:e} }}

[[particles]]
name = "top wall"
kind = "wall"
shape = {{ type = "rectangle", min = [0.0, {top:e}], max = [{r_wall:e}, {top_w:e}] }}

[[particles]]
name = "lateral wall"
kind = "wall"
shape = {{ type = "rectangle", min = [{r_wall:e}, {z_low:e}], max = [{r_out:e}, {top_w:e}] }}
{solid}
[observe]
collapse = true

[output]
snapshot_every = {snap:e}
"#,
        name = wall.map_or("free".to_string(), |w| format!("{w:?}").to_lowercase()),
        end = 1.45 * t_r,
        top_w = top + 0.04e-3,
        r_out = r_wall + 0.04e-3,
        snap = 0.1 * t_r,
    );
    let mut case = Case::from_toml(&text, "validate bubble-near-wall --variant rayleigh")?;
    // the liquid numerics of the seed case, so that both variants measure the same scheme
    case.numerics = Case::from_toml(SEED_CASE, "cases/bubble_near_wall.toml")?.numerics;
    if let Some(w) = wall {
        let dx = case.dx(Some(resolution))?.1;
        apply_wall(&mut case, w, dx);
    }
    case.validate()?;
    Ok(case)
}

/// Runs one case into `dir` and returns its summary. A run that diverges AFTER its void
/// has reached the minimum volume (t_minvol < the time of failure) still measured T: its
/// summary (written by the run, with the collapse metrics up to the failure and the error)
/// is returned with a note; any other failure is an error.
fn run_one(case: &Case, res: &str, dir: &Path, threads: usize) -> Result<Summary, RunError> {
    let opts = RunOptions {
        out: Some(dir.to_path_buf()),
        threads,
        resolution: Some(res.to_string()),
        end_time: None,
        progress: true,
    };
    let r = match run_case(case, &opts) {
        Ok(r) => r,
        Err(RunError::Diverged(e)) => {
            let t_fail = match &e {
                crate::simulation::SimError::Diverged { time, .. }
                | crate::simulation::SimError::DtCollapse { time, .. } => *time,
            };
            let text = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default();
            let mut s = match serde_json::from_str::<Summary>(&text) {
                Ok(s) if metric(&s, "t_minvol") < t_fail => s,
                _ => return Err(RunError::Diverged(e)),
            };
            s.note(format!(
                "diverged at t = {t_fail:.4e} s, after the minimum volume (t_minvol = {:.4e} s): {e}",
                metric(&s, "t_minvol")
            ));
            eprintln!(
                "warning: {} diverged after its collapse; T is taken from the run up to then",
                case.name
            );
            return Ok(s);
        }
        Err(e) => return Err(e),
    };
    let p = dir.join("summary.json");
    r.summary.write(&p).map_err(io_err(&p))?;
    Ok(r.summary)
}

fn metric(s: &Summary, key: &str) -> f64 {
    s.metrics
        .get(key)
        .and_then(|v| v.as_f64())
        .unwrap_or(f64::NAN)
}

/// Runs the validation; writes `summary.json` in `opts.out`; returns whether it passed.
pub fn run(opts: &WallOptions) -> Result<bool, RunError> {
    let names: Vec<&str> = opts.resolution.split(',').map(str::trim).collect();
    // check every input before anything is written
    for res in &names {
        match opts.variant {
            Variant::Shock => shock_case(opts.wall, res).map(|_| ())?,
            Variant::Rayleigh => {
                rayleigh_case(Some(opts.wall), res)?;
                rayleigh_case(None, res).map(|_| ())?
            }
        }
    }
    let mut report = Summary::new(format!(
        "validate bubble-near-wall --variant {} --wall {}",
        format!("{:?}", opts.variant).to_lowercase(),
        format!("{:?}", opts.wall).to_lowercase()
    ));
    let mut passed = true;
    let mut prev: Option<(f64, f64, f64)> = None;
    for res in &names {
        match opts.variant {
            Variant::Shock => {
                let case = shock_case(opts.wall, res)?;
                let s = run_one(&case, res, &opts.out.join(res), opts.threads)?;
                let (vj, pw, po) = (
                    metric(&s, "max_jet_velocity"),
                    metric(&s, "max_wall_pressure"),
                    metric(&s, "max_wall_pressure_off_axis"),
                );
                let (dt, db) = (
                    metric(&s, "axis_top_travel"),
                    metric(&s, "axis_bottom_travel"),
                );
                let jet_ok = dt > 3.0 * db.max(case.dx(Some(res))?.1);
                passed &= jet_ok;
                for key in [
                    "particles",
                    "wall_seconds",
                    "t_arrival",
                    "t_jet",
                    "t_minvol",
                    "p_local",
                    "collapse_time",
                    "collapse_time_rp_local",
                    "max_jet_velocity",
                    "max_wall_pressure",
                    "max_wall_pressure_off_axis",
                    "max_eps_p",
                    "pitted_radius",
                    "mass_loss",
                    "axis_top_travel",
                    "axis_bottom_travel",
                ] {
                    report.set(format!("{res}.{key}"), metric(&s, key));
                }
                report.set_value(format!("{res}.jet_points_at_wall"), jet_ok);
                if let Some((v0, p0, o0)) = prev {
                    report.set(format!("{res}.jet_velocity_change"), vj / v0 - 1.0);
                    report.set(format!("{res}.wall_pressure_change"), pw / p0 - 1.0);
                    report.set(
                        format!("{res}.wall_pressure_off_axis_change"),
                        po / o0 - 1.0,
                    );
                }
                prev = Some((vj, pw, po));
            }
            Variant::Rayleigh => {
                let dir = opts.out.join(res);
                let sw = run_one(
                    &rayleigh_case(Some(opts.wall), res)?,
                    res,
                    &dir.join("wall"),
                    opts.threads,
                )?;
                let sf = run_one(
                    &rayleigh_case(None, res)?,
                    res,
                    &dir.join("free"),
                    opts.threads,
                )?;
                let (tw, tf) = (metric(&sw, "t_minvol"), metric(&sf, "t_minvol"));
                let ratio = tw / tf;
                let ok = ratio >= RATIO_BOUNDS.0 && ratio <= RATIO_BOUNDS.1;
                passed &= ok;
                report.set(format!("{res}.t_wall"), tw);
                report.set(format!("{res}.t_free"), tf);
                report.set(format!("{res}.wall_time_ratio"), ratio);
                report.set(
                    format!("{res}.t02_ratio"),
                    metric(&sw, "t_02_void") / metric(&sf, "t_02_void"),
                );
                for (tag, s) in [("wall", &sw), ("free", &sf)] {
                    for n in &s.notes {
                        report.note(format!("{res} {tag}: {n}"));
                    }
                    for key in ["particles", "wall_seconds", "max_jet_velocity", "t_jet"] {
                        report.set(format!("{res}.{tag}.{key}"), metric(s, key));
                    }
                }
                report.set(
                    format!("{res}.rayleigh_time"),
                    0.914681 * R0 * (1000.0 / P_RAYLEIGH).sqrt(),
                );
                report.set_value(format!("{res}.ratio_within_bounds"), ok);
                eprintln!(
                    "{res}: T_wall {tw:.4e} s, T_free {tf:.4e} s, wall_time_ratio {ratio:.4} (bounds {:?}, Rattray {:.3})",
                    RATIO_BOUNDS,
                    rattray_ratio(R0, STANDOFF)
                );
            }
        }
    }
    if opts.variant == Variant::Rayleigh {
        report.set("ratio_lower_bound", RATIO_BOUNDS.0);
        report.set("ratio_upper_bound", RATIO_BOUNDS.1);
        report.set("rattray_ratio", rattray_ratio(R0, STANDOFF));
        report.note("T = t_minvol: first time the void volume falls to 1 % of V0 (observe::collapse), the same definition with and without the wall");
    }
    report.passed = Some(passed);
    std::fs::create_dir_all(&opts.out).map_err(io_err(&opts.out))?;
    let p = opts.out.join("summary.json");
    report.write(&p).map_err(io_err(&p))?;
    println!("{}", report.to_json());
    Ok(passed)
}

/// Repeated collapses at one spot (`[repeat] count = N`, cases/repeated_collapses.toml):
/// runs the case N times; from the second run on, every `solid` particle set is replaced by
/// the solid of a previous `checkpoint.bin` (scene composition: positions, density,
/// residual stress, plastic strain and damage carried over, velocities zero), under fresh
/// quiescent liquid and a fresh bubble. With `repeat.relax` (default) that checkpoint is the
/// one of a relaxation run `DIR/relax_K` (`relaxation_case`) of collapse K - 1's solid, so
/// that collapse K starts over a solid at rest carrying only its residual stress, plastic
/// strain and damage; without it, collapse K - 1's own final state (still ringing). Each
/// collapse writes into `DIR/collapse_K`; `DIR` gets `collapses.csv` (one row per collapse:
/// increment and value of max eps_p, cumulative removed mass, peak wall pressure, and the
/// state the solid started from: relaxed (1 / 0 / -1 = no relaxation run), KE / E_el and
/// elastic energy of that state, the axis stresses of observe::solid::axis_stress) and
/// `collapses.png`, and `summary.json` the per-collapse numbers.
pub fn run_repeated(case: &Case, opts: &RunOptions) -> Result<Summary, RunError> {
    let rep = case.repeat.unwrap_or(crate::case::RepeatSpec {
        count: 1,
        relax: false,
        relaxation: Default::default(),
    });
    let n = rep.count;
    let dir = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&case.name));
    let mut summary = Summary::new(case.name.clone());
    let (mut rows, mut prev_max, mut lost) = (Vec::new(), 0.0, 0.0);
    // the state collapse k starts from: (relaxed, KE/E_el, E_el, axis stress); virgin at k = 1
    let virgin = crate::observe::solid::AxisStress {
        surface_zz: 0.0,
        surface_rr: 0.0,
        min_zz: 0.0,
        max_zz: 0.0,
    };
    let mut start = (-1.0, f64::NAN, 0.0, virgin);
    for k in 1..=n {
        let mut c = case.clone();
        c.repeat = None;
        if k > 1 {
            let file = dir
                .join(format!("collapse_{}", k - 1))
                .join("checkpoint.bin");
            let file = if rep.relax {
                let rc = relaxation_case(case, &file, rep.relaxation);
                let o = RunOptions {
                    out: Some(dir.join(format!("relax_{k}"))),
                    end_time: None,
                    ..opts.clone()
                };
                let r = run_case(&rc, &o)?;
                let p = dir.join(format!("relax_{k}")).join("summary.json");
                r.summary.write(&p).map_err(io_err(&p))?;
                let log = r.sim.pulses.as_ref().and_then(|t| t.log.first().copied());
                let relaxed = log.map_or(0.0, |l| l.relaxed as u8 as f64);
                let ratio = log.map_or(f64::NAN, |l| l.energy_ratio);
                let elastic = log.map_or(f64::NAN, |l| l.elastic);
                let ax = crate::observe::solid::axis_stress(&r.sim);
                lost += metric(&r.summary, "mass_loss");
                eprintln!(
                    "relaxation before collapse {k}: relaxed {} after {:.3e} s, KE/E_el {ratio:.2e}, E_el {elastic:.3e} J, axis sigma_zz surface {:.1} MPa [min {:.1}, max {:.1}], sigma_rr surface {:.1} MPa",
                    relaxed == 1.0,
                    metric(&r.summary, "relax_time"),
                    ax.surface_zz * 1e-6,
                    ax.min_zz * 1e-6,
                    ax.max_zz * 1e-6,
                    ax.surface_rr * 1e-6
                );
                summary.set(format!("relax_{k}.relaxed"), relaxed);
                summary.set(
                    format!("relax_{k}.relax_time"),
                    metric(&r.summary, "relax_time"),
                );
                summary.set(format!("relax_{k}.energy_ratio"), ratio);
                start = (relaxed, ratio, elastic, ax);
                dir.join(format!("relax_{k}")).join("checkpoint.bin")
            } else {
                file
            };
            for set in c.particles.iter_mut().filter(|s| s.kind == Kind::Solid) {
                set.shape = None;
                set.from = Some(FromState {
                    file: file.display().to_string(),
                    keep_velocity: false,
                });
            }
        }
        let o = RunOptions {
            out: Some(dir.join(format!("collapse_{k}"))),
            ..opts.clone()
        };
        let r = run_case(&c, &o)?;
        let p = dir.join(format!("collapse_{k}")).join("summary.json");
        r.summary.write(&p).map_err(io_err(&p))?;
        let max_eps = metric(&r.summary, "max_eps_p");
        let wall = metric(&r.summary, "max_wall_pressure");
        lost += metric(&r.summary, "mass_loss");
        eprintln!(
            "collapse {k}/{n}: max eps_p {max_eps:.4e} (+{:.4e}), mass loss {lost:.4e} kg, wall peak {:.3} GPa",
            max_eps - prev_max,
            wall * 1e-9
        );
        summary.set(format!("collapse_{k}.max_eps_p"), max_eps);
        summary.set(format!("collapse_{k}.delta_max_eps_p"), max_eps - prev_max);
        summary.set(format!("collapse_{k}.mass_loss"), lost);
        for key in [
            "max_wall_pressure",
            "pitted_radius",
            "t_minvol",
            "wall_seconds",
        ] {
            summary.set(format!("collapse_{k}.{key}"), metric(&r.summary, key));
        }
        let (relaxed, ratio, elastic, ax) = start;
        rows.push(vec![
            k as f64,
            max_eps - prev_max,
            max_eps,
            lost,
            wall,
            relaxed,
            ratio,
            elastic,
            ax.surface_zz,
            ax.surface_rr,
            ax.min_zz,
            ax.max_zz,
        ]);
        prev_max = max_eps;
        write_collapses(&dir, &rows)?;
        if !rep.relax {
            // the next collapse starts from this one's final state, ringing
            let e = crate::observe::solid::solid_energy(&r.sim);
            start = (
                -1.0,
                e.ratio(),
                e.elastic,
                crate::observe::solid::axis_stress(&r.sim),
            );
        }
    }
    let pts = |j: usize| rows.iter().map(|r| (r[0], r[j])).collect::<Vec<_>>();
    if let Err(e) = crate::output::line_plot(
        &dir.join("collapses.png"),
        "Plastic strain against the number of collapses",
        "collapse",
        "eps_p",
        &[
            crate::output::Series::new("max eps_p", pts(2), crate::output::Style::Line),
            crate::output::Series::new("increment", pts(1), crate::output::Style::Dashed),
        ],
    ) {
        eprintln!("warning: could not draw collapses.png: {e}");
    }
    let p = dir.join("summary.json");
    summary.write(&p).map_err(io_err(&p))?;
    Ok(summary)
}

/// The relaxation run between two collapses: the solid of `checkpoint` alone, damped until it
/// is at rest (`[relaxation]`, boundary::pulses::PulseTrain::relaxation_only), then its
/// `checkpoint.bin` seeds the next collapse.
///
/// - Solid alone (liquid, bubble, piston and walls removed; `solid` and `roller` sets kept,
///   each loaded from the checkpoint), not under liquid at rest: the
///   next collapse starts under fresh quiescent liquid at the ambient pressure of the case
///   (0 here), i.e. with a traction-free top surface up to that ambient pressure, which a
///   free surface reproduces; the liquid left by the collapse is not at rest (the 100 MPa
///   reflected wave, the rebound) and would keep loading the solid, and relaxing it too would
///   need its own damping in the one integrator. Without the liquid the relaxation costs
///   only the solid's particles. The absorbing faces stay (they are the far field of the
///   block and take energy out).
/// - Velocities from the collapse are kept (`keep_velocity`): the relaxation damps the real
///   ringing rather than restarting it from a zero-velocity state.
/// - `solid.numerics.artificial_stress = 0`: the Gray–Monaghan artificial stress is a
///   force proportional to the (tensile) stress, not to velocity, so it does not vanish at
///   rest; on a residually stressed block under damping it feeds energy in. Measured here
///   (collapse 1's solid, coarse, damping 1.5e7): with 0.3, E_el fell to 1.35e-6 J at
///   1.36 us, then grew to 9.7e-5 J by 5 us (the ledger's artificial-stress term +9.7e-5 J)
///   and the bar was never met (ended by relax_max, KE/E_el 2.0e-3); with 0, the bar was met
///   at 2.65 us with E_el 4.93e-7 J (issue 4 measured the same on the impact blocks). It
///   guards against the tensile instability of fast flows, which a damped block at rest is
///   not. The collapse runs keep the case's value: the relaxed solid of collapse 1 released
///   from rest without damping for 0.3 us (until the wave arrives) behaved the same with
///   0.3 and 0 (KE/E_el 1.8e-3 vs 2.0e-3 at 0.3 us, E_el -1.1 % in both).
/// - `run.end_time` is `relax_max` (plus 1 %), so the run ends when the relaxation does.
pub fn relaxation_case(
    case: &Case,
    checkpoint: &Path,
    relax: crate::boundary::pulses::RelaxSpec,
) -> Case {
    let mut c = case.clone();
    c.name = format!("{}_relaxation", case.name);
    c.repeat = None;
    c.bubble.clear();
    c.piston = None;
    c.wavemaker = None;
    c.pulses = None;
    c.relaxation = Some(relax);
    c.particles
        .retain(|s| matches!(s.kind, Kind::Solid | Kind::Roller));
    for set in &mut c.particles {
        set.shape = None;
        set.from = Some(FromState {
            file: checkpoint.display().to_string(),
            keep_velocity: true,
        });
    }
    if let Some(sd) = c.solid.as_mut() {
        sd.numerics.artificial_stress = 0.0;
    }
    c.observe.probes.clear();
    c.observe.collapse = false;
    c.observe.reference_1d = false;
    c.run.end_time = relax.relax_max * 1.01;
    c.output.snapshot_every = 0.0;
    c
}

/// collapses.csv of the collapses done so far (rewritten after each one, so that a collapse
/// that fails leaves the table of the earlier ones).
fn write_collapses(dir: &Path, rows: &[Vec<f64>]) -> Result<(), RunError> {
    let p = dir.join("collapses.csv");
    crate::output::write_csv(
        &p,
        &[
            "collapse",
            "delta_max_eps_p",
            "max_eps_p",
            "mass_loss",
            "max_wall_pressure",
            "relaxed",
            "start_ke_over_eel",
            "start_elastic_energy",
            "start_sigma_zz_axis_surface",
            "start_sigma_rr_axis_surface",
            "start_sigma_zz_axis_min",
            "start_sigma_zz_axis_max",
        ],
        &["repeated collapses at one spot: increment and value of the largest plastic strain in the solid after each collapse, cumulative mass removed by damage (kg), peak wall pressure (Pa); the state the solid started the collapse from: relaxed = 1 (relaxation met its bar) / 0 (ended by relax_max) / -1 (no relaxation run: virgin solid, or repeat.relax = false), its kinetic / elastic strain energy (before the velocities are set to zero) and elastic energy (J, whole body), and the full stress (Pa) on the axis column (r < dx): sigma_zz and sigma_rr at the surface, min and max sigma_zz down the column"],
        rows,
    )
    .map_err(io_err(&p))?;
    Ok(())
}
