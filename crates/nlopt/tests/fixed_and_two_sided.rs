//! Fixed variables, two-sided rows, one-sided rows, a constant row, an
//! unbounded row and duplicated Jacobian entries, on a problem whose
//! optimum is known in closed form.
use std::sync::atomic::{AtomicUsize, Ordering};

use nlp::{EvalError, Nlp, Options, Solver, StatusKind};

/// minimise Σ (x_i − t_i)², t = (5, 3, 3, −3, 0, 3, 4), with
/// x0 = 1 and x4 = 0 fixed by their bounds, and rows
/// - r0: 1 <= x1 + x2 <= 2 (two-sided; upper active: x1 = x2 = 1),
/// - r1: −1 <= x3 − x4 <= 1 (two-sided; lower active: x3 = −1),
/// - r2: x0 · x4 = 0 (touches only fixed variables: constant, satisfied),
/// - r3: x5² + x6² = 1 (nonlinear equality: (x5, x6) = (0.6, 0.8)),
/// - r4: x1 − x2 >= −5 (lower only, inactive),
/// - r5: x1 · x3 unbounded (no constraint).
///
/// f* = 16 + 4 + 4 + 4 + 0 + 5.76 + 10.24 = 44.
#[derive(Default)]
struct Prescribed {
    /// Make the constant row r2 violated (x0 · x4 = 1 cannot hold).
    violated_constant_row: bool,
    constraint_calls: AtomicUsize,
}

const T: [f64; 7] = [5.0, 3.0, 3.0, -3.0, 0.0, 3.0, 4.0];
const X_STAR: [f64; 7] = [1.0, 1.0, 1.0, -1.0, 0.0, 0.6, 0.8];

impl Nlp for Prescribed {
    fn n_vars(&self) -> usize {
        7
    }
    fn n_constraints(&self) -> usize {
        6
    }
    fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.fill(-10.0);
        up.fill(f64::INFINITY);
        (lo[0], up[0]) = (1.0, 1.0);
        (lo[4], up[4]) = (0.0, 0.0);
    }
    fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        let r2 = if self.violated_constant_row { 1.0 } else { 0.0 };
        lo.copy_from_slice(&[1.0, -1.0, r2, 1.0, -5.0, f64::NEG_INFINITY]);
        up.copy_from_slice(&[2.0, 1.0, r2, 1.0, f64::INFINITY, f64::INFINITY]);
    }
    fn initial_point(&self, x: &mut [f64]) {
        // x0 = 0 lies outside its fixed bound and is projected onto it.
        x.copy_from_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.5]);
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(x.iter().zip(T).map(|(a, t)| (a - t).powi(2)).sum())
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        for ((gi, a), t) in g.iter_mut().zip(x).zip(T) {
            *gi = 2.0 * (a - t);
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.constraint_calls.fetch_add(1, Ordering::SeqCst);
        g[0] = x[1] + x[2];
        g[1] = x[3] - x[4];
        g[2] = x[0] * x[4];
        g[3] = x[5] * x[5] + x[6] * x[6];
        g[4] = x[1] - x[2];
        g[5] = x[1] * x[3];
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![
            (0, 1),
            (0, 1), // duplicate: the two halves of ∂r0/∂x1 add up
            (0, 2),
            (1, 3),
            (1, 4),
            (2, 0),
            (2, 4),
            (3, 5),
            (3, 6),
            (4, 1),
            (4, 2),
            (5, 1),
            (5, 3),
        ]
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        v.copy_from_slice(&[
            0.5,
            0.5,
            1.0,
            1.0,
            -1.0,
            x[4],
            x[0],
            2.0 * x[5],
            2.0 * x[6],
            1.0,
            -1.0,
            x[3],
            x[1],
        ]);
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        let mut s: Vec<(usize, usize)> = (0..7).map(|i| (i, i)).collect();
        s.extend([(3, 1), (4, 0)]);
        s
    }
    /// Only for the derivative check: SLSQP never asks for it.
    fn hessian_values(
        &self,
        _x: &[f64],
        s: f64,
        l: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        v[..7].fill(2.0 * s);
        v[5] += 2.0 * l[3];
        v[6] += 2.0 * l[3];
        v[7] = l[5];
        v[8] = l[2];
        Ok(())
    }
}

#[test]
fn the_derivatives_of_the_fixture_are_right() {
    let r = nlp::check_derivatives(
        &Prescribed::default(),
        &[1.0, 0.3, -0.2, 0.7, 0.0, 0.4, 0.9],
        &[0.3, -0.2, 0.5, 0.7, 0.1, -0.4],
        &nlp::CheckOptions::default(),
    )
    .unwrap();
    assert!(r.passed(1e-6), "{r}");
}

#[test]
fn fixed_variables_stay_exact_and_the_optimum_is_reached() {
    let p = Prescribed::default();
    let s = nlopt::Slsqp.solve(&p, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert_eq!((s.x[0], s.x[4]), (1.0, 0.0), "fixed values are exact");
    for (i, (a, b)) in s.x.iter().zip(X_STAR).enumerate() {
        assert!(
            (a - b).abs() < 1e-6,
            "x[{i}] = {a}, expected {b}: {:?}",
            s.x
        );
    }
    assert!((s.objective - 44.0).abs() < 1e-7, "f = {}", s.objective);
    assert!(s.max_violation < 1e-8, "{}", s.max_violation);
    assert_eq!(s.lambda.len(), 6);
    assert!(p.constraint_calls.load(Ordering::SeqCst) > 0);
}

#[test]
fn a_violated_constant_row_is_not_solved() {
    let p = Prescribed {
        violated_constant_row: true,
        ..Prescribed::default()
    };
    let s = nlopt::Slsqp.solve(&p, &Options::default()).unwrap();
    assert_eq!(s.status.kind, StatusKind::Infeasible, "{:?}", s.status);
    assert!((s.max_violation - 1.0).abs() < 1e-12, "{}", s.max_violation);
    assert!(
        s.status.message.contains("infeasible"),
        "{}",
        s.status.message
    );
}

/// Every variable fixed: nothing for SLSQP to do.
struct AllFixed(f64);

impl Nlp for AllFixed {
    fn n_vars(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.copy_from_slice(&[1.0, 2.0]);
        up.copy_from_slice(&[1.0, 2.0]);
    }
    fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        (lo[0], up[0]) = (self.0, self.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(0.0);
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(x[0] * x[1])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g.copy_from_slice(&[x[1], x[0]]);
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0] + x[1];
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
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
fn a_problem_with_every_variable_fixed_is_checked_without_nlopt() {
    let s = nlopt::Slsqp
        .solve(&AllFixed(3.0), &Options::default())
        .unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert_eq!(
        (s.x.clone(), s.objective, s.iterations),
        (vec![1.0, 2.0], 2.0, 0)
    );
    assert!(s.status.message.contains("NLopt was not called"));
    let s = nlopt::Slsqp
        .solve(&AllFixed(4.0), &Options::default())
        .unwrap();
    assert_eq!(s.status.kind, StatusKind::Infeasible, "{:?}", s.status);
}
