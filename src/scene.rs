//! Scene composition: particle sets generated from geometric primitives on one square
//! lattice of spacing dx (points at ((i + 1/2) dx, (j + 1/2) dx)), minus the voids (vacuum
//! bubbles). Earlier sets claim lattice points first, so a wall set around a liquid set fills
//! only what the liquid left.

use crate::geometry::Geometry;
use crate::particles::{Kind, Particles};
use crate::physics::eos::Tait;
use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// A region of the computational plane (case key `shape`, tagged by `type`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// Disc |x - center| < radius (axisymmetric: a ball centred on the axis), m.
    Disc {
        /// Centre, m.
        center: [f64; 2],
        /// Radius, m.
        radius: f64,
    },
    /// Annulus r_inner <= |x - center| < r_outer (axisymmetric: a spherical shell), m.
    Annulus {
        /// Centre, m.
        center: [f64; 2],
        /// Inner radius, m.
        r_inner: f64,
        /// Outer radius, m.
        r_outer: f64,
    },
    /// Rectangle min <= x < max, m.
    Rectangle {
        /// Lower corner, m.
        min: [f64; 2],
        /// Upper corner, m.
        max: [f64; 2],
    },
}

impl Shape {
    /// Whether a point lies in the shape.
    pub fn contains(&self, x: DVec2) -> bool {
        match *self {
            Shape::Disc { center, radius } => x.distance(DVec2::from(center)) < radius,
            Shape::Annulus {
                center,
                r_inner,
                r_outer,
            } => {
                let d = x.distance(DVec2::from(center));
                d >= r_inner && d < r_outer
            }
            Shape::Rectangle { min, max } => {
                x.x >= min[0] && x.y >= min[1] && x.x < max[0] && x.y < max[1]
            }
        }
    }

    /// Bounding box (lo, hi), m.
    pub fn bounds(&self) -> (DVec2, DVec2) {
        match *self {
            Shape::Disc { center, radius }
            | Shape::Annulus {
                center,
                r_outer: radius,
                ..
            } => {
                let c = DVec2::from(center);
                (c - DVec2::splat(radius), c + DVec2::splat(radius))
            }
            Shape::Rectangle { min, max } => (DVec2::from(min), DVec2::from(max)),
        }
    }

    /// Checks sizes; returns the offending key and value.
    pub fn validate(&self) -> Result<(), (String, f64)> {
        match *self {
            Shape::Disc { radius, .. } if !(radius > 0.0) => Err(("radius".into(), radius)),
            Shape::Annulus { r_inner, .. } if !(r_inner >= 0.0) => Err(("r_inner".into(), r_inner)),
            Shape::Annulus {
                r_inner, r_outer, ..
            } if !(r_outer > r_inner) => Err(("r_outer".into(), r_outer)),
            Shape::Rectangle { min, max } if !(max[0] > min[0]) => Err(("max[0]".into(), max[0])),
            Shape::Rectangle { min, max } if !(max[1] > min[1]) => Err(("max[1]".into(), max[1])),
            _ => Ok(()),
        }
    }
}

/// Initial pressure of a generated liquid or boundary set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum InitialPressure {
    /// Uniform pressure, Pa.
    Uniform {
        /// Pressure, Pa.
        pressure: f64,
    },
    /// Incompressible field around a vacuum bubble at rest, p = p_inf (1 - R0/|x - c|), Pa
    /// (Rayleigh 1917; physics-notes §7.1 at R' = 0).
    BubbleField {
        /// Far-field pressure, Pa.
        p_inf: f64,
        /// Bubble centre, m.
        center: [f64; 2],
        /// Bubble radius R0, m.
        radius: f64,
    },
    /// Hydrostatic column p = rho0 g (surface - y) below the free surface y = `surface`
    /// (0 above), Pa.
    Hydrostatic {
        /// Height of the free surface, m.
        surface: f64,
        /// Gravity magnitude g, m/s^2.
        gravity: f64,
        /// Density rho0, kg/m^3.
        rho0: f64,
    },
}

