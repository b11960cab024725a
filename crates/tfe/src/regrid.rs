//! Moving a solution onto another grid of the same movement (grid
//! continuation): the states are the cubic Hermite interpolant evaluated at
//! the new stations, the controls the piecewise-linear interpolant at the new
//! control stations. A cubic motion and a linear control history survive
//! the move exactly, whatever the two grids.

use crate::dynamics::Dynamics;
use crate::grid::{Grid, Kind};
use crate::transcription::{controls, state_at_time, Transcription};
use nlp::Multipliers;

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

/// Piecewise-linear interpolation of samples `(t, v)` (ascending t) at `t`,
/// constant beyond the ends; `None` outside `[t_0 − slack, t_last + slack]`.
fn interpolate(samples: &[(f64, f64)], t: f64, slack: f64) -> Option<f64> {
    let (first, last) = (samples.first()?, samples.last()?);
    if t < first.0 - slack || t > last.0 + slack {
        return None;
    }
    if t <= first.0 {
        return Some(first.1);
    }
    if t >= last.0 {
        return Some(last.1);
    }
    let k = samples.partition_point(|p| p.0 <= t).max(1) - 1;
    let (a, b) = (samples[k], samples[k + 1]);
    let s = if b.0 > a.0 {
        (t - a.0) / (b.0 - a.0)
    } else {
        0.0
    };
    Some(a.1 + s * (b.1 - a.1))
}

/// A restriction row's name without its station (rows are named
/// "restriction NAME at station J").
fn restriction_base(name: &str) -> &str {
    name.rsplit_once(" at station ")
        .map_or(name, |(base, _)| base)
}

