//! Solving one case (model × variant × criterion × backend) and collecting
//! everything reports and scripts read.

use crate::backends::Backend;
use crate::model::{transcribe, GridOverride, ModelDynamics};
use crate::Error;
use mechanics::file::Variant;
use mechanics::ModelFile;
use nlp::{Nlp, Options, Solution};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;
use tfe::{Criterion, Kind, Transcription};

/// One case to solve.
#[derive(Debug, Clone)]
pub struct Case<'a> {
    /// The model file.
    pub model: &'a ModelFile,
    /// A variant of its problem, if any.
    pub variant: Option<&'a Variant>,
    /// The criterion (weight from the file).
    pub criterion: Criterion,
    /// The backend.
    pub backend: Backend,
    /// Grid overrides.
    pub grid: GridOverride,
    /// Number of starts of the deterministic multi-start (1: the interpolated guess only).
    pub starts: usize,
    /// Solver settings.
    pub options: Options,
    /// What the solve shows on standard error.
    pub progress: crate::progress::Progress,
    /// Solve even beyond the backend's size limit.
    pub force: bool,
}

/// The five cost terms of a solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Costs {
    /// Π_cc.
    pub cc: f64,
    /// Π_ct.
    pub ct: f64,
    /// Π_qj.
    pub qj: f64,
    /// Π_qa.
    pub qa: f64,
    /// Π_qv.
    pub qv: f64,
}

impl Costs {
    /// From `[Π_cc, Π_ct, Π_qj, Π_qa, Π_qv]`.
    pub fn from_array(a: [f64; 5]) -> Costs {
        Costs {
            cc: a[0],
            ct: a[1],
            qj: a[2],
            qa: a[3],
            qv: a[4],
        }
    }
    /// As `[Π_cc, Π_ct, Π_qj, Π_qa, Π_qv]`.
    pub fn to_array(self) -> [f64; 5] {
        [self.cc, self.ct, self.qj, self.qa, self.qv]
    }
}

/// One solve as the bench's `--json` reports it. Field names are an
/// interface: add, never rename.
#[derive(Debug, Clone, Serialize)]
#[allow(non_snake_case)]
pub struct Run {
    /// Model name.
    pub model: String,
    /// Variant name, absent for the base problem.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    /// Criterion (`"cc"`, …).
    pub criterion: String,
    /// Backend (`"ipopt"`, …).
    pub backend: String,
    /// Duration (s).
    pub T: f64,
    /// N_t.
    pub nt: usize,
    /// N_k.
    pub nk: usize,
    /// Number of NLP variables.
    pub n_vars: usize,
    /// Number of NLP constraint rows.
    pub n_constraints: usize,
    /// Non-zeros of the constraint Jacobian.
    pub jac_nnz: usize,
    /// Non-zeros of the Lagrangian's Hessian (one triangle).
    pub hess_nnz: usize,
    /// Shared status (`"solved"`, `"infeasible"`, …).
    pub status: String,
    /// The backend's own status name.
    pub raw_status: String,
    /// The backend's own status code.
    pub raw_code: i32,
    /// Detail on the status (a failed callback's message), if any.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub status_message: String,
    /// Iterations of the kept solve.
    pub iterations: usize,
    /// Wall time of all solves of this case (s).
    pub wall_s: f64,
    /// Time inside our callbacks (s), all solves.
    pub callback_s: f64,
    /// Time in the backend's factorisations and triangular solves (s), all
    /// solves, where the backend measures it (the SQP).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub linear_s: Option<f64>,
    /// The part of `linear_s` in numeric factorisations (s), where the
    /// backend measures it (the SQP); the rest is triangular solves and
    /// their refinement.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub factor_s: Option<f64>,
    /// Numeric factorisations, all solves, where the backend counts them
    /// (the SQP).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub factorizations: Option<usize>,
    /// QP iterations summed over all solves, where the backend solves QPs
    /// iteratively (the SQP).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qp_iterations: Option<usize>,
    /// Time to transcribe the problem (s).
    pub build_s: f64,
    /// Peak resident memory of the process during the solves (MiB; Linux).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_rss_mib: Option<f64>,
    /// That peak less the resident memory before the solves (MiB): what
    /// the solves themselves took.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solve_rss_mib: Option<f64>,
    /// N_t of the coarser solution this solve started from (grid
    /// continuation), absent for a cold start.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub continued_from: Option<usize>,
    /// The wall time of every repeat of this solve (s; `bench --repeat N`
    /// with N > 1), in order; the run kept is the fastest, so `wall_s` is
    /// their least and every other time is that repeat's. Empty when the
    /// solve ran once.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wall_s_repeats: Vec<f64>,
    /// Objective (weighted criterion).
    pub objective: f64,
    /// Largest bound or constraint violation.
    pub max_violation: f64,
    /// The five cost terms, unweighted.
    pub costs: Costs,
    /// ‖c‖_T = sqrt(2 Π_cc / T).
    pub force_norm: f64,
    /// The model's named scalar results.
    pub outputs: BTreeMap<String, f64>,
    /// Findings about the data or the optimum (inconsistent boundary data, a
    /// degenerate optimum, a pulling ground).
    pub warnings: Vec<String>,
    /// For a solve that did not converge: what was wrong at its last
    /// iterate, in the model's terms (the worst violated constraints, the
    /// controls on their bounds) and a hint. Empty for a success.
    pub diagnostics: Vec<String>,
    /// The constraint tolerance the backend was given (the asked one, or
    /// the round-off floor of the rows where that is larger).
    pub constraint_tolerance: Option<f64>,
    /// Starts tried.
    pub starts: usize,
    /// Distinct local optima found among the converged starts (objective differing by > 1e-6 relative).
    pub distinct_optima: usize,
    /// States, thesis ordering: per station (q1, q̇1, q2, q̇2, …).
    pub Q: Vec<f64>,
    /// Controls: per control station (c1, …, c_Nc).
    pub C: Vec<f64>,
}

