//! The SQP takes starting multipliers (`Solver::solve_warm`): started at
//! its own solution with that solution's multipliers it has nothing left to
//! do, while the same point with zero multipliers (also taken as given, so
//! the start is the same) is not yet stationary.

mod common;
use common::{model, options};
use nlp::{Multipliers, NoObserver, Solver, StatusKind};
use optcon::{transcribe, GridOverride};
use tfe::Criterion;

#[test]
fn a_solution_with_its_multipliers_is_a_solution_at_once() {
    let m = model("arm_sagittal");
    let mut problem = transcribe(&m, &m.problem, Criterion::Cc, GridOverride::default()).unwrap();
    let o = options();
    let sqp = sqp::Sqp;
    assert!(sqp.capabilities().warm_multipliers);
    let cold = sqp.solve(&problem, &o).unwrap();
    assert_eq!(
        cold.status.kind,
        StatusKind::Solved,
        "{}",
        cold.status.message
    );
    problem.set_initial_point(&cold.x).unwrap();

    let warm = sqp
        .solve_warm(
            &problem,
            &o,
            &mut NoObserver,
            &Multipliers::from_solution(&cold),
        )
        .unwrap();
    assert_eq!(
        warm.status.kind,
        StatusKind::Solved,
        "{}",
        warm.status.message
    );
    assert!(
        warm.iterations <= 1,
        "{} iterations from the solution and its multipliers",
        warm.iterations
    );
    assert!((warm.objective - cold.objective).abs() <= 1e-9 * cold.objective.abs());

    // The same start with zero multipliers: only the multipliers differ.
    let zero = Multipliers {
        lambda: vec![0.0; cold.lambda.len()],
        z_lower: vec![0.0; cold.z_lower.len()],
        z_upper: vec![0.0; cold.z_upper.len()],
    };
    let unweighted = sqp
        .solve_warm(&problem, &o, &mut NoObserver, &zero)
        .unwrap();
    assert!(
        unweighted.iterations > warm.iterations,
        "zero multipliers at the same start: {} iterations, the solution's: {}",
        unweighted.iterations,
        warm.iterations
    );

    // Without multipliers the start is pushed inside the bounds, as cold.
    let primal_only = sqp.solve(&problem, &o).unwrap();
    assert!(
        primal_only.iterations > warm.iterations,
        "no multipliers: {} iterations, the solution's: {}",
        primal_only.iterations,
        warm.iterations
    );

    // Multipliers of the wrong length are ignored, not an error.
    let wrong = Multipliers {
        lambda: vec![1.0; 3],
        ..Multipliers::default()
    };
    let ignored = sqp
        .solve_warm(&problem, &o, &mut NoObserver, &wrong)
        .unwrap();
    assert_eq!(ignored.iterations, primal_only.iterations);
}
