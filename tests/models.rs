//! The thesis' movements beyond the sagittal arm: what each model's solution
//! must show.

mod common;
use common::{model, options, reference_backend};
use optcon::{solve_case, Case, GridOverride, Solved};
use tfe::Criterion;

fn solve(name: &str, criterion: Criterion, variant: Option<&str>, starts: usize) -> Vec<Solved> {
    let m = model(name);
    let v = variant.map(|n| {
        m.problem
            .variants
            .iter()
            .find(|v| v.name == n)
            .unwrap()
            .clone()
    });
    reference_backend()
        .into_iter()
        .map(|backend| {
            let case = Case {
                model: &m,
                variant: v.as_ref(),
                criterion,
                backend,
                grid: GridOverride::default(),
                starts,
                options: options(),
                progress: optcon::progress::Progress::Quiet,
                force: false,
            };
            solve_case(&case).unwrap()
        })
        .collect()
}

#[test]
fn muscle_moments_equal_the_torques_the_motion_needs() {
    let m = model("arm_sagittal_muscles");
    for s in solve("arm_sagittal_muscles", Criterion::Cc, None, 1) {
        assert!(s.run.succeeded(), "{}", s.run.status);
        for t in s.problem.collocation_times() {
            let (q, v, a) = s.problem.state_at(&s.solution.x, t);
            let mut id = [0.0; 2];
            m.chain.inverse_dynamics(&q, &v, &a, &mut id);
            let mut moments = [0.0; 2];
            m.actuation
                .apply(&s.problem.controls_at(&s.solution.x, t), &mut moments);
            for i in 0..2 {
                assert!(
                    (id[i] - moments[i]).abs() < 1e-6,
                    "t = {t}: ID {id:?} vs E_c σ {moments:?}"
                );
            }
        }
        // Tensions within [0, 400] kPa, and the thesis' dominant muscles.
        assert!(s.run.C.iter().all(|&c| (-1e-5..=400.0 + 1e-5).contains(&c)));
        let share = |k: &str| s.run.outputs[k];
        assert!(
            share("moment_share_shoulder_DELT1") > 0.5,
            "{:?}",
            s.run.outputs
        );
        assert!(share("moment_share_elbow_BICL") > share("moment_share_elbow_BRA"));
        assert!(s.run.outputs["peak_muscle_force_DELT1"] > 0.0);
    }
}

#[test]
fn the_gait_toe_stays_in_its_band_and_inconsistent_data_are_flagged() {
    for s in solve("gait", Criterion::Ct, None, 1) {
        assert!(s.run.succeeded(), "{}", s.run.status);
        // The band, plus the constraint tolerance asked (1e-8 m).
        assert!(
            s.run.outputs["toe_excursion_max"] <= 1e-5 + 1e-8 * (1.0 + 1e-6),
            "{:?}",
            s.run.outputs
        );
        assert!(
            s.run
                .warnings
                .iter()
                .any(|w| w.contains("inconsistent data") && w.contains("toe")),
            "{:?}",
            s.run.warnings
        );
    }
    for s in solve("gait_consistent", Criterion::Ct, None, 1) {
        assert!(s.run.succeeded(), "{}", s.run.status);
        assert!(s.run.outputs["toe_excursion_max"] <= 1e-5 + 1e-8 * (1.0 + 1e-6));
        assert!(
            !s.run.warnings.iter().any(|w| w.contains("inconsistent")),
            "{:?}",
            s.run.warnings
        );
        // Knee never hyperextends; the ankle stays within ±15° of neutral.
        for j in 0..=s.problem.grid().nt {
            let q = &s.run.Q[8 * j..8 * j + 8];
            let (thigh, shank, foot) = (q[2], q[4], q[6]);
            assert!(shank - thigh <= 1e-6);
            let pi = std::f64::consts::PI;
            assert!((5.0 * pi / 12.0 - 1e-6..=7.0 * pi / 12.0 + 1e-6).contains(&(foot - shank)));
        }
    }
}

#[test]
fn the_jump_reports_liftoff_and_the_ground_force() {
    for s in solve("high_jump", Criterion::Ct, None, 1) {
        let o = &s.run.outputs;
        let vy = o["liftoff_com_vy"];
        assert!(vy > 0.0);
        assert!((o["jump_height"] - vy * vy / (2.0 * 9.81)).abs() < 1e-12);
        // As the thesis poses it the ground pulls briefly (−18 N at N_t = 32); that is reported.
        assert!(o["toe_reaction_y_min"] < 0.0, "{o:?}");
        assert!(
            s.run
                .warnings
                .iter()
                .any(|w| w.contains("ground must pull")),
            "{:?}",
            s.run.warnings
        );
    }
    for s in solve("high_jump", Criterion::Ct, Some("grf"), 1) {
        assert!(s.run.succeeded(), "{}", s.run.status);
        assert!(
            s.run.outputs["toe_reaction_y_min"] >= -1e-6,
            "{:?}",
            s.run.outputs
        );
        assert!(!s
            .run
            .warnings
            .iter()
            .any(|w| w.contains("ground must pull")));
    }
    let slow = solve("high_jump", Criterion::Ct, Some("T0.4"), 1);
    let fast = solve("high_jump", Criterion::Ct, None, 1);
    for (a, b) in slow.iter().zip(&fast) {
        assert!(a.run.T == 0.4 && b.run.T == 0.2);
        assert!(a.run.outputs["liftoff_com_vy"] < b.run.outputs["liftoff_com_vy"]);
    }
}

#[test]
fn a_joint_that_turns_through_a_revolution_is_reported() {
    // As posed (no bound on any angle), weightlifting's α_cc optimum from
    // the default start turns an arm joint through more than a revolution
    // with both backends measured (Ipopt's forearm relative to the upper arm
    // from −32.13 to 7.37 rad, the SQP's upper arm relative to the body from
    // 3.49 to 44.08); the sagittal arm's bounded elbow does not.
    let turned = |s: &Solved| s.run.warnings.iter().any(|w| w.contains("revolutions"));
    for s in solve("weightlifting", Criterion::Cc, None, 1) {
        assert!(s.run.succeeded(), "{}", s.run.status);
        assert!(turned(&s), "{:?}", s.run.warnings);
    }
    for s in solve("arm_sagittal", Criterion::Cc, None, 1) {
        assert!(s.run.succeeded(), "{}", s.run.status);
        assert!(!turned(&s), "{:?}", s.run.warnings);
    }
}

#[test]
fn a_degenerate_weightlifting_optimum_is_reported() {
    // With the final velocities free, five torques can meet the five final
    // positions while constant: Π_ct = 0. The single start finds a local
    // optimum (5828); eight starts find the degenerate one, which is reported.
    for s in solve("weightlifting", Criterion::Ct, None, 8) {
        assert!(s.run.succeeded());
        assert!(s.run.costs.ct < 1e-6, "Π_ct = {}", s.run.costs.ct);
        assert!(s.run.distinct_optima > 1);
        assert!(
            s.run
                .warnings
                .iter()
                .any(|w| w.contains("degenerate optimum")),
            "{:?}",
            s.run.warnings
        );
    }
}