/// A solved case: the record, the problem and the backend's solution.
pub struct Solved {
    /// The record.
    pub run: Run,
    /// The transcribed problem (for evaluating the solution anywhere in time).
    pub problem: Transcription<ModelDynamics>,
    /// The backend's solution.
    pub solution: Solution,
    /// Time series in model terms.
    pub series: crate::derived::Series,
}

/// A deterministic perturbation of the interpolated guess for start `k >= 1`:
/// a half-sine bump of up to 0.5 rad (or m) on every coordinate, with the
/// matching rates, clipped into the bounds.
fn perturbed_start(p: &Transcription<ModelDynamics>, k: usize) -> Vec<f64> {
    let g = *p.grid();
    let mut z = p.interpolated_guess();
    let mut seed = 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(k as u64 + 1);
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let amp: Vec<f64> = (0..g.nd).map(|_| 0.5 * next()).collect();
    let w = std::f64::consts::PI / g.duration;
    for j in 0..=g.nt {
        let t = g.station_time(j);
        for (i, a) in amp.iter().enumerate() {
            z[g.q(j, i, Kind::Value)] += a * (w * t).sin();
            z[g.q(j, i, Kind::Rate)] += a * w * (w * t).cos();
        }
    }
    let (lo, up) = p.variable_bounds();
    for (i, x) in z.iter_mut().enumerate() {
        *x = x.clamp(lo[i], up[i]);
    }
    z
}

/// Transcribes and solves one case from its interpolated guess.
pub fn solve_case(case: &Case) -> Result<Solved, Error> {
    solve_case_from(case, None)
}

