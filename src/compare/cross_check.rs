//! Cross-checks of disagreements: the worse backend of a pair solved
//! again from the better solution, and what that says.

use super::{case_of, case_of_comparison, differences, Comparison, Tolerances};
use crate::run::Run;
use serde::Serialize;

/// A disagreement examined: the worse backend of a pair solved again,
/// started from the better one's solution (its primal values, and its
/// multipliers where the backend takes them), and compared with it by the
/// same tolerances.
///
/// Where it then agrees, the better point meets the worse backend's own
/// convergence test too: the two first solves ended at different local
/// optima (or one stopped early), which a non-convex NLP allows, and
/// neither backend is in error. Where it leaves the point or fails, the
/// disagreement is one to look into: their convergence tests or constraint
/// tolerances part there.
///
/// Where it leaves the point and stops higher, or at the same objective
/// with other states, and its tolerance is one on the KKT error, it is
/// solved once more from the same point with that tolerance a hundred
/// times smaller ([`TIGHTENED`]): converging to the better point then says
/// its test at the case's tolerance stopped early there. (Ipopt on the
/// muscle arm's α_ct stops 6e-6 above the SQP's and SLSQP's optimum at its
/// default 1e-8, and from either of their solutions too; at 1e-10 it
/// reaches it. On the sagittal arm's α_cc at N_t = 128 … 2048 it ends
/// 1e-8 to 1.2e-7 above the SQP's with q̇ up to 9e-4 apart.) A solve that
/// ends lower is not solved again: the better point is no local optimum
/// to it, whatever its tolerance.
///
/// Where the pair's objectives agree and only their states part (a flat
/// optimum, on which "better" is a matter of digits below the tolerance)
/// and the re-solve does not agree, the better backend is solved from the
/// worse one's solution as well: staying there, that point meets both
/// convergence tests, and the cross-check reported is this one (its
/// `backend` and `from` the other way round), with the first one in its
/// reading. (SLSQP on the sagittal arm's α_qv ends 4.8e-4 in q̇ from
/// Ipopt's solution at the same objective, which Ipopt leaves even at
/// 1e-10; from Ipopt's solution SLSQP converges within 4.6e-5 of it.)
#[derive(Debug, Clone, Serialize)]
pub struct CrossCheck {
    /// The backend solved again.
    pub backend: String,
    /// The backend whose solution it started from: the better one's, or
    /// on a flat optimum the worse one's where that check agrees.
    pub from: String,
    /// Its status.
    pub status: String,
    /// Its iterations.
    pub iterations: usize,
    /// Its wall time (s).
    pub wall_s: f64,
    /// Its objective (`None` where it did not run, as for the four below).
    pub objective: Option<f64>,
    /// Its max violation.
    pub max_violation: Option<f64>,
    /// |f − f_from| / max(|f_from|, 1e-12).
    pub objective_rel_diff: Option<f64>,
    /// max |Δq| against the starting solution.
    pub max_dq: Option<f64>,
    /// max |Δq̇| against the starting solution.
    pub max_dqdot: Option<f64>,
    /// `agree` (it converges within the tolerances of the better
    /// solution), `disagree` (elsewhere) or `failed` (it did not converge,
    /// or did not run).
    pub verdict: String,
    /// What that says, in words.
    pub reading: String,
    /// The tolerance of the solve reported, where it was tightened
    /// ([`TIGHTENED`]); `None`: the case's own.
    pub tolerance: Option<f64>,
}

/// How much smaller the tolerance of a cross-check's second solve is than
/// the case's (see [`CrossCheck`]).
pub const TIGHTENED: f64 = 1e-2;

/// The native option that sets a KKT tolerance (Ipopt's name, and the
/// SQP's); given, it overrides [`nlp::Options::tolerance`].
const NATIVE_TOL: &str = "tol";

/// The tolerance of a cross-check's second solve with `backend` under
/// `options`: theirs (a native `tol`, else the common tolerance, else the
/// backend's default) times [`TIGHTENED`], where the backend's tolerance
/// is one on the KKT error; `None` otherwise, or where the backend is not
/// available.
pub fn tightened_tolerance(backend: crate::Backend, options: &nlp::Options) -> Option<f64> {
    let default = backend.solver().ok()?.capabilities().kkt_tolerance?;
    let native = options
        .native_for(backend.as_str())
        .find(|(name, _)| *name == NATIVE_TOL)
        .and_then(|(_, v)| match v {
            nlp::NativeValue::Num(x) => Some(*x),
            nlp::NativeValue::Int(i) => Some(*i as f64),
            _ => None,
        });
    Some(native.or(options.tolerance).unwrap_or(default) * TIGHTENED)
}

