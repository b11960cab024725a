//! Every compiled implementation on the same systems: quasi-definite KKT
//! matrices of random banded structure, checked against dense Gaussian
//! elimination, their inertia against the block sizes, and refinement.
#![allow(clippy::needless_range_loop)]

use sparse::{Factor, Kind, Pattern, Refinement};

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// `[H  Aᵀ; A  −D]` with `H` banded positive definite (n × n), `A` banded
/// (m × n), `D = d I`; triplets (lower triangle) and values.
fn kkt(n: usize, m: usize, d: f64, seed: u64) -> (Vec<(usize, usize)>, Vec<f64>) {
    let mut rng = Lcg(seed);
    let (mut t, mut v) = (Vec::new(), Vec::new());
    for i in 0..n {
        t.push((i, i));
        v.push(6.0 + rng.next());
        for j in i.saturating_sub(2)..i {
            t.push((i, j));
            v.push(rng.next());
        }
    }
    for r in 0..m {
        let centre = r * n / m.max(1);
        for j in centre.saturating_sub(1)..(centre + 3).min(n) {
            t.push((n + r, j));
            v.push(1.0 + rng.next());
        }
        t.push((n + r, n + r));
        v.push(-d);
    }
    (t, v)
}

fn dense(n: usize, t: &[(usize, usize)], v: &[f64]) -> Vec<Vec<f64>> {
    let mut a = vec![vec![0.0; n]; n];
    for (&(r, c), &x) in t.iter().zip(v) {
        a[r][c] += x;
        if r != c {
            a[c][r] += x;
        }
    }
    a
}

fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap();
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..n {
            let f = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

#[test]
fn every_implementation_solves_quasi_definite_systems() {
    for kind in Kind::available() {
        for (n, m, seed) in [(1, 0, 1), (5, 2, 2), (40, 17, 3), (120, 60, 4)] {
            let (t, v) = kkt(n, m, 1e-3, seed);
            let pattern = Pattern::new(n + m, &t).unwrap();
            let values = pattern.assemble(&v);
            let mut f = kind.factor(&pattern).unwrap();
            let inertia = f.factor(&values).unwrap();
            assert_eq!(
                (inertia.positive, inertia.negative),
                (n, m),
                "{kind:?} n={n} m={m}"
            );
            let mut rng = Lcg(seed + 100);
            let b: Vec<f64> = (0..n + m).map(|_| rng.next()).collect();
            let expected = dense_solve(dense(n + m, &t, &v), b.clone());
            let mut x = b.clone();
            f.solve(&mut x);
            let err = max_difference(&x, &expected);
            assert!(err < 1e-10, "{kind:?} n={n} m={m}: error {err}");
            assert!(f.factor_nonzeros() >= t.len() - (n + m), "{kind:?}");
        }
    }
}

#[test]
fn inertia_counts_negative_curvature() {
    // H = diag(2, -1, 3): with no constraints the inertia is (2, 1).
    for kind in Kind::available() {
        let pattern = Pattern::new(3, &[(0, 0), (1, 1), (2, 2), (2, 0)]).unwrap();
        let mut f = kind.factor(&pattern).unwrap();
        let inertia = f.factor(&pattern.assemble(&[2.0, -1.0, 3.0, 0.5])).unwrap();
        assert_eq!((inertia.positive, inertia.negative), (2, 1), "{kind:?}");
    }
}

#[test]
fn a_zero_pivot_is_an_error() {
    for kind in Kind::available() {
        let pattern = Pattern::new(2, &[(0, 0), (1, 1)]).unwrap();
        let mut f = kind.factor(&pattern).unwrap();
        assert!(
            f.factor(&pattern.assemble(&[1.0, 0.0])).is_err(),
            "{kind:?}"
        );
    }
}

#[test]
fn implementations_agree_on_the_same_system() {
    let kinds = Kind::available();
    let (t, v) = kkt(200, 90, 1e-8, 9);
    let pattern = Pattern::new(290, &t).unwrap();
    let values = pattern.assemble(&v);
    let b: Vec<f64> = (0..290).map(|i| (i as f64).sin()).collect();
    let solutions: Vec<Vec<f64>> = kinds
        .iter()
        .map(|k| {
            let mut f: Box<dyn Factor> = k.factor(&pattern).unwrap();
            f.factor(&values).unwrap();
            let mut x = vec![0.0; 290];
            let res = Refinement::default().refine(&pattern, &values, f.as_ref(), &b, &mut x, 5);
            assert!(res < 1e-9, "{k:?}: residual {res}");
            x
        })
        .collect();
    for s in &solutions[1..] {
        let diff = max_difference(s, &solutions[0]);
        assert!(diff < 1e-8, "implementations differ by {diff}");
    }
}

#[test]
fn refinement_meets_the_constraint_rows_beside_huge_pinned_terms() {
    // An interior-point KKT system: variable 0 pinned (σ = 1e12) with a
    // dual residual of 1e10, variable 1 free, one row x0 + x1 = 1, factorised
    // with a dual regularisation of 1e-8. The pinned row's round-off (1e-6)
    // dominates the residual's max norm from the first solve, so refinement
    // judged by that norm stops and leaves the regularisation's 1e-8 in the
    // constraint row; judged by the componentwise backward error it goes on.
    let pattern = Pattern::new(3, &[(0, 0), (1, 1), (2, 0), (2, 1), (2, 2)]).unwrap();
    let exact = pattern.assemble(&[1e12, 1.0, 1.0, 1.0, 0.0]);
    let regularised = pattern.assemble(&[1e12, 1.0, 1.0, 1.0, -1e-8]);
    let b = [1e10, 0.0, 1.0];
    for kind in Kind::available() {
        let mut f = kind.factor(&pattern).unwrap();
        f.factor(&regularised).unwrap();
        let mut x = [0.0; 3];
        Refinement::default().refine(&pattern, &exact, f.as_ref(), &b, &mut x, 10);
        let row = (b[2] - x[0] - x[1]).abs();
        assert!(
            row < 1e-14,
            "{kind:?}: constraint row residual {row:e}, x = {x:?}"
        );
    }
}

/// `[I  Aᵀ; A  0]` with `A = [1 1; 1 1 + ε]`, exact and with a dual
/// regularisation of 1e-8.
fn dependent_rows(eps: f64) -> (Pattern, Vec<f64>, Vec<f64>) {
    let t = [
        (0, 0),
        (1, 1),
        (2, 0),
        (2, 1),
        (3, 0),
        (3, 1),
        (2, 2),
        (3, 3),
    ];
    let pattern = Pattern::new(4, &t).unwrap();
    let exact = pattern.assemble(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0 + eps, 0.0, 0.0]);
    let regularised = pattern.assemble(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0 + eps, -1e-8, -1e-8]);
    (pattern, exact, regularised)
}

