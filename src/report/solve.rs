//! The report of one solve: the movement, the coordinates and controls, the
//! model's own outputs, the cost terms and the solver's statistics.

use super::{degrees, table};
use crate::model::ModelDynamics;
use crate::run::{Run, Solved};
use mechanics::file::Output;
use mechanics::ModelFile;
use report::html::{Block, Cell, Mark, Page, Section};
use report::plot::{Plot, Series};
use report::stick::{Movement, Pose};
use report::ticks::number;
use tfe::Transcription;

/// Most samples drawn per curve.
const MAX_SAMPLES: usize = 2048;
/// Frames of the animation.
const FRAMES: usize = 201;
/// Most poses in the still.
const MAX_STILL_POSES: usize = 33;

/// Sample times: every interval at `per` evenly spaced points, both ends
/// included, so the accelerations' jumps at the stations show; uniform
/// times beyond [`MAX_SAMPLES`] intervals. Each time comes with the side of
/// a station it belongs to (`-1` left, `+1` right, `0` inside).
fn sample_times(duration: f64, nt: usize) -> Vec<(f64, i8)> {
    if nt > MAX_SAMPLES {
        return (0..=MAX_SAMPLES)
            .map(|i| (duration * i as f64 / MAX_SAMPLES as f64, 0))
            .collect();
    }
    let per = (256 / nt).clamp(1, 8);
    let h = duration / nt as f64;
    let mut out = Vec::with_capacity(nt * (per + 1));
    for j in 0..nt {
        for k in 0..=per {
            let side = match k {
                0 => 1,
                k if k == per => -1,
                _ => 0,
            };
            out.push(((j as f64 + k as f64 / per as f64) * h, side));
        }
    }
    out
}

/// q, q̇, q̈ at the sample times; a time on a station is taken from the side
/// it belongs to.
fn sampled(p: &Transcription<ModelDynamics>, z: &[f64]) -> (Vec<f64>, Vec<[Vec<f64>; 3]>) {
    let g = *p.grid();
    let eps = 1e-9 * g.h();
    let times = sample_times(g.duration, g.nt);
    let states = times
        .iter()
        .map(|&(t, side)| {
            let at = (t + eps * side as f64).clamp(0.0, g.duration);
            let (q, v, a) = p.state_at(z, at);
            [q, v, a]
        })
        .collect();
    (times.into_iter().map(|(t, _)| t).collect(), states)
}

/// The pose of the chain at coordinates `q`.
fn pose(model: &ModelFile, focus: &[Focus], q: &[f64]) -> Pose {
    let chain = &model.chain;
    let zeros = vec![0.0; q.len()];
    let (com, _) = chain.center_of_mass(q, &zeros);
    Pose {
        chain: chain.joint_positions(q),
        points: focus
            .iter()
            .map(|f| match f {
                Focus::Point(k) => chain.point_state(*k, q, &zeros).0,
                Focus::Com => com,
            })
            .collect(),
        com: Some(com),
    }
}

/// A point the model's outputs are about.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Focus {
    Point(usize),
    Com,
}

fn focus(model: &ModelFile) -> Vec<Focus> {
    let mut out = Vec::new();
    for o in &model.outputs {
        match o {
            Output::PointPath { point } => out.push(Focus::Point(*point)),
            Output::Liftoff => out.push(Focus::Com),
            Output::Reaction { .. } => {}
        }
    }
    out
}

fn focus_name(model: &ModelFile, f: Focus) -> String {
    match f {
        Focus::Point(k) => model.chain.points[k].name.clone(),
        Focus::Com => "centre of mass".into(),
    }
}

/// The ground, where the chain stands on it: gravity pulls and the base is
/// the lowest joint of the first pose (to 1 cm).
fn ground(model: &ModelFile, first: &Pose) -> Option<f64> {
    let base = *first.chain.first()?;
    let falls = model.chain.gravity[1] < 0.0;
    (falls && first.chain.iter().all(|p| p[1] >= base[1] - 0.01)).then_some(base[1])
}

