//! Every `unsafe` line of the backend: the owned `IpoptProblem`, the
//! `extern "C"` trampolines Ipopt calls back, and the process-wide lock.
//!
//! The trampolines cast `user_data` back to a [`Callbacks`] that holds the
//! `&dyn Nlp`, the observer, the sparsity structures, the timers and the first
//! error. Each runs user code inside `catch_unwind`; a panic, an `Err` or a
//! non-finite value is recorded and reported to Ipopt as `FALSE`. After the
//! first recorded error every later callback returns `FALSE` without calling
//! user code again (Ipopt would otherwise cut the step back and keep
//! evaluating), and the intermediate callback stops the solve.

use std::cell::Cell;
use std::ffi::{c_char, c_void, CString};
use std::ops::ControlFlow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::NonNull;
use std::sync::{Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use ipopt_sys as sys;
use nlp::{EvalError, IterInfo, NativeValue, Nlp, Observer, OptionsError, SolveError};

use crate::problem::ProblemData;

/// Serialises every Ipopt create + solve + free in the process.
///
/// Ipopt 3.11 with the sequential MUMPS of Debian is not thread-safe: MUMPS
/// keeps Fortran module state (two concurrent solves crash in `dmumps_load`),
/// and Ipopt's own registered-options tables are shared. Solves from several
/// threads therefore queue here; parallelise inside the callbacks, or run
/// solves in separate processes. The guarded data is `()`: all solve state
/// lives in one `IpoptProblem`, so a lock poisoned by a panicking thread is
/// recovered with `into_inner`.
static IPOPT_LOCK: Mutex<()> = Mutex::new(());

thread_local! {
    /// Whether this thread is inside an Ipopt solve (a callback that starts
    /// another solve would otherwise deadlock on [`IPOPT_LOCK`]).
    static IN_SOLVE: Cell<bool> = const { Cell::new(false) };
}

fn lock() -> MutexGuard<'static, ()> {
    IPOPT_LOCK.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Clears [`IN_SOLVE`] when the solve ends, however it ends.
struct InSolve;

impl InSolve {
    fn enter() -> Result<InSolve, SolveError> {
        if IN_SOLVE.with(|f| f.replace(true)) {
            return Err(SolveError::Backend(
                "an Ipopt solve was started from inside an Ipopt callback; Ipopt 3.11 is not re-entrant".into(),
            ));
        }
        Ok(InSolve)
    }
}

impl Drop for InSolve {
    fn drop(&mut self) {
        IN_SOLVE.with(|f| f.set(false));
    }
}

/// Starting multipliers handed to `IpoptSolve` (lengths already checked).
pub(crate) struct Multipliers<'a> {
    pub lambda: &'a [f64],
    pub z_lower: &'a [f64],
    pub z_upper: &'a [f64],
}

/// What one `IpoptSolve` left behind.
pub(crate) struct Outcome {
    pub code: i32,
    pub x: Vec<f64>,
    pub objective: f64,
    pub lambda: Vec<f64>,
    pub z_lower: Vec<f64>,
    pub z_upper: Vec<f64>,
    /// Seconds from acquiring the lock to `IpoptSolve` returning.
    pub wall_time: f64,
    pub callback_time: f64,
    pub iterations: usize,
    /// The first callback failure, if any.
    pub error: Option<String>,
    /// Whether the observer asked to stop.
    pub user_stopped: bool,
}

