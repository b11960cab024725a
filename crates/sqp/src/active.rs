//! The QP subproblem solved on a guessed active set: a primal-dual
//! active-set iteration (Hintermüller, Ito and Kunisch's semismooth Newton
//! form) started from the previous QP's active set, with one factorisation
//! of the KKT pattern of [`crate::kkt::Kkt`] per guess.
//!
//! Near an SQP solution the active set changes little from one iterate to
//! the next, so the first guess is usually the answer: one factorisation
//! and a check of its bounds and multipliers' signs, where the
//! interior-point QP ([`crate::qp`]) takes tens of them. A guess that does
//! not settle within a few corrections, or whose face the convexified
//! Hessian is not positive definite on, is given up and the caller falls
//! back to the interior-point QP. The solution it returns is the QP's
//! exact one (to the linear solves' accuracy), not one at a tolerance.
//!
//! On a face, a variable on a bound is fixed there (its row and column
//! decoupled by a curvature [`HUGE`] times the rest, its known value
//! moved to the right-hand side) and an inequality row either holds as an
//! equality at its bound or drops out (its multiplier pinned to zero by a
//! dual diagonal of [`HUGE`]).

use crate::kkt::Kkt;
use crate::qp::{QpProblem, QpResult};

/// Which bound a variable or an inequality row holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    Free,
    Lower,
    Upper,
}

/// The bounds a QP solution holds: one side per variable, one per row
/// (equality rows always [`Side::Free`]: they hold regardless).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ActiveSet {
    pub vars: Vec<Side>,
    pub rows: Vec<Side>,
}

/// The diagonal that decouples a fixed variable or a dropped row.
const HUGE: f64 = 1e20;

/// The largest backward error of a face's solution: more says the face
/// is degenerate (redundant active bounds, its KKT matrix singular but for
/// the static regularisation), and its solution is not the QP's.
const MAX_BACKWARD_ERROR: f64 = 1e-10;

/// The most corrections of a face's solution against its own equations
/// ([`Face::refine`]).
const FACE_REFINEMENTS: usize = 3;

/// How far outside its bound a free variable may end (relative to
/// `1 + |bound|`) before it is put on the bound; less is clipped, where
/// the rows the face holds stay within their tolerance after the clip
/// ([`Face::rows_met`]), and otherwise also put on the bound.
const VAR_SLACK: f64 = 1e-12;

/// How far outside its bounds an inactive row may end (relative to
/// `1 + |bound|`). Not the QP's tolerance: the gait's toe band is
/// ±1e-5 m wide, and rows left 1e-6 outside it made the SQP cycle between
/// two active sets.
const ROW_SLACK: f64 = 1e-12;

impl ActiveSet {
    /// The active set of a QP's solution: a bound whose multiplier exceeds
    /// the distance to it (the rule the convexification uses).
    pub fn of(qp: &QpProblem, r: &QpResult) -> ActiveSet {
        let vars = (0..qp.grad.len())
            .map(|j| {
                if qp.d_lo[j].is_finite() && r.z_lo[j] > 0.0 && r.z_lo[j] > r.d[j] - qp.d_lo[j] {
                    Side::Lower
                } else if qp.d_up[j].is_finite()
                    && r.z_up[j] > 0.0
                    && r.z_up[j] > qp.d_up[j] - r.d[j]
                {
                    Side::Upper
                } else {
                    Side::Free
                }
            })
            .collect();
        let rows = (0..qp.c.len())
            .map(|i| {
                let (lo, up, l) = (qp.r_lo[i], qp.r_up[i], r.lambda[i]);
                let value = r.jd[i] + qp.c[i];
                if lo == up {
                    Side::Free
                } else if l < 0.0 && value - lo < -l {
                    Side::Lower
                } else if l > 0.0 && up - value < l {
                    Side::Upper
                } else {
                    Side::Free
                }
            })
            .collect();
        ActiveSet { vars, rows }
    }

    /// How many bounds are active.
    pub fn len(&self) -> usize {
        self.vars
            .iter()
            .chain(&self.rows)
            .filter(|s| **s != Side::Free)
            .count()
    }
}

/// The equations of a face: each free variable's stationarity, each held
/// row at its bound.
struct Face<'a> {
    qp: &'a QpProblem<'a>,
    /// The augmented QP's gradient.
    grad: &'a [f64],
    equality: &'a [bool],
}