/// `options` with `backend`'s tolerance at `tolerance` (where `Some`): the
/// common one, and a native `tol` where one was given, which would
/// override it.
pub fn with_tolerance(
    backend: crate::Backend,
    options: &nlp::Options,
    tolerance: Option<f64>,
) -> nlp::Options {
    let mut options = options.clone();
    if let Some(t) = tolerance {
        options.tolerance = Some(t);
        let name = backend.as_str();
        if options.native_for(name).any(|(n, _)| n == NATIVE_TOL) {
            options.set_native(name, NATIVE_TOL, nlp::NativeValue::Num(t));
        }
    }
    options
}

impl CrossCheck {
    /// A cross-check of `backend` from `from`'s solution that could not run.
    pub fn not_run(from: &str, backend: &str, why: &str) -> CrossCheck {
        CrossCheck {
            backend: backend.to_string(),
            from: from.to_string(),
            status: "not run".into(),
            iterations: 0,
            wall_s: 0.0,
            objective: None,
            max_violation: None,
            objective_rel_diff: None,
            max_dq: None,
            max_dqdot: None,
            verdict: "failed".into(),
            reading: format!("{backend} could not be solved from {from}'s solution: {why}"),
            tolerance: None,
        }
    }

    /// `again` (the worse backend, started from `from`'s solution) against
    /// `from`; `first` is the pair's verdict from the common start.
    pub fn new(from: &Run, again: &Run, first: &str, tol: &Tolerances) -> CrossCheck {
        let (rel, dq, dqdot, _, agree) = differences(from, again, tol);
        let (b, f) = (&again.backend, &from.backend);
        let (verdict, reading) = if !again.succeeded() {
            (
                "failed",
                format!("{b} ended {} from {f}'s solution", again.status),
            )
        } else if agree {
            let how = if again.iterations == 0 {
                format!("{b} stays at {f}'s solution, which meets its own convergence test")
            } else {
                format!(
                    "{b} converges within the tolerances of {f}'s solution in {} iterations",
                    again.iterations
                )
            };
            let why = if first == "one failed" {
                "its first solve failed on the way there, not at the optimum"
            } else {
                "the first solves ended at different local optima, or one stopped early"
            };
            ("agree", format!("{how}: {why}"))
        } else if rel <= tol.objective {
            (
                "disagree",
                format!("{b} leaves {f}'s solution for the same objective ({rel:.1e}) with other states: the optimum is flat along some direction"),
            )
        } else if again.objective < from.objective {
            (
                "disagree",
                format!("{b} leaves {f}'s solution and ends {rel:.1e} lower: that point is no local optimum to {b}; the backends' convergence tests or constraint tolerances part here"),
            )
        } else {
            (
                "disagree",
                format!("{b} leaves {f}'s solution and stops {rel:.1e} higher: that point does not meet {b}'s convergence test; the backends' convergence tests or constraint tolerances part here"),
            )
        };
        CrossCheck {
            backend: again.backend.clone(),
            from: from.backend.clone(),
            status: again.status.clone(),
            iterations: again.iterations,
            wall_s: again.wall_s,
            objective: Some(again.objective),
            max_violation: Some(again.max_violation),
            objective_rel_diff: Some(rel),
            max_dq: Some(dq),
            max_dqdot: Some(dqdot),
            verdict: verdict.to_string(),
            reading,
            tolerance: None,
        }
    }

    /// This cross-check of a flat optimum (`self`, the worse backend from
    /// the better solution, which it left for the same objective) with the
    /// better backend solved from the worse one's solution (`back`): where
    /// that one stays, `back`, saying both; otherwise `self`, with `back`'s
    /// outcome added.
    fn reversed(self, back: CrossCheck) -> CrossCheck {
        if back.verdict == "agree" {
            CrossCheck {
                reading: format!(
                    "{f} started from {w}'s solution {stays}: {w}'s point meets both backends' convergence tests, and {f}'s first solve stopped elsewhere on a flat optimum (the first cross-check: {first})",
                    w = self.backend,
                    f = self.from,
                    stays = if back.iterations == 0 {
                        "stays there".to_string()
                    } else {
                        format!(
                            "converges within the tolerances of it in {} iterations",
                            back.iterations
                        )
                    },
                    first = self.reading,
                ),
                ..back
            }
        } else {
            CrossCheck {
                reading: format!(
                    "{}; {} from {}'s solution: {}",
                    self.reading,
                    back.backend,
                    back.from,
                    back.outcome()
                ),
                ..self
            }
        }
    }

