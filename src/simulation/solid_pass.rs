//! The solid's part of the one pair loop: for a solid particle, the stress divergence (with
//! the artificial stress and viscosity), the liquid-solid pair terms, the renormalised
//! velocity gradient and from it the density rate and the Jaumann stress rate
//! (physics::solid and material:: hold the equations).

use super::smallest_eigenvalue;
use super::solid_setup::{Coupling, SolidNumerics};
use crate::geometry::Geometry;
use crate::material::{deviatoric_stress_rate, SymTensor, VelocityGradient};
use crate::neighbours::CellGrid;
use crate::particles::Kind;
use crate::physics::diffusion::{renormalisation_matrix, sym_apply};
use crate::physics::solid::{
    artificial_stress_weight, contact_pair, coupling_pressure, dashpot_acceleration,
    interface_coefficient, normal_approach, stress_dot, velocity_gradient_pair, Contact,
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
    /// Acceleration, density rate, Jaumann stress rate and next renormalisation matrix of
    /// solid particle a, from its solid neighbours only (physics::solid for the equations).
    pub(super) fn rates(&self, a: usize) -> SolidRates {
        let (xa, va, ra) = (self.x[a], self.v[a], self.rho[a]);
        let (sa, ra_st, la) = (self.sigma[a], self.astress[a], self.lmat[a]);
        let own_layer = self.kind[a] == Kind::Indenter;
        let n_pow = self.num.artificial_stress_power;
        let with_as = self.num.artificial_stress > 0.0;
        let mut force = DVec2::ZERO;
        let mut f_visc = DVec2::ZERO;
        let mut f_as = DVec2::ZERO;
        let mut layer_force = DVec2::ZERO;
        let mut acc_contact = DVec2::ZERO;
        let rc2 = self.contact.range * self.contact.range;
        let mut color = DVec2::ZERO;
        let mut l = [[0.0; 2]; 2];
        let mut m = [0.0; 3];
        let releasing = self.release.is_some();
        let a_near_axis = self.axisymmetric && xa.x.abs() < self.axis_band;
        self.grid.for_each_neighbour(xa, self.s2, |b, xab, r2| {
            let kb = self.kind[b];
            if b == a || !kb.is_dynamic() {
                return;
            }
            if kb == Kind::Fluid {
                // penalty contact: the opposite of the liquid particle's contact force
                if r2 < rc2 {
                    let (m_a, m_b) = (self.mass[a], self.mass[b]);
                    acc_contact += contact_pair(xab, r2, m_a, m_b, &self.contact).0;
                }
                // solid-liquid pair (the same formula as seen from the liquid particle)
                let (_, f) = self.ke.w_and_f(r2.sqrt());
                let gw = xab * (f * self.liquid_grad_scale);
                let vb = self.area[b];
                let vab = va - self.v[b];
                let pa =
                    coupling_pressure(self.num.coupling, &sa, self.snormal[a], xab, self.p_ext[a]);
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
                force -= gw * ((interface_coefficient(pa + pb) + q) * vb);
                f_visc -= gw * (q * vb);
                if self.num.coupling == Coupling::NoSlip {
                    force += (stress_dot(&sa, gw) + gw * pa) * vb;
                }
                return;
            }
            // released layer: no pair term at all; its traction is applied below
            if releasing && (kb == Kind::Indenter) != own_layer {
                return;
            }
            let (wk, f) = self.ke.w_and_f(r2.sqrt());
            let gw = xab * f;
            let vb = self.area[b];
            let vab = va - self.v[b];
            let mut st = sa + self.sigma[b];
            if with_as {
                let ast =
                    (ra_st + self.astress[b]) * artificial_stress_weight(wk, self.inv_w_dx, n_pow);
                st += ast;
                f_as += stress_dot(&ast, gw) * vb;
            }
            // min(|r_a|, |r_b|) < band, with a's half of the test made once per particle
            let near_axis =
                a_near_axis || (self.axisymmetric && self.x[b].x.abs() < self.axis_band);
            let (alpha, beta) = if near_axis {
                (self.num.axis_alpha, self.num.axis_beta)
            } else {
                (self.num.alpha, self.num.beta)
            };
            let q = monaghan_viscous_pressure(
                vab.dot(xab),
                r2,
                self.h,
                self.c_l,
                0.5 * (ra + self.rho[b]),
                alpha,
                beta,
            );
            let df = (stress_dot(&st, gw) - gw * q) * vb;
            force += df;
            f_visc -= gw * (q * vb);
            if kb == Kind::Indenter && !own_layer {
                layer_force += df;
            }
            let gl = if self.num.renormalised_gradient {
                sym_apply(la, gw)
            } else {
                gw
            };
            velocity_gradient_pair(&mut l, vb, vab, gl);
            color -= gw * vb;
            let fv = f * vb;
            m[0] -= fv * xab.x * xab.x;
            m[1] -= fv * xab.x * xab.y;
            m[2] -= fv * xab.y * xab.y;
        });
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
