//! Monaghan artificial viscosity (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30, eq. 4.1-4.2).
//!
//! Pi_ab = (-alpha c_bar mu_ab + beta mu_ab^2) / rho_bar for approaching pairs
//! (v_ab . x_ab < 0), mu_ab = h v_ab . x_ab / (|x_ab|^2 + 0.01 h^2). Written as a viscous
//! pressure q_ab = rho_bar^2 Pi_ab entering the pair term like p (volume form, see momentum.rs):
//! dv_a/dt += -(1/rho_a) sum_b V_b q_ab grad W (area-weighted like the pressure term).

/// Viscous pressure q_ab = rho_bar (-alpha c_bar mu + beta mu^2), Pa; zero for receding pairs.
#[inline(always)]
pub fn monaghan_viscous_pressure(
    vx: f64,
    r2: f64,
    h: f64,
    c_bar: f64,
    rho_bar: f64,
    alpha: f64,
    beta: f64,
) -> f64 {
    // receding pairs through min(v.x, 0) (mu = 0, q = +0 exactly as a branch would give)
    // rather than a branch: the sign of v_ab . x_ab is a coin toss in a resting liquid, and
    // the mispredicted branch cost more than the division it skips
    let mu = h * vx.min(0.0) / (r2 + 0.01 * h * h);
    rho_bar * (-alpha * c_bar * mu + beta * mu * mu)
}
