//! For every model file: the NLP's gradient, Jacobian and Hessian of the
//! Lagrangian against central differences, at perturbed points around the
//! starting guess, with every criterion weighted in.

mod common;
use common::{model_files, Lcg};
use nlp::{check_derivatives, CheckOptions, Nlp};
use optcon::{model::transcribe_weighted, GridOverride, ModelDynamics};
use tfe::{Criterion, Transcription};

/// `spec` of `model` transcribed with every criterion weighted in, on a
/// coarse grid: it keeps the dense checks cheap, and the element kernels
/// are the same on every grid.
fn coarse(
    model: &mechanics::ModelFile,
    spec: &mechanics::file::ProblemSpec,
    path: &std::path::Path,
) -> Transcription<ModelDynamics> {
    let weights: Vec<(Criterion, f64)> = Criterion::ALL
        .iter()
        .map(|&c| (c, spec.weights.get(c.as_str()).unwrap()))
        .collect();
    let grid = GridOverride {
        nt: Some(6),
        nk: Some(5),
    };
    transcribe_weighted(model, spec, &weights, grid)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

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
            let t = coarse(&model, &spec, &path);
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

/// The dense symmetric matrix of lower-triangle triplets (duplicates add).
fn dense(n: usize, structure: &[(usize, usize)], values: &[f64]) -> Vec<f64> {
    let mut h = vec![0.0; n * n];
    for (&(r, c), v) in structure.iter().zip(values) {
        h[r * n + c] += v;
        if r != c {
            h[c * n + r] += v;
        }
    }
    h
}

#[test]
fn every_models_convex_hessian_is_positive_semidefinite() {
    let (mut clipped, mut indefinite) = (0, 0);
    let files = model_files();
    for path in &files {
        let model = mechanics::load(path).unwrap();
        let t = coarse(&model, &model.problem, path);
        let (n, m) = (t.n_vars(), t.n_constraints());
        let structure = t.hessian_structure();
        let mut rng = Lcg(29);
        let mut z = vec![0.0; n];
        t.initial_point(&mut z);
        for x in z.iter_mut() {
            *x += 0.3 * rng.next();
        }
        let (mut exact, mut convex) = (vec![0.0; structure.len()], vec![0.0; structure.len()]);
        // Without multipliers only the criterion's own Hessian is left,
        // which is positive semidefinite: both are the same.
        let zero = vec![0.0; m];
        t.hessian_values(&z, 0.8, &zero, &mut exact).unwrap();
        assert!(t
            .convex_hessian_values(&z, 0.8, &zero, &mut convex)
            .unwrap());
        assert_eq!(exact, convex, "{}", path.display());
        // With multipliers of both signs the interval blocks are indefinite.
        let lambda: Vec<f64> = (0..m).map(|_| 10.0 * rng.next()).collect();
        t.hessian_values(&z, 0.8, &lambda, &mut exact).unwrap();
        assert!(t
            .convex_hessian_values(&z, 0.8, &lambda, &mut convex)
            .unwrap());
        let h = dense(n, &structure, &convex);
        let scale = h.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        // x'Mx on a random x, and whether it is negative beyond round-off
        // (relative to the largest value x'Mx can take).
        let mut negative_form = |m: &[f64]| {
            let x: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            let norm2: f64 = x.iter().map(|v| v * v).sum();
            let form: f64 = (0..n)
                .map(|r| x[r] * (0..n).map(|c| m[r * n + c] * x[c]).sum::<f64>())
                .sum();
            (form, form < -1e-12 * scale * norm2 * n as f64)
        };
        for _ in 0..50 {
            let (form, negative) = negative_form(&h);
            assert!(
                !negative,
                "{}: x'Hx = {form:e} (scale {scale:e})",
                path.display()
            );
        }
        // The same check finds the exact Hessian indefinite.
        let he = dense(n, &structure, &exact);
        let negative = (0..50).any(|_| negative_form(&he).1);
        indefinite += usize::from(negative);
        clipped += usize::from(exact != convex);
    }
    // Every model's dynamics are nonlinear in the state: its exact Hessian
    // is indefinite (so the check above has teeth) and clipping changed it.
    assert_eq!(clipped, files.len());
    assert_eq!(indefinite, files.len());
}
