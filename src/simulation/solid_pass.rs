//! The solid's part of the one pair loop: for a solid particle, the stress divergence (with
//! the artificial stress and viscosity), the liquid-solid pair terms, the renormalised
//! velocity gradient and from it the density rate and the Jaumann stress rate
//! (physics::solid and material:: hold the equations).
//!
//! Speed by design: a solid particle's neighbours arrive in batches
//! (`CellGrid::for_each_neighbour_batch`, as the liquid's), the terms of its solid pairs
//! are computed four at a time in lanes (`SolidFields::pair_terms`), regrouped pair by
//! pair (one 4 x 4 transpose per four sums) and added to its sums pair by pair in visit
//! order, four sums at a time (`ChunkTerms::add_lane`), so the sums are bitwise those of a
//! loop over the pairs one at a time (`chunks_equal_the_scalar_pairs`); liquid and wall
//! neighbours take their scalar terms in the same visit. Coarse indentation bench, one
//! thread, 6 evaluations: force pass 1,658 M instructions with the scalar loop, 1,341 M
//! with the lanes, 1,313 M (session 23), 1,146 M with the fields cut per batch, 1,093 M
//! with the tensors loaded whole and the axis band's coefficients only near the axis,
//! 944 M with the sums four at a time (session 24).

use super::smallest_eigenvalue;
use super::solid_setup::{Coupling, SolidNumerics};
use crate::geometry::Geometry;
use crate::kernel::KernelEval;
use crate::lanes::{GroupMasks, F4, LANES, M4, V4};
use crate::material::{deviatoric_stress_rate, SymTensor, VelocityGradient};
use crate::neighbours::{CellGrid, NeighbourBuffer};
use crate::particles::Kind;
use crate::physics::diffusion::renormalisation_matrix;
use crate::physics::solid::{
    artificial_stress_weight4, contact_pair, coupling_pressure, dashpot_acceleration,
    interface_coefficient, normal_approach, stress_dot, Contact,
};
use crate::physics::viscosity::monaghan_viscous_pressure;
use glam::DVec2;

/// What one solid particle's pair sums give.
pub(super) struct SolidRates {
    pub(super) acc: DVec2,
    pub(super) drho: f64,
    pub(super) div: f64,
    pub(super) dstress: SymTensor,
    pub(super) lmat: [f64; 3],
    pub(super) lambda: f64,
    /// Specimen particles: the part of `acc` due to indenter-layer neighbours.
    pub(super) layer_acc: DVec2,
    /// -sum_b V_b grad W over the solid neighbours (outward surface direction).
    pub(super) normal: DVec2,
    /// Specific powers (W/kg) of the viscosity and damping, of external tractions, (no
    /// density diffusion) and of the artificial stress, for the energy budget.
    pub(super) power: [f64; 4],
}

