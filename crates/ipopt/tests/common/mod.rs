//! Fixtures shared by the integration tests: the contract's own backend
//! fixtures (HS071 with planted failures, a quiet panic hook).
#![allow(dead_code, unused_imports)]

pub use nlp::testing::*;
