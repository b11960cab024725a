//! Forward-mode automatic differentiation: the scalar trait the dynamics are
//! written over, first-order duals and hyper-duals.
//!
//! A [`Dual`] `a + b ε` with `ε² = 0` carries one directional derivative; a
//! [`HyperDual`] `a + b ε₁ + c ε₂ + d ε₁ε₂` with `ε₁² = ε₂² = 0` carries two
//! first derivatives and the mixed second derivative along a pair of
//! directions, exactly (no truncation error).

use std::ops::{Add, Mul, Neg, Sub};

/// The scalar operations the dynamics use.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
{
    /// A constant.
    fn cst(value: f64) -> Self;
    /// The real part.
    fn re(self) -> f64;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
}

impl Real for f64 {
    fn cst(value: f64) -> Self {
        value
    }
    fn re(self) -> f64 {
        self
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
}

/// `re + eps·ε`, `ε² = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dual {
    /// Value.
    pub re: f64,
    /// Directional derivative.
    pub eps: f64,
}

impl Dual {
    /// A variable with derivative `eps`.
    pub fn new(re: f64, eps: f64) -> Dual {
        Dual { re, eps }
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.re + o.re, self.eps + o.eps)
    }
}
impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.re - o.re, self.eps - o.eps)
    }
}
impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.re * o.re, self.re * o.eps + self.eps * o.re)
    }
}
impl Mul<f64> for Dual {
    type Output = Dual;
    fn mul(self, k: f64) -> Dual {
        Dual::new(self.re * k, self.eps * k)
    }
}
impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        Dual::new(-self.re, -self.eps)
    }
}
impl Real for Dual {
    fn cst(value: f64) -> Self {
        Dual::new(value, 0.0)
    }
    fn re(self) -> f64 {
        self.re
    }
    fn sin(self) -> Self {
        Dual::new(self.re.sin(), self.eps * self.re.cos())
    }
    fn cos(self) -> Self {
        Dual::new(self.re.cos(), -self.eps * self.re.sin())
    }
}

/// `re + e1·ε₁ + e2·ε₂ + e12·ε₁ε₂`, `ε₁² = ε₂² = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HyperDual {
    /// Value.
    pub re: f64,
    /// Derivative along the first direction.
    pub e1: f64,
    /// Derivative along the second direction.
    pub e2: f64,
    /// Mixed second derivative along both.
    pub e12: f64,
}

impl HyperDual {
    /// A variable seeded along the two directions.
    pub fn new(re: f64, e1: f64, e2: f64) -> HyperDual {
        HyperDual {
            re,
            e1,
            e2,
            e12: 0.0,
        }
    }
    /// Applies a scalar function with value `f`, first derivative `d1`, second `d2`.
    fn chain(self, f: f64, d1: f64, d2: f64) -> HyperDual {
        HyperDual {
            re: f,
            e1: d1 * self.e1,
            e2: d1 * self.e2,
            e12: d1 * self.e12 + d2 * self.e1 * self.e2,
        }
    }
}

impl Add for HyperDual {
    type Output = HyperDual;
    fn add(self, o: HyperDual) -> HyperDual {
        HyperDual {
            re: self.re + o.re,
            e1: self.e1 + o.e1,
            e2: self.e2 + o.e2,
            e12: self.e12 + o.e12,
        }
    }
}
impl Sub for HyperDual {
    type Output = HyperDual;
    fn sub(self, o: HyperDual) -> HyperDual {
        HyperDual {
            re: self.re - o.re,
            e1: self.e1 - o.e1,
            e2: self.e2 - o.e2,
            e12: self.e12 - o.e12,
        }
    }
}
impl Mul for HyperDual {
    type Output = HyperDual;
    fn mul(self, o: HyperDual) -> HyperDual {
        HyperDual {
            re: self.re * o.re,
            e1: self.re * o.e1 + self.e1 * o.re,
            e2: self.re * o.e2 + self.e2 * o.re,
            e12: self.re * o.e12 + self.e1 * o.e2 + self.e2 * o.e1 + self.e12 * o.re,
        }
    }
}
impl Mul<f64> for HyperDual {
    type Output = HyperDual;
    fn mul(self, k: f64) -> HyperDual {
        HyperDual {
            re: self.re * k,
            e1: self.e1 * k,
            e2: self.e2 * k,
            e12: self.e12 * k,
        }
    }
}
impl Neg for HyperDual {
    type Output = HyperDual;
    fn neg(self) -> HyperDual {
        self * -1.0
    }
}
impl Real for HyperDual {
    fn cst(value: f64) -> Self {
        HyperDual {
            re: value,
            ..HyperDual::default()
        }
    }
    fn re(self) -> f64 {
        self.re
    }
    fn sin(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c, -s)
    }
    fn cos(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s, -c)
    }
}

