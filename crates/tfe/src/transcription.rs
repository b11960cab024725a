//! The transcribed problem: bounds, rows and sparsity fixed at construction.
//!
//! Unknowns `z = (Q, C)` (see [`crate::grid`]). Rows, in order:
//! 1. equilibrium `ID(q, v, a) − E_c c = 0` at the two Gauss points of every
//!    interval: row `(2j + g) N_d + i`;
//! 2. general linear rows (zero end accelerations, multi-coordinate
//!    restrictions at every station);
//! 3. station constraints, station by station;
//! 4. collocation constraints, constraint by constraint, then point by point
//!    (the same order as the equilibrium rows).
//!
//! Prescribed single values and single-coordinate restrictions become
//! variable bounds (a prescribed value is a fixed variable), so they add no rows.

use crate::basis::{gauss_points, StateWeights};
use crate::costs::{cost_matrix, cost_rows, Criterion, SquaredRows, SymmetricTriplets};
use crate::dynamics::Dynamics;
use crate::grid::{Grid, Kind};
use crate::problem::{
    CollocationConstraint, LinearRow, ProblemBuilder, ProblemError, StationConstraint,
};
use std::collections::HashMap;

/// One collocation point: where it is and how states and controls are
/// interpolated there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Collocation {
    pub weights: StateWeights,
    pub time: f64,
    pub control_interval: usize,
    pub control_s: f64,
}

/// The temporal-finite-element transcription of a problem; implements [`nlp::Nlp`].
pub struct Transcription<D: Dynamics> {
    pub(crate) dynamics: D,
    pub(crate) grid: Grid,
    pub(crate) weights: [f64; 5],
    /// Each criterion as a sum of squares (values and gradients).
    pub(crate) costs: Vec<SquaredRows>,
    pub(crate) x_lower: Vec<f64>,
    pub(crate) x_upper: Vec<f64>,
    pub(crate) g_lower: Vec<f64>,
    pub(crate) g_upper: Vec<f64>,
    pub(crate) linear_rows: Vec<LinearRow>,
    /// Per linear row, the station it holds at (restrictions), or `None`
    /// (conditions at one instant, e.g. zero end accelerations).
    pub(crate) linear_row_stations: Vec<Option<usize>>,
    pub(crate) station_constraints: Vec<StationConstraint>,
    pub(crate) collocation_constraints: Vec<CollocationConstraint>,
    /// (constraint index, station) per block of station rows.
    pub(crate) station_rows: Vec<(usize, usize)>,
    /// Per interval, the collocation data of its two Gauss points.
    pub(crate) points: Vec<[Collocation; 2]>,
    /// Per Gauss point, the products of its state weights (the same in
    /// every interval), for carrying point Hessians to the unknowns.
    pub(crate) weight_products: [crate::assembly::WeightProducts; 2],
    /// Per coordinate row, the controls with a structurally non-zero `E_c` entry.
    pub(crate) control_cols: Vec<Vec<usize>>,
    pub(crate) jac_structure: Vec<(usize, usize)>,
    pub(crate) hess_structure: Vec<(usize, usize)>,
    /// Per interval, local lower-triangle `(r, c)` of the `4N_d` block → Hessian slot.
    pub(crate) hess_slots: Vec<Vec<usize>>,
    /// Constant cost Hessian entries as (slot, value).
    pub(crate) hess_cost: Vec<(usize, f64)>,
    /// Per collocation point, its `3N_d × 3N_d` dynamics Hessian, kept
    /// between calls so that the Hessian evaluation does not allocate.
    pub(crate) point_hessians: std::sync::Mutex<Vec<f64>>,
    /// Per interval, its dense `4N_d × 4N_d` block of the constraints'
    /// Hessian, kept between calls of the convexified Hessian (sized on
    /// the first; empty where it is never asked for).
    pub(crate) interval_blocks: std::sync::Mutex<Vec<f64>>,
    /// Most threads the evaluation may use (default: the machine's cores).
    pub(crate) threads: usize,
    pub(crate) initial: Vec<f64>,
    pub(crate) fixed_names: HashMap<usize, String>,
}

