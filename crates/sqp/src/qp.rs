//! The QP subproblem and its primal-dual interior-point solver.
//!
//! ```text
//! minimise  ½ dᵀB̃d + gᵀd [+ ν Σ (p_i + n_i)]
//! s.t.      r_L ≤ J d + c [− p + n] ≤ r_U,     d_L ≤ d ≤ d_U,
//! ```
//!
//! (the bracketed elastic terms only in elastic mode, which makes every
//! linearisation feasible). Each inequality row gets a slack `s ∈ [r_L, r_U]`,
//! so all constraints are `J d + c − s − p + n = b` plus bounds on single
//! variables. The slacks and elastic variables appear in one row each and are
//! eliminated from the Newton system, which therefore always has the KKT
//! pattern of [`crate::kkt::Kkt`]: the elimination only changes the dual
//! diagonal. Steps are Mehrotra predictor–corrector steps (the second-order
//! term dropped after a short affine step) with one step length for
//! primal and dual variables and a fraction-to-the-boundary rule, from Mehrotra's
//! starting point.

use crate::kkt::{Kkt, DELTA_PRIMAL};

/// The data of one QP (scaled units). `B̃` and `J` are in the KKT's base.
#[derive(Clone, Copy)]
pub(crate) struct QpProblem<'a> {
    pub grad: &'a [f64],
    pub c: &'a [f64],
    pub d_lo: &'a [f64],
    pub d_up: &'a [f64],
    pub r_lo: &'a [f64],
    pub r_up: &'a [f64],
    /// Elastic mode with this penalty.
    pub elastic: Option<f64>,
    /// Absolute bounds on each row's residual at the solution, on top of
    /// the relative tolerance: the NLP's own constraint tolerance (a QP
    /// solved only relative to its data can stop above it and leave the
    /// SQP stepping in place, as on the sagittal arm's α_qj).
    pub row_tol: Option<&'a [f64]>,
}

#[derive(Debug, Clone)]
pub(crate) struct QpResult {
    pub d: Vec<f64>,
    pub lambda: Vec<f64>,
    pub z_lo: Vec<f64>,
    pub z_up: Vec<f64>,
    /// `J d`.
    pub jd: Vec<f64>,
    pub iterations: usize,
    /// The relative dual and primal residuals and the average
    /// complementarity at the end (NaN where the solver does not say).
    pub residuals: [f64; 3],
    /// `None` when solved; otherwise why not.
    pub failure: Option<String>,
    /// Each interior-point iteration (empty for the other solvers).
    pub trace: Vec<QpIterate>,
}

/// One interior-point iteration: the iterate's relative dual and primal
/// residuals and average complementarity, then the step taken from it
/// (NaN for the last iterate): its centring `σ` (the target is `σ μ`) and
/// its primal and dual lengths.
#[derive(Debug, Clone, Copy)]
pub(crate) struct QpIterate {
    pub dual: f64,
    pub primal: f64,
    pub mu: f64,
    pub centring: f64,
    pub alpha_primal: f64,
    pub alpha_dual: f64,
}

/// One eliminated variable: a slack (`coef = −1`, cost 0) or an elastic
/// variable (`p`: −1, `n`: +1, cost ν).
#[derive(Debug, Clone, Copy)]
struct Aux {
    row: usize,
    coef: f64,
    cost: f64,
}

/// The smallest starting bound multiplier, relative to the largest one
/// that stationarity asks for (at least 1).
const START_FLOOR: f64 = 1e-2;

/// The least centring while the residuals exceed ten times the average
/// complementarity. (0.5 slowed the sagittal arm's QPs at N_t = 512 past
/// their iteration limit; without a floor, the high jump's with T = 0.4 s
/// stalled: 20 against 19 of the 22 thesis cases converge.)
const CENTRING_HELD: f64 = 0.1;

/// Long steps in a row that leave the primal residual in place before the
/// QP is called inconsistent.
const STUCK_STEPS: usize = 5;

/// Iterations after which a QP that is not elastic and has removed less
/// than 90 % of its rows' residual is called inconsistent. The sagittal
/// arm's first step QPs at N_t = 512 are: their steps were blocked by one
/// control after another at its bound (α from 1e-3 down to 1e-8, the
/// primal residual from 4.86e-3 to 4.70e-3 in 60 iterations), and they
/// ran to the 60-iteration cap before restoration. With 20, every one of
/// the 22 thesis cases, the arm's α_cc at N_t = 32 … 2048 and the
/// consistent gait at 32 … 512 took the same SQP iterations to the same
/// objectives, with 10 804 factorisations instead of 11 998 (thesis), 1 205
/// instead of 1 573 (arm) and 2 896 instead of 3 136 (gait); with 10, the
/// gait at N_t = 128 ended in a numerical error (`bench --backend sqp`,
/// with `--grid`). Before the narrow boxes were centred
/// ([`centre_narrow`]) 20 cut off the gait's slow but consistent QPs at
/// N_t = 32. Measured again with the growing box: 12 kept every case up
/// to N_t = 1024 (with 6–15 % fewer factorisations) but took the gait at
/// 2048 in 15 SQP iterations instead of 12, and 15 in 14 (vendor-notes.md).
const SLOW_ROWS_AFTER: usize = 20;

/// Iterations after which a QP that is not elastic and has removed less
/// than [`STALLED_ROWS_REMOVED`] of its rows' residual is called
/// inconsistent, before [`SLOW_ROWS_AFTER`]. The sagittal arm's first step
/// QPs are blocked from their first step (at N_t = 2048 the first removed
/// 1 % of its residual in 20 iterations, at steps near α = 1e-3), and each
/// ran 20 iterations before restoration took over. With 8, 10 or 12 the
/// 22 thesis cases (`bench --backend sqp`) and the sagittal arm's α_cc and
/// the consistent gait's α_ct at N_t = 32 … 2048 (`--grid`) kept every
/// iterate (the same iterations and objectives, to the bit), with 5 190,
/// 5 282 and 5 346 factorisations on the thesis cases instead of 5 562;
/// with 10 the arm's grid took 1 753 instead of 1 833 (the gait's the
/// same, 2 064), and every model at N_t = 64, 128, 256 and 512 (`--grid
/// N`) kept its iterations and objectives with 6 286, 11 453, 5 481 and
/// 9 817 factorisations instead of 6 496, 11 653, 5 681 and 10 160. With 7
/// the arm at N_t = 2048 took 8 iterations instead of 9; with 6 the high
/// jump's T = 0.4 s variant with the ground force ended in a numerical
/// error, with 5 three of its four cases failed: their first QPs are slow
/// but consistent. 10 keeps a margin.
const STALLED_ROWS_AFTER: usize = 10;

/// The least share of its rows' residual a QP must remove in
/// [`STALLED_ROWS_AFTER`] iterations. (A tenth, with 8 iterations, gave
/// the same counts as 5 %.)
const STALLED_ROWS_REMOVED: f64 = 0.05;

