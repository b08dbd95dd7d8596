//! Running a case: build, step, observe, write. Nothing here knows which validation runs it.
//!
//! Output in the run directory: `case.resolved.toml` (every default filled in), VTU
//! snapshots `particles_NNNN.vtu` with `particles.pvd`, `radius.csv` (if the case has a
//! bubble), `probes.csv` (if it has probes), `summary.json`, PNG plots, and `checkpoint.bin`
//! (the final particle state, loadable by a later case's `[[particles]] from`). Every file is
//! written under a temporary name and renamed when complete.

use crate::case::{Case, CaseError, StopRule};
use crate::observe::collapse::CollapseObserver;
use crate::observe::solid::WallSensor;
use crate::observe::{BubbleObserver, EnergyLog, Probes};
use crate::output::bytes::{Dec, Persist};
use crate::output::restart::{self, Restart, RestartHeader};
use crate::output::{
    line_plot, write_atomic, write_csv, write_vtu, Field, FieldData, PvdSeries, Series, Style,
    Summary,
};
use crate::simulation::{SimError, Simulation};
use glam::DVec2;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

/// Command-line overrides and run control.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory (None: write nothing).
    pub out: Option<PathBuf>,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Resolution name (None: the case's default).
    pub resolution: Option<String>,
    /// End-time override, s.
    pub end_time: Option<f64>,
    /// Show progress on stderr.
    pub progress: bool,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad input (exit code 2).
    #[error(transparent)]
    Case(#[from] CaseError),
    /// The run diverged (exit code 3); a diagnosis snapshot was written if there is a run dir.
    #[error(transparent)]
    Diverged(#[from] SimError),
    /// No usable checkpoint to resume from (exit code 2).
    #[error("cannot resume: {0}")]
    Resume(String),
    /// SIGINT or SIGTERM: a final checkpoint was written (exit code 128 + signal).
    #[error("{}", interrupted_message(*signal, *step, *time, checkpoint.as_deref(), dir.as_deref()))]
    Interrupted {
        /// The signal.
        signal: i32,
        /// Last step taken.
        step: u64,
        /// Its time, s.
        time: f64,
        /// The checkpoint written, if the run has a directory.
        checkpoint: Option<String>,
        /// The run directory.
        dir: Option<String>,
    },
    /// Writing results failed (exit code 4).
    // the io error is the source: `{:#}` (anyhow) prints it after this message, so the
    // message does not repeat it
    #[error("cannot write {path}")]
    Io {
        /// The file.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
}

fn interrupted_message(
    signal: i32,
    step: u64,
    time: f64,
    checkpoint: Option<&str>,
    dir: Option<&str>,
) -> String {
    let name = match signal {
        2 => "SIGINT",
        15 => "SIGTERM",
        _ => "a signal",
    };
    match (checkpoint, dir) {
        (Some(c), Some(d)) => format!(
            "stopped by {name} after step {step} (t = {time:.6e} s); checkpoint {c} written; \
             continue with: cavisph run --resume {d}"
        ),
        _ => format!("stopped by {name} after step {step} (t = {time:.6e} s); no run directory, nothing saved"),
    }
}

/// What a finished run measured.
pub struct RunResult {
    /// The final state.
    pub sim: Simulation,
    /// The bubble observer (first bubble), if any.
    pub bubble: Option<BubbleObserver>,
    /// The probes.
    pub probes: Probes,
    /// Wall time of the time loop, s.
    pub wall_seconds: f64,
    /// Resolution name.
    pub resolution: String,
    /// Number of owned particles.
    pub particles: usize,
    /// Summary (metrics of the run; validations add theirs and write it).
    pub summary: Summary,
}

/// The error of a failed write of `path` (for `map_err`): one place that names the file.
pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Number of threads to use for a request (0 = all cores).
pub fn thread_count(requested: usize) -> usize {
    if requested > 0 {
        requested
    } else {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    }
}

/// Runs a case to its end and writes the results.
pub fn run_case(case: &Case, opts: &RunOptions) -> Result<RunResult, RunError> {
    if case.pulses.is_some() {
        // repeated impacts: per-impact records, impacts.csv and its plot
        return crate::observe::impacts::run_impacts(case, opts);
    }
    if case.relaxation.is_some() {
        // a solid relaxed alone: its record and relaxation.csv
        return crate::observe::impacts::run_relaxation(case, opts);
    }
    run_case_observed(case, opts, &mut |_| false)
}

/// Runs a case like `run_case`, calling `observer` after every step (validations sample
/// there); the run ends early when it returns true. The observer is `Send`: the steps and
/// it run on a thread of the simulation's pool (`Simulation::in_pool`).
pub fn run_case_observed(
    case: &Case,
    opts: &RunOptions,
    observer: &mut (dyn FnMut(&Simulation) -> bool + Send),
) -> Result<RunResult, RunError> {
    run_inner(case, opts, observer, None)
}

/// Continues the run in `dir` from its newest intact checkpoint (`cavisph run --resume DIR`):
/// the case, resolution and state come from the checkpoint; `opts.threads` may differ (the
/// results do not depend on it); a checkpoint written by another build is used with a warning.
pub fn resume_case(dir: &Path, opts: &RunOptions) -> Result<(Case, RunResult), RunError> {
    let (restart, warnings) = restart::newest_valid(dir).map_err(RunError::Resume)?;
    for w in warnings {
        eprintln!("{w}");
    }
    let h = &restart.header;
    let case = Case::from_toml(&h.case_toml, &restart.path.display().to_string())?;
    if h.build != restart::build_hash() {
        eprintln!(
            "warning: {} was written by a different build of cavisph (build hash {:016x}, this \
             one {:016x}); the continuation may differ from an uninterrupted run",
            restart.path.display(),
            h.build,
            restart::build_hash()
        );
    }
    let threads = if opts.threads > 0 {
        opts.threads
    } else {
        h.threads
    };
    if threads != h.threads {
        eprintln!(
            "warning: resuming with {threads} threads, the run was started with {} (results \
             are independent of the thread count by design)",
            h.threads
        );
    }
    eprintln!(
        "resuming {} from step {} (t = {:.6e} s): {}",
        case.name,
        h.step,
        h.time,
        restart.path.display()
    );
    let o = RunOptions {
        out: Some(dir.to_path_buf()),
        threads,
        resolution: Some(h.resolution.clone()),
        end_time: None,
        progress: opts.progress,
    };
    let mut res = run_inner(&case, &o, &mut |_| false, Some(restart))?;
    if case.pulses.is_some() {
        crate::observe::impacts::finish_impacts(&case, &o, &mut res)?;
    }
    if case.relaxation.is_some() {
        crate::observe::impacts::finish_relaxation(&o, &mut res)?;
    }
    Ok((case, res))
}

/// Signal number of a pending SIGINT/SIGTERM (0: none), set by `install_signal_handlers`.
static INTERRUPT: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

/// Makes SIGINT and SIGTERM stop `cavisph run` after the current step with a final
/// checkpoint (a second signal exits at once). Call once, from the binary.
pub fn install_signal_handlers() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let which = INTERRUPT.get_or_init(|| Arc::new(AtomicUsize::new(0)));
    let seen = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, seen.clone())?;
        signal_hook::flag::register(sig, seen.clone())?;
        signal_hook::flag::register_usize(sig, which.clone(), sig as usize)?;
    }
    Ok(())
}

