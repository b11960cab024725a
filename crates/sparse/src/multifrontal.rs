//! The pivoting LDLᵀ: multifrontal, with threshold Bunch–Kaufman pivots
//! (1×1 and 2×2 blocks of `D`) and delayed pivots.
//!
//! The symbolic phase (once per pattern) orders the matrix by AMD, relabels
//! it by a postorder of its elimination tree, groups chains of columns
//! into relaxed supernodes and merges small supernodes into their parents
//! (renumbering their columns together). A matrix of at least
//! [`SPLIT_MIN`] rows is also ordered by one level of nested dissection
//! ([`crate::dissection`]); where that order has two subtrees of similar
//! work at no more than [`DISSECTED_WORK`] times AMD's, it is kept and
//! the two are factorised side by side in two threads ([`Split`]). The
//! numeric phase visits the supernodes children first. Each one's dense *front* holds its own columns, the pivots its
//! children could not take (delayed), and the rows below them; it gathers
//! the matrix's entries and its children's Schur complements, then
//! eliminates the fully summed columns with pivots chosen by the threshold
//! test of Duff and Reid (as MA27/MA57 do):
//!
//! - a 1×1 pivot `a_tt` where `|a_tt| ≥ u max_{i≠t} |a_it|`;
//! - else a 2×2 pivot `(t, r)` with `r` the largest fully summed entry of
//!   column `t`, where `|A₂⁻¹| (γ_t, γ_r)ᵀ ≤ (1/u, 1/u)ᵀ`, `γ` the columns'
//!   largest other entries;
//! - else the column waits for the parent's front (delayed), where more
//!   rows are fully summed. A root front takes the best pivot it has.
//!
//! The threshold `u` = [`THRESHOLD`] bounds the growth of `L`'s entries by
//! `1/u` per elimination, which the unpivoted LDLᵀ cannot: it needs every
//! leading pivot non-zero, and the KKT matrices of late QPs are not
//! quasi-definite (see vendor-notes.md). So this one needs no static
//! regularisation for a non-singular matrix, and zero diagonals (equality
//! rows) are no obstacle; a singular one is an error. A root front that
//! has no pivot passing the test takes the least growing one, so growth is
//! bounded by `1/u` everywhere but there. The inertia is counted from the
//! blocks of `D` (Sylvester's law).

use crate::dissection::dissect;
use crate::ldl::{amd_order, symbolic};
use crate::pattern::{Pattern, Permuted};
use crate::{Factor, FactorError, Inertia};

/// Pivots (eigenvalues of `D`'s blocks) smaller than this count as zero in
/// the inertia, as in the unpivoted LDLᵀ.
const TINY: f64 = 1e-13;
/// The threshold `u` of the pivot test: Ipopt's default for MUMPS
/// (`mumps_pivtol`). On the sagittal arm's α_cc (N_t = 32) it delayed 141
/// pivots per factorisation against 395 at 0.01 (MA57's and MUMPS' own
/// default), whose larger fronts took 0.38 s of factorisation against
/// 0.09 s, and fewer of its solves were inaccurate before refinement
/// (componentwise backward errors above 1e-2 in 16 of 258 solves, against
/// 53 of 244).
pub const THRESHOLD: f64 = 1e-6;
const NONE: usize = usize::MAX;

/// Whether the chain's next column joins a supernode of `ncols` columns
/// (after joining) whose dense trapezoid would hold `zeros` explicit zeros
/// out of `area` entries. CHOLMOD's rule with a quarter of its zeros and
/// without its "4 columns always":
/// CHOLMOD's own (4 columns always, 80 % zeros up to 16, 10 % up to 48,
/// then 5 %) factorised the consistent gait's KKT matrices at N_t = 64 in
/// 1.70 s, this one in 1.41 s, and single columns in 3.90 s, with six
/// times the delayed pivots.
fn relax(ncols: usize, zeros: usize, area: usize) -> bool {
    let z = zeros as f64 / area.max(1) as f64;
    (ncols <= 16 && z < 0.2) || (ncols <= 48 && z < 0.025) || z < 0.0125
}

/// The supernodal structure of one pattern.
#[derive(Debug, Clone)]
struct Supernodes {
    /// Supernode `s` holds the columns `start[s]..start[s + 1]` of the permuted matrix.
    start: Vec<usize>,
    /// Rows below supernode `s`'s columns: `rows[row_start[s]..row_start[s + 1]]`, sorted.
    row_start: Vec<usize>,
    rows: Vec<usize>,
    /// Children of `s`: `children[child_start[s]..child_start[s + 1]]`.
    child_start: Vec<usize>,
    children: Vec<usize>,
    /// Whether `s` is a root of the supernodal forest.
    root: Vec<bool>,
}

/// The postorder of the forest `parent` (`NONE` marks roots).
fn postorder(parent: &[usize]) -> Vec<usize> {
    let n = parent.len();
    let mut head = vec![NONE; n];
    let mut next = vec![NONE; n];
    // Children in decreasing order pushed as a list, so they come out increasing.
    for j in (0..n).rev() {
        if parent[j] != NONE {
            next[j] = head[parent[j]];
            head[parent[j]] = j;
        }
    }
    let mut order = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for r in 0..n {
        if parent[r] != NONE {
            continue;
        }
        stack.push(r);
        while let Some(&top) = stack.last() {
            let child = head[top];
            if child == NONE {
                stack.pop();
                order.push(top);
            } else {
                head[top] = next[child];
                stack.push(child);
            }
        }
    }
    order
}

impl Supernodes {
    /// Supernodes of the postordered upper triangle `c` with elimination
    /// tree `parent` and `L`'s column starts `l_start`; `lower_*` is its
    /// lower triangle by columns.
    fn new(
        parent: &[usize],
        l_start: &[usize],
        lower_start: &[usize],
        lower_rows: &[usize],
    ) -> Supernodes {
        let n = parent.len();
        let count = |j: usize| l_start[j + 1] - l_start[j];
        let mut start = vec![0];
        let (mut s0, mut real) = (0usize, if n > 0 { count(0) + 1 } else { 0 });
        for j in 0..n.saturating_sub(1) {
            let next_real = real + count(j + 1) + 1;
            let join = parent[j] == j + 1 && {
                let ncols = j + 2 - s0;
                let area = ncols * (ncols + 1) / 2 + ncols * count(j + 1);
                relax(ncols, area - next_real, area)
            };
            if join {
                real = next_real;
            } else {
                start.push(j + 1);
                s0 = j + 1;
                real = count(j + 1) + 1;
            }
        }
        if n > 0 {
            start.push(n);
        }
        Supernodes::with_partition(start, lower_start, lower_rows)
    }

