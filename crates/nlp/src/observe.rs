//! One iteration observer for every backend.

use std::ops::ControlFlow;

/// What a backend knows at the end of one iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterInfo {
    /// Iteration count (0 is the starting point where the backend reports it).
    pub iteration: usize,
    /// Objective value at the current iterate.
    pub objective: f64,
    /// Primal infeasibility (max constraint violation) as the backend measures it.
    pub infeasibility: f64,
    /// Dual infeasibility, where the backend reports one (`NaN` otherwise).
    pub dual_infeasibility: f64,
    /// Length of the last step (`NaN` where unknown).
    pub step: f64,
    /// Whether the backend is in a restoration/feasibility phase.
    pub restoration: bool,
}

/// Receives every iteration of a solve; returning `ControlFlow::Break(())`
/// stops the solve, which then ends with [`crate::StatusKind::UserStop`].
pub trait Observer {
    /// Called once per backend iteration.
    fn on_iteration(&mut self, info: &IterInfo) -> ControlFlow<()>;
}

/// An observer that watches nothing and never stops a solve.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn on_iteration(&mut self, _info: &IterInfo) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

impl<F: FnMut(&IterInfo) -> ControlFlow<()>> Observer for F {
    fn on_iteration(&mut self, info: &IterInfo) -> ControlFlow<()> {
        self(info)
    }
}
