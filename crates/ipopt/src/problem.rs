//! The problem's data as Ipopt takes them, gathered and validated once before
//! anything is handed to C.

use nlp::{Nlp, SolveError};

/// Ipopt treats `|b| >= 1e19` as an infinite bound (its defaults for
/// `nlp_lower_bound_inf` / `nlp_upper_bound_inf`); infinite `f64` bounds are
/// mapped to this value.
pub(crate) const IPOPT_INFINITY: f64 = 1e19;

/// Sizes, bounds, the initial point and the sparsity structures of an [`Nlp`],
/// checked for consistency.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ProblemData {
    pub n: usize,
    pub m: usize,
    pub x_lower: Vec<f64>,
    pub x_upper: Vec<f64>,
    pub g_lower: Vec<f64>,
    pub g_upper: Vec<f64>,
    pub x0: Vec<f64>,
    /// Jacobian triplets `(row, col)`, as the problem declared them.
    pub jacobian: Vec<(usize, usize)>,
    /// Jacobian triplets passed to Ipopt. Ipopt 3.11's `CreateIpoptProblem`
    /// refuses `m > 0` with no Jacobian entry, so a problem whose constraints
    /// are all constant gets one structural zero at `(0, 0)`.
    pub jacobian_ipopt: Vec<(i32, i32)>,
    /// Hessian lower-triangle triplets (empty when the Hessian is approximated).
    pub hessian: Vec<(usize, usize)>,
    /// Hessian triplets passed to Ipopt.
    pub hessian_ipopt: Vec<(i32, i32)>,
}

fn problem(msg: String) -> SolveError {
    SolveError::Problem(msg)
}

fn to_index(what: &str, v: usize) -> Result<i32, SolveError> {
    i32::try_from(v)
        .map_err(|_| problem(format!("{what} = {v} exceeds Ipopt's 32-bit index range")))
}

fn to_ipopt_bound(b: f64) -> f64 {
    b.clamp(-IPOPT_INFINITY, IPOPT_INFINITY)
}

impl ProblemData {
    /// Asks `nlp` for its data once (the Hessian structure only when
    /// `exact_hessian`) and validates it.
    pub fn gather(nlp: &dyn Nlp, exact_hessian: bool) -> Result<ProblemData, SolveError> {
        let (n, m) = (nlp.n_vars(), nlp.n_constraints());
        if n == 0 {
            return Err(problem(
                "the problem has no variables (Ipopt needs n >= 1)".into(),
            ));
        }
        to_index("n_vars", n)?;
        to_index("n_constraints", m)?;

        let nlp::ProblemData {
            mut x_lower,
            mut x_upper,
            mut g_lower,
            mut g_upper,
            x0,
            jacobian,
            hessian,
            ..
        } = nlp::ProblemData::gather(nlp, exact_hessian)?;
        to_index("Jacobian entries", jacobian.len())?;
        let mut jacobian_ipopt: Vec<(i32, i32)> = jacobian
            .iter()
            .map(|&(r, c)| (r as i32, c as i32))
            .collect();
        if m > 0 && jacobian_ipopt.is_empty() {
            jacobian_ipopt.push((0, 0));
        }

        to_index("Hessian entries", hessian.len())?;
        let hessian_ipopt = hessian.iter().map(|&(r, c)| (r as i32, c as i32)).collect();

        for b in x_lower
            .iter_mut()
            .chain(&mut x_upper)
            .chain(&mut g_lower)
            .chain(&mut g_upper)
        {
            *b = to_ipopt_bound(*b);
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
            jacobian_ipopt,
            hessian,
            hessian_ipopt,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nlp::EvalError;

    /// One variable, one constraint; each field plants one defect.
    #[derive(Default)]
    struct Defective {
        bad_bounds: bool,
        nan_start: bool,
        jac_out_of_range: bool,
        hess_upper: bool,
        no_jacobian: bool,
    }

    impl Nlp for Defective {
        fn n_vars(&self) -> usize {
            2
        }
        fn n_constraints(&self) -> usize {
            1
        }
        fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
            lo.copy_from_slice(&[f64::NEG_INFINITY, 0.0]);
            up.copy_from_slice(&[f64::INFINITY, if self.bad_bounds { -1.0 } else { 1.0 }]);
        }
        fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
            lo[0] = 1.0;
            up[0] = f64::INFINITY;
        }
        fn initial_point(&self, x: &mut [f64]) {
            x[0] = if self.nan_start { f64::NAN } else { 0.5 };
            x[1] = 0.5;
        }
        fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
            Ok(x[0] + x[1])
        }
        fn gradient(&self, _x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
            g.fill(1.0);
            Ok(())
        }
        fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
            g[0] = x[0] * x[1];
            Ok(())
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            match (self.no_jacobian, self.jac_out_of_range) {
                (true, _) => vec![],
                (false, true) => vec![(0, 0), (1, 1)],
                (false, false) => vec![(0, 0), (0, 1)],
            }
        }
        fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
            v.copy_from_slice(&[x[1], x[0]]);
            Ok(())
        }
        fn hessian_structure(&self) -> Vec<(usize, usize)> {
            vec![if self.hess_upper { (0, 1) } else { (1, 0) }]
        }
        fn hessian_values(
            &self,
            _x: &[f64],
            _s: f64,
            l: &[f64],
            v: &mut [f64],
        ) -> Result<(), EvalError> {
            v[0] = l[0];
            Ok(())
        }
    }

    fn message(p: Defective) -> String {
        match ProblemData::gather(&p, true) {
            Err(SolveError::Problem(msg)) => msg,
            other => panic!("expected a problem error, got {other:?}"),
        }
    }

    #[test]
    fn a_valid_problem_is_gathered_with_finite_bounds() {
        let d = ProblemData::gather(&Defective::default(), true).unwrap();
        assert_eq!((d.n, d.m), (2, 1));
        assert_eq!(d.x_lower, vec![-1e19, 0.0]);
        assert_eq!(d.x_upper, vec![1e19, 1.0]);
        assert_eq!(d.g_upper, vec![1e19]);
        assert_eq!(d.jacobian_ipopt, vec![(0, 0), (0, 1)]);
        assert_eq!(d.hessian_ipopt, vec![(1, 0)]);
        let approx = ProblemData::gather(&Defective::default(), false).unwrap();
        assert!(approx.hessian.is_empty());
    }

    #[test]
    fn defects_are_named() {
        assert!(message(Defective {
            bad_bounds: true,
            ..Default::default()
        })
        .contains("lower 0 > upper -1"));
        assert!(message(Defective {
            nan_start: true,
            ..Default::default()
        })
        .contains("x[0]"));
        assert!(message(Defective {
            jac_out_of_range: true,
            ..Default::default()
        })
        .contains("(1, 1)"));
        assert!(message(Defective {
            hess_upper: true,
            ..Default::default()
        })
        .contains("lower triangle"));
    }

    #[test]
    fn an_empty_jacobian_gets_one_structural_zero() {
        let d = ProblemData::gather(
            &Defective {
                no_jacobian: true,
                ..Default::default()
            },
            true,
        )
        .unwrap();
        assert!(d.jacobian.is_empty());
        assert_eq!(d.jacobian_ipopt, vec![(0, 0)]);
    }
}
