//! The five quadratic costs as exact constant sparse matrices.
//!
//! `Π_cc = ½∫Σc²`, `Π_ct = ½∫Σċ²`, `Π_qj = ½∫Σq⃛²`, `Π_qa = ½∫Σq̈²`,
//! `Π_qv = ½∫Σq̇²` (thesis Eqs. 2.21–2.27). Each is `½ zᵀ H z` with `H`
//! assembled interval by interval from exact integrals of products of the
//! shape functions, so there is no quadrature error.

use crate::basis::{slot_scale, HERMITE};
use crate::grid::Grid;

/// The five criteria.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Criterion {
    /// Squared controls, `Π_cc`.
    Cc,
    /// Squared control rates, `Π_ct`.
    Ct,
    /// Squared jerk, `Π_qj`.
    Qj,
    /// Squared accelerations, `Π_qa`.
    Qa,
    /// Squared velocities, `Π_qv`.
    Qv,
}

impl Criterion {
    /// All five, in the thesis' order.
    pub const ALL: [Criterion; 5] = [
        Criterion::Cc,
        Criterion::Ct,
        Criterion::Qj,
        Criterion::Qa,
        Criterion::Qv,
    ];

    /// `"cc"`, `"ct"`, …
    pub fn as_str(self) -> &'static str {
        match self {
            Criterion::Cc => "cc",
            Criterion::Ct => "ct",
            Criterion::Qj => "qj",
            Criterion::Qa => "qa",
            Criterion::Qv => "qv",
        }
    }

    /// Position in [`Criterion::ALL`].
    pub fn index(self) -> usize {
        Criterion::ALL.iter().position(|c| *c == self).unwrap_or(0)
    }
}

impl std::str::FromStr for Criterion {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Criterion::ALL
            .into_iter()
            .find(|c| c.as_str() == s)
            .ok_or_else(|| format!("unknown criterion \"{s}\" (expected cc, ct, qj, qa or qv)"))
    }
}

impl std::fmt::Display for Criterion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A symmetric matrix as lower-triangle triplets `(row, col, value)`, row >= col.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SymmetricTriplets(pub Vec<(usize, usize, f64)>);

impl SymmetricTriplets {
    fn add(&mut self, r: usize, c: usize, v: f64) {
        if v != 0.0 {
            let (r, c) = if r >= c { (r, c) } else { (c, r) };
            self.0.push((r, c, v));
        }
    }
    /// `½ zᵀ H z`.
    pub fn half_quadratic(&self, z: &[f64]) -> f64 {
        let mut s = 0.0;
        for &(r, c, v) in &self.0 {
            s += if r == c {
                0.5 * v * z[r] * z[r]
            } else {
                v * z[r] * z[c]
            };
        }
        s
    }
    /// `out += k H z`.
    pub fn add_product(&self, k: f64, z: &[f64], out: &mut [f64]) {
        for &(r, c, v) in &self.0 {
            out[r] += k * v * z[c];
            if r != c {
                out[c] += k * v * z[r];
            }
        }
    }
}

/// The Hessian `H` of one criterion, `Π = ½ zᵀ H z`.
pub fn cost_matrix(grid: &Grid, criterion: Criterion) -> SymmetricTriplets {
    let mut m = SymmetricTriplets::default();
    match criterion {
        Criterion::Cc | Criterion::Ct => {
            let hc = grid.hc();
            // ½∫c² over one control interval = ½ hc (c_a²/3 + c_a c_b/3 + c_b²/3);
            // ½∫ċ² = ½ (c_b − c_a)²/hc.
            let (diag, off) = if criterion == Criterion::Cc {
                (hc / 3.0, hc / 6.0)
            } else {
                (1.0 / hc, -1.0 / hc)
            };
            for k in 0..grid.nk - 1 {
                for c in 0..grid.nc {
                    let (a, b) = (grid.c(k, c), grid.c(k + 1, c));
                    m.add(a, a, diag);
                    m.add(b, b, diag);
                    m.add(b, a, off);
                }
            }
        }
        Criterion::Qj | Criterion::Qa | Criterion::Qv => {
            let h = grid.h();
            let (order, factor) = match criterion {
                Criterion::Qv => (1, 1.0 / h),
                Criterion::Qa => (2, h.powi(-3)),
                _ => (3, h.powi(-5)),
            };
            let shapes: Vec<_> = HERMITE
                .iter()
                .map(|s| (0..order).fold(*s, |p, _| p.derivative()))
                .collect();
            let mut local = [[0.0; 4]; 4];
            for (s, row) in local.iter_mut().enumerate() {
                for (t, x) in row.iter_mut().enumerate() {
                    *x = factor
                        * slot_scale(s, h)
                        * slot_scale(t, h)
                        * shapes[s].integral_of_product(&shapes[t]);
                }
            }
            for j in 0..grid.nt {
                for i in 0..grid.nd {
                    let idx = grid.interval_vars(j, i);
                    for s in 0..4 {
                        for t in 0..=s {
                            m.add(idx[s], idx[t], local[s][t]);
                        }
                    }
                }
            }
        }
    }
    m
}

