//! `cavisph validate indentation`: the seed's Gaussian indentation (Fig. 3-4) of an A-2205
//! block, SPH against the CalculiX FEM solution of the same problem (reference/calculix.rs).
//!
//! SPH: cases/indentation.toml with the schedule of issue 3 in units of tau = H/c_L: loading
//! 20 tau (times `--load-factor`), hold 10 tau, stresses averaged over the last 2 tau of the
//! hold; plastic variant: release over 10 tau (layer stress ramped off, then removed) with
//! mass-proportional damping, relaxation 20 tau, released stresses averaged over the last
//! 2 tau. Values are Shepard-interpolated on the line z = -0.12 mm of the reference
//! configuration (observe::solid::LineSampler) at 201 radii in [0, 1 mm].
//! FEM: the same geometry, elastic constants and Johnson–Cook hardening (rate and thermal
//! terms off in both codes), u_z(r) = -d exp(-r^2/(2 s^2)) prescribed on z = 0, u_r free.

use crate::case::{Case, CaseError};
use crate::observe::solid::{solid_energy, LineSampler};
use crate::output::{line_plot, Series, Style, Summary};
use crate::reference::calculix::{
    find_ccx, jc_hardening_table, run_indentation, FemError, IndentDeck, PRODUCTION_ELEMENT_SIZE,
};
use crate::reference::profile::{profile_errors, LineProfile, ProfileErrors};
use crate::run::{io_err, run_case_observed, RunError, RunOptions};
use crate::simulation::Simulation;
use std::path::{Path, PathBuf};

/// The indentation case text (cases/indentation.toml), built in.
pub const INDENT_CASE: &str = include_str!("../../cases/indentation.toml");

/// Depth of the comparison line below the surface, m.
pub const LINE_DEPTH: f64 = 0.12e-3;
/// Outer radius of the comparison line, m.
pub const LINE_R_MAX: f64 = 1.0e-3;
/// Points on the comparison line.
pub const LINE_POINTS: usize = 201;

/// Elastic or elastic–plastic solid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// Purely elastic (no yield), no release.
    Elastic,
    /// Johnson–Cook hardening, with the release.
    Plastic,
}

/// What the validation runs.
#[derive(Clone, Debug)]
pub struct IndentOptions {
    /// Elastic or plastic.
    pub variant: Variant,
    /// coarse, medium or fine.
    pub resolution: String,
    /// Indent radius a, m.
    pub radius: f64,
    /// Indent depth d, m.
    pub depth: f64,
    /// Loading time in units of 20 H/c_L (1 = the minimum; 2 halves V).
    pub load_factor: f64,
    /// Output directory.
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
}

/// Pass bound on every component's error: (elastic, plastic) at coarse / medium and finer.
pub fn bound(variant: Variant, resolution: &str) -> f64 {
    match (variant, resolution) {
        (Variant::Elastic, "coarse") => 0.10,
        (Variant::Plastic, "coarse") => 0.15,
        (Variant::Elastic, _) => 0.05,
        (Variant::Plastic, _) => 0.10,
    }
}

/// The schedule's times, s: (tau = H/c_L, t_load, t_hold, t_release, end).
fn schedule(case: &Case, opts: &IndentOptions, c_l: f64) -> (f64, f64, f64, f64, f64) {
    let tau = block_height(case) / c_l;
    let t_load = 20.0 * tau * opts.load_factor;
    let t_hold = 10.0 * tau;
    match opts.variant {
        Variant::Elastic => (tau, t_load, t_hold, 0.0, t_load + t_hold),
        Variant::Plastic => (
            tau,
            t_load,
            t_hold,
            10.0 * tau,
            t_load + t_hold + 10.0 * tau + 20.0 * tau,
        ),
    }
}

fn block_height(case: &Case) -> f64 {
    case.particles
        .iter()
        .filter(|s| s.kind == crate::particles::Kind::Solid)
        .filter_map(|s| s.shape.map(|sh| sh.bounds()))
        .map(|(lo, hi)| hi.y - lo.y)
        .fold(0.0, f64::max)
}

fn block_radius(case: &Case) -> f64 {
    case.particles
        .iter()
        .filter(|s| s.kind == crate::particles::Kind::Solid)
        .filter_map(|s| s.shape.map(|sh| sh.bounds().1.x))
        .fold(0.0, f64::max)
}

