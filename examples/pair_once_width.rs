//! Would a pair-once loop pay for a body as wide as the engine's? (issue 2's speed item)
//!
//! `examples/pair_floor.rs` measured a pair-once loop on a minimal body of three sums. The
//! engine's planar liquid body (`simulation::liquid_pairs`, `Form::Planar`) gathers eight
//! fields of each neighbour and keeps eleven sums, so a pair-once loop must add about as
//! many values to each b. This example times both on the dam-break's density of
//! neighbours (a jittered 200 x 141 lattice in cell order, Wendland C2, h = 1.3 dx), one
//! thread, with the engine's own lanes (`F4`, `V4`) and kernel lanes:
//! - `gather`: every pair twice, the engine's batched filter (`for_each_neighbour_batch`)
//!   and the pair terms four at a time into the lane sums of a (as the engine does);
//! - `once`: every pair once, over the grid's later candidates
//!   (`for_each_later_candidate`, filtered into a batch without a branch), the pair terms
//!   four at a time without the particles' areas; a's share scaled by V_b into a's lane
//!   sums, b's by V_a transposed pair by pair (`F4::transpose4`) and added to b's sixteen
//!   accumulators, four at a time (`F4::add_to`).
//!
//! Both compute the same sums (checked to rounding). `once` uses the velocity gradient
//! V_b v_ab (x) grad W (three sums) for the renormalised divergence L_a : (...), applied
//! at the end, where `gather` applies L_a per pair. Run
//! `cargo run --release --example pair_once_width [gather|once|price-scatter]` (the first
//! two by default; `price-scatter` is `once` without b's share, wrong sums, a price tag);
//! `REPS=2 valgrind --tool=callgrind` on each gives their instruction counts.
//!
//! Measured (session 23, 2-vCPU EPYC, loaded host; 28,200 particles, 40 candidates and
//! 19.7 neighbours each): instructions per particle and pass, `gather` 2,254, `once` 1,908
//! (-15 %; callgrind counts `once`'s 3.6 MB accumulator fill per pass byte by byte, taken
//! out), of which b's share 362 (about 125 per chunk of four pairs: the V_a scaling, the
//! masks, four transposes and sixteen four-wide adds); time per particle in three
//! alternated runs: 357/326, 257/233, 371/332 ns (`once` 9-10 % faster). The engine's
//! `gather` has 2,345 instructions per liquid particle, close to this one's; a pair-once
//! engine would add to `once` the walls' traversal (their pairs with earlier liquid
//! particles), the kinds' masks on b's side, the bands that keep two threads
//! deterministic, and 13 accumulators per particle (the memory bar leaves 27 bytes). So
//! the pair-once loop would buy at most about 10 % of the force pass, which is why the
//! engine keeps its gather (docs/pair-once-plan.md, session 23).
// the loops run over particle and accumulator numbers, which index several arrays
#![allow(clippy::needless_range_loop)]
use cavisph::kernel::{Kernel, KernelEval};
use cavisph::lanes::{GroupMasks, F4, LANES, V4};
use cavisph::neighbours::{CellGrid, NeighbourBuffer};
use glam::DVec2;
use std::time::Instant;

const REPS: usize = 40;
const C0: f64 = 62.64;

/// The fields the planar body reads of a particle, in cell order.
struct Fields {
    x: Vec<DVec2>,
    v: Vec<DVec2>,
    rho: Vec<f64>,
    p: Vec<f64>,
    area: Vec<f64>,
    c: Vec<f64>,
    alpha: Vec<f64>,
    grad: Vec<DVec2>,
    lmat: Vec<[f64; 3]>,
    h: f64,
    ke: KernelEval,
    grid: CellGrid,
}

