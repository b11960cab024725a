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
