//! `cavisph bench`: full time steps (neighbour search, every SPH term, integration) timed on a
//! built-in case; prints one JSON line. Speed is measured here, never by timed tests.

use crate::case::{invalid, Case};
use crate::simulation::{SimError, Simulation};
use std::time::Instant;

const BUBBLE: &str = include_str!("../cases/bubble_collapse.toml");
const DAM_BREAK: &str = include_str!("../cases/dam_break.toml");
const INDENTATION: &str = include_str!("../cases/indentation.toml");
const BUBBLE_NEAR_WALL: &str = include_str!("../cases/bubble_near_wall.toml");

/// Peak resident set size of this process, bytes (VmHWM of /proc/self/status; 0 if unknown).
pub fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}

/// The processor the bench ran on, from /proc/cpuinfo (Linux; "unknown" elsewhere): its
/// model name, family and model, and the widest vector extension it has (which the native
/// build of `.cargo/config.toml` uses), so that
/// rates measured on different machines (a shared development host changes between
/// sessions) are not compared as one.
pub fn cpu_description() -> String {
    let Ok(info) = std::fs::read_to_string("/proc/cpuinfo") else {
        return "unknown".into();
    };
    let field = |key: &str| {
        info.lines()
            .find(|l| l.split(':').next().is_some_and(|k| k.trim() == key))
            .and_then(|l| l.split_once(':'))
            .map_or("?", |(_, v)| v.trim())
    };
    let flags: Vec<&str> = field("flags").split_whitespace().collect();
    let vector = ["avx512f", "avx2", "sse2"]
        .into_iter()
        .find(|f| flags.contains(f))
        .unwrap_or("none");
    format!(
        "{} (family {}, model {}; {vector}; {} logical CPUs)",
        field("model name"),
        field("cpu family"),
        field("model"),
        info.lines().filter(|l| l.starts_with("processor")).count()
    )
}

/// The case behind a benchmark name.
pub fn bench_case(name: &str) -> anyhow::Result<Case> {
    let case = match name {
        "bubble" => Case::from_toml(BUBBLE, "cases/bubble_collapse.toml (built in)")?,
        "dam-break" => Case::from_toml(DAM_BREAK, "cases/dam_break.toml (built in)")?,
        "indentation" => Case::from_toml(INDENTATION, "cases/indentation.toml (built in)")?,
        // the full coupled case: the seed's bubble near an A-2205 wall, as shipped
        "bubble-near-wall" => {
            Case::from_toml(BUBBLE_NEAR_WALL, "cases/bubble_near_wall.toml (built in)")?
        }
        "coupled" => crate::validate::wave_transmission::wave_case(
            &crate::validate::wave_transmission::WaveOptions {
                solid: "steel".into(),
                amplitude: 1e6,
                resolution: "coarse".into(),
                out: std::path::PathBuf::new(),
                threads: 1,
                geometry: crate::geometry::Geometry::Planar,
            },
        )?,
        // a bad name is bad input (exit code 2), like a bad case key
        other => {
            return Err(invalid(
                "--case",
                format!("\"{other}\""),
                "use bubble, dam-break, indentation, coupled or bubble-near-wall",
            )
            .into())
        }
    };
    Ok(case)
}

/// The simulation of bench case `name` at `resolution` on `threads` threads, for a bench of
/// `steps` steps (at least one: `--steps 0` is bad input).
fn bench_simulation(
    name: &str,
    resolution: Option<&str>,
    threads: usize,
    steps: u64,
) -> anyhow::Result<Simulation> {
    if steps == 0 {
        return Err(invalid("--steps", 0, "must be >= 1").into());
    }
    let built = bench_case(name)?.build(resolution, threads)?;
    Ok(Simulation::new(built.setup, built.particles)?)
}