    /// The supernodes `start` (contiguous columns, each a connected part
    /// of the elimination tree of a postordered matrix) with their rows
    /// and assembly tree.
    fn with_partition(
        start: Vec<usize>,
        lower_start: &[usize],
        lower_rows: &[usize],
    ) -> Supernodes {
        let n = *start.last().unwrap_or(&0);
        let ns = start.len() - 1;
        let mut of_column = vec![0usize; n];
        for s in 0..ns {
            of_column[start[s]..start[s + 1]].fill(s);
        }
        // Rows below each supernode: the matrix's entries below its last
        // column and its children's rows below it (children come first).
        let mut row_start = vec![0usize; ns + 1];
        let mut rows = Vec::new();
        let mut mark = vec![NONE; n];
        let mut sn_parent = vec![NONE; ns];
        let mut child_lists: Vec<Vec<usize>> = vec![Vec::new(); ns];
        for s in 0..ns {
            let last = start[s + 1] - 1;
            let begin = rows.len();
            for j in start[s]..=last {
                for &i in &lower_rows[lower_start[j]..lower_start[j + 1]] {
                    if i > last && mark[i] != s {
                        mark[i] = s;
                        rows.push(i);
                    }
                }
            }
            for &c in &child_lists[s] {
                for q in row_start[c]..row_start[c + 1] {
                    let i = rows[q];
                    if i > last && mark[i] != s {
                        mark[i] = s;
                        rows.push(i);
                    }
                }
            }
            rows[begin..].sort_unstable();
            row_start[s + 1] = rows.len();
            if rows.len() > begin {
                let p = of_column[rows[begin]];
                sn_parent[s] = p;
                child_lists[p].push(s);
            }
        }
        let mut child_start = vec![0usize];
        let mut children = Vec::new();
        for list in &child_lists {
            children.extend_from_slice(list);
            child_start.push(children.len());
        }
        Supernodes {
            start,
            row_start,
            rows,
            child_start,
            children,
            root: sn_parent.iter().map(|&p| p == NONE).collect(),
        }
    }

    fn len(&self) -> usize {
        self.start.len() - 1
    }
}

/// The most columns of a supernode that [`amalgamate`] makes, and the
/// largest share of explicit zeros in its trapezoid. The KKT matrices'
/// elimination trees are bushy, so the chains alone left small fronts: on
/// the consistent gait at N_t = 256, 2 611 supernodes for 5 710 rows (18
/// rows and 2.2 pivots a front), and 2 446 delayed pivots per
/// factorisation, a dual row delayed wherever its primal neighbour sat in
/// another front; the work around the dense kernels (assembly, zeroing,
/// copies) took most of the time. Merged with these limits, 293
/// supernodes and 539 delayed pivots, and the sagittal arm's α_cc at
/// N_t = 512 512 supernodes for 5 126 rows (2 043 before) and 595 delayed
/// pivots (3 282); the factorisations took half the time on the gait and
/// a third on the arm. (Limits tried, `bench --backend sqp --option
/// sqp:linear_solver=multifrontal`: 16 columns and 30 % zeros merged the
/// gait only to 1 853 supernodes; 32 and 20 %, to 1 082; 32 and 50 % or
/// 70 %, or 64 and 70 %, larger fronts with more flops and no faster.)
const MERGED_COLUMNS: usize = 32;
const MERGED_ZEROS: f64 = 0.3;

/// Merges small supernodes into their parents, any child and not only the
/// last one of a chain: returns the new order of the columns (old
/// indices) and its partition, or `None` where nothing merges. The
/// columns of a merged node are renumbered together, after its other
/// children's subtrees: a topological order of the same elimination tree,
/// so the fill is the same, and the merged front only adds explicit zeros.
fn amalgamate(sn: &Supernodes) -> Option<(Vec<usize>, Vec<usize>)> {
    let ns = sn.len();
    let mut cols: Vec<usize> = (0..ns).map(|s| sn.start[s + 1] - sn.start[s]).collect();
    let below: Vec<usize> = (0..ns)
        .map(|s| sn.row_start[s + 1] - sn.row_start[s])
        .collect();
    // Explicit zeros of each (merged) node's trapezoid.
    let mut zeros = vec![0usize; ns];
    let mut into = vec![NONE; ns];
    for p in 0..ns {
        for &c in &sn.children[sn.child_start[p]..sn.child_start[p + 1]] {
            let merged = cols[p] + cols[c];
            let extra = cols[c] * (cols[p] + below[p]).saturating_sub(below[c]);
            let z = zeros[p] + zeros[c] + extra;
            let area = merged * (merged + 1) / 2 + merged * below[p];
            if merged <= MERGED_COLUMNS && (z as f64) <= MERGED_ZEROS * area as f64 {
                into[c] = p;
                cols[p] = merged;
                zeros[p] = z;
            }
        }
    }
    if into.iter().all(|&p| p == NONE) {
        return None;
    }
    let top = |mut s: usize| {
        while into[s] != NONE {
            s = into[s];
        }
        s
    };
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); ns];
    for s in 0..ns {
        members[top(s)].push(s);
    }
    let (mut order, mut start) = (Vec::new(), vec![0]);
    for r in 0..ns {
        if into[r] != NONE {
            continue;
        }
        let first = order.len();
        for &s in &members[r] {
            order.extend(sn.start[s]..sn.start[s + 1]);
        }
        order[first..].sort_unstable();
        start.push(order.len());
    }
    debug_assert!({
        let mut seen = vec![false; order.len()];
        order
            .iter()
            .all(|&k| !std::mem::replace(&mut seen[k], true))
    });
    Some((order, start))
}

/// One front's share of the factor: its rows in pivot order (the first
/// `nelim` eliminated here), `L`'s columns there and `D`'s blocks.
#[derive(Debug, Clone, Default)]
struct FrontFactor {
    rows: Vec<usize>,
    nelim: usize,
    /// Where `L`'s columns below the diagonal start and end in
    /// [`Work::l`] of [`MultifrontalLdl`]'s `work`: one after the other, column `j` holding
    /// the front's rows `j + 1..f`, so the solves read nothing else.
    l_at: usize,
    l_end: usize,
    /// `D`'s diagonal at the eliminated pivots.
    d: Vec<f64>,
    /// `off[j]`: `D[j + 1, j]` where a 2×2 block starts at `j`, else 0.
    off: Vec<f64>,
}

/// A front's Schur complement, waiting for its parent.
#[derive(Debug, Clone, Default)]
struct Contribution {
    /// Its rows; the first `delayed` are pivots this front could not take.
    rows: Vec<usize>,
    delayed: usize,
    /// Where its `m × m` lower triangle (column-major) starts on the stack
    /// of contribution blocks.
    offset: usize,
}

/// The work arrays of the numeric phase, one set per thread.
#[derive(Debug, Clone, Default)]
struct Work {
    /// Every front's columns of `L`, front after front in the order the
    /// solves visit them: one stream of memory, not one allocation per
    /// front (see [`FrontFactor`]). With one vector per front, and `D`
    /// applied in a pass of its own, the solves of the consistent gait at
    /// N_t = 512 took 1.94 and 2.16 s of two runs (814 solves, against
    /// 8.9 ms per factorisation), now 1.49 and 1.24 s; the sagittal arm's
    /// α_cc at N_t = 2048 3.66 and 3.29 s, now 2.24 and 1.53 s, with the
    /// same iterates to the bit (`bench --backend sqp`, old and new builds
    /// alternated, both with AMD's order). The second part of a [`Split`]
    /// writes its own, appended to the first's after it.
    l: Vec<f64>,
    /// The contribution blocks waiting for their parents, children on top:
    /// the supernodes are visited in postorder, so a front's children are
    /// the blocks last pushed, and its own replaces them.
    stack: Vec<f64>,
    /// A row's position in the front being assembled (`NONE` elsewhere).
    map: Vec<usize>,
    /// A child's rows' positions in its parent's front.
    local: Vec<usize>,
    front: Vec<f64>,
    rows: Vec<usize>,
    /// The front's deferred contribution-block updates.
    deferred: Deferred,
}

