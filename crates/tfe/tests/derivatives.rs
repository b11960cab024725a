//! The assembled Jacobian and Hessian of the Lagrangian against central
//! differences, with every kind of row present.

mod common;
use common::{Coupled, Lcg, PointProbe, Probe};
use nlp::{check_derivatives, CheckOptions, Nlp};
use tfe::{CollocationConstraint, Criterion, Kind, ProblemBuilder, Restriction, StationConstraint};

fn problem(nt: usize, nk: usize) -> tfe::Transcription<Coupled> {
    let mut b = ProblemBuilder::new(Coupled, 0.9, nt, nk).unwrap();
    // Every criterion at once, scaled as in the thesis so that no term swamps the others.
    for (c, w) in Criterion::ALL
        .into_iter()
        .zip([1.0, 1e-2, 1e-5, 1e-3, 1e-1])
    {
        b.weight(c, w);
    }
    for i in 0..2 {
        b.fix(0, i, Kind::Value, 0.1)
            .unwrap()
            .fix(0, i, Kind::Rate, 0.0)
            .unwrap();
    }
    b.fix(nt, 1, Kind::Value, 1.0).unwrap();
    b.zero_acceleration(false).zero_acceleration(true);
    b.restriction(Restriction {
        name: "q2 - q1 <= 2".into(),
        terms: vec![(1, 1.0), (0, -1.0)],
        lower: -5.0,
        upper: 2.0,
    })
    .unwrap();
    b.restriction(Restriction {
        name: "q1 >= -3".into(),
        terms: vec![(0, 1.0)],
        lower: -3.0,
        upper: f64::INFINITY,
    })
    .unwrap();
    b.station_constraint(StationConstraint {
        name: "probe".into(),
        function: Box::new(Probe),
        stations: vec![0, 1, nt],
        lower: vec![-1.0, -1.0],
        upper: vec![1.0, 1.0],
    })
    .unwrap();
    b.collocation_constraint(CollocationConstraint {
        name: "probe at Gauss points".into(),
        function: Box::new(PointProbe),
        lower: vec![-2.0],
        upper: vec![2.0],
    })
    .unwrap();
    b.build().unwrap()
}

#[test]
fn derivatives_match_central_differences() {
    for (nt, nk) in [(4, 5), (5, 3), (3, 8)] {
        let t = problem(nt, nk);
        let mut rng = Lcg(nt as u64);
        for _ in 0..3 {
            let z = rng.vec(t.n_vars(), 1.0);
            let lambda = rng.vec(t.n_constraints(), 1.0);
            let r = check_derivatives(
                &t,
                &z,
                &lambda,
                &CheckOptions {
                    step: 1e-6,
                    obj_factor: 0.7,
                },
            )
            .unwrap();
            assert!(r.passed(2e-6), "nt {nt} nk {nk}:\n{r}");
        }
    }
}

#[test]
fn structures_are_consistent() {
    let t = problem(4, 5);
    let n = t.n_vars();
    let hs = t.hessian_structure();
    let mut seen = std::collections::HashSet::new();
    for &(r, c) in &hs {
        assert!(r >= c && r < n, "({r}, {c})");
        assert!(seen.insert((r, c)), "duplicate hessian entry ({r}, {c})");
    }
    let js = t.jacobian_structure();
    let mut seen = std::collections::HashSet::new();
    for &(r, c) in &js {
        assert!(r < t.n_constraints() && c < n);
        assert!(seen.insert((r, c)), "duplicate jacobian entry ({r}, {c})");
    }
    // Equilibrium rows, 4 zero-acceleration rows, the two-term restriction at 5 stations, 3 × 2 probe rows, 8 Gauss-point rows.
    assert_eq!(t.n_constraints(), 2 * 2 * 4 + 4 + 5 + 6 + 8);
    assert!(t
        .row_name(0)
        .contains("equilibrium of q1, interval 0, Gauss point 1"));
    assert!(
        t.row_name(t.n_constraints() - 1).contains("probe"),
        "{}",
        t.row_name(t.n_constraints() - 1)
    );
}
