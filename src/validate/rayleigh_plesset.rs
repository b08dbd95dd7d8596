//! `cavisph validate rayleigh-plesset`: the clean vacuum-bubble collapse (liquid at rest with
//! p = p_inf (1 - R0/r), rigid wall at 7 R0) against the converged 1-D spherical compressible
//! solution of the same problem (THE reference), with Gilmore, Keller–Miksis and
//! Rayleigh–Plesset as model comparisons.

use super::{radius_curve, write_radius_plot};
use crate::case::{Case, CaseError};
use crate::output::{Style, Summary};
use crate::reference::bubble_odes::{integrate_bubble, time_to_radius, BubbleHistory, BubbleModel};
use crate::reference::spherical1d::{converged_reference, Spherical1dSolution};
use crate::run::{io_err, run_case, RunError, RunOptions};
use crate::scene::{InitialPressure, Shape};
use std::path::Path;

/// The clean case text (cases/bubble_clean.toml), built in.
pub const CLEAN_CASE: &str = include_str!("../../cases/bubble_clean.toml");

/// Pass bounds per resolution: (|t_02_error|, radius_rms_error). Fine is held to medium's.
pub fn bounds(resolution: &str) -> (f64, f64) {
    match resolution {
        "coarse" => (0.06, 0.04),
        _ => (0.03, 0.02),
    }
}

/// The clean case scaled to bubble radius r0 and driving pressure p_inf (domain 7 R0, the
/// same R0/dx per resolution, probes at 1.5, 3.5 and 6 R0).
pub fn clean_case(r0: f64, p_inf: f64) -> Result<Case, CaseError> {
    if !(r0 > 0.0 && r0.is_finite()) {
        return Err(CaseError::Invalid {
            key: "--radius".into(),
            value: r0.to_string(),
            reason: "must be a positive length in m".into(),
        });
    }
    if !(p_inf > 0.0 && p_inf.is_finite()) {
        return Err(CaseError::Invalid {
            key: "--pressure".into(),
            value: p_inf.to_string(),
            reason: "must be a positive pressure in Pa".into(),
        });
    }
    let mut case = Case::from_toml(CLEAN_CASE, "cases/bubble_clean.toml (built in)")?;
    let base_r0 = case.bubble[0].radius;
    let k = r0 / base_r0;
    for dx in case.resolution.dx.values_mut() {
        *dx *= k;
    }
    case.bubble[0].radius = r0;
    for set in &mut case.particles {
        match &mut set.shape {
            None => {}
            Some(Shape::Disc { radius, .. }) => *radius *= k,
            Some(Shape::Annulus {
                r_inner, r_outer, ..
            }) => {
                *r_inner *= k;
                *r_outer *= k;
            }
            Some(Shape::Rectangle { .. }) => {}
        }
        set.pressure = InitialPressure::BubbleField {
            p_inf,
            center: [0.0, 0.0],
            radius: r0,
        };
    }
    for p in &mut case.observe.probes {
        p[0] *= k;
    }
    let t_rayleigh = 0.915 * r0 * (case.fluid.rho0 / p_inf).sqrt();
    case.run.end_time = 2.0 * t_rayleigh;
    case.validate()?;
    Ok(case)
}

/// Zero of a least-squares line fitted to R^(5/2) against t over R in [0.2, 0.4] R0 (the
/// late-collapse law R ~ (t_c - t)^(2/5) of Rayleigh collapse), s.
pub fn extrapolated_collapse_time(history: &[(f64, f64)], r0: f64) -> f64 {
    let pts: Vec<(f64, f64)> = history
        .iter()
        .take_while(|h| h.1 >= 0.2 * r0 || h.0 <= 0.0)
        .filter(|h| h.1 >= 0.2 * r0 && h.1 <= 0.4 * r0)
        .map(|&(t, r)| (t, (r / r0).powf(2.5)))
        .collect();
    if pts.len() < 3 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let (st, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mt, my) = (st / n, sy / n);
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + (p.0 - mt) * (p.1 - my), a.1 + (p.0 - mt).powi(2))
    });
    let slope = sxy / sxx;
    mt - my / slope
}

/// Linear interpolation of a sampled curve at t (clamped at the ends).
fn interp(t: &[f64], y: &[f64], at: f64) -> f64 {
    match t.iter().position(|&ti| ti >= at) {
        None => *y.last().unwrap_or(&f64::NAN),
        Some(0) => y[0],
        Some(i) => y[i - 1] + (y[i] - y[i - 1]) * (at - t[i - 1]) / (t[i] - t[i - 1]),
    }
}

/// RMS of (R_sph - R_ref)/R0 on 400 uniform times in [0, t_ref(0.2 R0)], no time shift.
pub fn radius_rms_error(history: &[(f64, f64)], reference: &Spherical1dSolution, r0: f64) -> f64 {
    let t_end = reference.time_to_radius(0.2).unwrap_or(f64::NAN);
    let (ts, rs): (Vec<f64>, Vec<f64>) = history.iter().copied().unzip();
    let n = 400;
    let sum: f64 = (0..n)
        .map(|i| {
            let t = t_end * i as f64 / (n - 1) as f64;
            let d = (interp(&ts, &rs, t) - interp(&reference.step_t, &reference.step_r, t)) / r0;
            d * d
        })
        .sum();
    (sum / n as f64).sqrt()
}