fn max_residual(pattern: &Pattern, values: &[f64], x: &[f64], b: &[f64]) -> f64 {
    let mut r = b.to_vec();
    pattern.mul_sub(values, x, &mut r);
    r.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

#[test]
fn refinement_recovers_nearly_dependent_rows_that_the_regularisation_hides() {
    // A's rows dependent but for 4.5e-5: the Schur complement A Aᵀ has an
    // eigenvalue s of about 1e-9, under the regularisation δ = 1e-8. Along
    // that near-null direction stationary refinement removes a fraction
    // s / (s + δ) ≈ 0.09 of the residual per step, so ten steps leave most
    // of it; GMRES removes it in one step. The right-hand side is
    // consistent: K x* for a known x*.
    let (pattern, exact, regularised) = dependent_rows(4.5e-5);
    let x_star = [0.3, -0.2, 0.7, 0.4];
    let mut b = vec![0.0; 4];
    pattern.mul_sub(&exact, &x_star, &mut b);
    b.iter_mut().for_each(|v| *v = -*v);
    for kind in Kind::available() {
        let mut f = kind.factor(&pattern).unwrap();
        f.factor(&regularised).unwrap();
        let mut refinement = sparse::Refinement::default();
        let mut x = [0.0; 4];
        refinement.refine(&pattern, &exact, f.as_ref(), &b, &mut x, 10);
        // Ten steps of stationary refinement, for comparison.
        let mut stationary = b.clone();
        f.solve(&mut stationary);
        for _ in 0..10 {
            let mut r = b.clone();
            pattern.mul_sub(&exact, &stationary, &mut r);
            f.solve(&mut r);
            stationary.iter_mut().zip(&r).for_each(|(x, d)| *x += d);
        }
        let before = max_residual(&pattern, &exact, &stationary, &b);
        assert!(
            before > 1e-12,
            "{kind:?}: stationary refinement suffices here ({before:e})"
        );
        let error = refinement.backward_error();
        assert!(
            error < 1e-13,
            "{kind:?}: backward error {error:e}, x = {x:?}"
        );
        let after = max_residual(&pattern, &exact, &x, &b);
        assert!(
            after < 1e-13,
            "{kind:?}: residual {after:e} (stationary {before:e})"
        );
    }
}

#[test]
fn refinement_stops_at_its_target() {
    // Rows dependent but for 1e-6: the unrefined solution's backward error
    // is above 1e-9, refinement to 1e-9 meets that target, and without
    // steps nothing is refined.
    let (pattern, exact, regularised) = dependent_rows(1e-6);
    let b = [1.0, -1.0, 0.5, 0.5 + 1e-7];
    for kind in Kind::available() {
        let mut f = kind.factor(&pattern).unwrap();
        f.factor(&regularised).unwrap();
        let mut refinement = sparse::Refinement::new(1e-9);
        let mut x = [0.0; 4];
        refinement.refine(&pattern, &exact, f.as_ref(), &b, &mut x, 0);
        let unrefined = refinement.backward_error();
        assert!(
            unrefined > 1e-9,
            "{kind:?}: the unrefined solution meets the target ({unrefined:e})"
        );
        refinement.refine(&pattern, &exact, f.as_ref(), &b, &mut x, 10);
        let error = refinement.backward_error();
        assert!(error <= 1e-9, "{kind:?}: backward error {error:e}");
    }
}

/// The componentwise backward error `max_i |b − K x|_i / (|K| |x| + |b|)_i`
/// of `x` for the matrix with these values (pattern order).
fn backward_error(pattern: &Pattern, values: &[f64], x: &[f64], b: &[f64]) -> f64 {
    let (mut r, mut scale) = (vec![0.0; b.len()], vec![0.0; b.len()]);
    pattern.residual_and_scale(values, x, b, &mut r, &mut scale);
    r.iter()
        .zip(&scale)
        .map(|(r, s)| if *s > 0.0 { r.abs() / s } else { 0.0 })
        .fold(0.0, f64::max)
}

/// `max_i |a_i − b_i|`.
fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_pivoting_factorisation_solves_saddle_points_with_a_zero_block() {
    // [H Aᵀ; A 0]: every dual pivot is zero until a primal neighbour is
    // eliminated. The unpivoted LDLᵀ needs D > 0 here.
    for (n, m, seed) in [(5, 2, 2), (40, 17, 3), (2000, 900, 5)] {
        let (t, v) = kkt(n, m, 0.0, seed);
        let pattern = Pattern::new(n + m, &t).unwrap();
        let values = pattern.assemble(&v);
        let mut f = sparse::MultifrontalLdl::new(&pattern);
        // Below 4 096 rows the order is AMD's, in one piece.
        assert_eq!(f.split(), None);
        let inertia = f.factor(&values).unwrap();
        assert_eq!(
            (inertia.positive, inertia.negative, inertia.zero),
            (n, m, 0),
            "n={n}"
        );
        let mut rng = Lcg(seed + 7);
        let b: Vec<f64> = (0..n + m).map(|_| rng.next()).collect();
        let mut x = b.clone();
        f.solve(&mut x);
        let error = backward_error(&pattern, &values, &x, &b);
        assert!(error < 1e-12, "n={n}: backward error {error}");
        if n < 100 {
            let expected = dense_solve(dense(n + m, &t, &v), b.clone());
            let err = max_difference(&x, &expected);
            assert!(err < 1e-10, "n={n}: error {err}");
        }
    }
}

#[test]
fn the_pivoting_factorisation_keeps_its_accuracy_where_pivots_would_grow() {
    // A tridiagonal matrix with diagonal entries of 1e-9 beside off-diagonal
    // ones near 1: whatever the order, every leading pivot is tiny, and the
    // unpivoted LDLᵀ's multipliers grow to 1e9 (its backward error was
    // 4.7e-8, the pivoting one's 1.8e-16). Pivoting takes 2×2 blocks.
    let n = 60;
    let mut rng = Lcg(17);
    let (mut t, mut v) = (Vec::new(), Vec::new());
    for i in 0..n {
        t.push((i, i));
        v.push(if i % 2 == 0 { 1e-9 } else { -1e-9 });
        if i > 0 {
            t.push((i, i - 1));
            v.push(1.0 + 0.5 * rng.next());
        }
    }
    let pattern = Pattern::new(n, &t).unwrap();
    let values = pattern.assemble(&v);
    let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos()).collect();
    let solve = |mut f: Box<dyn Factor>| {
        f.factor(&values).unwrap();
        let mut x = b.clone();
        f.solve(&mut x);
        backward_error(&pattern, &values, &x, &b)
    };
    let pivoted = solve(Kind::Multifrontal.factor(&pattern).unwrap());
    let unpivoted = solve(Kind::Native.factor(&pattern).unwrap());
    assert!(pivoted < 1e-14, "pivoted: backward error {pivoted}");
    assert!(
        unpivoted > 1e3 * pivoted,
        "unpivoted: backward error {unpivoted}"
    );
}

