//! Issue 7, divergence diagnosis through the binary: a particle escaping the domain, a NaN and
//! a density outside the sane band each stop `cavisph run` with exit code 3, one message
//! naming step, time, particle id, kind, position and quantity, a `diagnosis.vtu` of the
//! offender's neighbourhood, and a summary.json carrying the error; no garbage snapshot.
//!
//! The faults are injected through scene composition: a state file written with the library
//! holds a block of water at rest plus one bad particle, and the case loads it with its
//! velocities.

use cavisph::geometry::Geometry;
use cavisph::output::checkpoint::write_state;
use cavisph::particles::{Kind, Particles};
use glam::DVec2;
use std::path::{Path, PathBuf};
use std::process::Command;

const DX: f64 = 10e-6;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cavisph-diverge-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 20 x 20 block of water at rest (planar, per metre of depth) with particle `bad`
/// changed by `spoil`; returns the state file.
fn water_block(dir: &Path, bad: usize, spoil: impl Fn(&mut Particles, usize)) -> PathBuf {
    let mut p = Particles::default();
    for j in 0..20 {
        for i in 0..20 {
            let x = DVec2::new((i as f64 + 0.5) * DX, (j as f64 + 0.5) * DX);
            p.push(
                x,
                DVec2::ZERO,
                1000.0,
                1000.0 * DX * DX,
                Kind::Fluid,
                DX * DX,
            );
        }
    }
    spoil(&mut p, bad);
    let f = dir.join("state.bin");
    write_state(&f, Geometry::Planar, 0.0, 0, &p).unwrap();
    f
}

/// Runs a case loading the water of `state` and returns (exit code, stderr, run dir).
fn run(dir: &Path, state: &Path) -> (i32, String, PathBuf) {
    let case = format!(
        r#"
name = "diverge"
geometry = "planar"
[resolution]
default = "coarse"
dx = {{ coarse = {DX:e} }}
[run]
end_time = 1e-6
[[particles]]
name = "water"
kind = "fluid"
from = {{ file = "{}", keep_velocity = true }}
"#,
        state.display()
    );
    let cf = dir.join("case.toml");
    std::fs::write(&cf, case).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_cavisph"))
        .args(["run", cf.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

/// The common promises of a diagnosed run.
fn assert_diagnosed(code: i32, err: &str, out: &Path, id: usize, quantity: &str) -> u64 {
    assert_eq!(code, 3, "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("run diverged at step"))
        .unwrap_or_else(|| panic!("no diagnosis in: {err}"));
    assert!(
        line.contains(&format!("particle id {id} (Fluid)")) && line.contains(quantity),
        "{line}"
    );
    let step: u64 = line
        .split("step ")
        .nth(1)
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    let vtu =
        String::from_utf8_lossy(&std::fs::read(out.join("diagnosis.vtu")).unwrap()).into_owned();
    assert!(
        vtu.contains("NumberOfPoints"),
        "diagnosis.vtu is a VTU file"
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("run diverged") && summary.contains("\"passed\": false"));
    assert!(
        !out.join("checkpoint.bin").exists(),
        "no final state of a diverged run"
    );
    step
}

#[test]
fn escaping_particle_stops_the_run_with_exit_3_and_a_neighbourhood_snapshot() {
    let dir = scratch("escape");
    // a droplet 5 dx above the free surface (out of every neighbour's reach) leaves at 4 km/s
    let state = water_block(&dir, 390, |p, i| {
        p.x[i].y += 5.0 * DX;
        p.v[i] = DVec2::new(0.0, 4000.0);
    });
    let (code, err, out) = run(&dir, &state);
    let step = assert_diagnosed(code, &err, &out, 390, "outside the domain");
    assert!(step > 0, "it escapes during the run, not at the start");
    // the series holds only sane states: the initial snapshot, no final one
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 1, "{pvd}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nan_and_insane_density_are_named_with_particle_and_quantity() {
    let dir = scratch("nan");
    let state = water_block(&dir, 210, |p, i| p.v[i].x = f64::NAN);
    let (code, err, out) = run(&dir, &state);
    assert_diagnosed(code, &err, &out, 210, "velocity = NaN");
    assert!(
        !out.join("particles.pvd").exists(),
        "no snapshot of a NaN state"
    );
    let dir = scratch("density");
    let state = water_block(&dir, 45, |p, i| p.rho[i] = 2500.0);
    let (code, err, out) = run(&dir, &state);
    assert_diagnosed(
        code,
        &err,
        &out,
        45,
        "density ratio rho/rho0 outside the sane band",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
