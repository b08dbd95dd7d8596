//! Stress profiles along a horizontal line of an axisymmetric solid, and error metrics between
//! two of them (the indentation comparison of physics-notes §7.4: the line 0.12 mm below the
//! surface, r in [0, 1 mm]).
//!
//! Components in cylindrical coordinates (r, z, theta), SI units (Pa); `eps_p` is the
//! equivalent plastic strain (CalculiX PEEQ, the SPH solver's accumulated eps_p).

use serde::Serialize;
use std::io::{self, BufRead, Write};
use std::path::Path;

/// CSV header of [`LineProfile::write_csv`] and [`LineProfile::read_csv`].
pub const CSV_HEADER: &str = "r,sigma_rr,sigma_zz,sigma_tt,sigma_rz,von_mises,eps_p";

/// Von Mises equivalent stress of an axisymmetric stress state,
/// sqrt( ((s_rr - s_zz)^2 + (s_zz - s_tt)^2 + (s_tt - s_rr)^2)/2 + 3 s_rz^2 )
/// (sqrt(3 J2) with J2 as in physics-notes §3.5, hoop component included).
pub fn von_mises(sigma_rr: f64, sigma_zz: f64, sigma_tt: f64, sigma_rz: f64) -> f64 {
    let a = sigma_rr - sigma_zz;
    let b = sigma_zz - sigma_tt;
    let c = sigma_tt - sigma_rr;
    (0.5 * (a * a + b * b + c * c) + 3.0 * sigma_rz * sigma_rz).sqrt()
}

/// Stresses along a line, SI: the columns of profile_*.csv.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LineProfile {
    /// Radius of each point, m.
    pub r: Vec<f64>,
    /// sigma_rr, Pa.
    pub sigma_rr: Vec<f64>,
    /// sigma_zz, Pa.
    pub sigma_zz: Vec<f64>,
    /// Hoop stress sigma_theta_theta, Pa.
    pub sigma_tt: Vec<f64>,
    /// Shear stress sigma_rz, Pa.
    pub sigma_rz: Vec<f64>,
    /// Von Mises stress ([`von_mises`]), Pa.
    pub von_mises: Vec<f64>,
    /// Equivalent plastic strain (0 for elastic references).
    pub eps_p: Vec<f64>,
}

impl LineProfile {
    /// `n` uniformly spaced radii from 0 to `r_max` inclusive (n = 1 gives [0]).
    pub fn uniform_r(r_max: f64, n: usize) -> Vec<f64> {
        match n {
            0 => Vec::new(),
            1 => vec![0.0],
            _ => (0..n).map(|i| r_max * i as f64 / (n - 1) as f64).collect(),
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.r.len()
    }

    /// True when the profile has no points.
    pub fn is_empty(&self) -> bool {
        self.r.is_empty()
    }

    /// Appends one point; the von Mises stress is computed with [`von_mises`].
    pub fn push(&mut self, r: f64, rr: f64, zz: f64, tt: f64, rz: f64, eps_p: f64) {
        self.r.push(r);
        self.sigma_rr.push(rr);
        self.sigma_zz.push(zz);
        self.sigma_tt.push(tt);
        self.sigma_rz.push(rz);
        self.von_mises.push(von_mises(rr, zz, tt, rz));
        self.eps_p.push(eps_p);
    }

    /// Largest von Mises stress on the line (0 when empty), Pa.
    pub fn max_von_mises(&self) -> f64 {
        max_of(&self.von_mises)
    }

    /// Largest equivalent plastic strain on the line (0 when empty).
    pub fn max_eps_p(&self) -> f64 {
        max_of(&self.eps_p)
    }

    /// Writes the profile as CSV with the header [`CSV_HEADER`], full precision (`{:e}`), to a
    /// temporary name next to `path` and then renames it, so readers never see a partial file.
    pub fn write_csv(&self, path: &Path) -> io::Result<()> {
        let n = self.len();
        let cols = self.columns();
        if cols.iter().any(|c| c.len() != n) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "profile columns have different lengths",
            ));
        }
        let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
        tmp_name.push(".tmp");
        let tmp = path.with_file_name(tmp_name);
        {
            let mut w = io::BufWriter::new(std::fs::File::create(&tmp)?);
            writeln!(w, "{CSV_HEADER}")?;
            for i in 0..n {
                let row: Vec<String> = cols.iter().map(|c| format!("{:e}", c[i])).collect();
                writeln!(w, "{}", row.join(","))?;
            }
            w.flush()?;
        }
        std::fs::rename(&tmp, path)
    }

    /// Reads a CSV written by [`LineProfile::write_csv`] (header must be [`CSV_HEADER`]).
    pub fn read_csv(path: &Path) -> io::Result<Self> {
        let bad = |line: usize, msg: &str| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}:{line}: {msg}", path.display()),
            )
        };
        let f = io::BufReader::new(std::fs::File::open(path)?);
        let mut p = LineProfile::default();
        for (i, line) in f.lines().enumerate() {
            let line = line?;
            let line = line.trim();
            if i == 0 {
                if line != CSV_HEADER {
                    return Err(bad(1, &format!("expected header `{CSV_HEADER}`")));
                }
                continue;
            }
            if line.is_empty() {
                continue;
            }
            let v: Vec<f64> = line
                .split(',')
                .map(|s| s.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| bad(i + 1, &format!("not a number: {e}")))?;
            if v.len() != 7 {
                return Err(bad(
                    i + 1,
                    &format!("expected 7 columns, found {}", v.len()),
                ));
            }
            p.r.push(v[0]);
            p.sigma_rr.push(v[1]);
            p.sigma_zz.push(v[2]);
            p.sigma_tt.push(v[3]);
            p.sigma_rz.push(v[4]);
            p.von_mises.push(v[5]);
            p.eps_p.push(v[6]);
        }
        Ok(p)
    }

    /// The seven columns in CSV order.
    fn columns(&self) -> [&Vec<f64>; 7] {
        [
            &self.r,
            &self.sigma_rr,
            &self.sigma_zz,
            &self.sigma_tt,
            &self.sigma_rz,
            &self.von_mises,
            &self.eps_p,
        ]
    }
}

