//! The parts of a model file beyond chain, actuators and linear conditions:
//! nonlinear point constraints, joint-reaction bounds and derived outputs.

use super::{lookup, Ctx, ModelError, Num};
use serde::Deserialize;
use toml::Spanned;

/// Where a point constraint applies.
#[derive(Debug, Clone, PartialEq)]
pub enum StationSet {
    /// These stations.
    List(Vec<usize>),
    /// The stations whose time lies in `[from, to)` as fractions of T (`to = 1`
    /// includes the end), so that it means the same at any N_t.
    Window(f64, f64),
}

impl StationSet {
    /// The stations of a grid of `nt` intervals.
    pub fn stations(&self, nt: usize) -> Vec<usize> {
        match self {
            StationSet::List(v) => v.clone(),
            StationSet::Window(a, b) => (0..=nt)
                .filter(|&j| {
                    let f = j as f64 / nt as f64;
                    let eps = 1e-12;
                    f >= a - eps && (f < b - eps || (*b >= 1.0 && f <= 1.0 + eps))
                })
                .collect(),
        }
    }
}

/// Components of a named point's position kept within bounds at stations.
#[derive(Debug, Clone, PartialEq)]
pub struct PointConstraint {
    /// Readable name.
    pub name: String,
    /// Index of the named point.
    pub point: usize,
    /// Components: 0 = x, 1 = y.
    pub components: Vec<usize>,
    /// Where it applies.
    pub at: StationSet,
    /// Bounds are offsets from the point's position in the prescribed start state.
    pub about_start: bool,
    /// Lower bound per component (m).
    pub lower: Vec<f64>,
    /// Upper bound per component (m).
    pub upper: Vec<f64>,
}

/// A bound on one component of the reaction force at a segment's proximal
/// joint, at every collocation point.
#[derive(Debug, Clone, PartialEq)]
pub struct ReactionBound {
    /// Readable name.
    pub name: String,
    /// The segment whose proximal joint carries the reaction.
    pub segment: usize,
    /// 0 = x, 1 = y.
    pub component: usize,
    /// Lower bound (N).
    pub lower: f64,
    /// Upper bound (N).
    pub upper: f64,
    /// Whether the bound is imposed (variants may switch all of them).
    pub enabled: bool,
}