/// Creates an Ipopt problem from `data`, sets `options`, solves it once and
/// frees it, all under [`IPOPT_LOCK`].
pub(crate) fn solve(
    nlp: &dyn Nlp,
    data: &ProblemData,
    options: &[(String, NativeValue)],
    exact_hessian: bool,
    observer: &mut dyn Observer,
    warm: Option<Multipliers<'_>>,
) -> Result<Outcome, SolveError> {
    // Everything convertible is converted before the lock is taken.
    let options = options
        .iter()
        .map(|(name, value)| {
            let c_name = CString::new(name.as_str()).map_err(|_| OptionsError {
                name: name.clone(),
                reason: "the name contains a NUL byte".into(),
            })?;
            Ok((name.as_str(), c_name, value))
        })
        .collect::<Result<Vec<_>, OptionsError>>()?;
    let (n, m) = (data.n, data.m);
    let mut x = data.x0.clone();
    let mut g = vec![0.0; m];
    let mut objective = f64::NAN;
    let (mut lambda, mut z_lower, mut z_upper) = match &warm {
        Some(w) => (w.lambda.to_vec(), w.z_lower.to_vec(), w.z_upper.to_vec()),
        None => (vec![0.0; m], vec![0.0; n], vec![0.0; n]),
    };
    let mut callbacks = Callbacks {
        nlp,
        observer,
        jacobian: &data.jacobian_ipopt,
        jacobian_declared: data.jacobian.len(),
        hessian: &data.hessian_ipopt,
        exact_hessian,
        n,
        m,
        callback_time: Duration::ZERO,
        iterations: 0,
        error: None,
        user_stopped: false,
    };

    let _in_solve = InSolve::enter()?;
    let guard = lock();
    let start = Instant::now();
    let code = {
        let problem = Problem::create(data)?;
        for (name, c_name, value) in &options {
            problem.add_option(name, c_name, value)?;
        }
        // `solve` consumes and frees `problem`, still under the lock.
        problem.solve(
            &mut x,
            &mut g,
            &mut objective,
            &mut lambda,
            &mut z_lower,
            &mut z_upper,
            &mut callbacks,
        )
    };
    let wall_time = start.elapsed().as_secs_f64();
    drop(guard);

    Ok(Outcome {
        code,
        x,
        objective,
        lambda,
        z_lower,
        z_upper,
        wall_time,
        callback_time: callbacks.callback_time.as_secs_f64(),
        iterations: callbacks.iterations,
        error: callbacks.error,
        user_stopped: callbacks.user_stopped,
    })
}

/// An owned, non-null `IpoptProblem`; freed on drop. Solved at most once
/// ([`Problem::solve`] takes `self`), because Ipopt 3.11 keeps the output
/// pointers and `user_data` of the first `IpoptSolve` for later ones.
struct Problem {
    raw: NonNull<sys::IpoptProblemInfo>,
}

impl Problem {
    fn create(data: &ProblemData) -> Result<Problem, SolveError> {
        // `ProblemData::gather` checked that these fit in i32.
        let (n, m) = (data.n as sys::Index, data.m as sys::Index);
        let nele_jac = data.jacobian_ipopt.len() as sys::Index;
        let nele_hess = data.hessian_ipopt.len() as sys::Index;
        // SAFETY: the four bound arrays have lengths n, n, m, m (built so by
        // `ProblemData::gather`) and live across the call; Ipopt only reads
        // them and copies them into its own vectors before returning, so the
        // `*const -> *mut` casts never lead to a write. Every callback is an
        // `extern "C"` function of this module with the exact signature of the
        // corresponding typedef. index_style 0 means C (0-based) indices.
        let raw = unsafe {
            sys::CreateIpoptProblem(
                n,
                data.x_lower.as_ptr() as *mut f64,
                data.x_upper.as_ptr() as *mut f64,
                m,
                data.g_lower.as_ptr() as *mut f64,
                data.g_upper.as_ptr() as *mut f64,
                nele_jac,
                nele_hess,
                0,
                Some(eval_f),
                Some(eval_g),
                Some(eval_grad_f),
                Some(eval_jac_g),
                Some(eval_h),
            )
        };
        let raw = NonNull::new(raw).ok_or_else(|| {
            SolveError::Backend(format!(
                "CreateIpoptProblem refused the problem (n = {n}, m = {m}, {nele_jac} Jacobian and {nele_hess} \
                 Hessian entries)"
            ))
        })?;
        let problem = Problem { raw };
        // SAFETY: `problem.raw` is a live problem created above; the callback
        // has the `Intermediate_CB` signature. The call only stores the pointer.
        unsafe { sys::SetIntermediateCallback(problem.raw.as_ptr(), Some(intermediate)) };
        Ok(problem)
    }