/// Deterministic numbers in [-0.5, 0.5): the generator and lattice of examples/pair_floor.rs
/// (copied: examples share no module), so that both measure the same particles.
fn jitter(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

fn fields() -> Fields {
    let dx = 0.01;
    let h = 1.3 * dx;
    let (nx, ny) = (200, 141);
    let mut seed = 1u64;
    let mut x = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b) = (0.1 * jitter(&mut seed), 0.1 * jitter(&mut seed));
            x.push(DVec2::new(
                (i as f64 + 0.5 + a) * dx,
                (j as f64 + 0.5 + b) * dx,
            ));
        }
    }
    let mut grid = CellGrid::default();
    grid.set_bounds(
        DVec2::splat(-0.05),
        DVec2::new(nx as f64 * dx + 0.05, ny as f64 * dx + 0.05),
        2.0 * h,
    );
    grid.build(&x);
    let x: Vec<DVec2> = grid.order().iter().map(|&k| x[k as usize]).collect();
    grid.build(&x);
    let n = x.len();
    let mut r = || jitter(&mut seed);
    let rho: Vec<f64> = (0..n).map(|_| 1000.0 + r()).collect();
    Fields {
        v: (0..n).map(|_| DVec2::new(r(), r())).collect(),
        p: rho
            .iter()
            .map(|r| 1e4 * ((r / 1000.0f64).powi(7) - 1.0))
            .collect(),
        area: (0..n).map(|_| dx * dx * (1.0 + 0.01 * r())).collect(),
        c: (0..n).map(|_| C0 * (1.0 + 0.01 * r())).collect(),
        alpha: vec![0.01; n],
        grad: (0..n).map(|_| DVec2::new(r(), r())).collect(),
        lmat: (0..n)
            .map(|_| [1.0 + 0.01 * r(), 0.01 * r(), 1.0 + 0.01 * r()])
            .collect(),
        rho,
        x,
        h,
        ke: KernelEval::new(Kernel::WendlandC2, h),
        grid,
    }
}

/// Four b's fields.
struct Lanes {
    xb: V4,
    vb: V4,
    area: F4,
    p: F4,
    rho: F4,
    c: F4,
    alpha: F4,
    grad: V4,
}

impl Fields {
    #[inline(always)]
    fn gather(&self, b: [usize; LANES]) -> Lanes {
        let f = |s: &[f64]| F4::new(b.map(|j| s[j]));
        Lanes {
            xb: V4::from_points(b.map(|j| self.x[j])),
            vb: V4::from_points(b.map(|j| self.v[j])),
            area: f(&self.area),
            p: f(&self.p),
            rho: f(&self.rho),
            c: f(&self.c),
            alpha: f(&self.alpha),
            grad: V4::from_points(b.map(|j| self.grad[j])),
        }
    }

    /// The planar body's terms without the neighbour's area (force, viscous force,
    /// velocity gradient v_ab (x) grad W as xx, xy + yx, yy, moments, density gradient,
    /// diffusion): 13 values per pair.
    #[inline(always)]
    fn terms(&self, a: usize, d: &Lanes) -> [F4; 13] {
        let (xa, va) = (self.x[a], self.v[a]);
        let xab = V4::splat(xa) - d.xb;
        let r2 = xab.dot(xab);
        let (_, f) = self.ke.wendland_lanes(r2);
        let gw = xab.scale(f);
        let vab = V4::splat(va) - d.vb;
        let mu = self.h * vab.dot(xab).min_with(0.0) / (r2 + 0.01 * self.h * self.h);
        let (c_bar, rho_bar) = (0.5 * (self.c[a] + d.c), 0.5 * (self.rho[a] + d.rho));
        let q = rho_bar * (-(0.5 * (self.alpha[a] + d.alpha)) * c_bar * mu);
        let force = gw.scale(self.p[a] + d.p + q);
        let visc = gw.scale(q);
        let psi = -2.0 * (d.rho - self.rho[a]) - (V4::splat(self.grad[a]) + d.grad).dot(xab);
        let gr = xab.scale(f * (d.rho - self.rho[a]));
        [
            force.x,
            force.y,
            visc.x,
            visc.y,
            vab.x * gw.x,
            vab.x * gw.y + vab.y * gw.x,
            vab.y * gw.y,
            f * xab.x * xab.x,
            f * xab.x * xab.y,
            f * xab.y * xab.y,
            gr.x,
            gr.y,
            f * psi,
        ]
    }
}

/// The signs of b's share of each term (grad W_ba = -grad W_ab, x_ba = -x_ab, v_ba = -v_ab).
const B_SIGN: [f64; 13] = [
    -1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0,
];

/// A particle's 13 sums and its checksum share.
fn share(s: &[f64], l: [f64; 3]) -> f64 {
    let div = l[0] * s[4] + l[1] * s[5] + l[2] * s[6];
    s[0] + 0.3 * s[1] + 7.0 * s[2] - s[3] + 1e3 * div + s[7] - 2.0 * s[8]
        + 3.0 * s[9]
        + 1e-3 * (s[10] - s[11])
        + s[12]
}

