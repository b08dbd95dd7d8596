//! The liquid's part of the one pair loop: for a liquid particle a, the terms of each pair
//! (a, b) in the momentum, continuity and diffusion sums and the renormalisation data for
//! the next evaluation (physics:: holds the equations, geometry:: the axisymmetric
//! weights), and their sums in a fixed order.
//!
//! Speed by design (issue 2): the neighbours arrive in batches of indices
//! (`CellGrid::for_each_neighbour_batch`), and the liquid pairs are evaluated four at a
//! time in `F4` lanes (crate::lanes: one AVX register per quantity), each lane the scalar
//! equation of one pair; the sums are kept per lane and the four lanes added in a fixed
//! order at the end, so the result does not depend on the thread count. Pairs with a solid
//! particle are masked out of the lanes and evaluated on their own (`solid_pair`), in the
//! visit order. On the dam-break bench the force pass fell from 1.02-1.05 s to 0.76-0.78 s
//! per 100 steps (one thread), on the medium bubble from 4.6 to 3.0 s per 40 steps. Two
//! other forms were measured slower than the scalar loop and dropped: lanes of plain
//! four-element arrays (the compiler kept them scalar) and lanes whose sums stayed in the
//! scalar visit order (the per-pair adds cost what the lanes saved).
//!
//! Where the build has AVX-512 (`lanes::wide::WIDE`), the terms are computed eight pairs at
//! a time (`F8`, one 512-bit register per quantity: `liquid_lanes` is generic over the lane
//! type) and added to the four-lane sums as two groups of four, lanes 0-3 then 4-7: the
//! same numbers added in the same order, so the same bits as the four-lane loop (tested:
//! `eight_lanes_equal_two_groups_of_four`). Measured on a Zen 5 with steps of either
//! width interleaved in one run (so that both see the same host load): -2.5 % of a
//! dam-break step on one thread, -4 % on two, -4.5 % of a bubble step. Less than the
//! halved arithmetic would give: the eight b's fields are still gathered one by one.

use super::solid_setup::Coupling;
use crate::geometry::Geometry;
use crate::kernel::{Kernel, KernelEval};
use crate::lanes::wide::{F8, V8, WIDE};
use crate::lanes::{GroupMasks, Lane, Scalar, F4, LANES, M4, V, V4};
use crate::material::SymTensor;
use crate::particles::Kind;
use crate::physics::continuity::velocity_divergence_pair;
use crate::physics::diffusion::sym_apply;
use crate::physics::momentum::{difference_pressure_coefficient, symmetric_pressure_coefficient};
use crate::physics::solid::{
    contact_pair, coupling_pressure, interface_coefficient, normal_approach, stress_dot, Contact,
};
use crate::physics::viscosity::monaghan_viscous_pressure;
use glam::DVec2;

/// Read-only view of the evaluation fields and the numerics that the liquid pair terms need.
pub(super) struct LiquidPairs<'a> {
    /// The fields read of a neighbour b.
    pub(super) b: PairFields<'a>,
    pub(super) mass: &'a [f64],
    pub(super) sigma: &'a [SymTensor],
    pub(super) snormal: &'a [DVec2],
    pub(super) p_ext: &'a [f64],
    pub(super) geom: Geometry,
    pub(super) h: f64,
    /// 0.01 h^2, the softening of the viscous pressure's denominator
    /// (physics::viscosity), computed once per pass as there: (0.01 h) h.
    pub(super) eta2: f64,
    pub(super) beta: f64,
    /// Factor on grad W (simulation::liquid_gradient_scale).
    pub(super) g_scale: f64,
    /// Symmetric (p_a + p_b) rather than difference (p_b - p_a) pressure pairs.
    pub(super) symmetric: bool,
    /// Ring-weighted symmetric pressure pairs (`MomentumForm::RingWeighted`).
    pub(super) ring: bool,
    /// The corrected pressure term L grad W (`kernel_correction`).
    pub(super) corrected: bool,
    /// The renormalised divergence L_a grad W (`corrected_divergence`).
    pub(super) corr_div: bool,
    /// The area-adjoint axisymmetric divergence (`MomentumForm::AreaAdjoint`).
    pub(super) adjoint: bool,
    /// The flux-form hoop sums of the continuity equation.
    pub(super) flux_hoop: bool,
    pub(super) shifting: bool,
    /// 1 / W(dx) of the shifting's tensile correction.
    pub(super) inv_w_dx: f64,
    pub(super) eps_xsph: f64,
    pub(super) coupling: Coupling,
    pub(super) contact: Contact,
    pub(super) ke: KernelEval,
}

/// What the pair terms read of particle a (and values derived from it once).
#[derive(Clone, Copy)]
pub(super) struct LiquidA {
    pub(super) index: usize,
    pub(super) x: DVec2,
    pub(super) v: DVec2,
    pub(super) rho: f64,
    pub(super) p: f64,
    pub(super) c: f64,
    pub(super) alpha: f64,
    pub(super) grad: DVec2,
    pub(super) lmat: [f64; 3],
    /// 1 / |r_a| (flux weights of the diffusion; read in axisymmetric geometry only).
    pub(super) inv_r_abs: f64,
    /// 1 / w(x_a) (ring weights; read with `ring` only).
    pub(super) inv_w: f64,
    /// 1 / max(r_a, adjoint floor) (area-adjoint divergence weights; read with `adjoint`
    /// only).
    pub(super) inv_r_floored: f64,
}

/// The terms a liquid-solid pair (a, b) adds to the liquid particle a's sums (a solid b
/// carries no density gradient and takes no part in the diffusion or XSPH).
#[derive(Clone, Copy, Default)]
struct SolidPairTerms {
    /// Pressure and viscous force V_b (coefficient) grad W (its part of `force`).
    force: DVec2,
    /// Its viscous part V_b q grad W.
    visc: DVec2,
    /// With no-slip coupling: the shear part, subtracted from `force`.
    no_slip: DVec2,
    div: f64,
    hoop_flux: f64,
    dvr: f64,
    moment: [f64; 3],
    shift: DVec2,
    contact_acc: DVec2,
    contact_u: f64,
}

/// Particle a's pair sums in the force pass.
#[derive(Clone, Copy, Default)]
#[cfg_attr(test, derive(Debug))]
pub(super) struct LiquidSums {
    /// sum_b V_b (coefficient) grad W.
    pub(super) force: DVec2,
    /// The parts of `force` from viscosity and from boundary particles (energy).
    pub(super) f_visc: DVec2,
    pub(super) f_ext: DVec2,
    /// The velocity divergence and its share from boundary particles.
    pub(super) div: f64,
    pub(super) div_ext: f64,
    /// Flux-form hoop sums and dv_r/dr (all pairs; of boundary pairs).
    pub(super) hflux: f64,
    pub(super) dvr: f64,
    pub(super) hflux_ext: f64,
    pub(super) dvr_ext: f64,
    /// Density diffusion sum.
    pub(super) diff: f64,
    /// XSPH smoothing sum.
    pub(super) smooth: DVec2,
    /// Moment matrix sum_b V_b (x_b - x_a) (x) grad W (xx, xy, yy).
    pub(super) m: [f64; 3],
    /// Unrenormalised density gradient.
    pub(super) gr: DVec2,
    /// Shifting concentration gradient.
    pub(super) gc: DVec2,
    /// Penalty contact with solid neighbours: acceleration, potential (J).
    pub(super) acc_contact: DVec2,
    pub(super) u_contact: f64,
}

