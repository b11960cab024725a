//! Model files: a chain, its actuators and its problem, written as TOML.
//!
//! Every error names the file, the line and column, and the field. Numbers
//! may be written as expressions (`"3*pi/4"`, `"-90 deg"`, see [`crate::expr`]).
//! The format is documented by the files in `models/`.

mod extras;
mod problem;
pub use extras::{Output, PointConstraint, ReactionBound, StationSet};
use problem::ProblemFile;
pub use problem::{Condition, ProblemSpec, Restriction, Station, Variant, Weights};

use crate::{expr, Actuation, Attachment, Chain, NamedPoint, PointForce, PointMass, Segment};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The criterion names a problem may list, in the thesis' order.
pub const CRITERIA: [&str; 5] = ["cc", "ct", "qj", "qa", "qv"];

/// A model file that could not be read or is invalid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}:{line}:{column}: {field}: {message}", file.display())]
pub struct ModelError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line (0 when unknown).
    pub line: usize,
    /// 1-based column (0 when unknown).
    pub column: usize,
    /// The field at fault, as a path (`segment[2].mass`).
    pub field: String,
    /// What was found and what was expected.
    pub message: String,
}

/// A whole model file.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// Short name (`"arm_sagittal"`).
    pub name: String,
    /// One-line title.
    pub title: String,
    /// The mechanics.
    pub chain: Chain,
    /// The actuators.
    pub actuation: Actuation,
    /// The problem.
    pub problem: ProblemSpec,
    /// Derived results it asks for.
    pub outputs: Vec<Output>,
}

