//! cavisph command line: parse arguments, call the library, map errors to exit codes
//! (2 bad input, 3 diverged run, 4 output failure, 1 anything else).

use anyhow::Result;
use cavisph::case::{Case, CaseError};
use cavisph::geometry::Geometry;
use cavisph::material::DamageModel;
use cavisph::run::{RunError, RunOptions};
use cavisph::validate::indentation;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// The default case, built in so that `cavisph run` works from any directory.
const DEFAULT_CASE: &str = include_str!("../cases/bubble_collapse.toml");

#[derive(Parser)]
#[command(
    name = "cavisph",
    version,
    about = "Axisymmetric SPH for cavitation erosion"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file (default: the built-in cases/bubble_collapse.toml).
    Run {
        /// Case file (TOML).
        case: Option<PathBuf>,
        /// Output directory (default: out/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
        /// Resolution name defined by the case (default: the case's default).
        #[arg(long)]
        resolution: Option<String>,
        /// End time override, s.
        #[arg(long, allow_hyphen_values = true)]
        end_time: Option<f64>,
        /// Continue the run in this directory from its newest intact checkpoint (case,
        /// resolution and end time come from the checkpoint).
        #[arg(long, conflicts_with_all = ["case", "out", "resolution", "end_time"])]
        resume: Option<PathBuf>,
    },
    /// Built-in validations against references computed in the project.
    Validate {
        #[command(subcommand)]
        which: Validation,
    },
    /// Print one hash of the final particle state of a run directory (its checkpoint.bin).
    Checksum {
        /// Run directory (written by `cavisph run --out DIR`).
        dir: PathBuf,
    },
    /// Benchmark full time steps and print one JSON line.
    Bench {
        /// bubble, dam-break, indentation (the solid step), coupled (a plane wave from water
        /// into steel) or bubble-near-wall (the seed's bubble near an A-2205 wall).
        #[arg(long, default_value = "bubble")]
        case: String,
        /// Resolution name.
        #[arg(long)]
        resolution: Option<String>,
        /// Worker threads (default 1).
        #[arg(long, default_value_t = 1, value_parser = parse_threads)]
        threads: usize,
        /// Timed steps.
        #[arg(long, default_value_t = 100)]
        steps: u64,
        /// Alternate the steps of one run between one thread and --threads (>= 2), --steps
        /// of each, and report the parallel efficiency from steps milliseconds apart.
        #[arg(long)]
        interleave: bool,
    },
}

#[derive(Subcommand)]
enum Validation {
    /// Clean vacuum-bubble collapse against the 1-D compressible solution, Gilmore, KM and RP.
    RayleighPlesset {
        /// coarse, medium or fine (or a comma-separated list, e.g. coarse,medium,fine).
        #[arg(long, default_value = "coarse")]
        resolution: String,
        /// Bubble radius R0, m.
        #[arg(long, allow_hyphen_values = true, default_value_t = 0.095e-3)]
        radius: f64,
        /// Driving pressure p_inf, Pa.
        #[arg(long, allow_hyphen_values = true, default_value_t = 60e6)]
        pressure: f64,
        /// Output directory.
        #[arg(long, default_value = "out/validate-rayleigh-plesset")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
    },
    /// Gaussian indentation of an A-2205 block (seed Fig. 3-4) against CalculiX FEM.
    Indentation {
        /// elastic or plastic (plastic includes the release).
        #[arg(long, default_value = "elastic")]
        variant: String,
        /// coarse, medium or fine (dx = 10, 5, 2.5 um).
        #[arg(long, default_value = "coarse")]
        resolution: String,
        /// Indent radius a, m (velocity 1 % of its peak there).
        #[arg(long, allow_hyphen_values = true, default_value_t = 0.4e-3)]
        radius: f64,
        /// Indent depth d, m.
        #[arg(long, allow_hyphen_values = true, default_value_t = 6e-6)]
        depth: f64,
        /// Loading time in units of 20 H/c_L (2 halves the indenter speed).
        #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
        load_factor: f64,
        /// Output directory.
        #[arg(long, default_value = "out/validate-indentation")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
    },
    /// Plane wave from water into a solid half-space against impedance theory (planar).
    WaveTransmission {
        /// Solid material name (materials/library.toml).
        #[arg(long, default_value = "steel")]
        solid: String,
        /// Incident amplitude, Pa.
        #[arg(long, allow_hyphen_values = true, default_value_t = 1e6)]
        amplitude: f64,
        /// coarse (dx = 10 um) or medium (5 um).
        #[arg(long, default_value = "coarse")]
        resolution: String,
        /// planar or axisymmetric.
        #[arg(long, default_value = "planar")]
        geometry: String,
        /// Output directory.
        #[arg(long, default_value = "out/validate-wave-transmission")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
    },
    /// Bubble collapse near an A-2205 wall (issue 6): the seed's shock case or the rayleigh
    /// variant (liquid at rest at 50 MPa, with and without the wall: wall_time_ratio).
    BubbleNearWall {
        /// coarse, medium or fine (or a comma-separated list: a resolution study).
        #[arg(long, default_value = "coarse")]
        resolution: String,
        /// rigid, elastic or elastoplastic.
        #[arg(long, default_value = "elastoplastic")]
        wall: String,
        /// shock or rayleigh.
        #[arg(long, default_value = "shock")]
        variant: String,
        /// Output directory.
        #[arg(long, default_value = "out/validate-bubble-near-wall")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
    },
    /// Cyclic indentation with damage (seed Fig. 5-6): mass loss for a = 0.1 ... 0.4 mm.
    MassLoss {
        /// coarse or medium.
        #[arg(long, default_value = "coarse")]
        resolution: String,
        /// Down-and-up cycles per radius.
        #[arg(long, default_value_t = 4)]
        cycles: u32,
        /// Stroke duration in units of H/c_L (the same for every radius: the same V).
        #[arg(long, allow_hyphen_values = true, default_value_t = 5.0)]
        stroke: f64,
        /// Damage criterion: fracture_strain (the seed's) or johnson_cook.
        #[arg(long, default_value = "fracture_strain")]
        model: String,
        /// Output directory.
        #[arg(long, default_value = "out/validate-mass-loss")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
    },
}

