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

/// Ipopt only: SLSQP is dense (the fine grid is beyond its size limit), and
/// the SQP started this way stalls next to the solution (a finding: its QP
/// multipliers do not meet the tolerance; see the issue notes).
#[test]
#[cfg(feature = "ipopt")]
fn a_warm_fine_solve_matches_the_cold_one_in_fewer_iterations() {
    let m = model("arm_sagittal");
    let b = optcon::Backend::Ipopt;
    let coarse = solve_case(&case(&m, b, 32)).unwrap();
    assert!(coarse.run.succeeded(), "coarse: {}", coarse.run.status);
    let cold = solve_case(&case(&m, b, 128)).unwrap();
    let warm = solve_case_from(&case(&m, b, 128), Some(&coarse)).unwrap();
    assert!(cold.run.succeeded() && warm.run.succeeded());
    assert_eq!(warm.run.continued_from, Some(32));
    assert_eq!(cold.run.continued_from, None);
    let rel = (warm.run.objective - cold.run.objective).abs() / cold.run.objective;
    assert!(
        rel < 1e-6,
        "warm {} vs cold {}",
        warm.run.objective,
        cold.run.objective
    );
    assert!(
        warm.run.iterations < cold.run.iterations,
        "warm {} iterations, cold {}",
        warm.run.iterations,
        cold.run.iterations
    );
    assert!(warm.run.jac_nnz > 0 && warm.run.hess_nnz > 0);
}
