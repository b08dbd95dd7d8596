//! The cost floor of a gather pair loop on this machine, for the speed item of issue 2.
//!
//! `cargo run --release --example pair_floor` times, on one thread, three loops over the
//! dam-break benchmark's density of neighbours (a jittered 200 x 141 lattice, Wendland C2,
//! h = 1.3 dx, cavisph's own cell grid and kernel):
//! - (a) visit every candidate, test the distance, sum W over the neighbours;
//! - (b) the same without a branch (the kernel clamped to zero outside its support);
//! - (c) a minimal weakly-compressible body: symmetric pressure, Monaghan viscosity,
//!   continuity and a Molteni–Colagrossi density diffusion (the terms of a DualSPHysics
//!   step, none of cavisph's renormalisation, axis or energy terms);
//! - (d) the body of (c) in two phases: the neighbours into a stack buffer, then the pair
//!   terms four at a time over plain arrays, so that the compiler vectorises them (build
//!   with AVX2 where the CPU has it: .cargo/config.toml builds for the native CPU);
//! - (f) the body of (c) once per pair (its terms added to both particles, over the cell
//!   grid's half candidate sets), one thread: the floor of a pair-once scheme; its checksum
//!   equals that of (c) to rounding;
//! - (g) (f) with its pair terms four at a time as in (d) (the scatter to b scalar), on
//!   the particles sorted by cell as the engine keeps them;
//! - (h) loop (g) run by rayon on 1 and 2 threads, deterministic: the particles in cell
//!   order, the cell rows in bands of two, the even bands in parallel and then the odd
//!   ones (a band's pairs write into itself and the band above only); the checksums of
//!   1 and 2 threads are bitwise equal;
//! - (e) loop (a) run by rayon on a pool of 1 and of 2 threads: the machine's own parallel
//!   efficiency for a loop with no serial part, to read the bench's 2-thread figure against.
//!
//! No full time step of a gather scheme can be faster than (a): it is the neighbour visit
//! and one kernel evaluation per pair, nothing else. Compare its particles per second with
//! `cavisph bench --case dam-break --threads 1` run back to back.
use cavisph::kernel::{Kernel, KernelEval};
use cavisph::neighbours::CellGrid;
use glam::DVec2;
use rayon::prelude::*;
use std::time::Instant;

const REPS: usize = 40;

struct Lattice {
    x: Vec<DVec2>,
    v: Vec<DVec2>,
    rho: Vec<f64>,
    p: Vec<f64>,
    area: f64,
    h: f64,
    /// F(0) of Wendland C2 at h (grad W = F(r) x_ab, F = fnorm (1 - q/2)^3).
    fnorm: f64,
    grid: CellGrid,
}

/// The minimal body's constants: the dam-break bench's c0 (10 sqrt(2 g H), H = 2 m), the
/// viscosity alpha and the diffusion delta.
const C0: f64 = 62.64;
const ALPHA: f64 = 0.01;
const DELTA: f64 = 0.1;

/// What a pair term needs of one particle.
#[derive(Clone, Copy)]
struct State {
    v: DVec2,
    rho: f64,
    p: f64,
}

impl Lattice {
    fn state(&self, i: usize) -> State {
        State {
            v: self.v[i],
            rho: self.rho[i],
            p: self.p[i],
        }
    }

    /// The squared support radius (2h)^2.
    fn support2(&self) -> f64 {
        4.0 * self.h * self.h
    }

    /// The viscosity's and the diffusion's regulariser 0.01 h^2.
    fn eta2(&self) -> f64 {
        0.01 * self.h * self.h
    }

    /// A particle's share of the checksum: -f_x / rho + rho div + delta h c0 diff.
    fn total(&self, rho: f64, f: DVec2, div: f64, diff: f64) -> f64 {
        (-f / rho).x + rho * div + DELTA * self.h * C0 * diff
    }