fn pending_signal() -> Option<i32> {
    INTERRUPT
        .get()
        .map(|a| a.load(Ordering::Relaxed))
        .filter(|&s| s != 0)
        .map(|s| s as i32)
}

/// What the run loop observes, saved in every restart checkpoint.
struct Observers {
    bubble: Option<BubbleObserver>,
    probes: Probes,
    wall: Option<WallSensor>,
    collapse: Option<CollapseObserver>,
    energy: EnergyLog,
    snapshots: Vec<(f64, String)>,
    next_snapshot: f64,
    next_checkpoint: f64,
}

impl Observers {
    fn encode(&self, pvd: Option<&PvdSeries>) -> Vec<u8> {
        let mut b = Vec::new();
        self.bubble.put(&mut b);
        self.probes.put(&mut b);
        self.wall.put(&mut b);
        self.collapse.put(&mut b);
        self.energy.put(&mut b);
        pvd.map(|p| p.entries().to_vec())
            .unwrap_or_default()
            .put(&mut b);
        (self.next_snapshot, self.next_checkpoint).put(&mut b);
        b
    }

    fn decode(bytes: &[u8]) -> Result<Self, String> {
        let mut d = Dec::new(bytes);
        let o = Observers {
            bubble: d.get()?,
            probes: d.get()?,
            wall: d.get()?,
            collapse: d.get()?,
            energy: d.get()?,
            snapshots: d.get()?,
            next_snapshot: d.get()?,
            next_checkpoint: d.get()?,
        };
        if !d.is_done() {
            return Err("observer state: trailing bytes".into());
        }
        Ok(o)
    }
}

