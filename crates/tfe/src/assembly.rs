//! Evaluation of the NLP, element by element: one kernel per collocation
//! point, scattered into the global arrays like a finite-element assembly.

use crate::basis::StateWeights;
use crate::dynamics::Dynamics;
use crate::grid::Kind;
use crate::psd::Psd;
use crate::transcription::{controls, local_index, local_state, Transcription};
use nlp::{EvalError, Nlp};

/// Scratch space for one collocation point.
struct Local {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    c: Vec<f64>,
    id: Vec<f64>,
}

impl Local {
    fn new(nd: usize, nc: usize) -> Local {
        Local {
            q: vec![0.0; nd],
            v: vec![0.0; nd],
            a: vec![0.0; nd],
            c: vec![0.0; nc],
            id: vec![0.0; nd],
        }
    }
}

/// Collocation points per thread below which evaluation stays on one thread
/// (a thread costs tens of microseconds to start).
const POINTS_PER_THREAD: usize = 256;

/// Calls `work(first_point, outputs)` on contiguous blocks of collocation
/// points (global index `2j + Gauss point`), `stride` outputs per point, one
/// block per thread where that pays. Every output is written by exactly one
/// call with the same arithmetic, so the values do not depend on the number
/// of threads; the first block's error is reported.
fn for_point_blocks(
    max_threads: usize,
    n_points: usize,
    stride: usize,
    out: &mut [f64],
    work: impl Fn(usize, &mut [f64]) -> Result<(), EvalError> + Sync,
) -> Result<(), EvalError> {
    let threads = (n_points / POINTS_PER_THREAD).clamp(1, max_threads.max(1));
    let out = &mut out[..n_points * stride];
    if threads == 1 || stride == 0 {
        return work(0, out);
    }
    let per = n_points.div_ceil(threads);
    std::thread::scope(|scope| {
        let work = &work;
        let handles: Vec<_> = out
            .chunks_mut(per * stride)
            .enumerate()
            .map(|(b, chunk)| scope.spawn(move || work(b * per, chunk)))
            .collect();
        let mut result = Ok(());
        for h in handles {
            let r = h
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            if result.is_ok() {
                result = r;
            }
        }
        result
    })
}

impl<D: Dynamics> Transcription<D> {
    /// The collocation data of global point `p = 2j + Gauss point`.
    fn point(&self, p: usize) -> (usize, &crate::transcription::Collocation) {
        (p / 2, &self.points[p / 2][p % 2])
    }

    /// q and q̇ at station j into the scratch space.
    fn station_state(&self, z: &[f64], j: usize, l: &mut Local) {
        let g = &self.grid;
        for i in 0..g.nd {
            l.q[i] = z[g.q(j, i, Kind::Value)];
            l.v[i] = z[g.q(j, i, Kind::Rate)];
        }
    }

    /// The most outputs of any station constraint (scratch sizing).
    fn max_station_outputs(&self) -> usize {
        self.station_constraints
            .iter()
            .map(|c| c.function.n_outputs())
            .max()
            .unwrap_or(0)
    }
}

impl<D: Dynamics> Nlp for Transcription<D> {
    fn n_vars(&self) -> usize {
        self.grid.n_vars()
    }

