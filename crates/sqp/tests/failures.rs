//! A panic inside a callback or the observer ends the SQP's solve cleanly:
//! no unwinding into the caller, an EvaluationError status carrying the
//! message. (An `Err` or a NaN at a trial point of the line search only
//! rejects that point: the model may be undefined there.)

use nlp::testing::{quiet_planted_panics, Callback, Failure, Hs071, PLANTED};
use nlp::{Options, Solver, StatusKind};

#[test]
fn a_panic_in_every_callback_kind_is_an_evaluation_error() {
    quiet_planted_panics();
    for callback in [
        Callback::Objective,
        Callback::Gradient,
        Callback::Constraints,
        Callback::Jacobian,
        Callback::Hessian,
    ] {
        let problem = Hs071::failing(callback, 2, Failure::Panic);
        let s = sqp::Sqp.solve(&problem, &Options::default()).unwrap();
        assert_eq!(
            s.status.kind,
            StatusKind::EvaluationError,
            "{callback:?}: {:?}",
            s.status
        );
        assert!(
            s.status
                .message
                .contains(&format!("panicked: {PLANTED}: {callback:?} call 2")),
            "{callback:?}: {}",
            s.status.message
        );
    }
}

#[test]
fn a_panicking_observer_is_caught_too() {
    quiet_planted_panics();
    let mut observer = |info: &nlp::IterInfo| {
        if info.iteration == 2 {
            panic!("{PLANTED} in the observer");
        }
        std::ops::ControlFlow::Continue(())
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        sqp::Sqp.solve_observed(&Hs071::new(), &Options::default(), &mut observer)
    }));
    let s = result
        .expect("the observer's panic reached the caller")
        .unwrap();
    assert_eq!(s.status.kind, StatusKind::EvaluationError, "{:?}", s.status);
    assert!(
        s.status.message.contains("observer"),
        "{}",
        s.status.message
    );
}

#[test]
fn an_error_at_a_trial_point_rejects_the_point_and_the_solve_goes_on() {
    // The objective fails on its second call, the first trial point.
    let problem = Hs071::failing(Callback::Objective, 2, Failure::Err);
    let s = sqp::Sqp.solve(&problem, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert!((s.objective - nlp::testing::F_STAR).abs() < 1e-6);
    // At the start it cannot be: an evaluation error.
    let problem = Hs071::failing(Callback::Objective, 1, Failure::Err);
    let s = sqp::Sqp.solve(&problem, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::EvaluationError, "{:?}", s.status);
}
