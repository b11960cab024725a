//! The SQP iteration: exact Hessian made convex on the constraints' null
//! space (an augmentation ρ J_Eᵀ J_E, then a diagonal shift, chosen from the
//! KKT inertia), an interior-point QP step, a filter line search with a
//! second-order correction, and a feasibility restoration of elastic QPs
//! when no step is accepted or the linearised constraints are inconsistent.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use nlp::{IterInfo, Observer, ProblemData};
use sparse::Kind;

use crate::active::{self, ActiveSet};
use crate::eval::{Evaluator, Scaling};
use crate::filter::{Filter, Verdict};
use crate::kkt::Kkt;
use crate::qp::{self, QpProblem, QpResult};

/// The settings of one solve (see [`crate::native_options`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Scaled KKT error to stop at (Ipopt's `tol`).
    pub tol: f64,
    /// A line-search failure below this KKT error ends as acceptable.
    pub acceptable_tol: f64,
    /// Largest unscaled constraint violation of a solution.
    pub constr_viol_tol: f64,
    /// Iteration limit.
    pub max_iter: usize,
    /// Wall-clock limit (s).
    pub max_wall_time: Option<f64>,
    /// The factorisation.
    pub linear_solver: Kind,
    /// Iteration limit of each QP.
    pub qp_max_iter: usize,
    /// 0 silent, 1 one line per iteration, 2 also every QP and step, 3 also
    /// every interior-point iteration of a QP.
    pub print_level: u8,
    /// The QP solver.
    pub qp_solver: QpSolver,
    /// The proximal weight of the restoration QPs, relative to ρ; `None`:
    /// 1e-6, which solves the high jump at N_t = 32 (all four variants),
    /// where 1e-3 crawls in restoration.
    pub restoration_proximal: Option<f64>,
    /// A step QP that fails is solved again in elastic mode (an ℓ1 penalty
    /// on the linearised rows' violation, which makes every linearisation
    /// feasible and bounds the multipliers by the penalty) before the
    /// restoration phase. Off by default: on the 22 thesis cases
    /// (`bench --backend ipopt,sqp --option sqp:elastic=yes`) the SQP
    /// converged on 13 with it and on 20 without; the elastic steps of the
    /// muscle arm and the high jump from
    /// their inconsistent first linearisations reach the step box and end
    /// locally infeasible, where restoration's short proximal steps do not.
    /// Nor did it rescue the consistent gait at N_t = 64 with N_k = 33,
    /// whose plain step QPs failed at every iterate.
    pub elastic: bool,
    /// Each step QP is solved first on the previous QP's active set
    /// ([`crate::active`]), the interior-point QP only where that guess
    /// does not settle. On by default: over the 22 thesis cases (`bench
    /// --backend ipopt,sqp --option ipopt:bound_relax_factor=0`, one run
    /// with each setting) both converge on 20 and agree with Ipopt on 17;
    /// with it the SQP took 13.7 s in all against 37.4 s (weightlifting
    /// α_cc fails after 7.0 s instead of 30.1 s; the muscle arm's α_ct took
    /// 1.20 s instead of 0.39 s), and weightlifting α_ct reaches another
    /// local optimum, 13.8 instead of 1.31 (Ipopt: 2196). On the
    /// consistent gait it never settles: its faces are singular.
    pub active_set: bool,
    /// The QPs take the NLP's positive semidefinite modification of the
    /// Hessian ([`nlp::Nlp::convex_hessian_values`]: the transcription
    /// replaces every interval's block by its positive semidefinite part)
    /// where it has one, instead of the exact Hessian. Off by default: the
    /// QPs' matrices become quasi-definite, but the SQP converges linearly
    /// (`bench --backend sqp --option sqp:convex_hessian=yes`: 5 of the 22
    /// thesis cases *solved*, the others *acceptable* or at the iteration
    /// limit; the sagittal arm's α_cc at N_t = 32 in 116 iterations
    /// against 13; see vendor-notes.md).
    pub convex_hessian: bool,
    /// A step QP that fails on an unpivoted factorisation is solved again
    /// on the pivoting one ([`sparse::Kind::Multifrontal`]), which the
    /// rest of the solve keeps ([`crate::kkt::Kkt::use_pivoting`]).
    pub pivot_on_failure: bool,
    /// The most threads of the pivoting factorisation (1 or 2): KKT
    /// matrices of at least 4 096 rows whose grid splits in two are
    /// factorised in two subtrees at once ([`sparse::MultifrontalLdl`]),
    /// with the same results in one thread as in two. Default: 2 where the
    /// machine has more than one core.
    pub threads: usize,
}

/// The iteration limit of the step QPs at infeasible points until one has
/// been solved. The first linearisations, far from feasible, are often
/// inconsistent, and a QP that cannot be solved then ran to the full limit
/// before restoration took over (the consistent gait at N_t = 128: three
/// QPs of 200 iterations in the first two SQP iterations; the first step
/// QP that could be solved took 43).
const FIRST_QP_ITER: usize = 60;

/// The iteration limit of a restoration QP that can still be retried with
/// a larger proximal weight: the gait's restoration QPs with the smallest
/// weight stalled at the full limit of 200, where the retry solved in 12.
const RESTORATION_TRY_ITER: usize = 50;

/// The corrections of an active-set guess before it is given up.
const ACTIVE_MAX_ITER: usize = 5;

/// Feasible iterations in a row without progress after which a solve ends
/// as stalled (`Stall`). Over the 22 thesis cases, the sagittal arm's
/// α_cc at N_t = 64 … 1024 and the consistent gait's α_ct at 64 … 512 the
/// longest run of iterations without the KKT error halving was 12 (the
/// muscle arm's α_ct), feasible or not; weightlifting α_cc went 136
/// iterations without, all infeasible, its objective falling from 20 to 2.2.
/// On the small horizontal arm's α_qj at N_t = 512 the SQP reached the
/// optimum in 3 iterations and then stepped by 2e-9 to 6e-9 with its dual
/// error at a round-off floor of 2e-5 to 3e-5, to the 3 000-iteration limit
/// (79 s; Ipopt ends in a numerical error there).
pub const STALL_ITER: usize = 30;

/// The largest relative change of the objective over a stall's iterations.
const STALL_OBJECTIVE: f64 = 1e-8;

/// Progress of the feasible iterates: a solve has stalled once
/// [`STALL_ITER`] feasible iterations in a row have neither halved the
/// lowest KKT error before them nor moved the objective by more than
/// [`STALL_OBJECTIVE`] (relative). Where the rows' or the gradients'
/// round-off exceeds the tolerance, the KKT error cannot fall below it,
/// and the steps, as small as that round-off, change nothing.
#[derive(Debug, Clone)]
pub(crate) struct Stall {
    record: f64,
    since: usize,
    f_min: f64,
    f_max: f64,
}

impl Default for Stall {
    fn default() -> Stall {
        Stall {
            record: f64::INFINITY,
            since: 0,
            f_min: f64::INFINITY,
            f_max: f64::NEG_INFINITY,
        }
    }
}

impl Stall {
    /// Takes an iterate's KKT error and objective, `feasible` where it
    /// meets the constraint tolerance outside restoration; `true` once the
    /// solve has stalled.
    pub(crate) fn stalled(&mut self, error: f64, objective: f64, feasible: bool) -> bool {
        if !feasible || error < 0.5 * self.record {
            self.record = self.record.min(error);
            self.since = 0;
            (self.f_min, self.f_max) = (objective, objective);
            return false;
        }
        self.since += 1;
        self.f_min = self.f_min.min(objective);
        self.f_max = self.f_max.max(objective);
        self.since >= STALL_ITER
            && self.f_max - self.f_min <= STALL_OBJECTIVE * self.f_max.abs().max(self.f_min.abs())
    }

    /// The lowest KKT error reached.
    pub(crate) fn record(&self) -> f64 {
        self.record
    }
}

/// Which solver takes the QP subproblems.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpSolver {
    /// Our primal-dual interior-point method on [`sparse::Factor`].
    Ipm,
    /// Clarabel (pure Rust, its own LDLᵀ).
    Clarabel,
}