    /// The minimal body's terms of pair (a, b) for particle a, with grad W = f x_ab: the
    /// pressure and viscous force V (p_a + p_b + q) grad W, the divergence V v_ab . grad W
    /// and the Molteni–Colagrossi diffusion V 2 (rho_b - rho_a) x_ab . grad W / (r^2 + eta^2).
    /// For b the same terms hold with -f, +div and -diff (equal areas).
    #[inline(always)]
    fn pair_terms(&self, a: State, b: State, xab: DVec2, r2: f64, f: f64) -> (DVec2, f64, f64) {
        let (gw, vab, eta2) = (xab * f, a.v - b.v, self.eta2());
        let vx = vab.dot(xab);
        let q = if vx < 0.0 {
            -ALPHA * C0 * self.h * vx / (r2 + eta2) * 0.5 * (a.rho + b.rho)
        } else {
            0.0
        };
        (
            gw * (self.area * (a.p + b.p + q)),
            self.area * vab.dot(gw),
            self.area * 2.0 * (b.rho - a.rho) * xab.dot(gw) / (r2 + eta2),
        )
    }

    /// The terms of `pair_terms` for up to four neighbours `nb` of particle a at once, over
    /// plain arrays that the compiler vectorises (the kernel clamped, lanes past
    /// `nb.len()` zero): per lane the force's x and y, the divergence and the diffusion,
    /// returned and added to a's lane sums `sum`.
    #[inline(always)]
    fn lane_terms(
        &self,
        xa: DVec2,
        a: State,
        nb: &[usize],
        sum: &mut [[f64; 4]; 4],
    ) -> [[f64; 4]; 4] {
        let (inv_h, eta2) = (1.0 / self.h, self.eta2());
        let (mut rx, mut ry, mut ux, mut uy) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
        let (mut rb, mut pb, mut on) = ([a.rho; 4], [-a.p; 4], [0.0; 4]);
        for (lane, &b) in nb.iter().enumerate() {
            let (xab, vab) = (xa - self.x[b], a.v - self.v[b]);
            (rx[lane], ry[lane], ux[lane], uy[lane]) = (xab.x, xab.y, vab.x, vab.y);
            (rb[lane], pb[lane], on[lane]) = (self.rho[b], self.p[b], 1.0);
        }
        let mut t = [[0.0; 4]; 4];
        for lane in 0..4 {
            let r2 = rx[lane] * rx[lane] + ry[lane] * ry[lane];
            let q = r2.sqrt() * inv_h;
            let s = (1.0 - 0.5 * q).max(0.0);
            let fk = self.fnorm * s * s * s * on[lane];
            let vx = ux[lane] * rx[lane] + uy[lane] * ry[lane];
            let visc =
                (-ALPHA * C0 * self.h * vx.min(0.0) / (r2 + eta2)) * 0.5 * (a.rho + rb[lane]);
            let coef = self.area * (a.p + pb[lane] + visc) * fk;
            t[0][lane] = coef * rx[lane];
            t[1][lane] = coef * ry[lane];
            t[2][lane] = self.area * vx * fk;
            t[3][lane] = self.area * 2.0 * (rb[lane] - a.rho) * r2 * fk / (r2 + eta2);
            for (s, t) in sum.iter_mut().zip(&t) {
                s[lane] += t[lane];
            }
        }
        t
    }
}

/// Deterministic numbers in [-0.5, 0.5) (a linear congruential generator).
fn jitter(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

fn lattice() -> Lattice {
    let dx = 0.01;
    let h = 1.3 * dx;
    let (nx, ny) = (200, 141);
    let mut seed = 1u64;
    let mut x = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let dxi = 0.1 * jitter(&mut seed);
            let dyi = 0.1 * jitter(&mut seed);
            x.push(DVec2::new(
                (i as f64 + 0.5 + dxi) * dx,
                (j as f64 + 0.5 + dyi) * dx,
            ));
        }
    }
    let n = x.len();
    let v = (0..n)
        .map(|_| DVec2::new(jitter(&mut seed), jitter(&mut seed)))
        .collect();
    let rho: Vec<f64> = (0..n).map(|_| 1000.0 + jitter(&mut seed)).collect();
    let p = rho
        .iter()
        .map(|r| 1e4 * ((r / 1000.0f64).powi(7) - 1.0))
        .collect();
    let mut grid = CellGrid::default();
    let lo = DVec2::splat(-0.05);
    let hi = DVec2::new(nx as f64 * dx + 0.05, ny as f64 * dx + 0.05);
    grid.set_bounds(lo, hi, 2.0 * h);
    grid.build(&x);
    Lattice {
        x,
        v,
        rho,
        p,
        area: dx * dx,
        h,
        fnorm: KernelEval::new(Kernel::WendlandC2, h).w_and_f(0.0).1,
        grid,
    }
}

