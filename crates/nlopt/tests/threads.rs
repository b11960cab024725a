//! Many threads solving at once, without a lock, all succeed: NLopt 2.7's
//! SLSQP keeps its state in the optimiser and on the stack.
mod common;

use std::sync::{Arc, Barrier};

use common::chain::Chain;
use common::{assert_hs071_optimum, Hs071};
use nlp::{Options, Solver, StatusKind};

#[test]
fn eight_threads_solving_hs071_repeatedly_all_succeed() {
    let reference = nlopt::Slsqp
        .solve(&Hs071::new(), &Options::default())
        .unwrap();
    let handles: Vec<_> = (0..8)
        .map(|_| {
            let reference = reference.clone();
            std::thread::spawn(move || {
                (0..25)
                    .map(|_| {
                        let s = nlopt::Slsqp
                            .solve(&Hs071::new(), &Options::default())
                            .unwrap();
                        assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
                        assert_hs071_optimum(&s.x, s.objective, 1e-6);
                        // Deterministic: the same iterates as a lone solve.
                        assert_eq!(s.x, reference.x);
                        assert_eq!(s.iterations, reference.iterations);
                    })
                    .count()
            })
        })
        .collect();
    let solved: usize = handles
        .into_iter()
        .map(|h| h.join().expect("a solving thread panicked"))
        .sum();
    assert_eq!(solved, 200);
}

#[test]
fn the_chain_fixture_derivatives_are_right() {
    let x: Vec<f64> = (0..10).map(|i| 0.1 * i as f64 - 0.3).collect();
    let r = nlp::check_derivatives(
        &Chain { n: 10 },
        &x,
        &[0.4, -0.2, 0.3, 0.1, -0.5],
        &nlp::CheckOptions::default(),
    )
    .unwrap();
    assert!(r.passed(1e-6), "{r}");
}

#[test]
fn eight_overlapping_medium_solves_match_a_lone_solve_bit_for_bit() {
    // Each solve takes tens of milliseconds, so the eight truly overlap.
    let problem = Chain { n: 120 };
    let reference = nlopt::Slsqp.solve(&problem, &Options::default()).unwrap();
    assert_eq!(
        reference.status.kind,
        StatusKind::Solved,
        "{:?}",
        reference.status
    );
    let start = Arc::new(Barrier::new(8));
    let handles: Vec<_> = (0..8)
        .map(|_| {
            let start = Arc::clone(&start);
            std::thread::spawn(move || {
                start.wait();
                (0..3)
                    .map(|_| nlopt::Slsqp.solve(&problem, &Options::default()).unwrap())
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    for h in handles {
        for s in h.join().expect("a solving thread panicked") {
            assert_eq!(s.status, reference.status);
            assert_eq!(s.x, reference.x);
            assert_eq!(s.iterations, reference.iterations);
        }
    }
}
