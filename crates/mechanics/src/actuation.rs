//! Actuators: controls `c` that enter the equilibrium as `E_c c`.
//!
//! Each actuator is one column of `E_c`: a joint torque (a unit moment on the
//! relative angle of a joint), a muscle (constant moment arms over one or
//! more joints, times a gain such as its cross-sectional area, so that the
//! control is a tension), or any combination of coordinates.

/// The actuators of a model: names, `E_c` and bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Actuation {
    /// Names of the controls, in order.
    pub names: Vec<String>,
    /// Units of the controls, for reports.
    pub units: Vec<String>,
    /// `E_c`, row-major `N_d × N_c`.
    pub matrix: Vec<f64>,
    /// Lower bound of each control (may be −∞).
    pub lower: Vec<f64>,
    /// Upper bound of each control (may be +∞).
    pub upper: Vec<f64>,
    /// For a muscle, the force (N) per unit of its control (PCSA × the
    /// tension unit), so that reports can give muscle forces.
    pub force_per_unit: Vec<Option<f64>>,
}

impl Actuation {
    /// Number of controls `N_c`.
    pub fn n_controls(&self) -> usize {
        self.names.len()
    }

    /// `E_c[i][k]`.
    pub fn entry(&self, dof: usize, control: usize) -> f64 {
        self.matrix[dof * self.n_controls() + control]
    }

    /// The generalised forces `E_c c`.
    pub fn apply(&self, c: &[f64], out: &mut [f64]) {
        let nc = self.n_controls();
        for (i, o) in out.iter_mut().enumerate() {
            *o = (0..nc).map(|k| self.matrix[i * nc + k] * c[k]).sum();
        }
    }
}
