//! The observer sees every objective evaluation and can stop the solve.
mod common;

use std::ops::ControlFlow;

use common::Hs071;
use nlp::{IterInfo, Options, Solver, StatusKind};

#[test]
fn an_observer_that_breaks_at_evaluation_3_gives_user_stop() {
    let mut seen: Vec<IterInfo> = Vec::new();
    let mut observer = |info: &IterInfo| {
        seen.push(*info);
        if info.iteration == 3 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let s = nlopt::Slsqp
        .solve_observed(&Hs071::new(), &Options::default(), &mut observer)
        .unwrap();
    assert_eq!(s.status.kind, StatusKind::UserStop, "{:?}", s.status);
    assert_eq!(
        (s.status.raw_code, s.status.raw_name.as_str()),
        (-5, "NLOPT_FORCED_STOP")
    );
    assert_eq!(
        s.status.message,
        "the observer stopped the solve at evaluation 3"
    );
    assert_eq!(s.iterations, 3);
    let iterations: Vec<usize> = seen.iter().map(|i| i.iteration).collect();
    assert_eq!(iterations, vec![1, 2, 3]);
    // Evaluation 1 is the starting point (1, 5, 5, 1): f = 16, and
    // g1 = 52 against 40.
    assert_eq!(seen[0].objective, 16.0);
    assert_eq!(seen[0].infeasibility, 12.0);
    assert!(seen[0].step.is_nan());
    assert!(seen[1..].iter().all(|i| i.step > 0.0));
    assert!(seen
        .iter()
        .all(|i| !i.restoration && i.dual_infeasibility.is_nan() && i.infeasibility >= 0.0));
}

#[test]
fn a_passive_observer_sees_every_evaluation() {
    let mut last: Option<IterInfo> = None;
    let mut count = 0usize;
    let mut observer = |info: &IterInfo| {
        count += 1;
        last = Some(*info);
        ControlFlow::Continue(())
    };
    let s = nlopt::Slsqp
        .solve_observed(&Hs071::new(), &Options::default(), &mut observer)
        .unwrap();
    assert_eq!(s.status.kind, StatusKind::Solved);
    assert_eq!(count, s.iterations, "one report per objective evaluation");
    let last = last.unwrap();
    assert_eq!(last.iteration, s.iterations);
    assert!(last.infeasibility < 1e-6, "{last:?}");
}
