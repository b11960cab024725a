//! The KKT matrix of the QP subproblems,
//!
//! ```text
//! K = [ B + Σ + δ_p I     Jᵀ ]
//!     [ J               −D  ]      (n + m) × (n + m),
//! ```
//!
//! its pattern fixed once per problem (Hessian and Jacobian structures plus
//! both diagonals), its values rebuilt from the base `[B  Jᵀ; J  0]` for
//! every diagonal the interior-point QP asks for. Fixed variables (`x_L =
//! x_U`) are decoupled: their rows and columns are zero but for a unit
//! diagonal, so their step is exactly zero. The static regularisation
//! (`δ_p`, and `δ_d` added to `D`) is for the unpivoted factorisations; a
//! pivoting one goes without, unless a matrix is singular.

use std::time::{Duration, Instant};

use sparse::{Factor, FactorError, Inertia, Kind, Pattern};

/// Static regularisation of the primal diagonal (scaled units).
pub(crate) const DELTA_PRIMAL: f64 = 1e-10;
/// Static regularisation of the dual diagonal, at the start of every solve.
pub(crate) const DELTA_DUAL: f64 = 1e-10;
/// The largest it is raised to (see [`Kkt::dual_reg`]).
pub(crate) const DELTA_DUAL_MAX: f64 = 1e-6;

/// The backward error the interior-point QP's directions are refined to
/// ([`Kkt::solve_direction`]; at most [`REFINEMENT_STEPS`] GMRES steps, see
/// [`sparse::Refinement`]). Measured on the 22 thesis cases and the
/// consistent gait at N_t = 64 and 256 (`bench --backend sqp`, `--grid
/// 64,256`) against 1e-12 and 1e-9 and against stationary refinement
/// first; see vendor-notes.md.
pub(crate) const DIRECTION_REFINED_TO: f64 = 1e-10;
/// The most refinement steps of one KKT solve.
pub(crate) const REFINEMENT_STEPS: usize = 10;

/// An upper triangle in compressed columns: column starts, rows, values.
pub(crate) type UpperCsc = (Vec<usize>, Vec<usize>, Vec<f64>);

pub(crate) struct Kkt {
    /// The most threads of the factorisation ([`Kkt::set_threads`]).
    threads: usize,
    pub n: usize,
    pub m: usize,
    /// The augmentation `ρ` of `B + ρ J_Eᵀ J_E` in the base.
    pub rho: f64,
    /// The equality rows' Jacobian triplets on free columns, row after row
    /// (`pair_rows[r]..pair_rows[r + 1]`), as `(triplet, column)`.
    pair_entries: Vec<(u32, u32)>,
    pair_rows: Vec<usize>,
    /// Where each pair `(a, b ≤ a)` of one row's entries adds `ρ J[a] J[b]`
    /// in the base (twice that for two triplets in one column), pairs in
    /// the order the rows and their entries list them. Only these
    /// positions are kept: on the consistent gait at N_t = 1024 there are
    /// 1 638 400 pairs for 393 425 entries of the KKT matrix, which as
    /// `(position, triplet, triplet, weight)` took 50 MiB (32 bytes each),
    /// and with one pattern triplet each `Kkt::new` added 101 MiB to the
    /// resident size and peaked 155 MiB above the solve's start, the peak
    /// of the whole solve (a temporary print of the resident size and the
    /// counts).
    pair_at: Vec<u32>,
    pattern: Pattern,
    /// Pattern positions of the Hessian triplets (usize::MAX: dropped, a fixed variable).
    hess_at: Vec<usize>,
    /// Pattern positions of the Jacobian triplets.
    jac_at: Vec<usize>,
    fixed: Vec<bool>,
    /// `[B̃ Jᵀ; J 0]` with B̃ the modified Hessian (fixed variables: unit diagonal).
    pub base: Vec<f64>,
    /// The matrix last factorised, without static regularisation (for refinement).
    exact: Vec<f64>,
    work: Vec<f64>,
    factor: Box<dyn Factor>,
    /// Time spent in numeric factorisations and solves.
    pub time: Duration,
    /// The part of `time` in numeric factorisations.
    pub factor_time: Duration,
    /// Scratch vectors of the refinement, kept between solves.
    refinement: sparse::Refinement,
    pub factorizations: usize,
    /// The static regularisation of the dual diagonal: [`DELTA_DUAL`] (0
    /// for a pivoting factorisation) until the SQP raises it (a step QP
    /// that fails numerically). Unpivoted, a dual pivot of 1e-10 under rows of
    /// scaled norm up to 100 can grow its entries beyond what refinement
    /// recovers; a larger one keeps it stable but leaves δ·λ in the rows
    /// that refinement must remove, slowly where the rows are nearly
    /// dependent (so it is not the default: with 1e-8 from the start the
    /// gait failed and 20 of the 22 thesis cases converged).
    pub dual_reg: f64,
    /// The factorisation in use; a pivoting one goes without the static
    /// regularisation [`DELTA_PRIMAL`].
    kind: Kind,
}

