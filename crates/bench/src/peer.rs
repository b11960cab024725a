//! The bench's peer: the same transcription of the same problem built and
//! solved by CasADi with its own Ipopt, for a side-by-side race.
//!
//! The peer is `peer/casadi_tfe.py`. It gets the problem as data (sizes,
//! the chain, `E_c`, bounds, linear rows, point bands, reaction bounds, the
//! initial guess, Ipopt's options) and builds the Hermite/Gauss
//! transcription, the exact costs, the inverse dynamics, the points'
//! positions and the joints' reactions itself, in CasADi. A problem with
//! another kind of constraint would be skipped, and the bench would say so.

use anyhow::{bail, Context, Result};
use optcon::ModelDynamics;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::Command;
use tfe::Transcription;

/// The CasADi release the peer is written for and installed at.
pub const CASADI_VERSION: &str = "3.8.2";
/// Version of the problem and result files shared with the script.
const FORMAT: u32 = 1;

/// The peer's script, shipped in this crate.
pub fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("peer/casadi_tfe.py")
}

/// The script that installs the peer's Python packages.
pub fn installer() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("peer/install.sh")
}

/// The Python interpreter: `OPTCON_PYTHON`, else `python3`.
fn python() -> String {
    std::env::var("OPTCON_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// CasADi's version as Python imports it, or why it cannot.
pub fn casadi_version() -> Result<String> {
    let out = Command::new(python())
        .args(["-c", "import casadi, numpy; print(casadi.__version__)"])
        .output()
        .with_context(|| format!("running {}", python()))?;
    if !out.status.success() {
        bail!(
            "CasADi is not importable by {} ({}); install it with `make peer-deps` or pass --install-peer",
            python(),
            String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("").trim()
        );
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Runs the installer (`pip install casadi==3.8.2 numpy`).
pub fn install() -> Result<()> {
    let status = Command::new("bash")
        .arg(installer())
        .env("OPTCON_PYTHON", python())
        .status()
        .context("running the peer's installer")?;
    if !status.success() {
        bail!("the peer's installer failed ({status})");
    }
    Ok(())
}

/// The problem as the script reads it, or why the peer cannot transcribe it.
/// The start is `p.initial()`: the interpolated guess, which
/// [`optcon::solve_case_from`] restores after a warm start.
pub fn problem_file(
    p: &Transcription<ModelDynamics>,
    model: &mechanics::ModelFile,
    spec: &mechanics::file::ProblemSpec,
    ipopt_options: &[(String, nlp::NativeValue)],
    form: &str,
) -> Result<serde_json::Value> {
    // Reaction bounds: a component of a joint's reaction within bounds at
    // every collocation point.
    let reactions: Vec<_> = spec
        .reaction_bounds
        .iter()
        .filter(|r| r.enabled)
        .map(|r| {
            json!({
                "segment": r.segment,
                "component": r.component,
                "lower": r.lower,
                "upper": r.upper,
            })
        })
        .collect();
    if reactions.len() != p.n_collocation_constraints() {
        bail!("the peer transcribes reaction bounds only, and this problem has other collocation constraints");
    }
    // Point bands: a named point's coordinates held within bounds at stations.
    let mut bands = Vec::new();
    for pc in &spec.point_constraints {
        let (lower, upper) = optcon::model::band_bounds(model, spec, pc)?;
        let at = &model.chain.points[pc.point].at;
        bands.push(json!({
            "segment": at.segment,
            "local": at.local,
            "components": pc.components,
            "stations": pc.at.stations(p.grid().nt),
            "lower": lower,
            "upper": upper,
        }));
    }
    let g = p.grid();
    let d = p.dynamics();
    let chain = &d.chain;
    let segments: Vec<_> = chain
        .segments
        .iter()
        .map(|s| json!({"length": s.length, "mass": s.mass, "com": s.com, "inertia": s.inertia}))
        .collect();
    let point_masses: Vec<_> = chain
        .point_masses
        .iter()
        .map(|m| json!({"segment": m.at.segment, "local": m.at.local, "mass": m.mass}))
        .collect();
    let point_forces: Vec<_> = chain
        .point_forces
        .iter()
        .map(|f| json!({"segment": f.at.segment, "local": f.at.local, "force": f.force}))
        .collect();
    let actuation: Vec<f64> = (0..g.nd)
        .flat_map(|i| (0..g.nc).map(move |c| (i, c)))
        .map(|(i, c)| d.actuation.entry(i, c))
        .collect();
    let rows: Vec<_> = p
        .linear_rows()
        .iter()
        .map(|r| json!({"terms": r.terms, "lower": r.lower, "upper": r.upper}))
        .collect();
    let options: serde_json::Map<String, serde_json::Value> = ipopt_options
        .iter()
        .map(|(k, v)| {
            let v = match v {
                nlp::NativeValue::Str(s) => json!(s),
                nlp::NativeValue::Int(i) => json!(i),
                nlp::NativeValue::Num(x) => json!(x),
            };
            (k.clone(), v)
        })
        .collect();
    let (lower, upper) = p.variable_bounds();
    // Infinite bounds travel as null (JSON has no infinity).
    Ok(json!({
        "format": FORMAT,
        "duration": g.duration,
        "nt": g.nt,
        "nk": g.nk,
        "nd": g.nd,
        "nc": g.nc,
        "weights": p.weights(),
        "chain": {
            "angle_map": chain.angle_map,
            "angle_offset": chain.angle_offset,
            "base": chain.base,
            "gravity": chain.gravity,
            "segments": segments,
            "point_masses": point_masses,
            "point_forces": point_forces,
        },
        "actuation": actuation,
        "x_lower": lower,
        "x_upper": upper,
        "linear_rows": rows,
        "point_bands": bands,
        "reaction_bounds": reactions,
        "initial": p.initial(),
        "ipopt_options": options,
        "form": form,
        "return_solution": true,
    }))
}

/// The peer's solve as the script reports it, and as `--json` repeats it
/// in each [`PeerRun`].
#[derive(Debug, Serialize, Deserialize)]
pub struct PeerSolve {
    /// The form the NLP was handed to Ipopt in (`mx`, `thread`, `expand`,
    /// `jit`; see the script).
    pub form: String,
    /// Ipopt's return status through CasADi.
    pub status: String,
    /// Whether CasADi counts it a success.
    pub success: bool,
    /// Ipopt iterations.
    pub iterations: i64,
    /// Building the symbolic problem and the solver (s).
    pub build_s: f64,
    /// The solver call (s).
    pub solve_s: f64,
    /// Objective.
    pub objective: f64,
    /// Unknowns.
    pub n_vars: usize,
    /// Constraint rows.
    pub n_constraints: usize,
    /// Jacobian non-zeros, where CasADi tells.
    pub jac_nnz: Option<usize>,
    /// Hessian non-zeros (one triangle), where CasADi tells.
    pub hess_nnz: Option<usize>,
    /// Peak resident memory of the peer's process (MiB).
    pub peak_rss_mib: f64,
}

/// What the script replies.
#[derive(Debug, Deserialize)]
pub struct Reply {
    format: u32,
    /// CasADi's version.
    pub casadi: String,
    /// The solve.
    #[serde(flatten)]
    pub solve: PeerSolve,
    /// The solution, in optcon's layout.
    pub z: Option<Vec<f64>>,
}

/// Solves the problem file with the peer in a child process.
pub fn solve(problem: &serde_json::Value, dir: &Path) -> Result<Reply> {
    let path = dir.join(format!(
        "peer-problem-{}.json",
        problem["nt"].as_u64().unwrap_or(0)
    ));
    optcon::export::write_atomic(&path, &serde_json::to_vec(problem)?)
        .with_context(|| format!("writing {}", path.display()))?;
    let out = Command::new(python())
        .arg(script())
        .arg(&path)
        .output()
        .with_context(|| format!("running {} {}", python(), script().display()))?;
    if !out.status.success() {
        bail!(
            "the CasADi peer failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let reply: Reply = serde_json::from_slice(&out.stdout).context("reading the peer's reply")?;
    if reply.format != FORMAT {
        bail!(
            "the peer replied in format {}, expected {FORMAT}",
            reply.format
        );
    }
    Ok(reply)
}

/// One race: our solve and the peer's on the same problem.
#[derive(Debug, Serialize)]
pub struct PeerRun {
    /// `"casadi"`.
    pub peer: String,
    /// The peer's version.
    pub version: String,
    /// Model name.
    pub model: String,
    /// Variant name, absent for the base problem.
    pub variant: Option<String>,
    /// Criterion.
    pub criterion: String,
    /// N_t.
    pub nt: usize,
    /// N_k.
    pub nk: usize,
    /// The peer's solve (its fields appear at this level in `--json`).
    #[serde(flatten)]
    pub solve: PeerSolve,
    /// The peer's build and solve time (s).
    pub total_s: f64,
    /// Our iterations.
    pub ours_iterations: usize,
    /// Our build time (s).
    pub ours_build_s: f64,
    /// Our solve time (s).
    pub ours_solve_s: f64,
    /// Our total (s).
    pub ours_total_s: f64,
    /// With continuation: our totals summed over this and every coarser level (s).
    pub ours_cumulative_s: Option<f64>,
    /// Ours / peer's build time.
    pub ratio_build: f64,
    /// Ours / peer's solve time.
    pub ratio_solve: f64,
    /// Ours / peer's total.
    pub ratio_total: f64,
    /// With continuation: our cumulative total / the peer's cold total.
    pub ratio_cumulative: Option<f64>,
    /// |ours − peer's| / max(|ours|, 1e-12).
    pub objective_rel_diff: f64,
    /// Largest |q − q_peer| or |q̇ − q̇_peer| over the stations.
    pub max_state_diff: Option<f64>,
    /// Objectives within the agreement tolerance, both converged.
    pub agree: bool,
}

/// The peer, checked and ready: its version, our Ipopt options, a scratch folder.
pub struct Race {
    form: String,
    ipopt_options: Vec<(String, nlp::NativeValue)>,
    dir: PathBuf,
}

impl Race {
    /// Installs the peer when asked, checks that it imports, and takes our
    /// Ipopt options for `options`.
    pub fn prepare(
        install_first: bool,
        form: &str,
        backends: &[optcon::Backend],
        options: &nlp::Options,
    ) -> Result<Race> {
        if !backends.contains(&optcon::Backend::Ipopt) {
            bail!("--peer races our Ipopt solves: add ipopt to --backend");
        }
        if install_first {
            install()?;
        }
        let version = casadi_version()?;
        if version != CASADI_VERSION {
            println!(
                "peer casadi: version {version} found, the peer is written for {CASADI_VERSION}"
            );
        }
        println!(
            "peer casadi: CasADi {version}, form {form} ({})",
            script().display()
        );
        let ipopt_options = ipopt_options(options)?;
        let dir = std::env::temp_dir().join(format!("optcon-peer-{}", std::process::id()));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(Race {
            form: form.to_string(),
            ipopt_options,
            dir,
        })
    }

    /// Races the peer on the problem of our solve `s`: the peer starts cold
    /// from the problem's interpolated guess, our cold start. `cumulative` is
    /// our time over all continuation levels so far. An error: the peer
    /// does not take this problem, or failed.
    pub fn run(
        &self,
        s: &optcon::Solved,
        model: &mechanics::ModelFile,
        spec: &mechanics::file::ProblemSpec,
        cumulative: Option<f64>,
        tol: &optcon::compare::Tolerances,
    ) -> Result<PeerRun> {
        // The constraint tolerance our solve was given (raised to the rows'
        // round-off floor on fine grids), so both solve the same problem.
        let mut options = self.ipopt_options.clone();
        if let Some(t) = s.run.constraint_tolerance {
            for (name, value) in options.iter_mut() {
                if name == "constr_viol_tol" {
                    *value = nlp::NativeValue::Num(t);
                }
            }
        }
        let file = problem_file(&s.problem, model, spec, &options, &self.form)?;
        let reply = solve(&file, &self.dir)?;
        let r = &s.run;
        let nq = r.Q.len();
        let max_state_diff = reply.z.as_ref().filter(|z| z.len() >= nq).map(|z| {
            r.Q.iter()
                .zip(z)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        });
        let peer = reply.solve;
        let objective_rel_diff =
            (r.objective - peer.objective).abs() / r.objective.abs().max(1e-12);
        let ours_total = r.build_s + r.wall_s;
        let total = peer.build_s + peer.solve_s;
        Ok(PeerRun {
            peer: "casadi".into(),
            version: reply.casadi,
            model: r.model.clone(),
            variant: r.variant.clone(),
            criterion: r.criterion.clone(),
            nt: r.nt,
            nk: r.nk,
            agree: peer.success && r.succeeded() && objective_rel_diff <= tol.objective,
            ratio_build: r.build_s / peer.build_s,
            ratio_solve: r.wall_s / peer.solve_s,
            total_s: total,
            solve: peer,
            ours_iterations: r.iterations,
            ours_build_s: r.build_s,
            ours_solve_s: r.wall_s,
            ours_total_s: ours_total,
            ours_cumulative_s: cumulative,
            ratio_total: ours_total / total,
            ratio_cumulative: cumulative.map(|c| c / total),
            objective_rel_diff,
            max_state_diff,
        })
    }
}

impl Drop for Race {
    fn drop(&mut self) {
        if std::env::var_os("OPTCON_PEER_KEEP").is_none() {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

#[cfg(feature = "ipopt")]
fn ipopt_options(options: &nlp::Options) -> Result<Vec<(String, nlp::NativeValue)>> {
    optcon::backends::ipopt_options(options).map_err(anyhow::Error::msg)
}

#[cfg(not(feature = "ipopt"))]
fn ipopt_options(_: &nlp::Options) -> Result<Vec<(String, nlp::NativeValue)>> {
    bail!("--peer needs the bench built with the `ipopt` feature")
}

/// One line under our solve: the peer's result and the ratios.
pub fn print_line(r: &PeerRun) {
    println!(
        "    peer casadi: {} in {} iterations, build {:.3} s + solve {:.3} s; objective {:.8e} (rel. diff {:.1e}{}); ours/casadi: build {:.3}, solve {:.3}, total {:.3}{}",
        r.solve.status,
        r.solve.iterations,
        r.solve.build_s,
        r.solve.solve_s,
        r.solve.objective,
        r.objective_rel_diff,
        r.max_state_diff.map_or(String::new(), |d| format!(", states {d:.1e}")),
        r.ratio_build,
        r.ratio_solve,
        r.ratio_total,
        r.ratio_cumulative.map_or(String::new(), |c| format!(", all levels {c:.3}")),
    );
}

/// The race table: ours and the peer's side by side, per case and grid.
pub fn print_race(runs: &[PeerRun]) {
    println!("\nrace against CasADi + Ipopt (same transcription, same start, same Ipopt options; times in s; ratio = ours / CasADi)");
    println!(
        "  {:<20} {:<13} {:<4} {:>6} | {:>5} {:>8} {:>8} {:>8} | {:>5} {:>8} {:>8} {:>8} | {:>7} {:>7} {:>7} {:>7} | {:>8} agree",
        "model", "variant", "crit", "N_t", "iter", "build", "solve", "total", "iter", "build", "solve", "total",
        "build", "solve", "total", "levels", "obj_diff"
    );
    println!(
        "  {:<20} {:<13} {:<4} {:>6} | {:^32} | {:^32} | {:^31} |",
        "", "", "", "", "optcon", "casadi", "ratio"
    );
    for r in runs {
        println!(
            "  {:<20} {:<13} {:<4} {:>6} | {:>5} {:>8.3} {:>8.3} {:>8.3} | {:>5} {:>8.3} {:>8.3} {:>8.3} | {:>7.3} {:>7.3} {:>7.3} {:>7} | {:>8.1e} {}",
            r.model,
            r.variant.as_deref().unwrap_or("-"),
            r.criterion,
            r.nt,
            r.ours_iterations,
            r.ours_build_s,
            r.ours_solve_s,
            r.ours_total_s,
            r.solve.iterations,
            r.solve.build_s,
            r.solve.solve_s,
            r.total_s,
            r.ratio_build,
            r.ratio_solve,
            r.ratio_total,
            r.ratio_cumulative.map_or("-".into(), |c| format!("{c:.3}")),
            r.objective_rel_diff,
            if r.agree { "yes" } else { "NO" }
        );
    }
}