impl<D: Dynamics> Transcription<D> {
    /// The multipliers of `from` (a transcription of the same movement on
    /// another grid) moved onto this one, for a warm start.
    ///
    /// A row or bound that holds at every collocation point or station
    /// discretises a constraint over time, and its multiplier is the
    /// continuous multiplier times the row's share of time: so the coarse
    /// values are interpolated in time and scaled by `h / h_from` (`h_c /
    /// h_c,from` for the controls). Conditions at one instant (linear rows
    /// without a station) keep their values. Rows of a station constraint
    /// outside the times it held on the coarse grid start at 0.
    pub fn regrid_multipliers(&self, from: &Transcription<D>, m: &Multipliers) -> Multipliers {
        let (g, f) = (&self.grid, &from.grid);
        assert_eq!(
            m.lambda.len(),
            from.g_lower.len(),
            "regrid_multipliers: λ length"
        );
        assert_eq!(
            m.z_lower.len(),
            f.n_vars(),
            "regrid_multipliers: z_L length"
        );
        assert_eq!(
            m.z_upper.len(),
            f.n_vars(),
            "regrid_multipliers: z_U length"
        );
        let r = g.h() / f.h();
        let slack = 1e-9 * g.duration;
        let mut lambda = vec![0.0; self.g_lower.len()];

        // Rows per collocation point: equilibrium, then each collocation constraint.
        let point_times = |t: &Transcription<D>| -> Vec<f64> {
            t.points
                .iter()
                .flat_map(|p| [p[0].time, p[1].time])
                .collect()
        };
        let (to_times, from_times) = (point_times(self), point_times(from));
        let per_point = |dst: &mut [f64], src: &[f64], width: usize| {
            for k in 0..width {
                let samples: Vec<(f64, f64)> = from_times
                    .iter()
                    .enumerate()
                    .map(|(p, &t)| (t, src[p * width + k]))
                    .collect();
                for (p, &t) in to_times.iter().enumerate() {
                    dst[p * width + k] = r * interpolate(&samples, t, f64::INFINITY).unwrap_or(0.0);
                }
            }
        };
        let n_eq = self.n_equilibrium_rows();
        per_point(
            &mut lambda[..n_eq],
            &m.lambda[..from.n_equilibrium_rows()],
            g.nd,
        );

        // Linear rows: instants by name, restrictions by station time.
        let (to_lin, from_lin) = (n_eq, from.n_equilibrium_rows());
        for (i, row) in self.linear_rows.iter().enumerate() {
            lambda[to_lin + i] = match self.linear_row_stations[i] {
                None => from
                    .linear_rows
                    .iter()
                    .zip(&from.linear_row_stations)
                    .position(|(o, s)| s.is_none() && o.name == row.name)
                    .map_or(0.0, |k| m.lambda[from_lin + k]),
                Some(j) => {
                    // The same restriction's rows on the coarse grid.
                    let base = restriction_base(&row.name);
                    let samples: Vec<(f64, f64)> = from
                        .linear_rows
                        .iter()
                        .zip(&from.linear_row_stations)
                        .enumerate()
                        .filter_map(|(k, (o, s))| {
                            let s = (*s)?;
                            (restriction_base(&o.name) == base)
                                .then(|| (f.station_time(s), m.lambda[from_lin + k]))
                        })
                        .collect();
                    r * interpolate(&samples, g.station_time(j), slack).unwrap_or(0.0)
                }
            };
        }

        // Station constraints, block by block.
        let station_offset = |t: &Transcription<D>| t.n_equilibrium_rows() + t.linear_rows.len();
        let mut coarse: Vec<Vec<Vec<(f64, f64)>>> = from
            .station_constraints
            .iter()
            .map(|c| vec![Vec::new(); c.function.n_outputs()])
            .collect();
        let mut row = station_offset(from);
        for &(ci, j) in &from.station_rows {
            for out in coarse[ci].iter_mut() {
                out.push((f.station_time(j), m.lambda[row]));
                row += 1;
            }
        }
        let mut row = station_offset(self);
        for &(ci, j) in &self.station_rows {
            for k in 0..self.station_constraints[ci].function.n_outputs() {
                let samples = coarse.get(ci).and_then(|c| c.get(k));
                lambda[row] = samples
                    .and_then(|s| interpolate(s, g.station_time(j), slack))
                    .map_or(0.0, |v| r * v);
                row += 1;
            }
        }

        // Collocation constraints, constraint by constraint.
        let mut to_row = row;
        let mut from_row = station_offset(from)
            + from
                .station_rows
                .iter()
                .map(|&(ci, _)| from.station_constraints[ci].function.n_outputs())
                .sum::<usize>();
        for (ci, c) in self.collocation_constraints.iter().enumerate() {
            let n = c.function.n_outputs();
            let to_len = 2 * g.nt * n;
            let other = from.collocation_constraints.get(ci);
            if other.is_some_and(|o| o.function.n_outputs() == n) {
                let src = &m.lambda[from_row..from_row + 2 * f.nt * n];
                per_point(&mut lambda[to_row..to_row + to_len], src, n);
            }
            to_row += to_len;
            from_row += other.map_or(0, |o| 2 * f.nt * o.function.n_outputs());
        }

        // Bound multipliers: states by station time, controls by control time.
        let rc = g.hc() / f.hc();
        let mut z_lower = vec![0.0; g.n_vars()];
        let mut z_upper = vec![0.0; g.n_vars()];
        for (dst, src) in [(&mut z_lower, &m.z_lower), (&mut z_upper, &m.z_upper)] {
            for i in 0..g.nd {
                for kind in [Kind::Value, Kind::Rate] {
                    let samples: Vec<(f64, f64)> = (0..=f.nt)
                        .map(|j| (f.station_time(j), src[f.q(j, i, kind)]))
                        .collect();
                    for j in 0..=g.nt {
                        let v = interpolate(&samples, g.station_time(j), f64::INFINITY);
                        dst[g.q(j, i, kind)] = r * v.unwrap_or(0.0);
                    }
                }
            }
            for c in 0..g.nc {
                let samples: Vec<(f64, f64)> = (0..f.nk)
                    .map(|k| (f.control_time(k), src[f.c(k, c)]))
                    .collect();
                for k in 0..g.nk {
                    let v = interpolate(&samples, g.control_time(k), f64::INFINITY);
                    dst[g.c(k, c)] = rc * v.unwrap_or(0.0);
                }
            }
        }
        Multipliers {
            lambda,
            z_lower,
            z_upper,
        }
    }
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
