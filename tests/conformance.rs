//! The conformance suite: every available backend on every shipped model and
//! criterion small enough for it (by the backend's own capabilities). Each
//! solve converges and meets its constraints; every backend after the first
//! (the reference) reaches the reference's objective. Adding a backend to
//! `Backend::ALL` adds it here.
//!
//! Known non-conformance is a finding, listed in [`FINDINGS`] with what was
//! observed; the suite checks that each still behaves so (and is reported
//! honestly, never as a false success), so a fix shows up here too.

mod common;
use common::{available_backends, model_files, options};
use nlp::Nlp;
use optcon::{solve_case, Case, GridOverride, Run};
use tfe::Criterion;

/// Relative objective agreement asked of every backend against the reference.
const OBJECTIVE_TOL: f64 = 1e-6;

/// The suite's grid: coarse, so that dense backends run every model in CI
/// time; the kernels are the same on every grid, and the thesis grids run in
/// the bench (`--backend all`). (At N_t = 8 the sagittal arm has two local
/// optima under α_cc and α_ct, which Ipopt and SLSQP split between them.)
const GRID: GridOverride = GridOverride {
    nt: Some(16),
    nk: Some(17),
};

/// What a known finding looks like.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Finding {
    /// The backend does not converge: its status is not a success. (No
    /// listed finding is one since SLSQP sees the problem scaled; kept so
    /// that a backend that stops converging is listed as such.)
    #[allow(dead_code)]
    Fails,
    /// The backend converges to a different objective than the reference.
    OtherObjective,
}

/// (model, criterion, backend, finding, what was seen at N_t = 16).
const FINDINGS: &[(&str, &str, &str, Finding, &str)] = &[
    (
        "weightlifting",
        "ct",
        "nlopt",
        Finding::OtherObjective,
        "another local optimum, at 13.67 (Ipopt 1.28, the SQP the degenerate Π_ct = 0); before SLSQP saw the problem scaled (nlopt:scaling=none), the Π_ct = 0 optimum, and it stopped infeasible on the gait's α_ct and 29% above Ipopt on the high jump's, which both agree now",
    ),
    (
        "weightlifting",
        "cc",
        "nlopt",
        Finding::OtherObjective,
        "another local optimum, 69% above Ipopt's (4.242 vs 2.512); before SLSQP saw the problem scaled, one 12% below",
    ),
    (
        "arm_sagittal",
        "ct",
        "sqp",
        Finding::OtherObjective,
        "the other of the two local optima (0.18122 vs Ipopt's 0.18010): the first step QPs are inconsistent, and the restoration QPs decide the basin; on the thesis grid (N_t = 32) too since the pivoting factorisation is the default (0.17618 vs 0.17551; the unpivoted SuiteSparse LDL reaches Ipopt's there)",
    ),
    (
        "weightlifting",
        "ct",
        "sqp",
        Finding::OtherObjective,
        "the degenerate Π_ct = 0 optimum that SLSQP finds too, Ipopt a local one at 1.28; since the QPs' box grows after full steps that reach it (with the box fixed, Ipopt's 1.28)",
    ),
    (
        "weightlifting",
        "cc",
        "sqp",
        Finding::OtherObjective,
        "another local optimum, 99% above Ipopt's (5.009 vs 2.512) with the filter's largest violation at 1e3 times the start's and the μ rule for inconsistent QPs (which of the two moved it is not measured; before both: 0.840, 67% below, with the growing box; 0.896 with the box fixed; on the unpivoted one until a failed step QP switched at iteration 53: 3.076 after 156 iterations; before that switch: 2.723 after 161; before stalled QPs were ended: 2.095 after 167; before the GMRES refinement: 0.654 after 322)",
    ),
];

fn finding(model: &str, criterion: &str, backend: &str) -> Option<(Finding, &'static str)> {
    let matches = |pattern: &str, value: &str| pattern == "*" || pattern == value;
    FINDINGS
        .iter()
        .find(|f| matches(f.0, model) && matches(f.1, criterion) && f.2 == backend)
        .map(|f| (f.3, f.4))
}

/// Each backend's own default termination, with Ipopt's KKT tolerance
/// tightened to 1e-10 so that the reference objective is accurate well
/// below the 1e-6 asked of the others.
fn tight() -> nlp::Options {
    let mut o = options();
    o.set_native("ipopt", "tol", nlp::NativeValue::Num(1e-10));
    // Ipopt relaxes every bound by 1e-8 of its size by default, which lowers
    // its objective by about 1e-6 relative on the gait models (where the
    // multipliers are large): the reference must solve the same problem.
    o.set_native("ipopt", "bound_relax_factor", nlp::NativeValue::Num(0.0));
    // The SQP's default KKT tolerance (1e-8, scaled) left the muscle arm's
    // α_ct objective 1.6e-6 above the reference once the dynamics' round-off
    // changed (closed-form derivatives); 1e-9 gives 2.284388e-2, as Ipopt.
    o.set_native("sqp", "tol", nlp::NativeValue::Num(1e-9));
    o
}

