//! L-BFGS mode solves HS071 without ever asking for the Hessian.
mod common;

use common::{assert_hs071_optimum, Callback, Hs071};
use nlp::{HessianMode, Options, Solver, StatusKind};

#[test]
fn limited_memory_hessian_solves_hs071() {
    let problem = Hs071::new();
    let options = Options {
        hessian: HessianMode::LimitedMemory,
        ..Options::default()
    };
    let s = ipopt::Ipopt.solve(&problem, &options).unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
    assert_hs071_optimum(&s.x, s.objective, 1e-5);
    assert_eq!(problem.calls(Callback::Hessian), 0);
}