/// Transcribes and solves one case; with `start`, from that solution of the
/// same case, on another grid (grid continuation) or on this one by another
/// backend (a cross-check), moved onto this grid ([`tfe::regrid`]) and
/// clipped into the bounds, with its multipliers where the backend takes
/// them (one start only).
pub fn solve_case_from(case: &Case, start: Option<&Solved>) -> Result<Solved, Error> {
    let spec = match case.variant {
        Some(v) => case.model.problem.with_variant(v),
        None => case.model.problem.clone(),
    };
    let solver = case
        .backend
        .solver()
        .map_err(|reason| nlp::SolveError::Unavailable {
            backend: case.backend.to_string(),
            reason,
        })?;
    let built = Instant::now();
    let mut problem = transcribe(case.model, &spec, case.criterion, case.grid)?;
    let build_s = built.elapsed().as_secs_f64();
    if let Some(max_vars) = solver.capabilities().max_vars {
        let n_vars = problem.n_vars();
        if n_vars > max_vars && !case.force {
            let estimate = match solver.estimate(n_vars, problem.n_constraints()) {
                Some(e) => format!(
                    ": about {:.0} MiB and {:.2} s per iteration",
                    e.bytes / 1048576.0,
                    e.seconds_per_iteration
                ),
                None => String::new(),
            };
            return Err(Error::TooLarge {
                backend: case.backend.to_string(),
                n_vars,
                max_vars,
                estimate,
            });
        }
    }
    let base = problem.initial().to_vec();
    let warm: Option<Vec<f64>> = start.map(|from| {
        let mut z = tfe::regrid(from.problem.grid(), &from.solution.x, problem.grid());
        let (lo, up) = problem.variable_bounds();
        for (i, x) in z.iter_mut().enumerate() {
            *x = x.clamp(lo[i], up[i]);
        }
        z
    });

    // The coarse solve's multipliers moved onto this grid, for a backend
    // that takes them.
    let duals = start
        .filter(|from| {
            solver.capabilities().warm_multipliers && from.solution.status.kind.is_success()
        })
        .map(|from| {
            problem.regrid_multipliers(
                &from.problem,
                &nlp::Multipliers::from_solution(&from.solution),
            )
        });
    // No tolerance below the rows' round-off floor (fine grids): raised, and said so.
    let mut options = case.options.clone();
    let mut notes = Vec::new();
    // (A model that fails at the start point is the backend's to report.)
    let floor = problem
        .residual_floor(warm.as_deref().unwrap_or(&base))
        .unwrap_or(0.0);
    if let Some(t) = options.constraint_tolerance {
        if floor > t {
            let raised = round_up(floor);
            notes.push(format!(
                "constraint tolerance raised from {t:.1e} to {raised:.1e}: below that the rows are round-off at N_t = {} (their terms reach {:.1e} times ε)",
                problem.grid().nt,
                floor / f64::EPSILON
            ));
            options.constraint_tolerance = Some(raised);
        }
    }
    // A start with multipliers is tried for a few iterations: where the
    // coarse optimum is far from this grid's (the gait, whose optimum moves
    // with N_t), it stalls, and the solve starts again from the primal values.
    let mut warm_options = options.clone();
    warm_options.max_iterations = Some(
        options
            .max_iterations
            .unwrap_or(WARM_ATTEMPT_ITERATIONS)
            .min(WARM_ATTEMPT_ITERATIONS),
    );
    let starts = if warm.is_some() {
        1
    } else {
        case.starts.max(1)
    };
    crate::memory::reset_peak();
    let resident_before = crate::memory::resident_mib();
    let mut best: Option<Solution> = None;
    let mut first: Option<Solution> = None;
    let (mut wall, mut callbacks) = (0.0, 0.0);
    let (mut linear, mut factor): (Option<f64>, Option<f64>) = (None, None);
    let (mut factorizations, mut qp_iterations): (Option<usize>, Option<usize>) = (None, None);
    let mut optima: Vec<f64> = Vec::new();
    let solving = Instant::now();
    for k in 0..starts {
        let z0 = if let Some(z) = &warm {
            z.clone()
        } else if k == 0 {
            base.clone()
        } else {
            perturbed_start(&problem, k)
        };
        problem.set_initial_point(&z0)?;
        let prefix = if starts > 1 {
            format!("start {}/{starts}, ", k + 1)
        } else {
            String::new()
        };
        let mut quiet = nlp::NoObserver;
        let mut display;
        let inner: &mut dyn nlp::Observer =
            if crate::progress::SolveDisplay::shows_anything(case.progress) {
                display = crate::progress::SolveDisplay::new(case.progress, solving, prefix);
                &mut display
            } else {
                &mut quiet
            };
        // Ctrl-C or SIGTERM (once the handler is installed) stops the solve
        // at its next iteration; its last iterate is the result.
        let mut interruptible = crate::interrupt::Interruptible { inner };
        let observer: &mut dyn nlp::Observer = &mut interruptible;
        let s = match &duals {
            Some(m) => {
                let mut progress = WarmProgress {
                    inner: &mut *observer,
                    watch: case.backend == crate::Backend::Sqp,
                    first: f64::NAN,
                    best: f64::INFINITY,
                    gave_up: false,
                };
                let tried = solver.solve_warm(&problem, &warm_options, &mut progress, m)?;
                let (gave_up, first, best) = (progress.gave_up, progress.first, progress.best);
                if tried.status.kind.is_success() || crate::interrupt::requested() {
                    tried
                } else {
                    notes.push(if gave_up {
                        format!(
                            "the start with the coarse grid's multipliers made no progress (its dual infeasibility {best:.1e} at best in {} iterations, from {first:.1e}); solved again from its primal values (the iterations and times count both)",
                            tried.iterations
                        )
                    } else {
                        format!(
                            "the start with the coarse grid's multipliers ended {} after {} iterations; solved again from its primal values (the iterations and times count both)",
                            tried.status.kind.as_str(),
                            tried.iterations
                        )
                    });
                    let mut again = solver.solve_observed(&problem, &options, observer)?;
                    again.iterations += tried.iterations;
                    again.wall_time += tried.wall_time;
                    again.callback_time += tried.callback_time;
                    for (a, t) in [
                        (&mut again.linear_solver_time, tried.linear_solver_time),
                        (&mut again.factorization_time, tried.factorization_time),
                    ] {
                        if let (Some(a), Some(t)) = (a, t) {
                            *a += t;
                        }
                    }
                    for (a, t) in [
                        (&mut again.factorizations, tried.factorizations),
                        (&mut again.qp_iterations, tried.qp_iterations),
                    ] {
                        if let (Some(a), Some(t)) = (a, t) {
                            *a += t;
                        }
                    }
                    again
                }
            }
            None => solver.solve_observed(&problem, &options, observer)?,
        };
        wall += s.wall_time;
        callbacks += s.callback_time;
        if let Some(t) = s.linear_solver_time {
            *linear.get_or_insert(0.0) += t;
        }
        if let Some(t) = s.factorization_time {
            *factor.get_or_insert(0.0) += t;
        }
        if let Some(f) = s.factorizations {
            *factorizations.get_or_insert(0) += f;
        }
        if let Some(q) = s.qp_iterations {
            *qp_iterations.get_or_insert(0) += q;
        }
        if s.status.kind.is_success() {
            if !optima
                .iter()
                .any(|f| (f - s.objective).abs() <= 1e-6 * f.abs().max(1e-12))
            {
                optima.push(s.objective);
            }
            if best.as_ref().is_none_or(|b| s.objective < b.objective) {
                best = Some(s.clone());
            }
        }
        if first.is_none() {
            first = Some(s);
        }
        if crate::interrupt::requested() {
            break;
        }
    }
    let peak_rss_mib = crate::memory::peak_mib();
    problem.set_initial_point(&base)?;
    let solution = best.or(first).expect("at least one start ran");
    let (jac_nnz, hess_nnz) = {
        use nlp::Nlp;
        (
            problem.jacobian_structure().len(),
            problem.hessian_structure().len(),
        )
    };
    let g = *problem.grid();
    let costs = problem.cost_terms(&solution.x);
    let mut run = Run {
        model: case.model.name.clone(),
        variant: case.variant.map(|v| v.name.clone()),
        criterion: case.criterion.to_string(),
        backend: case.backend.to_string(),
        T: g.duration,
        nt: g.nt,
        nk: g.nk,
        n_vars: problem.n_vars(),
        n_constraints: problem.n_constraints(),
        jac_nnz,
        hess_nnz,
        status: solution.status.kind.as_str().to_string(),
        raw_status: solution.status.raw_name.clone(),
        raw_code: solution.status.raw_code,
        status_message: solution.status.message.clone(),
        iterations: solution.iterations,
        wall_s: wall,
        callback_s: callbacks,
        linear_s: linear,
        factor_s: factor,
        factorizations,
        qp_iterations,
        build_s,
        peak_rss_mib,
        solve_rss_mib: peak_rss_mib
            .zip(resident_before)
            .map(|(p, r)| (p - r).max(0.0)),
        continued_from: start.map(|from| from.problem.grid().nt),
        wall_s_repeats: Vec::new(),
        objective: solution.objective,
        max_violation: solution.max_violation,
        costs: Costs::from_array(costs),
        force_norm: tfe::outputs::force_norm(costs[0], g.duration),
        outputs: BTreeMap::new(),
        warnings: crate::derived::data_warnings(case.model, &spec, g.nt),
        diagnostics: crate::diagnose::diagnose(
            &problem,
            case.model,
            &solution.x,
            solution.status.kind,
            options.constraint_tolerance.unwrap_or(1e-6),
        ),
        constraint_tolerance: None,
        starts,
        distinct_optima: optima.len(),
        Q: solution.x[..g.n_q()].to_vec(),
        C: solution.x[g.n_q()..].to_vec(),
    };
    let derived = crate::derived::derive(case.model, &spec, &problem, &solution.x, case.criterion);
    run.outputs = derived.outputs;
    run.warnings.extend(derived.warnings);
    run.warnings.extend(notes);
    run.constraint_tolerance = options.constraint_tolerance;
    Ok(Solved {
        run,
        problem,
        solution,
        series: derived.series,
    })
}