impl Work {
    fn new(n: usize) -> Work {
        Work {
            map: vec![NONE; n],
            ..Work::default()
        }
    }
}

/// Two sets of whole subtrees of the assembly tree, the supernodes
/// `a..m` and `m..b` (contiguous in postorder), below their common parent
/// `b`: neither holds a row the other eliminates, so they are factorised
/// independently, the second into its own [`Work`] (in a second thread
/// where allowed), and its columns of `L` and its roots' contribution
/// blocks then appended to the first's. The solves stay in one thread:
/// split in two as well (the second part on a copy of `x`, its changes
/// to the rows it hands up added back), the consistent gait at N_t = 2048
/// took 68.6 s against 64.4 s with the factorisation split alone, on 2
/// cores (`bench --backend sqp --grid 2048`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Split {
    a: usize,
    m: usize,
    b: usize,
}

/// The least share of the estimated work each of a [`Split`]'s two parts
/// must hold.
const SPLIT_SHARE: f64 = 0.25;

/// The least order of a matrix that is dissected ([`crate::dissection`])
/// and split. Smaller ones keep AMD's order, as every thesis case's KKT
/// matrices do (none has 2 000 rows; the consistent gait's at N_t = 256
/// have 5 710): their iterates do not change.
const SPLIT_MIN: usize = 4096;

/// The largest estimated work of a dissected order, relative to AMD's,
/// that is split; more keeps AMD's order. (The consistent gait at N_t =
/// 512 with the model file's 17 control stations, whose controls couple
/// 30 intervals each, had a separator of 292 rows and a root front with
/// 64 % of the work.)
const DISSECTED_WORK: f64 = 1.1;

/// Supernode `s`'s estimated work: its columns times its front's order squared.
fn front_work(sn: &Supernodes, s: usize) -> f64 {
    let cols = (sn.start[s + 1] - sn.start[s]) as f64;
    let front = cols + (sn.row_start[s + 1] - sn.row_start[s]) as f64;
    cols * front * front
}

/// The estimated work of a factorisation with supernodes `sn`.
fn work(sn: &Supernodes) -> f64 {
    (0..sn.len()).map(|s| front_work(sn, s)).sum()
}

/// The split of `sn`'s tree below the first node, from the heaviest root
/// down, whose heaviest child holds less than 70 % of its subtree's work
/// (`ncols · front²` per supernode): its children in two contiguous
/// groups as equal as they can be; `None` where the smaller holds less
/// than [`SPLIT_SHARE`] of all the work (AMD's chains).
fn find_split(sn: &Supernodes) -> Option<Split> {
    let ns = sn.len();
    let kids = |s: usize| &sn.children[sn.child_start[s]..sn.child_start[s + 1]];
    let mut work: Vec<f64> = (0..ns).map(|s| front_work(sn, s)).collect();
    let mut first: Vec<usize> = (0..ns).collect();
    for s in 0..ns {
        for &c in kids(s) {
            if c >= s {
                return None;
            }
            work[s] += work[c];
            first[s] = first[s].min(first[c]);
        }
    }
    let total: f64 = (0..ns).filter(|&s| sn.root[s]).map(|s| work[s]).sum();
    let mut p = (0..ns)
        .filter(|&s| sn.root[s])
        .max_by(|&x, &y| work[x].total_cmp(&work[y]))?;
    loop {
        let heaviest = kids(p)
            .iter()
            .copied()
            .max_by(|&x, &y| work[x].total_cmp(&work[y]))?;
        if work[heaviest] < 0.7 * work[p] {
            break;
        }
        p = heaviest;
    }
    let children = kids(p);
    // Each child's subtree is `first[c]..=c`, one after the other, and
    // the parent follows the last (a postorder).
    let contiguous = children.windows(2).all(|w| first[w[1]] == w[0] + 1)
        && children.last().is_some_and(|&c| c + 1 == p);
    if !contiguous || children.len() < 2 {
        return None;
    }
    let sum: f64 = children.iter().map(|&c| work[c]).sum();
    let (mut before, mut best) = (0.0, None::<(usize, f64)>);
    for k in 1..children.len() {
        before += work[children[k - 1]];
        let larger = before.max(sum - before);
        if best.is_none_or(|(_, l)| larger < l) {
            best = Some((k, larger));
        }
    }
    let (k, larger) = best?;
    if sum - larger < SPLIT_SHARE * total {
        return None;
    }
    Some(Split {
        a: first[children[0]],
        m: first[children[k]],
        b: p,
    })
}

/// A pivot choice at one step of a front's partial factorisation.
enum Pivot {
    One(usize),
    Two(usize, usize),
}

/// Pure-Rust multifrontal LDLᵀ with threshold Bunch–Kaufman pivoting.
#[derive(Debug, Clone)]
pub struct MultifrontalLdl {
    /// `perm[k]`: the original index of permuted column `k` (AMD or the
    /// dissected order, then postorder).
    perm: Vec<usize>,
    /// The permuted lower triangle by columns (diagonal first), and where
    /// each entry comes from in the pattern's values.
    lower_start: Vec<usize>,
    lower_rows: Vec<usize>,
    lower_source: Vec<usize>,
    sn: Supernodes,
    fronts: Vec<FrontFactor>,
    contributions: Vec<Contribution>,
    /// The numeric phase's arrays (`work.l` holds every front's columns of
    /// `L`, see [`Work::l`]), and a second set for the second of the
    /// [`Split`]'s subtrees.
    work: Work,
    side: Work,
    /// Two subtrees factorised side by side, if the order has them.
    split: Option<Split>,
    /// Threads for the split's subtrees (1 or 2; the results do not depend on it).
    threads: usize,
    x: std::cell::RefCell<Vec<f64>>,
    /// One front's entries of `x`, gathered for its dense columns.
    gathered: std::cell::RefCell<Vec<f64>>,
    /// The symmetric scaling `S` (permuted order): `S K S` is factorised.
    scale: Vec<f64>,
    /// `S K S`'s lower triangle in the order of `lower_rows`.
    lower_values: Vec<f64>,
    big: Vec<f64>,
    /// Whether the last factorisation failed (its work arrays need a reset).
    failed: bool,
}

impl MultifrontalLdl {
    /// Orders `pattern` by AMD (or, from 4 096 rows, by one level
    /// of nested dissection where that splits) and a postorder, and finds
    /// its supernodes, small ones merged into their parents.
    pub fn new(pattern: &Pattern) -> MultifrontalLdl {
        MultifrontalLdl::analysed(pattern, true)
    }

    /// As [`MultifrontalLdl::new`], but with only the supernodes of the
    /// elimination tree's chains (for tests of the delayed pivots, which
    /// merged fronts mostly avoid).
    pub fn unmerged(pattern: &Pattern) -> MultifrontalLdl {
        MultifrontalLdl::analysed(pattern, false)
    }

    /// The supernodes this factorisation has.
    pub fn supernodes(&self) -> usize {
        self.sn.len()
    }

