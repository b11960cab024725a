//! `bench --report DIR`: a page per solve, the index linking them, the
//! comparison; a path that is neither FILE.md nor a folder is refused
//! before anything is solved.

fn bench(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn report_folder_has_a_page_per_solve_and_an_index() {
    let dir = std::env::temp_dir().join(format!("bench-report-{}", std::process::id()));
    let out = bench(&[
        "--backend",
        "sqp",
        "--model",
        "arm_horizontal_small",
        "--criterion",
        "all",
        "--nt",
        "8",
        "--report",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for crit in ["cc", "ct", "qj"] {
        let page = format!("arm_horizontal_small-{crit}-sqp-nt8.html");
        assert!(
            index.contains(&format!("href=\"{page}\"")),
            "{page} not linked"
        );
        let html = std::fs::read_to_string(dir.join(&page)).unwrap();
        assert!(html.contains("class=\"movie\""), "{page}");
    }
    assert!(index.contains("href=\"comparison.html\""));
    // One backend: the comparison page still overlays the three criteria.
    let comparison = std::fs::read_to_string(dir.join("comparison.html")).unwrap();
    assert!(comparison.contains("α_cc") && comparison.contains("α_qj"));
    assert!(dir.join("comparison.md").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_report_path_with_another_extension_is_refused_first() {
    let out = bench(&[
        "--backend",
        "sqp",
        "--model",
        "arm_horizontal_small",
        "--report",
        "comparison.txt",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("expected FILE.md"), "{err}");
    // Refused before solving: no solve line was printed.
    assert!(!String::from_utf8_lossy(&out.stdout).contains("arm_horizontal_small "));
}
