//! Moving a solution onto another grid of the same movement (grid
//! continuation): the states are the cubic Hermite interpolant evaluated at
//! the new stations, the controls the piecewise-linear interpolant at the new
//! control stations. A cubic motion and a linear control history survive
//! the move exactly, whatever the two grids.

use crate::grid::{Grid, Kind};
use crate::transcription::{controls, state_at_time};

/// The unknowns `z` on grid `to` from the unknowns `z_from` on grid `from`.
/// Both grids must describe the same movement: same duration, coordinates
/// and controls. Bounds and prescribed values are the caller's business.
pub fn regrid(from: &Grid, z_from: &[f64], to: &Grid) -> Vec<f64> {
    assert_eq!(
        (from.nd, from.nc),
        (to.nd, to.nc),
        "regrid: the two grids have different coordinates or controls"
    );
    assert!(
        (from.duration - to.duration).abs() <= 1e-12 * from.duration.abs().max(1.0),
        "regrid: durations differ ({} s and {} s)",
        from.duration,
        to.duration
    );
    assert_eq!(
        z_from.len(),
        from.n_vars(),
        "regrid: z has the wrong length"
    );
    let mut z = vec![0.0; to.n_vars()];
    let (mut q, mut v, mut a) = (vec![0.0; from.nd], vec![0.0; from.nd], vec![0.0; from.nd]);
    for j in 0..=to.nt {
        state_at_time(from, z_from, to.station_time(j), &mut q, &mut v, &mut a);
        for m in 0..to.nd {
            z[to.q(j, m, Kind::Value)] = q[m];
            z[to.q(j, m, Kind::Rate)] = v[m];
        }
    }
    let mut c = vec![0.0; from.nc];
    for k in 0..to.nk {
        let (interval, s) = from.control_interval(to.control_time(k));
        controls(from, z_from, interval, s, &mut c);
        for (i, value) in c.iter().enumerate() {
            z[to.c(k, i)] = *value;
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(nt: usize, nk: usize) -> Grid {
        Grid {
            duration: 0.7,
            nt,
            nk,
            nd: 2,
            nc: 3,
        }
    }

    /// z on `g` sampled from a cubic motion per coordinate and a linear
    /// control history per control.
    fn sampled(g: &Grid) -> Vec<f64> {
        let q = |m: usize, t: f64| {
            0.3 + m as f64 - 1.7 * t + 2.1 * t * t - (3.0 + m as f64) * t.powi(3)
        };
        let v = |m: usize, t: f64| -1.7 + 4.2 * t - 3.0 * (3.0 + m as f64) * t * t;
        let c = |i: usize, t: f64| 5.0 - 2.0 * i as f64 + (1.0 + i as f64) * 4.0 * t;
        let mut z = vec![0.0; g.n_vars()];
        for j in 0..=g.nt {
            let t = g.station_time(j);
            for m in 0..g.nd {
                z[g.q(j, m, Kind::Value)] = q(m, t);
                z[g.q(j, m, Kind::Rate)] = v(m, t);
            }
        }
        for k in 0..g.nk {
            for i in 0..g.nc {
                z[g.c(k, i)] = c(i, g.control_time(k));
            }
        }
        z
    }

    #[test]
    fn a_cubic_motion_and_linear_controls_move_exactly() {
        for (from, to) in [
            (grid(4, 5), grid(16, 17)),
            (grid(16, 17), grid(5, 3)),
            (grid(3, 2), grid(7, 11)),
        ] {
            let z = regrid(&from, &sampled(&from), &to);
            let expected = sampled(&to);
            for (k, (a, b)) in z.iter().zip(&expected).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                    "{from:?} -> {to:?}: unknown {k} is {a}, expected {b}"
                );
            }
        }
    }

    #[test]
    fn a_quartic_motion_is_only_approximated() {
        // Hermite interpolation is exact for cubics only: a t⁴ term must
        // show at the new stations (so the test above can fail).
        let (from, to) = (grid(2, 3), grid(8, 9));
        let mut z = sampled(&from);
        for j in 0..=from.nt {
            let t = from.station_time(j);
            z[from.q(j, 0, Kind::Value)] += t.powi(4);
            z[from.q(j, 0, Kind::Rate)] += 4.0 * t.powi(3);
        }
        let moved = regrid(&from, &z, &to);
        let t = to.station_time(1);
        let exact = sampled(&to)[to.q(1, 0, Kind::Value)] + t.powi(4);
        assert!((moved[to.q(1, 0, Kind::Value)] - exact).abs() > 1e-6);
    }
}