/// Writes a restart checkpoint of the current state into `dir/checkpoints`.
fn write_checkpoint(
    dir: &Path,
    sim: &Simulation,
    header: &RestartHeader,
    obs: &Observers,
    pvd: Option<&PvdSeries>,
    keep: usize,
) -> Result<PathBuf, RunError> {
    let mut state = Vec::new();
    sim.encode_state(&mut state);
    let header = RestartHeader {
        time: sim.t,
        step: sim.step,
        ..header.clone()
    };
    let cdir = restart::checkpoint_dir(dir);
    restart::write_restart(dir, &header, &state, &obs.encode(pvd), keep).map_err(|source| {
        RunError::Io {
            path: format!("a checkpoint in {}", cdir.display()),
            source,
        }
    })
}

fn run_inner(
    case: &Case,
    opts: &RunOptions,
    observer: &mut (dyn FnMut(&Simulation) -> bool + Send),
    resumed: Option<Restart>,
) -> Result<RunResult, RunError> {
    let mut case = case.clone();
    if let Some(t) = opts.end_time {
        if !(t > 0.0 && t.is_finite()) {
            return Err(CaseError::Invalid {
                key: "--end-time".into(),
                value: t.to_string(),
                reason: "must be a positive finite time".into(),
            }
            .into());
        }
        case.run.end_time = t;
    }
    let threads = thread_count(opts.threads);
    let built = case.build(opts.resolution.as_deref(), threads)?;
    let case_toml = case.resolved_toml();
    // everything that can be checked is checked: now the run directory may be created
    let out = opts.out.clone();
    if let (Some(dir), None) = (&out, &resumed) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let p = dir.join("case.resolved.toml");
        write_atomic(&p, case_toml.as_bytes()).map_err(io_err(&p))?;
    }
    let resolution = built.resolution.clone();
    let header = RestartHeader {
        build: restart::build_hash(),
        threads,
        case_hash: crate::output::checkpoint::fnv1a(case_toml.as_bytes()),
        resolution: resolution.clone(),
        case_toml,
        time: 0.0,
        step: 0,
    };
    let mut sim = Simulation::new_unchecked(built.setup, built.particles);
    sim.pulses = built.pulses;
    let end = case.run.end_time;
    let checkpoint_every = if case.output.checkpoint_every > 0.0 {
        case.output.checkpoint_every
    } else {
        end / 10.0
    };
    let (mut obs, mut pvd, resumed_from) = match &resumed {
        Some(r) => {
            let bad = |e: String| RunError::Resume(format!("{}: {e}", r.path.display()));
            sim.restore_state(&mut Dec::new(&r.state)).map_err(bad)?;
            let obs = Observers::decode(&r.observers).map_err(bad)?;
            let pvd = out
                .as_ref()
                .map(|d| PvdSeries::resume(d, "particles", obs.snapshots.clone()));
            (obs, pvd, Some(r.header.step))
        }
        None => {
            let mut probes = Probes {
                points: case
                    .observe
                    .probes
                    .iter()
                    .map(|&p| DVec2::from(p))
                    .collect(),
                history: Vec::new(),
            };
            probes.sample(&sim);
            // a virtual pressure sensor on a wetted solid surface: 101 points, 200 samples
            let mut wall = WallSensor::new(&sim, 101, end / 200.0);
            if let Some(w) = wall.as_mut() {
                w.sample(&sim);
            }
            let obs = Observers {
                bubble: case
                    .bubble
                    .first()
                    .map(|b| BubbleObserver::new(&sim, b.radius, DVec2::from(b.center))),
                probes,
                wall,
                collapse: CollapseObserver::new(&case, &sim),
                energy: EnergyLog::new(&sim, end / 200.0),
                snapshots: Vec::new(),
                next_snapshot: case.output.snapshot_every,
                next_checkpoint: checkpoint_every,
            };
            let pvd = out.as_ref().map(|d| PvdSeries::new(d, "particles"));
            (obs, pvd, None)
        }
    };
    let mut failure = sim.check_state().err();
    if let (Some(dir), Some(pvd), None, None) = (&out, pvd.as_mut(), &resumed, &failure) {
        write_snapshot(&sim, dir, pvd)?;
    }
    let particles = sim.parts.n_owned;
    let keep = case.output.checkpoint_keep as usize;
    let stops_early = case.run.stop == crate::case::StopRule::FirstRebound;
    let mut progress = Progress::new(opts.progress, end, case.output.status_every, stops_early);
    let start = Instant::now();
    let mut last_checkpoint = Instant::now();
    // the steps and the observers between them in one entry into the simulation's thread
    // pool (`Simulation::in_pool`): no hand-over to the pool and back at each step
    sim.in_pool(|sim| {
        while failure.is_none() && sim.t < end && sim.step < case.run.max_steps {
            if let Err(e) = sim.step() {
                failure = Some(e);
                break;
            }
            if let Some(b) = obs.bubble.as_mut() {
                b.sample(sim);
            }
            obs.probes.sample(sim);
            if let Some(w) = obs.wall.as_mut() {
                w.sample(sim);
            }
            obs.energy.sample(sim);
            if let Some(c) = obs.collapse.as_mut() {
                c.sample(sim);
            }
            let stop = observer(sim);
            if case.output.snapshot_every > 0.0 && sim.t >= obs.next_snapshot {
                if let (Some(dir), Some(pvd)) = (&out, pvd.as_mut()) {
                    write_snapshot(sim, dir, pvd)?;
                }
                obs.next_snapshot += case.output.snapshot_every;
            }
            progress.update(sim, obs.bubble.as_ref());
            let signal = pending_signal();
            let due = sim.t >= obs.next_checkpoint;
            while obs.next_checkpoint <= sim.t {
                obs.next_checkpoint += checkpoint_every;
            }
            let wall_due = case.output.checkpoint_wall > 0.0
                && last_checkpoint.elapsed().as_secs_f64() >= case.output.checkpoint_wall;
            let mut written = None;
            if let (Some(dir), true) = (&out, due || wall_due || signal.is_some()) {
                written = Some(write_checkpoint(
                    dir,
                    sim,
                    &header,
                    &obs,
                    pvd.as_ref(),
                    keep,
                )?);
                last_checkpoint = Instant::now();
            }
            if let Some(signal) = signal {
                progress.finish(sim);
                return Err(RunError::Interrupted {
                    signal,
                    step: sim.step,
                    time: sim.t,
                    checkpoint: written.map(|p| p.display().to_string()),
                    dir: out.as_ref().map(|d| d.display().to_string()),
                });
            }
            if stop || sim.pulses.as_ref().is_some_and(|p| p.finished()) {
                break;
            }
            if case.run.stop == StopRule::FirstRebound
                && obs.bubble.as_ref().is_some_and(|b| b.rebounded())
            {
                break;
            }
        }
        Ok::<_, RunError>(())
    })?;
    let wall_seconds = start.elapsed().as_secs_f64();
    progress.finish(&sim);
    let mut summary = Summary::new(case.name.clone());
    fill_run_metrics(&mut summary, &sim, particles, wall_seconds, &resolution);
    if let Some(r) = resumed_from {
        summary.set("resumed_from_step", r as f64);
    }
    let Observers {
        bubble,
        probes,
        wall,
        collapse,
        mut energy,
        ..
    } = obs;
    if failure.is_none() {
        energy.record(&sim);
    }
    let e0 = energy.initial_energy();
    summary.set("energy_initial", e0);
    summary.set("energy_error_max", energy.max_error());
    summary.set("energy_external_work", energy.last("external"));
    summary.set("energy_viscous_dissipation", -energy.last("viscous"));
    if let Some(b) = &bubble {
        summary.set("r0", b.r0);
        summary.set("r_min", b.r_min.0);
        summary.set("t_rmin", b.r_min.1);
        for (key, f) in [("t_05", 0.5), ("t_02", 0.2), ("t_01", 0.1)] {
            summary.set(key, b.time_to(f).unwrap_or(f64::NAN));
        }
    }
    for k in 0..probes.points.len() {
        summary.set(format!("probe{k}_peak_pressure"), probes.peak(k));
    }
    if let Some(dir) = &out {
        // a diverged state goes to diagnosis.vtu only, never into the series
        if let (Some(pvd), true) = (pvd.as_mut(), failure.is_none()) {
            write_snapshot(&sim, dir, pvd)?;
        }
        write_series(dir, bubble.as_ref(), &probes)?;
        write_energy(dir, &energy)?;
        write_removed(dir, &sim)?;
        write_spray(dir, &sim)?;
        if let Some(w) = &wall {
            write_wall(dir, w)?;
        }
    }
    if let Some(w) = &wall {
        summary.set("max_wall_pressure", w.peak.0);
        summary.set("t_max_wall_pressure", w.peak.1);
        summary.set("r_max_wall_pressure", w.peak.2);
        // the peak off the axis, r >= R0/3 of the first bubble (WallSensor::peak_beyond)
        if let Some(b) = case.bubble.first() {
            let (p, t, r) = w.peak_beyond(b.radius / 3.0);
            summary.set("max_wall_pressure_off_axis", p);
            summary.set("t_max_wall_pressure_off_axis", t);
            summary.set("r_max_wall_pressure_off_axis", r);
        }
    }
    if let Some(c) = collapse {
        c.finish(&sim, &mut summary, out.as_deref());
    }
    if sim.setup.spray_removal > 0.0 {
        let mass: f64 = sim.spray_removed.iter().map(|r| r.mass).sum();
        summary.set("spray_removed_particles", sim.spray_removed.len() as f64);
        summary.set("spray_removed_mass", mass);
        summary.set("spray_removed_mass_fraction", mass / sim.liquid_mass0());
    }
    if sim.setup.solid.is_some() {
        summary.set("removed_particles", sim.removed.len() as f64);
        summary.set("mass_loss", sim.removed_mass());
        let eps_max = (0..sim.parts.n_owned)
            .filter(|&i| sim.parts.kind[i] == crate::particles::Kind::Solid)
            .map(|i| sim.parts.eps_p[i])
            .fold(0.0, f64::max);
        summary.set("max_eps_p", eps_max);
    }
    if let (Some(dir), None) = (&out, &failure) {
        let p = dir.join("checkpoint.bin");
        crate::output::checkpoint::write_state(&p, sim.setup.geometry, sim.t, sim.step, &sim.parts)
            .map_err(io_err(&p))?;
    }
    if let Some(e) = failure {
        summary.set_value("error", e.to_string());
        if let Some(dir) = &out {
            let p = write_diagnosis(&sim, dir, &e)?;
            eprintln!(
                "diagnosis: the particles within 10 kernel supports of the offender are in {}",
                p.display()
            );
            summary.set_value("diagnosis_snapshot", p.display().to_string());
        }
        summary.passed = Some(false);
        if let Some(dir) = &out {
            let p = dir.join("summary.json");
            summary.write(&p).map_err(io_err(&p))?;
        }
        return Err(e.into());
    }
    Ok(RunResult {
        sim,
        bubble,
        probes,
        wall_seconds,
        resolution,
        particles,
        summary,
    })
}

