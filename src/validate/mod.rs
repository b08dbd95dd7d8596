//! Built-in validations: each builds a case, runs it, computes a reference and writes a report.

pub mod bubble_near_wall;
pub mod indentation;
pub mod mass_loss;
pub mod rayleigh_plesset;
pub mod wave_transmission;

use crate::case::Case;
use crate::output::{line_plot, Series, Style};
use crate::particles::Kind;
use crate::reference::bubble_odes::{integrate_bubble, time_to_radius, BubbleModel};
use crate::reference::spherical1d::{
    converged_reference, Initial, Outer, Spherical1dConfig, Spherical1dSolution,
};
use crate::run::{io_err, run_case, RunError, RunOptions, RunResult};
use crate::scene::{InitialPressure, Shape};
use glam::DVec2;
use std::path::Path;

/// The 1-D spherical problem equivalent to a case with one bubble at the centre of a circular
/// wall or wavemaker shell (same EOS, same initial field, same outer law), or None.
pub fn spherical_equivalent(case: &Case) -> Option<Spherical1dConfig> {
    let bubble = case.bubble.first()?;
    let c = DVec2::from(bubble.center);
    let fluid = case.particles.iter().find(|s| s.kind == Kind::Fluid)?;
    let initial = match fluid.pressure {
        InitialPressure::Uniform { pressure: 0.0 } => Initial::Rest,
        InitialPressure::BubbleField { p_inf, .. } => Initial::IncompressibleField { p_inf },
        _ => return None,
    };
    let (r_outer, outer) = if let Some(w) = case.wavemaker {
        (
            w.radius,
            Outer::Wavemaker {
                p_w: w.pressure,
                t_ramp: w.t_ramp,
            },
        )
    } else {
        let r_inner = case
            .particles
            .iter()
            .find_map(|s| match (s.kind, s.shape) {
                (Kind::Wall, Some(Shape::Annulus { r_inner, .. })) => Some(r_inner),
                _ => None,
            })?;
        (r_inner, Outer::RigidWall)
    };
    let r0 = bubble.radius;
    let p_drive = match (initial, outer) {
        (_, Outer::Wavemaker { p_w, .. }) => p_w,
        (Initial::IncompressibleField { p_inf }, _) => p_inf,
        _ => return None,
    };
    let t_scale = 0.915 * r0 * (case.fluid.rho0 / p_drive.abs().max(1.0)).sqrt();
    let mut cfg = Spherical1dConfig::clean_case();
    cfg.r_bubble = r0;
    cfg.r_outer = r_outer;
    cfg.tait = case.tait();
    cfg.p_min = case.fluid.p_min;
    cfg.initial = initial;
    cfg.outer = outer;
    if matches!(outer, Outer::Wavemaker { .. }) {
        let w = Spherical1dConfig::wavemaker_case();
        cfg.n_cells = w.n_cells;
        cfg.growth = w.growth;
    }
    cfg.t_end = 4.0 * t_scale + 2.0 * r_outer / case.fluid.c0;
    cfg.sample_dt = t_scale / 800.0;
    cfg.probe_radii = case
        .observe
        .probes
        .iter()
        .map(|&p| DVec2::from(p).distance(c))
        .collect();
    Some(cfg)
}

/// Time the incoming front needs from the wavemaker face to the bubble wall at c0 (0 without
/// a wavemaker), s. Used as the common clock origin of SPH and 1-D results.
pub fn front_arrival_time(case: &Case) -> f64 {
    match (case.wavemaker, case.bubble.first()) {
        (Some(w), Some(b)) => {
            (w.radius - DVec2::from(w.center).distance(DVec2::from(b.center)) - b.radius)
                / case.fluid.c0
        }
        _ => 0.0,
    }
}

/// Runs a case; when it asks for `observe.reference_1d`, also solves the 1-D spherical
/// problem and compares t(0.2 R0) from the front's arrival and the probe peaks. Writes
/// summary.json (and radius_vs_reference.png) into the run directory.
pub fn run_with_reference(case: &Case, opts: &RunOptions) -> Result<RunResult, RunError> {
    let res = run_case(case, opts)?;
    with_reference(case, opts, res)
}

/// `cavisph run --resume DIR`: continues the run in DIR from its newest intact checkpoint,
/// then adds the references like `run_with_reference`.
pub fn resume_with_reference(dir: &Path, opts: &RunOptions) -> Result<RunResult, RunError> {
    let (case, res) = crate::run::resume_case(dir, opts)?;
    let opts = RunOptions {
        out: Some(dir.to_path_buf()),
        ..opts.clone()
    };
    with_reference(&case, &opts, res)
}

