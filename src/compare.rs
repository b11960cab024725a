//! The cross-backend comparison: the same case solved by several backends,
//! compared on status, objective and trajectories, with a verdict.
//!
//! The first backend of a case is the reference. Two converged solutions
//! *agree* when their objectives differ by at most `objective` (relative) and
//! every q and q̇ at every station by at most `states` (absolute); otherwise
//! they *disagree*, and the report says which is better: the lower objective
//! among the feasible ones (max violation <= [`FEASIBLE`]).

mod cross_check;

pub use cross_check::{
    at_tolerance, cross_check, cross_check_plan, cross_check_words, tightened_tolerance,
    with_tolerance, CrossCheck, TIGHTENED,
};

use crate::run::Run;
use serde::Serialize;
use std::fmt::Write;

/// The violation up to which a solution counts as feasible when judging which is better.
pub const FEASIBLE: f64 = 1e-6;

/// Agreement tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// Relative objective difference.
    pub objective: f64,
    /// Absolute difference of q and q̇ at every station.
    pub states: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            objective: 1e-6,
            states: 1e-4,
        }
    }
}

impl Tolerances {
    /// Parses `OBJ` or `OBJ,STATES` (`--agree-tol 1e-6,1e-4`).
    pub fn parse(text: &str) -> Result<Tolerances, String> {
        let mut t = Tolerances::default();
        let parts: Vec<&str> = text.split(',').collect();
        let num = |s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| *x > 0.0)
                .ok_or_else(|| format!("--agree-tol: \"{s}\" is not a positive number"))
        };
        match parts.as_slice() {
            [o] => t.objective = num(o)?,
            [o, s] => {
                t.objective = num(o)?;
                t.states = num(s)?;
            }
            _ => return Err("--agree-tol takes OBJ or OBJ,STATES".into()),
        }
        Ok(t)
    }
}

/// One backend's result on a case.
#[derive(Debug, Clone, Serialize)]
pub struct BackendResult {
    /// Backend.
    pub backend: String,
    /// Shared status.
    pub status: String,
    /// Iterations (evaluations for backends without iterations).
    pub iterations: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// Objective.
    pub objective: f64,
    /// Max violation.
    pub max_violation: f64,
}

impl BackendResult {
    /// Whether it converged (as [`Run::succeeded`]).
    pub fn succeeded(&self) -> bool {
        crate::run::converged(&self.status)
    }
}

/// The reference against one other backend.
#[derive(Debug, Clone, Serialize)]
pub struct Pair {
    /// The reference backend.
    pub reference: String,
    /// The other backend.
    pub other: String,
    /// |f_other − f_ref| / max(|f_ref|, 1e-12).
    pub objective_rel_diff: f64,
    /// max |Δq| over all stations and coordinates.
    pub max_dq: f64,
    /// max |Δq̇|.
    pub max_dqdot: f64,
    /// max |Δc| over all control stations and controls.
    pub max_dc: f64,
    /// wall_s(other) / wall_s(reference).
    pub time_ratio: f64,
    /// iterations(other) / iterations(reference).
    pub iteration_ratio: f64,
    /// `agree`, `disagree`, `one failed` or `both failed`.
    pub verdict: String,
    /// The better solution when they disagree or one failed (lower objective at feasibility).
    pub better: Option<String>,
    /// Why they disagree, in words (empty when they agree).
    pub reason: String,
    /// Where they disagree or one failed and a cross-check was asked for
    /// (`--cross-check`): the worse backend solved again from the better
    /// one's solution (on a flat optimum, the better one from the worse
    /// one's too; see [`CrossCheck`]). `None` too where neither solution converged, or
    /// neither is feasible enough to be the better one.
    pub cross_check: Option<CrossCheck>,
}

