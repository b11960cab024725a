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

/// What a sweep's folder holds, written as `sweep-plan.json` by every run
/// (and every shard) into it: a case's folder name means one thing only in
/// one plan, so a run with another model, criterion, backend, grid or set
/// of cases is refused there, and `optcon sweep merge` knows every case.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    /// The model file, as resolved.
    pub model: String,
    /// The criterion.
    pub criterion: String,
    /// The backend.
    pub backend: String,
    /// N_t of every case (unless swept).
    pub nt: Option<usize>,
    /// N_k of every case (unless swept).
    pub nk: Option<usize>,
    /// The `--set` texts, in order.
    pub settings: Vec<String>,
}

/// The plan's file name in a sweep's folder.
pub const PLAN_FILE: &str = "sweep-plan.json";

impl Plan {
    /// Its cases, in order.
    pub fn cases(&self) -> Result<Vec<SweepCase>, String> {
        let settings = self
            .settings
            .iter()
            .map(|s| parse_setting(s))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(cases(&settings))
    }

    /// Reads `dir`'s plan, if it has one.
    pub fn read(dir: &std::path::Path) -> Result<Option<Plan>, String> {
        let path = dir.join(PLAN_FILE);
        match std::fs::read(&path) {
            Ok(bytes) => serde_json::from_slice(&bytes)
                .map(Some)
                .map_err(|e| format!("{}: {e}", path.display())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(format!("{}: {e}", path.display())),
        }
    }

    /// Writes it into `dir`, or checks that `dir` holds the same plan.
    pub fn claim(&self, dir: &std::path::Path) -> Result<(), String> {
        match Plan::read(dir)? {
            Some(existing) if existing == *self => Ok(()),
            Some(existing) => Err(format!(
                "{} holds another sweep ({}); its results would mix with this one's: use another --out",
                dir.display(),
                existing.describe()
            )),
            None => {
                let bytes = serde_json::to_vec_pretty(self).map_err(|e| e.to_string())?;
                crate::export::write_atomic(&dir.join(PLAN_FILE), &bytes)
                    .map_err(|e| format!("{}: {e}", dir.join(PLAN_FILE).display()))
            }
        }
    }

    fn describe(&self) -> String {
        let grid =
            |name: &str, v: Option<usize>| v.map(|n| format!(" {name} {n}")).unwrap_or_default();
        format!(
            "{} {} with {}{}{}, --set {}",
            self.model,
            self.criterion,
            self.backend,
            grid("nt", self.nt),
            grid("nk", self.nk),
            self.settings.join(" --set ")
        )
    }
}

/// One shard of a sweep split over several processes or machines: the
/// cases whose position `k` (in [`cases`]' order) has `k mod count = index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based.
    pub index: usize,
    /// How many shards there are.
    pub count: usize,
}

impl Shard {
    /// Parses `--shard I/N`, with I counted from 1 (`1/4` … `4/4`).
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {text}: expected I/N with 1 <= I <= N (e.g. 2/8)");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (i, n): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if i == 0 || i > n {
            return Err(bad());
        }
        Ok(Shard {
            index: i - 1,
            count: n,
        })
    }

    /// The shard of a Slurm job array task, from `SLURM_ARRAY_TASK_ID`,
    /// `SLURM_ARRAY_TASK_COUNT` and `SLURM_ARRAY_TASK_MIN` (the first id,
    /// 0 when absent: `--array=0-7` and `--array=1-8` both give 8 shards);
    /// `None` outside a job array. `var` looks a variable up.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>, String> {
        let (Some(id), Some(count)) = (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT"))
        else {
            return Ok(None);
        };
        let num = |name: &str, v: &str| {
            v.trim()
                .parse::<usize>()
                .map_err(|_| format!("{name}={v}: not a non-negative integer"))
        };
        let id = num("SLURM_ARRAY_TASK_ID", &id)?;
        let count = num("SLURM_ARRAY_TASK_COUNT", &count)?;
        let min = match var("SLURM_ARRAY_TASK_MIN") {
            Some(v) => num("SLURM_ARRAY_TASK_MIN", &v)?,
            None => 0,
        };
        if id < min || id - min >= count || count == 0 {
            return Err(format!(
                "SLURM_ARRAY_TASK_ID={id} with SLURM_ARRAY_TASK_MIN={min} and SLURM_ARRAY_TASK_COUNT={count}: the ids must run from MIN to MIN + COUNT - 1 in steps of 1"
            ));
        }
        Ok(Some(Shard {
            index: id - min,
            count,
        }))
    }

    /// Whether the case at position `k` is this shard's.
    pub fn owns(self, k: usize) -> bool {
        k % self.count == self.index
    }

    /// The file name of this shard's summary: `shard-2-of-8.json`.
    pub fn summary_name(self) -> String {
        format!("shard-{}-of-{}.json", self.index + 1, self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index + 1, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_takes_one_plan_only() {
        let dir = std::env::temp_dir().join(format!("optcon-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let plan = Plan {
            model: "models/arm_sagittal.toml".into(),
            criterion: "cc".into(),
            backend: "ipopt".into(),
            nt: None,
            nk: None,
            settings: vec!["T=0.5:0.7:0.1".into()],
        };
        plan.claim(&dir).unwrap();
        // The same plan again (a rerun, another shard): accepted.
        plan.claim(&dir).unwrap();
        assert_eq!(Plan::read(&dir).unwrap().unwrap().cases().unwrap().len(), 3);
        let other = Plan {
            criterion: "ct".into(),
            ..plan.clone()
        };
        let e = other.claim(&dir).unwrap_err();
        assert!(
            e.contains("holds another sweep") && e.contains("arm_sagittal.toml cc"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn shards_parse_and_split_the_cases_without_overlap() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 1, count: 4 });
        for bad in ["0/4", "5/4", "a/4", "3", "1/0", "-1/4"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        // Every one of 10 cases belongs to exactly one of 3 shards.
        let shards: Vec<Shard> = (1..=3)
            .map(|i| Shard::parse(&format!("{i}/3")).unwrap())
            .collect();
        for k in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.owns(k)).count(), 1, "case {k}");
        }
        assert_eq!(shards[2].summary_name(), "shard-3-of-3.json");
    }

    #[test]
    fn a_slurm_array_task_is_a_shard() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |name: &str| {
                pairs
                    .iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(Shard::from_slurm(env(&[])).unwrap(), None);
        // --array=1-8: task 1 is the first shard.
        let s = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]))
        .unwrap();
        assert_eq!(s, Some(Shard { index: 0, count: 8 }));
        // --array=0-7 without MIN in the environment.
        let s = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ]))
        .unwrap();
        assert_eq!(s, Some(Shard { index: 7, count: 8 }));
        assert!(Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ]))
        .is_err());
        assert!(Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ]))
        .is_err());
    }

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