/// A particle's sums of (f)-(h): pressure force, velocity divergence, density diffusion.
#[derive(Clone, Copy, Default)]
struct Pair {
    f: DVec2,
    div: f64,
    diff: f64,
}

/// The lattice with its particles in cell order (index = sort position).
fn sorted_by_cell(l: &Lattice) -> Lattice {
    let order = l.grid.order();
    let pick = |k: usize| order[k] as usize;
    let x: Vec<DVec2> = (0..order.len()).map(|k| l.x[pick(k)]).collect();
    let mut grid = l.grid.clone();
    grid.build(&x);
    Lattice {
        v: (0..order.len()).map(|k| l.v[pick(k)]).collect(),
        rho: (0..order.len()).map(|k| l.rho[pick(k)]).collect(),
        p: (0..order.len()).map(|k| l.p[pick(k)]).collect(),
        x,
        area: l.area,
        h: l.h,
        fnorm: l.fnorm,
        grid,
    }
}

/// Loop (g) over bands of two cell rows: the even bands in parallel, then the odd ones
/// (each band's writes stay inside itself and the band above); returns the checksum.
fn pair_once_bands(l: &Lattice, out: &mut [Pair]) -> f64 {
    let (nx, ny) = l.grid.dims();
    let row_start = |r: usize| {
        if r < ny {
            l.grid.cell_range(r * nx).start
        } else {
            l.x.len()
        }
    };
    let bands = ny.div_ceil(2);
    out.fill(Pair::default());
    for parity in [0, 1] {
        // the slices [start of band b, start of band b + 2) for b of this parity
        let mut rest = &mut out[..];
        let mut offset = 0;
        let mut chunks = Vec::new();
        for b in (parity..bands).step_by(2) {
            let (lo, hi) = (row_start(2 * b), row_start(2 * b + 4));
            let (_, tail) = rest.split_at_mut(lo - offset);
            let (chunk, tail) = tail.split_at_mut(hi - lo);
            chunks.push((b, lo, chunk));
            rest = tail;
            offset = hi;
        }
        chunks.into_par_iter().for_each(|(b, lo, chunk)| {
            for r in 2 * b..(2 * b + 2).min(ny) {
                for c in r * nx..(r + 1) * nx {
                    for k in l.grid.cell_range(c) {
                        band_particle(l, c, k, lo, chunk);
                    }
                }
            }
        });
    }
    checksum(l, out)
}

/// The checksum of (c) from the particles' sums.
fn checksum(l: &Lattice, out: &[Pair]) -> f64 {
    out.iter()
        .zip(&l.rho)
        .map(|(o, &r)| l.total(r, o.f, o.div, o.diff))
        .sum()
}

