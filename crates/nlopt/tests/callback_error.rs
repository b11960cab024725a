//! An `Err` or a non-finite value from a callback ends the solve with an
//! EvaluationError status naming the callback and the reason.
mod common;

use common::{Callback, Failure, Hs071, PLANTED};
use nlp::{Options, Solver, StatusKind};

#[test]
fn an_err_from_the_jacobian_is_an_evaluation_error() {
    let problem = Hs071::failing(Callback::Jacobian, 3, Failure::Err);
    let s = nlopt::Slsqp.solve(&problem, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::EvaluationError, "{:?}", s.status);
    assert_eq!(
        s.status.message,
        format!("Jacobian failed: {PLANTED}: Jacobian call 3")
    );
    assert_eq!(
        problem.calls(Callback::Jacobian),
        3,
        "no call after the failure"
    );
    let err = s.ensure_success().unwrap_err();
    assert!(matches!(
        err,
        nlp::SolveError::NotConverged {
            kind: StatusKind::EvaluationError,
            ..
        }
    ));
}

#[test]
fn an_err_at_the_starting_point_is_an_evaluation_error() {
    let problem = Hs071::failing(Callback::Objective, 1, Failure::Err);
    let s = nlopt::Slsqp.solve(&problem, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::EvaluationError, "{:?}", s.status);
    assert_eq!(
        s.status.message,
        format!("objective failed: {PLANTED}: Objective call 1")
    );
    assert_eq!(s.iterations, 1);
    assert_eq!(
        problem.calls(Callback::Constraints),
        1,
        "only the final check"
    );
    // The returned point is the starting point, re-evaluated.
    assert_eq!(s.x, vec![1.0, 5.0, 5.0, 1.0]);
    assert_eq!(s.objective, 16.0);
}

#[test]
fn non_finite_values_are_evaluation_errors() {
    for (callback, what) in [
        (
            Callback::Objective,
            "objective returned a non-finite value (NaN) at index 0",
        ),
        (
            Callback::Gradient,
            "gradient returned a non-finite value (NaN) at index 1",
        ),
        (
            Callback::Constraints,
            "constraints returned a non-finite value (inf) at index 1",
        ),
        (
            Callback::Jacobian,
            "Jacobian returned a non-finite value (NaN) at index 5",
        ),
    ] {
        let problem = Hs071::failing(callback, 2, Failure::NaN);
        let s = nlopt::Slsqp.solve(&problem, &Options::default()).unwrap();
        assert_eq!(
            s.status.kind,
            StatusKind::EvaluationError,
            "{callback:?}: {:?}",
            s.status
        );
        assert_eq!(s.status.message, what, "{callback:?}");
    }
}
