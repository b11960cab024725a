//! The collocation residuals: exact for polynomial motions, and converging at
//! the scheme's order for a nonlinear pendulum.

mod common;
use common::{DoubleIntegrator, Pendulum};
use nlp::Nlp;
use tfe::{Criterion, Kind, ProblemBuilder};

#[test]
fn a_double_integrator_with_cubic_motion_and_linear_force_has_zero_residuals() {
    let (m, nt) = (2.5, 8);
    let mut b = ProblemBuilder::new(DoubleIntegrator { mass: m, n: 1 }, 1.3, nt, nt + 1).unwrap();
    b.weight(Criterion::Cc, 1.0);
    b.fix(0, 0, Kind::Value, 0.0)
        .unwrap()
        .fix(0, 0, Kind::Rate, 0.0)
        .unwrap();
    let t = b.build().unwrap();
    let g = *t.grid();
    let p = |t: f64| {
        (
            0.2 - 0.4 * t + 1.1 * t * t - 0.6 * t * t * t,
            -0.4 + 2.2 * t - 1.8 * t * t,
            2.2 - 3.6 * t,
        )
    };
    let mut z = vec![0.0; g.n_vars()];
    for j in 0..=nt {
        let (q, v, _) = p(g.station_time(j));
        z[g.q(j, 0, Kind::Value)] = q;
        z[g.q(j, 0, Kind::Rate)] = v;
    }
    for k in 0..g.nk {
        z[g.c(k, 0)] = m * p(g.control_time(k)).2;
    }
    let mut r = vec![0.0; t.n_constraints()];
    t.constraints(&z, &mut r).unwrap();
    let worst = r.iter().fold(0.0f64, |w, x| w.max(x.abs()));
    assert!(worst < 1e-12, "largest residual {worst}");
}

/// Solves the collocation equations of a free pendulum (control fixed at 0)
/// from q(0) = q0, q̇(0) = 0 by Newton's method and returns q(T).
fn pendulum_end(nt: usize, duration: f64, q0: f64) -> f64 {
    let mut b = ProblemBuilder::new(Pendulum { omega2: 9.81 }, duration, nt, nt + 1).unwrap();
    b.weight(Criterion::Cc, 1.0);
    b.fix(0, 0, Kind::Value, q0)
        .unwrap()
        .fix(0, 0, Kind::Rate, 0.0)
        .unwrap();
    b.control_bounds(&[0.0], &[0.0]).unwrap();
    let t = b.build().unwrap();
    let g = *t.grid();
    let n = t.n_vars();
    let free: Vec<usize> = (2..g.n_q()).collect(); // everything but the initial state
    let mut z = vec![0.0; n];
    z[0] = q0;
    for j in 0..=nt {
        z[g.q(j, 0, Kind::Value)] = q0;
    }
    let structure = t.jacobian_structure();
    let m = t.n_constraints();
    assert_eq!(m, free.len());
    for _ in 0..30 {
        let mut r = vec![0.0; m];
        t.constraints(&z, &mut r).unwrap();
        if r.iter().fold(0.0f64, |w, x| w.max(x.abs())) < 1e-13 {
            break;
        }
        let mut vals = vec![0.0; structure.len()];
        t.jacobian_values(&z, &mut vals).unwrap();
        let mut dense = vec![0.0; m * m];
        for (&(row, col), v) in structure.iter().zip(&vals) {
            if let Some(c) = free.iter().position(|&f| f == col) {
                dense[row * m + c] += v;
            }
        }
        let dx = tfe::solve_dense(dense, r, m);
        for (c, &f) in free.iter().enumerate() {
            z[f] -= dx[c];
        }
    }
    z[g.q(nt, 0, Kind::Value)]
}

/// q(T) of the pendulum by classical Runge–Kutta with a tiny step.
fn reference_end(duration: f64, q0: f64) -> f64 {
    let steps = 200_000;
    let dt = duration / steps as f64;
    let f = |q: f64, v: f64| (v, -9.81 * q.sin());
    let (mut q, mut v) = (q0, 0.0);
    for _ in 0..steps {
        let k1 = f(q, v);
        let k2 = f(q + 0.5 * dt * k1.0, v + 0.5 * dt * k1.1);
        let k3 = f(q + 0.5 * dt * k2.0, v + 0.5 * dt * k2.1);
        let k4 = f(q + dt * k3.0, v + dt * k3.1);
        q += dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        v += dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
    }
    q
}

#[test]
fn a_nonlinear_pendulum_converges_at_fourth_order() {
    // Cubic Hermite collocated at two Gauss points per interval: global error O(h⁴).
    let (duration, q0) = (1.5, 1.2);
    let exact = reference_end(duration, q0);
    let errors: Vec<f64> = [4, 8, 16, 32]
        .iter()
        .map(|&nt| (pendulum_end(nt, duration, q0) - exact).abs())
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("errors {errors:?} observed orders {orders:?}");
    let last = orders[orders.len() - 1];
    assert!(
        (3.6..4.6).contains(&last),
        "observed order {last} (errors {errors:?})"
    );
    assert!(errors[3] < 1e-5);
}
