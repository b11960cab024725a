//! The Ipopt backend of optcon: an [`nlp::Solver`] over the system Ipopt
//! (Debian's coinor-libipopt, 3.11.x) and its MUMPS linear solver.
//!
//! It solves the smooth, sparse nonlinear program
//!
//! ```text
//! minimise f(x)   subject to   g_L <= g(x) <= g_U,   x_L <= x <= x_U
//! ```
//!
//! by Ipopt's primal-dual interior-point method, with the exact Hessian of the
//! Lagrangian `σ∇²f + Σ λ_i ∇²g_i` by default, or L-BFGS on request
//! ([`nlp::HessianMode::LimitedMemory`]). All of Ipopt's options are passable
//! through [`nlp::Options::native`] under the key `"ipopt"`; unknown names and
//! bad values are an `Err` before solving.
//!
//! What the backend guarantees:
//! - a panic, an `Err` or a non-finite value from any callback (or a panic in
//!   the observer) ends the solve cleanly with [`nlp::StatusKind::EvaluationError`]
//!   and the reason in [`nlp::Status::message`]; nothing unwinds into C;
//! - solves are serialised by a process-wide lock, because Ipopt 3.11 with
//!   MUMPS is not thread-safe; calling [`Ipopt`] from many threads is safe but
//!   runs one solve at a time ([`nlp::Capabilities::thread_safe`] is false);
//! - infinite bounds become ±1e19, which Ipopt's default
//!   `nlp_lower_bound_inf`/`nlp_upper_bound_inf` treat as absent;
//! - `max_wall_time` becomes Ipopt's `max_cpu_time`, the process' CPU time
//!   (see [`native_options`]).
//!
//! ```
//! use nlp::{EvalError, Nlp, Options, Solver, StatusKind};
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
//!
//! let solution = ipopt::Ipopt.solve(&Tiny, &Options::default()).unwrap();
//! assert_eq!(solution.status.kind, StatusKind::Solved);
//! assert_eq!(solution.status.raw_name, "Solve_Succeeded");
//! assert!((solution.x[0] - 1.5).abs() < 1e-7 && (solution.x[1] - 0.5).abs() < 1e-7);
//! ```
#![warn(missing_docs)]

mod ffi;
mod options;
mod problem;
mod status;

use std::panic::{catch_unwind, AssertUnwindSafe};

use nlp::{
    Availability, Capabilities, NativeValue, Nlp, Observer, Options, Solution, SolveError, Solver,
    Status, StatusKind,
};

pub use options::native_options;

use problem::ProblemData;

/// The backend's name, also its key in [`nlp::Options::native`].
pub const BACKEND_NAME: &str = "ipopt";

/// The Ipopt backend. Stateless: every solve creates, solves and frees its
/// own Ipopt problem under the process-wide lock.
#[derive(Debug, Default, Clone, Copy)]
pub struct Ipopt;

/// Starting multipliers for a warm start, typically from an earlier
/// [`Solution`] of a similar problem ([`WarmStart::from_solution`]). The
/// primal starting point is still [`Nlp::initial_point`].
pub type WarmStart = nlp::Multipliers;

