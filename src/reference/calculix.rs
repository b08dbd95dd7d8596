//! CalculiX reference for the indentation test (physics-notes §7.4, issue 3): writes an
//! axisymmetric CalculiX deck, runs `ccx`, reads the `.frd` results back and samples them on a
//! line.
//!
//! Deck (quasi-static, small strain, no NLGEOM; units in the deck N, mm, MPa, converted back to
//! SI on reading):
//!
//! * block r in [0, R], z in [-H, 0] (z up), structured mesh of 8-node axisymmetric
//!   reduced-integration quadrilaterals CAX8R (quadratic serendipity; the reduced 2x2 rule
//!   avoids volumetric locking of the nearly incompressible plastic flow);
//! * mesh grading: cell size h for r <= 1.5 a and depth <= 0.75 a (a the indent radius),
//!   then growing linearly with the distance x from that zone, size h (1 + 4 x / a)
//!   (geometric ratio 1 + 4 h / a from cell to cell), so that halving h halves every cell;
//! * boundary conditions: bottom u_z = 0 (roller), axis u_r = 0, outer radius traction-free,
//!   top surface u_z(r) = -d exp(-r^2/(2 s^2)), s = a / sqrt(2 ln 100), u_r free, prescribed at
//!   every top node (corner and mid-side), ramped over the step (CalculiX default for
//!   *STATIC);
//! * material: *ELASTIC (E, nu) and, for the plastic variant, *PLASTIC isotropic hardening
//!   with the tabulated curve (sigma_y, eps_p) (CalculiX J2 plasticity with radial return);
//!   plastic runs use at least 10 load increments;
//! * release (plastic variant): a second *STATIC step with *BOUNDARY, OP=NEW keeping only the
//!   roller and the axis. CalculiX removes the prescribed displacement at the start of that
//!   step (the reaction forces are not ramped down), so the unloading is solved as one
//!   implicit (backward-Euler) increment, exact when unloading is elastic or proportional.
//!
//! Results: *NODE FILE U and *EL FILE S, PEEQ, last increment of each step. The stresses and
//! PEEQ in the `.frd` are CalculiX's nodal values (integration-point values extrapolated to
//! the nodes and averaged over the elements sharing a node). CAX columns: S11 = rr,
//! S22 = zz, S33 = tt (hoop), S12 = rz.

use super::halfspace::gaussian_width;
use super::profile::LineProfile;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

/// Production element size under the indent, m. Measured on the line z = -0.12 mm (max
/// component difference / max von Mises, seed case): 10 um vs 5 um, plastic 0.16 % loaded and
/// 0.22 % released; 20 um vs 10 um, elastic 0.27 %, plastic 0.49 % loaded and 0.68 % released
/// (at the elastic-plastic front). tests/fem_reference.rs checks both pairs (the 5 um run,
/// about 2 minutes of ccx, is an ignored test).
pub const PRODUCTION_ELEMENT_SIZE: f64 = 10e-6;

/// Coarse partner h = 2 x [`PRODUCTION_ELEMENT_SIZE`] of the mesh-convergence check, m.
pub const CONVERGENCE_ELEMENT_SIZE: f64 = 20e-6;

/// Indentation deck (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct IndentDeck {
    /// Block radius R, m.
    pub block_radius: f64,
    /// Block height H (the block is z in [-H, 0]), m.
    pub block_height: f64,
    /// Indent radius a (displacement 1 % of its peak there), m.
    pub indent_radius: f64,
    /// Indentation depth d (peak downward displacement), m.
    pub depth: f64,
    /// Young's modulus, Pa.
    pub young: f64,
    /// Poisson's ratio.
    pub poisson: f64,
    /// Hardening curve (eps_p, sigma_y in Pa), first point at eps_p = 0; None = elastic.
    pub hardening: Option<Vec<(f64, f64)>>,
    /// Plastic variant only: add the release step.
    pub release: bool,
    /// Element size h under the indent (graded outward, see the module doc), m.
    pub element_size: f64,
}