/// Iterations over which a QP with its rows met must halve its score (the
/// largest of its scaled residuals and complementarity) or end as stalled.
/// Weightlifting α_cc's step QPs stalled at μ near 1e-5, their steps
/// blocked in turn by the same few variables, and 49 of them ran to the
/// 200-iteration limit: with a window of 40 the case takes 80 SQP
/// iterations and 2.3 s instead of 93 and 10.5 s (to 4.565 instead of
/// 4.856; Ipopt 2.557), and the other 21 thesis cases end with the same
/// iterations and objectives (to the last bit), some with fewer
/// factorisations (the large horizontal arm's α_ct 99 instead of 258;
/// `bench --backend sqp`); a window of 20 changed the
/// sagittal arm's zero_end_acc case too. The sagittal arm's α_cc at
/// N_t = 32 … 2048 and the consistent gait at 32 … 512 keep their
/// iterations (`--grid`).
const STALL_WINDOW: usize = 40;

/// Iterations in a row, with the rows, the average complementarity and
/// the largest product within the tolerance and the dual residual within
/// a hundred times it, over which the dual residual must halve, or the
/// QP ends as stalled (and its best iterate is used, as after
/// [`STALL_WINDOW`]). The consistent gait's last step QP at
/// N_t = 2048 met everything but its dual residual by its 25th iteration;
/// that residual then stayed at 1.2e-9 to 2.5e-9 against a tolerance of
/// 1e-9, a floor of round-off, while μ fell from 1e-9 to 2.5e-49, until
/// the stall window ended the QP at its 69th. With 5 the gait at 2048
/// takes the same 12 SQP iterations to the same objective with 413
/// factorisations instead of 449; the 22 thesis cases and the sagittal
/// arm's α_cc at N_t = 32 … 2048 keep their iterations, objectives and
/// factorisations, and every model at N_t = 64 and 128 its iterations
/// and objective. Every model at N_t = 64, 128, 256 and 512 took 6 217,
/// 11 385, 5 451 and 9 683 factorisations instead of 6 286, 11 453, 5 481
/// and 9 817; three cases took other paths: at N_t = 256 the muscle arm's
/// α_ct 29 iterations instead of 27 and the sagittal arm's α_qj, a flat
/// optimum, 26 instead of 22 to 2.9429717 instead of 2.9429684 (Ipopt
/// with `bound_relax_factor=0`: a numerical error at 2.9429691), at 512
/// the sagittal arm's α_qa 20 instead of 18, the other two to their
/// objectives within 1e-6. Without
/// the bound on the dual residual, the high jump at N_t = 256 took other
/// paths too, and a window of 10 changed α_qj alike (`bench --backend
/// sqp`, with `--grid`).
const DUAL_FLOOR_WINDOW: usize = 5;

/// Iterations over which a QP that is not elastic and whose rows are
/// unmet must halve its average complementarity, or is called
/// inconsistent. An interior point that cannot meet its rows holds μ
/// nearly still while its steps are cut short: the consistent gait's
/// second step QP at N_t = 2048 held μ at 15.3–16.4 from its 16th
/// iteration to the 60-iteration cap before restoration took over, and at
/// N_t = 64 one ran 57 iterations. Over the 22 thesis cases, the gait at
/// N_t = 32 … 2048 and the sagittal arm's α_cc at 32 … 2048, every QP
/// that was solved had reduced μ over every 20 iterations with its rows
/// unmet at least 50 times (a temporary trace of each QP's iterations).
/// Over 12 or 15 iterations the margin was too thin: a step QP of the
/// gait at N_t = 2048 that was solved in 34 iterations held μ at 0.8 of
/// its value 12 iterations earlier (0.63 over 15), and cut there it took
/// the gait to 14 SQP iterations and 749 factorisations instead of 12 and
/// 524. With 20, those cases take the same iterates as without the rule
/// (statuses, iterations and objectives; the thesis cases on both
/// factorisations), with fewer factorisations: the gait at N_t = 2048 493
/// instead of 524, at 1024 408 instead of 439, at 32 … 512 1 251 instead
/// of 1 272, the arm at 32 … 512 783 instead of 811, the thesis cases
/// 5 560 instead of 5 575 (`bench --backend sqp`, with `--grid`).
const MU_WINDOW: usize = 20;

/// The largest relative dual residual of an inexact QP solution that is used.
const INEXACT: f64 = 1e-3;

/// The largest distance a starting point is pushed inside its bounds
/// (variables' own units). A tenth of the gap alone moved every variable
/// on an active bound a tenth of its step box off it, which broke the
/// linearised rows by O(1) at a point where d = 0 met them: the sagittal
/// arm's QPs at N_t = 512 then stalled at primal residuals of 3.6e-5, the
/// variables pinned before the rows were met. Over the 22 thesis cases
/// (`bench --backend ipopt,sqp`) 18 converged without a cap and 20 with
/// each cap from 1e-2 to 1e-6; of the caps tried on the sagittal arm's α_cc
/// at N_t = 2048 (1e-2 to 1e-5), 1e-4 and 1e-5 solved it.
const PUSH_MAX: f64 = 1e-4;

fn interior(v: f64, lo: f64, up: f64) -> f64 {
    let gap = up - lo;
    let push = if gap.is_finite() { 0.1 * gap } else { 1.0 }.min(PUSH_MAX);
    v.max(lo + push).min(up - push)
}

/// The widest box [`centre_narrow`] centres a variable in: one that
/// [`interior`] cannot push [`PUSH_MAX`] from both of its bounds.
const NARROW: f64 = 2.0 * PUSH_MAX;

/// Moves each variable whose box is at most [`NARROW`] wide to the box's
/// centre and raises both its multipliers by `2 μ₀ / gap` (`μ₀` the
/// starting point's average product): its products are then at least `μ₀`
/// and its dual residual is unchanged. Pushed a tenth of the box from one
/// edge with multipliers balanced for the others, such a variable (the
/// slack of the gait's ±1e-5 m toe band) was centred by a Newton step of
/// about 1e5 times its box, and its fraction to the boundary held the
/// first 10 steps of every step QP below α = 0.1 (α = 1.6e-6 at the first;
/// the consistent gait at N_t = 32 to 512, whose step QPs took 18
/// iterations at N_t = 32 and 38 at 512). Centred, the consistent gait at
/// N_t = 32, 128 and 512 took 138, 647 and 1 268 factorisations instead of
/// 281, 862 and 1 132 (27 SQP iterations at 512 instead of 19), the thesis
/// gait 709 instead of 834, and the other 20 thesis cases were unchanged
/// (`bench --backend ipopt,sqp`, with `--grid`).
fn centre_narrow(
    y: &mut [f64],
    zl: &mut [f64],
    zu: &mut [f64],
    lo: &[f64],
    up: &[f64],
    has_lo: &[bool],
    has_up: &[bool],
) {
    let (mut products, mut count) = (0.0, 0usize);
    for j in 0..y.len() {
        if has_lo[j] {
            products += (y[j] - lo[j]) * zl[j];
            count += 1;
        }
        if has_up[j] {
            products += (up[j] - y[j]) * zu[j];
            count += 1;
        }
    }
    let mu0 = if count > 0 {
        products / count as f64
    } else {
        return;
    };
    for j in 0..y.len() {
        let gap = up[j] - lo[j];
        if has_lo[j] && has_up[j] && gap > 0.0 && gap <= NARROW {
            y[j] = 0.5 * (lo[j] + up[j]);
            zl[j] += 2.0 * mu0 / gap;
            zu[j] += 2.0 * mu0 / gap;
        }
    }
}

