//! The kicks' four-lane path: four consecutive liquid particles of a lean run advanced at
//! once in `F4` lanes (AVX where the build has it), each lane the scalar short path of
//! `Simulation::step_in_pool` operation for operation, so bitwise the same state.
//!
//! Where it applies: a lean run (no freeze, shift, XSPH, slip plane or periodic wrap)
//! without the tension clamp, and, in the second kick, a chunk without solid state. The
//! velocities and positions are updated in the flat layout of `F4::from_points` (x0, y0,
//! x1, y1): v += h a and x += dt v act on each component alike, so two registers hold the
//! four particles and no transpose is needed; the densities are contiguous already.
//!
//! Where a lane would leave the scalar path's common case (an exponent beyond
//! `exp_of_small`'s polynomial, a drift across the axis), the function changes nothing and
//! returns false, and the caller runs the scalar path on the four.
//!
//! Speed by design (issue 2): the two kicks with their end-of-step screen were 290
//! instructions per particle of a dam-break step (session 18); with this path (and the
//! walls' short path beside it) the two kick stages take 62 % and 40 % less time.

use super::checks::{ParticleState, StateTests, StepSummary};
use super::{continuity_update4, FREE_SURFACE_LAMBDA};
use crate::geometry::Geometry;
use crate::lanes::{F4, LANES};
use crate::material::SymTensor;
use crate::particles::Kind;
use glam::DVec2;

/// The drift x + dt (v + 0) of four points held flat (the scalar path's XSPH term, + 0,
/// kept: a -0 velocity then gives the same bits), or None where, axisymmetric, a point
/// would end across the axis (r < 0: the scalar path reflects it).
#[inline(always)]
fn drifted(geom: Geometry, dt: f64, x: [F4; 2], v: [F4; 2]) -> Option<[F4; 2]> {
    let xn = [x[0] + dt * (v[0] + 0.0), x[1] + dt * (v[1] + 0.0)];
    if geom.is_axisymmetric() {
        // the r of points 0, 1 are lanes 0 and 2 of each register
        let zero = F4::splat(0.0);
        let crossed = xn[0].less_mask(zero).or(xn[1].less_mask(zero));
        if crossed.0 & 0b0101 != 0 {
            return None;
        }
    }
    Some(xn)
}

/// The four points as two `F4::from_points` registers (points 0, 1 and 2, 3).
#[inline(always)]
fn flat(p: &[DVec2; LANES]) -> [F4; 2] {
    let (a, b) = p.split_at(2);
    [
        F4::from_points(a.try_into().expect("two points")),
        F4::from_points(b.try_into().expect("two points")),
    ]
}

/// The inverse of `flat`.
#[inline(always)]
fn store_flat(f: [F4; 2], p: &mut [DVec2; LANES]) {
    let (a, b) = p.split_at_mut(2);
    f[0].store_points(a.try_into().expect("two points"));
    f[1].store_points(b.try_into().expect("two points"));
}

/// v + (dt/2) a, component-wise (the velocity half of `half_kick`).
#[inline(always)]
fn kicked(v: [F4; 2], acc: [F4; 2], h: f64) -> [F4; 2] {
    [v[0] + h * acc[0], v[1] + h * acc[1]]
}

/// The half kick of four particles (`half_kick` lane by lane) before it is stored: the
/// accelerations and the density rates as lanes, the kicked velocities and densities.
struct HalfKick4 {
    a: [F4; 2],
    vk: [F4; 2],
    d: F4,
    rk: F4,
}

/// `half_kick` of four particles over h = dt/2 (v + h a, rho by `continuity_update4`),
/// None where a lane's exponent leaves the polynomial.
#[inline(always)]
fn half_kick4(
    v: &[DVec2; LANES],
    rho: &[f64; LANES],
    (acc, drho): (&[DVec2; LANES], &[f64; LANES]),
    h: f64,
) -> Option<HalfKick4> {
    let a = flat(acc);
    let d = F4::new(*drho);
    let rk = continuity_update4(F4::new(*rho), d, h)?;
    Some(HalfKick4 {
        a,
        vk: kicked(flat(v), a, h),
        d,
        rk,
    })
}