/// Most worker threads a run may ask for (more is a typo, not a machine: each thread
/// is a rayon worker with its own stack).
const MAX_THREADS: usize = 1024;

/// `--threads`: 0 (all cores) up to `MAX_THREADS`.
fn parse_threads(s: &str) -> Result<usize, String> {
    let n: usize = s
        .parse()
        .map_err(|_| "must be a whole number >= 0 (0: all cores)".to_string())?;
    if n > MAX_THREADS {
        return Err(format!("must be at most {MAX_THREADS} (0: all cores)"));
    }
    Ok(n)
}

/// The option among `options` named `value`, or a one-line error naming the flag (exit 2).
fn choice<T: Copy>(key: &str, value: &str, options: &[(&str, T)]) -> Result<T, CaseError> {
    options
        .iter()
        .find(|(name, _)| *name == value)
        .map(|&(_, v)| v)
        .ok_or_else(|| CaseError::Invalid {
            key: key.into(),
            value: format!("\"{value}\""),
            reason: format!(
                "must be one of: {}",
                options.iter().map(|o| o.0).collect::<Vec<_>>().join(", ")
            ),
        })
}

/// Help and version go to stdout as clap writes them (exit 0); a bad command line is one
/// line naming the flag and the value (clap's first line; exit 2).
fn command_line_error(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            ExitCode::from(if e.use_stderr() { 2 } else { 0 })
        }
        _ => {
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("error: bad command line");
            eprintln!("{first} (cavisph --help lists the commands and flags)");
            ExitCode::from(2)
        }
    }
}

fn exit_code(e: &anyhow::Error) -> u8 {
    if let Some(r) = e.downcast_ref::<RunError>() {
        return match r {
            RunError::Case(_) => 2,
            RunError::Diverged(_) => 3,
            RunError::Io { .. } => 4,
            RunError::Resume(_) => 2,
            RunError::Interrupted { signal, .. } => (128 + signal) as u8,
        };
    }
    if e.downcast_ref::<cavisph::case::CaseError>().is_some() {
        return 2;
    }
    1
}

fn main() -> ExitCode {
    cavisph::memory::return_large_blocks();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return command_line_error(&e),
    };
    match dispatch(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}

