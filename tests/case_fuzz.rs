//! Hostile case files (issue 7): property tests over the case parser, validator and builder
//! and over the material library parser.
//!
//! Every property starts from a shipped text (cases/*.toml, materials/library.toml), applies
//! one to three random mutations (delete a line; replace or rescale a number; replace a string;
//! insert an unknown or odd key; duplicate a table; truncate; swap a particle kind; insert a
//! garbage line; add a hostile resolution name) and checks:
//! - parsing never panics (proptest catches and reports panics);
//! - a rejection is one non-empty line; a `CaseError::Invalid` names a key under a top-level
//!   key of the schema; a `CaseError::Parse` gives the line;
//! - an accepted case asks for at most `MAX_LATTICE_POINTS` lattice points at every
//!   resolution, its resolved TOML parses back to the same case, and (when it is small:
//!   at most `BUILD_LIMIT` points) `build` succeeds with particles or fails with one line.
//!
//! CI runs 256 cases per property; by hand: `PROPTEST_CASES=100000 cargo test --release --test
//! case_fuzz`.

use cavisph::case::{Case, CaseError, MAX_LATTICE_POINTS};
use cavisph::material::MaterialLibrary;
use proptest::prelude::*;
use proptest::sample::Index;

const CASES: [(&str, &str); 4] = [
    (
        "bubble_collapse",
        include_str!("../cases/bubble_collapse.toml"),
    ),
    ("bubble_clean", include_str!("../cases/bubble_clean.toml")),
    ("dam_break", include_str!("../cases/dam_break.toml")),
    ("indentation", include_str!("../cases/indentation.toml")),
];

const LIBRARY: &str = include_str!("../materials/library.toml");

/// Accepted cases above this many lattice points are not built (keeps a property cheap).
const BUILD_LIMIT: f64 = 2e5;

/// Top-level keys of the case schema: every `CaseError::Invalid` key starts with one of these
/// (or is the command-line `--resolution`).
const TOP_KEYS: [&str; 18] = [
    "name",
    "description",
    "geometry",
    "resolution",
    "fluid",
    "numerics",
    "run",
    "gravity",
    "bubble",
    "particles",
    "wavemaker",
    "piston",
    "solid",
    "indenter",
    "periodic",
    "observe",
    "output",
    "--resolution",
];

/// One edit of a TOML text.
#[derive(Clone, Debug)]
enum Mutation {
    /// Delete one line.
    DeleteLine(Index),
    /// Replace one numeric literal by a hostile value.
    ReplaceNumber(Index, String),
    /// Multiply one numeric literal by 10^k.
    ScaleNumber(Index, i32),
    /// Replace the content of one string literal (already TOML-escaped).
    ReplaceString(Index, String),
    /// Insert `key = value` after a table header (or at the top).
    InsertKey(Index, String, String),
    /// Append a copy of one table (header and body) at the end.
    DuplicateTable(Index),
    /// Cut the text at a byte (moved back to a char boundary).
    Truncate(Index),
    /// Set one `kind = "..."` to another word.
    SwapKind(Index, &'static str),
    /// Insert a line of garbage.
    GarbageLine(Index, String),
    /// Add a resolution `"name" = value` to the `dx` table.
    HostileDxName(String, String),
}

/// A TOML float for x (nan and inf spelled the TOML way).
fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:e}")
    }
}

/// TOML basic-string escaping (the content between the quotes).
fn toml_escape(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

fn hostile_value() -> impl Strategy<Value = String> {
    let fixed: Vec<String> = [
        "nan",
        "+nan",
        "-nan",
        "inf",
        "+inf",
        "-inf",
        "0",
        "0.0",
        "-0.0",
        "-1",
        "-1.0e-3",
        "1e300",
        "-1e300",
        "1e-300",
        "5e-324",
        "1.7976931348623157e308",
        "1e400",
        "9223372036854775807",
        "-9223372036854775808",
        "18446744073709551616",
        "4294967295",
        "4294967296",
        "0x7fffffff",
        "\"str\"",
        "\"\"",
        "\"auto\"",
        "\"a\\nb\"",
        "'''x\ny'''",
        "true",
        "false",
        "[1.0, 2.0]",
        "[nan, inf]",
        "[]",
        "[[0.0, 0.0]]",
        "{}",
        "{ type = \"disc\" }",
        "{ type = \"annulus\", center = [0.0, 0.0], r_inner = 1e-300, r_outer = 1e300 }",
        "1979-05-27T07:32:00Z",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    prop_oneof![
        4 => prop::sample::select(fixed),
        1 => any::<f64>().prop_map(toml_float),
        1 => any::<i64>().prop_map(|i| i.to_string()),
        1 => (-1.0e3..1.0e3f64).prop_map(toml_float),
    ]
}

fn hostile_string() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "",
            " ",
            "a\nb",
            "\r",
            "\u{0}",
            "é🦀\u{202e}",
            "coarse",
            "fine",
            "steel",
            "a2205",
            "auto",
            "disc",
            "rectangle",
            "planar",
            "axisymmetric",
            "first_rebound",
        ])
        .prop_map(String::from),
        any::<String>(),
    ]
    .prop_map(|s| toml_escape(&s))
}

