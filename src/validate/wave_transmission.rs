//! `cavisph validate wave-transmission`: a plane pressure step in water hits a solid
//! half-space at normal incidence (issue 5). Planar geometry, laterally periodic: water
//! y in [0, 1 mm] pushed by a piston at its top (velocity from the Tait Hugoniot of the
//! amplitude, cosine ramp over 20 coarse dx / c0: a shorter ramp leaves a 10 % overshoot
//! ringing on the incident plateau at coarse), the solid below, y in [-4 mm, 0], free at
//! its bottom. R = (p_after - p_incident) / p_incident at a water probe 20 dx above the
//! interface, T = -sigma_zz / p_incident at a solid probe 20 dx below (dx of the coarse
//! resolution: the probes stay at 0.2 mm at every resolution), each averaged over a
//! window that opens one ramp time (plus 5 dx of travel) after the front and closes before the
//! next wave (reflection, piston echo, bottom echo) arrives; c_L from the half-amplitude
//! arrival times at solid probes 20 dx and 20 dx + 1 mm below the interface. References:
//! reference::impedance (linear acoustics and the exact Tait/elastic matching).
//!
//! `--geometry axisymmetric` runs a column on the axis, r < 80 um, inside a free-slip
//! symmetry plane at r = 80 um (`slip_plane_x`: mirror images for liquid and solid alike, so
//! there is no corner where the interface meets a side wall). A first version with an Adami
//! wall around the water and a radial guide (a solid layer with v_r = 0) around the solid
//! measured T = 0.94 instead of 1.94 at coarse: disturbances from that corner focus on the
//! axis, and the wall dragged the water through its artificial viscosity.

use crate::case::{Case, CaseError};
use crate::output::{line_plot, write_csv, Series, Style};
use crate::reference::impedance::{linear, tait_on_elastic};
use crate::run::{io_err, run_case_observed, RunOptions};
use crate::simulation::Simulation;
use glam::DVec2;
use std::path::PathBuf;

/// What the validation runs.
#[derive(Clone, Debug)]
pub struct WaveOptions {
    /// Solid material name.
    pub solid: String,
    /// Incident amplitude, Pa.
    pub amplitude: f64,
    /// coarse (dx = 10 um) or medium (5 um).
    pub resolution: String,
    /// Output directory.
    pub out: PathBuf,
    /// Worker threads.
    pub threads: usize,
    /// Planar (laterally periodic) or axisymmetric (a column on the axis inside a free-slip
    /// symmetry plane `slip_plane_x`).
    pub geometry: crate::geometry::Geometry,
}

/// Result of the validation.
#[derive(Clone, Copy, Debug)]
pub struct WaveReport {
    /// Measured T.
    pub transmission: f64,
    /// Measured R.
    pub reflection: f64,
    /// Reference T (exact impedance matching).
    pub transmission_reference: f64,
    /// Reference R.
    pub reflection_reference: f64,
    /// Measured c_L, m/s.
    pub c_l_measured: f64,
    /// Theoretical c_L, m/s.
    pub c_l_theory: f64,
    /// All within the bounds.
    pub passed: bool,
}

const L_WATER: f64 = 1.0e-3;
const L_SOLID: f64 = 4.0e-3;
const WIDTH: f64 = 80e-6;
const DX_COARSE: f64 = 10e-6;

/// The case text for these options.
pub fn wave_case(opts: &WaveOptions) -> Result<Case, CaseError> {
    if !(opts.amplitude > 0.0 && opts.amplitude.is_finite() && opts.amplitude < 1e9) {
        return Err(CaseError::Invalid {
            key: "--amplitude".into(),
            value: opts.amplitude.to_string(),
            reason: "must be a pressure in (0, 1 GPa) Pa".into(),
        });
    }
    let tait = crate::physics::eos::Tait::default();
    let (_, u_p, _) = tait.hugoniot(opts.amplitude);
    let t_ramp = 20.0 * DX_COARSE / tait.c0;
    let t_end = 3.0 * L_WATER / tait.c0;
    let axi = opts.geometry.is_axisymmetric();
    let (top, lateral) = if axi {
        (format!("slip_plane_x = {:e}", WIDTH), String::new())
    } else {
        (
            String::new(),
            format!("[periodic]\nx = [0.0, {:e}]\n", WIDTH),
        )
    };
    let text = format!(
        r#"
name = "wave_transmission"
description = "plane wave from water into {solid}"
geometry = "{geometry}"
{top}
[resolution]
default = "coarse"
dx = {{ coarse = 10e-6, medium = 5e-6 }}
[run]
end_time = {t_end:e}
[solid]
material = "{solid}"
plasticity = false
[piston]
velocity = [0.0, {vp:e}]
t_ramp = {t_ramp:e}
{lateral}
[[particles]]
name = "water"
kind = "fluid"
shape = {{ type = "rectangle", min = [0.0, 0.0], max = [{w:e}, {lw:e}] }}
[[particles]]
name = "piston"
kind = "piston"
shape = {{ type = "rectangle", min = [0.0, {lw:e}], max = [{wp:e}, {lp:e}] }}
[[particles]]
name = "solid"
kind = "solid"
shape = {{ type = "rectangle", min = [0.0, {ls:e}], max = [{w:e}, 0.0] }}
[output]
snapshot_every = 0.0
"#,
        solid = opts.solid,
        geometry = if axi { "axisymmetric" } else { "planar" },
        wp = WIDTH,
        vp = -u_p,
        w = WIDTH,
        lw = L_WATER,
        lp = L_WATER + 40e-6,
        ls = -L_SOLID,
    );
    Case::from_toml(&text, "wave-transmission (built in)")
}

