//! The optcon bench: solves every model and criterion with the chosen
//! backends and prints, per model and backend, one line per solve, the
//! thesis' table of cost terms and the colinearity table of the movements;
//! with several backends, the comparison report.
//!
//! `cargo run --release -p bench -- --backend ipopt|nlopt|sqp|all [--model NAME]...
//! [--criterion cc|ct|qj|qa|qv|all] [--nt N | --grid 16,32,64] [--nk N] [--json FILE]
//! [--report FILE.md|DIR] [--agree-tol OBJ[,STATES]] [--cross-check] [--continuation] [--repeat N]
//! [--peer casadi [--install-peer]] [--quiet]`
//!
//! On a terminal, standard error shows a progress bar over the cases (the
//! case being solved, the time elapsed and an estimate of the time left);
//! nothing of it reaches standard output or the JSON.

mod pages;
mod peer;

use anyhow::{bail, Context, Result};
use clap::Parser;
use optcon::compare::{compare_all, text_report, Comparison, Tolerances};
use optcon::tables::{
    colinearity, colinearity_table, cost_table, solve_header, solve_line, Colinearity,
};
use optcon::{parse_backends, solve_case_from, Backend, Case, GridOverride, Run};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use tfe::Criterion;

#[derive(Parser, Debug)]
#[command(
    name = "bench",
    about = "Solve every model and criterion with the chosen backends and print the thesis' tables"
)]
struct Args {
    /// Backends: ipopt, nlopt, sqp, a comma-separated list, or all.
    #[arg(long, default_value = "ipopt")]
    backend: String,
    /// Model name in models/ (or a path); repeat for several. Default: every model.
    #[arg(long = "model")]
    models: Vec<String>,
    /// Criterion: cc, ct, qj, qa, qv, or all (the model's own list).
    #[arg(long, default_value = "all")]
    criterion: String,
    /// Number of state intervals N_t (default: the model file's).
    #[arg(long, conflicts_with = "grid")]
    nt: Option<usize>,
    /// Several N_t, comma-separated (N_k = N_t + 1 unless --nk is given).
    #[arg(long, value_delimiter = ',')]
    grid: Vec<usize>,
    /// Number of control stations N_k (default: the model file's).
    #[arg(long)]
    nk: Option<usize>,
    /// Starts of the deterministic multi-start (the best converged one is kept).
    #[arg(long, default_value_t = 1)]
    starts: usize,
    /// Skip the model files' variants.
    #[arg(long)]
    no_variants: bool,
    /// Convergence tolerance (the backend's default if absent).
    #[arg(long)]
    tol: Option<f64>,
    /// Agreement between backends: OBJ or OBJ,STATES (relative objective, absolute q and qdot).
    #[arg(long, default_value = "1e-6,1e-4")]
    agree_tol: String,
    /// Solve even where a backend's capabilities say the problem is too large.
    #[arg(long)]
    force: bool,
    /// Write every run and table as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the comparison report: FILE.md as Markdown; any other path as a
    /// folder with comparison.html (criteria and backends overlaid, the
    /// tables, disagreements marked) and comparison.md.
    #[arg(long)]
    report: Option<PathBuf>,
    /// A native option, BACKEND:NAME=VALUE (repeatable), e.g. sqp:qp_solver=ipm.
    #[arg(long = "option")]
    native: Vec<String>,
    /// With --grid: solve the grids from coarse to fine, each started from
    /// the previous grid's solution (states Hermite-interpolated, controls
    /// linearly), and report the iterations at each level.
    #[arg(long, requires = "grid")]
    continuation: bool,
    /// Race a peer on every Ipopt solve: `casadi` builds the same
    /// transcription in CasADi and solves it with CasADi's Ipopt, cold, with
    /// our Ipopt options (peer/casadi_tfe.py).
    #[arg(long, value_parser = ["casadi"])]
    peer: Option<String>,
    /// Install the peer's Python packages first (pip: casadi==3.8.2, numpy).
    #[arg(long, requires = "peer")]
    install_peer: bool,
    /// How the peer hands the NLP to Ipopt: mx (default), thread, expand or
    /// jit (see peer/casadi_tfe.py).
    #[arg(long, requires = "peer", default_value = "mx", value_parser = ["mx", "thread", "expand", "jit"])]
    peer_form: String,
    /// Solve every case this many times and keep the fastest (its times,
    /// all repeats' wall times in `wall_s_repeats`): timings of solves of
    /// a few milliseconds vary by tens of percent from run to run, and the
    /// fitted exponents with them.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    /// No progress bar on standard error.
    #[arg(long)]
    quiet: bool,
    /// Where two backends disagree (or one fails), solve the worse one again
    /// from the better one's solution and report whether it then agrees
    /// (`cross_check` in the comparison): a backend that converges there
    /// had ended at another local optimum, or failed on the way, and is not
    /// in error. Each such solve runs once (not `--repeat`ed).
    #[arg(long, conflicts_with = "continuation")]
    cross_check: bool,
}

