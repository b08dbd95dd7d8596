//! `cavisph validate mass-loss`: the seed's cyclic indentation (Fig. 5-6). The indenter layer
//! of cases/indentation.toml moves down to the depth d and back, cycle after cycle, at the same
//! peak speed V for the indent radii a = 0.1, 0.2, 0.3, 0.4 mm; a solid particle whose plastic
//! strain reaches the fracture strain (0.03 for A-2205, the seed's criterion) is ramped off and
//! removed. Reported: mass loss against time and cycle, the incubation time (first removal),
//! the loss rate (least-squares slope over the last half of the interval between the first
//! removal and the end), the maximum plastic strain, and the mass-conservation error.
//! A radius that does not damage within the run is reported as "no damage" (null incubation
//! and rate) with its maximum plastic strain.

use crate::case::{Case, CaseError};
use crate::material::DamageModel;
use crate::output::{line_plot, write_csv, Series, Style, Summary};
use crate::run::{io_err, run_case_observed, RunOptions};
use crate::simulation::{DamageSpec, KahanSum, Simulation};
use crate::validate::indentation::INDENT_CASE;
use serde_json::Value;
use std::path::PathBuf;

/// The seed's indent radii, m.
pub const RADII: [f64; 4] = [0.1e-3, 0.2e-3, 0.3e-3, 0.4e-3];

/// What the validation runs.
#[derive(Clone, Debug)]
pub struct MassLossOptions {
    /// coarse or medium.
    pub resolution: String,
    /// Down-and-up cycles per radius.
    pub cycles: u32,
    /// Duration of one stroke in units of H/c_L (the same for every radius: the same V).
    pub stroke: f64,
    /// Damage criterion (fracture_strain: the seed's; johnson_cook: triaxiality-aware).
    pub model: DamageModel,
    /// Output directory.
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
}

/// Positions (um) and eps_p of the solid particles near the indent at one time.
type FieldShot = (Vec<[f64; 2]>, Vec<f64>);

/// One radius's history.
#[derive(Clone, Debug, Default)]
pub struct RadiusResult {
    /// Indent radius, m.
    pub radius: f64,
    /// (t, mass loss) samples, s and kg.
    pub history: Vec<(f64, f64)>,
    /// Time of the first removal, s.
    pub incubation: Option<f64>,
    /// Loss rate, kg/s.
    pub rate: Option<f64>,
    /// Largest plastic strain reached in the specimen.
    pub max_eps_p: f64,
    /// Largest |remaining + removed - initial| / initial over the run.
    pub mass_error: f64,
}

/// The cyclic case for one radius.
pub fn cyclic_case(opts: &MassLossOptions, radius: f64) -> Result<Case, CaseError> {
    if opts.cycles == 0 {
        return Err(CaseError::Invalid {
            key: "--cycles".into(),
            value: "0".into(),
            reason: "must be >= 1".into(),
        });
    }
    if !(opts.stroke > 0.0 && opts.stroke.is_finite()) {
        return Err(CaseError::Invalid {
            key: "--stroke".into(),
            value: opts.stroke.to_string(),
            reason: "must be a positive number of H/c_L".into(),
        });
    }
    let mut case = Case::from_toml(INDENT_CASE, "cases/indentation.toml (built in)")?;
    let sd = case
        .solid
        .as_mut()
        .expect("the indentation case has a solid");
    let c_l = sd.resolve_material()?.longitudinal_speed();
    sd.damage = DamageSpec {
        model: opts.model,
        ..DamageSpec::default()
    };
    let tau = 1.0e-3 / c_l;
    let t_stroke = opts.stroke * tau;
    let ind = case
        .indenter
        .as_mut()
        .expect("the indentation case has an indenter");
    ind.radius = radius;
    ind.t_load = t_stroke;
    ind.t_hold = 0.0;
    ind.t_release = 0.0;
    ind.release_damping = 0.0;
    ind.cycles = opts.cycles;
    case.run.end_time = 2.0 * opts.cycles as f64 * t_stroke;
    case.output.snapshot_every = t_stroke;
    case.name = format!("mass_loss_r{}", radius * 1e3);
    case.validate()?;
    Ok(case)
}

