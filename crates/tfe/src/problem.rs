//! Posing a problem: grid, criterion weights, boundary conditions,
//! restrictions, control bounds and station constraints, checked before
//! anything is solved.

use crate::costs::Criterion;
use crate::dynamics::{CollocationFunction, Dynamics, StationFunction};
use crate::grid::{Grid, Kind};
use crate::transcription::Transcription;

/// A problem that cannot be posed, with the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    /// A size, index or bound is out of range.
    #[error("invalid problem: {0}")]
    Invalid(String),
    /// The data are consistent but the problem cannot have a solution as posed.
    #[error("ill-posed problem: {0}")]
    IllPosed(String),
}

/// A general linear row `lower <= Σ coefficient·z_index <= upper`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearRow {
    /// Readable name for diagnostics.
    pub name: String,
    /// `(index in z, coefficient)`.
    pub terms: Vec<(usize, f64)>,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// A bounded nonlinear station function applied at several stations.
pub struct StationConstraint {
    /// Readable name (`"toe on the ground"`).
    pub name: String,
    /// The function.
    pub function: Box<dyn StationFunction + Send + Sync>,
    /// Stations where it applies.
    pub stations: Vec<usize>,
    /// Lower bound per output.
    pub lower: Vec<f64>,
    /// Upper bound per output.
    pub upper: Vec<f64>,
}

/// A bounded nonlinear function of `(q, v, a)` applied at every collocation point.
pub struct CollocationConstraint {
    /// Readable name (`"toe reaction y >= 0"`).
    pub name: String,
    /// The function.
    pub function: Box<dyn CollocationFunction + Send + Sync>,
    /// Lower bound per output.
    pub lower: Vec<f64>,
    /// Upper bound per output.
    pub upper: Vec<f64>,
}

