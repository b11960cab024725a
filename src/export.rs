//! Writing a solution: JSON, CSV and OpenSim's motion and storage formats,
//! each written atomically (a temporary file in the same folder, then a
//! rename), so a reader never sees half a file; and reading those OpenSim
//! files back ([`read_mot`]).
//!
//! The OpenSim files ([`Motion`]) have the header OpenSim's `Storage` reads
//! (version 1, the form OpenSim has written since 2.3.2):
//!
//! ```text
//! <name>
//! version=1
//! nRows=<data rows>
//! nColumns=<data columns, time included>
//! inDegrees=yes
//! endheader
//! time<TAB><label><TAB>...
//! <t><TAB><value><TAB>...
//! ```
//!
//! Every generalised coordinate of our models is an angle: the chain's only
//! configuration is its segments' absolute angles `θ = A q + θ₀` about a
//! fixed base (`mechanics::Chain`), so q is in rad and q̇ in rad/s, and the
//! OpenSim files carry them in degrees and deg/s with `inDegrees=yes`.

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

/// Writes into `dir`: `solution.json`, `states.csv` and `controls.csv` (SI
/// units, rad), `motion.mot` ([`motion`]), `states.sto` ([`states_storage`])
/// and `points.csv` ([`points_csv`]); returns their paths in that order.
/// Every file is written atomically and `solution.json` last: a folder with
/// one holds all of them (a sweep counts a case with one as finished).
pub fn write_solution(dir: &Path, file: &SolutionFile) -> std::io::Result<Vec<PathBuf>> {
    let tr = &file.trajectory;
    let json = serde_json::to_vec_pretty(file).map_err(std::io::Error::other)?;
    let json_path = dir.join("solution.json");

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

    let name = match &file.run.variant {
        Some(v) => format!("{}_{v}_{}", file.run.model, file.run.criterion),
        None => format!("{}_{}", file.run.model, file.run.criterion),
    };
    let motion_path = dir.join("motion.mot");
    write_atomic(&motion_path, motion(tr, &name).to_text().as_bytes())?;
    let sto_path = dir.join("states.sto");
    write_atomic(&sto_path, states_storage(tr, &name).to_text().as_bytes())?;
    let points_path = dir.join("points.csv");
    let points = points_csv(&tr.time, file.series)?;
    write_atomic(&points_path, points.as_bytes())?;
    write_atomic(&json_path, &json)?;
    Ok(vec![
        json_path,
        states_path,
        controls_path,
        motion_path,
        sto_path,
        points_path,
    ])
}

/// `points.csv`: one row per station, the time and then, for every named
/// point (in name order) and last for the whole-body centre of mass (`com`),
/// x, y (m) and vx, vy (m/s).
///
/// Fails (`InvalidData`) when a series does not have one value per station.
pub fn points_csv(time: &[f64], series: &crate::derived::Series) -> std::io::Result<String> {
    let all: Vec<(&str, &crate::derived::PointSeries)> = series
        .points
        .iter()
        .map(|(n, p)| (n.as_str(), p))
        .chain(std::iter::once(("com", &series.com)))
        .collect();
    let mut text = String::from("time [s]");
    for (n, p) in &all {
        let lengths = [p.x.len(), p.y.len(), p.vx.len(), p.vy.len()];
        if lengths.iter().any(|&l| l != time.len()) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "the series of {n} has {lengths:?} values (x, y, vx, vy) for {} stations",
                    time.len()
                ),
            ));
        }
        text += &format!(",{n} x [m],{n} y [m],{n} vx [m/s],{n} vy [m/s]");
    }
    text.push('\n');
    for (j, &t) in time.iter().enumerate() {
        let row = std::iter::once(t).chain(
            all.iter()
                .flat_map(|(_, p)| [p.x[j], p.y[j], p.vx[j], p.vy[j]]),
        );
        text += &csv_line(row);
        text.push('\n');
    }
    Ok(text)
}

/// Data in OpenSim's motion (`.mot`) and storage (`.sto`) format: a name,
/// column labels (the first is `time` in what we write) and rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// The name on the first header line.
    pub name: String,
    /// Whether angles are in degrees (`inDegrees=yes`); a file without the
    /// key is in radians, as OpenSim assumes for old files.
    pub in_degrees: bool,
    /// Column labels, time included.
    pub labels: Vec<String>,
    /// Rows of `labels.len()` values.
    pub rows: Vec<Vec<f64>>,
}

