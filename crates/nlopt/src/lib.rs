//! The NLopt backend of optcon: an [`nlp::Solver`] over the system NLopt
//! (Debian's libnlopt, 2.7.x) and its SLSQP algorithm (`NLOPT_LD_SLSQP`,
//! Kraft's sequential least-squares quadratic programming), the closest
//! in behaviour to the thesis' `fmincon`.
//!
//! It solves the smooth nonlinear program
//!
//! ```text
//! minimise f(x)   subject to   g_L <= g(x) <= g_U,   x_L <= x <= x_U
//! ```
//!
//! with **dense** linear algebra and a BFGS approximation of the Hessian of
//! the Lagrangian (the Hessian callback is never used), so it suits small
//! and medium problems: memory grows as `n²` and time per iteration at
//! least as `n³` (see [`estimate`], [`MAX_VARS`] and [`Capabilities`]).
//!
//! How the NLP is handed to NLopt:
//! - **Fixed variables** (`x_L = x_U`, prescribed boundary values) are
//!   eliminated: SLSQP works over the free variables only, and the fixed
//!   ones stay exactly at their values. NLopt 2.7.1's SLSQP does cope with
//!   `lb = ub` (on a 300-variable chain with 40 fixed variables and 130
//!   equality rows it reaches the same optimum in the same 45 evaluations),
//!   but every fixed variable still costs a column and a pair of degenerate
//!   bound rows in each dense subproblem (0.85 s against 0.49 s
//!   eliminated), so elimination is both the robust and the cheaper choice.
//! - Rows whose Jacobian structure touches only fixed variables are then
//!   constant; they are not handed to NLopt (a zero gradient row makes
//!   SLSQP's equality subproblem rank deficient: it stops at once with
//!   `NLOPT_ROUNDOFF_LIMITED`) but their violation counts in the final
//!   feasibility check. Dependent equality rows among the free variables
//!   have the same effect and are the model's to avoid.
//! - Equality rows (`g_L = g_U`) form **one** vector equality constraint
//!   `g − g_L = 0`; the other rows form **one** vector inequality
//!   constraint `c(x) <= 0` with `g − g_U` for a finite upper bound and
//!   `g_L − g` for a finite lower bound (two-sided rows give both). Their
//!   dense Jacobians are filled from the sparse structure (duplicated
//!   entries add up). An empty set is not registered.
//! - Bounds go to `nlopt_set_lower_bounds` / `nlopt_set_upper_bounds`
//!   (infinite bounds as ±`HUGE_VAL`). NLopt refuses a starting point
//!   outside the bounds, so [`Nlp::initial_point`] is projected onto them.
//! - The objective and each row are scaled by their gradients at the
//!   start, as Ipopt's default `nlp_scaling_method` does (each multiplied
//!   by `min(1, 100 / largest entry)`), and each row's tolerance with it,
//!   so that feasibility means the same in the NLP's units; each variable
//!   whose curvature in the scaled objective at the start is below 1 is
//!   stretched to curvature 1 (a power of two, at most 1024). Native option
//!   `scaling` = `variables` (both, the default), `functions` or `none`
//!   ([`Scaling`]; `scaling.rs`). Everything reported (objective,
//!   violation, the observer's values) is unscaled, and the Hessian is
//!   evaluated once, at the start, for the variables' factors.
//! - A problem with more equality rows than free variables, or too big
//!   (see [`estimate`]), is an `Err(SolveError::Problem)` before NLopt runs.
//!
//! What the backend reports:
//! - **Status** (see [`Settings::feasibility_threshold`]): NLopt's codes say
//!   why it stopped, not whether the point is an optimum, so
//!   `NLOPT_SUCCESS`, `NLOPT_FTOL_REACHED` and `NLOPT_XTOL_REACHED` become
//!   [`StatusKind::Solved`](nlp::StatusKind::Solved) only when `nlp::max_violation` at the returned
//!   point is at most `100 ×` the constraint tolerance (1e-6 by default);
//!   otherwise [`StatusKind::Infeasible`](nlp::StatusKind::Infeasible), with a message saying so.
//!   `NLOPT_MAXEVAL_REACHED` is `IterationLimit`, `NLOPT_MAXTIME_REACHED`
//!   `TimeLimit`; `NLOPT_FAILURE` and `NLOPT_ROUNDOFF_LIMITED` are
//!   `Infeasible` at an infeasible point and `Numerical` otherwise;
//!   `NLOPT_FORCED_STOP` is `EvaluationError` or `UserStop` (below); the
//!   rest is `Other`. [`nlp::Status::raw_code`] / `raw_name` keep NLopt's
//!   code and enum name (`3`, `"NLOPT_FTOL_REACHED"`).
//! - **Multipliers**: NLopt returns none. `lambda`, `z_lower` and `z_upper`
//!   are zeros (of lengths `m`, `n`, `n`).
//! - **Counts and times**: `iterations` is the number of objective
//!   evaluations (NLopt's `numevals`; SLSQP's line search evaluates several
//!   points per iteration), `objective` is `f` re-evaluated at the returned
//!   `x`, `wall_time` runs from creating the NLopt optimiser to
//!   `nlopt_optimize` returning, `callback_time` sums the time inside the
//!   NLP callbacks (densifying the Jacobian included, the observer not).
//! - **Observer**: SLSQP has no per-iteration callback, so the observer is
//!   fed once per objective evaluation, after `f` and the rows at that point
//!   are evaluated: `iteration` = the evaluation count (1 for the starting
//!   point), `objective` = `f` there, `infeasibility` = the largest
//!   violation of the rows and bounds there (exactly `nlp::max_violation`
//!   at that point), `step` = the max-norm distance from the previously
//!   evaluated point (NaN for the first), `dual_infeasibility` = NaN,
//!   `restoration` = false. Line-search trial points are reported too, so
//!   `objective` need not decrease monotonically. `ControlFlow::Break`
//!   calls `nlopt_force_stop` and the solve ends with
//!   [`StatusKind::UserStop`](nlp::StatusKind::UserStop).
//! - **Failures**: a panic, an `Err` or a non-finite value from any callback
//!   (or a panic in the observer) is recorded, `nlopt_force_stop` ends the
//!   solve, and the status is [`StatusKind::EvaluationError`](nlp::StatusKind::EvaluationError) with the
//!   reason in [`nlp::Status::message`] (`"Jacobian failed: …"`,
//!   `"objective panicked: …"`); nothing unwinds into C.
//! - **Threads**: NLopt 2.7 keeps SLSQP's state in the optimiser and on the
//!   stack (`slsqpb_state`, made re-entrant by NLopt's author). In Debian's
//!   2.7.1 build the writable globals (`.data`/`.bss`, 112 bytes) are
//!   verbosity flags and defaults of other algorithms that SLSQP never
//!   writes, and the random-number state and timer `nlopt_optimize` touches
//!   are thread-local. Solves on several threads therefore run concurrently
//!   without a lock ([`nlp::Capabilities::thread_safe`] is true; tested with
//!   8 overlapping threads whose results match a lone solve bit for bit).
//!
//! Options: [`native_settings`] maps the common [`Options`] and the native
//! ones under the key `"nlopt"` (`ftol_rel`, `ftol_abs`, `xtol_rel`,
//! `xtol_abs`, `maxeval`, `maxtime`, `scaling`, `vector_storage`); unknown names are an
//! `Err` before solving.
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
//!     fn hessian_structure(&self) -> Vec<(usize, usize)> { vec![] }
//!     fn hessian_values(&self, _x: &[f64], _s: f64, _l: &[f64], _v: &mut [f64]) -> Result<(), EvalError> {
//!         unreachable!("SLSQP never asks for the Hessian")
//!     }
//! }
//!
//! let solution = nlopt::Slsqp.solve(&Tiny, &Options::default()).unwrap();
//! assert_eq!(solution.status.kind, StatusKind::Solved, "{:?}", solution.status);
//! assert!((solution.x[0] - 1.5).abs() < 1e-7 && (solution.x[1] - 0.5).abs() < 1e-7);
//! assert_eq!(solution.lambda, vec![0.0], "NLopt returns no multipliers");
//! ```
#![warn(missing_docs)]