/// What a warm start sets where the caller's native options do not.
/// Multipliers alone help little at Ipopt's default barrier (μ₀ = 0.1 pulls
/// the iterate back into the interior): with μ₀ = 1e-8 and the point pushed
/// at most 1e-5 off its bounds, grid continuation on the sagittal arm
/// (α_cc, N_t = 32 → 2048) takes 12, 9 and 8 iterations per level against
/// 21, 25 and 42 from the primal values alone (`bench --continuation`).
fn warm_start_defaults() -> [(&'static str, NativeValue); 7] {
    [
        ("warm_start_init_point", NativeValue::Str("yes".into())),
        ("mu_init", NativeValue::Num(1e-8)),
        ("warm_start_bound_push", NativeValue::Num(1e-5)),
        ("warm_start_bound_frac", NativeValue::Num(1e-5)),
        ("warm_start_slack_bound_push", NativeValue::Num(1e-5)),
        ("warm_start_slack_bound_frac", NativeValue::Num(1e-5)),
        ("warm_start_mult_bound_push", NativeValue::Num(1e-5)),
    ]
}

/// The library versions this backend was built against, e.g.
/// `"Ipopt 3.11.9, MUMPS 5.5.1"`.
pub fn versions() -> String {
    format!(
        "Ipopt {}, MUMPS {}",
        ipopt_sys::IPOPT_VERSION,
        ipopt_sys::MUMPS_VERSION
    )
}

impl Ipopt {
    /// Solves `nlp` from its initial point, optionally warm-starting the
    /// multipliers: with `Some(warm)`, sets `warm_start_init_point = "yes"`
    /// (unless the native options set it) and hands Ipopt `warm`'s
    /// multipliers. Ipopt's `warm_start_bound_push` and kin, passable as
    /// native options, control how far the point is pushed off its bounds.
    ///
    /// `Err` means the solve could not run: invalid options
    /// ([`SolveError::Options`], before Ipopt starts), an inconsistent problem
    /// or warm start ([`SolveError::Problem`]), or Ipopt refusing to create the
    /// problem ([`SolveError::Backend`]). Everything else, including failed
    /// callbacks, is an `Ok(Solution)` whose status says what happened.
    ///
    /// `Solution::wall_time` runs from taking the process-wide lock to
    /// `IpoptSolve` returning (time queued behind other solves excluded);
    /// `Solution::callback_time` sums the time inside the `Nlp` callbacks;
    /// `Solution::iterations` is the last iteration count Ipopt reported.
    pub fn solve_with_multipliers(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        observer: &mut dyn Observer,
        warm: Option<&WarmStart>,
    ) -> Result<Solution, SolveError> {
        let mut native = native_options(options)?;
        let exact_hessian = options::uses_exact_hessian(&native);
        let data = ProblemData::gather(nlp, exact_hessian)?;
        if let Some(w) = warm {
            w.check(data.n, data.m).map_err(SolveError::Problem)?;
            for (name, value) in warm_start_defaults() {
                if !native.iter().any(|(k, _)| k == name) {
                    native.push((name.to_string(), value));
                }
            }
        }
        let multipliers = warm.map(|w| ffi::Multipliers {
            lambda: &w.lambda,
            z_lower: &w.z_lower,
            z_upper: &w.z_upper,
        });

        let out = ffi::solve(nlp, &data, &native, exact_hessian, observer, multipliers)?;

        let raw = status::raw_status(out.code);
        let (kind, message) = match (&out.error, out.user_stopped) {
            (Some(error), _) => (StatusKind::EvaluationError, error.clone()),
            (None, true) => (
                raw.kind,
                format!(
                    "the observer stopped the solve at iteration {}",
                    out.iterations
                ),
            ),
            (None, false) => (raw.kind, raw.line.to_string()),
        };
        // The model is asked once more, at the final point; a model that
        // fails there gives NaN rather than an error.
        let max_violation = catch_unwind(AssertUnwindSafe(|| nlp::max_violation(nlp, &out.x)))
            .ok()
            .and_then(Result::ok)
            .unwrap_or(f64::NAN);
        // f at the returned x, so that objective, x and max_violation agree;
        // Ipopt's own final value (from its internal iterate) is the fallback.
        let objective = catch_unwind(AssertUnwindSafe(|| nlp.objective(&out.x)))
            .ok()
            .and_then(Result::ok)
            .unwrap_or(out.objective);
        Ok(Solution {
            backend: BACKEND_NAME.to_string(),
            status: Status {
                kind,
                raw_code: out.code,
                raw_name: raw.name.to_string(),
                message,
            },
            x: out.x,
            lambda: out.lambda,
            z_lower: out.z_lower,
            z_upper: out.z_upper,
            objective,
            max_violation,
            iterations: out.iterations,
            wall_time: out.wall_time,
            callback_time: out.callback_time,
            linear_solver_time: None,
            factorization_time: None,
            factorizations: None,
            qp_iterations: None,
        })
    }
}

impl Solver for Ipopt {
    fn name(&self) -> &'static str {
        BACKEND_NAME
    }

    /// Always available: the library is linked at build time.
    fn availability(&self) -> Availability {
        Availability::Available {
            versions: versions(),
        }
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            sparse: true,
            exact_hessian: true,
            max_vars: None,
            thread_safe: false,
            warm_multipliers: true,
            // Ipopt's documented default `tol`.
            kkt_tolerance: Some(1e-8),
        }
    }

    fn solve_observed(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        observer: &mut dyn Observer,
    ) -> Result<Solution, SolveError> {
        self.solve_with_multipliers(nlp, options, observer, None)
    }

    fn solve_warm(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        observer: &mut dyn Observer,
        warm: &nlp::Multipliers,
    ) -> Result<Solution, SolveError> {
        self.solve_with_multipliers(nlp, options, observer, Some(warm))
    }
}
