//! Planar multibody mechanics for optcon.
//!
//! A model is a planar serial chain of rigid segments pinned at a base, with
//! gravity, point masses and constant point forces at named points, driven
//! by actuators that enter linearly through an action matrix `E_c`. Its
//! inverse dynamics
//!
//! ```text
//! ID(q, v, a) = M(q) a + f(q, v) − p(q)
//! ```
//!
//! are written once, generic over the scalar ([`ad::Real`]), so that exact
//! first and second derivatives come from dual numbers rather than from any
//! per-model derivation. Models are read from TOML files ([`mod@file`]).
#![warn(missing_docs)]

pub mod actuation;
pub mod ad;
mod chain;
pub mod closed_form;
pub mod derivatives;
pub mod expr;
pub mod file;

pub use actuation::Actuation;
pub use chain::{Attachment, Chain, NamedPoint, PointForce, PointMass, Segment};
pub use closed_form::ClosedForm;
pub use file::{load, parse, ModelError, ModelFile};
