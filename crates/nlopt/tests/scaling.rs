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
    let (s, seen) = solve("variables");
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
    options.set_native("nlopt", "scaling", NativeValue::Str("gradient".into()));
    let e = nlopt::Slsqp
        .solve(&Stretched(Hs071::new()), &options)
        .unwrap_err();
    assert!(
        format!("{e}").contains("none, functions or variables"),
        "{e}"
    );
}

/// min ½·1e-4·(x₀ − 300)² + ½(x₁ − 1)² over x₀ ∈ [0, 1000], with
/// x₀ + x₁ ≥ 0: x₀'s curvature 1e-4 stretches it by 128 (the power of two
/// nearest 1/√1e-4), x₁'s is 1 and stays.
struct Flat;

impl Nlp for Flat {
    fn n_vars(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.copy_from_slice(&[0.0, f64::NEG_INFINITY]);
        up.copy_from_slice(&[1000.0, f64::INFINITY]);
    }
    fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo[0] = 0.0;
        up[0] = f64::INFINITY;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[0.0, 0.0]);
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(0.5e-4 * (x[0] - 300.0).powi(2) + 0.5 * (x[1] - 1.0).powi(2))
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g.copy_from_slice(&[1e-4 * (x[0] - 300.0), x[1] - 1.0]);
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0] + x[1];
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn jacobian_values(&self, _x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        v.fill(1.0);
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 1)]
    }
    fn hessian_values(
        &self,
        _x: &[f64],
        sigma: f64,
        _lambda: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        v.copy_from_slice(&[sigma * 1e-4, sigma]);
        Ok(())
    }
}

#[test]
fn a_stretched_variable_reaches_the_same_optimum_in_its_own_units() {
    for scaling in ["functions", "variables"] {
        let mut options = Options::default();
        options.set_native("nlopt", "scaling", NativeValue::Str(scaling.into()));
        let mut seen = Vec::new();
        let mut observer = |info: &IterInfo| {
            seen.push(*info);
            ControlFlow::Continue(())
        };
        let s = nlopt::Slsqp
            .solve_observed(&Flat, &options, &mut observer)
            .unwrap();
        assert_eq!(
            s.status.kind,
            StatusKind::Solved,
            "{scaling}: {:?}",
            s.status
        );
        assert!(
            (s.x[0] - 300.0).abs() < 1e-5 && (s.x[1] - 1.0).abs() < 1e-7,
            "{scaling}: {:?}",
            s.x
        );
        assert!(s.objective < 1e-12, "{scaling}: {}", s.objective);
        // The observer sees x in its own units: the start's objective.
        assert_eq!(seen[0].objective, 0.5e-4 * 300.0 * 300.0 + 0.5);
    }
}