impl<D: Dynamics> Transcription<D> {
    pub(crate) fn new(b: ProblemBuilder<D>) -> Result<Self, ProblemError> {
        let g = b.grid;
        let n = g.n_vars();
        let (nd, nt) = (g.nd, g.nt);

        // Variable bounds: restrictions on one coordinate, control bounds, then fixes.
        let mut x_lower = vec![f64::NEG_INFINITY; n];
        let mut x_upper = vec![f64::INFINITY; n];
        let mut linear_rows: Vec<LinearRow> = b.equalities.clone();
        let mut linear_row_stations: Vec<Option<usize>> = vec![None; linear_rows.len()];
        for r in &b.restrictions {
            if let [(i, w)] = r.terms[..] {
                if w == 0.0 {
                    return Err(ProblemError::Invalid(format!(
                        "restriction {} has a zero coefficient",
                        r.name
                    )));
                }
                let (lo, up) = if w > 0.0 {
                    (r.lower / w, r.upper / w)
                } else {
                    (r.upper / w, r.lower / w)
                };
                for j in 0..=nt {
                    let k = g.q(j, i, Kind::Value);
                    x_lower[k] = x_lower[k].max(lo);
                    x_upper[k] = x_upper[k].min(up);
                    if x_lower[k] > x_upper[k] {
                        return Err(ProblemError::IllPosed(format!(
                            "restriction {} contradicts another restriction",
                            r.name
                        )));
                    }
                }
            } else {
                for j in 0..=nt {
                    linear_row_stations.push(Some(j));
                    linear_rows.push(LinearRow {
                        name: format!("restriction {} at station {j}", r.name),
                        terms: r
                            .terms
                            .iter()
                            .map(|&(i, w)| (g.q(j, i, Kind::Value), w))
                            .collect(),
                        lower: r.lower,
                        upper: r.upper,
                    });
                }
            }
        }
        for k in 0..g.nk {
            for c in 0..g.nc {
                x_lower[g.c(k, c)] = b.control_lower[c];
                x_upper[g.c(k, c)] = b.control_upper[c];
            }
        }
        let mut fixed: HashMap<usize, f64> = HashMap::new();
        let mut fixed_names = HashMap::new();
        for (k, value, name) in &b.fixes {
            if let Some(prev) = fixed.insert(*k, *value) {
                if prev != *value {
                    return Err(ProblemError::IllPosed(format!(
                        "{name} is prescribed twice, as {prev} and as {value}"
                    )));
                }
            }
            if *value < x_lower[*k] - 1e-12 || *value > x_upper[*k] + 1e-12 {
                return Err(ProblemError::IllPosed(format!(
                    "boundary value {name} = {value} lies outside its restriction [{}, {}]",
                    x_lower[*k], x_upper[*k]
                )));
            }
            x_lower[*k] = *value;
            x_upper[*k] = *value;
            fixed_names.insert(*k, name.clone());
        }
        // A linear row over fixed variables only must hold already.
        for row in &linear_rows {
            if row.terms.iter().all(|(k, _)| fixed.contains_key(k)) {
                let v: f64 = row.terms.iter().map(|(k, w)| w * fixed[k]).sum();
                if v < row.lower - 1e-9 || v > row.upper + 1e-9 {
                    return Err(ProblemError::IllPosed(format!(
                        "{} is violated by the prescribed boundary values: {v} is outside [{}, {}]",
                        row.name, row.lower, row.upper
                    )));
                }
            }
        }

        // Rows and their bounds.
        let n_eq = 2 * nd * nt;
        let mut g_lower = vec![0.0; n_eq];
        let mut g_upper = vec![0.0; n_eq];
        for row in &linear_rows {
            g_lower.push(row.lower);
            g_upper.push(row.upper);
        }
        let mut station_rows = Vec::new();
        for (ci, c) in b.station_constraints.iter().enumerate() {
            for &j in &c.stations {
                station_rows.push((ci, j));
                g_lower.extend_from_slice(&c.lower);
                g_upper.extend_from_slice(&c.upper);
            }
        }
        for c in &b.collocation_constraints {
            for _ in 0..2 * nt {
                g_lower.extend_from_slice(&c.lower);
                g_upper.extend_from_slice(&c.upper);
            }
        }

        // Collocation points.
        let h = g.h();
        let points: Vec<[Collocation; 2]> = (0..nt)
            .map(|j| {
                gauss_points().map(|xi| {
                    let time = g.station_time(j) + xi * h;
                    let (control_interval, control_s) = g.control_interval(time);
                    Collocation {
                        weights: StateWeights::at(xi, h),
                        time,
                        control_interval,
                        control_s,
                    }
                })
            })
            .collect();
        let control_cols: Vec<Vec<usize>> = (0..nd)
            .map(|i| {
                (0..g.nc)
                    .filter(|&c| b.dynamics.actuation(i, c) != 0.0)
                    .collect()
            })
            .collect();

        // Jacobian structure (no duplicates by construction).
        let mut jac = Vec::new();
        for (j, pts) in points.iter().enumerate() {
            for (gp, p) in pts.iter().enumerate() {
                for (i, cols) in control_cols.iter().enumerate() {
                    let row = (2 * j + gp) * nd + i;
                    for m in 0..nd {
                        for s in 0..4 {
                            jac.push((row, interval_var(&g, j, m, s)));
                        }
                    }
                    for &c in cols {
                        jac.push((row, g.c(p.control_interval, c)));
                        jac.push((row, g.c(p.control_interval + 1, c)));
                    }
                }
            }
        }
        let mut merged_rows = Vec::with_capacity(linear_rows.len());
        for (r, row) in linear_rows.iter().enumerate() {
            let mut terms: Vec<(usize, f64)> = Vec::new();
            for &(k, w) in &row.terms {
                match terms.iter_mut().find(|(kk, _)| *kk == k) {
                    Some(t) => t.1 += w,
                    None => terms.push((k, w)),
                }
            }
            for &(k, _) in &terms {
                jac.push((n_eq + r, k));
            }
            merged_rows.push(LinearRow {
                terms,
                ..row.clone()
            });
        }
        let mut row = n_eq + merged_rows.len();
        for &(ci, j) in &station_rows {
            let f = &b.station_constraints[ci].function;
            // Unknowns interleaved (q1, q̇1, q2, …): the rates are the odd ones.
            let step = if f.uses_rates() { 1 } else { 2 };
            for _ in 0..f.n_outputs() {
                for m in (0..2 * nd).step_by(step) {
                    jac.push((row, g.q(j, 0, Kind::Value) + m));
                }
                row += 1;
            }
        }
        for c in &b.collocation_constraints {
            for j in 0..nt {
                for _ in 0..2 * c.function.n_outputs() {
                    for m in 0..nd {
                        for s in 0..4 {
                            jac.push((row, interval_var(&g, j, m, s)));
                        }
                    }
                    row += 1;
                }
            }
        }

        // Hessian structure: each interval's 4N_d block (lower), shared
        // station blocks merged, plus the control-cost entries.
        let mut slot_of: HashMap<(usize, usize), usize> = HashMap::new();
        let mut hess = Vec::new();
        let mut slot = |r: usize, c: usize, hess: &mut Vec<(usize, usize)>| -> usize {
            let key = if r >= c { (r, c) } else { (c, r) };
            *slot_of.entry(key).or_insert_with(|| {
                hess.push(key);
                hess.len() - 1
            })
        };
        let nl = 4 * nd;
        let first = |j: usize| g.q(j, 0, Kind::Value);
        let mut hess_slots = Vec::with_capacity(nt);
        for j in 0..nt {
            let mut slots = vec![usize::MAX; nl * nl];
            for r in 0..nl {
                for c in 0..=r {
                    slots[r * nl + c] = slot(first(j) + r, first(j) + c, &mut hess);
                }
            }
            hess_slots.push(slots);
        }
        let costs: Vec<SquaredRows> = Criterion::ALL.iter().map(|&c| cost_rows(&g, c)).collect();
        let mut combined = SymmetricTriplets::default();
        for (w, c) in b.weights.iter().zip(Criterion::ALL) {
            if *w != 0.0 {
                combined
                    .0
                    .extend(cost_matrix(&g, c).0.iter().map(|&(r, c, v)| (r, c, w * v)));
            }
        }
        let hess_cost = combined
            .0
            .iter()
            .map(|&(r, c, v)| (slot(r, c, &mut hess), v))
            .collect();

        let mut t = Transcription {
            dynamics: b.dynamics,
            grid: g,
            weights: b.weights,
            costs,
            x_lower,
            x_upper,
            g_lower,
            g_upper,
            linear_rows: merged_rows,
            linear_row_stations,
            station_constraints: b.station_constraints,
            collocation_constraints: b.collocation_constraints,
            station_rows,
            weight_products: [0, 1].map(|gp| {
                crate::assembly::weight_products(&StateWeights::at(gauss_points()[gp], g.h()))
            }),
            points,
            control_cols,
            jac_structure: jac,
            hess_structure: hess,
            hess_slots,
            hess_cost,
            point_hessians: std::sync::Mutex::new(Vec::new()),
            interval_blocks: std::sync::Mutex::new(Vec::new()),
            threads: default_threads(),
            initial: vec![0.0; n],
            fixed_names,
        };
        t.initial = t.interpolated_guess();
        Ok(t)
    }

