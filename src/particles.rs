//! Structure-of-arrays particle storage.
//!
//! Owned particles come first (indices 0..n_owned); halo copies (axis mirror ghosts and
//! periodic images) are appended after them for each force evaluation and dropped afterwards.
//! The particle kind selects the constitutive law and the boundary behaviour, never a
//! different code path for the pair loop.

use crate::material::SymTensor;
use glam::DVec2;
use rayon::iter::{Either, IndexedParallelIterator, IntoParallelIterator, ParallelIterator};
use rayon::slice::ParallelSliceMut;
use serde::{Deserialize, Serialize};

/// What a particle is. Boundary kinds take part in the pair sums of their neighbours but are
/// not moved by forces. The codes are laid out so that bit 2 marks the solid kinds, and bits
/// 0-1 the liquid's boundary kinds (simulation::liquid_pairs::KindLanes reads them four at a
/// time).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum Kind {
    /// Weakly compressible liquid (Tait).
    Fluid = 0,
    /// Fixed rigid wall (dummy particles with extrapolated pressure, Adami et al. 2012).
    Wall = 1,
    /// Non-reflecting wavemaker shell (incoming characteristic prescribed).
    Wavemaker = 2,
    /// Moving rigid wall with a prescribed velocity (planar velocity piston).
    Piston = 3,
    /// Elastic–plastic solid (hypoelastic deviatoric stress, Johnson–Cook yield).
    Solid = 4,
    /// Solid layer whose normal velocity v_z follows the indenter law (`[indenter]`); v_r
    /// follows the forces (frictionless) unless the indenter sticks.
    Indenter = 5,
    /// Solid layer with v_z = 0 and v_r free: a roller support (FEM u_z = 0).
    Roller = 6,
}

impl Kind {
    /// True for particles whose motion follows (at least in part) from the SPH forces.
    #[inline]
    pub fn is_dynamic(self) -> bool {
        matches!(
            self,
            Kind::Fluid | Kind::Solid | Kind::Indenter | Kind::Roller
        )
    }
    /// True for boundary particles of the liquid (pressure set from the liquid or from a
    /// boundary law).
    #[inline]
    pub fn is_boundary(self) -> bool {
        !self.is_dynamic()
    }
    /// True for particles carrying solid stress (the solid and its constrained layers).
    #[inline]
    pub fn is_solid(self) -> bool {
        matches!(self, Kind::Solid | Kind::Indenter | Kind::Roller)
    }
    /// True for solid layers whose normal velocity component is prescribed.
    #[inline]
    pub fn is_constrained_solid(self) -> bool {
        matches!(self, Kind::Indenter | Kind::Roller)
    }
    /// Decodes `code()`.
    pub fn from_code(code: u8) -> Option<Kind> {
        Some(match code {
            0 => Kind::Fluid,
            1 => Kind::Wall,
            2 => Kind::Wavemaker,
            3 => Kind::Piston,
            4 => Kind::Solid,
            5 => Kind::Indenter,
            6 => Kind::Roller,
            _ => return None,
        })
    }
    /// Integer code written to output files.
    #[inline]
    pub fn code(self) -> i32 {
        self as u8 as i32
    }
}

/// How a halo entry was made from its source particle: an optional mirror across the axis
/// r = 0, then a periodic shift.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HaloMap {
    /// Mirror across the axis, (r, z) -> (-r, z).
    pub mirror: bool,
    /// Periodic shift applied after the mirror, m.
    pub shift: DVec2,
}

impl HaloMap {
    /// Maps a position of the source to the halo position.
    #[inline]
    pub fn position(self, x: DVec2) -> DVec2 {
        self.vector(x) + self.shift
    }
    /// Maps a vector (velocity, gradient) of the source.
    #[inline]
    pub fn vector(self, v: DVec2) -> DVec2 {
        if self.mirror {
            DVec2::new(-v.x, v.y)
        } else {
            v
        }
    }
    /// Maps a symmetric tensor (xx, xy, yy) of the source: the mirror flips xy.
    #[inline]
    pub fn sym_tensor(self, t: [f64; 3]) -> [f64; 3] {
        if self.mirror {
            [t[0], -t[1], t[2]]
        } else {
            t
        }
    }
}