mod ffi;
mod options;
mod problem;
mod scaling;
mod size;
mod status;

use std::panic::{catch_unwind, AssertUnwindSafe};

use nlp::{
    Availability, Capabilities, Nlp, Observer, Options, Solution, SolveError, Solver, Status,
};

pub use options::{
    native_settings, Scaling, Settings, DEFAULT_CONSTRAINT_TOLERANCE, DEFAULT_TOLERANCE,
    FEASIBILITY_FACTOR, NATIVE_OPTIONS,
};
pub use size::{estimate, estimate_split, work_lengths, MAX_BYTES, SECONDS_PER_CUBIC_UNIT};

use problem::ProblemData;

/// The backend's name, also its key in [`nlp::Options::native`].
pub const BACKEND_NAME: &str = "nlopt";

/// The largest number of (free) variables [`Slsqp`] advertises in
/// [`Capabilities::max_vars`]: where a solve of a simple scalable problem
/// starts taking more than a minute.
///
/// Measured with `examples/scaling.rs` (a chain of `n` variables with `n/2`
/// nonlinear equality rows, default options, release build, one thread of
/// an Intel Xeon VM); every solve ended `Solved` with a violation < 1e-10:
///
/// | n    | evaluations | wall time | per evaluation | memory (estimate) |
/// |------|-------------|-----------|----------------|-------------------|
/// | 100  | 37          | 0.021 s   | 0.6 ms         | 0.6 MiB           |
/// | 200  | 37          | 0.16 s    | 4.3 ms         | 2.4 MiB           |
/// | 400  | 33          | 1.9 s     | 59 ms          | 9.3 MiB           |
/// | 600  | 33          | 5.7 s     | 0.17 s         | 21 MiB            |
/// | 800  | 33          | 20 s      | 0.62 s         | 37 MiB            |
/// | 1000 | 33          | 61 s      | 1.8 s          | 58 MiB            |
/// | 1400 | 33          | 419 s     | 12.7 s         | 113 MiB           |
///
/// Transcribed movements need more iterations than this chain, so beyond
/// 1000 variables SLSQP is a poor choice; it is still allowed up to the
/// memory limit of [`estimate`] ([`MAX_BYTES`]).
pub const MAX_VARS: usize = 1000;