/// Solves a QP: on the active set `guess` first where there is one (see
/// [`crate::active`]), by the QP solver of the settings where that fails.
/// Returns the solution and its active set (`None` in elastic mode).
fn solve_qp(
    settings: &Settings,
    what: &str,
    kkt: &mut Kkt,
    qp: &QpProblem,
    tol: f64,
    guess: Option<&ActiveSet>,
    max_iter: usize,
) -> (QpResult, Option<ActiveSet>) {
    if let (Some(guess), true, None) = (guess, settings.active_set, qp.elastic) {
        match active::solve(kkt, qp, guess, tol, ACTIVE_MAX_ITER) {
            Ok((result, set)) => {
                if settings.print_level > 1 {
                    let [dual, primal, _] = result.residuals;
                    println!(
                        "     {what} QP on an active set of {} (guessed {}): {} factorisations, dual {dual:.1e}, primal {primal:.1e}",
                        set.len(),
                        guess.len(),
                        result.iterations
                    );
                }
                return (result, Some(set));
            }
            Err(why) => {
                if settings.print_level > 1 {
                    println!(
                        "     {what} QP: active set of {} given up: {why}",
                        guess.len()
                    );
                }
            }
        }
    }
    let result = match settings.qp_solver {
        QpSolver::Ipm => qp::solve(kkt, qp, tol, max_iter),
        QpSolver::Clarabel => crate::conic::solve(kkt, qp, tol, max_iter),
    };
    if settings.print_level > 2 {
        for (k, it) in result.trace.iter().enumerate() {
            println!(
                "       {k:3}  dual {:.2e}  primal {:.2e}  mu {:.2e}  sigma {:.2e}  alpha {:.2e} {:.2e}",
                it.dual, it.primal, it.mu, it.centring, it.alpha_primal, it.alpha_dual
            );
        }
    }
    if settings.print_level > 1 {
        let [dual, primal, mu] = result.residuals;
        println!(
            "     {what} QP: {} iterations, tol {tol:.1e}, dual {dual:.1e}, primal {primal:.1e}, mu {mu:.1e}{}",
            result.iterations,
            result.failure.as_ref().map(|f| format!(", failed: {f}")).unwrap_or_default()
        );
    }
    // The next QP's guess, only where it will be used.
    let set = (settings.active_set && result.failure.is_none() && qp.elastic.is_none())
        .then(|| ActiveSet::of(qp, &result));
    (result, set)
}

/// The factorisation a solve starts on, in every build: the pivoting
/// multifrontal LDLᵀ. Before the QPs' box grew (`BOX_GROWTH`), against
/// the unpivoted SuiteSparse LDL (which the
/// `suitesparse` feature makes available, `linear_solver=suitesparse`) it
/// took the 22 thesis cases in 4.56 s against 11.21 s, with 5 955
/// factorisations against 11 900, and every case converged with either
/// (21 of 22; `bench --backend ipopt,sqp --option
/// ipopt:bound_relax_factor=0`, with and without `--option
/// sqp:linear_solver=multifrontal`); on the consistent gait's grids
/// (N_t = 32 … 512) it was 1.1 to 4.4 times Ipopt's time, against 1.9 to
/// 12.1 for SuiteSparse's in an earlier run (see vendor-notes.md, "The
/// pivoting factorisation as the default"). The unpivoted ones need
/// every leading pivot non-zero and lose digits on the late QPs' matrices,
/// which are not quasi-definite; the refinement that recovers them grew
/// with the grid.
pub const DEFAULT_LINEAR_SOLVER: Kind = Kind::Multifrontal;

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            tol: 1e-8,
            acceptable_tol: 1e-6,
            constr_viol_tol: 1e-4,
            max_iter: 3000,
            max_wall_time: None,
            linear_solver: DEFAULT_LINEAR_SOLVER,
            qp_max_iter: 200,
            print_level: 0,
            qp_solver: QpSolver::Ipm,
            restoration_proximal: None,
            elastic: false,
            active_set: true,
            convex_hessian: false,
            pivot_on_failure: true,
            threads: sparse::default_threads(),
        }
    }
}

/// How a solve ended; the raw code and name of [`nlp::Status`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// The scaled KKT error is below `tol`.
    Solved,
    /// The line search failed with the KKT error below `acceptable_tol`.
    Acceptable,
    /// The elastic QP could not reduce the constraint violation.
    Infeasible,
    /// `max_iter` reached.
    IterationLimit,
    /// `max_wall_time` reached.
    TimeLimit,
    /// No step reduced the merit function.
    LineSearchFailed,
    /// The QP subproblem (or the Hessian convexification) failed.
    QpFailed,
    /// The iterates grew without bound.
    Diverging,
    /// A callback failed.
    EvaluationError,
    /// The observer asked to stop.
    UserStop,
    /// Feasible iterates made no progress for [`STALL_ITER`] iterations:
    /// the KKT error did not halve and the objective stayed put.
    Stalled,
}

impl Exit {
    /// The raw code (0 and 1 are successes, negatives failures).
    pub fn code(self) -> i32 {
        match self {
            Exit::Solved => 0,
            Exit::Acceptable => 1,
            Exit::Infeasible => 2,
            Exit::UserStop => 5,
            Exit::IterationLimit => -1,
            Exit::TimeLimit => -4,
            Exit::LineSearchFailed => -2,
            Exit::QpFailed => -3,
            Exit::Diverging => -5,
            Exit::EvaluationError => -6,
            Exit::Stalled => -7,
        }
    }

    /// The raw name.
    pub fn name(self) -> &'static str {
        match self {
            Exit::Solved => "converged",
            Exit::Acceptable => "acceptable",
            Exit::Infeasible => "locally_infeasible",
            Exit::IterationLimit => "iteration_limit",
            Exit::TimeLimit => "time_limit",
            Exit::LineSearchFailed => "line_search_failed",
            Exit::QpFailed => "qp_failed",
            Exit::Diverging => "diverging",
            Exit::EvaluationError => "evaluation_error",
            Exit::UserStop => "user_stop",
            Exit::Stalled => "stalled",
        }
    }
}

/// What a solve produced (unscaled multipliers, Ipopt's sign convention).
#[derive(Debug, Clone)]
pub(crate) struct Outcome {
    pub exit: Exit,
    pub message: String,
    pub x: Vec<f64>,
    pub lambda: Vec<f64>,
    pub z_lower: Vec<f64>,
    pub z_upper: Vec<f64>,
    pub objective: f64,
    pub iterations: usize,
    pub callback_time: Duration,
    pub linear_time: Duration,
    /// The part of `linear_time` in numeric factorisations.
    pub factor_time: Duration,
    pub qp_iterations: usize,
    pub factorizations: usize,
    /// The SQP iteration from which the KKT systems were factorised with
    /// pivoting (see [`Settings::pivot_on_failure`]).
    pub pivoting_from: Option<usize>,
}

/// The largest violation of `lo ≤ v ≤ up` and the ℓ1 sum of violations.
fn violation(v: &[f64], lo: &[f64], up: &[f64]) -> (f64, f64) {
    let (mut max, mut sum) = (0.0f64, 0.0);
    for ((&x, &l), &u) in v.iter().zip(lo).zip(up) {
        if x.is_nan() {
            return (f64::INFINITY, f64::INFINITY);
        }
        let e = (l - x).max(x - u).max(0.0);
        max = max.max(e);
        sum += e;
    }
    (max, sum)
}

