//! The chain's inverse dynamics against an independent route (the Lagrangian
//! differentiated by hyper-duals), and its AD derivatives against central
//! differences.

use mechanics::ad::{HyperDual, Real};
use mechanics::{Attachment, Chain, PointForce, PointMass, Segment};
use std::path::Path;

/// A small deterministic generator (no dependency).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| self.next() * scale).collect()
    }
}

fn arm() -> Chain {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/arm_sagittal.toml");
    mechanics::load(&root).expect("arm model loads").chain
}

/// Four segments, mixed relative and absolute angles, off-axis centres of
/// mass, point masses and forces: exercises every term of the recursion.
fn odd_chain() -> Chain {
    let seg = |name: &str, l: f64, m: f64, com: [f64; 2], i: f64| Segment {
        name: name.into(),
        length: l,
        mass: m,
        com,
        inertia: i,
    };
    Chain {
        coordinates: vec!["a".into(), "b".into(), "c".into(), "d".into()],
        segments: vec![
            seg("s0", 0.6, 5.8, [0.37, 0.02], 0.3),
            seg("s1", 0.27, 3.6, [0.12, -0.01], 0.027),
            seg("s2", 0.35, 1.7, [0.15, 0.0], 0.019),
            seg("s3", 0.055, 0.5, [0.03, 0.01], 0.0003),
        ],
        // s0 = a, s1 = a + b (relative), s2 = c (absolute), s3 = c - 2d + 0.3
        angle_map: vec![
            1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -2.0,
        ],
        angle_offset: vec![0.1, 0.1, -0.4, 0.3],
        base: [0.2, -0.1],
        gravity: [0.3, -9.81],
        point_masses: vec![PointMass {
            at: Attachment {
                segment: 3,
                local: [0.055, 0.0],
            },
            mass: 0.7,
        }],
        point_forces: vec![PointForce {
            at: Attachment {
                segment: 2,
                local: [0.2, 0.05],
            },
            force: [3.0, -12.0],
        }],
        points: vec![],
    }
}

/// d/dt ∂L/∂v − ∂L/∂q = ∂²L/∂v∂v a + ∂²L/∂v∂q v − ∂L/∂q, by hyper-duals.
fn lagrange_equations(chain: &Chain, q: &[f64], v: &[f64], a: &[f64]) -> Vec<f64> {
    let n = q.len();
    let x: Vec<f64> = q.iter().chain(v).copied().collect();
    let second = |r: usize, c: usize| -> HyperDual {
        let xs: Vec<HyperDual> = x
            .iter()
            .enumerate()
            .map(|(i, &xi)| {
                HyperDual::new(xi, f64::from(u8::from(i == r)), f64::from(u8::from(i == c)))
            })
            .collect();
        chain.lagrangian(&xs[..n], &xs[n..])
    };
    (0..n)
        .map(|j| {
            let mut e = 0.0;
            for k in 0..n {
                e += second(n + j, n + k).e12 * a[k] + second(n + j, k).e12 * v[k];
            }
            e - second(j, j).e1
        })
        .collect()
}

fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * 1f64.max(x.abs()).max(y.abs()),
            "{what}[{i}]: {x} vs {y}"
        );
    }
}

#[test]
fn inverse_dynamics_equal_the_lagrange_equations_at_random_states() {
    let mut rng = Lcg(7);
    for chain in [arm(), odd_chain()] {
        let n = chain.n_dof();
        for _ in 0..20 {
            let (q, v, a) = (rng.vec(n, 3.0), rng.vec(n, 5.0), rng.vec(n, 40.0));
            let mut id = vec![0.0; n];
            chain.inverse_dynamics(&q, &v, &a, &mut id);
            assert_close(
                &id,
                &lagrange_equations(&chain, &q, &v, &a),
                1e-11,
                "ID vs Lagrange",
            );
        }
    }
}

#[test]
fn the_straight_arm_held_horizontal_needs_the_hand_computed_moments() {
    // Shoulder: 20 N at 0.125 m + 11 N at 0.41 m + (5 + 10) N at 0.57 m.
    // Elbow: 11 N at 0.16 m + 15 N at 0.32 m.
    let chain = arm();
    let mut id = [0.0; 2];
    chain.inverse_dynamics(
        &[0.0, std::f64::consts::FRAC_PI_2],
        &[0.0; 2],
        &[0.0; 2],
        &mut id,
    );
    assert!(
        (id[0] - (11.0 * 0.16 + 15.0 * 0.32)).abs() < 1e-12,
        "elbow {}",
        id[0]
    );
    assert!(
        (id[1] - (20.0 * 0.125 + 11.0 * 0.41 + 15.0 * 0.57)).abs() < 1e-12,
        "shoulder {}",
        id[1]
    );
    // Hanging straight down: no moment at all.
    chain.inverse_dynamics(&[0.0, 0.0], &[0.0; 2], &[0.0; 2], &mut id);
    assert!(id[0].abs() < 1e-12 && id[1].abs() < 1e-12);
}

