//! The thesis' sagittal arm (§3.1) end to end with every available backend.

mod common;
use common::{available_backends, model, options, reference_backend};
use optcon::tables::colinearity;
use optcon::{solve_case, Case, GridOverride, Run};
use tfe::Criterion;

fn solve(backend: optcon::Backend, criterion: Criterion, variant: Option<&str>) -> optcon::Solved {
    let m = model("arm_sagittal");
    let v = variant.map(|name| {
        m.problem
            .variants
            .iter()
            .find(|v| v.name == name)
            .unwrap()
            .clone()
    });
    let case = Case {
        model: &m,
        variant: v.as_ref(),
        criterion,
        backend,
        grid: GridOverride::default(),
        starts: 1,
        options: options(),
        progress: optcon::progress::Progress::Quiet,
        force: false,
    };
    solve_case(&case).unwrap()
}

#[test]
fn each_criterion_minimises_its_own_term() {
    for b in available_backends() {
        let runs: Vec<Run> = Criterion::ALL
            .iter()
            .map(|&c| solve(b, c, None).run)
            .collect();
        for r in &runs {
            assert!(r.succeeded(), "{}: {}", r.criterion, r.status);
            assert_eq!((r.n_vars, r.n_constraints), (198, 128));
        }
        // The comparison table: each criterion's own term is the smallest of its column.
        for (k, c) in Criterion::ALL.iter().enumerate() {
            let own = runs[k].costs.to_array()[k];
            for other in &runs {
                let v = other.costs.to_array()[k];
                assert!(
                    own <= v * (1.0 + 1e-9),
                    "{b}: Π_{c} of α_{c} ({own}) exceeds that of α_{} ({v})",
                    other.criterion
                );
            }
        }
        // Colinearity: symmetric, unit diagonal, entries in (0, 1].
        let refs: Vec<&Run> = runs.iter().collect();
        let g = colinearity(&refs).unwrap();
        for i in 0..5 {
            assert!((g.matrix[i][i] - 1.0).abs() < 1e-12);
            for j in 0..5 {
                assert!((g.matrix[i][j] - g.matrix[j][i]).abs() < 1e-12);
                assert!(g.matrix[i][j] > 0.0 && g.matrix[i][j] <= 1.0 + 1e-12);
            }
        }
    }
}

#[test]
fn the_solution_meets_its_boundary_values_and_bounds() {
    for b in reference_backend() {
        let s = solve(b, Criterion::Cc, None);
        let g = *s.problem.grid();
        let (q0, v0, _) = s.problem.state_at(&s.solution.x, 0.0);
        let (q1, v1, _) = s.problem.state_at(&s.solution.x, g.duration);
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
        assert!(close(&q0, &[0.0, 0.0]) && close(&v0, &[0.0, 0.0]));
        assert!(close(&q1, &[0.0, std::f64::consts::FRAC_PI_2]) && close(&v1, &[0.0, 0.0]));
        // Torque bounds and the elbow restriction hold (to Ipopt's bound relaxation).
        for k in 0..g.nk {
            let c = &s.run.C[k * 2..k * 2 + 2];
            assert!(
                c[0] >= -3.98 - 1e-6
                    && c[0] <= 13.0 + 1e-6
                    && c[1] >= -7.65 - 1e-6
                    && c[1] <= 5.69 + 1e-6,
                "{c:?}"
            );
        }
        for j in 0..=g.nt {
            let q1 = s.run.Q[4 * j];
            assert!((-1e-6..=3.0 * std::f64::consts::PI / 4.0 + 1e-6).contains(&q1));
        }
        // The force norm is the thesis' Eq. 2.22.
        assert!((s.run.force_norm - (2.0 * s.run.costs.cc / 0.5).sqrt()).abs() < 1e-12);
    }
}

#[test]
fn zero_end_accelerations_with_the_torque_bounds_are_reported_infeasible() {
    // The reference and the SQP, which is always built.
    let mut backends = reference_backend();
    if !backends.contains(&optcon::Backend::Sqp) {
        backends.push(optcon::Backend::Sqp);
    }
    for b in backends {
        let s = solve(b, Criterion::Cc, Some("zero_end_acc"));
        assert!(!s.run.succeeded(), "{b}: {}", s.run.status);
        assert_eq!(
            s.run.status, "infeasible",
            "{b}: {} ({})",
            s.run.status, s.run.raw_status
        );
        assert!(s.run.max_violation > 1e-3);
        assert_eq!(s.run.n_constraints, 128 + 4);
    }
}

#[test]
fn without_the_torque_bounds_the_zero_acceleration_variant_solves() {
    let mut m = model("arm_sagittal");
    m.problem.control_bounds = false;
    m.problem.zero_end_accelerations = true;
    for b in reference_backend() {
        let case = Case {
            model: &m,
            variant: None,
            criterion: Criterion::Cc,
            backend: b,
            grid: GridOverride::default(),
            starts: 1,
            options: options(),
            progress: optcon::progress::Progress::Quiet,
            force: false,
        };
        let s = solve_case(&case).unwrap();
        assert!(s.run.succeeded(), "{b}: {}", s.run.status);
        // Holding the straight arm horizontal at T needs ≈15.56 N m at the shoulder.
        let c_end = s.run.C[s.run.C.len() - 1];
        assert!(
            (c_end - 15.56).abs() < 0.05,
            "final shoulder torque {c_end}"
        );
    }
}

#[test]
fn a_multistart_keeps_the_best_and_counts_optima() {
    let m = model("arm_sagittal");
    for b in reference_backend() {
        let case = Case {
            model: &m,
            variant: None,
            criterion: Criterion::Ct,
            backend: b,
            grid: GridOverride::default(),
            starts: 3,
            options: options(),
            progress: optcon::progress::Progress::Quiet,
            force: false,
        };
        let s = solve_case(&case).unwrap();
        let single = solve(b, Criterion::Ct, None);
        assert_eq!(s.run.starts, 3);
        assert!(s.run.distinct_optima >= 1 && s.run.distinct_optima <= 3);
        assert!(s.run.objective <= single.run.objective * (1.0 + 1e-9));
    }
}
