//! What `optcon solve --out` writes for biomechanics tools: OpenSim's motion
//! (`motion.mot`) and storage (`states.sto`) files in degrees, and the
//! points' paths (`points.csv`), read back and checked against the solution.

mod common;
use common::{model, options};
use optcon::export::{read_mot, trajectory, write_solution, SolutionFile, Trajectory};
use optcon::progress::Progress;
use optcon::{solve_case, Backend, Case, GridOverride};
use tfe::Criterion;

/// Relative agreement to 1e-9 (absolute near zero).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1e-6)
}

/// The sagittal arm on a small grid, solved by the pure-Rust SQP, written
/// into a fresh folder; returns the folder, the trajectory, the written paths
/// and the points' series.
fn solved_and_written(
    tag: &str,
) -> (
    std::path::PathBuf,
    Trajectory,
    Vec<std::path::PathBuf>,
    optcon::derived::Series,
) {
    let m = model("arm_sagittal");
    let case = Case {
        model: &m,
        variant: None,
        criterion: Criterion::Cc,
        backend: Backend::Sqp,
        grid: GridOverride {
            nt: Some(8),
            nk: Some(9),
        },
        starts: 1,
        options: options(),
        progress: Progress::Quiet,
        force: false,
    };
    let solved = solve_case(&case).unwrap();
    let tr = trajectory(&m, &solved.problem, &solved.solution.x);
    let dir = std::env::temp_dir().join(format!("optcon-export-{tag}-{}", std::process::id()));
    let file = SolutionFile {
        model_file: "models/arm_sagittal.toml".into(),
        run: &solved.run,
        versions: String::new(),
        trajectory: tr.clone(),
        series: &solved.series,
    };
    let paths = write_solution(&dir, &file).unwrap();
    (dir, tr, paths, solved.series)
}

#[test]
fn motion_and_states_files_round_trip_in_degrees() {
    let (dir, tr, paths, _) = solved_and_written("mot");
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "solution.json",
            "states.csv",
            "controls.csv",
            "motion.mot",
            "states.sto",
            "points.csv"
        ]
    );
    for p in &paths {
        assert!(p.exists(), "{}", p.display());
    }
    // The files scripts already read keep their columns.
    let csv = std::fs::read_to_string(dir.join("states.csv")).unwrap();
    assert!(csv.starts_with(
        "time [s],elbow q [rad],elbow qdot [rad/s],elbow qddot [rad/s^2],shoulder q [rad]"
    ));

    let text = std::fs::read_to_string(dir.join("motion.mot")).unwrap();
    let header: Vec<&str> = text.lines().take(7).collect();
    assert_eq!(
        header,
        [
            "arm_sagittal_cc",
            "version=1",
            "nRows=9",
            "nColumns=3",
            "inDegrees=yes",
            "endheader",
            "time\telbow\tshoulder"
        ]
    );
    let mot = read_mot(&text).unwrap();
    assert!(mot.in_degrees);
    assert_eq!(mot.labels, ["time", "elbow", "shoulder"]);
    assert_eq!(mot.rows.len(), tr.time.len());
    for (j, row) in mot.rows.iter().enumerate() {
        assert!(close(row[0], tr.time[j]));
        for i in 0..2 {
            assert!(
                close(row[1 + i].to_radians(), tr.q[j][i]),
                "station {j}, coordinate {i}: {} deg against {} rad",
                row[1 + i],
                tr.q[j][i]
            );
        }
    }
    // The arm ends flexed: some angle is tens of degrees, so a missing
    // conversion would show.
    assert!(mot
        .rows
        .iter()
        .any(|r| r[1].abs() > 10.0 || r[2].abs() > 10.0));

    let sto = read_mot(&std::fs::read_to_string(dir.join("states.sto")).unwrap()).unwrap();
    assert!(sto.in_degrees);
    assert_eq!(
        sto.labels,
        ["time", "elbow", "shoulder", "elbow_u", "shoulder_u"]
    );
    for (j, row) in sto.rows.iter().enumerate() {
        for i in 0..2 {
            assert!(close(row[1 + i].to_radians(), tr.q[j][i]));
            assert!(close(row[3 + i].to_radians(), tr.qdot[j][i]));
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_malformed_motion_file_is_an_error() {
    let (dir, _, _, _) = solved_and_written("bad");
    let text = std::fs::read_to_string(dir.join("motion.mot")).unwrap();
    assert!(read_mot(&text).is_ok());
    let no_end = text.replace("endheader\n", "");
    assert!(read_mot(&no_end)
        .unwrap_err()
        .to_string()
        .contains("endheader"));
    let rows = text.replace("nRows=9", "nRows=10");
    assert!(read_mot(&rows).unwrap_err().to_string().contains("nRows"));
    let cols = text.replace("nColumns=3", "nColumns=2");
    assert!(read_mot(&cols)
        .unwrap_err()
        .to_string()
        .contains("nColumns"));
    let short: String = text
        .lines()
        .take(text.lines().count() - 1)
        .collect::<Vec<_>>()
        .join("\n");
    assert!(read_mot(&short).is_err(), "a row fewer than nRows");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn points_file_has_every_named_point_and_the_centre_of_mass() {
    let (dir, tr, _, series) = solved_and_written("points");
    let text = std::fs::read_to_string(dir.join("points.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 4 * 3, "{header:?}");
    assert_eq!(header[0], "time [s]");
    for (k, name) in ["elbow", "wrist", "com"].iter().enumerate() {
        assert_eq!(
            header[1 + 4 * k..5 + 4 * k],
            [
                format!("{name} x [m]"),
                format!("{name} y [m]"),
                format!("{name} vx [m/s]"),
                format!("{name} vy [m/s]")
            ]
        );
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), tr.time.len());
    let wrist = &series.points["wrist"];
    for (j, r) in rows.iter().enumerate() {
        assert!(close(r[0], tr.time[j]));
        assert!(close(r[5], wrist.x[j]) && close(r[8], wrist.vy[j]));
        assert!(close(r[9], series.com.x[j]) && close(r[12], series.com.vy[j]));
        // The wrist is a forearm's length (0.32 m) from the elbow.
        let d = (r[5] - r[1]).hypot(r[6] - r[2]);
        assert!((d - 0.32).abs() < 1e-9, "station {j}: {d}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