/// A tridiagonal H of order `n` (diagonal 4, off-diagonal −1) and a row
/// `x_{3r} = b_r` for each `r < n / 3` with dual diagonal `dual`: the
/// lower triangle's triplets and their values.
fn every_third_fixed(n: usize, dual: f64) -> (Vec<(usize, usize)>, Vec<f64>) {
    let (mut t, mut v) = (Vec::new(), Vec::new());
    for i in 0..n {
        t.push((i, i));
        v.push(4.0);
        if i > 0 {
            t.push((i, i - 1));
            v.push(-1.0);
        }
    }
    for r in 0..n / 3 {
        t.push((n + r, 3 * r));
        v.push(1.0);
        t.push((n + r, n + r));
        v.push(dual);
    }
    (t, v)
}

#[test]
fn a_front_delays_a_pivot_it_cannot_take_to_its_parent() {
    // H tridiagonal, and every third variable fixed by a row of its own
    // (x_i = b_i): the dual rows have degree 1, so AMD eliminates them
    // first, each alone in a leaf front. With a dual diagonal of -10 each
    // leaf takes its 1×1 pivot; with a zero one it must delay it to the
    // parent, which holds the primal neighbour.
    let (n, m) = (300, 100);
    let (t, mut v) = every_third_fixed(n, -10.0);
    let pattern = Pattern::new(n + m, &t).unwrap();
    let mut f = sparse::MultifrontalLdl::unmerged(&pattern);
    f.factor(&pattern.assemble(&v)).unwrap();
    assert_eq!(f.delayed(), 0);
    for (k, &(i, j)) in t.iter().enumerate() {
        if i == j && i >= n {
            v[k] = 0.0;
        }
    }
    let values = pattern.assemble(&v);
    let inertia = f.factor(&values).unwrap();
    assert_eq!(
        (inertia.positive, inertia.negative, inertia.zero),
        (n, m, 0)
    );
    assert!(f.delayed() >= m / 2, "{} pivots delayed", f.delayed());
    let b: Vec<f64> = (0..n + m).map(|i| (i as f64).sin()).collect();
    let mut x = b.clone();
    f.solve(&mut x);
    let error = backward_error(&pattern, &values, &x, &b);
    assert!(error < 1e-14, "backward error {error}");
}

