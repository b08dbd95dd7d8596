//! The end-of-step tests of one particle's state (what `check_finite`, `remove_spray` and
//! `stable_dt` look for), in one place, and a screen of them that the second kick applies
//! while it holds the particle's new state (`StepSummary`): the scans over every particle
//! run only when the screen finds a particle that may fail, or when a removal or a
//! re-evaluation has changed the particles since the kick.
//!
//! Speed by design (issue 2): the three scans cost 0.078 s of a 1.15 s dam-break bench of
//! 100 steps (check_finite alone 0.055 s). The screen is conservative: it never passes a
//! particle that `check_finite` would stop (a sum of the state is finite only if every term
//! is; the density band is narrowed by 1e-12 and tested by products, not divided), and a
//! particle it flags only sends the step to the exact scans, which decide. The spray count
//! and the maxima of the time-step criteria are exact (the maxima in any order). So the
//! step's answers are bitwise the scans' (tested: `the_step_summary_gives_the_scans_answers`
//! below).

use crate::lanes::{F4, M4};
use crate::material::SymTensor;
use crate::particles::Kind;
use glam::DVec2;

/// The bounds a sane particle state keeps (Setup::domain, Setup::density_band) and the
/// reference densities the band is relative to.
#[derive(Clone, Copy, Debug)]
pub(super) struct StateTests {
    pub(super) lo: DVec2,
    pub(super) hi: DVec2,
    pub(super) band: (f64, f64),
    /// The liquid's rho0 (Tait), kg/m^3.
    pub(super) rho0_liquid: f64,
    /// The solid's reference density (None without a solid).
    pub(super) rho0_solid: Option<f64>,
    /// Whether spray removal is on (`run.spray_removal` > 0).
    pub(super) spray: bool,
}

/// The state of one particle that the end-of-step tests read.
#[derive(Clone, Copy, Debug)]
pub(super) struct ParticleState {
    pub(super) kind: Kind,
    pub(super) x: DVec2,
    pub(super) v: DVec2,
    pub(super) rho: f64,
    /// The rates of the last evaluation.
    pub(super) acc: DVec2,
    pub(super) drho: f64,
    /// Deviatoric stress (zero for a particle without solid state).
    pub(super) stress: SymTensor,
}

/// A density that is finite and positive.
#[inline]
pub(super) fn density_ok(rho: f64) -> bool {
    rho.is_finite() && rho > 0.0
}

/// Finite rates of the last evaluation.
#[inline]
pub(super) fn rates_finite(acc: DVec2, drho: f64) -> bool {
    acc.is_finite() && drho.is_finite()
}

/// A finite stress tensor.
#[inline]
pub(super) fn stress_finite(s: &SymTensor) -> bool {
    s.rr.is_finite() && s.zz.is_finite() && s.rz.is_finite() && s.tt.is_finite()
}

/// Relative narrowing of the density band in the screen (`StateTests::may_offend`): far above
/// the rounding of rho / rho_ref (1.1e-16) and of the band's products (2.2e-16), far below
/// any band a case sets.
const SCREEN_MARGIN: f64 = 1e-12;

impl StateTests {
    /// Reference density of a particle of kind k (the solid's for solid kinds when the case
    /// has a solid, the liquid's otherwise).
    #[inline]
    pub(super) fn rho_ref(&self, k: Kind) -> f64 {
        match (k.is_solid(), self.rho0_solid) {
            (true, Some(r)) => r,
            _ => self.rho0_liquid,
        }
    }

    /// rho / rho_ref outside the sane band, for a dynamic particle.
    #[inline]
    pub(super) fn out_of_band(&self, k: Kind, rho: f64) -> bool {
        let ratio = rho / self.rho_ref(k);
        k.is_dynamic() && !(self.band.0..=self.band.1).contains(&ratio)
    }

    /// Outside the domain box.
    #[inline]
    pub(super) fn outside(&self, x: DVec2) -> bool {
        x.x < self.lo.x || x.y < self.lo.y || x.x > self.hi.x || x.y > self.hi.y
    }

