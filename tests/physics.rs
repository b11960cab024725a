//! The chain dynamics of every shipped model: a free chain conserves energy
//! in a forward simulation (the model's own inverse dynamics inverted), and
//! static torques match hand calculations for one posture of each model.

mod common;
use common::{model, model_files};
use mechanics::Chain;

/// q̈ = M(q)⁻¹ (−f(q, v)) from the inverse dynamics: M's columns are
/// ID(q, 0, e_k) − ID(q, 0, 0), f = ID(q, v, 0).
fn free_acceleration(chain: &Chain, q: &[f64], v: &[f64]) -> Vec<f64> {
    let n = q.len();
    let zero = vec![0.0; n];
    let mut base = vec![0.0; n];
    chain.inverse_dynamics(q, &zero, &zero, &mut base);
    let mut m = vec![0.0; n * n];
    let mut col = vec![0.0; n];
    for k in 0..n {
        let mut e = zero.clone();
        e[k] = 1.0;
        chain.inverse_dynamics(q, &zero, &e, &mut col);
        for i in 0..n {
            m[i * n + k] = col[i] - base[i];
        }
    }
    let mut f = vec![0.0; n];
    chain.inverse_dynamics(q, v, &zero, &mut f);
    tfe::solve_dense(m, f.iter().map(|x| -x).collect(), n)
}

#[test]
fn a_free_chain_conserves_energy() {
    for path in model_files() {
        let chain = mechanics::load(&path).unwrap().chain;
        let n = chain.n_dof();
        let mut q: Vec<f64> = (0..n).map(|i| 0.3 + 0.7 * i as f64).collect();
        let mut v: Vec<f64> = (0..n).map(|i| 1.0 - 0.5 * i as f64).collect();
        let e0 = chain.energy(&q, &v);
        let dt = 1e-4;
        for _ in 0..3000 {
            // Classical Runge–Kutta on (q, v).
            let k1 = (v.clone(), free_acceleration(&chain, &q, &v));
            let mid = |k: &(Vec<f64>, Vec<f64>), h: f64| -> (Vec<f64>, Vec<f64>) {
                (
                    q.iter().zip(&k.0).map(|(a, b)| a + h * b).collect(),
                    v.iter().zip(&k.1).map(|(a, b)| a + h * b).collect(),
                )
            };
            let s2 = mid(&k1, 0.5 * dt);
            let k2 = (s2.1.clone(), free_acceleration(&chain, &s2.0, &s2.1));
            let s3 = mid(&k2, 0.5 * dt);
            let k3 = (s3.1.clone(), free_acceleration(&chain, &s3.0, &s3.1));
            let s4 = mid(&k3, dt);
            let k4 = (s4.1.clone(), free_acceleration(&chain, &s4.0, &s4.1));
            for i in 0..n {
                q[i] += dt / 6.0 * (k1.0[i] + 2.0 * k2.0[i] + 2.0 * k3.0[i] + k4.0[i]);
                v[i] += dt / 6.0 * (k1.1[i] + 2.0 * k2.1[i] + 2.0 * k3.1[i] + k4.1[i]);
            }
        }
        let e1 = chain.energy(&q, &v);
        let kinetic_scale = e0.abs().max(1.0);
        assert!(
            (e1 - e0).abs() < 1e-8 * kinetic_scale,
            "{}: energy {e0} -> {e1}",
            path.display()
        );
        assert!(
            v.iter().any(|x| x.abs() > 1e-3),
            "{}: the chain did move",
            path.display()
        );
    }
}

fn static_torques(name: &str, q_deg: &[f64]) -> Vec<f64> {
    let m = model(name);
    let q: Vec<f64> = q_deg.iter().map(|d| d.to_radians()).collect();
    let n = q.len();
    let mut id = vec![0.0; n];
    m.chain
        .inverse_dynamics(&q, &vec![0.0; n], &vec![0.0; n], &mut id);
    // Joint torques c with E_c c = ID (square E_c here).
    let nc = m.actuation.n_controls();
    assert_eq!(nc, n, "{name}: square actuation expected");
    tfe::solve_dense(m.actuation.matrix.clone(), id, n)
}

fn close(a: &[f64], b: &[f64], what: &str) {
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x - y).abs() < 1e-9 * 1f64.max(y.abs()),
            "{what}: {a:?} vs {b:?}"
        );
    }
}

#[test]
fn static_torques_match_hand_calculations() {
    // Horizontal arm: no gravity, no load: nothing to hold.
    close(
        &static_torques("arm_horizontal_large", &[40.0, 70.0]),
        &[0.0, 0.0],
        "horizontal arm",
    );

    // High jump, foot flat (0°) with everything above it vertical: the weight
    // of shank, thigh and HAT acts 0.175 m from the toe, the foot's 0.095 m.
    // Only the foot's generalised force (the passive toe's moment) is non-zero:
    // Q1 = g (m_foot 0.095 + m_above 0.175); knee, hip and ankle hold nothing.
    let m = model("high_jump");
    let q: Vec<f64> = [0.0f64, 90.0, 90.0, 90.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let mut id = vec![0.0; 4];
    m.chain.inverse_dynamics(&q, &[0.0; 4], &[0.0; 4], &mut id);
    let q1 = 9.81 * (2.2 * 0.095 + (7.5 + 15.15 + 51.22) * 0.175);
    close(&id, &[q1, 0.0, 0.0, 0.0], "high jump");

    // Gait: stance leg up, swing thigh and shank hanging, foot horizontal
    // forward: only the ankle holds the foot, m g lc = 0.522 · 9.81 · 0.0277,
    // and every joint between the foot and the ground carries that moment.
    let foot = 0.522 * 9.81 * 0.5 * 0.0554;
    close(
        &static_torques("gait", &[90.0, 270.0, 270.0, 0.0]),
        &[foot; 4],
        "gait",
    );

    // Weightlifting: all segments vertical, forearm horizontal forward: each
    // joint below the elbow lies on one vertical line, so each holds the
    // forearm's moment m g lc.
    let forearm = 1.54 * 9.81 * 0.682 * 0.256;
    close(
        &static_torques("weightlifting", &[90.0, 90.0, 90.0, 90.0, 0.0]),
        &[forearm; 5],
        "weightlifting",
    );

    // Muscles: Table 3.1's maximal moments are MA × PCSA × 330 kPa (BICL: 5.28
    // and 1.05 N m, the table's rounding: 5.287 and 1.048).
    let m = model("arm_sagittal_muscles");
    let bicl = m.actuation.names.iter().position(|n| n == "BICL").unwrap();
    let nc = m.actuation.n_controls();
    assert!((m.actuation.matrix[bicl] * 330.0 - 5.28).abs() < 0.01);
    assert!((m.actuation.matrix[nc + bicl] * 330.0 - 1.05).abs() < 0.01);
}
