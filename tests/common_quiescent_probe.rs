use cavisph::geometry::Geometry;
use cavisph::particles::Kind;
use cavisph::physics::eos::Tait;
use cavisph::scene::{InitialPressure, SceneBuilder, Shape};
use cavisph::simulation::{MomentumForm, Numerics, Setup, Simulation};
use glam::DVec2;

#[test]
#[ignore]
fn probe_quiescent() {
    for form in [if std::env::var("DIFF").is_ok() {
        MomentumForm::Difference
    } else {
        MomentumForm::Symmetric
    }] {
        for hdx in [1.6] {
            let dx = 1e-6;
            let num = Numerics {
                h_over_dx: hdx,
                momentum_form: form,
                kernel_correction: std::env::var("KC").is_ok(),
                alpha: std::env::var("ALPHA")
                    .map(|s| s.parse().unwrap())
                    .unwrap_or(0.1),
                ..Numerics::default()
            };
            let h = hdx * dx;
            let tait = Tait::default();
            let p0: f64 = std::env::var("P0")
                .map(|s| s.parse().unwrap())
                .unwrap_or(60e6);
            let nr = (20.0 * h / dx).round() as i64;
            let lz = 12.0 * dx;
            let mut sb = SceneBuilder::new(Geometry::Axisymmetric, dx, tait);
            let init = InitialPressure::Uniform { pressure: p0 };
            sb.fill(
                &Shape::Rectangle {
                    min: [0.0, 0.0],
                    max: [nr as f64 * dx, lz],
                },
                Kind::Fluid,
                DVec2::ZERO,
                &init,
            );
            let nw = (2.0 * h / dx).ceil() as f64 + 1.0;
            sb.fill(
                &Shape::Rectangle {
                    min: [0.0, 0.0],
                    max: [(nr as f64 + nw) * dx, lz],
                },
                Kind::Wall,
                DVec2::ZERO,
                &init,
            );
            let setup = Setup {
                geometry: Geometry::Axisymmetric,
                dx,
                tait,
                p_min: -10e6,
                numerics: num,
                gravity: DVec2::ZERO,
                periodic: [None, Some((0.0, lz))],
                wavemaker: None,
                piston: None,
                domain: (DVec2::new(-1.0, -1.0), DVec2::new(1.0, 1.0)),
                threads: 2,
            };
            let rho0: Vec<f64> = sb.parts.rho.clone();
            if std::env::var("PERT").is_ok() {
                let mut s = 1u64;
                for i in 0..sb.parts.n_owned {
                    if sb.parts.kind[i] == Kind::Fluid {
                        s = s
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        let u = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
                        s = s
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        let w = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
                        sb.parts.v[i] = DVec2::new(u, w) * 0.02;
                    }
                }
            }
            let mut sim = Simulation::new(setup, sb.parts).unwrap();
            // initial accelerations by row
            let mut rows = vec![0.0f64; 6];
            for i in 0..sim.parts.n_owned {
                if sim.parts.kind[i] == Kind::Fluid {
                    let k = (sim.parts.x[i].x / dx) as usize;
                    if k < 6 {
                        rows[k] = rows[k].max(sim.acc[i].length() * sim.parts.rho[i] * h / p0);
                    }
                }
            }
            let mut vmax = 0.0f64;
            let mut drmax = 0.0f64;
            for st in 0..1000 {
                sim.step().unwrap();
                if st % 50 == 0 {
                    let (mut vm, mut im) = (0.0, 0);
                    for i in 0..sim.parts.n_owned {
                        if sim.parts.kind[i] == Kind::Fluid && sim.parts.v[i].length() > vm {
                            vm = sim.parts.v[i].length();
                            im = i;
                        }
                    }
                    println!(
                        "step {st} vmax {vm:.3e} at {:?} v {:?}",
                        sim.parts.x[im] / dx,
                        sim.parts.v[im]
                    );
                }
                for i in 0..sim.parts.n_owned {
                    if sim.parts.kind[i] == Kind::Fluid {
                        vmax = vmax.max(sim.parts.v[i].length());
                        drmax = drmax.max((sim.parts.rho[i] / rho0[0] - 1.0).abs());
                    }
                }
            }
            println!(
                "{form:?} h={hdx}: a0 rows {rows:.4?} vmax {vmax:.4} drho {drmax:.2e} dt {:.3e}",
                sim.dt
            );
        }
    }
}

