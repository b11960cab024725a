//! Diagnostics of a solve that did not converge, at its last iterate and in
//! the model's terms: the worst violated constraints ("equilibrium of
//! elbow, interval 17, Gauss point 2: residual 3.1e-3"), the controls that
//! sit on their bounds, and a hint of what to change.

use crate::model::ModelDynamics;
use mechanics::ModelFile;
use nlp::{Nlp, StatusKind};
use tfe::Transcription;

/// How many violated rows are named.
const WORST: usize = 3;

/// The diagnostics of a solve that ended `status` at `x`; empty for a
/// success. `tolerance` is the constraint tolerance the backend had.
pub fn diagnose(
    problem: &Transcription<ModelDynamics>,
    model: &ModelFile,
    x: &[f64],
    status: StatusKind,
    tolerance: f64,
) -> Vec<String> {
    if status.is_success() {
        return Vec::new();
    }
    let names = Names::of(model);
    let mut out = Vec::new();
    let m = problem.n_constraints();
    let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
    problem.constraint_bounds(&mut gl, &mut gu);
    let mut g = vec![0.0; m];
    match problem.constraints(x, &mut g) {
        Err(e) => out.push(format!(
            "the constraints cannot be evaluated at the last iterate: {e}"
        )),
        Ok(()) => {
            let mut violated: Vec<(f64, usize)> = (0..m)
                .map(|i| ((gl[i] - g[i]).max(g[i] - gu[i]), i))
                .filter(|(v, _)| *v > tolerance || v.is_nan())
                .collect();
            violated.sort_by(|a, b| b.0.total_cmp(&a.0));
            if !violated.is_empty() {
                let worst: Vec<String> = violated
                    .iter()
                    .take(WORST)
                    .map(|&(v, i)| {
                        let side = if g[i] < gl[i] {
                            format!("below its lower bound {:.4e}", gl[i])
                        } else {
                            format!("above its upper bound {:.4e}", gu[i])
                        };
                        let what = if gl[i] == gu[i] {
                            "residual"
                        } else {
                            "violation"
                        };
                        format!(
                            "{}: {what} {v:.1e} ({side})",
                            names.rename(&problem.row_name(i))
                        )
                    })
                    .collect();
                out.push(format!(
                    "{} of {m} constraints violated beyond {tolerance:.0e}; the worst: {}",
                    violated.len(),
                    worst.join("; ")
                ));
            }
        }
    }
    // Controls on their bounds, per control.
    let grid = *problem.grid();
    let (xl, xu) = Transcription::variable_bounds(problem);
    let nq = grid.n_q();
    for c in 0..grid.nc {
        let (mut low, mut high) = (0usize, 0usize);
        for k in 0..grid.nk {
            let j = nq + k * grid.nc + c;
            let near = |b: f64| (x[j] - b).abs() <= 1e-6 * (1.0 + b.abs());
            if xl[j].is_finite() && near(xl[j]) && xl[j] < xu[j] {
                low += 1;
            }
            if xu[j].is_finite() && near(xu[j]) && xl[j] < xu[j] {
                high += 1;
            }
        }
        let name = names.control(c);
        for (count, side, bound) in [(low, "lower", xl[nq + c]), (high, "upper", xu[nq + c])] {
            if count > 0 {
                out.push(format!(
                    "{name} sits at its {side} bound ({bound}) at {count} of {} control stations",
                    grid.nk
                ));
            }
        }
    }
    out.push(
        match status {
            StatusKind::Infeasible => {
                "hint: the conditions may ask too much of the actuators: raise the bounds that are reached, lengthen T, or drop a condition"
            }
            StatusKind::IterationLimit | StatusKind::TimeLimit => {
                "hint: raise the limit, or start elsewhere (--starts N, or a coarser grid first with --continuation)"
            }
            StatusKind::Diverging => "hint: bound the unbounded coordinates or controls",
            StatusKind::EvaluationError => {
                "hint: the model gives a non-finite value at the point named above: check its data there"
            }
            // A fine grid solved cold can fail where the same grid started
            // from a coarser one's solution succeeds (the SQP on the
            // consistent gait at N_t = 512).
            _ => "hint: try another start (--starts N), a coarser grid first (--continuation with --grid), or another backend",
        }
        .to_string(),
    );
    out
}

/// The model's names for the transcription's `q1`, `qdot2`, `c1`.
pub(crate) struct Names {
    coordinates: Vec<String>,
    controls: Vec<String>,
}

impl Names {
    pub(crate) fn of(model: &ModelFile) -> Names {
        Names {
            coordinates: model.chain.coordinates.clone(),
            controls: model.actuation.names.clone(),
        }
    }

    fn control(&self, c: usize) -> String {
        self.controls
            .get(c)
            .cloned()
            .unwrap_or_else(|| format!("c{}", c + 1))
    }

    /// `text` with every whole word `q3`, `qdot3` or `c3` replaced by the
    /// model's name of that coordinate, rate or control.
    pub(crate) fn rename(&self, text: &str) -> String {
        let mut out = String::with_capacity(text.len());
        let mut word = String::new();
        let flush = |word: &mut String, out: &mut String| {
            out.push_str(&self.name_of(word).unwrap_or_else(|| word.clone()));
            word.clear();
        };
        for ch in text.chars() {
            if ch.is_alphanumeric() || ch == '_' {
                word.push(ch);
            } else {
                flush(&mut word, &mut out);
                out.push(ch);
            }
        }
        flush(&mut word, &mut out);
        out
    }

    fn name_of(&self, word: &str) -> Option<String> {
        let index = |prefix: &str| -> Option<usize> {
            let digits = word.strip_prefix(prefix)?;
            if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
                return None;
            }
            digits.parse::<usize>().ok()?.checked_sub(1)
        };
        if let Some(i) = index("qdot") {
            return self.coordinates.get(i).map(|n| format!("{n} rate"));
        }
        if let Some(i) = index("q") {
            return self.coordinates.get(i).cloned();
        }
        index("c").and_then(|i| self.controls.get(i).cloned())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transcription_names_become_the_models() {
        let names = Names {
            coordinates: vec!["elbow".into(), "shoulder".into()],
            controls: vec!["elbow_torque".into()],
        };
        assert_eq!(
            names.rename("equilibrium of q2, interval 17, Gauss point 2"),
            "equilibrium of shoulder, interval 17, Gauss point 2"
        );
        assert_eq!(
            names.rename("qdot1 at station 3"),
            "elbow rate at station 3"
        );
        assert_eq!(
            names.rename("c1 at control station 0"),
            "elbow_torque at control station 0"
        );
        // Words that only look alike, and indices beyond the model, stay.
        assert_eq!(names.rename("q3 toe_q1 qx c12"), "q3 toe_q1 qx c12");
    }
}
