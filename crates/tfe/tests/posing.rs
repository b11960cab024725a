//! Problems that cannot be solved are refused before solving, with the reason.

mod common;
use common::{Coupled, DoubleIntegrator};
use tfe::{Criterion, Kind, ProblemBuilder, ProblemError, Restriction};

fn fixed_start(nt: usize, nk: usize) -> ProblemBuilder<Coupled> {
    let mut b = ProblemBuilder::new(Coupled, 1.0, nt, nk).unwrap();
    b.weight(Criterion::Cc, 1.0);
    for i in 0..2 {
        b.fix(0, i, Kind::Value, 0.0)
            .unwrap()
            .fix(0, i, Kind::Rate, 0.0)
            .unwrap();
    }
    b
}

fn message(r: Result<tfe::Transcription<impl tfe::Dynamics>, ProblemError>) -> String {
    match r {
        Ok(_) => panic!("expected a refusal"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn too_few_free_controls_are_refused_with_the_counts() {
    // 2 controls × 2 stations = 4 < 6 conditions beyond the initial state.
    let mut b = fixed_start(8, 2);
    for j in [4, 8] {
        for i in 0..2 {
            b.fix(j, i, Kind::Value, 1.0).unwrap();
        }
    }
    b.fix(8, 0, Kind::Rate, 0.0)
        .unwrap()
        .fix(8, 1, Kind::Rate, 0.0)
        .unwrap();
    let m = message(b.build());
    assert!(
        m.contains("N_c N_k = 4") && m.contains("N_b − 2 N_d = 6"),
        "{m}"
    );
}

#[test]
fn a_missing_initial_state_is_refused() {
    let mut b = ProblemBuilder::new(DoubleIntegrator { mass: 1.0, n: 1 }, 1.0, 4, 5).unwrap();
    b.weight(Criterion::Cc, 1.0);
    b.fix(0, 0, Kind::Value, 0.0).unwrap();
    assert!(message(b.build()).contains("at least 2 N_d = 2"));
}

#[test]
fn bad_sizes_and_bounds_are_refused() {
    assert!(ProblemBuilder::new(Coupled, 0.0, 4, 5).is_err());
    assert!(ProblemBuilder::new(Coupled, 1.0, 0, 5).is_err());
    assert!(ProblemBuilder::new(Coupled, 1.0, 4, 1).is_err());
    let mut b = fixed_start(4, 5);
    assert!(b.control_bounds(&[1.0, 0.0], &[0.0, 1.0]).is_err());
    assert!(b.fix(5, 0, Kind::Value, 0.0).is_err());
    assert!(b
        .restriction(Restriction {
            name: "r".into(),
            terms: vec![(7, 1.0)],
            lower: 0.0,
            upper: 1.0
        })
        .is_err());
}

#[test]
fn boundary_values_outside_a_restriction_are_refused() {
    let mut b = fixed_start(4, 5);
    b.restriction(Restriction {
        name: "q1 >= 0.5".into(),
        terms: vec![(0, 1.0)],
        lower: 0.5,
        upper: 2.0,
    })
    .unwrap();
    let m = message(b.build());
    assert!(m.contains("outside its restriction"), "{m}");
    let mut b = fixed_start(4, 5);
    b.restriction(Restriction {
        name: "q2 - q1 >= 1".into(),
        terms: vec![(1, 1.0), (0, -1.0)],
        lower: 1.0,
        upper: 2.0,
    })
    .unwrap();
    let m = message(b.build());
    assert!(
        m.contains("violated by the prescribed boundary values"),
        "{m}"
    );
}

#[test]
fn contradictory_conditions_are_refused() {
    let mut b = fixed_start(4, 5);
    b.fix(0, 0, Kind::Value, 1.0).unwrap();
    assert!(message(b.build()).contains("prescribed twice"));
}

#[test]
fn a_problem_without_a_criterion_is_refused() {
    let mut b = ProblemBuilder::new(DoubleIntegrator { mass: 1.0, n: 1 }, 1.0, 4, 5).unwrap();
    b.fix(0, 0, Kind::Value, 0.0)
        .unwrap()
        .fix(0, 0, Kind::Rate, 0.0)
        .unwrap();
    assert!(message(b.build()).contains("weights"));
}
