//! Finds the system Ipopt, emits its link flags, records the Ipopt and MUMPS
//! versions and generates bindings to `IpStdCInterface.h`.
//!
//! Offline and explicit, in this order:
//! 1. `pkg-config ipopt` (Debian's coinor-libipopt-dev ships `ipopt.pc`);
//! 2. the `IPOPT_DIR` environment variable: `$IPOPT_DIR/include/coin` and
//!    `$IPOPT_DIR/lib` (linked as `-lipopt`, the library's own dependencies
//!    resolved by the shared object);
//! 3. otherwise one failure message naming every attempt and the package.
//!
//! Nothing is downloaded or compiled here besides running bindgen.

use std::collections::HashSet;
use std::env;
use std::fs;
use std::path::{Path, PathBuf};

const HEADER: &str = "IpStdCInterface.h";
const PACKAGE_HINT: &str = "apt-get install coinor-libipopt-dev libmumps-seq-dev";

/// What a successful probe found.
struct Found {
    include_dirs: Vec<PathBuf>,
    defines: Vec<(String, Option<String>)>,
    version: String,
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=IPOPT_DIR");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");

    let mut attempts = Vec::new();
    let found = probe_pkg_config(&mut attempts)
        .or_else(|| probe_ipopt_dir(&mut attempts))
        .unwrap_or_else(|| {
            panic!(
                "ipopt-sys: could not find Ipopt's C interface ({HEADER}).\n\
                 Tried:\n  - {}\n\
                 Install it with `{PACKAGE_HINT}`, or set IPOPT_DIR to a prefix \
                 holding include/coin/{HEADER} and lib/libipopt.so.",
                attempts.join("\n  - ")
            )
        });

    let header = found
        .include_dirs
        .iter()
        .map(|d| d.join(HEADER))
        .find(|p| p.is_file())
        .unwrap_or_else(|| {
            panic!(
                "ipopt-sys: Ipopt was found but {HEADER} is in none of {:?}; install it with `{PACKAGE_HINT}`",
                found.include_dirs
            )
        });
    println!("cargo:rerun-if-changed={}", header.display());

    println!("cargo:rustc-env=OPTCON_IPOPT_VERSION={}", found.version);
    println!(
        "cargo:rustc-env=OPTCON_MUMPS_VERSION={}",
        mumps_version(&found.include_dirs)
    );
    if let Ok(joined) = env::join_paths(&found.include_dirs) {
        // Seen by dependents with `links` as DEP_IPOPT_INCLUDE.
        println!("cargo:include={}", joined.to_string_lossy());
    }

    generate_bindings(&header, &found);
}

fn probe_pkg_config(attempts: &mut Vec<String>) -> Option<Found> {
    match pkg_config::Config::new()
        .cargo_metadata(true)
        .probe("ipopt")
    {
        Ok(lib) => {
            let mut defines: Vec<(String, Option<String>)> = lib.defines.into_iter().collect();
            defines.sort();
            Some(Found {
                include_dirs: lib.include_paths,
                defines,
                version: lib.version,
            })
        }
        Err(e) => {
            let first = e.to_string().lines().next().unwrap_or("failed").to_string();
            attempts.push(format!("pkg-config ipopt: {first}"));
            None
        }
    }
}

fn probe_ipopt_dir(attempts: &mut Vec<String>) -> Option<Found> {
    let Some(dir) = env::var_os("IPOPT_DIR").map(PathBuf::from) else {
        attempts.push("IPOPT_DIR: not set".to_string());
        return None;
    };
    let include = dir.join("include").join("coin");
    let lib = dir.join("lib");
    if !include.join(HEADER).is_file() {
        attempts.push(format!(
            "IPOPT_DIR={}: no {}",
            dir.display(),
            include.join(HEADER).display()
        ));
        return None;
    }
    for lib_dir in [lib.clone(), dir.join("lib64")] {
        if lib_dir.is_dir() {
            println!("cargo:rustc-link-search=native={}", lib_dir.display());
        }
    }
    println!("cargo:rustc-link-lib=ipopt");
    let version = header_string_define(&include.join("IpoptConfig.h"), "IPOPT_VERSION")
        .unwrap_or_else(|| "unknown".to_string());
    // The Debian build and any CoinUtils-era build need HAVE_CSTDDEF for the
    // C++-style headers; the C header tolerates it.
    let defines = vec![("HAVE_CSTDDEF".to_string(), None)];
    Some(Found {
        include_dirs: vec![include, dir.join("include")],
        defines,
        version,
    })
}

