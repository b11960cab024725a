//! Solvers, their status and their results.

use crate::{Nlp, Observer, Options};

/// The outcome of a solve, shared by all backends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StatusKind {
    /// Converged to the requested tolerance (Ipopt: "EXIT: Optimal Solution Found.").
    Solved,
    /// Converged to the acceptable tolerance only (Ipopt: "EXIT: Solved To Acceptable Level.").
    Acceptable,
    /// The constraints appear inconsistent (Ipopt: "EXIT: Converged to a point of local infeasibility. Problem may be infeasible.").
    Infeasible,
    /// The iteration limit was reached (Ipopt: "EXIT: Maximum Number of Iterations Exceeded.").
    IterationLimit,
    /// The time limit was reached (Ipopt: "EXIT: Maximum CPU time exceeded.").
    TimeLimit,
    /// The iterates diverged (Ipopt: "EXIT: Iterates diverging; problem might be unbounded.").
    Diverging,
    /// The backend failed numerically: restoration failed, search direction too small,
    /// error in step computation (Ipopt: "EXIT: Restoration Failed!" and kin).
    Numerical,
    /// A callback returned an error, a non-finite value or panicked
    /// (Ipopt: "EXIT: Invalid number in NLP function or derivative detected.").
    EvaluationError,
    /// The observer asked to stop (Ipopt: "EXIT: Stopping optimization at current point as requested by user.").
    UserStop,
    /// Anything else the backend reports.
    Other,
}

impl StatusKind {
    /// A short lower-case name, stable for JSON output (`"solved"`, `"infeasible"`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            StatusKind::Solved => "solved",
            StatusKind::Acceptable => "acceptable",
            StatusKind::Infeasible => "infeasible",
            StatusKind::IterationLimit => "iteration_limit",
            StatusKind::TimeLimit => "time_limit",
            StatusKind::Diverging => "diverging",
            StatusKind::Numerical => "numerical_error",
            StatusKind::EvaluationError => "evaluation_error",
            StatusKind::UserStop => "user_stop",
            StatusKind::Other => "other",
        }
    }

    /// Whether the solution may be used as an optimum.
    pub fn is_success(self) -> bool {
        matches!(self, StatusKind::Solved | StatusKind::Acceptable)
    }
}

/// The shared status plus the backend's own code and name.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// The shared kind.
    pub kind: StatusKind,
    /// The backend's raw return code.
    pub raw_code: i32,
    /// The backend's name for that code (Ipopt: `"Solve_Succeeded"`).
    pub raw_name: String,
    /// Extra detail: which callback failed and why, for instance.
    pub message: String,
}

/// What a solve produced. A failed solve is still a `Solution`: inspect
/// [`Solution::status`] before trusting `x` (see [`Solution::ensure_success`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The backend that produced it.
    pub backend: String,
    /// Final status.
    pub status: Status,
    /// Final iterate.
    pub x: Vec<f64>,
    /// Constraint multipliers λ (sign convention of `L = σf + λᵀg`).
    pub lambda: Vec<f64>,
    /// Multipliers of the lower variable bounds.
    pub z_lower: Vec<f64>,
    /// Multipliers of the upper variable bounds.
    pub z_upper: Vec<f64>,
    /// `f(x)`.
    pub objective: f64,
    /// The largest bound or constraint violation at `x` (absolute).
    pub max_violation: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Wall-clock seconds of the whole solve.
    pub wall_time: f64,
    /// Wall-clock seconds spent inside the NLP callbacks.
    pub callback_time: f64,
    /// Wall-clock seconds in the backend's sparse factorisations and
    /// triangular solves, where the backend measures them (the SQP does;
    /// Ipopt's C interface and NLopt do not report it).
    pub linear_solver_time: Option<f64>,
    /// The part of `linear_solver_time` in numeric factorisations (the
    /// rest is triangular solves and their refinement).
    pub factorization_time: Option<f64>,
    /// Numeric factorisations, where the backend counts them (the SQP).
    pub factorizations: Option<usize>,
    /// Iterations of the QP subproblems summed over the solve, where the
    /// backend solves QPs iteratively (the SQP: interior-point iterations
    /// and active-set corrections).
    pub qp_iterations: Option<usize>,
}

impl Solution {
    /// `Ok(self)` when the status is a success, else an error describing it.
    pub fn ensure_success(self) -> Result<Solution, SolveError> {
        if self.status.kind.is_success() {
            Ok(self)
        } else {
            Err(SolveError::NotConverged {
                kind: self.status.kind,
                raw: self.status.raw_name.clone(),
                message: self.status.message.clone(),
            })
        }
    }
}

/// A solve that could not run (bad input, missing backend) or whose
/// unconverged result was refused by [`Solution::ensure_success`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The backend is not compiled in or its library is missing.
    #[error("backend {backend} is unavailable: {reason}")]
    Unavailable {
        /// Backend name.
        backend: String,
        /// Why, with the package to install.
        reason: String,
    },
    /// A common or native option was rejected.
    #[error(transparent)]
    Options(#[from] crate::OptionsError),
    /// The problem's data are inconsistent (sizes, bounds, structure).
    #[error("invalid problem: {0}")]
    Problem(String),
    /// The backend failed before it could return a status.
    #[error("backend error: {0}")]
    Backend(String),
    /// The solve ran but did not converge.
    #[error("solve did not converge: {} ({raw}) {message}", kind.as_str())]
    NotConverged {
        /// Status kind.
        kind: StatusKind,
        /// Raw status name.
        raw: String,
        /// Detail.
        message: String,
    },
}