impl IndentDeck {
    /// The seed case of issue 3: A-2205 block 1.5 mm x 1 mm, a = 0.4 mm, d = 6 um,
    /// E = 186 GPa, nu = 0.3 (materials.md), elastic, no release, element size `h`.
    pub fn seed_elastic(h: f64) -> Self {
        IndentDeck {
            block_radius: 1.5e-3,
            block_height: 1.0e-3,
            indent_radius: 0.4e-3,
            depth: 6e-6,
            young: 186e9,
            poisson: 0.3,
            hardening: None,
            release: false,
            element_size: h,
        }
    }

    /// [`IndentDeck::seed_elastic`] with the Johnson–Cook A-2205 hardening of materials.md
    /// (A = 450 MPa, B = 1000 MPa, n = 0.4, rate and thermal terms off) tabulated at 64
    /// log-spaced points from 1e-6 to 0.5 (plus eps_p = 0), and the release step.
    pub fn seed_plastic(h: f64) -> Self {
        IndentDeck {
            hardening: Some(jc_hardening_table(450e6, 1000e6, 0.4, 64, 1e-6, 0.5)),
            release: true,
            ..Self::seed_elastic(h)
        }
    }

    /// Gaussian width s = a / sqrt(2 ln 100) of the prescribed surface displacement.
    pub fn gaussian_width(&self) -> f64 {
        gaussian_width(self.indent_radius)
    }

    /// Prescribed surface displacement u_z(r) = -d exp(-r^2/(2 s^2)), m.
    pub fn surface_uz(&self, r: f64) -> f64 {
        let s = self.gaussian_width();
        -self.depth * (-r * r / (2.0 * s * s)).exp()
    }

    /// Checks the deck; the message names the offending field and value.
    pub fn validate(&self) -> Result<(), FemError> {
        let bad = |m: String| Err(FemError::InvalidDeck(m));
        for (name, v) in [
            ("block_radius", self.block_radius),
            ("block_height", self.block_height),
            ("indent_radius", self.indent_radius),
            ("depth", self.depth),
            ("young", self.young),
            ("element_size", self.element_size),
        ] {
            if !(v > 0.0) || !v.is_finite() {
                return bad(format!("{name} = {v} must be positive and finite"));
            }
        }
        if !(self.poisson > -1.0 && self.poisson < 0.5) {
            return bad(format!("poisson = {} must lie in (-1, 0.5)", self.poisson));
        }
        if self.element_size > 0.5 * self.block_radius.min(self.block_height) {
            return bad(format!(
                "element_size = {} m is larger than half the block",
                self.element_size
            ));
        }
        let mesh_cells =
            (self.block_radius / self.element_size) * (self.block_height / self.element_size);
        if mesh_cells > 4e6 {
            return bad(format!(
                "element_size = {} m gives too large a mesh",
                self.element_size
            ));
        }
        if let Some(table) = &self.hardening {
            if table.is_empty() {
                return bad("hardening table is empty".into());
            }
            if table[0].0 != 0.0 {
                return bad(format!(
                    "hardening table must start at eps_p = 0, starts at {}",
                    table[0].0
                ));
            }
            for (i, &(e, s)) in table.iter().enumerate() {
                if !(s > 0.0) || !s.is_finite() || !e.is_finite() {
                    return bad(format!("hardening point {i} = ({e}, {s}) is invalid"));
                }
                if i > 0 && !(e > table[i - 1].0) {
                    return bad(format!(
                        "hardening eps_p must increase: point {i} has {e} after {}",
                        table[i - 1].0
                    ));
                }
            }
        } else if self.release {
            return bad("release = true needs a hardening table (plastic variant)".into());
        }
        Ok(())
    }
}

/// Johnson–Cook hardening sigma_y = A + B eps_p^n (Johnson & Cook 1983; rate and thermal
/// factors off) tabulated as (eps_p, sigma_y): first (0, A), then `points` values at
/// log-spaced eps_p from `eps_min` to `eps_max` inclusive.
pub fn jc_hardening_table(
    a: f64,
    b: f64,
    n: f64,
    points: usize,
    eps_min: f64,
    eps_max: f64,
) -> Vec<(f64, f64)> {
    let mut t = vec![(0.0, a)];
    let (l0, l1) = (eps_min.ln(), eps_max.ln());
    for i in 0..points {
        let f = if points > 1 {
            i as f64 / (points - 1) as f64
        } else {
            0.0
        };
        let e = (l0 + f * (l1 - l0)).exp();
        t.push((e, a + b * e.powf(n)));
    }
    t
}

