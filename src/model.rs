//! From a model file to a transcribed problem: the adapter between the
//! mechanics and the temporal finite elements.

use crate::Error;
use mechanics::file::{ProblemSpec, Station};
use mechanics::{Actuation, Chain, ModelFile};
use nlp::EvalError;
use tfe::{Criterion, Kind, ProblemBuilder, Restriction, Transcription};

/// A model's chain and actuators seen as [`tfe::Dynamics`]: inverse dynamics
/// in `f64`, derivatives by dual numbers.
#[derive(Debug, Clone)]
pub struct ModelDynamics {
    /// The mechanics.
    pub chain: Chain,
    /// The actuators.
    pub actuation: Actuation,
}

fn finite(what: &str, values: &[f64], q: &[f64], v: &[f64]) -> Result<(), EvalError> {
    EvalError::check_finite(what, values)
        .map_err(|e| EvalError(format!("{e} (at q = {q:?}, v = {v:?})")))
}

impl tfe::Dynamics for ModelDynamics {
    fn n_dof(&self) -> usize {
        self.chain.n_dof()
    }
    fn n_controls(&self) -> usize {
        self.actuation.n_controls()
    }
    fn actuation(&self, dof: usize, control: usize) -> f64 {
        self.actuation.entry(dof, control)
    }
    fn inverse_dynamics(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.chain.inverse_dynamics(q, v, a, out);
        finite("inverse dynamics", out, q, v)
    }
    fn jacobian(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.chain.inverse_dynamics_jacobian(q, v, a, out);
        finite("inverse-dynamics Jacobian", out, q, v)
    }
    fn hessian(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.chain.inverse_dynamics_hessian(q, v, a, lambda, out);
        finite("inverse-dynamics Hessian", out, q, v)
    }
}

/// Grid overrides from the command line.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GridOverride {
    /// N_t instead of the file's.
    pub nt: Option<usize>,
    /// N_k instead of the file's.
    pub nk: Option<usize>,
}

/// The problem of `spec` with one criterion at the file's weight, transcribed.
pub fn transcribe(
    model: &ModelFile,
    spec: &ProblemSpec,
    criterion: Criterion,
    grid: GridOverride,
) -> Result<Transcription<ModelDynamics>, Error> {
    let alpha = spec.weights.get(criterion.as_str()).unwrap_or(1.0);
    transcribe_weighted(model, spec, &[(criterion, alpha)], grid)
}

/// The problem of `spec` with any mix of criteria, transcribed.
pub fn transcribe_weighted(
    model: &ModelFile,
    spec: &ProblemSpec,
    weights: &[(Criterion, f64)],
    grid: GridOverride,
) -> Result<Transcription<ModelDynamics>, Error> {
    let nt = grid.nt.unwrap_or(spec.nt);
    let nk = grid.nk.unwrap_or(spec.nk);
    let dynamics = ModelDynamics {
        chain: model.chain.clone(),
        actuation: model.actuation.clone(),
    };
    let mut b = ProblemBuilder::new(dynamics, spec.duration, nt, nk)?;
    for &(c, w) in weights {
        b.weight(c, w);
    }
    for cond in &spec.conditions {
        let station = match cond.at {
            Station::Start => 0,
            Station::End => nt,
            Station::Index(j) => j,
        };
        for &(i, value) in &cond.q {
            b.fix(station, i, Kind::Value, value)?;
        }
        for &(i, value) in &cond.qdot {
            b.fix(station, i, Kind::Rate, value)?;
        }
    }
    if spec.zero_end_accelerations {
        b.zero_acceleration(false).zero_acceleration(true);
    }
    for r in &spec.restrictions {
        b.restriction(Restriction {
            name: r.name.clone(),
            terms: r.terms.clone(),
            lower: r.lower,
            upper: r.upper,
        })?;
    }
    if spec.control_bounds {
        b.control_bounds(&model.actuation.lower, &model.actuation.upper)?;
    }
    Ok(b.build()?)
}
