//! The QPs' box `|d| ≤ r (1 + |x|)` grows after two full steps in a row
//! that reach it. min (x − 1000)² from x₀ = 0 has no constraint to stop its
//! Newton step of 1000, so every step reaches the box: at a box fixed at
//! r = 1 the iterates would be 1, 3, 7, …, 511 and 1000, ten steps; with r
//! doubled from the second step on, 1, 3, 11, 59, 539 and 1000, six.

use nlp::{EvalError, Nlp, Options, Solver, StatusKind};

struct FarOptimum;

impl Nlp for FarOptimum {
    fn n_vars(&self) -> usize {
        1
    }
    fn n_constraints(&self) -> usize {
        0
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }
    fn constraint_bounds(&self, _lower: &mut [f64], _upper: &mut [f64]) {}
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = 0.0;
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok((x[0] - 1000.0).powi(2))
    }
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        grad[0] = 2.0 * (x[0] - 1000.0);
        Ok(())
    }
    fn constraints(&self, _x: &[f64], _g: &mut [f64]) -> Result<(), EvalError> {
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        Vec::new()
    }
    fn jacobian_values(&self, _x: &[f64], _values: &mut [f64]) -> Result<(), EvalError> {
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0)]
    }
    fn hessian_values(
        &self,
        _x: &[f64],
        sigma: f64,
        _lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        values[0] = 2.0 * sigma;
        Ok(())
    }
}

#[test]
fn a_far_optimum_is_reached_as_the_box_grows() {
    let s = sqp::Sqp.solve(&FarOptimum, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert!((s.x[0] - 1000.0).abs() < 1e-6, "x = {}", s.x[0]);
    // Six steps to the optimum (a fixed box takes ten).
    assert!(s.iterations <= 6, "{} iterations", s.iterations);
}