    fn n_constraints(&self) -> usize {
        self.g_lower.len()
    }

    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.x_lower);
        upper.copy_from_slice(&self.x_upper);
    }

    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.g_lower);
        upper.copy_from_slice(&self.g_upper);
    }

    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.initial);
    }

    fn objective(&self, z: &[f64]) -> Result<f64, EvalError> {
        let f: f64 = self
            .weights
            .iter()
            .zip(&self.costs)
            .filter(|(w, _)| **w != 0.0)
            .map(|(w, c)| w * c.value(z))
            .sum();
        EvalError::check_finite("objective", &[f])?;
        Ok(f)
    }

    fn gradient(&self, z: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        grad.fill(0.0);
        for (w, c) in self.weights.iter().zip(&self.costs) {
            if *w != 0.0 {
                c.add_gradient(*w, z, grad);
            }
        }
        EvalError::check_finite("objective gradient", grad)
    }

    fn constraints(&self, z: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        let g = &self.grid;
        let nd = g.nd;
        for_point_blocks(self.threads, 2 * g.nt, nd, out, |p0, rows| {
            let mut l = Local::new(nd, g.nc);
            for (k, row) in rows.chunks_mut(nd).enumerate() {
                let (j, p) = self.point(p0 + k);
                local_state(g, z, j, &p.weights, &mut l.q, &mut l.v, &mut l.a);
                controls(g, z, p.control_interval, p.control_s, &mut l.c);
                self.dynamics
                    .inverse_dynamics(&l.q, &l.v, &l.a, &mut l.id)
                    .map_err(|e| {
                        EvalError(format!(
                            "{e}, at interval {j}, Gauss point {} (t = {:.6} s)",
                            (p0 + k) % 2 + 1,
                            p.time
                        ))
                    })?;
                for (i, r) in row.iter_mut().enumerate() {
                    let act: f64 = self.control_cols[i]
                        .iter()
                        .map(|&c| self.dynamics.actuation(i, c) * l.c[c])
                        .sum();
                    *r = l.id[i] - act;
                }
            }
            Ok(())
        })?;
        let mut l = Local::new(nd, g.nc);
        let mut row = self.n_equilibrium_rows();
        for r in &self.linear_rows {
            out[row] = r.terms.iter().map(|&(k, w)| w * z[k]).sum();
            row += 1;
        }
        for &(ci, j) in &self.station_rows {
            let f = &self.station_constraints[ci].function;
            let n = f.n_outputs();
            self.station_state(z, j, &mut l);
            f.eval(&l.q, &l.v, &mut out[row..row + n])
                .map_err(|e| EvalError(format!("{e}, at station {j}")))?;
            row += n;
        }
        for c in &self.collocation_constraints {
            let n = c.function.n_outputs();
            for (j, pts) in self.points.iter().enumerate() {
                for p in pts {
                    local_state(g, z, j, &p.weights, &mut l.q, &mut l.v, &mut l.a);
                    c.function
                        .eval(&l.q, &l.v, &l.a, &mut out[row..row + n])
                        .map_err(|e| {
                            EvalError(format!("{e}, at interval {j} (t = {:.6} s)", p.time))
                        })?;
                    row += n;
                }
            }
        }
        EvalError::check_finite("constraints", out)
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.jac_structure.clone()
    }

    fn jacobian_values(&self, z: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        let g = &self.grid;
        let nd = g.nd;
        let nx = 3 * nd;
        // Every point has the same entries: N_d rows of 4 N_d state and
        // 2 per actuating control.
        let stride: usize = (0..nd)
            .map(|i| 4 * nd + 2 * self.control_cols[i].len())
            .sum();
        for_point_blocks(self.threads, 2 * g.nt, stride, values, |p0, block| {
            let mut l = Local::new(nd, g.nc);
            let mut jl = vec![0.0; nd * nx];
            for (k, out) in block.chunks_mut(stride).enumerate() {
                let (j, p) = self.point(p0 + k);
                local_state(g, z, j, &p.weights, &mut l.q, &mut l.v, &mut l.a);
                self.dynamics.jacobian(&l.q, &l.v, &l.a, &mut jl)?;
                let w = &p.weights;
                let mut pos = 0;
                for i in 0..nd {
                    let row = &jl[i * nx..(i + 1) * nx];
                    for m in 0..nd {
                        let (dq, dv, da) = (row[m], row[nd + m], row[2 * nd + m]);
                        for s in 0..4 {
                            out[pos] = dq * w.q[s] + dv * w.v[s] + da * w.a[s];
                            pos += 1;
                        }
                    }
                    for &c in &self.control_cols[i] {
                        let e = self.dynamics.actuation(i, c);
                        out[pos] = -e * (1.0 - p.control_s);
                        out[pos + 1] = -e * p.control_s;
                        pos += 2;
                    }
                }
            }
            Ok(())
        })?;
        let mut l = Local::new(nd, g.nc);
        let mut pos = 2 * g.nt * stride;
        for r in &self.linear_rows {
            for &(_, w) in &r.terms {
                values[pos] = w;
                pos += 1;
            }
        }
        let n2 = 2 * nd;
        let mut station_jac = vec![0.0; self.max_station_outputs() * n2];
        for &(ci, j) in &self.station_rows {
            let f = &self.station_constraints[ci].function;
            let n = f.n_outputs();
            self.station_state(z, j, &mut l);
            let jac = &mut station_jac[..n * n2];
            f.jacobian(&l.q, &l.v, jac)?;
            // Station unknowns are interleaved (q1, q̇1, q2, …); the function's
            // columns are (q…, v…); a function of q alone has no rate entries.
            let step = if f.uses_rates() { 1 } else { 2 };
            for k in 0..n {
                for loc in (0..n2).step_by(step) {
                    let (m, rate) = (loc / 2, loc % 2 == 1);
                    values[pos] = jac[k * n2 + if rate { nd + m } else { m }];
                    pos += 1;
                }
            }
        }
        for c in &self.collocation_constraints {
            let n = c.function.n_outputs();
            let mut jc = vec![0.0; n * nx];
            for (j, pts) in self.points.iter().enumerate() {
                for p in pts {
                    local_state(g, z, j, &p.weights, &mut l.q, &mut l.v, &mut l.a);
                    c.function.jacobian(&l.q, &l.v, &l.a, &mut jc)?;
                    let w = &p.weights;
                    for k in 0..n {
                        let row = &jc[k * nx..(k + 1) * nx];
                        for m in 0..nd {
                            for s in 0..4 {
                                values[pos] = row[m] * w.q[s]
                                    + row[nd + m] * w.v[s]
                                    + row[2 * nd + m] * w.a[s];
                                pos += 1;
                            }
                        }
                    }
                }
            }
        }
        debug_assert_eq!(pos, values.len());
        EvalError::check_finite("constraint Jacobian", values)
    }

    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.hess_structure.clone()
    }

    fn hessian_values(
        &self,
        z: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        values.fill(0.0);
        self.constraint_hessian(z, lambda, &mut Sink::Global(values))?;
        self.add_cost_hessian(obj_factor, values);
        EvalError::check_finite("Hessian of the Lagrangian", values)
    }

    fn convex_hessian_values(
        &self,
        z: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<bool, EvalError> {
        let nl = 4 * self.grid.nd;
        let mut blocks = self
            .interval_blocks
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        blocks.clear();
        blocks.resize(self.grid.nt * nl * nl, 0.0);
        self.constraint_hessian(z, lambda, &mut Sink::Blocks(&mut blocks))?;
        values.fill(0.0);
        let mut clip = Psd::new(nl);
        for (block, slots) in blocks.chunks_mut(nl * nl).zip(&self.hess_slots) {
            clip.part(block);
            for r in 0..nl {
                for c in 0..=r {
                    values[slots[r * nl + c]] += block[r * nl + c];
                }
            }
        }
        self.add_cost_hessian(obj_factor, values);
        EvalError::check_finite("convexified Hessian of the Lagrangian", values)?;
        Ok(true)
    }
}