/// Adds the 1-D reference comparison (when the case asks for it) to a finished run and
/// writes its summary.json.
fn with_reference(
    case: &Case,
    opts: &RunOptions,
    mut res: RunResult,
) -> Result<RunResult, RunError> {
    if case.observe.reference_1d {
        if let (Some(cfg), Some(b)) = (spherical_equivalent(case), res.bubble.as_ref()) {
            let (sol, rep) = converged_reference(&cfg);
            let ta = front_arrival_time(case);
            let s = &mut res.summary;
            s.set("t_arrival", ta);
            let t02 = b.time_to(0.2).unwrap_or(f64::NAN) - ta;
            let t02_ref = sol.time_to_radius(0.2).unwrap_or(f64::NAN) - ta;
            s.set("t_02_from_arrival", t02);
            s.set("t_02_reference_from_arrival", t02_ref);
            s.set("t_02_error", t02 / t02_ref - 1.0);
            s.set("reference_1d_mesh_rel_diff_02", rep.rel_diff_02[1]);
            let p_drive = match cfg.outer {
                Outer::Wavemaker { p_w, .. } => p_w,
                Outer::RigidWall => match cfg.initial {
                    Initial::IncompressibleField { p_inf } => p_inf,
                    Initial::Rest => f64::NAN,
                },
            };
            let rp = integrate_bubble(BubbleModel::RayleighPlesset, &cfg.tait, b.r0, p_drive, 0.02);
            s.set(
                "t_02_rp_from_start",
                time_to_radius(&rp, 0.2 * b.r0).unwrap_or(f64::NAN),
            );
            // peaks over the reference's window (it stops at 0.05 R0, before the collapse's
            // own emitted shock, which the SPH run also records up to the rebound)
            let t_window = sol.t.last().copied().unwrap_or(f64::INFINITY);
            s.set("probe_peak_window_end", t_window);
            let mut worst: f64 = 0.0;
            for (k, peak) in sol.probe_peak.iter().enumerate() {
                let sph = res.probes.peak_until(k, t_window);
                s.set(format!("probe{k}_peak_reference"), peak.1);
                s.set(format!("probe{k}_peak_error"), sph / peak.1 - 1.0);
                worst = worst.max((sph / peak.1 - 1.0).abs());
            }
            s.set("probe_peak_error_max", worst);
            if let Some(dir) = &opts.out {
                plot_against_reference(dir, b.r0, &b.history, &sol, ta, Some((&rp, p_drive)));
                write_probe_reference(dir, &sol);
                plot_probes_against_reference(dir, b.r0, &res.probes, &sol);
            }
        }
    }
    if let Some(dir) = &opts.out {
        let p = dir.join("summary.json");
        res.summary.write(&p).map_err(io_err(&p))?;
    }
    Ok(res)
}

/// An R(t)/R0 curve in ns, shifted in time by `t_shift` (s).
pub fn radius_curve(
    label: impl Into<String>,
    t: &[f64],
    r: &[f64],
    r0: f64,
    t_shift: f64,
    style: Style,
) -> Series {
    Series::new(
        label,
        t.iter()
            .zip(r)
            .map(|(&t, &r)| ((t + t_shift) * 1e9, r / r0))
            .collect(),
        style,
    )
}

/// Writes an R(t)/R0 plot, reporting (not failing on) a drawing error.
pub fn write_radius_plot(path: &std::path::Path, title: &str, series: &[Series]) {
    if let Err(e) = line_plot(path, title, "t (ns)", "R / R0", series) {
        eprintln!("warning: could not draw {}: {e}", path.display());
    }
}

/// R(t)/R0 of SPH against the 1-D reference (and RP, started at the front's arrival).
pub fn plot_against_reference(
    dir: &std::path::Path,
    r0: f64,
    sph: &[(f64, f64)],
    sol: &Spherical1dSolution,
    t_arrival: f64,
    rp: Option<(&crate::reference::bubble_odes::BubbleHistory, f64)>,
) {
    let (ts, rs): (Vec<f64>, Vec<f64>) = sph.iter().copied().unzip();
    let mut series = vec![
        radius_curve("SPH", &ts, &rs, r0, 0.0, Style::Line),
        radius_curve(
            "1-D compressible (same problem)",
            &sol.t,
            &sol.r,
            r0,
            0.0,
            Style::Dashed,
        ),
    ];
    if let Some((h, p)) = rp {
        let label = format!("Rayleigh-Plesset {:.0} MPa from front arrival", p / 1e6);
        series.push(radius_curve(
            label,
            &h.t,
            &h.r,
            r0,
            t_arrival,
            Style::Dashed,
        ));
    }
    write_radius_plot(
        &dir.join("radius_vs_reference.png"),
        "Bubble radius: SPH and references",
        &series,
    );
}

/// `probes_vs_reference.png`: each probe's SPH pressure (line) against the 1-D solution at
/// the same distance from the bubble centre (dashed, same colour), in MPa against ns.
fn plot_probes_against_reference(
    dir: &std::path::Path,
    r0: f64,
    probes: &crate::observe::Probes,
    sol: &Spherical1dSolution,
) {
    let mut series = Vec::new();
    for (k, (r, p_ref)) in sol.probe_radii.iter().zip(&sol.probe_p).enumerate() {
        let at = format!("{:.1} R0", r / r0);
        let sph = probes.curve_ns_mpa(k);
        series.push(Series::new(format!("SPH, {at}"), sph, Style::Line).with_color(k));
        let reference = sol
            .t
            .iter()
            .zip(p_ref)
            .map(|(t, p)| (t * 1e9, p / 1e6))
            .collect();
        series.push(Series::new(format!("1-D, {at}"), reference, Style::Dashed).with_color(k));
    }
    let path = dir.join("probes_vs_reference.png");
    let title = "Probe pressures: SPH and the 1-D solution";
    if let Err(e) = line_plot(&path, title, "t (ns)", "p (MPa)", &series) {
        eprintln!("warning: could not draw {}: {e}", path.display());
    }
}

fn write_probe_reference(dir: &std::path::Path, sol: &Spherical1dSolution) {
    let mut header = vec!["t".to_string()];
    header.extend((0..sol.probe_radii.len()).map(|k| format!("p{k}")));
    let head: Vec<&str> = header.iter().map(String::as_str).collect();
    let rows: Vec<Vec<f64>> = (0..sol.t.len())
        .map(|i| {
            std::iter::once(sol.t[i])
                .chain(sol.probe_p.iter().map(|p| p[i]))
                .collect()
        })
        .collect();
    let p = dir.join("probes_reference_1d.csv");
    if let Err(e) = crate::output::write_csv(&p, &head, &["1-D spherical reference pressures (Pa) at the probes' distances from the bubble centre"], &rows) {
        eprintln!("warning: could not write {}: {e}", p.display());
    }
}
