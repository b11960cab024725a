//! The chain's inverse dynamics in closed form, with exact first and second
//! derivatives derived once for every planar pinned chain.
//!
//! With absolute angles `θ = A q + θ₀`, `ω = A v`, `α = A a`, every body
//! point is `r_b = base + Σ_i R(θ_i) w_{b,i}` (`w_{b,i}` is `(L_i, 0)` for
//! the segments before the body's own, the body's local coordinates on its
//! own segment, zero after it). Virtual power then gives the generalised
//! force of `θ_k` as a sum of pair terms in `Δ_ki = θ_i − θ_k`:
//!
//! ```text
//! T_k = I_k α_k + Σ_i [α_i (P_ki cos Δ_ki − Q_ki sin Δ_ki)
//!                      − ω_i² (Q_ki cos Δ_ki + P_ki sin Δ_ki)]
//!       + G^c_k cos θ_k + G^s_k sin θ_k
//! ```
//!
//! with the constants `P_ki = Σ_b m_b w_{b,k}·w_{b,i}`, `Q_ki = Σ_b m_b
//! w_{b,k}×w_{b,i}` and `G` from gravity and the point forces; `ID = Aᵀ T`.
//! Each term touches four variables, so the Jacobian and the Hessian of
//! `λᵀ ID` cost O(N_s²) per point, where dual numbers cost one chain
//! evaluation per direction or pair. [`Chain::inverse_dynamics`] stays the
//! reference: the tests check this form and its derivatives against it and
//! against the dual numbers.

use crate::Chain;
use smallvec::SmallVec;

/// Per-segment scratch on the stack for chains of up to 8 segments.
type Small<const N: usize> = SmallVec<[f64; N]>;

/// The constants of the closed form of one chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedForm {
    ns: usize,
    nd: usize,
    /// `A`, `ns × nd`, row-major.
    angle_map: Vec<f64>,
    angle_offset: Vec<f64>,
    /// `P_ki + δ_ki I_k`, `ns × ns`, row-major.
    p: Vec<f64>,
    /// `Q_ki`, `ns × ns`, row-major (antisymmetric, zero diagonal).
    q: Vec<f64>,
    /// `G^c_k`, `G^s_k`.
    gc: Vec<f64>,
    gs: Vec<f64>,
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

impl ClosedForm {
    /// The constants of `chain`.
    pub fn new(chain: &Chain) -> ClosedForm {
        let ns = chain.segments.len();
        let nd = chain.n_dof();
        // w_{b,i} of a point fixed on `segment` at `local`.
        let arms = |segment: usize, local: [f64; 2]| -> Vec<[f64; 2]> {
            (0..ns)
                .map(|i| match i.cmp(&segment) {
                    std::cmp::Ordering::Less => [chain.segments[i].length, 0.0],
                    std::cmp::Ordering::Equal => local,
                    std::cmp::Ordering::Greater => [0.0, 0.0],
                })
                .collect()
        };
        let (mut p, mut q) = (vec![0.0; ns * ns], vec![0.0; ns * ns]);
        let (mut gc, mut gs) = (vec![0.0; ns], vec![0.0; ns]);
        let g = chain.gravity;
        let masses = chain
            .segments
            .iter()
            .enumerate()
            .map(|(k, s)| (k, s.com, s.mass))
            .chain(
                chain
                    .point_masses
                    .iter()
                    .map(|m| (m.at.segment, m.at.local, m.mass)),
            );
        for (segment, local, mass) in masses {
            let w = arms(segment, local);
            for k in 0..ns {
                for i in 0..ns {
                    p[k * ns + i] += mass * dot(w[k], w[i]);
                    q[k * ns + i] += mass * cross(w[k], w[i]);
                }
                // −m (R_k J w_k)ᵀ g = −m [cos θ_k (u·g) + sin θ_k (u×g)], u = J w_k.
                let u = [-w[k][1], w[k][0]];
                gc[k] -= mass * dot(u, g);
                gs[k] -= mass * cross(u, g);
            }
        }
        for f in &chain.point_forces {
            let w = arms(f.at.segment, f.at.local);
            for k in 0..ns {
                let u = [-w[k][1], w[k][0]];
                gc[k] -= dot(u, f.force);
                gs[k] -= cross(u, f.force);
            }
        }
        for (k, s) in chain.segments.iter().enumerate() {
            p[k * ns + k] += s.inertia;
        }
        ClosedForm {
            ns,
            nd,
            angle_map: chain.angle_map.clone(),
            angle_offset: chain.angle_offset.clone(),
            p,
            q,
            gc,
            gs,
        }
    }

