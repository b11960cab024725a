//! The problem part of a model file: times, grid, criteria and weights,
//! conditions, restrictions and variants.

use super::{did_you_mean, extras, lookup, Ctx, ModelError, Num, CRITERIA};
use extras::{PointConstraint, ReactionBound};
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// A station of the time grid named in a condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Station {
    /// `t = 0`.
    Start,
    /// `t = T`.
    End,
    /// Station `j` (0 ..= N_t).
    Index(usize),
}

/// Prescribed values at one station: `q_i` and `q̇_i` by coordinate index.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// Where.
    pub at: Station,
    /// `(coordinate, value)` of prescribed positions (rad or m).
    pub q: Vec<(usize, f64)>,
    /// `(coordinate, value)` of prescribed velocities.
    pub qdot: Vec<(usize, f64)>,
}

/// `lower <= Σ coefficient·q_i <= upper` at every station.
#[derive(Debug, Clone, PartialEq)]
pub struct Restriction {
    /// Readable name (`"0 <= elbow <= 3*pi/4"`).
    pub name: String,
    /// `(coordinate, coefficient)`.
    pub terms: Vec<(usize, f64)>,
    /// Lower bound (may be −∞).
    pub lower: f64,
    /// Upper bound (may be +∞).
    pub upper: f64,
}

/// The weights α of the five criteria, used one at a time or mixed.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// α_cc.
    pub cc: f64,
    /// α_ct.
    pub ct: f64,
    /// α_qj.
    pub qj: f64,
    /// α_qa.
    pub qa: f64,
    /// α_qv.
    pub qv: f64,
}

impl Default for Weights {
    /// The thesis' scalings for the arm: α_cc = 1, α_ct = 1e-4, α_qj = 1e-6,
    /// α_qa = 1e-4, α_qv = 1e-2.
    fn default() -> Self {
        Weights {
            cc: 1.0,
            ct: 1e-4,
            qj: 1e-6,
            qa: 1e-4,
            qv: 1e-2,
        }
    }
}

impl Weights {
    /// The weight of a criterion by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        match name {
            "cc" => Some(self.cc),
            "ct" => Some(self.ct),
            "qj" => Some(self.qj),
            "qa" => Some(self.qa),
            "qv" => Some(self.qv),
            _ => None,
        }
    }
}

/// A named change of the base problem (another duration, extra conditions).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Variant {
    /// Name (`"zero_end_acc"`).
    pub name: String,
    /// What it changes and why.
    pub description: String,
    /// Criteria to run it with (default: the problem's).
    pub criteria: Option<Vec<String>>,
    /// Override of [`ProblemSpec::zero_end_accelerations`].
    pub zero_end_accelerations: Option<bool>,
    /// Override of [`ProblemSpec::control_bounds`].
    pub control_bounds: Option<bool>,
    /// Override of the duration.
    pub duration: Option<f64>,
    /// Override of N_t.
    pub nt: Option<usize>,
    /// Override of N_k.
    pub nk: Option<usize>,
    /// Switches every reaction bound on or off.
    pub reaction_bounds: Option<bool>,
}

/// The optimal-control problem of a model file, by coordinate index.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemSpec {
    /// T (s).
    pub duration: f64,
    /// N_t.
    pub nt: usize,
    /// N_k.
    pub nk: usize,
    /// Criteria the bench runs, one at a time.
    pub criteria: Vec<String>,
    /// The weight of each criterion.
    pub weights: Weights,
    /// Whether the actuators' bounds are enforced.
    pub control_bounds: bool,
    /// Whether `a = 0` is imposed at `t = 0` and `t = T`.
    pub zero_end_accelerations: bool,
    /// Whether a start state that contradicts a point constraint held from
    /// t = 0 (it moves the point the constraint holds still) is solved
    /// anyway, with a warning, instead of being refused: the thesis' gait.
    pub allow_inconsistent_start: bool,
    /// Prescribed states.
    pub conditions: Vec<Condition>,
    /// Linear restrictions in q at every station.
    pub restrictions: Vec<Restriction>,
    /// Nonlinear point constraints.
    pub point_constraints: Vec<PointConstraint>,
    /// Bounds on joint reactions at every collocation point.
    pub reaction_bounds: Vec<ReactionBound>,
    /// Named variants.
    pub variants: Vec<Variant>,
}

