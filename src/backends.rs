//! The solver backends, chosen at run time.

use nlp::{Availability, Solver};
use std::fmt;
use std::str::FromStr;

/// A backend by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Backend {
    /// Ipopt (interior point, MUMPS), the `ipopt` feature.
    Ipopt,
    /// NLopt's SLSQP (dense SQP).
    Slsqp,
    /// The pure-Rust sparse SQP.
    Sqp,
}

impl Backend {
    /// Every backend, in report order.
    pub const ALL: [Backend; 3] = [Backend::Ipopt, Backend::Slsqp, Backend::Sqp];

    /// The name used on the command line and in JSON (`"ipopt"`, `"nlopt"`, `"sqp"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Backend::Ipopt => "ipopt",
            Backend::Slsqp => "nlopt",
            Backend::Sqp => "sqp",
        }
    }

    /// The solver, or why it cannot run here.
    pub fn solver(self) -> Result<Box<dyn Solver>, String> {
        match self {
            #[cfg(feature = "ipopt")]
            Backend::Ipopt => Ok(Box::new(ipopt::Ipopt)),
            #[cfg(not(feature = "ipopt"))]
            Backend::Ipopt => {
                Err("built without the `ipopt` feature (needs Debian's coinor-libipopt-dev)".into())
            }
            #[cfg(feature = "nlopt")]
            Backend::Slsqp => Ok(Box::new(nlopt::Slsqp)),
            #[cfg(not(feature = "nlopt"))]
            Backend::Slsqp => {
                Err("built without the `nlopt` feature (needs Debian's libnlopt-dev)".into())
            }
            Backend::Sqp => Ok(Box::new(sqp::Sqp)),
        }
    }

    /// Whether it can run here, with versions or the reason.
    pub fn availability(self) -> Availability {
        match self.solver() {
            Ok(s) => s.availability(),
            Err(reason) => Availability::Unavailable { reason },
        }
    }

    /// The native library versions for a result file or a report, or why
    /// the backend is unavailable.
    pub fn versions(self) -> String {
        match self.availability() {
            Availability::Available { versions } => versions,
            Availability::Unavailable { reason } => reason,
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "ipopt" => Ok(Backend::Ipopt),
            "nlopt" | "slsqp" => Ok(Backend::Slsqp),
            "sqp" => Ok(Backend::Sqp),
            _ => Err(format!(
                "unknown backend \"{s}\" (expected ipopt, nlopt or sqp)"
            )),
        }
    }
}

/// Backends named on a command line: `"all"` or a comma-separated list.
pub fn parse_backends(text: &str) -> Result<Vec<Backend>, String> {
    if text == "all" {
        return Ok(Backend::ALL.to_vec());
    }
    text.split(',').map(|s| s.trim().parse()).collect()
}

/// The Ipopt options our Ipopt backend sets for `options` (name, value), so
/// that another tool's Ipopt can be run with the same settings (the bench's
/// CasADi peer).
#[cfg(feature = "ipopt")]
pub fn ipopt_options(options: &nlp::Options) -> Result<Vec<(String, nlp::NativeValue)>, String> {
    ipopt::native_options(options).map_err(|e| e.to_string())
}
