//! The five quadratic costs as exact constant sparse matrices.
//!
//! `Π_cc = ½∫Σc²`, `Π_ct = ½∫Σċ²`, `Π_qj = ½∫Σq⃛²`, `Π_qa = ½∫Σq̈²`,
//! `Π_qv = ½∫Σq̇²` (thesis Eqs. 2.21–2.27). Each is `½ zᵀ H z` with `H`
//! assembled interval by interval from exact integrals of products of the
//! shape functions, so there is no quadrature error.

use crate::basis::{slot_scale, HERMITE};
use crate::grid::{Grid, Kind};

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
                    let idx = [
                        grid.q(j, i, Kind::Value),
                        grid.q(j, i, Kind::Rate),
                        grid.q(j + 1, i, Kind::Value),
                        grid.q(j + 1, i, Kind::Rate),
                    ];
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
