//! The problem's data as SLSQP takes them, gathered and validated once
//! before anything is handed to C: bounds, the starting point, the fixed
//! variables eliminated, and the constraint rows sorted into NLopt's one
//! vector equality and one vector inequality constraint.

use nlp::{Nlp, SolveError};

/// Which side of a row an NLopt inequality `c(x) <= 0` stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    /// `g(x) - g_U <= 0`.
    Upper,
    /// `g_L - g(x) <= 0`.
    Lower,
}

/// Sizes, bounds, the starting point, the free variables and the rows of
/// an [`Nlp`], checked for consistency.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ProblemData {
    /// Number of NLP variables.
    pub n: usize,
    /// Number of NLP rows.
    pub m: usize,
    pub x_lower: Vec<f64>,
    pub x_upper: Vec<f64>,
    pub g_lower: Vec<f64>,
    pub g_upper: Vec<f64>,
    /// The starting point over all variables, projected onto the bounds
    /// (fixed variables at their value).
    pub x0: Vec<f64>,
    /// How many entries of the problem's initial point the projection moved.
    pub moved_into_bounds: usize,
    /// NLP index of each variable SLSQP sees (those with `x_L < x_U`).
    pub free: Vec<usize>,
    /// The declared Jacobian structure.
    pub jacobian: Vec<(usize, usize)>,
    /// NLP rows with `g_L = g_U` handed to NLopt as equalities `g - g_L = 0`.
    pub eq_rows: Vec<usize>,
    /// NLP rows and sides handed to NLopt as inequalities `c <= 0`; a
    /// two-sided row gives two entries.
    pub ineq_rows: Vec<(usize, Side)>,
    /// Rows whose structure has no free column: constant, so not handed to
    /// NLopt (a constant row makes SLSQP's equality subproblem rank
    /// deficient); their violation still counts in the final check.
    pub constant_rows: Vec<usize>,
    /// `(structure index, position in the row-major eq_rows x free matrix)`.
    pub eq_scatter: Vec<(usize, usize)>,
    /// `(structure index, position in the ineq_rows x free matrix, sign)`.
    pub ineq_scatter: Vec<(usize, usize, f64)>,
}

fn problem(msg: String) -> SolveError {
    SolveError::Problem(msg)
}

