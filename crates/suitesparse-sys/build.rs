//! Links Debian's SuiteSparse LDL and AMD. SuiteSparse 5.x ships no
//! pkg-config files, so the libraries are looked for by name in
//! `SUITESPARSE_LIB_DIR` (when set) and the system's library directories.

use std::path::{Path, PathBuf};

fn main() {
    println!("cargo:rerun-if-env-changed=SUITESPARSE_LIB_DIR");
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Ok(dir) = std::env::var("SUITESPARSE_LIB_DIR") {
        dirs.push(dir.into());
    }
    for dir in [
        "/usr/lib/x86_64-linux-gnu",
        "/usr/lib/aarch64-linux-gnu",
        "/usr/lib",
        "/usr/local/lib",
    ] {
        dirs.push(dir.into());
    }
    let has = |dir: &Path, lib: &str| {
        dir.join(format!("lib{lib}.so")).exists() || dir.join(format!("lib{lib}.a")).exists()
    };
    match dirs.iter().find(|d| has(d, "ldl") && has(d, "amd")) {
        Some(dir) => {
            println!("cargo:rustc-link-search=native={}", dir.display());
            println!("cargo:rustc-link-lib=ldl");
            println!("cargo:rustc-link-lib=amd");
            println!("cargo:rustc-link-lib=suitesparseconfig");
        }
        None => {
            let tried: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
            panic!(
                "SuiteSparse LDL/AMD not found (looked for libldl and libamd in {}).\n\
                 Install it with: sudo apt-get install libsuitesparse-dev\n\
                 or set SUITESPARSE_LIB_DIR, or build without the `suitesparse` feature.",
                tried.join(", ")
            );
        }
    }
}
