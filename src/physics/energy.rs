//! Energies of the particle states (issue 7's energy budget). Each is the integral of the
//! work its equation of state or constitutive law stores, so that the budget
//! kinetic + internal + dissipated - external = initial measures the discretisation alone.

use crate::material::{SolidEos, SolidMaterial, SymTensor};
use crate::physics::eos::Tait;

/// Specific internal energy of Tait liquid, J/kg: e(rho) = int_rho0^rho p(rho')/rho'^2 drho'
/// with p = max(B[(rho/rho0)^gamma - 1], p_min) as the code uses it (Monaghan 1994, the
/// compressible-SPH energy of a barotropic fluid). With x = rho/rho0 and x_m the density
/// ratio where p = p_min:
///   e = (B/rho0) [(x^(gamma-1) - 1)/(gamma - 1) + 1/x - 1]                  for x >= x_m,
///   e = e(x_m) + (p_min/rho0) (1/x_m - 1/x)                                for x <  x_m.
pub fn tait_specific_energy(tait: &Tait, p_min: f64, rho: f64) -> f64 {
    let b = tait.b();
    let g = tait.gamma;
    let smooth = |x: f64| b / tait.rho0 * ((x.powf(g - 1.0) - 1.0) / (g - 1.0) + 1.0 / x - 1.0);
    let x = rho / tait.rho0;
    let x_m = if p_min > -b {
        (1.0 + p_min / b).powf(1.0 / g)
    } else {
        0.0
    };
    if x >= x_m {
        smooth(x)
    } else {
        smooth(x_m) + p_min / tait.rho0 * (1.0 / x_m - 1.0 / x)
    }
}

/// Specific volumetric energy of a solid, J/kg: int_rho0^rho p(rho')/rho'^2 drho'. Linear
/// EOS p = K (x - 1): e = (K/rho0) [ln x + 1/x - 1] (exact); Mie–Grüneisen (at e = 0):
/// composite Simpson rule in x with 64 panels (relative error < 1e-9 for |x - 1| < 0.3).
pub fn solid_volumetric_energy(m: &SolidMaterial, rho: f64) -> f64 {
    let x = rho / m.density;
    match m.eos {
        SolidEos::Linear => m.bulk_modulus() / m.density * (x.ln() + 1.0 / x - 1.0),
        SolidEos::MieGruneisen { .. } => {
            // p/rho^2 drho = p(x)/(rho0 x^2) dx
            let f = |x: f64| m.pressure(x * m.density) / (m.density * x * x);
            let n = 64;
            let hx = (x - 1.0) / n as f64;
            let mut s = f(1.0) + f(x);
            for k in 1..n {
                let w = if k % 2 == 1 { 4.0 } else { 2.0 };
                s += w * f(1.0 + k as f64 * hx);
            }
            s * hx / 3.0
        }
    }
}

/// Elastic energy of the deviatoric stress per unit volume, J/m^3: S:S / (4 G) (linear
/// isotropic elasticity, e.g. Timoshenko & Goodier §10; S_tt counts in S:S in the
/// axisymmetric geometry).
pub fn deviatoric_energy_density(s: &SymTensor, shear_modulus: f64) -> f64 {
    s.double_dot(s) / (4.0 * shear_modulus)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tension clamp books exactly the Tait internal energy the particle would have
    /// gained below the clamp density: m [e(rho) - e(rho_c)] = its returned energy, to 1e-9
    /// relative, for densities 0.1 % to 90 % below rho_c; above rho_c it changes nothing.
    #[test]
    fn tension_clamp_books_the_internal_energy_below_the_floor() {
        use crate::physics::eos::tension_clamp;
        let t = Tait::default();
        let p_min = -10e6;
        let rho_c = t.density(p_min);
        assert!((t.pressure(rho_c) / p_min - 1.0).abs() < 1e-9);
        assert_eq!(
            tension_clamp(1.001 * rho_c, rho_c, p_min),
            (1.001 * rho_c, 0.0)
        );
        for f in [0.999, 0.99, 0.5, 0.1] {
            let rho = f * rho_c;
            let (r, e) = tension_clamp(rho, rho_c, p_min);
            assert_eq!(r, rho_c);
            let want =
                tait_specific_energy(&t, p_min, rho) - tait_specific_energy(&t, p_min, rho_c);
            assert!(
                e > 0.0 && (e / want - 1.0).abs() < 1e-9,
                "{f}: {e} vs {want}"
            );
        }
    }

    /// e(rho) is the integral of p/rho^2: check it by differentiation at several densities,
    /// across the p_min kink, to 1e-7 (central difference, step 1e-5 rho0).
    #[test]
    fn tait_energy_derivative_is_p_over_rho_squared() {
        let t = Tait::default();
        let p_min = -10e6;
        assert_eq!(tait_specific_energy(&t, p_min, t.rho0), 0.0);
        // the kink at p = p_min lies at x_m = 0.995495: points stay 1e-4 away from it
        for x in [0.9, 0.99, 0.9954, 0.9956, 1.0, 1.05, 1.3] {
            let rho = x * t.rho0;
            let d = 1e-5 * t.rho0;
            let de = (tait_specific_energy(&t, p_min, rho + d)
                - tait_specific_energy(&t, p_min, rho - d))
                / (2.0 * d);
            let p = t.pressure(rho).max(p_min);
            let want = p / (rho * rho);
            assert!(
                (de - want).abs() <= 1e-7 * want.abs().max(1.0),
                "x = {x}: {de} vs {want}"
            );
        }
    }
}