fn key_name() -> impl Strategy<Value = String> {
    prop_oneof![
        "[a-z_]{1,12}",
        prop::sample::select(vec![
            "name", "dx", "kind", "shape", "radius", "type", "default", "material", "end_time",
        ])
        .prop_map(String::from),
        any::<String>().prop_map(|s| format!("\"{}\"", toml_escape(&s))),
    ]
}

fn garbage_line() -> impl Strategy<Value = String> {
    prop_oneof![
        ".{0,40}",
        any::<String>(),
        prop::sample::select(vec![
            "[[[[",
            "= = =",
            "[a.b.c]",
            "a.b.c = 1",
            "[particles]",
            "[[run]]",
            "[[resolution]]",
            "[resolution.dx]",
            "[particles.shape]",
            "\u{feff}",
            "key = \"unterminated",
            "'''",
            "\"\"\"",
            "[[particles]]\nkind = \"fluid\"",
            "[[particles]]\nkind = \"fluid\"\nshape = { type = \"rectangle\", min = [0.0, 0.0], max = [1e300, 1e300] }",
            "[[particles]]\nkind = \"wall\"\nshape = { type = \"annulus\", center = [0.0, 0.0], r_inner = 0.0, r_outer = 1.0 }\nlayers = 4294967295",
            "[[bubble]]\ncenter = [0.0, 0.0]\nradius = 1e-300",
        ])
        .prop_map(String::from),
    ]
}

fn kind_word() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "fluid",
        "wall",
        "wavemaker",
        "piston",
        "solid",
        "indenter",
        "roller",
        "Fluid",
        "",
        "gas",
    ])
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<Index>().prop_map(Mutation::DeleteLine),
        (any::<Index>(), hostile_value()).prop_map(|(i, v)| Mutation::ReplaceNumber(i, v)),
        (any::<Index>(), -12..12i32).prop_map(|(i, k)| Mutation::ScaleNumber(i, k)),
        (any::<Index>(), hostile_string()).prop_map(|(i, s)| Mutation::ReplaceString(i, s)),
        (any::<Index>(), key_name(), hostile_value())
            .prop_map(|(i, k, v)| Mutation::InsertKey(i, k, v)),
        any::<Index>().prop_map(Mutation::DuplicateTable),
        any::<Index>().prop_map(Mutation::Truncate),
        (any::<Index>(), kind_word()).prop_map(|(i, k)| Mutation::SwapKind(i, k)),
        (any::<Index>(), garbage_line()).prop_map(|(i, g)| Mutation::GarbageLine(i, g)),
        (any::<String>(), hostile_value())
            .prop_map(|(n, v)| Mutation::HostileDxName(toml_escape(&n), v)),
    ]
}

/// Byte spans of the numeric literals (a run of [0-9eE.+-_] starting with a digit or a sign
/// and a digit, not inside a word).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let prev_ok =
            i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b"_.\"-+".contains(&b[i - 1]));
        let starts = b[i].is_ascii_digit()
            || (b"+-".contains(&b[i]) && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        if prev_ok && starts {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || b"eE.+-_".contains(&b[j])) {
                j += 1;
            }
            spans.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

/// Byte spans of the contents of the one-line basic strings (outside comments).
fn string_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut off = 0;
    for line in text.split_inclusive('\n') {
        let b = line.as_bytes();
        let mut open: Option<usize> = None;
        for (k, &c) in b.iter().enumerate() {
            match (c, open) {
                (b'#', None) => break,
                (b'"', None) => open = Some(k + 1),
                (b'"', Some(s)) if b[k - 1] != b'\\' => {
                    spans.push((off + s, off + k));
                    open = None;
                }
                _ => {}
            }
        }
        off += line.len();
    }
    spans
}