/// Why an OpenSim motion or storage file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct MotionError {
    /// 1-based line of the text where it went wrong.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl Motion {
    /// The values of the column `label`, if there is one.
    pub fn column(&self, label: &str) -> Option<Vec<f64>> {
        let i = self.labels.iter().position(|l| l == label)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// The file's text: the version 1 header (see the module's docs), the
    /// tab-separated labels and rows, values with 13 significant digits.
    pub fn to_text(&self) -> String {
        let mut text = format!(
            "{}\nversion=1\nnRows={}\nnColumns={}\ninDegrees={}\nendheader\n{}\n",
            self.name,
            self.rows.len(),
            self.labels.len(),
            if self.in_degrees { "yes" } else { "no" },
            self.labels.join("\t")
        );
        for row in &self.rows {
            let v: Vec<String> = row.iter().map(|x| format!("{x:.12e}")).collect();
            text += &v.join("\t");
            text.push('\n');
        }
        text
    }
}

/// `motion.mot`: time and every generalised coordinate in degrees (all our
/// coordinates are angles, see the module's docs), one row per station,
/// columns named by the coordinates.
pub fn motion(tr: &Trajectory, name: &str) -> Motion {
    coordinates_in_degrees(tr, name, false)
}

/// `states.sto`: time, every coordinate (deg), then every coordinate's rate
/// (deg/s), one row per station. The rate of coordinate `c` is labelled
/// `c_u`: OpenSim's state names before 4.0 (`<coordinate>` and
/// `<coordinate>_u`), which other tools (SCONE) write too; whether OpenSim 4
/// converts them on reading was not checked. OpenSim 4's own labels
/// (`/jointset/<joint>/<coordinate>/speed`) need the name of an OpenSim
/// joint, which our models do not have.
pub fn states_storage(tr: &Trajectory, name: &str) -> Motion {
    coordinates_in_degrees(tr, name, true)
}

/// Time and the coordinates in degrees at every station, and their rates
/// (`<coordinate>_u`, deg/s) when `rates`.
fn coordinates_in_degrees(tr: &Trajectory, name: &str, rates: bool) -> Motion {
    let mut labels: Vec<String> = std::iter::once("time".to_string())
        .chain(tr.coordinates.iter().cloned())
        .collect();
    if rates {
        labels.extend(tr.coordinates.iter().map(|c| format!("{c}_u")));
    }
    let rows = (0..tr.time.len())
        .map(|j| {
            let qdot: &[f64] = if rates { &tr.qdot[j] } else { &[] };
            std::iter::once(tr.time[j])
                .chain(tr.q[j].iter().chain(qdot).map(|x| x.to_degrees()))
                .collect()
        })
        .collect();
    Motion {
        name: name.to_string(),
        in_degrees: true,
        labels,
        rows,
    }
}