impl LiquidPairs<'_> {
    /// The terms of pair (a, b) for a solid particle b: the solid's stress enters as the
    /// pressure the pair formula needs (physics::solid::coupling_pressure), its normal
    /// approach speed into the viscosity, the interface carries no tension, and the
    /// penalty contact (physics::solid::contact_pair) keeps the particles apart; the
    /// continuity pair, hoop sums, moments and shifting gradient as for a liquid b.
    #[inline(never)]
    fn solid_pair(&self, a: &LiquidA, b: usize) -> SolidPairTerms {
        let (xb, v_b) = (self.b.x[b], self.b.v[b]);
        let xab = a.x - xb;
        let r2 = xab.length_squared();
        let (wk, f) = self.ke.w_and_f(r2.sqrt());
        let gw = xab * (f * self.g_scale);
        let vb = self.b.area[b];
        let vab = a.v - v_b;
        let pb = coupling_pressure(
            self.coupling,
            &self.sigma[b],
            self.snormal[b],
            xab,
            self.p_ext[b],
        );
        let q = monaghan_viscous_pressure(
            normal_approach(vab, self.snormal[b], xab),
            r2,
            self.h,
            0.5 * (a.c + self.b.c[b]),
            0.5 * (a.rho + self.b.rho[b]),
            0.5 * (a.alpha + self.b.alpha[b]),
            self.beta,
        );
        let mut t = SolidPairTerms {
            visc: gw * (vb * q),
            ..SolidPairTerms::default()
        };
        if self.corrected && self.symmetric {
            let wb = if self.ring {
                self.geom.radius_weight(xb) * a.inv_w
            } else {
                1.0
            };
            t.force = sym_apply(a.lmat, gw) * (vb * a.p)
                + sym_apply(self.b.lmat[b], gw) * (vb * pb * wb)
                + gw * (vb * q);
        } else {
            let coef = interface_coefficient(self.pressure_coefficient(a, xb, pb));
            t.force = gw * (vb * (coef + q));
            if self.coupling == Coupling::NoSlip {
                // full solid stress: replace -p_b by sigma_b (shear too)
                t.no_slip = (stress_dot(&self.sigma[b], gw) + gw * pb) * vb;
            }
        }
        let gwc = if self.corr_div {
            sym_apply(a.lmat, gw)
        } else {
            gw
        };
        let vab_div = if self.adjoint {
            vab * self
                .geom
                .adjoint_divergence_weight(a.x, xb, a.inv_r_floored)
        } else {
            vab
        };
        t.div = velocity_divergence_pair(vb, vab_div, gwc);
        if self.flux_hoop {
            t.hoop_flux = self.geom.hoop_flux_pair(vb, a.x.x, xb, v_b, gwc);
            // (dv_r/dr)_a pair term V_b (v_b - v_a)_r g_r
            t.dvr = -vb * (vab.x * gwc.x);
        }
        let fv = f * vb;
        t.moment = [fv * xab.x * xab.x, fv * xab.x * xab.y, fv * xab.y * xab.y];
        if self.shifting {
            let qw = wk * self.inv_w_dx;
            let q2 = qw * qw;
            t.shift = xab * (fv * (1.0 + 0.2 * q2 * q2));
        }
        if r2 < self.contact.range * self.contact.range {
            let mass = self.mass;
            (t.contact_acc, t.contact_u) =
                contact_pair(xab, r2, mass[a.index], mass[b], &self.contact);
        }
        t
    }

    /// The pressure pair's coefficient: p_b - p_a (difference form), p_a + p_b w_b / w_a
    /// (ring-weighted) or p_a + p_b (physics::momentum).
    #[inline(always)]
    fn pressure_coefficient(&self, a: &LiquidA, xb: DVec2, pb: f64) -> f64 {
        if !self.symmetric {
            difference_pressure_coefficient(a.p, pb)
        } else if self.ring {
            symmetric_pressure_coefficient(a.p, pb, self.geom.radius_weight(xb) * a.inv_w)
        } else {
            symmetric_pressure_coefficient(a.p, pb, 1.0)
        }
    }

    /// Adds particle a's pairs with a batch of its neighbours `nb` (in visit order) to its
    /// sums: the liquid pairs four at a time into the lane sums (lanes past the batch's end,
    /// and solid b's, masked out), a solid b's terms computed on their own, in order.
    /// `form` is this run's (`LiquidPairs::form`), taken once per pass by the caller
    /// rather than per batch (seven switches tested per batch otherwise: 0.7 % of a
    /// dam-break step's instructions).
    #[inline(always)]
    pub(super) fn add_batch(
        &self,
        form: Form,
        a: &LiquidA,
        nb: &[u32],
        len: usize,
        lane_sums: &mut LaneSums,
        s: &mut LiquidSums,
    ) {
        debug_assert_eq!(form, self.form());
        debug_assert_eq!(nb.len(), len.next_multiple_of(LANES));
        match form {
            Form::Planar => self.add_batch_as::<{ Form::Planar as u8 }>(a, nb, len, lane_sums, s),
            Form::AxisymmetricFlux => {
                self.add_batch_as::<{ Form::AxisymmetricFlux as u8 }>(a, nb, len, lane_sums, s)
            }
            Form::General => self.add_batch_as::<{ Form::General as u8 }>(a, nb, len, lane_sums, s),
        }
    }

    /// Makes `lane_sums` zero for a new particle a (`LaneSums::clear`). The run's own
    /// switches (as the general form reads them) say which sums it writes: a special form
    /// is taken only where its constant switches equal the run's, so they name the same
    /// sums (tested with every form: `cleared_lane_sums_equal_new_ones`).
    pub(super) fn clear_lanes(&self, lane_sums: &mut LaneSums) {
        lane_sums.clear(self.switches::<{ Form::General as u8 }>());
    }

    /// The form of this run's liquid pair terms (`Form`).
    #[inline(always)]
    pub(super) fn form(&self) -> Form {
        let optional = self.ring || self.corrected || self.adjoint || self.shifting;
        let plain = self.symmetric
            && !optional
            && !(self.eps_xsph > 0.0)
            && self.ke.kernel() == Kernel::WendlandC2;
        match (plain, self.geom.is_axisymmetric(), self.flux_hoop) {
            (true, false, _) => Form::Planar,
            (true, true, true) => Form::AxisymmetricFlux,
            _ => Form::General,
        }
    }

    /// `add_batch` in the form `FORM` (`Form as u8`).
    #[inline(always)]
    fn add_batch_as<const FORM: u8>(
        &self,
        a: &LiquidA,
        nb: &[u32],
        len: usize,
        lane_sums: &mut LaneSums,
        s: &mut LiquidSums,
    ) {
        let on = self.switches::<FORM>();
        let fields = self.b.cut(on.corrected);
        // the lanes past `len` hold indices of other particles
        // (`CellGrid::for_each_neighbour_batch`), computed and masked out
        debug_assert!(len <= crate::neighbours::NEIGHBOUR_BATCH);
        let mut in_batch = GroupMasks::new(len);
        let mut rest = nb;
        while !rest.is_empty() {
            // eight pairs at once where the build has AVX-512 and eight indices remain (a
            // batch's padded length is a multiple of four), each half then added as a
            // group of four: the same sums, in the same order, as two groups of four
            if WIDE && rest.len() >= 2 * LANES {
                let (group, tail) = rest.split_at(2 * LANES);
                let lo: [usize; LANES] = std::array::from_fn(|l| group[l] as usize);
                let hi: [usize; LANES] = std::array::from_fn(|l| group[LANES + l] as usize);
                let d = Lanes::join(
                    fields.gather(lo, on.corrected),
                    fields.gather(hi, on.corrected),
                );
                let (t_lo, t_hi) = self.liquid_lanes::<F8>(a, &d, on).halves();
                let kinds_lo = KindLanes::of(lo.map(|b| fields.kind[b]));
                let kinds_hi = KindLanes::of(hi.map(|b| fields.kind[b]));
                self.add_group(
                    a,
                    (lo, &kinds_lo, in_batch.next_group()),
                    &t_lo,
                    on,
                    lane_sums,
                    s,
                );
                self.add_group(
                    a,
                    (hi, &kinds_hi, in_batch.next_group()),
                    &t_hi,
                    on,
                    lane_sums,
                    s,
                );
                rest = tail;
            } else {
                let (group, tail) = rest.split_at(LANES);
                let b: [usize; LANES] = std::array::from_fn(|l| group[l] as usize);
                let kinds = KindLanes::of(b.map(|b| fields.kind[b]));
                let t = self.liquid_lanes::<F4>(a, &fields.gather(b, on.corrected), on);
                self.add_group(a, (b, &kinds, in_batch.next_group()), &t, on, lane_sums, s);
                rest = tail;
            }
        }
    }

    /// Adds one group of four pairs (a, b): the liquid ones' terms `t` to the lane sums,
    /// by the kinds of the b's and the lanes `valid` in the batch, then the solid ones'
    /// terms computed on their own, in lane order.
    #[inline(always)]
    fn add_group(
        &self,
        a: &LiquidA,
        (b, kinds, valid): ([usize; LANES], &KindLanes, M4),
        t: &LaneTerms<F4>,
        on: Switches,
        lane_sums: &mut LaneSums,
        s: &mut LiquidSums,
    ) {
        let liquid = valid.and_not(kinds.solid);
        let mask = LaneMask {
            liquid,
            boundary: liquid.and(kinds.boundary),
            interior: liquid.and_not(kinds.boundary),
            fluid: liquid.and(kinds.fluid),
        };
        lane_sums.add(t, &mask, on);
        let solid = valid.and(kinds.solid);
        if solid != M4(0) {
            for (l, &b) in b.iter().enumerate() {
                if solid.has(l) {
                    s.add_solid_pair(&self.solid_pair(a, b));
                }
            }
        }
    }

    /// The switches of the liquid pair terms in the form `FORM`: the run's own in the
    /// general form, constants in the others (so that the compiler drops what they switch
    /// off).
    #[inline(always)]
    fn switches<const FORM: u8>(&self) -> Switches {
        if FORM == Form::General as u8 {
            let axisymmetric = self.geom.is_axisymmetric();
            return Switches {
                axisymmetric,
                symmetric: self.symmetric,
                ring: self.ring && axisymmetric,
                corrected: self.corrected,
                corr_div: self.corr_div,
                adjoint: self.adjoint && axisymmetric,
                hoop: self.flux_hoop && axisymmetric,
                shifting: self.shifting,
                xsph: self.eps_xsph > 0.0,
                wendland: false,
            };
        }
        let axisymmetric = FORM == Form::AxisymmetricFlux as u8;
        Switches {
            axisymmetric,
            symmetric: true,
            ring: false,
            corrected: false,
            corr_div: self.corr_div,
            adjoint: false,
            hoop: axisymmetric,
            shifting: false,
            xsph: false,
            wendland: true,
        }
    }
}