    /// Its verdict, with how far it ended from the solution it started at.
    fn outcome(&self) -> String {
        match self.objective_rel_diff.zip(self.max_dqdot) {
            Some((rel, dqdot)) => format!(
                "{} ({rel:.1e} from it in the objective, {dqdot:.1e} in q̇)",
                self.verdict
            ),
            None => self.verdict.clone(),
        }
    }

    /// This cross-check solved again at `tolerance` (`tight`), against the
    /// first one (`self`): the tight one, saying so, where it agrees;
    /// otherwise the first, with the tight one's outcome added.
    fn tightened(self, tight: CrossCheck, tolerance: f64) -> CrossCheck {
        let first_rel = self.objective_rel_diff.unwrap_or(f64::NAN);
        let first_dqdot = self.max_dqdot.unwrap_or(f64::NAN);
        if tight.verdict == "agree" {
            CrossCheck {
                reading: format!(
                    "{b} converges within the tolerances of {f}'s solution in {} iterations with its tolerance at {tolerance:.0e} (at the case's, from there it ended {first_rel:.1e} off in the objective and {first_dqdot:.1e} in q̇): its convergence test at the case's tolerance stopped early",
                    tight.iterations,
                    b = tight.backend,
                    f = tight.from,
                ),
                tolerance: Some(tolerance),
                ..tight
            }
        } else {
            CrossCheck {
                reading: format!(
                    "{}; with its tolerance at {tolerance:.0e}: {}",
                    self.reading,
                    tight.outcome()
                ),
                ..self
            }
        }
    }
}

/// The pairs a cross-check examines, and from which solution: where they
/// disagree, the worse backend from the better solution; where one failed,
/// the failed backend from the converged one's (even where the failed one
/// stopped lower, by a violation within [`FEASIBLE`]). Yields (comparison,
/// pair, the backend to solve again, the backend to start it from).
pub fn cross_check_plan(cs: &[Comparison]) -> Vec<(usize, usize, String, String)> {
    let mut plan = Vec::new();
    for (k, c) in cs.iter().enumerate() {
        let converged = |b: &str| c.results.iter().any(|r| r.backend == b && r.succeeded());
        for (j, p) in c.pairs.iter().enumerate() {
            let from = match &p.verdict[..] {
                "disagree" => p.better.clone(),
                "one failed" => [&p.reference, &p.other]
                    .into_iter()
                    .find(|b| converged(b))
                    .cloned(),
                _ => None,
            };
            let Some(from) = from.filter(|b| converged(b)) else {
                continue;
            };
            let worse = if from == p.reference {
                &p.other
            } else {
                &p.reference
            };
            plan.push((k, j, worse.clone(), from));
        }
    }
    plan
}

/// Runs the cross-checks of [`cross_check_plan`] on `cs`, whose solves are
/// `solves` (each with its run, `run_of`): `solve(worse, better, tolerance)`
/// solves the case of `worse` again with its backend from `better`'s
/// solution (at `tolerance` where given, else the case's own), or says why
/// it could not; `tightened(worse)` is the tolerance of a second solve
/// where the first stopped higher (the case's tolerance times
/// [`TIGHTENED`]), `None` where the backend's tolerance is no KKT
/// tolerance. On a flat optimum `solve(better, worse, None)` runs too (see
/// [`CrossCheck`]).
pub fn cross_check<S>(
    cs: &mut [Comparison],
    solves: &[S],
    run_of: impl Fn(&S) -> &Run,
    tol: &Tolerances,
    tightened: impl Fn(&S) -> Option<f64>,
    mut solve: impl FnMut(&S, &S, Option<f64>) -> Result<Run, String>,
) {
    for (k, j, worse, better) in cross_check_plan(cs) {
        let case = case_of_comparison(&cs[k]);
        let find = |backend: &str| {
            solves.iter().find(|s| {
                let r = run_of(s);
                r.backend == backend && case_of(r) == case
            })
        };
        let first = cs[k].pairs[j].verdict.clone();
        // The pair's objectives agree and only the states part: a flat optimum.
        let flat = cs[k].pairs[j].objective_rel_diff <= tol.objective;
        let check = match (find(&worse), find(&better)) {
            (Some(w), Some(b)) => examine(w, b, &run_of, &first, flat, tol, &tightened, &mut solve),
            _ => CrossCheck::not_run(&better, &worse, "its runs are not among those given"),
        };
        cs[k].pairs[j].cross_check = Some(check);
    }
}

