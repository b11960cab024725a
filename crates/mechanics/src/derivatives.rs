//! Exact first and second derivatives of the inverse dynamics by dual numbers.
//!
//! The local variables are `x = (q, v, a)`, `3 N_d` of them. The Jacobian is
//! `N_d × 3N_d` (row-major, columns in the order q, v, a); the Hessian is the
//! full symmetric `3N_d × 3N_d` matrix of `λᵀ ID(x)`.
//!
//! The inverse dynamics have the form `M(q) a + f(q, v) − p(q)`: linear in
//! `a`, with no `v`–`a` coupling, so the `(a, a)` and `(v, a)` blocks of the
//! Hessian vanish identically and are not evaluated.

use crate::ad::{Dual, HyperDual, Real};
use crate::Chain;

fn seeded<T: Real>(x: &[f64], seed: impl Fn(usize, f64) -> T) -> Vec<T> {
    x.iter().enumerate().map(|(i, &xi)| seed(i, xi)).collect()
}

impl Chain {
    /// `∂ID/∂(q, v, a)` into `jac` (`N_d × 3N_d`, row-major).
    pub fn inverse_dynamics_jacobian(&self, q: &[f64], v: &[f64], a: &[f64], jac: &mut [f64]) {
        let nd = self.n_dof();
        let x: Vec<f64> = q.iter().chain(v).chain(a).copied().collect();
        let mut out = vec![Dual::default(); nd];
        for col in 0..3 * nd {
            let xs = seeded(&x, |i, xi| Dual::new(xi, if i == col { 1.0 } else { 0.0 }));
            self.inverse_dynamics(&xs[..nd], &xs[nd..2 * nd], &xs[2 * nd..], &mut out);
            for (row, o) in out.iter().enumerate() {
                jac[row * 3 * nd + col] = o.eps;
            }
        }
    }

    /// The Hessian of `λᵀ ID(q, v, a)` into `hess` (`3N_d × 3N_d`, full, symmetric).
    pub fn inverse_dynamics_hessian(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        hess: &mut [f64],
    ) {
        let nd = self.n_dof();
        let nx = 3 * nd;
        let x: Vec<f64> = q.iter().chain(v).chain(a).copied().collect();
        hess[..nx * nx].fill(0.0);
        let mut out = vec![HyperDual::default(); nd];
        // Blocks that can be non-zero: (q,q), (v,q), (v,v), (a,q); row >= col.
        for r in 0..nx {
            let cols = if r < 2 * nd { 0..=r } else { 0..=nd - 1 };
            for c in cols {
                let xs = seeded(&x, |i, xi| {
                    HyperDual::new(
                        xi,
                        if i == r { 1.0 } else { 0.0 },
                        if i == c { 1.0 } else { 0.0 },
                    )
                });
                self.inverse_dynamics(&xs[..nd], &xs[nd..2 * nd], &xs[2 * nd..], &mut out);
                let value: f64 = out.iter().zip(lambda).map(|(o, l)| o.e12 * l).sum();
                hess[r * nx + c] = value;
                hess[c * nx + r] = value;
            }
        }
    }
}