/// The largest `α ≤ 1` with `v + α sign dv ≥ 0` scaled by `tau`, over the
/// entries where `active` (`sign` −1 for distances to upper bounds).
fn step_to_boundary(v: &[f64], dv: &[f64], sign: f64, active: &[bool], tau: f64) -> f64 {
    let mut alpha = 1.0f64;
    for ((&vi, &di), &on) in v.iter().zip(dv).zip(active) {
        let di = sign * di;
        if on && di < 0.0 {
            alpha = alpha.min(-tau * vi / di);
        }
    }
    alpha
}

/// The barrier curvature an eliminated variable is divided by: exactly its
/// own, not regularised. (A shift δ leaves δ·dy in the variable's dual
/// residual, and an inactive slack's dy is of order 1/σ: 1e-10 left
/// dual residuals of 1e-2 on the gait.) The floor only keeps a variable
/// without curvature finite.
fn curvature(sigma: f64) -> f64 {
    sigma.max(1e-30)
}

/// Solves the QP. `tol` bounds the dual and primal residuals and the
/// average complementarity (scaled units).
pub(crate) fn solve(kkt: &mut Kkt, qp: &QpProblem, tol: f64, max_iter: usize) -> QpResult {
    let (n, m) = (kkt.n, kkt.m);
    let mut aux: Vec<Aux> = Vec::new();
    let mut lo: Vec<f64> = qp.d_lo.to_vec();
    let mut up: Vec<f64> = qp.d_up.to_vec();
    let mut b = vec![0.0; m];
    for i in 0..m {
        if qp.r_lo[i] == qp.r_up[i] {
            b[i] = qp.r_lo[i];
        } else {
            aux.push(Aux {
                row: i,
                coef: -1.0,
                cost: 0.0,
            });
            lo.push(qp.r_lo[i]);
            up.push(qp.r_up[i]);
        }
        if let Some(nu) = qp.elastic {
            for coef in [-1.0, 1.0] {
                aux.push(Aux {
                    row: i,
                    coef,
                    cost: nu,
                });
                lo.push(0.0);
                up.push(f64::INFINITY);
            }
        }
    }
    // The base holds B + ρ J_Eᵀ J_E (see Kkt::augmented_gradient).
    let grad = kkt.augmented_gradient(qp.grad, qp.c, qp.r_lo, qp.r_up);
    let total = n + aux.len();
    let fixed: Vec<bool> = (0..total).map(|j| j < n && kkt.is_fixed(j)).collect();
    let has_lo: Vec<bool> = (0..total).map(|j| !fixed[j] && lo[j].is_finite()).collect();
    let has_up: Vec<bool> = (0..total).map(|j| !fixed[j] && up[j].is_finite()).collect();
    let bounds = has_lo.iter().chain(&has_up).filter(|&&b| b).count();

    // Starting point: d = 0 pushed inside its bounds, slacks at the rows'
    // values pushed inside theirs, elastic variables absorbing the rest.
    let mut y = vec![0.0; total];
    for j in 0..n {
        if !fixed[j] {
            y[j] = interior(0.0, lo[j], up[j]);
        }
    }
    let mut v = vec![0.0; n + m];
    let mut prod = vec![0.0; n + m];
    v[..n].copy_from_slice(&y[..n]);
    kkt.base_product(&v, &mut prod);
    let mut row_value: Vec<f64> = (0..m).map(|i| prod[n + i] + qp.c[i]).collect();
    for k in 0..aux.len() {
        if aux[k].cost == 0.0 {
            let row = aux[k].row;
            y[n + k] = interior(row_value[row], lo[n + k], up[n + k]);
            row_value[row] -= y[n + k];
        }
    }
    for k in 0..aux.len() {
        if aux[k].cost != 0.0 {
            let e = row_value[aux[k].row] - b[aux[k].row];
            let part = if aux[k].coef < 0.0 {
                e.max(0.0)
            } else {
                (-e).max(0.0)
            };
            y[n + k] = part + 1e-2;
        }
    }
    let mut lambda = vec![0.0; m];
    // Mehrotra's starting point: the Newton system with unit barrier
    // curvature on every bounded variable, solved once, so that unbounded
    // directions start near their optimum; then everything is pushed inside.
    {
        let ones: Vec<f64> = (0..total)
            .map(|j| if has_lo[j] || has_up[j] { 1.0 } else { 0.0 })
            .collect();
        let mut dual0 = vec![0.0; m];
        for (k, a) in aux.iter().enumerate() {
            dual0[a.row] += 1.0 / (ones[n + k] + DELTA_PRIMAL);
        }
        if kkt.factor(&ones[..n], &dual0).is_ok() {
            let mut rhs0 = vec![0.0; n + m];
            for j in 0..n {
                rhs0[j] = if fixed[j] {
                    0.0
                } else {
                    -grad[j] + ones[j] * y[j]
                };
            }
            for i in 0..m {
                rhs0[n + i] = -(qp.c[i] - b[i]);
            }
            for (k, a) in aux.iter().enumerate() {
                // Each eliminated variable is drawn to its current value with unit weight.
                let rho_a = -a.cost + ones[n + k] * y[n + k];
                rhs0[n + a.row] -= a.coef * rho_a / (ones[n + k] + DELTA_PRIMAL);
            }
            let mut sol0 = vec![0.0; n + m];
            kkt.solve_direction(&rhs0, &mut sol0);
            if sol0.iter().all(|v| v.is_finite()) {
                lambda.copy_from_slice(&sol0[n..]);
                for j in 0..n {
                    if !fixed[j] {
                        y[j] = interior(sol0[j], lo[j], up[j]);
                    }
                }
                for (k, a) in aux.iter().enumerate() {
                    let rho_a = -a.cost + ones[n + k] * y[n + k];
                    let v = (rho_a - a.coef * sol0[n + a.row]) / (ones[n + k] + DELTA_PRIMAL);
                    y[n + k] = interior(v, lo[n + k], up[n + k]);
                }
            }
        }
    }
    // The bound multipliers that meet stationarity at (y, λ) where their
    // sign allows, then Mehrotra's shift, which balances the products
    // w z. (z = μ/w instead puts huge multipliers on nearly fixed
    // variables, and the dual residual they leave takes hundreds of
    // short steps to remove.)
    v[..n].copy_from_slice(&y[..n]);
    v[n..].copy_from_slice(&lambda);
    kkt.base_product(&v, &mut prod);
    let stationarity = |j: usize| {
        if j < n {
            if fixed[j] {
                0.0
            } else {
                prod[j] + grad[j]
            }
        } else {
            let a = aux[j - n];
            a.cost + a.coef * lambda[a.row]
        }
    };
    let mut zl: Vec<f64> = (0..total)
        .map(|j| {
            if has_lo[j] {
                stationarity(j).max(0.0)
            } else {
                0.0
            }
        })
        .collect();
    let mut zu: Vec<f64> = (0..total)
        .map(|j| {
            if has_up[j] {
                (-stationarity(j)).max(0.0)
            } else {
                0.0
            }
        })
        .collect();
    {
        let (mut products, mut distances) = (0.0, 0.0);
        for j in 0..total {
            if has_lo[j] {
                products += (y[j] - lo[j]) * zl[j];
                distances += y[j] - lo[j];
            }
            if has_up[j] {
                products += (up[j] - y[j]) * zu[j];
                distances += up[j] - y[j];
            }
        }
        let zscale = zl.iter().chain(&zu).fold(0.0f64, |a, z| a.max(*z));
        let shift = if distances > 0.0 {
            (0.5 * products / distances).max(START_FLOOR * zscale.max(1.0))
        } else {
            0.0
        };
        for j in 0..total {
            if has_lo[j] {
                zl[j] += shift;
            }
            if has_up[j] {
                zu[j] += shift;
            }
        }
    }

    centre_narrow(&mut y, &mut zl, &mut zu, &lo, &up, &has_lo, &has_up);
    // Multipliers diverge where they grow far beyond their start, not
    // where they start large (a Hessian shifted by 1e10 starts them there).
    let lambda_start = lambda.iter().fold(1.0f64, |a, l| a.max(l.abs()));
    let (mut rd, mut rp) = (vec![0.0; total], vec![0.0; m]);
    // The distances to the bounds are kept as variables of their own, not
    // recomputed as y − lo: a variable within its bound's rounding unit
    // (the consistent gait's QPs at N_t = 64 reached w = 8e-18) would
    // otherwise give w = 0 and infinite curvature.
    let mut wl: Vec<f64> = (0..total)
        .map(|j| if has_lo[j] { y[j] - lo[j] } else { 1.0 })
        .collect();
    let mut wu: Vec<f64> = (0..total)
        .map(|j| if has_up[j] { up[j] - y[j] } else { 1.0 })
        .collect();
    let mut sigma = vec![0.0; total];
    let mut dual = vec![0.0; m];
    let (mut rhs, mut sol) = (vec![0.0; n + m], vec![0.0; n + m]);
    let mut bdy = vec![0.0; n + m];
    let (mut dy, mut dzl, mut dzu, mut dlam) = (
        vec![0.0; total],
        vec![0.0; total],
        vec![0.0; total],
        vec![0.0; m],
    );
    let (mut dy_aff, mut dzl_aff, mut dzu_aff) =
        (vec![0.0; total], vec![0.0; total], vec![0.0; total]);
    let gnorm = grad.iter().fold(1.0f64, |a, g| a.max(g.abs()));
    let pnorm = (0..m).fold(1.0f64, |a, i| a.max((qp.c[i] - b[i]).abs()));
    let mut best = (
        f64::INFINITY,
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    let mut failure = None;
    let mut iterations = 0;
    let mut residuals: [f64; 3];
    let mut trace: Vec<QpIterate> = Vec::new();
    // Consecutive long steps that left the primal residual in place.
    let (mut stuck, mut last_rp, mut last_alpha_p) = (0usize, f64::INFINITY, 0.0f64);
    let mut first_rp = f64::INFINITY;
    // The score of every iteration so far.
    let mut scores: Vec<f64> = Vec::new();
    // The average complementarity of every iteration so far.
    let mut mus: Vec<f64> = Vec::new();
    // Iterations in a row with only the dual residual left (then the score).
    let mut floor = 0usize;
    loop {
        // Residuals.
        v[..n].copy_from_slice(&y[..n]);
        v[n..].copy_from_slice(&lambda);
        kkt.base_product(&v, &mut prod);
        for j in 0..n {
            rd[j] = if fixed[j] {
                0.0
            } else {
                prod[j] + grad[j] - zl[j] + zu[j]
            };
        }
        for i in 0..m {
            rp[i] = prod[n + i] + qp.c[i] - b[i];
        }
        for (k, a) in aux.iter().enumerate() {
            let j = n + k;
            rd[j] = a.cost + a.coef * lambda[a.row] - zl[j] + zu[j];
            rp[a.row] += a.coef * y[j];
        }
        let (mut gap, mut worst) = (0.0, 0.0f64);
        for j in 0..total {
            if has_lo[j] {
                gap += wl[j] * zl[j];
                worst = worst.max(wl[j] * zl[j]);
            }
            if has_up[j] {
                gap += wu[j] * zu[j];
                worst = worst.max(wu[j] * zu[j]);
            }
        }
        let mu = if bounds > 0 { gap / bounds as f64 } else { 0.0 };
        let rd_norm = rd.iter().fold(0.0f64, |a, r| a.max(r.abs()));
        let rp_norm = rp.iter().fold(0.0f64, |a, r| a.max(r.abs()));
        // Residuals relative to the QP's data: the Newton systems give
        // about 1e-12 of them, not an absolute accuracy.
        // The NLP's complementarity is the largest product, not the average.
        let score = (rd_norm / gnorm)
            .max(rp_norm / pnorm)
            .max(10.0 * mu)
            .max(worst);
        residuals = [rd_norm / gnorm, rp_norm / pnorm, mu];
        trace.push(QpIterate {
            dual: residuals[0],
            primal: residuals[1],
            mu,
            centring: f64::NAN,
            alpha_primal: f64::NAN,
            alpha_dual: f64::NAN,
        });
        let rows_met = qp
            .row_tol
            .is_none_or(|t| rp.iter().zip(t).all(|(r, t)| r.abs() <= *t));
        if !mu.is_finite() || !y.iter().chain(&lambda).all(|v| v.is_finite()) {
            failure = Some("the iterates are not finite".into());
            break;
        }
        if score <= tol && rows_met {
            break;
        }
        // The best iterate with the linearised constraints met, scored by
        // its dual residual and complementarity.
        let score_dual = (rd_norm / gnorm).max(10.0 * mu);
        let rows_close = rp_norm / pnorm <= tol.max(1e-10);
        if rows_close && score_dual < best.0 {
            best = (
                score_dual,
                y.clone(),
                lambda.clone(),
                zl.clone(),
                zu.clone(),
                prod.clone(),
            );
        }
        // A QP whose rows are met but whose residuals no longer fall has
        // stalled: it ends here, with its best iterate where that is good
        // enough (below).
        scores.push(score);
        mus.push(mu);
        // Only the dual residual left, within a hundred times the
        // tolerance, and it no longer falls: a floor. (The QP has not
        // converged, so the score is that residual.)
        let only_dual = rows_met
            && rp_norm / pnorm <= tol
            && 10.0 * mu <= tol
            && worst <= tol
            && rd_norm / gnorm <= 100.0 * tol;
        floor = if only_dual { floor + 1 } else { 0 };
        if floor > DUAL_FLOOR_WINDOW && score > 0.5 * scores[scores.len() - 1 - DUAL_FLOOR_WINDOW] {
            failure = Some(format!(
                "stalled: with the rows and the complementarity met, the dual residual fell by less than half in {DUAL_FLOOR_WINDOW} iterations (dual {rd_norm:.1e}, primal {rp_norm:.1e}, mu {mu:.1e})"
            ));
            break;
        }
        if scores.len() > STALL_WINDOW
            && rows_close
            && score > 0.5 * scores[scores.len() - 1 - STALL_WINDOW]
        {
            failure = Some(format!(
                "stalled: the residuals fell by less than half in {STALL_WINDOW} iterations (dual {rd_norm:.1e}, primal {rp_norm:.1e}, mu {mu:.1e})"
            ));
            break;
        }
        if iterations >= max_iter {
            failure = Some(format!(
                "no convergence in {max_iter} iterations (dual {rd_norm:.1e}, primal {rp_norm:.1e}, mu {mu:.1e})"
            ));
            break;
        }
        // A step of length α removes the fraction α of the primal residual
        // when the rows can be met; long steps that remove nothing say they
        // cannot (the Newton systems are solved only in the least-squares
        // sense there). This ends the sagittal arm's inconsistent first QPs
        // after 48 and 119 iterations instead of 200 each, and none of the
        // consistent gait's slow QPs, whose long steps remove 17 % or more.
        if last_alpha_p >= 0.5 && rp_norm >= 0.99 * last_rp && rp_norm / pnorm > tol {
            stuck += 1;
        } else {
            stuck = 0;
        }
        last_rp = rp_norm;
        if iterations == 0 {
            first_rp = rp_norm;
        }
        // Rows that barely move early, or not far enough later, say the
        // linearisation is inconsistent: (iterations, share of the first
        // residual still left).
        let slow_rows = [
            (STALLED_ROWS_AFTER, 1.0 - STALLED_ROWS_REMOVED),
            (SLOW_ROWS_AFTER, 0.1),
        ]
        .into_iter()
        .find(|&(after, left)| iterations >= after && rp_norm > left * first_rp);
        if let (None, Some((after, left)), true) = (qp.elastic, slow_rows, rp_norm / pnorm > tol) {
            failure = Some(format!(
                "{after} iterations removed less than {:.0} % of the rows' residual: the linearised constraints look inconsistent (primal {rp_norm:.1e}, mu {mu:.1e})",
                100.0 * (1.0 - left)
            ));
            break;
        }
        if qp.elastic.is_none()
            && mus.len() > MU_WINDOW
            && rp_norm / pnorm > tol
            && mu > 0.5 * mus[mus.len() - 1 - MU_WINDOW]
        {
            failure = Some(format!(
                "the complementarity fell by less than half in {MU_WINDOW} iterations with the rows unmet: the linearised constraints look inconsistent (primal {rp_norm:.1e}, mu {mu:.1e})"
            ));
            break;
        }
        if stuck >= STUCK_STEPS {
            failure = Some(format!(
                "long steps leave the rows unmet: the linearised constraints look inconsistent (primal {rp_norm:.1e}, mu {mu:.1e})"
            ));
            break;
        }
        if lambda.iter().any(|l| l.abs() > 1e12 * lambda_start)
            || !(rd_norm + rp_norm + mu).is_finite()
        {
            failure =
                Some("multipliers diverge: the linearised constraints look inconsistent".into());
            break;
        }
        iterations += 1;
        // The Newton matrix.
        for j in 0..total {
            sigma[j] = 0.0;
            if has_lo[j] {
                sigma[j] += zl[j] / wl[j];
            }
            if has_up[j] {
                sigma[j] += zu[j] / wu[j];
            }
        }
        dual.fill(0.0);
        for (k, a) in aux.iter().enumerate() {
            dual[a.row] += 1.0 / curvature(sigma[n + k]);
        }
        if let Err(e) = kkt.factor(&sigma[..n], &dual) {
            failure = Some(format!("KKT factorisation failed: {e}"));
            break;
        }

        // Predictor (σ = 0), then corrector with centring.
        let mut target = 0.0;
        let mut corrector = false;
        for _pass in 0..2 {
            let c_lo = |j: usize, dya: &[f64], dzla: &[f64]| {
                let corr = if corrector { dya[j] * dzla[j] } else { 0.0 };
                if has_lo[j] {
                    (target - wl[j] * zl[j] - corr) / wl[j]
                } else {
                    0.0
                }
            };
            let c_up = |j: usize, dya: &[f64], dzua: &[f64]| {
                let corr = if corrector { -dya[j] * dzua[j] } else { 0.0 };
                if has_up[j] {
                    (target - wu[j] * zu[j] - corr) / wu[j]
                } else {
                    0.0
                }
            };
            let rho = |j: usize| -rd[j] + c_lo(j, &dy_aff, &dzl_aff) - c_up(j, &dy_aff, &dzu_aff);
            for j in 0..n {
                rhs[j] = if fixed[j] { 0.0 } else { rho(j) };
            }
            for i in 0..m {
                rhs[n + i] = -rp[i];
            }
            for (k, a) in aux.iter().enumerate() {
                rhs[n + a.row] -= a.coef * rho(n + k) / curvature(sigma[n + k]);
            }
            // The predictor only sets the centring and the second-order
            // term, so it is solved unrefined; the corrector, the step
            // taken, is refined. (Refining both, when refinement was
            // stationary: the sagittal arm's α_cc at N_t = 2048 in 19 SQP
            // iterations and 17.0 s instead of 10 and 4.9 s; the 22 thesis
            // cases kept their statuses and optima. With GMRES: 2048 in 9
            // iterations and 5.55 s against 3.9 s, the consistent gait at
            // 512 in 19 and 18.1 s against 11.4 s.)
            if corrector {
                kkt.solve_direction(&rhs, &mut sol);
            } else {
                kkt.solve_unrefined(&rhs, &mut sol);
            }
            dy[..n].copy_from_slice(&sol[..n]);
            dlam.copy_from_slice(&sol[n..]);
            for (k, a) in aux.iter().enumerate() {
                dy[n + k] = (rho(n + k) - a.coef * dlam[a.row]) / curvature(sigma[n + k]);
            }
            for j in 0..total {
                dzl[j] = if has_lo[j] {
                    c_lo(j, &dy_aff, &dzl_aff) - zl[j] / wl[j] * dy[j]
                } else {
                    0.0
                };
                dzu[j] = if has_up[j] {
                    c_up(j, &dy_aff, &dzu_aff) + zu[j] / wu[j] * dy[j]
                } else {
                    0.0
                };
            }
            if corrector {
                break;
            }
            // Centring from the affine step's complementarity.
            let ap = step_to_boundary(&wl, &dy, 1.0, &has_lo, 1.0)
                .min(step_to_boundary(&wu, &dy, -1.0, &has_up, 1.0));
            let ad = step_to_boundary(&zl, &dzl, 1.0, &has_lo, 1.0)
                .min(step_to_boundary(&zu, &dzu, 1.0, &has_up, 1.0));
            let mut gap_aff = 0.0;
            for j in 0..total {
                if has_lo[j] {
                    gap_aff += (wl[j] + ap * dy[j]) * (zl[j] + ad * dzl[j]);
                }
                if has_up[j] {
                    gap_aff += (wu[j] - ap * dy[j]) * (zu[j] + ad * dzu[j]);
                }
            }
            let mu_aff = if bounds > 0 {
                gap_aff / bounds as f64
            } else {
                0.0
            };
            let centring = if mu > 0.0 {
                (mu_aff / mu).clamp(0.0, 1.0).powi(3)
            } else {
                0.0
            };
            let infeasibility = (rd_norm / gnorm).max(rp_norm / pnorm);
            // Complementarity must not fall faster than the residuals: once
            // μ is small the multipliers are stuck at their bounds and the
            // dual residual can no longer be removed.
            let centring = if infeasibility > 10.0 * mu {
                centring.max(CENTRING_HELD)
            } else {
                centring
            };
            target = centring * mu;
            if let Some(last) = trace.last_mut() {
                last.centring = centring;
            }
            // The second-order term helps only when the affine step is long;
            // after a short one it dominates the direction, so centre only.
            if ap.min(ad) > 0.1 {
                dy_aff.copy_from_slice(&dy);
                dzl_aff.copy_from_slice(&dzl);
                dzu_aff.copy_from_slice(&dzu);
            } else {
                dy_aff.fill(0.0);
                dzl_aff.fill(0.0);
                dzu_aff.fill(0.0);
            }
            corrector = true;
        }
        let tau = (1.0 - mu).clamp(0.99, 0.9999);
        let alpha_p = step_to_boundary(&wl, &dy, 1.0, &has_lo, tau)
            .min(step_to_boundary(&wu, &dy, -1.0, &has_up, tau));
        let alpha_d = step_to_boundary(&zl, &dzl, 1.0, &has_lo, tau)
            .min(step_to_boundary(&zu, &dzu, 1.0, &has_up, tau));
        // Separate primal and dual step lengths where they leave smaller
        // residuals than one common length. (A common length stalls where a
        // tight band, e.g. the gait's ±1e-5 m toe band, stops the primal
        // step while the multipliers have far to go; separate lengths leave
        // (α_p − α_d) B̃ dy in the dual residual, which is large where B̃ dy is.)
        let (alpha_p, alpha_d) = {
            let common = alpha_p.min(alpha_d);
            v[..n].copy_from_slice(&dy[..n]);
            v[n..].fill(0.0);
            kkt.base_product(&v, &mut bdy);
            let mut rd_split = 0.0f64;
            for j in 0..total {
                let b_dy = if j < n && !fixed[j] { bdy[j] } else { 0.0 };
                rd_split =
                    rd_split.max(((1.0 - alpha_d) * rd[j] + (alpha_p - alpha_d) * b_dy).abs());
            }
            let split = (rd_split / gnorm).max((1.0 - alpha_p) * rp_norm / pnorm);
            let joint = (1.0 - common) * (rd_norm / gnorm).max(rp_norm / pnorm);
            if split < joint {
                (alpha_p, alpha_d)
            } else {
                (common, common)
            }
        };

        last_alpha_p = alpha_p;
        if let Some(last) = trace.last_mut() {
            last.alpha_primal = alpha_p;
            last.alpha_dual = alpha_d;
        }
        for j in 0..total {
            y[j] += alpha_p * dy[j];
            if has_lo[j] {
                wl[j] += alpha_p * dy[j];
            }
            if has_up[j] {
                wu[j] -= alpha_p * dy[j];
            }
            zl[j] += alpha_d * dzl[j];
            zu[j] += alpha_d * dzu[j];
        }
        for i in 0..m {
            lambda[i] += alpha_d * dlam[i];
        }
        dy_aff.fill(0.0);
        dzl_aff.fill(0.0);
        dzu_aff.fill(0.0);
    }
    // A failure after a feasible iterate of small dual residual (the Newton
    // systems lose accuracy as μ falls) returns that iterate: an inexact
    // step the line search still judges.
    if failure.is_some() && best.0 <= INEXACT {
        failure = None;
        y = best.1;
        lambda = best.2;
        zl = best.3;
        zu = best.4;
        prod = best.5;
    }
    // The multipliers of the plain QP (see Kkt::plain_multipliers).
    kkt.plain_multipliers(&prod[n..], qp.c, qp.r_lo, qp.r_up, &mut lambda);
    if failure.is_none() && !y.iter().chain(&lambda).all(|v| v.is_finite()) {
        failure = Some("the QP solution is not finite".into());
    }
    QpResult {
        d: y[..n].to_vec(),
        lambda,
        z_lo: zl[..n].to_vec(),
        z_up: zu[..n].to_vec(),
        jd: prod[n..].to_vec(),
        iterations,
        residuals,
        failure,
        trace,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sparse::Kind;

    fn run(
        hess: &[(usize, usize)],
        h: &[f64],
        jac: &[(usize, usize)],
        j: &[f64],
        n: usize,
        m: usize,
        qp: &QpProblem,
    ) -> QpResult {
        let equality: Vec<bool> = (0..m).map(|i| qp.r_lo[i] == qp.r_up[i]).collect();
        let mut kkt = Kkt::new(n, m, hess, jac, vec![false; n], &equality, Kind::Native).unwrap();
        kkt.set_base(h, 0.0, j, 0.0);
        solve(&mut kkt, qp, 1e-10, 100)
    }

    /// Asserts that `r` failed with a message starting `prefix` after
    /// `iterations` iterations; returns the message.
    fn assert_ended(r: QpResult, prefix: &str, iterations: usize) -> String {
        let failure = r.failure.unwrap_or_default();
        assert!(failure.starts_with(prefix), "{failure}");
        assert_eq!(r.iterations, iterations);
        failure
    }

    /// min ½d² − 1000 d, 0 ≤ d ≤ 1: d = 1, z_up = 999.
    fn far_bound() -> QpResult {
        let qp = QpProblem {
            grad: &[-1000.0],
            c: &[],
            d_lo: &[0.0],
            d_up: &[1.0],
            r_lo: &[],
            r_up: &[],
            elastic: None,
            row_tol: None,
        };
        run(&[(0, 0)], &[1.0], &[], &[], 1, 0, &qp)
    }

    #[test]
    fn a_far_bound_is_reached() {
        let r = far_bound();
        assert!(
            r.failure.is_none(),
            "{:?} after {}",
            r.failure,
            r.iterations
        );
        assert!(
            (r.d[0] - 1.0).abs() < 1e-8 && (r.z_up[0] - 999.0).abs() < 1e-5,
            "{r:?}"
        );
    }

    #[test]
    fn the_trace_has_every_iterate_and_the_steps_between() {
        // The far bound's QP: each iterate's residuals once, the last one's
        // those of the result, and a step in (0, 1] from every other.
        let r = far_bound();
        assert!(r.failure.is_none() && r.iterations > 1, "{r:?}");
        assert_eq!(r.trace.len(), r.iterations + 1);
        let (last, steps) = r.trace.split_last().unwrap();
        assert_eq!([last.dual, last.primal, last.mu], r.residuals);
        assert!(last.alpha_primal.is_nan() && last.centring.is_nan());
        for it in steps {
            for a in [it.alpha_primal, it.alpha_dual] {
                assert!(a > 0.0 && a <= 1.0, "{it:?}");
            }
            assert!((0.0..=1.0).contains(&it.centring), "{it:?}");
        }
        assert!(last.mu < 1e-6 * r.trace[0].mu, "{:?}", r.trace);
    }

    #[test]
    fn an_equality_and_an_inequality_row() {
        // min ½(d0² + d1²) s.t. d0 + d1 = 2 + c0 ... with c = (−2, 0):
        // d0 + d1 − 2 = 0 → d0 + d1 = 2 ; d0 − d1 ≥ 1 (row 1) → d = (1.5, 0.5).
        let qp = QpProblem {
            grad: &[0.0, 0.0],
            c: &[-2.0, 0.0],
            d_lo: &[f64::NEG_INFINITY; 2],
            d_up: &[f64::INFINITY; 2],
            r_lo: &[0.0, 1.0],
            r_up: &[0.0, f64::INFINITY],
            elastic: None,
            row_tol: None,
        };
        let r = run(
            &[(0, 0), (1, 1)],
            &[1.0, 1.0],
            &[(0, 0), (0, 1), (1, 0), (1, 1)],
            &[1.0, 1.0, 1.0, -1.0],
            2,
            2,
            &qp,
        );
        assert!(r.failure.is_none(), "{:?}", r.failure);
        assert!(
            (r.d[0] - 1.5).abs() < 1e-8 && (r.d[1] - 0.5).abs() < 1e-8,
            "{r:?}"
        );
    }

    #[test]
    fn large_multipliers_from_the_start_are_no_divergence() {
        // min ½ 1e14 (d0² + d1²) s.t. d0 + d1 = 2, 0 ≤ d ≤ 10: d = (1, 1)
        // with λ = 1e14 at the optimum. (The divergence test was absolute,
        // |λ| > 1e12, and failed this QP; the high jump with T = 0.4 s at N_t = 128,
        // whose Hessian was shifted by up to 1e10, took 68 SQP iterations
        // with it and 20 without.)
        let qp = QpProblem {
            grad: &[0.0, 0.0],
            c: &[-2.0],
            d_lo: &[0.0; 2],
            d_up: &[10.0; 2],
            r_lo: &[0.0],
            r_up: &[0.0],
            elastic: None,
            row_tol: None,
        };
        let r = run(
            &[(0, 0), (1, 1)],
            &[1e14, 1e14],
            &[(0, 0), (0, 1)],
            &[1.0, 1.0],
            2,
            1,
            &qp,
        );
        assert!(r.failure.is_none(), "{:?}", r.failure);
        assert!(
            (r.d[0] - 1.0).abs() < 1e-8 && (r.d[1] - 1.0).abs() < 1e-8,
            "{r:?}"
        );
    }

    /// Rows d_i − d_{i+1} = total / (n − 1) for i < n − 1 with 0 ≤ d ≤ 1
    /// and gradient `grad` on every variable: the rows need
    /// d_0 = total + d_{n−1}, which the bounds forbid for total > 1.
    fn forbidden_chain(n: usize, total: f64, grad: f64) -> QpResult {
        let m = n - 1;
        let delta = total / m as f64;
        let mut jac = Vec::new();
        let mut j = Vec::new();
        for i in 0..m {
            jac.extend([(i, i), (i, i + 1)]);
            j.extend([1.0, -1.0]);
        }
        let qp = QpProblem {
            grad: &vec![grad; n],
            c: &vec![-delta; m],
            d_lo: &vec![0.0; n],
            d_up: &vec![1.0; n],
            r_lo: &vec![0.0; m],
            r_up: &vec![0.0; m],
            elastic: None,
            row_tol: None,
        };
        let diagonal: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
        run(&diagonal, &vec![1.0; n], &jac, &j, n, m, &qp)
    }

    #[test]
    fn an_inconsistent_qp_whose_complementarity_stalls_ends_early() {
        // The chain over 101 variables asking for d_0 = 1.02 + d_100, with
        // a gradient of 1: the least residual is small against the first
        // (the 90 % rule never fires), and μ stalls near 0.08. (Without the
        // rule the QP ended after 32 iterations, its multipliers diverging.)
        let r = forbidden_chain(101, 1.02, 1.0);
        assert_ended(
            r,
            &format!("the complementarity fell by less than half in {MU_WINDOW} iterations"),
            MU_WINDOW,
        );
    }

    #[test]
    fn rows_that_the_bounds_forbid_end_the_qp_early() {
        // The chain over 31 variables asking for d_0 = 1.2 + d_30: the
        // least residual the rows leave is 1/6 of their δ = 1.2 / 30.
        // (Without the rule the QP ended 2 iterations later, its
        // multipliers diverging.)
        let r = forbidden_chain(31, 1.2, 0.0);
        let prefix = format!("{SLOW_ROWS_AFTER} iterations");
        let failure = assert_ended(r, &prefix, SLOW_ROWS_AFTER);
        assert!(failure.contains("inconsistent"), "{failure}");
    }

    #[test]
    fn rows_the_steps_cannot_move_end_the_qp_before_the_slow_rows_test() {
        // One row asks for d = 1 where d's box is [0, 1e-3]: every step is
        // cut at the box, and the residual can fall by 0.1 % at most.
        let qp = QpProblem {
            grad: &[0.0],
            c: &[-1.0],
            d_lo: &[0.0],
            d_up: &[1e-3],
            r_lo: &[0.0],
            r_up: &[0.0],
            elastic: None,
            row_tol: None,
        };
        let r = run(&[(0, 0)], &[1.0], &[(0, 0)], &[1.0], 1, 1, &qp);
        let prefix = format!("{STALLED_ROWS_AFTER} iterations removed less than 5 %");
        assert_ended(r, &prefix, STALLED_ROWS_AFTER);
    }

    #[test]
    fn a_narrow_variable_starts_centred_with_balanced_products() {
        // Variable 1's box is 2e-5 wide, variable 0's is wide.
        let (lo, up) = ([0.0, 1.0], [10.0, 1.0 + 2e-5]);
        let (mut y, mut zl, mut zu) = ([1e-4, 1.0 + 2e-6], [3.0, 5.0], [1.0, 2.0]);
        let on = [true, true];
        centre_narrow(&mut y, &mut zl, &mut zu, &lo, &up, &on, &on);
        assert_eq!(y[0], 1e-4, "a wide box keeps its point");
        assert!((y[1] - (1.0 + 1e-5)).abs() < 1e-15, "{y:?}");
        assert!(
            (zl[1] - zu[1] - 3.0).abs() < 1e-6,
            "z_L − z_U kept: {zl:?} {zu:?}"
        );
        let mu0 = (1e-4 * 3.0 + 9.9999 * 1.0 + 2e-6 * 5.0 + 1.8e-5 * 2.0) / 4.0;
        for p in [(y[1] - lo[1]) * zl[1], (up[1] - y[1]) * zu[1]] {
            assert!(p >= mu0, "product {p} below μ₀ = {mu0}");
        }
    }

    #[test]
    fn narrow_bands_do_not_hold_the_first_steps() {
        // Twenty rows d_i + c_i held to a band of ±1e-5 (the gait's toe
        // band), each far from it at d = 0: min ½|d|² − Σ d_i, |d_i| ≤ 10.
        // Started at the bands' edges, the QP took 11 iterations; centred, 6.
        let n = 20;
        let c: Vec<f64> = (0..n).map(|i| 0.1 * (i + 1) as f64).collect();
        let qp = QpProblem {
            grad: &vec![-1.0; n],
            c: &c,
            d_lo: &vec![-10.0; n],
            d_up: &vec![10.0; n],
            r_lo: &vec![-1e-5; n],
            r_up: &vec![1e-5; n],
            elastic: None,
            row_tol: None,
        };
        let diagonal: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
        let r = run(
            &diagonal,
            &vec![1.0; n],
            &diagonal,
            &vec![1.0; n],
            n,
            n,
            &qp,
        );
        assert!(r.failure.is_none(), "{:?}", r.failure);
        for i in 0..n {
            assert!((r.d[i] + c[i]).abs() <= 1e-5 + 1e-9, "d[{i}] = {}", r.d[i]);
        }
        assert!(r.iterations <= 8, "{} iterations", r.iterations);
    }

    #[test]
    fn a_dual_residual_at_its_floor_ends_the_qp_soon() {
        // min ½dᵀHd + gᵀd over −1 ≤ d ≤ 1, H tridiagonal, asked for a
        // tolerance below round-off: the bounds and the complementarity
        // are met, the dual residual stops at its floor, and the QP ends
        // a few iterations later with the best iterate, not after the
        // stall window.
        let n = 8;
        let mut hess = Vec::new();
        let mut h = Vec::new();
        for i in 0..n {
            hess.push((i, i));
            h.push(2.3 + 0.1 * i as f64);
            if i + 1 < n {
                hess.push((i + 1, i));
                h.push(-0.7);
            }
        }
        let grad: Vec<f64> = (0..n).map(|i| (1.7 * i as f64).sin() * 3.1).collect();
        let qp = QpProblem {
            grad: &grad,
            c: &[],
            d_lo: &[-1.0; 8],
            d_up: &[1.0; 8],
            r_lo: &[],
            r_up: &[],
            elastic: None,
            row_tol: None,
        };
        let tol = 1e-17;
        let mut kkt = Kkt::new(n, 0, &hess, &[], vec![false; n], &[], Kind::Native).unwrap();
        kkt.set_base(&h, 0.0, &[], 0.0);
        let r = solve(&mut kkt, &qp, tol, 200);
        assert!(r.failure.is_none(), "{:?}", r.failure);
        let floor = r
            .trace
            .iter()
            .position(|it| it.primal <= tol && 10.0 * it.mu <= tol && it.dual <= 100.0 * tol)
            .expect("the floor is reached");
        assert!(r.trace[floor].dual > tol, "{:?}", r.trace[floor]);
        assert!(
            r.iterations <= floor + DUAL_FLOOR_WINDOW + 3,
            "{} iterations, the floor from iteration {floor}",
            r.iterations
        );
        // The solution: stationarity on the free variables, signs on the others.
        let mut hd = vec![0.0; n];
        for (&(i, j), &v) in hess.iter().zip(&h) {
            hd[i] += v * r.d[j];
            if i != j {
                hd[j] += v * r.d[i];
            }
        }
        for i in 0..n {
            let g = hd[i] + grad[i];
            if r.d[i] > -1.0 + 1e-9 && r.d[i] < 1.0 - 1e-9 {
                assert!(g.abs() < 1e-12, "d[{i}] = {}: gradient {g}", r.d[i]);
            } else if r.d[i] <= -1.0 + 1e-9 {
                assert!(g > -1e-12, "d[{i}] at its lower bound: gradient {g}");
            } else {
                assert!(g < 1e-12, "d[{i}] at its upper bound: gradient {g}");
            }
        }
    }
}

#[cfg(test)]
mod random {
    use super::*;
    use sparse::Kind;

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    #[test]
    fn random_boxed_qps_converge_quickly() {
        for seed in 1..6u64 {
            let mut rng = Lcg(seed);
            let (n, m) = (60, 25);
            let hess: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
            let h: Vec<f64> = (0..n)
                .map(|i| {
                    if i % 3 == 0 {
                        0.0
                    } else {
                        0.5 + rng.next().abs()
                    }
                })
                .collect();
            let mut jac = Vec::new();
            let mut j = Vec::new();
            for r in 0..m {
                for c in [r * 2, r * 2 + 1, r * 2 + 2, (r * 7) % n] {
                    jac.push((r, c));
                    j.push(rng.next() * 10.0);
                }
            }
            let grad: Vec<f64> = (0..n).map(|_| rng.next() * 100.0).collect();
            let c: Vec<f64> = (0..m).map(|_| rng.next() * 5.0).collect();
            let d_lo: Vec<f64> = (0..n).map(|_| -1.0 - rng.next().abs()).collect();
            let d_up: Vec<f64> = (0..n).map(|_| 1.0 + rng.next().abs()).collect();
            let r_lo: Vec<f64> = (0..m)
                .map(|i| {
                    if i % 4 == 0 {
                        -1.0
                    } else if i % 5 == 0 {
                        f64::NEG_INFINITY
                    } else {
                        0.0
                    }
                })
                .collect();
            let r_up: Vec<f64> = (0..m).map(|i| if i % 4 == 0 { 1.0 } else { 0.0 }).collect();
            let fixed: Vec<bool> = (0..n).map(|j| j % 11 == 0).collect();
            let d_lo: Vec<f64> = (0..n)
                .map(|j| {
                    if fixed[j] {
                        0.0
                    } else if j % 7 == 0 {
                        f64::NEG_INFINITY
                    } else {
                        d_lo[j]
                    }
                })
                .collect();
            let d_up: Vec<f64> = (0..n)
                .map(|j| if fixed[j] { 0.0 } else { d_up[j] })
                .collect();
            let qp = QpProblem {
                grad: &grad,
                c: &c,
                d_lo: &d_lo,
                d_up: &d_up,
                r_lo: &r_lo,
                r_up: &r_up,
                elastic: Some(1e3),
                row_tol: None,
            };
            let equality: Vec<bool> = (0..m).map(|i| r_lo[i] == r_up[i]).collect();
            let mut kkt = Kkt::new(n, m, &hess, &jac, fixed, &equality, Kind::Native).unwrap();
            kkt.set_base(&h, 0.0, &j, 1.0);
            let r = solve(&mut kkt, &qp, 1e-9, 100);
            let r2 = {
                let qp = QpProblem {
                    elastic: None,
                    row_tol: None,
                    ..qp
                };
                solve(&mut kkt, &qp, 1e-9, 100)
            };
            assert!(
                r2.failure.is_none(),
                "seed {seed} (not elastic): {:?}",
                r2.failure
            );
            assert!(
                r2.iterations < 40,
                "seed {seed} (not elastic): {} iterations",
                r2.iterations
            );
            assert!(r.failure.is_none(), "seed {seed}: {:?}", r.failure);
            assert!(
                r.iterations < 40,
                "seed {seed}: {} iterations",
                r.iterations
            );
        }
    }
}