    fn analysed(pattern: &Pattern, merge: bool) -> MultifrontalLdl {
        let n = pattern.n();
        let by_amd = analyse(pattern, merge, amd_order(pattern));
        let dissected = match n >= SPLIT_MIN {
            true => dissect(pattern).map(|order| analyse(pattern, merge, order)),
            false => None,
        };
        let ((perm, lower_start, lower_rows, lower_source, sn), split) = match dissected
            .and_then(|d| find_split(&d.4).map(|split| (d, split)))
        {
            Some((d, split)) if work(&d.4) <= DISSECTED_WORK * work(&by_amd.4) => (d, Some(split)),
            _ => (by_amd, None),
        };
        let ns = sn.len();
        let threads = crate::default_threads();
        MultifrontalLdl {
            perm,
            lower_start,
            lower_rows,
            lower_source,
            fronts: vec![FrontFactor::default(); ns],
            contributions: vec![Contribution::default(); ns],
            sn,
            work: Work::new(n),
            side: Work::new(if split.is_some() { n } else { 0 }),
            split,
            threads,
            x: std::cell::RefCell::new(vec![0.0; n]),
            gathered: std::cell::RefCell::new(Vec::new()),
            scale: vec![1.0; n],
            lower_values: Vec::new(),
            big: vec![0.0; n],
            failed: false,
        }
    }

    /// Whether the factorisation runs in two subtrees side by side (a
    /// matrix of at least 4 096 rows whose dissected order
    /// splits), and in how many threads (the results are the same).
    pub fn split(&self) -> Option<usize> {
        self.split.map(|_| self.threads)
    }

    /// Runs the split's two subtrees in `threads` threads (1 or 2; the
    /// default is 2 where the machine has more than one core).
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.clamp(1, 2);
    }

    /// Pivots delayed at the last factorisation, summed over the fronts
    /// (a pivot delayed twice counts twice).
    pub fn delayed(&self) -> usize {
        self.contributions.iter().map(|c| c.delayed).sum()
    }
}

/// What the numeric phase reads of a [`MultifrontalLdl`]: the supernodes
/// and the scaled matrix.
struct Matrix<'a> {
    sn: &'a Supernodes,
    lower_start: &'a [usize],
    lower_rows: &'a [usize],
    lower_values: &'a [f64],
}

/// Assembles supernode `s`'s front into `w.front` and its rows into
/// `w.rows`; `contributions` starts at supernode `base`. Returns the
/// number of fully summed rows.
fn assemble(
    mx: &Matrix,
    s: usize,
    contributions: &mut [Contribution],
    base: usize,
    w: &mut Work,
) -> usize {
    let sn = mx.sn;
    let rows = &mut w.rows;
    rows.clear();
    for &c in &sn.children[sn.child_start[s]..sn.child_start[s + 1]] {
        let cb = &contributions[c - base];
        rows.extend_from_slice(&cb.rows[..cb.delayed]);
    }
    rows.extend(sn.start[s]..sn.start[s + 1]);
    let fully_summed = rows.len();
    rows.extend_from_slice(&sn.rows[sn.row_start[s]..sn.row_start[s + 1]]);
    let f = rows.len();
    for (local, &g) in rows.iter().enumerate() {
        w.map[g] = local;
    }
    w.front.clear();
    w.front.resize(f * f, 0.0);
    // The front's rows are its children's delayed rows, its own
    // columns and the rows below them in ascending order, so every
    // entry of a column's lower triangle, and of a child's contribution
    // block, lands in the front's lower triangle, and each column's
    // entries are added into one column of the front.
    let front = &mut w.front;
    for j in sn.start[s]..sn.start[s + 1] {
        let lj = w.map[j];
        let column = &mut front[lj * f..(lj + 1) * f];
        let (from, to) = (mx.lower_start[j], mx.lower_start[j + 1]);
        for (&i, &v) in mx.lower_rows[from..to]
            .iter()
            .zip(&mx.lower_values[from..to])
        {
            let li = w.map[i];
            debug_assert!(li != NONE && li >= lj);
            column[li] += v;
        }
    }
    let local = &mut w.local;
    for &c in &sn.children[sn.child_start[s]..sn.child_start[s + 1]] {
        let cb = &mut contributions[c - base];
        let m = cb.rows.len();
        local.clear();
        local.extend(cb.rows.iter().map(|&g| w.map[g]));
        debug_assert!(local.iter().all(|&l| l != NONE));
        debug_assert!(local.windows(2).all(|w| w[0] < w[1]));
        for b in 0..m {
            let lb = local[b];
            let from = cb.offset + b * m;
            let column = &mut front[lb * f..(lb + 1) * f];
            for (&la, &v) in local[b..].iter().zip(&w.stack[from + b..from + m]) {
                column[la] += v;
            }
        }
        cb.rows.clear();
    }
    if let Some(&first) = sn.children[sn.child_start[s]..sn.child_start[s + 1]].first() {
        w.stack.truncate(contributions[first - base].offset);
    }
    fully_summed
}

/// The symbolic analysis: AMD, a postorder of the elimination tree, the
/// supernodes and, where `merge`, their amalgamation; returns the
/// permutation, the permuted lower triangle and the supernodes.
///
/// (Ordering each weak column, whose diagonal is smaller than one of its
/// entries, as one node with its largest neighbour, so that the two share
/// a front and a 2×2 pivot, was measured and dropped: pairs chosen from the
/// first matrix of a solve fitted the later ones badly, and on the
/// consistent gait at N_t = 256 the delayed pivots rose from about 3 000 to
/// 7 000–14 000 per factorisation and the factorisations took 17.5 s
/// instead of 9.1 s.)
#[allow(clippy::type_complexity)]
fn analyse(
    pattern: &Pattern,
    merge: bool,
    amd: Vec<usize>,
) -> (Vec<usize>, Vec<usize>, Vec<usize>, Vec<usize>, Supernodes) {
    let (parent, _) = symbolic(&pattern.permuted(amd.clone()));
    let post = postorder(&parent);
    let perm: Vec<usize> = post.iter().map(|&k| amd[k]).collect();
    let c = pattern.permuted(perm);
    let (parent, l_start) = symbolic(&c);
    let (lower_start, lower_rows, lower_source) = lower_triangle(&c);
    let sn = Supernodes::new(&parent, &l_start, &lower_start, &lower_rows);
    match if merge { amalgamate(&sn) } else { None } {
        None => (c.perm, lower_start, lower_rows, lower_source, sn),
        Some((order, start)) => {
            let perm: Vec<usize> = order.iter().map(|&k| c.perm[k]).collect();
            let c = pattern.permuted(perm);
            let (lower_start, lower_rows, lower_source) = lower_triangle(&c);
            let sn = Supernodes::with_partition(start, &lower_start, &lower_rows);
            (c.perm, lower_start, lower_rows, lower_source, sn)
        }
    }
}

/// The lower triangle by columns of the permuted upper triangle `c` (rows
/// ascending, so the diagonal first) and each entry's source in the pattern.
fn lower_triangle(c: &Permuted) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let n = c.perm.len();
    let mut start = vec![0usize; n + 1];
    for &i in &c.rows {
        start[i + 1] += 1;
    }
    for j in 0..n {
        start[j + 1] += start[j];
    }
    let mut fill = start[..n].to_vec();
    let mut rows = vec![0usize; c.rows.len()];
    let mut source = vec![0usize; c.rows.len()];
    for k in 0..n {
        for q in c.col_start[k]..c.col_start[k + 1] {
            let i = c.rows[q];
            rows[fill[i]] = k;
            source[fill[i]] = c.source[q];
            fill[i] += 1;
        }
    }
    (start, rows, source)
}