/// Path of the CalculiX executable: `$CAVISPH_CCX` if set (and non-empty), else the first
/// `ccx` on `PATH`; None when neither exists.
pub fn find_ccx() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("CAVISPH_CCX").filter(|p| !p.is_empty()) {
        let p = PathBuf::from(p);
        return p.is_file().then_some(p);
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("ccx"))
        .find(|p| p.is_file())
}

/// Errors of the CalculiX reference.
#[derive(Debug, thiserror::Error)]
pub enum FemError {
    /// No CalculiX executable.
    #[error("CalculiX `ccx` not found on PATH (install the Debian package calculix-ccx)")]
    CcxMissing,
    /// Deck parameters out of range.
    #[error("invalid indentation deck: {0}")]
    InvalidDeck(String),
    /// ccx exited with an error or did not finish the job.
    #[error("ccx failed ({status}) in {dir}; last lines of its output:\n{tail}")]
    CcxFailed {
        /// Exit status as text.
        status: String,
        /// Working directory.
        dir: String,
        /// Last lines of stdout and stderr.
        tail: String,
    },
    /// The results file is missing something or malformed.
    #[error("cannot parse CalculiX results {path}: {message}")]
    Parse {
        /// File.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// File-system error.
    #[error("{context}: {cause}")]
    Io {
        /// What was being done.
        context: String,
        /// Cause (in the message, not chained as a source: it would print twice).
        cause: std::io::Error,
    },
}

/// Structured mesh of CAX8R elements (SI coordinates).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FemMesh {
    /// Node coordinates (r, z), m; node id k + 1 in the deck.
    pub nodes: Vec<[f64; 2]>,
    /// Element connectivity (0-based node indices), CalculiX CAX8 order: corners
    /// counter-clockwise in (r, z), then the mid-side nodes 1-2, 2-3, 3-4, 4-1.
    pub elements: Vec<[usize; 8]>,
    /// Nodes on the top surface z = 0 with their radii.
    pub top: Vec<usize>,
    /// Nodes on the bottom z = -H.
    pub bottom: Vec<usize>,
    /// Nodes on the axis r = 0.
    pub axis: Vec<usize>,
}

/// Positions of the corner-node lines on [0, length]: `ceil(fine/h)` equal cells up to
/// `fine`, then cells of size h (1 + kappa x) at distance x beyond it (cell count
/// ln(1 + kappa L)/(kappa h) rounded up, the sizes scaled down slightly to end on `length`).
fn graded_lines(length: f64, fine: f64, h: f64, kappa: f64) -> Vec<f64> {
    let fine = fine.min(length);
    let nf = ((fine / h - 1e-9).ceil() as usize).max(1);
    let mut x: Vec<f64> = (0..=nf).map(|i| fine * i as f64 / nf as f64).collect();
    let lg = length - fine;
    if lg > 1e-12 * length {
        let total = (1.0 + kappa * lg).ln() / kappa;
        let ng = ((total / h - 1e-9).ceil() as usize).max(1);
        let hh = total / ng as f64;
        for i in 1..=ng {
            x.push(fine + ((kappa * hh * i as f64).exp() - 1.0) / kappa);
        }
        *x.last_mut().unwrap_or(&mut 0.0) = length;
    }
    x
}

impl FemMesh {
    /// The graded mesh of `deck` (module doc).
    pub fn for_deck(deck: &IndentDeck) -> Self {
        let h = deck.element_size;
        let a = deck.indent_radius;
        let kappa = 4.0 / a;
        let rl = graded_lines(deck.block_radius, 1.5 * a, h, kappa);
        // Depth lines from the surface down, then as ascending z.
        let zl: Vec<f64> = graded_lines(deck.block_height, 0.75 * a, h, kappa)
            .into_iter()
            .rev()
            .map(|d| -d)
            .collect();
        // Node lines including mid-sides.
        let mid = |v: &[f64]| -> Vec<f64> {
            let mut out = Vec::with_capacity(2 * v.len());
            for w in v.windows(2) {
                out.push(w[0]);
                out.push(0.5 * (w[0] + w[1]));
            }
            out.extend(v.last());
            out
        };
        let (rn, zn) = (mid(&rl), mid(&zl));
        let (ni, nj) = (rn.len(), zn.len());
        let mut id = vec![usize::MAX; ni * nj];
        let mut mesh = FemMesh::default();
        for j in 0..nj {
            for i in 0..ni {
                if i % 2 == 1 && j % 2 == 1 {
                    continue;
                }
                let k = mesh.nodes.len();
                id[j * ni + i] = k;
                mesh.nodes.push([rn[i], zn[j]]);
                if j == nj - 1 {
                    mesh.top.push(k);
                }
                if j == 0 {
                    mesh.bottom.push(k);
                }
                if i == 0 {
                    mesh.axis.push(k);
                }
            }
        }
        let n = |i: usize, j: usize| id[j * ni + i];
        for j in (0..nj - 1).step_by(2) {
            for i in (0..ni - 1).step_by(2) {
                mesh.elements.push([
                    n(i, j),
                    n(i + 2, j),
                    n(i + 2, j + 2),
                    n(i, j + 2),
                    n(i + 1, j),
                    n(i + 2, j + 1),
                    n(i + 1, j + 2),
                    n(i, j + 1),
                ]);
            }
        }
        mesh
    }
}

