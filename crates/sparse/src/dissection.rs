//! One level of nested dissection, so that the multifrontal factorisation
//! has two independent subtrees for two threads.
//!
//! AMD orders the KKT matrices of a time grid as one chain of fronts from
//! the first station to the last: the assembly tree has a single path that
//! holds almost all of the work, and nothing for a second core. Cutting the
//! grid in the middle by a small vertex separator `S` (a level of a
//! breadth-first search from a pseudo-peripheral vertex) leaves two halves
//! `A` and `B` that share no entry. Ordering `A`, then `B`, then `S` gives
//! an elimination tree in which `A`'s and `B`'s columns form disjoint
//! subtrees below `S`'s, and the two can be factorised at once.
//!
//! Each half is ordered by AMD on the graph of the half with the
//! separator, each separator vertex there replaced by [`COPIES`] copies,
//! and the copies then dropped from that order ([`Graph::with_heavy`]):
//! on the half alone, or with the separator's single vertices, AMD saw
//! the vertices next to `S` with too small a degree, eliminated them
//! first and dragged `S` through every later front.

use crate::ldl::amd_of;
use crate::pattern::Pattern;

/// The full adjacency of a symmetric pattern (no diagonal), by vertex.
struct Graph {
    start: Vec<usize>,
    adj: Vec<usize>,
}

impl Graph {
    fn of(pattern: &Pattern) -> Graph {
        let n = pattern.n();
        let (cs, rows) = (pattern.col_start(), pattern.rows());
        let mut degree = vec![0usize; n];
        for j in 0..n {
            for &i in &rows[cs[j]..cs[j + 1]] {
                if i != j {
                    degree[i] += 1;
                    degree[j] += 1;
                }
            }
        }
        let mut start = vec![0usize; n + 1];
        for v in 0..n {
            start[v + 1] = start[v] + degree[v];
        }
        let mut fill = start[..n].to_vec();
        let mut adj = vec![0usize; start[n]];
        for j in 0..n {
            for &i in &rows[cs[j]..cs[j + 1]] {
                if i != j {
                    adj[fill[i]] = j;
                    fill[i] += 1;
                    adj[fill[j]] = i;
                    fill[j] += 1;
                }
            }
        }
        Graph { start, adj }
    }

    fn n(&self) -> usize {
        self.start.len() - 1
    }

    fn neighbours(&self, v: usize) -> &[usize] {
        &self.adj[self.start[v]..self.start[v + 1]]
    }

    /// Breadth-first levels from `root` (`usize::MAX` where unreached) and
    /// the vertices in the order they were reached.
    fn levels(&self, root: usize) -> (Vec<usize>, Vec<usize>) {
        let mut level = vec![usize::MAX; self.n()];
        let mut order = vec![root];
        level[root] = 0;
        let mut head = 0;
        while head < order.len() {
            let v = order[head];
            head += 1;
            for &w in self.neighbours(v) {
                if level[w] == usize::MAX {
                    level[w] = level[v] + 1;
                    order.push(w);
                }
            }
        }
        (level, order)
    }

    /// The CSC pattern (both triangles and the diagonal, rows sorted) of
    /// the subgraph on `half` and `sep`, each separator vertex replaced by [`COPIES`]
    /// copies joined to one another and to its neighbours: `half`'s
    /// vertices first (numbered by their positions there), then the
    /// copies. AMD sees the vertices next to the separator with the
    /// separator's weight in their degree and orders them late, and the
    /// separator's own vertices later still; without it (or without the
    /// separator) it ordered each half of a chain from the separator's
    /// side out, and the separator was in every front. With `sep` empty,
    /// the subgraph on `half` alone. The diagonal means nothing to AMD, but
    /// its checks, in a debug build, expect at least `n` entries. `local`
    /// is scratch of length `n`, `usize::MAX` on entry and on exit.
    fn with_heavy(
        &self,
        half: &[usize],
        sep: &[usize],
        local: &mut [usize],
    ) -> (Vec<usize>, Vec<usize>) {
        let h = half.len();
        for (k, &v) in half.iter().enumerate() {
            local[v] = k;
        }
        for (k, &v) in sep.iter().enumerate() {
            local[v] = h + k * COPIES;
        }
        let mut start = vec![0usize];
        let mut rows = Vec::new();
        // Row `me` of the new graph, for vertex `v`; `copies`: the first of
        // its copies, where it is a separator vertex (joined to them all,
        // its own diagonal among them).
        let mut row = |v: usize, me: usize, copies: Option<usize>, rows: &mut Vec<usize>| {
            let from = rows.len();
            for &w in self.neighbours(v) {
                match local[w] {
                    usize::MAX => {}
                    k if k >= h => rows.extend(k..k + COPIES),
                    k => rows.push(k),
                }
            }
            match copies {
                Some(first) => rows.extend(first..first + COPIES),
                None => rows.push(me),
            }
            rows[from..].sort_unstable();
            let mut keep = from;
            for i in from..rows.len() {
                if i == from || rows[i] != rows[keep - 1] {
                    rows[keep] = rows[i];
                    keep += 1;
                }
            }
            rows.truncate(keep);
            start.push(rows.len());
        };
        for (k, &v) in half.iter().enumerate() {
            row(v, k, None, &mut rows);
        }
        for (k, &v) in sep.iter().enumerate() {
            let first = h + k * COPIES;
            for c in 0..COPIES {
                row(v, first + c, Some(first), &mut rows);
            }
        }
        for &v in half.iter().chain(sep) {
            local[v] = usize::MAX;
        }
        (start, rows)
    }
}