/// Runs `steps` timed steps after 5 warm-up steps; returns the JSON line.
pub fn run(
    name: &str,
    resolution: Option<&str>,
    threads: usize,
    steps: u64,
) -> anyhow::Result<String> {
    let threads = crate::run::thread_count(threads);
    let mut sim = bench_simulation(name, resolution, threads, steps)?;
    for _ in 0..5 {
        sim.step()?;
    }
    let n = sim.parts.n_owned;
    let evals0 = sim.stats.force_evaluations;
    sim.clock.reset();
    // each step's own wall time too: on a shared host, where other work takes the core in
    // spells, the median step is the machine's speed and the total is what this run got
    let mut step_seconds = Vec::with_capacity(steps as usize);
    // the timed steps in one entry into the simulation's thread pool, as a run takes them
    let seconds = sim.in_pool(|sim| {
        let start = Instant::now();
        for _ in 0..steps {
            let t0 = Instant::now();
            sim.step()?;
            step_seconds.push(t0.elapsed().as_secs_f64());
        }
        Ok::<_, SimError>(start.elapsed().as_secs_f64())
    })?;
    let fe = (sim.stats.force_evaluations - evals0) as f64 / steps as f64;
    let (fastest, median, slowest) = spread(&mut step_seconds);
    let profile = stage_seconds(sim.clock.stages());
    // resident memory: the process's peak, and the per-particle buffers' share of it
    let peak = peak_rss_bytes();
    let by_buffer = sim.buffer_bytes();
    let buffers: usize = by_buffer.iter().map(|b| b.1).sum();
    // where the buffers' bytes go, per particle (the buffers in use only)
    let by_buffer: serde_json::Map<String, serde_json::Value> = by_buffer
        .iter()
        .filter(|b| b.1 > 0)
        .map(|&(k, v)| (k.to_string(), (v as f64 / n as f64).into()))
        .collect();
    let line = serde_json::json!({
        "case": name,
        "particles": n,
        "steps": steps,
        "threads": threads,
        "seconds": seconds,
        "force_evaluations_per_step": fe,
        "particle_updates_per_s": n as f64 * steps as f64 * fe / seconds,
        "step_seconds": {"min": fastest, "median": median, "max": slowest},
        "particle_updates_per_s_median_step": n as f64 * fe / median,
        "peak_rss_bytes": peak,
        "peak_rss_bytes_per_particle": peak as f64 / n as f64,
        "buffer_bytes_per_particle": buffers as f64 / n as f64,
        "buffer_bytes_per_particle_by_buffer": by_buffer,
        "profile_seconds": profile,
        "cpu": cpu_description(),
    });
    Ok(line.to_string())
}