/// `"5.5.1"` from `#define MUMPS_VERSION "5.5.1"` in the first `dmumps_c.h`
/// found beside Ipopt's headers or in the usual system places; `"unknown"` otherwise.
fn mumps_version(ipopt_includes: &[PathBuf]) -> String {
    let mut dirs: Vec<PathBuf> = Vec::new();
    for d in ipopt_includes {
        dirs.push(d.clone());
        if let Some(parent) = d.parent() {
            dirs.push(parent.to_path_buf());
        }
    }
    if let Some(dir) = env::var_os("IPOPT_DIR").map(PathBuf::from) {
        dirs.push(dir.join("include"));
    }
    for d in ["/usr/include", "/usr/local/include"] {
        dirs.push(PathBuf::from(d));
    }
    let mut seen = HashSet::new();
    for base in dirs {
        for sub in [
            "",
            "mumps_seq",
            "MUMPS_seq",
            "mumps",
            "MUMPS",
            "coin",
            "coin/ThirdParty",
        ] {
            let candidate = base.join(sub).join("dmumps_c.h");
            if !seen.insert(candidate.clone()) {
                continue;
            }
            if let Some(v) = header_string_define(&candidate, "MUMPS_VERSION") {
                println!("cargo:rerun-if-changed={}", candidate.display());
                return v;
            }
        }
    }
    "unknown".to_string()
}

/// The quoted value of `#define NAME "value"` in `path`, if any.
fn header_string_define(path: &Path, name: &str) -> Option<String> {
    let text = fs::read_to_string(path).ok()?;
    text.lines().find_map(|line| {
        let rest = line.trim().strip_prefix("#define")?.trim_start();
        let value = rest.strip_prefix(name)?;
        if !value.starts_with(char::is_whitespace) {
            return None;
        }
        let value = value.trim();
        let value = value.strip_prefix('"')?;
        Some(value[..value.find('"')?].to_string())
    })
}

fn generate_bindings(header: &Path, found: &Found) {
    let mut args: Vec<String> = found
        .include_dirs
        .iter()
        .map(|d| format!("-I{}", d.display()))
        .collect();
    for (name, value) in &found.defines {
        args.push(match value {
            Some(v) => format!("-D{name}={v}"),
            None => format!("-D{name}"),
        });
    }
    let bindings = bindgen::Builder::default()
        .header(header.to_string_lossy())
        .clang_args(&args)
        .allowlist_function("CreateIpoptProblem")
        .allowlist_function("FreeIpoptProblem")
        .allowlist_function("AddIpopt(Str|Num|Int)Option")
        .allowlist_function("OpenIpoptOutputFile")
        .allowlist_function("SetIpoptProblemScaling")
        .allowlist_function("SetIntermediateCallback")
        .allowlist_function("IpoptSolve")
        .allowlist_type(
            "Eval_F_CB|Eval_Grad_F_CB|Eval_G_CB|Eval_Jac_G_CB|Eval_H_CB|Intermediate_CB",
        )
        .allowlist_type("IpoptProblem|UserDataPtr|Number|Index|Int|Bool")
        .allowlist_type("ApplicationReturnStatus|AlgorithmMode")
        // A C enum returned by value must not become a Rust enum: an
        // unexpected code would be undefined behaviour. A newtype keeps any i32.
        .newtype_enum("ApplicationReturnStatus|AlgorithmMode")
        .layout_tests(false)
        .generate_comments(true)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .generate()
        .unwrap_or_else(|e| panic!("ipopt-sys: bindgen failed on {}: {e}", header.display()));
    let out =
        PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR is set by cargo")).join("bindings.rs");
    bindings
        .write_to_file(&out)
        .unwrap_or_else(|e| panic!("ipopt-sys: cannot write {}: {e}", out.display()));
}