/// Whether two runs agree by the tolerances, and their differences:
/// (relative objective difference, max |Δq|, max |Δq̇|, max |Δc|, agree).
fn differences(a: &Run, b: &Run, tol: &Tolerances) -> (f64, f64, f64, f64, bool) {
    let rel = (b.objective - a.objective).abs() / a.objective.abs().max(1e-12);
    let dq = max_abs_diff(&a.Q, &b.Q, |i| i % 2 == 0);
    let dqdot = max_abs_diff(&a.Q, &b.Q, |i| i % 2 == 1);
    let dc = max_abs_diff(&a.C, &b.C, |_| true);
    let agree = rel <= tol.objective && dq <= tol.states && dqdot <= tol.states;
    (rel, dq, dqdot, dc, agree)
}

/// One case across backends.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Model.
    pub model: String,
    /// Variant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    /// Criterion.
    pub criterion: String,
    /// N_t.
    pub nt: usize,
    /// N_k.
    pub nk: usize,
    /// Each backend's result, reference first.
    pub results: Vec<BackendResult>,
    /// The reference against each other backend.
    pub pairs: Vec<Pair>,
}

fn max_abs_diff(a: &[f64], b: &[f64], keep: impl Fn(usize) -> bool) -> f64 {
    a.iter()
        .zip(b)
        .enumerate()
        .filter(|(i, _)| keep(*i))
        .map(|(_, (x, y))| (x - y).abs())
        .fold(0.0, f64::max)
}

fn better(a: &Run, b: &Run) -> Option<String> {
    let feasible = |r: &Run| r.max_violation <= FEASIBLE && r.objective.is_finite();
    match (feasible(a), feasible(b)) {
        (true, true) => Some(if a.objective <= b.objective {
            a.backend.clone()
        } else {
            b.backend.clone()
        }),
        (true, false) => Some(a.backend.clone()),
        (false, true) => Some(b.backend.clone()),
        (false, false) => None,
    }
}

fn reason(verdict: &str, a: &Run, b: &Run, rel: f64, tol: &Tolerances) -> String {
    let infeasible = |r: &Run| {
        (r.max_violation > FEASIBLE).then(|| {
            format!(
                "{} is infeasible (max violation {:.1e})",
                r.backend, r.max_violation
            )
        })
    };
    match verdict {
        "agree" => String::new(),
        "disagree" if rel <= tol.objective => format!(
            "the objectives agree ({rel:.1e}) but the states do not: the optimum is flat along some direction, so the trajectory is weakly determined at this tolerance"
        ),
        "disagree" => {
            let worse = if a.objective > b.objective { a } else { b };
            infeasible(a).or_else(|| infeasible(b)).unwrap_or_else(|| {
                format!("{} stopped {rel:.1e} higher: an early stop on its own termination test, or another local optimum", worse.backend)
            })
        }
        _ => {
            let failed: Vec<String> = [a, b].iter().filter(|r| !r.succeeded()).map(|r| format!("{} ended {}", r.backend, r.status)).collect();
            failed.join("; ")
        }
    }
}

/// Compares runs of one case by several backends; `runs[0]` is the reference.
pub fn compare(runs: &[&Run], tol: &Tolerances) -> Option<Comparison> {
    let reference = runs.first()?;
    let results = runs
        .iter()
        .map(|r| BackendResult {
            backend: r.backend.clone(),
            status: r.status.clone(),
            iterations: r.iterations,
            wall_s: r.wall_s,
            objective: r.objective,
            max_violation: r.max_violation,
        })
        .collect();
    let pairs = runs[1..]
        .iter()
        .map(|o| {
            let (objective_rel_diff, max_dq, max_dqdot, max_dc, close) =
                differences(reference, o, tol);
            let (verdict, better) = match (reference.succeeded(), o.succeeded()) {
                (true, true) => {
                    if close {
                        ("agree", None)
                    } else {
                        ("disagree", better(reference, o))
                    }
                }
                (false, false) => ("both failed", better(reference, o)),
                _ => ("one failed", better(reference, o)),
            };
            Pair {
                reference: reference.backend.clone(),
                other: o.backend.clone(),
                objective_rel_diff,
                max_dq,
                max_dqdot,
                max_dc,
                reason: reason(verdict, reference, o, objective_rel_diff, tol),
                time_ratio: o.wall_s / reference.wall_s.max(1e-12),
                iteration_ratio: o.iterations as f64 / reference.iterations.max(1) as f64,
                verdict: verdict.to_string(),
                better,
                cross_check: None,
            }
        })
        .collect();
    Some(Comparison {
        model: reference.model.clone(),
        variant: reference.variant.clone(),
        criterion: reference.criterion.clone(),
        nt: reference.nt,
        nk: reference.nk,
        results,
        pairs,
    })
}