/// Piston speed behind a Tait shock of amplitude p, m/s.
fn u_p_of(tait: &crate::physics::eos::Tait, p: f64) -> f64 {
    tait.hugoniot(p).1
}

/// Mean of the samples whose time lies in [t0, t1] (NaN if none).
fn window_mean(hist: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let v: Vec<f64> = hist
        .iter()
        .filter(|p| p.0 >= t0 && p.0 <= t1)
        .map(|p| p.1)
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Time at which the signal first crosses `level`, linearly interpolated.
fn crossing(hist: &[(f64, f64)], level: f64) -> Option<f64> {
    hist.windows(2)
        .find(|w| w[0].1 < level && w[1].1 >= level)
        .map(|w| w[0].0 + (level - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
}

/// Runs the validation.
pub fn run(opts: &WaveOptions) -> anyhow::Result<WaveReport> {
    let case = wave_case(opts)?;
    let (_, dx) = case.dx(Some(&opts.resolution))?;
    let mat = case
        .solid
        .as_ref()
        .expect("the case has a solid")
        .resolve_material()?;
    let tait = case.tait();
    let c0 = tait.c0;
    let c_l = mat.longitudinal_speed();
    let z1 = tait.rho0 * c0;
    let z2 = mat.density * c_l;
    let exact = tait_on_elastic(&tait, opts.amplitude, z2);
    let lin = linear(z1, z2);
    // probes fixed in space at 20 coarse dx (so every resolution measures the same thing)
    let y_w = 20.0 * DX_COARSE;
    let y_s = -20.0 * DX_COARSE;
    let y_s2 = y_s - 1.0e-3;
    // probes on the axis (axisymmetric) or mid-width (planar)
    let x_mid = if opts.geometry.is_axisymmetric() {
        0.0
    } else {
        0.5 * WIDTH
    };
    let mut hist: Vec<(f64, f64, f64, f64)> = Vec::new();
    let mut observer = |sim: &Simulation| -> bool {
        let pw = sim
            .sample_pressure(DVec2::new(x_mid, y_w))
            .unwrap_or(f64::NAN);
        let s1 = sim
            .sample_solid_stress(DVec2::new(x_mid, y_s))
            .map_or(f64::NAN, |s| -s.zz);
        let s2 = sim
            .sample_solid_stress(DVec2::new(x_mid, y_s2))
            .map_or(f64::NAN, |s| -s.zz);
        hist.push((sim.t, pw, s1, s2));
        false
    };
    let dir = opts.out.join(format!(
        "{}-{:.0}MPa-{}-{}",
        opts.solid,
        opts.amplitude * 1e-6,
        opts.resolution,
        if opts.geometry.is_axisymmetric() {
            "axisymmetric"
        } else {
            "planar"
        }
    ));
    let run_opts = RunOptions {
        out: Some(dir.join("run")),
        threads: opts.threads,
        resolution: Some(opts.resolution.clone()),
        end_time: None,
        progress: true,
    };
    let res = run_case_observed(&case, &run_opts, &mut observer)?;
    // windows (see the module doc)
    let t_r = case.piston.map_or(0.0, |p| p.t_ramp);
    let (_, _, u_s) = tait.hugoniot(opts.amplitude);
    // Window opening: one ramp time after the foot of the front (two for the reflected and
    // transmitted signals, whose rise also contains the build-up at the interface), plus 5 dx
    // of travel. Window closing: the earliest arrival of the next wave, with the fastest
    // speed the water can have behind the reflected wave (sound speed at 2.2 p plus the
    // piston speed), so that finite amplitudes cannot let an echo into a window.
    let c_fast = tait.sound_speed_at_pressure(2.2 * opts.amplitude) + u_p_of(&tait, opts.amplitude);
    let t_inc = (L_WATER - y_w) / u_s;
    let t_refl = L_WATER / u_s + y_w / c_fast;
    let m_w = 5.0 * dx / c0;
    let inc_window = (t_inc + t_r + m_w, t_refl - m_w);
    let after_window = (
        L_WATER / u_s + y_w / c0 + 2.0 * t_r + m_w,
        t_refl + 2.0 * (L_WATER - y_w) / c_fast - m_w,
    );
    let t_trans = L_WATER / u_s - y_s / c_l;
    let sol_window = (
        t_trans + 2.0 * t_r + 5.0 * dx / c_l,
        (L_WATER / u_s + (2.0 * L_SOLID + y_s) / c_l).min(L_WATER / u_s + 2.0 * L_WATER / c_fast)
            - m_w,
    );
    let pw: Vec<(f64, f64)> = hist.iter().map(|h| (h.0, h.1)).collect();
    let s1: Vec<(f64, f64)> = hist.iter().map(|h| (h.0, h.2)).collect();
    let s2: Vec<(f64, f64)> = hist.iter().map(|h| (h.0, h.3)).collect();
    let p_inc = window_mean(&pw, inc_window.0, inc_window.1);
    let p_after = window_mean(&pw, after_window.0, after_window.1);
    let sig = window_mean(&s1, sol_window.0, sol_window.1);
    let t_meas = sig / p_inc;
    let r_meas = (p_after - p_inc) / p_inc;
    let half = 0.5 * exact.transmission * opts.amplitude;
    let c_meas = match (crossing(&s1, half), crossing(&s2, half)) {
        (Some(a), Some(b)) if b > a => (y_s - y_s2) / (b - a),
        _ => f64::NAN,
    };
    let e_t = t_meas / exact.transmission - 1.0;
    let e_r = r_meas / exact.reflection - 1.0;
    let e_c = c_meas / c_l - 1.0;
    let bound = if opts.resolution == "coarse" {
        0.08
    } else {
        0.03
    };
    let passed = e_t.abs() <= bound && e_r.abs() <= bound && e_c.abs() <= 0.01;
    let mut s = res.summary.clone();
    s.name = format!("wave-transmission-{}", opts.solid);
    s.set("transmission_coefficient", t_meas);
    s.set("reflection_coefficient", r_meas);
    s.set("transmission_reference", exact.transmission);
    s.set("reflection_reference", exact.reflection);
    s.set("transmission_linear", lin.transmission);
    s.set("reflection_linear", lin.reflection);
    s.set("transmission_error", e_t);
    s.set("reflection_error", e_r);
    s.set("z_fluid", z1);
    s.set("z_solid", z2);
    s.set("c_l_measured", c_meas);
    s.set("c_l_theory", c_l);
    s.set("c_l_error", e_c);
    s.set("p_incident", p_inc);
    s.set("amplitude", opts.amplitude);
    s.set_value("window_incident", vec![inc_window.0, inc_window.1]);
    s.set_value("window_after", vec![after_window.0, after_window.1]);
    s.set_value("window_solid", vec![sol_window.0, sol_window.1]);
    s.note(format!(
        "bounds at {}: |T, R errors| <= {bound}, |c_L error| <= 0.01; reference = exact Tait/elastic impedance matching",
        opts.resolution
    ));
    s.passed = Some(passed);
    let p = dir.join("summary.json");
    s.write(&p).map_err(io_err(&p))?;
    let rows: Vec<Vec<f64>> = hist.iter().map(|h| vec![h.0, h.1, -h.2]).collect();
    let p = dir.join("probes.csv");
    write_csv(
        &p,
        &["t", "p_water_probe", "sigma_zz_solid_probe"],
        &["water probe 20 dx above, solid probe 20 dx below the interface; SI (s, Pa)"],
        &rows,
    )
    .map_err(io_err(&p))?;
    let png = dir.join("probes.png");
    let series = vec![
        Series::new(
            "p, water probe",
            pw.iter().map(|q| (q.0 * 1e9, q.1 * 1e-6)).collect(),
            Style::Line,
        ),
        Series::new(
            "-sigma_zz, solid probe",
            s1.iter().map(|q| (q.0 * 1e9, q.1 * 1e-6)).collect(),
            Style::Line,
        ),
        Series::new(
            "-sigma_zz, deep solid probe",
            s2.iter().map(|q| (q.0 * 1e9, q.1 * 1e-6)).collect(),
            Style::Dashed,
        ),
    ];
    if let Err(e) = line_plot(&png, "Wave transmission", "t (ns)", "MPa", &series) {
        eprintln!("warning: could not draw {}: {e}", png.display());
    }
    eprintln!(
        "{}: T = {t_meas:.4} (ref {:.4}, {:+.2} %), R = {r_meas:.4} (ref {:.4}, {:+.2} %), c_L = {c_meas:.1} m/s ({:+.2} %)",
        s.name,
        exact.transmission,
        100.0 * e_t,
        exact.reflection,
        100.0 * e_r,
        100.0 * e_c
    );
    println!("{}", s.to_json());
    Ok(WaveReport {
        transmission: t_meas,
        reflection: r_meas,
        transmission_reference: exact.transmission,
        reflection_reference: exact.reflection,
        c_l_measured: c_meas,
        c_l_theory: c_l,
        passed,
    })
}