#[test]
fn merged_supernodes_keep_a_dual_row_with_its_primal_neighbour() {
    // The matrix of the last test: each zero-diagonal row's leaf front is
    // merged into the front of its primal neighbour, so its pivot is not
    // delayed, and the solution is as accurate.
    let (n, m) = (300, 100);
    let (t, v) = every_third_fixed(n, 0.0);
    let pattern = Pattern::new(n + m, &t).unwrap();
    let values = pattern.assemble(&v);
    let mut unmerged = sparse::MultifrontalLdl::unmerged(&pattern);
    let mut merged = sparse::MultifrontalLdl::new(&pattern);
    unmerged.factor(&values).unwrap();
    let inertia = merged.factor(&values).unwrap();
    assert_eq!(
        (inertia.positive, inertia.negative, inertia.zero),
        (n, m, 0)
    );
    assert!(
        2 * merged.supernodes() < unmerged.supernodes(),
        "{} supernodes merged from {}",
        merged.supernodes(),
        unmerged.supernodes()
    );
    assert!(
        merged.delayed() == 0 && unmerged.delayed() >= m / 2,
        "{} pivots delayed, {} unmerged",
        merged.delayed(),
        unmerged.delayed()
    );
    let b: Vec<f64> = (0..n + m).map(|i| (i as f64).cos()).collect();
    let mut x = b.clone();
    merged.solve(&mut x);
    let error = backward_error(&pattern, &values, &x, &b);
    assert!(error < 1e-14, "backward error {error}");
}

