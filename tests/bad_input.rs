//! Bad input gets one clear line naming the key and value, exit code 2, and no output
//! directory; a diverging run stops with a diagnosis.

use std::path::{Path, PathBuf};
use std::process::Command;

const CLEAN: &str = include_str!("../cases/bubble_clean.toml");

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cavisph-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `cavisph run CASE --out OUT` and returns (exit code, stderr).
fn run_case_text(name: &str, text: &str) -> (i32, String, PathBuf) {
    let dir = tmpdir(name);
    let case = dir.join("case.toml");
    std::fs::write(&case, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_cavisph"))
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--end-time",
            "1e-9",
        ])
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

fn assert_rejected(name: &str, text: &str, must_contain: &[&str]) {
    let (code, err, out) = run_case_text(name, text);
    assert_eq!(code, 2, "{name}: exit code {code}, stderr: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{name}: expected one line, got: {err}");
    for s in must_contain {
        assert!(
            lines[0].contains(s),
            "{name}: '{}' does not name '{s}'",
            lines[0]
        );
    }
    assert!(
        !Path::new(&out).exists(),
        "{name}: output directory was created"
    );
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let text = CLEAN.replace("[run]\n", "[run]\nend_tme = 3.0\n");
    assert_rejected("unknown", &text, &["end_tme", "line"]);
}

#[test]
fn wrong_type_is_named() {
    let text = CLEAN.replace("end_time = 600e-9", "end_time = \"soon\"");
    assert_rejected("type", &text, &["end_time"]);
}

#[test]
fn negative_and_zero_sizes_are_rejected() {
    let text = CLEAN.replacen("radius = 0.095e-3", "radius = -0.095e-3", 1);
    assert_rejected("negative-radius", &text, &["bubble[0].radius", "-0.000095"]);
    let text = CLEAN.replace("coarse = 4.75e-6", "coarse = 0.0");
    assert_rejected("zero-dx", &text, &["resolution.dx.coarse", "0"]);
}

#[test]
fn bubble_outside_the_liquid_is_rejected() {
    let text = CLEAN.replacen(
        "center = [0.0, 0.0]\nradius = 0.095e-3",
        "center = [0.0, 0.64e-3]\nradius = 0.095e-3",
        1,
    );
    assert_rejected("outside", &text, &["bubble[0]", "outside the liquid"]);
}

#[test]
fn bad_command_line_values_are_input_errors() {
    let out = tmpdir("cli-values").join("out");
    let out = out.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (&["bench", "--case", "nope"], "--case"),
        (&["bench", "--steps", "0"], "--steps"),
        (&["bench", "--interleave", "--threads", "1"], "--threads"),
        // a negative number after its flag reaches the range check
        (
            &[
                "validate",
                "rayleigh-plesset",
                "--radius",
                "-1",
                "--out",
                out,
            ],
            "--radius",
        ),
        (&["run", "--end-time", "-1e-9", "--out", out], "--end-time"),
        // clap's own errors, one line too
        (&["run", "--end-time", "soon", "--out", out], "--end-time"),
        (&["run", "--threads", "100000", "--out", out], "--threads"),
        (&["frobnicate"], "frobnicate"),
    ];
    for (args, key) in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_cavisph"))
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(key) && err.lines().count() == 1 && o.stdout.is_empty(),
            "{args:?}: {err}"
        );
        assert!(
            !Path::new(out).exists(),
            "{args:?}: output directory was created"
        );
    }
}