/// Largest value, ignoring NaN; 0 for an empty slice.
fn max_of(v: &[f64]) -> f64 {
    v.iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0_f64, f64::max)
}

/// Error metrics of `test` against `reference`: per component RMS over the points of
/// (test - ref) divided by the reference's max von Mises on the line (eps_p: divided by the
/// reference's max eps_p; None if that max is 0), plus the peak von Mises relative error
/// (max_test_vm - max_ref_vm)/max_ref_vm.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct ProfileErrors {
    /// RMS(sigma_rr) / max vM_ref.
    pub l2_sigma_rr: f64,
    /// RMS(sigma_zz) / max vM_ref.
    pub l2_sigma_zz: f64,
    /// RMS(sigma_tt) / max vM_ref.
    pub l2_sigma_tt: f64,
    /// RMS(sigma_rz) / max vM_ref.
    pub l2_sigma_rz: f64,
    /// RMS(von Mises) / max vM_ref.
    pub l2_von_mises: f64,
    /// RMS(eps_p) / max eps_p_ref; None when the reference has no plastic strain.
    pub l2_eps_p: Option<f64>,
    /// (max vM_test - max vM_ref) / max vM_ref.
    pub peak_von_mises: f64,
}

impl ProfileErrors {
    /// Largest of the four stress-component errors.
    pub fn worst_component(&self) -> f64 {
        self.l2_sigma_rr
            .max(self.l2_sigma_zz)
            .max(self.l2_sigma_tt)
            .max(self.l2_sigma_rz)
    }
}

/// Max-norm differences of `test` against `reference`: per component max_i |test_i - ref_i|
/// divided by the reference's max von Mises on the line (eps_p: by the reference's max eps_p,
/// None if that max is 0). This is the h versus h/2 mesh-convergence measure.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ProfileMaxDifferences {
    /// max |d sigma_rr| / max vM_ref.
    pub sigma_rr: f64,
    /// max |d sigma_zz| / max vM_ref.
    pub sigma_zz: f64,
    /// max |d sigma_tt| / max vM_ref.
    pub sigma_tt: f64,
    /// max |d sigma_rz| / max vM_ref.
    pub sigma_rz: f64,
    /// max |d vM| / max vM_ref.
    pub von_mises: f64,
    /// max |d eps_p| / max eps_p_ref; None when the reference has no plastic strain.
    pub eps_p: Option<f64>,
}

impl ProfileMaxDifferences {
    /// Largest of the four stress-component differences.
    pub fn worst_component(&self) -> f64 {
        self.sigma_rr
            .max(self.sigma_zz)
            .max(self.sigma_tt)
            .max(self.sigma_rz)
    }
}

/// RMS and max of (a - b) over the common points (NaN differences propagate as NaN, so a
/// failed sample cannot pass a tolerance).
fn diff_norms(a: &[f64], b: &[f64]) -> (f64, f64) {
    let n = a.len().min(b.len());
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mut sum = 0.0;
    let mut max = 0.0_f64;
    for i in 0..n {
        let d = a[i] - b[i];
        if d.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        sum += d * d;
        max = max.max(d.abs());
    }
    ((sum / n as f64).sqrt(), max)
}