/// Entry `(i, j)` of the symmetric front stored by its lower triangle.
#[inline]
fn at(a: &[f64], f: usize, i: usize, j: usize) -> f64 {
    if i >= j {
        a[i + j * f]
    } else {
        a[j + i * f]
    }
}

/// The largest `|a_it|` over the rows `from..f` other than `t` and `skip`
/// (NaNs passed over). By comparison, not `f64::max`, whose NaN test took
/// a sixth of the factorisations' samples (the consistent gait at
/// N_t = 512); the result is the same.
fn column_max(a: &[f64], f: usize, from: usize, t: usize, skip: usize) -> f64 {
    let mut g = 0.0f64;
    for i in from..t {
        let v = a[t + i * f].abs();
        if i != skip && v > g {
            g = v;
        }
    }
    for (i, x) in a[t * f + t + 1..(t + 1) * f].iter().enumerate() {
        let v = x.abs();
        if i + t + 1 != skip && v > g {
            g = v;
        }
    }
    g
}

/// The threshold pivot at step `k` among the fully summed rows `k..nfs`
/// of a front of order `f`, or `None` where every candidate fails.
///
/// Candidates are tried from `hint` on, then from `k`: the columns before
/// the last accepted pivot failed at the last step, and trying them first
/// again at every step made the search quadratic in the front's order.
fn choose(a: &[f64], f: usize, k: usize, nfs: usize, u: f64, hint: usize) -> Option<Pivot> {
    let hint = hint.clamp(k, nfs);
    for t in (hint..nfs).chain(k..hint) {
        let att = a[t + t * f];
        let gamma = column_max(a, f, k, t, NONE);
        if att != 0.0 && att.abs() >= u * gamma {
            return Some(Pivot::One(t));
        }
        if gamma == 0.0 {
            continue;
        }
        // The partner: the largest fully summed entry of column t.
        let (mut r, mut art) = (NONE, 0.0f64);
        for i in k..nfs {
            if i != t && at(a, f, i, t).abs() > art.abs() {
                r = i;
                art = at(a, f, i, t);
            }
        }
        if r == NONE {
            continue;
        }
        let arr = a[r + r * f];
        let det = att * arr - art * art;
        let (gt, gr) = (column_max(a, f, k, t, r), column_max(a, f, k, r, t));
        if det != 0.0
            && det.is_finite()
            && u * (arr.abs() * gt + art.abs() * gr) <= det.abs()
            && u * (art.abs() * gt + att.abs() * gr) <= det.abs()
        {
            return Some(Pivot::Two(t, r));
        }
    }
    None
}

/// A root front's last resort, where no pivot passes the threshold: the
/// 1×1 pivot with the largest ratio `|a_tt| / γ_t` (the least growth), or
/// where every diagonal is zero any 2×2 block with a non-zero determinant.
/// Growth at a root is then bounded only by that ratio.
fn fallback(a: &[f64], f: usize, k: usize, nfs: usize) -> Option<Pivot> {
    let ratio = |t: usize| a[t + t * f].abs() / column_max(a, f, k, t, NONE).max(f64::MIN_POSITIVE);
    let best = (k..nfs).max_by(|&i, &j| ratio(i).total_cmp(&ratio(j)))?;
    if a[best + best * f] != 0.0 && a[best + best * f].is_finite() {
        return Some(Pivot::One(best));
    }
    for t in k..nfs {
        for r in t + 1..nfs {
            let art = at(a, f, r, t);
            let det = a[t + t * f] * a[r + r * f] - art * art;
            if det != 0.0 && det.is_finite() {
                return Some(Pivot::Two(t, r));
            }
        }
    }
    None
}

/// `aᵀb` over four running sums: one sum's chain of dependent additions
/// held the backward solve to an addition's latency per entry.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut acc = [0.0f64; 4];
    for (x, y) in a4.zip(b4) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// Swaps rows and columns `p < q` of the symmetric front (lower storage).
fn swap(a: &mut [f64], f: usize, rows: &mut [usize], p: usize, q: usize) {
    if p == q {
        return;
    }
    let (p, q) = (p.min(q), p.max(q));
    rows.swap(p, q);
    a.swap(p + p * f, q + q * f);
    for j in 0..p {
        a.swap(p + j * f, q + j * f);
    }
    for i in p + 1..q {
        a.swap(i + p * f, q + i * f);
    }
    for i in q + 1..f {
        a.swap(i + p * f, i + q * f);
    }
}

/// The updates of one front's contribution block, deferred until its
/// pivots are all taken: for each pivot (in order), its column's entries
/// in the block's rows before `L`'s division (`u`) and the multipliers of
/// the block's columns (`s`, each `u_j / d`, or the two of a 2×2 pivot).
/// Each block entry is then updated once, pivot after pivot in a
/// register, instead of read and written back at every pivot; the
/// operations and their order per entry are the right-looking ones, so
/// the factor is the same to the bit.
#[derive(Debug, Clone, Default)]
struct Deferred {
    /// The block's first row in the front.
    from: usize,
    /// Its order `m = f - from`.
    m: usize,
    /// `u` of every pivot, `m` entries each.
    u: Vec<f64>,
    /// `s` of every pivot, `m` entries each.
    s: Vec<f64>,
    /// Whether pivot `p` is the first of a 2×2 pair (the next one its
    /// partner).
    pair: Vec<bool>,
    /// The pivot's column below it before `L`'s division (and its
    /// partner's, for a 2×2 pivot).
    column: Vec<f64>,
    partner: Vec<f64>,
}

impl Deferred {
    fn start(&mut self, from: usize, f: usize) {
        self.from = from;
        self.m = f - from;
        self.u.clear();
        self.s.clear();
        self.pair.clear();
    }

    /// Applies every pivot's update to the block's lower triangle, in
    /// chunks of 8, 4, 2 and 1 rows of a column held in registers (a
    /// column's last rows one at a time took half the update's samples
    /// where they were left to a loop of variable length).
    fn apply(&self, a: &mut [f64], f: usize) {
        let (from, m) = (self.from, self.m);
        if m == 0 || self.pair.is_empty() {
            return;
        }
        for jj in 0..m {
            let col = &mut a[(from + jj) * f + from..(from + jj + 1) * f];
            let mut i = jj;
            while m - i >= 8 {
                self.update::<8>(col, i, jj);
                i += 8;
            }
            if m - i >= 4 {
                self.update::<4>(col, i, jj);
                i += 4;
            }
            if m - i >= 2 {
                self.update::<2>(col, i, jj);
                i += 2;
            }
            if m - i == 1 {
                self.update::<1>(col, i, jj);
            }
        }
    }

    /// Rows `i..i + R` of the block's column `jj` (`col`), updated by
    /// every pivot in order.
    #[inline(always)]
    fn update<const R: usize>(&self, col: &mut [f64], i: usize, jj: usize) {
        let m = self.m;
        let mut acc = [0.0f64; R];
        acc.copy_from_slice(&col[i..i + R]);
        let mut p = 0;
        while p < self.pair.len() {
            if self.pair[p] {
                let (s1, s2) = (self.s[p * m + jj], self.s[(p + 1) * m + jj]);
                if s1 != 0.0 || s2 != 0.0 {
                    let u1 = &self.u[p * m + i..p * m + i + R];
                    let u2 = &self.u[(p + 1) * m + i..(p + 1) * m + i + R];
                    for r in 0..R {
                        acc[r] -= u1[r] * s1 + u2[r] * s2;
                    }
                }
                p += 2;
            } else {
                let sv = self.s[p * m + jj];
                if sv != 0.0 {
                    let u = &self.u[p * m + i..p * m + i + R];
                    for r in 0..R {
                        acc[r] -= u[r] * sv;
                    }
                }
                p += 1;
            }
        }
        col[i..i + R].copy_from_slice(&acc);
    }
}