/// Run metrics common to every case.
pub fn fill_run_metrics(
    summary: &mut Summary,
    sim: &Simulation,
    particles: usize,
    wall: f64,
    resolution: &str,
) {
    summary.set_value("resolution", resolution.to_string());
    summary.set("particles", particles as f64);
    summary.set("steps", sim.step as f64);
    summary.set("t_end", sim.t);
    summary.set("wall_seconds", wall);
    summary.set("threads", sim.setup.threads as f64);
    // the machine the wall time is of (the development host changes between sessions)
    summary.set_value("cpu", crate::bench::cpu_description());
    summary.set("dx", sim.setup.dx);
    summary.set("h", sim.h);
    summary.set("pressure_clippings", sim.stats.pressure_clippings as f64);
    summary.set("axis_reflections", sim.stats.axis_reflections as f64);
    let evals = sim.stats.force_evaluations.saturating_sub(1).max(1) as f64;
    summary.set(
        "particle_updates_per_s",
        particles as f64 * evals / wall.max(1e-9),
    );
}

/// Writes radius.csv, probes.csv and their plots.
fn write_series(
    dir: &Path,
    bubble: Option<&BubbleObserver>,
    probes: &Probes,
) -> Result<(), RunError> {
    if let Some(b) = bubble {
        let p = dir.join("radius.csv");
        let rows: Vec<Vec<f64>> = b.history.iter().map(|&(t, r)| vec![t, r]).collect();
        write_csv(
            &p,
            &["t", "R"],
            &["equivalent-volume bubble radius R_eq = (3 V_void / 4 pi)^(1/3); SI units (s, m)"],
            &rows,
        )
        .map_err(io_err(&p))?;
        let png = dir.join("radius.png");
        let pts = b
            .history
            .iter()
            .map(|&(t, r)| (t * 1e9, r / b.r0))
            .collect();
        // a plot failure is reported but does not fail the run
        if let Err(e) = line_plot(
            &png,
            "Bubble radius",
            "t (ns)",
            "R_eq / R0",
            &[Series::new("SPH", pts, Style::Line)],
        ) {
            eprintln!("warning: could not draw {}: {e}", png.display());
        }
    }
    if !probes.points.is_empty() {
        let p = dir.join("probes.csv");
        let mut header = vec!["t".to_string()];
        header.extend((0..probes.points.len()).map(|k| format!("p{k}")));
        let head: Vec<&str> = header.iter().map(String::as_str).collect();
        let pos: Vec<String> = probes
            .points
            .iter()
            .enumerate()
            .map(|(k, x)| format!("p{k} at ({:e}, {:e}) m", x.x, x.y))
            .collect();
        let comment = format!(
            "Shepard-interpolated liquid pressure (Pa) at probes: {}",
            pos.join("; ")
        );
        let rows: Vec<Vec<f64>> = probes
            .history
            .iter()
            .map(|(t, v)| std::iter::once(*t).chain(v.iter().copied()).collect())
            .collect();
        write_csv(&p, &head, &[comment.as_str()], &rows).map_err(io_err(&p))?;
        let png = dir.join("probes.png");
        let series: Vec<Series> = (0..probes.points.len())
            .map(|k| {
                let x = probes.points[k] * 1e6;
                Series::new(
                    format!("p{k} at ({:.1}, {:.1}) um", x.x, x.y),
                    probes.curve_ns_mpa(k),
                    Style::Line,
                )
            })
            .collect();
        if let Err(e) = line_plot(&png, "Probe pressures", "t (ns)", "p (MPa)", &series) {
            eprintln!("warning: could not draw {}: {e}", png.display());
        }
    }
    Ok(())
}

