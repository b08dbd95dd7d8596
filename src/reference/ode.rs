//! Adaptive Dormand–Prince 5(4) integrator for small fixed-size ODE systems.
//!
//! Method: J. R. Dormand & P. J. Prince, "A family of embedded Runge–Kutta formulae",
//! J. Comput. Appl. Math. 6 (1980) 19–26 (the RK5(4)7M pair, FSAL). Error norm and step-size
//! controller as in Hairer, Nørsett & Wanner, "Solving Ordinary Differential Equations I",
//! 2nd ed. (1993), §II.4, eqs. (4.11)–(4.13) (the `DOPRI5` code): with the embedded error
//! e = y5 - y4, err = sqrt( (1/N) sum_i (e_i / (atol + rtol max(|y_i|, |y_new,i|)))^2 ),
//! accept when err <= 1 and set h_new = h min(5, max(0.2, 0.9 err^(-1/5))).
//!
//! Events: a scalar event function g(t, y) that is positive at the start; integration stops at
//! the first accepted step where g <= 0, and the crossing is located by bisection in which
//! each trial point is a fresh (5th-order) Dormand–Prince sub-step of size theta h from the
//! start of that step, to a relative time tolerance `event_tol` (default 1e-13).

/// Dormand–Prince nodes c_i (Dormand & Prince 1980, Table 2).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
/// Dormand–Prince coupling coefficients a_ij (lower triangle, row i uses stages 0..i).
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Error weights b5 - b4 (5th-order minus embedded 4th-order weights).
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Options of [`dopri5`].
#[derive(Clone, Copy, Debug)]
pub struct DpOptions {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (same for all components; scale the state if needed).
    pub atol: f64,
    /// Initial step; 0 selects it automatically (Hairer et al. 1993, §II.4 "starting step").
    pub h0: f64,
    /// Largest step allowed (also bounds the spacing of the returned samples).
    pub h_max: f64,
    /// Maximum number of attempted steps.
    pub max_steps: usize,
    /// Relative tolerance on the located event time.
    pub event_tol: f64,
}

impl Default for DpOptions {
    fn default() -> Self {
        DpOptions {
            rtol: 1e-10,
            atol: 1e-12,
            h0: 0.0,
            h_max: f64::INFINITY,
            max_steps: 1_000_000,
            event_tol: 1e-13,
        }
    }
}

/// Why [`dopri5`] stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DpStatus {
    /// t_end reached.
    Finished,
    /// The event function crossed zero (last sample is the located crossing).
    Event,
    /// `max_steps` exhausted.
    MaxSteps,
    /// The step fell below 1e-14 |t| (singularity) or the state became non-finite.
    StepTooSmall,
}

/// Accepted samples of [`dopri5`] and its statistics.
#[derive(Clone, Debug)]
pub struct DpSolution<const N: usize> {
    /// Times of the accepted steps (the first is t0; with an event the last is the crossing).
    pub t: Vec<f64>,
    /// States at `t`.
    pub y: Vec<[f64; N]>,
    /// Stop reason.
    pub status: DpStatus,
    /// Accepted and rejected steps, right-hand-side evaluations.
    pub n_accepted: usize,
    pub n_rejected: usize,
    pub n_eval: usize,
}

/// One Dormand–Prince step of size h from (t, y) with k1 = f(t, y) given.
/// Returns (y5, k7 = f(t + h, y5), err) with the Hairer norm of the embedded error
/// (y_n+1 = y_n + h sum_i b_i k_i, b = row 7 of A; Dormand & Prince 1980).
fn dp_step<const N: usize, F: FnMut(f64, &[f64; N]) -> [f64; N]>(
    f: &mut F,
    t: f64,
    y: &[f64; N],
    k1: &[f64; N],
    h: f64,
    rtol: f64,
    atol: f64,
) -> ([f64; N], [f64; N], f64) {
    let mut k = [[0.0; N]; 7];
    k[0] = *k1;
    let mut yi = [0.0; N];
    for s in 1..7 {
        for n in 0..N {
            let mut acc = 0.0;
            for j in 0..s {
                acc += A[s][j] * k[j][n];
            }
            yi[n] = y[n] + h * acc;
        }
        k[s] = f(t + C[s] * h, &yi);
    }
    // Stage 7 is evaluated at y5 itself (FSAL), so yi now holds y5 and k[6] = f(t + h, y5).
    let mut sum = 0.0;
    for n in 0..N {
        let mut e = 0.0;
        for s in 0..7 {
            e += E[s] * k[s][n];
        }
        let sc = atol + rtol * y[n].abs().max(yi[n].abs());
        sum += (h * e / sc).powi(2);
    }
    (yi, k[6], (sum / N.max(1) as f64).sqrt())
}