/// Read-only view of the evaluation fields that the solid pair sums need.
pub(super) struct SolidPairs<'a> {
    /// Factor on grad W in liquid-solid pairs (simulation::liquid_gradient_scale).
    pub(super) liquid_grad_scale: f64,
    /// Particle masses (ring masses in the axisymmetric geometry), kg.
    pub(super) mass: &'a [f64],
    /// The liquid-solid penalty contact (range and core in m, phi0 in J/kg).
    pub(super) contact: Contact,
    pub(super) x: &'a [DVec2],
    pub(super) v: &'a [DVec2],
    pub(super) kind: &'a [Kind],
    pub(super) rho: &'a [f64],
    pub(super) area: &'a [f64],
    pub(super) sigma: &'a [SymTensor],
    pub(super) astress: &'a [SymTensor],
    pub(super) p: &'a [f64],
    pub(super) c: &'a [f64],
    pub(super) snormal: &'a [DVec2],
    /// Liquid pressure extrapolated to each solid particle (`Coupling::Extrapolated`), Pa.
    pub(super) p_ext: &'a [f64],
    pub(super) stress: &'a [SymTensor],
    pub(super) lmat: &'a [[f64; 3]],
    pub(super) grid: &'a CellGrid,
    pub(super) ke: crate::kernel::KernelEval,
    pub(super) s2: f64,
    pub(super) h: f64,
    pub(super) geom: Geometry,
    pub(super) r_floor: f64,
    pub(super) inv_w_dx: f64,
    pub(super) num: SolidNumerics,
    pub(super) shear_modulus: f64,
    pub(super) c_l: f64,
    /// During the release: the factor (1 -> 0) on the layer's frozen traction and the layer
    /// acceleration of each specimen particle at the last driving evaluation.
    pub(super) release: Option<(f64, &'a [DVec2])>,
    /// Mass-proportional damping rate, 1/s.
    pub(super) damping: f64,
    /// The active surface pressure pulse, if any (boundary::pulses).
    pub(super) pulse: Option<crate::boundary::pulses::PulseLoad>,
    pub(super) axisymmetric: bool,
    /// Pairs with a member closer to the axis than this use the axis viscosity, m.
    pub(super) axis_band: f64,
    /// Absorbing faces, the material density and shear-wave speed and the kernel support.
    pub(super) absorbing: Option<super::Absorbing>,
    pub(super) rho0: f64,
    pub(super) c_s: f64,
    pub(super) support: f64,
}

