//! The SQP against the shared contract fixtures and small problems with
//! known answers, on every compiled factorisation.

use nlp::testing::{Hs071, F_STAR, X_STAR};
use nlp::{NativeValue, Options, Solver, StatusKind};

fn options(kind: sparse::Kind) -> Options {
    let mut o = Options {
        verbosity: 1,
        ..Options::default()
    };
    o.set_native(
        "sqp",
        "linear_solver",
        NativeValue::Str(kind.as_str().into()),
    );
    o
}

#[test]
fn hs071_is_solved_on_every_factorisation() {
    for kind in sparse::Kind::available() {
        let s = sqp::Sqp.solve(&Hs071::new(), &options(kind)).unwrap();
        assert_eq!(
            s.status.kind,
            StatusKind::Solved,
            "{kind:?}: {:?}",
            s.status
        );
        assert!(
            (s.objective - F_STAR).abs() < 1e-6,
            "{kind:?}: {}",
            s.objective
        );
        for (a, b) in s.x.iter().zip(X_STAR) {
            assert!((a - b).abs() < 1e-5, "{kind:?}: {:?}", s.x);
        }
        assert!(s.max_violation < 1e-8);
        println!("{kind:?}: {} iterations", s.iterations);
    }
}

/// A loose tolerance is taken as given: the step QPs' tolerance, at most
/// 1e-6 and at least a tenth of the solve's, once asked for a range from
/// 1e-4 down to 1e-6 at `tol` = 1e-3, which panicked.
#[test]
fn a_loose_tolerance_ends_near_the_optimum() {
    for tol in [1e-5, 1e-3, 1e-1] {
        let o = Options {
            tolerance: Some(tol),
            ..Options::default()
        };
        let s = sqp::Sqp.solve(&Hs071::new(), &o).unwrap();
        assert!(s.status.kind.is_success(), "{tol}: {:?}", s.status);
        assert!(
            (s.objective - F_STAR).abs() <= 1e-2 * F_STAR,
            "{tol}: {}",
            s.objective
        );
    }
}
