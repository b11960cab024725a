//! Many whole solves at once, as a sweep run from a thread pool does them:
//! more threads than cores, every available backend interleaved, each
//! result the same as the same solve run alone. Ipopt + MUMPS is not
//! thread-safe (`capabilities().thread_safe` is false) and runs behind a
//! process-wide lock; SLSQP and the SQP say they are and run in parallel.

mod common;
use common::{available_backends, model, options, solve_run};
use optcon::{Backend, Run};
use tfe::Criterion;

/// Threads per core of this machine, at least.
const OVERSUBSCRIPTION: usize = 4;
/// Solves per thread.
const SOLVES: usize = 6;

const CASES: [(&str, Criterion); 2] = [
    ("arm_horizontal_small", Criterion::Cc),
    ("arm_sagittal", Criterion::Qv),
];

fn solve(backend: Backend, name: &str, criterion: Criterion) -> Run {
    solve_run(&model(name), None, criterion, backend, 8, options())
}

#[test]
fn more_threads_than_cores_solve_every_backend_at_once_without_a_crash() {
    let backends = available_backends();
    for b in &backends {
        let caps = b.solver().unwrap().capabilities();
        assert_eq!(caps.thread_safe, *b != Backend::Ipopt, "{b}");
    }
    // Each (backend, case) alone first: the reference results.
    let jobs: Vec<(Backend, &str, Criterion)> = backends
        .iter()
        .flat_map(|&b| CASES.iter().map(move |&(m, c)| (b, m, c)))
        .collect();
    let alone: Vec<Run> = jobs.iter().map(|&(b, m, c)| solve(b, m, c)).collect();
    for r in &alone {
        assert!(
            r.succeeded(),
            "{} {} {}: {}",
            r.model,
            r.criterion,
            r.backend,
            r.status
        );
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (OVERSUBSCRIPTION * cores).max(8);
    let results: Vec<Vec<(usize, Run)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let jobs = &jobs;
                scope.spawn(move || {
                    (0..SOLVES)
                        .map(|k| {
                            let j = (t + k) % jobs.len();
                            let (b, m, c) = jobs[j];
                            (j, solve(b, m, c))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a solving thread panicked"))
            .collect()
    });
    let mut solved = 0;
    for (j, r) in results.iter().flatten() {
        let reference = &alone[*j];
        let what = format!("{} {} {}", r.model, r.criterion, r.backend);
        assert_eq!(r.status, reference.status, "{what}");
        assert_eq!(r.iterations, reference.iterations, "{what}");
        assert_eq!(
            r.objective, reference.objective,
            "{what}: not the result of the solve alone"
        );
        solved += 1;
    }
    assert_eq!(solved, threads * SOLVES);
    eprintln!(
        "{threads} threads on {cores} cores, {solved} solves over {} backends: all equal to the solves alone",
        backends.len()
    );
}
