//! The collocation points are evaluated on several threads on large grids;
//! the values must be the same, bit for bit, as on one thread.

mod common;
use common::model;
use nlp::Nlp;
use optcon::{transcribe, GridOverride};
use tfe::Criterion;

#[test]
fn two_threads_give_the_values_of_one() {
    let m = model("gait_consistent");
    let grid = GridOverride {
        nt: Some(300),
        nk: Some(301),
    };
    let mut serial = transcribe(&m, &m.problem, Criterion::Ct, grid).unwrap();
    let mut parallel = transcribe(&m, &m.problem, Criterion::Ct, grid).unwrap();
    serial.set_threads(1);
    parallel.set_threads(2);
    let (n, rows) = (serial.n_vars(), serial.n_constraints());
    let mut z = vec![0.0; n];
    serial.initial_point(&mut z);
    for (k, x) in z.iter_mut().enumerate() {
        *x += 1e-3 * ((k * 7919) % 101) as f64;
    }
    let lambda: Vec<f64> = (0..rows)
        .map(|i| ((i * 104729) % 37) as f64 - 18.0)
        .collect();

    let (mut a, mut b) = (vec![0.0; rows], vec![0.0; rows]);
    serial.constraints(&z, &mut a).unwrap();
    parallel.constraints(&z, &mut b).unwrap();
    assert_eq!(a, b, "constraints");

    let nj = serial.jacobian_structure().len();
    let (mut a, mut b) = (vec![0.0; nj], vec![0.0; nj]);
    serial.jacobian_values(&z, &mut a).unwrap();
    parallel.jacobian_values(&z, &mut b).unwrap();
    assert_eq!(a, b, "Jacobian");

    let nh = serial.hessian_structure().len();
    let (mut a, mut b) = (vec![0.0; nh], vec![0.0; nh]);
    serial.hessian_values(&z, 0.7, &lambda, &mut a).unwrap();
    parallel.hessian_values(&z, 0.7, &lambda, &mut b).unwrap();
    assert_eq!(a, b, "Hessian");
    assert!(a.iter().any(|v| *v != 0.0));
}
