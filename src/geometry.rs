//! Planar 2-D (x, y) or axisymmetric (r, z) geometry: the ONLY module that knows about r,
//! ring masses, hoop terms and the axis.
//!
//! Axisymmetric SPH here follows the eta = 2 pi r rho idea of García-Senz et al. (2009, MNRAS
//! 392, 346): particles live in the meridian half-plane r >= 0 and carry their true 3-D ring
//! mass m; the 2-D "area" of a particle is V = m / eta = m / (2 pi r rho). The axis is treated
//! with mirror ghosts at (-r, z) (AxisSPHYNX, physics-notes §2.2c): the ghost keeps V, rho and
//! p, mirrors v_r, and carries the SIGNED radius -r in the radius weight w of the pair terms
//! (the odd extension of eta = 2 pi rho r). In planar geometry w = 1 and no hoop terms exist.

use crate::lanes::F4;
use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Floor of the radius in the 1/r terms, in units of h.
pub const AXIS_FLOOR_H: f64 = 1e-3;

/// Floor of r_a in `adjoint_divergence_weight`, in units of h.
pub const ADJOINT_FLOOR_H: f64 = 0.25;

/// The geometry of a case (case key `geometry`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Geometry {
    /// Planar 2-D (x, y), quantities per unit depth (1 m).
    Planar,
    /// Axisymmetric (r, z), r = x component >= 0, quantities per full ring (2 pi).
    #[default]
    Axisymmetric,
}

impl Geometry {
    /// True for the axisymmetric geometry.
    #[inline]
    pub fn is_axisymmetric(self) -> bool {
        matches!(self, Geometry::Axisymmetric)
    }

    /// Mass of a particle of area `area` (m^2) at position x with density rho:
    /// axisymmetric ring mass 2 pi r rho area (kg); planar rho area (kg per m of depth).
    #[inline]
    pub fn particle_mass(self, x: DVec2, rho: f64, area: f64) -> f64 {
        match self {
            Geometry::Planar => rho * area,
            Geometry::Axisymmetric => 2.0 * PI * x.x * rho * area,
        }
    }

    /// Area V = m / eta of a particle in the computational plane, m^2
    /// (eta = 2 pi r rho, García-Senz et al. 2009 eq. 6; planar eta = rho), with r floored
    /// at `r_floor` (see `hoop_divergence`).
    #[inline]
    pub fn particle_area(self, x: DVec2, rho: f64, mass: f64, r_floor: f64) -> f64 {
        match self {
            Geometry::Planar => mass / rho,
            Geometry::Axisymmetric => mass / (2.0 * PI * x.x.max(r_floor) * rho),
        }
    }

    /// `particle_area` of four particles (radii `r`, the positions' x), lane by lane: the
    /// same operations (`four_lane_areas_are_the_scalar_ones`).
    #[inline(always)]
    pub fn particle_area4(self, r: F4, rho: F4, mass: F4, r_floor: f64) -> F4 {
        match self {
            Geometry::Planar => mass / rho,
            // f64::max(r, floor) is `max_with` with the floor first (a NaN radius gives the
            // floor in both)
            Geometry::Axisymmetric => mass / (2.0 * PI * F4::splat(r_floor).max_with(r) * rho),
        }
    }

    /// True 3-D volume of a particle, m^3 (ring volume m / rho; planar: area per m of depth).
    #[inline]
    pub fn particle_volume(self, rho: f64, mass: f64) -> f64 {
        mass / rho
    }

    /// Radius weight w of the symmetric pair terms: the signed radial coordinate x.x
    /// (negative for axis ghosts) in axisymmetric geometry, 1 in planar geometry.
    /// The pair stress term is (1/(rho_a w_a)) sum_b V_b (w_a sigma_a + w_b sigma_b) . grad W,
    /// the SPH form of (1/(rho r)) div(r sigma) (physics-notes §3.2-ii, written with areas).
    #[inline]
    pub fn radius_weight(self, x: DVec2) -> f64 {
        match self {
            Geometry::Planar => 1.0,
            Geometry::Axisymmetric => x.x,
        }
    }

    /// Weight of a diffusive flux between a and b relative to a: (|r_a| + |r_b|) / (2 |r_a|)
    /// in axisymmetric geometry (flux through the mean ring, the SPH form of (1/r) d(r F)/dr),
    /// 1 in planar geometry. Takes 1/|r_a| precomputed, since a pair loop needs it per pair.
    #[inline(always)]
    pub fn flux_weight(self, inv_abs_ra: f64, xb: DVec2) -> f64 {
        match self {
            Geometry::Planar => 1.0,
            Geometry::Axisymmetric => 0.5 * (1.0 + xb.x.abs() * inv_abs_ra),
        }
    }

