//! Options are checked before NLopt runs: unknown native names and bad
//! values are `Err(SolveError::Options)`; valid native options take effect.
mod common;

use common::{Callback, Hs071};
use nlp::{NativeValue, Options, SolveError, Solver, StatusKind};

#[test]
fn an_unknown_native_option_is_rejected_before_solving() {
    let mut options = Options::default();
    options.set_native("nlopt", "algorithm", NativeValue::Str("LD_MMA".into()));
    let problem = Hs071::new();
    match nlopt::Slsqp.solve(&problem, &options) {
        Err(SolveError::Options(e)) => {
            assert_eq!(e.name, "algorithm");
            assert!(
                e.reason.contains("not an option of the NLopt backend"),
                "{}",
                e.reason
            );
        }
        other => panic!("expected an options error, got {other:?}"),
    }
    assert_eq!(
        problem.calls(Callback::Objective),
        0,
        "nothing was evaluated"
    );
}

#[test]
fn a_bad_native_value_and_a_bad_common_setting_are_rejected() {
    let mut options = Options::default();
    options.set_native("nlopt", "maxeval", NativeValue::Str("many".into()));
    assert!(matches!(
        nlopt::Slsqp.solve(&Hs071::new(), &options),
        Err(SolveError::Options(e)) if e.name == "maxeval"
    ));
    let bad = Options {
        constraint_tolerance: Some(-1.0),
        ..Options::default()
    };
    assert!(matches!(
        nlopt::Slsqp.solve(&Hs071::new(), &bad),
        Err(SolveError::Options(e)) if e.name == "constraint_tolerance"
    ));
}

#[test]
fn native_options_take_effect_and_other_backends_are_ignored() {
    let mut options = Options::default();
    options.set_native("nlopt", "maxeval", NativeValue::Int(3));
    options.set_native("nlopt", "xtol_abs", NativeValue::Num(1e-12));
    options.set_native("nlopt", "ftol_abs", NativeValue::Num(1e-14));
    options.set_native("nlopt", "vector_storage", NativeValue::Int(5));
    options.set_native("ipopt", "mu_strategy", NativeValue::Str("adaptive".into()));
    let s = nlopt::Slsqp.solve(&Hs071::new(), &options).unwrap();
    assert_eq!(s.status.kind, StatusKind::IterationLimit, "{:?}", s.status);
    assert_eq!(s.iterations, 3);
}