/// Line start offsets of the table headers ([x] and [[x]]).
fn header_lines(lines: &[&str]) -> Vec<usize> {
    (0..lines.len())
        .filter(|&k| lines[k].trim_start().starts_with('['))
        .collect()
}

fn pick<T: Copy>(v: &[T], i: &Index) -> Option<T> {
    (!v.is_empty()).then(|| v[i.index(v.len())])
}

fn apply(text: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let join = |v: Vec<String>| v.join("\n") + "\n";
    match m {
        Mutation::DeleteLine(i) => {
            let Some(k) = pick(&(0..lines.len()).collect::<Vec<_>>(), i) else {
                return text.into();
            };
            let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            v.remove(k);
            join(v)
        }
        Mutation::ReplaceNumber(i, val) => match pick(&number_spans(text), i) {
            Some((a, b)) => format!("{}{}{}", &text[..a], val, &text[b..]),
            None => text.into(),
        },
        Mutation::ScaleNumber(i, k) => match pick(&number_spans(text), i) {
            Some((a, b)) => {
                let lit = text[a..b].replace('_', "");
                match lit.parse::<f64>() {
                    Ok(x) => format!(
                        "{}{}{}",
                        &text[..a],
                        toml_float(x * 10f64.powi(*k)),
                        &text[b..]
                    ),
                    Err(_) => text.into(),
                }
            }
            None => text.into(),
        },
        Mutation::ReplaceString(i, s) => match pick(&string_spans(text), i) {
            Some((a, b)) => format!("{}{}{}", &text[..a], s, &text[b..]),
            None => text.into(),
        },
        Mutation::InsertKey(i, key, val) => {
            let mut at = header_lines(&lines);
            at.push(usize::MAX); // the top level
            let h = pick(&at, i).unwrap_or(usize::MAX);
            let pos = if h == usize::MAX { 0 } else { h + 1 };
            let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            v.insert(pos.min(v.len()), format!("{key} = {val}"));
            join(v)
        }
        Mutation::DuplicateTable(i) => {
            let hs = header_lines(&lines);
            let Some(k) = pick(&hs, i) else {
                return text.into();
            };
            let end = hs.iter().copied().find(|&e| e > k).unwrap_or(lines.len());
            let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            v.extend(lines[k..end].iter().map(|s| s.to_string()));
            join(v)
        }
        Mutation::Truncate(i) => {
            let mut n = i.index(text.len() + 1);
            while !text.is_char_boundary(n) {
                n -= 1;
            }
            text[..n].into()
        }
        Mutation::SwapKind(i, word) => {
            let spans: Vec<(usize, usize)> = string_spans(text)
                .into_iter()
                .filter(|&(a, _)| {
                    text[..a]
                        .trim_end_matches('"')
                        .trim_end()
                        .ends_with("kind =")
                })
                .collect();
            match pick(&spans, i) {
                Some((a, b)) => format!("{}{}{}", &text[..a], word, &text[b..]),
                None => text.into(),
            }
        }
        Mutation::GarbageLine(i, g) => {
            let k = i.index(lines.len() + 1);
            let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            v.insert(k, g.clone());
            join(v)
        }
        Mutation::HostileDxName(name, val) => {
            text.replacen("dx = { ", &format!("dx = {{ \"{name}\" = {val}, "), 1)
        }
    }
}

/// A rejection is one non-empty line; an `Invalid` names a key of the schema, a `Parse`
/// gives the line.
fn check_case_error(e: &CaseError, text: &str) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(
        !msg.contains('\n') && !msg.contains('\r') && !msg.trim().is_empty(),
        "not one line: {msg:?}\n--- text ---\n{text}"
    );
    match e {
        CaseError::Invalid { key, .. } => {
            let head = key.split(['.', '[']).next().unwrap_or("");
            prop_assert!(
                TOP_KEYS.contains(&head),
                "key `{key}` not in the schema: {msg}\n--- text ---\n{text}"
            );
        }
        CaseError::Parse { message, .. } => {
            prop_assert!(
                message.contains("line "),
                "parse error without a line: {msg}\n--- text ---\n{text}"
            );
        }
        CaseError::Io { .. } => prop_assert!(false, "I/O error from text: {msg}"),
    }
    Ok(())
}