/// Particle state, structure of arrays. All vectors have length `len()` (owned + halo).
#[derive(Clone, Debug, Default)]
pub struct Particles {
    /// Number of owned particles (the rest is halo).
    pub n_owned: usize,
    /// Position, m (x, y) or (r, z).
    pub x: Vec<DVec2>,
    /// Velocity at the current integer time level (or half level inside a step), m/s.
    pub v: Vec<DVec2>,
    /// 3-D density, kg/m^3.
    pub rho: Vec<f64>,
    /// Mass (axisymmetric: true ring mass; planar: per m of depth), kg.
    pub mass: Vec<f64>,
    /// Particle kind.
    pub kind: Vec<Kind>,
    /// Stable identifier (index at creation), kept through sorting and output.
    pub id: Vec<u32>,
    /// Boundary particles: fixed area V (m^2) in the plane; unused for fluid.
    pub area0: Vec<f64>,
    /// Solid: deviatoric stress S (rr, zz, rz, tt), Pa; zero for other kinds.
    pub stress: Vec<SymTensor>,
    /// Solid: equivalent plastic strain.
    pub eps_p: Vec<f64>,
    /// Solid: damage D (failure at D >= 1).
    pub damage: Vec<f64>,
    /// Solid: steps since failure (0: intact); the stress is ramped to zero over the ramp.
    pub failing: Vec<u16>,
    /// Halo only: index of the owned source and the map applied (empty for owned).
    pub halo_src: Vec<(u32, HaloMap)>,
}

impl Particles {
    /// Total number of entries (owned + halo).
    #[inline]
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// True when there are no particles.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends an owned particle (only before the first step: halo must be empty).
    pub fn push(&mut self, x: DVec2, v: DVec2, rho: f64, mass: f64, kind: Kind, area0: f64) {
        assert_eq!(
            self.n_owned,
            self.len(),
            "push owned particles before building a halo"
        );
        assert_eq!(
            self.stress.len(),
            self.n_owned,
            "push before drop_solid_state"
        );
        self.id.push(self.len() as u32);
        self.x.push(x);
        self.v.push(v);
        self.rho.push(rho);
        self.mass.push(mass);
        self.kind.push(kind);
        self.area0.push(area0);
        self.stress.push(SymTensor::default());
        self.eps_p.push(0.0);
        self.damage.push(0.0);
        self.failing.push(0);
        self.n_owned += 1;
    }

    /// Frees the solid state (stress, eps_p, damage, failing) of a scene without solid
    /// particles: 50 bytes per particle that a liquid-only run never reads. Loops over these
    /// fields see them through `par_opt_chunks_mut`; readers use `stress_at` and its siblings.
    pub fn drop_solid_state(&mut self) {
        debug_assert!(!self.kind.iter().any(|k| k.is_solid()));
        self.stress = Vec::new();
        self.eps_p = Vec::new();
        self.damage = Vec::new();
        self.failing = Vec::new();
    }

    /// Gives back the room the fields grew into while the scene was pushed beyond `cap`
    /// entries (a Vec grown by doubling holds up to twice its length: at 1.43 M particles,
    /// 28 bytes per particle of capacity that no particle uses). Only without a halo; the
    /// dropped solid state stays empty.
    pub fn fit_capacity(&mut self, cap: usize) {
        debug_assert!(self.halo_src.is_empty());
        self.x.shrink_to(cap);
        self.v.shrink_to(cap);
        self.rho.shrink_to(cap);
        self.mass.shrink_to(cap);
        self.kind.shrink_to(cap);
        self.id.shrink_to(cap);
        self.area0.shrink_to(cap);
        if !self.stress.is_empty() {
            self.stress.shrink_to(cap);
            self.eps_p.shrink_to(cap);
            self.damage.shrink_to(cap);
            self.failing.shrink_to(cap);
        }
    }