    /// `A x` (+ θ₀ when `offset`).
    fn map(&self, x: &[f64], offset: bool) -> Small<8> {
        (0..self.ns)
            .map(|k| {
                let row = &self.angle_map[k * self.nd..(k + 1) * self.nd];
                let start = if offset { self.angle_offset[k] } else { 0.0 };
                row.iter().zip(x).fold(start, |s, (a, xi)| s + a * xi)
            })
            .collect()
    }

    /// `(sin Δ_ki, cos Δ_ki)` at `k·ns + i`, one evaluation per unordered
    /// pair (`Δ_ik = −Δ_ki`).
    fn pair_trig(&self, th: &[f64]) -> SmallVec<[(f64, f64); 64]> {
        let ns = self.ns;
        let mut out: SmallVec<[(f64, f64); 64]> = SmallVec::from_elem((0.0, 1.0), ns * ns);
        for k in 0..ns {
            for i in k + 1..ns {
                let (sn, cs) = (th[i] - th[k]).sin_cos();
                out[k * ns + i] = (sn, cs);
                out[i * ns + k] = (-sn, cs);
            }
        }
        out
    }

    /// `out = Aᵀ t`.
    fn map_back(&self, t: &[f64], out: &mut [f64]) {
        out[..self.nd].fill(0.0);
        for (k, tk) in t.iter().enumerate().take(self.ns) {
            let row = &self.angle_map[k * self.nd..(k + 1) * self.nd];
            for (o, a) in out.iter_mut().zip(row) {
                *o += a * tk;
            }
        }
    }

    /// `ID(q, v, a)` into `out` (length N_d).
    pub fn inverse_dynamics(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) {
        let ns = self.ns;
        let (th, w, al) = (self.map(q, true), self.map(v, false), self.map(a, false));
        let trig = self.pair_trig(&th);
        let mut t: Small<8> = SmallVec::from_elem(0.0, ns);
        for k in 0..ns {
            let mut s = self.gc[k] * th[k].cos() + self.gs[k] * th[k].sin();
            for i in 0..ns {
                let (pk, qk) = (self.p[k * ns + i], self.q[k * ns + i]);
                if i == k {
                    s += pk * al[i];
                    continue;
                }
                let (sn, cs) = trig[k * ns + i];
                s += al[i] * (pk * cs - qk * sn) - w[i] * w[i] * (qk * cs + pk * sn);
            }
            t[k] = s;
        }
        self.map_back(&t, out);
    }

    /// `∂ID/∂(q, v, a)` into `out` (`N_d × 3N_d`, row-major).
    pub fn jacobian(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) {
        let (ns, nd) = (self.ns, self.nd);
        let (th, w, al) = (self.map(q, true), self.map(v, false), self.map(a, false));
        let trig = self.pair_trig(&th);
        // dT/dy, y = (θ, ω, α): ns × 3ns, row-major.
        let m = 3 * ns;
        let mut d: Small<256> = SmallVec::from_elem(0.0, ns * m);
        for k in 0..ns {
            let row = &mut d[k * m..(k + 1) * m];
            let (sk, ck) = th[k].sin_cos();
            row[k] += -self.gc[k] * sk + self.gs[k] * ck;
            for i in 0..ns {
                let (pk, qk) = (self.p[k * ns + i], self.q[k * ns + i]);
                if i == k {
                    row[2 * ns + i] += pk;
                    continue;
                }
                let (sn, cs) = trig[k * ns + i];
                let (e, f) = (pk * cs - qk * sn, qk * cs + pk * sn);
                let dt = -al[i] * f - w[i] * w[i] * e;
                row[i] += dt;
                row[k] -= dt;
                row[ns + i] += -2.0 * w[i] * f;
                row[2 * ns + i] += e;
            }
        }
        // ∂ID/∂x = Aᵀ (dT/dy) blockdiag(A, A, A).
        out[..nd * 3 * nd].fill(0.0);
        for k in 0..ns {
            for j in 0..nd {
                let akj = self.angle_map[k * nd + j];
                if akj == 0.0 {
                    continue;
                }
                for block in 0..3 {
                    for mm in 0..ns {
                        let dv = d[k * m + block * ns + mm];
                        if dv == 0.0 {
                            continue;
                        }
                        let arow = &self.angle_map[mm * nd..(mm + 1) * nd];
                        let orow = &mut out[j * 3 * nd + block * nd..j * 3 * nd + (block + 1) * nd];
                        for (o, aml) in orow.iter_mut().zip(arow) {
                            *o += akj * dv * aml;
                        }
                    }
                }
            }
        }
    }

