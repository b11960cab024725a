//! A problem without a minimum (unbounded below) ends with a failure
//! status on every backend, never a success; Ipopt and the SQP name it
//! diverging.

mod common;
use common::available_backends;
use nlp::{EvalError, Nlp, StatusKind};
use optcon::Backend;

/// min −x₁ − x₂ subject to x₁ − x₂ = 0, nothing bounded.
struct Unbounded;

impl Nlp for Unbounded {
    fn n_vars(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = 0.0;
        upper[0] = 0.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(1.0);
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(-x[0] - x[1])
    }
    fn gradient(&self, _x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        grad.fill(-1.0);
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0] - x[1];
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn jacobian_values(&self, _x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        values.copy_from_slice(&[1.0, -1.0]);
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        Vec::new()
    }
    fn hessian_values(
        &self,
        _x: &[f64],
        _sigma: f64,
        _lambda: &[f64],
        _values: &mut [f64],
    ) -> Result<(), EvalError> {
        Ok(())
    }
}

#[test]
fn an_unbounded_problem_is_never_reported_solved() {
    for b in available_backends() {
        let solver = b.solver().unwrap();
        let options = nlp::Options {
            max_iterations: Some(3000),
            ..nlp::Options::default()
        };
        let s = solver.solve(&Unbounded, &options).unwrap();
        eprintln!(
            "{b}: {:?} after {} iterations, x = {:?}",
            s.status, s.iterations, s.x
        );
        assert!(!s.status.kind.is_success(), "{b}: {:?}", s.status);
        if matches!(b, Backend::Ipopt | Backend::Sqp) {
            assert_eq!(s.status.kind, StatusKind::Diverging, "{b}: {:?}", s.status);
        }
    }
}