    /// Deviatoric stress of particle i (zero where the solid state was dropped).
    #[inline]
    pub fn stress_at(&self, i: usize) -> SymTensor {
        self.stress.get(i).copied().unwrap_or_default()
    }
    /// Equivalent plastic strain of particle i (zero where the solid state was dropped).
    #[inline]
    pub fn eps_p_at(&self, i: usize) -> f64 {
        self.eps_p.get(i).copied().unwrap_or(0.0)
    }
    /// Damage of particle i (zero where the solid state was dropped).
    #[inline]
    pub fn damage_at(&self, i: usize) -> f64 {
        self.damage.get(i).copied().unwrap_or(0.0)
    }
    /// Steps since failure of particle i (zero where the solid state was dropped).
    #[inline]
    pub fn failing_at(&self, i: usize) -> u16 {
        self.failing.get(i).copied().unwrap_or(0)
    }

    /// Drops every halo entry (keeps the capacity: no allocation in the step loop).
    pub fn clear_halo(&mut self) {
        let n = self.n_owned;
        self.x.truncate(n);
        self.v.truncate(n);
        self.rho.truncate(n);
        self.mass.truncate(n);
        self.kind.truncate(n);
        self.id.truncate(n);
        self.area0.truncate(n);
        self.stress.truncate(n);
        self.eps_p.truncate(n);
        self.damage.truncate(n);
        self.failing.truncate(n);
        self.halo_src.clear();
    }

    /// Makes room for `extra` halo entries in every field (`reserve_total`), so that the
    /// halo does not double the capacity of the particle arrays.
    pub fn reserve_halo(&mut self, extra: usize) {
        let (total, slack) = (self.n_owned + extra, extra / 4 + 64);
        reserve_total(&mut self.x, total, slack);
        reserve_total(&mut self.v, total, slack);
        reserve_total(&mut self.rho, total, slack);
        reserve_total(&mut self.mass, total, slack);
        reserve_total(&mut self.kind, total, slack);
        reserve_total(&mut self.id, total, slack);
        reserve_total(&mut self.area0, total, slack);
        reserve_total(&mut self.halo_src, extra, slack);
        if self.stress.is_empty() {
            return; // the solid state was dropped
        }
        reserve_total(&mut self.stress, total, slack);
        reserve_total(&mut self.eps_p, total, slack);
        reserve_total(&mut self.damage, total, slack);
        reserve_total(&mut self.failing, total, slack);
    }

    /// Appends a halo copy of owned particle `src` under `map`.
    pub fn push_halo(&mut self, src: usize, map: HaloMap) {
        let x = map.position(self.x[src]);
        let v = map.vector(self.v[src]);
        self.x.push(x);
        self.v.push(v);
        self.rho.push(self.rho[src]);
        self.mass.push(self.mass[src]);
        self.kind.push(self.kind[src]);
        self.id.push(self.id[src]);
        self.area0.push(self.area0[src]);
        if !self.stress.is_empty() {
            let s = self.stress[src];
            self.stress.push(if map.mirror { s.mirrored() } else { s });
            self.eps_p.push(self.eps_p[src]);
            self.damage.push(self.damage[src]);
            self.failing.push(self.failing[src]);
        }
        self.halo_src.push((src as u32, map));
    }

    /// Reorders the owned particles by `perm` (new index i takes old index perm[i]), using
    /// `scratch` buffers so that nothing is allocated after the first call.
    pub fn permute_owned(&mut self, perm: &[u32], scratch: &mut PermuteScratch) {
        debug_assert!(self.halo_src.is_empty());
        permute(&mut self.x, perm, scratch);
        permute(&mut self.v, perm, scratch);
        permute(&mut self.rho, perm, scratch);
        permute(&mut self.mass, perm, scratch);
        permute(&mut self.area0, perm, scratch);
        permute(&mut self.kind, perm, scratch);
        permute(&mut self.id, perm, scratch);
        permute(&mut self.stress, perm, scratch);
        permute(&mut self.eps_p, perm, scratch);
        permute(&mut self.damage, perm, scratch);
        permute(&mut self.failing, perm, scratch);
    }

    /// Keeps the owned particles with keep[i] = true, in their order (only outside an
    /// evaluation: any halo is dropped first).
    pub fn retain_owned(&mut self, keep: &[bool]) {
        self.clear_halo();
        compact(&mut self.x, keep);
        compact(&mut self.v, keep);
        compact(&mut self.rho, keep);
        compact(&mut self.mass, keep);
        compact(&mut self.kind, keep);
        compact(&mut self.id, keep);
        compact(&mut self.area0, keep);
        compact(&mut self.stress, keep);
        compact(&mut self.eps_p, keep);
        compact(&mut self.damage, keep);
        compact(&mut self.failing, keep);
        self.n_owned = self.x.len();
    }
}

