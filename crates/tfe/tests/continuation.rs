//! Moving multipliers between grids, and the round-off floor of the rows.

mod common;
use common::Pendulum;
use nlp::{Multipliers, Nlp};
use tfe::{Criterion, Kind, ProblemBuilder, Transcription};

fn pendulum(nt: usize) -> Transcription<Pendulum> {
    let mut b = ProblemBuilder::new(Pendulum { omega2: 9.81 }, 0.8, nt, nt + 1).unwrap();
    b.weight(Criterion::Cc, 1.0);
    b.fix(0, 0, Kind::Value, 1.0)
        .unwrap()
        .fix(0, 0, Kind::Rate, 0.0)
        .unwrap();
    b.build().unwrap()
}

fn initial(p: &Transcription<Pendulum>) -> Vec<f64> {
    let mut x = vec![0.0; p.n_vars()];
    p.initial_point(&mut x);
    x
}

#[test]
fn the_round_off_floor_grows_as_one_over_h_squared() {
    let (coarse, fine) = (pendulum(16), pendulum(64));
    let a = coarse.residual_floor(&initial(&coarse)).unwrap();
    let b = fine.residual_floor(&initial(&fine)).unwrap();
    assert!(a > 0.0 && a < 1e-11, "{a}");
    assert!((12.0..20.0).contains(&(b / a)), "{}", b / a);
}

/// Multipliers that are `h` (or `h_c`) times a linear density in time, as a
/// converged discretisation's are.
fn densities(p: &Transcription<Pendulum>) -> Multipliers {
    let g = *p.grid();
    let f = |t: f64| 2.0 - 3.0 * t;
    let lambda = p
        .collocation_times()
        .iter()
        .map(|&t| g.h() * f(t))
        .collect();
    let mut z_lower = vec![0.0; g.n_vars()];
    let mut z_upper = vec![0.0; g.n_vars()];
    for j in 0..=g.nt {
        z_lower[g.q(j, 0, Kind::Value)] = g.h() * f(g.station_time(j));
        z_upper[g.q(j, 0, Kind::Rate)] = g.h() * (1.0 + f(g.station_time(j)));
    }
    for k in 0..g.nk {
        z_lower[g.c(k, 0)] = g.hc() * (0.5 + f(g.control_time(k)));
    }
    Multipliers {
        lambda,
        z_lower,
        z_upper,
    }
}

fn assert_close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
            "{what}[{i}]: {x} vs {y}"
        );
    }
}

#[test]
fn multipliers_move_as_densities_in_time() {
    let (coarse, fine) = (pendulum(8), pendulum(32));
    let moved = fine.regrid_multipliers(&coarse, &densities(&coarse));
    let expected = densities(&fine);
    // Linear densities are interpolated exactly inside the coarse Gauss
    // points; outside them the end values are held.
    let times = fine.collocation_times();
    let (first, last) = {
        let c = coarse.collocation_times();
        (c[0], *c.last().unwrap())
    };
    for (p, &t) in times.iter().enumerate() {
        let held = t.clamp(first, last);
        let want = fine.grid().h() * (2.0 - 3.0 * held);
        assert!((moved.lambda[p] - want).abs() < 1e-12, "λ[{p}] at t = {t}");
    }
    assert_close(&moved.z_lower, &expected.z_lower, "z_L");
    assert_close(&moved.z_upper, &expected.z_upper, "z_U");
    // Onto its own grid, nothing changes.
    let same = coarse.regrid_multipliers(&coarse, &densities(&coarse));
    assert_close(&same.lambda, &densities(&coarse).lambda, "λ, same grid");
}
