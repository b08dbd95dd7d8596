//! Particle-state files (`checkpoint.bin`): the final state of every run, so that a later case
//! can load particle sets by kind from it (scene composition, e.g. new liquid over a solid
//! carried over from a previous run).
//!
//! Format (little endian): magic `CAVISPH\0`, format version u32, geometry u8 (0 planar,
//! 1 axisymmetric), time f64, step u64, particle count u64, then per particle x, y, v_x, v_y,
//! rho, mass, area0, the deviatoric stress S_rr, S_zz, S_rz, S_tt and the plastic strain
//! eps_p, the damage D (f64), steps since failure (u16), kind (u8), id (u32); last an FNV-1a 64-bit checksum of everything
//! before it. A truncated or corrupted file is reported, never half read.

use crate::geometry::Geometry;
use crate::material::SymTensor;
use crate::output::atomic::write_atomic;
use crate::particles::{Kind, Particles};
use glam::DVec2;
use std::io;
use std::path::Path;

const MAGIC: &[u8; 8] = b"CAVISPH\0";
const VERSION: u32 = 3;
/// f64 fields per particle record (see `encode_record`).
const F64_FIELDS: usize = 13;
/// Byte offsets inside a record: steps since failure (u16), kind (u8), id (u32).
const FAILING_AT: usize = 8 * F64_FIELDS;
const KIND_AT: usize = FAILING_AT + 2;
const ID_AT: usize = KIND_AT + 1;
const RECORD: usize = ID_AT + 4;

/// Appends particle i's record: x, y, v_x, v_y, rho, mass, area0, S_rr, S_zz, S_rz, S_tt,
/// eps_p, damage (f64), steps since failure (u16), kind (u8), id (u32).
fn encode_record(p: &Particles, i: usize, b: &mut Vec<u8>) {
    let s = p.stress_at(i);
    for v in [
        p.x[i].x,
        p.x[i].y,
        p.v[i].x,
        p.v[i].y,
        p.rho[i],
        p.mass[i],
        p.area0[i],
        s.rr,
        s.zz,
        s.rz,
        s.tt,
        p.eps_p_at(i),
        p.damage_at(i),
    ] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&p.failing_at(i).to_le_bytes());
    b.push(p.kind[i] as u8);
    b.extend_from_slice(&p.id[i].to_le_bytes());
}

/// FNV-1a 64-bit hash.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    })
}

/// A particle state read back from a file.
#[derive(Clone, Debug)]
pub struct ParticleState {
    /// Geometry of the run that wrote it.
    pub geometry: Geometry,
    /// Simulated time, s.
    pub time: f64,
    /// Step.
    pub step: u64,
    /// The owned particles.
    pub particles: Particles,
}

/// Writes the owned particles of `p` atomically.
pub fn write_state(
    path: &Path,
    geometry: Geometry,
    time: f64,
    step: u64,
    p: &Particles,
) -> io::Result<()> {
    let n = p.n_owned;
    let mut b = Vec::with_capacity(40 + n * RECORD + 8);
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&VERSION.to_le_bytes());
    b.push(geometry.is_axisymmetric() as u8);
    b.extend_from_slice(&time.to_le_bytes());
    b.extend_from_slice(&step.to_le_bytes());
    b.extend_from_slice(&(n as u64).to_le_bytes());
    for i in 0..n {
        encode_record(p, i, &mut b);
    }
    let sum = fnv1a(&b);
    b.extend_from_slice(&sum.to_le_bytes());
    write_atomic(path, &b)
}

fn bad(path: &Path, why: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("{}: {why}", path.display()),
    )
}

/// One hash of a particle state (FNV-1a over time, step and every particle's record in id
/// order), printed by `cavisph checksum DIR`: two runs agree bitwise iff their hashes do
/// (up to the hash's collisions).
pub fn state_hash(state: &ParticleState) -> u64 {
    let p = &state.particles;
    let mut order: Vec<usize> = (0..p.n_owned).collect();
    order.sort_by_key(|&i| p.id[i]);
    let mut b = Vec::with_capacity(16 + p.n_owned * RECORD);
    b.extend_from_slice(&state.time.to_le_bytes());
    b.extend_from_slice(&state.step.to_le_bytes());
    for i in order {
        encode_record(p, i, &mut b);
    }
    fnv1a(&b)
}

