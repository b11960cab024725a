//! Finds the system NLopt, emits its link flags, records its version and
//! generates bindings to `nlopt.h`.
//!
//! Offline and explicit, in this order:
//! 1. `pkg-config nlopt` (Debian's libnlopt-dev ships `nlopt.pc`);
//! 2. the `NLOPT_DIR` environment variable: `$NLOPT_DIR/include/nlopt.h` and
//!    `$NLOPT_DIR/lib` (or `lib64`), linked as `-lnlopt`; the version is read
//!    from a `nlopt.pc` under `$NLOPT_DIR/lib*/[<triplet>/]pkgconfig` when
//!    present, else recorded as `"unknown"`;
//! 3. otherwise one failure message naming every attempt and the package.
//!
//! Nothing is downloaded or compiled here besides running bindgen. The
//! crates.io `nlopt` crate is deliberately not used: it builds its own NLopt
//! with cmake, and a bundled static copy would silently replace the system one.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};

const HEADER: &str = "nlopt.h";
const PACKAGE_HINT: &str = "apt-get install libnlopt-dev";

/// What a successful probe found.
struct Found {
    include_dirs: Vec<PathBuf>,
    version: String,
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=NLOPT_DIR");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");

    let mut attempts = Vec::new();
    let found = probe_pkg_config(&mut attempts)
        .or_else(|| probe_nlopt_dir(&mut attempts))
        .unwrap_or_else(|| {
            panic!(
                "nlopt-sys: could not find NLopt ({HEADER} and libnlopt).\n\
                 Tried:\n  - {}\n\
                 Install it with `{PACKAGE_HINT}`, or set NLOPT_DIR to a prefix \
                 holding include/{HEADER} and lib/libnlopt.so.",
                attempts.join("\n  - ")
            )
        });

    // pkg-config may report no include directory for /usr/include (it
    // strips system paths), so the usual system places are searched too.
    let mut search = found.include_dirs.clone();
    search.extend(["/usr/include", "/usr/local/include"].map(PathBuf::from));
    let header = search
        .iter()
        .map(|d| d.join(HEADER))
        .find(|p| p.is_file())
        .unwrap_or_else(|| {
            panic!(
                "nlopt-sys: NLopt was found but {HEADER} is in none of {search:?}; install it with `{PACKAGE_HINT}`"
            )
        });
    println!("cargo:rerun-if-changed={}", header.display());
    println!("cargo:rustc-env=OPTCON_NLOPT_VERSION={}", found.version);
    if let Some(dir) = header.parent() {
        // Seen by dependents with `links` as DEP_NLOPT_INCLUDE.
        println!("cargo:include={}", dir.display());
    }

    generate_bindings(&header, &found.include_dirs);
}

fn probe_pkg_config(attempts: &mut Vec<String>) -> Option<Found> {
    match pkg_config::Config::new()
        .cargo_metadata(true)
        .probe("nlopt")
    {
        Ok(lib) => Some(Found {
            include_dirs: lib.include_paths,
            version: lib.version,
        }),
        Err(e) => {
            let text = e.to_string();
            let first = text
                .lines()
                .map(str::trim)
                .find(|l| !l.is_empty())
                .unwrap_or("failed")
                .to_string();
            attempts.push(format!("pkg-config nlopt: {first}"));
            None
        }
    }
}

fn probe_nlopt_dir(attempts: &mut Vec<String>) -> Option<Found> {
    let Some(dir) = env::var_os("NLOPT_DIR").map(PathBuf::from) else {
        attempts.push("NLOPT_DIR: not set".to_string());
        return None;
    };
    let include = dir.join("include");
    if !include.join(HEADER).is_file() {
        attempts.push(format!(
            "NLOPT_DIR={}: no {}",
            dir.display(),
            include.join(HEADER).display()
        ));
        return None;
    }
    let lib_dirs: Vec<PathBuf> = [dir.join("lib"), dir.join("lib64")]
        .into_iter()
        .filter(|d| d.is_dir())
        .collect();
    if lib_dirs.is_empty() {
        attempts.push(format!(
            "NLOPT_DIR={}: no lib or lib64 directory",
            dir.display()
        ));
        return None;
    }
    for lib_dir in &lib_dirs {
        println!("cargo:rustc-link-search=native={}", lib_dir.display());
    }
    println!("cargo:rustc-link-lib=nlopt");
    // lib/pkgconfig, or a multiarch lib/<triplet>/pkgconfig.
    let version = lib_dirs
        .iter()
        .flat_map(|d| {
            let subdirs = fs::read_dir(d)
                .into_iter()
                .flatten()
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_dir());
            std::iter::once(d.clone()).chain(subdirs)
        })
        .find_map(|d| pc_version(&d.join("pkgconfig").join("nlopt.pc")))
        .unwrap_or_else(|| "unknown".to_string());
    Some(Found {
        include_dirs: vec![include],
        version,
    })
}

/// The `Version:` field of a pkg-config file, if any.
fn pc_version(path: &Path) -> Option<String> {
    let text = fs::read_to_string(path).ok()?;
    text.lines().find_map(|line| {
        let v = line.trim().strip_prefix("Version:")?.trim();
        (!v.is_empty()).then(|| v.to_string())
    })
}

fn generate_bindings(header: &Path, include_dirs: &[PathBuf]) {
    let args: Vec<String> = include_dirs
        .iter()
        .map(|d| format!("-I{}", d.display()))
        .collect();
    let bindings = bindgen::Builder::default()
        .header(header.to_string_lossy())
        .clang_args(&args)
        .allowlist_function("nlopt_.*")
        .allowlist_type("nlopt_opt|nlopt_func|nlopt_mfunc|nlopt_algorithm|nlopt_result")
        // A C enum returned by value must not become a Rust enum: an
        // unexpected code would be undefined behaviour. A newtype keeps any
        // integer.
        .newtype_enum("nlopt_algorithm|nlopt_result")
        .layout_tests(false)
        .generate_comments(true)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .generate()
        .unwrap_or_else(|e| panic!("nlopt-sys: bindgen failed on {}: {e}", header.display()));
    let out =
        PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR is set by cargo")).join("bindings.rs");
    bindings
        .write_to_file(&out)
        .unwrap_or_else(|e| panic!("nlopt-sys: cannot write {}: {e}", out.display()));
}
