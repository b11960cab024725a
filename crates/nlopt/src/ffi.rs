//! Every `unsafe` line of the backend: the owned `nlopt_opt`, the
//! `extern "C"` trampolines NLopt calls back, and the library version.
//!
//! The trampolines cast their `void *` data back to a [`Callbacks`] that
//! holds the `&dyn Nlp`, the observer, the problem data, caches and the
//! first error. Each runs user code inside `catch_unwind`; a panic, an `Err`
//! or a non-finite value is recorded and `nlopt_force_stop` is called, so
//! NLopt returns `NLOPT_FORCED_STOP` right after the callback (SLSQP checks
//! the flag after every evaluation). After the first recorded error or an
//! observer stop, every later callback returns at once without calling user
//! code.
//!
//! At each point SLSQP evaluates the objective, then the equality
//! m-constraint, then the inequality m-constraint (`nlopt_slsqp` in NLopt
//! 2.7). Both m-constraints need `g(x)` and, when NLopt asks for gradients,
//! the Jacobian: they are computed once per point and cached, keyed by the
//! exact point. The observer is fed after the last registered callback at a
//! point, when `f` and every row at that point are known.

use std::ffi::{c_uint, c_void, CStr};
use std::ops::ControlFlow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::NonNull;
use std::time::{Duration, Instant};

use nlopt_sys as sys;
use nlp::{EvalError, IterInfo, Nlp, Observer, OptionsError, SolveError};

use crate::problem::ProblemData;
use crate::scaling::Scales;
use crate::Settings;

/// The `(major, minor, bugfix)` version of the NLopt linked at run time.
pub(crate) fn library_version() -> (i32, i32, i32) {
    let (mut major, mut minor, mut bugfix) = (0, 0, 0);
    // SAFETY: nlopt_version only writes the three ints it is handed, which
    // are valid, exclusively borrowed locals.
    unsafe { sys::nlopt_version(&mut major, &mut minor, &mut bugfix) };
    (major, minor, bugfix)
}

/// What one `nlopt_optimize` left behind.
pub(crate) struct RunOutput {
    /// The raw `nlopt_result`.
    pub code: i32,
    /// The returned free variables (NLopt's best point).
    pub y: Vec<f64>,
    /// NLopt's objective value at `y`, unscaled.
    pub opt_f: f64,
    /// `nlopt_get_errmsg` after the solve, if set.
    pub errmsg: Option<String>,
    /// Objective evaluations (NLopt's `numevals`).
    pub evaluations: usize,
    /// Seconds inside the NLP callbacks (densifying the Jacobian included,
    /// the observer excluded).
    pub callback_time: f64,
    /// Seconds from creating the `nlopt_opt` to `nlopt_optimize` returning.
    pub wall_time: f64,
    /// The first callback failure, if any.
    pub error: Option<String>,
    /// Whether the observer asked to stop.
    pub user_stopped: bool,
}

