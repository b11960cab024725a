//! Pages that overlay several solutions: a comparison of criteria or
//! backends (the thesis' Figs. 4.1–4.3 overlay three criteria) and a sweep.

use super::{degrees, hermite_samples, table};
use crate::compare::{Comparison, Tolerances};
use crate::run::Run;
use mechanics::ModelFile;
use report::html::{Block, Cell, Mark, Page, Section};
use report::plot::{Plot, Series};
use report::ticks::number;

/// Interpolation points per interval in overlaid curves.
const PER_INTERVAL: usize = 6;

fn names(model: Option<&ModelFile>, run: &Run) -> (Vec<String>, Vec<String>, String) {
    match model {
        Some(m) => (
            m.chain.coordinates.clone(),
            m.actuation.names.clone(),
            m.actuation.units.first().cloned().unwrap_or_default(),
        ),
        None => {
            let nd = run.Q.len() / (2 * (run.nt + 1)).max(1);
            let nc = run.C.len() / run.nk.max(1);
            (
                (1..=nd).map(|i| format!("q{i}")).collect(),
                (1..=nc).map(|i| format!("c{i}")).collect(),
                String::new(),
            )
        }
    }
}

fn run_label(r: &Run, by_criterion: bool, by_backend: bool) -> String {
    match (by_criterion, by_backend) {
        (true, true) => format!("α_{} {}", r.criterion, r.backend),
        (true, false) => format!("α_{}", r.criterion),
        _ => r.backend.clone(),
    }
}

fn costs_row(r: &Run) -> [f64; 7] {
    let c = &r.costs;
    [c.cc, c.ct, c.qj, c.qa, c.qv, r.force_norm, r.objective]
}