/// The evaluation fields the liquid pairs read of a neighbour b.
pub(super) struct PairFields<'a> {
    pub(super) x: &'a [DVec2],
    pub(super) v: &'a [DVec2],
    pub(super) kind: &'a [Kind],
    pub(super) rho: &'a [f64],
    pub(super) p: &'a [f64],
    pub(super) area: &'a [f64],
    pub(super) c: &'a [f64],
    pub(super) alpha: &'a [f64],
    /// Renormalised density gradients of the last evaluation, kg/m^4.
    pub(super) grad: &'a [DVec2],
    /// Renormalisation matrices of the last evaluation (xx, xy, yy).
    pub(super) lmat: &'a [[f64; 3]],
}

impl PairFields<'_> {
    /// These fields, each cut to the particle count (`lmat` to none without
    /// `kernel_correction`): an index is then tested once against that count for all of
    /// them (the compiler merges the identical bounds tests; -40 of the 413 instructions of
    /// a chunk of four pairs in the planar form). Made per batch, where the compiler sees
    /// the cuts.
    #[inline(always)]
    fn cut(&self, corrected: bool) -> PairFields<'_> {
        let n = self.x.len();
        PairFields {
            x: &self.x[..n],
            v: &self.v[..n],
            kind: &self.kind[..n],
            rho: &self.rho[..n],
            p: &self.p[..n],
            area: &self.area[..n],
            c: &self.c[..n],
            alpha: &self.alpha[..n],
            grad: &self.grad[..n],
            lmat: if corrected { &self.lmat[..n] } else { &[] },
        }
    }

    /// What the liquid pairs with the four particles b read of them.
    #[inline(always)]
    fn gather(&self, b: [usize; LANES], corrected: bool) -> Lanes<F4> {
        macro_rules! lanes {
            ($f:expr) => {{
                let f = $f;
                F4::new([f(b[0]), f(b[1]), f(b[2]), f(b[3])])
            }};
        }
        let (x, v, g) = (self.x, self.v, self.grad);
        Lanes {
            xb: V4::from_points(b.map(|j| x[j])),
            vb: V4::from_points(b.map(|j| v[j])),
            area: lanes!(|j: usize| self.area[j]),
            p: lanes!(|j: usize| self.p[j]),
            rho: lanes!(|j: usize| self.rho[j]),
            c: lanes!(|j: usize| self.c[j]),
            alpha: lanes!(|j: usize| self.alpha[j]),
            grad: V4::from_points(b.map(|j| g[j])),
            lmat: if corrected {
                [
                    lanes!(|j: usize| self.lmat[j][0]),
                    lanes!(|j: usize| self.lmat[j][1]),
                    lanes!(|j: usize| self.lmat[j][2]),
                ]
            } else {
                [F4::splat(1.0), F4::splat(0.0), F4::splat(1.0)]
            },
        }
    }
}

impl LiquidPairs<'_> {
    /// The terms of four pairs (a, b) with liquid or boundary particles b, lane by lane
    /// the scalar equations: the kernel (KernelEval::w_and_f_lanes), the symmetric (or
    /// difference, or ring-weighted, or corrected) pressure term (physics::momentum) with
    /// Monaghan's viscous pressure (physics::viscosity::monaghan_viscous_pressure), the
    /// continuity pair (physics::continuity::velocity_divergence_pair, with L_a under
    /// `corrected_divergence`), the flux-form hoop sums (Geometry::hoop_flux_pair), the
    /// moments and density gradient of the renormalisation (physics::diffusion), the
    /// shifting gradient, XSPH and the Antuono diffusion
    /// (physics::diffusion::antuono_psi_dot_x through Geometry::flux_weight). The test
    /// `lanes_equal_the_scalar_pair_terms` holds each lane to the scalar functions.
    #[inline(always)]
    fn liquid_lanes<L: Lane>(&self, a: &LiquidA, d: &Lanes<L>, on: Switches) -> LaneTerms<L>
    where
        f64: Scalar<L>,
    {
        let axisymmetric = on.axisymmetric;
        let xab = V::<L>::splat(a.x) - d.xb;
        let r2 = xab.dot(xab);
        let (wk, f) = if on.wendland {
            self.ke.wendland_lanes(r2)
        } else {
            self.ke.w_and_f_lanes(r2)
        };
        let gw = xab.scale(f * self.g_scale);
        let vab = V::<L>::splat(a.v) - d.vb;
        // Monaghan's viscous pressure rho_bar (-alpha c_bar mu + beta mu^2)
        let mu = self.h * vab.dot(xab).min_with(0.0) / (r2 + self.eta2);
        let (c_bar, rho_bar) = (0.5 * (a.c + d.c), 0.5 * (a.rho + d.rho));
        let q = rho_bar * (-(0.5 * (a.alpha + d.alpha)) * c_bar * mu + self.beta * mu * mu);
        // ring weights w_b / w_a (Geometry::radius_weight: r in axisymmetric geometry)
        let wb = if on.ring {
            d.xb.x * a.inv_w
        } else {
            L::splat(1.0)
        };
        let la = a.lmat.map(L::splat);
        let force = if on.corrected && on.symmetric {
            gw.sym_apply(la).scale(d.area * a.p)
                + gw.sym_apply(d.lmat).scale(d.area * d.p * wb)
                + gw.scale(d.area * q)
        } else {
            let coef = if on.symmetric {
                a.p + d.p * wb
            } else {
                d.p - a.p
            };
            gw.scale(d.area * (coef + q))
        };
        let visc = gw.scale(d.area * q);
        // the continuity pair, with the renormalised gradient under `corrected_divergence`
        let gwc = if on.corr_div { gw.sym_apply(la) } else { gw };
        let vab_div = if on.adjoint {
            vab.scale(1.0 + (d.xb.x - a.x.x) * a.inv_r_floored)
        } else {
            vab
        };
        let div = d.area * vab_div.dot(gwc);
        let (hf, dvr) = if on.hoop {
            // V_b (r_b - r_a) v_b . g and the (dv_r/dr)_a pair term V_b (v_b - v_a)_r g_r
            (
                d.area * (d.xb.x - a.x.x) * d.vb.dot(gwc),
                -d.area * (vab.x * gwc.x),
            )
        } else {
            (L::default(), L::default())
        };
        // renormalisation data for the next evaluation: moments, density gradient
        let fv = f * d.area;
        let m = [fv * xab.x * xab.x, fv * xab.x * xab.y, fv * xab.y * xab.y];
        let gr = xab.scale(fv * (d.rho - a.rho));
        let shift = if on.shifting {
            let qw = wk * self.inv_w_dx;
            let q2 = qw * qw;
            xab.scale(fv * (1.0 + 0.2 * q2 * q2))
        } else {
            V::default()
        };
        let smooth = if on.xsph {
            vab.scale(d.area * wk)
        } else {
            V::default()
        };
        // density diffusion (Antuono et al. 2010) through the mean ring: psi . x_ab =
        // -2 (rho_b - rho_a) - (g_a + g_b) . x_ab, flux weight (|r_a| + |r_b|) / (2 |r_a|)
        let fw = if axisymmetric {
            0.5 * (1.0 + d.xb.x.abs() * a.inv_r_abs)
        } else {
            L::splat(1.0)
        };
        let psi = -2.0 * (d.rho - a.rho) - (V::<L>::splat(a.grad) + d.grad).dot(xab);
        let diff = d.area * fw * f * psi;
        LaneTerms {
            force,
            visc,
            div,
            hf,
            dvr,
            m,
            gr,
            shift,
            smooth,
            diff,
        }
    }
}