impl Kkt {
    pub fn new(
        n: usize,
        m: usize,
        hessian: &[(usize, usize)],
        jacobian: &[(usize, usize)],
        fixed: Vec<bool>,
        equality: &[bool],
        kind: Kind,
    ) -> Result<Kkt, FactorError> {
        let too_large = |what: &str| FactorError::TooLarge("KKT pattern", what.into());
        let narrow = |v: usize| u32::try_from(v).map_err(|_| too_large("more than 2^32 entries"));
        let mut triplets: Vec<(usize, usize)> = Vec::with_capacity(hessian.len() + jacobian.len());
        triplets.extend_from_slice(hessian);
        triplets.extend(jacobian.iter().map(|&(r, c)| (n + r, c)));
        // The pattern of J_Eᵀ J_E: every pair of free columns of one equality row.
        let mut count = vec![0usize; m];
        for &(r, c) in jacobian {
            if equality[r] && !fixed[c] {
                count[r] += 1;
            }
        }
        let mut pair_rows = vec![0usize; m + 1];
        for r in 0..m {
            pair_rows[r + 1] = pair_rows[r] + count[r];
        }
        let mut pair_entries = vec![(0u32, 0u32); pair_rows[m]];
        let mut fill = pair_rows[..m].to_vec();
        for (k, &(r, c)) in jacobian.iter().enumerate() {
            if equality[r] && !fixed[c] {
                pair_entries[fill[r]] = (narrow(k)?, narrow(c)?);
                fill[r] += 1;
            }
        }
        let all_pairs =
            || (0..m).flat_map(|r| row_pairs(&pair_entries[pair_rows[r]..pair_rows[r + 1]]));
        // Each distinct pair of columns once in the pattern's triplets.
        let mut columns: Vec<(usize, usize)> = all_pairs()
            .map(|((_, ca), (_, cb))| (ca.max(cb) as usize, ca.min(cb) as usize))
            .collect();
        columns.sort_unstable();
        columns.dedup();
        triplets.extend_from_slice(&columns);
        drop(columns);
        let pattern = Pattern::new(n + m, &triplets)?;
        drop(triplets);
        let pair_at = all_pairs()
            .map(|((_, ca), (_, cb))| {
                let at = pattern
                    .find(ca as usize, cb as usize)
                    .expect("a pair's entry is in the pattern");
                narrow(at)
            })
            .collect::<Result<Vec<u32>, FactorError>>()?;
        let keep = |k: usize, (r, c): (usize, usize), pattern: &Pattern| {
            if fixed[r] || fixed[c] {
                usize::MAX
            } else {
                pattern.position(k)
            }
        };
        let hess_at = hessian
            .iter()
            .enumerate()
            .map(|(k, &rc)| keep(k, rc, &pattern))
            .collect();
        let jac_at = jacobian
            .iter()
            .enumerate()
            .map(|(k, &(_, c))| {
                if fixed[c] {
                    usize::MAX
                } else {
                    pattern.position(hessian.len() + k)
                }
            })
            .collect();
        // The pure-Rust LDLᵀ factorises exactly as SuiteSparse's LDL does
        // (same AMD order, same pivots, the inertia counted from them). It
        // once had a dynamic regularisation of pivots of an unexpected sign;
        // that replaced the pivots of matrices that are not quasi-definite
        // (the null-space test's, the QPs' after it) and hid their inertia:
        // 15 of the 22 thesis cases converged (the gait and the high jump did
        // not), against 21 of 22 without, iterate for iterate the SuiteSparse
        // build's (`bench --backend sqp --option sqp:linear_solver=native`).
        let factor = kind.factor(&pattern)?;
        let nnz = pattern.nonzeros();
        Ok(Kkt {
            n,
            m,
            rho: 0.0,
            pair_entries,
            pair_rows,
            pair_at,
            hess_at,
            jac_at,
            fixed,
            base: vec![0.0; nnz],
            exact: vec![0.0; nnz],
            work: vec![0.0; nnz],
            pattern,
            factor,
            time: Duration::ZERO,
            factor_time: Duration::ZERO,
            refinement: sparse::Refinement::default(),
            // A pivoting factorisation needs no regularisation, and its
            // solves are then far more accurate against the unregularised
            // matrix: on the sagittal arm's α_cc (N_t = 32), componentwise
            // backward errors before refinement above 1e-2 in 68 of 227
            // solves with it, 16 of 258 without; on the consistent gait at
            // N_t = 256, in none of 644 (the unpivoted LDLᵀ, regularised:
            // 459 of 595).
            dual_reg: if kind.pivots() { 0.0 } else { DELTA_DUAL },
            kind,
            factorizations: 0,
            threads: sparse::default_threads(),
        })
    }

