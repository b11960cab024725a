//! Every model's report, opened in a headless browser (Debian's `chromium`,
//! installed by `scripts/install-deps.sh`): the page must render without a
//! script error and its animation must advance when played. A screenshot
//! of each report lands beside it in the test's output folder
//! (`target/tmp/reports/<model>/`), for a person to look at.

mod common;

use optcon::progress::Progress;
use optcon::{solve_case, Case, GridOverride};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The browser: `OPTCON_CHROMIUM`, else `chromium` on the PATH.
fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("OPTCON_CHROMIUM") {
        return p.into();
    }
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("chromium"))
            .find(|p| p.is_file())
    });
    found.unwrap_or_else(|| {
        panic!(
            "the report test needs a headless browser: install Debian's chromium (scripts/install-deps.sh does), or set OPTCON_CHROMIUM"
        )
    })
}

fn browser(dir: &Path, args: &[&str], url: &str) -> String {
    let profile = dir.join("profile");
    let out = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(url)
        .output()
        .expect("chromium runs");
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The `data-selftest` attribute of the dumped DOM, unescaped.
fn selftest(dom: &str) -> serde_json::Value {
    let raw = dom
        .split("data-selftest=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .unwrap_or_else(|| {
            panic!(
                "the page wrote no self-test result:\n{}",
                &dom[..dom.len().min(2000)]
            )
        });
    let text = raw
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

/// Opens a page without animations, returns its self-test result and takes a screenshot.
fn open(dir: &Path, file: &Path) -> serde_json::Value {
    let url = format!("file://{}", file.canonicalize().unwrap().display());
    let dom = browser(
        dir,
        &["--virtual-time-budget=2000", "--dump-dom"],
        &format!("{url}#selftest"),
    );
    let result = selftest(&dom);
    assert_eq!(
        result["errors"],
        serde_json::json!([]),
        "{}: script errors",
        file.display()
    );
    let shot = file.with_extension("png");
    browser(
        dir,
        &[
            &format!("--screenshot={}", shot.display()),
            "--window-size=1280,2600",
        ],
        &url,
    );
    assert!(std::fs::read(&shot).unwrap().starts_with(b"\x89PNG"));
    result
}

fn case<'a>(
    model: &'a mechanics::ModelFile,
    criterion: &str,
    backend: optcon::Backend,
) -> Case<'a> {
    Case {
        model,
        variant: None,
        criterion: criterion.parse().unwrap(),
        backend,
        grid: GridOverride::default(),
        starts: 1,
        options: common::options(),
        progress: Progress::Quiet,
        force: false,
    }
}

#[test]
fn comparison_and_sweep_pages_render_with_their_overlays() {
    use optcon::compare::{compare_all, Tolerances};
    let root = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("reports")
        .join("overlays");
    std::fs::create_dir_all(&root).unwrap();
    let model = common::model("arm_sagittal");
    let backends: Vec<optcon::Backend> = common::available_backends()
        .into_iter()
        .filter(|b| *b != optcon::Backend::Slsqp)
        .collect();
    let mut runs = Vec::new();
    for criterion in ["cc", "qj"] {
        for &b in &backends {
            runs.push(solve_case(&case(&model, criterion, b)).unwrap().run);
        }
    }
    let tol = Tolerances::parse("1e-6,1e-4").unwrap();
    let comparisons = compare_all(&runs, &tol);
    let page = optcon::report::compare_page(&[&model], &runs, &comparisons, &tol);
    let file = optcon::report::write_page(&root, "comparison.html", &page).unwrap();
    let result = open(&root, &file);
    let html = std::fs::read_to_string(&file).unwrap();
    let pairs: usize = comparisons.iter().map(|c| c.pairs.len()).sum();
    assert_eq!(pairs, backends.len() - 1 + backends.len() - 1);
    let verdicts = html.matches(">agree</td>").count()
        + html.matches(">disagree</td>").count()
        + html.matches(">one failed</td>").count()
        + html.matches(">both failed</td>").count();
    assert_eq!(verdicts, pairs);
    // Two coordinates and two controls, each with every run overlaid; one cost table row per run.
    assert_eq!(result["svgs"], 4);
    // Every overlay plot has a legend entry per run.
    assert_eq!(html.matches("class=\"legend\"").count(), 4 * runs.len());

    // A sweep over N_k, read back the way `optcon sweep` reads its result files.
    let mut cases = Vec::new();
    for nk in [5, 9, 17] {
        let mut c = case(&model, "cc", backends[0]);
        c.grid.nk = Some(nk);
        let solved = solve_case(&c).unwrap();
        let file = optcon::export::SolutionFile {
            model_file: "models/arm_sagittal.toml".into(),
            run: &solved.run,
            versions: String::new(),
            trajectory: optcon::export::trajectory(&model, &solved.problem, &solved.solution.x),
            series: &solved.series,
        };
        let json = serde_json::to_value(&file).unwrap();
        let sc = optcon::report::SweepCase::from_json(&format!("nk{nk}"), &json);
        assert_eq!((sc.nk, sc.c.len(), sc.controls.len()), (nk, nk, 2));
        assert_eq!(sc.objective, solved.run.objective);
        cases.push(sc);
    }
    let page = optcon::report::sweep_page("arm_sagittal", &cases);
    let file = optcon::report::write_page(&root, "sweep.html", &page).unwrap();
    let result = open(&root, &file);
    // Objective and force norm against N_k, and each control in every case.
    assert_eq!(result["svgs"], 4);
}

#[test]
fn every_models_report_renders_and_its_animation_plays() {
    let backend = common::available_backends()[0];
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reports");
    for path in common::model_files() {
        let model = mechanics::load(&path).unwrap();
        let solved = solve_case(&case(&model, &model.problem.criteria[0], backend)).unwrap();
        let dir = root.join(&model.name);
        std::fs::create_dir_all(&dir).unwrap();
        let page = optcon::report::solve_page(&model, &solved, "test build");
        let file = optcon::report::write_page(&dir, "report.html", &page).unwrap();
        let url = format!("file://{}", file.canonicalize().unwrap().display());

        let dom = browser(
            &dir,
            &["--virtual-time-budget=4000", "--dump-dom"],
            &format!("{url}#selftest"),
        );
        let result = selftest(&dom);
        let name = &model.name;
        assert_eq!(
            result["errors"],
            serde_json::json!([]),
            "{name}: script errors"
        );
        assert_eq!(result["movies"], 1, "{name}");
        let (before, after) = (&result["before"][0], &result["after"][0]);
        assert!(
            after.as_u64().unwrap() > before.as_u64().unwrap(),
            "{name}: the animation did not advance: {result}"
        );
        assert!(result["svgs"].as_u64().unwrap() >= 6, "{name}: {result}");

        let shot = dir.join("report.png");
        let _ = std::fs::remove_file(&shot);
        browser(
            &dir,
            &[
                &format!("--screenshot={}", shot.display()),
                "--window-size=1280,2600",
            ],
            &url,
        );
        let png = std::fs::read(&shot).unwrap_or_else(|e| panic!("{name}: no screenshot: {e}"));
        assert!(
            png.starts_with(b"\x89PNG") && png.len() > 20_000,
            "{name}: {} bytes",
            png.len()
        );
    }
}
