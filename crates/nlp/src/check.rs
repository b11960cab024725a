//! A finite-difference derivative checker.
//!
//! Compares the gradient, the Jacobian and the Hessian of the Lagrangian of an
//! [`Nlp`] with central differences at a given point. The Jacobian is compared
//! densely, so an entry missing from the declared structure is caught too; the
//! Hessian is differenced from the analytic gradient of the Lagrangian
//! `σ∇f + Jᵀλ`.

use crate::{EvalError, Nlp};
use std::fmt;

/// Settings of [`check_derivatives`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckOptions {
    /// Relative step: `h_j = step · max(1, |x_j|)`.
    pub step: f64,
    /// Objective factor σ used in the Hessian check.
    pub obj_factor: f64,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            step: 1e-6,
            obj_factor: 1.0,
        }
    }
}

/// The worst disagreement found in one derivative.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EntryError {
    /// Row of the worst entry (0 for the gradient).
    pub row: usize,
    /// Column of the worst entry.
    pub col: usize,
    /// Analytic value there.
    pub analytic: f64,
    /// Finite-difference value there.
    pub finite_difference: f64,
    /// `max(0, |analytic − fd| − noise) / max(1, |analytic|, |fd|)`, where
    /// `noise = 10 ε (|v₊| + |v₋|) / 2h` is the rounding error of differencing
    /// the values `v₊`, `v₋`.
    pub error: f64,
}

impl EntryError {
    fn consider(&mut self, row: usize, col: usize, analytic: f64, fd: f64, noise: f64) {
        let excess = ((analytic - fd).abs() - noise).max(0.0);
        let error = excess / 1f64.max(analytic.abs()).max(fd.abs());
        if error > self.error || error.is_nan() {
            *self = EntryError {
                row,
                col,
                analytic,
                finite_difference: fd,
                error,
            };
        }
    }
}

/// The result of [`check_derivatives`].
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeReport {
    /// Gradient of the objective.
    pub gradient: EntryError,
    /// Jacobian of the constraints (over all entries, declared or not).
    pub jacobian: EntryError,
    /// Hessian of the Lagrangian (over all entries, declared or not).
    pub hessian: EntryError,
}

impl DerivativeReport {
    /// Whether every worst error is below `tol`.
    pub fn passed(&self, tol: f64) -> bool {
        [self.gradient, self.jacobian, self.hessian]
            .iter()
            .all(|e| e.error <= tol)
    }
}

impl fmt::Display for DerivativeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (name, e) in [
            ("gradient", self.gradient),
            ("jacobian", self.jacobian),
            ("hessian", self.hessian),
        ] {
            writeln!(
                f,
                "{name}: worst error {:.3e} at ({}, {}): analytic {:.9e}, finite difference {:.9e}",
                e.error, e.row, e.col, e.analytic, e.finite_difference
            )?;
        }
        Ok(())
    }
}

fn dense_jacobian(
    nlp: &dyn Nlp,
    x: &[f64],
    structure: &[(usize, usize)],
) -> Result<Vec<f64>, EvalError> {
    let (n, m) = (nlp.n_vars(), nlp.n_constraints());
    let mut values = vec![0.0; structure.len()];
    nlp.jacobian_values(x, &mut values)?;
    let mut dense = vec![0.0; m * n];
    for (&(r, c), v) in structure.iter().zip(&values) {
        dense[r * n + c] += v;
    }
    Ok(dense)
}

fn lagrangian_gradient(
    nlp: &dyn Nlp,
    x: &[f64],
    sigma: f64,
    lambda: &[f64],
    structure: &[(usize, usize)],
) -> Result<Vec<f64>, EvalError> {
    let n = nlp.n_vars();
    let mut grad = vec![0.0; n];
    nlp.gradient(x, &mut grad)?;
    grad.iter_mut().for_each(|g| *g *= sigma);
    let mut values = vec![0.0; structure.len()];
    nlp.jacobian_values(x, &mut values)?;
    for (&(r, c), v) in structure.iter().zip(&values) {
        grad[c] += lambda[r] * v;
    }
    Ok(grad)
}