#[test]
fn a_singular_matrix_is_an_error_for_the_pivoting_factorisation() {
    // [[1, 1, 0], [1, 1, 0], [0, 0, 0]]: rank 1.
    let pattern = Pattern::new(3, &[(0, 0), (1, 0), (1, 1), (2, 2)]).unwrap();
    let mut f = sparse::MultifrontalLdl::new(&pattern);
    assert!(f.factor(&pattern.assemble(&[1.0, 1.0, 1.0, 0.0])).is_err());
    // The same pattern with a regular matrix works.
    let inertia = f.factor(&pattern.assemble(&[1.0, 2.0, 1.0, -3.0])).unwrap();
    assert_eq!((inertia.positive, inertia.negative), (1, 2));
}

#[test]
fn a_large_grid_is_factorised_in_two_subtrees_with_the_same_result_in_one_thread_or_two() {
    // Chains of at least 4 096 rows are dissected and split: two subtrees
    // factorised and solved side by side. The arithmetic is the same in
    // one thread as in two, to the bit; a failed factorisation leaves the
    // next one as if it had not happened.
    // The unpivoted LDLᵀ factorises the first (and its solution is
    // compared), not the second: its zero dual pivots come first there.
    for (t, v, n, m, unpivoted) in [
        {
            let (t, v) = kkt(4000, 1800, 0.0, 11);
            (t, v, 4000, 1800, true)
        },
        {
            let (t, v) = every_third_fixed(4500, 0.0);
            (t, v, 4500, 1500, false)
        },
    ] {
        let pattern = Pattern::new(n + m, &t).unwrap();
        let values = pattern.assemble(&v);
        let b: Vec<f64> = (0..n + m).map(|i| (0.37 * i as f64).sin()).collect();
        let mut solutions = Vec::new();
        for threads in [1, 2] {
            let mut f = sparse::MultifrontalLdl::new(&pattern);
            f.set_threads(threads);
            assert_eq!(f.split(), Some(threads), "n={n}");
            let inertia = f.factor(&values).unwrap();
            assert_eq!(
                (inertia.positive, inertia.negative, inertia.zero),
                (n, m, 0),
                "n={n}"
            );
            let mut x = b.clone();
            f.solve(&mut x);
            let error = backward_error(&pattern, &values, &x, &b);
            assert!(
                error < 1e-13,
                "n={n}, {threads} threads: backward error {error}"
            );
            // A singular matrix (one dual row and column zero: it fails
            // at the root) and matrices with an infinite pivot at either
            // end of the grid (they fail inside one of the two parts)
            // fail; the next factorisation is the first one's again.
            let mut bad = Vec::new();
            let mut singular = v.clone();
            for (k, &(i, j)) in t.iter().enumerate() {
                if i == n + m / 2 || j == n + m / 2 {
                    singular[k] = 0.0;
                }
            }
            bad.push(singular);
            for at in [3, n - 3] {
                let mut infinite = v.clone();
                let k = t.iter().position(|&e| e == (at, at)).unwrap();
                infinite[k] = f64::INFINITY;
                bad.push(infinite);
            }
            for values_bad in &bad {
                assert!(f.factor(&pattern.assemble(values_bad)).is_err());
                f.factor(&values).unwrap();
                let mut again = b.clone();
                f.solve(&mut again);
                assert_eq!(x, again, "n={n}, {threads} threads");
            }
            solutions.push((x, f.delayed()));
        }
        assert_eq!(solutions[0], solutions[1], "n={n}");
        let mut native = Kind::Native.factor(&pattern).unwrap();
        assert_eq!(native.factor(&values).is_ok(), unpivoted, "n={n}");
        if unpivoted {
            let mut y = b.clone();
            native.solve(&mut y);
            let diff = max_difference(&solutions[0].0, &y);
            assert!(diff < 1e-8, "n={n}: {diff} from the unpivoted LDLᵀ");
        }
    }
}