    /// Sets the threads that evaluate the collocation points (at least 1;
    /// the default is [`default_threads`]).
    /// The values do not depend on it: each is computed by one thread.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
    }

    /// The grid and layout.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The model.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// The criterion weights α in the order of [`Criterion::ALL`].
    pub fn weights(&self) -> [f64; 5] {
        self.weights
    }

    /// Replaces the starting point (its length must be N_vars).
    pub fn set_initial_point(&mut self, z: &[f64]) -> Result<(), ProblemError> {
        if z.len() != self.initial.len() || z.iter().any(|v| !v.is_finite()) {
            return Err(ProblemError::Invalid(format!(
                "an initial point needs {} finite values, got {}",
                self.initial.len(),
                z.len()
            )));
        }
        self.initial = z.to_vec();
        Ok(())
    }

    /// The general linear rows (multi-coordinate restrictions, zero end
    /// accelerations), in row order after the equilibrium rows.
    pub fn linear_rows(&self) -> &[LinearRow] {
        &self.linear_rows
    }

    /// Number of nonlinear station constraints (point bands).
    pub fn n_station_constraints(&self) -> usize {
        self.station_constraints.len()
    }

    /// Number of nonlinear collocation constraints (reaction bounds).
    pub fn n_collocation_constraints(&self) -> usize {
        self.collocation_constraints.len()
    }

    /// The current starting point.
    pub fn initial(&self) -> &[f64] {
        &self.initial
    }

    /// Variable bounds `(lower, upper)`.
    pub fn variable_bounds(&self) -> (&[f64], &[f64]) {
        (&self.x_lower, &self.x_upper)
    }

    /// The five cost terms `Π_cc, Π_ct, Π_qj, Π_qa, Π_qv` at z, unweighted.
    pub fn cost_terms(&self, z: &[f64]) -> [f64; 5] {
        let mut out = [0.0; 5];
        for (o, m) in out.iter_mut().zip(&self.costs) {
            *o = m.value(z);
        }
        out
    }

    /// The number of equilibrium rows, 2 N_d N_t.
    pub fn n_equilibrium_rows(&self) -> usize {
        2 * self.grid.nd * self.grid.nt
    }

    /// What row `r` means, in model terms, for diagnostics.
    pub fn row_name(&self, r: usize) -> String {
        let g = &self.grid;
        let n_eq = self.n_equilibrium_rows();
        if r < n_eq {
            let (point, i) = (r / g.nd, r % g.nd);
            return format!(
                "equilibrium of q{}, interval {}, Gauss point {}",
                i + 1,
                point / 2,
                point % 2 + 1
            );
        }
        let r = r - n_eq;
        if r < self.linear_rows.len() {
            return self.linear_rows[r].name.clone();
        }
        let mut r = r - self.linear_rows.len();
        for &(ci, j) in &self.station_rows {
            let c = &self.station_constraints[ci];
            let n = c.function.n_outputs();
            if r < n {
                return format!("{} ({}) at station {j}", c.name, c.function.output_name(r));
            }
            r -= n;
        }
        for c in &self.collocation_constraints {
            let n = c.function.n_outputs();
            if r < 2 * g.nt * n {
                let (point, k) = (r / n, r % n);
                return format!(
                    "{} ({}) at interval {}, Gauss point {}",
                    c.name,
                    c.function.output_name(k),
                    point / 2,
                    point % 2 + 1
                );
            }
            r -= 2 * g.nt * n;
        }
        format!("row {r}")
    }

    /// q, v and a of every coordinate at time t from the unknowns z.
    pub fn state_at(&self, z: &[f64], t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let g = &self.grid;
        let mut out = (vec![0.0; g.nd], vec![0.0; g.nd], vec![0.0; g.nd]);
        state_at_time(g, z, t, &mut out.0, &mut out.1, &mut out.2);
        out
    }

    /// The times of all collocation points, interval by interval.
    pub fn collocation_times(&self) -> Vec<f64> {
        self.points
            .iter()
            .flat_map(|p| p.iter().map(|c| c.time))
            .collect()
    }

    /// What variable `k` of z is, for diagnostics (`"q2 at station 5"`,
    /// `"c1 at control station 3"`), noting a prescribed value.
    pub fn variable_name(&self, k: usize) -> String {
        let g = &self.grid;
        if k >= g.n_q() {
            let r = k - g.n_q();
            return format!("c{} at control station {}", r % g.nc + 1, r / g.nc);
        }
        let (station, within) = (k / (2 * g.nd), k % (2 * g.nd));
        let name = format!(
            "{}{} at station {station}",
            if within % 2 == 0 { "q" } else { "qdot" },
            within / 2 + 1
        );
        match self.fixed_names.contains_key(&k) {
            true => format!("{name} (prescribed)"),
            false => name,
        }
    }

    /// The jerk of every coordinate at time t (constant on each interval).
    pub fn jerk_at(&self, z: &[f64], t: f64) -> Vec<f64> {
        let g = &self.grid;
        let j = ((t / g.h()).floor().max(0.0) as usize).min(g.nt - 1);
        let w = StateWeights::at(0.5, g.h());
        (0..g.nd)
            .map(|m| {
                (0..4)
                    .map(|s| w.jerk[s] * z[interval_var(g, j, m, s)])
                    .sum()
            })
            .collect()
    }

    /// c(t) from the unknowns z.
    pub fn controls_at(&self, z: &[f64], t: f64) -> Vec<f64> {
        let (k, s) = self.grid.control_interval(t);
        let mut c = vec![0.0; self.grid.nc];
        controls(&self.grid, z, k, s, &mut c);
        c
    }
}