/// Eliminates the 1×1 pivot at `k`: column `k` becomes `L`'s (`w / d`),
/// then the fully summed columns right of it lose `w wᵀ / d` now and the
/// contribution block later ([`Deferred`]). The multipliers `w_j / d` are
/// `L`'s new entries, all divided in one pass before the update: divided
/// column by column inside it, each division's latency held the next
/// column's update (13 % of the factorisation's samples on the compare
/// after it, the consistent gait at N_t = 512).
fn eliminate_one(a: &mut [f64], f: usize, k: usize, deferred: &mut Deferred) -> f64 {
    let d = a[k + k * f];
    let nfs = deferred.from;
    let (left, right) = a.split_at_mut((k + 1) * f);
    let column = &mut left[k * f..];
    let w = &mut deferred.column;
    w.clear();
    w.extend_from_slice(&column[k + 1..]);
    for x in &mut column[k + 1..] {
        *x /= d;
    }
    for j in k + 1..nfs {
        let s = column[j];
        if s == 0.0 {
            continue;
        }
        let col = &mut right[(j - k - 1) * f..(j - k) * f];
        for (c, &x) in col[j..].iter_mut().zip(&w[j - k - 1..]) {
            *c -= x * s;
        }
    }
    deferred.u.extend_from_slice(&w[nfs - k - 1..]);
    deferred.s.extend_from_slice(&column[nfs..]);
    deferred.pair.push(false);
    d
}

/// Eliminates the 2×2 pivot at `k, k + 1` as [`eliminate_one`] does;
/// returns its `(a, b, c)`.
fn eliminate_two(a: &mut [f64], f: usize, k: usize, deferred: &mut Deferred) -> (f64, f64, f64) {
    let (p, b, c) = (a[k + k * f], a[k + 1 + k * f], a[k + 1 + (k + 1) * f]);
    let det = p * c - b * b;
    let nfs = deferred.from;
    let (left, right) = a.split_at_mut((k + 2) * f);
    let (first, second) = left[k * f..].split_at_mut(f);
    let (w1, w2) = (&mut deferred.column, &mut deferred.partner);
    w1.clear();
    w1.extend_from_slice(&first[k + 2..]);
    w2.clear();
    w2.extend_from_slice(&second[k + 2..]);
    for ((l1, l2), (&x1, &x2)) in first[k + 2..]
        .iter_mut()
        .zip(&mut second[k + 2..])
        .zip(w1.iter().zip(w2.iter()))
    {
        *l1 = (x1 * c - x2 * b) / det;
        *l2 = (x2 * p - x1 * b) / det;
    }
    first[k + 1] = 0.0;
    for j in k + 2..nfs {
        let (s1, s2) = (first[j], second[j]);
        if s1 == 0.0 && s2 == 0.0 {
            continue;
        }
        let col = &mut right[(j - k - 2) * f..(j - k - 1) * f];
        let at = j - k - 2;
        for ((c, &x1), &x2) in col[j..].iter_mut().zip(&w1[at..]).zip(&w2[at..]) {
            *c -= x1 * s1 + x2 * s2;
        }
    }
    let at = nfs - k - 2;
    deferred.u.extend_from_slice(&w1[at..]);
    deferred.u.extend_from_slice(&w2[at..]);
    deferred.s.extend_from_slice(&first[nfs..]);
    deferred.s.extend_from_slice(&second[nfs..]);
    deferred.pair.extend([true, false]);
    (p, b, c)
}

fn count_pivot(inertia: &mut Inertia, lambda: f64) {
    if lambda.abs() < TINY {
        inertia.zero += 1;
    }
    if lambda > 0.0 {
        inertia.positive += 1;
    } else {
        inertia.negative += 1;
    }
}

impl MultifrontalLdl {
    /// One pass of symmetric Ruiz scaling: `scale_j = 1 / √(max_i |a_ij|)`,
    /// and `lower_values` gets `S K S`'s lower triangle. Unscaled, the
    /// pivot tests compared entries of 1e13 (variables pinned to their
    /// bounds) with ones of 1: a dual row paired with such a variable fails
    /// the 2×2 test, and its delays ran up the chain of fronts towards the
    /// root (the consistent gait at N_t = 512: fronts of 150 rows, 120 of
    /// them delayed pivots, and 85.6 s of factorisation; scaled, fronts of
    /// at most 55 rows and 22.4 s). Three passes delayed about as many
    /// pivots as one (1 840 against 1 960 per factorisation at N_t = 256,
    /// 3 360 unscaled) and took longer.
    fn equilibrate(&mut self, values: &[f64]) {
        let n = self.perm.len();
        self.big.fill(0.0);
        self.lower_values.clear();
        self.lower_values
            .extend(self.lower_source.iter().map(|&p| values[p]));
        // The largest entry of each row and column: a column's own in a
        // register, the rows' by comparison (`f64::max`'s NaN test took a
        // tenth of the factorisations' time on the consistent gait at
        // N_t = 512; a NaN is passed over either way, and a maximum does not
        // depend on the order it is taken in).
        let big = &mut self.big;
        for j in 0..n {
            let (from, to) = (self.lower_start[j], self.lower_start[j + 1]);
            let mut column = 0.0f64;
            for (&i, v) in self.lower_rows[from..to]
                .iter()
                .zip(&self.lower_values[from..to])
            {
                let v = v.abs();
                if v > big[i] {
                    big[i] = v;
                }
                if v > column {
                    column = v;
                }
            }
            if column > big[j] {
                big[j] = column;
            }
        }
        for (s, &b) in self.scale.iter_mut().zip(&self.big) {
            *s = if b > 0.0 && b.is_finite() {
                1.0 / b.sqrt()
            } else {
                1.0
            };
        }
        for j in 0..n {
            let sj = self.scale[j];
            let (from, to) = (self.lower_start[j], self.lower_start[j + 1]);
            for (v, &i) in self.lower_values[from..to]
                .iter_mut()
                .zip(&self.lower_rows[from..to])
            {
                *v *= self.scale[i] * sj;
            }
        }
    }

    /// The numeric factorisation of `lower_values`.
    fn factor_values(&mut self) -> Result<Inertia, FactorError> {
        if self.failed {
            // A failed factorisation left its front's rows mapped, blocks on
            // the stack and fronts half written: start clean.
            for w in [&mut self.work, &mut self.side] {
                w.map.fill(NONE);
                w.stack.clear();
            }
            for fr in &mut self.fronts {
                fr.nelim = 0;
                fr.rows.clear();
            }
            self.failed = false;
        }
        let result = self.factor_parts();
        self.failed = result.is_err();
        result
    }