#[test]
fn ad_jacobian_and_hessian_match_central_differences() {
    let mut rng = Lcg(11);
    for chain in [arm(), odd_chain()] {
        let n = chain.n_dof();
        let nx = 3 * n;
        for _ in 0..5 {
            let x = [rng.vec(n, 3.0), rng.vec(n, 5.0), rng.vec(n, 40.0)].concat();
            let lambda = rng.vec(n, 1.0);
            let id = |x: &[f64]| {
                let mut out = vec![0.0; n];
                chain.inverse_dynamics(&x[..n], &x[n..2 * n], &x[2 * n..], &mut out);
                out
            };
            let jac_at = |x: &[f64]| {
                let mut j = vec![0.0; n * nx];
                chain.inverse_dynamics_jacobian(&x[..n], &x[n..2 * n], &x[2 * n..], &mut j);
                j
            };
            let jac = jac_at(&x);
            let mut hess = vec![0.0; nx * nx];
            chain.inverse_dynamics_hessian(&x[..n], &x[n..2 * n], &x[2 * n..], &lambda, &mut hess);
            for c in 0..nx {
                let h = 1e-6 * 1f64.max(x[c].abs());
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[c] += h;
                xm[c] -= h;
                let (fp, fm) = (id(&xp), id(&xm));
                let (jp, jm) = (jac_at(&xp), jac_at(&xm));
                for r in 0..n {
                    let fd = (fp[r] - fm[r]) / (2.0 * h);
                    let an = jac[r * nx + c];
                    assert!(
                        (fd - an).abs() < 1e-6 * 1f64.max(an.abs()),
                        "jac ({r},{c}): {an} vs {fd}"
                    );
                }
                for r in 0..nx {
                    // ∂/∂x_c of λᵀ ∂ID/∂x_r
                    let fd: f64 = (0..n)
                        .map(|i| lambda[i] * (jp[i * nx + r] - jm[i * nx + r]) / (2.0 * h))
                        .sum();
                    let an = hess[r * nx + c];
                    assert!(
                        (fd - an).abs() < 1e-5 * 1f64.max(an.abs()),
                        "hess ({r},{c}): {an} vs {fd}"
                    );
                }
            }
        }
    }
}

#[test]
fn base_reaction_balances_a_static_pose() {
    // At rest the pin carries the whole weight plus the load.
    let chain = arm();
    let r = chain.base_reaction(&[0.3, 1.0], &[0.0; 2], &[0.0; 2]);
    assert!((r[0] - 0.0).abs() < 1e-12);
    assert!((r[1] - (36.0 + 10.0)).abs() < 1e-12, "{}", r[1]);
    let _: f64 = r[0].re();
}

/// Every model file's chain, and the odd chain.
fn all_chains() -> Vec<(String, Chain)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    let mut out: Vec<(String, Chain)> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            let m = mechanics::load(&p).expect("model loads");
            (m.name, m.chain)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 8, "{} model files", out.len());
    out.push(("odd".into(), odd_chain()));
    out
}

/// `got` equals `want` to 1e-12 of `want`'s largest entry (at least 1);
/// entries are reported as (row, column) of a matrix with `cols` columns.
fn assert_matches(what: &str, got: &[f64], want: &[f64], cols: usize) {
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (k, (x, y)) in got.iter().zip(want).enumerate() {
        assert!(
            (x - y).abs() < 1e-12 * scale,
            "{what} ({}, {}): {x} vs {y}",
            k / cols,
            k % cols
        );
    }
}

#[test]
fn closed_form_matches_the_recursion_and_the_duals() {
    let mut rng = Lcg(29);
    for (name, chain) in all_chains() {
        let form = mechanics::ClosedForm::new(&chain);
        let n = chain.n_dof();
        let nx = 3 * n;
        for _ in 0..5 {
            let (q, v, a) = (rng.vec(n, 3.0), rng.vec(n, 5.0), rng.vec(n, 40.0));
            let lambda = rng.vec(n, 1.0);
            let (mut id_ref, mut id) = (vec![0.0; n], vec![0.0; n]);
            chain.inverse_dynamics(&q, &v, &a, &mut id_ref);
            form.inverse_dynamics(&q, &v, &a, &mut id);
            assert_matches(&format!("{name} ID"), &id, &id_ref, 1);
            let (mut jac_ref, mut jac) = (vec![0.0; n * nx], vec![0.0; n * nx]);
            chain.inverse_dynamics_jacobian(&q, &v, &a, &mut jac_ref);
            form.jacobian(&q, &v, &a, &mut jac);
            assert_matches(&format!("{name} jac"), &jac, &jac_ref, nx);
            let (mut h_ref, mut h) = (vec![0.0; nx * nx], vec![0.0; nx * nx]);
            chain.inverse_dynamics_hessian(&q, &v, &a, &lambda, &mut h_ref);
            form.hessian(&q, &v, &a, &lambda, &mut h);
            assert_matches(&format!("{name} hess"), &h, &h_ref, nx);
        }
    }
}
