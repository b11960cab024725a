//! The one mapping from [`nlp::Options`] to Ipopt's native options.

use nlp::{HessianMode, NativeValue, Options, OptionsError};

use crate::BACKEND_NAME;

/// Ipopt's largest `print_level`.
const MAX_PRINT_LEVEL: u8 = 12;

/// Maps the common settings to Ipopt options, then lets the user's native
/// options for `"ipopt"` override them. Each name appears once, in the order
/// Ipopt receives them.
///
/// | common setting            | Ipopt option                                  |
/// |---------------------------|-----------------------------------------------|
/// | (always)                  | `linear_solver = "mumps"`                     |
/// | (always)                  | `honor_original_bounds = "no"` (see below)    |
/// | (always)                  | `mumps_permuting_scaling = 0` (measured: see the code) |
/// | (always)                  | `mumps_pivot_order = 6` (reproducible: see the code) |
/// | `tolerance`               | `tol`                                         |
/// | `constraint_tolerance`    | `constr_viol_tol`                             |
/// | `max_iterations`          | `max_iter`                                    |
/// | `max_wall_time`           | `max_cpu_time` (see below)                    |
/// | `verbosity`               | `print_level = min(verbosity, 12)`; 0 also sets `sb = "yes"` (no banner) |
/// | `hessian = LimitedMemory` | `hessian_approximation = "limited-memory"`    |
///
/// Ipopt relaxes every bound by `bound_relax_factor` (1e-8, relative) and by
/// default projects its final point back onto the original bounds. That
/// projection moves variables after the constraint violation was certified:
/// on a transcription whose rows weigh a state by `1/h²`, a 1e-8 shift of a
/// coordinate resting on its bound shows up as a residual of ~1e-5. We keep
/// the point Ipopt certified instead (`honor_original_bounds = "no"`), so a
/// bound may be exceeded by at most that relaxation, and `max_violation`
/// reports what was actually solved.
///
/// `verbosity` is Ipopt's `print_level` itself: 5 is Ipopt's usual
/// iteration table, 0 is silent.
///
/// Ipopt 3.11 has no wall-clock limit: `max_cpu_time` bounds the **CPU time
/// of the whole process** (user time from `getrusage`, all threads), checked
/// once per iteration. For a single-threaded solve it is close to wall time;
/// with callbacks that run in parallel, or other threads busy in the process,
/// the limit is reached sooner than the wall clock says. A `max_wall_time`
/// therefore ends a solve with [`nlp::StatusKind::TimeLimit`]
/// (`Maximum_CpuTime_Exceeded`) at the end of the iteration that crosses it.
///
/// Names and values are only checked for what Rust can see here (ranges of
/// the common settings, NUL bytes, empty names); Ipopt itself rejects unknown
/// names and bad values when they are set, before solving, and prints its
/// reason on standard output whatever the `print_level`. A numeric value goes
/// through the setter its option's type needs, so `tol = 1` (parsed as
/// [`NativeValue::Int`]) and `max_iter = 100.0` both work.
pub fn native_options(options: &Options) -> Result<Vec<(String, NativeValue)>, OptionsError> {
    options.validate()?;
    let mut out: Vec<(String, NativeValue)> = Vec::new();
    let str_value = |s: &str| NativeValue::Str(s.to_string());

    set(&mut out, "linear_solver", str_value("mumps"));
    set(&mut out, "honor_original_bounds", str_value("no"));
    // No MC64 permutation and scaling of the KKT matrix by MUMPS: at the
    // thesis grids 28 % less time (3.49 s to 2.50 s over the bench's 22
    // cases), the consistent gait at N_t = 2048 in 19 s instead of more than
    // 600 s, the sagittal arm at N_t = 2048 in 4.3 s instead of 10.7 s.
    // (Overridable: `ipopt:mumps_permuting_scaling=7` is Ipopt's default.)
    set(&mut out, "mumps_permuting_scaling", NativeValue::Int(0));
    // A fixed fill-in ordering (QAMD): MUMPS' automatic choice picks METIS
    // on large grids, and there the same solve took 47 to 64 iterations
    // from run to run (the consistent gait at N_t = 512; the first step
    // already differed). With QAMD three runs gave 62 iterations each; the
    // gait at N_t = 2048 took 11.9 s against 15 to 17 s, the 22 thesis cases
    // 2.86 s against 2.15 s. `ipopt:mumps_pivot_order=7` is Ipopt's default.
    set(&mut out, "mumps_pivot_order", NativeValue::Int(6));
    if let Some(tol) = options.tolerance {
        set(&mut out, "tol", NativeValue::Num(tol));
    }
    if let Some(tol) = options.constraint_tolerance {
        set(&mut out, "constr_viol_tol", NativeValue::Num(tol));
    }
    if let Some(iters) = options.max_iterations {
        let iters = i32::try_from(iters).map_err(|_| OptionsError {
            name: "max_iterations".into(),
            reason: format!("{iters} exceeds Ipopt's limit of {}", i32::MAX),
        })?;
        set(&mut out, "max_iter", NativeValue::Int(iters.into()));
    }
    if let Some(seconds) = options.max_wall_time {
        set(&mut out, "max_cpu_time", NativeValue::Num(seconds));
    }
    let level = options.verbosity.min(MAX_PRINT_LEVEL);
    set(&mut out, "print_level", NativeValue::Int(level.into()));
    if level == 0 {
        set(&mut out, "sb", str_value("yes"));
    }
    if options.hessian == HessianMode::LimitedMemory {
        set(
            &mut out,
            "hessian_approximation",
            str_value("limited-memory"),
        );
    }

    for (name, value) in options.native_for(BACKEND_NAME) {
        check_native(name, value)?;
        set(&mut out, name, value.clone());
    }
    Ok(out)
}