/// The indentation case for these options (validated).
pub fn indentation_case(opts: &IndentOptions) -> Result<Case, CaseError> {
    let bad = |key: &str, v: f64, why: &str| CaseError::Invalid {
        key: key.into(),
        value: v.to_string(),
        reason: why.into(),
    };
    if !(opts.radius > 0.0 && opts.radius.is_finite()) {
        return Err(bad(
            "--radius",
            opts.radius,
            "must be a positive length in m",
        ));
    }
    if !(opts.depth > 0.0 && opts.depth.is_finite()) {
        return Err(bad("--depth", opts.depth, "must be a positive length in m"));
    }
    if !(opts.load_factor >= 1.0 && opts.load_factor.is_finite()) {
        return Err(bad(
            "--load-factor",
            opts.load_factor,
            "must be >= 1 (the loading lasts at least 20 H/c_L)",
        ));
    }
    let mut case = Case::from_toml(INDENT_CASE, "cases/indentation.toml (built in)")?;
    let c_l = case
        .solid
        .as_ref()
        .map(|s| s.resolve_material())
        .transpose()?
        .map_or(5666.0, |m| m.longitudinal_speed());
    let (_, t_load, t_hold, t_release, end) = schedule(&case, opts, c_l);
    if let Some(sd) = case.solid.as_mut() {
        sd.plasticity = opts.variant == Variant::Plastic;
    }
    if let Some(ind) = case.indenter.as_mut() {
        ind.radius = opts.radius;
        ind.depth = opts.depth;
        ind.t_load = t_load;
        ind.t_hold = t_hold;
        ind.t_release = t_release;
    }
    case.run.end_time = end;
    case.validate()?;
    Ok(case)
}

/// What the validation measured.
#[derive(Clone, Debug)]
pub struct IndentReport {
    /// Every bound met.
    pub passed: bool,
    /// The bound on every component's error.
    pub bound: f64,
    /// Errors at the end of the hold.
    pub loaded: ProfileErrors,
    /// Kinetic over elastic energy of the specimen in the loaded sampling window.
    pub loaded_energy_ratio: f64,
    /// Errors after the release (plastic variant).
    pub released: Option<ProfileErrors>,
    /// Kinetic over elastic energy in the released sampling window.
    pub released_energy_ratio: Option<f64>,
    /// Particles of the SPH run.
    pub particles: usize,
}