/// The pairs of the particle at sort position k (= its index) with its later candidates,
/// four at a time as in (g), into `chunk` (which starts at index `lo`).
fn band_particle(l: &Lattice, c: usize, k: usize, lo: usize, chunk: &mut [Pair]) {
    let (a, s2) = (k, l.support2());
    let (xa, sa) = (l.x[a], l.state(a));
    let mut idx = [0usize; 128];
    let mut len = 0;
    l.grid.for_each_later_candidate(c, k, |b| {
        idx[len] = b;
        len += usize::from((xa - l.x[b]).length_squared() < s2);
    });
    let mut sum = [[0.0; 4]; 4];
    for nb in idx[..len].chunks(4) {
        let t = l.lane_terms(xa, sa, nb, &mut sum);
        for (lane, &b) in nb.iter().enumerate() {
            let o = &mut chunk[b - lo];
            o.f -= DVec2::new(t[0][lane], t[1][lane]);
            o.div += t[2][lane];
            o.diff -= t[3][lane];
        }
    }
    let [fx, fy, div, diff] = sum.map(|s| s.iter().sum::<f64>());
    let o = &mut chunk[a - lo];
    o.f += DVec2::new(fx, fy);
    o.div += div;
    o.diff += diff;
}

/// Runs `f` REPS times and prints ns per particle and particles per second.
fn time(label: &str, n: usize, mut f: impl FnMut() -> f64) {
    let t = Instant::now();
    let mut check = 0.0;
    for _ in 0..REPS {
        check += f();
    }
    let el = t.elapsed().as_secs_f64() / REPS as f64;
    println!(
        "{label}: {:.1} ns/particle, {:.2} M particles/s (checksum {check:.6e})",
        el / n as f64 * 1e9,
        n as f64 / el / 1e6
    );
}

