//! Diagnostic for the axisymmetric wave-transmission case (issue 5): prints, every N steps,
//! the largest radial velocity of the solid and of the water with its position, and the
//! probe values. Usage: axis_diag SOLID RESOLUTION AMPLITUDE [axis_alpha axis_beta axis_band]
use cavisph::geometry::Geometry;
use cavisph::particles::Kind;
use cavisph::run::{run_case_observed, RunOptions};
use cavisph::validate::wave_transmission::{wave_case, WaveOptions};
use glam::DVec2;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let opts = WaveOptions {
        solid: a[1].clone(),
        amplitude: a[3].parse().unwrap(),
        resolution: a[2].clone(),
        out: "/tmp/axis/diag".into(),
        threads: 1,
        geometry: if std::env::var("PLANAR").is_ok() {
            Geometry::Planar
        } else {
            Geometry::Axisymmetric
        },
    };
    let mut case = wave_case(&opts).unwrap();
    if a.len() > 6 {
        let n = &mut case.solid.as_mut().unwrap().numerics;
        n.axis_alpha = a[4].parse().unwrap();
        n.axis_beta = a[5].parse().unwrap();
        n.axis_band = a[6].parse().unwrap();
    }
    let env = |k: &str| std::env::var(k).ok().map(|s| s.parse::<f64>().unwrap());
    if let Some(v) = env("SHIFT") {
        case.numerics.shifting = v;
    }
    if let Some(v) = env("DELTA") {
        case.numerics.delta = v;
    }
    if let Some(v) = env("FALPHA") {
        case.numerics.alpha = v;
    }
    if let Some(v) = env("SALPHA") {
        case.solid.as_mut().unwrap().numerics.alpha = v;
    }
    if std::env::var("ISO").is_ok() {
        case.solid.as_mut().unwrap().numerics.coupling = cavisph::simulation::Coupling::Isotropic;
    }
    if std::env::var("EXTRAP").is_ok() {
        case.solid.as_mut().unwrap().numerics.coupling =
            cavisph::simulation::Coupling::Extrapolated;
    }
    if std::env::var("NORMAL").is_ok() {
        case.solid.as_mut().unwrap().numerics.coupling = cavisph::simulation::Coupling::Normal;
    }
    let every: usize = std::env::var("EVERY")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let mut step = 0usize;
    let mut obs = |sim: &cavisph::simulation::Simulation| -> bool {
        step += 1;
        if !step.is_multiple_of(every) {
            return false;
        }
        let p = &sim.parts;
        let mut best = [(0.0f64, DVec2::ZERO); 2];
        for i in 0..p.n_owned {
            let k = match p.kind[i] {
                Kind::Solid => 0,
                Kind::Fluid => 1,
                _ => continue,
            };
            if p.v[i].x.abs() > best[k].0.abs() {
                best[k] = (p.v[i].x, p.x[i]);
            }
        }
        let xm = if std::env::var("PLANAR").is_ok() {
            40e-6
        } else {
            0.0
        };
        let pw = sim
            .sample_pressure(DVec2::new(xm, 200e-6))
            .unwrap_or(f64::NAN);
        let sz = sim
            .sample_solid_stress(DVec2::new(xm, -200e-6))
            .map_or(f64::NAN, |s| -s.zz);
        println!(
            "t {:.3} us  solid vr {:+.3e} at ({:.1},{:.1}) um  fluid vr {:+.3e} at ({:.1},{:.1}) um  pw {:.4} sz {:.4}",
            sim.t * 1e6,
            best[0].0,
            best[0].1.x * 1e6,
            best[0].1.y * 1e6,
            best[1].0,
            best[1].1.x * 1e6,
            best[1].1.y * 1e6,
            pw * 1e-6,
            sz * 1e-6
        );
        if std::env::var("ROWS").is_ok() && step.is_multiple_of(4 * every) {
            let mut rows: Vec<(f64, f64, f64, u8)> = (0..p.n_owned)
                .filter(|&i| p.kind[i].is_dynamic() && p.x[i].y.abs() < 3.0 * sim.setup.dx)
                .map(|i| {
                    (
                        p.x[i].y,
                        p.x[i].x,
                        p.v[i].x,
                        (p.kind[i] == Kind::Fluid) as u8,
                    )
                })
                .collect();
            rows.sort_by(|a, b| {
                (b.0 > 0.0)
                    .cmp(&(a.0 > 0.0))
                    .then(a.0.abs().partial_cmp(&b.0.abs()).unwrap())
            });
            let mut by_row: std::collections::BTreeMap<(u8, i64), Vec<(f64, f64)>> =
                Default::default();
            for r in rows {
                let key = (r.3, (r.0 / sim.setup.dx).floor() as i64);
                by_row.entry(key).or_default().push((r.1, r.2));
            }
            for (k, mut v) in by_row {
                v.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
                let s: Vec<String> = v.iter().map(|q| format!("{:+.0}", q.1 * 1e3)).collect();
                println!("  row {:?} vr(mm/s): {}", k, s.join(" "));
            }
        }
        false
    };
    let ro = RunOptions {
        out: None,
        threads: 1,
        resolution: Some(opts.resolution.clone()),
        end_time: env("END"),
        progress: false,
    };
    run_case_observed(&case, &ro, &mut obs).unwrap();
}