/// Checks all derivatives of `nlp` at `x` with multipliers `lambda`.
///
/// Costs `2n` evaluations of `f`, `g` and the Jacobian; meant for tests and
/// diagnostics on small and medium problems.
pub fn check_derivatives(
    nlp: &dyn Nlp,
    x: &[f64],
    lambda: &[f64],
    options: &CheckOptions,
) -> Result<DerivativeReport, EvalError> {
    let (n, m) = (nlp.n_vars(), nlp.n_constraints());
    assert_eq!(x.len(), n, "check_derivatives: x has the wrong length");
    assert_eq!(
        lambda.len(),
        m,
        "check_derivatives: lambda has the wrong length"
    );
    let jac_structure = nlp.jacobian_structure();
    let hess_structure = nlp.hessian_structure();

    let mut grad = vec![0.0; n];
    nlp.gradient(x, &mut grad)?;
    let jac = dense_jacobian(nlp, x, &jac_structure)?;
    let mut hess_values = vec![0.0; hess_structure.len()];
    nlp.hessian_values(x, options.obj_factor, lambda, &mut hess_values)?;
    let mut hess = vec![0.0; n * n];
    for (&(r, c), v) in hess_structure.iter().zip(&hess_values) {
        assert!(
            r >= c,
            "hessian structure entry ({r}, {c}) is not in the lower triangle"
        );
        hess[r * n + c] += v;
        if r != c {
            hess[c * n + r] += v;
        }
    }

    let mut report = DerivativeReport {
        gradient: EntryError::default(),
        jacobian: EntryError::default(),
        hessian: EntryError::default(),
    };
    let mut xp = x.to_vec();
    let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
    for j in 0..n {
        let h = options.step * 1f64.max(x[j].abs());
        xp[j] = x[j] + h;
        let fp = nlp.objective(&xp)?;
        nlp.constraints(&xp, &mut gp)?;
        let lp = lagrangian_gradient(nlp, &xp, options.obj_factor, lambda, &jac_structure)?;
        xp[j] = x[j] - h;
        let fm = nlp.objective(&xp)?;
        nlp.constraints(&xp, &mut gm)?;
        let lm = lagrangian_gradient(nlp, &xp, options.obj_factor, lambda, &jac_structure)?;
        xp[j] = x[j];

        let noise = |a: f64, b: f64| 10.0 * f64::EPSILON * (a.abs() + b.abs()) / (2.0 * h);
        report
            .gradient
            .consider(0, j, grad[j], (fp - fm) / (2.0 * h), noise(fp, fm));
        for i in 0..m {
            report.jacobian.consider(
                i,
                j,
                jac[i * n + j],
                (gp[i] - gm[i]) / (2.0 * h),
                noise(gp[i], gm[i]),
            );
        }
        for i in 0..n {
            report.hessian.consider(
                i,
                j,
                hess[i * n + j],
                (lp[i] - lm[i]) / (2.0 * h),
                noise(lp[i], lm[i]),
            );
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f = x0² x1 + sin x1, g0 = x0 x1, g1 = x1³; with an optional planted error.
    struct Planted {
        wrong_jacobian: bool,
        missing_hessian_entry: bool,
    }

    impl Nlp for Planted {
        fn n_vars(&self) -> usize {
            2
        }
        fn n_constraints(&self) -> usize {
            2
        }
        fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            l.fill(-1.0);
            u.fill(1.0);
        }
        fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            l.fill(0.0);
            u.fill(0.0);
        }
        fn initial_point(&self, x: &mut [f64]) {
            x.fill(0.5);
        }
        fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
            Ok(x[0] * x[0] * x[1] + x[1].sin())
        }
        fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
            g[0] = 2.0 * x[0] * x[1];
            g[1] = x[0] * x[0] + x[1].cos();
            Ok(())
        }
        fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
            g[0] = x[0] * x[1];
            g[1] = x[1].powi(3);
            Ok(())
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (0, 1), (1, 1)]
        }
        fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
            v[0] = x[1];
            v[1] = x[0];
            v[2] = 3.0 * x[1] * x[1] * if self.wrong_jacobian { 1.01 } else { 1.0 };
            Ok(())
        }
        fn hessian_structure(&self) -> Vec<(usize, usize)> {
            if self.missing_hessian_entry {
                vec![(0, 0), (1, 1)]
            } else {
                vec![(0, 0), (1, 0), (1, 1)]
            }
        }
        fn hessian_values(
            &self,
            x: &[f64],
            s: f64,
            l: &[f64],
            v: &mut [f64],
        ) -> Result<(), EvalError> {
            let h00 = 2.0 * x[1] * s;
            let h10 = 2.0 * x[0] * s + l[0];
            let h11 = -x[1].sin() * s + 6.0 * x[1] * l[1];
            if self.missing_hessian_entry {
                v.copy_from_slice(&[h00, h11]);
            } else {
                v.copy_from_slice(&[h00, h10, h11]);
            }
            Ok(())
        }
    }

    const X: [f64; 2] = [0.3, -0.8];
    const L: [f64; 2] = [1.7, -0.4];

    #[test]
    fn correct_derivatives_pass() {
        let p = Planted {
            wrong_jacobian: false,
            missing_hessian_entry: false,
        };
        let r = check_derivatives(&p, &X, &L, &CheckOptions::default()).unwrap();
        assert!(r.passed(1e-7), "{r}");
    }

    #[test]
    fn a_wrong_jacobian_entry_is_found() {
        let p = Planted {
            wrong_jacobian: true,
            missing_hessian_entry: false,
        };
        let r = check_derivatives(&p, &X, &L, &CheckOptions::default()).unwrap();
        assert!(!r.passed(1e-4));
        assert_eq!((r.jacobian.row, r.jacobian.col), (1, 1));
    }

    #[test]
    fn a_missing_hessian_entry_is_found() {
        let p = Planted {
            wrong_jacobian: false,
            missing_hessian_entry: true,
        };
        let r = check_derivatives(&p, &X, &L, &CheckOptions::default()).unwrap();
        assert!(r.hessian.error > 1e-2, "{r}");
    }
}
