//! A panic inside a callback ends the solve cleanly: no abort, an
//! EvaluationError status carrying the panic message.
mod common;

use common::{quiet_planted_panics, Callback, Failure, Hs071, PLANTED};
use nlp::{Options, Solver, StatusKind};

#[test]
fn a_panic_in_the_constraints_on_the_third_call_is_an_evaluation_error() {
    quiet_planted_panics();
    let problem = Hs071::failing(Callback::Constraints, 3, Failure::Panic);
    let s = nlopt::Slsqp.solve(&problem, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::EvaluationError, "{:?}", s.status);
    assert_eq!(
        s.status.message,
        format!("constraints panicked: {PLANTED}: Constraints call 3")
    );
    assert_eq!(
        (s.status.raw_code, s.status.raw_name.as_str()),
        (-5, "NLOPT_FORCED_STOP")
    );
    // The model is not asked again after the failure, except once more by
    // `max_violation` at the final point.
    assert_eq!(problem.calls(Callback::Constraints), 4);
    assert!(s.ensure_success().is_err());
}

#[test]
fn a_panic_in_every_callback_kind_is_caught() {
    quiet_planted_panics();
    for (callback, what) in [
        (Callback::Objective, "objective"),
        (Callback::Gradient, "gradient"),
        (Callback::Constraints, "constraints"),
        (Callback::Jacobian, "Jacobian"),
    ] {
        let problem = Hs071::failing(callback, 2, Failure::Panic);
        let s = nlopt::Slsqp.solve(&problem, &Options::default()).unwrap();
        assert_eq!(
            s.status.kind,
            StatusKind::EvaluationError,
            "{callback:?}: {:?}",
            s.status
        );
        assert_eq!(
            s.status.message,
            format!("{what} panicked: {PLANTED}: {callback:?} call 2")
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
    let s = nlopt::Slsqp
        .solve_observed(&Hs071::new(), &Options::default(), &mut observer)
        .unwrap();
    assert_eq!(s.status.kind, StatusKind::EvaluationError);
    assert_eq!(
        s.status.message,
        format!("observer panicked: {PLANTED} in the observer")
    );
    assert_eq!(s.iterations, 2);
}
