//! What a solution means in model terms: the model's scalar outputs (peak
//! torques, muscle forces and shares, point paths, lift-off, reactions,
//! point-constraint excursions), time series for the solution file, and
//! warnings about inconsistent data or degenerate optima.

use crate::model::{start_state, ModelDynamics};
use mechanics::file::{Output, ProblemSpec};
use mechanics::ModelFile;
use serde::Serialize;
use std::collections::BTreeMap;
use tfe::{Criterion, Kind, Transcription};

/// Position and velocity of a point at every station.
#[derive(Debug, Clone, Default, Serialize)]
pub struct PointSeries {
    /// x (m).
    pub x: Vec<f64>,
    /// y (m).
    pub y: Vec<f64>,
    /// ẋ (m/s).
    pub vx: Vec<f64>,
    /// ẏ (m/s).
    pub vy: Vec<f64>,
    /// Tangential speed |v| (m/s).
    pub speed: Vec<f64>,
}

impl PointSeries {
    fn push(&mut self, p: [f64; 2], v: [f64; 2]) {
        self.x.push(p[0]);
        self.y.push(p[1]);
        self.vx.push(v[0]);
        self.vy.push(v[1]);
        self.speed.push(v[0].hypot(v[1]));
    }
}

/// A reaction force sampled at the collocation points.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ReactionSeries {
    /// Times of the collocation points (s).
    pub time: Vec<f64>,
    /// x component (N).
    pub x: Vec<f64>,
    /// y component (N).
    pub y: Vec<f64>,
}

/// Time series for the solution file.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Series {
    /// Absolute segment angles θ (rad) per station, segments in file order.
    pub segment_angles: Vec<Vec<f64>>,
    /// Relative joint angles φ_k = θ_k − θ_{k−1} (rad) per station.
    pub joint_angles: Vec<Vec<f64>>,
    /// Every named point, per station.
    pub points: BTreeMap<String, PointSeries>,
    /// The whole-body centre of mass, per station.
    pub com: PointSeries,
    /// Reactions asked for by the model's outputs.
    pub reactions: BTreeMap<String, ReactionSeries>,
    /// Muscle forces (N) per control station, for actuators with a PCSA.
    pub muscle_forces: BTreeMap<String, Vec<f64>>,
    /// Each muscle's moment at each coordinate (N m) per control station:
    /// `muscle_moments[coordinate][muscle]`.
    pub muscle_moments: BTreeMap<String, BTreeMap<String, Vec<f64>>>,
}

/// Scalar outputs, warnings and series of one solution.
#[derive(Debug, Clone, Default)]
pub struct Derived {
    /// Named scalar results (the bench's `outputs`).
    pub outputs: BTreeMap<String, f64>,
    /// Findings a user must see.
    pub warnings: Vec<String>,
    /// Time series.
    pub series: Series,
}

/// Warnings about the problem data, before solving: each of
/// [`start_inconsistencies`], as a warning.
pub fn data_warnings(model: &ModelFile, spec: &ProblemSpec, nt: usize) -> Vec<String> {
    start_inconsistencies(model, spec, nt)
        .into_iter()
        .map(|w| format!("inconsistent data: {w}"))
        .collect()
}

/// Point constraints held over several stations from t = 0 while the
/// prescribed start state moves their point: what each one asks.
pub fn start_inconsistencies(model: &ModelFile, spec: &ProblemSpec, nt: usize) -> Vec<String> {
    let chain = &model.chain;
    let mut out = Vec::new();
    let Some((q0, v0)) = start_state(spec, chain.n_dof()) else {
        return out;
    };
    for pc in &spec.point_constraints {
        let stations = pc.at.stations(nt);
        if !stations.contains(&0) || stations.len() < 2 {
            continue;
        }
        let last = stations.iter().copied().max().unwrap_or(0);
        let held_for = spec.duration * last as f64 / nt as f64;
        let (_, v) = chain.point_state(pc.point, &q0, &v0);
        let speed: f64 = pc
            .components
            .iter()
            .map(|&c| v[c] * v[c])
            .sum::<f64>()
            .sqrt();
        let half_band = pc
            .lower
            .iter()
            .zip(&pc.upper)
            .map(|(l, u)| 0.5 * (u - l))
            .fold(0.0, f64::max);
        if speed * held_for > 10.0 * half_band.max(1e-12) {
            let point = &chain.points[pc.point].name;
            out.push(format!(
                "the prescribed start state moves the {point} at ({:.4}, {:.4}) m/s, but \"{}\" holds it within ±{half_band:.1e} m for {held_for:.4} s (stations {:?}): it must stop within the first interval, so cost and iterations grow as N_t grows",
                v[0], v[1], pc.name, stations
            ));
        }
    }
    out
}