impl Run {
    /// Whether the status is a success.
    pub fn succeeded(&self) -> bool {
        converged(&self.status)
    }
}

/// Whether a shared status is a success (`solved` or `acceptable`).
pub fn converged(status: &str) -> bool {
    matches!(status, "solved" | "acceptable")
}

/// Iterations a start with multipliers gets before the solve falls back to
/// the primal start. With them, Ipopt needs at most 14 iterations per level
/// (`bench --continuation`): the sagittal arm 12, 9 and 8 at N_t = 128, 512
/// and 2048, the horizontal arms 1 to 3, the jump 13 and 14 and the muscle
/// arm 10 to 14 at 128 and 512.
const WARM_ATTEMPT_ITERATIONS: usize = 25;

/// Iterations of the SQP's start with multipliers within which its dual
/// infeasibility must fall below [`WARM_PROGRESS`] times the start's.
/// Where the coarse multipliers fit, it falls by a factor of 200 or more
/// in the first iteration (the sagittal arm's α_cc from 26 to 6.5e-3 and
/// 2.6e-6 at N_t = 128, the jump's from 2e7 to 4.5e3 and 3.5e2, the muscle
/// arm's α_ct from 0.25 to 5.7e-6, weightlifting α_ct from 33 to 0.16 and
/// 8.2e-4, the small horizontal arm's α_qj from 9.1 to 3.0e-4); on the
/// consistent gait, whose optimum moves with the grid, it stayed at 2.3e4
/// for all 25 iterations of [`WARM_ATTEMPT_ITERATIONS`], each a whole QP
/// (`bench --backend sqp --grid 32,128 --continuation --option
/// sqp:print_level=1`).
const WARM_PROGRESS_ITERATIONS: usize = 5;