    /// Hoop acceleration of a pure pressure state, + p_a / (rho_a r_a) e_r, m/s^2
    /// (García-Senz et al. 2009 eq. 20, written with the 3-D density). It cancels the r-part of the weighted pair sum
    /// for a uniform pressure: (1/(rho r)) d(r p)/dr - p/(rho r) = (1/rho) dp/dr.
    #[inline]
    pub fn hoop_pressure_acceleration(self, x: DVec2, p: f64, rho: f64) -> DVec2 {
        match self {
            Geometry::Planar => DVec2::ZERO,
            Geometry::Axisymmetric => DVec2::new(p / (rho * x.x), 0.0),
        }
    }

    /// Hoop force of the `area_adjoint` momentum form, m/s^2:
    /// (p_a / (rho_a r_a)) (m0 e_r - M_a e_r), with M_a e_r = sum_b V_b (r_b - r_a) grad_a W_ab
    /// = (m_rr, m_rz) the first row of the particle's moment matrix and m0 its value on a
    /// full lattice (`Kernel::lattice_moment`). Derivation (this project, issue 7): the
    /// area-weighted pair force -(1/rho_a) sum_b V_b (p_a + p_b) grad W does the work of the
    /// continuity equation's 2-D divergence only up to the mismatch
    /// sum_a 2 pi V_a v_a . [sum_b V_b p_b (r_b - r_a) grad_a W_ab - m0 p_a e_r] together with
    /// the hoop compression m0 v_r/r. Its part in p_a is this force; its part in (p_b - p_a)
    /// is moved into the continuity equation (`adjoint_divergence_weight`), where it is a
    /// small O(h^2/r) correction and no attraction between particles (the ring-weighted form
    /// of García-Senz et al. 2009 keeps it in the momentum equation, where it attracts the
    /// outer particle of each pair near the axis: measured unstable, 84 m/s on the quiescent
    /// 60 MPa lattice). On a regular lattice M_a e_r = m0 e_r, so a uniform pressure stays
    /// in equilibrium also on the axis rows. Zero in planar geometry.
    #[inline]
    pub fn self_hoop_acceleration(
        self,
        x: DVec2,
        p: f64,
        rho: f64,
        moment_r: DVec2,
        m0: f64,
        r_floor: f64,
    ) -> DVec2 {
        match self {
            Geometry::Planar => DVec2::ZERO,
            Geometry::Axisymmetric => {
                let k = p / (rho * x.x.max(r_floor));
                DVec2::new(k * (m0 - moment_r.x), -k * moment_r.y)
            }
        }
    }

    /// Weight of a pair's velocity difference in the `area_adjoint` continuity equation:
    /// 1 + (r_b - r_a) / max(r_a, ADJOINT_FLOOR_H h), with the signed radius r_b of axis
    /// ghosts; 1 in planar geometry. With it the 2-D divergence becomes
    /// (1/r_a) sum_b V_b r_b (v_b - v_a) . grad W, the exact adjoint of the area-weighted
    /// force plus `self_hoop_acceleration` (derivation there). For smooth fields the extra
    /// part is O(h^2 / r) and vanishes with h; within ADJOINT_FLOOR_H h of the axis its 1/r_a
    /// is floored, because there it amplifies particle noise (measured: unfloored, a particle
    /// at r = 0.05 h reached a NaN density in the coarse bubble-near-wall case). Takes
    /// 1 / max(r_a, floor) precomputed.
    #[inline(always)]
    pub fn adjoint_divergence_weight(self, xa: DVec2, xb: DVec2, inv_ra_floored: f64) -> f64 {
        match self {
            Geometry::Planar => 1.0,
            Geometry::Axisymmetric => 1.0 + (xb.x - xa.x) * inv_ra_floored,
        }
    }

    /// Hoop part of the velocity divergence, v_r / max(r, r_floor) (1/s); zero in planar
    /// geometry. drho/dt = -rho (div_2D v + v_r / r) (physics-notes §2.6). The floor
    /// (`AXIS_FLOOR_H` = 1e-3 h) only prevents a division by zero. A larger floor (0.1 h, as
    /// Spheral's safeInv(r, 0.01 h) or AxisSPHYNX's 1/(r + 0.2 h) regularise) starves the
    /// hoop compression of liquid converging on the axis, which a collapsing bubble's polar
    /// liquid legitimately does (r = s sin(theta) shrinks with s): measured, it left a
    /// low-pressure column on the axis and an axial jet. Positivity of the density is kept by
    /// integrating the continuity equation in ln rho (simulation.rs) instead.
    #[inline]
    pub fn hoop_divergence(self, x: DVec2, v: DVec2, r_floor: f64) -> f64 {
        match self {
            Geometry::Planar => 0.0,
            Geometry::Axisymmetric => v.x / x.x.max(r_floor),
        }
    }

