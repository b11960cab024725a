//! Problems that cannot be solved are refused before solving, with the
//! reason: each case is one edit of the shipped sagittal arm, posed as
//! `optcon check` and every solve pose it.

use optcon::{transcribe, GridOverride};
use std::path::Path;
use tfe::Criterion;

fn arm() -> String {
    std::fs::read_to_string(optcon::resolve_model("arm_sagittal")).unwrap()
}

fn pose(text: &str, grid: GridOverride) -> Result<(), String> {
    let m = mechanics::parse(Path::new("arm.toml"), text).map_err(|e| e.to_string())?;
    transcribe(&m, &m.problem, Criterion::Cc, grid)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

#[test]
fn ill_posed_problems_are_refused_with_the_reason() {
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "a start outside a restriction",
            "q = { elbow = 0.0, shoulder = 0.0 }",
            "q = { elbow = 3.0, shoulder = 0.0 }",
            "boundary value elbow at station 0 = 3 lies outside its restriction",
        ),
        (
            "contradictory conditions",
            "[[problem.condition]]\nat = \"end\"",
            "[[problem.condition]]\nat = \"start\"\nq = { elbow = 1.0 }\n\n[[problem.condition]]\nat = \"end\"",
            "elbow at station 0 is prescribed twice, as 0 and as 1",
        ),
        (
            // With zero end accelerations, 8 conditions beyond the start: 2 × 3 controls cannot meet them.
            "fewer free controls than target conditions",
            "nk = 33\n",
            "nk = 3\n",
            "N_c N_k = 6 free control values cannot meet N_b − 2 N_d = 8 conditions",
        ),
    ];
    let base = arm().replacen(
        "zero_end_accelerations = false",
        "zero_end_accelerations = true",
        1,
    );
    pose(&base, GridOverride::default()).expect("the shipped arm poses");
    for &(kind, from, to, piece) in cases {
        assert!(base.contains(from), "{kind}: the edit does not apply");
        let e = pose(&base.replacen(from, to, 1), GridOverride::default())
            .expect_err(&format!("{kind}: accepted"));
        assert!(e.contains(piece), "{kind}: {e}");
    }
}

#[test]
fn a_grid_beyond_the_machines_memory_is_refused_with_the_estimate() {
    let e = pose(
        &arm(),
        GridOverride {
            nt: Some(1_000_000_000_000),
            nk: Some(1_000_000_000_001),
        },
    )
    .expect_err("a grid of 10^12 intervals");
    assert!(
        e.contains("N_t = 1000000000000 needs about") && e.contains("use a smaller N_t"),
        "{e}"
    );
}

#[test]
fn a_start_that_contradicts_a_point_constraint_is_refused_unless_the_file_allows_it() {
    let gait = std::fs::read_to_string(optcon::resolve_model("gait")).unwrap();
    let m = mechanics::parse(Path::new("gait.toml"), &gait).unwrap();
    assert!(m.problem.allow_inconsistent_start);
    transcribe(&m, &m.problem, Criterion::Ct, GridOverride::default())
        .expect("the thesis' gait, as published, is posed");
    let strict = gait.replacen(
        "allow_inconsistent_start = true",
        "allow_inconsistent_start = false",
        1,
    );
    let m = mechanics::parse(Path::new("gait.toml"), &strict).unwrap();
    let e = transcribe(&m, &m.problem, Criterion::Ct, GridOverride::default())
        .map(|_| ())
        .expect_err("an inconsistent start")
        .to_string();
    assert!(
        e.contains("the prescribed start state moves the toe")
            && e.contains("set allow_inconsistent_start = true"),
        "{e}"
    );
}
