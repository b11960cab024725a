//! Shape functions on one interval, `ξ = (t − t^j)/h ∈ [0, 1]`.
//!
//! States are cubic Hermite:
//! `q(ξ) = H1 q^j + h H2 q̇^j + H3 q^{j+1} + h H4 q̇^{j+1}` with
//! `H1 = 1 − 3ξ² + 2ξ³`, `H2 = ξ − 2ξ² + ξ³`, `H3 = 3ξ² − 2ξ³`, `H4 = −ξ² + ξ³`;
//! `v = q'/h`, `a = q''/h²`, `jerk = q'''/h³`. Controls are linear.
//! Polynomials are kept as coefficients so that integrals of products are
//! exact.

/// A cubic polynomial in ξ, coefficients of `1, ξ, ξ², ξ³`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cubic(pub [f64; 4]);

impl Cubic {
    /// Value at ξ.
    pub fn at(&self, xi: f64) -> f64 {
        let c = &self.0;
        ((c[3] * xi + c[2]) * xi + c[1]) * xi + c[0]
    }
    /// The derivative d/dξ.
    pub fn derivative(&self) -> Cubic {
        let c = &self.0;
        Cubic([c[1], 2.0 * c[2], 3.0 * c[3], 0.0])
    }
    /// `∫₀¹ self · other dξ`, exactly.
    pub fn integral_of_product(&self, other: &Cubic) -> f64 {
        let mut sum = 0.0;
        for (i, a) in self.0.iter().enumerate() {
            for (j, b) in other.0.iter().enumerate() {
                sum += a * b / (i + j + 1) as f64;
            }
        }
        sum
    }
}

/// The four Hermite shape functions `H1..H4`.
pub const HERMITE: [Cubic; 4] = [
    Cubic([1.0, 0.0, -3.0, 2.0]),
    Cubic([0.0, 1.0, -2.0, 1.0]),
    Cubic([0.0, 0.0, 3.0, -2.0]),
    Cubic([0.0, 0.0, -1.0, 1.0]),
];

/// The two Gauss–Legendre points on [0, 1]: `1/2 ∓ √3/6`.
pub fn gauss_points() -> [f64; 2] {
    let d = 3f64.sqrt() / 6.0;
    [0.5 - d, 0.5 + d]
}

/// Weights that map the interval's four unknowns of one coordinate,
/// `(q^j, q̇^j, q^{j+1}, q̇^{j+1})`, to `q`, `v`, `a` and jerk at ξ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateWeights {
    /// `q = Σ q_w[s] u_s`.
    pub q: [f64; 4],
    /// `v = Σ v_w[s] u_s`.
    pub v: [f64; 4],
    /// `a = Σ a_w[s] u_s`.
    pub a: [f64; 4],
    /// `jerk = Σ j_w[s] u_s` (constant on the interval).
    pub jerk: [f64; 4],
}

/// The factor that turns the raw shape function `H_s` into the weight of
/// unknown `s` (1 for values, h for velocities).
pub fn slot_scale(s: usize, h: f64) -> f64 {
    if s % 2 == 1 {
        h
    } else {
        1.0
    }
}

impl StateWeights {
    /// Weights at ξ on an interval of length `h`.
    pub fn at(xi: f64, h: f64) -> StateWeights {
        let mut w = StateWeights {
            q: [0.0; 4],
            v: [0.0; 4],
            a: [0.0; 4],
            jerk: [0.0; 4],
        };
        for (s, hs) in HERMITE.iter().enumerate() {
            let d1 = hs.derivative();
            let d2 = d1.derivative();
            let d3 = d2.derivative();
            let k = slot_scale(s, h);
            w.q[s] = k * hs.at(xi);
            w.v[s] = k * d1.at(xi) / h;
            w.a[s] = k * d2.at(xi) / (h * h);
            w.jerk[s] = k * d3.at(xi) / (h * h * h);
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Interpolates p on [t0, t0 + h] from its values and slopes at the ends.
    fn hermite_of(p: impl Fn(f64) -> (f64, f64), t0: f64, h: f64, xi: f64) -> (f64, f64, f64, f64) {
        let (q0, v0) = p(t0);
        let (q1, v1) = p(t0 + h);
        let w = StateWeights::at(xi, h);
        let u = [q0, v0, q1, v1];
        let dot = |w: &[f64; 4]| w.iter().zip(&u).map(|(a, b)| a * b).sum::<f64>();
        (dot(&w.q), dot(&w.v), dot(&w.a), dot(&w.jerk))
    }

    #[test]
    fn hermite_reproduces_any_cubic_exactly() {
        let c = [0.3, -1.2, 2.5, 0.7];
        let p = |t: f64| {
            (
                c[0] + c[1] * t + c[2] * t * t + c[3] * t * t * t,
                c[1] + 2.0 * c[2] * t + 3.0 * c[3] * t * t,
            )
        };
        let (t0, h) = (0.4, 0.13);
        for xi in [0.0, 0.21, 0.5, 0.77, 1.0] {
            let t = t0 + xi * h;
            let (q, v, a, j) = hermite_of(p, t0, h, xi);
            assert!((q - p(t).0).abs() < 1e-13);
            assert!((v - p(t).1).abs() < 1e-12);
            assert!((a - (2.0 * c[2] + 6.0 * c[3] * t)).abs() < 1e-10);
            assert!((j - 6.0 * c[3]).abs() < 1e-8);
        }
    }

    #[test]
    fn interpolation_is_c1_across_stations() {
        // Two neighbouring intervals sharing the station values agree in q and v there.
        let h = 0.2;
        let u_left = [0.1, 2.0, -0.4, 0.7];
        let u_right = [-0.4, 0.7, 1.3, -2.0];
        let end = StateWeights::at(1.0, h);
        let start = StateWeights::at(0.0, h);
        let dot = |w: &[f64; 4], u: &[f64; 4]| w.iter().zip(u).map(|(a, b)| a * b).sum::<f64>();
        assert!((dot(&end.q, &u_left) - dot(&start.q, &u_right)).abs() < 1e-15);
        assert!((dot(&end.v, &u_left) - dot(&start.v, &u_right)).abs() < 1e-13);
    }

    #[test]
    fn jerk_is_constant_on_an_interval() {
        let h = 0.3;
        let a = StateWeights::at(0.1, h).jerk;
        let b = StateWeights::at(0.9, h).jerk;
        assert_eq!(a, b);
    }

    #[test]
    fn exact_integrals_of_products() {
        // ∫₀¹ H1 H3 = 9/70 and ∫₀¹ H1² = 13/35 (standard beam-element values).
        assert!((HERMITE[0].integral_of_product(&HERMITE[2]) - 9.0 / 70.0).abs() < 1e-15);
        assert!((HERMITE[0].integral_of_product(&HERMITE[0]) - 13.0 / 35.0).abs() < 1e-15);
    }
}