/// The worse solve `w` solved again from the better one's (`b`) solution,
/// and, where it left that solution without ending lower, once more at
/// its tightened tolerance, and on a flat optimum (`flat`) with `b`'s
/// backend from `w`'s solution (see [`cross_check`]); `first` is the
/// pair's verdict from the common start.
#[allow(clippy::too_many_arguments)]
fn examine<S>(
    w: &S,
    b: &S,
    run_of: &impl Fn(&S) -> &Run,
    first: &str,
    flat: bool,
    tol: &Tolerances,
    tightened: &impl Fn(&S) -> Option<f64>,
    solve: &mut impl FnMut(&S, &S, Option<f64>) -> Result<Run, String>,
) -> CrossCheck {
    let from = run_of(b);
    let again = match solve(w, b, None) {
        Ok(again) => again,
        Err(why) => return CrossCheck::not_run(&from.backend, &run_of(w).backend, &why),
    };
    let check = CrossCheck::new(from, &again, first, tol);
    // It left the better point and stopped higher, or at the same
    // objective elsewhere (not lower).
    let lower = again.objective < from.objective
        && check.objective_rel_diff.is_some_and(|r| r > tol.objective);
    if check.verdict != "disagree" || lower {
        return check;
    }
    let check = match tightened(w) {
        Some(t) => match solve(w, b, Some(t)) {
            Ok(tight) => check.tightened(CrossCheck::new(from, &tight, first, tol), t),
            Err(why) => CrossCheck {
                reading: format!(
                    "{}; with its tolerance at {t:.0e} it could not run: {why}",
                    check.reading
                ),
                ..check
            },
        },
        None => check,
    };
    // On a flat optimum "better" is a matter of digits below the
    // tolerance: the better backend is solved from the worse one's
    // solution too.
    if check.verdict != "disagree" || !flat {
        return check;
    }
    match solve(b, w, None) {
        Ok(back) => check.reversed(CrossCheck::new(run_of(w), &back, first, tol)),
        Err(why) => CrossCheck {
            reading: format!(
                "{}; {} from {}'s solution could not run: {why}",
                check.reading,
                from.backend,
                run_of(w).backend
            ),
            ..check
        },
    }
}

/// `" at tolerance T"` for a solve at a tightened tolerance, else nothing:
/// for the lines that name a cross-check's solve.
pub fn at_tolerance(tolerance: Option<f64>) -> String {
    tolerance
        .map(|t| format!(" at tolerance {t:.0e}"))
        .unwrap_or_default()
}

