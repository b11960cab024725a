//! The conformance suite: every available backend on every shipped model and
//! criterion small enough for it (by the backend's own capabilities). Each
//! solve converges and meets its constraints; every backend after the first
//! (the reference) reaches the reference's objective. Adding a backend to
//! `Backend::ALL` adds it here.

mod common;
use common::{available_backends, model_files, options};
use nlp::Nlp;
use optcon::{solve_case, Case, GridOverride, Run};
use tfe::Criterion;

/// Relative objective agreement asked of every backend against the reference.
const OBJECTIVE_TOL: f64 = 1e-6;

fn fits(backend: optcon::Backend, n_vars: usize) -> bool {
    let caps = backend.solver().expect("available").capabilities();
    caps.max_vars.is_none_or(|m| n_vars <= m)
}

#[test]
fn every_backend_solves_every_model_and_criterion() {
    let backends = available_backends();
    assert!(
        !backends.is_empty() || cfg!(not(feature = "ipopt")),
        "no backend is available in this build"
    );
    for path in model_files() {
        let model = mechanics::load(&path).unwrap();
        for name in &model.problem.criteria {
            let criterion: Criterion = name.parse().unwrap();
            let n_vars =
                optcon::transcribe(&model, &model.problem, criterion, GridOverride::default())
                    .unwrap()
                    .n_vars();
            let mut reference: Option<Run> = None;
            for &b in &backends {
                if !fits(b, n_vars) {
                    eprintln!(
                        "{} {name}: {n_vars} variables is beyond {b}'s size limit; not run",
                        model.name
                    );
                    continue;
                }
                let case = Case {
                    model: &model,
                    variant: None,
                    criterion,
                    backend: b,
                    grid: GridOverride::default(),
                    starts: 1,
                    options: options(),
                    progress: false,
                    force: false,
                };
                let s = solve_case(&case).unwrap();
                let r = s.run;
                assert!(
                    r.succeeded(),
                    "{} {name} {b}: {} ({}) {}",
                    model.name,
                    r.status,
                    r.raw_status,
                    r.status_message
                );
                assert!(
                    r.max_violation < 1e-6,
                    "{} {name} {b}: violation {}",
                    model.name,
                    r.max_violation
                );
                let alpha = model.problem.weights.get(name).unwrap();
                let own = r.costs.to_array()[criterion.index()];
                assert!(
                    (r.objective - alpha * own).abs() <= 1e-9 * r.objective.abs().max(1e-12),
                    "{}: objective {} vs α·Π {}",
                    model.name,
                    r.objective,
                    alpha * own
                );
                assert_eq!(r.Q.len() + r.C.len(), r.n_vars);
                match &reference {
                    None => reference = Some(r),
                    Some(f) => {
                        let rel = (r.objective - f.objective).abs() / f.objective.abs().max(1e-12);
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