    /// The most threads the factorisation may use (see
    /// [`sparse::Factor::set_threads`]).
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads;
        self.factor.set_threads(threads);
    }

    pub fn is_fixed(&self, j: usize) -> bool {
        self.fixed[j]
    }

    /// Rebuilds the base from Hessian values (triplet order), a shift `δ`
    /// of the Hessian's diagonal and Jacobian values (triplet order).
    pub fn set_base(&mut self, hessian: &[f64], shift: f64, jacobian: &[f64], rho: f64) {
        self.base.fill(0.0);
        self.rho = rho;
        let (entries, rows) = (&self.pair_entries, &self.pair_rows);
        let pairs = (0..self.m).flat_map(|r| row_pairs(&entries[rows[r]..rows[r + 1]]));
        for (((ka, ca), (kb, cb)), &p) in pairs.zip(&self.pair_at) {
            // Two triplets of one row in one column: their cross term counts twice.
            let weight = if ka != kb && ca == cb { 2.0 } else { 1.0 };
            self.base[p as usize] += weight * rho * jacobian[ka as usize] * jacobian[kb as usize];
        }
        for (&at, &v) in self.hess_at.iter().zip(hessian) {
            if at != usize::MAX {
                self.base[at] += v;
            }
        }
        for (&at, &v) in self.jac_at.iter().zip(jacobian) {
            if at != usize::MAX {
                self.base[at] += v;
            }
        }
        for j in 0..self.n {
            let at = self.pattern.diagonal(j);
            if self.fixed[j] {
                self.base[at] = 1.0;
            } else {
                self.base[at] += shift;
            }
        }
    }

    /// The base's primal block `B̃` (upper triangle, compressed columns)
    /// and `J` as `(row, column, value)` triplets.
    pub fn split_base(&self) -> (UpperCsc, Vec<(usize, usize, f64)>) {
        let (start, rows) = (self.pattern.col_start(), self.pattern.rows());
        let mut colptr = vec![0usize];
        let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
        for j in 0..self.n {
            for p in start[j]..start[j + 1] {
                rowval.push(rows[p]);
                nzval.push(self.base[p]);
            }
            colptr.push(rowval.len());
        }
        let mut jac = Vec::new();
        for i in 0..self.m {
            for p in start[self.n + i]..start[self.n + i + 1] {
                if rows[p] < self.n && self.base[p] != 0.0 {
                    jac.push((i, rows[p], self.base[p]));
                }
            }
        }
        ((colptr, rowval, nzval), jac)
    }

    /// `(B̃ d + Jᵀ λ, J d)` into `out` (length n + m) for `v = (d, λ)`.
    pub fn base_product(&self, v: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        self.pattern.mul_sub(&self.base, v, out);
        for o in out.iter_mut() {
            *o = -*o;
        }
    }

    /// Factorises the base plus `diag(σ) ⊕ −diag(dual)` (σ on free primal
    /// variables only), with the static regularisation added.
    pub fn factor(&mut self, sigma: &[f64], dual: &[f64]) -> Result<Inertia, FactorError> {
        self.factor_with(sigma, dual, false, None)
    }

    /// As [`Kkt::factor`], for a test of the inertia: a pivoting
    /// factorisation is given the unpivoted ones' static regularisation
    /// too, so that both answer one question, on the rows marked in
    /// `static_rows` (all where `None`). (Unregularised, an eigenvalue at
    /// zero has the sign of its round-off: the muscle arm failed the
    /// convexity test at ρ = 1 on the pivoting factorisation, was shifted
    /// by 1e-4 from the first iteration and its α_ct ended infeasible. On
    /// equality rows the regularisation made the consistent gait at
    /// N_t = 2048 fail the null-space test: see `convexify`.)
    pub fn factor_for_inertia(
        &mut self,
        sigma: &[f64],
        dual: &[f64],
        static_rows: Option<&[bool]>,
    ) -> Result<Inertia, FactorError> {
        self.factor_with(sigma, dual, true, static_rows)
    }

    fn factor_with(
        &mut self,
        sigma: &[f64],
        dual: &[f64],
        for_inertia: bool,
        static_rows: Option<&[bool]>,
    ) -> Result<Inertia, FactorError> {
        self.exact.copy_from_slice(&self.base);
        for j in 0..self.n {
            if !self.fixed[j] {
                self.exact[self.pattern.diagonal(j)] += sigma[j];
            }
        }
        for i in 0..self.m {
            self.exact[self.pattern.diagonal(self.n + i)] = -dual[i];
        }
        self.work.copy_from_slice(&self.exact);
        let pivots = self.kind.pivots();
        let delta_primal = if pivots && !for_inertia {
            0.0
        } else {
            DELTA_PRIMAL
        };
        let reg = self.dual_reg;
        let static_dual = |i: usize| pivots && for_inertia && static_rows.is_none_or(|r| r[i]);
        self.regularise(delta_primal, |i| {
            if static_dual(i) {
                reg + DELTA_DUAL
            } else {
                reg
            }
        });
        let start = Instant::now();
        let mut result = self.factor.factor(&self.work);
        self.factorizations += 1;
        // Without regularisation a pivoting factorisation stops at a
        // singular matrix (dependent rows on a face, say); such a matrix is
        // factorised again with the unpivoted one's static regularisation.
        if result.is_err() && self.kind.pivots() && self.dual_reg == 0.0 {
            self.regularise(DELTA_PRIMAL, |_| DELTA_DUAL);
            result = self.factor.factor(&self.work);
            self.factorizations += 1;
        }
        let spent = start.elapsed();
        self.time += spent;
        self.factor_time += spent;
        result
    }

    /// Adds `delta_primal` to the free variables' diagonal of the matrix to
    /// factorise and `−delta_dual(i)` to row `i`'s dual diagonal.
    fn regularise(&mut self, delta_primal: f64, delta_dual: impl Fn(usize) -> f64) {
        for j in (0..self.n).filter(|&j| !self.fixed[j]) {
            self.work[self.pattern.diagonal(j)] += delta_primal;
        }
        for i in 0..self.m {
            self.work[self.pattern.diagonal(self.n + i)] -= delta_dual(i);
        }
    }

    /// Replaces an unpivoted factorisation by the pivoting one
    /// ([`Kind::Multifrontal`]) without static regularisation, for the rest
    /// of the solve; false where it pivots already. The next
    /// [`Kkt::factor`] factorises anew.
    pub fn use_pivoting(&mut self) -> Result<bool, FactorError> {
        if self.kind.pivots() {
            return Ok(false);
        }
        self.factor = Kind::Multifrontal.factor(&self.pattern)?;
        self.factor.set_threads(self.threads);
        self.kind = Kind::Multifrontal;
        self.dual_reg = 0.0;
        Ok(true)
    }

    /// Raises [`Kkt::dual_reg`] 100-fold (from zero, to [`DELTA_DUAL`]), up
    /// to [`DELTA_DUAL_MAX`]; false where it is there already.
    pub fn raise_dual_reg(&mut self) -> bool {
        if self.dual_reg >= DELTA_DUAL_MAX {
            return false;
        }
        self.dual_reg = if self.dual_reg == 0.0 {
            DELTA_DUAL
        } else {
            (100.0 * self.dual_reg).min(DELTA_DUAL_MAX)
        };
        true
    }

    /// The gradient of the augmented QP. The base holds `B + ρ J_Eᵀ J_E`, so
    /// the gradient gains `ρ J_Eᵀ (c_E − b_E)`: the objective then differs
    /// from the plain QP's by `½ρ‖J_E d + c_E − b_E‖²`, which vanishes with
    /// its gradient on the linearised equalities, and the solution is the
    /// plain QP's. Equality rows are those with `r_lo = r_up`.
    pub fn augmented_gradient(
        &self,
        grad: &[f64],
        c: &[f64],
        r_lo: &[f64],
        r_up: &[f64],
    ) -> Vec<f64> {
        let (n, m) = (self.n, self.m);
        let mut out = grad.to_vec();
        if self.rho > 0.0 {
            let mut v = vec![0.0; n + m];
            for i in (0..m).filter(|&i| r_lo[i] == r_up[i]) {
                v[n + i] = self.rho * (c[i] - r_lo[i]);
            }
            let mut prod = vec![0.0; n + m];
            self.base_product(&v, &mut prod);
            for (o, p) in out.iter_mut().zip(&prod[..n]) {
                *o += p;
            }
        }
        out
    }

    /// The plain QP's multipliers from the augmented one's: its stationarity
    /// has `B d + g`, the augmented one `B d + g + ρ J_Eᵀ(J_E d + c_E − b_E)`,
    /// so `λ_E` gains `ρ` times the equality rows' residual (which the QP
    /// leaves at its tolerance and ρ would otherwise magnify into the NLP's
    /// dual infeasibility). `jd` is `J d`.
    pub fn plain_multipliers(
        &self,
        jd: &[f64],
        c: &[f64],
        r_lo: &[f64],
        r_up: &[f64],
        lambda: &mut [f64],
    ) {
        if self.rho > 0.0 {
            for i in (0..self.m).filter(|&i| r_lo[i] == r_up[i]) {
                lambda[i] += self.rho * (jd[i] + c[i] - r_lo[i]);
            }
        }
    }

    /// Solves with the last factorisation, refined against the matrix without
    /// static regularisation as far as the arithmetic allows. Returns the
    /// solution's componentwise backward error (see [`sparse::Refinement`]).
    pub fn solve(&mut self, rhs: &[f64], x: &mut [f64]) -> f64 {
        self.solve_to(rhs, x, 4.0 * f64::EPSILON)
    }

    /// [`Kkt::solve`] to a backward error of [`DIRECTION_REFINED_TO`]: for
    /// the interior-point QP's steps, which need no more.
    pub fn solve_direction(&mut self, rhs: &[f64], x: &mut [f64]) -> f64 {
        self.solve_to(rhs, x, DIRECTION_REFINED_TO)
    }

    fn solve_to(&mut self, rhs: &[f64], x: &mut [f64], target: f64) -> f64 {
        let start = Instant::now();
        self.refinement.set_target(target);
        self.refinement.refine(
            &self.pattern,
            &self.exact,
            self.factor.as_ref(),
            rhs,
            x,
            REFINEMENT_STEPS,
        );
        self.time += start.elapsed();
        self.refinement.backward_error()
    }

    /// Solves with the last factorisation alone, without refinement: for
    /// directions whose accuracy matters little (the interior-point QP's
    /// predictor, see [`crate::qp`]).
    pub fn solve_unrefined(&mut self, rhs: &[f64], x: &mut [f64]) {
        let start = Instant::now();
        x.copy_from_slice(rhs);
        self.factor.solve(x);
        self.time += start.elapsed();
    }
}

