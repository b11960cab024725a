//! `max_wall_time` maps to Ipopt 3.11's `max_cpu_time`, the process' CPU time.
mod common;

use common::Hs071;
use nlp::{EvalError, Nlp, Options, Solver, StatusKind};

/// HS071 whose objective burns tens of milliseconds of CPU per call.
struct Busy(Hs071);

impl Nlp for Busy {
    fn n_vars(&self) -> usize {
        4
    }
    fn n_constraints(&self) -> usize {
        2
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.0.variable_bounds(l, u)
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.0.constraint_bounds(l, u)
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.0.initial_point(x)
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        // A fixed amount of work, so the CPU time spent does not depend on
        // how busy the machine is (a wall-clock spin could be descheduled).
        let mut spin = 0u64;
        for i in 0..20_000_000u64 {
            spin = std::hint::black_box(spin.wrapping_add(i));
        }
        std::hint::black_box(spin);
        self.0.objective(x)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.0.gradient(x, g)
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.0.constraints(x, g)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.0.jacobian_structure()
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        self.0.jacobian_values(x, v)
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.0.hessian_structure()
    }
    fn hessian_values(&self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        self.0.hessian_values(x, s, l, v)
    }
}

#[test]
fn a_tiny_time_limit_ends_with_time_limit() {
    let options = Options {
        max_wall_time: Some(0.01),
        ..Options::default()
    };
    let s = ipopt::Ipopt.solve(&Busy(Hs071::new()), &options).unwrap();
    assert_eq!(s.status.kind, StatusKind::TimeLimit, "{:?}", s.status);
    assert_eq!(s.status.raw_name, "Maximum_CpuTime_Exceeded");
    assert!(s.iterations < 5, "{} iterations", s.iterations);
}