#[derive(Serialize)]
struct BackendInfo {
    available: bool,
    detail: String,
}

#[derive(Serialize)]
struct Output {
    runs: Vec<Run>,
    colinearity: Vec<Colinearity>,
    backends: BTreeMap<String, BackendInfo>,
    comparison: Vec<Comparison>,
    refused: Vec<String>,
    /// Growth of the time per iteration with N_t, per case over `--grid`.
    scaling: Vec<Scaling>,
    /// With `--peer`: each of our Ipopt solves raced against the peer's.
    peer: Vec<peer::PeerRun>,
    /// With `--peer`: the cases the peer could not take, with the reason.
    peer_skipped: Vec<String>,
}

/// Time per iteration against N_t for one case over several grids, and the
/// least-squares slope of log(time per iteration) on log(N_t).
#[derive(Serialize)]
struct Scaling {
    model: String,
    variant: Option<String>,
    criterion: String,
    backend: String,
    nt: Vec<usize>,
    seconds_per_iteration: Vec<f64>,
    linear_solver_share: Vec<Option<f64>>,
    /// Share of the wall time in numeric factorisations at each grid (a
    /// part of `linear_solver_share`; the SQP).
    factorization_share: Vec<Option<f64>>,
    exponent: f64,
    /// Fitted exponent of the whole solve's wall time against N_t. Where
    /// one backend's iteration is one Newton step (Ipopt) and another's
    /// holds a QP of many (the SQP), per-iteration exponents compare
    /// different units; the whole solve's do not.
    wall_exponent: f64,
    /// Wall seconds per factorisation of the KKT matrix at each grid, where the
    /// backend counts them (the SQP: each of its iterations solves a QP
    /// with several, and how many depends on the path, so this is the
    /// linear algebra's own growth).
    seconds_per_factorization: Vec<Option<f64>>,
    /// Fitted exponent of that time against N_t, where every grid has it.
    factorization_exponent: Option<f64>,
    /// Factorisations per iteration at each grid, where the backend counts
    /// them (the SQP: every KKT factorisation, its QPs' starting points,
    /// Newton steps and faces, its convexification's inertia tests).
    factorizations_per_iteration: Vec<Option<f64>>,
    /// Fitted exponent of that count against N_t, where every grid has it.
    /// The least-squares slopes add up: `exponent` is
    /// `factorization_exponent` plus this, so the two tell whether time per
    /// iteration grows in the linear algebra or in the work an iteration
    /// holds.
    factorizations_per_iteration_exponent: Option<f64>,
    /// Iterations at each grid.
    iterations: Vec<usize>,
    /// Share of the wall time in our callbacks at each grid.
    callback_share: Vec<f64>,
    /// Memory the solves took at each grid (MiB, peak less resident before).
    solve_rss_mib: Vec<Option<f64>>,
    /// Fitted exponent of that memory against N_t, where measured.
    memory_exponent: Option<f64>,
    /// Whether each grid started from the previous one's solution.
    continuation: bool,
}