    /// Pair term of the flux-form hoop compression of a liquid particle a,
    /// V_b (r_b - r_a) v_b . g_ab (m/s), with the signed radius and mirrored velocity of axis
    /// ghosts and g_ab the gradient the continuity equation uses (grad_a W_ab, or L_a grad_a W_ab
    /// with the renormalised divergence); zero in planar geometry. Summed over b and divided
    /// by r_a it is the hoop part of the SPH estimate of the 3-D divergence in flux form,
    ///
    ///   div v = (1/r) div_2D (r v)  ~  (1/r_a) sum_b V_b (r_b v_b - r_a v_a) . g_ab
    ///         = div_2D v  +  (1/r_a) sum_b V_b (r_b - r_a) v_b . g_ab.
    ///
    /// With g = grad W it is the exact adjoint of the area-weighted pressure force
    /// (derivation in `hoop_compression`); with g = L grad W it is first-order consistent,
    /// also at a free surface, and L M = I makes it exact for a uniform velocity.
    #[inline(always)]
    pub fn hoop_flux_pair(self, area_b: f64, ra: f64, xb: DVec2, vb: DVec2, g: DVec2) -> f64 {
        match self {
            Geometry::Planar => 0.0,
            Geometry::Axisymmetric => area_b * (xb.x - ra) * vb.dot(g),
        }
    }

