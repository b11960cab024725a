//! Each exact cost matrix against a quadrature of its integral that is exact
//! for the piecewise polynomials involved (Gauss–Legendre, 5 points, on every
//! piece between the union of the state and control stations).

mod common;
use common::{DoubleIntegrator, Lcg};
use tfe::{Criterion, Kind, ProblemBuilder};

fn gauss5() -> [(f64, f64); 5] {
    let a = (5.0 - 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let b = (5.0 + 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let wa = (322.0 + 13.0 * 70f64.sqrt()) / 900.0;
    let wb = (322.0 - 13.0 * 70f64.sqrt()) / 900.0;
    [(0.0, 128.0 / 225.0), (a, wa), (-a, wa), (b, wb), (-b, wb)]
}

fn check(nt: usize, nk: usize) {
    let nd = 2;
    let mut b = ProblemBuilder::new(DoubleIntegrator { mass: 1.0, n: nd }, 0.7, nt, nk).unwrap();
    b.weight(Criterion::Cc, 1.0);
    for i in 0..nd {
        b.fix(0, i, Kind::Value, 0.0)
            .unwrap()
            .fix(0, i, Kind::Rate, 0.0)
            .unwrap();
    }
    let t = b.build().unwrap();
    let g = *t.grid();
    let mut rng = Lcg(nt as u64 * 31 + nk as u64);
    let z = rng.vec(g.n_vars(), 2.0);

    let mut breaks: Vec<f64> = (0..=nt)
        .map(|j| g.station_time(j))
        .chain((0..nk).map(|k| g.control_time(k)))
        .collect();
    breaks.sort_by(f64::total_cmp);
    breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-14);
    let mut quad = [0.0; 5];
    for w in breaks.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let (mid, half) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
        for (x, wt) in gauss5() {
            let tt = mid + half * x;
            let (_, v, a) = t.state_at(&z, tt);
            let j = t.jerk_at(&z, tt);
            let c = t.controls_at(&z, tt);
            let (k, _) = g.control_interval(tt);
            let cdot: Vec<f64> = (0..g.nc)
                .map(|ci| (z[g.c(k + 1, ci)] - z[g.c(k, ci)]) / g.hc())
                .collect();
            let sq = |x: &[f64]| 0.5 * x.iter().map(|y| y * y).sum::<f64>() * wt * half;
            quad[0] += sq(&c);
            quad[1] += sq(&cdot);
            quad[2] += sq(&j);
            quad[3] += sq(&a);
            quad[4] += sq(&v);
        }
    }
    let exact = t.cost_terms(&z);
    for (i, c) in Criterion::ALL.iter().enumerate() {
        let rel = (exact[i] - quad[i]).abs() / quad[i].abs();
        assert!(
            rel < 1e-11,
            "nt {nt} nk {nk} {c}: matrix {} vs quadrature {}",
            exact[i],
            quad[i]
        );
    }
}

#[test]
fn cost_matrices_equal_their_integrals_when_controls_share_the_state_grid() {
    check(8, 9);
    check(1, 2);
}

#[test]
fn cost_matrices_equal_their_integrals_on_an_independent_control_grid() {
    check(16, 21);
    check(16, 33);
    check(7, 4);
}
