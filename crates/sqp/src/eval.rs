//! The NLP's callbacks, timed, scaled and guarded: a panic, an `Err` or a
//! non-finite value becomes an error message naming the callback.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use nlp::{EvalError, Nlp};

/// Gradient-based scaling as Ipopt's default `nlp_scaling_method`: the
/// objective and each constraint row are scaled down so that their largest
/// gradient entry at the starting point is at most 100.
pub(crate) struct Scaling {
    pub objective: f64,
    pub rows: Vec<f64>,
}

const MAX_GRADIENT: f64 = 100.0;
const MIN_SCALE: f64 = 1e-8;

impl Scaling {
    pub fn from_gradients(grad: &[f64], m: usize, jac_rows: &[usize], jac: &[f64]) -> Scaling {
        let factor = |largest: f64| {
            if largest > MAX_GRADIENT {
                (MAX_GRADIENT / largest).max(MIN_SCALE)
            } else {
                1.0
            }
        };
        let mut largest = vec![0.0f64; m];
        for (&r, &v) in jac_rows.iter().zip(jac) {
            largest[r] = largest[r].max(v.abs());
        }
        Scaling {
            objective: factor(grad.iter().fold(0.0f64, |a, g| a.max(g.abs()))),
            rows: largest.into_iter().map(factor).collect(),
        }
    }
}

pub(crate) struct Evaluator<'a> {
    nlp: &'a dyn Nlp,
    pub time: Duration,
    jac_rows: Vec<usize>,
    pub scaling: Scaling,
    lambda: Vec<f64>,
    /// The message of the first panic caught in a callback.
    pub panicked: Option<String>,
    /// Ask for the NLP's positive semidefinite Hessian
    /// ([`Nlp::convex_hessian_values`]) where it has one.
    pub convex: bool,
}

/// The message of a caught panic.
pub(crate) fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs one callback: its `Err` as a message, a panic as a message that
/// `panicked` keeps too.
fn guarded<T>(
    what: &str,
    panicked: &mut Option<String>,
    f: impl FnOnce() -> Result<T, EvalError>,
) -> Result<T, String> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(format!("{what} failed: {e}")),
        Err(panic) => {
            let message = format!("{what} panicked: {}", panic_text(&*panic));
            panicked.get_or_insert_with(|| message.clone());
            Err(message)
        }
    }
}

fn finite(what: &str, values: &[f64]) -> Result<(), String> {
    EvalError::check_finite(what, values).map_err(|e| e.0)
}

impl<'a> Evaluator<'a> {
    pub fn new(nlp: &'a dyn Nlp, jacobian: &[(usize, usize)]) -> Evaluator<'a> {
        Evaluator {
            nlp,
            time: Duration::ZERO,
            jac_rows: jacobian.iter().map(|&(r, _)| r).collect(),
            scaling: Scaling {
                objective: 1.0,
                rows: vec![1.0; nlp.n_constraints()],
            },
            lambda: vec![0.0; nlp.n_constraints()],
            panicked: None,
            convex: false,
        }
    }

    fn timed<T>(
        &mut self,
        f: impl FnOnce(&dyn Nlp, &mut Option<String>) -> Result<T, String>,
    ) -> Result<T, String> {
        let start = Instant::now();
        let out = f(self.nlp, &mut self.panicked);
        self.time += start.elapsed();
        out
    }

    /// Unscaled `f(x)`.
    pub fn objective(&mut self, x: &[f64]) -> Result<f64, String> {
        self.timed(|nlp, panicked| {
            let f = guarded("objective", panicked, || nlp.objective(x))?;
            finite("objective", &[f])?;
            Ok(f)
        })
    }

    /// Unscaled `∇f(x)`.
    pub fn gradient(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), String> {
        self.timed(|nlp, panicked| {
            guarded("gradient", panicked, || nlp.gradient(x, out))?;
            finite("gradient", out)
        })
    }

    /// Unscaled `g(x)`.
    pub fn constraints(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), String> {
        self.timed(|nlp, panicked| {
            guarded("constraints", panicked, || nlp.constraints(x, out))?;
            finite("constraints", out)
        })
    }

    /// Unscaled Jacobian values.
    pub fn jacobian(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), String> {
        self.timed(|nlp, panicked| {
            guarded("Jacobian", panicked, || nlp.jacobian_values(x, out))?;
            finite("Jacobian", out)
        })
    }

    /// Scales Jacobian values (triplet order) by their rows' factors.
    pub fn scale_jacobian(&self, values: &mut [f64]) {
        for (v, &r) in values.iter_mut().zip(&self.jac_rows) {
            *v *= self.scaling.rows[r];
        }
    }

    /// The Hessian of the scaled Lagrangian `s_f f + Σ λ̃_i s_i g_i` (its
    /// positive semidefinite modification where [`Evaluator::convex`] and
    /// the NLP has one).
    pub fn hessian(
        &mut self,
        x: &[f64],
        scaled_lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        for ((l, &lt), &s) in self
            .lambda
            .iter_mut()
            .zip(scaled_lambda)
            .zip(&self.scaling.rows)
        {
            *l = lt * s;
        }
        let sigma = self.scaling.objective;
        let lambda = std::mem::take(&mut self.lambda);
        let convex = self.convex;
        let out = self.timed(|nlp, panicked| {
            guarded("Hessian", panicked, || {
                if !(convex && nlp.convex_hessian_values(x, sigma, &lambda, out)?) {
                    nlp.hessian_values(x, sigma, &lambda, out)?;
                }
                Ok(())
            })?;
            finite("Hessian", out)
        });
        self.lambda = lambda;
        out
    }
}