/// What the liquid pairs with four (`F4`) or eight (`F8`) particles b read of them:
/// position, velocity, area, pressure, density, sound speed, viscosity coefficient,
/// density gradient and (with `kernel_correction`) L_b.
struct Lanes<L> {
    xb: V<L>,
    vb: V<L>,
    area: L,
    p: L,
    rho: L,
    c: L,
    alpha: L,
    grad: V<L>,
    lmat: [L; 3],
}

impl Lanes<F8> {
    /// Eight particles' fields: lanes 0-3 those of `lo`, 4-7 those of `hi`.
    #[inline(always)]
    fn join(lo: Lanes<F4>, hi: Lanes<F4>) -> Lanes<F8> {
        let j = F8::join;
        Lanes {
            xb: V8::join(lo.xb, hi.xb),
            vb: V8::join(lo.vb, hi.vb),
            area: j(lo.area, hi.area),
            p: j(lo.p, hi.p),
            rho: j(lo.rho, hi.rho),
            c: j(lo.c, hi.c),
            alpha: j(lo.alpha, hi.alpha),
            grad: V8::join(lo.grad, hi.grad),
            lmat: [0, 1, 2].map(|k| j(lo.lmat[k], hi.lmat[k])),
        }
    }
}

/// The terms of four (`F4`) or eight (`F8`) liquid pairs (`liquid_lanes`).
struct LaneTerms<L> {
    force: V<L>,
    visc: V<L>,
    div: L,
    hf: L,
    dvr: L,
    m: [L; 3],
    gr: V<L>,
    shift: V<L>,
    smooth: V<L>,
    diff: L,
}

impl LaneTerms<F8> {
    /// The terms of pairs 0-3 and of pairs 4-7, as two groups of four.
    #[inline(always)]
    fn halves(&self) -> (LaneTerms<F4>, LaneTerms<F4>) {
        let (f, v, g) = (self.force.halves(), self.visc.halves(), self.gr.halves());
        let (sh, sm) = (self.shift.halves(), self.smooth.halves());
        let (div, hf, dvr, diff) = (
            self.div.halves(),
            self.hf.halves(),
            self.dvr.halves(),
            self.diff.halves(),
        );
        let m = self.m.map(F8::halves);
        let half = |h: usize| {
            let pick = |p: (F4, F4)| if h == 0 { p.0 } else { p.1 };
            let pick_v = |p: (V4, V4)| if h == 0 { p.0 } else { p.1 };
            LaneTerms {
                force: pick_v(f),
                visc: pick_v(v),
                div: pick(div),
                hf: pick(hf),
                dvr: pick(dvr),
                m: m.map(pick),
                gr: pick_v(g),
                shift: pick_v(sh),
                smooth: pick_v(sm),
                diff: pick(diff),
            }
        };
        (half(0), half(1))
    }
}

/// The forms of the liquid pair terms compiled on their own (`LiquidPairs::form`), each
/// with the terms of its runs only: the branches on the run's switches then fold away, and
/// the compiler allocates the registers of the pair loop for those terms alone. Each form
/// computes bitwise what the general form computes for the same run (tested:
/// `lanes_equal_the_scalar_pair_terms` runs every form it can).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
#[repr(u8)]
pub(super) enum Form {
    /// Any combination of the switches, tested at run time.
    General,
    /// Planar, symmetric pressure pairs, Wendland C2, none of the options but the
    /// renormalised divergence (`corrected_divergence`, a run-time switch here as in
    /// `General`): the dam-break.
    Planar,
    /// Axisymmetric with the flux-form hoop sums, otherwise as `Planar` (the bubbles).
    AxisymmetricFlux,
}

/// Which terms the liquid pairs have (LiquidPairs's switches, in the geometry).
#[derive(Clone, Copy)]
struct Switches {
    axisymmetric: bool,
    symmetric: bool,
    /// Ring-weighted pressure pairs (axisymmetric only).
    ring: bool,
    corrected: bool,
    corr_div: bool,
    /// The area-adjoint divergence weights (axisymmetric only).
    adjoint: bool,
    /// The flux-form hoop sums (axisymmetric only).
    hoop: bool,
    shifting: bool,
    xsph: bool,
    /// The kernel is Wendland C2 (its lanes without the match on the kernel).
    wendland: bool,
}

/// The lanes of four particles b by kind: solid (`Kind::is_solid`), boundary
/// (`Kind::is_boundary`), liquid (`Kind::Fluid`).
struct KindLanes {
    solid: M4,
    boundary: M4,
    fluid: M4,
}

impl KindLanes {
    /// From the kinds' codes, four at once in one u32 (byte l = lane l): solid kinds are
    /// the codes 4-6 (bit 2 set), boundary kinds 1-3 (bit 0 or 1 set, bit 2 clear), the
    /// liquid code 0 (no bit set). Each bit is taken from the four bytes by one multiply
    /// (`lane_bits`), instead of three tests and three shifts per lane (tested:
    /// `the_kind_lanes_are_the_kinds_tests`). Force pass -3 % on the dam-break bench, -3.5 %
    /// on the medium bubble.
    ///
    /// Four liquid b's (every code 0, the common chunk inside the liquid) are told by one
    /// test of the four codes, without the multiplies.
    #[inline(always)]
    fn of(kind: [Kind; LANES]) -> KindLanes {
        let w = u32::from_le_bytes(kind.map(|k| k as u8));
        if w == 0 {
            return KindLanes {
                solid: M4(0),
                boundary: M4(0),
                fluid: M4(0b1111),
            };
        }
        let solid = lane_bits(w >> 2);
        let low = lane_bits(w | w >> 1);
        KindLanes {
            solid: M4(solid),
            boundary: M4(low & !solid),
            fluid: M4(!(low | solid) & 0xf),
        }
    }
}

/// Bit 0 of each byte of w, packed into bits 0-3 (byte l to bit l): the four bits are
/// moved to bits 24-27 by one multiply by 2^24 + 2^17 + 2^10 + 2^3, whose other partial
/// products fall on distinct bits below 24 or beyond 31 (no carries into 24-27).
#[inline(always)]
fn lane_bits(w: u32) -> u8 {
    (((w & 0x0101_0101).wrapping_mul(0x0102_0408) >> 24) & 0xf) as u8
}