/// Whether a group of a chunk (`kind` cut to it) is four liquid particles.
#[inline(always)]
pub(super) fn all_liquid(kind: &[Kind]) -> bool {
    kind.len() == LANES && kind.iter().all(|&k| k == Kind::Fluid)
}

/// The first kick of four liquid particles: the half kick (v += dt/2 a, rho by the
/// continuity equation over dt/2), the drift x += dt v, and the predictor of the
/// evaluation at t + dt (the second half kick with the step's starting rates) into
/// `v_eval`, `rho_eval` (KDK leapfrog, `Simulation::step_in_pool`). False, with nothing
/// changed, where a lane leaves the polynomial exponential or, axisymmetric, would drift
/// across the axis (the scalar path reflects it).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn first_kick_liquid4(
    geom: Geometry,
    dt: f64,
    x: &mut [DVec2; LANES],
    v: &mut [DVec2; LANES],
    rho: &mut [f64; LANES],
    (acc, drho): (&[DVec2; LANES], &[f64; LANES]),
    v_eval: &mut [DVec2; LANES],
    rho_eval: &mut [f64; LANES],
) -> bool {
    let h = 0.5 * dt;
    let Some(HalfKick4 { a, vk, d, rk }) = half_kick4(v, rho, (acc, drho), h) else {
        return false;
    };
    let Some(xn) = drifted(geom, dt, flat(x), vk) else {
        return false;
    };
    let Some(re) = continuity_update4(rk, d, h) else {
        return false;
    };
    store_flat(xn, x);
    store_flat(vk, v);
    *rho = rk.to_array();
    store_flat(kicked(vk, a, h), v_eval);
    *rho_eval = re.to_array();
    true
}

/// The time-step maxima of a chunk's four-lane particles, lane by lane (signal speed
/// c + |v|, acceleration |a|), folded into the chunk's `StepSummary` at its end.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct LaneMaxima {
    signal: F4,
    acc: F4,
}

impl LaneMaxima {
    /// The lanes' maxima into the summary (f64::max, exact in any order).
    #[inline]
    pub(super) fn fold_into(self, sum: &mut StepSummary) {
        for (s, a) in self.signal.to_array().into_iter().zip(self.acc.to_array()) {
            sum.signal = sum.signal.max(s);
            sum.acc_max = sum.acc_max.max(a);
        }
    }
}

/// The second kick of four liquid particles without solid state, and their end-of-step
/// tally (`tally`: the screen of `StateTests::may_offend`, the spray count, the time-step
/// maxima; the ledger's increments are zero without the tension clamp): the half kick with
/// the rates of the evaluation at the new state. False, with nothing changed, where a lane
/// leaves the polynomial exponential.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn second_kick_liquid4(
    dt: f64,
    v: &mut [DVec2; LANES],
    rho: &mut [f64; LANES],
    (acc, drho): (&[DVec2; LANES], &[f64; LANES]),
    (x, c, lambda): (&[DVec2; LANES], &[f64; LANES], &[f64; LANES]),
    tests: &StateTests,
    sum: &mut StepSummary,
    maxima: &mut LaneMaxima,
) -> bool {
    let h = 0.5 * dt;
    let Some(HalfKick4 { a, vk, d, rk }) = half_kick4(v, rho, (acc, drho), h) else {
        return false;
    };
    store_flat(vk, v);
    *rho = rk.to_array();
    let state = |l: usize| ParticleState {
        kind: Kind::Fluid,
        x: x[l],
        v: v[l],
        rho: rho[l],
        acc: acc[l],
        drho: drho[l],
        stress: SymTensor::default(),
    };
    if tests.may_offend_liquid4(flat(x), vk, a, rk, d) {
        sum.offenders += (0..LANES)
            .map(|l| u32::from(tests.may_offend(&state(l))))
            .sum::<u32>();
    }
    if tests.spray {
        let surface = F4::new(*lambda).less_mask(F4::splat(FREE_SURFACE_LAMBDA));
        if surface.0 != 0 {
            for l in (0..LANES).filter(|&l| surface.has(l)) {
                sum.spray += u32::from(tests.is_spray(&state(l), lambda[l], FREE_SURFACE_LAMBDA));
            }
        }
    }
    maxima.signal = maxima
        .signal
        .max_with(F4::new(*c) + F4::point_lengths(vk[0], vk[1]));
    maxima.acc = maxima.acc.max_with(F4::point_lengths(a[0], a[1]));
    true
}

