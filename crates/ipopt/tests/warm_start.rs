//! Warm-starting from an earlier solution's multipliers.
mod common;

use common::{assert_hs071_optimum, Hs071};
use nlp::{NativeValue, NoObserver, Options, SolveError, Solver, StatusKind};

/// HS071 started at its optimum, so the multipliers are the only thing left to warm.
struct StartAtOptimum(Hs071);

impl nlp::Nlp for StartAtOptimum {
    fn n_vars(&self) -> usize {
        self.0.n_vars()
    }
    fn n_constraints(&self) -> usize {
        self.0.n_constraints()
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.0.variable_bounds(l, u)
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.0.constraint_bounds(l, u)
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&common::X_STAR)
    }
    fn objective(&self, x: &[f64]) -> Result<f64, nlp::EvalError> {
        self.0.objective(x)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), nlp::EvalError> {
        self.0.gradient(x, g)
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), nlp::EvalError> {
        self.0.constraints(x, g)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.0.jacobian_structure()
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), nlp::EvalError> {
        self.0.jacobian_values(x, v)
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.0.hessian_structure()
    }
    fn hessian_values(
        &self,
        x: &[f64],
        s: f64,
        l: &[f64],
        v: &mut [f64],
    ) -> Result<(), nlp::EvalError> {
        self.0.hessian_values(x, s, l, v)
    }
}

#[test]
fn a_warm_start_at_the_optimum_converges_faster() {
    let cold = ipopt::Ipopt
        .solve(&Hs071::new(), &Options::default())
        .unwrap();
    assert_eq!(cold.status.kind, StatusKind::Solved);
    let warm_start = ipopt::WarmStart::from_solution(&cold);
    let mut options = Options::default();
    options.set_native("ipopt", "warm_start_bound_push", NativeValue::Num(1e-9));
    options.set_native(
        "ipopt",
        "warm_start_mult_bound_push",
        NativeValue::Num(1e-9),
    );
    options.set_native("ipopt", "mu_init", NativeValue::Num(1e-9));
    let problem = StartAtOptimum(Hs071::new());
    let warm = ipopt::Ipopt
        .solve_with_multipliers(&problem, &options, &mut NoObserver, Some(&warm_start))
        .unwrap();
    assert_eq!(warm.status.kind, StatusKind::Solved, "{:?}", warm.status);
    assert_hs071_optimum(&warm.x, warm.objective, 1e-6);
    assert!(
        warm.iterations < cold.iterations,
        "warm {} vs cold {}",
        warm.iterations,
        cold.iterations
    );
}

#[test]
fn a_warm_start_of_the_wrong_size_is_a_problem_error() {
    let bad = ipopt::WarmStart {
        lambda: vec![0.0; 3],
        z_lower: vec![0.0; 4],
        z_upper: vec![0.0; 4],
    };
    match ipopt::Ipopt.solve_with_multipliers(
        &Hs071::new(),
        &Options::default(),
        &mut NoObserver,
        Some(&bad),
    ) {
        Err(SolveError::Problem(msg)) => assert!(msg.contains("lambda has length 3"), "{msg}"),
        other => panic!("expected a problem error, got {other:?}"),
    }
}