/// `energy.csv`: the energy budget (observe::EnergyLog, simulation::energy) and its plot.
fn write_energy(dir: &Path, log: &EnergyLog) -> Result<(), RunError> {
    let p = dir.join("energy.csv");
    let mut head = vec!["t"];
    head.extend(EnergyLog::columns());
    let rows: Vec<Vec<f64>> = log
        .history
        .iter()
        .map(|(t, r)| std::iter::once(*t).chain(r.iter().copied()).collect())
        .collect();
    write_csv(
        &p,
        &head,
        &[
            "energy budget, J (planar: per metre of depth; axisymmetric: per full ring)",
            "state: kinetic, tait_internal (int p/rho^2 drho), solid_volumetric, solid_deviatoric (S:S/4G), contact (liquid-solid penalty contact potential)",
            "ledger (energy given to the particles): viscous (AV and damping, <= 0), external (walls, piston, wavemaker, gravity, released layer, surface pressure pulses), diffusion (density diffusion), artificial_stress, plastic (-plastic work), constraint (prescribed layer velocities), shifting (density and, with shift_velocity_correction, velocity corrections of the shift), removed (-energy of removed particles), damage (-stored energy released by the stress ramp of failing particles), cavitation (-energy the tension puts into the voids, tension_clamp)",
            "balance = state - sum(ledger); error = balance - balance(t = 0)",
        ],
        &rows,
    )
    .map_err(io_err(&p))?;
    let col = EnergyLog::column;
    let series_of = |names: &[&str]| -> Vec<(f64, f64)> {
        log.history
            .iter()
            .map(|(t, r)| (t * 1e9, names.iter().map(|n| r[col(n)]).sum()))
            .collect()
    };
    let series = vec![
        Series::new("kinetic", series_of(&["kinetic"]), Style::Line),
        Series::new(
            "internal",
            series_of(&[
                "tait_internal",
                "solid_volumetric",
                "solid_deviatoric",
                "contact",
            ]),
            Style::Line,
        ),
        Series::new("external work", series_of(&["external"]), Style::Line),
        Series::new(
            "dissipated",
            log.history
                .iter()
                .map(|(t, r)| (t * 1e9, -(r[col("viscous")] + r[col("plastic")])))
                .collect(),
            Style::Line,
        ),
        Series::new("error", series_of(&["error"]), Style::Line),
    ];
    let png = dir.join("energy.png");
    if let Err(e) = line_plot(&png, "Energy budget", "t (ns)", "E (J)", &series) {
        eprintln!("warning: could not draw {}: {e}", png.display());
    }
    Ok(())
}