/// A vector function written once for any scalar, so that its derivatives
/// come from duals.
pub trait VectorFunction {
    /// Number of inputs.
    fn n_inputs(&self) -> usize;
    /// Number of outputs.
    fn n_outputs(&self) -> usize;
    /// `out = f(x)`.
    fn eval<T: Real>(&self, x: &[T], out: &mut [T]);
}

/// `∂f/∂x` into `out` (`n_outputs × n_inputs`, row-major): one dual
/// evaluation per input.
pub fn jacobian<F: VectorFunction>(f: &F, x: &[f64], out: &mut [f64]) {
    let (n, m) = (f.n_inputs(), f.n_outputs());
    let mut xs: Vec<Dual> = x.iter().map(|&v| Dual::cst(v)).collect();
    let mut y = vec![Dual::default(); m];
    for col in 0..n {
        xs[col].eps = 1.0;
        f.eval(&xs, &mut y);
        xs[col].eps = 0.0;
        for (row, o) in y.iter().enumerate() {
            out[row * n + col] = o.eps;
        }
    }
}

/// The Hessian of `λᵀ f(x)` into `out` (`n_inputs²`, full symmetric): one
/// hyper-dual evaluation per pair `(r, c)`, `c <= r`, for which
/// `needed(r, c)` holds; the other entries are set to zero (use it to skip
/// blocks known to vanish).
pub fn weighted_hessian<F: VectorFunction>(
    f: &F,
    x: &[f64],
    lambda: &[f64],
    needed: impl Fn(usize, usize) -> bool,
    out: &mut [f64],
) {
    let (n, m) = (f.n_inputs(), f.n_outputs());
    out[..n * n].fill(0.0);
    let mut xs: Vec<HyperDual> = x.iter().map(|&v| HyperDual::cst(v)).collect();
    let mut y = vec![HyperDual::default(); m];
    for r in 0..n {
        for c in 0..=r {
            if !needed(r, c) {
                continue;
            }
            xs[r].e1 = 1.0;
            xs[c].e2 = 1.0;
            f.eval(&xs, &mut y);
            xs[r].e1 = 0.0;
            xs[c].e2 = 0.0;
            let value: f64 = y.iter().zip(lambda).map(|(o, l)| o.e12 * l).sum();
            out[r * n + c] = value;
            out[c * n + r] = value;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<T: Real>(x: T, y: T) -> T {
        x * y.sin() + (x * x).cos() * y * 3.0 - x
    }

    #[test]
    fn dual_matches_the_analytic_derivative() {
        let (x, y) = (0.7, -1.3);
        let d = f(Dual::new(x, 1.0), Dual::cst(y));
        let dfdx = y.sin() - 2.0 * x * (x * x).sin() * y * 3.0 - 1.0;
        assert!((d.eps - dfdx).abs() < 1e-14);
        assert_eq!(d.re, f(x, y));
    }

    #[test]
    fn hyperdual_gives_the_mixed_second_derivative() {
        let (x, y) = (0.7, -1.3);
        let h = f(HyperDual::new(x, 1.0, 0.0), HyperDual::new(y, 0.0, 1.0));
        // ∂²f/∂x∂y = cos y − 6 x sin(x²)
        let fxy = y.cos() - 6.0 * x * (x * x).sin();
        assert!((h.e12 - fxy).abs() < 1e-14);
        let hxx = f(HyperDual::new(x, 1.0, 1.0), HyperDual::cst(y));
        // ∂²f/∂x² = (−2 sin(x²) − 4x² cos(x²))·3y
        let fxx = (-2.0 * (x * x).sin() - 4.0 * x * x * (x * x).cos()) * 3.0 * y;
        assert!((hxx.e12 - fxx).abs() < 1e-13);
    }
}
