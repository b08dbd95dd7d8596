//! Normal-incidence transmission of a plane pressure wave from water into a solid half-space
//! (physics-notes §6.2; issue 5).
//!
//! Linear acoustics: T = 2 Z2 / (Z1 + Z2), R = (Z2 - Z1) / (Z2 + Z1), Z1 = rho0 c0 (water),
//! Z2 = rho c_L (solid in uniaxial strain); T = sigma_transmitted / p_incident.
//!
//! Exact impedance matching for a finite amplitude: the incident shock brings the water from
//! rest to (p1, rho1, u1) on the Tait Hugoniot; the reflected shock takes it from state 1 to
//! (p2, rho2, u2) with the jump condition u1 - u2 = sqrt((p2 - p1)(1/rho1 - 1/rho2)) (mass and
//! momentum conservation across a shock moving into state 1); the linear-elastic solid gives
//! p2 = Z2 u2 (interface: equal normal velocity and traction). Solved for p2 by bisection.

use crate::physics::eos::Tait;

/// Transmission and reflection coefficients (T, R).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    /// sigma_transmitted / p_incident.
    pub transmission: f64,
    /// (p_after - p_incident) / p_incident.
    pub reflection: f64,
}

/// Linear acoustic coefficients for impedances z1 (incident side) and z2.
pub fn linear(z1: f64, z2: f64) -> Coefficients {
    Coefficients {
        transmission: 2.0 * z2 / (z1 + z2),
        reflection: (z2 - z1) / (z2 + z1),
    }
}

/// Exact coefficients for an incident Tait shock of amplitude p1 (Pa) onto a linear-elastic
/// solid of impedance z2 = rho c_L.
pub fn tait_on_elastic(tait: &Tait, p1: f64, z2: f64) -> Coefficients {
    let (rho1, u1, _) = tait.hugoniot(p1);
    let residual = |p2: f64| {
        let rho2 = tait.density(p2);
        let du = ((p2 - p1) * (1.0 / rho1 - 1.0 / rho2)).max(0.0).sqrt();
        p2 / z2 - (u1 - du)
    };
    // residual(p1) < 0 for z2 > 0 ... p2 lies between p1 and the rigid-wall limit
    let (mut lo, mut hi) = (p1, 4.0 * p1);
    while residual(hi) < 0.0 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let p2 = 0.5 * (lo + hi);
    Coefficients {
        transmission: p2 / p1,
        reflection: (p2 - p1) / p1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 5's numbers: water/steel (generic steel: rho 7800, E 200 GPa, nu 0.3,
    /// c_L = 5875 m/s) T = 1.9366, R = 0.9366 at small amplitude; at 50 MPa T about 2.01.
    #[test]
    fn water_steel_linear_and_at_50_mpa() {
        let tait = Tait::default();
        let z1 = 1000.0 * 1500.0;
        let (e, nu, rho): (f64, f64, f64) = (200e9, 0.3, 7800.0);
        let c_l = (e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)) / rho).sqrt();
        let z2 = rho * c_l;
        let lin = linear(z1, z2);
        assert!((lin.transmission - 1.9366).abs() < 1e-3, "{lin:?}");
        assert!((lin.reflection - 0.9366).abs() < 1e-3);
        // tiny amplitude: the exact solution tends to the linear one
        let small = tait_on_elastic(&tait, 1e3, z2);
        assert!(
            (small.transmission - lin.transmission).abs() < 1e-4,
            "{small:?}"
        );
        let big = tait_on_elastic(&tait, 50e6, z2);
        println!("50 MPa: {big:?}");
        assert!(big.transmission > lin.transmission + 0.03 && big.transmission < 2.05);
        assert!((big.reflection - (big.transmission - 1.0)).abs() < 1e-12);
    }
}
