//! A pendulum swung up on a grid long enough for its KKT matrices (7 503
//! rows) to be dissected and factorised in two subtrees at once (they
//! split, `Split { a: 1, m: 752, b: 1501 }`, by a temporary print of the
//! analysis; the sparse crate's own test asserts the split on chains like
//! it): one thread or two, the SQP takes the same iterates to the last bit.

use nlp::{EvalError, NativeValue, Nlp, Options, Solver, StatusKind};

/// `q' = v`, `v' = u − sin q` by explicit Euler over `N` steps of `h`,
/// from rest at `q = 0` to rest at `q = 1`, `|u| ≤ 2`, at least `Σ h u²`.
/// Variables `(q_i, v_i, u_i)` per station `i = 0..=N`.
struct Pendulum;

const N: usize = 1500;
const H: f64 = 3.0 / N as f64;

impl Nlp for Pendulum {
    fn n_vars(&self) -> usize {
        3 * (N + 1)
    }
    fn n_constraints(&self) -> usize {
        2 * N
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for i in 0..=N {
            lower[3 * i..3 * i + 2].fill(f64::NEG_INFINITY);
            upper[3 * i..3 * i + 2].fill(f64::INFINITY);
            (lower[3 * i + 2], upper[3 * i + 2]) = (-2.0, 2.0);
        }
        for (at, value) in [(0, 0.0), (1, 0.0), (3 * N, 1.0), (3 * N + 1, 0.0)] {
            (lower[at], upper[at]) = (value, value);
        }
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(0.0);
        upper.fill(0.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        for i in 0..=N {
            x[3 * i] = i as f64 / N as f64;
        }
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok((0..=N).map(|i| H * x[3 * i + 2].powi(2)).sum())
    }
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        grad.fill(0.0);
        for i in 0..=N {
            grad[3 * i + 2] = 2.0 * H * x[3 * i + 2];
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        for i in 0..N {
            let (q, v, u) = (x[3 * i], x[3 * i + 1], x[3 * i + 2]);
            g[2 * i] = x[3 * i + 3] - q - H * v;
            g[2 * i + 1] = x[3 * i + 4] - v - H * (u - q.sin());
        }
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..N)
            .flat_map(|i| {
                let (r, c) = (2 * i, 3 * i);
                [
                    (r, c + 3),
                    (r, c),
                    (r, c + 1),
                    (r + 1, c + 4),
                    (r + 1, c + 1),
                    (r + 1, c + 2),
                    (r + 1, c),
                ]
            })
            .collect()
    }
    fn jacobian_values(&self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        for i in 0..N {
            let q = x[3 * i];
            values[7 * i..7 * i + 7].copy_from_slice(&[1.0, -1.0, -H, 1.0, -1.0, -H, H * q.cos()]);
        }
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        (0..=N)
            .flat_map(|i| [(3 * i, 3 * i), (3 * i + 2, 3 * i + 2)])
            .collect()
    }
    fn hessian_values(
        &self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        for i in 0..=N {
            // ∂²/∂q² of −H (u − sin q) is −H sin q.
            values[2 * i] = if i < N {
                -lambda[2 * i + 1] * H * x[3 * i].sin()
            } else {
                0.0
            };
            values[2 * i + 1] = 2.0 * H * sigma;
        }
        Ok(())
    }
}

#[test]
fn one_thread_or_two_take_the_same_iterates() {
    let mut runs = Vec::new();
    for threads in [1, 2] {
        let mut options = Options::default();
        options.set_native("sqp", "threads", NativeValue::Int(threads));
        let s = sqp::Sqp.solve(&Pendulum, &options).unwrap();
        assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
        runs.push(s);
    }
    let (one, two) = (&runs[0], &runs[1]);
    assert_eq!(one.iterations, two.iterations);
    assert_eq!(one.x, two.x);
    assert_eq!(one.objective.to_bits(), two.objective.to_bits());
    // Swung up: the end state is met and the control stays in its bounds.
    assert!((one.x[3 * N] - 1.0).abs() < 1e-9 && one.x[3 * N + 1].abs() < 1e-9);
    assert!(one
        .x
        .iter()
        .skip(2)
        .step_by(3)
        .all(|u| u.abs() <= 2.0 + 1e-9));
}

#[test]
fn threads_other_than_one_or_two_are_refused() {
    let mut options = Options::default();
    options.set_native("sqp", "threads", NativeValue::Int(3));
    assert!(sqp::native_options(&options).is_err());
}
