//! Times SLSQP on a chain of `n` variables with `n/2` nonlinear equality
//! rows, to choose `nlopt::MAX_VARS` and fit `SECONDS_PER_CUBIC_UNIT`.
//!
//! ```text
//! cargo run --release -p nlopt --example scaling -- 100 200 400 800
//! ```
#[path = "../tests/common/chain.rs"]
mod chain;

use std::time::Instant;

use nlp::{Options, Solver};

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("sizes are integers"))
        .collect();
    let sizes = if sizes.is_empty() {
        vec![50, 100, 200, 400]
    } else {
        sizes
    };
    println!(
        "      n   status        evals   wall [s]   s/eval   est. MiB  est. s/iter  violation"
    );
    for n in sizes {
        let problem = chain::Chain { n };
        let start = Instant::now();
        let s = nlopt::Slsqp.solve(&problem, &Options::default()).unwrap();
        let wall = start.elapsed().as_secs_f64();
        let (bytes, per_iter) = nlopt::estimate_split(n, n / 2, 0);
        println!(
            "{n:7}   {:12} {:6} {wall:10.3} {:8.4} {:10.1} {per_iter:12.4} {:10.2e}",
            s.status.kind.as_str(),
            s.iterations,
            wall / s.iterations as f64,
            bytes / (1u64 << 20) as f64,
            s.max_violation
        );
    }
}
