//! Temporal finite elements: an optimal-control problem as one sparse NLP.
//!
//! For a model `M(q) q̈ + f(q, q̇) − p = E_c c` on `0 <= t <= T`, states are
//! cubic Hermite on `N_t` intervals (unknowns `q^j, q̇^j` at every station),
//! controls are linear between `N_k` stations, and the equilibrium is
//! collocated at the two Gauss points of every interval, `2 N_d N_t`
//! equations. With linear boundary conditions `B_Q Q = b_Q`, restrictions
//! and control bounds, the problem
//!
//! ```text
//! minimise Π(z) = Σ α_x Π_x(z),  x ∈ {cc, ct, qj, qa, qv},  z = (Q, C)
//! subject to  E(Q, C) = 0,  B_Q Q = b_Q,  restrictions
//! ```
//!
//! is handed to any [`nlp::Solver`] through the [`nlp::Nlp`] trait. The
//! costs are exact quadratic forms; the Jacobian and the Hessian of the
//! Lagrangian are assembled element by element from the model's exact
//! derivatives.
#![warn(missing_docs)]

mod assembly;
pub mod basis;
pub mod costs;
pub mod dynamics;
pub mod grid;
mod guess;
pub mod outputs;
pub mod problem;
mod psd;
pub mod regrid;
mod roundoff;
pub mod transcription;

pub use costs::Criterion;
pub use dynamics::{CollocationFunction, Dynamics, StationFunction};
pub use grid::{Grid, Kind};
pub use guess::solve_dense;
pub use problem::{
    CollocationConstraint, LinearRow, ProblemBuilder, ProblemError, Restriction, StationConstraint,
};
pub use regrid::regrid;
pub use transcription::{default_threads, Transcription};