impl<D: Dynamics> Transcription<D> {
    /// The constraints' part of the Hessian of the Lagrangian, `Σ λ_i ∇²g_i`,
    /// into `sink`: the global lower triangle, or one dense block per
    /// interval (its own lower triangle, local unknowns in the order of
    /// `hess_slots`), each holding the terms of that interval's points and
    /// stations.
    fn constraint_hessian(
        &self,
        z: &[f64],
        lambda: &[f64],
        sink: &mut Sink,
    ) -> Result<(), EvalError> {
        let g = &self.grid;
        let nd = g.nd;
        let nx = 3 * nd;
        let nl = 4 * nd;
        // A block's own positions, for a sink of interval blocks.
        let identity: Vec<usize> = match sink {
            Sink::Global(_) => Vec::new(),
            Sink::Blocks(_) => (0..nl * nl).collect(),
        };
        // The points' dynamics Hessians in parallel, then their scatter into
        // the shared interval blocks in point order.
        {
            let mut point_hessians = self
                .point_hessians
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            let nx2 = nx * nx;
            // Sized on the first call: backends without an exact Hessian never pay for it.
            point_hessians.resize(2 * g.nt * nx2, 0.0);
            for_point_blocks(
                self.threads,
                2 * g.nt,
                nx2,
                &mut point_hessians,
                |p0, block| {
                    let mut l = Local::new(nd, g.nc);
                    for (k, hx) in block.chunks_mut(nx2).enumerate() {
                        let (j, p) = self.point(p0 + k);
                        let row0 = (p0 + k) * nd;
                        let lam = &lambda[row0..row0 + nd];
                        if lam.iter().all(|x| *x == 0.0) {
                            hx.fill(0.0);
                            continue;
                        }
                        local_state(g, z, j, &p.weights, &mut l.q, &mut l.v, &mut l.a);
                        self.dynamics.hessian(&l.q, &l.v, &l.a, lam, hx)?;
                    }
                    Ok(())
                },
            )?;
            // Points with λ = 0 hold zeros and add nothing.
            for (point, hx) in point_hessians.chunks(nx2).enumerate() {
                let (j, gauss) = (point / 2, point % 2);
                let k = &self.weight_products[gauss];
                let (slots, out) = sink.interval(j, &self.hess_slots, &identity);
                scatter_point_hessian(nd, hx, k, slots, out);
            }
        }
        let mut l = Local::new(nd, g.nc);
        let mut hx = vec![0.0; nx * nx];
        let n2 = 2 * nd;
        let mut h = vec![0.0; n2 * n2];
        let mut row = self.n_equilibrium_rows() + self.linear_rows.len();
        for &(ci, j) in &self.station_rows {
            let f = &self.station_constraints[ci].function;
            let n = f.n_outputs();
            let lam = &lambda[row..row + n];
            row += n;
            self.station_state(z, j, &mut l);
            f.hessian(&l.q, &l.v, lam, &mut h)?;
            // The station's block inside an interval block: interval j (offset 0) or, at the end, interval j − 1 (offset 2N_d).
            let (interval, offset) = if j < g.nt { (j, 0) } else { (j - 1, n2) };
            let (slots, out) = sink.interval(interval, &self.hess_slots, &identity);
            let fcol = |loc: usize| if loc % 2 == 1 { nd + loc / 2 } else { loc / 2 };
            for r in 0..n2 {
                for c in 0..=r {
                    out[slots[(offset + r) * nl + offset + c]] += h[fcol(r) * n2 + fcol(c)];
                }
            }
        }
        for c in &self.collocation_constraints {
            let n = c.function.n_outputs();
            for (j, pts) in self.points.iter().enumerate() {
                for (gauss, p) in pts.iter().enumerate() {
                    let lam = &lambda[row..row + n];
                    row += n;
                    if lam.iter().all(|x| *x == 0.0) {
                        continue;
                    }
                    local_state(g, z, j, &p.weights, &mut l.q, &mut l.v, &mut l.a);
                    c.function.hessian(&l.q, &l.v, &l.a, lam, &mut hx)?;
                    let k = &self.weight_products[gauss];
                    let (slots, out) = sink.interval(j, &self.hess_slots, &identity);
                    scatter_point_hessian(nd, &hx, k, slots, out);
                }
            }
        }
        Ok(())
    }