/// Least-squares slope of y(t).
fn slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mt, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mt) * (p.1 - my), b + (p.0 - mt).powi(2))
    });
    (den > 0.0).then(|| num / den)
}

fn mass_of(sim: &Simulation) -> f64 {
    let mut k = KahanSum::default();
    for i in 0..sim.parts.n_owned {
        k.add(sim.parts.mass[i]);
    }
    k.value()
}

/// Runs the four radii; returns their results and whether the validation passed.
pub fn run(opts: &MassLossOptions) -> anyhow::Result<(Vec<RadiusResult>, bool)> {
    let cases: Vec<Case> = RADII
        .iter()
        .map(|&a| cyclic_case(opts, a))
        .collect::<Result<_, _>>()?;
    std::fs::create_dir_all(&opts.out).map_err(io_err(&opts.out))?;
    let mut results = Vec::new();
    for (case, &a) in cases.iter().zip(&RADII) {
        eprintln!(
            "mass loss: indent radius {:.1} mm, {} cycles",
            a * 1e3,
            opts.cycles
        );
        let mut r = RadiusResult {
            radius: a,
            ..RadiusResult::default()
        };
        let mut m0 = None;
        let mut last_t = f64::NEG_INFINITY;
        // eps_p field near the indent: before damage (end of the first down stroke, if none
        // yet), at damage initiation (first removal) and after material loss (the end)
        let window = |sim: &Simulation| -> (Vec<[f64; 2]>, Vec<f64>) {
            let p = &sim.parts;
            (0..p.n_owned)
                .filter(|&i| {
                    p.kind[i] == crate::particles::Kind::Solid
                        && p.x[i].x < 2.0 * a
                        && p.x[i].y > -1.5 * a
                })
                .map(|i| ([p.x[i].x * 1e6, p.x[i].y * 1e6], p.eps_p[i]))
                .unzip()
        };
        let t_first_stroke = case.indenter.map_or(0.0, |i| i.t_load);
        let mut shots: Vec<(&str, f64, FieldShot)> = Vec::new();
        let every = case.indenter.map_or(1e-9, |i| i.t_load / 50.0);
        let mut observer = |sim: &Simulation| -> bool {
            let removed = sim.removed_mass();
            let total = mass_of(sim) + removed;
            let m_init = *m0.get_or_insert(total);
            let err = (total - m_init).abs() / m_init;
            r.mass_error = r.mass_error.max(err);
            if r.incubation.is_none() && !sim.removed.is_empty() {
                r.incubation = Some(sim.removed[0].time);
                shots.push(("initiation", sim.t, window(sim)));
            }
            if r.incubation.is_none() && shots.is_empty() && sim.t >= t_first_stroke {
                shots.push(("before_damage", sim.t, window(sim)));
            }
            if sim.t - last_t >= every {
                r.history.push((sim.t, removed));
                last_t = sim.t;
            }
            false
        };
        let run_opts = RunOptions {
            out: Some(opts.out.join(format!("r{:.1}mm", a * 1e3))),
            threads: opts.threads,
            resolution: Some(opts.resolution.clone()),
            end_time: None,
            progress: true,
        };
        let res = run_case_observed(case, &run_opts, &mut observer)?;
        let sim = &res.sim;
        shots.push(("after", sim.t, window(sim)));
        for (label, t, (pts, vals)) in &shots {
            let path = opts
                .out
                .join(format!("eps_p_r{:.1}mm_{label}.png", a * 1e3));
            let title = format!(
                "eps_p, a = {:.1} mm, t = {:.2} us ({label}); r, z in um",
                a * 1e3,
                t * 1e6
            );
            if let Err(e) = crate::output::scatter_field_plot(&path, &title, pts, vals, "eps_p") {
                eprintln!("warning: could not draw {}: {e}", path.display());
            }
        }
        r.history.push((sim.t, sim.removed_mass()));
        r.max_eps_p = (0..sim.parts.n_owned)
            .map(|i| sim.parts.eps_p[i])
            .chain(sim.removed.iter().map(|p| p.eps_p))
            .fold(0.0, f64::max);
        if let Some(t0) = r.incubation {
            let t_mid = t0 + 0.5 * (sim.t - t0);
            let late: Vec<(f64, f64)> =
                r.history.iter().copied().filter(|p| p.0 >= t_mid).collect();
            r.rate = slope(&late);
        }
        eprintln!(
            "  r = {:.1} mm: incubation {}, rate {}, max eps_p {:.4}, mass error {:.1e}",
            a * 1e3,
            r.incubation
                .map_or("none (no damage)".into(), |t| format!("{:.3e} s", t)),
            r.rate.map_or("-".into(), |k| format!("{k:.3e} kg/s")),
            r.max_eps_p,
            r.mass_error
        );
        results.push(r);
    }
    // outputs
    let rows: Vec<Vec<f64>> = results
        .iter()
        .flat_map(|r| r.history.iter().map(move |&(t, m)| vec![r.radius, t, m]))
        .collect();
    let p = opts.out.join("mass_loss.csv");
    write_csv(
        &p,
        &["radius", "t", "mass_loss"],
        &["mass loss of the specimen per full ring (axisymmetric: the whole body of revolution), kg; radius = indent radius, m; t in s"],
        &rows,
    )
    .map_err(io_err(&p))?;
    let t_stroke = cases[0].indenter.map_or(1.0, |i| i.t_load);
    let series_t: Vec<Series> = results
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let pts = r.history.iter().map(|&(t, m)| (t * 1e6, m * 1e9)).collect();
            Series::new(format!("a = {:.1} mm", r.radius * 1e3), pts, Style::Line).with_color(k)
        })
        .collect();
    let series_c: Vec<Series> = results
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let pts = r
                .history
                .iter()
                .map(|&(t, m)| (t / (2.0 * t_stroke), m * 1e9))
                .collect();
            Series::new(format!("a = {:.1} mm", r.radius * 1e3), pts, Style::Line).with_color(k)
        })
        .collect();
    for (file, title, xl, s) in [
        (
            "mass_loss.png",
            "Mass loss, cyclic indentation",
            "t (us)",
            &series_t,
        ),
        (
            "mass_loss_cycles.png",
            "Mass loss per cycle",
            "cycle",
            &series_c,
        ),
    ] {
        let path = opts.out.join(file);
        if let Err(e) = line_plot(&path, title, xl, "mass loss (ug)", s) {
            eprintln!("warning: could not draw {}: {e}", path.display());
        }
    }
    let mut summary = Summary::new("mass-loss");
    let key = |r: &RadiusResult| format!("r{:.1}", r.radius * 1e3);
    let num = |x: Option<f64>| x.map_or(Value::Null, Value::from);
    let mut worst = 0.0f64;
    for r in &results {
        summary.set_value(format!("incubation_time_{}", key(r)), num(r.incubation));
        summary.set_value(format!("mass_loss_rate_{}", key(r)), num(r.rate));
        summary.set(format!("max_eps_p_{}", key(r)), r.max_eps_p);
        summary.set(
            format!("mass_loss_{}", key(r)),
            r.history.last().map_or(0.0, |p| p.1),
        );
        worst = worst.max(r.mass_error);
    }
    summary.set("mass_conservation_error", worst);
    summary.set("cycles", opts.cycles as f64);
    summary.set("stroke_time", t_stroke);
    let damaged: Vec<&RadiusResult> = results.iter().filter(|r| r.incubation.is_some()).collect();
    let incubation_increases = damaged
        .windows(2)
        .all(|w| w[0].incubation < w[1].incubation);
    let rate_increases = damaged.windows(2).all(|w| w[0].rate < w[1].rate);
    let passed = worst <= 1e-12 && incubation_increases && rate_increases;
    summary.set_value("damaged_radii", damaged.len());
    summary.note(format!(
        "passed = mass conservation <= 1e-12 and, among the {} radii that damage, incubation and rate increase with the radius; a radius with null incubation did not damage within {} cycles",
        damaged.len(),
        opts.cycles
    ));
    summary.passed = Some(passed);
    let p = opts.out.join("summary.json");
    summary.write(&p).map_err(io_err(&p))?;
    println!("{}", summary.to_json());
    Ok((results, passed))
}
