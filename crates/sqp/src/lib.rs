//! The pure-Rust sparse SQP backend of optcon.
//!
//! It solves
//!
//! ```text
//! minimise f(x)   subject to   g_L <= g(x) <= g_U,   x_L <= x <= x_U
//! ```
//!
//! by sequential quadratic programming: at each iterate `x_k` with
//! multipliers `λ_k`,
//!
//! 1. the exact Hessian of the Lagrangian `B = ∇²f + Σ λ_i ∇²g_i` is shifted
//!    to `B + δI` with the smallest `δ` (0 first, then Ipopt's schedule) for
//!    which the KKT matrix `[B + δI, Jᵀ; J, 0]` has inertia `(n, m)`, i.e.
//!    `B + δI` is positive definite on the null space of the equality rows;
//! 2. the QP `min ½dᵀ(B + δI)d + ∇fᵀd  s.t.  g_L ≤ g + J d ≤ g_U,
//!    x_L ≤ x + d ≤ x_U` is solved by a primal-dual interior-point method
//!    (Mehrotra predictor–corrector) on the same KKT pattern, its slacks
//!    eliminated, unless the previous QP's active set, corrected by a few
//!    primal-dual active-set steps, solves it with one factorisation each;
//!    when it fails (inconsistent linearisation) the elastic QP
//!    with ℓ1-penalised row violations is solved instead;
//! 3. a backtracking line search on the ℓ1 merit function `f + ν ‖c(x)‖₁`
//!    (ν above the multipliers and large enough for descent) accepts
//!    `x + αd`, trying one second-order correction `d̂` (the QP with the
//!    constraints re-linearised at `x + d`) before backtracking;
//! 4. the multipliers move by the same `α` towards the QP's.
//!
//! The objective and constraints are scaled as Ipopt scales them by default
//! (largest gradient entry at the start at most 100), and the solve stops
//! when Ipopt's scaled KKT error (dual infeasibility, primal infeasibility
//! and complementarity, the first and last divided by Ipopt's `s_d`, `s_c`)
//! is below `tol`, so `tol` means what it means for Ipopt.
//!
//! The KKT systems go through [`sparse::Factor`]: by default the pure-Rust
//! pivoting multifrontal LDLᵀ ([`sparse::MultifrontalLdl`], in every
//! build, so both builds take the same iterates; see
//! [`DEFAULT_LINEAR_SOLVER`]), or with the native option
//! `linear_solver` an unpivoted one: Debian's SuiteSparse LDL (the
//! `suitesparse` feature) or the pure-Rust LDLᵀ. A step QP that fails on
//! an unpivoted one is solved again on the pivoting one, which the rest of
//! the solve keeps (native option `pivot_on_failure`). Every factorisation
//! is timed ([`Sqp::solve_detailed`]).
//!
//! ```
//! use nlp::{Solver, StatusKind};
//!
//! let hs071 = nlp::testing::Hs071::new();
//! let solution = sqp::Sqp.solve(&hs071, &nlp::Options::default()).unwrap();
//! assert_eq!(solution.status.kind, StatusKind::Solved);
//! assert!((solution.objective - nlp::testing::F_STAR).abs() < 1e-6);
//! ```
#![warn(missing_docs)]
// Sparse kernels index several arrays by one position; iterators would hide that.
#![allow(clippy::needless_range_loop)]

mod active;
mod conic;
mod eval;
mod filter;
mod kkt;
mod qp;
mod solve;

use std::time::Instant;

use nlp::{
    Availability, Capabilities, Estimate, HessianMode, Multipliers, NativeValue, Nlp, Observer,
    Options, OptionsError, ProblemData, Solution, SolveError, Solver, Status, StatusKind,
};
use sparse::Kind;

pub use solve::{Exit, QpSolver, Settings, DEFAULT_LINEAR_SOLVER, STALL_ITER};

/// The backend's name, also its key in [`nlp::Options::native`].
pub const BACKEND_NAME: &str = "sqp";

/// The pure-Rust SQP backend. Stateless and thread-safe.
#[derive(Debug, Default, Clone, Copy)]
pub struct Sqp;

/// A solution plus the SQP's own accounting.
#[derive(Debug, Clone)]
pub struct Detailed {
    /// The solution as every backend reports it.
    pub solution: Solution,
    /// Seconds in numeric factorisations and triangular solves.
    pub linear_time: f64,
    /// Interior-point iterations summed over all QPs.
    pub qp_iterations: usize,
    /// Numeric factorisations.
    pub factorizations: usize,
    /// The factorisation asked for (`"native-ldl"`, `"multifrontal-ldl"`,
    /// `"suitesparse-ldl"`); the status message says where a failing QP
    /// made the solve go on with the pivoting one.
    pub linear_solver: &'static str,
}

