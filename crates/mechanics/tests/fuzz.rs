//! A bounded fuzz run of the model-file parser: mutations of every shipped
//! model file and random TOML trees built from the format's own keys. No
//! input may panic or hang; every failure must be an error value with a
//! field. `OPTCON_FUZZ_INPUTS=N` runs N inputs (default 20 000).

use mechanics::parse;
use std::path::Path;
use std::time::{Duration, Instant};

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 11
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
        items[self.below(items.len())]
    }
}

/// Keys and headers of the format, and values of every kind and edge.
const KEYS: &[&str] = &[
    "name",
    "title",
    "gravity",
    "base",
    "length",
    "mass",
    "com",
    "inertia",
    "inertia_about",
    "angle",
    "coordinate",
    "relative_to",
    "sign",
    "offset",
    "segment",
    "at",
    "point",
    "force",
    "joint",
    "joints",
    "coordinates",
    "gain",
    "pcsa",
    "lower",
    "upper",
    "duration",
    "nt",
    "nk",
    "criteria",
    "weights",
    "control_bounds",
    "zero_end_accelerations",
    "q",
    "qdot",
    "terms",
    "kind",
    "description",
    "variant",
    "outputs",
    "elbow",
    "shoulder",
    "hip",
    "knee",
];
const HEADERS: &[&str] = &[
    "[[coordinate]]",
    "[[segment]]",
    "[segment.angle]",
    "[[point]]",
    "[[point_mass]]",
    "[[point_force]]",
    "[[actuator]]",
    "[problem]",
    "[[problem.condition]]",
    "[[problem.restriction]]",
    "[[problem.variant]]",
    "[[problem.point_constraint]]",
    "[[output]]",
    "[problem.weights]",
];
const VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "2.5",
    "1e308",
    "1e999",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "0x10",
    "9223372036854775807",
    "-9223372036854775808",
    "true",
    "\"\"",
    "\"start\"",
    "\"end\"",
    "\"3*pi/4\"",
    "\"-90 deg\"",
    "\"((((1\"",
    "\"1/0\"",
    "\"pi*pi*pi\"",
    "\"é\"",
    "\"cc\"",
    "\"forearm\"",
    "\"elbow\"",
    "[]",
    "[1]",
    "[1, 2]",
    "[1, 2, 3]",
    "[\"cc\", \"qx\"]",
    "{}",
    "{ elbow = 1.0 }",
    "{ elbow = \"x\" }",
    "[[1]]",
    "1979-05-27",
    "'''a'''",
];
const NOISE: &[&str] = &[
    "=", "\"", "[", "]", "{", "}", ",", ".", "\n", "#", " ", "\t", "\\", "'", "é", "\u{0}",
    "\u{feff}", "[[", "]]", "-", "e", "deg", "pi", "(", ")",
];

fn mutate(rng: &mut Lcg, text: &str) -> String {
    let mut s: Vec<char> = text.chars().collect();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(s.len() + 1);
        match rng.below(7) {
            0 if !s.is_empty() => {
                let end = (at + 1 + rng.below(40)).min(s.len());
                s.drain(at.min(s.len())..end);
            }
            1 => s.splice(at..at, rng.pick(NOISE).chars()).for_each(drop),
            2 => s.splice(at..at, rng.pick(VALUES).chars()).for_each(drop),
            3 => {
                let line = format!("\n{} = {}\n", rng.pick(KEYS), rng.pick(VALUES));
                s.splice(at..at, line.chars()).for_each(drop);
            }
            4 => {
                let line = format!("\n{}\n", rng.pick(HEADERS));
                s.splice(at..at, line.chars()).for_each(drop);
            }
            5 => s.truncate(at),
            _ => {
                // Replace a number-looking run by another value.
                let text: String = s.iter().collect();
                let lines: Vec<&str> = text.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let k = rng.below(lines.len());
                let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                if let Some((key, _)) = lines[k].split_once('=') {
                    out[k] = format!("{key}= {}", rng.pick(VALUES));
                } else {
                    out.swap(k, rng.below(lines.len()));
                }
                s = out.join("\n").chars().collect();
            }
        }
    }
    s.into_iter().collect()
}

fn tree(rng: &mut Lcg) -> String {
    let mut out = String::new();
    for _ in 0..rng.below(6) {
        out += &format!("{} = {}\n", rng.pick(KEYS), rng.pick(VALUES));
    }
    for _ in 0..rng.below(12) {
        out += rng.pick(HEADERS);
        out.push('\n');
        for _ in 0..rng.below(6) {
            out += &format!("{} = {}\n", rng.pick(KEYS), rng.pick(VALUES));
        }
    }
    out
}

#[test]
fn the_parser_never_panics_or_hangs_on_mutated_files_and_random_trees() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    let mut corpus: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    corpus.sort();
    assert!(!corpus.is_empty());
    let inputs: usize = std::env::var("OPTCON_FUZZ_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000);
    let mut rng = Lcg(0x5eed);
    let (mut accepted, mut refused) = (0usize, 0usize);
    let mut slowest = Duration::ZERO;
    let started = Instant::now();
    for k in 0..inputs {
        let text = if k % 4 == 3 {
            tree(&mut rng)
        } else {
            let base = &corpus[rng.below(corpus.len())];
            mutate(&mut rng, base)
        };
        let t = Instant::now();
        let result = std::panic::catch_unwind(|| parse(Path::new("fuzz.toml"), &text));
        let took = t.elapsed();
        slowest = slowest.max(took);
        assert!(
            took < Duration::from_secs(2),
            "input {k} took {took:?}:\n{text}"
        );
        match result {
            Ok(Ok(_)) => accepted += 1,
            Ok(Err(e)) => {
                assert!(
                    !e.field.is_empty() && !e.message.is_empty(),
                    "input {k}: {e:?}"
                );
                refused += 1;
            }
            Err(_) => panic!("input {k} panicked the parser:\n{text}"),
        }
    }
    eprintln!(
        "fuzz: {inputs} inputs in {:.1} s ({accepted} accepted, {refused} refused), slowest {slowest:?}",
        started.elapsed().as_secs_f64()
    );
    assert_eq!(accepted + refused, inputs);
    // The mutations must reach past the syntax into the checks.
    assert!(accepted > 0, "no mutated file was accepted");
}
