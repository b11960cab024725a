//! Solving `K x = b` to a backward error the factorisation alone does not
//! reach: the factorisation is of a regularised matrix (or lost accuracy
//! without pivoting), and the solution is corrected against the exact `K`.
//!
//! The correction is right-preconditioned GMRES (GMRES-based iterative
//! refinement, in the sense of Carson and Higham), not stationary
//! refinement. Where `K` is nearly singular, as an interior-point KKT
//! matrix is on a degenerate face, the preconditioned operator
//! `K (K + E)⁻¹` has eigenvalue `s / (s + δ)` along a near-null direction
//! of `K` with singular value `s` under a regularisation `δ`: stationary
//! refinement removes that direction's residual at the rate `δ / (s + δ)`
//! per step, which is no progress when `s ≤ δ`, while each GMRES step
//! removes one such eigenvalue from the residual polynomial. In the
//! consistent gait's step QPs at N_t = 128 (its first eight SQP
//! iterations), stationary refinement ended 557 of 635 solves above a
//! backward error of 1e-6, and the QPs took 60–77
//! interior-point iterations, the last 33–42 removing 17 % of the primal
//! residual each; see vendor-notes.md for the measurements.

use crate::{Factor, Pattern};

/// The refinement's target and its scratch vectors, kept between solves so
/// that once they have grown to the system's size a solve allocates only
/// GMRES's small Hessenberg matrix (`steps²`).
#[derive(Debug, Clone)]
pub struct Refinement {
    target: f64,
    r: Vec<f64>,
    trial: Vec<f64>,
    scale: Vec<f64>,
    weight: Vec<f64>,
    t: Vec<f64>,
    /// The Arnoldi basis, grown to the most steps asked for.
    basis: Vec<Vec<f64>>,
    error: f64,
}

impl Default for Refinement {
    /// A backward error of 4ε: as accurate as the arithmetic allows.
    fn default() -> Refinement {
        Refinement::new(4.0 * f64::EPSILON)
    }
}

impl Refinement {
    /// Refinement that stops once the componentwise backward error is at
    /// most `target`.
    pub fn new(target: f64) -> Refinement {
        Refinement {
            target,
            r: Vec::new(),
            trial: Vec::new(),
            scale: Vec::new(),
            weight: Vec::new(),
            t: Vec::new(),
            basis: Vec::new(),
            error: f64::NAN,
        }
    }

    /// Sets the backward error the next solves stop at.
    pub fn set_target(&mut self, target: f64) {
        self.target = target;
    }

    /// Solves `K x = b` by the factorisation plus at most `max_steps` GMRES
    /// steps against the exact matrix `K` (values in pattern order,
    /// `exact`), with these scratch vectors and this target; `x` receives
    /// the solution, and the final residual's max norm is returned. The residual
    /// is judged by the componentwise backward error
    /// `max_i |r_i| / (|K| |x| + |b|)_i` (Arioli, Demmel and Duff's
    /// measure), not its max norm: in an interior-point KKT system the rows
    /// of variables pinned to their bounds carry terms of 1e12 whose
    /// round-off dominates the max norm, and refinement judged by it left
    /// the constraint rows' residuals in every step. GMRES minimises the
    /// residual weighted by those scales, whose 2-norm bounds that error.
    pub fn refine(
        &mut self,
        pattern: &Pattern,
        exact: &[f64],
        factor: &dyn Factor,
        b: &[f64],
        x: &mut [f64],
        max_steps: usize,
    ) -> f64 {
        let n = b.len();
        for v in [
            &mut self.r,
            &mut self.trial,
            &mut self.scale,
            &mut self.weight,
            &mut self.t,
        ] {
            v.resize(n, 0.0);
        }
        x.copy_from_slice(b);
        factor.solve(x);
        let (mut norm, mut error) = residual(pattern, exact, x, b, &mut self.r, &mut self.scale);
        if error > self.target && max_steps > 0 && error.is_finite() {
            if let Some((norm2, error2)) = self.gmres(pattern, exact, factor, b, x, max_steps) {
                if error2 < error {
                    x.copy_from_slice(&self.trial);
                    norm = norm2;
                    error = error2;
                }
            }
        }
        self.error = error;
        norm
    }

    /// The componentwise backward error of the last refined solution.
    pub fn backward_error(&self) -> f64 {
        self.error
    }