/// The lanes that hold a liquid pair (inside the batch, b not solid), and of those the
/// ones with a boundary b, a dynamic (non-boundary) b, a liquid (`Kind::Fluid`) b.
struct LaneMask {
    liquid: M4,
    boundary: M4,
    interior: M4,
    fluid: M4,
}

/// Particle a's sums over its liquid pairs, one partial sum per lane (the lanes are added
/// in a fixed order at the end: `LiquidSums::with_lanes`).
#[derive(Default)]
pub(super) struct LaneSums {
    force: V4,
    f_visc: V4,
    f_ext: V4,
    div: F4,
    div_ext: F4,
    hf: F4,
    dvr: F4,
    hf_ext: F4,
    dvr_ext: F4,
    m: [F4; 3],
    gr: V4,
    shift: V4,
    smooth: V4,
    diff: F4,
}

impl LaneSums {
    /// Sets to zero the sums that the switches `on` let `add` write: the others are
    /// never written in this run and stay the zeros of `LaneSums::default`, so one
    /// `LaneSums` serves particle after particle, each starting from zeros exactly as a
    /// new one would (bitwise the same sums), without the 704-byte fill of a new one per
    /// particle (a memset call: 2 % of the dam-break step's time).
    #[inline(always)]
    fn clear(&mut self, on: Switches) {
        let (z, zv) = (F4::default(), V4::default());
        (self.force, self.f_visc, self.f_ext, self.gr) = (zv, zv, zv, zv);
        (self.div, self.div_ext, self.diff, self.m) = (z, z, z, [z; 3]);
        if on.hoop {
            (self.hf, self.dvr, self.hf_ext, self.dvr_ext) = (z, z, z, z);
        }
        if on.shifting {
            self.shift = zv;
        }
        if on.xsph {
            self.smooth = zv;
        }
        debug_assert!(
            [self.hf, self.dvr, self.hf_ext, self.dvr_ext]
                .iter()
                .chain(&[self.shift.x, self.shift.y, self.smooth.x, self.smooth.y])
                .all(|l| l.to_array() == [0.0; LANES]),
            "a lane sum outside the run's switches was written"
        );
    }

    /// Adds four pairs' terms, picked by b's kind: boundary pairs count towards the
    /// external work, the others towards the viscous; only liquid b's diffuse and smooth. Terms that
    /// are +0 in every lane (the boundary shares without a boundary neighbour among the
    /// four, the hoop sums, shifting and XSPH when they are off) are not added: adding +0
    /// would not change a sum that starts at +0.
    #[inline(always)]
    fn add(&mut self, t: &LaneTerms<F4>, k: &LaneMask, on: Switches) {
        if k.fluid == M4(0b1111) {
            self.add_picked::<true>(t, k, on)
        } else {
            self.add_picked::<false>(t, k, on)
        }
    }

    /// `add`, with `ALL_FLUID` where every lane holds a liquid (`Kind::Fluid`) b: then
    /// every mask but the boundary's is all ones, and a lane and all-ones is the lane
    /// (bitwise), so the terms are added without the selects (the common chunk, inside
    /// the liquid).
    #[inline(always)]
    fn add_picked<const ALL_FLUID: bool>(&mut self, t: &LaneTerms<F4>, k: &LaneMask, on: Switches) {
        let pick = |x: F4, m: M4| if ALL_FLUID { x } else { x.select(m) };
        let pick_v = |x: V4, m: M4| if ALL_FLUID { x } else { x.select(m) };
        self.force += pick_v(t.force, k.liquid);
        self.f_visc += pick_v(t.visc, k.interior);
        self.div += pick(t.div, k.liquid);
        let boundary = !ALL_FLUID && k.boundary != M4(0);
        if boundary {
            self.f_ext += t.force.select(k.boundary);
            self.div_ext += t.div.select(k.boundary);
        }
        if on.hoop {
            self.hf += pick(t.hf, k.liquid);
            self.dvr += pick(t.dvr, k.liquid);
            if boundary {
                self.hf_ext += t.hf.select(k.boundary);
                self.dvr_ext += t.dvr.select(k.boundary);
            }
        }
        for (s, &m) in self.m.iter_mut().zip(&t.m) {
            *s -= pick(m, k.liquid);
        }
        self.gr += pick_v(t.gr, k.liquid);
        if on.shifting {
            self.shift += pick_v(t.shift, k.liquid);
        }
        if on.xsph {
            self.smooth -= pick_v(t.smooth, k.fluid);
        }
        self.diff += pick(t.diff, k.fluid);
    }
}

impl LiquidSums {
    /// The liquid pairs' lane sums alone, the lanes added in order 0, 1, 2, 3
    /// (deterministic): a particle's total where it has no solid neighbour.
    #[inline(always)]
    pub(super) fn of_lanes(l: &LaneSums) -> LiquidSums {
        // the lane sums four at a time (F4::sums4, bitwise each one's F4::sum)
        let [fx, fy, vx, vy] = F4::sums4([l.force.x, l.force.y, l.f_visc.x, l.f_visc.y]).to_array();
        let [ex, ey, div, div_ext] = F4::sums4([l.f_ext.x, l.f_ext.y, l.div, l.div_ext]).to_array();
        let [hf, dvr, hf_ext, dvr_ext] = F4::sums4([l.hf, l.dvr, l.hf_ext, l.dvr_ext]).to_array();
        let [diff, sx, sy, m0] = F4::sums4([l.diff, l.smooth.x, l.smooth.y, l.m[0]]).to_array();
        let [m1, m2, gx, gy] = F4::sums4([l.m[1], l.m[2], l.gr.x, l.gr.y]).to_array();
        let v = |x: f64, y: f64| DVec2::new(x, y);
        LiquidSums {
            force: v(fx, fy),
            f_visc: v(vx, vy),
            f_ext: v(ex, ey),
            div,
            div_ext,
            hflux: hf,
            dvr,
            hflux_ext: hf_ext,
            dvr_ext,
            diff,
            smooth: v(sx, sy),
            m: [m0, m1, m2],
            gr: v(gx, gy),
            gc: l.shift.sum(),
            acc_contact: DVec2::ZERO,
            u_contact: 0.0,
        }
    }

    /// These sums (the solid pairs') plus the liquid pairs' lane sums (`of_lanes`), each
    /// lane total on the left. Where no solid pair was added (all of these +0), the result
    /// is bitwise `of_lanes`: a lane total is never -0 (each lane starts at +0, and a sum
    /// in round-to-nearest is -0 only where both terms are), so adding +0 leaves it as it
    /// is; the force pass takes `of_lanes` alone in runs without a solid particle.
    #[inline(always)]
    pub(super) fn with_lanes(self, l: &LaneSums) -> LiquidSums {
        let t = LiquidSums::of_lanes(l);
        LiquidSums {
            force: t.force + self.force,
            f_visc: t.f_visc + self.f_visc,
            f_ext: t.f_ext + self.f_ext,
            div: t.div + self.div,
            div_ext: t.div_ext + self.div_ext,
            hflux: t.hflux + self.hflux,
            dvr: t.dvr + self.dvr,
            hflux_ext: t.hflux_ext + self.hflux_ext,
            dvr_ext: t.dvr_ext + self.dvr_ext,
            diff: t.diff + self.diff,
            smooth: t.smooth + self.smooth,
            m: [0, 1, 2].map(|k| t.m[k] + self.m[k]),
            gr: t.gr + self.gr,
            gc: t.gc + self.gc,
            acc_contact: self.acc_contact,
            u_contact: self.u_contact,
        }
    }

