//! The pattern of a symmetric matrix, stored as its upper triangle by columns.

use crate::FactorError;

/// The non-zero pattern of a symmetric `n × n` matrix: its upper triangle in
/// compressed columns (rows sorted, no duplicates, the whole diagonal
/// present), plus where each input triplet lands.
#[derive(Debug, Clone, PartialEq)]
pub struct Pattern {
    n: usize,
    col_start: Vec<usize>,
    rows: Vec<usize>,
    /// Triplet `k` adds into `values[position[k]]`.
    position: Vec<usize>,
}

impl Pattern {
    /// The pattern of the triplets `(row, col)` (either triangle; a pair and
    /// its mirror are the same entry; duplicates add up) plus the diagonal.
    pub fn new(n: usize, triplets: &[(usize, usize)]) -> Result<Pattern, FactorError> {
        if let Some(&(r, c)) = triplets.iter().find(|&&(r, c)| r >= n || c >= n) {
            return Err(FactorError::TooLarge(
                "pattern",
                format!("entry ({r}, {c}) is outside the {n} x {n} matrix"),
            ));
        }
        // Column lists of (row, triplet index or usize::MAX for the diagonal).
        let mut count = vec![1usize; n];
        for &(r, c) in triplets {
            count[r.max(c)] += 1;
        }
        let mut start = vec![0usize; n + 1];
        for j in 0..n {
            start[j + 1] = start[j] + count[j];
        }
        let mut fill = start[..n].to_vec();
        let mut entries = vec![(0usize, usize::MAX); start[n]];
        for j in 0..n {
            entries[fill[j]] = (j, usize::MAX);
            fill[j] += 1;
        }
        for (k, &(r, c)) in triplets.iter().enumerate() {
            let j = r.max(c);
            entries[fill[j]] = (r.min(c), k);
            fill[j] += 1;
        }
        let mut col_start = Vec::with_capacity(n + 1);
        let mut rows = Vec::with_capacity(entries.len());
        let mut position = vec![0usize; triplets.len()];
        col_start.push(0);
        for j in 0..n {
            let column = &mut entries[start[j]..start[j + 1]];
            column.sort_unstable();
            for (idx, &(row, k)) in column.iter().enumerate() {
                if idx == 0 || column[idx - 1].0 != row {
                    rows.push(row);
                }
                if k != usize::MAX {
                    position[k] = rows.len() - 1;
                }
            }
            col_start.push(rows.len());
        }
        Ok(Pattern {
            n,
            col_start,
            rows,
            position,
        })
    }

    /// Order of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Stored entries (upper triangle including the diagonal).
    pub fn nonzeros(&self) -> usize {
        self.rows.len()
    }

    /// Where triplet `k` of [`Pattern::new`] is stored.
    pub fn position(&self, k: usize) -> usize {
        self.position[k]
    }

    /// Where the entry `(r, c)` (either triangle) is stored, if it is in
    /// the pattern.
    pub fn find(&self, r: usize, c: usize) -> Option<usize> {
        let (i, j) = (r.min(c), r.max(c));
        if j >= self.n {
            return None;
        }
        let (start, end) = (self.col_start[j], self.col_start[j + 1]);
        self.rows[start..end]
            .binary_search(&i)
            .ok()
            .map(|at| start + at)
    }

    /// Where the diagonal entry `j` is stored.
    pub fn diagonal(&self, j: usize) -> usize {
        // The diagonal is the last entry of its upper-triangle column.
        self.col_start[j + 1] - 1
    }

    /// Column starts (length `n + 1`).
    pub fn col_start(&self) -> &[usize] {
        &self.col_start
    }

    /// Row indices, column by column.
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// Values in pattern order from values in triplet order (duplicates add).
    pub fn assemble(&self, triplet_values: &[f64]) -> Vec<f64> {
        let mut values = vec![0.0; self.nonzeros()];
        for (k, v) in triplet_values.iter().enumerate() {
            values[self.position[k]] += v;
        }
        values
    }

    /// Column `j`'s entries above the diagonal (rows and positions), and
    /// the position of its diagonal, which every column stores last.
    fn column(&self, j: usize) -> (std::ops::Range<usize>, usize) {
        let (start, end) = (self.col_start[j], self.col_start[j + 1]);
        (start..end - 1, end - 1)
    }

    /// `r −= K x` for the symmetric matrix with these values.
    pub fn mul_sub(&self, values: &[f64], x: &[f64], r: &mut [f64]) {
        for j in 0..self.n {
            let (above, diagonal) = self.column(j);
            let (xj, mut acc) = (x[j], 0.0);
            for (&i, &v) in self.rows[above.clone()].iter().zip(&values[above]) {
                acc += v * x[i];
                r[i] -= v * xj;
            }
            acc += values[diagonal] * xj;
            r[j] -= acc;
        }
    }

    /// In one pass over the matrix, `r = b − K x` (summed in the order of
    /// [`Pattern::mul_sub`], so to its last bit) and `scale = |b| + |K| |x|`,
    /// each row's terms' magnitudes, for componentwise backward errors.
    pub fn residual_and_scale(
        &self,
        values: &[f64],
        x: &[f64],
        b: &[f64],
        r: &mut [f64],
        scale: &mut [f64],
    ) {
        r.copy_from_slice(b);
        for (s, v) in scale.iter_mut().zip(b) {
            *s = v.abs();
        }
        for j in 0..self.n {
            let (above, diagonal) = self.column(j);
            let xj = x[j];
            let (mut acc, mut abs_acc) = (0.0, 0.0);
            for (&i, &v) in self.rows[above.clone()].iter().zip(&values[above]) {
                let (xi, a) = (x[i], v.abs());
                acc += v * xi;
                r[i] -= v * xj;
                abs_acc += a * xi.abs();
                scale[i] += a * xj.abs();
            }
            let d = values[diagonal];
            acc += d * xj;
            abs_acc += d.abs() * xj.abs();
            r[j] -= acc;
            scale[j] += abs_acc;
        }
    }