impl InitialPressure {
    /// Pressure at x, Pa.
    pub fn at(&self, x: DVec2) -> f64 {
        match *self {
            InitialPressure::Hydrostatic {
                surface,
                gravity,
                rho0,
            } => (rho0 * gravity * (surface - x.y)).max(0.0),
            InitialPressure::Uniform { pressure } => pressure,
            InitialPressure::BubbleField {
                p_inf,
                center,
                radius,
            } => p_inf * (1.0 - radius / x.distance(DVec2::from(center))),
        }
    }
}

/// Builds particle sets on one lattice.
pub struct SceneBuilder {
    /// Geometry.
    pub geometry: Geometry,
    /// Lattice spacing, m.
    pub dx: f64,
    /// The liquid's equation of state (densities of generated sets).
    pub tait: Tait,
    /// Voids: no particle is generated inside them.
    pub voids: Vec<Shape>,
    claimed: HashSet<(i64, i64)>,
    /// The particles built so far.
    pub parts: Particles,
}

impl SceneBuilder {
    /// Starts an empty scene.
    pub fn new(geometry: Geometry, dx: f64, tait: Tait) -> Self {
        SceneBuilder {
            geometry,
            dx,
            tait,
            voids: Vec::new(),
            claimed: HashSet::new(),
            parts: Particles::default(),
        }
    }

    /// Adds particles loaded from an earlier run's state (their mass, density, velocity and
    /// area are kept) and claims the lattice points they occupy, so that sets generated
    /// afterwards do not overlap them. Returns the number added.
    pub fn add_loaded(
        &mut self,
        from: &Particles,
        keep: impl Fn(Kind) -> bool,
        keep_velocity: bool,
    ) -> usize {
        let dx = self.dx;
        let mut added = 0;
        for i in 0..from.n_owned {
            if !keep(from.kind[i]) {
                continue;
            }
            let x = from.x[i];
            let key = (
                (x.x / dx - 0.5).round() as i64,
                (x.y / dx - 0.5).round() as i64,
            );
            self.claimed.insert(key);
            let v = if keep_velocity {
                from.v[i]
            } else {
                DVec2::ZERO
            };
            self.parts
                .push(x, v, from.rho[i], from.mass[i], from.kind[i], from.area0[i]);
            // a solid keeps its residual stress and plastic strain
            *self.parts.stress.last_mut().expect("pushed") = from.stress_at(i);
            *self.parts.eps_p.last_mut().expect("pushed") = from.eps_p_at(i);
            *self.parts.damage.last_mut().expect("pushed") = from.damage_at(i);
            added += 1;
        }
        added
    }

    /// Fills `shape` with particles of `kind`, velocity v, pressure from `initial`
    /// (density by the inverse Tait law). Returns the number added.
    pub fn fill(
        &mut self,
        shape: &Shape,
        kind: Kind,
        v: DVec2,
        initial: &InitialPressure,
    ) -> usize {
        let tait = self.tait;
        self.fill_with_density(shape, kind, v, |x| tait.density(initial.at(x)))
    }

    /// Fills `shape` with particles of `kind`, velocity v and the density rho(x) (a solid:
    /// its reference density). Returns the number added.
    pub fn fill_with_density(
        &mut self,
        shape: &Shape,
        kind: Kind,
        v: DVec2,
        density: impl Fn(DVec2) -> f64,
    ) -> usize {
        let dx = self.dx;
        let (lo, hi) = shape.bounds();
        let i0 = (lo.x / dx - 0.5).floor() as i64 - 1;
        let i1 = (hi.x / dx - 0.5).ceil() as i64 + 1;
        let j0 = (lo.y / dx - 0.5).floor() as i64 - 1;
        let j1 = (hi.y / dx - 0.5).ceil() as i64 + 1;
        let i0 = if self.geometry.is_axisymmetric() {
            i0.max(0)
        } else {
            i0
        };
        let mut added = 0;
        for j in j0..=j1 {
            for i in i0..=i1 {
                let x = DVec2::new((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
                if !shape.contains(x) || self.voids.iter().any(|s| s.contains(x)) {
                    continue;
                }
                if !self.claimed.insert((i, j)) {
                    continue;
                }
                let rho = density(x);
                let area = dx * dx;
                let m = self.geometry.particle_mass(x, rho, area);
                self.parts.push(x, v, rho, m, kind, area);
                added += 1;
            }
        }
        added
    }
}
