//! How much memory and time a dense SLSQP solve needs, from the sizes NLopt
//! 2.7's `slsqp.c` allocates, so that a problem too big for it is refused
//! with a clear message instead of exhausting memory or running for hours.

/// Seconds per SLSQP iteration per `n² (n + M)` (see [`estimate_split`]),
/// fitted at `n = 1000`, `M = 500` to `examples/scaling.rs` (release build,
/// one thread, Intel Xeon VM): 1.84 s per evaluation.
///
/// Measured seconds per evaluation against this model:
///
/// | n    | M   | measured | model  |
/// |------|-----|----------|--------|
/// | 200  | 100 | 0.0043   | 0.0144 |
/// | 400  | 200 | 0.059    | 0.115  |
/// | 800  | 400 | 0.62     | 0.92   |
/// | 1000 | 500 | 1.84     | 1.80   |
/// | 1400 | 700 | 12.7     | 4.9    |
///
/// The model overestimates small problems and underestimates beyond
/// ~1000 variables, where the dense work arrays (≥ 60 MiB, accessed with
/// large strides by the Fortran-derived code) stop fitting in cache.
pub const SECONDS_PER_CUBIC_UNIT: f64 = 1.2e-9;

/// The largest memory estimate a solve may have before it is refused
/// (2 GiB: about 6 000 free variables with half as many equality rows, far
/// beyond [`crate::MAX_VARS`]; such a solve would take hours per iteration).
pub const MAX_BYTES: f64 = 2.0 * 1024.0 * 1024.0 * 1024.0;

/// The work-array lengths of NLopt's `slsqp.c` for `n` variables, `meq`
/// equality rows and `mineq` inequality rows, in `(doubles, ints)`.
///
/// `nlopt_slsqp` allocates one block of
/// `max(M, 1)(n+1) + M + (n+1) + 2n + max_cdim·n + LEN_W` doubles and
/// `LEN_JW` ints, where `M = meq + mineq`, `max_cdim = max(meq, mineq)` (the
/// gradient buffer of the larger m-constraint), and with `N1 = n + 1`,
/// `MINEQ = M − meq + 2 N1`:
///
/// ```text
/// LEN_W  = (3 N1 + M)(N1 + 1) + (N1 − meq + 1)(MINEQ + 2) + 2 MINEQ
///        + (N1 + MINEQ)(N1 − meq) + 2 meq + N1 + (n + 1) n / 2 + 2 M + 3 n + 3 N1 + 1
/// LEN_JW = MINEQ
/// ```
pub fn work_lengths(n: usize, meq: usize, mineq: usize) -> (u128, u128) {
    let (n, meq, mineq) = (n as u128, meq as u128, mineq as u128);
    let m = meq + mineq;
    let n1 = n + 1;
    let mineq_w = m - meq + 2 * n1;
    let free = n1.saturating_sub(meq);
    let len_w = (3 * n1 + m) * (n1 + 1)
        + (free + 1) * (mineq_w + 2)
        + 2 * mineq_w
        + (n1 + mineq_w) * free
        + 2 * meq
        + n1
        + (n + 1) * n / 2
        + 2 * m
        + 3 * n
        + 3 * n1
        + 1;
    let doubles = m.max(1) * (n + 1) + m + (n + 1) + 2 * n + meq.max(mineq) * n + len_w;
    (doubles, mineq_w)
}

/// Bytes and rough seconds per iteration of an SLSQP solve with `n`
/// variables (after fixed ones are eliminated), `meq` equality rows and
/// `mineq` inequality rows (two-sided rows counted twice).
///
/// Bytes: NLopt's work block ([`work_lengths`]: 8 per double, 4 per int)
/// plus this backend's own dense buffers (the gradient of `f` and the row
/// values, `O(n + m)`); the sparse Jacobian values (`O(nnz)`) are not counted.
/// Seconds: `SECONDS_PER_CUBIC_UNIT · n² (n + M)`, the cost of SLSQP's dense
/// least-squares subproblem (Householder reductions of `n`-column matrices
/// with `n + M` rows), fitted to measurements; treat it as an order of
/// magnitude.
pub fn estimate_split(n: usize, meq: usize, mineq: usize) -> (f64, f64) {
    let (doubles, ints) = work_lengths(n, meq, mineq);
    let own = 3 * (n as u128 + meq as u128 + mineq as u128);
    let bytes = 8.0 * (doubles + own) as f64 + 4.0 * ints as f64;
    let (nf, mf) = (n as f64, (meq + mineq) as f64);
    (bytes, SECONDS_PER_CUBIC_UNIT * nf * nf * (nf + mf))
}

/// Bytes and rough seconds per iteration of an SLSQP solve with `n`
/// variables and `m` constraint rows, taking the worst split of the rows
/// (all inequalities, which need the most memory): see [`estimate_split`]
/// for the formula. The backend refuses a problem whose own estimate (with
/// its real split) exceeds [`MAX_BYTES`] or overflows SLSQP's 32-bit work
/// lengths.
pub fn estimate(n: usize, m: usize) -> (f64, f64) {
    estimate_split(n, 0, m)
}

/// Why a problem is too big for SLSQP, if it is.
pub(crate) fn refuse(n: usize, meq: usize, mineq: usize) -> Option<String> {
    let (doubles, ints) = work_lengths(n, meq, mineq);
    let (bytes, seconds) = estimate_split(n, meq, mineq);
    let advice = "use a sparse backend (ipopt or sqp) for a problem this size";
    if doubles > i32::MAX as u128 || ints > i32::MAX as u128 {
        return Some(format!(
            "{n} free variables with {meq} equality and {mineq} inequality rows need a work array of \
             {doubles} doubles, beyond the 32-bit lengths of NLopt's SLSQP; {advice}"
        ));
    }
    if bytes > MAX_BYTES {
        return Some(format!(
            "{n} free variables with {meq} equality and {mineq} inequality rows need about {:.1} GiB \
             of dense work arrays (limit {:.0} GiB) and roughly {seconds:.0} s per iteration; {advice}",
            bytes / (1u64 << 30) as f64,
            MAX_BYTES / (1u64 << 30) as f64
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_work_length_is_nlopts_formula() {
        // LEN_W for n = 2, meq = 1, mineq = 1 worked by hand:
        // N1 = 3, M = 2, MINEQ = 7:
        // 11·4 + 3·9 + 14 + 10·2 + 2 + 3 + 3 + 4 + 6 + 9 + 1 = 133.
        let (doubles, ints) = work_lengths(2, 1, 1);
        assert_eq!(ints, 7);
        // plus max(M,1)(n+1) + M + (n+1) + 2n + max_cdim·n = 6 + 2 + 3 + 4 + 2 = 17.
        assert_eq!(doubles, 150);
    }

    #[test]
    fn estimates_grow_as_expected_and_big_problems_are_refused() {
        let (b1, t1) = estimate(1000, 500);
        let (b2, t2) = estimate(2000, 1000);
        assert!(
            (3.5..4.5).contains(&(b2 / b1)),
            "memory is O(n²): {}",
            b2 / b1
        );
        assert!(
            (7.5..8.5).contains(&(t2 / t1)),
            "time is O(n³): {}",
            t2 / t1
        );
        assert!(
            estimate_split(1000, 500, 0).0 < b1,
            "inequalities cost more"
        );
        assert!(refuse(2000, 1000, 0).is_none());
        let msg = refuse(40_000, 20_000, 0).unwrap();
        assert!(msg.contains("GiB") || msg.contains("32-bit"), "{msg}");
        assert!(refuse(1_000_000, 0, 0).unwrap().contains("32-bit"));
    }
}