impl ProblemSpec {
    /// The problem with a variant's overrides applied.
    pub fn with_variant(&self, v: &Variant) -> ProblemSpec {
        let mut p = self.clone();
        if let Some(c) = &v.criteria {
            p.criteria = c.clone();
        }
        p.zero_end_accelerations = v.zero_end_accelerations.unwrap_or(p.zero_end_accelerations);
        p.control_bounds = v.control_bounds.unwrap_or(p.control_bounds);
        p.duration = v.duration.unwrap_or(p.duration);
        p.nt = v.nt.unwrap_or(p.nt);
        p.nk = v.nk.unwrap_or(p.nk);
        if let Some(on) = v.reaction_bounds {
            p.reaction_bounds.iter_mut().for_each(|r| r.enabled = on);
        }
        p.variants.clear();
        p
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ProblemFile {
    duration: Num,
    nt: i64,
    nk: i64,
    criteria: Vec<String>,
    weights: Option<Weights>,
    control_bounds: Option<bool>,
    zero_end_accelerations: Option<bool>,
    allow_inconsistent_start: Option<bool>,
    #[serde(default)]
    condition: Vec<Spanned<ConditionSpec>>,
    #[serde(default)]
    restriction: Vec<Spanned<RestrictionSpec>>,
    #[serde(default)]
    pub(super) point_constraint: Vec<Spanned<extras::PointConstraintSpec>>,
    #[serde(default)]
    pub(super) reaction_bound: Vec<Spanned<extras::ReactionBoundSpec>>,
    #[serde(default)]
    variant: Vec<Spanned<VariantSpec>>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum AtSpec {
    Name(String),
    Index(i64),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConditionSpec {
    at: AtSpec,
    #[serde(default)]
    q: BTreeMap<String, Num>,
    #[serde(default)]
    qdot: BTreeMap<String, Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RestrictionSpec {
    name: Option<String>,
    terms: BTreeMap<String, Num>,
    lower: Option<Num>,
    upper: Option<Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VariantSpec {
    name: String,
    description: Option<String>,
    criteria: Option<Vec<String>>,
    zero_end_accelerations: Option<bool>,
    control_bounds: Option<bool>,
    duration: Option<Num>,
    nt: Option<i64>,
    nk: Option<i64>,
    reaction_bounds: Option<bool>,
}

pub(super) fn count(
    ctx: &Ctx,
    at: usize,
    field: &str,
    v: i64,
    min: i64,
) -> Result<usize, ModelError> {
    if v < min {
        return Err(ctx.err(
            at,
            field,
            format!("expected an integer >= {min}, found {v}"),
        ));
    }
    Ok(v as usize)
}

pub(super) fn criteria(
    ctx: &Ctx,
    at: usize,
    field: &str,
    list: &[String],
) -> Result<Vec<String>, ModelError> {
    if list.is_empty() {
        return Err(ctx.err(
            at,
            field,
            format!(
                "an empty list: name at least one of {}",
                CRITERIA.join(", ")
            ),
        ));
    }
    for c in list {
        if !CRITERIA.contains(&c.as_str()) {
            return Err(ctx.err(
                at,
                field,
                format!("unknown criterion \"{c}\"; {}", did_you_mean(c, CRITERIA)),
            ));
        }
    }
    Ok(list.to_vec())
}

pub(super) fn problem(
    ctx: &Ctx,
    spec: &Spanned<ProblemFile>,
    coordinates: &[String],
) -> Result<ProblemSpec, ModelError> {
    let at = spec.span().start;
    let p = spec.get_ref();
    let duration = ctx.num(at, "problem.duration", &p.duration)?;
    if duration <= 0.0 {
        return Err(ctx.err(
            at,
            "problem.duration",
            format!("expected T > 0 s, found {duration}"),
        ));
    }
    let nt = count(ctx, at, "problem.nt", p.nt, 1)?;
    let nk = count(ctx, at, "problem.nk", p.nk, 2)?;
    let criteria_list = criteria(ctx, at, "problem.criteria", &p.criteria)?;

    let mut conditions = Vec::new();
    for (i, c) in p.condition.iter().enumerate() {
        let cat = c.span().start;
        let c = c.get_ref();
        let f = |name: &str| format!("problem.condition[{i}].{name}");
        let station = match &c.at {
            AtSpec::Name(s) if s == "start" => Station::Start,
            AtSpec::Name(s) if s == "end" => Station::End,
            AtSpec::Name(s) => {
                return Err(ctx.err(
                    cat,
                    f("at"),
                    format!("expected \"start\", \"end\" or a station number, found \"{s}\""),
                ))
            }
            AtSpec::Index(j) => Station::Index(count(ctx, cat, &f("at"), *j, 0)?),
        };
        let values =
            |map: &BTreeMap<String, Num>, name: &str| -> Result<Vec<(usize, f64)>, ModelError> {
                map.iter()
                    .map(|(k, v)| {
                        Ok((
                            lookup(ctx, cat, &f(name), "coordinate", k, coordinates)?,
                            ctx.num(cat, &f(name), v)?,
                        ))
                    })
                    .collect()
            };
        let q = values(&c.q, "q")?;
        let qdot = values(&c.qdot, "qdot")?;
        conditions.push(Condition {
            at: station,
            q,
            qdot,
        });
    }

    let mut restrictions = Vec::new();
    for (i, r) in p.restriction.iter().enumerate() {
        let rat = r.span().start;
        let r = r.get_ref();
        let f = |name: &str| format!("problem.restriction[{i}].{name}");
        let mut terms = Vec::new();
        for (k, v) in &r.terms {
            terms.push((
                lookup(ctx, rat, &f("terms"), "coordinate", k, coordinates)?,
                ctx.num(rat, &f("terms"), v)?,
            ));
        }
        if terms.is_empty() {
            return Err(ctx.err(rat, f("terms"), "a restriction needs at least one term"));
        }
        let lower = match &r.lower {
            Some(n) => ctx.num(rat, &f("lower"), n)?,
            None => f64::NEG_INFINITY,
        };
        let upper = match &r.upper {
            Some(n) => ctx.num(rat, &f("upper"), n)?,
            None => f64::INFINITY,
        };
        if lower > upper {
            return Err(ctx.err(
                rat,
                f("lower"),
                format!("lower bound {lower} exceeds upper bound {upper}"),
            ));
        }
        if lower == f64::NEG_INFINITY && upper == f64::INFINITY {
            return Err(ctx.err(
                rat,
                f("lower"),
                "a restriction needs a lower or an upper bound",
            ));
        }
        let name = r.name.clone().unwrap_or_else(|| {
            let sum: Vec<String> = r
                .terms
                .keys()
                .map(|k| format!("{} {k}", r.terms[k].as_text()))
                .collect();
            format!("{lower:.4} <= {} <= {upper:.4}", sum.join(" + "))
        });
        restrictions.push(Restriction {
            name,
            terms,
            lower,
            upper,
        });
    }

    let mut variants = Vec::new();
    for (i, v) in p.variant.iter().enumerate() {
        let vat = v.span().start;
        let v = v.get_ref();
        let f = |name: &str| format!("problem.variant[{i}].{name}");
        let duration = match &v.duration {
            Some(d) => {
                let d = ctx.num(vat, &f("duration"), d)?;
                if d <= 0.0 {
                    return Err(ctx.err(
                        vat,
                        f("duration"),
                        format!("expected T > 0 s, found {d}"),
                    ));
                }
                Some(d)
            }
            None => None,
        };
        variants.push(Variant {
            name: v.name.clone(),
            description: v.description.clone().unwrap_or_default(),
            criteria: v
                .criteria
                .as_ref()
                .map(|c| criteria(ctx, vat, &f("criteria"), c))
                .transpose()?,
            zero_end_accelerations: v.zero_end_accelerations,
            control_bounds: v.control_bounds,
            duration,
            nt: v.nt.map(|n| count(ctx, vat, &f("nt"), n, 1)).transpose()?,
            nk: v.nk.map(|n| count(ctx, vat, &f("nk"), n, 2)).transpose()?,
            reaction_bounds: v.reaction_bounds,
        });
    }

    Ok(ProblemSpec {
        duration,
        nt,
        nk,
        criteria: criteria_list,
        weights: p.weights.unwrap_or_default(),
        control_bounds: p.control_bounds.unwrap_or(true),
        zero_end_accelerations: p.zero_end_accelerations.unwrap_or(false),
        allow_inconsistent_start: p.allow_inconsistent_start.unwrap_or(false),
        conditions,
        restrictions,
        point_constraints: Vec::new(),
        reaction_bounds: Vec::new(),
        variants,
    })
}