    /// Any of `check_finite`'s tests fails: a non-finite position, velocity, rate or stress,
    /// a density that is not finite and positive or out of the band, or a position outside
    /// the domain. (Non-short-circuit: every test is evaluated, no branch per test.)
    #[inline]
    pub(super) fn offends(&self, p: &ParticleState) -> bool {
        !p.x.is_finite()
            | !p.v.is_finite()
            | !density_ok(p.rho)
            | self.out_of_band(p.kind, p.rho)
            | !rates_finite(p.acc, p.drho)
            | !stress_finite(&p.stress)
            | self.outside(p.x)
    }

    /// The screen of `offends` the second kick applies: false only where `offends` is false
    /// (conservative; it may be true where `offends` is not). The finiteness tests are one
    /// test of a sum (NaN or an infinity in any term leaves it non-finite; an overflow of
    /// finite terms only flags); a density passes only inside the band narrowed by
    /// `SCREEN_MARGIN`, tested by products, without the division.
    #[inline]
    pub(super) fn may_offend(&self, p: &ParticleState) -> bool {
        let (x, v, acc, s) = (p.x, p.v, p.acc, &p.stress);
        // summed as a tree, not a chain of eleven dependent adds (the screen needs only the
        // sum's finiteness, which any order keeps but for the overflow it flags)
        let sum = ((x.x + x.y) + (v.x + v.y))
            + ((p.rho + p.drho) + (acc.x + acc.y))
            + ((s.rr + s.zz) + (s.rz + s.tt));
        let (lo, hi) = self.screen_band(p.kind);
        let in_band = p.rho >= lo && p.rho <= hi;
        !sum.is_finite() | !(p.rho > 0.0) | (p.kind.is_dynamic() & !in_band) | self.outside(x)
    }

    /// The densities (kg/m^3) the screen passes surely inside the band for a particle of
    /// kind k: the band narrowed by `SCREEN_MARGIN`, times the reference density.
    #[inline]
    pub(super) fn screen_band(&self, k: Kind) -> (f64, f64) {
        let r = self.rho_ref(k);
        (
            self.band.0 * (1.0 + SCREEN_MARGIN) * r,
            self.band.1 * (1.0 - SCREEN_MARGIN) * r,
        )
    }

    /// `may_offend` of four liquid particles without solid state at once (the kicks'
    /// four-lane path, `kick_lanes`), their positions, velocities and accelerations held
    /// flat (`F4::from_points`: [0] points 0, 1, [1] points 2, 3): false only where
    /// `may_offend` would pass all four but for an overflow of finite terms (the sums are
    /// grouped per lane, not as `may_offend`'s tree: conservative all the same, since a NaN
    /// or an infinity in any term leaves its lane's sum non-finite); true sends the caller
    /// to `may_offend` particle by particle, which counts.
    #[inline(always)]
    pub(super) fn may_offend_liquid4(
        &self,
        x: [F4; 2],
        v: [F4; 2],
        acc: [F4; 2],
        rho: F4,
        drho: F4,
    ) -> bool {
        let (lo, hi) = self.screen_band(Kind::Fluid);
        let in_band = F4::splat(lo)
            .less_equal_mask(rho)
            .and(rho.less_equal_mask(F4::splat(hi)));
        self.may_offend4((x, v, acc), (rho, drho), in_band)
    }

    /// `may_offend_liquid4` of four boundary particles without solid state (not dynamic:
    /// no density band), for the fixed walls' four-lane path of the second kick.
    #[inline(always)]
    pub(super) fn may_offend_boundary4(
        &self,
        x: [F4; 2],
        v: [F4; 2],
        acc: [F4; 2],
        rho: F4,
        drho: F4,
    ) -> bool {
        self.may_offend4((x, v, acc), (rho, drho), M4::ALL)
    }

    /// The four-lane screen with the lanes' density-band test `in_band` (all ones where
    /// the kind has none).
    #[inline(always)]
    fn may_offend4(
        &self,
        (x, v, acc): ([F4; 2], [F4; 2], [F4; 2]),
        (rho, drho): (F4, F4),
        in_band: M4,
    ) -> bool {
        let finite = ((x[0] + v[0]) + acc[0]).all_finite()
            & ((x[1] + v[1]) + acc[1]).all_finite()
            & (rho + drho).all_finite();
        let positive = F4::splat(0.0).less_mask(rho);
        let (blo, bhi) = (
            F4::new([self.lo.x, self.lo.y, self.lo.x, self.lo.y]),
            F4::new([self.hi.x, self.hi.y, self.hi.x, self.hi.y]),
        );
        let outside = |p: F4| p.less_mask(blo).or(bhi.less_mask(p));
        !(finite
            & (in_band.and(positive) == M4::ALL)
            & (outside(x[0]).or(outside(x[1])) == M4::NONE))
    }