/// One case across grids: model, variant, criterion, backend.
type CaseKey = (String, Option<String>, String, String);

/// The least-squares slope of log y on log x.
fn log_slope(points: &[(f64, f64)]) -> f64 {
    let (xs, ys): (Vec<f64>, Vec<f64>) = points.iter().map(|(x, y)| (x.ln(), y.ln())).unzip();
    let k = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / k, ys.iter().sum::<f64>() / k);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// The cases solved on two or more grids (converged runs only).
fn scaling(runs: &[Run]) -> Vec<Scaling> {
    let mut groups: BTreeMap<CaseKey, Vec<&Run>> = BTreeMap::new();
    for r in runs.iter().filter(|r| r.succeeded() && r.iterations > 0) {
        let key = (
            r.model.clone(),
            r.variant.clone(),
            r.criterion.clone(),
            r.backend.clone(),
        );
        groups.entry(key).or_default().push(r);
    }
    let mut out = Vec::new();
    for ((model, variant, criterion, backend), mut rs) in groups {
        rs.sort_by_key(|r| r.nt);
        rs.dedup_by_key(|r| r.nt);
        if rs.len() < 2 {
            continue;
        }
        let per: Vec<f64> = rs.iter().map(|r| r.wall_s / r.iterations as f64).collect();
        let time_points: Vec<(f64, f64)> = rs
            .iter()
            .zip(&per)
            .map(|(r, p)| (r.nt as f64, *p))
            .collect();
        // Per grid, from the factorisations where the backend counts them;
        // fitted where every grid has them.
        let counted = |f: fn(&Run, f64) -> f64| -> Vec<Option<f64>> {
            rs.iter()
                .map(|r| r.factorizations.filter(|&k| k > 0).map(|k| f(r, k as f64)))
                .collect()
        };
        let fitted = |values: &[Option<f64>]| -> Option<f64> {
            rs.iter()
                .zip(values)
                .map(|(r, v)| v.map(|v| (r.nt as f64, v)))
                .collect::<Option<Vec<_>>>()
                .map(|points| log_slope(&points))
        };
        let per_factorization = counted(|r, k| r.wall_s / k);
        let count_per_iteration = counted(|r, k| k / r.iterations as f64);
        let memory: Vec<Option<f64>> = rs.iter().map(|r| r.solve_rss_mib).collect();
        let memory_points: Vec<(f64, f64)> = rs
            .iter()
            .filter_map(|r| {
                r.solve_rss_mib
                    .filter(|m| *m > 0.0)
                    .map(|m| (r.nt as f64, m))
            })
            .collect();
        out.push(Scaling {
            model,
            variant,
            criterion,
            backend,
            nt: rs.iter().map(|r| r.nt).collect(),
            seconds_per_iteration: per,
            linear_solver_share: rs
                .iter()
                .map(|r| r.linear_s.map(|t| t / r.wall_s))
                .collect(),
            factorization_share: rs
                .iter()
                .map(|r| r.factor_s.map(|t| t / r.wall_s))
                .collect(),
            exponent: log_slope(&time_points),
            wall_exponent: log_slope(
                &rs.iter()
                    .map(|r| (r.nt as f64, r.wall_s))
                    .collect::<Vec<_>>(),
            ),
            factorization_exponent: fitted(&per_factorization),
            seconds_per_factorization: per_factorization,
            factorizations_per_iteration_exponent: fitted(&count_per_iteration),
            factorizations_per_iteration: count_per_iteration,
            iterations: rs.iter().map(|r| r.iterations).collect(),
            callback_share: rs.iter().map(|r| r.callback_s / r.wall_s).collect(),
            solve_rss_mib: memory,
            memory_exponent: (memory_points.len() >= 2).then(|| log_slope(&memory_points)),
            continuation: rs.iter().any(|r| r.continued_from.is_some()),
        });
    }
    out
}

