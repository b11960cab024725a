//! The time grid and the layout of the unknowns `z = (Q, C)`.
//!
//! `Q` holds, per station `j = 0..=N_t`, `(q_1, q̇_1, q_2, q̇_2, …)` (thesis
//! Eqs. 2.4–2.5); `C` holds, per control station `k = 0..N_k`, `(c_1, …, c_Nc)`
//! (Eq. 2.12). Control stations are `τ^k = k T/(N_k − 1)`.

/// Grid sizes and the index map of the unknowns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Duration T (s).
    pub duration: f64,
    /// Number of state intervals N_t.
    pub nt: usize,
    /// Number of control stations N_k.
    pub nk: usize,
    /// Number of coordinates N_d.
    pub nd: usize,
    /// Number of controls N_c.
    pub nc: usize,
}

/// q or q̇.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The coordinate value.
    Value,
    /// Its time derivative.
    Rate,
}

impl Grid {
    /// State interval length h = T/N_t.
    pub fn h(&self) -> f64 {
        self.duration / self.nt as f64
    }
    /// Control interval length T/(N_k − 1).
    pub fn hc(&self) -> f64 {
        self.duration / (self.nk - 1) as f64
    }
    /// Time of state station j.
    pub fn station_time(&self, j: usize) -> f64 {
        self.duration * j as f64 / self.nt as f64
    }
    /// Time of control station k.
    pub fn control_time(&self, k: usize) -> f64 {
        self.duration * k as f64 / (self.nk - 1) as f64
    }
    /// Length of Q: 2 N_d (N_t + 1).
    pub fn n_q(&self) -> usize {
        2 * self.nd * (self.nt + 1)
    }
    /// Length of C: N_c N_k.
    pub fn n_c(&self) -> usize {
        self.nc * self.nk
    }
    /// Length of z.
    pub fn n_vars(&self) -> usize {
        self.n_q() + self.n_c()
    }
    /// Index of `q_i` or `q̇_i` at station j in z.
    pub fn q(&self, station: usize, dof: usize, kind: Kind) -> usize {
        2 * self.nd * station + 2 * dof + usize::from(kind == Kind::Rate)
    }
    /// The four unknowns of coordinate `dof` on interval j, in the order of
    /// the shape functions: `(q^j, q̇^j, q^{j+1}, q̇^{j+1})`.
    pub fn interval_vars(&self, j: usize, dof: usize) -> [usize; 4] {
        [
            self.q(j, dof, Kind::Value),
            self.q(j, dof, Kind::Rate),
            self.q(j + 1, dof, Kind::Value),
            self.q(j + 1, dof, Kind::Rate),
        ]
    }
    /// Index of control c at control station k in z.
    pub fn c(&self, station: usize, control: usize) -> usize {
        self.n_q() + self.nc * station + control
    }
    /// The control interval holding time t and the local coordinate in it:
    /// `c(t) = (1 − s) C^k + s C^{k+1}`.
    pub fn control_interval(&self, t: f64) -> (usize, f64) {
        let x = t / self.hc();
        let k = (x.floor().max(0.0) as usize).min(self.nk - 2);
        (k, x - k as f64)
    }
}