    /// The Hessian of `λᵀ ID(q, v, a)` into `out` (`3N_d × 3N_d`, full, symmetric).
    pub fn hessian(&self, q: &[f64], v: &[f64], a: &[f64], lambda: &[f64], out: &mut [f64]) {
        let (ns, nd) = (self.ns, self.nd);
        let (th, w, al) = (self.map(q, true), self.map(v, false), self.map(a, false));
        let trig = self.pair_trig(&th);
        // μ = A λ weighs T_k.
        let mu = self.map(lambda, false);
        let m = 3 * ns;
        let mut h: Small<1024> = SmallVec::from_elem(0.0, m * m);
        let mut add = |r: usize, c: usize, x: f64| {
            h[r * m + c] += x;
            if r != c {
                h[c * m + r] += x;
            }
        };
        for k in 0..ns {
            if mu[k] == 0.0 {
                continue;
            }
            let (sk, ck) = th[k].sin_cos();
            add(k, k, -mu[k] * (self.gc[k] * ck + self.gs[k] * sk));
            for i in (0..ns).filter(|&i| i != k) {
                let (pk, qk) = (self.p[k * ns + i], self.q[k * ns + i]);
                if pk == 0.0 && qk == 0.0 {
                    continue;
                }
                let (sn, cs) = trig[k * ns + i];
                let (e, f) = (pk * cs - qk * sn, qk * cs + pk * sn);
                let t = al[i] * e - w[i] * w[i] * f;
                let (ti, tk, wi, ai) = (i, k, ns + i, 2 * ns + i);
                let hdd = -mu[k] * t;
                add(ti, ti, hdd);
                add(tk, tk, hdd);
                add(ti, tk, -hdd);
                let hda = -mu[k] * f;
                add(ai, ti, hda);
                add(ai, tk, -hda);
                let hdw = -2.0 * mu[k] * w[i] * e;
                add(wi, ti, hdw);
                add(wi, tk, -hdw);
                add(wi, wi, -2.0 * mu[k] * f);
            }
        }
        // H_x = Bᵀ H_y B with B = blockdiag(A, A, A).
        let n = 3 * nd;
        out[..n * n].fill(0.0);
        let mut tmp: Small<1024> = SmallVec::from_elem(0.0, m * n);
        // tmp = H_y B (m × n).
        for r in 0..m {
            for cb in 0..3 {
                for mm in 0..ns {
                    let hv = h[r * m + cb * ns + mm];
                    if hv == 0.0 {
                        continue;
                    }
                    let arow = &self.angle_map[mm * nd..(mm + 1) * nd];
                    for (l, aml) in arow.iter().enumerate() {
                        tmp[r * n + cb * nd + l] += hv * aml;
                    }
                }
            }
        }
        // out = Bᵀ tmp.
        for rb in 0..3 {
            for kk in 0..ns {
                let arow = &self.angle_map[kk * nd..(kk + 1) * nd];
                let trow = &tmp[(rb * ns + kk) * n..(rb * ns + kk + 1) * n];
                for (j, akj) in arow.iter().enumerate() {
                    if *akj == 0.0 {
                        continue;
                    }
                    let orow = &mut out[(rb * nd + j) * n..(rb * nd + j + 1) * n];
                    for (o, tv) in orow.iter_mut().zip(trow) {
                        *o += akj * tv;
                    }
                }
            }
        }
    }
}