/// Integrate y' = f(t, y) from (t0, y0) to t_end with the adaptive Dormand–Prince 5(4) pair
/// (Dormand & Prince 1980; controller of Hairer, Nørsett & Wanner 1993, §II.4), stopping early
/// at the first zero crossing (from > 0 to <= 0) of the event function g(t, y), located to
/// relative time tolerance `opts.event_tol` by bisection on re-computed sub-steps.
/// Pass `|_, _| 1.0` for no event. Returns every accepted (t, y) sample.
pub fn dopri5<const N: usize, F, G>(
    mut f: F,
    t0: f64,
    y0: [f64; N],
    t_end: f64,
    opts: &DpOptions,
    mut g: G,
) -> DpSolution<N>
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
    G: FnMut(f64, &[f64; N]) -> f64,
{
    let dir = if t_end >= t0 { 1.0 } else { -1.0 };
    let mut sol = DpSolution {
        t: vec![t0],
        y: vec![y0],
        status: DpStatus::Finished,
        n_accepted: 0,
        n_rejected: 0,
        n_eval: 1,
    };
    let (mut t, mut y) = (t0, y0);
    let mut k1 = f(t, &y);
    let mut g_old = g(t, &y);
    let span = (t_end - t0).abs();
    let mut h = if opts.h0 > 0.0 {
        opts.h0
    } else {
        // Hairer et al. (1993) starting-step heuristic, first part: h = 0.01 |y|/|f|.
        let (mut d0, mut d1) = (0.0f64, 0.0f64);
        for n in 0..N {
            let sc = opts.atol + opts.rtol * y[n].abs();
            d0 += (y[n] / sc).powi(2);
            d1 += (k1[n] / sc).powi(2);
        }
        if d0 < 1e-10 || d1 < 1e-10 {
            1e-6 * span
        } else {
            0.01 * (d0 / d1).sqrt()
        }
    }
    .min(opts.h_max)
    .min(span);
    let mut steps = 0;
    while dir * (t_end - t) > 0.0 {
        if steps >= opts.max_steps {
            sol.status = DpStatus::MaxSteps;
            break;
        }
        steps += 1;
        h = h.min((t_end - t).abs());
        if h <= 1e-14 * t.abs().max(span * 1e-6) {
            sol.status = DpStatus::StepTooSmall;
            break;
        }
        let (y_new, k_new, err) = dp_step(&mut f, t, &y, &k1, dir * h, opts.rtol, opts.atol);
        sol.n_eval += 6;
        if !err.is_finite() || err > 1.0 {
            sol.n_rejected += 1;
            let fac = if err.is_finite() {
                (0.9 * err.powf(-0.2)).max(0.2)
            } else {
                0.2
            };
            h *= fac;
            continue;
        }
        let t_new = t + dir * h;
        let g_new = g(t_new, &y_new);
        if g_old > 0.0 && g_new <= 0.0 {
            // Bisection in theta on fresh sub-steps from (t, y): g(t + theta h) changes sign.
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            let mut y_hi = y_new;
            while (hi - lo) * h > opts.event_tol * t_new.abs().max(h) {
                let mid = 0.5 * (lo + hi);
                let (ym, _, _) = dp_step(&mut f, t, &y, &k1, dir * mid * h, opts.rtol, opts.atol);
                sol.n_eval += 6;
                if g(t + dir * mid * h, &ym) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                    y_hi = ym;
                }
            }
            sol.t.push(t + dir * hi * h);
            sol.y.push(y_hi);
            sol.n_accepted += 1;
            sol.status = DpStatus::Event;
            return sol;
        }
        t = t_new;
        y = y_new;
        k1 = k_new;
        g_old = g_new;
        sol.t.push(t);
        sol.y.push(y);
        sol.n_accepted += 1;
        h = (h * (0.9 * err.max(1e-10).powf(-0.2)).min(5.0)).min(opts.h_max);
    }
    sol
}

/// [`dopri5`] with a boolean stop predicate on the state: the step where `stop` first becomes
/// true is located by bisection (event function +1 / -1).
pub fn dopri5_until<const N: usize, F, S>(
    f: F,
    t0: f64,
    y0: [f64; N],
    t_end: f64,
    opts: &DpOptions,
    mut stop: S,
) -> DpSolution<N>
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
    S: FnMut(f64, &[f64; N]) -> bool,
{
    dopri5(
        f,
        t0,
        y0,
        t_end,
        opts,
        move |t, y| if stop(t, y) { -1.0 } else { 1.0 },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_and_exponential() {
        // y'' = -y: y(2 pi) = y(0) to tolerance level.
        let s = dopri5(
            |_, y: &[f64; 2]| [y[1], -y[0]],
            0.0,
            [1.0, 0.0],
            2.0 * std::f64::consts::PI,
            &DpOptions::default(),
            |_, _| 1.0,
        );
        assert_eq!(s.status, DpStatus::Finished);
        let y = s.y.last().unwrap();
        assert!((y[0] - 1.0).abs() < 1e-9 && y[1].abs() < 1e-9, "{y:?}");
        // y' = y: y(1) = e
        let s = dopri5(
            |_, y: &[f64; 1]| [y[0]],
            0.0,
            [1.0],
            1.0,
            &DpOptions::default(),
            |_, _| 1.0,
        );
        assert!((s.y.last().unwrap()[0] - std::f64::consts::E).abs() < 1e-9);
    }

    #[test]
    fn event_located_to_round_off() {
        // y = cos t crosses 0 at pi/2; stop predicate y < 0.5 first true at pi/3.
        let o = DpOptions::default();
        let s = dopri5(
            |_, y: &[f64; 2]| [y[1], -y[0]],
            0.0,
            [1.0, 0.0],
            10.0,
            &o,
            |_, y| y[0],
        );
        assert_eq!(s.status, DpStatus::Event);
        let te = *s.t.last().unwrap();
        assert!(
            (te / std::f64::consts::FRAC_PI_2 - 1.0).abs() < 1e-10,
            "{te}"
        );
        let s = dopri5_until(
            |_, y: &[f64; 2]| [y[1], -y[0]],
            0.0,
            [1.0, 0.0],
            10.0,
            &o,
            |_, y| y[0] < 0.5,
        );
        assert!((s.t.last().unwrap() / (std::f64::consts::PI / 3.0) - 1.0).abs() < 1e-10);
    }
}