/// Each pair `(a, b ≤ a)` of one row's entries, in the order
/// [`Kkt::pair_at`] keeps their positions.
fn row_pairs(row: &[(u32, u32)]) -> impl Iterator<Item = ((u32, u32), (u32, u32))> + '_ {
    row.iter()
        .enumerate()
        .flat_map(move |(a, &ea)| row[..=a].iter().map(move |&eb| (ea, eb)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_augmented_base_matches_a_dense_sum_on_a_random_problem() {
        // 12 variables (two fixed), 9 rows (six equalities), rows of up to
        // five entries with a repeated column now and then: B̃ d and J d
        // against B d + ρ J_Eᵀ (J_E d) summed densely.
        let (n, m) = (12, 9);
        let mut seed = 7u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize
        };
        let mut hess: Vec<(usize, usize)> = (0..n).map(|j| (j, j)).collect();
        for _ in 0..15 {
            let (a, b) = (next() % n, next() % n);
            hess.push((a.max(b), a.min(b)));
        }
        let mut jac = Vec::new();
        for r in 0..m {
            for _ in 0..1 + next() % 5 {
                jac.push((r, next() % n));
            }
        }
        let fixed: Vec<bool> = (0..n).map(|j| j == 3 || j == 8).collect();
        let equality: Vec<bool> = (0..m).map(|r| r % 3 != 2).collect();
        let value = |k: usize| 0.25 + (k * 37 % 11) as f64 / 7.0 - 0.8;
        let h: Vec<f64> = (0..hess.len()).map(value).collect();
        let j: Vec<f64> = (0..jac.len()).map(|k| value(k + 5)).collect();
        let (shift, rho) = (0.3, 4.0);
        let mut kkt = Kkt::new(n, m, &hess, &jac, fixed.clone(), &equality, Kind::Native).unwrap();
        kkt.set_base(&h, shift, &j, rho);
        let d: Vec<f64> = (0..n)
            .map(|k| if fixed[k] { 0.0 } else { value(k + 3) })
            .collect();
        // The dense reference on the free variables.
        let mut bd = vec![0.0; n];
        for (&(a, b), &v) in hess.iter().zip(&h) {
            if fixed[a] || fixed[b] {
                continue;
            }
            bd[a] += v * d[b];
            if a != b {
                bd[b] += v * d[a];
            }
        }
        let mut jd = vec![0.0; m];
        for (&(r, c), &v) in jac.iter().zip(&j) {
            if !fixed[c] {
                jd[r] += v * d[c];
            }
        }
        for (&(r, c), &v) in jac.iter().zip(&j) {
            if equality[r] && !fixed[c] {
                bd[c] += rho * v * jd[r];
            }
        }
        let mut v = vec![0.0; n + m];
        v[..n].copy_from_slice(&d);
        let mut out = vec![0.0; n + m];
        kkt.base_product(&v, &mut out);
        for k in 0..n {
            let expected = if fixed[k] { 0.0 } else { bd[k] + shift * d[k] };
            assert!(
                (out[k] - expected).abs() < 1e-12,
                "row {k}: {} vs {expected}",
                out[k]
            );
        }
        for r in 0..m {
            assert!(
                (out[n + r] - jd[r]).abs() < 1e-12,
                "row {r}: {} vs {}",
                out[n + r],
                jd[r]
            );
        }
    }

    #[test]
    fn the_base_holds_b_plus_rho_jt_j_of_the_equality_rows() {
        // n = 3 (variable 2 fixed), m = 2 (row 0 equality, row 1 inequality).
        let hess = [(0, 0), (1, 0), (2, 2)];
        let jac = [(0, 0), (0, 1), (0, 2), (1, 1), (0, 1)];
        let mut kkt = Kkt::new(
            3,
            2,
            &hess,
            &jac,
            vec![false, false, true],
            &[true, false],
            Kind::Native,
        )
        .unwrap();
        let (h, j) = ([2.0, 0.5, 7.0], [1.0, 2.0, 3.0, 4.0, 0.5]);
        kkt.set_base(&h, 0.1, &j, 10.0);
        let d = [0.3, -0.7, 0.0];
        let mut v = vec![0.0; 5];
        v[..3].copy_from_slice(&d);
        let mut out = vec![0.0; 5];
        kkt.base_product(&v, &mut out);
        // Row 0 on the free columns: [1, 2.5].
        let jd0 = 1.0 * 0.3 + 2.5 * -0.7;
        let expected0 = 2.0 * 0.3 + 0.5 * -0.7 + 0.1 * 0.3 + 10.0 * 1.0 * jd0;
        let expected1 = 0.5 * 0.3 + 0.1 * -0.7 + 10.0 * 2.5 * jd0;
        assert!(
            (out[0] - expected0).abs() < 1e-12,
            "{} vs {expected0}",
            out[0]
        );
        assert!(
            (out[1] - expected1).abs() < 1e-12,
            "{} vs {expected1}",
            out[1]
        );
        assert_eq!(out[2], 0.0);
        assert!((out[3] - jd0).abs() < 1e-12);
        assert!((out[4] - 4.0 * -0.7).abs() < 1e-12);
    }
}
