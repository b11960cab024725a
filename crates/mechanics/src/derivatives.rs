//! Exact first and second derivatives of the chain's functions by dual
//! numbers: inverse dynamics, joint reactions and named-point positions.
//!
//! For the inverse dynamics the local variables are `x = (q, v, a)`, `3 N_d`
//! of them; the Jacobian is `N_d × 3N_d` (row-major, columns q, v, a) and the
//! Hessian the full symmetric `3N_d × 3N_d` matrix of `λᵀ ID(x)`. The
//! inverse dynamics have the form `M(q) a + f(q, v) − p(q)`: linear in `a`,
//! with no `v`–`a` coupling, so the `(a, a)` and `(v, a)` blocks vanish
//! identically and are not evaluated. Joint reactions have the same form.

use crate::ad::{jacobian, weighted_hessian, Real, VectorFunction};
use crate::Chain;

/// `(q, v, a) ↦ ID(q, v, a)`.
struct InverseDynamics<'a>(&'a Chain);

impl VectorFunction for InverseDynamics<'_> {
    fn n_inputs(&self) -> usize {
        3 * self.0.n_dof()
    }
    fn n_outputs(&self) -> usize {
        self.0.n_dof()
    }
    fn eval<T: Real>(&self, x: &[T], out: &mut [T]) {
        let nd = self.0.n_dof();
        self.0
            .inverse_dynamics(&x[..nd], &x[nd..2 * nd], &x[2 * nd..], out);
    }
}

/// `(q, v, a) ↦` the reaction force at the proximal joint of a segment.
pub struct JointReaction<'a> {
    /// The chain.
    pub chain: &'a Chain,
    /// The segment whose proximal joint carries the reaction.
    pub segment: usize,
    /// Which components: 0 = x, 1 = y.
    pub components: Vec<usize>,
}

impl VectorFunction for JointReaction<'_> {
    fn n_inputs(&self) -> usize {
        3 * self.chain.n_dof()
    }
    fn n_outputs(&self) -> usize {
        self.components.len()
    }
    fn eval<T: Real>(&self, x: &[T], out: &mut [T]) {
        let nd = self.chain.n_dof();
        let r = self
            .chain
            .joint_reaction(self.segment, &x[..nd], &x[nd..2 * nd], &x[2 * nd..]);
        for (o, &c) in out.iter_mut().zip(&self.components) {
            *o = r[c];
        }
    }
}

/// `(q, v) ↦` chosen components of a named point's position.
pub struct PointPosition<'a> {
    /// The chain.
    pub chain: &'a Chain,
    /// Index of the named point.
    pub point: usize,
    /// Which components: 0 = x, 1 = y.
    pub components: Vec<usize>,
}

impl VectorFunction for PointPosition<'_> {
    fn n_inputs(&self) -> usize {
        2 * self.chain.n_dof()
    }
    fn n_outputs(&self) -> usize {
        self.components.len()
    }
    fn eval<T: Real>(&self, x: &[T], out: &mut [T]) {
        let nd = self.chain.n_dof();
        let (p, _) = self.chain.point_state(self.point, &x[..nd], &x[nd..]);
        for (o, &c) in out.iter_mut().zip(&self.components) {
            *o = p[c];
        }
    }
}

/// Pairs `(r, c)`, `c <= r`, of `(q, v, a)` that can have a non-zero second
/// derivative for functions of the form `M(q) a + f(q, v)`.
pub fn dynamics_pairs(nd: usize) -> impl Fn(usize, usize) -> bool {
    move |r, c| r < 2 * nd || c < nd
}

impl Chain {
    /// `∂ID/∂(q, v, a)` into `jac` (`N_d × 3N_d`, row-major).
    pub fn inverse_dynamics_jacobian(&self, q: &[f64], v: &[f64], a: &[f64], jac: &mut [f64]) {
        let x: Vec<f64> = q.iter().chain(v).chain(a).copied().collect();
        jacobian(&InverseDynamics(self), &x, jac);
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
        let x: Vec<f64> = q.iter().chain(v).chain(a).copied().collect();
        weighted_hessian(
            &InverseDynamics(self),
            &x,
            lambda,
            dynamics_pairs(self.n_dof()),
            hess,
        );
    }
}
