//! The QP subproblem solved by Clarabel (a conic interior-point solver in
//! pure Rust, with equilibration, regularisation and iterative refinement),
//! the alternative to our own interior-point QP ([`crate::qp`]); native
//! option `qp_solver`. Same problem, same result type.
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  A x + s = b, s ∈ K`. The QP maps
//! onto it with `x = d` (plus `e⁺, e⁻ ≥ 0` per row in elastic mode), zero-cone
//! rows for the equalities and the fixed variables, non-negative rows for
//! each finite row or variable bound.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
};

use crate::kkt::Kkt;
use crate::qp::{QpProblem, QpResult};

/// Columns from `(row, col, value)` triplets (rows sorted within a column).
fn csc(rows: usize, cols: usize, mut t: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    t.sort_unstable_by_key(|&(r, c, _)| (c, r));
    let mut colptr = vec![0usize; cols + 1];
    for &(_, c, _) in &t {
        colptr[c + 1] += 1;
    }
    for c in 0..cols {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(
        rows,
        cols,
        colptr,
        t.iter().map(|e| e.0).collect(),
        t.iter().map(|e| e.2).collect(),
    )
}

enum Row {
    Equality(usize),
    Fixed,
    Upper(usize),
    Lower(usize),
    BoundUp(usize),
    BoundLo(usize),
    Elastic,
}

pub(crate) fn solve(kkt: &Kkt, qp: &QpProblem, tol: f64, max_iter: usize) -> QpResult {
    let (n, m) = (kkt.n, kkt.m);
    let ((colptr, rowval, nzval), jac) = kkt.split_base();
    let elastic = qp.elastic;
    let nx = if elastic.is_some() { n + 2 * m } else { n };
    let ep = |i: usize| n + i;
    let en = |i: usize| n + m + i;
    let mut p_colptr = colptr.clone();
    p_colptr.resize(nx + 1, *colptr.last().unwrap_or(&0));
    let p = CscMatrix::new(nx, nx, p_colptr, rowval, nzval);

    // The augmented gradient (see Kkt::augmented_gradient).
    let mut q = vec![0.0; nx];
    q[..n].copy_from_slice(&kkt.augmented_gradient(qp.grad, qp.c, qp.r_lo, qp.r_up));
    let equality = |i: usize| qp.r_lo[i] == qp.r_up[i];
    if let Some(nu) = elastic {
        q[n..].fill(nu);
    }
    let mut by_row: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m];
    for &(i, j, v) in &jac {
        by_row[i].push((j, v));
    }

    let mut t: Vec<(usize, usize, f64)> = Vec::new();
    let mut b: Vec<f64> = Vec::new();
    let mut kinds: Vec<Row> = Vec::new();
    let mut push =
        |t: &mut Vec<(usize, usize, f64)>, entries: &[(usize, f64)], rhs: f64, kind: Row| {
            let r = b.len();
            for &(j, v) in entries {
                t.push((r, j, v));
            }
            b.push(rhs);
            kinds.push(kind);
        };
    let zero_rows =
        (0..m).filter(|&i| equality(i)).count() + (0..n).filter(|&j| kkt.is_fixed(j)).count();
    for i in (0..m).filter(|&i| equality(i)) {
        let mut e = by_row[i].clone();
        if elastic.is_some() {
            e.extend([(ep(i), -1.0), (en(i), 1.0)]);
        }
        push(&mut t, &e, qp.r_lo[i] - qp.c[i], Row::Equality(i));
    }
    for j in (0..n).filter(|&j| kkt.is_fixed(j)) {
        push(&mut t, &[(j, 1.0)], 0.0, Row::Fixed);
    }
    for i in (0..m).filter(|&i| !equality(i)) {
        if qp.r_up[i].is_finite() {
            let mut e = by_row[i].clone();
            if elastic.is_some() {
                e.push((ep(i), -1.0));
            }
            push(&mut t, &e, qp.r_up[i] - qp.c[i], Row::Upper(i));
        }
        if qp.r_lo[i].is_finite() {
            let mut e: Vec<(usize, f64)> = by_row[i].iter().map(|&(j, v)| (j, -v)).collect();
            if elastic.is_some() {
                e.push((en(i), -1.0));
            }
            push(&mut t, &e, qp.c[i] - qp.r_lo[i], Row::Lower(i));
        }
    }
    for j in (0..n).filter(|&j| !kkt.is_fixed(j)) {
        if qp.d_up[j].is_finite() {
            push(&mut t, &[(j, 1.0)], qp.d_up[j], Row::BoundUp(j));
        }
        if qp.d_lo[j].is_finite() {
            push(&mut t, &[(j, -1.0)], -qp.d_lo[j], Row::BoundLo(j));
        }
    }
    if elastic.is_some() {
        for k in n..nx {
            push(&mut t, &[(k, -1.0)], 0.0, Row::Elastic);
        }
    }
    let rows = b.len();
    let a = csc(rows, nx, t);
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    if zero_rows > 0 {
        cones.push(ZeroConeT(zero_rows));
    }
    if rows > zero_rows {
        cones.push(NonnegativeConeT(rows - zero_rows));
    }
    let tol = tol.clamp(1e-12, 1e-6);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(max_iter as u32)
        .tol_feas(tol)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .build()
        .expect("valid Clarabel settings");
    let fail = |why: String| QpResult {
        d: vec![0.0; n],
        lambda: vec![0.0; m],
        z_lo: vec![0.0; n],
        z_up: vec![0.0; n],
        jd: vec![0.0; m],
        iterations: 0,
        residuals: [f64::NAN; 3],
        failure: Some(why),
        trace: Vec::new(),
    };
    let mut solver = match DefaultSolver::new(&p, &q, &a, &b, &cones, settings) {
        Ok(s) => s,
        Err(e) => return fail(format!("Clarabel setup failed: {e:?}")),
    };
    solver.solve();
    let sol = &solver.solution;
    let iterations = sol.iterations as usize;
    if !matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        let mut r = fail(format!("Clarabel: {:?}", sol.status));
        r.iterations = iterations;
        return r;
    }
    let d: Vec<f64> = sol.x[..n].to_vec();
    let (mut lambda, mut z_lo, mut z_up) = (vec![0.0; m], vec![0.0; n], vec![0.0; n]);
    for (r, kind) in kinds.iter().enumerate() {
        let z = sol.z[r];
        match *kind {
            Row::Equality(i) => lambda[i] = z,
            Row::Upper(i) => lambda[i] += z,
            Row::Lower(i) => lambda[i] -= z,
            Row::BoundUp(j) => z_up[j] = z,
            Row::BoundLo(j) => z_lo[j] = z,
            Row::Fixed | Row::Elastic => {}
        }
    }
    let mut jd = vec![0.0; m];
    for &(i, j, v) in &jac {
        jd[i] += v * d[j];
    }
    kkt.plain_multipliers(&jd, qp.c, qp.r_lo, qp.r_up, &mut lambda);
    QpResult {
        d,
        lambda,
        z_lo,
        z_up,
        jd,
        iterations,
        residuals: [f64::NAN; 3],
        failure: None,
        trace: Vec::new(),
    }
}
