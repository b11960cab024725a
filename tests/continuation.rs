//! Grid continuation: a solution on a coarse grid, moved onto a finer one,
//! starts the fine solve at the fine solution's neighbourhood.

mod common;
use common::{model, options};
use optcon::{solve_case, solve_case_from, Case, GridOverride};
use tfe::Criterion;

fn case(m: &mechanics::ModelFile, backend: optcon::Backend, nt: usize) -> Case<'_> {
    Case {
        model: m,
        variant: None,
        criterion: Criterion::Cc,
        backend,
        grid: GridOverride {
            nt: Some(nt),
            nk: Some(nt + 1),
        },
        starts: 1,
        options: options(),
        progress: optcon::progress::Progress::Quiet,
        force: false,
    }
}

/// The warm and the cold solve reach the same objective, to 1e-6 relative.
fn assert_same_objective(warm: &optcon::Solved, cold: &optcon::Solved) {
    let (w, c) = (warm.run.objective, cold.run.objective);
    assert!((w - c).abs() / c.abs() < 1e-6, "warm {w} vs cold {c}");
}

/// The sagittal arm's α_cc at N_t = 128 with `backend`, started from its
/// solution at N_t = 32 with its multipliers (warm) and cold: both solved,
/// to the same objective, the warm one without falling back.
fn warm_and_cold(backend: optcon::Backend) -> (optcon::Solved, optcon::Solved) {
    let m = model("arm_sagittal");
    let coarse = solve_case(&case(&m, backend, 32)).unwrap();
    assert!(coarse.run.succeeded(), "coarse: {}", coarse.run.status);
    let cold = solve_case(&case(&m, backend, 128)).unwrap();
    let warm = solve_case_from(&case(&m, backend, 128), Some(&coarse)).unwrap();
    assert!(cold.run.succeeded() && warm.run.succeeded());
    assert_eq!(warm.run.continued_from, Some(32));
    assert_eq!(cold.run.continued_from, None);
    assert_same_objective(&warm, &cold);
    assert!(
        !warm.run.warnings.iter().any(|w| w.contains("solved again")),
        "{:?}",
        warm.run.warnings
    );
    (warm, cold)
}

/// With Ipopt (SLSQP is dense: the fine grid is beyond its size limit; the
/// SQP has a test of its own below).
#[test]
#[cfg(feature = "ipopt")]
fn a_warm_fine_solve_matches_the_cold_one_in_fewer_iterations() {
    let (warm, cold) = warm_and_cold(optcon::Backend::Ipopt);
    assert!(
        warm.run.iterations < cold.run.iterations,
        "warm {} iterations, cold {}",
        warm.run.iterations,
        cold.run.iterations
    );
    assert!(warm.run.jac_nnz > 0 && warm.run.hess_nnz > 0);
    // With the coarse multipliers Ipopt needs 12 (from the primal values alone: 21).
    assert!(
        warm.run.iterations <= 15,
        "{} iterations",
        warm.run.iterations
    );
}

/// The gait's optimum moves with the grid (426 at N_t = 32, 8635 at 128), so
/// the coarse multipliers mislead: the start with them stalls, and the solve
/// starts again from the primal values and says so.
#[test]
#[cfg(feature = "ipopt")]
fn a_misleading_warm_start_falls_back_to_the_primal_values() {
    let warm = misleading_warm_start(optcon::Backend::Ipopt);
    assert!(
        warm.run.warnings.iter().any(|w| w.contains("ended")),
        "{:?}",
        warm.run.warnings
    );
}

/// The SQP, each of whose iterations solves a whole QP, gives the start
/// with multipliers 5 iterations to cut its dual infeasibility a
/// hundredfold (it stays at 2.3e4 here), not 25.
#[test]
fn the_sqp_gives_up_a_misleading_warm_start_early() {
    let warm = misleading_warm_start(optcon::Backend::Sqp);
    assert!(
        warm.run
            .warnings
            .iter()
            .any(|w| w.contains("made no progress") && w.contains("in 5 iterations")),
        "{:?}",
        warm.run.warnings
    );
}

/// The consistent gait's α_ct at N_t = 128 with `backend`, started from its
/// solution at 32: it falls back to the primal values, says so, and ends
/// at the cold solve's objective.
fn misleading_warm_start(backend: optcon::Backend) -> optcon::Solved {
    let m = model("gait_consistent");
    let ct = |nt| Case {
        criterion: Criterion::Ct,
        ..case(&m, backend, nt)
    };
    let coarse = solve_case(&ct(32)).unwrap();
    let cold = solve_case(&ct(128)).unwrap();
    let warm = solve_case_from(&ct(128), Some(&coarse)).unwrap();
    assert!(warm.run.succeeded(), "{}", warm.run.status);
    assert_same_objective(&warm, &cold);
    assert!(
        warm.run
            .warnings
            .iter()
            .any(|w| w.contains("solved again from its primal values")),
        "{:?}",
        warm.run.warnings
    );
    warm
}

/// At N_t = 2048 the equilibrium rows cannot be evaluated to 1e-8 N m: the
/// tolerance is raised to their round-off floor, said in a warning, and the
/// solve ends "solved" instead of "acceptable".
#[test]
#[cfg(feature = "ipopt")]
fn the_constraint_tolerance_is_raised_to_the_round_off_floor() {
    let m = model("arm_sagittal");
    let fine = solve_case(&case(&m, optcon::Backend::Ipopt, 2048)).unwrap();
    assert_eq!(fine.run.status, "solved");
    let used = fine.run.constraint_tolerance.unwrap();
    assert!(used > 1e-8 && used < 1e-5, "{used}");
    assert!(
        fine.run
            .warnings
            .iter()
            .any(|w| w.contains("constraint tolerance raised from 1.0e-8")),
        "{:?}",
        fine.run.warnings
    );
    // On the thesis grid nothing changes.
    let coarse = solve_case(&case(&m, optcon::Backend::Ipopt, 32)).unwrap();
    assert_eq!(coarse.run.constraint_tolerance, Some(1e-8));
}

/// The SQP too: on the sagittal arm's α_cc the solve at N_t = 128 started
/// from N_t = 32 takes 4 iterations against 13 cold (at 512 and 2048 from
/// the grid below: 3 and 2; `bench --backend sqp --grid 32,128,512,2048
/// --continuation`).
#[test]
fn the_sqp_started_from_a_coarse_solution_needs_fewer_iterations() {
    let (warm, cold) = warm_and_cold(optcon::Backend::Sqp);
    assert!(
        2 * warm.run.iterations < cold.run.iterations,
        "warm {} iterations, cold {}",
        warm.run.iterations,
        cold.run.iterations
    );
}
