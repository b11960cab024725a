//! Small models with hand-derived derivatives for the transcription tests.
#![allow(dead_code)]

use nlp::EvalError;
use tfe::{Dynamics, StationFunction};

/// A pendulum `a + (g/l) sin q = c`.
pub struct Pendulum {
    pub omega2: f64,
}

impl Dynamics for Pendulum {
    fn n_dof(&self) -> usize {
        1
    }
    fn n_controls(&self) -> usize {
        1
    }
    fn actuation(&self, _: usize, _: usize) -> f64 {
        1.0
    }
    fn inverse_dynamics(
        &self,
        q: &[f64],
        _v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        out[0] = a[0] + self.omega2 * q[0].sin();
        Ok(())
    }
    fn jacobian(
        &self,
        q: &[f64],
        _v: &[f64],
        _a: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        out.copy_from_slice(&[self.omega2 * q[0].cos(), 0.0, 1.0]);
        Ok(())
    }
    fn hessian(
        &self,
        q: &[f64],
        _v: &[f64],
        _a: &[f64],
        l: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        out.fill(0.0);
        out[0] = -l[0] * self.omega2 * q[0].sin();
        Ok(())
    }
}

/// A double integrator `m a = c`, one coordinate per control.
pub struct DoubleIntegrator {
    pub mass: f64,
    pub n: usize,
}

impl Dynamics for DoubleIntegrator {
    fn n_dof(&self) -> usize {
        self.n
    }
    fn n_controls(&self) -> usize {
        self.n
    }
    fn actuation(&self, i: usize, c: usize) -> f64 {
        f64::from(u8::from(i == c))
    }
    fn inverse_dynamics(
        &self,
        _q: &[f64],
        _v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        for (o, ai) in out.iter_mut().zip(a) {
            *o = self.mass * ai;
        }
        Ok(())
    }
    fn jacobian(
        &self,
        _q: &[f64],
        _v: &[f64],
        _a: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        out.fill(0.0);
        for i in 0..self.n {
            out[i * 3 * self.n + 2 * self.n + i] = self.mass;
        }
        Ok(())
    }
    fn hessian(
        &self,
        _q: &[f64],
        _v: &[f64],
        _a: &[f64],
        _l: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        out.fill(0.0);
        Ok(())
    }
}

/// Two coupled coordinates with every kind of nonlinearity, and a
/// non-identity actuation `E_c = [[1, 0.5], [0, 1]]`:
/// `ID0 = a0 + ½ cos(q1) a1 + sin(q0) v1²`, `ID1 = ½ cos(q1) a0 + a1 + q0 v0`.
pub struct Coupled;

impl Dynamics for Coupled {
    fn n_dof(&self) -> usize {
        2
    }
    fn n_controls(&self) -> usize {
        2
    }
    fn actuation(&self, i: usize, c: usize) -> f64 {
        [[1.0, 0.5], [0.0, 1.0]][i][c]
    }
    fn inverse_dynamics(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        out[0] = a[0] + 0.5 * q[1].cos() * a[1] + q[0].sin() * v[1] * v[1];
        out[1] = 0.5 * q[1].cos() * a[0] + a[1] + q[0] * v[0];
        Ok(())
    }
    fn jacobian(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        let (s0, c0, s1, c1) = (q[0].sin(), q[0].cos(), q[1].sin(), q[1].cos());
        out[..6].copy_from_slice(&[
            c0 * v[1] * v[1],
            -0.5 * s1 * a[1],
            0.0,
            2.0 * s0 * v[1],
            1.0,
            0.5 * c1,
        ]);
        out[6..].copy_from_slice(&[v[0], -0.5 * s1 * a[0], q[0], 0.0, 0.5 * c1, 1.0]);
        Ok(())
    }
    fn hessian(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        l: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        let (s0, c0, s1, c1) = (q[0].sin(), q[0].cos(), q[1].sin(), q[1].cos());
        out.fill(0.0);
        let mut set = |r: usize, c: usize, x: f64| {
            out[r * 6 + c] += x;
            if r != c {
                out[c * 6 + r] += x;
            }
        };
        // indices: q0 0, q1 1, v0 2, v1 3, a0 4, a1 5
        set(0, 0, -l[0] * s0 * v[1] * v[1]);
        set(3, 0, 2.0 * l[0] * c0 * v[1]);
        set(1, 1, -0.5 * c1 * (l[0] * a[1] + l[1] * a[0]));
        set(5, 1, -0.5 * l[0] * s1);
        set(4, 1, -0.5 * l[1] * s1);
        set(3, 3, 2.0 * l[0] * s0);
        set(2, 0, l[1]);
        Ok(())
    }
}

/// `g(q, v) = (q0² + sin q1, q0 v1)` for two coordinates.
pub struct Probe;

impl StationFunction for Probe {
    fn n_outputs(&self) -> usize {
        2
    }
    fn output_name(&self, k: usize) -> String {
        ["probe x", "probe y"][k].into()
    }
    fn eval(&self, q: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        out[0] = q[0] * q[0] + q[1].sin();
        out[1] = q[0] * v[1];
        Ok(())
    }
    fn jacobian(&self, q: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        // columns q0, q1, v0, v1
        out.copy_from_slice(&[2.0 * q[0], q[1].cos(), 0.0, 0.0, v[1], 0.0, 0.0, q[0]]);
        Ok(())
    }
    fn hessian(&self, q: &[f64], _v: &[f64], l: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        out.fill(0.0);
        out[0] = 2.0 * l[0];
        out[5] = -q[1].sin() * l[0];
        out[3] = l[1]; // (q0, v1)
        out[12] = l[1];
        Ok(())
    }
}

/// A small deterministic generator.
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    pub fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| self.next() * scale).collect()
    }
}

/// `g(q, v, a) = q0 a1 + v0²` for two coordinates.
pub struct PointProbe;

impl tfe::CollocationFunction for PointProbe {
    fn n_outputs(&self) -> usize {
        1
    }
    fn output_name(&self, _: usize) -> String {
        "q0 a1 + v0²".into()
    }
    fn eval(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        out[0] = q[0] * a[1] + v[0] * v[0];
        Ok(())
    }
    fn jacobian(&self, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        out.copy_from_slice(&[a[1], 0.0, 2.0 * v[0], 0.0, 0.0, q[0]]);
        Ok(())
    }
    fn hessian(
        &self,
        _q: &[f64],
        _v: &[f64],
        _a: &[f64],
        l: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        out.fill(0.0);
        out[5] = l[0]; // (q0, a1)
        out[30] = l[0];
        out[2 * 6 + 2] = 2.0 * l[0];
        Ok(())
    }
}
