//! The one mapping from [`nlp::Options`] to NLopt's settings.

use nlp::{NativeValue, Options, OptionsError};

use crate::BACKEND_NAME;

/// `ftol_rel` and `xtol_rel` when [`Options::tolerance`] is `None`.
///
/// NLopt's tests compare consecutive evaluations, and SLSQP can creep: on the
/// sagittal arm under α_qv, 1e-10 stopped 3.8e-6 (relative) above Ipopt's
/// objective after 222 evaluations, 1e-14 reached it after 383. A second
/// opinion must converge, so the default is tight.
pub const DEFAULT_TOLERANCE: f64 = 1e-14;

/// The per-row tolerance of NLopt's constraints when
/// [`Options::constraint_tolerance`] is `None`.
pub const DEFAULT_CONSTRAINT_TOLERANCE: f64 = 1e-8;

/// A "success" code of NLopt counts as [`nlp::StatusKind::Solved`] only
/// when the maximum violation at the returned point is at most this many
/// times the constraint tolerance (see [`Settings::feasibility_threshold`]).
pub const FEASIBILITY_FACTOR: f64 = 100.0;

/// The names [`native_settings`] accepts under the key `"nlopt"`.
pub const NATIVE_OPTIONS: &[&str] = &[
    "ftol_abs",
    "ftol_rel",
    "maxeval",
    "maxtime",
    "scaling",
    "vector_storage",
    "xtol_abs",
    "xtol_rel",
];

/// What the backend scales before SLSQP sees the problem (see
/// `scaling.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scaling {
    /// Nothing: SLSQP sees the NLP as it is.
    None,
    /// The objective and each row, by their gradients at the start.
    Functions,
    /// The functions, and each variable whose curvature in the scaled
    /// objective at the start is below 1, stretched to curvature 1 (the
    /// default).
    Variables,
}

/// NLopt's stopping criteria and constraint tolerances for one SLSQP solve.
///
/// NLopt stops at the first criterion met. `None` leaves a criterion off,
/// which is NLopt's own default for each of them.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// `nlopt_set_ftol_rel`: stop when an iteration changes `f` by less than
    /// `ftol_rel · |f|`.
    pub ftol_rel: f64,
    /// `nlopt_set_ftol_abs`: stop when an iteration changes `f` by less than this.
    pub ftol_abs: Option<f64>,
    /// `nlopt_set_xtol_rel`: stop when an iteration changes every `x_i` by
    /// less than `xtol_rel · |x_i|`.
    pub xtol_rel: f64,
    /// `nlopt_set_xtol_abs`: per-variable absolute step tolerance (length
    /// `n`, the NLP's variables; fixed variables' entries are dropped with them).
    pub xtol_abs: Option<Vec<f64>>,
    /// `nlopt_set_maxeval`: the limit on **objective evaluations** (SLSQP's
    /// line search evaluates several points per iteration).
    pub maxeval: Option<i32>,
    /// `nlopt_set_maxtime`: wall-clock seconds, checked after each evaluation.
    pub maxtime: Option<f64>,
    /// The tolerance of every row of the equality and the inequality
    /// m-constraint (absolute, in the units of the NLP's rows).
    pub constraint_tol: f64,
    /// What is scaled before SLSQP sees it (native option `scaling`).
    pub scaling: Scaling,
    /// `nlopt_set_vector_storage`: the number of gradients kept by NLopt's
    /// limited-memory algorithms. SLSQP keeps a dense BFGS matrix and
    /// ignores it; accepted for completeness.
    pub vector_storage: Option<u32>,
}

impl Settings {
    /// The largest `nlp::max_violation` a converged solve may leave and
    /// still be [`nlp::StatusKind::Solved`]: `100 · constraint_tol`.
    pub fn feasibility_threshold(&self) -> f64 {
        FEASIBILITY_FACTOR * self.constraint_tol
    }
}