/// The first kick of four fixed wall particles of a lean run: the scalar short path of
/// `Simulation::step_in_pool` four at a time (v = 0, the drift x + dt (v + 0), the
/// predicted velocity v). False, with nothing changed, where an axisymmetric lane would
/// lie across the axis after the drift (the scalar path reflects it).
#[inline(always)]
pub(super) fn first_kick_walls4(
    geom: Geometry,
    dt: f64,
    x: &mut [DVec2; LANES],
    v: &mut [DVec2; LANES],
    v_eval: &mut [DVec2; LANES],
) -> bool {
    let zero = F4::splat(0.0);
    let Some(xn) = drifted(geom, dt, flat(x), [zero; 2]) else {
        return false;
    };
    store_flat(xn, x);
    *v = [DVec2::ZERO; LANES];
    *v_eval = [DVec2::ZERO; LANES];
    true
}

/// Four consecutive fixed wall particles (`Kind::Wall`) of a lean run.
#[inline(always)]
pub(super) fn all_walls(kind: &[Kind]) -> bool {
    kind.len() == LANES && kind.iter().all(|&k| k == Kind::Wall)
}

/// The second kick of four fixed wall particles without solid state, and their tally: the
/// scalar short path of `Simulation::step_in_pool` four at a time (the state at the end of
/// the step is the evaluation's, `v_eval` and `rho_eval`; the tally is the screen alone).
/// The screen in lanes (`StateTests::may_offend_boundary4`), and only where it flags a
/// lane the particles' `may_offend` one by one, which counts.
#[inline(always)]
pub(super) fn second_kick_walls4(
    v: &mut [DVec2; LANES],
    rho: &mut [f64; LANES],
    (v_eval, rho_eval): (&[DVec2; LANES], &[f64; LANES]),
    (x, acc, drho): (&[DVec2; LANES], &[DVec2; LANES], &[f64; LANES]),
    tests: &StateTests,
    sum: &mut StepSummary,
) {
    (*v, *rho) = (*v_eval, *rho_eval);
    if tests.may_offend_boundary4(flat(x), flat(v), flat(acc), F4::new(*rho), F4::new(*drho)) {
        sum.offenders += (0..LANES)
            .map(|l| {
                u32::from(tests.may_offend(&ParticleState {
                    kind: Kind::Wall,
                    x: x[l],
                    v: v[l],
                    rho: rho[l],
                    acc: acc[l],
                    drho: drho[l],
                    stress: SymTensor::default(),
                }))
            })
            .sum::<u32>();
    }
}

#[cfg(test)]
mod tests {
    use super::super::{half_kick, predicted, tally};
    use super::*;
    use crate::random::unit;

    /// Random states of four liquid particles near the axis: some drift across it within
    /// the step, some have a half step's ln-density change beyond the polynomial.
    /// Positions, velocities, densities, accelerations and density rates of four particles.
    type Group = ([DVec2; 4], [DVec2; 4], [f64; 4], [DVec2; 4], [f64; 4]);