/// q, v and a of every coordinate at time t (clamped into [0, T]) on grid g.
pub(crate) fn state_at_time(
    g: &Grid,
    z: &[f64],
    t: f64,
    q: &mut [f64],
    v: &mut [f64],
    a: &mut [f64],
) {
    let x = (t / g.h()).clamp(0.0, g.nt as f64);
    let j = (x.floor() as usize).min(g.nt - 1);
    let w = StateWeights::at(x - j as f64, g.h());
    local_state(g, z, j, &w, q, v, a);
}

/// Index in z of local slot `s` (q^j, q̇^j, q^{j+1}, q̇^{j+1}) of coordinate m in interval j.
pub(crate) fn interval_var(g: &Grid, j: usize, m: usize, s: usize) -> usize {
    g.interval_vars(j, m)[s]
}

/// Position of that slot inside the interval's contiguous block of 4 N_d unknowns.
pub(crate) fn local_index(nd: usize, m: usize, s: usize) -> usize {
    (s / 2) * 2 * nd + 2 * m + s % 2
}

pub(crate) fn local_state(
    g: &Grid,
    z: &[f64],
    j: usize,
    w: &StateWeights,
    q: &mut [f64],
    v: &mut [f64],
    a: &mut [f64],
) {
    for m in 0..g.nd {
        let (mut qm, mut vm, mut am) = (0.0, 0.0, 0.0);
        for s in 0..4 {
            let u = z[interval_var(g, j, m, s)];
            qm += w.q[s] * u;
            vm += w.v[s] * u;
            am += w.a[s] * u;
        }
        q[m] = qm;
        v[m] = vm;
        a[m] = am;
    }
}

pub(crate) fn controls(g: &Grid, z: &[f64], k: usize, s: f64, c: &mut [f64]) {
    for (ci, out) in c.iter_mut().enumerate() {
        *out = (1.0 - s) * z[g.c(k, ci)] + s * z[g.c(k + 1, ci)];
    }
}

/// The threads a new transcription evaluates its collocation points on: 1,
/// or `OPTCON_EVAL_THREADS`. On this project's 2-core machine a second
/// thread never paid: Ipopt's own work (MUMPS, reference BLAS) is serial and
/// waits for the callbacks either way, and starting threads per call cost
/// more than it saved below N_t = 2048 (the sagittal arm at N_t = 512: 0.29 s
/// against 0.24 s, callbacks 23.6 % against 17.9 % of the solve; at 8192 the
/// callbacks took 1.37 s against 1.40 s, the gait's 4.25 s against 4.33 s).
pub fn default_threads() -> usize {
    std::env::var("OPTCON_EVAL_THREADS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .unwrap_or(1)
        .max(1)
}
