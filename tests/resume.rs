//! Issue 7: runs survive. A run killed with SIGKILL at several points and resumed ends bitwise
//! identical to an uninterrupted run (1 and 2 threads, either way round); SIGINT and SIGTERM
//! write a final checkpoint and exit with 128 + signal and a resume hint; a truncated and a
//! byte-flipped checkpoint are detected and the previous one is used.
//!
//! The cases are small (about 1,000 particles) but carry every kind of state a step reads:
//! water under a piston on a steel block on a roller (liquid, solid stress, coupling, planar
//! periodic), and an axisymmetric vacuum bubble driven by the wavemaker (moving face, bubble
//! observer, axis halo).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_cavisph");

const COUPLED: &str = r#"
name = "resume_coupled"
geometry = "planar"
[resolution]
default = "coarse"
dx = { coarse = 10e-6 }
[run]
end_time = 0.6e-6
[periodic]
x = [0.0, 0.2e-3]
[solid]
material = "steel"
[piston]
velocity = [0.0, -20.0]
t_ramp = 10e-9
[[particles]]
name = "water"
kind = "fluid"
shape = { type = "rectangle", min = [0.0, 0.0], max = [0.2e-3, 0.3e-3] }
[[particles]]
name = "piston"
kind = "piston"
shape = { type = "rectangle", min = [0.0, 0.3e-3], max = [0.2e-3, 0.34e-3] }
[[particles]]
name = "block"
kind = "solid"
shape = { type = "rectangle", min = [0.0, -0.2e-3], max = [0.2e-3, 0.0] }
[[particles]]
name = "roller"
kind = "roller"
shape = { type = "rectangle", min = [0.0, -0.24e-3], max = [0.2e-3, -0.2e-3] }
[observe]
probes = [[0.1e-3, 0.1e-3]]
[output]
snapshot_every = 0.1e-6
checkpoint_every = 0.01e-6
"#;

