//! Repeated impact loads (issue 4): one record per impact (pulse + relaxation) of a case with
//! `[pulses]` (boundary::pulses), written as `impacts.csv`
//! (`impact,x,p_max,delta_max_eps_p,mass_loss`), `relaxation.csv` (when each impact started
//! and ended, the energy ratio reached, whether the bar was met), and the plots
//! `impacts_mass_loss.png` (cumulative mass loss against impacts) and `impacts_eps_p.png`
//! (max eps_p against impacts).
//!
//! max eps_p is the largest equivalent plastic strain of the specimen (`solid` particles),
//! counting the particles already removed by damage (eps_p only grows, so it is the running
//! maximum); delta_max_eps_p of impact k is its increase over impact k. Decaying increments
//! at one spot mean shakedown (isotropic hardening makes the repeated load elastic). Once
//! particles fail (removed at eps_p ~ eps_f) the running maximum stops growing and the
//! increments read 0; relaxation.csv also gives the maximum over the remaining particles.
//!
//! The pulse acts on the current surface: after a pit has opened its bottom and walls carry
//! the pressure of the later pulses (along their normals), the assumption that each impact
//! loads the eroded surface with the same Gaussian footprint in x.

use crate::case::Case;
use crate::output::{line_plot, write_csv, Series, Style};
use crate::particles::Kind;
use crate::run::{io_err, run_case_observed, RunError, RunOptions, RunResult};
use crate::simulation::Simulation;
use std::path::Path;

/// One completed impact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactRecord {
    /// 1-based impact number.
    pub impact: usize,
    /// Pulse position x (or r), m.
    pub x: f64,
    /// Pulse peak pressure, Pa.
    pub p_max: f64,
    /// Max eps_p of the specimen after this impact, removed particles included.
    pub max_eps_p: f64,
    /// Max eps_p of the particles still in the specimen after this impact.
    pub max_eps_p_remaining: f64,
    /// Its increase over this impact.
    pub delta_max_eps_p: f64,
    /// Cumulative removed mass after this impact, kg.
    pub mass_loss: f64,
    /// Start of the pulse, s.
    pub t_start: f64,
    /// End of the relaxation, s.
    pub t_end: f64,
    /// Kinetic / elastic energy at the end of the relaxation.
    pub energy_ratio: f64,
    /// Elastic strain energy at the end of the relaxation, J.
    pub elastic: f64,
    /// The relaxation met the energy bar.
    pub relaxed: bool,
}

/// Largest eps_p of the particles still in the specimen.
pub fn max_plastic_strain_remaining(sim: &Simulation) -> f64 {
    let p = &sim.parts;
    (0..p.n_owned)
        .filter(|&i| p.kind[i] == Kind::Solid)
        .map(|i| p.eps_p[i])
        .fold(0.0, f64::max)
}

/// Largest eps_p of the specimen, the removed particles included.
pub fn max_plastic_strain(sim: &Simulation) -> f64 {
    let live = max_plastic_strain_remaining(sim);
    sim.removed.iter().map(|r| r.eps_p).fold(live, f64::max)
}

/// The records of the completed impacts of a simulation's pulse train (empty without one);
/// delta_max_eps_p from consecutive maxima.
pub fn impact_records(sim: &Simulation) -> Vec<ImpactRecord> {
    let Some(train) = sim.pulses.as_ref() else {
        return Vec::new();
    };
    let mut prev = 0.0;
    train
        .log
        .iter()
        .zip(&train.impacts)
        .enumerate()
        .map(|(k, (log, imp))| {
            let r = ImpactRecord {
                impact: k + 1,
                x: imp.x,
                p_max: imp.p_max,
                max_eps_p: log.max_eps_p,
                max_eps_p_remaining: log.max_eps_p_remaining,
                delta_max_eps_p: log.max_eps_p - prev,
                mass_loss: log.mass_loss,
                t_start: log.t_start,
                t_end: log.t_end,
                energy_ratio: log.energy_ratio,
                elastic: log.elastic,
                relaxed: log.relaxed,
            };
            prev = log.max_eps_p;
            r
        })
        .collect()
}

/// Runs a case with `[pulses]` until every pulse has been applied and relaxed (the run loop
/// stops there; `run.end_time` is a cap), and writes the per-impact files and metrics.
pub fn run_impacts(case: &Case, opts: &RunOptions) -> Result<RunResult, RunError> {
    let mut res = run_case_observed(case, opts, &mut |_| false)?;
    finish_impacts(case, opts, &mut res)?;
    Ok(res)
}

/// Runs a `[relaxation]` case (the solid damped from its initial state until it is at rest;
/// boundary::pulses::PulseTrain::relaxation_only) and adds its record.
pub fn run_relaxation(case: &Case, opts: &RunOptions) -> Result<RunResult, RunError> {
    let mut res = run_case_observed(case, opts, &mut |_| false)?;
    finish_relaxation(opts, &mut res)?;
    Ok(res)
}

