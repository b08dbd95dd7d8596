//! What a boundary particle gathers from its neighbours: the sums of the Adami et al. (2012)
//! wall pressure from its liquid neighbours (`WallSums`, boundary::wall), and, with kernel
//! correction, the moments of all its neighbours for its renormalisation matrix
//! (`Simulation::boundary_pass`; a solid particle's extrapolated liquid pressure takes the
//! same sums, `Simulation::extrapolate_solid_pressure`).
//!
//! Batched: the candidates filtered four at a time (`CellGrid::for_each_neighbour_batch`),
//! the kernel of four neighbours in lanes (`KernelEval::w_and_f_lanes`), the sums then
//! added neighbour by neighbour in the neighbours' order, so that they are bitwise those of
//! the scalar loop over `CellGrid::for_each_neighbour` that this replaced
//! (`batched_sums_are_the_scalar_ones`). That loop took half of a dam-break step's boundary
//! pass for the 2 % of its particles that search: a branch per candidate and a square root
//! per liquid neighbour.

use crate::boundary::wall::WallSums;
use crate::kernel::KernelEval;
use crate::lanes::{GroupMasks, F4, LANES, M4};
use crate::neighbours::{CellGrid, NeighbourBuffer};
use crate::particles::Kind;
use crate::physics::eos::Tait;
use glam::DVec2;

/// The per-particle fields the sums read (owned and halo particles, the grid's indexing).
#[derive(Clone, Copy)]
pub(super) struct BoundaryFields<'a> {
    pub x: &'a [DVec2],
    pub kind: &'a [Kind],
    /// Pressure, Pa.
    pub p: &'a [f64],
    /// Density, kg/m^3.
    pub rho: &'a [f64],
    /// Area in the computational plane, m^2 (the moments' weights).
    pub area: &'a [f64],
}

/// Calls `pair(b, x - x_b, W, F, liquid)` for the neighbours b != `skip` of x (within
/// sqrt(`r2_max`)) in the neighbours' order: every one with `all`, the liquid ones only
/// otherwise (`ALL`, a constant: each caller's loop compiled for its own case). The
/// candidates filtered four at a time (`CellGrid::for_each_neighbour_batch`) and the kernel
/// of four neighbours in lanes (`KernelEval::w_and_f_lanes`, each lane `w_and_f(sqrt(r^2))`
/// bitwise); a group without a neighbour to pass is skipped whole.
#[inline(always)]
fn for_each_neighbour_kernel<const ALL: bool>(
    grid: &CellGrid,
    ke: &KernelEval,
    f: &BoundaryFields,
    (skip, x): (usize, DVec2),
    r2_max: f64,
    mut pair: impl FnMut(usize, DVec2, f64, f64, bool),
) {
    let mut room = NeighbourBuffer::default();
    grid.for_each_neighbour_batch(x, skip, r2_max, &mut room, |batch, len| {
        let mut in_batch = GroupMasks::new(len);
        for group in batch.chunks_exact(LANES) {
            let b: [usize; LANES] = std::array::from_fn(|l| group[l] as usize);
            let valid = in_batch.next_group();
            let liquid = valid.and(M4::from_flags(b.map(|b| f.kind[b] == Kind::Fluid)));
            let passed = if ALL { valid } else { liquid };
            if passed == M4(0) {
                continue;
            }
            let pos = b.map(|b| f.x[b]);
            // the filter's squared distances, (x - x_b).length_squared() in each lane
            let (w, fac) = ke.w_and_f_lanes(F4::distances2(x, &pos));
            let (w, fac) = (w.to_array(), fac.to_array());
            for l in (0..LANES).filter(|&l| passed.has(l)) {
                pair(b[l], x - pos[l], w[l], fac[l], liquid.has(l));
            }
        }
    });
}

/// The wall sums over the liquid neighbours of the particle `a` at `xa` (within
/// sqrt(`r2_max`)), and with `moments` the moment matrix -sum_b F_ab V_b x_ab x_ab^T
/// (xx, xy, yy) over all its neighbours b != a (`[0.0; 3]` without), each sum in the
/// neighbours' order.
#[inline]
pub(super) fn boundary_sums(
    grid: &CellGrid,
    ke: &KernelEval,
    f: BoundaryFields,
    (a, xa): (usize, DVec2),
    r2_max: f64,
    moments: bool,
) -> (WallSums, [f64; 3]) {
    let (mut sums, mut m) = (WallSums::default(), [0.0; 3]);
    let fields = (grid, ke, &f);
    if moments {
        neighbour_moments_and_sums::<true>(fields, (a, xa), r2_max, (&mut sums, &mut m));
    } else {
        neighbour_moments_and_sums::<false>(fields, (a, xa), r2_max, (&mut sums, &mut m));
    }
    (sums, m)
}

