//! NLopt's `nlopt_result` mapped onto the shared [`StatusKind`].
//!
//! NLopt's codes say why it stopped, not whether the point is an optimum:
//! a "success" code is only as good as the feasibility of the returned
//! point, so [`classify`] looks at the maximum violation too.

use nlopt_sys::nlopt_result as R;
use nlp::StatusKind;

/// The name and NLopt's documented meaning of one raw code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RawStatus {
    /// The enum name exactly as in `nlopt.h` (`"NLOPT_FTOL_REACHED"`).
    pub name: &'static str,
    /// NLopt's description of it (from its reference manual).
    pub line: &'static str,
}

const fn raw(name: &'static str, line: &'static str) -> RawStatus {
    RawStatus { name, line }
}

/// Every `nlopt_result` of NLopt 2.7; an unknown code is
/// `"NLOPT_UNKNOWN_RESULT"`.
pub(crate) fn raw_status(code: i32) -> RawStatus {
    match R(code) {
        R::NLOPT_SUCCESS => raw("NLOPT_SUCCESS", "Generic success return value."),
        R::NLOPT_STOPVAL_REACHED => raw(
            "NLOPT_STOPVAL_REACHED",
            "Optimization stopped because stopval was reached.",
        ),
        R::NLOPT_FTOL_REACHED => raw(
            "NLOPT_FTOL_REACHED",
            "Optimization stopped because ftol_rel or ftol_abs was reached.",
        ),
        R::NLOPT_XTOL_REACHED => raw(
            "NLOPT_XTOL_REACHED",
            "Optimization stopped because xtol_rel or xtol_abs was reached.",
        ),
        R::NLOPT_MAXEVAL_REACHED => raw(
            "NLOPT_MAXEVAL_REACHED",
            "Optimization stopped because maxeval was reached.",
        ),
        R::NLOPT_MAXTIME_REACHED => raw(
            "NLOPT_MAXTIME_REACHED",
            "Optimization stopped because maxtime was reached.",
        ),
        R::NLOPT_FAILURE => raw(
            "NLOPT_FAILURE",
            "Generic failure code (SLSQP: the linearised inequality constraints are incompatible, \
             or its QP subproblem hit an iteration limit).",
        ),
        R::NLOPT_INVALID_ARGS => raw(
            "NLOPT_INVALID_ARGS",
            "Invalid arguments (e.g. lower bounds are bigger than upper bounds, an unknown algorithm, etc.).",
        ),
        R::NLOPT_OUT_OF_MEMORY => raw("NLOPT_OUT_OF_MEMORY", "Ran out of memory."),
        R::NLOPT_ROUNDOFF_LIMITED => raw(
            "NLOPT_ROUNDOFF_LIMITED",
            "Halted because roundoff errors limited progress (SLSQP: a singular or rank-deficient \
             QP subproblem, e.g. dependent equality rows, or an uphill search direction).",
        ),
        R::NLOPT_FORCED_STOP => raw("NLOPT_FORCED_STOP", "Halted because of a forced termination."),
        _ => raw(
            "NLOPT_UNKNOWN_RESULT",
            "NLopt returned a code this backend does not know.",
        ),
    }
}

/// What the solve left behind besides NLopt's code.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Outcome<'a> {
    /// The raw `nlopt_result`.
    pub code: i32,
    /// `nlp::max_violation` at the returned point (NaN if it failed).
    pub max_violation: f64,
    /// [`crate::Settings::feasibility_threshold`].
    pub threshold: f64,
    /// The first callback failure, if any.
    pub error: Option<&'a str>,
    /// Whether the observer stopped the solve.
    pub user_stopped: bool,
    /// Objective evaluations made.
    pub evaluations: usize,
    /// `nlopt_get_errmsg`, if NLopt set one.
    pub errmsg: Option<&'a str>,
}