/// Maps the common settings to NLopt's, then lets the user's native options
/// for `"nlopt"` override them. `n` is the problem's number of variables.
///
/// | common setting         | NLopt setting                                             |
/// |------------------------|-----------------------------------------------------------|
/// | `tolerance`            | `ftol_rel` **and** `xtol_rel` (both; default 1e-14)        |
/// | `constraint_tolerance` | every row's tolerance in both m-constraints (default 1e-8) |
/// | `max_iterations`       | `maxeval`: objective **evaluations**, not iterations       |
/// | `max_wall_time`        | `maxtime` (wall clock)                                     |
/// | `verbosity`            | none: NLopt prints nothing                                 |
/// | `hessian`              | none: SLSQP always uses its own dense BFGS approximation   |
///
/// Why both `ftol_rel` and `xtol_rel`: NLopt's SLSQP stops when either is
/// met (and only at a point NLopt deems feasible), so `tolerance` bounds
/// the relative change of both `f` and `x` over the last iteration. SLSQP
/// converges superlinearly, so that last change is close to the remaining
/// error; the default 1e-14 is explained at [`DEFAULT_TOLERANCE`].
///
/// Native options (`Options::native["nlopt"]`), each a number (an integer
/// where it says so) but `scaling` (`"variables"`, the default,
/// `"functions"` or `"none"`; see [`Scaling`]), override the mapping:
/// `ftol_rel`, `ftol_abs`, `xtol_rel` (finite, `>= 0`), `xtol_abs` (finite,
/// `>= 0`, the same for every variable), `maxeval` (integer `0..=2³¹−1`;
/// 0 removes the limit), `maxtime` (seconds, finite, `>= 0`; 0 removes the
/// limit), `vector_storage` (integer `>= 0`), `scaling`. Any other name, a string, or a
/// value out of range is an `Err` naming the option, before solving.
pub fn native_settings(options: &Options, n: usize) -> Result<Settings, OptionsError> {
    options.validate()?;
    let tolerance = options.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    let maxeval = match options.max_iterations {
        None => None,
        Some(k) => Some(i32::try_from(k).map_err(|_| OptionsError {
            name: "max_iterations".into(),
            reason: format!("{k} exceeds NLopt's limit of {}", i32::MAX),
        })?),
    };
    let mut s = Settings {
        ftol_rel: tolerance,
        ftol_abs: None,
        xtol_rel: tolerance,
        xtol_abs: None,
        maxeval,
        maxtime: options.max_wall_time,
        constraint_tol: options
            .constraint_tolerance
            .unwrap_or(DEFAULT_CONSTRAINT_TOLERANCE),
        vector_storage: None,
        scaling: Scaling::Variables,
    };
    for (name, value) in options.native_for(BACKEND_NAME) {
        let bad = |reason: String| OptionsError {
            name: name.clone(),
            reason,
        };
        match name.as_str() {
            "ftol_rel" => s.ftol_rel = non_negative(value).map_err(bad)?,
            "ftol_abs" => s.ftol_abs = Some(non_negative(value).map_err(bad)?),
            "xtol_rel" => s.xtol_rel = non_negative(value).map_err(bad)?,
            "xtol_abs" => s.xtol_abs = Some(vec![non_negative(value).map_err(bad)?; n]),
            "maxeval" => {
                let k = integer(value, i32::MAX.into()).map_err(bad)?;
                s.maxeval = (k > 0).then_some(k as i32);
            }
            "maxtime" => {
                let t = non_negative(value).map_err(bad)?;
                s.maxtime = (t > 0.0).then_some(t);
            }
            "scaling" => {
                s.scaling = match value {
                    NativeValue::Str(v) if v == "none" => Scaling::None,
                    NativeValue::Str(v) if v == "functions" => Scaling::Functions,
                    NativeValue::Str(v) if v == "variables" => Scaling::Variables,
                    other => {
                        return Err(bad(format!(
                            "expects none, functions or variables, got {other:?}"
                        )))
                    }
                }
            }
            "vector_storage" => {
                s.vector_storage = Some(integer(value, u32::MAX.into()).map_err(bad)? as u32)
            }
            _ => {
                return Err(bad(format!(
                    "not an option of the NLopt backend (known: {})",
                    NATIVE_OPTIONS.join(", ")
                )))
            }
        }
    }
    Ok(s)
}

fn number(value: &NativeValue) -> Result<f64, String> {
    match *value {
        NativeValue::Num(x) => Ok(x),
        NativeValue::Int(i) => Ok(i as f64),
        NativeValue::Str(ref s) => Err(format!("expects a number, got the string {s:?}")),
    }
}

fn non_negative(value: &NativeValue) -> Result<f64, String> {
    let x = number(value)?;
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(format!("must be a finite number >= 0, got {x}"))
    }
}

