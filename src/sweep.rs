//! Parameter sweeps: the cases of `optcon sweep`, one result folder each.
//!
//! `--set T=0.3:1.0:0.05` (an inclusive range) or `--set nk=17,21,33` (a
//! list); several `--set` give their Cartesian product. Each case runs as its
//! own `optcon solve` process (Ipopt + MUMPS is not thread-safe, so
//! processes are how a sweep uses several cores) and writes its folder; a
//! case whose `solution.json` exists is not solved again.

use std::fmt;

/// A parameter a sweep can vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parameter {
    /// The duration T (s).
    Duration,
    /// N_t.
    Nt,
    /// N_k.
    Nk,
}

impl Parameter {
    /// The name on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Parameter::Duration => "T",
            Parameter::Nt => "nt",
            Parameter::Nk => "nk",
        }
    }
    /// The `optcon solve` flag that sets it.
    pub fn flag(self) -> &'static str {
        match self {
            Parameter::Duration => "--duration",
            Parameter::Nt => "--nt",
            Parameter::Nk => "--nk",
        }
    }
}

/// One `--set NAME=VALUES`.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// What it varies.
    pub parameter: Parameter,
    /// Its values, in order.
    pub values: Vec<f64>,
}

/// Parses `T=0.3:1.0:0.05`, `nk=17,21,33` or `nt=16`.
pub fn parse_setting(text: &str) -> Result<Setting, String> {
    let (name, spec) = text
        .split_once('=')
        .ok_or_else(|| format!("--set {text}: expected NAME=VALUES"))?;
    let parameter = match name.trim() {
        "T" | "duration" => Parameter::Duration,
        "nt" => Parameter::Nt,
        "nk" => Parameter::Nk,
        other => {
            return Err(format!(
                "--set {text}: unknown parameter \"{other}\" (expected T, nt or nk)"
            ))
        }
    };
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| format!("--set {text}: \"{s}\" is not a number"))
    };
    let values: Vec<f64> = if let Some((a, rest)) = spec.split_once(':') {
        let (b, step) = rest
            .split_once(':')
            .ok_or_else(|| format!("--set {text}: a range is FROM:TO:STEP"))?;
        let (a, b, step) = (num(a)?, num(b)?, num(step)?);
        if step.is_nan() || step <= 0.0 || b < a {
            return Err(format!("--set {text}: expected FROM <= TO and STEP > 0"));
        }
        let n = ((b - a) / step + 1e-9).floor() as usize;
        if n > 10_000 {
            return Err(format!("--set {text}: {} cases is too many", n + 1));
        }
        (0..=n)
            .map(|k| a + step * k as f64)
            .map(|x| (x * 1e12).round() / 1e12)
            .collect()
    } else {
        spec.split(',').map(num).collect::<Result<_, _>>()?
    };
    if values.is_empty() {
        return Err(format!("--set {text}: no values"));
    }
    for v in &values {
        let ok = match parameter {
            Parameter::Duration => *v > 0.0,
            Parameter::Nt => *v >= 1.0 && v.fract() == 0.0,
            Parameter::Nk => *v >= 2.0 && v.fract() == 0.0,
        };
        if !ok {
            return Err(format!(
                "--set {text}: {v} is not a valid {}",
                parameter.as_str()
            ));
        }
    }
    Ok(Setting { parameter, values })
}

/// One case: a value for each swept parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepCase(pub Vec<(Parameter, f64)>);

impl SweepCase {
    /// A folder name: `T=0.35_nk=21`.
    pub fn label(&self) -> String {
        let parts: Vec<String> = self
            .0
            .iter()
            .map(|(p, v)| format!("{}={v}", p.as_str()))
            .collect();
        parts.join("_")
    }
    /// The `optcon solve` arguments that set it.
    pub fn args(&self) -> Vec<String> {
        self.0
            .iter()
            .flat_map(|(p, v)| [p.flag().to_string(), format!("{v}")])
            .collect()
    }
}

impl fmt::Display for SweepCase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.label())
    }
}

/// The Cartesian product of the settings, first setting outermost.
pub fn cases(settings: &[Setting]) -> Vec<SweepCase> {
    let mut out = vec![SweepCase(Vec::new())];
    for s in settings {
        out = out
            .into_iter()
            .flat_map(|c| {
                s.values.iter().map(move |&v| {
                    let mut next = c.0.clone();
                    next.push((s.parameter, v));
                    SweepCase(next)
                })
            })
            .collect();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_lists_parse() {
        let s = parse_setting("T=0.3:1.0:0.05").unwrap();
        assert_eq!(s.values.len(), 15);
        assert_eq!(s.values[0], 0.3);
        assert_eq!(*s.values.last().unwrap(), 1.0);
        assert_eq!(
            parse_setting("nk=17,21,33").unwrap().values,
            vec![17.0, 21.0, 33.0]
        );
        assert!(parse_setting("nk=1").is_err());
        assert!(parse_setting("x=1").is_err());
        assert!(parse_setting("T=1:0:0.1").is_err());
        assert!(parse_setting("nt=2.5").is_err());
    }

    #[test]
    fn cases_are_the_product() {
        let c = cases(&[
            parse_setting("nt=16,32").unwrap(),
            parse_setting("nk=17,21,33").unwrap(),
        ]);
        assert_eq!(c.len(), 6);
        assert_eq!(c[1].label(), "nt=16_nk=21");
        assert_eq!(c[1].args(), vec!["--nt", "16", "--nk", "21"]);
    }
}