/// The common options mapped onto [`Settings`], then the native ones
/// (`tol`, `acceptable_tol`, `constr_viol_tol`, `max_iter`, `qp_max_iter`,
/// `print_level`, `linear_solver` = `native` | `multifrontal` |
/// `suitesparse`, `qp_solver` = `ipm` | `clarabel`, `restoration_proximal`,
/// `elastic` = `yes` | `no`, `active_set` = `yes` | `no`, `convex_hessian` =
/// `yes` | `no`, `pivot_on_failure` = `yes` | `no`, `threads` = `1` | `2`) on top.
pub fn native_options(options: &Options) -> Result<Settings, OptionsError> {
    options.validate()?;
    if options.hessian == HessianMode::LimitedMemory {
        return Err(OptionsError {
            name: "hessian".into(),
            reason: "the sqp backend uses the exact Hessian only".into(),
        });
    }
    let mut s = Settings::default();
    if let Some(t) = options.tolerance {
        s.tol = t;
    }
    if let Some(t) = options.constraint_tolerance {
        s.constr_viol_tol = t;
    }
    if let Some(k) = options.max_iterations {
        s.max_iter = k;
    }
    s.max_wall_time = options.max_wall_time;
    s.print_level = options.verbosity.min(1);
    for (name, value) in options.native_for(BACKEND_NAME) {
        let bad = |reason: &str| OptionsError {
            name: name.clone(),
            reason: reason.into(),
        };
        let number = |v: &NativeValue| match v {
            NativeValue::Num(x) if x.is_finite() && *x > 0.0 => Ok(*x),
            NativeValue::Int(i) if *i > 0 => Ok(*i as f64),
            _ => Err(bad("expected a positive number")),
        };
        let count = |v: &NativeValue| match v {
            NativeValue::Int(i) if *i >= 0 => Ok(*i as usize),
            _ => Err(bad("expected a non-negative integer")),
        };
        let yes_no = |v: &NativeValue| match v {
            NativeValue::Str(t) if t == "yes" => Ok(true),
            NativeValue::Str(t) if t == "no" => Ok(false),
            _ => Err(bad("expected yes or no")),
        };
        match name.as_str() {
            "tol" => s.tol = number(value)?,
            "acceptable_tol" => s.acceptable_tol = number(value)?,
            "constr_viol_tol" => s.constr_viol_tol = number(value)?,
            "max_iter" => s.max_iter = count(value)?,
            "qp_max_iter" => s.qp_max_iter = count(value)?.max(1),
            "print_level" => s.print_level = count(value)?.min(3) as u8,
            "restoration_proximal" => s.restoration_proximal = Some(number(value)?),
            "elastic" => s.elastic = yes_no(value)?,
            "active_set" => s.active_set = yes_no(value)?,
            "convex_hessian" => s.convex_hessian = yes_no(value)?,
            "pivot_on_failure" => s.pivot_on_failure = yes_no(value)?,
            "threads" => {
                s.threads = match count(value)? {
                    t @ (1 | 2) => t,
                    _ => return Err(bad("expected 1 or 2")),
                }
            }
            "qp_solver" => {
                s.qp_solver = match value {
                    NativeValue::Str(t) if t == "ipm" => QpSolver::Ipm,
                    NativeValue::Str(t) if t == "clarabel" => QpSolver::Clarabel,
                    _ => return Err(bad("expected ipm or clarabel")),
                };
            }
            "linear_solver" => {
                let text = match value {
                    NativeValue::Str(t) => t.as_str(),
                    _ => return Err(bad("expected native, multifrontal or suitesparse")),
                };
                s.linear_solver = match Kind::parse(text) {
                    Some(k) if Kind::available().contains(&k) => k,
                    Some(_) => return Err(bad("this build has no SuiteSparse (the `suitesparse` feature)")),
                    None => return Err(bad("expected native, multifrontal or suitesparse")),
                };
            }
            _ => {
                return Err(bad(
                    "unknown sqp option (known: tol, acceptable_tol, constr_viol_tol, max_iter, qp_max_iter, print_level, linear_solver, qp_solver, restoration_proximal, elastic, active_set, convex_hessian, pivot_on_failure, threads)",
                ))
            }
        }
    }
    Ok(s)
}

fn kind_of(exit: Exit) -> StatusKind {
    match exit {
        Exit::Solved => StatusKind::Solved,
        Exit::Acceptable => StatusKind::Acceptable,
        Exit::Infeasible => StatusKind::Infeasible,
        Exit::IterationLimit => StatusKind::IterationLimit,
        Exit::TimeLimit => StatusKind::TimeLimit,
        Exit::LineSearchFailed | Exit::QpFailed | Exit::Stalled => StatusKind::Numerical,
        Exit::Diverging => StatusKind::Diverging,
        Exit::EvaluationError => StatusKind::EvaluationError,
        Exit::UserStop => StatusKind::UserStop,
    }
}

