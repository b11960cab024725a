//! The bench's `--json` output is an interface: its field names are checked here.

/// Runs the bench with `args` and `--json path`; asserts that it succeeded.
fn bench(args: &[&str], path: &std::path::Path) -> std::process::Output {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(args)
        .arg("--json")
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs the bench with `args` (`name` tells its JSON file apart) and
/// returns its `--json` output.
fn bench_json(name: &str, args: &[&str]) -> serde_json::Value {
    let path = std::env::temp_dir().join(format!("bench-{name}-{}.json", std::process::id()));
    bench(args, &path);
    let v = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    std::fs::remove_file(&path).ok();
    v
}

/// The small horizontal arm's α_cc with Ipopt and the SQP, and `extra`.
fn small_arm_on_both(name: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "--backend",
        "ipopt,sqp",
        "--model",
        "arm_horizontal_small",
        "--criterion",
        "cc",
        "--no-variants",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    bench_json(name, &args)
}

/// Whether a fitted number in the JSON is `y`, to round-off.
fn close(x: &serde_json::Value, y: f64) -> bool {
    (x.as_f64().unwrap() - y).abs() < 1e-9
}

#[test]
fn json_has_the_documented_fields() {
    let path = std::env::temp_dir().join(format!("bench-{}.json", std::process::id()));
    let out = bench(
        &[
            "--backend",
            "ipopt",
            "--model",
            "arm_sagittal",
            "--criterion",
            "all",
        ],
        &path,
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("cost terms of each solution") && text.contains("colinearity gamma_ij"),
        "{text}"
    );
    // Progress is drawn on a terminal only, and never on standard output.
    assert!(
        !text.contains("elapsed"),
        "progress on standard output: {text}"
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&path).unwrap();
    assert!(!String::from_utf8_lossy(&bytes).contains("elapsed"));
    let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(
        runs.len(),
        6,
        "five criteria and the zero-acceleration variant"
    );
    for key in [
        "model",
        "criterion",
        "backend",
        "T",
        "nt",
        "nk",
        "n_vars",
        "n_constraints",
        "status",
        "raw_status",
        "iterations",
        "wall_s",
        "callback_s",
        "objective",
        "max_violation",
        "costs",
        "force_norm",
        "outputs",
        "Q",
        "C",
    ] {
        assert!(runs[0].get(key).is_some(), "missing {key}");
    }
    assert_eq!(runs[0]["model"], "arm_sagittal");
    assert_eq!(runs[0]["n_vars"], 198);
    assert_eq!(runs[0]["Q"].as_array().unwrap().len(), 132);
    assert_eq!(runs[0]["C"].as_array().unwrap().len(), 66);
    assert_eq!(runs[5]["variant"], "zero_end_acc");
    assert_eq!(runs[5]["status"], "infeasible");
    let col = &v["colinearity"][0];
    assert_eq!(col["criteria"].as_array().unwrap().len(), 5);
    assert_eq!(col["matrix"].as_array().unwrap().len(), 5);
    std::fs::remove_file(&path).ok();
}

#[test]
fn a_grid_fits_the_growth_of_the_time_per_iteration_and_of_the_whole_solve() {
    let v = bench_json(
        "grid",
        &[
            "--backend",
            "ipopt",
            "--model",
            "arm_horizontal_small",
            "--criterion",
            "cc",
            "--no-variants",
            "--grid",
            "16,32",
            "--quiet",
        ],
    );
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2, "{v}");
    let sc = &v["scaling"][0];
    assert_eq!(sc["nt"], serde_json::json!([16, 32]));
    // Two grids: each exponent is the slope between them.
    let wall = |k: usize| runs[k]["wall_s"].as_f64().unwrap();
    let per = |k: usize| wall(k) / runs[k]["iterations"].as_f64().unwrap();
    let slope = |a: f64, b: f64| (b / a).ln() / 2f64.ln();
    assert!(close(&sc["wall_exponent"], slope(wall(0), wall(1))), "{sc}");
    assert!(close(&sc["exponent"], slope(per(0), per(1))), "{sc}");
}

