//! The `optcon` command line: solve writes its files; check reports errors
//! with file, line and field.

use std::process::Command;

fn optcon() -> Command {
    Command::new(env!("CARGO_BIN_EXE_optcon"))
}

#[test]
fn check_accepts_the_shipped_arm() {
    let out = optcon()
        .args(["check", "models/arm_sagittal.toml"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("198 variables, 128 constraints"), "{text}");
}

#[test]
fn check_names_file_line_and_field_of_an_error() {
    let dir = std::env::temp_dir().join(format!("optcon-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/arm_sagittal.toml"
    ))
    .unwrap();
    std::fs::write(&bad, text.replace("length = 0.32", "length = -0.32")).unwrap();
    let out = optcon()
        .args(["check", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml:") && err.contains("segment[1].length"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(feature = "ipopt")]
#[test]
fn solve_writes_json_and_csv() {
    let dir = std::env::temp_dir().join(format!("optcon-solve-{}", std::process::id()));
    let out = optcon()
        .args([
            "solve",
            "models/arm_sagittal.toml",
            "--criterion",
            "cc",
            "--backend",
            "ipopt",
            "--out",
        ])
        .arg(&dir)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("solution.json")).unwrap()).unwrap();
    assert_eq!(json["run"]["status"], "solved");
    assert!(json["versions"].as_str().unwrap().contains("MUMPS"));
    let tr = &json["trajectory"];
    assert_eq!(tr["time"].as_array().unwrap().len(), 33);
    assert_eq!(tr["qddot"].as_array().unwrap().len(), 33);
    assert_eq!(tr["c"].as_array().unwrap().len(), 33);
    for key in ["cc", "ct", "qj", "qa", "qv"] {
        assert!(json["run"]["costs"][key].as_f64().unwrap() > 0.0);
    }
    let states = std::fs::read_to_string(dir.join("states.csv")).unwrap();
    assert_eq!(states.lines().count(), 34);
    assert!(states.starts_with("time [s],elbow q [rad]"));
    let controls = std::fs::read_to_string(dir.join("controls.csv")).unwrap();
    assert!(controls
        .lines()
        .next()
        .unwrap()
        .contains("shoulder_torque [N m]"));
    // The pictures: one self-contained page with the animation and the plots.
    let report = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(report.starts_with("<!DOCTYPE html>"));
    assert_eq!(report.matches("class=\"movie\"").count(), 1);
    assert!(report.matches("<svg class=\"plot\"").count() >= 4);
    assert!(!report.contains("src=\"http") && !report.contains("href=\"http"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sweep_writes_its_study_as_a_page() {
    let dir = std::env::temp_dir().join(format!("optcon-sweep-page-{}", std::process::id()));
    let out = optcon()
        .args([
            "sweep",
            "models/arm_horizontal_small.toml",
            "--backend",
            "sqp",
            "--nt",
            "8",
            "--set",
            "nk=5,9",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let page = std::fs::read_to_string(dir.join("sweep.html")).unwrap();
    // The cases' table (two rows) and, with N_k swept, the objective and
    // the force norm against N_k and each control in both cases.
    assert!(
        page.contains(">nk=5</td>") && page.contains(">nk=9</td>"),
        "{page}"
    );
    assert!(page.contains("objective against N_k"));
    assert_eq!(page.matches("<svg class=\"plot\"").count(), 4);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unknown_backend_and_criterion_are_errors() {
    let out = optcon()
        .args([
            "solve",
            "models/arm_sagittal.toml",
            "--criterion",
            "xx",
            "--out",
            "/nonexistent",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown criterion"));
}

#[cfg(feature = "ipopt")]
#[test]
fn a_sweep_writes_one_folder_per_case_and_a_rerun_skips_them() {
    let dir = std::env::temp_dir().join(format!("optcon-sweep-{}", std::process::id()));
    let run = || {
        optcon()
            .args([
                "sweep",
                "models/arm_sagittal.toml",
                "--set",
                "T=0.5:0.6:0.1",
                "--criterion",
                "cc",
                "--jobs",
                "2",
                "--out",
            ])
            .arg(&dir)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap()
    };
    let first = run();
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let table = String::from_utf8_lossy(&first.stdout);
    assert!(
        table.contains("T=0.5") && table.contains("T=0.6") && table.contains("solved"),
        "{table}"
    );
    for case in ["T=0.5", "T=0.6"] {
        assert!(dir.join(case).join("solution.json").exists());
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(summary["cases"].as_array().unwrap().len(), 2);
    assert_eq!(summary["cases"][1]["run"]["T"], 0.6);
    let second = run();
    let progress = String::from_utf8_lossy(&second.stderr);
    assert_eq!(
        progress.matches("already solved, skipped").count(),
        2,
        "{progress}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `optcon solve` on the sagittal arm at a small grid with the pure-Rust
/// SQP, with the extra flags; the output folder is removed.
fn solve_small(tag: &str, flags: &[&str]) -> std::process::Output {
    let dir = std::env::temp_dir().join(format!("optcon-{tag}-{}", std::process::id()));
    let out = optcon()
        .args([
            "solve",
            "models/arm_sagittal.toml",
            "--criterion",
            "cc",
            "--backend",
            "sqp",
            "--nt",
            "8",
            "--nk",
            "9",
        ])
        .args(flags)
        .arg("--out")
        .arg(&dir)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    out
}

#[test]
fn a_quiet_solve_writes_nothing_to_stderr() {
    let out = solve_small("quiet", &["--quiet"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("wrote"));
    // Without a terminal the default line is not drawn either.
    assert!(solve_small("default", &[]).stderr.is_empty());
}

#[test]
fn a_verbose_solve_prints_the_iteration_table() {
    let out = solve_small("verbose", &["-v"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let header = err
        .lines()
        .position(|l| {
            let words: Vec<&str> = l.split_whitespace().collect();
            words.first() == Some(&"iter") && words.get(1) == Some(&"objective")
        })
        .unwrap_or_else(|| panic!("no iteration header in\n{err}"));
    let rows = err
        .lines()
        .skip(header + 1)
        .filter(|l| {
            let words: Vec<&str> = l.split_whitespace().collect();
            words.len() >= 5
                && words[0].parse::<usize>().is_ok()
                && words[1].parse::<f64>().is_ok_and(f64::is_finite)
        })
        .count();
    assert!(rows >= 1, "no iteration line in\n{err}");
    // The table goes to stderr only: stdout has the result, not the table.
    assert!(!String::from_utf8_lossy(&out.stdout).contains("inf_pr"));
}

#[test]
fn quiet_and_verbose_conflict() {
    let out = solve_small("both", &["-v", "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot be used with"));
}

/// `optcon sweep` on the small horizontal arm (SQP, N_t = 8, one case at a
/// time) over N_k = `set`, into `dir`.
fn sweep_command(dir: &std::path::Path, set: &str) -> Command {
    let mut cmd = optcon();
    cmd.args([
        "sweep",
        "models/arm_horizontal_small.toml",
        "--backend",
        "sqp",
        "--nt",
        "8",
        "--set",
        set,
        "--jobs",
        "1",
        "--out",
    ])
    .arg(dir)
    .current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd
}

/// [`sweep_command`] over N_k = 5, 9, 13 with extra flags and environment variables.
fn small_sweep(
    dir: &std::path::Path,
    flags: &[&str],
    env: &[(&str, &str)],
) -> std::process::Output {
    let mut cmd = sweep_command(dir, "nk=5,9,13");
    cmd.args(flags);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

fn merge(dir: &std::path::Path) -> std::process::Output {
    optcon()
        .args(["sweep", "merge"])
        .arg(dir)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn summary_cases(path: &std::path::Path) -> Vec<String> {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["case"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_sharded_sweep_runs_each_case_once_and_merges_into_one_study() {
    let dir = std::env::temp_dir().join(format!("optcon-sweep-shards-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let first = small_sweep(&dir, &["--shard", "1/2"], &[]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert_eq!(
        summary_cases(&dir.join("shard-1-of-2.json")),
        ["nk=5", "nk=13"]
    );
    assert!(!dir.join("nk=9").exists());
    // Half the shards done: merge names what is missing and fails.
    let early = merge(&dir);
    assert_eq!(early.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&early.stderr).contains("1 of 3 cases have no result yet: nk=9"),
        "{}",
        String::from_utf8_lossy(&early.stderr)
    );
    // The second shard as a Slurm job array's second task (--array=0-1).
    let second = small_sweep(
        &dir,
        &[],
        &[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
        ],
    );
    assert!(
        second.status.success(),
        "{}",
        String::from_utf8_lossy(&second.stderr)
    );
    assert_eq!(summary_cases(&dir.join("shard-2-of-2.json")), ["nk=9"]);
    let merged = merge(&dir);
    assert!(
        merged.status.success(),
        "{}",
        String::from_utf8_lossy(&merged.stderr)
    );
    assert_eq!(
        summary_cases(&dir.join("sweep.json")),
        ["nk=5", "nk=9", "nk=13"]
    );
    assert!(dir.join("sweep.html").exists());
    // A case whose solve was interrupted is still to be solved.
    let file = dir.join("nk=9").join("solution.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
    v["run"]["status"] = "user_stop".into();
    std::fs::write(&file, serde_json::to_vec(&v).unwrap()).unwrap();
    let interrupted = merge(&dir);
    assert_eq!(interrupted.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&interrupted.stderr).contains("no result yet: nk=9"),
        "{}",
        String::from_utf8_lossy(&interrupted.stderr)
    );
    // Another sweep into the same folder is refused, and nothing is solved.
    let other = small_sweep(&dir, &["--criterion", "ct"], &[]);
    assert_eq!(other.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&other.stderr).contains("holds another sweep"),
        "{}",
        String::from_utf8_lossy(&other.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_killed_sweep_resumes_without_rewriting_finished_cases() {
    let dir = std::env::temp_dir().join(format!("optcon-sweep-killed-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    const SET: &str = "nk=5,6,7,8,9,10,11,12";
    let mut sweep = sweep_command(&dir, SET)
        .arg("--quiet")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Killed once its first case is finished.
    let first = dir.join("nk=5").join("solution.json");
    let start = std::time::Instant::now();
    while !first.exists() {
        assert!(start.elapsed().as_secs() < 60, "no case finished in 60 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    sweep.kill().unwrap();
    sweep.wait().unwrap();
    // The case being solved when the sweep died finishes on its own.
    std::thread::sleep(std::time::Duration::from_secs(2));
    let finished: Vec<(std::path::PathBuf, std::time::SystemTime, Vec<u8>)> =
        std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path().join("solution.json"))
            .filter(|p| p.exists())
            .map(|p| {
                let t = std::fs::metadata(&p).unwrap().modified().unwrap();
                let bytes = std::fs::read(&p).unwrap();
                (p, t, bytes)
            })
            .collect();
    assert!(
        !finished.is_empty() && finished.len() < 8,
        "{} finished",
        finished.len()
    );
    let again = sweep_command(&dir, SET).output().unwrap();
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let progress = String::from_utf8_lossy(&again.stderr);
    assert_eq!(
        progress.matches("already solved, skipped").count(),
        finished.len(),
        "{progress}"
    );
    for (p, t, bytes) in &finished {
        assert_eq!(
            std::fs::metadata(p).unwrap().modified().unwrap(),
            *t,
            "{} rewritten",
            p.display()
        );
        assert_eq!(&std::fs::read(p).unwrap(), bytes);
    }
    assert_eq!(summary_cases(&dir.join("sweep.json")).len(), 8);
    std::fs::remove_dir_all(&dir).ok();
}

/// `optcon solve` of the sagittal arm at N_t = 2048 with the SQP (about 50 s
/// to the end in a release build), iterations printed, into `dir`.
fn slow_solve(dir: &std::path::Path, extra: &[&str]) -> std::process::Child {
    optcon()
        .args([
            "solve",
            "models/arm_sagittal.toml",
            "--backend",
            "sqp",
            "--nt",
            "2048",
            "--nk",
            "2049",
            "-v",
            "--out",
        ])
        .arg(dir)
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

fn written_status(dir: &std::path::Path) -> (String, u64) {
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("solution.json")).unwrap()).unwrap();
    (
        v["run"]["status"].as_str().unwrap().to_string(),
        v["run"]["iterations"].as_u64().unwrap(),
    )
}

#[test]
fn ctrl_c_stops_a_solve_at_its_next_iteration_and_writes_the_last_iterate() {
    use std::io::BufRead;
    let dir = std::env::temp_dir().join(format!("optcon-interrupt-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let mut child = slow_solve(&dir, &[]);
    // Once the first iterations are printed (on standard error), Ctrl-C.
    let stderr = child.stderr.take().unwrap();
    let mut lines = std::io::BufReader::new(stderr).lines();
    let mut seen = 0;
    for line in lines.by_ref() {
        let line = line.unwrap();
        if line.trim_start().starts_with("1 ") {
            seen += 1;
            break;
        }
    }
    assert_eq!(seen, 1, "no iteration printed");
    let sent = std::time::Instant::now();
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let rest: Vec<String> = lines.map(|l| l.unwrap()).collect();
    let status = child.wait().unwrap();
    let stdout = std::io::read_to_string(child.stdout.take().unwrap()).unwrap();
    assert!(stdout.contains("user_stop"), "{stdout}");
    let took = sent.elapsed().as_secs_f64();
    assert_eq!(status.code(), Some(1), "{}", rest.join("\n"));
    assert!(took < 30.0, "{took:.1} s after Ctrl-C");
    let (written, iterations) = written_status(&dir);
    assert_eq!(written, "user_stop");
    assert!((1..20).contains(&iterations), "{iterations} iterations");
    for f in ["states.csv", "controls.csv", "motion.mot", "report.html"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_time_limit_ends_with_its_status_and_the_last_iterate_written() {
    let dir = std::env::temp_dir().join(format!("optcon-time-limit-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let child = slow_solve(&dir, &["--time-limit", "1"]);
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (written, iterations) = written_status(&dir);
    assert_eq!(written, "time_limit");
    assert!(iterations < 20, "{iterations} iterations");
    std::fs::remove_dir_all(&dir).ok();
}

/// A failed solve says why, in the backend's words: the SQP stalled at the
/// jerk criterion's round-off floor on the small horizontal arm at
/// N_t = 512.
#[test]
fn a_failed_solve_prints_its_reason() {
    let dir = std::env::temp_dir().join(format!("optcon-stalled-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let out = optcon()
        .args([
            "solve",
            "arm_horizontal_small",
            "--criterion",
            "qj",
            "--backend",
            "sqp",
            "--nt",
            "512",
            "--nk",
            "513",
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("numerical_error (stalled)")
            && text.contains(&format!(
                "\n  {} feasible iterations without progress",
                sqp::STALL_ITER
            )),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn compare_cross_checks_a_disagreement_from_the_better_solution() {
    let dir = std::env::temp_dir().join(format!("optcon-cli-cross-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("compare.json");
    let out = optcon()
        .args([
            "compare",
            "arm_sagittal",
            "--backends",
            "ipopt,sqp",
            "--criterion",
            "ct",
            "--cross-check",
            "--quiet",
            "--json",
            json.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let pair = &v["comparison"][0]["pairs"][0];
    // The exit status says whether the first solves agree; the cross-check
    // runs only where they do not.
    if pair["verdict"] == "agree" {
        assert!(out.status.success(), "{text}");
        assert!(pair["cross_check"].is_null(), "{pair}");
    } else {
        assert_eq!(out.status.code(), Some(1), "{text}");
        let x = &pair["cross_check"];
        let worse = if pair["better"] == "ipopt" {
            "sqp"
        } else {
            "ipopt"
        };
        assert_eq!(x["backend"], worse, "{pair}");
        assert_eq!(x["from"], pair["better"], "{pair}");
        // Two local optima: each backend converges at the better one.
        assert_eq!(x["verdict"], "agree", "{pair}");
        assert!(
            text.contains(&format!("cross-check: {worse} from"))
                && text.contains("cross-checks: in"),
            "{text}"
        );
        // The cross-check's own solve has its line in the solve table.
        let from = pair["better"].as_str().unwrap();
        assert!(
            text.lines().any(|l| l.contains(worse)
                && l.ends_with(&format!("(cross-check, from {from}'s solution)"))),
            "{text}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
