//! Native options reach Ipopt by name; a name or value Ipopt rejects is an
//! `Err(SolveError::Options)` before solving.
mod common;

use common::Hs071;
use nlp::{NativeValue, Options, SolveError, Solver, StatusKind};

fn with_native(name: &str, value: NativeValue) -> Options {
    let mut options = Options::default();
    options.set_native("ipopt", name, value);
    options
}

fn options_error(options: &Options) -> nlp::OptionsError {
    let problem = Hs071::new();
    match ipopt::Ipopt.solve(&problem, options) {
        Err(SolveError::Options(e)) => {
            assert_eq!(
                problem.calls(common::Callback::Objective),
                0,
                "nothing was evaluated"
            );
            e
        }
        other => panic!("expected an options error, got {other:?}"),
    }
}

#[test]
fn an_unknown_option_name_is_an_options_error() {
    let e = options_error(&with_native(
        "no_such_option",
        NativeValue::Str("yes".into()),
    ));
    assert_eq!(e.name, "no_such_option");
    assert!(e.reason.contains("not an Ipopt option"), "{}", e.reason);
}

#[test]
fn bad_values_are_options_errors() {
    assert_eq!(
        options_error(&with_native(
            "mu_strategy",
            NativeValue::Str("sideways".into())
        ))
        .name,
        "mu_strategy"
    );
    assert_eq!(
        options_error(&with_native("tol", NativeValue::Num(-1.0))).name,
        "tol"
    );
    assert_eq!(
        options_error(&with_native("print_level", NativeValue::Int(99))).name,
        "print_level"
    );
}

#[test]
fn invalid_common_settings_are_options_errors() {
    let e = options_error(&Options {
        constraint_tolerance: Some(f64::NAN),
        ..Options::default()
    });
    assert_eq!(e.name, "constraint_tolerance");
}

#[test]
fn typed_values_are_converted_where_ipopt_needs_it() {
    // `tol = 1` parses as an Int but `tol` is a Number option (and vice versa).
    let mut options = with_native("acceptable_tol", NativeValue::Int(1));
    options.set_native("ipopt", "max_iter", NativeValue::Num(200.0));
    options.set_native("ipopt", "mu_strategy", NativeValue::Str("adaptive".into()));
    let s = ipopt::Ipopt.solve(&Hs071::new(), &options).unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
}