fn dispatch(cli: Cli) -> Result<u8> {
    match cli.command {
        Command::Run {
            case,
            out,
            threads,
            resolution,
            end_time,
            resume,
        } => {
            if let Err(e) = cavisph::run::install_signal_handlers() {
                eprintln!("warning: SIGINT/SIGTERM will not checkpoint: {e}");
            }
            if let Some(dir) = resume {
                let opts = RunOptions {
                    threads,
                    progress: true,
                    ..RunOptions::default()
                };
                let res = cavisph::validate::resume_with_reference(&dir, &opts)?;
                eprintln!("results in {}", dir.display());
                println!("{}", res.summary.to_json());
                return Ok(0);
            }
            let case = match &case {
                Some(p) => Case::load(p)?,
                None => Case::from_toml(DEFAULT_CASE, "cases/bubble_collapse.toml (built in)")?,
            };
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&case.name));
            let opts = RunOptions {
                out: Some(out.clone()),
                threads,
                resolution,
                end_time,
                progress: true,
            };
            if case.repeat.is_some() {
                let summary = cavisph::validate::bubble_near_wall::run_repeated(&case, &opts)?;
                eprintln!("results in {}", out.display());
                println!("{}", summary.to_json());
                return Ok(0);
            }
            let res = cavisph::validate::run_with_reference(&case, &opts)?;
            eprintln!("results in {}", out.display());
            println!("{}", res.summary.to_json());
            Ok(0)
        }
        Command::Validate { which } => match which {
            Validation::RayleighPlesset {
                resolution,
                radius,
                pressure,
                out,
                threads,
            } => {
                let passed = cavisph::validate::rayleigh_plesset::run(
                    &resolution,
                    radius,
                    pressure,
                    &out,
                    threads,
                )?;
                Ok(if passed { 0 } else { 1 })
            }
            Validation::Indentation {
                variant,
                resolution,
                radius,
                depth,
                load_factor,
                out,
                threads,
            } => {
                let opts = cavisph::validate::indentation::IndentOptions {
                    variant: choice(
                        "--variant",
                        &variant,
                        &[
                            ("elastic", indentation::Variant::Elastic),
                            ("plastic", indentation::Variant::Plastic),
                        ],
                    )?,
                    resolution,
                    radius,
                    depth,
                    load_factor,
                    out,
                    threads,
                };
                let report = cavisph::validate::indentation::run(&opts)?;
                Ok(if report.passed { 0 } else { 1 })
            }
            Validation::WaveTransmission {
                solid,
                amplitude,
                resolution,
                geometry,
                out,
                threads,
            } => {
                let geometry = choice(
                    "--geometry",
                    &geometry,
                    &[
                        ("planar", Geometry::Planar),
                        ("axisymmetric", Geometry::Axisymmetric),
                    ],
                )?;
                let opts = cavisph::validate::wave_transmission::WaveOptions {
                    solid,
                    amplitude,
                    resolution,
                    out,
                    threads,
                    geometry,
                };
                let r = cavisph::validate::wave_transmission::run(&opts)?;
                Ok(if r.passed { 0 } else { 1 })
            }
            Validation::BubbleNearWall {
                resolution,
                wall,
                variant,
                out,
                threads,
            } => {
                use cavisph::validate::bubble_near_wall as bnw;
                let opts = bnw::WallOptions {
                    resolution,
                    wall: choice(
                        "--wall",
                        &wall,
                        &[
                            ("rigid", bnw::WallKind::Rigid),
                            ("elastic", bnw::WallKind::Elastic),
                            ("elastoplastic", bnw::WallKind::Elastoplastic),
                        ],
                    )?,
                    variant: choice(
                        "--variant",
                        &variant,
                        &[
                            ("shock", bnw::Variant::Shock),
                            ("rayleigh", bnw::Variant::Rayleigh),
                        ],
                    )?,
                    out,
                    threads,
                };
                Ok(if bnw::run(&opts)? { 0 } else { 1 })
            }
            Validation::MassLoss {
                resolution,
                cycles,
                stroke,
                model,
                out,
                threads,
            } => {
                let model = choice(
                    "--model",
                    &model,
                    &[
                        ("fracture_strain", DamageModel::FractureStrain),
                        ("johnson_cook", DamageModel::JohnsonCook),
                    ],
                )?;
                let opts = cavisph::validate::mass_loss::MassLossOptions {
                    resolution,
                    cycles,
                    stroke,
                    model,
                    out,
                    threads,
                };
                let (_, passed) = cavisph::validate::mass_loss::run(&opts)?;
                Ok(if passed { 0 } else { 1 })
            }
        },
        Command::Checksum { dir } => {
            let path = dir.join("checkpoint.bin");
            let state = cavisph::output::checkpoint::read_state(&path).map_err(|e| {
                cavisph::case::CaseError::Invalid {
                    key: "DIR".into(),
                    value: format!("\"{}\"", dir.display()),
                    reason: e.to_string(),
                }
            })?;
            println!(
                "{:016x}  {} particles, t = {:e} s, step {}",
                cavisph::output::checkpoint::state_hash(&state),
                state.particles.n_owned,
                state.time,
                state.step
            );
            Ok(0)
        }
        Command::Bench {
            case,
            resolution,
            threads,
            steps,
            interleave,
        } => {
            let line = if interleave {
                cavisph::bench::run_interleaved(&case, resolution.as_deref(), threads, steps)?
            } else {
                cavisph::bench::run(&case, resolution.as_deref(), threads, steps)?
            };
            println!("{line}");
            Ok(0)
        }
    }
}