    /// Liquid spray out of the density band (`remove_spray`): a liquid particle at a free
    /// surface (moment eigenvalue `lambda` of the last evaluation below `lambda_surface`)
    /// with a finite state and rho / rho0 outside the band.
    #[inline]
    pub(super) fn is_spray(&self, p: &ParticleState, lambda: f64, lambda_surface: f64) -> bool {
        // the cheap tests first (the conjunction is the same in any order)
        p.kind == Kind::Fluid && lambda < lambda_surface && {
            let ratio = p.rho / self.rho0_liquid;
            ratio.is_finite()
                && p.x.is_finite()
                && p.v.is_finite()
                && !(self.band.0..=self.band.1).contains(&ratio)
        }
    }
}

/// What the second kick learns of a chunk of particles: the energy ledger's increments, the
/// number of particles that `StateTests::may_offend` flags and of spray out of the band, and the
/// maxima of the time-step criteria over dynamic particles (signal speed c + |v|, m/s;
/// acceleration |a|, m/s^2).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct StepSummary {
    pub(super) work: [f64; 5],
    pub(super) offenders: u32,
    pub(super) spray: u32,
    pub(super) signal: f64,
    pub(super) acc_max: f64,
}

impl StepSummary {
    /// The time-step maxima with one more dynamic particle (`f64::max`, as `stable_dt`).
    #[inline]
    pub(super) fn add_dt_criteria(&mut self, c: f64, v: DVec2, acc: DVec2) {
        self.signal = self.signal.max(c + v.length());
        self.acc_max = self.acc_max.max(acc.length());
    }