/// Runs the validation; returns what it measured (`passed`: every bound met).
pub fn run(opts: &IndentOptions) -> anyhow::Result<IndentReport> {
    let case = indentation_case(opts)?;
    if find_ccx().is_none() {
        return Err(FemError::CcxMissing.into());
    }
    let material = case
        .solid
        .as_ref()
        .expect("the indentation case has a solid")
        .resolve_material()?;
    let c_l = material.longitudinal_speed();
    let (tau, t_load, t_hold, t_release, end) = schedule(&case, opts, c_l);
    let name = format!(
        "{}-{}",
        match opts.variant {
            Variant::Elastic => "elastic",
            Variant::Plastic => "plastic",
        },
        opts.resolution
    );
    let dir = opts.out.join(&name);
    std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
    // FEM first: seconds, and a failing ccx stops the validation before the SPH run
    let hardening = match (opts.variant, material.strength.johnson_cook()) {
        (Variant::Plastic, Some(jc)) => Some(jc_hardening_table(jc.a, jc.b, jc.n, 64, 1e-6, 0.5)),
        _ => None,
    };
    let deck = IndentDeck {
        block_radius: block_radius(&case),
        block_height: block_height(&case),
        indent_radius: opts.radius,
        depth: opts.depth,
        young: material.young,
        poisson: material.poisson,
        hardening,
        release: opts.variant == Variant::Plastic,
        element_size: PRODUCTION_ELEMENT_SIZE,
    };
    eprintln!(
        "FEM: CalculiX, element size {:.1} um under the indent",
        deck.element_size * 1e6
    );
    let fem = run_indentation(&deck, &dir.join("fem"))?;
    eprintln!(
        "FEM: {} nodes, {} elements, {:.1} s",
        fem.nodes, fem.elements, fem.wall_seconds
    );
    let r = LineProfile::uniform_r(LINE_R_MAX, LINE_POINTS);
    let fem_loaded = fem.loaded.sample_line(-LINE_DEPTH, &r);
    let fem_released = fem
        .released
        .as_ref()
        .map(|f| f.sample_line(-LINE_DEPTH, &r));
    // SPH, sampling in the two windows
    let loaded_window = (t_load + t_hold - 2.0 * tau, t_load + t_hold);
    let released_window = (end - 2.0 * tau, end);
    let mut sampler: Option<LineSampler> = None;
    let mut released_sampler: Option<LineSampler> = None;
    let mut energy = [(0.0, 0.0); 2];
    let mut observer = |sim: &Simulation| -> bool {
        let s = sampler.get_or_insert_with(|| LineSampler::new(sim, -LINE_DEPTH, r.clone()));
        if sim.t >= loaded_window.0 && sim.t < loaded_window.1 {
            s.accumulate(sim);
            let e = solid_energy(sim);
            energy[0].0 += e.kinetic;
            energy[0].1 += e.elastic;
        }
        if t_release > 0.0 && sim.t >= released_window.0 {
            let base = sampler.as_ref().expect("built above");
            let rs = released_sampler.get_or_insert_with(|| {
                let mut c = base.clone();
                c.reset();
                c
            });
            rs.accumulate(sim);
            let e = solid_energy(sim);
            energy[1].0 += e.kinetic;
            energy[1].1 += e.elastic;
        }
        false
    };
    let run_opts = RunOptions {
        out: Some(dir.join("sph")),
        threads: opts.threads,
        resolution: Some(opts.resolution.clone()),
        end_time: None,
        progress: true,
    };
    let res = run_case_observed(&case, &run_opts, &mut observer)?;
    let sph_loaded = sampler.as_ref().map(|s| s.profile()).unwrap_or_default();
    let write = |p: &LineProfile, file: &str| -> Result<(), RunError> {
        let path = dir.join(file);
        p.write_csv(&path).map_err(io_err(&path))
    };
    write(&sph_loaded, "profile_sph.csv")?;
    write(&fem_loaded, "profile_fem.csv")?;
    let bnd = bound(opts.variant, &opts.resolution);
    let mut summary = res.summary.clone();
    summary.name = format!("indentation-{name}");
    summary.set("indent_radius", opts.radius);
    summary.set("depth", opts.depth);
    summary.set("tau_h_over_cl", tau);
    summary.set("t_load", t_load);
    summary.set("t_hold", t_hold);
    summary.set("t_release", t_release);
    summary.set("load_factor", opts.load_factor);
    summary.set("fem_nodes", fem.nodes as f64);
    summary.set("fem_elements", fem.elements as f64);
    summary.set("fem_element_size", deck.element_size);
    summary.set("fem_wall_seconds", fem.wall_seconds);
    let e_loaded = profile_errors(&sph_loaded, &fem_loaded);
    let ratio_loaded = energy[0].0 / energy[0].1;
    report(
        &mut summary,
        "",
        &e_loaded,
        &sph_loaded,
        &fem_loaded,
        ratio_loaded,
    );
    let mut passed = e_loaded.worst_component() <= bnd && ratio_loaded <= 0.01;
    let mut released = (None, None);
    plot_profiles(
        &dir.join("profiles.png"),
        "Indentation, end of loading",
        &sph_loaded,
        &fem_loaded,
    );
    if opts.variant == Variant::Plastic {
        let mut series = vec![
            eps_series("FEM, loaded", &fem_loaded, Style::Line, 0),
            eps_series("SPH, loaded", &sph_loaded, Style::Dashed, 0),
        ];
        if let (Some(rs), Some(fr)) = (released_sampler.as_ref(), fem_released.as_ref()) {
            series.push(eps_series("FEM, released", fr, Style::Line, 1));
            series.push(eps_series("SPH, released", &rs.profile(), Style::Dashed, 1));
        }
        let path = dir.join("eps_p.png");
        if let Err(e) = line_plot(
            &path,
            "Equivalent plastic strain",
            "r (mm) on z = -0.12 mm",
            "eps_p",
            &series,
        ) {
            eprintln!("warning: could not draw {}: {e}", path.display());
        }
    }
    if let (Some(rs), Some(fr)) = (released_sampler.as_ref(), fem_released.as_ref()) {
        let sph_rel = rs.profile();
        write(&sph_rel, "profile_sph_released.csv")?;
        write(fr, "profile_fem_released.csv")?;
        let e_rel = profile_errors(&sph_rel, fr);
        let ratio_rel = energy[1].0 / energy[1].1;
        report(&mut summary, "released_", &e_rel, &sph_rel, fr, ratio_rel);
        passed &= e_rel.worst_component() <= bnd && ratio_rel <= 1e-3;
        released = (Some(e_rel), Some(ratio_rel));
        plot_profiles(
            &dir.join("profiles_released.png"),
            "Indentation, after release",
            &sph_rel,
            fr,
        );
    }
    summary.note(format!(
        "bound at {}: every component's RMS error / FEM max von Mises <= {bnd}; kinetic/elastic energy <= 0.01 loaded, <= 1e-3 released",
        opts.resolution
    ));
    summary.passed = Some(passed);
    let p = dir.join("summary.json");
    summary.write(&p).map_err(io_err(&p))?;
    eprintln!(
        "{name}: errors rr {:.2} %, zz {:.2} %, tt {:.2} %, rz {:.2} %, vM {:.2} % (bound {:.0} %), KE/IE {:.2e}; {} particles, {:.1} s; results in {}",
        100.0 * e_loaded.l2_sigma_rr,
        100.0 * e_loaded.l2_sigma_zz,
        100.0 * e_loaded.l2_sigma_tt,
        100.0 * e_loaded.l2_sigma_rz,
        100.0 * e_loaded.l2_von_mises,
        100.0 * bnd,
        ratio_loaded,
        res.particles,
        res.wall_seconds,
        dir.display()
    );
    println!("{}", summary.to_json());
    Ok(IndentReport {
        passed,
        bound: bnd,
        loaded: e_loaded,
        loaded_energy_ratio: ratio_loaded,
        released: released.0,
        released_energy_ratio: released.1,
        particles: res.particles,
    })
}