/// Every pair twice, as the engine: the batched filter, a's lane sums.
fn gather(fl: &Fields, out: &mut [[[f64; 4]; 4]]) -> f64 {
    let s2 = 4.0 * fl.h * fl.h;
    let mut room = NeighbourBuffer::default();
    for a in 0..fl.x.len() {
        let mut sums = [F4::default(); 13];
        fl.grid
            .for_each_neighbour_batch(fl.x[a], a, s2, &mut room, |nb, len| {
                let mut valid = GroupMasks::new(len);
                for chunk in nb.chunks_exact(LANES) {
                    let m = valid.next_group();
                    let b: [usize; LANES] = std::array::from_fn(|l| chunk[l] as usize);
                    let d = fl.gather(b);
                    let t = fl.terms(a, &d);
                    for (s, t) in sums.iter_mut().zip(t) {
                        *s += (t * d.area).select(m);
                    }
                }
            });
        for (k, s) in sums.iter().enumerate() {
            out[a][k / 4][k % 4] = s.sum();
        }
    }
    (0..fl.x.len())
        .map(|a| share(out[a].as_flattened(), fl.lmat[a]))
        .sum()
}

/// Every pair once: the later candidates, a's share into its lane sums, b's added to its
/// accumulators four values at a time.
fn once<const SCATTER: bool>(fl: &Fields, out: &mut [[[f64; 4]; 4]]) -> f64 {
    let s2 = 4.0 * fl.h * fl.h;
    out.fill([[0.0; 4]; 4]);
    let mut idx = [0u32; 128];
    for c in 0..fl.grid.n_cells() {
        for a in fl.grid.cell_range(c) {
            let xa = fl.x[a];
            let mut len = 0;
            fl.grid.for_each_later_candidate(c, a, |b| {
                idx[len] = b as u32;
                len += usize::from((xa - fl.x[b]).length_squared() < s2);
            });
            let padded = len.next_multiple_of(LANES);
            idx[len..padded].fill(a as u32);
            let mut sums = [F4::default(); 13];
            let va = F4::splat(fl.area[a]);
            let mut valid = GroupMasks::new(len);
            for chunk in idx[..padded].chunks_exact(LANES) {
                let m = valid.next_group();
                let b: [usize; LANES] = std::array::from_fn(|l| chunk[l] as usize);
                let d = fl.gather(b);
                let t = fl.terms(a, &d);
                for k in 0..13 {
                    sums[k] += (t[k] * d.area).select(m);
                }
                if !SCATTER {
                    continue;
                }
                // b's share four terms at a time: scaled by V_a, transposed to one
                // register per b, added to b's accumulators
                for g in 0..4 {
                    let tb: [F4; LANES] = std::array::from_fn(|i| {
                        let k = 4 * g + i;
                        if k < 13 {
                            (t[k] * (va * B_SIGN[k])).select(m)
                        } else {
                            F4::default()
                        }
                    });
                    let per_b = F4::transpose4(tb);
                    for (l, &bl) in b.iter().enumerate() {
                        per_b[l].add_to(&mut out[bl][g]);
                    }
                }
            }
            for (k, s) in sums.iter().enumerate() {
                out[a][k / 4][k % 4] += s.sum();
            }
        }
    }
    (0..fl.x.len())
        .map(|a| share(out[a].as_flattened(), fl.lmat[a]))
        .sum()
}

fn time(label: &str, n: usize, mut f: impl FnMut() -> f64) -> f64 {
    let t = Instant::now();
    let mut check = 0.0;
    let reps = std::env::var("REPS").map_or(REPS, |r| r.parse().expect("REPS"));
    for _ in 0..reps {
        check = f();
    }
    let el = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "{label}: {:.1} ns/particle, {:.2} M particles/s (checksum {check:.12e})",
        el / n as f64 * 1e9,
        n as f64 / el / 1e6
    );
    check
}

fn main() {
    let fl = fields();
    let n = fl.x.len();
    let which = std::env::args().nth(1).unwrap_or_default();
    let mut out = vec![[[0.0; 4]; 4]; n];
    if which == "gather" || which.is_empty() {
        time("gather (every pair twice)", n, || gather(&fl, &mut out));
    }
    if which == "once" || which.is_empty() {
        time("once (every pair once)", n, || once::<true>(&fl, &mut out));
    }
    if which == "price-scatter" {
        time("once without b's share (a price tag)", n, || {
            once::<false>(&fl, &mut out)
        });
    }
}