/// The ℓ1 violation of the rows linearised along a QP step: `c + J d`
/// against `[lo, up]` (`jd` is the QP's `J d`).
fn linearised_violation(c: &[f64], jd: &[f64], lo: &[f64], up: &[f64]) -> f64 {
    let lin: Vec<f64> = c.iter().zip(jd).map(|(c, j)| c + j).collect();
    violation(&lin, lo, up).1
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// Which rows' dual diagonal the convexity test relaxes: inequality rows
/// (normal mode: the Hessian must be convex on the equalities' null space)
/// or all rows (elastic mode: convex everywhere).
const RELAXED: f64 = 1e6;

struct State {
    x: Vec<f64>,
    f: f64,
    grad: Vec<f64>,
    c: Vec<f64>,
    jac: Vec<f64>,
}

pub(crate) fn solve(
    nlp: &dyn nlp::Nlp,
    data: &ProblemData,
    settings: &Settings,
    warm: Option<&nlp::Multipliers>,
    observer: &mut dyn Observer,
) -> Result<Outcome, String> {
    let start = Instant::now();
    let (n, m) = (data.n, data.m);
    let fixed: Vec<bool> = (0..n).map(|j| data.x_lower[j] == data.x_upper[j]).collect();
    let equality: Vec<bool> = (0..m).map(|i| data.g_lower[i] == data.g_upper[i]).collect();
    let restoration_proximal = settings.restoration_proximal.unwrap_or(1e-6);
    let mut kkt = Kkt::new(
        n,
        m,
        &data.hessian,
        &data.jacobian,
        fixed.clone(),
        &equality,
        settings.linear_solver,
    )
    .map_err(|e| format!("KKT analysis failed: {e}"))?;
    kkt.set_threads(settings.threads);
    let mut eval = Evaluator::new(nlp, &data.jacobian);
    eval.convex = settings.convex_hessian;
    let nnz_h = data.hessian.len();
    // Starting multipliers of the wrong lengths or not finite are ignored.
    let warm = warm.filter(|w| w.check(n, m).is_ok());

    // Start inside the bounds (Ipopt's bound_push and bound_frac, 1e-2),
    // or, with starting multipliers (a start near a solution), only within
    // them: pushed off its active bounds such a start is no longer near.
    let pushed = if warm.is_some() { 0.0 } else { 1e-2 };
    let mut x0 = data.x0.clone();
    for j in 0..n {
        let (lo, up) = (data.x_lower[j], data.x_upper[j]);
        if fixed[j] {
            x0[j] = lo;
            continue;
        }
        let gap = up - lo;
        let push = |b: f64| {
            (pushed * b.abs().max(1.0)).min(if gap.is_finite() {
                pushed * gap
            } else {
                f64::INFINITY
            })
        };
        if lo.is_finite() {
            x0[j] = x0[j].max(lo + push(lo));
        }
        if up.is_finite() {
            x0[j] = x0[j].min(up - push(up));
        }
    }

    let mut outcome = Outcome {
        exit: Exit::EvaluationError,
        message: String::new(),
        x: x0.clone(),
        lambda: vec![0.0; m],
        z_lower: vec![0.0; n],
        z_upper: vec![0.0; n],
        objective: f64::NAN,
        iterations: 0,
        callback_time: Duration::ZERO,
        linear_time: Duration::ZERO,
        factor_time: Duration::ZERO,
        qp_iterations: 0,
        factorizations: 0,
        pivoting_from: None,
    };
    let start_norm = inf_norm(&x0);
    // Every exit but success. A panic in the model (caught by the evaluator)
    // takes precedence, whatever the solve was doing (an `Err` or a NaN at a
    // trial point only rejects that point). A QP or line search that gives
    // up with the iterates a million times farther out than the start is
    // an unbounded problem, not a hard one: on min −x₁ − x₂ the
    // factorisations fail near |x| = 1e12, before the 1e20 divergence test.
    macro_rules! fail {
        ($exit:expr, $msg:expr) => {{
            let msg: String = $msg;
            let (exit, message) = match eval.panicked.take() {
                Some(panic) => (Exit::EvaluationError, panic),
                None if matches!($exit, Exit::QpFailed | Exit::LineSearchFailed)
                    && inf_norm(&outcome.x) > DIVERGED * (1.0 + start_norm) =>
                {
                    (
                        Exit::Diverging,
                        format!(
                            "iterates grew to |x| = {:.1e} from {start_norm:.1e} at the start: the problem may be unbounded ({})",
                            inf_norm(&outcome.x),
                            msg
                        ),
                    )
                }
                None => ($exit, msg),
            };
            outcome.exit = exit;
            outcome.message = message;
            outcome.callback_time = eval.time;
            outcome.linear_time = kkt.time;
            outcome.factor_time = kkt.factor_time;
            outcome.factorizations = kkt.factorizations;
            return Ok(outcome);
        }};
    }
    macro_rules! eval_or_fail {
        ($e:expr) => {
            match $e {
                Ok(v) => v,
                Err(msg) => fail!(Exit::EvaluationError, msg),
            }
        };
    }

    // Evaluate at the start and fix the scaling.
    let mut s = State {
        x: x0,
        f: 0.0,
        grad: vec![0.0; n],
        c: vec![0.0; m],
        jac: vec![0.0; data.jacobian.len()],
    };
    s.f = eval_or_fail!(eval.objective(&s.x));
    eval_or_fail!(eval.gradient(&s.x, &mut s.grad));
    eval_or_fail!(eval.constraints(&s.x, &mut s.c));
    eval_or_fail!(eval.jacobian(&s.x, &mut s.jac));
    let jac_rows: Vec<usize> = data.jacobian.iter().map(|&(r, _)| r).collect();
    eval.scaling = Scaling::from_gradients(&s.grad, m, &jac_rows, &s.jac);
    let sf = eval.scaling.objective;
    let sg = eval.scaling.rows.clone();
    let scale_state = |s: &mut State, eval: &Evaluator| {
        s.f *= sf;
        s.grad.iter_mut().for_each(|g| *g *= sf);
        s.c.iter_mut().zip(&sg).for_each(|(c, k)| *c *= k);
        eval.scale_jacobian(&mut s.jac);
    };
    scale_state(&mut s, &eval);
    let r_lo: Vec<f64> = data.g_lower.iter().zip(&sg).map(|(v, k)| v * k).collect();
    let r_up: Vec<f64> = data.g_upper.iter().zip(&sg).map(|(v, k)| v * k).collect();
    let inequality: Vec<bool> = (0..m).map(|i| r_lo[i] != r_up[i]).collect();
    // A tenth of the constraint tolerance, in scaled units, for every row of the QPs.
    let row_tol: Vec<f64> = sg
        .iter()
        .map(|k| 0.1 * settings.constr_viol_tol * k)
        .collect();

    let mut lambda = vec![0.0; m];
    let (mut zl, mut zu) = (vec![0.0; n], vec![0.0; n]);
    // Starting multipliers, scaled as the outcome's are unscaled below.
    if let Some(w) = warm {
        for i in 0..m {
            lambda[i] = w.lambda[i] * sf / sg[i];
        }
        for j in 0..n {
            zl[j] = w.z_lower[j].max(0.0) * sf;
            zu[j] = w.z_upper[j].max(0.0) * sf;
        }
    }
    let mut hess = vec![0.0; nnz_h];
    // The objective's Hessian, filled (and allocated) only where the
    // Lagrangian's needs a large shift (see OBJECTIVE_HESSIAN_SHIFT).
    let mut hess_f: Vec<f64> = Vec::new();
    let theta_floor = 1e-2 * settings.tol * (m.max(1) as f64);
    let mut filter = Filter::new(violation(&s.c, &r_lo, &r_up).1, theta_floor);
    let mut acceptable_streak = 0usize;
    let mut stall = Stall::default();
    let mut restoring = false;
    let mut restoration_entry = 0.0f64;
    let mut restoration_steps = 0usize;
    let mut last_convex = Convexity::START;
    let mut step_norm = f64::NAN;
    let mut qp_tol = f64::INFINITY;
    // The QPs' box, in units of 1 + |x_j| (see BOX_GROWTH).
    let mut box_scale = BOX;
    // Whether the last regular step was a full one that reached the box.
    let mut reached_last = false;
    // The active set of the last step's QP, the next one's first guess.
    let mut guess: Option<ActiveSet> = None;
    let mut solved_one = false;
    let mut elastic_nu = ELASTIC_MIN;
    let (mut d_lo, mut d_up) = (vec![0.0; n], vec![0.0; n]);
    let mut grad_l = vec![0.0; n];
    let mut trial = State {
        x: vec![0.0; n],
        f: 0.0,
        grad: vec![0.0; n],
        c: vec![0.0; m],
        jac: vec![0.0; data.jacobian.len()],
    };

    for iteration in 0.. {
        outcome.iterations = iteration;
        // The scaled KKT error at (x, λ, z), as Ipopt measures it.
        let shape = Shape {
            data,
            fixed: &fixed,
            inequality: &inequality,
            r_lo: &r_lo,
            r_up: &r_up,
        };
        let (error, dual, compl) = kkt_error(&shape, &s, &lambda, &zl, &zu, &mut grad_l);
        let (primal, viol_l1) = violation(&s.c, &r_lo, &r_up);
        let unscaled_viol = data
            .g_lower
            .iter()
            .zip(&data.g_upper)
            .zip(&s.c)
            .zip(&sg)
            .map(|(((&lo, &up), &c), &k)| {
                let g = c / k;
                (lo - g).max(g - up).max(0.0)
            })
            .fold(0.0f64, f64::max);

        outcome.x.copy_from_slice(&s.x);
        outcome.objective = s.f / sf;
        for i in 0..m {
            outcome.lambda[i] = lambda[i] * sg[i] / sf;
        }
        for j in 0..n {
            outcome.z_lower[j] = zl[j] / sf;
            outcome.z_upper[j] = zu[j] / sf;
        }
        outcome.callback_time = eval.time;
        outcome.linear_time = kkt.time;
        outcome.factor_time = kkt.factor_time;
        outcome.factorizations = kkt.factorizations;

        if settings.print_level > 0 {
            if iteration % 10 == 0 {
                println!("iter    objective      inf_pr   inf_du    compl      ||d||");
            }
            println!(
                "{iteration:4} {:14.7e} {primal:8.2e} {dual:8.2e} {compl:8.2e} {step_norm:8.2e}{}",
                outcome.objective,
                if restoring { " r" } else { "" }
            );
        }
        let info = IterInfo {
            iteration,
            objective: outcome.objective,
            infeasibility: unscaled_viol,
            dual_infeasibility: dual,
            step: step_norm,
            restoration: restoring,
        };
        if let Some(panic) = eval.panicked.take() {
            fail!(Exit::EvaluationError, panic);
        }
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            observer.on_iteration(&info)
        })) {
            Ok(ControlFlow::Break(())) => fail!(Exit::UserStop, "stopped by the observer".into()),
            Ok(ControlFlow::Continue(())) => {}
            Err(panic) => fail!(
                Exit::EvaluationError,
                format!("observer panicked: {}", crate::eval::panic_text(&*panic))
            ),
        }
        if error <= settings.tol && unscaled_viol <= settings.constr_viol_tol {
            outcome.exit = Exit::Solved;
            return Ok(outcome);
        }
        // Ipopt's acceptable termination: 15 iterations in a row below acceptable_tol.
        if error <= settings.acceptable_tol && unscaled_viol <= settings.constr_viol_tol {
            acceptable_streak += 1;
            if acceptable_streak >= 15 {
                outcome.exit = Exit::Acceptable;
                outcome.message = format!(
                    "15 iterations at KKT error below {:.0e}",
                    settings.acceptable_tol
                );
                return Ok(outcome);
            }
        } else {
            acceptable_streak = 0;
        }
        let feasible = unscaled_viol <= settings.constr_viol_tol && !restoring;
        if stall.stalled(error, outcome.objective, feasible) {
            fail!(
                Exit::Stalled,
                format!(
                    "{STALL_ITER} feasible iterations without progress: the KKT error stays at {error:.2e} (lowest {:.2e}) and the objective within {STALL_OBJECTIVE:.0e}; round-off may keep it above the tolerance",
                    stall.record()
                )
            )
        }
        if iteration >= settings.max_iter {
            fail!(
                Exit::IterationLimit,
                format!("{} iterations, KKT error {error:.2e}", settings.max_iter)
            );
        }
        if let Some(limit) = settings.max_wall_time {
            if start.elapsed().as_secs_f64() > limit {
                fail!(
                    Exit::TimeLimit,
                    format!("{limit} s elapsed, KKT error {error:.2e}")
                );
            }
        }
        if inf_norm(&s.x) > 1e20 {
            fail!(Exit::Diverging, "iterates exceed 1e20".into());
        }

        // The QP's data.
        eval_or_fail!(eval.hessian(&s.x, &lambda, &mut hess));
        for j in 0..n {
            let radius = box_scale * (1.0 + s.x[j].abs());
            d_lo[j] = (data.x_lower[j] - s.x[j]).max(-radius);
            d_up[j] = (data.x_upper[j] - s.x[j]).min(radius);
        }
        // Never looser than before: where the QP's multipliers are what keeps
        // the KKT error up (the consistent gait at its optimum: dual 2e-4,
        // then 4e-7 complementarity, in turn), a tolerance from that error
        // alone would never tighten. (At most 1e-6, but never below a
        // tenth of the solve's own tolerance, however loose that is.)
        qp_tol = (0.01 * error)
            .min(1e-6)
            .max(0.1 * settings.tol)
            .max(1e-13)
            .min(qp_tol);

        let rounding = 1e-14 * s.f.abs().max(1.0) + 1e-14 * viol_l1;
        // Only a point that meets the constraint tolerance is feasible
        // enough for the objective alone to judge steps from it: a step
        // that removes a violation above it (2.3e-8 against 1e-8 on the
        // sagittal arm's α_qj) raises φ and was cut to nothing by Armijo.
        filter.theta_floor = if unscaled_viol <= settings.constr_viol_tol {
            theta_floor
        } else {
            0.0
        };

        // The QP step, then the filter line search with one second-order
        // correction; restoration when the QP fails or no step is accepted.
        let mut taken: Option<(f64, Vec<f64>, QpResult, Option<ActiveSet>)> = None;
        let mut regular = false;
        let mut trial_error: Option<String> = None;
        let mut qp_failure: Option<String> = None;
        if !restoring {
            let pinned: Vec<bool> = (0..n)
                .map(|j| {
                    (data.x_lower[j].is_finite() && zl[j] > s.x[j] - data.x_lower[j])
                        || (data.x_upper[j].is_finite() && zu[j] > data.x_upper[j] - s.x[j])
                })
                .collect();
            let active_rows: Vec<bool> = (0..m)
                .map(|i| {
                    inequality[i]
                        && ((lambda[i] < 0.0 && s.c[i] - r_lo[i] < -lambda[i])
                            || (lambda[i] > 0.0 && r_up[i] - s.c[i] < lambda[i]))
                })
                .collect();
            match convexify(
                &mut kkt,
                &hess,
                &s.jac,
                &pinned,
                &active_rows,
                &inequality,
                last_convex,
            ) {
                Ok(found) => last_convex = found,
                Err(msg) => fail!(Exit::QpFailed, msg),
            }
            // A Lagrangian that takes a shift above OBJECTIVE_HESSIAN_SHIFT
            // to be convex gives a QP of steps too short to matter: the
            // objective's Hessian (λ = 0) takes its place where it needs
            // the smaller shift.
            let mut objective_hessian = false;
            if last_convex.shift > OBJECTIVE_HESSIAN_SHIFT {
                hess_f.resize(nnz_h, 0.0);
                eval_or_fail!(eval.hessian(&s.x, &vec![0.0; m], &mut hess_f));
                match convexify(
                    &mut kkt,
                    &hess_f,
                    &s.jac,
                    &pinned,
                    &active_rows,
                    &inequality,
                    Convexity::START,
                ) {
                    Ok(found) if found.shift < last_convex.shift => {
                        last_convex = found;
                        objective_hessian = true;
                    }
                    _ => kkt.set_base(&hess, last_convex.shift, &s.jac, last_convex.rho),
                }
            }
            if settings.print_level > 1 {
                println!(
                    "     convexified: rho {:.1e}, shift {:.1e}{}{}",
                    last_convex.rho,
                    last_convex.shift,
                    if last_convex.null_space {
                        " (convex on the null space)"
                    } else {
                        ""
                    },
                    if objective_hessian {
                        " (the objective's Hessian)"
                    } else {
                        ""
                    }
                );
            }
            let mut elastic = None;
            let problem = QpProblem {
                grad: &s.grad,
                c: &s.c,
                d_lo: &d_lo,
                d_up: &d_up,
                r_lo: &r_lo,
                r_up: &r_up,
                elastic,
                row_tol: Some(&row_tol),
            };
            let (mut qp, mut qp_set) = solve_qp(
                settings,
                "step",
                &mut kkt,
                &problem,
                qp_tol,
                guess.as_ref(),
                // At a feasible point d = 0 meets the linearisation: no cap.
                if solved_one || viol_l1 <= theta_floor {
                    settings.qp_max_iter
                } else {
                    settings.qp_max_iter.min(FIRST_QP_ITER)
                },
            );
            outcome.qp_iterations += qp.iterations;
            // A step QP that fails on the unpivoted factorisation with its
            // whole iteration budget is solved again on the pivoting one,
            // which the rest of the solve keeps.
            let full_budget = solved_one || viol_l1 <= theta_floor;
            if qp.failure.is_some() && full_budget && settings.pivot_on_failure {
                match kkt.use_pivoting() {
                    Ok(true) => {
                        if settings.print_level > 0 {
                            println!(
                                "     step QP failed ({}): the KKT systems are factorised with pivoting from here on",
                                qp.failure.as_deref().unwrap_or_default()
                            );
                        }
                        outcome.pivoting_from = Some(iteration);
                        let (retry, retry_set) = solve_qp(
                            settings,
                            "pivoted step",
                            &mut kkt,
                            &problem,
                            qp_tol,
                            guess.as_ref(),
                            settings.qp_max_iter,
                        );
                        outcome.qp_iterations += retry.iterations;
                        (qp, qp_set) = (retry, retry_set);
                    }
                    Ok(false) => {}
                    Err(e) => fail!(Exit::QpFailed, format!("the pivoting factorisation: {e}")),
                }
            }
            // At a feasible point d = 0 meets the linearisation, so a step QP
            // that fails there fails numerically. On weightlifting α_cc the
            // failing QPs' solves had componentwise backward errors of 3e-5
            // to 2e-4 from the second iteration on: the unpivoted
            // factorisation had lost its accuracy. Such a QP (which the
            // pivoting factorisation, above, could not solve either) is
            // solved again with 100 times the dual regularisation, which is
            // kept for the rest of the solve. If no retry is solved, the
            // first QP's failure stands and the regularisation is restored.
            if qp.failure.is_some() && viol_l1 <= theta_floor {
                let before = kkt.dual_reg;
                while kkt.raise_dual_reg() {
                    let (retry, retry_set) = solve_qp(
                        settings,
                        "regularised step",
                        &mut kkt,
                        &problem,
                        qp_tol,
                        None,
                        settings.qp_max_iter,
                    );
                    outcome.qp_iterations += retry.iterations;
                    if retry.failure.is_none() {
                        (qp, qp_set) = (retry, retry_set);
                        break;
                    }
                }
                if qp.failure.is_some() {
                    kkt.dual_reg = before;
                }
            }
            solved_one |= qp.failure.is_none();
            // A QP that fails is solved again in elastic mode, before restoration.
            if qp.failure.is_some() && settings.elastic {
                let nu = elastic_nu.max(10.0 * inf_norm(&lambda));
                if let Some((e, nu)) = elastic_step(
                    settings,
                    &mut kkt,
                    problem,
                    nu,
                    viol_l1,
                    qp_tol,
                    &mut outcome,
                ) {
                    qp = e;
                    qp_set = None;
                    elastic = Some(nu);
                    elastic_nu = nu;
                }
            }
            filter.nu = 1.1 * inf_norm(&qp.lambda);
            if qp.failure.is_none() {
                let slope: f64 = s.grad.iter().zip(&qp.d).map(|(g, d)| g * d).sum();
                let tiny = inf_norm(&qp.d) <= 1e-15 * (1.0 + inf_norm(&s.x));
                let mut alpha = 1.0;
                let mut tried_soc = false;
                while alpha >= ALPHA_MIN {
                    // A trial point where the model fails (a NaN, an error) is
                    // rejected like one that increases both measures.
                    let (f_t, theta_t) = try_point(
                        &mut eval, &s.x, &qp.d, alpha, &fixed, sf, &sg, &r_lo, &r_up, &mut trial,
                    )
                    .unwrap_or_else(|e| {
                        trial_error = Some(e);
                        (f64::INFINITY, f64::INFINITY)
                    });
                    let verdict = if tiny {
                        Verdict::Armijo
                    } else {
                        filter.judge(viol_l1, s.f, slope, alpha, theta_t, f_t, rounding)
                    };
                    if verdict != Verdict::Rejected {
                        if verdict == Verdict::Decrease {
                            filter.add(viol_l1, s.f);
                        }
                        trial.f = f_t;
                        taken = Some((alpha, qp.d.clone(), qp.clone(), qp_set.clone()));
                        regular = true;
                        break;
                    }
                    if alpha == 1.0 && !tried_soc && theta_t >= viol_l1 && theta_t.is_finite() {
                        tried_soc = true;
                        // Second-order correction: the constraints re-linearised at x + d.
                        let c_soc: Vec<f64> =
                            trial.c.iter().zip(&qp.jd).map(|(c, j)| c - j).collect();
                        let problem = QpProblem {
                            grad: &s.grad,
                            c: &c_soc,
                            d_lo: &d_lo,
                            d_up: &d_up,
                            r_lo: &r_lo,
                            r_up: &r_up,
                            elastic,
                            row_tol: Some(&row_tol),
                        };
                        let (soc, soc_set) = solve_qp(
                            settings,
                            "correction",
                            &mut kkt,
                            &problem,
                            qp_tol,
                            qp_set.as_ref(),
                            settings.qp_max_iter,
                        );
                        outcome.qp_iterations += soc.iterations;
                        if soc.failure.is_none() {
                            let (f_s, theta_s) = eval_or_fail!(try_point(
                                &mut eval, &s.x, &soc.d, 1.0, &fixed, sf, &sg, &r_lo, &r_up,
                                &mut trial
                            ));
                            let verdict =
                                filter.judge(viol_l1, s.f, slope, 1.0, theta_s, f_s, rounding);
                            if verdict != Verdict::Rejected {
                                if verdict == Verdict::Decrease {
                                    filter.add(viol_l1, s.f);
                                }
                                trial.f = f_s;
                                taken = Some((1.0, soc.d.clone(), soc, soc_set));
                                regular = true;
                                break;
                            }
                        }
                    }
                    alpha *= 0.5;
                }
            } else {
                qp_failure = qp.failure.clone();
            }
            if taken.is_none()
                && error <= settings.acceptable_tol
                && unscaled_viol <= settings.constr_viol_tol
            {
                fail!(
                    Exit::Acceptable,
                    format!("no further progress at KKT error {error:.2e}")
                );
            }
            if taken.is_none() && viol_l1 <= theta_floor {
                // Stalled at a feasible point: judge it with least-squares
                // multipliers, which do not depend on the QP's accuracy.
                if let Some((l2, zl2, zu2)) =
                    least_squares_multipliers(&mut kkt, &shape, &s, &zl, &zu, nnz_h)
                {
                    let (e2, _, _) = kkt_error(&shape, &s, &l2, &zl2, &zu2, &mut grad_l);
                    if e2 <= settings.acceptable_tol && unscaled_viol <= settings.constr_viol_tol {
                        for i in 0..m {
                            outcome.lambda[i] = l2[i] * sg[i] / sf;
                        }
                        for j in 0..n {
                            outcome.z_lower[j] = zl2[j] / sf;
                            outcome.z_upper[j] = zu2[j] / sf;
                        }
                        let (exit, what) = if e2 <= settings.tol {
                            (Exit::Solved, "")
                        } else {
                            (Exit::Acceptable, "acceptable: ")
                        };
                        outcome.message = format!("{what}KKT error {e2:.2e} with least-squares multipliers (QP multipliers: {error:.2e})");
                        fail!(exit, outcome.message.clone());
                    }
                }
                // No step from QPs that were solved, perhaps only to their
                // best iterate, whose steps can then be wrong for the
                // reason above (the sagittal arm's α_qj at N_t = 64: step
                // QPs stuck at dual residuals of 2e-3 for 200 iterations).
                // The iteration is repeated with 100 times the dual
                // regularisation, until it reaches its largest.
                if qp_failure.is_none() && kkt.raise_dual_reg() {
                    if settings.print_level > 1 {
                        println!(
                            "     no step: the dual regularisation raised to {:.0e}",
                            kkt.dual_reg
                        );
                    }
                    continue;
                }
                match qp_failure {
                    Some(why) => fail!(Exit::QpFailed, format!("QP failed at a feasible point: {why}")),
                    None => fail!(
                        Exit::LineSearchFailed,
                        format!(
                            "no step decreases the objective at a feasible point (KKT error {error:.2e}){}",
                            trial_error.map(|e| format!("; a trial point failed: {e}")).unwrap_or_default()
                        )
                    ),
                }
            }
            if taken.is_none() {
                restoring = true;
                restoration_entry = viol_l1;
                restoration_steps = 0;
                filter.add(viol_l1, s.f);
            }
        }
        if restoring {
            restoration_steps += 1;
            if restoration_steps > MAX_RESTORATION {
                let removed = 1.0 - viol_l1 / restoration_entry;
                if removed < RESTORATION_PROGRESS {
                    fail!(
                        Exit::Infeasible,
                        format!("the restoration phase removed {:.1} % of the violation in {MAX_RESTORATION} steps (now {viol_l1:.3e} scaled, l1): a point of local infeasibility", 100.0 * removed)
                    );
                }
                fail!(
                    Exit::LineSearchFailed,
                    format!("the restoration phase did not return to the filter in {MAX_RESTORATION} steps (violation {viol_l1:.3e} scaled, l1)")
                );
            }
            // Feasibility restoration: elastic QPs without the objective,
            // steps that reduce the violation θ (Armijo on θ).
            let nu = RESTORATION_PENALTY;
            let zero = vec![0.0; n];
            // Gauss–Newton on the equalities (the augmentation ρ J_Eᵀ J_E) plus
            // a proximal term, not the Lagrangian's curvature.
            let rho = last_convex.rho.max(1.0);
            // Only the real bounds: the proximal term keeps the step short.
            let real_lo: Vec<f64> = (0..n).map(|j| data.x_lower[j] - s.x[j]).collect();
            let real_up: Vec<f64> = (0..n).map(|j| data.x_upper[j] - s.x[j]).collect();
            let problem = QpProblem {
                grad: &zero,
                c: &s.c,
                d_lo: &real_lo,
                d_up: &real_up,
                r_lo: &r_lo,
                r_up: &r_up,
                elastic: Some(nu),
                row_tol: None,
            };
            // A small proximal weight takes long steps, but leaves the
            // KKT matrix nearly singular on the equalities' null space,
            // where the factorisation can lose all accuracy (the gait at
            // N_t = 16: residuals of 1e-3 that refinement cannot remove).
            // A failed QP is retried with 100 times the weight.
            let mut proximal = restoration_proximal;
            let qp = loop {
                kkt.set_base(&vec![0.0; nnz_h], proximal * rho, &s.jac, rho);
                let (qp, _) = solve_qp(
                    settings,
                    "restoration",
                    &mut kkt,
                    &problem,
                    qp_tol.max(1e-10),
                    None,
                    if proximal < MAX_PROXIMAL {
                        settings.qp_max_iter.min(RESTORATION_TRY_ITER)
                    } else {
                        settings.qp_max_iter
                    },
                );
                outcome.qp_iterations += qp.iterations;
                match &qp.failure {
                    None => break qp,
                    Some(_) if proximal < MAX_PROXIMAL => proximal *= 100.0,
                    Some(why) => {
                        fail!(Exit::QpFailed, format!("restoration QP failed: {why}"))
                    }
                }
            };
            let theta_lin = linearised_violation(&s.c, &qp.jd, &r_lo, &r_up);
            if theta_lin >= (1.0 - 1e-6) * viol_l1 {
                fail!(
                    Exit::Infeasible,
                    format!("restoration converged to a point of local infeasibility (violation {viol_l1:.3e} scaled, l1)")
                );
            }
            let mut alpha = 1.0;
            while alpha >= ALPHA_MIN {
                let (f_t, theta_t) = eval_or_fail!(try_point(
                    &mut eval, &s.x, &qp.d, alpha, &fixed, sf, &sg, &r_lo, &r_up, &mut trial
                ));
                if theta_t <= viol_l1 - 1e-4 * alpha * (viol_l1 - theta_lin) {
                    trial.f = f_t;
                    if theta_t <= 0.9 * restoration_entry
                        && filter.judge(f64::INFINITY, f64::INFINITY, 0.0, alpha, theta_t, f_t, 0.0)
                            != Verdict::Rejected
                    {
                        restoring = false;
                    }
                    // Keep the multipliers: the restoration QP's are not the NLP's.
                    let mut keep = qp.clone();
                    keep.lambda.copy_from_slice(&lambda);
                    keep.z_lo.copy_from_slice(&zl);
                    keep.z_up.copy_from_slice(&zu);
                    taken = Some((alpha, qp.d.clone(), keep, None));
                    break;
                }
                alpha *= 0.5;
            }
            if taken.is_none() {
                fail!(
                    Exit::LineSearchFailed,
                    format!("restoration cannot reduce the violation ({viol_l1:.3e} scaled, l1)")
                );
            }
        }
        let (alpha, step, multipliers, set) = taken.expect("a step or an early return");
        if regular {
            let before = box_scale;
            let reached = reached_box(&step, &d_lo, &d_up, &s.x, data);
            box_scale = next_box(box_scale, alpha, reached && reached_last);
            reached_last = reached && alpha == 1.0;
            if settings.print_level > 1 && box_scale != before {
                println!("     box: {before:.1e} -> {box_scale:.1e} (times 1 + |x|)");
            }
        }
        guess = set;
        step_norm = alpha * inf_norm(&step);
        if settings.print_level > 1 {
            println!("     step: alpha {alpha:.2e}, |d| {:.2e}", inf_norm(&step));
        }
        // The QP's multipliers in full; the box's own are not the NLP's.
        lambda.copy_from_slice(&multipliers.lambda);
        for j in 0..n {
            let real_lo = data.x_lower[j] - s.x[j] >= d_lo[j];
            let real_up = data.x_upper[j] - s.x[j] <= d_up[j];
            zl[j] = if real_lo { multipliers.z_lo[j] } else { 0.0 };
            zu[j] = if real_up { multipliers.z_up[j] } else { 0.0 };
        }
        std::mem::swap(&mut s.x, &mut trial.x);
        std::mem::swap(&mut s.c, &mut trial.c);
        s.f = trial.f;
        eval_or_fail!(eval.gradient(&s.x, &mut s.grad));
        eval_or_fail!(eval.jacobian(&s.x, &mut s.jac));
        s.grad.iter_mut().for_each(|g| *g *= sf);
        eval.scale_jacobian(&mut s.jac);
    }
    unreachable!("the iteration loop returns")
}

