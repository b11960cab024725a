//! Inconsistent or oversized problems are `Err(SolveError::Problem)` before
//! NLopt runs; a time limit is an Ok solution with its status.
use std::time::Duration;

use nlp::{EvalError, Nlp, Options, SolveError, Solver, StatusKind};

/// minimise Σ (x_i − 1)² with optional defects and a slow objective.
#[derive(Default)]
struct Sum {
    n: usize,
    bad_bounds: bool,
    nan_start: bool,
    jacobian_outside: bool,
    sleep: Option<Duration>,
}

impl Nlp for Sum {
    fn n_vars(&self) -> usize {
        self.n
    }
    fn n_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.fill(-10.0);
        up.fill(10.0);
        if self.bad_bounds {
            (lo[0], up[0]) = (1.0, 0.0);
        }
    }
    fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        (lo[0], up[0]) = (f64::NEG_INFINITY, 1.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(0.0);
        if self.nan_start {
            x[0] = f64::NAN;
        }
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        if let Some(d) = self.sleep {
            std::thread::sleep(d);
        }
        Ok(x.iter().map(|v| (v - 1.0).powi(2)).sum())
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        for (gi, v) in g.iter_mut().zip(x) {
            *gi = 2.0 * (v - 1.0);
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x.iter().sum();
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s: Vec<(usize, usize)> = (0..self.n).map(|c| (0, c)).collect();
        if self.jacobian_outside {
            s.push((1, 0));
        }
        s
    }
    fn jacobian_values(&self, _x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        v.fill(1.0);
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![]
    }
    fn hessian_values(
        &self,
        _x: &[f64],
        _s: f64,
        _l: &[f64],
        _v: &mut [f64],
    ) -> Result<(), EvalError> {
        Ok(())
    }
}

fn problem_message(p: &Sum) -> String {
    match nlopt::Slsqp.solve(p, &Options::default()) {
        Err(SolveError::Problem(msg)) => msg,
        other => panic!("expected a problem error, got {other:?}"),
    }
}

#[test]
fn defects_are_named_before_solving() {
    let sum = |f: fn(&mut Sum)| {
        let mut s = Sum {
            n: 3,
            ..Sum::default()
        };
        f(&mut s);
        s
    };
    assert!(problem_message(&sum(|s| s.bad_bounds = true)).contains("lower 1 > upper 0"));
    assert!(problem_message(&sum(|s| s.nan_start = true)).contains("x[0]"));
    assert!(problem_message(&sum(|s| s.jacobian_outside = true)).contains("(1, 0)"));
}

#[test]
fn a_problem_too_big_for_dense_slsqp_is_refused_with_the_estimate() {
    let msg = problem_message(&Sum {
        n: 40_000,
        ..Sum::default()
    });
    assert!(msg.contains("40000 free variables"), "{msg}");
    assert!(msg.contains("sparse backend"), "{msg}");
    let (bytes, seconds) = nlopt::estimate(40_000, 1);
    assert!(bytes > nlopt::MAX_BYTES && seconds > 1.0);
}

#[test]
fn a_time_limit_is_an_ok_solution_with_its_status() {
    let options = Options {
        max_wall_time: Some(0.05),
        ..Options::default()
    };
    let p = Sum {
        n: 4,
        sleep: Some(Duration::from_millis(20)),
        ..Sum::default()
    };
    let s = nlopt::Slsqp.solve(&p, &options).unwrap();
    assert_eq!(s.status.kind, StatusKind::TimeLimit, "{:?}", s.status);
    assert_eq!(
        (s.status.raw_code, s.status.raw_name.as_str()),
        (6, "NLOPT_MAXTIME_REACHED")
    );
    assert!(s.iterations <= 4, "{} evaluations", s.iterations);
    assert!(s.callback_time >= 0.04 && s.wall_time >= s.callback_time);
}
