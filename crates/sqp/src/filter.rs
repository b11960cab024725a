//! The filter of the line search (Fletcher and Leyffer; the variant of
//! Wächter and Biegler that Ipopt uses): a trial point is acceptable when no
//! earlier pair of constraint violation `θ` and objective `φ` dominates it,
//! and it reduces `θ` or `φ` sufficiently against the current point, or —
//! when the step is an "f-type" step on a nearly feasible point — satisfies
//! the Armijo condition on `φ` alone.

/// Margins of sufficient decrease (Ipopt's `gamma_theta`, `gamma_phi`).
const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-8;
/// Switching-condition exponents and factor (Ipopt's `s_phi`, `s_theta`, `delta`).
const S_PHI: f64 = 2.3;
const S_THETA: f64 = 1.1;
const DELTA: f64 = 1.0;
/// The largest violation a trial point may have, relative to the
/// starting point's (at least 1): Ipopt's `theta_max` has 1e4. With 1e4,
/// weightlifting α_cc on the SuiteSparse factorisation accepted steps that
/// raised the violation from 1.7 to 505 over five iterations and ran to
/// the 3 000-iteration limit (51 s); with 1e3 it is solved in 242
/// iterations (to 2.412). The other 21 thesis cases on both
/// factorisations, and the consistent gait at N_t = 32 … 512 and the
/// sagittal arm's α_cc at 32 … 2048 on the default one, take the same
/// iterations and factorisations to the same objectives
/// (`bench --backend sqp`, with `--grid`). 1e2 and 30 solved that case too
/// but changed it on the default factorisation (204 and 118 iterations, to
/// 4.311 and 4.530 instead of 157 to 2.164).
const THETA_MAX: f64 = 1e3;
/// Armijo factor (Ipopt's `eta_phi`).
pub(crate) const ETA: f64 = 1e-8;

pub(crate) struct Filter {
    entries: Vec<(f64, f64)>,
    /// Below this violation, f-type steps are allowed.
    pub theta_min: f64,
    /// Violations at or below this are feasible to the tolerance: between
    /// two such points the objective decides (their θ is rounding), or the
    /// ℓ1 merit `φ + ν θ` where the multipliers make θ worth more.
    pub theta_floor: f64,
    /// The ℓ1 weight of the violation below the floor: the largest
    /// multiplier of the step (0: φ alone).
    pub nu: f64,
}

/// How a trial point compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// Accepted by the Armijo condition of an f-type step: the filter is unchanged.
    Armijo,
    /// Accepted by sufficient decrease of θ or φ: the current point joins the filter.
    Decrease,
    Rejected,
}

impl Filter {
    pub fn new(theta0: f64, theta_floor: f64) -> Filter {
        let scale = theta0.max(1.0);
        Filter {
            entries: vec![(THETA_MAX * scale, f64::NEG_INFINITY)],
            theta_min: 1e-4 * scale,
            theta_floor,
            nu: 0.0,
        }
    }

    fn dominated(&self, theta: f64, phi: f64) -> bool {
        self.entries.iter().any(|&(t, p)| theta >= t && phi >= p)
    }

