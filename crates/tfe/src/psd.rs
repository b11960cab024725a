//! The positive semidefinite part of a small symmetric block: the block
//! with its negative eigenvalues replaced by zero.
//!
//! The Hessian of the Lagrangian is a sum of interval blocks (each
//! interval's collocation points and stations, in its `4N_d` state
//! unknowns) and the criterion's constant, positive semidefinite Hessian.
//! Replacing every interval block by its positive semidefinite part keeps
//! the sum positive semidefinite, at the cost of one small symmetric
//! eigenproblem per indefinite block (see
//! [`nlp::Nlp::convex_hessian_values`]).

/// Scratch space for [`Psd::part`] on `n × n` blocks.
pub(crate) struct Psd {
    n: usize,
    /// The rows and columns of the block that hold a non-zero.
    used: Vec<usize>,
    a: Vec<f64>,
    v: Vec<f64>,
}

/// Cyclic Jacobi sweeps at most: once small, the off-diagonal part falls
/// quadratically from sweep to sweep, so the limit only guards against a
/// block that never converges (one with non-finite entries).
const SWEEPS: usize = 30;

impl Psd {
    pub(crate) fn new(n: usize) -> Psd {
        Psd {
            n,
            used: Vec::with_capacity(n),
            a: vec![0.0; n * n],
            v: vec![0.0; n * n],
        }
    }

    /// Replaces the symmetric matrix whose lower triangle is in `block`
    /// (row-major `n × n`, entries `(r, c)` with `c <= r`; the rest is
    /// ignored) by its positive semidefinite part `V max(Λ, 0) Vᵀ`, written
    /// to the same lower triangle. A block with a Cholesky factorisation
    /// (positive definite) is left exactly as it is.
    pub(crate) fn part(&mut self, block: &mut [f64]) {
        let n = self.n;
        debug_assert_eq!(block.len(), n * n);
        self.used.clear();
        for r in 0..n {
            let row_used = (0..n).any(|c| {
                let v = if c <= r {
                    block[r * n + c]
                } else {
                    block[c * n + r]
                };
                v != 0.0
            });
            if row_used {
                self.used.push(r);
            }
        }
        let k = self.used.len();
        if k == 0 {
            return;
        }
        let (a, v) = (&mut self.a[..k * k], &mut self.v[..k * k]);
        for (i, &r) in self.used.iter().enumerate() {
            for (j, &c) in self.used.iter().enumerate() {
                a[i * k + j] = if c <= r {
                    block[r * n + c]
                } else {
                    block[c * n + r]
                };
            }
        }
        if cholesky_exists(a, k, v) {
            return;
        }
        jacobi(a, v, k);
        // block = V max(Λ, 0) Vᵀ on the used rows and columns.
        for (i, &r) in self.used.iter().enumerate() {
            for (j, &c) in self.used.iter().enumerate().take(i + 1) {
                let mut sum = 0.0;
                for e in 0..k {
                    let lambda = a[e * k + e];
                    if lambda > 0.0 {
                        sum += v[i * k + e] * lambda * v[j * k + e];
                    }
                }
                block[r * n + c] = sum;
            }
        }
    }
}