impl SolidPairs<'_> {
    /// The fields and constants of the solid-solid pair terms (`SolidFields`), each field
    /// cut to the particle count (owned and halo), the length of `x`: a neighbour's index
    /// is then tested once against that count for all of them (the compiler merges the
    /// identical bounds tests, as in the liquid's `PairFields::cut`). Made per batch of
    /// neighbours, where the compiler sees the cuts: made once per particle, outside the
    /// batch's closure, the cuts were lost and the tests stayed (coarse indentation bench,
    /// 5 steps: force pass 1,313.1 -> 1,146.0 M instructions made per batch, 1,329.7 M
    /// per particle).
    fn fields(&self) -> SolidFields<'_> {
        let n = self.x.len();
        SolidFields {
            v: &self.v[..n],
            rho: &self.rho[..n],
            area: &self.area[..n],
            sigma: &self.sigma[..n],
            astress: &self.astress[..n],
            ke: self.ke,
            h: self.h,
            c_l: self.c_l,
            inv_w_dx: self.inv_w_dx,
            as_power: self.num.artificial_stress_power,
            artificial_stress: self.num.artificial_stress > 0.0,
            alpha: (self.num.alpha, self.num.beta),
            axis_alpha: (self.num.axis_alpha, self.num.axis_beta),
            renormalised: self.num.renormalised_gradient,
        }
    }

    /// Adds the pair (a, b) with a liquid particle b to a's sums: the penalty contact (the
    /// opposite of the liquid particle's contact force) and the pair term of the same
    /// formula as seen from the liquid particle.
    #[inline(always)]
    fn add_liquid_pair(
        &self,
        (a, sa_state): (usize, &SolidA),
        b: usize,
        xab: DVec2,
        r2: f64,
        sums: &mut SolidSums,
        acc_contact: &mut DVec2,
    ) {
        let (va, ra, sa) = (sa_state.v, sa_state.rho, sa_state.sigma);
        if r2 < self.contact.range * self.contact.range {
            let (m_a, m_b) = (self.mass[a], self.mass[b]);
            *acc_contact += contact_pair(xab, r2, m_a, m_b, &self.contact).0;
        }
        let (_, f) = self.ke.w_and_f(r2.sqrt());
        let gw = xab * (f * self.liquid_grad_scale);
        let vb = self.area[b];
        let vab = va - self.v[b];
        let pa = coupling_pressure(self.num.coupling, &sa, self.snormal[a], xab, self.p_ext[a]);
        let pb = self.p[b];
        let q = monaghan_viscous_pressure(
            normal_approach(vab, self.snormal[a], xab),
            r2,
            self.h,
            0.5 * (self.c_l + self.c[b]),
            0.5 * (ra + self.rho[b]),
            self.num.alpha,
            self.num.beta,
        );
        let [mut force, mut f_visc] = sums.force_and_visc();
        force -= gw * ((interface_coefficient(pa + pb) + q) * vb);
        f_visc -= gw * (q * vb);
        if self.num.coupling == Coupling::NoSlip {
            force += (stress_dot(&sa, gw) + gw * pa) * vb;
        }
        sums.force_visc = F4::new([force.x, force.y, f_visc.x, f_visc.y]);
    }

    /// Acceleration, density rate, Jaumann stress rate and next renormalisation matrix of
    /// solid particle a, from its solid and liquid neighbours (physics::solid for the
    /// equations), the pairs taken in the neighbours' visit order.
    pub(super) fn rates(&self, a: usize, room: &mut NeighbourBuffer) -> SolidRates {
        let (xa, va, ra) = (self.x[a], self.v[a], self.rho[a]);
        let (sa, ra_st, la) = (self.sigma[a], self.astress[a], self.lmat[a]);
        let own_layer = self.kind[a] == Kind::Indenter;
        let mut acc_contact = DVec2::ZERO;
        let releasing = self.release.is_some();
        let a_near_axis = self.axisymmetric && xa.x.abs() < self.axis_band;
        let pa_state = SolidA {
            v: va,
            rho: ra,
            sigma: sa,
            astress: ra_st,
            lmat: la,
        };
        let mut sums = SolidSums::default();
        self.grid
            .for_each_neighbour_batch(xa, a, self.s2, room, |nb, len| {
                // the fields cut here, per batch, where the compiler sees the cuts
                let fields = self.fields();
                let (x, kind) = (self.x, &self.kind[..self.x.len()]);
                let mut valid = GroupMasks::new(len);
                for group in nb.chunks_exact(LANES) {
                    let in_batch = valid.next_group();
                    let b: [usize; LANES] = std::array::from_fn(|l| group[l] as usize);
                    let kb = b.map(|j| kind[j]);
                    let xb = V4::from_points(b.map(|j| x[j]));
                    let xab = V4::splat(xa) - xb;
                    let r2 = xab.dot(xab);
                    // min(|r_a|, |r_b|) < band, a's half of the test made once, b's in lanes
                    let near_axis = || {
                        if !self.axisymmetric {
                            M4::NONE
                        } else if a_near_axis {
                            M4::ALL
                        } else {
                            xb.x.abs().less_mask(F4::splat(self.axis_band))
                        }
                    };
                    // four solid b's of a's own kind (the common group inside a body): every
                    // lane a pair with no layer or release test to make
                    if in_batch == M4::ALL && kb.iter().all(|&k| k == Kind::Solid) && !own_layer {
                        let t = fields.pair_terms(&pa_state, b, xab, r2, near_axis());
                        for l in 0..LANES {
                            t.add_lane(l, false, &mut sums);
                        }
                        continue;
                    }
                    // the solid pairs' terms, four at once where any lane holds one
                    let solid = (0..LANES).any(|l| in_batch.has(l) && kb[l].is_solid());
                    let terms =
                        solid.then(|| fields.pair_terms(&pa_state, b, xab, r2, near_axis()));
                    let (xab, r2) = ([xab.x.to_array(), xab.y.to_array()], r2.to_array());
                    // the pairs added in visit order, lane by lane
                    for l in 0..LANES {
                        if !in_batch.has(l) || !kb[l].is_dynamic() {
                            continue;
                        }
                        let (b, kb, r2) = (b[l], kb[l], r2[l]);
                        let xab = DVec2::new(xab[0][l], xab[1][l]);
                        if kb == Kind::Fluid {
                            self.add_liquid_pair(
                                (a, &pa_state),
                                b,
                                xab,
                                r2,
                                &mut sums,
                                &mut acc_contact,
                            );
                            continue;
                        }
                        // released layer: no pair term at all; its traction is applied below
                        if releasing && (kb == Kind::Indenter) != own_layer {
                            continue;
                        }
                        let layer = kb == Kind::Indenter && !own_layer;
                        if let Some(t) = terms.as_ref() {
                            t.add_lane(l, layer, &mut sums);
                        }
                    }
                }
            });
        let ([force, f_visc], [f_as, color]) = (sums.force_and_visc(), sums.as_and_color());
        let (layer_force, l, m) = (sums.layer_force, sums.l(), sums.m());
        let mut acc = force / ra
            + self
                .geom
                .hoop_stress_acceleration(xa, &sa, ra, self.r_floor)
            - va * self.damping
            + acc_contact;
        let mut p_ext = 0.0;
        if let Some(ab) = self.absorbing.as_ref() {
            for n in ab.faces_near(xa, self.support).into_iter().flatten() {
                let da = dashpot_acceleration(
                    color,
                    n,
                    va,
                    ab.pressure,
                    self.rho0 * self.c_l,
                    self.rho0 * self.c_s,
                    ra,
                );
                acc += da;
                // the dashpot's work is the energy radiated out of the block (external)
                p_ext += va.dot(da);
            }
        }
        if let (Some((factor, frozen)), false) = (self.release, own_layer) {
            acc += frozen[a] * factor;
            p_ext = va.dot(frozen[a] * factor);
        }
        // surface pressure pulse: traction -p n on the top surface, with this evaluation's
        // surface normal (boundary::pulses); its power is external work
        if let (Some(pl), Kind::Solid) = (self.pulse.as_ref(), self.kind[a]) {
            let a_pulse = pl.acceleration(xa, color * self.h, ra);
            acc += a_pulse;
            p_ext += va.dot(a_pulse);
        }
        let power = [
            va.dot(f_visc) / ra - self.damping * va.length_squared(),
            p_ext,
            0.0,
            va.dot(f_as) / ra,
        ];
        let grad = VelocityGradient {
            l,
            d_tt: self.geom.hoop_strain_rate(xa, va, self.r_floor),
        };
        let div = grad.divergence();
        let (drho, dstress) = if own_layer && releasing {
            (0.0, SymTensor::default())
        } else {
            (
                -ra * div,
                deviatoric_stress_rate(self.stress[a], &grad, self.shear_modulus),
            )
        };
        SolidRates {
            acc,
            drho,
            div,
            dstress,
            lmat: renormalisation_matrix(m),
            lambda: smallest_eigenvalue(m),
            layer_acc: layer_force / ra,
            normal: color * self.h,
            power,
        }
    }
}