    /// The permuted upper triangle of `P K Pᵀ` for the ordering `perm`
    /// (`perm[k]` is the original index of the `k`-th pivot).
    pub(crate) fn permuted(&self, perm: Vec<usize>) -> Permuted {
        let n = self.n;
        let mut inverse = vec![0usize; n];
        for (k, &i) in perm.iter().enumerate() {
            inverse[i] = k;
        }
        let mut count = vec![0usize; n];
        for j in 0..n {
            for p in self.col_start[j]..self.col_start[j + 1] {
                let (a, b) = (inverse[self.rows[p]], inverse[j]);
                count[a.max(b)] += 1;
            }
        }
        let mut col_start = vec![0usize; n + 1];
        for j in 0..n {
            col_start[j + 1] = col_start[j] + count[j];
        }
        let mut entries: Vec<(usize, usize)> = vec![(0, 0); self.nonzeros()];
        let mut fill = col_start[..n].to_vec();
        for j in 0..n {
            for p in self.col_start[j]..self.col_start[j + 1] {
                let (a, b) = (inverse[self.rows[p]], inverse[j]);
                let col = a.max(b);
                entries[fill[col]] = (a.min(b), p);
                fill[col] += 1;
            }
        }
        let mut rows = vec![0usize; entries.len()];
        let mut source = vec![0usize; entries.len()];
        for j in 0..n {
            let column = &mut entries[col_start[j]..col_start[j + 1]];
            column.sort_unstable();
            for (q, &(row, p)) in column.iter().enumerate() {
                rows[col_start[j] + q] = row;
                source[col_start[j] + q] = p;
            }
        }
        Permuted {
            perm,
            col_start,
            rows,
            source,
        }
    }
}

/// `P K Pᵀ`'s upper triangle and where each of its entries comes from.
#[derive(Debug, Clone)]
pub(crate) struct Permuted {
    /// `perm[k]`: the original index of pivot `k`.
    pub perm: Vec<usize>,
    pub col_start: Vec<usize>,
    pub rows: Vec<usize>,
    /// Entry `q` of the permuted matrix is entry `source[q]` of the pattern.
    pub source: Vec<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_pass_gives_the_residual_and_the_scale_of_every_row() {
        // K = [[2, -1, 0], [-1, 0, 3], [0, 3, -4]], x = (1, -2, 0.5), b = (1, 1, -1).
        let p = Pattern::new(3, &[(0, 0), (1, 0), (2, 1), (2, 2)]).unwrap();
        let values = p.assemble(&[2.0, -1.0, 3.0, -4.0]);
        let (x, b) = ([1.0, -2.0, 0.5], [1.0, 1.0, -1.0]);
        let (mut r, mut scale) = ([0.0; 3], [0.0; 3]);
        p.residual_and_scale(&values, &x, &b, &mut r, &mut scale);
        // K x = (4, 0.5, -8).
        assert_eq!(r, [-3.0, 0.5, 7.0]);
        // |K| |x| = (4, 2.5, 8).
        assert_eq!(scale, [5.0, 3.5, 9.0]);
        let mut r2 = b;
        p.mul_sub(&values, &x, &mut r2);
        assert_eq!(r, r2);
    }

    #[test]
    fn triplets_merge_mirror_and_duplicates() {
        let p = Pattern::new(3, &[(1, 0), (0, 1), (2, 2), (2, 0)]).unwrap();
        // Column 0: (0,0); column 1: (0,1), (1,1); column 2: (0,2), (2,2).
        assert_eq!(p.col_start(), &[0, 1, 3, 5]);
        assert_eq!(p.rows(), &[0, 0, 1, 0, 2]);
        assert_eq!(p.position(0), p.position(1));
        assert_eq!(p.position(2), p.diagonal(2));
        let v = p.assemble(&[1.0, 2.0, 5.0, 7.0]);
        assert_eq!(v, vec![0.0, 3.0, 0.0, 7.0, 5.0]);
        let mut r = vec![0.0; 3];
        p.mul_sub(&v, &[1.0, 1.0, 1.0], &mut r);
        assert_eq!(r, vec![-10.0, -3.0, -12.0]);
        assert!(Pattern::new(2, &[(2, 0)]).is_err());
    }

    #[test]
    fn an_entry_is_found_where_its_triplet_landed() {
        let p = Pattern::new(4, &[(1, 0), (3, 1), (2, 2), (0, 3)]).unwrap();
        assert_eq!(p.find(1, 0), Some(p.position(0)));
        assert_eq!(p.find(0, 1), Some(p.position(0)));
        assert_eq!(p.find(1, 3), Some(p.position(1)));
        assert_eq!(p.find(3, 0), Some(p.position(3)));
        assert_eq!(p.find(2, 2), Some(p.diagonal(2)));
        assert_eq!(p.find(3, 3), Some(p.diagonal(3)));
        assert_eq!(p.find(2, 0), None);
        assert_eq!(p.find(3, 2), None);
        assert_eq!(p.find(4, 0), None);
    }
}
