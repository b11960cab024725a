//! Many threads solving at once all succeed: the process-wide lock
//! serialises Ipopt + MUMPS, which would otherwise crash.
mod common;

use common::{assert_hs071_optimum, Hs071};
use nlp::{Options, Solver, StatusKind};

#[test]
fn eight_threads_solving_hs071_repeatedly_all_succeed() {
    let handles: Vec<_> = (0..8)
        .map(|_| {
            std::thread::spawn(|| {
                (0..4)
                    .map(|_| {
                        let s = ipopt::Ipopt
                            .solve(&Hs071::new(), &Options::default())
                            .unwrap();
                        assert_eq!(s.status.kind, StatusKind::Solved, "{:?}", s.status);
                        assert_hs071_optimum(&s.x, s.objective, 1e-6);
                        s.objective
                    })
                    .count()
            })
        })
        .collect();
    let solved: usize = handles
        .into_iter()
        .map(|h| h.join().expect("a solving thread panicked"))
        .sum();
    assert_eq!(solved, 32);
}