impl ProblemData {
    /// Asks `nlp` for its data once and validates it.
    pub fn gather(nlp: &dyn Nlp) -> Result<ProblemData, SolveError> {
        let (n, m) = (nlp.n_vars(), nlp.n_constraints());
        if u32::try_from(n).is_err() || u32::try_from(m).is_err() {
            return Err(problem(format!(
                "n = {n}, m = {m} exceed NLopt's 32-bit sizes"
            )));
        }
        let nlp::ProblemData {
            x_lower,
            x_upper,
            g_lower,
            g_upper,
            mut x0,
            jacobian,
            ..
        } = nlp::ProblemData::gather(nlp, false)?;
        // NLopt refuses a starting point outside the bounds (NLOPT_INVALID_ARGS).
        let mut moved_into_bounds = 0;
        for ((x, &lo), &up) in x0.iter_mut().zip(&x_lower).zip(&x_upper) {
            let projected = x.clamp(lo, up);
            if projected != *x {
                moved_into_bounds += 1;
                *x = projected;
            }
        }

        let free: Vec<usize> = (0..n).filter(|&i| x_lower[i] < x_upper[i]).collect();
        let mut free_of = vec![usize::MAX; n];
        for (j, &i) in free.iter().enumerate() {
            free_of[i] = j;
        }
        let mut has_free_column = vec![false; m];
        for &(r, c) in &jacobian {
            has_free_column[r] |= free_of[c] != usize::MAX;
        }

        let mut eq_rows = Vec::new();
        let mut ineq_rows = Vec::new();
        let mut constant_rows = Vec::new();
        for r in 0..m {
            let (lo, up) = (g_lower[r], g_upper[r]);
            if lo == f64::NEG_INFINITY && up == f64::INFINITY {
                continue; // no constraint at all
            }
            if !has_free_column[r] {
                constant_rows.push(r);
            } else if lo == up {
                eq_rows.push(r);
            } else {
                if up < f64::INFINITY {
                    ineq_rows.push((r, Side::Upper));
                }
                if lo > f64::NEG_INFINITY {
                    ineq_rows.push((r, Side::Lower));
                }
            }
        }

        let nf = free.len();
        // Row positions of every NLP row in the two NLopt constraints.
        let mut eq_pos = vec![usize::MAX; m];
        for (p, &r) in eq_rows.iter().enumerate() {
            eq_pos[r] = p;
        }
        let mut ineq_pos = vec![[usize::MAX; 2]; m];
        for (p, &(r, side)) in ineq_rows.iter().enumerate() {
            ineq_pos[r][side as usize] = p;
        }
        let mut eq_scatter = Vec::new();
        let mut ineq_scatter = Vec::new();
        for (k, &(r, c)) in jacobian.iter().enumerate() {
            let j = free_of[c];
            if j == usize::MAX {
                continue;
            }
            if eq_pos[r] != usize::MAX {
                eq_scatter.push((k, eq_pos[r] * nf + j));
            }
            for (side, sign) in [(Side::Upper, 1.0), (Side::Lower, -1.0)] {
                let p = ineq_pos[r][side as usize];
                if p != usize::MAX {
                    ineq_scatter.push((k, p * nf + j, sign));
                }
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
            moved_into_bounds,
            free,
            jacobian,
            eq_rows,
            ineq_rows,
            constant_rows,
            eq_scatter,
            ineq_scatter,
        })
    }

    /// Number of variables SLSQP sees.
    pub fn n_free(&self) -> usize {
        self.free.len()
    }

    /// The free entries of a full-length vector.
    pub fn shrink(&self, full: &[f64]) -> Vec<f64> {
        self.free.iter().map(|&i| full[i]).collect()
    }

    /// Writes the free values `y` into the full-length `x` (whose fixed
    /// entries keep their values).
    pub fn expand_into(&self, y: &[f64], x: &mut [f64]) {
        for (&i, &v) in self.free.iter().zip(y) {
            x[i] = v;
        }
    }

    /// The residual NLopt sees for equality position `p`: `g - g_L`.
    pub fn eq_residual(&self, g: &[f64], p: usize) -> f64 {
        let r = self.eq_rows[p];
        g[r] - self.g_lower[r]
    }

    /// The residual NLopt sees for inequality position `p`.
    pub fn ineq_residual(&self, g: &[f64], p: usize) -> f64 {
        match self.ineq_rows[p] {
            (r, Side::Upper) => g[r] - self.g_upper[r],
            (r, Side::Lower) => self.g_lower[r] - g[r],
        }
    }