/// The shared kind and a message for one solve.
///
/// | NLopt code                                 | kind                                                        |
/// |--------------------------------------------|-------------------------------------------------------------|
/// | SUCCESS, FTOL_REACHED, XTOL_REACHED        | `Solved` if `max_violation <= threshold`, else `Infeasible`  |
/// | STOPVAL_REACHED                            | `Other` (this backend never sets `stopval`)                 |
/// | MAXEVAL_REACHED                            | `IterationLimit`                                            |
/// | MAXTIME_REACHED                            | `TimeLimit`                                                 |
/// | FAILURE, ROUNDOFF_LIMITED                  | `Infeasible` if `max_violation > threshold`, else `Numerical` |
/// | INVALID_ARGS, OUT_OF_MEMORY, unknown codes | `Other`                                                     |
/// | FORCED_STOP                                | `EvaluationError` (a callback failed) or `UserStop` (observer) |
///
/// A recorded callback error wins over any code.
pub(crate) fn classify(o: &Outcome<'_>) -> (StatusKind, String) {
    use StatusKind::*;
    let raw = raw_status(o.code);
    if let Some(e) = o.error {
        return (EvaluationError, e.to_string());
    }
    if o.user_stopped {
        return (
            UserStop,
            format!(
                "the observer stopped the solve at evaluation {}",
                o.evaluations
            ),
        );
    }
    let feasible = o.max_violation <= o.threshold;
    let violation = format!(
        "max constraint violation {:.3e} (feasible up to {:.1e})",
        o.max_violation, o.threshold
    );
    let with_errmsg = |text: String| match o.errmsg {
        Some(m) if !m.is_empty() => format!("{text} NLopt: \"{m}\"."),
        _ => text,
    };
    match R(o.code) {
        R::NLOPT_SUCCESS | R::NLOPT_FTOL_REACHED | R::NLOPT_XTOL_REACHED => {
            if feasible {
                (Solved, format!("{} {violation}.", raw.line))
            } else if o.max_violation.is_nan() {
                (
                    Numerical,
                    format!(
                        "NLopt reported {}, but the constraints could not be evaluated at the returned point.",
                        raw.name
                    ),
                )
            } else {
                (
                    Infeasible,
                    format!(
                        "NLopt reported {} ({}), but the returned point is infeasible: {violation}.",
                        raw.name, raw.line
                    ),
                )
            }
        }
        R::NLOPT_MAXEVAL_REACHED => (
            IterationLimit,
            format!(
                "{} ({} objective evaluations) {violation}.",
                raw.line, o.evaluations
            ),
        ),
        R::NLOPT_MAXTIME_REACHED => (TimeLimit, format!("{} {violation}.", raw.line)),
        R::NLOPT_FAILURE | R::NLOPT_ROUNDOFF_LIMITED => {
            let kind = if o.max_violation > o.threshold {
                Infeasible
            } else {
                Numerical
            };
            (kind, with_errmsg(format!("{} {violation}.", raw.line)))
        }
        R::NLOPT_FORCED_STOP => (
            Other,
            "NLopt was forced to stop, but not by this backend.".to_string(),
        ),
        _ => (Other, with_errmsg(raw.line.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(code: i32, max_violation: f64) -> Outcome<'static> {
        Outcome {
            code,
            max_violation,
            threshold: 1e-6,
            error: None,
            user_stopped: false,
            evaluations: 12,
            errmsg: None,
        }
    }

    #[test]
    fn every_code_of_nlopt_2_7_has_its_enum_name() {
        let codes = [
            (1, "NLOPT_SUCCESS"),
            (2, "NLOPT_STOPVAL_REACHED"),
            (3, "NLOPT_FTOL_REACHED"),
            (4, "NLOPT_XTOL_REACHED"),
            (5, "NLOPT_MAXEVAL_REACHED"),
            (6, "NLOPT_MAXTIME_REACHED"),
            (-1, "NLOPT_FAILURE"),
            (-2, "NLOPT_INVALID_ARGS"),
            (-3, "NLOPT_OUT_OF_MEMORY"),
            (-4, "NLOPT_ROUNDOFF_LIMITED"),
            (-5, "NLOPT_FORCED_STOP"),
        ];
        for (code, name) in codes {
            assert_eq!(raw_status(code).name, name, "code {code}");
        }
        assert_eq!(raw_status(42).name, "NLOPT_UNKNOWN_RESULT");
    }

    #[test]
    fn success_codes_are_solved_only_at_a_feasible_point() {
        for code in [1, 3, 4] {
            assert_eq!(classify(&outcome(code, 1e-9)).0, StatusKind::Solved);
            let (kind, msg) = classify(&outcome(code, 0.5));
            assert_eq!(kind, StatusKind::Infeasible, "code {code}");
            assert!(
                msg.contains("infeasible") && msg.contains("5.000e-1"),
                "{msg}"
            );
            assert_eq!(classify(&outcome(code, f64::NAN)).0, StatusKind::Numerical);
        }
        assert_eq!(classify(&outcome(2, 0.0)).0, StatusKind::Other);
    }

    #[test]
    fn limits_failures_and_stops_have_their_kinds() {
        use StatusKind::*;
        assert_eq!(classify(&outcome(5, 1.0)).0, IterationLimit);
        assert_eq!(classify(&outcome(6, 0.0)).0, TimeLimit);
        assert_eq!(classify(&outcome(-1, 1.0)).0, Infeasible);
        assert_eq!(classify(&outcome(-4, 1.0)).0, Infeasible);
        assert_eq!(classify(&outcome(-4, 0.0)).0, Numerical);
        assert_eq!(classify(&outcome(-2, 0.0)).0, Other);
        assert_eq!(classify(&outcome(-3, 0.0)).0, Other);
        assert_eq!(classify(&outcome(99, 0.0)).0, Other);
        let error = Outcome {
            error: Some("objective panicked: boom"),
            ..outcome(-5, 0.0)
        };
        assert_eq!(
            classify(&error),
            (EvaluationError, "objective panicked: boom".to_string())
        );
        let stopped = Outcome {
            user_stopped: true,
            ..outcome(-5, 0.0)
        };
        let (kind, msg) = classify(&stopped);
        assert_eq!(kind, UserStop);
        assert!(msg.contains("evaluation 12"), "{msg}");
        let with_msg = Outcome {
            errmsg: Some("bug: more than iter SQP iterations"),
            ..outcome(-1, 2.0)
        };
        assert!(classify(&with_msg).1.contains("more than iter"));
    }
}