    fn factor_parts(&mut self) -> Result<Inertia, FactorError> {
        let mx = Matrix {
            sn: &self.sn,
            lower_start: &self.lower_start,
            lower_rows: &self.lower_rows,
            lower_values: &self.lower_values,
        };
        let ns = mx.sn.len();
        let mut inertia = Inertia::default();
        self.work.l.clear();
        let Some(Split { a, m, b }) = self.split else {
            let (fronts, cbs) = (&mut self.fronts[..], &mut self.contributions[..]);
            factor_range(&mx, 0..ns, fronts, cbs, 0, &mut self.work, &mut inertia)?;
            return Ok(inertia);
        };
        factor_range(
            &mx,
            0..a,
            &mut self.fronts,
            &mut self.contributions,
            0,
            &mut self.work,
            &mut inertia,
        )?;
        let (fronts, fronts_side) = self.fronts.split_at_mut(m);
        let (cbs, cbs_side) = self.contributions.split_at_mut(m);
        let (work, side) = (&mut self.work, &mut self.side);
        side.l.clear();
        side.stack.clear();
        let mut inertia_side = Inertia::default();
        let mut second =
            || factor_range(&mx, m..b, fronts_side, cbs_side, m, side, &mut inertia_side);
        let (first, second) = if self.threads > 1 {
            std::thread::scope(|scope| {
                let handle = scope.spawn(second);
                let first = factor_range(&mx, a..m, fronts, cbs, 0, work, &mut inertia);
                match handle.join() {
                    Ok(second) => (first, second),
                    Err(panic) => std::panic::resume_unwind(panic),
                }
            })
        } else {
            let first = factor_range(&mx, a..m, fronts, cbs, 0, work, &mut inertia);
            (first, second())
        };
        first?;
        second?;
        inertia.positive += inertia_side.positive;
        inertia.negative += inertia_side.negative;
        inertia.zero += inertia_side.zero;
        // The second part's columns of L and its roots' blocks join the
        // first's, in the order the solves and the parent read them.
        let (l_at, stack_at) = (self.work.l.len(), self.work.stack.len());
        for fr in &mut self.fronts[m..b] {
            fr.l_at += l_at;
            fr.l_end += l_at;
        }
        for &c in &self.sn.children[self.sn.child_start[b]..self.sn.child_start[b + 1]] {
            if c >= m {
                self.contributions[c].offset += stack_at;
            }
        }
        self.work.l.extend_from_slice(&self.side.l);
        self.work.stack.extend_from_slice(&self.side.stack);
        factor_range(
            &mx,
            b..ns,
            &mut self.fronts,
            &mut self.contributions,
            0,
            &mut self.work,
            &mut inertia,
        )?;
        Ok(inertia)
    }
}

/// Factorises the supernodes `range` (whole subtrees, or the rest of the
/// tree above them) into `w`, counting the pivots into `inertia`;
/// `fronts` and `contributions` start at supernode `base`.
fn factor_range(
    mx: &Matrix,
    range: std::ops::Range<usize>,
    fronts: &mut [FrontFactor],
    contributions: &mut [Contribution],
    base: usize,
    w: &mut Work,
    inertia: &mut Inertia,
) -> Result<(), FactorError> {
    let u = THRESHOLD;
    for s in range {
        let nfs = assemble(mx, s, contributions, base, w);
        let f = w.rows.len();
        let root = mx.sn.root[s];
        let (a, rows, deferred) = (&mut w.front, &mut w.rows, &mut w.deferred);
        deferred.start(nfs, f);
        let fr = &mut fronts[s - base];
        fr.d.clear();
        fr.off.clear();
        let (mut k, mut hint) = (0, 0);
        while k < nfs {
            let pivot = match choose(a, f, k, nfs, u, hint) {
                Some(p) => p,
                None if root => match fallback(a, f, k, nfs) {
                    Some(p) => p,
                    None => return Err(FactorError::Singular(rows[k])),
                },
                None => break,
            };
            match pivot {
                Pivot::One(t) => {
                    hint = t + 1;
                    swap(a, f, rows, k, t);
                    let d = eliminate_one(a, f, k, deferred);
                    if !d.is_finite() {
                        return Err(FactorError::Singular(rows[k]));
                    }
                    count_pivot(inertia, d);
                    fr.d.push(d);
                    fr.off.push(0.0);
                    k += 1;
                }
                Pivot::Two(t, r) => {
                    hint = t.max(r) + 1;
                    swap(a, f, rows, k, t);
                    let r = if r == k { t } else { r };
                    swap(a, f, rows, k + 1, r);
                    let (p, b, c) = eliminate_two(a, f, k, deferred);
                    // The eigenvalues' signs from the determinant, the
                    // smaller one as det / larger (no cancellation).
                    let (mean, half) = ((p + c) / 2.0, ((p - c) / 2.0).hypot(b));
                    let large = if mean >= 0.0 {
                        mean + half
                    } else {
                        mean - half
                    };
                    let small = (p * c - b * b) / large;
                    if !(large.is_finite() && small.is_finite()) {
                        return Err(FactorError::Singular(rows[k]));
                    }
                    count_pivot(inertia, large);
                    count_pivot(inertia, small);
                    fr.d.extend([p, c]);
                    fr.off.extend([b, 0.0]);
                    k += 2;
                }
            }
        }
        deferred.apply(a, f);
        for &g in rows.iter() {
            w.map[g] = NONE;
        }
        fr.nelim = k;
        fr.rows.clear();
        fr.rows.extend_from_slice(rows);
        fr.l_at = w.l.len();
        for j in 0..k {
            w.l.extend_from_slice(&a[j * f + j + 1..(j + 1) * f]);
        }
        fr.l_end = w.l.len();
        let cb = &mut contributions[s - base];
        cb.delayed = nfs - k;
        cb.rows.clear();
        cb.offset = w.stack.len();
        if !root {
            let m = f - k;
            cb.rows.extend_from_slice(&rows[k..]);
            let at = cb.offset;
            w.stack.resize(at + m * m, 0.0);
            for b in 0..m {
                let from = k + (k + b) * f;
                w.stack[at + b + b * m..at + (b + 1) * m].copy_from_slice(&a[from + b..from + m]);
            }
        }
    }
    Ok(())
}