    /// Adds a liquid-solid pair's terms (a solid b is dynamic, so they count towards the
    /// viscous work, not the external).
    #[inline(always)]
    fn add_solid_pair(&mut self, t: &SolidPairTerms) {
        self.acc_contact += t.contact_acc;
        self.u_contact += t.contact_u;
        self.force += t.force;
        self.f_visc += t.visc;
        self.force -= t.no_slip;
        self.div += t.div;
        self.hflux += t.hoop_flux;
        self.dvr += t.dvr;
        self.m[0] -= t.moment[0];
        self.m[1] -= t.moment[1];
        self.m[2] -= t.moment[2];
        self.gc += t.shift;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;
    use crate::kernel::Kernel;
    use crate::physics::continuity::velocity_divergence_pair;
    use crate::physics::diffusion::antuono_psi_dot_x;
    use crate::physics::momentum::{
        difference_pressure_coefficient, symmetric_pressure_coefficient,
    };
    use crate::physics::viscosity::monaghan_viscous_pressure;

    /// Deterministic numbers in [-0.5, 0.5) (crate::random).
    /// A batch `nb` run on to whole groups of four with the index `fill`, as
    /// `CellGrid::for_each_neighbour_batch` passes it (any particle's index past the batch).
    fn padded(nb: &[u32], fill: u32) -> Vec<u32> {
        let mut p = nb.to_vec();
        p.resize(nb.len().next_multiple_of(LANES), fill);
        p
    }

    fn rng(seed: &mut u64) -> f64 {
        crate::random::unit(seed) - 0.5
    }

    /// A particle a among seven random neighbours up to 1.25 supports away (some beyond
    /// the support, where the kernel's cut-off acts), with random liquid states, some of
    /// them walls.
    struct Scene {
        x: Vec<DVec2>,
        v: Vec<DVec2>,
        kind: Vec<Kind>,
        rho: Vec<f64>,
        p: Vec<f64>,
        area: Vec<f64>,
        c: Vec<f64>,
        alpha: Vec<f64>,
        mass: Vec<f64>,
        grad: Vec<DVec2>,
        lmat: Vec<[f64; 3]>,
        h: f64,
    }

    fn scene(seed: &mut u64) -> Scene {
        let (n, h) = (8, 1.3e-6);
        let x: Vec<DVec2> = (0..n)
            .map(|i| {
                let d = if i == 0 {
                    DVec2::ZERO
                } else {
                    DVec2::new(rng(seed), rng(seed)) * 3.5 * h
                };
                DVec2::new(4.0 * h, 0.0) + d
            })
            .collect();
        let rho: Vec<f64> = (0..n).map(|_| 1000.0 * (1.0 + 0.02 * rng(seed))).collect();
        Scene {
            v: (0..n)
                .map(|_| DVec2::new(rng(seed), rng(seed)) * 30.0)
                .collect(),
            kind: (0..n)
                .map(|i| if i % 3 == 2 { Kind::Wall } else { Kind::Fluid })
                .collect(),
            p: rho.iter().map(|r| 2e9 * (r / 1000.0 - 1.0)).collect(),
            area: (0..n).map(|_| 1e-12 * (1.0 + 0.1 * rng(seed))).collect(),
            c: (0..n).map(|_| 1500.0 * (1.0 + 0.05 * rng(seed))).collect(),
            alpha: (0..n).map(|_| 0.1 + 0.05 * rng(seed)).collect(),
            mass: vec![1e-9; n],
            grad: (0..n)
                .map(|_| DVec2::new(rng(seed), rng(seed)) * 1e7)
                .collect(),
            lmat: (0..n)
                .map(|_| {
                    [
                        1.0 + 0.1 * rng(seed),
                        0.1 * rng(seed),
                        1.0 + 0.1 * rng(seed),
                    ]
                })
                .collect(),
            rho,
            x,
            h,
        }
    }

    /// The liquid pair terms of a and b from the scalar functions (physics::, geometry::),
    /// in the order `liquid_lanes` computes them.
    fn scalar_terms(lp: &LiquidPairs, a: &LiquidA, b: usize) -> [f64; 19] {
        let xab = a.x - lp.b.x[b];
        let r2 = xab.length_squared();
        let (wk, f) = lp.ke.w_and_f(r2.sqrt());
        let gw = xab * (f * lp.g_scale);
        let (vb, vab, pb, rb) = (lp.b.area[b], a.v - lp.b.v[b], lp.b.p[b], lp.b.rho[b]);
        let q = monaghan_viscous_pressure(
            vab.dot(xab),
            r2,
            lp.h,
            0.5 * (a.c + lp.b.c[b]),
            0.5 * (a.rho + rb),
            0.5 * (a.alpha + lp.b.alpha[b]),
            lp.beta,
        );
        let wb = if lp.ring {
            lp.geom.radius_weight(lp.b.x[b]) * a.inv_w
        } else {
            1.0
        };
        let force = if lp.corrected && lp.symmetric {
            sym_apply(a.lmat, gw) * (vb * a.p)
                + sym_apply(lp.b.lmat[b], gw) * (vb * pb * wb)
                + gw * (vb * q)
        } else {
            let coef = if lp.symmetric {
                symmetric_pressure_coefficient(a.p, pb, wb)
            } else {
                difference_pressure_coefficient(a.p, pb)
            };
            gw * (vb * (coef + q))
        };
        let visc = gw * (vb * q);
        let gwc = if lp.corr_div {
            sym_apply(a.lmat, gw)
        } else {
            gw
        };
        let vab_div = if lp.adjoint {
            vab * lp
                .geom
                .adjoint_divergence_weight(a.x, lp.b.x[b], a.inv_r_floored)
        } else {
            vab
        };
        let div = velocity_divergence_pair(vb, vab_div, gwc);
        let (hf, dvr) = if lp.flux_hoop {
            (
                lp.geom.hoop_flux_pair(vb, a.x.x, lp.b.x[b], lp.b.v[b], gwc),
                -vb * (vab.x * gwc.x),
            )
        } else {
            (0.0, 0.0)
        };
        let fv = f * vb;
        let gr = xab * (fv * (rb - a.rho));
        let shift = if lp.shifting {
            let qw = wk * lp.inv_w_dx;
            let q2 = qw * qw;
            xab * (fv * (1.0 + 0.2 * q2 * q2))
        } else {
            DVec2::ZERO
        };
        let smooth = if lp.eps_xsph > 0.0 {
            vab * (vb * wk)
        } else {
            DVec2::ZERO
        };
        let fw = lp.geom.flux_weight(a.inv_r_abs, lp.b.x[b]);
        let diff = vb * fw * f * antuono_psi_dot_x(a.rho, rb, a.grad, lp.b.grad[b], xab);
        [
            force.x,
            force.y,
            visc.x,
            visc.y,
            div,
            hf,
            dvr,
            fv * xab.x * xab.x,
            fv * xab.x * xab.y,
            fv * xab.y * xab.y,
            gr.x,
            gr.y,
            shift.x,
            shift.y,
            smooth.x,
            smooth.y,
            diff,
            wk,
            f,
        ]
    }

    fn lane_terms(t: &LaneTerms<F4>, l: usize) -> [f64; 17] {
        let g = |f: F4| f.to_array()[l];
        [
            g(t.force.x),
            g(t.force.y),
            g(t.visc.x),
            g(t.visc.y),
            g(t.div),
            g(t.hf),
            g(t.dvr),
            g(t.m[0]),
            g(t.m[1]),
            g(t.m[2]),
            g(t.gr.x),
            g(t.gr.y),
            g(t.shift.x),
            g(t.shift.y),
            g(t.smooth.x),
            g(t.smooth.y),
            g(t.diff),
        ]
    }

    fn pairs<'a>(s: &'a Scene, geom: Geometry, kernel: Kernel, flags: u32) -> LiquidPairs<'a> {
        let on = |k: u32| flags & (1 << k) != 0;
        LiquidPairs {
            b: PairFields {
                x: &s.x,
                v: &s.v,
                kind: &s.kind,
                rho: &s.rho,
                p: &s.p,
                area: &s.area,
                c: &s.c,
                alpha: &s.alpha,
                grad: &s.grad,
                lmat: &s.lmat,
            },
            mass: &s.mass,
            sigma: &[],
            snormal: &[],
            p_ext: &[],
            geom,
            h: s.h,
            eta2: 0.01 * s.h * s.h,
            beta: if on(7) { 2.0 } else { 0.0 },
            g_scale: if on(6) { 1.0 } else { 1.0 / 1.07 },
            symmetric: !on(0),
            ring: on(1),
            corrected: on(2),
            corr_div: on(3),
            adjoint: on(4) && geom.is_axisymmetric(),
            flux_hoop: on(5) && geom.is_axisymmetric(),
            shifting: on(6),
            inv_w_dx: 1.0 / kernel.w(s.h / 1.3, s.h),
            eps_xsph: if on(7) { 0.5 } else { 0.0 },
            coupling: Coupling::Normal,
            contact: Contact::default(),
            ke: KernelEval::new(kernel, s.h),
        }
    }

    fn particle_a(s: &Scene, geom: Geometry) -> LiquidA {
        LiquidA {
            index: 0,
            x: s.x[0],
            v: s.v[0],
            rho: s.rho[0],
            p: s.p[0],
            c: s.c[0],
            alpha: s.alpha[0],
            grad: s.grad[0],
            lmat: s.lmat[0],
            inv_r_abs: 1.0 / s.x[0].x.abs(),
            inv_w: 1.0 / geom.radius_weight(s.x[0]),
            inv_r_floored: 1.0 / s.x[0].x.max(1e-3 * s.h),
        }
    }

    /// Both geometries, each with both kernels.
    fn geometries_and_kernels() -> impl Iterator<Item = (Geometry, Kernel)> {
        [Geometry::Planar, Geometry::Axisymmetric]
            .into_iter()
            .flat_map(|g| [(g, Kernel::WendlandC2), (g, Kernel::CubicSpline)])
    }

    /// `liquid_lanes` in the form `form`, with its switches.
    fn lanes_in_form(
        lp: &LiquidPairs,
        a: &LiquidA,
        b: [usize; LANES],
        form: Form,
    ) -> LaneTerms<F4> {
        let on = switches_in(lp, form);
        lp.liquid_lanes(a, &lp.b.cut(on.corrected).gather(b, on.corrected), on)
    }

    /// The switches of form `form` (`LiquidPairs::switches`).
    fn switches_in(lp: &LiquidPairs, form: Form) -> Switches {
        match form {
            Form::General => lp.switches::<{ Form::General as u8 }>(),
            Form::Planar => lp.switches::<{ Form::Planar as u8 }>(),
            Form::AxisymmetricFlux => lp.switches::<{ Form::AxisymmetricFlux as u8 }>(),
        }
    }

    /// Every lane of `liquid_lanes` is bitwise the pair's terms from the scalar functions
    /// of physics:: and geometry::, in both geometries, with both kernels, and for every
    /// combination of the numerics' options: the lanes restate the equations, and this holds
    /// them to it. Each combination is run in the general form and in the form the run
    /// would take (`LiquidPairs::form`); each special form is taken by some combinations.
    #[test]
    fn lanes_equal_the_scalar_pair_terms() {
        let mut seed = 11u64;
        let mut taken = [0; 3];
        for (geom, kernel) in geometries_and_kernels() {
            for (flags, form) in (0..256u32).flat_map(|f| [(f, false), (f, true)]) {
                let s = scene(&mut seed);
                let lp = pairs(&s, geom, kernel, flags);
                let a = particle_a(&s, geom);
                let b = [1, 2, 3, 4];
                let form = if form { lp.form() } else { Form::General };
                taken[form as usize] += 1;
                let t = lanes_in_form(&lp, &a, b, form);
                for (l, &b) in b.iter().enumerate() {
                    let want = scalar_terms(&lp, &a, b);
                    let got = lane_terms(&t, l);
                    for k in 0..17 {
                        assert_eq!(
                            got[k].to_bits(),
                            want[k].to_bits(),
                            "{geom:?} {kernel:?} flags {flags:#b} {form:?} lane {l} term {k}: {} against {}",
                            got[k],
                            want[k]
                        );
                    }
                }
            }
        }
        assert!(taken.iter().all(|&n| n > 0), "forms taken: {taken:?}");
    }

    /// The eight-lane terms (`liquid_lanes::<F8>`, the pair loop's where the build has
    /// AVX-512; two `F4` halves elsewhere) are, half for half, bitwise the four-lane terms
    /// of the same four pairs, in every geometry, kernel, combination of switches and form,
    /// so that the eight-lane groups of `add_batch` add the numbers of two groups of four.
    #[test]
    fn eight_lanes_equal_two_groups_of_four() {
        let mut seed = 29u64;
        for (geom, kernel) in geometries_and_kernels() {
            for (flags, form) in (0..256u32).flat_map(|f| [(f, false), (f, true)]) {
                let s = scene(&mut seed);
                let lp = pairs(&s, geom, kernel, flags);
                let a = particle_a(&s, geom);
                let form = if form { lp.form() } else { Form::General };
                let on = switches_in(&lp, form);
                let (lo, hi) = ([1, 2, 3, 4], [5, 6, 7, 3]);
                let f = lp.b.cut(on.corrected);
                let d = Lanes::join(f.gather(lo, on.corrected), f.gather(hi, on.corrected));
                let (w_lo, w_hi) = lp.liquid_lanes::<F8>(&a, &d, on).halves();
                for (wide, b) in [(w_lo, lo), (w_hi, hi)] {
                    let four = lanes_in_form(&lp, &a, b, form);
                    for l in 0..LANES {
                        let (got, want) = (lane_terms(&wide, l), lane_terms(&four, l));
                        for k in 0..17 {
                            assert_eq!(
                                got[k].to_bits(),
                                want[k].to_bits(),
                                "{geom:?} {kernel:?} flags {flags:#b} {form:?} b {b:?} lane {l} term {k}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// The kind masks built four at once are the lane-by-lane tests of `Kind`, for all
    /// 7^4 combinations of the kinds.
    #[test]
    fn the_kind_lanes_are_the_kinds_tests() {
        let all = [
            Kind::Fluid,
            Kind::Wall,
            Kind::Wavemaker,
            Kind::Piston,
            Kind::Solid,
            Kind::Indenter,
            Kind::Roller,
        ];
        for n in 0..all.len().pow(4) {
            let k: [Kind; LANES] =
                std::array::from_fn(|l| all[n / all.len().pow(l as u32) % all.len()]);
            let got = KindLanes::of(k);
            assert_eq!(got.solid, M4::from_flags(k.map(Kind::is_solid)), "{k:?}");
            assert_eq!(
                got.boundary,
                M4::from_flags(k.map(Kind::is_boundary)),
                "{k:?}"
            );
            assert_eq!(
                got.fluid,
                M4::from_flags(k.map(|k| k == Kind::Fluid)),
                "{k:?}"
            );
        }
    }

    /// Lane sums cleared by `clear_lanes` after another particle's pairs give bitwise the
    /// sums of new ones, in every geometry, kernel and combination of switches: the clear
    /// zeroes every sum the run's form writes (a sum left out fails it).
    #[test]
    fn cleared_lane_sums_equal_new_ones() {
        let mut seed = 17u64;
        let mut taken = [0; 3];
        for (geom, kernel) in geometries_and_kernels() {
            for flags in 0..256u32 {
                let s = scene(&mut seed);
                let lp = pairs(&s, geom, kernel, flags);
                taken[lp.form() as usize] += 1;
                let a = particle_a(&s, geom);
                let nb: Vec<u32> = (1..8).collect();
                let sums_of = |lanes: &mut LaneSums| {
                    let mut sums = LiquidSums::default();
                    lp.add_batch(lp.form(), &a, &padded(&nb, 0), nb.len(), lanes, &mut sums);
                    format!("{:?}", sums.with_lanes(lanes))
                };
                let new = sums_of(&mut LaneSums::default());
                let mut used = LaneSums::default();
                lp.add_batch(
                    lp.form(),
                    &a,
                    &padded(&[7, 3, 5, 2, 6], 1),
                    5,
                    &mut used,
                    &mut LiquidSums::default(),
                );
                lp.clear_lanes(&mut used);
                assert_eq!(
                    sums_of(&mut used),
                    new,
                    "{geom:?} {kernel:?} flags {flags:#b}"
                );
            }
        }
        assert!(taken.iter().all(|&n| n > 0), "forms taken: {taken:?}");
    }

    /// `add_batch` sums a particle's pairs as the scalar terms added one by one, picked by
    /// kind (boundary pairs into the external parts, liquid ones into the viscous part and
    /// the diffusion), over a batch that does not fill its last four lanes: to rounding
    /// (the lanes hold partial sums): 1e-14 of the sum of magnitudes. Either order of seven
    /// terms is within 6 eps = 6.7e-16 of that sum from the exact one, so the two within
    /// 1.4e-15; the bar leaves a factor 7.
    #[test]
    fn batch_sums_equal_the_pairs_added_one_by_one() {
        let mut seed = 5u64;
        for geom in [Geometry::Planar, Geometry::Axisymmetric] {
            let s = scene(&mut seed);
            let lp = pairs(&s, geom, Kernel::WendlandC2, 0b0010_1000);
            let a = particle_a(&s, geom);
            let nb: Vec<u32> = (1..8).collect();
            let (mut lanes, mut sums) = (LaneSums::default(), LiquidSums::default());
            lp.add_batch(
                lp.form(),
                &a,
                &padded(&nb, 0),
                nb.len(),
                &mut lanes,
                &mut sums,
            );
            let got = sums.with_lanes(&lanes);
            let (mut want, mut scale) = ([0.0; 8], [0.0; 8]);
            for &b in &nb {
                let t = scalar_terms(&lp, &a, b as usize);
                let boundary = lp.b.kind[b as usize].is_boundary();
                let parts = [
                    t[0],
                    if boundary { t[0] } else { 0.0 },
                    if boundary { 0.0 } else { t[2] },
                    t[4],
                    if boundary { t[4] } else { 0.0 },
                    t[5],
                    -t[7],
                    if boundary { 0.0 } else { t[16] },
                ];
                for k in 0..8 {
                    want[k] += parts[k];
                    scale[k] += parts[k].abs();
                }
            }
            let got = [
                got.force.x,
                got.f_ext.x,
                got.f_visc.x,
                got.div,
                got.div_ext,
                got.hflux,
                got.m[0],
                got.diff,
            ];
            for k in 0..8 {
                assert!(
                    (got[k] - want[k]).abs() <= 1e-14 * scale[k],
                    "{geom:?} sum {k}: {} against {}",
                    got[k],
                    want[k]
                );
            }
        }
    }

    /// Without solid pairs the total the force pass takes in runs without a solid
    /// particle (`LiquidSums::of_lanes`) and the general one (`with_lanes`) are bitwise
    /// each lane sum's `F4::sum` plus the zero solid sum, as the total was computed before
    /// `of_lanes`: on batches of random lengths in both geometries and every kernel, with
    /// sums that are exactly zero (those a form never writes) among them, field by field
    /// to the bit (two fields swapped in `of_lanes` fail it).
    #[test]
    fn solid_free_totals_are_the_lane_totals() {
        let mut seed = 17u64;
        let bits = |t: &LiquidSums| {
            let v = |d: DVec2| [d.x.to_bits(), d.y.to_bits()];
            let mut b = Vec::new();
            for d in [
                t.force,
                t.f_visc,
                t.f_ext,
                t.smooth,
                t.gr,
                t.gc,
                t.acc_contact,
            ] {
                b.extend(v(d));
            }
            for x in [
                t.div,
                t.div_ext,
                t.hflux,
                t.dvr,
                t.hflux_ext,
                t.dvr_ext,
                t.diff,
            ] {
                b.push(x.to_bits());
            }
            b.extend(t.m.map(f64::to_bits));
            b.push(t.u_contact.to_bits());
            b
        };
        let (mut zeros, mut compared) = (0, 0);
        for (geom, kernel) in geometries_and_kernels() {
            for trial in 0..40 {
                let s = scene(&mut seed);
                let lp = pairs(&s, geom, kernel, 0b0010_1000);
                let a = particle_a(&s, geom);
                let len = 1 + trial % 7;
                let nb: Vec<u32> = (1..=len as u32).collect();
                if nb.iter().any(|&b| lp.b.kind[b as usize].is_solid()) {
                    continue;
                }
                let (mut lanes, mut sums) = (LaneSums::default(), LiquidSums::default());
                lp.add_batch(lp.form(), &a, &padded(&nb, 0), len, &mut lanes, &mut sums);
                let l = &lanes;
                let z = LiquidSums::default();
                let want = LiquidSums {
                    force: l.force.sum() + z.force,
                    f_visc: l.f_visc.sum() + z.f_visc,
                    f_ext: l.f_ext.sum() + z.f_ext,
                    div: l.div.sum() + z.div,
                    div_ext: l.div_ext.sum() + z.div_ext,
                    hflux: l.hf.sum() + z.hflux,
                    dvr: l.dvr.sum() + z.dvr,
                    hflux_ext: l.hf_ext.sum() + z.hflux_ext,
                    dvr_ext: l.dvr_ext.sum() + z.dvr_ext,
                    diff: l.diff.sum() + z.diff,
                    smooth: l.smooth.sum() + z.smooth,
                    m: [0, 1, 2].map(|k| l.m[k].sum() + z.m[k]),
                    gr: l.gr.sum() + z.gr,
                    gc: l.shift.sum() + z.gc,
                    acc_contact: z.acc_contact,
                    u_contact: z.u_contact,
                };
                let (alone, with) = (LiquidSums::of_lanes(&lanes), sums.with_lanes(&lanes));
                assert_eq!(
                    bits(&alone),
                    bits(&want),
                    "{geom:?} {kernel:?} trial {trial}"
                );
                assert_eq!(
                    bits(&with),
                    bits(&want),
                    "{geom:?} {kernel:?} trial {trial}"
                );
                zeros += bits(&alone).iter().filter(|&&b| b == 0).count();
                compared += 1;
            }
        }
        assert!(
            compared > 100 && zeros > 0,
            "{compared} batches, {zeros} zero sums"
        );
    }

    /// The lanes past a batch's neighbours leave no trace: whichever particle the last
    /// group runs on to (particle a itself, at distance zero; a solid particle, whose pair
    /// would go to the solid sums; a boundary or a liquid one), the sums are bitwise the
    /// same, for every batch length, geometry, kernel and set of switches (a mask that let
    /// one lane through fails it).
    #[test]
    fn lanes_past_the_batch_leave_no_trace() {
        let mut seed = 29u64;
        let mut solid_fills = 0;
        for (geom, kernel) in geometries_and_kernels() {
            for flags in (0..256u32).step_by(7) {
                let mut s = scene(&mut seed);
                // the last particle solid, outside every batch below (a pair with it would
                // read the solid fields, which this scene does not have: a panic)
                let n = s.kind.len() as u32;
                s.kind[n as usize - 1] = Kind::Solid;
                let lp = pairs(&s, geom, kernel, flags);
                let a = particle_a(&s, geom);
                let solid = (0..n).find(|&j| lp.b.kind[j as usize].is_solid());
                solid_fills += usize::from(solid.is_some());
                for len in 1..n as usize - 1 {
                    let nb: Vec<u32> = (1..=len as u32).collect();
                    let sums_with = |fill: u32| {
                        let (mut lanes, mut sums) = (LaneSums::default(), LiquidSums::default());
                        let batch = padded(&nb, fill);
                        lp.add_batch(lp.form(), &a, &batch, len, &mut lanes, &mut sums);
                        format!("{:?}", sums.with_lanes(&lanes))
                    };
                    let want = sums_with(nb[len - 1]);
                    for fill in [a.index as u32, 0, n - 2].into_iter().chain(solid) {
                        assert_eq!(
                            sums_with(fill),
                            want,
                            "{geom:?} {kernel:?} {flags:#b} {len}"
                        );
                    }
                }
            }
        }
        assert!(solid_fills > 0, "no scene with a solid particle");
    }
}