/// The step QP in elastic mode (see [`Settings::elastic`]), for a plain QP
/// that failed (inconsistent linearisations, or multipliers that grow
/// without bound where the rows are nearly dependent). The penalty starts
/// at `nu` and grows tenfold while the multipliers press on it and each
/// rise removes a tenth more of the linearised violation; `viol_l1` is the
/// current ℓ1 violation, `tol` the QPs' tolerance. Returns the solution
/// and its penalty, or `None` when the first elastic QP fails too.
fn elastic_step(
    settings: &Settings,
    kkt: &mut Kkt,
    mut problem: QpProblem,
    mut nu: f64,
    viol_l1: f64,
    tol: f64,
    outcome: &mut Outcome,
) -> Option<(QpResult, f64)> {
    let mut last: Option<(QpResult, f64, f64)> = None;
    loop {
        problem.elastic = Some(nu);
        let (e, _) = solve_qp(
            settings,
            "elastic step",
            kkt,
            &problem,
            tol,
            None,
            settings.qp_max_iter,
        );
        outcome.qp_iterations += e.iterations;
        if e.failure.is_some() {
            break;
        }
        let lin_viol = linearised_violation(problem.c, &e.jd, problem.r_lo, problem.r_up);
        if matches!(&last, Some((_, _, before)) if lin_viol > 0.9 * before) {
            break;
        }
        let pressed = inf_norm(&e.lambda) >= 0.5 * nu;
        last = Some((e, nu, lin_viol));
        if !pressed || lin_viol <= 1e-2 * viol_l1 || nu >= ELASTIC_MAX {
            break;
        }
        nu *= 10.0;
    }
    last.map(|(e, nu, _)| (e, nu))
}

