//! The SQP iteration: exact Hessian made convex on the constraints' null
//! space by a diagonal shift chosen from the KKT inertia, an interior-point
//! QP step, an ℓ1 merit line search with a second-order correction, and an
//! elastic QP when the linearised constraints are inconsistent.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use nlp::{IterInfo, Observer, ProblemData};
use sparse::Kind;

use crate::eval::{Evaluator, Scaling};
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
    /// 0 silent, 1 one line per iteration.
    pub print_level: u8,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            tol: 1e-8,
            acceptable_tol: 1e-6,
            constr_viol_tol: 1e-4,
            max_iter: 3000,
            max_wall_time: None,
            linear_solver: Kind::default_available(),
            qp_max_iter: 200,
            print_level: 0,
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
    pub qp_iterations: usize,
    pub factorizations: usize,
}

/// The largest violation of `lo ≤ v ≤ up` and the ℓ1 sum of violations.
fn violation(v: &[f64], lo: &[f64], up: &[f64]) -> (f64, f64) {
    let (mut max, mut sum) = (0.0f64, 0.0);
    for ((&x, &l), &u) in v.iter().zip(lo).zip(up) {
        let e = (l - x).max(x - u).max(0.0);
        max = max.max(e);
        sum += e;
    }
    (max, sum)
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
    observer: &mut dyn Observer,
) -> Result<Outcome, String> {
    let start = Instant::now();
    let (n, m) = (data.n, data.m);
    let fixed: Vec<bool> = (0..n).map(|j| data.x_lower[j] == data.x_upper[j]).collect();
    let equality: Vec<bool> = (0..m).map(|i| data.g_lower[i] == data.g_upper[i]).collect();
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
    let mut eval = Evaluator::new(nlp, &data.jacobian);
    let nnz_h = data.hessian.len();

    // Start inside the bounds (Ipopt's bound_push and bound_frac, 1e-2).
    let mut x0 = data.x0.clone();
    for j in 0..n {
        let (lo, up) = (data.x_lower[j], data.x_upper[j]);
        if fixed[j] {
            x0[j] = lo;
            continue;
        }
        let gap = up - lo;
        let push = |b: f64| {
            (1e-2 * b.abs().max(1.0)).min(if gap.is_finite() {
                0.01 * gap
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
        qp_iterations: 0,
        factorizations: 0,
    };
    macro_rules! fail {
        ($exit:expr, $msg:expr) => {{
            outcome.exit = $exit;
            outcome.message = $msg;
            outcome.callback_time = eval.time;
            outcome.linear_time = kkt.time;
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

    let mut lambda = vec![0.0; m];
    let (mut zl, mut zu) = (vec![0.0; n], vec![0.0; n]);
    let mut hess = vec![0.0; nnz_h];
    let mut penalty = 1.0f64;
    let mut last_convex = (RHO_MIN * 10.0, 0.0f64);
    let mut step_norm = f64::NAN;
    let mut elastic_streak = 0usize;
    let (mut d_lo, mut d_up) = (vec![0.0; n], vec![0.0; n]);
    let mut grad_l = vec![0.0; n];
    let mut trial = State {
        x: vec![0.0; n],
        f: 0.0,
        grad: vec![0.0; n],
        c: vec![0.0; m],
        jac: vec![0.0; data.jacobian.len()],
    };
    let mut prod = vec![0.0; n + m];
    let mut v = vec![0.0; n + m];

    for iteration in 0.. {
        outcome.iterations = iteration;
        // The scaled KKT error at (x, λ, z), as Ipopt measures it.
        grad_l.copy_from_slice(&s.grad);
        for ((&(r, c), &jv), _) in data.jacobian.iter().zip(&s.jac).zip(0..) {
            grad_l[c] += jv * lambda[r];
        }
        let mut dual = 0.0f64;
        let mut compl = 0.0f64;
        for j in 0..n {
            if fixed[j] {
                continue;
            }
            dual = dual.max((grad_l[j] - zl[j] + zu[j]).abs());
            if data.x_lower[j].is_finite() {
                compl = compl.max(zl[j] * (s.x[j] - data.x_lower[j]));
            }
            if data.x_upper[j].is_finite() {
                compl = compl.max(zu[j] * (data.x_upper[j] - s.x[j]));
            }
        }
        for i in 0..m {
            if !inequality[i] {
                continue;
            }
            if lambda[i] < 0.0 {
                compl = compl.max(if r_lo[i].is_finite() {
                    -lambda[i] * (s.c[i] - r_lo[i])
                } else {
                    -lambda[i]
                });
            } else if lambda[i] > 0.0 {
                compl = compl.max(if r_up[i].is_finite() {
                    lambda[i] * (r_up[i] - s.c[i])
                } else {
                    lambda[i]
                });
            }
        }
        let (primal, viol_l1) = violation(&s.c, &r_lo, &r_up);
        let z_sum: f64 = zl.iter().chain(&zu).map(|z| z.abs()).sum();
        let l_sum: f64 = lambda.iter().map(|l| l.abs()).sum();
        let s_d = ((l_sum + z_sum) / (n + m).max(1) as f64).max(100.0) / 100.0;
        let s_c = (z_sum / n.max(1) as f64).max(100.0) / 100.0;
        let error = (dual / s_d).max(primal).max(compl / s_c);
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
        outcome.factorizations = kkt.factorizations;

        if settings.print_level > 0 {
            if iteration % 10 == 0 {
                println!(
                    "iter    objective      inf_pr   inf_du    compl      ||d||   penalty  qp_it"
                );
            }
            println!("{iteration:4} {:14.7e} {primal:8.2e} {dual:8.2e} {compl:8.2e} {step_norm:8.2e} {penalty:8.2e}", outcome.objective);
        }
        let info = IterInfo {
            iteration,
            objective: outcome.objective,
            infeasibility: unscaled_viol,
            dual_infeasibility: dual,
            step: step_norm,
            restoration: elastic_streak > 0,
        };
        if let ControlFlow::Break(()) = observer.on_iteration(&info) {
            fail!(Exit::UserStop, "stopped by the observer".into());
        }
        if error <= settings.tol && unscaled_viol <= settings.constr_viol_tol {
            outcome.exit = Exit::Solved;
            return Ok(outcome);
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
            let radius = BOX * (1.0 + s.x[j].abs());
            d_lo[j] = (data.x_lower[j] - s.x[j]).max(-radius);
            d_up[j] = (data.x_upper[j] - s.x[j]).min(radius);
        }
        let qp_tol = (0.01 * error.min(1.0) * error.min(1.0))
            .clamp(0.1 * settings.tol, 1e-4)
            .min(0.1 * error);
        let qp_tol = qp_tol.max(1e-13);

        // Normal QP, then the elastic QP if the normal one fails.
        let mut elastic = None;
        let mut result: Option<QpResult> = None;
        for attempt in 0..2 {
            if attempt == 0 {
                match convexify(&mut kkt, &hess, &s.jac, last_convex) {
                    Ok(found) => last_convex = found,
                    Err(msg) => fail!(Exit::QpFailed, msg),
                }
            }
            let problem = QpProblem {
                grad: &s.grad,
                c: &s.c,
                d_lo: &d_lo,
                d_up: &d_up,
                r_lo: &r_lo,
                r_up: &r_up,
                elastic,
            };
            let r = qp::solve(&mut kkt, &problem, qp_tol, settings.qp_max_iter);
            outcome.qp_iterations += r.iterations;
            if r.failure.is_none() {
                result = Some(r);
                break;
            }
            if attempt == 0 {
                elastic = Some(
                    (10.0 * penalty)
                        .max(100.0 * inf_norm(&lambda).max(1.0))
                        .min(1e6),
                );
            } else {
                fail!(
                    Exit::QpFailed,
                    format!("elastic QP failed: {}", r.failure.unwrap_or_default())
                );
            }
        }
        let qp = result.expect("a QP result or an early return");
        if let Some(nu) = elastic {
            penalty = penalty.max(nu);
            elastic_streak += 1;
        } else {
            elastic_streak = 0;
        }

        // Penalty: above the multipliers, and large enough for descent.
        v[..n].copy_from_slice(&qp.d);
        v[n..].fill(0.0);
        kkt.base_product(&v, &mut prod);
        let curvature: f64 = qp.d.iter().zip(&prod[..n]).map(|(a, b)| a * b).sum();
        let lin: Vec<f64> = s.c.iter().zip(&qp.jd).map(|(c, j)| c + j).collect();
        let (_, viol_lin) = violation(&lin, &r_lo, &r_up);
        let slope_f: f64 = s.grad.iter().zip(&qp.d).map(|(g, d)| g * d).sum();
        let reduction = viol_l1 - viol_lin;
        if elastic.is_none() {
            penalty = penalty.max(1.1 * inf_norm(&qp.lambda));
        }
        if reduction > 1e-12 * viol_l1.max(1.0) {
            let need = (slope_f + 0.5 * curvature.max(0.0)) / (0.5 * reduction);
            if need > penalty {
                penalty = need * 1.1;
            }
        }
        if elastic.is_some()
            && reduction <= 1e-3 * viol_l1
            && primal > settings.constr_viol_tol * sg.iter().fold(0.0f64, |a, &b| a.max(b))
        {
            fail!(Exit::Infeasible, format!("the linearised constraints cannot reduce the violation ({viol_l1:.3e} scaled, l1)"));
        }
        let phi0 = s.f + penalty * viol_l1;
        let slope = slope_f - penalty * reduction;
        let d_norm = inf_norm(&qp.d);
        let tiny_step = d_norm <= 1e-15 * (1.0 + inf_norm(&s.x));

        // Backtracking on φ = f + ν ‖c‖₁ from the full step, with one
        // second-order correction when the full step is rejected.
        let mut alpha = 1.0;
        let mut step = qp.d.clone();
        let mut multipliers = qp.clone();
        let mut accepted = false;
        let rounding = 1e-14 * phi0.abs().max(1.0);
        let mut tried_soc = false;
        while alpha >= 1e-10 {
            for j in 0..n {
                trial.x[j] = if fixed[j] {
                    s.x[j]
                } else {
                    s.x[j] + alpha * step[j]
                };
            }
            let f = eval_or_fail!(eval.objective(&trial.x)) * sf;
            eval_or_fail!(eval.constraints(&trial.x, &mut trial.c));
            trial.c.iter_mut().zip(&sg).for_each(|(c, k)| *c *= k);
            let (_, viol_trial) = violation(&trial.c, &r_lo, &r_up);
            let phi = f + penalty * viol_trial;
            if tiny_step || phi <= phi0 + 1e-4 * alpha * slope.min(0.0) + rounding {
                trial.f = f;
                accepted = true;
                break;
            }
            if alpha == 1.0 && !tried_soc && viol_trial > viol_l1.max(1e-12) * 0.1 {
                tried_soc = true;
                // Second-order correction: linearise at x with c(x + d) − J d.
                let c_soc: Vec<f64> = trial.c.iter().zip(&qp.jd).map(|(c, j)| c - j).collect();
                let problem = QpProblem {
                    grad: &s.grad,
                    c: &c_soc,
                    d_lo: &d_lo,
                    d_up: &d_up,
                    r_lo: &r_lo,
                    r_up: &r_up,
                    elastic,
                };
                let soc = qp::solve(&mut kkt, &problem, qp_tol, settings.qp_max_iter);
                outcome.qp_iterations += soc.iterations;
                if soc.failure.is_none() {
                    for j in 0..n {
                        trial.x[j] = if fixed[j] { s.x[j] } else { s.x[j] + soc.d[j] };
                    }
                    let f = eval_or_fail!(eval.objective(&trial.x)) * sf;
                    eval_or_fail!(eval.constraints(&trial.x, &mut trial.c));
                    trial.c.iter_mut().zip(&sg).for_each(|(c, k)| *c *= k);
                    let (_, viol_soc) = violation(&trial.c, &r_lo, &r_up);
                    if f + penalty * viol_soc <= phi0 + 1e-4 * slope.min(0.0) + rounding {
                        trial.f = f;
                        step = soc.d.clone();
                        multipliers = soc;
                        accepted = true;
                        break;
                    }
                }
            }
            alpha *= 0.5;
        }
        if !accepted {
            if error <= settings.acceptable_tol && unscaled_viol <= settings.constr_viol_tol {
                fail!(
                    Exit::Acceptable,
                    format!("line search failed at KKT error {error:.2e}")
                );
            }
            fail!(
                Exit::LineSearchFailed,
                format!(
                    "no step reduces the merit function (KKT error {error:.2e}, slope {slope:.2e})"
                )
            );
        }
        step_norm = alpha * inf_norm(&step);
        for i in 0..m {
            lambda[i] += alpha * (multipliers.lambda[i] - lambda[i]);
        }
        for j in 0..n {
            zl[j] += alpha * (multipliers.z_lo[j] - zl[j]);
            zu[j] += alpha * (multipliers.z_up[j] - zu[j]);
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

/// The augmentation and shift of `B̃ = B + ρ J_Eᵀ J_E + δ I`: positive
/// definite (the KKT matrix with every row relaxed has inertia `(n, m)`
/// without regularised pivots), which makes the QPs' KKT matrices
/// quasi-definite and their unpivoted LDLᵀ stable. `ρ` grows first (B
/// positive definite on the equalities' null space needs no shift, by
/// Finsler's lemma), then `δ` follows Ipopt's schedule. Leaves the base at `B̃`.
fn convexify(
    kkt: &mut Kkt,
    hess: &[f64],
    jac: &[f64],
    last: (f64, f64),
) -> Result<(f64, f64), String> {
    let (n, m) = (kkt.n, kkt.m);
    let sigma = vec![0.0; n];
    let relax = vec![RELAXED; m];
    let pd = |kkt: &mut Kkt, rho: f64, shift: f64| {
        kkt.set_base(hess, shift, jac, rho);
        matches!(kkt.factor(&sigma, &relax), Ok(i) if i.positive == n && i.negative == m && kkt.regularised() == 0)
    };
    let (last_rho, last_shift) = last;
    // Try a smaller augmentation than last time first, so ρ can come down.
    let mut rho = (last_rho / 10.0).max(RHO_MIN);
    while rho <= RHO_MAX {
        if pd(kkt, rho, 0.0) {
            return Ok((rho, 0.0));
        }
        rho *= 10.0;
    }
    rho = RHO_MAX;
    let mut shift = if last_shift > 0.0 {
        (last_shift / 3.0).max(1e-20)
    } else {
        1e-4
    };
    while shift <= 1e40 {
        if pd(kkt, rho, shift) {
            return Ok((rho, shift));
        }
        shift *= if last_shift == 0.0 { 100.0 } else { 8.0 };
    }
    Err("the Hessian could not be made positive definite (shift above 1e40)".into())
}

/// The box `|d_j| ≤ BOX (1 + |x_j|)` of every QP: keeps the QP bounded and
/// the interior-point iterates well centred; inactive near a solution.
const BOX: f64 = 10.0;

/// Bounds of the augmentation ρ (scaled units).
const RHO_MIN: f64 = 1.0;
const RHO_MAX: f64 = 1e6;