/// What the solid-solid pair terms read of the solid particle a.
#[derive(Clone, Copy)]
struct SolidA {
    v: DVec2,
    rho: f64,
    sigma: SymTensor,
    /// Its artificial stress R_a.
    astress: SymTensor,
    /// Its renormalisation matrix (xx, xy, yy).
    lmat: [f64; 3],
}

/// Particle a's sums over its solid (and liquid) pairs, four to a register in the order
/// of the regrouped pair terms (`ChunkTerms`), so that a pair's terms are added four at a
/// time: each component is still a sum of its own, in visit order (bitwise the scalar
/// sums, one component at a time).
#[derive(Default)]
#[cfg_attr(test, derive(Debug))]
struct SolidSums {
    /// (force, f_visc): sum_b V_b (sigma_a + sigma_b + R_a + R_b - q) . grad W, and its
    /// viscous part -sum_b V_b q grad W.
    force_visc: F4,
    /// (f_as, color): the force's artificial-stress part, and -sum_b V_b grad W (outward
    /// surface direction).
    as_color: F4,
    /// Velocity gradient -sum_b V_b v_ab (x) L_a grad W (xx, xy, yx, yy).
    l: F4,
    /// Moment matrix -sum_b V_b (x_ab (x) x_ab) F (xx, xy, yy), and a zero.
    m: F4,
    /// The force's part from another body's indenter particles.
    layer_force: DVec2,
}

/// The two vectors four lanes hold: lanes 0-1 and lanes 2-3.
#[inline(always)]
fn halves(v: F4) -> [DVec2; 2] {
    let [a, b, c, d] = v.to_array();
    [DVec2::new(a, b), DVec2::new(c, d)]
}

