//! Fixtures shared by the integration tests.
#![allow(dead_code)]

use mechanics::ModelFile;
use optcon::Backend;
use std::path::PathBuf;

/// Every model file shipped in models/.
pub fn model_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(optcon::models_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no model files found");
    v
}

/// A shipped model by name.
pub fn model(name: &str) -> ModelFile {
    mechanics::load(&optcon::resolve_model(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// The backends that can run in this build, by their own availability.
pub fn available_backends() -> Vec<Backend> {
    Backend::ALL
        .into_iter()
        .filter(|b| matches!(b.availability(), nlp::Availability::Available { .. }))
        .collect()
}

/// The settings the bench uses.
pub fn options() -> nlp::Options {
    nlp::Options {
        constraint_tolerance: Some(1e-8),
        max_iterations: Some(3000),
        ..nlp::Options::default()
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
}

/// The reference backend (the first available): model-behaviour tests use it,
/// the conformance suite checks the others against it.
pub fn reference_backend() -> Vec<Backend> {
    available_backends().into_iter().take(1).collect()
}

/// The record of one solve of `model` (its `variant`, if named) under
/// `criterion` with `backend` on N_t = `nt`, N_k = `nt` + 1, quietly.
pub fn solve_run(
    model: &ModelFile,
    variant: Option<&str>,
    criterion: tfe::Criterion,
    backend: Backend,
    nt: usize,
    options: nlp::Options,
) -> optcon::Run {
    let variant = variant.map(|name| {
        model
            .problem
            .variants
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variant {name}", model.name))
            .clone()
    });
    let case = optcon::Case {
        model,
        variant: variant.as_ref(),
        criterion,
        backend,
        grid: optcon::GridOverride {
            nt: Some(nt),
            nk: Some(nt + 1),
        },
        starts: 1,
        options,
        progress: optcon::progress::Progress::Quiet,
        force: false,
    };
    optcon::solve_case(&case).unwrap().run
}
