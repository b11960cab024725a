//! The problem side of the contract.

/// A failed evaluation: a model error, a NaN or an infinity.
///
/// Backends turn it into a clean status (never a panic across FFI).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct EvalError(pub String);

impl EvalError {
    /// An error naming the first non-finite value of `values`, if any.
    pub fn check_finite(what: &str, values: &[f64]) -> Result<(), EvalError> {
        match values.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => Err(EvalError(format!(
                "{what}: non-finite value {} at index {i}",
                values[i]
            ))),
        }
    }
}

/// A nonlinear program with sparse first and second derivatives.
///
/// Infinite bounds are `f64::INFINITY` / `f64::NEG_INFINITY`. The Jacobian
/// structure is a list of `(row, col)` pairs; the Hessian structure lists
/// lower-triangle pairs `(row, col)` with `row >= col`. Duplicated pairs are
/// allowed and mean that the values add up. Value slices have the length of
/// the structure and are filled in its order.
pub trait Nlp {
    /// Number of variables `n`.
    fn n_vars(&self) -> usize;
    /// Number of constraint rows `m`.
    fn n_constraints(&self) -> usize;
    /// Fills `x_L` and `x_U`.
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// Fills `g_L` and `g_U`.
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// Fills the starting point.
    fn initial_point(&self, x: &mut [f64]);
    /// `f(x)`.
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError>;
    /// `∇f(x)` into `grad` (length `n`).
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError>;
    /// `g(x)` into `g` (length `m`).
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError>;
    /// The non-zero pattern of `∂g/∂x`, asked once.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;
    /// The values of `∂g/∂x` in the order of [`Nlp::jacobian_structure`].
    fn jacobian_values(&self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError>;
    /// The lower-triangle pattern of the Hessian of the Lagrangian, asked once.
    fn hessian_structure(&self) -> Vec<(usize, usize)>;
    /// The values of `σ∇²f(x) + Σ λ_i ∇²g_i(x)` in the order of
    /// [`Nlp::hessian_structure`].
    fn hessian_values(
        &self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError>;
}

/// The largest violation of the variable bounds and of the constraint rows at
/// `x` (absolute units; 0 when feasible).
pub fn max_violation(nlp: &dyn Nlp, x: &[f64]) -> Result<f64, EvalError> {
    let (n, m) = (nlp.n_vars(), nlp.n_constraints());
    let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
    nlp.variable_bounds(&mut xl, &mut xu);
    let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
    nlp.constraint_bounds(&mut gl, &mut gu);
    let mut g = vec![0.0; m];
    nlp.constraints(x, &mut g)?;
    let over = |v: f64, lo: f64, up: f64| (lo - v).max(v - up).max(0.0);
    let bounds = (0..n).map(|i| over(x[i], xl[i], xu[i]));
    let rows = (0..m).map(|i| over(g[i], gl[i], gu[i]));
    Ok(bounds.chain(rows).fold(0.0, f64::max))
}

/// Checks bound pairs before a solve: no NaN, `lower <= upper`, and no bound
/// that no finite value meets (`lower = +∞` or `upper = −∞`). `what` names
/// them in the message (`"variable"`, `"constraint"`).
pub fn check_bounds(what: &str, lower: &[f64], upper: &[f64]) -> Result<(), crate::SolveError> {
    let problem = |m: String| Err(crate::SolveError::Problem(m));
    for (i, (&lo, &up)) in lower.iter().zip(upper).enumerate() {
        if lo.is_nan() || up.is_nan() {
            return problem(format!("{what} bound {i} is NaN (lower {lo}, upper {up})"));
        }
        if lo > up {
            return problem(format!("{what} bound {i}: lower {lo} > upper {up}"));
        }
        if lo == f64::INFINITY || up == f64::NEG_INFINITY {
            return problem(format!(
                "{what} bound {i} is infeasible (lower {lo}, upper {up})"
            ));
        }
    }
    Ok(())
}