const BUBBLE: &str = r#"
name = "resume_bubble"
geometry = "axisymmetric"
[resolution]
default = "coarse"
dx = { coarse = 19e-6 }
[run]
end_time = 300e-9
[[bubble]]
center = [0.0, 0.0]
radius = 0.095e-3
[[particles]]
name = "liquid"
kind = "fluid"
shape = { type = "disc", center = [0.0, 0.0], radius = 0.4e-3 }
[[particles]]
name = "wavemaker shell"
kind = "wavemaker"
shape = { type = "annulus", center = [0.0, 0.0], r_inner = 0.4e-3, r_outer = 0.4e-3 }
layers = "auto"
[wavemaker]
center = [0.0, 0.0]
radius = 0.4e-3
pressure = 60e6
t_ramp = 12.7e-9
[observe]
probes = [[0.15e-3, 0.0]]
[output]
checkpoint_every = 5e-9
"#;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cavisph-resume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn case_file(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("case.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn start(case: &Path, out: &Path, threads: usize) -> Child {
    Command::new(BIN)
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--threads", &threads.to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn run_to_end(case: &Path, out: &Path, threads: usize) {
    let o = start(case, out, threads).wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn resume(out: &Path, threads: usize) -> Output {
    Command::new(BIN)
        .args(["run", "--resume", out.to_str().unwrap()])
        .args(["--threads", &threads.to_string()])
        .output()
        .unwrap()
}

/// The run's kept restart checkpoints (`DIR/checkpoints/`), oldest first.
fn checkpoint_files(out: &Path) -> Vec<PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(out.join("checkpoints"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    files
}

fn checksum(out: &Path) -> String {
    let o = Command::new(BIN)
        .args(["checksum", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = String::from_utf8(o.stdout).unwrap();
    s.split_whitespace().next().unwrap().to_string()
}

/// The largest step among the intact checkpoint names of a run directory.
fn newest_step(out: &Path) -> u64 {
    std::fs::read_dir(out.join("checkpoints"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.strip_prefix("restart_")?
                .strip_suffix(".bin")?
                .parse()
                .ok()
        })
        .max()
        .unwrap_or(0)
}

/// Waits until the run has checkpointed past `step`, then `delay_ms` more.
fn wait_for_step(child: &mut Child, out: &Path, step: u64, delay_ms: u64) {
    let t0 = Instant::now();
    while newest_step(out) < step {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before step {step}: make the case longer"
        );
        assert!(t0.elapsed() < Duration::from_secs(120), "run too slow");
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(delay_ms));
}

/// Resumes a killed run and checks it ends with the uninterrupted run's final state.
fn resume_and_compare(out: &Path, threads: usize, reference: &str) -> u64 {
    assert!(
        !out.join("checkpoint.bin").exists(),
        "the run finished before it was stopped"
    );
    let o = resume(out, threads);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let from: u64 = err
        .split("from step ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no resume line in: {err}"));
    assert_eq!(checksum(out), reference, "resumed from step {from}");
    from
}

#[test]
fn sigkill_at_several_points_then_resume_is_bitwise_identical() {
    let dir = scratch("kill");
    let case = case_file(&dir, COUPLED);
    let full = dir.join("full");
    run_to_end(&case, &full, 2);
    let reference = checksum(&full);
    // (threads before the kill, threads after, checkpointed step to wait for, extra delay)
    for (k, &(t1, t2, step, delay)) in [(1, 2, 60, 0), (2, 1, 300, 7), (1, 1, 600, 23)]
        .iter()
        .enumerate()
    {
        let out = dir.join(format!("killed{k}"));
        let mut child = start(&case, &out, t1);
        wait_for_step(&mut child, &out, step, delay);
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let from = resume_and_compare(&out, t2, &reference);
        assert!(from >= step, "resumed from {from}, checkpointed {step}");
        // the resumed run's series are those of the uninterrupted run
        for f in ["probes.csv", "wall.csv", "particles.pvd"] {
            assert_eq!(
                std::fs::read(full.join(f)).unwrap(),
                std::fs::read(out.join(f)).unwrap(),
                "{f} after a kill at step {step}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn axisymmetric_wavemaker_bubble_resumes_bitwise() {
    bubble_resumes_bitwise("bubble", BUBBLE);
}

/// The same with the optional liquid numerics of session 7 on: the ALE velocity correction
/// of the shift, whose velocity gradient is part of the checkpoint (left out, this test
/// fails), and the tension clamp (its clamp density is derived from the case; this
/// converging flow carries no tension, so its `cavitation` term stays 0).
#[test]
fn axisymmetric_bubble_with_the_optional_numerics_resumes_bitwise() {
    let text =
        format!("{BUBBLE}[numerics]\nshift_velocity_correction = true\ntension_clamp = true\n");
    bubble_resumes_bitwise("bubble_options", &text);
}

/// Runs the bubble case `text` to its end on 1 thread and on 2, drops all but the oldest
/// kept checkpoint of the second, resumes it on 1 thread and compares the final states and
/// radius series.
fn bubble_resumes_bitwise(name: &str, text: &str) {
    let dir = scratch(name);
    let case = case_file(&dir, text);
    let full = dir.join("full");
    run_to_end(&case, &full, 1);
    let reference = checksum(&full);
    let out = dir.join("part");
    run_to_end(&case, &out, 2);
    // lose the end of the run: keep only the oldest kept checkpoint
    std::fs::remove_file(out.join("checkpoint.bin")).unwrap();
    let files = checkpoint_files(&out);
    for f in &files[1..] {
        std::fs::remove_file(f).unwrap();
    }
    let from = resume_and_compare(&out, 1, &reference);
    assert!(from > 0);
    assert_eq!(
        std::fs::read(full.join("radius.csv")).unwrap(),
        std::fs::read(out.join("radius.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_and_sigterm_checkpoint_and_say_how_to_resume() {
    let dir = scratch("signal");
    let case = case_file(&dir, COUPLED);
    let full = dir.join("full");
    run_to_end(&case, &full, 1);
    let reference = checksum(&full);
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let out = dir.join(format!("sig{sig}"));
        let mut child = start(&case, &out, 2);
        wait_for_step(&mut child, &out, 200, 3);
        let killed = Command::new("kill")
            .args([format!("-{sig}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{err}");
        assert!(
            err.contains(&format!("SIG{sig}")) && err.contains("cavisph run --resume"),
            "{err}"
        );
        resume_and_compare(&out, 1, &reference);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn corrupt_newest_checkpoints_are_detected_and_the_previous_one_used() {
    let dir = scratch("corrupt");
    let case = case_file(&dir, COUPLED);
    let out = dir.join("run");
    run_to_end(&case, &out, 2);
    let reference = checksum(&out);
    std::fs::remove_file(out.join("checkpoint.bin")).unwrap();
    let files = checkpoint_files(&out);
    assert_eq!(files.len(), 3, "checkpoint_keep = 3");
    // newest: one bit flipped in the middle; second newest: truncated
    let mut b = std::fs::read(&files[2]).unwrap();
    let mid = b.len() / 2;
    b[mid] ^= 0x04;
    std::fs::write(&files[2], &b).unwrap();
    let b = std::fs::read(&files[1]).unwrap();
    std::fs::write(&files[1], &b[..b.len() - 1000]).unwrap();
    let o = resume(&out, 1);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    for f in &files[1..] {
        let line = err
            .lines()
            .find(|l| l.contains(f.file_name().unwrap().to_str().unwrap()))
            .unwrap_or_else(|| panic!("no warning for {}: {err}", f.display()));
        assert!(line.contains("checksum mismatch"), "{line}");
    }
    assert!(err.contains(&format!("{}", files[0].display())), "{err}");
    assert_eq!(checksum(&out), reference);
    // nothing intact at all: one line, exit 2
    for f in &files {
        std::fs::write(f, b"garbage").unwrap();
    }
    let o = resume(&out, 1);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("none of the 3 checkpoints is intact"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two pulses on the axis of a small A-2205 block (boundary::pulses): the pulse train's phase
/// and per-impact record are part of the checkpoint, so a run killed during the second
/// relaxation resumes to the uninterrupted final state and the same impacts.csv.
const IMPACTS: &str = r#"
name = "resume_impacts"
geometry = "axisymmetric"
[resolution]
default = "coarse"
dx = { coarse = 6.25e-6 }
[run]
end_time = 20e-6
[solid]
material = "a2205"
numerics = { artificial_stress = 0.0 }
damage = { model = "fracture_strain" }
[pulses]
count = 2
[[particles]]
kind = "solid"
shape = { type = "rectangle", min = [0.0, -0.2e-3], max = [0.2e-3, 0.0] }
[[particles]]
kind = "roller"
shape = { type = "rectangle", min = [0.0, -0.22e-3], max = [0.2e-3, -0.2e-3] }
[output]
checkpoint_every = 0.02e-6
"#;

#[test]
fn impacts_resume_with_their_pulse_train() {
    let dir = scratch("impacts");
    let case = case_file(&dir, IMPACTS);
    let full = dir.join("full");
    run_to_end(&case, &full, 1);
    let reference = checksum(&full);
    let out = dir.join("killed");
    let mut child = start(&case, &out, 1);
    // the first impact ends near step 750 of about 1,480 (tests/impacts.rs)
    wait_for_step(&mut child, &out, 1000, 0);
    child.kill().unwrap();
    child.wait().unwrap();
    let from = resume_and_compare(&out, 1, &reference);
    assert!(from >= 1000, "resumed from {from}");
    for f in ["impacts.csv", "relaxation.csv"] {
        assert_eq!(
            std::fs::read(full.join(f)).unwrap(),
            std::fs::read(out.join(f)).unwrap(),
            "{f}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A full disk is reported as such (exit 4, "No space left on device"), the last good
/// checkpoints stay intact, and the run resumes from them (elsewhere) to the uninterrupted
/// final state. Needs root (it mounts a 1.5 MB tmpfs): run by hand with
/// `cargo test --release --test resume -- --ignored`.
#[test]
#[ignore]
fn full_disk_is_reported_and_the_last_checkpoint_survives() {
    let dir = scratch("fulldisk");
    let case = case_file(&dir, COUPLED);
    let full = dir.join("full");
    run_to_end(&case, &full, 2);
    let reference = checksum(&full);
    let mnt = dir.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args([
            "-t",
            "tmpfs",
            "-o",
            "size=1500k",
            "tmpfs",
            mnt.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(mounted.success(), "mount needs root");
    let out = mnt.join("run");
    let o = start(&case, &out, 2).wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let copy = dir.join("copy");
    std::fs::create_dir_all(copy.join("checkpoints")).unwrap();
    for e in std::fs::read_dir(out.join("checkpoints"))
        .unwrap()
        .flatten()
    {
        std::fs::copy(e.path(), copy.join("checkpoints").join(e.file_name())).unwrap();
    }
    let _ = Command::new("umount").arg(&mnt).status();
    assert_eq!(o.status.code(), Some(4), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert_eq!(err.matches("No space left").count(), 1, "said once: {err}");
    resume_and_compare(&copy, 1, &reference);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A `[relaxation]` run (the solid between two repeated collapses, issue 6): the relaxation
/// phase is part of the checkpoint, so a run killed while relaxing resumes to the
/// uninterrupted final state and the same relaxation.csv. The solid is a block left ringing
/// by one pulse whose own relaxation is cut after 1 ns.
#[test]
fn relaxation_resumes_with_its_phase() {
    let dir = scratch("relaxation");
    let hit = dir.join("hit");
    let ringing = IMPACTS
        .replace("count = 2", "count = 1\nrelax_max = 1e-9")
        .replace("end_time = 20e-6", "end_time = 1e-6");
    run_to_end(&case_file(&dir, &ringing), &hit, 1);
    let text = format!(
        r#"
name = "resume_relaxation"
geometry = "axisymmetric"
[resolution]
default = "coarse"
dx = {{ coarse = 6.25e-6 }}
[run]
end_time = 5.05e-6
[solid]
material = "a2205"
numerics = {{ artificial_stress = 0.0 }}
damage = {{ model = "fracture_strain" }}
[relaxation]
[[particles]]
kind = "solid"
from = {{ file = "{0}", keep_velocity = true }}
[[particles]]
kind = "roller"
from = {{ file = "{0}", keep_velocity = true }}
[output]
checkpoint_every = 0.02e-6
"#,
        hit.join("checkpoint.bin").display()
    );
    let case = case_file(&dir, &text);
    let full = dir.join("full");
    run_to_end(&case, &full, 1);
    let reference = checksum(&full);
    let csv = std::fs::read_to_string(full.join("relaxation.csv")).unwrap();
    assert!(
        csv.lines().last().unwrap().contains(",1,"),
        "not relaxed: {csv}"
    );
    let out = dir.join("killed");
    let mut child = start(&case, &out, 1);
    // the relaxation ends near step 700 (tests/relaxation.rs: 0.28 us at dt ~ 4e-10 s)
    wait_for_step(&mut child, &out, 300, 0);
    child.kill().unwrap();
    child.wait().unwrap();
    let from = resume_and_compare(&out, 1, &reference);
    assert!(from >= 300, "resumed from {from}");
    assert_eq!(
        std::fs::read(full.join("relaxation.csv")).unwrap(),
        std::fs::read(out.join("relaxation.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

const SPRAY: &str = r#"
name = "resume_spray"
geometry = "planar"
[resolution]
default = "coarse"
dx = { coarse = 10e-6 }
[numerics]
corrected_divergence = false
shifting = 0.0
[run]
end_time = 0.12e-6
density_band = [0.5, 1.05]
spray_removal = 0.1
[[particles]]
name = "block at rest"
kind = "fluid"
shape = { type = "rectangle", min = [0.2e-3, 0.0], max = [0.3e-3, 0.1e-3] }
[[particles]]
name = "droplet a"
kind = "fluid"
shape = { type = "rectangle", min = [0.0, 40e-6], max = [20e-6, 60e-6] }
velocity = [300.0, 0.0]
[[particles]]
name = "droplet b"
kind = "fluid"
shape = { type = "rectangle", min = [40e-6, 40e-6], max = [60e-6, 60e-6] }
velocity = [-300.0, 0.0]
[output]
checkpoint_every = 0.02e-6
"#;

/// Spray removal (`run.spray_removal`): the two droplets of tests/energy.rs collide at
/// about 25 ns (step 11) and leave the density band; their particles are removed. A run
/// resumed from a checkpoint after the removal (step 43 of 50) ends bitwise identical to an
/// uninterrupted one, with the same `spray.csv`: the list of removed particles is part of
/// the checkpoint (left out, the resumed spray.csv is empty).
#[test]
fn spray_removal_resumes_bitwise_with_its_removed_particles() {
    let dir = scratch("spray");
    let case = case_file(&dir, SPRAY);
    let full = dir.join("full");
    run_to_end(&case, &full, 1);
    let reference = checksum(&full);
    let spray = std::fs::read_to_string(full.join("spray.csv")).unwrap();
    assert_eq!(
        spray.lines().count(),
        2 + 8,
        "8 removed particles:\n{spray}"
    );
    let out = dir.join("part");
    run_to_end(&case, &out, 2);
    // lose the end of the run: drop the final checkpoint and the newest kept one (the
    // final state too), so that the run resumes from the one before, after the removal
    std::fs::remove_file(out.join("checkpoint.bin")).unwrap();
    let files = checkpoint_files(&out);
    std::fs::remove_file(files.last().unwrap()).unwrap();
    let from = resume_and_compare(&out, 1, &reference);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let steps = summary["metrics"]["steps"].as_f64().unwrap();
    assert!(
        from > 11 && (from as f64) < steps,
        "resumed from step {from} of {steps}"
    );
    assert_eq!(
        spray,
        std::fs::read_to_string(out.join("spray.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