fn check_case_text(text: &str) -> Result<(), TestCaseError> {
    let case = match Case::from_toml(text, "fuzz.toml") {
        Err(e) => return check_case_error(&e, text),
        Ok(c) => c,
    };
    for (name, &dx) in &case.resolution.dx {
        let n = case.lattice_points(dx);
        prop_assert!(n <= MAX_LATTICE_POINTS, "accepted {name}: {n} points");
    }
    // the resolved case (written next to the results) reads back as the same case
    let resolved = case.resolved_toml();
    match Case::from_toml(&resolved, "resolved.toml") {
        Ok(again) => prop_assert_eq!(format!("{again:?}"), format!("{case:?}")),
        Err(e) => prop_assert!(
            false,
            "resolved case rejected: {e}\n--- text ---\n{text}\n--- resolved ---\n{resolved}"
        ),
    }
    let (_, dx) = case
        .dx(None)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    if case.lattice_points(dx) > BUILD_LIMIT {
        return Ok(());
    }
    match case.build(None, 1) {
        Ok(b) => prop_assert!(!b.particles.x.is_empty(), "built no particle"),
        Err(e) => check_case_error(&e, text)?,
    }
    Ok(())
}

fn mutated_case() -> impl Strategy<Value = String> {
    (0..CASES.len(), prop::collection::vec(mutation(), 1..=3))
        .prop_map(|(c, ms)| ms.iter().fold(CASES[c].1.to_string(), |t, m| apply(&t, m)))
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Hostile case files: no panic, one-line rejections naming the key, cheap accepted builds.
    #[test]
    fn mutated_cases_are_rejected_in_one_line_or_build(text in mutated_case()) {
        check_case_text(&text)?;
    }

    /// Hostile material libraries: no panic, one-line rejections; accepted materials are
    /// valid and have a finite positive wave speed.
    #[test]
    fn mutated_material_libraries_are_rejected_in_one_line(
        ms in prop::collection::vec(mutation(), 1..=3)
    ) {
        let text = ms.iter().fold(LIBRARY.to_string(), |t, m| apply(&t, m));
        match MaterialLibrary::from_toml_str(&text, "fuzz") {
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(
                    !msg.contains('\n') && !msg.contains('\r') && !msg.trim().is_empty(),
                    "not one line: {msg:?}\n--- text ---\n{text}"
                );
            }
            Ok(lib) => {
                for m in lib.iter() {
                    prop_assert!(m.validate().is_ok());
                    let c = m.longitudinal_speed();
                    prop_assert!(c.is_finite() && c > 0.0, "{}: c_L = {c}\n{text}", m.name);
                }
            }
        }
    }
}