/// Creates an SLSQP optimiser over the free variables of `data`, applies
/// `settings`, runs `nlopt_optimize` once from `data.x0` and destroys it.
pub(crate) fn run(
    nlp: &dyn Nlp,
    data: &ProblemData,
    scales: &Scales,
    settings: &Settings,
    observer: &mut dyn Observer,
) -> Result<RunOutput, SolveError> {
    let nf = data.n_free();
    let (meq, mineq) = (data.eq_rows.len(), data.ineq_rows.len());
    // SLSQP's variables are the free ones divided by their factors (powers
    // of two: exact both ways).
    let down =
        |v: Vec<f64>| -> Vec<f64> { v.iter().zip(&scales.vars).map(|(x, d)| x / d).collect() };
    let lower = down(data.shrink(&data.x_lower));
    let upper = down(data.shrink(&data.x_upper));
    let mut y = down(data.shrink(&data.x0));
    // Each row's tolerance in its scaled units: the same in the NLP's.
    let eq_tol: Vec<f64> = scales
        .eq
        .iter()
        .map(|s| s * settings.constraint_tol)
        .collect();
    let ineq_tol: Vec<f64> = scales
        .ineq
        .iter()
        .map(|s| s * settings.constraint_tol)
        .collect();
    let xtol_abs = match &settings.xtol_abs {
        Some(v) if v.len() != data.n => {
            return Err(OptionsError {
                name: "xtol_abs".into(),
                reason: format!(
                    "has length {}, the problem has {} variables",
                    v.len(),
                    data.n
                ),
            }
            .into())
        }
        Some(v) => Some(down(data.shrink(v))),
        None => None,
    };

    let start = Instant::now();
    let opt = Opt::create(nf)?;
    let mut callbacks = Callbacks {
        nlp,
        data,
        scales,
        observer,
        opt: opt.raw,
        report_after: if mineq > 0 {
            Stage::Inequality
        } else if meq > 0 {
            Stage::Equality
        } else {
            Stage::Objective
        },
        point: Vec::with_capacity(nf),
        x: data.x0.clone(),
        grad: vec![0.0; data.n],
        g: vec![0.0; data.m],
        g_at: vec![0.0; nf],
        g_valid: false,
        jac: vec![0.0; data.jacobian.len()],
        jac_at: vec![0.0; nf],
        jac_valid: false,
        objective: f64::NAN,
        prev_y: Vec::new(),
        step: f64::NAN,
        evaluations: 0,
        callback_time: Duration::ZERO,
        error: None,
        user_stopped: false,
    };
    let user_data = &mut callbacks as *mut Callbacks<'_> as *mut c_void;

    // SAFETY (all setters below): `opt` is a live optimiser of dimension
    // `nf`; every array passed has the length NLopt reads (nf for bounds and
    // xtol_abs, meq / mineq for the tolerances) and lives across the call;
    // NLopt copies them. The callbacks have the exact `nlopt_func` /
    // `nlopt_mfunc` signatures. `user_data` points to `callbacks`, which
    // outlives every use NLopt makes of it: NLopt calls back only inside
    // `nlopt_optimize` below, and `opt` is destroyed before `callbacks` is
    // read again.
    unsafe {
        opt.check(
            "nlopt_set_lower_bounds",
            sys::nlopt_set_lower_bounds(opt.ptr(), lower.as_ptr()),
        )?;
        opt.check(
            "nlopt_set_upper_bounds",
            sys::nlopt_set_upper_bounds(opt.ptr(), upper.as_ptr()),
        )?;
        opt.check(
            "nlopt_set_min_objective",
            sys::nlopt_set_min_objective(opt.ptr(), Some(objective), user_data),
        )?;
        if meq > 0 {
            opt.check(
                "nlopt_add_equality_mconstraint",
                sys::nlopt_add_equality_mconstraint(
                    opt.ptr(),
                    meq as c_uint,
                    Some(equalities),
                    user_data,
                    eq_tol.as_ptr(),
                ),
            )?;
        }
        if mineq > 0 {
            opt.check(
                "nlopt_add_inequality_mconstraint",
                sys::nlopt_add_inequality_mconstraint(
                    opt.ptr(),
                    mineq as c_uint,
                    Some(inequalities),
                    user_data,
                    ineq_tol.as_ptr(),
                ),
            )?;
        }
        opt.check(
            "nlopt_set_ftol_rel",
            sys::nlopt_set_ftol_rel(opt.ptr(), settings.ftol_rel),
        )?;
        opt.check(
            "nlopt_set_xtol_rel",
            sys::nlopt_set_xtol_rel(opt.ptr(), settings.xtol_rel),
        )?;
        if let Some(tol) = settings.ftol_abs {
            opt.check(
                "nlopt_set_ftol_abs",
                sys::nlopt_set_ftol_abs(opt.ptr(), tol),
            )?;
        }
        if let Some(tol) = &xtol_abs {
            opt.check(
                "nlopt_set_xtol_abs",
                sys::nlopt_set_xtol_abs(opt.ptr(), tol.as_ptr()),
            )?;
        }
        if let Some(k) = settings.maxeval {
            opt.check("nlopt_set_maxeval", sys::nlopt_set_maxeval(opt.ptr(), k))?;
        }
        if let Some(t) = settings.maxtime {
            opt.check("nlopt_set_maxtime", sys::nlopt_set_maxtime(opt.ptr(), t))?;
        }
        if let Some(k) = settings.vector_storage {
            opt.check(
                "nlopt_set_vector_storage",
                sys::nlopt_set_vector_storage(opt.ptr(), k),
            )?;
        }
    }

    let mut opt_f = f64::NAN;
    assert_eq!(y.len(), nf, "nlopt_optimize needs an nf-long x");
    // SAFETY: `opt` is live and fully set up; `y` holds nf values inside the
    // bounds (projected by `ProblemData::gather`) and is exclusively borrowed
    // for the call, in which NLopt reads the start and writes the result;
    // `opt_f` is a valid output. The trampolines run on this thread, one at
    // a time, and are the only users of `user_data` during the call.
    let code = unsafe { sys::nlopt_optimize(opt.ptr(), y.as_mut_ptr(), &mut opt_f) }.0;
    let errmsg = opt.errmsg();
    drop(opt);
    let wall_time = start.elapsed().as_secs_f64();

    let mut x_free = Vec::new();
    scales.up_into(&y, &mut x_free);
    Ok(RunOutput {
        code,
        y: x_free,
        opt_f: opt_f / scales.objective,
        errmsg,
        evaluations: callbacks.evaluations,
        callback_time: callbacks.callback_time.as_secs_f64(),
        wall_time,
        error: callbacks.error,
        user_stopped: callbacks.user_stopped,
    })
}