/// Writes the CalculiX input deck of `deck` on `mesh` (module doc; units N, mm, MPa).
pub fn write_deck(deck: &IndentDeck, mesh: &FemMesh) -> String {
    const MM: f64 = 1e3; // m -> mm
    const MPA: f64 = 1e-6; // Pa -> MPa
    let mut s = String::new();
    let _ = writeln!(
        s,
        "** cavisph indentation reference (units N, mm, MPa)\n** R = {} m, H = {} m, a = {} m, \
         d = {} m, h = {} m",
        deck.block_radius, deck.block_height, deck.indent_radius, deck.depth, deck.element_size
    );
    s.push_str("*NODE, NSET=NALL\n");
    for (k, p) in mesh.nodes.iter().enumerate() {
        let _ = writeln!(s, "{}, {:.12e}, {:.12e}", k + 1, p[0] * MM, p[1] * MM);
    }
    s.push_str("*ELEMENT, TYPE=CAX8R, ELSET=EALL\n");
    for (e, c) in mesh.elements.iter().enumerate() {
        let ids: Vec<String> = c.iter().map(|&k| (k + 1).to_string()).collect();
        let _ = writeln!(s, "{}, {}", e + 1, ids.join(", "));
    }
    let set = |s: &mut String, name: &str, nodes: &[usize]| {
        let _ = writeln!(s, "*NSET, NSET={name}");
        for chunk in nodes.chunks(12) {
            let ids: Vec<String> = chunk.iter().map(|&k| (k + 1).to_string()).collect();
            let _ = writeln!(s, "{}", ids.join(", "));
        }
    };
    set(&mut s, "NBOT", &mesh.bottom);
    set(&mut s, "NAXIS", &mesh.axis);
    s.push_str("*MATERIAL, NAME=STEEL\n*ELASTIC\n");
    let _ = writeln!(s, "{:.12e}, {}", deck.young * MPA, deck.poisson);
    if let Some(table) = &deck.hardening {
        s.push_str("*PLASTIC\n");
        for &(e, y) in table {
            let _ = writeln!(s, "{:.12e}, {:.12e}", y * MPA, e);
        }
    }
    s.push_str("*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n");
    let plastic = deck.hardening.is_some();
    let outputs = if plastic {
        "*NODE FILE, FREQUENCY=100000\nU\n*EL FILE, FREQUENCY=100000\nS, PEEQ\n"
    } else {
        "*NODE FILE\nU\n*EL FILE\nS\n"
    };
    s.push_str("*STEP, INC=10000\n*STATIC\n");
    s.push_str(if plastic {
        "0.1, 1.0, 1e-6, 0.1\n"
    } else {
        "1.0, 1.0\n"
    });
    s.push_str("*BOUNDARY\nNBOT, 2, 2, 0.\nNAXIS, 1, 1, 0.\n");
    for &k in &mesh.top {
        let _ = writeln!(
            s,
            "{}, 2, 2, {:.12e}",
            k + 1,
            deck.surface_uz(mesh.nodes[k][0]) * MM
        );
    }
    s.push_str(outputs);
    s.push_str("*END STEP\n");
    if plastic && deck.release {
        s.push_str("*STEP, INC=10000\n*STATIC\n1.0, 1.0, 1e-6, 1.0\n");
        s.push_str("*BOUNDARY, OP=NEW\nNBOT, 2, 2, 0.\nNAXIS, 1, 1, 0.\n");
        s.push_str(outputs);
        s.push_str("*END STEP\n");
    }
    s
}

