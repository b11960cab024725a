//! The optcon command line.
//!
//! - `optcon solve models/arm_sagittal.toml --criterion cc --backend ipopt --out DIR`
//!   writes `solution.json`, `states.csv` and `controls.csv` into DIR.
//! - `optcon check FILE...` validates model files (and poses their problems) without solving.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use nlp::{NativeValue, Nlp, Options};
use optcon::export::{trajectory, write_solution, SolutionFile};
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
        /// Starts of the deterministic multi-start.
        #[arg(long, default_value_t = 1)]
        starts: usize,
        /// Convergence tolerance.
        #[arg(long)]
        tol: Option<f64>,
        /// Iteration limit.
        #[arg(long, default_value_t = 3000)]
        max_iter: usize,
        /// A native option of the backend, NAME=VALUE (repeatable), e.g. mu_strategy=adaptive.
        #[arg(long = "option")]
        native: Vec<String>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Print every iteration.
        #[arg(short, long)]
        verbose: bool,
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
        Command::Solve {
            model,
            criterion,
            backend,
            variant,
            nt,
            nk,
            starts,
            tol,
            max_iter,
            native,
            out,
            verbose,
        } => {
            let backend: Backend = backend.parse().map_err(anyhow::Error::msg)?;
            let criterion: Criterion = criterion.parse().map_err(anyhow::Error::msg)?;
            let path = optcon::resolve_model(&model);
            let file = mechanics::load(&path)?;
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
            let mut options = Options {
                tolerance: tol,
                constraint_tolerance: Some(1e-8),
                max_iterations: Some(max_iter),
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
                progress: verbose,
            };
            let solved = solve_case(&case)?;
            let r = &solved.run;
            println!(
                "{} {} {}: {} ({}) after {} iterations in {:.3} s; objective {:.6e}, max violation {:.1e}",
                r.model, r.criterion, r.backend, r.status, r.raw_status, r.iterations, r.wall_s, r.objective, r.max_violation
            );
            println!(
                "  Pi_cc {:.4e}  Pi_ct {:.4e}  Pi_qj {:.4e}  Pi_qa {:.4e}  Pi_qv {:.4e}  ||c||_T {:.4}",
                r.costs.cc, r.costs.ct, r.costs.qj, r.costs.qa, r.costs.qv, r.force_norm
            );
            let versions = match backend.availability() {
                nlp::Availability::Available { versions } => versions,
                nlp::Availability::Unavailable { reason } => reason,
            };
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
            for p in write_solution(&out, &sf)? {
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