impl SolidSums {
    /// The stress force sum_b V_b (sigma_a + sigma_b + R_a + R_b - q) . grad W (divided by
    /// rho_a, the acceleration; physics::solid) and its viscous part -sum_b V_b q grad W
    /// (Monaghan 1992, for the energy budget).
    fn force_and_visc(&self) -> [DVec2; 2] {
        halves(self.force_visc)
    }

    /// The force's artificial-stress part (Gray et al. 2001, for the energy budget) and the
    /// colour gradient -sum_b V_b grad W (the outward surface direction).
    fn as_and_color(&self) -> [DVec2; 2] {
        halves(self.as_color)
    }

    /// The velocity gradient l[i][j] = d v_i / d x_j, -sum_b V_b v_ab (x) L_a grad W
    /// (physics-notes §3.3).
    fn l(&self) -> [[f64; 2]; 2] {
        let [xx, xy, yx, yy] = self.l.to_array();
        [[xx, xy], [yx, yy]]
    }

    /// The moment matrix -sum_b V_b (x_ab (x) x_ab) F (xx, xy, yy), whose inverse is the
    /// renormalisation matrix (physics::diffusion::renormalisation_matrix).
    fn m(&self) -> [f64; 3] {
        let [xx, xy, yy, _] = self.m.to_array();
        [xx, xy, yy]
    }
}

/// The fields of the solid b's and the constants the solid-solid pair terms read.
struct SolidFields<'a> {
    v: &'a [DVec2],
    rho: &'a [f64],
    area: &'a [f64],
    sigma: &'a [SymTensor],
    astress: &'a [SymTensor],
    ke: KernelEval,
    h: f64,
    /// The solid's longitudinal sound speed (the viscosity's c), m/s.
    c_l: f64,
    inv_w_dx: f64,
    as_power: i32,
    artificial_stress: bool,
    /// Monaghan's (alpha, beta) of the solid, and of the pairs in the axis band.
    alpha: (f64, f64),
    axis_alpha: (f64, f64),
    renormalised: bool,
}