/// The SQP's grid fit splits its time per iteration into the time per
/// factorisation and the factorisations per iteration: the two slopes add
/// up to the first. Ipopt counts no factorisations: both are null.
#[test]
fn a_grid_splits_the_sqp_s_growth_into_factorisations_and_their_count() {
    let v = small_arm_on_both("grid-sqp", &["--grid", "16,32"]);
    let scaling = v["scaling"].as_array().unwrap();
    let of = |backend: &str| {
        scaling
            .iter()
            .find(|s| s["backend"] == backend)
            .unwrap_or_else(|| panic!("no {backend} fit in {v}"))
    };
    let sqp = of("sqp");
    // The SQP's run on the fit's k-th grid.
    let run = |k: usize| {
        v["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["backend"] == "sqp" && r["nt"] == sqp["nt"][k])
            .unwrap_or_else(|| panic!("no SQP run on grid {k} in {v}"))
    };
    let count = |k: usize| {
        run(k)["factorizations"].as_f64().unwrap() / run(k)["iterations"].as_f64().unwrap()
    };
    for k in 0..2 {
        assert!(
            close(&sqp["factorizations_per_iteration"][k], count(k)),
            "{sqp}"
        );
    }
    let slope = (count(1) / count(0)).ln() / 2f64.ln();
    assert!(
        close(&sqp["factorizations_per_iteration_exponent"], slope),
        "{sqp}"
    );
    let sum = sqp["factorization_exponent"].as_f64().unwrap()
        + sqp["factorizations_per_iteration_exponent"]
            .as_f64()
            .unwrap();
    assert!(close(&sqp["exponent"], sum), "{sqp}");
    let ipopt = of("ipopt");
    assert!(
        ipopt["factorizations_per_iteration_exponent"].is_null(),
        "{ipopt}"
    );
    assert_eq!(
        ipopt["factorizations_per_iteration"],
        serde_json::json!([null, null]),
        "{ipopt}"
    );
}

#[test]
fn sqp_runs_count_their_factorisations_and_qp_iterations() {
    let v = small_arm_on_both("sqp", &[]);
    let runs = v["runs"].as_array().unwrap();
    let run = |backend: &str| {
        runs.iter()
            .find(|r| r["backend"] == backend)
            .unwrap_or_else(|| panic!("no {backend} run"))
    };
    let sqp = run("sqp");
    let iterations = sqp["iterations"].as_u64().unwrap();
    // Every SQP iteration factorises at least once (the convexification's
    // inertia test) and solves at least one QP.
    assert!(
        sqp["factorizations"].as_u64().unwrap() >= iterations,
        "{sqp}"
    );
    assert!(
        sqp["qp_iterations"].as_u64().unwrap() >= iterations,
        "{sqp}"
    );
    let linear = sqp["linear_s"].as_f64().unwrap();
    assert!(linear > 0.0, "{sqp}");
    // The factorisations are a part of the linear algebra's time.
    let factor = sqp["factor_s"].as_f64().unwrap();
    assert!(factor > 0.0 && factor <= linear, "{sqp}");
    // Ipopt reports none of them: the fields are absent, not zero.
    let ipopt = run("ipopt");
    for key in ["factorizations", "qp_iterations", "linear_s", "factor_s"] {
        assert!(ipopt.get(key).is_none(), "ipopt has {key}");
    }
    // Solved once: no repeats recorded.
    assert!(sqp.get("wall_s_repeats").is_none(), "{sqp}");
}

#[test]
fn repeats_keep_the_fastest_solve_and_record_every_wall_time() {
    let v = bench_json(
        "repeat",
        &[
            "--backend",
            "sqp",
            "--model",
            "arm_horizontal_small",
            "--criterion",
            "cc",
            "--no-variants",
            "--repeat",
            "3",
            "--quiet",
        ],
    );
    let run = &v["runs"][0];
    let walls: Vec<f64> = run["wall_s_repeats"]
        .as_array()
        .unwrap_or_else(|| panic!("no wall_s_repeats: {run}"))
        .iter()
        .map(|w| w.as_f64().unwrap())
        .collect();
    assert_eq!(walls.len(), 3, "{run}");
    let least = walls.iter().fold(f64::INFINITY, |a, w| a.min(*w));
    assert_eq!(run["wall_s"].as_f64().unwrap(), least, "{run}");
    // The solves are deterministic: the repeats end alike.
    let warnings = run["warnings"].as_array().unwrap();
    assert!(
        !warnings.iter().any(|w| w
            .as_str()
            .unwrap()
            .contains("repeats did not all end alike")),
        "{run}"
    );
}

#[test]
fn a_repeat_count_of_zero_is_refused() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(["--backend", "sqp", "--repeat", "0", "--quiet"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--repeat"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_cross_check_solves_the_worse_backend_again_from_the_better_solution() {
    // The SQP held to two iterations fails from the common start; started
    // from Ipopt's solution (with its multipliers) it converges there.
    let args = [
        "--backend",
        "ipopt,sqp",
        "--model",
        "arm_sagittal",
        "--criterion",
        "cc",
        "--no-variants",
        "--option",
        "sqp:max_iter=2",
        "--quiet",
    ];
    let plain = bench_json("no-cross-check", &args);
    let pair = &plain["comparison"][0]["pairs"][0];
    assert_eq!(pair["verdict"], "one failed", "{pair}");
    assert!(pair["cross_check"].is_null(), "{pair}");
    let v = bench_json("cross-check", &[&args[..], &["--cross-check"]].concat());
    let pair = &v["comparison"][0]["pairs"][0];
    let x = &pair["cross_check"];
    assert_eq!(
        (&x["backend"], &x["from"], &x["status"], &x["verdict"]),
        (
            &serde_json::json!("sqp"),
            &serde_json::json!("ipopt"),
            &serde_json::json!("solved"),
            &serde_json::json!("agree")
        ),
        "{pair}"
    );
    let ipopt = v["runs"][0]["objective"].as_f64().unwrap();
    let again = x["objective"].as_f64().unwrap();
    assert!((again - ipopt).abs() <= 1e-6 * ipopt.abs(), "{x}");
    assert!(x["iterations"].as_u64().unwrap() <= 2, "{x}");
    // The cross-check's solve is not a run of its own.
    assert_eq!(v["runs"].as_array().unwrap().len(), 2);
    // At the case's own tolerance.
    assert!(x["tolerance"].is_null(), "{x}");
}

#[test]
fn a_cross_check_that_stops_higher_is_solved_again_at_a_tighter_tolerance() {
    // On the muscle arm's α_ct Ipopt at its default tol (1e-8) stops about
    // 6e-6 above the SQP, and again from the SQP's solution; at 1e-10 it
    // converges there.
    let args = [
        "--backend",
        "ipopt,sqp",
        "--model",
        "arm_sagittal_muscles",
        "--criterion",
        "ct",
        "--option",
        "ipopt:bound_relax_factor=0",
        "--cross-check",
        "--quiet",
    ];
    let v = bench_json("tightened-cross-check", &args);
    let pair = &v["comparison"][0]["pairs"][0];
    assert_eq!(
        (&pair["verdict"], &pair["better"]),
        (&serde_json::json!("disagree"), &serde_json::json!("sqp")),
        "{pair}"
    );
    let x = &pair["cross_check"];
    assert_eq!(
        (&x["backend"], &x["verdict"], x["tolerance"].as_f64()),
        (
            &serde_json::json!("ipopt"),
            &serde_json::json!("agree"),
            Some(1e-10)
        ),
        "{x}"
    );
    assert!(
        x["reading"].as_str().unwrap().contains("stopped early"),
        "{x}"
    );
}

#[test]
fn on_a_flat_optimum_the_better_backend_is_solved_from_the_worse_solution_too() {
    // On the sagittal arm's α_qv SLSQP ends 1.2e-7 below Ipopt with q̇
    // 4.8e-4 apart; Ipopt from SLSQP's solution goes back to its own point
    // (at 1e-10 too), and SLSQP from Ipopt's converges within the tolerances.
    let args = [
        "--backend",
        "ipopt,nlopt",
        "--model",
        "arm_sagittal",
        "--criterion",
        "qv",
        "--no-variants",
        "--option",
        "ipopt:bound_relax_factor=0",
        "--option",
        "nlopt:maxtime=120",
        "--cross-check",
        "--quiet",
    ];
    let v = bench_json("flat-cross-check", &args);
    let pair = &v["comparison"][0]["pairs"][0];
    assert_eq!(pair["verdict"], "disagree", "{pair}");
    assert!(
        pair["objective_rel_diff"].as_f64().unwrap() < 1e-6,
        "{pair}"
    );
    assert!(pair["max_dqdot"].as_f64().unwrap() > 1e-4, "{pair}");
    let x = &pair["cross_check"];
    assert_eq!(
        (&x["backend"], &x["from"], &x["verdict"]),
        (
            &serde_json::json!("nlopt"),
            &serde_json::json!("ipopt"),
            &serde_json::json!("agree")
        ),
        "{x}"
    );
    let reading = x["reading"].as_str().unwrap();
    assert!(
        reading.contains("meets both backends' convergence tests")
            && reading.contains("with its tolerance at 1e-10: disagree"),
        "{x}"
    );
}