/// [`ProfileErrors`] of `test` against `reference` (points paired by index; the profiles are
/// expected to share their radii). Stress RMS errors are relative to the reference's max von
/// Mises stress on the line; a zero reference maximum gives infinite (or NaN) errors.
pub fn profile_errors(test: &LineProfile, reference: &LineProfile) -> ProfileErrors {
    let vm = reference.max_von_mises();
    let ep = reference.max_eps_p();
    let rms = |a: &[f64], b: &[f64]| diff_norms(a, b).0;
    ProfileErrors {
        l2_sigma_rr: rms(&test.sigma_rr, &reference.sigma_rr) / vm,
        l2_sigma_zz: rms(&test.sigma_zz, &reference.sigma_zz) / vm,
        l2_sigma_tt: rms(&test.sigma_tt, &reference.sigma_tt) / vm,
        l2_sigma_rz: rms(&test.sigma_rz, &reference.sigma_rz) / vm,
        l2_von_mises: rms(&test.von_mises, &reference.von_mises) / vm,
        l2_eps_p: (ep > 0.0).then(|| rms(&test.eps_p, &reference.eps_p) / ep),
        peak_von_mises: (test.max_von_mises() - vm) / vm,
    }
}

/// [`ProfileMaxDifferences`] of `test` against `reference` (points paired by index).
pub fn profile_max_differences(
    test: &LineProfile,
    reference: &LineProfile,
) -> ProfileMaxDifferences {
    let vm = reference.max_von_mises();
    let ep = reference.max_eps_p();
    let max = |a: &[f64], b: &[f64]| diff_norms(a, b).1;
    ProfileMaxDifferences {
        sigma_rr: max(&test.sigma_rr, &reference.sigma_rr) / vm,
        sigma_zz: max(&test.sigma_zz, &reference.sigma_zz) / vm,
        sigma_tt: max(&test.sigma_tt, &reference.sigma_tt) / vm,
        sigma_rz: max(&test.sigma_rz, &reference.sigma_rz) / vm,
        von_mises: max(&test.von_mises, &reference.von_mises) / vm,
        eps_p: (ep > 0.0).then(|| max(&test.eps_p, &reference.eps_p) / ep),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> LineProfile {
        let mut p = LineProfile::default();
        for (i, r) in LineProfile::uniform_r(1e-3, 5).into_iter().enumerate() {
            let x = i as f64;
            p.push(r, -1e8 * x, 2e8, 3.5e7 * x, -1.25e7, 1e-3 * x);
        }
        p
    }

    #[test]
    fn uniform_r_endpoints() {
        let r = LineProfile::uniform_r(1e-3, 201);
        assert_eq!(r.len(), 201);
        assert_eq!(r[0], 0.0);
        assert_eq!(r[200], 1e-3);
        assert!((r[1] - 5e-6).abs() < 1e-18);
    }

    #[test]
    fn von_mises_uniaxial_and_shear() {
        assert!((von_mises(0.0, 3.0, 0.0, 0.0) - 3.0).abs() < 1e-15);
        assert!((von_mises(0.0, 0.0, 0.0, 1.0) - 3f64.sqrt()).abs() < 1e-15);
        assert!(von_mises(5.0, 5.0, 5.0, 0.0).abs() < 1e-15);
    }

    #[test]
    fn csv_round_trip() {
        let p = sample();
        let dir = std::env::temp_dir().join(format!("cavisph-profile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("profile_test.csv");
        p.write_csv(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().next(), Some(CSV_HEADER));
        let q = LineProfile::read_csv(&path).unwrap();
        assert_eq!(p, q);
        std::fs::write(&path, "r,x\n1,2\n").unwrap();
        assert!(LineProfile::read_csv(&path).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn errors_of_identical_and_shifted() {
        let p = sample();
        let e = profile_errors(&p, &p);
        assert_eq!(e.worst_component(), 0.0);
        assert_eq!(e.l2_eps_p, Some(0.0));
        assert_eq!(e.peak_von_mises, 0.0);
        let mut q = p.clone();
        for v in &mut q.sigma_zz {
            *v += 0.01 * p.max_von_mises();
        }
        let e = profile_errors(&q, &p);
        assert!((e.l2_sigma_zz - 0.01).abs() < 1e-12);
        let m = profile_max_differences(&q, &p);
        assert!((m.sigma_zz - 0.01).abs() < 1e-12);
        assert_eq!(m.sigma_rr, 0.0);
        let mut elastic = p.clone();
        elastic.eps_p.iter_mut().for_each(|v| *v = 0.0);
        assert!(profile_errors(&p, &elastic).l2_eps_p.is_none());
    }
}
