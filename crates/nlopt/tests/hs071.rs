//! HS071 reaches the published optimum; the backend describes itself.
mod common;

use common::{assert_hs071_optimum, Callback, Hs071};
use nlp::{check_derivatives, Availability, CheckOptions, Options, Solver, StatusKind};

#[test]
fn the_fixture_derivatives_are_right() {
    let r = check_derivatives(
        &Hs071::new(),
        &[1.3, 4.1, 3.7, 1.6],
        &[-0.6, 0.2],
        &CheckOptions::default(),
    )
    .unwrap();
    assert!(r.passed(1e-6), "{r}");
}

#[test]
fn hs071_reaches_the_known_optimum() {
    let problem = Hs071::new();
    let s = nlopt::Slsqp.solve(&problem, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert!(
        [
            (1, "NLOPT_SUCCESS"),
            (3, "NLOPT_FTOL_REACHED"),
            (4, "NLOPT_XTOL_REACHED")
        ]
        .contains(&(s.status.raw_code, s.status.raw_name.as_str())),
        "{:?}",
        s.status
    );
    assert!(
        s.status.message.contains("max constraint violation"),
        "{}",
        s.status.message
    );
    assert_eq!(s.backend, "nlopt");
    assert_hs071_optimum(&s.x, s.objective, 1e-6);
    assert!(s.max_violation < 1e-8, "max violation {}", s.max_violation);
    assert_eq!(s.lambda, vec![0.0; 2], "NLopt gives no multipliers");
    assert_eq!((s.z_lower.len(), s.z_upper.len()), (4, 4));
    assert!(s.z_lower.iter().chain(&s.z_upper).all(|&z| z == 0.0));
    assert!(
        (5..200).contains(&s.iterations),
        "{} evaluations",
        s.iterations
    );
    // Every objective evaluation is counted; +1 for the final re-evaluation.
    assert_eq!(problem.calls(Callback::Objective), s.iterations + 1);
    assert_eq!(
        problem.calls(Callback::Hessian),
        1,
        "SLSQP never asks for it; the variables' scaling asks once, at the start"
    );
    assert!(s.wall_time > 0.0 && s.callback_time > 0.0 && s.callback_time <= s.wall_time);
    assert!(s.clone().ensure_success().is_ok());
}

#[test]
fn the_backend_describes_itself() {
    let slsqp = nlopt::Slsqp;
    assert_eq!(slsqp.name(), "nlopt");
    let versions = nlopt::versions();
    assert!(versions.starts_with("NLopt 2.7"), "{versions}");
    assert_eq!(versions, format!("NLopt {}", nlopt_sys::NLOPT_VERSION));
    assert_eq!(slsqp.availability(), Availability::Available { versions });
    let caps = slsqp.capabilities();
    assert!(!caps.sparse && !caps.exact_hessian && caps.thread_safe);
    assert_eq!(caps.max_vars, Some(nlopt::MAX_VARS));
}

#[test]
fn an_evaluation_limit_is_an_ok_solution_with_its_status() {
    let options = Options {
        max_iterations: Some(4),
        ..Options::default()
    };
    let s = nlopt::Slsqp.solve(&Hs071::new(), &options).unwrap();
    assert_eq!(s.status.kind, StatusKind::IterationLimit, "{:?}", s.status);
    assert_eq!(
        (s.status.raw_code, s.status.raw_name.as_str()),
        (5, "NLOPT_MAXEVAL_REACHED")
    );
    assert_eq!(s.iterations, 4);
    assert!(s.ensure_success().is_err());
}

#[test]
fn a_loose_tolerance_stops_earlier() {
    let tight = nlopt::Slsqp
        .solve(&Hs071::new(), &Options::default())
        .unwrap();
    let loose = Options {
        tolerance: Some(1e-3),
        ..Options::default()
    };
    let s = nlopt::Slsqp.solve(&Hs071::new(), &loose).unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert!(
        s.iterations < tight.iterations,
        "{} vs {}",
        s.iterations,
        tight.iterations
    );
    assert_hs071_optimum(&s.x, s.objective, 1e-2);
}