/// Runs the validation for a comma-separated list of resolutions; returns whether all passed.
pub fn run(
    resolutions: &str,
    r0: f64,
    p_inf: f64,
    out: &Path,
    threads: usize,
) -> Result<bool, RunError> {
    let case = clean_case(r0, p_inf)?;
    let names: Vec<String> = resolutions
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    for n in &names {
        case.dx(Some(n))?;
    }
    let tait = case.tait();
    eprintln!("computing the 1-D reference (three meshes) ...");
    let cfg = super::spherical_equivalent(&case).expect("the clean case has a 1-D equivalent");
    let (reference, conv) = converged_reference(&cfg);
    let t02_ref = reference.time_to_radius(0.2).unwrap_or(f64::NAN);
    let models: Vec<(&str, BubbleHistory)> = vec![
        (
            "gilmore",
            integrate_bubble(BubbleModel::Gilmore, &tait, r0, p_inf, 0.02),
        ),
        (
            "km",
            integrate_bubble(
                BubbleModel::KellerMiksis { c: tait.c0 },
                &tait,
                r0,
                p_inf,
                0.02,
            ),
        ),
        (
            "rp",
            integrate_bubble(BubbleModel::RayleighPlesset, &tait, r0, p_inf, 0.02),
        ),
    ];
    let mut all_passed = true;
    let mut combined = Summary::new("rayleigh-plesset");
    let mut errors = Vec::new();
    for name in &names {
        let dir = if names.len() > 1 {
            out.join(name)
        } else {
            out.to_path_buf()
        };
        let opts = RunOptions {
            out: Some(dir.clone()),
            threads,
            resolution: Some(name.clone()),
            end_time: None,
            progress: true,
        };
        let res = run_case(&case, &opts)?;
        let b = res.bubble.as_ref().expect("the clean case has a bubble");
        let mut s = res.summary.clone();
        s.name = "rayleigh-plesset".into();
        let t02 = b.time_to(0.2).unwrap_or(f64::NAN);
        let err = t02 / t02_ref - 1.0;
        let rms = radius_rms_error(&b.history, &reference, r0);
        s.set("t_02", t02);
        s.set("t_02_reference", t02_ref);
        s.set("t_02_error", err);
        s.set("t_01", b.time_to(0.1).unwrap_or(f64::NAN));
        s.set(
            "t_01_reference",
            reference.time_to_radius(0.1).unwrap_or(f64::NAN),
        );
        s.set("t_c_extrap", extrapolated_collapse_time(&b.history, r0));
        s.set(
            "t_c_extrap_reference",
            extrapolated_collapse_time(
                &reference
                    .step_t
                    .iter()
                    .copied()
                    .zip(reference.step_r.iter().copied())
                    .collect::<Vec<_>>(),
                r0,
            ),
        );
        for (m, h) in &models {
            s.set(
                format!("t_02_{m}"),
                time_to_radius(h, 0.2 * r0).unwrap_or(f64::NAN),
            );
        }
        s.set("radius_rms_error", rms);
        s.set_value("reference_1d_t_02_meshes", conv.t_02.to_vec());
        s.set("reference_1d_rel_diff_02", conv.rel_diff_02[1]);
        s.set("r0", r0);
        s.set("p_inf", p_inf);
        let (eb, rb) = bounds(name);
        let passed = err.abs() <= eb && rms <= rb;
        s.passed = Some(passed);
        s.note(format!(
            "bounds at {name}: |t_02_error| <= {eb}, radius_rms_error <= {rb}"
        ));
        all_passed &= passed;
        errors.push((name.clone(), err.abs(), rms, res.sim.setup.dx));
        let p = dir.join("summary.json");
        s.write(&p).map_err(io_err(&p))?;
        plot_radius(&dir, r0, &b.history, &reference, &models);
        eprintln!("{name}: t_02 = {:.2} ns (reference {:.2} ns, error {:+.2} %), RMS {:.2} %, {} particles, {:.1} s", t02 * 1e9, t02_ref * 1e9, 100.0 * err, 100.0 * rms, res.particles, res.wall_seconds);
        combined.set(format!("t_02_error_{name}"), err);
        combined.set(format!("radius_rms_error_{name}"), rms);
        combined.set(format!("particles_{name}"), res.particles as f64);
    }
    if names.len() > 1 {
        for w in errors.windows(2) {
            let order = (w[0].1 / w[1].1).ln() / (w[0].3 / w[1].3).ln();
            let order_rms = (w[0].2 / w[1].2).ln() / (w[0].3 / w[1].3).ln();
            combined.set(format!("observed_order_t_02_{}_{}", w[0].0, w[1].0), order);
            combined.set(
                format!("observed_order_rms_{}_{}", w[0].0, w[1].0),
                order_rms,
            );
            all_passed &= w[1].1 < w[0].1 && w[1].2 < w[0].2;
        }
        combined.note("passed also requires both errors to decrease with each refinement");
        combined.passed = Some(all_passed);
        let p = out.join("summary.json");
        combined.write(&p).map_err(io_err(&p))?;
    }
    Ok(all_passed)
}

fn plot_radius(
    dir: &Path,
    r0: f64,
    sph: &[(f64, f64)],
    reference: &Spherical1dSolution,
    models: &[(&str, BubbleHistory)],
) {
    let (ts, rs): (Vec<f64>, Vec<f64>) = sph.iter().copied().unzip();
    let mut series = vec![
        radius_curve("SPH", &ts, &rs, r0, 0.0, Style::Line),
        radius_curve(
            "1-D compressible",
            &reference.t,
            &reference.r,
            r0,
            0.0,
            Style::Dashed,
        ),
    ];
    for (m, h) in models {
        let label = match *m {
            "gilmore" => "Gilmore",
            "km" => "Keller-Miksis",
            _ => "Rayleigh-Plesset",
        };
        series.push(radius_curve(label, &h.t, &h.r, r0, 0.0, Style::Dashed));
    }
    write_radius_plot(
        &dir.join("radius.png"),
        "Clean vacuum-bubble collapse",
        &series,
    );
}
