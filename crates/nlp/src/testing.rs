//! Fixtures for testing solver backends against this contract:
//! Hock–Schittkowski problem 71 with an optional planted failure (a panic,
//! an `Err` or a non-finite value from a chosen callback), and a panic hook
//! that keeps planted panics quiet. Every backend's test suite uses them, so
//! all backends face the same problems.
#![allow(missing_docs)]

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Once;

use crate::{EvalError, Nlp};

/// HS071's optimum (Ipopt's own example).
pub const F_STAR: f64 = 17.014_017_3;
/// HS071's minimiser.
pub const X_STAR: [f64; 4] = [1.0, 4.742_999_6, 3.821_150_0, 1.379_408_3];

/// Which callback a planted failure hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Callback {
    Objective,
    Gradient,
    Constraints,
    Jacobian,
    Hessian,
}

/// How it fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failure {
    Panic,
    Err,
    NaN,
}

/// A failure on the `on_call`-th call (1-based) of one callback.
#[derive(Debug, Clone, Copy)]
pub struct Plant {
    pub callback: Callback,
    pub on_call: usize,
    pub failure: Failure,
}

/// The text every planted panic carries (the quiet hook looks for it).
pub const PLANTED: &str = "planted failure";

/// minimise x0 x3 (x0 + x1 + x2) + x2
/// s.t. x0 x1 x2 x3 >= 25, x0² + x1² + x2² + x3² = 40, 1 <= x <= 5,
/// from (1, 5, 5, 1).
#[derive(Debug, Default)]
pub struct Hs071 {
    pub plant: Option<Plant>,
    calls: [AtomicUsize; 5],
}

impl Hs071 {
    pub fn new() -> Hs071 {
        Hs071::default()
    }

    pub fn failing(callback: Callback, on_call: usize, failure: Failure) -> Hs071 {
        Hs071 {
            plant: Some(Plant {
                callback,
                on_call,
                failure,
            }),
            ..Hs071::default()
        }
    }

    /// How often `callback` was called (value calls only).
    pub fn calls(&self, callback: Callback) -> usize {
        self.calls[callback as usize].load(Ordering::SeqCst)
    }

    /// Counts the call and applies the planted failure, if it is due:
    /// `Ok(true)` asks the caller to return a NaN.
    fn visit(&self, callback: Callback) -> Result<bool, EvalError> {
        let call = self.calls[callback as usize].fetch_add(1, Ordering::SeqCst) + 1;
        match self.plant {
            Some(p) if p.callback == callback && p.on_call == call => match p.failure {
                Failure::Panic => panic!("{PLANTED}: {callback:?} call {call}"),
                Failure::Err => Err(EvalError(format!("{PLANTED}: {callback:?} call {call}"))),
                Failure::NaN => Ok(true),
            },
            _ => Ok(false),
        }
    }
}

impl Nlp for Hs071 {
    fn n_vars(&self) -> usize {
        4
    }
    fn n_constraints(&self) -> usize {
        2
    }
    fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.fill(1.0);
        up.fill(5.0);
    }
    fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.copy_from_slice(&[25.0, 40.0]);
        up.copy_from_slice(&[f64::INFINITY, 40.0]);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[1.0, 5.0, 5.0, 1.0]);
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        let nan = self.visit(Callback::Objective)?;
        let f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
        Ok(if nan { f64::NAN } else { f })
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        let nan = self.visit(Callback::Gradient)?;
        g[0] = x[0] * x[3] + x[3] * (x[0] + x[1] + x[2]);
        g[1] = x[0] * x[3];
        g[2] = x[0] * x[3] + 1.0;
        g[3] = x[0] * (x[0] + x[1] + x[2]);
        if nan {
            g[1] = f64::NAN;
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        let nan = self.visit(Callback::Constraints)?;
        g[0] = x[0] * x[1] * x[2] * x[3];
        g[1] = x.iter().map(|v| v * v).sum();
        if nan {
            g[1] = f64::INFINITY;
        }
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..2).flat_map(|r| (0..4).map(move |c| (r, c))).collect()
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        let nan = self.visit(Callback::Jacobian)?;
        v[0] = x[1] * x[2] * x[3];
        v[1] = x[0] * x[2] * x[3];
        v[2] = x[0] * x[1] * x[3];
        v[3] = x[0] * x[1] * x[2];
        for i in 0..4 {
            v[4 + i] = 2.0 * x[i];
        }
        if nan {
            v[5] = f64::NAN;
        }
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        (0..4).flat_map(|r| (0..=r).map(move |c| (r, c))).collect()
    }
    fn hessian_values(&self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        let nan = self.visit(Callback::Hessian)?;
        v[0] = s * 2.0 * x[3] + l[1] * 2.0; // (0,0)
        v[1] = s * x[3] + l[0] * x[2] * x[3]; // (1,0)
        v[2] = l[1] * 2.0; // (1,1)
        v[3] = s * x[3] + l[0] * x[1] * x[3]; // (2,0)
        v[4] = l[0] * x[0] * x[3]; // (2,1)
        v[5] = l[1] * 2.0; // (2,2)
        v[6] = s * (2.0 * x[0] + x[1] + x[2]) + l[0] * x[1] * x[2]; // (3,0)
        v[7] = s * x[0] + l[0] * x[0] * x[2]; // (3,1)
        v[8] = s * x[0] + l[0] * x[0] * x[1]; // (3,2)
        v[9] = l[1] * 2.0; // (3,3)
        if nan {
            v[0] = f64::NAN;
        }
        Ok(())
    }
}

/// Installs (once) a panic hook that stays silent for planted panics and
/// defers to the default hook for every other panic, so real test failures
/// still print.
pub fn quiet_planted_panics() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let planted = info
                .payload()
                .downcast_ref::<String>()
                .map(|s| s.contains(PLANTED))
                .or_else(|| {
                    info.payload()
                        .downcast_ref::<&str>()
                        .map(|s| s.contains(PLANTED))
                })
                .unwrap_or(false);
            if !planted {
                default(info);
            }
        }));
    });
}

/// Asserts that `x` is HS071's minimiser and `f` its optimum.
pub fn assert_hs071_optimum(x: &[f64], f: f64, tol: f64) {
    assert!(
        (f - F_STAR).abs() < tol * F_STAR,
        "f = {f}, expected {F_STAR}"
    );
    for (i, (a, b)) in x.iter().zip(X_STAR).enumerate() {
        assert!((a - b).abs() < tol * 10.0, "x[{i}] = {a}, expected {b}");
    }
}