/// Whether a backend can run here.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Availability {
    /// Usable, with the native library versions it was built against.
    Available {
        /// Human-readable versions, e.g. "Ipopt 3.11.9, MUMPS 5.5.1".
        versions: String,
    },
    /// Not usable, with the reason (feature off, library missing and the package to install).
    Unavailable {
        /// Why.
        reason: String,
    },
}

/// What a backend can take; the bench and the tests consult these instead of
/// naming backends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capabilities {
    /// Works with sparse derivatives (false: forms dense matrices of NLP size).
    pub sparse: bool,
    /// Uses the exact Hessian callback.
    pub exact_hessian: bool,
    /// Largest number of variables it is sensible to hand it (None: no limit).
    pub max_vars: Option<usize>,
    /// Several solves may run at once in one process without a lock.
    pub thread_safe: bool,
    /// Takes starting multipliers ([`Solver::solve_warm`]); the others start
    /// their multipliers as they always do.
    pub warm_multipliers: bool,
    /// The default of [`crate::Options::tolerance`] where that is a
    /// tolerance on the scaled KKT error, which a smaller value tightens
    /// (Ipopt's `tol`, the SQP's); `None` where it means something else
    /// (SLSQP's relative changes of the objective and the step).
    pub kkt_tolerance: Option<f64>,
}

/// Starting multipliers for a warm start: λ per constraint row, and the
/// lower- and upper-bound multipliers per variable (the signs of
/// [`Solution`]'s).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Multipliers {
    /// Constraint multipliers (length `m`).
    pub lambda: Vec<f64>,
    /// Lower-bound multipliers (length `n`).
    pub z_lower: Vec<f64>,
    /// Upper-bound multipliers (length `n`).
    pub z_upper: Vec<f64>,
}

impl Multipliers {
    /// The multipliers of `solution`.
    pub fn from_solution(solution: &Solution) -> Multipliers {
        Multipliers {
            lambda: solution.lambda.clone(),
            z_lower: solution.z_lower.clone(),
            z_upper: solution.z_upper.clone(),
        }
    }

    /// Whether these multipliers fit a problem of `n` variables and `m`
    /// rows and are finite; `Err` says which entry does not.
    pub fn check(&self, n: usize, m: usize) -> Result<(), String> {
        for (name, values, len) in [
            ("lambda", &self.lambda, m),
            ("z_lower", &self.z_lower, n),
            ("z_upper", &self.z_upper, n),
        ] {
            if values.len() != len {
                return Err(format!(
                    "warm start: {name} has length {}, the problem needs {len}",
                    values.len()
                ));
            }
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "warm start: {name}[{i}] = {} is not finite",
                    values[i]
                ));
            }
        }
        Ok(())
    }
}

/// What a solve of a given size is expected to need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Memory (bytes).
    pub bytes: f64,
    /// Time per iteration (s), rough.
    pub seconds_per_iteration: f64,
}

/// A solver backend.
pub trait Solver {
    /// Short stable name (`"ipopt"`).
    fn name(&self) -> &'static str;
    /// Whether it can run here, and the versions it uses.
    fn availability(&self) -> Availability;
    /// What it can take.
    fn capabilities(&self) -> Capabilities;
    /// The memory and time a problem of `n_vars` variables and
    /// `n_constraints` rows is expected to need, where the backend can say.
    fn estimate(&self, n_vars: usize, n_constraints: usize) -> Option<Estimate> {
        let _ = (n_vars, n_constraints);
        None
    }
    /// Solves `nlp` from its initial point, reporting every iteration to `observer`.
    fn solve_observed(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        observer: &mut dyn Observer,
    ) -> Result<Solution, SolveError>;
    /// Solves `nlp` from its initial point with starting multipliers `warm`
    /// where the backend takes them (`capabilities().warm_multipliers`);
    /// the default ignores them.
    fn solve_warm(
        &self,
        nlp: &dyn Nlp,
        options: &Options,
        observer: &mut dyn Observer,
        warm: &Multipliers,
    ) -> Result<Solution, SolveError> {
        let _ = warm;
        self.solve_observed(nlp, options, observer)
    }
    /// Solves `nlp` from its initial point without an observer.
    fn solve(&self, nlp: &dyn Nlp, options: &Options) -> Result<Solution, SolveError> {
        self.solve_observed(nlp, options, &mut crate::NoObserver)
    }
}

#[cfg(test)]
mod tests {
    use super::Multipliers;

    #[test]
    fn multipliers_are_checked_for_length_and_finiteness() {
        let w = Multipliers {
            lambda: vec![1.0, -2.0],
            z_lower: vec![0.0; 3],
            z_upper: vec![0.5; 3],
        };
        assert_eq!(w.check(3, 2), Ok(()));
        let short = w.check(3, 3).unwrap_err();
        assert!(short.contains("lambda has length 2"), "{short}");
        let bad = Multipliers {
            z_upper: vec![0.5, f64::NAN, 0.5],
            ..w
        };
        let nan = bad.check(3, 2).unwrap_err();
        assert!(nan.contains("z_upper[1]"), "{nan}");
    }
}