/// A cross-check's case and pair: model, variant, criterion, N_t, N_k,
/// the pair's reference and other backend.
type CheckKey = (String, Option<String>, String, usize, usize, String, String);

fn check_key(c: &Comparison, p: &optcon::compare::Pair) -> CheckKey {
    (
        c.model.clone(),
        c.variant.clone(),
        c.criterion.clone(),
        c.nt,
        c.nk,
        p.reference.clone(),
        p.other.clone(),
    )
}

/// The cross-checks of one model's grid (`--cross-check`): each pair of
/// `block`'s solves that disagrees, or where one failed, has its worse
/// backend solved again from the better one's solution; returns the
/// results by case and pair.
fn cross_check_block(
    block: &[(
        Option<&mechanics::file::Variant>,
        Criterion,
        Backend,
        optcon::Solved,
    )],
    model: &mechanics::ModelFile,
    grid: GridOverride,
    options: &nlp::Options,
    args: &Args,
    tol: &Tolerances,
    bar: &optcon::progress::Bar,
) -> Vec<(CheckKey, optcon::compare::CrossCheck)> {
    let runs: Vec<Run> = block.iter().map(|b| b.3.run.clone()).collect();
    let mut cs = compare_all(&runs, tol);
    optcon::compare::cross_check(
        &mut cs,
        block,
        |b| &b.3.run,
        tol,
        |(_, _, backend, _)| optcon::compare::tightened_tolerance(*backend, options),
        |worse, better, tolerance| {
            let ((_, _, backend, _), (variant, criterion, _, from)) = (worse, better);
            let (worse, better) = (&worse.3.run, &from.run);
            let options = optcon::compare::with_tolerance(*backend, options, tolerance);
            let case = Case {
                model,
                variant: *variant,
                criterion: *criterion,
                backend: *backend,
                grid,
                starts: 1,
                options,
                progress: optcon::progress::Progress::Quiet,
                force: args.force,
            };
            // Each cross-check is a case of the progress bar's, found on the way.
            bar.grow(1);
            let tightened = optcon::compare::at_tolerance(tolerance);
            bar.show(&format!(
                "{} {} {} from {}'s solution{tightened} (cross-check)",
                worse.model, worse.criterion, worse.backend, better.backend
            ));
            let again = solve_case_from(&case, Some(from));
            bar.clear();
            bar.advance();
            let again = again.map_err(|e| {
                println!(
                    "    cross-check: {} {} {} from {}'s solution{tightened} could not run: {e}",
                    worse.model, worse.criterion, worse.backend, better.backend
                );
                e.to_string()
            })?;
            println!(
                "    cross-check: {} {} {} from {}'s solution{tightened}: {} {:.8e} in {} iterations",
                worse.model,
                worse.criterion,
                worse.backend,
                better.backend,
                again.run.status,
                again.run.objective,
                again.run.iterations
            );
            Ok(again.run)
        },
    );
    cs.iter()
        .flat_map(|c| {
            c.pairs
                .iter()
                .filter_map(move |p| p.cross_check.clone().map(|x| (check_key(c, p), x)))
        })
        .collect()
}

/// [`solve_case_from`] `repeat` times, keeping the fastest solve. The
/// solves are deterministic, so the repeats differ only in their times; a
/// repeat that ends otherwise (another status or iteration count) is
/// reported as a warning on the kept run.
fn solve_repeated(
    case: &Case,
    start: Option<&optcon::Solved>,
    repeat: u32,
) -> Result<optcon::Solved, optcon::Error> {
    let mut best = solve_case_from(case, start)?;
    if repeat == 1 {
        return Ok(best);
    }
    let mut walls = vec![best.run.wall_s];
    let mut differing = Vec::new();
    for k in 1..repeat {
        let again = solve_case_from(case, start)?;
        walls.push(again.run.wall_s);
        if again.run.status != best.run.status || again.run.iterations != best.run.iterations {
            differing.push(format!(
                "repeat {}: {} in {} iterations",
                k + 1,
                again.run.status,
                again.run.iterations
            ));
        }
        if again.run.wall_s < best.run.wall_s {
            best = again;
        }
    }
    if !differing.is_empty() {
        best.run.warnings.push(format!(
            "the repeats did not all end alike: {}",
            differing.join("; ")
        ));
    }
    best.run.wall_s_repeats = walls;
    Ok(best)
}

