//! Every available backend on every model and criterion of the shipped
//! files: the solve converges, and the reported numbers are consistent.

mod common;
use common::{available_backends, model_files, options};
use optcon::{solve_case, Case, GridOverride};
use tfe::Criterion;

#[test]
fn every_backend_solves_every_model_and_criterion() {
    let backends = available_backends();
    if backends.is_empty() {
        eprintln!("no backend is available in this build: nothing to conform");
        return;
    }
    for b in backends {
        for path in model_files() {
            let model = mechanics::load(&path).unwrap();
            for name in &model.problem.criteria {
                let criterion: Criterion = name.parse().unwrap();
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
                let r = &s.run;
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
            }
        }
    }
}
