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
    /// A positive semidefinite modification of the Hessian of the
    /// Lagrangian, in the order of [`Nlp::hessian_structure`], where the
    /// problem's structure gives one cheaply: a problem whose Hessian is a
    /// sum of small blocks can replace each block by its positive
    /// semidefinite part (its negative eigenvalues set to zero), which keeps
    /// the sum positive semidefinite and equals the exact Hessian wherever
    /// the blocks are. Returns `Ok(false)`, leaving `values` as they were,
    /// where the problem has none (the default).
    fn convex_hessian_values(
        &self,
        _x: &[f64],
        _obj_factor: f64,
        _lambda: &[f64],
        _values: &mut [f64],
    ) -> Result<bool, EvalError> {
        Ok(false)
    }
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

/// An [`Nlp`]'s data asked once and checked before a backend uses it:
/// bounds (see [`check_bounds`]), a finite initial point, Jacobian entries
/// inside the `m × n` matrix and Hessian entries inside the lower triangle.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemData {
    /// Variables.
    pub n: usize,
    /// Constraint rows.
    pub m: usize,
    /// `x_L`.
    pub x_lower: Vec<f64>,
    /// `x_U`.
    pub x_upper: Vec<f64>,
    /// `g_L`.
    pub g_lower: Vec<f64>,
    /// `g_U`.
    pub g_upper: Vec<f64>,
    /// The initial point.
    pub x0: Vec<f64>,
    /// Jacobian structure `(row, col)` as declared.
    pub jacobian: Vec<(usize, usize)>,
    /// Hessian structure (lower triangle); empty unless asked for.
    pub hessian: Vec<(usize, usize)>,
}

impl ProblemData {
    /// Asks `nlp` for its data (the Hessian structure only with `with_hessian`) and checks it.
    pub fn gather(nlp: &dyn Nlp, with_hessian: bool) -> Result<ProblemData, crate::SolveError> {
        let problem = |m: String| crate::SolveError::Problem(m);
        let (n, m) = (nlp.n_vars(), nlp.n_constraints());
        let (mut x_lower, mut x_upper) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
        nlp.variable_bounds(&mut x_lower, &mut x_upper);
        check_bounds("variable", &x_lower, &x_upper)?;
        let (mut g_lower, mut g_upper) = (vec![f64::NEG_INFINITY; m], vec![f64::INFINITY; m]);
        nlp.constraint_bounds(&mut g_lower, &mut g_upper);
        check_bounds("constraint", &g_lower, &g_upper)?;
        let mut x0 = vec![0.0; n];
        nlp.initial_point(&mut x0);
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(problem(format!(
                "initial point x[{i}] = {} is not finite",
                x0[i]
            )));
        }
        let jacobian = nlp.jacobian_structure();
        if let Some((k, &(r, c))) = jacobian
            .iter()
            .enumerate()
            .find(|(_, &(r, c))| r >= m || c >= n)
        {
            return Err(problem(format!(
                "Jacobian structure entry {k} = ({r}, {c}) is outside the {m} x {n} matrix"
            )));
        }
        let hessian = if with_hessian {
            nlp.hessian_structure()
        } else {
            Vec::new()
        };
        for (k, &(r, c)) in hessian.iter().enumerate() {
            if r >= n || c >= n {
                return Err(problem(format!(
                    "Hessian structure entry {k} = ({r}, {c}) is outside the {n} x {n} matrix"
                )));
            }
            if r < c {
                return Err(problem(format!(
                    "Hessian structure entry {k} = ({r}, {c}) is not in the lower triangle (row >= col)"
                )));
            }
        }
        Ok(ProblemData {
            n,
            m,
            x_lower,
            x_upper,
            g_lower,
            g_upper,
            x0,
            jacobian,
            hessian,
        })
    }
}