    fn group(seed: &mut u64) -> Group {
        let mut u = |a: f64, b: f64| a + (b - a) * unit(seed);
        let x = std::array::from_fn(|_| DVec2::new(u(0.0, 4e-6), u(-1e-4, 1e-4)));
        let v = std::array::from_fn(|_| DVec2::new(u(-60.0, 20.0), u(-40.0, 40.0)));
        let rho: [f64; 4] = std::array::from_fn(|_| u(900.0, 1100.0));
        let acc = std::array::from_fn(|_| DVec2::new(u(-1e9, 1e9), u(-1e9, 1e9)));
        // |dt/2 drho/rho| up to 1.1 2^-10 at dt = 1e-8: one lane in eleven beyond
        let drho = rho.map(|r| r * u(-1.1, 1.1) / 1024.0 / 0.5e-8);
        (x, v, rho, acc, drho)
    }

    /// `first_kick_liquid4` is the scalar short path of the first kick (half kick, drift,
    /// axis reflection, predictor), bitwise, in every group it takes; the groups it
    /// declines are left unchanged and are exactly those with a lane that reflects or whose
    /// exponent leaves the polynomial. Axisymmetric and planar, 20,000 groups each (the
    /// coarse runs never cross the axis: `the_lean_kicks_are_the_general_kicks` cannot
    /// see this branch).
    #[test]
    fn four_lane_first_kick_is_the_scalar_one() {
        let dt = 1e-8;
        let mut seed = 3u64;
        for geom in [Geometry::Axisymmetric, Geometry::Planar] {
            let (mut taken, mut declined) = (0, 0);
            for _ in 0..20_000 {
                let (x0, v0, rho0, acc, drho) = group(&mut seed);
                let (mut x, mut v, mut rho) = (x0, v0, rho0);
                let (mut ve, mut re) = ([DVec2::NAN; 4], [f64::NAN; 4]);
                let ok = first_kick_liquid4(
                    geom,
                    dt,
                    &mut x,
                    &mut v,
                    &mut rho,
                    (&acc, &drho),
                    &mut ve,
                    &mut re,
                );
                let mut common = true;
                for l in 0..LANES {
                    let (mut xs, mut vs, mut rs) = (x0[l], v0[l], rho0[l]);
                    common &= (0.5 * dt * drho[l] / rs).abs()
                        < crate::physics::continuity::SMALL_EXPONENT;
                    half_kick(&mut vs, &mut rs, acc[l], drho[l], dt);
                    let mut xn = xs + dt * (vs + DVec2::ZERO);
                    common &= !geom.reflect_at_axis(&mut xn, &mut vs);
                    xs = xn;
                    let (vp, rp) = predicted(vs, rs, acc[l], drho[l], dt);
                    common &= (0.5 * dt * drho[l] / rs).abs()
                        < crate::physics::continuity::SMALL_EXPONENT;
                    if ok {
                        let bits = |p: DVec2| [p.x.to_bits(), p.y.to_bits()];
                        assert_eq!(bits(x[l]), bits(xs));
                        assert_eq!(bits(v[l]), bits(vs));
                        assert_eq!(rho[l].to_bits(), rs.to_bits());
                        assert_eq!(bits(ve[l]), bits(vp));
                        assert_eq!(re[l].to_bits(), rp.to_bits());
                    }
                }
                assert_eq!(ok, common, "declined exactly the uncommon groups");
                if !ok {
                    assert_eq!((x, v, rho), (x0, v0, rho0), "a declined group is unchanged");
                    assert!(ve.iter().all(|p| p.is_nan()) && re.iter().all(|r| r.is_nan()));
                }
                taken += usize::from(ok);
                declined += usize::from(!ok);
            }
            assert!(
                taken > 1000 && declined > 1000,
                "{geom:?}: {taken} taken, {declined} declined"
            );
        }
    }

