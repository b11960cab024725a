//! SLSQP sees the objective and the rows scaled by their gradients at the
//! start; everything reported is in the NLP's own units.
mod common;

use std::ops::ControlFlow;

use common::{assert_hs071_optimum, Hs071};
use nlp::{EvalError, IterInfo, NativeValue, Nlp, Options, Solver, StatusKind};

/// HS071 with its objective multiplied by `F` and its rows (and their
/// bounds) by `G`: the same minimiser, gradients of order 1e7 and 1e4.
struct Stretched(Hs071);
const F: f64 = 1e6;
const G: f64 = 1e3;

impl Nlp for Stretched {
    fn n_vars(&self) -> usize {
        self.0.n_vars()
    }
    fn n_constraints(&self) -> usize {
        self.0.n_constraints()
    }
    fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        self.0.variable_bounds(lo, up)
    }
    fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        self.0.constraint_bounds(lo, up);
        lo.iter_mut().chain(up.iter_mut()).for_each(|b| *b *= G);
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.0.initial_point(x)
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(F * self.0.objective(x)?)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.0.gradient(x, g)?;
        g.iter_mut().for_each(|v| *v *= F);
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.0.constraints(x, g)?;
        g.iter_mut().for_each(|v| *v *= G);
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.0.jacobian_structure()
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        self.0.jacobian_values(x, v)?;
        v.iter_mut().for_each(|v| *v *= G);
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.0.hessian_structure()
    }
    fn hessian_values(
        &self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        let lambda: Vec<f64> = lambda.iter().map(|l| l * G).collect();
        self.0.hessian_values(x, sigma * F, &lambda, v)
    }
}

fn solve(scaling: &str) -> (nlp::Solution, Vec<IterInfo>) {
    // HS071's default row tolerance in the stretched rows' units.
    let mut options = Options {
        constraint_tolerance: Some(G * 1e-8),
        tolerance: Some(1e-10),
        ..Options::default()
    };
    options.set_native("nlopt", "scaling", NativeValue::Str(scaling.into()));
    let mut seen = Vec::new();
    let mut observer = |info: &IterInfo| {
        seen.push(*info);
        ControlFlow::Continue(())
    };
    let s = nlopt::Slsqp
        .solve_observed(&Stretched(Hs071::new()), &options, &mut observer)
        .unwrap();
    (s, seen)
}

#[test]
fn a_badly_scaled_problem_is_solved_and_reported_in_its_own_units() {
    let (s, seen) = solve("gradient");
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert_hs071_optimum(&s.x, s.objective / F, 1e-6);
    // The rows' tolerance holds in the NLP's units.
    assert!(
        s.max_violation <= G * 1e-8,
        "max violation {}",
        s.max_violation
    );
    // The observer sees the NLP's objective: F · 16 at the start.
    assert_eq!(seen[0].objective, F * 16.0);
    let last = seen.last().unwrap();
    assert!(
        (last.objective - s.objective).abs() <= 1e-9 * s.objective,
        "{} against {}",
        last.objective,
        s.objective
    );
}

#[test]
fn scaling_can_be_turned_off_and_a_bad_value_is_refused() {
    // Unscaled, NLopt 2.7's SLSQP stops at its first evaluation
    // (NLOPT_ROUNDOFF_LIMITED, the start's violation of 1.2e4 left), in
    // the same units as the scaled solve reports.
    let (s, seen) = solve("none");
    assert_eq!(seen[0].objective, F * 16.0);
    assert_ne!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert_eq!(s.objective, F * 16.0);
    let mut options = Options::default();
    options.set_native("nlopt", "scaling", NativeValue::Str("equilibrate".into()));
    let e = nlopt::Slsqp
        .solve(&Stretched(Hs071::new()), &options)
        .unwrap_err();
    assert!(format!("{e}").contains("gradient or none"), "{e}");
}