/// What [`convexify`] chose: the augmentation ρ, the shift δ, and whether
/// the null-space test passed instead of a positive definite `B̃`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Convexity {
    rho: f64,
    shift: f64,
    null_space: bool,
}

impl Convexity {
    /// Before the first test: ρ one step above its least, so the first
    /// test tries `RHO_MIN`.
    const START: Convexity = Convexity {
        rho: RHO_MIN * 10.0,
        shift: 0.0,
        null_space: false,
    };
}

/// The augmentation and shift of `B̃ = B + ρ J_Eᵀ J_E + δ I`, and whether
/// the null-space test passed instead. First `B̃` positive definite (the
/// KKT matrix with every inactive row relaxed has inertia `(n, m)`), which
/// makes the QPs' KKT matrices quasi-definite and their unpivoted LDLᵀ
/// stable: ρ grows (B positive definite on the
/// equalities' null space needs no shift, by Finsler's lemma). Where no ρ
/// up to `RHO_MAX` passes, the KKT matrix itself, equality rows not
/// relaxed, is tested at ρ = `RHO_MIN`: inertia `(n, m)` says `B` is
/// convex on the null space, and the QP is solved without a shift, its
/// `B̃` indefinite elsewhere (the pivots' signs are the inertia whatever
/// the order, by Sylvester's law, wherever the unpivoted LDLᵀ exists).
/// Only where that fails too does `δ` follow Ipopt's schedule. Where the
/// null-space test passed at the last iterate, it comes right after
/// ρ = `RHO_MIN` (the rest of ρ's range follows only where it fails).
/// Leaves the base at `B̃`.
///
/// The null-space test is not the first: its KKT matrices are not
/// quasi-definite, and with it first the muscle arm's α_ct and the gait
/// ended "infeasible" and weightlifting α_cc took 1 522 iterations (19 of
/// the 22 thesis cases converged). As the second test it took the
/// sagittal arm's α_cc at N_t = 2048, where ρ = 1e6 left 17 negative
/// eigenvalues and the shifts made convergence linear, from 62 to 19
/// iterations, and the high jump with T = 0.4 s from 104 to 25; the other
/// thesis cases kept their statuses (`bench --backend sqp`).
#[allow(clippy::too_many_arguments)]
fn convexify(
    kkt: &mut Kkt,
    hess: &[f64],
    jac: &[f64],
    pinned: &[bool],
    active_rows: &[bool],
    inequality: &[bool],
    last: Convexity,
) -> Result<Convexity, String> {
    let (n, m) = (kkt.n, kkt.m);
    // Variables on an active bound leave the null space the test asks
    // about; active inequality rows restrict it like equalities.
    let sigma: Vec<f64> = pinned
        .iter()
        .map(|&p| if p { RELAXED } else { 0.0 })
        .collect();
    let relax: Vec<f64> = active_rows
        .iter()
        .map(|&a| if a { 0.0 } else { RELAXED })
        .collect();
    let pd = |kkt: &mut Kkt, rho: f64, shift: f64, relax: &[f64], static_rows: Option<&[bool]>| {
        kkt.set_base(hess, shift, jac, rho);
        matches!(kkt.factor_for_inertia(&sigma, relax, static_rows), Ok(i) if i.positive == n && i.negative == m)
    };
    let (last_rho, last_shift) = (last.rho, last.shift);
    let ladder = |kkt: &mut Kkt, from: f64, to: f64| {
        let mut rho = from;
        while rho <= to {
            if pd(kkt, rho, 0.0, &relax, None) {
                return Some(rho);
            }
            rho *= 10.0;
        }
        None
    };
    let passed = |rho| {
        Ok(Convexity {
            rho,
            shift: 0.0,
            null_space: false,
        })
    };
    // Try a smaller augmentation than last time first, so ρ can come down.
    // Where the null-space test passed last time (no ρ up to RHO_MAX did),
    // only ρ = RHO_MIN is tried before that test, and the rest of ρ's
    // range only where it fails: on the fine grids the test passes again
    // and again, and the six factorisations of ρ = 1e1 … 1e6 that fail
    // before it are saved (the sagittal arm's α_cc at N_t = 2048 took 285
    // factorisations instead of 315, the consistent gait at 2048 449
    // instead of 491, with the same iterates; `bench --backend sqp`, with
    // `--grid 32,64,128,256,512,1024,2048`; the thesis cases too, with
    // 5 562 factorisations instead of 5 596).
    let first = (last_rho / 10.0).max(RHO_MIN);
    let skip = last.null_space;
    if let Some(rho) = ladder(kkt, first, if skip { first } else { RHO_MAX }) {
        return passed(rho);
    }
    let null_space: Vec<f64> = (0..m)
        .map(|i| if inequality[i] { relax[i] } else { 0.0 })
        .collect();
    // The static regularisation on the inequality rows only, not on the
    // equality rows: with it there too, the consistent gait at N_t = 2048
    // failed this test at its fourth iterate (dual infeasibility 7.5e6),
    // was shifted by 1e8, the step QPs' multipliers diverged at their
    // starting points (every one up to iteration 24, where the print
    // ended), and it ended *infeasible* after 87 iterations; without, the
    // test passed there (a build before the regularisation) and the gait
    // is solved in 12.
    if pd(kkt, RHO_MIN, 0.0, &null_space, Some(inequality)) {
        return Ok(Convexity {
            rho: RHO_MIN,
            shift: 0.0,
            null_space: true,
        });
    }
    if skip {
        if let Some(rho) = ladder(kkt, 10.0 * first, RHO_MAX) {
            return passed(rho);
        }
    }
    let rho = RHO_MAX;
    let mut shift = if last_shift > 0.0 {
        (last_shift / 3.0).max(1e-20)
    } else {
        1e-4
    };
    while shift <= 1e40 {
        if pd(kkt, rho, shift, &relax, None) {
            return Ok(Convexity {
                rho,
                shift,
                null_space: false,
            });
        }
        shift *= if last_shift == 0.0 { 100.0 } else { 8.0 };
    }
    Err("the Hessian could not be made positive definite (shift above 1e40)".into())
}