#[test]
fn missing_file_is_named() {
    let o = Command::new(env!("CARGO_BIN_EXE_cavisph"))
        .args(["run", "/nonexistent/case.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("/nonexistent/case.toml") && err.lines().count() == 1,
        "{err}"
    );
    // the operating system's reason, once
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
}

#[test]
fn unknown_resolution_is_named() {
    let dir = tmpdir("res");
    let case = dir.join("case.toml");
    std::fs::write(&case, CLEAN).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_cavisph"))
        .args([
            "run",
            case.to_str().unwrap(),
            "--resolution",
            "ultra",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--resolution") && err.contains("ultra") && err.contains("coarse"),
        "{err}"
    );
    assert!(!out.exists());
}

/// A NaN injected into one particle stops the run at the next step with a diagnosis naming
/// step, time, particle id, position and quantity.
#[test]
fn nan_is_diagnosed_with_particle_and_step() {
    let case = cavisph::case::Case::from_toml(CLEAN, "clean").unwrap();
    let built = case.build(Some("coarse"), 1).unwrap();
    let mut sim = cavisph::simulation::Simulation::new(built.setup, built.particles).unwrap();
    sim.step().unwrap();
    let victim = (0..sim.parts.n_owned)
        .find(|&i| sim.parts.kind[i] == cavisph::particles::Kind::Fluid)
        .unwrap();
    let id = sim.parts.id[victim];
    sim.parts.v[victim].x = f64::NAN;
    let err = sim.step().unwrap_err().to_string();
    assert!(
        err.contains("step 2") && err.contains(&format!("particle id {id}")) && err.contains("NaN"),
        "{err}"
    );
}

/// A particle leaving the domain is diagnosed as escaped.
#[test]
fn escaping_particle_is_diagnosed() {
    let case = cavisph::case::Case::from_toml(CLEAN, "clean").unwrap();
    let built = case.build(Some("coarse"), 1).unwrap();
    let mut sim = cavisph::simulation::Simulation::new(built.setup, built.particles).unwrap();
    let victim = (0..sim.parts.n_owned)
        .find(|&i| sim.parts.kind[i] == cavisph::particles::Kind::Fluid)
        .unwrap();
    let id = sim.parts.id[victim];
    sim.parts.x[victim].y += 1.0; // one metre away
    let err = sim.step().unwrap_err().to_string();
    assert!(
        err.contains("outside the domain") && err.contains(&format!("particle id {id}")),
        "{err}"
    );
}

/// Scene composition: a case loads the walls of an earlier run's final state by kind and
/// generates new liquid beside them; the loaded particles keep their state bitwise.
#[test]
fn particle_sets_load_by_kind_from_an_earlier_run() {
    let dir = tmpdir("compose");
    let first = dir.join("first");
    let o = Command::new(env!("CARGO_BIN_EXE_cavisph"))
        .args([
            "run",
            "cases/bubble_clean.toml",
            "--out",
            first.to_str().unwrap(),
            "--end-time",
            "3e-9",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let ckpt = first.join("checkpoint.bin");
    let state = cavisph::output::checkpoint::read_state(&ckpt).unwrap();
    let walls: Vec<usize> = (0..state.particles.n_owned)
        .filter(|&i| state.particles.kind[i] == cavisph::particles::Kind::Wall)
        .collect();
    let text = CLEAN.replace(
        "[[particles]]\nname = \"outer wall\"\nkind = \"wall\"\nshape = { type = \"annulus\", center = [0.0, 0.0], r_inner = 0.665e-3, r_outer = 0.665e-3 }\nlayers = \"auto\"\n",
        &format!("[[particles]]\nname = \"outer wall\"\nkind = \"wall\"\nfrom = {{ file = \"{}\" }}\n", ckpt.display()),
    );
    assert!(text.contains("from = {"), "the replacement must apply");
    let case = cavisph::case::Case::from_toml(&text, "composed").unwrap();
    let built = case.build(Some("coarse"), 1).unwrap();
    let p = &built.particles;
    let loaded: Vec<usize> = (0..p.n_owned)
        .filter(|&i| p.kind[i] == cavisph::particles::Kind::Wall)
        .collect();
    assert_eq!(loaded.len(), walls.len());
    for (a, b) in loaded.iter().zip(&walls) {
        assert_eq!(p.x[*a].x.to_bits(), state.particles.x[*b].x.to_bits());
        assert_eq!(p.rho[*a].to_bits(), state.particles.rho[*b].to_bits());
    }
    // no liquid particle sits on a loaded wall particle
    let dx = built.setup.dx;
    for i in (0..p.n_owned).filter(|&i| p.kind[i] == cavisph::particles::Kind::Fluid) {
        assert!(loaded.iter().all(|&w| p.x[w].distance(p.x[i]) > 0.5 * dx));
    }
    // a missing file is a named input error
    let bad = text.replace(&ckpt.display().to_string(), "/nonexistent/checkpoint.bin");
    let err = cavisph::case::Case::from_toml(&bad, "bad")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("particles[1].from.file") && err.contains("/nonexistent/checkpoint.bin"),
        "{err}"
    );
}

/// `cavisph checksum DIR` prints one hash of the final state; runs with 1 and 2 threads
/// agree (bitwise determinism), a missing directory is one line with exit code 2.
#[test]
fn checksum_of_runs_with_one_and_two_threads_agree() {
    let dir = tmpdir("checksum");
    let mut sums = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(format!("t{threads}"));
        let o = Command::new(env!("CARGO_BIN_EXE_cavisph"))
            .args([
                "run",
                "cases/dam_break.toml",
                "--end-time",
                "2e-4",
                "--threads",
                threads,
            ])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let c = Command::new(env!("CARGO_BIN_EXE_cavisph"))
            .arg("checksum")
            .arg(&out)
            .output()
            .unwrap();
        assert!(c.status.success());
        let line = String::from_utf8_lossy(&c.stdout).into_owned();
        sums.push(line.split_whitespace().next().unwrap().to_string());
    }
    assert_eq!(sums[0], sums[1]);
    let c = Command::new(env!("CARGO_BIN_EXE_cavisph"))
        .arg("checksum")
        .arg(dir.join("missing"))
        .output()
        .unwrap();
    assert_eq!(c.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&c.stderr).lines().count(), 1);
}

const IMPACTS: &str = include_str!("../cases/repeated_impacts.toml");
const IMPACTS_RANDOM: &str = include_str!("../cases/repeated_impacts_random.toml");

#[test]
fn bad_pulses_are_rejected() {
    // a pulse outside the surface (the block spans r in [0, 0.3 mm]; the slab x in +-0.3 mm)
    let t = IMPACTS_RANDOM.replace("center = 0.0", "center = 0.5e-3");
    assert_rejected(
        "pulse-center-outside",
        &t,
        &["pulses.center", "0.0005", "outside"],
    );
    let t = IMPACTS_RANDOM.replace("radius = 0.1e-3", "radius = 0.35e-3");
    assert_rejected(
        "pulse-segment-outside",
        &t,
        &["pulses.radius", "0.00035", "outside"],
    );
    let t = IMPACTS_RANDOM.replace(
        "placement = \"random\"",
        "placement = \"spot\"\nx = -0.4e-3",
    );
    assert_rejected(
        "pulse-spot-outside",
        &t,
        &["pulses.x", "-0.0004", "outside"],
    );
    // off the axis an axisymmetric pulse is a ring; random placement needs planar geometry
    let t = IMPACTS.replace("x = 0.0", "x = 0.1e-3");
    assert_rejected("pulse-ring", &t, &["pulses.x", "0.0001", "ring"]);
    let t = IMPACTS.replace(
        "placement = \"spot\"",
        "placement = \"random\"\nradius = 1e-4",
    );
    assert_rejected(
        "pulse-random-axi",
        &t,
        &["pulses.placement", "random", "planar"],
    );
    // values out of range
    for (key, from, to, shown) in [
        ("pulses.s", "s = 25e-6", "s = -25e-6", "-0.000025"),
        ("pulses.tau", "tau = 50e-9", "tau = -50e-9", "-0.00000005"),
        ("pulses.p_max", "p_max = 2e9", "p_max = -2e9", "-2000000000"),
        ("pulses.count", "count = 20", "count = 0", "0"),
    ] {
        let t = IMPACTS.replace(from, to);
        assert_ne!(t, IMPACTS, "{from}");
        assert_rejected(key, &t, &[key, shown]);
    }
}

const REPEATED: &str = include_str!("../cases/repeated_collapses.toml");

#[test]
fn bad_relaxations_are_rejected() {
    // the bar of the relaxation between collapses must lie in (0, 1)
    let t = REPEATED.replace("damping = 1.5e7", "damping = 1.5e7\nenergy_ratio = 2.0");
    assert_rejected(
        "repeat-relaxation-ratio",
        &t,
        &["repeat.relaxation.energy_ratio", "2", "(0, 1)"],
    );
    let t = REPEATED.replace("damping = 1.5e7", "damping = -1.0");
    assert_rejected(
        "repeat-relaxation-damping",
        &t,
        &["repeat.relaxation.damping", "-1", ">= 0"],
    );
    // a [relaxation] run relaxes the solid alone; [pulses] has its own relaxations
    let t = format!("{IMPACTS}\n[relaxation]\n");
    assert_rejected("relaxation-with-pulses", &t, &["relaxation", "[pulses]"]);
    let pulses = "[pulses]\ncount = 20\nplacement = \"spot\"\nx = 0.0\np_max = 2e9\ns = 25e-6\ntau = 50e-9\n";
    assert!(IMPACTS.contains(pulses));
    let t = IMPACTS.replace(pulses, "[relaxation]\nrelax_max = 0.0\n");
    assert_rejected(
        "relaxation-max",
        &t,
        &["relaxation.relax_max", "0", "positive"],
    );
}
