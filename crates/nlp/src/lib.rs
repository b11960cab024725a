//! The solver-neutral contract between a transcription and a solver backend.
//!
//! A problem is
//!
//! ```text
//! minimise f(x)   subject to   g_L <= g(x) <= g_U,   x_L <= x <= x_U,
//! ```
//!
//! with equalities written as rows whose bounds coincide (`g_L = g_U`).
//! Dimensions, bounds and the initial point are data; `f`, `∇f`, `g`, the
//! Jacobian of `g` and the Hessian of the Lagrangian `σ∇²f + Σ λ_i ∇²g_i` are
//! callbacks. Sparsity structures are asked once ([`Nlp::jacobian_structure`],
//! [`Nlp::hessian_structure`]) and values are written into preallocated
//! slices in the same order at every call.
//!
//! Backends implement [`Solver`]; every backend reports a shared [`Status`]
//! that keeps the backend's raw return code, and feeds the same
//! [`Observer`] once per iteration.
//!
//! ```
//! use nlp::{Nlp, EvalError, check_derivatives, CheckOptions};
//!
//! /// minimise (x0 - 1)² + x1²  subject to  x0 + x1 = 2.
//! struct Tiny;
//! impl Nlp for Tiny {
//!     fn n_vars(&self) -> usize { 2 }
//!     fn n_constraints(&self) -> usize { 1 }
//!     fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
//!         lo.fill(f64::NEG_INFINITY); up.fill(f64::INFINITY);
//!     }
//!     fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) { lo[0] = 2.0; up[0] = 2.0; }
//!     fn initial_point(&self, x: &mut [f64]) { x.fill(0.0); }
//!     fn objective(&self, x: &[f64]) -> Result<f64, EvalError> { Ok((x[0] - 1.0).powi(2) + x[1] * x[1]) }
//!     fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
//!         g[0] = 2.0 * (x[0] - 1.0); g[1] = 2.0 * x[1]; Ok(())
//!     }
//!     fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> { g[0] = x[0] + x[1]; Ok(()) }
//!     fn jacobian_structure(&self) -> Vec<(usize, usize)> { vec![(0, 0), (0, 1)] }
//!     fn jacobian_values(&self, _x: &[f64], v: &mut [f64]) -> Result<(), EvalError> { v.fill(1.0); Ok(()) }
//!     fn hessian_structure(&self) -> Vec<(usize, usize)> { vec![(0, 0), (1, 1)] }
//!     fn hessian_values(&self, _x: &[f64], sigma: f64, _l: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
//!         v.fill(2.0 * sigma); Ok(())
//!     }
//! }
//! let report = check_derivatives(&Tiny, &[0.3, -0.7], &[1.5], &CheckOptions::default()).unwrap();
//! assert!(report.passed(1e-6), "{report}");
//! ```
#![warn(missing_docs)]

mod check;
mod observe;
mod options;
mod problem;
mod solution;
pub mod testing;

pub use check::{check_derivatives, CheckOptions, DerivativeReport, EntryError};
pub use observe::{IterInfo, NoObserver, Observer};
pub use options::{HessianMode, NativeValue, Options, OptionsError};
pub use problem::{check_bounds, max_violation, EvalError, Nlp, ProblemData};
pub use solution::{
    Availability, Capabilities, Estimate, Multipliers, Solution, SolveError, Solver, Status,
    StatusKind,
};