/// Makes room for `total` entries plus `slack`, growing by exactly that when the capacity is
/// short (a `Vec` would double it: the halo changes by a few entries from step to step, and
/// a doubled particle array is memory the run never uses).
pub fn reserve_total<T>(v: &mut Vec<T>, total: usize, slack: usize) {
    if v.capacity() < total {
        v.reserve_exact(total + slack - v.len());
    }
}

/// Keeps the entries i < keep.len() with keep[i] = true, in order, and drops everything after
/// them (halo entries beyond keep.len() included).
pub fn compact<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
    let mut k = 0;
    for i in 0..keep.len().min(v.len()) {
        if keep[i] {
            v[k] = v[i];
            k += 1;
        }
    }
    v.truncate(k);
}

/// Chunks of `chunk` entries of the first `n` of an optional per-particle buffer: Some(chunk)
/// where the buffer holds them, None for every chunk where it is empty because the scene
/// lacks the physics the buffer serves (the solid's buffers in a liquid-only case; a plain
/// `zip` with an empty buffer would silently run no iteration at all). Zips with
/// `par_chunks_mut(chunk)` of an owned buffer, so that a loop runs over plain slices within
/// each chunk (no per-particle zip of iterators, its state kept in registers).
pub fn par_opt_chunks_mut<T: Send>(
    v: &mut [T],
    n: usize,
    chunk: usize,
) -> impl IndexedParallelIterator<Item = Option<&mut [T]>> + '_ {
    if v.is_empty() {
        Either::Right((0..n.div_ceil(chunk)).into_par_iter().map(|_| None))
    } else {
        Either::Left(v[..n].par_chunks_mut(chunk).map(Some))
    }
}

/// The most chunks one task of a costly parallel loop over chunks of particles takes
/// (`with_max_len`): one on several threads, no limit on one. Rayon's adaptive splitting
/// otherwise cuts a loop on two threads into four blocks of chunks and splits a block
/// further only when another thread steals it, so the thread that starts a block costlier
/// than the rest (liquid beside a block of walls, which skip most of the work), or that the
/// host slows, ends the loop alone. For the force pass and the walls' pressures, whose
/// chunks take tens of microseconds; the cheap loops (kicks, equation of state, tens of
/// chunks a microsecond each) keep rayon's splitting, which a task per chunk made slower.
/// Scheduling only: every chunk is the same work whatever task runs it, and the results are
/// the same bits. On one thread the splitting is rayon's own (a task per chunk cost 4 % of
/// a dam-break step there, for nothing).
pub fn chunks_per_task() -> usize {
    if rayon::current_num_threads() > 1 {
        1
    } else {
        usize::MAX
    }
}

/// Runs the sequential `work` with the pool's other threads spinning until it returns, so
/// that they are awake for the parallel loop after it. Rayon puts a thread to sleep a few
/// microseconds after it runs out of work, and waking it takes 35-40 us on a KVM guest
/// (measured on the development machine: two 20 us tasks joined after 50 us or more of
/// sequential work took 57-63 us, medians, after 20 us or less 22 us), so a loop that
/// follows 50 us of sequential work (the grid's counting sort, the boundary particles'
/// list) starts on one thread. For the step's sequential parts of tens of microseconds; the
/// spinning threads take no work (the parallel loops are untouched) and the results are the
/// same bits. The spinners are the second halves of nested `rayon::join`s, whose jobs live
/// on the stack (a scope's spawned jobs are boxed: an allocation per step). A thief takes
/// a thread's oldest job first, which is a spinner, so `work` may call into the pool: the
/// calling thread takes a spinner back only once `work` has returned (and one that runs
/// on the calling thread ends at once, whatever the order). On one thread, or outside a
/// pool, `work` simply runs. A loop inlined into `work` reads the fields it captured
/// through the closure (the wrapped counting sort took 13 % more instructions so): wrap a
/// call of a function that takes them as arguments.
#[inline(always)]
pub fn with_threads_spinning<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    use std::sync::atomic::AtomicBool;
    let threads = rayon::current_num_threads();
    let caller = rayon::current_thread_index();
    if threads < 2 || caller.is_none() {
        return work();
    }
    let done = AtomicBool::new(false);
    with_spinners(threads - 1, work, &done, caller)
}