/// A derived result a model asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// Path length and peak speed of a named point: `<point>_path_length` (m),
    /// `<point>_peak_speed` (m/s).
    PointPath {
        /// Index of the named point.
        point: usize,
    },
    /// The whole-body centre of mass at t = T: `liftoff_com_vy` (m/s) and
    /// `jump_height` = v²/2g (m).
    Liftoff,
    /// The reaction at a segment's proximal joint over time:
    /// `<name>_reaction_y_min`, `<name>_reaction_y_max` (N), with a warning
    /// when the vertical component pulls (< 0).
    Reaction {
        /// The segment whose proximal joint carries it.
        segment: usize,
        /// Name used in the output keys.
        name: String,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PointConstraintSpec {
    name: Option<String>,
    point: String,
    components: Vec<String>,
    stations: Option<Vec<i64>>,
    window: Option<[Num; 2]>,
    band: Option<Num>,
    lower: Option<Vec<Num>>,
    upper: Option<Vec<Num>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ReactionBoundSpec {
    name: Option<String>,
    joint: String,
    component: String,
    lower: Option<Num>,
    upper: Option<Num>,
    enabled: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OutputSpec {
    kind: String,
    point: Option<String>,
    joint: Option<String>,
    name: Option<String>,
}

fn component(ctx: &Ctx, at: usize, field: &str, c: &str) -> Result<usize, ModelError> {
    match c {
        "x" => Ok(0),
        "y" => Ok(1),
        other => Err(ctx.err(
            at,
            field,
            format!("expected \"x\" or \"y\", found \"{other}\""),
        )),
    }
}

pub(super) fn point_constraints(
    ctx: &Ctx,
    specs: &[Spanned<PointConstraintSpec>],
    points: &[String],
) -> Result<Vec<PointConstraint>, ModelError> {
    let mut out = Vec::new();
    for (i, s) in specs.iter().enumerate() {
        let at = s.span().start;
        let s = s.get_ref();
        let f = |n: &str| format!("problem.point_constraint[{i}].{n}");
        let point = lookup(ctx, at, &f("point"), "point", &s.point, points)?;
        let components = s
            .components
            .iter()
            .map(|c| component(ctx, at, &f("components"), c))
            .collect::<Result<Vec<_>, _>>()?;
        if components.is_empty() {
            return Err(ctx.err(at, f("components"), "give at least one of \"x\", \"y\""));
        }
        let set = match (&s.stations, &s.window) {
            (Some(list), None) => {
                let mut v = Vec::new();
                for &j in list {
                    if j < 0 {
                        return Err(ctx.err(
                            at,
                            f("stations"),
                            format!("station numbers are >= 0, found {j}"),
                        ));
                    }
                    v.push(j as usize);
                }
                StationSet::List(v)
            }
            (None, Some([a, b])) => {
                let (a, b) = (ctx.num(at, &f("window"), a)?, ctx.num(at, &f("window"), b)?);
                if !(0.0 <= a && a < b && b <= 1.0) {
                    return Err(ctx.err(
                        at,
                        f("window"),
                        format!(
                            "expected fractions of T with 0 <= from < to <= 1, found [{a}, {b}]"
                        ),
                    ));
                }
                StationSet::Window(a, b)
            }
            _ => {
                return Err(ctx.err(
                    at,
                    f("stations"),
                    "give either stations = [...] or window = [from, to] (fractions of T)",
                ))
            }
        };
        let n = components.len();
        let (about_start, lower, upper) = match (&s.band, &s.lower, &s.upper) {
            (Some(b), None, None) => {
                let b = ctx.num(at, &f("band"), b)?;
                if b < 0.0 {
                    return Err(ctx.err(at, f("band"), format!("expected a half-width >= 0 m, found {b}")));
                }
                (true, vec![-b; n], vec![b; n])
            }
            (None, Some(lo), Some(up)) if lo.len() == n && up.len() == n => {
                let lo = lo.iter().map(|x| ctx.num(at, &f("lower"), x)).collect::<Result<Vec<_>, _>>()?;
                let up = up.iter().map(|x| ctx.num(at, &f("upper"), x)).collect::<Result<Vec<_>, _>>()?;
                if lo.iter().zip(&up).any(|(l, u)| l > u) {
                    return Err(ctx.err(at, f("lower"), "a lower bound exceeds its upper bound"));
                }
                (false, lo, up)
            }
            _ => {
                return Err(ctx.err(
                    at,
                    f("band"),
                    format!("give band = half-width about the start position, or lower and upper with {n} values each"),
                ))
            }
        };
        let name = s
            .name
            .clone()
            .unwrap_or_else(|| format!("{} {}", s.point, s.components.join(",")));
        out.push(PointConstraint {
            name,
            point,
            components,
            at: set,
            about_start,
            lower,
            upper,
        });
    }
    Ok(out)
}

pub(super) fn reaction_bounds(
    ctx: &Ctx,
    specs: &[Spanned<ReactionBoundSpec>],
    segments: &[String],
) -> Result<Vec<ReactionBound>, ModelError> {
    let mut out = Vec::new();
    for (i, s) in specs.iter().enumerate() {
        let at = s.span().start;
        let s = s.get_ref();
        let f = |n: &str| format!("problem.reaction_bound[{i}].{n}");
        let segment = lookup(ctx, at, &f("joint"), "segment (joint)", &s.joint, segments)?;
        let component = component(ctx, at, &f("component"), &s.component)?;
        let lower = s
            .lower
            .as_ref()
            .map(|x| ctx.num(at, &f("lower"), x))
            .transpose()?
            .unwrap_or(f64::NEG_INFINITY);
        let upper = s
            .upper
            .as_ref()
            .map(|x| ctx.num(at, &f("upper"), x))
            .transpose()?
            .unwrap_or(f64::INFINITY);
        if lower > upper || (lower.is_infinite() && upper.is_infinite()) {
            return Err(ctx.err(
                at,
                f("lower"),
                format!(
                    "expected lower <= upper with at least one finite, found [{lower}, {upper}]"
                ),
            ));
        }
        let name = s
            .name
            .clone()
            .unwrap_or_else(|| format!("reaction {} at {}", s.component, s.joint));
        out.push(ReactionBound {
            name,
            segment,
            component,
            lower,
            upper,
            enabled: s.enabled.unwrap_or(true),
        });
    }
    Ok(out)
}

pub(super) fn outputs(
    ctx: &Ctx,
    specs: &[Spanned<OutputSpec>],
    points: &[String],
    segments: &[String],
) -> Result<Vec<Output>, ModelError> {
    let mut out = Vec::new();
    for (i, s) in specs.iter().enumerate() {
        let at = s.span().start;
        let s = s.get_ref();
        let f = |n: &str| format!("output[{i}].{n}");
        out.push(match s.kind.as_str() {
            "point_path" => {
                let name = s.point.as_deref().ok_or_else(|| {
                    ctx.err(at, f("point"), "a point_path output needs point = \"...\"")
                })?;
                Output::PointPath {
                    point: lookup(ctx, at, &f("point"), "point", name, points)?,
                }
            }
            "liftoff" => Output::Liftoff,
            "reaction" => {
                let joint = s.joint.as_deref().ok_or_else(|| {
                    ctx.err(
                        at,
                        f("joint"),
                        "a reaction output needs joint = \"<segment>\"",
                    )
                })?;
                let segment = lookup(ctx, at, &f("joint"), "segment (joint)", joint, segments)?;
                Output::Reaction {
                    segment,
                    name: s.name.clone().unwrap_or_else(|| joint.to_string()),
                }
            }
            other => {
                return Err(ctx.err(
                    at,
                    f("kind"),
                    format!(
                    "unknown output kind \"{other}\" (expected point_path, liftoff or reaction)"
                ),
                ))
            }
        });
    }
    Ok(out)
}