/// Per case solved on several grids: one line per grid, then the fitted
/// growth exponents of time per iteration and of memory.
fn print_scaling(runs: &[Run], scaling: &[Scaling]) {
    println!(
        "\nscaling with N_t (p: fitted exponent, time per iteration ~ N_t^p; memory the same)"
    );
    for sc in scaling {
        println!(
            "\n  {} {} {} {}{}",
            sc.model,
            sc.variant.as_deref().unwrap_or("-"),
            sc.criterion,
            sc.backend,
            if sc.continuation {
                ", grid continuation"
            } else {
                ""
            }
        );
        println!(
            "  {:>6} {:>8} {:>8} {:>9} {:>9} {:>5} {:>9} {:>10} {:>7} {:>7} {:>7} {:>7} {:>8} {:>14}",
            "N_t",
            "n_var",
            "n_con",
            "jac_nnz",
            "hess_nnz",
            "iter",
            "wall_s",
            "s/iter",
            "callb%",
            "linsol%",
            "factor%",
            "fact/it",
            "mem_MiB",
            "objective"
        );
        for (i, &nt) in sc.nt.iter().enumerate() {
            let Some(r) = runs.iter().find(|r| {
                r.nt == nt
                    && r.model == sc.model
                    && r.variant == sc.variant
                    && r.criterion == sc.criterion
                    && r.backend == sc.backend
                    && r.succeeded()
            }) else {
                continue;
            };
            println!(
                "  {:>6} {:>8} {:>8} {:>9} {:>9} {:>5} {:>9.3} {:>10.3e} {:>7.1} {:>7} {:>7} {:>7} {:>8} {:>14.8e}",
                nt,
                r.n_vars,
                r.n_constraints,
                r.jac_nnz,
                r.hess_nnz,
                r.iterations,
                r.wall_s,
                sc.seconds_per_iteration[i],
                100.0 * sc.callback_share[i],
                sc.linear_solver_share[i].map_or("-".into(), |l| format!("{:.1}", 100.0 * l)),
                sc.factorization_share[i].map_or("-".into(), |l| format!("{:.1}", 100.0 * l)),
                sc.factorizations_per_iteration[i].map_or("-".into(), |c| format!("{c:.1}")),
                sc.solve_rss_mib[i].map_or("-".into(), |m| format!("{m:.1}")),
                r.objective
            );
        }
        println!(
            "  p(time/iteration) = {:.2}; p(time) = {:.2}; p(memory) = {}{}{}",
            sc.exponent,
            sc.wall_exponent,
            sc.memory_exponent.map_or("-".into(), |p| format!("{p:.2}")),
            sc.factorization_exponent.map_or(String::new(), |p| format!(
                "; p(time/factorisation) = {p:.2}"
            )),
            sc.factorizations_per_iteration_exponent
                .map_or(String::new(), |p| format!(
                    "; p(factorisations/iteration) = {p:.2}"
                ))
        );
    }
}

fn model_paths(names: &[String]) -> Result<Vec<PathBuf>> {
    if !names.is_empty() {
        return Ok(names.iter().map(|n| optcon::resolve_model(n)).collect());
    }
    let dir = optcon::models_dir();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    Ok(paths)
}

