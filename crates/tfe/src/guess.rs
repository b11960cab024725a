//! The default starting point: a smooth interpolation from the initial to
//! the target state, with controls from the model's inverse dynamics along
//! it, clipped into their bounds.

use crate::basis::StateWeights;
use crate::dynamics::Dynamics;
use crate::grid::Kind;
use crate::transcription::Transcription;

impl<D: Dynamics> Transcription<D> {
    /// The prescribed value of `q_i`/`q̇_i` at a station, if any.
    fn prescribed(&self, station: usize, dof: usize, kind: Kind) -> Option<f64> {
        let k = self.grid.q(station, dof, kind);
        (self.x_lower[k] == self.x_upper[k]).then_some(self.x_lower[k])
    }

    /// One cubic per coordinate over the whole duration through the start and
    /// target values and rates (a missing target value keeps the start value;
    /// a missing rate is zero), sampled at every station; controls solve
    /// `E_c c = ID(q, v, a)` in the least-squares sense at every control
    /// station. Everything is clipped into the bounds.
    pub fn interpolated_guess(&self) -> Vec<f64> {
        let g = self.grid;
        let (nd, nc) = (g.nd, g.nc);
        let mut z = vec![0.0; g.n_vars()];
        let whole = g.duration;
        let mut ends = Vec::with_capacity(nd);
        for i in 0..nd {
            let q0 = self.prescribed(0, i, Kind::Value).unwrap_or(0.0);
            let v0 = self.prescribed(0, i, Kind::Rate).unwrap_or(0.0);
            let q1 = self.prescribed(g.nt, i, Kind::Value).unwrap_or(q0);
            let v1 = self.prescribed(g.nt, i, Kind::Rate).unwrap_or(0.0);
            ends.push([q0, v0, q1, v1]);
        }
        let sample = |t: f64, i: usize| -> (f64, f64, f64) {
            let w = StateWeights::at(t / whole, whole);
            let u = &ends[i];
            let dot = |w: &[f64; 4]| w.iter().zip(u).map(|(a, b)| a * b).sum::<f64>();
            (dot(&w.q), dot(&w.v), dot(&w.a))
        };
        for j in 0..=g.nt {
            let t = g.station_time(j);
            for i in 0..nd {
                let (q, v, _) = sample(t, i);
                z[g.q(j, i, Kind::Value)] = q;
                z[g.q(j, i, Kind::Rate)] = v;
            }
        }
        let (mut q, mut v, mut a, mut id) =
            (vec![0.0; nd], vec![0.0; nd], vec![0.0; nd], vec![0.0; nd]);
        for k in 0..g.nk {
            let t = g.control_time(k);
            for i in 0..nd {
                (q[i], v[i], a[i]) = sample(t, i);
            }
            if self.dynamics.inverse_dynamics(&q, &v, &a, &mut id).is_err() {
                continue;
            }
            let c = least_squares_controls(&self.dynamics, &id);
            z[g.n_q() + k * nc..g.n_q() + (k + 1) * nc].copy_from_slice(&c);
        }
        for (k, x) in z.iter_mut().enumerate() {
            *x = x.clamp(self.x_lower[k], self.x_upper[k]);
        }
        z
    }
}

/// The minimum-norm `c` with `E_c c ≈ rhs`: `c = E_cᵀ (E_c E_cᵀ + εI)⁻¹ rhs`.
fn least_squares_controls(d: &impl Dynamics, rhs: &[f64]) -> Vec<f64> {
    let (nd, nc) = (d.n_dof(), d.n_controls());
    let e = |i: usize, c: usize| d.actuation(i, c);
    let mut m = vec![0.0; nd * nd];
    for r in 0..nd {
        for s in 0..nd {
            m[r * nd + s] =
                (0..nc).map(|c| e(r, c) * e(s, c)).sum::<f64>() + if r == s { 1e-9 } else { 0.0 };
        }
    }
    let y = solve_dense(m, rhs.to_vec(), nd);
    (0..nc)
        .map(|c| (0..nd).map(|i| e(i, c) * y[i]).sum())
        .collect()
}

/// Solves a small dense system `m x = b` (row-major `n × n`) by Gaussian
/// elimination with partial pivoting; a zero pivot leaves that unknown at 0.
pub fn solve_dense(mut m: Vec<f64>, mut b: Vec<f64>, n: usize) -> Vec<f64> {
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&a, &b2| m[a * n + col].abs().total_cmp(&m[b2 * n + col].abs()))
            .unwrap_or(col);
        if m[piv * n + col] == 0.0 {
            continue;
        }
        for k in 0..n {
            m.swap(col * n + k, piv * n + k);
        }
        b.swap(col, piv);
        for r in col + 1..n {
            let f = m[r * n + col] / m[col * n + col];
            for k in col..n {
                m[r * n + k] -= f * m[col * n + k];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| m[r * n + k] * x[k]).sum();
        x[r] = if m[r * n + r] != 0.0 {
            (b[r] - s) / m[r * n + r]
        } else {
            0.0
        };
    }
    x
}