/// Whether the `k × k` symmetric `a` has a Cholesky factorisation (every
/// pivot positive); `work` (k × k) is overwritten.
fn cholesky_exists(a: &[f64], k: usize, work: &mut [f64]) -> bool {
    work.copy_from_slice(a);
    for j in 0..k {
        let mut d = work[j * k + j];
        for p in 0..j {
            d -= work[j * k + p] * work[j * k + p];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        work[j * k + j] = d;
        for i in j + 1..k {
            let mut s = work[i * k + j];
            for p in 0..j {
                s -= work[i * k + p] * work[j * k + p];
            }
            work[i * k + j] = s / d;
        }
    }
    true
}

/// Cyclic Jacobi on the symmetric `k × k` matrix `a` (full storage):
/// leaves the eigenvalues on its diagonal and the eigenvectors in the
/// columns of `v`.
fn jacobi(a: &mut [f64], v: &mut [f64], k: usize) {
    v.fill(0.0);
    for i in 0..k {
        v[i * k + i] = 1.0;
    }
    let total: f64 = a.iter().map(|x| x * x).sum();
    for _ in 0..SWEEPS {
        let mut off = 0.0;
        for p in 0..k {
            for q in p + 1..k {
                off += a[p * k + q] * a[p * k + q];
            }
        }
        if off <= 1e-32 * total {
            break;
        }
        for p in 0..k {
            for q in p + 1..k {
                let apq = a[p * k + q];
                if apq == 0.0 {
                    continue;
                }
                // The rotation that zeroes a[p][q] (Golub and Van Loan, 8.5.2).
                let theta = (a[q * k + q] - a[p * k + p]) / (2.0 * apq);
                // (`signum` of 0 is 1: a rotation by 45°.)
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for r in 0..k {
                    let (arp, arq) = (a[r * k + p], a[r * k + q]);
                    a[r * k + p] = c * arp - s * arq;
                    a[r * k + q] = s * arp + c * arq;
                }
                for r in 0..k {
                    let (apr, aqr) = (a[p * k + r], a[q * k + r]);
                    a[p * k + r] = c * apr - s * aqr;
                    a[q * k + r] = s * apr + c * aqr;
                }
                for r in 0..k {
                    let (vrp, vrq) = (v[r * k + p], v[r * k + q]);
                    v[r * k + p] = c * vrp - s * vrq;
                    v[r * k + q] = s * vrp + c * vrq;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lower triangle of `m` (row-major n × n), the upper zeroed.
    fn lower(m: &[f64], n: usize) -> Vec<f64> {
        let mut out = m.to_vec();
        for r in 0..n {
            for c in r + 1..n {
                out[r * n + c] = 0.0;
            }
        }
        out
    }

    #[test]
    fn a_positive_definite_block_is_left_as_it_is() {
        let m = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let mut b = lower(&m, 3);
        let before = b.clone();
        Psd::new(3).part(&mut b);
        assert_eq!(b, before);
    }

    #[test]
    fn negative_eigenvalues_are_replaced_by_zero() {
        // Q diag(3, −2, 1) Qᵀ with Q the rotation by 0.3 rad in the (0, 1)
        // plane and the identity on 2: the part is Q diag(3, 0, 1) Qᵀ.
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let q = [c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0];
        let form = |d: [f64; 3]| {
            let mut m = [0.0; 9];
            for r in 0..3 {
                for cc in 0..3 {
                    m[r * 3 + cc] = (0..3).map(|e| q[r * 3 + e] * d[e] * q[cc * 3 + e]).sum();
                }
            }
            m
        };
        let mut b = lower(&form([3.0, -2.0, 1.0]), 3);
        Psd::new(3).part(&mut b);
        let expected = lower(&form([3.0, 0.0, 1.0]), 3);
        for (x, e) in b.iter().zip(&expected) {
            assert!((x - e).abs() < 1e-14, "{b:?} against {expected:?}");
        }
    }

    #[test]
    fn unused_rows_stay_zero_and_a_singular_block_keeps_its_null_space() {
        // Rows 1 and 3 are zero; rows 0 and 2 hold [[1, 2], [2, 1]]
        // (eigenvalues 3 and −1): the part is 1.5 [[1, 1], [1, 1]].
        let n = 4;
        let mut b = vec![0.0; n * n];
        b[0] = 1.0;
        b[2 * n] = 2.0;
        b[2 * n + 2] = 1.0;
        Psd::new(n).part(&mut b);
        for (r, c, e) in [
            (0, 0, 1.5),
            (2, 0, 1.5),
            (2, 2, 1.5),
            (1, 1, 0.0),
            (3, 3, 0.0),
        ] {
            assert!((b[r * n + c] - e).abs() < 1e-14, "({r}, {c}): {b:?}");
        }
    }

    #[test]
    fn the_part_of_a_random_block_is_positive_semidefinite_and_nearest() {
        // The positive semidefinite part is the nearest such matrix in the
        // Frobenius norm: the distance is the norm of the negative eigenvalues.
        let n = 12;
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut full = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..=r {
                let x = next();
                full[r * n + c] = x;
                full[c * n + r] = x;
            }
        }
        let mut b = lower(&full, n);
        Psd::new(n).part(&mut b);
        let sym = |m: &[f64], r: usize, c: usize| if c <= r { m[r * n + c] } else { m[c * n + r] };
        // Positive semidefinite: no Cholesky factorisation fails after a
        // shift of 1e-12, and the part is not the block itself.
        let mut shifted: Vec<f64> = (0..n * n).map(|i| sym(&b, i / n, i % n)).collect();
        for i in 0..n {
            shifted[i * n + i] += 1e-12;
        }
        let mut work = vec![0.0; n * n];
        assert!(cholesky_exists(&shifted, n, &mut work));
        assert!(!cholesky_exists(&full, n, &mut work));
        // The eigenvalues of the block, and the distance to its part.
        let (mut a, mut v) = (full.clone(), vec![0.0; n * n]);
        jacobi(&mut a, &mut v, n);
        let negative: f64 = (0..n).map(|i| a[i * n + i].min(0.0).powi(2)).sum();
        let distance: f64 = (0..n * n)
            .map(|i| (sym(&b, i / n, i % n) - full[i]).powi(2))
            .sum();
        assert!(
            (distance - negative).abs() < 1e-12 * negative.max(1.0),
            "{distance} against {negative}"
        );
    }
}
