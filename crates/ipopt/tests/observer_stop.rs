//! The observer sees every iteration and can stop the solve.
mod common;

use std::ops::ControlFlow;

use common::Hs071;
use nlp::{IterInfo, Options, Solver, StatusKind};

#[test]
fn an_observer_that_breaks_at_iteration_3_gives_user_stop() {
    let mut seen: Vec<IterInfo> = Vec::new();
    let mut observer = |info: &IterInfo| {
        seen.push(*info);
        if info.iteration == 3 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let s = ipopt::Ipopt
        .solve_observed(&Hs071::new(), &Options::default(), &mut observer)
        .unwrap();
    assert_eq!(s.status.kind, StatusKind::UserStop, "{:?}", s.status);
    assert_eq!(
        (s.status.raw_code, s.status.raw_name.as_str()),
        (5, "User_Requested_Stop")
    );
    assert_eq!(s.iterations, 3);
    let iterations: Vec<usize> = seen.iter().map(|i| i.iteration).collect();
    assert_eq!(iterations, vec![0, 1, 2, 3]);
    // Iteration 0 is the starting point (1, 5, 5, 1) pushed inside its
    // bounds: f ≈ 16.1 and g1 ≈ 51.2 against 40 (Ipopt's own log of hs071).
    assert!((seen[0].objective - 16.11).abs() < 0.01, "{:?}", seen[0]);
    assert!((seen[0].infeasibility - 11.2).abs() < 0.1, "{:?}", seen[0]);
    assert!(seen
        .iter()
        .all(|i| !i.restoration && i.dual_infeasibility.is_finite()));
    assert!(seen[1..].iter().all(|i| i.step > 0.0 && i.step <= 1.0));
}

#[test]
fn a_passive_observer_sees_every_iteration() {
    let mut count = 0usize;
    let mut observer = |_: &IterInfo| {
        count += 1;
        ControlFlow::Continue(())
    };
    let s = ipopt::Ipopt
        .solve_observed(&Hs071::new(), &Options::default(), &mut observer)
        .unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved);
    assert_eq!(count, s.iterations + 1, "iterations 0..=last");
}
