//! An inconsistent problem is an `Err(SolveError::Problem)` before Ipopt runs.
mod common;

use common::Hs071;
use nlp::{EvalError, Nlp, Options, SolveError, Solver};

/// HS071 with one thing broken.
struct Broken {
    inner: Hs071,
    defect: Defect,
}

#[derive(Clone, Copy)]
enum Defect {
    CrossedBounds,
    NanStart,
    JacobianOutOfRange,
    UpperTriangleHessian,
}

impl Nlp for Broken {
    fn n_vars(&self) -> usize {
        4
    }
    fn n_constraints(&self) -> usize {
        2
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.inner.variable_bounds(l, u);
        if let Defect::CrossedBounds = self.defect {
            l[2] = 6.0;
        }
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.inner.constraint_bounds(l, u)
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x);
        if let Defect::NanStart = self.defect {
            x[3] = f64::NAN;
        }
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        self.inner.objective(x)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.inner.gradient(x, g)
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.inner.constraints(x, g)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = self.inner.jacobian_structure();
        if let Defect::JacobianOutOfRange = self.defect {
            s[7] = (2, 3);
        }
        s
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        self.inner.jacobian_values(x, v)
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = self.inner.hessian_structure();
        if let Defect::UpperTriangleHessian = self.defect {
            s[1] = (0, 1);
        }
        s
    }
    fn hessian_values(&self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        self.inner.hessian_values(x, s, l, v)
    }
}

#[test]
fn inconsistent_problems_are_rejected_with_a_clear_message() {
    for (defect, expected) in [
        (Defect::CrossedBounds, "variable bound 2: lower 6 > upper 5"),
        (Defect::NanStart, "initial point x[3] = NaN is not finite"),
        (
            Defect::JacobianOutOfRange,
            "Jacobian structure entry 7 = (2, 3) is outside the 2 x 4 matrix",
        ),
        (
            Defect::UpperTriangleHessian,
            "Hessian structure entry 1 = (0, 1) is not in the lower triangle",
        ),
    ] {
        let problem = Broken {
            inner: Hs071::new(),
            defect,
        };
        match ipopt::Ipopt.solve(&problem, &Options::default()) {
            Err(SolveError::Problem(msg)) => assert!(msg.contains(expected), "{msg}"),
            other => panic!("expected a problem error ({expected}), got {other:?}"),
        }
        assert_eq!(problem.inner.calls(common::Callback::Objective), 0);
    }
}