/// An owned, non-null SLSQP `nlopt_opt`; destroyed on drop.
struct Opt {
    raw: NonNull<sys::nlopt_opt_s>,
}

impl Opt {
    fn create(n: usize) -> Result<Opt, SolveError> {
        let dim = c_uint::try_from(n)
            .map_err(|_| SolveError::Problem(format!("{n} variables exceed NLopt's range")))?;
        // SAFETY: nlopt_create takes any algorithm code and dimension and
        // returns a new optimiser or NULL.
        let raw = unsafe { sys::nlopt_create(sys::nlopt_algorithm::NLOPT_LD_SLSQP, dim) };
        NonNull::new(raw).map(|raw| Opt { raw }).ok_or_else(|| {
            SolveError::Backend(format!(
                "nlopt_create(NLOPT_LD_SLSQP, {n}) failed (out of memory?)"
            ))
        })
    }

    fn ptr(&self) -> sys::nlopt_opt {
        self.raw.as_ptr()
    }

    /// `Err` naming the setter, NLopt's code and message for a negative result.
    fn check(&self, what: &str, result: sys::nlopt_result) -> Result<(), SolveError> {
        if result.0 >= 0 {
            return Ok(());
        }
        let name = crate::status::raw_status(result.0).name;
        let detail = self.errmsg().map(|m| format!(": {m}")).unwrap_or_default();
        Err(SolveError::Backend(format!(
            "{what} returned {name}{detail}"
        )))
    }

    /// NLopt's last error message for this optimiser, if any.
    fn errmsg(&self) -> Option<String> {
        // SAFETY: `raw` is live; the result is NULL or a NUL-terminated
        // string owned by the optimiser, copied here before any other call.
        unsafe {
            let p = sys::nlopt_get_errmsg(self.ptr());
            (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned())
        }
    }
}

impl Drop for Opt {
    fn drop(&mut self) {
        // SAFETY: `raw` came from `nlopt_create`, is destroyed exactly once
        // here, and no pointer to it survives `Opt` (the copy held by
        // `Callbacks` is only used during `nlopt_optimize`).
        unsafe { sys::nlopt_destroy(self.raw.as_ptr()) }
    }
}

/// After which callback a point is complete and the observer is fed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    Objective,
    Equality,
    Inequality,
}

impl Scales {
    /// The factors of one m-constraint's rows (none for the objective).
    fn of(&self, stage: Stage) -> &[f64] {
        match stage {
            Stage::Objective => &[],
            Stage::Equality => &self.eq,
            Stage::Inequality => &self.ineq,
        }
    }
}

/// What the trampolines reach through their data pointer.
struct Callbacks<'a> {
    nlp: &'a dyn Nlp,
    data: &'a ProblemData,
    observer: &'a mut dyn Observer,
    /// The factors of SLSQP's objective, rows and variables.
    scales: &'a Scales,
    /// The optimiser being run, for `nlopt_force_stop`.
    opt: NonNull<sys::nlopt_opt_s>,
    report_after: Stage,
    /// The free variables of the point being evaluated, unscaled (kept
    /// between callbacks so that none allocates).
    point: Vec<f64>,
    /// The full point (fixed variables at their values).
    x: Vec<f64>,
    /// The full gradient.
    grad: Vec<f64>,
    /// `g` at `g_at` (free values) when `g_valid`.
    g: Vec<f64>,
    g_at: Vec<f64>,
    g_valid: bool,
    /// Jacobian values at `jac_at` when `jac_valid`.
    jac: Vec<f64>,
    jac_at: Vec<f64>,
    jac_valid: bool,
    /// The objective at the last evaluated point.
    objective: f64,
    /// The last evaluated point (empty before the first).
    prev_y: Vec<f64>,
    /// Max-norm distance between the last two evaluated points.
    step: f64,
    evaluations: usize,
    callback_time: Duration,
    error: Option<String>,
    user_stopped: bool,
}