impl SolidFields<'_> {
    /// The terms of the pairs (a, b_l) with four solid particles b_l at x_a - `xab`, each
    /// lane the scalar equations in the scalar order: the kernel
    /// (`KernelEval::w_and_f_lanes`), the stress divergence with the artificial stress of
    /// Gray et al. 2001 (`physics::solid::artificial_stress_weight`), Monaghan's viscous
    /// pressure with the axis band's coefficients where `near_axis`
    /// (`physics::viscosity::monaghan_viscous_pressure`), the velocity gradient pair
    /// (`physics::solid::velocity_gradient_pair`), the moments. `ChunkTerms::add_lane` adds
    /// them pair by pair in visit order, so the sums are bitwise those of the scalar loop
    /// over the pairs (tested: `chunks_equal_the_scalar_pairs`).
    #[inline(always)]
    fn pair_terms(
        &self,
        a: &SolidA,
        b: [usize; LANES],
        xab: V4,
        r2: F4,
        near_axis: M4,
    ) -> ChunkTerms {
        let (wk, f) = self.ke.w_and_f_lanes(r2);
        let gw = xab.scale(f);
        let vol = F4::new(b.map(|j| self.area[j]));
        let vab = V4::splat(a.v) - V4::from_points(b.map(|j| self.v[j]));
        // the in-plane components of four tensors: each tensor's four components loaded
        // at once and the four transposed (SymTensor is repr(C): rr, zz, rz, tt), rather
        // than twelve loads into lanes
        let of_b = |t: &[SymTensor]| {
            let [rr, zz, rz, _] = F4::transpose4(b.map(|j| F4::new(t[j].components())));
            [rr, zz, rz]
        };
        // sigma_a + sigma_b (the in-plane components: the hoop one enters no pair term)
        let sb = of_b(self.sigma);
        let mut st = [a.sigma.rr + sb[0], a.sigma.zz + sb[1], a.sigma.rz + sb[2]];
        let mut f_as = V4::default();
        if self.artificial_stress {
            let w = artificial_stress_weight4(wk, self.inv_w_dx, self.as_power);
            let rb = of_b(self.astress);
            let ast = [
                (a.astress.rr + rb[0]) * w,
                (a.astress.zz + rb[1]) * w,
                (a.astress.rz + rb[2]) * w,
            ];
            st = [st[0] + ast[0], st[1] + ast[1], st[2] + ast[2]];
            f_as = stress_dot4(ast, gw).scale(vol);
        }
        // the band's coefficients lane by lane where a lane is in it (near the axis only),
        // the body's in every lane otherwise
        let (alpha, beta) = if near_axis == M4::NONE {
            (F4::splat(self.alpha.0), F4::splat(self.alpha.1))
        } else {
            let near: [bool; LANES] = std::array::from_fn(|l| near_axis.has(l));
            let coef = |k: fn((f64, f64)) -> f64| {
                F4::new(near.map(|near| k(if near { self.axis_alpha } else { self.alpha })))
            };
            (coef(|p| p.0), coef(|p| p.1))
        };
        // Monaghan's viscous pressure, as physics::viscosity::monaghan_viscous_pressure
        let mu = self.h * vab.dot(xab).min_with(0.0) / (r2 + 0.01 * self.h * self.h);
        let rho_bar = 0.5 * (a.rho + F4::new(b.map(|j| self.rho[j])));
        let q = rho_bar * (-alpha * self.c_l * mu + beta * mu * mu);
        let df = (stress_dot4(st, gw) - gw.scale(q)).scale(vol);
        let gl = if self.renormalised {
            gw.sym_apply(a.lmat.map(F4::splat))
        } else {
            gw
        };
        // the terms that are subtracted, negated (s - t is s + (-t), bitwise), each through
        // a negated factor ((-u) v is -(u v), bitwise: rounding is symmetric in the sign)
        let nvol = -vol;
        let n_visc = gw.scale(q * nvol);
        let (nwx, nwy) = (nvol * vab.x, nvol * vab.y);
        let n_color = gw.scale(nvol);
        let nfv = f * nvol;
        let n_m = [
            nfv * xab.x * xab.x,
            nfv * xab.x * xab.y,
            nfv * xab.y * xab.y,
        ];
        // regrouped pair by pair: lane k of entry l is component k of pair l's terms
        ChunkTerms {
            force_visc: F4::transpose4([df.x, df.y, n_visc.x, n_visc.y]),
            as_color: F4::transpose4([f_as.x, f_as.y, n_color.x, n_color.y]),
            l: F4::transpose4([nwx * gl.x, nwx * gl.y, nwy * gl.x, nwy * gl.y]),
            m: F4::transpose4([n_m[0], n_m[1], n_m[2], F4::default()]),
        }
    }
}

/// The terms of four solid pairs (`SolidFields::pair_terms`), regrouped pair by pair:
/// entry l holds pair l's terms in the order of the sums (`SolidSums`), those the sums
/// subtract negated: (the stress force V_b (sigma_ab - q) . grad W, minus its viscous part
/// V_b q grad W), (its artificial stress part, minus the colour gradient V_b grad W),
/// minus the velocity gradient pair V_b v_ab (x) L_a grad W (xx, xy, yx, yy), (minus the
/// moments, 0).
struct ChunkTerms {
    force_visc: [F4; LANES],
    as_color: [F4; LANES],
    l: [F4; LANES],
    m: [F4; LANES],
}

impl ChunkTerms {
    /// Adds pair l's terms to a's sums (`layer`: b is an indenter particle of another
    /// body), four components at a time, each as the scalar loop adds it (t added, or t
    /// subtracted as -t added). Without the artificial stress its terms are +0, and the
    /// sums they are added to start at +0 and stay there, as the scalar loop (which does
    /// not add them) leaves them.
    #[inline(always)]
    fn add_lane(&self, l: usize, layer: bool, s: &mut SolidSums) {
        s.force_visc += self.force_visc[l];
        s.as_color += self.as_color[l];
        s.l += self.l[l];
        s.m += self.m[l];
        if layer {
            s.layer_force += halves(self.force_visc[l])[0];
        }
    }
}