/// An integer in `0..=max`, given as an `Int` or an integral `Num`.
fn integer(value: &NativeValue, max: i64) -> Result<i64, String> {
    let k = match *value {
        NativeValue::Int(i) => i,
        NativeValue::Num(x) if x.fract() == 0.0 && x.abs() <= max as f64 => x as i64,
        NativeValue::Num(x) => return Err(format!("expects an integer, got {x}")),
        NativeValue::Str(ref s) => return Err(format!("expects an integer, got the string {s:?}")),
    };
    if (0..=max).contains(&k) {
        Ok(k)
    } else {
        Err(format!("must be an integer in 0..={max}, got {k}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_tight_tolerances_and_no_limits() {
        let s = native_settings(&Options::default(), 3).unwrap();
        assert_eq!(
            s,
            Settings {
                ftol_rel: 1e-14,
                ftol_abs: None,
                xtol_rel: 1e-14,
                xtol_abs: None,
                maxeval: None,
                maxtime: None,
                constraint_tol: 1e-8,
                vector_storage: None,
                scaling: Scaling::Variables,
            }
        );
        assert!((s.feasibility_threshold() - 1e-6).abs() < 1e-20);
    }

    #[test]
    fn common_settings_map_to_their_nlopt_names() {
        let options = Options {
            tolerance: Some(1e-7),
            constraint_tolerance: Some(1e-6),
            max_iterations: Some(250),
            max_wall_time: Some(30.0),
            verbosity: 5,
            hessian: nlp::HessianMode::LimitedMemory,
            ..Options::default()
        };
        let s = native_settings(&options, 2).unwrap();
        assert_eq!((s.ftol_rel, s.xtol_rel), (1e-7, 1e-7));
        assert_eq!(s.constraint_tol, 1e-6);
        assert_eq!(s.maxeval, Some(250));
        assert_eq!(s.maxtime, Some(30.0));
        assert!((s.feasibility_threshold() - 1e-4).abs() < 1e-18);
    }

    #[test]
    fn native_options_override_the_mapping() {
        let mut options = Options {
            tolerance: Some(1e-6),
            max_iterations: Some(10),
            max_wall_time: Some(5.0),
            ..Options::default()
        };
        options.set_native("nlopt", "ftol_rel", NativeValue::Num(1e-12));
        options.set_native("nlopt", "xtol_rel", NativeValue::Int(0));
        options.set_native("nlopt", "ftol_abs", NativeValue::Num(1e-14));
        options.set_native("nlopt", "xtol_abs", NativeValue::Num(1e-9));
        options.set_native("nlopt", "maxeval", NativeValue::Num(500.0));
        options.set_native("nlopt", "maxtime", NativeValue::Int(0));
        options.set_native("nlopt", "vector_storage", NativeValue::Int(7));
        options.set_native("ipopt", "mu_strategy", NativeValue::Str("adaptive".into()));
        let s = native_settings(&options, 3).unwrap();
        assert_eq!((s.ftol_rel, s.xtol_rel), (1e-12, 0.0));
        assert_eq!(s.ftol_abs, Some(1e-14));
        assert_eq!(s.xtol_abs, Some(vec![1e-9; 3]));
        assert_eq!(s.maxeval, Some(500));
        assert_eq!(s.maxtime, None, "maxtime = 0 removes the limit");
        assert_eq!(s.vector_storage, Some(7));
        let mut unlimited = Options {
            max_iterations: Some(10),
            ..Options::default()
        };
        unlimited.set_native("nlopt", "maxeval", NativeValue::Int(0));
        assert_eq!(native_settings(&unlimited, 1).unwrap().maxeval, None);
    }

    #[test]
    fn unknown_names_and_bad_values_are_rejected_with_their_name() {
        let reject = |name: &str, value: NativeValue| {
            let mut o = Options::default();
            o.set_native("nlopt", name, value);
            native_settings(&o, 2).unwrap_err()
        };
        let e = reject("tol", NativeValue::Num(1e-8));
        assert_eq!(e.name, "tol");
        assert!(e.reason.contains("known: ftol_abs"), "{}", e.reason);
        assert_eq!(reject("ftol_rel", NativeValue::Num(-1.0)).name, "ftol_rel");
        assert_eq!(
            reject("xtol_abs", NativeValue::Num(f64::NAN)).name,
            "xtol_abs"
        );
        assert!(reject("maxeval", NativeValue::Num(2.5))
            .reason
            .contains("integer"));
        assert!(reject("maxeval", NativeValue::Int(1 << 40))
            .reason
            .contains("0..="));
        assert!(reject("maxtime", NativeValue::Str("long".into()))
            .reason
            .contains("string"));
        assert_eq!(
            reject("vector_storage", NativeValue::Int(-3)).name,
            "vector_storage"
        );
        let bad = Options {
            tolerance: Some(0.0),
            ..Options::default()
        };
        assert_eq!(native_settings(&bad, 1).unwrap_err().name, "tolerance");
        let huge = Options {
            max_iterations: Some(usize::MAX),
            ..Options::default()
        };
        assert_eq!(
            native_settings(&huge, 1).unwrap_err().name,
            "max_iterations"
        );
    }

    #[test]
    fn the_native_option_table_is_sorted() {
        assert!(NATIVE_OPTIONS.windows(2).all(|w| w[0] < w[1]));
    }
}