/// The largest shift of the Lagrangian's Hessian (scaled units) that a
/// step QP takes: above it the QP takes the objective's Hessian (λ = 0 in
/// `∇²L`, convexified the same way) where that needs a smaller shift.
///
/// Over the 22 thesis cases the shifts were 1.0 at most (`bench --backend
/// sqp --option sqp:print_level=2`). On the high jump at N_t = 128 (plain
/// and grf) and 256 (plain and T = 0.4 s), cold, the first restoration
/// steps (|d| near 1e3) led to iterates whose Lagrangian took shifts of
/// 1e9 to 1e10; the step QPs under it stalled at dual residuals near 1e3,
/// and the solves ended infeasible after 250 to 326 iterations. Its
/// objective, the integral of squared torques, is convex, and with its
/// Hessian the four took 12, 13, 16 and 13 iterations to Ipopt's
/// objectives. With this bound at 1e0, 1e3, 1e6 or 1e9 the thesis cases
/// end as before; with 1e3 or 1e6 the jump at N_t = 128 is solved.
const OBJECTIVE_HESSIAN_SHIFT: f64 = 1e3;

/// The box `|d_j| ≤ r (1 + |x_j|)` of every QP starts at `r = BOX`: it
/// keeps the QP bounded and the interior-point iterates well centred, and
/// is inactive near a solution. See [`BOX_GROWTH`].
const BOX: f64 = 1.0;