/// NLopt's SLSQP. Stateless: every solve creates, runs and destroys its own
/// NLopt optimiser, so one value may be shared by many threads.
#[derive(Debug, Default, Clone, Copy)]
pub struct Slsqp;

/// The NLopt version linked at run time, e.g. `"NLopt 2.7.1"`.
pub fn versions() -> String {
    let (major, minor, bugfix) = ffi::library_version();
    format!("NLopt {major}.{minor}.{bugfix}")
}

impl Solver for Slsqp {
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
            sparse: false,
            exact_hessian: false,
            max_vars: Some(MAX_VARS),
            thread_safe: true,
            warm_multipliers: false,
            kkt_tolerance: None,
        }
    }

    /// NLopt 2.7.1's SLSQP allocation and the fitted cubic time model of
    /// [`estimate`] (all rows counted as inequalities, the worst split).
    fn estimate(&self, n_vars: usize, n_constraints: usize) -> Option<nlp::Estimate> {
        let (bytes, seconds_per_iteration) = estimate(n_vars, n_constraints);
        Some(nlp::Estimate {
            bytes,
            seconds_per_iteration,
        })
    }

    /// Solves `nlp` from its initial point (projected onto the bounds).
    ///
    /// `Err` means the solve could not run: invalid options
    /// ([`SolveError::Options`]), an inconsistent or too large problem
    /// ([`SolveError::Problem`]), or NLopt refusing its set-up
    /// ([`SolveError::Backend`]). Everything else, including failed
    /// callbacks, is an `Ok(Solution)` whose status says what happened.
    fn solve_observed(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        observer: &mut dyn Observer,
    ) -> Result<Solution, SolveError> {
        let settings = native_settings(options, nlp.n_vars())?;
        let data = ProblemData::gather(nlp)?;
        let (nf, meq, mineq) = (data.n_free(), data.eq_rows.len(), data.ineq_rows.len());
        if meq > nf {
            return Err(SolveError::Problem(format!(
                "{meq} equality rows but only {nf} free variables: SLSQP needs at most as many \
                 equalities as variables"
            )));
        }
        if let Some(reason) = size::refuse(nf, meq, mineq) {
            return Err(SolveError::Problem(reason));
        }

        let out = if nf == 0 {
            // NLopt itself returns NLOPT_SUCCESS at once for n = 0.
            ffi::RunOutput {
                code: nlopt_sys::nlopt_result::NLOPT_SUCCESS.0,
                y: Vec::new(),
                opt_f: f64::NAN,
                errmsg: None,
                evaluations: 0,
                callback_time: 0.0,
                wall_time: 0.0,
                error: None,
                user_stopped: false,
            }
        } else {
            let scales = scaling::Scales::new(nlp, &data, settings.scaling);
            ffi::run(nlp, &data, &scales, &settings, observer)?
        };

        let mut x = data.x0.clone();
        data.expand_into(&out.y, &mut x);
        // The model is asked once more, at the final point; a model that
        // fails there gives NaN rather than an error.
        let max_violation = catch_unwind(AssertUnwindSafe(|| nlp::max_violation(nlp, &x)))
            .ok()
            .and_then(Result::ok)
            .unwrap_or(f64::NAN);
        let objective = catch_unwind(AssertUnwindSafe(|| nlp.objective(&x)))
            .ok()
            .and_then(Result::ok)
            .unwrap_or(out.opt_f);
        let (kind, mut message) = status::classify(&status::Outcome {
            code: out.code,
            max_violation,
            threshold: settings.feasibility_threshold(),
            error: out.error.as_deref(),
            user_stopped: out.user_stopped,
            evaluations: out.evaluations,
            errmsg: out.errmsg.as_deref(),
        });
        if nf == 0 {
            message.push_str(" Every variable is fixed by its bounds; NLopt was not called.");
        }
        let raw = status::raw_status(out.code);
        Ok(Solution {
            backend: BACKEND_NAME.to_string(),
            status: Status {
                kind,
                raw_code: out.code,
                raw_name: raw.name.to_string(),
                message,
            },
            x,
            lambda: vec![0.0; data.m],
            z_lower: vec![0.0; data.n],
            z_upper: vec![0.0; data.n],
            objective,
            max_violation,
            iterations: out.evaluations,
            wall_time: out.wall_time,
            callback_time: out.callback_time,
            linear_solver_time: None,
            factorization_time: None,
            factorizations: None,
            qp_iterations: None,
        })
    }
}