/// A solution field on the mesh: nodal values as read from the `.frd` (SI).
#[derive(Clone, Debug)]
pub struct FemField {
    /// The mesh (shared by the fields of one solution).
    pub mesh: Arc<FemMesh>,
    /// Nodal displacement (u_r, u_z), m.
    pub displacement: Vec<[f64; 2]>,
    /// Nodal stress (sigma_rr, sigma_zz, sigma_tt, sigma_rz), Pa.
    pub stress: Vec<[f64; 4]>,
    /// Nodal equivalent plastic strain PEEQ (0 for elastic runs).
    pub eps_p: Vec<f64>,
}

/// Shape functions of the 8-node serendipity quadrilateral at (xi, eta), CalculiX CAX8 node
/// order (corners (-1,-1), (1,-1), (1,1), (-1,1), then mid-sides (0,-1), (1,0), (0,1), (-1,0));
/// Zienkiewicz & Taylor, "The Finite Element Method", vol. 1, §8.7.
fn shape8(xi: f64, eta: f64) -> [f64; 8] {
    let c = |a: f64, b: f64| 0.25 * (1.0 + xi * a) * (1.0 + eta * b) * (xi * a + eta * b - 1.0);
    [
        c(-1.0, -1.0),
        c(1.0, -1.0),
        c(1.0, 1.0),
        c(-1.0, 1.0),
        0.5 * (1.0 - xi * xi) * (1.0 - eta),
        0.5 * (1.0 + xi) * (1.0 - eta * eta),
        0.5 * (1.0 - xi * xi) * (1.0 + eta),
        0.5 * (1.0 - xi) * (1.0 - eta * eta),
    ]
}

/// Derivatives (dN/dxi, dN/deta) of [`shape8`].
fn shape8_grad(xi: f64, eta: f64) -> [[f64; 2]; 8] {
    let c = |a: f64, b: f64| {
        [
            0.25 * a * (1.0 + eta * b) * (2.0 * xi * a + eta * b),
            0.25 * b * (1.0 + xi * a) * (xi * a + 2.0 * eta * b),
        ]
    };
    [
        c(-1.0, -1.0),
        c(1.0, -1.0),
        c(1.0, 1.0),
        c(-1.0, 1.0),
        [-xi * (1.0 - eta), -0.5 * (1.0 - xi * xi)],
        [0.5 * (1.0 - eta * eta), -(1.0 + xi) * eta],
        [-xi * (1.0 + eta), 0.5 * (1.0 - xi * xi)],
        [-0.5 * (1.0 - eta * eta), -(1.0 - xi) * eta],
    ]
}