/// The factor the box grows by after the second full step in a row that
/// reached it, and shrinks by (to [`BOX`] at least) after a step the line
/// search cut short; restoration steps leave it as it is.
///
/// With the box fixed at `BOX`, the consistent gait's steps at N_t = 128
/// were the ankle torque's, 1.1 to 2.5 at a run of stations, for 12
/// iterations: 21 SQP iterations and 575 factorisations (a box of 10
/// took it in 11). Grown this way the gait at
/// N_t = 32 … 512 took 7 to 11 iterations instead of 8 to 21 and 1 272
/// factorisations instead of 2 022, and the high jump's four variants 12
/// or 13 instead of 25 to 30 (`bench --backend sqp`, with `--grid`).
/// Grown after every full step that reached it, the gait took 1 188, but
/// the sagittal arm's α_cc at N_t = 2048 404 instead of 312 (a 69-iteration
/// step QP after the first growth); fixed at 10 (or 100), the gait at 128
/// took 11 iterations, but all four of the jump's variants ended
/// infeasible (or three in numerical trouble) and weightlifting α_cc took
/// 2 367 iterations (or ended in numerical trouble);
/// growth 4 took the sagittal arm's α_cc at N_t = 32 in 19 iterations
/// instead of 12.
const BOX_GROWTH: f64 = 2.0;

/// The largest box, in units of `1 + |x_j|`.
const BOX_MAX: f64 = 100.0;

/// Whether a step reached the box: some component at its edge where the
/// box, not the variable's own bound, limits it.
fn reached_box(step: &[f64], d_lo: &[f64], d_up: &[f64], x: &[f64], data: &ProblemData) -> bool {
    (0..step.len()).any(|j| {
        let boxed_lo = d_lo[j] > data.x_lower[j] - x[j];
        let boxed_up = d_up[j] < data.x_upper[j] - x[j];
        (boxed_lo && step[j] <= 0.999 * d_lo[j]) || (boxed_up && step[j] >= 0.999 * d_up[j])
    })
}

/// The box after a step of length `alpha` (see [`BOX_GROWTH`]).
fn next_box(scale: f64, alpha: f64, reached: bool) -> f64 {
    if alpha < 1.0 {
        (scale / BOX_GROWTH).max(BOX)
    } else if reached {
        (scale * BOX_GROWTH).min(BOX_MAX)
    } else {
        scale
    }
}

/// The least ℓ1 penalty of an elastic step QP (scaled units).
const ELASTIC_MIN: f64 = 1e2;
/// The largest.
const ELASTIC_MAX: f64 = 1e10;

/// The shortest step the line search tries.
const ALPHA_MIN: f64 = 1e-8;

/// The largest proximal weight of a restoration QP, relative to ρ.
const MAX_PROXIMAL: f64 = 1e-1;

/// Restoration steps allowed before a solve gives up.
const MAX_RESTORATION: usize = 30;

/// The least fraction of its starting violation that a restoration phase
/// of `MAX_RESTORATION` steps removes unless the point is called locally
/// infeasible. (On the sagittal arm's infeasible `zero_end_acc` variant the
/// largest row stayed at 0.101 for 48 iterations, and the last phase
/// removed 8.7 % in its 30 steps. A phase returns once it has removed 10 %
/// and the filter accepts the point; one that removed under a quarter in 30
/// steps is creeping along a minimiser of the violation.)
const RESTORATION_PROGRESS: f64 = 0.25;

/// The ℓ1 weight of the violation in the restoration QPs (scaled units).
const RESTORATION_PENALTY: f64 = 1e3;

/// How much farther out than the start a failing solve's iterate must be
/// to be called diverging.
const DIVERGED: f64 = 1e6;

/// Bounds of the augmentation ρ (scaled units).
const RHO_MIN: f64 = 1.0;
const RHO_MAX: f64 = 1e6;

/// Evaluates `x + α d` (fixed variables stay) into `trial`: returns the
/// scaled objective and the scaled ℓ1 violation.
#[allow(clippy::too_many_arguments)]
fn try_point(
    eval: &mut Evaluator,
    x: &[f64],
    d: &[f64],
    alpha: f64,
    fixed: &[bool],
    sf: f64,
    sg: &[f64],
    r_lo: &[f64],
    r_up: &[f64],
    trial: &mut State,
) -> Result<(f64, f64), String> {
    for j in 0..x.len() {
        trial.x[j] = if fixed[j] { x[j] } else { x[j] + alpha * d[j] };
    }
    if trial.x.iter().any(|v| !v.is_finite()) {
        return Err("the step is not finite".into());
    }
    let f = eval.objective(&trial.x)? * sf;
    eval.constraints(&trial.x, &mut trial.c)?;
    trial.c.iter_mut().zip(sg).for_each(|(c, k)| *c *= k);
    Ok((f, violation(&trial.c, r_lo, r_up).1))
}

/// What the KKT error needs to know of the problem.
struct Shape<'a> {
    data: &'a ProblemData,
    fixed: &'a [bool],
    inequality: &'a [bool],
    r_lo: &'a [f64],
    r_up: &'a [f64],
}

/// Ipopt's scaled KKT error at `(x, λ, z)`: the largest of the dual
/// infeasibility over `s_d`, the primal infeasibility and the
/// complementarity over `s_c`; also the dual infeasibility and the
/// complementarity themselves. `grad_l` is work space.
fn kkt_error(
    p: &Shape,
    s: &State,
    lambda: &[f64],
    zl: &[f64],
    zu: &[f64],
    grad_l: &mut [f64],
) -> (f64, f64, f64) {
    let (n, m) = (p.data.n, p.data.m);
    grad_l.copy_from_slice(&s.grad);
    for (&(r, c), &jv) in p.data.jacobian.iter().zip(&s.jac) {
        grad_l[c] += jv * lambda[r];
    }
    let (mut dual, mut compl) = (0.0f64, 0.0f64);
    for j in (0..n).filter(|&j| !p.fixed[j]) {
        dual = dual.max((grad_l[j] - zl[j] + zu[j]).abs());
        if p.data.x_lower[j].is_finite() {
            compl = compl.max(zl[j] * (s.x[j] - p.data.x_lower[j]));
        }
        if p.data.x_upper[j].is_finite() {
            compl = compl.max(zu[j] * (p.data.x_upper[j] - s.x[j]));
        }
    }
    // An inequality row's slack `s` is free in [r_L, r_U]; Ipopt measures
    // `|c − s|` as primal and `|λ| |s − bound|` as complementarity. At a
    // distance `w = c − bound` the best slack leaves `|λ| w / (1 + |λ|)`
    // in both; `|λ| w` instead (the slack at `c`) counts the rows' round-off
    // times the multiplier (the gait's toe band: w = 2e-11, λ = −4e4 scaled
    // gave 8.5e-7 at the optimum).
    let mut slack_gap = 0.0f64;
    for i in (0..m).filter(|&i| p.inequality[i]) {
        let (bound, w) = if lambda[i] < 0.0 {
            (p.r_lo[i], s.c[i] - p.r_lo[i])
        } else if lambda[i] > 0.0 {
            (p.r_up[i], p.r_up[i] - s.c[i])
        } else {
            continue;
        };
        let l = lambda[i].abs();
        if bound.is_finite() {
            let v = l * w.max(0.0) / (1.0 + l);
            compl = compl.max(v);
            slack_gap = slack_gap.max(v);
        } else {
            compl = compl.max(l);
        }
    }
    let (primal, _) = violation(&s.c, p.r_lo, p.r_up);
    let primal = primal.max(slack_gap);
    let z_sum: f64 = zl.iter().chain(zu).map(|z| z.abs()).sum();
    let l_sum: f64 = lambda.iter().map(|l| l.abs()).sum();
    let s_d = ((l_sum + z_sum) / (n + m).max(1) as f64).max(100.0) / 100.0;
    let s_c = (z_sum / n.max(1) as f64).max(100.0) / 100.0;
    ((dual / s_d).max(primal).max(compl / s_c), dual, compl)
}

