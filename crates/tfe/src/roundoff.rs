//! How exactly the constraint rows can be evaluated. A row sums terms
//! `∂g/∂z_k · z_k` (through the Hermite second derivative, whose weights grow
//! as 1/h²), so its value carries a round-off of about ε Σ_k |∂g/∂z_k| |z_k|.
//! On fine grids this floor exceeds an absolute constraint tolerance such as
//! 1e-8 N m: at N_t = 2048 it is 1.7e-8 on the sagittal arm and 2.9e-7 on
//! the consistent gait, at their interpolated starting guesses. No solver
//! meets a tolerance below it, and Ipopt then ends "acceptable" after its 15
//! acceptable iterations instead of "solved".

use crate::dynamics::Dynamics;
use crate::transcription::Transcription;
use nlp::{EvalError, Nlp};

impl<D: Dynamics> Transcription<D> {
    /// The largest round-off bound ε Σ_k |∂g_r/∂z_k| |z_k| over the rows at `z`.
    pub fn residual_floor(&self, z: &[f64]) -> Result<f64, EvalError> {
        let structure = self.jacobian_structure();
        let mut values = vec![0.0; structure.len()];
        self.jacobian_values(z, &mut values)?;
        let mut rows = vec![0.0; self.n_constraints()];
        for (&(r, c), v) in structure.iter().zip(&values) {
            rows[r] += (v * z[c]).abs();
        }
        Ok(f64::EPSILON * rows.into_iter().fold(0.0, f64::max))
    }
}