/// Reads an OpenSim motion or storage file: the name on the first line,
/// then header lines in any order up to the required `endheader` (`key=value`
/// with `nRows`, `nColumns`, `inDegrees`, `version`; the SIMM form's
/// `datarows N` and `datacolumns N`; anything else is ignored), then the
/// column labels (tab-separated, or whitespace-separated where the line has
/// no tab) and the rows. Where the header gives the number of rows or
/// columns, the data must match it.
pub fn read_mot(text: &str) -> Result<Motion, MotionError> {
    let err = |line: usize, message: String| MotionError { line, message };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
    let (_, first) = lines
        .next()
        .ok_or_else(|| err(1, "empty file".to_string()))?;
    let mut name = String::new();
    let (mut rows_declared, mut cols_declared) = (None, None);
    let mut in_degrees = false;
    let mut header = Vec::new();
    // The first line is the name, unless it is already a key or the end.
    if first.contains('=') || first.trim().eq_ignore_ascii_case("endheader") {
        header.push((1, first));
    } else {
        // OpenSim's first line is the name itself; SIMM's reads "name NAME".
        let first = first.trim();
        name = match first.split_once(char::is_whitespace) {
            Some(("name", rest)) => rest.trim().to_string(),
            _ => first.to_string(),
        };
    }
    let mut ended = false;
    let mut end_line = 1;
    for (n, line) in header.into_iter().chain(lines.by_ref()) {
        let line = line.trim();
        end_line = n;
        if line.eq_ignore_ascii_case("endheader") {
            ended = true;
            break;
        }
        let count = |value: &str| {
            value
                .trim()
                .parse::<usize>()
                .map_err(|_| err(n, format!("\"{line}\": expected a count")))
        };
        if let Some((key, value)) = line.split_once('=') {
            match key.trim() {
                "nRows" => rows_declared = Some(count(value)?),
                "nColumns" => cols_declared = Some(count(value)?),
                "inDegrees" => {
                    in_degrees = match value.trim() {
                        "yes" => true,
                        "no" => false,
                        other => {
                            return Err(err(n, format!("inDegrees={other}: expected yes or no")))
                        }
                    }
                }
                _ => {}
            }
        } else if let Some((key, value)) = line.split_once(char::is_whitespace) {
            match key {
                "datarows" => rows_declared = Some(count(value)?),
                "datacolumns" => cols_declared = Some(count(value)?),
                "name" if name.is_empty() => name = value.trim().to_string(),
                _ => {}
            }
        }
    }
    if !ended {
        return Err(err(end_line, "no endheader line".to_string()));
    }
    let mut body = lines.filter(|(_, l)| !l.trim().is_empty());
    let (label_line, label_text) = body
        .next()
        .ok_or_else(|| err(end_line + 1, "no column labels after endheader".to_string()))?;
    let labels: Vec<String> = if label_text.contains('\t') {
        label_text
            .split('\t')
            .map(|l| l.trim().to_string())
            .collect()
    } else {
        label_text.split_whitespace().map(String::from).collect()
    };
    if let Some(c) = cols_declared {
        if c != labels.len() {
            return Err(err(
                label_line,
                format!("nColumns={c} but {} column labels", labels.len()),
            ));
        }
    }
    let mut rows = Vec::new();
    let mut last_line = label_line;
    for (n, line) in body {
        last_line = n;
        let row = line
            .split_whitespace()
            .map(|x| {
                x.parse::<f64>()
                    .map_err(|_| err(n, format!("\"{x}\" is not a number")))
            })
            .collect::<Result<Vec<f64>, _>>()?;
        if row.len() != labels.len() {
            return Err(err(
                n,
                format!("{} values for {} columns", row.len(), labels.len()),
            ));
        }
        rows.push(row);
    }
    if let Some(r) = rows_declared {
        if r != rows.len() {
            return Err(err(
                last_line,
                format!("nRows={r} but {} data rows", rows.len()),
            ));
        }
    }
    Ok(Motion {
        name,
        in_degrees,
        labels,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Motion {
        Motion {
            name: "arm".into(),
            in_degrees: true,
            labels: vec!["time".into(), "elbow".into(), "shoulder".into()],
            rows: vec![vec![0.0, 1.5, -2.25e-7], vec![0.5, 90.0, 180.0]],
        }
    }

    #[test]
    fn text_round_trips() {
        let m = sample();
        let back = read_mot(&m.to_text()).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.column("shoulder"), Some(vec![-2.25e-7, 180.0]));
        assert_eq!(back.column("knee"), None);
    }

    #[test]
    fn header_keys_in_any_order_with_spaces_and_the_simm_form() {
        let text = "Coordinates\ninDegrees = no\n\nnColumns=2\nversion=1\nnRows=1\nUnits are S.I. units\nendheader\n\ntime\tq\n0\t1\n";
        let m = read_mot(text).unwrap();
        assert_eq!(m.name, "Coordinates");
        assert!(!m.in_degrees);
        assert_eq!(m.rows, vec![vec![0.0, 1.0]]);
        let simm = "name walk\ndatacolumns 2\ndatarows 2\nrange 0 1\nendheader\ntime q\n0 1\n1 2\n";
        let m = read_mot(simm).unwrap();
        assert_eq!((m.labels.len(), m.rows.len()), (2, 2));
        assert_eq!(m.name, "walk");
        let wrong = simm.replace("datarows 2", "datarows 3");
        assert!(read_mot(&wrong).is_err());
    }

    #[test]
    fn malformed_files_are_errors_with_their_line() {
        let good = sample().to_text();
        let e = read_mot(&good.replace("endheader\n", "")).unwrap_err();
        assert!(e.message.contains("endheader"), "{e}");
        let e = read_mot(&good.replace("nRows=2", "nRows=3")).unwrap_err();
        assert!(e.message.contains("nRows=3"), "{e}");
        let e = read_mot(&good.replace("nColumns=3", "nColumns=4")).unwrap_err();
        assert!(e.message.contains("nColumns=4"), "{e}");
        let e = read_mot(&good.replace("inDegrees=yes", "inDegrees=maybe")).unwrap_err();
        assert_eq!(e.line, 5);
        let e = read_mot(&good.replace("1.800000000000e2", "x")).unwrap_err();
        assert_eq!(e.line, 9, "{e}");
        assert!(read_mot(&format!("{good}1\t2\n")).is_err());
        assert!(read_mot("").is_err());
    }
}