    /// The largest violation of the rows (given `g`) and of the bounds of
    /// the free variables (given `y`): with the fixed variables at their
    /// values this is `nlp::max_violation` at the full point.
    pub fn violation(&self, y: &[f64], g: &[f64]) -> f64 {
        let over = |v: f64, lo: f64, up: f64| (lo - v).max(v - up).max(0.0);
        let bounds = self
            .free
            .iter()
            .zip(y)
            .map(|(&i, &v)| over(v, self.x_lower[i], self.x_upper[i]));
        let rows = (0..self.m).map(|r| over(g[r], self.g_lower[r], self.g_upper[r]));
        bounds.chain(rows).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nlp::EvalError;

    /// Four variables (x1 fixed at 2), five rows: an equality, a two-sided
    /// row, an upper-only row, a row touching only the fixed variable and an
    /// unbounded row.
    struct Mixed {
        bad_jacobian: bool,
    }

    impl Nlp for Mixed {
        fn n_vars(&self) -> usize {
            4
        }
        fn n_constraints(&self) -> usize {
            5
        }
        fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
            lo.copy_from_slice(&[0.0, 2.0, f64::NEG_INFINITY, -1.0]);
            up.copy_from_slice(&[1.0, 2.0, f64::INFINITY, 1.0]);
        }
        fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
            lo.copy_from_slice(&[1.0, -1.0, f64::NEG_INFINITY, 0.0, f64::NEG_INFINITY]);
            up.copy_from_slice(&[1.0, 1.0, 3.0, 5.0, f64::INFINITY]);
        }
        fn initial_point(&self, x: &mut [f64]) {
            x.copy_from_slice(&[5.0, 0.0, 7.0, 0.5]);
        }
        fn objective(&self, _x: &[f64]) -> Result<f64, EvalError> {
            Ok(0.0)
        }
        fn gradient(&self, _x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
            g.fill(0.0);
            Ok(())
        }
        fn constraints(&self, _x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
            g.fill(0.0);
            Ok(())
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            let mut s = vec![(0, 0), (0, 1), (1, 2), (1, 2), (2, 3), (3, 1), (4, 0)];
            if self.bad_jacobian {
                s.push((5, 0));
            }
            s
        }
        fn jacobian_values(&self, _x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
            v.fill(1.0);
            Ok(())
        }
        fn hessian_structure(&self) -> Vec<(usize, usize)> {
            vec![]
        }
        fn hessian_values(
            &self,
            _x: &[f64],
            _s: f64,
            _l: &[f64],
            _v: &mut [f64],
        ) -> Result<(), EvalError> {
            Ok(())
        }
    }

    #[test]
    fn fixed_variables_are_eliminated_and_rows_sorted() {
        let d = ProblemData::gather(&Mixed {
            bad_jacobian: false,
        })
        .unwrap();
        assert_eq!(d.free, vec![0, 2, 3]);
        assert_eq!(d.x0, vec![1.0, 2.0, 7.0, 0.5], "projected onto the bounds");
        assert_eq!(d.moved_into_bounds, 2);
        assert_eq!(d.eq_rows, vec![0]);
        assert_eq!(
            d.ineq_rows,
            vec![(1, Side::Upper), (1, Side::Lower), (2, Side::Upper)]
        );
        assert_eq!(d.constant_rows, vec![3], "row 3 touches only the fixed x1");
        // (0, 1) is a fixed column: dropped. (1, 2) twice: both scattered.
        assert_eq!(d.eq_scatter, vec![(0, 0)]);
        assert_eq!(
            d.ineq_scatter,
            vec![
                (2, 1, 1.0),
                (2, 4, -1.0),
                (3, 1, 1.0),
                (3, 4, -1.0),
                (4, 8, 1.0)
            ]
        );
        let g = [1.5, 2.0, 4.0, 6.0, 9.0];
        assert_eq!(d.eq_residual(&g, 0), 0.5);
        assert_eq!(
            (0..3).map(|p| d.ineq_residual(&g, p)).collect::<Vec<_>>(),
            vec![1.0, -3.0, 1.0]
        );
        assert_eq!(d.violation(&[1.0, 0.0, 0.5], &g), 1.0);
        let mut x = d.x0.clone();
        d.expand_into(&[0.25, -3.0, 0.0], &mut x);
        assert_eq!(x, vec![0.25, 2.0, -3.0, 0.0]);
        assert_eq!(d.shrink(&x), vec![0.25, -3.0, 0.0]);
    }

    #[test]
    fn an_out_of_range_jacobian_entry_is_named() {
        match ProblemData::gather(&Mixed { bad_jacobian: true }) {
            Err(SolveError::Problem(msg)) => assert!(msg.contains("(5, 0)"), "{msg}"),
            other => panic!("expected a problem error, got {other:?}"),
        }
    }
}
