//! Derived results: the force norm and the colinearity of two movements.

/// `‖c‖_T = sqrt(2 Π_cc / T)` (thesis Eq. 2.22).
pub fn force_norm(pi_cc: f64, duration: f64) -> f64 {
    (2.0 * pi_cc / duration).max(0.0).sqrt()
}

/// `γ = Q_iᵀ Q_j / (|Q_i| |Q_j|)` (thesis Eq. 3.4); NaN if either is zero.
pub fn colinearity(a: &[f64], b: &[f64]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let na: f64 = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    let nb: f64 = b.iter().map(|x| x * x).sum::<f64>().sqrt();
    dot / (na * nb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colinearity_of_parallel_and_orthogonal_vectors() {
        assert!((colinearity(&[1.0, 2.0], &[2.0, 4.0]) - 1.0).abs() < 1e-15);
        assert!(colinearity(&[1.0, 0.0], &[0.0, 3.0]).abs() < 1e-15);
        assert!((force_norm(2.0, 0.5) - 8f64.sqrt()).abs() < 1e-15);
    }
}