/// `wall.csv` (`t,r,p_wall`): the normal stress on the wetted solid surface, and its map
/// p(r, t) as a PNG (one curve per 20th sample).
fn write_wall(dir: &Path, w: &crate::observe::solid::WallSensor) -> Result<(), RunError> {
    let p = dir.join("wall.csv");
    let rows: Vec<Vec<f64>> = w
        .history
        .iter()
        .flat_map(|(t, row)| w.r.iter().zip(row).map(move |(&r, &pw)| vec![*t, r, pw]))
        .collect();
    write_csv(
        &p,
        &["t", "r", "p_wall"],
        &["normal stress -sigma_zz on the top row of the solid (a virtual pressure sensor); SI (s, m, Pa)"],
        &rows,
    )
    .map_err(io_err(&p))?;
    let step = (w.history.len() / 10).max(1);
    let series: Vec<Series> = w
        .history
        .iter()
        .step_by(step)
        .map(|(t, row)| {
            let pts =
                w.r.iter()
                    .zip(row)
                    .filter(|(_, p)| p.is_finite())
                    .map(|(&r, &pw)| (r * 1e3, pw * 1e-6))
                    .collect();
            Series::new(format!("t = {:.0} ns", t * 1e9), pts, Style::Line)
        })
        .collect();
    let png = dir.join("wall_pressure.png");
    if let Err(e) = line_plot(
        &png,
        "Wall pressure p(r, t)",
        "r (mm)",
        "p_wall (MPa)",
        &series,
    ) {
        eprintln!("warning: could not draw {}: {e}", png.display());
    }
    Ok(())
}