/// A state restriction `lower <= Σ w_i q_i <= upper`, applied at every station.
#[derive(Debug, Clone, PartialEq)]
pub struct Restriction {
    /// Readable name.
    pub name: String,
    /// `(coordinate, coefficient)`.
    pub terms: Vec<(usize, f64)>,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// Collects a problem; [`ProblemBuilder::build`] checks it and transcribes it.
pub struct ProblemBuilder<D: Dynamics> {
    pub(crate) dynamics: D,
    pub(crate) grid: Grid,
    pub(crate) weights: [f64; 5],
    pub(crate) fixes: Vec<(usize, f64, String)>,
    pub(crate) equalities: Vec<LinearRow>,
    pub(crate) restrictions: Vec<Restriction>,
    pub(crate) control_lower: Vec<f64>,
    pub(crate) control_upper: Vec<f64>,
    pub(crate) station_constraints: Vec<StationConstraint>,
    pub(crate) collocation_constraints: Vec<CollocationConstraint>,
}

impl<D: Dynamics> ProblemBuilder<D> {
    /// A problem of duration `duration` on `nt` state intervals and `nk` control stations.
    pub fn new(dynamics: D, duration: f64, nt: usize, nk: usize) -> Result<Self, ProblemError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(ProblemError::Invalid(format!(
                "the duration T must be > 0 s, got {duration}"
            )));
        }
        if nt < 1 {
            return Err(ProblemError::Invalid("N_t must be at least 1".into()));
        }
        if nk < 2 {
            return Err(ProblemError::Invalid(format!(
                "N_k must be at least 2 (linear controls need two stations), got {nk}"
            )));
        }
        let (nd, nc) = (dynamics.n_dof(), dynamics.n_controls());
        if nd == 0 {
            return Err(ProblemError::Invalid("the model has no coordinates".into()));
        }
        let grid = Grid {
            duration,
            nt,
            nk,
            nd,
            nc,
        };
        Ok(ProblemBuilder {
            dynamics,
            grid,
            weights: [0.0; 5],
            fixes: Vec::new(),
            equalities: Vec::new(),
            restrictions: Vec::new(),
            control_lower: vec![f64::NEG_INFINITY; nc],
            control_upper: vec![f64::INFINITY; nc],
            station_constraints: Vec::new(),
            collocation_constraints: Vec::new(),
        })
    }

    /// The grid.
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// Sets the weight α of one criterion (others keep theirs).
    pub fn weight(&mut self, criterion: Criterion, alpha: f64) -> &mut Self {
        self.weights[criterion.index()] = alpha;
        self
    }

    /// Prescribes `q_i` or `q̇_i` at a station.
    pub fn fix(
        &mut self,
        station: usize,
        dof: usize,
        kind: Kind,
        value: f64,
    ) -> Result<&mut Self, ProblemError> {
        if station > self.grid.nt || dof >= self.grid.nd {
            return Err(ProblemError::Invalid(format!(
                "condition at station {station} on coordinate {dof}: the grid has stations 0..={} and {} coordinates",
                self.grid.nt, self.grid.nd
            )));
        }
        if !value.is_finite() {
            return Err(ProblemError::Invalid(format!(
                "condition value {value} is not finite"
            )));
        }
        let what = if kind == Kind::Value { "q" } else { "qdot" };
        let name = format!("{what}{} at station {station}", dof + 1);
        self.fixes
            .push((self.grid.q(station, dof, kind), value, name));
        Ok(self)
    }

    /// Imposes zero accelerations of every coordinate at `t = 0` (`at_end` false)
    /// or `t = T` (true): linear rows in the first or last interval's unknowns.
    pub fn zero_acceleration(&mut self, at_end: bool) -> &mut Self {
        let g = self.grid;
        let (j, xi) = if at_end { (g.nt - 1, 1.0) } else { (0, 0.0) };
        let w = crate::basis::StateWeights::at(xi, g.h());
        for i in 0..g.nd {
            let idx = g.interval_vars(j, i);
            let terms = idx.iter().zip(w.a).map(|(&k, a)| (k, a)).collect();
            let when = if at_end { "T" } else { "0" };
            self.equalities.push(LinearRow {
                name: format!("zero acceleration of q{} at t = {when}", i + 1),
                terms,
                lower: 0.0,
                upper: 0.0,
            });
        }
        self
    }

    /// Adds a general linear equality or inequality row over z.
    pub fn linear_row(&mut self, row: LinearRow) -> Result<&mut Self, ProblemError> {
        if row.lower > row.upper {
            return Err(ProblemError::Invalid(format!(
                "{}: lower bound {} exceeds upper bound {}",
                row.name, row.lower, row.upper
            )));
        }
        if let Some((k, _)) = row.terms.iter().find(|(k, _)| *k >= self.grid.n_vars()) {
            return Err(ProblemError::Invalid(format!(
                "{}: variable index {k} out of range",
                row.name
            )));
        }
        self.equalities.push(row);
        Ok(self)
    }

    /// Restricts `Σ w_i q_i` to `[lower, upper]` at every station.
    pub fn restriction(&mut self, r: Restriction) -> Result<&mut Self, ProblemError> {
        if r.lower > r.upper {
            return Err(ProblemError::Invalid(format!(
                "restriction {}: lower bound {} exceeds upper bound {}",
                r.name, r.lower, r.upper
            )));
        }
        if r.terms.is_empty() || r.terms.iter().any(|(i, _)| *i >= self.grid.nd) {
            return Err(ProblemError::Invalid(format!(
                "restriction {} names a coordinate the model does not have",
                r.name
            )));
        }
        self.restrictions.push(r);
        Ok(self)
    }

    /// Bounds every control at every control station.
    pub fn control_bounds(
        &mut self,
        lower: &[f64],
        upper: &[f64],
    ) -> Result<&mut Self, ProblemError> {
        if lower.len() != self.grid.nc || upper.len() != self.grid.nc {
            return Err(ProblemError::Invalid(format!(
                "control bounds need {} values each",
                self.grid.nc
            )));
        }
        for (c, (l, u)) in lower.iter().zip(upper).enumerate() {
            if l > u {
                return Err(ProblemError::Invalid(format!(
                    "control {}: lower bound {l} exceeds upper bound {u}",
                    c + 1
                )));
            }
        }
        self.control_lower = lower.to_vec();
        self.control_upper = upper.to_vec();
        Ok(self)
    }

    /// Adds a bounded nonlinear function of the state at chosen stations.
    pub fn station_constraint(&mut self, c: StationConstraint) -> Result<&mut Self, ProblemError> {
        let n = c.function.n_outputs();
        if c.lower.len() != n || c.upper.len() != n {
            return Err(ProblemError::Invalid(format!(
                "{}: bounds need {n} values each",
                c.name
            )));
        }
        if let Some(j) = c.stations.iter().find(|&&j| j > self.grid.nt) {
            return Err(ProblemError::Invalid(format!(
                "{}: station {j} is beyond N_t = {}",
                c.name, self.grid.nt
            )));
        }
        self.station_constraints.push(c);
        Ok(self)
    }

    /// Adds a bounded nonlinear function of `(q, v, a)` at every collocation point.
    pub fn collocation_constraint(
        &mut self,
        c: CollocationConstraint,
    ) -> Result<&mut Self, ProblemError> {
        let n = c.function.n_outputs();
        if c.lower.len() != n || c.upper.len() != n {
            return Err(ProblemError::Invalid(format!(
                "{}: bounds need {n} values each",
                c.name
            )));
        }
        if c.lower.iter().zip(&c.upper).any(|(l, u)| l > u) {
            return Err(ProblemError::Invalid(format!(
                "{}: a lower bound exceeds its upper bound",
                c.name
            )));
        }
        self.collocation_constraints.push(c);
        Ok(self)
    }

    /// Number of linear equality conditions N_b (prescribed values and
    /// equality rows).
    pub fn n_conditions(&self) -> usize {
        self.fixes.len()
            + self
                .equalities
                .iter()
                .filter(|r| r.lower == r.upper)
                .count()
    }

    /// Checks the problem and transcribes it into an NLP.
    pub fn build(self) -> Result<Transcription<D>, ProblemError> {
        let g = self.grid;
        let nb = self.n_conditions();
        if nb < 2 * g.nd {
            return Err(ProblemError::IllPosed(format!(
                "{nb} boundary conditions given, but at least 2 N_d = {} are needed to define the initial state",
                2 * g.nd
            )));
        }
        if g.nc * g.nk < nb - 2 * g.nd {
            return Err(ProblemError::IllPosed(format!(
                "N_c N_k = {} free control values cannot meet N_b − 2 N_d = {} conditions beyond the initial state; \
                 use more control stations (N_k) or fewer target conditions",
                g.nc * g.nk,
                nb - 2 * g.nd
            )));
        }
        if self.weights.iter().any(|w| !w.is_finite() || *w < 0.0)
            || self.weights.iter().all(|w| *w == 0.0)
        {
            return Err(ProblemError::Invalid(format!(
                "criterion weights must be >= 0 with at least one > 0, got {:?}",
                self.weights
            )));
        }
        Transcription::new(self)
    }
}