/// Reads a particle-state file, checking magic, version, length and checksum.
pub fn read_state(path: &Path) -> io::Result<ParticleState> {
    let b = std::fs::read(path)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
    if b.len() < 37 + 8 || &b[..8] != MAGIC {
        return Err(bad(path, "not a cavisph particle-state file"));
    }
    let (body, tail) = b.split_at(b.len() - 8);
    if fnv1a(body) != u64::from_le_bytes(tail.try_into().expect("8 bytes")) {
        return Err(bad(path, "checksum mismatch (truncated or corrupted)"));
    }
    let u32_at = |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().expect("4 bytes"));
    let u64_at = |o: usize| u64::from_le_bytes(b[o..o + 8].try_into().expect("8 bytes"));
    let f64_at = |o: usize| f64::from_le_bytes(b[o..o + 8].try_into().expect("8 bytes"));
    if u32_at(8) != VERSION {
        return Err(bad(
            path,
            &format!("format version {} (this build reads {VERSION})", u32_at(8)),
        ));
    }
    let geometry = if b[12] == 1 {
        Geometry::Axisymmetric
    } else {
        Geometry::Planar
    };
    let (time, step, n) = (f64_at(13), u64_at(21), u64_at(29) as usize);
    if body.len() != 37 + n * RECORD {
        return Err(bad(path, "length does not match the particle count"));
    }
    let mut particles = Particles::default();
    for i in 0..n {
        let o = 37 + i * RECORD;
        let f = |k: usize| f64_at(o + 8 * k);
        let kind =
            Kind::from_code(b[o + KIND_AT]).ok_or_else(|| bad(path, "unknown particle kind"))?;
        particles.push(
            DVec2::new(f(0), f(1)),
            DVec2::new(f(2), f(3)),
            f(4),
            f(5),
            kind,
            f(6),
        );
        let id = u32_at(o + ID_AT);
        *particles.id.last_mut().expect("pushed") = id;
        *particles.stress.last_mut().expect("pushed") = SymTensor {
            rr: f(7),
            zz: f(8),
            rz: f(9),
            tt: f(10),
        };
        *particles.eps_p.last_mut().expect("pushed") = f(11);
        *particles.damage.last_mut().expect("pushed") = f(12);
        *particles.failing.last_mut().expect("pushed") =
            u16::from_le_bytes(b[o + FAILING_AT..o + KIND_AT].try_into().expect("2 bytes"));
    }
    Ok(ParticleState {
        geometry,
        time,
        step,
        particles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_corruption_detected() {
        let mut p = Particles::default();
        p.push(
            DVec2::new(1e-6, 2e-6),
            DVec2::new(3.0, -4.0),
            1001.5,
            1e-12,
            Kind::Fluid,
            1e-12,
        );
        p.push(
            DVec2::new(5e-6, 6e-6),
            DVec2::ZERO,
            1000.0,
            2e-12,
            Kind::Wall,
            1e-12,
        );
        p.push(
            DVec2::new(7e-6, -1e-6),
            DVec2::new(0.5, 0.25),
            7805.0,
            3e-12,
            Kind::Solid,
            1e-12,
        );
        p.stress[2] = SymTensor {
            rr: -1.5e8,
            zz: 2.5e8,
            rz: 3.25e7,
            tt: -1e8,
        };
        p.eps_p[2] = 0.0125;
        p.damage[2] = 0.4375;
        p.failing[2] = 3;
        p.id[2] = 77;
        let dir = std::env::temp_dir().join(format!("cavisph-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("state.bin");
        write_state(&path, Geometry::Axisymmetric, 1.5e-7, 42, &p).unwrap();
        let s = read_state(&path).unwrap();
        assert_eq!((s.time, s.step, s.particles.n_owned), (1.5e-7, 42, 3));
        // the solid's state survives exactly (scene composition and hashes rely on it)
        let q = &s.particles;
        assert_eq!(q.stress[2], p.stress[2]);
        assert_eq!((q.eps_p[2], q.damage[2], q.failing[2]), (0.0125, 0.4375, 3));
        assert_eq!((q.kind[2], q.id[2], q.v[2]), (Kind::Solid, 77, p.v[2]));
        assert_eq!(state_hash(&s), state_hash(&read_state(&path).unwrap()));
        assert_eq!(s.particles.x[1], p.x[1]);
        assert_eq!(s.particles.kind[1], Kind::Wall);
        assert_eq!(s.particles.rho[0].to_bits(), p.rho[0].to_bits());
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[50] ^= 1;
        std::fs::write(&path, &bytes).unwrap();
        assert!(read_state(&path)
            .unwrap_err()
            .to_string()
            .contains("checksum"));
        std::fs::write(&path, &bytes[..30]).unwrap();
        assert!(read_state(&path).is_err());
    }
}