impl Face<'_> {
    /// Whether row `i` holds on the face (an equality, or held at a bound).
    fn holds(&self, set: &ActiveSet, i: usize) -> bool {
        self.equality[i] || set.rows[i] != Side::Free
    }

    /// The face's residual at a point whose base product is `prod`:
    /// minus each free variable's stationarity and each held row's
    /// distance to its bound into `rhs`, zero for fixed variables and
    /// dropped rows; returns the largest stationarity.
    fn residual(&self, kkt: &Kkt, set: &ActiveSet, prod: &[f64], rhs: &mut [f64]) -> f64 {
        let (n, qp) = (kkt.n, self.qp);
        let mut worst = 0.0f64;
        for j in 0..n {
            rhs[j] = if kkt.is_fixed(j) || set.vars[j] != Side::Free {
                0.0
            } else {
                -self.grad[j] - prod[j]
            };
            worst = worst.max(rhs[j].abs());
        }
        for i in 0..kkt.m {
            let target = match set.rows[i] {
                _ if self.equality[i] => Some(qp.r_lo[i]),
                Side::Lower => Some(qp.r_lo[i]),
                Side::Upper => Some(qp.r_up[i]),
                Side::Free => None,
            };
            rhs[n + i] = target.map_or(0.0, |t| t - qp.c[i] - prod[n + i]);
        }
        worst
    }

    /// Whether the step `d` meets every row the face holds (equalities and
    /// rows at a bound) to the QP's absolute row tolerance, where it has
    /// one. A clip by round-off can break it: on the sagittal arm at
    /// N_t = 2048, with the corrections' limit raised to 100 (a trial), a
    /// clip of 7.5e-13 left a row 3.3e-11 off, 4.5e3 times its tolerance,
    /// and the SQP stepped in place for four iterations.
    /// `prod` gets `[B̃ d; J d]`; `work` is work space.
    fn rows_met(
        &self,
        kkt: &Kkt,
        set: &ActiveSet,
        d: &[f64],
        work: &mut [f64],
        prod: &mut [f64],
    ) -> bool {
        let Some(row_tol) = self.qp.row_tol else {
            return true;
        };
        let n = kkt.n;
        work[..n].copy_from_slice(d);
        work[n..].fill(0.0);
        kkt.base_product(work, prod);
        // The rows' part of the face's residual depends on `J d` alone
        // (zero on the rows the face drops).
        self.residual(kkt, set, prod, work);
        work[n..].iter().zip(row_tol).all(|(r, t)| r.abs() <= *t)
    }

    /// Corrects the face's solution `v` against the face's equations with
    /// the face's factorisation in `kkt`, at most [`FACE_REFINEMENTS`]
    /// times, until its largest stationarity is at most `target`; leaves
    /// `v`'s base product in `prod`.
    ///
    /// The KKT solve ends at a componentwise backward error, which bounds
    /// a row's residual by its terms `|K| |v|`: on the high jump (steps of
    /// 8 to 32) that let free variables' stationarity reach 1.7e-3 against
    /// a tolerance of 9.7e-5, and on the pivoting factorisation its
    /// T = 0.4 s variants ended *acceptable*, the SQP's dual infeasibility
    /// held at 1.04e-5 by those step QPs. One correction brought those
    /// faces to 5e-8–3e-7 (vendor-notes.md).
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &self,
        kkt: &mut Kkt,
        set: &ActiveSet,
        target: f64,
        v: &mut [f64],
        prod: &mut [f64],
        rhs: &mut [f64],
        correction: &mut [f64],
    ) {
        let n = kkt.n;
        for k in 0..=FACE_REFINEMENTS {
            kkt.base_product(v, prod);
            if self.residual(kkt, set, prod, rhs) <= target || k == FACE_REFINEMENTS {
                return;
            }
            kkt.solve(rhs, correction);
            for j in (0..n).filter(|&j| set.vars[j] == Side::Free && !kkt.is_fixed(j)) {
                v[j] += correction[j];
            }
            for i in (0..kkt.m).filter(|&i| self.holds(set, i)) {
                v[n + i] += correction[n + i];
            }
        }
    }
}