/// How many copies of each separator vertex [`Graph::with_heavy`] makes.
const COPIES: usize = 8;

/// The least share of the vertices each half must hold.
const BALANCE: f64 = 0.35;
/// The largest share of the vertices the separator may hold.
const SEPARATOR: f64 = 0.05;

/// A fill-reducing order of `pattern` that puts one vertex separator last
/// and the two halves it separates before it, each contiguous; `None`
/// where the graph has no small, balanced separator among its
/// breadth-first levels (a dense row, or a graph too small).
pub(crate) fn dissect(pattern: &Pattern) -> Option<Vec<usize>> {
    let g = Graph::of(pattern);
    let n = g.n();
    if n < 16 {
        return None;
    }
    // A pseudo-peripheral root (George and Liu): restart from a vertex of
    // least degree in the last level while the depth grows.
    let root = (0..n).max_by_key(|&v| g.neighbours(v).len())?;
    let (mut level, mut order) = g.levels(root);
    let mut depth = level[*order.last()?];
    for _ in 0..8 {
        let last = order
            .iter()
            .filter(|&&v| level[v] == depth)
            .min_by_key(|&&v| g.neighbours(v).len())
            .copied()?;
        let (l2, o2) = g.levels(last);
        let d2 = l2[*o2.last()?];
        if d2 <= depth {
            break;
        }
        (level, order, depth) = (l2, o2, d2);
    }
    // Level sizes; unreached vertices (other components) join half B.
    let mut size = vec![0usize; depth + 1];
    for &v in &order {
        size[level[v]] += 1;
    }
    let unreached = n - order.len();
    // The smallest admissible level; of equal ones, the most balanced.
    let mut best: Option<(usize, (usize, usize))> = None;
    let mut before = 0usize;
    for m in 0..=depth {
        let after = n - before - size[m];
        let (a, b) = (before as f64, after as f64);
        if a >= BALANCE * n as f64
            && b >= BALANCE * n as f64
            && (size[m] as f64) <= SEPARATOR * n as f64
            && after > unreached
        {
            let key = (size[m], before.abs_diff(after));
            if best.is_none_or(|(_, k)| key < k) {
                best = Some((m, key));
            }
        }
        before += size[m];
    }
    let (m, _) = best?;
    let part = |v: usize| match level[v] {
        l if l == usize::MAX || l > m => 2,
        l if l == m => 1,
        _ => 0,
    };
    let sep: Vec<usize> = (0..n).filter(|&v| part(v) == 1).collect();
    let mut local = vec![usize::MAX; n];
    let mut result = Vec::with_capacity(n);
    for half in [0, 2] {
        let vertices: Vec<usize> = (0..n).filter(|&v| part(v) == half).collect();
        let (start, rows) = g.with_heavy(&vertices, &sep, &mut local);
        result.extend(
            amd_of(start.len() - 1, &start, &rows)
                .into_iter()
                .filter(|&k| k < vertices.len())
                .map(|k| vertices[k]),
        );
    }
    // The separator's own order: its subgraph, nothing made heavy.
    let (start, rows) = g.with_heavy(&sep, &[], &mut local);
    result.extend(amd_of(sep.len(), &start, &rows).into_iter().map(|k| sep[k]));
    debug_assert_eq!(result.len(), n);
    Some(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of `k` blocks of `w` vertices, each block dense and joined
    /// densely to the next: a time grid's pattern.
    fn chain(k: usize, w: usize) -> Pattern {
        let mut t = Vec::new();
        for b in 0..k {
            for i in 0..w {
                for j in 0..w {
                    t.push((b * w + i, b * w + j));
                    if b + 1 < k {
                        t.push((b * w + i, (b + 1) * w + j));
                    }
                }
            }
        }
        Pattern::new(k * w, &t).unwrap()
    }

    #[test]
    fn a_chain_is_cut_in_the_middle_by_one_block() {
        let (k, w) = (60, 4);
        let p = chain(k, w);
        let order = dissect(&p).expect("a chain has a small balanced separator");
        let mut seen = vec![false; k * w];
        assert!(order
            .iter()
            .all(|&v| !std::mem::replace(&mut seen[v], true)));
        // The separator is last, the two halves before it share no entry.
        let n = k * w;
        let g = Graph::of(&p);
        let sep_len = w;
        let sep = &order[n - sep_len..];
        let block = |v: usize| v / w;
        let blocks: Vec<usize> = sep.iter().map(|&v| block(v)).collect();
        assert!(blocks.iter().all(|&b| b == blocks[0]), "{blocks:?}");
        let cut = blocks[0];
        assert!((k / 2).abs_diff(cut) <= 2, "cut at block {cut}");
        let first_half_side = block(order[0]) < cut;
        let a_len = order[..n - sep_len]
            .iter()
            .take_while(|&&v| (block(v) < cut) == first_half_side)
            .count();
        for &v in &order[..a_len] {
            for &u in g.neighbours(v) {
                assert!(order[a_len..n - sep_len].iter().all(|&x| x != u));
            }
        }
        assert!(order[a_len..n - sep_len]
            .iter()
            .all(|&v| (block(v) < cut) != first_half_side));
    }

    #[test]
    fn a_dense_row_leaves_no_separator() {
        let k = 40;
        let mut t: Vec<(usize, usize)> = (1..k).map(|i| (i - 1, i)).collect();
        t.extend((0..k).map(|i| (i, k)));
        assert!(dissect(&Pattern::new(k + 1, &t).unwrap()).is_none());
    }
}