    /// Adds `σ ∇²f` (the criterion's constant Hessian) to the global lower triangle.
    fn add_cost_hessian(&self, obj_factor: f64, values: &mut [f64]) {
        if obj_factor != 0.0 {
            for &(slot, v) in &self.hess_cost {
                values[slot] += obj_factor * v;
            }
        }
    }
}

/// Where [`Transcription::constraint_hessian`] adds its terms.
enum Sink<'a> {
    /// The global lower triangle, in the order of the Hessian structure.
    Global(&'a mut [f64]),
    /// One `4N_d × 4N_d` block per interval, row-major.
    Blocks(&'a mut [f64]),
}

impl Sink<'_> {
    /// The positions and the values that interval `j`'s local entry
    /// `(r, c)` adds into, at `slots[r * 4N_d + c]`.
    fn interval<'s>(
        &'s mut self,
        j: usize,
        hess_slots: &'s [Vec<usize>],
        identity: &'s [usize],
    ) -> (&'s [usize], &'s mut [f64]) {
        match self {
            Sink::Global(values) => (&hess_slots[j], values),
            Sink::Blocks(blocks) => {
                let size = identity.len();
                (identity, &mut blocks[j * size..(j + 1) * size])
            }
        }
    }
}

/// Adds a collocation point's Hessian in `(q, v, a)` (`hx`, 3N_d square) to
/// its interval's block of the global Hessian: with `x_X,m = Σ_s W_X[s] u_{m,s}`,
/// `∂²/∂u_{m,s}∂u_{p,t} = Σ_{X,Y} W_X[s] W_Y[t] hx[X m][Y p]`.
/// `W_X[s] W_Y[t]` at `[4s + t][3X + Y]` for the weights `w` of one Gauss
/// point (X, Y over q, v, a). Every interval has the same length, so the two
/// Gauss points' tables are computed once per transcription.
pub(crate) type WeightProducts = [[f64; 9]; 16];