    /// End-of-step tests whose domain and density band cut through the states of `group`
    /// (r up to 4 um against a box to 3.5 um, y to 100 um against 90 um), spray counted.
    fn screen_tests() -> StateTests {
        StateTests {
            lo: DVec2::new(0.0, -0.9e-4),
            hi: DVec2::new(3.5e-6, 0.9e-4),
            band: (0.92, 1.08),
            rho0_liquid: 1000.0,
            rho0_solid: None,
            spray: true,
        }
    }

    /// `second_kick_liquid4` is the scalar short path of the second kick and its tally
    /// (`tally`: offenders of the screen, spray, the time-step maxima), bitwise, in every
    /// group it takes, with the tests' domain and band cutting through the states so that
    /// the screen and the spray count both act; a declined group is left unchanged.
    #[test]
    fn four_lane_second_kick_is_the_scalar_one() {
        let dt = 1e-8;
        let tests = screen_tests();
        let mut seed = 4u64;
        let (mut taken, mut offenders, mut spray) = (0, 0, 0);
        for _ in 0..20_000 {
            let (x, v0, rho0, acc, drho) = group(&mut seed);
            let c: [f64; 4] = std::array::from_fn(|_| 1400.0 + 200.0 * unit(&mut seed));
            let lambda: [f64; 4] = std::array::from_fn(|_| unit(&mut seed));
            let (mut v, mut rho) = (v0, rho0);
            let (mut sum, mut maxima) = (StepSummary::default(), LaneMaxima::default());
            let ok = second_kick_liquid4(
                dt,
                &mut v,
                &mut rho,
                (&acc, &drho),
                (&x, &c, &lambda),
                &tests,
                &mut sum,
                &mut maxima,
            );
            if !ok {
                assert_eq!((v, rho), (v0, rho0), "a declined group is unchanged");
                continue;
            }
            maxima.fold_into(&mut sum);
            let mut want = StepSummary::default();
            for l in 0..LANES {
                let (mut vs, mut rs) = (v0[l], rho0[l]);
                half_kick(&mut vs, &mut rs, acc[l], drho[l], dt);
                assert_eq!(
                    [v[l].x.to_bits(), v[l].y.to_bits()],
                    [vs.x.to_bits(), vs.y.to_bits()]
                );
                assert_eq!(rho[l].to_bits(), rs.to_bits());
                let state = ParticleState {
                    kind: Kind::Fluid,
                    x: x[l],
                    v: vs,
                    rho: rs,
                    acc: acc[l],
                    drho: drho[l],
                    stress: SymTensor::default(),
                };
                tally(&tests, &mut want, &state, lambda[l], c[l], [0.0; 5]);
            }
            assert_eq!(sum.offenders, want.offenders);
            assert_eq!(sum.spray, want.spray);
            assert_eq!(sum.signal.to_bits(), want.signal.to_bits());
            assert_eq!(sum.acc_max.to_bits(), want.acc_max.to_bits());
            assert_eq!(sum.work, want.work);
            taken += 1;
            offenders += want.offenders;
            spray += want.spray;
        }
        assert!(taken > 10_000, "{taken} taken");
        assert!(
            offenders > 1000 && spray > 100,
            "{offenders} offenders, {spray} spray"
        );
    }