#[test]
#[ignore]
fn probe_bubble() {
    let mut case =
        cavisph::case::Case::load(std::path::Path::new(&std::env::var("CASE").unwrap_or("cases/bubble_clean.toml".into()))).unwrap();
    if let Ok(a) = std::env::var("ALPHA") {
        case.numerics.alpha = a.parse().unwrap();
    }
    if let Ok(a) = std::env::var("DELTA") {
        case.numerics.delta = a.parse().unwrap();
    }
    if let Ok(a) = std::env::var("HDX") {
        case.numerics.h_over_dx = a.parse().unwrap();
    }
    if let Ok(a) = std::env::var("XSPH") {
        case.numerics.xsph = a.parse().unwrap();
    }
    if std::env::var("DIFF").is_ok() {
        case.numerics.momentum_form = MomentumForm::Difference;
    }
    let built = case.build(None, 2).unwrap();
    let mut sim = Simulation::new(built.setup, built.particles).unwrap();
    let tend: f64 = std::env::var("TEND")
        .map(|s| s.parse().unwrap())
        .unwrap_or(330e-9);
    let enc = built.enclosed_volume0;
    let mut obs = cavisph::observe::BubbleObserver::new(&sim, 0.095e-3, DVec2::ZERO);
    let mut next = 0.0;
    while sim.t < tend {
        sim.step().unwrap();
        let r = obs.sample(&sim);
        if sim.t >= next {
            next += 20e-9;
            let (mut vm, mut dmin) = (0.0f64, f64::MAX);
            for i in 0..sim.parts.n_owned {
                if sim.parts.kind[i] == Kind::Fluid {
                    vm = vm.max(sim.parts.v[i].length());
                    dmin = dmin.min(sim.parts.x[i].length());
                }
            }
            let r0 = 0.095e-3;
            let ps: Vec<f64> = [0.0f64, 0.5, 1.0, 1.4, 1.57]
                .iter()
                .map(|&th: &f64| {
                    sim.sample_pressure(DVec2::new(1.5 * r0 * th.sin(), 1.5 * r0 * th.cos()))
                        .unwrap_or(f64::NAN)
                        / 1e6
                })
                .collect();
            println!("   p(1.5R0, theta=0,0.5,1,1.4,1.57) MPa {:.2?}", ps);
            if let Some(w) = sim.setup.wavemaker { let geom = sim.setup.geometry; let liq: f64 = (0..sim.parts.n_owned).filter(|&i| sim.parts.kind[i]==Kind::Fluid).map(|i| sim.parts.mass[i]/sim.parts.rho[i]).sum();
              let denc = geom.ball_volume(w.face_radius) - geom.ball_volume(w.spec.radius); let dl = liq - (enc - geom.ball_volume(0.095e-3)); println!("   dV_enc {:.4e} dV_liq {:.4e} diff {:.4e} face {:.4e}", denc, dl, denc + dl, w.face_radius - w.spec.radius); }
            println!(
                "t {:.1} ns R_eq/R0 {:.4} min|x|/R0 {:.4} vmax {:.1} dt {:.2e}",
                sim.t * 1e9,
                r / 0.095e-3,
                dmin / 0.095e-3,
                vm,
                sim.dt
            );
        }
    }
    let sel: Vec<usize> = (0..sim.parts.n_owned)
        .filter(|&i| sim.parts.x[i].length() < 1.3 * 0.095e-3)
        .collect();
    let pts: Vec<[f64; 2]> = sel
        .iter()
        .map(|&i| (sim.parts.x[i] / 0.095e-3).to_array())
        .collect();
    let vals: Vec<f64> = sel.iter().map(|&i| if std::env::var("PRES").is_ok() { sim.p[i].min(1e9) } else { sim.parts.v[i].length() }).collect();
    cavisph::output::scatter_field_plot(
        std::path::Path::new("/tmp/bubble.png"),
        "speed",
        &pts,
        &vals,
        "|v| m/s",
    )
    .unwrap();
    let mut idx: Vec<usize> = (0..sim.parts.n_owned)
        .filter(|&i| sim.parts.kind[i] == Kind::Fluid)
        .collect();
    idx.sort_by(|&a, &b| {
        sim.parts.v[b]
            .length()
            .partial_cmp(&sim.parts.v[a].length())
            .unwrap()
    });
    println!("t {:.3e} dt {:.3e} step {}", sim.t, sim.dt, sim.step);
    let nin = idx
        .iter()
        .filter(|&&i| sim.parts.x[i].length() < 0.8 * 0.095e-3 * 0.0 + 0.45 * 0.095e-3)
        .count();
    println!("particles within 0.45 R0: {nin}");
    for &i in idx.iter().take(4) {
        println!(
            "x/R0 {:.3?} |x| {:.3} v {:.1?} rho {:.2} p {:.3e} acc {:.3e}",
            sim.parts.x[i] / 0.095e-3,
            sim.parts.x[i].length() / 0.095e-3,
            sim.parts.v[i],
            sim.parts.rho[i],
            sim.p[i],
            sim.acc[i].length()
        );
    }
}

