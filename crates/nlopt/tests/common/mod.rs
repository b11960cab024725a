//! Fixtures shared by the integration tests: the contract's own backend
//! fixtures (HS071 with planted failures, a quiet panic hook) and a scalable
//! chain problem ([`chain`]).
#![allow(dead_code, unused_imports)]

pub mod chain;

pub use nlp::testing::*;
