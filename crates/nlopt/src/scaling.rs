//! What SLSQP sees, scaled ([`crate::Scaling`]):
//!
//! - **The functions.** The objective and each row are multiplied by
//!   `min(1, 100 / g)`, `g` their largest gradient entry over the free
//!   variables at the starting point (at least 1e-8), as Ipopt's default
//!   `nlp_scaling_method`. SLSQP meets every row to one absolute tolerance,
//!   so each row's tolerance is scaled with it: a point is as feasible to
//!   SLSQP as before in the NLP's own units.
//! - **The variables.** SLSQP starts its quasi-Newton Hessian at the
//!   identity. A variable whose curvature in the scaled objective at the
//!   start, `h` (the Hessian's diagonal, the multipliers at zero), is below
//!   1 is divided by `1/√h` (to the nearest power of two, so that the
//!   scaling is exact, and at most 1024), so that its curvature is about 1: the
//!   identity then does not overestimate it, as it does for controls under
//!   α_cc and α_ct, whose curvature is the interval length times α. Where
//!   `h ≥ 1` the variable is left alone (shrinking those slowed α_qj, α_qv
//!   on the arms; vendor-notes.md "SLSQP's scaling").
//!
//! The status, the objective, the violation and the observer's values are
//! always the unscaled NLP's.

use nlp::Nlp;

use crate::problem::ProblemData;
use crate::Scaling;

/// The largest gradient entry a scaled function keeps at the start.
const MAX_GRADIENT: f64 = 100.0;
/// The smallest factor.
const MIN_SCALE: f64 = 1e-8;

/// The factors SLSQP's functions and variables are multiplied by, with
/// the products the callbacks use, computed once per solve.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Scales {
    pub objective: f64,
    /// One per row of NLopt's equality m-constraint.
    pub eq: Vec<f64>,
    /// One per row of NLopt's inequality m-constraint.
    pub ineq: Vec<f64>,
    /// SLSQP's variable `j` is the free variable `j` divided by `vars[j]`.
    pub vars: Vec<f64>,
    /// Each Jacobian entry's factor (its row's times its column's), in the
    /// order of `data.jacobian`; in a fixed column, which SLSQP never sees,
    /// its row's.
    pub entries: Vec<f64>,
}

fn factor(largest: f64) -> f64 {
    if largest > MAX_GRADIENT {
        (MAX_GRADIENT / largest).max(MIN_SCALE)
    } else {
        1.0
    }
}

impl Scales {
    /// Every factor 1.
    pub fn none(data: &ProblemData) -> Scales {
        Scales::assemble(data, 1.0, &vec![1.0; data.m], vec![1.0; data.free.len()])
    }

    /// The factors `scaling` asks for, from the NLP at its start. Where the
    /// gradient, the Jacobian or the Hessian cannot be evaluated there (or
    /// is not finite), the factors they would give are 1 (the solve then
    /// reports a failure itself).
    pub fn new(nlp: &dyn Nlp, data: &ProblemData, scaling: Scaling) -> Scales {
        if scaling == Scaling::None {
            return Scales::none(data);
        }
        let (objective, rows) = gradient_and_jacobian(nlp, data)
            .map(|(grad, jac)| function_factors(data, &grad, &jac))
            .unwrap_or_else(|| (1.0, vec![1.0; data.m]));
        let vars = match (scaling, hessian_diagonal(nlp, data)) {
            (Scaling::Variables, Some(diag)) => stretches(objective, &diag, &data.free),
            _ => vec![1.0; data.free.len()],
        };
        Scales::assemble(data, objective, &rows, vars)
    }

    /// The factors of NLopt's rows and of the Jacobian's entries from each
    /// NLP row's (`rows`) and each free variable's (`vars`).
    fn assemble(data: &ProblemData, objective: f64, rows: &[f64], vars: Vec<f64>) -> Scales {
        let mut column = vec![1.0; data.n];
        for (&i, &d) in data.free.iter().zip(&vars) {
            column[i] = d;
        }
        Scales {
            objective,
            eq: data.eq_rows.iter().map(|&r| rows[r]).collect(),
            ineq: data.ineq_rows.iter().map(|&(r, _)| rows[r]).collect(),
            entries: data
                .jacobian
                .iter()
                .map(|&(r, c)| rows[r] * column[c])
                .collect(),
            vars,
        }
    }

    /// The free variables of SLSQP's point `y`, written into `x`.
    pub fn up_into(&self, y: &[f64], x: &mut Vec<f64>) {
        x.clear();
        x.extend(y.iter().zip(&self.vars).map(|(v, d)| v * d));
    }
}

/// Runs `f` with panics caught: `None` for a panic, an `Err` or a
/// non-finite value.
fn finite_or_none(f: impl FnOnce() -> Option<Vec<f64>>) -> Option<Vec<f64>> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .ok()
        .flatten()
        .filter(|v| v.iter().all(|x| x.is_finite()))
}

/// The gradient (all variables) and the Jacobian's values at the start.
fn gradient_and_jacobian(nlp: &dyn Nlp, data: &ProblemData) -> Option<(Vec<f64>, Vec<f64>)> {
    let grad = finite_or_none(|| {
        let mut g = vec![0.0; data.n];
        nlp.gradient(&data.x0, &mut g).ok().map(|_| g)
    })?;
    let jac = finite_or_none(|| {
        let mut v = vec![0.0; data.jacobian.len()];
        nlp.jacobian_values(&data.x0, &mut v).ok().map(|_| v)
    })?;
    Some((grad, jac))
}