/// Whether the mapped options ask Ipopt for the exact Hessian (true unless
/// `hessian_approximation = "limited-memory"`).
pub(crate) fn uses_exact_hessian(native: &[(String, NativeValue)]) -> bool {
    !native.iter().any(|(k, v)| {
        k == "hessian_approximation" && matches!(v, NativeValue::Str(s) if s == "limited-memory")
    })
}

/// The Integer-typed options of Ipopt 3.11 (as built by Debian: MUMPS, plus
/// the option names of the dynamically loadable HSL and Pardiso solvers).
/// Every other numeric option is a Number. Used only to pick which typed
/// setter to try first; see the option setter in `ffi.rs`.
pub(crate) const INTEGER_OPTIONS: &[&str] = &[
    "accept_after_max_steps",
    "acceptable_iter",
    "adaptive_mu_kkterror_red_iters",
    "derivative_test_first_index",
    "file_print_level",
    "filter_reset_trigger",
    "limited_memory_max_history",
    "limited_memory_max_skipping",
    "ma57_block_size",
    "ma57_node_amalgamation",
    "ma57_pivot_order",
    "ma57_small_pivot_flag",
    "max_filter_resets",
    "max_iter",
    "max_refinement_steps",
    "max_resto_iter",
    "max_soc",
    "max_soft_resto_iters",
    "min_refinement_steps",
    "mumps_mem_percent",
    "mumps_permuting_scaling",
    "mumps_pivot_order",
    "mumps_scaling",
    "num_linear_variables",
    "pardiso_iter_coarse_size",
    "pardiso_iter_max_levels",
    "pardiso_iter_max_row_fill",
    "pardiso_max_droptol_corrections",
    "pardiso_max_iter",
    "pardiso_max_iterative_refinement_steps",
    "pardiso_msglvl",
    "print_frequency_iter",
    "print_level",
    "quality_function_max_section_steps",
    "watchdog_shortened_iter_trigger",
    "watchdog_trial_iter_max",
];

/// Whether `name` is one of [`INTEGER_OPTIONS`].
pub(crate) fn is_integer_option(name: &str) -> bool {
    INTEGER_OPTIONS.binary_search(&name).is_ok()
}

/// Replaces the value of `name` if present, else appends it.
fn set(out: &mut Vec<(String, NativeValue)>, name: &str, value: NativeValue) {
    match out.iter_mut().find(|(k, _)| k == name) {
        Some(entry) => entry.1 = value,
        None => out.push((name.to_string(), value)),
    }
}