/// A case: model, variant, criterion, N_t, N_k.
type CaseKey = (String, Option<String>, String, usize, usize);

/// The case a comparison compares: [`case_of`] its runs.
fn case_of_comparison(c: &Comparison) -> CaseKey {
    (
        c.model.clone(),
        c.variant.clone(),
        c.criterion.clone(),
        c.nt,
        c.nk,
    )
}

/// A run's case.
fn case_of(r: &Run) -> CaseKey {
    (
        r.model.clone(),
        r.variant.clone(),
        r.criterion.clone(),
        r.nt,
        r.nk,
    )
}

/// Groups runs by case (model, variant, criterion, N_t, N_k), keeping the
/// order in which cases first appear, and compares each group.
pub fn compare_all(runs: &[Run], tol: &Tolerances) -> Vec<Comparison> {
    let key = case_of;
    let mut keys = Vec::new();
    for r in runs {
        if !keys.contains(&key(r)) {
            keys.push(key(r));
        }
    }
    keys.iter()
        .filter_map(|k| {
            let group: Vec<&Run> = runs.iter().filter(|r| &key(r) == k).collect();
            (group.len() > 1).then(|| compare(&group, tol)).flatten()
        })
        .collect()
}

fn case_name(c: &Comparison) -> String {
    let variant = c
        .variant
        .as_deref()
        .map(|v| format!("/{v}"))
        .unwrap_or_default();
    format!(
        "{}{variant} {} (N_t {}, N_k {})",
        c.model, c.criterion, c.nt, c.nk
    )
}

/// The comparison as plain text.
pub fn text_report(cs: &[Comparison], tol: &Tolerances) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "comparison (agree: objective within {:.0e} relative, q and qdot within {:.0e})",
        tol.objective, tol.states
    );
    for c in cs {
        let _ = writeln!(out, "\n{}", case_name(c));
        for r in &c.results {
            let _ = writeln!(
                out,
                "  {:<7} {:<16} iter {:>5}  wall {:>9.4} s  objective {:>14.8e}  max_viol {:>9.2e}",
                r.backend, r.status, r.iterations, r.wall_s, r.objective, r.max_violation
            );
        }
        for p in &c.pairs {
            let better = p
                .better
                .as_deref()
                .map(|b| format!("; better: {b}"))
                .unwrap_or_default();
            let shout = if p.verdict == "agree" { "" } else { "  <-- " };
            let reason = if p.reason.is_empty() {
                String::new()
            } else {
                format!("      ({})\n", p.reason)
            };
            let _ = writeln!(
                out,
                "  {} vs {}: {}{better}{shout}; rel objective diff {:.2e}, max |dq| {:.2e}, max |dqdot| {:.2e}, max |dc| {:.2e}; time ratio {:.2}, iteration ratio {:.2}",
                p.other, p.reference, p.verdict, p.objective_rel_diff, p.max_dq, p.max_dqdot, p.max_dc, p.time_ratio, p.iteration_ratio
            );
            out.push_str(&reason);
            match p.cross_check.as_ref() {
                Some(
                    x @ CrossCheck {
                        objective: Some(f),
                        objective_rel_diff: Some(rel),
                        max_dq: Some(dq),
                        max_dqdot: Some(dqdot),
                        ..
                    },
                ) => {
                    let at = cross_check::at_tolerance(x.tolerance);
                    let _ = writeln!(
                        out,
                        "      cross-check: {} from {}'s solution{at}: {} {f:.8e} in {} it ({:.2} s), rel objective diff {rel:.2e}, max |dq| {dq:.2e}, max |dqdot| {dqdot:.2e}: {}\n      ({})",
                        x.backend, x.from, x.status, x.iterations, x.wall_s, x.verdict, x.reading
                    );
                }
                Some(x) => {
                    let _ = writeln!(out, "      cross-check: failed ({})", x.reading);
                }
                None => {}
            }
        }
    }
    let (agree, total) = cs.iter().flat_map(|c| &c.pairs).fold((0, 0), |(a, t), p| {
        (a + usize::from(p.verdict == "agree"), t + 1)
    });
    let _ = writeln!(out, "\n{agree} of {total} comparisons agree");
    let checked: Vec<&CrossCheck> = cs
        .iter()
        .flat_map(|c| &c.pairs)
        .filter_map(|p| p.cross_check.as_ref())
        .collect();
    if !checked.is_empty() {
        let accepted = checked.iter().filter(|x| x.verdict == "agree").count();
        let _ = writeln!(
            out,
            "cross-checks: in {accepted} of {} a backend solved again from the other's solution agrees with it",
            checked.len()
        );
    }
    out
}