impl FemMesh {
    /// Element containing (r, z) and the local coordinates there: bounding-box filter, then
    /// Newton inversion of the isoparametric map (accepts |xi|, |eta| <= 1 + 1e-9).
    pub fn locate(&self, r: f64, z: f64) -> Option<(usize, f64, f64)> {
        for (e, c) in self.elements.iter().enumerate() {
            let (mut r0, mut r1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for &k in c {
                let p = self.nodes[k];
                r0 = r0.min(p[0]);
                r1 = r1.max(p[0]);
                z0 = z0.min(p[1]);
                z1 = z1.max(p[1]);
            }
            let tol = 1e-9 * (r1 - r0).max(z1 - z0);
            if r < r0 - tol || r > r1 + tol || z < z0 - tol || z > z1 + tol {
                continue;
            }
            let (mut xi, mut eta) = (0.0, 0.0);
            for _ in 0..30 {
                let n = shape8(xi, eta);
                let g = shape8_grad(xi, eta);
                let (mut fr, mut fz) = (-r, -z);
                let mut jac = [[0.0; 2]; 2];
                for (i, &k) in c.iter().enumerate() {
                    let p = self.nodes[k];
                    fr += n[i] * p[0];
                    fz += n[i] * p[1];
                    jac[0][0] += g[i][0] * p[0];
                    jac[0][1] += g[i][1] * p[0];
                    jac[1][0] += g[i][0] * p[1];
                    jac[1][1] += g[i][1] * p[1];
                }
                let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
                if det == 0.0 || !det.is_finite() {
                    break;
                }
                let dxi = (jac[1][1] * fr - jac[0][1] * fz) / det;
                let deta = (-jac[1][0] * fr + jac[0][0] * fz) / det;
                xi -= dxi;
                eta -= deta;
                if dxi.abs() + deta.abs() < 1e-13 {
                    break;
                }
            }
            if xi.abs() <= 1.0 + 1e-9 && eta.abs() <= 1.0 + 1e-9 {
                return Some((e, xi.clamp(-1.0, 1.0), eta.clamp(-1.0, 1.0)));
            }
        }
        None
    }
}

impl FemField {
    /// Field sampled at (r_i, z): the CalculiX nodal values (extrapolated from the integration
    /// points and averaged over the elements at each node) interpolated with the 8-node
    /// serendipity shape functions of the element containing the point ([`FemMesh::locate`]).
    /// Points outside the mesh get NaN. Von Mises from the interpolated components.
    pub fn sample_line(&self, z: f64, r: &[f64]) -> LineProfile {
        let mut p = LineProfile::default();
        for &ri in r {
            match self.mesh.locate(ri, z) {
                Some((e, xi, eta)) => {
                    let n = shape8(xi, eta);
                    let c = self.mesh.elements[e];
                    let mut s = [0.0; 4];
                    let mut ep = 0.0;
                    for (i, &k) in c.iter().enumerate() {
                        for (a, v) in s.iter_mut().enumerate() {
                            *v += n[i] * self.stress[k][a];
                        }
                        ep += n[i] * self.eps_p[k];
                    }
                    p.push(ri, s[0], s[1], s[2], s[3], ep);
                }
                None => p.push(ri, f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN),
            }
        }
        p
    }

    /// Largest nodal PEEQ.
    pub fn max_eps_p(&self) -> f64 {
        self.eps_p.iter().copied().fold(0.0, f64::max)
    }
}

/// Result of [`run_indentation`].
#[derive(Clone, Debug)]
pub struct FemSolution {
    /// End of the loading step.
    pub loaded: FemField,
    /// After the release step (plastic variant with `release`).
    pub released: Option<FemField>,
    /// Node count.
    pub nodes: usize,
    /// Element count.
    pub elements: usize,
    /// Wall time of the ccx process, s.
    pub wall_seconds: f64,
}

/// Last increment of one step in the `.frd`: block name -> values per node.
type StepBlocks = HashMap<String, Vec<Vec<f64>>>;

/// Parses a CalculiX `.frd` ASCII results file (format: CalculiX GraphiX manual, "Result
/// Format"): `1PSTEP` lines carry (set, increment, step); each result block starts with a
/// ` -4  NAME` line and holds ` -1` records (I10 node id after the 3-character key, then
/// 12-character E12.5 fields) up to ` -3`. Keeps, per step, the last block of each name.
fn parse_frd(path: &Path, nodes: usize) -> Result<HashMap<usize, StepBlocks>, FemError> {
    let text = std::fs::read_to_string(path).map_err(|e| FemError::Io {
        context: format!("reading {}", path.display()),
        cause: e,
    })?;
    let err = |line: usize, m: &str| FemError::Parse {
        path: path.display().to_string(),
        message: format!("line {line}: {m}"),
    };
    let mut steps: HashMap<usize, StepBlocks> = HashMap::new();
    let mut step = 0usize;
    let mut current: Option<(String, Vec<Vec<f64>>)> = None;
    for (ln, line) in text.lines().enumerate() {
        if line.starts_with("    1PSTEP") {
            step = line
                .split_whitespace()
                .nth(3)
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| err(ln + 1, "malformed 1PSTEP line"))?;
        } else if let Some(rest) = line.strip_prefix(" -4") {
            let name = rest.split_whitespace().next().unwrap_or("").to_string();
            current = Some((name, vec![Vec::new(); nodes]));
        } else if line.starts_with(" -1") {
            if let Some((_, values)) = current.as_mut() {
                let id: usize = line
                    .get(3..13)
                    .and_then(|s| s.trim().parse().ok())
                    .ok_or_else(|| err(ln + 1, "bad node id"))?;
                if id == 0 || id > nodes {
                    return Err(err(ln + 1, &format!("node {id} not in the mesh")));
                }
                let mut v = Vec::with_capacity(6);
                let mut c = 13;
                while c + 12 <= line.len() {
                    let f = line[c..c + 12].trim();
                    v.push(
                        f.parse::<f64>()
                            .map_err(|_| err(ln + 1, &format!("bad number `{f}`")))?,
                    );
                    c += 12;
                }
                values[id - 1] = v;
            }
        } else if line.starts_with(" -3") {
            if let Some((name, values)) = current.take() {
                steps.entry(step).or_default().insert(name, values);
            }
        }
    }
    Ok(steps)
}

