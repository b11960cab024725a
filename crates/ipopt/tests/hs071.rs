//! HS071 solved with the exact Hessian reaches Ipopt's published optimum.
mod common;

use common::{assert_hs071_optimum, Hs071};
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
    let s = ipopt::Ipopt.solve(&problem, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert_eq!(
        (s.status.raw_code, s.status.raw_name.as_str()),
        (0, "Solve_Succeeded")
    );
    assert_eq!(s.status.message, "EXIT: Optimal Solution Found.");
    assert_eq!(s.backend, "ipopt");
    assert_hs071_optimum(&s.x, s.objective, 1e-6);
    // Ipopt's hs071 example prints these multipliers (L = f + λᵀg).
    assert!(
        (s.lambda[0] - (-0.552_293_7)).abs() < 1e-5,
        "lambda = {:?}",
        s.lambda
    );
    assert!(
        (s.lambda[1] - 0.161_468_6).abs() < 1e-5,
        "lambda = {:?}",
        s.lambda
    );
    assert!(
        (s.z_lower[0] - 1.087_871).abs() < 1e-5,
        "z_lower = {:?}",
        s.z_lower
    );
    assert!(
        s.z_upper.iter().all(|z| z.abs() < 1e-6),
        "z_upper = {:?}",
        s.z_upper
    );
    // Ipopt relaxes bounds by bound_relax_factor = 1e-8 (relative, here of
    // g1 >= 25) and we keep its certified point (honor_original_bounds = no).
    assert!(s.max_violation < 1e-6, "max violation {}", s.max_violation);
    assert!(
        (5..50).contains(&s.iterations),
        "{} iterations",
        s.iterations
    );
    assert!(s.wall_time > 0.0 && s.callback_time > 0.0 && s.callback_time <= s.wall_time);
    assert!(s.clone().ensure_success().is_ok());
}

#[test]
fn the_backend_describes_itself() {
    let ipopt = ipopt::Ipopt;
    assert_eq!(ipopt.name(), "ipopt");
    let versions = ipopt::versions();
    assert!(
        versions.starts_with("Ipopt 3.11") && versions.contains(", MUMPS "),
        "{versions}"
    );
    assert_eq!(ipopt.availability(), Availability::Available { versions });
    let caps = ipopt.capabilities();
    assert!(caps.sparse && caps.exact_hessian && !caps.thread_safe);
    assert_eq!(caps.max_vars, None);
}

#[test]
fn an_iteration_limit_is_an_ok_solution_with_its_status() {
    let options = Options {
        max_iterations: Some(2),
        ..Options::default()
    };
    let s = ipopt::Ipopt.solve(&Hs071::new(), &options).unwrap();
    assert_eq!(s.status.kind, StatusKind::IterationLimit);
    assert_eq!(
        (s.status.raw_code, s.status.raw_name.as_str()),
        (-1, "Maximum_Iterations_Exceeded")
    );
    assert_eq!(s.iterations, 2);
    assert!(s.ensure_success().is_err());
}