/// Summary metrics and relaxation.csv (one row) of a finished `[relaxation]` run (also after
/// `--resume`): `relaxation_completed`, `relaxed` (the bar was met), `relax_time` (s),
/// `relax_energy_ratio` (KE / E_el at the end), `relax_elastic_energy` (J).
pub fn finish_relaxation(opts: &RunOptions, res: &mut RunResult) -> Result<(), RunError> {
    let records = impact_records(&res.sim);
    let s = &mut res.summary;
    s.set_value("relaxation_completed", !records.is_empty());
    if let Some(r) = records.first() {
        s.set_value("relaxed", r.relaxed);
        s.set("relax_time", r.t_end - r.t_start);
        s.set("relax_energy_ratio", r.energy_ratio);
        s.set("relax_elastic_energy", r.elastic);
    } else {
        s.note("the relaxation did not end before run.end_time");
    }
    if let Some(dir) = &opts.out {
        write_relaxation(dir, &records)?;
    }
    Ok(())
}

/// Summary metrics and files (impacts.csv, relaxation.csv, plots) of a finished impacts run
/// (also after `--resume`: the record is part of the simulation state).
pub fn finish_impacts(case: &Case, opts: &RunOptions, res: &mut RunResult) -> Result<(), RunError> {
    let records = impact_records(&res.sim);
    let axi = case.geometry.is_axisymmetric();
    let requested = case.pulses.map_or(0, |p| p.count as usize);
    let s = &mut res.summary;
    s.set("impacts_requested", requested as f64);
    s.set("impacts_completed", records.len() as f64);
    s.set_value("impacts_all_relaxed", records.iter().all(|r| r.relaxed));
    s.set("max_eps_p_all", records.last().map_or(0.0, |r| r.max_eps_p));
    let first_loss = records.iter().find(|r| r.mass_loss > 0.0);
    s.set(
        "first_removal_impact",
        first_loss.map_or(f64::NAN, |r| r.impact as f64),
    );
    s.set_value(
        "delta_max_eps_p",
        records
            .iter()
            .map(|r| r.delta_max_eps_p)
            .collect::<Vec<f64>>(),
    );
    if records.len() < requested {
        s.note(format!(
            "only {} of {} impacts completed before run.end_time",
            records.len(),
            requested
        ));
    }
    if let Some(dir) = &opts.out {
        write_impacts(dir, &records, axi)?;
    }
    Ok(())
}

/// impacts.csv, relaxation.csv and the two plots.
fn write_impacts(dir: &Path, recs: &[ImpactRecord], axi: bool) -> Result<(), RunError> {
    let mass_unit = if axi {
        "kg (axisymmetric: whole rings)"
    } else {
        "kg per m of depth (planar)"
    };
    let p = dir.join("impacts.csv");
    let rows: Vec<Vec<f64>> = recs
        .iter()
        .map(|r| {
            vec![
                r.impact as f64,
                r.x,
                r.p_max,
                r.delta_max_eps_p,
                r.mass_loss,
            ]
        })
        .collect();
    let comment = format!(
        "one row per impact (pulse + relaxation): pulse position x (or r) m, peak pressure Pa, increase of the specimen's max equivalent plastic strain over the impact (removed particles included), cumulative removed mass {mass_unit}"
    );
    write_csv(
        &p,
        &["impact", "x", "p_max", "delta_max_eps_p", "mass_loss"],
        &[comment.as_str()],
        &rows,
    )
    .map_err(io_err(&p))?;
    write_relaxation(dir, recs)?;
    let (scale, unit) = if axi {
        (1e9, "mass loss (ug)")
    } else {
        (1e6, "mass loss (mg per m of depth)")
    };
    let loss: Vec<(f64, f64)> = std::iter::once((0.0, 0.0))
        .chain(recs.iter().map(|r| (r.impact as f64, r.mass_loss * scale)))
        .collect();
    let png = dir.join("impacts_mass_loss.png");
    if let Err(e) = line_plot(
        &png,
        "Cumulative mass loss against impacts",
        "impacts",
        unit,
        &[Series::new("SPH", loss, Style::Line)],
    ) {
        eprintln!("warning: could not draw {}: {e}", png.display());
    }
    let eps: Vec<(f64, f64)> = std::iter::once((0.0, 0.0))
        .chain(recs.iter().map(|r| (r.impact as f64, r.max_eps_p)))
        .collect();
    let png = dir.join("impacts_eps_p.png");
    if let Err(e) = line_plot(
        &png,
        "Max equivalent plastic strain against impacts",
        "impacts",
        "max eps_p",
        &[Series::new("SPH", eps, Style::Line)],
    ) {
        eprintln!("warning: could not draw {}: {e}", png.display());
    }
    Ok(())
}

/// relaxation.csv: one row per impact (or the one relaxation of a `[relaxation]` run).
fn write_relaxation(dir: &Path, recs: &[ImpactRecord]) -> Result<(), RunError> {
    let p = dir.join("relaxation.csv");
    let rows: Vec<Vec<f64>> = recs
        .iter()
        .map(|r| {
            vec![
                r.impact as f64,
                r.t_start,
                r.t_end,
                r.energy_ratio,
                r.elastic,
                r.relaxed as u8 as f64,
                r.max_eps_p,
                r.max_eps_p_remaining,
            ]
        })
        .collect();
    write_csv(
        &p,
        &["impact", "t_start", "t_end", "energy_ratio", "elastic_energy", "relaxed", "max_eps_p", "max_eps_p_remaining"],
        &["impact start and end of its relaxation (s), kinetic / elastic strain energy of the solid at the end, the elastic strain energy at the end (J; axisymmetric: whole body, planar: per m of depth), relaxed = 1 when the energy bar was met (0: ended by relax_max), max eps_p after the impact (removed particles included) and of the particles still in the specimen"],
        &rows,
    )
    .map_err(io_err(&p))?;
    Ok(())
}