/// Builds the field of one step from its blocks (DISP, STRESS, optionally PE), converting
/// mm -> m and MPa -> Pa.
fn field_from(
    blocks: &StepBlocks,
    mesh: &Arc<FemMesh>,
    path: &Path,
    step: usize,
) -> Result<FemField, FemError> {
    let missing = |what: &str| FemError::Parse {
        path: path.display().to_string(),
        message: format!("step {step}: no complete {what} block"),
    };
    let n = mesh.nodes.len();
    let disp = blocks.get("DISP").ok_or_else(|| missing("DISP"))?;
    let stress = blocks.get("STRESS").ok_or_else(|| missing("STRESS"))?;
    let mut f = FemField {
        mesh: Arc::clone(mesh),
        displacement: Vec::with_capacity(n),
        stress: Vec::with_capacity(n),
        eps_p: vec![0.0; n],
    };
    for k in 0..n {
        let (d, s) = (&disp[k], &stress[k]);
        if d.len() < 2 {
            return Err(missing("DISP"));
        }
        if s.len() < 4 {
            return Err(missing("STRESS"));
        }
        f.displacement.push([d[0] * 1e-3, d[1] * 1e-3]);
        f.stress
            .push([s[0] * 1e6, s[1] * 1e6, s[2] * 1e6, s[3] * 1e6]);
    }
    if let Some(pe) = blocks.get("PE") {
        for (dst, v) in f.eps_p.iter_mut().zip(pe) {
            *dst = *v.first().ok_or_else(|| missing("PE"))?;
        }
    }
    Ok(f)
}

