//! Sparse symmetric (indefinite) linear systems `K x = b` for the SQP's
//! KKT matrices and least-squares multiplier estimates.
//!
//! A system is given once by its pattern ([`Pattern`], built from triplets in
//! either triangle) and then by values in the triplets' order at every
//! factorisation. Every implementation of [`Factor`] computes
//!
//! ```text
//! P K Pᵀ = L D Lᵀ      (L unit lower triangular, D diagonal)
//! ```
//!
//! with a fill-reducing ordering `P` (AMD; for large time grids, one level
//! of nested dissection, see [`MultifrontalLdl`]) chosen once per pattern, the
//! symbolic analysis (elimination tree, column counts) once per pattern and
//! the numeric factorisation per call. Without pivoting, the factorisation
//! exists for quasi-definite matrices `[H  Aᵀ; A  −D]` (`H` positive
//! definite, `D` positive) in any order; [`Inertia`] counts the signs of `D`,
//! which by Sylvester's law are the signs of `K`'s eigenvalues.
//!
//! Implementations ([`Kind`]):
//! - [`Kind::Native`]: pure Rust, an up-looking LDLᵀ that stops at an
//!   exactly zero pivot and counts pivots below 1e-13 as zero in the inertia;
//! - [`Kind::Multifrontal`]: pure Rust, a multifrontal LDLᵀ of `S K S` (one
//!   pass of symmetric scaling) with threshold pivoting, so `P` also holds
//!   its pivots' order and `D` has 1×1 and 2×2 blocks (the inertia from
//!   their eigenvalues); it needs no quasi-definite matrix, only a
//!   non-singular one;
//! - [`Kind::SuiteSparse`] (feature `suitesparse`): Debian's SuiteSparse LDL
//!   and AMD, the same algorithm as the native one in C, which stops at an
//!   exactly zero pivot.
//!
//! ```
//! use sparse::{Kind, Pattern};
//!
//! // [[4, 1], [1, -2]]: one positive and one negative eigenvalue.
//! let pattern = Pattern::new(2, &[(0, 0), (1, 0), (1, 1)]).unwrap();
//! let values = [4.0, 1.0, -2.0];
//! let mut factor = Kind::Native.factor(&pattern).unwrap();
//! let inertia = factor.factor(&pattern.assemble(&values)).unwrap();
//! assert_eq!((inertia.positive, inertia.negative), (1, 1));
//! let mut x = [5.0, -1.0];
//! factor.solve(&mut x);
//! assert!((4.0 * x[0] + x[1] - 5.0).abs() < 1e-12 && (x[0] - 2.0 * x[1] + 1.0).abs() < 1e-12);
//! ```
#![warn(missing_docs)]
// Sparse kernels index several arrays by one position; iterators would hide that.
#![allow(clippy::needless_range_loop)]

mod dissection;
mod ldl;
mod multifrontal;
mod pattern;
mod refinement;
#[cfg(feature = "suitesparse")]
mod suitesparse;

pub use ldl::NativeLdl;
pub use multifrontal::MultifrontalLdl;
pub use pattern::Pattern;
pub use refinement::Refinement;
#[cfg(feature = "suitesparse")]
pub use suitesparse::SuiteSparseLdl;

/// Counts of positive, negative and zero pivots of `D`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Inertia {
    /// Positive pivots.
    pub positive: usize,
    /// Negative pivots.
    pub negative: usize,
    /// Pivots that were (numerically) zero.
    pub zero: usize,
}

/// A factorisation that could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FactorError {
    /// A pivot was exactly zero (or not finite) at this column of the permuted matrix.
    #[error("zero or non-finite pivot at column {0} of the permuted matrix")]
    Singular(usize),
    /// The pattern is too large for this implementation's index type.
    #[error("pattern too large for {0}: {1}")]
    TooLarge(&'static str, String),
    /// The implementation is not compiled in.
    #[error("factorisation {0} is unavailable: {1}")]
    Unavailable(&'static str, String),
}

/// A numeric LDLᵀ factorisation over one fixed [`Pattern`].
pub trait Factor: Send {
    /// Short name (`"native-ldl"`, `"multifrontal-ldl"`, `"suitesparse-ldl"`).
    fn name(&self) -> &'static str;
    /// Factorises the matrix whose values are `values` (in [`Pattern`]
    /// order, see [`Pattern::assemble`]).
    fn factor(&mut self, values: &[f64]) -> Result<Inertia, FactorError>;
    /// Overwrites `rhs` with `K⁻¹ rhs` for the last factorisation.
    fn solve(&self, rhs: &mut [f64]);
    /// Non-zeros of `L` (below the diagonal).
    fn factor_nonzeros(&self) -> usize;
    /// The most threads a factorisation may use (at least 1). Only
    /// [`MultifrontalLdl`] uses a second one; the results do not depend
    /// on it.
    fn set_threads(&mut self, _threads: usize) {}
}

/// The threads a [`MultifrontalLdl`] uses unless told otherwise: 2 where
/// the machine has more than one core, else 1.
pub fn default_threads() -> usize {
    match std::thread::available_parallelism() {
        Ok(cores) if cores.get() > 1 => 2,
        _ => 1,
    }
}

/// Which implementation of [`Factor`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Pure-Rust up-looking LDLᵀ with AMD ordering.
    Native,
    /// Pure-Rust multifrontal LDLᵀ with threshold 1×1/2×2 pivoting.
    Multifrontal,
    /// SuiteSparse LDL + AMD (feature `suitesparse`).
    SuiteSparse,
}

impl Kind {
    /// Every implementation compiled into this build.
    pub fn available() -> Vec<Kind> {
        let mut kinds = vec![Kind::Native, Kind::Multifrontal];
        if cfg!(feature = "suitesparse") {
            kinds.push(Kind::SuiteSparse);
        }
        kinds
    }

    /// Stable name (`"native"`, `"multifrontal"`, `"suitesparse"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Native => "native",
            Kind::Multifrontal => "multifrontal",
            Kind::SuiteSparse => "suitesparse",
        }
    }

    /// Parses [`Kind::as_str`].
    pub fn parse(text: &str) -> Option<Kind> {
        match text {
            "native" => Some(Kind::Native),
            "multifrontal" => Some(Kind::Multifrontal),
            "suitesparse" => Some(Kind::SuiteSparse),
            _ => None,
        }
    }

    /// Whether the factorisation pivots, so that it needs no leading pivot
    /// non-zero (and the caller no static regularisation).
    pub fn pivots(self) -> bool {
        self == Kind::Multifrontal
    }

    /// A factorisation of this kind for `pattern` (ordered and analysed).
    pub fn factor(self, pattern: &Pattern) -> Result<Box<dyn Factor>, FactorError> {
        match self {
            Kind::Native => Ok(Box::new(NativeLdl::new(pattern))),
            Kind::Multifrontal => Ok(Box::new(MultifrontalLdl::new(pattern))),
            #[cfg(feature = "suitesparse")]
            Kind::SuiteSparse => Ok(Box::new(SuiteSparseLdl::new(pattern)?)),
            #[cfg(not(feature = "suitesparse"))]
            Kind::SuiteSparse => Err(FactorError::Unavailable(
                "suitesparse",
                "built without the `suitesparse` feature (needs Debian's libsuitesparse-dev)"
                    .into(),
            )),
        }
    }
}