    /// Sets one option. Ipopt's options are typed and each type has its own
    /// setter, which refuses a value of another type, so numbers go through
    /// the setter the option's type needs ([`crate::options::is_integer_option`]):
    /// an `Int` given for a Number option (`tol = 1`) is set as a Number, an
    /// integral `Num` given for an Integer option (`max_iter = 100.0`) as an
    /// Integer. An `Int` for an option the table does not know is tried as a
    /// Number, then as an Integer. Ipopt prints a message for every refused
    /// attempt, which is why a known type is tried once only.
    fn add_option(
        &self,
        name: &str,
        c_name: &CString,
        value: &NativeValue,
    ) -> Result<(), OptionsError> {
        let integer = crate::options::is_integer_option(name);
        let accepted = match *value {
            NativeValue::Str(ref s) => {
                let c_value = CString::new(s.as_str()).map_err(|_| OptionsError {
                    name: name.to_string(),
                    reason: "the value contains a NUL byte".into(),
                })?;
                self.set_str(c_name, &c_value)
            }
            NativeValue::Int(i) => {
                let as_int = || i32::try_from(i).is_ok_and(|i| self.set_int(c_name, i));
                if integer {
                    as_int()
                } else {
                    self.set_num(c_name, i as f64) || as_int()
                }
            }
            NativeValue::Num(x)
                if integer && x.fract() == 0.0 && x.abs() <= f64::from(i32::MAX) =>
            {
                self.set_int(c_name, x as i32)
            }
            NativeValue::Num(x) => self.set_num(c_name, x),
        };
        if !accepted {
            let shown = match value {
                NativeValue::Str(s) => format!("{s:?}"),
                NativeValue::Int(i) => i.to_string(),
                NativeValue::Num(x) => x.to_string(),
            };
            return Err(OptionsError {
                name: name.to_string(),
                reason: format!(
                    "Ipopt {} rejected the value {shown}: not an Ipopt option, or a value of the wrong type or \
                     outside the option's range (Ipopt printed why on standard output)",
                    ipopt_sys::IPOPT_VERSION
                ),
            });
        }
        Ok(())
    }

    fn set_str(&self, keyword: &CString, value: &CString) -> bool {
        // SAFETY: `raw` is a live problem; both arguments are NUL-terminated C
        // strings that outlive the call, which copies them into `std::string`s
        // and never writes through the (non-const in the header) pointers.
        let ok = unsafe {
            sys::AddIpoptStrOption(
                self.raw.as_ptr(),
                keyword.as_ptr() as *mut c_char,
                value.as_ptr() as *mut c_char,
            )
        };
        ok != sys::FALSE
    }

    fn set_int(&self, keyword: &CString, value: i32) -> bool {
        // SAFETY: as in `set_str`.
        let ok = unsafe {
            sys::AddIpoptIntOption(self.raw.as_ptr(), keyword.as_ptr() as *mut c_char, value)
        };
        ok != sys::FALSE
    }

    fn set_num(&self, keyword: &CString, value: f64) -> bool {
        // SAFETY: as in `set_str`.
        let ok = unsafe {
            sys::AddIpoptNumOption(self.raw.as_ptr(), keyword.as_ptr() as *mut c_char, value)
        };
        ok != sys::FALSE
    }