/// The shipped texts themselves pass every property (the mutations start from valid files).
#[test]
fn shipped_texts_pass() {
    for (name, text) in CASES {
        check_case_text(text).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    assert!(MaterialLibrary::from_toml_str(LIBRARY, "library").is_ok());
}

/// Regression: a spacing that would generate an absurd number of particles (a fine dx, an
/// annulus with 2^32 - 1 layers) used to be accepted and make `build` run out of memory or
/// hang; a shape with an infinite or 1e300 extent or position overflowed the builder's lattice
/// indices (a panic in a debug build). All are rejected naming the resolution.
#[test]
fn absurd_lattices_are_rejected_naming_the_resolution() {
    let clean = CASES[1].1;
    let dam = CASES[2].1;
    let cases = [
        (
            clean.replace("coarse = 4.75e-6", "coarse = 1e-300"),
            "resolution.dx.coarse",
        ),
        (
            clean.replace("fine = 1.1875e-6", "fine = 1e-9"),
            "resolution.dx.fine",
        ),
        (
            clean.replace("layers = \"auto\"", "layers = 4294967295"),
            "resolution.dx.coarse",
        ),
        (
            dam.replace("max = [1.0, 2.0]", "max = [1.0, inf]"),
            "resolution.dx.coarse",
        ),
        (
            dam.replace("max = [4.08, 0.0]", "max = [1e300, 0.0]"),
            "resolution.dx.coarse",
        ),
        (
            clean.replace(
                "kind = \"wall\"\nshape = { type = \"annulus\", center = [0.0, 0.0]",
                "kind = \"wall\"\nshape = { type = \"annulus\", center = [0.0, 1e300]",
            ),
            "resolution.dx.coarse",
        ),
    ];
    for (text, key) in cases {
        assert_ne!(text, clean);
        let err = Case::from_toml(&text, "t").expect_err(key).to_string();
        assert!(
            err.contains(&format!("`{key}`"))
                && err.contains("lattice points")
                && !err.contains('\n'),
            "{err}"
        );
    }
    // the shipped cases are far below the limit at every resolution
    for (name, text) in CASES {
        let case = Case::from_toml(text, name).unwrap();
        for (res, &dx) in &case.resolution.dx {
            let n = case.lattice_points(dx);
            assert!(n > 0.0 && n < 0.1 * MAX_LATTICE_POINTS, "{name} {res}: {n}");
        }
    }
}

/// Regression: a carriage return in the source line echoed by the TOML parser, or a newline
/// in a quoted key or string named by a message, used to split the message over lines; control
/// characters are now escaped.
#[test]
fn control_characters_in_the_file_stay_escaped_in_one_line() {
    let clean = CASES[1].1;
    let ind = CASES[3].1;
    let texts = [
        format!("A\r\u{a1}\n{clean}"),
        clean.replace("dx = { ", "dx = { \"a\\nb\" = 0.0, "),
        clean.replace("default = \"coarse\"", "default = \"x\\ry\""),
        ind.replace("material = \"a2205\"", "material = \"a\\nb\""),
    ];
    for text in &texts {
        let err = Case::from_toml(text, "t")
            .expect_err("rejected")
            .to_string();
        assert!(!err.contains('\n') && !err.contains('\r'), "{err:?}");
        assert!(err.contains("\\r") || err.contains("\\n"), "{err:?}");
    }
    let libs = [
        format!("A\r\u{a1}\n{LIBRARY}"),
        LIBRARY
            .replace("[material.steel]", "[material.\"st\\neel\"]")
            .replace("density = 7800.0", "density = -1.0"),
    ];
    for text in &libs {
        let err = MaterialLibrary::from_toml_str(text, "lib")
            .expect_err("rejected")
            .to_string();
        assert!(!err.contains('\n') && !err.contains('\r'), "{err:?}");
    }
    // an accepted odd name is listed escaped when another name is not found
    let lib = MaterialLibrary::from_toml_str(
        &LIBRARY.replace("[material.steel]", "[material.\"st\\neel\"]"),
        "lib",
    )
    .unwrap();
    let err = lib.get("x\ny").unwrap_err().to_string();
    assert!(!err.contains('\n'), "{err:?}");
}

/// Outcome counts of the case property (by hand: `cargo test --release --test case_fuzz --
/// --ignored --nocapture`; PROPTEST_CASES sets the count): how many mutated texts fail to
/// parse, are rejected by the validator, are accepted and built, or are accepted but too large
/// to build here.
#[test]
#[ignore]
fn outcome_counts() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::new(ProptestConfig::default());
    let strategy = mutated_case();
    let mut counts = std::collections::BTreeMap::<&str, usize>::new();
    for _ in 0..runner.config().cases {
        let text = strategy.new_tree(&mut runner).unwrap().current();
        let outcome = match Case::from_toml(&text, "fuzz.toml") {
            Err(CaseError::Parse { .. }) => "parse error",
            Err(_) => "invalid",
            Ok(case) => {
                let (_, dx) = case.dx(None).unwrap();
                if case.lattice_points(dx) > BUILD_LIMIT {
                    "accepted, not built (large)"
                } else if case.build(None, 1).is_ok() {
                    "accepted, built"
                } else {
                    "accepted, build error"
                }
            }
        };
        *counts.entry(outcome).or_default() += 1;
    }
    println!("{counts:?}");
}

/// Regression (found by the material property at 100 000 cases): a density of 1e-300 (or a
/// modulus near f64::MAX) was accepted with an infinite wave speed c_L (a zero time step in a
/// run); it is rejected naming density and young.
#[test]
fn infinite_or_zero_wave_speed_is_rejected() {
    for (from, to) in [
        ("density = 8960.0", "density = 1e-300"),
        ("young = 124.0e9", "young = 1.7976931348623157e308"),
        ("young = 124.0e9", "young = 5e-324"),
    ] {
        let text = LIBRARY.replace(from, to);
        assert_ne!(text, LIBRARY);
        let err = MaterialLibrary::from_toml_str(&text, "lib")
            .expect_err(to)
            .to_string();
        assert!(
            err.contains("copper") && err.contains("density") && err.contains("c_L"),
            "{err}"
        );
    }
}