/// The comparison as Markdown.
pub fn markdown_report(cs: &[Comparison], tol: &Tolerances) -> String {
    let mut out = String::from("# Backend comparison\n\n");
    let _ = writeln!(
        out,
        "Two converged solutions agree when their objectives differ by at most {:.0e} (relative) and q, q̇ by at most {:.0e} at every station. \
         A disagreement names the better solution: the lower objective among the feasible ones (max violation ≤ {FEASIBLE:.0e}).\n",
        tol.objective, tol.states
    );
    out.push_str("| case | backend | status | iterations | wall (s) | objective | max violation | rel Δf | max \\|Δq\\| | max \\|Δq̇\\| | max \\|Δc\\| | time ratio | verdict |\n");
    out.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for c in cs {
        for (k, r) in c.results.iter().enumerate() {
            let (pair_cols, verdict) = match k.checked_sub(1).and_then(|i| c.pairs.get(i)) {
                None => ("reference | | | |".to_string(), String::new()),
                Some(p) => {
                    let mut v = match (&p.verdict[..], &p.better) {
                        ("agree", _) => "agree".to_string(),
                        (v, Some(b)) => format!("**{v}** (better: {b}; {})", p.reason),
                        (v, None) => format!("**{v}**"),
                    };
                    if let Some(x) = &p.cross_check {
                        let _ = write!(v, "; {}", cross_check_words(x));
                    }
                    (
                        format!(
                            "{:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2}",
                            p.objective_rel_diff, p.max_dq, p.max_dqdot, p.max_dc, p.time_ratio
                        ),
                        v,
                    )
                }
            };
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {:.4} | {:.8e} | {:.2e} | {pair_cols} | {verdict} |",
                if k == 0 { case_name(c) } else { String::new() },
                r.backend,
                r.status,
                r.iterations,
                r.wall_s,
                r.objective,
                r.max_violation
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::Costs;
    use std::collections::BTreeMap;

    pub(super) fn run(
        backend: &str,
        status: &str,
        objective: f64,
        violation: f64,
        q: Vec<f64>,
    ) -> Run {
        Run {
            model: "m".into(),
            variant: None,
            criterion: "cc".into(),
            backend: backend.into(),
            T: 1.0,
            nt: 1,
            nk: 2,
            n_vars: 6,
            n_constraints: 2,
            jac_nnz: 0,
            hess_nnz: 0,
            status: status.into(),
            raw_status: String::new(),
            raw_code: 0,
            status_message: String::new(),
            iterations: 10,
            wall_s: 0.5,
            callback_s: 0.1,
            linear_s: None,
            factor_s: None,
            factorizations: None,
            qp_iterations: None,
            build_s: 0.0,
            peak_rss_mib: None,
            solve_rss_mib: None,
            continued_from: None,
            wall_s_repeats: Vec::new(),
            objective,
            max_violation: violation,
            costs: Costs::from_array([objective, 0.0, 0.0, 0.0, 0.0]),
            force_norm: 0.0,
            outputs: BTreeMap::new(),
            warnings: Vec::new(),
            diagnostics: Vec::new(),
            constraint_tolerance: None,
            starts: 1,
            distinct_optima: 1,
            Q: q,
            C: vec![1.0, 2.0],
        }
    }

    #[test]
    fn close_solutions_agree() {
        let a = run("ipopt", "solved", 2.0, 0.0, vec![0.0, 1.0, 2.0, 3.0]);
        let b = run(
            "nlopt",
            "solved",
            2.0 * (1.0 + 1e-8),
            1e-9,
            vec![0.0, 1.0 + 5e-5, 2.0, 3.0],
        );
        let c = compare(&[&a, &b], &Tolerances::default()).unwrap();
        assert_eq!(c.pairs[0].verdict, "agree");
        assert!((c.pairs[0].max_dqdot - 5e-5).abs() < 1e-12);
        assert_eq!(c.pairs[0].max_dq, 0.0);
    }

    #[test]
    fn a_disagreement_names_the_better_feasible_solution() {
        let a = run("ipopt", "solved", 2.0, 0.0, vec![0.0; 4]);
        let b = run("nlopt", "solved", 1.5, 0.0, vec![0.1; 4]);
        let c = compare(&[&a, &b], &Tolerances::default()).unwrap();
        assert_eq!(c.pairs[0].verdict, "disagree");
        assert_eq!(c.pairs[0].better.as_deref(), Some("nlopt"));
        // A lower objective that is infeasible is not better.
        let b = run("nlopt", "solved", 1.5, 1e-2, vec![0.1; 4]);
        let c = compare(&[&a, &b], &Tolerances::default()).unwrap();
        assert_eq!(c.pairs[0].better.as_deref(), Some("ipopt"));
        assert!(
            text_report(std::slice::from_ref(&c), &Tolerances::default())
                .contains("disagree; better: ipopt  <-- ")
        );
        assert!(markdown_report(&[c], &Tolerances::default())
            .contains("**disagree** (better: ipopt; nlopt is infeasible (max violation 1.0e-2))"));
    }

    #[test]
    fn a_failed_backend_is_reported_as_such() {
        let a = run("ipopt", "solved", 2.0, 0.0, vec![0.0; 4]);
        let b = run("nlopt", "iteration_limit", 3.0, 0.5, vec![0.0; 4]);
        let c = compare(&[&a, &b], &Tolerances::default()).unwrap();
        assert_eq!(c.pairs[0].verdict, "one failed");
        assert_eq!(c.pairs[0].better.as_deref(), Some("ipopt"));
    }

    #[test]
    fn tolerances_parse() {
        assert_eq!(Tolerances::parse("1e-5").unwrap().objective, 1e-5);
        let t = Tolerances::parse("1e-5,1e-3").unwrap();
        assert_eq!((t.objective, t.states), (1e-5, 1e-3));
        assert!(Tolerances::parse("-1").is_err());
        assert!(Tolerances::parse("1,2,3").is_err());
    }

    #[test]
    fn runs_group_by_case() {
        let a = run("ipopt", "solved", 2.0, 0.0, vec![0.0; 4]);
        let b = run("nlopt", "solved", 2.0, 0.0, vec![0.0; 4]);
        let mut other = run("ipopt", "solved", 1.0, 0.0, vec![0.0; 4]);
        other.criterion = "ct".into();
        let cs = compare_all(&[a, other, b], &Tolerances::default());
        assert_eq!(cs.len(), 1, "only the cc case has two backends");
        assert_eq!(cs[0].results.len(), 2);
    }
}
