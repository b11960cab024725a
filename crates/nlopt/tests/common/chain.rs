//! A scalable test problem: a chain of `n` variables with `n/2` nonlinear
//! equality rows (used by the timing example and the thread test).
#![allow(dead_code)]

use nlp::{EvalError, Nlp};

/// minimise Σ (x_{i+1} − x_i)² + 0.1 Σ (x_i − 1)²
/// s.t. x_{2k} + ½ sin(x_{2k+1}) = ½ for k < n/2, −10 <= x <= 10, from 0.
#[derive(Debug, Clone, Copy)]
pub struct Chain {
    pub n: usize,
}

impl Nlp for Chain {
    fn n_vars(&self) -> usize {
        self.n
    }
    fn n_constraints(&self) -> usize {
        self.n / 2
    }
    fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.fill(-10.0);
        up.fill(10.0);
    }
    fn constraint_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.fill(0.5);
        up.fill(0.5);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(0.0);
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        let links: f64 = x.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
        Ok(links + 0.1 * x.iter().map(|v| (v - 1.0).powi(2)).sum::<f64>())
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        for (gi, v) in g.iter_mut().zip(x) {
            *gi = 0.2 * (v - 1.0);
        }
        for i in 0..self.n.saturating_sub(1) {
            let d = 2.0 * (x[i + 1] - x[i]);
            g[i + 1] += d;
            g[i] -= d;
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        for (k, gk) in g.iter_mut().enumerate() {
            *gk = x[2 * k] + 0.5 * x[2 * k + 1].sin();
        }
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..self.n / 2)
            .flat_map(|k| [(k, 2 * k), (k, 2 * k + 1)])
            .collect()
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        for k in 0..self.n / 2 {
            v[2 * k] = 1.0;
            v[2 * k + 1] = 0.5 * x[2 * k + 1].cos();
        }
        Ok(())
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        (0..self.n)
            .map(|i| (i, i))
            .chain((1..self.n).map(|i| (i, i - 1)))
            .collect()
    }
    fn hessian_values(&self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        let n = self.n;
        for (i, vi) in v[..n].iter_mut().enumerate() {
            let links = if i == 0 || i == n - 1 { 2.0 } else { 4.0 };
            *vi = s * (links + 0.2);
        }
        for (k, lk) in l.iter().enumerate() {
            v[2 * k + 1] -= lk * 0.5 * x[2 * k + 1].sin();
        }
        for i in 1..n {
            v[n + i - 1] = -2.0 * s;
        }
        Ok(())
    }
}
