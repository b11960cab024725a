//! Plain-text tables: one line per solve, the thesis' comparison table of
//! cost terms, and the colinearity table of the movements (Eq. 3.4).

use crate::run::Run;
use serde::Serialize;
use std::fmt::Write;

/// The header of [`solve_line`].
pub fn solve_header() -> String {
    format!(
        "{:<20} {:<13} {:<4} {:<7} {:<16} {:>5} {:>9} {:>9} {:>9} {:>9} {:>13} {:>9} {:>6} {:>6}",
        "model",
        "variant",
        "crit",
        "backend",
        "status",
        "iter",
        "wall_s",
        "callb_s",
        "linsol_s",
        "factor_s",
        "objective",
        "max_viol",
        "n_var",
        "n_con"
    )
}

/// One line per solve.
pub fn solve_line(r: &Run) -> String {
    format!(
        "{:<20} {:<13} {:<4} {:<7} {:<16} {:>5} {:>9.4} {:>9.4} {:>9} {:>9} {:>13.6e} {:>9.2e} {:>6} {:>6}",
        r.model,
        r.variant.as_deref().unwrap_or("-"),
        r.criterion,
        r.backend,
        r.status,
        r.iterations,
        r.wall_s,
        r.callback_s,
        r.linear_s.map_or("-".to_string(), |t| format!("{t:.4}")),
        r.factor_s.map_or("-".to_string(), |t| format!("{t:.4}")),
        r.objective,
        r.max_violation,
        r.n_vars,
        r.n_constraints
    )
}

/// The comparison table: a row per minimised criterion, columns the five
/// cost terms evaluated on its solution, then ‖c‖_T. `*` marks the smallest
/// value of each column; a row whose solve failed is marked.
pub fn cost_table(runs: &[&Run]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<10} {:>12} {:>12} {:>12} {:>12} {:>12} {:>10}",
        "minimised", "Pi_cc", "Pi_ct", "Pi_qj", "Pi_qa", "Pi_qv", "||c||_T"
    );
    let ok: Vec<&&Run> = runs.iter().filter(|r| r.succeeded()).collect();
    let min_of = |k: usize| {
        ok.iter()
            .map(|r| r.costs.to_array()[k])
            .fold(f64::INFINITY, f64::min)
    };
    let mins: Vec<f64> = (0..5).map(min_of).collect();
    for r in runs {
        let _ = write!(out, "{:<10}", format!("alpha_{}", r.criterion));
        for (k, v) in r.costs.to_array().iter().enumerate() {
            let mark = if r.succeeded() && *v == mins[k] {
                "*"
            } else {
                " "
            };
            let _ = write!(out, " {:>11.4e}{mark}", v);
        }
        let _ = write!(out, " {:>10.4}", r.force_norm);
        if !r.succeeded() {
            let _ = write!(out, "  ({})", r.status);
        }
        out.push('\n');
    }
    out
}

/// The colinearity matrix of one model and backend, as the JSON reports it.
#[derive(Debug, Clone, Serialize)]
pub struct Colinearity {
    /// Model name.
    pub model: String,
    /// Backend name.
    pub backend: String,
    /// Criteria, in row/column order.
    pub criteria: Vec<String>,
    /// γ_ij = Q_i·Q_j / (|Q_i| |Q_j|).
    pub matrix: Vec<Vec<f64>>,
}

/// γ_ij between the state vectors of runs of one model and backend.
pub fn colinearity(runs: &[&Run]) -> Option<Colinearity> {
    let first = runs.first()?;
    let matrix = runs
        .iter()
        .map(|a| {
            runs.iter()
                .map(|b| tfe::outputs::colinearity(&a.Q, &b.Q))
                .collect()
        })
        .collect();
    Some(Colinearity {
        model: first.model.clone(),
        backend: first.backend.clone(),
        criteria: runs.iter().map(|r| r.criterion.clone()).collect(),
        matrix,
    })
}

/// The colinearity matrix as text.
pub fn colinearity_table(c: &Colinearity) -> String {
    let mut out = String::new();
    let _ = write!(out, "{:<10}", "gamma");
    for name in &c.criteria {
        let _ = write!(out, " {:>10}", format!("alpha_{name}"));
    }
    out.push('\n');
    for (name, row) in c.criteria.iter().zip(&c.matrix) {
        let _ = write!(out, "{:<10}", format!("alpha_{name}"));
        for v in row {
            let _ = write!(out, " {:>10.6}", v);
        }
        out.push('\n');
    }
    out
}
