//! Pictures of solutions as self-contained HTML pages:
//!
//! - [`solve_page`]: one solve (`optcon solve --out DIR` writes `DIR/report.html`);
//! - [`compare_page`]: several criteria or backends overlaid, with the
//!   comparison tables and the disagreements marked (`optcon compare
//!   --report DIR`, `bench --report DIR`);
//! - [`sweep_page`]: a parameter study, cost against the swept parameter
//!   and the controls of every case (`optcon sweep` writes `DIR/sweep.html`).
//!
//! The pictures are drawn by the `report` crate from plain data; this module
//! samples the solutions and chooses what to show from the model file (its
//! named points, outputs and actuators), so no model has code of its own.

mod overlay;
mod solve;

pub use overlay::{compare_page, sweep_page, SweepCase};
pub use solve::solve_page;

use report::html::{Block, Cell, Page};

/// Writes `page` as `DIR/<name>` atomically and returns the path.
pub fn write_page(
    dir: &std::path::Path,
    name: &str,
    page: &Page,
) -> std::io::Result<std::path::PathBuf> {
    let path = dir.join(name);
    crate::export::write_atomic(&path, page.render().as_bytes())?;
    Ok(path)
}

/// What `--report PATH` asks for: `Ok(false)` for a Markdown file
/// (`FILE.md`, as before the pages existed), `Ok(true)` for a folder of pages
/// (a path without an extension, or an existing folder); any other path is
/// refused, so that a misspelt file name does not silently become a folder.
pub fn report_is_folder(path: &std::path::Path) -> Result<bool, String> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("md") => Ok(false),
        _ if path.is_dir() => Ok(true),
        None => Ok(true),
        Some(e) => Err(format!(
            "--report {}: expected FILE.md (the Markdown comparison) or a folder without an extension (the HTML pages), not a .{e} file",
            path.display()
        )),
    }
}

/// Writes a comparison where `--report PATH` asks ([`report_is_folder`]):
/// `FILE.md` gets the Markdown report alone; a folder gets
/// `comparison.html` (the overlays) and `comparison.md`. Returns the files
/// written.
pub fn write_comparison(
    path: &std::path::Path,
    models: &[&mechanics::ModelFile],
    runs: &[crate::Run],
    comparisons: &[crate::compare::Comparison],
    tol: &crate::compare::Tolerances,
) -> std::io::Result<Vec<std::path::PathBuf>> {
    let markdown = crate::compare::markdown_report(comparisons, tol);
    let folder = report_is_folder(path)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    if !folder {
        crate::export::write_atomic(path, markdown.as_bytes())?;
        return Ok(vec![path.to_path_buf()]);
    }
    let html = write_page(
        path,
        "comparison.html",
        &compare_page(models, runs, comparisons, tol),
    )?;
    let md = path.join("comparison.md");
    crate::export::write_atomic(&md, markdown.as_bytes())?;
    Ok(vec![html, md])
}

fn table(header: &[&str], rows: Vec<Vec<Cell>>) -> Block {
    Block::Table {
        header: header.iter().map(|h| h.to_string()).collect(),
        rows,
    }
}

fn degrees(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Values of the cubic Hermite interpolant of stations `(q, q̇)` (thesis
/// ordering, per station q1, q̇1, q2, q̇2, …) at `per` points per interval:
/// `(t, q[coordinate][sample])`.
pub fn hermite_samples(
    states: &[f64],
    nd: usize,
    duration: f64,
    per: usize,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let per = per.max(1);
    let stride = 2 * nd;
    let nt = (states.len() / stride.max(1)).saturating_sub(1);
    let h = duration / nt.max(1) as f64;
    let mut t = Vec::new();
    let mut q = vec![Vec::new(); nd];
    for j in 0..nt {
        let last = if j + 1 == nt { per } else { per - 1 };
        for k in 0..=last {
            let xi = k as f64 / per as f64;
            let (x2, x3) = (xi * xi, xi * xi * xi);
            let basis = [
                1.0 - 3.0 * x2 + 2.0 * x3,
                xi - 2.0 * x2 + x3,
                3.0 * x2 - 2.0 * x3,
                x3 - x2,
            ];
            t.push((j as f64 + xi) * h);
            for (i, qi) in q.iter_mut().enumerate() {
                let at = |s: usize, d: usize| states[s * stride + 2 * i + d];
                qi.push(
                    basis[0] * at(j, 0)
                        + h * basis[1] * at(j, 1)
                        + basis[2] * at(j + 1, 0)
                        + h * basis[3] * at(j + 1, 1),
                );
            }
        }
    }
    (t, q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_path_is_a_markdown_file_or_a_folder() {
        use std::path::Path;
        assert_eq!(report_is_folder(Path::new("out/comparison.md")), Ok(false));
        assert_eq!(report_is_folder(Path::new("out/REPORT.MD")), Ok(false));
        assert_eq!(report_is_folder(Path::new("out/bench")), Ok(true));
        assert_eq!(report_is_folder(Path::new(".")), Ok(true));
        let e = report_is_folder(Path::new("out/report.txt")).unwrap_err();
        assert!(e.contains("FILE.md") && e.contains(".txt"), "{e}");
    }

    #[test]
    fn hermite_samples_reproduce_a_cubic() {
        // q(t) = t³ − t on [0, 2], two intervals: stations (q, q̇) at t = 0, 1, 2.
        let f = |t: f64| t * t * t - t;
        let df = |t: f64| 3.0 * t * t - 1.0;
        // Two coordinates, interleaved per station as (q1, q̇1, q2, q̇2).
        let g = |t: f64| 0.5 - 2.0 * t * t;
        let dg = |t: f64| -4.0 * t;
        let states: Vec<f64> = [0.0, 1.0, 2.0]
            .iter()
            .flat_map(|&t| [f(t), df(t), g(t), dg(t)])
            .collect();
        let (t, q) = hermite_samples(&states, 2, 2.0, 4);
        assert_eq!(t.len(), 9);
        for (k, t) in t.iter().enumerate() {
            assert!((q[0][k] - f(*t)).abs() < 1e-12, "q1 at {t}");
            assert!((q[1][k] - g(*t)).abs() < 1e-12, "q2 at {t}");
        }
    }
}