    /// Hoop part of the 3-D velocity divergence of a liquid particle in the flux form (1/s):
    /// lambda F_a / r_a + (1 - lambda) (dv_r/dr)_a, with F_a = sum_b `hoop_flux_pair`,
    /// lambda = clamp(2 r_a / h - 1, 0, 1) (flux form beyond h, the axis limit
    /// lim_{r->0} v_r / r = dv_r/dr within h/2, linear between) with `axis_band`, else
    /// lambda = 1 (`HoopForm::FluxToAxis`); zero in planar geometry.
    ///
    /// Why (this project, issues 6 and 7): the energy the pair force -(1/rho_a) sum_b V_b
    /// (p_a + p_b) grad W does is sum_a m_a v_a . dv_a/dt = -sum_a 2 pi V_a p_a sum_b V_b
    /// (r_a v_a - r_b v_b) . grad_a W_ab (swap a, b in the p_b half); the internal energy
    /// sum_a m_a (p_a/rho_a^2) drho_a/dt cancels it for every pressure field only if
    /// drho_a/dt = -(rho_a/r_a) sum_b V_b (r_b v_b - r_a v_a) . grad_a W_ab: the flux form.
    /// The particle form div_2D v + v_a,r / r_a differs from it by a term in the particle's
    /// own velocity, which creates energy (measured: 8.3 % of the boundary work of the
    /// coupled coarse case, 1.3 % with this form) and lets a lone particle converging on the
    /// axis compress itself with nothing pushing back (the medium seed case's failure at
    /// 0.957 us: a particle with three neighbours). Where a particle has too few neighbours
    /// for L (det M < 0.1, `renormalisation_matrix`), g = grad W and its own velocity drops
    /// out. Within h of the axis F_a / r_a tends to 0/0 and its limit is a second kernel
    /// derivative, noisy on a disordered particle set; there the first-order estimate of
    /// dv_r/dr (the continuum limit of v_r/r on the axis) takes over. That band holds a
    /// mass fraction ~(h/R)^2 of a body of radius R on the axis.
    #[inline]
    pub fn hoop_compression(
        self,
        ra: f64,
        flux: f64,
        dvr_dr: f64,
        h: f64,
        r_floor: f64,
        axis_band: bool,
    ) -> f64 {
        match self {
            Geometry::Planar => 0.0,
            Geometry::Axisymmetric => {
                let lambda = if axis_band {
                    (2.0 * ra / h - 1.0).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                lambda * flux / ra.max(r_floor) + (1.0 - lambda) * dvr_dr
            }
        }
    }

    /// Hoop terms of the stress divergence per unit mass, ((S_rr - S_tt)/(rho r),
    /// S_rz/(rho r)), m/s^2 (physics-notes §3.1: the axisymmetric momentum equation; -p
    /// cancels in sigma_rr - sigma_tt); zero in planar geometry (plane strain).
    #[inline]
    pub fn hoop_stress_acceleration(
        self,
        x: DVec2,
        s: &crate::material::SymTensor,
        rho: f64,
        r_floor: f64,
    ) -> DVec2 {
        match self {
            Geometry::Planar => DVec2::ZERO,
            Geometry::Axisymmetric => {
                let k = 1.0 / (rho * x.x.max(r_floor));
                DVec2::new((s.rr - s.tt) * k, s.rz * k)
            }
        }
    }

    /// Hoop strain rate D_tt = v_r / r, 1/s (physics-notes §3.1); zero in planar geometry
    /// (plane strain).
    #[inline]
    pub fn hoop_strain_rate(self, x: DVec2, v: DVec2, r_floor: f64) -> f64 {
        self.hoop_divergence(x, v, r_floor)
    }

    /// Whether a particle at x needs a mirror ghost across the axis (within `support` of r = 0).
    #[inline]
    pub fn needs_axis_ghost(self, x: DVec2, support: f64) -> bool {
        self.is_axisymmetric() && x.x < support
    }

    /// Mirror of a position across the axis, (r, z) -> (-r, z).
    #[inline]
    pub fn mirror_position(x: DVec2) -> DVec2 {
        DVec2::new(-x.x, x.y)
    }

    /// Mirror of a vector (velocity, gradient) across the axis, (a_r, a_z) -> (-a_r, a_z).
    #[inline]
    pub fn mirror_vector(v: DVec2) -> DVec2 {
        DVec2::new(-v.x, v.y)
    }

    /// Keeps a particle in r >= 0: one that crossed the axis during a drift is reflected
    /// (r -> -r, v_r -> -v_r; physics-notes §2.8). Returns true when it reflected.
    #[inline]
    pub fn reflect_at_axis(self, x: &mut DVec2, v: &mut DVec2) -> bool {
        if self.is_axisymmetric() && x.x < 0.0 {
            x.x = -x.x;
            v.x = -v.x;
            true
        } else {
            false
        }
    }

    /// Volume of a sphere of radius R in this geometry's 3-D sense: 4/3 pi R^3 (axisymmetric,
    /// a sphere centred on the axis) or the area pi R^2 per m of depth (planar cylinder).
    #[inline]
    pub fn ball_volume(self, radius: f64) -> f64 {
        match self {
            Geometry::Planar => PI * radius * radius,
            Geometry::Axisymmetric => 4.0 / 3.0 * PI * radius.powi(3),
        }
    }

    /// Equivalent radius of a void of volume V: (3 V / 4 pi)^(1/3) axisymmetric, sqrt(V/pi) planar.
    #[inline]
    pub fn equivalent_radius(self, volume: f64) -> f64 {
        let v = volume.max(0.0);
        match self {
            Geometry::Planar => (v / PI).sqrt(),
            Geometry::Axisymmetric => (3.0 * v / (4.0 * PI)).cbrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::unit;

    /// The four-lane areas are the scalar ones, bitwise, planar and axisymmetric: 40,000
    /// particles with radii from -1 to 100 um about a floor of 1 um (radii below it, and a
    /// NaN, take the floor), densities 500 to 2000 kg/m^3 and masses across ten decades.
    #[test]
    fn four_lane_areas_are_the_scalar_ones() {
        let mut seed = 9u64;
        let floor = 1e-6;
        for geom in [Geometry::Planar, Geometry::Axisymmetric] {
            for k in 0..10_000 {
                let mut r: [f64; 4] = std::array::from_fn(|_| -1e-6 + 101e-6 * unit(&mut seed));
                if k == 123 {
                    r[2] = f64::NAN;
                }
                let rho: [f64; 4] = std::array::from_fn(|_| 500.0 + 1500.0 * unit(&mut seed));
                let m: [f64; 4] =
                    std::array::from_fn(|_| 10f64.powf(-15.0 + 10.0 * unit(&mut seed)));
                let a = geom
                    .particle_area4(F4::new(r), F4::new(rho), F4::new(m), floor)
                    .to_array();
                for l in 0..4 {
                    let x = DVec2::new(r[l], 0.0);
                    let scalar = geom.particle_area(x, rho[l], m[l], floor);
                    assert_eq!(a[l].to_bits(), scalar.to_bits(), "{geom:?} lane {l}");
                }
            }
        }
    }
}