// ---------------------------------------------------------------- raw serde layer

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum Num {
    Float(f64),
    Int(i64),
    Text(String),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum NumOrPair {
    One(Num),
    Two([Num; 2]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    name: String,
    title: Option<String>,
    gravity: Option<[Num; 2]>,
    base: Option<[Num; 2]>,
    coordinate: Vec<Spanned<CoordinateSpec>>,
    segment: Vec<Spanned<SegmentSpec>>,
    #[serde(default)]
    point: Vec<Spanned<PointSpec>>,
    #[serde(default)]
    point_mass: Vec<Spanned<PointMassSpec>>,
    #[serde(default)]
    point_force: Vec<Spanned<PointForceSpec>>,
    actuator: Vec<Spanned<ActuatorSpec>>,
    problem: Spanned<ProblemFile>,
    #[serde(default)]
    output: Vec<Spanned<extras::OutputSpec>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CoordinateSpec {
    name: String,
    #[allow(dead_code)]
    description: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentSpec {
    name: String,
    length: Num,
    mass: Num,
    com: NumOrPair,
    inertia: Num,
    inertia_about: Option<String>,
    angle: AngleSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AngleSpec {
    coordinate: String,
    relative_to: Option<String>,
    sign: Option<Num>,
    offset: Option<Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointSpec {
    name: String,
    segment: String,
    at: NumOrPair,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointMassSpec {
    point: String,
    mass: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointForceSpec {
    point: String,
    force: [Num; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActuatorSpec {
    name: String,
    unit: Option<String>,
    joint: Option<String>,
    #[serde(default)]
    joints: BTreeMap<String, Num>,
    #[serde(default)]
    coordinates: BTreeMap<String, Num>,
    gain: Option<Num>,
    pcsa: Option<Num>,
    lower: Option<Num>,
    upper: Option<Num>,
}

// ---------------------------------------------------------------- conversion

struct Ctx<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(
        &self,
        offset: usize,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ModelError {
        let before = &self.text[..offset.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
        ModelError {
            file: self.file.to_path_buf(),
            line,
            column,
            field: field.into(),
            message: message.into(),
        }
    }

    fn num(&self, at: usize, field: &str, n: &Num) -> Result<f64, ModelError> {
        match n {
            Num::Float(x) if x.is_finite() => Ok(*x),
            Num::Float(x) => {
                Err(self.err(at, field, format!("expected a finite number, found {x}")))
            }
            Num::Int(i) => Ok(*i as f64),
            Num::Text(t) => expr::eval(t).map_err(|e| {
                self.err(
                    at,
                    field,
                    format!("\"{t}\" is not a number or an expression of numbers: {e}"),
                )
            }),
        }
    }

    fn pair(&self, at: usize, field: &str, n: &NumOrPair) -> Result<[f64; 2], ModelError> {
        match n {
            NumOrPair::One(x) => Ok([self.num(at, field, x)?, 0.0]),
            NumOrPair::Two([a, b]) => Ok([self.num(at, field, a)?, self.num(at, field, b)?]),
        }
    }
}

/// The closest of `candidates` to `name`, if close enough to suggest.
fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    fn distance(a: &str, b: &str) -> usize {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut prev = row[0];
            row[0] = i + 1;
            for (j, cb) in b.iter().enumerate() {
                let cur = row[j + 1];
                row[j + 1] = (prev + usize::from(ca != *cb))
                    .min(row[j] + 1)
                    .min(row[j + 1] + 1);
                prev = cur;
            }
        }
        row[b.len()]
    }
    let all: Vec<&str> = candidates.into_iter().collect();
    let best = all.iter().min_by_key(|c| distance(name, c));
    let list = all.join(", ");
    match best {
        Some(b) if distance(name, b) <= 2.max(name.len() / 3) => {
            format!("did you mean \"{b}\"? (known: {list})")
        }
        _ => format!("known: {list}"),
    }
}

fn lookup(
    ctx: &Ctx,
    at: usize,
    field: &str,
    kind: &str,
    name: &str,
    names: &[String],
) -> Result<usize, ModelError> {
    names.iter().position(|n| n == name).ok_or_else(|| {
        ctx.err(
            at,
            field,
            format!(
                "no {kind} named \"{name}\"; {}",
                did_you_mean(name, names.iter().map(String::as_str))
            ),
        )
    })
}

fn unique(
    ctx: &Ctx,
    at: usize,
    field: &str,
    name: &str,
    seen: &[String],
) -> Result<(), ModelError> {
    if seen.iter().any(|s| s == name) {
        return Err(ctx.err(at, field, format!("the name \"{name}\" is used twice")));
    }
    if name.is_empty() {
        return Err(ctx.err(at, field, "a name may not be empty"));
    }
    Ok(())
}

/// The table that `offset` lies in, as a field path: `segment[1]` for the
/// second `[[segment]]`, `problem` for `[problem]`, `` at the top.
fn table_path(text: &str, offset: usize) -> String {
    let upto = &text[..text[offset.min(text.len())..]
        .find('\n')
        .map_or(text.len(), |i| offset.min(text.len()) + i)];
    let headers: Vec<&str> = upto
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with('['))
        .collect();
    let Some(last) = headers.last() else {
        return String::new();
    };
    let name = |h: &str| h.trim_matches(|c| c == '[' || c == ']').trim().to_string();
    if last.starts_with("[[") {
        let index = headers.iter().filter(|h| **h == *last).count() - 1;
        format!("{}[{index}]", name(last))
    } else {
        name(last)
    }
}

/// The field and message of a TOML or serde error: unknown and missing
/// keys get their table's path and, for an unknown key, the closest known one.
fn describe_toml_error(text: &str, offset: usize, message: &str) -> (String, String) {
    let within = |key: &str| {
        let table = table_path(text, offset);
        if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        }
    };
    let quoted = |m: &str| -> Vec<String> {
        m.split('`')
            .enumerate()
            .filter(|(i, _)| i % 2 == 1)
            .map(|(_, s)| s.to_string())
            .collect()
    };
    if let Some(rest) = message.strip_prefix("unknown field ") {
        let names = quoted(rest);
        if let Some((key, known)) = names.split_first() {
            let hint = did_you_mean(key, known.iter().map(String::as_str));
            return (within(key), format!("unknown key \"{key}\"; {hint}"));
        }
    }
    if let Some(rest) = message.strip_prefix("missing field ") {
        if let Some(key) = quoted(rest).first() {
            let table = table_path(text, offset);
            let place = if table.is_empty() {
                "the file".to_string()
            } else {
                table
            };
            return (within(key), format!("{place} needs the key \"{key}\""));
        }
    }
    // A value of the wrong type: the key is the one its line assigns.
    if message.starts_with("invalid type")
        || message.starts_with("number too large")
        || message.starts_with("invalid value")
    {
        let start = text[..offset.min(text.len())]
            .rfind('\n')
            .map_or(0, |i| i + 1);
        let line = text[start..].lines().next().unwrap_or("");
        if let Some((key, _)) = line.split_once('=') {
            let key = key.trim();
            if !key.is_empty() && key.chars().all(|c| c.is_alphanumeric() || c == '_') {
                return (
                    within(key),
                    message
                        .trim()
                        .replace("i64", "an integer")
                        .replace("usize", "an integer"),
                );
            }
        }
    }
    // The TOML parser has no words for some inputs (a file that ends at
    // `upper = `): the position is all it gives.
    let message = match message.trim() {
        "" if offset >= text.trim_end().len() => {
            "the file ends where a value is expected".to_string()
        }
        "" => "invalid TOML here".to_string(),
        m => m.to_string(),
    };
    ("(syntax)".into(), message)
}

/// Reads and validates a model file.
pub fn load(path: &Path) -> Result<ModelFile, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|e| ModelError {
        file: path.to_path_buf(),
        line: 0,
        column: 0,
        field: "(file)".into(),
        message: format!("cannot read: {e}"),
    })?;
    parse(path, &text)
}

/// Parses and validates model-file text; `path` is used in messages.
pub fn parse(path: &Path, text: &str) -> Result<ModelFile, ModelError> {
    let ctx = Ctx { file: path, text };
    let spec: FileSpec = toml::from_str(text).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        let (field, message) = describe_toml_error(text, offset, e.message());
        let mut err = ctx.err(offset, field, message);
        if offset == 0 {
            err.line = 0;
            err.column = 0;
        }
        err
    })?;

    // Coordinates.
    let mut coordinates: Vec<String> = Vec::new();
    for (i, c) in spec.coordinate.iter().enumerate() {
        unique(
            &ctx,
            c.span().start,
            &format!("coordinate[{i}].name"),
            &c.get_ref().name,
            &coordinates,
        )?;
        coordinates.push(c.get_ref().name.clone());
    }
    if coordinates.is_empty() {
        return Err(ctx.err(0, "coordinate", "a model needs at least one [[coordinate]]"));
    }
    let nd = coordinates.len();

    // Segments and the angle map.
    let mut names: Vec<String> = Vec::new();
    let mut segments = Vec::new();
    let mut angle_map: Vec<f64> = Vec::new();
    let mut angle_offset = Vec::new();
    for (k, s) in spec.segment.iter().enumerate() {
        let at = s.span().start;
        let s = s.get_ref();
        let f = |name: &str| format!("segment[{k}].{name}");
        unique(&ctx, at, &f("name"), &s.name, &names)?;
        let length = ctx.num(at, &f("length"), &s.length)?;
        if length <= 0.0 {
            return Err(ctx.err(
                at,
                f("length"),
                format!("expected a length > 0 m, found {length}"),
            ));
        }
        let mass = ctx.num(at, &f("mass"), &s.mass)?;
        if mass < 0.0 {
            return Err(ctx.err(
                at,
                f("mass"),
                format!("expected a mass >= 0 kg, found {mass}"),
            ));
        }
        let com = ctx.pair(at, &f("com"), &s.com)?;
        let mut inertia = ctx.num(at, &f("inertia"), &s.inertia)?;
        match s.inertia_about.as_deref() {
            None | Some("com") => {}
            Some("proximal") => {
                // Parallel-axis theorem: I_com = I_proximal − m |com|².
                inertia -= mass * (com[0] * com[0] + com[1] * com[1]);
            }
            Some(other) => {
                return Err(ctx.err(
                    at,
                    f("inertia_about"),
                    format!("expected \"com\" or \"proximal\", found \"{other}\""),
                ))
            }
        }
        if inertia < 0.0 {
            return Err(ctx.err(
                at,
                f("inertia"),
                format!("the inertia about the centre of mass is {inertia} < 0 kg m²"),
            ));
        }
        let a = &s.angle;
        let j = lookup(
            &ctx,
            at,
            &f("angle.coordinate"),
            "coordinate",
            &a.coordinate,
            &coordinates,
        )?;
        let sign = match &a.sign {
            Some(n) => ctx.num(at, &f("angle.sign"), n)?,
            None => 1.0,
        };
        let mut row = vec![0.0; nd];
        let mut offset = match &a.offset {
            Some(n) => ctx.num(at, &f("angle.offset"), n)?,
            None => 0.0,
        };
        match a.relative_to.as_deref() {
            None | Some("ground") => {}
            Some(parent) => {
                let p = lookup(
                    &ctx,
                    at,
                    &f("angle.relative_to"),
                    "earlier segment",
                    parent,
                    &names,
                )?;
                row.copy_from_slice(&angle_map[p * nd..(p + 1) * nd]);
                offset += angle_offset[p];
            }
        }
        row[j] += sign;
        angle_map.extend_from_slice(&row);
        angle_offset.push(offset);
        names.push(s.name.clone());
        segments.push(Segment {
            name: s.name.clone(),
            length,
            mass,
            com,
            inertia,
        });
    }
    if segments.is_empty() {
        return Err(ctx.err(0, "segment", "a model needs at least one [[segment]]"));
    }

    let gravity = match &spec.gravity {
        Some([x, y]) => [ctx.num(0, "gravity", x)?, ctx.num(0, "gravity", y)?],
        None => [0.0, -9.81],
    };
    let base = match &spec.base {
        Some([x, y]) => [ctx.num(0, "base", x)?, ctx.num(0, "base", y)?],
        None => [0.0, 0.0],
    };

    // Points, point masses, point forces.
    let mut points: Vec<NamedPoint> = Vec::new();
    let mut point_names: Vec<String> = Vec::new();
    for (i, p) in spec.point.iter().enumerate() {
        let at = p.span().start;
        let p = p.get_ref();
        unique(&ctx, at, &format!("point[{i}].name"), &p.name, &point_names)?;
        let segment = lookup(
            &ctx,
            at,
            &format!("point[{i}].segment"),
            "segment",
            &p.segment,
            &names,
        )?;
        let local = ctx.pair(at, &format!("point[{i}].at"), &p.at)?;
        points.push(NamedPoint {
            name: p.name.clone(),
            at: Attachment { segment, local },
        });
        point_names.push(p.name.clone());
    }
    let mut point_masses = Vec::new();
    for (i, pm) in spec.point_mass.iter().enumerate() {
        let at = pm.span().start;
        let pm = pm.get_ref();
        let p = lookup(
            &ctx,
            at,
            &format!("point_mass[{i}].point"),
            "point",
            &pm.point,
            &point_names,
        )?;
        let mass = ctx.num(at, &format!("point_mass[{i}].mass"), &pm.mass)?;
        if mass < 0.0 {
            return Err(ctx.err(
                at,
                format!("point_mass[{i}].mass"),
                format!("expected a mass >= 0 kg, found {mass}"),
            ));
        }
        point_masses.push(PointMass {
            at: points[p].at.clone(),
            mass,
        });
    }
    let mut point_forces = Vec::new();
    for (i, pf) in spec.point_force.iter().enumerate() {
        let at = pf.span().start;
        let pf = pf.get_ref();
        let field = format!("point_force[{i}]");
        let p = lookup(
            &ctx,
            at,
            &format!("{field}.point"),
            "point",
            &pf.point,
            &point_names,
        )?;
        let force = [
            ctx.num(at, &field, &pf.force[0])?,
            ctx.num(at, &field, &pf.force[1])?,
        ];
        point_forces.push(PointForce {
            at: points[p].at.clone(),
            force,
        });
    }

    let chain = Chain {
        coordinates: coordinates.clone(),
        segments,
        angle_map,
        angle_offset,
        base,
        gravity,
        point_masses,
        point_forces,
        points,
    };

    let actuation = actuators(&ctx, &spec.actuator, &chain, &names)?;
    let point_names: Vec<String> = chain.points.iter().map(|p| p.name.clone()).collect();
    let mut problem = problem::problem(&ctx, &spec.problem, &coordinates)?;
    let pf = spec.problem.get_ref();
    problem.point_constraints =
        extras::point_constraints(&ctx, &pf.point_constraint, &point_names)?;
    problem.reaction_bounds = extras::reaction_bounds(&ctx, &pf.reaction_bound, &names)?;
    let outputs = extras::outputs(&ctx, &spec.output, &point_names, &names)?;
    Ok(ModelFile {
        path: path.to_path_buf(),
        name: spec.name.clone(),
        title: spec.title.clone().unwrap_or_else(|| spec.name.clone()),
        chain,
        actuation,
        problem,
        outputs,
    })
}

fn actuators(
    ctx: &Ctx,
    specs: &[Spanned<ActuatorSpec>],
    chain: &Chain,
    segments: &[String],
) -> Result<Actuation, ModelError> {
    let nd = chain.n_dof();
    let nc = specs.len();
    if nc == 0 {
        return Err(ctx.err(0, "actuator", "a model needs at least one [[actuator]]"));
    }
    let mut act = Actuation {
        names: Vec::new(),
        units: Vec::new(),
        matrix: vec![0.0; nd * nc],
        lower: Vec::new(),
        upper: Vec::new(),
        force_per_unit: Vec::new(),
    };
    for (k, s) in specs.iter().enumerate() {
        let at = s.span().start;
        let s = s.get_ref();
        let f = |name: &str| format!("actuator[{k}].{name}");
        unique(ctx, at, &f("name"), &s.name, &act.names)?;
        let mut gain = match &s.gain {
            Some(g) => ctx.num(at, &f("gain"), g)?,
            None => 1.0,
        };
        let unit = s.unit.clone().unwrap_or_else(|| "N m".into());
        // A muscle: the control is a tension, its moment is arm × PCSA × tension.
        let force_per_unit = match &s.pcsa {
            None => None,
            Some(p) => {
                let area = ctx.num(at, &f("pcsa"), p)?;
                if area <= 0.0 {
                    return Err(ctx.err(
                        at,
                        f("pcsa"),
                        format!("expected a cross-sectional area > 0 m², found {area}"),
                    ));
                }
                let pascal = match unit.as_str() {
                    "Pa" => 1.0,
                    "kPa" => 1e3,
                    "MPa" => 1e6,
                    other => {
                        return Err(ctx.err(
                            at,
                            f("unit"),
                            format!(
                                "a muscle's tension unit must be Pa, kPa or MPa, found \"{other}\""
                            ),
                        ))
                    }
                };
                gain *= area * pascal;
                Some(area * pascal)
            }
        };
        let mut column = vec![0.0; nd];
        // A moment on the relative angle of the joint at the proximal end of
        // segment j: φ = θ_j − θ_{j−1} (θ_j alone for the ground pin), so its
        // generalised force is (∂φ/∂q)ᵀ = A_j − A_{j−1}.
        let mut joint_moment = |j: usize, w: f64| {
            for (i, col) in column.iter_mut().enumerate() {
                let parent = if j == 0 {
                    0.0
                } else {
                    chain.angle_map[(j - 1) * nd + i]
                };
                *col += w * (chain.angle_map[j * nd + i] - parent);
            }
        };
        if let Some(joint) = &s.joint {
            let j = lookup(ctx, at, &f("joint"), "segment (joint)", joint, segments)?;
            joint_moment(j, 1.0);
        }
        for (name, w) in &s.joints {
            let j = lookup(ctx, at, &f("joints"), "segment (joint)", name, segments)?;
            joint_moment(j, ctx.num(at, &f("joints"), w)?);
        }
        for (name, w) in &s.coordinates {
            let i = lookup(
                ctx,
                at,
                &f("coordinates"),
                "coordinate",
                name,
                &chain.coordinates,
            )?;
            column[i] += ctx.num(at, &f("coordinates"), w)?;
        }
        if column.iter().all(|c| *c == 0.0) {
            return Err(ctx.err(
                at,
                f("joint"),
                "the actuator acts on nothing: give joint, joints or coordinates",
            ));
        }
        for (i, col) in column.iter().enumerate() {
            act.matrix[i * nc + k] = gain * col;
        }
        let lower = match &s.lower {
            Some(n) => ctx.num(at, &f("lower"), n)?,
            None => f64::NEG_INFINITY,
        };
        let upper = match &s.upper {
            Some(n) => ctx.num(at, &f("upper"), n)?,
            None => f64::INFINITY,
        };
        if lower > upper {
            return Err(ctx.err(
                at,
                f("lower"),
                format!("lower bound {lower} exceeds upper bound {upper}"),
            ));
        }
        act.names.push(s.name.clone());
        act.units.push(unit);
        act.force_per_unit.push(force_per_unit);
        act.lower.push(lower);
        act.upper.push(upper);
    }
    Ok(act)
}

impl Num {
    fn as_text(&self) -> String {
        match self {
            Num::Float(x) => format!("{x}"),
            Num::Int(i) => format!("{i}"),
            Num::Text(t) => t.clone(),
        }
    }
}