/// The movement sampled at `times` (s).
fn movement(
    model: &ModelFile,
    p: &Transcription<ModelDynamics>,
    z: &[f64],
    times: &[f64],
    title: String,
) -> Movement {
    let focus = focus(model);
    let poses: Vec<Pose> = times
        .iter()
        .map(|&t| pose(model, &focus, &p.state_at(z, t).0))
        .collect();
    let ground = poses.first().and_then(|f| ground(model, f));
    Movement {
        title,
        time: times.to_vec(),
        poses,
        point_names: focus.iter().map(|&f| focus_name(model, f)).collect(),
        ground,
    }
}

fn per_coordinate(
    model: &ModelFile,
    t: &[f64],
    states: &[[Vec<f64>; 3]],
    which: usize,
) -> Vec<Series> {
    model
        .chain
        .coordinates
        .iter()
        .enumerate()
        .map(|(i, name)| {
            Series::new(
                name.clone(),
                t.to_vec(),
                states.iter().map(|s| degrees(s[which][i])).collect(),
            )
        })
        .collect()
}

fn statistics(run: &Run, versions: &str) -> Block {
    let mut rows: Vec<Vec<Cell>> = vec![
        vec!["status".into(), {
            let c = Cell::new(format!("{} ({})", run.status, run.raw_status));
            c.mark(if run.succeeded() {
                Mark::Good
            } else {
                Mark::Bad
            })
        }],
        vec!["iterations".into(), run.iterations.to_string().into()],
        vec!["objective".into(), format!("{:.8e}", run.objective).into()],
        vec![
            "max constraint violation".into(),
            format!("{:.2e}", run.max_violation).into(),
        ],
        vec!["wall time (s)".into(), format!("{:.4}", run.wall_s).into()],
        vec![
            "in our callbacks (s)".into(),
            format!("{:.4}", run.callback_s).into(),
        ],
        vec![
            "building the problem (s)".into(),
            format!("{:.4}", run.build_s).into(),
        ],
        vec![
            "N_t, N_k, T (s)".into(),
            format!("{}, {}, {}", run.nt, run.nk, run.T).into(),
        ],
        vec![
            "variables, constraints".into(),
            format!("{}, {}", run.n_vars, run.n_constraints).into(),
        ],
        vec![
            "Jacobian, Hessian non-zeros".into(),
            format!("{}, {}", run.jac_nnz, run.hess_nnz).into(),
        ],
        vec!["libraries".into(), versions.into()],
    ];
    if let Some(l) = run.linear_s {
        rows.insert(
            6,
            vec!["in factorisations (s)".into(), format!("{l:.4}").into()],
        );
    }
    if let Some(m) = run.peak_rss_mib {
        rows.push(vec!["peak memory (MiB)".into(), format!("{m:.1}").into()]);
    }
    table(&["", ""], rows)
}

fn cost_terms(run: &Run) -> Block {
    let c = &run.costs;
    let minimised = format!("Pi_{}", run.criterion);
    let rows = [
        ("Pi_cc", c.cc, "½∫Σc² dt"),
        ("Pi_ct", c.ct, "½∫Σċ² dt"),
        ("Pi_qj", c.qj, "½∫Σq⃛² dt"),
        ("Pi_qa", c.qa, "½∫Σq̈² dt"),
        ("Pi_qv", c.qv, "½∫Σq̇² dt"),
    ]
    .into_iter()
    .map(|(name, v, what)| {
        let cell = Cell::new(format!("{v:.6e}"));
        vec![
            Cell::new(name),
            Cell::new(what),
            if name == minimised {
                cell.mark(Mark::Best)
            } else {
                cell
            },
        ]
    })
    .chain(std::iter::once(vec![
        "||c||_T".into(),
        "√(2 Π_cc / T)".into(),
        format!("{:.6}", run.force_norm).into(),
    ]))
    .collect();
    table(&["term", "integral", "value"], rows)
}

