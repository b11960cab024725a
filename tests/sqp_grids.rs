//! The pure-Rust SQP beyond the conformance suite's N_t = 16: cold solves on
//! the thesis grid and finer. The sagittal arm's α_cc at N_t = 512 used to
//! end "QP failed at a feasible point"; α_qj and the consistent gait, solved
//! before, stepped in place at their optima until the iteration limit under
//! some of the QP starting points tried while mending that.

mod common;
use common::{available_backends, model, options, solve_run};
use optcon::{Backend, Run};
use tfe::Criterion;

fn solve(backend: Backend, name: &str, criterion: Criterion, nt: usize) -> Run {
    solve_run(&model(name), None, criterion, backend, nt, options())
}

/// The SQP solves, and agrees with Ipopt (where this build has it) to 1e-6.
fn check(name: &str, criterion: Criterion, nt: usize, max_iterations: usize) {
    let sqp = solve(Backend::Sqp, name, criterion, nt);
    let what = format!("{name} {criterion} at N_t = {nt}");
    assert_eq!(
        sqp.status, "solved",
        "{what}: {} ({})",
        sqp.status, sqp.status_message
    );
    assert!(
        sqp.iterations <= max_iterations,
        "{what}: {} iterations",
        sqp.iterations
    );
    agrees_with_ipopt(&what, &sqp, || solve(Backend::Ipopt, name, criterion, nt));
}

/// Where this build has Ipopt, its solve (`ipopt`) succeeds and the SQP's
/// objective is within 1e-6 of its.
fn agrees_with_ipopt(what: &str, sqp: &Run, ipopt: impl FnOnce() -> Run) {
    if available_backends().contains(&Backend::Ipopt) {
        let ipopt = ipopt();
        assert!(ipopt.succeeded(), "{what}: Ipopt {}", ipopt.status);
        let rel = (sqp.objective - ipopt.objective).abs() / ipopt.objective.abs();
        assert!(
            rel <= 1e-6,
            "{what}: SQP {} against Ipopt {} ({rel:.1e})",
            sqp.objective,
            ipopt.objective
        );
    }
}

#[test]
fn the_sagittal_arm_solves_cold_at_n_t_512() {
    check("arm_sagittal", Criterion::Cc, 512, 30);
}

#[test]
fn the_jerk_criterion_and_the_consistent_gait_end_solved_on_the_thesis_grid() {
    check("arm_sagittal", Criterion::Qj, 32, 30);
    // The gait's bound relaxation in Ipopt (documented in the conformance
    // suite) keeps its objective 4e-6 from the SQP's: the status is the test.
    let gait = solve(Backend::Sqp, "gait_consistent", Criterion::Ct, 32);
    assert_eq!(
        gait.status, "solved",
        "gait_consistent: {}",
        gait.status_message
    );
    assert!(gait.iterations <= 30, "{} iterations", gait.iterations);
}

/// The SQP on the pure-Rust LDLᵀ takes the iterates it takes on SuiteSparse
/// (same AMD order, same unpivoted factorisation): the gait and the high
/// jump, which ended "infeasible" on the pure-Rust factorisation while it
/// regularised pivots of the wrong sign, solve on both to the same point.
#[test]
fn the_pure_rust_factorisation_takes_the_suitesparse_iterates() {
    for name in ["gait", "high_jump"] {
        let kinds: &[&str] = if cfg!(feature = "suitesparse") {
            &["native", "suitesparse"]
        } else {
            &["native"]
        };
        let runs: Vec<Run> = kinds
            .iter()
            .map(|kind| {
                let mut o = options();
                o.set_native(
                    "sqp",
                    "linear_solver",
                    nlp::NativeValue::Str(kind.to_string()),
                );
                let m = model(name);
                let nt = m.problem.nt;
                solve_run(&m, None, Criterion::Ct, Backend::Sqp, nt, o)
            })
            .collect();
        for run in &runs {
            assert_eq!(run.status, "solved", "{name}: {}", run.status_message);
        }
        if let [native, suitesparse] = &runs[..] {
            assert_eq!(native.iterations, suitesparse.iterations, "{name}");
            let rel =
                (native.objective - suitesparse.objective).abs() / suitesparse.objective.abs();
            assert!(
                rel <= 1e-12,
                "{name}: {} against {} ({rel:.1e})",
                native.objective,
                suitesparse.objective
            );
        }
    }
}

/// The two thesis cases that kept the pivoting factorisation from being the
/// default end solved on it: the jump with T = 0.4 s ended *acceptable*
/// while faces of the active-set QP were left inexact, and the muscle arm's
/// α_ct *infeasible* while its convexity test ran without the unpivoted
/// factorisations' static regularisation.
#[test]
fn the_cases_that_blocked_the_pivoting_default_end_solved_on_it() {
    let jump = model("high_jump");
    let nt = jump.problem.nt;
    let sqp = solve_run(
        &jump,
        Some("T0.4"),
        Criterion::Ct,
        Backend::Sqp,
        nt,
        options(),
    );
    assert_eq!(
        sqp.status, "solved",
        "high_jump T0.4: {}",
        sqp.status_message
    );
    agrees_with_ipopt("high_jump T0.4", &sqp, || {
        solve_run(
            &jump,
            Some("T0.4"),
            Criterion::Ct,
            Backend::Ipopt,
            nt,
            options(),
        )
    });
    let arm = model("arm_sagittal_muscles");
    let nt = arm.problem.nt;
    let run = solve_run(&arm, None, Criterion::Ct, Backend::Sqp, nt, options());
    assert_eq!(
        run.status, "solved",
        "arm_sagittal_muscles ct: {}",
        run.status_message
    );
}

/// Cold at N_t = 128 the high jump's first restoration steps (|d| near
/// 1e3) lead to iterates whose Lagrangian takes a shift of 1e9 to 1e10 to
/// be convex; under it the step QPs stalled, and the solve ended
/// infeasible after 302 iterations. The objective's Hessian takes its
/// place there (`OBJECTIVE_HESSIAN_SHIFT` in the sqp crate): 12 iterations.
#[test]
fn the_high_jump_solves_cold_at_n_t_128() {
    check("high_jump", Criterion::Ct, 128, 30);
}

/// The jerk criterion's weights grow as 1/h⁵: on the small horizontal arm at
/// N_t = 512 the SQP reaches the optimum in a few iterations, and then its
/// dual error sits at a round-off floor near 2e-5 with steps of 1e-9. It
/// stops as stalled (a numerical error, as Ipopt's there) after
/// `sqp::STALL_ITER` such iterations, at the optimum's objective, instead
/// of stepping in place to the iteration limit (3 000 iterations, 79 s).
#[test]
fn a_solve_at_a_round_off_floor_ends_stalled_instead_of_at_the_iteration_limit() {
    let run = solve(Backend::Sqp, "arm_horizontal_small", Criterion::Qj, 512);
    assert_eq!(run.status, "numerical_error", "{}", run.status_message);
    assert!(
        run.status_message
            .contains("feasible iterations without progress"),
        "{}",
        run.status_message
    );
    assert!(run.iterations <= 10 + sqp::STALL_ITER, "{}", run.iterations);
    assert!(run.max_violation <= 1e-8, "{}", run.max_violation);
    // At N_t = 128 the same solve ends acceptable at 8.275041e-4.
    let coarse = solve(Backend::Sqp, "arm_horizontal_small", Criterion::Qj, 128);
    assert!(coarse.succeeded(), "{}", coarse.status);
    let rel = (run.objective - coarse.objective).abs() / coarse.objective;
    assert!(rel < 1e-3, "{} against {}", run.objective, coarse.objective);
}
