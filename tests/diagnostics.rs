//! A solve that does not converge ends with a status, never a panic or an
//! `Ok` that looks solved, and says in the model's terms what was wrong at
//! its last iterate.

mod common;
use common::{available_backends, options, reference_backend, solve_run};
use optcon::{Backend, Run};
use std::path::Path;
use tfe::Criterion;

fn solve(
    model: &mechanics::ModelFile,
    variant: Option<&str>,
    backend: Backend,
    options: nlp::Options,
) -> Run {
    solve_run(model, variant, Criterion::Cc, backend, 16, options)
}

fn arm_text() -> String {
    std::fs::read_to_string(optcon::resolve_model("arm_sagittal")).unwrap()
}

#[test]
fn an_infeasible_problem_names_the_violated_condition_and_the_saturated_control() {
    let arm = common::model("arm_sagittal");
    for b in reference_backend() {
        // Holding the straight arm still at the end needs about 15.6 N m at
        // the shoulder, above its 5.69 N m.
        let r = solve(&arm, Some("zero_end_acc"), b, options());
        assert!(!r.succeeded(), "{b}: {}", r.status);
        let text = r.diagnostics.join("\n");
        assert!(
            text.contains("zero acceleration of shoulder at t = T: residual"),
            "{b}: {text}"
        );
        assert!(
            text.contains("shoulder_torque sits at its upper bound (5.69)"),
            "{b}: {text}"
        );
        assert!(text.contains("hint: "), "{b}: {text}");
        // A success has none.
        let fine = solve(&arm, None, b, options());
        assert!(
            fine.succeeded() && fine.diagnostics.is_empty(),
            "{b}: {:?}",
            fine.diagnostics
        );
    }
}

#[test]
fn an_iteration_limit_is_a_status_with_a_hint() {
    let arm = common::model("arm_sagittal");
    for b in available_backends() {
        let mut o = options();
        o.max_iterations = Some(2);
        let r = solve(&arm, None, b, o);
        assert_eq!(r.status, "iteration_limit", "{b}: {}", r.status_message);
        assert!(
            r.diagnostics
                .iter()
                .any(|d| d.contains("hint: raise the limit")),
            "{b}: {:?}",
            r.diagnostics
        );
    }
}

#[test]
fn a_model_that_overflows_to_nan_ends_with_an_evaluation_error_naming_where() {
    // A forearm of 1e308 kg: its weight overflows, the inverse dynamics is NaN.
    let text = arm_text().replacen("mass = 1.1\n", "mass = 1e308\n", 1);
    let model = mechanics::parse(Path::new("heavy.toml"), &text).unwrap();
    for b in available_backends() {
        let r = solve(&model, None, b, options());
        assert_eq!(r.status, "evaluation_error", "{b}: {}", r.status_message);
        let text = r.diagnostics.join("\n");
        assert!(
            text.contains("non-finite value")
                && text.contains("at q = ")
                && text.contains("at interval 0, Gauss point 1"),
            "{b}: {text}"
        );
    }
}
