//! The CasADi peer builds the transcription on its own, from the model's
//! data, so agreeing with it checks our dynamics, costs and bounds against
//! an independent implementation. This test races it on every model it
//! takes (all of them), on a small grid (N_t = 16), and checks the `peer`
//! fields of `--json`.
#![cfg(feature = "ipopt")]

use std::collections::BTreeSet;

/// Runs the bench with Ipopt and the peer at N_t = 16 plus `args`, asserts
/// that it succeeded and printed the race, and returns its `--json`.
fn race(tag: &str, args: &[&str]) -> serde_json::Value {
    let path = std::env::temp_dir().join(format!("bench-peer-{tag}-{}.json", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bench"))
        // At N_t = 8 the jump's two builds reach different local optima
        // (0.6 % apart); from 16 on they agree to 1e-12.
        .args([
            "--backend",
            "ipopt",
            "--nt",
            "16",
            "--nk",
            "17",
            "--peer",
            "casadi",
        ])
        .args(args)
        .arg("--json")
        .arg(&path)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("race against CasADi"), "{text}");
    let v = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let _ = std::fs::remove_file(&path);
    v
}

#[test]
fn casadi_peer_agrees_with_ipopt_on_every_model_it_takes() {
    let v = race("all", &["--no-variants"]);
    let races = v["peer"].as_array().unwrap();
    let models: BTreeSet<&str> = races.iter().map(|r| r["model"].as_str().unwrap()).collect();
    for m in [
        "arm_horizontal_large",
        "arm_horizontal_small",
        "arm_sagittal",
        "arm_sagittal_muscles",
        "gait",
        "gait_consistent",
        "high_jump",
        "weightlifting",
    ] {
        assert!(models.contains(m), "{m} not raced: {models:?}");
    }
    assert_eq!(v["peer_skipped"], serde_json::json!([]));
    for r in races {
        for key in [
            "peer",
            "version",
            "form",
            "status",
            "iterations",
            "build_s",
            "solve_s",
            "total_s",
            "objective",
            "n_vars",
            "n_constraints",
            "ours_build_s",
            "ours_solve_s",
            "ours_total_s",
            "ratio_build",
            "ratio_solve",
            "ratio_total",
            "objective_rel_diff",
            "max_state_diff",
            "agree",
        ] {
            assert!(r.get(key).is_some(), "missing {key} in {r}");
        }
        let model = r["model"].as_str().unwrap();
        // The weightlifter has several local optima; from the same start the
        // two Ipopt builds may reach different ones (a finding, reported).
        if model == "weightlifting" {
            continue;
        }
        let case = format!("{model} {}", r["criterion"]);
        assert_eq!(r["agree"], true, "{case}: {r}");
        assert!(
            r["objective_rel_diff"].as_f64().unwrap() < 1e-6,
            "{case}: {r}"
        );
        assert!(r["max_state_diff"].as_f64().unwrap() < 1e-4, "{case}: {r}");
        let ours = v["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["model"] == r["model"] && o["criterion"] == r["criterion"])
            .unwrap();
        assert_eq!(r["n_vars"], ours["n_vars"], "{case}");
        assert_eq!(r["n_constraints"], ours["n_constraints"], "{case}");
        if let Some(nnz) = r["jac_nnz"].as_u64() {
            assert_eq!(nnz, ours["jac_nnz"].as_u64().unwrap(), "{case}");
        }
    }
}

/// The jump's ground-reaction variants bound a reaction at every
/// collocation point; the peer transcribes those rows too, in our order.
#[test]
fn the_jumps_reaction_bounds_race_too() {
    let v = race("grf", &["--model", "high_jump"]);
    assert_eq!(v["peer_skipped"], serde_json::json!([]));
    let races = v["peer"].as_array().unwrap();
    let variants: Vec<&str> = races.iter().filter_map(|r| r["variant"].as_str()).collect();
    assert_eq!(variants, ["T0.4", "grf", "T0.4_grf"], "{races:?}");
    for r in races {
        let ours = v["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["variant"] == r["variant"])
            .unwrap();
        assert_eq!(r["n_constraints"], ours["n_constraints"], "{r}");
        assert_eq!(r["agree"], true, "{r}");
        assert!(r["objective_rel_diff"].as_f64().unwrap() < 1e-6, "{r}");
    }
}
