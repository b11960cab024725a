//! From a model file to a transcribed problem: the adapter between the
//! mechanics and the temporal finite elements.

use crate::Error;
use mechanics::ad::{jacobian, weighted_hessian};
use mechanics::derivatives::{dynamics_pairs, JointReaction, PointPosition};
use mechanics::file::{ProblemSpec, Station};
use mechanics::{Actuation, Chain, ClosedForm, ModelFile};
use nlp::EvalError;
use tfe::{
    CollocationConstraint, Criterion, Kind, ProblemBuilder, Restriction, StationConstraint,
    Transcription,
};

/// A model's chain and actuators seen as [`tfe::Dynamics`]: the inverse
/// dynamics and their exact derivatives in closed form
/// ([`mechanics::ClosedForm`], checked against the recursion and the dual
/// numbers in the mechanics tests; about ten times cheaper than the
/// hyper-dual Hessian).
#[derive(Debug, Clone)]
pub struct ModelDynamics {
    /// The mechanics.
    pub chain: Chain,
    /// The actuators.
    pub actuation: Actuation,
    form: ClosedForm,
}

impl ModelDynamics {
    /// The dynamics of `chain` driven by `actuation`.
    pub fn new(chain: Chain, actuation: Actuation) -> ModelDynamics {
        let form = ClosedForm::new(&chain);
        ModelDynamics {
            chain,
            actuation,
            form,
        }
    }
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
        self.form.inverse_dynamics(q, v, a, out);
        finite("inverse dynamics", out, q, v)
    }
    fn jacobian(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.form.jacobian(q, v, a, out);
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
        self.form.hessian(q, v, a, lambda, out);
        finite("inverse-dynamics Hessian", out, q, v)
    }
}

/// Components of a named point's position as a station function of `(q, v)`.
struct PointStation {
    chain: Chain,
    point: usize,
    components: Vec<usize>,
    label: Vec<String>,
}

impl PointStation {
    fn function(&self) -> PointPosition<'_> {
        PointPosition {
            chain: &self.chain,
            point: self.point,
            components: self.components.clone(),
        }
    }
}

impl tfe::StationFunction for PointStation {
    /// A position: q alone.
    fn uses_rates(&self) -> bool {
        false
    }

    fn n_outputs(&self) -> usize {
        self.components.len()
    }
    fn output_name(&self, k: usize) -> String {
        self.label[k].clone()
    }
    fn eval(&self, q: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        let (p, _) = self.chain.point_state(self.point, q, v);
        for (o, &c) in out.iter_mut().zip(&self.components) {
            *o = p[c];
        }
        finite("point position", out, q, v)
    }
    fn jacobian(&self, q: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        let x: Vec<f64> = q.iter().chain(v).copied().collect();
        jacobian(&self.function(), &x, out);
        finite("point-position Jacobian", out, q, v)
    }
    fn hessian(
        &self,
        q: &[f64],
        v: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        let x: Vec<f64> = q.iter().chain(v).copied().collect();
        let nd = q.len();
        // A position depends on q only.
        weighted_hessian(&self.function(), &x, lambda, |r, c| r < nd && c < nd, out);
        finite("point-position Hessian", out, q, v)
    }
}

/// One component of a joint reaction as a function of `(q, v, a)`.
struct ReactionPoint {
    chain: Chain,
    segment: usize,
    component: usize,
    label: String,
}

impl ReactionPoint {
    fn function(&self) -> JointReaction<'_> {
        JointReaction {
            chain: &self.chain,
            segment: self.segment,
            components: vec![self.component],
        }
    }
}

impl tfe::CollocationFunction for ReactionPoint {
    fn n_outputs(&self) -> usize {
        1
    }
    fn output_name(&self, _: usize) -> String {
        self.label.clone()
    }
    fn eval(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        out[0] = self.chain.joint_reaction(self.segment, q, v, a)[self.component];
        finite("joint reaction", out, q, v)
    }
    fn jacobian(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        let x: Vec<f64> = q.iter().chain(v).chain(a).copied().collect();
        jacobian(&self.function(), &x, out);
        finite("joint-reaction Jacobian", out, q, v)
    }
    fn hessian(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        let x: Vec<f64> = q.iter().chain(v).chain(a).copied().collect();
        weighted_hessian(&self.function(), &x, lambda, dynamics_pairs(q.len()), out);
        finite("joint-reaction Hessian", out, q, v)
    }
}

