//! Writing a solution: JSON and CSV, each written atomically (a temporary
//! file in the same folder, then a rename), so a reader never sees half a file.

use crate::model::ModelDynamics;
use crate::run::Run;
use mechanics::ModelFile;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use tfe::{Kind, Transcription};

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// The trajectory at every station and control station.
#[derive(Debug, Clone, Serialize)]
pub struct Trajectory {
    /// Coordinate names.
    pub coordinates: Vec<String>,
    /// Control names.
    pub controls: Vec<String>,
    /// Control units.
    pub control_units: Vec<String>,
    /// Station times (s).
    pub time: Vec<f64>,
    /// `q[station][coordinate]` (rad or m).
    pub q: Vec<Vec<f64>>,
    /// `q̇[station][coordinate]`.
    pub qdot: Vec<Vec<f64>>,
    /// `q̈[station][coordinate]`: Hermite accelerations jump at stations, so
    /// interior stations carry the mean of the two adjacent intervals' values
    /// and the end stations the one-sided value.
    pub qddot: Vec<Vec<f64>>,
    /// Control station times (s).
    pub control_time: Vec<f64>,
    /// `c[control station][control]`.
    pub c: Vec<Vec<f64>>,
}

/// Samples a solution `z` at the stations.
pub fn trajectory(model: &ModelFile, p: &Transcription<ModelDynamics>, z: &[f64]) -> Trajectory {
    let g = *p.grid();
    let h = g.h();
    let mut t = Trajectory {
        coordinates: model.chain.coordinates.clone(),
        controls: model.actuation.names.clone(),
        control_units: model.actuation.units.clone(),
        time: Vec::new(),
        q: Vec::new(),
        qdot: Vec::new(),
        qddot: Vec::new(),
        control_time: Vec::new(),
        c: Vec::new(),
    };
    for j in 0..=g.nt {
        let time = g.station_time(j);
        t.time.push(time);
        t.q.push((0..g.nd).map(|i| z[g.q(j, i, Kind::Value)]).collect());
        t.qdot
            .push((0..g.nd).map(|i| z[g.q(j, i, Kind::Rate)]).collect());
        let eps = 1e-9 * h;
        let acc = match j {
            0 => p.state_at(z, time + eps).2,
            j if j == g.nt => p.state_at(z, time - eps).2,
            _ => {
                let (l, r) = (p.state_at(z, time - eps).2, p.state_at(z, time + eps).2);
                l.iter().zip(&r).map(|(a, b)| 0.5 * (a + b)).collect()
            }
        };
        t.qddot.push(acc);
    }
    for k in 0..g.nk {
        t.control_time.push(g.control_time(k));
        t.c.push((0..g.nc).map(|c| z[g.c(k, c)]).collect());
    }
    t
}

/// Everything `optcon solve` writes as JSON.
#[derive(Debug, Clone, Serialize)]
pub struct SolutionFile<'a> {
    /// The model file it came from.
    pub model_file: String,
    /// Solver statistics, costs, Q and C (the bench's record).
    pub run: &'a Run,
    /// Native library versions of the backend.
    pub versions: String,
    /// The trajectory at the stations.
    pub trajectory: Trajectory,
    /// Model-specific time series (angles, points, centre of mass, reactions, muscles).
    pub series: &'a crate::derived::Series,
}

fn csv_line(values: impl IntoIterator<Item = f64>) -> String {
    let v: Vec<String> = values.into_iter().map(|x| format!("{x:.12e}")).collect();
    v.join(",")
}

/// Writes `solution.json`, `states.csv` and `controls.csv` into `dir`.
pub fn write_solution(dir: &Path, file: &SolutionFile) -> std::io::Result<Vec<PathBuf>> {
    let tr = &file.trajectory;
    let json = serde_json::to_vec_pretty(file).map_err(std::io::Error::other)?;
    let json_path = dir.join("solution.json");
    write_atomic(&json_path, &json)?;

    let mut states = String::from("time [s]");
    for c in &tr.coordinates {
        states += &format!(",{c} q [rad],{c} qdot [rad/s],{c} qddot [rad/s^2]");
    }
    states.push('\n');
    for j in 0..tr.time.len() {
        let row = std::iter::once(tr.time[j]).chain(
            (0..tr.coordinates.len()).flat_map(|i| [tr.q[j][i], tr.qdot[j][i], tr.qddot[j][i]]),
        );
        states += &csv_line(row);
        states.push('\n');
    }
    let states_path = dir.join("states.csv");
    write_atomic(&states_path, states.as_bytes())?;

    let mut controls = String::from("time [s]");
    for (c, u) in tr.controls.iter().zip(&tr.control_units) {
        controls += &format!(",{c} [{u}]");
    }
    controls.push('\n');
    for k in 0..tr.control_time.len() {
        controls += &csv_line(std::iter::once(tr.control_time[k]).chain(tr.c[k].iter().copied()));
        controls.push('\n');
    }
    let controls_path = dir.join("controls.csv");
    write_atomic(&controls_path, controls.as_bytes())?;
    Ok(vec![json_path, states_path, controls_path])
}