/// The objective's Hessian diagonal (all variables) at the start, the
/// multipliers at zero.
fn hessian_diagonal(nlp: &dyn Nlp, data: &ProblemData) -> Option<Vec<f64>> {
    finite_or_none(|| {
        let structure = nlp.hessian_structure();
        let mut values = vec![0.0; structure.len()];
        nlp.hessian_values(&data.x0, 1.0, &vec![0.0; data.m], &mut values)
            .ok()?;
        let mut diag = vec![0.0; data.n];
        for (&(r, c), &v) in structure.iter().zip(&values) {
            if r == c && r < data.n {
                diag[r] += v;
            }
        }
        Some(diag)
    })
}

/// The objective's factor and each NLP row's, from the gradient `grad`
/// (all variables) and the Jacobian values `jac` (in the order of
/// `data.jacobian`), over the free variables.
fn function_factors(data: &ProblemData, grad: &[f64], jac: &[f64]) -> (f64, Vec<f64>) {
    let objective = factor(data.free.iter().fold(0.0f64, |a, &i| a.max(grad[i].abs())));
    let mut free = vec![false; data.n];
    for &i in &data.free {
        free[i] = true;
    }
    let mut largest = vec![0.0f64; data.m];
    for (&(r, c), &v) in data.jacobian.iter().zip(jac) {
        if free[c] {
            largest[r] = largest[r].max(v.abs());
        }
    }
    (objective, largest.into_iter().map(factor).collect())
}

/// The largest factor a variable is stretched by (2¹⁰).
const MAX_STRETCH: f64 = 1024.0;

/// Each free variable's factor from the objective's Hessian diagonal
/// (all variables) and the objective's scale.
fn stretches(objective: f64, diag: &[f64], free: &[usize]) -> Vec<f64> {
    free.iter()
        .map(|&i| {
            let h = objective * diag[i];
            if h > 0.0 && h < 1.0 {
                // A power of two, so that scaling and unscaling are exact.
                (1.0 / h.sqrt()).log2().round().exp2().min(MAX_STRETCH)
            } else {
                1.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Side;

    /// Three variables (x2 fixed), an equality row, a two-sided row and an
    /// upper-only row.
    fn data() -> ProblemData {
        ProblemData {
            n: 3,
            m: 3,
            x_lower: vec![-1.0, -1.0, 2.0],
            x_upper: vec![1.0, 1.0, 2.0],
            g_lower: vec![0.0, -1.0, f64::NEG_INFINITY],
            g_upper: vec![0.0, 1.0, 1.0],
            x0: vec![0.0, 0.0, 2.0],
            moved_into_bounds: 0,
            free: vec![0, 1],
            jacobian: vec![(0, 0), (0, 2), (1, 1), (2, 0), (2, 1)],
            eq_rows: vec![0],
            ineq_rows: vec![(1, Side::Upper), (1, Side::Lower), (2, Side::Upper)],
            constant_rows: vec![],
            eq_scatter: vec![],
            ineq_scatter: vec![],
        }
    }

    #[test]
    fn large_gradients_are_scaled_to_100_and_small_ones_kept() {
        let d = data();
        // The objective's largest free entry is 400 (the fixed x2's 1e6
        // does not count); row 0's is 50 (its fixed column's 1e9 does not
        // count); row 1's 1e12 is floored at 1e-8; row 2's largest is 250.
        let (objective, rows) =
            function_factors(&d, &[-400.0, 3.0, 1e6], &[50.0, 1e9, 1e12, 1.0, -250.0]);
        assert_eq!(objective, 0.25);
        assert_eq!(rows, vec![1.0, 1e-8, 0.4]);
        // NLopt's rows take their NLP row's factor (row 1 twice, as an
        // upper and a lower side); each free entry its row's times its
        // column's, a fixed column's entry its row's.
        let s = Scales::assemble(&d, objective, &rows, vec![2.0, 4.0]);
        assert_eq!(s.eq, vec![1.0]);
        assert_eq!(s.ineq, vec![1e-8, 1e-8, 0.4]);
        assert_eq!(s.entries, vec![2.0, 1.0, 4e-8, 0.8, 1.6]);
        assert_eq!(
            Scales::none(&d),
            Scales {
                objective: 1.0,
                eq: vec![1.0],
                ineq: vec![1.0; 3],
                vars: vec![1.0; 2],
                entries: vec![1.0; 5],
            }
        );
    }

    #[test]
    fn flat_variables_are_stretched_to_unit_curvature_and_steep_ones_kept() {
        // Curvatures (scaled by 0.5): 1e-4 → 1/√h = 100, to the nearest
        // power of two 128; 1/64 → 8 exactly; 4 → kept; 0 and a negative
        // one → kept; 2e-12 → capped at 1024; index 2 is fixed.
        let diag = [2e-4, 1.0 / 32.0, 8.0, 123.0, 0.0, -1.0, 4e-12];
        assert_eq!(
            stretches(0.5, &diag, &[0, 1, 2, 4, 5, 6]),
            vec![128.0, 8.0, 1.0, 1.0, 1.0, 1024.0]
        );
    }
}