    /// Runs `IpoptSolve` once; returns its raw status code.
    #[allow(clippy::too_many_arguments)]
    fn solve(
        self,
        x: &mut [f64],
        g: &mut [f64],
        objective: &mut f64,
        lambda: &mut [f64],
        z_lower: &mut [f64],
        z_upper: &mut [f64],
        callbacks: &mut Callbacks<'_>,
    ) -> i32 {
        // Soundness of the call below rests on these lengths: checked always.
        assert_eq!(
            (x.len(), z_lower.len(), z_upper.len()),
            (callbacks.n, callbacks.n, callbacks.n),
            "IpoptSolve needs n-long x and bound multipliers"
        );
        assert_eq!(
            (g.len(), lambda.len()),
            (callbacks.m, callbacks.m),
            "IpoptSolve needs m-long g and lambda"
        );
        let user_data = callbacks as *mut Callbacks<'_> as *mut c_void;
        // SAFETY: `self.raw` is live and solved for the first and only time.
        // x, z_lower, z_upper have length n and g, lambda length m, as Ipopt
        // reads (starting point, warm-start multipliers) and writes (final
        // values) them; they are exclusively borrowed for the call, which is
        // the only time Ipopt uses them. `user_data` points to `callbacks`,
        // exclusively borrowed for the whole call and only touched by the
        // trampolines, which Ipopt calls one at a time on this thread.
        let status = unsafe {
            sys::IpoptSolve(
                self.raw.as_ptr(),
                x.as_mut_ptr(),
                g.as_mut_ptr(),
                objective,
                lambda.as_mut_ptr(),
                z_lower.as_mut_ptr(),
                z_upper.as_mut_ptr(),
                user_data,
            )
        };
        status.0
    }
}

impl Drop for Problem {
    fn drop(&mut self) {
        // SAFETY: `raw` came from `CreateIpoptProblem`, is freed exactly once
        // here, and no pointer to it survives `Problem`.
        unsafe { sys::FreeIpoptProblem(self.raw.as_ptr()) }
    }
}

/// What the trampolines reach through `user_data`.
struct Callbacks<'a> {
    nlp: &'a dyn Nlp,
    observer: &'a mut dyn Observer,
    /// Jacobian triplets handed to Ipopt (may end with a structural zero).
    jacobian: &'a [(i32, i32)],
    /// How many of them the problem fills.
    jacobian_declared: usize,
    hessian: &'a [(i32, i32)],
    exact_hessian: bool,
    n: usize,
    m: usize,
    callback_time: Duration,
    iterations: usize,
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

fn non_finite(what: &str, values: &[f64]) -> Result<(), String> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(format!(
            "{what} returned a non-finite value ({}) at index {i}",
            values[i]
        )),
    }
}

impl Callbacks<'_> {
    /// Records `msg` as the error (unless one is recorded already) and
    /// returns FALSE; for inconsistencies found before any user code runs.
    fn refuse(&mut self, msg: String) -> sys::Bool {
        self.error.get_or_insert(msg);
        sys::FALSE
    }

    /// Runs one evaluation: skipped (FALSE) after an earlier failure, timed,
    /// panics caught; `Err` and non-finite outputs recorded as the error.
    fn guarded(
        &mut self,
        what: &str,
        eval: impl FnOnce(&dyn Nlp) -> Result<Result<(), EvalError>, String>,
    ) -> sys::Bool {
        if self.error.is_some() {
            return sys::FALSE;
        }
        let nlp = self.nlp;
        let start = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| eval(nlp)));
        self.callback_time += start.elapsed();
        let error = match result {
            Ok(Ok(Ok(()))) => return sys::TRUE,
            Ok(Ok(Err(e))) => format!("{what} failed: {e}"),
            Ok(Err(msg)) => msg,
            Err(payload) => format!("{what} panicked: {}", panic_message(payload.as_ref())),
        };
        self.error = Some(error);
        sys::FALSE
    }
}