fn peak_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

/// Gauss–Legendre points and weights on [0, 1], 5 points.
fn gauss5() -> [(f64, f64); 5] {
    let a = (5.0 - 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let b = (5.0 + 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let wa = (322.0 + 13.0 * 70f64.sqrt()) / 900.0;
    let wb = (322.0 - 13.0 * 70f64.sqrt()) / 900.0;
    [(0.0, 128.0 / 225.0), (a, wa), (-a, wa), (b, wb), (-b, wb)]
        .map(|(x, w)| (0.5 + 0.5 * x, 0.5 * w))
}

/// Everything derived from the solution `z` of `problem` (posed from `spec`).
pub fn derive(
    model: &ModelFile,
    spec: &ProblemSpec,
    problem: &Transcription<ModelDynamics>,
    z: &[f64],
    criterion: Criterion,
) -> Derived {
    let chain = &model.chain;
    let act = &model.actuation;
    let g = *problem.grid();
    let mut d = Derived::default();

    // Stations: angles, points, centre of mass.
    for j in 0..=g.nt {
        let q: Vec<f64> = (0..g.nd).map(|i| z[g.q(j, i, Kind::Value)]).collect();
        let v: Vec<f64> = (0..g.nd).map(|i| z[g.q(j, i, Kind::Rate)]).collect();
        d.series.segment_angles.push(chain.segment_angles(&q));
        d.series.joint_angles.push(chain.joint_angles(&q));
        for (k, p) in chain.points.iter().enumerate() {
            let (pos, vel) = chain.point_state(k, &q, &v);
            d.series
                .points
                .entry(p.name.clone())
                .or_default()
                .push(pos, vel);
        }
        let (c, cv) = chain.center_of_mass(&q, &v);
        d.series.com.push(c, cv);
    }

    // A joint that turns through a whole revolution (judged at the
    // stations): no body moves so, but where no bound holds its angle an
    // optimum may: weightlifting's α_cc turns the upper arm relative to the
    // body from 3.49 to 44.08 rad on the SQP's optimum, the forearm
    // relative to the upper arm from −32.13 to 7.37 rad on Ipopt's (`bench
    // --backend ipopt,sqp --model weightlifting --option
    // ipopt:bound_relax_factor=0`).
    for (k, seg) in chain.segments.iter().enumerate() {
        let (lo, hi) = d
            .series
            .joint_angles
            .iter()
            .map(|a| a[k])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
                (lo.min(a), hi.max(a))
            });
        if hi - lo >= std::f64::consts::TAU {
            let angle = match k {
                0 => format!("the {}'s angle", seg.name),
                _ => format!(
                    "the {}'s angle relative to the {}",
                    seg.name,
                    chain.segments[k - 1].name
                ),
            };
            d.warnings.push(format!(
                "{angle} turns through {:.1} revolutions ({lo:.2} to {hi:.2} rad): no body moves so; a restriction on it ([[problem.restriction]]) rules such optima out",
                (hi - lo) / std::f64::consts::TAU
            ));
        }
    }

    // Actuators: peak torques, muscle forces, moments and shares.
    let control = |k: usize, c: usize| z[g.c(k, c)];
    for (c, name) in act.names.iter().enumerate() {
        match act.force_per_unit[c] {
            None => {
                let joint = name.strip_suffix("_torque").unwrap_or(name);
                d.outputs.insert(
                    format!("peak_torque_{joint}"),
                    peak_abs((0..g.nk).map(|k| control(k, c))),
                );
            }
            Some(fpu) => {
                let forces: Vec<f64> = (0..g.nk).map(|k| fpu * control(k, c)).collect();
                d.outputs.insert(
                    format!("peak_muscle_force_{name}"),
                    peak_abs(forces.iter().copied()),
                );
                d.series.muscle_forces.insert(name.clone(), forces);
            }
        }
    }
    if act.force_per_unit.iter().any(Option::is_some) {
        // Share of each muscle in the absolute moment impulse ∫|E_im c_m| dt at each coordinate
        // (controls are linear between stations; |·| is integrated by the trapezoidal rule on the stations).
        for (i, coord) in chain.coordinates.iter().enumerate() {
            let mut impulses = Vec::new();
            let mut moments = BTreeMap::new();
            for (m, name) in act.names.iter().enumerate() {
                let e = act.entry(i, m);
                let series: Vec<f64> = (0..g.nk).map(|k| e * control(k, m)).collect();
                let impulse: f64 = series
                    .windows(2)
                    .map(|w| 0.5 * (w[0].abs() + w[1].abs()) * g.hc())
                    .sum();
                impulses.push((name.clone(), impulse));
                moments.insert(name.clone(), series);
            }
            let total: f64 = impulses.iter().map(|(_, x)| x).sum();
            if total > 0.0 {
                for (m, (name, x)) in impulses.iter().enumerate() {
                    if act.entry(i, m) != 0.0 {
                        d.outputs
                            .insert(format!("moment_share_{coord}_{name}"), x / total);
                    }
                }
            }
            d.series.muscle_moments.insert(coord.clone(), moments);
        }
    }

    // Model-specific outputs.
    for out in &model.outputs {
        match out {
            Output::PointPath { point } => {
                let name = &chain.points[*point].name;
                let (mut length, mut peak) = (0.0, 0.0f64);
                for j in 0..g.nt {
                    for (xi, w) in gauss5() {
                        let (q, v, _) = problem.state_at(z, (j as f64 + xi) * g.h());
                        let (_, vel) = chain.point_state(*point, &q, &v);
                        length += w * g.h() * vel[0].hypot(vel[1]);
                    }
                    for s in 0..=16 {
                        let (q, v, _) = problem.state_at(z, (j as f64 + s as f64 / 16.0) * g.h());
                        let (_, vel) = chain.point_state(*point, &q, &v);
                        peak = peak.max(vel[0].hypot(vel[1]));
                    }
                }
                d.outputs.insert(format!("{name}_path_length"), length);
                d.outputs.insert(format!("{name}_peak_speed"), peak);
            }
            Output::Liftoff => {
                let vy = *d.series.com.vy.last().unwrap_or(&0.0);
                let gravity = chain.gravity[0].hypot(chain.gravity[1]);
                d.outputs.insert("liftoff_com_vy".into(), vy);
                d.outputs.insert(
                    "jump_height".into(),
                    if vy > 0.0 && gravity > 0.0 {
                        vy * vy / (2.0 * gravity)
                    } else {
                        0.0
                    },
                );
            }
            Output::Reaction { segment, name } => {
                let mut r = ReactionSeries::default();
                for t in problem.collocation_times() {
                    let (q, v, a) = problem.state_at(z, t);
                    let f = chain.joint_reaction(*segment, &q, &v, &a);
                    r.time.push(t);
                    r.x.push(f[0]);
                    r.y.push(f[1]);
                }
                let (imin, ymin) =
                    r.y.iter()
                        .enumerate()
                        .fold(
                            (0, f64::INFINITY),
                            |b, (i, &y)| if y < b.1 { (i, y) } else { b },
                        );
                let ymax = r.y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                d.outputs.insert(format!("{name}_reaction_y_min"), ymin);
                d.outputs.insert(format!("{name}_reaction_y_max"), ymax);
                if ymin < -1e-6 {
                    d.warnings.push(format!(
                        "the ground must pull: the vertical reaction at the {name} reaches {ymin:.1} N at t = {:.4} s (a reaction bound with lower = 0 keeps it compressive)",
                        r.time[imin]
                    ));
                }
                d.series.reactions.insert(name.clone(), r);
            }
        }
    }

    // Point constraints: the largest excursion from the start position at the constrained stations.
    if let Some((q0, v0)) = start_state(spec, g.nd) {
        for pc in spec.point_constraints.iter().filter(|p| p.about_start) {
            let (p0, _) = chain.point_state(pc.point, &q0, &v0);
            let name = &chain.points[pc.point].name;
            let mut worst = 0.0f64;
            for j in pc.at.stations(g.nt) {
                let q: Vec<f64> = (0..g.nd).map(|i| z[g.q(j, i, Kind::Value)]).collect();
                let (p, _) = chain.point_state(pc.point, &q, &v0);
                for &c in &pc.components {
                    worst = worst.max((p[c] - p0[c]).abs());
                }
            }
            d.outputs.insert(format!("{name}_excursion_max"), worst);
        }
    }

    // A degenerate optimum: Π_ct = 0 by constant controls.
    if criterion == Criterion::Ct {
        let mut spread = 0.0f64;
        let mut scale = 1.0f64;
        for c in 0..g.nc {
            let (lo, hi) = (0..g.nk)
                .map(|k| control(k, c))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                });
            spread = spread.max(hi - lo);
            scale = scale.max(lo.abs()).max(hi.abs());
        }
        if spread <= 1e-6 * scale {
            let c: Vec<String> = (0..g.nc).map(|c| format!("{:.4}", control(0, c))).collect();
            let vt: Vec<String> = (0..g.nd)
                .map(|i| format!("{:.4}", z[g.q(g.nt, i, Kind::Rate)]))
                .collect();
            d.warnings.push(format!(
                "degenerate optimum: Π_ct = 0, met exactly by constant controls ({}); with the final velocities free this is the minimum, and the final velocities it implies are ({}) rad/s",
                c.join(", "),
                vt.join(", ")
            ));
        }
    }
    d
}