    /// `second_kick_walls4` is the walls' scalar short path (state from the evaluation, the
    /// screen's count), bitwise, with offenders of every kind: NaN and infinite terms,
    /// densities at and below zero, positions outside the box; 20,000 groups.
    #[test]
    fn four_lane_wall_kick_is_the_scalar_one() {
        let tests = screen_tests();
        let mut seed = 8u64;
        let mut offenders = 0;
        for k in 0..20_000 {
            let (x, _, rho_e, acc, drho) = group(&mut seed);
            let mut x = x;
            let mut rho_e = rho_e;
            let mut v_e: [DVec2; 4] =
                std::array::from_fn(|_| DVec2::new(unit(&mut seed), unit(&mut seed)));
            // one group in 20 with an offender: each kind of fault in turn
            if k % 20 == 0 {
                let l = (k / 20) % 4;
                match (k / 80) % 4 {
                    0 => v_e[l].y = f64::NAN,
                    1 => rho_e[l] = if k % 3 == 0 { 0.0 } else { -1.0 },
                    2 => x[l].x = 1.0,
                    _ => rho_e[l] = f64::INFINITY,
                }
            }
            let (mut v, mut rho) = ([DVec2::ZERO; 4], [0.0; 4]);
            let mut sum = StepSummary::default();
            second_kick_walls4(
                &mut v,
                &mut rho,
                (&v_e, &rho_e),
                (&x, &acc, &drho),
                &tests,
                &mut sum,
            );
            let mut want = 0;
            for l in 0..LANES {
                assert_eq!(v[l].x.to_bits(), v_e[l].x.to_bits());
                assert_eq!(v[l].y.to_bits(), v_e[l].y.to_bits());
                assert_eq!(rho[l].to_bits(), rho_e[l].to_bits());
                let state = ParticleState {
                    kind: Kind::Wall,
                    x: x[l],
                    v: v_e[l],
                    rho: rho_e[l],
                    acc: acc[l],
                    drho: drho[l],
                    stress: SymTensor::default(),
                };
                want += u32::from(tests.may_offend(&state));
            }
            assert_eq!(sum.offenders, want, "group {k}");
            offenders += want;
        }
        assert!(offenders >= 900, "{offenders} offenders");
    }

    /// `first_kick_walls4` is the walls' scalar short path of the first kick (v = 0, the
    /// drift, the axis reflection, v_eval), bitwise, in every group it takes; it declines
    /// exactly the groups with a lane across the axis and leaves them unchanged.
    /// Axisymmetric and planar, 20,000 groups each, lanes at -0 and below the axis in each
    /// lane in turn.
    #[test]
    fn four_lane_wall_drift_is_the_scalar_one() {
        let dt = 1e-8;
        let mut seed = 12u64;
        for geom in [Geometry::Axisymmetric, Geometry::Planar] {
            let (mut taken, mut declined) = (0, 0);
            for k in 0..20_000 {
                let (mut x0, v0, ..) = group(&mut seed);
                // a -0 radius (it drifts to +0) and one below the axis, in each lane in turn
                let l = (k / 50) % 4;
                match k % 50 {
                    0 => x0[l].x = -0.0,
                    1 => x0[l].x = -1e-7,
                    _ => {}
                }
                let (mut x, mut v, mut ve) = (x0, v0, [DVec2::NAN; 4]);
                let ok = first_kick_walls4(geom, dt, &mut x, &mut v, &mut ve);
                let mut crosses = false;
                for l in 0..LANES {
                    // the scalar short path (Simulation::step_in_pool)
                    let mut vs = DVec2::ZERO;
                    let mut xn = x0[l] + dt * (vs + DVec2::ZERO);
                    crosses |= geom.reflect_at_axis(&mut xn, &mut vs);
                    let xs = xn;
                    let bits = |p: DVec2| [p.x.to_bits(), p.y.to_bits()];
                    if ok {
                        assert_eq!(bits(x[l]), bits(xs), "{geom:?} group {k}");
                        assert_eq!(bits(v[l]), bits(vs));
                        assert_eq!(bits(ve[l]), bits(vs));
                    }
                }
                assert_eq!(ok, !crosses, "{geom:?} group {k}");
                if ok {
                    taken += 1;
                } else {
                    assert_eq!((x, v), (x0, v0), "a declined group is unchanged");
                    declined += 1;
                }
            }
            assert!(taken > 10_000, "{geom:?}: {taken} taken");
            if geom.is_axisymmetric() {
                assert!(declined >= 400, "{declined} declined");
            }
        }
    }
}
