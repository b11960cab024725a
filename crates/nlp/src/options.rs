//! Settings common to every backend, plus backend-native options.

use std::collections::BTreeMap;

/// How the backend obtains second derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HessianMode {
    /// The exact Hessian of the Lagrangian from [`crate::Nlp::hessian_values`].
    #[default]
    Exact,
    /// A limited-memory quasi-Newton approximation (the Hessian callback is unused).
    LimitedMemory,
}

/// A backend-native option value.
#[derive(Debug, Clone, PartialEq)]
pub enum NativeValue {
    /// A string option.
    Str(String),
    /// An integer option.
    Int(i64),
    /// A floating-point option.
    Num(f64),
}

impl NativeValue {
    /// Parses `"12"` as an integer, `"1e-8"` as a number, anything else as a string.
    pub fn parse(text: &str) -> NativeValue {
        if let Ok(i) = text.parse::<i64>() {
            NativeValue::Int(i)
        } else if let Ok(x) = text.parse::<f64>() {
            NativeValue::Num(x)
        } else {
            NativeValue::Str(text.to_string())
        }
    }
}

/// A setting that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid option {name}: {reason}")]
pub struct OptionsError {
    /// The option's name.
    pub name: String,
    /// Why it is rejected.
    pub reason: String,
}

/// Common settings. `None` means "the backend's own default".
///
/// Each backend maps these to its native options in exactly one function.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Options {
    /// Convergence tolerance on the scaled KKT error (Ipopt's `tol`).
    pub tolerance: Option<f64>,
    /// Tolerance on the absolute constraint violation.
    pub constraint_tolerance: Option<f64>,
    /// Iteration limit.
    pub max_iterations: Option<usize>,
    /// Wall-clock limit in seconds.
    pub max_wall_time: Option<f64>,
    /// Backend console output level: 0 is silent.
    pub verbosity: u8,
    /// Exact or quasi-Newton Hessian.
    pub hessian: HessianMode,
    /// Backend-native options, keyed by backend name (`"ipopt"`), then option name.
    /// Each backend rejects unknown names before solving.
    pub native: BTreeMap<String, BTreeMap<String, NativeValue>>,
}

impl Options {
    /// Checks ranges: positive tolerances and time limit, at least one iteration.
    pub fn validate(&self) -> Result<(), OptionsError> {
        let positive = |name: &str, v: Option<f64>| match v {
            Some(x) if !(x.is_finite() && x > 0.0) => Err(OptionsError {
                name: name.into(),
                reason: format!("must be a positive finite number, got {x}"),
            }),
            _ => Ok(()),
        };
        positive("tolerance", self.tolerance)?;
        positive("constraint_tolerance", self.constraint_tolerance)?;
        positive("max_wall_time", self.max_wall_time)?;
        if self.max_iterations == Some(0) {
            return Err(OptionsError {
                name: "max_iterations".into(),
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }

    /// The native options for one backend (empty if none were given).
    pub fn native_for(&self, backend: &str) -> impl Iterator<Item = (&String, &NativeValue)> {
        self.native.get(backend).into_iter().flat_map(|m| m.iter())
    }

    /// Adds one native option for `backend`.
    pub fn set_native(&mut self, backend: &str, name: &str, value: NativeValue) {
        self.native
            .entry(backend.to_string())
            .or_default()
            .insert(name.to_string(), value);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_rejects_bad_ranges() {
        assert!(Options::default().validate().is_ok());
        let bad = Options {
            tolerance: Some(-1.0),
            ..Options::default()
        };
        assert_eq!(bad.validate().unwrap_err().name, "tolerance");
        let bad = Options {
            max_iterations: Some(0),
            ..Options::default()
        };
        assert_eq!(bad.validate().unwrap_err().name, "max_iterations");
        let bad = Options {
            max_wall_time: Some(f64::NAN),
            ..Options::default()
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn native_values_parse_by_shape() {
        assert_eq!(NativeValue::parse("12"), NativeValue::Int(12));
        assert_eq!(NativeValue::parse("1e-8"), NativeValue::Num(1e-8));
        assert_eq!(
            NativeValue::parse("adaptive"),
            NativeValue::Str("adaptive".into())
        );
    }
}