/// Least-squares multipliers at `x`: `λ` minimising the dual residual
/// `‖∇f + Jᵀλ‖` over the variables off their bounds (bounds count as
/// active where the current multiplier exceeds the distance, as in the
/// QP), rows inactive where off their bounds, from one solve of
/// `[W, Jᵀ; J, −D] [r; λ] = [−∇f; 0]` with `W` 1 on free and 1e8 on active
/// variables; the active bounds' multipliers are then the residual there.
fn least_squares_multipliers(
    kkt: &mut Kkt,
    p: &Shape,
    s: &State,
    zl: &[f64],
    zu: &[f64],
    nnz_h: usize,
) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let (n, m) = (p.data.n, p.data.m);
    const ACTIVE: f64 = 1e8;
    let at_lo: Vec<bool> = (0..n)
        .map(|j| p.data.x_lower[j].is_finite() && zl[j] > s.x[j] - p.data.x_lower[j])
        .collect();
    let at_up: Vec<bool> = (0..n)
        .map(|j| p.data.x_upper[j].is_finite() && zu[j] > p.data.x_upper[j] - s.x[j])
        .collect();
    kkt.set_base(&vec![0.0; nnz_h], 0.0, &s.jac, 0.0);
    let sigma: Vec<f64> = (0..n)
        .map(|j| if at_lo[j] || at_up[j] { ACTIVE } else { 1.0 })
        .collect();
    let tight = |i: usize| {
        s.c[i] - p.r_lo[i] <= 1e-8 * (1.0 + p.r_lo[i].abs())
            || p.r_up[i] - s.c[i] <= 1e-8 * (1.0 + p.r_up[i].abs())
    };
    let dual: Vec<f64> = (0..m)
        .map(|i| {
            if p.inequality[i] && !tight(i) {
                RELAXED
            } else {
                0.0
            }
        })
        .collect();
    kkt.factor(&sigma, &dual).ok()?;
    let mut rhs = vec![0.0; n + m];
    for j in (0..n).filter(|&j| !p.fixed[j]) {
        rhs[j] = -s.grad[j];
    }
    let mut sol = vec![0.0; n + m];
    kkt.solve(&rhs, &mut sol);
    let lambda: Vec<f64> = sol[n..].to_vec();
    if !lambda.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut r = s.grad.clone();
    for (&(i, c), &jv) in p.data.jacobian.iter().zip(&s.jac) {
        r[c] += jv * lambda[i];
    }
    let zl2: Vec<f64> = (0..n)
        .map(|j| if at_lo[j] { r[j].max(0.0) } else { 0.0 })
        .collect();
    let zu2: Vec<f64> = (0..n)
        .map(|j| if at_up[j] { (-r[j]).max(0.0) } else { 0.0 })
        .collect();
    Some((lambda, zl2, zu2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sparse::Kind;

    #[test]
    fn a_stall_is_feasible_iterations_without_progress_in_error_or_objective() {
        let mut stall = Stall::default();
        // Halving errors are progress, feasible or not.
        for k in 0..10 {
            assert!(!stall.stalled(0.4f64.powi(k), 1.0, k % 2 == 0));
        }
        let record = stall.record();
        // Feasible iterations at the same error and objective: stalled at
        // the STALL_ITER-th.
        for k in 1..=STALL_ITER {
            assert_eq!(
                stall.stalled(record, 1.0 + 1e-9, true),
                k == STALL_ITER,
                "{k}"
            );
        }
        // An infeasible iterate starts the count again.
        assert!(!stall.stalled(record, 1.0, false));
        for _ in 1..STALL_ITER {
            assert!(!stall.stalled(record, 1.0, true));
        }
        // A falling objective is progress too, even at the same error.
        let mut stall = Stall::default();
        for k in 0..=2 * STALL_ITER {
            assert!(!stall.stalled(1.0, 1.0 - 1e-6 * k as f64, true), "{k}");
        }
        // An error that halves keeps it going.
        let mut stall = Stall::default();
        let mut e = 1.0;
        for k in 0..=3 * STALL_ITER {
            if k % (STALL_ITER - 1) == 0 {
                e *= 0.4;
            }
            assert!(!stall.stalled(e, 1.0, true), "{k}");
        }
    }

    /// `convexify` on `B` with diagonal `b` and every off-diagonal entry
    /// 0.01, one equality row `J = (j, 0, 0)`, nothing pinned, with every
    /// factorisation of this build (which must agree). The row touches one
    /// variable and `B` couples all three, so the ordering eliminates the
    /// row first.
    fn convexified(b: [f64; 3], j: f64) -> (f64, f64, bool) {
        convexified_after(b, j, Convexity::START).0
    }

    /// `convexified` after the convexity `last` at the last iterate; also
    /// returns the factorisations it took.
    fn convexified_after(b: [f64; 3], j: f64, last: Convexity) -> ((f64, f64, bool), usize) {
        let results: Vec<((f64, f64, bool), usize)> = Kind::available()
            .into_iter()
            .map(|kind| {
                let mut kkt = Kkt::new(
                    3,
                    1,
                    &[(0, 0), (1, 0), (2, 0), (1, 1), (2, 1), (2, 2)],
                    &[(0, 0)],
                    vec![false; 3],
                    &[true],
                    kind,
                )
                .unwrap();
                let e = 0.01;
                let found = convexify(
                    &mut kkt,
                    &[b[0], e, e, b[1], e, b[2]],
                    &[j],
                    &[false; 3],
                    &[false],
                    &[false],
                    last,
                )
                .map(|c| (c.rho, c.shift, c.null_space))
                .unwrap();
                (found, kkt.factorizations)
            })
            .collect();
        assert!(results.iter().all(|r| *r == results[0]), "{results:?}");
        results[0]
    }

    #[test]
    fn a_convex_hessian_needs_neither_augmentation_nor_shift() {
        assert_eq!(convexified([1.0, 1.0, 1.0], 1.0), (RHO_MIN, 0.0, false));
    }

    #[test]
    fn convexity_on_the_null_space_alone_passes_without_a_shift() {
        // B curves down along e₁ only, out of null(J) = span(e₂, e₃); B + ρJᵀJ
        // is positive definite only for ρ > 1e8 with J = (1e-4, 0, 0).
        assert_eq!(convexified([-1.0, 1.0, 1.0], 1e-4), (RHO_MIN, 0.0, true));
        // With J = (1, 0, 0), ρ = 10 is enough: the augmentation comes first.
        let (rho, shift, null_space) = convexified([-1.0, 1.0, 1.0], 1.0);
        assert!(
            rho > 1.0 && rho <= RHO_MAX && shift == 0.0 && !null_space,
            "{rho} {shift}"
        );
    }

    #[test]
    fn after_a_pass_on_the_null_space_its_test_comes_right_after_the_least_augmentation() {
        let on_null_space = Convexity {
            rho: RHO_MIN,
            shift: 0.0,
            null_space: true,
        };
        // Convex on the null space again: ρ = 1 and the test, not ρ = 1 … 1e6 first.
        let (cold, cold_work) = convexified_after([-1.0, 1.0, 1.0], 1e-4, Convexity::START);
        let (warm, warm_work) = convexified_after([-1.0, 1.0, 1.0], 1e-4, on_null_space);
        assert_eq!(cold, (RHO_MIN, 0.0, true));
        assert_eq!(warm, cold);
        assert_eq!(cold_work, 8);
        assert_eq!(warm_work, 2);
        // Not convex there any more: the same augmentation and shift as cold.
        let (cold, _) = convexified_after([1.0, -1.0, 1.0], 1e-4, Convexity::START);
        let (warm, _) = convexified_after([1.0, -1.0, 1.0], 1e-4, on_null_space);
        assert_eq!(warm, cold);
        assert!(cold.0 == RHO_MAX && cold.1 > 1.0 && !cold.2, "{cold:?}");
    }

    #[test]
    fn negative_curvature_on_the_null_space_is_shifted() {
        // B curves down along e₂, in null(J): only a shift above 1 helps.
        let (rho, shift, null_space) = convexified([1.0, -1.0, 1.0], 1e-4);
        assert!(
            rho == RHO_MAX && shift > 1.0 && !null_space,
            "{rho} {shift}"
        );
    }
}