/// `bench --interleave`: one simulation whose steps alternate between a one-thread pool
/// and a pool of `threads`, `steps` of each, step 2k on one thread and 2k + 1 on
/// `threads`; returns the JSON line. Both kinds of step then see the same host: on a
/// shared machine, whose speed changes in spells of seconds, two runs made one after the
/// other measure the host's spells as much as the code, while the steps of a pair are
/// milliseconds apart. Each step is timed from inside its pool after all of the pool's
/// threads have run (`Simulation::timed_step`), as in a run, whose steps follow each other
/// in one pool. The parallel efficiency t1 / (threads t_threads) is given from the two
/// kinds' total and median step times and per pair of consecutive steps (quartiles).
/// Caveat: each pool's threads find part of the particles' data in the other pool's
/// caches (the steps' work moves between cores), which a run on one pool does not; the
/// work of two consecutive steps differs a little (a step that sorts the particles, dt).
pub fn run_interleaved(
    name: &str,
    resolution: Option<&str>,
    threads: usize,
    steps: u64,
) -> anyhow::Result<String> {
    let threads = crate::run::thread_count(threads);
    if threads < 2 {
        return Err(invalid(
            "--threads",
            threads,
            "--interleave compares one thread with --threads >= 2",
        )
        .into());
    }
    let mut sim = bench_simulation(name, resolution, threads, steps)?;
    let mut other = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool");
    // warm-up: five steps on each pool
    for _ in 0..5 {
        sim.step()?;
        sim.swap_pool(&mut other);
        sim.step()?;
        sim.swap_pool(&mut other);
    }
    let n = sim.parts.n_owned;
    let evals0 = sim.stats.force_evaluations;
    // the simulation holds the pool of `threads`: swapped for the one-thread pool for the
    // even steps
    let (mut one, mut many) = (Vec::new(), Vec::new());
    // each kind's stage times (the step's profile, summed over the steps of that kind)
    let mut stages = [Vec::new(), Vec::new()];
    let mut book = |sim: &mut Simulation, k: usize| {
        let st: Vec<(&'static str, f64)> = sim.clock.stages().collect();
        if stages[k].is_empty() {
            stages[k] = st;
        } else {
            for (acc, (_, v)) in stages[k].iter_mut().zip(st) {
                acc.1 += v;
            }
        }
        sim.clock.reset();
    };
    sim.clock.reset();
    for _ in 0..steps {
        sim.swap_pool(&mut other);
        one.push(sim.timed_step()?);
        book(&mut sim, 0);
        sim.swap_pool(&mut other);
        many.push(sim.timed_step()?);
        book(&mut sim, 1);
    }
    let profile = stages.map(|st| stage_seconds(st.into_iter()));
    let fe = (sim.stats.force_evaluations - evals0) as f64 / (2 * steps) as f64;
    let t = threads as f64;
    let mut pairs: Vec<f64> = one.iter().zip(&many).map(|(a, b)| a / (t * b)).collect();
    let (s1, sn) = (one.iter().sum::<f64>(), many.iter().sum::<f64>());
    let ((_, m1, _), (_, mn, _)) = (spread(&mut one), spread(&mut many));
    pairs.sort_by(f64::total_cmp);
    let quartile = |f: f64| pairs[((pairs.len() - 1) as f64 * f).round() as usize];
    let rate = |s: f64| n as f64 * steps as f64 * fe / s;
    let line = serde_json::json!({
        "case": name,
        "particles": n,
        "steps_each": steps,
        "threads": [1, threads],
        "force_evaluations_per_step": fe,
        "seconds": [s1, sn],
        "particle_updates_per_s": [rate(s1), rate(sn)],
        "median_step_seconds": [m1, mn],
        "efficiency": {
            "totals": s1 / (t * sn),
            "median_steps": m1 / (t * mn),
            "pairs": {"q25": quartile(0.25), "median": quartile(0.5), "q75": quartile(0.75)},
        },
        "profile_seconds": profile,
        "cpu": cpu_description(),
    });
    Ok(line.to_string())
}

/// The step's profile as a JSON object: each stage's name and its seconds.
fn stage_seconds<'a>(
    stages: impl Iterator<Item = (&'a str, f64)>,
) -> serde_json::Map<String, serde_json::Value> {
    stages.map(|(k, v)| (k.to_string(), v.into())).collect()
}

/// The smallest, the median (the mean of the two middle values for an even count) and the
/// largest of a non-empty set of values (sorted in place).
fn spread(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let k = v.len() / 2;
    let median = if v.len() % 2 == 1 {
        v[k]
    } else {
        0.5 * (v[k - 1] + v[k])
    };
    (v[0], median, v[v.len() - 1])
}

#[cfg(test)]
mod tests {
    use super::spread;

    /// The processor is named with its family, vector extension and CPU count (on Linux,
    /// where /proc/cpuinfo exists).
    #[test]
    fn cpu_is_described() {
        let d = super::cpu_description();
        if std::path::Path::new("/proc/cpuinfo").exists() {
            assert!(d.contains("family") && d.contains("logical CPUs"), "{d}");
            assert!(!d.contains("; 0 logical CPUs"), "{d}");
        } else {
            assert_eq!(d, "unknown");
        }
    }

    /// The spread of odd and even counts, in any order.
    #[test]
    fn spread_is_min_median_max() {
        assert_eq!(spread(&mut [3.0, 1.0, 2.0]), (1.0, 2.0, 3.0));
        assert_eq!(spread(&mut [4.0, 1.0, 3.0, 2.0]), (1.0, 2.5, 4.0));
        assert_eq!(spread(&mut [5.0]), (5.0, 5.0, 5.0));
    }
}