/// The text of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(a panic payload that is not a string)".to_string()
    }
}

fn failed(what: &str, e: EvalError) -> String {
    format!("{what} failed: {e}")
}

fn finite(what: &str, values: &[f64]) -> Result<(), String> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(format!(
            "{what} returned a non-finite value ({}) at index {i}",
            values[i]
        )),
    }
}

const NULL_ARRAY: &str = "NLopt passed a null array";

impl Callbacks<'_> {
    fn stopped(&self) -> bool {
        self.error.is_some() || self.user_stopped
    }

    fn force_stop(&self) {
        // SAFETY: `opt` is the optimiser whose `nlopt_optimize` is running
        // (callbacks only run inside it); NLopt documents force_stop as
        // callable from within callbacks.
        unsafe { sys::nlopt_force_stop(self.opt.as_ptr()) };
    }

    /// Records `msg` (unless an error is recorded already) and stops NLopt.
    fn fail(&mut self, msg: String) {
        self.error.get_or_insert(msg);
        self.force_stop();
    }

    /// Runs `body` timed with panics caught; an `Err` or a panic is
    /// recorded and stops the solve (`None`).
    fn guarded<T>(
        &mut self,
        what: &str,
        body: impl FnOnce(&mut Self) -> Result<T, String>,
    ) -> Option<T> {
        let start = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| body(&mut *self)));
        self.callback_time += start.elapsed();
        match result {
            Ok(Ok(v)) => Some(v),
            Ok(Err(msg)) => {
                self.fail(msg);
                None
            }
            Err(payload) => {
                self.fail(format!(
                    "{what} panicked: {}",
                    panic_message(payload.as_ref())
                ));
                None
            }
        }
    }

    /// `g` at the free values `y`, evaluated unless cached.
    fn ensure_g(&mut self, y: &[f64]) -> Result<(), String> {
        if self.g_valid && self.g_at == y {
            return Ok(());
        }
        self.g_valid = false;
        self.data.expand_into(y, &mut self.x);
        self.nlp
            .constraints(&self.x, &mut self.g)
            .map_err(|e| failed("constraints", e))?;
        finite("constraints", &self.g)?;
        self.g_at.copy_from_slice(y);
        self.g_valid = true;
        Ok(())
    }

    /// The Jacobian values at `y`, evaluated unless cached.
    fn ensure_jacobian(&mut self, y: &[f64]) -> Result<(), String> {
        if self.jac_valid && self.jac_at == y {
            return Ok(());
        }
        self.jac_valid = false;
        self.data.expand_into(y, &mut self.x);
        self.nlp
            .jacobian_values(&self.x, &mut self.jac)
            .map_err(|e| failed("Jacobian", e))?;
        finite("Jacobian", &self.jac)?;
        // Scaled once per point, in the sparse values; both m-constraints
        // scatter them.
        for (v, w) in self.jac.iter_mut().zip(&self.scales.entries) {
            *v *= w;
        }
        self.jac_at.copy_from_slice(y);
        self.jac_valid = true;
        Ok(())
    }

    /// Feeds the observer the point `y` just completed.
    fn report(&mut self, y: &[f64]) {
        let infeasibility = if self.g_valid && self.g_at == y {
            self.data.violation(y, &self.g)
        } else if self.data.m == 0 {
            self.data.violation(y, &[])
        } else {
            f64::NAN
        };
        let info = IterInfo {
            iteration: self.evaluations,
            objective: self.objective,
            infeasibility,
            dual_infeasibility: f64::NAN,
            step: self.step,
            restoration: false,
        };
        let observer = &mut *self.observer;
        match catch_unwind(AssertUnwindSafe(|| observer.on_iteration(&info))) {
            Ok(ControlFlow::Continue(())) => {}
            Ok(ControlFlow::Break(())) => {
                self.user_stopped = true;
                self.force_stop();
            }
            Err(payload) => self.fail(format!(
                "observer panicked: {}",
                panic_message(payload.as_ref())
            )),
        }
    }
}

