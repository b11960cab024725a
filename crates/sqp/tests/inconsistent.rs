//! A first linearisation that no step in the QP's box can meet:
//! min x² s.t. x² = 1 from x₀ = 1e-3, where the linearised row asks for
//! d = 500 and the box allows |d| ≤ 1 + |x|. The plain QP fails; the SQP
//! recovers through restoration, or through an elastic step QP when asked,
//! and ends at x = 1 either way.

use nlp::{EvalError, NativeValue, Nlp, Options, Solver, StatusKind};

struct Circle;

impl Nlp for Circle {
    fn n_vars(&self) -> usize {
        1
    }
    fn n_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = 1.0;
        upper[0] = 1.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = 1e-3;
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(x[0] * x[0])
    }
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        grad[0] = 2.0 * x[0];
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0] * x[0];
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0)]
    }
    fn jacobian_values(&self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        values[0] = 2.0 * x[0];
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0)]
    }
    fn hessian_values(
        &self,
        _x: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        values[0] = 2.0 * sigma + 2.0 * lambda[0];
        Ok(())
    }
}

#[test]
fn an_inconsistent_first_linearisation_is_recovered_from() {
    for elastic in ["no", "yes"] {
        let mut options = Options::default();
        options.set_native("sqp", "elastic", NativeValue::Str(elastic.into()));
        let s = sqp::Sqp.solve(&Circle, &options).unwrap();
        assert_eq!(
            s.status.kind,
            StatusKind::Solved,
            "elastic {elastic}: {:?}",
            s.status
        );
        assert!(
            (s.x[0] - 1.0).abs() < 1e-8,
            "elastic {elastic}: x = {}",
            s.x[0]
        );
    }
}