/// The report of one solve.
pub fn solve_page(model: &ModelFile, solved: &Solved, versions: &str) -> Page {
    let run = &solved.run;
    let p = &solved.problem;
    let z = &solved.solution.x;
    let g = *p.grid();
    let mut page = Page::new(format!(
        "{}{} — α_{} — {}",
        run.model,
        run.variant
            .as_ref()
            .map(|v| format!(" ({v})"))
            .unwrap_or_default(),
        run.criterion,
        run.backend
    ));
    page.facts = vec![
        (
            "status".into(),
            format!("{} — {}", run.status, run.status_message),
        ),
        ("objective".into(), format!("{:.8e}", run.objective)),
        (
            "grid".into(),
            format!("T = {} s, N_t = {}, N_k = {}", run.T, run.nt, run.nk),
        ),
    ];

    // Warnings first: a user must not miss them.
    if !run.warnings.is_empty() || !run.succeeded() {
        let mut s = Section::new("warnings");
        if !run.succeeded() {
            s.push(Block::Warning(format!(
                "the solve did not converge ({}): the pictures show the last iterate",
                run.status
            )));
        }
        for d in &run.diagnostics {
            s.push(Block::Warning(d.clone()));
        }
        for w in &run.warnings {
            s.push(Block::Warning(w.clone()));
        }
        page.sections.push(s);
    }

    // The movement.
    let frames: Vec<f64> = (0..FRAMES)
        .map(|i| g.duration * i as f64 / (FRAMES - 1) as f64)
        .collect();
    let animation = movement(
        model,
        p,
        z,
        &frames,
        format!("{} — the movement", run.model),
    );
    let every = 2 * g.nt.div_ceil(2 * (MAX_STILL_POSES - 1)).max(1);
    // Every `every`-th station, and the last one always.
    let mut shown: Vec<usize> = (0..=g.nt).step_by(every).collect();
    if shown.last() != Some(&g.nt) {
        shown.push(g.nt);
    }
    let stations: Vec<f64> = shown.iter().map(|&j| g.station_time(j)).collect();
    let still = movement(
        model,
        p,
        z,
        &stations,
        format!("{} — movement pattern", run.model),
    );
    let mut s = Section::new("movement");
    s.push(Block::Figures(vec![
        animation.animation(520.0),
        still.still(1, 520.0),
    ]));
    s.push(Block::Text(format!(
        "Left: the stick figure at {FRAMES} instants; play it, or drag the slider. Right: the figure at {} of the {} stations (t = {}), light to dark in time{}.",
        shown.len(),
        g.nt + 1,
        if stations.len() > 4 {
            format!(
                "{}, {}, …, {} s",
                report::ticks::number(stations[0]),
                report::ticks::number(stations[1]),
                report::ticks::number(stations[stations.len() - 1])
            )
        } else {
            let t: Vec<String> = stations.iter().map(|&t| report::ticks::number(t)).collect();
            format!("{} s", t.join(", "))
        },
        if animation.point_names.is_empty() {
            String::new()
        } else {
            format!(", with the path of the {}", animation.point_names.join(" and the "))
        }
    )));
    page.sections.push(s);

    // Coordinates and controls against time.
    let (t, states) = sampled(p, z);
    let mut s = Section::new("coordinates and controls");
    let mut figures = vec![
        Plot::lines(
            "coordinates",
            "t [s]",
            "q [deg]",
            per_coordinate(model, &t, &states, 0),
        )
        .svg(),
        Plot::lines(
            "velocities",
            "t [s]",
            "q̇ [deg/s]",
            per_coordinate(model, &t, &states, 1),
        )
        .svg(),
        Plot::lines(
            "accelerations (they jump at the stations)",
            "t [s]",
            "q̈ [deg/s²]",
            per_coordinate(model, &t, &states, 2),
        )
        .svg(),
    ];
    let act = &model.actuation;
    let control_t: Vec<f64> = (0..g.nk).map(|k| g.control_time(k)).collect();
    let controls: Vec<Series> = act
        .names
        .iter()
        .enumerate()
        .map(|(c, name)| {
            Series::new(
                name.clone(),
                control_t.clone(),
                (0..g.nk).map(|k| z[g.c(k, c)]).collect(),
            )
            .with_markers()
        })
        .collect();
    let unit = act.units.first().cloned().unwrap_or_default();
    figures.push(Plot::lines("controls", "t [s]", format!("c [{unit}]"), controls).svg());
    s.push(Block::Figures(figures));
    page.sections.push(s);

    // The model's own outputs.
    let mut s = Section::new("the model's outputs");
    let mut figures = Vec::new();
    let series = &solved.series;
    if !series.muscle_forces.is_empty() {
        // In the file's order, the controls' colours.
        let forces: Vec<Series> = act
            .names
            .iter()
            .filter_map(|name| {
                let f = series.muscle_forces.get(name)?;
                Some(Series::new(name.clone(), control_t.clone(), f.clone()))
            })
            .collect();
        let total: Vec<f64> = (0..g.nk)
            .map(|k| forces.iter().map(|s| s.y[k].max(0.0)).sum())
            .collect();
        let shares: Vec<Series> = forces
            .iter()
            .map(|s| {
                let y =
                    s.y.iter()
                        .zip(&total)
                        .map(|(f, t)| {
                            if *t > 0.0 {
                                100.0 * f.max(0.0) / t
                            } else {
                                0.0
                            }
                        })
                        .collect();
                Series::new(s.label.clone(), s.x.clone(), y)
            })
            .collect();
        figures.push(Plot::stacked("muscle forces", "t [s]", "F [N]", forces).svg());
        figures.push(
            Plot::stacked(
                "share of the total muscle force",
                "t [s]",
                "share [%]",
                shares,
            )
            .svg(),
        );
    }
    let focus = focus(model);
    if !focus.is_empty() {
        let station_t: Vec<f64> = (0..=g.nt).map(|j| g.station_time(j)).collect();
        let mut paths = Vec::new();
        let mut speeds = Vec::new();
        let mut vertical = Vec::new();
        for (k, &f) in focus.iter().enumerate() {
            let name = focus_name(model, f);
            let ps = match f {
                Focus::Point(k) => series.points.get(&model.chain.points[k].name),
                Focus::Com => Some(&series.com),
            };
            let Some(ps) = ps else { continue };
            // The colours of the paths in the stick figures.
            paths.push(Series::new(name.clone(), ps.x.clone(), ps.y.clone()).coloured(k + 1));
            speeds.push(
                Series::new(name.clone(), station_t.clone(), ps.speed.clone()).coloured(k + 1),
            );
            if f == Focus::Com {
                vertical.push(Series::new(
                    "ẏ of the centre of mass",
                    station_t.clone(),
                    ps.vy.clone(),
                ));
            }
        }
        let names: Vec<String> = paths.iter().map(|s| s.label.clone()).collect();
        figures.push(
            Plot::path(
                format!("path of the {}", names.join(", ")),
                "x [m]",
                "y [m]",
                paths,
            )
            .svg(),
        );
        figures.push(Plot::lines("speed", "t [s]", "|v| [m/s]", speeds).svg());
        if !vertical.is_empty() {
            let vy = run
                .outputs
                .get("liftoff_com_vy")
                .copied()
                .unwrap_or(f64::NAN);
            figures.push(
                Plot::lines(
                    format!(
                        "vertical velocity of the centre of mass (lift-off {} m/s)",
                        number(vy)
                    ),
                    "t [s]",
                    "ẏ [m/s]",
                    vertical,
                )
                .svg(),
            );
        }
    }
    for (name, r) in &series.reactions {
        figures.push(
            Plot::lines(
                format!("reaction at the {name}"),
                "t [s]",
                "F [N]",
                vec![
                    Series::new("x", r.time.clone(), r.x.clone()),
                    Series::new("y", r.time.clone(), r.y.clone()),
                ],
            )
            .svg(),
        );
    }
    if !figures.is_empty() {
        s.push(Block::Figures(figures));
    }
    if !run.outputs.is_empty() {
        s.push(table(
            &["output", "value"],
            run.outputs
                .iter()
                .map(|(k, v)| vec![Cell::new(k.clone()), Cell::new(number(*v))])
                .collect(),
        ));
    }
    page.sections.push(s);

    let mut s = Section::new("cost terms");
    s.push(cost_terms(run));
    page.sections.push(s);
    let mut s = Section::new("solver statistics");
    s.push(statistics(run, versions));
    page.sections.push(s);
    page
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_cover_every_interval_from_both_sides() {
        let s = sample_times(1.0, 4);
        assert_eq!(s.len(), 4 * 9); // 8 per interval, both ends
        assert_eq!(s[0], (0.0, 1));
        assert_eq!(s[8], (0.25, -1));
        assert_eq!(s[9], (0.25, 1));
        assert!((s.last().unwrap().0 - 1.0).abs() < 1e-15);
        let big = sample_times(2.0, 10_000);
        assert_eq!(big.len(), MAX_SAMPLES + 1);
        assert_eq!(big.last().unwrap().0, 2.0);
    }
}
