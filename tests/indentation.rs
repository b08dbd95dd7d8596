//! Issue 3 acceptance 2 (last item) and 3: the coarse elastic indentation agrees with
//! CalculiX within 10 % in every component, and bad solid input is rejected with one line
//! naming the key, exit code 2. Needs CalculiX `ccx` (.ci/run installs it); without it the
//! validation fails with the one-line "not found" message.

use cavisph::validate::indentation::{run, IndentOptions, Variant};
use std::path::PathBuf;
use std::process::Command;

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cavisph-ind-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Coarse (dx = 10 um, 16 200 particles, ~7500 steps) elastic seed indentation against the
/// CalculiX CAX8R solution on z = -0.12 mm: RMS error of each stress component / FEM max von
/// Mises <= 10 % (the issue's coarse bound), kinetic/elastic energy <= 1 % while sampling.
#[test]
fn coarse_elastic_indentation_agrees_with_calculix() {
    let out = tmpdir("elastic");
    let opts = IndentOptions {
        variant: Variant::Elastic,
        resolution: "coarse".into(),
        radius: 0.4e-3,
        depth: 6e-6,
        load_factor: 1.0,
        out: out.clone(),
        threads: 0,
    };
    let rep = run(&opts).expect("validation runs (is ccx installed?)");
    let e = rep.loaded;
    println!("{e:?}, energy ratio {:.3e}", rep.loaded_energy_ratio);
    for (name, v) in [
        ("sigma_rr", e.l2_sigma_rr),
        ("sigma_zz", e.l2_sigma_zz),
        ("sigma_tt", e.l2_sigma_tt),
        ("sigma_rz", e.l2_sigma_rz),
        ("von Mises", e.l2_von_mises),
    ] {
        assert!(
            v <= 0.10,
            "{name}: RMS error {:.2} % of max von Mises",
            100.0 * v
        );
    }
    assert!(
        rep.loaded_energy_ratio <= 0.01,
        "{}",
        rep.loaded_energy_ratio
    );
    let dir = out.join("elastic-coarse");
    for f in [
        "profile_sph.csv",
        "profile_fem.csv",
        "summary.json",
        "profiles.png",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let header = std::fs::read_to_string(dir.join("profile_sph.csv")).unwrap();
    assert!(header.starts_with("r,sigma_rr,sigma_zz,sigma_tt,sigma_rz,von_mises,eps_p\n"));
    assert_eq!(header.lines().count(), 202);
}

const CASE: &str = include_str!("../cases/indentation.toml");

/// Runs `cavisph run` on a case text; returns (exit code, stderr, output dir).
fn run_text(name: &str, text: &str, extra: &[(&str, &str)]) -> (i32, String, PathBuf) {
    let dir = tmpdir(name);
    for (file, content) in extra {
        std::fs::write(dir.join(file), content).unwrap();
    }
    let text = text.replace("@DIR@", dir.to_str().unwrap());
    let case = dir.join("case.toml");
    std::fs::write(&case, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_cavisph"))
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--end-time", "1e-9"])
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

fn assert_rejected(name: &str, text: &str, extra: &[(&str, &str)], must: &[&str]) {
    let (code, err, out) = run_text(name, text, extra);
    assert_eq!(code, 2, "{name}: exit code {code}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{name}: expected one line, got: {err}");
    for s in must {
        assert!(lines[0].contains(s), "{name}: '{}' lacks '{s}'", lines[0]);
    }
    assert!(!out.exists(), "{name}: output directory was created");
}

#[test]
fn unknown_material_is_rejected_naming_the_available_ones() {
    assert_rejected(
        "unknown-material",
        &CASE.replace("material = \"a2205\"", "material = \"unobtainium\""),
        &[],
        &["solid.material", "unobtainium", "a2205"],
    );
}

const USER_LIB: &str = r#"
[material.weak]
density = 7800.0
young = 200e9
poisson = 0.3
status = "test"
[material.weak.johnson_cook]
a = A_VALUE
b = 1e9
n = N_VALUE
c = 0.0
m = 1.0
t_melt = 1700.0
"#;

#[test]
fn johnson_cook_parameters_out_of_range_are_rejected() {
    for (name, a, n, key) in [
        ("a-negative", "-1e6", "0.4", "a"),
        ("n-zero", "450e6", "0", "n"),
    ] {
        let lib = USER_LIB.replace("A_VALUE", a).replace("N_VALUE", n);
        let text = CASE.replace(
            "material = \"a2205\"",
            "material = \"weak\"\nlibrary = \"@DIR@/user.toml\"",
        );
        assert_rejected(name, &text, &[("user.toml", &lib)], &["weak", key]);
    }
}

#[test]
fn indent_radius_larger_than_the_block_is_rejected() {
    assert_rejected(
        "big-indent",
        &CASE.replace("radius = 0.4e-3", "radius = 2.0e-3"),
        &[],
        &["indenter.radius", "0.002"],
    );
    // the validation command's flag too
    let o = Command::new(env!("CARGO_BIN_EXE_cavisph"))
        .args(["validate", "indentation", "--radius", "2e-3", "--out"])
        .arg(tmpdir("big-indent-validate"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("indenter.radius"), "{err}");
}

#[test]
fn damage_settings_out_of_range_are_rejected() {
    assert_rejected(
        "ramp-zero",
        &CASE.replace(
            "material = \"a2205\"",
            "material = \"a2205\"\ndamage = { model = \"fracture_strain\", ramp_steps = 0 }",
        ),
        &[],
        &["solid.damage.ramp_steps", "0"],
    );
    // a material without the data the model needs
    assert_rejected(
        "no-jc-damage",
        &CASE.replace(
            "material = \"a2205\"",
            "material = \"steel\"\ndamage = { model = \"johnson_cook\" }",
        ),
        &[],
        &["solid.damage.model", "jc_damage"],
    );
    let lib = USER_LIB
        .replace("A_VALUE", "450e6")
        .replace("N_VALUE", "0.4")
        .replace(
            "status = \"test\"",
            "status = \"test\"\nfracture_strain = -0.03",
        );
    assert_rejected(
        "negative-eps-f",
        &CASE.replace(
            "material = \"a2205\"",
            "material = \"weak\"\nlibrary = \"@DIR@/user.toml\"",
        ),
        &[("user.toml", &lib)],
        &["fracture_strain", "-0.03"],
    );
}
