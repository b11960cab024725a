//! The pure-Rust LDLᵀ: AMD ordering, then the up-looking algorithm (row `k`
//! of `L` from a sparse triangular solve whose pattern is the reach of row
//! `k`'s entries in the elimination tree).

use crate::pattern::{Pattern, Permuted};
use crate::{Factor, FactorError, Inertia};

/// Pivots smaller than this count as zero (absolute: the matrices this
/// crate serves come from scaled problems).
const TINY: f64 = 1e-13;

/// The AMD ordering of `pattern` (`perm[k]` is the original index of pivot `k`).
pub(crate) fn amd_order(pattern: &Pattern) -> Vec<usize> {
    amd_of(pattern.n(), pattern.col_start(), pattern.rows())
}

/// AMD's order of the `n × n` pattern in compressed columns (either or
/// both triangles).
pub(crate) fn amd_of(n: usize, col_start: &[usize], rows: &[usize]) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    match amd::order(n, col_start, rows, &amd::Control::default()) {
        Ok((perm, _, _)) => perm,
        // The pattern is valid by construction; fall back to the natural order.
        Err(_) => (0..n).collect(),
    }
}

/// Elimination tree and the column counts of `L` for the permuted upper triangle.
pub(crate) fn symbolic(c: &Permuted) -> (Vec<usize>, Vec<usize>) {
    let n = c.perm.len();
    let none = usize::MAX;
    let mut parent = vec![none; n];
    let mut flag = vec![none; n];
    let mut count = vec![0usize; n];
    for k in 0..n {
        flag[k] = k;
        for p in c.col_start[k]..c.col_start[k + 1] {
            let mut i = c.rows[p];
            while i < k && flag[i] != k {
                if parent[i] == none {
                    parent[i] = k;
                }
                count[i] += 1;
                flag[i] = k;
                i = parent[i];
            }
        }
    }
    let mut start = vec![0usize; n + 1];
    for k in 0..n {
        start[k + 1] = start[k] + count[k];
    }
    (parent, start)
}

/// Pure-Rust LDLᵀ over one pattern.
#[derive(Debug, Clone)]
pub struct NativeLdl {
    c: Permuted,
    parent: Vec<usize>,
    l_start: Vec<usize>,
    l_rows: Vec<usize>,
    l_values: Vec<f64>,
    d: Vec<f64>,
    // Work arrays of the numeric phase.
    values: Vec<f64>,
    y: Vec<f64>,
    stack: Vec<usize>,
    flag: Vec<usize>,
    filled: Vec<usize>,
}

impl NativeLdl {
    /// Orders `pattern` by AMD and analyses it.
    pub fn new(pattern: &Pattern) -> NativeLdl {
        let c = pattern.permuted(amd_order(pattern));
        let (parent, l_start) = symbolic(&c);
        let n = pattern.n();
        let nnz = l_start[n];
        NativeLdl {
            values: vec![0.0; c.rows.len()],
            parent,
            l_rows: vec![0; nnz],
            l_values: vec![0.0; nnz],
            l_start,
            d: vec![0.0; n],
            y: vec![0.0; n],
            stack: vec![0; n],
            flag: vec![0; n],
            filled: vec![0; n],
            c,
        }
    }
}

impl Factor for NativeLdl {
    fn name(&self) -> &'static str {
        "native-ldl"
    }

    fn factor(&mut self, values: &[f64]) -> Result<Inertia, FactorError> {
        let n = self.d.len();
        for (q, &p) in self.c.source.iter().enumerate() {
            self.values[q] = values[p];
        }
        let none = usize::MAX;
        self.flag.fill(none);
        self.filled.fill(0);
        let mut inertia = Inertia::default();
        for k in 0..n {
            // Scatter column k of the upper triangle (row k of the lower) into y
            // and collect the reach of its pattern in the elimination tree.
            let mut top = n;
            self.flag[k] = k;
            self.y[k] = 0.0;
            for p in self.c.col_start[k]..self.c.col_start[k + 1] {
                let mut i = self.c.rows[p];
                self.y[i] += self.values[p];
                let mut len = 0;
                while i < k && self.flag[i] != k {
                    self.stack[len] = i;
                    len += 1;
                    self.flag[i] = k;
                    i = self.parent[i];
                }
                while len > 0 {
                    top -= 1;
                    len -= 1;
                    self.stack[top] = self.stack[len];
                }
            }
            let mut dk = self.y[k];
            self.y[k] = 0.0;
            for t in top..n {
                let i = self.stack[t];
                let yi = self.y[i];
                self.y[i] = 0.0;
                let (from, to) = (self.l_start[i], self.l_start[i] + self.filled[i]);
                for p in from..to {
                    self.y[self.l_rows[p]] -= self.l_values[p] * yi;
                }
                let lki = yi / self.d[i];
                dk -= lki * yi;
                self.l_rows[to] = k;
                self.l_values[to] = lki;
                self.filled[i] += 1;
            }
            if !dk.is_finite() {
                return Err(FactorError::Singular(k));
            }
            if dk.abs() < TINY {
                if dk == 0.0 {
                    return Err(FactorError::Singular(k));
                }
                inertia.zero += 1;
            }
            if dk > 0.0 {
                inertia.positive += 1;
            } else {
                inertia.negative += 1;
            }
            self.d[k] = dk;
        }
        Ok(inertia)
    }

    fn solve(&self, rhs: &mut [f64]) {
        let n = self.d.len();
        let mut x: Vec<f64> = self.c.perm.iter().map(|&i| rhs[i]).collect();
        for j in 0..n {
            let xj = x[j];
            for p in self.l_start[j]..self.l_start[j] + self.filled[j] {
                x[self.l_rows[p]] -= self.l_values[p] * xj;
            }
        }
        for (xj, dj) in x.iter_mut().zip(&self.d) {
            *xj /= dj;
        }
        for j in (0..n).rev() {
            let mut xj = x[j];
            for p in self.l_start[j]..self.l_start[j] + self.filled[j] {
                xj -= self.l_values[p] * x[self.l_rows[p]];
            }
            x[j] = xj;
        }
        for (k, &i) in self.c.perm.iter().enumerate() {
            rhs[i] = x[k];
        }
    }

    fn factor_nonzeros(&self) -> usize {
        self.l_start[self.d.len()]
    }
}