/// See [`WARM_PROGRESS_ITERATIONS`].
const WARM_PROGRESS: f64 = 1e-2;

/// The observer of a start with multipliers: passes every iteration on,
/// and where `watch` is set stops the solve once [`WARM_PROGRESS_ITERATIONS`]
/// iterations have not brought the dual infeasibility below
/// [`WARM_PROGRESS`] times the start's (`gave_up`).
struct WarmProgress<'a> {
    inner: &'a mut dyn nlp::Observer,
    watch: bool,
    first: f64,
    best: f64,
    gave_up: bool,
}

impl nlp::Observer for WarmProgress<'_> {
    fn on_iteration(&mut self, info: &nlp::IterInfo) -> std::ops::ControlFlow<()> {
        let flow = self.inner.on_iteration(info);
        let dual = info.dual_infeasibility;
        if !self.watch || flow.is_break() || !dual.is_finite() {
            return flow;
        }
        if self.first.is_nan() {
            self.first = dual;
        }
        self.best = self.best.min(dual);
        if info.iteration >= WARM_PROGRESS_ITERATIONS && self.best > WARM_PROGRESS * self.first {
            self.gave_up = true;
            return std::ops::ControlFlow::Break(());
        }
        flow
    }
}

/// `x` rounded up to two significant digits.
fn round_up(x: f64) -> f64 {
    let scale = 10f64.powf(x.log10().floor() - 1.0);
    (x / scale).ceil() * scale
}
