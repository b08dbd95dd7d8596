//! Restart checkpoints (`DIR/checkpoints/restart_SSSSSSSSSS.bin`, S = step): everything needed
//! to continue a run bitwise — the resolved case, the resolution, the complete simulation
//! state (`Simulation::encode_state`) and the observers' histories — with the thread count,
//! a hash of the executable that wrote it (the build hash) and a hash of the case text.
//!
//! Format: magic `CAVIRST\0`, format version (u32), then the header, the simulation state
//! and the observer state (see `output::bytes`), last an FNV-1a 64-bit checksum of every byte
//! before it. Files are written atomically (temporary name, fsync, rename); only the newest
//! `keep` are kept, and older ones are deleted only after a newer one is complete, so a full
//! disk or a kill never leaves a run without its last good checkpoint.

use crate::output::atomic::write_atomic;
use crate::output::bytes::{Dec, Persist};
use crate::output::checkpoint::fnv1a;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const MAGIC: &[u8; 8] = b"CAVIRST\0";
/// 3: the liquid-solid contact potential (the state energy of the last evaluation) and the
/// `contact` column of the energy log.
/// 4: the velocity gradient of `shift_velocity_correction` (empty when it is off).
/// 5: the energy ledger's `cavitation` term (`tension_clamp`).
/// 6: the solid's buffers and the XSPH velocity are empty in cases without them; the
/// removed spray particles (`run.spray_removal`).
const VERSION: u32 = 6;

/// What a checkpoint says about the run that wrote it.
#[derive(Clone, Debug, PartialEq)]
pub struct RestartHeader {
    /// Hash of the executable that wrote it (`build_hash`).
    pub build: u64,
    /// Worker threads of the run.
    pub threads: usize,
    /// FNV-1a hash of `case_toml`.
    pub case_hash: u64,
    /// Resolution name.
    pub resolution: String,
    /// The resolved case (every default filled in), TOML.
    pub case_toml: String,
    /// Simulated time, s.
    pub time: f64,
    /// Step.
    pub step: u64,
}

/// A checkpoint read back and verified.
pub struct Restart {
    /// The file.
    pub path: PathBuf,
    /// Its header.
    pub header: RestartHeader,
    /// The simulation state (for `Simulation::restore_state`).
    pub state: Vec<u8>,
    /// The observer state (for the run loop).
    pub observers: Vec<u8>,
}

/// FNV-1a hash of the running executable: two runs report the same build iff they ran the
/// same binary (computed once per process).
pub fn build_hash() -> u64 {
    static HASH: OnceLock<u64> = OnceLock::new();
    *HASH.get_or_init(|| {
        std::env::current_exe()
            .and_then(std::fs::read)
            .map(|b| fnv1a(&b))
            .unwrap_or(0)
    })
}

/// The checkpoint folder of a run directory.
pub fn checkpoint_dir(run_dir: &Path) -> PathBuf {
    run_dir.join("checkpoints")
}

/// Writes a checkpoint into `run_dir/checkpoints` and deletes all but the newest `keep`.
/// Returns its path.
pub fn write_restart(
    run_dir: &Path,
    header: &RestartHeader,
    state: &[u8],
    observers: &[u8],
    keep: usize,
) -> io::Result<PathBuf> {
    let dir = checkpoint_dir(run_dir);
    std::fs::create_dir_all(&dir)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", dir.display())))?;
    let mut b = Vec::with_capacity(state.len() + observers.len() + header.case_toml.len() + 128);
    b.extend_from_slice(MAGIC);
    VERSION.put(&mut b);
    header.build.put(&mut b);
    header.threads.put(&mut b);
    header.case_hash.put(&mut b);
    header.resolution.put(&mut b);
    header.case_toml.put(&mut b);
    header.time.put(&mut b);
    header.step.put(&mut b);
    state.len().put(&mut b);
    b.extend_from_slice(state);
    observers.len().put(&mut b);
    b.extend_from_slice(observers);
    let sum = fnv1a(&b);
    sum.put(&mut b);
    let path = dir.join(format!("restart_{:010}.bin", header.step));
    write_atomic(&path, &b)?;
    for old in list_restarts(&dir).into_iter().rev().skip(keep.max(1)) {
        let _ = std::fs::remove_file(old);
    }
    // temporary files of writes a kill interrupted (never read: they are not `restart_*`;
    // this run's own write is complete here)
    for e in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with(".restart_") && name.ends_with(".tmp") {
            let _ = std::fs::remove_file(e.path());
        }
    }
    Ok(path)
}

/// The checkpoint files of a folder, oldest first (by step in the name).
pub fn list_restarts(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<(u64, PathBuf)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let step = name
                .strip_prefix("restart_")?
                .strip_suffix(".bin")?
                .parse()
                .ok()?;
            Some((step, e.path()))
        })
        .collect();
    v.sort();
    v.into_iter().map(|(_, p)| p).collect()
}

/// Reads and verifies one checkpoint (magic, checksum, version, lengths).
pub fn read_restart(path: &Path) -> Result<Restart, String> {
    let b = std::fs::read(path).map_err(|e| e.to_string())?;
    if b.len() < 20 || &b[..8] != MAGIC {
        return Err("not a cavisph restart checkpoint".into());
    }
    let (body, tail) = b.split_at(b.len() - 8);
    if fnv1a(body) != u64::from_le_bytes(tail.try_into().expect("8 bytes")) {
        return Err("checksum mismatch (truncated or corrupted)".into());
    }
    let mut d = Dec::new(&body[8..]);
    let version: u32 = d.get()?;
    if version != VERSION {
        return Err(format!(
            "format version {version} (this build reads {VERSION})"
        ));
    }
    let header = RestartHeader {
        build: d.get()?,
        threads: d.get()?,
        case_hash: d.get()?,
        resolution: d.get()?,
        case_toml: d.get()?,
        time: d.get()?,
        step: d.get()?,
    };
    if fnv1a(header.case_toml.as_bytes()) != header.case_hash {
        return Err("case hash does not match the stored case".into());
    }
    let n: usize = d.get()?;
    let state = d.take(n)?.to_vec();
    let n: usize = d.get()?;
    let observers = d.take(n)?.to_vec();
    if !d.is_done() {
        return Err("trailing bytes".into());
    }
    Ok(Restart {
        path: path.to_path_buf(),
        header,
        state,
        observers,
    })
}

/// The newest checkpoint of a run directory that reads back intact, with one warning line
/// per newer file that did not (those are skipped, not deleted).
pub fn newest_valid(run_dir: &Path) -> Result<(Restart, Vec<String>), String> {
    let dir = checkpoint_dir(run_dir);
    let files = list_restarts(&dir);
    if files.is_empty() {
        return Err(format!(
            "{}: no checkpoint to resume from (a run writes them every output.checkpoint_every)",
            dir.display()
        ));
    }
    let mut warnings = Vec::new();
    for f in files.iter().rev() {
        match read_restart(f) {
            Ok(r) => return Ok((r, warnings)),
            Err(e) => warnings.push(format!(
                "warning: checkpoint {} is unusable ({e}); trying the previous one",
                f.display()
            )),
        }
    }
    Err(format!(
        "{}: none of the {} checkpoints is intact: {}",
        dir.display(),
        files.len(),
        warnings.join("; ")
    ))
}