    /// The summary of all chunks: the counts added, the maxima taken (exact in any order),
    /// the ledger increments added in chunk order.
    pub(super) fn merged(chunks: &[StepSummary]) -> StepSummary {
        chunks
            .iter()
            .fold(StepSummary::default(), |a, b| StepSummary {
                work: std::array::from_fn(|k| a.work[k] + b.work[k]),
                offenders: a.offenders + b.offenders,
                spray: a.spray + b.spray,
                signal: a.signal.max(b.signal),
                acc_max: a.acc_max.max(b.acc_max),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::random::unit as uniform;

    fn tests() -> StateTests {
        StateTests {
            lo: DVec2::new(-1e-3, -2e-3),
            hi: DVec2::new(1e-3, 3e-3),
            band: (0.5, 2.0),
            rho0_liquid: 1000.0,
            rho0_solid: Some(7850.0),
            spray: true,
        }
    }

    /// A value that is often sane, sometimes at a bound to the last bits, sometimes not
    /// finite: the cases where a screen could let an offender through.
    fn value(seed: &mut u64, scale: f64, edges: &[f64]) -> f64 {
        let u = uniform(seed);
        let pick = (uniform(seed) * 8.0) as usize;
        match pick {
            0 => f64::NAN,
            1 => f64::INFINITY * if u < 0.5 { -1.0 } else { 1.0 },
            2 | 3 if !edges.is_empty() => {
                // an edge, moved by up to four ulps either way
                let e = edges[(u * edges.len() as f64) as usize % edges.len()];
                let mut x = e;
                for _ in 0..(uniform(seed) * 4.0) as usize {
                    x = if u < 0.5 { x.next_down() } else { x.next_up() };
                }
                x
            }
            _ => (2.0 * u - 1.0) * scale,
        }
    }

    /// The screen flags every state `offends` fails (it may flag more): 200,000 random
    /// states with NaN, infinities and values at the density band's and the domain's edges
    /// to within a few ulps, for every kind. And it passes every sane state whose density is
    /// not within 1e-9 of the band's edges (else it would not spare the scans). A screen
    /// with the band widened instead of narrowed fails the first assertion (it did, while
    /// this test was written), one that flags everything the second.
    #[test]
    fn screen_flags_every_offender() {
        let t = tests();
        let kinds = [
            Kind::Fluid,
            Kind::Wall,
            Kind::Piston,
            Kind::Wavemaker,
            Kind::Solid,
            Kind::Indenter,
            Kind::Roller,
        ];
        let mut seed = 7u64;
        let mut sane = 0usize;
        for n in 0..200_000 {
            let k = kinds[n % kinds.len()];
            let r = t.rho_ref(k);
            let rho_edges = [t.band.0 * r, t.band.1 * r, 0.0];
            let xs = DVec2::new(
                value(&mut seed, 1.2e-3, &[t.lo.x, t.hi.x]),
                value(&mut seed, 3.2e-3, &[t.lo.y, t.hi.y]),
            );
            let v = DVec2::new(value(&mut seed, 50.0, &[]), value(&mut seed, 50.0, &[]));
            let rho = if uniform(&mut seed) < 0.5 {
                r * (1.0 + 0.3 * (2.0 * uniform(&mut seed) - 1.0))
            } else {
                value(&mut seed, 3.0 * r, &rho_edges)
            };
            let acc = DVec2::new(value(&mut seed, 1e9, &[]), value(&mut seed, 1e9, &[]));
            let drho = value(&mut seed, 1e12, &[]);
            let s = SymTensor {
                rr: value(&mut seed, 1e9, &[]),
                zz: value(&mut seed, 1e9, &[]),
                rz: value(&mut seed, 1e9, &[]),
                tt: value(&mut seed, 1e9, &[]),
            };
            let p = ParticleState {
                kind: k,
                x: xs,
                v,
                rho,
                acc,
                drho,
                stress: s,
            };
            let (offends, flagged) = (t.offends(&p), t.may_offend(&p));
            assert!(
                !offends || flagged,
                "{k:?} x {xs} v {v} rho {rho} acc {acc} drho {drho} s {s:?}"
            );
            // a sane state away from the band's edges (1e-9 relative) passes
            let clear = rho > t.band.0 * r * (1.0 + 1e-9) && rho < t.band.1 * r * (1.0 - 1e-9);
            if !offends && clear {
                sane += 1;
                assert!(!flagged, "{k:?} x {xs} v {v} rho {rho} flagged");
            }
        }
        assert!(sane > 1000, "{sane} sane states");
    }

    /// The four-lane screen flags every group of four liquid states (without stress) in
    /// which `offends` fails for one (it may flag more), and passes every group of sane
    /// states away from the band's edges: 100,000 groups of the random states above, with a
    /// lane of each group drawn sane in three groups out of four.
    #[test]
    fn four_lane_screen_flags_every_offender() {
        let t = tests();
        let r = t.rho_ref(Kind::Fluid);
        let mut seed = 11u64;
        let (mut flagged_groups, mut clear_groups) = (0usize, 0usize);
        for _ in 0..100_000 {
            let sane_group = uniform(&mut seed) < 0.75;
            let states: [ParticleState; 4] = std::array::from_fn(|_| {
                let wild = !sane_group && uniform(&mut seed) < 0.5;
                let pick = |seed: &mut u64, scale: f64, edges: &[f64]| {
                    if wild {
                        value(seed, scale, edges)
                    } else {
                        (2.0 * uniform(seed) - 1.0) * scale
                    }
                };
                let x = DVec2::new(
                    pick(&mut seed, 1e-3, &[t.lo.x, t.hi.x]),
                    pick(&mut seed, 2e-3, &[t.lo.y, t.hi.y]),
                );
                let v = DVec2::new(pick(&mut seed, 50.0, &[]), pick(&mut seed, 50.0, &[]));
                let rho = if wild {
                    value(&mut seed, 3.0 * r, &[t.band.0 * r, t.band.1 * r, 0.0])
                } else {
                    r * (1.0 + 0.3 * (2.0 * uniform(&mut seed) - 1.0))
                };
                ParticleState {
                    kind: Kind::Fluid,
                    x,
                    v,
                    rho,
                    acc: DVec2::new(pick(&mut seed, 1e9, &[]), pick(&mut seed, 1e9, &[])),
                    drho: pick(&mut seed, 1e12, &[]),
                    stress: SymTensor::default(),
                }
            });
            let pts = |f: fn(&ParticleState) -> DVec2| {
                let p: [DVec2; 4] = std::array::from_fn(|l| f(&states[l]));
                [
                    F4::from_points(&[p[0], p[1]]),
                    F4::from_points(&[p[2], p[3]]),
                ]
            };
            let flagged = t.may_offend_liquid4(
                pts(|s| s.x),
                pts(|s| s.v),
                pts(|s| s.acc),
                F4::new(std::array::from_fn(|l| states[l].rho)),
                F4::new(std::array::from_fn(|l| states[l].drho)),
            );
            if states.iter().any(|s| t.offends(s)) {
                assert!(flagged, "{states:?}");
            }
            let clear = states.iter().all(|s| {
                !t.offends(s)
                    && s.rho > t.band.0 * r * (1.0 + 1e-9)
                    && s.rho < t.band.1 * r * (1.0 - 1e-9)
            });
            if clear {
                clear_groups += 1;
                assert!(!flagged, "{states:?} flagged");
            }
            flagged_groups += usize::from(flagged);
        }
        assert!(clear_groups > 50_000, "{clear_groups} clear groups");
        assert!(flagged_groups > 10_000, "{flagged_groups} flagged groups");
    }
}

#[cfg(test)]
mod step_tests {
    use crate::simulation::Simulation;

    /// The kicks' short path for liquid particles in a lean run (no freeze, shift, XSPH,
    /// slip plane or periodic wrap) is the general path, operation for operation: the
    /// same run with a slip plane far outside the domain (it mirrors nothing and reflects
    /// nothing, but makes the run not lean) ends in bitwise the same state, planar (the
    /// coarse dam break, 150 steps) and axisymmetric (the coarse clean bubble, 60 steps, and
    /// the coarse bubble near the wall, 40 steps, with the tension clamp and a solid):
    /// positions, velocities, densities, time and the energy ledger. This holds the
    /// four-lane path of `kick_lanes` too, which the first two runs take for most of their
    /// liquid;
    /// no particle of these runs crosses the axis (no coarse case's does: their
    /// `axis_reflections` are 0), so that branch is held to the scalar one by
    /// `kick_lanes`' own tests.
    #[test]
    fn the_lean_kicks_are_the_general_kicks() {
        let (dam, bubble) = crate::simulation::shipped_dam_break_and_clean_bubble();
        // the coupled case: tension clamp and solid state (the short paths' clamp, beside
        // solid particles; the four-lane path does not serve the clamp)
        let near_wall = crate::case::Case::from_toml(
            include_str!("../../cases/bubble_near_wall.toml"),
            "cases/bubble_near_wall.toml",
        )
        .unwrap();
        for (case, steps) in [(dam, 150), (bubble, 60), (near_wall, 40)] {
            let run = |plane: Option<f64>| {
                let built = case.build(Some("coarse"), 2).unwrap();
                let mut setup = built.setup;
                setup.slip_plane_x = plane;
                let mut sim = Simulation::new(setup, built.particles).unwrap();
                for _ in 0..steps {
                    sim.step().unwrap();
                }
                let n = sim.parts.n_owned;
                let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
                let xs: Vec<f64> = sim.parts.x[..n].iter().flat_map(|p| [p.x, p.y]).collect();
                let vs: Vec<f64> = sim.parts.v[..n].iter().flat_map(|p| [p.x, p.y]).collect();
                // and the energy ledger, whose increments the kicks sum
                let ledger = format!("{:?}", sim.energy);
                (
                    bits(&xs),
                    bits(&vs),
                    bits(&sim.parts.rho[..n]),
                    sim.t.to_bits(),
                    ledger,
                )
            };
            assert!(
                run(None) == run(Some(1e3)),
                "{}: the paths differ",
                case.name
            );
        }
    }

    /// The time step the second kick's summary gives is bitwise the one the scan over every
    /// particle (`stable_dt`) gives, with the same cause, and the state it passed passes the
    /// full `check_finite`: 40 steps of the coarse clean bubble (liquid, walls, the axis).
    #[test]
    fn the_step_summary_gives_the_scans_answers() {
        let case = crate::validate::rayleigh_plesset::clean_case(0.095e-3, 60e6).unwrap();
        let built = case.build(Some("coarse"), 2).unwrap();
        let mut sim = Simulation::new(built.setup, built.particles).unwrap();
        for _ in 0..40 {
            sim.step().unwrap();
            let (dt, cause) = (sim.dt, sim.dt_cause);
            let scanned = sim.in_pool(|s| s.stable_dt());
            assert_eq!(dt.to_bits(), scanned.to_bits(), "dt {dt} against {scanned}");
            assert_eq!(cause, sim.dt_cause);
            sim.check_state().unwrap();
        }
    }
}