/// Clips the free variables of a settled face's step `d` that end outside
/// their bounds (by at most [`VAR_SLACK`], or the face would not have
/// settled) to those bounds; returns each with the side it was clipped to.
fn clip(d: &mut [f64], set: &ActiveSet, kkt: &Kkt, qp: &QpProblem) -> Vec<(usize, Side)> {
    let mut clipped = Vec::new();
    for j in (0..d.len()).filter(|&j| set.vars[j] == Side::Free && !kkt.is_fixed(j)) {
        if d[j] < qp.d_lo[j] {
            d[j] = qp.d_lo[j];
            clipped.push((j, Side::Lower));
        } else if d[j] > qp.d_up[j] {
            d[j] = qp.d_up[j];
            clipped.push((j, Side::Upper));
        }
    }
    clipped
}

/// Solves the QP (not in elastic mode) from the active set `guess`,
/// correcting it at most `max_iter` times. Returns the solution and its
/// active set, or why the guess was given up.
pub(crate) fn solve(
    kkt: &mut Kkt,
    qp: &QpProblem,
    guess: &ActiveSet,
    tol: f64,
    max_iter: usize,
) -> Result<(QpResult, ActiveSet), String> {
    debug_assert!(qp.elastic.is_none());
    let (n, m) = (kkt.n, kkt.m);
    let equality: Vec<bool> = (0..m).map(|i| qp.r_lo[i] == qp.r_up[i]).collect();
    let mut set = guess.clone();
    // Sides without a bound, on fixed variables or on equality rows mean nothing.
    let bounded = |side: Side, lo: f64, up: f64| match side {
        Side::Free => true,
        Side::Lower => lo.is_finite(),
        Side::Upper => up.is_finite(),
    };
    for j in 0..n {
        if kkt.is_fixed(j) || !bounded(set.vars[j], qp.d_lo[j], qp.d_up[j]) {
            set.vars[j] = Side::Free;
        }
    }
    for i in 0..m {
        if equality[i] || !bounded(set.rows[i], qp.r_lo[i], qp.r_up[i]) {
            set.rows[i] = Side::Free;
        }
    }
    let grad = kkt.augmented_gradient(qp.grad, qp.c, qp.r_lo, qp.r_up);
    let face = Face {
        qp,
        grad: &grad,
        equality: &equality,
    };
    let gnorm = grad.iter().fold(1.0f64, |a, g| a.max(g.abs()));
    let dual_tol = tol * gnorm;
    let (mut v, mut prod) = (vec![0.0; n + m], vec![0.0; n + m]);
    let (mut rhs, mut sol) = (vec![0.0; n + m], vec![0.0; n + m]);
    let (mut sigma, mut dual) = (vec![0.0; n], vec![0.0; m]);
    let bound_of = |j: usize, side: Side| match side {
        Side::Lower => qp.d_lo[j],
        Side::Upper => qp.d_up[j],
        Side::Free => 0.0,
    };
    for iteration in 1..=max_iter {
        // The known part: variables on their bounds.
        v.fill(0.0);
        for j in 0..n {
            v[j] = bound_of(j, set.vars[j]);
            sigma[j] = if set.vars[j] == Side::Free { 0.0 } else { HUGE };
        }
        kkt.base_product(&v, &mut prod);
        for i in 0..m {
            dual[i] = if !equality[i] && set.rows[i] == Side::Free {
                HUGE
            } else {
                0.0
            };
        }
        match kkt.factor(&sigma, &dual) {
            Ok(i) if i.positive == n && i.negative == m => {}
            Ok(i) => {
                return Err(format!(
                    "the Hessian is not positive definite on the face (inertia {}, {}, {})",
                    i.positive, i.negative, i.zero
                ))
            }
            Err(e) => return Err(format!("KKT factorisation failed: {e}")),
        }
        face.residual(kkt, &set, &prod, &mut rhs);
        let error = kkt.solve(&rhs, &mut sol);
        if error > MAX_BACKWARD_ERROR {
            return Err(format!(
                "the face's KKT system is singular (backward error {error:.1e})"
            ));
        }
        for j in 0..n {
            v[j] = match set.vars[j] {
                Side::Free if !kkt.is_fixed(j) => sol[j],
                Side::Free => 0.0,
                side => bound_of(j, side),
            };
        }
        for i in 0..m {
            v[n + i] = if face.holds(&set, i) { sol[n + i] } else { 0.0 };
        }
        if !v.iter().all(|x| x.is_finite()) {
            return Err("the face's solution is not finite".into());
        }
        face.refine(
            kkt,
            &set,
            0.1 * dual_tol,
            &mut v,
            &mut prod,
            &mut rhs,
            &mut sol,
        );
        // Its bounds and multipliers' signs; the guess corrected where they fail.
        let mut changed = false;
        let mut dual_left = 0.0f64;
        for j in (0..n).filter(|&j| !kkt.is_fixed(j)) {
            let (d, lo, up) = (v[j], qp.d_lo[j], qp.d_up[j]);
            let stationarity = prod[j] + grad[j];
            match set.vars[j] {
                Side::Free => {
                    if d < lo - VAR_SLACK * (1.0 + lo.abs()) {
                        set.vars[j] = Side::Lower;
                        changed = true;
                    } else if d > up + VAR_SLACK * (1.0 + up.abs()) {
                        set.vars[j] = Side::Upper;
                        changed = true;
                    }
                    dual_left = dual_left.max(stationarity.abs());
                }
                Side::Lower if stationarity < -dual_tol => {
                    set.vars[j] = Side::Free;
                    changed = true;
                }
                Side::Upper if stationarity > dual_tol => {
                    set.vars[j] = Side::Free;
                    changed = true;
                }
                Side::Lower => dual_left = dual_left.max((-stationarity).max(0.0)),
                Side::Upper => dual_left = dual_left.max(stationarity.max(0.0)),
            }
        }
        let mut primal_left = 0.0f64;
        for i in (0..m).filter(|&i| !equality[i]) {
            let (value, lo, up, l) = (prod[n + i] + qp.c[i], qp.r_lo[i], qp.r_up[i], v[n + i]);
            let slack = ROW_SLACK * (1.0 + lo.abs().min(up.abs()));
            match set.rows[i] {
                Side::Free => {
                    if value < lo - slack {
                        set.rows[i] = Side::Lower;
                        changed = true;
                    } else if value > up + slack {
                        set.rows[i] = Side::Upper;
                        changed = true;
                    }
                    primal_left = primal_left.max(lo - value).max(value - up);
                }
                // The slack's multiplier is −λ at the lower bound, λ at the upper.
                Side::Lower if l > dual_tol => {
                    set.rows[i] = Side::Free;
                    changed = true;
                }
                Side::Upper if l < -dual_tol => {
                    set.rows[i] = Side::Free;
                    changed = true;
                }
                _ => {}
            }
        }
        if changed {
            continue;
        }
        // Settled: the face's solution is the QP's, with the free variables
        // that end outside their bounds by round-off clipped to them.
        let mut d = v[..n].to_vec();
        let clipped = clip(&mut d, &set, kkt, qp);
        let mut jd = prod[n..].to_vec();
        if !clipped.is_empty() {
            if !face.rows_met(kkt, &set, &d, &mut sol, &mut rhs) {
                for &(j, side) in &clipped {
                    set.vars[j] = side;
                }
                continue;
            }
            jd.copy_from_slice(&rhs[n..]);
        }
        let (mut z_lo, mut z_up) = (vec![0.0; n], vec![0.0; n]);
        for j in (0..n).filter(|&j| !kkt.is_fixed(j)) {
            let stationarity = prod[j] + grad[j];
            match set.vars[j] {
                Side::Free => {}
                Side::Lower => z_lo[j] = stationarity.max(0.0),
                Side::Upper => z_up[j] = (-stationarity).max(0.0),
            }
        }
        let mut lambda = v[n..].to_vec();
        for i in (0..m).filter(|&i| !equality[i]) {
            lambda[i] = match set.rows[i] {
                Side::Free => 0.0,
                Side::Lower => lambda[i].min(0.0),
                Side::Upper => lambda[i].max(0.0),
            };
        }
        kkt.plain_multipliers(&jd, qp.c, qp.r_lo, qp.r_up, &mut lambda);
        let pnorm = (0..m).fold(1.0f64, |a, i| a.max(qp.c[i].abs()));
        let result = QpResult {
            d,
            lambda,
            z_lo,
            z_up,
            jd,
            iterations: iteration,
            residuals: [dual_left / gnorm, primal_left / pnorm, 0.0],
            failure: None,
            trace: Vec::new(),
        };
        return Ok((result, set));
    }
    Err(format!(
        "the active set did not settle in {max_iter} corrections"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sparse::Kind;

    /// min ½‖d‖² − gᵀd over 0 ≤ d ≤ 1 with one row d0 + d1 ≥ 1.5 and one
    /// equality d2 − d3 = 0. For g = (0, 0, 1, 0) the solution is
    /// d = (0.75, 0.75, 0.5, 0.5): the row holds at its bound, no variable
    /// is on one. Returns the KKT matrix and the QP's gradient −g.
    fn problem() -> (Kkt, Vec<f64>) {
        let hess: Vec<(usize, usize)> = (0..4).map(|i| (i, i)).collect();
        let jac = [(0, 0), (0, 1), (1, 2), (1, 3)];
        let mut kkt = Kkt::new(
            4,
            2,
            &hess,
            &jac,
            vec![false; 4],
            &[false, true],
            Kind::Native,
        )
        .unwrap();
        kkt.set_base(&[1.0; 4], 0.0, &[1.0, 1.0, 1.0, -1.0], 0.0);
        (kkt, vec![0.0, 0.0, -1.0, 0.0])
    }

    /// The QP of [`problem`] with gradient `grad`.
    fn boxed(grad: &[f64]) -> QpProblem<'_> {
        QpProblem {
            grad,
            c: &[0.0, 0.0],
            d_lo: &[0.0; 4],
            d_up: &[1.0; 4],
            r_lo: &[1.5, 0.0],
            r_up: &[f64::INFINITY, 0.0],
            elastic: None,
            row_tol: None,
        }
    }

    #[test]
    fn a_wrong_guess_is_corrected_to_the_qps_solution() {
        let (mut kkt, grad) = problem();
        let qp = boxed(&grad);
        // Guess: d0 on its upper bound, the row inactive.
        let guess = ActiveSet {
            vars: vec![Side::Upper, Side::Free, Side::Free, Side::Free],
            rows: vec![Side::Free, Side::Free],
        };
        let (r, set) = solve(&mut kkt, &qp, &guess, 1e-10, 10).unwrap();
        let expected = [0.75, 0.75, 0.5, 0.5];
        for (d, e) in r.d.iter().zip(expected) {
            assert!((d - e).abs() < 1e-12, "{:?}", r.d);
        }
        assert_eq!(set.rows[0], Side::Lower);
        assert!(set.vars.iter().all(|s| *s == Side::Free), "{set:?}");
        // The row's multiplier: stationarity d0 + λ0 = 0 → λ0 = −0.75.
        assert!((r.lambda[0] + 0.75).abs() < 1e-12, "{:?}", r.lambda);
        assert!(r.iterations >= 2);
        // Started from its own answer, one factorisation settles it.
        let (again, _) = solve(&mut kkt, &qp, &set, 1e-10, 10).unwrap();
        assert_eq!(again.iterations, 1);
        assert_eq!(ActiveSet::of(&qp, &again), set);
    }

    #[test]
    fn a_face_solution_is_corrected_against_the_face_equations() {
        let (mut kkt, grad) = problem();
        let qp = boxed(&grad);
        let guess = ActiveSet {
            vars: vec![Side::Free; 4],
            rows: vec![Side::Lower, Side::Free],
        };
        // Settled on its first face, which stays factorised.
        let (r, set) = solve(&mut kkt, &qp, &guess, 1e-10, 10).unwrap();
        assert_eq!((r.iterations, &set), (1, &guess));
        let augmented = kkt.augmented_gradient(qp.grad, qp.c, qp.r_lo, qp.r_up);
        let equality = [false, true];
        let face = Face {
            qp: &qp,
            grad: &augmented,
            equality: &equality,
        };
        // From a point off the face's rows (d = 1 breaks the held row by
        // 0.5) and without multipliers, one correction is its solution.
        let mut v = vec![1.0, 1.0, 1.0, 1.0, 0.0, 0.0];
        let (mut prod, mut rhs, mut correction) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
        face.refine(
            &mut kkt,
            &set,
            1e-12,
            &mut v,
            &mut prod,
            &mut rhs,
            &mut correction,
        );
        for (d, e) in v.iter().zip([0.75, 0.75, 0.5, 0.5]) {
            assert!((d - e).abs() < 1e-12, "{v:?}");
        }
        assert!(
            face.residual(&kkt, &set, &prod, &mut rhs) <= 1e-12,
            "{rhs:?}"
        );
        assert!(
            (prod[4] - 1.5).abs() < 1e-12 && prod[5].abs() < 1e-12,
            "{prod:?}"
        );
    }

    #[test]
    fn a_bound_that_pushes_back_is_held() {
        // The gradient pulls d2 and d3 past their upper bound 1: both held there.
        let (mut kkt, _) = problem();
        let grad = [0.0, 0.0, -3.0, -3.0];
        let qp = boxed(&grad);
        let guess = ActiveSet {
            vars: vec![Side::Free; 4],
            rows: vec![Side::Free; 2],
        };
        let (r, set) = solve(&mut kkt, &qp, &guess, 1e-10, 10).unwrap();
        assert!(
            (r.d[2] - 1.0).abs() < 1e-12 && (r.d[3] - 1.0).abs() < 1e-12,
            "{:?}",
            r.d
        );
        assert!(
            set.vars[2] != Side::Free || set.vars[3] != Side::Free,
            "{set:?}"
        );
        // Stationarity: d2 − 3 + λ1 + z2 = 0 and d3 − 3 − λ1 + z3 = 0, so z2 + z3 = 4.
        assert!((r.z_up[2] + r.z_up[3] - 4.0).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn a_guess_not_settled_within_its_limit_is_given_up() {
        let (mut kkt, grad) = problem();
        let qp = boxed(&grad);
        let guess = ActiveSet {
            vars: vec![Side::Upper, Side::Free, Side::Free, Side::Free],
            rows: vec![Side::Free, Side::Free],
        };
        assert!(solve(&mut kkt, &qp, &guess, 1e-10, 1).is_err());
    }

    /// min ½(d0² + d1²) + 1e-13 d0 s.t. d0 + d1 = 0, 0 ≤ d0: the free
    /// face's solution d0 = −5e-14 ends outside the bound by less than
    /// [`VAR_SLACK`]. Returns the result and the equality row's residual.
    fn round_off_clip(row_tol: f64) -> (QpResult, f64) {
        let mut kkt = Kkt::new(
            2,
            1,
            &[(0, 0), (1, 1)],
            &[(0, 0), (0, 1)],
            vec![false; 2],
            &[true],
            Kind::Native,
        )
        .unwrap();
        kkt.set_base(&[1.0; 2], 0.0, &[1.0, 1.0], 0.0);
        let qp = QpProblem {
            grad: &[1e-13, 0.0],
            c: &[0.0],
            d_lo: &[0.0, -1.0],
            d_up: &[1.0, 1.0],
            r_lo: &[0.0],
            r_up: &[0.0],
            elastic: None,
            row_tol: Some(&[row_tol]),
        };
        let guess = ActiveSet {
            vars: vec![Side::Free; 2],
            rows: vec![Side::Free],
        };
        let (r, _) = solve(&mut kkt, &qp, &guess, 1e-10, 5).unwrap();
        let residual = r.d[0] + r.d[1];
        assert!((r.jd[0] - residual).abs() < 1e-20, "{r:?}");
        (r, residual)
    }

    #[test]
    fn a_clip_that_breaks_a_row_puts_the_variable_on_its_bound() {
        // Clipped to 0, d0 leaves the row 5e-14 off, above a tolerance of
        // 1e-15: d0 is held at its bound and the row met.
        let (r, residual) = round_off_clip(1e-15);
        assert_eq!(r.d[0], 0.0);
        assert!(residual.abs() <= 1e-15, "{r:?}");
        assert_eq!(r.iterations, 2, "{r:?}");
        // A tolerance above the clip's effect keeps the first face.
        let (r, residual) = round_off_clip(1e-10);
        assert_eq!(r.d[0], 0.0);
        assert!((residual - 5e-14).abs() < 1e-20, "{r:?}");
        assert_eq!(r.iterations, 1, "{r:?}");
    }
}
