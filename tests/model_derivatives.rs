//! For every model file: the NLP's gradient, Jacobian and Hessian of the
//! Lagrangian against central differences, at perturbed points around the
//! starting guess, with every criterion weighted in.

mod common;
use common::{model_files, Lcg};
use nlp::{check_derivatives, CheckOptions, Nlp};
use optcon::{model::transcribe_weighted, GridOverride};
use tfe::Criterion;

#[test]
fn every_model_has_exact_derivatives() {
    let mut checked = 0;
    for path in model_files() {
        let model = mechanics::load(&path).unwrap();
        let mut specs = vec![model.problem.clone()];
        specs.extend(
            model
                .problem
                .variants
                .iter()
                .map(|v| model.problem.with_variant(v)),
        );
        for spec in specs {
            let weights: Vec<(Criterion, f64)> = Criterion::ALL
                .iter()
                .map(|&c| (c, spec.weights.get(c.as_str()).unwrap()))
                .collect();
            // A coarse grid keeps the dense finite differences cheap; the
            // element kernels are the same on every grid.
            let grid = GridOverride {
                nt: Some(6),
                nk: Some(5),
            };
            let t = transcribe_weighted(&model, &spec, &weights, grid)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let mut rng = Lcg(17);
            let mut z = vec![0.0; t.n_vars()];
            t.initial_point(&mut z);
            for x in z.iter_mut() {
                *x += 0.3 * rng.next();
            }
            let lambda: Vec<f64> = (0..t.n_constraints()).map(|_| rng.next()).collect();
            let r = check_derivatives(
                &t,
                &z,
                &lambda,
                &CheckOptions {
                    step: 1e-6,
                    obj_factor: 0.8,
                },
            )
            .unwrap();
            assert!(r.passed(1e-6), "{}:\n{r}", path.display());
            checked += 1;
        }
    }
    assert!(checked >= 2);
}