fn main() {
    let l = lattice();
    let (x, n, h) = (&l.x, l.x.len(), l.h);
    let s2 = l.support2();
    let ke = KernelEval::new(Kernel::WendlandC2, h);
    let (mut cand, mut nb) = (0usize, 0usize);
    for a in 0..n {
        l.grid.for_each_candidate(x[a], |b| {
            cand += 1;
            nb += usize::from(b != a && (x[a] - x[b]).length_squared() < s2);
        });
    }
    println!(
        "particles {n}, candidates per particle {:.1}, neighbours per particle {:.1}",
        cand as f64 / n as f64,
        nb as f64 / n as f64
    );
    // (a): the neighbour visit and one kernel evaluation per pair, nothing else
    let sum_w = |xa: DVec2| {
        let mut sum = 0.0;
        l.grid.for_each_candidate(xa, |b| {
            let r2 = (xa - x[b]).length_squared();
            if r2 < s2 && r2 > 0.0 {
                sum += ke.w_and_f(r2.sqrt()).0;
            }
        });
        sum
    };
    time("(a) sum W", n, || x.iter().map(|&xa| sum_w(xa)).sum());
    let inv_h = 1.0 / h;
    let w0 = ke.w_and_f(0.0).0;
    time("(b) sum W, branch-free", n, || {
        let mut total = 0.0;
        for &xa in x {
            let mut sum = 0.0;
            l.grid.for_each_candidate(xa, |b| {
                let q = (xa - x[b]).length() * inv_h;
                let s = (1.0 - 0.5 * q).max(0.0);
                let s2 = s * s;
                sum += s2 * s2 * (1.0 + 2.0 * q);
            });
            total += sum * w0 - w0;
        }
        total
    });
    time("(c) minimal WCSPH body", n, || {
        let mut total = 0.0;
        for a in 0..n {
            let (xa, sa) = (x[a], l.state(a));
            let (mut f, mut div, mut diff) = (DVec2::ZERO, 0.0, 0.0);
            l.grid.for_each_candidate(xa, |b| {
                let xab = xa - x[b];
                let r2 = xab.length_squared();
                if r2 >= s2 || b == a {
                    return;
                }
                let (fp, dv, df) = l.pair_terms(sa, l.state(b), xab, r2, ke.w_and_f(r2.sqrt()).1);
                f += fp;
                div += dv;
                diff += df;
            });
            total += l.total(sa.rho, f, div, diff);
        }
        total
    });
    // (d) the same body in two phases: the neighbours' indices into a stack buffer, then
    // the pair terms four at a time over plain arrays (auto-vectorised)
    time("(d) minimal WCSPH body, batched by 4", n, || {
        let mut total = 0.0;
        let mut idx = [0usize; 128];
        for a in 0..n {
            let (xa, sa) = (x[a], l.state(a));
            let mut k = 0;
            l.grid.for_each_candidate(xa, |b| {
                idx[k] = b;
                k += usize::from((xa - x[b]).length_squared() < s2 && b != a);
            });
            let mut sum = [[0.0; 4]; 4];
            for nb in idx[..k].chunks(4) {
                l.lane_terms(xa, sa, nb, &mut sum);
            }
            let [fx, fy, div, diff] = sum.map(|s| s.iter().sum::<f64>());
            total += l.total(sa.rho, DVec2::new(fx, fy), div, diff);
        }
        total
    });
    // (f) the body of (c) once per pair: each pair's terms are computed once and added to
    // both particles (Newton's third law), over the half candidate sets of the cell grid
    let mut out = vec![Pair::default(); n];
    time("(f) minimal WCSPH body, once per pair", n, || {
        out.fill(Pair::default());
        for c in 0..l.grid.n_cells() {
            for k in l.grid.cell_range(c) {
                let a = l.grid.order()[k] as usize;
                let (xa, sa) = (x[a], l.state(a));
                let (mut f, mut div, mut diff) = (DVec2::ZERO, 0.0, 0.0);
                l.grid.for_each_later_candidate(c, k, |b| {
                    let xab = xa - x[b];
                    let r2 = xab.length_squared();
                    if r2 >= s2 {
                        return;
                    }
                    let fk = ke.w_and_f(r2.sqrt()).1;
                    let (fp, dv, df) = l.pair_terms(sa, l.state(b), xab, r2, fk);
                    f += fp;
                    div += dv;
                    diff += df;
                    let o = &mut out[b];
                    o.f -= fp;
                    o.div += dv;
                    o.diff -= df;
                });
                let o = &mut out[a];
                o.f += f;
                o.div += div;
                o.diff += diff;
            }
        }
        checksum(&l, &out)
    });
    // (g) (f) with the pair terms four at a time as in (d), on the particles sorted by cell
    // (as the engine keeps them): the floor of a pair-once scheme whose pair arithmetic the
    // compiler vectorises (the scatter to b stays scalar)
    let sorted = sorted_by_cell(&l);
    time(
        "(g) minimal WCSPH body, once per pair, batched by 4",
        n,
        || {
            out.fill(Pair::default());
            for c in 0..sorted.grid.n_cells() {
                for k in sorted.grid.cell_range(c) {
                    band_particle(&sorted, c, k, 0, &mut out);
                }
            }
            checksum(&sorted, &out)
        },
    );
    // (h) loop (g) in parallel and deterministic: the cell rows in bands of two; a band's
    // pairs reach at most two rows up, into the next band only, so the even bands run in
    // parallel, then the odd ones, each writing a disjoint slice
    let mut sums = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut out = vec![Pair::default(); n];
        time(
            &format!("(h) loop (g) on bands of cell rows, {threads} thread(s)"),
            n,
            || pool.install(|| pair_once_bands(&sorted, &mut out)),
        );
        sums.push(
            pool.install(|| pair_once_bands(&sorted, &mut out))
                .to_bits(),
        );
    }
    println!(
        "(h) checksums of 1 and 2 threads bitwise equal: {}",
        sums[0] == sums[1]
    );
    // (e) loop (a) in parallel, on pools of 1 and 2 threads
    let mut rates = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let t = Instant::now();
        let mut check = 0.0;
        for _ in 0..REPS {
            check += pool.install(|| x.par_iter().map(|&xa| sum_w(xa)).sum::<f64>());
        }
        let rate = (n * REPS) as f64 / t.elapsed().as_secs_f64();
        println!(
            "(e) sum W, rayon, {threads} thread(s): {:.2} M particles/s (checksum {check:.6e})",
            rate / 1e6
        );
        rates.push(rate);
    }
    println!(
        "(e) parallel efficiency on 2 threads: {:.0} %",
        100.0 * rates[1] / (2.0 * rates[0])
    );
}
