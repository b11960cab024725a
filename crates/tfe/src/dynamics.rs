//! What the transcription needs from a model, and from nonlinear station
//! functions (point constraints).

use nlp::EvalError;

/// A mechanical model `M(q) a + f(q, v) − p = E_c c`.
///
/// [`Dynamics::inverse_dynamics`] is the left side `ID(q, v, a)`; `E_c` is
/// constant. Derivatives are with respect to the local variables
/// `x = (q, v, a)`, `3 N_d` of them. `Sync`: the collocation points are
/// evaluated on several threads.
pub trait Dynamics: Sync {
    /// N_d.
    fn n_dof(&self) -> usize;
    /// N_c.
    fn n_controls(&self) -> usize;
    /// `E_c[dof][control]`.
    fn actuation(&self, dof: usize, control: usize) -> f64;
    /// `ID(q, v, a)` into `out` (length N_d).
    fn inverse_dynamics(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError>;
    /// `∂ID/∂x` into `out` (N_d × 3N_d, row-major, columns q, v, a).
    fn jacobian(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError>;
    /// The Hessian of `λᵀ ID` into `out` (3N_d × 3N_d, full symmetric).
    fn hessian(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError>;
}

/// A nonlinear function of the state at one station, `g(q^j, q̇^j)`, bounded
/// at chosen stations (a toe kept on the ground, a reaction kept positive).
pub trait StationFunction {
    /// Number of outputs.
    fn n_outputs(&self) -> usize;
    /// A name for output `k`, for diagnostics (`"toe x"`).
    fn output_name(&self, k: usize) -> String;
    /// Whether `g` depends on the rates v at all; a function of q alone (a
    /// point's position) answers `false`, and its rows then have no
    /// Jacobian entries for the rates.
    fn uses_rates(&self) -> bool {
        true
    }
    /// `g(q, v)` into `out`.
    fn eval(&self, q: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), EvalError>;
    /// `∂g/∂(q, v)` into `out` (n_outputs × 2N_d, row-major, columns q then v).
    fn jacobian(&self, q: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), EvalError>;
    /// The Hessian of `λᵀ g` into `out` (2N_d × 2N_d, full symmetric).
    fn hessian(
        &self,
        q: &[f64],
        v: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError>;
}

/// A nonlinear function of the local state at a collocation point,
/// `g(q, v, a)`, bounded at every Gauss point (a joint reaction kept
/// compressive, say). Its accelerations are the same as those of the
/// collocated equilibrium.
pub trait CollocationFunction {
    /// Number of outputs.
    fn n_outputs(&self) -> usize;
    /// A name for output `k`, for diagnostics.
    fn output_name(&self, k: usize) -> String;
    /// `g(q, v, a)` into `out`.
    fn eval(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError>;
    /// `∂g/∂(q, v, a)` into `out` (n_outputs × 3N_d, row-major).
    fn jacobian(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError>;
    /// The Hessian of `λᵀ g` into `out` (3N_d × 3N_d, full symmetric).
    fn hessian(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError>;
}