/// A pair's cross-check in a few words, for the reports' tables.
pub fn cross_check_words(x: &CrossCheck) -> String {
    match x.objective {
        Some(f) => format!(
            "cross-check: {} from {}'s solution{} {} {f:.6e} in {} it, {}: {}",
            x.backend,
            x.from,
            at_tolerance(x.tolerance),
            x.status,
            x.iterations,
            x.verdict,
            x.reading
        ),
        _ => format!("cross-check failed: {}", x.reading),
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::run;
    use super::super::{compare_all, markdown_report, text_report};
    use super::*;

    /// `runs` compared by the default tolerances and cross-checked with
    /// `tightened` and `solve` (see [`cross_check`]).
    fn checked(
        runs: &[Run],
        tightened: impl Fn(&Run) -> Option<f64>,
        solve: impl FnMut(&Run, &Run, Option<f64>) -> Result<Run, String>,
    ) -> Vec<Comparison> {
        let tol = Tolerances::default();
        let mut cs = compare_all(runs, &tol);
        cross_check(&mut cs, runs, |r| r, &tol, tightened, solve);
        cs
    }

    #[test]
    fn a_cross_check_solves_the_worse_backend_again_from_the_better_solution() {
        let ipopt = run("ipopt", "solved", 2.0, 0.0, vec![0.0; 4]);
        let sqp = run("sqp", "solved", 1.5, 0.0, vec![0.1; 4]);
        let nlopt = run("nlopt", "time_limit", 9.0, 0.5, vec![0.3; 4]);
        let runs = [ipopt.clone(), sqp.clone(), nlopt.clone()];
        let tol = Tolerances::default();
        let cs = compare_all(&runs, &tol);
        // ipopt (the reference) is worse than sqp and better than nlopt,
        // which failed: each pair has its worse backend solved again.
        assert_eq!(
            cross_check_plan(&cs),
            [
                (0, 0, "ipopt".to_string(), "sqp".to_string()),
                (0, 1, "nlopt".to_string(), "ipopt".to_string())
            ]
        );
        let mut asked = Vec::new();
        let cs = checked(
            &runs,
            |_| None,
            |worse, better, _| {
                asked.push((worse.backend.clone(), better.backend.clone()));
                // ipopt from sqp's point stays there; nlopt from ipopt's leaves it.
                Ok(if worse.backend == "ipopt" {
                    run("ipopt", "solved", 1.5 * (1.0 + 1e-9), 0.0, vec![0.1; 4])
                } else {
                    run("nlopt", "solved", 2.5, 0.0, vec![0.2; 4])
                })
            },
        );
        assert_eq!(asked.len(), 2);
        let x = cs[0].pairs[0].cross_check.as_ref().unwrap();
        assert_eq!(
            (&x.backend[..], &x.from[..], &x.verdict[..]),
            ("ipopt", "sqp", "agree")
        );
        assert!(
            x.reading.contains("different local optima"),
            "{}",
            x.reading
        );
        let y = cs[0].pairs[1].cross_check.as_ref().unwrap();
        assert_eq!((&y.from[..], &y.verdict[..]), ("ipopt", "disagree"));
        assert!(y.reading.contains("stops 2.5e-1 higher"), "{}", y.reading);
        assert!((y.objective_rel_diff.unwrap() - 0.25).abs() < 1e-12);
        let text = text_report(&cs, &tol);
        assert!(
            text.contains("cross-check: ipopt from sqp's solution: solved")
                && text.contains("cross-checks: in 1 of 2 a backend solved again"),
            "{text}"
        );
        assert!(markdown_report(&cs, &tol).contains("cross-check: nlopt from ipopt's solution"));
    }

    #[test]
    fn a_solve_that_stops_higher_is_solved_once_more_at_a_tighter_tolerance() {
        let ipopt = run("ipopt", "solved", 2.0 * (1.0 + 6e-6), 0.0, vec![0.0; 4]);
        let sqp = run("sqp", "solved", 2.0, 0.0, vec![0.0; 4]);
        let runs = [ipopt, sqp];
        let tol = Tolerances::default();
        // At the case's tolerance ipopt leaves sqp's point and stops 6e-6
        // higher; at 1e-10 it reaches it, or (`reaches` false) stays off.
        for reaches in [true, false] {
            let mut asked = Vec::new();
            let cs = checked(
                &runs,
                |w| (w.backend == "ipopt").then_some(1e-10),
                |worse, _, tolerance| {
                    asked.push(tolerance);
                    let f = if tolerance.is_some() && reaches {
                        2.0 * (1.0 + 1e-8)
                    } else {
                        2.0 * (1.0 + 6e-6)
                    };
                    Ok(run(&worse.backend, "solved", f, 0.0, vec![0.0; 4]))
                },
            );
            assert_eq!(asked, [None, Some(1e-10)]);
            let x = cs[0].pairs[0].cross_check.as_ref().unwrap();
            if reaches {
                assert_eq!((&x.verdict[..], x.tolerance), ("agree", Some(1e-10)));
                assert!(
                    x.reading.contains("with its tolerance at 1e-10")
                        && x.reading.contains("ended 6.0e-6 off in the objective")
                        && x.reading.contains("stopped early"),
                    "{}",
                    x.reading
                );
                assert!(text_report(&cs, &tol)
                    .contains("cross-check: ipopt from sqp's solution at tolerance 1e-10: solved"));
            } else {
                assert_eq!((&x.verdict[..], x.tolerance), ("disagree", None));
                assert!(
                    x.reading.contains("stops 6.0e-6 higher")
                        && x.reading
                            .ends_with("; with its tolerance at 1e-10: disagree (6.0e-6 from it in the objective, 0.0e0 in q̇)"),
                    "{}",
                    x.reading
                );
            }
        }
        // Solves from sqp's point: without a KKT tolerance to tighten, one;
        // ending at the same objective with other states (flat), two;
        // ending lower, one (sqp's point is no optimum to it).
        for (kkt, objective, qdot, expected) in [
            (false, 2.0 * (1.0 + 6e-6), 0.0, 1),
            (true, 2.0 * (1.0 + 1e-8), 1e-3, 2),
            (true, 2.0 * (1.0 - 6e-6), 0.0, 1),
        ] {
            let mut solves = 0;
            checked(
                &runs,
                |_| kkt.then_some(1e-10),
                |worse, _, _| {
                    solves += 1;
                    let states = vec![0.0, qdot, 0.0, 0.0];
                    Ok(run(&worse.backend, "solved", objective, 0.0, states))
                },
            );
            assert_eq!(solves, expected, "{kkt} {objective} {qdot}");
        }
    }

    #[test]
    fn on_a_flat_optimum_the_better_backend_is_solved_from_the_worse_solution_too() {
        // The objectives agree to 1e-7, the states part by 1e-3 in q̇: nlopt
        // is "better" by digits below the tolerance.
        let ipopt = run("ipopt", "solved", 2.0 * (1.0 + 1e-7), 0.0, vec![0.0; 4]);
        let nlopt = run("nlopt", "solved", 2.0, 0.0, vec![0.0, 1e-3, 0.0, 0.0]);
        let runs = [ipopt.clone(), nlopt.clone()];
        let tol = Tolerances::default();
        for stays in [true, false] {
            let mut asked = Vec::new();
            let cs = checked(
                &runs,
                |w| (w.backend == "ipopt").then_some(1e-10),
                |worse, better, tolerance| {
                    asked.push((worse.backend.clone(), better.backend.clone(), tolerance));
                    // ipopt goes back to its own point at either tolerance;
                    // nlopt from ipopt's stays there, or goes back to its own.
                    Ok(if worse.backend == "nlopt" && !stays {
                        nlopt.clone()
                    } else {
                        run(&worse.backend, "solved", ipopt.objective, 0.0, vec![0.0; 4])
                    })
                },
            );
            assert_eq!(cs[0].pairs[0].verdict, "disagree");
            let (i, n) = ("ipopt".to_string(), "nlopt".to_string());
            assert_eq!(
                asked,
                [
                    (i.clone(), n.clone(), None),
                    (i.clone(), n.clone(), Some(1e-10)),
                    (n.clone(), i.clone(), None)
                ]
            );
            let x = cs[0].pairs[0].cross_check.as_ref().unwrap();
            if stays {
                assert_eq!(
                    (&x.backend[..], &x.from[..], &x.verdict[..]),
                    ("nlopt", "ipopt", "agree")
                );
                assert!(
                    x.reading.contains("meets both backends' convergence tests")
                        && x.reading
                            .contains("the optimum is flat along some direction"),
                    "{}",
                    x.reading
                );
                assert!(text_report(&cs, &tol).contains(
                    "cross-check: nlopt from ipopt's solution: solved 2.00000020e0 in 10 it"
                ));
            } else {
                assert_eq!(
                    (&x.backend[..], &x.from[..], &x.verdict[..]),
                    ("ipopt", "nlopt", "disagree")
                );
                assert!(
                    x.reading.ends_with(
                        "; nlopt from ipopt's solution: disagree (1.0e-7 from it in the objective, 1.0e-3 in q̇)"
                    ),
                    "{}",
                    x.reading
                );
            }
        }
    }

    #[test]
    fn the_tightened_tolerance_is_a_hundredth_of_a_kkt_tolerance() {
        use crate::Backend;
        let mut options = nlp::Options::default();
        assert_eq!(
            tightened_tolerance(Backend::Sqp, &options),
            Some(sqp::Settings::default().tol * TIGHTENED)
        );
        options.tolerance = Some(1e-6);
        assert_eq!(tightened_tolerance(Backend::Sqp, &options), Some(1e-8));
        // A native tol overrides the common one, in the tightened solve too.
        options.set_native("sqp", "tol", nlp::NativeValue::Num(1e-4));
        assert_eq!(
            tightened_tolerance(Backend::Sqp, &options),
            Some(1e-4 * TIGHTENED)
        );
        let tight = with_tolerance(Backend::Sqp, &options, Some(1e-6));
        assert_eq!(tight.tolerance, Some(1e-6));
        assert_eq!(
            tight
                .native_for("sqp")
                .find(|(n, _)| *n == "tol")
                .map(|(_, v)| v),
            Some(&nlp::NativeValue::Num(1e-6))
        );
        // Without a native tol none is added; without a tolerance nothing changes.
        let plain = with_tolerance(Backend::Ipopt, &options, Some(1e-10));
        assert_eq!(plain.native_for("ipopt").count(), 0);
        assert_eq!(with_tolerance(Backend::Sqp, &options, None), options);
        // SLSQP's tolerance is on relative changes, not a KKT error (and
        // without NLopt in the build there is no solver at all).
        assert_eq!(tightened_tolerance(Backend::Slsqp, &options), None);
    }

    #[test]
    fn a_failed_backend_is_solved_again_even_where_it_stopped_lower() {
        // nlopt ended with an error 1e-9 below ipopt's objective, within the
        // feasibility it is judged by: the better solution, but not a converged one.
        let a = run("ipopt", "solved", 2.0, 0.0, vec![0.0; 4]);
        let b = run("nlopt", "numerical_error", 2.0 - 2e-9, 5e-7, vec![0.0; 4]);
        let cs = compare_all(&[a, b], &Tolerances::default());
        assert_eq!(cs[0].pairs[0].better.as_deref(), Some("nlopt"));
        assert_eq!(
            cross_check_plan(&cs),
            [(0, 0, "nlopt".to_string(), "ipopt".to_string())]
        );
    }

    #[test]
    fn a_failed_reference_is_solved_again_from_the_other_solution() {
        let a = run("ipopt", "iteration_limit", 3.0, 0.5, vec![0.0; 4]);
        let b = run("sqp", "solved", 2.0, 0.0, vec![0.0; 4]);
        let cs = compare_all(&[a, b], &Tolerances::default());
        assert_eq!(
            cross_check_plan(&cs),
            [(0, 0, "ipopt".to_string(), "sqp".to_string())]
        );
    }

    #[test]
    fn agreeing_pairs_and_pairs_without_a_converged_solution_are_not_cross_checked() {
        let a = run("ipopt", "solved", 2.0, 0.0, vec![0.0; 4]);
        let b = run("sqp", "solved", 2.0, 0.0, vec![0.0; 4]);
        let tol = Tolerances::default();
        assert!(cross_check_plan(&compare_all(&[a, b], &tol)).is_empty());
        let a = run("ipopt", "iteration_limit", 2.0, 0.0, vec![0.0; 4]);
        let b = run("sqp", "infeasible", 1.0, 1.0, vec![0.0; 4]);
        assert!(cross_check_plan(&compare_all(&[a, b], &tol)).is_empty());
    }

    #[test]
    fn a_cross_check_that_fails_or_follows_a_failure_says_so() {
        let from = run("ipopt", "solved", 2.0, 0.0, vec![0.0; 4]);
        let tol = Tolerances::default();
        let failed = run("nlopt", "time_limit", 2.0, 0.0, vec![0.0; 4]);
        let x = CrossCheck::new(&from, &failed, "one failed", &tol);
        assert_eq!(x.verdict, "failed");
        assert!(x.reading.contains("ended time_limit"), "{}", x.reading);
        let flat = run("nlopt", "solved", 2.0, 0.0, vec![0.0, 1e-3, 0.0, 0.0]);
        let x = CrossCheck::new(&from, &flat, "disagree", &tol);
        assert_eq!(x.verdict, "disagree");
        assert!(x.reading.contains("the optimum is flat"), "{}", x.reading);
        let stays = run("nlopt", "solved", 2.0, 0.0, vec![0.0; 4]);
        let x = CrossCheck::new(&from, &stays, "one failed", &tol);
        assert_eq!(x.verdict, "agree");
        assert!(
            x.reading.contains("failed on the way there"),
            "{}",
            x.reading
        );
        // A solve that cannot run is a failed cross-check with the reason.
        let b = run("nlopt", "time_limit", 3.0, 0.5, vec![0.0; 4]);
        let runs = [from.clone(), b];
        let cs = checked(&runs, |_| Some(1e-10), |_, _, _| Err("no memory".into()));
        let x = cs[0].pairs[0].cross_check.as_ref().unwrap();
        assert_eq!((&x.verdict[..], &x.status[..]), ("failed", "not run"));
        assert!(
            x.reading.ends_with("from ipopt's solution: no memory"),
            "{}",
            x.reading
        );
        assert!(text_report(&cs, &tol).contains("cross-check: failed (nlopt could not be solved"));
    }
}
