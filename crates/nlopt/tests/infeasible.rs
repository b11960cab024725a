//! Inconsistent constraints are never reported as Solved, whatever code
//! NLopt returns.
use nlp::{EvalError, Nlp, Options, Solver, StatusKind};

/// minimise x0² + x1² over rows `g_i(x) = a_i·x + q_i (x0² + x1²)` with
/// bounds `rows[i]`, and variable bounds `bounds`.
struct Rows {
    rows: Vec<([f64; 2], f64, f64, f64)>,
    bounds: (f64, f64),
}

impl Nlp for Rows {
    fn n_vars(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        self.rows.len()
    }
    fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.fill(self.bounds.0);
        up.fill(self.bounds.1);
    }
    fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        for (i, r) in self.rows.iter().enumerate() {
            (lo[i], up[i]) = (r.2, r.3);
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(0.0);
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(x[0] * x[0] + x[1] * x[1])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g.copy_from_slice(&[2.0 * x[0], 2.0 * x[1]]);
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        for (gi, (a, q, _, _)) in g.iter_mut().zip(&self.rows) {
            *gi = a[0] * x[0] + a[1] * x[1] + q * (x[0] * x[0] + x[1] * x[1]);
        }
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..self.rows.len())
            .flat_map(|r| [(r, 0), (r, 1)])
            .collect()
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        for (r, (a, q, _, _)) in self.rows.iter().enumerate() {
            v[2 * r] = a[0] + 2.0 * q * x[0];
            v[2 * r + 1] = a[1] + 2.0 * q * x[1];
        }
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

const FREE: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);
const INF: f64 = f64::INFINITY;

fn assert_not_solved(name: &str, p: &Rows) {
    let s = nlopt::Slsqp.solve(p, &Options::default()).unwrap();
    assert!(
        !s.status.kind.is_success(),
        "{name}: reported {:?} at x = {:?}",
        s.status,
        s.x
    );
    assert!(
        matches!(
            s.status.kind,
            StatusKind::Infeasible | StatusKind::Numerical | StatusKind::IterationLimit
        ),
        "{name}: {:?}",
        s.status
    );
    assert!(
        s.max_violation > 0.1,
        "{name}: violation {}",
        s.max_violation
    );
    assert!(s.ensure_success().is_err());
}

#[test]
fn two_contradictory_equalities_are_not_solved() {
    let p = Rows {
        rows: vec![([1.0, 1.0], 0.0, 1.0, 1.0), ([1.0, 1.0], 0.0, 2.0, 2.0)],
        bounds: FREE,
    };
    assert_not_solved("x0 + x1 = 1 and = 2", &p);
}

#[test]
fn contradictory_inequality_rows_are_not_solved() {
    let p = Rows {
        rows: vec![([1.0, 0.0], 0.0, 1.0, INF), ([1.0, 0.0], 0.0, -INF, 0.0)],
        bounds: FREE,
    };
    assert_not_solved("x0 >= 1 and x0 <= 0", &p);
}

#[test]
fn a_row_out_of_reach_of_the_bounds_is_not_solved() {
    // NLopt 2.7.1 ends this one with NLOPT_FTOL_REACHED at x = (1, 1): the
    // feasibility check is what keeps it from being reported as Solved.
    let p = Rows {
        rows: vec![([1.0, 1.0], 0.0, 5.0, 5.0)],
        bounds: (0.0, 1.0),
    };
    assert_not_solved("x0 + x1 = 5 with 0 <= x <= 1", &p);
}

#[test]
fn a_nonlinear_inconsistency_is_not_solved() {
    // x0² + x1² <= 1 and x0 + x1 >= 3 (the line misses the disc).
    let p = Rows {
        rows: vec![([0.0, 0.0], 1.0, -INF, 1.0), ([1.0, 1.0], 0.0, 3.0, INF)],
        bounds: FREE,
    };
    assert_not_solved("disc and far line", &p);
}

#[test]
fn more_equalities_than_free_variables_is_an_error() {
    let p = Rows {
        rows: vec![
            ([1.0, 0.0], 0.0, 1.0, 1.0),
            ([0.0, 1.0], 0.0, 1.0, 1.0),
            ([1.0, 1.0], 1.0, 2.0, 2.0),
        ],
        bounds: FREE,
    };
    match nlopt::Slsqp.solve(&p, &Options::default()) {
        Err(nlp::SolveError::Problem(msg)) => assert!(msg.contains("3 equality rows"), "{msg}"),
        other => panic!("expected a problem error, got {other:?}"),
    }
}