/// The [`WeightProducts`] of `w`.
pub(crate) fn weight_products(w: &StateWeights) -> WeightProducts {
    let wx = [&w.q, &w.v, &w.a];
    let mut k = [[0.0; 9]; 16];
    for s in 0..4 {
        for t in 0..4 {
            for x in 0..3 {
                for y in 0..3 {
                    k[s * 4 + t][x * 3 + y] = wx[x][s] * wx[y][t];
                }
            }
        }
    }
    k
}

/// The sums run over (X, Y) in the same order as the term-by-term formula,
/// so the values are the same to the last bit; the (X, Y) blocks of hx that
/// vanish (the (v, a) and (a, a) parts of an inverse dynamics linear in a)
/// are skipped.
fn scatter_point_hessian(
    nd: usize,
    hx: &[f64],
    k: &WeightProducts,
    slots: &[usize],
    values: &mut [f64],
) {
    let nx = 3 * nd;
    let nl = 4 * nd;
    for m in 0..nd {
        for pp in 0..nd {
            let mut blk = [0.0; 9];
            let mut used = [false; 9];
            let mut any = false;
            for x in 0..3 {
                for y in 0..3 {
                    let v = hx[(x * nd + m) * nx + y * nd + pp];
                    blk[x * 3 + y] = v;
                    used[x * 3 + y] = v != 0.0;
                    any |= v != 0.0;
                }
            }
            if !any {
                continue;
            }
            for s in 0..4 {
                let r = local_index(nd, m, s);
                for t in 0..4 {
                    let c = local_index(nd, pp, t);
                    if c > r {
                        continue;
                    }
                    let kst = &k[s * 4 + t];
                    let mut sum = 0.0;
                    for e in 0..9 {
                        if used[e] {
                            sum += kst[e] * blk[e];
                        }
                    }
                    values[slots[r * nl + c]] += sum;
                }
            }
        }
    }
}

#[cfg(test)]
mod scatter_check {
    use super::*;

    /// The defining sum, term by term.
    fn term_by_term(nd: usize, hx: &[f64], w: &StateWeights, slots: &[usize], values: &mut [f64]) {
        let nx = 3 * nd;
        let nl = 4 * nd;
        let wx = [&w.q, &w.v, &w.a];
        for m in 0..nd {
            for s in 0..4 {
                let r = local_index(nd, m, s);
                for pp in 0..nd {
                    for t in 0..4 {
                        let c = local_index(nd, pp, t);
                        if c > r {
                            continue;
                        }
                        let mut sum = 0.0;
                        for (x, wxs) in wx.iter().enumerate() {
                            for (y, wyt) in wx.iter().enumerate() {
                                sum += wxs[s] * wyt[t] * hx[(x * nd + m) * nx + y * nd + pp];
                            }
                        }
                        values[slots[r * nl + c]] += sum;
                    }
                }
            }
        }
    }

    #[test]
    fn the_point_hessian_scatter_is_the_term_by_term_sum_to_the_bit() {
        for nd in [1usize, 2, 4] {
            let (nx, nl) = (3 * nd, 4 * nd);
            let mut seed = 12345u64;
            let mut rnd = || {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            };
            let mut hx = vec![0.0; nx * nx];
            for r in 0..nx {
                for c in 0..=r {
                    // Zero (v, a) and (a, a) blocks, as an inverse dynamics has.
                    let v = if r >= 2 * nd && c >= nd { 0.0 } else { rnd() };
                    hx[r * nx + c] = v;
                    hx[c * nx + r] = v;
                }
            }
            let mut w4 = || [rnd(), rnd(), rnd(), rnd()];
            let w = StateWeights {
                q: w4(),
                v: w4(),
                a: w4().map(|x| 1e6 * x),
                jerk: [0.0; 4],
            };
            let slots: Vec<usize> = (0..nl * nl).collect();
            let (mut a, mut b) = (vec![0.0; nl * nl], vec![0.0; nl * nl]);
            scatter_point_hessian(nd, &hx, &weight_products(&w), &slots, &mut a);
            term_by_term(nd, &hx, &w, &slots, &mut b);
            assert_eq!(a, b, "nd = {nd}");
            assert!(a.iter().any(|x| *x != 0.0));
        }
    }
}
