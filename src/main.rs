//! The optcon command line.
//!
//! - `optcon solve models/arm_sagittal.toml --criterion cc --backend ipopt --out DIR`
//!   writes `solution.json`, `states.csv`, `controls.csv`, `motion.mot`,
//!   `states.sto`, `points.csv` and `report.html` (plots and the animated movement) into DIR.
//! - `optcon check FILE...` validates model files (and poses their problems) without solving.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use nlp::{NativeValue, Nlp, Options};
use optcon::export::{trajectory, write_solution, SolutionFile};
use optcon::progress::Progress;
use optcon::{solve_case, Backend, Case, GridOverride};
use std::path::PathBuf;
use std::process::ExitCode;
use tfe::Criterion;

#[derive(Parser, Debug)]
#[command(
    name = "optcon",
    version,
    about = "Trajectory optimisation of human movement by temporal finite elements"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum SweepAction {
    /// Join a sharded sweep's folder: DIR/sweep.json and DIR/sweep.html over
    /// every case of its plan; exits with 1 when a case has no result yet.
    Merge {
        /// The sweep's output folder.
        dir: PathBuf,
    },
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Solve one model under one criterion and write the solution.
    Solve {
        /// Model file (or the name of a shipped model).
        model: String,
        /// Criterion: cc, ct, qj, qa or qv (weight from the model file).
        #[arg(long, default_value = "cc")]
        criterion: String,
        /// Backend: ipopt, nlopt or sqp.
        #[arg(long, default_value = "ipopt")]
        backend: String,
        /// A variant of the model's problem, by name.
        #[arg(long)]
        variant: Option<String>,
        /// Number of state intervals N_t.
        #[arg(long)]
        nt: Option<usize>,
        /// Number of control stations N_k.
        #[arg(long)]
        nk: Option<usize>,
        /// Duration T (s) instead of the file's.
        #[arg(long)]
        duration: Option<f64>,
        /// Starts of the deterministic multi-start.
        #[arg(long, default_value_t = 1)]
        starts: usize,
        /// Convergence tolerance.
        #[arg(long)]
        tol: Option<f64>,
        /// Iteration limit.
        #[arg(long, default_value_t = 3000)]
        max_iter: usize,
        /// Stop after this many seconds (Ipopt: CPU seconds) and write the
        /// last iterate with the status `time_limit`. Ctrl-C stops likewise
        /// (status `user_stop`); a second Ctrl-C ends at once.
        #[arg(long, value_name = "SECONDS")]
        time_limit: Option<f64>,
        /// A native option of the backend, NAME=VALUE (repeatable), e.g. mu_strategy=adaptive.
        #[arg(long = "option")]
        native: Vec<String>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Print every iteration.
        #[arg(short, long)]
        verbose: bool,
        /// Show no progress on standard error (by default a line redrawn in
        /// place on a terminal, once the solve takes more than a second).
        #[arg(long, conflicts_with = "verbose")]
        quiet: bool,
    },
    /// Solve one model over a grid of parameters, one process and one result folder per case.
    ///
    /// On a cluster, `--shard I/N` (or a Slurm job array's
    /// SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT) runs every N-th case
    /// into the same folder; `optcon sweep merge DIR` then joins the shards.
    #[command(args_conflicts_with_subcommands = true)]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepAction>,
        /// Model file (or the name of a shipped model).
        model: Option<String>,
        /// NAME=VALUES with NAME in T, nt, nk and VALUES FROM:TO:STEP or a comma list (repeatable).
        #[arg(long = "set")]
        settings: Vec<String>,
        /// Criterion.
        #[arg(long, default_value = "cc")]
        criterion: String,
        /// Backend.
        #[arg(long, default_value = "ipopt")]
        backend: String,
        /// N_t for every case (unless swept).
        #[arg(long)]
        nt: Option<usize>,
        /// N_k for every case (unless swept).
        #[arg(long)]
        nk: Option<usize>,
        /// Parallel processes (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Output folder; each case writes DIR/<case>/ and finished cases are skipped on a rerun.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only shard I of N (I from 1): the cases k with k mod N = I - 1.
        /// It writes DIR/shard-I-of-N.json instead of the study's summary.
        #[arg(long)]
        shard: Option<String>,
        /// Show no progress (a bar on a terminal, else a line per case);
        /// failures are still reported.
        #[arg(long)]
        quiet: bool,
    },
    /// Solve one model with several backends and compare the solutions.
    Compare {
        /// Model file (or the name of a shipped model).
        model: String,
        /// Backends, comma-separated, or all; the first is the reference.
        #[arg(long, default_value = "all")]
        backends: String,
        /// Criterion, or all (the model's list).
        #[arg(long, default_value = "all")]
        criterion: String,
        /// N_t.
        #[arg(long)]
        nt: Option<usize>,
        /// N_k.
        #[arg(long)]
        nk: Option<usize>,
        /// OBJ or OBJ,STATES: relative objective and absolute q, qdot tolerances.
        #[arg(long, default_value = "1e-6,1e-4")]
        agree_tol: String,
        /// Solve beyond a backend's size limit.
        #[arg(long)]
        force: bool,
        /// Write the report: FILE.md as Markdown, any other path as a folder
        /// with comparison.html (criteria and backends overlaid) and comparison.md.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Write runs and comparison as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Show no progress of the solves on standard error.
        #[arg(long)]
        quiet: bool,
        /// Where two backends disagree (or one fails), solve the worse one
        /// again from the better one's solution and report whether it then
        /// agrees (`cross_check` in the comparison).
        #[arg(long)]
        cross_check: bool,
    },
    /// Validate model files without solving.
    Check {
        /// Model files.
        files: Vec<PathBuf>,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Check { files } => check(&files),
        Command::Compare {
            model,
            backends,
            criterion,
            nt,
            nk,
            agree_tol,
            force,
            report,
            json,
            quiet,
            cross_check,
        } => compare(
            &model,
            &backends,
            &criterion,
            GridOverride { nt, nk },
            &agree_tol,
            force,
            report,
            json,
            quiet,
            cross_check,
        ),
        Command::Sweep {
            action: Some(SweepAction::Merge { dir }),
            ..
        } => merge(&dir),
        Command::Sweep {
            action: None,
            model,
            settings,
            criterion,
            backend,
            nt,
            nk,
            jobs,
            out,
            shard,
            quiet,
        } => {
            let (Some(model), Some(out)) = (model, out) else {
                bail!("optcon sweep needs a model and --out DIR (or: optcon sweep merge DIR)");
            };
            if settings.is_empty() {
                bail!("optcon sweep needs at least one --set NAME=VALUES");
            }
            let shard = match shard {
                Some(text) => Some(optcon::sweep::Shard::parse(&text).map_err(anyhow::Error::msg)?),
                None => optcon::sweep::Shard::from_slurm(|name| std::env::var(name).ok())
                    .map_err(anyhow::Error::msg)?,
            };
            let plan = optcon::sweep::Plan {
                model: optcon::resolve_model(&model).display().to_string(),
                criterion,
                backend,
                nt,
                nk,
                settings,
            };
            sweep(&plan, jobs, &out, shard, quiet)
        }
        Command::Solve {
            model,
            criterion,
            backend,
            variant,
            nt,
            nk,
            duration,
            starts,
            tol,
            max_iter,
            time_limit,
            native,
            out,
            verbose,
            quiet,
        } => {
            let backend: Backend = backend.parse().map_err(anyhow::Error::msg)?;
            let criterion: Criterion = criterion.parse().map_err(anyhow::Error::msg)?;
            let path = optcon::resolve_model(&model);
            let mut file = mechanics::load(&path)?;
            if let Some(t) = duration {
                if !(t.is_finite() && t > 0.0) {
                    bail!("--duration must be > 0 s, got {t}");
                }
                file.problem.duration = t;
            }
            let variant = match &variant {
                None => None,
                Some(name) => Some(
                    file.problem
                        .variants
                        .iter()
                        .find(|v| &v.name == name)
                        .with_context(|| {
                            let known: Vec<&str> = file
                                .problem
                                .variants
                                .iter()
                                .map(|v| v.name.as_str())
                                .collect();
                            format!(
                                "{} has no variant \"{name}\" (known: {})",
                                path.display(),
                                known.join(", ")
                            )
                        })?,
                ),
            };
            if let Some(t) = time_limit {
                if !(t.is_finite() && t > 0.0) {
                    bail!("--time-limit {t}: expected a number of seconds > 0");
                }
            }
            optcon::interrupt::install().context("installing the Ctrl-C handler")?;
            let mut options = Options {
                tolerance: tol,
                constraint_tolerance: Some(1e-8),
                max_iterations: Some(max_iter),
                max_wall_time: time_limit,
                ..Options::default()
            };
            for item in &native {
                let (name, value) = item
                    .split_once('=')
                    .with_context(|| format!("--option {item}: expected NAME=VALUE"))?;
                options.set_native(
                    backend.as_str(),
                    name.trim(),
                    NativeValue::parse(value.trim()),
                );
            }
            options.validate()?;
            if starts == 0 {
                bail!("--starts must be at least 1");
            }
            let case = Case {
                model: &file,
                variant,
                criterion,
                backend,
                grid: GridOverride { nt, nk },
                starts,
                options,
                progress: if verbose {
                    Progress::Iterations
                } else if quiet {
                    Progress::Quiet
                } else {
                    Progress::Line
                },
                force: false,
            };
            let solved = solve_case(&case)?;
            let r = &solved.run;
            println!(
                "{} {} {}: {} ({}) after {} iterations in {:.3} s; objective {:.6e}, max violation {:.1e}",
                r.model, r.criterion, r.backend, r.status, r.raw_status, r.iterations, r.wall_s, r.objective, r.max_violation
            );
            // Why a solve failed, in the backend's words (as the bench prints it).
            if !r.succeeded() && !r.status_message.is_empty() {
                println!("  {}", r.status_message);
            }
            println!(
                "  Pi_cc {:.4e}  Pi_ct {:.4e}  Pi_qj {:.4e}  Pi_qa {:.4e}  Pi_qv {:.4e}  ||c||_T {:.4}",
                r.costs.cc, r.costs.ct, r.costs.qj, r.costs.qa, r.costs.qv, r.force_norm
            );
            let versions = backend.versions();
            let sf = SolutionFile {
                model_file: path.display().to_string(),
                run: r,
                versions,
                trajectory: trajectory(&file, &solved.problem, &solved.solution.x),
                series: &solved.series,
            };
            for (k, v) in &r.outputs {
                println!("  {k} = {v:.6}");
            }
            for w in &r.warnings {
                println!("  warning: {w}");
            }
            for d in &r.diagnostics {
                println!("  diagnostic: {d}");
            }
            // The page first: solution.json, written last, marks a finished case.
            let page = optcon::report::solve_page(&file, &solved, &sf.versions);
            let report = optcon::report::write_page(&out, "report.html", &page)?;
            let mut written = write_solution(&out, &sf)?;
            written.push(report);
            for p in written {
                println!("wrote {}", p.display());
            }
            Ok(if r.succeeded() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
    }
}

fn check(files: &[PathBuf]) -> Result<ExitCode> {
    if files.is_empty() {
        bail!("give at least one model file");
    }
    let mut failed = false;
    for path in files {
        match mechanics::load(path) {
            Err(e) => {
                eprintln!("{e}");
                failed = true;
            }
            Ok(m) => {
                let p = &m.problem;
                let crit = p.criteria.first().map(String::as_str).unwrap_or("cc");
                let criterion: Criterion = crit.parse().map_err(anyhow::Error::msg)?;
                match optcon::transcribe(&m, p, criterion, GridOverride::default()) {
                    Ok(t) => println!(
                        "{}: ok: {} ({} coordinates, {} segments, {} actuators; T = {} s, N_t = {}, N_k = {}: {} variables, {} constraints; {} variants)",
                        path.display(),
                        m.name,
                        m.chain.n_dof(),
                        m.chain.segments.len(),
                        m.actuation.n_controls(),
                        p.duration,
                        p.nt,
                        p.nk,
                        t.n_vars(),
                        t.n_constraints(),
                        p.variants.len()
                    ),
                    Err(e) => {
                        eprintln!("{}: {e}", path.display());
                        failed = true;
                    }
                }
            }
        }
    }
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Runs every case of a sweep (of its shard, if given) as an `optcon solve`
/// child process, `jobs` at a time, skipping cases already finished, then
/// prints the table of the cases it covers and writes its summary.
fn sweep(
    plan: &optcon::sweep::Plan,
    jobs: Option<usize>,
    out: &std::path::Path,
    shard: Option<optcon::sweep::Shard>,
    quiet: bool,
) -> Result<ExitCode> {
    use optcon::sweep::Parameter;
    use std::time::Instant;
    let all = plan.cases().map_err(anyhow::Error::msg)?;
    let path = PathBuf::from(&plan.model);
    mechanics::load(&path)?; // a bad file fails once, here, not in every case
    let _: Criterion = plan.criterion.parse().map_err(anyhow::Error::msg)?;
    let _: Backend = plan.backend.parse().map_err(anyhow::Error::msg)?;
    let (criterion, backend, nt, nk) = (
        plan.criterion.as_str(),
        plan.backend.as_str(),
        plan.nt,
        plan.nk,
    );
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    std::fs::create_dir_all(out)?;
    plan.claim(out).map_err(anyhow::Error::msg)?;
    let mine: Vec<usize> = (0..all.len())
        .filter(|&k| shard.is_none_or(|s| s.owns(k)))
        .collect();
    if let (Some(s), false) = (shard, quiet) {
        eprintln!(
            "shard {s}: {} of the sweep's {} cases",
            mine.len(),
            all.len()
        );
    }
    let exe = std::env::current_exe()?;
    let started = Instant::now();
    let mut pending: Vec<usize> = Vec::new();
    for &k in &mine {
        let c = &all[k];
        if case_finished(&out.join(c.label())) {
            if !quiet {
                eprintln!("[{}/{}] {c}: already solved, skipped", k + 1, all.len());
            }
        } else {
            pending.push(k);
        }
    }
    let total = pending.len();
    // On a terminal a bar redrawn in place, else a line per finished case.
    let bar = if quiet {
        optcon::progress::Bar::hidden(total)
    } else {
        optcon::progress::Bar::new(total)
    };
    let lines = !quiet && !bar.draws();
    if total > 0 {
        bar.status(&format!("running {} at a time", jobs.min(total)));
    }
    let mut running: Vec<(usize, std::process::Child)> = Vec::new();
    let mut done = 0;
    let mut failed = 0;
    let mut queue = pending.into_iter();
    // Ctrl-C or SIGTERM: the running cases (which get the signal too) stop
    // and write their last iterates; no new case starts.
    optcon::interrupt::install().context("installing the Ctrl-C handler")?;
    loop {
        while running.len() < jobs && !optcon::interrupt::requested() {
            let Some(k) = queue.next() else { break };
            let c = &all[k];
            let mut cmd = std::process::Command::new(&exe);
            cmd.arg("solve")
                .arg(&path)
                .args(["--criterion", criterion, "--backend", backend])
                .args(c.args());
            if let (Some(n), false) = (nt, c.0.iter().any(|(p, _)| *p == Parameter::Nt)) {
                cmd.args(["--nt", &n.to_string()]);
            }
            if let (Some(n), false) = (nk, c.0.iter().any(|(p, _)| *p == Parameter::Nk)) {
                cmd.args(["--nk", &n.to_string()]);
            }
            cmd.arg("--out").arg(out.join(c.label()));
            cmd.stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped());
            running.push((
                k,
                cmd.spawn()
                    .with_context(|| format!("starting {}", exe.display()))?,
            ));
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
        bar.redraw();
        let mut i = 0;
        while i < running.len() {
            if let Some(status) = running[i].1.try_wait()? {
                let (k, child) = running.swap_remove(i);
                let output = child.wait_with_output()?;
                done += 1;
                let elapsed = started.elapsed().as_secs_f64();
                let eta = optcon::progress::time_left(done, total, elapsed, elapsed).unwrap_or(0.0);
                let failure = !matches!(status.code(), Some(0 | 1));
                let note = match status.code() {
                    Some(0) => "solved".to_string(),
                    Some(1) => "not converged".to_string(),
                    _ => {
                        failed += 1;
                        format!("failed: {}", String::from_utf8_lossy(&output.stderr).trim())
                    }
                };
                let line = format!(
                    "[{done}/{total}] {}: {note} ({elapsed:.1} s, about {eta:.1} s left)",
                    all[k]
                );
                if lines {
                    eprintln!("{line}");
                } else if failure {
                    // A failure is reported even when progress is not.
                    bar.clear();
                    eprintln!("{line}");
                }
                bar.finished(&format!("{}: {note}", all[k]));
            } else {
                i += 1;
            }
        }
    }

    bar.clear();
    let unstarted = queue.count();
    if unstarted > 0 {
        eprintln!(
            "interrupted: {unstarted} cases not started; run the same command again to resume"
        );
    }
    let covered: Vec<&optcon::sweep::SweepCase> = mine.iter().map(|&k| &all[k]).collect();
    let missing = match shard {
        Some(s) => summarise(out, plan, &covered, &s.summary_name(), false)?,
        None => summarise(out, plan, &covered, "sweep.json", true)?,
    };
    Ok(if failed > 0 || !missing.is_empty() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Whether a case's folder holds its result: a `solution.json` (written
/// last) of a solve that was not interrupted (`user_stop` is solved again).
fn case_finished(dir: &std::path::Path) -> bool {
    let Ok(bytes) = std::fs::read(dir.join("solution.json")) else {
        return false;
    };
    serde_json::from_slice::<serde_json::Value>(&bytes).is_ok_and(|v| !interrupted(&v))
}

/// Whether a `solution.json` is that of an interrupted solve.
fn interrupted(solution: &serde_json::Value) -> bool {
    solution["run"]["status"].as_str() == Some("user_stop")
}

/// `optcon sweep merge DIR`: the summary over every case of DIR's plan.
fn merge(dir: &std::path::Path) -> Result<ExitCode> {
    let plan = optcon::sweep::Plan::read(dir)
        .map_err(anyhow::Error::msg)?
        .with_context(|| {
            format!(
                "{} has no {}: not a sweep's folder",
                dir.display(),
                optcon::sweep::PLAN_FILE
            )
        })?;
    let all = plan.cases().map_err(anyhow::Error::msg)?;
    let covered: Vec<&optcon::sweep::SweepCase> = all.iter().collect();
    let missing = summarise(dir, &plan, &covered, "sweep.json", true)?;
    if !missing.is_empty() {
        eprintln!(
            "{} of {} cases have no result yet: {}",
            missing.len(),
            all.len(),
            missing.join(", ")
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// Prints the table of `cases`, read back from their result files, and
/// writes `out/json_name` (and `out/sweep.html` with `page`); returns the
/// labels of the cases without a result, or with an interrupted one.
fn summarise(
    out: &std::path::Path,
    plan: &optcon::sweep::Plan,
    cases: &[&optcon::sweep::SweepCase],
    json_name: &str,
    page: bool,
) -> Result<Vec<String>> {
    use optcon::sweep::Parameter;
    let path = PathBuf::from(&plan.model);
    let varies_nk = cases
        .iter()
        .any(|c| c.0.iter().any(|(p, _)| *p == Parameter::Nk));
    println!(
        "{:<24} {:>6} {:>5} {:>5} {:<16} {:>5} {:>12} {:>12} {:>10}",
        "case", "T", "nt", "nk", "status", "iter", "objective", "Pi_cc", "||c||_T"
    );
    let mut summary = Vec::new();
    let mut study = Vec::new();
    let mut missing = Vec::new();
    for c in cases {
        let file = out.join(c.label()).join("solution.json");
        let Ok(bytes) = std::fs::read(&file) else {
            println!("{:<24} (no result)", c.label());
            missing.push(c.label());
            continue;
        };
        let v: serde_json::Value = serde_json::from_slice(&bytes)
            .with_context(|| format!("reading {}", file.display()))?;
        if interrupted(&v) {
            // Its last iterate is shown, but the case is still to be solved.
            missing.push(c.label());
        }
        let case = optcon::report::SweepCase::from_json(&c.label(), &v);
        println!(
            "{:<24} {:>6.3} {:>5} {:>5} {:<16} {:>5} {:>12.5e} {:>12.5e} {:>10.4}",
            case.label,
            case.duration,
            case.nt,
            case.nk,
            case.status,
            case.iterations,
            case.objective,
            case.costs[0],
            case.costs[5]
        );
        if varies_nk {
            // The controls of each case at nine common times (linear between its stations).
            let times = &case.control_time;
            let t_end = *times.last().unwrap_or(&1.0);
            for (ci, name) in case.controls.iter().enumerate() {
                let at = |t: f64| -> f64 {
                    let k = times
                        .iter()
                        .rposition(|&s| s <= t)
                        .unwrap_or(0)
                        .min(times.len().saturating_sub(2));
                    let s = (t - times[k]) / (times[k + 1] - times[k]);
                    (1.0 - s) * case.c[k][ci] + s * case.c[k + 1][ci]
                };
                let samples: Vec<String> = (0..=8)
                    .map(|i| format!("{:>8.3}", at(t_end * i as f64 / 8.0)))
                    .collect();
                println!(
                    "    {name:<18} c(t) at t/T = 0, 1/8, ..., 1: {}",
                    samples.join(" ")
                );
            }
        }
        summary.push(serde_json::json!({"case": c.label(), "run": &v["run"]}));
        study.push(case);
    }
    if page {
        let name = path
            .file_stem()
            .map_or_else(|| plan.model.clone(), |s| s.to_string_lossy().into_owned());
        let html = optcon::report::write_page(
            out,
            "sweep.html",
            &optcon::report::sweep_page(&name, &study),
        )?;
        println!("wrote {}", html.display());
    }
    let bytes = serde_json::to_vec_pretty(&serde_json::json!({
        "model": plan.model,
        "cases": summary,
        "missing": missing,
    }))?;
    optcon::export::write_atomic(&out.join(json_name), &bytes)?;
    println!("wrote {}", out.join(json_name).display());
    Ok(missing)
}

/// Solves one model's criteria with several backends and prints the comparison.
#[allow(clippy::too_many_arguments)]
fn compare(
    model: &str,
    backends: &str,
    criterion: &str,
    grid: GridOverride,
    agree_tol: &str,
    force: bool,
    report: Option<PathBuf>,
    json: Option<PathBuf>,
    quiet: bool,
    cross_check: bool,
) -> Result<ExitCode> {
    use optcon::compare::{compare_all, text_report, Tolerances};
    let tol = Tolerances::parse(agree_tol).map_err(anyhow::Error::msg)?;
    // A bad --report path fails now, not after the solves.
    if let Some(p) = &report {
        optcon::report::report_is_folder(p).map_err(anyhow::Error::msg)?;
    }
    let backends = optcon::parse_backends(backends).map_err(anyhow::Error::msg)?;
    let path = optcon::resolve_model(model);
    let file = mechanics::load(&path)?;
    let criteria: Vec<Criterion> = match criterion {
        "all" => file
            .problem
            .criteria
            .iter()
            .map(|c| c.parse())
            .collect::<Result<_, _>>()
            .map_err(anyhow::Error::msg)?,
        c => vec![c.parse().map_err(anyhow::Error::msg)?],
    };
    let options = Options {
        constraint_tolerance: Some(1e-8),
        max_iterations: Some(3000),
        ..Options::default()
    };
    let mut runs = Vec::new();
    // With --cross-check, each solve with its criterion and backend.
    let mut kept: Vec<(Criterion, optcon::Backend, optcon::Solved)> = Vec::new();
    let progress = if quiet {
        Progress::Quiet
    } else {
        Progress::Line
    };
    println!("{}", optcon::tables::solve_header());
    for &c in &criteria {
        for &b in &backends {
            if let nlp::Availability::Unavailable { reason } = b.availability() {
                println!("{b}: unavailable: {reason}");
                continue;
            }
            let case = Case {
                model: &file,
                variant: None,
                criterion: c,
                backend: b,
                grid,
                starts: 1,
                options: options.clone(),
                progress,
                force,
            };
            match solve_case(&case) {
                Ok(s) => {
                    println!("{}", optcon::tables::solve_line(&s.run));
                    runs.push(s.run.clone());
                    if cross_check {
                        kept.push((c, b, s));
                    }
                }
                Err(e @ optcon::Error::TooLarge { .. }) => println!("refused: {e}"),
                Err(e) => return Err(e.into()),
            }
        }
    }
    let mut comparisons = compare_all(&runs, &tol);
    if cross_check {
        optcon::compare::cross_check(
            &mut comparisons,
            &kept,
            |k| &k.2.run,
            &tol,
            |(_, backend, _)| optcon::compare::tightened_tolerance(*backend, &options),
            |worse, better, tolerance| {
                let ((_, backend, _), (criterion, _, from)) = (worse, better);
                let options = optcon::compare::with_tolerance(*backend, &options, tolerance);
                let case = Case {
                    model: &file,
                    variant: None,
                    criterion: *criterion,
                    backend: *backend,
                    grid,
                    starts: 1,
                    options,
                    progress,
                    force,
                };
                let again =
                    optcon::solve_case_from(&case, Some(from)).map_err(|e| e.to_string())?;
                println!(
                    "{}  (cross-check, from {}'s solution{})",
                    optcon::tables::solve_line(&again.run),
                    from.run.backend,
                    optcon::compare::at_tolerance(tolerance)
                );
                Ok(again.run)
            },
        );
    }
    println!("\n{}", text_report(&comparisons, &tol));
    if let Some(p) = &report {
        for f in optcon::report::write_comparison(p, &[&file], &runs, &comparisons, &tol)? {
            println!("wrote {}", f.display());
        }
    }
    if let Some(p) = &json {
        let bytes = serde_json::to_vec_pretty(
            &serde_json::json!({ "runs": runs, "comparison": comparisons }),
        )?;
        optcon::export::write_atomic(p, &bytes)?;
        println!("wrote {}", p.display());
    }
    let all_agree = comparisons
        .iter()
        .flat_map(|c| &c.pairs)
        .all(|p| p.verdict == "agree");
    Ok(if all_agree {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