/// `removed.csv`: the solid particles removed by damage (id, position, time, mass, eps_p), so
/// that a user sees the pit; written for every case with a damage model.
fn write_removed(dir: &Path, sim: &Simulation) -> Result<(), RunError> {
    let Some(sd) = sim.setup.solid.as_ref() else {
        return Ok(());
    };
    if sd.damage.model == crate::material::DamageModel::None {
        return Ok(());
    }
    removed_csv(
        &dir.join("removed.csv"),
        &sim.removed,
        "eps_p",
        "solid particles removed by damage; SI units (m, s, kg: axisymmetric ring masses)",
    )
}

/// Writes removed particles as `id,r,z,t,mass,<last>`.
fn removed_csv(
    p: &Path,
    list: &[crate::simulation::RemovedParticle],
    last: &str,
    comment: &str,
) -> Result<(), RunError> {
    let rows: Vec<Vec<f64>> = list
        .iter()
        .map(|r| vec![r.id as f64, r.x.x, r.x.y, r.time, r.mass, r.eps_p])
        .collect();
    write_csv(p, &["id", "r", "z", "t", "mass", last], &[comment], &rows).map_err(io_err(p))
}

/// `spray.csv`: the liquid spray particles removed on leaving the density band
/// (`run.spray_removal`): id, position, time, mass and rho / rho0 at removal.
fn write_spray(dir: &Path, sim: &Simulation) -> Result<(), RunError> {
    if sim.setup.spray_removal <= 0.0 {
        return Ok(());
    }
    removed_csv(
        &dir.join("spray.csv"),
        &sim.spray_removed,
        "rho_ratio",
        "liquid spray particles removed on leaving the density band (run.spray_removal); SI units (m, s, kg: ring masses, per metre of depth in planar cases)",
    )
}

/// Writes one VTU snapshot (position, velocity, density, pressure, kind, id; solids also
/// stress, von Mises, plastic strain, damage) and updates the .pvd series.
pub fn write_snapshot(sim: &Simulation, dir: &Path, pvd: &mut PvdSeries) -> Result<(), RunError> {
    let name = pvd.file_name(pvd.len());
    let path = dir.join(&name);
    let all: Vec<usize> = (0..sim.parts.n_owned).collect();
    write_particles_vtu(sim, &path, &all)?;
    pvd.add(sim.t, &name).map_err(io_err(&pvd.path()))?;
    Ok(())
}

/// A diverged run's evidence: `diagnosis.vtu` with the owned particles within 10 kernel
/// supports of the offending particle, in the state the run stopped in.
fn write_diagnosis(sim: &Simulation, dir: &Path, e: &SimError) -> Result<PathBuf, RunError> {
    let (c, r) = (e.location(), 10.0 * sim.support());
    let near: Vec<usize> = (0..sim.parts.n_owned)
        .filter(|&i| {
            let d = sim.parts.x[i] - c;
            // a NaN position is the offender itself: keep it
            !(d.length() > r)
        })
        .collect();
    let path = dir.join("diagnosis.vtu");
    write_particles_vtu(sim, &path, &near)?;
    Ok(path)
}