/// A cost as a sum of squares, `Π = ½ Σ_k (r_kᵀ z)²`, with `H = Σ_k r_k r_kᵀ`
/// equal to [`cost_matrix`]. Each row samples the integrand at a Gauss point
/// of an interval, scaled by the root of its weight: Gauss–Legendre with
/// enough points is exact for these polynomial integrands (1 point for jerk
/// and control rate, 2 for accelerations and controls, 3 for velocities),
/// so this is the same exact integral. Evaluated this way the value keeps
/// its precision where `½ zᵀ H z` would cancel large terms (the jerk matrix
/// has entries of order `h⁻⁵`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SquaredRows {
    /// Row start offsets into `entries` (CSR), one more than the row count.
    pub starts: Vec<usize>,
    /// `(index in z, coefficient)`.
    pub entries: Vec<(usize, f64)>,
}

impl SquaredRows {
    fn push(&mut self, row: impl IntoIterator<Item = (usize, f64)>) {
        if self.starts.is_empty() {
            self.starts.push(0);
        }
        self.entries.extend(row);
        self.starts.push(self.entries.len());
    }

    fn rows(&self) -> impl Iterator<Item = &[(usize, f64)]> {
        self.starts.windows(2).map(|w| &self.entries[w[0]..w[1]])
    }

    /// `½ Σ (r_kᵀ z)²`.
    pub fn value(&self, z: &[f64]) -> f64 {
        self.rows()
            .map(|r| r.iter().map(|&(i, w)| w * z[i]).sum::<f64>().powi(2))
            .sum::<f64>()
            * 0.5
    }

    /// `out += k Σ r_k (r_kᵀ z)`, the gradient scaled by `k`.
    pub fn add_gradient(&self, k: f64, z: &[f64], out: &mut [f64]) {
        for r in self.rows() {
            let s: f64 = r.iter().map(|&(i, w)| w * z[i]).sum();
            for &(i, w) in r {
                out[i] += k * w * s;
            }
        }
    }
}

/// Gauss–Legendre points and weights on [0, 1] with `n` = 1, 2 or 3 points.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    match n {
        1 => vec![(0.5, 1.0)],
        2 => crate::basis::gauss_points()
            .iter()
            .map(|&x| (x, 0.5))
            .collect(),
        _ => {
            let d = 0.5 * (0.6f64).sqrt();
            vec![
                (0.5 - d, 5.0 / 18.0),
                (0.5, 8.0 / 18.0),
                (0.5 + d, 5.0 / 18.0),
            ]
        }
    }
}

/// The rows of one criterion (see [`SquaredRows`]).
pub fn cost_rows(grid: &Grid, criterion: Criterion) -> SquaredRows {
    let mut rows = SquaredRows::default();
    match criterion {
        Criterion::Cc | Criterion::Ct => {
            let hc = grid.hc();
            for k in 0..grid.nk - 1 {
                for c in 0..grid.nc {
                    let (a, b) = (grid.c(k, c), grid.c(k + 1, c));
                    if criterion == Criterion::Cc {
                        // ½∫c² dt, c linear: two Gauss points.
                        for (s, w) in gauss_legendre(2) {
                            let r = (w * hc).sqrt();
                            rows.push([(a, r * (1.0 - s)), (b, r * s)]);
                        }
                    } else {
                        // ½∫ċ² dt = ½ (c_b − c_a)²/hc.
                        let r = 1.0 / hc.sqrt();
                        rows.push([(a, -r), (b, r)]);
                    }
                }
            }
        }
        Criterion::Qj | Criterion::Qa | Criterion::Qv => {
            let h = grid.h();
            let (points, order) = match criterion {
                Criterion::Qv => (3, 1),
                Criterion::Qa => (2, 2),
                _ => (1, 3),
            };
            let shapes: Vec<_> = HERMITE
                .iter()
                .map(|s| (0..order).fold(*s, |p, _| p.derivative()))
                .collect();
            // d^k q/dt^k = h^−k Σ_s N_s^(k)(ξ) scale_s u_s; ∫ dt = h ∫ dξ.
            let per_unit = h.powi(-order);
            for j in 0..grid.nt {
                for i in 0..grid.nd {
                    let idx = grid.interval_vars(j, i);
                    for (xi, w) in gauss_legendre(points) {
                        let r = (w * h).sqrt() * per_unit;
                        rows.push(
                            (0..4).map(|s| (idx[s], r * slot_scale(s, h) * shapes[s].at(xi))),
                        );
                    }
                }
            }
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn squared_rows_have_the_exact_cost_matrix_as_gram_matrix() {
        let grid = Grid {
            duration: 0.8,
            nt: 5,
            nk: 4,
            nd: 2,
            nc: 3,
        };
        for c in Criterion::ALL {
            let n = grid.n_vars();
            let mut gram = vec![0.0; n * n];
            for r in cost_rows(&grid, c).rows() {
                for &(i, a) in r {
                    for &(k, b) in r {
                        gram[i * n + k] += a * b;
                    }
                }
            }
            let mut exact = vec![0.0; n * n];
            for &(r, col, v) in &cost_matrix(&grid, c).0 {
                exact[r * n + col] += v;
                if r != col {
                    exact[col * n + r] += v;
                }
            }
            let scale = exact.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for (g, e) in gram.iter().zip(&exact) {
                assert!((g - e).abs() <= 1e-12 * scale, "{c}: {g} vs {e}");
            }
        }
    }
}