/// `work` with `k` spinners (`with_threads_spinning`): each a `rayon::join`'s second half,
/// spinning until `done`, which `work`'s side sets when it returns.
fn with_spinners<R: Send>(
    k: usize,
    work: impl FnOnce() -> R + Send,
    done: &std::sync::atomic::AtomicBool,
    caller: Option<usize>,
) -> R {
    use std::sync::atomic::Ordering;
    if k == 0 {
        let r = work();
        done.store(true, Ordering::Release);
        return r;
    }
    let spin = || {
        if rayon::current_thread_index() != caller {
            while !done.load(Ordering::Acquire) {
                std::hint::spin_loop();
            }
        }
    };
    rayon::join(|| with_spinners(k - 1, work, done, caller), spin).0
}

/// Entry j of an optional chunk (`par_opt_chunks_mut`).
#[inline(always)]
pub fn opt_slot<'a, T>(chunk: &'a mut Option<&mut [T]>, j: usize) -> Option<&'a mut T> {
    chunk.as_deref_mut().map(|s| &mut s[j])
}

/// Reusable buffer for in-place permutations (one flag per particle: no array is copied).
#[derive(Default, Debug, Clone)]
pub struct PermuteScratch {
    visited: Vec<bool>,
}

impl PermuteScratch {
    /// Heap bytes of the flags.
    pub fn heap_bytes(&self) -> usize {
        self.visited.capacity()
    }
}

/// Applies `perm` in place to the first perm.len() entries of `data` (new index i takes old
/// index perm[i]) by following its cycles; `scratch` holds the visited flags, so nothing is
/// allocated after the first call.
/// An empty `data` (the buffer of a physics the scene lacks, see `par_opt_chunks_mut`) stays empty.
pub fn permute<T: Copy>(data: &mut [T], perm: &[u32], scratch: &mut PermuteScratch) {
    if data.is_empty() {
        return;
    }
    let n = perm.len();
    let visited = &mut scratch.visited;
    visited.clear();
    visited.resize(n, false);
    for start in 0..n {
        if visited[start] {
            continue;
        }
        let tmp = data[start];
        let mut j = start;
        loop {
            visited[j] = true;
            let k = perm[j] as usize;
            if k == start {
                data[j] = tmp;
                break;
            }
            data[j] = data[k];
            j = k;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `with_threads_spinning` returns its work's value on one, two and four threads and
    /// outside any pool, also when the work itself runs parallel loops in the pool and
    /// when it is called from inside a parallel loop (spinners on busy threads), and the
    /// spinners end with the work (the call returns; a spinner that never saw `done`
    /// would hang the test).
    #[test]
    fn spinning_threads_leave_the_work_and_its_result_alone() {
        let sum = |n: u64| (0..n).into_par_iter().map(|i| i * i).sum::<u64>();
        let expected = sum(10_000);
        assert_eq!(with_threads_spinning(|| sum(10_000)), expected);
        for threads in [1, 2, 4] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                assert_eq!(with_threads_spinning(|| 6 * 7), 42);
                assert_eq!(with_threads_spinning(|| sum(10_000)), expected);
                let inner: Vec<u64> = (0..16u64)
                    .into_par_iter()
                    .map(|k| with_threads_spinning(|| sum(100 + k)))
                    .collect();
                let direct: Vec<u64> = (0..16u64).map(|k| sum(100 + k)).collect();
                assert_eq!(inner, direct);
            });
        }
    }

    #[test]
    fn in_place_permutation_gathers() {
        let perm = [3u32, 0, 4, 1, 2, 5];
        let mut d = [10, 11, 12, 13, 14, 15, 99];
        permute(&mut d, &perm, &mut PermuteScratch::default());
        assert_eq!(d, [13, 10, 14, 11, 12, 15, 99]);
    }
}