/// Last `n` lines of `text`.
fn tail_lines(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// Writes `deck.inp` for `deck` in `workdir` (created if needed), runs `ccx -i deck` there
/// (stdout and stderr to `ccx.log`; OMP_NUM_THREADS = 1 unless set) and reads `deck.frd`.
/// A run counts as failed when ccx exits non-zero or its output lacks "Job finished"
/// (ccx reports some input errors with exit status 0).
pub fn run_indentation(deck: &IndentDeck, workdir: &Path) -> Result<FemSolution, FemError> {
    deck.validate()?;
    let ccx = find_ccx().ok_or(FemError::CcxMissing)?;
    let io = |context: String| move |e| FemError::Io { context, cause: e };
    std::fs::create_dir_all(workdir).map_err(io(format!("creating {}", workdir.display())))?;
    let mesh = Arc::new(FemMesh::for_deck(deck));
    let inp = workdir.join("deck.inp");
    std::fs::write(&inp, write_deck(deck, &mesh))
        .map_err(io(format!("writing {}", inp.display())))?;
    let frd = workdir.join("deck.frd");
    let _ = std::fs::remove_file(&frd);
    let mut cmd = Command::new(&ccx);
    cmd.arg("-i").arg("deck").current_dir(workdir);
    if std::env::var_os("OMP_NUM_THREADS").is_none() {
        cmd.env("OMP_NUM_THREADS", "1");
    }
    let t0 = Instant::now();
    let out = cmd
        .output()
        .map_err(io(format!("running {}", ccx.display())))?;
    let wall_seconds = t0.elapsed().as_secs_f64();
    let mut log = String::from_utf8_lossy(&out.stdout).into_owned();
    log.push_str(&String::from_utf8_lossy(&out.stderr));
    let _ = std::fs::write(workdir.join("ccx.log"), &log);
    if !out.status.success() || !log.contains("Job finished") {
        return Err(FemError::CcxFailed {
            status: out.status.to_string(),
            dir: workdir.display().to_string(),
            tail: tail_lines(&log, 15),
        });
    }
    let steps = parse_frd(&frd, mesh.nodes.len())?;
    let get = |s: usize| {
        steps.get(&s).ok_or_else(|| FemError::Parse {
            path: frd.display().to_string(),
            message: format!("no results for step {s}"),
        })
    };
    let loaded = field_from(get(1)?, &mesh, &frd, 1)?;
    let released = if deck.hardening.is_some() && deck.release {
        Some(field_from(get(2)?, &mesh, &frd, 2)?)
    } else {
        None
    };
    Ok(FemSolution {
        loaded,
        released,
        nodes: mesh.nodes.len(),
        elements: mesh.elements.len(),
        wall_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jc_table_shape() {
        let t = jc_hardening_table(450e6, 1000e6, 0.4, 64, 1e-6, 0.5);
        assert_eq!(t.len(), 65);
        assert_eq!(t[0], (0.0, 450e6));
        assert!((t[1].0 - 1e-6).abs() < 1e-18);
        assert!((t[64].0 - 0.5).abs() < 1e-12);
        assert!((t[64].1 - (450e6 + 1000e6 * 0.5f64.powf(0.4))).abs() < 1e-3);
        assert!(t.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1));
    }

    #[test]
    fn mesh_is_graded_and_closed() {
        let deck = IndentDeck::seed_elastic(20e-6);
        let m = FemMesh::for_deck(&deck);
        let rmax = m.nodes.iter().map(|p| p[0]).fold(0.0, f64::max);
        let zmin = m.nodes.iter().map(|p| p[1]).fold(0.0, f64::min);
        assert!((rmax - 1.5e-3).abs() < 1e-15 && (zmin + 1e-3).abs() < 1e-15);
        // Fine zone: cells of size h under the indent.
        let top_r: Vec<f64> = m.top.iter().map(|&k| m.nodes[k][0]).collect();
        assert!((top_r[2] - top_r[0] - 20e-6).abs() < 1e-12);
        assert!(top_r.windows(2).all(|w| w[1] > w[0]));
        // Every element locates its own centre.
        for (e, c) in m.elements.iter().enumerate().step_by(37) {
            let (r, z) = (
                0.25 * c[..4].iter().map(|&k| m.nodes[k][0]).sum::<f64>(),
                0.25 * c[..4].iter().map(|&k| m.nodes[k][1]).sum::<f64>(),
            );
            let (f, xi, eta) = m.locate(r, z).unwrap();
            assert_eq!(f, e);
            assert!(xi.abs() < 1e-9 && eta.abs() < 1e-9);
        }
    }

    #[test]
    fn shape_functions_partition_of_unity_and_nodal() {
        let n = shape8(0.3, -0.7);
        assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        let pts = [
            (-1.0, -1.0),
            (1.0, -1.0),
            (1.0, 1.0),
            (-1.0, 1.0),
            (0.0, -1.0),
            (1.0, 0.0),
            (0.0, 1.0),
            (-1.0, 0.0),
        ];
        for (i, &(x, y)) in pts.iter().enumerate() {
            let n = shape8(x, y);
            for (j, v) in n.iter().enumerate() {
                assert!((v - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        let g = shape8_grad(0.2, 0.4);
        let h = 1e-6;
        for (i, gi) in g.iter().enumerate() {
            let dx = (shape8(0.2 + h, 0.4)[i] - shape8(0.2 - h, 0.4)[i]) / (2.0 * h);
            let dy = (shape8(0.2, 0.4 + h)[i] - shape8(0.2, 0.4 - h)[i]) / (2.0 * h);
            assert!((gi[0] - dx).abs() < 1e-8 && (gi[1] - dy).abs() < 1e-8);
        }
    }

    #[test]
    fn invalid_deck_is_an_error() {
        let mut d = IndentDeck::seed_elastic(20e-6);
        d.depth = f64::NAN;
        assert!(matches!(d.validate(), Err(FemError::InvalidDeck(_))));
        let mut d = IndentDeck::seed_elastic(20e-6);
        d.release = true;
        assert!(d.validate().is_err());
        assert!(IndentDeck::seed_plastic(20e-6).validate().is_ok());
    }

    #[test]
    fn missing_ccx_is_one_clear_line() {
        let msg = FemError::CcxMissing.to_string();
        assert!(!msg.contains('\n') && msg.contains("ccx"));
    }
}