/// `boundary_sums`' loop, with the moments where `MOMENTS`.
#[inline(always)]
fn neighbour_moments_and_sums<const MOMENTS: bool>(
    (grid, ke, f): (&CellGrid, &KernelEval, &BoundaryFields),
    (a, xa): (usize, DVec2),
    r2_max: f64,
    (sums, m): (&mut WallSums, &mut [f64; 3]),
) {
    for_each_neighbour_kernel::<MOMENTS>(grid, ke, f, (a, xa), r2_max, |b, xab, w, fac, liquid| {
        if MOMENTS {
            let fv = fac * f.area[b];
            *m = [
                m[0] - fv * xab.x * xab.x,
                m[1] - fv * xab.x * xab.y,
                m[2] - fv * xab.y * xab.y,
            ];
        }
        if liquid {
            sums.add(f.p[b], f.rho[b], xab, w);
        }
    });
}

/// The wavemaker's sample of the outgoing invariant at the point `xs` (a shell particle's
/// sample point, on its ray inside the face): over the liquid particles b within
/// sqrt(`r2_max`) of xs, the kernel-weighted sums sum_b W V_b (v_b . n + F(c_b)) and
/// sum_b W V_b (F the Tait Riemann variable of b's sound speed), in the neighbours' order
/// (bitwise the scalar loop it replaced, `batched_sums_are_the_scalar_ones`).
#[inline]
pub(super) fn shell_sums(
    grid: &CellGrid,
    ke: &KernelEval,
    f: BoundaryFields,
    (v, c, tait): (&[DVec2], &[f64], &Tait),
    (xs, nrm): (DVec2, DVec2),
    r2_max: f64,
) -> (f64, f64) {
    let (mut jp, mut sw) = (0.0, 0.0);
    // a sample point is no particle: an index none has, so that the filter skips none
    let none = u32::MAX as usize;
    for_each_neighbour_kernel::<false>(grid, ke, &f, (none, xs), r2_max, |b, _, w, _, _| {
        let wv = w * f.area[b];
        jp += wv * (v[b].dot(nrm) + tait.riemann_f_from_sound_speed(c[b]));
        sw += wv;
    });
    (jp, sw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;
    use crate::random::unit;

    /// The scalar loop the batched sums replaced: every neighbour from
    /// `for_each_neighbour`, the kernel of sqrt(r^2) one at a time.
    fn scalar_sums(
        grid: &CellGrid,
        ke: &KernelEval,
        f: BoundaryFields,
        (a, xa): (usize, DVec2),
        r2_max: f64,
        moments: bool,
    ) -> (WallSums, [f64; 3]) {
        let (mut sums, mut m) = (WallSums::default(), [0.0; 3]);
        grid.for_each_neighbour(xa, r2_max, |b, xab, r2| {
            if b == a {
                return;
            }
            if moments {
                let fv = ke.w_and_f(r2.sqrt()).1 * f.area[b];
                m = [
                    m[0] - fv * xab.x * xab.x,
                    m[1] - fv * xab.x * xab.y,
                    m[2] - fv * xab.y * xab.y,
                ];
            }
            if f.kind[b] == Kind::Fluid {
                sums.add(f.p[b], f.rho[b], xab, ke.w_and_f(r2.sqrt()).0);
            }
        });
        (sums, m)
    }

    /// The scalar loop `shell_sums` replaced.
    fn scalar_shell_sums(
        grid: &CellGrid,
        ke: &KernelEval,
        f: BoundaryFields,
        (v, c, tait): (&[DVec2], &[f64], &Tait),
        (xs, nrm): (DVec2, DVec2),
        r2_max: f64,
    ) -> (f64, f64) {
        let (mut jp, mut sw) = (0.0, 0.0);
        grid.for_each_neighbour(xs, r2_max, |b, _, r2| {
            if f.kind[b] == Kind::Fluid {
                let w = ke.w_and_f(r2.sqrt()).0 * f.area[b];
                jp += w * (v[b].dot(nrm) + tait.riemann_f_from_sound_speed(c[b]));
                sw += w;
            }
        });
        (jp, sw)
    }

    /// The batched sums are the scalar ones, bitwise (every sum and moment), with and
    /// without moments, both kernels: random liquid and wall particles, one region dense
    /// enough that a particle has more candidates than a batch holds (the batch then
    /// passed on in mid-row), sums taken at every particle (liquid ones too: the filter
    /// must skip the particle itself); and the wavemaker's shell sums at random sample
    /// points.
    #[test]
    fn batched_sums_are_the_scalar_ones() {
        let mut seed = 21u64;
        let h = 0.013;
        for kernel in [Kernel::WendlandC2, Kernel::CubicSpline] {
            let ke = KernelEval::new(kernel, h);
            let r2_max = kernel.support(h).powi(2);
            for trial in 0..3 {
                // 1,500 particles in a 0.8 x 0.4 box (about 50 candidates each), a third of
                // them in a strip 0.05 wide at its left (about 500)
                let n = 1500;
                let x: Vec<DVec2> = (0..n)
                    .map(|i| {
                        let w = if i % 3 == 0 { 0.05 } else { 0.8 };
                        DVec2::new(unit(&mut seed) * w, unit(&mut seed) * 0.4)
                    })
                    .collect();
                let kind: Vec<Kind> = (0..n)
                    .map(|_| {
                        if unit(&mut seed) < 0.6 {
                            Kind::Fluid
                        } else {
                            Kind::Wall
                        }
                    })
                    .collect();
                let p: Vec<f64> = (0..n).map(|_| 1e6 * (unit(&mut seed) - 0.3)).collect();
                let rho: Vec<f64> = (0..n).map(|_| 990.0 + 20.0 * unit(&mut seed)).collect();
                let area: Vec<f64> = (0..n).map(|_| 1e-4 * (0.5 + unit(&mut seed))).collect();
                let f = BoundaryFields {
                    x: &x,
                    kind: &kind,
                    p: &p,
                    rho: &rho,
                    area: &area,
                };
                let v: Vec<DVec2> = (0..n)
                    .map(|_| DVec2::new(unit(&mut seed) - 0.5, unit(&mut seed) - 0.5))
                    .collect();
                let c: Vec<f64> = (0..n).map(|_| 1400.0 + 200.0 * unit(&mut seed)).collect();
                let tait = Tait::default();
                let mut grid = CellGrid::default();
                let (lo, hi) = crate::simulation::bounds(&x);
                grid.set_bounds(lo, hi, kernel.support(h));
                grid.build(&x);
                // the shell's sample points: anywhere in the box, not at a particle
                for _ in 0..n {
                    let xs = DVec2::new(0.8 * unit(&mut seed), 0.4 * unit(&mut seed));
                    let a = 2.0 * std::f64::consts::PI * unit(&mut seed);
                    let nrm = DVec2::new(a.cos(), a.sin());
                    let fields = (v.as_slice(), c.as_slice(), &tait);
                    let got = shell_sums(&grid, &ke, f, fields, (xs, nrm), r2_max);
                    let want = scalar_shell_sums(&grid, &ke, f, fields, (xs, nrm), r2_max);
                    assert_eq!(
                        [got.0.to_bits(), got.1.to_bits()],
                        [want.0.to_bits(), want.1.to_bits()],
                        "{kernel:?} {trial} shell at {xs}"
                    );
                }
                let (mut many, mut few) = (0, 0);
                for (a, &xa) in x.iter().enumerate() {
                    for moments in [false, true] {
                        let (s, m) = boundary_sums(&grid, &ke, f, (a, xa), r2_max, moments);
                        let (t, mt) = scalar_sums(&grid, &ke, f, (a, xa), r2_max, moments);
                        let bits = |s: &WallSums, m: &[f64; 3]| {
                            [s.pw, s.rxw.x, s.rxw.y, s.w, m[0], m[1], m[2]].map(f64::to_bits)
                        };
                        assert_eq!(bits(&s, &m), bits(&t, &mt), "{kernel:?} {trial} {a}");
                    }
                    let mut cands = 0;
                    grid.for_each_candidate(xa, |_| cands += 1);
                    let more = cands > crate::neighbours::NEIGHBOUR_BATCH;
                    (many, few) = (many + usize::from(more), few + usize::from(!more));
                }
                // both ways through the filter: one batch, and batches passed on in mid-row
                assert!(many > 200 && few > 200, "{many} and {few} particles");
            }
        }
    }
}