/// # Safety
/// `data` must be the `user_data` pointer `run` registered, during its
/// `nlopt_optimize`.
unsafe fn callbacks<'a>(data: *mut c_void) -> &'a mut Callbacks<'a> {
    // SAFETY: guaranteed by the caller; NLopt calls back sequentially on the
    // solving thread, so no other reference to `Callbacks` is live.
    unsafe { &mut *(data as *mut Callbacks<'a>) }
}

/// `len` values at `p`; `None` for a null `p` with `len > 0`.
///
/// # Safety
/// A non-null `p` must point to `len` initialised `f64`s, not written while
/// the slice lives.
unsafe fn input<'a>(p: *const f64, len: usize) -> Option<&'a [f64]> {
    match (len, p.is_null()) {
        (0, _) => Some(&[]),
        (_, true) => None,
        // SAFETY: guaranteed by the caller.
        (_, false) => Some(unsafe { std::slice::from_raw_parts(p, len) }),
    }
}

/// `len` values at `p` to fill, zeroed first (NLopt's buffers come from
/// `malloc`); `None` for a null `p`.
///
/// # Safety
/// A non-null `p` must point to `len` writable `f64`s not otherwise accessed
/// while the slice lives.
unsafe fn output<'a>(p: *mut f64, len: usize) -> Option<&'a mut [f64]> {
    if p.is_null() {
        return None;
    }
    if len == 0 {
        return Some(&mut []);
    }
    // SAFETY: guaranteed by the caller; zeroing makes every f64 initialised.
    unsafe {
        std::ptr::write_bytes(p, 0, len);
        Some(std::slice::from_raw_parts_mut(p, len))
    }
}

/// `nlopt_func` for the objective: `f(x)` and, when `gradient` is non-null,
/// `∇f` restricted to the free variables.
extern "C" fn objective(n: c_uint, x: *const f64, gradient: *mut f64, data: *mut c_void) -> f64 {
    // SAFETY: NLopt passes back the `user_data` registered by `run`.
    let cb = unsafe { callbacks(data) };
    if cb.stopped() {
        return f64::NAN;
    }
    let nf = cb.data.n_free();
    if n as usize != nf {
        cb.fail(format!("NLopt passed n = {n}, SLSQP was set up with {nf}"));
        return f64::NAN;
    }
    cb.evaluations += 1;
    // SAFETY: NLopt's `x` holds the n current values, read-only; a non-null
    // `gradient` is NLopt's n-long output array.
    let (y, gradient) = unsafe { (input(x, nf), output(gradient, nf)) };
    let Some(y) = y else {
        cb.fail(NULL_ARRAY.into());
        return f64::NAN;
    };
    let mut point = std::mem::take(&mut cb.point);
    cb.scales.up_into(y, &mut point);
    let f = evaluate_objective(cb, &point, gradient);
    cb.point = point;
    f
}

/// The body of [`objective`] at the unscaled free values `y`: the scaled
/// objective (NaN after a failure), its gradient into `gradient`.
fn evaluate_objective(cb: &mut Callbacks<'_>, y: &[f64], gradient: Option<&mut [f64]>) -> f64 {
    let mut f = cb.guarded("objective", |cb| {
        cb.data.expand_into(y, &mut cb.x);
        let f = cb
            .nlp
            .objective(&cb.x)
            .map_err(|e| failed("objective", e))?;
        finite("objective", &[f])?;
        Ok(f)
    });
    if let (Some(_), Some(out)) = (f, gradient) {
        let done = cb.guarded("gradient", |cb| {
            cb.nlp
                .gradient(&cb.x, &mut cb.grad)
                .map_err(|e| failed("gradient", e))?;
            finite("gradient", &cb.grad)?;
            let scale = cb.scales.objective;
            for ((o, &i), d) in out.iter_mut().zip(&cb.data.free).zip(&cb.scales.vars) {
                *o = scale * cb.grad[i] * d;
            }
            Ok(())
        });
        f = f.filter(|_| done.is_some());
    }
    if f.is_some() && cb.report_after == Stage::Objective && cb.data.m > 0 {
        // Every row is constant or unbounded: evaluated only so that the
        // observer sees the true infeasibility.
        let done = cb.guarded("constraints", |cb| cb.ensure_g(y));
        f = f.filter(|_| done.is_some());
    }
    cb.step = if cb.prev_y.len() == y.len() {
        cb.prev_y
            .iter()
            .zip(y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    } else {
        f64::NAN
    };
    cb.prev_y.clear();
    cb.prev_y.extend_from_slice(y);
    let Some(f) = f else {
        return f64::NAN;
    };
    cb.objective = f;
    if cb.report_after == Stage::Objective {
        cb.report(y);
    }
    cb.scales.objective * f
}

/// Shared body of the two `nlopt_mfunc`s: the residuals of `rows` NLopt
/// rows and, when `gradient` is non-null, their dense `rows x n` Jacobian
/// (row-major, duplicates summed) scattered by `fill`.
///
/// # Safety
/// As for an `nlopt_mfunc`: `data` is `run`'s `user_data`, `result` holds
/// `m` writable values, `x` holds `n` values and a non-null `gradient`
/// holds `m · n` writable values.
#[allow(clippy::too_many_arguments)]
unsafe fn constraint_set(
    stage: Stage,
    rows: fn(&ProblemData) -> usize,
    residual: fn(&ProblemData, &[f64], usize) -> f64,
    fill: fn(&ProblemData, &[f64], &mut [f64]),
    m: c_uint,
    result: *mut f64,
    n: c_uint,
    x: *const f64,
    gradient: *mut f64,
    data: *mut c_void,
) {
    // SAFETY: guaranteed by the caller.
    let cb = unsafe { callbacks(data) };
    if cb.stopped() {
        return;
    }
    let (nf, rows) = (cb.data.n_free(), rows(cb.data));
    if n as usize != nf || m as usize != rows {
        cb.fail(format!(
            "NLopt passed m = {m}, n = {n} to a constraint set up with m = {rows}, n = {nf}"
        ));
        return;
    }
    // SAFETY: guaranteed by the caller (lengths checked just above).
    let (y, result, gradient) = unsafe {
        (
            input(x, nf),
            output(result, rows),
            output(gradient, rows * nf),
        )
    };
    let (Some(y), Some(result)) = (y, result) else {
        cb.fail(NULL_ARRAY.into());
        return;
    };
    let mut point = std::mem::take(&mut cb.point);
    cb.scales.up_into(y, &mut point);
    evaluate_rows(cb, stage, residual, fill, &point, result, gradient);
    cb.point = point;
}

/// The body of [`constraint_set`] at the unscaled free values `y`.
fn evaluate_rows(
    cb: &mut Callbacks<'_>,
    stage: Stage,
    residual: fn(&ProblemData, &[f64], usize) -> f64,
    fill: fn(&ProblemData, &[f64], &mut [f64]),
    y: &[f64],
    result: &mut [f64],
    gradient: Option<&mut [f64]>,
) {
    let ok = cb
        .guarded("constraints", |cb| {
            cb.ensure_g(y)?;
            let scales = cb.scales.of(stage);
            for (p, r) in result.iter_mut().enumerate() {
                *r = scales[p] * residual(cb.data, &cb.g, p);
            }
            Ok(())
        })
        .is_some()
        && match gradient {
            None => true,
            Some(out) => cb
                .guarded("Jacobian", |cb| {
                    cb.ensure_jacobian(y)?;
                    fill(cb.data, &cb.jac, out);
                    Ok(())
                })
                .is_some(),
        };
    if ok && cb.report_after == stage {
        cb.report(y);
    }
}

fn fill_equalities(data: &ProblemData, jac: &[f64], out: &mut [f64]) {
    for &(k, pos) in &data.eq_scatter {
        out[pos] += jac[k];
    }
}

fn fill_inequalities(data: &ProblemData, jac: &[f64], out: &mut [f64]) {
    for &(k, pos, sign) in &data.ineq_scatter {
        out[pos] += sign * jac[k];
    }
}

/// `nlopt_mfunc` for the equality rows: `g − g_L = 0`.
extern "C" fn equalities(
    m: c_uint,
    result: *mut f64,
    n: c_uint,
    x: *const f64,
    gradient: *mut f64,
    data: *mut c_void,
) {
    // SAFETY: NLopt calls an `nlopt_mfunc` with the `user_data` registered
    // by `run`, an m-long result, the n-long point and a NULL or m·n-long
    // gradient; the lengths are checked against the set-up inside.
    unsafe {
        constraint_set(
            Stage::Equality,
            |d| d.eq_rows.len(),
            ProblemData::eq_residual,
            fill_equalities,
            m,
            result,
            n,
            x,
            gradient,
            data,
        )
    }
}

/// `nlopt_mfunc` for the inequality rows: `g − g_U <= 0`, `g_L − g <= 0`.
extern "C" fn inequalities(
    m: c_uint,
    result: *mut f64,
    n: c_uint,
    x: *const f64,
    gradient: *mut f64,
    data: *mut c_void,
) {
    // SAFETY: as for `equalities`.
    unsafe {
        constraint_set(
            Stage::Inequality,
            |d| d.ineq_rows.len(),
            ProblemData::ineq_residual,
            fill_inequalities,
            m,
            result,
            n,
            x,
            gradient,
            data,
        )
    }
}