/// `physics::solid::stress_dot` lane by lane: (rr g_x + rz g_y, rz g_x + zz g_y) of the
/// in-plane components (rr, zz, rz).
#[inline(always)]
fn stress_dot4(s: [F4; 3], g: V4) -> V4 {
    V4::new(s[0] * g.x + s[2] * g.y, s[2] * g.x + s[1] * g.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;
    use crate::physics::diffusion::sym_apply;
    use crate::physics::solid::{artificial_stress_weight, velocity_gradient_pair};
    use crate::random::unit;

    /// The sums of the scalar loop, one `DVec2` or scalar per sum (the layout before the
    /// lanes).
    #[derive(Default, Debug)]
    struct ScalarSums {
        force: DVec2,
        f_visc: DVec2,
        f_as: DVec2,
        layer_force: DVec2,
        color: DVec2,
        l: [[f64; 2]; 2],
        m: [f64; 3],
    }

    /// The solid pair loop as it was written before the lanes, one pair at a time, from
    /// the scalar physics functions: the reference of `chunks_equal_the_scalar_pairs`.
    #[allow(clippy::too_many_arguments)]
    fn scalar_pair(
        fl: &SolidFields,
        a: &SolidA,
        b: usize,
        xab: DVec2,
        r2: f64,
        near_axis: bool,
        layer: bool,
        s: &mut ScalarSums,
    ) {
        let (wk, f) = fl.ke.w_and_f(r2.sqrt());
        let gw = xab * f;
        let vb = fl.area[b];
        let vab = a.v - fl.v[b];
        let mut st = a.sigma + fl.sigma[b];
        if fl.artificial_stress {
            let w = artificial_stress_weight(wk, fl.inv_w_dx, fl.as_power);
            let ast = (a.astress + fl.astress[b]) * w;
            st += ast;
            s.f_as += stress_dot(&ast, gw) * vb;
        }
        let (alpha, beta) = if near_axis { fl.axis_alpha } else { fl.alpha };
        let rho_bar = 0.5 * (a.rho + fl.rho[b]);
        let q = monaghan_viscous_pressure(vab.dot(xab), r2, fl.h, fl.c_l, rho_bar, alpha, beta);
        let df = (stress_dot(&st, gw) - gw * q) * vb;
        s.force += df;
        s.f_visc -= gw * (q * vb);
        if layer {
            s.layer_force += df;
        }
        let gl = if fl.renormalised {
            sym_apply(a.lmat, gw)
        } else {
            gw
        };
        velocity_gradient_pair(&mut s.l, vb, vab, gl);
        s.color -= gw * vb;
        let fv = f * vb;
        s.m[0] -= fv * xab.x * xab.x;
        s.m[1] -= fv * xab.x * xab.y;
        s.m[2] -= fv * xab.y * xab.y;
    }

    fn bits(s: &ScalarSums) -> Vec<u64> {
        let v = |d: DVec2| [d.x, d.y];
        [
            v(s.force),
            v(s.f_visc),
            v(s.f_as),
            v(s.layer_force),
            v(s.color),
        ]
        .concat()
        .into_iter()
        .chain(s.l.concat())
        .chain(s.m)
        .map(f64::to_bits)
        .collect()
    }

    /// The lanes' sums in the scalar layout.
    fn scalar_layout(s: &SolidSums) -> ScalarSums {
        let ([force, f_visc], [f_as, color]) = (s.force_and_visc(), s.as_and_color());
        ScalarSums {
            force,
            f_visc,
            f_as,
            layer_force: s.layer_force,
            color,
            l: s.l(),
            m: s.m(),
        }
    }

    /// Four pairs at a time in lanes (`SolidFields::pair_terms`), added lane by lane
    /// (`ChunkTerms::add_lane`), give bitwise the sums of the scalar pairs added one after
    /// the other, for both kernels, with and without the artificial stress (exponents
    /// 1-8) and the renormalised gradient, pairs in and out of the axis band and of the
    /// layer, groups of one to four pairs (the lanes past them holding other pairs), at
    /// distances across the kernel's support (its edge included).
    #[test]
    fn chunks_equal_the_scalar_pairs() {
        let mut seed = 3u64;
        let mut u = || unit(&mut seed) - 0.5;
        let n = 64;
        let h = 1.5e-6;
        let tensor = |u: &mut dyn FnMut() -> f64| SymTensor {
            rr: 1e9 * u(),
            zz: 1e9 * u(),
            rz: 1e9 * u(),
            tt: 1e9 * u(),
        };
        let v: Vec<DVec2> = (0..n)
            .map(|_| DVec2::new(100.0 * u(), 100.0 * u()))
            .collect();
        let rho: Vec<f64> = (0..n).map(|_| 7850.0 * (1.0 + 0.01 * u())).collect();
        let area: Vec<f64> = (0..n).map(|_| 1e-12 * (1.0 + 0.1 * u())).collect();
        let sigma: Vec<SymTensor> = (0..n).map(|_| tensor(&mut u)).collect();
        let astress: Vec<SymTensor> = (0..n).map(|_| tensor(&mut u)).collect();
        let mut compared = 0;
        for trial in 0..4000i32 {
            let kernel = if trial % 2 == 0 {
                Kernel::WendlandC2
            } else {
                Kernel::CubicSpline
            };
            let fl = SolidFields {
                v: &v,
                rho: &rho,
                area: &area,
                sigma: &sigma,
                astress: &astress,
                ke: KernelEval::new(kernel, h),
                h,
                c_l: 5900.0,
                inv_w_dx: 1.0 / kernel.w(h / 1.3, h),
                as_power: 1 + (trial / 2) % 8,
                artificial_stress: trial % 3 != 0,
                alpha: (1.0, 0.5 * (u() + 0.5)),
                axis_alpha: (2.0, 1.0),
                renormalised: trial % 5 != 0,
            };
            let a = SolidA {
                v: DVec2::new(100.0 * u(), 100.0 * u()),
                rho: 7850.0,
                sigma: tensor(&mut u),
                astress: tensor(&mut u),
                lmat: [1.0 + 0.1 * u(), 0.1 * u(), 1.0 + 0.1 * u()],
            };
            let (mut lanes, mut scalar) = (SolidSums::default(), ScalarSums::default());
            for group in 0..3 {
                let b: [usize; LANES] = std::array::from_fn(|_| ((u() + 0.5) * n as f64) as usize);
                let support = kernel.support(h);
                let xab: [DVec2; LANES] = std::array::from_fn(|l| {
                    if trial % 7 == 0 && l == 0 {
                        return DVec2::new(support, 0.0);
                    }
                    let (r, t) = ((u() + 0.5) * support, (u() + 0.5) * std::f64::consts::TAU);
                    DVec2::new(r * t.cos(), r * t.sin())
                });
                let near: [bool; LANES] = std::array::from_fn(|_| u() > 0.2);
                let near_lanes = M4::from_flags(near);
                let layer: [bool; LANES] = std::array::from_fn(|_| u() > 0.3);
                let count = 1 + (trial as usize + group) % LANES;
                let xv = V4::from_points(xab);
                let t = fl.pair_terms(&a, b, xv, xv.dot(xv), near_lanes);
                for l in 0..count {
                    t.add_lane(l, layer[l], &mut lanes);
                    let r2 = xab[l].length_squared();
                    scalar_pair(&fl, &a, b[l], xab[l], r2, near[l], layer[l], &mut scalar);
                    compared += 1;
                }
            }
            let lanes = scalar_layout(&lanes);
            assert_eq!(
                bits(&lanes),
                bits(&scalar),
                "trial {trial}: {lanes:?} against {scalar:?}"
            );
        }
        assert!(compared > 20000);
    }
}