fn check_native(name: &str, value: &NativeValue) -> Result<(), OptionsError> {
    let bad = |reason: &str| {
        Err(OptionsError {
            name: name.to_string(),
            reason: reason.to_string(),
        })
    };
    if name.is_empty() {
        return bad("an Ipopt option needs a name");
    }
    if name.contains('\0') {
        return bad("the name contains a NUL byte");
    }
    if let NativeValue::Str(s) = value {
        if s.contains('\0') {
            return bad("the value contains a NUL byte");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get<'a>(list: &'a [(String, NativeValue)], name: &str) -> Option<&'a NativeValue> {
        list.iter().find(|(k, _)| k == name).map(|(_, v)| v)
    }

    #[test]
    fn defaults_are_mumps_and_silence() {
        let list = native_options(&Options::default()).unwrap();
        assert_eq!(
            list,
            vec![
                (
                    "linear_solver".to_string(),
                    NativeValue::Str("mumps".into())
                ),
                (
                    "honor_original_bounds".to_string(),
                    NativeValue::Str("no".into())
                ),
                ("mumps_permuting_scaling".to_string(), NativeValue::Int(0)),
                ("mumps_pivot_order".to_string(), NativeValue::Int(6)),
                ("print_level".to_string(), NativeValue::Int(0)),
                ("sb".to_string(), NativeValue::Str("yes".into())),
            ]
        );
        assert!(uses_exact_hessian(&list));
    }

    #[test]
    fn common_settings_map_to_their_ipopt_names() {
        let options = Options {
            tolerance: Some(1e-9),
            constraint_tolerance: Some(1e-7),
            max_iterations: Some(250),
            max_wall_time: Some(30.0),
            verbosity: 5,
            hessian: HessianMode::LimitedMemory,
            ..Options::default()
        };
        let list = native_options(&options).unwrap();
        assert_eq!(get(&list, "tol"), Some(&NativeValue::Num(1e-9)));
        assert_eq!(get(&list, "constr_viol_tol"), Some(&NativeValue::Num(1e-7)));
        assert_eq!(get(&list, "max_iter"), Some(&NativeValue::Int(250)));
        assert_eq!(get(&list, "max_cpu_time"), Some(&NativeValue::Num(30.0)));
        assert_eq!(get(&list, "print_level"), Some(&NativeValue::Int(5)));
        assert_eq!(
            get(&list, "sb"),
            None,
            "the banner is only suppressed at verbosity 0"
        );
        assert_eq!(
            get(&list, "hessian_approximation"),
            Some(&NativeValue::Str("limited-memory".into()))
        );
        assert!(!uses_exact_hessian(&list));
        let loud = Options {
            verbosity: 200,
            ..Options::default()
        };
        assert_eq!(
            get(&native_options(&loud).unwrap(), "print_level"),
            Some(&NativeValue::Int(12))
        );
    }

    #[test]
    fn native_options_override_the_mapping_and_come_once() {
        let mut options = Options {
            tolerance: Some(1e-6),
            ..Options::default()
        };
        options.set_native("ipopt", "tol", NativeValue::Num(1e-10));
        options.set_native("ipopt", "linear_solver", NativeValue::Str("ma27".into()));
        options.set_native("ipopt", "mu_strategy", NativeValue::Str("adaptive".into()));
        options.set_native("nlopt", "xtol_rel", NativeValue::Num(1.0));
        let list = native_options(&options).unwrap();
        assert_eq!(get(&list, "tol"), Some(&NativeValue::Num(1e-10)));
        assert_eq!(
            get(&list, "linear_solver"),
            Some(&NativeValue::Str("ma27".into()))
        );
        assert_eq!(
            get(&list, "mu_strategy"),
            Some(&NativeValue::Str("adaptive".into()))
        );
        assert_eq!(
            get(&list, "xtol_rel"),
            None,
            "other backends' options are not Ipopt's"
        );
        assert_eq!(list.iter().filter(|(k, _)| k == "tol").count(), 1);
    }

    #[test]
    fn the_integer_option_table_is_sorted() {
        assert!(INTEGER_OPTIONS.windows(2).all(|w| w[0] < w[1]));
        assert!(is_integer_option("max_iter") && !is_integer_option("tol"));
    }

    #[test]
    fn bad_settings_are_rejected_with_their_name() {
        let bad = Options {
            tolerance: Some(0.0),
            ..Options::default()
        };
        assert_eq!(native_options(&bad).unwrap_err().name, "tolerance");
        let bad = Options {
            max_iterations: Some(usize::MAX),
            ..Options::default()
        };
        assert_eq!(native_options(&bad).unwrap_err().name, "max_iterations");
        let mut bad = Options::default();
        bad.set_native("ipopt", "mu\0strategy", NativeValue::Str("adaptive".into()));
        assert!(native_options(&bad).unwrap_err().reason.contains("NUL"));
        let mut native_lbfgs = Options::default();
        native_lbfgs.set_native(
            "ipopt",
            "hessian_approximation",
            NativeValue::Str("limited-memory".into()),
        );
        assert!(!uses_exact_hessian(&native_options(&native_lbfgs).unwrap()));
    }
}