/// The prescribed start state `(q, v)` if every component is given.
pub fn start_state(spec: &ProblemSpec, nd: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    let (mut q, mut v) = (vec![None; nd], vec![None; nd]);
    for c in spec
        .conditions
        .iter()
        .filter(|c| matches!(c.at, Station::Start | Station::Index(0)))
    {
        for &(i, x) in &c.q {
            q[i] = Some(x);
        }
        for &(i, x) in &c.qdot {
            v[i] = Some(x);
        }
    }
    let q: Option<Vec<f64>> = q.into_iter().collect();
    let v: Option<Vec<f64>> = v.into_iter().collect();
    Some((q?, v?))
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
    // A grid that cannot fit is refused with the estimate, not attempted
    // (an allocation that fails aborts the process).
    let (nd, nc) = (model.chain.coordinates.len(), model.actuation.names.len());
    let estimate = crate::memory::estimate_mib(nt.max(nk), nd, nc);
    if let Some(available) = crate::memory::available_mib() {
        if estimate > available {
            return Err(Error::NoMemory {
                nt,
                estimate_mib: estimate,
                per_interval: crate::memory::bytes_per_interval(nd, nc),
                available_mib: available,
            });
        }
    }
    // A start state that moves a point a constraint holds still from t = 0
    // cannot be met; refused unless the file says it knows.
    if !spec.allow_inconsistent_start {
        if let Some(first) = crate::derived::start_inconsistencies(model, spec, nt).first() {
            return Err(Error::Problem(tfe::ProblemError::IllPosed(format!(
                "{first}; to solve it anyway, as the thesis' gait does, set allow_inconsistent_start = true in [problem]"
            ))));
        }
    }
    let dynamics = ModelDynamics::new(model.chain.clone(), model.actuation.clone());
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
    let chain = &model.chain;
    for pc in &spec.point_constraints {
        let (lower, upper) = band_bounds(model, spec, pc)?;
        let point_name = &chain.points[pc.point].name;
        let label = pc
            .components
            .iter()
            .map(|&c| format!("{point_name} {}", ["x", "y"][c]))
            .collect();
        b.station_constraint(StationConstraint {
            name: pc.name.clone(),
            function: Box::new(PointStation {
                chain: chain.clone(),
                point: pc.point,
                components: pc.components.clone(),
                label,
            }),
            stations: pc.at.stations(nt),
            lower,
            upper,
        })?;
    }
    for rb in spec.reaction_bounds.iter().filter(|r| r.enabled) {
        let label = format!(
            "reaction {} at the joint of {}",
            ["x", "y"][rb.component],
            chain.segments[rb.segment].name
        );
        b.collocation_constraint(CollocationConstraint {
            name: rb.name.clone(),
            function: Box::new(ReactionPoint {
                chain: chain.clone(),
                segment: rb.segment,
                component: rb.component,
                label,
            }),
            lower: vec![rb.lower],
            upper: vec![rb.upper],
        })?;
    }
    // The builder speaks of q1, qdot2, c1: the model's names instead.
    let names = crate::diagnose::Names::of(model);
    b.build().map_err(|e| {
        Error::Problem(match e {
            tfe::ProblemError::Invalid(m) => tfe::ProblemError::Invalid(names.rename(&m)),
            tfe::ProblemError::IllPosed(m) => tfe::ProblemError::IllPosed(names.rename(&m)),
        })
    })
}

/// A point band's bounds in absolute coordinates (m), per component: a band
/// about the start position is moved to the point's place in the
/// prescribed start state.
pub fn band_bounds(
    model: &ModelFile,
    spec: &ProblemSpec,
    pc: &mechanics::file::PointConstraint,
) -> Result<(Vec<f64>, Vec<f64>), tfe::ProblemError> {
    let chain = &model.chain;
    let (mut lower, mut upper) = (pc.lower.clone(), pc.upper.clone());
    if pc.about_start {
        let (q0, v0) = start_state(spec, chain.n_dof()).ok_or_else(|| {
            tfe::ProblemError::Invalid(format!(
                "{}: a band about the start position needs the whole start state prescribed",
                pc.name
            ))
        })?;
        let (p0, _) = chain.point_state(pc.point, &q0, &v0);
        for (k, &c) in pc.components.iter().enumerate() {
            lower[k] += p0[c];
            upper[k] += p0[c];
        }
    }
    Ok((lower, upper))
}