/// Writes the particles `idx` (owned indices) to one VTU file.
fn write_particles_vtu(sim: &Simulation, path: &Path, idx: &[usize]) -> Result<(), RunError> {
    let p = &sim.parts;
    let pts: Vec<[f64; 2]> = idx.iter().map(|&i| p.x[i].to_array()).collect();
    let vel: Vec<[f64; 2]> = idx.iter().map(|&i| p.v[i].to_array()).collect();
    let rho: Vec<f64> = idx.iter().map(|&i| p.rho[i]).collect();
    let pres: Vec<f64> = idx.iter().map(|&i| sim.p[i]).collect();
    let kind: Vec<i32> = idx.iter().map(|&i| p.kind[i].code()).collect();
    let id: Vec<u64> = idx.iter().map(|&i| p.id[i] as u64).collect();
    let mut fields = vec![
        Field::new("velocity", FieldData::Vector2(&vel)),
        Field::new("density", FieldData::Scalar(&rho)),
        Field::new("pressure", FieldData::Scalar(&pres)),
        Field::new("kind", FieldData::Int32(&kind)),
        Field::new("id", FieldData::UInt64(&id)),
    ];
    // solid: total stress (rr, zz, rz, tt as a 3x3 tensor), von Mises, plastic strain
    let solid = p.kind[..p.n_owned].iter().any(|k| k.is_solid());
    let (mut stress, mut vm, mut eps, mut dmg) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    if solid {
        for &i in idx {
            let s = if p.kind[i].is_solid() {
                p.stress[i] + crate::material::SymTensor::isotropic(-sim.p[i])
            } else {
                crate::material::SymTensor::default()
            };
            stress.push([s.rr, s.zz, s.rz, s.tt]);
            vm.push(p.stress[i].von_mises());
            eps.push(p.eps_p[i]);
            dmg.push(p.damage[i]);
        }
        fields.push(Field::new("stress", FieldData::Tensor4(&stress)));
        fields.push(Field::new("von_mises", FieldData::Scalar(&vm)));
        fields.push(Field::new("eps_p", FieldData::Scalar(&eps)));
        fields.push(Field::new("damage", FieldData::Scalar(&dmg)));
    }
    write_vtu(path, &pts, &fields).map_err(io_err(path))
}

/// Progress on stderr: an indicatif bar on a terminal, plain status lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    plain: bool,
    end: f64,
    every: f64,
    start: Instant,
    last: Instant,
    last_step: u64,
    /// The run stops at a physical event (the first rebound) before `end`: the ETA is an
    /// upper estimate and says so.
    stops_early: bool,
}

impl Progress {
    fn new(enabled: bool, end: f64, every: f64, stops_early: bool) -> Self {
        let tty = std::io::stderr().is_terminal();
        let bar = (enabled && tty).then(|| {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:30.cyan/blue} {percent:>3}% {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        let now = Instant::now();
        Progress {
            bar,
            plain: enabled && !tty,
            end,
            every,
            start: now,
            last: now,
            last_step: 0,
            stops_early,
        }
    }

    fn message(&self, sim: &Simulation, bubble: Option<&BubbleObserver>) -> String {
        let el = self.start.elapsed().as_secs_f64();
        let frac = (sim.t / self.end).clamp(1e-9, 1.0);
        let eta = el * (1.0 - frac) / frac;
        let rate = sim.step as f64 / el.max(1e-9);
        // steps per second to three figures for slow runs too (1.6, not 2)
        let decimals = if rate < 10.0 { 1 } else { 0 };
        let until = if self.stops_early {
            format!(
                "(to t = {:.3e} s; it stops at the first rebound, likely sooner)",
                self.end
            )
        } else {
            format!("(to t = {:.3e} s)", self.end)
        };
        let r = bubble
            .and_then(|b| b.history.last())
            .map(|&(_, r)| format!(", R/R0 {:.3}", r / bubble.map_or(1.0, |b| b.r0)))
            .unwrap_or_default();
        format!(
            "t = {:.4e} s, step {}, dt {:.3e} s, {:.*} steps/s, ETA {:.0} s {}{}",
            sim.t, sim.step, sim.dt, decimals, rate, eta, until, r
        )
    }

    fn update(&mut self, sim: &Simulation, bubble: Option<&BubbleObserver>) {
        if let Some(b) = &self.bar {
            if sim.step.is_multiple_of(10) {
                b.set_position((1000.0 * sim.t / self.end).min(1000.0) as u64);
                b.set_message(self.message(sim, bubble));
            }
        } else if self.plain
            && self.last.elapsed().as_secs_f64() >= self.every
            && sim.step > self.last_step
        {
            eprintln!("status: {}", self.message(sim, bubble));
            self.last = Instant::now();
            self.last_step = sim.step;
        }
    }

    fn finish(&mut self, sim: &Simulation) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        if self.plain || self.bar.is_some() {
            eprintln!(
                "done: {} steps to t = {:.4e} s in {:.1} s",
                sim.step,
                sim.t,
                self.start.elapsed().as_secs_f64()
            );
        }
    }
}