    /// One cycle of right-preconditioned GMRES on `W K M⁻¹ W⁻¹` from the
    /// weighted residual `W r` of `x` (`W` the inverse scales of the
    /// residual in `self.r`, `M` the factorisation), at most `steps` steps
    /// or until the weighted residual's 2-norm is at most the target.
    /// Leaves `x + M⁻¹ W⁻¹ V y` in `self.trial` and returns its residual's
    /// max norm and backward error; `None` where no step could be taken.
    fn gmres(
        &mut self,
        pattern: &Pattern,
        exact: &[f64],
        factor: &dyn Factor,
        b: &[f64],
        x: &[f64],
        steps: usize,
    ) -> Option<(f64, f64)> {
        let n = b.len();
        // A row whose scale is zero has a zero residual; any finite weight
        // keeps it out of the way.
        let largest = self.scale.iter().fold(0.0f64, |a, s| a.max(*s));
        for (w, &s) in self.weight.iter_mut().zip(&self.scale) {
            *w = if s > 0.0 { 1.0 / s } else { 1.0 / largest };
        }
        if self.basis.len() < steps + 1 {
            self.basis.resize_with(steps + 1, Vec::new);
        }
        for q in &mut self.basis[..=steps] {
            q.resize(n, 0.0);
        }
        let first = &mut self.basis[0];
        for ((q, r), w) in first.iter_mut().zip(&self.r).zip(&self.weight) {
            *q = r * w;
        }
        let beta = norm2(first);
        if beta == 0.0 || !beta.is_finite() {
            return None;
        }
        first.iter_mut().for_each(|q| *q /= beta);
        // The Hessenberg matrix, column by column, reduced by Givens
        // rotations as it grows; g the rotated right-hand side β e₁.
        let mut h = vec![vec![0.0; steps + 1]; steps];
        let (mut cos, mut sin) = (vec![0.0; steps], vec![0.0; steps]);
        let mut g = vec![0.0; steps + 1];
        g[0] = beta;
        let mut k = 0;
        while k < steps {
            // t = M⁻¹ W⁻¹ q_k, then q_{k+1} = W K t.
            for ((t, q), w) in self.t.iter_mut().zip(&self.basis[k]).zip(&self.weight) {
                *t = q / w;
            }
            factor.solve(&mut self.t);
            let (done, next) = self.basis.split_at_mut(k + 1);
            let next = &mut next[0];
            next.fill(0.0);
            pattern.mul_sub(exact, &self.t, next);
            for (v, w) in next.iter_mut().zip(&self.weight) {
                *v *= -w;
            }
            // Modified Gram–Schmidt.
            let column = &mut h[k];
            for (i, q) in done.iter().enumerate() {
                let d = dot(q, next);
                column[i] = d;
                next.iter_mut().zip(q).for_each(|(v, q)| *v -= d * q);
            }
            let length = norm2(next);
            column[k + 1] = length;
            for i in 0..k {
                let (a, c) = (column[i], column[i + 1]);
                column[i] = cos[i] * a + sin[i] * c;
                column[i + 1] = -sin[i] * a + cos[i] * c;
            }
            let (a, c) = (column[k], column[k + 1]);
            let radius = a.hypot(c);
            if radius == 0.0 || !radius.is_finite() {
                break;
            }
            cos[k] = a / radius;
            sin[k] = c / radius;
            column[k] = radius;
            column[k + 1] = 0.0;
            g[k + 1] = -sin[k] * g[k];
            g[k] *= cos[k];
            k += 1;
            // |g_k| is the weighted residual's 2-norm after k steps.
            if g[k].abs() <= self.target || length == 0.0 {
                break;
            }
            next.iter_mut().for_each(|v| *v /= length);
        }
        if k == 0 {
            return None;
        }
        // y from the triangle R y = g, then the correction M⁻¹ W⁻¹ V y.
        let mut y = vec![0.0; k];
        for i in (0..k).rev() {
            let mut acc = g[i];
            for j in i + 1..k {
                acc -= h[j][i] * y[j];
            }
            y[i] = acc / h[i][i];
        }
        self.t.fill(0.0);
        for (q, yi) in self.basis.iter().zip(&y) {
            self.t.iter_mut().zip(q).for_each(|(t, q)| *t += yi * q);
        }
        for (t, w) in self.t.iter_mut().zip(&self.weight) {
            *t /= w;
        }
        factor.solve(&mut self.t);
        for ((trial, a), d) in self.trial.iter_mut().zip(x).zip(&self.t) {
            *trial = a + d;
        }
        let result = residual(pattern, exact, &self.trial, b, &mut self.r, &mut self.scale);
        result.1.is_finite().then_some(result)
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

fn norm2(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `r = b − K x` in one pass over the matrix with the row scales
/// `|K| |x| + |b|`; returns `‖r‖∞` and the componentwise backward error
/// `max_i |r_i| / (|K| |x| + |b|)_i` over the rows with a nonzero scale (a
/// row whose scale is zero has `b_i = 0` and only zero terms, so its
/// residual is zero too).
fn residual(
    pattern: &Pattern,
    values: &[f64],
    x: &[f64],
    b: &[f64],
    r: &mut [f64],
    scale: &mut [f64],
) -> (f64, f64) {
    pattern.residual_and_scale(values, x, b, r, scale);
    r.iter()
        .zip(scale.iter())
        .fold((0.0f64, 0.0f64), |(norm, error), (r, s)| {
            let e = if *s > 0.0 { r.abs() / s } else { 0.0 };
            (norm.max(r.abs()), error.max(e))
        })
}
