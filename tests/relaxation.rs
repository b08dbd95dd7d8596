//! The relaxation of the solid between repeated collapses (issue 6): a ringing, plastically
//! strained block relaxed alone (validate::bubble_near_wall::relaxation_case, a
//! `[relaxation]` run) ends at rest and keeps its plastic strain.

use cavisph::boundary::pulses::RelaxSpec;
use cavisph::case::Case;
use cavisph::observe::impacts::max_plastic_strain;
use cavisph::observe::solid::solid_energy;
use cavisph::run::{run_case, run_case_observed, RunOptions};
use cavisph::validate::bubble_near_wall::relaxation_case;
use std::time::Instant;

fn out_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("cavisph-relax-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A stand-in for "the solid after a collapse": an A-2205 block (axisymmetric, r <= 0.2 mm,
/// z in [-0.2 mm, 0], dx = 6.25 um, on a roller layer) hit on the axis by one 2 GPa pulse
/// (s = 25 um, tau = 50 ns) whose own relaxation is cut after 1 ns (`relax_max`), so the
/// block is left yielded and ringing (KE/E_el of order 1). Its checkpoint is then relaxed
/// alone with the default bar (KE/E_el <= 1e-3 over 0.1 us, damping 5e7 1/s).
///
/// Asserted:
/// - the block before the relaxation is ringing (KE/E_el > 100 x the bar), so the test can
///   fail if the relaxation does nothing;
/// - the relaxation met its bar (flag), and the final state has KE/E_el <= the bar with
///   E_el > 0 (a residual stress is left: a plastically dented block cannot unload to zero);
/// - the plastic strain is kept: the max eps_p after the relaxation is at least the one it
///   was loaded with (eps_p never decreases; losing it means the checkpoint chain dropped it)
///   and at most 10 % above it (the damped unloading of the ringing may yield a little more,
///   but the relaxation is not a second load);
/// - the relaxed state is an equilibrium: loaded at rest (velocities zero, as the next
///   collapse loads it) and run for 0.2 us without damping, its kinetic energy stays below
///   1 % of its elastic energy. Released from rest, a state that still holds an excess
///   elastic energy dE over its equilibrium turns up to dE into motion, so this bounds the
///   excess by about 1 % of E_el (measured on the coarse collapse solid of
///   cases/repeated_collapses.toml: 2.5e-3 within the 0.3 us before the next wave arrives).
#[test]
fn relaxed_block_is_at_rest_and_keeps_its_plastic_strain() {
    let start = Instant::now();
    let text = r#"
name = "ringing_block"
geometry = "axisymmetric"
[resolution]
default = "coarse"
dx = { coarse = 6.25e-6 }
[run]
end_time = 1e-6
[solid]
material = "a2205"
numerics = { artificial_stress = 0.0 }
damage = { model = "fracture_strain" }
[pulses]
count = 1
relax_max = 1e-9
[[particles]]
name = "specimen"
kind = "solid"
shape = { type = "rectangle", min = [0.0, -0.2e-3], max = [0.2e-3, 0.0] }
[[particles]]
name = "roller support"
kind = "roller"
shape = { type = "rectangle", min = [0.0, -0.225e-3], max = [0.2e-3, -0.2e-3] }
[output]
snapshot_every = 0.0
"#;
    let case = Case::from_toml(text, "test case").unwrap();
    let dir = out_dir("pulse");
    let opts = RunOptions {
        out: Some(dir.clone()),
        threads: 1,
        resolution: None,
        end_time: None,
        progress: false,
    };
    let hit = run_case(&case, &opts).unwrap();
    let before = solid_energy(&hit.sim);
    let eps_before = max_plastic_strain(&hit.sim);
    let bar = RelaxSpec::default().energy_ratio;
    println!(
        "after the pulse: t {:.3e} s, KE/E_el {:.3e}, E_el {:.3e} J, max eps_p {eps_before:.5}",
        hit.sim.t,
        before.ratio(),
        before.elastic
    );
    assert!(
        eps_before > 1e-3,
        "the pulse must yield the block: {eps_before}"
    );
    assert!(
        before.ratio() > 100.0 * bar,
        "not ringing: {}",
        before.ratio()
    );

    let rc = relaxation_case(&case, &dir.join("checkpoint.bin"), RelaxSpec::default());
    let rdir = out_dir("relax");
    let relaxed = run_case(
        &rc,
        &RunOptions {
            out: Some(rdir.clone()),
            ..opts.clone()
        },
    )
    .unwrap();
    let after = solid_energy(&relaxed.sim);
    let eps_after = max_plastic_strain(&relaxed.sim);
    let log = relaxed.sim.pulses.as_ref().unwrap().log[0];
    println!(
        "relaxed: {} after {:.3e} s, KE/E_el {:.3e}, E_el {:.3e} J, max eps_p {eps_after:.5}, {:.1} s",
        log.relaxed,
        log.t_end,
        after.ratio(),
        after.elastic,
        start.elapsed().as_secs_f64()
    );
    assert!(log.relaxed, "the relaxation did not meet its bar");
    assert!(after.elastic > 0.0 && after.ratio() <= bar, "{after:?}");
    assert!(
        eps_after >= eps_before && eps_after <= 1.1 * eps_before,
        "eps_p {eps_before} -> {eps_after}"
    );

    // the next run loads it at rest, undamped
    let mut rest = relaxation_case(&case, &rdir.join("checkpoint.bin"), RelaxSpec::default());
    rest.relaxation = None;
    rest.run.end_time = 0.2e-6;
    for set in &mut rest.particles {
        if let Some(f) = set.from.as_mut() {
            f.keep_velocity = false;
        }
    }
    let mut worst: f64 = 0.0;
    let held = run_case_observed(&rest, &RunOptions { out: None, ..opts }, &mut |s| {
        worst = worst.max(solid_energy(s).ratio());
        false
    })
    .unwrap();
    let end = solid_energy(&held.sim);
    println!(
        "released at rest for 0.2 us: max KE/E_el {worst:.3e}, E_el {:.4e} -> {:.4e} J, {:.1} s",
        after.elastic,
        end.elastic,
        start.elapsed().as_secs_f64()
    );
    assert!(
        worst < 1e-2,
        "the relaxed state is not at rest: KE/E_el up to {worst}"
    );
}