fn report(
    s: &mut Summary,
    prefix: &str,
    e: &ProfileErrors,
    sph: &LineProfile,
    fem: &LineProfile,
    energy_ratio: f64,
) {
    s.set(format!("{prefix}l2_sigma_rr"), e.l2_sigma_rr);
    s.set(format!("{prefix}l2_sigma_zz"), e.l2_sigma_zz);
    s.set(format!("{prefix}l2_sigma_tt"), e.l2_sigma_tt);
    s.set(format!("{prefix}l2_sigma_rz"), e.l2_sigma_rz);
    s.set(format!("{prefix}l2_von_mises"), e.l2_von_mises);
    s.set(format!("{prefix}l2_eps_p"), e.l2_eps_p.unwrap_or(f64::NAN));
    s.set(format!("{prefix}peak_von_mises_error"), e.peak_von_mises);
    s.set(format!("{prefix}max_von_mises_sph"), sph.max_von_mises());
    s.set(format!("{prefix}max_von_mises_fem"), fem.max_von_mises());
    s.set(format!("{prefix}max_eps_p_sph"), sph.max_eps_p());
    s.set(format!("{prefix}max_eps_p_fem"), fem.max_eps_p());
    s.set(format!("{prefix}energy_ratio"), energy_ratio);
}

fn eps_series(name: &str, p: &LineProfile, style: Style, color: usize) -> Series {
    let pts =
        p.r.iter()
            .zip(&p.eps_p)
            .map(|(&r, &e)| (r * 1e3, e))
            .collect();
    Series::new(name, pts, style).with_color(color)
}

/// Stress components along the line, SPH (dashed) against FEM (solid), like seed Fig. 4.
fn plot_profiles(path: &Path, title: &str, sph: &LineProfile, fem: &LineProfile) {
    type Component = fn(&LineProfile) -> &Vec<f64>;
    let comps: [(&str, Component); 5] = [
        ("sigma_rr", |p| &p.sigma_rr),
        ("sigma_zz", |p| &p.sigma_zz),
        ("sigma_tt", |p| &p.sigma_tt),
        ("sigma_rz", |p| &p.sigma_rz),
        ("von Mises", |p| &p.von_mises),
    ];
    let mut series = Vec::new();
    for (k, (label, get)) in comps.into_iter().enumerate() {
        for (who, p, style) in [("FEM", fem, Style::Line), ("SPH", sph, Style::Dashed)] {
            let pts =
                p.r.iter()
                    .zip(get(p))
                    .map(|(&r, &v)| (r * 1e3, v * 1e-6))
                    .collect();
            series.push(Series::new(format!("{label} {who}"), pts, style).with_color(k));
        }
    }
    if let Err(e) = line_plot(
        path,
        title,
        "r (mm) on z = -0.12 mm",
        "stress (MPa)",
        &series,
    ) {
        eprintln!("warning: could not draw {}: {e}", path.display());
    }
}
