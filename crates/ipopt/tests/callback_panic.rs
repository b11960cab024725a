//! A panic inside a callback ends the solve cleanly: no abort, an
//! EvaluationError status carrying the panic message.
mod common;

use common::{quiet_planted_panics, Callback, Failure, Hs071, PLANTED};
use nlp::{Options, Solver, StatusKind};

#[test]
fn a_panic_in_the_constraints_on_the_third_call_is_an_evaluation_error() {
    quiet_planted_panics();
    let problem = Hs071::failing(Callback::Constraints, 3, Failure::Panic);
    let s = ipopt::Ipopt.solve(&problem, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::EvaluationError, "{:?}", s.status);
    assert!(
        s.status.message.contains("constraints panicked"),
        "{}",
        s.status.message
    );
    assert!(
        s.status
            .message
            .contains(&format!("{PLANTED}: Constraints call 3")),
        "{}",
        s.status.message
    );
    // The model is not asked again after the failure, except once more by
    // `max_violation` at the final point.
    assert_eq!(problem.calls(Callback::Constraints), 4);
    assert!(!s.status.raw_name.is_empty());
}

#[test]
fn a_panic_in_every_callback_kind_is_caught() {
    quiet_planted_panics();
    for callback in [
        Callback::Objective,
        Callback::Gradient,
        Callback::Jacobian,
        Callback::Hessian,
    ] {
        let problem = Hs071::failing(callback, 2, Failure::Panic);
        let s = ipopt::Ipopt.solve(&problem, &Options::default()).unwrap();
        assert_eq!(
            s.status.kind,
            StatusKind::EvaluationError,
            "{callback:?}: {:?}",
            s.status
        );
        assert!(
            s.status.message.contains(PLANTED),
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
    let s = ipopt::Ipopt
        .solve_observed(&Hs071::new(), &Options::default(), &mut observer)
        .unwrap();
    assert_eq!(s.status.kind, StatusKind::EvaluationError);
    assert!(
        s.status.message.starts_with("observer panicked"),
        "{}",
        s.status.message
    );
    assert_eq!(s.iterations, 2);
}