/// # Safety
/// `user_data` must be the pointer `Problem::solve` passed to `IpoptSolve`,
/// during that call.
unsafe fn callbacks<'a>(user_data: sys::UserDataPtr) -> &'a mut Callbacks<'a> {
    // SAFETY: guaranteed by the caller; Ipopt calls back sequentially on the
    // solving thread, so no other reference to `Callbacks` is live.
    unsafe { &mut *(user_data as *mut Callbacks<'a>) }
}

/// `len` values at `p` read by user code; `None` for a null `p` with `len > 0`.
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

/// `len` values at `p` for user code to fill, zeroed first (Ipopt may hand
/// uninitialised memory); `None` for a null `p` with `len > 0`.
///
/// # Safety
/// A non-null `p` must point to `len` writable `f64`s not otherwise accessed
/// while the slice lives.
unsafe fn output<'a>(p: *mut f64, len: usize) -> Option<&'a mut [f64]> {
    match (len, p.is_null()) {
        (0, _) => Some(&mut []),
        (_, true) => None,
        (_, false) => {
            // SAFETY: guaranteed by the caller; zeroing makes every f64 initialised.
            unsafe {
                std::ptr::write_bytes(p, 0, len);
                Some(std::slice::from_raw_parts_mut(p, len))
            }
        }
    }
}

const NULL_ARRAY: &str = "Ipopt passed a null array";

extern "C" fn eval_f(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    obj_value: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back the `user_data` given to `IpoptSolve`.
    let cb = unsafe { callbacks(user_data) };
    if n as usize != cb.n {
        return cb.refuse(format!("Ipopt passed n = {n}, the problem has {}", cb.n));
    }
    // SAFETY: Ipopt's `x` holds the n current values and is not written during the call.
    let x = unsafe { input(x, cb.n) };
    cb.guarded("objective", |nlp| {
        let x = x.ok_or(NULL_ARRAY)?;
        if obj_value.is_null() {
            return Err(NULL_ARRAY.into());
        }
        match nlp.objective(x) {
            Ok(f) => {
                non_finite("objective", &[f])?;
                // SAFETY: `obj_value` is Ipopt's non-null output scalar.
                unsafe { *obj_value = f };
                Ok(Ok(()))
            }
            Err(e) => Ok(Err(e)),
        }
    })
}

extern "C" fn eval_grad_f(
    _n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    grad_f: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back the `user_data` given to `IpoptSolve`.
    let cb = unsafe { callbacks(user_data) };
    let n = cb.n;
    // SAFETY: `x` holds n read-only values; `grad_f` is Ipopt's n-long
    // output array, distinct from `x`.
    let (x, grad) = unsafe { (input(x, n), output(grad_f, n)) };
    cb.guarded("gradient", |nlp| {
        let (x, grad) = (x.ok_or(NULL_ARRAY)?, grad.ok_or(NULL_ARRAY)?);
        match nlp.gradient(x, grad) {
            Ok(()) => non_finite("gradient", grad).map(Ok),
            Err(e) => Ok(Err(e)),
        }
    })
}

extern "C" fn eval_g(
    _n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    _m: sys::Index,
    g: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back the `user_data` given to `IpoptSolve`.
    let cb = unsafe { callbacks(user_data) };
    let (n, m) = (cb.n, cb.m);
    // SAFETY: `x` holds n read-only values; `g` is Ipopt's m-long output array.
    let (x, g) = unsafe { (input(x, n), output(g, m)) };
    cb.guarded("constraints", |nlp| {
        let (x, g) = (x.ok_or(NULL_ARRAY)?, g.ok_or(NULL_ARRAY)?);
        match nlp.constraints(x, g) {
            Ok(()) => non_finite("constraints", g).map(Ok),
            Err(e) => Ok(Err(e)),
        }
    })
}

/// Writes `structure` into Ipopt's 0-based row and column arrays.
///
/// # Safety
/// Non-null `rows` and `cols` must each point to `structure.len()` writable `Index`es.
unsafe fn write_structure(
    structure: &[(i32, i32)],
    rows: *mut sys::Index,
    cols: *mut sys::Index,
) -> bool {
    if structure.is_empty() {
        return true;
    }
    if rows.is_null() || cols.is_null() {
        return false;
    }
    // SAFETY: guaranteed by the caller.
    let (rows, cols) = unsafe {
        (
            std::slice::from_raw_parts_mut(rows, structure.len()),
            std::slice::from_raw_parts_mut(cols, structure.len()),
        )
    };
    for ((r, c), &(i, j)) in rows.iter_mut().zip(cols.iter_mut()).zip(structure) {
        *r = i;
        *c = j;
    }
    true
}

extern "C" fn eval_jac_g(
    _n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    _m: sys::Index,
    nele_jac: sys::Index,
    i_row: *mut sys::Index,
    j_col: *mut sys::Index,
    values: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back the `user_data` given to `IpoptSolve`.
    let cb = unsafe { callbacks(user_data) };
    if nele_jac as usize != cb.jacobian.len() {
        let declared = cb.jacobian.len();
        return cb.refuse(format!(
            "Ipopt passed {nele_jac} Jacobian entries, not {declared}"
        ));
    }
    if values.is_null() {
        // Structure request: answered from the structure asked once, no user code.
        // SAFETY: Ipopt's iRow and jCol hold nele_jac entries, as declared.
        let written = unsafe { write_structure(cb.jacobian, i_row, j_col) };
        return if written { sys::TRUE } else { sys::FALSE };
    }
    let (n, nnz, declared) = (cb.n, cb.jacobian.len(), cb.jacobian_declared);
    // SAFETY: `x` holds n read-only values; `values` is Ipopt's non-null
    // nele_jac-long output array.
    let (x, values) = unsafe { (input(x, n), output(values, nnz)) };
    cb.guarded("Jacobian", |nlp| {
        let (x, values) = (x.ok_or(NULL_ARRAY)?, values.ok_or(NULL_ARRAY)?);
        // A trailing structural zero (see `ProblemData`) stays 0.
        let declared = &mut values[..declared];
        match nlp.jacobian_values(x, declared) {
            Ok(()) => non_finite("Jacobian", declared).map(Ok),
            Err(e) => Ok(Err(e)),
        }
    })
}

extern "C" fn eval_h(
    _n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    obj_factor: sys::Number,
    _m: sys::Index,
    lambda: *mut sys::Number,
    _new_lambda: sys::Bool,
    nele_hess: sys::Index,
    i_row: *mut sys::Index,
    j_col: *mut sys::Index,
    values: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back the `user_data` given to `IpoptSolve`.
    let cb = unsafe { callbacks(user_data) };
    if !cb.exact_hessian {
        return cb.refuse("Ipopt asked for the Hessian in limited-memory mode".into());
    }
    if nele_hess as usize != cb.hessian.len() {
        let declared = cb.hessian.len();
        return cb.refuse(format!(
            "Ipopt passed {nele_hess} Hessian entries, not {declared}"
        ));
    }
    if values.is_null() {
        // SAFETY: Ipopt's iRow and jCol hold nele_hess entries, as declared.
        let written = unsafe { write_structure(cb.hessian, i_row, j_col) };
        return if written { sys::TRUE } else { sys::FALSE };
    }
    let (n, m, nnz) = (cb.n, cb.m, cb.hessian.len());
    // SAFETY: `x` (n) and `lambda` (m) are read-only inputs; `values` is
    // Ipopt's non-null nele_hess-long output array.
    let (x, lambda, values) = unsafe { (input(x, n), input(lambda, m), output(values, nnz)) };
    cb.guarded("Hessian", |nlp| {
        let (x, lambda, values) = (
            x.ok_or(NULL_ARRAY)?,
            lambda.ok_or(NULL_ARRAY)?,
            values.ok_or(NULL_ARRAY)?,
        );
        match nlp.hessian_values(x, obj_factor, lambda, values) {
            Ok(()) => non_finite("Hessian", values).map(Ok),
            Err(e) => Ok(Err(e)),
        }
    })
}

/// Feeds the observer. `IterInfo::step` is Ipopt's `alpha_pr`, the fraction
/// of the primal Newton step taken (in (0, 1]), not a step length.
extern "C" fn intermediate(
    alg_mod: sys::Index,
    iter_count: sys::Index,
    obj_value: sys::Number,
    inf_pr: sys::Number,
    inf_du: sys::Number,
    _mu: sys::Number,
    _d_norm: sys::Number,
    _regularization_size: sys::Number,
    _alpha_du: sys::Number,
    alpha_pr: sys::Number,
    _ls_trials: sys::Index,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back the `user_data` given to `IpoptSolve`.
    let cb = unsafe { callbacks(user_data) };
    if cb.error.is_some() {
        // An evaluation failed since the last iteration: stop here.
        return sys::FALSE;
    }
    cb.iterations = usize::try_from(iter_count).unwrap_or(0);
    let info = IterInfo {
        iteration: cb.iterations,
        objective: obj_value,
        infeasibility: inf_pr,
        dual_infeasibility: inf_du,
        step: alpha_pr,
        restoration: alg_mod == 1,
    };
    let observer = &mut *cb.observer;
    match catch_unwind(AssertUnwindSafe(|| observer.on_iteration(&info))) {
        Ok(ControlFlow::Continue(())) => sys::TRUE,
        Ok(ControlFlow::Break(())) => {
            cb.user_stopped = true;
            sys::FALSE
        }
        Err(payload) => {
            cb.error = Some(format!(
                "observer panicked: {}",
                panic_message(payload.as_ref())
            ));
            sys::FALSE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// minimise x², one variable, no constraint.
    struct Square;

    impl Nlp for Square {
        fn n_vars(&self) -> usize {
            1
        }
        fn n_constraints(&self) -> usize {
            0
        }
        fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
            lo[0] = f64::NEG_INFINITY;
            up[0] = f64::INFINITY;
        }
        fn constraint_bounds(&self, _lo: &mut [f64], _up: &mut [f64]) {}
        fn initial_point(&self, x: &mut [f64]) {
            x[0] = 3.0;
        }
        fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
            Ok(x[0] * x[0])
        }
        fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
            g[0] = 2.0 * x[0];
            Ok(())
        }
        fn constraints(&self, _x: &[f64], _g: &mut [f64]) -> Result<(), EvalError> {
            Ok(())
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![]
        }
        fn jacobian_values(&self, _x: &[f64], _v: &mut [f64]) -> Result<(), EvalError> {
            Ok(())
        }
        fn hessian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0)]
        }
        fn hessian_values(
            &self,
            _x: &[f64],
            s: f64,
            _l: &[f64],
            v: &mut [f64],
        ) -> Result<(), EvalError> {
            v[0] = 2.0 * s;
            Ok(())
        }
    }

    #[test]
    fn every_listed_integer_option_takes_an_int() {
        let data = ProblemData::gather(&Square, true).unwrap();
        let _guard = lock();
        let problem = Problem::create(&data).unwrap();
        for name in crate::options::INTEGER_OPTIONS {
            let keyword = CString::new(*name).unwrap();
            // 1 lies inside the range of every listed option.
            assert!(
                problem.set_int(&keyword, 1),
                "{name} is not an Integer option of this Ipopt"
            );
        }
        assert!(problem.set_num(&CString::new("tol").unwrap(), 1e-9));
    }

    #[test]
    fn an_unconstrained_problem_solves() {
        let data = ProblemData::gather(&Square, true).unwrap();
        let options = crate::native_options(&nlp::Options::default()).unwrap();
        let out = solve(&Square, &data, &options, true, &mut nlp::NoObserver, None).unwrap();
        assert_eq!(out.code, 0);
        assert!(out.x[0].abs() < 1e-8 && out.error.is_none() && !out.user_stopped);
    }
}
