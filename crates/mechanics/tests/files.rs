//! Model files: every shipped model loads; errors name file, line and field.

use mechanics::parse;
use std::path::Path;

fn models_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

#[test]
fn every_shipped_model_loads() {
    let mut n = 0;
    for entry in std::fs::read_dir(models_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            mechanics::load(&path).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 1);
}

fn arm_text() -> String {
    std::fs::read_to_string(models_dir().join("arm_sagittal.toml")).unwrap()
}

#[test]
fn the_arm_maps_to_identity_actuation_and_thesis_bounds() {
    let m = mechanics::load(&models_dir().join("arm_sagittal.toml")).unwrap();
    assert_eq!(m.actuation.matrix, vec![1.0, 0.0, 0.0, 1.0]);
    assert_eq!(m.actuation.lower, vec![-3.98, -7.65]);
    assert_eq!(
        m.problem.restrictions[0].upper,
        3.0 * std::f64::consts::PI / 4.0
    );
    assert_eq!(m.problem.variants[0].name, "zero_end_acc");
}

#[test]
fn an_unknown_key_is_an_error_with_its_line() {
    let text = arm_text().replace("mass = 1.1\n", "mass = 1.1\nmas = 2\n");
    let line = text.lines().position(|l| l.starts_with("mas =")).unwrap() + 1;
    let e = parse(Path::new("arm.toml"), &text).unwrap_err();
    assert_eq!(e.line, line, "{e}");
    assert!(e.message.contains("mas"), "{e}");
    assert!(e.to_string().starts_with("arm.toml:"), "{e}");
}

#[test]
fn a_negative_mass_names_the_field() {
    let text = arm_text().replace("mass = 1.1\n", "mass = -1.1\n");
    let e = parse(Path::new("arm.toml"), &text).unwrap_err();
    assert_eq!(e.field, "segment[1].mass", "{e}");
    assert!(e.line > 0);
}

#[test]
fn a_misspelt_coordinate_suggests_the_right_one() {
    let text = arm_text().replace("terms = { elbow = 1.0 }", "terms = { elbw = 1.0 }");
    let e = parse(Path::new("arm.toml"), &text).unwrap_err();
    assert!(e.message.contains("did you mean \"elbow\""), "{e}");
    assert_eq!(e.field, "problem.restriction[0].terms");
}

#[test]
fn bad_grid_sizes_and_bounds_are_refused() {
    let e = parse(
        Path::new("a.toml"),
        &arm_text().replace("nk = 33", "nk = 1"),
    )
    .unwrap_err();
    assert_eq!(e.field, "problem.nk");
    let e = parse(
        Path::new("a.toml"),
        &arm_text().replace("lower = -3.98", "lower = 20"),
    )
    .unwrap_err();
    assert_eq!(e.field, "actuator[0].lower");
    let e = parse(
        Path::new("a.toml"),
        &arm_text().replace("duration = 0.5", "duration = 0"),
    )
    .unwrap_err();
    assert_eq!(e.field, "problem.duration");
    let e = parse(
        Path::new("a.toml"),
        &arm_text().replace("\"3*pi/4\"", "\"3*pie/4\""),
    )
    .unwrap_err();
    assert!(e.field.contains("upper"), "{e}");
}

/// Bad model files, each one edit of the shipped sagittal arm: the field
/// named and a piece of the message expected. Every one must be an error
/// value with a line (0 only where the file as a whole is at fault).
#[test]
fn a_table_of_bad_files_gives_the_expected_errors() {
    let cases: &[(&str, &str, &str, &str, &str)] = &[
        // (kind, text replaced, replacement, field, message piece)
        (
            "unknown key",
            "mass = 1.1\n",
            "mas = 1.1\n",
            "segment[1].mas",
            "did you mean \"mass\"?",
        ),
        (
            "unknown top-level key",
            "title = ",
            "gravty = [0, -9.81]\ntitle = ",
            "gravty",
            "did you mean \"gravity\"?",
        ),
        (
            "missing key",
            "length = 0.32\n",
            "",
            "segment[1].length",
            "needs the key \"length\"",
        ),
        (
            "negative mass",
            "mass = 1.1\n",
            "mass = -1.1\n",
            "segment[1].mass",
            "-1.1",
        ),
        (
            "zero length",
            "length = 0.32",
            "length = 0",
            "segment[1].length",
            "> 0 m",
        ),
        (
            "text for a number",
            "mass = 1.1\n",
            "mass = \"heavy\"\n",
            "segment[1].mass",
            "\"heavy\" is not a number",
        ),
        (
            "bad expression",
            "\"3*pi/4\"",
            "\"3*pie/4\"",
            "problem.restriction[0].upper",
            "3*pie/4",
        ),
        (
            "infinite number",
            "mass = 1.1\n",
            "mass = inf\n",
            "segment[1].mass",
            "finite",
        ),
        ("N_t < 1", "nt = 32", "nt = 0", "problem.nt", ">= 1"),
        ("N_k < 2", "nk = 33", "nk = 1", "problem.nk", ""),
        (
            "T <= 0",
            "duration = 0.5",
            "duration = -1",
            "problem.duration",
            "T > 0",
        ),
        (
            "lower > upper",
            "lower = -3.98",
            "lower = 14",
            "actuator[0].lower",
            "exceeds upper bound",
        ),
        (
            "unknown coordinate",
            "terms = { elbow = 1.0 }",
            "terms = { elbw = 1.0 }",
            "problem.restriction[0].terms",
            "did you mean \"elbow\"",
        ),
        (
            "duplicate name",
            "name = \"forearm\"",
            "name = \"upper_arm\"",
            "segment[1].name",
            "used twice",
        ),
        (
            "unknown criterion",
            "\"qv\"]",
            "\"qx\"]",
            "problem.criteria",
            "did you mean \"qj\"?",
        ),
        (
            "bad station",
            "at = \"end\"",
            "at = \"ende\"",
            "problem.condition[1].at",
            "found \"ende\"",
        ),
        ("syntax", "nt = 32", "nt = [32", "(syntax)", "expected"),
        (
            "a fraction for a count",
            "nk = 33",
            "nk = 33.5",
            "problem.nk",
            "expected an integer",
        ),
        (
            "a count too large",
            "nt = 32",
            "nt = 99999999999999999999",
            "problem.nt",
            "too large",
        ),
        (
            "no criteria",
            "criteria = [\"cc\", \"ct\", \"qj\", \"qa\", \"qv\"]",
            "criteria = []",
            "problem.criteria",
            "at least one",
        ),
        (
            "negative inertia",
            "inertia = \"2.0 * 0.25 * 0.25 / 12\"",
            "inertia = -0.01",
            "segment[0].inertia",
            "< 0",
        ),
    ];
    let base = arm_text();
    for &(kind, from, to, field, piece) in cases {
        assert!(base.contains(from), "{kind}: the edit does not apply");
        let text = base.replacen(from, to, 1);
        let e = match parse(Path::new("arm.toml"), &text) {
            Ok(_) => panic!("{kind}: accepted"),
            Err(e) => e,
        };
        assert_eq!(e.field, field, "{kind}: {e}");
        assert!(e.message.contains(piece), "{kind}: {e}");
        assert!(e.line > 0 && e.column > 0, "{kind}: no position in {e}");
        assert!(e.to_string().starts_with("arm.toml:"), "{kind}: {e}");
    }
}