fn fits(backend: optcon::Backend, n_vars: usize) -> bool {
    let caps = backend.solver().expect("available").capabilities();
    caps.max_vars.is_none_or(|m| n_vars <= m)
}

/// Checks one converged run: constraints, objective bookkeeping, sizes.
fn check_solved(run: &Run, scale: f64, alpha: f64, criterion: Criterion) {
    let what = format!("{} {} {}", run.model, run.criterion, run.backend);
    assert!(
        run.succeeded(),
        "{what}: {} ({}) {}",
        run.status,
        run.raw_status,
        run.status_message
    );
    // Backends may relax bounds relatively (Ipopt: 1e-8 of the bound), so
    // violations are judged against the bounds' scale.
    assert!(
        run.max_violation < 1e-6 * scale,
        "{what}: violation {}",
        run.max_violation
    );
    let own = run.costs.to_array()[criterion.index()];
    assert!(
        (run.objective - alpha * own).abs() <= 1e-9 * run.objective.abs().max(1e-12),
        "{what}: objective {} vs α·Π {}",
        run.objective,
        alpha * own
    );
    assert_eq!(run.Q.len() + run.C.len(), run.n_vars);
}

#[test]
fn every_backend_solves_every_model_and_criterion() {
    let backends = available_backends();
    assert!(
        !backends.is_empty() || cfg!(not(feature = "ipopt")),
        "no backend is available in this build"
    );
    let mut seen_findings = 0;
    for path in model_files() {
        let model = mechanics::load(&path).unwrap();
        for name in &model.problem.criteria {
            let criterion: Criterion = name.parse().unwrap();
            let alpha = model.problem.weights.get(name).unwrap();
            let mut reference: Option<Run> = None;
            for &b in &backends {
                let case = Case {
                    model: &model,
                    variant: None,
                    criterion,
                    backend: b,
                    grid: GRID,
                    starts: 1,
                    options: tight(),
                    progress: optcon::progress::Progress::Quiet,
                    force: false,
                };
                let n_vars = optcon::transcribe(&model, &model.problem, criterion, GRID)
                    .unwrap()
                    .n_vars();
                if !fits(b, n_vars) {
                    eprintln!(
                        "{} {name}: {n_vars} variables is beyond {b}'s size limit; not run",
                        model.name
                    );
                    continue;
                }
                let s = solve_case(&case).unwrap();
                let (lo, up) = s.problem.variable_bounds();
                let scale = lo
                    .iter()
                    .chain(up)
                    .filter(|x| x.is_finite())
                    .fold(1.0f64, |m, x| m.max(x.abs()));
                let r = s.run;
                let known = finding(&model.name, name, b.as_str());
                match known {
                    Some((Finding::Fails, seen)) => {
                        eprintln!("finding: {} {name} {b}: {seen}", model.name);
                        assert!(
                            !r.succeeded(),
                            "{} {name} {b} now converges: update FINDINGS ({seen})",
                            model.name
                        );
                        seen_findings += 1;
                        continue;
                    }
                    _ => check_solved(&r, scale, alpha, criterion),
                }
                match &reference {
                    None => reference = Some(r),
                    Some(f) => {
                        let rel = (r.objective - f.objective).abs() / f.objective.abs().max(1e-12);
                        if let Some((Finding::OtherObjective, seen)) = known {
                            eprintln!(
                                "finding: {} {name} {b}: {seen} ({} vs {}, relative {rel:.2e})",
                                model.name, r.objective, f.objective
                            );
                            assert!(
                                rel > OBJECTIVE_TOL,
                                "{} {name} {b} now agrees with {}: update FINDINGS ({seen})",
                                model.name,
                                f.backend
                            );
                            seen_findings += 1;
                        } else {
                            assert!(
                                rel <= OBJECTIVE_TOL,
                                "{} {name}: {b} reaches {} but {} reaches {} (relative difference {rel:.2e})",
                                model.name,
                                r.objective,
                                f.backend,
                                f.objective
                            );
                        }
                    }
                }
            }
        }
    }
    let expected = FINDINGS
        .iter()
        .filter(|f| backends.iter().any(|b| b.as_str() == f.2))
        .count();
    assert_eq!(
        seen_findings, expected,
        "every listed finding was exercised"
    );
}