impl Sqp {
    /// Solves like [`Solver::solve_observed`] and also returns the time in
    /// the linear algebra and the QP iteration counts.
    pub fn solve_detailed(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        observer: &mut dyn Observer,
    ) -> Result<Detailed, SolveError> {
        self.solve_from(nlp, options, None, observer)
    }

    /// [`Sqp::solve_detailed`] with starting multipliers (the signs and
    /// units of [`Solution`]'s), e.g. a coarser grid's moved onto this one.
    pub fn solve_from(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        warm: Option<&Multipliers>,
        observer: &mut dyn Observer,
    ) -> Result<Detailed, SolveError> {
        let settings = native_options(options)?;
        let start = Instant::now();
        let data = ProblemData::gather(nlp, true)?;
        let out =
            solve::solve(nlp, &data, &settings, warm, observer).map_err(SolveError::Backend)?;
        let max_violation = nlp::max_violation(nlp, &out.x).unwrap_or(f64::INFINITY);
        let solution = Solution {
            backend: BACKEND_NAME.into(),
            status: Status {
                kind: kind_of(out.exit),
                raw_code: out.exit.code(),
                raw_name: out.exit.name().into(),
                message: match out.pivoting_from {
                    Some(k) => format!(
                        "{} (pivoting factorisation from iteration {k})",
                        out.message
                    ),
                    None => out.message,
                },
            },
            x: out.x,
            lambda: out.lambda,
            z_lower: out.z_lower,
            z_upper: out.z_upper,
            objective: out.objective,
            max_violation,
            iterations: out.iterations,
            wall_time: start.elapsed().as_secs_f64(),
            callback_time: out.callback_time.as_secs_f64(),
            linear_solver_time: Some(out.linear_time.as_secs_f64()),
            factorization_time: Some(out.factor_time.as_secs_f64()),
            factorizations: Some(out.factorizations),
            qp_iterations: Some(out.qp_iterations),
        };
        Ok(Detailed {
            solution,
            linear_time: out.linear_time.as_secs_f64(),
            qp_iterations: out.qp_iterations,
            factorizations: out.factorizations,
            linear_solver: match settings.linear_solver {
                Kind::Native => "native-ldl",
                Kind::Multifrontal => "multifrontal-ldl",
                Kind::SuiteSparse => "suitesparse-ldl",
            },
        })
    }
}

impl Solver for Sqp {
    fn name(&self) -> &'static str {
        BACKEND_NAME
    }

    fn availability(&self) -> Availability {
        let linear = if Kind::available().contains(&Kind::SuiteSparse) {
            "pure-Rust multifrontal LDLᵀ (1×1/2×2 pivots) + AMD, or on large grids one level of nested dissection with two subtrees in two threads (linear_solver=suitesparse: SuiteSparse LDL 2.2 + AMD 2.4, unpivoted, from libsuitesparse-dev; native: pure-Rust unpivoted LDLᵀ)"
        } else {
            "pure-Rust multifrontal LDLᵀ (1×1/2×2 pivots) + AMD, or on large grids one level of nested dissection with two subtrees in two threads (linear_solver=native: pure-Rust unpivoted LDLᵀ)"
        };
        Availability::Available {
            versions: format!("optcon SQP {}, {linear}", env!("CARGO_PKG_VERSION")),
        }
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            sparse: true,
            exact_hessian: true,
            max_vars: None,
            thread_safe: true,
            warm_multipliers: true,
            kkt_tolerance: Some(Settings::default().tol),
        }
    }

    fn estimate(&self, n_vars: usize, n_constraints: usize) -> Option<Estimate> {
        // Per KKT row, from `bench --backend sqp --grid` (the solve's
        // memory and time per iteration): the sagittal arm's α_cc at
        // N_t = 2048 (20 486 rows) took 44 MiB and 0.48 s per iteration,
        // 2.2 kB and 2.3e-5 s per row; the consistent gait at N_t = 256
        // (5 710 rows) 37 MiB and 0.68 s, 6.7 kB and 1.2e-4 s per row. The
        // gait's figures, the larger, are the guess; time per iteration
        // grows faster than the rows (`vendor-notes.md`).
        let rows = (n_vars + n_constraints) as f64;
        Some(Estimate {
            bytes: rows * 6.7e3,
            seconds_per_iteration: rows * 1.2e-4,
        })
    }

    fn solve_observed(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        observer: &mut dyn Observer,
    ) -> Result<Solution, SolveError> {
        self.solve_detailed(nlp, options, observer)
            .map(|d| d.solution)
    }

    fn solve_warm(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        observer: &mut dyn Observer,
        warm: &Multipliers,
    ) -> Result<Solution, SolveError> {
        self.solve_from(nlp, options, Some(warm), observer)
            .map(|d| d.solution)
    }
}