#[test]
#[ignore]
fn probe_spherical() {
    let dx = 1e-6;
    let tait = Tait::default();
    let rd: f64 = std::env::var("RD")
        .map(|s| s.parse().unwrap())
        .unwrap_or(150.0)
        * dx;
    let mut sb = SceneBuilder::new(Geometry::Axisymmetric, dx, tait);
    sb.fill(
        &Shape::Disc {
            center: [0.0, 0.0],
            radius: rd,
        },
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    let mut parts = sb.parts;
    let w: f64 = std::env::var("W")
        .map(|s| s.parse().unwrap())
        .unwrap_or(6.0)
        * dx;
    let (amp, r0) = (
        0.1e6,
        std::env::var("R0")
            .map(|s| s.parse().unwrap())
            .unwrap_or(30.0)
            * dx,
    );
    for i in 0..parts.n_owned {
        let d = parts.x[i].length();
        let p = amp * (-((d - r0) / w).powi(2)).exp();
        parts.rho[i] = tait.density(p);
        parts.mass[i] = Geometry::Axisymmetric.particle_mass(parts.x[i], parts.rho[i], dx * dx);
        parts.v[i] = parts.x[i].normalize() * (p / (tait.rho0 * tait.c0));
    }
    let mut num = Numerics::default();
    if let Ok(a) = std::env::var("ALPHA") {
        num.alpha = a.parse().unwrap();
    }
    if let Ok(a) = std::env::var("DELTA") {
        num.delta = a.parse().unwrap();
    }
    if let Ok(a) = std::env::var("SHIFT") {
        num.shifting = a.parse().unwrap();
    }
    let setup = Setup {
        geometry: Geometry::Axisymmetric,
        dx,
        tait,
        p_min: -10e6,
        numerics: num,
        gravity: DVec2::ZERO,
        periodic: [None, None],
        wavemaker: None,
        piston: None,
        domain: (DVec2::splat(-1.0), DVec2::splat(1.0)),
        threads: 2,
    };
    let mut sim = Simulation::new(setup, parts).unwrap();
    let radii = [45.0 * dx, 60.0 * dx, 85.0 * dx, 110.0 * dx, 130.0 * dx];
    let mut peaks = [0.0f64; 5];
    while sim.t < (135.0 * dx - r0 + 4.0 * w) / tait.c0 {
        sim.step().unwrap();
        for (k, &r) in radii.iter().enumerate() {
            if let Some(p) = sim.sample_pressure(DVec2::new(r, 0.0)) {
                peaks[k] = peaks[k].max(p);
            }
        }
    }
    let pr: Vec<f64> = (0..5).map(|k| peaks[k] * radii[k] / (amp * r0)).collect();
    println!("p r / (amp r0) at 45,60,85,110,130 dx: {pr:.4?}");
}

#[test]
#[ignore]
fn probe_planar() {
    let dx = 1e-6;
    let tait = Tait::default();
    let (lx, ly) = (400.0 * dx, 6.0 * dx);
    let mut sb = SceneBuilder::new(Geometry::Planar, dx, tait);
    sb.fill(
        &Shape::Rectangle {
            min: [0.0, 0.0],
            max: [lx, ly],
        },
        Kind::Fluid,
        DVec2::ZERO,
        &InitialPressure::Uniform { pressure: 0.0 },
    );
    let mut parts = sb.parts;
    let w: f64 = std::env::var("W")
        .map(|s| s.parse().unwrap())
        .unwrap_or(6.0)
        * dx;
    let (amp, x0) = (0.1e6, 80.0 * dx);
    for i in 0..parts.n_owned {
        let p = amp * (-((parts.x[i].x - x0) / w).powi(2)).exp();
        parts.rho[i] = tait.density(p);
        parts.mass[i] = parts.rho[i] * dx * dx;
        parts.v[i] = DVec2::new(p / (tait.rho0 * tait.c0), 0.0);
    }
    let mut num = Numerics::default();
    if let Ok(a) = std::env::var("ALPHA") {
        num.alpha = a.parse().unwrap();
    }
    if let Ok(a) = std::env::var("CFL") {
        num.cfl = a.parse().unwrap();
    }
    let setup = Setup {
        geometry: Geometry::Planar,
        dx,
        tait,
        p_min: -10e6,
        numerics: num,
        gravity: DVec2::ZERO,
        periodic: [Some((0.0, lx)), Some((0.0, ly))],
        wavemaker: None,
        piston: None,
        domain: (DVec2::splat(-1.0), DVec2::splat(1.0)),
        threads: 2,
    };
    let mut sim = Simulation::new(setup, parts).unwrap();
    let xs = [100.0 * dx, 150.0 * dx, 200.0 * dx, 250.0 * dx];
    let mut peaks = [0.0f64; 4];
    while sim.t < 190.0 * dx / 1500.0 {
        sim.step().unwrap();
        for (k, &x) in xs.iter().enumerate() {
            if let Some(p) = sim.sample_pressure(DVec2::new(x, 3.0 * dx)) {
                peaks[k] = peaks[k].max(p);
            }
        }
    }
    println!(
        "planar peaks/amp at 100,150,200,250 dx: {:.4?}",
        peaks.map(|p| p / amp)
    );
}
