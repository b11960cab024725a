//! optcon: trajectory optimisation of human movement by temporal finite
//! elements.
//!
//! A model file (`models/*.toml`) describes a planar chain, its actuators and
//! a movement task: a known start, a target at time T, restrictions. optcon
//! finds the controls `c(t)` and the motion `q(t)` that minimise a criterion
//!
//! ```text
//! Π = α_cc ½∫Σc² + α_ct ½∫Σċ² + α_qj ½∫Σq⃛² + α_qa ½∫Σq̈² + α_qv ½∫Σq̇²
//! ```
//!
//! subject to the equations of motion `M(q) q̈ + f(q, q̇) − p = E_c c`,
//! transcribed by temporal finite elements ([`tfe`]) into one sparse NLP and
//! solved by an interchangeable backend ([`Backend`]).
//!
//! ```no_run
//! use optcon::{solve_case, Backend, Case, GridOverride};
//! let model = mechanics::load("models/arm_sagittal.toml".as_ref()).unwrap();
//! let case = Case {
//!     model: &model,
//!     variant: None,
//!     criterion: tfe::Criterion::Cc,
//!     backend: Backend::Ipopt,
//!     grid: GridOverride::default(),
//!     starts: 1,
//!     options: nlp::Options::default(),
//!     progress: optcon::progress::Progress::Line,
//!     force: false,
//! };
//! let solved = solve_case(&case).unwrap();
//! println!("{}: Π_cc = {}", solved.run.status, solved.run.costs.cc);
//! ```
#![warn(missing_docs)]

pub mod backends;
pub mod compare;
pub mod derived;
pub mod diagnose;
pub mod export;
pub mod interrupt;
pub mod memory;
pub mod model;
pub mod progress;
pub mod report;
pub mod run;
pub mod sweep;
pub mod tables;

pub use backends::{parse_backends, Backend};
pub use model::{transcribe, GridOverride, ModelDynamics};
pub use run::{solve_case, solve_case_from, Case, Run, Solved};

/// Anything that stops a case from running (a non-converged solve is not an
/// error: it is a [`Run`] with its status).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The model file.
    #[error(transparent)]
    Model(#[from] mechanics::ModelError),
    /// The problem as posed.
    #[error(transparent)]
    Problem(#[from] tfe::ProblemError),
    /// The backend could not run.
    #[error(transparent)]
    Solve(#[from] nlp::SolveError),
    /// Writing results.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The problem would not fit in this machine's memory.
    #[error("N_t = {nt} needs about {estimate_mib:.0} MiB (estimated from the grid: {per_interval:.0} bytes per interval), more than the {available_mib:.0} MiB this machine has available; use a smaller N_t")]
    NoMemory {
        /// The grid's intervals.
        nt: usize,
        /// The estimate (MiB).
        estimate_mib: f64,
        /// Bytes per interval of the estimate.
        per_interval: f64,
        /// What the machine has available (MiB).
        available_mib: f64,
    },
    /// The problem is beyond what the backend says it can take.
    #[error("{backend} refuses a problem of {n_vars} variables (its limit is {max_vars}){estimate}; force it to try anyway")]
    TooLarge {
        /// Backend name.
        backend: String,
        /// Variables of the problem.
        n_vars: usize,
        /// The backend's limit.
        max_vars: usize,
        /// The backend's estimate, as text.
        estimate: String,
    },
}

/// The native library versions seen by pkg-config when this binary was built.
pub fn build_versions() -> String {
    format!(
        "ipopt {}, nlopt {}",
        env!("OPTCON_BUILD_IPOPT_VERSION"),
        env!("OPTCON_BUILD_NLOPT_VERSION")
    )
}

/// Where the shipped models live.
pub fn models_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models")
}

/// A model by name (`arm_sagittal`) in [`models_dir`], or by path.
pub fn resolve_model(name: &str) -> std::path::PathBuf {
    let p = std::path::Path::new(name);
    if p.extension().is_some_and(|e| e == "toml") || p.exists() {
        p.to_path_buf()
    } else {
        models_dir().join(format!("{name}.toml"))
    }
}