impl Factor for MultifrontalLdl {
    fn name(&self) -> &'static str {
        "multifrontal-ldl"
    }

    fn factor(&mut self, values: &[f64]) -> Result<Inertia, FactorError> {
        self.equilibrate(values);
        self.factor_values()
    }

    fn solve(&self, rhs: &mut [f64]) {
        let mut x = self.x.borrow_mut();
        for (k, &i) in self.perm.iter().enumerate() {
            x[k] = rhs[i] * self.scale[k];
        }
        let mut xf = self.gathered.borrow_mut();
        for fr in &self.fronts {
            let f = fr.rows.len();
            if fr.nelim == 0 {
                continue;
            }
            xf.clear();
            xf.extend(fr.rows.iter().map(|&g| x[g]));
            let l = &self.work.l[fr.l_at..fr.l_end];
            let mut at = 0;
            for j in 0..fr.nelim {
                let col = &l[at..at + f - j - 1];
                at += f - j - 1;
                let xj = xf[j];
                if xj == 0.0 {
                    continue;
                }
                for (v, lij) in xf[j + 1..].iter_mut().zip(col) {
                    *v -= lij * xj;
                }
            }
            // The front's pivots are final now (no later front holds
            // them): D⁻¹ while they are gathered, not in a pass of its own
            // over every front's rows.
            let mut j = 0;
            while j < fr.nelim {
                if fr.off[j] != 0.0 {
                    let (p, b, c) = (fr.d[j], fr.off[j], fr.d[j + 1]);
                    let det = p * c - b * b;
                    let (y1, y2) = (xf[j], xf[j + 1]);
                    xf[j] = (c * y1 - b * y2) / det;
                    xf[j + 1] = (p * y2 - b * y1) / det;
                    j += 2;
                } else {
                    xf[j] /= fr.d[j];
                    j += 1;
                }
            }
            for (&g, &v) in fr.rows.iter().zip(xf.iter()) {
                x[g] = v;
            }
        }
        for fr in self.fronts.iter().rev() {
            let f = fr.rows.len();
            if fr.nelim == 0 {
                continue;
            }
            xf.clear();
            xf.extend(fr.rows.iter().map(|&g| x[g]));
            let l = &self.work.l[fr.l_at..fr.l_end];
            let mut at = l.len();
            for j in (0..fr.nelim).rev() {
                at -= f - j - 1;
                xf[j] -= dot(&xf[j + 1..], &l[at..at + f - j - 1]);
            }
            for (&g, &v) in fr.rows[..fr.nelim].iter().zip(xf.iter()) {
                x[g] = v;
            }
        }
        for (k, &i) in self.perm.iter().enumerate() {
            rhs[i] = x[k] * self.scale[k];
        }
    }

    fn factor_nonzeros(&self) -> usize {
        self.work.l.len()
    }

    fn set_threads(&mut self, threads: usize) {
        MultifrontalLdl::set_threads(self, threads);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The right-looking elimination of a 1×1 (`two` false) or 2×2 pivot
    /// at `k` over the whole front, as it was before the contribution
    /// block's updates were deferred.
    fn right_looking(a: &mut [f64], f: usize, k: usize, two: bool) {
        if two {
            let (p, b, c) = (a[k + k * f], a[k + 1 + k * f], a[k + 1 + (k + 1) * f]);
            let det = p * c - b * b;
            for j in k + 2..f {
                let s1 = (a[j + k * f] * c - a[j + (k + 1) * f] * b) / det;
                let s2 = (a[j + (k + 1) * f] * p - a[j + k * f] * b) / det;
                if s1 == 0.0 && s2 == 0.0 {
                    continue;
                }
                for i in j..f {
                    a[i + j * f] -= a[i + k * f] * s1 + a[i + (k + 1) * f] * s2;
                }
            }
            for i in k + 2..f {
                let (w1, w2) = (a[i + k * f], a[i + (k + 1) * f]);
                a[i + k * f] = (w1 * c - w2 * b) / det;
                a[i + (k + 1) * f] = (w2 * p - w1 * b) / det;
            }
            a[k + 1 + k * f] = 0.0;
        } else {
            let d = a[k + k * f];
            for j in k + 1..f {
                let s = a[j + k * f] / d;
                if s == 0.0 {
                    continue;
                }
                for i in j..f {
                    a[i + j * f] -= a[i + k * f] * s;
                }
            }
            for i in k + 1..f {
                a[i + k * f] /= d;
            }
        }
    }

    #[test]
    fn deferred_block_updates_are_the_right_looking_ones_to_the_bit() {
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        // Fronts of every length class of the block's chunks (8, 4, 2, 1
        // rows), pivots 1×1 and 2×2 mixed, some multipliers exactly zero.
        // The pivots taken stop short of the fully summed rows in two
        // fronts (delayed pivots).
        for (f, nfs, taken, twos) in [
            (23, 7, 7, vec![1, 4]),
            (9, 9, 9, vec![0]),
            (31, 12, 12, vec![]),
            (6, 2, 2, vec![0]),
            (27, 10, 6, vec![2]),
            (14, 5, 3, vec![]),
        ] {
            let mut a = vec![0.0; f * f];
            for j in 0..f {
                for i in j..f {
                    a[i + j * f] = if (i + 3 * j) % 7 == 0 { 0.0 } else { next() };
                }
                a[j + j * f] += 4.0;
            }
            let mut expected = a.clone();
            let mut deferred = Deferred::default();
            deferred.start(nfs, f);
            let mut k = 0;
            while k < taken {
                let two = twos.contains(&k) && k + 1 < taken;
                right_looking(&mut expected, f, k, two);
                if two {
                    eliminate_two(&mut a, f, k, &mut deferred);
                    k += 2;
                } else {
                    eliminate_one(&mut a, f, k, &mut deferred);
                    k += 1;
                }
            }
            deferred.apply(&mut a, f);
            for j in 0..f {
                for i in j..f {
                    assert_eq!(
                        a[i + j * f].to_bits(),
                        expected[i + j * f].to_bits(),
                        "front {f}, {nfs} fully summed, {taken} taken: entry ({i}, {j})"
                    );
                }
            }
        }
    }

    #[test]
    fn postorder_lists_children_before_parents() {
        // 0 → 2, 1 → 2, 2 → 4, 3 → 4; 5 alone.
        let none = NONE;
        let order = postorder(&[2, 2, 4, 4, none, none]);
        assert_eq!(order, vec![0, 1, 2, 3, 4, 5]);
        // 0 → 3, 2 → 1: the roots in increasing order, each after its subtree.
        let order = postorder(&[3, none, 1, none]);
        assert_eq!(order, vec![2, 1, 0, 3]);
    }

    #[test]
    fn a_zero_diagonal_takes_a_two_by_two_pivot() {
        // [[0, 1], [1, 0]]: no 1×1 pivot exists; the unpivoted LDLᵀ fails.
        let pattern = Pattern::new(2, &[(1, 0)]).unwrap();
        let mut f = MultifrontalLdl::new(&pattern);
        let inertia = f.factor(&pattern.assemble(&[1.0])).unwrap();
        assert_eq!(
            (inertia.positive, inertia.negative, inertia.zero),
            (1, 1, 0)
        );
        let mut x = [3.0, -2.0];
        f.solve(&mut x);
        assert_eq!(x, [-2.0, 3.0]);
    }

    #[test]
    fn a_small_pivot_is_delayed_or_paired_not_taken() {
        // [[1e-12, 1], [1, 1e-12]]: whichever comes first, a 1×1 pivot of
        // 1e-12 would grow L to 1e12; only the 2×2 block passes.
        let pattern = Pattern::new(2, &[(0, 0), (1, 0), (1, 1)]).unwrap();
        let values = pattern.assemble(&[1e-12, 1.0, 1e-12]);
        let mut f = MultifrontalLdl::new(&pattern);
        let inertia = f.factor(&values).unwrap();
        assert_eq!((inertia.positive, inertia.negative), (1, 1));
        let largest = f.work.l.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(largest <= 1.0 / THRESHOLD, "largest entry of L {largest}");
        let b = [1.0, 2.0];
        let mut x = b;
        f.solve(&mut x);
        let r = [b[0] - 1e-12 * x[0] - x[1], b[1] - x[0] - 1e-12 * x[1]];
        assert!(r[0].abs() < 1e-15 && r[1].abs() < 1e-15, "{r:?}");
    }

    #[test]
    fn relaxed_supernodes_merge_small_chains_only() {
        assert!(relax(2, 0, 3));
        assert!(!relax(2, 1, 4));
        assert!(relax(16, 19, 100));
        assert!(!relax(16, 20, 100));
        assert!(relax(48, 2, 100));
        assert!(!relax(100, 2, 100));
    }
}