/// Overlaid coordinates and controls of runs of one model on one grid.
fn overlay_section(model: Option<&ModelFile>, group: &[&Run]) -> Section {
    let first = group[0];
    let variant = first
        .variant
        .as_deref()
        .map(|v| format!(" ({v})"))
        .unwrap_or_default();
    let mut s = Section::new(format!(
        "{}{variant}: N_t = {}, N_k = {}, T = {} s",
        first.model, first.nt, first.nk, first.T
    ));
    let by_criterion = group.iter().any(|r| r.criterion != first.criterion);
    let by_backend = group.iter().any(|r| r.backend != first.backend);
    // One colour per criterion (per backend when the criterion is one), dashes for later backends.
    let mut kinds: Vec<&str> = Vec::new();
    for r in group {
        let k = if by_criterion {
            &r.criterion
        } else {
            &r.backend
        };
        if !kinds.contains(&k.as_str()) {
            kinds.push(k);
        }
    }
    let style = |r: &Run, s: Series| {
        let k = if by_criterion {
            &r.criterion
        } else {
            &r.backend
        };
        let s = s.coloured(kinds.iter().position(|x| x == k).unwrap_or(0));
        if by_backend && r.backend != first.backend {
            s.dashed()
        } else {
            s
        }
    };
    let (coords, controls, unit) = names(model, first);

    // The thesis' table: every cost term of every solution, the smallest
    // among the converged ones marked (with those within 1e-6 of it).
    let rows: Vec<[f64; 7]> = group.iter().map(|r| costs_row(r)).collect();
    let best: Vec<f64> = (0..5)
        .map(|k| {
            group
                .iter()
                .zip(&rows)
                .filter(|(r, _)| r.succeeded())
                .map(|(_, v)| v[k])
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let is_best = |k: usize, x: f64| x <= best[k] + 1e-6 * best[k].abs();
    let table_rows = group
        .iter()
        .zip(&rows)
        .map(|(r, v)| {
            let mut row = vec![
                Cell::new(run_label(r, true, true)),
                Cell::new(r.status.clone()).mark(if r.succeeded() {
                    Mark::None
                } else {
                    Mark::Bad
                }),
            ];
            for (k, x) in v.iter().enumerate() {
                let c = Cell::new(format!("{x:.4e}"));
                row.push(
                    if k < 5 && r.succeeded() && is_best(k, *x) && group.len() > 1 {
                        c.mark(Mark::Best)
                    } else {
                        c
                    },
                );
            }
            row
        })
        .collect();
    s.push(table(
        &[
            "solution",
            "status",
            "Pi_cc",
            "Pi_ct",
            "Pi_qj",
            "Pi_qa",
            "Pi_qv",
            "||c||_T",
            "objective",
        ],
        table_rows,
    ));

    let mut figures = Vec::new();
    let nd = coords.len();
    let sampled: Vec<(Vec<f64>, Vec<Vec<f64>>)> = group
        .iter()
        .map(|r| hermite_samples(&r.Q, nd, r.T, PER_INTERVAL))
        .collect();
    for (i, name) in coords.iter().enumerate() {
        let series = group
            .iter()
            .zip(&sampled)
            .map(|(r, (t, q))| {
                let s = Series::new(
                    run_label(r, by_criterion, by_backend),
                    t.clone(),
                    q[i].iter().map(|&x| degrees(x)).collect(),
                );
                style(r, s)
            })
            .collect();
        figures.push(Plot::lines(format!("{name}: coordinate"), "t [s]", "q [deg]", series).svg());
    }
    let nc = controls.len();
    for (c, name) in controls.iter().enumerate() {
        let series = group
            .iter()
            .map(|r| {
                let tk: Vec<f64> = (0..r.nk)
                    .map(|k| r.T * k as f64 / (r.nk.max(2) - 1) as f64)
                    .collect();
                let y = (0..r.nk).map(|k| r.C[k * nc + c]).collect();
                style(
                    r,
                    Series::new(run_label(r, by_criterion, by_backend), tk, y),
                )
            })
            .collect();
        figures.push(
            Plot::lines(
                format!("{name}: control"),
                "t [s]",
                format!("c [{unit}]"),
                series,
            )
            .svg(),
        );
    }
    s.push(Block::Figures(figures));
    s
}

/// A comparison of runs: the agreement table with the disagreements
/// marked, then per model and grid the cost terms and the coordinates and
/// controls of every run overlaid (dashed: backends after the first).
pub fn compare_page(
    models: &[&ModelFile],
    runs: &[Run],
    comparisons: &[Comparison],
    tol: &Tolerances,
) -> Page {
    let mut model_names: Vec<&str> = Vec::new();
    for r in runs {
        if !model_names.contains(&r.model.as_str()) {
            model_names.push(&r.model);
        }
    }
    let mut page = Page::new(format!("comparison: {}", model_names.join(", ")));
    let pairs: Vec<_> = comparisons
        .iter()
        .flat_map(|c| c.pairs.iter().map(move |p| (c, p)))
        .collect();
    let disagreements = pairs.iter().filter(|(_, p)| p.verdict != "agree").count();
    page.facts = vec![
        ("solutions".into(), runs.len().to_string()),
        (
            "agree when".into(),
            format!(
                "the objectives are within {:.0e} relative and q, q̇ within {:.0e}",
                tol.objective, tol.states
            ),
        ),
        (
            "pairs compared".into(),
            format!("{} ({disagreements} not agreeing)", pairs.len()),
        ),
    ];
    if !pairs.is_empty() {
        let mut s = Section::new("agreement between backends");
        let rows = pairs
            .iter()
            .map(|(c, p)| {
                let mark = |bad: bool| if bad { Mark::Bad } else { Mark::None };
                let variant = c
                    .variant
                    .as_deref()
                    .map(|v| format!("/{v}"))
                    .unwrap_or_default();
                vec![
                    Cell::new(format!(
                        "{}{variant} α_{} N_t {}",
                        c.model, c.criterion, c.nt
                    )),
                    Cell::new(format!("{} / {}", p.other, p.reference)),
                    Cell::new(format!("{:.1e}", p.objective_rel_diff))
                        .mark(mark(p.objective_rel_diff > tol.objective)),
                    Cell::new(format!("{:.1e}", p.max_dq)).mark(mark(p.max_dq > tol.states)),
                    Cell::new(format!("{:.1e}", p.max_dqdot)).mark(mark(p.max_dqdot > tol.states)),
                    Cell::new(format!("{:.1e}", p.max_dc)),
                    Cell::new(format!("{:.2}", p.time_ratio)),
                    Cell::new(p.verdict.clone()).mark(if p.verdict == "agree" {
                        Mark::Good
                    } else {
                        Mark::Bad
                    }),
                    Cell::new(match &p.cross_check {
                        Some(x) if p.reason.is_empty() => crate::compare::cross_check_words(x),
                        Some(x) => {
                            format!("{}; {}", p.reason, crate::compare::cross_check_words(x))
                        }
                        None => p.reason.clone(),
                    }),
                ]
            })
            .collect();
        s.push(table(
            &[
                "case",
                "backends",
                "Δ objective (rel.)",
                "max |Δq|",
                "max |Δq̇|",
                "max |Δc|",
                "time ratio",
                "verdict",
                "why",
            ],
            rows,
        ));
        page.sections.push(s);
    }
    // One section per model, variant and grid.
    let key = |r: &Run| (r.model.clone(), r.variant.clone(), r.nt, r.nk);
    let mut keys = Vec::new();
    for r in runs {
        if !keys.contains(&key(r)) {
            keys.push(key(r));
        }
    }
    for k in &keys {
        let group: Vec<&Run> = runs.iter().filter(|r| &key(r) == k).collect();
        let model = models.iter().copied().find(|m| m.name == k.0);
        page.sections.push(overlay_section(model, &group));
    }
    page
}

/// One case of a sweep, as read back from its result file.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepCase {
    /// The case's folder name.
    pub label: String,
    /// Duration T (s).
    pub duration: f64,
    /// N_t.
    pub nt: usize,
    /// N_k.
    pub nk: usize,
    /// Status.
    pub status: String,
    /// Iterations.
    pub iterations: usize,
    /// Objective.
    pub objective: f64,
    /// Π_cc, Π_ct, Π_qj, Π_qa, Π_qv, ‖c‖_T.
    pub costs: [f64; 6],
    /// Control names.
    pub controls: Vec<String>,
    /// Control units.
    pub control_units: Vec<String>,
    /// Control station times (s).
    pub control_time: Vec<f64>,
    /// `c[control station][control]`.
    pub c: Vec<Vec<f64>>,
}

impl SweepCase {
    /// From a case's `solution.json` (its `run` and `trajectory`).
    pub fn from_json(label: &str, v: &serde_json::Value) -> SweepCase {
        let r = &v["run"];
        let tr = &v["trajectory"];
        let f = |x: &serde_json::Value| x.as_f64().unwrap_or(f64::NAN);
        let floats = |x: &serde_json::Value| -> Vec<f64> {
            x.as_array()
                .map(|a| a.iter().map(f).collect())
                .unwrap_or_default()
        };
        let strings = |x: &serde_json::Value| -> Vec<String> {
            x.as_array()
                .map(|a| {
                    a.iter()
                        .filter_map(|x| x.as_str().map(String::from))
                        .collect()
                })
                .unwrap_or_default()
        };
        SweepCase {
            label: label.to_string(),
            duration: f(&r["T"]),
            nt: r["nt"].as_u64().unwrap_or(0) as usize,
            nk: r["nk"].as_u64().unwrap_or(0) as usize,
            status: r["status"].as_str().unwrap_or("?").to_string(),
            iterations: r["iterations"].as_u64().unwrap_or(0) as usize,
            objective: f(&r["objective"]),
            costs: [
                f(&r["costs"]["cc"]),
                f(&r["costs"]["ct"]),
                f(&r["costs"]["qj"]),
                f(&r["costs"]["qa"]),
                f(&r["costs"]["qv"]),
                f(&r["force_norm"]),
            ],
            controls: strings(&tr["controls"]),
            control_units: strings(&tr["control_units"]),
            control_time: floats(&tr["control_time"]),
            c: tr["c"]
                .as_array()
                .map(|a| a.iter().map(floats).collect())
                .unwrap_or_default(),
        }
    }

    fn succeeded(&self) -> bool {
        matches!(self.status.as_str(), "solved" | "acceptable")
    }
}

/// A sweep's study: its table, the cost against each swept parameter and
/// every case's controls overlaid.
pub fn sweep_page(model: &str, cases: &[SweepCase]) -> Page {
    let mut page = Page::new(format!("sweep: {model}"));
    let ok = cases.iter().filter(|c| c.succeeded()).count();
    page.facts = vec![("cases".into(), format!("{} ({ok} converged)", cases.len()))];
    let mut s = Section::new("cases");
    let rows = cases
        .iter()
        .map(|c| {
            let mut row = vec![
                Cell::new(c.label.clone()),
                Cell::new(number(c.duration)),
                Cell::new(c.nt.to_string()),
                Cell::new(c.nk.to_string()),
                Cell::new(c.status.clone()).mark(if c.succeeded() {
                    Mark::None
                } else {
                    Mark::Bad
                }),
                Cell::new(c.iterations.to_string()),
                Cell::new(format!("{:.5e}", c.objective)),
            ];
            row.extend(c.costs.iter().map(|x| Cell::new(format!("{x:.4e}"))));
            row
        })
        .collect();
    s.push(table(
        &[
            "case",
            "T [s]",
            "N_t",
            "N_k",
            "status",
            "iter",
            "objective",
            "Pi_cc",
            "Pi_ct",
            "Pi_qj",
            "Pi_qa",
            "Pi_qv",
            "||c||_T",
        ],
        rows,
    ));
    page.sections.push(s);

    let mut figures = Vec::new();
    type Param = (&'static str, &'static str, fn(&SweepCase) -> f64);
    let params: [Param; 3] = [
        ("T", "T [s]", |c| c.duration),
        ("N_t", "N_t", |c| c.nt as f64),
        ("N_k", "N_k", |c| c.nk as f64),
    ];
    for (name, axis, get) in params {
        let mut values: Vec<f64> = cases.iter().map(get).collect();
        values.sort_by(f64::total_cmp);
        values.dedup();
        if values.len() < 2 {
            continue;
        }
        let mut done: Vec<&SweepCase> = cases.iter().filter(|c| c.succeeded()).collect();
        done.sort_by(|a, b| get(a).total_cmp(&get(b)));
        let x: Vec<f64> = done.iter().map(|c| get(c)).collect();
        figures.push(
            Plot::lines(
                format!("objective against {name}"),
                axis,
                "objective",
                vec![Series::new(
                    "objective",
                    x.clone(),
                    done.iter().map(|c| c.objective).collect(),
                )
                .with_markers()],
            )
            .svg(),
        );
        figures.push(
            Plot::lines(
                format!("force norm against {name}"),
                axis,
                "||c||_T",
                vec![
                    Series::new("||c||_T", x, done.iter().map(|c| c.costs[5]).collect())
                        .with_markers(),
                ],
            )
            .svg(),
        );
    }
    let names = cases
        .first()
        .map(|c| c.controls.clone())
        .unwrap_or_default();
    for (k, name) in names.iter().enumerate() {
        let series = cases
            .iter()
            .filter(|c| c.succeeded())
            .map(|c| {
                let y =
                    c.c.iter()
                        .map(|row| row.get(k).copied().unwrap_or(f64::NAN))
                        .collect();
                Series::new(c.label.clone(), c.control_time.clone(), y).with_markers()
            })
            .collect();
        let unit = cases[0].control_units.get(k).cloned().unwrap_or_default();
        figures.push(
            Plot::lines(
                format!("{name} in every case"),
                "t [s]",
                format!("c [{unit}]"),
                series,
            )
            .svg(),
        );
    }
    if !figures.is_empty() {
        let mut s = Section::new("the study");
        s.push(Block::Figures(figures));
        page.sections.push(s);
    }
    page
}