    /// Adds the point (with its margins) that a `Decrease` step leaves.
    pub fn add(&mut self, theta: f64, phi: f64) {
        let (t, p) = ((1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta);
        self.entries.retain(|&(et, ep)| !(et >= t && ep >= p));
        self.entries.push((t, p));
    }

    /// Judges the trial `(theta_t, phi_t)` reached by step length `alpha`
    /// from `(theta, phi)` along a direction of slope `slope = ∇φᵀd`.
    /// `rounding` absorbs the noise of evaluating `φ`.
    // The two points and the step between them: grouping them would only rename them.
    #[allow(clippy::too_many_arguments)]
    pub fn judge(
        &self,
        theta: f64,
        phi: f64,
        slope: f64,
        alpha: f64,
        theta_t: f64,
        phi_t: f64,
        rounding: f64,
    ) -> Verdict {
        if theta <= self.theta_floor && theta_t <= self.theta_floor {
            let armijo = phi_t <= phi + ETA * alpha * slope.min(0.0) + rounding;
            // A violation of 3e-9 in a row whose multiplier is 4e4 is worth
            // 1e-4 of φ: the step that removes it (the consistent gait at
            // its optimum) raises φ by less and is taken.
            let merit = self.nu > 0.0
                && theta_t < theta
                && phi_t + self.nu * theta_t
                    <= phi + self.nu * theta - ETA * alpha * self.nu * (theta - theta_t) + rounding;
            return if armijo || merit {
                Verdict::Armijo
            } else {
                Verdict::Rejected
            };
        }
        if self.dominated(theta_t, phi_t) {
            return Verdict::Rejected;
        }
        let f_type = slope < 0.0
            && theta <= self.theta_min
            && alpha * (-slope).powf(S_PHI) > DELTA * theta.powf(S_THETA);
        if f_type {
            return if phi_t <= phi + ETA * alpha * slope + rounding {
                Verdict::Armijo
            } else {
                Verdict::Rejected
            };
        }
        if theta_t <= (1.0 - GAMMA_THETA) * theta || phi_t <= phi - GAMMA_PHI * theta + rounding {
            Verdict::Decrease
        } else {
            Verdict::Rejected
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominated_points_are_rejected_and_decrease_is_asked() {
        let mut f = Filter::new(1.0, 0.0);
        f.add(0.5, 10.0);
        // Worse in both than a filter entry.
        assert_eq!(
            f.judge(1.0, 20.0, -1.0, 1.0, 0.6, 11.0, 0.0),
            Verdict::Rejected
        );
        // Less violation than the current point: accepted.
        assert_eq!(
            f.judge(1.0, 20.0, -1.0, 1.0, 0.4, 25.0, 0.0),
            Verdict::Decrease
        );
        // Feasible current point, descent direction: Armijo decides.
        assert_eq!(f.judge(0.0, 5.0, -1.0, 1.0, 0.0, 4.0, 0.0), Verdict::Armijo);
        assert_eq!(
            f.judge(0.0, 5.0, -1.0, 1.0, 0.0, 5.5, 0.0),
            Verdict::Rejected
        );
    }

    #[test]
    fn a_violation_far_above_the_start_is_rejected() {
        let f = Filter::new(2.0, 0.0);
        // Less than THETA_MAX times the start's violation: a decrease of φ is enough.
        assert_eq!(
            f.judge(1.0, 20.0, -1.0, 1.0, 1.9e3, 10.0, 0.0),
            Verdict::Decrease
        );
        // More: rejected, however much φ falls (Ipopt's 1e4 would take it).
        assert_eq!(
            f.judge(1.0, 20.0, -1.0, 1.0, 2.1e3, -1e9, 0.0),
            Verdict::Rejected
        );
    }

    #[test]
    fn below_the_floor_a_violation_is_worth_its_multiplier() {
        // Both points feasible to the tolerance; the step removes a
        // violation of 3e-9 and raises φ by 1.5e-7 (the consistent gait).
        let mut f = Filter::new(1.0, 1e-8);
        let step = |f: &Filter| f.judge(3.1e-9, 426.0, 1.5e-7, 1.0, 7.9e-11, 426.0 + 1.5e-7, 0.0);
        // φ alone rejects it.
        assert_eq!(step(&f), Verdict::Rejected);
        // Multipliers of 4e4 make the violation worth 1.2e-4: taken.
        f.nu = 4e4;
        assert_eq!(step(&f), Verdict::Armijo);
        // Multipliers of 10 do not.
        f.nu = 10.0;
        assert_eq!(step(&f), Verdict::Rejected);
        // A step that adds violation is never taken for the merit's sake.
        f.nu = 4e4;
        assert_eq!(
            f.judge(3.1e-9, 426.0, 1.5e-7, 1.0, 5e-9, 426.0 + 1e-12, 0.0),
            Verdict::Rejected
        );
    }
}