fn main() -> std::process::ExitCode {
    match run(Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn print_run(r: &Run) {
    println!("{}", solve_line(r));
    if let Some(from) = r.continued_from {
        println!("    started from the solution at N_t = {from}");
    }
    if !r.succeeded() && !r.status_message.is_empty() {
        println!("    {}", r.status_message);
    }
    if !r.outputs.is_empty() {
        let items: Vec<String> = r
            .outputs
            .iter()
            .map(|(k, v)| format!("{k} = {v:.4}"))
            .collect();
        println!("    outputs: {}", items.join(", "));
    }
    for w in &r.warnings {
        println!("    warning: {w}");
    }
    for d in &r.diagnostics {
        println!("    diagnostic: {d}");
    }
    if r.distinct_optima > 1 {
        println!(
            "    {} distinct local optima among {} starts; the best is kept",
            r.distinct_optima, r.starts
        );
    }
}

fn run(args: Args) -> Result<()> {
    // Ctrl-C stops the solve under way at its next iteration and each one
    // after it at its first (status user_stop): the tables and --json are
    // still written. A second Ctrl-C ends at once.
    optcon::interrupt::install().context("installing the Ctrl-C handler")?;
    let backends = parse_backends(&args.backend).map_err(anyhow::Error::msg)?;
    let only: Option<Criterion> = match args.criterion.as_str() {
        "all" => None,
        c => Some(c.parse().map_err(anyhow::Error::msg)?),
    };
    if args.starts == 0 {
        bail!("--starts must be at least 1");
    }
    let tol = Tolerances::parse(&args.agree_tol).map_err(anyhow::Error::msg)?;
    // A bad --report path fails now, not after the solves.
    if let Some(p) = &args.report {
        optcon::report::report_is_folder(p).map_err(anyhow::Error::msg)?;
    }
    let mut options = nlp::Options {
        tolerance: args.tol,
        constraint_tolerance: Some(1e-8),
        max_iterations: Some(3000),
        ..nlp::Options::default()
    };
    for text in &args.native {
        let (backend, rest) = text
            .split_once(':')
            .ok_or_else(|| anyhow::anyhow!("--option {text}: expected BACKEND:NAME=VALUE"))?;
        let (name, value) = rest
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("--option {text}: expected BACKEND:NAME=VALUE"))?;
        options.set_native(backend, name, nlp::NativeValue::parse(value));
    }
    options.validate()?;

    let mut out = Output {
        runs: Vec::new(),
        colinearity: Vec::new(),
        backends: BTreeMap::new(),
        comparison: Vec::new(),
        refused: Vec::new(),
        scaling: Vec::new(),
        peer: Vec::new(),
        peer_skipped: Vec::new(),
    };
    let race = match &args.peer {
        Some(_) => Some(peer::Race::prepare(
            args.install_peer,
            &args.peer_form,
            &backends,
            &options,
        )?),
        None => None,
    };
    // With continuation, our build and solve times summed over the levels so far.
    let mut cumulative: BTreeMap<CaseKey, f64> = BTreeMap::new();
    let mut usable: Vec<Backend> = Vec::new();
    for b in &backends {
        let info = match b.availability() {
            nlp::Availability::Available { versions } => {
                usable.push(*b);
                println!("backend {b}: {versions}");
                BackendInfo {
                    available: true,
                    detail: versions,
                }
            }
            nlp::Availability::Unavailable { reason } => {
                println!("backend {b}: unavailable: {reason}");
                BackendInfo {
                    available: false,
                    detail: reason,
                }
            }
        };
        out.backends.insert(b.to_string(), info);
    }
    if usable.is_empty() {
        bail!("none of the requested backends can run here");
    }

    let grids: Vec<GridOverride> = if args.grid.is_empty() {
        vec![GridOverride {
            nt: args.nt,
            nk: args.nk,
        }]
    } else {
        args.grid
            .iter()
            .map(|&nt| GridOverride {
                nt: Some(nt),
                nk: Some(args.nk.unwrap_or(nt + 1)),
            })
            .collect()
    };
    let models = model_paths(&args.models)?
        .iter()
        .map(|p| mechanics::load(p))
        .collect::<Result<Vec<_>, _>>()?;
    // Every case the loops below solve, counted first for the progress bar.
    let count_cases = |model: &mechanics::ModelFile| -> usize {
        let mut problems: Vec<Option<&mechanics::file::Variant>> = vec![None];
        if !args.no_variants {
            problems.extend(model.problem.variants.iter().map(Some));
        }
        problems
            .iter()
            .map(|v| {
                v.and_then(|v| v.criteria.clone())
                    .unwrap_or_else(|| model.problem.criteria.clone())
                    .iter()
                    .filter(|name| {
                        let c: Option<Criterion> = name.parse().ok();
                        only.is_none() || c == only
                    })
                    .count()
            })
            .sum()
    };
    let cases: usize = models.iter().map(count_cases).sum::<usize>() * grids.len() * usable.len();
    let mut bar = if args.quiet {
        optcon::progress::Bar::hidden(cases)
    } else {
        optcon::progress::Bar::new(cases)
    };
    bar.tick_every(std::time::Duration::from_millis(500));
    let (mut solved, mut total) = (0, 0);
    // --report DIR: one page per solve, and an index.
    let mut pages = args
        .report
        .as_ref()
        .filter(|p| optcon::report::report_is_folder(p) == Ok(true))
        .map(|dir| pages::Pages::new(dir.clone()));
    // The last solution of each case on a coarser grid (--continuation).
    let mut previous: BTreeMap<CaseKey, optcon::Solved> = BTreeMap::new();
    // --cross-check: each examined pair's result, by case and pair.
    let mut checks: BTreeMap<CheckKey, optcon::compare::CrossCheck> = BTreeMap::new();
    let mut grids = grids;
    if args.continuation {
        grids.sort_by_key(|g| g.nt);
    }
    for model in &models {
        let mut problems: Vec<Option<&mechanics::file::Variant>> = vec![None];
        if !args.no_variants {
            problems.extend(model.problem.variants.iter().map(Some));
        }
        for grid in &grids {
            // With --cross-check: this grid's solves, for the cross-checks
            // once every backend has solved it.
            let mut block: Vec<(
                Option<&mechanics::file::Variant>,
                Criterion,
                Backend,
                optcon::Solved,
            )> = Vec::new();
            for &backend in &usable {
                println!("\n== {} ({}) with {backend}", model.name, model.title);
                println!("{}", solve_header());
                for variant in &problems {
                    let criteria = variant
                        .and_then(|v| v.criteria.clone())
                        .unwrap_or_else(|| model.problem.criteria.clone());
                    let mut runs: Vec<Run> = Vec::new();
                    for name in criteria {
                        let criterion: Criterion = name.parse().map_err(anyhow::Error::msg)?;
                        if only.is_some_and(|c| c != criterion) {
                            continue;
                        }
                        let case = Case {
                            model,
                            variant: *variant,
                            criterion,
                            backend,
                            grid: *grid,
                            starts: args.starts,
                            options: options.clone(),
                            progress: optcon::progress::Progress::Quiet,
                            force: args.force,
                        };
                        let key = (
                            model.name.clone(),
                            variant.map(|v| v.name.clone()),
                            name.clone(),
                            backend.to_string(),
                        );
                        let start = if args.continuation {
                            previous.get(&key)
                        } else {
                            None
                        };
                        let label = format!(
                            "{}{} {name} {backend}{}",
                            model.name,
                            variant.map_or(String::new(), |v| format!(" {}", v.name)),
                            grid.nt.map_or(String::new(), |nt| format!(" N_t={nt}"))
                        );
                        bar.show(&label);
                        let result = solve_repeated(&case, start, args.repeat);
                        bar.clear();
                        let s = match result {
                            Ok(s) => s,
                            Err(e @ optcon::Error::TooLarge { .. }) => {
                                let line = format!("{} {name} {backend}: {e}", model.name);
                                println!("    refused: {line}");
                                out.refused.push(line);
                                bar.advance();
                                continue;
                            }
                            Err(e) => {
                                return Err(e).with_context(|| {
                                    format!("{} / {name} / {backend}", model.name)
                                })
                            }
                        };
                        print_run(&s.run);
                        if let Some(pages) = &mut pages {
                            pages.add(model, &s, backend)?;
                        }
                        if let (Some(race), Backend::Ipopt) = (&race, backend) {
                            let sum = cumulative.entry(key.clone()).or_insert(0.0);
                            *sum += s.run.build_s + s.run.wall_s;
                            let so_far = args.continuation.then_some(*sum);
                            bar.show(&format!("{label} (peer)"));
                            let spec = match variant {
                                Some(v) => model.problem.with_variant(v),
                                None => model.problem.clone(),
                            };
                            let raced = race.run(&s, model, &spec, so_far, &tol);
                            bar.clear();
                            match raced {
                                Ok(r) => {
                                    peer::print_line(&r);
                                    out.peer.push(r);
                                }
                                Err(e) => {
                                    let line =
                                        format!("{} {name} N_t={}: {e:#}", model.name, s.run.nt);
                                    println!("    peer: {line}");
                                    out.peer_skipped.push(line);
                                }
                            }
                        }
                        bar.advance();
                        total += 1;
                        solved += usize::from(s.run.succeeded());
                        if args.continuation && s.run.succeeded() {
                            runs.push(s.run.clone());
                            previous.insert(key, s);
                        } else if args.cross_check {
                            runs.push(s.run.clone());
                            block.push((*variant, criterion, backend, s));
                        } else {
                            previous.remove(&key);
                            runs.push(s.run);
                        }
                    }
                    if variant.is_none() && runs.len() > 1 {
                        let refs: Vec<&Run> = runs.iter().collect();
                        println!("\ncost terms of each solution (* = smallest in its column)");
                        print!("{}", cost_table(&refs));
                        let ok: Vec<&Run> = runs.iter().filter(|r| r.succeeded()).collect();
                        if let Some(c) = colinearity(&ok) {
                            println!(
                                "\ncolinearity gamma_ij of the state vectors Q (thesis Eq. 3.4)"
                            );
                            print!("{}", colinearity_table(&c));
                            out.colinearity.push(c);
                        }
                        println!();
                    }
                    out.runs.extend(runs);
                }
            }
            if args.cross_check && usable.len() > 1 {
                checks.extend(cross_check_block(
                    &block, model, *grid, &options, &args, &tol, &bar,
                ));
            }
        }
    }
    drop(bar);
    println!("\n{solved} of {total} solves converged");
    out.scaling = scaling(&out.runs);
    if !out.scaling.is_empty() {
        print_scaling(&out.runs, &out.scaling);
    }
    if !out.peer.is_empty() {
        peer::print_race(&out.peer);
    }
    if usable.len() > 1 {
        out.comparison = compare_all(&out.runs, &tol);
        for c in &mut out.comparison {
            for k in 0..c.pairs.len() {
                let key = check_key(c, &c.pairs[k]);
                c.pairs[k].cross_check = checks.remove(&key);
            }
        }
        // Every grid's cross-checks belong to a pair of the whole run's comparison.
        debug_assert!(checks.is_empty(), "{checks:?}");
        println!("\n{}", text_report(&out.comparison, &tol));
    }
    if let Some(path) = &args.report {
        let markdown_only = path.extension().is_some_and(|e| e == "md");
        if markdown_only && usable.len() < 2 {
            println!("--report FILE.md needs at least two available backends; none written");
        } else {
            // A folder gets the overlays of every model's criteria (and backends) too.
            let files: Vec<&mechanics::ModelFile> = models.iter().collect();
            let written =
                optcon::report::write_comparison(path, &files, &out.runs, &out.comparison, &tol)
                    .with_context(|| format!("writing {}", path.display()))?;
            for f in written {
                println!("wrote {}", f.display());
            }
        }
    }
    if let Some(pages) = &pages {
        println!("wrote {}", pages.index(&out.runs)?.display());
    }
    if let Some(path) = &args.json {
        let bytes = serde_json::to_vec_pretty(&out)?;
        optcon::export::write_atomic(path, &bytes)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
